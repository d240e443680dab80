// A recording's files, any bytes, replayed: cam0/sensor.yaml, cam0/data.csv,
// imu0/sensor.yaml, imu0/data.csv and up to three images are written to a
// scratch folder from the input, opened as `microsnap replay` opens them and
// every frame and reading goes through the stream processor.  The parsers'
// own target (fuzz_recording_csv) stops at the text; the bombs of rate_hz
// 1e300 and a row at 9e18 ns lived past it.  Unusable recordings are refused
// with RecordingError; nothing may crash, hang or allocate without bound.
#include <fuzzer/FuzzedDataProvider.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "app/recording/recording.h"
#include "app/stream/stream_processor.h"

namespace {

namespace fs = std::filesystem;
using namespace microsnap;

const fs::path& scratch() {
  static const fs::path dir = [] {
    const fs::path shm = "/dev/shm";
    const fs::path base = fs::is_directory(shm) ? shm : fs::temp_directory_path();
    return base / ("microsnap_fuzz_replay_" + std::to_string(::getpid()));
  }();
  return dir;
}

void write(const fs::path& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(bytes.data(), static_cast<long>(bytes.size()));
}

// The recording's items in time order, as RecordingItems hands them to replay.
void replay(const app::Recording& r, app::StreamProcessor& p) {
  if (r.frames().empty()) return;  // `microsnap replay` stops here too (exit 1)
  p.consume(net::HelloItem{app::helloOf(r), r.root()});
  std::size_t g = 0;
  for (std::size_t i = 0; i < r.frames().size(); ++i) {
    net::GyroItem batch;
    for (; g < r.gyro().size() && r.gyro()[g].t_ns <= r.frames()[i].t_ns; ++g) {
      const Eigen::Vector3d& w = r.gyro()[g].rate_rad_s;
      batch.readings.push_back({r.gyro()[g].t_ns, {w.x(), w.y(), w.z()}});
    }
    if (!batch.readings.empty()) p.consume(std::move(batch));
    std::string error;
    if (auto bytes = r.readFrame(i, &error)) {
      p.consume(net::FrameItem{static_cast<std::uint32_t>(i), r.frames()[i].t_ns, std::move(*bytes),
                               r.frames()[i].file});
    }
  }
  p.consume(net::EndItem{"end of recording"});
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  const fs::path root = scratch();
  fs::remove_all(root);
  fs::create_directories(root / "cam0" / "data");
  fs::create_directories(root / "imu0");
  write(root / "cam0" / "sensor.yaml", in.ConsumeRandomLengthString(2048));
  write(root / "cam0" / "data.csv", in.ConsumeRandomLengthString(4096));
  if (in.ConsumeBool()) write(root / "imu0" / "sensor.yaml", in.ConsumeRandomLengthString(1024));
  if (in.ConsumeBool()) write(root / "imu0" / "data.csv", in.ConsumeRandomLengthString(8192));
  // Images named as the csv names them, most often: the seed's rows use 1.png, 2.png, 3.png.
  for (int i = 1; i <= 3 && in.remaining_bytes() > 0; ++i) {
    write(root / "cam0" / "data" / (std::to_string(i) + ".png"), in.ConsumeRandomLengthString());
  }
  try {
    const app::Recording r = app::Recording::open(root.string());
    app::PipelineParams params;
    params.usurf.maxKeypoints = 50;
    app::StreamProcessor processor(params, app::TargetPlan{}, {}, {});
    replay(r, processor);
  } catch (const app::RecordingError&) {
    // An unusable recording, refused by name: a documented outcome.
  }
  return 0;
}
