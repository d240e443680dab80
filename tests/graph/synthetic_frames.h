// Synthetic frames for the microsnapshot stage's tests: features at random
// pixels with random unit descriptors, and the FrameInput a camera would
// hand the stage for them.
#pragma once

#include <opencv2/core.hpp>
#include <random>
#include <vector>

#include "graph/microsnapshot.h"

namespace microsnap::graph::synthetic {

// A feature: where it is in the image and its (random, unit) descriptor.
struct Synthetic {
  cv::Point2f pt;
  std::vector<float> descriptor;
};

inline std::vector<Synthetic> makeFeatures(int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> x(40, 600), y(40, 440);
  std::normal_distribution<float> g(0, 1);
  std::vector<Synthetic> out;
  for (int i = 0; i < n; ++i) {
    Synthetic s{{x(rng), y(rng)}, std::vector<float>(64)};
    float norm = 0;
    for (float& v : s.descriptor) {
      v = g(rng);
      norm += v * v;
    }
    for (float& v : s.descriptor) v /= std::sqrt(norm);
    out.push_back(s);
  }
  return out;
}

inline FrameInput frame(FrameIndex k, const std::vector<Synthetic>& visible,
                        const features::Orientation& o = {}) {
  FrameInput in;
  in.frame = k;
  in.t_ns = k * 41'666'667;
  in.cameraToWorld = features::cameraToWorld(o);
  in.descriptors.create(static_cast<int>(visible.size()), 64, CV_32F);
  for (std::size_t i = 0; i < visible.size(); ++i) {
    in.keypoints.emplace_back(visible[i].pt, 20.0f, -1.0f, 5000.0f - static_cast<float>(i), 0, 1);
    std::copy(visible[i].descriptor.begin(), visible[i].descriptor.end(),
              in.descriptors.ptr<float>(static_cast<int>(i)));
  }
  return in;
}

}  // namespace microsnap::graph::synthetic
