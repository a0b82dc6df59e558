// What the benchmark programs share.
#pragma once

#include <cmath>

#include <Eigen/Core>

#include "autocal/estimate.hpp"
#include "autocal/frames.hpp"
#include "autocal/simulation/vehicle.hpp"

namespace bench {

/// Yaw error of an estimate against the true mount R_VS (degrees): the azimuth of the estimated
/// forward axis in the true vehicle frame, as `autocal experiment` measures it (a flipped answer
/// shows as about 180).
inline double yaw_error_deg(const autocal::mount_estimate& e, const Eigen::Matrix3d& truth) {
  const Eigen::Vector3d f = truth * e.forward_axis_phone;
  return std::atan2(f.y(), f.x()) * 180 / autocal::pi_v<double>;
}

/// Whether the estimate holds a best guess to measure (converged or not), as `autocal
/// experiment` decides it: without one the forward axis holds a yaw of 0.
inline bool has_best_guess(const autocal::mount_estimate& e) { return e.yaw_estimated; }

/// The scenario's road with its grade and/or its bank profile set flat (no change elsewhere:
/// bumps and roughness stay).
inline autocal::simulation::road_spec flat_road(autocal::simulation::scenario kind, bool grade = true,
                                                bool bank = true) {
  autocal::simulation::road_spec r = autocal::simulation::road_spec_for(kind);
  if (grade) r.grade_sd = 0, r.max_grade = 0;
  if (bank) r.bank_mean = autocal::units::degrees(0.0), r.bank_sd = autocal::units::degrees(0.0);
  return r;
}

}  // namespace bench
