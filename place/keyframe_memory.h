// The keyframe memory beside the view graph: every few degrees of new view,
// one frame's U-SURF features (unit rays in its camera frame, Laplacian
// signs, 64-d descriptors) and the orientation the map gave it.  It is what a
// lost camera is localized against (place_recognizer.h), as a memory of
// reference images with their odometry.  Visual words (vocabulary.h) index it
// once the memory has a vocabulary.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <opencv2/core/mat.hpp>
#include <string>
#include <vector>

#include "place/vocabulary.h"

namespace microsnap::place {

struct Keyframe {
  std::int64_t frame = 0;  // the stream's frame index
  std::int64_t t_ns = 0;
  Eigen::Quaterniond cameraToWorld = Eigen::Quaterniond::Identity();  // in the map's frame
  std::vector<Eigen::Vector3f> rays;    // unit, camera frame (x right, y down, z forward)
  std::vector<std::int8_t> laplacians;  // +1 / -1, one per ray
  cv::Mat descriptors;                  // CV_32F, rays.size() rows of 64
  // The place (room) it was seen in, as the stage numbers them
  // (graph::MicrosnapshotStage::currentPlace); 0 without places.  Map files
  // do not keep it: a loaded keyframe is of place 0.
  std::int32_t place = 0;
};

// Bounds a keyframe is held to, from a stream or a file.
inline constexpr int kMaxKeyframeFeatures = 4096;
inline constexpr std::int64_t kMaxKeyframes = 1'000'000;

// The vocabulary a memory trains on itself: its size (seed 002's has 100
// words; more tell a room's places apart better) and k-means's seed.
inline constexpr int kDefaultWords = 256;
inline constexpr std::uint64_t kVocabularySeed = 12345;

struct KeyframeMemoryParams {
  double spacing_deg = 5.0;  // a frame is kept when no kept one looks within this of it
  int minFeatures = 30;      // frames with fewer features are not kept
  // The vocabulary is trained on the memory's own descriptors when it first
  // holds this many keyframes (0: never; a vocabulary can be given instead).
  int vocabularyAfter = 24;
};

class KeyframeMemory {
 public:
  explicit KeyframeMemory(KeyframeMemoryParams params = {});

  // Keeps the frame when it shows enough features and looks at least
  // spacing_deg (the angle between optical axes) away from every kept
  // keyframe of its place.  Returns whether it was kept.
  bool offer(Keyframe k);
  // Adds a keyframe as it is (a map being loaded): throws std::invalid_argument
  // naming the field when it breaks a bound above (sizes, unit rays, finite values).
  // Its words are computed with the memory's vocabulary, if any.
  void restore(Keyframe k);
  // The same with its words as they were computed (featureWords(), kept in
  // the map file), so that they need not be again: one per feature, each a
  // word of the vocabulary; none when the memory has no vocabulary.  Throws
  // std::invalid_argument naming the feature, adding nothing, when they are not.
  void restore(Keyframe k, std::vector<int> words);
  // A vocabulary for the memory (trained elsewhere, or loaded): every
  // keyframe's words are computed with it.
  void setVocabulary(Vocabulary v);

  [[nodiscard]] int size() const { return static_cast<int>(keyframes_.size()); }
  [[nodiscard]] const Keyframe& operator[](int i) const { return keyframes_[i]; }
  [[nodiscard]] const std::vector<Keyframe>& keyframes() const { return keyframes_; }
  [[nodiscard]] const Vocabulary& vocabulary() const { return vocabulary_; }
  // Keyframe i's visual words, tf-idf weighted and L2-normalised (empty
  // without a vocabulary).
  [[nodiscard]] const BowVector& words(int i) const {
    static const BowVector none;
    return vocabulary_.empty() ? none : words_[static_cast<std::size_t>(i)];
  }
  // Keyframe i's word of each feature, in the features' order (empty
  // without a vocabulary): what its bag of words is made of.
  [[nodiscard]] const std::vector<int>& featureWords(int i) const {
    static const std::vector<int> none;
    return vocabulary_.empty() ? none : featureWords_[i];
  }
  // The keyframes that hold word w (ascending).
  [[nodiscard]] const std::vector<int>& holders(int word) const { return inverted_[word]; }
  [[nodiscard]] const KeyframeMemoryParams& params() const { return params_; }

 private:
  void index(int i, std::vector<int> words);
  void reindex();

  KeyframeMemoryParams params_;
  std::vector<Keyframe> keyframes_;
  std::vector<Eigen::Vector3d> axes_;  // each keyframe's optical axis in the world
  Vocabulary vocabulary_;
  std::vector<std::vector<int>> featureWords_;
  std::vector<BowVector> words_;
  std::vector<std::vector<int>> inverted_;
};

// Why `k` cannot be a keyframe, or empty.
std::string problemWith(const Keyframe& k);

}  // namespace microsnap::place
