/// \file time_series.hpp
/// Lookup of a sensor's records at the accelerometer's times, shared by the importers that put
/// several sensors onto the accelerometer's clock (Sensor Logger, phyphox, GnssLogger).
///
/// The rule (`locate`): for a query time x, with `a <= x < b` the two records around it,
/// - interpolate between them (weight u = (x - a) / (b - a)) when b - a <= max_gap;
/// - else take the nearer of the two when it is within max_skew of x;
/// - before the first record or at/after the last one, take that record when within max_skew;
/// - else nothing.
/// `locate` applies it to a whole series in memory; `stream_window` to a series read record by
/// record from its file, for increasing query times, holding only the two records around the last
/// query (the look-ahead is one record), with the same result at every query.
#pragma once

#include <cmath>
#include <cstddef>
#include <optional>
#include <vector>

#include <Eigen/Geometry>

namespace autocal::io::detail {

/// Finds the record(s) for time x in a sorted series: interpolation weight u between i0 and i1
/// (i0 == i1 for a nearest-record pick). `cursor` advances monotonically for sorted queries.
[[nodiscard]] inline bool locate(const std::vector<double>& t, double x, double max_gap, double max_skew,
                                 std::size_t& cursor, std::size_t& i0, std::size_t& i1, double& u) {
  if (t.empty()) return false;
  while (cursor + 1 < t.size() && t[cursor + 1] <= x) ++cursor;
  // t[cursor] <= x < t[cursor + 1], unless x is before the first record.
  if (t[cursor] <= x && cursor + 1 < t.size()) {
    const double a = t[cursor], b = t[cursor + 1];
    if (b - a <= max_gap) {
      i0 = cursor;
      i1 = cursor + 1;
      u = (x - a) / (b - a);
      return true;
    }
    const std::size_t n = (x - a <= b - x) ? cursor : cursor + 1;
    if (std::abs(t[n] - x) <= max_skew) {
      i0 = i1 = n;
      u = 0.0;
      return true;
    }
    return false;
  }
  const std::size_t n = cursor;  // x before the first record, or at/after the last one
  if (std::abs(t[n] - x) <= max_skew) {
    i0 = i1 = n;
    u = 0.0;
    return true;
  }
  return false;
}

/// `locate` over a series streamed from `Source`, which has `bool next(double& t, V& v)` (the
/// next record in increasing time; false at the end). Holds the record at the cursor and the one
/// after it. The source is not owned and must outlive the window.
template <class V, class Source>
class stream_window {
 public:
  explicit stream_window(Source& source) : source_(&source) {
    have0_ = source_->next(t0_, v0_);
    if (have0_) have1_ = source_->next(t1_, v1_);
  }
  stream_window(const stream_window&) = delete;
  stream_window& operator=(const stream_window&) = delete;

  /// As `locate` for query time x (queries must not decrease): true with the record(s) in `a`
  /// and `b` (the same one for a nearest-record pick, u = 0) and the weight u of b.
  bool locate(double x, double max_gap, double max_skew, const V*& a, const V*& b, double& u) {
    if (!have0_) return false;
    while (have1_ && t1_ <= x) {
      t0_ = t1_;
      v0_ = v1_;
      have1_ = source_->next(t1_, v1_);
    }
    if (t0_ <= x && have1_) {
      if (t1_ - t0_ <= max_gap) {
        a = &v0_;
        b = &v1_;
        u = (x - t0_) / (t1_ - t0_);
        return true;
      }
      const bool first = x - t0_ <= t1_ - x;
      const double tn = first ? t0_ : t1_;
      if (std::abs(tn - x) <= max_skew) {
        a = b = first ? &v0_ : &v1_;
        u = 0.0;
        return true;
      }
      return false;
    }
    if (std::abs(t0_ - x) <= max_skew) {
      a = b = &v0_;
      u = 0.0;
      return true;
    }
    return false;
  }

  /// Reads the source to its end (so that every record is checked and counted, as when the whole
  /// series is loaded). The window must not be used afterwards.
  void drain() {
    double t = 0.0;
    V v{};
    while (source_->next(t, v)) {
    }
    have0_ = have1_ = false;
  }

 private:
  Source* source_;
  bool have0_ = false, have1_ = false;
  double t0_ = 0.0, t1_ = 0.0;
  V v0_{}, v1_{};
};

/// A vector series at time x by `stream_window::locate`'s rule: (1 - u) a + u b, or nothing.
template <class Window>
[[nodiscard]] std::optional<Eigen::Vector3d> linear_at(Window& w, double x, double max_gap, double max_skew) {
  const Eigen::Vector3d* a = nullptr;
  const Eigen::Vector3d* b = nullptr;
  double u = 0.0;
  if (!w.locate(x, max_gap, max_skew, a, b, u)) return std::nullopt;
  return Eigen::Vector3d((1.0 - u) * *a + u * *b);
}

/// An attitude series at time x by the same rule: slerp(a, b, u), normalised, or nothing.
template <class Window>
[[nodiscard]] std::optional<Eigen::Quaterniond> slerp_at(Window& w, double x, double max_gap, double max_skew) {
  const Eigen::Quaterniond* a = nullptr;
  const Eigen::Quaterniond* b = nullptr;
  double u = 0.0;
  if (!w.locate(x, max_gap, max_skew, a, b, u)) return std::nullopt;
  Eigen::Quaterniond q = a->slerp(u, *b);
  q.normalize();
  return q;
}

}  // namespace autocal::io::detail
