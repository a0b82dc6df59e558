/// \file random_walk_rate.hpp
/// The variance rate q of a signal's error that wanders as a random walk (GNSS altitude), from
/// the signal itself. Over three consecutive intervals of dt_1, dt_2, dt_3 seconds the signal
/// changes at the rates r_i = dh_i / dt_i, and their second difference
///
///     s = r_3 - 2 r_2 + r_1,   var s = q (1/dt_1 + 4/dt_2 + 1/dt_3)
///
/// for a random-walk error (each r_i carries q / dt_i of it, independently), while a rate that
/// changes steadily (a road's grade changing along the way) cancels. Each triple gives
/// s^2 / (1/dt_1 + 4/dt_2 + 1/dt_3), an estimate of q times a chi-square variable with one
/// degree of freedom, and q is the median of the latest `window` of them over 0.455 (that
/// chi-square's median): robust to the signal's jumps. White noise of sd r on each reading
/// gives q = 20 r^2 / 6 for 1 s intervals, and an uneven change of the signal's rate adds to
/// s: both err on the large side. Over the window's 128 values the estimate of q has a
/// relative sd of 0.25 and runs 2-3 % high (the chi-square's skew; 4000 simulated walks), so
/// sqrt(q), the noise's sd, is good to about 12 %. Fixed size: nothing allocates.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>

namespace autocal::detail {

class random_walk_rate {
 public:
  static constexpr std::size_t window = 128;

  /// One interval from t_a to t_b over which the signal changed by `change`. An interval that
  /// does not follow the previous one (t_a is not its t_b) starts a new run.
  void add(double t_a, double t_b, double change) {
    const double span = t_b - t_a;
    if (!(span > 0) || !std::isfinite(change) || !std::isfinite(t_a)) {
      run_ = 0;
      return;
    }
    if (!(std::abs(t_a - last_end_) < 1e-6)) run_ = 0;
    rates_[0] = rates_[1];
    spans_[0] = spans_[1];
    rates_[1] = rates_[2];
    spans_[1] = spans_[2];
    rates_[2] = change / span;
    spans_[2] = span;
    last_end_ = t_b;
    if (++run_ < 3) return;
    const double s = rates_[2] - 2 * rates_[1] + rates_[0];
    values_[count_ % window] = s * s / (1 / spans_[0] + 4 / spans_[1] + 1 / spans_[2]);
    ++count_;
  }

  /// Triples seen so far.
  [[nodiscard]] std::size_t triples() const { return count_; }

  /// q (signal units squared per second), at least floor^2; nothing before `min_triples`.
  [[nodiscard]] std::optional<double> rate(std::size_t min_triples, double floor) const {
    const std::size_t n = std::min(count_, window);
    if (n == 0 || count_ < min_triples) return std::nullopt;
    std::array<double, window> sorted = values_;
    const auto middle = sorted.begin() + static_cast<std::ptrdiff_t>(n / 2);
    std::nth_element(sorted.begin(), middle, sorted.begin() + static_cast<std::ptrdiff_t>(n));
    // An even count: the mean of the two middle values (the lower is the largest below).
    const double median = n % 2 == 1 ? *middle : 0.5 * (*middle + *std::max_element(sorted.begin(), middle));
    return std::max(median / chi_square_1_median, floor * floor);
  }

  /// The median of a chi-square variable with one degree of freedom.
  static constexpr double chi_square_1_median = 0.45493642311957;

 private:
  std::array<double, window> values_{};
  std::array<double, 3> rates_{}, spans_{};
  std::size_t count_ = 0, run_ = 0;
  double last_end_ = std::numeric_limits<double>::quiet_NaN();
};

}  // namespace autocal::detail
