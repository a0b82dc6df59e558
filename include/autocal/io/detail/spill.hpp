/// \file spill.hpp
/// Per-row values an importer needs only at the end of its input (the rows' clock offsets for a
/// median, the fixes waiting for that clock), kept in constant memory: `spill<T>` holds up to
/// `memory_records` records in memory and moves them to an anonymous temporary file
/// (std::tmpfile, deleted when closed) beyond that; `exact_median` finds the median of a
/// spill<double> with a few sequential passes over it, with the same value as
/// std::nth_element(v.begin(), v.begin() + n / 2, v.end()) on the whole sequence (the element of
/// rank floor(n/2), 0-based, in ascending order).
///
/// Radix selection: doubles are mapped to unsigned keys that sort like the numbers (flip every
/// bit of a negative, the sign bit of a positive); each pass counts, among the values whose key
/// starts with the prefix chosen so far, the next 8 bits in a 256-bin histogram, and keeps the
/// bin that holds the wanted rank. Once at most `memory_records` candidates remain they are
/// collected and finished with std::nth_element. At most eight sequential passes over the file;
/// memory: the histogram (2 KiB) and at most `memory_records` candidates.
#pragma once

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <string>
#include <system_error>
#include <type_traits>
#include <vector>

#include "autocal/io/error.hpp"

namespace autocal::io::detail {

/// A sequence of trivially copyable records in memory up to a bound (64 KiB of records by
/// default), then in a temporary file.
template <class T>
class spill {
  static_assert(std::is_trivially_copyable_v<T>, "spill<T> stores raw bytes: T must be trivially copyable");

 public:
  explicit spill(std::size_t memory_records = std::max<std::size_t>(1, (std::size_t(1) << 16) / sizeof(T)))
      : limit_(std::max<std::size_t>(memory_records, 1)) {}

  /// Appends a record.
  void push(const T& v) {
    if (buffer_.size() >= limit_) flush();
    buffer_.push_back(v);
    ++size_;
  }
  [[nodiscard]] std::size_t size() const noexcept { return size_; }
  [[nodiscard]] bool empty() const noexcept { return size_ == 0; }
  /// Whether the records went to a temporary file.
  [[nodiscard]] bool spilled() const noexcept { return file_ != nullptr; }
  /// The bound on the records held in memory.
  [[nodiscard]] std::size_t memory_records() const noexcept { return limit_; }

  /// Calls f(const T&) for every record in the order pushed. May be called any number of times;
  /// pushing may go on afterwards.
  template <class F>
  void for_each(F&& f) {
    if (file_ != nullptr) {
      flush();
      if (std::fseek(file_.get(), 0, SEEK_SET) != 0) fail("cannot rewind");
      std::vector<T> chunk(std::min<std::size_t>(limit_, std::size_t(1) << 14));
      std::size_t left = in_file_;
      while (left > 0) {
        const std::size_t m = std::min(left, chunk.size());
        if (std::fread(chunk.data(), sizeof(T), m, file_.get()) != m) fail("read error");
        for (std::size_t k = 0; k < m; ++k) f(static_cast<const T&>(chunk[k]));
        left -= m;
      }
      if (std::fseek(file_.get(), 0, SEEK_END) != 0) fail("cannot seek");
      return;
    }
    for (const T& v : buffer_) f(v);
  }

  /// The records in memory when the spill never went to a file (for a fast path).
  [[nodiscard]] const std::vector<T>& in_memory() const noexcept { return buffer_; }

 private:
  struct closer {
    void operator()(std::FILE* f) const noexcept {
      if (f != nullptr) std::fclose(f);
    }
  };

  [[noreturn]] static void fail(const char* what) {
    const int err = errno;
    throw io_error("<temporary file>", 0, 0,
                   std::string(what) + ": " + std::error_code(err, std::generic_category()).message());
  }

  void flush() {
    if (buffer_.empty()) return;
    if (file_ == nullptr) {
      file_.reset(std::tmpfile());
      if (file_ == nullptr) fail("cannot create a temporary file for the rows kept until the end of the input");
    }
    if (std::fwrite(buffer_.data(), sizeof(T), buffer_.size(), file_.get()) != buffer_.size()) fail("write error");
    in_file_ += buffer_.size();
    buffer_.clear();
  }

  std::size_t limit_;
  std::vector<T> buffer_;
  std::unique_ptr<std::FILE, closer> file_{};
  std::size_t in_file_ = 0;
  std::size_t size_ = 0;
};

/// An unsigned key that orders like the double (no NaN expected): -inf < ... < -0 < +0 < ... < +inf.
[[nodiscard]] inline std::uint64_t order_key(double d) noexcept {
  std::uint64_t u = 0;
  std::memcpy(&u, &d, sizeof u);
  return (u >> 63) != 0 ? ~u : (u | (std::uint64_t(1) << 63));
}

[[nodiscard]] inline double from_order_key(std::uint64_t k) noexcept {
  const std::uint64_t u = (k >> 63) != 0 ? (k & ~(std::uint64_t(1) << 63)) : ~k;
  double d = 0;
  std::memcpy(&d, &u, sizeof d);
  return d;
}

/// The median as the importers define it: the element of rank n/2 (0-based) in ascending order,
/// as std::nth_element gives it; NaN when empty. See the file comment for the method.
[[nodiscard]] inline double exact_median(spill<double>& s) {
  const std::size_t n = s.size();
  if (n == 0) return std::numeric_limits<double>::quiet_NaN();
  std::size_t rank = n / 2;
  if (!s.spilled()) {
    std::vector<double> v = s.in_memory();
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(rank), v.end());
    return v[rank];
  }
  std::uint64_t prefix = 0;  // the key's bits chosen so far
  unsigned known = 0;        // how many of its top bits
  std::size_t candidates = n;
  constexpr unsigned digit = 8;
  std::vector<std::size_t> histogram(std::size_t(1) << digit);
  auto matches = [&](std::uint64_t k) { return known == 0 || (k >> (64 - known)) == (prefix >> (64 - known)); };
  while (known < 64 && candidates > s.memory_records()) {
    std::fill(histogram.begin(), histogram.end(), std::size_t(0));
    const unsigned shift = 64 - known - digit;
    s.for_each([&](double d) {
      const std::uint64_t k = order_key(d);
      if (matches(k)) ++histogram[static_cast<std::size_t>((k >> shift) & ((1u << digit) - 1))];
    });
    std::size_t bin = 0;
    while (rank >= histogram[bin]) {
      rank -= histogram[bin];
      ++bin;
    }
    candidates = histogram[bin];
    prefix |= static_cast<std::uint64_t>(bin) << shift;
    known += digit;
  }
  if (known == 64) return from_order_key(prefix);
  std::vector<double> v;
  v.reserve(candidates);
  s.for_each([&](double d) {
    if (matches(order_key(d))) v.push_back(d);
  });
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(rank), v.end());
  return v[rank];
}

}  // namespace autocal::io::detail
