// microsnap bench map: how long a large map takes to save and to load, on a
// synthetic graph (synthetic_map.h), with the loaded graph's digest checked
// against the saved one's.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "app/bench/synthetic_map.h"
#include "app/cli/commands.h"
#include "app/map_file/map_file.h"
#include "app/pipeline/pipeline.h"
#include "app/report/statistics.h"

namespace microsnap::app {

namespace {

double secondsSince(std::chrono::steady_clock::time_point t) {
  return msSince(t) / 1000.0;
}

void printRow(const char* what, const std::vector<double>& s) {
  std::printf("%-12s %9.3f s %9.3f s %9.3f s\n", what, median(s),
              *std::min_element(s.begin(), s.end()), *std::max_element(s.begin(), s.end()));
}

}  // namespace

int runMapBench(const std::vector<std::string>& args) {
  namespace fs = std::filesystem;
  const Options o("microsnap bench map", args,
                  {"nodes", "arcs-per-node", "keyframes", "features", "repeat", "seed", "dir"});
  const int nodes = o.integer("nodes", 100000, 10, 10000000);
  const int arcsPerNode = o.integer("arcs-per-node", 20, 2, 1000);
  const int keyframes = o.integer("keyframes", 0, 0, 100000);
  const int features = o.integer("features", 300, 1, place::kMaxKeyframeFeatures);
  const int repeat = o.integer("repeat", 3, 1, 100);
  const auto seed = static_cast<std::uint64_t>(o.integer("seed", 1, 0, 1 << 30));
  const fs::path dir = o.text("dir", fs::temp_directory_path().string());
  if (!fs::is_directory(dir))
    throw UsageError("microsnap bench map: --dir " + dir.string() + " is not a folder");
  const std::string path =
      (dir / ("microsnap-bench-" + std::to_string(getpid()) + ".map")).string();

  const auto t0 = std::chrono::steady_clock::now();
  graph::ViewGraph g;
  buildSyntheticMap(g, nodes, arcsPerNode, seed);
  // Keyframes (if any) with a vocabulary of the pipeline's size.
  place::KeyframeMemory memory;
  buildSyntheticKeyframes(memory, keyframes, features, keyframes > 0 ? place::kDefaultWords : 0,
                          seed);
  const double build_s = secondsSince(t0);
  const std::string digest = graphDigest(g);

  MapInfo info;
  info.source = "microsnap bench map";
  std::vector<double> save, load;
  bool same = true;
  for (int r = 0; r < repeat; ++r) {
    const auto ts = std::chrono::steady_clock::now();
    saveMap(g, &memory, path, info);
    save.push_back(secondsSince(ts));
    graph::ViewGraph back;
    place::KeyframeMemory backMemory;
    const auto tl = std::chrono::steady_clock::now();
    loadMap(path, back, &backMemory);
    load.push_back(secondsSince(tl));
    same = same && graphDigest(back) == digest && backMemory.size() == memory.size() &&
           backMemory.vocabulary().size() == memory.vocabulary().size();
  }
  const auto bytes = fs::file_size(path);
  std::error_code ec;
  fs::remove(path, ec);

  std::printf(
      "map bench: %d nodes, %d arcs (%.1f per node), %d keyframes of %d features, %d words, "
      "seed %llu, %d repeats, in %s\n",
      g.nodeCount(), g.arcCount(), static_cast<double>(g.arcCount()) / g.nodeCount(), keyframes,
      features, memory.vocabulary().size(), static_cast<unsigned long long>(seed), repeat,
      dir.c_str());
  std::printf("%-12s %11s %11s %11s\n", "", "median", "min", "max");
  printRow("save", save);
  printRow("load", load);
  std::printf("%-12s %9.3f s (the synthetic graph, once)\n", "build", build_s);
  std::printf("%-12s %9.1f MB (%.1f bytes per arc)\n", "file", static_cast<double>(bytes) / 1e6,
              static_cast<double>(bytes) / std::max(1, g.arcCount()));
  std::printf(
      "%-12s %s %s\n", "digest", digest.c_str(),
      same ? "(every load gave the same)" : "(a load gave ANOTHER: the map is not the graph)");
  std::fflush(stdout);
  return same ? 0 : 1;
}

}  // namespace microsnap::app
