#include "app/cli/commands.h"
#include "app/pipeline/pipeline.h"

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
  // The pipeline's U-SURF, every keypoint kept: these commands measure the detector.
  const features::UsurfParams d = PipelineParams{}.usurf;
  const graph::ParamInfo& threshold =
      graph::findParam(pipelineParamTable(), "hessianThreshold")->info;
  features::UsurfParams p = d;
  p.hessianThreshold = o.real("threshold", d.hessianThreshold, threshold.min, threshold.max);
  p.nOctaves = o.integer("octaves", d.nOctaves, 1, 6);
  p.nOctaveLayers = o.integer("layers", d.nOctaveLayers, 1, 8);
  p.maxKeypoints = o.integer("max-keypoints", 0, 0, 1000000);
  p.initSampleStep = o.integer("sample-step", d.initSampleStep, 1, 8);
  return p;
}

}  // namespace microsnap::app
