// Visual words for U-SURF descriptors: k-means centres (OpenCV's cv::kmeans,
// k-means++ seeding from a fixed seed, so a vocabulary trained twice on the
// same descriptors is the same) with an inverse document frequency per word.
// A frame's descriptors become a bag of words, tf-idf weighted and
// L2-normalised; two bags compare by their dot product (cosine similarity).
#pragma once

#include <cstdint>
#include <opencv2/core/mat.hpp>
#include <utility>
#include <vector>

namespace microsnap::place {

// (word, weight), ascending by word, L2-normalised.
using BowVector = std::vector<std::pair<int, float>>;

inline constexpr int kMaxWords = 65536;
// k-means is trained on at most this many descriptors (a spread sample),
// for at most kTrainingIterations rounds: training runs on the processing
// thread when the memory first has enough keyframes, and 24 keyframes' 7200
// descriptors for 20 rounds held it 1 to 2 s; this many, for this few, a
// fifth of that.
inline constexpr int kMaxTrainingDescriptors = 4000;
inline constexpr int kTrainingIterations = 10;

class Vocabulary {
 public:
  Vocabulary() = default;  // empty: no words
  // Centres (CV_32F, one 64-d row per word) and their idf weights; throws
  // std::invalid_argument naming what is wrong (sizes, finite values).
  Vocabulary(cv::Mat centres, std::vector<float> idf);

  // Trains `words` words on the descriptors of `documents` (one CV_32F matrix
  // per keyframe), idf = log(documents / documents holding the word).  Fewer
  // descriptors than words: as many words as descriptors.
  static Vocabulary train(const std::vector<cv::Mat>& documents, int words, std::uint64_t seed);

  [[nodiscard]] bool empty() const { return centres_.empty(); }
  [[nodiscard]] int size() const { return centres_.rows; }
  [[nodiscard]] const cv::Mat& centres() const { return centres_; }
  [[nodiscard]] const std::vector<float>& idf() const { return idf_; }

  // The nearest word of every row of `descriptors` (CV_32F, 64 columns).
  [[nodiscard]] std::vector<int> quantize(const cv::Mat& descriptors) const;
  // Term frequency times idf over these words, L2-normalised.
  [[nodiscard]] BowVector bag(const std::vector<int>& words) const;

 private:
  cv::Mat centres_;
  cv::Mat centreNorms_;  // squared norms, for the nearest-centre search
  std::vector<float> idf_;
};

// Cosine similarity of two normalised bags.
double similarity(const BowVector& a, const BowVector& b);

}  // namespace microsnap::place
