#include "place/vocabulary.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/core.hpp>
#include <stdexcept>
#include <string>

namespace microsnap::place {

namespace {

constexpr int kDescriptorLength = 64;

cv::Mat squaredNorms(const cv::Mat& rows) {
  cv::Mat norms(rows.rows, 1, CV_32F);
  for (int r = 0; r < rows.rows; ++r)
    norms.at<float>(r) = static_cast<float>(rows.row(r).dot(rows.row(r)));
  return norms;
}

}  // namespace

Vocabulary::Vocabulary(cv::Mat centres, std::vector<float> idf)
    : centres_(std::move(centres)), idf_(std::move(idf)) {
  if (centres_.empty()) {
    if (!idf_.empty()) throw std::invalid_argument("vocabulary: idf weights without centres");
    return;
  }
  if (centres_.type() != CV_32F || centres_.cols != kDescriptorLength) {
    throw std::invalid_argument("vocabulary: centres are not 64-d float rows");
  }
  if (centres_.rows > kMaxWords) {
    throw std::invalid_argument("vocabulary: " + std::to_string(centres_.rows) +
                                " words, at most " + std::to_string(kMaxWords));
  }
  if (static_cast<int>(idf_.size()) != centres_.rows) {
    throw std::invalid_argument("vocabulary: " + std::to_string(idf_.size()) + " idf weights for " +
                                std::to_string(centres_.rows) + " words");
  }
  if (!cv::checkRange(centres_, true, nullptr, -1.0, 1.0)) {
    throw std::invalid_argument("vocabulary: a centre value is not finite within [-1, 1]");
  }
  for (std::size_t w = 0; w < idf_.size(); ++w) {
    if (!(idf_[w] >= 0.0f && idf_[w] <= 64.0f)) {
      throw std::invalid_argument("vocabulary: word " + std::to_string(w) +
                                  "'s idf is not within [0, 64]");
    }
  }
  centres_ = centres_.clone();  // continuous, owned
  centreNorms_ = squaredNorms(centres_);
}

Vocabulary Vocabulary::train(const std::vector<cv::Mat>& documents, int words, std::uint64_t seed) {
  int total = 0;
  for (const cv::Mat& d : documents) total += d.rows;
  if (total == 0 || words <= 0) return {};
  // A spread sample: every stride-th descriptor, so that every document counts.
  const int stride = std::max(1, (total + kMaxTrainingDescriptors - 1) / kMaxTrainingDescriptors);
  cv::Mat sample;
  int k = 0;
  for (const cv::Mat& d : documents) {
    for (int r = 0; r < d.rows; ++r, ++k) {
      if (k % stride == 0) sample.push_back(d.row(r));
    }
  }
  words = std::min({words, sample.rows, kMaxWords});
  cv::Mat labels, centres;
  // cv::kmeans draws from the calling thread's generator: seeded here, and
  // put back afterwards, so training is repeatable and leaves no trace.
  cv::RNG& rng = cv::theRNG();
  const cv::RNG saved = rng;
  rng.state = seed ? seed : 1;
  cv::kmeans(sample, words, labels,
             cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, kTrainingIterations, 1e-4), 1,
             cv::KMEANS_PP_CENTERS, centres);
  rng = saved;
  // idf from the documents: log(N / documents holding the word), 0 for a
  // word that is everywhere (it tells no place from another).
  Vocabulary v(centres, std::vector<float>(centres.rows, 0.0f));
  std::vector<int> holding(centres.rows, 0);
  std::vector<char> seen(centres.rows);
  for (const cv::Mat& d : documents) {
    std::fill(seen.begin(), seen.end(), 0);
    for (int w : v.quantize(d)) seen[w] = 1;
    for (int w = 0; w < centres.rows; ++w) holding[w] += seen[w];
  }
  const double n = static_cast<double>(documents.size());
  for (int w = 0; w < centres.rows; ++w) {
    v.idf_[w] = static_cast<float>(std::log(n / std::max(1, holding[w])));
  }
  return v;
}

std::vector<int> Vocabulary::quantize(const cv::Mat& descriptors) const {
  std::vector<int> out(descriptors.rows, 0);
  if (empty() || descriptors.empty()) return out;
  CV_Assert(descriptors.type() == CV_32F && descriptors.cols == kDescriptorLength);
  // |d - c|^2 = |d|^2 - 2 d.c + |c|^2: the nearest centre maximises
  // d.c - |c|^2 / 2, one matrix product for all.
  cv::Mat dots;
  cv::gemm(descriptors, centres_, 1.0, cv::noArray(), 0.0, dots, cv::GEMM_2_T);
  for (int r = 0; r < dots.rows; ++r) {
    const float* row = dots.ptr<float>(r);
    const float* norms = centreNorms_.ptr<float>();
    float best = -std::numeric_limits<float>::infinity();
    for (int w = 0; w < dots.cols; ++w) {
      const float score = row[w] - 0.5f * norms[w];
      if (score > best) {
        best = score;
        out[r] = w;
      }
    }
  }
  return out;
}

BowVector Vocabulary::bag(const std::vector<int>& words) const {
  BowVector out;
  if (empty() || words.empty()) return out;
  std::vector<int> sorted = words;
  std::sort(sorted.begin(), sorted.end());
  for (std::size_t i = 0; i < sorted.size();) {
    std::size_t j = i;
    while (j < sorted.size() && sorted[j] == sorted[i]) ++j;
    const float weight = static_cast<float>(j - i) * idf_[sorted[i]];
    if (weight > 0.0f) out.emplace_back(sorted[i], weight);
    i = j;
  }
  double norm = 0;
  for (const auto& [w, x] : out) norm += static_cast<double>(x) * x;
  if (norm > 0) {
    const float scale = static_cast<float>(1.0 / std::sqrt(norm));
    for (auto& [w, x] : out) x *= scale;
  }
  return out;
}

double similarity(const BowVector& a, const BowVector& b) {
  double s = 0;
  auto i = a.begin(), j = b.begin();
  while (i != a.end() && j != b.end()) {
    if (i->first < j->first) {
      ++i;
    } else if (j->first < i->first) {
      ++j;
    } else {
      s += static_cast<double>(i->second) * j->second;
      ++i;
      ++j;
    }
  }
  return s;
}

}  // namespace microsnap::place
