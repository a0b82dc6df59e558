// The World Magnetic Model against NOAA's published test values, an independent evaluation of
// the potential's gradient, the coefficient parser's errors, and the tilt-compensated compass
// against an analytic case. Data: tests/data/wmm (provenance in README.md there).
//
// Each table test prints one "[magnetics]" line per table with the largest deviations it
// measured.
//
// Tolerance on a table value printed with k decimals (k read from the text of each cell):
//   half a unit of the last printed digit, 0.5 * 10^-k  (the table's rounding)
//   + eps_ref = 1e-3 nT (nT/yr for rates), propagated into the angles as eps_ref/H rad (D, dD,
//     GV) and eps_ref/F rad (I, dI).
// The inputs (decimal year, km, whole degrees) are exact, so they add nothing. eps_ref is 1/100
// of the resolution of the coefficient files (0.1 nT, 0.1 nT/yr): below it two correct
// evaluations of the model may differ. Only one table needs it: WMM2025_TEST_VALUES.txt, printed
// to 1e-6 nT, whose X (and H, F through X) departs from the exact gradient of the model's
// potential by up to 7.2e-4 nT. "The field is minus the gradient of the potential" below shows
// it: an independent evaluation (std::assoc_legendre, the ECEF/ENU frames of geodesy/wgs84.hpp,
// a numerical gradient of V) agrees with the library to 2e-7 nT at those 100 points, and with
// that table's Y and Z to 2.1e-6 nT, but not with its X. Everything else meets the half digit
// alone, but for WMM2025 Z (+1.7e-6 nT) and the dI/dD columns of the WMM2020 report file, which
// were rounded twice (see that test).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <optional>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "catch.hpp"

#include "autocal/frames.hpp"
#include "autocal/geodesy/wgs84.hpp"
#include "autocal/io/error.hpp"
#include "autocal/magnetics/wmm2025.hpp"
#include "autocal/magnetics/world_magnetic_model.hpp"

namespace {

namespace mag = autocal::magnetics;
namespace units = autocal::units;
namespace geo = autocal::geodesy;
namespace io = autocal::io;

constexpr double pi = 3.14159265358979323846;
constexpr double deg = pi / 180;
/// eps_ref of the header comment: 1e-3 nT (nT/yr).
constexpr double eps_ref = 1e-3;

std::string data_path(const std::string& name) { return std::string(AUTOCAL_TEST_DATA_DIR) + "/wmm/" + name; }

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

const mag::world_magnetic_model& wmm2020() {
  static const mag::world_magnetic_model m(mag::read_wmm_coefficients(data_path("WMM2020.COF")));
  return m;
}
const mag::world_magnetic_model& wmm2025() {
  static const mag::world_magnetic_model m(mag::read_wmm_coefficients(data_path("WMM2025.COF")));
  return m;
}

/// One printed number: its value and its half-digit.
struct cell {
  double value = 0;
  double half_digit = 0.5;
};

cell parse_cell(const std::string& s) {
  cell c;
  c.value = std::stod(s);
  const std::size_t dot = s.find('.');
  const int decimals = dot == std::string::npos ? 0 : static_cast<int>(s.size() - dot - 1);
  c.half_digit = 0.5 * std::pow(10.0, -decimals);
  return c;
}

/// A table row; `after_note` is the last '#' line seen before it.
struct table_row {
  std::vector<cell> cells;
  std::string text;
  std::string after_note;
  int line = 0;
};

std::vector<table_row> read_table(const std::string& path, std::size_t columns) {
  std::ifstream in(path);
  INFO("reading " << path);
  REQUIRE(in.good());
  std::vector<table_row> rows;
  std::string line, note;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (line.empty()) continue;
    if (line[0] == '#') {
      note = line;
      continue;
    }
    std::istringstream ss(line);
    table_row r;
    std::string tok;
    while (ss >> tok) r.cells.push_back(parse_cell(tok));
    if (r.cells.empty()) continue;
    INFO("line " << number << ": " << line);
    REQUIRE(r.cells.size() == columns);
    r.text = line;
    r.after_note = note;
    r.line = number;
    rows.push_back(r);
  }
  return rows;
}

/// The quantities of a result in the tables' units (nT, deg, nT/yr, deg/yr).
struct printed {
  double x, y, z, h, f, d, i, dx, dy, dz, dh, df, dd, di;
  double gv = std::numeric_limits<double>::quiet_NaN();
};

printed in_table_units(const mag::wmm_result& r) {
  printed p{};
  p.x = mag::in_nanotesla(r.field.north);
  p.y = mag::in_nanotesla(r.field.east);
  p.z = mag::in_nanotesla(r.field.down);
  p.h = mag::in_nanotesla(r.field.horizontal);
  p.f = mag::in_nanotesla(r.field.total);
  p.d = units::in_degrees(r.field.declination);
  p.i = units::in_degrees(r.field.inclination);
  p.dx = mag::in_nanotesla_per_year(r.secular_variation.north);
  p.dy = mag::in_nanotesla_per_year(r.secular_variation.east);
  p.dz = mag::in_nanotesla_per_year(r.secular_variation.down);
  p.dh = mag::in_nanotesla_per_year(r.secular_variation.horizontal);
  p.df = mag::in_nanotesla_per_year(r.secular_variation.total);
  p.dd = mag::in_degrees_per_year(r.secular_variation.declination);
  p.di = mag::in_degrees_per_year(r.secular_variation.inclination);
  if (r.field.grid_variation) p.gv = units::in_degrees(*r.field.grid_variation);
  return p;
}

/// |a - b| for angles in degrees, modulo 360.
double angle_error_deg(double a, double b) { return std::abs(std::remainder(a - b, 360.0)); }

/// Largest deviation and largest deviation / tolerance of one quantity over a table.
struct deviation {
  const char* name = "";
  double max = 0;
  /// Largest deviation beyond the half digit (negative: always inside it).
  double max_excess = -1;
};

/// Checks |computed - printed| <= tolerance and records the deviation.
void expect(deviation& dev, double computed, const cell& printed_value, double extra, bool angle = false) {
  const double err = angle ? angle_error_deg(computed, printed_value.value) : std::abs(computed - printed_value.value);
  const double tol = printed_value.half_digit + extra;
  INFO(dev.name << ": computed " << computed << ", printed " << printed_value.value << ", tolerance " << tol);
  CHECK(err <= tol);
  dev.max = std::max(dev.max, err);
  dev.max_excess = std::max(dev.max_excess, err - printed_value.half_digit);
}

void print_deviations(const char* table, std::size_t rows, const std::vector<deviation>& devs) {
  std::printf("[magnetics] %s (%zu rows), max |computed - printed| (nT, deg, nT/yr, deg/yr):", table, rows);
  double excess = -1;
  const char* worst = "";
  for (const deviation& d : devs) {
    std::printf(" %s %.3g", d.name, d.max);
    if (d.max_excess > excess) {
      excess = d.max_excess;
      worst = d.name;
    }
  }
  std::printf("; largest excess over the half digit %.2g (%s)\n", excess, worst);
}

/// Angle tolerances from eps_ref: eps/H rad for D-like, eps/F rad for I-like, in degrees.
double eps_over_deg(double scale_nt) { return eps_ref / scale_nt / deg; }

geo::geodetic_position position_of(double lat_deg, double lon_deg, double height_km) {
  return {units::degrees(lat_deg), units::degrees(lon_deg), height_km * 1000.0 * units::meters};
}

/// The zone NOAA's rule gives for a printed H.
mag::field_zone zone_of(double h_nt) {
  return h_nt < 2000 ? mag::field_zone::blackout : h_nt < 6000 ? mag::field_zone::caution : mag::field_zone::normal;
}

/// The NOAA 100-point tables: year, height km, lat, lon, D, I, H, X, Y, Z, F, dD, dI, dH, dX, dY,
/// dZ, dF.
std::vector<deviation> check_test_value_table(const mag::world_magnetic_model& model, const std::string& file,
                                              std::size_t& row_count) {
  const std::vector<table_row> rows = read_table(data_path(file), 18);
  row_count = rows.size();
  REQUIRE(rows.size() == 100);
  std::vector<deviation> devs{{"D"},  {"I"},  {"H"},  {"X"},  {"Y"},  {"Z"},  {"F"},
                              {"dD"}, {"dI"}, {"dH"}, {"dX"}, {"dY"}, {"dZ"}, {"dF"}};
  for (const table_row& row : rows) {
    INFO(file << " line " << row.line << ": " << row.text);
    const std::vector<cell>& c = row.cells;
    const mag::wmm_result r = model.evaluate(position_of(c[2].value, c[3].value, c[1].value), c[0].value);
    const printed p = in_table_units(r);
    CHECK(r.status.inputs_valid);
    CHECK(r.status.within_epoch);
    CHECK(r.status.height_in_range);
    CHECK(r.status.zone == zone_of(c[6].value));
    CHECK(r.status.ok() == (c[6].value >= 2000));
    CHECK(r.field.grid_variation.has_value() == (std::abs(c[2].value) >= 55));
    expect(devs[0], p.d, c[4], eps_over_deg(p.h), true);
    expect(devs[1], p.i, c[5], eps_over_deg(p.f));
    expect(devs[2], p.h, c[6], eps_ref);
    expect(devs[3], p.x, c[7], eps_ref);
    expect(devs[4], p.y, c[8], eps_ref);
    expect(devs[5], p.z, c[9], eps_ref);
    expect(devs[6], p.f, c[10], eps_ref);
    expect(devs[7], p.dd, c[11], eps_over_deg(p.h));
    expect(devs[8], p.di, c[12], eps_over_deg(p.f));
    expect(devs[9], p.dh, c[13], eps_ref);
    expect(devs[10], p.dx, c[14], eps_ref);
    expect(devs[11], p.dy, c[15], eps_ref);
    expect(devs[12], p.dz, c[16], eps_ref);
    expect(devs[13], p.df, c[17], eps_ref);
  }
  return devs;
}

/// Schmidt semi-normalised P_n^m(x) from the standard library's (unnormalised, no Condon-Shortley
/// phase) associated Legendre function: sqrt((2 - [m = 0]) (n - m)!/(n + m)!) P_n^m.
double schmidt_legendre(int n, int m, double x) {
  double ratio = 1;  // (n - m)!/(n + m)!
  for (int k = n - m + 1; k <= n + m; ++k) ratio /= k;
  return std::sqrt((m == 0 ? 1.0 : 2.0) * ratio) *
         std::assoc_legendre(static_cast<unsigned>(n), static_cast<unsigned>(m), x);
}

/// The potential V (nT m) at geocentric spherical (r, phi', lambda), as the WMM report defines it.
double potential(const mag::wmm_coefficients& c, double year, double r, double phic, double lambda) {
  const double a = mag::world_magnetic_model::reference_radius_m;
  const double dt = year - c.epoch;
  double v = 0;
  for (int n = 1; n <= c.degree; ++n)
    for (int m = 0; m <= n; ++m) {
      const std::size_t i = mag::wmm_coefficients::index(n, m);
      const double g = c.g[i] + dt * c.g_rate[i], h = c.h[i] + dt * c.h_rate[i];
      v += std::pow(a / r, n + 1) * (g * std::cos(m * lambda) + h * std::sin(m * lambda)) *
           schmidt_legendre(n, m, std::sin(phic));
    }
  return a * v;
}

/// Five-point central difference of f at 0 with step s.
template <class F>
double derivative(const F& f, double s) {
  return (f(-2 * s) - 8 * f(-s) + 8 * f(s) - f(2 * s)) / (12 * s);
}

/// The field -grad V in geodetic north-east-down at a geodetic point, computed independently of
/// the library's evaluation: ECEF from geodesy/wgs84.hpp, spherical coordinates from ECEF, a
/// numerical gradient of V, the spherical unit vectors in ECEF projected on the ENU frame.
Eigen::Vector3d field_from_potential(const mag::wmm_coefficients& c, double lat_deg, double lon_deg,
                                     double height_m, double year) {
  const Eigen::Vector3d p = geo::ecef_from_geodetic_si(lat_deg * deg, lon_deg * deg, height_m);
  const double r = p.norm();
  const double phic = std::atan2(p.z(), std::hypot(p.x(), p.y()));
  const double lambda = std::atan2(p.y(), p.x());
  const double dv_dr = derivative([&](double s) { return potential(c, year, r + s, phic, lambda); }, 1000.0);
  const double dv_dphi = derivative([&](double s) { return potential(c, year, r, phic + s, lambda); }, 1e-3);
  const double dv_dlambda = derivative([&](double s) { return potential(c, year, r, phic, lambda + s); }, 1e-3);
  // B = -grad V along the spherical north, east, outward unit vectors, then in ECEF.
  const double b_north = -dv_dphi / r, b_east = -dv_dlambda / (r * std::cos(phic)), b_out = -dv_dr;
  const Eigen::Vector3d e_out(std::cos(phic) * std::cos(lambda), std::cos(phic) * std::sin(lambda), std::sin(phic));
  const Eigen::Vector3d e_east(-std::sin(lambda), std::cos(lambda), 0.0);
  const Eigen::Vector3d e_north = e_out.cross(e_east);
  const Eigen::Vector3d b_ecef = b_north * e_north + b_east * e_east + b_out * e_out;
  const Eigen::Matrix3d enu = geo::enu_from_ecef_si(lat_deg * deg, lon_deg * deg);
  const Eigen::Vector3d b_enu = enu * b_ecef;
  return Eigen::Vector3d(b_enu.y(), b_enu.x(), -b_enu.z());
}

/// The io_error a coefficient text gives (fails the test if it parses).
io::io_error error_of(const std::string& text, const std::string& name = "test.COF") {
  std::istringstream in(text);
  try {
    (void)mag::read_wmm_coefficients(in, name);
    FAIL("parsed without error");
  } catch (const io::io_error& e) {
    return e;
  }
  return io::io_error("", 0, 0, "");
}

/// The text with line `line` (1-based) replaced.
std::string with_line(const std::string& text, int line, const std::string& replacement) {
  std::istringstream in(text);
  std::string out, l;
  int n = 0;
  while (std::getline(in, l)) {
    ++n;
    out += (n == line ? replacement : l) + "\n";
  }
  return out;
}

/// Line `line` (1-based) of a text.
std::string line_of(const std::string& text, int line) {
  std::istringstream in(text);
  std::string l;
  for (int n = 0; n < line && std::getline(in, l); ++n) {
  }
  return l;
}

/// The first `lines` lines of a text, each with its line end.
std::string first_lines(const std::string& text, int lines) {
  std::istringstream in(text);
  std::string out, l;
  for (int n = 0; n < lines && std::getline(in, l); ++n) out += l + "\n";
  return out;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Coefficients.

TEST_CASE("magnetics: the WMM2020 and WMM2025 coefficient files", "[magnetics]") {
  const mag::wmm_coefficients c25 = mag::read_wmm_coefficients(data_path("WMM2025.COF"));
  CHECK(c25.epoch == 2025.0);
  CHECK(c25.model_name == "WMM-2025");
  CHECK(c25.release_date == "11/13/2024");
  CHECK(c25.degree == 12);
  // Rows 2 and 91 of the file: "1  0  -29351.8  0.0  12.0  0.0", "12 12  -0.7  0.2  -0.1  -0.1".
  CHECK(c25.g[mag::wmm_coefficients::index(1, 0)] == -29351.8);
  CHECK(c25.g_rate[mag::wmm_coefficients::index(1, 0)] == 12.0);
  CHECK(c25.h[mag::wmm_coefficients::index(1, 1)] == 4545.4);
  CHECK(c25.h_rate[mag::wmm_coefficients::index(1, 1)] == -21.5);
  CHECK(c25.g[mag::wmm_coefficients::index(12, 12)] == -0.7);
  CHECK(c25.h[mag::wmm_coefficients::index(12, 12)] == 0.2);
  const mag::wmm_coefficients c20 = mag::read_wmm_coefficients(data_path("WMM2020.COF"));
  CHECK(c20.epoch == 2020.0);
  CHECK(c20.model_name == "WMM-2020");
  CHECK(c20.release_date == "12/10/2019");
  CHECK(c20.degree == 12);
  CHECK(c20.g[mag::wmm_coefficients::index(1, 0)] == -29404.5);
  CHECK(c20.h_rate[mag::wmm_coefficients::index(12, 12)] == -0.1);
  CHECK(wmm2025().epoch() == 2025.0);
  CHECK(wmm2025().valid_until() == 2030.0);

  // CRLF line ends and a UTF-8 byte order mark change nothing.
  const std::string text = read_text(data_path("WMM2025.COF"));
  std::string crlf = "\xEF\xBB\xBF";
  for (const char ch : text) {
    if (ch == '\n') crlf += '\r';
    crlf += ch;
  }
  std::istringstream in(crlf);
  const mag::wmm_coefficients c = mag::read_wmm_coefficients(in, "crlf.COF");
  CHECK(c.g == c25.g);
  CHECK(c.h == c25.h);
  CHECK(c.g_rate == c25.g_rate);
  CHECK(c.h_rate == c25.h_rate);
  CHECK(c.epoch == c25.epoch);
  CHECK(c.model_name == c25.model_name);
}

TEST_CASE("magnetics: the embedded WMM2025 is NOAA's file, byte for byte", "[magnetics]") {
  CHECK(std::string(mag::wmm2025_cof) == read_text(data_path("WMM2025.COF")));
  const mag::wmm_coefficients file = mag::read_wmm_coefficients(data_path("WMM2025.COF"));
  const mag::world_magnetic_model embedded = mag::wmm2025();
  const mag::world_magnetic_model from_file(file);
  const mag::wmm_result a = embedded.evaluate(position_of(40.5, -3.35, 0.6), 2026.0);
  const mag::wmm_result b = from_file.evaluate(position_of(40.5, -3.35, 0.6), 2026.0);
  CHECK(a.status.ok());
  CHECK(a.field.declination.value() == b.field.declination.value());
  CHECK(a.field.total.value() == b.field.total.value());
}

TEST_CASE("magnetics: coefficient file errors name file, line and column", "[magnetics]") {
  const std::string text = read_text(data_path("WMM2020.COF"));
  REQUIRE(line_of(text, 3) == "  1  1   -1450.7    4652.9        7.7      -25.1");

  SECTION("bad number") {
    const io::io_error e = error_of(with_line(text, 3, "  1  1   -14x0.7    4652.9        7.7      -25.1"), "bad.COF");
    CHECK(e.file() == "bad.COF");
    CHECK(e.line() == 3);
    CHECK(e.column() == 10);  // where "-14x0.7" starts
    CHECK(std::string(e.what()).rfind("bad.COF:3:10: bad number '-14x0.7'", 0) == 0);
  }
  SECTION("bad number in the last column") {
    const std::string l = "  1  1   -1450.7    4652.9        7.7      -25.1e";
    const io::io_error e = error_of(with_line(text, 3, l));
    CHECK(e.line() == 3);
    CHECK(e.column() == l.find("-25.1e") + 1);
  }
  SECTION("truncated file, cut after a line") {
    const io::io_error e = error_of(first_lines(text, 47));
    CHECK(e.line() == 48);
    CHECK(e.column() == 1);
    CHECK(e.message().find("unexpected end of file") != std::string::npos);
    // Lines 2..45 hold degrees 1..8 (44 rows), lines 46 and 47 (9, 0) and (9, 1): the message
    // names the next row.
    CHECK(e.message().find("n = 9, m = 2") != std::string::npos);
  }
  SECTION("truncated file, cut inside a line") {
    const std::string cut = first_lines(text, 46) + line_of(text, 47).substr(0, 20);
    const io::io_error e = error_of(cut);
    CHECK(e.line() == 47);
    CHECK(e.column() == 21);  // just after the 20 bytes left of the line
    CHECK(e.message().find("truncated row") != std::string::npos);
  }
  SECTION("truncated file, no end marker after degree 12") {
    const io::io_error e = error_of(first_lines(text, 91));
    CHECK(e.line() == 92);
    CHECK(e.column() == 1);
    CHECK(e.message().find("end marker") != std::string::npos);
  }
  REQUIRE(line_of(text, 11) == "  4  0     903.1       0.0       -1.1        0.0");
  SECTION("missing field") {
    const std::string l = "  4  0     903.1       0.0       -1.1";
    const io::io_error e = error_of(with_line(text, 11, l));
    CHECK(e.line() == 11);
    CHECK(e.column() == l.size() + 1);  // just past the end of the line
  }
  SECTION("extra field") {
    const std::string l = "  4  0     903.1       0.0       -1.1        0.0   7";
    const io::io_error e = error_of(with_line(text, 11, l));
    CHECK(e.line() == 11);
    CHECK(e.column() == l.size());  // the "7"
  }
  SECTION("row out of order") {
    const io::io_error e = error_of(with_line(text, 11, "  4  1     903.1       0.0       -1.1        0.0"));
    CHECK(e.line() == 11);
    CHECK(e.column() == 6);  // the m field
    CHECK(e.message().find("expected the row n = 4, m = 0") != std::string::npos);
  }
  SECTION("degree above 12") {
    const std::string extra = "13  0       0.1       0.0        0.0        0.0";
    const io::io_error e = error_of(with_line(text, 92, extra));
    CHECK(e.line() == 92);
    CHECK(e.column() == 1);
    CHECK(e.message().find("degree 13") != std::string::npos);
  }
  SECTION("nonzero h for m = 0") {
    const std::string l = "  1  0  -29404.5       1.0        6.7        0.0";
    const io::io_error e = error_of(with_line(text, 2, l));
    CHECK(e.line() == 2);
    CHECK(e.column() == l.find("1.0") + 1);
  }
  SECTION("end marker inside a degree") {
    const io::io_error e = error_of(first_lines(text, 12) + std::string(48, '9') + "\n");
    CHECK(e.line() == 13);
    CHECK(e.column() == 1);
    CHECK(e.message().find("n = 4, m = 2") != std::string::npos);
  }
  SECTION("content after the end marker") {
    const io::io_error e = error_of(text + "   oops\n");  // 93 lines, then this one
    CHECK(e.line() == 94);
    CHECK(e.column() == 4);
  }
  SECTION("bad header") {
    const io::io_error e1 = error_of(with_line(text, 1, "    2020.0            WMM-2020"));
    CHECK(e1.line() == 1);
    CHECK(e1.column() == 31);
    const io::io_error e2 = error_of(with_line(text, 1, "    2020,0            WMM-2020        12/10/2019"));
    CHECK(e2.line() == 1);
    CHECK(e2.column() == 5);
  }
  SECTION("empty file") {
    const io::io_error e = error_of("");
    CHECK(e.line() == 1);
    CHECK(e.column() == 1);
    const io::io_error e2 = error_of("\n\n");
    CHECK(e2.line() == 3);
  }
  SECTION("overlong line") {
    const io::io_error e = error_of(text.substr(0, 50) + std::string(5000, ' ') + "\n");
    CHECK(e.line() == 2);
    CHECK(e.column() == 1025);
  }
  SECTION("missing file") {
    try {
      (void)mag::read_wmm_coefficients(data_path("no_such.COF"));
      FAIL("opened a missing file");
    } catch (const io::io_error& e) {
      CHECK(e.line() == 0);
      CHECK(e.file() == data_path("no_such.COF"));
    }
  }
}

TEST_CASE("magnetics: corrupted coefficient files never crash", "[magnetics]") {
  // Deterministic random edits (byte changes, deletions, truncations): each either parses into a
  // model or is an io_error with a position; nothing else.
  const std::string text = read_text(data_path("WMM2025.COF"));
  std::mt19937 rng(20250101);
  std::uniform_int_distribution<std::size_t> pos(0, text.size() - 1);
  std::string alphabet = "0123456789 .-+eE9x\n\r\t";
  alphabet.push_back('\0');
  std::uniform_int_distribution<std::size_t> pick(0, alphabet.size() - 1);
  int parsed = 0, rejected = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    std::string t = text;
    const int kind = trial % 3;
    if (kind == 0) t[pos(rng)] = alphabet[pick(rng)];
    if (kind == 1) t.erase(pos(rng), 1 + pos(rng) % 8);
    if (kind == 2) t.resize(pos(rng));
    std::istringstream in(t);
    try {
      const mag::world_magnetic_model m(mag::read_wmm_coefficients(in, "fuzz.COF"));
      const mag::wmm_result r = m.evaluate(position_of(40.482, -3.364, 0.6), 2026.0);
      CHECK(r.status.inputs_valid);
      ++parsed;
    } catch (const io::io_error& e) {
      CHECK(e.line() >= 1);
      ++rejected;
    }
  }
  CHECK(parsed + rejected == 2000);
  CHECK(rejected > 0);
}

TEST_CASE("magnetics: the model rejects coefficients it cannot use", "[magnetics]") {
  mag::wmm_coefficients c;  // degree 0
  CHECK_THROWS_AS(mag::world_magnetic_model(c), std::invalid_argument);
  c = mag::read_wmm_coefficients(data_path("WMM2025.COF"));
  c.g[5] = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_AS(mag::world_magnetic_model(c), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------
// NOAA's test values.

TEST_CASE("magnetics: NOAA WMM2020 test values, every row and quantity", "[magnetics]") {
  std::size_t rows = 0;
  const std::vector<deviation> devs = check_test_value_table(wmm2020(), "WMM2020_TEST_VALUES.txt", rows);
  print_deviations("WMM2020_TEST_VALUES.txt", rows, devs);
}

TEST_CASE("magnetics: NOAA WMM2025 test values, every row and quantity", "[magnetics]") {
  std::size_t rows = 0;
  const std::vector<deviation> devs = check_test_value_table(wmm2025(), "WMM2025_TEST_VALUES.txt", rows);
  print_deviations("WMM2025_TEST_VALUES.txt", rows, devs);
}

TEST_CASE("magnetics: NOAA WMM2020 report points, with grid variation", "[magnetics]") {
  // Time Alt Lat Lon X Y Z H F I D GV dX dY dZ dH dF dI dD; GV -999 where NOAA gives none. The
  // rows under "# Additional tests for full coverage" (the geographic poles) are pygeomag's
  // additions: their rate columns are placeholders (0.0) and are not checked.
  // dI and dD went through two roundings: NOAA's legacy C program prints Idot and Ddot in arcmin
  // per year with one decimal, and this file gives those in degrees per year to 0.01. Their
  // tolerance adds the first rounding, 0.05'/yr. (With the 0.005 deg/yr alone two cells miss:
  // dI = 0.07499 deg/yr = 4.499'/yr printed 0.08 (4.5'), dD = -0.0944 deg/yr = -5.66'/yr printed
  // -0.10 (-5.7'): exactly the values the double rounding moves.)
  const double arcmin_rounding_deg = 0.05 / 60;
  const std::vector<table_row> rows = read_table(data_path("WMM2020testvalues_report_with_GV.txt"), 19);
  REQUIRE(rows.size() == 15);
  std::vector<deviation> devs{{"X"},  {"Y"},  {"Z"},  {"H"},  {"F"},  {"I"},  {"D"},  {"GV"},
                              {"dX"}, {"dY"}, {"dZ"}, {"dH"}, {"dF"}, {"dI"}, {"dD"}};
  int pole_rows = 0;
  for (const table_row& row : rows) {
    INFO("line " << row.line << ": " << row.text);
    const std::vector<cell>& c = row.cells;
    const mag::wmm_result r = wmm2020().evaluate(position_of(c[2].value, c[3].value, c[1].value), c[0].value);
    const printed p = in_table_units(r);
    CHECK(r.status.inputs_valid);
    CHECK(r.status.within_epoch);
    expect(devs[0], p.x, c[4], eps_ref);
    expect(devs[1], p.y, c[5], eps_ref);
    expect(devs[2], p.z, c[6], eps_ref);
    expect(devs[3], p.h, c[7], eps_ref);
    expect(devs[4], p.f, c[8], eps_ref);
    expect(devs[5], p.i, c[9], eps_over_deg(p.f));
    expect(devs[6], p.d, c[10], eps_over_deg(p.h), true);
    if (c[11].value == -999) {
      CHECK_FALSE(r.field.grid_variation.has_value());
    } else {
      REQUIRE(r.field.grid_variation.has_value());
      expect(devs[7], p.gv, c[11], eps_over_deg(p.h), true);
      REQUIRE(r.secular_variation.grid_variation.has_value());
      CHECK(r.secular_variation.grid_variation->value() == r.secular_variation.declination.value());
    }
    if (row.after_note.find("Additional tests") != std::string::npos) {
      ++pole_rows;
      continue;
    }
    expect(devs[8], p.dx, c[12], eps_ref);
    expect(devs[9], p.dy, c[13], eps_ref);
    expect(devs[10], p.dz, c[14], eps_ref);
    expect(devs[11], p.dh, c[15], eps_ref);
    expect(devs[12], p.df, c[16], eps_ref);
    expect(devs[13], p.di, c[17], eps_over_deg(p.f) + arcmin_rounding_deg);
    expect(devs[14], p.dd, c[18], eps_over_deg(p.h) + arcmin_rounding_deg);
  }
  CHECK(pole_rows == 3);
  print_deviations("WMM2020testvalues_report_with_GV.txt", rows.size(), devs);
}

TEST_CASE("magnetics: NOAA WMM2025 report points", "[magnetics]") {
  // Date Height Lat Lon X Y Z H F I D GV. X..D as published; GV derived by the data's curator with
  // NOAA's polar rule (README.md there), so here only a consistency check of the same rule.
  const std::vector<table_row> rows = read_table(data_path("WMM2025_report_test_points.txt"), 12);
  REQUIRE(rows.size() == 12);
  std::vector<deviation> devs{{"X"}, {"Y"}, {"Z"}, {"H"}, {"F"}, {"I"}, {"D"}, {"GV"}};
  for (const table_row& row : rows) {
    INFO("line " << row.line << ": " << row.text);
    const std::vector<cell>& c = row.cells;
    const mag::wmm_result r = wmm2025().evaluate(position_of(c[2].value, c[3].value, c[1].value), c[0].value);
    const printed p = in_table_units(r);
    CHECK(r.status.ok());
    expect(devs[0], p.x, c[4], eps_ref);
    expect(devs[1], p.y, c[5], eps_ref);
    expect(devs[2], p.z, c[6], eps_ref);
    expect(devs[3], p.h, c[7], eps_ref);
    expect(devs[4], p.f, c[8], eps_ref);
    expect(devs[5], p.i, c[9], eps_over_deg(p.f));
    expect(devs[6], p.d, c[10], eps_over_deg(p.h), true);
    if (c[11].value == -999) {
      CHECK_FALSE(r.field.grid_variation.has_value());
    } else {
      REQUIRE(r.field.grid_variation.has_value());
      expect(devs[7], p.gv, c[11], eps_over_deg(p.h), true);
    }
  }
  print_deviations("WMM2025_report_test_points.txt", rows.size(), devs);
}

TEST_CASE("magnetics: the field is minus the gradient of the potential", "[magnetics]") {
  // At the 100 points of NOAA's WMM2025 table: X, Y, Z from an independent evaluation (ECEF and
  // ENU from geodesy/wgs84.hpp, std::assoc_legendre, a five-point numerical gradient of V)
  // against the library's. Numerical error of the reference (steps 1000 m, 1e-3 rad): truncation
  // ~ n^5 s^4 / 30 of the degree-12 terms, < 1e-7 nT; round-off ~ 1.5 eps |V| / (s r cos phi'),
  // < 1e-6 nT even at 89 deg. 1e-5 nT leaves room for both.
  const mag::wmm_coefficients c = mag::read_wmm_coefficients(data_path("WMM2025.COF"));
  const std::vector<table_row> rows = read_table(data_path("WMM2025_TEST_VALUES.txt"), 18);
  REQUIRE(rows.size() == 100);
  double max_lib = 0, max_table_x = 0, max_table_yz = 0;
  for (const table_row& row : rows) {
    INFO("line " << row.line << ": " << row.text);
    const std::vector<cell>& v = row.cells;
    const Eigen::Vector3d ref = field_from_potential(c, v[2].value, v[3].value, v[1].value * 1000.0, v[0].value);
    const mag::wmm_result r = wmm2025().evaluate(position_of(v[2].value, v[3].value, v[1].value), v[0].value);
    const Eigen::Vector3d lib(mag::in_nanotesla(r.field.north), mag::in_nanotesla(r.field.east),
                              mag::in_nanotesla(r.field.down));
    const Eigen::Vector3d diff = lib - ref;
    CHECK(diff.cwiseAbs().maxCoeff() <= 1e-5);
    max_lib = std::max(max_lib, diff.cwiseAbs().maxCoeff());
    max_table_x = std::max(max_table_x, std::abs(v[7].value - ref.x()));
    max_table_yz = std::max({max_table_yz, std::abs(v[8].value - ref.y()), std::abs(v[9].value - ref.z())});
  }
  std::printf(
      "[magnetics] -grad V, independent evaluation at the 100 WMM2025 points: library max |dXYZ| %.1e nT; "
      "NOAA's table: max |dX| %.1e nT, max |dY|,|dZ| %.1e nT\n",
      max_lib, max_table_x, max_table_yz);
  // The table's X is what needs eps_ref (see the header); its Y and Z do not.
  CHECK(max_table_x < eps_ref);
  CHECK(max_table_yz < 1e-5);
}

TEST_CASE("magnetics: the float model follows the double one", "[magnetics]") {
  // Rounding bound for the float evaluation: about 100 float epsilons of the magnitude (F for
  // the field and H, F; |dB/dt| + 1 nT/yr for the rates; F/H rad for D, 1 rad for I): the ~90
  // terms of the sums each carry a few roundings, the inputs (radians, metres) one.
  static const mag::world_magnetic_model_float model(mag::read_wmm_coefficients(data_path("WMM2025.COF")));
  const std::vector<table_row> rows = read_table(data_path("WMM2025_TEST_VALUES.txt"), 18);
  const double u = 100 * static_cast<double>(std::numeric_limits<float>::epsilon());
  double max_b = 0, max_d = 0, max_rate = 0;
  for (const table_row& row : rows) {
    INFO("line " << row.line << ": " << row.text);
    const std::vector<cell>& v = row.cells;
    const geo::geodetic_position where = position_of(v[2].value, v[3].value, v[1].value);
    const printed pd = in_table_units(wmm2025().evaluate(where, v[0].value));
    const mag::wmm_result rf = model.evaluate(where, v[0].value);
    const printed pf = in_table_units(rf);
    CHECK(rf.status.ok() == (pd.h >= 2000));
    using pairs = std::initializer_list<std::pair<double, double>>;
    for (const auto& [a, b] : pairs{{pf.x, pd.x}, {pf.y, pd.y}, {pf.z, pd.z}, {pf.h, pd.h}, {pf.f, pd.f}}) {
      CHECK(std::abs(a - b) <= u * pd.f);
      max_b = std::max(max_b, std::abs(a - b));
    }
    CHECK(angle_error_deg(pf.d, pd.d) <= u * pd.f / pd.h / deg);
    CHECK(std::abs(pf.i - pd.i) <= u / deg);
    max_d = std::max(max_d, angle_error_deg(pf.d, pd.d));
    const double rate_scale = std::sqrt(pd.dx * pd.dx + pd.dy * pd.dy + pd.dz * pd.dz) + 1.0;
    for (const auto& [a, b] : pairs{{pf.dx, pd.dx}, {pf.dy, pd.dy}, {pf.dz, pd.dz}}) {
      CHECK(std::abs(a - b) <= u * rate_scale);
      max_rate = std::max(max_rate, std::abs(a - b));
    }
  }
  std::printf("[magnetics] float vs double at the 100 WMM2025 points: max |dB| %.2g nT, |dD| %.2g deg, "
              "|d(dB/dt)| %.2g nT/yr\n",
              max_b, max_d, max_rate);
}

// ---------------------------------------------------------------------------------------------
// Validity.

TEST_CASE("magnetics: results outside the model's validity say so", "[magnetics]") {
  const geo::geodetic_position alcala = position_of(40.482, -3.364, 0.6);
  const mag::world_magnetic_model& m = wmm2025();

  const mag::wmm_result inside = m.evaluate(alcala, 2026.0);
  CHECK(inside.status.ok());
  CHECK(inside.status.zone == mag::field_zone::normal);
  CHECK_FALSE(inside.field.grid_variation.has_value());
  REQUIRE(mag::magnetic_declination(m, alcala, 2026.0).has_value());
  CHECK(mag::magnetic_declination(m, alcala, 2026.0)->value() == inside.field.declination.value());

  // Ends of the epoch are inside; beyond them the numbers stay (extrapolated) but are flagged.
  CHECK(m.evaluate(alcala, 2025.0).status.within_epoch);
  CHECK(m.evaluate(alcala, 2030.0).status.within_epoch);
  for (const double year : {2024.99, 2030.01, 2040.0}) {
    INFO("year " << year);
    const mag::wmm_result r = m.evaluate(alcala, year);
    CHECK(r.status.inputs_valid);
    CHECK_FALSE(r.status.within_epoch);
    CHECK_FALSE(r.status.ok());
    CHECK(std::isfinite(r.field.declination.value()));
    CHECK_FALSE(mag::magnetic_declination(m, alcala, year).has_value());
  }

  // Height range -1 .. 850 km.
  CHECK(m.evaluate(position_of(40.482, -3.364, -1.0), 2026.0).status.height_in_range);
  CHECK(m.evaluate(position_of(40.482, -3.364, 850.0), 2026.0).status.height_in_range);
  CHECK_FALSE(m.evaluate(position_of(40.482, -3.364, -1.5), 2026.0).status.ok());
  CHECK_FALSE(m.evaluate(position_of(40.482, -3.364, 1000.0), 2026.0).status.ok());

  // Blackout (H < 2000 nT) and caution (H < 6000 nT): the first WMM2025 test point has
  // H = 1504.3 nT, the second 2164.3 nT.
  const mag::wmm_result black = m.evaluate(position_of(89, -121, 28), 2025.0);
  CHECK(black.status.zone == mag::field_zone::blackout);
  CHECK_FALSE(black.status.ok());
  CHECK(black.status.within_epoch);
  CHECK_FALSE(mag::magnetic_declination(m, position_of(89, -121, 28), 2025.0).has_value());
  const mag::wmm_result caution = m.evaluate(position_of(80, -96, 48), 2025.0);
  CHECK(caution.status.zone == mag::field_zone::caution);
  CHECK(caution.status.ok());

  // Invalid inputs: NaN everywhere, never a number that looks fine.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  using cases = std::initializer_list<std::pair<geo::geodetic_position, double>>;
  for (const auto& [where, year] :
       cases{{position_of(91, 0, 0), 2026.0}, {position_of(nan, 0, 0), 2026.0},
        {position_of(40, 400, 0), 2026.0}, {position_of(40, 0, nan), 2026.0}, {position_of(40, 0, 0), nan},
        {position_of(0, 0, -6378.137), 2026.0}}) {
    const mag::wmm_result r = m.evaluate(where, year);
    CHECK_FALSE(r.status.inputs_valid);
    CHECK_FALSE(r.status.ok());
    CHECK(std::isnan(r.field.north.value()));
    CHECK(std::isnan(r.field.declination.value()));
    CHECK(std::isnan(r.secular_variation.total.value()));
  }
  // A pole written in radians (a few ulps beyond 90 deg) is a pole.
  CHECK(m.evaluate({units::radians_of(pi / 2 * (1 + 1e-15)), units::degrees(0), 0.0 * units::meters}, 2026.0)
            .status.inputs_valid);
}

TEST_CASE("magnetics: decimal years as NOAA counts them", "[magnetics]") {
  CHECK(mag::decimal_year(2025, 1, 1) == 2025.0);
  CHECK(mag::decimal_year(2024, 7, 2) == 2024.0 + 183.0 / 366.0);  // 2024 is a leap year: 2024.5
  CHECK(mag::decimal_year(2024, 7, 2) == 2024.5);
  CHECK(mag::decimal_year(2025, 7, 2) == 2025.0 + 182.0 / 365.0);
  CHECK(mag::decimal_year(2025, 12, 31) == 2025.0 + 364.0 / 365.0);
  CHECK(mag::decimal_year(2000, 3, 1) == 2000.0 + 60.0 / 366.0);  // 2000 is a leap year
  CHECK(mag::decimal_year(2100, 3, 1) == 2100.0 + 59.0 / 365.0);  // 2100 is not
  CHECK_THROWS_AS(mag::decimal_year(2025, 2, 29), std::invalid_argument);
  CHECK_THROWS_AS(mag::decimal_year(2025, 13, 1), std::invalid_argument);
  CHECK_THROWS_AS(mag::decimal_year(2025, 4, 31), std::invalid_argument);
  CHECK_THROWS_AS(mag::decimal_year(2025, 1, 0), std::invalid_argument);
}

TEST_CASE("magnetics: unit helpers round-trip", "[magnetics]") {
  CHECK(mag::nanotesla(48000.0).value() == Approx(48e-6).epsilon(1e-15));
  CHECK(mag::in_nanotesla(mag::nanotesla(48000.0)) == Approx(48000.0).epsilon(1e-15));
  CHECK(mag::in_nanotesla(units::microtesla(48.0)) == Approx(48000.0).epsilon(1e-15));
  CHECK(mag::in_nanotesla_per_year(mag::nanotesla_per_year(-12.5)) == Approx(-12.5).epsilon(1e-15));
  CHECK(mag::nanotesla_per_year(1.0).value() == Approx(1e-9 / 31557600.0).epsilon(1e-15));
  CHECK(mag::in_degrees_per_year(mag::degrees_per_year(0.25)) == Approx(0.25).epsilon(1e-15));
}

// ---------------------------------------------------------------------------------------------
// Compass.

namespace {

/// The field of given declination, inclination and intensity in ENU: horizontal part toward
/// azimuth D (clockwise from north), dipping I below the horizontal.
Eigen::Vector3d field_enu(double d_rad, double i_rad, double f) {
  return Eigen::Vector3d(f * std::cos(i_rad) * std::sin(d_rad), f * std::cos(i_rad) * std::cos(d_rad),
                         -f * std::sin(i_rad));
}

/// A direction in ENU of azimuth alpha (clockwise from north) and elevation epsilon.
Eigen::Vector3d direction_enu(double alpha, double elevation) {
  return Eigen::Vector3d(std::cos(elevation) * std::sin(alpha), std::cos(elevation) * std::cos(alpha),
                         std::sin(elevation));
}

/// What the phone reads for a world vector when its attitude is R_WS (phone -> world): R_WS^T v.
Eigen::Vector3d in_phone(const Eigen::Matrix3d& r_ws, const Eigen::Vector3d& v_world) {
  const Eigen::Matrix3d r_sw = r_ws.transpose();
  return r_sw * v_world;
}

autocal::magnetic_field3 tesla3(const Eigen::Vector3d& v) { return autocal::magnetic_field3::from_si(v); }
autocal::acceleration3 gravity_reading(const Eigen::Matrix3d& r_ws, double scale = 9.80665) {
  // Android sign: the reading points up, (0, 0, +g) in world axes.
  return autocal::acceleration3::from_si(in_phone(r_ws, Eigen::Vector3d(0, 0, scale)));
}

}  // namespace

TEST_CASE("magnetics: tilt-compensated heading, analytic case", "[magnetics]") {
  // A synthetic field (D = +12.5 deg, I = 58 deg, 45 uT), phones in many attitudes, axes of known
  // azimuth alpha and elevation: the heading must be alpha, the magnetic heading alpha - D, the
  // measured dip I, whatever the attitude and the axis's elevation.
  const double d = 12.5 * deg, incl = 58 * deg;
  const Eigen::Vector3d b_w = field_enu(d, incl, 45e-6);
  std::vector<Eigen::Matrix3d> attitudes;
  for (const double yaw : {0.0, 37.0, -120.0, 179.0})
    for (const double pitch : {0.0, 25.0, -60.0, 89.0})
      for (const double roll : {0.0, 90.0, -45.0, 180.0})
        attitudes.push_back(autocal::euler_zyx<double>{yaw * deg, pitch * deg, roll * deg}.matrix());
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(-pi, pi);
  std::uniform_real_distribution<double> elev(-80 * deg, 80 * deg);
  double max_err = 0;
  for (const Eigen::Matrix3d& r_ws : attitudes) {
    for (int k = 0; k < 12; ++k) {
      const double alpha = k == 0 ? pi : angle(rng);  // k = 0: due south, the (-pi, pi] edge
      const double e = k == 0 ? 0.0 : elev(rng);
      const Eigen::Vector3d axis = in_phone(r_ws, direction_enu(alpha, e)) * 3.0;  // any length
      const mag::compass_heading h = mag::tilt_compensated_heading(
          tesla3(in_phone(r_ws, b_w)), gravity_reading(r_ws, k % 2 ? 9.80665 : 3.0), axis, units::radians_of(d));
      INFO("alpha " << alpha / deg << " elevation " << e / deg);
      REQUIRE(h.ok());
      const double err = std::abs(autocal::wrap_pi(h.true_heading.value() - alpha));
      CHECK(err < 1e-12);
      CHECK(std::abs(autocal::wrap_pi(h.magnetic_heading.value() - (alpha - d))) < 1e-12);
      CHECK(std::abs(h.measured_inclination.value() - incl) < 1e-12);
      CHECK(h.true_heading.value() > -pi);
      CHECK(h.true_heading.value() <= pi);
      max_err = std::max(max_err, err);
    }
  }
  std::printf("[magnetics] compass, %zu attitudes x 12 axes: max heading error %.1e rad\n", attitudes.size(),
              max_err);

  // Android's convention: flat face up, top edge (+y) toward magnetic north -> magnetic heading 0;
  // toward magnetic east -> +90 deg.
  const Eigen::Matrix3d to_magnetic_north = autocal::rot_z(-d);  // phone y -> azimuth D
  const mag::compass_heading n = mag::tilt_compensated_heading(
      tesla3(in_phone(to_magnetic_north, b_w)), gravity_reading(to_magnetic_north), Eigen::Vector3d::UnitY(),
      units::radians_of(d));
  REQUIRE(n.ok());
  CHECK(std::abs(n.magnetic_heading.value()) < 1e-12);
  CHECK(std::abs(n.true_heading.value() - d) < 1e-12);
  const mag::compass_heading east = mag::tilt_compensated_heading(
      tesla3(in_phone(to_magnetic_north, b_w)), gravity_reading(to_magnetic_north), Eigen::Vector3d::UnitX(),
      units::radians_of(d));
  CHECK(std::abs(east.magnetic_heading.value() - pi / 2) < 1e-12);
}

TEST_CASE("magnetics: compass with the model's declination, end to end", "[magnetics]") {
  // The world field from the WMM at Alcala de Henares, read by a tilted phone; the heading of an
  // axis of known azimuth, with magnetic_declination applied, is that azimuth.
  const geo::geodetic_position alcala = position_of(40.482, -3.364, 0.6);
  const mag::wmm_result r = wmm2025().evaluate(alcala, 2026.5);
  REQUIRE(r.status.ok());
  const Eigen::Vector3d b_w = r.enu().si();
  CHECK(std::abs(std::atan2(b_w.x(), b_w.y()) - r.field.declination.value()) < 1e-12);
  const Eigen::Vector3d ned = r.ned().si();
  CHECK(ned.x() == b_w.y());
  CHECK(ned.z() == -b_w.z());
  const std::optional<units::angle> decl = mag::magnetic_declination(wmm2025(), alcala, 2026.5);
  REQUIRE(decl.has_value());
  const Eigen::Matrix3d r_ws = autocal::euler_zyx<double>{100 * deg, -20 * deg, 75 * deg}.matrix();
  const double alpha = -135 * deg;
  const mag::compass_heading h = mag::tilt_compensated_heading(
      tesla3(in_phone(r_ws, b_w)), gravity_reading(r_ws), in_phone(r_ws, direction_enu(alpha, 5 * deg)), *decl);
  REQUIRE(h.ok());
  CHECK(std::abs(autocal::wrap_pi(h.true_heading.value() - alpha)) < 1e-12);
  CHECK(std::abs(h.measured_inclination.value() - r.field.inclination.value()) < 1e-12);
}

TEST_CASE("magnetics: compass refuses what it cannot measure", "[magnetics]") {
  const Eigen::Vector3d b_w = field_enu(5 * deg, 60 * deg, 45e-6);
  const Eigen::Matrix3d flat = Eigen::Matrix3d::Identity();
  const autocal::magnetic_field3 b = tesla3(in_phone(flat, b_w));
  const auto status = [&](const autocal::magnetic_field3& m, const autocal::acceleration3& g,
                          const Eigen::Vector3d& axis, units::angle decl = units::degrees(5.0)) {
    const mag::compass_heading h = mag::tilt_compensated_heading(m, g, axis, decl);
    if (!h.ok()) CHECK(std::isnan(h.true_heading.value()));
    return h.status;
  };
  CHECK(status(b, gravity_reading(flat), Eigen::Vector3d::UnitY()) == mag::compass_status::ok);
  // The axis straight up or down, or within 1 deg of it.
  CHECK(status(b, gravity_reading(flat), Eigen::Vector3d::UnitZ()) == mag::compass_status::axis_vertical);
  CHECK(status(b, gravity_reading(flat), -Eigen::Vector3d::UnitZ()) == mag::compass_status::axis_vertical);
  CHECK(status(b, gravity_reading(flat), direction_enu(0, 89.5 * deg)) == mag::compass_status::axis_vertical);
  CHECK(status(b, gravity_reading(flat), direction_enu(0, 88.5 * deg)) == mag::compass_status::ok);
  // A vertical field (at a magnetic pole).
  CHECK(status(tesla3(field_enu(0, 89.9 * deg, 45e-6)), gravity_reading(flat), Eigen::Vector3d::UnitY()) ==
        mag::compass_status::field_vertical);
  // Free fall, no field, a zero axis, NaN.
  CHECK(status(b, autocal::acceleration3{}, Eigen::Vector3d::UnitY()) == mag::compass_status::no_gravity);
  CHECK(status(autocal::magnetic_field3{}, gravity_reading(flat), Eigen::Vector3d::UnitY()) ==
        mag::compass_status::no_field);
  CHECK(status(b, gravity_reading(flat), Eigen::Vector3d::Zero()) == mag::compass_status::invalid_input);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  CHECK(status(b, gravity_reading(flat), Eigen::Vector3d(nan, 1, 0)) == mag::compass_status::invalid_input);
  CHECK(status(b, gravity_reading(flat), Eigen::Vector3d::UnitY(), units::radians_of(nan)) ==
        mag::compass_status::invalid_input);
}
