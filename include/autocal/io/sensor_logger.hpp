/// \file sensor_logger.hpp
/// Importer of Sensor Logger (Android/iOS app by Kelvin Choi, tszheichoi.com/sensorlogger)
/// recordings: the CSV files of an exported zip, unzipped into one directory.
///
/// **Files** (documentation: github.com/tszheichoi/awesome-sensor-logger, README "Understanding
/// Timestamps", UNITS.md, COORDINATES.md, CROSSPLATFORM.md). One CSV per sensor, one header row,
/// columns read **by name** (exact; order free -- the axis files are written `z,y,x`):
///
/// | file | columns read | unit |
/// |---|---|---|
/// | `TotalAcceleration.csv` | `time`, `x`, `y`, `z` | m/s^2, with gravity |
/// | `Accelerometer.csv` | `time`, `x`, `y`, `z` | m/s^2, **without** gravity (user acceleration) |
/// | `Gravity.csv` | `time`, `x`, `y`, `z` | m/s^2 |
/// | `Gyroscope.csv` | `time`, `x`, `y`, `z` | rad/s |
/// | `Orientation.csv` | `time`, `qw`, `qx`, `qy`, `qz` (roll, pitch, yaw ignored) | 1 |
/// | `Magnetometer.csv` | `time`, `x`, `y`, `z` | uT |
/// | `Location.csv` | `time`, `latitude`, `longitude`, `altitude`, `speed`, `bearing` | deg, m, m/s |
/// | | `horizontalAccuracy`, `verticalAccuracy` | m |
/// | `Metadata.csv` | `platform` (`android` / `ios`), `standardisation` (`true` / `false`, newer versions) | |
///
/// The trip wants specific force: TotalAcceleration when present (Android); otherwise
/// Accelerometer + Gravity summed at the accelerometer times (iOS logs only those two).
///
/// **Signs.** Sensor Logger's documentation: calibrated acceleration and gravity are m/s^2 on
/// both platforms (g = 9.80665), but "iOS and Android differ by a negative sign in all three
/// axes" (Android: face up, gravity +z; iOS: -z) unless the app's "Standardise Units & Frames"
/// option (version 1.29+) was on, which converts iOS values to the Android definition. So with
/// `platform = ios` and standardisation off (or not recorded), every acceleration-type vector
/// (TotalAcceleration, Accelerometer, Gravity) is negated; gyroscope rates agree on both
/// platforms and are taken as they are. A recording without Metadata.csv (or without a readable
/// platform) is taken as Android, with a note. After import gravity reads +9.81 on the up axis
/// (tests/test_importers.cpp checks it on both platforms' files).
///
/// **Attitude.** `qw, qx, qy, qz` are taken as the rotation phone -> level frame (z up, the
/// app's "x-north-z-vertical" heading reference: magnetic north on Android, true north on iOS),
/// Hamilton. On Android this is the rotation-vector quaternion (v_world = R v_device); checked
/// on a public sample row (a RoNIN fork's README, see tests/data/importers/SOURCES.md): R(q)
/// fed to Android's getOrientation() gives back the row's yaw, pitch and roll to 1e-7. On iOS it is CMAttitude's
/// quaternion, which rotates device vectors into the z-up reference frame (see sensorlog.hpp).
/// As a safeguard, the importer compares the attitude's up axis with the imported specific force
/// and warns when they disagree on average (a sign or convention problem).
///
/// **Clock.** `time` is UNIX epoch in nanoseconds, "synchronised" across all sensor files by the
/// app: the trip clock is `t = time * 1e-9` s (UNIX seconds; a double keeps 0.3 us there).
/// `seconds_elapsed` (since the start button, possibly negative) is not used. Gyro, gravity and
/// orientation values are interpolated (slerp for quaternions) to each acceleration time when two
/// records bracket it at most `max_interpolation_gap_s` apart, else the nearest record within
/// `max_sensor_skew_s` is taken; an acceleration sample that needs gravity (Accelerometer.csv)
/// and has none near is dropped and counted.
///
/// **Location.** Per UNITS.md negative `speed`, `bearing`, `horizontalAccuracy`,
/// `verticalAccuracy` mean "invalid": the value is left out (a negative verticalAccuracy drops
/// the altitude). A fix at exactly (0, 0) is rejected (the app writes it before a fix).
///
/// **Rejections and fatal errors** as in the trip reader (trip.hpp's table reader is used for
/// every file): a bad number, NaN, an empty required field, a wrong field count or broken CSV
/// syntax rejects the row (counted, file:line:column); a missing required column, an empty file,
/// or every row rejected is fatal; so is a directory with neither TotalAcceleration.csv nor
/// Accelerometer.csv + Gravity.csv.
///
/// **Time order** (each file on its own): the trip reader's rule (detail/time_order.hpp, options
/// `time_jump_s`, `max_unconfirmed_jump_s`, `gap_warning_s`), applied to `time * 1e-9` in seconds
/// (messages show the times in seconds): a time that repeats or goes back rejects its row
/// (`time_not_increasing`); a jump of more than 1 s, and a file's first row, wait for the next
/// row: an isolated absurd time (1e308, a jump of years) is rejected alone as an outlier
/// (`out_of_range`), at the start, in the middle or (beyond a day, with nothing after it) at the
/// end, and a genuine gap is kept (with a `time_gap` warning past 60 s). The side files
/// (Gyroscope, Gravity, Orientation) are ordered the same way before they are interpolated; an
/// acceleration row without gravity near its time is rejected after its time was accepted.
///
/// **Streaming** (`stream_sensor_logger`, constant memory): the acceleration file is read row by
/// row; Gyroscope.csv, Gravity.csv and Orientation.csv are read alongside it, each through a
/// window holding the two records around the current acceleration time (detail/time_series.hpp:
/// the same lookup as on whole series), and read to their end afterwards so that every row is
/// checked and counted; then Magnetometer.csv and Location.csv are streamed. Samples go to a
/// trip_sink as they are made; the imu.csv columns are declared from the files present
/// (Gyroscope.csv: angular rate; Orientation.csv: attitude), the gps.csv columns from
/// Location.csv's header. `import_sensor_logger` is this with a trip_collector. Rejections,
/// counts and samples are the same either way (and as before streaming); only the order of the
/// kept warning messages can differ from the former whole-file loading, since the side files'
/// rows are now read interleaved with the acceleration rows.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <initializer_list>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "autocal/frames.hpp"
#include "autocal/io/detail/time_series.hpp"
#include "autocal/io/csv.hpp"
#include "autocal/io/error.hpp"
#include "autocal/io/progress.hpp"
#include "autocal/io/trip.hpp"
#include "autocal/samples.hpp"
#include "autocal/units.hpp"

namespace autocal::io {

namespace sensor_logger {

/// The phone's operating system, which decides the acceleration sign.
enum class platform { android, ios };

/// Importer settings.
struct import_options {
  csv_options csv{};
  /// Overrides Metadata.csv's platform.
  std::optional<platform> platform_override{};
  /// Overrides Metadata.csv's standardisation flag.
  std::optional<bool> standardised_override{};
  bool attitude = true;
  bool magnetometer = true;
  double max_interpolation_gap_s = 0.1;
  double max_sensor_skew_s = 0.05;
  /// Largest accepted | |q| - 1 | for an Orientation.csv quaternion.
  double unit_quaternion_tolerance = 1e-3;
  /// A gap between consecutive samples of one file longer than this gives a warning (s).
  double gap_warning_s = 60.0;
  /// A forward time step longer than this (s), and the first row of a file, wait for the next row
  /// to confirm them (the trip reader's rule, detail/time_order.hpp).
  double time_jump_s = 1.0;
  /// A jump still unconfirmed at the end of a file is kept when at most this long (s).
  double max_unconfirmed_jump_s = 86400.0;
};

/// The imported trip and what decided its signs.
struct import_result {
  trip_data trip;
  platform os = platform::android;
  /// Whether the platform came from Metadata.csv (or the override), not a guess.
  bool platform_known = false;
  bool standardised = false;
  /// -1 when acceleration-type vectors were negated (iOS convention), else +1.
  double acceleration_sign = 1.0;
  /// Whether the specific force came from Accelerometer.csv + Gravity.csv.
  bool summed_gravity = false;
  /// Mean cosine between the attitude's up axis and the specific force (NaN without attitude).
  double attitude_gravity_agreement = std::numeric_limits<double>::quiet_NaN();
};

namespace detail {

[[nodiscard]] inline trip_read_options table_options(const import_options& o) {
  trip_read_options t;
  t.csv = o.csv;
  t.gap_warning_s = o.gap_warning_s;
  t.unit_quaternion_tolerance = o.unit_quaternion_tolerance;
  return t;
}

/// A table reader of one of the app's files, whose time-order messages say that its `time`
/// column (epoch nanoseconds) is shown in seconds.
class app_table : public io::detail::table_reader {
 public:
  app_table(const std::filesystem::path& file, std::initializer_list<std::string_view> names, std::size_t n_required,
        diagnostics& sink, const import_options& o)
      : table_reader(file, names, n_required, sink, table_options(o)) {
    defer_usable_check();
  }
  [[nodiscard]] std::string time_label() const { return "column 'time' (epoch ns, here in s): "; }
};

/// An axis file (`time`, `x`, `y`, `z`) read record by record in its time order
/// (detail/time_order.hpp): t in s, values times `scale`.
class axis_source {
 public:
  axis_source(const std::filesystem::path& file, double scale, diagnostics& sink, const import_options& o)
      : table_(file, {"time", "x", "y", "z"}, 4, sink, o), order_(io::detail::importer_time_rule(o)), scale_(scale) {}

  /// The next accepted record; false at the end of the file (fatal when every row was rejected).
  bool next(double& t, vec3<double>& v) {
    const io::detail::held_row<vec3<double>>* r = order_.next_row(table_, row_, [this] { return read_row(); });
    if (r == nullptr) {
      table_.require_usable();
      return false;
    }
    t = r->t;
    v = r->sample;
    return true;
  }

 private:
  /// Parses the next row that passes every check but the time order into row_.
  bool read_row() {
    while (table_.next_row()) {
      double tn = 0, x = 0, y = 0, z = 0;
      if (!table_.get_required(0, tn) || !table_.get_required(1, x) || !table_.get_required(2, y) ||
          !table_.get_required(3, z))
        continue;
      row_.sample = vec3<double>(x, y, z) * scale_;
      row_.t = tn * 1e-9;
      row_.line = table_.line();
      row_.column = table_.column_of(0);
      return true;
    }
    return false;
  }

  app_table table_;
  io::detail::time_order<vec3<double>> order_;
  io::detail::held_row<vec3<double>> row_{};
  double scale_;
};

/// Orientation.csv (`time`, `qw`, `qx`, `qy`, `qz`) record by record in its time order; a
/// quaternion off unit length is skipped with a notice (its time still counts for the order).
class orientation_source {
 public:
  orientation_source(const std::filesystem::path& file, diagnostics& sink, const import_options& o)
      : table_(file, {"time", "qw", "qx", "qy", "qz"}, 5, sink, o),
        order_(io::detail::importer_time_rule(o)),
        tolerance_(o.unit_quaternion_tolerance) {}

  /// The next accepted record (unit quaternion); false at the end of the file.
  bool next(double& t, Eigen::Quaterniond& out) {
    while (const io::detail::held_row<record>* r = order_.next_row(table_, row_, [this] { return read_row(); })) {
      const std::array<double, 4>& q = r->sample.q;
      Eigen::Quaterniond qq(q[0], q[1], q[2], q[3]);
      const double n = qq.norm();
      if (!(std::abs(n - 1.0) <= tolerance_)) {
        table_.notice_at(issue::attitude_dropped, r->line, r->sample.column,
                         "quaternion not unit length (|q| = " + io::detail::short_number(n) + "): not used");
        continue;
      }
      qq.normalize();
      t = r->t;
      out = qq;
      return true;
    }
    table_.require_usable();
    return false;
  }

 private:
  /// Parses the next row that passes every check but the time order into row_.
  bool read_row() {
    while (table_.next_row()) {
      double tn = 0;
      std::array<double, 4>& q = row_.sample.q;
      if (!table_.get_required(0, tn) || !table_.get_required(1, q[0]) || !table_.get_required(2, q[1]) ||
          !table_.get_required(3, q[2]) || !table_.get_required(4, q[3]))
        continue;
      row_.sample.column = table_.column_of(1);
      row_.t = tn * 1e-9;
      row_.line = table_.line();
      row_.column = table_.column_of(0);
      return true;
    }
    return false;
  }

  /// qw, qx, qy, qz as read, and where qw starts.
  struct record {
    std::array<double, 4> q{};
    std::size_t column = 0;
  };

  app_table table_;
  io::detail::time_order<record> order_;
  io::detail::held_row<record> row_{};
  double tolerance_;
};

using vector_window = io::detail::stream_window<vec3<double>, axis_source>;
using orientation_window = io::detail::stream_window<Eigen::Quaterniond, orientation_source>;

[[nodiscard]] inline bool exists(const std::filesystem::path& p) {
  std::error_code ec;
  return std::filesystem::is_regular_file(p, ec) && !ec;
}

[[nodiscard]] inline std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out)
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  while (!out.empty() && (out.back() == ' ' || out.back() == '\t')) out.pop_back();
  while (!out.empty() && (out.front() == ' ' || out.front() == '\t')) out.erase(out.begin());
  return out;
}

/// Metadata.csv's `platform` and `standardisation` (first data row), when readable.
struct metadata {
  std::optional<platform> os;
  std::optional<bool> standardised;
  std::string platform_text;
};

[[nodiscard]] inline metadata read_metadata(const std::filesystem::path& file, diagnostics& sink,
                                            const csv_options& csv) {
  metadata m;
  csv_reader reader(file, csv);
  csv_row header;
  if (!reader.next(header) || !header.ok()) {
    sink.report(issue::note, file.string(), header.line, 0, "unreadable Metadata.csv header: platform unknown");
    return m;
  }
  std::size_t ip = static_cast<std::size_t>(-1), is = ip;
  for (std::size_t i = 0; i < header.size(); ++i) {
    const std::string h = lower(header[i].text);
    if (h == "platform") ip = i;
    if (h == "standardisation" || h == "standardization" || h == "standardise units & frames") is = i;
  }
  csv_row row;
  if (!reader.next(row) || !row.ok()) {
    sink.report(issue::note, file.string(), row.line, 0, "Metadata.csv has no readable data row: platform unknown");
    return m;
  }
  if (ip < row.size()) {
    m.platform_text = lower(row[ip].text);
    if (m.platform_text == "android") m.os = platform::android;
    if (m.platform_text == "ios" || m.platform_text == "ipados") m.os = platform::ios;
    if (!m.os)
      sink.report(issue::note, file.string(), row.line, row[ip].column,
                  "unknown platform '" + io::detail::excerpt(row[ip].text) + "'");
  }
  if (is < row.size()) {
    const std::string v = lower(row[is].text);
    if (v == "true" || v == "1" || v == "yes" || v == "on") m.standardised = true;
    if (v == "false" || v == "0" || v == "no" || v == "off") m.standardised = false;
  }
  return m;
}

}  // namespace detail
}  // namespace sensor_logger

/// Streams a Sensor Logger recording directory into `out` in constant memory (see the file
/// comment). The result's `trip` holds the stats and warnings, no samples. `progress` gets the
/// bytes read of the files' total size. Throws io_error on fatal problems.
[[nodiscard]] inline sensor_logger::import_result stream_sensor_logger(
    const std::filesystem::path& dir, trip_sink& out, const sensor_logger::import_options& options = {},
    const progress_callback& progress = {}) {
  namespace sl = sensor_logger;
  namespace sd = sensor_logger::detail;
  sl::import_result result;
  trip_data& trip = result.trip;
  diagnostics& sink = trip.warnings;
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec))
    throw io_error(dir.string(), 0, 0,
                   "not a directory: a Sensor Logger recording is a directory of CSV files "
                   "(unzip the export first)");

  const std::filesystem::path meta_file = dir / "Metadata.csv", total = dir / "TotalAcceleration.csv",
                              user = dir / "Accelerometer.csv", grav = dir / "Gravity.csv",
                              gyro_file = dir / "Gyroscope.csv", orientation_file = dir / "Orientation.csv",
                              mag_file = dir / "Magnetometer.csv", loc_file = dir / "Location.csv";
  const bool use_total = sd::exists(total);
  const bool have_gyro = sd::exists(gyro_file);
  const bool have_orientation = options.attitude && sd::exists(orientation_file);
  const bool have_mag = options.magnetometer && sd::exists(mag_file);
  const bool have_loc = sd::exists(loc_file);
  std::uint64_t size = io::detail::file_size_or_zero(meta_file) + io::detail::file_size_or_zero(use_total ? total : user);
  if (!use_total) size += io::detail::file_size_or_zero(grav);
  if (have_gyro) size += io::detail::file_size_or_zero(gyro_file);
  if (have_orientation) size += io::detail::file_size_or_zero(orientation_file);
  if (have_mag) size += io::detail::file_size_or_zero(mag_file);
  if (have_loc) size += io::detail::file_size_or_zero(loc_file);
  read_progress meter(progress, size, size);
  sl::import_options o = options;
  o.csv.progress = &meter;

  // Platform and sign.
  sd::metadata meta;
  if (sd::exists(meta_file)) meta = sd::read_metadata(meta_file, sink, o.csv);
  if (options.platform_override) meta.os = options.platform_override;
  if (options.standardised_override) meta.standardised = options.standardised_override;
  result.platform_known = meta.os.has_value();
  result.os = meta.os.value_or(sl::platform::android);
  result.standardised = meta.standardised.value_or(false);
  if (!result.platform_known)
    sink.report(issue::note, meta_file.string(), 0, 0,
                sd::exists(meta_file) ? "no platform in Metadata.csv: Android sign convention assumed"
                                      : "no Metadata.csv: Android sign convention assumed");
  result.acceleration_sign = (result.os == sl::platform::ios && !result.standardised) ? -1.0 : 1.0;
  const double sign = result.acceleration_sign;

  // Sources of specific force.
  if (!use_total && !(sd::exists(user) && sd::exists(grav)))
    throw io_error((dir / "TotalAcceleration.csv").string(), 0, 0,
                   "missing: a Sensor Logger recording needs TotalAcceleration.csv, or Accelerometer.csv and "
                   "Gravity.csv (Accelerometer.csv alone has no gravity)");
  result.summed_gravity = !use_total;

  // The side files, read alongside the acceleration file (opened in this order: their headers
  // are checked first, as when they were loaded before it).
  std::optional<sd::axis_source> gyro_src, gravity_src;
  std::optional<sd::orientation_source> orientation_src;
  std::optional<sd::vector_window> gyro, gravity;
  std::optional<sd::orientation_window> orientation;
  if (have_gyro) {
    gyro_src.emplace(gyro_file, 1.0, sink, o);
    gyro.emplace(*gyro_src);
  }
  if (!use_total) {
    gravity_src.emplace(grav, sign, sink, o);
    gravity.emplace(*gravity_src);
  }
  if (have_orientation) {
    orientation_src.emplace(orientation_file, sink, o);
    orientation.emplace(*orientation_src);
  }

  counting_sink counted(out);
  counted.declare(imu_columns{have_gyro, have_orientation});

  // IMU samples, streamed from the acceleration file in its time order.
  {
    sd::app_table table(use_total ? total : user, {"time", "x", "y", "z"}, 4, sink, o);
    io::detail::time_order<vec3<double>> order(io::detail::importer_time_rule(o));
    io::detail::held_row<vec3<double>> row{};
    // Parses the next row that passes every check but the time order into `row` (signed, in s).
    auto read_row = [&]() -> bool {
      while (table.next_row()) {
        double t_ns = 0, x = 0, y = 0, z = 0;
        if (!table.get_required(0, t_ns) || !table.get_required(1, x) || !table.get_required(2, y) ||
            !table.get_required(3, z))
          continue;
        row.sample = sign * vec3<double>(x, y, z);
        row.t = t_ns * 1e-9;
        row.line = table.line();
        row.column = table.column_of(0);
        return true;
      }
      return false;
    };
    double agreement = 0.0;
    std::size_t n_att = 0;
    while (const io::detail::held_row<vec3<double>>* acc = order.next_row(table, row, read_row)) {
      const double t = acc->t;
      vec3<double> f = acc->sample;
      if (gravity) {
        const std::optional<vec3<double>> g =
            io::detail::linear_at(*gravity, t, options.max_interpolation_gap_s, options.max_sensor_skew_s);
        if (!g) {
          table.reject_at(issue::missing_value, acc->line, acc->column,
                          "no Gravity.csv record near this time: the specific force cannot be formed");
          continue;
        }
        f += *g;
      }
      imu_sample s;
      s.t = t * units::seconds;
      s.specific_force = acceleration3::from_si(f);
      if (gyro)
        if (const std::optional<vec3<double>> w =
                io::detail::linear_at(*gyro, t, options.max_interpolation_gap_s, options.max_sensor_skew_s))
          s.angular_rate = angular_velocity3::from_si(*w);
      if (const std::optional<Eigen::Quaterniond> q =
              orientation ? io::detail::slerp_at(*orientation, t, options.max_interpolation_gap_s,
                                                 options.max_sensor_skew_s)
                          : std::nullopt) {
        s.attitude = *q;
        const double fn = f.norm();
        if (fn > 1.0) {
          const vec3<double> up = q->conjugate() * vec3<double>::UnitZ();
          agreement += up.dot(f) / fn;
          ++n_att;
        }
      }
      counted.imu(s);
    }
    table.require_usable();
    // Every row of the side files is checked and counted, as when they were loaded whole.
    if (gyro) gyro->drain();
    if (gravity) gravity->drain();
    if (orientation) orientation->drain();
    if (counted.stats().imu_samples == 0)
      throw io_error(table.file(), 0, 0,
                     table.rejected() > 0 ? "no usable row: all " + std::to_string(table.rejected()) +
                                                " acceleration rows were rejected (see the warnings)"
                                          : std::string("no data rows: the recording holds no acceleration sample"));
    if (n_att > 0) {
      result.attitude_gravity_agreement = agreement / static_cast<double>(n_att);
      if (result.attitude_gravity_agreement < 0.5)
        sink.report(issue::note, table.file(), 0, 0,
                    "the specific force disagrees with Orientation.csv's up axis (mean cosine " +
                        io::detail::short_number(result.attitude_gravity_agreement) + ", platform " +
                        (result.os == sl::platform::ios ? "ios" : "android") + ", standardisation " +
                        (result.standardised ? "on" : "off") +
                        "): check the sign convention (Metadata.csv) before trusting this trip");
    }
  }

  // Magnetometer.
  if (have_mag) {
    sd::axis_source mag(mag_file, io::detail::tesla_per_microtesla, sink, o);
    double t = 0.0;
    vec3<double> b;
    while (mag.next(t, b)) {
      magnetometer_sample m;
      m.t = t * units::seconds;
      m.field = magnetic_field3::from_si(b);
      counted.mag(m);
    }
  }

  // Location.
  if (have_loc) {
    sd::app_table table(
        loc_file,
        {"time", "latitude", "longitude", "altitude", "speed", "bearing", "horizontalAccuracy", "verticalAccuracy"}, 3,
        sink, o);
    counted.declare(gps_columns{table.has(3), table.has(4), table.has(5), table.has(6)});
    using field = io::detail::table_reader::field;
    io::detail::time_order<gps_fix> order(io::detail::importer_time_rule(o));
    io::detail::held_row<gps_fix> row{};
    // Parses the next row that passes every check but the time order into `row` (in s).
    auto read_row = [&]() -> bool {
      while (table.next_row()) {
        io::detail::gnss_fields g;
        if (!io::detail::read_gnss_fields(table, g)) continue;
        double vacc = 0;
        const field fv = table.get(7, vacc);
        if (fv == field::rejected) continue;
        if (!io::detail::valid_position(g.latitude, g.longitude)) {
          table.reject(issue::out_of_range, table.column_of(1),
                       io::detail::invalid_position_message(g.latitude, g.longitude));
          continue;
        }
        gps_fix f;
        f.t = (g.t * 1e-9) * units::seconds;
        f.latitude = units::radians_of(g.latitude * io::detail::radians_per_degree);
        f.longitude = units::radians_of(g.longitude * io::detail::radians_per_degree);
        // A negative vertical accuracy means the altitude is unknown, a negative bearing the course.
        if (g.has_altitude == field::value && !(fv == field::value && vacc < 0.0))
          f.altitude = g.altitude * units::meters;
        if (g.has_speed == field::value && g.speed >= 0.0) f.speed = g.speed * units::meters_per_second;
        if (g.has_course == field::value && g.course >= 0.0) f.course = io::detail::course_of_degrees(g.course);
        if (g.has_accuracy == field::value && g.accuracy >= 0.0) f.horizontal_accuracy = g.accuracy * units::meters;
        row.sample = f;
        row.t = g.t * 1e-9;
        row.line = table.line();
        row.column = table.column_of(0);
        return true;
      }
      return false;
    };
    while (const io::detail::held_row<gps_fix>* fix = order.next_row(table, row, read_row)) counted.gps(fix->sample);
    table.require_usable();
  }

  trip.stats = counted.stats();
  trip.stats.rejected_rows = sink.rejected_rows();
  meter.finish();
  return result;
}

/// Imports a Sensor Logger recording directory into memory (stream_sensor_logger into a
/// trip_collector). Throws io_error on fatal problems.
[[nodiscard]] inline sensor_logger::import_result import_sensor_logger(
    const std::filesystem::path& dir, const sensor_logger::import_options& options = {}) {
  return collect_import([&](trip_sink& out) { return stream_sensor_logger(dir, out, options); });
}

}  // namespace autocal::io
