/// \file estimator.hpp
/// The estimator box: turns the per-sample stream into the mount estimate.
///
/// An estimator policy (category estimator_tag) has `parameters` and `type<T>` with
/// - `void add(const estimator_sample<T>&)`: every IMU sample that reached the gate;
/// - `void add_fix(const gps_fix&)`: every GNSS fix, in time order with the samples;
/// - `void refit()`: bring the estimate up to date (the calibrator calls it at the end);
/// - `estimator_result<T> result() const`;
/// - `void reset()`: forget everything (a remount).
///
/// `mixture_estimator` is the paper's (raw yaw values -> circular Gaussian mixture -> selected
/// component); `gnss_regression` (gnss_regression.hpp) is autocal's most accurate.
#pragma once

#include <array>
#include <cstddef>
#include <limits>
#include <optional>
#include <type_traits>
#include <utility>

#include "autocal/estimate.hpp"
#include "autocal/frames.hpp"
#include "autocal/gates/gate.hpp"
#include "autocal/policy.hpp"
#include "autocal/samples.hpp"
#include "autocal/yaw/raw_yaw.hpp"

namespace autocal::estimators {

/// What the calibrator hands the estimator for one IMU sample.
template <class T>
struct estimator_sample {
  double t = 0;
  /// Seconds since the previous sample.
  T dt = T(0);
  /// Specific force as measured (Android sign, phone axes), and as filtered.
  vec3<T> specific_force{vec3<T>::Zero()};
  vec3<T> specific_force_filtered{vec3<T>::Zero()};
  /// Filtered up direction now and its long-term mean (phone axes).
  vec3<T> up{vec3<T>::UnitZ()};
  vec3<T> up_mean{vec3<T>::UnitZ()};
  /// The attitude `up` comes from: R_LS, phone -> level (z up, heading reference arbitrary but
  /// fixed), so that an estimator can follow the phone through a remount.
  quat<T> phone_to_level{quat<T>::Identity()};
  /// The gyro as logged (phone axes, rad/s), when the sample has one.
  std::optional<vec3<T>> angular_rate{};
  /// The raw yaw candidate of this sample (yaw relative to `reference`, and its magnitude).
  yaw::raw_yaw_output<T> raw{};
  reference_mount reference = reference_mount::landscape;
  /// What the gate saw, and its verdict.
  gates::gate_input<T> gate{};
  bool passed_gate = false;
};

/// What an estimator says.
template <class T>
struct estimator_result {
  /// warming_up until the estimator has an estimate; converged once it trusts it.
  calibration_status status = calibration_status::no_data;
  /// Either a full mount rotation ...
  std::optional<mat3<T>> rotation{};
  /// ... or a yaw relative to `reference` (the calibrator adds pitch and roll from gravity).
  T yaw = T(0);
  reference_mount reference = reference_mount::landscape;
  /// With status warming_up: `yaw` (or `rotation`) is already a best guess, to be reported as
  /// the axes of a not yet converged estimate.
  bool best_guess = false;
  /// 1-sigma uncertainty of the yaw; spread of the values behind it.
  T sigma_yaw = T(0);
  T spread = T(0);
  /// Values (raw yaw values, or GNSS intervals) and accelerating/braking events used.
  double values = 0;
  double values_in_component = 0;
  std::size_t events = 0;
  /// Share of the driving needed for the target accuracy done so far, in [0, 1].
  double progress = 0;
  /// When the estimate first became converged (trip time).
  std::optional<double> converged_at{};
};

/// Whether a result holds a yaw: converged, or warming up with a best guess (a whole rotation
/// or `best_guess`). Warming up without one, the result holds only the counts and progress.
template <class T>
[[nodiscard]] bool holds_yaw(const estimator_result<T>& r) {
  return r.status == calibration_status::converged ||
         (r.status == calibration_status::warming_up && (r.rotation || r.best_guess));
}

/// The latest remounts an estimator detected, in the samples' clock; an estimator that
/// detects remounts exposes `remount_log remount_history() const`. Fixed size: the latest
/// `capacity` are kept, `total` counts all.
struct remount_log {
  static constexpr std::size_t capacity = 8;
  struct entry {
    double t = 0;
    remount_cause cause = remount_cause::handling;
    double tilt = std::numeric_limits<double>::quiet_NaN();  // rad
    carry_outcome carry = carry_outcome::none;
    double carried_sigma = std::numeric_limits<double>::quiet_NaN();  // rad
  };
  std::array<entry, capacity> entries{};
  std::size_t total = 0;

  [[nodiscard]] std::size_t size() const { return total < capacity ? total : capacity; }
  /// The i-th kept entry, oldest first.
  [[nodiscard]] const entry& operator[](std::size_t i) const {
    return entries[(total - size() + i) % capacity];
  }
  void push(const entry& e) { entries[total++ % capacity] = e; }
  /// The latest entry; only when total > 0.
  entry& latest() { return entries[(total - 1) % capacity]; }
};

namespace detail {
template <class P, class T, class = void>
struct has_estimator_members : std::false_type {};
template <class P, class T>
struct has_estimator_members<
    P, T,
    std::void_t<decltype(std::declval<bind_t<P, T>&>().add(
                    std::declval<const estimator_sample<T>&>())),
                decltype(std::declval<bind_t<P, T>&>().add_fix(std::declval<const gps_fix&>())),
                decltype(std::declval<bind_t<P, T>&>().refit()),
                decltype(std::declval<bind_t<P, T>&>().reset()),
                decltype(std::declval<const bind_t<P, T>&>().result())>>
    : std::bool_constant<std::is_same_v<decltype(std::declval<const bind_t<P, T>&>().result()),
                                        estimator_result<T>> &&
                         std::is_constructible_v<bind_t<P, T>, const typename P::parameters&>> {};
}  // namespace detail

/// An estimator policy (see the file comment).
template <class P, class = void>
inline constexpr bool is_estimator_policy_v = false;
template <class P>
inline constexpr bool is_estimator_policy_v<P, std::enable_if_t<is_policy_v<P, estimator_tag>>> =
    detail::has_estimator_members<P, float>::value &&
    detail::has_estimator_members<P, double>::value;

}  // namespace autocal::estimators

namespace autocal::detail {
template <class E, class = void>
struct has_remounts : std::false_type {};
template <class E>
struct has_remounts<E, std::void_t<decltype(std::declval<const E&>().remounts())>> : std::true_type {};
template <class E, class = void>
struct has_primary_and_fallback : std::false_type {};
template <class E>
struct has_primary_and_fallback<E, std::void_t<decltype(std::declval<const E&>().primary()),
                                               decltype(std::declval<const E&>().fallback())>>
    : std::true_type {};
template <class E, class = void>
struct has_inner : std::false_type {};
template <class E>
struct has_inner<E, std::void_t<decltype(std::declval<const E&>().inner())>> : std::true_type {};

/// Remounts an estimator has detected: its own `remounts()`, or the sum over a composition's
/// parts (with_fallback's primary and fallback, gated's inner); 0 for estimators that do not
/// detect remounts.
template <class E>
[[nodiscard]] std::size_t remounts_of(const E& e) {
  if constexpr (has_remounts<E>::value) {
    return static_cast<std::size_t>(e.remounts());
  } else if constexpr (has_primary_and_fallback<E>::value) {
    return remounts_of(e.primary()) + remounts_of(e.fallback());
  } else if constexpr (has_inner<E>::value) {
    return remounts_of(e.inner());
  } else {
    (void)e;
    return 0;
  }
}
}  // namespace autocal::detail
