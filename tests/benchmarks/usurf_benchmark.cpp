// Hot functions of U-SURF on a real 640x480 view.  Run:
//   build/tests/benchmarks/microsnap_benchmarks
#include <benchmark/benchmark.h>

#include "app/simulation/panorama_camera.h"
#include "features/descriptor.h"
#include "features/detector.h"
#include "features/usurf.h"

namespace {

using namespace microsnap;

const cv::Mat& view() {
  static const cv::Mat v =
      app::PanoramaCamera::load(MICROSNAP_BENCH_PANORAMA,
                                features::PinholeCamera::fromHorizontalFov(640, 480, 60.0))
          .render(features::Orientation::fromDegrees(0, 0));
  return v;
}

features::UsurfParams targetParams() {
  features::UsurfParams p;
  p.hessianThreshold = 1000;
  p.nOctaveLayers = 2;
  return p;
}

void BM_IntegralImage(benchmark::State& state) {
  features::IntegralImage ii;
  for (auto _ : state) {
    ii.compute(view());
    benchmark::DoNotOptimize(ii.data());
  }
}
BENCHMARK(BM_IntegralImage)->Unit(benchmark::kMicrosecond);

void BM_HessianRow(benchmark::State& state) {
  features::IntegralImage ii;
  ii.compute(view());
  const auto f = features::HessianFilter::ofSize(static_cast<int>(state.range(0)));
  const int step = static_cast<int>(state.range(1));
  features::SampledTable table;
  table.assign(ii, step);
  const auto k = features::RowKernel::of(f, table);
  std::vector<float> out(640);
  const int j0 = (f.half() + step - 1) / step, j1 = (639 - f.half()) / step + 1;
  for (auto _ : state) {
    features::hessianDeterminantRow(table.at(240, 0), k, j0, j1, out.data());
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * (j1 - j0));
}
BENCHMARK(BM_HessianRow)->Args({9, 1})->Args({27, 1})->Args({15, 2})->Args({27, 4});

void BM_Detect(benchmark::State& state) {
  features::IntegralImage ii;
  ii.compute(view());
  features::FastHessianDetector detector;
  const auto p = targetParams();
  const features::DetectorSettings s{static_cast<float>(p.hessianThreshold), p.nOctaves,
                                     p.nOctaveLayers, p.initSampleStep};
  std::vector<cv::KeyPoint> kps;
  for (auto _ : state) {
    detector.detect(ii, s, kps);
    benchmark::DoNotOptimize(kps.data());
  }
  state.counters["keypoints"] = static_cast<double>(kps.size());
}
BENCHMARK(BM_Detect)->Unit(benchmark::kMillisecond);

void BM_Descriptors(benchmark::State& state) {
  features::Usurf usurf(targetParams());
  std::vector<cv::KeyPoint> kps;
  usurf.detect(view(), kps);
  features::IntegralImage ii;
  ii.compute(view());
  cv::Mat d;
  for (auto _ : state) {
    features::computeUprightDescriptors(ii, kps, false, d);
    benchmark::DoNotOptimize(d.data);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<long>(kps.size()));
}
BENCHMARK(BM_Descriptors)->Unit(benchmark::kMillisecond);

void BM_DetectAndCompute(benchmark::State& state) {
  auto p = targetParams();
  p.maxKeypoints = static_cast<int>(state.range(0));
  features::Usurf usurf(p);
  std::vector<cv::KeyPoint> kps;
  cv::Mat d;
  for (auto _ : state) {
    usurf.detectAndCompute(view(), cv::noArray(), kps, d);
    benchmark::DoNotOptimize(d.data);
  }
  state.counters["keypoints"] = static_cast<double>(kps.size());
}
BENCHMARK(BM_DetectAndCompute)->Arg(0)->Arg(50)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
