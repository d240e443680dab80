// Map exports: GraphML that is well-formed XML with one element per node and
// arc, CSV with its headers and exact numbers, LGF that LEMON's own reader
// takes back with the same nodes, arcs and values; existing targets kept.
#include "app/map_file/map_export.h"

#include <gtest/gtest.h>
#include <lemon/lgf_reader.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "app/bench/synthetic_map.h"
#include "features/camera_model.h"
#include "test_files.h"

namespace microsnap::app {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> linesOf(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::vector<std::string> fieldsOf(const std::string& line) {
  std::vector<std::string> fields;
  std::istringstream in(line);
  for (std::string f; std::getline(in, f, ',');) fields.push_back(f);
  return fields;
}

std::size_t occurrences(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

// A small well-formedness check: every element closed in order, attribute
// values quoted, and no '<' or bare '&' in text.  Returns what is wrong, or "".
std::string xmlProblem(const std::string& xml) {
  std::vector<std::string> open;
  std::size_t at = 0;
  while (at < xml.size()) {
    if (xml[at] == '&') {
      const std::size_t semi = xml.find(';', at);
      const std::string entity = xml.substr(at, semi == std::string::npos ? 8 : semi - at + 1);
      if (entity != "&amp;" && entity != "&lt;" && entity != "&gt;" && entity != "&quot;" &&
          entity != "&apos;") {
        return "bare & at " + std::to_string(at);
      }
    }
    if (xml[at] != '<') {
      ++at;
      continue;
    }
    const std::size_t end = xml.find('>', at);
    if (end == std::string::npos) return "unclosed tag at " + std::to_string(at);
    const std::string tag = xml.substr(at + 1, end - at - 1);
    at = end + 1;
    if (tag.starts_with("?")) continue;
    if (occurrences(tag, "\"") % 2 != 0) return "unbalanced quotes in <" + tag + ">";
    if (tag.starts_with("/")) {
      if (open.empty() || open.back() != tag.substr(1)) return "</" + tag.substr(1) + "> unopened";
      open.pop_back();
      continue;
    }
    if (tag.ends_with("/")) continue;
    open.push_back(tag.substr(0, tag.find_first_of(" \n")));
  }
  return open.empty() ? "" : "<" + open.back() + "> never closed";
}

struct MapExport : ::testing::Test {
  void SetUp() override { buildSyntheticMap(g, 300, 10, 3); }
  graph::ViewGraph g;
};

TEST_F(MapExport, GraphMlIsWellFormedWithOneElementPerNodeAndArc) {
  MapInfo info;
  info.source = "a <test> & \"its\" source";
  std::ostringstream out;
  writeGraphMl(g, info, out);
  const std::string xml = out.str();
  EXPECT_EQ(xmlProblem(xml), "");
  EXPECT_EQ(occurrences(xml, "<node id="), static_cast<std::size_t>(g.nodeCount()));
  EXPECT_EQ(occurrences(xml, "<edge id="), static_cast<std::size_t>(g.arcCount()));
  EXPECT_NE(xml.find("a &lt;test&gt; &amp; &quot;its&quot; source"), std::string::npos);
  for (const char* key :
       {"azimuth_deg", "elevation_deg", "observations", "first_frame", "last_frame", "merged_into",
        "dyaw_deg", "dpitch_deg", "count", "length_deg"}) {
    EXPECT_NE(xml.find("<key id=\"" + std::string(key) + "\""), std::string::npos) << key;
  }
  EXPECT_NE(xml.find("edgedefault=\"directed\""), std::string::npos);
}

TEST_F(MapExport, CsvHasHeadersAndExactNumbers) {
  std::ostringstream nodes, arcs;
  writeNodesCsv(g, nodes);
  writeArcsCsv(g, arcs);
  const std::vector<std::string> n = linesOf(nodes.str()), a = linesOf(arcs.str());
  ASSERT_EQ(n.size(), static_cast<std::size_t>(g.nodeCount()) + 1);
  ASSERT_EQ(a.size(), static_cast<std::size_t>(g.arcCount()) + 1);
  EXPECT_EQ(n[0],
            "id,azimuth_deg,elevation_deg,laplacian,observations,first_frame,last_frame,"
            "merged_into");
  EXPECT_EQ(a[0], "source,target,dyaw_deg,dpitch_deg,count,length_deg");
  // Node 7's row reads back to its bearing in degrees, to the bit.
  const std::vector<std::string> row = fieldsOf(n[8]);
  ASSERT_EQ(row.size(), 8u);
  EXPECT_EQ(row[0], "7");
  const graph::Node seven = g.nodeFromId(7);
  EXPECT_EQ(std::strtod(row[1].c_str(), nullptr), features::radToDeg(g.bearing(seven).azimuth_rad));
  EXPECT_EQ(std::stoi(row[4]), g.observations(seven));
  // The first arc row is node 0's first out-arc.
  const graph::Digraph& d = g.digraph();
  const graph::Digraph::OutArcIt first(d, g.nodeFromId(0));
  const std::vector<std::string> arc = fieldsOf(a[1]);
  ASSERT_EQ(arc.size(), 6u);
  EXPECT_EQ(std::stoi(arc[1]), d.id(d.target(first)));
  EXPECT_EQ(std::strtod(arc[2].c_str(), nullptr), g.rotation(first).dyaw_deg);
  EXPECT_EQ(std::stoi(arc[4]), g.count(first));
}

TEST_F(MapExport, LgfReadsBackWithLemon) {
  MapInfo info;
  info.source = "lgf \"test\"";
  std::ostringstream out;
  writeLgf(g, info, out);
  lemon::ListDigraph back;
  lemon::ListDigraph::NodeMap<double> azimuth(back);
  lemon::ListDigraph::NodeMap<int> observations(back), mergedInto(back);
  lemon::ListDigraph::NodeMap<std::int64_t> firstFrame(back);
  lemon::ListDigraph::NodeMap<int> label(back);
  lemon::ListDigraph::ArcMap<double> dyaw(back), length(back);
  lemon::ListDigraph::ArcMap<int> count(back);
  std::string source;
  std::istringstream in(out.str());
  lemon::digraphReader(back, in)
      .nodeMap("label", label)
      .nodeMap("azimuth_deg", azimuth)
      .nodeMap("observations", observations)
      .nodeMap("first_frame", firstFrame)
      .nodeMap("merged_into", mergedInto)
      .arcMap("dyaw_deg", dyaw)
      .arcMap("length_deg", length)
      .arcMap("count", count)
      .attribute("source", source)
      .run();
  EXPECT_EQ(lemon::countNodes(back), g.nodeCount());
  EXPECT_EQ(lemon::countArcs(back), g.arcCount());
  EXPECT_EQ(source, info.source);
  // Every node and arc as the view graph has it, found by its label.
  std::vector<lemon::ListDigraph::Node> byId(static_cast<std::size_t>(g.nodeCount()));
  for (lemon::ListDigraph::NodeIt n(back); n != lemon::INVALID; ++n) {
    byId[static_cast<std::size_t>(label[n])] = n;
  }
  int merged = 0;
  for (int id = 0; id < g.nodeCount(); ++id) {
    const graph::Node n = g.nodeFromId(id);
    const auto b = byId[static_cast<std::size_t>(id)];
    EXPECT_EQ(azimuth[b], features::radToDeg(g.bearing(n).azimuth_rad)) << id;
    EXPECT_EQ(observations[b], g.observations(n)) << id;
    EXPECT_EQ(firstFrame[b], g.firstFrame(n)) << id;
    EXPECT_EQ(mergedInto[b], g.state(n).mergedInto) << id;
    merged += mergedInto[b] >= 0;
  }
  EXPECT_EQ(merged, g.mergedNodeCount());
  double sumBack = 0, sum = 0;
  for (lemon::ListDigraph::ArcIt a(back); a != lemon::INVALID; ++a) {
    sumBack += dyaw[a] * count[a] + length[a];
  }
  const graph::Digraph& d = g.digraph();
  for (graph::Digraph::ArcIt a(d); a != lemon::INVALID; ++a) {
    sum += g.rotation(a).dyaw_deg * g.count(a) + g.lengthMap()[a];
  }
  EXPECT_NEAR(sumBack, sum, 1e-6 * std::abs(sum) + 1e-9);
}

TEST_F(MapExport, AnExistingTargetIsKeptUnlessReplaced) {
  test::TempDir dir;
  const std::string file = (dir.path() / "g.graphml").string();
  test::writeText(file, "mine");
  EXPECT_THROW(exportMap(g, {}, ExportFormat::GraphMl, file, false), MapError);
  std::ifstream kept(file);
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(kept), {}), "mine");
  exportMap(g, {}, ExportFormat::GraphMl, file, true);
  EXPECT_GT(fs::file_size(file), 1000u);
  EXPECT_FALSE(fs::exists(file + ".partial"));

  const fs::path folder = dir.path() / "csv";
  exportMap(g, {}, ExportFormat::Csv, folder.string(), false);  // made, as it was missing
  EXPECT_TRUE(fs::exists(folder / "nodes.csv"));
  EXPECT_TRUE(fs::exists(folder / "arcs.csv"));
  EXPECT_THROW(exportMap(g, {}, ExportFormat::Csv, folder.string(), false), MapError);
  exportMap(g, {}, ExportFormat::Csv, folder.string(), true);
  EXPECT_THROW(exportMap(g, {}, ExportFormat::Csv, file, true), MapError);  // a file
}

TEST_F(MapExport, FormatsAreNamed) {
  EXPECT_EQ(exportFormatNamed("graphml"), ExportFormat::GraphMl);
  EXPECT_EQ(exportFormatNamed("csv"), ExportFormat::Csv);
  EXPECT_EQ(exportFormatNamed("lgf"), ExportFormat::Lgf);
  EXPECT_EQ(exportFormatNamed("GraphML"), std::nullopt);
}

}  // namespace
}  // namespace microsnap::app
