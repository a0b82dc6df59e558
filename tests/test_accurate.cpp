// The accurate configuration (GNSS regression estimator) on streams whose answer is known
// exactly: any mount, a constant accelerometer bias, turns, GNSS latency, no GNSS speed.
#include "catch.hpp"

#include "autocal/calibrator.hpp"
#include "autocal/configs/accurate.hpp"
#include "autocal/configs/paper.hpp"
#include "autocal/simulation/noiseless_drive.hpp"

using namespace autocal;

namespace {
constexpr double deg = pi_v<double> / 180;

template <class Config>
calibrator<Config> run(const simulation::drive_log& log) {
  calibrator<Config> cal;
  std::size_t g = 0;
  for (const imu_sample& s : log.imu) {
    while (g < log.gps.size() && log.gps[g].t.value() <= s.t.value()) cal.push(log.gps[g++]);
    cal.push(s);
  }
  cal.refit();
  return cal;
}

double error_deg(const mount_estimate& e, const Eigen::Matrix3d& truth) {
  return rotation_angle_between(Eigen::Matrix3d(e.rotation_vs.toRotationMatrix()), truth) / deg;
}
/// Yaw error: the angle between the estimated and true forward axes projected on the true
/// vehicle's horizontal plane.
double yaw_error_deg(const mount_estimate& e, const Eigen::Matrix3d& truth) {
  const Eigen::Vector3d f = truth * e.forward_axis_phone;  // estimated forward in true vehicle axes
  return std::abs(std::atan2(f.y(), f.x())) / deg;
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
}

TEST_CASE("accurate configuration: status before enough driving", "[accurate]") {
  simulation::noiseless_drive_options o;
  o.duration_s = 8;  // stop and half a pull-away: too little
  const calibrator<configs::accurate> cal = run<configs::accurate>(simulation::make_noiseless_drive(o));
  const mount_estimate e = cal.estimate();
  CHECK_FALSE(e.converged());
  CHECK(e.progress < 1.0);
}
