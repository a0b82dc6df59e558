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

}  // namespace bench
