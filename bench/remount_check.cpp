// Remounts on simulated drives: how soon after the phone is put back is the accurate
// configuration right again, with the old calibration carried through the hand
// (gnss_regression's `carry_through_remount`) and without it?
//
// Drive k (seed S + k, urban, iPhone 4S, 15 min): mount yaw -20 + 10 (k mod 5) deg; picked up at
// half time + 11 k s, 4 s in the hand, put back at yaw 30 - 25 (k mod 3) deg, pitch 5 deg. Both
// calibrators see the same samples. Printed per drive and in summary:
// - the detection delay after the phone settled;
// - the carried estimate when it first appears: its yaw error against the new mount and its
//   sigma (is the error within 2 sigma?), and whether the new data later rejected it;
// - the time after settling from which the estimate stays converged and within 2 deg, for
//   both calibrators, and when three accelerate/brake events (|a| > 0.7 m/s^2) had ended;
// - the same time for the carrying calibrator's best guess alone, converged or not (how far the
//   converged flag, that is the sigma, lags the error).
//
// With --false-alarms, the drives have no remount (mount yaw -50..50 deg) and what is counted
// is the remounts the calibrator detects anyway, on --scenario urban|highway drives of
// --device iphone_4s|iphone_4|modern (the modern profile's attitude filter follows the specific
// force within a second, as Android's does).
//
// Usage: remount_check [--drives N] [--minutes M] [--seed S] [--threads T]
//                      [--false-alarms [--scenario urban|highway] [--device D]]
// (defaults: 24 drives, 15 min, seed 8000, 2 threads).
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <optional>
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
using calibrator = ac::calibrator<ac::configs::accurate>;

/// Time after settling from which an estimate stays converged and within 2 deg (-1: never);
/// with `flag` false, from which its best guess, converged or not, stays within 2 deg.
struct back_within_2 {
  bool flag = true;
  double since = -1;
  void check(double after_settling, const ac::mount_estimate& e, const Eigen::Matrix3d& truth) {
    const bool ok = bench::has_best_guess(e) && (!flag || e.converged()) && std::abs(yaw_error_deg(e, truth)) <= 2;
    if (!ok) since = -1;
    else if (since < 0) since = after_settling;
  }
};

struct outcome {
  double detected = -1;                // s after settling
  std::optional<double> carried_error;  // deg, when the carried estimate first appeared
  double carried_sigma = 0;             // deg
  std::size_t rejections = 0;
  double back_carry = -1, back_fresh = -1, events3 = -1;  // s after settling
  double back_guess = -1;  // the carrying calibrator's best guess alone, s after settling
};

outcome run(const sim::trip_options& o) {
  const std::vector<sim::mount_interval> mounts = sim::mount_intervals(o.mount);
  const Eigen::Matrix3d& truth = mounts.back().r_vs;
  const double settled = mounts.back().placed;
  calibrator::settings fresh_settings = calibrator::default_settings();
  fresh_settings.estimator.primary.carry_through_remount = false;
  calibrator carry, fresh(fresh_settings);
  outcome out;
  back_within_2 with_carry, without, guess{false};
  bool in_event = false;
  int events_after = 0;
  sim::trip_simulator s(o);
  s.run(
      [&](const ac::imu_sample& x) {
        carry.push(x);
        fresh.push(x);
      },
      [&](const ac::gps_fix& f) {
        carry.push(f);
        fresh.push(f);
        const double after = f.t.value() - settled;
        if (after <= 0) return;
        const auto& estimator = carry.estimator().primary();
        if (out.detected < 0 && estimator.remounts() > 0) {
          const std::optional<double> at = estimator.last_remount();
          out.detected = at ? *at - settled : after;
        }
        if (!out.carried_error && estimator.remounts() > 0 && estimator.carried()) {
          const Eigen::Vector3d forward = truth * estimator.carried()->first;
          out.carried_error = std::atan2(forward.y(), forward.x()) * 180 / ac::pi_v<double>;
          out.carried_sigma = estimator.carried()->second * 180 / ac::pi_v<double>;
        }
        const ac::mount_estimate e = carry.estimate();
        with_carry.check(after, e, truth);
        guess.check(after, e, truth);
        without.check(after, fresh.estimate(), truth);
      },
      [](const ac::magnetometer_sample&) {},
      [&](const sim::truth_sample& t) {
        const bool now = std::abs(t.longitudinal_acceleration.value()) > 0.7;
        if (!now && in_event && t.t.value() > settled && ++events_after == 3 && out.events3 < 0)
          out.events3 = t.t.value() - settled;
        in_event = now;
      });
  out.rejections = carry.estimator().primary().carried_rejections();
  out.back_carry = with_carry.since;
  out.back_fresh = without.since;
  out.back_guess = guess.since;
  return out;
}

/// Drive k of the run: seed S + k, M minutes, the given device and scenario.
sim::trip_options trip(unsigned long long seed, int k, double minutes, const std::string& device,
                       const std::string& scenario) {
  sim::trip_options t;
  t.seed = seed + static_cast<unsigned long long>(k);
  t.duration = minutes * 60 * ac::units::seconds;
  t.device = device == "modern" ? sim::modern_phone() : device == "iphone_4" ? sim::iphone_4() : sim::iphone_4s();
  t.vehicle.kind = scenario == "highway" ? sim::scenario::highway : sim::scenario::urban;
  return t;
}

/// Calls job(k) for k = 0 .. drives - 1 on `threads` threads.
template <class Job>
void for_each_drive(int drives, int threads, Job&& job) {
  std::atomic<int> next{0};
  auto work = [&] {
    for (int k; (k = next++) < drives;) job(k);
  };
  std::vector<std::thread> pool;
  for (int i = 0; i < threads; ++i) pool.emplace_back(work);
  for (std::thread& t : pool) t.join();
}

/// Remount-free drives: the remounts detected anyway, per drive and in total.
int count_false_alarms(int drives, double minutes, unsigned long long seed, int threads, const std::string& scenario,
                       const std::string& device) {
  std::vector<std::size_t> found(static_cast<std::size_t>(drives));
  for_each_drive(drives, threads, [&](int k) {
    sim::trip_options t = trip(seed, k, minutes, device, scenario);
    t.mount.initial = sim::mount_from_angles(ac::units::degrees(-50.0 + 10 * (k % 11)));
    calibrator cal;
    sim::trip_simulator s(t);
    s.run([&](const ac::imu_sample& x) { cal.push(x); }, [&](const ac::gps_fix& f) { cal.push(f); },
          [](const ac::magnetometer_sample&) {}, [](const sim::truth_sample&) {});
    found[static_cast<std::size_t>(k)] = cal.estimator().primary().remounts();
  });
  std::size_t total = 0;
  for (std::size_t k = 0; k < found.size(); ++k) {
    if (found[k] > 0) std::printf("drive %zu: %zu remounts detected\n", k, found[k]);
    total += found[k];
  }
  std::printf("false remounts, accurate configuration, %s, %d %s drives of %.0f min (%.1f h), seed %llu: %zu\n",
              device.c_str(), drives, scenario.c_str(), minutes, drives * minutes / 60, seed, total);
  return 0;
}

double median(std::vector<double> v) {
  if (v.empty()) return -1;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}
}  // namespace

int main(int argc, char** argv) {
  int drives = 24, threads = 2;
  double minutes = 15;
  unsigned long long seed = 8000;
  bool false_alarms = false;
  std::string scenario = "urban", device = "iphone_4s";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has = i + 1 < argc;
    if (a == "--drives" && has) drives = std::atoi(argv[++i]);
    else if (a == "--minutes" && has) minutes = std::atof(argv[++i]);
    else if (a == "--seed" && has) seed = std::strtoull(argv[++i], nullptr, 10);
    else if (a == "--threads" && has) threads = std::atoi(argv[++i]);
    else if (a == "--false-alarms") false_alarms = true;
    else if (a == "--scenario" && has) scenario = argv[++i];
    else if (a == "--device" && has) device = argv[++i];
    else {
      std::fprintf(stderr, "usage: remount_check [--drives N] [--minutes M] [--seed S] [--threads T] "
                           "[--false-alarms [--scenario urban|highway] [--device iphone_4s|iphone_4|modern]]\n");
      return 2;
    }
  }
  if (drives < 1 || !(minutes >= 4) || threads < 1) {
    std::fprintf(stderr, "remount_check: --drives and --threads must be positive, --minutes at least 4\n");
    return 2;
  }
  if ((scenario != "urban" && scenario != "highway") ||
      (device != "iphone_4s" && device != "iphone_4" && device != "modern")) {
    std::fprintf(stderr, "remount_check: --scenario urban|highway, --device iphone_4s|iphone_4|modern\n");
    return 2;
  }
  if (false_alarms) return count_false_alarms(drives, minutes, seed, threads, scenario, device);
  std::vector<outcome> results(static_cast<std::size_t>(drives));
  for_each_drive(drives, threads, [&](int k) {
    sim::trip_options t = trip(seed, k, minutes, "iphone_4s", "urban");
    t.mount.initial = sim::mount_from_angles(ac::units::degrees(-20.0 + 10 * (k % 5)));
    sim::remount r;
    r.at = (minutes * 30 + 11 * k) * ac::units::seconds;
    r.mount = sim::mount_from_angles(ac::units::degrees(30.0 - 25 * (k % 3)), ac::units::degrees(5));
    t.mount.remounts.push_back(r);
    results[static_cast<std::size_t>(k)] = run(t);
  });

  std::printf("remounts, accurate configuration, iphone_4s, %d urban drives of %.0f min, seed %llu\n", drives, minutes,
              seed);
  std::printf("drive | detected (s) | carried error (sigma), deg | rejected | within 2 deg again (s): carried, "
              "fresh | best guess alone (s) | 3 events ended (s)\n");
  std::vector<double> detected, back_carry, back_fresh, events3;
  std::vector<double> back_guess;
  int carried = 0, covered = 0, rejected = 0, never_carry = 0, never_fresh = 0, carry60 = 0, fresh60 = 0;
  int guess60 = 0, never_guess = 0;
  double se = 0;
  for (std::size_t k = 0; k < results.size(); ++k) {
    const outcome& r = results[k];
    if (r.carried_error)
      std::printf("%5zu | %12.1f | %+7.2f (%.2f) | %8zu | %6.0f, %6.0f | %6.0f | %6.0f\n", k, r.detected,
                  *r.carried_error, r.carried_sigma, r.rejections, r.back_carry, r.back_fresh, r.back_guess,
                  r.events3);
    else
      std::printf("%5zu | %12.1f | none            | %8zu | %6.0f, %6.0f | %6.0f | %6.0f\n", k, r.detected,
                  r.rejections, r.back_carry, r.back_fresh, r.back_guess, r.events3);
    if (r.back_guess >= 0) {
      back_guess.push_back(r.back_guess);
      guess60 += r.back_guess <= 60;
    } else {
      ++never_guess;
    }
    if (r.detected >= 0) detected.push_back(r.detected);
    if (r.carried_error) {
      ++carried;
      se += *r.carried_error * *r.carried_error;
      covered += std::abs(*r.carried_error) <= 2 * r.carried_sigma;
    }
    rejected += r.rejections > 0;
    if (r.back_carry >= 0) {
      back_carry.push_back(r.back_carry);
      carry60 += r.back_carry <= 60;
    } else {
      ++never_carry;
    }
    if (r.back_fresh >= 0) {
      back_fresh.push_back(r.back_fresh);
      fresh60 += r.back_fresh <= 60;
    } else {
      ++never_fresh;
    }
    if (r.events3 >= 0) events3.push_back(r.events3);
  }
  std::printf("detected: %zu of %d (median %.1f s after settling, worst %.1f s)\n", detected.size(), drives,
              median(detected), detected.empty() ? -1.0 : *std::max_element(detected.begin(), detected.end()));
  if (carried > 0)
    std::printf("carried: %d drives, rms error %.2f deg, error within 2 sigma in %d, rejected later by the new data "
                "in %d\n",
                carried, std::sqrt(se / carried), covered, rejected);
  std::printf("within 2 deg again (converged): carried %.0f s median, %d within 60 s, %d never; fresh start %.0f s "
              "median, %d within 60 s, %d never; three events had ended %.0f s after settling (median)\n",
              median(back_carry), carry60, never_carry, median(back_fresh), fresh60, never_fresh, median(events3));
  std::printf("within 2 deg again (the best guess alone, converged or not): %.0f s median, %d within 60 s, %d never\n",
              median(back_guess), guess60, never_guess);
  return 0;
}
