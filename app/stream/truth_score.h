// A recording's frames scored against its ground truth (EuRoC's
// state_groundtruth_estimate0): the orientation estimate's error, taken
// relative to the first frame scored (the estimate's world and the truth's
// need not be the same), its drift per minute, and the gyro calibration's
// bias against the truth's.  `microsnap replay` prints it in its summary.
#pragma once

#include <optional>
#include <string>

#include "app/pipeline/pipeline.h"
#include "app/recording/recording.h"

namespace microsnap::app {

class TruthScore {
 public:
  // `recording` must outlive the score.
  explicit TruthScore(const Recording& recording) : recording_(recording) {}

  void add(const PipelineFrame& f);
  [[nodiscard]] bool hasTruth() const { return !recording_.truth().empty(); }
  [[nodiscard]] int scored() const { return scored_; }
  [[nodiscard]] double meanError_deg() const { return scored_ > 0 ? sum_ / scored_ : 0.0; }
  [[nodiscard]] double maxError_deg() const { return max_; }
  [[nodiscard]] double finalError_deg() const { return last_; }
  // The last error over the time scored, per minute (0 with less than a second).
  [[nodiscard]] double drift_deg_per_min() const;
  // "null" without truth, else {"frames_scored", "frames_unscored",
  // "orientation_error_mean_deg", "..._max_deg", "..._final_deg",
  // "drift_deg_per_min", and with a gyro calibration and a true bias,
  // "gyro_bias_error_deg_s"}.
  [[nodiscard]] std::string json() const;

 private:
  const Recording& recording_;
  std::optional<Eigen::Quaterniond> estimate0_, truth0_;
  std::int64_t first_ns_ = 0, last_ns_ = 0;
  int scored_ = 0, unscored_ = 0;
  double sum_ = 0, max_ = 0, last_ = 0;
  std::optional<double> biasError_deg_s_;
};

}  // namespace microsnap::app
