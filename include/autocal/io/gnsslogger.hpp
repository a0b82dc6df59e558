/// \file gnsslogger.hpp
/// Importer of Google's GnssLogger text logs (`gnss_log_*.txt`) into trip samples.
///
/// **Format** (google/gps-measurement-tools, GNSSLogger `LOGGING_FORMAT.md`, Apache-2.0): one
/// text file of comma-separated records, each typed by its first field (`Accel`, `UncalAccel`,
/// `Gyro`, `UncalGyro`, `Mag`, `UncalMag`, `OrientationDeg`, `Fix`, `Raw`, `Status`, `Nav`,
/// `Agc`, `NMEA`, ...). Lines starting with `#` are comments; a comment `# Type,field,...`
/// names the fields of record type `Type`. The field lists differ between app versions (v2
/// logs have no `elapsedRealtimeNanos` in `Fix`, v3 adds it and more; Pixel 4 v2 writes
/// `MagXmicroT` where v3 writes `MagXMicroT`), so fields are read **by name** from the `#`
/// header lines (names compared case-insensitively) and the documented v3 order is used only
/// for a type that has no header line. Record types not listed above, and lines whose first
/// field is empty, are skipped and counted in one note.
///
/// **Units and signs.** Android sensor conventions (SensorEvent): accelerometer in m/s^2 with
/// the Android sign (face up at rest z = +9.81), gyroscope in rad/s right-handed, magnetometer in
/// microtesla (converted to tesla), all in the phone frame. Calibrated records are used when the
/// file has any; otherwise the uncalibrated ones with their logged bias (or drift) subtracted,
/// which is Android's definition of the calibrated value (`x_uncalib - x_bias`).
///
/// **Clock.** Every sample is placed on the boot clock: `t = elapsedRealtimeNanos * 1e-9` s.
/// Sensor records also carry `utcTimeMillis`, which GnssLogger computes as elapsedRealtime plus
/// an NTP-based boot time, so it adds nothing but millisecond rounding. A `Fix` is placed at its
/// own `elapsedRealtimeNanos` (Location.getElapsedRealtimeNanos, the fix time on the boot clock)
/// when the log has it (v3). Older logs only give `UnixTimeMillis` (the fix's UTC time); it is
/// mapped with `t = UnixTimeMillis * 1e-3 - offset`, where `offset` is the median of
/// `utcTimeMillis * 1e-3 - ChipsetElapsedRealtimeNanos * 1e-9` over `Raw` records (both from the
/// GNSS chipset's clock correlation) when present, else the median of
/// `utcTimeMillis * 1e-3 - elapsedRealtimeNanos * 1e-9` over the sensor records (the phone's
/// NTP wall clock: it can be off from GNSS time by tenths of a second; on the bundled Pixel 7 log
/// the two offsets differ by 0.47 s, so the first choice matters).
///
/// **Fixes.** By default only `GPS`-provider fixes are imported (the GNSS chipset's own
/// solution with Doppler speed); `FLP` (fused) and `NLP` (network) fixes are counted in a note.
/// When the log has no fix of the chosen providers, fixes of any provider are used, with a note.
/// Speed or accuracy < 0 is dropped (notice); an empty bearing gives no course.
///
/// **Attitude.** `OrientationDeg` holds `yawDeg, rollDeg, pitchDeg` from
/// SensorManager.getOrientation() (azimuth clockwise from magnetic north; pitch positive when the
/// top edge dips; roll positive when the right edge dips -- the AOSP code, not its Javadoc; see
/// the shared conventions notes). The rotation phone -> level frame (ENU-like, z up, magnetic
/// north) is `R = Rz(-azimuth) * Rx(-pitch) * Ry(+roll)`, whose getOrientation() gives back the
/// three angles (checked by the tests). In landscape GnssLogger adds the screen rotation (90 or
/// 270 deg) to the yaw: that only turns the level frame about its z axis, a fixed heading
/// reference as long as the screen does not rotate. The angles are logged rounded to whole
/// degrees, so the attitude is good to about 1 deg. Each IMU sample takes the orientation
/// interpolated (slerp) to its time.
///
/// **Merging.** Accelerometer records define the IMU samples; gyro and orientation values are
/// interpolated to each accelerometer time when two records bracket it at most
/// `max_interpolation_gap_s` apart, else the nearest record within `max_sensor_skew_s` is taken,
/// else the sample has none.
///
/// **Time order.** The records of each sensor type, and the imported fixes (on the boot clock,
/// after mapping), follow the trip reader's rule (detail/time_order.hpp, options `time_jump_s`,
/// `max_unconfirmed_jump_s`, `gap_warning_s`): a time that repeats or goes back rejects its
/// record (`time_not_increasing`); a jump of more than 1 s, and the first record of a type, wait
/// for the next record of that type: an isolated absurd time (1e308 ns, a jump of years) is
/// rejected alone as an outlier (`out_of_range`), at the start, in the middle or (beyond a day,
/// with nothing after it) at the end, and a genuine gap is kept (with a `time_gap` warning past
/// 60 s; the bundled Pixel 7 log has its magnetometer a minute apart).
///
/// **Rejections** (counted, warning with file:line:column): a field that does not parse, NaN or
/// infinity, an empty required field, a record with a different field count than its header, a
/// time that does not increase, latitude/longitude out of range or (0, 0), CSV syntax errors.
/// **Fatal** (io_error): unreadable or empty file, a `#` header line without a required field
/// (e.g. `AccelXMps2`), no accelerometer record at all, or every accelerometer record rejected.
///
/// **Streaming** (`stream_gnsslogger`, constant memory). Which records make the trip depends on
/// the whole file (calibrated records are used when the file has any; fixes of the chosen
/// providers when it has any; the clock relation is a median over every Raw or sensor record),
/// so the file is read in passes, each a `detail::record_reader` applying the same checks:
/// 1. every record is checked, reported and counted; the clock offsets go to spill buffers
///    (detail/spill.hpp: exact medians in constant memory);
/// 2. the chosen accelerometer records make the IMU samples; the gyro and OrientationDeg records
///    are read alongside by two more readers of the same file, each through a window holding the
///    two records around the current accelerometer time (detail/time_series.hpp: the same lookup
///    as on whole series);
/// 3. magnetometer records and fixes, in file order.
/// The later passes skip the lines of other record types without splitting them, and must find
/// the records the first one counted (else fatal: the file changed; a pipe is refused up front).
/// Samples go to
/// a trip_sink as they are made; the imu.csv columns are declared from the record types present,
/// the gps.csv columns from the fields of the `Fix` layouts. `import_gnsslogger` is this with a
/// trip_collector; results, warnings and their order are those of the former one-pass import.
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
#include "autocal/io/detail/time_series.hpp"
#include "autocal/io/csv.hpp"
#include "autocal/io/detail/spill.hpp"
#include "autocal/io/error.hpp"
#include "autocal/io/progress.hpp"
#include "autocal/io/trip.hpp"
#include "autocal/samples.hpp"
#include "autocal/units.hpp"

namespace autocal::io {

namespace gnsslogger {

/// How the fixes were put on the boot clock.
enum class fix_clock {
  none,                   ///< no fix imported
  elapsed_realtime,       ///< every fix carried its own elapsedRealtimeNanos (v3 logs)
  gnss_clock_relation,    ///< UnixTimeMillis mapped through Raw utcTimeMillis/ChipsetElapsedRealtimeNanos
  sensor_clock_relation,  ///< UnixTimeMillis mapped through the sensor records' utcTimeMillis
};

/// Importer settings.
struct import_options {
  csv_options csv{};
  /// Fix providers imported (exact, case-sensitive names as logged).
  std::vector<std::string> providers{"GPS"};
  /// When no fix of `providers` exists, import the fixes of every provider (with a note).
  bool fallback_to_any_provider = true;
  /// Attitude from OrientationDeg records.
  bool attitude = true;
  /// Import the magnetometer.
  bool magnetometer = true;
  /// Interpolate gyro / orientation when two records bracket the accelerometer time this close.
  double max_interpolation_gap_s = 0.1;
  /// Otherwise take the nearest record when it is this close.
  double max_sensor_skew_s = 0.05;
  /// A gap between consecutive records of one type (or fixes) longer than this gives a warning (s).
  double gap_warning_s = 60.0;
  /// A forward time step longer than this (s), and the first record of a type, wait for the next
  /// record of the type to confirm them (the trip reader's rule, detail/time_order.hpp).
  double time_jump_s = 1.0;
  /// A jump still unconfirmed at the end of the file is kept when at most this long (s).
  double max_unconfirmed_jump_s = 86400.0;
};

/// Records seen, by kind (accepted ones).
struct record_counts {
  std::size_t accel = 0, uncal_accel = 0, gyro = 0, uncal_gyro = 0, mag = 0, uncal_mag = 0;
  std::size_t orientation = 0, fix = 0, raw = 0, ignored = 0;
};

/// The imported trip and what the log said about itself.
struct import_result {
  trip_data trip;
  /// The `# Version: ...` header line's text after "Version:" (app version, platform, model).
  std::string version;
  record_counts records;
  /// Whether IMU samples come from the uncalibrated records (bias removed).
  bool uncalibrated_accel = false;
  bool uncalibrated_gyro = false;
  fix_clock clock = fix_clock::none;
  /// For the mapped fixes: t_boot = UnixTime - offset (s); NaN when unused.
  double utc_minus_boot_s = std::numeric_limits<double>::quiet_NaN();
  /// Median of utcTimeMillis - elapsedRealtimeNanos over the sensor records (s), NaN without any.
  double sensor_utc_minus_boot_s = std::numeric_limits<double>::quiet_NaN();
  /// Median of utcTimeMillis - ChipsetElapsedRealtimeNanos over Raw records (s), NaN without any.
  double gnss_utc_minus_boot_s = std::numeric_limits<double>::quiet_NaN();
};

namespace detail {

enum class record : unsigned char {
  accel,
  uncal_accel,
  gyro,
  uncal_gyro,
  mag,
  uncal_mag,
  orientation,
  fix,
  raw,
  count
};
inline constexpr std::size_t record_types = static_cast<std::size_t>(record::count);

inline constexpr std::array<std::string_view, record_types> record_names{
    "Accel", "UncalAccel", "Gyro", "UncalGyro", "Mag", "UncalMag", "OrientationDeg", "Fix", "Raw"};

/// Record types that exist but are not imported (skipped without a note).
inline constexpr std::array<std::string_view, 8> known_unused{"Status",          "Nav", "NMEA",      "Agc",
                                                              "GnssAntennaInfo", "Pos", "Ephemeris", "Alm"};

/// The fields read from each record type, in a fixed order; `required` of them must exist.
struct field_spec {
  std::array<std::string_view, 11> names{};
  std::size_t count = 0;
  std::size_t required = 0;
};

[[nodiscard]] inline field_spec wanted_fields(record r) {
  switch (r) {
    case record::accel:
      return {{"elapsedRealtimeNanos", "AccelXMps2", "AccelYMps2", "AccelZMps2", "utcTimeMillis"}, 5, 4};
    case record::uncal_accel:
      return {{"elapsedRealtimeNanos", "UncalAccelXMps2", "UncalAccelYMps2", "UncalAccelZMps2", "BiasXMps2",
               "BiasYMps2", "BiasZMps2", "utcTimeMillis"},
              8,
              4};
    case record::gyro:
      return {{"elapsedRealtimeNanos", "GyroXRadPerSec", "GyroYRadPerSec", "GyroZRadPerSec", "utcTimeMillis"}, 5, 4};
    case record::uncal_gyro:
      return {{"elapsedRealtimeNanos", "UncalGyroXRadPerSec", "UncalGyroYRadPerSec", "UncalGyroZRadPerSec",
               "DriftXRadPerSec", "DriftYRadPerSec", "DriftZRadPerSec", "utcTimeMillis"},
              8,
              4};
    case record::mag:
      return {{"elapsedRealtimeNanos", "MagXMicroT", "MagYMicroT", "MagZMicroT", "utcTimeMillis"}, 5, 4};
    case record::uncal_mag:
      return {{"elapsedRealtimeNanos", "UncalMagXMicroT", "UncalMagYMicroT", "UncalMagZMicroT", "BiasXMicroT",
               "BiasYMicroT", "BiasZMicroT", "utcTimeMillis"},
              8,
              4};
    case record::orientation:
      return {{"elapsedRealtimeNanos", "yawDeg", "rollDeg", "pitchDeg", "utcTimeMillis"}, 5, 4};
    case record::fix:
      return {{"Provider", "LatitudeDegrees", "LongitudeDegrees", "AltitudeMeters", "SpeedMps", "AccuracyMeters",
               "BearingDegrees", "UnixTimeMillis", "elapsedRealtimeNanos"},
              9,
              3};
    case record::raw:
      return {{"utcTimeMillis", "ChipsetElapsedRealtimeNanos"}, 2, 0};
    case record::count:
      break;
  }
  return {};
}

/// The documented (v3) field lists, used for a record type without a `#` header line.
[[nodiscard]] inline std::vector<std::string_view> documented_fields(record r) {
  switch (r) {
    case record::accel:
      return {"Accel", "utcTimeMillis", "elapsedRealtimeNanos", "AccelXMps2", "AccelYMps2", "AccelZMps2"};
    case record::uncal_accel:
      return {"UncalAccel",      "utcTimeMillis",   "elapsedRealtimeNanos",
              "UncalAccelXMps2", "UncalAccelYMps2", "UncalAccelZMps2",
              "BiasXMps2",       "BiasYMps2",       "BiasZMps2"};
    case record::gyro:
      return {"Gyro", "utcTimeMillis", "elapsedRealtimeNanos", "GyroXRadPerSec", "GyroYRadPerSec", "GyroZRadPerSec"};
    case record::uncal_gyro:
      return {"UncalGyro",           "utcTimeMillis",       "elapsedRealtimeNanos",
              "UncalGyroXRadPerSec", "UncalGyroYRadPerSec", "UncalGyroZRadPerSec",
              "DriftXRadPerSec",     "DriftYRadPerSec",     "DriftZRadPerSec"};
    case record::mag:
      return {"Mag", "utcTimeMillis", "elapsedRealtimeNanos", "MagXMicroT", "MagYMicroT", "MagZMicroT"};
    case record::uncal_mag:
      return {"UncalMag",        "utcTimeMillis", "elapsedRealtimeNanos", "UncalMagXMicroT", "UncalMagYMicroT",
              "UncalMagZMicroT", "BiasXMicroT",   "BiasYMicroT",          "BiasZMicroT"};
    case record::orientation:
      return {"OrientationDeg", "utcTimeMillis", "elapsedRealtimeNanos", "yawDeg", "rollDeg", "pitchDeg"};
    case record::fix:
      return {"Fix",
              "Provider",
              "LatitudeDegrees",
              "LongitudeDegrees",
              "AltitudeMeters",
              "SpeedMps",
              "AccuracyMeters",
              "BearingDegrees",
              "UnixTimeMillis",
              "SpeedAccuracyMps",
              "BearingAccuracyDegrees",
              "elapsedRealtimeNanos",
              "VerticalAccuracyMeters",
              "MockLocation",
              "NumberOfUsedSignals",
              "VerticalSpeedAccuracyMps",
              "SolutionType"};
    case record::raw:
      return {};  // only read through a header line (too long to guess)
    case record::count:
      break;
  }
  return {};
}

[[nodiscard]] inline bool iequal(std::string_view a, std::string_view b) noexcept {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    char x = a[i], y = b[i];
    if (x >= 'A' && x <= 'Z') x = static_cast<char>(x - 'A' + 'a');
    if (y >= 'A' && y <= 'Z') y = static_cast<char>(y - 'A' + 'a');
    if (x != y) return false;
  }
  return true;
}

[[nodiscard]] inline std::string_view trim(std::string_view s) noexcept {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

/// Where each wanted field of a record type is, and how many fields its records have.
struct layout {
  static constexpr std::size_t absent = static_cast<std::size_t>(-1);
  std::array<std::size_t, 11> index{};
  /// Field count of a record per its header (0 = no header: any count with the fields is fine).
  std::size_t fields = 0;
  bool from_header = false;
};

/// Layout of `r` from header names (names[0] is the type itself); `missing` gets the first
/// required field that is absent (empty when all are there).
[[nodiscard]] inline layout make_layout(record r, const std::vector<std::string_view>& names, bool from_header,
                                        std::string_view& missing) {
  const field_spec spec = wanted_fields(r);
  layout l;
  l.index.fill(layout::absent);
  l.fields = from_header ? names.size() : 0;
  l.from_header = from_header;
  missing = {};
  for (std::size_t k = 0; k < spec.count; ++k) {
    for (std::size_t i = 1; i < names.size(); ++i)
      if (iequal(trim(names[i]), spec.names[k])) {
        l.index[k] = i;
        break;
      }
    if (k < spec.required && l.index[k] == layout::absent && missing.empty()) missing = spec.names[k];
  }
  if (r == record::fix && missing.empty() && l.index[7] == layout::absent && l.index[8] == layout::absent)
    missing = "UnixTimeMillis";
  return l;
}

/// R (phone -> level, z up, ENU-like) from Android getOrientation() angles in radians:
/// Rz(-azimuth) * Rx(-pitch) * Ry(+roll).
[[nodiscard]] inline mat3<double> rotation_from_orientation(double azimuth, double pitch, double roll) {
  return rot_z(-azimuth) * rot_x(-pitch) * rot_y(roll);
}

}  // namespace detail

/// Android getOrientation()'s angles (azimuth, pitch, roll in radians) of a rotation matrix
/// phone -> world, per AOSP SensorManager: azimuth = atan2(R[1], R[4]), pitch = asin(-R[7]),
/// roll = atan2(-R[6], R[8]) (row-major R[i] ). The inverse of the attitude this importer builds.
[[nodiscard]] inline std::array<double, 3> android_orientation_angles(const mat3<double>& r) {
  const double s = std::clamp(-r(2, 1), -1.0, 1.0);
  return {std::atan2(r(0, 1), r(1, 1)), std::asin(s), std::atan2(-r(2, 0), r(2, 2))};
}

/// The attitude quaternion (phone -> level frame, z up, Hamilton) of an OrientationDeg record.
[[nodiscard]] inline Eigen::Quaterniond attitude_from_orientation_deg(double yaw_deg, double roll_deg,
                                                                      double pitch_deg) {
  const double d = units::radians_per_degree;
  const mat3<double> r = detail::rotation_from_orientation(yaw_deg * d, pitch_deg * d, roll_deg * d);
  Eigen::Quaterniond q(r);
  q.normalize();
  return q;
}

namespace detail {

/// One accepted record, as record_reader hands it on.
struct parsed_record {
  record type = record::count;
  std::size_t line = 0;
  /// Sensor records: boot time (s), value minus its bias (uncalibrated types), or for
  /// OrientationDeg (yaw, roll, pitch) in degrees; utcTimeMillis when given.
  double t = 0.0;
  vec3<double> v = vec3<double>::Zero();
  bool has_utc = false;
  double utc_ms = 0.0;
  /// Raw: utcTimeMillis * 1e-3 - ChipsetElapsedRealtimeNanos * 1e-9 (s).
  double raw_offset = 0.0;
  /// Fix: its provider (valid until the next record), values, times, the column of its latitude,
  /// and which optional fields its layout has (for the gps.csv columns).
  std::string_view provider;
  gps_fix fix;
  double unix_s = std::numeric_limits<double>::quiet_NaN();
  double boot_s = std::numeric_limits<double>::quiet_NaN();
  std::size_t column = 0;
  /// Where its time field starts (a Fix: elapsedRealtimeNanos when given, else UnixTimeMillis).
  std::size_t time_column = 0;
  gps_columns fields{};
};

/// Reads a GnssLogger file record by record with the importer's checks: `#` lines update the
/// record layouts; the records of the `wanted` types are checked (field count, numbers, and for
/// sensor records the time order per type, detail/time_order.hpp: a record is returned once the
/// next record of its type has settled its time) and the accepted ones returned, in file order
/// within each type. With a `sink` (the first pass) every problem is reported and counted,
/// unknown types are counted, the version is read; without one (the later passes, which re-read
/// records the first pass reported) problems are skipped silently, and lines of other known types
/// are skipped unsplit. Every pass accepts exactly the same records of a type, since the checks
/// depend only on the record, the layouts in force and the records of the type around it.
class record_reader {
 public:
  record_reader(const std::filesystem::path& file, const csv_options& csv, diagnostics* sink,
                const std::array<bool, record_types>& wanted, const io::detail::time_order_options& rule)
      : reader_(file, csv), name_(file.string()), sink_(sink), wanted_(wanted) {
    for (std::size_t r = 0; r < record_types; ++r) {
      std::string_view missing;
      layouts_[r] = make_layout(static_cast<record>(r), documented_fields(static_cast<record>(r)), false, missing);
      order_[r] = io::detail::time_order<sensor_value>(rule);
    }
  }
  record_reader(const record_reader&) = delete;
  record_reader& operator=(const record_reader&) = delete;

  /// The next accepted record of a wanted type; false at the end of the file.
  bool next(parsed_record& out) {
    for (;;) {
      if (ready_ < record_types && order_[ready_].pop_row(held_)) {
        out.type = held_.sample.type;
        out.line = held_.line;
        out.t = held_.t;
        out.v = held_.sample.v;
        out.has_utc = held_.sample.has_utc;
        out.utc_ms = held_.sample.utc_ms;
        return true;
      }
      ready_ = record_types;
      if (at_end_) {  // the records still held, type by type
        if (finished_ == record_types) return false;
        ready_ = finished_++;
        reporter rep{this, ready_};
        order_[ready_].finish(rep);
        continue;
      }
      if (!next_record(out)) {
        at_end_ = true;
        continue;
      }
      if (out.type == record::fix || out.type == record::raw) return true;  // no time order here
      const std::size_t r = static_cast<std::size_t>(out.type);
      reporter rep{this, r};
      if (order_[r].take_in_order(rep, out.t, out.line, out.time_column)) return true;  // out holds it
      in_.sample = {out.type, out.v, out.has_utc, out.utc_ms};
      in_.t = out.t;
      in_.line = out.line;
      in_.column = out.time_column;
      order_[r].offer(rep, in_);
      ready_ = r;
    }
  }

  /// Rows seen (records, comments, malformed rows), in the first pass.
  [[nodiscard]] std::size_t lines_seen() const noexcept { return lines_seen_; }
  /// Records of unknown types, and their names for the note (first pass).
  [[nodiscard]] std::size_t ignored() const noexcept { return ignored_; }
  [[nodiscard]] const std::string& ignored_types() const noexcept { return ignored_types_; }
  /// Rejected records per type.
  [[nodiscard]] const std::array<std::size_t, record_types>& rejected() const noexcept { return rejected_; }
  /// The `# Version: ...` text, when the file has one.
  [[nodiscard]] const std::string& version() const noexcept { return version_; }

 private:
  /// Where the time order of type r reports (the reader's sink and counts).
  struct reporter {
    record_reader* reader;
    std::size_t r;
    void reject_at(issue k, std::size_t line, std::size_t column, std::string_view msg) {
      ++reader->rejected_[r];
      if (reader->sink_ != nullptr) reader->sink_->report(k, reader->name_, line, column, msg.empty() ? name(k) : msg);
    }
    void notice_at(issue k, std::size_t line, std::size_t column, std::string_view msg) {
      if (reader->sink_ != nullptr) reader->sink_->report(k, reader->name_, line, column, msg);
    }
    [[nodiscard]] bool wanted(issue k) const noexcept {
      return reader->sink_ != nullptr && reader->sink_->wants_message(k);
    }
    void count_accepted() noexcept {}
    [[nodiscard]] std::string time_label() const {
      return "'" + std::string(record_names[r]) + "' elapsedRealtimeNanos (here in s): ";
    }
  };

  /// A sensor record waiting for its time-order decision (its time and line are the held row's).
  struct sensor_value {
    record type = record::count;
    vec3<double> v = vec3<double>::Zero();
    bool has_utc = false;
    double utc_ms = 0.0;
  };

  /// Reads on to the next record of a wanted type that passes its checks but the time order, into
  /// out; false at the end of the file.
  bool next_record(parsed_record& out) {
    while (sink_ != nullptr ? reader_.next(row_) : reader_.next_if(row_, [this](std::string_view l) { return keep(l); })) {
      ++lines_seen_;
      if (!row_.ok()) {
        if (sink_ != nullptr)
          sink_->report(row_.status == csv_row_status::line_too_long ? issue::line_too_long : issue::malformed_row,
                        name_, row_.line, row_.error_column, describe(row_.status, reader_.options()));
        continue;
      }
      const std::string_view first = trim(row_[0].text);
      if (!first.empty() && first.front() == '#') {
        header_line(first);
        continue;
      }
      std::size_t r = record_types;
      for (std::size_t k = 0; k < record_types; ++k)
        if (first == record_names[k]) r = k;
      if (r == record_types) {
        if (sink_ != nullptr && std::find(known_unused.begin(), known_unused.end(), first) == known_unused.end()) {
          ++ignored_;
          if (ignored_types_.size() < 80 &&
              ignored_types_.find("'" + io::detail::excerpt(first, 16) + "'") == std::string::npos)
            ignored_types_ += (ignored_types_.empty() ? "'" : ", '") + io::detail::excerpt(first, 16) + "'";
        }
        continue;
      }
      if (!wanted_[r]) continue;
      if (parse(static_cast<record>(r), out)) return true;
    }
    return false;
  }

  /// Whether a raw line may hold something this pass needs: a `#` line, or anything that does not
  /// start with the name of a known type this pass does not want.
  [[nodiscard]] bool keep(std::string_view line) const noexcept {
    if (line.empty() || line.front() == '#') return true;
    auto starts = [&](std::string_view name) {
      return line.size() > name.size() && line.compare(0, name.size(), name) == 0 && line[name.size()] == ',';
    };
    for (std::size_t k = 0; k < record_types; ++k)
      if (starts(record_names[k])) return wanted_[k];
    for (std::string_view u : known_unused)
      if (starts(u)) return false;
    return true;
  }

  void header_line(std::string_view first) {
    // A comment; "# Type,field,..." names a record type's fields.
    const std::string_view type = trim(first.substr(1));
    const std::size_t version_at = type.find("Version:");
    if (version_at != std::string_view::npos && row_.size() == 1 && sink_ != nullptr)
      version_ = std::string(trim(type.substr(version_at + 8)));
    if (row_.size() < 2) return;
    for (std::size_t r = 0; r < record_types; ++r) {
      if (type != record_names[r]) continue;
      std::vector<std::string_view> names;
      names.reserve(row_.size());
      names.push_back(type);
      for (std::size_t i = 1; i < row_.size(); ++i) names.push_back(row_[i].text);
      std::string_view missing;
      const layout l = make_layout(static_cast<record>(r), names, true, missing);
      if (!missing.empty() && static_cast<record>(r) != record::raw)
        throw io_error(name_, row_.line, row_[0].column,
                       "the '# " + std::string(type) + "' header line has no field '" + std::string(missing) +
                           "' (the fields are read by name)");
      layouts_[r] = l;
      header_line_[r] = row_.line;
    }
  }

  void reject(std::size_t r, issue k, std::size_t column, const std::string& message) {
    ++rejected_[r];
    if (sink_ != nullptr) sink_->report(k, name_, row_.line, column, message);
  }

  /// Checks the current row as a record of type `type`; true with `out` filled when accepted.
  bool parse(record type, parsed_record& out) {
    const std::size_t r = static_cast<std::size_t>(type);
    const layout& l = layouts_[r];
    const field_spec spec = wanted_fields(type);
    const csv_row& row = row_;

    if (type == record::raw) {
      // Only for the clock relation; Raw records are not imported, so bad ones are skipped.
      if (l.index[0] == layout::absent || l.index[1] == layout::absent) return false;
      if (l.index[0] >= row.size() || l.index[1] >= row.size()) return false;
      const parsed_number utc = parse_number(row[l.index[0]].text);
      const parsed_number ern = parse_number(row[l.index[1]].text);
      if (!(utc.ok() && ern.ok() && utc.value > 0.0 && ern.value > 0.0)) return false;
      out.type = type;
      out.line = row.line;
      out.raw_offset = utc.value * 1e-3 - ern.value * 1e-9;
      return true;
    }

    // Field count.
    std::size_t needed = 0;
    for (std::size_t k = 0; k < spec.count; ++k)
      if (l.index[k] != layout::absent) needed = std::max(needed, l.index[k] + 1);
    if ((l.from_header && row.size() != l.fields) || row.size() < needed) {
      const std::size_t expected = l.from_header ? l.fields : needed;
      const std::size_t col = row.size() > expected ? row[expected].column : row.end_column;
      reject(r, issue::wrong_field_count, col,
             sink_ == nullptr ? std::string()
                              : "'" + std::string(record_names[r]) + "' record with " + std::to_string(row.size()) +
                                    " fields, expected " + std::to_string(expected) +
                                    (l.from_header ? " as its header line " + std::to_string(header_line_[r]) + " says"
                                                   : " (documented field order)"));
      return false;
    }

    // Reads wanted field k: true with a value, false when empty or bad (bad also rejects the record).
    bool bad = false;
    auto get = [&](std::size_t k, double& v) -> bool {
      if (bad || l.index[k] == layout::absent) return false;
      const csv_field& f = row[l.index[k]];
      std::size_t column = f.column;
      const parsed_number p = parse_number(f, column);
      if (p.ok()) {
        v = p.value;
        return true;
      }
      if (p.status == number_status::empty) return false;
      bad = true;
      const std::string what = p.status == number_status::non_finite     ? "is not finite"
                               : p.status == number_status::out_of_range ? "is beyond double range"
                                                                         : "is not a number";
      reject(r, p.status == number_status::non_finite ? issue::non_finite : issue::bad_number, column,
             sink_ == nullptr ? std::string()
                              : "'" + std::string(record_names[r]) + "' field '" + std::string(spec.names[k]) +
                                    "': '" + io::detail::excerpt(f.text) + "' " + what);
      return false;
    };
    auto require = [&](std::size_t k, double& v) -> bool {
      if (get(k, v)) return true;
      if (bad) return false;
      bad = true;
      const std::size_t column = l.index[k] != layout::absent ? row[l.index[k]].column : 1;
      reject(r, issue::missing_value, column,
             sink_ == nullptr ? std::string()
                              : "'" + std::string(record_names[r]) + "' field '" + std::string(spec.names[k]) +
                                    "': required value is empty");
      return false;
    };
    auto check_time = [&](double t) -> bool {
      if (!(t > 0.0)) {
        reject(r, issue::out_of_range, row[l.index[0]].column,
               "'" + std::string(record_names[r]) + "': elapsedRealtimeNanos must be positive");
        return false;
      }
      return true;
    };

    if (type == record::fix) {
      double lat = 0, lon = 0, alt = 0, speed = 0, acc = 0, bearing = 0, unix_ms = 0, ern = 0;
      if (!require(1, lat) || !require(2, lon)) return false;
      const bool has_alt = get(3, alt), has_speed = get(4, speed), has_acc = get(5, acc), has_bearing = get(6, bearing),
                 has_unix = get(7, unix_ms), has_ern = get(8, ern);
      if (bad) return false;
      if (!(std::abs(lat) <= 90.0) || !(std::abs(lon) <= 180.0) || (lat == 0.0 && lon == 0.0)) {
        reject(r, issue::out_of_range, row[l.index[1]].column,
               "'Fix' without a valid position (lat " + io::detail::short_number(lat) + ", lon " +
                   io::detail::short_number(lon) + ")");
        return false;
      }
      if (!(has_ern && ern > 0.0) && !(has_unix && unix_ms > 0.0)) {
        reject(r, issue::missing_value, row.end_column,
               "'Fix' without a time (UnixTimeMillis and elapsedRealtimeNanos empty)");
        return false;
      }
      out.type = type;
      out.line = row.line;
      out.provider = trim(row[l.index[0]].text);
      out.column = row[l.index[1]].column;
      out.unix_s = (has_unix && unix_ms > 0.0) ? unix_ms * 1e-3 : std::numeric_limits<double>::quiet_NaN();
      out.boot_s = (has_ern && ern > 0.0) ? ern * 1e-9 : std::numeric_limits<double>::quiet_NaN();
      out.time_column = row[l.index[(has_ern && ern > 0.0) ? 8 : 7]].column;
      out.fields = {l.index[3] != layout::absent, l.index[4] != layout::absent, l.index[6] != layout::absent,
                    l.index[5] != layout::absent};
      gps_fix f;
      f.latitude = units::radians_of(lat * io::detail::radians_per_degree);
      f.longitude = units::radians_of(lon * io::detail::radians_per_degree);
      if (has_alt) f.altitude = alt * units::meters;
      if (has_speed) {
        if (speed >= 0.0)
          f.speed = speed * units::meters_per_second;
        else if (sink_ != nullptr)
          sink_->report(issue::optional_value_dropped, name_, row.line, row[l.index[4]].column,
                        "negative speed dropped");
      }
      if (has_acc) {
        if (acc >= 0.0)
          f.horizontal_accuracy = acc * units::meters;
        else if (sink_ != nullptr)
          sink_->report(issue::optional_value_dropped, name_, row.line, row[l.index[5]].column,
                        "negative accuracy dropped");
      }
      if (has_bearing) f.course = io::detail::course_of_degrees(bearing);
      out.fix = f;
      return true;
    }

    // Sensor records: time, three values, optional bias (uncalibrated), optional utcTimeMillis.
    double ern = 0, x = 0, y = 0, z = 0;
    if (!require(0, ern) || !require(1, x) || !require(2, y) || !require(3, z)) return false;
    const bool uncal = type == record::uncal_accel || type == record::uncal_gyro || type == record::uncal_mag;
    double b[3] = {0, 0, 0};
    if (uncal) {
      for (std::size_t k = 0; k < 3; ++k) (void)get(4 + k, b[k]);  // an empty bias counts as zero
    }
    double utc_ms = 0;
    const bool has_utc = get(uncal ? 7 : 4, utc_ms);
    if (bad) return false;
    const double t = ern * 1e-9;
    if (!check_time(t)) return false;
    out.time_column = row[l.index[0]].column;
    out.type = type;
    out.line = row.line;
    out.t = t;
    out.v = vec3<double>(x - b[0], y - b[1], z - b[2]);  // OrientationDeg: yaw, roll, pitch (no bias)
    out.has_utc = has_utc;
    out.utc_ms = utc_ms;
    return true;
  }

  csv_reader reader_;
  csv_row row_;
  std::string name_;
  diagnostics* sink_;
  std::array<bool, record_types> wanted_;
  std::array<layout, record_types> layouts_{};
  std::array<std::size_t, record_types> header_line_{};
  /// The time order of each sensor record type; the type whose accepted records are ready.
  std::array<io::detail::time_order<sensor_value>, record_types> order_{};
  io::detail::held_row<sensor_value> in_{}, held_{};
  std::size_t ready_ = record_types, finished_ = 0;
  bool at_end_ = false;
  std::array<std::size_t, record_types> rejected_{};
  std::size_t lines_seen_ = 0, ignored_ = 0;
  std::string ignored_types_, version_;
};

/// The wanted-types mask of one type.
[[nodiscard]] inline std::array<bool, record_types> only(record r) {
  std::array<bool, record_types> w{};
  w[static_cast<std::size_t>(r)] = true;
  return w;
}

/// A vector series (accelerometer, gyro, magnetometer) of one record type, re-read from the file.
class vector_source {
 public:
  vector_source(const std::filesystem::path& file, const csv_options& csv, record type,
                const io::detail::time_order_options& rule)
      : reader_(file, csv, nullptr, only(type), rule) {}
  bool next(double& t, vec3<double>& v) {
    if (!reader_.next(rec_)) return false;
    t = rec_.t;
    v = rec_.v;
    ++count_;
    return true;
  }
  /// Records returned so far.
  [[nodiscard]] std::size_t count() const noexcept { return count_; }

 private:
  record_reader reader_;
  parsed_record rec_;
  std::size_t count_ = 0;
};

/// The OrientationDeg series as attitude quaternions, re-read from the file.
class orientation_source {
 public:
  orientation_source(const std::filesystem::path& file, const csv_options& csv,
                     const io::detail::time_order_options& rule)
      : reader_(file, csv, nullptr, only(record::orientation), rule) {}
  bool next(double& t, Eigen::Quaterniond& q) {
    if (!reader_.next(rec_)) return false;
    t = rec_.t;
    // v = (yaw, roll, pitch), the field order of wanted_fields.
    q = gnsslogger::attitude_from_orientation_deg(rec_.v.x(), rec_.v.y(), rec_.v.z());
    ++count_;
    return true;
  }
  /// Records returned so far.
  [[nodiscard]] std::size_t count() const noexcept { return count_; }

 private:
  record_reader reader_;
  parsed_record rec_;
  std::size_t count_ = 0;
};

/// The later passes must see the records the first one counted: a pipe, or a log still being
/// written, cannot be read again; fatal rather than a silently shorter trip.
inline void check_pass(const std::string& name, const char* what, std::size_t first_pass, std::size_t this_pass) {
  if (first_pass != this_pass)
    throw io_error(name, 0, 0,
                   "the file changed between the passes over it (" + std::to_string(first_pass) + " " + what +
                       " records, then " + std::to_string(this_pass) +
                       "): a GnssLogger log is read several times and must be a regular file that is not being "
                       "written");
}

}  // namespace detail
}  // namespace gnsslogger

/// Streams one GnssLogger text log into `out` in constant memory (see the file comment). The
/// result's `trip` holds the stats and warnings, no samples. `progress` gets the bytes read of
/// the file's size (the passes scaled into one). Throws io_error on fatal problems.
[[nodiscard]] inline gnsslogger::import_result stream_gnsslogger(const std::filesystem::path& file, trip_sink& out,
                                                                 const gnsslogger::import_options& options = {},
                                                                 const progress_callback& progress = {}) {
  namespace gd = gnsslogger::detail;
  using gd::record;
  gnsslogger::import_result result;
  trip_data& trip = result.trip;
  diagnostics& sink = trip.warnings;
  const std::string name = file.string();

  std::error_code ec;
  if (std::filesystem::is_directory(file, ec))
    throw io_error(name, 0, 0, "is a directory: a GnssLogger log is one text file");
  if (std::filesystem::exists(file, ec) && !std::filesystem::is_regular_file(file, ec))
    throw io_error(name, 0, 0, "not a regular file: a GnssLogger log is read in several passes (no pipe)");
  const std::uint64_t size = io::detail::file_size_or_zero(file);
  // Work: the first pass, then up to three readers for the IMU and one for magnetometer and fixes.
  read_progress scan_meter(progress, size, size * 5);
  csv_options csv = options.csv;
  csv.progress = &scan_meter;
  const io::detail::time_order_options rule = io::detail::importer_time_rule(options);

  // Pass 1: every record checked and reported; counts, clock offsets, providers.
  std::array<bool, gd::record_types> all{};
  all.fill(true);
  std::array<std::size_t, gd::record_types> accepted{};
  io::detail::spill<double> sensor_offsets, gnss_offsets;
  bool any_wanted = false;
  gps_columns fix_columns;
  auto wanted = [&](std::string_view p) {
    return std::find(options.providers.begin(), options.providers.end(), p) != options.providers.end();
  };
  std::size_t lines_seen = 0;
  std::array<std::size_t, gd::record_types> rejected{};
  {
    gd::record_reader scan(file, csv, &sink, all, rule);
    gd::parsed_record rec;
    while (scan.next(rec)) {
      const std::size_t r = static_cast<std::size_t>(rec.type);
      ++accepted[r];
      if (rec.type == record::raw) {
        gnss_offsets.push(rec.raw_offset);
      } else if (rec.type == record::fix) {
        any_wanted = any_wanted || wanted(rec.provider);
        fix_columns.altitude = fix_columns.altitude || rec.fields.altitude;
        fix_columns.speed = fix_columns.speed || rec.fields.speed;
        fix_columns.course = fix_columns.course || rec.fields.course;
        fix_columns.horizontal_accuracy = fix_columns.horizontal_accuracy || rec.fields.horizontal_accuracy;
      } else if (rec.has_utc && rec.utc_ms > 0.0) {
        sensor_offsets.push(rec.utc_ms * 1e-3 - rec.t);
      }
    }
    lines_seen = scan.lines_seen();
    rejected = scan.rejected();
    result.version = scan.version();
    result.records.ignored = scan.ignored();
    if (lines_seen == 0)
      throw io_error(name, 1, 1, "empty file: expected a GnssLogger log ('#' header lines and records)");
    if (scan.ignored() > 0)
      sink.report(issue::note, name, 0, 0,
                  std::to_string(scan.ignored()) + " records of unknown type skipped (" + scan.ignored_types() + ")");
  }
  auto count = [&](record r) { return accepted[static_cast<std::size_t>(r)]; };
  result.records.accel = count(record::accel);
  result.records.uncal_accel = count(record::uncal_accel);
  result.records.gyro = count(record::gyro);
  result.records.uncal_gyro = count(record::uncal_gyro);
  result.records.mag = count(record::mag);
  result.records.uncal_mag = count(record::uncal_mag);
  result.records.orientation = count(record::orientation);
  result.records.fix = count(record::fix);
  result.records.raw = count(record::raw);

  // Accelerometer: calibrated when the log has any, else uncalibrated minus bias.
  const bool use_uncal_accel = count(record::accel) == 0 && count(record::uncal_accel) > 0;
  const record acc_type = use_uncal_accel ? record::uncal_accel : record::accel;
  result.uncalibrated_accel = use_uncal_accel;
  if (count(acc_type) == 0) {
    const std::size_t rej = rejected[0] + rejected[1];
    throw io_error(name, 0, 0,
                   rej > 0 ? "no usable accelerometer record: all " + std::to_string(rej) +
                                 " Accel/UncalAccel records were rejected"
                           : "no accelerometer record ('Accel' or 'UncalAccel'): not a GnssLogger log with sensors, "
                             "or sensors were not logged");
  }
  if (use_uncal_accel)
    sink.report(issue::note, name, 0, 0, "no 'Accel' records: IMU from 'UncalAccel' minus its logged bias");
  const bool use_uncal_gyro = count(record::gyro) == 0 && count(record::uncal_gyro) > 0;
  const record gyro_type = use_uncal_gyro ? record::uncal_gyro : record::gyro;
  result.uncalibrated_gyro = use_uncal_gyro;
  const bool have_gyro = count(gyro_type) > 0;
  const bool have_orientation = options.attitude && count(record::orientation) > 0;
  const record mag_type = count(record::mag) == 0 ? record::uncal_mag : record::mag;
  const bool have_mag = options.magnetometer && count(mag_type) > 0;
  const bool have_fixes = count(record::fix) > 0;
  result.sensor_utc_minus_boot_s = io::detail::exact_median(sensor_offsets);
  result.gnss_utc_minus_boot_s = io::detail::exact_median(gnss_offsets);

  // The later passes, each re-reading the file for its record types (the meter goes on where the
  // first pass left it, scaled to the work that remains).
  const std::uint64_t passes = 1 + 1 + (have_gyro ? 1 : 0) + (have_orientation ? 1 : 0) + (have_mag || have_fixes ? 1 : 0);
  read_progress meter(progress, size, size * passes);
  meter.advance(scan_meter.bytes_read());
  csv.progress = &meter;

  counting_sink counted(out);
  counted.declare(imu_columns{have_gyro, have_orientation});

  // Pass 2: IMU samples from the accelerometer records, gyro and orientation alongside them
  // through windows of two records each.
  {
    gd::vector_source acc(file, csv, acc_type, rule);
    std::optional<gd::vector_source> gyro_src;
    std::optional<gd::orientation_source> orientation_src;
    std::optional<io::detail::stream_window<vec3<double>, gd::vector_source>> gyro;
    std::optional<io::detail::stream_window<Eigen::Quaterniond, gd::orientation_source>> orientation;
    if (have_gyro) {
      gyro_src.emplace(file, csv, gyro_type, rule);
      gyro.emplace(*gyro_src);
    }
    if (have_orientation) {
      orientation_src.emplace(file, csv, rule);
      orientation.emplace(*orientation_src);
    }
    double t = 0.0;
    vec3<double> f;
    while (acc.next(t, f)) {
      imu_sample s;
      s.t = t * units::seconds;
      s.specific_force = acceleration3::from_si(f);
      if (gyro)
        if (const std::optional<vec3<double>> w =
                io::detail::linear_at(*gyro, t, options.max_interpolation_gap_s, options.max_sensor_skew_s))
          s.angular_rate = angular_velocity3::from_si(*w);
      if (orientation)
        s.attitude = io::detail::slerp_at(*orientation, t, options.max_interpolation_gap_s, options.max_sensor_skew_s);
      counted.imu(s);
    }
    if (gyro) gyro->drain();
    if (orientation) orientation->drain();
    gd::check_pass(name, "accelerometer", count(acc_type), acc.count());
    if (gyro_src) gd::check_pass(name, "gyro", count(gyro_type), gyro_src->count());
    if (orientation_src) gd::check_pass(name, "OrientationDeg", count(record::orientation), orientation_src->count());
  }

  // Pass 3: magnetometer samples and fixes, in file order.
  const bool take_all = !any_wanted && options.fallback_to_any_provider && have_fixes;
  if (take_all)
    sink.report(issue::note, name, 0, 0,
                "no fix from the chosen providers: importing the fixes of every provider (" +
                    std::to_string(count(record::fix)) + ")");
  std::size_t skipped_providers = 0;
  std::string skipped_names;
  bool mapped = false;
  if (have_mag || have_fixes) {
    std::array<bool, gd::record_types> want{};
    want[static_cast<std::size_t>(record::fix)] = true;
    if (have_mag) want[static_cast<std::size_t>(mag_type)] = true;
    gd::record_reader reader(file, csv, nullptr, want, rule);
    if (have_fixes) counted.declare(fix_columns);
    gd::parsed_record rec;
    std::size_t mags = 0, fixes = 0;
    // The chosen fixes in the time order of their boot-clock times.
    io::detail::stream_reporter fix_report(&sink, name, "'Fix' time (boot clock, s): ");
    io::detail::time_order<gps_fix> fix_order(rule);
    io::detail::held_row<gps_fix> fix_in{};
    auto take_fix = [&](const io::detail::held_row<gps_fix>& h) { counted.gps(h.sample); };
    while (reader.next(rec)) {
      if (rec.type != record::fix) {
        ++mags;
        magnetometer_sample s;
        s.t = rec.t * units::seconds;
        const vec3<double> b = rec.v * io::detail::tesla_per_microtesla;
        s.field = magnetic_field3::from_si(b);
        counted.mag(s);
        continue;
      }
      ++fixes;
      if (!take_all && !wanted(rec.provider)) {
        ++skipped_providers;
        const std::string provider(rec.provider);
        if (skipped_names.find("'" + provider + "'") == std::string::npos && skipped_names.size() < 60)
          skipped_names += (skipped_names.empty() ? "'" : ", '") + io::detail::excerpt(provider, 12) + "'";
        continue;
      }
      double t = rec.boot_s;
      if (!std::isfinite(t)) {
        const double offset =
            std::isfinite(result.gnss_utc_minus_boot_s) ? result.gnss_utc_minus_boot_s : result.sensor_utc_minus_boot_s;
        if (!std::isfinite(offset)) {
          sink.report(issue::missing_value, name, rec.line, rec.column,
                      "'Fix' has only UnixTimeMillis and the log has no clock relation to map it onto the boot clock");
          continue;
        }
        t = rec.unix_s - offset;
        mapped = true;
        result.utc_minus_boot_s = offset;
      }
      fix_in.sample = rec.fix;
      fix_in.sample.t = t * units::seconds;
      fix_in.t = t;
      fix_in.line = rec.line;
      fix_in.column = rec.time_column;
      fix_order.push(fix_report, fix_in, take_fix);
    }
    fix_order.finish(fix_report, take_fix);
    if (have_mag) gd::check_pass(name, "magnetometer", count(mag_type), mags);
    gd::check_pass(name, "Fix", count(record::fix), fixes);
  }
  if (skipped_providers > 0)
    sink.report(issue::note, name, 0, 0,
                std::to_string(skipped_providers) + " fixes of other providers not imported (" + skipped_names + ")");
  const trip_stats stats = counted.stats();
  if (stats.gps_fixes > 0)
    result.clock = !mapped                                       ? gnsslogger::fix_clock::elapsed_realtime
                   : std::isfinite(result.gnss_utc_minus_boot_s) ? gnsslogger::fix_clock::gnss_clock_relation
                                                                 : gnsslogger::fix_clock::sensor_clock_relation;
  if (result.clock == gnsslogger::fix_clock::sensor_clock_relation)
    sink.report(issue::note, name, 0, 0,
                "fixes without elapsedRealtimeNanos mapped through the sensors' utcTimeMillis (the phone's wall "
                "clock): their times may be off by its error against GNSS time");

  trip.stats = stats;
  trip.stats.rejected_rows = sink.rejected_rows();
  meter.finish();
  return result;
}

/// Imports one GnssLogger text log into memory (stream_gnsslogger into a trip_collector).
/// Throws io_error on fatal problems (see the file comment).
[[nodiscard]] inline gnsslogger::import_result import_gnsslogger(const std::filesystem::path& file,
                                                                 const gnsslogger::import_options& options = {}) {
  return collect_import([&](trip_sink& out) { return stream_gnsslogger(file, out, options); });
}


}  // namespace autocal::io
