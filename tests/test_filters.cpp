// Tests of the filter box (paper Section III-A, Eq. 1): linear_kalman against KalmanFilter.NET
// examples 9 and 10 (published checkpoints and per-step numpy trajectories, data in
// tests/data/kalman, see SOURCES.md there), the kalman_cv policy against analytic results, the
// low_pass and pass_through policies, and the filter-policy trait.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <new>
#include <sstream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include <Eigen/Core>

#include "autocal/filters/filter_policy.hpp"
#include "autocal/filters/kalman_cv.hpp"
#include "autocal/filters/linear_kalman.hpp"
#include "autocal/filters/low_pass.hpp"
#include "autocal/filters/pass_through.hpp"
#include "autocal/units.hpp"
#include "catch.hpp"

// Counting replacements of the global allocation functions: the filters must not allocate.
namespace {
std::size_t allocation_count = 0;
void* counted_allocation(std::size_t size) {
  ++allocation_count;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
}  // namespace
void* operator new(std::size_t size) { return counted_allocation(size); }
void* operator new[](std::size_t size) { return counted_allocation(size); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
// The nothrow forms too: Catch2 registers its tests with new(std::nothrow), and a sanitizer's own
// nothrow new would otherwise hand memory to the free() above (alloc-dealloc mismatch).
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  ++allocation_count;
  return std::malloc(size == 0 ? 1 : size);
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  ++allocation_count;
  return std::malloc(size == 0 ? 1 : size);
}
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }

namespace {

using autocal::signal_kind;
using autocal::filters::kalman_cv;
using autocal::filters::linear_kalman;
using autocal::filters::low_pass;
using autocal::filters::pass_through;
namespace units = autocal::units;

// ---------------------------------------------------------------------------------------------
// A tiny JSON reader: enough for the numpy trajectories (objects, arrays, numbers, strings).

struct json {
  enum class kind { null, boolean, number, string, array, object };
  kind k = kind::null;
  double num = 0.0;
  bool flag = false;
  std::string str;
  std::vector<json> items;        // array elements, or object values
  std::vector<std::string> keys;  // object keys, parallel to items

  const json& operator[](const std::string& key) const {
    for (std::size_t i = 0; i < keys.size(); ++i) {
      if (keys[i] == key) return items[i];
    }
    throw std::runtime_error("json: no key " + key);
  }
  const json& operator[](std::size_t i) const { return items.at(i); }
  [[nodiscard]] std::size_t size() const { return items.size(); }
  [[nodiscard]] double number() const {
    if (k != kind::number) throw std::runtime_error("json: not a number");
    return num;
  }
};

class json_reader {
 public:
  explicit json_reader(const std::string& text) : s_(text) {}
  json parse() {
    json v = value();
    skip();
    if (pos_ != s_.size()) fail("trailing characters");
    return v;
  }

 private:
  [[noreturn]] void fail(const char* what) const {
    throw std::runtime_error(std::string("json: ") + what + " at " + std::to_string(pos_));
  }
  void skip() {
    while (pos_ < s_.size() && (s_[pos_] == ' ' || s_[pos_] == '\n' || s_[pos_] == '\r' ||
                                s_[pos_] == '\t')) {
      ++pos_;
    }
  }
  char peek() {
    skip();
    if (pos_ >= s_.size()) fail("unexpected end");
    return s_[pos_];
  }
  void expect(char c) {
    if (peek() != c) fail("unexpected character");
    ++pos_;
  }
  std::string string_value() {
    expect('"');
    std::string out;
    while (pos_ < s_.size() && s_[pos_] != '"') {
      if (s_[pos_] == '\\') ++pos_;  // escapes: keep the escaped character (none needed here)
      if (pos_ < s_.size()) out += s_[pos_++];
    }
    expect('"');
    return out;
  }
  bool literal(const char* word) {
    const std::string w(word);
    if (s_.compare(pos_, w.size(), w) == 0) {
      pos_ += w.size();
      return true;
    }
    return false;
  }
  json value() {
    json v;
    const char c = peek();
    if (c == '{') {
      v.k = json::kind::object;
      ++pos_;
      if (peek() == '}') {
        ++pos_;
        return v;
      }
      for (;;) {
        v.keys.push_back(string_value());
        expect(':');
        v.items.push_back(value());
        if (peek() == ',') {
          ++pos_;
          continue;
        }
        expect('}');
        return v;
      }
    }
    if (c == '[') {
      v.k = json::kind::array;
      ++pos_;
      if (peek() == ']') {
        ++pos_;
        return v;
      }
      for (;;) {
        v.items.push_back(value());
        if (peek() == ',') {
          ++pos_;
          continue;
        }
        expect(']');
        return v;
      }
    }
    if (c == '"') {
      v.k = json::kind::string;
      v.str = string_value();
      return v;
    }
    if (literal("true")) {
      v.k = json::kind::boolean;
      v.flag = true;
      return v;
    }
    if (literal("false")) {
      v.k = json::kind::boolean;
      return v;
    }
    if (literal("null")) return v;
    // number
    const char* begin = s_.c_str() + pos_;
    char* end = nullptr;
    v.num = std::strtod(begin, &end);
    if (end == begin) fail("bad value");
    pos_ += static_cast<std::size_t>(end - begin);
    v.k = json::kind::number;
    return v;
  }

  const std::string& s_;
  std::size_t pos_ = 0;
};

std::string read_text(const std::string& relative) {
  const std::string path = std::string(AUTOCAL_TEST_DATA_DIR) + "/" + relative;
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

const json& trajectories() {
  static const json doc = [] {
    const std::string text =
        read_text("kalman/kalmanfilter_net_examples_9_10_numpy_trajectories.json");
    return json_reader(text).parse();
  }();
  return doc;
}

/// The numbers of a "# name = v v v" line of kalmanfilter_net_examples.txt.
std::vector<double> example_sequence(const std::string& name) {
  static const std::string text = read_text("kalman/kalmanfilter_net_examples.txt");
  std::istringstream lines(text);
  std::string line;
  const std::string prefix = "# " + name + " = ";
  while (std::getline(lines, line)) {
    if (line.compare(0, prefix.size(), prefix) == 0) {
      std::istringstream values(line.substr(prefix.size()));
      std::vector<double> out;
      double v = 0.0;
      while (values >> v) out.push_back(v);
      return out;
    }
  }
  throw std::runtime_error("no sequence " + name);
}

/// A JSON number, array or array of arrays as a fixed-size matrix (vectors as columns).
template <class T, int R, int C>
Eigen::Matrix<T, R, C> to_matrix(const json& j) {
  Eigen::Matrix<T, R, C> m;
  if (j.k == json::kind::number) {
    REQUIRE((R == 1 && C == 1));
    m(0, 0) = static_cast<T>(j.num);
    return m;
  }
  if (C == 1 && j.size() == static_cast<std::size_t>(R) && j[0].k == json::kind::number) {
    for (int r = 0; r < R; ++r) m(r, 0) = static_cast<T>(j[static_cast<std::size_t>(r)].number());
    return m;
  }
  REQUIRE(j.size() == static_cast<std::size_t>(R));
  for (int r = 0; r < R; ++r) {
    const json& row = j[static_cast<std::size_t>(r)];
    REQUIRE(row.size() == static_cast<std::size_t>(C));
    for (int c = 0; c < C; ++c) {
      m(r, c) = static_cast<T>(row[static_cast<std::size_t>(c)].number());
    }
  }
  return m;
}

// ---------------------------------------------------------------------------------------------
// Tolerances and comparisons.

/// Relative agreement with an independent double-precision computation, per scalar type.
template <class T>
constexpr double trajectory_tolerance() {
  return std::is_same_v<T, float> ? 2e-4 : 1e-9;
}

/// Every entry within tol of the reference, relative to the reference matrix's largest entry
/// (so exact zeros in the reference are compared on the matrix's scale).
template <class A, class B>
void check_matrix(const Eigen::MatrixBase<A>& actual, const Eigen::MatrixBase<B>& expected,
                  double tol, const std::string& what) {
  REQUIRE(actual.rows() == expected.rows());
  REQUIRE(actual.cols() == expected.cols());
  const double scale = std::max(1e-300, static_cast<double>(expected.cwiseAbs().maxCoeff()));
  for (Eigen::Index r = 0; r < actual.rows(); ++r) {
    for (Eigen::Index c = 0; c < actual.cols(); ++c) {
      const double a = static_cast<double>(actual(r, c));
      const double e = static_cast<double>(expected(r, c));
      INFO(what << "(" << r << "," << c << "): actual " << a << ", expected " << e);
      CHECK(std::abs(a - e) <= tol * scale);
    }
  }
}

/// The published-checkpoint test of FrancoisCarouge/Kalman's samples: |1 - actual/expected| < tol.
void check_published(double actual, double expected, double tol, const std::string& what) {
  INFO(what << ": actual " << actual << ", published " << expected << ", tolerance " << tol);
  CHECK(std::abs(1.0 - actual / expected) < tol);
}

// ---------------------------------------------------------------------------------------------
// KalmanFilter.NET Example 10: rocket altitude, 2 states, 1 measurement, 1 control input.

template <class T>
using rocket_filter = linear_kalman<T, 2, 1, 1>;

/// The filter of Example 10 set up from one JSON variant (F, G, Q, H, R, x0, P0).
template <class T>
rocket_filter<T> rocket_from(const json& e) {
  rocket_filter<T> kf;
  kf.F() = to_matrix<T, 2, 2>(e["F"]);
  kf.G() = to_matrix<T, 2, 1>(e["G"]);
  kf.Q() = to_matrix<T, 2, 2>(e["Q"]);
  kf.H() = to_matrix<T, 1, 2>(e["H"]);
  kf.R() = to_matrix<T, 1, 1>(e["R"]);
  kf.x() = to_matrix<T, 2, 1>(e["x0"]);
  kf.P() = to_matrix<T, 2, 2>(e["P0"]);
  return kf;
}

/// Every predict and update of one Example 10 variant against the numpy trajectory.
template <class T>
void check_rocket_trajectory(const std::string& variant) {
  const json& e = trajectories()[variant];
  rocket_filter<T> kf = rocket_from<T>(e);
  const double tol = trajectory_tolerance<T>();
  using control = typename rocket_filter<T>::control_vector;

  REQUIRE(kf.predict(control::Constant(static_cast<T>(e["u0"].number()))));
  check_matrix(kf.x(), to_matrix<double, 2, 1>(e["first_prediction"]["x"]), tol, "x(1|0)");
  check_matrix(kf.P(), to_matrix<double, 2, 2>(e["first_prediction"]["P"]), tol, "P(1|0)");

  const json& steps = e["trajectory"];
  REQUIRE(steps.size() == 30);
  for (std::size_t i = 0; i < steps.size(); ++i) {
    const json& s = steps[i];
    INFO(variant << " step n = " << s["n"].number());
    REQUIRE(kf.update(static_cast<T>(s["z"].number())));
    check_matrix(kf.x(), to_matrix<double, 2, 1>(s["x_upd"]), tol, "x_upd");
    check_matrix(kf.P(), to_matrix<double, 2, 2>(s["P_upd"]), tol, "P_upd");
    check_matrix(kf.K(), to_matrix<double, 2, 1>(s["K"]), tol, "K");
    REQUIRE(kf.predict(control::Constant(static_cast<T>(s["u"].number()))));
    check_matrix(kf.x(), to_matrix<double, 2, 1>(s["x_pred"]), tol, "x_pred");
    check_matrix(kf.P(), to_matrix<double, 2, 2>(s["P_pred"]), tol, "P_pred");
  }
}

/// The checkpoints published by KalmanFilter.NET / asserted in kf_2x1x1_1d_rocket_altitude.cpp
/// (values and tolerances copied from kalmanfilter_net_examples.txt), with the measurement and
/// accelerometer sequences read from that file.
template <class T>
void check_rocket_published(const std::string& variant) {
  const json& e = trajectories()[variant];
  rocket_filter<T> kf = rocket_from<T>(e);
  using control = typename rocket_filter<T>::control_vector;
  const std::vector<double> z = example_sequence("z");
  const std::vector<double> a = example_sequence("a");
  REQUIRE(z.size() == 30);
  REQUIRE(a.size() == 30);
  const double g = -9.8;
  INFO(variant);

  REQUIRE(kf.predict(control::Constant(static_cast<T>(-g))));
  check_published(kf.x()(0), 0.3, 0.03, "x(1|0) p");
  check_published(kf.x()(1), 2.45, 0.03, "x(1|0) v");
  check_published(kf.P()(0, 0), 531.25, 0.001, "P(1|0)(0,0)");
  check_published(kf.P()(0, 1), 125.0, 0.001, "P(1|0)(0,1)");
  check_published(kf.P()(1, 0), 125.0, 0.001, "P(1|0)(1,0)");
  check_published(kf.P()(1, 1), 500.0, 0.001, "P(1|0)(1,1)");

  REQUIRE(kf.update(static_cast<T>(z[0])));
  check_published(kf.x()(0), -18.35, 0.001, "x(1|1) p");
  check_published(kf.x()(1), -1.94, 0.001, "x(1|1) v");
  check_published(kf.P()(0, 0), 228.2, 0.001, "P(1|1)(0,0)");
  check_published(kf.P()(0, 1), 53.7, 0.001, "P(1|1)(0,1)");
  check_published(kf.P()(1, 0), 53.7, 0.001, "P(1|1)(1,0)");
  check_published(kf.P()(1, 1), 483.2, 0.001, "P(1|1)(1,1)");

  REQUIRE(kf.predict(control::Constant(static_cast<T>(a[0] + g))));
  check_published(kf.x()(0), -17.9, 0.001, "x(2|1) p");
  check_published(kf.x()(1), 5.54, 0.001, "x(2|1) v");
  check_published(kf.P()(0, 0), 285.2, 0.001, "P(2|1)(0,0)");
  check_published(kf.P()(0, 1), 174.5, 0.001, "P(2|1)(0,1)");
  check_published(kf.P()(1, 0), 174.5, 0.001, "P(2|1)(1,0)");
  check_published(kf.P()(1, 1), 483.2, 0.001, "P(2|1)(1,1)");

  REQUIRE(kf.update(static_cast<T>(z[1])));
  REQUIRE(kf.predict(control::Constant(static_cast<T>(a[1] + g))));
  check_published(kf.x()(0), -12.3, 0.002, "x(3|2) p");
  check_published(kf.x()(1), 14.8, 0.002, "x(3|2) v");
  check_published(kf.P()(0, 0), 244.9, 0.001, "P(3|2)(0,0)");
  check_published(kf.P()(0, 1), 211.6, 0.001, "P(3|2)(0,1)");
  check_published(kf.P()(1, 0), 211.6, 0.001, "P(3|2)(1,0)");
  check_published(kf.P()(1, 1), 438.8, 0.001, "P(3|2)(1,1)");

  for (std::size_t n = 2; n < 29; ++n) {
    REQUIRE(kf.update(static_cast<T>(z[n])));
    REQUIRE(kf.predict(control::Constant(static_cast<T>(a[n] + g))));
  }
  REQUIRE(kf.update(static_cast<T>(z[29])));
  check_published(kf.P()(0, 0), 49.3, 0.001, "P(30|30)(0,0)");
  // The published gain "converged to 0.12".
  CHECK(std::abs(kf.K()(0) - T(0.12)) < T(0.005));

  REQUIRE(kf.predict(control::Constant(static_cast<T>(a[29] + g))));
  check_published(kf.x()(0), 831.5, 0.001, "x(31|30) p");
  check_published(kf.x()(1), 222.94, 0.001, "x(31|30) v");
  check_published(kf.P()(0, 0), 54.3, 0.01, "P(31|30)(0,0)");
  check_published(kf.P()(0, 1), 10.4, 0.01, "P(31|30)(0,1)");
  check_published(kf.P()(1, 0), 10.4, 0.01, "P(31|30)(1,0)");
  check_published(kf.P()(1, 1), 2.6, 0.01, "P(31|30)(1,1)");
}

// ---------------------------------------------------------------------------------------------
// KalmanFilter.NET Example 9: 2-D vehicle, 6 states, 2 measurements, no control.

template <class T>
using vehicle_filter = linear_kalman<T, 6, 2>;

template <class T>
vehicle_filter<T> vehicle_from(const json& e) {
  vehicle_filter<T> kf;
  kf.F() = to_matrix<T, 6, 6>(e["F"]);
  kf.Q() = to_matrix<T, 6, 6>(e["Q"]);
  kf.H() = to_matrix<T, 2, 6>(e["H"]);
  kf.R() = to_matrix<T, 2, 2>(e["R"]);
  kf.x() = to_matrix<T, 6, 1>(e["x0"]);
  kf.P() = to_matrix<T, 6, 6>(e["P0"]);
  return kf;
}

// ---------------------------------------------------------------------------------------------
// kalman_cv helpers.

/// Independent Riccati recursion for the constant-velocity channel (scalar formulas, double):
/// predict P = F P F^T + Q with Q = diag(q, q_rate); gain k = P H^T / (H P H^T + r);
/// update P = (I - k H) P (the optimal-gain form, algebraically equal to Joseph's).
struct cv_riccati {
  double q, q_rate, r;
  double p00, p01, p11;
  double k0 = 0.0, k1 = 0.0;
  cv_riccati(double q_, double q_rate_, double r_, double p0_rate)
      : q(q_), q_rate(q_rate_), r(r_), p00(r_), p01(0.0), p11(p0_rate) {}
  void step(double dt) {
    const double a00 = p00 + 2.0 * dt * p01 + dt * dt * p11 + q;
    const double a01 = p01 + dt * p11;
    const double a11 = p11 + q_rate;
    const double s = a00 + r;
    k0 = a00 / s;
    k1 = a01 / s;
    p00 = (1.0 - k0) * a00;
    p01 = (1.0 - k0) * a01;
    p11 = a11 - k1 * a01;
  }
};

/// A deterministic, uneven dt sequence in [0.03, 0.33] s (iPhone 4 style: ~14 Hz dropping to 3 Hz).
double uneven_dt(std::size_t i) {
  return 0.03 + 0.3 * std::abs(std::sin(0.7 * static_cast<double>(i) + 0.3));
}

/// A deterministic wiggly test signal.
double wiggle(double t) { return 0.3 * std::sin(1.3 * t) + 0.1 * std::cos(7.0 * t) + 0.05; }

template <class Unit>
autocal::filters::channel_noise<Unit> si_noise(double q, double r) {
  using v = typename autocal::filters::channel_noise<Unit>::variance;
  return {v::from_value(q), v::from_value(r)};
}

}  // namespace

// =============================================================================================
// linear_kalman

TEMPLATE_TEST_CASE("linear_kalman: KalmanFilter.NET example 10 (rocket altitude)",
                   "[filters][linear_kalman]", float, double) {
  SECTION("data files agree: txt sequences are the JSON measurements") {
    const std::vector<double> z = example_sequence("z");
    const json& steps = trajectories()["example10_rocket_altitude_G_exact"]["trajectory"];
    REQUIRE(z.size() == steps.size());
    for (std::size_t i = 0; i < z.size(); ++i) CHECK(steps[i]["z"].number() == z[i]);
  }
  SECTION("every step of the numpy trajectory, G = [dt^2/2, dt] exact") {
    check_rocket_trajectory<TestType>("example10_rocket_altitude_G_exact");
  }
  SECTION("every step of the numpy trajectory, G = [0.0313, dt] as published") {
    check_rocket_trajectory<TestType>("example10_rocket_altitude_G_rounded_0.0313");
  }
  SECTION("published checkpoints, G as published") {
    check_rocket_published<TestType>("example10_rocket_altitude_G_rounded_0.0313");
  }
  SECTION("published checkpoints, G exact") {
    check_rocket_published<TestType>("example10_rocket_altitude_G_exact");
  }
}

TEMPLATE_TEST_CASE("linear_kalman: KalmanFilter.NET example 9 (2-D vehicle)",
                   "[filters][linear_kalman]", float, double) {
  const json& e = trajectories()["example9_vehicle_2d_constant_acceleration"];
  vehicle_filter<TestType> kf = vehicle_from<TestType>(e);
  using z_vector = typename vehicle_filter<TestType>::measurement_vector;
  const json& steps = e["trajectory"];
  REQUIRE(steps.size() == 35);

  const std::vector<double> zx = example_sequence("z_x");
  const std::vector<double> zy = example_sequence("z_y");
  REQUIRE(zx.size() == 35);
  REQUIRE(zy.size() == 35);

  const double tol = trajectory_tolerance<TestType>();
  REQUIRE(kf.predict());
  for (std::size_t i = 0; i < steps.size(); ++i) {
    const json& s = steps[i];
    INFO("step n = " << s["n"].number());
    CHECK(s["z"][0].number() == zx[i]);
    CHECK(s["z"][1].number() == zy[i]);
    const z_vector z(static_cast<TestType>(zx[i]), static_cast<TestType>(zy[i]));
    REQUIRE(kf.update(z));
    check_matrix(kf.x(), to_matrix<double, 6, 1>(s["x_upd"]), tol, "x_upd");
    check_matrix(kf.P(), to_matrix<double, 6, 6>(s["P_upd"]), tol, "P_upd");
    REQUIRE(kf.predict());
    check_matrix(kf.x(), to_matrix<double, 6, 1>(s["x_pred"]), tol, "x_pred");
    check_matrix(kf.P(), to_matrix<double, 6, 6>(s["P_pred"]), tol, "P_pred");

    if (i == 1) {  // published: after update(z2) + predict, 0.1 %
      const double published[6] = {-277.8, 148.3, 94.5, 249.8, -85.9, -63.6};
      for (int k = 0; k < 6; ++k) check_published(kf.x()(k), published[k], 0.001, "x after z2");
    }
  }
  // Published: after update(z35) + predict: x at 0.6 %, P at 0.1 %.
  const double published_x[6] = {298.5, -1.65, -1.9, -22.5, -26.1, -0.64};
  for (int k = 0; k < 6; ++k) check_published(kf.x()(k), published_x[k], 0.006, "x after z35");
  check_published(kf.P()(0, 0), 11.25, 0.001, "P(0,0)");
  check_published(kf.P()(0, 1), 4.5, 0.001, "P(0,1)");
  check_published(kf.P()(0, 2), 0.9, 0.001, "P(0,2)");
  check_published(kf.P()(1, 1), 2.4, 0.001, "P(1,1)");
  check_published(kf.P()(2, 2), 0.2, 0.001, "P(2,2)");
  check_published(kf.P()(3, 3), 11.25, 0.001, "P(3,3)");
}

TEMPLATE_TEST_CASE("linear_kalman: refused steps leave the state untouched",
                   "[filters][linear_kalman]", float, double) {
  using T = TestType;
  using kf_type = linear_kalman<T, 2, 1, 1>;
  kf_type kf;
  kf.F() << T(1), T(0.5), T(0), T(1);
  kf.G() << T(0.125), T(0.5);
  kf.H() << T(1), T(0);
  kf.R()(0, 0) = T(4);
  kf.Q() = T(0.01) * kf_type::state_matrix::Identity();
  REQUIRE(kf.predict());
  REQUIRE(kf.update(T(1)));
  const kf_type before = kf;
  const T nan = std::numeric_limits<T>::quiet_NaN();
  const T inf = std::numeric_limits<T>::infinity();

  CHECK_FALSE(kf.update(nan));
  CHECK_FALSE(kf.update(inf));
  CHECK_FALSE(kf.predict(typename kf_type::control_vector(nan)));
  kf.R()(0, 0) = T(-1e6);  // S not positive definite
  CHECK_FALSE(kf.update(T(2)));
  kf.R()(0, 0) = T(4);
  kf.F()(0, 1) = std::numeric_limits<T>::max();  // F P F^T overflows
  CHECK_FALSE(kf.predict());
  kf.F()(0, 1) = T(0.5);

  CHECK(kf.x() == before.x());
  CHECK(kf.P() == before.P());
  CHECK(kf.K() == before.K());
  CHECK(kf.predict());
  CHECK(kf.update(T(2)));
  CHECK(kf.x().allFinite());
}

// =============================================================================================
// kalman_cv

TEST_CASE("kalman_cv: paper defaults, typed, in the units the paper's iPhones reported",
          "[filters][kalman_cv]") {
  const kalman_cv::parameters p;
  CHECK(p.valid());
  const double g2 = 9.80665 * 9.80665;
  CHECK(p.acceleration.process.value() == Approx(1e-5 * g2).epsilon(1e-15));
  CHECK(p.acceleration.measurement.value() == Approx(g2).epsilon(1e-15));
  CHECK(p.attitude.process.value() == Approx(1e-1).epsilon(1e-15));
  CHECK(p.attitude.measurement.value() == Approx(1.0).epsilon(1e-15));
  CHECK(p.derivative_time_scale.value() == 1.0);
  // The paper's ratios Q/R: 1e-5 (acceleration), 1e-1 (attitude).
  CHECK((p.acceleration.process / p.acceleration.measurement).value() ==
        Approx(1e-5).epsilon(1e-14));
  CHECK((p.attitude.process / p.attitude.measurement).value() == Approx(1e-1).epsilon(1e-14));

  const kalman_cv::type<double> acc(p, signal_kind::acceleration);
  const kalman_cv::type<double> att(p, signal_kind::attitude);
  CHECK(acc.process_variance() == Approx(1e-5 * g2));
  CHECK(acc.measurement_variance() == Approx(g2));
  CHECK(att.process_variance() == Approx(0.1));
  CHECK(att.measurement_variance() == Approx(1.0));
  CHECK_FALSE(acc.initialised());

  SECTION("invalid values fall back to the paper defaults") {
    kalman_cv::parameters bad;
    bad.acceleration = si_noise<boost::units::si::acceleration>(-1.0, 0.0);
    bad.derivative_time_scale = std::numeric_limits<double>::quiet_NaN() * units::seconds;
    CHECK_FALSE(bad.valid());
    const kalman_cv::type<double> f(bad, signal_kind::acceleration);
    CHECK(f.process_variance() == Approx(1e-5 * g2));
    CHECK(f.measurement_variance() == Approx(g2));
  }
}

TEMPLATE_TEST_CASE("kalman_cv: a constant input is tracked exactly after initialisation",
                   "[filters][kalman_cv]", float, double) {
  using T = TestType;
  const kalman_cv::parameters p;
  for (const signal_kind kind : {signal_kind::acceleration, signal_kind::attitude}) {
    for (const double c : {0.0, 1.5, -9.80665, 0.7853981633974483, 1234.5}) {
      if (kind == signal_kind::attitude && std::abs(c) > 3.0) continue;
      INFO("c = " << c);
      kalman_cv::type<T> f(p, kind);
      const T value = static_cast<T>(c);
      CHECK(f.update(value, T(0.05)) == value);
      CHECK(f.initialised());
      for (std::size_t i = 0; i < 2000; ++i) {
        const T y = f.update(value, static_cast<T>(uneven_dt(i)));
        if (y != value) {
          FAIL("step " << i << ": " << y << " != " << value);
        }
      }
      CHECK(f.state()(1) == T(0));
    }
  }
}

TEMPLATE_TEST_CASE("kalman_cv: a ramp is tracked with zero steady-state error",
                   "[filters][kalman_cv]", float, double) {
  using T = TestType;
  const kalman_cv::parameters p;  // acceleration q/r = 1e-5 (slow), attitude 1e-1 (fast)
  const double slope = 0.1;       // unit per second
  const double tol = std::is_same_v<T, float> ? 2e-5 : 1e-12;

  SECTION("steady 20 Hz") {
    for (const signal_kind kind : {signal_kind::acceleration, signal_kind::attitude}) {
      kalman_cv::type<T> f(p, kind);
      const double dt = 0.05;
      double t = 0.0;
      f.update(T(0), T(dt));
      double error = 0.0;
      const std::size_t steps = 4000;  // 200 s; the acceleration channel settles in ~100 s
      for (std::size_t i = 0; i < steps; ++i) {
        t += dt;
        const T s = static_cast<T>(slope * t);
        error = static_cast<double>(f.update(s, T(dt))) - static_cast<double>(s);
      }
      // An attitude ramp of 20 rad crosses +-pi several times: compare modulo 2 pi.
      if (kind == signal_kind::attitude) error = std::remainder(error, 2.0 * 3.141592653589793);
      INFO("kind " << static_cast<int>(kind) << " final error " << error);
      // relative to the signal's size (20 units at the end): rounding only
      CHECK(std::abs(error) <= tol * slope * t);
      CHECK(static_cast<double>(f.state()(1)) == Approx(slope).epsilon(100 * tol));
    }
  }
  SECTION("uneven dt: the prediction s + (ds/dt) dt is exact on a ramp") {
    kalman_cv::parameters fast = p;  // q/r = 0.1 on an acceleration channel (no wrap)
    fast.acceleration = si_noise<boost::units::si::acceleration>(0.1, 1.0);
    kalman_cv::type<T> f(fast, signal_kind::acceleration);
    double t = 0.0;
    f.update(T(0), T(0.05));
    double error = 0.0;
    for (std::size_t i = 0; i < 3000; ++i) {
      const double dt = static_cast<double>(static_cast<T>(uneven_dt(i)));
      t += dt;
      const T s = static_cast<T>(slope * t);
      error = static_cast<double>(f.update(s, static_cast<T>(dt))) - static_cast<double>(s);
    }
    INFO("final error " << error << " at t = " << t);
    CHECK(std::abs(error) <= 10 * tol * slope * t);
  }
}

TEMPLATE_TEST_CASE("kalman_cv: the gain follows the discrete Riccati recursion",
                   "[filters][kalman_cv]", float, double) {
  using T = TestType;
  const double tol = std::is_same_v<T, float> ? 1e-4 : 1e-11;
  struct case_t {
    double q, r, time_scale, dt;
  };
  for (const case_t c : {case_t{1e-5, 1.0, 1.0, 0.05}, case_t{1e-1, 1.0, 1.0, 0.05},
                         case_t{1e-5, 1.0, 1.0, 1.0 / 14.0}, case_t{1e-5, 1.0, 0.05, 0.05},
                         case_t{2.5e-3, 4.0, 1.0, 0.25}}) {
    INFO("q " << c.q << " r " << c.r << " T " << c.time_scale << " dt " << c.dt);
    kalman_cv::parameters p;
    p.acceleration = si_noise<boost::units::si::acceleration>(c.q, c.r);
    p.derivative_time_scale = c.time_scale * units::seconds;
    kalman_cv::type<T> f(p, signal_kind::acceleration);

    // Same matrices in linear_kalman, set up by hand.
    linear_kalman<T, 2, 1> ref;
    const double t2 = c.time_scale * c.time_scale;
    ref.F() << T(1), static_cast<T>(c.dt), T(0), T(1);
    ref.H() << T(1), T(0);
    ref.Q() << static_cast<T>(c.q), T(0), T(0), static_cast<T>(c.q / t2);
    ref.R()(0, 0) = static_cast<T>(c.r);
    ref.x() << T(0.25), T(0);
    ref.P() << static_cast<T>(c.r), T(0), T(0), static_cast<T>(c.r / t2);

    cv_riccati ric(c.q, c.q / t2, c.r, c.r / t2);
    f.update(T(0.25), static_cast<T>(c.dt));
    for (std::size_t i = 0; i < 6000; ++i) {
      const double t = static_cast<double>(i + 1) * c.dt;
      const T z = static_cast<T>(0.25 + wiggle(t));
      const T y = f.update(z, static_cast<T>(c.dt));
      REQUIRE(ref.predict());
      REQUIRE(ref.update(z));
      ric.step(c.dt);
      if (i < 50 || i % 500 == 0) {
        INFO("step " << i);
        CHECK(static_cast<double>(f.gain()(0)) == Approx(ric.k0).epsilon(tol));
        CHECK(static_cast<double>(f.gain()(1)) == Approx(ric.k1).epsilon(tol));
        CHECK(y == ref.x()(0));
        CHECK(f.gain() == ref.K());
      }
    }
    // Converged: the recursion's fixed point (iterate further until it stops moving).
    cv_riccati fixed = ric;
    for (std::size_t i = 0; i < 200000; ++i) fixed.step(c.dt);
    CHECK(static_cast<double>(f.gain()(0)) == Approx(fixed.k0).epsilon(10 * tol));
    CHECK(static_cast<double>(f.gain()(1)) == Approx(fixed.k1).epsilon(10 * tol));
  }
  SECTION("paper defaults at 20 Hz: steady-state gain on s") {
    const kalman_cv::parameters p;
    kalman_cv::type<double> acc(p, signal_kind::acceleration);
    kalman_cv::type<double> att(p, signal_kind::attitude);
    acc.update(0.0, 0.05);
    att.update(0.0, 0.05);
    for (int i = 0; i < 20000; ++i) {
      acc.update(0.0, 0.05);
      att.update(0.0, 0.05);
    }
    CHECK(acc.gain()(0) == Approx(0.017900).epsilon(1e-4));
    CHECK(att.gain()(0) == Approx(0.303397).epsilon(1e-5));
  }
}

TEMPLATE_TEST_CASE("kalman_cv: unit invariance (g vs m/s^2)", "[filters][kalman_cv]", float,
                   double) {
  using T = TestType;
  const double g0 = units::standard_gravity_si;
  // Channel A: the paper's numbers taken as they are (1e-5, 1), fed the signal in g.
  kalman_cv::parameters in_g_numbers;
  in_g_numbers.acceleration = si_noise<boost::units::si::acceleration>(1e-5, 1.0);
  // Channel B: the typed defaults (1e-5 g^2, 1 g^2 converted to SI), fed the signal in m/s^2.
  const kalman_cv::parameters in_si;
  kalman_cv::type<T> a(in_g_numbers, signal_kind::acceleration);
  kalman_cv::type<T> b(in_si, signal_kind::acceleration);
  const double tol = std::is_same_v<T, float> ? 1e-5 : 1e-12;
  double t = 0.0;
  double worst = 0.0;
  for (std::size_t i = 0; i < 3000; ++i) {
    const double dt = uneven_dt(i);
    t += dt;
    const double z_g = wiggle(t) + 0.02 * std::sin(37.0 * t);
    const T ya = a.update(static_cast<T>(z_g), static_cast<T>(dt));
    const T yb = b.update(static_cast<T>(z_g * g0), static_cast<T>(dt));
    worst = std::max(worst, std::abs(static_cast<double>(yb) - g0 * static_cast<double>(ya)));
    CHECK(static_cast<double>(b.gain()(0)) ==
          Approx(static_cast<double>(a.gain()(0))).epsilon(10 * tol));
  }
  INFO("worst |y_si - g y_g| = " << worst);
  CHECK(worst <= tol * g0);
}

TEMPLATE_TEST_CASE("kalman_cv: two channels keep the ratio of proportional inputs",
                   "[filters][kalman_cv]", float, double) {
  using T = TestType;
  const kalman_cv::parameters p;
  SECTION("factor a power of two: bit-exact") {
    for (const double k : {-0.25, 2.0, 0.5}) {
      kalman_cv::type<T> y_channel(p, signal_kind::acceleration);
      kalman_cv::type<T> z_channel(p, signal_kind::acceleration);
      double t = 0.0;
      for (std::size_t i = 0; i < 2000; ++i) {
        const double dt = uneven_dt(i);
        t += dt;
        const T z1 = static_cast<T>(wiggle(t));
        const T z2 = static_cast<T>(k) * z1;
        const T y1 = y_channel.update(z1, static_cast<T>(dt));
        const T y2 = z_channel.update(z2, static_cast<T>(dt));
        if (y2 != static_cast<T>(k) * y1) FAIL("k = " << k << ", step " << i);
      }
    }
  }
  SECTION("any factor: equal to rounding") {
    const double k = 0.37;
    const double tol = std::is_same_v<T, float> ? 1e-5 : 1e-13;
    kalman_cv::type<T> y_channel(p, signal_kind::acceleration);
    kalman_cv::type<T> z_channel(p, signal_kind::acceleration);
    double t = 0.0;
    double worst = 0.0;
    for (std::size_t i = 0; i < 2000; ++i) {
      const double dt = uneven_dt(i);
      t += dt;
      const double z1 = 1.0 + wiggle(t);
      const T y1 = y_channel.update(static_cast<T>(z1), static_cast<T>(dt));
      const T y2 = z_channel.update(static_cast<T>(k * z1), static_cast<T>(dt));
      worst = std::max(worst, std::abs(static_cast<double>(y2) / static_cast<double>(y1) - k));
    }
    INFO("worst ratio error " << worst);
    CHECK(worst <= tol);
  }
}

TEMPLATE_TEST_CASE("kalman_cv: bad input never poisons the state", "[filters][kalman_cv]",
                   float, double) {
  using T = TestType;
  const kalman_cv::parameters p;
  const T nan = std::numeric_limits<T>::quiet_NaN();
  const T inf = std::numeric_limits<T>::infinity();

  kalman_cv::type<T> f(p, signal_kind::acceleration);
  CHECK(std::isnan(f.update(nan, T(0.05))));  // nothing to return yet
  CHECK_FALSE(f.initialised());
  CHECK(f.update(T(1), T(0.05)) == T(1));
  const T y1 = f.update(T(2), T(0.05));

  SECTION("non-finite measurements and invalid dt return the previous output") {
    const typename kalman_cv::type<T>::state_vector x = f.state();
    const typename kalman_cv::type<T>::state_matrix P = f.covariance();
    CHECK(f.update(nan, T(0.05)) == y1);
    CHECK(f.update(inf, T(0.05)) == y1);
    CHECK(f.update(-inf, T(0.05)) == y1);
    CHECK(f.update(T(3), T(0)) == y1);
    CHECK(f.update(T(3), T(-0.05)) == y1);
    CHECK(f.update(T(3), nan) == y1);
    CHECK(f.update(T(3), inf) == y1);
    CHECK(f.state() == x);
    CHECK(f.covariance() == P);
    CHECK(f.initialised());
  }
  SECTION("a rejected sample's dt is carried to the next one") {
    kalman_cv::type<T> g(p, signal_kind::acceleration);
    g.update(T(1), T(0.05));
    g.update(T(2), T(0.05));
    CHECK(f.update(nan, T(0.05)) == y1);
    CHECK(f.update(nan, T(0.07)) == y1);
    const T merged = T(0) + T(0.05) + T(0.07) + T(0.05);
    CHECK(f.update(T(3), T(0.05)) == g.update(T(3), merged));
    CHECK(f.state() == g.state());
    CHECK(f.covariance() == g.covariance());
  }
  SECTION("a gap so long that the prediction overflows re-initialises") {
    CHECK(f.update(T(5), std::numeric_limits<T>::max()) == T(5));
    CHECK(f.state()(1) == T(0));
    CHECK(f.covariance().allFinite());
    const T y = f.update(T(5), T(0.05));
    CHECK(y == T(5));
  }
  SECTION("reset") {
    f.reset();
    CHECK_FALSE(f.initialised());
    CHECK(f.update(T(-4), T(0.05)) == T(-4));
    CHECK(f.initialised());
  }
}

TEMPLATE_TEST_CASE("kalman_cv: attitude channels wrap at +-pi, and only there",
                   "[filters][kalman_cv]", float, double) {
  using T = TestType;
  const T pi = autocal::filters::detail::pi_v<T>;
  SECTION("roll hovering at +-180 deg stays there") {
    const kalman_cv::parameters p;
    kalman_cv::type<T> f(p, signal_kind::attitude);
    kalman_cv::parameters linear_p;
    linear_p.wrap_attitude = false;
    kalman_cv::type<T> unwrapped(linear_p, signal_kind::attitude);
    for (std::size_t i = 0; i < 400; ++i) {
      const T z = (i % 2 == 0) ? T(3.12) : T(-3.12);
      const T y = f.update(z, T(0.05));
      unwrapped.update(z, T(0.05));
      CHECK(std::abs(y) > T(3.1));
      CHECK(std::abs(y) <= pi);
    }
    double mean = 0.0;  // the naive filter averages the two values to ~0
    for (std::size_t i = 0; i < 100; ++i) {
      mean += static_cast<double>(unwrapped.update((i % 2 == 0) ? T(3.12) : T(-3.12), T(0.05)));
    }
    CHECK(std::abs(mean / 100.0) < 0.1);
  }
  SECTION("away from +-pi the attitude channel is bit-identical to the linear filter") {
    kalman_cv::parameters p;
    // Give the acceleration channel the attitude numbers (q = 0.1, r = 1 in SI).
    p.acceleration = si_noise<boost::units::si::acceleration>(p.attitude.process.value(),
                                                              p.attitude.measurement.value());
    kalman_cv::type<T> att(p, signal_kind::attitude);
    kalman_cv::type<T> lin(p, signal_kind::acceleration);
    double t = 0.0;
    for (std::size_t i = 0; i < 2000; ++i) {
      const double dt = uneven_dt(i);
      t += dt;
      const T z = static_cast<T>(2.0 * std::sin(0.2 * t));
      if (att.update(z, static_cast<T>(dt)) != lin.update(z, static_cast<T>(dt))) {
        FAIL("step " << i);
      }
    }
  }
}

// =============================================================================================
// low_pass and pass_through

TEMPLATE_TEST_CASE("low_pass: step response is 1 - exp(-t/tau) at the sample times, any dt",
                   "[filters][low_pass]", float, double) {
  using T = TestType;
  low_pass::parameters p;
  p.acceleration_time_constant = 0.8 * units::seconds;
  p.attitude_time_constant = 0.3 * units::seconds;
  const double tol = std::is_same_v<T, float> ? 2e-6 : 1e-13;
  for (const signal_kind kind : {signal_kind::acceleration, signal_kind::attitude}) {
    const double tau = kind == signal_kind::attitude ? 0.3 : 0.8;
    low_pass::type<T> f(p, kind);
    CHECK(static_cast<double>(f.time_constant()) == Approx(tau));
    CHECK(f.update(T(0), T(0.05)) == T(0));  // initialises at 0
    double t = 0.0;
    double worst = 0.0;
    for (std::size_t i = 0; i < 200; ++i) {
      const T dt = static_cast<T>(uneven_dt(i));
      t += static_cast<double>(dt);
      const double y = static_cast<double>(f.update(T(1), dt));
      worst = std::max(worst, std::abs(y - (1.0 - std::exp(-t / tau))));
    }
    INFO("worst step-response error " << worst);
    CHECK(worst <= tol);
  }
}

TEMPLATE_TEST_CASE("low_pass: robustness and edge cases", "[filters][low_pass]", float, double) {
  using T = TestType;
  const T nan = std::numeric_limits<T>::quiet_NaN();
  const low_pass::parameters defaults;
  CHECK(defaults.acceleration_time_constant.value() == 1.0);
  CHECK(defaults.attitude_time_constant.value() == 1.0);

  low_pass::type<T> f(defaults, signal_kind::acceleration);
  CHECK(std::isnan(f.update(nan, T(0.1))));
  CHECK_FALSE(f.initialised());
  CHECK(f.update(T(2), T(0.1)) == T(2));
  const T y1 = f.update(T(4), T(0.1));
  CHECK(f.update(nan, T(0.1)) == y1);
  CHECK(f.update(T(4), T(0)) == y1);
  CHECK(f.update(T(4), nan) == y1);

  low_pass::type<T> g(defaults, signal_kind::acceleration);
  g.update(T(2), T(0.1));
  g.update(T(4), T(0.1));
  const T merged = T(0) + T(0.1);
  CHECK(f.update(T(6), T(0.2)) == g.update(T(6), merged + T(0.2)));  // the NaN sample's dt carried

  SECTION("tau = 0 (or negative) passes through; tau = infinity holds") {
    low_pass::parameters p;
    p.acceleration_time_constant = 0.0 * units::seconds;
    p.attitude_time_constant = -1.0 * units::seconds;
    low_pass::type<T> a(p, signal_kind::acceleration);
    low_pass::type<T> b(p, signal_kind::attitude);
    a.update(T(1), T(0.1));
    b.update(T(1), T(0.1));
    CHECK(a.update(T(3), T(0.1)) == T(3));
    CHECK(b.update(T(-2), T(0.1)) == T(-2));
    p.acceleration_time_constant = std::numeric_limits<double>::infinity() * units::seconds;
    low_pass::type<T> c(p, signal_kind::acceleration);
    c.update(T(1), T(0.1));
    CHECK(c.update(T(3), T(0.1)) == T(1));
  }
  SECTION("attitude wraps the short way round") {
    low_pass::type<T> r(defaults, signal_kind::attitude);
    r.update(T(3.1), T(0.05));
    for (int i = 0; i < 100; ++i) r.update(T(-3.1), T(0.05));
    CHECK(std::abs(r.update(T(-3.1), T(0.05))) > T(3.09));
  }
  SECTION("reset") {
    f.reset();
    CHECK_FALSE(f.initialised());
    CHECK(f.update(T(-7), T(0.1)) == T(-7));
  }
}

TEMPLATE_TEST_CASE("pass_through: identity", "[filters][pass_through]", float, double) {
  using T = TestType;
  pass_through::type<T> f(pass_through::parameters{}, signal_kind::attitude);
  CHECK_FALSE(f.initialised());
  for (std::size_t i = 0; i < 100; ++i) {
    const T z = static_cast<T>(wiggle(0.1 * static_cast<double>(i)) * 10.0);
    CHECK(f.update(z, static_cast<T>(uneven_dt(i))) == z);
  }
  CHECK(f.initialised());
  const T last = f.update(T(5), T(0.1));
  CHECK(f.update(std::numeric_limits<T>::quiet_NaN(), T(0.1)) == last);
  f.reset();
  CHECK_FALSE(f.initialised());
}

// =============================================================================================
// The trait

namespace {
struct lacks_update {
  using category = autocal::filter_tag;
  struct parameters {};
  template <class T>
  class type {
   public:
    type(const parameters&, signal_kind) {}
    void reset() {}
    [[nodiscard]] bool initialised() const { return false; }
  };
};
struct update_returns_void {
  using category = autocal::filter_tag;
  struct parameters {};
  template <class T>
  class type {
   public:
    type(const parameters&, signal_kind) {}
    void update(T, T) {}
    void reset() {}
    [[nodiscard]] bool initialised() const { return false; }
  };
};
struct lacks_reset {
  using category = autocal::filter_tag;
  struct parameters {};
  template <class T>
  class type {
   public:
    type(const parameters&, signal_kind) {}
    T update(T z, T) { return z; }
    [[nodiscard]] bool initialised() const { return true; }
  };
};
struct wrong_constructor {
  using category = autocal::filter_tag;
  struct parameters {};
  template <class T>
  class type {
   public:
    explicit type(const parameters&) {}
    T update(T z, T) { return z; }
    void reset() {}
    [[nodiscard]] bool initialised() const { return true; }
  };
};
struct wrong_category {
  using category = autocal::gate_tag;
  struct parameters {};
  template <class T>
  using type = pass_through::type<T>;
};
struct not_a_policy {};
}  // namespace

TEST_CASE("filter policy trait", "[filters][policy]") {
  STATIC_REQUIRE(autocal::is_filter_policy_v<kalman_cv>);
  STATIC_REQUIRE(autocal::is_filter_policy_v<low_pass>);
  STATIC_REQUIRE(autocal::is_filter_policy_v<pass_through>);

  STATIC_REQUIRE_FALSE(autocal::is_filter_policy_v<lacks_update>);
  STATIC_REQUIRE(autocal::filter_policy_check<lacks_update>::shape);
  STATIC_REQUIRE(autocal::filter_policy_check<lacks_update>::constructible);
  STATIC_REQUIRE_FALSE(autocal::filter_policy_check<lacks_update>::update);

  STATIC_REQUIRE_FALSE(autocal::is_filter_policy_v<update_returns_void>);
  STATIC_REQUIRE_FALSE(autocal::is_filter_policy_v<lacks_reset>);
  STATIC_REQUIRE_FALSE(autocal::filter_policy_check<lacks_reset>::reset);
  STATIC_REQUIRE_FALSE(autocal::is_filter_policy_v<wrong_constructor>);
  STATIC_REQUIRE_FALSE(autocal::filter_policy_check<wrong_constructor>::constructible);
  STATIC_REQUIRE_FALSE(autocal::is_filter_policy_v<wrong_category>);
  STATIC_REQUIRE_FALSE(autocal::is_filter_policy_v<not_a_policy>);
  STATIC_REQUIRE_FALSE(autocal::is_filter_policy_v<int>);

  // The policies are plain values: no heap, copyable checkpoints.
  STATIC_REQUIRE(std::is_copy_constructible_v<kalman_cv::type<float>>);
  STATIC_REQUIRE(std::is_copy_constructible_v<low_pass::type<double>>);
  STATIC_REQUIRE(std::is_copy_constructible_v<linear_kalman<double, 6, 2>>);
}

TEMPLATE_TEST_CASE("filters allocate nothing per sample", "[filters][policy]", float, double) {
  using T = TestType;
  const kalman_cv::parameters kp;
  const low_pass::parameters lp;
  kalman_cv::type<T> k(kp, signal_kind::acceleration);
  kalman_cv::type<T> a(kp, signal_kind::attitude);
  low_pass::type<T> l(lp, signal_kind::attitude);
  pass_through::type<T> p(pass_through::parameters{}, signal_kind::acceleration);
  linear_kalman<T, 6, 2> big;
  const std::size_t before = allocation_count;
  T sum = T(0);
  for (std::size_t i = 0; i < 1000; ++i) {
    const T dt = static_cast<T>(uneven_dt(i));
    const T z = static_cast<T>(wiggle(0.05 * static_cast<double>(i)));
    sum += k.update(z, dt) + a.update(z, dt) + l.update(z, dt) + p.update(z, dt);
    big.predict();
    big.update(typename linear_kalman<T, 6, 2>::measurement_vector(z, -z));
  }
  k.reset();
  const std::size_t after = allocation_count;
  CHECK(std::isfinite(sum));
  CHECK(after == before);
}
