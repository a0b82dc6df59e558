// The magnetometer-compass baseline (magnetics/compass_baseline.hpp) against the calibrator on
// simulated urban drives: the comparison behind the paper's Fig. 10 (Almazán et al. 2013,
// Section IV), as mount yaw errors.
//
// For each device (iPhone 4S, modern 100 Hz phone) and each mount yaw -50..50 deg in 10 deg steps,
// `--drives` urban drives of `--minutes` are simulated with every effect on (the magnetometer's
// hard and soft iron of phone and cabin, interference, drift and noise included), the Earth's
// field set to the WMM2025 value at the start, on 2026-01-01. Three estimators run on each drive:
// the compass baseline (default settings), calibrator<configs::accurate> and
// calibrator<configs::paper>. Printed: a markdown table of |yaw error| at the end of the drive
// against the simulator's true mount (bench/common.hpp): mean, worst, and how often each is off by
// more than 5 deg, plus the compass's mean claimed sigma and spread. Nothing is asserted.
//
// Usage: compass_baseline [--drives N] [--minutes M] [--seed S] [--threads T] [--wmm FILE]
// (defaults: 2 drives per angle, 15 min, seed 9000, 2 threads, tests/data/wmm/WMM2025.COF).
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include <Eigen/Core>

#include "autocal/autocal.hpp"
#include "autocal/simulation/simulator.hpp"
#include "common.hpp"

namespace ac = autocal;
namespace mag = autocal::magnetics;
namespace sim = autocal::simulation;

namespace {

constexpr double trip_year = 2026.0;  // mag::decimal_year(2026, 1, 1)

struct drive {
  sim::trip_options options;
  std::string device;
};

struct outcome {
  double compass = 0, accurate = 0, paper = 0;  // |yaw error|, degrees
  double compass_sigma = 0, compass_spread = 0;
  std::size_t compass_fixes = 0;
  bool compass_converged = false, accurate_converged = false, paper_converged = false;
};

outcome run(const drive& d, const mag::world_magnetic_model& wmm) {
  mag::compass_baseline_settings cs;
  cs.year = trip_year;
  mag::compass_baseline compass(wmm, cs);
  ac::calibrator<ac::configs::accurate> accurate;
  ac::calibrator<ac::configs::paper> paper;
  const Eigen::Matrix3d truth = sim::mount_intervals(d.options.mount).front().r_vs;
  sim::trip_simulator s(d.options);
  s.run(
      [&](const ac::imu_sample& x) {
        compass.push(x);
        accurate.push(x);
        paper.push(x);
      },
      [&](const ac::gps_fix& f) {
        compass.push(f);
        accurate.push(f);
        paper.push(f);
      },
      [&](const ac::magnetometer_sample& m) { compass.push(m); }, [](const sim::truth_sample&) {});
  accurate.refit();
  paper.refit();
  outcome o;
  const ac::mount_estimate c = compass.estimate(), a = accurate.estimate(), p = paper.estimate();
  o.compass = c.status == ac::calibration_status::no_data ? 180.0 : std::abs(bench::yaw_error_deg(c, truth));
  o.accurate = a.status == ac::calibration_status::no_data ? 180.0 : std::abs(bench::yaw_error_deg(a, truth));
  o.paper = p.status == ac::calibration_status::no_data ? 180.0 : std::abs(bench::yaw_error_deg(p, truth));
  o.compass_sigma = ac::units::in_degrees(c.yaw_sigma);
  o.compass_spread = ac::units::in_degrees(c.yaw_spread);
  o.compass_fixes = compass.counters().fixes_used;
  o.compass_converged = c.converged();
  o.accurate_converged = a.converged();
  o.paper_converged = p.converged();
  return o;
}

struct summary {
  double mean = 0, median = 0, worst = 0;
  std::size_t above_5 = 0, n = 0;
};

summary summarise(std::vector<double> v) {
  summary s;
  s.n = v.size();
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  for (const double x : v) {
    s.mean += x;
    s.above_5 += x > 5.0 ? 1 : 0;
  }
  s.mean /= static_cast<double>(v.size());
  s.median = v[v.size() / 2];
  s.worst = v.back();
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  int drives = 2;
  double minutes = 15;
  std::uint64_t seed = 9000;
  unsigned threads = 2;
  std::string wmm_path = std::string(AUTOCAL_SOURCE_DIR) + "/tests/data/wmm/WMM2025.COF";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> const char* {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "compass_baseline: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--drives") drives = std::max(1, std::atoi(next()));
    else if (a == "--minutes") minutes = std::max(1.0, std::atof(next()));
    else if (a == "--seed") seed = std::strtoull(next(), nullptr, 10);
    else if (a == "--threads") threads = static_cast<unsigned>(std::max(1, std::atoi(next())));
    else if (a == "--wmm") wmm_path = next();
    else {
      std::fprintf(stderr, "usage: compass_baseline [--drives N] [--minutes M] [--seed S] [--threads T] [--wmm FILE]\n");
      return 2;
    }
  }
  mag::wmm_coefficients coefficients;
  try {
    coefficients = mag::read_wmm_coefficients(wmm_path);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "compass_baseline: %s\n", e.what());
    return 1;
  }
  const mag::world_magnetic_model wmm(coefficients);

  std::vector<drive> all;
  std::uint64_t s = seed;
  for (const char* device : {"iphone_4s", "modern"})
    for (int angle = -50; angle <= 50; angle += 10)
      for (int k = 0; k < drives; ++k) {
        drive d;
        d.device = device;
        sim::trip_options& t = d.options;
        t.seed = ++s;
        t.duration = minutes * 60 * ac::units::seconds;
        t.device = d.device == "modern" ? sim::modern_phone() : sim::iphone_4s();
        t.vehicle.kind = sim::scenario::urban;
        t.mount.initial = sim::mount_from_angles(ac::units::degrees(static_cast<double>(angle)));
        const ac::geodesy::geodetic_position start{t.vehicle.latitude, t.vehicle.longitude, t.vehicle.altitude};
        t.earth_field = wmm.evaluate(start, trip_year).enu();
        all.push_back(d);
      }
  std::vector<outcome> results(all.size());
  std::atomic<std::size_t> next{0};
  auto work = [&] {
    for (std::size_t i; (i = next++) < all.size();) results[i] = run(all[i], wmm);
  };
  std::vector<std::thread> pool;
  for (unsigned k = 0; k < threads; ++k) pool.emplace_back(work);
  for (std::thread& t : pool) t.join();

  std::printf("# Compass baseline vs calibrator: urban drives of %.0f min, mount yaw -50..50 deg (11 angles x %d), "
              "seed %llu, WMM %s at %.1f\n\n",
              minutes, drives, static_cast<unsigned long long>(seed), coefficients.model_name.c_str(), trip_year);
  std::printf("| device | estimator | mean \\|yaw error\\| | median | worst | off by > 5° | converged |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  for (const char* device : {"iphone_4s", "modern"}) {
    std::vector<double> c, a, p, sigma, spread, fixes;
    std::size_t cc = 0, ca = 0, cp = 0;
    for (std::size_t i = 0; i < all.size(); ++i) {
      if (all[i].device != device) continue;
      c.push_back(results[i].compass);
      a.push_back(results[i].accurate);
      p.push_back(results[i].paper);
      sigma.push_back(results[i].compass_sigma);
      spread.push_back(results[i].compass_spread);
      fixes.push_back(static_cast<double>(results[i].compass_fixes));
      cc += results[i].compass_converged;
      ca += results[i].accurate_converged;
      cp += results[i].paper_converged;
    }
    const char* name = std::string(device) == "modern" ? "modern phone" : "iPhone 4S";
    auto line = [&](const char* estimator, const summary& m, std::size_t converged) {
      std::printf("| %s | %s | %.2f° | %.2f° | %.2f° | %zu of %zu | %zu of %zu |\n", name, estimator, m.mean, m.median,
                  m.worst, m.above_5, m.n, converged, m.n);
    };
    line("compass baseline", summarise(c), cc);
    line("accurate (default)", summarise(a), ca);
    line("paper", summarise(p), cp);
    const summary sg = summarise(sigma), sp = summarise(spread), fx = summarise(fixes);
    std::printf("| %s | (compass: claimed sigma %.2f°, spread of the differences %.1f°, %.0f fixes used, means) | | | | | |\n",
                name, sg.mean, sp.mean, fx.mean);
  }
  return 0;
}
