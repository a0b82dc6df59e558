/// \file calibrator.hpp
/// The streaming calibrator: feed IMU samples and GNSS fixes in time order; ask at any time for
/// the current mount estimate. Templated on one configuration type (configs/defaults.hpp) that
/// names a policy per box; its memory is fixed by the configuration, never by the trip length,
/// and it allocates nothing per sample.
///
/// Per IMU sample (Fig. 3 of the paper):
///   attitude source -> filter (accel 3 + attitude channels, Eq. 1) -> gravity removal (Eq. 2-5)
///   -> raw yaw (Eq. 6) -> gates (Section III-C) -> estimator (Section III-D: ambiguity,
///   mixture, selection) -> mount R_VS = Rz(psi) Ry(pitch) Rx(roll) R_ref, with pitch and roll
///   from the long-term up direction unless the estimator gives the whole rotation.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>
#include <type_traits>

#include "autocal/attitude/attitude_source.hpp"
#include "autocal/configs/configuration.hpp"
#include "autocal/configs/defaults.hpp"
#include "autocal/estimate.hpp"
#include "autocal/estimators/estimator.hpp"
#include "autocal/frames.hpp"
#include "autocal/gravity/gravity_removal.hpp"
#include "autocal/samples.hpp"

namespace autocal {

/// What the calibrator computed for the latest IMU sample (for plots and diagnostics).
template <class T>
struct sample_trace {
  double t = 0;
  bool used = false;           ///< the sample reached the gate
  bool passed_gate = false;    ///< ... and passed it
  vec3<T> specific_force_filtered{vec3<T>::Zero()};
  vec3<T> vehicle_acceleration{vec3<T>::Zero()};
  vec3<T> up{vec3<T>::UnitZ()};
  /// The attitude source's R_LS for this sample (phone -> level; heading reference arbitrary).
  bool attitude_valid = false;
  quat<T> phone_to_level{quat<T>::Identity()};
  T raw_yaw = T(0);            ///< candidate mount yaw psi, radians
  T acceleration = T(0);       ///< magnitude the raw yaw was computed from
};

template <class Config>
class calibrator {
  static_assert(detail::assert_configuration<Config>::value,
                "autocal: calibrator<Config>: Config is not a valid configuration (see above)");

 public:
  using config = Config;

 private:
  // An invalid Config has been reported above; carry on with the defaults so that the compiler
  // says nothing more.
  using checked = std::conditional_t<is_configuration_v<Config>, Config, configs::defaults>;
  using T = typename checked::scalar;
  using attitude_policy = typename checked::attitude;
  using filter_policy = typename checked::filter;
  using gravity_policy = typename checked::gravity_removal;
  using raw_yaw_policy = typename checked::raw_yaw;
  using gate_policy = typename checked::gate;
  using estimator_policy = estimator_of_t<checked>;

  using gravity_type = bind_t<gravity_policy, T>;
  static constexpr int attitude_channels = gravity_type::attitude_channels;
  using attitude_signal = typename gravity_type::signal_type;
  using filter_type = bind_t<filter_policy, T>;
  using landscape_type = bind_t<gravity::landscape_angles, T>;

 public:
  using scalar = T;
  using estimator_type = bind_t<estimator_policy, T>;

  /// Every policy's parameters, plus the calibrator's own.
  struct settings {
    typename attitude_policy::parameters attitude{};
    typename filter_policy::parameters filter{};
    typename gravity_policy::parameters gravity_removal{};
    typename raw_yaw_policy::parameters raw_yaw{};
    typename gate_policy::parameters gate{};
    /// The estimator's (for the paper's: mixture, selection, warm_up, ambiguity, refit_interval).
    typename estimator_policy::parameters estimator{};
    /// A gap between IMU samples longer than this restarts the filters.
    units::time max_gap = 1.0 * units::seconds;
    /// A GNSS fix older than this no longer describes the vehicle's speed.
    units::time gnss_timeout = 2.5 * units::seconds;
  };

  /// The configuration's default settings (each policy's defaults, then `Config::adjust`).
  [[nodiscard]] static settings default_settings() {
    settings s{};
    detail::adjust_settings<Config>(s);
    return s;
  }

  explicit calibrator(const settings& s = default_settings())
      : settings_(s),
        attitude_(s.attitude),
        gravity_(s.gravity_removal),
        raw_yaw_(s.raw_yaw),
        gate_(s.gate),
        estimator_(s.estimator),
        accel_filters_{make_filter(signal_kind::acceleration), make_filter(signal_kind::acceleration),
                       make_filter(signal_kind::acceleration)},
        attitude_filters_(make_attitude_filters(std::make_index_sequence<attitude_channels>{})) {}

  /// Feeds one IMU sample. Samples must come in increasing time; others are counted and skipped.
  void push(const imu_sample& s) {
    ++counters_.imu_samples;
    trace_ = sample_trace<T>{};
    const double t = s.t.value();
    trace_.t = t;
    if (!std::isfinite(t) || (has_last_ && !(t > last_t_))) {
      ++counters_.rejected_time_order;
      return;
    }
    const vec3<T> f = s.specific_force.si<T>();
    if (!f.allFinite()) {
      ++counters_.rejected_non_finite;
      return;
    }
    const double dt = has_last_ ? t - last_t_ : 0.0;
    bool continuous = has_last_;
    if (has_last_ && dt > settings_.max_gap.value()) {
      restart_filters();
      continuous = false;
    }
    last_t_ = t;
    has_last_ = true;
    if (!first_t_) first_t_ = t;

    const attitude::attitude_output<T> att = attitude_.update(s, dt);
    if (!att.valid) {
      ++counters_.rejected_no_attitude;
      previous_valid_ = false;
      return;
    }
    trace_.attitude_valid = true;
    trace_.phone_to_level = att.phone_to_level;
    continuous = continuous && att.continuous && previous_valid_;
    // The real time step, even across a discontinuity: a filter restarted by a gap ignores it.
    const T fdt = static_cast<T>(dt);

    // Eq. 1: filter the specific force and the attitude signals, channel by channel.
    vec3<T> f_filtered;
    for (int i = 0; i < 3; ++i) f_filtered(i) = accel_filters_[i].update(f(i), fdt);
    const attitude_signal signal = gravity_.attitude_signal(att.up);
    attitude_signal signal_filtered;
    for (int i = 0; i < attitude_channels; ++i)
      signal_filtered(i) = attitude_filters_[i].update(signal(i), fdt);

    // Eq. 2-5: gravity removal.
    const vec3<T> up = gravity_.up_from_signal(signal_filtered);
    const vec3<T> a_vehicle = gravity_.vehicle_acceleration(f_filtered, signal_filtered);
    up_sum_ += up.template cast<double>();
    ++up_count_;
    trace_.specific_force_filtered = f_filtered;
    trace_.vehicle_acceleration = a_vehicle;
    trace_.up = up;

    const bool had_previous = previous_valid_;
    const vec3<T> previous_up = previous_up_;
    const typename landscape_type::signal_type previous_angles = previous_angles_;
    const typename landscape_type::signal_type angles = landscape_.attitude_signal(up);
    previous_up_ = up;
    previous_angles_ = angles;
    previous_valid_ = true;
    if (!continuous || !had_previous) {
      ++counters_.discontinuities;
      return;
    }

    // Eq. 6: raw yaw, against a reference mount fixed once the first value is kept.
    estimators::estimator_sample<T> in;
    in.t = t;
    in.dt = fdt;
    in.specific_force = f;
    in.specific_force_filtered = f_filtered;
    in.up = up;
    in.up_mean = mean_up();
    in.reference = reference_ ? *reference_ : raw_yaw_.reference_for(in.up_mean);
    yaw::raw_yaw_input<T> ri;
    ri.specific_force = f_filtered;
    ri.vehicle_acceleration = a_vehicle;
    ri.up = up;
    ri.up_mean = in.up_mean;
    ri.reference = in.reference;
    in.raw = raw_yaw_(ri);
    trace_.used = true;
    trace_.raw_yaw = in.raw.yaw;
    trace_.acceleration = in.raw.magnitude;

    // Section III-C: the straight-line gates.
    gates::gate_input<T>& g = in.gate;
    g.dt = fdt;
    g.delta_heading = att.delta_heading;
    g.delta_roll = angles(0) - previous_angles(0);
    g.delta_pitch = angles(1) - previous_angles(1);
    g.tilt_change = std::atan2(up.cross(previous_up).norm(), up.dot(previous_up));
    g.acceleration = in.raw.magnitude;
    if (gnss_valid_ && t - gnss_t_ <= settings_.gnss_timeout.value()) {
      if (gnss_speed_) g.speed = static_cast<T>(*gnss_speed_);
      if (gnss_acceleration_) g.gnss_acceleration = static_cast<T>(*gnss_acceleration_);
    }
    in.passed_gate = pass_gate(g);
    if (in.passed_gate) ++counters_.passed_gate;
    trace_.passed_gate = in.passed_gate;
    if (in.passed_gate && !reference_) reference_ = in.reference;
    estimator_.add(in);
  }

  /// Feeds one GNSS fix (speed over ground, when present, gives the vehicle's speed and
  /// the sign of its longitudinal acceleration).
  void push(const gps_fix& fix) {
    ++counters_.gps_fixes;
    const double t = fix.t.value();
    if (!std::isfinite(t) || (gnss_valid_ && !(t > gnss_t_))) {
      ++counters_.gps_rejected;
      return;
    }
    std::optional<double> speed;
    if (fix.speed && std::isfinite(fix.speed->value()) && fix.speed->value() >= 0)
      speed = fix.speed->value();
    gnss_acceleration_.reset();
    if (speed && gnss_valid_ && gnss_speed_ && t - gnss_t_ <= settings_.gnss_timeout.value())
      gnss_acceleration_ = (*speed - *gnss_speed_) / (t - gnss_t_);
    gnss_speed_ = speed;
    gnss_t_ = t;
    gnss_valid_ = true;
    estimator_.add_fix(fix);
  }

  /// Brings the estimate up to date now (the estimator refits as data arrive; call this at the
  /// end of a trip to use the last few values too).
  void refit() { estimator_.refit(); }

  /// The current mount estimate.
  [[nodiscard]] mount_estimate estimate() const {
    mount_estimate e;
    if (up_count_ == 0) return e;
    const estimators::estimator_result<T> r = estimator_.result();
    e.status = r.status == calibration_status::no_data ? calibration_status::warming_up : r.status;
    const bool has_yaw = r.status == calibration_status::converged ||
                         (r.status == calibration_status::warming_up && (r.rotation || r.best_guess));
    mat3<double> r_vs;
    if (r.rotation) {
      r_vs = r.rotation->template cast<double>();
      e.reference = nearest_reference_mount<double>(r_vs.row(2).transpose());
    } else {
      const vec3<T> up_mean = mean_up();
      e.reference = reference_ ? *reference_ : raw_yaw_.reference_for(up_mean);
      const mat3<double> r_ref = reference_rotation<double>(e.reference);
      const euler_zyx<double> tilt = tilt_from_up<double>(r_ref * up_mean.template cast<double>());
      const double yaw = has_yaw ? static_cast<double>(r.yaw) : 0.0;
      r_vs = mount_rotation(euler_zyx<double>{yaw, tilt.pitch, tilt.roll}, e.reference);
    }
    const euler_zyx<double> angles = mount_angles(r_vs, e.reference);
    e.rotation_vs = Eigen::Quaterniond(r_vs).normalized();
    e.yaw = units::radians_of(angles.yaw);
    e.pitch = units::radians_of(angles.pitch);
    e.roll = units::radians_of(angles.roll);
    e.forward_axis_phone = r_vs.row(0).transpose();
    e.up_axis_phone = r_vs.row(2).transpose();
    e.values_used = r.values;
    e.events = r.events;
    e.values_in_component = r.values_in_component;
    e.progress = r.progress;
    if (e.converged()) {
      e.yaw_sigma = units::radians_of(static_cast<double>(r.sigma_yaw));
      e.yaw_spread = units::radians_of(static_cast<double>(r.spread));
      e.yaw_standard_error = units::radians_of(static_cast<double>(r.spread) /
                                               std::sqrt(std::max(1.0, r.values_in_component)));
    }
    if (r.converged_at && first_t_) e.converged_after = (*r.converged_at - *first_t_) * units::seconds;
    return e;
  }

  [[nodiscard]] const calibration_counters& counters() const { return counters_; }
  [[nodiscard]] const sample_trace<T>& last_sample() const { return trace_; }
  [[nodiscard]] const settings& current_settings() const { return settings_; }
  /// The estimator (for the paper's, `estimator().mixture()` is the fitted mixture: Fig. 8).
  [[nodiscard]] const estimator_type& estimator() const { return estimator_; }

 private:
  filter_type make_filter(signal_kind kind) const { return filter_type(settings_.filter, kind); }
  template <std::size_t... I>
  std::array<filter_type, attitude_channels> make_attitude_filters(std::index_sequence<I...>) const {
    return {((void)I, make_filter(signal_kind::attitude))...};
  }
  void restart_filters() {
    for (filter_type& f : accel_filters_) f.reset();
    for (filter_type& f : attitude_filters_) f.reset();
    attitude_.reset();
    previous_valid_ = false;
  }
  [[nodiscard]] vec3<T> mean_up() const {
    const Eigen::Vector3d m = up_count_ > 0 ? Eigen::Vector3d(up_sum_ / double(up_count_))
                                            : Eigen::Vector3d(Eigen::Vector3d::UnitZ());
    const double n = m.norm();
    return n > 0 ? vec3<T>((m / n).template cast<T>()) : vec3<T>(vec3<T>::UnitZ());
  }
  bool pass_gate(const gates::gate_input<T>& g) {
    if constexpr (detail::has_first_failure<bind_t<gate_policy, T>, T>::value) {
      const int failed = gate_.first_failure(g);
      if (failed < 0) return true;
      ++counters_.gated_out;
      if (failed < 16) ++counters_.gated_out_by[failed];
      return false;
    } else {
      if (gate_(g)) return true;
      ++counters_.gated_out;
      return false;
    }
  }

  settings settings_;
  bind_t<attitude_policy, T> attitude_;
  gravity_type gravity_;
  landscape_type landscape_{};
  bind_t<raw_yaw_policy, T> raw_yaw_;
  bind_t<gate_policy, T> gate_;
  estimator_type estimator_;
  std::array<filter_type, 3> accel_filters_;
  std::array<filter_type, attitude_channels> attitude_filters_;

  calibration_counters counters_{};
  sample_trace<T> trace_{};
  bool has_last_ = false;
  double last_t_ = 0;
  std::optional<double> first_t_{};
  bool previous_valid_ = false;
  vec3<T> previous_up_{vec3<T>::UnitZ()};
  /// The previous sample's landscape roll and pitch (the paper's gates difference them).
  typename landscape_type::signal_type previous_angles_{landscape_type::signal_type::Zero()};
  Eigen::Vector3d up_sum_{Eigen::Vector3d::Zero()};
  std::size_t up_count_ = 0;
  std::optional<reference_mount> reference_{};

  bool gnss_valid_ = false;
  double gnss_t_ = 0;
  std::optional<double> gnss_speed_{};
  std::optional<double> gnss_acceleration_{};
};

}  // namespace autocal
