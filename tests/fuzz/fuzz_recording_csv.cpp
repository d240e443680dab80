// Any bytes through the recording parsers: they may report problems or throw RecordingError for
// an unusable file, but must never crash, hang, overflow or throw anything else.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "app/recording/recording.h"

namespace {

template <typename Parse>
void feed(Parse parse, std::string_view text, const std::string& path) {
  std::vector<std::string> problems;
  try {
    parse(text, path, problems);
  } catch (const microsnap::app::RecordingError&) {
    // A documented outcome for a file that is unusable as a whole.
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  using namespace microsnap::app;
  feed(parseCameraCsv, text, "fuzz/cam0/data.csv");
  feed(parseImuCsv, text, "fuzz/imu0/data.csv");
  feed(parseTruthCsv, text, "fuzz/state_groundtruth_estimate0/data.csv");
  feed(parseTumImageList, text, "fuzz/rgbd_dataset/rgb.txt");
  feed(parseTumTruth, text, "fuzz/rgbd_dataset/groundtruth.txt");
  feed(parseCameraYaml, text, "fuzz/cam0/sensor.yaml");
  feed(parseImuYaml, text, "fuzz/imu0/sensor.yaml");
  return 0;
}
