/// \file phyphox.hpp
/// Importer of phyphox (RWTH Aachen, phyphox.org) CSV exports: the directory of an exported
/// experiment (the zip unzipped), one CSV per sensor.
///
/// **Files.** `Accelerometer.csv` (acceleration *with* g; required -- or, from the single-sensor
/// "Acceleration with g" experiment, `Raw Data.csv` with `Acceleration x/y/z` columns),
/// `Gyroscope.csv`, `Magnetometer.csv`, `Location.csv`; `Linear Accelerometer.csv` has no gravity
/// and is not used; `meta/time.csv` (optional) pairs experiment time with system time. Headers
/// are quoted names with the unit in parentheses, e.g. `"Time (s)","X (m/s^2)","Y (m/s^2)",
/// "Z (m/s^2)"` or `"Acceleration x (m/s^2)"`; numbers are written like `1.234E0`. Columns are
/// found **by name**: the time column is `Time`, an axis column is a name that is or ends with
/// ` x`, ` y`, ` z` (case-insensitive). Location columns: `Latitude (°)`, `Longitude (°)`, the
/// height `Altitude WGS84 (m)` (ellipsoidal, newer exports) else `Height (m)` / `Altitude (m)`,
/// `Velocity (m/s)` or `Speed (m/s)`, `Direction (°)`, `Horizontal Accuracy (m)`. The unit of
/// every column read is checked and converted: m/s^2 (or m/s²); rad/s, °/s or deg/s; µT (UTF-8
/// U+00B5 or U+03BC, or uT) to tesla; degrees; m; m/s or km/h. An unknown unit is fatal.
/// Exports with a tab or semicolon separator are read; decimal-comma exports are refused with a
/// clear error (re-export as "CSV (Comma, decimal point)").
///
/// **Signs.** phyphox reports the Android convention on both platforms: on Android the raw
/// SensorEvent values (m/s^2, face up at rest z = +9.81); on iOS phyphox multiplies Core
/// Motion's CMAcceleration (G, opposite sign) by kG = -9.81 (phyphox-ios
/// ExperimentSensorInput.swift: `private let kG = -9.81`; the very first iOS releases of 2016 used
/// +9.81, i.e. the iOS sign, which cannot be told from the files). iOS values are thus scaled with
/// 9.81 instead of 9.80665 (0.035 %, left as it is). The gyroscope (rad/s, right-handed; iOS:
/// CMDeviceMotion.rotationRate) and the magnetometer (uT) agree on both platforms.
///
/// **Clock.** All files share phyphox's experiment time `Time (s)`: seconds since the experiment
/// was started, with pauses cut out (Android: ExperimentTimeReference built on
/// elapsedRealtimeNanos; older iOS versions start each sensor's time at its own first sample,
/// milliseconds apart). That is the trip clock. With `system_time` the times are mapped to UNIX
/// time through `meta/time.csv` (each sample through the last START event before it:
/// `t = system_time + (experiment_time - START's experiment time)`). Gyro values are
/// interpolated to each accelerometer time (bracketing records at most `max_interpolation_gap_s`
/// apart, else the nearest within `max_sensor_skew_s`).
///
/// **Rejections and fatal errors** as in the trip reader (its table reader is used): a bad
/// number, NaN, an empty required field, a wrong field count or broken CSV syntax rejects the row
/// (counted, file:line:column); a missing column, an empty file, or every row rejected is fatal,
/// and so is a directory without an accelerometer file. Latitude/longitude out of range or (0, 0)
/// reject the fix; a negative speed or accuracy is left out.
///
/// **Time order** (each file on its own, on experiment time, before any mapping to system time):
/// the trip reader's rule (detail/time_order.hpp, options `time_jump_s`, `max_unconfirmed_jump_s`,
/// `gap_warning_s`): a time that repeats or goes back rejects its row (`time_not_increasing`); a
/// jump of more than 1 s, and a file's first row, wait for the next row: an isolated absurd time
/// (1e308, a jump of years) is rejected alone as an outlier (`out_of_range`), ahead or behind, at
/// the start, in the middle or (beyond a day, with nothing after it) at the end, and a genuine gap
/// is kept (with a `time_gap` warning past 60 s).
///
/// **Streaming** (`stream_phyphox`, constant memory): the accelerometer file is read row by row
/// and Gyroscope.csv alongside it through a window holding the two records around the current
/// accelerometer time (detail/time_series.hpp: the same lookup as on whole series), then read to
/// its end; Magnetometer.csv and Location.csv are streamed after. Samples go to a trip_sink as
/// they are made; the imu.csv columns are declared from the files present (Gyroscope.csv:
/// angular rate), the gps.csv columns from Location.csv's header. `import_phyphox` is this with
/// a trip_collector. A sample whose time does not increase once mapped to the system clock (only
/// possible through a malformed meta/time.csv) is rejected and counted (`time_not_increasing`);
/// before streaming it was dropped without a count. Otherwise rejections, counts and samples are
/// as before; the order of the kept warning messages can differ (the gyro file's rows are now
/// read interleaved with the accelerometer's).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstring>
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

namespace phyphox {

/// Importer settings.
struct import_options {
  csv_options csv{};
  /// Map experiment time to UNIX time through meta/time.csv.
  bool system_time = false;
  bool magnetometer = true;
  double max_interpolation_gap_s = 0.1;
  double max_sensor_skew_s = 0.05;
  /// A gap between consecutive samples of one file longer than this gives a warning (s).
  double gap_warning_s = 60.0;
  /// A forward time step longer than this (s), and the first row of a file, wait for the next row
  /// to confirm them (the trip reader's rule, detail/time_order.hpp).
  double time_jump_s = 1.0;
  /// A jump still unconfirmed at the end of a file is kept when at most this long (s).
  double max_unconfirmed_jump_s = 86400.0;
};

/// One START/PAUSE event of meta/time.csv.
struct time_event {
  bool start = true;
  double experiment_time_s = 0.0;
  double system_time_s = 0.0;  ///< UNIX time
};

/// The imported trip and the export's time references.
struct import_result {
  trip_data trip;
  /// The accelerometer file used.
  std::string accelerometer_file;
  /// meta/time.csv's events (empty without it).
  std::vector<time_event> time_events;
  /// Whether the samples are on UNIX time (system_time option and meta/time.csv present).
  bool system_time = false;
};

namespace detail {

/// A header field split into name and unit: `"X (m/s^2)"` -> `X`, `m/s^2`.
struct column_name {
  std::string text;  ///< the header field as written (to match it in the table reader)
  std::string name;  ///< lower case, trimmed
  std::string unit;
  std::size_t column = 0;
};

[[nodiscard]] inline std::string trimmed_lower(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  std::string out(s);
  for (char& c : out)
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  return out;
}

[[nodiscard]] inline column_name split_header(std::string_view text, std::size_t column) {
  column_name c;
  std::string_view t = text;
  while (!t.empty() && (t.front() == ' ' || t.front() == '\t')) t.remove_prefix(1);
  while (!t.empty() && (t.back() == ' ' || t.back() == '\t')) t.remove_suffix(1);
  c.text = std::string(t);
  c.column = column;
  const std::size_t open = t.rfind('(');
  if (!t.empty() && t.back() == ')' && open != std::string_view::npos) {
    c.name = trimmed_lower(t.substr(0, open));
    std::string_view u = t.substr(open + 1, t.size() - open - 2);
    while (!u.empty() && u.front() == ' ') u.remove_prefix(1);
    while (!u.empty() && u.back() == ' ') u.remove_suffix(1);
    c.unit = std::string(u);
  } else {
    c.name = trimmed_lower(t);
  }
  return c;
}

/// The axis of a column name (`x` / `acceleration x` / `magnetic field y`): 0, 1, 2 or -1.
[[nodiscard]] inline int axis_of(const std::string& name) {
  if (name.empty()) return -1;
  const char last = name.back();
  if (last != 'x' && last != 'y' && last != 'z') return -1;
  if (name.size() > 1 && name[name.size() - 2] != ' ') return -1;
  if (name.rfind("absolute", 0) == 0) return -1;
  return last - 'x';
}

/// Which quantity a file holds, for the unit check.
enum class quantity { acceleration, angular_rate, magnetic_field };

/// Factor to SI for a unit of a quantity, or NaN when the unit is unknown.
[[nodiscard]] inline double unit_factor(quantity q, const std::string& u) {
  switch (q) {
    case quantity::acceleration:
      if (u == "m/s^2" || u == "m/s\xC2\xB2" || u == "m/s2" || u == "m s^-2") return 1.0;
      break;
    case quantity::angular_rate:
      if (u == "rad/s" || u == "rad s^-1") return 1.0;
      if (u == "\xC2\xB0/s" || u == "deg/s") return units::radians_per_degree;
      break;
    case quantity::magnetic_field:
      if (u == "\xC2\xB5T" || u == "\xCE\xBCT" || u == "uT") return 1e-6;
      if (u == "T") return 1.0;
      if (u == "nT") return 1e-9;
      break;
  }
  return std::numeric_limits<double>::quiet_NaN();
}

/// The first line of a file (at most 64 KiB), for the separator.
[[nodiscard]] inline std::string first_line(const std::filesystem::path& file) {
  std::string out;
  std::FILE* f = std::fopen(file.string().c_str(), "rb");
  if (f == nullptr) return out;
  char buf[4096];
  while (out.size() < (std::size_t(1) << 16)) {
    const std::size_t n = std::fread(buf, 1, sizeof buf, f);
    if (n == 0) break;
    const void* nl = std::memchr(buf, '\n', n);
    if (nl != nullptr) {
      out.append(buf, static_cast<std::size_t>(static_cast<const char*>(nl) - buf));
      break;
    }
    out.append(buf, n);
  }
  std::fclose(f);
  return out;
}

/// The separator of a phyphox export: the most frequent of `,`, `;`, tab outside quotes in the
/// header line (phyphox offers all three).
[[nodiscard]] inline char separator_of(const std::filesystem::path& file) {
  const std::string line = first_line(file);
  std::size_t comma = 0, semi = 0, tab = 0;
  bool quoted = false;
  for (char c : line) {
    if (c == '"') quoted = !quoted;
    if (quoted) continue;
    comma += c == ',' ? 1 : 0;
    semi += c == ';' ? 1 : 0;
    tab += c == '\t' ? 1 : 0;
  }
  if (tab > comma && tab >= semi) return '\t';
  if (semi > comma) return ';';
  return ',';
}

/// The header of a file, split.
[[nodiscard]] inline std::vector<column_name> read_header(const std::filesystem::path& file, const csv_options& csv,
                                                          std::size_t& header_line) {
  csv_options peek = csv;
  peek.progress = nullptr;  // a look at the first lines: not the import's reading
  csv_reader reader(file, peek);
  csv_row row;
  if (!reader.next(row)) throw io_error(file.string(), 1, 1, "empty file: expected a header row naming the columns");
  if (!row.ok())
    throw io_error(file.string(), row.line, row.error_column, "malformed header: " + describe(row.status, csv));
  header_line = row.line;
  std::vector<column_name> out;
  for (std::size_t i = 0; i < row.size(); ++i) out.push_back(split_header(row[i].text, row[i].column));
  // A decimal comma (the "decimal comma" export variants) cannot be told from the header alone.
  if (csv.delimiter != ',' && reader.next(row) && row.ok())
    for (std::size_t i = 0; i < row.size(); ++i)
      if (row[i].text.find(',') != std::string_view::npos && !parse_number(row[i].text).ok())
        throw io_error(file.string(), row.line, row[i].column,
                       "decimal-comma numbers ('" + io::detail::excerpt(row[i].text) +
                           "'): export the phyphox data as \"CSV (Comma, decimal point)\"");
  return out;
}

/// Finds the time column and the x, y, z columns of an axis file; checks and returns the unit factor.
struct axis_layout {
  std::array<std::string, 4> names;  ///< time, x, y, z as written
  double factor = 1.0;
};

[[nodiscard]] inline axis_layout axis_columns(const std::filesystem::path& file, const std::vector<column_name>& h,
                                              std::size_t header_line, quantity q) {
  axis_layout l;
  std::array<const column_name*, 4> found{};
  for (const column_name& c : h) {
    if (c.name == "time" && found[0] == nullptr) found[0] = &c;
    const int a = axis_of(c.name);
    if (a >= 0 && found[static_cast<std::size_t>(a) + 1] == nullptr) found[static_cast<std::size_t>(a) + 1] = &c;
  }
  static constexpr std::array<const char*, 4> what{"Time (s)", "x", "y", "z"};
  for (std::size_t k = 0; k < 4; ++k)
    if (found[k] == nullptr)
      throw io_error(file.string(), header_line, 1,
                     std::string("missing column: no ") + (k == 0 ? "time column 'Time (s)'" : "axis column for ") +
                         (k == 0 ? "" : what[k]) + " (phyphox headers look like \"Time (s)\",\"X (m/s^2)\",...)");
  if (found[0]->unit != "s")
    throw io_error(file.string(), header_line, found[0]->column,
                   "time column '" + io::detail::excerpt(found[0]->text, 40) + "' is not in seconds");
  const double factor = unit_factor(q, found[1]->unit);
  for (std::size_t k = 1; k < 4; ++k) {
    const double fk = unit_factor(q, found[k]->unit);
    if (!std::isfinite(fk) || fk != factor)
      throw io_error(file.string(), header_line, found[k]->column,
                     "unknown or inconsistent unit '" + io::detail::excerpt(found[k]->unit, 16) + "' in column '" +
                         io::detail::excerpt(found[k]->text, 40) + "'");
  }
  for (std::size_t k = 0; k < 4; ++k) l.names[k] = found[k]->text;
  l.factor = factor;
  return l;
}

[[nodiscard]] inline trip_read_options table_options(const import_options& o, char delimiter) {
  trip_read_options t;
  t.csv = o.csv;
  t.csv.delimiter = delimiter;
  t.gap_warning_s = o.gap_warning_s;
  return t;
}

[[nodiscard]] inline bool exists(const std::filesystem::path& p) {
  std::error_code ec;
  return std::filesystem::is_regular_file(p, ec) && !ec;
}

/// An axis file read record by record: experiment time (s) and SI values, in the file's time
/// order (detail/time_order.hpp: an isolated absurd time is rejected alone). The layout (column
/// names) lives beside the table reader, which refers to it; neither moves.
class axis_source {
 public:
  axis_source(const std::filesystem::path& file, quantity q, diagnostics& sink, const import_options& o)
      : to_(table_options(o, separator_of(file))),
        layout_(layout_of(file, q, to_)),
        table_(file, {layout_.names[0], layout_.names[1], layout_.names[2], layout_.names[3]}, 4, sink, to_),
        order_(io::detail::importer_time_rule(o)) {
    table_.defer_usable_check();
  }
  axis_source(const axis_source&) = delete;
  axis_source& operator=(const axis_source&) = delete;

  /// The next accepted record; false at the end of the file (fatal when every row was rejected).
  bool next(double& t, vec3<double>& v) {
    const io::detail::held_row<vec3<double>>* r = order_.next_row(table_, row_, [this] { return read_row(); });
    if (r == nullptr) {
      table_.require_usable();
      return false;
    }
    t = r->t;
    v = r->sample;
    line_ = r->line;
    column_ = r->column;
    return true;
  }
  [[nodiscard]] const std::string& file() const noexcept { return table_.file(); }
  /// Line and time column of the record last returned (for a report).
  [[nodiscard]] std::size_t line() const noexcept { return line_; }
  [[nodiscard]] std::size_t time_column() const noexcept { return column_; }

 private:
  static axis_layout layout_of(const std::filesystem::path& file, quantity q, const trip_read_options& to) {
    std::size_t header_line = 0;
    const std::vector<column_name> header = read_header(file, to.csv, header_line);
    return axis_columns(file, header, header_line, q);
  }

  /// Parses the next row that passes every check but the time order into row_.
  bool read_row() {
    while (table_.next_row()) {
      double t = 0, x = 0, y = 0, z = 0;
      if (!table_.get_required(0, t) || !table_.get_required(1, x) || !table_.get_required(2, y) ||
          !table_.get_required(3, z))
        continue;
      row_.sample = vec3<double>(x, y, z) * layout_.factor;
      row_.t = t;
      row_.line = table_.line();
      row_.column = table_.column_of(0);
      return true;
    }
    return false;
  }

  trip_read_options to_;
  axis_layout layout_;
  io::detail::table_reader table_;
  io::detail::time_order<vec3<double>> order_;
  io::detail::held_row<vec3<double>> row_{};
  std::size_t line_ = 0, column_ = 0;
};

using vector_window = io::detail::stream_window<vec3<double>, axis_source>;


/// meta/time.csv: "event","experiment time","system time","system time text".
[[nodiscard]] inline std::vector<time_event> read_time_events(const std::filesystem::path& file, diagnostics& sink,
                                                              const csv_options& csv) {
  std::vector<time_event> out;
  csv_options o = csv;
  o.delimiter = separator_of(file);
  csv_reader reader(file, o);
  csv_row row;
  if (!reader.next(row) || !row.ok()) return out;
  std::size_t ie = static_cast<std::size_t>(-1), ix = ie, is = ie;
  for (std::size_t i = 0; i < row.size(); ++i) {
    const std::string h = trimmed_lower(row[i].text);
    if (h == "event") ie = i;
    if (h == "experiment time") ix = i;
    if (h == "system time") is = i;
  }
  if (ie == static_cast<std::size_t>(-1) || ix == ie || is == ie) {
    sink.report(issue::note, file.string(), row.line, 1,
                "meta/time.csv without the columns \"event\",\"experiment time\",\"system time\": not used");
    return out;
  }
  while (reader.next(row)) {
    if (!row.ok() || row.size() <= std::max({ie, ix, is})) continue;
    const std::string e = trimmed_lower(row[ie].text);
    const parsed_number x = parse_number(row[ix].text), s = parse_number(row[is].text);
    if ((e != "start" && e != "pause") || !x.ok() || !s.ok()) {
      sink.report(issue::note, file.string(), row.line, row[ie].column, "unreadable time reference row: skipped");
      continue;
    }
    // System time in seconds; a value beyond 1e11 can only be milliseconds.
    out.push_back({e == "start", x.value, s.value > 1e11 ? s.value * 1e-3 : s.value});
  }
  return out;
}

/// UNIX time of experiment time t through the last START at or before it (the first START for
/// earlier times).
[[nodiscard]] inline double to_system_time(const std::vector<time_event>& events, double t) {
  const time_event* ref = nullptr;
  for (const time_event& e : events) {
    if (!e.start) continue;
    if (ref == nullptr || e.experiment_time_s <= t) ref = &e;
    if (e.experiment_time_s > t) break;
  }
  return ref == nullptr ? t : ref->system_time_s + (t - ref->experiment_time_s);
}

}  // namespace detail
}  // namespace phyphox

/// Streams a phyphox export directory into `out` in constant memory (see the file comment). The
/// result's `trip` holds the stats and warnings, no samples. `progress` gets the bytes read of
/// the files' total size. Throws io_error on fatal problems.
[[nodiscard]] inline phyphox::import_result stream_phyphox(const std::filesystem::path& dir, trip_sink& out,
                                                           const phyphox::import_options& options = {},
                                                           const progress_callback& progress = {}) {
  namespace pd = phyphox::detail;
  phyphox::import_result result;
  trip_data& trip = result.trip;
  diagnostics& sink = trip.warnings;
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec))
    throw io_error(dir.string(), 0, 0,
                   "not a directory: a phyphox export is a directory of CSV files (unzip it first)");

  std::filesystem::path acc_file = dir / "Accelerometer.csv";
  if (!pd::exists(acc_file) && pd::exists(dir / "Raw Data.csv")) acc_file = dir / "Raw Data.csv";
  if (!pd::exists(acc_file))
    throw io_error((dir / "Accelerometer.csv").string(), 0, 0,
                   pd::exists(dir / "Linear Accelerometer.csv")
                       ? "missing: only 'Linear Accelerometer.csv' (without gravity); record the accelerometer "
                         "(acceleration with g)"
                       : "missing: a phyphox export needs Accelerometer.csv (acceleration with g)");
  if (acc_file.filename() == "Raw Data.csv") {
    std::size_t hl = 0;
    const std::vector<pd::column_name> h =
        pd::read_header(acc_file, pd::table_options(options, pd::separator_of(acc_file)).csv, hl);
    bool acceleration = false;
    for (const pd::column_name& c : h) acceleration = acceleration || c.name.rfind("acceleration ", 0) == 0;
    if (!acceleration)
      throw io_error(acc_file.string(), hl, 1,
                     "'Raw Data.csv' without 'Acceleration x/y/z' columns (with g): not an accelerometer export");
  }
  result.accelerometer_file = acc_file.string();

  const std::filesystem::path gyro_file = dir / "Gyroscope.csv", mag_file = dir / "Magnetometer.csv",
                              loc_file = dir / "Location.csv";
  const bool have_gyro = pd::exists(gyro_file);
  const bool have_mag = options.magnetometer && pd::exists(mag_file);
  const bool have_loc = pd::exists(loc_file);
  std::uint64_t size = io::detail::file_size_or_zero(acc_file);
  if (have_gyro) size += io::detail::file_size_or_zero(gyro_file);
  if (have_mag) size += io::detail::file_size_or_zero(mag_file);
  if (have_loc) size += io::detail::file_size_or_zero(loc_file);
  read_progress meter(progress, size, size);
  phyphox::import_options o = options;
  o.csv.progress = &meter;

  if (pd::exists(dir / "meta" / "time.csv"))
    result.time_events = pd::read_time_events(dir / "meta" / "time.csv", sink, options.csv);
  result.system_time = options.system_time && !result.time_events.empty();
  if (options.system_time && !result.system_time)
    sink.report(issue::note, (dir / "meta" / "time.csv").string(), 0, 0,
                "no usable meta/time.csv: samples stay on experiment time");
  auto trip_time = [&](double t) { return result.system_time ? pd::to_system_time(result.time_events, t) : t; };
  // A time that does not increase once mapped (only through a malformed meta/time.csv): rejected.
  auto out_of_order = [&](const std::string& file, std::size_t line, std::size_t column, double t, double last) {
    sink.report(issue::time_not_increasing, file, line, column,
                "time " + io::detail::short_number(t) + " on the system clock (meta/time.csv) does not increase (" +
                    io::detail::short_number(last) + " before)");
  };

  counting_sink counted(out);
  counted.declare(imu_columns{have_gyro, false});

  // IMU: the accelerometer file row by row, the gyro file alongside it through a window (opened
  // at the first accepted accelerometer row, where it was loaded before: after the whole
  // accelerometer file, whose fatal errors come first).
  {
    pd::axis_source acc(acc_file, pd::quantity::acceleration, sink, o);
    std::optional<pd::axis_source> gyro_src;
    std::optional<pd::vector_window> gyro;
    auto open_gyro = [&] {
      if (!have_gyro || gyro_src) return;
      gyro_src.emplace(gyro_file, pd::quantity::angular_rate, sink, o);
      gyro.emplace(*gyro_src);
    };
    double last = -std::numeric_limits<double>::infinity();
    double ta = 0.0;
    vec3<double> fa;
    bool any = false;
    while (acc.next(ta, fa)) {
      any = true;
      open_gyro();
      const double t = trip_time(ta);
      if (!(t > last)) {
        out_of_order(acc.file(), acc.line(), acc.time_column(), t, last);
        continue;
      }
      last = t;
      imu_sample s;
      s.t = t * units::seconds;
      s.specific_force = acceleration3::from_si(fa);
      if (gyro)
        if (const std::optional<vec3<double>> w =
                io::detail::linear_at(*gyro, ta, options.max_interpolation_gap_s, options.max_sensor_skew_s))
          s.angular_rate = angular_velocity3::from_si(*w);
      counted.imu(s);
    }
    open_gyro();
    if (gyro) gyro->drain();
    if (!any) throw io_error(acc_file.string(), 0, 0, "no data rows: the export holds no accelerometer sample");
  }

  // Magnetometer.
  if (have_mag) {
    pd::axis_source m(mag_file, pd::quantity::magnetic_field, sink, o);
    double lm = -std::numeric_limits<double>::infinity();
    double tm = 0.0;
    vec3<double> b;
    while (m.next(tm, b)) {
      const double t = trip_time(tm);
      if (!(t > lm)) {
        out_of_order(m.file(), m.line(), m.time_column(), t, lm);
        continue;
      }
      lm = t;
      magnetometer_sample s;
      s.t = t * units::seconds;
      s.field = magnetic_field3::from_si(b);
      counted.mag(s);
    }
  }

  // Location.
  if (have_loc) {
    const char sep = pd::separator_of(loc_file);
    const trip_read_options to = pd::table_options(o, sep);
    std::size_t hl = 0;
    const std::vector<pd::column_name> h = pd::read_header(loc_file, to.csv, hl);
    const pd::column_name* col[7] = {nullptr, nullptr, nullptr, nullptr, nullptr, nullptr, nullptr};
    const pd::column_name* height_alt = nullptr;
    for (const pd::column_name& c : h) {
      if (c.name == "time" && !col[0]) col[0] = &c;
      if (c.name == "latitude" && !col[1]) col[1] = &c;
      if (c.name == "longitude" && !col[2]) col[2] = &c;
      if (c.name == "altitude wgs84" && !col[3]) col[3] = &c;
      if ((c.name == "height" || c.name == "altitude") && !height_alt) height_alt = &c;
      if ((c.name == "velocity" || c.name == "speed") && !col[4]) col[4] = &c;
      if (c.name == "direction" && !col[5]) col[5] = &c;
      if (c.name == "horizontal accuracy" && !col[6]) col[6] = &c;
    }
    if (!col[3]) col[3] = height_alt;
    static constexpr std::array<const char*, 3> required{"Time (s)", "Latitude (\xC2\xB0)", "Longitude (\xC2\xB0)"};
    for (std::size_t k = 0; k < 3; ++k)
      if (!col[k])
        throw io_error(loc_file.string(), hl, 1, std::string("missing required column '") + required[k] + "'");
    auto check_unit = [&](const pd::column_name* c, std::initializer_list<const char*> ok) -> void {
      if (!c) return;
      for (const char* u : ok)
        if (c->unit == u) return;
      throw io_error(loc_file.string(), hl, c->column,
                     "unknown unit '" + io::detail::excerpt(c->unit, 16) + "' in column '" +
                         io::detail::excerpt(c->text, 40) + "'");
    };
    check_unit(col[0], {"s"});
    check_unit(col[1], {"\xC2\xB0", "deg"});
    check_unit(col[2], {"\xC2\xB0", "deg"});
    check_unit(col[3], {"m"});
    check_unit(col[4], {"m/s", "km/h"});
    check_unit(col[5], {"\xC2\xB0", "deg"});
    check_unit(col[6], {"m"});
    const double speed_factor = (col[4] && col[4]->unit == "km/h") ? 1.0 / 3.6 : 1.0;
    // Absent optional columns get a name that no header holds.
    std::array<std::string, 7> names;
    for (std::size_t k = 0; k < 7; ++k)
      names[k] = col[k] ? col[k]->text
                        : std::string(
                              "\x01"
                              "absent") +
                              char('0' + k);
    io::detail::table_reader table(loc_file, {names[0], names[1], names[2], names[3], names[4], names[5], names[6]}, 3,
                                   sink, to);
    table.defer_usable_check();
    counted.declare(gps_columns{table.has(3), table.has(4), table.has(5), table.has(6)});
    using field = io::detail::table_reader::field;
    // Parses the next row that passes every check but the time order into `row` (experiment time).
    io::detail::held_row<gps_fix> row{};
    auto read_row = [&]() -> bool {
      while (table.next_row()) {
        io::detail::gnss_fields g;
        if (!io::detail::read_gnss_fields(table, g)) continue;
        if (!io::detail::valid_position(g.latitude, g.longitude)) {
          table.reject(issue::out_of_range, table.column_of(1),
                       io::detail::invalid_position_message(g.latitude, g.longitude));
          continue;
        }
        gps_fix f;
        f.latitude = units::radians_of(g.latitude * io::detail::radians_per_degree);
        f.longitude = units::radians_of(g.longitude * io::detail::radians_per_degree);
        if (g.has_altitude == field::value) f.altitude = g.altitude * units::meters;
        if (g.has_speed == field::value && g.speed >= 0.0)
          f.speed = (g.speed * speed_factor) * units::meters_per_second;
        if (g.has_course == field::value) f.course = io::detail::course_of_degrees(g.course);
        if (g.has_accuracy == field::value && g.accuracy >= 0.0) f.horizontal_accuracy = g.accuracy * units::meters;
        row.sample = f;
        row.t = g.t;
        row.line = table.line();
        row.column = table.column_of(0);
        return true;
      }
      return false;
    };
    io::detail::time_order<gps_fix> order(io::detail::importer_time_rule(o));
    double lg = -std::numeric_limits<double>::infinity();
    while (const io::detail::held_row<gps_fix>* fix = order.next_row(table, row, read_row)) {
      const double tt = trip_time(fix->t);
      if (!(tt > lg)) {
        out_of_order(table.file(), fix->line, fix->column, tt, lg);
        continue;
      }
      lg = tt;
      gps_fix f = fix->sample;
      f.t = tt * units::seconds;
      counted.gps(f);
    }
    table.require_usable();
  }

  trip.stats = counted.stats();
  trip.stats.rejected_rows = sink.rejected_rows();
  meter.finish();
  return result;
}

/// Imports a phyphox export directory into memory (stream_phyphox into a trip_collector).
/// Throws io_error on fatal problems (see the file comment).
[[nodiscard]] inline phyphox::import_result import_phyphox(const std::filesystem::path& dir,
                                                           const phyphox::import_options& options = {}) {
  return collect_import([&](trip_sink& out) { return stream_phyphox(dir, out, options); });
}

}  // namespace autocal::io
