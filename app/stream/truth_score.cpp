#include "app/stream/truth_score.h"

#include <sstream>

namespace microsnap::app {

void TruthScore::add(const PipelineFrame& f) {
  if (!hasTruth()) return;
  const std::optional<Eigen::Quaterniond> truth = recording_.trueCameraToWorld(f.t_ns);
  if (!truth) {
    ++unscored_;
    return;
  }
  const Eigen::Quaterniond estimate = graph::toQuaternion(f.cameraToWorld);
  if (!estimate0_) {
    estimate0_ = estimate;
    truth0_ = *truth;
    first_ns_ = f.t_ns;
  }
  // Both as turns from the first frame scored, in its camera frame.
  const Eigen::Quaterniond e = estimate0_->conjugate() * estimate;
  const Eigen::Quaterniond t = truth0_->conjugate() * *truth;
  const double error = features::radToDeg(e.angularDistance(t));
  ++scored_;
  sum_ += error;
  max_ = std::max(max_, error);
  last_ = error;
  last_ns_ = f.t_ns;
  if (f.gyroCalibration && f.gyroCalibration->applied) {
    if (const auto bias = recording_.trueGyroBias(f.t_ns)) {
      biasError_deg_s_ = features::radToDeg((f.gyroCalibration->bias_rad_s - *bias).norm());
    }
  }
}

double TruthScore::drift_deg_per_min() const {
  const double seconds = 1e-9 * static_cast<double>(last_ns_ - first_ns_);
  return seconds >= 1.0 ? last_ / seconds * 60.0 : 0.0;
}

std::string TruthScore::json() const {
  if (!hasTruth()) return "null";
  std::ostringstream o;
  o.precision(6);
  o << "{\"frames_scored\": " << scored_ << ", \"frames_unscored\": " << unscored_
    << ", \"orientation_error_mean_deg\": " << meanError_deg()
    << ", \"orientation_error_max_deg\": " << max_ << ", \"orientation_error_final_deg\": " << last_
    << ", \"drift_deg_per_min\": " << drift_deg_per_min();
  if (biasError_deg_s_) o << ", \"gyro_bias_error_deg_s\": " << *biasError_deg_s_;
  o << "}";
  return o.str();
}

}  // namespace microsnap::app
