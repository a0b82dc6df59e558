// Hostile sample streams into every shipped configuration: a simulated drive whose samples and
// fixes are corrupted at random (non-finite and absurd values, clocks that jump back or far
// ahead, attitudes that vanish, flip or teleport, GNSS fields missing or negative). The oracle
// is the calibrator's contract, not a number: no crash (the suite also runs under ASan and
// UBSan, .ci/sanitize), every sample counted in exactly one place, never a non-finite or
// non-unit mount; and samples the contract rejects do not move the answer beyond its own sigma.
#include "catch.hpp"

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "autocal/calibrator.hpp"
#include "autocal/configs/accurate.hpp"
#include "autocal/configs/defaults.hpp"
#include "autocal/configs/gnss_free.hpp"
#include "autocal/configs/paper.hpp"
#include "autocal/simulation/noiseless_drive.hpp"
#include "autocal/simulation/simulator.hpp"
#include "drive_replay.hpp"

using namespace autocal;

namespace {
const double quiet_nan = std::numeric_limits<double>::quiet_NaN();
const double infinity = std::numeric_limits<double>::infinity();

/// A realistic five-minute urban drive (the simulator's default phone), and its mount.
struct recorded_drive {
  simulation::drive_log log;
  Eigen::Matrix3d truth;
};
const recorded_drive& drive() {
  static const recorded_drive d = [] {
    simulation::trip_options o;
    o.seed = 5;
    o.duration = 300.0 * units::seconds;
    recorded_drive r;
    r.truth = simulation::mount_intervals(o.mount).front().r_vs;
    simulation::trip_simulator s(o);
    s.run([&](const imu_sample& x) { r.log.imu.push_back(x); }, [&](const gps_fix& f) { r.log.gps.push_back(f); },
          [](const magnetometer_sample&) {}, [](const simulation::truth_sample&) {});
    return r;
  }();
  return d;
}

double any_value(std::mt19937_64& random) {
  const double values[] = {quiet_nan, infinity, -infinity, 0.0, -0.0, 1e308, -1e308, 1e-308,
                           999.0,     -999.0,   1e6,       4e9, -1.0, 99.0};
  return values[random() % (sizeof values / sizeof *values)];
}

/// One of twelve corruptions of an IMU sample; `shift` (s) delays every later sample (a gap).
void corrupt(imu_sample& s, std::mt19937_64& random, double& shift) {
  switch (random() % 12) {
    case 0:
      s.specific_force = acceleration3::from_si(
          Eigen::Vector3d(any_value(random), s.specific_force.si<double>().y(), any_value(random)));
      break;
    case 1:
      if (s.angular_rate)
        *s.angular_rate = angular_velocity3::from_si(Eigen::Vector3d(any_value(random), any_value(random), 0));
      break;
    case 2:
      if (s.attitude) s.attitude->coeffs() << any_value(random), any_value(random), any_value(random), any_value(random);
      break;
    case 3: s.attitude = Eigen::Quaterniond::UnitRandom(); break;
    case 4: s.attitude.reset(); break;
    case 5: s.angular_rate.reset(); break;
    case 6: s.t = any_value(random) * units::seconds; break;  // far ahead: every later sample is late
    case 7: s.t = s.t - 5.0 * units::seconds; break;
    case 8: shift += random() % 2 ? 30.0 : 0.3; break;
    case 9:
      if (s.attitude) s.attitude->coeffs() *= 1e-3;
      break;
    case 10: s.specific_force = acceleration3::from_si(Eigen::Vector3d::Constant(any_value(random))); break;
    default:
      if (s.attitude) s.attitude->coeffs() = -s.attitude->coeffs();  // the same rotation
      break;
  }
}

void corrupt(gps_fix& f, std::mt19937_64& random) {
  switch (random() % 8) {
    case 0: f.speed = any_value(random) * units::meters_per_second; break;
    case 1: f.course = any_value(random) * units::radians; break;
    case 2: f.t = any_value(random) * units::seconds; break;
    case 3:
      f.latitude = any_value(random) * units::radians;
      f.longitude = any_value(random) * units::radians;
      break;
    case 4: f.altitude = any_value(random) * units::meters; break;
    case 5:
      f.speed.reset();
      f.course.reset();
      break;
    case 6: f.t = f.t - 3.0 * units::seconds; break;
    default: f.horizontal_accuracy = any_value(random) * units::meters; break;
  }
}

/// Only what the calibrator's contract rejects (counted, skipped): non-finite or out-of-range
/// values, attitudes that are not rotations, non-finite clocks, negative or non-finite speeds.
void corrupt_rejectable(imu_sample& s, std::mt19937_64& random) {
  switch (random() % 6) {
    case 0: s.specific_force.x = quiet_nan * units::meters_per_second_squared; break;
    case 1: s.specific_force.z = 1e6 * units::meters_per_second_squared; break;
    case 2:
      if (s.angular_rate) s.angular_rate->y = 1e3 * units::radians_per_second;
      break;
    case 3:
      if (s.attitude) s.attitude->coeffs() << quiet_nan, 0, 0, 1;
      break;
    case 4:
      if (s.attitude) s.attitude->coeffs().setZero();
      break;
    default: s.t = quiet_nan * units::seconds; break;
  }
}
void corrupt_rejectable(gps_fix& f, std::mt19937_64& random) {
  switch (random() % 3) {
    case 0: f.speed = quiet_nan * units::meters_per_second; break;
    case 1: f.speed = -1.0 * units::meters_per_second; break;
    default: f.t = quiet_nan * units::seconds; break;
  }
}

struct outcome {
  mount_estimate estimate;
  calibration_counters counters;
  std::size_t imu_pushed = 0, fixes_pushed = 0;
  std::size_t spikes = 0;  // `spiked` only
};

/// The drive, each sample and fix corrupted with probability p (all kinds, or the rejectable
/// only); the estimate, the JSON-facing record and the counters taken along the way too.
template <class Config>
outcome feed(double p, std::uint64_t seed, bool rejectable_only) {
  const simulation::drive_log& log = drive().log;
  calibrator<Config> cal;
  std::mt19937_64 random(seed);
  std::uniform_real_distribution<double> uniform(0, 1);
  outcome out;
  double shift = 0;
  testing::replay(
      log.imu, log.gps,
      [&](imu_sample s) {
        s.t = s.t + shift * units::seconds;
        if (uniform(random) < p) rejectable_only ? corrupt_rejectable(s, random) : corrupt(s, random, shift);
        cal.push(s);
        if (++out.imu_pushed % 2000 == 0) {
          (void)cal.estimate();
          (void)cal.save("hostile");
        }
      },
      [&](gps_fix f) {
        f.t = f.t + shift * units::seconds;
        if (uniform(random) < p) rejectable_only ? corrupt_rejectable(f, random) : corrupt(f, random);
        cal.push(f);
        ++out.fixes_pushed;
      });
  cal.refit();
  out.estimate = cal.estimate();
  out.counters = cal.counters();
  return out;
}

void check_contract(const outcome& o) {
  const calibration_counters& c = o.counters;
  CHECK(c.imu_samples == o.imu_pushed);
  CHECK(c.gps_fixes == o.fixes_pushed);
  // Every IMU sample in exactly one place.
  CHECK(c.rejected_time_order + c.rejected_non_finite + c.rejected_out_of_range + c.rejected_spike +
            c.rejected_no_attitude + c.discontinuities + c.passed_gate + c.gated_out ==
        c.imu_samples);
  const mount_estimate& e = o.estimate;
  CHECK(e.rotation_vs.coeffs().allFinite());
  CHECK(std::abs(e.rotation_vs.norm() - 1) < 1e-9);
  if (e.status != calibration_status::no_data) {
    CHECK(std::isfinite(e.yaw.value()));
    CHECK(std::isfinite(e.pitch.value()));
    CHECK(std::isfinite(e.roll.value()));
    CHECK(e.forward_axis_phone.allFinite());
    CHECK(e.up_axis_phone.allFinite());
    CHECK(e.yaw_sigma.value() >= 0);  // NaN fails too
  }
}

double yaw_error_deg(const mount_estimate& e) {
  return testing::signed_yaw_error_deg(e.forward_axis_phone, drive().truth);
}
}  // namespace

TEMPLATE_TEST_CASE("hostile streams: every sample is counted once and the mount stays finite",
                   "[fuzz][calibrator]", configs::paper, configs::general, configs::accurate,
                   configs::accurate_float, configs::gnss_free, configs::gnss_free_float) {
  for (const double p : {0.001, 0.01, 0.1, 1.0})
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      CAPTURE(p, seed);
      check_contract(feed<TestType>(p, seed, false));
    }
}

TEST_CASE("hostile streams: rejected samples do not move the accurate answer beyond its sigma",
          "[fuzz][accurate]") {
  const outcome clean = feed<configs::accurate>(0, 1, true);
  REQUIRE(clean.estimate.converged());
  const double clean_sigma = units::in_degrees(clean.estimate.yaw_sigma);
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    const outcome o = feed<configs::accurate>(0.01, seed, true);
    check_contract(o);
    const calibration_counters& c = o.counters;
    const std::size_t rejected = c.rejected_time_order + c.rejected_non_finite + c.rejected_out_of_range +
                                 c.rejected_spike + c.rejected_no_attitude + c.gps_rejected;
    CAPTURE(seed, rejected, yaw_error_deg(clean.estimate), yaw_error_deg(o.estimate), clean_sigma);
    CHECK(rejected > 0);
    REQUIRE(o.estimate.converged());
    // About 1 % of the data gone: the answer moves by less than its own 1-sigma, and the true
    // error stays within 2 of the corrupted run's sigmas.
    CHECK(std::abs(yaw_error_deg(o.estimate) - yaw_error_deg(clean.estimate)) < clean_sigma);
    CHECK(std::abs(yaw_error_deg(o.estimate)) < 2 * units::in_degrees(o.estimate.yaw_sigma));
  }
}

namespace {
/// The drive with `length` IMU samples from every `every`-th on set to `value` m/s^2 on each
/// axis (a sensor glitch); the estimate and counters, and how many samples were spiked.
template <class Config>
outcome spiked(double value, std::size_t every, std::size_t length = 1,
               const typename calibrator<Config>::settings& settings = calibrator<Config>::default_settings()) {
  calibrator<Config> cal(settings);
  outcome out;
  std::size_t left = 0;
  testing::replay(
      drive().log.imu, drive().log.gps,
      [&](imu_sample s) {
        if (every > 0 && ++out.imu_pushed % every == 0) left = length;
        if (left > 0) {
          --left;
          s.specific_force = acceleration3::from_si(Eigen::Vector3d::Constant(value));
          ++out.spikes;
        }
        cal.push(s);
      },
      [&](const gps_fix& f) { cal.push(f); });
  cal.refit();
  out.estimate = cal.estimate();
  out.counters = cal.counters();
  return out;
}
}  // namespace

TEMPLATE_TEST_CASE("a specific force beyond a phone accelerometer's full scale is rejected, not filtered",
                   "[fuzz][calibrator]", configs::paper, configs::general, configs::accurate) {
  // Phone accelerometers saturate at 8, 16 or (the widest) 32 g: a glitch of 999 m/s^2 (102 g)
  // cannot be a measurement. Fed to the filter it points the same way for seconds after, a
  // burst of identical raw yaws: with the old bound of 1000 m/s^2 the paper's configuration
  // answered -45 deg on this drive (clean: 1.4) and the general one 61 deg (clean: -0.6).
  // Rejected, the spiked samples are simply missing (1 in 150), and the answer is the clean
  // one to well within its sigma.
  const outcome clean = spiked<TestType>(0, 0);
  REQUIRE(clean.estimate.converged());
  const outcome o = spiked<TestType>(999.0, 150);
  CHECK(o.counters.rejected_out_of_range == o.spikes);
  CHECK(o.spikes > 30);  // the drive has about 5900 samples
  REQUIRE(o.estimate.converged());
  const double clean_sigma = units::in_degrees(clean.estimate.yaw_sigma);
  CAPTURE(yaw_error_deg(clean.estimate), yaw_error_deg(o.estimate), clean_sigma);
  CHECK(std::abs(yaw_error_deg(o.estimate) - yaw_error_deg(clean.estimate)) < clean_sigma);
}

TEST_CASE("the specific force bound is 32 g per axis, inclusive", "[calibrator]") {
  const double bound = 32 * units::standard_gravity_si;
  calibrator<configs::accurate> cal;
  CHECK(cal.current_settings().max_specific_force.value() == bound);
  for (const double value : {bound, -bound, std::nextafter(bound, 0.0)}) {
    imu_sample s = drive().log.imu.front();
    s.specific_force = acceleration3::from_si(Eigen::Vector3d(0, value, 9.8));
    calibrator<configs::accurate> one;
    one.push(s);
    CHECK(one.counters().rejected_out_of_range == 0);
  }
  for (const double value : {std::nextafter(bound, 1e9), -std::nextafter(bound, 1e9), 999.0}) {
    imu_sample s = drive().log.imu.front();
    s.specific_force = acceleration3::from_si(Eigen::Vector3d(value, 0, 9.8));
    calibrator<configs::accurate> one;
    one.push(s);
    CHECK(one.counters().rejected_out_of_range == 1);
  }
}

TEST_CASE("jolts within the phone's range, one a minute, do not stop the accurate configuration converging",
          "[fuzz][accurate]") {
  // 60 m/s^2 on each axis (10.6 g), every 1000th sample: a tap on the screen or a sensor glitch
  // about once a minute, five in the drive. A plausible value, so the calibrator keeps it; the
  // regression's interval with it is far off the fit and left out. Before the outlier test
  // allowed for leverage, it left out this drive's first turn as well, which spent the
  // outlier budget, and the jolt after it was taken in and tripled the RMS residual: the drive
  // never converged. The regression's own defence, so the calibrator's spike check is off.
  calibrator<configs::accurate>::settings settings = calibrator<configs::accurate>::default_settings();
  settings.spike_window = 0;
  const outcome clean = spiked<configs::accurate>(0, 0, 1, settings);
  REQUIRE(clean.estimate.converged());
  const outcome o = spiked<configs::accurate>(60.0, 1000, 1, settings);
  CHECK(o.spikes == 5);
  CHECK(o.counters.rejected_out_of_range == 0);
  CHECK(o.counters.rejected_spike == 0);
  const double clean_sigma = units::in_degrees(clean.estimate.yaw_sigma);
  CAPTURE(yaw_error_deg(clean.estimate), yaw_error_deg(o.estimate), clean_sigma,
          units::in_degrees(o.estimate.yaw_sigma));
  REQUIRE(o.estimate.converged());
  CHECK(std::abs(yaw_error_deg(o.estimate) - yaw_error_deg(clean.estimate)) < clean_sigma);
  CHECK(std::abs(yaw_error_deg(o.estimate)) < 2 * units::in_degrees(o.estimate.yaw_sigma));
}

TEST_CASE("a lone jolt right after the outlier budget is spent is left out", "[fuzz][accurate]") {
  // 6.5 s of a 3 m/s^2 force offset along the phone's x (the phone shifting in its holder) make
  // 7 intervals off the fit, more than the budget of 6 in 30 lets out. A jolt 9 s later is alone
  // off the fit: held, then left out when the next interval fits. The oracle is the same drive
  // without the jolt: one outlier more and the fit's residual spread unchanged (taken in, the
  // jolt raised it by 45 % and the sigma from 0.50 to 0.84 deg). The regression's own defence,
  // so the calibrator's spike check (which would take the jolt out first) is off.
  auto run = [](bool jolt) {
    calibrator<configs::accurate>::settings settings = calibrator<configs::accurate>::default_settings();
    settings.spike_window = 0;
    calibrator<configs::accurate> cal(settings);
    bool jolted = false;
    testing::replay(
        drive().log.imu, drive().log.gps,
        [&](imu_sample s) {
          const double t = s.t.value();
          if (t >= 95 && t < 101.5)
            s.specific_force = acceleration3::from_si(s.specific_force.si<double>() + Eigen::Vector3d(3, 0, 0));
          if (jolt && !jolted && t >= 110.3) {
            s.specific_force = acceleration3::from_si(Eigen::Vector3d::Constant(60.0));
            jolted = true;
          }
          cal.push(s);
        },
        [&](const gps_fix& f) { cal.push(f); });
    cal.refit();
    return std::make_pair(cal.estimate(), cal.estimator().primary().outliers());
  };
  const auto [without, outliers_without] = run(false);
  const auto [with, outliers_with] = run(true);
  CAPTURE(units::in_degrees(without.yaw_spread), units::in_degrees(with.yaw_spread),
          units::in_degrees(without.yaw_sigma), units::in_degrees(with.yaw_sigma));
  REQUIRE(without.converged());
  REQUIRE(with.converged());
  CHECK(outliers_with == outliers_without + 1);
  CHECK(std::abs(with.yaw_spread.value() / without.yaw_spread.value() - 1) < 0.01);
  CHECK(std::abs(yaw_error_deg(with) - yaw_error_deg(without)) < units::in_degrees(without.yaw_sigma));
}

TEMPLATE_TEST_CASE("glitches within the phone's range, alone or in bursts, are rejected as spikes",
                   "[fuzz][calibrator]", configs::general, configs::accurate) {
  // Every 150th sample set to 6 or 20 g on each axis: plausible values, below the 32 g bound.
  // Without the spike check (spike_window 0) the general configuration answered 26 deg with a
  // sigma of 0.05 deg at 60 m/s^2 on this drive and 50 deg at 200 m/s^2 (clean: -0.6), and the
  // accurate one did not converge. A vehicle's acceleration cannot jump by a g in one sample,
  // so each glitch is counted and skipped, and the answer is the clean one to within its sigma.
  const outcome clean = spiked<TestType>(0, 0);
  REQUIRE(clean.estimate.converged());
  // The clean drive (vibration, bumps, potholes, hard braking) has no sample the check takes.
  CHECK(clean.counters.rejected_spike == 0);
  const double clean_sigma = units::in_degrees(clean.estimate.yaw_sigma);
  for (const double value : {60.0, 200.0}) {
    const outcome o = spiked<TestType>(value, 150);
    CAPTURE(value, yaw_error_deg(clean.estimate), yaw_error_deg(o.estimate), clean_sigma);
    CHECK(o.spikes > 30);
    CHECK(o.counters.rejected_spike == o.spikes);
    CHECK(o.counters.rejected_out_of_range == 0);
    REQUIRE(o.estimate.converged());
    CHECK(std::abs(yaw_error_deg(o.estimate) - yaw_error_deg(clean.estimate)) < clean_sigma);
  }
  // Bursts of 10 samples (0.45 s at this drive's 20 Hz) every 500th: judged against the samples
  // before them, all rejected. When the bursts joined the check's window, the general
  // configuration answered 135 deg with a sigma of 0.12 deg at 60 m/s^2, and the accurate one
  // did not converge.
  const outcome bursts = spiked<TestType>(60.0, 500, 10);
  CAPTURE(yaw_error_deg(clean.estimate), yaw_error_deg(bursts.estimate), clean_sigma);
  CHECK(bursts.spikes == 110);
  CHECK(bursts.counters.rejected_spike == bursts.spikes);
  REQUIRE(bursts.estimate.converged());
  CHECK(std::abs(yaw_error_deg(bursts.estimate) - yaw_error_deg(clean.estimate)) < clean_sigma);
}

TEST_CASE("the spike check is a causal Hampel identifier: a glitch is caught, a change of level passes",
          "[calibrator]") {
  // Analytic cases on a 9-sample window, k = 6, floor 9.80665 m/s^2, runs up to 0.5 s (the
  // defaults), samples at 100 Hz.
  const double g0 = units::standard_gravity_si;
  const Eigen::Vector3d rest(0.1, -0.2, 9.8);
  double t = 0;
  auto primed = [&](const Eigen::Vector3d& level) {
    detail::spike_check c(9, 6.0, g0, 0.5);
    for (int i = 0; i < 9; ++i) CHECK_FALSE(c.is_spike(t += 0.01, level));
    return c;
  };
  detail::spike_check check = primed(rest);
  // One sample 1.5 g off on y: a spike; 0.9 g off: within the floor.
  CHECK(check.is_spike(t += 0.01, rest + Eigen::Vector3d(0, 14.7, 0)));
  CHECK_FALSE(check.is_spike(t += 0.01, rest + Eigen::Vector3d(0, 8.8, 0)));
  // A burst of 20 samples (0.2 s) is judged against the samples before it: all spikes, and the
  // first sample after it is taken.
  detail::spike_check burst = primed(rest);
  int caught = 0;
  for (int i = 0; i < 20; ++i) caught += burst.is_spike(t += 0.01, Eigen::Vector3d::Constant(60)) ? 1 : 0;
  CHECK(caught == 20);
  CHECK_FALSE(burst.is_spike(t += 0.01, rest));
  // A step of 2 g that stays (the phone picked up): spikes for 0.5 s, then the new level.
  // (Samples 0.03 s apart here, so that no sample falls on the 0.5 s boundary.)
  detail::spike_check step = primed(rest);
  const Eigen::Vector3d moved = rest + Eigen::Vector3d(2 * g0, 0, 0);
  const double step_t = t + 0.03;
  double taken_at = -1;
  for (int i = 0; i < 100 && taken_at < 0; ++i)
    if (!step.is_spike(t += 0.03, moved)) taken_at = t;
  CHECK(taken_at - step_t == Approx(0.51).margin(1e-9));
  for (int i = 0; i < 20; ++i) CHECK_FALSE(step.is_spike(t += 0.01, moved));
  // Vibration: MAD-scaled. Offsets -8, -6, ..., 8 m/s^2 (MAD 4, threshold 6 x 1.4826 x 4 =
  // 35.6 m/s^2) let a 3 g excursion through, which on a quiet signal is a spike.
  detail::spike_check rough(9, 6.0, g0, 0.5);
  for (int i = 0; i < 9; ++i) (void)rough.is_spike(t += 0.01, rest + Eigen::Vector3d(2.0 * i - 8.0, 0, 0));
  CHECK_FALSE(rough.is_spike(t += 0.01, rest + Eigen::Vector3d(29.4, 0, 0)));
  CHECK(rough.is_spike(t += 0.01, rest + Eigen::Vector3d(40.0, 0, 0)));
  detail::spike_check quiet = primed(rest);
  CHECK(quiet.is_spike(t += 0.01, rest + Eigen::Vector3d(29.4, 0, 0)));
  // Off: window 0.
  detail::spike_check off(0, 6.0, g0, 0.5);
  for (int i = 0; i < 9; ++i) (void)off.is_spike(t += 0.01, rest);
  CHECK_FALSE(off.is_spike(t += 0.01, rest + Eigen::Vector3d(100, 0, 0)));
}

TEST_CASE("the paper's configuration has no spike check", "[calibrator]") {
  CHECK(calibrator<configs::paper>::default_settings().spike_window == 0);
  CHECK(calibrator<configs::general>::default_settings().spike_window == 9);
  CHECK(calibrator<configs::accurate>::default_settings().spike_window == 9);
}

namespace {
/// The drive's fixes with `change` applied to each (by index), through the accurate
/// configuration with `settings`.
template <class Change>
outcome with_fixes(Change&& change,
                   const calibrator<configs::accurate>::settings& settings =
                       calibrator<configs::accurate>::default_settings(),
                   std::size_t* implausible = nullptr, bool* fallback = nullptr) {
  calibrator<configs::accurate> cal(settings);
  outcome out;
  std::size_t k = 0;
  testing::replay(
      drive().log.imu, drive().log.gps, [&](const imu_sample& s) { cal.push(s); },
      [&](gps_fix f) {
        change(k++, f);
        cal.push(f);
      });
  cal.refit();
  out.estimate = cal.estimate();
  out.counters = cal.counters();
  if (implausible) *implausible = cal.estimator().primary().implausible_intervals();
  if (fallback) *fallback = cal.estimator().using_fallback();
  return out;
}

double angle_between(const mount_estimate& a, const mount_estimate& b) {
  return rotation_angle_between(Eigen::Matrix3d(a.rotation_vs.toRotationMatrix()),
                                Eigen::Matrix3d(b.rotation_vs.toRotationMatrix())) *
         180 / pi_v<double>;
}
}  // namespace

TEST_CASE("a GNSS speed of 0 while the fixes move is a placeholder, left out of its fix", "[accurate][gnss]") {
  // Loggers write 0 where a fix has no speed (Android's Location.getSpeed() without
  // hasSpeed()). Among real speeds such a 0 is a stop of no duration: a_long of -v and +v over
  // the intervals around it. On this drive every 10th fix so zeroed and passed on as speeds
  // kept the calibration from converging (the control below: its best guess stays close, its
  // sigma does not shrink); on a 10-minute drive (docs/results.md) it left no estimate at all.
  // The oracle: the same fixes with their speed removed, which the calibrator must then
  // reproduce exactly.
  // (Zeros below 3 x the horizontal accuracy per second stay in: a receiver at a stop reads 0
  // while its position wanders.)
  const std::vector<gps_fix>& gps = drive().log.gps;
  const auto zeroed = [&](std::size_t k) {
    // Clearly moving: faster than the check's 5 m/s and than 3 x this receiver's horizontal
    // accuracy (2.5 m) per second, both of which the position must beat; and a fix before it
    // to compare with (not the first after an outage).
    return k % 10 == 9 && gps[k].speed && gps[k].speed->value() > 10.0 &&
           gps[k].t.value() - gps[k - 1].t.value() < 1.5;
  };
  const outcome clean = with_fixes([](std::size_t, gps_fix&) {});
  const outcome removed = with_fixes([&](std::size_t k, gps_fix& f) {
    if (zeroed(k)) f.speed.reset();
  });
  std::size_t zeros = 0;  // of the fixes the replay reaches (not those after the last sample)
  const auto zero = [&](std::size_t k, gps_fix& f) {
    if (!zeroed(k)) return;
    f.speed = 0.0 * units::meters_per_second;
    ++zeros;
  };
  const outcome placeholder = with_fixes(zero);
  REQUIRE(zeros >= 10);
  CAPTURE(zeros, angle_between(placeholder.estimate, removed.estimate), yaw_error_deg(clean.estimate),
          yaw_error_deg(placeholder.estimate));
  CHECK(placeholder.counters.gps_speed_dropped == zeros);
  CHECK(clean.counters.gps_speed_dropped == 0);
  REQUIRE(placeholder.estimate.converged());
  CHECK(angle_between(placeholder.estimate, removed.estimate) < 1e-9);
  CHECK(std::abs(yaw_error_deg(placeholder.estimate)) < 2 * units::in_degrees(placeholder.estimate.yaw_sigma));

  // The control: with the check off the zeros go in as speeds, and only the bound on a_long
  // (`max_acceleration`, 12 m/s^2) stands between them and the fit; off too, they ruin it.
  auto unchecked = calibrator<configs::accurate>::default_settings();
  unchecked.placeholder_speed = 0.0 * units::meters_per_second;
  unchecked.estimator.primary.max_acceleration = 1e9 * units::meters_per_second_squared;
  zeros = 0;
  const outcome ruined = with_fixes(zero, unchecked);
  CAPTURE(yaw_error_deg(ruined.estimate), ruined.estimate.status);
  CHECK(ruined.counters.gps_speed_dropped == 0);
  CHECK_FALSE((ruined.estimate.converged() && std::abs(yaw_error_deg(ruined.estimate)) < 1.0));

  // A receiver at a stop reads exactly 0 too, while its positions stay put: kept.
  const outcome stops = with_fixes([](std::size_t, gps_fix& f) {
    if (f.speed && f.speed->value() < 0.3) f.speed = 0.0 * units::meters_per_second;
  });
  CHECK(stops.counters.gps_speed_dropped == 0);
}

TEST_CASE("a log whose every GNSS speed is 0 calibrates as one without speed", "[accurate][gnss]") {
  // Some loggers write 0 for every fix's speed (they record none). The zeros while the car
  // moves are dropped as placeholders; those at the stops look like a real stop and stay in,
  // and a stop holds no yaw. Before, their data kept the GNSS regression speaking (warming up,
  // no estimate) and the GNSS-free fallback silent: no estimate after five minutes. The
  // fallback now speaks while the regression holds no yaw. The oracle: the same drive with
  // every speed removed, which only the fallback can calibrate, and which must be reproduced
  // exactly (the fallback reads no fix).
  const auto defaults = calibrator<configs::accurate>::default_settings();
  bool clean_fallback = true, removed_fallback = false, zeroed_fallback = false;
  const outcome clean = with_fixes([](std::size_t, gps_fix&) {}, defaults, nullptr, &clean_fallback);
  const outcome removed = with_fixes([](std::size_t, gps_fix& f) { f.speed.reset(); }, defaults, nullptr,
                                     &removed_fallback);
  const outcome zeroed = with_fixes(
      [](std::size_t, gps_fix& f) {
        if (f.speed) f.speed = 0.0 * units::meters_per_second;
      },
      defaults, nullptr, &zeroed_fallback);
  CAPTURE(zeroed.counters.gps_speed_dropped, zeroed.estimate.status, yaw_error_deg(removed.estimate),
          yaw_error_deg(zeroed.estimate));
  CHECK(clean.estimate.converged());
  CHECK_FALSE(clean_fallback);
  CHECK(removed_fallback);
  CHECK(zeroed_fallback);
  CHECK(zeroed.counters.gps_speed_dropped > 100);
  REQUIRE(removed.estimate.status != calibration_status::no_data);
  CHECK(zeroed.estimate.status == removed.estimate.status);
  CHECK(zeroed.estimate.events == removed.estimate.events);
  CHECK(angle_between(zeroed.estimate, removed.estimate) < 1e-9);
  // Five minutes with few turns leave the fallback's sign to its prior: a best guess, not
  // converged. (The mount's yaw is near 0, as is the yaw reported with no estimate, so the
  // error alone would say little.)
  CHECK(zeroed.estimate.yaw_estimated);
  CHECK(std::abs(yaw_error_deg(zeroed.estimate)) < 1.0);
}

TEST_CASE("an interval whose GNSS speeds imply more than 12 m/s^2 is left out", "[accurate][gnss]") {
  // A speed that jumps by 15 m/s for one fix and back (a glitch) implies 15 m/s^2 each way, more
  // than a road vehicle's tyres give: both intervals are left out before the fit or the filter
  // sees them, and the answer is within its own sigma of the clean drive's.
  std::size_t clean_implausible = 0, implausible = 0, spikes = 0;
  const auto defaults = calibrator<configs::accurate>::default_settings();
  const outcome clean = with_fixes([](std::size_t, gps_fix&) {}, defaults, &clean_implausible);
  const outcome spiked_speed = with_fixes(
      [&](std::size_t k, gps_fix& f) {
        if (k % 30 == 29 && f.speed) {
          f.speed = *f.speed + 15.0 * units::meters_per_second;
          ++spikes;
        }
      },
      defaults, &implausible);
  REQUIRE(clean.estimate.converged());
  REQUIRE(spiked_speed.estimate.converged());
  CAPTURE(spikes, implausible, yaw_error_deg(clean.estimate), yaw_error_deg(spiked_speed.estimate));
  CHECK(clean_implausible == 0);
  CHECK(implausible == 2 * spikes);
  CHECK(std::abs(yaw_error_deg(spiked_speed.estimate) - yaw_error_deg(clean.estimate)) <
        units::in_degrees(clean.estimate.yaw_sigma));
}
