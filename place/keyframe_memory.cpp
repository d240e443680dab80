#include "place/keyframe_memory.h"

#include <cmath>
#include <opencv2/core.hpp>
#include <stdexcept>
#include <string>
#include <utility>

namespace microsnap::place {

namespace {

Eigen::Vector3d opticalAxis(const Eigen::Quaterniond& cameraToWorld) {
  return cameraToWorld * Eigen::Vector3d::UnitZ();
}

}  // namespace

std::string problemWith(const Keyframe& k) {
  const auto n = k.rays.size();
  if (n > static_cast<std::size_t>(kMaxKeyframeFeatures)) {
    return std::to_string(n) + " features, at most " + std::to_string(kMaxKeyframeFeatures);
  }
  if (k.laplacians.size() != n) return "laplacians do not match the rays in number";
  if (static_cast<std::size_t>(k.descriptors.rows) != n ||
      (n > 0 && (k.descriptors.cols != 64 || k.descriptors.type() != CV_32F))) {
    return "descriptors are not one 64-d float row per ray";
  }
  const Eigen::Vector4d q = k.cameraToWorld.coeffs();
  if (!q.allFinite() || std::abs(q.norm() - 1.0) > 1e-6)
    return "orientation is not a unit quaternion";
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3f& r = k.rays[i];
    if (!r.allFinite() || std::abs(r.norm() - 1.0f) > 1e-4f) {
      return "ray " + std::to_string(i) + " is not a unit vector";
    }
    if (k.laplacians[i] != 1 && k.laplacians[i] != -1 && k.laplacians[i] != 0) {
      return "laplacian " + std::to_string(i) + " is not -1, 0 or 1";
    }
  }
  if (n > 0 && !cv::checkRange(k.descriptors, true, nullptr, -1.0, 1.0)) {
    return "a descriptor value is not finite within [-1, 1]";
  }
  return {};
}

KeyframeMemory::KeyframeMemory(KeyframeMemoryParams params) : params_(params) {}

bool KeyframeMemory::offer(Keyframe k) {
  if (static_cast<int>(k.rays.size()) < params_.minFeatures) return false;
  if (size() >= kMaxKeyframes) return false;
  const Eigen::Vector3d axis = opticalAxis(k.cameraToWorld);
  const double cosSpacing = std::cos(params_.spacing_deg * M_PI / 180.0);
  // Spacing counts within a place: another room seen the same way is new view.
  for (std::size_t i = 0; i < axes_.size(); ++i) {
    if (keyframes_[i].place == k.place && axes_[i].dot(axis) > cosSpacing) return false;
  }
  if (const std::string why = problemWith(k); !why.empty()) {
    throw std::invalid_argument("keyframe of frame " + std::to_string(k.frame) + ": " + why);
  }
  keyframes_.push_back(std::move(k));
  axes_.push_back(axis);
  if (!vocabulary_.empty()) {
    index(size() - 1, vocabulary_.quantize(keyframes_.back().descriptors));
  } else if (params_.vocabularyAfter > 0 && size() >= params_.vocabularyAfter) {
    std::vector<cv::Mat> documents;
    documents.reserve(keyframes_.size());
    for (const Keyframe& kf : keyframes_) documents.push_back(kf.descriptors);
    setVocabulary(Vocabulary::train(documents, kDefaultWords, kVocabularySeed));
  }
  return true;
}

void KeyframeMemory::restore(Keyframe k) {
  std::vector<int> words = vocabulary_.quantize(k.descriptors);
  if (vocabulary_.empty()) words.clear();
  restore(std::move(k), std::move(words));
}

void KeyframeMemory::restore(Keyframe k, std::vector<int> words) {
  if (size() >= kMaxKeyframes) {
    throw std::invalid_argument("more than " + std::to_string(kMaxKeyframes) + " keyframes");
  }
  if (const std::string why = problemWith(k); !why.empty()) throw std::invalid_argument(why);
  if (vocabulary_.empty()) {
    if (!words.empty()) {
      throw std::invalid_argument("words: " + std::to_string(words.size()) +
                                  " given, and the memory has no vocabulary");
    }
  } else {
    if (words.size() != k.rays.size()) {
      throw std::invalid_argument("words: " + std::to_string(words.size()) + " for " +
                                  std::to_string(k.rays.size()) + " features");
    }
    for (std::size_t f = 0; f < words.size(); ++f) {
      if (words[f] < 0 || words[f] >= vocabulary_.size()) {
        throw std::invalid_argument("words: feature " + std::to_string(f) + "'s word " +
                                    std::to_string(words[f]) + " is not within 0.." +
                                    std::to_string(vocabulary_.size() - 1));
      }
    }
  }
  axes_.push_back(opticalAxis(k.cameraToWorld));
  keyframes_.push_back(std::move(k));
  if (!vocabulary_.empty()) index(size() - 1, std::move(words));
}

void KeyframeMemory::setVocabulary(Vocabulary v) {
  vocabulary_ = std::move(v);
  reindex();
}

void KeyframeMemory::index(int i, std::vector<int> words) {
  BowVector bag = vocabulary_.bag(words);
  for (const auto& [w, x] : bag) inverted_[w].push_back(i);
  featureWords_.push_back(std::move(words));
  words_.push_back(std::move(bag));
}

void KeyframeMemory::reindex() {
  featureWords_.clear();
  words_.clear();
  inverted_.assign(vocabulary_.size(), {});
  if (vocabulary_.empty()) return;
  featureWords_.reserve(keyframes_.size());
  words_.reserve(keyframes_.size());
  for (int i = 0; i < size(); ++i) index(i, vocabulary_.quantize(keyframes_[i].descriptors));
}

}  // namespace microsnap::place
