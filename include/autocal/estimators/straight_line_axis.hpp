/// \file straight_line_axis.hpp
/// The vehicle's forward axis, up to its sign, without GNSS: the principal axis of the
/// horizontal specific force on straight road.
///
/// On a straight, level road the vehicle's acceleration is longitudinal, so the specific force
/// in phone axes is
///
///     f_S = fwd_S a_long + left_S a_lat + |g| up_S + b + e,
///
/// with a_lat small, b the accelerometer bias and e vibration. Over the samples the gate passes
/// (use it as `gated<straight-line gate, straight_line_axis>`), with every sample weighted by
/// its time step dt, the covariance
///
///     Sigma = sum f f^T dt / sum dt - mu mu^T,   mu = sum f dt / sum dt,
///
/// removes gravity and any constant bias exactly (they are in mu). Levelled by the long-term up
/// direction (L = Ry(pitch) Rx(roll) R_ref, R_VS = Rz(psi) L; yaw/ambiguity/turn_direction.hpp)
/// its horizontal 2x2 block S = P Sigma P^T (P: the first two rows of L) is
///
///     S = var(a_long) u u^T + var(a_lat) u_perp u_perp^T + (vibration, noise),
///     u = (cos psi, -sin psi),
///
/// so its major axis gives psi modulo pi:
///
///     psi = 1/2 atan2(-2 S_12, S_11 - S_22)   in [-pi/2, pi/2].
///
/// Nothing here uses the phone's attitude filter for gravity (only the long-term up direction),
/// so an attitude that absorbs part of a sustained acceleration cannot turn it, and every
/// straight-line sample counts, however small its acceleration (weighted by a_long^2). The
/// 180 deg ambiguity is left to the caller (estimators/turn_informed.hpp resolves it from
/// turns; alone, the reported axis is the one within +-90 deg of the reference mount).
///
/// Sigma of psi: a jackknife over `blocks` interleaved blocks of `block_length` slices of
/// straight-line time (slice j goes to block j mod blocks), since vibration and driving are
/// correlated over seconds. Converged when that sigma is below `converge_sigma` (with at least
/// `min_time` of straight-line driving, `min_events` accelerating or braking events and a
/// major axis at least `min_anisotropy` times the minor one); no longer above `diverge_sigma`.
/// Memory: fixed.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>

#include <Eigen/Core>

#include "autocal/detail/jackknife.hpp"
#include "autocal/estimators/estimator.hpp"
#include "autocal/units.hpp"
#include "autocal/yaw/ambiguity/turn_direction.hpp"

namespace autocal::estimators {

struct straight_line_axis {
  using category = estimator_tag;
  static constexpr int blocks = 32;

  struct parameters {
    /// Length of one jackknife slice of straight-line time.
    units::time block_length = 20.0 * units::seconds;
    /// No estimate before this much straight-line time, these many events and this ratio of
    /// the horizontal covariance's eigenvalues.
    units::time min_time = 60.0 * units::seconds;
    std::size_t min_events = 3;
    double min_anisotropy = 1.5;
    /// An event: the horizontal specific force, smoothed over `event_smoothing`, departs from
    /// its mean by at least `event_acceleration` (and ends below 60 % of it).
    units::acceleration event_acceleration = 0.5 * units::meters_per_second_squared;
    units::time event_smoothing = 1.0 * units::seconds;
    /// Converged below `converge_sigma`, no longer above `diverge_sigma` (hysteresis).
    units::angle converge_sigma = units::degrees(1.0);
    units::angle diverge_sigma = units::degrees(2.0);
    /// The target accuracy for `progress`.
    units::angle target_sigma = units::degrees(0.5);
  };

  template <class T>
  class type {
   public:
    explicit type(const parameters& p = {}) : p_(p) {}

    void add(const estimator_sample<T>& s) {
      up_mean_ = s.up_mean.template cast<double>();
      reference_ = s.reference;
      last_t_ = s.t;
      const double dt = static_cast<double>(s.dt);
      const Eigen::Vector3d f = s.specific_force.template cast<double>();
      if (!(dt > 0) || !std::isfinite(dt) || !f.allFinite()) return;
      // Events (for the record and the convergence rule): the horizontal specific force,
      // smoothed over every sample, departing from the straight-line mean; one counts when it
      // starts on a sample the gate passed.
      const double beta = 1 - std::exp(-dt / std::max(1e-6, p_.event_smoothing.value()));
      smoothed_ = has_smoothed_ ? Eigen::Vector3d(smoothed_ + beta * (f - smoothed_)) : f;
      has_smoothed_ = true;
      if (total_.t > 0) {
        const Eigen::Matrix<double, 2, 3> pl = yaw::levelling(up_mean_, reference_).topRows<2>();
        const double dev = Eigen::Vector2d(pl * Eigen::Vector3d(smoothed_ - total_.mean())).norm();
        const double on = p_.event_acceleration.value();
        if (!in_event_ && dev >= on && s.passed_gate) {
          in_event_ = true;
          ++events_;
        } else if (in_event_ && dev < 0.6 * on) {
          in_event_ = false;
        }
      }
      if (!s.passed_gate) return;
      const int b = static_cast<int>(static_cast<long long>(total_.t / p_.block_length.value()) % blocks);
      total_.add(f, dt);
      block_[b].add(f, dt);
      ++values_;
      dirty_ = true;
      if (values_ % 10 == 0) update();  // the convergence hysteresis follows the data
    }
    void add_fix(const gps_fix&) {}
    void refit() { update(); }

    [[nodiscard]] estimator_result<T> result() const {
      estimator_result<T> r = result_;
      if (dirty_) r = compute();
      return r;
    }

    void reset() { *this = type(p_); }

    /// The horizontal covariance's eigenvalue ratio (major / minor), once there are data.
    [[nodiscard]] double anisotropy() const {
      const axis_fit a = fit(total_, level());
      return a.ok ? a.anisotropy : 0.0;
    }

   private:
    struct sums {
      Eigen::Matrix3d ff = Eigen::Matrix3d::Zero();
      Eigen::Vector3d f = Eigen::Vector3d::Zero();
      double t = 0;
      void add(const Eigen::Vector3d& x, double dt) {
        ff += x * x.transpose() * dt;
        f += x * dt;
        t += dt;
      }
      [[nodiscard]] Eigen::Vector3d mean() const {
        return t > 0 ? Eigen::Vector3d(f / t) : Eigen::Vector3d(Eigen::Vector3d::Zero());
      }
      [[nodiscard]] sums minus(const sums& o) const {
        sums r = *this;
        r.ff -= o.ff;
        r.f -= o.f;
        r.t -= o.t;
        return r;
      }
    };
    struct axis_fit {
      bool ok = false;
      double yaw = 0;
      double anisotropy = 0;
    };

    [[nodiscard]] Eigen::Matrix3d level() const { return yaw::levelling(up_mean_, reference_); }

    /// psi = 1/2 atan2(-2 S_12, S_11 - S_22) of the levelled horizontal covariance.
    static axis_fit fit(const sums& s, const Eigen::Matrix3d& level) {
      axis_fit out;
      if (!(s.t > 0)) return out;
      const Eigen::Vector3d mu = s.mean();
      const Eigen::Matrix3d sigma = s.ff / s.t - mu * mu.transpose();
      const Eigen::Matrix<double, 2, 3> pl = level.topRows<2>();
      const Eigen::Matrix2d c = pl * sigma * pl.transpose();
      const double d = c(0, 0) - c(1, 1), o = c(0, 1);
      const double root = std::sqrt(d * d + 4 * o * o);
      const double major = 0.5 * (c.trace() + root), minor = 0.5 * (c.trace() - root);
      if (!(major > 0) || !std::isfinite(root)) return out;
      out.yaw = 0.5 * std::atan2(-2 * o, d);
      out.anisotropy = minor > 0 ? major / minor : std::numeric_limits<double>::infinity();
      out.ok = true;
      return out;
    }

    [[nodiscard]] estimator_result<T> compute() const {
      estimator_result<T> r;
      r.values = static_cast<double>(values_);
      r.values_in_component = r.values;
      r.events = events_;
      r.reference = reference_;
      r.converged_at = converged_at_;
      if (values_ == 0) {
        r.status = calibration_status::no_data;
        return r;
      }
      r.status = calibration_status::warming_up;
      const Eigen::Matrix3d lv = level();
      const axis_fit a = fit(total_, lv);
      if (!a.ok) return r;
      r.yaw = static_cast<T>(a.yaw);
      // Jackknife: sigma^2 = (B-1)/B sum_b (psi_(-b) - mean)^2, on the axis (mod pi).
      std::array<double, blocks> loo{};
      int used = 0;
      for (int b = 0; b < blocks; ++b) {
        if (!(block_[b].t > 0)) continue;
        const axis_fit ab = fit(total_.minus(block_[b]), lv);
        if (ab.ok) loo[used++] = 0.5 * wrap_pi(2 * (ab.yaw - a.yaw));
      }
      const double sigma = autocal::detail::jackknife_sigma(loo.data(), used);
      r.sigma_yaw = static_cast<T>(std::isfinite(sigma) ? sigma : pi_v<double>);
      r.spread = r.sigma_yaw;
      r.progress = std::isfinite(sigma) && sigma > 0
                       ? std::min(1.0, std::pow(p_.target_sigma.value() / sigma, 2))
                       : (std::isfinite(sigma) ? 1.0 : 0.0);
      const bool enough = total_.t >= p_.min_time.value() && events_ >= p_.min_events &&
                          a.anisotropy >= p_.min_anisotropy;
      bool converged = converged_;
      if (!converged && enough && sigma <= p_.converge_sigma.value()) converged = true;
      else if (converged && !(sigma <= p_.diverge_sigma.value())) converged = false;
      if (converged) {
        r.status = calibration_status::converged;
        if (!r.converged_at) r.converged_at = last_t_;
      }
      return r;
    }

    void update() {
      result_ = compute();
      converged_ = result_.status == calibration_status::converged;
      if (converged_ && !converged_at_) converged_at_ = result_.converged_at;
      dirty_ = false;
    }

    parameters p_;
    sums total_{};
    std::array<sums, blocks> block_{};
    std::size_t values_ = 0, events_ = 0;
    bool in_event_ = false, has_smoothed_ = false;
    Eigen::Vector3d smoothed_ = Eigen::Vector3d::Zero();
    Eigen::Vector3d up_mean_ = Eigen::Vector3d::UnitZ();
    reference_mount reference_ = reference_mount::landscape;
    double last_t_ = 0;
    bool converged_ = false;
    std::optional<double> converged_at_{};
    estimator_result<T> result_{};
    bool dirty_ = true;
  };
};

}  // namespace autocal::estimators
