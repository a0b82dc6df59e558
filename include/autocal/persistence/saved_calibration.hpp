/// \file saved_calibration.hpp
/// A saved calibration: what a calibrator needs to resume in the next drive, and the checks that
/// the phone has not moved since (`calibrator<C>::resume`, `calibrator<C>::save`). Reading and
/// writing it as JSON is in persistence/state_file.hpp; docs/persistence.md describes both.
#pragma once

#include <cmath>
#include <cstddef>
#include <optional>
#include <string>

#include <Eigen/Geometry>

#include "autocal/estimate.hpp"
#include "autocal/frames.hpp"
#include "autocal/units.hpp"

namespace autocal {

/// The record of one calibration, to start the next drive from.
struct saved_calibration {
  /// The version of the record's format this library writes and reads.
  static constexpr int current_version = 1;
  int version = current_version;
  /// The configuration that made it ("accurate", "paper", ...; free text, may be empty).
  std::string configuration;
  /// converged or warming_up (a best guess, without a yaw sigma); never no_data.
  calibration_status status = calibration_status::converged;
  /// R_VS as a unit quaternion (w, x, y, z): v_V = q v_S q*.
  Eigen::Quaterniond rotation_vs = Eigen::Quaterniond::Identity();
  /// The reference mount its Euler angles are reported against.
  reference_mount reference = reference_mount::landscape;
  /// 1-sigma uncertainty of the mount's yaw (required when converged; absent: unknown).
  std::optional<units::angle> yaw_sigma{};
  /// The phone's long-term up direction (gravity, from its attitude) in phone axes, unit: the
  /// reference of the "has the phone moved" check.
  Eigen::Vector3d up_phone = Eigen::Vector3d::UnitZ();
  /// When it was saved: the trip time of the drive's last sample, and the wall-clock time as
  /// seconds since 1970-01-01 UTC (Unix time), when known.
  std::optional<units::time> saved_at_trip_time{};
  std::optional<units::time> saved_at_unix_time{};
  /// How many drives, and how many accelerating or braking events, the yaw rests on.
  std::size_t drives = 1;
  std::size_t events = 0;
};

/// How far a unit quaternion's or unit vector's norm may be from 1 in a saved calibration.
inline constexpr double saved_unit_tolerance = 1e-6;

/// Why a record cannot be resumed from, or nothing when it can: version, status, a finite unit
/// quaternion and up direction (|norm - 1| <= saved_unit_tolerance), a finite non-negative
/// sigma (required when converged), finite times, at least one drive.
[[nodiscard]] inline std::optional<std::string> invalid_reason(const saved_calibration& s) {
  if (s.version != saved_calibration::current_version)
    return "unsupported version " + std::to_string(s.version) + " (this autocal reads version " +
           std::to_string(saved_calibration::current_version) + ")";
  if (s.status == calibration_status::no_data) return "status no_data: nothing to resume from";
  const Eigen::Vector4d q = s.rotation_vs.coeffs();
  if (!q.allFinite()) return "quaternion_vs is not finite";
  if (!(std::abs(q.norm() - 1) <= saved_unit_tolerance))
    return "quaternion_vs is not a unit quaternion (norm " + std::to_string(q.norm()) + ")";
  if (!s.up_phone.allFinite()) return "up_phone is not finite";
  if (!(std::abs(s.up_phone.norm() - 1) <= saved_unit_tolerance))
    return "up_phone is not a unit vector (norm " + std::to_string(s.up_phone.norm()) + ")";
  if (s.yaw_sigma && !(std::isfinite(s.yaw_sigma->value()) && s.yaw_sigma->value() >= 0))
    return "sigma_yaw is not a finite non-negative angle";
  if (s.status == calibration_status::converged && !s.yaw_sigma)
    return "a converged calibration needs its yaw sigma";
  if (s.saved_at_trip_time && !std::isfinite(s.saved_at_trip_time->value()))
    return "saved_at_trip_time is not finite";
  if (s.saved_at_unix_time && !std::isfinite(s.saved_at_unix_time->value()))
    return "saved_at_unix_time is not finite";
  if (s.drives < 1) return "drives must be at least 1";
  return std::nullopt;
}

/// The calibrator's parameters for resuming (`calibrator<C>::settings::resume`).
///
/// - Up check: the live long-term up direction is the mean of the attitude's up in phone axes
///   over quiet samples (GNSS says the vehicle is not accelerating: |dv/dt| and v |dheading/dt|
///   at most `quiet_acceleration`; every sample when there is no recent GNSS speed), since the
///   start or the estimator's latest remount; the attitude tilts toward sustained
///   accelerations, which the quiet samples avoid. Once `up_check_after` of quiet samples
///   exist, and at every sample from then on, its angle to the saved up direction above
///   `max_up_change` rejects the saved mount. Road grade tilts "up" too (a 3 % grade is
///   1.7 deg), so the limit must leave room for the grade under the car now and on the drives
///   the saved direction comes from.
/// - Yaw check: a rotation about the vertical keeps gravity as it was, so once the live
///   estimate is converged (its own sigma) and rests on `yaw_check_min_events` accelerating or
///   braking events, dpsi = yaw_live - yaw_saved about the vehicle's vertical is compared with
///   yaw_sigmas * sqrt(sigma_live^2 + sigma_saved^2) at every sample; above it for
///   `yaw_reject_after` without a break, the saved mount is rejected (an early live sigma is
///   often too small; a real rotation stays). Agreement with the up check passed accepts it.
/// - A remount detected by the estimator (one with `remounts()`, e.g. gnss_regression) rejects
///   it when `reject_on_remount`.
/// - While accepted and the live estimate converged, the reported yaw combines both (two
///   independent drives) by inverse variance when `combine` (else the live one is reported):
///     w = 1/sigma^2,  yaw = yaw_saved + w_live / (w_live + w_saved) * dpsi,
///     sigma = (w_live + w_saved)^(-1/2),
///   with the live pitch and roll. Sigmas below `min_sigma` count as `min_sigma` in both the
///   check and the combination (no holder holds a phone better than that; keeps weights finite).
/// - Chaining short drives (`chain`, off by default; configs::accurate turns it on, its
///   warming-up sigma having been measured honest): a drive too short to converge on its own
///   still adds up. Once the up check has passed, a live best guess that rests on at least
///   `chain_min_live_events` events and has a sigma of its own (mount_estimate::best_guess_sigma)
///   is combined with a saved record that has a sigma by the same inverse variance, while
///   |dpsi| <= yaw_sigmas * sqrt(sigma_live^2 + sigma_saved^2) (else the saved mount is
///   reported, as without chaining). The combination is converged once its sigma is at most
///   `chain_converge_sigma` with `chain_min_events` events in the saved record and this drive
///   together (or once the live estimate converges by itself), and no longer above
///   `chain_diverge_sigma` (hysteresis; it starts as the saved record's status). A best guess
///   that disagrees for `yaw_reject_after` rejects the saved mount, as a converged one does.
///   With `chain`, `save()` records an unconverged estimate's sigma too, and an unconverged
///   saved record with a sigma weighs by it (without `chain` its weight is 0).
/// - What repeats from drive to drive on the same phone (the accelerometer's own distortion,
///   in quadrature in each sigma: configs::accurate sets `repeated_sigma` to gnss_regression's
///   `distortion_sigma`) does not average away: both combinations take it out of each sigma,
///   combine the rest and put it back once,
///     s_i^2 = max(sigma_i^2 - r^2, min_sigma^2),  w_i = 1/s_i^2,
///     sigma = ((w_live + w_saved)^(-1) + r^2)^(1/2),  r = `repeated_sigma` (0: the formula above).
struct resume_parameters {
  units::angle max_up_change = units::degrees(5.0);
  /// 15 s: the live up of the first seconds is one spot of road, and the phone's attitude
  /// filter may have started with the drive (a tilt off by its first sample and by the gyro
  /// bias it has not yet learnt). 5 s rejected 7 of 44 resumes of the same phone at that first
  /// look in tests/test_persistence.cpp's one-phone chains; 15 s rejects 1 of 44.
  units::time up_check_after = 15.0 * units::seconds;
  units::acceleration quiet_acceleration = 0.3 * units::meters_per_second_squared;
  double yaw_sigmas = 3.0;
  std::size_t yaw_check_min_events = 5;
  units::time yaw_reject_after = 15.0 * units::seconds;
  units::angle min_sigma = units::degrees(0.1);
  bool combine = true;
  bool reject_on_remount = true;
  bool chain = false;
  std::size_t chain_min_live_events = 1;
  std::size_t chain_min_events = 3;
  units::angle chain_converge_sigma = units::degrees(1.0);
  units::angle chain_diverge_sigma = units::degrees(2.0);
  units::angle repeated_sigma = units::degrees(0.0);
};

}  // namespace autocal
