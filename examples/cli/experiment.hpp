// `autocal experiment`: the paper's experiment (Table I) and autocal's robustness scenarios,
// on simulated drives, for every shipped configuration (the paper's first).
#pragma once

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <autocal/autocal.hpp>
#include <autocal/simulation/simulator.hpp>

namespace cli {

namespace ac = autocal;
namespace sim = autocal::simulation;

/// One simulated drive and what each configuration made of it.
struct drive_outcome {
  std::string group;        // e.g. "iphone_4s" or a scenario name
  double angle_deg = 0;     // the sweep angle (Table I's row)
  int drive = 0;
  struct per_config {
    double error_deg = 0;   // signed yaw error, final estimate
    bool converged = false;
    double sigma_deg = 0;
    double within2_s = -1;  // trip time from which the error stays within 2 deg (-1: never)
    double within5_s = -1;
    int events_at_within2 = -1;  // accelerate/brake events driven by then
    /// The target's moment: 60 s of driving that hold three completed accelerate/brake events,
    /// max(60 s, end of the third event); and whether the estimate was converged within 2 deg
    /// from then on.
    double target_s = -1;
    bool within2_at_target = false;
    /// The same with the error alone, the converged flag aside: the best guess stayed within
    /// 2 deg from the target's moment on (how far the flag's sigma lags the error).
    bool error_within2_at_target = false;
    /// The estimate first called itself converged while more than 2 deg off (a false claim).
    bool first_converged_off2 = false;
    double remount_detected_s = -1;  // accurate only: detection time after the phone settled
    double remount_within2_s = -1;   // time after settling to be within 2 deg again
    double remount_error_within2_s = -1;  // the same with the error alone (flag aside)
    double remount_events3_s = -1;   // time after settling until three more events had ended
  };
  std::vector<per_config> configs;
};

/// Yaw error of an estimate against the true mount: the estimated forward axis in the true
/// vehicle frame, its azimuth (mount-independent; a flipped answer shows as ~180 deg).
inline double yaw_error_deg(const ac::mount_estimate& e, const Eigen::Matrix3d& truth) {
  const Eigen::Vector3d f = truth * e.forward_axis_phone;
  return std::atan2(f.y(), f.x()) * 180 / ac::pi_v<double>;
}

/// Whether the estimate holds a best guess to measure (converged or not): without one the
/// forward axis holds a yaw of 0, which would read as 0 deg off a mount at yaw 0.
inline bool has_best_guess(const ac::mount_estimate& e) { return e.yaw_estimated; }

/// The configurations the experiment runs, in order (the paper's first).
inline const std::vector<std::string>& experiment_configs() {
  static const std::vector<std::string> names{"paper", "general", "accurate"};
  return names;
}

/// Tracks one configuration's calibrator along a drive.
template <class Config>
struct tracked {
  ac::calibrator<Config> cal;
  tracked() = default;
  explicit tracked(const typename ac::calibrator<Config>::settings& s) : cal(s) {}
  double last_outside2 = 0, last_outside5 = 0;
  double last_error_outside2 = 0;  // the error alone, converged or not
  bool converged_once = false, first_converged_off2 = false;
  void check(double t, const Eigen::Matrix3d& truth) {
    const ac::mount_estimate e = cal.estimate();
    const double err = has_best_guess(e) ? std::abs(yaw_error_deg(e, truth)) : 999;
    const bool ok = e.converged();
    if (ok && !converged_once) {
      converged_once = true;
      first_converged_off2 = err > 2;
    }
    if (!ok || err > 2) last_outside2 = t;
    if (err > 2) last_error_outside2 = t;
    if (!ok || err > 5) last_outside5 = t;
  }
};

struct events_counter {
  bool in_event = false;
  int events = 0;
  std::vector<std::pair<double, int>> timeline;  // (time, events so far)
  std::vector<double> ends;                       // when each event ended
  void update(double t, double a_long) {
    const bool now = std::abs(a_long) > 0.7;
    if (now && !in_event) {
      ++events;
      timeline.emplace_back(t, events);
    }
    if (!now && in_event) ends.push_back(t);
    in_event = now;
  }
  /// max(60 s, end of the third event), or -1 when the drive has fewer than three.
  double target() const { return ends.size() >= 3 ? std::max(60.0, ends[2]) : -1.0; }
  int at(double t) const {
    int n = 0;
    for (const auto& [tt, k] : timeline)
      if (tt <= t) n = k;
    return n;
  }
};

/// Simulates one drive and runs the three configurations on it in one pass.
inline drive_outcome run_drive(const sim::trip_options& options, const std::string& group,
                               double angle_deg, int drive,
                               const ac::calibrator<ac::configs::accurate>::settings& accurate_settings =
                                   ac::calibrator<ac::configs::accurate>::default_settings()) {
  tracked<ac::configs::paper> paper;
  tracked<ac::configs::general> general;
  tracked<ac::configs::accurate> accurate(accurate_settings);
  const std::vector<sim::mount_interval> mounts = sim::mount_intervals(options.mount);
  auto truth_at = [&](double t) -> const Eigen::Matrix3d& {
    for (std::size_t i = mounts.size(); i-- > 0;)
      if (t >= mounts[i].placed) return mounts[i].r_vs;
    return mounts.front().r_vs;
  };
  events_counter events;
  double remount_detected = -1;
  std::size_t remounts_seen = 0;
  double remount_within2 = -1, remount_error_within2 = -1;
  const double settled = mounts.size() > 1 ? mounts[1].placed : -1;

  sim::trip_simulator simulator(options);
  simulator.run(
      [&](const ac::imu_sample& s) {
        paper.cal.push(s);
        general.cal.push(s);
        accurate.cal.push(s);
      },
      [&](const ac::gps_fix& f) {
        paper.cal.push(f);
        general.cal.push(f);
        accurate.cal.push(f);
        const double t = f.t.value();
        const Eigen::Matrix3d& truth = truth_at(t);
        paper.check(t, truth);
        general.check(t, truth);
        accurate.check(t, truth);
        if (settled >= 0) {
          const auto& primary = accurate.cal.estimator().primary();
          if (primary.remounts() > remounts_seen) {
            remounts_seen = primary.remounts();
            if (remount_detected < 0 && t >= settled - 1) remount_detected = t - settled;
          }
          if (t > settled) {
            const ac::mount_estimate e = accurate.cal.estimate();
            const bool near = has_best_guess(e) && std::abs(yaw_error_deg(e, truth)) <= 2;
            const bool ok = e.converged() && near;
            if (!ok) remount_within2 = -1;
            else if (remount_within2 < 0) remount_within2 = t - settled;
            if (!near) remount_error_within2 = -1;
            else if (remount_error_within2 < 0) remount_error_within2 = t - settled;
          }
        }
      },
      [&](const ac::magnetometer_sample&) {},
      [&](const sim::truth_sample& t) { events.update(t.t.value(), t.longitudinal_acceleration.value()); });

  drive_outcome out;
  out.group = group;
  out.angle_deg = angle_deg;
  out.drive = drive;
  const double end = options.duration.value();
  const Eigen::Matrix3d& final_truth = mounts.back().r_vs;
  auto finish = [&](auto& tr) {
    tr.cal.refit();
    const ac::mount_estimate e = tr.cal.estimate();
    drive_outcome::per_config r;
    r.error_deg = yaw_error_deg(e, final_truth);
    r.converged = e.converged();
    r.sigma_deg = ac::units::in_degrees(e.yaw_sigma);
    const bool good2 = r.converged && std::abs(r.error_deg) <= 2;
    const bool good5 = r.converged && std::abs(r.error_deg) <= 5;
    r.within2_s = good2 && tr.last_outside2 < end - 1 ? tr.last_outside2 : -1;
    r.within5_s = good5 && tr.last_outside5 < end - 1 ? tr.last_outside5 : -1;
    r.events_at_within2 = r.within2_s >= 0 ? events.at(r.within2_s) : -1;
    r.target_s = events.target();
    r.within2_at_target = r.target_s >= 0 && r.within2_s >= 0 && r.within2_s <= r.target_s;
    r.error_within2_at_target = r.target_s >= 0 && std::abs(r.error_deg) <= 2 && tr.last_error_outside2 < end - 1 &&
                                tr.last_error_outside2 <= r.target_s;
    r.first_converged_off2 = tr.first_converged_off2;
    return r;
  };
  out.configs.push_back(finish(paper));
  out.configs.push_back(finish(general));
  out.configs.push_back(finish(accurate));
  out.configs.back().remount_detected_s = remount_detected;
  out.configs.back().remount_within2_s = remount_within2;
  out.configs.back().remount_error_within2_s = remount_error_within2;
  if (settled >= 0) {
    int after = 0;
    for (double e : events.ends)
      if (e > settled && ++after == 3) {
        out.configs.back().remount_events3_s = e - settled;
        break;
      }
  }
  return out;
}

/// Runs jobs on `threads` workers; results in job order.
inline std::vector<drive_outcome> run_all(const std::vector<std::function<drive_outcome()>>& jobs,
                                          unsigned threads) {
  std::vector<drive_outcome> results(jobs.size());
  std::atomic<std::size_t> next{0};
  std::mutex print;
  std::size_t done = 0;
  auto worker = [&] {
    for (std::size_t i; (i = next++) < jobs.size();) {
      results[i] = jobs[i]();
      std::lock_guard<std::mutex> lock(print);
      ++done;
      std::fprintf(stderr, "\r%zu/%zu drives", done, jobs.size());
    }
  };
  std::vector<std::thread> pool;
  for (unsigned k = 0; k < std::max(1u, threads); ++k) pool.emplace_back(worker);
  for (std::thread& t : pool) t.join();
  std::fprintf(stderr, "\n");
  return results;
}

struct stats {
  double mean_abs = 0, sd = 0, max_abs = 0;
  int n = 0, converged = 0, flipped = 0;
};
inline stats summarise(const std::vector<double>& errors, const std::vector<bool>& converged) {
  stats s;
  s.n = static_cast<int>(errors.size());
  if (s.n == 0) return s;
  for (std::size_t i = 0; i < errors.size(); ++i) {
    s.mean_abs += std::abs(errors[i]);
    s.max_abs = std::max(s.max_abs, std::abs(errors[i]));
    s.converged += converged[i] ? 1 : 0;
    s.flipped += std::abs(errors[i]) > 90 ? 1 : 0;
  }
  s.mean_abs /= s.n;
  double ss = 0;
  for (double e : errors) ss += (std::abs(e) - s.mean_abs) * (std::abs(e) - s.mean_abs);
  s.sd = s.n > 1 ? std::sqrt(ss / (s.n - 1)) : 0;
  return s;
}

/// The paper's Table I: |eps_avg| and sigma in % of 360 deg, iPhone 4 then iPhone 4S.
inline const std::map<int, std::array<double, 4>>& paper_table() {
  static const std::map<int, std::array<double, 4>> t{
      {-50, {2.23, 1.31, 0.81, 1.69}}, {-40, {1.28, 0.84, 1.05, 1.02}}, {-30, {1.19, 0.71, 1.17, 0.94}},
      {-20, {0.84, 0.73, 1.03, 0.76}}, {-10, {0.89, 0.52, 0.29, 0.46}}, {0, {0.93, 0.96, 0.20, 0.43}},
      {10, {0.59, 0.72, 0.39, 0.11}},  {20, {0.67, 0.42, 0.72, 0.66}},  {30, {0.77, 0.45, 0.96, 1.57}},
      {40, {0.89, 3.23, 1.07, 0.80}},  {50, {1.73, 2.34, 0.62, 2.33}}};
  return t;
}

struct experiment_options {
  int drives = 2;
  double minutes = 15;
  bool scenarios = true;
  bool sweep = true;
  unsigned threads = 2;
  std::uint64_t seed = 2013;
  /// The accurate configuration's `converge_sigma` (deg), when not its default: the flag's
  /// trade-off between converging early and calling itself converged while more than 2 deg off.
  std::optional<double> converge_sigma_deg{};
};

inline sim::trip_options base_trip(const sim::device_profile& device, double minutes, std::uint64_t seed) {
  sim::trip_options o;
  o.seed = seed;
  o.duration = minutes * 60 * ac::units::seconds;
  o.device = device;
  o.vehicle.kind = sim::scenario::urban;
  return o;
}

inline void print_sweep(const std::vector<drive_outcome>& results) {
  const std::vector<std::string>& names = experiment_configs();
  std::printf("\n## Table I reproduction: |yaw error| per sweep angle (mean and sd over drives)\n\n");
  std::printf("Unit: %% of 360 deg (the paper's), degrees in brackets. Paper = Almazan et al. Table I.\n\n");
  for (const char* device : {"iphone_4", "iphone_4s"}) {
    const int col = std::string(device) == "iphone_4" ? 0 : 2;
    std::printf("### %s\n\n| yaw | paper's Table I | ", device);
    for (const std::string& n : names) std::printf("%s | ", n.c_str());
    std::printf("\n|---|---|");
    for (std::size_t i = 0; i < names.size(); ++i) std::printf("---|");
    std::printf("\n");
    std::vector<std::vector<double>> typical(names.size());
    std::vector<double> worst(names.size(), 0);
    for (const auto& [angle, row] : paper_table()) {
      std::printf("| %+d | %.2f%% ± %.2f%% | ", angle, row[col], row[col + 1]);
      for (std::size_t c = 0; c < names.size(); ++c) {
        std::vector<double> errs;
        std::vector<bool> conv;
        for (const drive_outcome& d : results)
          if (d.group == device && d.angle_deg == angle) {
            errs.push_back(d.configs[c].error_deg);
            conv.push_back(d.configs[c].converged);
          }
        const stats s = summarise(errs, conv);
        typical[c].push_back(s.mean_abs);
        worst[c] = std::max(worst[c], s.mean_abs);
        std::printf("%.2f%% ± %.2f%% (%.2f°)%s | ", s.mean_abs / 3.6, s.sd / 3.6, s.mean_abs,
                    s.flipped ? " flipped" : "");
      }
      std::printf("\n");
    }
    std::printf("| typ | %.2f%% | ", col == 0 ? 1.09 : 0.76);
    for (std::size_t c = 0; c < names.size(); ++c) {
      double m = 0;
      for (double v : typical[c]) m += v;
      m /= std::max<std::size_t>(1, typical[c].size());
      std::printf("%.2f%% (%.2f°), worst angle %.2f° | ", m / 3.6, m, worst[c]);
    }
    std::printf("\n\n");
  }
}

inline void print_convergence(const std::vector<drive_outcome>& results) {
  const std::vector<std::string>& names = experiment_configs();
  std::printf("## Convergence: trip time until the estimate stays within 2 and 5 deg\n\n");
  std::printf("| configuration | within 5°: median s | within 2°: median s | events by then (median) | "
              "never within 2° | converged within 2° by max(60 s, 3rd event) | within 2° by then, flag aside | "
              "first converged more than 2° off | \\|err\\| <= 2 sigma |\n"
              "|---|---|---|---|---|---|---|---|---|\n");
  for (std::size_t c = 0; c < names.size(); ++c) {
    std::vector<double> t2, t5, ev;
    int never = 0, covered = 0, n = 0, at_target = 0, error_at_target = 0, with_target = 0, false_claims = 0;
    for (const drive_outcome& d : results) {
      const auto& r = d.configs[c];
      ++n;
      if (r.within2_s >= 0) {
        t2.push_back(r.within2_s);
        ev.push_back(r.events_at_within2);
      } else {
        ++never;
      }
      if (r.within5_s >= 0) t5.push_back(r.within5_s);
      if (r.target_s >= 0) {
        ++with_target;
        at_target += r.within2_at_target ? 1 : 0;
        error_at_target += r.error_within2_at_target ? 1 : 0;
      }
      if (r.converged && std::abs(r.error_deg) <= 2 * std::max(r.sigma_deg, 1e-9)) ++covered;
      if (r.first_converged_off2) ++false_claims;
    }
    auto median = [](std::vector<double> v) {
      if (v.empty()) return -1.0;
      std::sort(v.begin(), v.end());
      return v[v.size() / 2];
    };
    std::printf("| %s | %.0f | %.0f | %.0f | %d of %d | %d of %d | %d of %d | %d of %d | %.0f%% |\n",
                names[c].c_str(), median(t5), median(t2), median(ev), never, n, at_target, with_target,
                error_at_target, with_target, false_claims, n, 100.0 * covered / std::max(1, n));
  }
  std::printf("\n");
}

inline void print_scenarios(const std::vector<drive_outcome>& results, const std::vector<std::string>& order) {
  const std::vector<std::string>& names = experiment_configs();
  std::printf("## Scenarios: |yaw error| (mean, worst) over drives, converged share, flipped\n\n| scenario | ");
  for (const std::string& n : names) std::printf("%s | ", n.c_str());
  std::printf("\n|---|");
  for (std::size_t i = 0; i < names.size(); ++i) std::printf("---|");
  std::printf("\n");
  for (const std::string& g : order) {
    std::printf("| %s | ", g.c_str());
    for (std::size_t c = 0; c < names.size(); ++c) {
      std::vector<double> errs;
      std::vector<bool> conv;
      for (const drive_outcome& d : results)
        if (d.group == g) {
          errs.push_back(d.configs[c].error_deg);
          conv.push_back(d.configs[c].converged);
        }
      const stats s = summarise(errs, conv);
      std::printf("%.2f° (worst %.2f°), %d/%d conv.%s | ", s.mean_abs, s.max_abs, s.converged, s.n,
                  s.flipped ? (" " + std::to_string(s.flipped) + " flipped").c_str() : "");
    }
    std::printf("\n");
  }
  // Remount timing (accurate).
  std::vector<double> det, back, back_error, ev3;
  int missed = 0;
  for (const drive_outcome& d : results)
    if (d.group == "remount") {
      const auto& r = d.configs.back();
      if (r.remount_detected_s >= 0) det.push_back(r.remount_detected_s);
      else ++missed;
      if (r.remount_within2_s >= 0) back.push_back(r.remount_within2_s);
      if (r.remount_error_within2_s >= 0) back_error.push_back(r.remount_error_within2_s);
      if (r.remount_events3_s >= 0) ev3.push_back(r.remount_events3_s);
    }
  if (!det.empty() || missed) {
    std::sort(det.begin(), det.end());
    std::sort(back.begin(), back.end());
    std::sort(ev3.begin(), ev3.end());
    auto list = [](const std::vector<double>& v) {
      std::string each;
      for (double b : v) each += (each.empty() ? "" : ", ") + std::to_string(static_cast<int>(std::lround(b)));
      return each;
    };
    std::printf("\nRemount (accurate): detected in %zu of %zu drives, %.1f s after the phone settled "
                "(worst %.1f s); within 2 deg again %.0f s after settling (median, %zu drives: %s s); three "
                "accelerate/brake events had ended %.0f s after settling (median).\n",
                det.size(), det.size() + missed, det.empty() ? -1.0 : det[det.size() / 2],
                det.empty() ? -1.0 : det.back(), back.empty() ? -1.0 : back[back.size() / 2], back.size(),
                list(back).c_str(), ev3.empty() ? -1.0 : ev3[ev3.size() / 2]);
    std::sort(back_error.begin(), back_error.end());
    std::printf("The best guess alone, converged or not, was within 2 deg for good %s s after settling "
                "(%zu of %zu drives).\n",
                list(back_error).c_str(), back_error.size(), det.size() + missed);
  }
  std::printf("\n");
}

inline int experiment(const experiment_options& o) {
  std::vector<std::function<drive_outcome()>> jobs;
  ac::calibrator<ac::configs::accurate>::settings accurate = ac::calibrator<ac::configs::accurate>::default_settings();
  if (o.converge_sigma_deg) accurate.estimator.primary.converge_sigma = ac::units::degrees(*o.converge_sigma_deg);
  const double deg = ac::pi_v<double> / 180;
  std::uint64_t seed = o.seed;
  if (o.sweep) {
    for (const char* device : {"iphone_4", "iphone_4s"})
      for (int angle = -50; angle <= 50; angle += 10)
        for (int k = 0; k < o.drives; ++k) {
          sim::trip_options t = base_trip(std::string(device) == "iphone_4" ? sim::iphone_4() : sim::iphone_4s(),
                                          o.minutes, ++seed);
          t.mount.initial = sim::mount_from_angles(ac::units::degrees(angle));
          jobs.emplace_back([t, device, angle, k, accurate] { return run_drive(t, device, angle, k, accurate); });
        }
  }
  std::vector<std::string> scenario_order;
  if (o.scenarios) {
    auto add = [&](const std::string& name, std::function<void(sim::trip_options&, int)> setup) {
      scenario_order.push_back(name);
      for (int k = 0; k < std::max(3, o.drives * 2); ++k) {
        sim::trip_options t = base_trip(sim::iphone_4s(), o.minutes, ++seed);
        t.mount.initial = sim::mount_from_angles(ac::units::degrees(-40 + 20 * (k % 5)));
        setup(t, k);
        jobs.emplace_back([t, name, k, accurate] { return run_drive(t, name, 0, k, accurate); });
      }
    };
    add("urban, iPhone 4S", [](sim::trip_options&, int) {});
    add("hilly (grades to 7 deg)", [](sim::trip_options& t, int) {
      sim::road_spec r = sim::road_spec_for(sim::scenario::urban);
      r.grade_sd = 0.07;
      r.max_grade = 0.123;
      t.vehicle.road = r;
    });
    add("accelerometer bias 0.3 m/s^2 per axis", [](sim::trip_options& t, int) {
      t.device.accelerometer.bias_sd = 0.3 * ac::units::meters_per_second_squared;
    });
    add("GPS latency 0.6 s and 60 s outages", [](sim::trip_options& t, int) {
      t.device.gnss.latency = 0.6 * ac::units::seconds;
      t.gnss_outages.push_back({120.0 * ac::units::seconds, 60.0 * ac::units::seconds});
      t.gnss_outages.push_back({420.0 * ac::units::seconds, 60.0 * ac::units::seconds});
    });
    add("phone lying flat", [deg](sim::trip_options& t, int k) {
      t.mount.initial = sim::mount_from_angles(ac::units::degrees(-60.0 + 37 * k), {}, {},
                                               ac::reference_mount::flat);
      (void)deg;
    });
    add("arbitrary rotation", [](sim::trip_options& t, int k) {
      std::srand(1000 + k);
      t.mount.initial = Eigen::Quaterniond::UnitRandom().toRotationMatrix();
    });
    add("highway only", [](sim::trip_options& t, int) { t.vehicle.kind = sim::scenario::highway; });
    add("iPhone 4 (3 Hz stretches)", [](sim::trip_options& t, int) { t.device = sim::iphone_4(); });
    add("remount", [](sim::trip_options& t, int k) {
      sim::remount r;
      r.at = (t.duration.value() / 2) * ac::units::seconds;
      r.mount = sim::mount_from_angles(ac::units::degrees(30.0 - 25 * (k % 3)), ac::units::degrees(5));
      t.mount.remounts.push_back(r);
    });
  }
  const std::vector<drive_outcome> results = run_all(jobs, o.threads);
  std::vector<drive_outcome> sweep, scen;
  for (const drive_outcome& d : results) (d.group == "iphone_4" || d.group == "iphone_4s" ? sweep : scen).push_back(d);
  std::printf("# autocal experiment: %d drive(s) of %.0f min per angle and device, seed %llu\n", o.drives,
              o.minutes, static_cast<unsigned long long>(o.seed));
  if (o.converge_sigma_deg)
    std::printf("\nThe accurate configuration calls itself converged at a yaw sigma of %.2f deg (default %.2f deg).\n",
                *o.converge_sigma_deg,
                ac::units::in_degrees(ac::calibrator<ac::configs::accurate>::default_settings().estimator.primary.converge_sigma));
  if (!sweep.empty()) {
    print_sweep(sweep);
    print_convergence(sweep);
  }
  if (!scen.empty()) print_scenarios(scen, scenario_order);
  return 0;
}

}  // namespace cli
