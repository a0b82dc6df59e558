// Gravity removal (Eq. 2-5), raw yaw (Eq. 6) and the whole calibrator on noiseless streams,
// where the answer is known exactly.
#include "catch.hpp"

#include <random>

#include "autocal/calibrator.hpp"
#include "autocal/configs/paper.hpp"
#include "autocal/simulation/noiseless_drive.hpp"
#include "drive_replay.hpp"

using namespace autocal;

namespace {
constexpr double deg = pi_v<double> / 180;

template <class Config>
mount_estimate run(const simulation::drive_log& log) {
  calibrator<Config> cal;
  testing::replay_into(cal, log);
  cal.refit();
  return cal.estimate();
}

double angle_error_deg(const Eigen::Quaterniond& estimate, const Eigen::Matrix3d& truth) {
  return rotation_angle_between(Eigen::Matrix3d(estimate.toRotationMatrix()), truth) / deg;
}
}  // namespace

TEMPLATE_TEST_CASE("Eq. 2-6 recover the yaw of a landscape mount exactly", "[gravity][yaw]", float,
                   double) {
  using T = TestType;
  const bind_t<gravity::landscape_angles, T> removal{{}};
  const bind_t<yaw::paper_eq6, T> eq6{{}};
  const T g = T(units::standard_gravity_si);
  for (int yaw_deg = -180; yaw_deg < 180; yaw_deg += 10) {
    const mat3<T> r_vs = mount_rotation(euler_zyx<T>{T(yaw_deg * deg), 0, 0});
    for (const T a : {T(1.5), T(-2.0)}) {
      const vec3<T> f = r_vs.transpose() * vec3<T>(a, 0, g);
      const vec3<T> up = r_vs.transpose() * vec3<T>::UnitZ();
      const typename bind_t<gravity::landscape_angles, T>::signal_type angles =
          removal.attitude_signal(up);
      yaw::raw_yaw_input<T> in;
      in.specific_force = f;
      in.vehicle_acceleration = removal.vehicle_acceleration(f, angles);
      const yaw::raw_yaw_output<T> out = eq6(in);
      const T expected = a > 0 ? T(yaw_deg * deg) : wrap_pi(T(yaw_deg * deg + pi_v<double>));
      CAPTURE(yaw_deg, a);
      const T tol = std::is_same_v<T, float> ? T(1e-4) : T(1e-10);
      CHECK(std::abs(wrap_pi(out.yaw - expected)) < tol);
      CHECK(out.magnitude == Approx(std::abs(a)).epsilon(1e-5));
    }
  }
}

TEMPLATE_TEST_CASE("the general forms recover any mount's yaw exactly", "[gravity][yaw]", float,
                   double) {
  using T = TestType;
  const bind_t<gravity::full_attitude, T> removal{{}};
  const bind_t<yaw::leveled, T> leveled{{}};
  const T g = T(units::standard_gravity_si);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> angle(-pi_v<double>, pi_v<double>);
  for (int i = 0; i < 300; ++i) {
    // Random rotations, including far from every reference mount.
    const Eigen::Quaterniond qd = Eigen::Quaterniond::UnitRandom();
    const mat3<T> r_vs = qd.toRotationMatrix().template cast<T>();
    const T a = i % 2 ? T(1.0) : T(-1.7);
    const vec3<T> up = r_vs.transpose() * vec3<T>::UnitZ();
    const vec3<T> f = r_vs.transpose() * vec3<T>(a, 0, g);
    yaw::raw_yaw_input<T> in;
    in.specific_force = f;
    in.vehicle_acceleration = removal.vehicle_acceleration(f, removal.attitude_signal(up));
    in.up = up;
    in.up_mean = up;
    in.reference = leveled.reference_for(up);
    const yaw::raw_yaw_output<T> out = leveled(in);
    // The truth's yaw relative to the same reference.
    const euler_zyx<T> truth = mount_angles(r_vs, in.reference);
    const T expected = a > 0 ? truth.yaw : wrap_pi(truth.yaw + pi_v<T>);
    const T tol = std::is_same_v<T, float> ? T(2e-4) : T(1e-10);
    CAPTURE(i, name(in.reference));
    CHECK(std::abs(wrap_pi(out.yaw - expected)) < tol);
    CHECK(out.magnitude == Approx(std::abs(a)).epsilon(1e-4));
    (void)angle;
  }
}

TEMPLATE_TEST_CASE("paper configuration: sweep -50..50 deg recovered within 0.01 deg",
                   "[calibrator][paper]", configs::paper, configs::paper_float) {
  for (int yaw_deg = -50; yaw_deg <= 50; yaw_deg += 10) {
    simulation::noiseless_drive_options o;
    o.mount = mount_rotation(euler_zyx<double>{yaw_deg * deg, 0, 0});
    o.duration_s = 240;
    const simulation::drive_log log = simulation::make_noiseless_drive(o);
    const mount_estimate e = run<TestType>(log);
    CAPTURE(yaw_deg, e.values_used);
    REQUIRE(e.converged());
    CHECK(e.reference == reference_mount::landscape);
    CHECK(std::abs(units::in_degrees(e.yaw) - yaw_deg) < 0.01);
    CHECK(angle_error_deg(e.rotation_vs, o.mount) < 0.01);
  }
}

TEMPLATE_TEST_CASE("general configuration: any mount recovered within 0.01 deg",
                   "[calibrator][general]", configs::general, configs::general_float) {
  std::vector<std::pair<std::string, Eigen::Matrix3d>> mounts;
  for (reference_mount r : all_reference_mounts) {
    mounts.emplace_back(std::string(name(r)) + " +25 yaw",
                        mount_rotation(euler_zyx<double>{25 * deg, 4 * deg, -3 * deg}, r));
  }
  std::srand(5);
  for (int i = 0; i < 4; ++i)
    mounts.emplace_back("random " + std::to_string(i),
                        Eigen::Quaterniond::UnitRandom().toRotationMatrix());
  for (const auto& [label, mount] : mounts) {
    simulation::noiseless_drive_options o;
    o.mount = mount;
    o.duration_s = 240;
    const mount_estimate e = run<TestType>(simulation::make_noiseless_drive(o));
    CAPTURE(label, e.values_used, name(e.reference));
    REQUIRE(e.converged());
    CHECK(angle_error_deg(e.rotation_vs, mount) < 0.01);
  }
}

TEST_CASE("without attitude columns the calibrator uses its own estimate", "[calibrator]") {
  simulation::noiseless_drive_options o;
  o.mount = mount_rotation(euler_zyx<double>{-20 * deg, 0, 0});
  o.with_attitude = false;
  o.duration_s = 240;
  const mount_estimate e = run<configs::paper>(simulation::make_noiseless_drive(o));
  REQUIRE(e.converged());
  // The complementary filter absorbs part of each acceleration into its gravity estimate
  // (as a phone's does), which biases Eq. 2-5; the answer stays close but not exact.
  CHECK(std::abs(units::in_degrees(e.yaw) + 20) < 2.0);
}

TEST_CASE("status and counters", "[calibrator]") {
  calibrator<configs::paper> cal;
  CHECK(cal.estimate().status == calibration_status::no_data);
  simulation::noiseless_drive_options o;
  o.duration_s = 240;
  const simulation::drive_log log = simulation::make_noiseless_drive(o);
  for (std::size_t i = 0; i < 10; ++i) cal.push(log.imu[i]);
  CHECK(cal.estimate().status == calibration_status::warming_up);
  // Out-of-order and non-finite samples are counted, never used.
  cal.push(log.imu[3]);
  imu_sample bad = log.imu[10];
  bad.specific_force.x = std::numeric_limits<double>::quiet_NaN() * units::meters_per_second_squared;
  cal.push(bad);
  // A non-physical one (1e300 m/s^2) likewise.
  imu_sample absurd = log.imu[11];
  absurd.specific_force.z = 1e300 * units::meters_per_second_squared;
  cal.push(absurd);
  CHECK(cal.counters().rejected_time_order == 1);
  CHECK(cal.counters().rejected_non_finite == 1);
  CHECK(cal.counters().rejected_out_of_range == 1);
  for (std::size_t i = 12; i < log.imu.size(); ++i) cal.push(log.imu[i]);
  const mount_estimate e = cal.estimate();
  CHECK(e.converged());
  REQUIRE(e.converged_after);
  CHECK(e.converged_after->value() > 0);
  const calibration_counters& c = cal.counters();
  // All of log.imu but samples 10 and 11 (replaced by their NaN and 1e300 twins), plus the
  // repeated sample 3.
  CHECK(c.imu_samples == log.imu.size() + 1);
  // Every sample is accounted for.
  CHECK(c.passed_gate + c.gated_out + c.discontinuities + c.rejected_time_order +
            c.rejected_non_finite + c.rejected_out_of_range + c.rejected_spike + c.rejected_no_attitude ==
        c.imu_samples);
  // The paper's ambiguity rule keeps every gated value.
  CHECK(static_cast<std::size_t>(e.values_used) == c.passed_gate);
}
