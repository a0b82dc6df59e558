/// \file compass_baseline.hpp
/// The magnetometer-compass baseline the paper's Fig. 10 compares with (Almazán et al. 2013,
/// Section IV): the mount yaw from the compass alone, and the compass's world heading of the
/// vehicle for a given mount.
///
/// - `compass_baseline` streams IMU samples, magnetometer samples and GNSS fixes (in time order)
///   and estimates the mount yaw R_VS from the compass and the GNSS course, in constant memory
///   and without allocating per sample. At every GNSS fix that drives fast enough on a slowly
///   turning course it forms the true heading of the phone's level forward candidate (the
///   reference mount's forward axis) from the latest magnetometer sample, the up direction
///   (the phone's mean specific force or its attitude) and the WMM's declination at the fix,
///   and the difference with the GNSS course; the mount yaw is the circular mean of the
///   differences, with their spread and count. The estimate is a `mount_estimate`, the struct
///   the calibrator reports, so the two compare directly (same Euler convention, same forward
///   axis in phone coordinates).
/// - `compass_vehicle_heading` is the compass's true heading of the vehicle's forward axis
///   R_VS^T e_x from one magnetometer reading and the up direction, for a given mount (what
///   Fig. 10 plots against the GNSS-based heading); `compass_baseline::vehicle_heading` applies
///   it to the baseline's latest reading.
///
/// What the compass cannot see: the cabin's and the phone's hard and soft iron, interference and
/// drift all enter the heading. A hard iron b (fixed in the car, so fixed in phone axes) turns the
/// horizontal field H into H + b_h, a heading error that depends on the car's heading theta
/// (about |b_h|/H sin(theta + phi) for |b_h| << H): it averages out only over a drive that
/// spends equal time on all headings, so the mean carries a bias on real routes, and the
/// spread shows the rest. docs/magnetics.md ("Compass baseline and Fig. 10") has the figures.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>
#include <utility>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "autocal/estimate.hpp"
#include "autocal/frames.hpp"
#include "autocal/geodesy/wgs84.hpp"
#include "autocal/magnetics/world_magnetic_model.hpp"
#include "autocal/samples.hpp"
#include "autocal/units.hpp"

namespace autocal::magnetics {

/// Where the compass takes the vertical from.
enum class compass_up_source : unsigned char {
  /// The mean specific force of the IMU samples (an exponential mean, `up_time_constant`): a fixed
  /// mount keeps gravity's direction in phone axes but for road grade and bank, and the mean
  /// averages out vibration and most of the driving's accelerations.
  mean_specific_force,
  /// The phone's attitude (imu_sample::attitude, phone -> level): up = R_LS^T e_z. Samples
  /// without an attitude fall back to the mean specific force.
  attitude,
};

/// Settings of the compass baseline.
struct compass_baseline_settings {
  /// A fix is used only at or above this GNSS speed (the course is noisy, about
  /// velocity_sd / v rad, at low speed; none at standstill).
  units::velocity min_speed = 4.0 * units::meters_per_second;
  /// ... and only when the course turns slower than this between the fix and the previous one:
  /// |wrap(c_k - c_{k-1})| / (t_k - t_{k-1}) <= max_course_rate. A turning course lags the
  /// magnetometer by the GNSS latency.
  units::angular_velocity max_course_rate = units::degrees(2.0).value() * units::radians_per_second;
  /// The previous fix must be at most this old for the course rate to be formed (a fix after a
  /// longer gap, or the first one, is not used).
  units::time max_fix_gap = 2.5 * units::seconds;
  /// The latest magnetometer sample must be at most this far from the fix's time.
  units::time max_magnetometer_age = 0.25 * units::seconds;
  /// The vertical: mean specific force (default) or the phone's attitude.
  compass_up_source up_source = compass_up_source::mean_specific_force;
  /// Time constant tau of the mean specific force (alpha = 1 - exp(-dt/tau) per sample,
  /// normalised by the weight so far, so the first samples are not pulled toward zero).
  units::time up_time_constant = 30.0 * units::seconds;
  /// The reference mount whose forward axis is the level forward candidate and against which
  /// the Euler angles are reported; empty: the one nearest to the first up direction
  /// (`nearest_reference_mount`), kept for the rest of the drive.
  std::optional<reference_mount> reference{};
  /// Decimal year of the drive, for the WMM (`decimal_year`); a fix the model does not vouch
  /// for (outside its epoch, ...) is a counted rejection.
  double year = 2026.0;
  /// Height used when a fix has none (the WMM wants the height above the ellipsoid; a few
  /// hundred metres change the declination by far less than the compass's own errors).
  units::length default_height = 0.0 * units::meters;
  /// The compass's own refusals (field or axis near the vertical).
  compass_options compass{};
  /// Fixes used before the estimate is called converged.
  std::size_t min_fixes = 30;
};

/// What became of the inputs: every sample and fix is counted once in the first block, every
/// fix once more in the second.
struct compass_baseline_counters {
  std::size_t imu_samples = 0;
  std::size_t magnetometer_samples = 0;
  std::size_t gps_fixes = 0;
  /// Rejected inputs (bad data): a non-finite value, or a time not after the previous one.
  std::size_t rejected_imu_non_finite = 0;
  std::size_t rejected_imu_time_order = 0;
  std::size_t rejected_magnetometer_non_finite = 0;
  std::size_t rejected_magnetometer_time_order = 0;
  std::size_t rejected_fix_non_finite = 0;
  std::size_t rejected_fix_time_order = 0;
  /// Fixes without speed or without course.
  std::size_t fix_no_speed = 0;
  std::size_t fix_no_course = 0;
  /// Fixes below min_speed, turning faster than max_course_rate, or with no recent previous
  /// course to form the rate.
  std::size_t fix_slow = 0;
  std::size_t fix_turning = 0;
  std::size_t fix_no_previous_course = 0;
  /// Fixes without a magnetometer sample within max_magnetometer_age, or without an up direction.
  std::size_t fix_no_magnetometer = 0;
  std::size_t fix_no_up = 0;
  /// Fixes where the WMM does not vouch for the declination (magnetic_declination empty).
  std::size_t fix_no_declination = 0;
  /// Fixes where the compass refused the heading (compass_status not ok).
  std::size_t fix_compass_refused = 0;
  /// Fixes whose difference went into the mean.
  std::size_t fixes_used = 0;
};

/// The compass's true heading of the vehicle's forward axis for a given mount:
///   fwd_S = R_VS^T e_x,   psi = wrap(psi_m(fwd_S) + D),
/// psi_m from `magnetic_heading_si` (tilt compensation with the up direction), clockwise from
/// true north like gps_fix::course. `up_reading` is in Android's sign (imu_sample::specific_force
/// at rest, TYPE_GRAVITY): it points away from the Earth; only its direction is used.
[[nodiscard]] inline compass_heading compass_vehicle_heading(const magnetic_field3& field_phone,
                                                             const acceleration3& up_reading,
                                                             const Eigen::Quaterniond& rotation_vs,
                                                             units::angle declination,
                                                             const compass_options& options = {}) {
  const Eigen::Matrix3d r_vs = rotation_vs.normalized().toRotationMatrix();
  const Eigen::Vector3d forward_phone = r_vs.row(0).transpose();
  return tilt_compensated_heading(field_phone, up_reading, forward_phone, declination, options);
}

/// The magnetometer-compass estimate of the mount yaw (see the file comment).
///
/// Per used fix k, with u_k the up direction in phone axes, c the reference mount's forward
/// axis in phone axes (R_ref^T e_x), m_k the latest magnetometer reading and D_k the WMM's
/// declination at the fix's position and `settings.year`:
///   h_k   = wrap(psi_m(m_k, u_k, c) + D_k)          true heading of c levelled (its horizontal
///                                                    projection), clockwise from north
///   d_k   = wrap(course_k - h_k)                     the mount yaw this fix sees: with
///                                                    R_VS = Rz(y) R_ref the reference forward
///                                                    axis points y to the left of travel
/// and over the n fixes used:
///   S = sum sin d_k,  C = sum cos d_k,  R = sqrt(S^2 + C^2) / n
///   yaw = atan2(S, C)                                circular mean
///   spread = sqrt(-2 ln R)                           circular standard deviation
///   standard error = spread / sqrt(n)                (fixes 1 s apart are correlated; the
///                                                    compass's bias does not average out: this
///                                                    is a lower bound of the real uncertainty)
/// The mount: u = normalised sum of the u_k, c' = (c - (c.u) u)/|...| the levelled candidate,
///   fwd = c' cos(yaw) - (u x c') sin(yaw)            c' turned by -yaw about u
///   R_VS = [fwd^T; (u x fwd)^T; u^T]                 rows: forward, left, up in phone axes
/// reported as mount_angles(R_VS, reference), the calibrator's convention.
class compass_baseline {
 public:
  using settings_type = compass_baseline_settings;

  /// Takes the model (copied once, at construction) and the settings.
  explicit compass_baseline(world_magnetic_model model, compass_baseline_settings settings = {})
      : wmm_(std::move(model)), settings_(std::move(settings)) {
    if (settings_.reference) reference_ = *settings_.reference;
  }

  [[nodiscard]] const compass_baseline_settings& settings() const noexcept { return settings_; }
  [[nodiscard]] const compass_baseline_counters& counters() const noexcept { return counters_; }
  [[nodiscard]] const world_magnetic_model& model() const noexcept { return wmm_; }

  /// An IMU sample: updates the up direction. Rejected (counted) when a value is not finite or
  /// its time does not increase.
  void push(const imu_sample& s) {
    ++counters_.imu_samples;
    const double t = s.t.value();
    const Eigen::Vector3d f = s.specific_force.si<double>();
    const bool attitude_ok = !s.attitude || s.attitude->coeffs().allFinite();
    if (!std::isfinite(t) || !f.allFinite() || !attitude_ok) {
      ++counters_.rejected_imu_non_finite;
      return;
    }
    if (have_imu_ && !(t > last_imu_t_)) {
      ++counters_.rejected_imu_time_order;
      return;
    }
    // Mean specific force: m <- (1 - alpha) m + alpha f, w <- (1 - alpha) w + alpha, up = m / w.
    const double dt = have_imu_ ? t - last_imu_t_ : 0.0;
    const double tau = settings_.up_time_constant.value();
    const double alpha = !have_imu_ ? 1.0 : tau > 0 ? 1.0 - std::exp(-dt / tau) : 1.0;
    mean_force_ = (1.0 - alpha) * mean_force_ + alpha * f;
    mean_weight_ = (1.0 - alpha) * mean_weight_ + alpha;
    have_imu_ = true;
    last_imu_t_ = t;
    attitude_ = s.attitude;  // its up direction is taken when a fix needs it (up_direction)
  }

  /// A magnetometer sample: kept as the latest reading. Rejected (counted) when not finite or
  /// its time does not increase.
  void push(const magnetometer_sample& s) {
    ++counters_.magnetometer_samples;
    const double t = s.t.value();
    const Eigen::Vector3d m = s.field.si<double>();
    if (!std::isfinite(t) || !m.allFinite()) {
      ++counters_.rejected_magnetometer_non_finite;
      return;
    }
    if (have_mag_ && !(t > last_mag_t_)) {
      ++counters_.rejected_magnetometer_time_order;
      return;
    }
    have_mag_ = true;
    last_mag_t_ = t;
    field_ = m;
  }

  /// A GNSS fix: one difference d_k when it passes the conditions of the settings (every
  /// outcome counted, see compass_baseline_counters).
  void push(const gps_fix& fix) {
    ++counters_.gps_fixes;
    const double t = fix.t.value();
    const double lat = fix.latitude.value(), lon = fix.longitude.value();
    const bool finite = std::isfinite(t) && std::isfinite(lat) && std::isfinite(lon) &&
                        (!fix.speed || std::isfinite(fix.speed->value())) &&
                        (!fix.course || std::isfinite(fix.course->value())) &&
                        (!fix.altitude || std::isfinite(fix.altitude->value()));
    if (!finite) {
      ++counters_.rejected_fix_non_finite;
      return;
    }
    if (have_fix_ && !(t > last_fix_t_)) {
      ++counters_.rejected_fix_time_order;
      return;
    }
    const double previous_t = last_fix_t_;
    const bool had_fix = have_fix_;
    have_fix_ = true;
    last_fix_t_ = t;
    // The course of the previous fix is kept whatever became of it, so the rate can be formed.
    const bool had_course = have_previous_course_ && had_fix;
    const double previous_course = previous_course_;
    have_previous_course_ = false;
    if (fix.course) {
      previous_course_ = fix.course->value();
      have_previous_course_ = true;
    }
    if (!fix.speed) {
      ++counters_.fix_no_speed;
      return;
    }
    if (!fix.course) {
      ++counters_.fix_no_course;
      return;
    }
    if (!(fix.speed->value() >= settings_.min_speed.value())) {
      ++counters_.fix_slow;
      return;
    }
    const double dt = t - previous_t;
    if (!had_course || !(dt <= settings_.max_fix_gap.value())) {
      ++counters_.fix_no_previous_course;
      return;
    }
    const double rate = std::abs(wrap_pi(fix.course->value() - previous_course)) / dt;
    if (!(rate <= settings_.max_course_rate.value())) {
      ++counters_.fix_turning;
      return;
    }
    if (!have_mag_ || !(std::abs(t - last_mag_t_) <= settings_.max_magnetometer_age.value())) {
      ++counters_.fix_no_magnetometer;
      return;
    }
    const std::optional<Eigen::Vector3d> up = up_direction();
    if (!up) {
      ++counters_.fix_no_up;
      return;
    }
    const geodesy::geodetic_position where{fix.latitude, fix.longitude,
                                           fix.altitude ? *fix.altitude : settings_.default_height};
    const std::optional<units::angle> d = magnetic_declination(wmm_, where, settings_.year);
    if (!d) {
      ++counters_.fix_no_declination;
      return;
    }
    declination_ = d->value();
    have_declination_ = true;
    if (!reference_) reference_ = nearest_reference_mount<double>(*up);
    const Eigen::Vector3d candidate = reference_rotation<double>(*reference_).row(0).transpose();
    const compass_heading_si<double> h =
        magnetic_heading_si<double>(field_, *up, candidate, settings_.compass.min_angle_from_vertical.value());
    if (h.status != compass_status::ok) {
      ++counters_.fix_compass_refused;
      return;
    }
    const double heading = wrap_pi(h.magnetic_heading + declination_);
    const double difference = wrap_pi(fix.course->value() - heading);
    sum_sin_ += std::sin(difference);
    sum_cos_ += std::cos(difference);
    sum_up_ += *up;
    last_difference_ = difference;
    ++counters_.fixes_used;
  }

  /// The up direction in phone axes (unit), from the configured source; empty before the first
  /// IMU sample.
  [[nodiscard]] std::optional<Eigen::Vector3d> up_direction() const {
    if (settings_.up_source == compass_up_source::attitude && attitude_ && attitude_->norm() > 0) {
      const Eigen::Vector3d up = attitude_->normalized().conjugate() * Eigen::Vector3d::UnitZ();
      if (up.allFinite()) return up;
    }
    if (!have_imu_ || !(mean_weight_ > 0)) return std::nullopt;
    const Eigen::Vector3d m = mean_force_ / mean_weight_;
    const double n = m.norm();
    if (!(n > 0) || !std::isfinite(n)) return std::nullopt;
    return Eigen::Vector3d(m / n);
  }

  /// The latest used fix's difference d_k (mount yaw seen by one fix), radians; empty before.
  [[nodiscard]] std::optional<units::angle> last_difference() const {
    if (counters_.fixes_used == 0) return std::nullopt;
    return units::radians_of(last_difference_);
  }

  /// The reference mount in use (empty until the first up direction chose it, when not set).
  [[nodiscard]] std::optional<reference_mount> reference() const noexcept { return reference_; }

  /// The estimate (formulas in the class comment). Status: no_data before the first used fix,
  /// warming_up below settings.min_fixes, converged from then on. yaw_sigma and
  /// yaw_standard_error = spread / sqrt(n); yaw_spread = the circular standard deviation;
  /// values_used = values_in_component = n; progress = min(1, n / min_fixes).
  [[nodiscard]] mount_estimate estimate() const {
    mount_estimate e;
    const std::size_t n = counters_.fixes_used;
    e.reference = reference_.value_or(reference_mount::landscape);
    if (n == 0) return e;
    const double nd = static_cast<double>(n);
    const double yaw = std::atan2(sum_sin_, sum_cos_);
    const double r = std::min(1.0, std::hypot(sum_sin_, sum_cos_) / nd);
    const double spread = r > 0 ? std::sqrt(std::max(0.0, -2.0 * std::log(r))) : std::numeric_limits<double>::infinity();
    const Eigen::Vector3d u = sum_up_.normalized();
    const Eigen::Vector3d c = reference_rotation<double>(e.reference).row(0).transpose();
    Eigen::Vector3d level = c - c.dot(u) * u;
    if (!(level.norm() > 1e-9)) return e;  // cannot happen: such fixes were refused
    level.normalize();
    const Eigen::Vector3d forward = (std::cos(yaw) * level - std::sin(yaw) * u.cross(level)).normalized();
    Eigen::Matrix3d r_vs;
    r_vs.row(0) = forward.transpose();
    r_vs.row(1) = u.cross(forward).transpose();
    r_vs.row(2) = u.transpose();
    const euler_zyx<double> angles = mount_angles<double>(r_vs, e.reference);
    e.status = n >= settings_.min_fixes ? calibration_status::converged : calibration_status::warming_up;
    e.rotation_vs = Eigen::Quaterniond(r_vs).normalized();
    e.yaw = units::radians_of(angles.yaw);
    e.pitch = units::radians_of(angles.pitch);
    e.roll = units::radians_of(angles.roll);
    e.forward_axis_phone = forward;
    e.up_axis_phone = u;
    e.yaw_spread = units::radians_of(spread);
    e.yaw_standard_error = units::radians_of(spread / std::sqrt(nd));
    e.yaw_sigma = e.yaw_standard_error;
    e.values_used = e.values_in_component = nd;
    e.progress = settings_.min_fixes > 0 ? std::min(1.0, nd / static_cast<double>(settings_.min_fixes)) : 1.0;
    return e;
  }

  /// The compass's true heading of the vehicle (forward axis R_VS^T e_x of `rotation_vs`) from
  /// the latest magnetometer reading, the current up direction and the declination at the latest
  /// fix that had one (compass_vehicle_heading). Status invalid_input before a magnetometer
  /// sample, an IMU sample and a fix with a declination; no_gravity without an up direction.
  [[nodiscard]] compass_heading vehicle_heading(const Eigen::Quaterniond& rotation_vs) const {
    const std::optional<Eigen::Vector3d> up = up_direction();
    if (!have_mag_ || !have_declination_ || !up) {
      compass_heading h;
      const double nan = std::numeric_limits<double>::quiet_NaN();
      h.status = have_mag_ && have_declination_ ? compass_status::no_gravity : compass_status::invalid_input;
      h.true_heading = h.magnetic_heading = h.measured_inclination = units::radians_of(nan);
      return h;
    }
    return compass_vehicle_heading(magnetic_field3::from_si(field_), acceleration3::from_si(*up), rotation_vs,
                                   units::radians_of(declination_), settings_.compass);
  }

  /// Time of the latest accepted magnetometer sample (empty before the first).
  [[nodiscard]] std::optional<units::time> last_magnetometer_time() const {
    if (!have_mag_) return std::nullopt;
    return last_mag_t_ * units::seconds;
  }

 private:
  world_magnetic_model wmm_;
  compass_baseline_settings settings_;
  compass_baseline_counters counters_{};
  std::optional<reference_mount> reference_{};

  bool have_imu_ = false;
  double last_imu_t_ = 0;
  Eigen::Vector3d mean_force_ = Eigen::Vector3d::Zero();
  double mean_weight_ = 0;
  /// The latest IMU sample's attitude (phone -> level), if it had one.
  std::optional<Eigen::Quaterniond> attitude_{};

  bool have_mag_ = false;
  double last_mag_t_ = 0;
  Eigen::Vector3d field_ = Eigen::Vector3d::Zero();

  bool have_fix_ = false;
  double last_fix_t_ = 0;
  bool have_previous_course_ = false;
  double previous_course_ = 0;
  bool have_declination_ = false;
  double declination_ = 0;

  double sum_sin_ = 0, sum_cos_ = 0;
  Eigen::Vector3d sum_up_ = Eigen::Vector3d::Zero();
  double last_difference_ = 0;
};

}  // namespace autocal::magnetics
