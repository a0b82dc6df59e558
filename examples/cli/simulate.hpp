// `autocal simulate OUT_DIR [knobs]`: a simulated drive as a trip directory (imu.csv, gps.csv,
// mag.csv) plus its truth (truth.csv, truth.json), for users' own studies.
#pragma once

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>
#include <system_error>

#include <autocal/io/csv.hpp>
#include <autocal/io/trip.hpp>
#include <autocal/simulation/simulator.hpp>
#include <autocal/simulation/truth_io.hpp>

namespace cli {

/// Parses the value of a numeric option strictly (the whole text a decimal number, as
/// autocal::io::parse_number reads: no junk, no hex, nan/inf refused); else prints
/// "autocal COMMAND: OPTION: 'TEXT' is not a number" and returns false (the caller exits 2).
inline bool parse_option(const char* command, std::string_view option, const char* text, double& out) {
  const autocal::io::parsed_number p = autocal::io::parse_number(std::string_view(text));
  if (p.ok()) {
    out = p.value;
    return true;
  }
  const char* why = p.status == autocal::io::number_status::non_finite     ? "is not a finite number"
                    : p.status == autocal::io::number_status::out_of_range ? "is beyond double range"
                                                                           : "is not a number";
  std::fprintf(stderr, "autocal %s: %.*s: '%s' %s\n", command, static_cast<int>(option.size()), option.data(), text,
               why);
  return false;
}

/// As parse_option for a non-negative integer option (decimal digits only).
inline bool parse_option(const char* command, std::string_view option, const char* text, std::uint64_t& out) {
  const std::string_view s(text);
  std::uint64_t v = 0;
  const std::from_chars_result r = std::from_chars(s.data(), s.data() + s.size(), v, 10);
  if (!s.empty() && r.ec == std::errc() && r.ptr == s.data() + s.size()) {
    out = v;
    return true;
  }
  std::fprintf(stderr, "autocal %s: %.*s: '%s' is not a non-negative integer%s\n", command,
               static_cast<int>(option.size()), option.data(), text,
               r.ec == std::errc::result_out_of_range ? " (too large)" : "");
  return false;
}

/// As parse_option for an integer option within [lo, hi] (decimal digits, an optional '-').
inline bool parse_option(const char* command, std::string_view option, const char* text, int& out, int lo, int hi) {
  const std::string_view s(text);
  long long v = 0;
  const std::from_chars_result r = std::from_chars(s.data(), s.data() + s.size(), v, 10);
  if (!s.empty() && r.ec == std::errc() && r.ptr == s.data() + s.size() && v >= lo && v <= hi) {
    out = static_cast<int>(v);
    return true;
  }
  std::fprintf(stderr, "autocal %s: %.*s: '%s' is not an integer in [%d, %d]\n", command,
               static_cast<int>(option.size()), option.data(), text, lo, hi);
  return false;
}

inline void simulate_usage(std::FILE* out) {
  std::fprintf(out,
               "usage: autocal simulate OUT_DIR [--device iphone4|iphone4s|modern] [--scenario "
               "urban|suburban|highway]\n"
               "         [--minutes N] [--seed N] [--phone-seed N] [--yaw DEG] [--pitch DEG] [--roll DEG]\n"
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
    // The option's value, strictly parsed; false (message printed) when it is not a number.
    auto num = [&](double& v) { return parse_option("simulate", a, argv[++i], v); };
    double v = 0;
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
    } else if (a == "--minutes" && has) {
      if (!num(minutes)) return 2;
    } else if (a == "--seed" && has) {
      std::uint64_t seed = 0;
      if (!parse_option("simulate", a, argv[++i], seed)) return 2;
      o.seed = seed;
    } else if (a == "--phone-seed" && has) {
      std::uint64_t seed = 0;
      if (!parse_option("simulate", a, argv[++i], seed)) return 2;
      o.phone_seed = seed;
    } else if (a == "--yaw" && has) {
      if (!num(yaw)) return 2;
    } else if (a == "--pitch" && has) {
      if (!num(pitch)) return 2;
    } else if (a == "--roll" && has) {
      if (!num(roll)) return 2;
    } else if (a == "--reference" && has) {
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
    } else if (a == "--remount-at" && has) {
      if (!num(remount_at)) return 2;
    } else if (a == "--remount-yaw" && has) {
      if (!num(remount_yaw)) return 2;
    } else if (a == "--accel-bias" && has) {
      if (!num(v)) return 2;
      o.device.accelerometer.bias_sd = v * ac::units::meters_per_second_squared;
    } else if (a == "--gps-latency" && has) {
      if (!num(v)) return 2;
      o.device.gnss.latency = v * ac::units::seconds;
    } else if (a == "--gps-rate" && has) {
      if (!num(v)) return 2;
      o.device.gnss.rate = sim::hertz(v);
    } else if (a == "--outage-at" && has) {
      if (!num(outage_at)) return 2;
    } else if (a == "--outage-for" && has) {
      if (!num(outage_for)) return 2;
    } else if (a == "--no-attitude") o.device.logs_attitude = false;
    else if (a == "--no-gyro") o.device.logs_gyro = false;
    else if (a == "--ideal") o.realism = sim::realism_switches::none();
    else {
      std::fprintf(stderr, "autocal simulate: unknown option '%s'%s\n", argv[i],
                   has ? "" : " (or its value is missing)");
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
