// The GNSS-free mode (configs/gnss_free.hpp): the forward axis from the straight-line principal
// axis, its sign from turns (a_lat = v omega_up), with no GNSS speed or no GNSS at all. Oracles:
// the exact mount of the noiseless drive (any sign, either turn direction, a constant bias),
// synthetic turns built with a known sign, and the known mount of realistic simulated drives.
#include <cmath>
#include <vector>

#include <Eigen/Geometry>

#include "autocal/calibrator.hpp"
#include "autocal/configs/accurate.hpp"
#include "autocal/configs/gnss_free.hpp"
#include "autocal/estimators/straight_line_axis.hpp"
#include "autocal/estimators/turn_informed.hpp"
#include "autocal/simulation/noiseless_drive.hpp"
#include "autocal/simulation/simulator.hpp"
#include "autocal/yaw/ambiguity/turn_direction.hpp"
#include "drive_replay.hpp"
#include "catch.hpp"

using namespace autocal;

namespace {
constexpr double deg = pi_v<double> / 180;

static_assert(yaw::is_ambiguity_policy_v<yaw::turn_direction<>>);
static_assert(yaw::is_turn_ambiguity_policy_v<yaw::turn_direction<yaw::forward_hemisphere>>);
static_assert(!yaw::is_turn_ambiguity_policy_v<yaw::forward_hemisphere>);
static_assert(estimators::is_estimator_policy_v<estimators::straight_line_axis>);
static_assert(estimators::is_estimator_policy_v<configs::gnss_free::estimator>);
static_assert(is_configuration_v<configs::gnss_free> && is_configuration_v<configs::gnss_free_float>);
static_assert(std::is_same_v<configs::accurate::gnss_free_estimator, configs::gnss_free::estimator>);

/// Feeds a log in time order; `with_fixes = false` drops every GNSS fix.
template <class Config>
calibrator<Config> run(const simulation::drive_log& log, bool with_fixes = true,
                       const typename calibrator<Config>::settings& s = calibrator<Config>::default_settings()) {
  calibrator<Config> cal(s);
  testing::replay(
      log.imu, log.gps, [&](const imu_sample& x) { cal.push(x); },
      [&](const gps_fix& f) {
        if (with_fixes) cal.push(f);
      });
  cal.refit();
  return cal;
}

/// Signed yaw error: the azimuth of the estimated forward axis in the true vehicle frame
/// (a flipped answer is near +-180 deg).
double yaw_error_deg(const mount_estimate& e, const Eigen::Matrix3d& truth) {
  const Eigen::Vector3d f = truth * e.forward_axis_phone;
  return std::atan2(f.y(), f.x()) / deg;
}

simulation::noiseless_drive_options turning_drive(const Eigen::Matrix3d& mount, double turn_rate_deg_s) {
  simulation::noiseless_drive_options o;
  o.mount = mount;
  // 12 whole cycles of 24 s, from rest to rest: the mean longitudinal acceleration is zero, so
  // the mean force is gravity alone and the turns' covariance lies exactly along the left axis.
  o.duration_s = 288;
  o.turn_rate_deg_s = turn_rate_deg_s;
  o.turn_s = 3;
  o.gps_speed = false;  // the GNSS-free case (fixes without speed)
  return o;
}
}  // namespace

TEST_CASE("gnss_free: the sign from turns, screen toward and away, left and right turns",
          "[gnss-free][noiseless]") {
  for (const double yaw : {-40.0, 10.0, 35.0})
    for (const bool away : {false, true})
      for (const double turn_rate : {8.0, -8.0}) {
        const Eigen::Matrix3d mount =
            mount_rotation(euler_zyx<double>{(yaw + (away ? 180 : 0)) * deg, 2 * deg, -1 * deg});
        const calibrator<configs::gnss_free> cal =
            run<configs::gnss_free>(simulation::make_noiseless_drive(turning_drive(mount, turn_rate)));
        const mount_estimate e = cal.estimate();
        const yaw::turn_evidence ev = cal.estimator().evidence();
        CAPTURE(yaw, away, turn_rate, ev.turns, ev.agree, ev.disagree, ev.z);
        REQUIRE(e.converged());
        REQUIRE(ev.resolved);
        // The candidate axis (within +-90 deg of the reference mount) was right for the screen
        // toward the driver and flipped for the screen away; every turn voted so.
        CHECK(ev.decided_sign == (away ? -1 : 1));
        CHECK((away ? ev.agree : ev.disagree) == 0);
        CHECK(std::abs(yaw_error_deg(e, mount)) < 0.01);
        // The turns' own yaw (covariance of the force with the yaw rate along the left axis).
        const std::optional<yaw::turn_yaw_estimate> ty = cal.estimator().ambiguity().turn_yaw();
        REQUIRE(ty);
        const double psi = wrap_pi(ty->yaw - mount_angles(mount, cal.estimator().ambiguity().reference()).yaw);
        CHECK(std::abs(psi) / deg < 0.05);
      }
}

TEST_CASE("gnss_free: immune to a constant accelerometer bias", "[gnss-free][noiseless][bias]") {
  for (const bool away : {false, true}) {
    const Eigen::Matrix3d mount = mount_rotation(euler_zyx<double>{(25.0 + (away ? 180 : 0)) * deg, 0, 0});
    simulation::noiseless_drive_options o = turning_drive(mount, 8);
    // The bias along the vehicle's right axis is larger than the turns' centripetal force
    // (6 m/s x 8 deg/s = 0.84 m/s^2): a correlation that did not remove the mean force would
    // read every (left) turn as a right one. Plus 0.3 m/s^2 on each phone axis.
    const Eigen::Vector3d left_s = mount.row(1).transpose();
    o.accelerometer_bias = -1.5 * left_s + Eigen::Vector3d(0.3, -0.3, 0.3);
    const calibrator<configs::gnss_free> cal = run<configs::gnss_free>(simulation::make_noiseless_drive(o));
    const mount_estimate e = cal.estimate();
    const yaw::turn_evidence ev = cal.estimator().evidence();
    CAPTURE(away, ev.turns, ev.agree, ev.disagree, ev.z);
    REQUIRE(e.converged());
    REQUIRE(ev.resolved);
    CHECK(ev.decided_sign == (away ? -1 : 1));
    CHECK((away ? ev.agree : ev.disagree) == 0);
    CHECK(std::abs(yaw_error_deg(e, mount)) < 0.01);
  }
}

TEST_CASE("gnss_free: no GNSS at all, float, and the accurate configuration's fallback",
          "[gnss-free][noiseless]") {
  const Eigen::Matrix3d mount = mount_rotation(euler_zyx<double>{-160 * deg, 1 * deg, 0}, reference_mount::portrait);
  const simulation::drive_log log = simulation::make_noiseless_drive(turning_drive(mount, -6));
  const mount_estimate none = run<configs::gnss_free>(log, false).estimate();
  const mount_estimate flt = run<configs::gnss_free_float>(log, false).estimate();
  const calibrator<configs::accurate> acc = run<configs::accurate>(log);
  REQUIRE(none.converged());
  REQUIRE(flt.converged());
  REQUIRE(acc.estimate().converged());
  CHECK(acc.estimator().using_fallback());
  CHECK(std::abs(yaw_error_deg(none, mount)) < 0.01);
  CHECK(std::abs(yaw_error_deg(flt, mount)) < 0.05);
  CHECK(std::abs(yaw_error_deg(acc.estimate(), mount)) < 0.01);
}

TEST_CASE("gnss_free: without turns the prior answers, and is not called sure", "[gnss-free][noiseless]") {
  const Eigen::Matrix3d away = mount_rotation(euler_zyx<double>{200 * deg, 0, 0});
  const simulation::drive_log log = simulation::make_noiseless_drive(turning_drive(away, 0));
  const calibrator<configs::gnss_free> cal = run<configs::gnss_free>(log);
  const yaw::turn_evidence ev = cal.estimator().evidence();
  CHECK(ev.turns == 0);
  CHECK_FALSE(ev.resolved);
  // The screen-toward-the-driver prior: the axis is right, its sign is the prior's (wrong here).
  // By default (require_resolved) the estimator does not claim a mount it cannot sign.
  CHECK_FALSE(cal.estimate().converged());
  CHECK(std::abs(std::abs(yaw_error_deg(cal.estimate(), away)) - 180) < 0.01);
  // Without require_resolved the prior's sign is reported as converged.
  calibrator<configs::gnss_free>::settings s = calibrator<configs::gnss_free>::default_settings();
  s.estimator.require_resolved = false;
  CHECK(run<configs::gnss_free>(log, true, s).estimate().converged());
}

TEST_CASE("turn_direction: sure after enough agreeing turns, then never flips back", "[gnss-free][ambiguity]") {
  // Synthetic turns with a known sign: the vehicle's left axis `left` in phone axes, gravity and
  // a bias on top; turn k of yaw rate +-omega for 3 s at speed v pushes v omega left.
  const Eigen::Matrix3d mount = mount_rotation(euler_zyx<double>{30 * deg, 0, 0});
  const Eigen::Vector3d left = mount.row(1).transpose(), up = mount.row(2).transpose();
  const Eigen::Vector3d bias(0.2, 0.4, -0.1);
  yaw::turn_direction<>::parameters p;
  bind_t<yaw::turn_direction<>, double> amb(p);
  const double psi = 30 * deg;  // the candidate: the true yaw
  double t = 0;
  auto drive_turn = [&](double omega, double v_sign) {
    for (int i = 0; i < 200; ++i) {  // 10 s: straight, turn, straight at 20 Hz
      yaw::turn_observation<double> o;
      o.dt = 0.05;
      const double w = (i >= 60 && i < 120) ? omega : 0.0;
      o.yaw_rate = w;
      o.specific_force = units::standard_gravity_si * up + v_sign * 8.0 * w * left + bias;
      o.up_mean = up;
      o.reference = reference_mount::landscape;
      t += 0.05;
      amb.observe(o, t);
    }
  };
  for (int k = 0; k < 4; ++k) drive_turn(k % 2 ? 0.3 : -0.25, 1);
  CHECK_FALSE(amb.decide(psi).resolved);  // 4 turns: z = 2 < 2.2
  CHECK(amb.resolve(psi) == Approx(psi));  // the prior (psi within +-90 deg)
  drive_turn(0.2, 1);
  const yaw::turn_evidence sure = amb.decide(psi);
  CHECK(sure.resolved);
  CHECK(sure.decided_sign == 1);
  CHECK(sure.agree == 5);
  CHECK(sure.z == Approx(std::sqrt(5.0)));
  // The other candidate of the same axis is turned back onto the locked one.
  CHECK(std::abs(wrap_pi(amb.resolve(psi + pi_v<double>) - psi)) < 1e-9);
  // Turns that vote the other way (a vehicle reversing through them) do not flip it back.
  for (int k = 0; k < 12; ++k) drive_turn(k % 2 ? 0.3 : -0.3, -1);
  const yaw::turn_evidence later = amb.decide(psi);
  CHECK(later.disagree == 12);
  CHECK(later.z < 0);
  CHECK(later.resolved);
  CHECK(std::abs(wrap_pi(amb.resolve(psi) - psi)) < 1e-9);
  CHECK(std::abs(wrap_pi(amb.resolve(psi + pi_v<double>) - psi)) < 1e-9);
  amb.reset();
  CHECK_FALSE(amb.resolved());
}

TEST_CASE("gnss_free: realistic drives without GNSS are never reported flipped once sure",
          "[gnss-free][simulation]") {
  struct drive {
    Eigen::Matrix3d mount;
    std::uint64_t seed;
  };
  const std::vector<drive> drives{
      {simulation::mount_from_angles(units::degrees(30)), 11},
      {simulation::mount_from_angles(units::degrees(-20 + 180), units::degrees(2)), 12},
      {simulation::mount_from_angles(units::degrees(160), {}, {}, reference_mount::flat), 13},
  };
  int resolved = 0;
  for (const drive& d : drives) {
    simulation::trip_options o;
    o.seed = d.seed;
    o.duration = 600.0 * units::seconds;
    o.device = simulation::iphone_4s();
    o.mount.initial = d.mount;
    calibrator<configs::gnss_free> cal;
    double next = 1, flipped_once_sure = 0;
    simulation::trip_simulator sim(o);
    sim.run(
        [&](const imu_sample& s) {
          cal.push(s);
          if (s.t.value() < next) return;
          next += 1;
          const mount_estimate e = cal.estimate();
          if (cal.estimator().evidence().resolved && e.converged() && std::abs(yaw_error_deg(e, d.mount)) > 90)
            flipped_once_sure += 1;
        },
        [](const gps_fix&) {}, [](const magnetometer_sample&) {}, [](const simulation::truth_sample&) {});
    cal.refit();
    const mount_estimate e = cal.estimate();
    const yaw::turn_evidence ev = cal.estimator().evidence();
    CAPTURE(d.seed, ev.turns, ev.agree, ev.disagree, units::in_degrees(e.yaw_sigma));
    CHECK(flipped_once_sure == 0);
    REQUIRE(e.converged());
    if (ev.resolved) {
      ++resolved;
      // Within 3 sigma of the truth, sigma being the jackknife's (the estimator's own claim).
      CHECK(std::abs(yaw_error_deg(e, d.mount)) < 3 * units::in_degrees(e.yaw_sigma) + 0.5);
    }
  }
  CHECK(resolved >= 2);  // ten urban minutes usually bring the five turns it needs
}
