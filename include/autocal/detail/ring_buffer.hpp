/// \file ring_buffer.hpp
/// A fixed-capacity ring of the latest values, oldest first: the estimators' recent history
/// (GNSS fixes, cumulative IMU integrals, attitude watch points, turns) in memory that does not
/// grow with the trip and is never allocated.
#pragma once

#include <array>
#include <cassert>
#include <cstddef>
#include <type_traits>

namespace autocal::detail {

/// The latest (at most) N values pushed, indexed from the oldest: `ring[0]` is the oldest kept,
/// `ring[size() - 1]` (`back()`) the newest. Pushing onto a full ring drops the oldest. Storage
/// is a std::array<T, N>, so the ring is trivially destructible and copyable when T is (the
/// estimators rebuild themselves in place and copy their recent history across a restart).
template <class T, std::size_t N>
class ring_buffer {
  static_assert(N > 0, "autocal::detail::ring_buffer: the capacity must be at least 1");

 public:
  using value_type = T;
  using size_type = std::size_t;

  [[nodiscard]] static constexpr size_type capacity() noexcept { return N; }
  [[nodiscard]] size_type size() const noexcept { return size_; }
  [[nodiscard]] bool empty() const noexcept { return size_ == 0; }
  [[nodiscard]] bool full() const noexcept { return size_ == N; }

  /// The i-th oldest value kept (0: the oldest); i < size().
  [[nodiscard]] T& operator[](size_type i) noexcept {
    assert(i < size_);
    return data_[(start_ + i) % N];
  }
  [[nodiscard]] const T& operator[](size_type i) const noexcept {
    assert(i < size_);
    return data_[(start_ + i) % N];
  }
  /// The oldest and the newest value kept; the ring must not be empty.
  [[nodiscard]] T& front() noexcept { return (*this)[0]; }
  [[nodiscard]] const T& front() const noexcept { return (*this)[0]; }
  [[nodiscard]] T& back() noexcept { return (*this)[size_ - 1]; }
  [[nodiscard]] const T& back() const noexcept { return (*this)[size_ - 1]; }

  /// Appends `value` as the newest; on a full ring the oldest is dropped first.
  void push_back(const T& value) noexcept(std::is_nothrow_copy_assignable_v<T>) {
    if (size_ == N) pop_front();
    data_[(start_ + size_) % N] = value;
    ++size_;
  }
  /// Drops the oldest value; the ring must not be empty.
  void pop_front() noexcept {
    assert(size_ > 0);
    start_ = (start_ + 1) % N;
    --size_;
  }
  void clear() noexcept { start_ = size_ = 0; }

 private:
  std::array<T, N> data_{};
  size_type start_ = 0, size_ = 0;
};

}  // namespace autocal::detail
