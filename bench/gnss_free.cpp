// GNSS-free calibration on realistic simulated drives (docs/gnss_free.md).
//
//   gnss_free [--seeds N] [--minutes M] [--threads K] [--quick]
//
// Every drive is simulated (include/autocal/simulation/simulator.hpp), its GNSS fixes are fed
// without speed and course (the GNSS-free case: the accurate configuration falls back), and
// several configurations calibrate it in one pass:
//
//   paper            configs::paper (its 180 deg rule: the screen toward the driver)
//   prior fallback   the accurate configuration's fallback before configs::gnss_free: the
//                    mixture on levelled raw yaw values, forward_hemisphere
//   mixture + turns  the same mixture, the ambiguity from turns (turn_informed<mixture>)
//   gnss_free        configs::gnss_free: straight-line principal axis, ambiguity from turns
//   + turn yaw       configs::gnss_free's yaw combined here, by inverse variance, with the
//                    turns' own yaw (ambiguity().turn_yaw(): the direction of the covariance of
//                    the specific force with the yaw rate), once the sign is sure
//
// Per scenario and configuration it prints: drives, converged at the end, of those the flipped
// ones (|yaw error| > 90 deg) and the |yaw error| of the others (mean, worst), how many drives the turns
// made sure of the sign and the median trip time until then, and the seconds (summed over
// drives, checked once per second) that a converged estimate was reported flipped after the
// turns claimed to be sure (must be 0), and the worst |yaw error| any converged estimate showed
// during the drives (flips aside: how far an early claim of convergence can be off).
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <Eigen/Geometry>

#include "autocal/calibrator.hpp"
#include "autocal/configs/accurate.hpp"
#include "autocal/configs/gnss_free.hpp"
#include "autocal/configs/paper.hpp"
#include "autocal/estimators/turn_informed.hpp"
#include "autocal/simulation/simulator.hpp"
#include "common.hpp"

namespace ac = autocal;
namespace sim = autocal::simulation;

namespace {

/// The accurate configuration's fallback as it was before configs::gnss_free.
using straight_line_gate =
    ac::gates::all_of<ac::gates::heading_rate_below, ac::gates::tilt_change_at_most, ac::gates::acceleration_at_least>;
using mixture_fallback = ac::estimators::gated<
    straight_line_gate,
    ac::estimators::mixture_estimator<ac::mixtures::gaussian_mixture<2>, ac::mixtures::max_peak_density,
                                      ac::mixtures::after_values, ac::yaw::forward_hemisphere>>;
struct prior_fallback : ac::configs::gnss_free {
  using estimator = mixture_fallback;
};
struct mixture_turns : ac::configs::gnss_free {
  using estimator = ac::estimators::turn_informed<mixture_fallback, ac::yaw::turn_direction<>>;
};

constexpr int n_configs = 5;
const char* const config_names[n_configs] = {"paper", "prior fallback", "mixture + turns", "gnss_free",
                                             "+ turn yaw"};

using bench::yaw_error_deg;

struct per_config {
  double error_deg = 0;
  bool converged = false;
  bool has_turns = false;        // the configuration resolves the sign from turns
  double sure_at = -1;           // trip time the turns became sure (-1: never)
  double flipped_once_sure = 0;  // seconds reported flipped (converged) once sure
  double worst_converged = 0;    // worst |yaw error| reported converged during the drive (flips aside)
  std::size_t votes = 0, wrong_votes = 0;  // turns that voted, and those against the true axis
};

struct outcome {
  std::string group;
  per_config c[n_configs];
};

template <class Config>
struct tracked {
  ac::calibrator<Config> cal;
  per_config r{};
  bool combine_turn_yaw = false;
  template <class E>
  static auto evidence_of(const E& e, int) -> decltype(e.evidence().resolved, bool()) {
    return e.evidence().resolved;
  }
  template <class E>
  static bool evidence_of(const E&, long) {
    return false;
  }
  template <class E>
  static constexpr auto turn_aware(int) -> decltype(std::declval<const E&>().evidence(), bool()) {
    return true;
  }
  template <class E>
  static constexpr bool turn_aware(long) {
    return false;
  }
  /// The estimate, and with `combine_turn_yaw` its yaw psi combined with the turns' psi_turn:
  /// psi + w_turn / (w + w_turn) wrap(psi_turn - psi), w = 1 / sigma^2, R_VS = Rz(psi) L.
  ac::mount_estimate estimate() const {
    ac::mount_estimate e = cal.estimate();
    if constexpr (turn_aware<typename ac::calibrator<Config>::estimator_type>(0)) {
      if (!combine_turn_yaw || !e.converged() || !cal.estimator().evidence().resolved) return e;
      const auto ty = cal.estimator().ambiguity().turn_yaw();
      const double s = e.yaw_sigma.value();
      if (!ty || !(ty->sigma > 0) || !(s > 0)) return e;
      const double w = 1 / (s * s), w_turn = 1 / (ty->sigma * ty->sigma);
      const double psi = e.yaw.value() + w_turn / (w + w_turn) * ac::wrap_pi(ty->yaw - e.yaw.value());
      const Eigen::Matrix3d r_vs = ac::rot_z(psi) * cal.estimator().ambiguity().levelling_matrix();
      e.forward_axis_phone = r_vs.row(0).transpose();
    }
    return e;
  }
  void check(double t, const Eigen::Matrix3d& truth) {
    using E = typename ac::calibrator<Config>::estimator_type;
    r.has_turns = turn_aware<E>(0);
    const bool sure = evidence_of(cal.estimator(), 0);
    if (sure && r.sure_at < 0) r.sure_at = t;
    const ac::mount_estimate e = estimate();
    const double err = std::abs(yaw_error_deg(e, truth));
    if (sure && e.converged() && err > 90) r.flipped_once_sure += 1;
    if (e.converged() && err <= 90) r.worst_converged = std::max(r.worst_converged, err);
  }
  per_config finish(const Eigen::Matrix3d& truth) {
    cal.refit();
    if constexpr (turn_aware<typename ac::calibrator<Config>::estimator_type>(0)) {
      // How the turns vote for the true axis (its yaw against the ambiguity's reference).
      const auto& amb = cal.estimator().ambiguity();
      const ac::yaw::turn_evidence ev = amb.evidence(ac::mount_angles(truth, amb.reference()).yaw);
      r.votes = ev.agree + ev.disagree;
      r.wrong_votes = ev.disagree;
    }
    const ac::mount_estimate e = estimate();
    r.error_deg = yaw_error_deg(e, truth);
    r.converged = e.converged();
    return r;
  }
};

outcome run_drive(const sim::trip_options& options, const std::string& group) {
  tracked<ac::configs::paper> paper;
  tracked<prior_fallback> prior;
  tracked<mixture_turns> mixture;
  tracked<ac::configs::gnss_free> gnss_free;
  tracked<ac::configs::gnss_free> with_turn_yaw;
  with_turn_yaw.combine_turn_yaw = true;
  const Eigen::Matrix3d truth = options.mount.initial;
  double next_check = 1;
  sim::trip_simulator simulator(options);
  simulator.run(
      [&](const ac::imu_sample& s) {
        paper.cal.push(s);
        prior.cal.push(s);
        mixture.cal.push(s);
        gnss_free.cal.push(s);
        with_turn_yaw.cal.push(s);
        const double t = s.t.value();
        if (t >= next_check) {
          next_check += 1;
          paper.check(t, truth);
          prior.check(t, truth);
          mixture.check(t, truth);
          gnss_free.check(t, truth);
          with_turn_yaw.check(t, truth);
        }
      },
      [&](const ac::gps_fix& f) {
        ac::gps_fix g = f;  // GNSS-free: a fix without speed (or no fix at all) is the same
        g.speed.reset();
        g.course.reset();
        paper.cal.push(g);
        prior.cal.push(g);
        mixture.cal.push(g);
        gnss_free.cal.push(g);
        with_turn_yaw.cal.push(g);
      },
      [](const ac::magnetometer_sample&) {}, [](const sim::truth_sample&) {});
  outcome o;
  o.group = group;
  o.c[0] = paper.finish(truth);
  o.c[1] = prior.finish(truth);
  o.c[2] = mixture.finish(truth);
  o.c[3] = gnss_free.finish(truth);
  o.c[4] = with_turn_yaw.finish(truth);
  return o;
}

std::vector<outcome> run_all(const std::vector<std::function<outcome()>>& jobs, unsigned threads) {
  std::vector<outcome> results(jobs.size());
  std::atomic<std::size_t> next{0};
  std::mutex print;
  std::size_t done = 0;
  auto worker = [&] {
    for (std::size_t i; (i = next++) < jobs.size();) {
      results[i] = jobs[i]();
      std::lock_guard<std::mutex> lock(print);
      std::fprintf(stderr, "\r%zu/%zu drives", ++done, jobs.size());
    }
  };
  std::vector<std::thread> pool;
  for (unsigned k = 0; k < std::max(1u, threads); ++k) pool.emplace_back(worker);
  for (std::thread& t : pool) t.join();
  std::fprintf(stderr, "\n");
  return results;
}

double median(std::vector<double> v) {
  if (v.empty()) return -1;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

}  // namespace

int main(int argc, char** argv) {
  int seeds = 2;
  double minutes = 15;
  unsigned threads = 2;
  bool quick = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](const char* name) -> const char* {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "gnss_free: %s needs a value\n", name);
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--seeds") seeds = std::max(1, std::atoi(value("--seeds")));
    else if (a == "--minutes") minutes = std::max(1.0, std::atof(value("--minutes")));
    else if (a == "--threads") threads = static_cast<unsigned>(std::max(1, std::atoi(value("--threads"))));
    else if (a == "--quick") quick = true;
    else {
      std::fprintf(stderr, "usage: gnss_free [--seeds N] [--minutes M] [--threads K] [--quick]\n");
      return 2;
    }
  }
  if (quick) {
    seeds = 1;
    minutes = std::min(minutes, 10.0);
  }

  using ac::units::degrees;
  const double pi = ac::pi_v<double>;
  std::vector<std::function<outcome()>> jobs;
  std::vector<std::string> order;
  std::uint64_t seed = 5000;
  auto base = [&](std::uint64_t s) {
    sim::trip_options o;
    o.seed = s;
    o.duration = minutes * 60 * ac::units::seconds;
    o.device = sim::iphone_4s();
    o.vehicle.kind = sim::scenario::urban;
    return o;
  };
  auto add = [&](const std::string& group, const std::vector<Eigen::Matrix3d>& mounts,
                 const std::function<void(sim::trip_options&)>& setup) {
    order.push_back(group);
    for (int k = 0; k < seeds; ++k)
      for (const Eigen::Matrix3d& m : mounts) {
        sim::trip_options o = base(++seed);
        o.mount.initial = m;
        if (setup) setup(o);
        jobs.emplace_back([o, group] { return run_drive(o, group); });
      }
  };
  auto landscape = [&](bool away, int step) {
    std::vector<Eigen::Matrix3d> v;
    for (int yaw = -50; yaw <= 50; yaw += step)
      v.push_back(sim::mount_from_angles(degrees(yaw + (away ? 180.0 : 0.0)), degrees(2), degrees(-1)));
    return v;
  };
  const int step = quick ? 25 : 10;
  add("landscape, screen toward the driver, yaw -50..50", landscape(false, step), nullptr);
  add("landscape, screen away from the driver, yaw -50..50", landscape(true, step), nullptr);
  {
    std::vector<Eigen::Matrix3d> v;
    for (double yaw : {-40.0, 0.0, 40.0})
      for (bool away : {false, true})
        v.push_back(sim::mount_from_angles(degrees(yaw + (away ? 180 : 0)), degrees(-3), degrees(2),
                                           ac::reference_mount::portrait));
    add("portrait, screen toward and away, yaw -40, 0, 40", v, nullptr);
  }
  {
    std::vector<Eigen::Matrix3d> v;
    for (double yaw : {-30.0, 30.0, 150.0, -150.0})
      v.push_back(sim::mount_from_angles(degrees(yaw), degrees(1), degrees(1), ac::reference_mount::flat));
    add("flat, top edge forward and backward", v, nullptr);
  }
  {
    std::vector<Eigen::Matrix3d> v;
    std::srand(77);
    for (int i = 0; i < (quick ? 2 : 6); ++i) v.push_back(Eigen::Quaterniond::UnitRandom().toRotationMatrix());
    add("arbitrary rotation", v, nullptr);
  }
  {
    std::vector<Eigen::Matrix3d> v;
    for (double yaw : {-30.0, 20.0, 160.0, -170.0}) v.push_back(sim::mount_from_angles(degrees(yaw)));
    add("accelerometer bias 0.3 m/s^2 per axis", v, [](sim::trip_options& o) {
      o.device.accelerometer.bias_sd = 0.3 * ac::units::meters_per_second_squared;
    });
    add("iPhone 4 (14 Hz, 3 Hz stretches)", v, [](sim::trip_options& o) { o.device = sim::iphone_4(); });
    add("modern phone (100 Hz, fast attitude filter)", v,
        [](sim::trip_options& o) { o.device = sim::modern_phone(); });
    add("suburban", v, [](sim::trip_options& o) { o.vehicle.kind = sim::scenario::suburban; });
    add("highway (few turns)", v, [](sim::trip_options& o) { o.vehicle.kind = sim::scenario::highway; });
  }
  (void)pi;

  const std::vector<outcome> results = run_all(jobs, threads);

  std::printf("# GNSS-free calibration: %d seed(s), %.0f-min drives (iPhone 4S, urban unless named), "
              "GNSS fixes without speed\n\n",
              seeds, minutes);
  std::printf("| scenario | configuration | drives | converged | of those flipped | yaw error of the "
              "others: mean (worst) | worst while converged | sign sure from turns | median time to sure | s flipped once "
              "sure |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  std::vector<std::vector<double>> all_errors(n_configs);
  std::vector<int> all_flipped(n_configs, 0), all_n(n_configs, 0), all_sure(n_configs, 0), all_conv(n_configs, 0);
  std::vector<double> all_flip_sure(n_configs, 0);
  std::vector<std::size_t> all_votes(n_configs, 0), all_wrong(n_configs, 0);
  std::vector<std::vector<double>> all_times(n_configs);
  for (const std::string& g : order) {
    for (int c = 0; c < n_configs; ++c) {
      int n = 0, conv = 0, flipped = 0, sure = 0;
      double flip_sure = 0, sum = 0, worst = 0, worst_converged = 0;
      int good = 0;
      bool has_turns = false;
      std::vector<double> times;
      for (const outcome& o : results) {
        if (o.group != g) continue;
        const per_config& r = o.c[c];
        ++n;
        has_turns = r.has_turns;
        conv += r.converged ? 1 : 0;
        const double err = std::abs(r.error_deg);
        if (!r.converged) {
          // no claim: neither flipped nor an error
        } else if (err > 90) {
          ++flipped;
        } else {
          sum += err;
          worst = std::max(worst, err);
          ++good;
          all_errors[c].push_back(err);
        }
        if (r.sure_at >= 0) {
          ++sure;
          times.push_back(r.sure_at);
          all_times[c].push_back(r.sure_at);
        }
        flip_sure += r.flipped_once_sure;
        worst_converged = std::max(worst_converged, r.worst_converged);
        all_votes[c] += r.votes;
        all_wrong[c] += r.wrong_votes;
      }
      all_n[c] += n;
      all_conv[c] += conv;
      all_flipped[c] += flipped;
      all_sure[c] += sure;
      all_flip_sure[c] += flip_sure;
      std::printf("| %s | %s | %d | %d | %d | ", c == 0 ? g.c_str() : "", config_names[c], n, conv, flipped);
      if (good > 0) std::printf("%.2f° (%.2f°) | ", sum / good, worst);
      else std::printf("— | ");
      std::printf("%.1f° | ", worst_converged);
      if (has_turns)
        std::printf("%d | %s | %.0f |\n", sure, times.empty() ? "—" : (std::to_string(static_cast<int>(median(times))) + " s").c_str(),
                    flip_sure);
      else
        std::printf("— | — | — |\n");
    }
  }
  std::printf("\n## All scenarios\n\n| configuration | drives | converged | of those flipped | yaw error of "
              "the others: median, mean | sign sure from turns | median time to sure | s flipped once sure | "
              "turn votes against the true axis |\n"
              "|---|---|---|---|---|---|---|---|---|\n");
  for (int c = 0; c < n_configs; ++c) {
    double mean = 0;
    for (double e : all_errors[c]) mean += e;
    mean /= std::max<std::size_t>(1, all_errors[c].size());
    std::printf("| %s | %d | %d | %d | %.2f°, %.2f° | ", config_names[c], all_n[c], all_conv[c], all_flipped[c],
                median(all_errors[c]), mean);
    if (c >= 2)
      std::printf("%d | %.0f s | %.0f | %zu of %zu |\n", all_sure[c], median(all_times[c]), all_flip_sure[c],
                  all_wrong[c], all_votes[c]);
    else
      std::printf("— | — | — | — |\n");
  }
  // Paired: does combining the turns' yaw help (drives where both converged and neither flipped)?
  {
    int better = 0, n = 0;
    double sum = 0, sum2 = 0;
    for (const outcome& o : results) {
      const per_config &a = o.c[3], &b = o.c[4];
      if (!a.converged || !b.converged || std::abs(a.error_deg) > 90 || std::abs(b.error_deg) > 90) continue;
      const double d = std::abs(b.error_deg) - std::abs(a.error_deg);
      ++n;
      better += d < 0 ? 1 : 0;
      sum += d;
      sum2 += d * d;
    }
    const double mean = n ? sum / n : 0;
    const double se = n > 1 ? std::sqrt((sum2 - n * mean * mean) / (n - 1) / n) : 0;
    std::printf("\nPaired, %s against %s (%d drives): |yaw error| smaller in %d, mean difference %+.3f° ± %.3f° "
                "(1 standard error).\n",
                config_names[4], config_names[3], n, better, mean, se);
  }
  return 0;
}
