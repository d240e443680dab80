// What the recording tests share: a file's text, a small camera, and a recording written
// by RecordingWriter (random images, gyro rates that need every digit).
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "app/recording/recording.h"

namespace microsnap::app::recording_test_support {

namespace fs = std::filesystem;

inline std::string readText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

inline CameraInfo smallCamera() {
  CameraInfo c;
  c.width = 64;
  c.height = 48;
  c.fx = c.fy = 50;
  c.cx = 32;
  c.cy = 24;
  return c;
}

struct Written {
  std::vector<std::int64_t> frame_ns;
  std::vector<std::vector<std::uint8_t>> images;
  std::vector<GyroEntry> gyro;
};

// A recording with `frames` images of random bytes and 10 gyro samples per frame, rates chosen
// to need every digit (thirds, tiny, subnormal, negative zero).
inline Written writeRecording(const fs::path& dir, const CameraInfo& camera, int frames) {
  std::mt19937_64 random(7);
  std::uniform_int_distribution<int> byte(0, 255);
  std::normal_distribution<double> rate(0.0, 0.5);
  Written w;
  RecordingWriter writer(dir.string(), camera, 200.0);
  std::int64_t t_ns = 1'700'000'000'123'456'789;
  for (int i = 0; i < frames; ++i, t_ns += 33'366'700) {
    std::vector<std::uint8_t> image(1000 + 37 * static_cast<std::size_t>(i));
    for (std::uint8_t& b : image) b = static_cast<std::uint8_t>(byte(random));
    writer.addFrame(t_ns, image, "jpg");
    w.frame_ns.push_back(t_ns);
    w.images.push_back(std::move(image));
    for (int k = 0; k < 10; ++k) {
      GyroEntry g{t_ns + 3'000'000 * k, {rate(random), rate(random) / 3.0, rate(random)}};
      if (k == 1) g.rate_rad_s = {-0.0, 1e-300, 4.9e-324};
      writer.addGyro(g.t_ns, g.rate_rad_s);
      w.gyro.push_back(g);
    }
  }
  EXPECT_EQ(writer.framesWritten(), frames);
  EXPECT_EQ(writer.gyroWritten(), 10 * frames);
  writer.close();
  return w;
}

}  // namespace microsnap::app::recording_test_support
