// U-SURF on real views of the bundled panorama, 9 degrees apart in yaw: the
// exact rotation homography says where every keypoint must reappear.
#include <gtest/gtest.h>

#include "app/bench/feature_quality.h"
#include "features/usurf.h"
#include "test_images.h"
#include "test_panorama.h"

namespace microsnap::features {
namespace {

struct Sweep {
  app::PairQuality quality;
  double medianKeypoints = 0;
};

Sweep sweep(double pitch_deg, int views) {
  UsurfParams p;
  p.hessianThreshold = 1000;
  p.nOctaveLayers = 2;
  Usurf usurf(p);
  const auto& pano = test::bundledPanorama();
  std::vector<app::ViewFeatures> found(views);
  std::vector<Orientation> poses;
  std::vector<double> counts;
  for (int i = 0; i < views; ++i) {
    poses.push_back(Orientation::fromDegrees(i * 9.0, pitch_deg));
    usurf.detectAndCompute(pano.render(poses.back()), cv::noArray(), found[i].keypoints,
                           found[i].descriptors);
    counts.push_back(static_cast<double>(found[i].keypoints.size()));
  }
  Sweep s;
  for (int i = 0; i + 1 < views; ++i) {
    s.quality += app::evaluatePair(found[i], found[i + 1],
                                   rotationHomography(pano.camera(), poses[i], poses[i + 1]),
                                   cv::Size(640, 480), cv::NORM_L2);
  }
  std::sort(counts.begin(), counts.end());
  s.medianKeypoints = counts[counts.size() / 2];
  return s;
}

TEST(Repeatability, NineDegreeYawSteps) {
  for (const double pitch : {0.0, -15.0}) {
    const Sweep s = sweep(pitch, 12);
    std::printf(
        "[ figure   ] pitch %5.1f deg: repeatability %.3f (%d of %d mapped keypoints), "
        "match precision %.3f (%d of %d ratio-0.7 matches), median %g keypoints\n",
        pitch, s.quality.repeatability(), s.quality.repeated, s.quality.mappedInside,
        s.quality.precision(), s.quality.correctMatches, s.quality.matches, s.medianKeypoints);
    EXPECT_GT(s.quality.mappedInside, 1000);
    EXPECT_GE(s.quality.repeatability(), 0.75);
    EXPECT_GE(s.quality.precision(), 0.9);
  }
}

}  // namespace
}  // namespace microsnap::features
