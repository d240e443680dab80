// A run recorded with its truth: the recording's truth is an orientation
// (EuRoC's ground truth, scored as a turning camera's), so a script whose
// camera moves records its stream without one rather than a wrong one.
#include <gtest/gtest.h>

#include "app/recording/recording.h"
#include "app/simulation/experiment.h"
#include "app/simulation/script.h"
#include "test_files.h"

namespace microsnap::app {
namespace {

namespace fs = std::filesystem;
using test::TempDir;

Recording recorded(const std::string& script, const fs::path& dir) {
  (void)runExperiment(loadScript(std::string(MICROSNAP_TEST_SCRIPTS) + "/" + script), {},
                      dir.string());
  return Recording::open(dir.string());
}

TEST(MovingRecord, AMovingCamerasRecordingHoldsItsFramesButNoTruth) {
  const TempDir tmp;
  const Recording moving = recorded("short-move.msnap", tmp.path() / "moving");
  EXPECT_EQ(moving.frames().size(), 25u);
  EXPECT_TRUE(moving.hasGyro());
  EXPECT_TRUE(moving.truth().empty());
  // The same kind of run that only turns records its truth.
  const Recording turning = recorded("short-turn.msnap", tmp.path() / "turning");
  EXPECT_EQ(turning.truth().size(), turning.frames().size());
}

}  // namespace
}  // namespace microsnap::app
