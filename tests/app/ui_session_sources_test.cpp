// Sources as stream items (scripts and recordings), as the window's session reads them.
#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

#include <fstream>
#include <sstream>

#include "app/simulation/experiment.h"
#include "app/simulation/script_items.h"
#include "ui_session_test_support.h"

namespace microsnap::app {
namespace {

namespace fs = std::filesystem;

using ui_session_test_support::digestOf;
using ui_session_test_support::freshDir;
using ui_session_test_support::kEuroc;
using ui_session_test_support::kScript;

TEST(ItemSource, AScriptsItemsBuildTheHeadlessGraph) {
  const HeadlessScript script = loadScript(kScript);
  const ExperimentSummary headless = runExperiment(script);
  ScriptItems items(kScript);
  int frames = 0;
  EXPECT_EQ(digestOf(items, [&](const Pipeline&, const PipelineFrame&) { ++frames; }),
            headless.graphDigest);
  EXPECT_EQ(frames, headless.frames);
  EXPECT_GT(headless.nodes, 0);
  EXPECT_EQ(items.position(), items.frames());
}

TEST(ItemSource, ARecordingComesHelloFirstThenGyroBeforeEachFrameInTimeOrder) {
  RecordingItems items(Recording::open(kEuroc));
  auto sequence = [&] {
    std::vector<std::string> out;
    std::int64_t last = 0;
    while (auto item = items.next()) {
      if (std::holds_alternative<net::HelloItem>(*item)) {
        EXPECT_TRUE(out.empty()) << "the hello comes first";
        out.push_back("hello");
      } else if (const auto* g = std::get_if<net::GyroItem>(&*item)) {
        for (const net::GyroReading& r : g->readings) {
          EXPECT_GT(r.t_ns, last);
          last = r.t_ns;
        }
        out.push_back("gyro " + std::to_string(g->readings.size()));
      } else if (const auto* f = std::get_if<net::FrameItem>(&*item)) {
        EXPECT_GE(f->capture_ns, last);  // every reading up to the frame came before it
        last = f->capture_ns;
        EXPECT_FALSE(f->bytes.empty());
        out.push_back("frame " + std::to_string(f->frameId));
      } else {
        out.push_back("end");
      }
    }
    return out;
  };
  const std::vector<std::string> first = sequence();
  ASSERT_EQ(first.size(), 1u + 6u * 2u + 1u) << "hello, 6 x (gyro, frame), end";
  EXPECT_EQ(first.back(), "end");
  EXPECT_EQ(items.position(), 6u);
  EXPECT_FALSE(items.next().has_value());
  items.rewind();
  EXPECT_EQ(sequence(), first);
}

TEST(ItemSource, AnUnreadableFrameIsSkippedAndNamed) {
  const fs::path dir = freshDir("unreadable");
  fs::copy(kEuroc, dir, fs::copy_options::recursive);
  RecordingItems items(Recording::open(dir.string()));
  const std::string gone = items.recording().frames()[2].file;
  fs::remove(gone);  // after the recording was opened: it cannot be read when its turn comes
  int frames = 0;
  while (auto item = items.next()) frames += std::holds_alternative<net::FrameItem>(*item);
  EXPECT_EQ(frames, 5);
  EXPECT_EQ(items.skipped(), 1);
  ASSERT_EQ(items.problems().size(), 1u);
  EXPECT_NE(items.problems()[0].find(gone), std::string::npos) << items.problems()[0];
  fs::remove_all(dir);
}

TEST(ItemSource, AFolderOpensAsARecordingAFileAsAScriptNothingAsAnError) {
  EXPECT_NE(openItems(kEuroc)->name().find("replay"), std::string::npos);
  EXPECT_NE(openItems(kScript)->name().find("headless script"), std::string::npos);
  try {
    openItems("/no/such/recording");
    FAIL() << "opened nothing";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/no/such/recording"), std::string::npos) << e.what();
  }
}

TEST(ItemSource, ARecordingWithoutItsGyroSaysSoAndYieldsNone) {
  RecordingItems items(Recording::open(kEuroc), 0, true);
  int frames = 0, gyro = 0;
  while (auto item = items.next()) {
    if (const auto* h = std::get_if<net::HelloItem>(&*item)) {
      EXPECT_EQ(h->hello.gyroRate_hz, 0);
    }
    gyro += std::holds_alternative<net::GyroItem>(*item);
    frames += std::holds_alternative<net::FrameItem>(*item);
  }
  EXPECT_EQ(frames, 6);
  EXPECT_EQ(gyro, 0);
  EXPECT_EQ(items.status().back(), "gyro left out (--no-gyro): the orientation comes from vision");
}

// The window's --camera and --no-gyro (openItems' arguments) reach the
// recording it opens; a script takes neither, and says so.
TEST(ItemSource, TheWindowsCameraFileAndNoGyroReachTheRecording) {
  const fs::path dir = freshDir("camera-file");
  std::ifstream in(kEuroc + "/mav0/cam0/sensor.yaml");
  std::stringstream yaml;
  yaml << in.rdbuf();
  std::string text = yaml.str();
  const std::string own = "intrinsics: [458.654, 457.296, 367.215, 248.375]";
  ASSERT_NE(text.find(own), std::string::npos);
  text.replace(text.find(own), own.size(), "intrinsics: [400.5, 401.5, 370.0, 250.0]");
  std::ofstream(dir / "other.yaml") << text;
  const auto items = openItems(kEuroc, 0, (dir / "other.yaml").string(), true);
  const auto* recording = dynamic_cast<const RecordingItems*>(items.get());
  ASSERT_NE(recording, nullptr);
  EXPECT_EQ(recording->recording().camera().fx, 400.5);
  EXPECT_EQ(recording->recording().camera().cy, 250.0);
  EXPECT_EQ(items->status().back(), "gyro left out (--no-gyro): the orientation comes from vision");
  EXPECT_EQ(openItems(kEuroc)->status().back().rfind("gyro 200 Hz", 0), 0u);
  try {
    openItems(kScript, 0, (dir / "other.yaml").string());
    FAIL() << "a script took a camera file";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("--camera and --no-gyro are for recordings"),
              std::string::npos)
        << e.what();
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace microsnap::app
