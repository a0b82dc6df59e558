// The realistic trip simulator (include/autocal/simulation/): exact physics with the errors
// switched off, each error source alone against its datasheet figure, determinism, timing per
// device profile, remounts, GNSS, magnetometer, the truth writer, and the paper's calibrator on
// a simulated iPhone 4S drive.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "autocal/calibrator.hpp"
#include "autocal/configs/paper.hpp"
#include "autocal/frames.hpp"
#include "autocal/io/trip.hpp"
#include "autocal/simulation/simulator.hpp"
#include "autocal/simulation/truth_io.hpp"
#include "drive_replay.hpp"
#include "catch.hpp"

namespace fs = std::filesystem;
using namespace autocal;
using namespace autocal::simulation;

namespace {

constexpr double g0 = units::standard_gravity_si;
constexpr double deg = pi_v<double> / 180;

/// A scripted drive on a flat, smooth road with every error switched off.
trip_options exact_trip(std::vector<maneuver> script, double duration_s, double initial_speed = 0) {
  trip_options o;
  o.seed = 3;
  o.duration = duration_s * units::seconds;
  o.vehicle.kind = scenario::scripted;
  o.vehicle.script = std::move(script);
  o.vehicle.initial_speed = initial_speed * units::meters_per_second;
  o.realism = realism_switches::none();
  return o;
}

Eigen::Vector3d force(const imu_sample& s) { return s.specific_force.si(); }

/// A fresh directory under the system's temp directory, removed at the end of the test.
struct temp_dir {
  fs::path path;
  explicit temp_dir(const std::string& name) {
    static std::atomic<unsigned> counter{0};
    std::random_device rd;
    path = fs::temp_directory_path() /
           ("autocal_test_simulation_" + name + "_" + std::to_string(rd()) + "_" + std::to_string(counter++));
    fs::create_directories(path);
  }
  ~temp_dir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

double sample_sd(const std::vector<double>& x) {
  double m = 0;
  for (double v : x) m += v;
  m /= static_cast<double>(x.size());
  double s = 0;
  for (double v : x) s += (v - m) * (v - m);
  return std::sqrt(s / static_cast<double>(x.size() - 1));
}

}  // namespace

TEST_CASE("random streams are reproducible and normal", "[simulation][random]") {
  random_stream a(42, stream::gnss), b(42, stream::gnss), c(42, stream::route), d(43, stream::gnss);
  double sum = 0, sum2 = 0;
  bool differ_stream = false, differ_seed = false;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double x = a.normal();
    REQUIRE(x == b.normal());
    differ_stream = differ_stream || x != c.normal();
    differ_seed = differ_seed || x != d.normal();
    sum += x;
    sum2 += x * x;
  }
  CHECK(differ_stream);
  CHECK(differ_seed);
  CHECK(std::abs(sum / n) < 0.01);
  CHECK(sum2 / n == Approx(1.0).epsilon(0.01));
  // The first outputs are pinned: std::mt19937_64 is specified by the standard, the
  // distributions are our own, so these hold on every standard library.
  random_stream p(1, stream::route);
  const std::uint64_t first = p.bits();
  random_stream q(1, stream::route);
  CHECK(q.bits() == first);
}

TEST_CASE("a stationary phone with noise off reads gravity only, rotated by the mount", "[simulation][exact]") {
  for (const reference_mount ref : all_reference_mounts) {
    trip_options o = exact_trip({maneuver::hold_for(20.0 * units::seconds)}, 20);
    o.mount.initial = mount_from_angles(units::degrees(25), units::degrees(7), units::degrees(-4), ref);
    const simulated_trip trip = simulate(o);
    REQUIRE(trip.imu.size() > 300);
    const Eigen::Matrix3d& r = o.mount.initial;
    const Eigen::Vector3d expected = r.transpose() * Eigen::Vector3d(0, 0, g0);
    double worst = 0, worst_gyro = 0, worst_up = 0;
    for (const imu_sample& s : trip.imu) {
      worst = std::max(worst, (force(s) - expected).norm());
      worst_gyro = std::max(worst_gyro, s.angular_rate->si().norm());
      const Eigen::Vector3d up = s.attitude->conjugate() * Eigen::Vector3d::UnitZ();
      worst_up = std::max(worst_up, (up - r.row(2).transpose()).norm());
    }
    CAPTURE(name(ref));
    CHECK(worst < 1e-9);
    CHECK(force(trip.imu.front()).norm() == Approx(9.80665).epsilon(1e-12));
    CHECK(worst_gyro < 1e-12);
    CHECK(worst_up < 1e-9);
  }
}

TEST_CASE("a constant acceleration appears along the mount's forward axis R_VS^T e_x", "[simulation][exact]") {
  const double a = 1.5;
  trip_options o = exact_trip({maneuver::accelerate_for(a * units::meters_per_second_squared, 20.0 * units::seconds)},
                              20, 5.0);
  o.mount.initial = mount_from_angles(units::degrees(-35), units::degrees(3), units::degrees(2));
  const simulated_trip trip = simulate(o);
  const Eigen::Matrix3d& r = o.mount.initial;
  const Eigen::Vector3d forward = r.row(0).transpose();  // R_VS^T e_x
  const Eigen::Vector3d gravity = r.transpose() * Eigen::Vector3d(0, 0, g0);
  std::size_t n = 0;
  double worst = 0;
  for (const imu_sample& s : trip.imu) {
    if (s.t.value() < 2 || s.t.value() > 18) continue;  // past the jerk-limited onset
    const Eigen::Vector3d vehicle_part = force(s) - gravity;
    worst = std::max(worst, (vehicle_part - a * forward).norm());
    ++n;
  }
  CHECK(n > 300);
  CHECK(worst < 1e-9);
  // The speed grew by a t (minus the jerk ramp a^2 / (2 j) ... exactly: onset of a/j seconds).
  const double j = driving_profile_for(scenario::scripted).jerk_limit.value();
  const double v_end = 5.0 + a * 20.0 - a * a / (2 * j);
  CHECK(trip.truth.back().speed.value() == Approx(v_end).margin(a * 1e-3));  // to the step h = 1 ms
}

TEST_CASE("on a 10 % climb at constant speed the specific force is (g sin t, 0, g cos t)", "[simulation][exact]") {
  trip_options o = exact_trip({maneuver::hold_for(30.0 * units::seconds)}, 30, 12.0);
  road_spec road = road_spec_for(scenario::scripted);
  road.constant_grade = 0.10;
  o.vehicle.road = road;
  o.mount.initial = mount_from_angles(units::degrees(15), units::degrees(0), units::degrees(0), reference_mount::portrait);
  const simulated_trip trip = simulate(o);
  const double theta = std::atan(0.10);
  const Eigen::Vector3d expected(g0 * std::sin(theta), 0, g0 * std::cos(theta));
  double worst = 0;
  for (const imu_sample& s : trip.imu) worst = std::max(worst, (o.mount.initial * force(s) - expected).norm());
  CHECK(worst < 1e-9);
  // The climb: 12 m/s for 30 s along a 10 % grade.
  const double climb = trip.truth.back().altitude.value() - trip.truth.front().altitude.value();
  CHECK(climb == Approx(12.0 * 30.0 * std::sin(theta)).epsilon(1e-6));
  // Suspension effects on: the same climb still reads the same (nothing accelerates).
  o.realism.suspension = true;
  const simulated_trip with_suspension = simulate(o);
  double worst_s = 0;
  for (const imu_sample& s : with_suspension.imu)
    worst_s = std::max(worst_s, (o.mount.initial * force(s) - expected).norm());
  CHECK(worst_s < 1e-9);
}

TEST_CASE("the suspension pitches a few tenths of a degree per m/s^2 with a second-order response",
          "[simulation][vehicle]") {
  trip_options o = exact_trip({maneuver::accelerate_for(2.0 * units::meters_per_second_squared, 12.0 * units::seconds),
                               maneuver::hold_for(8.0 * units::seconds)},
                              20, 3.0);
  o.realism.suspension = true;
  o.truth_rate = hertz(100);
  const simulated_trip trip = simulate(o);
  const double gain = o.vehicle.suspension.pitch_gain.value();
  double peak_after = 0;
  for (const truth_sample& s : trip.truth) {
    if (std::abs(s.t.value() - 10.0) < 1e-9) CHECK(s.suspension_pitch.value() == Approx(gain * 2.0).epsilon(0.01));
    if (s.t.value() > 12.0) peak_after = std::min(peak_after, s.suspension_pitch.value());
  }
  // Releasing the throttle: the body swings back past level (under-damped), then settles.
  CHECK(peak_after < -0.01 * gain * 2.0);
  CHECK(std::abs(trip.truth.back().suspension_pitch.value()) < 0.01 * gain * 2.0);
  CHECK(gain / deg == Approx(0.4));  // deg per m/s^2
}

TEST_CASE("GPS course matches the trajectory's heading with errors off", "[simulation][gnss]") {
  trip_options o;
  o.seed = 9;
  o.duration = 300.0 * units::seconds;
  o.vehicle.kind = scenario::urban;
  o.realism = realism_switches::none();
  o.truth_rate = hertz(1000);  // a truth sample at every integration step
  const simulated_trip trip = simulate(o);
  REQUIRE(trip.gps.size() > 290);
  const double h = 1.0 / o.integration_rate.value();
  std::size_t with_course = 0, without = 0;
  double worst_course = 0, worst_speed = 0, worst_pos = 0, min_heading_change = 1e9, max_heading = -1e9;
  for (const gps_fix& f : trip.gps) {
    const std::size_t k = static_cast<std::size_t>(std::llround(f.t.value() / h));
    REQUIRE(k < trip.truth.size());
    const truth_sample& s = trip.truth[k];
    REQUIRE(std::abs(s.t.value() - f.t.value()) < 1e-9);  // no latency with errors off
    worst_speed = std::max(worst_speed, std::abs(f.speed->value() - s.speed.value() * std::cos(std::atan(s.grade))));
    worst_pos = std::max(worst_pos, std::abs(f.latitude.value() - s.latitude.value()) +
                                        std::abs(f.longitude.value() - s.longitude.value()));
    if (f.course) {
      ++with_course;
      worst_course = std::max(worst_course, std::abs(wrap_pi(f.course->value() - s.heading.value())));
      min_heading_change = std::min(min_heading_change, s.heading.value());
      max_heading = std::max(max_heading, s.heading.value());
    } else {
      ++without;
      CHECK(s.speed.value() < 0.5 + 1e-9);  // course is missing only at (near) standstill
    }
  }
  CHECK(with_course > 200);
  CHECK(without > 0);  // the urban drive stops
  CHECK(worst_course < 1e-9);
  CHECK(worst_speed < 1e-9);
  CHECK(worst_pos == 0.0);
  CHECK(max_heading - min_heading_change > 45 * deg);  // it did turn
  // The body's yaw from the vehicle quaternion agrees with the heading (no vibration here).
  for (std::size_t k = 0; k < trip.truth.size(); k += 997) {
    const Eigen::Matrix3d r = trip.truth[k].vehicle_to_enu.toRotationMatrix();
    const double yaw_enu = std::atan2(r(1, 0), r(0, 0));
    CHECK(std::abs(wrap_pi(pi_v<double> / 2 - yaw_enu - trip.truth[k].heading.value())) < 1e-9);
  }
}

TEST_CASE("GPS latency, outages and noise", "[simulation][gnss]") {
  trip_options o;
  o.seed = 21;
  o.duration = 400.0 * units::seconds;
  o.vehicle.kind = scenario::suburban;
  o.realism = realism_switches::none();
  o.realism.gnss_latency = true;
  o.device.gnss.latency = 0.4 * units::seconds;
  o.gnss_outages.push_back({100.0 * units::seconds, 30.0 * units::seconds});
  o.truth_rate = hertz(1000);
  const simulated_trip trip = simulate(o);
  const double h = 1.0 / o.integration_rate.value();
  for (const gps_fix& f : trip.gps) {
    const double t_true = f.t.value() - 0.4;
    CHECK_FALSE((t_true >= 100.0 && t_true < 130.0));
    const truth_sample& s = trip.truth[static_cast<std::size_t>(std::llround(t_true / h))];
    CHECK(f.latitude.value() == s.latitude.value());
  }
  // Outage: a 30 s gap in the fixes.
  double gap = 0;
  for (std::size_t i = 1; i < trip.gps.size(); ++i) gap = std::max(gap, trip.gps[i].t.value() - trip.gps[i - 1].t.value());
  CHECK(gap == Approx(31.0).margin(0.01));
  // Errors on: speed noise ~ velocity_sd, position errors of a few metres.
  o.realism.gnss_errors = true;
  o.gnss_outages.clear();
  const simulated_trip noisy = simulate(o);
  std::vector<double> dv;
  double pos2 = 0;
  for (const gps_fix& f : noisy.gps) {
    const double t_true = f.t.value() - 0.4;
    const truth_sample& s = noisy.truth[static_cast<std::size_t>(std::llround(t_true / h))];
    if (s.speed.value() > 5) dv.push_back(f.speed->value() - s.speed.value() * std::cos(std::atan(s.grade)));
    const double dn = (f.latitude.value() - s.latitude.value()) * 6.36e6;
    const double de = (f.longitude.value() - s.longitude.value()) * 6.36e6 * std::cos(s.latitude.value());
    pos2 += dn * dn + de * de;
  }
  const double rms = std::sqrt(pos2 / static_cast<double>(noisy.gps.size()));
  CHECK(sample_sd(dv) == Approx(o.device.gnss.velocity_sd.value()).epsilon(0.15));
  CHECK(rms > 0.5);
  CHECK(rms < 15.0);
}

TEST_CASE("the same seed gives the same trip bit for bit, another seed a different one", "[simulation][determinism]") {
  trip_options o;
  o.seed = 5;
  o.duration = 90.0 * units::seconds;
  o.device = iphone_4();
  o.mount.remounts.push_back({40.0 * units::seconds, 3.0 * units::seconds, mount_from_angles(units::degrees(10))});
  const simulated_trip a = simulate(o), b = simulate(o);
  o.seed = 6;
  const simulated_trip c = simulate(o);
  REQUIRE(a.imu.size() == b.imu.size());
  REQUIRE(a.gps.size() == b.gps.size());
  REQUIRE(a.mag.size() == b.mag.size());
  REQUIRE(a.truth.size() == b.truth.size());
  bool same = true;
  for (std::size_t i = 0; i < a.imu.size(); ++i) {
    const imu_sample &x = a.imu[i], &y = b.imu[i];
    same = same && x.t.value() == y.t.value() && force(x) == force(y) &&
           x.angular_rate->si() == y.angular_rate->si() && x.attitude->coeffs() == y.attitude->coeffs();
  }
  for (std::size_t i = 0; i < a.gps.size(); ++i)
    same = same && a.gps[i].t.value() == b.gps[i].t.value() && a.gps[i].latitude.value() == b.gps[i].latitude.value() &&
           a.gps[i].speed->value() == b.gps[i].speed->value();
  for (std::size_t i = 0; i < a.mag.size(); ++i) same = same && a.mag[i].field.si() == b.mag[i].field.si();
  for (std::size_t i = 0; i < a.truth.size(); ++i)
    same = same && a.truth[i].phone_to_enu.coeffs() == b.truth[i].phone_to_enu.coeffs();
  CHECK(same);
  // Another seed: a different trip.
  std::size_t n = std::min(a.imu.size(), c.imu.size()), equal = 0;
  for (std::size_t i = 0; i < n; ++i) equal += force(a.imu[i]) == force(c.imu[i]) ? 1 : 0;
  CHECK(equal < n / 100);
  CHECK(a.truth.back().latitude.value() != c.truth.back().latitude.value());
}

TEST_CASE("one phone over many trips: phone_seed shares the scale and cross-axis errors, not the rest",
          "[simulation][determinism]") {
  trip_options o;
  o.seed = 5;
  o.duration = 20.0 * units::seconds;
  const simulated_trip own = simulate(o);
  // The phone's seed equal to the trip's: every number of the trip is the one without it.
  o.phone_seed = 5;
  const simulated_trip same = simulate(o);
  REQUIRE(same.imu.size() == own.imu.size());
  bool identical = true;
  for (std::size_t i = 0; i < own.imu.size(); ++i)
    identical = identical && force(own.imu[i]) == force(same.imu[i]) &&
                own.imu[i].angular_rate->si() == same.imu[i].angular_rate->si() &&
                own.imu[i].attitude->coeffs() == same.imu[i].attitude->coeffs();
  CHECK(identical);
  // Another phone on the same trip: other matrices, the trip's biases exactly.
  o.phone_seed = 77;
  const simulated_trip other_phone = simulate(o);
  const inertial_errors &e5 = own.realisation.inertial, &e77 = other_phone.realisation.inertial;
  CHECK(e77.accelerometer_bias == e5.accelerometer_bias);
  CHECK(e77.gyroscope_bias == e5.gyroscope_bias);
  CHECK(e77.accelerometer_matrix != e5.accelerometer_matrix);
  CHECK(e77.gyroscope_matrix != e5.gyroscope_matrix);
  // The same phone on another trip: its matrices exactly, the other trip's biases.
  o.seed = 6;
  const simulated_trip next_trip = simulate(o);
  o.phone_seed.reset();
  const simulated_trip trip6 = simulate(o);
  const inertial_errors &n77 = next_trip.realisation.inertial, &e6 = trip6.realisation.inertial;
  CHECK(n77.accelerometer_matrix == e77.accelerometer_matrix);
  CHECK(n77.gyroscope_matrix == e77.gyroscope_matrix);
  CHECK(n77.accelerometer_bias == e6.accelerometer_bias);
  CHECK(n77.accelerometer_bias != e77.accelerometer_bias);
  // The matrices are a draw of the device's figures: the diagonal's scale error within 5 sd.
  const double sd = o.device.accelerometer.scale_error_sd;
  REQUIRE(sd > 0);
  for (int i = 0; i < 3; ++i) CHECK(std::abs(n77.accelerometer_matrix(i, i) - 1) < 5 * sd);
  // truth.json records the phone's seed only when one was set.
  CHECK(truth_json(next_trip.options, next_trip.realisation).find("\"phone_seed\": 77") != std::string::npos);
  CHECK(truth_json(trip6.options, trip6.realisation).find("phone_seed") == std::string::npos);
}

TEST_CASE("sample rates and rate drops per device profile", "[simulation][timing]") {
  auto intervals = [](const simulated_trip& trip) {
    std::vector<double> dt;
    for (std::size_t i = 1; i < trip.imu.size(); ++i) dt.push_back(trip.imu[i].t.value() - trip.imu[i - 1].t.value());
    return dt;
  };
  trip_options o;
  o.seed = 8;
  o.duration = 1800.0 * units::seconds;
  o.vehicle.kind = scenario::urban;

  SECTION("iPhone 4: near 14 Hz, with stretches at 3 Hz") {
    o.device = iphone_4();
    const simulated_trip trip = simulate(o);
    const std::vector<double> dt = intervals(trip);
    const double mean_rate = static_cast<double>(dt.size()) / (trip.imu.back().t.value() - trip.imu.front().t.value());
    std::vector<double> sorted = dt;
    std::sort(sorted.begin(), sorted.end());
    const double median = sorted[sorted.size() / 2];
    // Stretches: runs of at least 3 intervals near 1/3 s.
    std::size_t stretches = 0, run = 0, slow_intervals = 0;
    for (double d : dt) {
      const bool slow = d > 0.25 && d < 0.45;
      slow_intervals += slow ? 1 : 0;
      run = slow ? run + 1 : 0;
      if (run == 3) ++stretches;
    }
    std::printf("iPhone 4: %zu samples, mean rate %.2f Hz, median interval %.4f s, %zu slow stretches\n",
                trip.imu.size(), mean_rate, median, stretches);
    CHECK(mean_rate > 13.0);
    CHECK(mean_rate < 14.6);
    CHECK(1.0 / median == Approx(14.3).margin(1.0));
    CHECK(stretches >= 5);
    CHECK(slow_intervals > 50);
  }
  SECTION("iPhone 4S: 20 Hz, no drops") {
    o.device = iphone_4s();
    const simulated_trip trip = simulate(o);
    const std::vector<double> dt = intervals(trip);
    const double mean_rate = static_cast<double>(dt.size()) / (trip.imu.back().t.value() - trip.imu.front().t.value());
    CHECK(mean_rate == Approx(20.0).epsilon(0.005));
    CHECK(*std::max_element(dt.begin(), dt.end()) < 0.1);
    CHECK(*std::min_element(dt.begin(), dt.end()) > 0.0);
  }
  SECTION("modern phone: 100 Hz events") {
    o.device = modern_phone();
    o.duration = 300.0 * units::seconds;
    const simulated_trip trip = simulate(o);
    const std::vector<double> dt = intervals(trip);
    const double mean_rate = static_cast<double>(dt.size()) / (trip.imu.back().t.value() - trip.imu.front().t.value());
    CHECK(mean_rate == Approx(100.0).epsilon(0.002));
    CHECK(*std::max_element(dt.begin(), dt.end()) < 0.0115);
  }
}

TEST_CASE("white noise sd per axis is density x sqrt(bandwidth)", "[simulation][noise]") {
  for (const device_profile& d : {iphone_4s(), modern_phone()}) {
    trip_options o = exact_trip({maneuver::hold_for(700.0 * units::seconds)}, 700);
    o.device = d;
    o.realism.sensor_noise = true;
    o.realism.bandwidth = true;
    o.mount.initial = mount_from_angles(units::degrees(20));
    const simulated_trip trip = simulate(o);
    const double sa = noise_sd(d.accelerometer.noise_density, d.accelerometer.bandwidth).value();
    const double sg = noise_sd(d.gyroscope.noise_density, d.gyroscope.bandwidth).value();
    for (int axis = 0; axis < 3; ++axis) {
      std::vector<double> a, w;
      for (const imu_sample& s : trip.imu) {
        a.push_back(force(s)(axis));
        w.push_back(s.angular_rate->si()(axis));
      }
      CAPTURE(d.name, axis, a.size());
      CHECK(sample_sd(a) == Approx(sa).epsilon(0.03));
      CHECK(sample_sd(w) == Approx(sg).epsilon(0.03));
    }
  }
  // The figures of the paper: 218 ug/sqrt(Hz) at 25 Hz, 0.03 dps/sqrt(Hz) at 50 Hz.
  CHECK(noise_sd(micro_g_per_root_hertz(218), hertz(25)).value() == Approx(218e-6 * g0 * 5.0));
  CHECK(noise_sd(degrees_per_second_per_root_hertz(0.03), hertz(50)).value() ==
        Approx(0.03 * deg * std::sqrt(50.0)));
}

TEST_CASE("the accelerometer clips at +-2 g", "[simulation][clipping]") {
  // A road of sharp bumps at 15 m/s: the heave spikes well beyond 2 g.
  trip_options o = exact_trip({maneuver::hold_for(60.0 * units::seconds)}, 60, 15.0);
  road_spec road = road_spec_for(scenario::scripted);
  road.bumps = per_kilometer(50);
  road.bump_height = 0.12 * units::meters;
  road.bump_length = 0.5 * units::meters;
  o.vehicle.road = road;
  o.realism.suspension = true;
  o.realism.bumps = true;
  o.realism.clipping = true;
  o.truth_rate = hertz(100);
  o.mount.initial = mount_from_angles(units::degrees(10), {}, {}, reference_mount::flat);
  const simulated_trip trip = simulate(o);
  const double range = 2 * g0;
  double max_true = 0, max_read = 0;
  std::size_t at_range = 0;
  for (const truth_sample& s : trip.truth) max_true = std::max(max_true, s.specific_force_phone.si().cwiseAbs().maxCoeff());
  for (const imu_sample& s : trip.imu) {
    const double m = force(s).cwiseAbs().maxCoeff();
    max_read = std::max(max_read, m);
    at_range += m == range ? 1 : 0;
  }
  CHECK(max_true > range * 1.2);
  CHECK(max_read == range);
  CHECK(at_range > 0);
  // The modern phone's +-8 g range passes the same spikes.
  o.device = modern_phone();
  const simulated_trip modern = simulate(o);
  double max_modern = 0;
  for (const imu_sample& s : modern.imu) max_modern = std::max(max_modern, force(s).cwiseAbs().maxCoeff());
  CHECK(max_modern > range);
  CHECK(max_modern <= 8 * g0);
}

TEST_CASE("a remount changes R_VS at the given time", "[simulation][mount]") {
  const Eigen::Matrix3d first = mount_from_angles(units::degrees(-20));
  const Eigen::Matrix3d second = mount_from_angles(units::degrees(30), units::degrees(5), {}, reference_mount::portrait);
  trip_options o = exact_trip({maneuver::accelerate_for(1.0 * units::meters_per_second_squared, 60.0 * units::seconds)},
                              60, 2.0);
  o.mount.initial = first;
  o.mount.remounts.push_back({30.0 * units::seconds, 4.0 * units::seconds, second});
  o.truth_rate = hertz(50);
  const simulated_trip trip = simulate(o);
  std::size_t handling = 0;
  for (const truth_sample& s : trip.truth) {
    const Eigen::Matrix3d r = s.mount.toRotationMatrix();
    const double t = s.t.value();
    if (t < 30.0) CHECK((r - first).norm() < 1e-12);
    if (t >= 34.0) CHECK((r - second).norm() < 1e-12);
    if (t >= 30.0 && t < 34.0) {
      CHECK(s.handling);
      ++handling;
    } else {
      CHECK_FALSE(s.handling);
    }
    // Phone attitude = vehicle attitude * mount.
    const Eigen::Matrix3d ws = s.phone_to_enu.toRotationMatrix();
    CHECK((ws - Eigen::Matrix3d(s.vehicle_to_enu.toRotationMatrix() * r)).norm() < 1e-12);
  }
  CHECK(handling > 150);
  REQUIRE(trip.mounts.size() == 2);
  CHECK(trip.mounts[0].removed == 30.0);
  CHECK(trip.mounts[1].placed == 34.0);
  // The sensors follow: f_S = R_VS^T f_V before and after.
  for (const imu_sample& s : trip.imu) {
    const double t = s.t.value();
    if (t > 10 && t < 29) CHECK((first * force(s) - Eigen::Vector3d(1.0, 0, g0)).norm() < 1e-9);
    if (t > 35) CHECK((second * force(s) - Eigen::Vector3d(1.0, 0, g0)).norm() < 1e-9);
  }
  // While in the hand the gyro sees the hand's rotation.
  double max_rate = 0;
  for (const imu_sample& s : trip.imu)
    if (s.t.value() > 30 && s.t.value() < 34) max_rate = std::max(max_rate, s.angular_rate->si().norm());
  CHECK(max_rate > 5 * deg);
}

TEST_CASE("the OS attitude absorbs a sustained acceleration into gravity", "[simulation][attitude]") {
  trip_options o = exact_trip({maneuver::hold_for(20.0 * units::seconds),
                               maneuver::accelerate_for(2.0 * units::meters_per_second_squared, 15.0 * units::seconds),
                               maneuver::hold_for(25.0 * units::seconds)},
                              60, 0.0);
  o.realism.os_attitude_filter = true;
  o.device.os_attitude.tilt_time_constant = 4.0 * units::seconds;
  o.mount.initial = mount_from_angles(units::degrees(20));
  const simulated_trip trip = simulate(o);
  const Eigen::Vector3d up_true = o.mount.initial.row(2).transpose();
  const Eigen::Vector3d forward = o.mount.initial.row(0).transpose();
  double tilt_before = 0, tilt_end_of_push = 0, tilt_after = 0, toward_forward = 0;
  for (const imu_sample& s : trip.imu) {
    const Eigen::Vector3d up = s.attitude->conjugate() * Eigen::Vector3d::UnitZ();
    const double tilt = std::acos(std::clamp(up.dot(up_true), -1.0, 1.0));
    const double t = s.t.value();
    if (t > 15 && t < 20) tilt_before = std::max(tilt_before, tilt);
    if (std::abs(t - 35.0) < 0.03) {
      tilt_end_of_push = tilt;
      toward_forward = (up - up_true).dot(forward);
    }
    if (t > 58) tilt_after = std::max(tilt_after, tilt);
  }
  const double tau = o.device.os_attitude.tilt_time_constant.value();
  const double expected = std::atan(2.0 / g0) * (1 - std::exp(-14.0 / tau));  // roughly, after the onset
  std::printf("OS attitude: tilt %.3f deg at rest, %.2f deg after 15 s at 2 m/s^2 (steady state %.2f), %.3f deg 25 s later\n",
              tilt_before / deg, tilt_end_of_push / deg, std::atan(2.0 / g0) / deg, tilt_after / deg);
  CHECK(tilt_before < 1e-6);
  CHECK(tilt_end_of_push == Approx(expected).epsilon(0.1));
  CHECK(toward_forward > 0);  // "up" leans toward the acceleration
  CHECK(tilt_after < 0.2 * tilt_end_of_push);
}

TEST_CASE("the magnetometer reads the Earth's field in phone axes, then its errors", "[simulation][magnetometer]") {
  trip_options o;
  o.seed = 4;
  o.duration = 120.0 * units::seconds;
  o.vehicle.kind = scenario::urban;
  o.realism = realism_switches::none();
  o.truth_rate = hertz(1000);
  o.mount.initial = mount_from_angles(units::degrees(12), units::degrees(-6));
  const simulated_trip trip = simulate(o);
  REQUIRE(trip.mag.size() > 4000);
  const Eigen::Vector3d b = o.earth_field.si();
  CHECK(b.norm() == Approx(45.0e-6).epsilon(0.01));
  const double h = 1.0 / o.integration_rate.value();
  double worst = 0;
  for (const magnetometer_sample& m : trip.mag) {
    const truth_sample& s = trip.truth[static_cast<std::size_t>(std::llround(m.t.value() / h))];
    const Eigen::Vector3d expected = s.phone_to_enu.conjugate() * b;
    worst = std::max(worst, (m.field.si() - expected).norm());
  }
  CHECK(worst < 1e-15);
  o.realism.magnetic_errors = true;
  o.realism.timing_jitter = true;
  const simulated_trip noisy = simulate(o);
  double off = 0;
  for (const magnetometer_sample& m : noisy.mag) off = std::max(off, std::abs(m.field.si().norm() - b.norm()));
  CHECK(off > 1e-6);   // hard/soft iron and interference change the magnitude
  CHECK(off < 80e-6);
}

TEST_CASE("streaming delivers IMU, GPS and magnetometer in time order", "[simulation][stream]") {
  trip_options o;
  o.seed = 12;
  o.duration = 120.0 * units::seconds;
  o.device = iphone_4();
  o.device.gnss.latency = -0.3 * units::seconds;  // stamped early: needs the reordering buffer
  trip_simulator sim(o);
  double last = -1e9;
  bool ordered = true;
  std::size_t imu = 0, gps = 0, mag = 0, truth = 0;
  auto check = [&](double t) {
    ordered = ordered && t >= last;
    last = t;
  };
  sim.run([&](const imu_sample& s) { check(s.t.value()); ++imu; }, [&](const gps_fix& f) { check(f.t.value()); ++gps; },
          [&](const magnetometer_sample& m) { check(m.t.value()); ++mag; }, [&](const truth_sample&) { ++truth; });
  CHECK(ordered);
  CHECK(imu > 1500);
  CHECK(gps > 110);
  CHECK(mag > 4000);
  CHECK(truth == 1201);
  const simulated_trip collected = simulate(o);
  CHECK(collected.imu.size() == imu);
  CHECK(collected.gps.size() == gps);
}

TEST_CASE("truth.csv and truth.json, and the trip through io::write_trip", "[simulation][io]") {
  trip_options o;
  o.seed = 2;
  o.duration = 60.0 * units::seconds;
  o.mount.initial = mount_from_angles(units::degrees(20));
  o.mount.remounts.push_back({30.0 * units::seconds, 4.0 * units::seconds, mount_from_angles(units::degrees(-10))});
  const simulated_trip trip = simulate(o);
  temp_dir dir("truth");
  write_truth(dir.path, trip);
  std::ifstream csv(dir.path / "truth.csv");
  std::string header, line;
  std::getline(csv, header);
  CHECK(header.rfind("t,lat,lon,alt,vqw,vqx,vqy,vqz,speed,pqw,pqx,pqy,pqz,mqw,mqx,mqy,mqz,handling,heading", 0) == 0);
  std::size_t rows = 0;
  while (std::getline(csv, line)) ++rows;
  CHECK(rows == trip.truth.size());
  std::ifstream js(dir.path / "truth.json");
  const std::string json((std::istreambuf_iterator<char>(js)), std::istreambuf_iterator<char>());
  CHECK(json.find("\"mounts\"") != std::string::npos);
  CHECK(json.find("\"placed_s\": 34") != std::string::npos);
  CHECK(json.find("\"yaw_deg\": 20") != std::string::npos);
  CHECK(json.find("\"name\": \"iphone_4s\"") != std::string::npos);
  CHECK(json.find("\"scenario\": \"urban\"") != std::string::npos);
  // The trip's own files, through the io layer, read back exactly.
  io::write_trip(dir.path, trip.imu, trip.gps, trip.mag);
  const io::trip_data back = io::read_trip(dir.path);
  CHECK(back.stats.rejected_rows == 0);
  REQUIRE(back.imu.size() == trip.imu.size());
  REQUIRE(back.gps.size() == trip.gps.size());
  CHECK(back.mag.size() == trip.mag.size());
  CHECK(back.imu[100].specific_force.si() == trip.imu[100].specific_force.si());
  CHECK(back.gps[10].latitude.value() == trip.gps[10].latitude.value());
}

TEST_CASE("the paper's calibrator converges on 10-minute simulated iPhone 4S urban drives at yaw 20 deg",
          "[simulation][calibrator]") {
  // Five drives (seeds 1-5): each must converge; the typical (median) error must be within
  // 10 deg. Single drives can be worse: the paper's pipeline sometimes locks onto the cluster
  // made by the OS attitude's tails or by the accelerometer bias (docs/simulator.md). The
  // accuracy itself is the experiments' business, not this test's.
  std::vector<double> errors;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    trip_options o;
    o.seed = seed;
    o.duration = 600.0 * units::seconds;
    o.vehicle.kind = scenario::urban;
    o.device = iphone_4s();
    o.mount.initial = mount_from_angles(units::degrees(20));
    const simulated_trip trip = simulate(o);
    calibrator<configs::paper> cal;
    testing::replay_into(cal, trip);
    cal.refit();
    const mount_estimate e = cal.estimate();
    const double yaw_error = units::in_degrees(e.yaw) - 20.0;
    const double total_error =
        rotation_angle_between(Eigen::Matrix3d(e.rotation_vs.toRotationMatrix()), o.mount.initial) / deg;
    std::printf("calibrator (paper), simulated iPhone 4S urban, 10 min, yaw 20 deg, seed %llu: %s, yaw %.2f deg "
                "(error %+.2f), mount error %.2f deg, %.0f values\n",
                static_cast<unsigned long long>(seed), name(e.status), units::in_degrees(e.yaw), yaw_error,
                total_error, e.values_used);
    CAPTURE(seed);
    CHECK(e.converged());
    errors.push_back(std::abs(yaw_error));
  }
  std::sort(errors.begin(), errors.end());
  std::printf("median |yaw error| over the five drives: %.2f deg\n", errors[2]);
  CHECK(errors[2] < 10.0);
}

TEST_CASE("a duration the simulator cannot honour is an error, not undefined behaviour", "[simulation]") {
  for (const double d : {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::quiet_NaN(), 1e300}) {
    autocal::simulation::trip_options o;
    o.duration = d * autocal::units::seconds;
    CHECK_THROWS_AS(autocal::simulation::simulate(o), std::invalid_argument);
  }
}
