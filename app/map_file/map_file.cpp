#include "app/map_file/map_file.h"

#include <fcntl.h>
#include <sqlite3.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <numbers>
#include <numeric>
#include <vector>

namespace microsnap::app {

namespace {

constexpr const char* kFormat = "microsnap map";
constexpr int kMaxMergeChain = 64;  // a merged node's keeper is never merged deeper than this

struct CloseDb {
  void operator()(sqlite3* db) const { sqlite3_close(db); }
};
using Db = std::unique_ptr<sqlite3, CloseDb>;
struct Finalize {
  void operator()(sqlite3_stmt* s) const { sqlite3_finalize(s); }
};
using Statement = std::unique_ptr<sqlite3_stmt, Finalize>;

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw MapError("map '" + path + "': " + what);
}

std::string sqliteError(sqlite3* db) {
  return db ? sqlite3_errmsg(db) : "out of memory";
}

void exec(sqlite3* db, const std::string& path, const char* sql) {
  char* error = nullptr;
  if (sqlite3_exec(db, sql, nullptr, nullptr, &error) != SQLITE_OK) {
    const std::string why = error ? error : sqliteError(db);
    sqlite3_free(error);
    fail(path, why);
  }
}

Statement prepare(sqlite3* db, const std::string& path, const char* sql) {
  sqlite3_stmt* s = nullptr;
  if (sqlite3_prepare_v2(db, sql, -1, &s, nullptr) != SQLITE_OK) {
    fail(path, sqliteError(db) + (std::strstr(sqliteError(db).c_str(), "no such table")
                                      ? " (not a microsnap map?)"
                                      : ""));
  }
  return Statement(s);
}

void stepDone(sqlite3* db, sqlite3_stmt* s, const std::string& path) {
  if (sqlite3_step(s) != SQLITE_DONE) fail(path, sqliteError(db));
  sqlite3_reset(s);
  sqlite3_clear_bindings(s);
}

void fsyncPath(const std::string& path, int flags) {
  const int fd = ::open(path.c_str(), flags | O_CLOEXEC);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

std::string utcNow() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char out[32];
  std::strftime(out, sizeof out, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return out;
}

// A double as text that reads back to the same bits.
std::string exact(double v) {
  char out[40];
  std::snprintf(out, sizeof out, "%a", v);
  return out;
}

}  // namespace

void saveMap(const graph::ViewGraph& g, const std::string& path, const MapInfo& info,
             const std::function<void(std::int64_t rows)>& progress) {
  namespace fs = std::filesystem;
  const std::string partial = path + ".partial";
  std::error_code ec;
  fs::remove(partial, ec);  // a save that was killed before
  sqlite3* raw = nullptr;
  const int opened =
      sqlite3_open_v2(partial.c_str(), &raw, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr);
  Db db(raw);
  if (opened != SQLITE_OK) fail(path, "cannot write '" + partial + "': " + sqliteError(raw));
  try {
    // No journal: the file is new, and the rename below is what makes it the map.
    exec(db.get(), path, "PRAGMA journal_mode=OFF; PRAGMA synchronous=OFF; BEGIN;");
    exec(db.get(), path,
         "CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);"
         // The doubles' columns have no type: a REAL column would store whole
         // numbers as integers, and -0.0 would come back as 0.0.
         "CREATE TABLE nodes (id INTEGER PRIMARY KEY, laplacian INTEGER NOT NULL,"
         " azimuth NOT NULL, elevation NOT NULL, dir_x NOT NULL, dir_y NOT NULL,"
         " dir_z NOT NULL, first_frame INTEGER NOT NULL, last_frame INTEGER NOT NULL,"
         " last_seen_ns INTEGER NOT NULL, observations INTEGER NOT NULL,"
         " merged_into INTEGER NOT NULL, descriptor BLOB NOT NULL);"
         "CREATE TABLE arcs (seq INTEGER PRIMARY KEY, source INTEGER NOT NULL,"
         " target INTEGER NOT NULL, dyaw_deg NOT NULL, dpitch_deg NOT NULL,"
         " count INTEGER NOT NULL);");
    const Statement meta = prepare(db.get(), path, "INSERT INTO meta VALUES (?, ?)");
    const std::pair<std::string, std::string> metas[] = {
        {"format", kFormat},
        {"schema_version", std::to_string(kMapSchemaVersion)},
        {"heuristic_scale", exact(g.heuristicScale())},
        {"source", info.source},
        {"params", info.params},
        {"created", info.created.empty() ? utcNow() : info.created}};
    for (const auto& [key, value] : metas) {
      sqlite3_bind_text(meta.get(), 1, key.c_str(), -1, SQLITE_TRANSIENT);
      sqlite3_bind_text(meta.get(), 2, value.c_str(), -1, SQLITE_TRANSIENT);
      stepDone(db.get(), meta.get(), path);
    }
    std::int64_t rows = 0;
    auto row = [&] {
      if (++rows % 1000 == 0 && progress) progress(rows);
    };
    const Statement node =
        prepare(db.get(), path, "INSERT INTO nodes VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
    for (int id = 0; id < g.nodeCount(); ++id) {
      const graph::ViewGraph::NodeState s = g.state(g.nodeFromId(id));
      sqlite3_stmt* q = node.get();
      sqlite3_bind_int(q, 1, id);
      sqlite3_bind_int(q, 2, s.laplacian);
      sqlite3_bind_double(q, 3, s.bearing.azimuth_rad);
      sqlite3_bind_double(q, 4, s.bearing.elevation_rad);
      for (int k = 0; k < 3; ++k) sqlite3_bind_double(q, 5 + k, s.directionSum[k]);
      sqlite3_bind_int64(q, 8, s.firstFrame);
      sqlite3_bind_int64(q, 9, s.lastFrame);
      sqlite3_bind_int64(q, 10, s.lastSeen_ns);
      sqlite3_bind_int(q, 11, s.observations);
      sqlite3_bind_int(q, 12, s.mergedInto);
      sqlite3_bind_blob(q, 13, s.descriptor.data(), sizeof s.descriptor, SQLITE_STATIC);
      stepDone(db.get(), q, path);
      row();
    }
    // The arcs in ArcIt's order; loadMap adds them in reverse, so that every
    // node's out-arcs come back in this order.
    const Statement arc = prepare(db.get(), path, "INSERT INTO arcs VALUES (?, ?, ?, ?, ?, ?)");
    const graph::Digraph& d = g.digraph();
    std::int64_t seq = 0;
    for (graph::Digraph::ArcIt a(d); a != lemon::INVALID; ++a) {
      sqlite3_stmt* q = arc.get();
      sqlite3_bind_int64(q, 1, seq++);
      sqlite3_bind_int(q, 2, d.id(d.source(a)));
      sqlite3_bind_int(q, 3, d.id(d.target(a)));
      sqlite3_bind_double(q, 4, g.rotation(a).dyaw_deg);
      sqlite3_bind_double(q, 5, g.rotation(a).dpitch_deg);
      sqlite3_bind_int(q, 6, g.count(a));
      stepDone(db.get(), q, path);
      row();
    }
    exec(db.get(), path, "COMMIT;");
  } catch (...) {
    db.reset();
    fs::remove(partial, ec);
    throw;
  }
  if (sqlite3_close(db.release()) != SQLITE_OK) fail(path, "cannot close '" + partial + "'");
  fsyncPath(partial, O_RDONLY);
  fs::rename(partial, path, ec);
  if (ec) {
    fs::remove(partial, ec);
    fail(path, "cannot replace it with the new map: " + ec.message());
  }
  const fs::path dir = fs::path(path).parent_path();
  fsyncPath(dir.empty() ? "." : dir.string(), O_RDONLY | O_DIRECTORY);
}

namespace {

struct ArcRow {
  int source, target;
  graph::Rotation2 value;
  int count;
};

// The checks of one node's row; the row's fields are read by the caller.
void checkNode(const std::string& path, int id, const graph::ViewGraph::NodeState& s, int nodes) {
  auto bad = [&](const std::string& what) {
    fail(path, "nodes row id " + std::to_string(id) + ": " + what);
  };
  if (s.laplacian < -1 || s.laplacian > 1)
    bad("laplacian " + std::to_string(s.laplacian) + " is not -1, 0 or 1");
  if (!(std::abs(s.bearing.azimuth_rad) <= std::numbers::pi + 1e-9))
    bad("azimuth is not within [-pi, pi]");
  if (!(std::abs(s.bearing.elevation_rad) <= std::numbers::pi / 2 + 1e-9)) {
    bad("elevation is not within [-pi/2, pi/2]");
  }
  if (s.observations < 1) bad("observations " + std::to_string(s.observations) + " is below 1");
  for (int k = 0; k < 3; ++k) {
    if (!std::isfinite(s.directionSum[k]) || std::abs(s.directionSum[k]) > s.observations + 1e-6) {
      bad("dir_* is not the sum of its observations' unit directions");
    }
  }
  if (s.firstFrame > s.lastFrame) bad("first_frame is after last_frame");
  if (s.mergedInto != -1 && (s.mergedInto < 0 || s.mergedInto >= nodes || s.mergedInto == id)) {
    bad("merged_into " + std::to_string(s.mergedInto) + " is not -1 nor another node's id");
  }
  for (const float v : s.descriptor) {
    if (!std::isfinite(v) || std::abs(v) > 1.0f + 1e-5f)
      bad("descriptor holds a value beyond [-1, 1]");
  }
}

}  // namespace

MapInfo loadMap(const std::string& path, graph::ViewGraph& into) {
  namespace fs = std::filesystem;
  if (into.nodeCount() != 0) throw std::logic_error("loadMap: the graph is not empty");
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (!fs::exists(st)) fail(path, "missing");
  if (!fs::is_regular_file(st)) fail(path, "is not a regular file");
  sqlite3* raw = nullptr;
  const int opened = sqlite3_open_v2(path.c_str(), &raw, SQLITE_OPEN_READONLY, nullptr);
  Db db(raw);
  if (opened != SQLITE_OK) fail(path, "cannot open: " + sqliteError(raw));

  MapInfo info;
  std::map<std::string, std::string> meta;
  {
    const Statement q = prepare(db.get(), path, "SELECT key, value FROM meta LIMIT 64");
    int rc;
    while ((rc = sqlite3_step(q.get())) == SQLITE_ROW) {
      auto text = [&](int c) {
        const auto* t = sqlite3_column_text(q.get(), c);
        return t ? std::string(reinterpret_cast<const char*>(t)).substr(0, 65536) : std::string();
      };
      meta[text(0)] = text(1);
    }
    if (rc != SQLITE_DONE) fail(path, sqliteError(db.get()));
  }
  if (meta["format"] != kFormat)
    fail(path, "is not a microsnap map (its meta table says no format)");
  if (meta["schema_version"] != std::to_string(kMapSchemaVersion)) {
    fail(path, "is a map of schema version '" + meta["schema_version"].substr(0, 20) +
                   "'; this microsnap reads version " + std::to_string(kMapSchemaVersion));
  }
  char* end = nullptr;
  const double scale = std::strtod(meta["heuristic_scale"].c_str(), &end);
  if (!end || *end != '\0' || !(scale > 0 && scale <= 1))
    fail(path, "meta heuristic_scale is not in (0, 1]");
  info.source = meta["source"];
  info.params = meta["params"];
  info.created = meta["created"];

  auto count = [&](const char* sql) {
    const Statement q = prepare(db.get(), path, sql);
    if (sqlite3_step(q.get()) != SQLITE_ROW) fail(path, sqliteError(db.get()));
    return sqlite3_column_int64(q.get(), 0);
  };
  const std::int64_t nodes = count("SELECT COUNT(*) FROM nodes");
  const std::int64_t arcs = count("SELECT COUNT(*) FROM arcs");
  if (nodes > kMaxMapNodes) fail(path, std::to_string(nodes) + " nodes, more than a map may hold");
  if (arcs > kMaxMapArcs) fail(path, std::to_string(arcs) + " arcs, more than a map may hold");

  std::vector<graph::ViewGraph::NodeState> states;
  states.reserve(static_cast<std::size_t>(nodes));
  {
    const Statement q = prepare(db.get(), path,
                                "SELECT id, laplacian, azimuth, elevation, dir_x, dir_y, dir_z,"
                                " first_frame, last_frame, last_seen_ns, observations,"
                                " merged_into, descriptor FROM nodes ORDER BY id");
    int rc;
    while ((rc = sqlite3_step(q.get())) == SQLITE_ROW) {
      sqlite3_stmt* r = q.get();
      const std::int64_t id = sqlite3_column_int64(r, 0);
      if (id != static_cast<std::int64_t>(states.size())) {
        fail(path, "nodes row id " + std::to_string(id) + ": ids must run 0, 1, 2, ... (expected " +
                       std::to_string(states.size()) + ")");
      }
      graph::ViewGraph::NodeState s;
      s.laplacian =
          static_cast<int>(std::clamp<std::int64_t>(sqlite3_column_int64(r, 1), -128, 127));
      s.bearing = {sqlite3_column_double(r, 2), sqlite3_column_double(r, 3)};
      for (int k = 0; k < 3; ++k) s.directionSum[k] = sqlite3_column_double(r, 4 + k);
      s.firstFrame = sqlite3_column_int64(r, 7);
      s.lastFrame = sqlite3_column_int64(r, 8);
      s.lastSeen_ns = sqlite3_column_int64(r, 9);
      s.observations =
          static_cast<int>(std::clamp<std::int64_t>(sqlite3_column_int64(r, 10), -1, 1 << 30));
      s.mergedInto =
          static_cast<int>(std::clamp<std::int64_t>(sqlite3_column_int64(r, 11), -2, 1 << 30));
      const void* blob = sqlite3_column_blob(r, 12);
      if (sqlite3_column_bytes(r, 12) != static_cast<int>(sizeof s.descriptor) || !blob) {
        fail(path, "nodes row id " + std::to_string(id) + ": descriptor is not " +
                       std::to_string(sizeof s.descriptor) + " bytes");
      }
      std::memcpy(s.descriptor.data(), blob, sizeof s.descriptor);
      checkNode(path, static_cast<int>(id), s, static_cast<int>(nodes));
      states.push_back(s);
    }
    if (rc != SQLITE_DONE) fail(path, sqliteError(db.get()));
  }
  // Merges point to a keeper, and chains end.
  for (std::size_t id = 0; id < states.size(); ++id) {
    int at = static_cast<int>(id), steps = 0;
    while (states[static_cast<std::size_t>(at)].mergedInto >= 0) {
      at = states[static_cast<std::size_t>(at)].mergedInto;
      if (++steps > kMaxMergeChain) {
        fail(path, "nodes row id " + std::to_string(id) +
                       ": its merges form a cycle or a chain of more than " +
                       std::to_string(kMaxMergeChain));
      }
    }
  }

  std::vector<ArcRow> arcRows;
  arcRows.reserve(static_cast<std::size_t>(arcs));
  {
    const Statement q =
        prepare(db.get(), path,
                "SELECT seq, source, target, dyaw_deg, dpitch_deg, count FROM arcs ORDER BY seq");
    int rc;
    while ((rc = sqlite3_step(q.get())) == SQLITE_ROW) {
      sqlite3_stmt* r = q.get();
      const std::int64_t seq = sqlite3_column_int64(r, 0);
      auto bad = [&](const std::string& what) {
        fail(path, "arcs row seq " + std::to_string(seq) + ": " + what);
      };
      const std::int64_t source = sqlite3_column_int64(r, 1), target = sqlite3_column_int64(r, 2);
      if (source < 0 || source >= nodes || target < 0 || target >= nodes || source == target) {
        bad("source " + std::to_string(source) + " and target " + std::to_string(target) +
            " are not two nodes' ids");
      }
      const ArcRow a{
          static_cast<int>(source),
          static_cast<int>(target),
          {sqlite3_column_double(r, 3), sqlite3_column_double(r, 4)},
          static_cast<int>(std::clamp<std::int64_t>(sqlite3_column_int64(r, 5), 0, 1 << 30))};
      if (!(std::abs(a.value.dyaw_deg) <= 720) || !(std::abs(a.value.dpitch_deg) <= 720)) {
        bad("dyaw_deg or dpitch_deg is not within [-720, 720]");
      }
      if (a.count < 1) bad("count is below 1");
      arcRows.push_back(a);
    }
    if (rc != SQLITE_DONE) fail(path, sqliteError(db.get()));
  }
  // The arcs by their ends: no two between the same nodes, and each with its
  // reverse, of the inverse value and the same count.
  std::vector<std::uint32_t> byEnds(arcRows.size());
  std::iota(byEnds.begin(), byEnds.end(), 0u);
  const auto ends = [&](std::uint32_t i) {
    return std::pair(arcRows[i].source, arcRows[i].target);
  };
  std::sort(byEnds.begin(), byEnds.end(),
            [&](std::uint32_t x, std::uint32_t y) { return ends(x) < ends(y); });
  for (std::size_t k = 1; k < byEnds.size(); ++k) {
    if (ends(byEnds[k]) == ends(byEnds[k - 1])) {
      fail(path, "arcs: a second arc from " + std::to_string(arcRows[byEnds[k]].source) + " to " +
                     std::to_string(arcRows[byEnds[k]].target));
    }
  }
  for (const ArcRow& a : arcRows) {
    const std::pair<int, int> reverse(a.target, a.source);
    const auto back = std::lower_bound(
        byEnds.begin(), byEnds.end(), reverse,
        [&](std::uint32_t i, const std::pair<int, int>& e) { return ends(i) < e; });
    const ArcRow* r = back != byEnds.end() && ends(*back) == reverse ? &arcRows[*back] : nullptr;
    if (!r || r->count != a.count || r->value.dyaw_deg != -a.value.dyaw_deg ||
        r->value.dpitch_deg != -a.value.dpitch_deg) {
      fail(path, "the arc from " + std::to_string(a.source) + " to " + std::to_string(a.target) +
                     " has no reverse of the inverse rotation and the same count");
    }
  }

  for (const graph::ViewGraph::NodeState& s : states) into.restoreNode(s);
  for (auto a = arcRows.rbegin(); a != arcRows.rend(); ++a) {
    into.restoreArc(into.nodeFromId(a->source), into.nodeFromId(a->target), a->value, a->count);
  }
  into.restoreHeuristicScale(scale);
  info.nodes = nodes;
  info.arcs = arcs;
  return info;
}

}  // namespace microsnap::app
