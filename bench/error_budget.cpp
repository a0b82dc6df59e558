// Error budget of the default (accurate) configuration on simulated drives: which of the
// simulator's effects limits the yaw, early in a drive and at its end.
//
// For each row, the same sweep of drives (mount yaw -50..50 deg in 10 deg steps, `--drives`
// per angle, one device, one scenario) is simulated with one effect switched off (simulation/
// switches.hpp, one of the GNSS receiver's errors set to zero, or the road's grade or bank
// profile set flat), and the accurate calibrator runs on it. Printed per row: the median and
// 90th percentile |yaw error| at 60 s, 120 s and at the end, the share of drives converged
// within 2 deg at 120 s, and the drives the calibrator calls converged at the end, with how many
// of them are more than 1.5 deg off (issue 5's scenario bound: a converged answer that breaks it
// is a false claim; an unconverged one says its sigma is too large to trust). The first row has
// every effect on; the one before last has every sensor and vehicle effect off but keeps the
// road's grade and bank; the last has the road flat too, so that what is left is the
// estimator's own error. A column before the last counts the drives more than 1.5 deg off at
// the end, converged or not.
//
// With `--altitude` the rows are instead the GNSS altitude's quality, every other effect on:
// not used (`altitude_grade` off), the device's own vertical error (the iPhone 4S's: 5 m,
// correlated over 60 s, which wanders by 5 sqrt(2 / 60) = 0.9 m/sqrt(s), and 0.3 m white),
// smaller ones, and none. The road-tilt filter weighs the altitude by the noise it measures
// from the altitude itself, so the rows show what a better receiver is worth without telling
// the filter.
//
// Usage: error_budget [--drives N] [--minutes M] [--device iphone_4s|iphone_4|modern]
//                     [--scenario urban|highway] [--seed S] [--threads T] [--altitude]
// (defaults: 2 drives, 15 min, iphone_4s, urban, seed 7000, 2 threads).
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include <Eigen/Core>

#include "autocal/autocal.hpp"
#include "autocal/simulation/simulator.hpp"
#include "common.hpp"

namespace ac = autocal;
namespace sim = autocal::simulation;

namespace {

using settings = ac::calibrator<ac::configs::accurate>::settings;

struct row {
  std::string name;
  std::function<void(sim::trip_options&)> change;
  std::function<void(settings&)> configure = [](settings&) {};
};

struct checkpoint {
  double error_deg = 999;
  bool converged = false;
};

using bench::yaw_error_deg;

std::vector<checkpoint> run(const sim::trip_options& o, const std::vector<double>& at,
                            const std::function<void(settings&)>& configure) {
  settings st = ac::calibrator<ac::configs::accurate>::default_settings();
  configure(st);
  ac::calibrator<ac::configs::accurate> cal(st);
  const Eigen::Matrix3d truth = sim::mount_intervals(o.mount).front().r_vs;
  std::vector<checkpoint> out(at.size());
  sim::trip_simulator s(o);
  s.run([&](const ac::imu_sample& x) { cal.push(x); },
        [&](const ac::gps_fix& f) {
          cal.push(f);
          const ac::mount_estimate e = cal.estimate();
          for (std::size_t i = 0; i < at.size(); ++i)
            if (f.t.value() <= at[i] && bench::has_best_guess(e))
              out[i] = {std::abs(yaw_error_deg(e, truth)), e.converged()};
        },
        [](const ac::magnetometer_sample&) {}, [](const sim::truth_sample&) {});
  return out;
}

double quantile(std::vector<double> v, double p) {
  if (v.empty()) return -1;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())))];
}

}  // namespace

int main(int argc, char** argv) {
  int drives = 2;
  double minutes = 15;
  std::string device = "iphone_4s", scenario = "urban";
  std::uint64_t seed = 7000;
  unsigned threads = 2;
  bool altitude = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> const char* {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "error_budget: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--drives") drives = std::max(1, std::atoi(next()));
    else if (a == "--minutes") minutes = std::max(1.0, std::atof(next()));
    else if (a == "--device") device = next();
    else if (a == "--scenario") scenario = next();
    else if (a == "--seed") seed = std::strtoull(next(), nullptr, 10);
    else if (a == "--threads") threads = static_cast<unsigned>(std::max(1, std::atoi(next())));
    else if (a == "--altitude") altitude = true;
    else {
      std::fprintf(stderr, "usage: error_budget [--drives N] [--minutes M] [--device iphone_4s|iphone_4|modern] "
                           "[--scenario urban|highway] [--seed S] [--threads T] [--altitude]\n");
      return 2;
    }
  }
  const sim::scenario kind = scenario == "highway" ? sim::scenario::highway : sim::scenario::urban;
  auto flat_road = [kind](bool grade, bool bank) {
    return [kind, grade, bank](sim::trip_options& t) { t.vehicle.road = bench::flat_road(kind, grade, bank); };
  };
  // The vertical error (sd over the receiver's 60 s correlation) and the white noise of every
  // axis (which the calibrator sees only in the altitude: it reads speed and course).
  const auto receiver = [](double vertical_m, double white_m) {
    return [vertical_m, white_m](sim::trip_options& t) {
      t.device.gnss.vertical_sd = vertical_m * ac::units::meters;
      t.device.gnss.white_sd = white_m * ac::units::meters;
    };
  };
  const std::vector<row> altitude_rows = {
      {"not used (`altitude_grade` off)", [](sim::trip_options&) {},
       [](settings& st) { st.estimator.primary.altitude_grade = false; }},
      {"the device's (5 m over 60 s, 0.9 m/sqrt(s), and 0.3 m white)", [](sim::trip_options&) {}},
      {"1.6 m over 60 s (0.3 m/sqrt(s)) and 0.1 m white", receiver(1.6, 0.1)},
      {"0.55 m over 60 s (0.1 m/sqrt(s)) and 0.05 m white: a dashboard u-blox", receiver(0.55, 0.05)},
      {"exact", receiver(0.0, 0.0)},
  };
  const std::vector<row> effect_rows = {
      {"nothing (every effect on)", [](sim::trip_options&) {}},
      {"lever arm", [](sim::trip_options& t) { t.realism.lever_arm = false; }},
      {"accelerometer/gyro scale and cross-axis errors", [](sim::trip_options& t) { t.realism.scale_errors = false; }},
      {"sensor bias", [](sim::trip_options& t) { t.realism.sensor_bias = false; }},
      {"sensor noise", [](sim::trip_options& t) { t.realism.sensor_noise = false; }},
      {"GNSS errors and latency",
       [](sim::trip_options& t) { t.realism.gnss_errors = t.realism.gnss_latency = false; }},
      {"GNSS Doppler velocity noise (speed and course)",
       [](sim::trip_options& t) { t.device.gnss.velocity_sd = 0.0 * ac::units::meters_per_second; }},
      {"GNSS position errors (correlated and white)",
       [](sim::trip_options& t) {
         t.device.gnss.horizontal_sd = t.device.gnss.vertical_sd = t.device.gnss.white_sd = 0.0 * ac::units::meters;
       }},
      {"GNSS latency", [](sim::trip_options& t) { t.realism.gnss_latency = false; }},
      {"suspension, vibration, bumps, driver noise",
       [](sim::trip_options& t) {
         t.realism.suspension = t.realism.vibration = t.realism.bumps = t.realism.driver_noise = false;
       }},
      {"road grade", flat_road(true, false)},
      {"road bank", flat_road(false, true)},
      {"road grade and bank", flat_road(true, true)},
      {"every sensor and vehicle effect (road kept)",
       [](sim::trip_options& t) { t.realism = sim::realism_switches::none(); }},
      {"all of it, the road's grade and bank too (the estimator's own error)",
       [kind](sim::trip_options& t) {
         t.realism = sim::realism_switches::none();
         t.vehicle.road = bench::flat_road(kind, true, true);
       }},
  };
  const std::vector<row>& rows = altitude ? altitude_rows : effect_rows;
  const std::vector<double> at = {60, 120, minutes * 60};

  std::printf("# Error budget: accurate configuration, %s, %s, %d drive(s) x 11 angles of %.0f min, seed %llu\n\n",
              device.c_str(), scenario.c_str(), drives, minutes, static_cast<unsigned long long>(seed));
  std::printf("| %s | median (p90) \\|err\\| at 60 s | at 120 s | at the end | converged within 2° at 120 s "
              "| > 1.5° at the end | converged at the end (of them > 1.5°) |\n",
              altitude ? "GNSS altitude" : "switched off");
  std::printf("|---|---|---|---|---|---|---|\n");
  for (const row& r : rows) {
    std::vector<sim::trip_options> trips;
    std::uint64_t s = seed;
    for (int angle = -50; angle <= 50; angle += 10)
      for (int k = 0; k < drives; ++k) {
        sim::trip_options t;
        t.seed = ++s;
        t.duration = minutes * 60 * ac::units::seconds;
        t.device = device == "iphone_4" ? sim::iphone_4() : device == "modern" ? sim::modern_phone() : sim::iphone_4s();
        t.vehicle.kind = kind;
        t.mount.initial = sim::mount_from_angles(ac::units::degrees(static_cast<double>(angle)));
        r.change(t);
        trips.push_back(t);
      }
    std::vector<std::vector<checkpoint>> results(trips.size());
    std::atomic<std::size_t> next{0};
    auto work = [&] {
      for (std::size_t i; (i = next++) < trips.size();) results[i] = run(trips[i], at, r.configure);
    };
    std::vector<std::thread> pool;
    for (unsigned k = 0; k < threads; ++k) pool.emplace_back(work);
    for (std::thread& t : pool) t.join();
    std::printf("| %s |", r.name.c_str());
    for (std::size_t c = 0; c < at.size(); ++c) {
      std::vector<double> e;
      for (const auto& res : results) e.push_back(res[c].error_deg);
      std::printf(" %.2f° (%.2f°) |", quantile(e, 0.5), quantile(e, 0.9));
    }
    // res[1] is the 120 s checkpoint, res[2] the end (`at`).
    int good = 0, off_end = 0, converged_end = 0, beyond = 0;
    for (const auto& res : results) {
      good += res[1].converged && res[1].error_deg <= 2 ? 1 : 0;
      off_end += res[2].error_deg > 1.5 ? 1 : 0;
      converged_end += res[2].converged ? 1 : 0;
      beyond += res[2].converged && res[2].error_deg > 1.5 ? 1 : 0;
    }
    std::printf(" %d of %zu | %d | %d (%d) |\n", good, results.size(), off_end, converged_end, beyond);
    std::fflush(stdout);
  }
  return 0;
}
