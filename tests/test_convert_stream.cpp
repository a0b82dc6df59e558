// Streaming conversion (issue #4): every importer streams into a trip_sink in constant memory, a
// trip_writer writes the trip as samples arrive, and the result reads back identical to the
// in-memory import. Oracles: the in-memory import (itself checked against published and
// analytic values in test_importers / test_io), analytic values of generated long logs,
// std::sort / std::nth_element for the spilled medians, whole-series `locate` for the windows,
// hand-built .npy bytes for the row reader. No test asserts time or memory (bench/convert_memory
// measures those).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "autocal/io/comma2k19.hpp"
#include "autocal/io/detail/spill.hpp"
#include "autocal/io/detail/time_series.hpp"
#include "autocal/io/error.hpp"
#include "autocal/io/formats.hpp"
#include "autocal/io/gnsslogger.hpp"
#include "autocal/io/npy.hpp"
#include "autocal/io/phyphox.hpp"
#include "autocal/io/progress.hpp"
#include "autocal/io/sensor_logger.hpp"
#include "autocal/io/sensorlog.hpp"
#include "autocal/io/trip.hpp"
#include "autocal/units.hpp"
#include "catch.hpp"
#include "temp_dir.hpp"

namespace fs = std::filesystem;
using namespace autocal;

namespace {

const fs::path data_dir = fs::path(AUTOCAL_TEST_DATA_DIR) / "importers";
const fs::path segment_dir = fs::path(AUTOCAL_TEST_DATA_DIR) / ".." / ".." / "examples" / "data" / "comma2k19-segment";




bool same_imu(const imu_sample& a, const imu_sample& b) {
  bool same = a.t == b.t && a.specific_force.si() == b.specific_force.si() &&
              a.angular_rate.has_value() == b.angular_rate.has_value() && a.attitude.has_value() == b.attitude.has_value();
  if (same && a.angular_rate) same = a.angular_rate->si() == b.angular_rate->si();
  if (same && a.attitude) same = a.attitude->coeffs() == b.attitude->coeffs();
  return same;
}

bool same_fix(const gps_fix& a, const gps_fix& b) {
  return a.t == b.t && a.latitude == b.latitude && a.longitude == b.longitude && a.altitude == b.altitude &&
         a.speed == b.speed && a.course == b.course && a.horizontal_accuracy == b.horizontal_accuracy;
}

/// Samples that differ between two trips (all three kinds), or a size mismatch.
std::size_t mismatches(const io::trip_data& a, const io::trip_data& b) {
  if (a.imu.size() != b.imu.size() || a.gps.size() != b.gps.size() || a.mag.size() != b.mag.size())
    return std::numeric_limits<std::size_t>::max();
  std::size_t n = 0;
  for (std::size_t i = 0; i < a.imu.size(); ++i) n += same_imu(a.imu[i], b.imu[i]) ? 0 : 1;
  for (std::size_t i = 0; i < a.gps.size(); ++i) n += same_fix(a.gps[i], b.gps[i]) ? 0 : 1;
  for (std::size_t i = 0; i < a.mag.size(); ++i)
    n += (a.mag[i].t == b.mag[i].t && a.mag[i].field.si() == b.mag[i].field.si()) ? 0 : 1;
  return n;
}

/// Records every progress call.
struct progress_log {
  std::vector<std::uint64_t> done;
  std::uint64_t total = 0;
  bool consistent = true;
  io::progress_callback callback() {
    return [this](std::uint64_t d, std::uint64_t t) {
      if (!done.empty() && (d < done.back() || t != total)) consistent = false;
      if (d > t) consistent = false;
      total = t;
      done.push_back(d);
    };
  }
};

/// Streams a log into a trip directory the way `autocal convert` does.
io::trip_stats convert(io::log_format f, const fs::path& in, const fs::path& out, io::diagnostics& sink,
                       const io::progress_callback& progress = {}) {
  io::trip_writer w(out, &sink);
  const io::trip_stats stats = io::stream_log(f, in, w, sink, progress);
  w.close();
  CHECK(w.rejected() == 0);
  CHECK(w.imu_written() == stats.imu_samples);
  CHECK(w.gps_written() == stats.gps_fixes);
  CHECK(w.mag_written() == stats.mag_samples);
  return stats;
}

std::uint64_t directory_size(const fs::path& p) {
  std::uint64_t n = 0;
  for (const fs::directory_entry& e : fs::recursive_directory_iterator(p))
    if (e.is_regular_file()) n += e.file_size();
  return n;
}

}  // namespace

// =============================================================================================
// Every bundled importer test file: the streamed trip reads back as the in-memory import.
// =============================================================================================
TEST_CASE("convert: every bundled log streams into a trip that reads back as the in-memory import",
          "[convert][stream]") {
  struct input {
    io::log_format format;
    fs::path path;
  };
  const std::vector<input> inputs{
      {io::log_format::sensorlog, data_dir / "sensorlog" / "flat_at_rest.csv"},
      {io::log_format::sensorlog, data_dir / "sensorlog" / "landscape_accelerating.csv"},
      {io::log_format::sensor_logger, data_dir / "sensor_logger" / "android_flat"},
      {io::log_format::sensor_logger, data_dir / "sensor_logger" / "ios_landscape"},
      {io::log_format::sensor_logger, data_dir / "sensor_logger" / "ios_standardised"},
      {io::log_format::phyphox, data_dir / "phyphox" / "car_portrait"},
      {io::log_format::gnsslogger, data_dir / "gnsslogger" / "Pixel4_GnssLog.txt"},
      {io::log_format::gnsslogger, data_dir / "gnsslogger" / "pixel6.txt"},
      {io::log_format::gnsslogger, data_dir / "gnsslogger" / "all_sensors.txt"},
      {io::log_format::comma2k19, segment_dir},
  };
  temp_dir dir("convert_stream");
  std::size_t k = 0;
  for (const input& in : inputs) {
    INFO(in.path.string());
    REQUIRE(fs::exists(in.path));
    io::diagnostics mem_sink;
    const io::trip_data mem = io::import_log(in.format, in.path, mem_sink);
    const fs::path out = dir.path / ("trip" + std::to_string(k++));
    io::diagnostics sink;
    progress_log progress;
    const io::trip_stats stats = convert(in.format, in.path, out, sink, progress.callback());
    const io::trip_data back = io::read_trip(out);
    CHECK(back.stats.rejected_rows == 0);
    CHECK(mismatches(back, mem) == 0);
    // What the importer said: the same counts, rejections and warnings, kind by kind.
    CHECK(stats.imu_samples == mem.stats.imu_samples);
    CHECK(stats.gps_fixes == mem.stats.gps_fixes);
    CHECK(stats.mag_samples == mem.stats.mag_samples);
    CHECK(stats.duration_s == mem.stats.duration_s);
    CHECK(stats.rejected_rows == mem.stats.rejected_rows);
    for (std::size_t i = 0; i < io::issue_count; ++i)
      CHECK(sink.count(static_cast<io::issue>(i)) == mem.warnings.count(static_cast<io::issue>(i)));
    // And as the former path (write_trip of the in-memory trip) reads back.
    const fs::path former = out.string() + "_former";
    io::write_trip(former, mem);
    const io::trip_data former_back = io::read_trip(former);
    CHECK(mismatches(back, former_back) == 0);
    // Reading a trip back only notes long gaps (GnssLogger's Pixel 7 log logs sensors a minute
    // apart), as it does for the former path.
    CHECK(back.warnings.total() == back.warnings.count(io::issue::time_gap));
    CHECK(back.warnings.total() == former_back.warnings.total());
    // Progress: non-decreasing, never beyond the total, ending at the input's size.
    CHECK(progress.consistent);
    REQUIRE_FALSE(progress.done.empty());
    CHECK(progress.done.back() == progress.total);
    CHECK(progress.total > 0);
    if (fs::is_regular_file(in.path)) CHECK(progress.total == fs::file_size(in.path));
    if (fs::is_directory(in.path)) CHECK(progress.total <= directory_size(in.path));
  }
  // The trip format itself streams through as well (header-declared columns).
  io::diagnostics sink;
  const fs::path again = dir.path / "again";
  convert(io::log_format::trip, dir.path / "trip0", again, sink);
  CHECK(sink.empty());
  CHECK(mismatches(io::read_trip(again), io::read_trip(dir.path / "trip0")) == 0);
}

TEST_CASE("convert: importer options stream the same as in memory", "[convert][stream]") {
  temp_dir dir("convert_options");
  auto check = [&](const io::trip_data& mem, auto&& stream) {
    io::trip_writer w(dir.path / "t", nullptr);
    stream(w);
    w.close();
    CHECK(mismatches(io::read_trip(dir.path / "t"), mem) == 0);
  };
  SECTION("comma2k19: attitude from global_pose, log times") {
    io::comma2k19::import_options o;
    o.attitude_from_global_pose = true;
    o.gnss = io::comma2k19::gnss_time::log_time;
    const io::comma2k19::import_result mem = io::import_comma2k19(segment_dir, o);
    REQUIRE(mem.trip.imu.front().attitude.has_value());
    check(mem.trip, [&](io::trip_sink& s) {
      const io::comma2k19::import_result r = io::stream_comma2k19(segment_dir, s, o);
      CHECK(r.clock == mem.clock);
      CHECK(r.gnss_latency_s == mem.gnss_latency_s);
      CHECK(r.trip.imu.empty());
      CHECK(r.trip.stats.imu_samples == mem.trip.stats.imu_samples);
    });
  }
  SECTION("comma2k19: uncalibrated gyro, no magnetometer") {
    io::comma2k19::import_options o;
    o.uncalibrated_gyro = true;
    o.magnetometer = false;
    const io::comma2k19::import_result mem = io::import_comma2k19(segment_dir, o);
    CHECK(mem.trip.mag.empty());
    check(mem.trip, [&](io::trip_sink& s) { (void)io::stream_comma2k19(segment_dir, s, o); });
  }
  SECTION("phyphox on the system clock") {
    io::phyphox::import_options o;
    o.system_time = true;
    const io::phyphox::import_result mem = io::import_phyphox(data_dir / "phyphox" / "car_portrait", o);
    CHECK(mem.system_time);
    check(mem.trip,
          [&](io::trip_sink& s) { (void)io::stream_phyphox(data_dir / "phyphox" / "car_portrait", s, o); });
  }
  SECTION("GnssLogger: every provider") {
    io::gnsslogger::import_options o;
    o.providers = {"GPS", "FLP", "NLP"};
    const io::gnsslogger::import_result mem = io::import_gnsslogger(data_dir / "gnsslogger" / "pixel6.txt", o);
    CHECK(mem.trip.gps.size() > 94);
    check(mem.trip,
          [&](io::trip_sink& s) { (void)io::stream_gnsslogger(data_dir / "gnsslogger" / "pixel6.txt", s, o); });
  }
  SECTION("Sensor Logger with the wrong platform") {
    io::sensor_logger::import_options o;
    o.platform_override = io::sensor_logger::platform::android;
    const fs::path in = data_dir / "sensor_logger" / "ios_landscape";
    const io::sensor_logger::import_result mem = io::import_sensor_logger(in, o);
    check(mem.trip, [&](io::trip_sink& s) {
      const io::sensor_logger::import_result r = io::stream_sensor_logger(in, s, o);
      CHECK(r.attitude_gravity_agreement == mem.attitude_gravity_agreement);
      CHECK(r.trip.warnings.count(io::issue::note) == 1);
    });
  }
}

// =============================================================================================
// Long generated logs: streamed = in memory = the values written.
// =============================================================================================
namespace {

/// A SensorLog CSV of `rows` rows at 100 Hz with the columns autocal reads (read by name, so a
/// subset of SensorLog's is a valid log): accelerometer, gyro, motion quaternion, a new fix
/// every 100 rows, loggingTime without a zone (local time, 5 h behind UTC, millisecond text).
struct sensorlog_log {
  static constexpr double t0 = 213307.51425225;  // uptime of row 0 (s)
  static constexpr double fix0 = 1523201495.999192;  // UTC of the first fix

  void write(const fs::path& file, std::size_t rows) {
    std::FILE* f = std::fopen(file.string().c_str(), "wb");
    REQUIRE(f != nullptr);
    std::fputs(
        "loggingTime(txt),locationTimestamp_since1970(s),locationLatitude(WGS84),locationLongitude(WGS84),"
        "locationAltitude(m),locationSpeed(m/s),locationCourse(\xC2\xB0),locationVerticalAccuracy(m),"
        "locationHorizontalAccuracy(m),accelerometerTimestamp_sinceReboot(s),accelerometerAccelerationX(G),"
        "accelerometerAccelerationY(G),accelerometerAccelerationZ(G),gyroTimestamp_sinceReboot(s),"
        "gyroRotationX(rad/s),gyroRotationY(rad/s),gyroRotationZ(rad/s),motionTimestamp_sinceReboot(s),"
        "motionQuaternionX(R),motionQuaternionY(R),motionQuaternionZ(R),motionQuaternionW(R)\n",
        f);
    char line[1024];
    for (std::size_t i = 0; i < rows; ++i) {
      const std::size_t k = i / 100;  // the fix this row repeats
      const double t = t0 + 0.01 * static_cast<double>(i);
      // Local wall clock of the row: 10:31:37.097 + i * 10 ms, with a jitter of a few ms.
      const long long ms = (10LL * 3600 + 31 * 60 + 37) * 1000 + 97 + 10LL * static_cast<long long>(i) +
                           static_cast<long long>((i * 7) % 5);  // of the day
      const long long sec = ms / 1000;
      std::snprintf(line, sizeof line,
                    "2018-04-08 %02lld:%02lld:%02lld.%03lld,%.6f,%.7f,%.7f,%.1f,%.2f,%.1f,3.0,5.0,%.8f,%.4f,%.4f,%.4f,"
                    "%.8f,%.4f,%.4f,%.4f,%.8f,0.0,0.0,0.25881905,0.96592583\n",
                    sec / 3600, (sec / 60) % 60, sec % 60, ms % 1000, fix0 + static_cast<double>(k),
                    48.7758459 + 1e-6 * static_cast<double>(k), 9.1829321 + 2e-6 * static_cast<double>(k),
                    245.5 + 0.1 * static_cast<double>(k % 7), 10.0 + 0.01 * static_cast<double>(k % 100),
                    static_cast<double>((k * 7) % 360), t, 0.001 * static_cast<double>(i % 50) - 0.02,
                    0.0005 * static_cast<double>(i % 20), -1.0 + 0.0001 * static_cast<double>(i % 9), t,
                    0.001 * static_cast<double>(i % 3), -0.002, 0.05, t);
      std::fputs(line, f);
    }
    std::fclose(f);
  }
};

}  // namespace

TEST_CASE("convert: a long SensorLog log streams identically to the in-memory import and the values written",
          "[convert][stream][long]") {
  temp_dir dir("long_sensorlog");
  const fs::path file = dir.path / "long.csv";
  const std::size_t rows = 100000;  // more per-row clock offsets than the spill keeps in memory
  sensorlog_log gen;
  gen.write(file, rows);

  const io::sensorlog::import_result mem = io::import_sensorlog(file);
  io::diagnostics sink;
  const io::trip_stats stats = convert(io::log_format::sensorlog, file, dir.path / "trip", sink);
  const io::trip_data back = io::read_trip(dir.path / "trip");
  CHECK(mismatches(back, mem.trip) == 0);
  CHECK(stats.imu_samples == rows);
  CHECK(stats.rejected_rows == 0);
  CHECK(sink.empty());

  // The oracle: the file's own text, parsed again here, and medians by sorting.
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  std::vector<double> logging_minus_uptime, zone_samples;
  std::vector<double> fix_wall;
  std::vector<std::string> f;
  std::size_t bad = 0, i = 0;
  double last_fix = -1.0;
  while (std::getline(in, line)) {
    f.clear();
    std::stringstream ss(line);
    std::string x;
    while (std::getline(ss, x, ',')) f.push_back(x);
    const double t = std::stod(f[9]);
    const std::optional<io::sensorlog::detail::wall_time> w = io::sensorlog::detail::parse_wall_time(f[0]);
    REQUIRE(w);
    logging_minus_uptime.push_back(w->seconds - t);
    const double wall = std::stod(f[1]);
    if (wall != last_fix) {
      zone_samples.push_back(w->seconds - wall);
      fix_wall.push_back(wall);
      last_fix = wall;
    }
    const imu_sample& s = back.imu[i++];
    const double g = units::standard_gravity_si;
    bad += (s.t.value() == t && s.specific_force.x.value() == -g * std::stod(f[10]) &&
            s.specific_force.y.value() == -g * std::stod(f[11]) && s.specific_force.z.value() == -g * std::stod(f[12]) &&
            s.angular_rate && s.angular_rate->x.value() == std::stod(f[14]) && s.attitude &&
            std::abs(s.attitude->z() - 0.25881905 / std::hypot(0.25881905, 0.96592583)) < 1e-15)
               ? 0
               : 1;
  }
  CHECK(bad == 0);
  auto sorted_median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  const double zone = 900.0 * std::round(sorted_median(zone_samples) / 900.0);
  CHECK(zone == -18000.0);
  const double offset = sorted_median(logging_minus_uptime) - zone;
  CHECK(mem.wall_minus_uptime_s == offset);
  REQUIRE(back.gps.size() == fix_wall.size());
  std::size_t bad_fix = 0;
  for (std::size_t k = 0; k < fix_wall.size(); ++k) bad_fix += back.gps[k].t.value() == fix_wall[k] - offset ? 0 : 1;
  CHECK(bad_fix == 0);
}

namespace {

/// A Sensor Logger (Android) recording of `rows` accelerometer rows at 100 Hz: gyro records 5 ms
/// after each acceleration record with rates linear in time (so interpolation has an exact
/// answer), a constant orientation, the magnetometer at 50 Hz, a fix per second.
void write_sensor_logger(const fs::path& dir, std::size_t rows) {
  fs::create_directories(dir);
  fs::copy_file(data_dir / "sensor_logger" / "android_flat" / "Metadata.csv", dir / "Metadata.csv");
  std::FILE* acc = std::fopen((dir / "TotalAcceleration.csv").string().c_str(), "wb");
  std::FILE* gyr = std::fopen((dir / "Gyroscope.csv").string().c_str(), "wb");
  std::FILE* ori = std::fopen((dir / "Orientation.csv").string().c_str(), "wb");
  std::FILE* mag = std::fopen((dir / "Magnetometer.csv").string().c_str(), "wb");
  std::FILE* loc = std::fopen((dir / "Location.csv").string().c_str(), "wb");
  REQUIRE((acc && gyr && ori && mag && loc));
  std::fputs("time,seconds_elapsed,z,y,x\n", acc);
  std::fputs("time,seconds_elapsed,z,y,x\n", gyr);
  std::fputs("time,seconds_elapsed,qz,qy,qx,qw,roll,pitch,yaw\n", ori);
  std::fputs("time,seconds_elapsed,z,y,x\n", mag);
  std::fputs("time,seconds_elapsed,horizontalAccuracy,speed,bearing,altitude,longitude,latitude\n", loc);
  const long long t0 = 1714550400000000000LL;
  for (std::size_t i = 0; i < rows; ++i) {
    const long long t = t0 + 10000000LL * static_cast<long long>(i);
    const double e = 0.01 * static_cast<double>(i);
    std::fprintf(acc, "%lld,%.2f,%.4f,%.4f,%.4f\n", t, e, 9.8 + 0.001 * static_cast<double>(i % 13),
                 0.01 * static_cast<double>(i % 7), -0.5 + 0.001 * static_cast<double>(i % 11));
    std::fprintf(gyr, "%lld,%.3f,%.6f,%.6f,%.6f\n", t + 5000000LL, e + 0.005, -0.1, 0.25, 0.001 * (e + 0.005));
    std::fprintf(ori, "%lld,%.2f,-0.3405045635949143,0.009661276193206102,0.04991929288513688,0.938867065196774,0,0,0\n",
                 t, e);
    if (i % 2 == 0) std::fprintf(mag, "%lld,%.2f,-41.0,-20.0,%.2f\n", t, e, 12.5 + 0.01 * static_cast<double>(i % 100));
    if (i % 100 == 0)
      std::fprintf(loc, "%lld,%.2f,4.25,%.2f,%.1f,260.75,%.6f,%.6f\n", t, e, 8.0 + 0.01 * static_cast<double>(i % 1000),
                   static_cast<double>((i / 100) % 360), -3.7038 + 1e-6 * static_cast<double>(i / 100),
                   40.4168 + 1e-6 * static_cast<double>(i / 100));
  }
  for (std::FILE* f : {acc, gyr, ori, mag, loc}) std::fclose(f);
}

}  // namespace

TEST_CASE("convert: a long Sensor Logger recording streams identically to the in-memory import", "[convert][stream][long]") {
  temp_dir dir("long_sensor_logger");
  const std::size_t rows = 200000;
  write_sensor_logger(dir.path / "rec", rows);
  const io::sensor_logger::import_result mem = io::import_sensor_logger(dir.path / "rec");
  io::diagnostics sink;
  const io::trip_stats stats = convert(io::log_format::sensor_logger, dir.path / "rec", dir.path / "trip", sink);
  const io::trip_data back = io::read_trip(dir.path / "trip");
  CHECK(mismatches(back, mem.trip) == 0);
  CHECK(sink.empty());
  CHECK(stats.imu_samples == rows);
  CHECK(stats.gps_fixes == rows / 100);
  CHECK(stats.mag_samples == rows / 2);
  // Analytic: the gyro's x rate is 0.001 * seconds_elapsed at its own times, so interpolated to
  // an acceleration time (midway between two gyro records) it is 0.001 * that time's
  // seconds_elapsed, to the resolution of epoch times in double (0.24 us in 10 ms: 2.4e-10 here).
  // The first sample precedes every gyro record: it takes the nearest one, 5 ms later.
  REQUIRE(back.imu.size() == rows);
  std::size_t bad = 0;
  const Eigen::Quaterniond q = Eigen::Quaterniond(0.938867065196774, 0.04991929288513688, 0.009661276193206102,
                                                  -0.3405045635949143)
                                   .normalized();
  for (std::size_t i = 1; i < rows; ++i) {
    const imu_sample& s = back.imu[i];
    const double e = 0.01 * static_cast<double>(i);
    bad += (s.angular_rate && std::abs(s.angular_rate->x.value() - 0.001 * e) < 1e-9 &&
            s.angular_rate->y.value() == Approx(0.25).margin(1e-15) && s.attitude &&
            s.attitude->angularDistance(q) < 1e-7 &&
            std::abs(s.specific_force.z.value() - (9.8 + 0.001 * static_cast<double>(i % 13))) < 1e-12)
               ? 0
               : 1;
  }
  CHECK(bad == 0);
  CHECK(back.imu.front().angular_rate->x.value() == 0.000005);
}

// =============================================================================================
// The pieces: spilled medians, windows, the .npy row reader, the writer, progress.
// =============================================================================================
TEST_CASE("spill: exact median equals nth_element, in memory and spilled to a file", "[convert][spill]") {
  std::mt19937_64 rng(42);
  for (std::size_t memory : {std::size_t(1), std::size_t(7), std::size_t(100), std::size_t(1) << 16}) {
    for (std::size_t n : {std::size_t(1), std::size_t(2), std::size_t(3), std::size_t(1000), std::size_t(25001)}) {
      std::vector<double> v;
      io::detail::spill<double> s(memory);
      std::uniform_int_distribution<int> pick(0, 5);
      for (std::size_t i = 0; i < n; ++i) {
        double x = 0.0;
        switch (pick(rng)) {
          case 0: x = 1523201497.097 - 213307.51425225 + 1e-6 * static_cast<double>(rng() % 1000); break;
          case 1: x = -static_cast<double>(rng() % 50); break;  // duplicates, negative
          case 2: x = std::ldexp(static_cast<double>(rng() % 1000), -1060); break;  // subnormal
          case 3: x = (rng() % 2) ? 0.0 : -0.0; break;
          case 4: x = std::numeric_limits<double>::max() / static_cast<double>(1 + rng() % 9); break;
          default: x = std::uniform_real_distribution<double>(-1e9, 1e9)(rng); break;
        }
        v.push_back(x);
        s.push(x);
      }
      CHECK(s.spilled() == (n > memory));
      std::vector<double> w = v;
      std::nth_element(w.begin(), w.begin() + static_cast<std::ptrdiff_t>(n / 2), w.end());
      const double m = io::detail::exact_median(s);
      CHECK(m == w[n / 2]);  // (+0 and -0 compare equal: either is the median's value)
      // The records come back in order.
      std::size_t k = 0, out_of_order = 0;
      s.for_each([&](double x) { out_of_order += (std::memcmp(&x, &v[k++], sizeof x) == 0) ? 0 : 1; });
      CHECK(k == n);
      CHECK(out_of_order == 0);
    }
  }
  io::detail::spill<double> empty;
  CHECK(std::isnan(io::detail::exact_median(empty)));
}

TEST_CASE("stream_window gives locate's answer at every query", "[convert][window]") {
  struct series_source {
    const std::vector<double>* t;
    const std::vector<double>* v;
    std::size_t i = 0;
    bool next(double& tt, double& vv) {
      if (i >= t->size()) return false;
      tt = (*t)[i];
      vv = (*v)[i];
      ++i;
      return true;
    }
  };
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<double> t, v;
    double x = u(rng) * 0.2;
    const std::size_t n = rng() % 40;
    for (std::size_t i = 0; i < n; ++i) {
      x += (rng() % 5 == 0) ? 0.3 * u(rng) : 0.02 * u(rng) + 1e-4;  // some gaps beyond max_gap
      t.push_back(x);
      v.push_back(u(rng));
    }
    series_source src{&t, &v};
    io::detail::stream_window<double, series_source> window(src);
    std::size_t cursor = 0;
    double q = 0.0;
    std::size_t disagreements = 0;
    for (int k = 0; k < 60; ++k) {
      q += (rng() % 3 == 0) ? 0.0 : 0.03 * u(rng);  // repeated queries too
      std::size_t i0 = 0, i1 = 0;
      double w0 = 0.0, w1 = 0.0;
      const bool a = io::detail::locate(t, q, 0.1, 0.05, cursor, i0, i1, w0);
      const double* p0 = nullptr;
      const double* p1 = nullptr;
      const bool b = window.locate(q, 0.1, 0.05, p0, p1, w1);
      if (a != b || (a && ((1 - w0) * v[i0] + w0 * v[i1] != (1 - w1) * *p0 + w1 * *p1))) ++disagreements;
    }
    CHECK(disagreements == 0);
  }
}

namespace {
void put_le(std::string& out, std::uint64_t v, std::size_t n) {
  for (std::size_t k = 0; k < n; ++k) out += static_cast<char>((v >> (8 * k)) & 0xFF);
}
std::string npy_bytes(const std::string& descr, bool fortran, const std::string& shape, const std::string& data) {
  const std::string dict = "{'descr': '" + descr + "', 'fortran_order': " + (fortran ? "True" : "False") +
                           ", 'shape': " + shape + ", }";
  std::size_t len = dict.size() + 1;
  while ((10 + len) % 64 != 0) ++len;
  std::string out = "\x93NUMPY";
  out += static_cast<char>(1);
  out += static_cast<char>(0);
  put_le(out, len, 2);
  out += dict + std::string(len - dict.size() - 1, ' ') + "\n" + data;
  return out;
}
}  // namespace

TEST_CASE("npy_reader: rows one at a time across blocks, Fortran and C order", "[convert][npy]") {
  const std::size_t rows = 1000, cols = 3;
  auto value = [](std::size_t r, std::size_t c) { return static_cast<double>(r) * 10.0 + static_cast<double>(c) + 0.5; };
  std::string fortran, c_order, i4;
  for (std::size_t c = 0; c < cols; ++c)
    for (std::size_t r = 0; r < rows; ++r) {
      const double d = value(r, c);
      std::uint64_t u = 0;
      std::memcpy(&u, &d, 8);
      put_le(fortran, u, 8);
    }
  for (std::size_t r = 0; r < rows; ++r)
    for (std::size_t c = 0; c < cols; ++c) {
      const double d = value(r, c);
      std::uint64_t u = 0;
      std::memcpy(&u, &d, 8);
      put_le(c_order, u, 8);
      put_le(i4, static_cast<std::uint32_t>(-static_cast<std::int32_t>(r * cols + c)), 4);
    }
  temp_dir dir("npy_stream");
  write_file(dir.path / "f", npy_bytes("<f8", true, "(1000, 3)", fortran));
  write_file(dir.path / "c", npy_bytes("<f8", false, "(1000, 3)", c_order));
  write_file(dir.path / "i", npy_bytes("<i4", false, "(3000,)", i4));
  for (std::size_t block : {std::size_t(1), std::size_t(7), std::size_t(4096)}) {
    for (const char* name : {"f", "c"}) {
      io::npy_reader r(dir.path / name, {}, block);
      io::read_progress meter({}, 0, 1);
      r.count_into(&meter);
      CHECK(r.rows() == rows);
      CHECK(r.cols() == cols);
      std::size_t n = 0, bad = 0;
      while (const double* row = r.next()) {
        for (std::size_t c = 0; c < cols; ++c) bad += row[c] == value(n, c) ? 0 : 1;
        ++n;
      }
      CHECK(n == rows);
      CHECK(bad == 0);
      CHECK(meter.bytes_read() == rows * cols * 8);  // every data byte read once
      r.rewind();
      CHECK(r.next()[2] == value(0, 2));
    }
    io::npy_reader r(dir.path / "i", {}, block);
    CHECK(r.ndim() == 1);
    std::size_t n = 0, bad = 0;
    while (const double* x = r.next()) bad += *x == -static_cast<double>(n++) ? 0 : 1;
    CHECK(n == 3000);
    CHECK(bad == 0);
  }
  // The whole-array API is the same reader.
  const io::npy_array a = io::read_npy(dir.path / "f");
  CHECK(a(999, 2) == value(999, 2));
  CHECK(a.values.size() == rows * cols);
}

TEST_CASE("trip_writer: streams, rejects what it cannot sort, never loses or half-writes", "[convert][writer]") {
  temp_dir dir("writer");
  auto sample = [](double t, bool rate) {
    imu_sample s;
    s.t = t * units::seconds;
    s.specific_force = acceleration3::from_si(Eigen::Vector3d(0.1 * t, 0, 9.8));
    if (rate) s.angular_rate = angular_velocity3::from_si(Eigen::Vector3d(0, 0, t));
    return s;
  };
  SECTION("declared columns are written, empty where a sample lacks the value") {
    io::trip_writer w(dir.path / "a");
    w.declare(io::imu_columns{true, true});
    w.imu(sample(1.0, true));
    w.imu(sample(2.0, false));
    w.close();
    const std::string text = read_file(dir.path / "a" / "imu.csv");
    CHECK(text.rfind("t,ax,ay,az,gx,gy,gz,qw,qx,qy,qz\n", 0) == 0);
    const io::trip_data back = io::read_trip(dir.path / "a");
    CHECK(back.warnings.empty());
    REQUIRE(back.imu.size() == 2);
    CHECK(back.imu[0].angular_rate.has_value());
    CHECK_FALSE(back.imu[1].angular_rate.has_value());
    CHECK_FALSE(back.imu[0].attitude.has_value());
    CHECK_FALSE(fs::exists(dir.path / "a" / "gps.csv"));
  }
  SECTION("a time that does not increase is rejected, counted and reported") {
    io::diagnostics sink;
    io::trip_writer w(dir.path / "b", &sink);
    for (double t : {1.0, 2.0, 2.0, 1.5, 3.0}) w.imu(sample(t, false));
    magnetometer_sample m;
    m.t = 1.0 * units::seconds;
    w.mag(m);
    w.mag(m);
    w.close();
    CHECK(w.imu_written() == 3);
    CHECK(w.mag_written() == 1);
    CHECK(w.rejected() == 3);
    CHECK(sink.count(io::issue::time_not_increasing) == 3);
    CHECK(sink.rejected_rows() == 3);
    REQUIRE_FALSE(sink.messages().empty());
    CHECK(sink.messages()[0].file == (dir.path / "b" / "imu.csv").string());
    CHECK(sink.messages()[0].line == 4);  // the row it would have been (after the header and two)
    const io::trip_data back = io::read_trip(dir.path / "b");
    CHECK(back.stats.rejected_rows == 0);
    CHECK(back.imu.size() == 3);
    // write_trip keeps writing times as given: read_trip rejects them.
    io::write_trip(dir.path / "c", {sample(1.0, false), sample(1.0, false)});
    CHECK(io::read_trip(dir.path / "c").stats.rejected_rows == 1);
  }
  SECTION("a value with no declared column is an error, not a silent loss") {
    io::trip_writer w(dir.path / "d");
    w.declare(io::imu_columns{false, false});
    CHECK_THROWS_AS(w.imu(sample(1.0, true)), std::logic_error);
    gps_fix f;
    f.speed = 3.0 * units::meters_per_second;
    w.declare(io::gps_columns{});
    CHECK_THROWS_AS(w.gps(f), std::logic_error);
  }
  SECTION("an undeclared file gets every optional column") {
    io::trip_writer w(dir.path / "e");
    gps_fix f;
    f.t = 1.0 * units::seconds;
    w.gps(f);
    w.imu(sample(1.0, true));
    w.close();
    CHECK(read_file(dir.path / "e" / "gps.csv").rfind("t,lat,lon,alt,speed,course,hacc\n", 0) == 0);
    CHECK(read_file(dir.path / "e" / "imu.csv").rfind("t,ax,ay,az,gx,gy,gz,qw,qx,qy,qz\n", 0) == 0);
  }
  SECTION("unclosed (a failed conversion): the partial files go, the previous trip stays") {
    io::write_trip(dir.path / "f", {sample(1.0, false)});
    const std::string before = read_file(dir.path / "f" / "imu.csv");
    {
      io::trip_writer w(dir.path / "f");
      for (int i = 0; i < 1000; ++i) w.imu(sample(10.0 + i, true));
      CHECK(fs::exists(dir.path / "f" / "imu.csv.partial"));
    }
    CHECK_FALSE(fs::exists(dir.path / "f" / "imu.csv.partial"));
    CHECK(read_file(dir.path / "f" / "imu.csv") == before);
    // And a conversion that fails half way through leaves the directory as it was.
    const fs::path bad = dir.path / "bad.csv";
    std::string text = read_file(data_dir / "sensorlog" / "flat_at_rest.csv");
    text = text.substr(0, text.find('\n') + 1) + "junk\n";
    write_file(bad, text);
    io::diagnostics sink;
    CHECK(catch_io([&] {
      io::trip_writer w(dir.path / "f", &sink);
      (void)io::stream_log(io::log_format::sensorlog, bad, w, sink);
      w.close();
    }));
    CHECK(read_file(dir.path / "f" / "imu.csv") == before);
    std::size_t files = 0;
    for (const fs::directory_entry& e : fs::directory_iterator(dir.path / "f")) files += e.is_regular_file() ? 1 : 0;
    CHECK(files == 1);
    // A fatal error after samples were written (Sensor Logger: a Location.csv without latitude,
    // read after the IMU and magnetometer files), into a new directory: nothing is left at all.
    const fs::path rec = dir.path / "rec";
    fs::create_directories(rec);
    for (const fs::directory_entry& e : fs::directory_iterator(data_dir / "sensor_logger" / "android_flat"))
      fs::copy_file(e.path(), rec / e.path().filename());
    write_file(rec / "Location.csv", "time,longitude\n1714550400000000000,-3.7\n");
    bool had_samples = false;
    CHECK(catch_io([&] {
      io::trip_writer w(dir.path / "new", &sink);
      (void)io::stream_log(io::log_format::sensor_logger, rec, w, sink);
      had_samples = true;
    }));
    CHECK_FALSE(had_samples);
    CHECK_FALSE(fs::exists(dir.path / "new"));
    struct probe final : io::trip_sink {
      std::size_t n = 0;
      void imu(const imu_sample&) override { ++n; }
      void gps(const gps_fix&) override { ++n; }
      void mag(const magnetometer_sample&) override { ++n; }
    } seen;
    CHECK(catch_io([&] { (void)io::stream_log(io::log_format::sensor_logger, rec, seen, sink); }));
    CHECK(seen.n == 60);  // 50 IMU and 10 magnetometer samples had been handed on
  }
  SECTION("a trip without fixes removes a stale gps.csv") {
    gps_fix f;
    f.t = 1.0 * units::seconds;
    io::write_trip(dir.path / "g", {sample(1.0, false)}, {f});
    CHECK(fs::exists(dir.path / "g" / "gps.csv"));
    io::trip_writer w(dir.path / "g");
    w.declare(io::gps_columns{true, true, true, true});  // declared, but no fix came
    w.imu(sample(1.0, false));
    w.close();
    CHECK_FALSE(fs::exists(dir.path / "g" / "gps.csv"));
  }
}

TEST_CASE("phyphox on a malformed system clock: samples going back are counted, not dropped silently",
          "[convert][phyphox]") {
  temp_dir dir("phyphox_clock");
  const fs::path src = data_dir / "phyphox" / "car_portrait";
  for (const char* f : {"Accelerometer.csv", "Gyroscope.csv", "Location.csv", "Magnetometer.csv"})
    fs::copy_file(src / f, dir.path / f);
  fs::create_directories(dir.path / "meta");
  // A second START whose system time is 10 s earlier: samples after it map back in time.
  write_file(dir.path / "meta" / "time.csv",
             "\"event\",\"experiment time\",\"system time\",\"system time text\"\n"
             "\"START\",0.000000000E0,1.714550400123E9,\"\"\n"
             "\"START\",2.000000000E-1,1.714550390123E9,\"\"\n");
  io::phyphox::import_options o;
  o.system_time = true;
  const io::phyphox::import_result r = io::import_phyphox(dir.path, o);
  const io::phyphox::import_result plain = io::import_phyphox(dir.path);
  CHECK(plain.trip.stats.rejected_rows == 0);
  const std::size_t dropped = (plain.trip.imu.size() - r.trip.imu.size()) + (plain.trip.mag.size() - r.trip.mag.size()) +
                              (plain.trip.gps.size() - r.trip.gps.size());
  CHECK(dropped > 0);
  CHECK(r.trip.stats.rejected_rows == dropped);
  CHECK(r.trip.warnings.count(io::issue::time_not_increasing) == dropped);
  for (std::size_t i = 1; i < r.trip.imu.size(); ++i) REQUIRE(r.trip.imu[i].t > r.trip.imu[i - 1].t);
}

TEST_CASE("progress: multi-pass importers still count once from 0 to the input's size", "[convert][progress]") {
  temp_dir dir("progress");
  // A GnssLogger log large enough for many calls: 50k Accel, Gyro and Raw records, a fix every 100.
  const fs::path file = dir.path / "gnss_log.txt";
  {
    std::FILE* f = std::fopen(file.string().c_str(), "wb");
    REQUIRE(f != nullptr);
    std::fputs("# Version: v3.0.0.1 Platform: 13 Manufacturer: Google Model: Pixel 7\n#\n", f);
    for (int i = 0; i < 50000; ++i) {
      const long long ern = 1000000000LL + 10000000LL * i;
      std::fprintf(f, "Accel,%lld,%lld,0.1,0.2,9.8\n", 1700000000000LL + 10LL * i, ern);
      std::fprintf(f, "Gyro,%lld,%lld,0.01,0.02,0.03\n", 1700000000000LL + 10LL * i, ern + 2000000);
      std::fprintf(f, "Raw,%lld,ignored,fields\n", 1700000000000LL + 10LL * i);
      if (i % 100 == 0)
        std::fprintf(f, "Fix,GPS,37.5,-122.1,10.0,5.0,3.0,45.0,%lld,,,%lld,4.0,0,,,\n", 1700000000000LL + 10LL * i, ern);
    }
    std::fclose(f);
  }
  progress_log p;
  io::trip_data samples;
  io::trip_collector c(samples);
  const io::gnsslogger::import_result r = io::stream_gnsslogger(file, c, {}, p.callback());
  CHECK(r.trip.stats.imu_samples == 50000);
  CHECK(samples.gps.size() == 500);
  CHECK(p.consistent);
  CHECK(p.total == fs::file_size(file));
  CHECK(p.done.size() > 3);
  CHECK(p.done.back() == p.total);
  // The in-memory import is the same stream.
  CHECK(mismatches(samples, io::import_gnsslogger(file).trip) == 0);

  // Records appended while the later passes read (a log still being written): fatal, not a trip
  // that silently lacks what the first pass counted or holds what it never checked.
  bool appended = false;
  io::trip_data partial;
  io::trip_collector keep(partial);
  const auto e = catch_io([&] {
    (void)io::stream_gnsslogger(file, keep, {}, [&](std::uint64_t done, std::uint64_t total) {
      if (appended || done < total / 2) return;
      appended = true;
      std::FILE* f = std::fopen(file.string().c_str(), "ab");
      for (int i = 0; i < 100; ++i) std::fprintf(f, "Accel,1800000000000,%lld,0.1,0.2,9.8\n", 2000000000000LL + i);
      std::fclose(f);
    });
  });
  CHECK(appended);
  REQUIRE(e);
  CHECK(e->message().find("the file changed between the passes") == 0);
}
