// The estimators' internal helpers (include/autocal/detail/): the fixed-capacity ring against a
// bounded std::deque (a different container doing the same thing), the block jackknife
// against its formula evaluated by hand, and the random walk's rate against the rate of walks
// drawn with a known one (and white noise against its own variance).
#include "catch.hpp"

#include <cmath>
#include <cstddef>
#include <deque>
#include <random>
#include <type_traits>
#include <vector>

#include "autocal/detail/jackknife.hpp"
#include "autocal/detail/random_walk_rate.hpp"
#include "autocal/detail/ring_buffer.hpp"

using autocal::detail::ring_buffer;

TEST_CASE("ring_buffer keeps the latest values oldest first and drops the oldest when full", "[detail]") {
  ring_buffer<int, 3> ring;
  CHECK(ring.empty());
  CHECK(ring.capacity() == 3);
  for (int v = 1; v <= 5; ++v) ring.push_back(v);
  REQUIRE(ring.size() == 3);
  CHECK(ring.full());
  CHECK(ring[0] == 3);
  CHECK(ring[1] == 4);
  CHECK(ring[2] == 5);
  CHECK(ring.front() == 3);
  CHECK(ring.back() == 5);
  ring.pop_front();
  CHECK(ring.front() == 4);
  CHECK(ring.size() == 2);
  ring.push_back(6);
  ring.push_back(7);  // full again: 4 is dropped
  CHECK(ring.front() == 5);
  CHECK(ring.back() == 7);
  ring.back() = 70;
  CHECK(ring[2] == 70);
  ring.clear();
  CHECK(ring.empty());
  ring.push_back(8);
  CHECK(ring.front() == 8);
  CHECK(ring.back() == 8);

  // What the estimators rely on: rebuilt in place (trivially destructible) and copied across a
  // restart (a copy is independent of the original).
  STATIC_REQUIRE(std::is_trivially_destructible_v<ring_buffer<double, 4>>);
  STATIC_REQUIRE(std::is_trivially_copyable_v<ring_buffer<double, 4>>);
  ring_buffer<int, 3> copy = ring;
  ring.push_back(9);
  CHECK(copy.size() == 1);
  CHECK(ring.size() == 2);
}

TEST_CASE("ring_buffer agrees with a bounded deque over random pushes and pops", "[detail]") {
  constexpr std::size_t capacity = 7;
  ring_buffer<int, capacity> ring;
  std::deque<int> model;
  std::mt19937 random(42);
  std::uniform_int_distribution<int> op(0, 3);
  for (int step = 0; step < 10000; ++step) {
    if (op(random) == 0 && !model.empty()) {
      ring.pop_front();
      model.pop_front();
    } else {
      ring.push_back(step);
      model.push_back(step);
      if (model.size() > capacity) model.pop_front();
    }
    REQUIRE(ring.size() == model.size());
    for (std::size_t i = 0; i < model.size(); ++i) REQUIRE(ring[i] == model[i]);
  }
}

TEST_CASE("jackknife_sigma is sqrt((B-1)/B sum (d - mean d)^2), infinite below 4 blocks", "[detail]") {
  // d = (1, 2, 3, 4, 6): mean 3.2; squared deviations 4.84 + 1.44 + 0.04 + 0.64 + 7.84 = 14.8;
  // (4/5) 14.8 = 11.84.
  const double d[] = {1, 2, 3, 4, 6};
  CHECK(autocal::detail::jackknife_sigma(d, 5) == Approx(std::sqrt(11.84)).epsilon(1e-14));
  CHECK(std::isinf(autocal::detail::jackknife_sigma(d, 3)));
}

namespace {
/// The rate one estimator measures over `window` + 2 intervals of a walk of rate q (m^2/s) plus
/// white noise of sd r per reading, on a signal climbing at a rate that changes steadily by
/// `trend` per second; spans from 0.95 to `max_span` s; a jump of `jump` every `jump_every`th
/// interval (0: none).
double measured_rate(std::mt19937_64& rng, double q, double r, double max_span, double trend = 0,
                     double jump = 0, int jump_every = 0) {
  autocal::detail::random_walk_rate rate;
  std::normal_distribution<double> normal(0, 1);
  std::uniform_real_distribution<double> span(0.95, max_span);
  double t = 0, walk = 0, truth = 0, previous = r * normal(rng);
  const int n = static_cast<int>(autocal::detail::random_walk_rate::window) + 2;
  for (int k = 0; k < n; ++k) {
    const double dt = max_span > 0.95 ? span(rng) : 1.0;
    walk += std::sqrt(q * dt) * normal(rng);
    // The true climb over [t, t + dt] at a rate trend * t: trend (t dt + dt^2 / 2).
    truth += trend * (t * dt + 0.5 * dt * dt);
    if (jump_every > 0 && k % jump_every == jump_every - 1) walk += jump;
    const double reading = truth + walk + r * normal(rng);
    rate.add(t, t + dt, reading - previous);
    previous = reading;
    t += dt;
  }
  CHECK(rate.triples() == autocal::detail::random_walk_rate::window);
  return rate.rate(16, 0.0).value_or(-1);
}

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}
}  // namespace

TEST_CASE("random_walk_rate measures a random walk's variance rate from its own steps", "[detail]") {
  // 400 walks of q = 0.09 m^2/s (0.3 m/sqrt(s), a phone's altitude), uneven spans 0.95-2.5 s:
  // each estimate's relative sd is 0.25 (4000 such walks: 0.247), so the mean of 400 has one of
  // 0.012; the median of 128 chi-square values runs 2-3 % high (the chi-square's skew: 2.1 % in
  // those 4000 walks). Bound: that bias and 2.5 sigma.
  std::mt19937_64 rng(20261225);
  std::vector<double> estimates;
  for (int i = 0; i < 400; ++i) estimates.push_back(measured_rate(rng, 0.09, 0.0, 2.5));
  const double m = mean(estimates);
  CHECK(m == Approx(0.09).epsilon(0.06));
  double var = 0;
  for (double e : estimates) var += (e - m) * (e - m);
  const double relative_sd = std::sqrt(var / static_cast<double>(estimates.size() - 1)) / m;
  CHECK(relative_sd == Approx(0.247).epsilon(0.15));
}

TEST_CASE("random_walk_rate: a steadily changing climb cancels, white noise reads 20 r^2 / 6", "[detail]") {
  std::mt19937_64 rng(7);
  // No noise, a climb rate changing by 0.05 m/s per second (a grade changing along the way),
  // 1 s spans: the second difference of the rates is zero, so only the floor is left.
  autocal::detail::random_walk_rate rate;
  for (int k = 0; k < 40; ++k) {
    const double t = k;
    rate.add(t, t + 1, 0.05 * (t + 0.5));
  }
  CHECK(rate.rate(16, 0.01).value() == Approx(1e-4).epsilon(1e-9));
  // White noise of sd 0.2 m on each reading, 1 s spans: s = e_4 - 3 e_3 + 3 e_2 - e_1, var 20 r^2,
  // over 1 + 4 + 1: q = 20 (0.04) / 6 (the same bound as above).
  std::vector<double> estimates;
  for (int i = 0; i < 400; ++i) estimates.push_back(measured_rate(rng, 0.0, 0.2, 0.95, 0.05));
  CHECK(mean(estimates) == Approx(20 * 0.04 / 6).epsilon(0.06));
}

TEST_CASE("random_walk_rate: rare jumps barely move it, a gap restarts the run, too few triples say nothing",
          "[detail]") {
  std::mt19937_64 rng(11);
  std::vector<double> clean, jumpy;
  for (int i = 0; i < 200; ++i) clean.push_back(measured_rate(rng, 0.09, 0.0, 0.95));
  // A 20 m jump every 100th interval touches 3 of every 100 triples: the median moves to the
  // clean values' 51.5th percentile, the chi-square's 0.488 against 0.455 (+7 %).
  for (int i = 0; i < 200; ++i) jumpy.push_back(measured_rate(rng, 0.09, 0.0, 0.95, 0.0, 20.0, 100));
  CHECK(mean(jumpy) / mean(clean) < 1.2);
  CHECK(mean(jumpy) / mean(clean) > 1.0);

  autocal::detail::random_walk_rate rate;
  rate.add(0, 1, 0.1);
  rate.add(1, 2, 0.2);
  rate.add(2, 3, 0.1);
  CHECK(rate.triples() == 1);
  rate.add(5, 6, 0.1);  // after a gap: a new run
  rate.add(6, 7, 0.3);
  CHECK(rate.triples() == 1);
  rate.add(7, 8, std::nan(""));  // no altitude: the run ends
  rate.add(8, 9, 0.1);
  rate.add(9, 10, 0.1);
  CHECK(rate.triples() == 1);
  rate.add(10, 11, 0.1);
  CHECK(rate.triples() == 2);
  CHECK_FALSE(rate.rate(16, 0.05).has_value());
}
