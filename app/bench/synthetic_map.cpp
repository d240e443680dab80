#include "app/bench/synthetic_map.h"

#include <algorithm>
#include <numbers>
#include <numeric>
#include <random>
#include <stdexcept>
#include <vector>

#include "graph/rotation.h"

namespace microsnap::app {

void buildSyntheticMap(graph::ViewGraph& g, int nodes, int arcsPerNode, std::uint64_t seed) {
  if (g.nodeCount() != 0) throw std::logic_error("buildSyntheticMap: the graph is not empty");
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> azimuth(-std::numbers::pi, std::numbers::pi);
  std::uniform_real_distribution<double> elevation(-0.7, 0.7);
  std::uniform_real_distribution<float> value(-0.25f, 0.25f);
  for (int i = 0; i < nodes; ++i) {
    graph::Descriptor d;
    for (float& v : d) v = value(rng);
    const features::Bearing b{azimuth(rng), elevation(rng)};
    const graph::Node n = g.addNode(d, i % 2 ? 1 : -1, b, i, 1000LL * i);
    if (i % 3 == 0) {
      g.observe(n, {b.azimuth_rad * 0.999, b.elevation_rad}, i + 1, 1000LL * i + 500);
    }
  }
  // Each node picks its partners among the next `window` ids, without repeats.
  const int partners = std::max(1, arcsPerNode / 2);
  const int window = 8 * partners;
  std::vector<int> offsets(static_cast<std::size_t>(window));
  for (int i = 0; i < nodes; ++i) {
    std::iota(offsets.begin(), offsets.end(), 1);
    for (int k = 0; k < partners; ++k) {  // the first `partners` steps of a shuffle
      std::uniform_int_distribution<int> pick(k, window - 1);
      std::swap(offsets[static_cast<std::size_t>(k)], offsets[static_cast<std::size_t>(pick(rng))]);
      const int j = i + offsets[static_cast<std::size_t>(k)];
      if (j >= nodes) continue;
      const graph::Node from = g.nodeFromId(i), to = g.nodeFromId(j);
      g.connect(from, to, graph::rotationBetween(g.bearing(from), g.bearing(to)), 1 + (i + j) % 4);
    }
  }
  for (int i = 1000; i < nodes; i += 1000) g.merge(g.nodeFromId(i - 1), g.nodeFromId(i));
}

void buildSyntheticKeyframes(place::KeyframeMemory& memory, int keyframes, int features, int words,
                             std::uint64_t seed) {
  if (memory.size() != 0)
    throw std::logic_error("buildSyntheticKeyframes: the memory is not empty");
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> normal;
  std::uniform_real_distribution<float> value(-0.25f, 0.25f);
  auto randomRows = [&](int rows) {
    cv::Mat m(rows, graph::kDescriptorLength, CV_32F);
    for (int r = 0; r < rows; ++r) {
      for (int c = 0; c < graph::kDescriptorLength; ++c) m.at<float>(r, c) = value(rng);
    }
    return m;
  };
  if (words > 0)
    memory.setVocabulary(place::Vocabulary(
        randomRows(words), std::vector<float>(static_cast<std::size_t>(words), 1.0f)));
  for (int i = 0; i < keyframes; ++i) {
    place::Keyframe k;
    k.frame = 10LL * i;
    k.t_ns = 400'000'000LL * i;
    k.cameraToWorld = Eigen::Quaterniond(Eigen::AngleAxisd(0.09 * i, Eigen::Vector3d::UnitY()));
    for (int f = 0; f < features; ++f) {
      k.rays.push_back(Eigen::Vector3f(normal(rng), normal(rng), normal(rng) + 4.0f).normalized());
      k.laplacians.push_back(f % 2 ? 1 : -1);
    }
    k.descriptors = randomRows(features);
    memory.restore(std::move(k));
  }
}

}  // namespace microsnap::app
