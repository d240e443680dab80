#include "usurf.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "descriptor.h"

namespace microsnap::features {

namespace {

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("UsurfParams: " + what);
}

std::string describeType(const cv::Mat& m) {
  return cv::typeToString(m.type()) + " (" + std::to_string(m.cols) + "x" + std::to_string(m.rows) +
         ")";
}

// Strongest first; ties broken by position so the order never depends on the
// order the octaves were scanned in.
bool stronger(const cv::KeyPoint& a, const cv::KeyPoint& b) {
  if (a.response != b.response) return a.response > b.response;
  if (a.pt.y != b.pt.y) return a.pt.y < b.pt.y;
  if (a.pt.x != b.pt.x) return a.pt.x < b.pt.x;
  return a.size < b.size;
}

}  // namespace

void UsurfParams::validate() const {
  require(std::isfinite(hessianThreshold) && hessianThreshold >= 0.0,
          "hessianThreshold must be a finite number >= 0, got " + std::to_string(hessianThreshold));
  require(nOctaves >= 1 && nOctaves <= kMaxOctaves, "nOctaves must be in 1.." +
                                                        std::to_string(kMaxOctaves) + ", got " +
                                                        std::to_string(nOctaves));
  require(nOctaveLayers >= 1 && nOctaveLayers <= kMaxOctaveLayers,
          "nOctaveLayers must be in 1.." + std::to_string(kMaxOctaveLayers) + ", got " +
              std::to_string(nOctaveLayers));
  require(maxKeypoints >= 0,
          "maxKeypoints must be >= 0 (0 keeps all), got " + std::to_string(maxKeypoints));
  require(initSampleStep >= 1 && initSampleStep <= kMaxSampleStep,
          "initSampleStep must be in 1.." + std::to_string(kMaxSampleStep) + ", got " +
              std::to_string(initSampleStep));
}

std::string UsurfParams::toString() const {
  std::ostringstream s;
  s << "hessianThreshold=" << hessianThreshold << " nOctaves=" << nOctaves
    << " nOctaveLayers=" << nOctaveLayers << " extended=" << (extended ? "true" : "false")
    << " maxKeypoints=" << maxKeypoints << " initSampleStep=" << initSampleStep;
  return s.str();
}

Usurf::Usurf(const UsurfParams& params) {
  setParams(params);
}

cv::Ptr<Usurf> Usurf::create(const UsurfParams& params) {
  return cv::makePtr<Usurf>(params);
}

void Usurf::setParams(const UsurfParams& params) {
  params.validate();
  params_ = params;
}

int Usurf::descriptorSize() const {
  return descriptorLength(params_.extended);
}

void Usurf::detectAndCompute(cv::InputArray imageArg, cv::InputArray maskArg,
                             std::vector<cv::KeyPoint>& keypoints, cv::OutputArray descriptors,
                             bool useProvidedKeypoints) {
  const cv::Mat image = imageArg.getMat();
  const cv::Mat mask = maskArg.getMat();
  if (!image.empty() && image.type() != CV_8UC1) {
    throw std::invalid_argument("Usurf: the image must be 8-bit single-channel (CV_8UC1), got " +
                                describeType(image));
  }
  if (!mask.empty() && (mask.type() != CV_8UC1 || mask.size() != image.size())) {
    throw std::invalid_argument("Usurf: the mask must be CV_8UC1 of the image's size " +
                                describeType(image) + ", got " + describeType(mask));
  }
  if (!useProvidedKeypoints) keypoints.clear();
  if (image.empty()) {
    if (descriptors.needed()) descriptors.release();
    keypoints.clear();
    return;
  }

  integral_.compute(image);
  if (!useProvidedKeypoints) {
    const DetectorSettings settings{static_cast<float>(params_.hessianThreshold), params_.nOctaves,
                                    params_.nOctaveLayers, params_.initSampleStep};
    detector_.detect(integral_, settings, keypoints);
    if (!mask.empty()) {
      std::erase_if(keypoints, [&](const cv::KeyPoint& kp) {
        const int x = std::clamp(static_cast<int>(std::lround(kp.pt.x)), 0, mask.cols - 1);
        const int y = std::clamp(static_cast<int>(std::lround(kp.pt.y)), 0, mask.rows - 1);
        return mask.at<std::uint8_t>(y, x) == 0;
      });
    }
    const auto keep = params_.maxKeypoints > 0
                          ? std::min<std::size_t>(keypoints.size(), params_.maxKeypoints)
                          : keypoints.size();
    // Only the survivors of the cap are sorted and described.
    std::partial_sort(keypoints.begin(), keypoints.begin() + static_cast<std::ptrdiff_t>(keep),
                      keypoints.end(), stronger);
    keypoints.resize(keep);
  }
  if (descriptors.needed()) {
    descriptors.create(static_cast<int>(keypoints.size()), descriptorSize(), CV_32F);
    cv::Mat out = descriptors.getMat();
    computeUprightDescriptors(integral_, keypoints, params_.extended, out);
  }
}

}  // namespace microsnap::features
