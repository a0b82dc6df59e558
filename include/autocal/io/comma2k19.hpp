/// \file comma2k19.hpp
/// Importer of one comma2k19 segment directory into trip samples.
///
/// Input (numpy arrays stored without extension, read with npy.hpp):
/// - `processed_log/IMU/accelerometer/{t,value}` (required): ~104 Hz, m/s^2, specific force in
///   the device axes D = [forward, right, down] (at rest the down axis reads about -9.8);
/// - `processed_log/IMU/gyro/{t,value}` (or `gyro_uncalibrated`): rad/s, axes D;
/// - `processed_log/IMU/magnetometer/{t,value}` (optional): uT, axes D (see the caveat below);
/// - `processed_log/GNSS/live_gnss_ublox/{t,value}` (optional): ~10 Hz, columns
///   [lat deg, lon deg, speed m/s, fix time UNIX ms, altitude m, bearing deg] (checked against
///   the arrays: displacement over time matches `speed` to 1-2 %, the displacement's azimuth
///   matches `bearing`, clockwise from north);
/// - `global_pose/{frame_times, frame_gps_times, frame_orientations, frame_positions}`
///   (optional): the fused pose, used for the GNSS clock and optionally for attitude.
///
/// **Axes.** The comma EON sits on the windshield in landscape with its screen toward the
/// driver, and openpilot derives the device axes from the Android phone axes as
/// `D = [-z_S, -y_S, -x_S]` (its locationd maps an Android vector v to `[-v[2], -v[1], -v[0]]`).
/// The inverse, `device_to_phone()`, is `x_S = -down, y_S = -right, z_S = -forward`:
/// the phone's x axis points up, y left, z backward (out of the screen toward the driver),
/// i.e. forward = -z_S. That is exactly the reference mount `landscape` of frames.hpp, so for
/// a device aligned with the car R_VS = R0 and the segment's mount angles come out near zero
/// (the README's yaw 0.8 deg, pitch 3.8 deg). The matrix is a proper rotation (det +1,
/// symmetric, its own inverse), so it maps the gyro's right-handed rates too, and the sign of
/// specific force is kept: the up axis (x_S) reads about +9.8 at rest, Android sign.
///
/// **Clock.** All `t` arrays are on the device's boot clock (s), the IMU clock of the trip.
/// A live_gnss message's `t` is when the message was logged, about 0.2 s after the fix it
/// carries (u-blox output and transport latency). With `gnss_time::fix_time` (default) each fix
/// is placed at its own fix time (column 3, UNIX ms) mapped onto the boot clock:
/// `t = unix + offset`, where `offset = median(frame_times - utc(frame_gps_times))` from
/// global_pose, which pairs boot times with GPS week/time-of-week (UTC = GPS - leap seconds, 18
/// s in 2018). On the bundled segment this aligns GNSS speed with CAN speed and with the IMU's
/// forward acceleration to 0.03 s, where the log times lag by 0.2 s. Without global_pose (or
/// when its offset is implausible) the offset is the median of `t - unix`, i.e. the fixes get
/// the log times de-jittered but not latency corrected, and a warning says so.
/// `gnss_time::log_time` uses the log times as they are.
///
/// **Attitude.** With `attitude_from_global_pose` each IMU sample inside the pose's time span
/// gets the rotation phone -> East-North-Up (true north, a valid "level frame, z up, fixed
/// heading reference") from the pose quaternions (device -> ECEF), slerped to the IMU time.
/// Off by default: it is a fused vision/GNSS solution, better than a phone's OS attitude.
///
/// **Magnetometer caveat.** The calibrated magnetometer is imported with the same axis mapping,
/// but it is not self-consistent with gravity on this segment (the field is 54 deg from up where
/// San Francisco's 61 deg dip predicts about 150 deg), probably from the car's magnetic
/// disturbance or an axis convention of the sensor hub; treat it as unverified.
///
/// Rows with non-finite values are rejected and counted (positions: line = array row, column =
/// array column, both 1-based), as in the CSV trip reader. **Time order:** every time array
/// (accelerometer, gyro, magnetometer, the pose's frame_times, the fixes' times as placed on the
/// boot clock) follows the trip reader's rule (detail/time_order.hpp, options `time_jump_s`,
/// `max_unconfirmed_jump_s`, `gap_warning_s`): a time that repeats or goes back rejects its row
/// (`time_not_increasing`); a jump of more than 1 s, and an array's first row, wait for the next
/// row: an isolated absurd time is rejected alone as an outlier (`out_of_range`), and a genuine
/// gap is kept (with a `time_gap` warning past 60 s). A gyro row with a non-finite time is
/// rejected and counted (its values are checked where they are used).
///
/// **Streaming** (`stream_comma2k19`, constant memory): every array is read row by row through an
/// npy_reader (npy.hpp: one block of rows in memory; the Fortran-ordered `value` arrays one seek
/// per column per block). The pose is read once for its rejections and the clock offset (a median
/// over its frames, in a detail::spill buffer: exact, constant memory) and, with
/// `attitude_from_global_pose`, once more alongside the IMU; the gyro is read alongside the
/// accelerometer, row for row when both share a clock (checked by a first pass over the two `t`
/// arrays) or through the bracket of two gyro rows around each accelerometer time; the GNSS
/// arrays are read twice (the clock offset is a median over the fixes, then the fixes). Samples
/// go to a trip_sink as they are made; the imu.csv columns are declared from the arrays present,
/// gps.csv gets alt, speed and course. `import_comma2k19` is this with a trip_collector; results
/// are identical to the former whole-array import.
#pragma once

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "autocal/frames.hpp"
#include "autocal/io/detail/spill.hpp"
#include "autocal/io/error.hpp"
#include "autocal/io/npy.hpp"
#include "autocal/io/progress.hpp"
#include "autocal/io/trip.hpp"
#include "autocal/samples.hpp"
#include "autocal/units.hpp"

namespace autocal::io {

namespace comma2k19 {

/// v_S = device_to_phone() * v_D for D = [forward, right, down]: x_S = -down, y_S = -right,
/// z_S = -forward (rows are the phone axes in device coordinates).
[[nodiscard]] inline mat3<double> device_to_phone() {
  mat3<double> m;
  m << 0, 0, -1,  //
      0, -1, 0,   //
      -1, 0, 0;
  return m;
}

/// Which time a GNSS fix gets.
enum class gnss_time {
  fix_time,  ///< the fix's own UNIX time mapped onto the boot clock (latency corrected)
  log_time,  ///< the time the message was logged (about 0.2 s late)
};

/// How the GNSS fixes were put on the IMU clock.
enum class gnss_clock_source {
  none,              ///< no GNSS in the segment
  global_pose,       ///< fix time + offset from global_pose's GPS times
  log_arrival,       ///< fix time + median log-time offset (no latency correction)
  log_time,          ///< log times as they are
};

/// Importer settings.
struct import_options {
  gnss_time gnss = gnss_time::fix_time;
  /// Fill imu_sample::attitude from global_pose (phone -> ENU).
  bool attitude_from_global_pose = false;
  /// Import the magnetometer (see the caveat in the file comment).
  bool magnetometer = true;
  /// Use `gyro_uncalibrated` instead of `gyro`.
  bool uncalibrated_gyro = false;
  /// Accepted range of the GNSS latency implied by the global_pose offset (s).
  double min_latency_s = -0.05;
  double max_latency_s = 1.0;
  /// A gap between consecutive rows of one array longer than this gives a warning (s).
  double gap_warning_s = 60.0;
  /// A forward time step longer than this (s), and the first row of an array, wait for the next
  /// row to confirm them (the trip reader's rule, detail/time_order.hpp).
  double time_jump_s = 1.0;
  /// A jump still unconfirmed at the end of an array is kept when at most this long (s).
  double max_unconfirmed_jump_s = 86400.0;
};

/// The imported trip and how its clock was set.
struct import_result {
  trip_data trip;
  gnss_clock_source clock = gnss_clock_source::none;
  /// t_boot = t_unix + offset (s), for the fix-time sources.
  double gnss_clock_offset_s = 0.0;
  /// Median delay of the log time after the fix time (s); NaN when unknown.
  double gnss_latency_s = std::numeric_limits<double>::quiet_NaN();
};

namespace detail {

/// UTC (UNIX seconds) from GPS week and time of week (leap seconds up to 2017-01-01).
[[nodiscard]] inline double gps_to_unix(double week, double tow) {
  static constexpr double leaps[] = {362793600,  394329600,  425865600,  489024000,  567993600,  631152000,
                                     662688000,  709948800,  741484800,  773020800,  820454400,  867715200,
                                     915148800,  1136073600, 1230768000, 1341100800, 1435708800, 1483228800};
  const double gps_on_unix_scale = 315964800.0 + week * 604800.0 + tow;
  double leap = 0.0;
  for (double l : leaps)
    if (gps_on_unix_scale - (leap + 1.0) >= l) leap += 1.0;
  return gps_on_unix_scale - leap;
}

/// Rotation ECEF -> East-North-Up at an ECEF position (WGS84 geodetic latitude).
[[nodiscard]] inline mat3<double> enu_from_ecef(const vec3<double>& p) {
  constexpr double a = 6378137.0;
  constexpr double f = 1.0 / 298.257223563;
  constexpr double e2 = f * (2.0 - f);
  const double lon = std::atan2(p.y(), p.x());
  const double rho = std::hypot(p.x(), p.y());
  double lat = std::atan2(p.z(), rho * (1.0 - e2));
  for (int k = 0; k < 5; ++k) {
    const double s = std::sin(lat);
    const double n = a / std::sqrt(1.0 - e2 * s * s);
    const double c = std::cos(lat);
    const double h = std::abs(c) > 1e-12 ? rho / c - n : std::abs(p.z()) - n * (1.0 - e2);
    lat = std::atan2(p.z(), rho * (1.0 - e2 * n / (n + h)));
  }
  const double sl = std::sin(lat), cl = std::cos(lat), so = std::sin(lon), co = std::cos(lon);
  mat3<double> r;
  r << -so, co, 0.0,  //
      -sl * co, -sl * so, cl,  //
      cl * co, cl * so, sl;
  return r;
}

[[nodiscard]] inline bool path_exists(const std::filesystem::path& p) {
  std::error_code ec;
  return std::filesystem::exists(p, ec) && !ec;
}

/// Rows and columns of an array as npy_array counts them (a 1-D array of n is n x 1).
[[nodiscard]] inline std::string shape_text(const npy_reader& r) {
  const std::size_t nd = r.ndim();
  const std::uint64_t rows = nd >= 1 ? r.header().shape[0] : 1;
  const std::uint64_t cols = nd == 2 ? r.header().shape[1] : 1;
  return std::to_string(rows) + "x" + std::to_string(cols);
}

/// A `t` array (n x 1), opened for reading row by row.
[[nodiscard]] inline npy_reader open_times(const std::filesystem::path& file, read_progress* progress) {
  npy_reader r(file);
  if (r.ndim() == 0 || (r.ndim() == 2 && r.header().shape[1] != 1))
    throw io_error(file.string(), 0, 0, "expected a 1-D time array, found " + shape_text(r));
  r.count_into(progress);
  return r;
}

/// A `value` array with `rows` rows and at least `min_cols` columns, opened for reading row by row.
[[nodiscard]] inline npy_reader open_values(const std::filesystem::path& file, std::size_t rows, std::size_t min_cols,
                                            read_progress* progress) {
  npy_reader r(file);
  const std::uint64_t n = r.ndim() >= 1 ? r.header().shape[0] : 1;
  const std::uint64_t c = r.ndim() == 2 ? r.header().shape[1] : 1;
  if (n != rows || c < min_cols || r.ndim() != 2)
    throw io_error(file.string(), 0, 0,
                   "shape " + shape_text(r) + ", expected " + std::to_string(rows) + "x" + std::to_string(min_cols) +
                       " (as many rows as its t array)");
  r.count_into(progress);
  return r;
}

/// The number of rows of a `t` array (its length).
[[nodiscard]] inline std::size_t length(const npy_reader& t) {
  return t.ndim() >= 1 ? static_cast<std::size_t>(t.header().shape[0]) : 1;
}

/// Counted rejection of array row r (0-based).
inline void reject_row(diagnostics* sink, const std::filesystem::path& file, std::size_t r, std::size_t c, issue k,
                       const std::string& msg) {
  if (sink != nullptr) sink->report(k, file.string(), r + 1, c + 1, msg);
}

/// First non-finite column of a row among [0, n), or n.
[[nodiscard]] inline std::size_t non_finite_column(const double* row, std::size_t n) {
  for (std::size_t c = 0; c < n; ++c)
    if (!std::isfinite(row[c])) return c;
  return n;
}

/// One valid frame of the fused pose.
struct pose_frame {
  double t = 0.0;
  Eigen::Quaterniond q_ecef_device = Eigen::Quaterniond::Identity();
  vec3<double> position_ecef = vec3<double>::Zero();
  double gps_unix = std::numeric_limits<double>::quiet_NaN();  ///< UTC of the frame, NaN when unknown
};

/// The fused pose's valid frames, read row by row from global_pose (frame_times and, when present,
/// frame_orientations + frame_positions and frame_gps_times, in lockstep), in the time order of
/// frame_times (detail/time_order.hpp). Invalid frames are reported to `sink` (when not null) and
/// skipped.
class pose_source {
 public:
  /// Opens the arrays (shape errors are fatal, in this order); `gps_times`: read frame_gps_times too.
  pose_source(const std::filesystem::path& dir, diagnostics* sink, bool gps_times, read_progress* progress,
              const io::detail::time_order_options& rule)
      : ft_(dir / "frame_times"), fo_(dir / "frame_orientations"), fp_(dir / "frame_positions"),
        fg_(dir / "frame_gps_times"), sink_(sink), report_(sink, ft_.string(), ""), order_(rule) {
    t_.emplace(open_times(ft_, progress));
    const std::size_t n = length(*t_);
    have_q_ = path_exists(fo_) && path_exists(fp_);
    if (have_q_) {
      q_.emplace(open_values(fo_, n, 4, progress));
      x_.emplace(open_values(fp_, n, 3, progress));
    }
    if (gps_times && path_exists(fg_)) g_.emplace(open_values(fg_, n, 2, progress));
  }

  /// Whether the pose has orientations (and positions).
  [[nodiscard]] bool has_orientation() const noexcept { return have_q_; }

  /// The next valid frame; false at the end.
  bool next(pose_frame& f) { return order_.next(report_, row_, f, [this] { return read_row(); }); }

 private:
  /// Reads the next frame that passes every check but the time order into row_.
  bool read_row() {
    while (const double* tp = t_->next()) {
      const std::size_t i = t_->position() - 1;
      const double* q = q_ ? q_->next() : nullptr;
      const double* x = x_ ? x_->next() : nullptr;
      const double* g = g_ ? g_->next() : nullptr;
      const double t = *tp;
      if (!std::isfinite(t)) {
        reject_row(sink_, ft_, i, 0, issue::non_finite, "pose frame time not finite");
        continue;
      }
      Eigen::Quaterniond qi = Eigen::Quaterniond::Identity();
      vec3<double> xi = vec3<double>::Zero();
      if (have_q_) {
        if (non_finite_column(q, 4) < 4 || non_finite_column(x, 3) < 3) {
          reject_row(sink_, fo_, i, 0, issue::non_finite, "pose frame with a non-finite orientation or position");
          continue;
        }
        qi = Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
        const double n = qi.norm();
        if (std::abs(n - 1.0) > 1e-3) {
          reject_row(sink_, fo_, i, 0, issue::out_of_range, "pose quaternion not unit length");
          continue;
        }
        qi.normalize();
        xi = vec3<double>(x[0], x[1], x[2]);
      }
      double utc = std::numeric_limits<double>::quiet_NaN();
      if (g != nullptr && std::isfinite(g[0]) && std::isfinite(g[1]) && g[0] > 0.0 && g[1] >= 0.0 &&
          g[1] < 604800.0 + 1.0)
        utc = gps_to_unix(g[0], g[1]);
      pose_frame& f = row_.sample;
      f.t = t;
      f.q_ecef_device = qi;
      f.position_ecef = xi;
      f.gps_unix = utc;
      row_.t = t;
      row_.line = i + 1;
      row_.column = 1;
      return true;
    }
    return false;
  }

  std::filesystem::path ft_, fo_, fp_, fg_;
  diagnostics* sink_;
  std::optional<npy_reader> t_, q_, x_, g_;
  bool have_q_ = false;
  io::detail::stream_reporter report_;
  io::detail::time_order<pose_frame> order_;
  io::detail::held_row<pose_frame> row_{};
};

/// One gyro row: time, rate (device axes), 0-based row.
struct gyro_row {
  double t = 0.0;
  vec3<double> w = vec3<double>::Zero();
  std::size_t index = 0;
};

/// The gyro arrays row by row, in lockstep, in the time order of `t` (detail/time_order.hpp; a
/// non-finite time rejects the row; its values are checked where they are used).
class gyro_source {
 public:
  gyro_source(npy_reader& t, npy_reader& v, const std::filesystem::path& t_file, diagnostics& sink,
              const io::detail::time_order_options& rule)
      : t_(&t), v_(&v), t_file_(t_file), sink_(&sink), report_(&sink, t_file.string(), ""), order_(rule) {}
  bool next(gyro_row& r) { return order_.next(report_, row_, r, [this] { return read_row(); }); }

 private:
  bool read_row() {
    for (;;) {
      const double* t = t_->next();
      const double* v = v_->next();
      if (t == nullptr || v == nullptr) return false;
      const std::size_t i = t_->position() - 1;
      if (!std::isfinite(*t)) {
        reject_row(sink_, t_file_, i, 0, issue::non_finite, "non-finite gyro time");
        continue;
      }
      row_.sample.t = *t;
      row_.sample.w = vec3<double>(v[0], v[1], v[2]);
      row_.sample.index = i;
      row_.t = *t;
      row_.line = i + 1;
      row_.column = 1;
      return true;
    }
  }

  npy_reader* t_;
  npy_reader* v_;
  std::filesystem::path t_file_;
  diagnostics* sink_;
  io::detail::stream_reporter report_;
  io::detail::time_order<gyro_row> order_;
  io::detail::held_row<gyro_row> row_{};
};

/// An accelerometer row waiting for its time-order decision: the force (device axes), the gyro
/// row read in lockstep when both share a clock, and its 0-based row.
struct accel_row {
  vec3<double> f = vec3<double>::Zero();
  vec3<double> w = vec3<double>::Zero();
  std::size_t index = 0;
};

/// The record at a cursor and the one after it, over a source read once: `advance(t)` moves on
/// while the next record's time is not after t (`!(next.t > t)`, as the index loops over whole
/// arrays did), so that (first, second) bracket t when both exist.
template <class Rec, class Source>
class bracket {
 public:
  explicit bracket(Source& source) : source_(&source) {
    have0_ = source_->next(r0_);
    if (have0_) have1_ = source_->next(r1_);
  }
  bracket(const bracket&) = delete;
  bracket& operator=(const bracket&) = delete;
  void advance(double t) {
    while (have1_ && !(r1_.t > t)) {
      r0_ = r1_;
      have1_ = source_->next(r1_);
    }
  }
  [[nodiscard]] bool pair() const noexcept { return have0_ && have1_; }
  [[nodiscard]] const Rec& first() const noexcept { return r0_; }
  [[nodiscard]] const Rec& second() const noexcept { return r1_; }

 private:
  Source* source_;
  bool have0_ = false, have1_ = false;
  Rec r0_{}, r1_{};
};

}  // namespace detail
}  // namespace comma2k19

/// Streams a comma2k19 segment directory (the folder holding `processed_log/`) into `out` in
/// constant memory (see the file comment). The result's `trip` holds the stats and warnings, no
/// samples. `progress` gets the bytes read of the arrays' total size (the arrays read twice
/// scaled into one pass). Throws io_error when the accelerometer arrays are missing or
/// malformed, or when no IMU row is usable.
[[nodiscard]] inline comma2k19::import_result stream_comma2k19(const std::filesystem::path& segment, trip_sink& out,
                                                               const comma2k19::import_options& options = {},
                                                               const progress_callback& progress = {}) {
  namespace c2 = comma2k19;
  namespace cd = comma2k19::detail;
  c2::import_result result;
  trip_data& trip = result.trip;
  diagnostics& sink = trip.warnings;
  std::error_code ec;
  if (!std::filesystem::is_directory(segment, ec))
    throw io_error(segment.string(), 0, 0, "not a comma2k19 segment directory");
  const std::filesystem::path log = segment / "processed_log";
  const std::filesystem::path acc_dir = log / "IMU" / "accelerometer";
  if (!cd::path_exists(acc_dir / "t") || !cd::path_exists(acc_dir / "value"))
    throw io_error((acc_dir / "value").string(), 0, 0,
                   "missing: a comma2k19 segment needs processed_log/IMU/accelerometer/{t,value}");
  const mat3<double> m = c2::device_to_phone();
  const io::detail::time_order_options rule = io::detail::importer_time_rule(options);
  const std::filesystem::path pose_dir = segment / "global_pose";
  const std::filesystem::path gyro_dir = log / "IMU" / (options.uncalibrated_gyro ? "gyro_uncalibrated" : "gyro");
  const std::filesystem::path gnss_dir = log / "GNSS" / "live_gnss_ublox";
  const std::filesystem::path mag_dir = log / "IMU" / "magnetometer";
  const bool have_pose = cd::path_exists(pose_dir / "frame_times");
  const bool have_gyro = cd::path_exists(gyro_dir / "t") && cd::path_exists(gyro_dir / "value");
  const bool have_gnss = cd::path_exists(gnss_dir / "t") && cd::path_exists(gnss_dir / "value");
  const bool have_mag = options.magnetometer && cd::path_exists(mag_dir / "t") && cd::path_exists(mag_dir / "value");

  // Progress: the input is the arrays read; the work counts the ones read twice twice.
  std::uint64_t input = 0, work = 0;
  auto add = [&](const std::filesystem::path& p, int times) {
    const std::uint64_t n = io::detail::file_size_or_zero(p);
    input += n;
    work += n * static_cast<std::uint64_t>(times);
  };
  if (have_pose) {
    const int again = options.attitude_from_global_pose ? 2 : 1;
    add(pose_dir / "frame_times", again);
    for (const char* f : {"frame_orientations", "frame_positions"})
      if (cd::path_exists(pose_dir / f)) add(pose_dir / f, again);
    if (cd::path_exists(pose_dir / "frame_gps_times")) add(pose_dir / "frame_gps_times", 1);
  }
  add(acc_dir / "t", have_gyro ? 2 : 1);
  add(acc_dir / "value", 1);
  if (have_gyro) {
    add(gyro_dir / "t", 2);
    add(gyro_dir / "value", 1);
  }
  if (have_gnss) {
    add(gnss_dir / "t", 2);
    add(gnss_dir / "value", 2);
  }
  if (have_mag) {
    add(mag_dir / "t", 1);
    add(mag_dir / "value", 1);
  }
  read_progress meter(progress, input, work);

  // Pose (optional): its rejections, the GNSS clock offset, and whether it gives an attitude.
  bool pose_orientation = false;
  io::detail::spill<double> pose_offsets;
  if (have_pose) {
    cd::pose_source pose(pose_dir, &sink, true, &meter, rule);
    cd::pose_frame f;
    std::size_t valid = 0;
    while (pose.next(f)) {
      ++valid;
      if (std::isfinite(f.gps_unix)) pose_offsets.push(f.t - f.gps_unix);
    }
    pose_orientation = pose.has_orientation() && valid > 0;
  }
  const bool attitude = options.attitude_from_global_pose && pose_orientation;

  // IMU.
  counting_sink counted(out);
  {
    npy_reader at = cd::open_times(acc_dir / "t", &meter);
    const std::size_t n = cd::length(at);
    npy_reader av = cd::open_values(acc_dir / "value", n, 3, &meter);
    std::optional<npy_reader> gt, gv;
    if (have_gyro) {
      gt.emplace(cd::open_times(gyro_dir / "t", &meter));
      gv.emplace(cd::open_values(gyro_dir / "value", cd::length(*gt), 3, &meter));
    } else {
      sink.report(issue::note, gyro_dir.string(), 0, 0, "no gyro arrays: IMU samples without angular rate");
    }
    // The gyro on the accelerometer's clock (same length, times within 1 ns): row for row.
    bool same_clock = gt && cd::length(*gt) > 0 && cd::length(*gt) == n;
    if (same_clock) {
      npy_reader a2 = cd::open_times(acc_dir / "t", &meter);
      npy_reader g2 = cd::open_times(gyro_dir / "t", &meter);
      for (const double *x = a2.next(), *y = g2.next(); same_clock && x != nullptr && y != nullptr;
           x = a2.next(), y = g2.next())
        same_clock = std::abs(*y - *x) <= 1e-9;
    }
    counted.declare(imu_columns{have_gyro && cd::length(*gt) > 0, attitude});
    std::optional<cd::gyro_source> gyro_src;
    std::optional<cd::bracket<cd::gyro_row, cd::gyro_source>> gyro;
    if (gt && cd::length(*gt) > 0 && !same_clock) {
      gyro_src.emplace(*gt, *gv, gyro_dir / "t", sink, rule);
      gyro.emplace(*gyro_src);
    }
    std::optional<cd::pose_source> pose_src;
    std::optional<cd::bracket<cd::pose_frame, cd::pose_source>> pose;
    if (attitude) {
      pose_src.emplace(pose_dir, nullptr, false, &meter, rule);
      pose.emplace(*pose_src);
    }

    const Eigen::Quaterniond q_device_phone(m.transpose());
    std::size_t rejected_imu = 0;
    // An accelerometer row accepted by the time order: the gyro and pose looked up at its time.
    auto take = [&](const io::detail::held_row<cd::accel_row>& r) {
      const double t = r.t;
      imu_sample s;
      s.t = t * units::seconds;
      const vec3<double> f_s = m * r.sample.f;
      s.specific_force = acceleration3::from_si(f_s);
      if (gt && cd::length(*gt) > 0) {
        vec3<double> w_d = vec3<double>::Zero();
        bool have = false;
        std::size_t row = r.sample.index;
        if (same_clock) {
          w_d = r.sample.w;
          have = true;
        } else {
          gyro->advance(t);
          row = gyro->first().index;
          const cd::gyro_row& g0 = gyro->first();
          if (gyro->pair() && g0.t <= t && gyro->second().t - g0.t <= 0.05 && gyro->second().t > g0.t) {
            const double u = (t - g0.t) / (gyro->second().t - g0.t);
            w_d = (1.0 - u) * g0.w + u * gyro->second().w;
            have = true;
          }
        }
        if (have && !w_d.allFinite()) {
          ++rejected_imu;
          cd::reject_row(&sink, gyro_dir / "value", row, 0, issue::non_finite, "non-finite gyro sample");
          return;
        }
        if (have) {
          const vec3<double> w_s = m * w_d;
          s.angular_rate = angular_velocity3::from_si(w_s);
        }
      }
      if (pose) {
        pose->advance(t);
        const cd::pose_frame& p0 = pose->first();
        if (pose->pair() && p0.t <= t && pose->second().t - p0.t <= 0.2) {
          const double u = (t - p0.t) / (pose->second().t - p0.t);
          const Eigen::Quaterniond q_ecef_dev = p0.q_ecef_device.slerp(u, pose->second().q_ecef_device);
          const mat3<double> r_enu_ecef = cd::enu_from_ecef(p0.position_ecef);
          Eigen::Quaterniond q = Eigen::Quaterniond(r_enu_ecef) * q_ecef_dev * q_device_phone;
          q.normalize();
          s.attitude = q;
        }
      }
      counted.imu(s);
    };
    io::detail::stream_reporter acc_report(&sink, (acc_dir / "t").string(), "");
    io::detail::time_order<cd::accel_row> order(rule);
    io::detail::held_row<cd::accel_row> in{};
    for (std::size_t i = 0; i < n; ++i) {
      const double t = *at.next();
      const double* a = av.next();
      const double* g_same = same_clock ? gv->next() : nullptr;
      const std::size_t bad = cd::non_finite_column(a, 3);
      if (!std::isfinite(t) || bad < 3) {
        ++rejected_imu;
        cd::reject_row(&sink, std::isfinite(t) ? acc_dir / "value" : acc_dir / "t", i, std::isfinite(t) ? bad : 0,
                       issue::non_finite, "non-finite accelerometer sample");
        continue;
      }
      in.sample.f = vec3<double>(a[0], a[1], a[2]);
      if (g_same != nullptr) in.sample.w = vec3<double>(g_same[0], g_same[1], g_same[2]);
      in.sample.index = i;
      in.t = t;
      in.line = i + 1;
      in.column = 1;
      order.push(acc_report, in, take);
    }
    order.finish(acc_report, take);
    rejected_imu += acc_report.rejected();
    if (counted.stats().imu_samples == 0 && rejected_imu > 0)
      throw io_error((acc_dir / "value").string(), 0, 0,
                     "no usable row: all " + std::to_string(rejected_imu) + " accelerometer samples were rejected");
  }

  // GNSS.
  if (have_gnss) {
    npy_reader lt = cd::open_times(gnss_dir / "t", &meter);
    npy_reader lv = cd::open_values(gnss_dir / "value", cd::length(lt), 6, &meter);
    const std::filesystem::path value_file = gnss_dir / "value";
    counted.declare(gps_columns{true, true, true, false});
    // Offsets t_boot - t_unix.
    io::detail::spill<double> log_offsets;
    for (const double *t = lt.next(), *v = lv.next(); t != nullptr && v != nullptr; t = lt.next(), v = lv.next())
      if (std::isfinite(*t) && std::isfinite(v[3]) && v[3] > 0.0) log_offsets.push(*t - v[3] / 1000.0);
    const double log_offset = io::detail::exact_median(log_offsets);
    const double pose_offset = io::detail::exact_median(pose_offsets);
    if (options.gnss == c2::gnss_time::log_time) {
      result.clock = c2::gnss_clock_source::log_time;
      if (std::isfinite(pose_offset) && std::isfinite(log_offset)) result.gnss_latency_s = log_offset - pose_offset;
    } else if (std::isfinite(pose_offset) && std::isfinite(log_offset) &&
               log_offset - pose_offset >= options.min_latency_s && log_offset - pose_offset <= options.max_latency_s) {
      result.clock = c2::gnss_clock_source::global_pose;
      result.gnss_clock_offset_s = pose_offset;
      result.gnss_latency_s = log_offset - pose_offset;
    } else {
      result.clock = c2::gnss_clock_source::log_arrival;
      result.gnss_clock_offset_s = std::isfinite(log_offset) ? log_offset : 0.0;
      sink.report(issue::note, value_file.string(), 0, 0,
                  std::isfinite(pose_offset)
                      ? "global_pose GPS times imply a GNSS latency of " +
                            io::detail::short_number(log_offset - pose_offset) +
                            " s, implausible: fixes placed by their log times (latency not corrected)"
                      : "no global_pose GPS times: fixes placed by their log times (latency not corrected)");
    }
    lt.rewind();
    lv.rewind();
    // The fixes in the time order of the times they get (fix time, or log time).
    const bool log_time = result.clock == c2::gnss_clock_source::log_time;
    io::detail::stream_reporter fix_report(&sink, log_time ? (gnss_dir / "t").string() : value_file.string(),
                                           log_time ? "" : "fix time on the boot clock: ");
    io::detail::time_order<gps_fix> fix_order(rule);
    io::detail::held_row<gps_fix> fix_in{};
    auto take_fix = [&](const io::detail::held_row<gps_fix>& h) { counted.gps(h.sample); };
    for (std::size_t i = 0; i < cd::length(lt); ++i) {
      const double ti = *lt.next();
      const double* v = lv.next();
      const std::size_t bad = cd::non_finite_column(v, 6);
      if (bad < 6 || !std::isfinite(ti)) {
        cd::reject_row(&sink, bad < 6 ? value_file : gnss_dir / "t", i, bad < 6 ? bad : 0, issue::non_finite,
                       "non-finite GNSS fix");
        continue;
      }
      const double lat = v[0], lon = v[1], speed = v[2], unix_ms = v[3], alt = v[4];
      const double bearing = v[5];
      if (!io::detail::valid_position(lat, lon)) {
        cd::reject_row(&sink, value_file, i, 0, issue::out_of_range, io::detail::invalid_position_message(lat, lon));
        continue;
      }
      double t = ti;
      if (!log_time) {
        if (!(unix_ms > 0.0)) {
          cd::reject_row(&sink, value_file, i, 3, issue::out_of_range, "no fix time");
          continue;
        }
        t = unix_ms / 1000.0 + result.gnss_clock_offset_s;
      }
      gps_fix& f = fix_in.sample;
      f = gps_fix{};
      f.t = t * units::seconds;
      f.latitude = units::radians_of(lat * io::detail::radians_per_degree);
      f.longitude = units::radians_of(lon * io::detail::radians_per_degree);
      f.altitude = alt * units::meters;
      if (speed >= 0.0)
        f.speed = speed * units::meters_per_second;
      else
        sink.report(issue::optional_value_dropped, value_file.string(), i + 1, 3, "negative speed dropped");
      f.course = io::detail::course_of_degrees(bearing);
      fix_in.t = t;
      fix_in.line = i + 1;
      fix_in.column = log_time ? 1 : 4;
      fix_order.push(fix_report, fix_in, take_fix);
    }
    fix_order.finish(fix_report, take_fix);
  }

  // Magnetometer.
  if (have_mag) {
    npy_reader mt = cd::open_times(mag_dir / "t", &meter);
    npy_reader mv = cd::open_values(mag_dir / "value", cd::length(mt), 3, &meter);
    io::detail::stream_reporter mag_report(&sink, (mag_dir / "t").string(), "");
    io::detail::time_order<magnetometer_sample> mag_order(rule);
    io::detail::held_row<magnetometer_sample> mag_in{};
    auto take_mag = [&](const io::detail::held_row<magnetometer_sample>& h) { counted.mag(h.sample); };
    for (std::size_t i = 0; i < cd::length(mt); ++i) {
      const double ti = *mt.next();
      const double* v = mv.next();
      const std::size_t bad = cd::non_finite_column(v, 3);
      if (bad < 3 || !std::isfinite(ti)) {
        cd::reject_row(&sink, bad < 3 ? mag_dir / "value" : mag_dir / "t", i, bad < 3 ? bad : 0, issue::non_finite,
                       "non-finite magnetometer sample");
        continue;
      }
      const vec3<double> b_d(v[0], v[1], v[2]);
      const vec3<double> b_s = m * b_d * io::detail::tesla_per_microtesla;
      mag_in.sample.t = ti * units::seconds;
      mag_in.sample.field = magnetic_field3::from_si(b_s);
      mag_in.t = ti;
      mag_in.line = i + 1;
      mag_in.column = 1;
      mag_order.push(mag_report, mag_in, take_mag);
    }
    mag_order.finish(mag_report, take_mag);
  }

  trip.stats = counted.stats();
  trip.stats.rejected_rows = sink.rejected_rows();
  meter.finish();
  return result;
}

/// Imports a comma2k19 segment directory (the folder holding `processed_log/`) into memory
/// (stream_comma2k19 into a trip_collector). Throws io_error when the accelerometer arrays are
/// missing or malformed, or when no IMU row is usable.
[[nodiscard]] inline comma2k19::import_result import_comma2k19(const std::filesystem::path& segment,
                                                               const comma2k19::import_options& options = {}) {
  return collect_import([&](trip_sink& out) { return stream_comma2k19(segment, out, options); });
}

}  // namespace autocal::io
