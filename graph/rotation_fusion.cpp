#include "graph/rotation_fusion.h"

#include <algorithm>
#include <cmath>

#include "features/camera_model.h"
#include "graph/orientation_tracker.h"

namespace microsnap::graph {

FusedTurn RotationFusion::fuse(const Eigen::Quaterniond& gyro, const Eigen::Quaterniond* vision,
                               double visionSigma_deg) {
  FusedTurn out;
  out.previousFromCurrent = gyro.normalized();
  const double minGyro = features::degToRad(params_.minGyroSigma_deg);
  const double pv = std::pow(features::degToRad(visionSigma_deg), 2);
  // Per axis: the gyro's variance is its systematic error (the innovations'
  // mean: a bias or scale not yet calibrated away), vision's the scatter
  // about that mean (at least what its fit claims).
  const Eigen::Vector3d pg = mean_.cwiseProduct(mean_).array() + minGyro * minGyro;
  const Eigen::Vector3d scatter =
      (square_ - mean_.cwiseProduct(mean_)).cwiseMax(Eigen::Vector3d::Constant(pv));
  out.gyroSigma_deg = features::radToDeg(std::sqrt(pg.sum() / 3.0));
  if (vision == nullptr || !(visionSigma_deg > 0) || !std::isfinite(visionSigma_deg)) {
    return out;
  }
  const Eigen::Vector3d r = rotationVectorOf(out.previousFromCurrent.conjugate() * *vision);
  if (!r.allFinite()) return out;
  out.innovation_deg = features::radToDeg(r.norm());
  // An innovation far beyond both is a wrong measurement, not a lesson.
  const double gate = std::max(features::degToRad(params_.minGate_deg),
                               params_.gate_sigmas * std::sqrt((pg + scatter).sum()));
  if (intervals_ > 0 && r.norm() > gate) {
    ++refused_;
    return out;
  }
  const double a = intervals_ == 0 ? 1.0 : params_.learning;
  mean_ = (1 - a) * mean_ + a * r;
  square_ = (1 - a) * square_ + a * r.cwiseProduct(r);
  ++intervals_;
  // Before the innovations have a mean and a scatter the two split the difference.
  const Eigen::Vector3d gain =
      intervals_ > 1 ? Eigen::Vector3d(pg.cwiseQuotient(pg + scatter))
                     : Eigen::Vector3d::Constant(0.5);
  out.gain = gain.mean();
  out.visionUsed = true;
  out.previousFromCurrent =
      (out.previousFromCurrent * fromRotationVector(gain.cwiseProduct(r))).normalized();
  return out;
}

}  // namespace microsnap::graph
