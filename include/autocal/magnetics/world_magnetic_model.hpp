/// \file world_magnetic_model.hpp
/// The World Magnetic Model (WMM, NOAA NCEI / British Geological Survey): the Earth's main
/// magnetic field at a place and time, and a tilt-compensated compass built on it.
///
/// - `read_wmm_coefficients` parses NOAA's coefficient file (WMM.COF: an "epoch name date"
///   header, rows `n m g h g_rate h_rate` for degree n = 1..12 and order m = 0..n in nT and
///   nT/yr, then a line of 9s). Bad input is an `io::io_error` naming file, line and column.
/// - `basic_world_magnetic_model<T>` evaluates the model as NOAA's WMM technical report
///   (Chulliat et al., "The US/UK World Magnetic Model for 2020-2025", and its 2025-2030
///   successor) prescribes: geodetic -> geocentric spherical coordinates on WGS84,
///   Schmidt semi-normalised associated Legendre functions to degree 12, the field in spherical
///   components, rotated back to the geodetic frame; the secular variation likewise; then the
///   elements X, Y, Z, H, F, D, I, GV and their rates. T = double (`world_magnetic_model`) or
///   float (`world_magnetic_model_float`) is the arithmetic inside; results are typed.
/// - Every result carries a `wmm_status`: date outside epoch..epoch + 5, height outside the
///   model's -1..850 km, the blackout (H < 2000 nT) and caution (H < 6000 nT) zones around the
///   magnetic poles, invalid input. `ok()` is false outside the model's validity: the numbers
///   are still there, but the model does not vouch for them.
/// - `magnetic_declination` (empty when the model is not valid there) and
///   `tilt_compensated_heading` (a phone-frame axis's heading from the magnetometer and the
///   gravity reading, declination applied) for a compass.
///
/// Frames: X north, Y east, Z down (nT), geodetic (ellipsoid normal) at the point; declination D
/// clockwise from true north toward east, inclination I positive downward. Accuracy against
/// NOAA's published test values: docs/magnetics.md and tests/test_magnetics.cpp.
///
/// Units: typed (Boost.Units, SI) at the boundary; nanotesla and decimal years inside, the
/// coefficient file's own units. Rates are SI (T/s, rad/s) at the boundary: "per year" is a
/// Julian year of 365.25 d (`seconds_per_year`), and `in_nanotesla_per_year` /
/// `in_degrees_per_year` undo `nanotesla_per_year` / `degrees_per_year` (to the last bit or so).
/// Times are decimal years (2024.5 = 2024-07-02 at 0h in NOAA's convention, see `decimal_year`).
#pragma once

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <fstream>
#include <istream>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "autocal/frames.hpp"
#include "autocal/geodesy/wgs84.hpp"
#include "autocal/io/error.hpp"
#include "autocal/units.hpp"

namespace autocal::magnetics {

// ---------------------------------------------------------------------------------------------
// Units.
//
// units.hpp already has `units::magnetic_flux_density` (SI, tesla) and `units::microtesla`; the
// WMM speaks nanotesla and "per year", so these helpers convert at the boundary.

/// One year of the secular variation in seconds: the Julian year, 365.25 d = 31 557 600 s.
inline constexpr double seconds_per_year = 365.25 * 86400.0;

/// A rate of change of magnetic flux density (SI: T/s).
using flux_density_rate = boost::units::quantity<boost::units::divide_typeof_helper<
    boost::units::si::magnetic_flux_density, boost::units::si::time>::type>;

/// A flux density given in nanotesla: `nanotesla(48000.0)`.
[[nodiscard]] inline units::magnetic_flux_density nanotesla(double value_nt) {
  return units::magnetic_flux_density::from_value(value_nt * 1e-9);
}
/// A flux density's value in nanotesla.
[[nodiscard]] inline double in_nanotesla(units::magnetic_flux_density b) { return b.value() * 1e9; }
/// A rate given in nanotesla per (Julian) year.
[[nodiscard]] inline flux_density_rate nanotesla_per_year(double value) {
  return flux_density_rate::from_value(value * 1e-9 / seconds_per_year);
}
/// A rate's value in nanotesla per (Julian) year.
[[nodiscard]] inline double in_nanotesla_per_year(flux_density_rate r) {
  return r.value() * seconds_per_year * 1e9;
}
/// An angular rate given in degrees per (Julian) year.
[[nodiscard]] inline units::angular_velocity degrees_per_year(double value) {
  return units::angular_velocity::from_value(value * units::radians_per_degree / seconds_per_year);
}
/// An angular rate's value in degrees per (Julian) year.
[[nodiscard]] inline double in_degrees_per_year(units::angular_velocity w) {
  return w.value() * seconds_per_year / units::radians_per_degree;
}

// ---------------------------------------------------------------------------------------------
// Calendar.

/// NOAA's decimal year of a calendar date at 0h (the WMM software's MAG_DateToYear):
///   t = year + (day_of_year - 1) / days_in_year,   days_in_year = 366 in leap years, else 365.
/// So 2025-01-01 is 2025.0 and 2024-07-02 is 2024.5. Throws std::invalid_argument for a date
/// that does not exist (month 13, 30 February, ...).
[[nodiscard]] inline double decimal_year(int year, int month, int day) {
  const bool leap = (year % 4 == 0 && year % 100 != 0) || year % 400 == 0;
  static constexpr std::array<int, 12> days_in_month{31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
  if (month < 1 || month > 12) throw std::invalid_argument("decimal_year: month must be 1..12");
  const int month_days = days_in_month[static_cast<std::size_t>(month - 1)] + (leap && month == 2 ? 1 : 0);
  if (day < 1 || day > month_days)
    throw std::invalid_argument("decimal_year: day " + std::to_string(day) + " does not exist in month " +
                                std::to_string(month));
  int day_of_year = day;
  for (int m = 1; m < month; ++m)
    day_of_year += days_in_month[static_cast<std::size_t>(m - 1)] + (leap && m == 2 ? 1 : 0);
  return year + (day_of_year - 1) / (leap ? 366.0 : 365.0);
}

// ---------------------------------------------------------------------------------------------
// Coefficients.

/// The degree of the WMM's expansion (main field and secular variation alike).
inline constexpr int wmm_max_degree = 12;
/// Storage for degrees 0..12, orders 0..n: (12 + 1)(12 + 2)/2 = 91 (index 0, n = 0, unused).
inline constexpr std::size_t wmm_coefficient_count =
    static_cast<std::size_t>((wmm_max_degree + 1) * (wmm_max_degree + 2) / 2);

/// The Gauss coefficients of one WMM release, in the coefficient file's units.
struct wmm_coefficients {
  /// Epoch t0 of the model, decimal year (2025.0); the model is valid for t0 <= t <= t0 + 5.
  double epoch = 0;
  /// Model name and release date as the header gives them ("WMM-2025", "11/13/2024").
  std::string model_name;
  std::string release_date;
  /// Highest degree n present (12 for the WMM).
  int degree = 0;
  /// g_n^m, h_n^m (nT) and their secular variation (nT/yr) at index(n, m); h_n^0 = 0.
  std::array<double, wmm_coefficient_count> g{}, h{}, g_rate{}, h_rate{};

  /// Index of (n, m): n (n + 1) / 2 + m.
  [[nodiscard]] static constexpr std::size_t index(int n, int m) {
    return static_cast<std::size_t>(n * (n + 1) / 2 + m);
  }
};

namespace detail {

/// Longest line a coefficient file may have (NOAA's are 48 bytes).
inline constexpr std::size_t cof_max_line_length = 1024;

/// One whitespace-separated field of a line, with its 1-based byte column.
struct cof_field {
  std::string_view text;
  std::size_t column = 0;
};

/// Reads lines of at most cof_max_line_length bytes; LF or CRLF; skips a UTF-8 BOM on line 1
/// (columns then count from after it, as error.hpp says).
class cof_line_reader {
 public:
  cof_line_reader(std::istream& in, std::string file) : in_(in), file_(std::move(file)) {}

  /// Next line into `line()`; false at end of file.
  bool next() {
    line_.clear();
    if (at_end_) return false;
    bool any = false, newline = false;
    char c = 0;
    while (in_.get(c)) {
      any = true;
      if (c == '\n') {
        newline = true;
        break;
      }
      if (line_.size() >= cof_max_line_length)
        throw io::io_error(file_, number_ + 1, cof_max_line_length + 1,
                           "line longer than " + std::to_string(cof_max_line_length) +
                               " bytes: not a WMM coefficient file");
      line_.push_back(c);
    }
    if (in_.bad()) throw io::io_error(file_, 0, 0, "read error");
    if (!any) {
      at_end_ = true;
      return false;
    }
    ++number_;
    if (!newline) at_end_ = unterminated_ = true;
    if (!line_.empty() && line_.back() == '\r') line_.pop_back();
    if (number_ == 1 && line_.compare(0, 3, "\xEF\xBB\xBF") == 0) line_.erase(0, 3);
    return true;
  }

  [[nodiscard]] const std::string& line() const noexcept { return line_; }
  [[nodiscard]] std::size_t number() const noexcept { return number_; }
  /// The position of the end of the file (after next() returned false): just after the last
  /// line's text when it has no line end, else column 1 of the line after the last.
  [[nodiscard]] std::size_t end_line() const noexcept { return unterminated_ ? number_ : number_ + 1; }
  [[nodiscard]] std::size_t end_column() const noexcept { return unterminated_ ? last_length_ + 1 : 1; }

  /// The fields of the current line (the first `Max` of them; the count may exceed it).
  template <std::size_t Max>
  std::size_t split(std::array<cof_field, Max>& out) {
    last_length_ = line_.size();
    std::size_t count = 0, i = 0;
    const std::string_view s(line_);
    while (i < s.size()) {
      while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
      if (i >= s.size()) break;
      const std::size_t start = i;
      while (i < s.size() && s[i] != ' ' && s[i] != '\t') ++i;
      if (count < Max) out[count] = {s.substr(start, i - start), start + 1};
      ++count;
    }
    return count;
  }

  /// Throws an io_error at the current line.
  [[noreturn]] void fail(std::size_t column, const std::string& message) const {
    throw io::io_error(file_, number_, column, message);
  }

 private:
  std::istream& in_;
  std::string file_;
  std::string line_;
  std::size_t number_ = 0;
  std::size_t last_length_ = 0;
  bool at_end_ = false;
  bool unterminated_ = false;
};

/// A field as quoted in a message: at most 32 bytes, control and non-ASCII bytes as '?'.
[[nodiscard]] inline std::string cof_quote(std::string_view text) {
  std::string q;
  for (const char ch : text.substr(0, 32)) {
    const auto b = static_cast<unsigned char>(ch);
    q += b < 0x20 || b >= 0x7f ? '?' : ch;
  }
  if (text.size() > 32) q += "...";
  return "'" + q + "'";
}

/// A decimal number filling the whole field (std::from_chars, correctly rounded), finite.
[[nodiscard]] inline double cof_number(const cof_line_reader& r, const cof_field& f, const char* what) {
  double v = 0;
  const char* first = f.text.data();
  const char* last = first + f.text.size();
  if (first != last && *first == '+') ++first;
  const std::from_chars_result res = std::from_chars(first, last, v, std::chars_format::general);
  if (res.ec != std::errc() || res.ptr != last || !std::isfinite(v))
    r.fail(f.column, "bad number " + cof_quote(f.text) + " for " + what);
  return v;
}

/// A non-negative integer filling the whole field.
[[nodiscard]] inline int cof_integer(const cof_line_reader& r, const cof_field& f, const char* what) {
  int v = 0;
  const char* first = f.text.data();
  const char* last = first + f.text.size();
  const std::from_chars_result res = std::from_chars(first, last, v);
  if (res.ec != std::errc() || res.ptr != last || v < 0)
    r.fail(f.column, "bad integer " + cof_quote(f.text) + " for " + what);
  return v;
}

/// NOAA's end marker: a line of nothing but 9s (at least four; NOAA writes 48).
[[nodiscard]] inline bool cof_is_end_marker(std::string_view line) {
  std::size_t a = 0, b = line.size();
  while (a < b && (line[a] == ' ' || line[a] == '\t')) ++a;
  while (b > a && (line[b - 1] == ' ' || line[b - 1] == '\t')) --b;
  if (b - a < 4) return false;
  for (std::size_t i = a; i < b; ++i)
    if (line[i] != '9') return false;
  return true;
}

}  // namespace detail

/// Parses a WMM coefficient file (NOAA's WMM.COF layout) from a stream; `file_name` is used in
/// error messages only. The layout, whitespace-separated:
///   line 1:   epoch model-name release-date          e.g. "2025.0  WMM-2025  11/13/2024"
///   then:     n m g h g_rate h_rate                   one row per (n, m), n = 1..N, m = 0..n in
///                                                     this order, nT and nT/yr, h = 0 for m = 0
///   then:     a line of 9s (the end marker); further 9s lines and blank lines may follow.
/// N is the last complete degree before the end marker (1..12). Blank lines are skipped; LF or
/// CRLF; a UTF-8 BOM is skipped. Anything else (a bad number, a missing or extra field, a row out
/// of order, a degree above 12, an incomplete degree, a missing end marker, content after it)
/// throws io::io_error with the file, the 1-based line and the column of the offending field (the
/// end of the line for a missing field, the end of the file for a truncated file).
[[nodiscard]] inline wmm_coefficients read_wmm_coefficients(std::istream& in, const std::string& file_name) {
  detail::cof_line_reader r(in, file_name);
  std::array<detail::cof_field, 8> f{};
  wmm_coefficients c;

  // Header.
  bool have_header = false;
  while (r.next()) {
    const std::size_t k = r.split(f);
    if (k == 0) continue;
    if (k != 3)
      r.fail(k > 3 ? f[3].column : r.line().size() + 1,
             "expected the header 'epoch model-name release-date' (3 fields), found " + std::to_string(k) +
                 " field" + (k == 1 ? "" : "s"));
    c.epoch = detail::cof_number(r, f[0], "the epoch (decimal year)");
    c.model_name = std::string(f[1].text);
    c.release_date = std::string(f[2].text);
    have_header = true;
    break;
  }
  if (!have_header)
    throw io::io_error(file_name, r.end_line(), r.end_column(),
                       "empty file: expected the header 'epoch model-name release-date'");

  // Rows, in NOAA's order.
  int n_expected = 1, m_expected = 0;
  bool ended = false;
  while (r.next()) {
    const std::string& line = r.line();
    const std::size_t k = r.split(f);
    if (k == 0) continue;
    if (detail::cof_is_end_marker(line)) {
      if (ended) continue;
      if (m_expected != 0 || n_expected == 1)
        r.fail(f[0].column, "end marker before the coefficients are complete: expected the row n = " +
                      std::to_string(n_expected) + ", m = " + std::to_string(m_expected));
      c.degree = n_expected - 1;
      ended = true;
      continue;
    }
    if (ended) r.fail(f[0].column, "unexpected content after the end marker (a line of 9s)");
    if (k < 6)
      r.fail(line.size() + 1, "truncated row: expected 6 fields 'n m g h g_rate h_rate', found " +
                                  std::to_string(k));
    if (k > 6) r.fail(f[6].column, "unexpected field after the 6 of a coefficient row");
    const int n = detail::cof_integer(r, f[0], "the degree n");
    const int m = detail::cof_integer(r, f[1], "the order m");
    if (n != n_expected)
      r.fail(f[0].column, "expected the row n = " + std::to_string(n_expected) + ", m = " +
                              std::to_string(m_expected) + " (rows in order), found n = " + std::to_string(n));
    if (m != m_expected)
      r.fail(f[1].column, "expected the row n = " + std::to_string(n_expected) + ", m = " +
                              std::to_string(m_expected) + " (rows in order), found m = " + std::to_string(m));
    if (n > wmm_max_degree)
      r.fail(f[0].column, "degree " + std::to_string(n) + " exceeds the WMM's " + std::to_string(wmm_max_degree) +
                              " (high-resolution models are not supported)");
    const std::size_t i = wmm_coefficients::index(n, m);
    c.g[i] = detail::cof_number(r, f[2], "g");
    c.h[i] = detail::cof_number(r, f[3], "h");
    c.g_rate[i] = detail::cof_number(r, f[4], "the secular variation of g");
    c.h_rate[i] = detail::cof_number(r, f[5], "the secular variation of h");
    if (m == 0 && c.h[i] != 0) r.fail(f[3].column, "h must be 0 for m = 0");
    if (m == 0 && c.h_rate[i] != 0) r.fail(f[5].column, "the secular variation of h must be 0 for m = 0");
    if (m == n) {
      ++n_expected;
      m_expected = 0;
    } else {
      ++m_expected;
    }
  }
  if (!ended) {
    const std::string row = "the row n = " + std::to_string(n_expected) + ", m = " + std::to_string(m_expected);
    const std::string what = n_expected > wmm_max_degree ? std::string("the end marker (a line of 9s)")
                             : m_expected == 0 && n_expected > 1 ? row + " or the end marker (a line of 9s)"
                                                                 : row;
    throw io::io_error(file_name, r.end_line(), r.end_column(),
                       "unexpected end of file (truncated?): expected " + what);
  }
  return c;
}

/// Reads a WMM coefficient file from a path (see the stream overload). A file that cannot be
/// opened is an io_error for the file as a whole.
[[nodiscard]] inline wmm_coefficients read_wmm_coefficients(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw io::io_error(path, 0, 0, "cannot open the WMM coefficient file");
  return read_wmm_coefficients(in, path);
}

// ---------------------------------------------------------------------------------------------
// Results.

/// Where a point stands with respect to NOAA's zones of unreliable declination (WMM report,
/// section "blackout zones"): around the magnetic poles the horizontal field is weak and compass
/// headings degrade.
enum class field_zone : unsigned char {
  normal,    ///< H >= 6000 nT
  caution,   ///< 2000 nT <= H < 6000 nT: compasses "may be degraded"
  blackout,  ///< H < 2000 nT: compasses are unreliable; the model's declination is not to be used
};

/// NOAA's zone limits on the horizontal intensity H.
inline constexpr double blackout_horizontal_nt = 2000.0;
inline constexpr double caution_horizontal_nt = 6000.0;
/// The model's height range above the WGS84 ellipsoid (WMM2025 technical report: -1 .. 850 km).
inline constexpr double min_height_m = -1000.0;
inline constexpr double max_height_m = 850000.0;
/// Grid variation is given in NOAA's polar-stereographic regions, |geodetic latitude| >= 55 deg.
inline constexpr double grid_variation_min_latitude_deg = 55.0;

/// Whether the model vouches for a result.
struct wmm_status {
  /// Latitude within [-90, 90] deg, longitude within [-360, 360] deg, all inputs finite, the
  /// point not at the Earth's centre. When false every number of the result is NaN.
  bool inputs_valid = false;
  /// epoch <= t <= epoch + 5 (decimal years, ends included).
  bool within_epoch = false;
  /// -1 km <= height <= 850 km above the ellipsoid.
  bool height_in_range = false;
  /// NOAA's zone from the computed H (normal when the inputs are invalid).
  field_zone zone = field_zone::normal;

  /// The model is valid here and now: valid inputs, within the epoch and the height range, not in
  /// the blackout zone. (The caution zone is valid but flagged in `zone`.)
  [[nodiscard]] bool ok() const noexcept {
    return inputs_valid && within_epoch && height_in_range && zone != field_zone::blackout;
  }
};

/// The magnetic elements at a point.
struct magnetic_elements {
  /// X (north), Y (east), Z (down): the field in the local geodetic frame (ellipsoid normal).
  units::magnetic_flux_density north{}, east{}, down{};
  /// H = sqrt(X^2 + Y^2), F = sqrt(H^2 + Z^2).
  units::magnetic_flux_density horizontal{}, total{};
  /// D = atan2(Y, X) in (-pi, pi], clockwise from true north (east positive).
  units::angle declination{};
  /// I = atan2(Z, H) in [-pi/2, pi/2], positive when the field points down.
  units::angle inclination{};
  /// Grid variation, only in NOAA's polar regions (|geodetic latitude| >= 55 deg):
  /// GV = D - lambda north of 55 N, GV = D + lambda south of 55 S, wrapped to (-pi, pi].
  std::optional<units::angle> grid_variation{};
};

/// The secular variation (rate of change per unit time) of each element.
struct magnetic_elements_rate {
  /// dX/dt, dY/dt, dZ/dt from the secular-variation coefficients, rotated as the field.
  flux_density_rate north{}, east{}, down{};
  /// dH/dt = (X dX + Y dY)/H, dF/dt = (X dX + Y dY + Z dZ)/F.
  flux_density_rate horizontal{}, total{};
  /// dD/dt = (X dY - Y dX)/H^2, dI/dt = (H dZ - Z dH)/F^2.
  units::angular_velocity declination{}, inclination{};
  /// dGV/dt = dD/dt where GV is given.
  std::optional<units::angular_velocity> grid_variation{};
};

/// One evaluation of the model.
struct wmm_result {
  magnetic_elements field{};
  magnetic_elements_rate secular_variation{};
  wmm_status status{};

  /// The field vector (X, Y, Z): north, east, down.
  [[nodiscard]] magnetic_field3 ned() const { return {field.north, field.east, field.down}; }
  /// The field vector in the world frame W of frames.hpp: East-North-Up = (Y, X, -Z).
  [[nodiscard]] magnetic_field3 enu() const { return {field.east, field.north, -field.down}; }
};

/// The field in plain numbers, nanotesla (the evaluation's inside, before the elements are formed).
template <class T>
struct wmm_field_nt {
  /// X, Y, Z in nT and their rates in nT/yr, geodetic north-east-down.
  T north = T(0), east = T(0), down = T(0);
  T north_rate = T(0), east_rate = T(0), down_rate = T(0);
  /// Geocentric spherical coordinates of the point: latitude phi' (rad) and radius r (m).
  T geocentric_latitude = T(0), radius = T(0);
};

// ---------------------------------------------------------------------------------------------
// The model.

/// The World Magnetic Model with arithmetic in T (float or double).
///
/// The geomagnetic potential of the report is
///   V(r, phi', lambda, t) = a sum_{n=1}^{12} (a/r)^{n+1} sum_{m=0}^{n}
///                           (g_n^m(t) cos m lambda + h_n^m(t) sin m lambda) P_n^m(sin phi'),
/// a = 6 371 200 m the geomagnetic reference radius, P_n^m the Schmidt semi-normalised associated
/// Legendre functions, with the coefficients linear in time:
///   g_n^m(t) = g_n^m(t0) + (t - t0) dg_n^m/dt,   and likewise h.
/// Steps:
/// 1. Geodetic (phi, lambda, h) -> geocentric spherical (phi', lambda, r) on WGS84
///    (geodesy/wgs84.hpp: a_e = 6 378 137 m, f = 1/298.257223563, e^2 = f (2 - f)):
///      R_c = a_e / sqrt(1 - e^2 sin^2 phi),  p = (R_c + h) cos phi,  z = (R_c (1 - e^2) + h) sin phi,
///      r = sqrt(p^2 + z^2),  sin phi' = z/r,  cos phi' = p/r.
/// 2. The field in spherical components (north X', east Y', down Z'), B = -grad V:
///      X' = -sum_n (a/r)^{n+2} sum_m (g cos m lambda + h sin m lambda) dP_n^m/dphi'
///      Y' =  1/cos phi' sum_n (a/r)^{n+2} sum_m m (g sin m lambda - h cos m lambda) P_n^m
///      Z' = -sum_n (n + 1) (a/r)^{n+2} sum_m (g cos m lambda + h sin m lambda) P_n^m
///    and the same with dg/dt, dh/dt for the secular variation dX'/dt, dY'/dt, dZ'/dt.
/// 3. Rotation to the geodetic frame by psi = phi' - phi:
///      X = X' cos psi - Z' sin psi,  Y = Y',  Z = X' sin psi + Z' cos psi   (rates likewise).
/// The Legendre functions are evaluated as P_n^m = S_n^m u^m q_n^m(t), t = sin phi',
/// u = cos phi', with the Gauss-normalised recursion on the polynomial part
///   q_n^n = 1,   q_n^m = t q_{n-1}^m - K_n^m q_{n-2}^m,   K_n^m = ((n-1)^2 - m^2)/((2n-1)(2n-3)),
/// the Schmidt factors S_n^0 = S_{n-1}^0 (2n - 1)/n, S_n^m = S_n^{m-1} sqrt((n-m+1)(1 + [m=1])/(n+m)),
/// and dP_n^m/dphi' = S_n^m (u^{m+1} dq_n^m/dt - m t u^{m-1} q_n^m). Because u^m is factored
/// out, m P_n^m / cos phi' = S_n^m m u^{m-1} q_n^m stays finite at the geographic poles, where
/// the formulas need no special case. No heap allocation per evaluation.
template <class T>
class basic_world_magnetic_model {
 public:
  using scalar = T;

  /// The geomagnetic reference radius a, m (the WMM's, not the ellipsoid's).
  static constexpr double reference_radius_m = 6371200.0;

  /// Takes a release's coefficients. Throws std::invalid_argument for a degree outside 1..12 or a
  /// non-finite coefficient or epoch (read_wmm_coefficients never gives those).
  explicit basic_world_magnetic_model(wmm_coefficients c) : c_(std::move(c)) {
    if (c_.degree < 1 || c_.degree > wmm_max_degree)
      throw std::invalid_argument("world_magnetic_model: degree must be 1..12, got " + std::to_string(c_.degree));
    if (!std::isfinite(c_.epoch)) throw std::invalid_argument("world_magnetic_model: epoch is not finite");
    const std::size_t used = wmm_coefficients::index(c_.degree, c_.degree) + 1;
    for (std::size_t i = 0; i < used; ++i)
      if (!std::isfinite(c_.g[i]) || !std::isfinite(c_.h[i]) || !std::isfinite(c_.g_rate[i]) ||
          !std::isfinite(c_.h_rate[i]))
        throw std::invalid_argument("world_magnetic_model: a coefficient is not finite");
    double s_n0 = 1;
    for (int n = 0; n <= wmm_max_degree; ++n) {
      if (n > 0) s_n0 *= (2.0 * n - 1) / n;
      double s = s_n0;
      for (int m = 0; m <= n; ++m) {
        if (m > 0) s *= std::sqrt((n - m + 1.0) * (m == 1 ? 2.0 : 1.0) / (n + m));
        const std::size_t i = wmm_coefficients::index(n, m);
        schmidt_[i] = static_cast<T>(s);
        k_[i] = n >= 2 ? static_cast<T>(((n - 1.0) * (n - 1.0) - 1.0 * m * m) / ((2.0 * n - 1) * (2.0 * n - 3)))
                       : T(0);
        g_[i] = static_cast<T>(c_.g[i]);
        h_[i] = static_cast<T>(c_.h[i]);
        g_rate_[i] = static_cast<T>(c_.g_rate[i]);
        h_rate_[i] = static_cast<T>(c_.h_rate[i]);
      }
    }
  }

  [[nodiscard]] const wmm_coefficients& coefficients() const noexcept { return c_; }
  /// Epoch t0 and end of validity t0 + 5, decimal years.
  [[nodiscard]] double epoch() const noexcept { return c_.epoch; }
  [[nodiscard]] double valid_until() const noexcept { return c_.epoch + 5.0; }

  /// The field X, Y, Z (nT) and its secular variation (nT/yr) at geodetic latitude and longitude
  /// (radians), height above the WGS84 ellipsoid (m) and decimal year: steps 1-3 above, in T.
  /// Inputs are not checked (see evaluate()).
  [[nodiscard]] wmm_field_nt<T> field_nt(T latitude_rad, T longitude_rad, T height_m, double year) const {
    const T e2 = static_cast<T>(geodesy::wgs84_ellipsoid.e2());
    const T ae = static_cast<T>(geodesy::wgs84::a);
    const T sphi = std::sin(latitude_rad), cphi = std::cos(latitude_rad);
    const T rc = ae / std::sqrt(T(1) - e2 * sphi * sphi);
    const T p = (rc + height_m) * cphi;
    const T z = (rc * (T(1) - e2) + height_m) * sphi;
    const T r = std::hypot(p, z);
    const T t = z / r, u = p / r;  // sin phi', cos phi'
    const T dt = static_cast<T>(year - c_.epoch);
    const int nmax = c_.degree;

    std::array<T, wmm_max_degree + 2> upow{};  // u^k, k = 0..N+1
    upow[0] = T(1);
    for (std::size_t k = 1; k < upow.size(); ++k) upow[k] = upow[k - 1] * u;
    std::array<T, wmm_max_degree + 1> cos_m{}, sin_m{};
    for (int m = 0; m <= nmax; ++m) {
      cos_m[static_cast<std::size_t>(m)] = std::cos(static_cast<T>(m) * longitude_rad);
      sin_m[static_cast<std::size_t>(m)] = std::sin(static_cast<T>(m) * longitude_rad);
    }

    std::array<T, wmm_coefficient_count> q{}, dq{};  // q_n^m(t) and dq_n^m/dt
    q[0] = T(1);
    const T ratio = static_cast<T>(reference_radius_m) / r;
    T rn = ratio * ratio;  // (a/r)^{n+2}, n = 0
    T xs = 0, ys = 0, zs = 0, xr = 0, yr = 0, zr = 0;
    for (int n = 1; n <= nmax; ++n) {
      rn *= ratio;
      for (int m = 0; m <= n; ++m) {
        const std::size_t i = wmm_coefficients::index(n, m);
        if (m == n) {
          q[i] = T(1);
          dq[i] = T(0);
        } else {
          const std::size_t i1 = wmm_coefficients::index(n - 1, m);
          const T q2 = m <= n - 2 ? q[wmm_coefficients::index(n - 2, m)] : T(0);
          const T dq2 = m <= n - 2 ? dq[wmm_coefficients::index(n - 2, m)] : T(0);
          q[i] = t * q[i1] - k_[i] * q2;
          dq[i] = q[i1] + t * dq[i1] - k_[i] * dq2;
        }
        const auto mu = static_cast<std::size_t>(m);
        const T s = schmidt_[i];
        const T mt = static_cast<T>(m);
        const T pnm = s * upow[mu] * q[i];
        const T dpnm = s * (upow[mu + 1] * dq[i] - (m > 0 ? mt * t * upow[mu - 1] * q[i] : T(0)));
        const T pnm_over_u = m > 0 ? s * mt * upow[mu - 1] * q[i] : T(0);  // m P_n^m / cos phi'
        const T g = g_[i] + dt * g_rate_[i], h = h_[i] + dt * h_rate_[i];
        const T cm = cos_m[mu], sm = sin_m[mu];
        const T a_main = g * cm + h * sm, b_main = g * sm - h * cm;
        const T a_rate = g_rate_[i] * cm + h_rate_[i] * sm, b_rate = g_rate_[i] * sm - h_rate_[i] * cm;
        const T np1 = static_cast<T>(n + 1);
        xs -= rn * a_main * dpnm;
        ys += rn * b_main * pnm_over_u;
        zs -= np1 * rn * a_main * pnm;
        xr -= rn * a_rate * dpnm;
        yr += rn * b_rate * pnm_over_u;
        zr -= np1 * rn * a_rate * pnm;
      }
    }
    // psi = phi' - phi.
    const T spsi = t * cphi - u * sphi, cpsi = u * cphi + t * sphi;
    wmm_field_nt<T> out;
    out.north = xs * cpsi - zs * spsi;
    out.east = ys;
    out.down = xs * spsi + zs * cpsi;
    out.north_rate = xr * cpsi - zr * spsi;
    out.east_rate = yr;
    out.down_rate = xr * spsi + zr * cpsi;
    out.geocentric_latitude = std::atan2(t, u);
    out.radius = r;
    return out;
  }

  /// The magnetic elements and their secular variation at a geodetic position (height above the
  /// WGS84 ellipsoid, not above mean sea level) and decimal year, with the status of the result.
  /// Elements from the field (X, Y, Z) and its rates (dX, dY, dZ):
  ///   H = sqrt(X^2 + Y^2), F = sqrt(H^2 + Z^2), D = atan2(Y, X), I = atan2(Z, H),
  ///   dH = (X dX + Y dY)/H, dF = (X dX + Y dY + Z dZ)/F,
  ///   dD = (X dY - Y dX)/H^2, dI = (H dZ - Z dH)/F^2,
  ///   GV = D -+ lambda for |phi| >= 55 deg (north: minus), wrapped to (-pi, pi]; dGV = dD.
  /// At H = 0 (a magnetic pole itself) D and the rates of H and D are NaN (the zone is blackout).
  /// Never throws; invalid inputs give NaN values and `status.inputs_valid == false`.
  [[nodiscard]] wmm_result evaluate(const geodesy::geodetic_position& where, double year) const {
    return evaluate(where.latitude, where.longitude, where.height, year);
  }

  /// As above with the position's parts.
  [[nodiscard]] wmm_result evaluate(units::angle latitude, units::angle longitude, units::length height,
                                    double year) const {
    wmm_result out;
    double lat = latitude.value();
    const double lon = longitude.value(), hgt = height.value();
    const double half_pi = pi_v<double> / 2;
    const double lat_slack = 1e-9 * units::radians_per_degree;  // a pole written in radians
    wmm_status& st = out.status;
    st.inputs_valid = std::isfinite(lat) && std::isfinite(lon) && std::isfinite(hgt) && std::isfinite(year) &&
                      std::abs(lat) <= half_pi + lat_slack && std::abs(lon) <= 2 * pi_v<double> + lat_slack;
    if (st.inputs_valid) lat = std::clamp(lat, -half_pi, half_pi);
    st.within_epoch = st.inputs_valid && year >= c_.epoch && year <= c_.epoch + 5.0;
    st.height_in_range = st.inputs_valid && hgt >= min_height_m && hgt <= max_height_m;
    wmm_field_nt<T> f{};
    if (st.inputs_valid) {
      f = field_nt(static_cast<T>(lat), static_cast<T>(lon), static_cast<T>(hgt), year);
      st.inputs_valid = std::isfinite(f.north) && std::isfinite(f.east) && std::isfinite(f.down) &&
                        std::isfinite(f.north_rate) && std::isfinite(f.east_rate) &&
                        std::isfinite(f.down_rate) && f.radius > T(0);
    }
    if (!st.inputs_valid) {
      st.within_epoch = st.height_in_range = false;
      const double nan = std::numeric_limits<double>::quiet_NaN();
      magnetic_elements& e = out.field;
      e.north = e.east = e.down = e.horizontal = e.total = nanotesla(nan);
      e.declination = e.inclination = units::radians_of(nan);
      magnetic_elements_rate& d = out.secular_variation;
      d.north = d.east = d.down = d.horizontal = d.total = nanotesla_per_year(nan);
      d.declination = d.inclination = degrees_per_year(nan);
      return out;
    }
    const T x = f.north, y = f.east, z = f.down;
    const T dx = f.north_rate, dy = f.east_rate, dz = f.down_rate;
    const T h = std::hypot(x, y);
    const T ff = std::hypot(h, z);
    const T d = h > T(0) ? static_cast<T>(wrap_half_open(static_cast<double>(std::atan2(y, x))))
                         : std::numeric_limits<T>::quiet_NaN();
    const T i = std::atan2(z, h);
    const T dh = (x * dx + y * dy) / h;
    const T df = (x * dx + y * dy + z * dz) / ff;
    const T dd = (x * dy - y * dx) / (h * h);
    const T di = (h * dz - z * dh) / (ff * ff);
    st.zone = !(h >= T(blackout_horizontal_nt))  ? field_zone::blackout
              : !(h >= T(caution_horizontal_nt)) ? field_zone::caution
                                                 : field_zone::normal;

    magnetic_elements& e = out.field;
    e.north = nanotesla(static_cast<double>(x));
    e.east = nanotesla(static_cast<double>(y));
    e.down = nanotesla(static_cast<double>(z));
    e.horizontal = nanotesla(static_cast<double>(h));
    e.total = nanotesla(static_cast<double>(ff));
    e.declination = units::radians_of(static_cast<double>(d));
    e.inclination = units::radians_of(static_cast<double>(i));
    magnetic_elements_rate& r = out.secular_variation;
    r.north = nanotesla_per_year(static_cast<double>(dx));
    r.east = nanotesla_per_year(static_cast<double>(dy));
    r.down = nanotesla_per_year(static_cast<double>(dz));
    r.horizontal = nanotesla_per_year(static_cast<double>(dh));
    r.total = nanotesla_per_year(static_cast<double>(df));
    r.declination = units::angular_velocity::from_value(static_cast<double>(dd) / seconds_per_year);
    r.inclination = units::angular_velocity::from_value(static_cast<double>(di) / seconds_per_year);
    const double gv_lat = grid_variation_min_latitude_deg * units::radians_per_degree;
    if (lat >= gv_lat || lat <= -gv_lat) {
      const double gv = static_cast<double>(d) + (lat >= gv_lat ? -lon : lon);
      e.grid_variation = units::radians_of(wrap_half_open(gv));
      r.grid_variation = r.declination;
    }
    return out;
  }

 private:
  /// Wraps to (-pi, pi].
  static double wrap_half_open(double a) {
    const double w = wrap_pi(a);
    return w == -pi_v<double> ? pi_v<double> : w;
  }

  wmm_coefficients c_;
  std::array<T, wmm_coefficient_count> g_{}, h_{}, g_rate_{}, h_rate_{}, schmidt_{}, k_{};
};

/// The model in double (NOAA's own precision) and in float.
using world_magnetic_model = basic_world_magnetic_model<double>;
using world_magnetic_model_float = basic_world_magnetic_model<float>;

/// The magnetic declination D (clockwise from true north, east positive) at a geodetic position
/// and decimal year, or empty when the model does not vouch for it (`wmm_status::ok()` false:
/// outside epoch..epoch + 5, outside -1..850 km, in the blackout zone H < 2000 nT, invalid
/// input). Use evaluate() for the value regardless and the reason.
template <class T>
[[nodiscard]] std::optional<units::angle> magnetic_declination(const basic_world_magnetic_model<T>& model,
                                                               const geodesy::geodetic_position& where,
                                                               double year) {
  const wmm_result r = model.evaluate(where, year);
  if (!r.status.ok()) return std::nullopt;
  return r.field.declination;
}

// ---------------------------------------------------------------------------------------------
// Tilt-compensated compass.

/// Why a compass heading could not be formed.
enum class compass_status : unsigned char {
  ok,
  invalid_input,   ///< a non-finite input, or a zero axis
  no_gravity,      ///< the gravity reading is zero (free fall): no vertical
  no_field,        ///< the magnetometer reading is zero
  field_vertical,  ///< the measured field is within `min_angle_from_vertical` of the vertical
  axis_vertical,   ///< the axis is within `min_angle_from_vertical` of the vertical: no heading
};

/// Settings of the compass.
struct compass_options {
  /// How close to the vertical the axis or the measured field may come before the heading is
  /// refused (its error grows as 1/sin of that angle).
  units::angle min_angle_from_vertical = units::degrees(1.0);
};

/// A compass heading in plain numbers (radians).
template <class T>
struct compass_heading_si {
  compass_status status = compass_status::invalid_input;
  /// psi_m, clockwise from magnetic north, (-pi, pi].
  T magnetic_heading = std::numeric_limits<T>::quiet_NaN();
  /// The measured field's dip below the horizontal (compare with the model's I to spot
  /// disturbances).
  T measured_inclination = std::numeric_limits<T>::quiet_NaN();
};

/// The magnetic heading of a phone-frame axis, tilt-compensated (as Android's
/// SensorManager.getRotationMatrix + getOrientation for the top edge, but for any axis):
///   u = up/|up|                          the vertical, up, in phone axes
///   e = (m x u)/|m x u|                  magnetic east (horizontal, perpendicular to the field)
///   n = u x e                            magnetic north (horizontal)
///   psi_m = atan2(a . e, a . n)          heading of the axis a, clockwise from magnetic north
///   I_m = atan2(-(m . u), |m x u|)       dip of the measured field
/// Only directions matter: m, up and a may have any length. Refused (status) when a vector is
/// zero or non-finite, or when the field or the axis lies within min_angle of the vertical
/// (|m x u| < sin(min_angle) |m|, |a x u| < sin(min_angle) |a|).
template <class T>
[[nodiscard]] compass_heading_si<T> magnetic_heading_si(const vec3<T>& field, const vec3<T>& up,
                                                        const vec3<T>& axis, T min_angle_rad) {
  compass_heading_si<T> out;
  if (!field.allFinite() || !up.allFinite() || !axis.allFinite() || !std::isfinite(min_angle_rad)) return out;
  const T axis_norm = axis.norm(), field_norm = field.norm(), up_norm = up.norm();
  if (!(axis_norm > T(0))) return out;
  if (!(up_norm > T(0))) {
    out.status = compass_status::no_gravity;
    return out;
  }
  if (!(field_norm > T(0))) {
    out.status = compass_status::no_field;
    return out;
  }
  const vec3<T> u = up / up_norm;
  const vec3<T> east_raw = field.cross(u);
  const T min_sine = std::sin(min_angle_rad);
  const T horizontal = east_raw.norm();
  if (!(horizontal >= min_sine * field_norm) || !(horizontal > T(0))) {
    out.status = compass_status::field_vertical;
    return out;
  }
  const vec3<T> axis_cross_up = axis.cross(u);
  if (!(axis_cross_up.norm() >= min_sine * axis_norm) || !(axis_cross_up.norm() > T(0))) {
    out.status = compass_status::axis_vertical;
    return out;
  }
  const vec3<T> e = east_raw / horizontal;
  const vec3<T> n = u.cross(e);
  out.magnetic_heading = std::atan2(axis.dot(e), axis.dot(n));
  if (out.magnetic_heading == -pi_v<T>) out.magnetic_heading = pi_v<T>;
  out.measured_inclination = std::atan2(-field.dot(u), horizontal);
  out.status = compass_status::ok;
  return out;
}

/// A tilt-compensated compass heading.
struct compass_heading {
  compass_status status = compass_status::invalid_input;
  /// psi = psi_m + D wrapped to (-pi, pi]: clockwise from true north (like gps_fix::course).
  units::angle true_heading{};
  /// psi_m, clockwise from magnetic north, (-pi, pi].
  units::angle magnetic_heading{};
  /// The measured field's dip below the horizontal.
  units::angle measured_inclination{};

  [[nodiscard]] bool ok() const noexcept { return status == compass_status::ok; }
};

/// The true-north heading of the phone-frame axis `axis` (e.g. the vehicle's forward axis in
/// phone coordinates, or (0, 1, 0) for the top edge) from one magnetometer reading in phone axes
/// and the phone's gravity reading, with the declination D applied:
///   psi = wrap(psi_m + D),   psi_m from magnetic_heading_si (formulas there).
/// `gravity_reading` is in Android's sign, as imu_sample::specific_force and Android's
/// TYPE_GRAVITY: it points away from the Earth, (0, 0, +9.81) m/s^2 for a phone lying face up
/// (an iOS CMDeviceMotion.gravity is the negative of it). Only its direction is used. D comes
/// from magnetic_declination (positive east). When status is not ok the angles are NaN.
[[nodiscard]] inline compass_heading tilt_compensated_heading(const magnetic_field3& field_phone,
                                                              const acceleration3& gravity_reading,
                                                              const Eigen::Vector3d& axis_phone,
                                                              units::angle declination,
                                                              const compass_options& options = {}) {
  const compass_heading_si<double> m = magnetic_heading_si<double>(
      field_phone.si(), gravity_reading.si(), axis_phone, options.min_angle_from_vertical.value());
  compass_heading out;
  out.status = m.status;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (m.status == compass_status::ok && !std::isfinite(declination.value())) out.status = compass_status::invalid_input;
  if (out.status != compass_status::ok) {
    out.true_heading = out.magnetic_heading = out.measured_inclination = units::radians_of(nan);
    return out;
  }
  double psi = wrap_pi(m.magnetic_heading + declination.value());
  if (psi == -pi_v<double>) psi = pi_v<double>;
  out.true_heading = units::radians_of(psi);
  out.magnetic_heading = units::radians_of(m.magnetic_heading);
  out.measured_inclination = units::radians_of(m.measured_inclination);
  return out;
}

}  // namespace autocal::magnetics
