// The paper's exact configuration, composed policy by policy, calibrating a drive it generates.
//
//   build/bin/paper_configuration [--yaw DEG] [--minutes N]
//
// Almazan, Bergasa et al., IEEE IV 2013, Section III: Kalman filter (Eq. 1), gravity removal in
// landscape (Eq. 2-5), raw yaw per sample (Eq. 6), four straight-line conditions, a 2-component
// Gaussian mixture by EM after 100 values, the component of minimum covariance and maximum
// amplitude. autocal ships the same composition as autocal::configs::paper.
#include <cstdio>
#include <cstring>
#include <string_view>
#include <type_traits>

#include <autocal/autocal.hpp>
#include <autocal/io/csv.hpp>
#include <autocal/simulation/noiseless_drive.hpp>

namespace ac = autocal;

/// One line per box of the paper's Fig. 3.
struct paper_exact {
  using scalar = double;
  using attitude = ac::attitude::os_else_estimated<ac::attitude::complementary>;  // iOS roll, pitch
  using filter = ac::filters::kalman_cv;                                  // Eq. 1, Q, R of Sec. III-A
  using gravity_removal = ac::gravity::landscape_angles;                  // Eq. 2-5
  using raw_yaw = ac::yaw::paper_eq6;                                     // Eq. 6
  using gate = ac::gates::all_of<ac::gates::heading_change_below,         // |d yaw_S| < 0.04 deg
                                 ac::gates::roll_change_at_most,          // |d roll_S| <= 1 deg
                                 ac::gates::pitch_change_at_most,         // |d pitch_S| <= 1 deg
                                 ac::gates::acceleration_at_least>;       // |a_YZV| >= 0.4 m/s^2
  using mixture = ac::mixtures::gaussian_mixture<2>;                      // EM, M = 2
  using selection = ac::mixtures::max_peak_density;  // min covariance, max amplitude
  using warm_up = ac::mixtures::after_values;        // after 100 values
  using ambiguity = ac::yaw::forward_hemisphere;     // screen toward the driver
};

// The shipped configuration is this very composition.
static_assert(std::is_same_v<paper_exact::gate, ac::configs::paper::gate>);
static_assert(std::is_same_v<paper_exact::raw_yaw, ac::configs::paper::raw_yaw>);

/// The value of option argv[i] into `out`, strictly parsed (autocal::io::parse_number: the
/// whole text a finite decimal number); else a message naming the option and the value.
static bool option_value(int argc, char** argv, int i, double& out) {
  if (i + 1 >= argc) {
    std::fprintf(stderr, "%s: %s needs a value\n", argv[0], argv[i]);
    return false;
  }
  const ac::io::parsed_number p = ac::io::parse_number(std::string_view(argv[i + 1]));
  if (!p.ok()) {
    std::fprintf(stderr, "%s: %s: '%s' is not a finite number\n", argv[0], argv[i], argv[i + 1]);
    return false;
  }
  out = p.value;
  return true;
}

int main(int argc, char** argv) {
  double yaw_deg = 20;
  double minutes = 5;
  for (int i = 1; i < argc; i += 2) {
    const bool ok = (!std::strcmp(argv[i], "--yaw") && option_value(argc, argv, i, yaw_deg)) ||
                    (!std::strcmp(argv[i], "--minutes") && option_value(argc, argv, i, minutes));
    if (!ok) {
      std::fprintf(stderr, "usage: %s [--yaw DEG] [--minutes N]\n", argv[0]);
      return 2;
    }
  }
  if (!(minutes > 0) || !(minutes <= 1000)) {
    std::fprintf(stderr, "%s: --minutes must be positive and at most 1000\n", argv[0]);
    return 2;
  }

  // A drive on a level road with stops, pull-aways and braking; the phone in the paper's
  // landscape windshield holder turned by yaw_deg (the paper's goniometer angle).
  ac::simulation::noiseless_drive_options drive;
  drive.mount = ac::mount_rotation(ac::euler_zyx<double>{yaw_deg * ac::pi_v<double> / 180, 0, 0});
  drive.duration_s = minutes * 60;
  const ac::simulation::drive_log log = ac::simulation::make_noiseless_drive(drive);

  ac::calibrator<paper_exact> cal;
  std::size_t next_fix = 0;
  for (const ac::imu_sample& s : log.imu) {
    while (next_fix < log.gps.size() && log.gps[next_fix].t <= s.t) cal.push(log.gps[next_fix++]);
    cal.push(s);
  }
  cal.refit();

  const ac::mount_estimate e = cal.estimate();
  std::printf("paper configuration, %zu IMU samples, %zu GPS fixes (%.0f min at %.0f Hz)\n",
              log.imu.size(), log.gps.size(), minutes, drive.imu_rate_hz);
  std::printf("status            %s\n", ac::name(e.status));
  std::printf("true mount yaw    %+.4f deg\n", yaw_deg);
  std::printf("estimated yaw     %+.4f deg  (pitch %+.4f, roll %+.4f, reference %s)\n",
              ac::units::in_degrees(e.yaw), ac::units::in_degrees(e.pitch),
              ac::units::in_degrees(e.roll), std::string(ac::name(e.reference)).c_str());
  std::printf("spread (1 sigma)  %.4f deg over %.0f of %.0f raw yaw values\n",
              ac::units::in_degrees(e.yaw_spread), e.values_in_component, e.values_used);
  if (e.converged_after)
    std::printf("converged after   %.1f s of driving\n", e.converged_after->value());
  std::printf("quaternion R_VS   [%.6f, %.6f, %.6f, %.6f]\n", e.rotation_vs.w(), e.rotation_vs.x(),
              e.rotation_vs.y(), e.rotation_vs.z());
  return e.converged() ? 0 : 1;
}
