// Tests of the phone-app importers (SensorLog, Sensor Logger, phyphox, GnssLogger), format
// detection and import_log, and of the time order in every importer (comma2k19 included). Data:
// tests/data/importers/ (see its SOURCES.md): real GnssLogger logs (gnss_lib_py, MIT) and
// hand-made, physically consistent SensorLog / Sensor Logger / phyphox files written by
// make_samples.py with the apps' headers and conventions; the time-order tests write their own.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "autocal/frames.hpp"
#include "autocal/io/comma2k19.hpp"
#include "autocal/io/error.hpp"
#include "autocal/io/formats.hpp"
#include "autocal/io/gnsslogger.hpp"
#include "autocal/io/phyphox.hpp"
#include "autocal/io/sensor_logger.hpp"
#include "autocal/io/sensorlog.hpp"
#include "autocal/io/trip.hpp"
#include "catch.hpp"
#include "temp_dir.hpp"

namespace fs = std::filesystem;
using namespace autocal;

namespace {

const fs::path data_dir = fs::path(AUTOCAL_TEST_DATA_DIR) / "importers";
const fs::path sensorlog_flat = data_dir / "sensorlog" / "flat_at_rest.csv";
const fs::path sensorlog_landscape = data_dir / "sensorlog" / "landscape_accelerating.csv";
const fs::path logger_android = data_dir / "sensor_logger" / "android_flat";
const fs::path logger_ios = data_dir / "sensor_logger" / "ios_landscape";
const fs::path logger_ios_std = data_dir / "sensor_logger" / "ios_standardised";
const fs::path phyphox_dir = data_dir / "phyphox" / "car_portrait";
const fs::path pixel4 = data_dir / "gnsslogger" / "Pixel4_GnssLog.txt";
const fs::path pixel7 = data_dir / "gnsslogger" / "pixel6.txt";  // its header says Pixel 7
const fs::path all_sensors = data_dir / "gnsslogger" / "all_sensors.txt";

constexpr double g0 = 9.80665;




std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::string line;
  std::istringstream s(text);
  while (std::getline(s, line)) out.push_back(line);
  return out;
}

std::string join_lines(const std::vector<std::string>& lines) {
  std::string out;
  for (const std::string& l : lines) out += l + "\n";
  return out;
}

std::vector<std::string> split(const std::string& line, char sep = ',') {
  std::vector<std::string> out;
  std::string cur;
  for (char c : line) {
    if (c == sep) {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

/// The 1-based index of a header column.
std::size_t column_index(const std::string& header, const std::string& name) {
  const std::vector<std::string> h = split(header);
  for (std::size_t i = 0; i < h.size(); ++i)
    if (h[i] == name) return i;
  FAIL("no column " << name);
  return 0;
}

/// The 1-based byte column where field i (0-based) of a line starts.
std::size_t byte_column(const std::string& line, std::size_t field) {
  std::size_t col = 1;
  for (std::size_t k = 0; k < field; ++k) col = line.find(',', col - 1) + 2;
  return col;
}


std::string warnings_of(const io::diagnostics& d) {
  std::string s;
  for (const std::string& w : d.summary()) s += w + "\n";
  return s;
}


/// Up axis of a phone -> level attitude, in phone coordinates: R^T e_z.
Eigen::Vector3d up_of(const Eigen::Quaterniond& q) { return q.conjugate() * Eigen::Vector3d::UnitZ(); }

double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const double c = std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0);
  return std::acos(c) * 180.0 / pi_v<double>;
}

/// WGS84-ish small-distance between two fixes (m), enough for "near the known place".
double distance_m(double lat1, double lon1, double lat2, double lon2) {
  const double r = 6371000.0, d = pi_v<double> / 180.0;
  const double x = (lon2 - lon1) * d * std::cos(0.5 * (lat1 + lat2) * d);
  const double y = (lat2 - lat1) * d;
  return r * std::hypot(x, y);
}

/// Applies random byte edits to a text; the importer must either read it or throw io_error.
template <class Import>
void fuzz_file(const std::string& good, const fs::path& target, Import&& import, int iterations, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::size_t ok = 0, fatal = 0;
  for (int iter = 0; iter < iterations; ++iter) {
    std::string s = good;
    const int edits = 1 + static_cast<int>(rng() % 12);
    for (int k = 0; k < edits && !s.empty(); ++k) {
      const std::size_t at = rng() % s.size();
      switch (rng() % 5) {
        case 0:
          s[at] = static_cast<char>(rng());
          break;
        case 1:
          s.insert(at, 1, "\"\0\r\n,e.-#"[rng() % 10]);
          break;
        case 2:
          s.erase(at, 1 + rng() % 40);
          break;
        case 3:
          s.insert(at, std::string(rng() % 3, ','));
          break;
        default:
          s.resize(at);
          break;
      }
    }
    write_file(target, s);
    try {
      import();
      ++ok;
    } catch (const io::io_error& e) {
      CHECK(!std::string(e.what()).empty());
      ++fatal;
    }
  }
  CHECK(ok + fatal == static_cast<std::size_t>(iterations));
}

}  // namespace

// =============================================================================================
// SensorLog
// =============================================================================================
TEST_CASE("SensorLog: phone face up at rest: G -> m/s^2 with the iOS sign flipped", "[importers][sensorlog]") {
  const io::sensorlog::import_result r = io::import_sensorlog(sensorlog_flat);
  const io::trip_data& trip = r.trip;
  INFO(warnings_of(trip.warnings));
  // 25 rows, one repeating the previous accelerometer sample.
  CHECK(trip.stats.imu_samples == 24);
  CHECK(r.repeated_rows == 1);
  CHECK(trip.stats.rejected_rows == 0);
  CHECK(trip.warnings.count(io::issue::note) == 1);
  REQUIRE(trip.imu.size() == 24);
  // accelerometerAccelerationZ(G) = -1 face up -> +9.80665 m/s^2, exactly.
  for (const imu_sample& s : trip.imu) {
    CHECK(s.specific_force.z.value() == g0);
    CHECK(std::abs(s.specific_force.x.value()) < 0.011);
    REQUIRE(s.angular_rate.has_value());
    CHECK(s.angular_rate->y.value() == -0.002);
    REQUIRE(s.attitude.has_value());
    // Attitude convention: the up axis of phone -> level is the at-rest specific force.
    CHECK(angle_deg(up_of(*s.attitude), s.specific_force.si()) < 0.1);
  }
  // Uptime clock: accelerometerTimestamp_sinceReboot(s).
  CHECK(trip.imu.front().t.value() == 213307.51425225);
  CHECK(trip.imu[1].t.value() - trip.imu[0].t.value() == Approx(0.1).margin(1e-9));
  // The heading of the flat phone: rotated 30 deg about up.
  const Eigen::Vector3d x_level = *trip.imu[0].attitude * Eigen::Vector3d::UnitX();
  CHECK(std::atan2(x_level.y(), x_level.x()) * 180.0 / pi_v<double> == Approx(30.0).margin(1e-9));
}

TEST_CASE("SensorLog: a new fix only when locationTimestamp changes, mapped through loggingTime",
          "[importers][sensorlog]") {
  const io::sensorlog::import_result r = io::import_sensorlog(sensorlog_flat);
  const io::trip_data& trip = r.trip;
  // 25 rows repeat three distinct location timestamps.
  REQUIRE(trip.gps.size() == 3);
  CHECK(r.clock == io::sensorlog::gps_clock::logging_time);
  // loggingTime has no zone: inferred -5 h from the fixes.
  CHECK(r.logging_time_zone_s == -18000.0);
  // Wall clock - uptime = UTC(loggingTime of row 1) - its accelerometer timestamp.
  const double offset = 1523201497.097 - 213307.51425225;
  CHECK(r.wall_minus_uptime_s == Approx(offset).margin(1e-6));
  CHECK(trip.gps[0].t.value() == Approx(1523201495.999192 - offset).margin(1e-6));
  CHECK(trip.gps[1].t.value() == Approx(1523201496.999192 - offset).margin(1e-6));
  CHECK(trip.gps[2].t.value() == Approx(1523201497.999191 - offset).margin(1e-6));
  // The first fix is 1.1 s older than the first row: it lies before the first IMU sample.
  CHECK(trip.gps[0].t.value() < trip.imu.front().t.value());
  CHECK(units::in_degrees(trip.gps[0].latitude) == Approx(48.7758459).margin(1e-12));
  CHECK(units::in_degrees(trip.gps[1].longitude) == Approx(9.1829319).margin(1e-12));
  // Negative speed and course mean "invalid" in Core Location: left out.
  CHECK_FALSE(trip.gps[0].speed.has_value());
  CHECK_FALSE(trip.gps[0].course.has_value());
  REQUIRE(trip.gps[2].speed.has_value());
  CHECK(trip.gps[2].speed->value() == 0.0);
  CHECK(trip.gps[2].altitude->value() == 245.5);
  CHECK(trip.gps[2].horizontal_accuracy->value() == 5.0);
}

TEST_CASE("SensorLog: landscape in an accelerating car, loggingTime with its zone", "[importers][sensorlog]") {
  const io::sensorlog::import_result r = io::import_sensorlog(sensorlog_landscape);
  const io::trip_data& trip = r.trip;
  INFO(warnings_of(trip.warnings));
  CHECK(trip.warnings.empty());
  REQUIRE(trip.imu.size() == 20);
  // x_S up, forward = -z_S, 2 m/s^2 forward: f = (+g, 0, -2).
  for (const imu_sample& s : trip.imu) {
    CHECK(s.specific_force.x.value() == Approx(g0).margin(1e-12));
    CHECK(std::abs(s.specific_force.y.value()) < 1e-12);
    CHECK(s.specific_force.z.value() == Approx(-2.0).margin(1e-12));
    REQUIRE(s.attitude.has_value());
    CHECK(angle_deg(up_of(*s.attitude), Eigen::Vector3d::UnitX()) < 1e-6);
    // The car's forward axis (-z_S) stays level.
    CHECK(std::abs((*s.attitude * Eigen::Vector3d(0, 0, -1)).z()) < 1e-9);
    CHECK(s.angular_rate->x.value() == 0.1);
  }
  // Turning left at 0.1 rad/s: the attitude's heading grows at the gyro's rate about up.
  const Eigen::Vector3d f0 = *trip.imu.front().attitude * Eigen::Vector3d(0, 0, -1);
  const Eigen::Vector3d f1 = *trip.imu.back().attitude * Eigen::Vector3d(0, 0, -1);
  const double dt = trip.imu.back().t.value() - trip.imu.front().t.value();
  CHECK(wrap_pi(std::atan2(f1.y(), f1.x()) - std::atan2(f0.y(), f0.x())) / dt == Approx(0.1).margin(1e-9));
  // The zone (+0200) is in the text: nothing to infer.
  CHECK(r.logging_time_zone_s == 0.0);
  CHECK(r.wall_minus_uptime_s == Approx(1714543200.0 - 5000.0).margin(1e-6));
  REQUIRE(trip.gps.size() == 2);
  CHECK(trip.gps[0].t.value() == Approx(4999.6).margin(1e-6));
  CHECK(trip.gps[1].speed->value() == 12.0);
  CHECK(units::in_degrees(*trip.gps[1].course) == Approx(90.0).margin(1e-12));
}

TEST_CASE("SensorLog: wall-clock text parser", "[importers][sensorlog]") {
  using io::sensorlog::detail::parse_wall_time;
  const auto a = parse_wall_time("2018-04-08 10:31:37.097");
  REQUIRE(a);
  CHECK_FALSE(a->has_zone);
  CHECK(a->seconds == Approx(1523183497.097).margin(1e-6));
  const auto b = parse_wall_time("2018-04-08 10:31:37.097 -0500");
  REQUIRE(b);
  CHECK(b->has_zone);
  CHECK(b->seconds - b->zone_s == Approx(1523201497.097).margin(1e-6));
  CHECK(parse_wall_time("2024-05-01T08:00:00+02:00")->zone_s == 7200.0);
  CHECK(parse_wall_time("2024-05-01 06:00:00Z")->seconds == 1714543200.0);
  for (const char* bad : {"", "2018-04-08", "2018-13-08 10:31:37", "2018-04-08 10:31", "20x8-04-08 10:31:37",
                          "2018-04-08 10:31:37.", "2018-04-08 10:31:37 +05", "2018-04-08 10:31:37 junk"})
    CHECK_FALSE(parse_wall_time(bad));
}

TEST_CASE("SensorLog: bad input is fatal with its position or a counted rejection", "[importers][sensorlog]") {
  temp_dir dir("sensorlog");
  const fs::path file = dir.path / "log.csv";
  const std::vector<std::string> good = lines_of(read_file(sensorlog_flat));
  const std::string& header = good[0];

  SECTION("missing accelerometer column: io_error at the header") {
    std::vector<std::string> l = good;
    const std::size_t at = l[0].find("accelerometerAccelerationZ(G)");
    l[0].replace(at, 29, "accelerometerAccelerationQ(G)");
    write_file(file, join_lines(l));
    const auto e = catch_io([&] { (void)io::import_sensorlog(file); });
    REQUIRE(e);
    CHECK(e->file() == file.string());
    CHECK(e->line() == 1);
    CHECK(e->column() == 1);
    CHECK(e->message().find("accelerometerAccelerationZ(G)") != std::string::npos);
    CHECK(std::string(e->what()).find(file.string() + ":1:1: ") == 0);
  }
  SECTION("no accelerometer at all") {
    write_file(file, "loggingTime(txt),locationFloor(Z)\n2018-04-08 10:31:37.097,1\n");
    const auto e = catch_io([&] { (void)io::import_sensorlog(file); });
    REQUIRE(e);
    CHECK(e->line() == 1);
    CHECK(e->message().find("missing required column 'accelerometerTimestamp_sinceReboot(s)'") == 0);
  }
  SECTION("empty file, header only") {
    write_file(file, "");
    auto e = catch_io([&] { (void)io::import_sensorlog(file); });
    REQUIRE(e);
    CHECK(e->message().find("empty file") == 0);
    write_file(file, header + "\n");
    e = catch_io([&] { (void)io::import_sensorlog(file); });
    REQUIRE(e);
    CHECK(e->message().find("no data rows") == 0);
  }
  SECTION("a truncated row and a NaN are counted rejections; the fix still appears") {
    std::vector<std::string> l = good;
    l[3] = l[3].substr(0, l[3].size() / 2);  // line 4 cut in half
    const std::size_t ax = column_index(header, "accelerometerAccelerationX(G)");
    std::vector<std::string> f = split(l[9]);  // line 10: the first row of the second fix
    f[ax] = "nan";
    std::string row;
    for (std::size_t i = 0; i < f.size(); ++i) row += (i ? "," : "") + f[i];
    l[9] = row;
    write_file(file, join_lines(l));
    const io::sensorlog::import_result r = io::import_sensorlog(file);
    INFO(warnings_of(r.trip.warnings));
    CHECK(r.trip.stats.rejected_rows == 2);
    CHECK(r.trip.warnings.count(io::issue::wrong_field_count) == 1);
    CHECK(r.trip.warnings.count(io::issue::non_finite) == 1);
    CHECK(r.trip.stats.imu_samples == 22);
    const io::diagnostic* d4 = find_at(r.trip.warnings, 4);
    REQUIRE(d4);
    CHECK(d4->kind == io::issue::wrong_field_count);
    const io::diagnostic* d10 = find_at(r.trip.warnings, 10);
    REQUIRE(d10);
    CHECK(d10->kind == io::issue::non_finite);
    CHECK(d10->column == byte_column(l[9], ax));
    CHECK(d10->message.find("accelerometerAccelerationX(G)") != std::string::npos);
    // The second fix, first seen on the rejected row, is taken from the next one.
    CHECK(r.trip.stats.gps_fixes == 3);
  }
  SECTION("every row rejected: fatal, naming the first") {
    std::vector<std::string> l = {header};
    for (int i = 0; i < 3; ++i) l.push_back("1,2,3");
    write_file(file, join_lines(l));
    const auto e = catch_io([&] { (void)io::import_sensorlog(file); });
    REQUIRE(e);
    CHECK(e->line() == 2);
    CHECK(e->message().find("no usable row: all 3 data rows were rejected") == 0);
  }
  SECTION("random corruption never crashes") {
    fuzz_file(
        read_file(sensorlog_flat), file, [&] { (void)io::import_sensorlog(file); }, 150, 11);
  }
}

// =============================================================================================
// Sensor Logger
// =============================================================================================
TEST_CASE("Sensor Logger (Android): TotalAcceleration read by name (z,y,x), epoch clock, units",
          "[importers][sensor_logger]") {
  const io::sensor_logger::import_result r = io::import_sensor_logger(logger_android);
  const io::trip_data& trip = r.trip;
  INFO(warnings_of(trip.warnings));
  CHECK(trip.warnings.empty());
  CHECK(r.os == io::sensor_logger::platform::android);
  CHECK(r.platform_known);
  CHECK_FALSE(r.standardised);
  CHECK(r.acceleration_sign == 1.0);
  CHECK_FALSE(r.summed_gravity);
  REQUIRE(trip.imu.size() == 50);
  // The file's columns are z,y,x: x is the last one.
  const std::vector<std::string> first = split(lines_of(read_file(logger_android / "TotalAcceleration.csv"))[1]);
  const imu_sample& s0 = trip.imu.front();
  CHECK(s0.specific_force.x.value() == std::stod(first[4]));
  CHECK(s0.specific_force.y.value() == std::stod(first[3]));
  CHECK(s0.specific_force.z.value() == std::stod(first[2]));
  // Gravity, not user acceleration (Accelerometer.csv holds ~0.02): +9.81 on the up axis.
  CHECK(s0.specific_force.si().norm() == Approx(g0).margin(1e-9));
  CHECK(s0.specific_force.z.value() > 9.7);
  CHECK(s0.specific_force.x.value() < -0.5);
  CHECK(s0.specific_force.y.value() > 0.85);
  // time in epoch nanoseconds -> seconds.
  CHECK(s0.t.value() == 1714550400.0);
  CHECK(trip.imu[1].t.value() - s0.t.value() == Approx(0.01).margin(1e-6));
  for (const imu_sample& s : trip.imu) {
    // Gyro records half a period later: interpolated (constant here).
    REQUIRE(s.angular_rate.has_value());
    CHECK(s.angular_rate->z.value() == Approx(0.05).margin(1e-12));
    CHECK(s.angular_rate->x.value() == Approx(0.002).margin(1e-12));
    REQUIRE(s.attitude.has_value());
    CHECK(angle_deg(up_of(*s.attitude), s.specific_force.si()) < 1e-6);
  }
  CHECK(r.attitude_gravity_agreement == Approx(1.0).margin(1e-9));
  // The quaternion is phone -> world: Android's getOrientation() of it gives the file's angles.
  const std::vector<std::string> o = split(lines_of(read_file(logger_android / "Orientation.csv"))[1]);
  const std::array<double, 3> apr = io::gnsslogger::android_orientation_angles(s0.attitude->toRotationMatrix());
  CHECK(apr[0] == Approx(std::stod(o[8])).margin(1e-12));  // yaw (azimuth)
  CHECK(apr[1] == Approx(std::stod(o[7])).margin(1e-12));  // pitch
  CHECK(apr[2] == Approx(std::stod(o[6])).margin(1e-12));  // roll
  // Magnetometer: uT -> T.
  REQUIRE(trip.mag.size() == 10);
  CHECK(trip.mag[0].field.x.value() == Approx(12.5e-6).epsilon(1e-12));
  CHECK(trip.mag[0].field.z.value() == Approx(-41.0e-6).epsilon(1e-12));
  // Location: negative speed / bearing are "invalid".
  REQUIRE(trip.gps.size() == 3);
  CHECK_FALSE(trip.gps[0].speed.has_value());
  CHECK_FALSE(trip.gps[0].course.has_value());
  CHECK(trip.gps[1].speed->value() == 0.0);
  CHECK(units::in_degrees(trip.gps[0].latitude) == Approx(40.4168).margin(1e-12));
  CHECK(units::in_degrees(trip.gps[0].longitude) == Approx(-3.7038).margin(1e-12));
  CHECK(trip.gps[0].altitude->value() == 260.75);
  CHECK(trip.gps[0].horizontal_accuracy->value() == 4.25);
  CHECK(trip.gps[1].t.value() == Approx(1714550400.5).margin(1e-6));
}

TEST_CASE("Sensor Logger: columns in another order give the same trip", "[importers][sensor_logger]") {
  temp_dir dir("sl_order");
  for (const fs::directory_entry& e : fs::directory_iterator(logger_android))
    fs::copy_file(e.path(), dir.path / e.path().filename());
  // Rewrite the axis files as x,y,z,time (seconds_elapsed dropped).
  for (const char* name : {"TotalAcceleration.csv", "Gyroscope.csv", "Magnetometer.csv"}) {
    std::vector<std::string> l = lines_of(read_file(logger_android / name));
    for (std::string& line : l) {
      const std::vector<std::string> f = split(line);
      line = f[4] + "," + f[3] + "," + f[2] + "," + f[0];
    }
    write_file(dir.path / name, join_lines(l));
  }
  const io::trip_data a = io::import_sensor_logger(logger_android).trip;
  const io::trip_data b = io::import_sensor_logger(dir.path).trip;
  REQUIRE(a.imu.size() == b.imu.size());
  for (std::size_t i = 0; i < a.imu.size(); ++i) {
    CHECK(a.imu[i].t.value() == b.imu[i].t.value());
    CHECK(a.imu[i].specific_force.si() == b.imu[i].specific_force.si());
    CHECK(a.imu[i].angular_rate->si() == b.imu[i].angular_rate->si());
  }
  REQUIRE(b.mag.size() == a.mag.size());
  CHECK(b.mag[3].field.si() == a.mag[3].field.si());
}

TEST_CASE("Sensor Logger (iOS): sign flipped unless standardised, Accelerometer + Gravity summed",
          "[importers][sensor_logger]") {
  const io::sensor_logger::import_result r = io::import_sensor_logger(logger_ios);
  const io::trip_data& trip = r.trip;
  INFO(warnings_of(trip.warnings));
  CHECK(trip.warnings.empty());
  CHECK(r.os == io::sensor_logger::platform::ios);
  CHECK(r.acceleration_sign == -1.0);
  CHECK(r.summed_gravity);
  REQUIRE(trip.imu.size() == 50);
  // Landscape (x_S up), 1.5 m/s^2 forward (-z_S): gravity +9.81 on x after import.
  for (const imu_sample& s : trip.imu) {
    CHECK(s.specific_force.x.value() == Approx(g0).margin(1e-12));
    CHECK(s.specific_force.z.value() == Approx(-1.5).margin(1e-12));
    CHECK(s.angular_rate->x.value() == 0.2);
    CHECK(angle_deg(up_of(*s.attitude), Eigen::Vector3d::UnitX()) < 1e-6);
  }
  CHECK(r.attitude_gravity_agreement > 0.98);
  REQUIRE(trip.gps.size() == 2);
  CHECK(trip.gps[1].speed->value() == 5.75);

  // The same scene logged with "Standardise Units & Frames" on: Android signs, no flip.
  const io::sensor_logger::import_result s = io::import_sensor_logger(logger_ios_std);
  CHECK(s.standardised);
  CHECK(s.acceleration_sign == 1.0);
  REQUIRE(s.trip.imu.size() == 5);
  CHECK(s.trip.imu[0].specific_force.si() == trip.imu[0].specific_force.si());

  // A wrong platform gives gravity pointing down the attitude's up axis: a warning says so.
  io::sensor_logger::import_options o;
  o.platform_override = io::sensor_logger::platform::android;
  const io::sensor_logger::import_result w = io::import_sensor_logger(logger_ios, o);
  CHECK(w.trip.imu[0].specific_force.x.value() == Approx(-g0).margin(1e-12));
  CHECK(w.attitude_gravity_agreement < -0.9);
  CHECK(w.trip.warnings.count(io::issue::note) == 1);
  CHECK(warnings_of(w.trip.warnings).find("check the sign convention") != std::string::npos);
}

TEST_CASE("Sensor Logger: bad input", "[importers][sensor_logger]") {
  temp_dir dir("sl_bad");
  for (const fs::directory_entry& e : fs::directory_iterator(logger_android))
    fs::copy_file(e.path(), dir.path / e.path().filename());
  const fs::path total = dir.path / "TotalAcceleration.csv";
  const std::vector<std::string> good = lines_of(read_file(logger_android / "TotalAcceleration.csv"));

  SECTION("missing column 'x': io_error at the header") {
    std::vector<std::string> l = good;
    l[0] = "time,seconds_elapsed,z,y,X";
    write_file(total, join_lines(l));
    const auto e = catch_io([&] { (void)io::import_sensor_logger(dir.path); });
    REQUIRE(e);
    CHECK(e->file() == total.string());
    CHECK(e->line() == 1);
    CHECK(e->column() == 1);
    CHECK(e->message().find("missing required column 'x' (column 26 is 'X': names are case-sensitive)") == 0);
  }
  SECTION("no acceleration with gravity") {
    fs::remove(total);
    fs::remove(dir.path / "Gravity.csv");
    const auto e = catch_io([&] { (void)io::import_sensor_logger(dir.path); });
    REQUIRE(e);
    CHECK(e->message().find("missing: a Sensor Logger recording needs TotalAcceleration.csv") == 0);
    CHECK(catch_io([&] { (void)io::import_sensor_logger(total); }));  // not a directory
  }
  SECTION("empty file") {
    write_file(total, "");
    const auto e = catch_io([&] { (void)io::import_sensor_logger(dir.path); });
    REQUIRE(e);
    CHECK(e->line() == 1);
    CHECK(e->message().find("empty file") == 0);
  }
  SECTION("truncated row, NaN, time going back: counted rejections with positions") {
    std::vector<std::string> l = good;
    l[5] = l[5].substr(0, 25);                           // line 6 truncated
    l[8] = l[8].substr(0, l[8].rfind(',') + 1) + "NaN";  // line 9: x is NaN
    l[12] = l[11];                                       // line 13 repeats line 12's time
    write_file(total, join_lines(l));
    const io::sensor_logger::import_result r = io::import_sensor_logger(dir.path);
    INFO(warnings_of(r.trip.warnings));
    CHECK(r.trip.stats.rejected_rows == 3);
    CHECK(r.trip.stats.imu_samples == 47);
    REQUIRE(find_at(r.trip.warnings, 6, "TotalAcceleration.csv"));
    CHECK(find_at(r.trip.warnings, 6, "TotalAcceleration.csv")->kind == io::issue::wrong_field_count);
    const io::diagnostic* nan = find_at(r.trip.warnings, 9, "TotalAcceleration.csv");
    REQUIRE(nan);
    CHECK(nan->kind == io::issue::non_finite);
    CHECK(nan->column == l[8].rfind(',') + 2);
    REQUIRE(find_at(r.trip.warnings, 13, "TotalAcceleration.csv"));
    CHECK(find_at(r.trip.warnings, 13, "TotalAcceleration.csv")->kind == io::issue::time_not_increasing);
  }
  SECTION("no Metadata.csv: Android assumed, with a note") {
    fs::remove(dir.path / "Metadata.csv");
    const io::sensor_logger::import_result r = io::import_sensor_logger(dir.path);
    CHECK_FALSE(r.platform_known);
    CHECK(r.trip.warnings.count(io::issue::note) == 1);
    CHECK(r.trip.imu[0].specific_force.z.value() > 9.7);
  }
  SECTION("random corruption never crashes") {
    fuzz_file(
        read_file(logger_android / "TotalAcceleration.csv"), total, [&] { (void)io::import_sensor_logger(dir.path); },
        100, 12);
    write_file(total, read_file(logger_android / "TotalAcceleration.csv"));
    fuzz_file(
        read_file(logger_android / "Location.csv"), dir.path / "Location.csv",
        [&] { (void)io::import_sensor_logger(dir.path); }, 100, 13);
  }
}

// =============================================================================================
// phyphox
// =============================================================================================
TEST_CASE("phyphox: Android-sign m/s^2, gyro interpolated, uT -> T, Location, experiment clock",
          "[importers][phyphox]") {
  const io::phyphox::import_result r = io::import_phyphox(phyphox_dir);
  const io::trip_data& trip = r.trip;
  INFO(warnings_of(trip.warnings));
  CHECK(trip.warnings.empty());
  CHECK(fs::path(r.accelerometer_file).filename() == "Accelerometer.csv");
  REQUIRE(trip.imu.size() == 40);
  // Portrait (y_S up), 1 m/s^2 forward (-z_S). Not the Linear Accelerometer (y = 0).
  for (const imu_sample& s : trip.imu) {
    CHECK(s.specific_force.y.value() == g0);
    CHECK(s.specific_force.z.value() == -1.0);
    CHECK(s.specific_force.x.value() == 0.02);
    REQUIRE(s.angular_rate.has_value());
    CHECK(s.angular_rate->y.value() == Approx(0.1).margin(1e-12));  // turning left about up
    CHECK_FALSE(s.attitude.has_value());
  }
  CHECK(trip.imu.front().t.value() == 0.0025);  // "2.500000000E-3"
  REQUIRE(trip.mag.size() == 10);
  CHECK(trip.mag[0].field.y.value() == Approx(-38.25e-6).epsilon(1e-12));
  REQUIRE(trip.gps.size() == 3);
  CHECK(trip.gps[1].t.value() == 0.25);
  CHECK(units::in_degrees(trip.gps[1].latitude) == Approx(50.77801).margin(1e-12));
  CHECK(trip.gps[1].speed->value() == 8.15);
  CHECK(units::in_degrees(*trip.gps[1].course) == Approx(349.0).margin(1e-12));
  CHECK(trip.gps[1].altitude->value() == 215.5);
  CHECK(trip.gps[1].horizontal_accuracy->value() == 4.5);
  // meta/time.csv read; on request the samples move to UNIX time.
  REQUIRE(r.time_events.size() == 2);
  CHECK(r.time_events[0].system_time_s == Approx(1714550400.123).margin(1e-6));
  CHECK_FALSE(r.system_time);
  io::phyphox::import_options o;
  o.system_time = true;
  const io::phyphox::import_result u = io::import_phyphox(phyphox_dir, o);
  CHECK(u.system_time);
  CHECK(u.trip.imu.front().t.value() == Approx(1714550400.123 + 0.0025).margin(1e-6));
  CHECK(u.trip.gps[1].t.value() == Approx(1714550400.123 + 0.25).margin(1e-6));
}

TEST_CASE("phyphox: separators, units and bad input", "[importers][phyphox]") {
  temp_dir dir("phyphox");
  for (const char* f : {"Accelerometer.csv", "Gyroscope.csv", "Magnetometer.csv", "Location.csv"})
    fs::copy_file(phyphox_dir / f, dir.path / f);
  const fs::path acc = dir.path / "Accelerometer.csv";
  const std::string good = read_file(phyphox_dir / "Accelerometer.csv");

  SECTION("tab and semicolon separators read the same") {
    for (char sep : {'\t', ';'}) {
      std::string s = good;
      std::replace(s.begin(), s.end(), ',', sep);
      write_file(acc, s);
      const io::trip_data t = io::import_phyphox(dir.path).trip;
      REQUIRE(t.imu.size() == 40);
      CHECK(t.imu[3].specific_force.y.value() == g0);
    }
  }
  SECTION("decimal comma is refused clearly") {
    std::string s = good;
    std::replace(s.begin(), s.end(), ',', ';');
    std::replace(s.begin(), s.end(), '.', ',');
    write_file(acc, s);
    const auto e = catch_io([&] { (void)io::import_phyphox(dir.path); });
    REQUIRE(e);
    CHECK(e->line() == 2);
    CHECK(e->message().find("decimal-comma") == 0);
  }
  SECTION("gyro in deg/s is converted, an unknown unit is fatal at its column") {
    std::string g = read_file(phyphox_dir / "Gyroscope.csv");
    const std::string header = g.substr(0, g.find('\n'));
    std::string deg = g;
    deg.replace(0, header.size(), "\"Time (s)\",\"X (\xC2\xB0/s)\",\"Y (\xC2\xB0/s)\",\"Z (\xC2\xB0/s)\"");
    write_file(dir.path / "Gyroscope.csv", deg);
    const io::trip_data t = io::import_phyphox(dir.path).trip;
    CHECK(t.imu[5].angular_rate->y.value() == Approx(0.1 * pi_v<double> / 180.0).epsilon(1e-12));
    std::string bad = g;
    bad.replace(0, header.size(), "\"Time (s)\",\"X (rad/s)\",\"Y (rpm)\",\"Z (rad/s)\"");
    write_file(dir.path / "Gyroscope.csv", bad);
    const auto e = catch_io([&] { (void)io::import_phyphox(dir.path); });
    REQUIRE(e);
    CHECK(e->line() == 1);
    CHECK(e->column() == 24);
    CHECK(e->message().find("unknown or inconsistent unit 'rpm'") == 0);
  }
  SECTION("missing columns and files") {
    write_file(acc, "\"Time (s)\",\"X (m/s^2)\",\"Y (m/s^2)\"\n1.0E0,1.0E0,2.0E0\n");
    auto e = catch_io([&] { (void)io::import_phyphox(dir.path); });
    REQUIRE(e);
    CHECK(e->file() == acc.string());
    CHECK(e->line() == 1);
    CHECK(e->message().find("missing column") == 0);
    fs::remove(acc);
    e = catch_io([&] { (void)io::import_phyphox(dir.path); });
    REQUIRE(e);
    CHECK(e->message().find("missing: a phyphox export needs Accelerometer.csv") == 0);
    write_file(acc, "");
    e = catch_io([&] { (void)io::import_phyphox(dir.path); });
    REQUIRE(e);
    CHECK(e->message().find("empty file") == 0);
  }
  SECTION("truncated row and NaN: counted") {
    std::vector<std::string> l = lines_of(good);
    l[4] = l[4].substr(0, 20);
    l[7] = "NaN" + l[7].substr(l[7].find(','));
    write_file(acc, join_lines(l));
    const io::trip_data t = io::import_phyphox(dir.path).trip;
    CHECK(t.stats.rejected_rows == 2);
    CHECK(t.stats.imu_samples == 38);
    REQUIRE(find_at(t.warnings, 5, "Accelerometer.csv"));
    CHECK(find_at(t.warnings, 5, "Accelerometer.csv")->kind == io::issue::wrong_field_count);
    REQUIRE(find_at(t.warnings, 8, "Accelerometer.csv"));
    CHECK(find_at(t.warnings, 8, "Accelerometer.csv")->kind == io::issue::non_finite);
    CHECK(find_at(t.warnings, 8, "Accelerometer.csv")->column == 1);
  }
  SECTION("random corruption never crashes") {
    fuzz_file(
        good, acc, [&] { (void)io::import_phyphox(dir.path); }, 100, 14);
    write_file(acc, good);
    fuzz_file(
        read_file(phyphox_dir / "Location.csv"), dir.path / "Location.csv", [&] { (void)io::import_phyphox(dir.path); },
        100, 15);
  }
}

// =============================================================================================
// GnssLogger
// =============================================================================================
TEST_CASE("GnssLogger: OrientationDeg -> attitude per Android getOrientation", "[importers][gnsslogger]") {
  // Synthetic: getOrientation() of the built rotation gives back the angles.
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 500; ++i) {
    const double yaw = 180.0 + 179.9 * u(rng), pitch = 89.0 * u(rng), roll = 179.9 * u(rng);
    const Eigen::Quaterniond q = io::gnsslogger::attitude_from_orientation_deg(yaw, roll, pitch);
    const std::array<double, 3> a = io::gnsslogger::android_orientation_angles(q.toRotationMatrix());
    const double d = pi_v<double> / 180.0;
    CHECK(wrap_pi(a[0] - yaw * d) == Approx(0.0).margin(1e-9));
    CHECK(a[1] == Approx(pitch * d).margin(1e-9));
    CHECK(a[2] == Approx(roll * d).margin(1e-9));
  }
  // Physical cases (world ENU-like): flat, azimuth 90: the top edge (y_S) points east.
  CHECK((io::gnsslogger::attitude_from_orientation_deg(90, 0, 0) * Eigen::Vector3d::UnitY() - Eigen::Vector3d::UnitX())
            .norm() < 1e-12);
  // Pitch +30: the top edge dips.
  CHECK((io::gnsslogger::attitude_from_orientation_deg(0, 0, 30) * Eigen::Vector3d::UnitY()).z() ==
        Approx(-0.5).margin(1e-12));
  // Roll +30: the right edge (x_S) dips (AOSP code, not its Javadoc).
  CHECK((io::gnsslogger::attitude_from_orientation_deg(0, 30, 0) * Eigen::Vector3d::UnitX()).z() ==
        Approx(-0.5).margin(1e-12));
  // At rest the up axis is the direction of the accelerometer (Android sign): getRotationMatrix's
  // rows are [H; M; A] with A = gravity / |gravity|.
  const Eigen::Vector3d up = up_of(io::gnsslogger::attitude_from_orientation_deg(245, 0, -2));
  CHECK(up.y() == Approx(std::sin(2.0 * pi_v<double> / 180.0)).margin(1e-12));
}

TEST_CASE("GnssLogger: real Pixel 4 log (v2 headers, no elapsedRealtimeNanos in Fix)", "[importers][gnsslogger]") {
  const io::gnsslogger::import_result r = io::import_gnsslogger(pixel4);
  const io::trip_data& trip = r.trip;
  INFO(warnings_of(trip.warnings));
  CHECK(r.version.find("Model: Pixel 4") != std::string::npos);
  CHECK(r.records.accel == 22);
  CHECK(r.records.gyro == 22);
  CHECK(r.records.mag == 7);
  CHECK(r.records.fix == 4);      // 5 Fix rows, one with a corrupt altitude
  CHECK(r.records.ignored == 1);  // the line ","
  CHECK_FALSE(r.uncalibrated_accel);
  // The corrupt NLP fix, line 88: '-29co.199999', rejected at the 'c'.
  CHECK(trip.stats.rejected_rows == 1);
  const io::diagnostic* bad = find_at(trip.warnings, 88);
  REQUIRE(bad);
  CHECK(bad->kind == io::issue::bad_number);
  CHECK(bad->column == 36);
  CHECK(bad->message.find("AltitudeMeters") != std::string::npos);
  // IMU on the boot clock; gravity ~9.8 (hand-held, upright: along +y).
  REQUIRE(trip.imu.size() == 22);
  CHECK(trip.imu.front().t.value() == 19637.940404074);
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const imu_sample& s : trip.imu) {
    mean += s.specific_force.si();
    CHECK(s.angular_rate.has_value());
  }
  mean /= static_cast<double>(trip.imu.size());
  CHECK(mean.norm() == Approx(9.8).margin(0.3));
  CHECK(mean.y() > 9.0);
  CHECK(trip.imu[0].specific_force.y.value() == Approx(10.1592455).margin(1e-6));
  CHECK(trip.mag.size() == 7);
  CHECK(trip.mag[0].field.x.value() == Approx(25.06863e-6).epsilon(1e-9));
  // Only GPS-provider fixes, mapped from UnixTimeMillis through the sensors' utcTimeMillis.
  REQUIRE(trip.gps.size() == 2);
  CHECK(r.clock == io::gnsslogger::fix_clock::sensor_clock_relation);
  CHECK(r.utc_minus_boot_s == Approx(1589494244.844 - 19637.939874074).margin(2e-3));
  CHECK(trip.gps[0].t.value() == Approx(1589494247.0 - r.utc_minus_boot_s).margin(1e-9));
  CHECK(trip.gps[0].t.value() > trip.imu.front().t.value());
  CHECK(trip.gps[0].t.value() - trip.imu.front().t.value() < 5.0);
  // Near the ground truth of the drive (Google Smartphone Decimeter Challenge 2020-05-14-US-MTV-1).
  for (const gps_fix& f : trip.gps)
    CHECK(distance_m(units::in_degrees(f.latitude), units::in_degrees(f.longitude), 37.4235759540, -122.0941320350) <
          5.0);
  CHECK(trip.gps[0].altitude->value() == Approx(-32.830566).margin(1e-9));
  CHECK(trip.gps[0].horizontal_accuracy->value() == Approx(3.790092).margin(1e-9));
}

TEST_CASE("GnssLogger: real Pixel 7 log (v3, uncalibrated sensors only, OrientationDeg)", "[importers][gnsslogger]") {
  const io::gnsslogger::import_result r = io::import_gnsslogger(pixel7);
  const io::trip_data& trip = r.trip;
  INFO(warnings_of(trip.warnings));
  CHECK(r.version.find("Model: Pixel 7") != std::string::npos);
  CHECK(trip.stats.rejected_rows == 0);
  CHECK(r.records.accel == 0);
  CHECK(r.records.uncal_accel == 10);
  CHECK(r.records.uncal_gyro == 10);
  CHECK(r.records.orientation == 10);
  CHECK(r.records.fix == 243);
  CHECK(r.uncalibrated_accel);
  CHECK(r.uncalibrated_gyro);
  REQUIRE(trip.imu.size() == 10);
  // UncalAccel minus its bias.
  CHECK(trip.imu[0].specific_force.x.value() == Approx(0.15553348 - 0.065623306).margin(1e-9));
  double mean_norm = 0.0;
  std::vector<double> angles;
  for (const imu_sample& s : trip.imu) {
    mean_norm += s.specific_force.si().norm() / 10.0;
    REQUIRE(s.attitude.has_value());
    angles.push_back(angle_deg(up_of(*s.attitude), s.specific_force.si()));
  }
  CHECK(mean_norm == Approx(9.8).margin(1.0));  // driving: a sample every ~56 s
  // The attitude's up axis follows gravity (driving accelerations and whole-degree rounding).
  std::sort(angles.begin(), angles.end());
  CHECK(angles[angles.size() / 2] < 8.0);
  CHECK(angles.back() < 15.0);
  // 94 GPS fixes (95 FLP and 54 NLP not imported), on their own elapsedRealtimeNanos.
  REQUIRE(trip.gps.size() == 94);
  CHECK(r.clock == io::gnsslogger::fix_clock::elapsed_realtime);
  CHECK(trip.gps[0].t.value() == Approx(16124.559129).margin(1e-9));
  // The phone's wall clock and the GNSS clock relation disagree by ~0.47 s on this log.
  CHECK(r.sensor_utc_minus_boot_s - r.gnss_utc_minus_boot_s == Approx(0.477).margin(0.01));
  // Near Stanford, where the log was recorded (gnss_lib_py, Stanford NAV Lab).
  for (const gps_fix& f : trip.gps)
    CHECK(distance_m(units::in_degrees(f.latitude), units::in_degrees(f.longitude), 37.4265, -122.1737) < 2000.0);
  CHECK_FALSE(trip.gps[0].course.has_value());  // empty BearingDegrees
}

TEST_CASE("GnssLogger: all_sensors (Pixel 7 at rest): attitude up axis = gravity direction",
          "[importers][gnsslogger]") {
  const io::gnsslogger::import_result r = io::import_gnsslogger(all_sensors);
  INFO(warnings_of(r.trip.warnings));
  CHECK(r.trip.stats.rejected_rows == 0);
  REQUIRE(r.trip.imu.size() == 1);  // Accel preferred over UncalAccel
  CHECK_FALSE(r.uncalibrated_accel);
  const imu_sample& s = r.trip.imu[0];
  CHECK(s.specific_force.z.value() == Approx(9.886545).margin(1e-9));
  REQUIRE(s.attitude.has_value());
  // yaw 245, roll 0, pitch -2 (whole degrees) vs the accelerometer: within the rounding.
  CHECK(angle_deg(up_of(*s.attitude), s.specific_force.si()) < 1.5);
  REQUIRE(r.trip.mag.size() == 1);
  CHECK(r.trip.mag[0].field.z.value() == Approx(-147.3638e-6).epsilon(1e-9));
}

TEST_CASE("GnssLogger: fields by header name, documented order without one, bad input", "[importers][gnsslogger]") {
  temp_dir dir("gnss");
  const fs::path file = dir.path / "gnss_log.txt";
  SECTION("header fields in another order") {
    write_file(file,
               "# Header Description:\n"
               "# Accel,AccelZMps2,elapsedRealtimeNanos,AccelYMps2,utcTimeMillis,AccelXMps2\n"
               "# OrientationDeg,pitchDeg,utcTimeMillis,rollDeg,elapsedRealtimeNanos,yawDeg\n"
               "Accel,9.5,1000000000,1.0,1700000000000,0.5\n"
               "OrientationDeg,10.0,1700000000000,20.0,1000000000,30.0\n"
               "Accel,9.6,1010000000,1.1,1700000000010,0.6\n");
    const io::gnsslogger::import_result r = io::import_gnsslogger(file);
    INFO(warnings_of(r.trip.warnings));
    REQUIRE(r.trip.imu.size() == 2);
    CHECK(r.trip.imu[0].specific_force.si() == Eigen::Vector3d(0.5, 1.0, 9.5));
    CHECK(r.trip.imu[1].t.value() == 1.01);
    REQUIRE(r.trip.imu[0].attitude.has_value());
    const std::array<double, 3> a =
        io::gnsslogger::android_orientation_angles(r.trip.imu[0].attitude->toRotationMatrix());
    CHECK(a[0] * 180.0 / pi_v<double> == Approx(30.0).margin(1e-9));  // yaw
    CHECK(a[1] * 180.0 / pi_v<double> == Approx(10.0).margin(1e-9));  // pitch
    CHECK(a[2] * 180.0 / pi_v<double> == Approx(20.0).margin(1e-9));  // roll
  }
  SECTION("no header lines: documented (v3) order") {
    write_file(file,
               "#\n"
               "Accel,1700000000000,1000000000,0.1,0.2,9.8\n"
               "Fix,GPS,37.5,-122.1,10.0,5.0,3.0,45.0,1700000000500,,,1500000000,4.0,0,,,\n");
    const io::gnsslogger::import_result r = io::import_gnsslogger(file);
    REQUIRE(r.trip.imu.size() == 1);
    CHECK(r.trip.imu[0].specific_force.z.value() == 9.8);
    REQUIRE(r.trip.gps.size() == 1);
    CHECK(r.trip.gps[0].t.value() == 1.5);
    CHECK(r.trip.gps[0].speed->value() == 5.0);
    CHECK(units::in_degrees(*r.trip.gps[0].course) == Approx(45.0).margin(1e-12));
  }
  SECTION("a header without a needed field is fatal at its line") {
    write_file(file, "#\n# Accel,utcTimeMillis,elapsedRealtimeNanos,AccelXMps2,AccelYMps2\nAccel,1,2,3,4\n");
    const auto e = catch_io([&] { (void)io::import_gnsslogger(file); });
    REQUIRE(e);
    CHECK(e->line() == 2);
    CHECK(e->column() == 1);
    CHECK(e->message().find("no field 'AccelZMps2'") != std::string::npos);
  }
  SECTION("empty file, no accelerometer") {
    write_file(file, "");
    auto e = catch_io([&] { (void)io::import_gnsslogger(file); });
    REQUIRE(e);
    CHECK(e->message().find("empty file") == 0);
    write_file(file, "# Fix,Provider,LatitudeDegrees,LongitudeDegrees,UnixTimeMillis\nFix,GPS,1,2,3\n");
    e = catch_io([&] { (void)io::import_gnsslogger(file); });
    REQUIRE(e);
    CHECK(e->message().find("no accelerometer record") == 0);
  }
  SECTION("truncated record, NaN, time going back: counted with positions") {
    std::vector<std::string> l = lines_of(read_file(pixel4));
    // Lines 22, 25 and 29 are Accel records.
    for (std::size_t i : {21u, 24u, 28u}) REQUIRE(l[i].rfind("Accel,", 0) == 0);
    l[21] = l[21].substr(0, l[21].rfind(','));              // one field short
    l[24] = l[24].substr(0, l[24].rfind(',') + 1) + "nan";  // z = NaN
    const std::vector<std::string> f = split(l[28]);
    l[28] = f[0] + "," + f[1] + ",19637000000000," + f[3] + "," + f[4] + "," + f[5];  // back in time
    write_file(file, join_lines(l));
    const io::gnsslogger::import_result r = io::import_gnsslogger(file);
    INFO(warnings_of(r.trip.warnings));
    CHECK(r.trip.stats.rejected_rows == 4);  // 3 + the corrupt fix
    CHECK(r.trip.imu.size() == 19);
    REQUIRE(find_at(r.trip.warnings, 22));
    CHECK(find_at(r.trip.warnings, 22)->kind == io::issue::wrong_field_count);
    REQUIRE(find_at(r.trip.warnings, 25));
    CHECK(find_at(r.trip.warnings, 25)->kind == io::issue::non_finite);
    CHECK(find_at(r.trip.warnings, 25)->column == l[24].rfind(',') + 2);
    REQUIRE(find_at(r.trip.warnings, 29));
    CHECK(find_at(r.trip.warnings, 29)->kind == io::issue::time_not_increasing);
  }
  SECTION("random corruption never crashes") {
    fuzz_file(
        read_file(pixel4), file, [&] { (void)io::import_gnsslogger(file); }, 200, 16);
  }
}

// =============================================================================================
// Formats, detection, import_log
// =============================================================================================
TEST_CASE("parse_format and name", "[importers][formats]") {
  using io::log_format;
  CHECK(io::parse_format("trip") == log_format::trip);
  CHECK(io::parse_format("comma2k19") == log_format::comma2k19);
  CHECK(io::parse_format("sensorlog") == log_format::sensorlog);
  CHECK(io::parse_format("sensorlogger") == log_format::sensor_logger);
  CHECK(io::parse_format("Sensor_Logger") == log_format::sensor_logger);
  CHECK(io::parse_format("phyphox") == log_format::phyphox);
  CHECK(io::parse_format("GnssLogger") == log_format::gnsslogger);
  CHECK_FALSE(io::parse_format("csv"));
  CHECK_FALSE(io::parse_format(""));
  for (log_format f : {log_format::trip, log_format::comma2k19, log_format::sensorlog, log_format::sensor_logger,
                       log_format::phyphox, log_format::gnsslogger})
    CHECK(io::parse_format(io::name(f)) == f);
}

TEST_CASE("detect_format on each format, nothing when ambiguous", "[importers][formats]") {
  using io::log_format;
  CHECK(io::detect_format(sensorlog_flat) == log_format::sensorlog);
  CHECK(io::detect_format(sensorlog_landscape) == log_format::sensorlog);
  CHECK(io::detect_format(logger_android) == log_format::sensor_logger);
  CHECK(io::detect_format(logger_ios) == log_format::sensor_logger);
  CHECK(io::detect_format(phyphox_dir) == log_format::phyphox);
  CHECK(io::detect_format(pixel4) == log_format::gnsslogger);
  CHECK(io::detect_format(pixel7) == log_format::gnsslogger);
  CHECK(io::detect_format(all_sensors) == log_format::gnsslogger);
  const fs::path segment = fs::path(AUTOCAL_TEST_DATA_DIR) / ".." / ".." / "examples" / "data" / "comma2k19-segment";
  if (fs::exists(segment)) CHECK(io::detect_format(segment) == log_format::comma2k19);
  temp_dir dir("detect");
  io::write_trip(dir.path / "trip", io::import_sensorlog(sensorlog_flat).trip);
  CHECK(io::detect_format(dir.path / "trip") == log_format::trip);
  // Not unambiguous: nothing.
  CHECK_FALSE(io::detect_format(dir.path / "does-not-exist"));
  CHECK_FALSE(io::detect_format(dir.path));                       // a directory of nothing known
  CHECK_FALSE(io::detect_format(dir.path / "trip" / "imu.csv"));  // a trip's file alone
  CHECK_FALSE(io::detect_format(data_dir / "gnsslogger" / "LICENSE_gnss_lib_py"));
  write_file(dir.path / "x.txt", "# just a comment\nAcceleration,1,2\n");
  CHECK_FALSE(io::detect_format(dir.path / "x.txt"));
  fs::create_directories(dir.path / "sl");
  fs::copy_file(logger_android / "TotalAcceleration.csv", dir.path / "sl" / "TotalAcceleration.csv");
  CHECK_FALSE(io::detect_format(dir.path / "sl"));  // without Metadata.csv it could be anything
  fs::create_directories(dir.path / "ph");
  write_file(dir.path / "ph" / "Accelerometer.csv", "time,x,y,z\n");
  CHECK_FALSE(io::detect_format(dir.path / "ph"));  // not phyphox's quoted header
}

TEST_CASE("import_log dispatches, merges warnings, and write_trip -> read_trip keeps the samples",
          "[importers][formats]") {
  temp_dir dir("import_log");
  for (const fs::path& p : {sensorlog_flat, fs::path(logger_android), fs::path(phyphox_dir), pixel4}) {
    INFO(p.string());
    const std::optional<io::log_format> f = io::detect_format(p);
    REQUIRE(f);
    io::diagnostics sink;
    const io::trip_data trip = io::import_log(*f, p, sink);
    CHECK(sink.total() == trip.warnings.total());
    CHECK(sink.rejected_rows() == trip.stats.rejected_rows);
    const fs::path out = dir.path / std::string(io::name(*f));
    io::write_trip(out, trip);
    const io::trip_data back = io::import_log(io::log_format::trip, out, sink);
    CHECK(back.warnings.empty());
    CHECK(back.stats.imu_samples == trip.stats.imu_samples);
    CHECK(back.stats.gps_fixes == trip.stats.gps_fixes);
    CHECK(back.stats.mag_samples == trip.stats.mag_samples);
    REQUIRE(back.imu.size() == trip.imu.size());
    CHECK(back.imu.back().specific_force.si() == trip.imu.back().specific_force.si());
    CHECK(back.imu.back().t.value() == trip.imu.back().t.value());
  }
  io::diagnostics sink;
  CHECK(catch_io([&] { (void)io::import_log(io::log_format::phyphox, sensorlog_flat, sink); }));
  CHECK(catch_io([&] { (void)io::import_log(io::log_format::gnsslogger, logger_android, sink); }));
  CHECK(catch_io([&] { (void)io::import_log(io::log_format::sensorlog, pixel4, sink); }));
}

// =============================================================================================
// Time order in every importer: one absurd time costs its own row (detail/time_order.hpp, the
// trip reader's rule), in each stream of each format. The oracle is the rows written: each row
// carries an id in one of its values, and the import must give back exactly the clean rows'
// times and ids, with the bad row rejected, counted and named by file and line.
// =============================================================================================
namespace {

/// One row of a stream as written: its time in the file's unit and the id it carries.
struct stream_row {
  double t = 0.0;
  long id = 0;
};

/// The times (s, as the trip gets them) and ids of a stream's imported samples, and the trip.
struct stream_import {
  io::trip_data trip;
  std::vector<double> t;
  std::vector<long> id;
};

/// A stream of an importer's input: how to write its rows (the format's other streams clean),
/// how to import them back, where its row k is, its time unit.
struct stream_case {
  std::string name;
  std::function<void(const std::vector<stream_row>&)> write;
  std::function<stream_import()> import;
  std::function<std::size_t(std::size_t)> line_of;  ///< the line of written row k
  std::string file_end;                             ///< the end of the file's name in warnings
  double unit = 1.0;                                ///< seconds per unit of the written time
  double t0 = 0.0, dt = 0.01;                       ///< clean times: t0 + dt k (file units)
  double time_margin = 0.0;                         ///< 0: times compare exactly
};

/// A time as written: an integral value below 2^63 as the exact integer (epoch nanoseconds are
/// logged that way), anything else with 17 significant digits.
std::string time_text(double t) {
  char buf[64];
  if (t == std::floor(t) && std::abs(t) < 9.2e18)
    std::snprintf(buf, sizeof buf, "%.0f", t);
  else
    std::snprintf(buf, sizeof buf, "%.17g", t);
  return buf;
}
std::string text17(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

/// Clean rows: n rows at t0 + dt k with ids 0..n-1.
std::vector<stream_row> clean_rows(const stream_case& c, std::size_t n) {
  std::vector<stream_row> r;
  for (std::size_t k = 0; k < n; ++k) r.push_back({c.t0 + c.dt * static_cast<double>(k), static_cast<long>(k)});
  return r;
}

void check_same_rows(const stream_case& c, const stream_import& got, const std::vector<stream_row>& rows) {
  std::vector<long> ids;
  for (const stream_row& r : rows) ids.push_back(r.id);
  CHECK(got.id == ids);
  REQUIRE(got.t.size() == rows.size());
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const double want = rows[k].t * c.unit;
    if (c.time_margin == 0.0)
      CHECK(got.t[k] == want);
    else
      CHECK(got.t[k] == Approx(want).margin(c.time_margin));
  }
}

/// The rule on one stream: an isolated absurd time at the start, the second row, the middle or
/// the end, far (1e300) or a jump of years, is rejected alone; a row going back is rejected
/// alone; genuine gaps (minutes, an hour at the end) are kept with their warning.
void check_time_rule(const stream_case& c) {
  INFO(c.name);
  const std::size_t n = 40;
  const std::vector<stream_row> clean = clean_rows(c, n);
  c.write(clean);
  {
    const stream_import r = c.import();
    INFO(warnings_of(r.trip.warnings));
    CHECK(r.trip.stats.rejected_rows == 0);
    check_same_rows(c, r, clean);
  }
  for (std::size_t at : {std::size_t(0), std::size_t(1), n / 2, n}) {
    for (double bad : {1e300, c.t0 + 1e8 / c.unit}) {
      INFO("absurd time " << bad << " written as row " << at);
      std::vector<stream_row> rows = clean;
      rows.insert(rows.begin() + static_cast<long>(at), stream_row{bad, 999});
      c.write(rows);
      const stream_import r = c.import();
      INFO(warnings_of(r.trip.warnings));
      check_same_rows(c, r, clean);
      CHECK(r.trip.stats.rejected_rows == 1);
      CHECK(r.trip.warnings.count(io::issue::out_of_range) == 1);
      CHECK(r.trip.warnings.count(io::issue::time_not_increasing) == 0);
      const io::diagnostic* m = find_at(r.trip.warnings, c.line_of(at), c.file_end);
      REQUIRE(m != nullptr);
      CHECK(m->kind == io::issue::out_of_range);
      CHECK(m->message.find("outlier") != std::string::npos);
      CHECK(m->to_string().find(":" + std::to_string(c.line_of(at)) + ":") != std::string::npos);
    }
  }
  for (std::size_t at : {std::size_t(1), std::size_t(2), n / 2}) {
    INFO("a row going back 5 s written as row " << at);
    std::vector<stream_row> rows = clean;
    rows.insert(rows.begin() + static_cast<long>(at), stream_row{clean[at - 1].t - 5.0 / c.unit, 999});
    c.write(rows);
    const stream_import r = c.import();
    INFO(warnings_of(r.trip.warnings));
    check_same_rows(c, r, clean);
    CHECK(r.trip.stats.rejected_rows == 1);
    CHECK(r.trip.warnings.count(io::issue::time_not_increasing) == 1);
    const io::diagnostic* m = find_at(r.trip.warnings, c.line_of(at), c.file_end);
    REQUIRE(m != nullptr);
    CHECK(m->kind == io::issue::time_not_increasing);
    CHECK(m->message.find("backwards") != std::string::npos);
  }
  {
    INFO("genuine gaps: 5 minutes without data, then a last row an hour later");
    std::vector<stream_row> rows = clean;
    for (std::size_t k = 0; k < 10; ++k)
      rows.push_back({clean.back().t + (300.0 + 0.01 * static_cast<double>(k)) / c.unit, static_cast<long>(n + k)});
    rows.push_back({rows.back().t + 3600.0 / c.unit, static_cast<long>(n + 10)});
    c.write(rows);
    const stream_import r = c.import();
    INFO(warnings_of(r.trip.warnings));
    check_same_rows(c, r, rows);
    CHECK(r.trip.stats.rejected_rows == 0);
    CHECK(r.trip.warnings.count(io::issue::time_gap) == 2);
  }
}

long id_of(double v, double scale) { return std::lround(v / scale); }

// -- phyphox: Accelerometer.csv, Magnetometer.csv, Location.csv (experiment time, s) ------------
std::vector<stream_case> phyphox_cases(const fs::path& dir) {
  auto write = [dir](int which, const std::vector<stream_row>& rows) {
    std::string acc = "\"Time (s)\",\"X (m/s^2)\",\"Y (m/s^2)\",\"Z (m/s^2)\"\n";
    std::string mag = "\"Time (s)\",\"X (\xC2\xB5T)\",\"Y (\xC2\xB5T)\",\"Z (\xC2\xB5T)\"\n";
    std::string loc = "\"Time (s)\",\"Latitude (\xC2\xB0)\",\"Longitude (\xC2\xB0)\"\n";
    for (std::size_t k = 0; k < 40; ++k) {
      const double t = 10.0 + 0.01 * static_cast<double>(k);
      if (which != 0) acc += text17(t) + "," + std::to_string(k) + ",9.8,0.2\n";
      if (which != 1) mag += text17(t) + "," + std::to_string(k) + ",-38,-22\n";
      if (which != 2) loc += text17(10.0 + static_cast<double>(k)) + ",50.1,6.1\n";
    }
    for (const stream_row& r : rows) {
      const std::string t = time_text(r.t);
      if (which == 0) acc += t + "," + std::to_string(r.id) + ",9.8,0.2\n";
      if (which == 1) mag += t + "," + std::to_string(r.id) + ",-38,-22\n";
      if (which == 2) loc += t + "," + text17(50.0 + 1e-4 * static_cast<double>(r.id)) + ",6.1\n";
    }
    write_file(dir / "Accelerometer.csv", acc);
    write_file(dir / "Magnetometer.csv", mag);
    write_file(dir / "Location.csv", loc);
  };
  auto import = [dir](int which) {
    stream_import out;
    out.trip = io::import_phyphox(dir).trip;
    if (which == 0)
      for (const imu_sample& s : out.trip.imu)
        out.t.push_back(s.t.value()), out.id.push_back(id_of(s.specific_force.x.value(), 1.0));
    if (which == 1)
      for (const magnetometer_sample& s : out.trip.mag)
        out.t.push_back(s.t.value()), out.id.push_back(id_of(s.field.x.value(), 1e-6));
    if (which == 2)
      for (const gps_fix& f : out.trip.gps)
        out.t.push_back(f.t.value()), out.id.push_back(id_of(units::in_degrees(f.latitude) - 50.0, 1e-4));
    return out;
  };
  std::vector<stream_case> cases;
  const char* files[] = {"Accelerometer.csv", "Magnetometer.csv", "Location.csv"};
  for (int which = 0; which < 3; ++which) {
    stream_case c;
    c.name = std::string("phyphox ") + files[which];
    c.write = [write, which](const std::vector<stream_row>& rows) { write(which, rows); };
    c.import = [import, which] { return import(which); };
    c.line_of = [](std::size_t k) { return k + 2; };
    c.file_end = files[which];
    c.t0 = 20.0;
    c.dt = which == 2 ? 1.0 : 0.02;
    cases.push_back(c);
  }
  return cases;
}

// -- Sensor Logger: TotalAcceleration.csv, Magnetometer.csv, Location.csv (epoch ns) ------------
std::vector<stream_case> sensor_logger_cases(const fs::path& dir) {
  auto write = [dir](int which, const std::vector<stream_row>& rows) {
    const std::string axis = "time,seconds_elapsed,z,y,x\n";
    std::string acc = axis, mag = axis, loc = "time,seconds_elapsed,longitude,latitude\n";
    const double t0 = 1.7e18;
    for (std::size_t k = 0; k < 40; ++k) {
      const double kk = static_cast<double>(k);
      if (which != 0) acc += time_text(t0 + 1e7 * kk) + ",0,9.8,0.1," + std::to_string(k) + "\n";
      if (which != 1) mag += time_text(t0 + 2e7 * kk) + ",0,-41,-20," + std::to_string(k) + "\n";
      if (which != 2) loc += time_text(t0 + 1e9 * kk) + ",0,-3.7,40.4\n";
    }
    for (const stream_row& r : rows) {
      const std::string t = time_text(r.t);
      if (which == 0) acc += t + ",0,9.8,0.1," + std::to_string(r.id) + "\n";
      if (which == 1) mag += t + ",0,-41,-20," + std::to_string(r.id) + "\n";
      if (which == 2) loc += t + ",0,-3.7," + text17(40.0 + 1e-4 * static_cast<double>(r.id)) + "\n";
    }
    write_file(dir / "TotalAcceleration.csv", acc);
    write_file(dir / "Magnetometer.csv", mag);
    write_file(dir / "Location.csv", loc);
    write_file(dir / "Metadata.csv", "platform,standardisation\nandroid,false\n");
  };
  auto import = [dir](int which) {
    stream_import out;
    out.trip = io::import_sensor_logger(dir).trip;
    if (which == 0)
      for (const imu_sample& s : out.trip.imu)
        out.t.push_back(s.t.value()), out.id.push_back(id_of(s.specific_force.x.value(), 1.0));
    if (which == 1)
      for (const magnetometer_sample& s : out.trip.mag)
        out.t.push_back(s.t.value()), out.id.push_back(id_of(s.field.x.value(), 1e-6));
    if (which == 2)
      for (const gps_fix& f : out.trip.gps)
        out.t.push_back(f.t.value()), out.id.push_back(id_of(units::in_degrees(f.latitude) - 40.0, 1e-4));
    return out;
  };
  std::vector<stream_case> cases;
  const char* files[] = {"TotalAcceleration.csv", "Magnetometer.csv", "Location.csv"};
  for (int which = 0; which < 3; ++which) {
    stream_case c;
    c.name = std::string("Sensor Logger ") + files[which];
    c.write = [write, which](const std::vector<stream_row>& rows) { write(which, rows); };
    c.import = [import, which] { return import(which); };
    c.line_of = [](std::size_t k) { return k + 2; };
    c.file_end = files[which];
    c.unit = 1e-9;
    c.t0 = 1.7e18 + 5e9;
    c.dt = which == 2 ? 1e9 : 2e7;
    cases.push_back(c);
  }
  return cases;
}

// -- SensorLog: one wide CSV; the accelerometer, magnetometer and location times in their own
// columns of each row (uptime s; the fixes' UNIX s mapped onto it) --------------------------------
std::vector<stream_case> sensorlog_cases(const fs::path& file) {
  auto write = [file](int which, const std::vector<stream_row>& rows) {
    std::string csv =
        "accelerometerTimestamp_sinceReboot(s),accelerometerAccelerationX(G),accelerometerAccelerationY(G),"
        "accelerometerAccelerationZ(G),magnetometerTimestamp_sinceReboot(s),magnetometerX(\xC2\xB5T),"
        "magnetometerY(\xC2\xB5T),magnetometerZ(\xC2\xB5T),locationTimestamp_since1970(s),locationLatitude(WGS84),"
        "locationLongitude(WGS84)\n";
    for (std::size_t k = 0; k < rows.size(); ++k) {
      const double clean_t = 1000.0 + 0.01 * static_cast<double>(k);
      const std::string t = time_text(rows[k].t), id = std::to_string(rows[k].id);
      const double ax = which == 0 ? 0.001 * static_cast<double>(rows[k].id) : 0.0;
      csv += (which == 0 ? t : text17(clean_t)) + "," + text17(ax) + ",0,-1,";
      csv += which == 1 ? t + "," + id + ",2,3," : ",,,,";
      csv += which == 2 ? t + "," + text17(48.0 + 1e-4 * static_cast<double>(rows[k].id)) + ",9.1\n" : ",,\n";
    }
    write_file(file, csv);
  };
  auto import = [file](int which) {
    stream_import out;
    const io::sensorlog::import_result r = io::import_sensorlog(file);
    out.trip = r.trip;
    if (which == 0)
      for (const imu_sample& s : out.trip.imu)
        out.t.push_back(s.t.value()), out.id.push_back(id_of(-s.specific_force.x.value(), 0.001 * g0));
    if (which == 1)
      for (const magnetometer_sample& s : out.trip.mag)
        out.t.push_back(s.t.value()), out.id.push_back(id_of(s.field.x.value(), 1e-6));
    if (which == 2)  // back onto the UNIX times written, through the clock relation reported
      for (const gps_fix& f : out.trip.gps)
        out.t.push_back(f.t.value() + r.wall_minus_uptime_s),
            out.id.push_back(id_of(units::in_degrees(f.latitude) - 48.0, 1e-4));
    return out;
  };
  std::vector<stream_case> cases;
  const char* streams[] = {"accelerometer", "magnetometer", "location"};
  for (int which = 0; which < 3; ++which) {
    stream_case c;
    c.name = std::string("SensorLog ") + streams[which] + " time";
    c.write = [write, which](const std::vector<stream_row>& rows) { write(which, rows); };
    c.import = [import, which] { return import(which); };
    c.line_of = [](std::size_t k) { return k + 2; };
    c.file_end = file.filename().string();
    c.t0 = which == 2 ? 1.7e9 : 1000.0;
    c.dt = which == 2 ? 1.0 : 0.01;
    if (which == 2) c.time_margin = 1e-6;  // mapped onto the uptime clock and back
    cases.push_back(c);
  }
  return cases;
}

// -- GnssLogger: Accel, Mag and Fix records (elapsedRealtimeNanos, v3 field order) --------------
std::vector<stream_case> gnsslogger_cases(const fs::path& file) {
  auto write = [file](int which, const std::vector<stream_row>& rows) {
    std::string log = "# Version: v3.0.0.1 Platform: 13 Manufacturer: Google Model: Pixel 7\n#\n";
    auto record = [&](int kind, double ern, long id) {
      const std::string t = time_text(ern), i = std::to_string(id);
      if (kind == 0) log += "Accel,1700000000000," + t + "," + i + ",0.2,9.8\n";
      if (kind == 1) log += "Mag,1700000000000," + t + "," + i + ",2,3\n";
      if (kind == 2)
        log += "Fix,GPS," + text17(37.0 + 1e-4 * static_cast<double>(id)) +
               ",-122.1,10.0,5.0,3.0,45.0,1700000000500,,," + t + ",4.0,0,,,\n";
    };
    if (which != 0)  // the accelerometer records, clean, ahead of the stream under test
      for (long k = 0; k < 40; ++k) record(0, 100e9 + 1e7 * static_cast<double>(k), k);
    for (const stream_row& r : rows) record(which, r.t, r.id);
    write_file(file, log);
  };
  auto import = [file](int which) {
    stream_import out;
    out.trip = io::import_gnsslogger(file).trip;
    if (which == 0)
      for (const imu_sample& s : out.trip.imu)
        out.t.push_back(s.t.value()), out.id.push_back(id_of(s.specific_force.x.value(), 1.0));
    if (which == 1)
      for (const magnetometer_sample& s : out.trip.mag)
        out.t.push_back(s.t.value()), out.id.push_back(id_of(s.field.x.value(), 1e-6));
    if (which == 2)
      for (const gps_fix& f : out.trip.gps)
        out.t.push_back(f.t.value()), out.id.push_back(id_of(units::in_degrees(f.latitude) - 37.0, 1e-4));
    return out;
  };
  std::vector<stream_case> cases;
  const char* types[] = {"Accel", "Mag", "Fix"};
  for (int which = 0; which < 3; ++which) {
    stream_case c;
    c.name = std::string("GnssLogger ") + types[which] + " records";
    c.write = [write, which](const std::vector<stream_row>& rows) { write(which, rows); };
    c.import = [import, which] { return import(which); };
    c.line_of = [which](std::size_t k) { return k + 3 + (which == 0 ? 0 : 40); };
    c.file_end = file.filename().string();
    c.unit = 1e-9;
    c.t0 = 100e9;
    c.dt = which == 2 ? 1e9 : 1e7;
    cases.push_back(c);
  }
  return cases;
}

// -- comma2k19: accelerometer, magnetometer and GNSS arrays (.npy, boot clock s) ---------------
void put_f8(std::string& out, double d) {
  std::uint64_t u;
  std::memcpy(&u, &d, 8);
  for (int k = 0; k < 8; ++k) out += static_cast<char>((u >> (8 * k)) & 0xFF);
}
/// A little-endian float64 C-ordered .npy array of `rows` x `cols` (1-D when cols == 0).
std::string npy_array(const std::vector<double>& v, std::size_t cols) {
  const std::size_t rows = cols == 0 ? v.size() : v.size() / cols;
  const std::string shape =
      cols == 0 ? "(" + std::to_string(rows) + ",)" : "(" + std::to_string(rows) + ", " + std::to_string(cols) + ")";
  const std::string dict = "{'descr': '<f8', 'fortran_order': False, 'shape': " + shape + ", }";
  std::size_t len = dict.size() + 1;
  while ((10 + len) % 64 != 0) ++len;
  std::string out = "\x93NUMPY";
  out += static_cast<char>(1);
  out += static_cast<char>(0);
  out += static_cast<char>(len & 0xFF);
  out += static_cast<char>(len >> 8);
  out += dict + std::string(len - dict.size() - 1, ' ') + "\n";
  for (double d : v) put_f8(out, d);
  return out;
}

std::vector<stream_case> comma2k19_cases(const fs::path& dir) {
  const fs::path acc = dir / "processed_log" / "IMU" / "accelerometer",
                 mag = dir / "processed_log" / "IMU" / "magnetometer",
                 gnss = dir / "processed_log" / "GNSS" / "live_gnss_ublox";
  for (const fs::path& p : {acc, mag, gnss}) fs::create_directories(p);
  auto write = [acc, mag, gnss](int which, const std::vector<stream_row>& rows) {
    std::vector<double> t[3], v[3];
    for (int s = 0; s < 3; ++s) {
      std::vector<stream_row> use = rows;
      if (s != which) {
        use.clear();
        for (long k = 0; k < 40; ++k) use.push_back({100.0 + (s == 2 ? 0.1 : 0.01) * static_cast<double>(k), k});
      }
      for (const stream_row& r : use) {
        t[s].push_back(r.t);
        const double id = static_cast<double>(r.id);
        if (s == 0) v[s].insert(v[s].end(), {0.1, 0.2, id});  // D = [forward, right, down]: x_S = -down
        if (s == 1) v[s].insert(v[s].end(), {1.0, 2.0, id});
        if (s == 2) v[s].insert(v[s].end(), {37.0 + 1e-4 * id, -122.4, 5.0, 1.5e12 + 100.0 * id, 10.0, 45.0});
      }
    }
    write_file(acc / "t", npy_array(t[0], 0));
    write_file(acc / "value", npy_array(v[0], 3));
    write_file(mag / "t", npy_array(t[1], 0));
    write_file(mag / "value", npy_array(v[1], 3));
    write_file(gnss / "t", npy_array(t[2], 0));
    write_file(gnss / "value", npy_array(v[2], 6));
  };
  auto import = [dir](int which) {
    stream_import out;
    io::comma2k19::import_options o;
    o.gnss = io::comma2k19::gnss_time::log_time;  // the fixes at their `t` (no global_pose here)
    out.trip = io::import_comma2k19(dir, o).trip;
    if (which == 0)
      for (const imu_sample& s : out.trip.imu)
        out.t.push_back(s.t.value()), out.id.push_back(id_of(-s.specific_force.x.value(), 1.0));
    if (which == 1)
      for (const magnetometer_sample& s : out.trip.mag)
        out.t.push_back(s.t.value()), out.id.push_back(id_of(-s.field.x.value(), 1e-6));
    if (which == 2)
      for (const gps_fix& f : out.trip.gps)
        out.t.push_back(f.t.value()), out.id.push_back(id_of(units::in_degrees(f.latitude) - 37.0, 1e-4));
    return out;
  };
  std::vector<stream_case> cases;
  const char* files[] = {"accelerometer/t", "magnetometer/t", "live_gnss_ublox/t"};
  for (int which = 0; which < 3; ++which) {
    stream_case c;
    c.name = std::string("comma2k19 ") + files[which];
    c.write = [write, which](const std::vector<stream_row>& rows) { write(which, rows); };
    c.import = [import, which] { return import(which); };
    c.line_of = [](std::size_t k) { return k + 1; };  // the array row, 1-based
    c.file_end = files[which];
    c.t0 = 200.0;
    c.dt = which == 2 ? 0.1 : 0.01;
    cases.push_back(c);
  }
  return cases;
}

}  // namespace

TEST_CASE("phyphox: one absurd time costs its own row, in every file", "[importers][phyphox][time]") {
  temp_dir dir("phyphox_time");
  for (const stream_case& c : phyphox_cases(dir.path)) check_time_rule(c);
}

TEST_CASE("Sensor Logger: one absurd time costs its own row, in every file", "[importers][sensor_logger][time]") {
  temp_dir dir("sl_time");
  for (const stream_case& c : sensor_logger_cases(dir.path)) check_time_rule(c);
}

TEST_CASE("SensorLog: one absurd time costs its own row, in each of the row's clocks", "[importers][sensorlog][time]") {
  temp_dir dir("sensorlog_time");
  for (const stream_case& c : sensorlog_cases(dir.path / "log.csv")) check_time_rule(c);
}

TEST_CASE("GnssLogger: one absurd time costs its own record, in each record type", "[importers][gnsslogger][time]") {
  temp_dir dir("gnss_time");
  for (const stream_case& c : gnsslogger_cases(dir.path / "gnss_log.txt")) check_time_rule(c);
}

TEST_CASE("comma2k19: one absurd time costs its own row, in each time array", "[importers][comma2k19][time]") {
  temp_dir dir("c2k_time");
  for (const stream_case& c : comma2k19_cases(dir.path)) check_time_rule(c);
}

TEST_CASE("An absurd time in a side file costs that record only: every IMU sample keeps its gyro (and gravity)",
          "[importers][time]") {
  temp_dir dir("side_time");
  const std::size_t n = 40, bad_at = 20;  // the side file's row 20 (0-based) is absurd
  // Side records 4 ms (phyphox), 5 ms after each accelerometer row: rates are interpolated between
  // two written records; the rate written is constant, so every sample reads it.
  auto side_times = [&](double t0, double dt, double lag, double absurd) {
    std::vector<double> t;
    for (std::size_t k = 0; k < n; ++k) t.push_back(t0 + lag + dt * static_cast<double>(k));
    t.insert(t.begin() + static_cast<long>(bad_at), absurd);
    return t;
  };
  auto check = [&](const io::trip_data& trip, const std::string& file_end, std::size_t bad_line, bool gyro_y) {
    INFO(file_end << "\n" << warnings_of(trip.warnings));
    CHECK(trip.stats.rejected_rows == 1);
    CHECK(trip.warnings.count(io::issue::out_of_range) == 1);
    const io::diagnostic* m = find_at(trip.warnings, bad_line, file_end);
    REQUIRE(m != nullptr);
    CHECK(m->message.find("outlier") != std::string::npos);
    REQUIRE(trip.imu.size() == n);
    // The last accelerometer row has no gyro record after it within the interpolation gap, but
    // one within the skew: every sample has its rate.
    for (const imu_sample& s : trip.imu) {
      REQUIRE(s.angular_rate.has_value());
      CHECK((gyro_y ? s.angular_rate->y.value() : s.angular_rate->x.value()) == Approx(0.1).margin(1e-12));
    }
  };
  for (double absurd_offset : {1e300, 1e8}) {
    INFO("absurd time: " << absurd_offset);
    {
      INFO("phyphox Gyroscope.csv");
      const fs::path d = dir.path / "phyphox";
      fs::create_directories(d);
      std::string acc = "\"Time (s)\",\"X (m/s^2)\",\"Y (m/s^2)\",\"Z (m/s^2)\"\n";
      std::string gyr = "\"Time (s)\",\"X (rad/s)\",\"Y (rad/s)\",\"Z (rad/s)\"\n";
      for (std::size_t k = 0; k < n; ++k) acc += text17(10.0 + 0.01 * static_cast<double>(k)) + ",0.02,9.8,-1\n";
      for (double t : side_times(10.0, 0.01, 0.004, absurd_offset == 1e300 ? 1e300 : 10.0 + absurd_offset))
        gyr += text17(t) + ",0,0.1,0\n";
      write_file(d / "Accelerometer.csv", acc);
      write_file(d / "Gyroscope.csv", gyr);
      check(io::import_phyphox(d).trip, "Gyroscope.csv", bad_at + 2, true);
    }
    {
      INFO("Sensor Logger Gyroscope.csv and Gravity.csv (iOS: Accelerometer + Gravity)");
      const fs::path d = dir.path / "sl";
      fs::create_directories(d);
      const double t0 = 1.7e18, absurd = absurd_offset == 1e300 ? 1e300 : t0 + absurd_offset * 1e9;
      std::string acc = "time,seconds_elapsed,z,y,x\n", gyr = acc, grav = acc;
      for (std::size_t k = 0; k < n; ++k) acc += time_text(t0 + 1e7 * static_cast<double>(k)) + ",0,-0.5,0,0\n";
      for (double t : side_times(t0, 1e7, 5e6, absurd)) gyr += time_text(t) + ",0,0,0,0.1\n";
      for (double t : side_times(t0, 1e7, 5e6, absurd)) grav += time_text(t) + ",0,9.8,0,0\n";
      write_file(d / "Accelerometer.csv", acc);
      write_file(d / "Gyroscope.csv", gyr);
      write_file(d / "Gravity.csv", grav);
      write_file(d / "Metadata.csv", "platform,standardisation\nios,true\n");
      const io::trip_data gyro_only = [&] {
        std::string clean_grav = "time,seconds_elapsed,z,y,x\n";
        for (std::size_t k = 0; k < n; ++k)
          clean_grav += time_text(t0 + 5e6 + 1e7 * static_cast<double>(k)) + ",0,9.8,0,0\n";
        write_file(d / "Gravity.csv", clean_grav);
        return io::import_sensor_logger(d).trip;
      }();
      check(gyro_only, "Gyroscope.csv", bad_at + 2, false);
      // And an absurd gravity time: every acceleration row still gets its gravity.
      write_file(d / "Gravity.csv", grav);
      std::string clean_gyr = "time,seconds_elapsed,z,y,x\n";
      for (std::size_t k = 0; k < n; ++k)
        clean_gyr += time_text(t0 + 5e6 + 1e7 * static_cast<double>(k)) + ",0,0,0,0.1\n";
      write_file(d / "Gyroscope.csv", clean_gyr);
      const io::trip_data t = io::import_sensor_logger(d).trip;
      check(t, "Gravity.csv", bad_at + 2, false);
      for (const imu_sample& s : t.imu) CHECK(s.specific_force.z.value() == Approx(9.8 - 0.5).margin(1e-12));
    }
    {
      INFO("GnssLogger Gyro records");
      const fs::path f = dir.path / "gnss_log.txt";
      std::string log = "# Version: v3.0.0.1\n#\n";
      for (std::size_t k = 0; k < n; ++k)
        log += "Accel,1700000000000," + time_text(100e9 + 1e7 * static_cast<double>(k)) + ",0.1,0.2,9.8\n";
      for (double t : side_times(100e9, 1e7, 5e6, absurd_offset == 1e300 ? 1e300 : 100e9 + absurd_offset * 1e9))
        log += "Gyro,1700000000000," + time_text(t) + ",0.1,0,0\n";
      write_file(f, log);
      check(io::import_gnsslogger(f).trip, "gnss_log.txt", 3 + n + bad_at, false);
    }
    {
      INFO("comma2k19 gyro arrays on their own clock");
      const fs::path imu = dir.path / "c2k" / "processed_log" / "IMU";
      fs::create_directories(imu / "accelerometer");
      fs::create_directories(imu / "gyro");
      std::vector<double> at, av, gv;
      for (std::size_t k = 0; k < n; ++k) {
        at.push_back(100.0 + 0.01 * static_cast<double>(k));
        av.insert(av.end(), {0.1, 0.2, -9.8});
      }
      // comma2k19 only interpolates between two gyro rows around each accelerometer time: the gyro
      // rows 5 ms before, and one more after the last.
      std::vector<double> gt = side_times(100.0, 0.01, -0.005, absurd_offset == 1e300 ? 1e300 : 100.0 + absurd_offset);
      gt.push_back(gt.back() + 0.01);
      for (std::size_t k = 0; k < gt.size(); ++k) gv.insert(gv.end(), {0.0, 0.0, -0.1});  // D down: x_S = -down
      write_file(imu / "accelerometer" / "t", npy_array(at, 0));
      write_file(imu / "accelerometer" / "value", npy_array(av, 3));
      write_file(imu / "gyro" / "t", npy_array(gt, 0));
      write_file(imu / "gyro" / "value", npy_array(gv, 3));
      check(io::import_comma2k19(dir.path / "c2k").trip, "gyro/t", bad_at + 1, false);
    }
  }
}
