// The autocal tool's commands (header of the examples/cli program, not of the library).
#pragma once

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <autocal/autocal.hpp>
#include <autocal/geodesy/geodesic.hpp>
#include <autocal/io/calibration_json.hpp>
#include <autocal/io/comma2k19.hpp>
#include <autocal/io/formats.hpp>
#include <autocal/io/trip.hpp>
#include <autocal/pose.hpp>

namespace cli {

namespace ac = autocal;
namespace fs = std::filesystem;

struct calibrate_options {
  std::string trip_dir;
  std::string config;  // empty: the default
  bool json = false;
  std::string pose_out;
  std::string save;    // write the calibration here (docs/persistence.md)
  std::string resume;  // start from the calibration saved here
};

/// The vehicle's heading from GNSS: course over ground when the fix has one and the vehicle
/// moves, else the geodesic bearing from the previous fix used, once it is `min_distance` away.
class heading_tracker {
 public:
  std::optional<double> update(const ac::gps_fix& fix) {
    if (fix.course && fix.speed && fix.speed->value() > 2.0 && std::isfinite(fix.course->value())) {
      anchor_ = fix;
      return fix.course->value();
    }
    if (!anchor_) {
      anchor_ = fix;
      return std::nullopt;
    }
    const std::optional<ac::units::angle> h =
        ac::geodesy::heading_between(*anchor_, fix, 5.0 * ac::units::meters);
    if (!h) return std::nullopt;
    anchor_ = fix;
    return h->value();
  }

 private:
  std::optional<ac::gps_fix> anchor_;
};

/// Progress on stderr, only when it is a terminal: samples and trip time for `calibrate`
/// (`tick`), bytes read of the input's size, percent and rate for `convert` (`bytes`, redrawn at
/// most every 0.2 s). The line is ended by `end()` or at destruction.
class progress {
 public:
  progress() : enabled_(isatty(2) != 0), start_(std::chrono::steady_clock::now()) {}
  [[nodiscard]] bool enabled() const { return enabled_; }
  void tick(double t, std::size_t samples) {
    if (!enabled_ || (samples & 0xFFFF) != 0) return;
    std::fprintf(stderr, "\r%zu samples, trip time %.0f s, %.1f s", samples, t, wall());
    shown_ = true;
  }
  void bytes(std::uint64_t done, std::uint64_t total) {
    if (!enabled_) return;
    const double w = wall();
    if (done < total && w - drawn_at_ < 0.2) return;
    drawn_at_ = w;
    const double mb = 1e-6 * static_cast<double>(done);
    const double percent = total > 0 ? 100.0 * static_cast<double>(done) / static_cast<double>(total) : 100.0;
    std::fprintf(stderr, "\rautocal convert: %.1f of %.1f MB read (%3.0f%%), %.1f MB/s   ", mb,
                 1e-6 * static_cast<double>(total), percent, w > 0 ? mb / w : 0.0);
    shown_ = true;
  }
  void end() {
    if (shown_) std::fputs("\n", stderr);
    shown_ = false;
  }
  ~progress() { end(); }
  progress(const progress&) = delete;
  progress& operator=(const progress&) = delete;

 private:
  [[nodiscard]] double wall() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }
  bool enabled_;
  bool shown_ = false;
  double drawn_at_ = -1.0;
  std::chrono::steady_clock::time_point start_;
};

/// Whether an estimator can say that its fallback speaks (with_fallback's `using_fallback`).
template <class E, class = void>
struct reports_fallback : std::false_type {};
template <class E>
struct reports_fallback<E, std::void_t<decltype(std::declval<const E&>().using_fallback())>> : std::true_type {};

template <class Config>
int calibrate_with(const calibrate_options& o, const char* config_name) {
  ac::io::diagnostics sink;
  ac::calibrator<Config> cal;
  // --resume: a bad state file stops here, before any driving is read (file:line:column).
  std::vector<std::string> resume_warnings;
  if (!o.resume.empty()) {
    const ac::saved_calibration saved = ac::persistence::read_saved_calibration(o.resume);
    if (!saved.configuration.empty() && saved.configuration != config_name)
      resume_warnings.push_back(o.resume + ": saved with configuration '" + saved.configuration +
                                "', resumed with '" + config_name + "'");
    cal.resume(saved);
  }
  std::ofstream pose;
  if (!o.pose_out.empty()) {
    pose.open(o.pose_out);
    if (!pose) throw ac::io::io_error(o.pose_out, 0, 0, "cannot open for writing");
    pose << "t,lat,lon,alt,qw,qx,qy,qz\n";
    pose.precision(12);
  }
  heading_tracker heading;
  progress bar;
  std::size_t pose_rows = 0;
  bool attitude_known = false;
  Eigen::Quaterniond phone_to_level = Eigen::Quaterniond::Identity();

  const ac::io::trip_stats stats = ac::io::stream_trip(
      o.trip_dir,
      [&](const ac::imu_sample& s) {
        cal.push(s);
        const auto& trace = cal.last_sample();
        if (trace.attitude_valid) {
          phone_to_level = trace.phone_to_level.template cast<double>();
          attitude_known = true;
        }
        bar.tick(s.t.value(), cal.counters().imu_samples);
      },
      [&](const ac::gps_fix& f) {
        cal.push(f);
        const std::optional<double> h = heading.update(f);
        if (!pose.is_open() || !h || !attitude_known) return;
        const ac::mount_estimate e = cal.estimate();
        if (!e.converged()) return;
        const Eigen::Matrix3d r_vs = e.rotation_vs.toRotationMatrix();
        const Eigen::Quaterniond q = ac::phone_attitude_in_world(phone_to_level, r_vs, *h);
        pose << f.t.value() << ',' << ac::units::in_degrees(f.latitude) << ','
             << ac::units::in_degrees(f.longitude) << ',';
        if (f.altitude) pose << f.altitude->value();
        pose << ',' << q.w() << ',' << q.x() << ',' << q.y() << ',' << q.z() << '\n';
        ++pose_rows;
      },
      [&](const ac::magnetometer_sample&) {}, sink);
  cal.refit();
  const ac::mount_estimate e = cal.estimate();

  std::vector<std::string> warnings = sink.summary();
  warnings.insert(warnings.end(), resume_warnings.begin(), resume_warnings.end());
  if (e.resume.verdict == ac::resume_verdict::rejected)
    warnings.push_back(o.resume + ": saved calibration dropped: " + ac::describe(e.resume));
  // --save: the estimate as reported (saved, combined or live), written whole or not at all.
  std::optional<ac::saved_calibration> to_save;
  if (!o.save.empty()) {
    const double now = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
    to_save = cal.save(config_name, now * ac::units::seconds);
    if (to_save) ac::persistence::write_saved_calibration(o.save, *to_save);
    else warnings.push_back(o.save + ": not written: no calibration to save (no usable sample)");
  }
  const ac::calibration_counters& c = cal.counters();
  if (!e.converged()) {
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "not converged: %zu values from %zu accelerating or braking events so far; the "
                  "estimate needs more driving with accelerating and braking (progress %.0f%%)",
                  static_cast<std::size_t>(e.values_used), e.events, 100 * e.progress);
    warnings.emplace_back(buf);
  }
  if (stats.gps_fixes == 0) warnings.emplace_back("no GNSS fix in the trip: no world heading");
  if constexpr (reports_fallback<typename ac::calibrator<Config>::estimator_type>::value) {
    if (stats.gps_fixes > 0 && e.status != ac::calibration_status::no_data && cal.estimator().using_fallback())
      warnings.emplace_back("the GNSS speeds gave no estimate (none logged, only placeholders, or too few "
                            "usable): calibrated without them, the axis from straight road and its sign from turns");
  }
  if (c.gps_speed_dropped > 0) {
    warnings.emplace_back(std::to_string(c.gps_speed_dropped) +
                          " GNSS fixes read a speed of 0 while their positions moved faster than 5 m/s, or "
                          "after such a one in a log that gave no other speed: taken for a placeholder (no "
                          "speed) and left out of those fixes");
  }
  if (c.rejected_no_attitude > 0) {
    warnings.emplace_back(std::to_string(c.rejected_no_attitude) +
                          " IMU samples had no usable attitude");
  }
  if (c.rejected_out_of_range > 0) {
    warnings.emplace_back(std::to_string(c.rejected_out_of_range) +
                          " IMU samples rejected beyond the calibrator's bounds (a specific force above 32 g "
                          "or a rotation rate above 100 rad/s)");
  }
  if (c.rejected_spike > 0) {
    warnings.emplace_back(std::to_string(c.rejected_spike) +
                          " IMU samples rejected as glitches (a specific force more than a g from the "
                          "samples before it, alone or in a burst under 0.5 s)");
  }
  if (pose.is_open() && pose_rows == 0)
    warnings.emplace_back("pose file: no row (no converged estimate with a GNSS heading)");

  ac::io::trip_summary trip{stats.imu_samples, stats.gps_fixes, stats.duration_s, stats.rejected_rows};
  const std::vector<ac::remount_record> remounts = cal.remounts();
  if (e.remounts > remounts.size())
    warnings.push_back(std::to_string(e.remounts) + " remounts detected; the report lists the latest " +
                       std::to_string(remounts.size()));
  if (o.json) {
    ac::io::report_details details;
    details.samples = c;
    details.gate_members = cal.gate_members();
    details.remounts = remounts;
    std::printf("%s\n", ac::io::calibration_json(e, trip, warnings, config_name, details).c_str());
    return 0;
  }
  std::printf("configuration   %s\n", config_name);
  std::printf("trip            %zu IMU samples, %zu GNSS fixes, %.1f s, %zu rows rejected\n",
              trip.imu_samples, trip.gps_fixes, trip.duration_s, trip.rejected_rows);
  std::printf("status          %s\n", ac::name(e.status));
  if (e.status != ac::calibration_status::no_data && !e.yaw_estimated) {
    std::printf("mount           yaw not yet known, pitch %+.2f deg, roll %+.2f deg (reference %s)\n",
                ac::units::in_degrees(e.pitch), ac::units::in_degrees(e.roll),
                std::string(ac::name(e.reference)).c_str());
    std::printf("up axis         (%+.4f, %+.4f, %+.4f) in phone axes\n", e.up_axis_phone.x(),
                e.up_axis_phone.y(), e.up_axis_phone.z());
  } else if (e.status != ac::calibration_status::no_data) {
    std::printf("mount           yaw %+.2f deg, pitch %+.2f deg, roll %+.2f deg (reference %s)\n",
                ac::units::in_degrees(e.yaw), ac::units::in_degrees(e.pitch),
                ac::units::in_degrees(e.roll), std::string(ac::name(e.reference)).c_str());
    std::printf("forward axis    (%+.4f, %+.4f, %+.4f) in phone axes\n", e.forward_axis_phone.x(),
                e.forward_axis_phone.y(), e.forward_axis_phone.z());
    std::printf("up axis         (%+.4f, %+.4f, %+.4f) in phone axes\n", e.up_axis_phone.x(),
                e.up_axis_phone.y(), e.up_axis_phone.z());
  }
  if (e.converged()) {
    std::printf("sigma (yaw)     %.2f deg from %zu events, %.0f raw yaw values\n",
                ac::units::in_degrees(e.yaw_sigma), e.events, e.values_used);
    if (e.converged_after) std::printf("converged after %.1f s\n", e.converged_after->value());
  }
  std::printf("samples         %zu passed the gate, %zu gated out, %zu at discontinuities, %zu rejected "
              "(time order %zu, non-finite %zu, non-physical %zu, spike %zu, no attitude %zu); %zu GNSS fixes rejected\n",
              c.passed_gate, c.gated_out, c.discontinuities,
              c.rejected_time_order + c.rejected_non_finite + c.rejected_out_of_range + c.rejected_spike +
                  c.rejected_no_attitude,
              c.rejected_time_order, c.rejected_non_finite, c.rejected_out_of_range, c.rejected_spike,
              c.rejected_no_attitude,
              c.gps_rejected);
  if (!e.converged() && e.status != ac::calibration_status::no_data) {
    std::printf("progress        %.0f%% (%zu accelerating or braking events so far)\n", 100 * e.progress, e.events);
    if (e.best_guess_sigma)
      std::printf("best guess      sigma (yaw) %.2f deg, not yet trusted\n", ac::units::in_degrees(*e.best_guess_sigma));
  }
  for (const ac::remount_record& r : remounts) {
    std::printf("remount         at %.1f s (%s", r.after.value(), ac::name(r.cause));
    if (std::isfinite(ac::units::in_degrees(r.tilt))) std::printf(", phone tilted %.1f deg", ac::units::in_degrees(r.tilt));
    std::printf("); old calibration %s", ac::name(r.carry));
    if (r.carried_sigma) std::printf(" (sigma %.2f deg)", ac::units::in_degrees(*r.carried_sigma));
    std::printf("\n");
  }
  if (pose.is_open()) std::printf("pose            %zu rows written to %s\n", pose_rows, o.pose_out.c_str());
  if (e.resumed())
    std::printf("resumed         %s from %s: %s (mount reported: %s)\n", ac::name(e.resume.verdict),
                o.resume.c_str(), ac::describe(e.resume).c_str(), ac::name(e.resume.source));
  if (to_save)
    std::printf("saved           %s (%s, %zu drive%s, %zu events)\n", o.save.c_str(), ac::name(to_save->status),
                to_save->drives, to_save->drives == 1 ? "" : "s", to_save->events);
  for (const std::string& w : warnings) std::printf("warning: %s\n", w.c_str());
  return 0;
}

struct config_entry {
  const char* name;
  int (*run)(const calibrate_options&, const char*);
  const char* description;
};

inline const std::vector<config_entry>& configs() {
  static const std::vector<config_entry> list{
      {"accurate", calibrate_with<ac::configs::accurate>,
       "autocal's most accurate: regression on GNSS acceleration, any mount (default)"},
      {"accurate-float", calibrate_with<ac::configs::accurate_float>, "accurate, in float"},
      {"general", calibrate_with<ac::configs::general>,
       "the paper's pipeline in its general forms for any mount, GNSS speed change against the "
       "180 deg ambiguity"},
      {"paper", calibrate_with<ac::configs::paper>,
       "the paper's exact configuration (Almazan, Bergasa et al., IEEE IV 2013)"},
      {"paper-float", calibrate_with<ac::configs::paper_float>, "the paper's, in float"},
      {"general-float", calibrate_with<ac::configs::general_float>, "general, in float"},
      {"gnss-free", calibrate_with<ac::configs::gnss_free>,
       "no GNSS needed: principal axis of the straight-line force, its sign from turns (the "
       "accurate configuration's fallback)"},
      {"gnss-free-float", calibrate_with<ac::configs::gnss_free_float>, "gnss-free, in float"},
  };
  return list;
}

inline const char* default_config() { return "accurate"; }

inline void list_configs() {
  for (const config_entry& c : configs())
    std::printf("%-14s %s\n", c.name, c.description);
}

inline int calibrate(const calibrate_options& o) {
  const std::string name = o.config.empty() ? default_config() : o.config;
  for (const config_entry& c : configs())
    if (name == c.name) return c.run(o, c.name);
  std::fprintf(stderr, "autocal calibrate: unknown configuration '%s' (see `autocal configs`)\n",
               name.c_str());
  return 2;
}

inline std::string format_names() { return std::string(ac::io::format_names); }

/// `convert [--from FORMAT] IN OUT_DIR`: any supported log to a trip directory. Without --from
/// the format is detected where that is unambiguous.
inline int convert(const std::string& from, const std::string& in, const std::string& out) {
  std::optional<ac::io::log_format> format;
  if (!from.empty()) {
    format = ac::io::parse_format(from);
    if (!format) {
      std::fprintf(stderr, "autocal convert: unknown format '%s' (formats: %s)\n", from.c_str(),
                   format_names().c_str());
      return 2;
    }
  } else {
    format = ac::io::detect_format(in);
    if (!format) {
      std::fprintf(stderr,
                   "autocal convert: cannot tell the format of '%s'; name it with --from (%s)\n",
                   in.c_str(), format_names().c_str());
      return 2;
    }
    std::fprintf(stderr, "autocal convert: %s looks like %s\n", in.c_str(),
                 std::string(ac::io::name(*format)).c_str());
  }
  // Progress on stderr when it is a terminal (the line is ended however the conversion ends).
  progress bar;
  ac::io::progress_callback on_progress;
  if (bar.enabled()) on_progress = [&bar](std::uint64_t done, std::uint64_t total) { bar.bytes(done, total); };

  // Streamed: samples are written as they are read (constant memory); the trip appears under its
  // final names only when complete.
  ac::io::diagnostics sink;
  ac::io::trip_writer writer(out, &sink);
  const ac::io::trip_stats stats = ac::io::stream_log(*format, in, writer, sink, on_progress);
  writer.close();
  bar.end();
  std::printf("wrote %s: %zu IMU samples, %zu GNSS fixes, %zu magnetometer samples, %zu rows rejected\n",
              out.c_str(), writer.imu_written(), writer.gps_written(), writer.mag_written(),
              stats.rejected_rows + writer.rejected());
  for (const std::string& w : sink.summary()) std::printf("warning: %s\n", w.c_str());
  return 0;
}

/// The comma2k19 segment shipped in examples/data.
inline fs::path bundled_comma2k19() {
  const fs::path p = fs::path(AUTOCAL_BUNDLED_DATA_DIR) / "comma2k19-segment";
  return fs::is_directory(p) ? p : fs::path();
}

}  // namespace cli
