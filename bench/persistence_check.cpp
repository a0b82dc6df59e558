// Persistence on simulated drives: does a saved calibration survive into the next drive with
// the phone where it was, and what does combining the two drives gain?
//
// Each pair: drive A (seed S + 2k) and drive B (seed S + 2k + 1), different routes and roads,
// the same mount (yaw -50..50 deg across the pairs), the same phone (its constant bias and
// scale errors switched off, or with --one-phone its own scale errors on both). The accurate
// calibrator runs on A; if it converged, its save() is resumed on B. Printed: how many B
// accepted / rejected / still pending the saved mount (each rejection with its reason), and the
// mean |yaw error| of the accepted, combined, against B's calibrator alone (docs/persistence.md).
//
// With --chain K: short drives chained (resume_parameters::chain). Each of N phones (mount yaw
// -50..50 deg) is driven K times (seeds S + 100 n + k), each drive resumed from the previous
// one's save; --turn D turns the phone by D deg about the vertical before its third drive
// (a rotation only the yaw check can see). Printed per drive index: converged, converged more
// than 2 deg off, the error within 2 sigma, mean |yaw error|, each against the same drive
// alone, and the resumes rejected (by which check).
//
// Usage: persistence_check [--pairs N] [--minutes M] [--seed S] [--threads T]
//                          [--chain K] [--turn D] [--phone-errors | --one-phone]
// (defaults: 24 pairs, 6 min (1 min with --chain), seed 6000, 2 threads; --phone-errors keeps
// the bias and scale errors, drawn anew per drive: a new phone each time, a harsher test;
// --one-phone keeps them too, but the scale and cross-axis errors are one phone's on all its
// drives (trip_options::phone_seed: the first drive's seed), the biases drawn per drive (a
// new power-up): a real phone, whose distortion no number of drives averages away).
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <mutex>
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

void drive(ac::calibrator<ac::configs::accurate>& cal, const sim::trip_options& o) {
  sim::trip_simulator s(o);
  s.run([&](const ac::imu_sample& x) { cal.push(x); }, [&](const ac::gps_fix& f) { cal.push(f); },
        [](const ac::magnetometer_sample&) {}, [](const sim::truth_sample&) {});
  cal.refit();
}

/// The phone's constant errors from drive to drive.
enum class phone_model {
  ideal,           ///< none (bias and scale errors off): the same phone, trivially
  new_each_drive,  ///< bias and scale drawn anew per drive (--phone-errors)
  one_phone        ///< scale and cross-axis the phone's own, bias per drive (--one-phone)
};

const char* describe(phone_model m) {
  switch (m) {
    case phone_model::new_each_drive: return "bias and scale drawn anew per drive";
    case phone_model::one_phone: return "one phone's scale errors on all its drives, bias per drive";
    case phone_model::ideal: break;
  }
  return "the same phone, no bias or scale errors";
}

/// One urban iPhone 4S drive, of the phone whose first drive has seed `phone`.
sim::trip_options trip(unsigned long long seed, double minutes, double yaw_deg, phone_model model,
                       unsigned long long phone) {
  sim::trip_options t;
  t.seed = seed;
  t.duration = minutes * 60 * ac::units::seconds;
  t.device = sim::iphone_4s();
  t.vehicle.kind = sim::scenario::urban;
  t.mount.initial = sim::mount_from_angles(ac::units::degrees(yaw_deg));
  t.realism.sensor_bias = model != phone_model::ideal;
  t.realism.scale_errors = model != phone_model::ideal;
  if (model == phone_model::one_phone) t.phone_seed = phone;
  return t;
}

/// Per drive index of the chains.
struct chain_row {
  int converged = 0, converged_off = 0, within_2_sigma = 0, alone_converged = 0, alone_off = 0, alone_within = 0;
  int rejected_yaw = 0, rejected_up = 0, chained = 0;
  double error = 0, alone_error = 0;
};

int run_chains(int phones, int length, double minutes, unsigned long long seed, int threads, double turn,
               phone_model model) {
  std::vector<chain_row> rows(static_cast<std::size_t>(length));
  std::mutex mutex;
  std::atomic<int> next{0};
  auto work = [&] {
    for (int n; (n = next++) < phones;) {
      const double angle = phones > 1 ? -50 + 100.0 * n / (phones - 1) : 0.0;
      std::optional<ac::saved_calibration> saved;
      for (int k = 0; k < length; ++k) {
        const unsigned long long drive_seed =
            seed + 100ull * static_cast<unsigned long long>(n) + static_cast<unsigned long long>(k);
        const sim::trip_options o =
            trip(drive_seed, minutes, angle + (k >= 2 ? turn : 0.0), model, seed + 100ull * static_cast<unsigned>(n));
        ac::calibrator<ac::configs::accurate> cal, alone;
        if (saved) cal.resume(*saved);
        drive(cal, o);
        drive(alone, o);
        saved = cal.save("accurate");
        const Eigen::Matrix3d truth = sim::mount_intervals(o.mount).front().r_vs;
        const ac::mount_estimate e = cal.estimate(), a = alone.estimate();
        auto score = [&](const ac::mount_estimate& x, int& conv, int& off, int& within, double& error) {
          const double err = bench::has_best_guess(x) ? std::abs(yaw_error_deg(x, truth)) : 180.0;
          conv += x.converged();
          off += x.converged() && err > 2;
          within += x.best_guess_sigma && err <= 2 * ac::units::in_degrees(*x.best_guess_sigma);
          error += err;
        };
        const std::lock_guard<std::mutex> lock(mutex);
        chain_row& r = rows[static_cast<std::size_t>(k)];
        score(e, r.converged, r.converged_off, r.within_2_sigma, r.error);
        score(a, r.alone_converged, r.alone_off, r.alone_within, r.alone_error);
        r.chained += e.resume.chained;
        if (e.resume.verdict == ac::resume_verdict::rejected) {
          if (e.resume.reason == ac::resume_reason::yaw_disagrees) ++r.rejected_yaw;
          else ++r.rejected_up;
        }
      }
    }
  };
  std::vector<std::thread> pool;
  for (int i = 0; i < threads; ++i) pool.emplace_back(work);
  for (std::thread& t : pool) t.join();
  char turned[64] = "";
  if (turn != 0) std::snprintf(turned, sizeof turned, ", turned by %g deg before drive 3", turn);
  std::printf("chained short drives, accurate configuration, iphone_4s (%s), %d phones x %d drives of %.1f min "
              "(urban), seed %llu%s\n\n",
              describe(model), phones, length, minutes, seed,
              turned);
  std::printf("| drive | converged (chained / alone) | converged > 2 deg off | within 2 sigma | mean |yaw error| | "
              "chained at the end | resume rejected: yaw / up |\n|---|---|---|---|---|---|---|\n");
  for (int k = 0; k < length; ++k) {
    const chain_row& r = rows[static_cast<std::size_t>(k)];
    std::printf("| %d | %d / %d | %d / %d | %d / %d | %.2f / %.2f deg | %d | %d / %d |\n", k + 1, r.converged,
                r.alone_converged, r.converged_off, r.alone_off, r.within_2_sigma, r.alone_within, r.error / phones,
                r.alone_error / phones, r.chained, r.rejected_yaw, r.rejected_up);
  }
  return 0;
}
}  // namespace

int main(int argc, char** argv) {
  int pairs = 24, threads = 2, chain = 0;
  double minutes = -1, turn = 0;
  phone_model model = phone_model::ideal;
  unsigned long long seed = 6000;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has = i + 1 < argc;
    if (a == "--pairs" && has) pairs = std::atoi(argv[++i]);
    else if (a == "--minutes" && has) minutes = std::atof(argv[++i]);
    else if (a == "--seed" && has) seed = std::strtoull(argv[++i], nullptr, 10);
    else if (a == "--threads" && has) threads = std::atoi(argv[++i]);
    else if (a == "--chain" && has) chain = std::atoi(argv[++i]);
    else if (a == "--turn" && has) turn = std::atof(argv[++i]);
    else if (a == "--phone-errors") model = phone_model::new_each_drive;
    else if (a == "--one-phone") model = phone_model::one_phone;
    else {
      std::fprintf(stderr,
                   "usage: persistence_check [--pairs N] [--minutes M] [--seed S] [--threads T] [--chain K] "
                   "[--turn D] [--phone-errors | --one-phone]\n");
      return 2;
    }
  }
  if (minutes < 0) minutes = chain > 0 ? 1 : 6;
  if (pairs < 1 || !(minutes > 0) || threads < 1 || chain < 0 || !std::isfinite(turn)) {
    std::fprintf(stderr,
                 "persistence_check: --pairs, --minutes and --threads must be positive, --chain not negative\n");
    return 2;
  }
  if (chain > 0) return run_chains(pairs, chain, minutes, seed, threads, turn, model);
  int converged = 0, accepted = 0, rejected = 0, pending = 0, within_2_sigma = 0;
  double error_combined = 0, error_alone = 0;
  std::mutex mutex;
  std::atomic<int> next{0};
  auto work = [&] {
    for (int k; (k = next++) < pairs;) {
      const double angle = pairs > 1 ? -50 + 100.0 * k / (pairs - 1) : 0.0;
      const sim::trip_options a = trip(seed + 2 * k, minutes, angle, model, seed + 2 * k),
                              b = trip(seed + 2 * k + 1, minutes, angle, model, seed + 2 * k);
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
        const double err = std::abs(yaw_error_deg(e, truth));
        error_combined += err;
        within_2_sigma += err <= 2 * ac::units::in_degrees(e.yaw_sigma);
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
  std::printf("persistence, accurate configuration, iphone_4s (%s), %d pairs of %.0f-min urban drives, seed %llu\n",
              describe(model), pairs, minutes, seed);
  std::printf("drives A converged: %d; drives B: %d accepted, %d rejected, %d pending\n", converged, accepted,
              rejected, pending);
  if (accepted > 0)
    std::printf("accepted: mean |yaw error| %.2f deg combined (within 2 sigma: %d), %.2f deg for drive B alone\n",
                error_combined / accepted, within_2_sigma, error_alone / accepted);
  return 0;
}
