// Can the logged gyro tell how the phone tilts? The road's grade and bank turn the yaw early in a
// drive and on highways (docs/results.md, error budget); a gyro would measure their change if
// its integral were good to well under the change itself. This measures that integral.
//
// Per window of W seconds on the true clock (W = 1 s, one GNSS interval, and 10 s, one
// accelerating event), the change of the up direction in phone axes predicted from the logged
// gyro, du = q^-1 u - u, is compared with the truth's change (the simulator's phone_to_enu at
// the window's ends, 1 kHz truth). q composes every logged sample's rotation omega dt over the
// time since the previous sample (the rectangle rule an app would use), a step that straddles a
// window's end split there in proportion; u is the true up at the window's start. Printed per
// device and condition: the rms of the true change and the rms of the gyro's error, in degrees.
//
// Usage: gyro_tilt [--drives N] [--minutes M] [--seed S]   (defaults: 4 drives, 5 min, seed 7000)
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "autocal/autocal.hpp"
#include "autocal/simulation/simulator.hpp"
#include "common.hpp"

namespace ac = autocal;
namespace sim = autocal::simulation;

namespace {

struct window_sums {
  /// The phone's rotation over the window from the logged gyro, each sample's rotation omega dt
  /// composed in turn (q <- q (omega dt as a quaternion)): phone at the window's end to phone at
  /// its start.
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  /// Every logged sample in it had a gyro.
  bool complete = true;
};

struct rms {
  double sum = 0;
  std::size_t n = 0;
  void add(double x) {
    sum += x * x;
    ++n;
  }
  [[nodiscard]] double value() const { return n ? std::sqrt(sum / static_cast<double>(n)) : std::nan(""); }
};

struct figures {
  rms true_change, gyro_error;
};

/// The windows of one length over a drive.
struct windows {
  double length = 1;
  std::map<long long, window_sums> sums;
  std::map<long long, Eigen::Vector3d> up_at;  // true up (phone axes) at each window boundary

  /// A logged sample whose rate holds over (from, t]: its part in each window it spans.
  void add(const ac::imu_sample& x, double from, double t) {
    while (from < t) {
      const long long k = static_cast<long long>(std::floor(from / length));
      const double to = std::min(t, static_cast<double>(k + 1) * length);
      window_sums& w = sums[k];
      if (x.angular_rate) {
        const Eigen::Vector3d step = x.angular_rate->si<double>() * (to - from);
        if (step.norm() > 0)
          w.rotation = w.rotation * Eigen::Quaterniond(Eigen::AngleAxisd(step.norm(), step.normalized()));
      } else {
        w.complete = false;
      }
      from = to;
    }
  }
  void add(const sim::truth_sample& x) {
    const double t = x.t.value();
    const long long k = std::llround(t / length);
    if (std::abs(t - static_cast<double>(k) * length) < 0.5e-3)
      up_at[k] = Eigen::Vector3d(x.phone_to_enu.conjugate() * Eigen::Vector3d::UnitZ());
  }
  void finish(figures& out) const {
    for (const auto& [k, w] : sums) {
      const auto a = up_at.find(k), b = up_at.find(k + 1);
      // The first window holds the start-up.
      if (k < 1 || !w.complete || a == up_at.end() || b == up_at.end()) continue;
      const Eigen::Vector3d predicted = w.rotation.conjugate() * a->second - a->second;
      const Eigen::Vector3d truth = b->second - a->second;
      out.true_change.add(truth.norm() * 180 / ac::pi_v<double>);
      out.gyro_error.add((predicted - truth).norm() * 180 / ac::pi_v<double>);
    }
  }
};

/// One drive, windows of 1 s and 10 s.
void measure(const sim::trip_options& o, figures& one, figures& ten) {
  std::array<windows, 2> w;
  w[0].length = 1;
  w[1].length = 10;
  double previous_t = std::nan("");
  sim::trip_simulator s(o);
  s.run(
      [&](const ac::imu_sample& x) {
        const double t = x.t.value();
        if (std::isfinite(previous_t) && t > previous_t)
          for (windows& each : w) each.add(x, previous_t, t);
        previous_t = t;
      },
      [](const ac::gps_fix&) {}, [](const ac::magnetometer_sample&) {},
      [&](const sim::truth_sample& x) {
        for (windows& each : w) each.add(x);
      });
  w[0].finish(one);
  w[1].finish(ten);
}

}  // namespace

int main(int argc, char** argv) {
  int drives = 4;
  double minutes = 5;
  std::uint64_t seed = 7000;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (i + 1 >= argc) {
      std::fprintf(stderr, "usage: gyro_tilt [--drives N] [--minutes M] [--seed S]\n");
      return 2;
    }
    if (a == "--drives") drives = std::max(1, std::atoi(argv[++i]));
    else if (a == "--minutes") minutes = std::max(1.0, std::atof(argv[++i]));
    else if (a == "--seed") seed = std::strtoull(argv[++i], nullptr, 10);
    else {
      std::fprintf(stderr, "usage: gyro_tilt [--drives N] [--minutes M] [--seed S]\n");
      return 2;
    }
  }
  struct condition {
    const char* name;
    std::function<void(sim::trip_options&)> change;
  };
  // Every effect off, on a flat road; optionally the body's vibration on.
  auto flat_and_perfect = [](bool vibration) {
    return [vibration](sim::trip_options& t) {
      t.realism = sim::realism_switches::none();
      t.realism.vibration = vibration;
      t.vehicle.road = bench::flat_road(sim::scenario::urban);
    };
  };
  const std::vector<condition> conditions = {
      {"flat road, every effect off (the method's own error)", flat_and_perfect(false)},
      {"flat road, every effect off but the body's vibration", flat_and_perfect(true)},
      {"every effect on (urban road, the device's sensor errors)", [](sim::trip_options&) {}},
      {"every effect on but the sensors' noise", [](sim::trip_options& t) { t.realism.sensor_noise = false; }},
      {"urban road and every vehicle effect; no sensor bias, noise or scale errors",
       [](sim::trip_options& t) {
         t.realism.sensor_bias = t.realism.sensor_noise = t.realism.scale_errors = false;
       }},
      {"the same, but the raw gyro logged (no OS bias estimate subtracted)",
       [](sim::trip_options& t) {
         t.realism.sensor_bias = t.realism.sensor_noise = t.realism.scale_errors = false;
         t.device.gyroscope.calibrated_output = false;
       }},
  };
  const std::vector<std::pair<const char*, sim::device_profile>> devices = {
      {"iPhone 4S (20 Hz log)", sim::iphone_4s()}, {"modern phone (100 Hz log)", sim::modern_phone()}};

  std::printf("# The logged gyro's integral against the true tilt change: %d drive(s) of %.0f min per row, seed %llu\n\n",
              drives, minutes, static_cast<unsigned long long>(seed));
  std::printf("| device | condition | true change, 1 s (rms) | gyro's error, 1 s (rms) | true change, 10 s | gyro's error, 10 s |\n");
  std::printf("|---|---|---|---|---|---|\n");
  for (const auto& [device_name, device] : devices)
    for (const condition& c : conditions) {
      figures one, ten;
      for (int d = 0; d < drives; ++d) {
        sim::trip_options t;
        t.seed = seed + static_cast<std::uint64_t>(d) + 1;
        t.duration = minutes * 60 * ac::units::seconds;
        t.device = device;
        t.truth_rate = sim::hertz(1000);
        t.mount.initial = sim::mount_from_angles(ac::units::degrees(20.0));
        c.change(t);
        measure(t, one, ten);
      }
      std::printf("| %s | %s | %.3f° | %.3f° | %.3f° | %.3f° |\n", device_name, c.name, one.true_change.value(),
                  one.gyro_error.value(), ten.true_change.value(), ten.gyro_error.value());
      std::fflush(stdout);
    }
  return 0;
}
