// The mixture box (Section III-D of the paper): weighted 1-D EM against published Old Faithful
// fits, the binned circular policy, wrap-around at +-180 deg, noiseless clusters, M = 1..8, and
// the component-selection rules.
#include "catch.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "autocal/mixtures/circular_mixture.hpp"
#include "autocal/mixtures/gaussian_mixture_em.hpp"
#include "autocal/mixtures/selection.hpp"
#include "autocal/units.hpp"

using namespace autocal;
using namespace autocal::mixtures;

namespace {

// ---------------------------------------------------------------------------------------------
// Test data (tests/data/gmm, see SOURCES.md there).

std::string read_text(const std::string& name) {
  const std::string path = std::string(AUTOCAL_TEST_DATA_DIR) + "/gmm/" + name;
  std::ifstream in(path);
  REQUIRE(in.good());
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// The `waiting` column of faithful.csv (header rownames,eruptions,waiting; 272 rows).
std::vector<double> faithful_waiting() {
  std::istringstream in(read_text("faithful.csv"));
  std::string line;
  std::getline(in, line);
  REQUIRE(line == "rownames,eruptions,waiting");
  std::vector<double> waiting;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    const std::size_t last = line.rfind(',');
    REQUIRE(last != std::string::npos);
    waiting.push_back(std::stod(line.substr(last + 1)));
  }
  REQUIRE(waiting.size() == 272);
  return waiting;
}

/// The first `count` numbers after the first `"key"` that follows `"section"` in the cross-check
/// JSON (the top-level fields of a section come before its nested "sklearn" copy).
std::vector<double> json_numbers(const std::string& json, const std::string& section,
                                 const std::string& key, std::size_t count) {
  const std::size_t s = json.find("\"" + section + "\"");
  REQUIRE(s != std::string::npos);
  std::size_t p = json.find("\"" + key + "\"", s);
  REQUIRE(p != std::string::npos);
  p = json.find(':', p) + 1;
  std::vector<double> out;
  while (out.size() < count && p < json.size()) {
    const char c = json[p];
    if (c == '-' || (c >= '0' && c <= '9')) {
      std::size_t used = 0;
      out.push_back(std::stod(json.substr(p), &used));
      p += used;
    } else {
      ++p;
    }
  }
  REQUIRE(out.size() == count);
  return out;
}

/// Reference fit of the waiting times from the cross-check JSON (converged MLE, ascending means).
struct reference_fit {
  std::vector<double> weights, means, variances;
  double loglik = 0, bic = 0;
};
reference_fit converged_reference(const std::string& section, std::size_t variances) {
  const std::string json = read_text("faithful_gmm_converged_crosscheck.json");
  reference_fit r;
  r.weights = json_numbers(json, section, "weights", 2);
  r.means = json_numbers(json, section, "means", 2);
  r.variances = json_numbers(json, section, "covariances", variances);
  r.loglik = json_numbers(json, section, "loglik", 1)[0];
  r.bic = json_numbers(json, section, "BIC_mclust_convention", 1)[0];
  return r;
}

// ---------------------------------------------------------------------------------------------
// Helpers.

/// Component order by ascending mean.
template <class T, int M>
std::array<int, M> by_mean(const mixture_fit<T, M>& f) {
  std::array<int, M> order{};
  for (int k = 0; k < M; ++k) order[static_cast<std::size_t>(k)] = k;
  std::sort(order.begin(), order.end(), [&f](int a, int b) { return f.means(a) < f.means(b); });
  return order;
}

bool rel_close(double value, double expected, double rel) {
  return std::abs(value - expected) <= rel * std::abs(expected);
}

template <class T>
T rad(double deg) {
  return static_cast<T>(units::degrees(deg).value());
}
double deg_of(double rad) { return units::in_degrees(units::radians_of(rad)); }

/// Signed angular difference a - b wrapped to [-180, 180) degrees.
double angle_diff_deg(double a_deg, double b_deg) {
  return deg_of(wrap_pi(units::degrees(a_deg - b_deg).value()));
}

/// A deterministic normal generator, the same on every standard library: mt19937_64 (fully
/// specified by the standard) and Box-Muller on 53-bit uniforms.
class normal_source {
 public:
  explicit normal_source(std::uint64_t seed) : engine_(seed) {}
  double operator()(double mean, double sigma) {
    if (have_spare_) {
      have_spare_ = false;
      return mean + sigma * spare_;
    }
    const double u1 = (static_cast<double>(engine_() >> 11) + 1.0) * 0x1.0p-53;  // (0, 1]
    const double u2 = static_cast<double>(engine_() >> 11) * 0x1.0p-53;          // [0, 1)
    const double r = std::sqrt(-2.0 * std::log(u1));
    const double a = 2.0 * 3.14159265358979323846 * u2;
    spare_ = r * std::sin(a);
    have_spare_ = true;
    return mean + sigma * r * std::cos(a);
  }

 private:
  std::mt19937_64 engine_;
  double spare_ = 0;
  bool have_spare_ = false;
};

/// Index of the component whose (wrapped) mean is nearest to `deg`.
template <class T, int M>
int nearest_component_deg(const mixture_fit<T, M>& f, double deg) {
  int best = 0;
  for (int k = 1; k < M; ++k) {
    if (std::abs(angle_diff_deg(deg_of(double(f.means(k))), deg)) <
        std::abs(angle_diff_deg(deg_of(double(f.means(best))), deg)))
      best = k;
  }
  return best;
}

}  // namespace

// =============================================================================================
// The policy interface and the traits the calibrator asserts on.

namespace {
struct not_a_mixture {
  using category = mixture_tag;
  struct parameters {};
  template <class T>
  struct type {
    explicit type(const parameters&) {}
    void add(T) {}
  };
};
struct wrong_category {
  using category = selection_tag;
  static constexpr int order = 2;
  struct parameters {};
  template <class T>
  using type = typename gaussian_mixture<2>::template type<T>;
};
struct selection_without_call {
  using category = selection_tag;
  struct parameters {};
  template <class T>
  struct type {
    explicit type(const parameters&) {}
  };
};
}  // namespace

static_assert(is_mixture_policy_v<gaussian_mixture<1>>);
static_assert(is_mixture_policy_v<gaussian_mixture<2>>);
static_assert(is_mixture_policy_v<gaussian_mixture<8, variance_model::equal, 360>>);
static_assert(!is_mixture_policy_v<not_a_mixture>);
static_assert(!is_mixture_policy_v<wrong_category>);
static_assert(!is_mixture_policy_v<int>);
static_assert(is_selection_policy_v<max_peak_density>);
static_assert(is_selection_policy_v<max_weight>);
static_assert(is_selection_policy_v<min_variance>);
static_assert(!is_selection_policy_v<selection_without_call>);
static_assert(!is_selection_policy_v<gaussian_mixture<2>>);
static_assert(gaussian_mixture<3>::order == 3);
static_assert(free_parameters(2, variance_model::unequal) == 5);
static_assert(free_parameters(2, variance_model::equal) == 4);

// =============================================================================================
// EM against published Old Faithful fits.

TEMPLATE_TEST_CASE("EM on Old Faithful waiting, K=2, unequal variances (mclust V)", "[mixture]",
                   float, double) {
  using T = TestType;
  const std::vector<double> waiting = faithful_waiting();
  const std::vector<T> x(waiting.begin(), waiting.end());
  em_options<T> o;
  o.model = variance_model::unequal;
  const mixture_fit<T, 2> f = fit_gaussian_mixture<2>(x, o);
  const std::array<int, 2> k = by_mean(f);
  const reference_fit ref = converged_reference("waiting_1d_V_unequal_var", 2);
  INFO("iterations " << f.iterations << ", loglik " << double(f.log_likelihood));
  INFO("weights " << double(f.weights(k[0])) << " " << double(f.weights(k[1])));
  INFO("means " << double(f.means(k[0])) << " " << double(f.means(k[1])));
  INFO("variances " << double(f.variances(k[0])) << " " << double(f.variances(k[1])));

  CHECK(f.converged);
  CHECK(f.total_weight == T(272));
  CHECK(f.skipped == 0);
  // Tolerances: the data file's own suggestion (loglik 1e-3 absolute, parameters ~1e-3
  // relative), for float too: the E-step evaluates the log-likelihood in double, so float stops
  // where double does (28 iterations here) and its parameters differ from double's by ~2e-6;
  // the float loglik itself is rounded to ulp(1034) = 1.2e-4.
  CHECK(std::abs(double(f.log_likelihood) - ref.loglik) <= 1e-3);
  for (int i = 0; i < 2; ++i) {
    CHECK(rel_close(double(f.weights(k[i])), ref.weights[i], 1e-3));
    CHECK(rel_close(double(f.means(k[i])), ref.means[i], 1e-3));
    CHECK(rel_close(double(f.variances(k[i])), ref.variances[i], 1e-3));
  }
  // Beyond the file's tolerance: both runs are converged MLEs, so they agree more closely. With
  // the default tolerance (1e-10 W) the EM stops while the variances still move by ~1e-5 per step
  // on this flat likelihood: 1e-4 relative (observed 3e-5 on the variances, 2e-6 on the means).
  for (int i = 0; i < 2; ++i) {
    CHECK(rel_close(double(f.means(k[i])), ref.means[i], 1e-4));
    CHECK(rel_close(double(f.variances(k[i])), ref.variances[i], 1e-4));
    CHECK(rel_close(double(f.weights(k[i])), ref.weights[i], 1e-4));
  }
  // mixtools normalmixEM(faithful$waiting), published: lambda 0.360887 0.639113,
  // mu 54.614893 80.091093, sigma 5.871245 5.867716, loglik -1034.002.
  CHECK(rel_close(double(f.weights(k[0])), 0.360887, 1e-3));
  CHECK(rel_close(double(f.means(k[0])), 54.614893, 1e-3));
  CHECK(rel_close(double(f.means(k[1])), 80.091093, 1e-3));
  CHECK(rel_close(double(f.sigma(k[0])), 5.871245, 1e-3));
  CHECK(rel_close(double(f.sigma(k[1])), 5.867716, 1e-3));
  CHECK(std::abs(double(f.log_likelihood) - -1034.002) <= 1e-3);
  // BIC in mclust's convention, df = 5.
  CHECK(std::abs(double(bic(f)) - ref.bic) <= 2e-3);
}

TEMPLATE_TEST_CASE("EM on Old Faithful waiting, K=2, equal variance (mclust E)", "[mixture]",
                   float, double) {
  using T = TestType;
  const std::vector<double> waiting = faithful_waiting();
  const std::vector<T> x(waiting.begin(), waiting.end());
  em_options<T> o;
  o.model = variance_model::equal;
  const mixture_fit<T, 2> f = fit_gaussian_mixture<2>(x.data(), x.size(), o);
  const std::array<int, 2> k = by_mean(f);
  const reference_fit ref = converged_reference("waiting_1d_E_equal_var", 1);
  INFO("iterations " << f.iterations << ", loglik " << double(f.log_likelihood));
  INFO("means " << double(f.means(k[0])) << " " << double(f.means(k[1])) << ", variance "
                << double(f.variances(0)));

  CHECK(f.converged);
  CHECK(f.model == variance_model::equal);
  CHECK(f.variances(0) == f.variances(1));
  // Same tolerances as above (the data file's suggestion).
  CHECK(std::abs(double(f.log_likelihood) - ref.loglik) <= 1e-3);
  for (int i = 0; i < 2; ++i) {
    CHECK(rel_close(double(f.weights(k[i])), ref.weights[i], 1e-3));
    CHECK(rel_close(double(f.means(k[i])), ref.means[i], 1e-3));
  }
  CHECK(rel_close(double(f.variances(0)), ref.variances[0], 1e-3));
  // Beyond the file's tolerance, as above (observed 2e-6 on the variance).
  for (int i = 0; i < 2; ++i) {
    CHECK(rel_close(double(f.means(k[i])), ref.means[i], 1e-4));
    CHECK(rel_close(double(f.weights(k[i])), ref.weights[i], 1e-4));
  }
  CHECK(rel_close(double(f.variances(0)), ref.variances[0], 1e-4));
  // mixtools JSS paper p.7: lambda 0.3608498, mu 54.61364 80.09031, sigma 5.869089,
  // loglik -1034.002; mclust E: variance 34.44093, BIC -2090.427 (df 4).
  CHECK(rel_close(double(f.weights(k[0])), 0.3608498, 1e-3));
  CHECK(rel_close(double(f.means(k[0])), 54.61364, 1e-3));
  CHECK(rel_close(double(f.means(k[1])), 80.09031, 1e-3));
  CHECK(rel_close(double(f.sigma(0)), 5.869089, 1e-3));
  CHECK(rel_close(double(f.variances(0)), 34.44093, 1e-3));
  // BIC = 2 L - 4 log 272: its error is twice the loglik's (2e-3); the published value is
  // rounded to 1e-3.
  CHECK(std::abs(double(bic(f)) - ref.bic) <= 2e-3);
  CHECK(std::abs(double(bic(f)) - -2090.427) <= 2e-3);
}

// =============================================================================================
// EM mechanics: sufficient statistics, monotonicity, warm start, bad input.

TEMPLATE_TEST_CASE("EM: a histogram of repeated values gives the raw fit", "[mixture]", float,
                   double) {
  using T = TestType;
  // Faithful waiting values are whole minutes: 51 distinct values with counts.
  const std::vector<double> waiting = faithful_waiting();
  std::vector<weighted_point<T>> bins;
  for (double w : waiting) {
    auto it = std::find_if(bins.begin(), bins.end(),
                           [w](const weighted_point<T>& p) { return p.value == T(w); });
    if (it == bins.end()) {
      bins.push_back({T(w), T(1), T(0)});
    } else {
      it->weight += T(1);
    }
  }
  const std::vector<T> x(waiting.begin(), waiting.end());
  em_options<T> o;
  const mixture_fit<T, 2> raw = fit_gaussian_mixture<2>(x, o);
  const mixture_fit<T, 2> binned = fit_gaussian_mixture<2>(bins, o);
  CHECK(binned.total_weight == T(272));
  // The same weighted distribution gives the same quantile start and the same EM map, so the
  // two runs differ by the order of summation only: a few epsilon of T per step, amplified by
  // the slow EM contraction on this flat likelihood (~0.65 per step, so x3) and carried over
  // ~28 steps: 1e-9 relative in double and 2e-5 in float (observed 1e-15 and 2e-6).
  const double tol = std::is_same_v<T, float> ? 2e-5 : 1e-9;
  const std::array<int, 2> a = by_mean(raw), b = by_mean(binned);
  for (int i = 0; i < 2; ++i) {
    CHECK(rel_close(double(binned.means(b[i])), double(raw.means(a[i])), tol));
    CHECK(rel_close(double(binned.variances(b[i])), double(raw.variances(a[i])), tol));
    CHECK(rel_close(double(binned.weights(b[i])), double(raw.weights(a[i])), tol));
  }
  CHECK(std::abs(double(binned.log_likelihood - raw.log_likelihood)) <= 1e-3);
}

TEMPLATE_TEST_CASE("EM: within-variance makes a bin's M-step its values' M-step", "[mixture]",
                   float, double) {
  using T = TestType;
  // Values 1, 2, 3 (mean 2, population variance 2/3) and 10, 12 (mean 11, variance 1).
  const std::array<T, 5> raw{T(1), T(2), T(3), T(10), T(12)};
  const std::array<weighted_point<T>, 2> bins{
      weighted_point<T>{T(2), T(3), T(2) / T(3)}, weighted_point<T>{T(11), T(2), T(1)}};
  em_options<T> o;
  // M = 1: one E-step and one M-step are the closed form, for raw and binned data alike:
  // mean = 28/5 = 5.6, variance = sum (x - 5.6)^2 / 5 = 101.2 / 5 = 20.24.
  const mixture_fit<T, 1> fr = fit_gaussian_mixture<1>(raw, o);
  const mixture_fit<T, 1> fb = fit_gaussian_mixture<1>(bins, o);
  CHECK(fr.means(0) == Approx(5.6).epsilon(1e-6));
  CHECK(fr.variances(0) == Approx(20.24).epsilon(1e-6));
  CHECK(fb.means(0) == Approx(5.6).epsilon(1e-6));
  CHECK(fb.variances(0) == Approx(20.24).epsilon(1e-6));
  CHECK(fb.weights(0) == T(1));
  // The log-likelihood of a pure bin is that of its values: c [log N(xbar) - v / (2 s)].
  CHECK(double(fb.log_likelihood) == Approx(double(fr.log_likelihood)).epsilon(1e-6));
  // M = 2, well-separated groups: both bins are pure, so the fit is the raw one.
  const mixture_fit<T, 2> gr = fit_gaussian_mixture<2>(raw, o);
  const mixture_fit<T, 2> gb = fit_gaussian_mixture<2>(bins, o);
  const std::array<int, 2> a = by_mean(gr), b = by_mean(gb);
  CHECK(gb.means(b[0]) == Approx(2).epsilon(1e-6));
  CHECK(gb.means(b[1]) == Approx(11).epsilon(1e-6));
  CHECK(gb.variances(b[0]) == Approx(2.0 / 3.0).epsilon(1e-5));
  CHECK(gb.variances(b[1]) == Approx(1).epsilon(1e-5));
  for (int i = 0; i < 2; ++i) {
    CHECK(gb.means(b[i]) == Approx(gr.means(a[i])).epsilon(1e-6));
    CHECK(gb.variances(b[i]) == Approx(gr.variances(a[i])).epsilon(1e-5));
    CHECK(gb.weights(b[i]) == Approx(gr.weights(a[i])).epsilon(1e-6));
  }
  CHECK(double(gb.log_likelihood) == Approx(double(gr.log_likelihood)).epsilon(1e-6));
}

TEST_CASE("EM: the log-likelihood never decreases and warm start continues the run",
          "[mixture]") {
  using T = double;
  const std::vector<double> x = faithful_waiting();
  em_options<T> o;
  double previous = -std::numeric_limits<double>::infinity();
  for (int it = 0; it <= 40; ++it) {
    o.max_iterations = it;
    const mixture_fit<T, 2> f = fit_gaussian_mixture<2>(x, o);
    CHECK((f.iterations == it || (f.converged && f.iterations < it)));
    CHECK(f.log_likelihood >= previous - 1e-9);
    previous = f.log_likelihood;
  }
  // Ten iterations, then a warm start for the rest, is the same run as one call.
  o.max_iterations = 10;
  const mixture_fit<T, 2> first = fit_gaussian_mixture<2>(x, o);
  o.max_iterations = 300;
  const mixture_fit<T, 2> rest = fit_gaussian_mixture<2>(x, o, first);
  const mixture_fit<T, 2> whole = fit_gaussian_mixture<2>(x, o);
  CHECK(rest.converged);
  CHECK(rest.iterations + 10 == whole.iterations);
  for (int k = 0; k < 2; ++k) {
    CHECK(rest.means(k) == Approx(whole.means(k)).epsilon(1e-12));
    CHECK(rest.variances(k) == Approx(whole.variances(k)).epsilon(1e-12));
  }
  // The quantile start alone: classes split at the weighted median, ascending means.
  const std::vector<weighted_point<T>> pts = [&x] {
    std::vector<weighted_point<T>> p;
    for (double v : x) p.push_back({v, 1, 0});
    return p;
  }();
  const mixture_fit<T, 2> start = initial_fit<2>(pts.data(), pts.size(), o);
  CHECK(start.means(0) < start.means(1));
  CHECK(start.weights.sum() == Approx(1.0));
  CHECK(start.iterations == 0);
}

TEMPLATE_TEST_CASE("EM: non-finite and non-positive points are skipped, not fatal", "[mixture]",
                   float, double) {
  using T = TestType;
  const T nan = std::numeric_limits<T>::quiet_NaN();
  const T inf = std::numeric_limits<T>::infinity();
  std::vector<weighted_point<T>> pts{{T(1), T(1), T(0)},   {T(1.5), T(1), T(0)},
                                     {nan, T(1), T(0)},    {T(2), nan, T(0)},
                                     {T(10), T(1), T(0)},  {T(10.5), T(1), T(0)},
                                     {inf, T(1), T(0)},    {T(3), T(-1), T(0)},
                                     {T(3), T(0), T(0)},   {T(11), T(1), inf}};
  em_options<T> o;
  const mixture_fit<T, 2> f = fit_gaussian_mixture<2>(pts, o);
  CHECK(f.skipped == 6);
  CHECK(f.total_weight == T(4));
  const std::array<int, 2> k = by_mean(f);
  CHECK(f.means(k[0]) == Approx(1.25).epsilon(1e-5));
  CHECK(f.means(k[1]) == Approx(10.25).epsilon(1e-5));
  CHECK(std::isfinite(f.log_likelihood));
  // Nothing usable: an empty fit, no crash.
  const std::vector<weighted_point<T>> bad{{nan, T(1), T(0)}};
  const mixture_fit<T, 3> e = fit_gaussian_mixture<3>(bad, o);
  CHECK(e.total_weight == T(0));
  CHECK_FALSE(e.converged);
  CHECK(e.skipped == 1);
  const mixture_fit<T, 3> none = fit_gaussian_mixture<3>(static_cast<const T*>(nullptr), 0, o);
  CHECK(none.total_weight == T(0));
}

TEMPLATE_TEST_CASE("EM: a tie group at a quantile does not merge the start", "[mixture]", float,
                   double) {
  using T = TestType;
  // 70 % of the weight is one repeated value; the median falls inside that tie group. The start
  // must still give each cluster its own component, whether the tie group is the lower or the
  // upper cluster.
  for (const double sign : {1.0, -1.0}) {
    std::vector<T> x;
    for (int i = 0; i < 70; ++i) x.push_back(T(sign * 5.0));
    for (int i = 0; i < 30; ++i) x.push_back(T(sign * (-5.0 + 0.1 * (i - 15))));
    em_options<T> o;
    o.variance_floor = T(1e-3);
    std::vector<weighted_point<T>> pts;
    for (T v : x) pts.push_back({v, T(1), T(0)});
    const mixture_fit<T, 2> start = initial_fit<2>(pts.data(), pts.size(), o);
    CHECK(start.weights.minCoeff() > T(0.2));
    const mixture_fit<T, 2> f = fit_gaussian_mixture<2>(x, o);
    const std::array<int, 2> k = by_mean(f);
    const int tie = sign > 0 ? k[1] : k[0];
    CHECK(double(f.weights(tie)) == Approx(0.7).epsilon(1e-6));
    CHECK(double(f.means(tie)) == Approx(sign * 5.0).epsilon(1e-6));
    CHECK(double(f.sigma(tie)) == Approx(1e-3).epsilon(1e-3));  // at the floor
    CHECK(f.converged);
  }
  // More components than distinct values: the surplus ones get weight 0, nothing breaks.
  const std::array<T, 4> two_values{T(1), T(1), T(3), T(3)};
  const mixture_fit<T, 4> f = fit_gaussian_mixture<4>(two_values, em_options<T>{});
  CHECK(std::isfinite(f.log_likelihood));
  CHECK(double(f.weights.sum()) == Approx(1.0));
  CHECK(bind_t<max_peak_density, T>{{}}(f) >= 0);
}

// =============================================================================================
// The binned circular policy.

TEMPLATE_TEST_CASE("circular policy: Old Faithful waiting as angles reproduces the raw fit",
                   "[mixture][circular]", float, double) {
  using T = TestType;
  const std::vector<double> waiting = faithful_waiting();
  const reference_fit ref = converged_reference("waiting_1d_V_unequal_var", 2);

  SECTION("1 minute = 1 degree: every 0.5-degree bin holds copies of one value") {
    // Pure bins: the histogram's sufficient statistics are exact, so the binned EM is the raw
    // EM up to rounding of the degree-radian conversion and summation order. Expected bound:
    // that of the raw-vs-histogram test above (1e-9 double, 2e-5 float relative; observed
    // 1e-13 and 7e-7); the line origin moves the data by a constant, to which EM is equivariant
    // (the tolerance is relative to the total weight, so the unit change does not move the stop).
    bind_t<gaussian_mixture<2>, T> mix{{}};
    for (double w : waiting) mix.add(rad<T>(w));
    CHECK(mix.count() == 272.0);
    const circular_fit<T, 2>& f = mix.fit();
    const std::array<int, 2> k = by_mean(f);
    const double tol = std::is_same_v<T, float> ? 2e-5 : 1e-9;
    CHECK(f.converged);
    for (int i = 0; i < 2; ++i) {
      const double mean_min = deg_of(double(f.means(k[i])));
      const double var_min2 = deg_of(deg_of(double(f.variances(k[i]))));
      CHECK(rel_close(mean_min, ref.means[i], 1e-3));
      CHECK(rel_close(var_min2, ref.variances[i], 1e-3));
      CHECK(rel_close(double(f.weights(k[i])), ref.weights[i], 1e-3));
    }
    // Against the raw EM in the same scalar, in degrees.
    std::vector<T> x;
    for (double w : waiting) x.push_back(T(w));
    em_options<T> o;
    o.variance_floor = T(0.01);  // the policy's floor, in degrees
    const mixture_fit<T, 2> raw = fit_gaussian_mixture<2>(x, o);
    const std::array<int, 2> r = by_mean(raw);
    for (int i = 0; i < 2; ++i) {
      CHECK(rel_close(deg_of(double(f.means(k[i]))), double(raw.means(r[i])), tol));
      CHECK(rel_close(deg_of(deg_of(double(f.variances(k[i])))), double(raw.variances(r[i])),
                      tol));
      CHECK(rel_close(double(f.weights(k[i])), double(raw.weights(r[i])), tol));
    }
    // The log-likelihood of the angles is that of the minutes minus n log(pi / 180) (the
    // density's change of unit).
    const double shift = 272.0 * std::log(3.14159265358979323846 / 180.0);
    CHECK(std::abs(double(f.log_likelihood) - (double(raw.log_likelihood) - shift)) <= 1e-3);
    // The cut lies in the empty part of the circle, outside the data's 43..96 degrees.
    const double cut = deg_of(double(f.cut));
    CHECK((cut > 96.0 || cut < 43.0));
  }

  SECTION("1 minute = 0.25 degree: each bin holds two neighbouring minutes") {
    // Bins 0.5 deg = 2 minutes wide, sigma ~ 5.87 minutes: h / sigma = 0.34. Each bin keeps the
    // exact mean and spread of its values, so the only approximation is that a bin's values
    // share one responsibility. Only bins where both components overlap are affected; the
    // log-odds between the components change by at most |mu1 - mu2| h / s ~ 1.5 across a bin
    // there, which moves responsibilities by up to 0.25 * 1.5 / 2 ~ 0.2 per value (within a
    // bin the errors have opposite signs and cancel to first order). Expected bound: a
    // second-order effect, (h / sigma)^2 / 12 ~ 1e-2 relative on weights and variances, and
    // 1e-2 sigma = 0.06 minutes on the means. Observed: 3e-3 (variance), 5e-4 (weight),
    // 0.008 minutes (mean).
    bind_t<gaussian_mixture<2>, T> mix{{}};
    for (double w : waiting) mix.add(rad<T>(0.25 * w));
    const circular_fit<T, 2>& f = mix.fit();
    const std::array<int, 2> k = by_mean(f);
    for (int i = 0; i < 2; ++i) {
      const double mean_min = deg_of(double(f.means(k[i]))) / 0.25;
      const double var_min2 = deg_of(deg_of(double(f.variances(k[i])))) / 0.0625;
      INFO("component " << i << ": mean " << mean_min << " min, variance " << var_min2
                        << ", weight " << double(f.weights(k[i])));
      CHECK(std::abs(mean_min - ref.means[i]) <= 0.06);
      CHECK(rel_close(var_min2, ref.variances[i], 1e-2));
      CHECK(rel_close(double(f.weights(k[i])), ref.weights[i], 1e-2));
    }
  }
}

TEMPLATE_TEST_CASE("circular policy: a cluster straddling +-180 deg is one component",
                   "[mixture][circular]", float, double) {
  using T = TestType;
  normal_source normal(20130623);
  bind_t<gaussian_mixture<2>, T> two{{}};
  bind_t<gaussian_mixture<1>, T> one{{}};
  // 600 values at 179 deg +- 2 deg (about a third of them beyond +180, i.e. near -180), and
  // 400 at 60 deg +- 3 deg.
  double sum_sin = 0, sum_cos = 0;
  for (int i = 0; i < 600; ++i) {
    const double a = normal(179.0, 2.0);
    two.add(rad<T>(a));
    one.add(rad<T>(a));
    sum_sin += std::sin(units::degrees(a).value());
    sum_cos += std::cos(units::degrees(a).value());
  }
  for (int i = 0; i < 400; ++i) two.add(rad<T>(normal(60.0, 3.0)));
  const double circular_mean = deg_of(std::atan2(sum_sin, sum_cos));

  const circular_fit<T, 2>& f = two.fit();
  const int c = nearest_component_deg(f, 179.0);
  const int o = 1 - c;
  INFO("means " << deg_of(double(f.means(0))) << " " << deg_of(double(f.means(1))) << " deg");
  // Sample mean of 600 values with sigma 2 deg: standard error 0.08 deg; bound 0.4 deg (5 SE).
  CHECK(std::abs(angle_diff_deg(deg_of(double(f.means(c))), 179.0)) < 0.4);
  // The component is the whole cluster, not half of it: weight 0.6, sigma 2 deg (SE 0.06).
  CHECK(double(f.weights(c)) == Approx(0.6).margin(1e-3));
  CHECK(deg_of(double(f.sigma(c))) == Approx(2.0).margin(0.3));
  CHECK(std::abs(angle_diff_deg(deg_of(double(f.means(o))), 60.0)) < 0.6);
  // The fitted mean is the cluster's circular mean (the EM mean of the unwrapped values).
  CHECK(std::abs(angle_diff_deg(deg_of(double(f.means(c))), circular_mean)) < 1e-3);
  // Means are wrapped to [-pi, pi).
  for (int k = 0; k < 2; ++k) {
    CHECK(f.means(k) >= -pi_v<T>);
    CHECK(f.means(k) < pi_v<T>);
  }

  // Control: the same values fitted on [-180, 180) without the cut split the cluster (here a
  // narrow piece at -179 deg and a broad component over the rest).
  {
    normal_source replay(20130623);
    std::vector<T> naive;
    int beyond = 0;
    for (int i = 0; i < 600; ++i) {
      const double a = replay(179.0, 2.0);
      beyond += a >= 180.0 ? 1 : 0;
      naive.push_back(wrap_pi(rad<T>(a)));
    }
    for (int i = 0; i < 400; ++i) naive.push_back(rad<T>(replay(60.0, 3.0)));
    CHECK(beyond > 100);  // the cluster really straddles
    const mixture_fit<T, 2> split = fit_gaussian_mixture<2>(naive, em_options<T>{});
    const int s = nearest_component_deg(split, 179.0);
    CHECK(double(split.weights(s)) < 0.5);
  }

  // M = 1 on the straddling cluster alone: one Gaussian at ~179 deg with sigma ~2 deg (a fit on
  // [-180, 180) would put it near 0 with a sigma of ~170 deg).
  const circular_fit<T, 1>& g = one.fit();
  CHECK(std::abs(angle_diff_deg(deg_of(double(g.means(0))), circular_mean)) < 1e-3);
  CHECK(deg_of(double(g.sigma(0))) == Approx(2.0).margin(0.3));
}

TEMPLATE_TEST_CASE("circular policy: two clusters 180 deg apart are both found",
                   "[mixture][circular]", float, double) {
  using T = TestType;
  normal_source normal(44);
  bind_t<gaussian_mixture<2>, T> mix{{}};
  // Accelerating (psi = 10 deg) and braking (psi + 180 = -170 deg) events.
  for (int i = 0; i < 700; ++i) mix.add(rad<T>(normal(10.0, 1.5)));
  for (int i = 0; i < 300; ++i) mix.add(rad<T>(normal(-170.0, 2.5)));
  const circular_fit<T, 2>& f = mix.fit();
  const int a = nearest_component_deg(f, 10.0);
  const int b = nearest_component_deg(f, -170.0);
  REQUIRE(a != b);
  // Standard errors: 1.5 / sqrt(700) = 0.06 deg and 2.5 / sqrt(300) = 0.14 deg; bounds 5 SE.
  CHECK(std::abs(angle_diff_deg(deg_of(double(f.means(a))), 10.0)) < 0.3);
  CHECK(std::abs(angle_diff_deg(deg_of(double(f.means(b))), -170.0)) < 0.7);
  CHECK(double(f.weights(a)) == Approx(0.7).margin(1e-3));
  CHECK(deg_of(double(f.sigma(a))) == Approx(1.5).margin(0.2));
  CHECK(deg_of(double(f.sigma(b))) == Approx(2.5).margin(0.4));
  // The paper's pick (max peak density) is the tight, heavy accelerating cluster.
  const bind_t<max_peak_density, T> pick{{}};
  CHECK(pick(f) == a);

  // The equal-variance policy: one shared variance, the pooled (0.7 1.5^2 + 0.3 2.5^2 = 3.45).
  normal_source replay(44);
  bind_t<gaussian_mixture<2, variance_model::equal>, T> shared{{}};
  for (int i = 0; i < 700; ++i) shared.add(rad<T>(replay(10.0, 1.5)));
  for (int i = 0; i < 300; ++i) shared.add(rad<T>(replay(-170.0, 2.5)));
  const circular_fit<T, 2>& g = shared.fit();
  CHECK(g.variances(0) == g.variances(1));
  CHECK(deg_of(deg_of(double(g.variances(0)))) == Approx(3.45).epsilon(0.15));
  CHECK(std::abs(angle_diff_deg(deg_of(double(g.means(nearest_component_deg(g, 10.0)))), 10.0)) <
        0.3);
}

TEMPLATE_TEST_CASE("circular policy: a noiseless cluster is recovered to rounding",
                   "[mixture][circular]", float, double) {
  using T = TestType;
  normal_source normal(7);
  bind_t<gaussian_mixture<2>, T> mix{{}};
  // 300 identical values at 37.123456789 deg (not a bin centre: bins are 0.5 deg), and 200
  // values at -95 deg +- 4 deg.
  const double exact = 37.123456789;
  for (int i = 0; i < 300; ++i) mix.add(rad<T>(exact));
  for (int i = 0; i < 200; ++i) mix.add(rad<T>(normal(-95.0, 4.0)));
  const circular_fit<T, 2>& f = mix.fit();
  const int k = nearest_component_deg(f, exact);
  // The input itself is rounded to T: compare with the angle as T holds it.
  const double held = deg_of(double(rad<T>(exact)));
  // Double: 1e-9 deg (the mean is kept as bin centre + mean offset, exact to ~1e-16 rad;
  // observed 2e-12 deg). Float: 1e-4 deg (positions on the line, |u| <= pi, are resolved to
  // 2.4e-7 rad = 1.4e-5 deg, plus the float input's own rounding of 4e-6 deg).
  const double tol = std::is_same_v<T, float> ? 1e-4 : 1e-9;
  CHECK(std::abs(deg_of(double(f.means(k))) - held) <= tol);
  CHECK(std::abs(deg_of(double(f.means(k))) - exact) <= tol);
  // Its variance sits at the floor (0.01 deg)^2 and its weight is exact.
  CHECK(deg_of(double(f.sigma(k))) == Approx(0.01).epsilon(1e-3));
  CHECK(double(f.weights(k)) == Approx(0.6).epsilon(1e-6));
  CHECK(std::isfinite(f.log_likelihood));
  CHECK(f.converged);
  // Min-variance and max-peak pick it.
  CHECK(bind_t<min_variance, T>{{}}(f) == k);
  CHECK(bind_t<max_peak_density, T>{{}}(f) == k);
}

TEMPLATE_TEST_CASE("circular policy: non-finite input is ignored and counted, clear, refits",
                   "[mixture][circular]", float, double) {
  using T = TestType;
  bind_t<gaussian_mixture<2>, T> mix{{}};
  CHECK(mix.last_fit().total_weight == T(0));
  CHECK(mix.fit().total_weight == T(0));  // nothing added: an empty fit
  CHECK(bind_t<max_peak_density, T>{{}}(mix.last_fit()) == -1);
  mix.add(std::numeric_limits<T>::quiet_NaN());
  mix.add(std::numeric_limits<T>::infinity());
  mix.add(T(0.1), std::numeric_limits<T>::quiet_NaN());
  mix.add(T(0.1), T(-1));
  mix.add(T(0.1), T(0));  // weight 0: nothing to add, nothing wrong
  CHECK(mix.ignored() == 4);
  CHECK(mix.count() == 0.0);
  normal_source normal(3);
  // Angles far outside [-pi, pi) are wrapped: 20 deg + 3 turns.
  for (int i = 0; i < 100; ++i) mix.add(rad<T>(normal(20.0, 1.0) + 3 * 360.0));
  for (int i = 0; i < 100; ++i) mix.add(rad<T>(normal(-60.0, 1.0)), T(2));
  CHECK(mix.count() == Approx(300.0));
  const circular_fit<T, 2> first = mix.fit();
  const int a = nearest_component_deg(first, 20.0);
  CHECK(std::abs(angle_diff_deg(deg_of(double(first.means(a))), 20.0)) < 0.5);
  CHECK(double(first.weights(a)) == Approx(1.0 / 3.0).epsilon(1e-4));
  // A refit with more data starts from the last fit and keeps the component indices.
  for (int i = 0; i < 50; ++i) mix.add(rad<T>(normal(20.0, 1.0)));
  const circular_fit<T, 2>& second = mix.fit();
  CHECK(nearest_component_deg(second, 20.0) == a);
  CHECK(double(second.weights(a)) == Approx(150.0 / 350.0).epsilon(1e-4));
  CHECK(&mix.last_fit() == &second);
  // A refit of unchanged data converges at once.
  const circular_fit<T, 2>& third = mix.fit();
  CHECK(third.iterations <= 2);
  // Values at exactly +-pi (the same direction) land in one bin; means stay in [-pi, pi).
  mix.clear();
  for (int i = 0; i < 50; ++i) mix.add(pi_v<T>);
  for (int i = 0; i < 50; ++i) mix.add(-pi_v<T>);
  for (int i = 0; i < 100; ++i) mix.add(rad<T>(normal(0.0, 1.0)));
  const circular_fit<T, 2>& at_pi = mix.fit();
  const int p = nearest_component_deg(at_pi, 180.0);
  CHECK(double(at_pi.weights(p)) == Approx(0.5).epsilon(1e-6));
  CHECK(std::abs(angle_diff_deg(deg_of(double(at_pi.means(p))), 180.0)) < 1e-4);
  for (int k = 0; k < 2; ++k) {
    CHECK(at_pi.means(k) >= -pi_v<T>);
    CHECK(at_pi.means(k) < pi_v<T>);
  }
  mix.clear();
  CHECK(mix.count() == 0.0);
  CHECK(mix.ignored() == 0);
  CHECK(mix.last_fit().total_weight == T(0));
}

TEST_CASE("circular policy: no empty bin, cut at the lowest density", "[mixture][circular]") {
  using T = double;
  // One value at every bin centre (72 bins of 5 deg) plus a cluster at 90 deg: no bin is empty,
  // and the cut must avoid the cluster.
  bind_t<gaussian_mixture<2, variance_model::unequal, 72>, T> mix{{}};
  for (int j = 0; j < 72; ++j) mix.add(-pi_v<T> + (j + 0.5) * (2 * pi_v<T> / 72));
  normal_source normal(11);
  for (int i = 0; i < 500; ++i) mix.add(rad<T>(normal(90.0, 3.0)));
  const circular_fit<T, 2>& f = mix.fit();
  const double cut = deg_of(f.cut);
  CHECK(std::abs(angle_diff_deg(cut, 90.0)) > 30.0);
  const int k = nearest_component_deg(f, 90.0);
  CHECK(std::abs(angle_diff_deg(deg_of(f.means(k)), 90.0)) < 1.0);
}

// =============================================================================================
// Orders 1..8.

namespace {
template <class T, int M>
void run_order() {
  // Eight clusters 40 deg apart, the first M used: each order recovers its M clusters.
  normal_source normal(100 + M);
  bind_t<gaussian_mixture<M>, T> mix{{}};
  for (int c = 0; c < M; ++c) {
    for (int i = 0; i < 200; ++i) mix.add(rad<T>(normal(-150.0 + 40.0 * c, 2.0)));
  }
  const circular_fit<T, M>& f = mix.fit();
  INFO("M = " << M << ", iterations " << f.iterations);
  CHECK(f.converged);
  CHECK(double(f.weights.sum()) == Approx(1.0).epsilon(1e-5));
  CHECK(std::isfinite(f.log_likelihood));
  for (int c = 0; c < M; ++c) {
    const double centre = -150.0 + 40.0 * c;
    const int k = nearest_component_deg(f, centre);
    INFO("cluster " << centre << " deg -> component " << k);
    // 200 values, sigma 2 deg: SE 0.14 deg, bound 5 SE.
    CHECK(std::abs(angle_diff_deg(deg_of(double(f.means(k))), centre)) < 0.7);
    CHECK(double(f.weights(k)) == Approx(1.0 / M).margin(1e-3));
  }
  // The same through the raw EM, equal variances.
  std::vector<T> x;
  normal_source again(100 + M);
  for (int c = 0; c < M; ++c) {
    for (int i = 0; i < 200; ++i) x.push_back(T(again(-150.0 + 40.0 * c, 2.0)));
  }
  em_options<T> o;
  o.model = variance_model::equal;
  const mixture_fit<T, M> g = fit_gaussian_mixture<M>(x, o);
  CHECK(g.converged);
  const std::array<int, M> order = by_mean(g);
  for (int c = 0; c < M; ++c) {
    CHECK(std::abs(double(g.means(order[static_cast<std::size_t>(c)])) - (-150.0 + 40.0 * c)) <
          0.7);
  }
  CHECK(double(g.variances(0)) == Approx(4.0).margin(0.5));
  CHECK(double(bic(g)) < 2 * double(g.log_likelihood));
}
}  // namespace

TEMPLATE_TEST_CASE("orders M = 1..8 instantiate, run and recover their clusters", "[mixture]",
                   float, double) {
  using T = TestType;
  run_order<T, 1>();
  run_order<T, 2>();
  run_order<T, 3>();
  run_order<T, 4>();
  run_order<T, 5>();
  run_order<T, 6>();
  run_order<T, 7>();
  run_order<T, 8>();
}

TEMPLATE_TEST_CASE("three unequal clusters with M = 3", "[mixture]", float, double) {
  using T = TestType;
  normal_source normal(2013);
  bind_t<gaussian_mixture<3>, T> mix{{}};
  const std::array<double, 3> centre{-120.0, 0.0, 150.0};
  const std::array<double, 3> sigma{5.0, 1.0, 3.0};
  const std::array<int, 3> count{300, 500, 200};
  for (std::size_t c = 0; c < 3; ++c) {
    for (int i = 0; i < count[c]; ++i) mix.add(rad<T>(normal(centre[c], sigma[c])));
  }
  const circular_fit<T, 3>& f = mix.fit();
  for (std::size_t c = 0; c < 3; ++c) {
    const int k = nearest_component_deg(f, centre[c]);
    INFO("cluster " << centre[c]);
    CHECK(std::abs(angle_diff_deg(deg_of(double(f.means(k))), centre[c])) <
          5 * sigma[c] / std::sqrt(double(count[c])));
    CHECK(double(f.weights(k)) == Approx(count[c] / 1000.0).margin(2e-3));
    CHECK(deg_of(double(f.sigma(k))) == Approx(sigma[c]).epsilon(0.15));
  }
  // max_peak_density picks the tight, heavy 0-deg cluster; max_weight too; min_variance too.
  const int k0 = nearest_component_deg(f, 0.0);
  CHECK(bind_t<max_peak_density, T>{{}}(f) == k0);
  CHECK(bind_t<max_weight, T>{{}}(f) == k0);
  CHECK(bind_t<min_variance, T>{{}}(f) == k0);
}

// =============================================================================================
// Selection rules on constructed fits.

TEMPLATE_TEST_CASE("selection rules pick the expected component", "[mixture][selection]", float,
                   double) {
  using T = TestType;
  const bind_t<max_peak_density, T> peak{{}};
  const bind_t<max_weight, T> heavy{{}};
  const bind_t<min_variance, T> narrow{{}};

  // Component 0: heavy and broad; 1: light and very narrow; 2: medium weight, narrow.
  // Peaks w / sigma: 0.6 / 4 = 0.15, 0.1 / 0.5 = 0.2, 0.3 / 1 = 0.3.
  mixture_fit<T, 3> f;
  f.weights << T(0.6), T(0.1), T(0.3);
  f.means << T(0), T(1), T(2);
  f.variances << T(16), T(0.25), T(1);
  CHECK(heavy(f) == 0);
  CHECK(narrow(f) == 1);
  CHECK(peak(f) == 2);  // neither the heaviest nor the narrowest: the two criteria combined
  CHECK(f.peak_density(2) == Approx(0.3 / std::sqrt(2 * 3.14159265358979323846)));

  // Weight-0 components are never chosen (here: the narrowest).
  f.weights << T(0.7), T(0), T(0.3);
  CHECK(narrow(f) == 2);
  CHECK(peak(f) == 2);  // 0.7 / 4 = 0.175 < 0.3
  CHECK(heavy(f) == 0);

  // Ties go to the lowest index.
  mixture_fit<T, 2> t;
  t.weights << T(0.5), T(0.5);
  t.variances << T(1), T(1);
  CHECK(peak(t) == 0);
  CHECK(heavy(t) == 0);
  CHECK(narrow(t) == 0);

  // An empty fit (all weights 0) has nothing to choose: -1. NaN parameters are never chosen.
  const mixture_fit<T, 2> empty;
  CHECK(peak(empty) == -1);
  CHECK(heavy(empty) == -1);
  CHECK(narrow(empty) == -1);
  t.variances(0) = std::numeric_limits<T>::quiet_NaN();
  CHECK(peak(t) == 1);
  CHECK(narrow(t) == 1);

  // A circular_fit is a mixture_fit: the rules take the policy's fit directly.
  circular_fit<T, 2> c;
  c.weights << T(0.2), T(0.8);
  c.variances << T(0.01), T(0.04);
  CHECK(peak(c) == 1);  // 0.8 / 0.2 = 4 > 0.2 / 0.1 = 2
  CHECK(narrow(c) == 0);

  // M = 1 and M = 8 instantiate.
  mixture_fit<T, 1> one;
  one.weights << T(1);
  one.variances << T(1);
  CHECK(peak(one) == 0);
  mixture_fit<T, 8> eight;
  eight.weights.setConstant(T(0.125));
  eight.variances.setConstant(T(1));
  eight.variances(5) = T(0.5);
  CHECK(peak(eight) == 5);
  CHECK(narrow(eight) == 5);
}
