/// \file jackknife.hpp
/// The block jackknife's standard deviation, shared by the estimators that rest on blocks of
/// sufficient statistics (gnss_regression, straight_line_axis, turn_direction).
#pragma once

#include <cmath>
#include <limits>

namespace autocal::detail {

/// From the deviations d_b (b = 1..B) of the leave-one-block-out estimates from the full one:
///   sigma^2 = (B - 1)/B sum_b (d_b - mean d)^2;
/// infinity with fewer than 4 blocks (no spread to speak of).
[[nodiscard]] inline double jackknife_sigma(const double* deviations, int blocks) {
  if (blocks < 4) return std::numeric_limits<double>::infinity();
  double mean = 0;
  for (int i = 0; i < blocks; ++i) mean += deviations[i];
  mean /= blocks;
  double ss = 0;
  for (int i = 0; i < blocks; ++i) ss += (deviations[i] - mean) * (deviations[i] - mean);
  return std::sqrt((blocks - 1.0) / blocks * ss);
}

}  // namespace autocal::detail
