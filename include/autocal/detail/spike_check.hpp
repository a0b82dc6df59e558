/// \file spike_check.hpp
/// A causal Hampel identifier on the raw specific force: it tells a glitch (a sensor or driver
/// fault within the accelerometer's range) from the vehicle's motion, which cannot jump by a g
/// between two samples.
///
/// For each axis, with m the median of the latest `window` samples taken and MAD =
/// median |x_i - m| their median absolute deviation, a sample is a spike when
///
///     |x - m| > max(k * 1.4826 * MAD, floor)          on any axis
///
/// (1.4826 MAD is the standard deviation of Gaussian noise; Hampel 1974, Pearson 2002). The
/// floor keeps a quiet or quantised signal (MAD near 0) from turning ordinary noise into
/// spikes. Spikes do not join the window, so a burst of them is judged against the samples
/// before it. A run of spikes lasting longer than `max_duration` is a real change of level (the
/// phone picked up or dropped): the sample that ends it is taken and the window restarts from
/// the run's latest samples. With fewer than `window` samples since the start, a reset or a
/// restart, nothing is a spike.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>

#include <Eigen/Core>

namespace autocal::detail {

class spike_check {
 public:
  /// The longest window kept (the calibrator's setting is clamped to it).
  static constexpr std::size_t max_window = 31;

  /// window 0 (or 1) turns the check off; k is in robust standard deviations, floor in m/s^2,
  /// max_duration in seconds.
  spike_check(std::size_t window, double k, double floor, double max_duration)
      : window_(std::min(window, max_window)), k_(k), floor_(floor), max_duration_(max_duration) {}

  [[nodiscard]] bool enabled() const { return window_ >= 2; }

  /// True when f (at time t, s) is a spike against the window; see the file comment.
  bool is_spike(double t, const Eigen::Vector3d& f) {
    if (!enabled()) return false;
    bool spike = false;
    if (size_ == window_) {
      for (int axis = 0; axis < 3 && !spike; ++axis) spike = axis_is_spike(axis, f(axis));
    }
    if (!spike) {
      run_ = 0;
      take(f);
      return false;
    }
    if (run_ == 0) run_start_ = t;
    run_values_[run_ % window_] = f;
    ++run_;
    if (!(t - run_start_ > max_duration_)) return true;
    // The run lasted too long for a glitch: a new level. Restart from its latest samples.
    const std::size_t n = std::min(run_, window_);
    const std::size_t newest = run_ - 1;
    size_ = next_ = 0;
    for (std::size_t i = n; i-- > 0;) take(run_values_[(newest - i) % window_]);
    run_ = 0;
    return false;
  }

  /// Forget the window and any run (after a gap in the samples).
  void reset() { size_ = next_ = run_ = 0; }

 private:
  /// f joins the window (the window's order does not matter, a median: overwrite the oldest).
  void take(const Eigen::Vector3d& f) {
    values_[next_] = f;
    next_ = next_ + 1 == window_ ? 0 : next_ + 1;
    if (size_ < window_) ++size_;
  }

  bool axis_is_spike(int axis, double x) const {
    // The median lies between the window's extremes, and the threshold is at least the floor:
    // a sample within the floor of both extremes is no spike (nearly every sample; no sort).
    double lo = values_[0](axis), hi = lo;
    for (std::size_t i = 1; i < size_; ++i) {
      lo = std::min(lo, values_[i](axis));
      hi = std::max(hi, values_[i](axis));
    }
    if (!(x - lo > floor_) && !(hi - x > floor_)) return false;
    std::array<double, max_window> v;
    for (std::size_t i = 0; i < size_; ++i) v[i] = values_[i](axis);
    const std::size_t mid = size_ / 2;
    std::nth_element(v.begin(), v.begin() + mid, v.begin() + size_);
    const double median = v[mid];
    const double deviation = std::abs(x - median);
    if (!(deviation > floor_)) return false;
    for (std::size_t i = 0; i < size_; ++i) v[i] = std::abs(values_[i](axis) - median);
    std::nth_element(v.begin(), v.begin() + mid, v.begin() + size_);
    const double mad = v[mid];
    return deviation > k_ * 1.4826 * mad;
  }

  std::size_t window_;
  double k_;
  double floor_;
  double max_duration_;
  std::array<Eigen::Vector3d, max_window> values_{};
  std::size_t size_ = 0, next_ = 0;
  /// The current run of spikes: its length, its first sample's time, its latest samples.
  std::size_t run_ = 0;
  double run_start_ = 0;
  std::array<Eigen::Vector3d, max_window> run_values_{};
};

}  // namespace autocal::detail
