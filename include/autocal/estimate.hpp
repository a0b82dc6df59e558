/// \file estimate.hpp
/// What the calibrator reports: the mount with its status and spread, the verdict on a resumed
/// saved calibration, and its counters.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdio>
#include <optional>
#include <string>

#include <Eigen/Geometry>

#include "autocal/frames.hpp"
#include "autocal/units.hpp"

namespace autocal {

/// Where a calibration stands.
enum class calibration_status {
  /// No usable sample yet.
  no_data,
  /// Samples arrive but too few raw yaw values for the mixture (the paper's first 100).
  warming_up,
  /// The mixture has been fitted: the mount estimate is available.
  converged,
};

[[nodiscard]] constexpr const char* name(calibration_status s) {
  switch (s) {
    case calibration_status::no_data: return "no_data";
    case calibration_status::warming_up: return "warming_up";
    case calibration_status::converged: return "converged";
  }
  return "no_data";
}

/// What became of a saved calibration the calibrator was started from (calibrator::resume,
/// persistence/saved_calibration.hpp).
enum class resume_verdict {
  /// The calibrator was not started from a saved calibration.
  not_resumed,
  /// Resumed, the checks are not complete: the saved mount is reported.
  pending,
  /// The phone's long-term up direction and the live yaw (once the live estimate converged)
  /// agree with the saved mount: saved and live are combined.
  accepted,
  /// The saved mount was dropped (see `resume_reason`): the live estimate alone is reported.
  rejected,
};

/// Why a saved calibration was rejected.
enum class resume_reason {
  none,
  /// The live long-term up direction in phone axes is more than `max_up_change` from the saved.
  up_direction_changed,
  /// The live and saved yaw differ by more than `yaw_sigmas` combined sigmas (a rotation about
  /// the vertical, which leaves gravity as it was).
  yaw_disagrees,
  /// The estimator detected a remount during the drive.
  remount_detected,
};

/// Where the reported mount comes from.
enum class estimate_source {
  /// This drive's data alone (not resumed, or the saved calibration was rejected).
  live,
  /// The saved calibration as it was (resumed; the live estimate has not converged yet).
  saved,
  /// Saved and live by inverse variance (accepted and the live estimate converged; or chained:
  /// resume_parameters::chain).
  combined,
};

[[nodiscard]] constexpr const char* name(resume_verdict v) {
  switch (v) {
    case resume_verdict::not_resumed: return "not_resumed";
    case resume_verdict::pending: return "pending";
    case resume_verdict::accepted: return "accepted";
    case resume_verdict::rejected: return "rejected";
  }
  return "not_resumed";
}
[[nodiscard]] constexpr const char* name(resume_reason r) {
  switch (r) {
    case resume_reason::none: return "none";
    case resume_reason::up_direction_changed: return "up_direction_changed";
    case resume_reason::yaw_disagrees: return "yaw_disagrees";
    case resume_reason::remount_detected: return "remount_detected";
  }
  return "none";
}
[[nodiscard]] constexpr const char* name(estimate_source s) {
  switch (s) {
    case estimate_source::live: return "live";
    case estimate_source::saved: return "saved";
    case estimate_source::combined: return "combined";
  }
  return "live";
}

/// The verdict on a resumed saved calibration and the figures behind it. Times are trip time
/// since the calibrator's first sample, like `mount_estimate::converged_after`.
struct resume_status {
  resume_verdict verdict = resume_verdict::not_resumed;
  resume_reason reason = resume_reason::none;
  estimate_source source = estimate_source::live;
  /// The up check has been made (after `up_check_after` of data) and passed, or rejected.
  bool up_checked = false;
  /// The yaw check has been made (the live estimate converged on enough events at least once,
  /// or with chaining, resume_parameters::chain, its best guess rested on an event).
  bool yaw_checked = false;
  /// Latest angle between the live long-term up direction (phone axes) and the saved one, and
  /// the limit it is held to.
  std::optional<units::angle> up_change{};
  units::angle up_limit{};
  /// Latest live minus saved yaw about the vehicle's vertical, the combined sigma
  /// sqrt(sigma_live^2 + sigma_saved^2), and the limit yaw_sigmas * combined sigma.
  std::optional<units::angle> yaw_difference{};
  std::optional<units::angle> combined_sigma{};
  std::optional<units::angle> yaw_limit{};
  /// Trip time (since the first sample) when the saved mount was first accepted, or rejected.
  std::optional<units::time> accepted_after{};
  std::optional<units::time> rejected_after{};
  /// What the saved calibration rested on.
  std::size_t saved_drives = 0;
  std::size_t saved_events = 0;
  std::optional<units::angle> saved_yaw_sigma{};
  /// The combination reported is a chained one (resume_parameters::chain): with a live best
  /// guess that agrees but is not yet converged, or not yet accepted by the yaw check.
  bool chained = false;
};

/// One sentence on a resume status, e.g. "phone moved: up direction changed by 8.2 deg (limit
/// 3.0 deg)"; empty when not resumed.
[[nodiscard]] inline std::string describe(const resume_status& s) {
  auto deg = [](units::angle a) { return units::in_degrees(a); };
  char buf[256];
  switch (s.verdict) {
    case resume_verdict::not_resumed: return {};
    case resume_verdict::pending:
      if (s.chained) {
        std::snprintf(buf, sizeof buf,
                      "resumed: the saved mount combined with this drive's best guess, which agrees "
                      "(short drives add up); the yaw check waits for the live estimate to converge");
      } else if (s.yaw_checked && s.yaw_difference && s.yaw_limit &&
                 std::abs(s.yaw_difference->value()) > s.yaw_limit->value()) {
        std::snprintf(buf, sizeof buf,
                      "resumed: live yaw differs from the saved by %+.2f deg (limit %.2f deg); "
                      "rejected if it lasts",
                      deg(*s.yaw_difference), deg(*s.yaw_limit));
      } else if (s.up_checked && s.up_change) {
        std::snprintf(buf, sizeof buf,
                      "resumed: up direction within %.1f deg of the saved (limit %.1f deg); yaw "
                      "check waits for the live estimate to converge",
                      deg(*s.up_change), deg(s.up_limit));
      } else {
        std::snprintf(buf, sizeof buf,
                      "resumed: the up check waits for a few seconds of data, the yaw check for "
                      "the live estimate to converge");
      }
      return buf;
    case resume_verdict::accepted:
      std::snprintf(buf, sizeof buf,
                    "resumed and accepted: up direction within %.1f deg (limit %.1f deg), yaw "
                    "within %.2f deg (limit %.2f deg)",
                    s.up_change ? deg(*s.up_change) : std::nan(""), deg(s.up_limit),
                    s.yaw_difference ? std::abs(deg(*s.yaw_difference)) : std::nan(""),
                    s.yaw_limit ? deg(*s.yaw_limit) : std::nan(""));
      return buf;
    case resume_verdict::rejected:
      switch (s.reason) {
        case resume_reason::up_direction_changed:
          std::snprintf(buf, sizeof buf, "phone moved: up direction changed by %.1f deg (limit %.1f deg)",
                        s.up_change ? deg(*s.up_change) : std::nan(""), deg(s.up_limit));
          return buf;
        case resume_reason::yaw_disagrees:
          std::snprintf(buf, sizeof buf,
                        "phone turned about the vertical: live yaw differs from the saved by %+.2f "
                        "deg (limit %.2f deg, %.2f deg combined sigma)",
                        s.yaw_difference ? deg(*s.yaw_difference) : std::nan(""),
                        s.yaw_limit ? deg(*s.yaw_limit) : std::nan(""),
                        s.combined_sigma ? deg(*s.combined_sigma) : std::nan(""));
          return buf;
        case resume_reason::remount_detected:
          std::snprintf(buf, sizeof buf, "phone moved: the estimator detected a remount %.1f s into the trip",
                        s.rejected_after ? s.rejected_after->value() : std::nan(""));
          return buf;
        case resume_reason::none: break;
      }
      return "rejected";
  }
  return {};
}

/// What made the estimator start again for a new mount.
enum class remount_cause {
  /// The phone was seen turning in a hand (gyro or attitude), then settled in another place.
  handling,
  /// No hand was seen, but the yaw of the latest driving drifted away from the fit's.
  drift,
  /// A run of GNSS intervals no longer fitting the mount (`remount_outliers`, off by default).
  outliers,
};

/// What became of the old calibration at a remount (`carry_through_remount`).
enum class carry_outcome {
  /// Nothing carried: no converged calibration before, no hand seen, or no steady driving after.
  none,
  /// The hand was seen and the old calibration is waiting for steady fixes after it.
  pending,
  /// Carried through the hand: a prior for the new mount, confirmed by its data so far.
  carried,
  /// Carried, then dropped: the new mount's data disagreed with it.
  rejected,
};

[[nodiscard]] constexpr const char* name(remount_cause c) {
  switch (c) {
    case remount_cause::handling: return "handling";
    case remount_cause::drift: return "drift";
    case remount_cause::outliers: return "outliers";
  }
  return "handling";
}
[[nodiscard]] constexpr const char* name(carry_outcome c) {
  switch (c) {
    case carry_outcome::none: return "none";
    case carry_outcome::pending: return "pending";
    case carry_outcome::carried: return "carried";
    case carry_outcome::rejected: return "rejected";
  }
  return "none";
}

/// One remount the estimator detected (calibrator::remounts()).
struct remount_record {
  /// Trip time since the first sample when the new mount began: when the phone had settled
  /// (handling), or the end of the block of intervals that showed the drift.
  units::time after{};
  remount_cause cause = remount_cause::handling;
  /// How far the phone's up direction moved (handling only; NaN otherwise).
  units::angle tilt = units::radians_of(std::nan(""));
  carry_outcome carry = carry_outcome::none;
  /// The carried calibration's 1-sigma yaw uncertainty (carried or rejected only).
  std::optional<units::angle> carried_sigma{};
};

/// The mount estimate R_VS (phone -> vehicle) at one moment. Public values are in double.
struct mount_estimate {
  calibration_status status = calibration_status::no_data;
  [[nodiscard]] bool converged() const { return status == calibration_status::converged; }
  /// Whether the yaw, and with it `forward_axis_phone` and `rotation_vs`, is an estimate:
  /// converged, or a best guess while warming up. False while the estimator holds none yet:
  /// then only pitch and roll are known (from gravity), and the yaw reads 0. A reported saved
  /// mount counts as one when it was saved converged or with a sigma.
  bool yaw_estimated = false;

  /// R_VS as a unit quaternion (w, x, y, z): v_V = q v_S q*.
  Eigen::Quaterniond rotation_vs = Eigen::Quaterniond::Identity();
  /// The reference mount the Euler angles below are measured against.
  reference_mount reference = reference_mount::landscape;
  /// R_VS = Rz(yaw) Ry(pitch) Rx(roll) R_ref, about the vehicle's axes.
  units::angle yaw{}, pitch{}, roll{};
  /// The vehicle's forward and up axes in phone coordinates (R_VS^T e_x, R_VS^T e_z).
  Eigen::Vector3d forward_axis_phone = Eigen::Vector3d::UnitX();
  Eigen::Vector3d up_axis_phone = Eigen::Vector3d::UnitZ();

  /// 1-sigma uncertainty of `yaw` (the JSON's sigma_yaw_deg). For the mixture it is the chosen
  /// component's spread over the square root of the number of accelerating or braking events
  /// that fed it: consecutive samples of one event are strongly correlated (the filter, the
  /// event's own bias), events much less, so counting samples would claim far too much.
  units::angle yaw_sigma{};
  /// The estimator's own 1-sigma of the yaw, converged or not (the JSON's
  /// best_guess_sigma_yaw_deg). While warming up it says how far the best guess may still be
  /// off, and so how far from converged it is: the accurate configuration converges once it
  /// falls to 1 deg. Empty when there is no best guess yet or its sigma is unknown: before the
  /// estimator's first usable interval or event, for the mixture until it is fitted, and for a
  /// best guess whose 180 deg ambiguity is not yet resolved. Once converged it equals
  /// `yaw_sigma`; for a reported saved calibration it is the saved sigma, if any.
  std::optional<units::angle> best_guess_sigma{};
  /// Spread of the raw yaw values of the chosen component (1 sigma), and the naive standard
  /// error of its mean, sigma / sqrt(n_component), for comparison.
  units::angle yaw_spread{};
  units::angle yaw_standard_error{};
  /// Accelerating or braking events (runs of consecutive admitted samples) seen so far.
  std::size_t events = 0;
  /// Share of the driving needed for the estimator's target accuracy done so far, [0, 1].
  double progress = 0;
  /// Raw yaw values in the mixture, and the (weighted) count of the chosen component.
  double values_used = 0;
  double values_in_component = 0;
  /// Trip time from the first sample to the first converged estimate (0 when resumed from a
  /// converged saved calibration that is still in use).
  std::optional<units::time> converged_after{};
  /// Resumed from a saved calibration: the verdict on it, and whether the mount above is the
  /// saved one, the live one or both combined (`resume.source`). When the saved mount is
  /// reported, status and yaw_sigma are the saved ones; yaw_spread and yaw_standard_error are
  /// NaN (not saved); counters, values and progress are always this drive's.
  resume_status resume{};
  /// Remounts the estimator detected in this drive (calibrator::remounts() lists the latest).
  std::size_t remounts = 0;
  [[nodiscard]] bool resumed() const { return resume.verdict != resume_verdict::not_resumed; }
};

/// Counters of what happened to the samples (every sample is accounted for).
struct calibration_counters {
  std::size_t imu_samples = 0;
  std::size_t gps_fixes = 0;
  /// IMU samples whose time did not increase (rejected), non-finite values, no attitude.
  std::size_t rejected_time_order = 0;
  std::size_t rejected_non_finite = 0;
  /// IMU samples with a non-physical value (calibrator settings max_specific_force,
  /// max_angular_rate), rejected.
  std::size_t rejected_out_of_range = 0;
  /// IMU samples taken for a one-sample glitch (calibrator setting spike_window), rejected.
  std::size_t rejected_spike = 0;
  std::size_t rejected_no_attitude = 0;
  /// Samples right after a gap or a change of attitude source (no valid differences).
  std::size_t discontinuities = 0;
  /// Samples that failed the gate, and (for all_of gates) by the first failing member.
  std::size_t gated_out = 0;
  std::size_t gated_out_by[16] = {};
  /// Samples that passed the gate (and went to the estimator as such).
  std::size_t passed_gate = 0;
  std::size_t gps_rejected = 0;
  /// Fixes kept without their speed: a speed of exactly 0 while the positions moved faster than
  /// the calibrator's `placeholder_speed` (a logger's placeholder for "no speed"), or any 0 after
  /// such a one in a log that has given no other speed.
  std::size_t gps_speed_dropped = 0;
};

}  // namespace autocal
