#include <sstream>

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
  using U = features::UsurfParams;
  p.nOctaves = o.integer("octaves", d.nOctaves, 1, U::kMaxOctaves);
  p.nOctaveLayers = o.integer("layers", d.nOctaveLayers, 1, U::kMaxOctaveLayers);
  p.maxKeypoints = o.integer("max-keypoints", 0, 0, 1000000);
  p.initSampleStep = o.integer("sample-step", d.initSampleStep, 1, U::kMaxSampleStep);
  return p;
}

// The help's lines for these options, with the pipeline's U-SURF as defaults.
std::string usurfOptionsHelp() {
  using U = features::UsurfParams;
  const U d = PipelineParams{}.usurf;
  std::ostringstream o;
  o << "  --threshold T         hessianThreshold (" << d.hessianThreshold << ")\n"
    << "  --octaves N           nOctaves, 1.." << U::kMaxOctaves << " (" << d.nOctaves << ")\n"
    << "  --layers N            nOctaveLayers, 1.." << U::kMaxOctaveLayers << " ("
    << d.nOctaveLayers << ": filter sizes";
  for (int i = 0; i < d.nOctaveLayers + 2; ++i) o << (i ? ", " : " ") << 9 + 6 * i;
  o << " in octave 1)\n"
    << "  --max-keypoints N     keep the N strongest (0: all)\n"
    << "  --sample-step N       sampling step of the first octave, 1.." << U::kMaxSampleStep
    << " (" << d.initSampleStep << ")\n";
  return o.str();
}

}  // namespace microsnap::app
