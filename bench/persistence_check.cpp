// Persistence on simulated drives: does a saved calibration survive into the next drive with
// the phone where it was, and what does combining the two drives gain?
//
// Each pair: drive A (seed S + 2k) and drive B (seed S + 2k + 1), different routes and roads,
// the same mount (yaw -50..50 deg across the pairs), the same phone (its constant bias and
// scale errors switched off, since the simulator draws them anew per seed). The accurate
// calibrator runs on A; if it converged, its save() is resumed on B. Printed: how many B
// accepted / rejected / still pending the saved mount (each rejection with its reason), and the
// mean |yaw error| of the accepted, combined, against B's calibrator alone (docs/persistence.md).
//
// Usage: persistence_check [--pairs N] [--minutes M] [--seed S] [--threads T]
// (defaults: 24 pairs, 6 min, seed 6000, 2 threads).
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <mutex>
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
using bench::yaw_error_deg;

void drive(ac::calibrator<ac::configs::accurate>& cal, const sim::trip_options& o) {
  sim::trip_simulator s(o);
  s.run([&](const ac::imu_sample& x) { cal.push(x); }, [&](const ac::gps_fix& f) { cal.push(f); },
        [](const ac::magnetometer_sample&) {}, [](const sim::truth_sample&) {});
  cal.refit();
}
}  // namespace

int main(int argc, char** argv) {
  int pairs = 24, threads = 2;
  double minutes = 6;
  unsigned long long seed = 6000;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has = i + 1 < argc;
    if (a == "--pairs" && has) pairs = std::atoi(argv[++i]);
    else if (a == "--minutes" && has) minutes = std::atof(argv[++i]);
    else if (a == "--seed" && has) seed = std::strtoull(argv[++i], nullptr, 10);
    else if (a == "--threads" && has) threads = std::atoi(argv[++i]);
    else {
      std::fprintf(stderr, "usage: persistence_check [--pairs N] [--minutes M] [--seed S] [--threads T]\n");
      return 2;
    }
  }
  if (pairs < 1 || !(minutes > 0) || threads < 1) {
    std::fprintf(stderr, "persistence_check: --pairs, --minutes and --threads must be positive\n");
    return 2;
  }
  int converged = 0, accepted = 0, rejected = 0, pending = 0;
  double error_combined = 0, error_alone = 0;
  std::mutex mutex;
  std::atomic<int> next{0};
  auto work = [&] {
    for (int k; (k = next++) < pairs;) {
      const double angle = pairs > 1 ? -50 + 100.0 * k / (pairs - 1) : 0.0;
      auto trip = [&](unsigned long long s) {
        sim::trip_options t;
        t.seed = s;
        t.duration = minutes * 60 * ac::units::seconds;
        t.device = sim::iphone_4s();
        t.vehicle.kind = sim::scenario::urban;
        t.mount.initial = sim::mount_from_angles(ac::units::degrees(angle));
        t.realism.sensor_bias = false;
        t.realism.scale_errors = false;
        return t;
      };
      const sim::trip_options a = trip(seed + 2 * k), b = trip(seed + 2 * k + 1);
      ac::calibrator<ac::configs::accurate> first;
      drive(first, a);
      if (!first.estimate().converged()) continue;
      const std::optional<ac::saved_calibration> saved = first.save("accurate");
      if (!saved) continue;
      ac::calibrator<ac::configs::accurate> resumed, alone;
      resumed.resume(*saved);
      drive(resumed, b);
      drive(alone, b);
      const Eigen::Matrix3d truth = sim::mount_intervals(b.mount).front().r_vs;
      const ac::mount_estimate e = resumed.estimate();
      const std::lock_guard<std::mutex> lock(mutex);
      ++converged;
      if (e.resume.verdict == ac::resume_verdict::accepted) {
        ++accepted;
        error_combined += std::abs(yaw_error_deg(e, truth));
        error_alone += std::abs(yaw_error_deg(alone.estimate(), truth));
      } else if (e.resume.verdict == ac::resume_verdict::rejected) {
        ++rejected;
        std::printf("pair %d (yaw %+.0f deg): rejected: %s\n", k, angle, ac::describe(e.resume).c_str());
      } else {
        ++pending;
      }
    }
  };
  std::vector<std::thread> pool;
  for (int i = 0; i < threads; ++i) pool.emplace_back(work);
  for (std::thread& t : pool) t.join();
  std::printf("persistence, accurate configuration, iphone_4s, %d pairs of %.0f-min urban drives, seed %llu\n",
              pairs, minutes, seed);
  std::printf("drives A converged: %d; drives B: %d accepted, %d rejected, %d pending\n", converged, accepted,
              rejected, pending);
  if (accepted > 0)
    std::printf("accepted: mean |yaw error| %.2f deg combined, %.2f deg for drive B alone\n",
                error_combined / accepted, error_alone / accepted);
  return 0;
}
