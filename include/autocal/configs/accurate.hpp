/// \file accurate.hpp
/// autocal's most accurate configuration, the tool's default.
///
/// The mount comes from a regression of the specific force on the GNSS-measured acceleration
/// (estimators/gnss_regression.hpp): immune to accelerometer bias, no 180 deg ambiguity, turns
/// used, full 3-D mount for any placement, GNSS latency estimated, remounts detected. The phone's
/// attitude is used only for its yaw rate (the centripetal term), for remount detection and for
/// the world pose, never for gravity. Without GNSS speed it falls back to the GNSS-free
/// estimator of configs/gnss_free.hpp: the principal axis of the straight-line horizontal
/// force (bias-immune), its sign from turns (a_lat = v omega), converged only once the turns
/// have resolved the 180 deg ambiguity.
#pragma once

#include <type_traits>

#include "autocal/configs/defaults.hpp"
#include "autocal/configs/gnss_free.hpp"
#include "autocal/estimators/composition.hpp"
#include "autocal/estimators/gnss_regression.hpp"
#include "autocal/filters/pass_through.hpp"

namespace autocal::configs {

template <class Scalar>
struct accurate_t : defaults {
  using scalar = Scalar;
  using filter = filters::pass_through;  // the regression averages over GNSS intervals itself
  using gravity_removal = gravity::full_attitude;
  using raw_yaw = yaw::leveled;
  using gate = gates::always;  // every sample counts: turns are information
  using gnss_free_estimator = typename gnss_free_t<Scalar>::estimator;  // configs/gnss_free.hpp
  using estimator = estimators::with_fallback<estimators::gnss_regression, gnss_free_estimator>;

  /// Short drives add up (resume_parameters::chain: this estimator's warming-up sigma tracks
  /// the true error, tests/test_accurate.cpp), and the accelerometer's distortion, which the
  /// same phone repeats on every drive, is counted once when drives are combined. A
  /// configuration derived from this one with another estimator keeps the defaults (off, 0).
  template <class Settings>
  static void adjust(Settings& s) {
    if constexpr (std::is_same_v<decltype(s.estimator), typename estimator::parameters>) {
      s.resume.chain = true;
      s.resume.repeated_sigma = s.estimator.primary.distortion_sigma;
    }
  }
};

using accurate = accurate_t<double>;
using accurate_float = accurate_t<float>;

}  // namespace autocal::configs
