/// \file calibration_json.hpp
/// The JSON output contract of `autocal calibrate --json` (docs/trip-format.md, "Output"):
/// one object with `mount`, `trip` and `warnings`. Fields are only ever added, never renamed.
/// A calibrator resumed from a saved calibration adds a `resume` object (docs/persistence.md).
#pragma once

#include <charconv>
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "autocal/estimate.hpp"
#include "autocal/frames.hpp"

namespace autocal::io {

/// Trip-level figures for the `trip` object.
struct trip_summary {
  std::size_t imu_samples = 0;
  std::size_t gps_fixes = 0;
  double duration_s = 0;
  std::size_t rejected_rows = 0;
};

/// A small JSON writer: correct escaping, shortest round-trip numbers, non-finite as null.
class json_writer {
 public:
  void begin_object() { separator(); out_ += '{'; first_ = true; }
  void end_object() { out_ += '}'; first_ = false; }
  void begin_array() { separator(); out_ += '['; first_ = true; }
  void end_array() { out_ += ']'; first_ = false; }
  void key(std::string_view k) {
    separator();
    string_literal(k);
    out_ += ':';
    first_ = true;  // the value follows without a comma
  }
  void value(double v) {
    separator();
    if (!std::isfinite(v)) {
      out_ += "null";
      return;
    }
    char buf[32];
    const std::to_chars_result r = std::to_chars(buf, buf + sizeof buf, v);
    out_.append(buf, r.ptr);
  }
  void value(std::size_t v) {
    separator();
    out_ += std::to_string(v);
  }
  void value(bool v) {
    separator();
    out_ += v ? "true" : "false";
  }
  void value(std::string_view s) {
    separator();
    string_literal(s);
  }
  void null() {
    separator();
    out_ += "null";
  }
  template <class Vector>
  void vector_value(const Vector& v) {
    begin_array();
    for (Eigen::Index i = 0; i < v.size(); ++i) value(static_cast<double>(v(i)));
    end_array();
  }
  [[nodiscard]] const std::string& str() const { return out_; }

 private:
  void separator() {
    if (!first_) out_ += ',';
    first_ = false;
  }
  void string_literal(std::string_view s) {
    out_ += '"';
    for (const char c : s) {
      switch (c) {
        case '"': out_ += "\\\""; break;
        case '\\': out_ += "\\\\"; break;
        case '\n': out_ += "\\n"; break;
        case '\r': out_ += "\\r"; break;
        case '\t': out_ += "\\t"; break;
        default:
          if (static_cast<unsigned char>(c) < 0x20) {
            char buf[8];
            std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(c));
            out_ += buf;
          } else {
            out_ += c;
          }
      }
    }
    out_ += '"';
  }
  std::string out_;
  bool first_ = true;
};

namespace detail {
inline void optional_degrees(json_writer& w, std::string_view key, const std::optional<units::angle>& a) {
  w.key(key);
  if (a) w.value(units::in_degrees(*a));
  else w.null();
}
inline void optional_seconds(json_writer& w, std::string_view key, const std::optional<units::time>& t) {
  w.key(key);
  if (t) w.value(t->value());
  else w.null();
}
}  // namespace detail

/// Writes the `resume` object of a resumed calibrator's estimate (see calibration_json):
/// verdict ("pending", "accepted", "rejected"), reason ("up_direction_changed",
/// "yaw_disagrees", "remount_detected" or null), message (one sentence), reported ("saved",
/// "combined", "live": where the `mount` comes from), the up check (up_checked, up_change_deg,
/// up_limit_deg), the yaw check (yaw_checked, yaw_difference_deg = live - saved,
/// combined_sigma_deg, yaw_limit_deg), accepted_after_s / rejected_after_s (trip time since the
/// first sample), and what the saved calibration rested on (saved_drives, saved_events,
/// saved_sigma_yaw_deg). Unknown figures are null.
inline void resume_json(json_writer& w, const resume_status& r) {
  w.key("resume");
  w.begin_object();
  w.key("verdict");
  w.value(std::string_view(name(r.verdict)));
  w.key("reason");
  if (r.reason != resume_reason::none) w.value(std::string_view(name(r.reason)));
  else w.null();
  w.key("message");
  w.value(std::string_view(describe(r)));
  w.key("reported");
  w.value(std::string_view(name(r.source)));
  w.key("up_checked");
  w.value(r.up_checked);
  detail::optional_degrees(w, "up_change_deg", r.up_change);
  w.key("up_limit_deg");
  w.value(units::in_degrees(r.up_limit));
  w.key("yaw_checked");
  w.value(r.yaw_checked);
  detail::optional_degrees(w, "yaw_difference_deg", r.yaw_difference);
  detail::optional_degrees(w, "combined_sigma_deg", r.combined_sigma);
  detail::optional_degrees(w, "yaw_limit_deg", r.yaw_limit);
  detail::optional_seconds(w, "accepted_after_s", r.accepted_after);
  detail::optional_seconds(w, "rejected_after_s", r.rejected_after);
  w.key("saved_drives");
  w.value(r.saved_drives);
  w.key("saved_events");
  w.value(r.saved_events);
  detail::optional_degrees(w, "saved_sigma_yaw_deg", r.saved_yaw_sigma);
  w.end_object();
}

/// Writes the calibration report. With `converged` false the axes are the best guess (the
/// tilt from gravity is known before the yaw is); consumers must check `converged`. A resumed
/// estimate (`e.resumed()`) adds the `resume` object (resume_json).
inline std::string calibration_json(const mount_estimate& e, const trip_summary& trip,
                                    const std::vector<std::string>& warnings,
                                    std::string_view configuration = {}) {
  json_writer w;
  w.begin_object();
  w.key("mount");
  w.begin_object();
  w.key("converged");
  w.value(e.converged());
  w.key("status");
  w.value(std::string_view(name(e.status)));
  if (e.status != calibration_status::no_data) {
    const Eigen::Quaterniond& q = e.rotation_vs;
    w.key("quaternion_vs");
    w.vector_value(Eigen::Vector4d(q.w(), q.x(), q.y(), q.z()));
    w.key("forward_axis_phone");
    w.vector_value(e.forward_axis_phone);
    w.key("up_axis_phone");
    w.vector_value(e.up_axis_phone);
    w.key("yaw_deg");
    w.value(units::in_degrees(e.yaw));
    w.key("pitch_deg");
    w.value(units::in_degrees(e.pitch));
    w.key("roll_deg");
    w.value(units::in_degrees(e.roll));
  }
  w.key("reference_mount");
  w.value(name(e.reference));
  w.key("sigma_yaw_deg");
  if (e.converged()) w.value(units::in_degrees(e.yaw_sigma));
  else w.null();
  w.key("converged_after_s");
  if (e.converged_after) w.value(e.converged_after->value());
  else w.null();
  w.key("values_used");
  w.value(e.values_used);
  w.key("yaw_spread_deg");
  if (e.converged()) w.value(units::in_degrees(e.yaw_spread));
  else w.null();
  w.end_object();

  w.key("trip");
  w.begin_object();
  w.key("imu_samples");
  w.value(trip.imu_samples);
  w.key("gps_fixes");
  w.value(trip.gps_fixes);
  w.key("duration_s");
  w.value(trip.duration_s);
  w.key("rejected_rows");
  w.value(trip.rejected_rows);
  w.end_object();

  if (e.resumed()) resume_json(w, e.resume);

  if (!configuration.empty()) {
    w.key("configuration");
    w.value(configuration);
  }
  w.key("warnings");
  w.begin_array();
  for (const std::string& s : warnings) w.value(std::string_view(s));
  w.end_array();
  w.end_object();
  return w.str();
}

}  // namespace autocal::io
