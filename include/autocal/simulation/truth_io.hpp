/// \file truth_io.hpp
/// Writing a simulated trip's truth: `truth.csv` (one row per truth sample) and `truth.json`
/// (the mounts, the device profile, the scenario and what was drawn for the trip). The trip's
/// own files (imu.csv, gps.csv, mag.csv) are written by the io layer (io/trip.hpp write_trip).
///
/// truth.csv columns (true clock; numbers are the shortest decimals that read back exactly):
///
/// | column | unit | meaning |
/// |---|---|---|
/// | t | s | time |
/// | lat, lon | deg | WGS84 position of the vehicle's reference point |
/// | alt | m | height above the ellipsoid |
/// | vqw, vqx, vqy, vqz | 1 | vehicle body -> ENU (R_WV, with suspension and vibration) |
/// | speed | m/s | speed along the path |
/// | pqw, pqx, pqy, pqz | 1 | phone -> ENU (R_WS = R_WV R_VS) |
/// | mqw, mqx, mqy, mqz | 1 | mount R_VS (phone -> vehicle) |
/// | handling | 0/1 | the phone is in the hand (remount) |
/// | heading | deg | direction of travel, clockwise from true north, [0, 360) |
/// | long_acc, lat_acc | m/s^2 | dv/dt; centripetal v^2 kappa (+ left) |
/// | grade | 1 | rise over run |
/// | bank, susp_pitch, susp_roll | deg | road bank (left side up); body pitch (nose up) and roll (left side up) on the suspension |
///
/// Quaternions are Hamilton, scalar first, v_to = q v_from q*.
#pragma once

#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <system_error>

#include <Eigen/Geometry>

#include "autocal/frames.hpp"
#include "autocal/io/error.hpp"
#include "autocal/simulation/simulator.hpp"

namespace autocal::simulation {

namespace detail {

/// Shortest decimal that reads back as the same double.
inline void append_double(std::string& out, double v) {
  char buf[64];
  const std::to_chars_result r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

/// A file written in one go; throws io_error naming the file on failure.
inline void write_file(const std::filesystem::path& file, const std::string& text) {
  std::FILE* f = std::fopen(file.string().c_str(), "wb");
  if (f == nullptr) throw io::io_error(file.string(), 0, 0, "cannot create");
  const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  const bool closed = std::fclose(f) == 0;
  if (!ok || !closed) throw io::io_error(file.string(), 0, 0, "write error");
}

inline double deg(double rad) { return rad * 180.0 / pi_v<double>; }

/// Minimal JSON builder: objects, arrays, numbers, strings, booleans.
class json_writer {
 public:
  void begin_object(const char* key = nullptr) { open(key, '{'); }
  void end_object() { close('}'); }
  void begin_array(const char* key = nullptr) { open(key, '['); }
  void end_array() { close(']'); }
  void number(const char* key, double v) {
    item(key);
    if (std::isfinite(v)) {
      append_double(s_, v + 0.0);  // -0 prints as 0
    } else {
      s_ += "null";
    }
  }
  void integer(const char* key, long long v) {
    item(key);
    s_ += std::to_string(v);
  }
  void boolean(const char* key, bool v) {
    item(key);
    s_ += v ? "true" : "false";
  }
  void string(const char* key, const std::string& v) {
    item(key);
    s_ += '"';
    for (char c : v) {
      if (c == '"' || c == '\\') s_ += '\\';
      s_ += c;
    }
    s_ += '"';
  }
  void null(const char* key) {
    item(key);
    s_ += "null";
  }
  void vector(const char* key, const Eigen::Vector3d& v) {
    begin_array(key);
    for (int i = 0; i < 3; ++i) number(nullptr, v(i));
    end_array();
  }
  void quaternion(const char* key, const Eigen::Quaterniond& q) {
    begin_array(key);
    number(nullptr, q.w());
    number(nullptr, q.x());
    number(nullptr, q.y());
    number(nullptr, q.z());
    end_array();
  }
  void matrix(const char* key, const Eigen::Matrix3d& m) {
    begin_array(key);
    for (int i = 0; i < 3; ++i) vector(nullptr, Eigen::Vector3d(m.row(i).transpose()));
    end_array();
  }
  [[nodiscard]] std::string str() const { return s_ + "\n"; }

 private:
  void item(const char* key) {
    if (!first_) s_ += ',';
    first_ = false;
    s_ += '\n';
    s_.append(2 * depth_, ' ');
    if (key != nullptr) {
      s_ += '"';
      s_ += key;
      s_ += "\": ";
    }
  }
  void open(const char* key, char c) {
    if (depth_ > 0) item(key);
    s_ += c;
    ++depth_;
    first_ = true;
  }
  void close(char c) {
    --depth_;
    s_ += '\n';
    s_.append(2 * depth_, ' ');
    s_ += c;
    first_ = false;
  }
  std::string s_;
  int depth_ = 0;
  bool first_ = true;
};

}  // namespace detail

/// Streams truth samples into a truth.csv (usable directly as run()'s truth callback).
class truth_csv_writer {
 public:
  explicit truth_csv_writer(const std::filesystem::path& file) : name_(file.string()) {
    file_ = std::fopen(name_.c_str(), "wb");
    if (file_ == nullptr) throw io::io_error(name_, 0, 0, "cannot create");
    buffer_ =
        "t,lat,lon,alt,vqw,vqx,vqy,vqz,speed,pqw,pqx,pqy,pqz,mqw,mqx,mqy,mqz,handling,heading,long_acc,lat_acc,"
        "grade,bank,susp_pitch,susp_roll\n";
  }
  truth_csv_writer(const truth_csv_writer&) = delete;
  truth_csv_writer& operator=(const truth_csv_writer&) = delete;
  ~truth_csv_writer() {
    if (file_ != nullptr) std::fclose(file_);
  }

  void operator()(const truth_sample& s) {
    auto num = [&](double v) {
      detail::append_double(buffer_, v);
      buffer_ += ',';
    };
    auto quat = [&](const Eigen::Quaterniond& q) {
      num(q.w());
      num(q.x());
      num(q.y());
      num(q.z());
    };
    num(s.t.value());
    num(detail::deg(s.latitude.value()));
    num(detail::deg(s.longitude.value()));
    num(s.altitude.value());
    quat(s.vehicle_to_enu);
    num(s.speed.value());
    quat(s.phone_to_enu);
    quat(s.mount);
    buffer_ += s.handling ? "1," : "0,";
    num(detail::deg(s.heading.value()));
    num(s.longitudinal_acceleration.value());
    num(s.lateral_acceleration.value());
    num(s.grade);
    num(detail::deg(s.bank.value()));
    num(detail::deg(s.suspension_pitch.value()));
    detail::append_double(buffer_, detail::deg(s.suspension_roll.value()));
    buffer_ += '\n';
    ++rows_;
    if (buffer_.size() > (std::size_t(1) << 20)) flush();
  }

  /// Writes out and closes; throws io_error on failure.
  void close() {
    flush();
    const int r = std::fclose(file_);
    file_ = nullptr;
    if (r != 0) throw io::io_error(name_, 0, 0, "write error on close");
  }
  [[nodiscard]] std::size_t rows() const { return rows_; }

 private:
  void flush() {
    if (!buffer_.empty() && std::fwrite(buffer_.data(), 1, buffer_.size(), file_) != buffer_.size())
      throw io::io_error(name_, 0, 0, "write error");
    buffer_.clear();
  }
  std::string name_;
  std::FILE* file_ = nullptr;
  std::string buffer_;
  std::size_t rows_ = 0;
};

/// The JSON text of truth.json for a trip's options and realisation.
[[nodiscard]] inline std::string truth_json(const trip_options& o, const trip_realisation& r) {
  detail::json_writer j;
  using detail::deg;
  j.begin_object();
  j.string("format", "autocal-simulated-trip-truth/1");
  j.integer("seed", static_cast<long long>(o.seed));
  if (o.phone_seed) j.integer("phone_seed", static_cast<long long>(*o.phone_seed));
  j.number("duration_s", o.duration.value());
  j.number("integration_rate_hz", o.integration_rate.value());
  j.number("truth_rate_hz", o.truth_rate.value());
  j.string("scenario", std::string(name(o.vehicle.kind)));
  j.begin_object("start");
  j.number("lat_deg", deg(o.vehicle.latitude.value()));
  j.number("lon_deg", deg(o.vehicle.longitude.value()));
  j.number("alt_m", o.vehicle.altitude.value());
  j.number("heading_deg", deg(o.vehicle.initial_heading.value()));
  j.number("speed_mps", o.vehicle.initial_speed.value());
  j.end_object();
  // Mounts: the intervals at rest, with the handling between them.
  j.begin_array("mounts");
  for (const mount_interval& m : mount_intervals(o.mount)) {
    j.begin_object();
    j.number("placed_s", m.placed);
    if (std::isfinite(m.removed)) {
      j.number("removed_s", m.removed);
    } else {
      j.null("removed_s");
    }
    const Eigen::Quaterniond q = Eigen::Quaterniond(m.r_vs).normalized();
    j.quaternion("quaternion_vs", q);
    const Eigen::Vector3d up = m.r_vs.row(2).transpose();
    const reference_mount ref = nearest_reference_mount<double>(up);
    const euler_zyx<double> a = mount_angles<double>(m.r_vs, ref);
    j.string("reference_mount", std::string(name(ref)));
    j.number("yaw_deg", deg(a.yaw));
    j.number("pitch_deg", deg(a.pitch));
    j.number("roll_deg", deg(a.roll));
    j.vector("forward_axis_phone", Eigen::Vector3d(m.r_vs.row(0).transpose()));
    j.vector("up_axis_phone", up);
    j.end_object();
  }
  j.end_array();
  j.begin_array("remounts");
  for (const remount& m : o.mount.remounts) {
    j.begin_object();
    j.number("at_s", m.at.value());
    j.number("handling_s", m.handling.value());
    j.end_object();
  }
  j.end_array();
  j.vector("lever_arm_m", o.lever_arm.si());
  j.vector("earth_field_enu_ut", Eigen::Vector3d(o.earth_field.si() * 1e6));
  j.begin_array("gnss_outages");
  for (const gnss_outage& g : o.gnss_outages) {
    j.begin_object();
    j.number("start_s", g.start.value());
    j.number("duration_s", g.duration.value());
    j.end_object();
  }
  j.end_array();
  // The device profile (SI).
  const device_profile& d = o.device;
  j.begin_object("device");
  j.string("name", d.name);
  j.begin_object("accelerometer");
  j.number("range_mps2", d.accelerometer.range.value());
  j.number("noise_density_mps2_per_rthz", d.accelerometer.noise_density.value());
  j.number("bandwidth_hz", d.accelerometer.bandwidth.value());
  j.number("noise_sd_mps2", noise_sd(d.accelerometer.noise_density, d.accelerometer.bandwidth).value());
  j.number("resolution_mps2", d.accelerometer.resolution.value());
  j.number("bias_sd_mps2", d.accelerometer.bias_sd.value());
  j.number("bias_drift_sd_mps2", d.accelerometer.bias_drift_sd.value());
  j.number("bias_drift_time_s", d.accelerometer.bias_drift_time.value());
  j.number("scale_error_sd", d.accelerometer.scale_error_sd);
  j.number("cross_axis_sd", d.accelerometer.cross_axis_sd);
  j.end_object();
  j.begin_object("gyroscope");
  j.number("range_radps", d.gyroscope.range.value());
  j.number("noise_density_radps_per_rthz", d.gyroscope.noise_density.value());
  j.number("bandwidth_hz", d.gyroscope.bandwidth.value());
  j.number("noise_sd_radps", noise_sd(d.gyroscope.noise_density, d.gyroscope.bandwidth).value());
  j.number("resolution_radps", d.gyroscope.resolution.value());
  j.number("bias_sd_radps", d.gyroscope.bias_sd.value());
  j.number("bias_drift_sd_radps", d.gyroscope.bias_drift_sd.value());
  j.number("bias_drift_time_s", d.gyroscope.bias_drift_time.value());
  j.number("scale_error_sd", d.gyroscope.scale_error_sd);
  j.number("cross_axis_sd", d.gyroscope.cross_axis_sd);
  j.boolean("calibrated_output", d.gyroscope.calibrated_output);
  j.end_object();
  j.begin_object("acquisition");
  j.number("sensor_rate_hz", d.acquisition.sensor_rate.value());
  j.number("rate_hz", d.acquisition.rate.value());
  j.boolean("polled", d.acquisition.polled);
  j.number("timer_jitter_s", d.acquisition.timer_jitter.value());
  j.number("timestamp_jitter_s", d.acquisition.timestamp_jitter.value());
  j.number("slow_rate_hz", d.acquisition.slow_rate.value());
  j.number("slow_every_s", d.acquisition.slow_every.value());
  j.number("slow_duration_s", d.acquisition.slow_duration.value());
  j.end_object();
  j.begin_object("os_attitude");
  j.number("tilt_time_constant_s", d.os_attitude.tilt_time_constant.value());
  j.number("bias_time_constant_s", d.os_attitude.bias_time_constant.value());
  j.number("acceleration_tolerance_mps2", d.os_attitude.acceleration_tolerance.value());
  j.number("bias_residual_sd_radps", d.os_attitude.bias_residual_sd.value());
  j.end_object();
  j.begin_object("magnetometer");
  j.number("rate_hz", d.magnetometer.rate.value());
  j.number("noise_sd_ut", d.magnetometer.noise_sd.value() * 1e6);
  j.number("resolution_ut", d.magnetometer.resolution.value() * 1e6);
  j.number("hard_iron_sd_ut", d.magnetometer.hard_iron_sd.value() * 1e6);
  j.number("soft_iron_sd", d.magnetometer.soft_iron_sd);
  j.end_object();
  j.begin_object("gnss");
  j.number("rate_hz", d.gnss.rate.value());
  j.number("horizontal_sd_m", d.gnss.horizontal_sd.value());
  j.number("vertical_sd_m", d.gnss.vertical_sd.value());
  j.number("correlation_time_s", d.gnss.correlation_time.value());
  j.number("white_sd_m", d.gnss.white_sd.value());
  j.number("velocity_sd_mps", d.gnss.velocity_sd.value());
  j.number("min_course_speed_mps", d.gnss.min_course_speed.value());
  j.number("latency_s", d.gnss.latency.value());
  j.number("outage_every_s", d.gnss.outage_every.value());
  j.number("outage_duration_s", d.gnss.outage_duration.value());
  j.end_object();
  j.boolean("logs_gyro", d.logs_gyro);
  j.boolean("logs_attitude", d.logs_attitude);
  j.boolean("logs_magnetometer", d.logs_magnetometer);
  j.end_object();
  // What was drawn.
  j.begin_object("realisation");
  j.vector("accelerometer_bias_mps2", r.inertial.accelerometer_bias);
  j.matrix("accelerometer_matrix", r.inertial.accelerometer_matrix);
  j.vector("gyroscope_bias_radps", r.inertial.gyroscope_bias);
  j.matrix("gyroscope_matrix", r.inertial.gyroscope_matrix);
  j.number("accelerometer_noise_sd_mps2", r.inertial.accelerometer_noise_sd);
  j.number("gyroscope_noise_sd_radps", r.inertial.gyroscope_noise_sd);
  j.number("os_heading_reference_deg", deg(r.os_heading_reference));
  j.vector("os_initial_bias_error_radps", r.os_initial_bias_error);
  j.vector("phone_hard_iron_ut", Eigen::Vector3d(r.magnetic.phone_hard_iron * 1e6));
  j.matrix("phone_soft_iron", r.magnetic.phone_soft_iron);
  j.vector("cabin_hard_iron_ut", Eigen::Vector3d(r.magnetic.cabin_hard_iron * 1e6));
  j.matrix("cabin_soft_iron", r.magnetic.cabin_soft_iron);
  j.end_object();
  const realism_switches& s = o.realism;
  j.begin_object("realism");
  j.boolean("suspension", s.suspension);
  j.boolean("vibration", s.vibration);
  j.boolean("bumps", s.bumps);
  j.boolean("driver_noise", s.driver_noise);
  j.boolean("lever_arm", s.lever_arm);
  j.boolean("sensor_noise", s.sensor_noise);
  j.boolean("sensor_bias", s.sensor_bias);
  j.boolean("scale_errors", s.scale_errors);
  j.boolean("quantisation", s.quantisation);
  j.boolean("clipping", s.clipping);
  j.boolean("bandwidth", s.bandwidth);
  j.boolean("timing_jitter", s.timing_jitter);
  j.boolean("rate_drops", s.rate_drops);
  j.boolean("os_attitude_filter", s.os_attitude_filter);
  j.boolean("gnss_errors", s.gnss_errors);
  j.boolean("gnss_latency", s.gnss_latency);
  j.boolean("gnss_outages", s.gnss_outages);
  j.boolean("magnetic_errors", s.magnetic_errors);
  j.end_object();
  j.end_object();
  return j.str();
}

/// Writes truth.csv and truth.json of a trip held in memory into `dir` (created if needed).
inline void write_truth(const std::filesystem::path& dir, const simulated_trip& trip) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw io::io_error(dir.string(), 0, 0, "cannot create the directory: " + ec.message());
  truth_csv_writer w(dir / "truth.csv");
  for (const truth_sample& s : trip.truth) w(s);
  w.close();
  detail::write_file(dir / "truth.json", truth_json(trip.options, trip.realisation));
}

}  // namespace autocal::simulation
