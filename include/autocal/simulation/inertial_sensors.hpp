/// \file inertial_sensors.hpp
/// The phone's accelerometer and gyroscope: bandwidth, scale and cross-axis errors, bias and
/// its drift, white noise, clipping and quantisation (the model of device.hpp):
///
///   y = Q( clip( M x_bw + b + b_drift + n ) ),   sd(n) = rho sqrt(B) per sample.
///
/// filter() runs every integration step (the analog/digital low-pass sees the continuous
/// signal); sample() is called at each internal sensor sample and returns what the sensor
/// outputs then.
#pragma once

#include <algorithm>
#include <cstdint>
#include <optional>

#include <Eigen/Core>

#include "autocal/simulation/device.hpp"
#include "autocal/simulation/processes.hpp"
#include "autocal/simulation/random.hpp"
#include "autocal/simulation/switches.hpp"

namespace autocal::simulation {

/// The constant errors drawn for one trip (what truth.json records).
struct inertial_errors {
  /// M = I + diag(scale) + cross-axis, per sensor; bias b at the start of the trip.
  Eigen::Matrix3d accelerometer_matrix = Eigen::Matrix3d::Identity();
  Eigen::Vector3d accelerometer_bias = Eigen::Vector3d::Zero();
  Eigen::Matrix3d gyroscope_matrix = Eigen::Matrix3d::Identity();
  Eigen::Vector3d gyroscope_bias = Eigen::Vector3d::Zero();
  /// White-noise sd per sample actually applied (0 when noise is off): rho sqrt(B).
  double accelerometer_noise_sd = 0;
  double gyroscope_noise_sd = 0;
};

/// One output of the inertial sensors (phone axes, SI, Android sign).
struct inertial_reading {
  Eigen::Vector3d specific_force = Eigen::Vector3d::Zero();
  Eigen::Vector3d angular_rate = Eigen::Vector3d::Zero();
};

class inertial_sensors {
 public:
  /// `phone_seed`, when set, draws the scale and cross-axis matrices from it instead of `seed`
  /// (trip_options::phone_seed); every other draw is the trip's, the same as without it.
  inertial_sensors(const device_profile& d, const realism_switches& sw, std::uint64_t seed, double h,
                   std::optional<std::uint64_t> phone_seed = std::nullopt)
      : acc_spec_(d.accelerometer),
        gyr_spec_(d.gyroscope),
        sw_(sw),
        acc_rng_(seed, stream::accelerometer),
        gyr_rng_(seed, stream::gyroscope),
        acc_bw_(sw.bandwidth ? d.accelerometer.bandwidth.value() : 0.0, h),
        gyr_bw_(sw.bandwidth ? d.gyroscope.bandwidth.value() : 0.0, h) {
    random_stream err(seed, stream::sensor_errors);
    // The phone's own stream, if any. The trip's stream draws its matrices all the same (and
    // drops them), so that the biases after them are the trip's whether or not a phone is set.
    std::optional<random_stream> phone;
    if (phone_seed) phone.emplace(*phone_seed, stream::sensor_errors);
    auto draw_matrix = [&](double scale_sd, double cross_sd) {
      Eigen::Matrix3d m = Eigen::Matrix3d::Identity();
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
          double z = err.normal();
          if (phone) z = phone->normal();
          if (!sw_.scale_errors) continue;
          m(i, j) += (i == j ? scale_sd : cross_sd) * z;
        }
      return m;
    };
    e_.accelerometer_matrix = draw_matrix(acc_spec_.scale_error_sd, acc_spec_.cross_axis_sd);
    e_.gyroscope_matrix = draw_matrix(gyr_spec_.scale_error_sd, gyr_spec_.cross_axis_sd);
    for (int i = 0; i < 3; ++i) {
      const double za = err.normal(), zg = err.normal();
      e_.accelerometer_bias(i) = sw_.sensor_bias ? acc_spec_.bias_sd.value() * za : 0.0;
      e_.gyroscope_bias(i) = sw_.sensor_bias ? gyr_spec_.bias_sd.value() * zg : 0.0;
    }
    e_.accelerometer_noise_sd =
        sw_.sensor_noise ? noise_sd(acc_spec_.noise_density, acc_spec_.bandwidth).value() : 0.0;
    e_.gyroscope_noise_sd = sw_.sensor_noise ? noise_sd(gyr_spec_.noise_density, gyr_spec_.bandwidth).value() : 0.0;
    for (int i = 0; i < 3; ++i) {
      acc_drift_[i] = detail::gauss_markov(sw_.sensor_bias ? acc_spec_.bias_drift_sd.value() : 0.0,
                                           acc_spec_.bias_drift_time.value(), acc_rng_);
      gyr_drift_[i] = detail::gauss_markov(sw_.sensor_bias ? gyr_spec_.bias_drift_sd.value() : 0.0,
                                           gyr_spec_.bias_drift_time.value(), gyr_rng_);
    }
  }

  /// Feeds the true specific force and angular rate at the phone (phone axes) for this step.
  void filter(const Eigen::Vector3d& specific_force, const Eigen::Vector3d& angular_rate) {
    acc_bw_.update(specific_force);
    gyr_bw_.update(angular_rate);
  }

  /// The sensors' output now; dt is the time since the previous sample (bias drift).
  inertial_reading sample(double dt) {
    inertial_reading r;
    for (int i = 0; i < 3; ++i) {
      acc_drift_[i].step(dt, acc_rng_);
      gyr_drift_[i].step(dt, gyr_rng_);
    }
    const Eigen::Vector3d ba = accelerometer_bias(), bg = gyroscope_bias();
    r.specific_force = Eigen::Vector3d(e_.accelerometer_matrix * acc_bw_.value()) + ba;
    r.angular_rate = Eigen::Vector3d(e_.gyroscope_matrix * gyr_bw_.value()) + bg;
    for (int i = 0; i < 3; ++i) {
      if (e_.accelerometer_noise_sd > 0) r.specific_force(i) += e_.accelerometer_noise_sd * acc_rng_.normal();
      if (e_.gyroscope_noise_sd > 0) r.angular_rate(i) += e_.gyroscope_noise_sd * gyr_rng_.normal();
      if (sw_.clipping) {
        const double ra = acc_spec_.range.value(), rg = gyr_spec_.range.value();
        r.specific_force(i) = std::clamp(r.specific_force(i), -ra, ra);
        r.angular_rate(i) = std::clamp(r.angular_rate(i), -rg, rg);
      }
      if (sw_.quantisation) {
        r.specific_force(i) = detail::quantise(r.specific_force(i), acc_spec_.resolution.value());
        r.angular_rate(i) = detail::quantise(r.angular_rate(i), gyr_spec_.resolution.value());
      }
    }
    return r;
  }

  /// Current total biases (constant + drift), phone axes.
  [[nodiscard]] Eigen::Vector3d accelerometer_bias() const {
    return e_.accelerometer_bias +
           Eigen::Vector3d(acc_drift_[0].value(), acc_drift_[1].value(), acc_drift_[2].value());
  }
  [[nodiscard]] Eigen::Vector3d gyroscope_bias() const {
    return e_.gyroscope_bias + Eigen::Vector3d(gyr_drift_[0].value(), gyr_drift_[1].value(), gyr_drift_[2].value());
  }
  [[nodiscard]] const inertial_errors& errors() const { return e_; }

 private:
  accelerometer_spec acc_spec_;
  gyroscope_spec gyr_spec_;
  realism_switches sw_;
  random_stream acc_rng_, gyr_rng_;
  detail::bandwidth_filter acc_bw_, gyr_bw_;
  inertial_errors e_{};
  detail::gauss_markov acc_drift_[3], gyr_drift_[3];
};

}  // namespace autocal::simulation
