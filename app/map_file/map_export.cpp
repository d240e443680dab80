#include "app/map_file/map_export.h"

#include <lemon/lgf_writer.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <vector>

#include "features/camera_model.h"

namespace microsnap::app {

namespace {

namespace fs = std::filesystem;

// A double as the shortest text of at most 17 digits that reads back to it.
std::string number(double v) {
  char out[32];
  for (int digits = 15; digits <= 17; ++digits) {
    std::snprintf(out, sizeof out, "%.*g", digits, v);
    if (std::strtod(out, nullptr) == v) break;
  }
  return out;
}

// One node's or arc's exported fields, in the order every format writes them.
struct NodeFields {
  double azimuth_deg, elevation_deg;
  int laplacian, observations;
  std::int64_t firstFrame, lastFrame;
  int mergedInto;
};

NodeFields nodeFields(const graph::ViewGraph& g, graph::Node n) {
  const graph::ViewGraph::NodeState s = g.state(n);
  return {features::radToDeg(s.bearing.azimuth_rad),
          features::radToDeg(s.bearing.elevation_rad),
          s.laplacian,
          s.observations,
          s.firstFrame,
          s.lastFrame,
          s.mergedInto};
}

// Every arc, source by source in id order, each source's out-arcs in the
// graph's order.
void forEachArc(const graph::ViewGraph& g, const std::function<void(graph::Arc)>& visit) {
  const graph::Digraph& d = g.digraph();
  for (int id = 0; id < g.nodeCount(); ++id) {
    for (graph::Digraph::OutArcIt a(d, g.nodeFromId(id)); a != lemon::INVALID; ++a) visit(a);
  }
}

// Text for XML character data and attribute values.
std::string xmlEscaped(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        // XML 1.0 allows no control character but tab, newline and return.
        if (static_cast<unsigned char>(c) < 0x20 && c != '\t' && c != '\n' && c != '\r') {
          out += '?';
        } else {
          out += c;
        }
    }
  }
  return out;
}

// An exact converter for LEMON's writer (its default prints 6 digits).
struct ExactText {
  std::string operator()(double v) const { return number(v); }
};

}  // namespace

std::optional<ExportFormat> exportFormatNamed(const std::string& name) {
  if (name == "graphml") return ExportFormat::GraphMl;
  if (name == "csv") return ExportFormat::Csv;
  if (name == "lgf") return ExportFormat::Lgf;
  return std::nullopt;
}

void writeGraphMl(const graph::ViewGraph& g, const MapInfo& info, std::ostream& out) {
  out << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
         "<graphml xmlns=\"http://graphml.graphdrawing.org/xmlns\"\n"
         "    xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\"\n"
         "    xsi:schemaLocation=\"http://graphml.graphdrawing.org/xmlns "
         "http://graphml.graphdrawing.org/xmlns/1.0/graphml.xsd\">\n";
  const std::pair<const char*, const char*> graphKeys[] = {{"source", "string"},
                                                           {"created", "string"}};
  const std::pair<const char*, const char*> nodeKeys[] = {
      {"azimuth_deg", "double"}, {"elevation_deg", "double"}, {"laplacian", "int"},
      {"observations", "int"},   {"first_frame", "long"},     {"last_frame", "long"},
      {"merged_into", "int"}};
  const std::pair<const char*, const char*> arcKeys[] = {
      {"dyaw_deg", "double"}, {"dpitch_deg", "double"}, {"count", "int"}, {"length_deg", "double"}};
  auto keys = [&](const char* what, const auto& list) {
    for (const auto& [name, type] : list) {
      out << "  <key id=\"" << name << "\" for=\"" << what << "\" attr.name=\"" << name
          << "\" attr.type=\"" << type << "\"/>\n";
    }
  };
  keys("graph", graphKeys);
  keys("node", nodeKeys);
  keys("edge", arcKeys);
  out << "  <graph id=\"view_graph\" edgedefault=\"directed\">\n"
      << "    <data key=\"source\">" << xmlEscaped(info.source) << "</data>\n"
      << "    <data key=\"created\">" << xmlEscaped(info.created) << "</data>\n";
  auto data = [&](const char* key, const std::string& value) {
    out << "<data key=\"" << key << "\">" << value << "</data>";
  };
  for (int id = 0; id < g.nodeCount(); ++id) {
    const NodeFields f = nodeFields(g, g.nodeFromId(id));
    out << "    <node id=\"n" << id << "\">";
    data("azimuth_deg", number(f.azimuth_deg));
    data("elevation_deg", number(f.elevation_deg));
    data("laplacian", std::to_string(f.laplacian));
    data("observations", std::to_string(f.observations));
    data("first_frame", std::to_string(f.firstFrame));
    data("last_frame", std::to_string(f.lastFrame));
    data("merged_into", std::to_string(f.mergedInto));
    out << "</node>\n";
  }
  const graph::Digraph& d = g.digraph();
  std::int64_t edge = 0;
  forEachArc(g, [&](graph::Arc a) {
    out << "    <edge id=\"e" << edge++ << "\" source=\"n" << d.id(d.source(a)) << "\" target=\"n"
        << d.id(d.target(a)) << "\">";
    data("dyaw_deg", number(g.rotation(a).dyaw_deg));
    data("dpitch_deg", number(g.rotation(a).dpitch_deg));
    data("count", std::to_string(g.count(a)));
    data("length_deg", number(g.lengthMap()[a]));
    out << "</edge>\n";
  });
  out << "  </graph>\n</graphml>\n";
}

void writeNodesCsv(const graph::ViewGraph& g, std::ostream& out) {
  out << "id,azimuth_deg,elevation_deg,laplacian,observations,first_frame,last_frame,"
         "merged_into\n";
  for (int id = 0; id < g.nodeCount(); ++id) {
    const NodeFields f = nodeFields(g, g.nodeFromId(id));
    out << id << ',' << number(f.azimuth_deg) << ',' << number(f.elevation_deg) << ','
        << f.laplacian << ',' << f.observations << ',' << f.firstFrame << ',' << f.lastFrame << ','
        << f.mergedInto << '\n';
  }
}

void writeArcsCsv(const graph::ViewGraph& g, std::ostream& out) {
  out << "source,target,dyaw_deg,dpitch_deg,count,length_deg\n";
  const graph::Digraph& d = g.digraph();
  forEachArc(g, [&](graph::Arc a) {
    out << d.id(d.source(a)) << ',' << d.id(d.target(a)) << ',' << number(g.rotation(a).dyaw_deg)
        << ',' << number(g.rotation(a).dpitch_deg) << ',' << g.count(a) << ','
        << number(g.lengthMap()[a]) << '\n';
  });
}

void writeLgf(const graph::ViewGraph& g, const MapInfo& info, std::ostream& out) {
  const graph::Digraph& d = g.digraph();
  graph::Digraph::NodeMap<double> azimuth(d), elevation(d);
  graph::Digraph::NodeMap<int> laplacian(d), observations(d), mergedInto(d);
  graph::Digraph::NodeMap<std::int64_t> firstFrame(d), lastFrame(d);
  for (int id = 0; id < g.nodeCount(); ++id) {
    const graph::Node n = g.nodeFromId(id);
    const NodeFields f = nodeFields(g, n);
    azimuth[n] = f.azimuth_deg;
    elevation[n] = f.elevation_deg;
    laplacian[n] = f.laplacian;
    observations[n] = f.observations;
    firstFrame[n] = f.firstFrame;
    lastFrame[n] = f.lastFrame;
    mergedInto[n] = f.mergedInto;
  }
  graph::Digraph::ArcMap<double> dyaw(d), dpitch(d);
  graph::Digraph::ArcMap<int> count(d);
  for (graph::Digraph::ArcIt a(d); a != lemon::INVALID; ++a) {
    dyaw[a] = g.rotation(a).dyaw_deg;
    dpitch[a] = g.rotation(a).dpitch_deg;
    count[a] = g.count(a);
  }
  // Nodes are labelled with their ids (LEMON's default label), so a reader
  // finds node n as the one labelled n, and merged_into names labels too.
  lemon::digraphWriter(d, out)
      .nodeMap("azimuth_deg", azimuth, ExactText())
      .nodeMap("elevation_deg", elevation, ExactText())
      .nodeMap("laplacian", laplacian)
      .nodeMap("observations", observations)
      .nodeMap("first_frame", firstFrame)
      .nodeMap("last_frame", lastFrame)
      .nodeMap("merged_into", mergedInto)
      .arcMap("dyaw_deg", dyaw, ExactText())
      .arcMap("dpitch_deg", dpitch, ExactText())
      .arcMap("count", count)
      .arcMap("length_deg", g.lengthMap(), ExactText())
      .attribute("source", info.source)
      .attribute("created", info.created)
      .run();
}

namespace {

// Writes one file beside `path` and renames it over `path` once whole.
void writeFile(const fs::path& path, const std::function<void(std::ostream&)>& write) {
  const fs::path partial = path.string() + ".partial";
  {
    std::ofstream out(partial, std::ios::binary | std::ios::trunc);
    if (!out) throw MapError("cannot write '" + path.string() + "': " + std::strerror(errno));
    write(out);
    out.flush();
    if (!out) {
      std::error_code ec;
      fs::remove(partial, ec);
      throw MapError("cannot write '" + path.string() + "' (is the disk full?)");
    }
  }
  std::error_code ec;
  fs::rename(partial, path, ec);
  if (ec) {
    fs::remove(partial, ec);
    throw MapError("cannot replace '" + path.string() + "': " + ec.message());
  }
}

}  // namespace

void exportMap(const graph::ViewGraph& g, const MapInfo& info, ExportFormat format,
               const std::string& path, bool replace) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (format == ExportFormat::Csv) {
    if (fs::exists(st) && !fs::is_directory(st)) {
      throw MapError("'" + path + "' is a file; csv writes a folder (nodes.csv, arcs.csv)");
    }
    if (fs::is_directory(st) && !fs::is_empty(path, ec) && !replace) {
      throw MapError("'" + path + "' is a folder that holds files (--force writes into it)");
    }
    fs::create_directories(path, ec);
    if (ec) throw MapError("cannot make the folder '" + path + "': " + ec.message());
    writeFile(fs::path(path) / "nodes.csv", [&](std::ostream& out) { writeNodesCsv(g, out); });
    writeFile(fs::path(path) / "arcs.csv", [&](std::ostream& out) { writeArcsCsv(g, out); });
    return;
  }
  if (fs::is_directory(st)) throw MapError("'" + path + "' is a folder");
  if (fs::exists(st) && !replace) throw MapError("'" + path + "' exists (--force replaces it)");
  writeFile(path, [&](std::ostream& out) {
    if (format == ExportFormat::GraphMl) {
      writeGraphMl(g, info, out);
    } else {
      writeLgf(g, info, out);
    }
  });
}

}  // namespace microsnap::app
