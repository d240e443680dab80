// Decoded stream items, as hostile as their types allow, into the stream
// processor and the pipeline: hellos with any numbers (a decoder bypassed),
// gyro batches with any times and rates, frames with any capture times and
// bytes (small valid JPEG/PNG images of the hello's size, cut or damaged, or
// raw bytes).  The decoders stop at the wire; this is what runs after them,
// where a gyro time bomb once grew memory without bound.  It must never crash,
// hang, allocate without bound or let the tracker's queue grow past its cap.
#include <fuzzer/FuzzedDataProvider.h>

#include <cstdint>
#include <cstdlib>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "app/stream/stream_processor.h"
#include "graph/orientation_tracker.h"

namespace {

using namespace microsnap;

// Doubles as the fuzzer likes them: mostly plausible, sometimes anything at all.
double aDouble(FuzzedDataProvider& in, double lo, double hi) {
  switch (in.ConsumeIntegralInRange<int>(0, 3)) {
    case 0:
      return in.ConsumeFloatingPoint<double>();  // any finite value
    case 1: {
      const double special[] = {std::numeric_limits<double>::quiet_NaN(),
                                std::numeric_limits<double>::infinity(),
                                -0.0,
                                4.9e-324,
                                1e300,
                                -1e300};
      return special[in.ConsumeIntegralInRange<int>(0, 5)];
    }
    default:
      return in.ConsumeFloatingPointInRange<double>(lo, hi);
  }
}

std::int64_t aTime(FuzzedDataProvider& in, std::int64_t& clock_ns) {
  if (in.ConsumeBool()) return in.ConsumeIntegral<std::int64_t>();  // anything
  clock_ns += in.ConsumeIntegralInRange<std::int64_t>(-50'000'000, 2'000'000'000);
  return clock_ns;
}

net::HelloItem hello(FuzzedDataProvider& in, std::int64_t clock_ns) {
  net::Hello h;
  // Small cameras keep a run short; the size bounds are the pipeline's to check.
  h.width = static_cast<std::uint16_t>(in.ConsumeIntegralInRange<int>(0, 96));
  h.height = static_cast<std::uint16_t>(in.ConsumeIntegralInRange<int>(0, 72));
  if (in.ConsumeIntegralInRange<int>(0, 15) == 0) h.width = h.height = 65535;
  h.fx = aDouble(in, 10, 200);
  h.fy = in.ConsumeBool() ? h.fx : aDouble(in, 10, 200);
  h.cx = aDouble(in, 0, 96);
  h.cy = aDouble(in, 0, 72);
  h.radtan = in.ConsumeBool();
  for (double& d : h.distortion) d = h.radtan ? aDouble(in, -0.5, 0.5) : 0.0;
  h.frameRate_hz = aDouble(in, 0, 60);
  h.gyroRate_hz = aDouble(in, 0, 400);
  h.origin_ns = in.ConsumeBool() ? clock_ns : in.ConsumeIntegral<std::int64_t>();
  h.name = "fuzz";
  return {h, "fuzz"};
}

net::GyroItem gyro(FuzzedDataProvider& in, std::int64_t& clock_ns) {
  net::GyroItem g;
  const int n = in.ConsumeIntegralInRange<int>(1, 41);
  for (int i = 0; i < n; ++i) {
    net::GyroReading r;
    r.t_ns = aTime(in, clock_ns);
    for (double& w : r.rate_rad_s) w = aDouble(in, -5, 5);
    g.readings.push_back(r);
  }
  return g;
}

net::FrameItem frame(FuzzedDataProvider& in, const net::Hello* h, std::int64_t& clock_ns,
                     std::uint32_t id) {
  net::FrameItem f;
  f.frameId = id;
  f.capture_ns = aTime(in, clock_ns);
  f.source = "fuzz";
  const int kind = in.ConsumeIntegralInRange<int>(0, 3);
  if (kind == 0 || !h || h->width == 0 || h->height == 0 || h->width > 96 || h->height > 72) {
    f.bytes = in.ConsumeBytes<std::uint8_t>(in.ConsumeIntegralInRange<std::size_t>(0, 4096));
    return f;
  }
  cv::Mat m(h->height, h->width, CV_8UC1);
  cv::randu(m, in.ConsumeIntegralInRange<int>(0, 128), 255);
  cv::imencode(kind == 3 ? ".png" : ".jpg", m, f.bytes);
  if (kind == 2 && !f.bytes.empty()) {  // damaged: cut, or bytes overwritten
    if (in.ConsumeBool()) {
      f.bytes.resize(in.ConsumeIntegralInRange<std::size_t>(0, f.bytes.size()));
    } else {
      for (int k = in.ConsumeIntegralInRange<int>(1, 8); k > 0 && !f.bytes.empty(); --k) {
        f.bytes[in.ConsumeIntegralInRange<std::size_t>(0, f.bytes.size() - 1)] =
            in.ConsumeIntegral<std::uint8_t>();
      }
    }
  }
  return f;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  app::PipelineParams params;
  params.usurf.maxKeypoints = 50;
  app::StreamProcessor processor(params, app::TargetPlan{}, {}, {});
  std::int64_t clock_ns = 1'000'000'000;
  std::uint32_t frameId = 0;
  for (int items = 0; items < 64 && in.remaining_bytes() > 0; ++items) {
    switch (in.ConsumeIntegralInRange<int>(0, 7)) {
      case 0:
        processor.consume(hello(in, clock_ns));
        break;
      case 1:
      case 2:
      case 3:
        processor.consume(gyro(in, clock_ns));
        break;
      case 4:
        processor.requestTarget(in.ConsumeIntegralInRange<int>(-1, 40));
        break;
      default: {
        const net::Hello* h = processor.hello() ? &*processor.hello() : nullptr;
        processor.consume(frame(in, h, clock_ns, frameId++));
        break;
      }
    }
  }
  if (const app::Pipeline* p = processor.pipeline()) {
    (void)processor.summaryMembers();
    // The tracker integrates what no frame asks for instead of keeping it.
    if (p->gyroPending() > graph::OrientationTracker::kMaxPending) std::abort();
  }
  processor.consume(net::EndItem{"fuzz"});
  return 0;
}
