// The magnetometer-compass baseline (magnetics/compass_baseline.hpp): exact recovery on a
// synthetic drive, the mount yaw within a derived tolerance on a simulated drive with exact
// sensors, the bias hard iron brings (against the calibrator's accurate configuration, with the
// simulator's true mount as the oracle), and bad input counted, never a crash.
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "autocal/autocal.hpp"
#include "autocal/simulation/simulator.hpp"
#include "catch.hpp"

namespace ac = autocal;
namespace mag = autocal::magnetics;
namespace sim = autocal::simulation;
using ac::units::degrees;

namespace {

constexpr double rad2deg = 180.0 / ac::pi_v<double>;
constexpr double year = 2026.0;

const mag::world_magnetic_model& wmm() {
  static const mag::world_magnetic_model model(
      mag::read_wmm_coefficients(std::string(AUTOCAL_TEST_DATA_DIR) + "/wmm/WMM2025.COF"));
  return model;
}

/// Yaw error of an estimate against the true R_VS (degrees): the azimuth of the estimated forward
/// axis in the true vehicle frame (bench/common.hpp's yaw_error_deg, `autocal experiment`'s).
double yaw_error_deg(const ac::mount_estimate& e, const Eigen::Matrix3d& truth) {
  const Eigen::Vector3d f = truth * e.forward_axis_phone;
  return std::atan2(f.y(), f.x()) * rad2deg;
}

/// The WMM's field at the simulator's start position, in ENU, so that the simulated world and the
/// compass's model agree (the simulator takes one constant field).
ac::magnetic_field3 field_at_start(const sim::trip_options& o) {
  const ac::geodesy::geodetic_position start{o.vehicle.latitude, o.vehicle.longitude, o.vehicle.altitude};
  return wmm().evaluate(start, year).enu();
}

struct drive_result {
  ac::mount_estimate compass, accurate;
  mag::compass_baseline_counters counters;
  Eigen::Matrix3d truth;
  double max_declination_change_deg = 0;  // over the fixes, against the start's
};

drive_result run_drive(const sim::trip_options& o, const mag::compass_baseline_settings& cs) {
  mag::compass_baseline compass(wmm(), cs);
  ac::calibrator<ac::configs::accurate> cal;
  drive_result r;
  r.truth = sim::mount_intervals(o.mount).front().r_vs;
  const ac::geodesy::geodetic_position start{o.vehicle.latitude, o.vehicle.longitude, o.vehicle.altitude};
  const double d0 = *mag::magnetic_declination(wmm(), start, year) / ac::units::radians;
  sim::trip_simulator s(o);
  s.run(
      [&](const ac::imu_sample& x) {
        cal.push(x);
        compass.push(x);
      },
      [&](const ac::gps_fix& f) {
        cal.push(f);
        compass.push(f);
        const ac::geodesy::geodetic_position p{f.latitude, f.longitude,
                                               f.altitude ? *f.altitude : 0.0 * ac::units::meters};
        if (const auto d = mag::magnetic_declination(wmm(), p, year))
          r.max_declination_change_deg =
              std::max(r.max_declination_change_deg, std::abs(ac::wrap_pi(d->value() - d0)) * rad2deg);
      },
      [&](const ac::magnetometer_sample& m) { compass.push(m); }, [](const sim::truth_sample&) {});
  cal.refit();
  r.compass = compass.estimate();
  r.accurate = cal.estimate();
  r.counters = compass.counters();
  return r;
}

/// A level, straight synthetic drive: the vehicle at heading h (clockwise from north) for a few
/// fixes at a time, the phone at R_VS, the field B_W in ENU, exact readings.
struct synthetic {
  Eigen::Matrix3d r_vs;
  Eigen::Vector3d field_enu;
  double t = 0;

  static Eigen::Matrix3d r_wv(double heading) {  // forward (x_V) at azimuth h: ENU (sin h, cos h, 0)
    return ac::rot_z(ac::pi_v<double> / 2 - heading);
  }
  template <class Sink>
  void drive(Sink& sink, double heading, int fixes) {
    const Eigen::Matrix3d r_ws = r_wv(heading) * r_vs;
    const Eigen::Vector3d f_s = r_ws.transpose() * Eigen::Vector3d(0, 0, ac::units::standard_gravity_si);
    const Eigen::Vector3d m_s = r_ws.transpose() * field_enu;
    for (int k = 0; k < fixes; ++k) {
      for (int i = 0; i < 20; ++i) {  // 20 Hz IMU, 40 Hz magnetometer, 1 Hz GNSS
        t += 0.05;
        ac::imu_sample s;
        s.t = t * ac::units::seconds;
        s.specific_force = ac::acceleration3::from_si(f_s);
        s.attitude = Eigen::Quaterniond(r_ws);  // level frame = ENU
        sink.push(s);
        for (int j = 0; j < 2; ++j) {
          ac::magnetometer_sample m;
          m.t = (t - 0.025 * (1 - j)) * ac::units::seconds;
          m.field = ac::magnetic_field3::from_si(m_s);
          sink.push(m);
        }
      }
      ac::gps_fix f;
      f.t = t * ac::units::seconds;
      f.latitude = degrees(40.482);
      f.longitude = degrees(-3.364);
      f.altitude = 650.0 * ac::units::meters;
      f.speed = 10.0 * ac::units::meters_per_second;
      f.course = ac::units::radians_of(ac::wrap_pi(heading));
      sink.push(f);
    }
  }
};

}  // namespace

TEST_CASE("synthetic level drive: the compass recovers the mount exactly, and the vehicle's heading") {
  // Oracle: the construction. Exact readings, a level road and the model's own field at the
  // fixes' position: every difference d_k is the mount yaw, so the only error is rounding.
  const ac::geodesy::geodetic_position here{degrees(40.482), degrees(-3.364), 650.0 * ac::units::meters};
  for (const ac::reference_mount ref : {ac::reference_mount::landscape, ac::reference_mount::portrait,
                                        ac::reference_mount::flat}) {
    synthetic s;
    s.r_vs = ac::mount_rotation(ac::euler_zyx<double>{25.0 / rad2deg, 3.0 / rad2deg, -2.0 / rad2deg}, ref);
    s.field_enu = wmm().evaluate(here, year).enu().si();
    for (const mag::compass_up_source up : {mag::compass_up_source::mean_specific_force, mag::compass_up_source::attitude}) {
      mag::compass_baseline_settings cs;
      cs.year = year;
      cs.up_source = up;
      mag::compass_baseline c(wmm(), cs);
      for (const double h_deg : {10.0, 95.0, 200.0, 300.0}) s.drive(c, h_deg / rad2deg, 12);
      const ac::mount_estimate e = c.estimate();
      // 4 legs x 12 fixes, the first fix of each leg turns (up to 105 deg in 1 s), the very first
      // has no previous course: 4 x 11 = 44 used.
      CHECK(c.counters().fixes_used == 44);
      CHECK(c.counters().fix_turning == 3);
      CHECK(c.counters().fix_no_previous_course == 1);
      REQUIRE(e.converged());
      CHECK(c.reference() == ref);
      CHECK(e.reference == ref);
      CHECK(std::abs(yaw_error_deg(e, s.r_vs)) < 1e-9);
      CHECK(ac::units::in_degrees(e.yaw) == Approx(25.0).margin(1e-9));
      CHECK(ac::units::in_degrees(e.pitch) == Approx(3.0).margin(1e-9));
      CHECK(ac::units::in_degrees(e.roll) == Approx(-2.0).margin(1e-9));
      CHECK(ac::units::in_degrees(e.yaw_spread) < 1e-5);
      CHECK(ac::rotation_angle_between<double>(e.rotation_vs.toRotationMatrix(), s.r_vs) < 1e-9);
      // The vehicle's heading from the compass with the true mount: the last leg's 300 deg.
      const mag::compass_heading h = c.vehicle_heading(Eigen::Quaterniond(s.r_vs));
      REQUIRE(h.ok());
      CHECK(ac::wrap_pi(h.true_heading.value() - 300.0 / rad2deg) == Approx(0.0).margin(1e-12));
    }
  }
}

TEST_CASE("simulated drive, magnetometer and every other effect exact: mount yaw within the derived tolerance") {
  // What remains with realism_switches::none() on a flat road (grade and bank 0, so the vehicle
  // is level and its forward axis horizontal):
  //  - the attitude is the truth (os_attitude_filter off), the field exact (magnetic_errors off),
  //    the course exact (gnss_errors, gnss_latency off): every used fix sees the mount yaw but for
  //  - the time between the fix and the latest magnetometer sample, at most one magnetometer
  //    period 1/40 s, while the course turns at most max_course_rate = 2 deg/s: 0.05 deg;
  //  - the declination the compass takes at each fix against the constant field the simulator
  //    uses (the WMM's at the start): at most the change of D over the drive (measured, added).
  sim::trip_options o;
  o.seed = 3;
  o.duration = 600.0 * ac::units::seconds;
  o.device = sim::iphone_4s();
  o.mount.initial = sim::mount_from_angles(degrees(-40.0));
  o.realism = sim::realism_switches::none();
  sim::road_spec road = sim::road_spec_for(sim::scenario::urban);
  road.constant_grade = 0.0;
  road.constant_bank = degrees(0.0);
  o.vehicle.road = road;
  o.earth_field = field_at_start(o);
  mag::compass_baseline_settings cs;
  cs.year = year;
  cs.up_source = mag::compass_up_source::attitude;
  const drive_result r = run_drive(o, cs);
  const double tolerance_deg = 2.0 / 40.0 + r.max_declination_change_deg + 1e-9;
  INFO("declination change over the drive " << r.max_declination_change_deg << " deg, tolerance " << tolerance_deg
                                            << " deg, fixes used " << r.counters.fixes_used << ", error "
                                            << yaw_error_deg(r.compass, r.truth) << " deg, spread "
                                            << ac::units::in_degrees(r.compass.yaw_spread) << " deg");
  REQUIRE(r.compass.converged());
  CHECK(r.counters.fixes_used > 300);
  CHECK(std::abs(yaw_error_deg(r.compass, r.truth)) <= tolerance_deg);
  // The spread of the differences is bounded by the same per-fix error.
  CHECK(ac::units::in_degrees(r.compass.yaw_spread) <= tolerance_deg);
}

TEST_CASE("hard iron biases the compass baseline, the accurate configuration does not see it") {
  // Four drives (iPhone 4S, urban, 10 min, seeds 1-4, mount yaws -10, 30, -40, 0 deg, every
  // non-magnetic effect on), each twice: the magnetometer exact, then with the simulator's hard
  // iron alone (phone 3 uT and cabin 6 uT per axis, 1 sigma; noise, soft iron, drift and
  // interference set to zero). The oracle is the simulator's true mount.
  // Why a bias: the hard iron b, fixed in phone axes, adds b_h to the horizontal field H = 25 uT,
  // a heading error of about |b_h|/H sin(theta + phi) along the car's heading theta (|b_h| about
  // 9 uT here: up to 20 deg). It would average out over a drive spending equal time on every
  // heading; a route does not, so the mean keeps part of it, and the spread shows the rest. The
  // claimed sigma (spread / sqrt(n)) treats the error as noise, so the bias exceeds it.
  // Measured when this test was written (compass error in deg, magnetometer exact -> hard iron,
  // with the hard-iron run's claimed sigma and spread; the accurate configuration's error):
  //   seed 1: +0.83 (spread 1.7) -> +2.26 (sigma 0.71, spread 12.7); accurate -0.32
  //   seed 2: +0.16              -> +0.32 (sigma 0.50, spread  9.9); accurate -0.17
  //   seed 3: -0.65              -> -0.10 (sigma 1.28, spread 25.2); accurate +0.46
  //   seed 4: -2.34 (spread 1.8) -> +6.53 (sigma 0.08, spread  1.6); accurate +0.23
  //   mean |error|: compass exact 1.00, hard iron 2.30, accurate 0.29.
  // So the hard iron shows as a fluctuation (the spread grows where the route turns: seeds 1-3)
  // or as an offset the claimed sigma does not explain (seed 4, a drive with few heading changes):
  // a first version of this test asserted both in every drive and failed on seeds 4 and 2-3
  // respectively; what holds in every drive is one or the other, asserted below. The compass
  // with the magnetometer exact is not asserted on (1.00 deg mean: the mean specific force's tilt
  // on grades and accelerations, GNSS noise), only reported.
  const double yaws[4] = {-10, 30, -40, 0};
  double sum_exact = 0, sum_hard = 0, sum_accurate = 0;
  int beyond_sigma = 0;
  for (int k = 0; k < 4; ++k) {
    sim::trip_options o;
    o.seed = static_cast<std::uint64_t>(k + 1);
    o.duration = 600.0 * ac::units::seconds;
    o.device = sim::iphone_4s();
    o.mount.initial = sim::mount_from_angles(degrees(yaws[k]));
    o.earth_field = field_at_start(o);
    mag::compass_baseline_settings cs;
    cs.year = year;

    sim::trip_options exact = o;
    exact.realism.magnetic_errors = false;
    sim::trip_options hard = o;
    hard.device.magnetometer.noise_sd = ac::units::microtesla(0.0);
    hard.device.magnetometer.resolution = ac::units::microtesla(0.0);
    hard.device.magnetometer.soft_iron_sd = 0.0;
    hard.device.magnetometer.drift_sd = ac::units::microtesla(0.0);
    hard.cabin.soft_iron_sd = 0.0;
    hard.cabin.interference_every = 0.0 * ac::units::seconds;

    const drive_result a = run_drive(exact, cs);
    const drive_result b = run_drive(hard, cs);
    const double err_exact = yaw_error_deg(a.compass, a.truth), err_hard = yaw_error_deg(b.compass, b.truth);
    const double acc_exact = yaw_error_deg(a.accurate, a.truth), acc_hard = yaw_error_deg(b.accurate, b.truth);
    const double sigma_hard = ac::units::in_degrees(b.compass.yaw_sigma);
    INFO("seed " << o.seed << ": fixes used " << a.counters.fixes_used << ", compass exact " << err_exact
                 << " deg (spread " << ac::units::in_degrees(a.compass.yaw_spread) << "), hard iron " << err_hard
                 << " deg (sigma " << sigma_hard << ", spread " << ac::units::in_degrees(b.compass.yaw_spread)
                 << "); accurate " << acc_exact << " / " << acc_hard << " deg");
    REQUIRE(a.compass.converged());
    REQUIRE(b.compass.converged());
    REQUIRE(b.accurate.converged());
    // The gates do not look at the magnetometer: the same fixes in both runs.
    CHECK(a.counters.fixes_used == b.counters.fixes_used);
    // The accurate configuration never reads the magnetometer: bit-identical in both runs.
    CHECK(acc_exact == acc_hard);
    // The hard iron shows as a fluctuation (spread of the differences) or as an offset (error
    // beyond 3 claimed sigmas).
    const bool fluctuates = ac::units::in_degrees(b.compass.yaw_spread) > 3 * ac::units::in_degrees(a.compass.yaw_spread);
    const bool offset = std::abs(err_hard) > 3 * sigma_hard;
    CHECK((fluctuates || offset));
    sum_exact += std::abs(err_exact);
    sum_hard += std::abs(err_hard);
    sum_accurate += std::abs(acc_hard);
    beyond_sigma += std::abs(err_hard) > 3 * sigma_hard ? 1 : 0;
  }
  const double mean_exact = sum_exact / 4, mean_hard = sum_hard / 4, mean_accurate = sum_accurate / 4;
  INFO("mean |error|: compass exact " << mean_exact << ", hard iron " << mean_hard << ", accurate " << mean_accurate
                                      << " deg; hard iron beyond 3 claimed sigmas in " << beyond_sigma << " of 4");
  // With hard iron the compass is off by more than 2 deg on average, several times the accurate
  // configuration's error, which stays within the 1 deg it calls converged.
  CHECK(mean_hard > 2.0);
  CHECK(mean_accurate < 1.0);
  CHECK(mean_hard > 3 * mean_accurate);
}

TEST_CASE("bad input: counted rejections, no crash, no estimate from nothing") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  mag::compass_baseline_settings cs;
  cs.year = year;

  SECTION("no magnetometer samples") {
    synthetic s;
    s.r_vs = ac::mount_rotation(ac::euler_zyx<double>{0.2, 0, 0}, ac::reference_mount::landscape);
    s.field_enu = Eigen::Vector3d(0, 25e-6, -37e-6);
    struct no_mag {
      mag::compass_baseline& c;
      void push(const ac::imu_sample& x) { c.push(x); }
      void push(const ac::magnetometer_sample&) {}
      void push(const ac::gps_fix& f) { c.push(f); }
    };
    mag::compass_baseline c(wmm(), cs);
    no_mag sink{c};
    s.drive(sink, 1.0, 20);
    CHECK(c.counters().gps_fixes == 20);
    CHECK(c.counters().fixes_used == 0);
    CHECK(c.counters().fix_no_magnetometer == 19);
    CHECK(c.estimate().status == ac::calibration_status::no_data);
    CHECK_FALSE(c.vehicle_heading(Eigen::Quaterniond(s.r_vs)).ok());
  }

  SECTION("fixes without speed or course, slow, NaN, time going backwards") {
    mag::compass_baseline c(wmm(), cs);
    ac::gps_fix f;
    f.latitude = degrees(40.482);
    f.longitude = degrees(-3.364);
    f.t = 1.0 * ac::units::seconds;
    c.push(f);  // no speed
    f.t = 2.0 * ac::units::seconds;
    f.speed = 10.0 * ac::units::meters_per_second;
    c.push(f);  // no course
    f.t = 3.0 * ac::units::seconds;
    f.speed = 1.0 * ac::units::meters_per_second;
    f.course = degrees(10.0);
    c.push(f);  // slow
    f.t = 4.0 * ac::units::seconds;
    f.speed = nan * ac::units::meters_per_second;
    c.push(f);  // NaN speed
    f.speed = 10.0 * ac::units::meters_per_second;
    f.course = ac::units::radians_of(nan);
    f.t = 5.0 * ac::units::seconds;
    c.push(f);  // NaN course
    f.course = degrees(10.0);
    f.latitude = ac::units::radians_of(nan);
    f.t = 6.0 * ac::units::seconds;
    c.push(f);  // NaN latitude
    f.latitude = degrees(40.482);
    f.t = ac::units::time::from_value(nan);
    c.push(f);  // NaN time
    f.t = 2.5 * ac::units::seconds;
    c.push(f);  // backwards
    f.t = 7.0 * ac::units::seconds;
    c.push(f);  // valid, but the previous course (3 s) is 4 s old: no course rate
    const mag::compass_baseline_counters& k = c.counters();
    CHECK(k.gps_fixes == 9);
    CHECK(k.fix_no_speed == 1);
    CHECK(k.fix_no_course == 1);
    CHECK(k.fix_slow == 1);
    CHECK(k.rejected_fix_non_finite == 4);
    CHECK(k.rejected_fix_time_order == 1);
    CHECK(k.fix_no_previous_course == 1);
    CHECK(k.fixes_used == 0);
    CHECK(c.estimate().status == ac::calibration_status::no_data);
  }

  SECTION("NaN IMU and magnetometer samples, time order, a fix outside the model's epoch") {
    mag::compass_baseline_settings late = cs;
    late.year = 2031.0;  // WMM2025 is valid for 2025.0 .. 2030.0
    mag::compass_baseline c(wmm(), late);
    ac::imu_sample s;
    s.t = 1.0 * ac::units::seconds;
    s.specific_force = ac::acceleration3::from_si(Eigen::Vector3d(nan, 0, 9.8));
    c.push(s);
    s.specific_force = ac::acceleration3::from_si(Eigen::Vector3d(9.8, 0, 0));
    s.attitude = Eigen::Quaterniond(nan, 0, 0, 0);
    c.push(s);
    s.attitude.reset();
    c.push(s);  // accepted
    c.push(s);  // same time: rejected
    ac::magnetometer_sample m;
    m.t = 1.0 * ac::units::seconds;
    m.field = ac::magnetic_field3::from_si(Eigen::Vector3d(nan, 0, 0));
    c.push(m);
    m.field = ac::magnetic_field3::from_si(Eigen::Vector3d(-37e-6, 0, 25e-6));
    c.push(m);  // accepted
    m.t = 0.5 * ac::units::seconds;
    c.push(m);  // backwards
    ac::gps_fix f;
    f.latitude = degrees(40.482);
    f.longitude = degrees(-3.364);
    f.speed = 10.0 * ac::units::meters_per_second;
    f.course = degrees(10.0);
    f.t = 0.5 * ac::units::seconds;
    c.push(f);
    f.t = 1.0 * ac::units::seconds;
    c.push(f);
    const mag::compass_baseline_counters& k = c.counters();
    CHECK(k.imu_samples == 4);
    CHECK(k.rejected_imu_non_finite == 2);
    CHECK(k.rejected_imu_time_order == 1);
    CHECK(k.magnetometer_samples == 3);
    CHECK(k.rejected_magnetometer_non_finite == 1);
    CHECK(k.rejected_magnetometer_time_order == 1);
    CHECK(k.fix_no_previous_course == 1);
    CHECK(k.fix_no_declination == 1);
    CHECK(k.fixes_used == 0);
    CHECK(c.estimate().status == ac::calibration_status::no_data);
  }

  SECTION("a field along the vertical is refused by the compass, counted") {
    mag::compass_baseline c(wmm(), cs);
    for (int k = 0; k < 5; ++k) {
      const double t = 1.0 + k;
      ac::imu_sample s;
      s.t = t * ac::units::seconds;
      s.specific_force = ac::acceleration3::from_si(Eigen::Vector3d(9.8, 0, 0));
      c.push(s);
      ac::magnetometer_sample m;
      m.t = t * ac::units::seconds;
      m.field = ac::magnetic_field3::from_si(Eigen::Vector3d(-40e-6, 0, 0));  // straight down
      c.push(m);
      ac::gps_fix f;
      f.t = t * ac::units::seconds;
      f.latitude = degrees(40.482);
      f.longitude = degrees(-3.364);
      f.speed = 10.0 * ac::units::meters_per_second;
      f.course = degrees(10.0);
      c.push(f);
    }
    CHECK(c.counters().fix_compass_refused == 4);
    CHECK(c.counters().fix_no_previous_course == 1);
    CHECK(c.estimate().status == ac::calibration_status::no_data);
  }
}
