// What the benchmark programs share.
#pragma once

#include <cmath>

#include <Eigen/Core>

#include "autocal/estimate.hpp"
#include "autocal/frames.hpp"

namespace bench {

/// Yaw error of an estimate against the true mount R_VS (degrees): the azimuth of the estimated
/// forward axis in the true vehicle frame, as `autocal experiment` measures it (a flipped answer
/// shows as about 180).
inline double yaw_error_deg(const autocal::mount_estimate& e, const Eigen::Matrix3d& truth) {
  const Eigen::Vector3d f = truth * e.forward_axis_phone;
  return std::atan2(f.y(), f.x()) * 180 / autocal::pi_v<double>;
}

/// Whether the estimate holds a best guess to measure (converged or not), as `autocal
/// experiment` decides it: a calibrator without data has a default forward axis.
inline bool has_best_guess(const autocal::mount_estimate& e) {
  return e.status != autocal::calibration_status::no_data && (e.converged() || e.values_used > 0);
}

}  // namespace bench
