/// \file drive_replay.hpp
/// The tests' one way to feed a recorded drive to a calibrator, and their yaw scores.
#pragma once

#include <cmath>
#include <cstddef>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "autocal/estimate.hpp"
#include "autocal/frames.hpp"
#include "autocal/samples.hpp"
#include "autocal/units.hpp"

namespace autocal::testing {

/// Visits a drive in time order, as a phone app delivers it: every fix not later than an IMU
/// sample before that sample (`on_fix(const gps_fix&)`, then `on_sample(const imu_sample&)`).
/// Fixes after the last sample are not visited. The visitors push what they like (a corrupted
/// copy, say) and may look at the calibrator in between.
template <class OnSample, class OnFix>
void replay(const std::vector<imu_sample>& imu, const std::vector<gps_fix>& gps, OnSample&& on_sample,
            OnFix&& on_fix) {
  std::size_t g = 0;
  for (const imu_sample& s : imu) {
    while (g < gps.size() && gps[g].t.value() <= s.t.value()) on_fix(gps[g++]);
    on_sample(s);
  }
}

/// Pushes a drive (anything with `imu` and `gps` vectors) into a calibrator, in time order.
template <class Calibrator, class Drive>
void replay_into(Calibrator& cal, const Drive& drive) {
  replay(
      drive.imu, drive.gps, [&](const imu_sample& s) { cal.push(s); }, [&](const gps_fix& f) { cal.push(f); });
}

/// Signed yaw error (deg): the angle from the true forward axis to the estimated one (given in
/// phone axes), projected on the true vehicle's horizontal plane; `truth` is R_VS.
inline double signed_yaw_error_deg(const Eigen::Vector3d& forward_phone, const Eigen::Matrix3d& truth) {
  const Eigen::Vector3d f = truth * forward_phone;  // the estimated forward in true vehicle axes
  return std::atan2(f.y(), f.x()) * 180 / pi_v<double>;
}

/// |yaw error| (deg) of an estimate against the true R_VS.
inline double yaw_error_deg(const mount_estimate& e, const Eigen::Matrix3d& truth) {
  return std::abs(signed_yaw_error_deg(e.forward_axis_phone, truth));
}

}  // namespace autocal::testing
