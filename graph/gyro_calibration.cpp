#include "graph/gyro_calibration.h"

#include <algorithm>
#include <cmath>

#include "features/camera_model.h"

namespace microsnap::graph {

void GyroCalibration::addInterval(const Eigen::Quaterniond& gyro, const Eigen::Quaterniond& vision,
                                  double dt_s) {
  state_.lastSkipped = true;  // until the interval is taken below
  if (!(dt_s > 0) || !std::isfinite(dt_s)) return;
  const Eigen::Vector3d g = rotationVectorOf(gyro), v = rotationVectorOf(vision);
  if (!g.allFinite() || !v.allFinite()) return;
  // A bias a few deg/s makes the raw gyro differ from vision by that much a
  // second; more than the bound in one interval is a mismatch (vision wrong).
  if (features::radToDeg((g - v).norm()) > params_.maxDisagreement_deg) {
    ++state_.skipped;
    return;
  }
  if (!state_.applied) {
    take({g, v, dt_s});
    state_.lastSkipped = false;
    return;
  }
  // What the estimate leaves of the gyro's turn, as a rate.
  const Eigen::Vector3d r = (g - state_.scale.cwiseProduct(v) - state_.bias_rad_s * dt_s) / dt_s;
  if (unexplained(r, v.norm() / dt_s)) {
    // The intervals awaiting judgement came while the gap built up: dropped too.
    state_.skipped += 1 + static_cast<int>(pending_.size());
    pending_.clear();
    state_.pending = 0;
    if (++skippedInARow_ >= params_.relearnAfter) {
      const GyroCalibrationState before = state_;
      *this = GyroCalibration(params_);
      state_.skipped = before.skipped;
      state_.restarts = before.restarts + 1;
      state_.lastSkipped = true;
    }
    return;
  }
  skippedInARow_ = 0;
  state_.lastSkipped = false;
  // Into the fit once every window it falls in has been judged.
  pending_.push_back({g, v, dt_s});
  if (pending_.size() >= static_cast<std::size_t>(std::max(1, params_.residualWindow))) {
    take(pending_.front());
    pending_.pop_front();
  }
  state_.pending = static_cast<int>(pending_.size());
}

void GyroCalibration::take(const Interval& i) {
  const Eigen::Vector3d &g = i.gyro, &v = i.vision;
  const double dt_s = i.dt_s;
  const double l = params_.forgetting;
  vv_ = l * vv_ + v.cwiseProduct(v);
  vt_ = l * vt_ + v * dt_s;
  tt_ = l * tt_ + Eigen::Vector3d::Constant(dt_s * dt_s);
  gv_ = l * gv_ + g.cwiseProduct(v);
  gt_ = l * gt_ + g * dt_s;
  gg_ = l * gg_ + g.cwiseProduct(g);
  n_ = l * n_ + 1.0;
  turned_ += v.cwiseAbs();
  ++state_.intervals;
  solve();
}

bool GyroCalibration::unexplained(const Eigen::Vector3d& residual_rad_s, double rate_rad_s) {
  const auto window = static_cast<std::size_t>(std::max(1, params_.residualWindow));
  if (recent_.size() < window) {
    recent_.push_back({residual_rad_s, rate_rad_s});
  } else {
    recent_[recentNext_] = {residual_rad_s, rate_rad_s};
    recentNext_ = (recentNext_ + 1) % window;
  }
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  double meanRate = 0;
  for (const Recent& r : recent_) {
    mean += r.residual_rad_s;
    meanRate += r.rate_rad_s;
  }
  mean /= static_cast<double>(recent_.size());
  meanRate /= static_cast<double>(recent_.size());
  const double rms = residualWeight_ > 0 ? std::sqrt(residualSq_ / residualWeight_) : 0.0;
  const double gate = std::max(features::degToRad(params_.minResidual_deg_s) +
                                   params_.scaleSlack * std::min(meanRate, rate_rad_s),
                               params_.residualGate * rms);
  if (mean.norm() > gate) return true;
  // The scatter the gate allows for is that of the averages it judges, and
  // only of those it took: a lasting gap must not widen its own gate.
  constexpr double kRecent = 0.99;  // about the last 100 intervals
  residualSq_ = kRecent * residualSq_ + mean.squaredNorm();
  residualWeight_ = kRecent * residualWeight_ + 1.0;
  return false;
}

void GyroCalibration::solve() {
  for (int i = 0; i < 3; ++i) {
    // Scale and bias part only where the turn rate varied: at a constant rate
    // the two are one.  The normal equations' determinant relative to its
    // terms is the rate's variance over its mean square; a tenth at least.
    const bool scaleShows = features::radToDeg(turned_[i]) >= params_.minTurnForScale_deg;
    const double det = vv_[i] * tt_[i] - vt_[i] * vt_[i];
    if (scaleShows && tt_[i] > 0 && det > params_.minRateSpread * vv_[i] * tt_[i]) {
      const double s = (gv_[i] * tt_[i] - gt_[i] * vt_[i]) / det;
      const double b = (vv_[i] * gt_[i] - vt_[i] * gv_[i]) / det;
      // The fit's residual variance, and from it the scale's standard error.
      const double residual = std::max(0.0, gg_[i] - s * gv_[i] - b * gt_[i]) / std::max(1.0, n_ - 2);
      const double sigma = std::sqrt(residual * tt_[i] / det);
      state_.scaleSigma[i] = sigma;
      if (std::isfinite(s) && s > 0.5 && s < 2.0 && std::isfinite(b) &&
          sigma <= params_.maxScaleSigma) {
        state_.scale[i] = s;
        state_.bias_rad_s[i] = b;
        state_.scaleFitted[static_cast<std::size_t>(i)] = true;
        continue;
      }
    }
    // The bias alone, with scale 1: g - v = b t.
    if (tt_[i] > 0) {
      state_.scale[i] = 1.0;
      state_.bias_rad_s[i] = (gt_[i] - vt_[i]) / tt_[i];
      state_.scaleFitted[static_cast<std::size_t>(i)] = false;
    }
  }
  state_.applied = state_.intervals >= params_.minIntervals;
}

GyroSample GyroCalibration::corrected(const GyroSample& raw) const {
  if (!state_.applied) return raw;
  GyroSample out = raw;
  out.rate_rad_s = (raw.rate_rad_s - state_.bias_rad_s).cwiseQuotient(state_.scale);
  return out;
}

}  // namespace microsnap::graph
