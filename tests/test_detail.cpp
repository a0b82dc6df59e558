// The estimators' internal helpers (include/autocal/detail/): the fixed-capacity ring against a
// bounded std::deque (a different container doing the same thing), and the block jackknife
// against its formula evaluated by hand.
#include "catch.hpp"

#include <cmath>
#include <cstddef>
#include <deque>
#include <random>
#include <type_traits>

#include "autocal/detail/jackknife.hpp"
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
