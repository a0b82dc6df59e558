/// \file gnss_free.hpp
/// autocal's GNSS-free configuration: the mount without any GNSS (no fixes, or fixes without
/// speed), and the accurate configuration's fallback when the log has no GNSS speed.
///
/// - The forward axis up to its sign: the principal axis of the levelled horizontal specific
///   force over straight-line samples (estimators/straight_line_axis.hpp; heading rate below
///   0.8 deg/s, tilt change at most 1 deg per sample): Sigma = cov(f) with the mean removed
///   (gravity and any constant accelerometer bias cancel), psi = 1/2 atan2(-2 S_12, S_11 - S_22)
///   of its horizontal block, converged once its jackknife sigma is below 1 deg.
/// - Its sign from turns (yaw/ambiguity/turn_direction.hpp): the specific force along the
///   vehicle's left axis follows the yaw rate (a_lat = v omega_up, v > 0); the sign of their
///   covariance per turn (means removed: immune to a constant bias) votes, and once a sign test
///   over turns is sure the forward axis is locked. Until then the screen-toward-the-driver
///   prior (yaw::forward_hemisphere) answers.
/// - Pitch and roll from the long-term up direction (the calibrator's).
/// - The same pipeline as configs::accurate (no filter, full-attitude gravity removal, every
///   sample reaches the estimator), so that the accurate configuration uses this estimator as
///   its fallback unchanged.
/// Measured on simulated drives in docs/gnss_free.md (bench/gnss_free.cpp).
#pragma once

#include "autocal/configs/defaults.hpp"
#include "autocal/estimators/composition.hpp"
#include "autocal/estimators/straight_line_axis.hpp"
#include "autocal/estimators/turn_informed.hpp"
#include "autocal/filters/pass_through.hpp"
#include "autocal/yaw/ambiguity/turn_direction.hpp"

namespace autocal::configs {

template <class Scalar>
struct gnss_free_t : defaults {
  using scalar = Scalar;
  using filter = filters::pass_through;  // the covariances average by themselves
  using gravity_removal = gravity::full_attitude;
  using raw_yaw = yaw::leveled;
  using gate = gates::always;  // turns reach the estimator: they resolve the ambiguity
  /// Straight road, phone at rest in its holder: the samples of the principal axis.
  using straight_line = gates::all_of<gates::heading_rate_below, gates::tilt_change_at_most>;
  using estimator =
      estimators::turn_informed<estimators::gated<straight_line, estimators::straight_line_axis>,
                                yaw::turn_direction<yaw::forward_hemisphere>>;
};

using gnss_free = gnss_free_t<double>;
using gnss_free_float = gnss_free_t<float>;

static_assert(is_configuration_v<gnss_free> && is_configuration_v<gnss_free_float>,
              "autocal: configs::gnss_free must be a valid configuration");

}  // namespace autocal::configs
