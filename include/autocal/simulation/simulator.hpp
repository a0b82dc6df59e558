/// \file simulator.hpp
/// The realistic trip simulator: a vehicle drives (vehicle.hpp), a phone sits in it
/// (mount.hpp) and its sensors report what a real phone would (inertial_sensors.hpp,
/// os_attitude.hpp, gnss_receiver.hpp, magnetometer_model.hpp). Deterministic by seed.
///
/// Everything runs on one fixed integration step h = 1 / integration_rate (1 ms):
///
///   vehicle.step()                      trajectory, body attitude R_WV, f_V, w_V
///   mount.update(t)                     R_VS, hand motion
///   f_S = R_VS^T (f_V + a x r + w x (w x r) + a_hand),  w_S = R_VS^T w_V + w_hand
///                                       (r: lever arm from the vehicle's rotation centre)
///   sensors.filter(f_S, w_S)            bandwidth, every step
///   every 1/sensor_rate: raw = sensors.sample(); os_filter.update(raw)
///   acquisition: log the latest raw sample (polled timer or every n-th event), with the OS
///                attitude and the (calibrated) gyro, timestamp = sample time + jitter
///   magnetometer at its rate; GNSS at its epochs, stamped t + latency
///
/// Output goes to callbacks in time order of the logged timestamps (IMU before GNSS before
/// magnetometer at equal times), through a short reordering buffer (a fix stamped early, a
/// negative jitter); memory is bounded by that buffer, not by the trip. Truth samples go to
/// their own callback at `truth_rate` on the true clock. `simulate()` collects everything.
///
/// Random streams are separate per part (random.hpp), so for example switching GNSS errors
/// off leaves the IMU noise of the same seed unchanged.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <deque>
#include <limits>
#include <optional>
#include <stdexcept>
#include <vector>

#include <Eigen/Geometry>

#include "autocal/frames.hpp"
#include "autocal/samples.hpp"
#include "autocal/simulation/device.hpp"
#include "autocal/simulation/gnss_receiver.hpp"
#include "autocal/simulation/inertial_sensors.hpp"
#include "autocal/simulation/magnetometer_model.hpp"
#include "autocal/simulation/mount.hpp"
#include "autocal/simulation/os_attitude.hpp"
#include "autocal/simulation/quantities.hpp"
#include "autocal/simulation/random.hpp"
#include "autocal/simulation/switches.hpp"
#include "autocal/simulation/vehicle.hpp"
#include "autocal/units.hpp"

namespace autocal::simulation {

using length3 = vector3<boost::units::si::length>;

/// Everything that defines a simulated trip.
struct trip_options {
  std::uint64_t seed = 1;
  /// One phone over many trips: when set, the accelerometer's and the gyroscope's scale and
  /// cross-axis errors (fixed by the part, the same on every drive) are drawn from this seed
  /// instead of `seed`, so that trips of different seeds share them. Everything else, the
  /// biases included (a MEMS part's turn-on bias changes from one power-up to the next), is
  /// still the trip's. Empty (the default): every error is the trip's, as it always was.
  std::optional<std::uint64_t> phone_seed{};
  units::time duration = 600.0 * units::seconds;
  vehicle_options vehicle{};
  mount_schedule mount{};
  /// The phone's position relative to the vehicle's rotation centre, vehicle axes (a
  /// windshield holder: ahead of, right of and above the centre of mass).
  length3 lever_arm{1.0 * units::meters, -0.3 * units::meters, 0.5 * units::meters};
  device_profile device = iphone_4s();
  /// The Earth's field in East-North-Up (default about Madrid; replace with a WMM value).
  magnetic_field3 earth_field{microtesla(0.3), microtesla(25.5), microtesla(-37.0)};
  cabin_magnetics cabin{};
  /// Scripted GNSS outages (tunnels), on the true clock.
  std::vector<gnss_outage> gnss_outages{};
  frequency integration_rate = hertz(1000);
  frequency truth_rate = hertz(10);
  realism_switches realism{};
};

/// The truth at one instant (true clock).
struct truth_sample {
  units::time t{};
  units::angle latitude{}, longitude{};
  units::length altitude{};
  /// R_WV (vehicle body -> ENU, with suspension and vibration), R_WS = R_WV R_VS, R_VS.
  Eigen::Quaterniond vehicle_to_enu = Eigen::Quaterniond::Identity();
  Eigen::Quaterniond phone_to_enu = Eigen::Quaterniond::Identity();
  Eigen::Quaterniond mount = Eigen::Quaterniond::Identity();
  /// True while the phone is in the hand (a remount).
  bool handling = false;
  units::velocity speed{};
  /// Direction of travel (road tangent), clockwise from true north, [0, 2 pi).
  units::angle heading{};
  units::acceleration longitudinal_acceleration{}, lateral_acceleration{};
  double grade = 0;
  units::angle bank{}, suspension_pitch{}, suspension_roll{};
  /// The true specific force and angular rate at the phone, in vehicle and in phone axes.
  acceleration3 specific_force_vehicle{};
  angular_velocity3 angular_rate_vehicle{};
  acceleration3 specific_force_phone{};
  angular_velocity3 angular_rate_phone{};
};

/// What was drawn for this trip (errors, references) — recorded in truth.json.
struct trip_realisation {
  inertial_errors inertial{};
  magnetic_errors magnetic{};
  /// The OS attitude's heading reference: rotation about the vertical applied at start, rad.
  double os_heading_reference = 0;
  /// The OS's initial gyro-bias estimate minus the true bias, phone axes, rad/s.
  Eigen::Vector3d os_initial_bias_error = Eigen::Vector3d::Zero();
};

/// A whole simulated trip in memory.
struct simulated_trip {
  std::vector<imu_sample> imu;
  std::vector<gps_fix> gps;
  std::vector<magnetometer_sample> mag;
  std::vector<truth_sample> truth;
  std::vector<mount_interval> mounts;
  trip_realisation realisation;
  trip_options options;
};

/// The streaming simulator. Construct, then run() once with four callbacks.
class trip_simulator {
 public:
  explicit trip_simulator(const trip_options& o)
      : o_(o),
        h_(1.0 / std::max(1.0, o.integration_rate.value())),
        vehicle_(o.vehicle, o.realism, o.seed, h_),
        mount_(o.mount, o.seed, h_),
        sensors_(o.device, o.realism, o.seed, h_, o.phone_seed),
        os_rng_(o.seed, stream::os_attitude),
        timing_rng_(o.seed, stream::timing),
        os_filter_(o.device.os_attitude, os_rng_, sensors_.gyroscope_bias(), o.realism.sensor_bias),
        gnss_(o.device.gnss, o.realism, o.seed, o.gnss_outages),
        magnetometer_(o.device.magnetometer, o.cabin, o.realism, o.seed, o.earth_field.si()) {
    realisation_.inertial = sensors_.errors();
    realisation_.magnetic = magnetometer_.errors();
    realisation_.os_heading_reference = o_.realism.os_attitude_filter ? os_filter_.heading_reference() : 0.0;
    realisation_.os_initial_bias_error = os_filter_.initial_bias_error();
  }

  [[nodiscard]] const trip_realisation& realisation() const { return realisation_; }
  [[nodiscard]] double step_size() const { return h_; }

  /// Runs the whole trip: on_imu(const imu_sample&), on_gps(const gps_fix&),
  /// on_mag(const magnetometer_sample&), on_truth(const truth_sample&).
  template <class OnImu, class OnGps, class OnMag, class OnTruth>
  void run(OnImu&& on_imu, OnGps&& on_gps, OnMag&& on_mag, OnTruth&& on_truth) {
    const device_profile& dev = o_.device;
    const acquisition_spec& acq = dev.acquisition;
    const realism_switches& sw = o_.realism;
    const double rate_hz = o_.integration_rate.value();
    auto every = [&](double f) {
      return f > 0 ? std::max<long long>(1, std::llround(rate_hz / f)) : std::numeric_limits<long long>::max();
    };
    const long long sensor_every = every(acq.sensor_rate.value());
    const bool with_mag = dev.logs_magnetometer && dev.magnetometer.rate.value() > 0;
    const bool with_gnss = dev.gnss.rate.value() > 0;
    const bool with_truth = o_.truth_rate.value() > 0;
    const long long mag_every = every(dev.magnetometer.rate.value());
    const long long truth_every = every(o_.truth_rate.value());
    const double sensor_dt = static_cast<double>(sensor_every) * h_;
    const long long decimation =
        acq.rate.value() > 0 ? std::max<long long>(1, std::llround(acq.sensor_rate.value() / acq.rate.value())) : 1;
    const double ts_sd = sw.timing_jitter ? acq.timestamp_jitter.value() : 0.0;
    const double mag_sd = sw.timing_jitter ? dev.magnetometer.timestamp_jitter.value() : 0.0;
    const double latency = sw.gnss_latency ? dev.gnss.latency.value() : 0.0;
    const double horizon = std::max(0.0, -latency) + 4.0 * std::max(ts_sd, mag_sd) + 2 * h_;
    const double step_count = std::floor(o_.duration.value() / h_ + 1e-9);
    if (!(step_count >= 0 && step_count < 9.0e18))
      throw std::invalid_argument("autocal simulation: trip duration must be finite and not negative");
    const long long steps = static_cast<long long>(step_count);
    const Eigen::Vector3d lever = sw.lever_arm ? Eigen::Vector3d(o_.lever_arm.si()) : Eigen::Vector3d::Zero();

    std::deque<imu_sample> imu_q;
    std::deque<gps_fix> gps_q;
    std::deque<magnetometer_sample> mag_q;
    auto release = [&](double limit) {
      for (;;) {
        const double ti = imu_q.empty() ? std::numeric_limits<double>::infinity() : imu_q.front().t.value();
        const double tg = gps_q.empty() ? std::numeric_limits<double>::infinity() : gps_q.front().t.value();
        const double tm = mag_q.empty() ? std::numeric_limits<double>::infinity() : mag_q.front().t.value();
        const double first = std::min(ti, std::min(tg, tm));
        if (imu_q.empty() && gps_q.empty() && mag_q.empty()) return;
        if (!(first <= limit)) return;
        if (!imu_q.empty() && ti == first) {
          on_imu(static_cast<const imu_sample&>(imu_q.front()));
          imu_q.pop_front();
        } else if (!gps_q.empty() && tg == first) {
          on_gps(static_cast<const gps_fix&>(gps_q.front()));
          gps_q.pop_front();
        } else {
          on_mag(static_cast<const magnetometer_sample&>(mag_q.front()));
          mag_q.pop_front();
        }
      }
    };
    auto jitter = [&](double sd) { return sd > 0 ? sd * std::clamp(timing_rng_.normal(), -4.0, 4.0) : 0.0; };

    // The latest internal sensor sample, and acquisition state.
    imu_sample latest;
    long long latest_index = -1, logged_index = -1;
    double last_imu_t = -std::numeric_limits<double>::infinity();
    double last_mag_t = -std::numeric_limits<double>::infinity();
    double next_poll = 0;
    double next_calibration = 0;
    Eigen::Vector3d published_bias = Eigen::Vector3d::Zero();
    const bool drops = sw.rate_drops && acq.slow_every.value() > 0 && acq.slow_rate.value() > 0;
    double slow_start = drops ? timing_rng_.exponential(acq.slow_every.value()) : std::numeric_limits<double>::infinity();
    double slow_end = drops ? slow_start + timing_rng_.exponential(acq.slow_duration.value()) : slow_start;
    auto log_latest = [&] {
      imu_sample s = latest;
      double t = s.t.value() + jitter(ts_sd);
      if (!(t > last_imu_t)) t = last_imu_t + 1e-6;
      last_imu_t = t;
      s.t = t * units::seconds;
      imu_q.push_back(s);
      logged_index = latest_index;
    };

    for (long long k = 0; k <= steps; ++k) {
      const double t = static_cast<double>(k) * h_;
      if (k > 0) vehicle_.step();
      const vehicle_state& v = vehicle_.state();
      mount_.update(t);
      const Eigen::Matrix3d& r_vs = mount_.r_vs();
      const Eigen::Vector3d w_v = v.angular_rate;
      const Eigen::Vector3d lever_acc = Eigen::Vector3d(v.angular_acceleration.cross(lever)) +
                                        Eigen::Vector3d(w_v.cross(Eigen::Vector3d(w_v.cross(lever))));
      const Eigen::Vector3d f_v = v.specific_force + lever_acc + mount_.hand_acceleration();
      const Eigen::Vector3d f_s = r_vs.transpose() * f_v;
      const Eigen::Vector3d w_s = Eigen::Vector3d(r_vs.transpose() * w_v) + mount_.relative_rate();
      const Eigen::Matrix3d r_ws = v.r_wv * r_vs;
      sensors_.filter(f_s, w_s);

      // Internal sensor sample: raw output, the OS's filter, the calibrated gyro.
      if (k % sensor_every == 0) {
        const inertial_reading raw = sensors_.sample(sensor_dt);
        os_filter_.update(raw.specific_force, raw.angular_rate, sensor_dt);
        ++latest_index;
        latest = imu_sample{};
        latest.t = t * units::seconds;
        latest.specific_force = acceleration3::from_si(raw.specific_force);
        if (dev.logs_gyro) {
          Eigen::Vector3d w = raw.angular_rate;
          if (dev.gyroscope.calibrated_output) {
            if (t >= next_calibration) {
              published_bias = sw.os_attitude_filter ? os_filter_.bias_estimate() : sensors_.gyroscope_bias();
              next_calibration = t + std::max(sensor_dt, dev.gyroscope.calibration_interval.value());
            }
            w -= published_bias;
          }
          latest.angular_rate = angular_velocity3::from_si(w);
        }
        if (dev.logs_attitude) {
          latest.attitude = sw.os_attitude_filter ? os_filter_.attitude() : Eigen::Quaterniond(r_ws).normalized();
        }
        if (!acq.polled && latest_index % decimation == 0) log_latest();
      }
      // Polled acquisition: the latest sample at each timer tick.
      if (acq.polled && t + 0.5 * h_ >= next_poll) {
        if (latest_index > logged_index) log_latest();
        if (drops && t >= slow_end) {
          slow_start = slow_end + timing_rng_.exponential(acq.slow_every.value());
          slow_end = slow_start + timing_rng_.exponential(acq.slow_duration.value());
        }
        const bool slow = drops && t >= slow_start && t < slow_end;
        const double interval = 1.0 / (slow ? acq.slow_rate.value() : std::max(1e-6, acq.rate.value()));
        next_poll += std::max(0.5 * sensor_dt, interval + jitter(sw.timing_jitter ? acq.timer_jitter.value() : 0.0));
        if (next_poll < t) next_poll = t + 0.5 * sensor_dt;
      }
      // Magnetometer.
      if (with_mag && k % mag_every == 0) {
        magnetometer_sample m;
        const double dt = static_cast<double>(mag_every) * h_;
        m.field = magnetic_field3::from_si(magnetometer_.measure(t, dt, v.r_wv, r_vs));
        double tm = t + jitter(mag_sd);
        if (!(tm > last_mag_t)) tm = last_mag_t + 1e-6;
        last_mag_t = tm;
        m.t = tm * units::seconds;
        mag_q.push_back(m);
      }
      // GNSS.
      if (with_gnss && gnss_.due(t, h_)) {
        std::optional<gps_fix> fix = gnss_.fix(t, v);
        if (fix) gps_q.push_back(*fix);
      }
      // Truth.
      if (with_truth && k % truth_every == 0) on_truth(static_cast<const truth_sample&>(make_truth(t, v, r_vs, f_v, w_v, f_s, w_s)));
      release(t - horizon);
    }
    release(std::numeric_limits<double>::infinity());
  }

 private:
  [[nodiscard]] truth_sample make_truth(double t, const vehicle_state& v, const Eigen::Matrix3d& r_vs,
                                        const Eigen::Vector3d& f_v, const Eigen::Vector3d& w_v,
                                        const Eigen::Vector3d& f_s, const Eigen::Vector3d& w_s) const {
    truth_sample s;
    s.t = t * units::seconds;
    s.latitude = units::radians_of(v.latitude);
    s.longitude = units::radians_of(v.longitude);
    s.altitude = v.altitude * units::meters;
    s.vehicle_to_enu = Eigen::Quaterniond(v.r_wv).normalized();
    s.mount = Eigen::Quaterniond(r_vs).normalized();
    s.phone_to_enu = Eigen::Quaterniond(Eigen::Matrix3d(v.r_wv * r_vs)).normalized();
    s.handling = mount_.handling();
    s.speed = v.speed * units::meters_per_second;
    s.heading = units::radians_of(v.heading());
    s.longitudinal_acceleration = v.longitudinal_acceleration * units::meters_per_second_squared;
    s.lateral_acceleration = v.lateral_acceleration * units::meters_per_second_squared;
    s.grade = v.grade;
    s.bank = units::radians_of(v.bank);
    s.suspension_pitch = units::radians_of(v.suspension_pitch);
    s.suspension_roll = units::radians_of(v.suspension_roll);
    s.specific_force_vehicle = acceleration3::from_si(f_v);
    s.angular_rate_vehicle = angular_velocity3::from_si(w_v);
    s.specific_force_phone = acceleration3::from_si(f_s);
    s.angular_rate_phone = angular_velocity3::from_si(w_s);
    return s;
  }

  trip_options o_;
  double h_;
  vehicle_model vehicle_;
  mount_model mount_;
  inertial_sensors sensors_;
  random_stream os_rng_, timing_rng_;
  phone_attitude_filter os_filter_;
  gnss_receiver gnss_;
  magnetometer_model magnetometer_;
  trip_realisation realisation_{};
};

/// Runs a trip and collects everything in memory.
[[nodiscard]] inline simulated_trip simulate(const trip_options& o) {
  simulated_trip trip;
  trip.options = o;
  trip.mounts = mount_intervals(o.mount);
  trip_simulator sim(o);
  trip.realisation = sim.realisation();
  const double d = o.duration.value();
  // Capacity hints only: 16 for a NaN or negative expectation, capped (the vectors grow past it).
  const auto hint = [](double expected) -> std::size_t {
    return expected > 0 ? static_cast<std::size_t>(std::min(expected, 1e7)) + 16 : 16;
  };
  trip.imu.reserve(hint(d * o.device.acquisition.rate.value() * 1.05));
  trip.gps.reserve(hint(d * o.device.gnss.rate.value()));
  trip.truth.reserve(hint(d * o.truth_rate.value()));
  sim.run([&](const imu_sample& s) { trip.imu.push_back(s); }, [&](const gps_fix& f) { trip.gps.push_back(f); },
          [&](const magnetometer_sample& m) { trip.mag.push_back(m); },
          [&](const truth_sample& s) { trip.truth.push_back(s); });
  return trip;
}

}  // namespace autocal::simulation
