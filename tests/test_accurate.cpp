// The accurate configuration (GNSS regression estimator) on streams whose answer is known
// exactly: any mount, a constant accelerometer bias, turns, GNSS latency, no GNSS speed, a
// remount.
#include "catch.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <random>

#include "autocal/calibrator.hpp"
#include "autocal/configs/accurate.hpp"
#include "autocal/configs/gnss_free.hpp"
#include "autocal/configs/paper.hpp"
#include "autocal/simulation/noiseless_drive.hpp"
#include "autocal/simulation/simulator.hpp"
#include "drive_replay.hpp"

using namespace autocal;
using testing::replay;
using testing::signed_yaw_error_deg;
using testing::yaw_error_deg;

namespace {
constexpr double deg = pi_v<double> / 180;

template <class Config>
calibrator<Config> run(const simulation::drive_log& log,
                       const typename calibrator<Config>::settings& settings = calibrator<Config>::default_settings()) {
  calibrator<Config> cal(settings);
  testing::replay_into(cal, log);
  cal.refit();
  return cal;
}

double error_deg(const mount_estimate& e, const Eigen::Matrix3d& truth) {
  return rotation_angle_between(Eigen::Matrix3d(e.rotation_vs.toRotationMatrix()), truth) / deg;
}
}  // namespace

TEMPLATE_TEST_CASE("accurate configuration: any mount, noiseless", "[accurate]", configs::accurate,
                   configs::accurate_float) {
  std::vector<std::pair<std::string, Eigen::Matrix3d>> mounts;
  for (reference_mount r : all_reference_mounts)
    mounts.emplace_back(name(r), mount_rotation(euler_zyx<double>{-35 * deg, 3 * deg, 2 * deg}, r));
  std::srand(9);
  for (int i = 0; i < 3; ++i)
    mounts.emplace_back("random", Eigen::Quaterniond::UnitRandom().toRotationMatrix());
  for (const auto& [label, mount] : mounts) {
    simulation::noiseless_drive_options o;
    o.mount = mount;
    o.duration_s = 300;
    o.turn_rate_deg_s = 8;  // turns are information here, not noise
    const calibrator<TestType> cal = run<TestType>(simulation::make_noiseless_drive(o));
    const mount_estimate e = cal.estimate();
    CAPTURE(label, name(e.reference), e.values_used);
    REQUIRE(e.converged());
    CHECK(error_deg(e, mount) < 0.02);
    CHECK(units::in_degrees(e.yaw_sigma) < 0.5);
    REQUIRE(e.best_guess_sigma);
    CHECK(e.best_guess_sigma->value() == e.yaw_sigma.value());
  }
}

TEST_CASE("accurate configuration: immune to a constant accelerometer bias", "[accurate][bias]") {
  for (const double yaw : {-40.0, 0.0, 25.0}) {
    simulation::noiseless_drive_options o;
    o.mount = mount_rotation(euler_zyx<double>{yaw * deg, 0, 0});
    o.duration_s = 600;
    o.accelerometer_bias = Eigen::Vector3d(0.3, -0.3, 0.3);  // m/s^2 per axis (issue 5's case)
    const mount_estimate acc = run<configs::accurate>(simulation::make_noiseless_drive(o)).estimate();
    const mount_estimate paper = run<configs::paper>(simulation::make_noiseless_drive(o)).estimate();
    CAPTURE(yaw, units::in_degrees(acc.yaw), units::in_degrees(paper.yaw));
    REQUIRE(acc.converged());
    // The bias goes into the regression's constant term, so the yaw fit itself is untouched;
    // but the up direction is taken from that constant term (gravity + bias), tilted by
    // delta = |b_perp| / g, and a tilted plane costs the yaw at most delta^2 / 2 (second order).
    const Eigen::Vector3d up = o.mount.row(2).transpose();
    const Eigen::Vector3d b_perp = o.accelerometer_bias - o.accelerometer_bias.dot(up) * up;
    const double delta = b_perp.norm() / units::standard_gravity_si;
    CHECK(yaw_error_deg(acc, o.mount) < delta * delta / 2 / deg);
    CHECK(yaw_error_deg(acc, o.mount) < 0.06);
    // The paper's pipeline is not immune (the raw yaw of a biased vector), which is the point.
    CHECK(yaw_error_deg(paper, o.mount) > 0.5);
  }
}

/// The drive on a road banked by beta(s) = amplitude sin(2 pi s / wavelength), s the distance
/// driven (trapezoid rule on the exact speed, linear between the 1 Hz fixes): the specific force
/// in vehicle axes (x forward, y left, z up) gains |g| (0, sin beta, cos beta - 1), gravity
/// tilted about the forward axis with the left side up.
simulation::drive_log on_banked_road(simulation::drive_log log, const Eigen::Matrix3d& mount,
                                     double amplitude_deg, double wavelength_m) {
  const double g = units::standard_gravity_si;
  std::size_t k = 0;
  double s = 0, previous_t = log.imu.front().t.value(), previous_v = 0;
  for (imu_sample& x : log.imu) {
    const double t = x.t.value();
    while (k + 2 < log.gps.size() && log.gps[k + 1].t.value() <= t) ++k;
    const double t0 = log.gps[k].t.value(), t1 = log.gps[k + 1].t.value();
    const double v0 = log.gps[k].speed->value(), v1 = log.gps[k + 1].speed->value();
    const double v = v0 + (v1 - v0) * (t - t0) / (t1 - t0);
    s += 0.5 * (v + previous_v) * (t - previous_t);
    previous_t = t;
    previous_v = v;
    const double beta = amplitude_deg * deg * std::sin(2 * pi_v<double> * s / wavelength_m);
    const Eigen::Vector3d tilt_v(0, g * std::sin(beta), g * (std::cos(beta) - 1));
    x.specific_force = acceleration3::from_si(Eigen::Vector3d(x.specific_force.si() + mount.transpose() * tilt_v));
  }
  return log;
}

/// The stop-and-go drive of the banked-road cases (18 m pulling away, 240 m cruising, 15 m
/// braking; turns at 8 deg/s) with the mount turned by `yaw_deg`, noiseless.
simulation::noiseless_drive_options banked_cycle_drive(double yaw_deg, double duration_s) {
  simulation::noiseless_drive_options o;
  o.mount = mount_rotation(euler_zyx<double>{yaw_deg * deg, 0, 0});
  o.duration_s = duration_s;
  o.cruise_s = 40;
  o.turn_rate_deg_s = 8;
  return o;
}

/// The road-tilt filter's own yaw against the true mount: |error| and the filter's sigma (deg).
struct tilt_filter_yaw {
  double error_deg, sigma_deg;
};
tilt_filter_yaw tilt_filter_yaw_of(const calibrator<configs::accurate>& cal, const Eigen::Matrix3d& mount) {
  const std::optional<std::pair<double, double>> filter = cal.estimator().primary().tilt_tracking_yaw();
  REQUIRE(filter);
  return {std::abs(wrap_pi(filter->first - mount_angles(mount, cal.estimate().reference).yaw)) / deg,
          filter->second / deg};
}

TEST_CASE("accurate configuration: follows a road bank that changes along the way", "[accurate][road]") {
  // A bank of 1 deg puts 0.17 m/s^2 across the car: during a 2 m/s^2 pull-away that alone turns
  // the force by 4.9 deg. Here the road's wavelength is the length of one stop-and-go cycle
  // (18 m pulling away, 240 m cruising, 15 m braking), so every pull-away and every stop meets
  // the same bank: a constant offset (the regression) never averages it out. The
  // tilt-tracking filter follows it, since it changes smoothly with distance. The reported
  // yaw combines the two by inverse variance, and here the regression's jackknife sigma is
  // small (every block meets the same bias), so the combination keeps most of that bias: it is
  // only required not to be worse (docs/results.md: what limits the accurate configuration).
  // The filter's lever-arm response (`lever_arm_prior`) is held at zero here: on this road
  // every turn meets the same bank, which that response also fits (the filter was 0.103 deg
  // off with it and 0.098 deg without, 0.1 deg being this case's bound for the bank's
  // tracking alone).
  for (const double yaw : {-35.0, 20.0}) {
    const simulation::noiseless_drive_options o = banked_cycle_drive(yaw, 600);
    const simulation::drive_log flat = simulation::make_noiseless_drive(o);
    const simulation::drive_log banked = on_banked_road(flat, o.mount, 1.0, 273.0);
    calibrator<configs::accurate>::settings no_lever = calibrator<configs::accurate>::default_settings();
    no_lever.estimator.primary.lever_arm_prior = 0.0 * units::meters;
    calibrator<configs::accurate>::settings fixed_offset = no_lever;
    fixed_offset.estimator.primary.track_road_tilt = false;
    const calibrator<configs::accurate> tracking = run<configs::accurate>(banked, no_lever);
    const calibrator<configs::accurate> constant = run<configs::accurate>(banked, fixed_offset);
    const mount_estimate e = tracking.estimate();
    const double tracking_error = yaw_error_deg(e, o.mount);
    const double constant_error = yaw_error_deg(constant.estimate(), o.mount);
    const tilt_filter_yaw filter = tilt_filter_yaw_of(tracking, o.mount);
    CAPTURE(yaw, tracking_error, constant_error, filter.error_deg, filter.sigma_deg,
            tracking.estimator().primary().tilt_model());
    REQUIRE(e.converged());
    CHECK(filter.error_deg < 0.1);
    CHECK(filter.error_deg < 2 * filter.sigma_deg);
    CHECK(constant_error > 0.3);  // the case is what it claims to be
    CHECK(tracking_error <= constant_error);
    // On the flat road the filter changes nothing that matters.
    const mount_estimate on_flat = run<configs::accurate>(flat, no_lever).estimate();
    CHECK(yaw_error_deg(on_flat, o.mount) < 0.02);
  }
}

TEST_CASE("accurate configuration: the road-tilt filter's smoothed rows are exact and take out GNSS speed noise",
          "[accurate][road]") {
  // The filter takes (x_{k-2} + 2 x_{k-1} + x_k) / 4 and the same of F (`smooth_tilt_rows`).
  // The fit F = B x + b is linear, so on exact data the smoothed rows change nothing. White
  // noise of sd s on each fix's speed puts (e_b - e_a) / dt into one interval's a_long and
  // (e_4 + e_3 - e_2 - e_1) / (4 dt) into a smoothed row: an eighth of the variance.
  const double yaw = 25.0;
  const simulation::noiseless_drive_options o = banked_cycle_drive(yaw, 600);
  // The filter's lever-arm response is held at zero, as in the case above: with it, on these
  // drives, whose every turn meets the same bank, the smoothed rows' rms error was 0.050 deg
  // against 0.047 deg (0.204 against 0.241 without it; docs/results.md, "Turns and the lever
  // arm").
  const simulation::drive_log exact = simulation::make_noiseless_drive(o);
  REQUIRE(calibrator<configs::accurate>::default_settings().estimator.primary.smooth_tilt_rows);
  calibrator<configs::accurate>::settings smoothed_rows = calibrator<configs::accurate>::default_settings();
  smoothed_rows.estimator.primary.lever_arm_prior = 0.0 * units::meters;
  calibrator<configs::accurate>::settings raw = smoothed_rows;
  raw.estimator.primary.smooth_tilt_rows = false;
  auto filter_error = [&](const calibrator<configs::accurate>& cal) { return tilt_filter_yaw_of(cal, o.mount).error_deg; };
  SECTION("exact data: the same answer, to the truth") {
    const double smoothed = filter_error(run<configs::accurate>(exact, smoothed_rows));
    const double unsmoothed = filter_error(run<configs::accurate>(exact, raw));
    CAPTURE(smoothed, unsmoothed);
    CHECK(smoothed < 0.02);
    CHECK(unsmoothed < 0.02);
  }
  SECTION("white speed noise of 0.3 m/s per fix: the smoothed rows' filter is closer") {
    double sum_smoothed = 0, sum_unsmoothed = 0;
    const int drives = 8;
    for (int k = 0; k < drives; ++k) {
      simulation::drive_log noisy = exact;
      std::mt19937 rng(1000u + static_cast<unsigned>(k));
      std::normal_distribution<double> noise(0.0, 0.3);
      for (gps_fix& f : noisy.gps)
        if (f.speed) f.speed = std::max(0.0, f.speed->value() + noise(rng)) * units::meters_per_second;
      const double smoothed = filter_error(run<configs::accurate>(noisy, smoothed_rows));
      const double unsmoothed = filter_error(run<configs::accurate>(noisy, raw));
      CAPTURE(k, smoothed, unsmoothed);
      sum_smoothed += smoothed * smoothed;
      sum_unsmoothed += unsmoothed * unsmoothed;
    }
    const double rms_smoothed = std::sqrt(sum_smoothed / drives), rms_unsmoothed = std::sqrt(sum_unsmoothed / drives);
    CAPTURE(rms_smoothed, rms_unsmoothed);
    CHECK(rms_smoothed < rms_unsmoothed);
  }
}

TEST_CASE("accurate configuration: early on a banked road, the tilt filter's yaw leads and its first convergence is honest",
          "[accurate][road]") {
  // The same banked road as above. Until 8 events (of a drive with stops) the reported yaw is
  // the tilt filter's alone, with the sigma of its estimate under the noise across the car the
  // innovations show (smaller than its own). Oracle: the true mount. The first claim must be
  // honest (within 2 sigma) and within 2 deg. (On this road, whose bank changes by 1 deg over
  // 43 m, the filter alone is not the better early estimate: its first claim is 1.03 deg off at
  // 61 s, the combination's under the previous rule, tilt_only_events = 0, was 0.31 deg off at
  // 60 s. On the simulator's roads the filter alone is: docs/results.md, "Convergence".)
  for (const double yaw : {-35.0, 20.0}) {
    const simulation::noiseless_drive_options o = banked_cycle_drive(yaw, 300);
    const simulation::drive_log banked = on_banked_road(simulation::make_noiseless_drive(o), o.mount, 1.0, 273.0);
    struct first_convergence {
      double t = -1, error = 0, sigma = 0;
      std::size_t events = 0;
    };
    auto first_converged = [&](const calibrator<configs::accurate>::settings& settings) {
      calibrator<configs::accurate> cal(settings);
      first_convergence out;
      replay(
          banked.imu, banked.gps, [&](const imu_sample& s) { cal.push(s); },
          [&](const gps_fix& f) {
            cal.push(f);
            const mount_estimate e = cal.estimate();
            if (out.t < 0 && e.converged()) {
              out.t = f.t.value();
              out.error = yaw_error_deg(e, o.mount);
              out.sigma = e.yaw_sigma.value() / deg;
              out.events = e.events;
            }
          });
      return out;
    };
    const first_convergence now = first_converged(calibrator<configs::accurate>::default_settings());
    CAPTURE(yaw, now.t, now.error, now.sigma, now.events);
    REQUIRE(now.t > 0);
    CHECK(now.events < 8);              // it converged while the filter's yaw stood alone
    CHECK(now.error <= 2 * now.sigma);  // an honest first claim
    CHECK(now.error <= 2.0);
  }
}

TEST_CASE("accurate configuration: a phone ahead of the turning centre turns neither the regression's yaw nor the filter's",
          "[accurate][turns]") {
  // A phone r_x = 1.5 m ahead of the vehicle's turning centre feels -omega^2 r_x along the car
  // in every turn (the tangential omega' r_x of this stepped turn rate is left out). Every turn
  // here goes left at the same speed v, so that force is -(omega r_x / v) a_lat: it turns the
  // lateral response by atan(omega r_x / v) (3.7 deg) and leaves the forward response exact.
  // - The regression: its yaw from the forward response is exact; the similarity fit, in which
  //   turns inform the yaw, takes part of that turn for yaw.
  // - The road-tilt filter keeps the similarity fit, and fits the force itself (a response to
  //   omega^2, `lever_arm_prior`): exact with it, turned without it.
  // The direction estimate is switched off throughout, and the filter where the regression's
  // own yaw is measured.
  const double r_x = 1.5;
  for (const double yaw : {-35.0, 20.0}) {
    simulation::noiseless_drive_options o;
    o.mount = mount_rotation(euler_zyx<double>{yaw * deg, 0, 0});
    o.duration_s = 600;
    o.turn_rate_deg_s = 15;
    o.turn_s = 6;
    simulation::drive_log log = simulation::make_noiseless_drive(o);
    for (imu_sample& x : log.imu) {
      const double omega = (o.mount * x.angular_rate->si()).z();
      const Eigen::Vector3d lever_v(-omega * omega * r_x, 0, 0);
      x.specific_force = acceleration3::from_si(Eigen::Vector3d(x.specific_force.si() + o.mount.transpose() * lever_v));
    }
    using settings = calibrator<configs::accurate>::settings;
    settings forward = calibrator<configs::accurate>::default_settings();
    REQUIRE(forward.estimator.primary.forward_response_yaw);  // the defaults
    REQUIRE(forward.estimator.primary.lever_arm_prior.value() > 0);
    forward.estimator.primary.use_vector_yaw = false;
    settings filter_with_lever = forward;
    forward.estimator.primary.track_road_tilt = false;
    settings similarity = forward;
    similarity.estimator.primary.forward_response_yaw = false;
    settings filter_without_lever = filter_with_lever;
    filter_without_lever.estimator.primary.lever_arm_prior = 0.0 * units::meters;
    const mount_estimate e_forward = run<configs::accurate>(log, forward).estimate();
    const mount_estimate e_similarity = run<configs::accurate>(log, similarity).estimate();
    const double forward_error = yaw_error_deg(e_forward, o.mount);
    const double similarity_error = yaw_error_deg(e_similarity, o.mount);
    const tilt_filter_yaw with_lever = tilt_filter_yaw_of(run<configs::accurate>(log, filter_with_lever), o.mount);
    const tilt_filter_yaw without_lever =
        tilt_filter_yaw_of(run<configs::accurate>(log, filter_without_lever), o.mount);
    const mount_estimate e_default = run<configs::accurate>(log).estimate();
    CAPTURE(yaw, forward_error, similarity_error, with_lever.error_deg, without_lever.error_deg,
            yaw_error_deg(e_default, o.mount));
    REQUIRE(e_forward.converged());
    CHECK(forward_error < 0.02);
    CHECK(similarity_error > 0.3);  // the case is what it claims to be
    CHECK(with_lever.error_deg < 0.05);
    CHECK(without_lever.error_deg > 0.3);
    CHECK(yaw_error_deg(e_default, o.mount) < 0.05);
  }
}

TEST_CASE("accurate configuration: estimates the GNSS latency", "[accurate][latency]") {
  simulation::noiseless_drive_options o;
  o.mount = mount_rotation(euler_zyx<double>{15 * deg, 0, 0});
  o.duration_s = 600;
  o.gps_latency_s = 0.4;
  const calibrator<configs::accurate> cal = run<configs::accurate>(simulation::make_noiseless_drive(o));
  const mount_estimate e = cal.estimate();
  REQUIRE(e.converged());
  REQUIRE(cal.estimator().primary().latency());
  CHECK(*cal.estimator().primary().latency() == Approx(0.4).margin(0.051));
  CHECK(yaw_error_deg(e, o.mount) < 0.05);
}

TEST_CASE("accurate configuration: without GNSS speed it falls back", "[accurate][gnss-free]") {
  simulation::noiseless_drive_options o;
  o.mount = mount_rotation(euler_zyx<double>{-20 * deg, 0, 0});
  o.duration_s = 288;  // 12 whole cycles, each with a turn: the turns give the sign
  o.turn_rate_deg_s = 10;
  o.turn_s = 3;
  o.gps_speed = false;
  const calibrator<configs::accurate> cal = run<configs::accurate>(simulation::make_noiseless_drive(o));
  CHECK(cal.estimator().using_fallback());
  const mount_estimate e = cal.estimate();
  REQUIRE(e.converged());
  CHECK(yaw_error_deg(e, o.mount) < 0.02);
}

TEST_CASE("accurate configuration: without GNSS speed and without turns the sign is only a guess",
          "[accurate][gnss-free]") {
  // Straight-line driving only: the axis is exact, but only the screen-toward-the-driver prior
  // gives its sign, so the estimate is not called converged.
  simulation::noiseless_drive_options o;
  o.mount = mount_rotation(euler_zyx<double>{-20 * deg, 0, 0});
  o.duration_s = 300;
  o.gps_speed = false;
  const calibrator<configs::accurate> cal = run<configs::accurate>(simulation::make_noiseless_drive(o));
  CHECK(cal.estimator().using_fallback());
  const mount_estimate e = cal.estimate();
  CHECK_FALSE(e.converged());
  CHECK(e.status == calibration_status::warming_up);
  CHECK(yaw_error_deg(e, o.mount) < 0.02);  // the prior's guess, right for this mount
  CHECK_FALSE(e.best_guess_sigma);          // the axis is sure, its sign is not
}

TEST_CASE("accurate configuration: status before enough driving", "[accurate]") {
  simulation::noiseless_drive_options o;
  o.duration_s = 8;  // stop and half a pull-away: too little
  const calibrator<configs::accurate> cal = run<configs::accurate>(simulation::make_noiseless_drive(o));
  const mount_estimate e = cal.estimate();
  CHECK_FALSE(e.converged());
  CHECK(e.progress < 1.0);
  // Half a pull-away holds no accelerating or braking event: no yaw to put a sigma on.
  CHECK_FALSE(e.best_guess_sigma);
}

TEST_CASE("accurate configuration: a best guess's sigma tracks its true error before it converges",
          "[accurate][sigma]") {
  // Eleven realistic urban drives (iPhone 4S profile, road grade and bank, GNSS noise), one
  // per sweep angle, looked at 45 s in: before most converge (the experiment's median is
  // 74 s). The oracle is the simulator's mount. A sigma that tracks the error puts it within
  // 2 sigma about 95 % of the time and has err/sigma of rms about 1; asserted loosely (80 %, rms
  // within [0.4, 2.5]) for eleven drives.
  int looked = 0, within = 0;
  double z2 = 0;
  for (int k = 0; k <= 10; ++k) {
    simulation::trip_options o;
    o.seed = 300 + static_cast<std::uint64_t>(k);
    o.duration = 46.0 * units::seconds;
    o.device = simulation::iphone_4s();
    o.vehicle.kind = simulation::scenario::urban;
    o.mount.initial = simulation::mount_from_angles(units::degrees(-50.0 + 10 * k));
    const Eigen::Matrix3d truth = simulation::mount_intervals(o.mount).front().r_vs;
    calibrator<configs::accurate> cal;
    std::optional<mount_estimate> at45;
    simulation::trip_simulator s(o);
    s.run([&](const imu_sample& x) { cal.push(x); },
          [&](const gps_fix& f) {
            cal.push(f);
            const mount_estimate e = cal.estimate();
            if (e.best_guess_sigma) CHECK(e.best_guess_sigma->value() > 0);
            if (e.converged()) {
              REQUIRE(e.best_guess_sigma);
              CHECK(e.best_guess_sigma->value() == e.yaw_sigma.value());
            }
            if (!at45 && f.t.value() >= 45) at45 = e;
          },
          [](const magnetometer_sample&) {}, [](const simulation::truth_sample&) {});
    REQUIRE(at45);
    if (at45->converged() || !at45->best_guess_sigma) continue;
    const double z = yaw_error_deg(*at45, truth) / units::in_degrees(*at45->best_guess_sigma);
    CAPTURE(k, z, units::in_degrees(*at45->best_guess_sigma));
    ++looked;
    within += z <= 2;
    z2 += z * z;
  }
  CAPTURE(looked, within, z2);
  REQUIRE(looked >= 6);  // most drives are still warming up at 45 s, with a best guess
  CHECK(within >= 0.8 * looked);
  const double rms = std::sqrt(z2 / looked);
  CHECK(rms > 0.4);
  CHECK(rms < 2.5);
}

namespace {
/// A 10-minute urban drive on a flat road with every sensor and GNSS error switched off and a
/// remount at 300 s: the attitude is the true one and GNSS exact, so what the carry through the
/// hand transfers is the old estimate itself. The oracle is the simulator's mount.
/// A 10-minute urban drive on a level road without sensor or vehicle effects (seed 23), the
/// phone at yaw -20 deg, pitch 2 deg, handled as given.
simulation::simulated_trip remount_trip_with(const simulation::remount& hand) {
  simulation::trip_options o;
  o.seed = 23;
  o.duration = 600.0 * units::seconds;
  o.vehicle.kind = simulation::scenario::urban;
  simulation::road_spec road = simulation::road_spec_for(o.vehicle.kind);
  road.grade_sd = 0;
  road.max_grade = 0;
  road.bank_mean = units::degrees(0);
  road.bank_sd = units::degrees(0);
  o.vehicle.road = road;
  o.realism = simulation::realism_switches::none();
  o.mount.initial = simulation::mount_from_angles(units::degrees(-20), units::degrees(2));
  o.mount.remounts.push_back(hand);
  return simulation::simulate(o);
}
/// ... picked up at 300 s, 4 s in the hand, put back at yaw 25 deg, pitch 6 deg.
simulation::simulated_trip remount_trip() {
  return remount_trip_with(
      {300.0 * units::seconds, 4.0 * units::seconds, simulation::mount_from_angles(units::degrees(25), units::degrees(6))});
}
}  // namespace

TEST_CASE("accurate configuration: carries the calibration through a remount", "[accurate][remount]") {
  const simulation::simulated_trip trip = remount_trip();
  REQUIRE(trip.mounts.size() == 2);
  const Eigen::Matrix3d before = trip.mounts[0].r_vs, after = trip.mounts[1].r_vs;
  const double settled = trip.mounts[1].placed;
  const double picked_up = trip.mounts[0].removed;

  SECTION("the old forward axis, turned by the attitude and the GNSS course, is the new one") {
    calibrator<configs::accurate> cal;
    const auto& estimator = cal.estimator().primary();
    std::optional<double> carried_at, converged_at;
    double carried_error = 0, carried_sigma = 0, error_when_converged = 0, sigma_before = 0;
    std::size_t events_when_converged = 0;
    replay(
        trip.imu, trip.gps, [&](const imu_sample& s) { cal.push(s); },
        [&](const gps_fix& f) {
          const double t = f.t.value();
          if (t < picked_up) sigma_before = units::in_degrees(cal.estimate().yaw_sigma);
          cal.push(f);
          if (t > settled && !carried_at && estimator.carried()) {
            carried_at = t;
            carried_error = signed_yaw_error_deg(estimator.carried()->first, after);
            carried_sigma = estimator.carried()->second / deg;
          }
          const mount_estimate e = cal.estimate();
          if (t > settled && estimator.remounts() == 1 && !converged_at && e.converged()) {
            converged_at = t;
            error_when_converged = yaw_error_deg(e, after);
            events_when_converged = e.events;
          }
        });
    cal.refit();
    REQUIRE(estimator.remounts() == 1);
    REQUIRE(carried_at);
    REQUIRE(converged_at);
    std::printf("remount: settled at %.1f s; carried at +%.1f s, %.3f deg off (sigma %.2f deg, old sigma %.2f deg); "
                "converged at +%.1f s, %.3f deg off, after %zu new events\n",
                settled, *carried_at - settled, carried_error, carried_sigma, sigma_before, *converged_at - settled,
                error_when_converged, events_when_converged);
    // Everything exact but the old estimate: the carried axis is as good as that was.
    CHECK(std::abs(carried_error) < 0.1);
    CHECK(std::abs(carried_error) <= 2 * carried_sigma);
    // Converged on the carried calibration before the three events a fresh start needs.
    CHECK(events_when_converged < cal.current_settings().estimator.primary.min_events);
    CHECK(error_when_converged < 0.1);
    CHECK(estimator.carried_rejections() == 0);
    // The end: the new mount, the carried prior confirmed by the new data.
    const mount_estimate e = cal.estimate();
    REQUIRE(e.converged());
    CHECK(yaw_error_deg(e, after) < 0.1);
    CHECK(yaw_error_deg(e, before) > 40);
    // The report: one remount, when the phone settled, as far tilted as the simulator turned
    // the up axis, the old calibration carried.
    CHECK(e.remounts == 1);
    const std::vector<remount_record> log = cal.remounts();
    REQUIRE(log.size() == 1);
    const double t0 = trip.imu.front().t.value();
    const double true_tilt = std::acos(std::clamp(before.row(2).dot(after.row(2)), -1.0, 1.0)) / deg;
    std::printf("remount report: after %.1f s (settled %.1f s), tilt %.2f deg (true %.2f deg), carry %s\n",
                log[0].after.value(), settled - t0, units::in_degrees(log[0].tilt), true_tilt, name(log[0].carry));
    CHECK(log[0].cause == remount_cause::handling);
    CHECK(log[0].after.value() >= settled - t0);
    CHECK(log[0].after.value() <= settled - t0 + 10);
    CHECK(std::abs(units::in_degrees(log[0].tilt) - true_tilt) < 0.5);
    CHECK(log[0].carry == carry_outcome::carried);
    REQUIRE(log[0].carried_sigma);
    CHECK(std::abs(units::in_degrees(*log[0].carried_sigma) - carried_sigma) < 1e-9);
  }

  SECTION("a carried calibration that the new data contradict is dropped") {
    // GNSS course 12 deg off from the handling on (a receiver that jumps): the carried axis is
    // 12 deg off, the new data say so, and the estimate is the new data's alone.
    std::vector<gps_fix> gps = trip.gps;
    for (gps_fix& f : gps)
      if (f.t.value() >= picked_up && f.course) f.course = *f.course + units::degrees(12);
    calibrator<configs::accurate> cal;
    const auto& estimator = cal.estimator().primary();
    double carried_error = 0;
    replay(
        trip.imu, gps, [&](const imu_sample& s) { cal.push(s); },
        [&](const gps_fix& f) {
          cal.push(f);
          if (estimator.carried() && carried_error == 0)
            carried_error = signed_yaw_error_deg(estimator.carried()->first, after);
        });
    cal.refit();
    REQUIRE(estimator.remounts() == 1);
    CHECK(std::abs(std::abs(carried_error) - 12) < 0.5);
    CHECK(estimator.carried_rejections() == 1);
    CHECK_FALSE(estimator.carried());
    REQUIRE(cal.remounts().size() == 1);
    CHECK(cal.remounts()[0].carry == carry_outcome::rejected);
    const mount_estimate e = cal.estimate();
    REQUIRE(e.converged());
    CHECK(yaw_error_deg(e, after) < 0.3);
  }

  SECTION("switched off, the new mount starts from nothing") {
    calibrator<configs::accurate>::settings settings = calibrator<configs::accurate>::default_settings();
    settings.estimator.primary.carry_through_remount = false;
    calibrator<configs::accurate> cal(settings);
    std::size_t events_when_converged = 0;
    bool converged = false;
    replay(
        trip.imu, trip.gps, [&](const imu_sample& s) { cal.push(s); },
        [&](const gps_fix& f) {
          cal.push(f);
          const mount_estimate e = cal.estimate();
          if (f.t.value() > settled && cal.estimator().primary().remounts() == 1 && !converged && e.converged()) {
            converged = true;
            events_when_converged = e.events;
          }
        });
    CHECK_FALSE(cal.estimator().primary().carried());
    REQUIRE(cal.remounts().size() == 1);
    CHECK(cal.remounts()[0].carry == carry_outcome::none);
    CHECK_FALSE(cal.remounts()[0].carried_sigma);
    REQUIRE(converged);
    CHECK(events_when_converged >= cal.current_settings().estimator.primary.min_events);
  }
}

TEST_CASE("accurate configuration: without GNSS speed the fallback forgets the old mount at a remount",
          "[accurate][remount][gnss-free]") {
  // The GNSS-free fallback detects no remount of its own; the regression watches the phone's
  // attitude, which needs no GNSS speed, and the fallback now follows its detections. The
  // oracle is the simulator's new mount; the control, the GNSS-free configuration alone on the
  // same log (the fallback as it was before), which mixes the two mounts and ends with no
  // estimate. The phone is handled at 120 s, to leave the turns after it time to give the sign.
  const simulation::simulated_trip trip = remount_trip_with(
      {120.0 * units::seconds, 4.0 * units::seconds, simulation::mount_from_angles(units::degrees(25), units::degrees(6))});
  REQUIRE(trip.mounts.size() == 2);
  const Eigen::Matrix3d before = trip.mounts[0].r_vs, after = trip.mounts[1].r_vs;
  std::vector<gps_fix> gps = trip.gps;
  for (gps_fix& f : gps) f.speed.reset();
  calibrator<configs::accurate> cal;
  calibrator<configs::gnss_free> alone;
  replay(
      trip.imu, gps,
      [&](const imu_sample& s) {
        cal.push(s);
        alone.push(s);
      },
      [&](const gps_fix& f) {
        cal.push(f);
        alone.push(f);
      });
  cal.refit();
  alone.refit();
  const mount_estimate e = cal.estimate(), mixed = alone.estimate();
  CAPTURE(e.status, yaw_error_deg(e, after), mixed.status, yaw_error_deg(mixed, after), yaw_error_deg(mixed, before),
          e.events, e.progress, e.best_guess_sigma.has_value(), mixed.best_guess_sigma.has_value(),
          cal.estimator().fallback().evidence().turns, cal.estimator().fallback().evidence().resolved);
  CHECK(cal.estimator().using_fallback());
  REQUIRE(cal.estimator().primary().remounts() == 1);
  CHECK(e.remounts == 1);
  REQUIRE(e.converged());
  CHECK(yaw_error_deg(e, after) < 0.1);
  CHECK_FALSE(mixed.converged());
  CHECK(yaw_error_deg(mixed, after) > 1);
}

TEST_CASE("accurate configuration: a remount only the drift check sees restarts from the latest driving",
          "[accurate][remount][drift]") {
  // The same remount, with the motion detector blinded (its thresholds out of reach), so that
  // only the drift check can find it: the yaw of the latest blocks against that of all before.
  const simulation::simulated_trip trip = remount_trip();
  const Eigen::Matrix3d before = trip.mounts[0].r_vs, after = trip.mounts[1].r_vs;
  const double settled = trip.mounts[1].placed;
  struct outcome {
    std::optional<double> restart_t;
    bool estimate_at_restart = false, converged_at_restart = false;
    double error_new = 0, error_old = 0;  // deg, just after the restart
    std::optional<double> within_1deg;    // first fix after the restart converged within 1 deg
    mount_estimate end;
  };
  auto drive = [&](bool keeps_recent) {
    calibrator<configs::accurate>::settings settings = calibrator<configs::accurate>::default_settings();
    settings.estimator.primary.handling_rate = 1e9 * units::radians_per_second;
    settings.estimator.primary.handling_rate_gyro = 1e9 * units::radians_per_second;
    settings.estimator.primary.detect_heading_handling = false;
    settings.estimator.primary.drift_keeps_recent = keeps_recent;
    calibrator<configs::accurate> cal(settings);
    outcome out;
    replay(
        trip.imu, trip.gps, [&](const imu_sample& s) { cal.push(s); },
        [&](const gps_fix& f) {
          const double t = f.t.value();
          cal.push(f);
          if (cal.estimator().primary().remounts() != 1) return;
          const mount_estimate e = cal.estimate();
          if (!out.restart_t) {
            out.restart_t = t;
            out.estimate_at_restart = e.yaw_estimated;
            out.converged_at_restart = e.converged();
            if (out.estimate_at_restart) {
              out.error_new = yaw_error_deg(e, after);
              out.error_old = yaw_error_deg(e, before);
            }
          }
          if (!out.within_1deg && e.converged() && yaw_error_deg(e, after) < 1) out.within_1deg = t;
        });
    cal.refit();
    out.end = cal.estimate();
    REQUIRE(cal.remounts().size() == 1);
    CHECK(cal.remounts()[0].cause == remount_cause::drift);
    CHECK(cal.remounts()[0].carry == carry_outcome::none);
    return out;
  };
  const outcome kept = drive(true), fresh = drive(false);
  REQUIRE(kept.restart_t);
  REQUIRE(fresh.restart_t);
  CHECK(*kept.restart_t == *fresh.restart_t);
  std::printf("drift remount: settled at %.1f s, found at +%.1f s; keeping the latest blocks: %.2f deg off the new "
              "mount at once (%.2f off the old), converged within 1 deg at +%.1f s; from nothing: at +%.1f s\n",
              settled, *kept.restart_t - settled, kept.error_new, kept.error_old,
              kept.within_1deg ? *kept.within_1deg - settled : -1.0,
              fresh.within_1deg ? *fresh.within_1deg - settled : -1.0);
  // From nothing, the restart has a few intervals and is not converged; kept, the data that
  // showed the drift already give the new mount (the 45 deg turn separates the two answers).
  CHECK_FALSE(fresh.converged_at_restart);
  REQUIRE(kept.estimate_at_restart);
  CHECK(kept.converged_at_restart);
  CHECK(kept.error_new < 5);
  CHECK(kept.error_old > 40);
  // Both end on the new mount; kept data converge no later than a fresh start.
  REQUIRE(kept.within_1deg);
  REQUIRE(fresh.within_1deg);
  CHECK(*kept.within_1deg <= *fresh.within_1deg);
  REQUIRE(kept.end.converged());
  CHECK(yaw_error_deg(kept.end, after) < 0.3);
}

namespace {
struct remount_outcome {
  std::vector<remount_record> log;
  std::optional<double> carried_error;  // deg, against the new mount
  double carried_sigma = 0;             // deg
  mount_estimate end;
};
remount_outcome calibrate_remount(const simulation::simulated_trip& trip,
                                  const calibrator<configs::accurate>::settings& settings) {
  calibrator<configs::accurate> cal(settings);
  const auto& estimator = cal.estimator().primary();
  remount_outcome out;
  replay(
      trip.imu, trip.gps, [&](const imu_sample& s) { cal.push(s); },
      [&](const gps_fix& f) {
        cal.push(f);
        if (!out.carried_error && estimator.carried()) {
          out.carried_error = signed_yaw_error_deg(estimator.carried()->first, trip.mounts.back().r_vs);
          out.carried_sigma = estimator.carried()->second / deg;
        }
      });
  cal.refit();
  out.log = cal.remounts();
  out.end = cal.estimate();
  return out;
}
}  // namespace

TEST_CASE("accurate configuration: a hand that turns the phone about the vertical only is seen by its heading",
          "[accurate][remount]") {
  // The phone turned 35 deg about the car's vertical axis, without wobble: the gyro's rate about
  // the horizontal axes stays at zero, so the rate check cannot see the hand. The phone's
  // heading (attitude) turns away from the GNSS course, which the heading check sees.
  simulation::remount hand;
  hand.at = 300.0 * units::seconds;
  hand.mount = simulation::mount_from_angles(units::degrees(15), units::degrees(2));
  hand.wobble = simulation::degrees_per_second(0);
  const simulation::simulated_trip trip = remount_trip_with(hand);
  REQUIRE(trip.mounts.size() == 2);
  const double settled = trip.mounts[1].placed - trip.imu.front().t.value();
  const Eigen::Matrix3d after = trip.mounts[1].r_vs;

  calibrator<configs::accurate>::settings settings = calibrator<configs::accurate>::default_settings();
  const remount_outcome seen = calibrate_remount(trip, settings);
  REQUIRE(seen.log.size() == 1);
  std::printf("remount about the vertical: settled at %.1f s, found at %.1f s (%s), carried %.3f deg off (sigma "
              "%.2f deg)\n",
              settled, seen.log[0].after.value(), name(seen.log[0].cause),
              seen.carried_error ? *seen.carried_error : std::nan(""), seen.carried_sigma);
  CHECK(seen.log[0].cause == remount_cause::handling);
  CHECK(seen.log[0].after.value() >= settled);
  CHECK(seen.log[0].after.value() <= settled + 10);
  CHECK(seen.log[0].carry == carry_outcome::carried);
  REQUIRE(seen.carried_error);
  CHECK(std::abs(*seen.carried_error) < 0.1);
  REQUIRE(seen.end.converged());
  CHECK(yaw_error_deg(seen.end, after) < 0.1);

  // Without the heading check only the drift check finds it, minutes later, and nothing is
  // carried (no hand was seen).
  settings.estimator.primary.detect_heading_handling = false;
  const remount_outcome blind = calibrate_remount(trip, settings);
  REQUIRE(blind.log.size() == 1);
  CHECK(blind.log[0].cause == remount_cause::drift);
  CHECK(blind.log[0].after.value() > settled + 10);
  CHECK(blind.log[0].carry == carry_outcome::none);
}

TEST_CASE("accurate configuration: without a gyro, the car's turns are not a hand", "[accurate][remount]") {
  // No gyro and no attitude: the library's own attitude is a low-pass of the specific force,
  // whose heading stands still while the GNSS course turns 30 deg in every cycle. The heading
  // check must not take that for a hand.
  simulation::noiseless_drive_options o;
  o.mount = simulation::mount_from_angles(units::degrees(20));
  o.turn_rate_deg_s = 10;
  o.with_gyro = false;
  o.with_attitude = false;
  const simulation::drive_log log = simulation::make_noiseless_drive(o);
  const calibrator<configs::accurate> cal = run<configs::accurate>(log);
  CHECK(cal.estimator().primary().remounts() == 0);
  // The same drive with a gyro: its heading follows the course, and nothing fires either.
  o.with_gyro = true;
  const calibrator<configs::accurate> with_gyro = run<configs::accurate>(simulation::make_noiseless_drive(o));
  CHECK(with_gyro.estimator().primary().remounts() == 0);
}

TEST_CASE("accurate configuration: an IMU dropout while the GNSS course turns is not a hand", "[accurate][remount]") {
  // A phone app's sensors throttled in the background: no IMU sample for 8 s around every
  // 30 deg turn after the first two minutes, while the fixes go on. The heading does not move
  // in the dropout and the course does; the heading check must not compare the two there.
  simulation::noiseless_drive_options o;
  o.mount = simulation::mount_from_angles(units::degrees(20));
  o.turn_rate_deg_s = 10;
  simulation::drive_log log = simulation::make_noiseless_drive(o);
  const double cycle = o.stop_s + o.accelerate_s + o.cruise_s + o.brake_s;
  const double turn_begins = o.stop_s + o.accelerate_s + (o.cruise_s - o.turn_s) / 2;
  const std::size_t before = log.imu.size();
  const double start = log.imu.front().t.value();
  log.imu.erase(std::remove_if(log.imu.begin(), log.imu.end(),
                               [&](const imu_sample& s) {
                                 const double t = s.t.value() - start;
                                 const double in_cycle = std::fmod(t, cycle);
                                 return t > 120 && in_cycle > turn_begins - 2 && in_cycle < turn_begins + 6;
                               }),
                log.imu.end());
  REQUIRE(log.imu.size() < before * 4 / 5);  // a quarter of the drive without IMU
  const calibrator<configs::accurate> cal = run<configs::accurate>(log);
  CHECK(cal.estimator().primary().remounts() == 0);
  const mount_estimate e = cal.estimate();
  REQUIRE(e.converged());
  CHECK(yaw_error_deg(e, o.mount) < 0.02);
}

TEST_CASE("accurate configuration: a phone picked up while the car stands is carried from before the stop",
          "[accurate][remount]") {
  // The hand comes 16 s into a stop of at least 24 s: no steady fix in the 15 s before the
  // hand's guard, but the car did not turn while it stood, so the steady driving before the
  // stop anchors the old calibration.
  const simulation::simulated_trip plain = remount_trip();
  const double t0 = plain.gps.front().t.value();
  std::optional<double> stop_begin;
  for (std::size_t i = 0; i < plain.gps.size() && !stop_begin; ++i) {
    const double t = plain.gps[i].t.value();
    if (t - t0 < 100 || t - t0 > 500 || plain.gps[i].speed->value() >= 0.3) continue;
    bool standing = true;
    for (std::size_t j = i; j < plain.gps.size() && plain.gps[j].t.value() <= t + 24; ++j)
      standing = standing && plain.gps[j].speed->value() < 0.3;
    if (standing) stop_begin = t;
  }
  REQUIRE(stop_begin);
  simulation::remount hand;
  hand.at = (*stop_begin + 16) * units::seconds;
  hand.mount = simulation::mount_from_angles(units::degrees(25), units::degrees(6));
  const simulation::simulated_trip trip = remount_trip_with(hand);
  // The car's motion does not depend on the phone's: the same stop.
  for (const gps_fix& f : trip.gps)
    if (f.t.value() >= *stop_begin && f.t.value() <= *stop_begin + 24) REQUIRE(f.speed->value() < 0.3);
  const double settled = trip.mounts[1].placed - trip.imu.front().t.value();

  calibrator<configs::accurate>::settings settings = calibrator<configs::accurate>::default_settings();
  const remount_outcome out = calibrate_remount(trip, settings);
  REQUIRE(out.log.size() == 1);
  std::printf("remount at a stop: picked up %.0f s into it, settled at %.1f s, found at %.1f s, carry %s, %.3f deg "
              "off (sigma %.2f deg)\n",
              hand.at.value() - *stop_begin, settled, out.log[0].after.value(), name(out.log[0].carry),
              out.carried_error ? *out.carried_error : std::nan(""), out.carried_sigma);
  CHECK(out.log[0].cause == remount_cause::handling);
  CHECK(out.log[0].after.value() <= settled + 10);
  CHECK(out.log[0].carry == carry_outcome::carried);
  REQUIRE(out.carried_error);
  CHECK(std::abs(*out.carried_error) < 0.1);
  CHECK(std::abs(*out.carried_error) <= 2 * out.carried_sigma);
  REQUIRE(out.end.converged());
  CHECK(yaw_error_deg(out.end, trip.mounts[1].r_vs) < 0.1);
}

TEST_CASE("the remount log keeps the latest remounts, oldest first", "[remount]") {
  estimators::remount_log log;
  CHECK(log.size() == 0);
  for (int i = 0; i < 11; ++i) {
    estimators::remount_log::entry e;
    e.t = i;
    log.push(e);
  }
  CHECK(log.total == 11);
  REQUIRE(log.size() == estimators::remount_log::capacity);
  for (std::size_t i = 0; i < log.size(); ++i) CHECK(log[i].t == double(11 - log.size() + i));
  CHECK(log.latest().t == 10);
}
