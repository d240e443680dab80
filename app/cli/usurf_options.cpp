#include "app/cli/commands.h"

namespace microsnap::app {

#ifndef MICROSNAP_ASSETS_DIR
#error "MICROSNAP_ASSETS_DIR must name the assets/ folder"
#endif

std::string bundledPanoramaPath() {
  return std::string(MICROSNAP_ASSETS_DIR) + "/pannellum/examplepano_4096x2048.jpg";
}

const std::set<std::string> kUsurfOptions = {"threshold", "octaves", "layers", "max-keypoints",
                                             "sample-step"};

features::UsurfParams usurfParamsFrom(const Options& o) {
  features::UsurfParams p;
  p.hessianThreshold = o.real("threshold", 1000.0, 0.0, 1e9);
  p.nOctaves = o.integer("octaves", 3, 1, 6);
  p.nOctaveLayers = o.integer("layers", 2, 1, 8);
  p.maxKeypoints = o.integer("max-keypoints", 0, 0, 1000000);
  p.initSampleStep = o.integer("sample-step", 1, 1, 8);
  return p;
}

}  // namespace microsnap::app
