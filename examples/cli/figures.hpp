// `autocal figures [OUT_DIR]`: the paper's Figs. 4, 7, 8 and 10 (Almazan, Bergasa et al., IV 2013)
// from one simulated urban drive, calibrated with the paper's configuration (Figs. 4, 7, 8) and
// with the accurate configuration beside the magnetometer compass (Fig. 10). Writes the data
// (*.dat), the gnuplot scripts (*.gp) and, when gnuplot is installed, the PNGs into OUT_DIR.
// Every script reads its data by a relative name: `cd OUT_DIR && gnuplot fig8_histogram.gp`
// redraws a figure by hand. See docs/figures.md.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <autocal/autocal.hpp>
#include <autocal/simulation/simulator.hpp>

namespace cli {

namespace figures_detail {

namespace ac = autocal;
namespace fs = std::filesystem;

constexpr double rad2deg = 180.0 / ac::pi_v<double>;

/// The drive of the figures: fixed (seed 1, the simulator's default), so that the PNGs in
/// docs/img are reproducible.
constexpr std::uint64_t default_seed = 1;
constexpr double duration_s = 600.0;
constexpr double true_yaw_deg = 20.0;
constexpr double fig4_window_s = 60.0;
constexpr double fig7_window_s = 180.0;

/// An angle in degrees moved into [-90, 270): the paper configuration's estimate lies in
/// [-90, 90) (forward_hemisphere), so both clusters, psi and psi + 180, show unsplit.
inline double display_deg(double deg) {
  double d = std::fmod(deg + 90.0, 360.0);
  if (d < 0) d += 360.0;
  return d - 90.0;
}
/// x - mu wrapped to [-180, 180), degrees.
inline double wrapped_difference_deg(double x, double mu) {
  double d = std::fmod(x - mu + 180.0, 360.0);
  if (d < 0) d += 360.0;
  return d - 180.0;
}
inline double normal_pdf(double d, double sigma) {
  return std::exp(-0.5 * d * d / (sigma * sigma)) / (sigma * std::sqrt(2 * ac::pi_v<double>));
}

/// One IMU sample as the pipeline saw it (Kalman input and output, raw yaw, gate).
struct sample_row {
  double t = 0;
  double raw_y = 0, raw_z = 0, filtered_y = 0, filtered_z = 0;        // m/s^2, Android sign
  double raw_roll = 0, raw_pitch = 0, filtered_roll = 0, filtered_pitch = 0;  // degrees
  bool attitude = false, used = false, passed = false;
  double psi_deg = 0;
};

/// Start of the window of `length` seconds (steps of 5 s, inside [10 s, end]) with the highest
/// score(start).
template <class Score>
double best_window(double length, Score score) {
  double best = 10.0, best_score = -1;
  for (double s = 10.0; s + length <= duration_s; s += 5.0) {
    const double v = score(s);
    if (v > best_score) {
      best_score = v;
      best = s;
    }
  }
  return best;
}

/// A path for a POSIX shell, single-quoted.
inline std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) {
    if (c == '\'') q += "'\\''";
    else q += c;
  }
  return q + "'";
}

/// The terminal lines every script starts with (pngcairo when gnuplot has it, else png).
inline std::string terminal(const char* png, int width, int height) {
  char b[512];
  std::snprintf(b, sizeof b,
                "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {\n"
                "  set terminal pngcairo size %d,%d enhanced font 'Sans,10'\n"
                "} else {\n"
                "  set terminal png size %d,%d enhanced\n"
                "}\n"
                "set encoding utf8\n"
                "set output '%s'\n",
                width, height, width, height, png);
  return b;
}


/// Fig. 10's date: the drive is taken to be on 2026-01-01 (decimal year 2026.0, inside WMM2025).
constexpr double fig10_year = 2026.0;

inline bool write_text(const fs::path& p, const std::string& text) {
  std::FILE* f = std::fopen(p.c_str(), "w");
  if (!f) return false;
  const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  return std::fclose(f) == 0 && ok;
}

}  // namespace figures_detail

/// Simulates the drive, calibrates it and writes Figs. 4, 7, 8 and 10 into out_dir.
inline int figures(const std::string& out_dir, std::uint64_t seed = figures_detail::default_seed) {
  namespace fd = figures_detail;
  namespace ac = autocal;
  namespace sim = autocal::simulation;
  namespace fs = std::filesystem;
  using fd::rad2deg;

  const fs::path out = out_dir.empty() ? fs::path("docs/img") : fs::path(out_dir);
  std::error_code ec;
  fs::create_directories(out, ec);
  if (!fs::is_directory(out)) {
    std::fprintf(stderr, "autocal figures: cannot create '%s'\n", out.c_str());
    return 1;
  }

  // The drive: urban (the simulator's default), iPhone 4S at 20 Hz, mount yaw 20 deg, 10 min.
  sim::trip_options o;
  o.seed = seed;
  o.device = sim::iphone_4s();
  o.duration = fd::duration_s * ac::units::seconds;
  o.mount.initial = sim::mount_from_angles(ac::units::degrees(fd::true_yaw_deg));
  // Fig. 10: the WMM2025 field at the start on the figure's date (only the magnetometer's samples
  // depend on it: Figs. 4, 7 and 8 are as they were with the simulator's default field).
  const ac::magnetics::world_magnetic_model wmm = ac::magnetics::wmm2025();
  {
    const ac::geodesy::geodetic_position start{o.vehicle.latitude, o.vehicle.longitude, o.vehicle.altitude};
    o.earth_field = wmm.evaluate(start, fd::fig10_year).enu();
  }

  using config = ac::configs::paper;
  ac::calibrator<config> cal;
  ac::gravity::landscape_angles::type<double> landscape{};
  std::vector<fd::sample_row> rows;
  rows.reserve(static_cast<std::size_t>(fd::duration_s * 21) + 16);
  std::vector<std::pair<double, double>> longitudinal;  // truth: (t, a_long m/s^2)

  // Fig. 10: the vehicle's world yaw from autocal (accurate configuration: the phone's attitude
  // aligned to the GNSS course at each fix through the mount, pose.hpp) and from the compass
  // (magnetometer + up + WMM declination through the same mount), against the truth.
  ac::calibrator<ac::configs::accurate> accurate;
  ac::magnetics::compass_baseline_settings compass_settings;
  compass_settings.year = fd::fig10_year;
  ac::magnetics::compass_baseline compass(wmm, compass_settings);
  struct world_yaw_row {
    double t, truth, autocal, compass;  // degrees clockwise from north, [0, 360); NaN: none
  };
  std::vector<world_yaw_row> fig10;
  fig10.reserve(static_cast<std::size_t>(fd::duration_s * 5) + 16);
  double truth_heading = std::nan("");
  bool accurate_converged = false, aligned = false;
  double converged_at = std::nan("");
  Eigen::Quaterniond r_vs_now = Eigen::Quaterniond::Identity();
  Eigen::Quaterniond align = Eigen::Quaterniond::Identity();  // R_WS R_LS^T at the latest fix
  std::optional<Eigen::Quaterniond> last_attitude;
  std::size_t imu_count = 0;
  auto heading_deg = [&](const Eigen::Vector3d& enu) {
    double h = std::atan2(enu.x(), enu.y()) * rad2deg;
    return h < 0 ? h + 360.0 : h;
  };

  std::printf("simulating a %.0f s urban drive (iPhone 4S, 20 Hz, mount yaw %.0f deg, seed %llu)\n",
              fd::duration_s, fd::true_yaw_deg, static_cast<unsigned long long>(seed));
  sim::trip_simulator simulator(o);
  simulator.run(
      [&](const ac::imu_sample& s) {
        cal.push(s);
        accurate.push(s);
        compass.push(s);
        if (s.attitude) last_attitude = s.attitude->normalized();
        // Fig. 10 at 5 Hz (every 4th sample of the 20 Hz log), once the accurate estimate has
        // converged and a fix has aligned the attitude.
        if (accurate_converged && aligned && last_attitude && imu_count++ % 4 == 0) {
          const Eigen::Vector3d forward_phone = r_vs_now.toRotationMatrix().row(0).transpose();
          const Eigen::Vector3d forward_world = align * (*last_attitude * forward_phone);
          const ac::magnetics::compass_heading h = compass.vehicle_heading(r_vs_now);
          double c = h.ok() ? h.true_heading.value() * rad2deg : std::nan("");
          if (c < 0) c += 360.0;
          fig10.push_back({s.t.value(), truth_heading, heading_deg(forward_world), c});
        }
        const ac::sample_trace<double>& tr = cal.last_sample();
        fd::sample_row r;
        r.t = s.t.value();
        const Eigen::Vector3d f = s.specific_force.si<double>();
        r.raw_y = f.y();
        r.raw_z = f.z();
        r.attitude = tr.attitude_valid;
        if (tr.attitude_valid) {
          // The filter's attitude input: roll_S, pitch_S of the attitude source's up vector;
          // its output: the same angles of the filtered up (the landscape_angles signal).
          const Eigen::Vector3d up_raw = tr.phone_to_level.conjugate() * Eigen::Vector3d::UnitZ();
          const auto raw = landscape.attitude_signal(up_raw);
          const auto filtered = landscape.attitude_signal(tr.up);
          r.raw_roll = raw(0) * rad2deg;
          r.raw_pitch = raw(1) * rad2deg;
          r.filtered_roll = filtered(0) * rad2deg;
          r.filtered_pitch = filtered(1) * rad2deg;
          r.filtered_y = tr.specific_force_filtered.y();
          r.filtered_z = tr.specific_force_filtered.z();
        }
        r.used = tr.used;
        r.passed = tr.passed_gate;
        r.psi_deg = tr.raw_yaw * rad2deg;
        rows.push_back(r);
      },
      [&](const ac::gps_fix& fix) {
        cal.push(fix);
        accurate.push(fix);
        compass.push(fix);
        const ac::mount_estimate e = accurate.estimate();
        if (e.converged() && !accurate_converged) {
          accurate_converged = true;
          converged_at = fix.t.value();
        }
        if (accurate_converged) r_vs_now = e.rotation_vs;
        // pose.hpp: R_WS = Rz(delta) R_LS with the vehicle's forward axis at the GNSS course,
        // aligned at fixes fast enough for a good course (the compass's 4 m/s: 0.1 m/s Doppler
        // noise is 1.4 deg there); between them and at stops the attitude carries the heading.
        if (accurate_converged && last_attitude && fix.course && fix.speed &&
            fix.speed->value() >= compass_settings.min_speed.value()) {
          const Eigen::Quaterniond r_ws = ac::phone_attitude_in_world<double>(
              *last_attitude, r_vs_now.toRotationMatrix(), fix.course->value());
          align = (r_ws * last_attitude->conjugate()).normalized();
          aligned = true;
        }
      },
      [&](const ac::magnetometer_sample& m) { compass.push(m); },
      [&](const sim::truth_sample& t) {
        longitudinal.emplace_back(t.t.value(), t.longitudinal_acceleration.value());
        truth_heading = t.heading.value() * rad2deg;
      });
  cal.refit();
  const ac::mount_estimate estimate = cal.estimate();
  const double estimate_deg = ac::units::in_degrees(estimate.yaw);

  // ---- Fig. 4: the 60 s with the most accelerate/brake events (truth |a_long| > 0.7 m/s^2
  // entered), ties to the larger integral of |a_long|.
  auto events_in = [&](double a, double b) {
    int n = 0;
    bool in = false;
    double integral = 0;
    for (const auto& [t, al] : longitudinal) {
      if (t < a || t >= b) continue;
      const bool now = std::abs(al) > 0.7;
      if (now && !in) ++n;
      in = now;
      integral += std::abs(al);
    }
    return n + integral * 1e-6;
  };
  const double w4 = fd::best_window(fd::fig4_window_s, [&](double s) { return events_in(s, s + fd::fig4_window_s); });
  // ---- Fig. 7: the 3 minutes with the most gated samples.
  const double w7 = fd::best_window(fd::fig7_window_s, [&](double s) {
    return static_cast<double>(std::count_if(rows.begin(), rows.end(), [&](const fd::sample_row& r) {
      return r.passed && r.t >= s && r.t < s + fd::fig7_window_s;
    }));
  });

  std::vector<fs::path> written;
  auto open = [&](const char* name) -> std::FILE* {
    const fs::path p = out / name;
    std::FILE* f = std::fopen(p.c_str(), "w");
    if (!f) std::fprintf(stderr, "autocal figures: cannot write '%s'\n", p.c_str());
    else written.push_back(p);
    return f;
  };
  auto script = [&](const char* name, const std::string& text) {
    const fs::path p = out / name;
    if (!fd::write_text(p, text)) {
      std::fprintf(stderr, "autocal figures: cannot write '%s'\n", p.c_str());
      return false;
    }
    written.push_back(p);
    return true;
  };
  char b[2048];

  // Fig. 4 data.
  {
    std::FILE* f = open("fig4_kalman.dat");
    if (!f) return 1;
    std::fprintf(f, "# Fig. 4: Kalman filter (Eq. 1) input and output, paper configuration (Q 1e-5 g^2, R 1 g^2\n"
                    "# for acceleration; Q 0.1, R 1 rad^2 for roll and pitch). Acceleration m/s^2, Android sign;\n"
                    "# roll_S, pitch_S degrees (landscape angles of Fig. 5).\n"
                    "# t_s raw_y filtered_y raw_z filtered_z raw_roll filtered_roll raw_pitch filtered_pitch\n");
    for (const fd::sample_row& r : rows) {
      if (!r.attitude || r.t < w4 || r.t >= w4 + fd::fig4_window_s) continue;
      std::fprintf(f, "%.3f %.5f %.5f %.5f %.5f %.4f %.4f %.4f %.4f\n", r.t, r.raw_y, r.filtered_y, r.raw_z,
                   r.filtered_z, r.raw_roll, r.filtered_roll, r.raw_pitch, r.filtered_pitch);
    }
    std::fclose(f);
  }
  std::snprintf(b, sizeof b,
                "set multiplot layout 2,2 title 'Fig. 4: Kalman filter input (blue) and output (red), "
                "simulated iPhone 4S, t = %.0f-%.0f s'\n"
                "set grid\n"
                "set key at screen 0.5,0.925 center horizontal\n"
                "set tmargin 4\n"
                "set xrange [%.0f:%.0f]\n"
                "set xlabel 'time (s)'\n"
                "set ylabel 'a_{Y_S} (m/s^2)'\n"
                "plot 'fig4_kalman.dat' u 1:2 w l lw 1 lc rgb '#1f4fd8' t 'raw (input)', "
                "'' u 1:3 w l lw 2 lc rgb '#d81f1f' t 'Kalman (output)'\n"
                "unset key\n"
                "set ylabel 'a_{Z_S} (m/s^2)'\n"
                "plot 'fig4_kalman.dat' u 1:4 w l lw 1 lc rgb '#1f4fd8' t 'raw (input)', "
                "'' u 1:5 w l lw 2 lc rgb '#d81f1f' t 'Kalman (output)'\n"
                "set ylabel 'roll_S (deg)'\n"
                "plot 'fig4_kalman.dat' u 1:6 w l lw 1 lc rgb '#1f4fd8' t 'raw (input)', "
                "'' u 1:7 w l lw 2 lc rgb '#d81f1f' t 'Kalman (output)'\n"
                "set ylabel 'pitch_S (deg)'\n"
                "plot 'fig4_kalman.dat' u 1:8 w l lw 1 lc rgb '#1f4fd8' t 'raw (input)', "
                "'' u 1:9 w l lw 2 lc rgb '#d81f1f' t 'Kalman (output)'\n"
                "unset multiplot\n",
                w4, w4 + fd::fig4_window_s, w4, w4 + fd::fig4_window_s);
  if (!script("fig4_kalman.gp", fd::terminal("fig4_kalman.png", 900, 650) + b)) return 1;

  // Fig. 7 data.
  std::size_t fig7_points = 0;
  {
    std::FILE* f = open("fig7_raw_yaw.dat");
    if (!f) return 1;
    std::fprintf(f, "# Fig. 7: raw yaw psi (Eq. 6, the candidate mount yaw) of the samples that passed the four\n"
                    "# straight-line conditions (|dyaw_S| < 0.04 deg, |droll_S| <= 1 deg, |dpitch_S| <= 1 deg,\n"
                    "# |a_YZ_V| >= 0.4 m/s^2). Degrees in [-90, 270).\n"
                    "# t_s psi_deg\n");
    for (const fd::sample_row& r : rows) {
      if (!r.passed || r.t < w7 || r.t >= w7 + fd::fig7_window_s) continue;
      std::fprintf(f, "%.3f %.3f\n", r.t, fd::display_deg(r.psi_deg));
      ++fig7_points;
    }
    std::fclose(f);
  }
  std::snprintf(b, sizeof b,
                "set title 'Fig. 7: raw yaw per sample with the straight-line conditions (%zu samples in 3 min)'\n"
                "set grid\n"
                "set key below horizontal maxcols 3 width -2\n"
                "set xrange [%.0f:%.0f]\n"
                "set yrange [-90:270]\n"
                "set ytics 30\n"
                "set xlabel 'time (s)'\n"
                "set ylabel 'raw yaw ψ (deg)'\n"
                "plot 'fig7_raw_yaw.dat' u 1:2 w p pt 7 ps 0.5 lc rgb '#1f4fd8' t 'raw yaw (passed gates)', "
                "%.1f w l dt 2 lw 1.5 lc rgb '#1a9e1a' t 'true mount yaw %.0f deg', "
                "%.1f w l dt 3 lw 1.5 lc rgb '#1a9e1a' t 'true + 180 = %.0f deg (braking)'\n",
                fig7_points, w7, w7 + fd::fig7_window_s, fd::true_yaw_deg, fd::true_yaw_deg,
                fd::true_yaw_deg + 180.0, fd::true_yaw_deg + 180.0);
  if (!script("fig7_raw_yaw.gp", fd::terminal("fig7_raw_yaw.png", 900, 500) + b)) return 1;

  // Fig. 8: the mixture's own histogram (720 bins of 0.5 deg, shown in 2 deg bins) and fit.
  const auto& mixture = cal.estimator().mixture();
  const auto& fit = mixture.last_fit();
  const ac::mixtures::max_peak_density::type<double> select{};
  using bind_t_mixture = ac::bind_t<config::mixture, double>;
  const int chosen = select(fit);
  constexpr int order = config::mixture::order;
  const double total = mixture.count();
  const double bin_deg = mixture.bin_width() * rad2deg;
  constexpr int group = 4;
  {
    std::FILE* f = open("fig8_histogram.dat");
    if (!f) return 1;
    std::fprintf(f, "# Fig. 8: normalised histogram of the raw yaw values admitted to the mixture (all %.0f),\n"
                    "# density per degree, %g deg bins; centre in [-90, 270) deg.\n"
                    "# centre_deg density_per_deg\n",
                 total, bin_deg * group);
    const int bins = config::mixture::bins;
    for (int j = 0; j + group <= bins; j += group) {
      double w = 0;
      for (int k = 0; k < group; ++k) w += mixture.bin_weight(j + k);
      const double left = (mixture.bin_centre(j) - 0.5 * mixture.bin_width()) * rad2deg;
      const double centre = fd::display_deg(left + 0.5 * bin_deg * group);
      std::fprintf(f, "%.3f %.6g\n", centre, total > 0 ? w / (total * bin_deg * group) : 0.0);
    }
    std::fclose(f);
  }
  double mean_deg[order], sigma_deg[order], weight[order];
  for (int k = 0; k < order; ++k) {
    mean_deg[k] = fd::display_deg(fit.means(k) * rad2deg);
    sigma_deg[k] = std::sqrt(std::max(0.0, static_cast<double>(fit.variances(k)))) * rad2deg;
    weight[k] = fit.weights(k);
  }
  auto density = [&](double x, int only) {
    double p = 0;
    for (int k = 0; k < order; ++k) {
      if ((only >= 0 && k != only) || !(weight[k] > 0) || !(sigma_deg[k] > 0)) continue;
      p += weight[k] * fd::normal_pdf(fd::wrapped_difference_deg(x, mean_deg[k]), sigma_deg[k]);
    }
    return p;
  };
  {
    std::FILE* f = open("fig8_mixture.dat");
    if (!f) return 1;
    std::fprintf(f, "# Fig. 8: the fitted %d-component Gaussian mixture (EM on the circle), density per degree.\n",
                 order);
    for (int k = 0; k < order; ++k)
      std::fprintf(f, "# component %d: weight %.4f mean %.3f deg sigma %.3f deg%s\n", k, weight[k], mean_deg[k],
                   sigma_deg[k], k == chosen ? "  (chosen: max peak density)" : "");
    std::fprintf(f, "# x_deg mixture");
    for (int k = 0; k < order; ++k) std::fprintf(f, " component_%d", k);
    std::fprintf(f, "\n");
    for (double x = -90.0; x <= 270.0 + 1e-9; x += 0.25) {
      std::fprintf(f, "%.2f %.6g", x, density(x, -1));
      for (int k = 0; k < order; ++k) std::fprintf(f, " %.6g", density(x, k));
      std::fprintf(f, "\n");
    }
    std::fclose(f);
  }
  {
    std::FILE* f = open("fig8_selected.dat");
    if (!f) return 1;
    std::fprintf(f, "# Fig. 8: the chosen component's mean (deg) and the mixture density there; reported\n"
                    "# estimate (folded into [-90, 90) by forward_hemisphere) and the true mount yaw, deg.\n"
                    "# mean_deg density reported_deg true_deg\n");
    if (chosen >= 0)
      std::fprintf(f, "%.3f %.6g %.3f %.3f\n", mean_deg[chosen], density(mean_deg[chosen], -1), estimate_deg,
                   fd::true_yaw_deg);
    std::fclose(f);
  }
  std::string fig8 =
      "set title \"Fig. 8: normalised histogram of the raw yaw ψ and the 2-component GMM-EM fit\\n"
      "(autocal plots the mount yaw ψ itself; the paper's abscissa is yaw_{(V-S)} + 90 deg)\"\n"
      "set grid\n"
      "set key top right opaque box\n"
      "set offsets 0, 0, graph 0.6, 0\n"
      "set xrange [-90:270]\n"
      "set xtics 30\n"
      "set yrange [0:*]\n"
      "set xlabel 'raw yaw ψ (deg)'\n"
      "set ylabel 'density (1/deg)'\n"
      "set style fill solid 0.45 noborder\n";
  std::snprintf(b, sizeof b, "set boxwidth %g absolute\n", bin_deg * group);
  fig8 += b;
  std::snprintf(b, sizeof b,
                "set arrow from %.1f, graph 0 to %.1f, graph 1 nohead dt 2 lw 1.5 lc rgb '#1a9e1a'\n"
                "set arrow from %.1f, graph 0 to %.1f, graph 1 nohead dt 2 lw 1.5 lc rgb '#1a9e1a'\n"
                "set label 'accelerating (ψ)' at %.1f, graph 0.68 center\n"
                "set label 'braking (ψ + 180)' at %.1f, graph 0.68 center\n",
                fd::true_yaw_deg, fd::true_yaw_deg, fd::true_yaw_deg + 180, fd::true_yaw_deg + 180, estimate_deg,
                estimate_deg + 180);
  fig8 += b;
  fig8 += "plot 'fig8_histogram.dat' u 1:2 w boxes lc rgb '#1f4fd8' t 'raw yaw histogram', \\\n";
  for (int k = 0; k < order; ++k) {
    std::snprintf(b, sizeof b,
                  "  'fig8_mixture.dat' u 1:%d w l dt 2 lw 1.2 lc rgb '#f08080' t 'component %d: w %.2f, "
                  "μ %.1f, σ %.1f deg', \\\n",
                  k + 3, k + 1, weight[k], mean_deg[k], sigma_deg[k]);
    fig8 += b;
  }
  std::snprintf(b, sizeof b,
                "  'fig8_mixture.dat' u 1:2 w l lw 2 lc rgb '#d81f1f' t 'mixture (GMM-EM)', \\\n"
                "  'fig8_selected.dat' u 1:2 w p pt 5 ps 2 lc rgb '#1a9e1a' t 'chosen: %.1f deg -> estimate %.1f deg', \\\n"
                "  NaN w l dt 2 lw 1.5 lc rgb '#1a9e1a' t 'true mount yaw %.0f deg (and + 180)'\n",
                chosen >= 0 ? mean_deg[chosen] : 0.0, estimate_deg, fd::true_yaw_deg);
  fig8 += b;
  if (!script("fig8_histogram.gp", fd::terminal("fig8_histogram.png", 900, 500) + fig8)) return 1;

  // Fig. 10 data: headings unwrapped along the truth (each curve = truth + its wrapped
  // difference), so that no curve jumps at 0/360; and the differences themselves.
  double autocal_mean = 0, autocal_rms = 0, compass_mean = 0, compass_rms = 0, compass_worst = 0;
  std::size_t autocal_n = 0, compass_n = 0, compass_gaps = 0;
  {
    std::FILE* f = open("fig10_world_yaw.dat");
    if (!f) return 1;
    std::fprintf(f, "# Fig. 10: world yaw of the vehicle (heading, clockwise from true north), degrees, unwrapped\n"
                    "# along the truth. autocal: accurate configuration after convergence (%.0f s), the phone's\n"
                    "# attitude aligned to the GNSS course at each fix through the estimated mount (pose.hpp);\n"
                    "# compass: tilt-compensated magnetometer heading of the same forward axis, WMM2025\n"
                    "# declination at the fix, %.1f (magnetics/compass_baseline.hpp); truth: direction of travel.\n"
                    "# NaN: no compass heading. Differences are wrapped to [-180, 180).\n"
                    "# t_s truth_deg autocal_deg compass_deg autocal_minus_truth compass_minus_truth\n",
                 converged_at, fd::fig10_year);
    double unwrapped = std::nan(""), previous = std::nan("");
    for (const auto& r : fig10) {
      if (std::isnan(r.truth)) continue;
      unwrapped = std::isnan(unwrapped) ? r.truth : unwrapped + fd::wrapped_difference_deg(r.truth, previous);
      previous = r.truth;
      const double da = fd::wrapped_difference_deg(r.autocal, r.truth);
      const double dc = std::isnan(r.compass) ? std::nan("") : fd::wrapped_difference_deg(r.compass, r.truth);
      std::fprintf(f, "%.2f %.3f %.3f %.3f %.3f %.3f\n", r.t, unwrapped, unwrapped + da, unwrapped + dc, da, dc);
      autocal_mean += da;
      autocal_rms += da * da;
      ++autocal_n;
      if (std::isnan(dc)) {
        ++compass_gaps;
        continue;
      }
      compass_mean += dc;
      compass_rms += dc * dc;
      compass_worst = std::max(compass_worst, std::abs(dc));
      ++compass_n;
    }
    std::fclose(f);
  }
  if (autocal_n > 0) autocal_mean /= autocal_n, autocal_rms = std::sqrt(autocal_rms / autocal_n);
  if (compass_n > 0) compass_mean /= compass_n, compass_rms = std::sqrt(compass_rms / compass_n);
  const double fig10_start = std::isnan(converged_at) ? 0.0 : converged_at;
  std::snprintf(b, sizeof b,
                "set multiplot layout 2,1 title 'Fig. 10: world yaw of the vehicle, autocal (accurate configuration) "
                "vs magnetometer compass (WMM declination), simulated iPhone 4S'\n"
                "set grid\n"
                "set key below horizontal\n"
                "set xrange [%.0f:%.0f]\n"
                "set xlabel 'time (s)'\n"
                "set ylabel 'heading (deg from true north, unwrapped)'\n"
                "plot 'fig10_world_yaw.dat' u 1:2 w l lw 3 lc rgb '#1a9e1a' t 'true heading', "
                "'' u 1:4 w l lw 1 lc rgb '#d81f1f' t 'compass (magnetometer)', "
                "'' u 1:3 w l lw 1.5 lc rgb '#1f4fd8' t 'autocal (GNSS course + attitude + mount)'\n"
                "set ylabel 'minus true heading (deg)'\n"
                "set yrange [-30:30]\n"
                "plot 'fig10_world_yaw.dat' u 1:6 w l lw 1 lc rgb '#d81f1f' t 'compass: mean %+.1f, rms %.1f deg', "
                "'' u 1:5 w l lw 1.5 lc rgb '#1f4fd8' t 'autocal: mean %+.2f, rms %.2f deg', "
                "0 w l dt 2 lc rgb '#1a9e1a' notitle\n"
                "unset multiplot\n",
                fig10_start, fd::duration_s, compass_mean, compass_rms, autocal_mean, autocal_rms);
  if (!script("fig10_world_yaw.gp", fd::terminal("fig10_world_yaw.png", 900, 700) + b)) return 1;

  // Summary.
  std::printf("paper configuration: mount yaw %.2f deg (true %.0f), %.0f raw yaw values in the mixture, %zu events\n",
              estimate_deg, fd::true_yaw_deg, total, estimate.events);
  for (int k = 0; k < order; ++k)
    std::printf("  component %d: weight %.3f, mean %.2f deg, sigma %.2f deg%s\n", k + 1, weight[k], mean_deg[k],
                sigma_deg[k], k == chosen ? "  <- chosen (max peak density)" : "");
  {
    // A diagnostic: the same values fitted once from the quantile start. The calibrator refits at
    // every value from its previous fit, so the two can differ when an early fit went astray.
    bind_t_mixture cold{};
    for (const fd::sample_row& r : rows)
      if (r.passed) cold.add(r.psi_deg / rad2deg);
    const auto& cf = cold.fit();
    const int cold_chosen = select(cf);
    std::printf("  (one cold-start EM on the same values:");
    for (int k = 0; k < order; ++k)
      std::printf(" w %.3f mean %.2f sigma %.2f deg%s;", static_cast<double>(cf.weights(k)),
                  fd::display_deg(cf.means(k) * rad2deg),
                  std::sqrt(std::max(0.0, static_cast<double>(cf.variances(k)))) * rad2deg,
                  k == cold_chosen ? " <- chosen" : "");
    std::printf(")\n");
    if (chosen >= 0 && cold_chosen >= 0 &&
        std::abs(fd::wrapped_difference_deg(cf.means(cold_chosen) * rad2deg, fit.means(chosen) * rad2deg)) > 5)
      std::printf("  note: the calibrator's warm-started fit and the cold-start fit disagree by more than 5 deg\n");
  }
  std::printf("Fig. 4 window %.0f-%.0f s, Fig. 7 window %.0f-%.0f s (%zu gated samples)\n", w4,
              w4 + fd::fig4_window_s, w7, w7 + fd::fig7_window_s, fig7_points);
  std::printf("Fig. 10 from %.0f s (accurate configuration converged): world yaw minus truth, autocal mean %+.2f rms "
              "%.2f deg; compass mean %+.2f rms %.2f worst %.1f deg, %zu of %zu points without a compass heading\n",
              fig10_start, autocal_mean, autocal_rms, compass_mean, compass_rms, compass_worst, compass_gaps, autocal_n);

  // Gnuplot.
  // AUTOCAL_GNUPLOT names another gnuplot; set to "none" (or empty) it skips the PNGs.
  std::string gnuplot;
  if (const char* env = std::getenv("AUTOCAL_GNUPLOT")) {
    if (std::string(env) != "none") gnuplot = env;
  } else if (fs::exists("/usr/bin/gnuplot")) {
    gnuplot = "/usr/bin/gnuplot";
  } else if (std::system("command -v gnuplot >/dev/null 2>&1") == 0) {
    gnuplot = "gnuplot";
  }
  if (gnuplot.empty()) {
    for (const fs::path& p : written) std::printf("wrote %s\n", p.c_str());
    std::printf("gnuplot not found (or AUTOCAL_GNUPLOT=none): data and scripts written, no PNGs (run `cd %s && gnuplot fig*.gp`)\n",
                out.c_str());
    return 0;
  }
  int failures = 0;
  for (const char* name : {"fig4_kalman", "fig7_raw_yaw", "fig8_histogram", "fig10_world_yaw"}) {
    const std::string cmd =
        "cd " + fd::shell_quote(out.string()) + " && " + fd::shell_quote(gnuplot) + " " + name + ".gp";
    const fs::path png = out / (std::string(name) + ".png");
    fs::remove(png, ec);  // so that a stale PNG never counts as drawn
    if (std::system(cmd.c_str()) != 0 || !fs::exists(png)) {
      std::fprintf(stderr, "autocal figures: gnuplot failed on %s.gp\n", name);
      ++failures;
      continue;
    }
    written.push_back(png);
  }
  for (const fs::path& p : written) std::printf("wrote %s\n", p.c_str());
  return failures == 0 ? 0 : 1;
}

}  // namespace cli
