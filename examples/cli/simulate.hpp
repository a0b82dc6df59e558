// `autocal simulate OUT_DIR [knobs]`: a simulated drive as a trip directory (imu.csv, gps.csv,
// mag.csv) plus its truth (truth.csv, truth.json), for users' own studies.
#pragma once

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

#include <autocal/io/trip.hpp>
#include <autocal/simulation/simulator.hpp>
#include <autocal/simulation/truth_io.hpp>

namespace cli {

inline void simulate_usage(std::FILE* out) {
  std::fprintf(out,
               "usage: autocal simulate OUT_DIR [--device iphone4|iphone4s|modern] [--scenario "
               "urban|suburban|highway]\n"
               "         [--minutes N] [--seed N] [--yaw DEG] [--pitch DEG] [--roll DEG]\n"
               "         [--reference landscape|portrait|flat|...] [--remount-at S --remount-yaw DEG]\n"
               "         [--accel-bias MS2] [--gps-latency S] [--gps-rate HZ] [--outage-at S --outage-for S]\n"
               "         [--no-attitude] [--no-gyro] [--ideal]\n");
}

inline int simulate(int argc, char** argv) {
  namespace ac = autocal;
  namespace sim = autocal::simulation;
  if (argc < 1 || argv[0][0] == '-') {
    simulate_usage(stderr);
    return 2;
  }
  const std::string out = argv[0];
  sim::trip_options o;
  double yaw = 0, pitch = 0, roll = 0, minutes = 10;
  ac::reference_mount ref = ac::reference_mount::landscape;
  double remount_at = -1, remount_yaw = 0, outage_at = -1, outage_for = 60;
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    const bool has = i + 1 < argc;
    auto num = [&] { return std::atof(argv[++i]); };
    if (a == "--device" && has) {
      const std::string_view d = argv[++i];
      if (d == "iphone4") o.device = sim::iphone_4();
      else if (d == "iphone4s") o.device = sim::iphone_4s();
      else if (d == "modern") o.device = sim::modern_phone();
      else {
        std::fprintf(stderr, "autocal simulate: unknown device '%s'\n", argv[i]);
        return 2;
      }
    } else if (a == "--scenario" && has) {
      const std::string_view s = argv[++i];
      if (s == "urban") o.vehicle.kind = sim::scenario::urban;
      else if (s == "suburban") o.vehicle.kind = sim::scenario::suburban;
      else if (s == "highway") o.vehicle.kind = sim::scenario::highway;
      else {
        std::fprintf(stderr, "autocal simulate: unknown scenario '%s'\n", argv[i]);
        return 2;
      }
    } else if (a == "--minutes" && has) minutes = num();
    else if (a == "--seed" && has) o.seed = std::strtoull(argv[++i], nullptr, 10);
    else if (a == "--yaw" && has) yaw = num();
    else if (a == "--pitch" && has) pitch = num();
    else if (a == "--roll" && has) roll = num();
    else if (a == "--reference" && has) {
      const std::string_view r = argv[++i];
      bool found = false;
      for (ac::reference_mount m : ac::all_reference_mounts)
        if (ac::name(m) == r) {
          ref = m;
          found = true;
        }
      if (!found) {
        std::fprintf(stderr, "autocal simulate: unknown reference mount '%s'\n", argv[i]);
        return 2;
      }
    } else if (a == "--remount-at" && has) remount_at = num();
    else if (a == "--remount-yaw" && has) remount_yaw = num();
    else if (a == "--accel-bias" && has) o.device.accelerometer.bias_sd = num() * ac::units::meters_per_second_squared;
    else if (a == "--gps-latency" && has) o.device.gnss.latency = num() * ac::units::seconds;
    else if (a == "--gps-rate" && has) o.device.gnss.rate = sim::hertz(num());
    else if (a == "--outage-at" && has) outage_at = num();
    else if (a == "--outage-for" && has) outage_for = num();
    else if (a == "--no-attitude") o.device.logs_attitude = false;
    else if (a == "--no-gyro") o.device.logs_gyro = false;
    else if (a == "--ideal") o.realism = sim::realism_switches::none();
    else {
      std::fprintf(stderr, "autocal simulate: unknown option '%s'\n", argv[i]);
      simulate_usage(stderr);
      return 2;
    }
  }
  if (!(minutes > 0) || !(minutes <= 1e5)) {
    std::fprintf(stderr, "autocal simulate: --minutes must be positive and at most 100000\n");
    return 2;
  }
  if (!(o.device.gnss.rate.value() >= 0) || !std::isfinite(o.device.gnss.rate.value())) {
    std::fprintf(stderr, "autocal simulate: --gps-rate must be finite and not negative\n");
    return 2;
  }
  o.duration = minutes * 60 * ac::units::seconds;
  o.mount.initial = sim::mount_from_angles(ac::units::degrees(yaw), ac::units::degrees(pitch),
                                           ac::units::degrees(roll), ref);
  if (remount_at >= 0) {
    sim::remount r;
    r.at = remount_at * ac::units::seconds;
    r.mount = sim::mount_from_angles(ac::units::degrees(remount_yaw), ac::units::degrees(pitch),
                                     ac::units::degrees(roll), ref);
    o.mount.remounts.push_back(r);
  }
  if (outage_at >= 0)
    o.gnss_outages.push_back({outage_at * ac::units::seconds, outage_for * ac::units::seconds});
  const sim::simulated_trip trip = sim::simulate(o);
  ac::io::write_trip(out, trip.imu, trip.gps, trip.mag);
  sim::write_truth(out, trip);
  std::printf("wrote %s: %zu IMU samples, %zu GNSS fixes, %zu magnetometer samples, truth.csv, truth.json\n",
              out.c_str(), trip.imu.size(), trip.gps.size(), trip.mag.size());
  return 0;
}

}  // namespace cli
