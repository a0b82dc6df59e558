/// \file progress.hpp
/// Progress of a long import, as bytes of the input read: the library counts, the caller shows
/// (the tool draws it on stderr when that is a terminal; the library never writes to a terminal).
///
/// - `progress_callback(done, total)`: `total` is the input's size on disk (all its files
///   together), `done` how much of it has been read, 0 <= done <= total, non-decreasing. An
///   importer that reads some files more than once (GnssLogger: one pass for the clock relation,
///   then one reader per sensor; comma2k19: the GNSS arrays twice) scales its passes so that
///   `done` runs once from 0 to `total`: done = total * (bytes read so far) / (bytes it will read
///   in all). The callback is called about every 1/1000 of the work (at least every 256 KiB),
///   and once at the end with done == total.
/// - `read_progress`: the counter the readers feed (csv_options::progress, npy_reader).
#pragma once

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <system_error>
#include <utility>

namespace autocal::io {

/// Called now and then while an input is read: `done` of `total` bytes (see the file comment).
using progress_callback = std::function<void(std::uint64_t done, std::uint64_t total)>;

/// Counts the bytes the readers read and reports them, scaled to the input's size.
class read_progress {
 public:
  read_progress() = default;
  /// `input_bytes`: the input's size (what the callback calls total); `work_bytes`: the bytes
  /// that will be read in all passes together (input_bytes when every file is read once).
  read_progress(progress_callback callback, std::uint64_t input_bytes, std::uint64_t work_bytes)
      : callback_(std::move(callback)),
        input_(input_bytes),
        work_(std::max<std::uint64_t>(work_bytes, 1)),
        step_(std::max<std::uint64_t>(work_ / 1000, std::uint64_t(1) << 18)) {}

  /// Adds n bytes read; calls the callback when another step has been read.
  void advance(std::uint64_t n) {
    read_ += n;
    if (callback_ && read_ >= next_) {
      next_ = read_ + step_;
      callback_(done(), input_);
    }
  }
  /// The end of the input: one last call with done == total.
  void finish() {
    read_ = std::max(read_, work_);
    if (callback_) callback_(input_, input_);
  }
  /// Bytes of the input read so far, scaled (<= total).
  [[nodiscard]] std::uint64_t done() const noexcept {
    if (read_ >= work_) return input_;
    return static_cast<std::uint64_t>(static_cast<long double>(read_) * input_ / work_);
  }
  [[nodiscard]] std::uint64_t total() const noexcept { return input_; }
  /// Bytes read in all passes.
  [[nodiscard]] std::uint64_t bytes_read() const noexcept { return read_; }

 private:
  progress_callback callback_;
  std::uint64_t input_ = 0;
  std::uint64_t work_ = 1;
  std::uint64_t step_ = std::uint64_t(1) << 18;
  std::uint64_t read_ = 0;
  std::uint64_t next_ = 0;
};

namespace detail {
/// The size of a file, 0 when it cannot be read (progress only).
[[nodiscard]] inline std::uint64_t file_size_or_zero(const std::filesystem::path& p) {
  std::error_code ec;
  const std::uintmax_t n = std::filesystem::file_size(p, ec);
  return ec ? 0 : static_cast<std::uint64_t>(n);
}
}  // namespace detail

}  // namespace autocal::io
