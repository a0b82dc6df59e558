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
#include <utility>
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

/// What the report adds beyond the contract when the caller has it (docs/trip-format.md,
/// "What autocal adds"): how every IMU sample and fix was used, and the remounts.
struct report_details {
  /// The calibrator's counters (`samples` object), and the names of the gate members that
  /// `gated_out_by` counts (calibrator::gate_members()).
  std::optional<calibration_counters> samples{};
  std::vector<std::string_view> gate_members{};
  /// The latest remounts (calibrator::remounts(); `remounts` array).
  std::optional<std::vector<remount_record>> remounts{};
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
  /// A member: key, then value.
  template <class V>
  void member(std::string_view k, const V& v) {
    key(k);
    value(v);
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
/// saved_sigma_yaw_deg), and chained (the combination rests on a live best guess not yet
/// converged or accepted: resume_parameters::chain). Unknown figures are null.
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
  w.key("chained");
  w.value(r.chained);
  w.end_object();
}

/// Writes the `samples` object: every IMU sample is in exactly one of rejected_time_order,
/// rejected_non_finite, rejected_out_of_range, rejected_spike, rejected_no_attitude,
/// discontinuities, gated_out and passed_gate; a gate
/// made of members counts its rejections by the first member that failed (gated_out_by).
inline void samples_json(json_writer& w, const calibration_counters& c,
                         const std::vector<std::string_view>& gate_members) {
  w.key("samples");
  w.begin_object();
  const std::pair<std::string_view, std::size_t> fields[] = {
      {"imu_samples", c.imu_samples},
      {"passed_gate", c.passed_gate},
      {"gated_out", c.gated_out},
      {"rejected_time_order", c.rejected_time_order},
      {"rejected_non_finite", c.rejected_non_finite},
      {"rejected_out_of_range", c.rejected_out_of_range},
      {"rejected_spike", c.rejected_spike},
      {"rejected_no_attitude", c.rejected_no_attitude},
      {"discontinuities", c.discontinuities},
      {"gps_fixes", c.gps_fixes},
      {"gps_rejected", c.gps_rejected},
      {"gps_speed_dropped", c.gps_speed_dropped}};
  for (const auto& [k, v] : fields) w.member(k, v);
  w.key("gated_out_by");
  w.begin_object();
  for (std::size_t i = 0; i < gate_members.size() && i < 16; ++i) w.member(gate_members[i], c.gated_out_by[i]);
  w.end_object();
  w.end_object();
}

/// Writes the `remounts` array, oldest first: after_s (trip time since the first sample when
/// the new mount began), cause ("handling", "drift", "outliers"), tilt_deg (how far the phone's
/// up direction moved; null unless handling), carry ("none", "pending", "carried", "rejected":
/// what became of the old calibration) and carried_sigma_yaw_deg (null unless carried or
/// rejected).
inline void remounts_json(json_writer& w, const std::vector<remount_record>& remounts) {
  w.key("remounts");
  w.begin_array();
  for (const remount_record& r : remounts) {
    w.begin_object();
    w.member("after_s", r.after.value());
    w.member("cause", std::string_view(name(r.cause)));
    w.member("tilt_deg", units::in_degrees(r.tilt));
    w.member("carry", std::string_view(name(r.carry)));
    detail::optional_degrees(w, "carried_sigma_yaw_deg", r.carried_sigma);
    w.end_object();
  }
  w.end_array();
}

/// Writes the calibration report. With `converged` false the axes are the best guess (the
/// tilt from gravity is known before the yaw is); consumers must check `converged`, and
/// `yaw_estimated`: false while there is no yaw yet (the axes then hold a yaw of 0). A resumed
/// estimate (`e.resumed()`) adds the `resume` object (resume_json); `details` adds the
/// `samples` object and the `remounts` array when it holds them.
inline std::string calibration_json(const mount_estimate& e, const trip_summary& trip,
                                    const std::vector<std::string>& warnings,
                                    std::string_view configuration = {},
                                    const report_details& details = {}) {
  json_writer w;
  w.begin_object();
  w.key("mount");
  w.begin_object();
  w.key("converged");
  w.value(e.converged());
  w.key("status");
  w.value(std::string_view(name(e.status)));
  w.member("yaw_estimated", e.yaw_estimated);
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
  w.member("events", e.events);
  w.member("progress", e.progress);
  detail::optional_degrees(w, "best_guess_sigma_yaw_deg", e.best_guess_sigma);
  w.member("remounts", e.remounts);
  w.end_object();

  w.key("trip");
  w.begin_object();
  w.member("imu_samples", trip.imu_samples);
  w.member("gps_fixes", trip.gps_fixes);
  w.member("duration_s", trip.duration_s);
  w.member("rejected_rows", trip.rejected_rows);
  w.end_object();

  if (e.resumed()) resume_json(w, e.resume);
  if (details.samples) samples_json(w, *details.samples, details.gate_members);
  if (details.remounts) remounts_json(w, *details.remounts);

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
