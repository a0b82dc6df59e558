/// \file formats.hpp
/// The log formats autocal reads, their names, auto-detection, and the entry points that read
/// any of them: `stream_log` hands the samples to a trip_sink as they are read, in constant
/// memory (a trip_writer makes a trip directory of them: `autocal convert`); `import_log` keeps
/// them in a trip_data (stream_log into a trip_collector).
///
/// | format | input | importer |
/// |---|---|---|
/// | `trip` | trip directory (imu.csv, gps.csv, mag.csv) | stream_trip / read_trip (trip.hpp) |
/// | `comma2k19` | comma2k19 segment directory (processed_log/) | stream_comma2k19 / import_comma2k19 (comma2k19.hpp) |
/// | `sensorlog` | SensorLog (iOS) CSV file | stream_sensorlog / import_sensorlog (sensorlog.hpp) |
/// | `sensorlogger` | Sensor Logger (Android/iOS) export directory | stream_sensor_logger / import_sensor_logger (sensor_logger.hpp) |
/// | `phyphox` | phyphox export directory | stream_phyphox / import_phyphox (phyphox.hpp) |
/// | `gnsslogger` | GnssLogger text log | stream_gnsslogger / import_gnsslogger (gnsslogger.hpp) |
///
/// Detection looks only for signs that no other format shares; anything else is left to the
/// caller (`--from NAME`):
/// - a directory holding `imu.csv`: trip; holding `processed_log/`: comma2k19;
/// - a directory holding `Metadata.csv` and `TotalAcceleration.csv` (or `Accelerometer.csv` and
///   `Gravity.csv`, as iOS recordings have): sensorlogger;
/// - a directory holding `Accelerometer.csv` (or `Raw Data.csv`) whose header starts with the
///   quoted `"Time (s)"`: phyphox;
/// - a file whose first line names `loggingTime(txt)` or `accelerometerAccelerationX(G)`:
///   sensorlog;
/// - a file whose first line starts with `#` and that has a line starting with `Fix,`, `Raw,`,
///   `UncalAccel,`, `Accel,` or their `# Fix,`-style header lines within its first 256 KiB:
///   gnsslogger.
#pragma once

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "autocal/io/comma2k19.hpp"
#include "autocal/io/error.hpp"
#include "autocal/io/gnsslogger.hpp"
#include "autocal/io/phyphox.hpp"
#include "autocal/io/progress.hpp"
#include "autocal/io/sensor_logger.hpp"
#include "autocal/io/sensorlog.hpp"
#include "autocal/io/trip.hpp"

namespace autocal::io {

/// A log format autocal can import.
enum class log_format { trip, comma2k19, sensorlog, sensor_logger, phyphox, gnsslogger };

/// The name of a format as the command line takes it: trip, comma2k19, sensorlog, sensorlogger,
/// phyphox, gnsslogger.
[[nodiscard]] constexpr std::string_view name(log_format f) noexcept {
  switch (f) {
    case log_format::trip:
      return "trip";
    case log_format::comma2k19:
      return "comma2k19";
    case log_format::sensorlog:
      return "sensorlog";
    case log_format::sensor_logger:
      return "sensorlogger";
    case log_format::phyphox:
      return "phyphox";
    case log_format::gnsslogger:
      return "gnsslogger";
  }
  return "trip";
}

/// The names accepted by parse_format, for messages.
inline constexpr std::string_view format_names = "trip, comma2k19, sensorlog, sensorlogger, phyphox, gnsslogger";

/// The format of a name (case-insensitive; `sensor_logger` and `sensor-logger` also name
/// sensorlogger), or nothing.
[[nodiscard]] inline std::optional<log_format> parse_format(std::string_view text) {
  std::string s;
  for (char c : text) {
    if (c == ' ' || c == '\t') continue;
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
    if (c == '_' || c == '-') continue;
    s += c;
  }
  for (log_format f : {log_format::trip, log_format::comma2k19, log_format::sensorlog, log_format::sensor_logger,
                       log_format::phyphox, log_format::gnsslogger})
    if (s == name(f)) return f;
  return std::nullopt;
}

namespace format_detail {

[[nodiscard]] inline bool is_file(const std::filesystem::path& p) {
  std::error_code ec;
  return std::filesystem::is_regular_file(p, ec) && !ec;
}
[[nodiscard]] inline bool is_dir(const std::filesystem::path& p) {
  std::error_code ec;
  return std::filesystem::is_directory(p, ec) && !ec;
}

/// The first `max` bytes of a file (empty when unreadable).
[[nodiscard]] inline std::string head(const std::filesystem::path& p, std::size_t max) {
  std::string out;
  std::FILE* f = std::fopen(p.string().c_str(), "rb");
  if (f == nullptr) return out;
  out.resize(max);
  const std::size_t n = std::fread(out.data(), 1, max, f);
  std::fclose(f);
  out.resize(n);
  return out;
}

/// The first line of a text (without CR/LF, after a UTF-8 byte order mark).
[[nodiscard]] inline std::string_view first_line(std::string_view text) {
  if (text.size() >= 3 && static_cast<unsigned char>(text[0]) == 0xEF && static_cast<unsigned char>(text[1]) == 0xBB &&
      static_cast<unsigned char>(text[2]) == 0xBF)
    text.remove_prefix(3);
  const std::size_t nl = text.find('\n');
  std::string_view line = text.substr(0, nl);
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  return line;
}

[[nodiscard]] inline bool phyphox_header(const std::filesystem::path& p) {
  const std::string h = head(p, 4096);
  return first_line(h).substr(0, 10) == "\"Time (s)\"";
}

[[nodiscard]] inline bool gnsslogger_text(const std::string& text) {
  const std::string_view first = first_line(text);
  if (first.empty() || first.front() != '#') return false;
  static constexpr const char* markers[] = {"Fix,",   "Raw,",   "UncalAccel,",  "Accel,",
                                            "# Fix,", "# Raw,", "# UncalAccel,"};
  std::size_t at = 0;
  while (at < text.size()) {
    const std::size_t nl = text.find('\n', at);
    const std::string_view line =
        std::string_view(text).substr(at, nl == std::string::npos ? std::string::npos : nl - at);
    for (const char* m : markers)
      if (line.substr(0, std::strlen(m)) == m) return true;
    if (nl == std::string::npos) break;
    at = nl + 1;
  }
  return false;
}

}  // namespace format_detail

/// The format of a path when it is unambiguous (see the file comment), else nothing.
[[nodiscard]] inline std::optional<log_format> detect_format(const std::filesystem::path& path) {
  namespace fd = format_detail;
  if (fd::is_dir(path)) {
    if (fd::is_file(path / "imu.csv")) return log_format::trip;
    if (fd::is_dir(path / "processed_log")) return log_format::comma2k19;
    if (fd::is_file(path / "Metadata.csv") &&
        (fd::is_file(path / "TotalAcceleration.csv") ||
         (fd::is_file(path / "Accelerometer.csv") && fd::is_file(path / "Gravity.csv"))))
      return log_format::sensor_logger;
    if ((fd::is_file(path / "Accelerometer.csv") && fd::phyphox_header(path / "Accelerometer.csv")) ||
        (fd::is_file(path / "Raw Data.csv") && fd::phyphox_header(path / "Raw Data.csv")))
      return log_format::phyphox;
    return std::nullopt;
  }
  if (!fd::is_file(path)) return std::nullopt;
  const std::string text = fd::head(path, std::size_t(1) << 18);
  const std::string_view first = fd::first_line(text);
  if (first.find("loggingTime(txt)") != std::string_view::npos ||
      first.find("accelerometerAccelerationX(G)") != std::string_view::npos)
    return log_format::sensorlog;
  if (fd::gnsslogger_text(text)) return log_format::gnsslogger;
  return std::nullopt;
}

/// Streams a log of the given format into `out` (default options of each importer), in
/// constant memory: each kind of sample in increasing time, the kinds in the importer's order
/// (see each importer; a trip directory comes merged in time order). Rejections and notes go to
/// `sink` (merged into it, within its bounds); `progress` gets the bytes read of the input's
/// size. Returns what was read (`rejected_rows` counts the input's rejected rows). Throws
/// io_error on fatal problems, possibly after some samples were handed on (a trip_writer left
/// unclosed then removes its partial files).
inline trip_stats stream_log(log_format format, const std::filesystem::path& path, trip_sink& out, diagnostics& sink,
                             const progress_callback& progress = {}) {
  trip_stats stats;
  auto take = [&](const trip_data& trip) {
    stats = trip.stats;
    sink.merge(trip.warnings);
  };
  switch (format) {
    case log_format::trip: {
      diagnostics warnings;
      stats = stream_trip(path, out, warnings, {}, progress);
      sink.merge(warnings);
      break;
    }
    case log_format::comma2k19:
      take(stream_comma2k19(path, out, {}, progress).trip);
      break;
    case log_format::sensorlog:
      take(stream_sensorlog(path, out, {}, progress).trip);
      break;
    case log_format::sensor_logger:
      take(stream_sensor_logger(path, out, {}, progress).trip);
      break;
    case log_format::phyphox:
      take(stream_phyphox(path, out, {}, progress).trip);
      break;
    case log_format::gnsslogger:
      take(stream_gnsslogger(path, out, {}, progress).trip);
      break;
  }
  return stats;
}

/// Imports a log of the given format into a trip (stream_log into a trip_collector). The trip's
/// own `warnings` hold the importer's rejections and notes; they are also merged into `sink`.
/// Throws io_error on fatal problems.
[[nodiscard]] inline trip_data import_log(log_format format, const std::filesystem::path& path, diagnostics& sink) {
  trip_data trip;
  trip_collector collect(trip);
  trip.stats = stream_log(format, path, collect, trip.warnings);
  sink.merge(trip.warnings);
  return trip;
}

}  // namespace autocal::io
