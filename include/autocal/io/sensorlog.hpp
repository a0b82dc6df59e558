/// \file sensorlog.hpp
/// Importer of SensorLog (iOS app by Bernd Thomas, sensorlog.berndthomas.net) CSV logs.
///
/// **Format.** One wide CSV: a header row naming the columns with their units in parentheses,
/// then one row per logging tick holding the latest value of every enabled sensor, each sensor
/// with its own timestamp column. Columns are read **by name** (exact, as SensorLog writes them;
/// order free, unknown columns ignored; the header of a public iPhone X log is copied in the
/// test data, see tests/data/importers/SOURCES.md):
///
/// | columns | unit | use |
/// |---|---|---|
/// | `accelerometerTimestamp_sinceReboot(s)`, `accelerometerAccelerationX(G)`..`Z(G)` | s, G | IMU sample (required) |
/// | `gyroTimestamp_sinceReboot(s)`, `gyroRotationX(rad/s)`..`Z` | s, rad/s | angular rate |
/// | `motionTimestamp_sinceReboot(s)`, `motionQuaternionX(R)`..`W(R)` | s, 1 | attitude |
/// | `motionRotationRateX(rad/s)`..`Z` | rad/s | angular rate when there is no `gyro*` column |
/// | `motionUserAccelerationX(G)`.., `motionGravityX(G)`.. | G | IMU when there is no `accelerometer*` column |
/// | `locationTimestamp_since1970(s)`, `locationLatitude(WGS84)`, `locationLongitude(WGS84)` | s, deg | GPS fix |
/// | `locationAltitude(m)`, `locationSpeed(m/s)`, `locationCourse(°)` | m, m/s, deg | fix values |
/// | `locationHorizontalAccuracy(m)`, `locationVerticalAccuracy(m)` | m | fix accuracy |
/// | `magnetometerTimestamp_sinceReboot(s)`, `magnetometerX(µT)`..`Z` | s, uT | magnetometer |
/// | `loggingTime(txt)` | wall-clock text | clock relation |
///
/// **Signs and units** (Apple Core Motion, see the shared conventions notes): CMAcceleration is
/// in G with the opposite sign to Android (a phone face up at rest reads z = -1 G), so
/// `a_android = -9.80665 * a_ios` (standard gravity, the `G` of the unit). Total acceleration
/// from device motion is `gravity + userAcceleration` (same sign and unit). Rotation rates are
/// rad/s right-handed on both platforms; the magnetometer is in microtesla (stored in tesla).
///
/// **Attitude.** `motionQuaternion(W, X, Y, Z)` is CMAttitude.quaternion, Hamilton: it rotates
/// phone-frame vectors into Core Motion's reference frame, whose z axis is vertical up for every
/// CMAttitudeReferenceFrame (XArbitraryZVertical, XArbitraryCorrectedZVertical,
/// XMagneticNorthZVertical, XTrueNorthZVertical; only the heading of x differs). That is the
/// trip's "phone -> level frame, z up, fixed heading reference" as it is: `q = (W, X, Y, Z)`.
/// Checked on a public real SensorLog log (iPhone X, XArbitraryCorrectedZVertical): with
/// R = R(q), `R^T (0, 0, -1)` equals the logged `motionGravity` to 1e-8, and R equals
/// Rz(motionYaw) Rx(motionPitch) Ry(motionRoll). So the up vector in phone coordinates,
/// `R^T e_z`, is the direction of the Android-sign specific force at rest.
///
/// **Clock.** IMU, gyro, motion and magnetometer timestamps are the device's uptime clock
/// ("since reboot", s): that is the trip clock, `t = accelerometerTimestamp_sinceReboot(s)`.
/// A value is attached to a row's accelerometer sample only when its own timestamp is within
/// `max_sensor_skew_s` of it. Location timestamps are UNIX time (the wall clock of the fix). They
/// are mapped through the rows' `loggingTime(txt)` (the wall-clock time the row was logged):
/// `offset = median(loggingTime - accelerometerTimestamp)` over the rows, then
/// `t_fix = locationTimestamp - offset`. A loggingTime with a zone (`... -0500`) is converted to
/// UTC; without one it is local time, and the zone is taken as the median of
/// `loggingTime - locationTimestamp` at the rows where a new fix appears, rounded to 15 min (a
/// fix is logged seconds, never hours, after it was made). Without any usable loggingTime the
/// fixes are placed at the accelerometer time of the row where each first appears minus the
/// median delay (arrival times de-jittered, latency not corrected), with a note.
///
/// **Fixes.** GPS values repeat on every row; a new fix is emitted only when
/// `locationTimestamp_since1970(s)` differs from the previous accepted row's. Per Core Location,
/// a negative speed, course or vertical accuracy means "invalid" and the value is left out; a
/// negative horizontal accuracy means the position itself is invalid and the fix is rejected.
/// Latitude/longitude out of range or exactly (0, 0) reject the fix.
///
/// **Rows.** A row repeating the previous row's accelerometer timestamp (SensorLog logging
/// faster than the sensor) adds no IMU sample: such rows are counted in one note. A row is
/// rejected (counted, warning with file:line:column) when a number in a column read does not
/// parse, is NaN or infinite, a required value is empty, its field count differs from the
/// header's, or its CSV syntax is broken; a rejected row changes nothing (its fix, if new, is
/// taken from the next row). Fatal (io_error): unreadable or empty file, no accelerometer columns
/// (nor the device-motion ones), a column group only partly present, no data row, or every row
/// rejected.
///
/// **Time order.** Each of a row's clocks is its own stream: the IMU sample (the accelerometer
/// time, or the motion time for device-motion IMU), the magnetometer (a new sample when its time
/// differs from the previous row's) and the fixes (their UNIX time). Each follows the trip
/// reader's rule (detail/time_order.hpp, options `time_jump_s`, `max_unconfirmed_jump_s`,
/// `gap_warning_s`): a time that repeats or goes back is rejected (`time_not_increasing`); a jump
/// of more than 1 s, and a stream's first sample, wait for the next one: an isolated absurd time
/// (1e308, a jump of years) is rejected alone as an outlier (`out_of_range`), at the start, in the
/// middle or (beyond a day, with nothing after it) at the end, and a genuine gap is kept (with a
/// `time_gap` warning past 60 s). A rejected time costs that stream's sample only: the row's other
/// sensors, which carry their own times, are judged on theirs. A repeated row whose time repeats a
/// rejected one adds nothing either. The clock relation takes only the rows whose IMU sample was
/// accepted.
///
/// **Streaming** (`stream_sensorlog`, constant memory): the file is read once, row by row; IMU
/// and magnetometer samples go to a trip_sink as the rows are read. The clock relation needs every
/// row (a median) and the fixes need the clock, so the per-row offsets and the pending fixes are
/// kept in detail::spill buffers (in memory up to 64 KiB of records, beyond that in an anonymous
/// temporary file) and the median is found exactly by radix selection over them
/// (detail/spill.hpp: the same value as std::nth_element on the whole sequence); the fixes are
/// handed on at the end, in time order, after the IMU samples. The imu.csv columns are declared
/// from the header (gyro or motionRotationRate columns: angular rate; motionQuaternion: attitude),
/// the gps.csv columns from the location columns present. `import_sensorlog` is this with a
/// trip_collector; results are identical to the former in-memory import.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "autocal/frames.hpp"
#include "autocal/io/csv.hpp"
#include "autocal/io/detail/spill.hpp"
#include "autocal/io/error.hpp"
#include "autocal/io/progress.hpp"
#include "autocal/io/trip.hpp"
#include "autocal/samples.hpp"
#include "autocal/units.hpp"

namespace autocal::io {

namespace sensorlog {

/// Importer settings.
struct import_options {
  csv_options csv{};
  /// Largest difference between a gyro / motion timestamp and the row's accelerometer timestamp
  /// for the value to be attached to that sample (s).
  double max_sensor_skew_s = 0.1;
  /// Import the attitude quaternion.
  bool attitude = true;
  /// Import the magnetometer.
  bool magnetometer = true;
  /// Largest accepted | |q| - 1 | for the attitude quaternion.
  double unit_quaternion_tolerance = 1e-3;
  /// A gap between consecutive samples of one stream (IMU, magnetometer, fixes) longer than this
  /// gives a warning (s).
  double gap_warning_s = 60.0;
  /// A forward time step longer than this (s), and the first sample of a stream, wait for the
  /// next one to confirm them (the trip reader's rule, detail/time_order.hpp).
  double time_jump_s = 1.0;
  /// A jump still unconfirmed at the end of the file is kept when at most this long (s).
  double max_unconfirmed_jump_s = 86400.0;
};

/// How the fixes were put on the IMU clock.
enum class gps_clock {
  none,          ///< no fix
  logging_time,  ///< through loggingTime(txt) (the default)
  arrival,       ///< at the rows where they appeared (no usable loggingTime)
};

/// The imported trip and how its clock was set.
struct import_result {
  trip_data trip;
  gps_clock clock = gps_clock::none;
  /// Wall clock (UTC, UNIX s) minus uptime clock: t_fix = locationTimestamp - offset.
  double wall_minus_uptime_s = std::numeric_limits<double>::quiet_NaN();
  /// Zone of a loggingTime without one, inferred (s east of UTC); 0 when it had one.
  double logging_time_zone_s = 0.0;
  /// Rows that repeated the previous accelerometer sample.
  std::size_t repeated_rows = 0;
};

namespace detail {

/// The columns read, in a fixed order.
enum column : std::size_t {
  acc_t,
  acc_x,
  acc_y,
  acc_z,
  gyr_t,
  gyr_x,
  gyr_y,
  gyr_z,
  mot_t,
  q_x,
  q_y,
  q_z,
  q_w,
  rate_x,
  rate_y,
  rate_z,
  user_x,
  user_y,
  user_z,
  grav_x,
  grav_y,
  grav_z,
  loc_t,
  lat,
  lon,
  alt,
  speed,
  course,
  hacc,
  vacc,
  mag_t,
  mag_x,
  mag_y,
  mag_z,
  logging_time,
  column_count
};

inline constexpr std::array<std::string_view, column_count> column_names{"accelerometerTimestamp_sinceReboot(s)",
                                                                         "accelerometerAccelerationX(G)",
                                                                         "accelerometerAccelerationY(G)",
                                                                         "accelerometerAccelerationZ(G)",
                                                                         "gyroTimestamp_sinceReboot(s)",
                                                                         "gyroRotationX(rad/s)",
                                                                         "gyroRotationY(rad/s)",
                                                                         "gyroRotationZ(rad/s)",
                                                                         "motionTimestamp_sinceReboot(s)",
                                                                         "motionQuaternionX(R)",
                                                                         "motionQuaternionY(R)",
                                                                         "motionQuaternionZ(R)",
                                                                         "motionQuaternionW(R)",
                                                                         "motionRotationRateX(rad/s)",
                                                                         "motionRotationRateY(rad/s)",
                                                                         "motionRotationRateZ(rad/s)",
                                                                         "motionUserAccelerationX(G)",
                                                                         "motionUserAccelerationY(G)",
                                                                         "motionUserAccelerationZ(G)",
                                                                         "motionGravityX(G)",
                                                                         "motionGravityY(G)",
                                                                         "motionGravityZ(G)",
                                                                         "locationTimestamp_since1970(s)",
                                                                         "locationLatitude(WGS84)",
                                                                         "locationLongitude(WGS84)",
                                                                         "locationAltitude(m)",
                                                                         "locationSpeed(m/s)",
                                                                         "locationCourse(\xC2\xB0)",
                                                                         "locationHorizontalAccuracy(m)",
                                                                         "locationVerticalAccuracy(m)",
                                                                         "magnetometerTimestamp_sinceReboot(s)",
                                                                         "magnetometerX(\xC2\xB5T)",
                                                                         "magnetometerY(\xC2\xB5T)",
                                                                         "magnetometerZ(\xC2\xB5T)",
                                                                         "loggingTime(txt)"};

/// Days from 1970-01-01 to a proleptic Gregorian date (H. Hinnant's days_from_civil).
[[nodiscard]] constexpr long long days_from_civil(long long y, unsigned m, unsigned d) noexcept {
  y -= m <= 2 ? 1 : 0;
  const long long era = (y >= 0 ? y : y - 399) / 400;
  const unsigned yoe = static_cast<unsigned>(y - era * 400);
  const unsigned doy = (153 * (m + (m > 2 ? -3 : 9)) + 2) / 5 + d - 1;
  const unsigned doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  return era * 146097 + static_cast<long long>(doe) - 719468;
}

/// A parsed wall-clock text.
struct wall_time {
  double seconds = 0.0;  ///< as if the text were UTC (UNIX s)
  bool has_zone = false;
  double zone_s = 0.0;  ///< the zone's offset east of UTC, when given
};

/// Parses `YYYY-MM-DD[ T]HH:MM:SS[.fff]` with an optional zone (` -0500`, `+01:00`, `Z`,
/// ` UTC`); nothing else. Never reads out of bounds.
[[nodiscard]] inline std::optional<wall_time> parse_wall_time(std::string_view s) noexcept {
  std::size_t i = 0;
  auto digits = [&](std::size_t n, long long& out) -> bool {
    if (i + n > s.size()) return false;
    long long v = 0;
    for (std::size_t k = 0; k < n; ++k) {
      const char c = s[i + k];
      if (c < '0' || c > '9') return false;
      v = v * 10 + (c - '0');
    }
    i += n;
    out = v;
    return true;
  };
  auto lit = [&](char c) -> bool {
    if (i < s.size() && s[i] == c) {
      ++i;
      return true;
    }
    return false;
  };
  while (i < s.size() && s[i] == ' ') ++i;
  long long y = 0, mo = 0, d = 0, h = 0, mi = 0, se = 0;
  if (!digits(4, y) || !lit('-') || !digits(2, mo) || !lit('-') || !digits(2, d)) return std::nullopt;
  if (!(lit(' ') || lit('T'))) return std::nullopt;
  if (!digits(2, h) || !lit(':') || !digits(2, mi) || !lit(':') || !digits(2, se)) return std::nullopt;
  if (mo < 1 || mo > 12 || d < 1 || d > 31 || h > 23 || mi > 59 || se > 60) return std::nullopt;
  double frac = 0.0;
  if (lit('.') || lit(',')) {
    double scale = 0.1;
    std::size_t n = 0;
    while (i < s.size() && s[i] >= '0' && s[i] <= '9' && n < 12) {
      frac += scale * (s[i] - '0');
      scale *= 0.1;
      ++i;
      ++n;
    }
    if (n == 0) return std::nullopt;
    while (i < s.size() && s[i] >= '0' && s[i] <= '9') ++i;
  }
  wall_time w;
  w.seconds = static_cast<double>(days_from_civil(y, static_cast<unsigned>(mo), static_cast<unsigned>(d)) * 86400 +
                                  h * 3600 + mi * 60 + se) +
              frac;
  while (i < s.size() && s[i] == ' ') ++i;
  if (i == s.size()) return w;
  if (lit('Z') || (s.substr(i) == "UTC" && (i = s.size(), true)) || (s.substr(i) == "GMT" && (i = s.size(), true))) {
    w.has_zone = true;
    w.zone_s = 0.0;
  } else if (s[i] == '+' || s[i] == '-') {
    const double sign = s[i] == '-' ? -1.0 : 1.0;
    ++i;
    long long zh = 0, zm = 0;
    if (!digits(2, zh)) return std::nullopt;
    (void)lit(':');
    if (!digits(2, zm)) return std::nullopt;
    if (zh > 18 || zm > 59) return std::nullopt;
    w.has_zone = true;
    w.zone_s = sign * static_cast<double>(zh * 3600 + zm * 60);
  } else {
    return std::nullopt;
  }
  while (i < s.size() && s[i] == ' ') ++i;
  if (i != s.size()) return std::nullopt;
  return w;
}

[[nodiscard]] inline std::string_view trim(std::string_view s) noexcept {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

/// A fix waiting for the clock relation (trivially copyable, for a spill buffer): the fix's
/// values in SI, with flags for the optional ones.
struct pending_fix {
  double wall_s = 0.0;                                                  ///< locationTimestamp_since1970
  double arrival_s = 0.0;                                               ///< uptime of the row where it appeared
  double arrival_logging_s = std::numeric_limits<double>::quiet_NaN();  ///< that row's loggingTime (as parsed)
  double latitude_rad = 0.0, longitude_rad = 0.0;
  double altitude_m = 0.0, speed_mps = 0.0, course_rad = 0.0, accuracy_m = 0.0;
  bool has_altitude = false, has_speed = false, has_course = false, has_accuracy = false;
  std::size_t line = 0;
  std::size_t column = 0;

  /// The fix at time t (s, uptime clock).
  [[nodiscard]] gps_fix at(double t) const {
    gps_fix f;
    f.t = t * units::seconds;
    f.latitude = units::radians_of(latitude_rad);
    f.longitude = units::radians_of(longitude_rad);
    if (has_altitude) f.altitude = altitude_m * units::meters;
    if (has_speed) f.speed = speed_mps * units::meters_per_second;
    if (has_course) f.course = units::radians_of(course_rad);
    if (has_accuracy) f.horizontal_accuracy = accuracy_m * units::meters;
    return f;
  }
};

/// A row's IMU sample waiting for its time-order decision, with what the row adds to the clock
/// relation and its attitude notice, both taken only once the sample is accepted.
struct imu_row {
  imu_sample sample;
  /// The row's loggingTime(txt): 0 empty or absent, 1 parsed, 2 unreadable.
  int logging = 0;
  bool logging_has_zone = false;
  /// loggingTime (UTC) minus the accelerometer time (s), when parsed.
  double logging_minus_uptime = 0.0;
  /// |q| of a motionQuaternion off unit length (0 when fine or absent), and where it starts.
  double bad_quaternion_norm = 0.0;
  std::size_t quaternion_column = 0;
};

}  // namespace detail
}  // namespace sensorlog

/// Streams a SensorLog CSV file into `out` in constant memory (see the file comment). The
/// result's `trip` holds the stats and warnings, no samples. `progress` gets the bytes read of
/// the file's size. Throws io_error on fatal problems.
[[nodiscard]] inline sensorlog::import_result stream_sensorlog(const std::filesystem::path& file, trip_sink& out,
                                                               const sensorlog::import_options& options = {},
                                                               const progress_callback& progress = {}) {
  namespace sd = sensorlog::detail;
  constexpr std::size_t absent = static_cast<std::size_t>(-1);
  sensorlog::import_result result;
  trip_data& trip = result.trip;
  diagnostics& sink = trip.warnings;
  const std::string name = file.string();
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec))
    throw io_error(name, 0, 0, "is a directory: a SensorLog log is one CSV file");

  const std::uint64_t size = io::detail::file_size_or_zero(file);
  read_progress meter(progress, size, size);
  csv_options csv = options.csv;
  csv.progress = &meter;
  csv_reader reader(file, csv);
  csv_row row;
  if (!reader.next(row)) throw io_error(name, 1, 1, "empty file: expected a SensorLog header row naming the columns");
  if (!row.ok())
    throw io_error(name, row.line, row.error_column, "malformed header: " + describe(row.status, reader.options()));
  const std::size_t header_line = row.line;
  const std::size_t header_fields = row.size();
  std::array<std::size_t, sd::column_count> index{};
  index.fill(absent);
  for (std::size_t i = 0; i < row.size(); ++i) {
    const std::string_view h = sd::trim(row[i].text);
    for (std::size_t c = 0; c < sd::column_count; ++c) {
      if (h != sd::column_names[c]) continue;
      if (index[c] != absent)
        throw io_error(
            name, row.line, row[i].column,
            "duplicate column '" + std::string(h) + "' (first at column " + std::to_string(row[index[c]].column) + ")");
      index[c] = i;
    }
  }
  auto has = [&](std::size_t c) { return index[c] != absent; };
  auto group = [&](std::size_t first, std::size_t n) -> bool {  // all, none, or fatal
    std::size_t present = 0;
    for (std::size_t c = first; c < first + n; ++c) present += has(c) ? 1 : 0;
    if (present == 0) return false;
    if (present == n) return true;
    for (std::size_t c = first; c < first + n; ++c)
      if (!has(c))
        throw io_error(name, header_line, 1,
                       "missing column '" + std::string(sd::column_names[c]) + "': the columns '" +
                           std::string(sd::column_names[first]) + "'..'" +
                           std::string(sd::column_names[first + n - 1]) + "' go together");
    return true;
  };
  const bool have_acc = group(sd::acc_t, 4);
  const bool have_gyro = group(sd::gyr_x, 3);
  const bool have_quat = group(sd::q_x, 4);
  const bool have_rate = group(sd::rate_x, 3);
  const bool have_user = group(sd::user_x, 3);
  const bool have_grav = group(sd::grav_x, 3);
  const bool have_loc = group(sd::lat, 2) && has(sd::loc_t);
  const bool have_mag = group(sd::mag_t, 4) && options.magnetometer;
  const bool motion_imu = !have_acc && have_user && have_grav && has(sd::mot_t);
  if (!have_acc && !motion_imu)
    throw io_error(name, header_line, 1,
                   "missing required column '" + std::string(sd::column_names[sd::acc_t]) + "' (and '" +
                       std::string(sd::column_names[sd::acc_x]) +
                       "'..Z): not a SensorLog log with the accelerometer enabled");
  if (motion_imu)
    sink.report(issue::note, name, header_line, 0,
                "no accelerometer columns: IMU samples from motionGravity + motionUserAcceleration");
  counting_sink counted(out);
  counted.declare(imu_columns{have_gyro || have_rate, options.attitude && have_quat});
  if (have_loc) counted.declare(gps_columns{has(sd::alt), has(sd::speed), has(sd::course), has(sd::hacc)});

  std::size_t accepted = 0, rejected = 0, first_reject_line = 0, first_reject_column = 0;
  std::string first_reject;
  auto reject = [&](issue k, std::size_t column, const std::string& msg) {
    ++rejected;
    if (first_reject.empty()) {
      first_reject = msg;
      first_reject_line = row.line;
      first_reject_column = column;
    }
    sink.report(k, name, row.line, column, msg);
  };

  io::detail::spill<double> logging_minus_uptime;  // per accepted IMU row
  io::detail::spill<sd::pending_fix> pending;
  bool logging_has_zone = false, logging_zone_known = false;
  std::size_t bad_logging_times = 0;
  // Each of the row's clocks is its own stream in the time order: the IMU sample (its
  // accelerometer or motion time), the magnetometer (its time), the fixes (their UNIX time).
  const io::detail::time_order_options rule = io::detail::importer_time_rule(options);
  const std::size_t imu_tc = motion_imu ? sd::mot_t : sd::acc_t;
  io::detail::stream_reporter imu_report(&sink, name, "column '" + std::string(sd::column_names[imu_tc]) + "': ");
  io::detail::stream_reporter mag_report(&sink, name,
                                         "column '" + std::string(sd::column_names[sd::mag_t]) + "': ");
  io::detail::time_order<sd::imu_row> imu_order(rule);
  io::detail::time_order<magnetometer_sample> mag_order(rule);
  io::detail::held_row<sd::imu_row> imu_in{};
  io::detail::held_row<magnetometer_sample> mag_in{};
  // An accepted IMU sample: handed on, and its row's clock relation taken.
  auto take_imu = [&](const io::detail::held_row<sd::imu_row>& h) {
    const sd::imu_row& r = h.sample;
    if (r.bad_quaternion_norm > 0.0)
      sink.report(issue::attitude_dropped, name, h.line, r.quaternion_column,
                  "motionQuaternion not unit length (|q| = " + detail::short_number(r.bad_quaternion_norm) +
                      "): attitude dropped for this row");
    counted.imu(r.sample);
    if (r.logging == 1) {
      if (!logging_zone_known) {
        logging_zone_known = true;
        logging_has_zone = r.logging_has_zone;
      }
      logging_minus_uptime.push(r.logging_minus_uptime);
    } else if (r.logging == 2) {
      ++bad_logging_times;
    }
  };
  auto take_mag = [&](const io::detail::held_row<magnetometer_sample>& h) { counted.mag(h.sample); };
  // The previous parsed row's accelerometer and magnetometer times (a row repeats the latest
  // value of each sensor until it has a new one).
  double prev_t = std::numeric_limits<double>::quiet_NaN();
  double prev_mag_t = std::numeric_limits<double>::quiet_NaN();
  double last_loc_t = std::numeric_limits<double>::quiet_NaN();
  std::array<double, sd::column_count> v{};
  std::array<bool, sd::column_count> present{};

  while (reader.next(row)) {
    if (!row.ok()) {
      reject(row.status == csv_row_status::line_too_long ? issue::line_too_long : issue::malformed_row,
             row.error_column, describe(row.status, reader.options()));
      continue;
    }
    if (row.size() != header_fields) {
      const std::size_t col = row.size() > header_fields ? row[header_fields].column : row.end_column;
      reject(issue::wrong_field_count, col,
             "expected " + std::to_string(header_fields) + " fields as in the header, found " +
                 std::to_string(row.size()));
      continue;
    }
    // Every numeric column read: a bad value rejects the row.
    bool bad = false;
    for (std::size_t c = 0; c < sd::column_count && !bad; ++c) {
      present[c] = false;
      if (c == sd::logging_time || !has(c)) continue;
      const csv_field& f = row[index[c]];
      std::size_t column = f.column;
      const parsed_number p = parse_number(f, column);
      if (p.ok()) {
        v[c] = p.value;
        present[c] = true;
        continue;
      }
      if (p.status == number_status::empty) continue;
      bad = true;
      const std::string what = p.status == number_status::non_finite     ? "is not finite"
                               : p.status == number_status::out_of_range ? "is beyond double range"
                                                                         : "is not a number";
      reject(p.status == number_status::non_finite ? issue::non_finite : issue::bad_number, column,
             "column '" + std::string(sd::column_names[c]) + "': '" + detail::excerpt(f.text) + "' " + what);
    }
    if (bad) continue;
    // The IMU sample of the row.
    const std::size_t tc = imu_tc;
    const std::array<std::size_t, 3> ac = motion_imu ? std::array<std::size_t, 3>{sd::user_x, sd::user_y, sd::user_z}
                                                     : std::array<std::size_t, 3>{sd::acc_x, sd::acc_y, sd::acc_z};
    bool missing = false;
    for (std::size_t c : {tc, ac[0], ac[1], ac[2]})
      if (!present[c] && !missing) {
        missing = true;
        reject(issue::missing_value, row[index[c]].column,
               "column '" + std::string(sd::column_names[c]) + "': required value is empty");
      }
    if (motion_imu)
      for (std::size_t c : {sd::grav_x, sd::grav_y, sd::grav_z})
        if (!present[c] && !missing) {
          missing = true;
          reject(issue::missing_value, row[index[c]].column,
                 "column '" + std::string(sd::column_names[c]) + "': required value is empty");
        }
    if (missing) continue;
    ++accepted;
    const double t = v[tc];
    if (t == prev_t) {
      ++result.repeated_rows;
    } else {
      prev_t = t;
      sd::imu_row& r = imu_in.sample;
      r = sd::imu_row{};
      vec3<double> a_ios(v[ac[0]], v[ac[1]], v[ac[2]]);
      if (motion_imu) a_ios += vec3<double>(v[sd::grav_x], v[sd::grav_y], v[sd::grav_z]);
      const vec3<double> f = -units::standard_gravity_si * a_ios;
      imu_sample& s = r.sample;
      s.t = t * units::seconds;
      s.specific_force = acceleration3::from_si(f);
      const bool gyro_in_time =
          has(sd::gyr_t) ? (present[sd::gyr_t] && std::abs(v[sd::gyr_t] - t) <= options.max_sensor_skew_s) : true;
      const bool motion_in_time =
          has(sd::mot_t) && present[sd::mot_t] && std::abs(v[sd::mot_t] - t) <= options.max_sensor_skew_s;
      if (have_gyro && gyro_in_time && present[sd::gyr_x] && present[sd::gyr_y] && present[sd::gyr_z]) {
        const vec3<double> w(v[sd::gyr_x], v[sd::gyr_y], v[sd::gyr_z]);
        s.angular_rate = angular_velocity3::from_si(w);
      } else if (!have_gyro && have_rate && motion_in_time && present[sd::rate_x] && present[sd::rate_y] &&
                 present[sd::rate_z]) {
        const vec3<double> w(v[sd::rate_x], v[sd::rate_y], v[sd::rate_z]);
        s.angular_rate = angular_velocity3::from_si(w);
      }
      if (options.attitude && have_quat && motion_in_time && present[sd::q_w] && present[sd::q_x] && present[sd::q_y] &&
          present[sd::q_z]) {
        Eigen::Quaterniond q(v[sd::q_w], v[sd::q_x], v[sd::q_y], v[sd::q_z]);
        const double norm = q.norm();
        if (std::abs(norm - 1.0) <= options.unit_quaternion_tolerance) {
          q.normalize();
          s.attitude = q;
        } else {
          r.bad_quaternion_norm = norm;
          r.quaternion_column = row[index[sd::q_x]].column;
        }
      }
      // The clock relation.
      if (has(sd::logging_time)) {
        const std::optional<sd::wall_time> w = sd::parse_wall_time(row[index[sd::logging_time]].text);
        if (w) {
          r.logging = 1;
          r.logging_has_zone = w->has_zone;
          r.logging_minus_uptime = (w->seconds - (w->has_zone ? w->zone_s : 0.0)) - t;
        } else if (!row[index[sd::logging_time]].text.empty()) {
          r.logging = 2;
        }
      }
      imu_in.t = t;
      imu_in.line = row.line;
      imu_in.column = row[index[tc]].column;
      imu_order.push(imu_report, imu_in, take_imu);
    }
    // Magnetometer: a new sample when its timestamp changes from the previous row's.
    if (have_mag && present[sd::mag_t] && present[sd::mag_x] && present[sd::mag_y] && present[sd::mag_z] &&
        !(v[sd::mag_t] == prev_mag_t)) {
      prev_mag_t = v[sd::mag_t];
      magnetometer_sample& m = mag_in.sample;
      m.t = v[sd::mag_t] * units::seconds;
      const vec3<double> b = vec3<double>(v[sd::mag_x], v[sd::mag_y], v[sd::mag_z]) * io::detail::tesla_per_microtesla;
      m.field = magnetic_field3::from_si(b);
      mag_in.t = v[sd::mag_t];
      mag_in.line = row.line;
      mag_in.column = row[index[sd::mag_t]].column;
      mag_order.push(mag_report, mag_in, take_mag);
    }
    // GPS: a new fix when locationTimestamp changes.
    if (have_loc && present[sd::loc_t] && v[sd::loc_t] > 0.0 && !(v[sd::loc_t] == last_loc_t)) {
      last_loc_t = v[sd::loc_t];
      if (!present[sd::lat] || !present[sd::lon]) continue;  // no position yet
      const double la = v[sd::lat], lo = v[sd::lon];
      const std::size_t col = row[index[sd::lat]].column;
      if (!(std::abs(la) <= 90.0) || !(std::abs(lo) <= 180.0) || (la == 0.0 && lo == 0.0)) {
        sink.report(issue::out_of_range, name, row.line, col,
                    "fix without a valid position (lat " + detail::short_number(la) + ", lon " +
                        detail::short_number(lo) + ")");
        continue;
      }
      if (present[sd::hacc] && v[sd::hacc] < 0.0) {
        sink.report(issue::out_of_range, name, row.line, row[index[sd::hacc]].column,
                    "fix with a negative horizontal accuracy (Core Location: position invalid)");
        continue;
      }
      sd::pending_fix p;
      p.wall_s = v[sd::loc_t];
      p.arrival_s = t;
      p.line = row.line;
      p.column = row[index[sd::loc_t]].column;
      if (has(sd::logging_time)) {
        const std::optional<sd::wall_time> w = sd::parse_wall_time(row[index[sd::logging_time]].text);
        if (w) p.arrival_logging_s = w->seconds;
      }
      p.latitude_rad = la * io::detail::radians_per_degree;
      p.longitude_rad = lo * io::detail::radians_per_degree;
      const bool altitude_valid = !(present[sd::vacc] && v[sd::vacc] < 0.0);
      if (present[sd::alt] && altitude_valid) {
        p.has_altitude = true;
        p.altitude_m = v[sd::alt];
      }
      if (present[sd::speed] && v[sd::speed] >= 0.0) {
        p.has_speed = true;
        p.speed_mps = v[sd::speed];
      }
      if (present[sd::course] && v[sd::course] >= 0.0) {
        p.has_course = true;
        p.course_rad = io::detail::course_of_degrees(v[sd::course]).value();
      }
      if (present[sd::hacc]) {
        p.has_accuracy = true;
        p.accuracy_m = v[sd::hacc];
      }
      pending.push(p);
    }
  }
  imu_order.finish(imu_report, take_imu);
  mag_order.finish(mag_report, take_mag);
  if (accepted == 0) {
    if (rejected > 0)
      throw io_error(
          name, first_reject_line, first_reject_column,
          "no usable row: all " + std::to_string(rejected) + " data rows were rejected; the first: " + first_reject);
    throw io_error(name, header_line + 1, 1, "no data rows after the header");
  }
  if (result.repeated_rows > 0)
    sink.report(issue::note, name, 0, 0,
                std::to_string(result.repeated_rows) +
                    " rows repeated the previous accelerometer sample (logging faster than the sensor): no new sample");
  if (bad_logging_times > 0)
    sink.report(
        issue::note, name, 0, 0,
        std::to_string(bad_logging_times) + " rows with an unreadable loggingTime(txt) (not used for the clock)");

  // Fixes onto the uptime clock.
  if (!pending.empty()) {
    double offset = std::numeric_limits<double>::quiet_NaN();
    if (!logging_minus_uptime.empty()) {
      double zone = 0.0;
      if (!logging_has_zone) {
        io::detail::spill<double> d;
        pending.for_each([&](const sd::pending_fix& p) {
          if (std::isfinite(p.arrival_logging_s)) d.push(p.arrival_logging_s - p.wall_s);
        });
        const double m = io::detail::exact_median(d);
        zone = std::isfinite(m) ? 900.0 * std::round(m / 900.0) : 0.0;
      }
      result.logging_time_zone_s = zone;
      offset = io::detail::exact_median(logging_minus_uptime) - zone;
      result.clock = sensorlog::gps_clock::logging_time;
    } else {
      io::detail::spill<double> d;
      pending.for_each([&](const sd::pending_fix& p) { d.push(p.wall_s - p.arrival_s); });
      offset = io::detail::exact_median(d);
      result.clock = sensorlog::gps_clock::arrival;
      sink.report(issue::note, name, 0, 0,
                  "no usable loggingTime(txt): fixes placed at the rows where they appear (latency not corrected)");
    }
    result.wall_minus_uptime_s = offset;
    // The fixes in the time order of their UNIX times, then mapped.
    io::detail::stream_reporter fix_report(&sink, name,
                                           "column '" + std::string(sd::column_names[sd::loc_t]) + "': ");
    io::detail::time_order<gps_fix> fix_order(rule);
    io::detail::held_row<gps_fix> fix_in{};
    double last = -std::numeric_limits<double>::infinity();
    std::size_t last_fix_line = 0;
    auto take_fix = [&](const io::detail::held_row<gps_fix>& h) {
      const double tf = h.t - offset;
      if (!(tf > last)) {  // only by rounding, the UNIX times increasing
        sink.report(issue::time_not_increasing, name, h.line, h.column,
                    "fix time " + detail::number_text(h.t, 13) +
                        " does not increase once on the uptime clock (previous fix at line " +
                        std::to_string(last_fix_line) + ")");
        return;
      }
      last = tf;
      last_fix_line = h.line;
      gps_fix f = h.sample;
      f.t = tf * units::seconds;
      counted.gps(f);
    };
    pending.for_each([&](const sd::pending_fix& p) {
      fix_in.sample = p.at(p.wall_s - offset);
      fix_in.t = p.wall_s;
      fix_in.line = p.line;
      fix_in.column = p.column;
      fix_order.push(fix_report, fix_in, take_fix);
    });
    fix_order.finish(fix_report, take_fix);
  }

  trip.stats = counted.stats();
  trip.stats.rejected_rows = sink.rejected_rows();
  meter.finish();
  return result;
}

/// Imports a SensorLog CSV file into memory (stream_sensorlog into a trip_collector). Throws
/// io_error on fatal problems (see the file comment).
[[nodiscard]] inline sensorlog::import_result import_sensorlog(const std::filesystem::path& file,
                                                               const sensorlog::import_options& options = {}) {
  return collect_import([&](trip_sink& out) { return stream_sensorlog(file, out, options); });
}

}  // namespace autocal::io
