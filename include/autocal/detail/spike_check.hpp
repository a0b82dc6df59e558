/// \file spike_check.hpp
/// A causal Hampel identifier on the raw specific force: it tells a one-sample glitch (a sensor
/// or driver fault within the accelerometer's range) from the vehicle's motion, which cannot
/// jump by a g between two samples.
///
/// For each axis, with m the median of the latest `window` samples (before this one) and
/// MAD = median |x_i - m| their median absolute deviation, a sample is a spike when
///
///     |x - m| > max(k * 1.4826 * MAD, floor)          on any axis
///
/// (1.4826 MAD is the standard deviation of Gaussian noise; Hampel 1974, Pearson 2002). The
/// floor keeps a quiet or quantised signal (MAD near 0) from turning ordinary noise into
/// spikes. Every sample tested joins the window, spikes too, so a real change of level (the
/// phone picked up) passes once it holds the majority of the window (after (window + 1) / 2
/// samples, 5 of 9); a glitch no longer than that is caught. With fewer than `window` samples
/// since the start or a reset, nothing is a spike.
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

  /// window 0 (or 1) turns the check off; k is in robust standard deviations, floor in m/s^2.
  spike_check(std::size_t window, double k, double floor)
      : window_(std::min(window, max_window)), k_(k), floor_(floor) {}

  [[nodiscard]] bool enabled() const { return window_ >= 2; }

  /// True when f is a spike against the latest `window` samples; f joins them either way.
  bool is_spike(const Eigen::Vector3d& f) {
    if (!enabled()) return false;
    bool spike = false;
    if (size_ == window_) {
      for (int axis = 0; axis < 3 && !spike; ++axis) spike = axis_is_spike(axis, f(axis));
    }
    // The window's order does not matter (a median): overwrite the oldest.
    values_[next_] = f;
    next_ = next_ + 1 == window_ ? 0 : next_ + 1;
    if (size_ < window_) ++size_;
    return spike;
  }

  /// Forget the window (after a gap in the samples).
  void reset() { size_ = next_ = 0; }

 private:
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
  std::array<Eigen::Vector3d, max_window> values_{};
  std::size_t size_ = 0, next_ = 0;
};

}  // namespace autocal::detail
