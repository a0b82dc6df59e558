/// \file paper.hpp
/// The paper's exact configuration: Almazan, Bergasa et al., "Full auto-calibration of a
/// smartphone on board a vehicle using IMU and GPS embedded sensors", IEEE IV 2013, Section III.
///
/// Where the paper is open, autocal reads it as follows (README, "Interpretation"):
/// - Eq. 1, Q and R: no units are given. Q = 1e-5 and R = 1 for the accelerometer channels in
///   g^2 (the iPhone's unit), Q = 0.1 and R = 1 for roll and pitch in rad^2; Q = q I_2 per step on
///   [s, ds/dt]. The Kalman gain depends only on Q/R, so any unit shared by Q and R gives the
///   same filter (filters/kalman_cv.hpp).
/// - Roll and pitch are the landscape angles of Fig. 5 from the phone's attitude
///   (gravity::landscape_angles); the phone's own attitude is used when the log has it; logs
///   without one get autocal's complementary estimate (the paper never had that case).
/// - The 0.4 threshold of condition 4 is 0.4 m/s^2 (the paper's "Km/h" is a typo).
/// - "Minimum covariance and maximum amplitude" is the component with the highest peak density
///   w / (sigma sqrt(2 pi)), which rewards both.
/// - The 180 deg ambiguity (unstated): the holder keeps the screen toward the driver, so the
///   estimate is folded into [-90, 90) deg (yaw::forward_hemisphere).
/// - Yaw is an angle: the mixture is fitted on the circle, cut at its emptiest arc, so no
///   cluster is split at +-180 deg.
/// - The warm-up is 100 raw yaw values; the mixture is refitted at every new value after it.
/// - No spike check (the calibrator's `spike_window` is 0): the paper filters every sample it
///   gets. The input bounds (`max_specific_force`, `max_angular_rate`) still apply.
#pragma once

#include "autocal/configs/defaults.hpp"

namespace autocal::configs {

template <class Scalar>
struct paper_t : defaults {
  using scalar = Scalar;
  using attitude = ::autocal::attitude::os_else_estimated<::autocal::attitude::complementary>;
  using filter = filters::kalman_cv;                                       // Eq. 1
  using gravity_removal = gravity::landscape_angles;                       // Eq. 2-5
  using raw_yaw = yaw::paper_eq6;                                          // Eq. 6
  using gate = gates::paper_straight_line;                                 // Section III-C
  using mixture = mixtures::gaussian_mixture<2>;                           // Section III-D, M = 2
  using selection = mixtures::max_peak_density;  // "minimum covariance and maximum amplitude"
  using warm_up = mixtures::after_values;        // 100 values
  using ambiguity = yaw::forward_hemisphere;

  /// The paper's pipeline takes in-range glitches as they come.
  template <class Settings>
  static void adjust(Settings& s) {
    s.spike_window = 0;
  }
};

using paper = paper_t<double>;
using paper_float = paper_t<float>;

}  // namespace autocal::configs
