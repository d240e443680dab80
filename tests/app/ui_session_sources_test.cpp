// Sources as stream items (scripts and recordings), as the window's session reads them.
#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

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

}  // namespace
}  // namespace microsnap::app
