/// \file state_file.hpp
/// A saved calibration as a JSON file (docs/persistence.md), written and read back exactly:
///
/// ```json
/// {
///   "format": "autocal-saved-calibration",
///   "version": 1,
///   "configuration": "accurate",
///   "status": "converged",
///   "quaternion_vs": [0.6890896212364753, 0.1275423125395364, -0.7033081872741498, 0.11935680177261664],
///   "reference_mount": "landscape",
///   "sigma_yaw_rad": 0.01282025298990975,
///   "up_phone": [0.9996479157853269, -0.003178702704117958, -0.026342746917721215],
///   "saved_at_trip_time_s": 299.98972388907475,
///   "saved_at_unix_time_s": 1797137016.2714972,
///   "drives": 1,
///   "events": 14,
///   "readable": {"yaw_deg": 20.10534090659471, "pitch_deg": -1.2502298402893108, "roll_deg": 0.4520004305363786, "sigma_yaw_deg": 0.7345463886118034}
/// }
/// ```
///
/// Numbers are written as the shortest text that reads back to the same double (std::to_chars)
/// and read with std::from_chars, so a record survives the round trip bit for bit. Angles that
/// the library uses are in radians; `readable` repeats them in degrees for people and is
/// checked against the quaternion when present (a hand edit of one but not the other is an
/// error, never a silent choice). Unknown members are ignored (a later version may add some);
/// `format` must be as above, `version` 1; missing members, wrong types, NaN, a non-unit
/// quaternion or up direction, an unknown status or reference mount are io_errors naming the
/// file, line and column of the offending value.
#pragma once

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <fstream>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>

#include <Eigen/Geometry>

#include "autocal/frames.hpp"
#include "autocal/io/calibration_json.hpp"
#include "autocal/io/detail/json_reader.hpp"
#include "autocal/io/error.hpp"
#include "autocal/persistence/saved_calibration.hpp"

namespace autocal::persistence {

/// The value of the file's "format" member.
inline constexpr std::string_view format_name = "autocal-saved-calibration";
/// Saved calibrations are small: a longer file is not one (and is not read whole).
inline constexpr std::size_t max_file_size = 1 << 20;

namespace detail {
inline std::string number_text(double v) {
  io::json_writer w;
  w.value(v);
  return w.str();
}
inline std::string string_text(std::string_view v) {
  io::json_writer w;
  w.value(v);
  return w.str();
}
template <class Vector>
std::string array_text(const Vector& v) {
  io::json_writer w;
  w.vector_value(v);
  std::string s = w.str();
  // One space after each comma, for people.
  std::string out;
  for (char c : s) {
    out += c;
    if (c == ',') out += ' ';
  }
  return out;
}
inline std::string optional_text(const std::optional<double>& v) { return v ? number_text(*v) : "null"; }

/// Mount Euler angles of a record in degrees: yaw, pitch, roll.
inline Eigen::Vector3d readable_angles(const saved_calibration& s) {
  const Eigen::Matrix3d r = s.rotation_vs.normalized().toRotationMatrix();
  const euler_zyx<double> a = mount_angles(r, s.reference);
  return Eigen::Vector3d(units::in_degrees(units::radians_of(a.yaw)),
                         units::in_degrees(units::radians_of(a.pitch)),
                         units::in_degrees(units::radians_of(a.roll)));
}

using io::detail::json_type;
using io::detail::json_value;

class record_reader {
 public:
  record_reader(const json_value& root, std::string file) : root_(root), file_(std::move(file)) {}

  [[noreturn]] void fail(const json_value& v, const std::string& message) const {
    throw io::io_error(file_, v.line, v.column, message);
  }
  const json_value& required(std::string_view key) const {
    const json_value* v = root_.find(key);
    if (!v) fail(root_, "missing member \"" + std::string(key) + "\" in the saved calibration");
    return *v;
  }
  const json_value* optional(std::string_view key) const {
    const json_value* v = root_.find(key);
    return v && !v->is(json_type::null) ? v : nullptr;
  }
  std::string string_of(const json_value& v, std::string_view key) const {
    if (!v.is(json_type::string))
      fail(v, std::string(key) + ": expected a string, found " + io::detail::name(v.type));
    return v.text;
  }
  double number_of(const json_value& v, std::string_view key) const {
    if (!v.is(json_type::number))
      fail(v, std::string(key) + ": expected a number, found " + io::detail::name(v.type));
    return v.number;
  }
  unsigned long long count_of(const json_value& v, std::string_view key) const {
    if (!v.is(json_type::number) || !v.integer_literal || v.text.empty() || v.text[0] == '-')
      fail(v, std::string(key) + ": expected a non-negative integer");
    unsigned long long n = 0;
    const std::from_chars_result r = std::from_chars(v.text.data(), v.text.data() + v.text.size(), n);
    if (r.ec != std::errc() || r.ptr != v.text.data() + v.text.size())
      fail(v, std::string(key) + ": integer " + v.text + " out of range");
    return n;
  }
  template <int N>
  Eigen::Matrix<double, N, 1> vector_of(const json_value& v, std::string_view key) const {
    if (!v.is(json_type::array) || v.items.size() != static_cast<std::size_t>(N))
      fail(v, std::string(key) + ": expected an array of " + std::to_string(N) + " numbers");
    Eigen::Matrix<double, N, 1> out;
    for (int i = 0; i < N; ++i) out(i) = number_of(v.items[static_cast<std::size_t>(i)], key);
    return out;
  }

 private:
  const json_value& root_;
  std::string file_;
};
}  // namespace detail

/// The record as the JSON text above (one member per line, ending with a newline).
[[nodiscard]] inline std::string to_json(const saved_calibration& s) {
  using detail::number_text;
  const Eigen::Quaterniond& q = s.rotation_vs;
  std::string o = "{\n";
  auto member = [&](std::string_view key, const std::string& value, bool last = false) {
    o += "  " + detail::string_text(key) + ": " + value + (last ? "\n" : ",\n");
  };
  member("format", detail::string_text(format_name));
  member("version", std::to_string(s.version));
  member("configuration", detail::string_text(s.configuration));
  member("status", detail::string_text(name(s.status)));
  member("quaternion_vs", detail::array_text(Eigen::Vector4d(q.w(), q.x(), q.y(), q.z())));
  member("reference_mount", detail::string_text(name(s.reference)));
  member("sigma_yaw_rad",
         detail::optional_text(s.yaw_sigma ? std::optional<double>(s.yaw_sigma->value()) : std::nullopt));
  member("up_phone", detail::array_text(s.up_phone));
  member("saved_at_trip_time_s",
         detail::optional_text(s.saved_at_trip_time ? std::optional<double>(s.saved_at_trip_time->value())
                                                    : std::nullopt));
  member("saved_at_unix_time_s",
         detail::optional_text(s.saved_at_unix_time ? std::optional<double>(s.saved_at_unix_time->value())
                                                    : std::nullopt));
  member("drives", std::to_string(s.drives));
  member("events", std::to_string(s.events));
  const Eigen::Vector3d a = detail::readable_angles(s);
  std::string readable = "{\"yaw_deg\": " + number_text(a(0)) + ", \"pitch_deg\": " + number_text(a(1)) +
                         ", \"roll_deg\": " + number_text(a(2)) + ", \"sigma_yaw_deg\": " +
                         (s.yaw_sigma ? number_text(units::in_degrees(*s.yaw_sigma)) : "null") + "}";
  member("readable", readable, true);
  o += "}\n";
  return o;
}

/// Reads a record from JSON text; `file` names it in errors (io_error file:line:column).
[[nodiscard]] inline saved_calibration parse_saved_calibration(std::string_view text, const std::string& file) {
  using detail::json_type;
  using detail::json_value;
  const json_value root = io::detail::parse_json(text, file);
  if (!root.is(json_type::object))
    throw io::io_error(file, root.line, root.column,
                       std::string("a saved calibration is a JSON object, found ") + io::detail::name(root.type));
  const detail::record_reader r(root, file);

  const json_value* format = root.find("format");
  if (!format)
    r.fail(root, "not an autocal saved calibration (no \"format\" member; `autocal calibrate --save FILE` "
                 "writes one)");
  if (r.string_of(*format, "format") != format_name)
    r.fail(*format, "not an autocal saved calibration (format \"" + format->text + "\", expected \"" +
                        std::string(format_name) + "\")");
  const json_value& version = r.required("version");
  if (!version.is(json_type::number) || !version.integer_literal)
    r.fail(version, "version: expected an integer");
  if (version.text != std::to_string(saved_calibration::current_version))
    r.fail(version, "unsupported version " + version.text + ": this autocal reads version " +
                        std::to_string(saved_calibration::current_version) +
                        (version.number > saved_calibration::current_version ? " (the file is from a newer autocal)"
                                                                             : ""));

  saved_calibration s;
  s.version = saved_calibration::current_version;
  s.configuration = r.string_of(r.required("configuration"), "configuration");

  const json_value& status = r.required("status");
  const std::string st = r.string_of(status, "status");
  if (st == name(calibration_status::converged)) s.status = calibration_status::converged;
  else if (st == name(calibration_status::warming_up)) s.status = calibration_status::warming_up;
  else r.fail(status, "status: expected \"converged\" or \"warming_up\", found \"" + st + "\"");

  const json_value& qv = r.required("quaternion_vs");
  const Eigen::Vector4d q = r.vector_of<4>(qv, "quaternion_vs");
  if (!(std::abs(q.norm() - 1) <= saved_unit_tolerance))
    r.fail(qv, "quaternion_vs is not a unit quaternion (norm " + detail::number_text(q.norm()) + ")");
  s.rotation_vs = Eigen::Quaterniond(q(0), q(1), q(2), q(3));

  const json_value& ref = r.required("reference_mount");
  const std::string ref_name = r.string_of(ref, "reference_mount");
  bool known = false;
  std::string names;
  for (reference_mount m : all_reference_mounts) {
    names += (names.empty() ? "" : ", ") + std::string(name(m));
    if (ref_name == name(m)) {
      s.reference = m;
      known = true;
    }
  }
  if (!known) r.fail(ref, "reference_mount: unknown \"" + ref_name + "\" (one of " + names + ")");

  const json_value& sigma = r.required("sigma_yaw_rad");
  if (!sigma.is(json_type::null)) {
    const double v = r.number_of(sigma, "sigma_yaw_rad");
    if (!(v >= 0)) r.fail(sigma, "sigma_yaw_rad: must not be negative");
    s.yaw_sigma = units::radians_of(v);
  } else if (s.status == calibration_status::converged) {
    r.fail(sigma, "sigma_yaw_rad: a converged calibration needs its yaw sigma (found null)");
  }

  const json_value& up = r.required("up_phone");
  s.up_phone = r.vector_of<3>(up, "up_phone");
  if (!(std::abs(s.up_phone.norm() - 1) <= saved_unit_tolerance))
    r.fail(up, "up_phone is not a unit vector (norm " + detail::number_text(s.up_phone.norm()) + ")");

  if (const json_value* t = r.optional("saved_at_trip_time_s"))
    s.saved_at_trip_time = r.number_of(*t, "saved_at_trip_time_s") * units::seconds;
  if (const json_value* t = r.optional("saved_at_unix_time_s"))
    s.saved_at_unix_time = r.number_of(*t, "saved_at_unix_time_s") * units::seconds;

  const json_value& drives = r.required("drives");
  s.drives = static_cast<std::size_t>(r.count_of(drives, "drives"));
  if (s.drives < 1) r.fail(drives, "drives: must be at least 1");
  s.events = static_cast<std::size_t>(r.count_of(r.required("events"), "events"));

  // The degrees for people, when present, must say what the quaternion says.
  if (const json_value* readable = r.optional("readable")) {
    if (!readable->is(json_type::object)) r.fail(*readable, "readable: expected an object");
    const Eigen::Vector3d a = detail::readable_angles(s);
    const char* keys[3] = {"yaw_deg", "pitch_deg", "roll_deg"};
    for (int i = 0; i < 3; ++i) {
      const json_value* v = readable->find(keys[i]);
      if (!v || v->is(json_type::null)) continue;
      const double x = r.number_of(*v, keys[i]);
      if (!(std::abs(wrap_pi(units::degrees(x - a(i)).value())) <= units::degrees(1e-6).value()))
        r.fail(*v, std::string("readable.") + keys[i] + " = " + v->text + " disagrees with quaternion_vs (" +
                       detail::number_text(a(i)) +
                       " deg): the quaternion is the truth; edit both or remove \"readable\"");
    }
    if (const json_value* v = readable->find("sigma_yaw_deg"); v && !v->is(json_type::null)) {
      const double x = r.number_of(*v, "sigma_yaw_deg");
      const double expected = s.yaw_sigma ? units::in_degrees(*s.yaw_sigma) : std::nan("");
      if (!(std::abs(x - expected) <= 1e-6 * std::max(1.0, std::abs(expected))))
        r.fail(*v, "readable.sigma_yaw_deg = " + v->text +
                       " disagrees with sigma_yaw_rad: edit both or remove \"readable\"");
    }
  }
  if (const std::optional<std::string> why = invalid_reason(s)) r.fail(root, *why);
  return s;
}

/// Reads a record from a file (io_error naming the file, and line and column when the content
/// is at fault).
[[nodiscard]] inline saved_calibration read_saved_calibration(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw io::io_error(path, 0, 0, "cannot open the saved calibration");
  std::string text;
  char buf[4096];
  while (in) {
    in.read(buf, sizeof buf);
    text.append(buf, static_cast<std::size_t>(in.gcount()));
    if (text.size() > max_file_size)
      throw io::io_error(path, 0, 0, "larger than " + std::to_string(max_file_size) +
                                         " bytes: not a saved calibration");
  }
  if (in.bad()) throw io::io_error(path, 0, 0, "read error");
  return parse_saved_calibration(text, path);
}

/// Writes a record to `path`, through `path`.tmp renamed over it, so that an interrupted write
/// never leaves half a file (the previous one stays). Throws std::invalid_argument for a record
/// that could not be read back (invalid_reason), io_error when the file cannot be written.
inline void write_saved_calibration(const std::string& path, const saved_calibration& s) {
  if (const std::optional<std::string> why = invalid_reason(s))
    throw std::invalid_argument("autocal: write_saved_calibration: " + *why);
  const std::string text = to_json(s);
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw io::io_error(tmp, 0, 0, "cannot open for writing");
    out << text;
    out.flush();
    if (!out) {
      std::remove(tmp.c_str());
      throw io::io_error(tmp, 0, 0, "write error");
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw io::io_error(path, 0, 0, "cannot replace the file");
  }
}

}  // namespace autocal::persistence
