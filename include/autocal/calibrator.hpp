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
///
/// Persistence (docs/persistence.md): `save()` gives the record of the current estimate
/// (persistence/saved_calibration.hpp); `resume(record)` starts from one, reporting the saved
/// mount from the first sample while checking that the phone has not moved (its long-term up
/// direction, then the live yaw, and the estimator's remounts), and combining saved and live by
/// inverse variance once both agree; the verdict is `mount_estimate::resume`.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "autocal/attitude/attitude_source.hpp"
#include "autocal/configs/configuration.hpp"
#include "autocal/configs/defaults.hpp"
#include "autocal/detail/ring_buffer.hpp"
#include "autocal/detail/spike_check.hpp"
#include "autocal/estimate.hpp"
#include "autocal/estimators/estimator.hpp"
#include "autocal/frames.hpp"
#include "autocal/geodesy/wgs84.hpp"
#include "autocal/gravity/gravity_removal.hpp"
#include "autocal/persistence/saved_calibration.hpp"
#include "autocal/samples.hpp"

namespace autocal {

namespace detail {
template <class G, class = void>
struct has_member_names : std::false_type {};
template <class G>
struct has_member_names<G, std::void_t<decltype(std::string_view(G::member_name(std::size_t{})))>>
    : std::true_type {};

template <class E, class = void>
struct has_remount_history : std::false_type {};
template <class E>
struct has_remount_history<E, std::void_t<decltype(std::declval<const E&>().remount_history())>>
    : std::true_type {};

/// The latest remounts an estimator has detected, merged in time over a composition's parts
/// like `remounts_of`; empty for estimators that do not detect remounts.
template <class E>
[[nodiscard]] estimators::remount_log remount_history_of(const E& e) {
  if constexpr (has_remount_history<E>::value) {
    return e.remount_history();
  } else if constexpr (has_primary_and_fallback<E>::value) {
    const estimators::remount_log a = remount_history_of(e.primary()), b = remount_history_of(e.fallback());
    estimators::remount_log out;
    std::size_t i = 0, j = 0;
    while (i < a.size() || j < b.size()) {
      if (j >= b.size() || (i < a.size() && a[i].t <= b[j].t)) out.push(a[i++]);
      else out.push(b[j++]);
    }
    out.total = a.total + b.total;
    return out;
  } else if constexpr (has_inner<E>::value) {
    return remount_history_of(e.inner());
  } else {
    (void)e;
    return {};
  }
}

/// The yaw of mount `to` relative to mount `from` about the vehicle's vertical, radians: the
/// heading of `from`'s forward axis seen in `to`'s vehicle frame, atan2(g_y, g_x) with
/// g = R_to R_from^T e_x (so that R_to = Rz(dpsi) R_from when both share the up axis).
[[nodiscard]] inline double yaw_between(const Eigen::Matrix3d& from, const Eigen::Matrix3d& to) {
  const Eigen::Vector3d g = to * from.row(0).transpose();
  return std::atan2(g.y(), g.x());
}
}  // namespace detail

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
    /// Non-physical samples are counted and skipped (`rejected_out_of_range`): a specific force
    /// component beyond `max_specific_force` or an angular rate component beyond
    /// `max_angular_rate` (phone gyros saturate near 35 rad/s). 32 g is the widest full scale
    /// of phone accelerometers (most saturate at 8 or 16 g): a larger value cannot come from
    /// one, and a filter fed with it points the same way for seconds after (a burst of
    /// identical raw yaws a mixture takes for the densest peak).
    units::acceleration max_specific_force = 32.0 * units::standard_gravity_si * units::meters_per_second_squared;
    units::angular_velocity max_angular_rate = 100.0 * units::radians_per_second;
    /// Glitches within that range are counted and skipped (`rejected_spike`): a sample with a
    /// specific force component farther from the median of the latest `spike_window` samples
    /// taken than max(`spike_robust_sigmas` * 1.4826 MAD, `spike_floor`) (a causal Hampel
    /// identifier, detail/spike_check.hpp). A vehicle's acceleration cannot change by a g
    /// between two samples; a glitch, once filtered, points the same way for seconds (as
    /// above). A run of such samples longer than `spike_max_duration` is a real change (the
    /// phone handled): the check restarts from it. `spike_window` 0 turns the check off
    /// (configs::paper does: it is not the paper's); at most 31.
    std::size_t spike_window = 9;
    double spike_robust_sigmas = 6.0;
    units::acceleration spike_floor = 1.0 * units::standard_gravity_si * units::meters_per_second_squared;
    units::time spike_max_duration = 0.5 * units::seconds;
    /// A GNSS fix older than this no longer describes the vehicle's speed.
    units::time gnss_timeout = 2.5 * units::seconds;
    /// A fix whose speed is exactly 0 while its position moved faster than this since a fix
    /// 0.9-5 s before (and by more than 3 times the larger of their horizontal accuracies, when
    /// given) is kept without its speed (`gps_speed_dropped`): loggers write 0 where the
    /// receiver gave no speed (Android's Location.getSpeed() without hasSpeed()), and a car
    /// that seems to stand while it drives makes no event. A receiver at a stop reads 0 while
    /// its positions wander by a metre or two, not tens. Once one such 0 is found in a log
    /// that has given no other speed than 0, every later 0 is dropped too: such a logger writes
    /// 0 for every fix, and its zeros at a crawl (too slow for the check) would pass for stops.
    /// 0 turns the check off.
    units::velocity placeholder_speed = 5.0 * units::meters_per_second;
    /// The checks and the combination when started from a saved calibration (`resume`).
    resume_parameters resume{};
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
        attitude_filters_(make_attitude_filters(std::make_index_sequence<attitude_channels>{})),
        spikes_(s.spike_window, s.spike_robust_sigmas, s.spike_floor.value(), s.spike_max_duration.value()) {}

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
    const bool rate_out_of_range =
        s.angular_rate && s.angular_rate->si<double>().allFinite() &&
        !(s.angular_rate->si<double>().cwiseAbs().maxCoeff() <= settings_.max_angular_rate.value());
    if (!(static_cast<double>(f.cwiseAbs().maxCoeff()) <= settings_.max_specific_force.value()) || rate_out_of_range) {
      ++counters_.rejected_out_of_range;
      return;
    }
    const double dt = has_last_ ? t - last_t_ : 0.0;
    const bool gap = has_last_ && dt > settings_.max_gap.value();
    if (gap) spikes_.reset();
    if (spikes_.is_spike(t, f.template cast<double>())) {
      ++counters_.rejected_spike;
      return;
    }
    bool continuous = has_last_;
    if (gap) {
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
    if (quiet_for_up(t, dt, att.delta_heading)) {
      mount_up_sum_ += up.template cast<double>();
      ++mount_up_count_;
      mount_up_time_ += dt;
    }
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
      after_sample(t);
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
    in.phone_to_level = att.phone_to_level;
    if (s.angular_rate) {
      const vec3<T> w = s.angular_rate->si<T>();
      if (w.allFinite()) in.angular_rate = w;
    }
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
    after_sample(t);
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
    const std::optional<position_record> here = position_of(fix);
    if (speed && *speed != 0.0) nonzero_speed_seen_ = true;
    const bool placeholder =
        speed && *speed == 0.0 &&
        ((here && moved_faster_than(*here, settings_.placeholder_speed.value())) || only_placeholder_zeros());
    if (here) positions_.push_back(*here);
    if (placeholder) {
      ++counters_.gps_speed_dropped;
      speed.reset();
    }
    gnss_acceleration_.reset();
    if (speed && gnss_valid_ && gnss_speed_ && t - gnss_t_ <= settings_.gnss_timeout.value())
      gnss_acceleration_ = (*speed - *gnss_speed_) / (t - gnss_t_);
    gnss_speed_ = speed;
    gnss_t_ = t;
    gnss_valid_ = true;
    if (!placeholder) {
      estimator_.add_fix(fix);
      return;
    }
    gps_fix without_speed = fix;
    without_speed.speed.reset();
    estimator_.add_fix(without_speed);
  }

  /// Brings the estimate up to date now (the estimator refits as data arrive; call this at the
  /// end of a trip to use the last few values too), and the resume checks with it.
  void refit() {
    estimator_.refit();
    if (saved_ && resume_.verdict != resume_verdict::rejected && has_last_) {
      const estimators::estimator_result<T> r = estimator_.result();
      check_yaw(last_t_, r);
      update_chain(last_t_, r);
    }
  }

  /// Starts from a saved calibration (the previous drive's `save()`, or
  /// persistence::read_saved_calibration): from now on, and before any sample, the estimate is
  /// the saved mount (its status, its yaw sigma, `resume.source` saved, verdict pending), while
  /// at every sample (settings.resume, persistence/saved_calibration.hpp):
  /// 1. up check: once `up_check_after` of quiet data exist, the live long-term up direction in
  ///    phone axes more than `max_up_change` from the saved one rejects it ("phone moved");
  /// 2. yaw check: once the live estimate has converged (its own sigma) on at least
  ///    `yaw_check_min_events` events, |yaw_live - yaw_saved| > yaw_sigmas *
  ///    sqrt(sigma_live^2 + sigma_saved^2) for `yaw_reject_after` rejects it (a rotation about
  ///    the vertical leaves gravity unchanged);
  /// 3. a remount detected by the estimator rejects it.
  /// Both checks passed: accepted, and while the live estimate is converged the reported yaw is
  /// the inverse-variance combination (w = 1/sigma^2, sigma raised to `min_sigma`):
  ///   yaw = yaw_saved + w_live / (w_live + w_saved) (yaw_live - yaw_saved),
  ///   sigma = (w_live + w_saved)^(-1/2),
  /// with the live pitch and roll (`resume.source` combined). With `chain` (configs::accurate),
  /// a live best guess not yet accepted or converged is combined the same way as long as it
  /// agrees (`resume.chained`; resume_parameters: short drives add up). Sigmas have
  /// `repeated_sigma` taken out before and put back after. Rejected: the saved mount is
  /// dropped for good and the live estimate alone is reported. May be called at any time; a
  /// second call replaces the first. Throws std::invalid_argument for an invalid record
  /// (`invalid_reason`).
  void resume(const saved_calibration& saved) {
    if (const std::optional<std::string> why = invalid_reason(saved))
      throw std::invalid_argument("autocal: calibrator::resume: " + *why);
    saved_ = saved;
    saved_rotation_ = saved.rotation_vs.normalized().toRotationMatrix();
    saved_up_ = saved.up_phone.normalized();
    resume_ = resume_status{};
    resume_.verdict = resume_verdict::pending;
    resume_.source = estimate_source::saved;
    resume_.up_limit = settings_.resume.max_up_change;
    resume_.saved_drives = saved.drives;
    resume_.saved_events = saved.events;
    resume_.saved_yaw_sigma = saved.yaw_sigma;
    yaw_disagrees_since_.reset();
    chain_converged_ = saved.status == calibration_status::converged;
    chain_converged_at_.reset();
  }

  /// The record of the current estimate, to resume from in the next drive (write it with
  /// persistence::write_saved_calibration); nothing before any data (not resumed, no sample).
  /// The mount, status, reference and yaw sigma are `estimate()`'s. What it rests on:
  /// - the saved mount reported (pending, or accepted but the live not converged): the saved
  ///   record as it was (its up direction, drives and events), saved again with new times;
  /// - combined (also chained): drives = saved + 1, events = saved + this drive's, up = the
  ///   mean of the saved up, weighted by its drives, and this drive's:
  ///   normalize(drives_saved up_saved + up_live);
  /// - live (not resumed, or rejected): drives = 1, this drive's events and up direction.
  /// The yaw sigma is saved once converged, and with `resume.chain` also before (the best
  /// guess's, for the next drive to add to). The up direction is `mount_up()`. `configuration`
  /// names it (empty: the resumed record's name);
  /// `unix_time` is the wall-clock time to record, if known; the trip time is the last sample's.
  [[nodiscard]] std::optional<saved_calibration> save(std::string_view configuration = {},
                                                      std::optional<units::time> unix_time = std::nullopt) const {
    const mount_estimate e = estimate();
    if (e.status == calibration_status::no_data) return std::nullopt;
    saved_calibration s;
    if (!configuration.empty()) s.configuration = std::string(configuration);
    else if (saved_) s.configuration = saved_->configuration;
    if (e.resume.source == estimate_source::saved && saved_) {
      s.status = saved_->status;
      s.rotation_vs = saved_->rotation_vs;
      s.reference = saved_->reference;
      s.yaw_sigma = saved_->yaw_sigma;
      s.up_phone = saved_->up_phone;
      s.drives = saved_->drives;
      s.events = saved_->events;
    } else {
      s.status = e.status;
      s.rotation_vs = e.rotation_vs;
      s.reference = e.reference;
      if (e.converged()) s.yaw_sigma = e.yaw_sigma;
      else if (settings_.resume.chain) s.yaw_sigma = e.best_guess_sigma;
      s.up_phone = mount_up();
      const bool combined = e.resume.source == estimate_source::combined && saved_;
      // The up direction of all the record's drives: each drive's own holds the grade of the
      // roads it drove (a degree or two in a short drive), which averages out over drives.
      if (combined) s.up_phone = (static_cast<double>(saved_->drives) * saved_->up_phone + s.up_phone).normalized();
      s.drives = combined ? saved_->drives + 1 : 1;
      s.events = (combined ? saved_->events : 0) + e.events;
    }
    if (has_last_) s.saved_at_trip_time = last_t_ * units::seconds;
    else if (saved_) s.saved_at_trip_time = saved_->saved_at_trip_time;
    s.saved_at_unix_time = unix_time;
    return s;
  }

  /// The resumed saved calibration, if any (as given to `resume`).
  [[nodiscard]] const std::optional<saved_calibration>& resumed_from() const { return saved_; }

  /// The current mount estimate: the live one, or when resumed the saved one, or both combined
  /// (see `resume`; `resume.source` says which, `resume.chained` whether by chaining).
  [[nodiscard]] mount_estimate estimate() const {
    const estimators::estimator_result<T> r = estimator_.result();
    mount_estimate e = live_estimate(r);
    if (!saved_) return e;
    e.resume = resume_;
    e.resume.source = estimate_source::live;
    if (resume_.verdict == resume_verdict::rejected) return e;
    if (resume_.verdict == resume_verdict::accepted && live_converged(r)) {
      if (!settings_.resume.combine) return e;
      return combined_estimate(e, r);
    }
    if (const std::optional<chain_terms> c = chain_terms_of(r)) return chained_estimate(e, *c);
    return saved_estimate(e);
  }

  /// The long-term up direction in phone axes (unit): the mean of the attitude's up over quiet
  /// samples (see resume_parameters::quiet_acceleration) since the start or the estimator's
  /// latest remount (all samples' mean before any quiet one): what the resume's up check
  /// compares and `save` records.
  [[nodiscard]] Eigen::Vector3d mount_up() const {
    return mount_up_count_ > 0 ? Eigen::Vector3d(mount_up_sum_.normalized())
                               : Eigen::Vector3d(mean_up().template cast<double>());
  }

  [[nodiscard]] const calibration_counters& counters() const { return counters_; }
  /// What `counters().gated_out_by[i]` counts: the name of the gate's member i (an all_of
  /// gate; empty for a gate without members).
  [[nodiscard]] static std::vector<std::string_view> gate_members() {
    std::vector<std::string_view> names;
    if constexpr (detail::has_member_names<bind_t<gate_policy, T>>::value) {
      for (std::size_t i = 0; i < 16; ++i) {
        const std::string_view n = bind_t<gate_policy, T>::member_name(i);
        if (n.empty()) break;
        names.push_back(n);
      }
    }
    return names;
  }
  /// The latest remounts the estimator detected (at most estimators::remount_log::capacity,
  /// oldest first; `estimate().remounts` counts all), with trip times since the first sample.
  [[nodiscard]] std::vector<remount_record> remounts() const {
    const estimators::remount_log log = detail::remount_history_of(estimator_);
    std::vector<remount_record> out;
    out.reserve(log.size());
    for (std::size_t i = 0; i < log.size(); ++i) {
      const estimators::remount_log::entry& x = log[i];
      remount_record r;
      r.after = (x.t - first_t_.value_or(x.t)) * units::seconds;
      r.cause = x.cause;
      r.tilt = units::radians_of(x.tilt);
      r.carry = x.carry;
      if (std::isfinite(x.carried_sigma)) r.carried_sigma = units::radians_of(x.carried_sigma);
      out.push_back(r);
    }
    return out;
  }
  [[nodiscard]] const sample_trace<T>& last_sample() const { return trace_; }
  [[nodiscard]] const settings& current_settings() const { return settings_; }
  /// The estimator (for the paper's, `estimator().mixture()` is the fitted mixture: Fig. 8).
  [[nodiscard]] const estimator_type& estimator() const { return estimator_; }

 private:
  /// R_VS and its reference from the estimator's result (pitch and roll from the long-term up
  /// direction unless the estimator gives the whole rotation).
  struct live_mount {
    mat3<double> r_vs;
    reference_mount reference;
  };
  [[nodiscard]] live_mount live_rotation(const estimators::estimator_result<T>& r) const {
    live_mount m;
    if (r.rotation) {
      m.r_vs = r.rotation->template cast<double>();
      m.reference = nearest_reference_mount<double>(m.r_vs.row(2).transpose());
    } else {
      const vec3<T> up_mean = mean_up();
      m.reference = reference_ ? *reference_ : raw_yaw_.reference_for(up_mean);
      const mat3<double> r_ref = reference_rotation<double>(m.reference);
      const euler_zyx<double> tilt = tilt_from_up<double>(r_ref * up_mean.template cast<double>());
      const double yaw = estimators::holds_yaw(r) ? static_cast<double>(r.yaw) : 0.0;
      m.r_vs = mount_rotation(euler_zyx<double>{yaw, tilt.pitch, tilt.roll}, m.reference);
    }
    return m;
  }

  /// Sets the rotation and everything derived from it.
  static void set_rotation(mount_estimate& e, const mat3<double>& r_vs, reference_mount reference) {
    e.reference = reference;
    const euler_zyx<double> angles = mount_angles(r_vs, reference);
    e.rotation_vs = Eigen::Quaterniond(r_vs).normalized();
    e.yaw = units::radians_of(angles.yaw);
    e.pitch = units::radians_of(angles.pitch);
    e.roll = units::radians_of(angles.roll);
    e.forward_axis_phone = r_vs.row(0).transpose();
    e.up_axis_phone = r_vs.row(2).transpose();
  }

  /// This drive's estimate alone.
  [[nodiscard]] mount_estimate live_estimate(const estimators::estimator_result<T>& r) const {
    mount_estimate e;
    e.remounts = detail::remounts_of(estimator_);
    if (up_count_ == 0) return e;
    e.status = r.status == calibration_status::no_data ? calibration_status::warming_up : r.status;
    const live_mount m = live_rotation(r);
    set_rotation(e, m.r_vs, m.reference);
    e.yaw_estimated = estimators::holds_yaw(r);
    e.values_used = r.values;
    e.events = r.events;
    e.values_in_component = r.values_in_component;
    e.progress = r.progress;
    if (const std::optional<double> sigma = best_guess_sigma_of(r)) e.best_guess_sigma = units::radians_of(*sigma);
    if (e.converged()) {
      e.yaw_sigma = units::radians_of(static_cast<double>(r.sigma_yaw));
      e.best_guess_sigma = e.yaw_sigma;
      e.yaw_spread = units::radians_of(static_cast<double>(r.spread));
      e.yaw_standard_error = units::radians_of(static_cast<double>(r.spread) /
                                               std::sqrt(std::max(1.0, r.values_in_component)));
    }
    if (r.converged_at && first_t_) e.converged_after = (*r.converged_at - *first_t_) * units::seconds;
    return e;
  }

  /// The live best guess's own yaw sigma, when it has one: pi (in T) is the estimators'
  /// "unknown" (a yaw sigma that large says nothing).
  [[nodiscard]] static std::optional<double> best_guess_sigma_of(const estimators::estimator_result<T>& r) {
    const double sigma = static_cast<double>(r.sigma_yaw);
    if (estimators::holds_yaw(r) && std::isfinite(sigma) && sigma > 0 && sigma < static_cast<double>(pi_v<T>)) return sigma;
    return std::nullopt;
  }

  /// The live estimate counts for the yaw check and the combination once converged (its own
  /// sigma).
  [[nodiscard]] bool live_converged(const estimators::estimator_result<T>& r) const {
    return up_count_ > 0 && r.status == calibration_status::converged &&
           std::isfinite(static_cast<double>(r.sigma_yaw));
  }
  [[nodiscard]] double floored(double sigma) const {
    return std::max(sigma, settings_.resume.min_sigma.value());
  }
  /// The saved record's sigma (floored), infinite when it has none to count: no sigma, or
  /// an unconverged record without `chain`.
  [[nodiscard]] double saved_sigma() const {
    if (!saved_ || !saved_->yaw_sigma ||
        (saved_->status != calibration_status::converged && !settings_.resume.chain))
      return std::numeric_limits<double>::infinity();
    return floored(saved_->yaw_sigma->value());
  }
  /// One drive's weight in a combination: w = 1/s^2, s^2 = max(sigma^2 - r^2, min_sigma^2),
  /// sigma floored at min_sigma, r = `repeated_sigma` (what the same phone repeats); 0 for an
  /// infinite sigma.
  [[nodiscard]] double weight_of(double sigma) const {
    if (!std::isfinite(sigma)) return 0.0;
    const double m = settings_.resume.min_sigma.value(), r = settings_.resume.repeated_sigma.value();
    const double s = std::max(sigma, m);
    return 1 / std::max(s * s - r * r, m * m);
  }
  /// The sigma of a combination of total weight w: (1/w + r^2)^(1/2).
  [[nodiscard]] double combined_sigma_of(double w) const {
    const double r = settings_.resume.repeated_sigma.value();
    return std::sqrt(1 / w + r * r);
  }

  /// The saved mount as the report (this drive's counters kept).
  [[nodiscard]] mount_estimate saved_estimate(mount_estimate e) const {
    e.status = saved_->status;
    set_rotation(e, saved_rotation_, saved_->reference);
    e.yaw_estimated = saved_->status == calibration_status::converged || saved_->yaw_sigma.has_value();
    e.yaw_sigma = saved_->yaw_sigma && saved_->status == calibration_status::converged ? *saved_->yaw_sigma
                                                                                       : units::angle{};
    e.best_guess_sigma = saved_->yaw_sigma;
    e.yaw_spread = e.yaw_standard_error = units::radians_of(std::numeric_limits<double>::quiet_NaN());
    e.converged_after.reset();
    if (saved_->status == calibration_status::converged) e.converged_after = 0.0 * units::seconds;
    e.resume.source = estimate_source::saved;
    return e;
  }

  /// Saved and live by inverse variance (see `resume`): R = Rz(-w_saved / (w_saved + w_live)
  /// dpsi) R_live, dpsi = yaw_live - yaw_saved, so that yaw = yaw_saved + w_live/(w_saved +
  /// w_live) dpsi with the live pitch and roll (weights `weight_of`). Returns the combined
  /// sigma (`combined_sigma_of`).
  double blend_with_saved(mount_estimate& e, double live_sigma) const {
    const mat3<double> live = e.rotation_vs.toRotationMatrix();
    const double dpsi = detail::yaw_between(saved_rotation_, live);
    const double w_live = weight_of(live_sigma), w_saved = weight_of(saved_sigma());
    const mat3<double> combined = rot_z(-w_saved / (w_saved + w_live) * dpsi) * live;
    set_rotation(e, combined, e.reference);
    e.yaw_estimated = true;
    e.resume.source = estimate_source::combined;
    return combined_sigma_of(w_saved + w_live);
  }

  /// Accepted and the live estimate converged: the combination, converged.
  [[nodiscard]] mount_estimate combined_estimate(mount_estimate e, const estimators::estimator_result<T>& r) const {
    e.status = calibration_status::converged;
    e.yaw_sigma = units::radians_of(blend_with_saved(e, static_cast<double>(r.sigma_yaw)));
    e.best_guess_sigma = e.yaw_sigma;
    if (saved_->status == calibration_status::converged) e.converged_after = 0.0 * units::seconds;
    return e;
  }

  /// Chaining (resume_parameters::chain): the live best guess's sigma and the combined sigma.
  struct chain_terms {
    double live_sigma = 0;
    double sigma = 0;
  };
  /// What chaining would combine now, if it may: chaining on, the up check passed and not
  /// rejected, a saved sigma, a live best guess with a sigma on `chain_min_live_events`
  /// events, and |dpsi| within `yaw_sigmas` * sqrt(sigma_live^2 + sigma_saved^2).
  [[nodiscard]] std::optional<chain_terms> chain_terms_of(const estimators::estimator_result<T>& r) const {
    const resume_parameters& p = settings_.resume;
    if (!saved_ || !p.chain || !p.combine || resume_.verdict == resume_verdict::rejected || !resume_.up_checked)
      return std::nullopt;
    if (up_count_ == 0 || r.events < p.chain_min_live_events) return std::nullopt;
    const std::optional<double> s_live = best_guess_sigma_of(r);
    const double s_saved = saved_sigma();
    if (!s_live || !std::isfinite(s_saved)) return std::nullopt;
    const double dpsi = detail::yaw_between(saved_rotation_, live_rotation(r).r_vs);
    if (!(std::abs(dpsi) <= p.yaw_sigmas * std::hypot(floored(*s_live), s_saved))) return std::nullopt;
    return chain_terms{*s_live, combined_sigma_of(weight_of(*s_live) + weight_of(s_saved))};
  }
  /// The chained combination: converged by its own hysteresis (`update_chain`).
  [[nodiscard]] mount_estimate chained_estimate(mount_estimate e, const chain_terms& c) const {
    const bool live_converged = e.converged();
    const double sigma = blend_with_saved(e, c.live_sigma);
    e.status = chain_converged_ ? calibration_status::converged : calibration_status::warming_up;
    e.best_guess_sigma = units::radians_of(sigma);
    e.yaw_sigma = chain_converged_ ? units::radians_of(sigma) : units::angle{};
    if (!chain_converged_ || !live_converged)
      e.yaw_spread = e.yaw_standard_error = units::radians_of(std::numeric_limits<double>::quiet_NaN());
    e.converged_after.reset();
    if (chain_converged_)
      e.converged_after = (chain_converged_at_ && first_t_ ? *chain_converged_at_ - *first_t_ : 0.0) * units::seconds;
    const double to_go = settings_.resume.chain_converge_sigma.value() / sigma;
    e.progress = chain_converged_ ? 1.0 : std::max(e.progress, std::min(1.0, to_go * to_go));
    e.resume.chained = true;
    return e;
  }
  /// The chained combination's converged flag: set once its sigma is at most
  /// `chain_converge_sigma` with `chain_min_events` events saved and live together (or the
  /// live estimate converged by itself: the combination's sigma is below the live one's),
  /// cleared above `chain_diverge_sigma`; the saved record's status whenever chaining does not
  /// apply.
  void update_chain(double t, const estimators::estimator_result<T>& r) {
    if (!saved_ || !settings_.resume.chain) return;
    const std::optional<chain_terms> c = chain_terms_of(r);
    const resume_parameters& p = settings_.resume;
    if (!c) {
      chain_converged_ = saved_->status == calibration_status::converged;
      chain_converged_at_.reset();
    } else if (!chain_converged_ && (r.status == calibration_status::converged ||
                                     (saved_->events + r.events >= p.chain_min_events &&
                                      c->sigma <= p.chain_converge_sigma.value()))) {
      chain_converged_ = true;
      chain_converged_at_ = t;
    } else if (chain_converged_ && !(c->sigma <= p.chain_diverge_sigma.value())) {
      chain_converged_ = false;
      chain_converged_at_.reset();
    }
  }

  /// The resume checks and the remount bookkeeping, after each sample that had an up direction.
  void after_sample(double t) {
    const std::size_t remounts = detail::remounts_of(estimator_);
    if (remounts != remounts_seen_) {
      remounts_seen_ = remounts;
      mount_up_sum_.setZero();
      mount_up_count_ = 0;
      mount_up_time_ = 0;
      if (saved_ && settings_.resume.reject_on_remount && resume_.verdict != resume_verdict::rejected)
        reject(resume_reason::remount_detected, t);
    }
    if (!saved_ || resume_.verdict == resume_verdict::rejected) return;
    check_up(t);
    if (resume_.verdict == resume_verdict::rejected) return;
    // One copy of the estimator's result per sample for both.
    const estimators::estimator_result<T> r = estimator_.result();
    check_yaw(t, r);
    update_chain(t, r);
  }

  /// A sample counts for the up direction of the resume check and `save` unless GNSS says the
  /// vehicle accelerates: |dv/dt| or v |dheading/dt| above `quiet_acceleration` (the attitude
  /// tilts toward a sustained acceleration). Without a recent GNSS speed every sample counts.
  [[nodiscard]] bool quiet_for_up(double t, double dt, T delta_heading) const {
    if (!gnss_valid_ || !(t - gnss_t_ <= settings_.gnss_timeout.value())) return true;
    const double limit = settings_.resume.quiet_acceleration.value();
    if (gnss_acceleration_ && !(std::abs(*gnss_acceleration_) <= limit)) return false;
    const double dh = static_cast<double>(delta_heading);
    if (gnss_speed_ && dt > 0 && std::isfinite(dh) && !(*gnss_speed_ * std::abs(dh) / dt <= limit)) return false;
    return true;
  }

  void check_up(double t) {
    if (mount_up_count_ == 0 || mount_up_time_ < settings_.resume.up_check_after.value()) return;
    const double n = mount_up_sum_.norm();
    if (!(n > 0)) return;
    const Eigen::Vector3d up = mount_up_sum_ / n;
    const double angle = std::atan2(up.cross(saved_up_).norm(), up.dot(saved_up_));
    resume_.up_change = units::radians_of(angle);
    resume_.up_checked = true;
    if (angle > settings_.resume.max_up_change.value()) reject(resume_reason::up_direction_changed, t);
  }

  /// The yaw check (see `resume`). With `chain`, a live best guess on `chain_min_live_events`
  /// events is held to the same limit before it converges: one that disagrees for
  /// `yaw_reject_after` rejects the saved mount (a short drive never converges on its own,
  /// and a phone turned about the vertical would otherwise keep the old mount for good); only
  /// a converged one on `yaw_check_min_events` accepts it.
  void check_yaw(double t, const estimators::estimator_result<T>& r) {
    const bool sure = live_converged(r) && r.events >= settings_.resume.yaw_check_min_events;
    std::optional<double> s_live;
    if (sure) s_live = static_cast<double>(r.sigma_yaw);
    else if (settings_.resume.chain && up_count_ > 0 && r.events >= settings_.resume.chain_min_live_events)
      s_live = best_guess_sigma_of(r);
    if (!s_live) {
      yaw_disagrees_since_.reset();
      return;
    }
    const double dpsi = detail::yaw_between(saved_rotation_, live_rotation(r).r_vs);
    const double combined = std::hypot(floored(*s_live), saved_sigma());
    const double limit = settings_.resume.yaw_sigmas * combined;
    resume_.yaw_checked = true;
    resume_.yaw_difference = units::radians_of(dpsi);
    if (std::isfinite(combined)) {
      resume_.combined_sigma = units::radians_of(combined);
      resume_.yaw_limit = units::radians_of(limit);
    }
    if (std::abs(dpsi) > limit) {
      if (!yaw_disagrees_since_) yaw_disagrees_since_ = t;
      if (t - *yaw_disagrees_since_ >= settings_.resume.yaw_reject_after.value())
        reject(resume_reason::yaw_disagrees, t);
      return;
    }
    yaw_disagrees_since_.reset();
    if (sure && resume_.up_checked && resume_.verdict == resume_verdict::pending) {
      resume_.verdict = resume_verdict::accepted;
      resume_.accepted_after = (t - (first_t_ ? *first_t_ : t)) * units::seconds;
    }
  }

  void reject(resume_reason why, double t) {
    resume_.verdict = resume_verdict::rejected;
    resume_.reason = why;
    resume_.rejected_after = (t - (first_t_ ? *first_t_ : t)) * units::seconds;
  }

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
  detail::spike_check spikes_;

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
  /// The up direction's sum since the start or the estimator's latest remount.
  Eigen::Vector3d mount_up_sum_{Eigen::Vector3d::Zero()};
  std::size_t mount_up_count_ = 0;
  double mount_up_time_ = 0;
  std::size_t remounts_seen_ = 0;

  /// Resuming: the saved record, its rotation and up direction (unit), the verdict so far.
  std::optional<saved_calibration> saved_{};
  mat3<double> saved_rotation_{mat3<double>::Identity()};
  Eigen::Vector3d saved_up_{Eigen::Vector3d::UnitZ()};
  resume_status resume_{};
  std::optional<double> yaw_disagrees_since_{};
  /// Chaining: the combination's converged flag and since when (trip time; none: since the
  /// saved record, converged).
  bool chain_converged_ = false;
  std::optional<double> chain_converged_at_{};

  bool gnss_valid_ = false;
  double gnss_t_ = 0;
  std::optional<double> gnss_speed_{};
  std::optional<double> gnss_acceleration_{};

  /// The latest fixes' positions (ECEF) for the placeholder-speed check; fixed size.
  struct position_record {
    double t = 0;
    Eigen::Vector3d ecef = Eigen::Vector3d::Zero();
    double accuracy = 0;  // horizontal, m (0: not given)
  };
  detail::ring_buffer<position_record, 64> positions_{};
  /// Whether a fix has had a speed other than 0 (see `placeholder_speed`).
  bool nonzero_speed_seen_ = false;
  /// A log whose speeds have all been 0, one of them taken for a placeholder: its zeros say nothing.
  [[nodiscard]] bool only_placeholder_zeros() const {
    return !nonzero_speed_seen_ && counters_.gps_speed_dropped > 0 && settings_.placeholder_speed.value() > 0;
  }

  /// A fix's horizontal accuracy (m), 0 when not given or not a positive number. Not inlined:
  /// g++ 12, inlining it into a caller that copied the fix and reset other fields, takes the
  /// optional's unused payload for read (a -Wmaybe-uninitialized false positive).
  [[nodiscard, gnu::noinline]] static double accuracy_of(const gps_fix& fix) noexcept {
    const double a = fix.horizontal_accuracy.value_or(0.0 * units::meters).value();
    return std::isfinite(a) && a > 0 ? a : 0.0;
  }

  /// The fix's position record, none when its latitude or longitude is not finite.
  [[nodiscard]] static std::optional<position_record> position_of(const gps_fix& fix) {
    const double lat = fix.latitude.value(), lon = fix.longitude.value();
    if (!(std::isfinite(lat) && std::isfinite(lon))) return std::nullopt;
    return position_record{fix.t.value(), geodesy::ecef_from_geodetic_si(lat, lon, 0.0), accuracy_of(fix)};
  }

  /// Whether `here` moved faster than `bound` (m/s) since the newest remembered fix 0.9-5 s
  /// before it, by more than 3 times the larger of their horizontal accuracies.
  [[nodiscard]] bool moved_faster_than(const position_record& here, double bound) const {
    if (!(bound > 0)) return false;
    for (std::size_t i = positions_.size(); i-- > 0;) {
      const position_record& p = positions_[i];
      const double dt = here.t - p.t;
      if (dt < 0.9) continue;
      if (dt > 5.0) return false;
      const double distance = (here.ecef - p.ecef).norm();
      return distance > bound * dt && distance > 3 * std::max(here.accuracy, p.accuracy);
    }
    return false;
  }
};

}  // namespace autocal
