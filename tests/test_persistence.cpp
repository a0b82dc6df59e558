// Persistence (issue #5): the saved-calibration record and its JSON file (exact round trip,
// positioned errors for every kind of bad file), and the calibrator resumed from it on
// simulated drives: the same mount (reported converged from the first samples, accepted,
// combined by inverse variance), a phone tilted differently (rejected by the up check within
// seconds), a phone turned about the vertical (rejected once the live estimate disagrees, the
// final estimate the new mount's), a remount during the drive (rejected by the estimator's
// remount), for every shipped configuration; and one-minute drives chained until converged
// (resume_parameters::chain).
#include "catch.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <typeinfo>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "autocal/autocal.hpp"
#include "autocal/simulation/noiseless_drive.hpp"
#include "autocal/simulation/simulator.hpp"
#include "drive_replay.hpp"
#include "temp_dir.hpp"

using namespace autocal;

namespace {

constexpr double deg = pi_v<double> / 180;

/// One drive's weight in a combination, as docs/persistence.md states it: sigma floored at
/// min_sigma, the repeated part r taken out, s^2 = max(sigma^2 - r^2, min_sigma^2), w = 1/s^2.
double combination_weight(const resume_parameters& p, double sigma) {
  const double m = p.min_sigma.value(), r = p.repeated_sigma.value(), f = std::max(sigma, m);
  return 1 / std::max(f * f - r * r, m * m);
}
/// The combined sigma of two drives: ((w_a + w_b)^-1 + r^2)^(1/2).
double combination_sigma(const resume_parameters& p, double a, double b) {
  const double r = p.repeated_sigma.value();
  return std::sqrt(1 / (combination_weight(p, a) + combination_weight(p, b)) + r * r);
}

/// Feeds a drive in time order, calling `each(cal, t)` after every IMU sample.
template <class Config, class Each>
void feed(calibrator<Config>& cal, const std::vector<imu_sample>& imu, const std::vector<gps_fix>& gps, Each&& each) {
  testing::replay(
      imu, gps,
      [&](const imu_sample& s) {
        cal.push(s);
        each(cal, s.t.value());
      },
      [&](const gps_fix& f) { cal.push(f); });
  cal.refit();
}
template <class Config>
void feed(calibrator<Config>& cal, const std::vector<imu_sample>& imu, const std::vector<gps_fix>& gps) {
  feed(cal, imu, gps, [](const calibrator<Config>&, double) {});
}

/// Yaw of an estimate relative to the true mount about the true vehicle's vertical, degrees.
double yaw_error_deg(const mount_estimate& e, const Eigen::Matrix3d& truth) {
  const Eigen::Vector3d f = truth * e.forward_axis_phone;
  return std::atan2(f.y(), f.x()) / deg;
}

/// A record with awkward values in every field.
saved_calibration awkward_record() {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n(0, 1);
  saved_calibration s;
  s.configuration = "accurate \"v2\" \\ caf\xC3\xA9 \xF0\x9F\x9A\x97\n";
  s.status = calibration_status::converged;
  s.rotation_vs = Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized();
  s.reference = reference_mount::portrait_inverted;
  s.yaw_sigma = units::radians_of(0.1 * deg / 3.0);
  s.up_phone = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
  s.saved_at_trip_time = (1.0 / 3.0 + 612.0) * units::seconds;
  s.saved_at_unix_time = 1719830000.123456789 * units::seconds;
  s.drives = 3;
  s.events = 41;
  return s;
}

void check_equal(const saved_calibration& a, const saved_calibration& b) {
  CHECK(a.version == b.version);
  CHECK(a.configuration == b.configuration);
  CHECK(a.status == b.status);
  CHECK(a.rotation_vs.coeffs() == b.rotation_vs.coeffs());  // bit for bit
  CHECK(a.reference == b.reference);
  REQUIRE(a.yaw_sigma.has_value() == b.yaw_sigma.has_value());
  if (a.yaw_sigma) CHECK(a.yaw_sigma->value() == b.yaw_sigma->value());
  CHECK(a.up_phone == b.up_phone);
  REQUIRE(a.saved_at_trip_time.has_value() == b.saved_at_trip_time.has_value());
  if (a.saved_at_trip_time) CHECK(a.saved_at_trip_time->value() == b.saved_at_trip_time->value());
  REQUIRE(a.saved_at_unix_time.has_value() == b.saved_at_unix_time.has_value());
  if (a.saved_at_unix_time) CHECK(a.saved_at_unix_time->value() == b.saved_at_unix_time->value());
  CHECK(a.drives == b.drives);
  CHECK(a.events == b.events);
}

/// 1-based line and column of the first occurrence of `token` in `text` (the oracle for the
/// parser's positions: a plain search, not the parser).
std::pair<std::size_t, std::size_t> position_of(const std::string& text, const std::string& token) {
  const std::size_t at = text.find(token);
  REQUIRE(at != std::string::npos);
  std::size_t line = 1, start = 0;
  for (std::size_t i = 0; i < at; ++i)
    if (text[i] == '\n') {
      ++line;
      start = i + 1;
    }
  return {line, at - start + 1};
}

/// Replaces the first `from` by `to`.
std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  REQUIRE(at != std::string::npos);
  return text.replace(at, from.size(), to);
}

/// The io_error a text gives (fails the test if it parses).
io::io_error error_of(const std::string& text) {
  try {
    (void)persistence::parse_saved_calibration(text, "state.json");
  } catch (const io::io_error& e) {
    return e;
  }
  FAIL("parsed without error:\n" << text);
  return io::io_error("", 0, 0, "");
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// The record and its file.

TEST_CASE("saved calibration: the JSON round trip is exact", "[persistence][json]") {
  saved_calibration s = awkward_record();
  const std::string text = persistence::to_json(s);
  CAPTURE(text);
  check_equal(persistence::parse_saved_calibration(text, "mem"), s);
  // Written again from what was read: the same text.
  CHECK(persistence::to_json(persistence::parse_saved_calibration(text, "mem")) == text);

  SECTION("optional members absent: warming_up without sigma, no times") {
    s.status = calibration_status::warming_up;
    s.yaw_sigma.reset();
    s.saved_at_trip_time.reset();
    s.saved_at_unix_time.reset();
    s.configuration.clear();
    check_equal(persistence::parse_saved_calibration(persistence::to_json(s), "mem"), s);
  }
  SECTION("through a file, replacing the previous one") {
    temp_dir dir("persistence_roundtrip");
    const std::string path = (dir.path / "mount.json").string();
    persistence::write_saved_calibration(path, awkward_record());
    s.drives = 4;
    persistence::write_saved_calibration(path, s);
    check_equal(persistence::read_saved_calibration(path), s);
    CHECK_FALSE(std::filesystem::exists(path + ".tmp"));
  }
  SECTION("every reference mount and many random rotations") {
    std::mt19937_64 rng(11);
    std::normal_distribution<double> n(0, 1);
    for (int i = 0; i < 200; ++i) {
      s.rotation_vs = Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized();
      s.reference = all_reference_mounts[static_cast<std::size_t>(i) % all_reference_mounts.size()];
      s.yaw_sigma = units::radians_of(std::abs(n(rng)) * 1e-3);
      s.up_phone = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
      s.saved_at_unix_time = (1.7e9 + n(rng)) * units::seconds;
      const saved_calibration back = persistence::parse_saved_calibration(persistence::to_json(s), "mem");
      CHECK(back.rotation_vs.coeffs() == s.rotation_vs.coeffs());
      CHECK(back.up_phone == s.up_phone);
      CHECK(back.yaw_sigma->value() == s.yaw_sigma->value());
      CHECK(back.reference == s.reference);
      CHECK(back.saved_at_unix_time->value() == s.saved_at_unix_time->value());
    }
  }
  SECTION("unknown members are ignored, a byte order mark is skipped") {
    const std::string extended =
        replaced(text, "\"drives\"", "\"from_the_future\": {\"a\": [1, 2.5e3, null, true]},\n  \"drives\"");
    check_equal(persistence::parse_saved_calibration(extended, "mem"), s);
    check_equal(persistence::parse_saved_calibration("\xEF\xBB\xBF" + text, "mem"), s);
  }
  SECTION("a record that could not be read back is not written") {
    temp_dir dir("persistence_invalid");
    s.rotation_vs = Eigen::Quaterniond(1, 1, 0, 0);
    CHECK_THROWS_AS(persistence::write_saved_calibration((dir.path / "x.json").string(), s), std::invalid_argument);
    CHECK_FALSE(std::filesystem::exists(dir.path / "x.json"));
  }
}

TEST_CASE("saved calibration: bad files give errors naming file, line and column", "[persistence][json]") {
  const std::string good = persistence::to_json(awkward_record());
  struct bad_case {
    const char* label;
    std::string text;
    std::string token;  // the error points into its first occurrence in the bad text ...
    std::size_t skip;   // ... this many bytes in
    const char* message;
  };
  std::vector<bad_case> cases;
  auto add = [&](const char* label, const std::string& from, const std::string& to, const std::string& token,
                 std::size_t skip, const char* message) {
    cases.push_back({label, replaced(good, from, to), token, skip, message});
  };
  const std::string sigma = "\"sigma_yaw_rad\": ";
  add("NaN", sigma, sigma + "NaN, \"x\": ", sigma + "NaN", sigma.size(), "not a JSON number");
  add("negative infinity", "\"drives\": 3", "\"drives\": -Infinity", "-Infinity", 0, "not a JSON number");
  add("out of range", "\"events\": 41", "\"events\": 1e999", "1e999", 0, "out of the range");
  add("wrong version", "\"version\": 1", "\"version\": 2", "\"version\": 2", 11, "unsupported version 2");
  add("version zero", "\"version\": 1", "\"version\": 0", "\"version\": 0", 11, "unsupported version 0");
  add("version not an integer", "\"version\": 1", "\"version\": 1.0", "\"version\": 1.0", 11, "expected an integer");
  add("non-unit quaternion", "\"quaternion_vs\": [", "\"quaternion_vs\": [0.5, 0.5, 0.5, 0.6], \"old\": [", "[0.5", 0,
      "not a unit quaternion");
  add("quaternion of 3", "\"quaternion_vs\": [", "\"quaternion_vs\": [1, 0, 0], \"old\": [", "[1, 0, 0]", 0,
      "array of 4 numbers");
  add("up not unit", "\"up_phone\": [", "\"up_phone\": [0, 0, 2], \"old\": [", "[0, 0, 2]", 0, "not a unit vector");
  add("null sigma while converged", sigma, sigma + "null, \"old\": ", sigma + "null", sigma.size(),
      "needs its yaw sigma");
  add("negative sigma", sigma, sigma + "-0.5, \"old\": ", sigma + "-0.5", sigma.size(), "negative");
  add("wrong type", "\"drives\": 3", "\"drives\": \"three\"", "\"three\"", 0, "non-negative integer");
  add("no drive", "\"drives\": 3", "\"drives\": 0", "\"drives\": 0", 10, "at least 1");
  add("unknown status", "\"converged\"", "\"great\"", "\"great\"", 0, "status");
  add("unknown reference mount", "\"portrait_inverted\"", "\"sideways\"", "\"sideways\"", 0, "one of landscape");
  add("missing member", "\"events\": 41,", "", "{", 0, "missing member \"events\"");
  add("duplicate key", "\"events\": 41,", "\"events\": 41, \"events\": 42,", "\"events\": 42", 0, "duplicate key");
  add("missing comma", "\"events\": 41,", "\"events\": 41", "\"readable\"", 0, "expected ',' or '}'");
  add("trailing comma", "\"sigma_yaw_deg\": ", "\"x\": 1, }, \"y\": ", "}, \"y\"", 0, "trailing comma");
  add("comment", "\"events\": 41,", "\"events\": 41, // count\n", "// count", 0, "unexpected '/'");
  add("single quotes", "\"events\"", "'events'", "'events'", 0, "expected a key");
  add("readable yaw edited", "\"yaw_deg\": ", "\"yaw_deg\": 12.5, \"old\": ", "\"yaw_deg\": 12.5", 11,
      "disagrees with quaternion_vs");
  add("raw control character", "accurate", "acc\x01urate", "\x01", 0, "control character");
  add("invalid UTF-8", "accurate", "acc\xC3(urate", "\xC3(", 0, "invalid UTF-8");
  add("bad escape", "accurate", "acc\\qurate", "\\q", 0, "unknown escape");
  add("lone surrogate", "accurate", "acc\\udc00urate", "\\udc00", 0, "lone low surrogate");
  add("leading zero", "\"events\": 41", "\"events\": 041", "\"events\": 041", 11, "leading zero");
  add("wrong format", "\"autocal-saved-calibration\"", "\"something-else\"", "\"something-else\"", 0,
      "not an autocal saved calibration");
  cases.push_back({"content after the object", good + "{}\n", "{}\n", 0, "after the JSON value"});
  cases.push_back({"another autocal file (the calibrate --json report)",
                   "{\"mount\": {\"converged\": true}, \"trip\": {}, \"warnings\": []}", "{", 0,
                   "not an autocal saved calibration"});
  cases.push_back({"not an object", "[1, 2, 3]\n", "[", 0, "JSON object"});
  for (const bad_case& c : cases) {
    CAPTURE(c.label, c.text);
    const io::io_error e = error_of(c.text);
    CAPTURE(e.what());
    std::pair<std::size_t, std::size_t> at = position_of(c.text, c.token);
    at.second += c.skip;
    CHECK(e.file() == "state.json");
    CHECK(e.line() == at.first);
    CHECK(e.column() == at.second);
    CHECK(e.message().find(c.message) != std::string::npos);
    CHECK(std::string(e.what()).rfind("state.json:" + std::to_string(at.first) + ":" + std::to_string(at.second) + ": ", 0) == 0);
  }

  SECTION("truncated anywhere: a positioned error, never a crash") {
    std::size_t checked = 0;
    for (std::size_t n = 0; n + 1 < good.size(); n += 3) {
      const std::string cut = good.substr(0, n);
      CAPTURE(n, cut);
      const io::io_error e = error_of(cut);
      CAPTURE(e.what());
      // The end of the text, as a line and column.
      const std::size_t last_newline = cut.rfind('\n');
      const std::size_t end_line = static_cast<std::size_t>(std::count(cut.begin(), cut.end(), '\n')) + 1;
      const std::size_t end_column = cut.size() - (last_newline == std::string::npos ? 0 : last_newline + 1) + 1;
      CHECK(e.line() >= 1);
      CHECK((e.line() < end_line || (e.line() == end_line && e.column() <= end_column)));
      if (e.message().find("end of file") != std::string::npos && e.message().find("unterminated") == std::string::npos) {
        CHECK(e.line() == end_line);
        CHECK(e.column() == end_column);
      }
      ++checked;
    }
    CHECK(checked > 100);
  }
  SECTION("empty, binary junk, deep nesting") {
    const io::io_error empty = error_of("");
    CHECK(empty.line() == 1);
    CHECK(empty.column() == 1);
    std::string junk;
    for (int i = 0; i < 5000; ++i) junk += static_cast<char>((i * 7919) % 256);
    CHECK(error_of(junk).line() >= 1);
    const io::io_error deep = error_of(std::string(100000, '['));
    CHECK(deep.message().find("nesting deeper") != std::string::npos);
  }
  SECTION("a missing file names it") {
    try {
      (void)persistence::read_saved_calibration("/nonexistent/mount.json");
      FAIL("no error");
    } catch (const io::io_error& e) {
      CHECK(e.file() == "/nonexistent/mount.json");
    }
  }
}

// ---------------------------------------------------------------------------------------------
// The calibrator resumed, on noiseless drives, for every shipped configuration.

TEMPLATE_TEST_CASE("resume: every configuration reports the saved mount at once and checks it", "[persistence][resume]",
                   configs::paper, configs::paper_float, configs::general, configs::general_float, configs::accurate,
                   configs::accurate_float) {
  simulation::noiseless_drive_options o;
  o.mount = mount_rotation(euler_zyx<double>{25 * deg, 2 * deg, -1 * deg});
  o.duration_s = 300;
  o.turn_rate_deg_s = 4;
  const simulation::drive_log a = simulation::make_noiseless_drive(o);
  calibrator<TestType> first;
  CHECK_FALSE(first.save().has_value());  // nothing yet
  feed(first, a.imu, a.gps);
  const mount_estimate ea = first.estimate();
  REQUIRE(ea.converged());
  CHECK_FALSE(ea.resumed());
  const std::optional<saved_calibration> saved = first.save("test", 1.7e9 * units::seconds);
  REQUIRE(saved);
  CHECK(saved->drives == 1);
  CHECK(saved->events == ea.events);
  CHECK(saved->rotation_vs.coeffs() == ea.rotation_vs.coeffs());
  CHECK(saved->saved_at_unix_time->value() == 1.7e9);
  CHECK(saved->saved_at_trip_time->value() == a.imu.back().t.value());
  // The saved up direction is gravity in phone axes: the true mount's up axis (level road).
  CHECK(std::acos(std::min(1.0, saved->up_phone.dot(o.mount.row(2).transpose()))) / deg < 0.1);
  const saved_calibration back = persistence::parse_saved_calibration(persistence::to_json(*saved), "mem");

  SECTION("same mount: saved from the start, then accepted and combined") {
    // Another drive (another heading and place) that the phone feels exactly as the first: the
    // live estimate equals the saved one, so the combination keeps the mount and divides the
    // sigma by sqrt(2).
    simulation::noiseless_drive_options ob = o;
    ob.heading_deg = 200;
    ob.latitude_deg = 48.1;
    ob.longitude_deg = 11.6;
    const simulation::drive_log b = simulation::make_noiseless_drive(ob);
    calibrator<TestType> cal;
    cal.resume(back);
    const mount_estimate before = cal.estimate();  // before any sample
    CHECK(before.converged());
    CHECK(before.resume.source == estimate_source::saved);
    CHECK(before.resume.verdict == resume_verdict::pending);
    CHECK(rotation_angle_between(Eigen::Matrix3d(before.rotation_vs.toRotationMatrix()),
                                 Eigen::Matrix3d(back.rotation_vs.toRotationMatrix())) < 1e-12);
    CHECK(before.yaw_sigma.value() == back.yaw_sigma->value());
    bool saved_while_pending = true;
    feed(cal, b.imu, b.gps, [&](const calibrator<TestType>& c, double) {
      const mount_estimate e = c.estimate();
      // The saved mount, or with chaining (configs::accurate) its combination with the live
      // best guess, which agrees: converged either way.
      const bool chained = c.current_settings().resume.chain && e.resume.chained &&
                           e.resume.source == estimate_source::combined;
      if (e.resume.verdict == resume_verdict::pending)
        saved_while_pending =
            saved_while_pending && e.converged() && (e.resume.source == estimate_source::saved || chained);
    });
    CHECK(saved_while_pending);
    const mount_estimate e = cal.estimate();
    CAPTURE(describe(e.resume));
    CHECK(e.resume.verdict == resume_verdict::accepted);
    CHECK(e.resume.up_checked);
    CHECK(e.resume.yaw_checked);
    CHECK(units::in_degrees(*e.resume.up_change) < 0.1);
    CHECK(e.resume.source == estimate_source::combined);
    CHECK(e.converged());
    CHECK(rotation_angle_between(Eigen::Matrix3d(e.rotation_vs.toRotationMatrix()),
                                 Eigen::Matrix3d(back.rotation_vs.toRotationMatrix())) / deg < 1e-3);
    // Two equal sigmas: (max(sigma, m)^2 - r^2) / 2 + r^2 under the root; sigma / sqrt(2) when r = 0.
    const resume_parameters& p = cal.current_settings().resume;
    CHECK(e.yaw_sigma.value() ==
          Approx(combination_sigma(p, back.yaw_sigma->value(), back.yaw_sigma->value())).epsilon(1e-3));
    const std::optional<saved_calibration> again = cal.save();
    REQUIRE(again);
    CHECK(again->configuration == "test");
    CHECK(again->drives == 2);
    CHECK(again->events == saved->events + e.events);
  }
  SECTION("the phone tilted by 10 deg: rejected by the up check within seconds") {
    simulation::noiseless_drive_options ob = o;
    ob.mount = rot_y(10 * deg) * o.mount;
    ob.stop_s = 20;  // parked before pulling away: up_check_after of quiet samples
    const simulation::drive_log b = simulation::make_noiseless_drive(ob);
    calibrator<TestType> cal, alone;
    cal.resume(back);
    feed(cal, b.imu, b.gps);
    feed(alone, b.imu, b.gps);
    const mount_estimate e = cal.estimate();
    CAPTURE(describe(e.resume));
    CHECK(e.resume.verdict == resume_verdict::rejected);
    CHECK(e.resume.reason == resume_reason::up_direction_changed);
    // After up_check_after of quiet samples (the drive starts with a stop).
    CHECK(e.resume.rejected_after->value() <= cal.current_settings().resume.up_check_after.value() + 1.0);
    // The change measured is the true one: the angle between the two mounts' up axes.
    const double true_change = std::acos(o.mount.row(2).dot(ob.mount.row(2))) / deg;
    CHECK(units::in_degrees(*e.resume.up_change) == Approx(true_change).margin(0.2));
    CHECK(describe(e.resume).find("phone moved: up direction changed by") == 0);
    // Dropped: the live estimate alone, as without the saved calibration.
    CHECK(e.resume.source == estimate_source::live);
    CHECK(e.rotation_vs.coeffs() == alone.estimate().rotation_vs.coeffs());
    CHECK(cal.save()->drives == 1);
  }
}

TEST_CASE("resume: bad records and calls are refused", "[persistence][resume]") {
  calibrator<configs::accurate> cal;
  saved_calibration s = awkward_record();
  s.rotation_vs = Eigen::Quaterniond(0.5, 0.5, 0.5, 0.6);
  CHECK_THROWS_AS(cal.resume(s), std::invalid_argument);
  s = awkward_record();
  s.up_phone = Eigen::Vector3d(std::nan(""), 0, 1);
  CHECK_THROWS_AS(cal.resume(s), std::invalid_argument);
  s = awkward_record();
  s.yaw_sigma.reset();
  CHECK_THROWS_AS(cal.resume(s), std::invalid_argument);
  CHECK_FALSE(cal.estimate().resumed());
  // A warming_up record without sigma is a best guess: reported as such.
  s.status = calibration_status::warming_up;
  cal.resume(s);
  const mount_estimate e = cal.estimate();
  CHECK(e.status == calibration_status::warming_up);
  CHECK(e.resume.source == estimate_source::saved);
}

// ---------------------------------------------------------------------------------------------
// Simulated drives (realistic sensors, roads and GNSS), the accurate configuration.

namespace {
simulation::trip_options drive_options(std::uint64_t seed, const Eigen::Matrix3d& mount, double seconds) {
  simulation::trip_options o;
  o.seed = seed;
  o.duration = seconds * units::seconds;
  o.vehicle.kind = simulation::scenario::urban;
  o.mount.initial = mount;
  // The same phone in both drives: its constant errors (bias, scale) are the same from drive
  // to drive, while the simulator draws them from every seed; switched off, they are equal
  // (one_phone_options below keeps one phone's own with phone_seed).
  o.realism.sensor_bias = false;
  o.realism.scale_errors = false;
  return o;
}

/// A drive of one real phone: its accelerometer's and gyroscope's scale and cross-axis errors
/// drawn from `phone` (the same on all its drives), its biases per drive (a new power-up).
simulation::trip_options one_phone_options(std::uint64_t seed, const Eigen::Matrix3d& mount, double seconds,
                                           std::uint64_t phone) {
  simulation::trip_options o = drive_options(seed, mount, seconds);
  o.realism.sensor_bias = true;
  o.realism.scale_errors = true;
  o.phone_seed = phone;
  return o;
}
}  // namespace

TEMPLATE_TEST_CASE("resume on simulated drives: same mount, tilted, turned about the vertical, remounted",
                   "[persistence][resume][simulation]", configs::accurate, configs::accurate_float) {
  const Eigen::Matrix3d mount = simulation::mount_from_angles(units::degrees(20), units::degrees(3));
  // Drive A, calibrated and saved through a file once per configuration (Catch runs the body
  // once per section).
  static const std::optional<saved_calibration> saved_a = [&]() -> std::optional<saved_calibration> {
    const simulation::simulated_trip a = simulation::simulate(drive_options(1, mount, 360));
    calibrator<TestType> first;
    feed(first, a.imu, a.gps);
    const mount_estimate ea = first.estimate();
    std::printf("drive A (%s): %s, yaw error %+.2f deg, sigma %.2f deg, %zu events\n", typeid(TestType).name(),
                name(ea.status), yaw_error_deg(ea, mount), units::in_degrees(ea.yaw_sigma), ea.events);
    if (!ea.converged()) return std::nullopt;
    temp_dir dir("persistence_sim");
    const std::string path = (dir.path / "mount.json").string();
    persistence::write_saved_calibration(path, *first.save("accurate"));
    return persistence::read_saved_calibration(path);
  }();
  REQUIRE(saved_a);
  const saved_calibration& saved = *saved_a;
  const double sigma_saved = saved.yaw_sigma->value() / deg;

  SECTION("the same mount: converged from the first seconds, accepted, combined by inverse variance") {
    const simulation::simulated_trip b = simulation::simulate(drive_options(2, mount, 360));
    calibrator<TestType> cal, alone;
    cal.resume(saved);
    std::optional<mount_estimate> at_2s;
    feed(cal, b.imu, b.gps, [&](const calibrator<TestType>& c, double t) {
      if (!at_2s && t >= 2.0) at_2s = c.estimate();
    });
    feed(alone, b.imu, b.gps);
    REQUIRE(at_2s);
    CHECK(at_2s->converged());
    CHECK(at_2s->resume.source == estimate_source::saved);
    // What is reported then is drive A's estimate: within its sigma of the truth.
    CHECK(std::abs(yaw_error_deg(*at_2s, mount)) <= sigma_saved);
    const mount_estimate e = cal.estimate();
    const mount_estimate live = alone.estimate();
    std::printf("drive B, same mount: %s (%s), yaw error %+.2f deg, sigma %.2f; alone %+.2f deg, sigma %.2f\n",
                name(e.resume.verdict), describe(e.resume).c_str(), yaw_error_deg(e, mount),
                units::in_degrees(e.yaw_sigma), yaw_error_deg(live, mount), units::in_degrees(live.yaw_sigma));
    CHECK(e.resume.verdict == resume_verdict::accepted);
    REQUIRE(live.converged());
    REQUIRE(e.resume.source == estimate_source::combined);
    // The combination, from the two estimates on their own: w = 1/sigma^2,
    // yaw = yaw_saved + w_live / (w_live + w_saved) dpsi, sigma = (w_live + w_saved)^-1/2.
    const Eigen::Matrix3d r_saved = saved.rotation_vs.toRotationMatrix();
    const Eigen::Matrix3d r_live = live.rotation_vs.toRotationMatrix();
    const Eigen::Vector3d fs = r_live * r_saved.row(0).transpose();
    const double dpsi = std::atan2(fs.y(), fs.x());
    // Weights with the repeated part (the accelerometer's distortion) taken out.
    const resume_parameters& p = cal.current_settings().resume;
    const double w_s = combination_weight(p, saved.yaw_sigma->value());
    const double w_l = combination_weight(p, live.yaw_sigma.value());
    // R_combined R_live^T = Rz(yaw_combined - yaw_live), and yaw_combined - yaw_live =
    // -w_saved / (w_saved + w_live) dpsi.
    const Eigen::Vector3d fc = Eigen::Matrix3d(e.rotation_vs.toRotationMatrix()) * r_live.row(0).transpose();
    CHECK(std::atan2(fc.y(), fc.x()) == Approx(-w_s / (w_s + w_l) * dpsi).margin(1e-9));
    // A real combination, not two equal estimates: far above the check's margin of 1e-9 rad
    // (here the drives' estimates differ by 1.2e-4 rad).
    CHECK(std::abs(dpsi) > 1e-5);
    CHECK(e.yaw_sigma.value() ==
          Approx(combination_sigma(p, saved.yaw_sigma->value(), live.yaw_sigma.value())).epsilon(1e-9));
    CHECK(p.repeated_sigma.value() > 0);  // configs::accurate counts its distortion once
    CHECK(e.up_axis_phone.dot(live.up_axis_phone) == Approx(1.0).margin(1e-12));  // the live tilt
    CHECK(cal.save()->drives == 2);
  }
  SECTION("the phone tilted forward by 8 deg: rejected by the up check within seconds") {
    const Eigen::Matrix3d tilted = simulation::mount_from_angles(units::degrees(20), units::degrees(11));
    const simulation::simulated_trip b = simulation::simulate(drive_options(3, tilted, 60));
    calibrator<TestType> cal;
    cal.resume(saved);
    std::optional<Eigen::Vector3d> up_when_rejected;
    feed(cal, b.imu, b.gps, [&](const calibrator<TestType>& c, double) {
      if (!up_when_rejected && c.estimate().resume.verdict == resume_verdict::rejected) up_when_rejected = c.mount_up();
    });
    const mount_estimate e = cal.estimate();
    std::printf("drive B, tilted 8 deg: %s after %.1f s\n", describe(e.resume).c_str(),
                e.resume.rejected_after ? e.resume.rejected_after->value() : -1.0);
    CHECK(e.resume.verdict == resume_verdict::rejected);
    CHECK(e.resume.reason == resume_reason::up_direction_changed);
    REQUIRE(e.resume.rejected_after);
    // After up_check_after of quiet samples, and the accelerations between them.
    CHECK(e.resume.rejected_after->value() < cal.current_settings().resume.up_check_after.value() + 15.0);
    // The change measured is the true 8 deg but for what each drive's measured up direction
    // is off its true one (road grade, the attitude filter): the triangle inequality bounds it.
    REQUIRE(up_when_rejected);
    auto angle_deg = [](const Eigen::Vector3d& x, const Eigen::Vector3d& y) {
      return std::atan2(x.cross(y).norm(), x.dot(y)) / deg;
    };
    const double off_a = angle_deg(saved.up_phone, mount.row(2).transpose());
    const double off_b = angle_deg(*up_when_rejected, tilted.row(2).transpose());
    const double true_change = angle_deg(mount.row(2).transpose(), tilted.row(2).transpose());
    CAPTURE(off_a, off_b, true_change);
    CHECK(true_change == Approx(8.0).margin(1e-9));
    CHECK(std::abs(units::in_degrees(*e.resume.up_change) - true_change) <= off_a + off_b + 1e-9);
  }
  SECTION("the phone turned by 20 deg about the vertical: rejected once the live estimate disagrees") {
    const Eigen::Matrix3d turned = simulation::mount_from_angles(units::degrees(40), units::degrees(3));
    const simulation::simulated_trip b = simulation::simulate(drive_options(4, turned, 480));
    // Without chaining the yaw check waits for the live estimate to be sure; with it
    // (configs::accurate's default) a best guess that disagrees for yaw_reject_after rejects.
    typename calibrator<TestType>::settings unchained_settings = calibrator<TestType>::default_settings();
    REQUIRE(unchained_settings.resume.chain);
    unchained_settings.resume.chain = false;
    calibrator<TestType> cal, unchained(unchained_settings), alone;
    const resume_parameters& p = cal.current_settings().resume;
    // When the live estimate alone is sure (converged on enough events), and when its best
    // guess first rests on an event.
    double sure_at = -1, first_event_at = -1;
    feed(alone, b.imu, b.gps, [&](const calibrator<TestType>& c, double t) {
      const mount_estimate e = c.estimate();
      if (sure_at < 0 && e.converged() && e.events >= p.yaw_check_min_events) sure_at = t;
      if (first_event_at < 0 && e.events >= p.chain_min_live_events) first_event_at = t;
    });
    cal.resume(saved);
    unchained.resume(saved);
    double rejected_at = -1, unchained_rejected_at = -1;
    bool saved_until_then = true, saved_or_chained_until_then = true;
    feed(unchained, b.imu, b.gps, [&](const calibrator<TestType>& c, double t) {
      const mount_estimate e = c.estimate();
      if (e.resume.verdict == resume_verdict::rejected) {
        if (unchained_rejected_at < 0) unchained_rejected_at = t;
      } else {
        saved_until_then = saved_until_then && e.resume.source == estimate_source::saved && e.converged();
      }
    });
    feed(cal, b.imu, b.gps, [&](const calibrator<TestType>& c, double t) {
      const mount_estimate e = c.estimate();
      if (e.resume.verdict == resume_verdict::rejected) {
        if (rejected_at < 0) rejected_at = t;
      } else {
        // Until then: the saved mount, or chained with a best guess that agreed with it.
        saved_or_chained_until_then = saved_or_chained_until_then &&
                                      (e.resume.source == estimate_source::saved || e.resume.chained);
      }
    });
    const mount_estimate e = cal.estimate(), u = unchained.estimate();
    const mount_estimate live = alone.estimate();
    std::printf("drive B, turned 20 deg: %s; final yaw error %+.2f deg (sigma %.2f)\n", describe(e.resume).c_str(),
                yaw_error_deg(e, turned), units::in_degrees(e.yaw_sigma));
    for (const mount_estimate* x : {&e, &u}) {
      CHECK(x->resume.verdict == resume_verdict::rejected);
      CHECK(x->resume.reason == resume_reason::yaw_disagrees);
      CHECK(x->resume.up_checked);  // the up check passed: gravity did not move
      // The difference is the true turn, within the two estimates' errors.
      CHECK(units::in_degrees(*x->resume.yaw_difference) == Approx(20.0).margin(3.0));
      // The final estimate is the new mount's: the live one, close to the truth.
      CHECK(x->resume.source == estimate_source::live);
      CHECK(x->rotation_vs.coeffs() == live.rotation_vs.coeffs());
    }
    // Unchained: not before the live estimate was sure and disagreed for yaw_reject_after.
    REQUIRE(sure_at > 0);
    CHECK(unchained_rejected_at >= sure_at + p.yaw_reject_after.value() - 1e-9);
    CHECK(saved_until_then);
    // Chained: not before the best guess had an event and disagreed for yaw_reject_after, and
    // no later than without chaining (from the live estimate's being sure the two checks are
    // the same).
    REQUIRE(first_event_at > 0);
    CHECK(rejected_at >= first_event_at + p.yaw_reject_after.value() - 1e-9);
    CHECK(rejected_at <= unchained_rejected_at);
    CHECK(saved_or_chained_until_then);
    std::printf("  live estimate sure at %.1f s, saved mount rejected at %.1f s (%.1f s without chaining)\n", sure_at,
                rejected_at, unchained_rejected_at);
    REQUIRE(e.converged());
    CHECK(std::abs(yaw_error_deg(e, turned)) < 3 * units::in_degrees(e.yaw_sigma) + 0.5);
  }
  SECTION("a remount during the drive: rejected by the estimator's remount") {
    simulation::trip_options ob = drive_options(6, mount, 120);
    ob.mount.remounts.push_back({40.0 * units::seconds, 4.0 * units::seconds,
                                 simulation::mount_from_angles(units::degrees(-10), units::degrees(6))});
    const simulation::simulated_trip b = simulation::simulate(ob);
    calibrator<TestType> cal;
    cal.resume(saved);
    feed(cal, b.imu, b.gps);
    const mount_estimate e = cal.estimate();
    std::printf("drive B, remount at 40 s: %s\n", describe(e.resume).c_str());
    // The estimator's own detection (its business, tested in test_accurate/test_simulation) ...
    REQUIRE(cal.estimator().primary().remounts() == 1);
    REQUIRE(cal.estimator().primary().last_remount());
    REQUIRE(b.mounts.size() == 2);
    CHECK(*cal.estimator().primary().last_remount() >= b.mounts[1].placed);
    // ... drops the saved mount at that very sample.
    CHECK(e.resume.verdict == resume_verdict::rejected);
    CHECK(e.resume.reason == resume_reason::remount_detected);
    REQUIRE(e.resume.rejected_after);
    CHECK(e.resume.rejected_after->value() ==
          Approx(*cal.estimator().primary().last_remount() - b.imu.front().t.value()).margin(1e-9));
    CHECK(e.resume.source == estimate_source::live);
  }
}

TEMPLATE_TEST_CASE("resume: one-minute drives chained add up to a converged calibration",
                   "[persistence][resume][chain][simulation]", configs::accurate, configs::accurate_float) {
  // 11 phones (mount yaw -50..50 deg), each driven 5 times for one minute in town, each drive
  // resumed from the previous drive's save, read back from its JSON text. A minute holds one
  // to three accelerating or braking events: too few to converge alone, most of the time.
  // Two kinds of phone: one without constant errors (drive_options), and a real one whose own
  // distortion repeats on every drive, which no chain averages away (one_phone_options): what
  // resume_parameters::repeated_sigma keeps in the sigma.
  const bool one_phone = GENERATE(false, true);
  constexpr int phones = 11, drives = 5;
  int converged = 0, converged_alone = 0, converged_off = 0, within_2_sigma = 0, full_chains = 0;
  double error_chained = 0, error_alone = 0;
  bool formula_checked = false, first_sigma_saved = true;
  for (int c = 0; c < phones; ++c) {
    const Eigen::Matrix3d mount = simulation::mount_from_angles(units::degrees(-50.0 + 10 * c), units::degrees(3));
    std::optional<saved_calibration> saved;
    mount_estimate e, alone_e;
    for (int k = 0; k < drives; ++k) {
      const std::uint64_t seed = 20000 + 100 * c + k;
      const simulation::simulated_trip d = simulation::simulate(
          one_phone ? one_phone_options(seed, mount, 60, 20000 + 100 * c) : drive_options(seed, mount, 60));
      calibrator<TestType> cal, alone;
      if (saved) cal.resume(*saved);
      feed(cal, d.imu, d.gps);
      feed(alone, d.imu, d.gps);
      cal.refit();
      alone.refit();
      e = cal.estimate();
      alone_e = alone.estimate();
      // The combination, from the two estimates on their own, the first time a drive that did
      // not converge alone is chained: w as documented, yaw = yaw_saved + w_live / (w_live +
      // w_saved) dpsi (the live pitch and roll), sigma = ((w_live + w_saved)^-1 + r^2)^(1/2).
      const bool check_formula = !formula_checked && saved && e.resume.chained && !alone_e.converged();
      if (check_formula) {
        formula_checked = true;
        const resume_parameters& p = cal.current_settings().resume;
        REQUIRE(saved->yaw_sigma);
        REQUIRE(alone_e.best_guess_sigma);
        const double w_s = combination_weight(p, saved->yaw_sigma->value());
        const double w_l = combination_weight(p, alone_e.best_guess_sigma->value());
        const Eigen::Matrix3d r_saved = saved->rotation_vs.toRotationMatrix();
        const Eigen::Matrix3d r_live = alone_e.rotation_vs.toRotationMatrix();
        const Eigen::Vector3d fs = r_live * r_saved.row(0).transpose();
        const double dpsi = std::atan2(fs.y(), fs.x());
        const Eigen::Vector3d fc = Eigen::Matrix3d(e.rotation_vs.toRotationMatrix()) * r_live.row(0).transpose();
        CHECK(std::atan2(fc.y(), fc.x()) == Approx(-w_s / (w_s + w_l) * dpsi).margin(1e-9));
        CHECK(e.best_guess_sigma->value() ==
              Approx(combination_sigma(p, saved->yaw_sigma->value(), alone_e.best_guess_sigma->value())).epsilon(1e-9));
        CHECK(e.resume.source == estimate_source::combined);
        CHECK(e.resume.verdict == resume_verdict::pending);  // the live is not sure: no acceptance yet
        CHECK(describe(e.resume).find("combined with this drive's best guess") != std::string::npos);
        // Converged exactly when the combined sigma allows (and enough events were seen).
        if (e.converged()) CHECK(e.yaw_sigma.value() == e.best_guess_sigma->value());
        else CHECK(e.yaw_sigma.value() == 0.0);
      }
      const std::optional<saved_calibration> next = cal.save("accurate");
      REQUIRE(next);
      // The combination's up direction: the saved one weighted by its drives, and this drive's.
      if (check_formula) {
        const Eigen::Vector3d up =
            (static_cast<double>(saved->drives) * saved->up_phone + cal.mount_up()).normalized();
        CHECK((next->up_phone - up).norm() < 1e-12);
        CHECK(next->drives == saved->drives + 1);
      }
      // An unconverged drive keeps its best guess's sigma for the next one to add to.
      if (k == 0 && !e.converged()) first_sigma_saved = first_sigma_saved && next->yaw_sigma.has_value();
      saved = persistence::parse_saved_calibration(persistence::to_json(*next), "chain.json");
    }
    const double err = std::abs(yaw_error_deg(e, mount)), err_alone = std::abs(yaw_error_deg(alone_e, mount));
    std::printf("%s phone %2d: 5 drives chained: %s, yaw error %.2f deg, sigma %.2f deg, %zu drives, %s; "
                "the last drive alone: %s, %.2f deg\n",
                one_phone ? "one" : "ideal", c, name(e.status), err,
                e.best_guess_sigma ? units::in_degrees(*e.best_guess_sigma) : -1.0,
                saved->drives, name(e.resume.verdict), name(alone_e.status), err_alone);
    converged += e.converged();
    converged_alone += alone_e.converged();
    converged_off += e.converged() && err > 2;
    within_2_sigma += e.best_guess_sigma && err <= 2 * units::in_degrees(*e.best_guess_sigma);
    full_chains += saved->drives == static_cast<std::size_t>(drives);
    error_chained += err;
    error_alone += err_alone;
  }
  std::printf("%s: chained: %d of %d converged (%d more than 2 deg off), %d within 2 sigma, %d rest on all %d "
              "drives, mean |yaw error| %.2f deg; the last drive alone: %d converged, %.2f deg\n",
              one_phone ? "one phone" : "no constant errors", converged, phones, converged_off, within_2_sigma,
              full_chains, drives, error_chained / phones,
              converged_alone, error_alone / phones);
  CHECK(formula_checked);
  CHECK(first_sigma_saved);
  // An honest sigma puts 95 % within 2 sigma; converged means a sigma of at most 1 deg, so
  // more than 2 deg off is a 2-sigma miss as well.
  CHECK(within_2_sigma >= 9);
  CHECK(converged_off <= 1);
  // What chaining is for: converged after five short drives, where one alone mostly is not.
  CHECK(converged >= 9);
  CHECK(converged > converged_alone);
  CHECK(error_chained < error_alone);
  // Same phone, same place: a rejection restarts the chain, and should be rare.
  CHECK(full_chains >= 9);
}
