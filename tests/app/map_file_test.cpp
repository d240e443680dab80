// Map files: a view graph saved and read back is the same graph (its digest,
// its arcs in each node's order); a save killed half way leaves the old map;
// a file that is no map, or a map with a field out of its bounds, is refused
// naming what is wrong.
#include "app/map_file/map_file.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "app/pipeline/pipeline.h"
#include "app/simulation/experiment.h"
#include "app/simulation/script.h"
#include "test_files.h"

namespace microsnap::app {
namespace {

namespace fs = std::filesystem;

// A temporary folder (test_files.h) and the paths of files in it.
struct MapDir {
  test::TempDir dir;
  [[nodiscard]] std::string file(const std::string& name) const {
    return (dir.path() / name).string();
  }
  [[nodiscard]] std::string folder() const { return dir.path().string(); }
};

graph::Descriptor mapDescriptorOf(int seed) {
  graph::Descriptor d{};
  for (int i = 0; i < graph::kDescriptorLength; ++i)
    d[i] = 0.1f * static_cast<float>((seed + i) % 7) - 0.3f;
  return d;
}

// A small graph with every kind of state: observations, a merge (erased arcs,
// so ListDigraph reuses their ids), arcs of several counts.
void buildMapGraph(graph::ViewGraph& g, int nodes) {
  for (int i = 0; i < nodes; ++i) {
    const features::Bearing b{0.01 * i - 1.0, 0.002 * (i % 50) - 0.05};
    const graph::Node n = g.addNode(mapDescriptorOf(i), i % 2 ? 1 : -1, b, i, 1000 * i);
    if (i % 3 == 0) g.observe(n, {b.azimuth_rad + 0.001, b.elevation_rad}, i + 1, 1000 * i + 500);
  }
  for (int i = 0; i + 1 < nodes; ++i) {
    g.connect(g.nodeFromId(i), g.nodeFromId(i + 1), {0.5 + 0.01 * i, -0.1}, 1 + i % 3);
    if (i + 5 < nodes) g.connect(g.nodeFromId(i), g.nodeFromId(i + 5), {2.5, 0.3});
  }
  if (nodes > 10) {
    g.merge(g.nodeFromId(2), g.nodeFromId(7));
    g.connect(g.nodeFromId(0), g.nodeFromId(9), {4.0, 0.0});
  }
}

std::vector<std::vector<int>> outTargets(const graph::ViewGraph& g) {
  std::vector<std::vector<int>> out(static_cast<std::size_t>(g.nodeCount()));
  const graph::Digraph& d = g.digraph();
  for (int id = 0; id < g.nodeCount(); ++id) {
    for (graph::Digraph::OutArcIt a(d, g.nodeFromId(id)); a != lemon::INVALID; ++a) {
      out[static_cast<std::size_t>(id)].push_back(d.id(d.target(a)));
    }
  }
  return out;
}

void expectSameGraph(const graph::ViewGraph& a, const graph::ViewGraph& b) {
  EXPECT_EQ(a.nodeCount(), b.nodeCount());
  EXPECT_EQ(a.arcCount(), b.arcCount());
  EXPECT_EQ(a.mergedNodeCount(), b.mergedNodeCount());
  EXPECT_EQ(a.heuristicScale(), b.heuristicScale());
  EXPECT_EQ(graphDigest(a), graphDigest(b));
  EXPECT_EQ(outTargets(a), outTargets(b));  // each node's arcs in the same order: routes alike
}

TEST(MapFile, AGraphSavedAndLoadedIsTheSameGraph) {
  MapDir dir;
  graph::ViewGraph g;
  buildMapGraph(g, 40);
  MapInfo info;
  info.source = "test";
  saveMap(g, dir.file("room.map"), info);
  graph::ViewGraph back;
  const MapInfo read = loadMap(dir.file("room.map"), back);
  expectSameGraph(g, back);
  EXPECT_EQ(read.source, "test");
  EXPECT_EQ(read.nodes, 40);
  EXPECT_FALSE(fs::exists(dir.file("room.map.partial")));
  // Every field of every node, bit for bit.
  for (int id = 0; id < g.nodeCount(); ++id) {
    const auto s = g.state(g.nodeFromId(id)), t = back.state(back.nodeFromId(id));
    EXPECT_EQ(s.descriptor, t.descriptor);
    EXPECT_EQ(s.directionSum, t.directionSum);
    EXPECT_EQ(s.lastSeen_ns, t.lastSeen_ns);
    EXPECT_EQ(s.lastFrame, t.lastFrame);
    EXPECT_EQ(s.mergedInto, t.mergedInto);
    EXPECT_EQ(s.laplacian, t.laplacian);
    EXPECT_EQ(s.bearing.azimuth_rad, t.bearing.azimuth_rad);
    EXPECT_EQ(s.bearing.elevation_rad, t.bearing.elevation_rad);
    EXPECT_EQ(s.firstFrame, t.firstFrame);
    EXPECT_EQ(s.observations, t.observations);
  }
}

TEST(MapFile, AMappedRunsGraphLoadsWithItsDigest) {
  MapDir dir;
  const HeadlessScript script =
      loadScript(std::string(MICROSNAP_TEST_SCRIPTS) + "/pivot-frames.msnap");
  std::string digest;
  int nodes = 0;
  runExperiment(script, {}, {}, [&](const graph::ViewGraph& g) {
    digest = graphDigest(g);
    nodes = g.nodeCount();
    saveMap(g, dir.file("pivot.map"), {});
  });
  ASSERT_GT(nodes, 100);
  graph::ViewGraph back;
  loadMap(dir.file("pivot.map"), back);
  EXPECT_EQ(graphDigest(back), digest);
}

TEST(MapFile, ASaveKilledHalfWayLeavesTheOldMap) {
  MapDir dir;
  const std::string path = dir.file("room.map");
  graph::ViewGraph old;
  buildMapGraph(old, 30);
  saveMap(old, path, {});
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {  // a bigger map, killed after 2000 of its rows
    graph::ViewGraph big;
    buildMapGraph(big, 3000);
    saveMap(big, path, {}, [](std::int64_t rows) {
      if (rows >= 2000) raise(SIGKILL);
    });
    _exit(0);
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);
  EXPECT_TRUE(fs::exists(path + ".partial"));  // what the killed save left
  graph::ViewGraph back;
  loadMap(path, back);
  expectSameGraph(old, back);
  // The next save clears what the killed one left.
  saveMap(old, path, {});
  EXPECT_FALSE(fs::exists(path + ".partial"));
}

// Runs SQL on a saved map (to damage it as a hostile file would).
void editMap(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  char* error = nullptr;
  const int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &error);
  const std::string why = error ? error : "";
  sqlite3_free(error);
  sqlite3_close(db);
  ASSERT_EQ(rc, SQLITE_OK) << why;
}

std::string mapRefusal(const std::string& path) {
  graph::ViewGraph g;
  try {
    loadMap(path, g);
  } catch (const MapError& e) {
    EXPECT_EQ(g.nodeCount(), 0) << "a refused map leaves the graph empty";
    return e.what();
  }
  return "(loaded)";
}

TEST(MapFile, AFileThatIsNoMapIsRefusedByWhatItIs) {
  MapDir dir;
  EXPECT_NE(mapRefusal(dir.file("none.map")).find("missing"), std::string::npos);
  EXPECT_NE(mapRefusal(dir.folder()).find("is not a regular file"), std::string::npos);
  ASSERT_EQ(mkfifo(dir.file("fifo.map").c_str(), 0600), 0);
  EXPECT_NE(mapRefusal(dir.file("fifo.map")).find("is not a regular file"), std::string::npos);
  std::ofstream(dir.file("text.map")) << "nodes,arcs\n1,2\n";
  EXPECT_NE(mapRefusal(dir.file("text.map")).find("not a database"), std::string::npos)
      << mapRefusal(dir.file("text.map"));
  editMap(dir.file("empty.db"), "CREATE TABLE other (x INTEGER);");
  EXPECT_NE(mapRefusal(dir.file("empty.db")).find("not a microsnap map"), std::string::npos)
      << mapRefusal(dir.file("empty.db"));
}

TEST(MapFile, AMapOfAnotherSchemaVersionIsRefused) {
  MapDir dir;
  graph::ViewGraph g;
  buildMapGraph(g, 12);
  saveMap(g, dir.file("v2.map"), {});
  editMap(dir.file("v2.map"), "UPDATE meta SET value = '2' WHERE key = 'schema_version';");
  EXPECT_NE(
      mapRefusal(dir.file("v2.map")).find("schema version '2'; this microsnap reads version 1"),
      std::string::npos)
      << mapRefusal(dir.file("v2.map"));
}

TEST(MapFile, EachFieldOutOfItsBoundsIsNamed) {
  MapDir dir;
  graph::ViewGraph g;
  buildMapGraph(g, 12);
  const std::string good = dir.file("good.map");
  saveMap(g, good, {});
  const std::pair<const char*, const char*> damages[] = {
      {"UPDATE nodes SET azimuth = 10 WHERE id = 3;", "nodes row id 3: azimuth"},
      {"UPDATE nodes SET elevation = -1e308 WHERE id = 4;", "nodes row id 4: elevation"},
      {"UPDATE nodes SET descriptor = x'00' WHERE id = 5;",
       "nodes row id 5: descriptor is not 256 bytes"},
      {"UPDATE nodes SET observations = 0 WHERE id = 6;",
       "nodes row id 6: observations 0 is below 1"},
      {"UPDATE nodes SET laplacian = 9 WHERE id = 1;", "nodes row id 1: laplacian 9"},
      {"UPDATE nodes SET first_frame = 99 WHERE id = 1;",
       "nodes row id 1: first_frame is after last_frame"},
      {"UPDATE nodes SET merged_into = 11 WHERE id = 11;", "nodes row id 11: merged_into 11"},
      {"UPDATE nodes SET merged_into = 1 WHERE id = 0; UPDATE nodes SET merged_into = 0 WHERE id = "
       "1;",
       "merges form a cycle"},
      {"DELETE FROM nodes WHERE id = 4;", "nodes row id 5: ids must run 0, 1, 2"},
      {"UPDATE arcs SET target = 99999 WHERE seq = 0;", "arcs row seq 0: source"},
      {"UPDATE arcs SET count = 0 WHERE seq = 1;", "arcs row seq 1: count is below 1"},
      {"UPDATE arcs SET dyaw_deg = 1e9 WHERE seq = 2;", "arcs row seq 2: dyaw_deg"},
      {"UPDATE arcs SET dyaw_deg = dyaw_deg + 1 WHERE seq = 3;", "has no reverse"},
      {"INSERT INTO arcs SELECT seq + 100000, source, target, dyaw_deg, dpitch_deg, count FROM arcs"
       " WHERE seq = 0;",
       "arcs: a second arc from"},
      {"UPDATE meta SET value = 'abc' WHERE key = 'heuristic_scale';", "heuristic_scale"},
      {"DELETE FROM meta WHERE key = 'format';", "is not a microsnap map"},
  };
  for (const auto& [sql, expected] : damages) {
    const std::string path = dir.file("bad.map");
    fs::copy_file(good, path, fs::copy_options::overwrite_existing);
    editMap(path, sql);
    EXPECT_NE(mapRefusal(path).find(expected), std::string::npos)
        << sql << " gave " << mapRefusal(path);
  }
}

}  // namespace
}  // namespace microsnap::app
