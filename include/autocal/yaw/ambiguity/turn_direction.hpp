/// \file turn_direction.hpp
/// The 180 deg ambiguity from turns, without GNSS: in a turn a forward-moving vehicle is pushed
/// toward the inside of the turn, so the specific force along the vehicle's left axis
/// (left = up x forward) follows the yaw rate about the vertical,
///
///     a_lat = v omega_up,   v > 0,
///
/// and the sign of their covariance tells which of the two candidate forward axes (+-fwd, from
/// straight-line accelerating and braking) is right.
///
/// Statistics (phone axes, double, SI; every sample weighted by its time step dt):
/// - the mean specific force  f_bar = sum f dt / sum dt  (gravity, accelerometer bias, mean
///   acceleration): removing it makes everything below exactly immune to a constant bias and
///   to the direction of gravity;
/// - turns: runs of samples where the yaw rate, smoothed over `smoothing`, stays beyond
///   `turn_rate_on` with one sign (until it falls below `turn_rate_off` or changes sign). A turn
///   k keeps  A_k = sum_turn f omega dt  and  W_k = sum_turn omega dt  (its heading change);
///   only turns of at least `min_turn_angle` count, and a turn is dropped if the phone is handled
///   meanwhile (its up direction turning faster than `max_tilt_rate`);
/// - turn k's contribution to the covariance of f with omega:
///     c_k = sum_turn (f - f_bar) omega dt = A_k - f_bar W_k  =  left_S sum v omega^2 dt + e_k,
///   a vector along the vehicle's left axis (e_k: lateral noise, road bank and the leak of
///   longitudinal acceleration, none of which follows the sign of omega);
/// - for a candidate left axis l (phone axes, horizontal), turn k votes p_k = c_k . l: positive
///   when l is the true left axis, negative when it is the flipped one.
///
/// How sure: the sign test over the stored turns, z = (n_agree - n_disagree) / sqrt(n_turns),
/// together with the self-normalised sum z_sum = sum p_k / sqrt(sum p_k^2), which must agree in
/// sign. Sure when n_turns >= `min_turns`, |z| >= `z_sure` and sign(z_sum) = sign(z); by default
/// 5 turns without dissent (z = 2.24; 9 turns with one dissent). Turns voting at random would
/// agree 5 of 5 one in 32 times, but they do not vote at random: on simulated drives none of
/// 1480 turns voted against the true axis (docs/gnss_free.md), so the count guards against the
/// turns the model misses (reversing through a turn, a phone handled unnoticed). Once sure the
/// physical forward axis the turns point to, fwd = left_C x up (left_C: the horizontal part of
/// C below), is locked until reset() and never flipped back: a candidate is reported with the
/// sign whose forward axis lies within 90 deg of it. Before that the `Prior` ambiguity policy
/// answers.
///
/// The same sums also give the yaw on their own (`turn_yaw`): the covariance vector
/// C = sum_k c_k points along the left axis (times sum v omega^2 dt), so with the levelling
/// L = Ry(pitch) Rx(roll) R_ref of the long-term up direction and R_VS = Rz(psi) L,
///     w = L C = |C| (sin psi, cos psi, 0)   ->   psi_turn = atan2(w_x, w_y),
/// unambiguous (the sign of v is known), with a jackknife sigma over `blocks` interleaved
/// blocks of turns. f_bar also holds the trip's mean longitudinal acceleration
/// (v_end - v_start) / T, which leaks into C along the forward axis times the net heading
/// change sum_k W_k (zero for a trip from rest to rest); the sign test only looks along l.
///
/// As an ambiguity policy (ambiguity.hpp) it admits every value unchanged and resolves with what
/// it knows; it learns only through `observe` (every sample, turns included), which the
/// turn-aware estimator (estimators/turn_informed.hpp) calls. Memory: fixed (`turn_capacity`
/// most recent turns, `blocks` block sums).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>
#include <type_traits>

#include <Eigen/Core>

#include "autocal/detail/jackknife.hpp"
#include "autocal/detail/ring_buffer.hpp"
#include "autocal/frames.hpp"
#include "autocal/gates/gate.hpp"
#include "autocal/policy.hpp"
#include "autocal/units.hpp"
#include "autocal/yaw/ambiguity.hpp"

namespace autocal::yaw {

/// What the turn statistics see of one sample (phone axes, SI).
template <class T>
struct turn_observation {
  /// Seconds since the previous sample.
  T dt = T(0);
  /// Specific force as measured (Android sign), unfiltered.
  vec3<T> specific_force{vec3<T>::Zero()};
  /// Yaw rate about the world vertical, counter-clockwise seen from above (+ = left turn).
  T yaw_rate = T(0);
  /// Angle between this and the previous sample's up direction (the phone being handled).
  T tilt_change = T(0);
  /// The long-term up direction and the reference mount yaw is measured against.
  vec3<T> up_mean{vec3<T>::UnitZ()};
  reference_mount reference = reference_mount::landscape;
};

/// Where the turn evidence stands.
struct turn_evidence {
  /// Turns stored (each at least `min_turn_angle`), and how they vote for the candidate axis.
  std::size_t turns = 0;
  std::size_t agree = 0, disagree = 0;
  /// Sign-test z = (agree - disagree) / sqrt(turns), and the self-normalised sum
  /// sum p_k / sqrt(sum p_k^2); positive: the candidate is right.
  double z = 0;
  double z_sum = 0;
  /// True once the sign is decided (and locked).
  bool resolved = false;
  /// +1: the candidate as given was right when it was decided, -1: it was flipped.
  int decided_sign = 0;
  /// Trip time of the decision.
  std::optional<double> resolved_at{};
};

/// The yaw from the turn covariance alone (radians, relative to the reference mount).
struct turn_yaw_estimate {
  double yaw = 0;
  double sigma = 0;
  std::size_t turns = 0;
};

/// The levelling L = Ry(pitch) Rx(roll) R_ref that takes phone axes to the reference vehicle
/// frame levelled by the long-term up direction (frames.hpp, `tilt_from_up`), so that
/// R_VS = Rz(psi) L.
inline Eigen::Matrix3d levelling(const Eigen::Vector3d& up_mean, reference_mount reference) {
  const Eigen::Matrix3d r_ref = reference_rotation<double>(reference);
  const euler_zyx<double> tilt = tilt_from_up<double>(Eigen::Vector3d(r_ref * up_mean));
  return Eigen::Matrix3d(rot_y(tilt.pitch) * rot_x(tilt.roll) * r_ref);
}

/// The turn statistics of the file comment (not a policy: the engine of `turn_direction`).
class turn_statistics {
 public:
  static constexpr std::size_t turn_capacity = 256;
  static constexpr int blocks = 32;

  struct parameters {
    /// A turn starts when the smoothed yaw rate reaches `turn_rate_on` (1.7 deg/s: a curve of
    /// 300 m radius at 30 km/h) and ends below `turn_rate_off` or at a change of sign.
    units::angular_velocity turn_rate_on = 0.03 * units::radians_per_second;
    units::angular_velocity turn_rate_off = 0.015 * units::radians_per_second;
    /// Time constant of the yaw-rate smoothing (first-order low-pass).
    units::time smoothing = 0.3 * units::seconds;
    /// Turns with a smaller heading change do not count (lane changes, wiggles).
    units::angle min_turn_angle = units::degrees(15.0);
    /// The phone's up direction turning faster than this (smoothed over 0.25 s) is a hand, not
    /// the vehicle: the open turn is dropped, and none starts until it is below a third of it.
    units::angular_velocity max_tilt_rate = 0.5 * units::radians_per_second;
  };

  turn_statistics() : turn_statistics(parameters{}) {}
  explicit turn_statistics(const parameters& p)
      : on_(p.turn_rate_on.value()),
        off_(std::min(p.turn_rate_off.value(), p.turn_rate_on.value())),
        tau_(std::max(1e-6, p.smoothing.value())),
        min_angle_(p.min_turn_angle.value()),
        max_tilt_rate_(p.max_tilt_rate.value()) {}

  /// Adds one sample; true when it completed a turn that counts.
  bool add(double t, double dt, const Eigen::Vector3d& f, double omega, double tilt) {
    if (!(dt > 0) || !std::isfinite(dt) || !f.allFinite() || !std::isfinite(omega)) return false;
    last_t_ = t;
    time_ += dt;
    force_ += f * dt;
    const double beta = 1 - std::exp(-dt / tau_);
    rate_ += beta * (omega - rate_);
    const double tilt_rate = std::isfinite(tilt) ? tilt / dt : 0.0;
    tilt_rate_ += (1 - std::exp(-dt / 0.25)) * (tilt_rate - tilt_rate_);
    if (tilt_rate_ > max_tilt_rate_) {  // handled: whatever turn is open is not a vehicle's
      open_ = false;
      handled_ = true;
      return false;
    }
    if (handled_) {
      if (tilt_rate_ > max_tilt_rate_ / 3) return false;
      handled_ = false;
    }
    bool completed = false;
    if (open_ && (std::abs(rate_) < off_ || (rate_ > 0) != (sign_ > 0))) {
      completed = close_turn();
    }
    if (!open_ && std::abs(rate_) >= on_) {
      open_ = true;
      sign_ = rate_ > 0 ? 1 : -1;
      a_.setZero();
      w_ = 0;
    }
    if (open_) {
      a_ += f * (omega * dt);
      w_ += omega * dt;
    }
    return completed;
  }

  /// The mean specific force so far (gravity + bias + mean acceleration), phone axes.
  [[nodiscard]] Eigen::Vector3d mean_force() const {
    return time_ > 0 ? Eigen::Vector3d(force_ / time_) : Eigen::Vector3d(Eigen::Vector3d::Zero());
  }

  /// The covariance vector C = sum_k (A_k - f_bar W_k) over all counted turns, phone axes.
  [[nodiscard]] Eigen::Vector3d covariance() const {
    return Eigen::Vector3d(sum_a_ - mean_force() * sum_w_);
  }

  /// How the stored turns vote for the candidate left axis `left` (phone axes).
  [[nodiscard]] turn_evidence evidence(const Eigen::Vector3d& left) const {
    turn_evidence e;
    const Eigen::Vector3d m = mean_force();
    double sp = 0, sp2 = 0;
    for (std::size_t i = 0; i < turns_.size(); ++i) {
      const turn& k = turns_[i];
      const double p = (k.a - m * k.w).dot(left);
      sp += p;
      sp2 += p * p;
      if (p > 0) ++e.agree;
      else if (p < 0) ++e.disagree;
    }
    e.turns = turns_.size();
    if (!turns_.empty()) e.z = (double(e.agree) - double(e.disagree)) / std::sqrt(double(turns_.size()));
    if (sp2 > 0) e.z_sum = sp / std::sqrt(sp2);
    return e;
  }

  /// The yaw of the covariance vector in the plane levelled by L (see the file comment), with
  /// its jackknife sigma over blocks of turns; empty with fewer than `min_turns` (>= 4) turns.
  [[nodiscard]] std::optional<turn_yaw_estimate> yaw(const Eigen::Matrix3d& level,
                                                     std::size_t min_turns) const {
    if (counted_ < std::max<std::size_t>(4, min_turns)) return std::nullopt;
    const Eigen::Vector3d m = mean_force();
    const Eigen::Vector3d c = covariance();
    const std::optional<double> psi = yaw_of(level, c);
    if (!psi) return std::nullopt;
    // Jackknife: sigma^2 = (B-1)/B sum_b (psi_(-b) - mean)^2.
    std::array<double, blocks> loo{};
    int used = 0;
    for (int b = 0; b < blocks; ++b) {
      if (block_n_[b] == 0) continue;
      const std::optional<double> pb = yaw_of(level, Eigen::Vector3d(c - (block_a_[b] - m * block_w_[b])));
      if (pb) loo[used++] = wrap_pi(*pb - *psi);
    }
    if (used < 4) return std::nullopt;
    turn_yaw_estimate out;
    out.yaw = *psi;
    out.sigma = autocal::detail::jackknife_sigma(loo.data(), used);
    out.turns = counted_;
    return out;
  }

  [[nodiscard]] std::size_t turns() const { return counted_; }
  [[nodiscard]] double last_time() const { return last_t_; }

 private:
  struct turn {
    Eigen::Vector3d a = Eigen::Vector3d::Zero();
    double w = 0;
  };

  static std::optional<double> yaw_of(const Eigen::Matrix3d& level, const Eigen::Vector3d& c) {
    const Eigen::Vector3d w = level * c;
    if (!(std::hypot(w.x(), w.y()) > 0) || !w.allFinite()) return std::nullopt;
    return std::atan2(w.x(), w.y());
  }

  bool close_turn() {
    open_ = false;
    if (!(std::abs(w_) >= min_angle_)) return false;
    turn k;
    k.a = a_;
    k.w = w_;
    turns_.push_back(k);
    sum_a_ += a_;
    sum_w_ += w_;
    const int b = static_cast<int>(counted_ % blocks);
    block_a_[b] += a_;
    block_w_[b] += w_;
    ++block_n_[b];
    ++counted_;
    return true;
  }

  double on_, off_, tau_, min_angle_, max_tilt_rate_;
  double last_t_ = 0;
  double time_ = 0;
  Eigen::Vector3d force_ = Eigen::Vector3d::Zero();
  double rate_ = 0, tilt_rate_ = 0;
  bool handled_ = false;
  bool open_ = false;
  int sign_ = 0;
  Eigen::Vector3d a_ = Eigen::Vector3d::Zero();
  double w_ = 0;
  autocal::detail::ring_buffer<turn, turn_capacity> turns_{};
  std::size_t counted_ = 0;
  Eigen::Vector3d sum_a_ = Eigen::Vector3d::Zero();
  double sum_w_ = 0;
  std::array<Eigen::Vector3d, blocks> block_a_ = [] {
    std::array<Eigen::Vector3d, blocks> z;
    for (Eigen::Vector3d& v : z) v.setZero();
    return z;
  }();
  std::array<double, blocks> block_w_{};
  std::array<std::size_t, blocks> block_n_{};
};

/// The turn-direction ambiguity policy (see the file comment). `Prior` answers until the turns
/// are sure (the paper's reading by default: the screen toward the driver).
template <class Prior = forward_hemisphere>
struct turn_direction {
  static_assert(is_ambiguity_policy_v<Prior>,
                "autocal: turn_direction<Prior>: Prior must be an ambiguity policy (yaw/ambiguity.hpp)");
  using category = ambiguity_tag;
  struct parameters {
    typename Prior::parameters prior{};
    turn_statistics::parameters turns{};
    /// Sure when at least `min_turns` turns voted, the sign test reaches `z_sure`, and the
    /// self-normalised sum agrees.
    std::size_t min_turns = 5;
    double z_sure = 2.2;
  };

  template <class T>
  class type {
   public:
    explicit type(const parameters& p = {})
        : p_(p), prior_(p.prior), stats_(p.turns) {}

    /// Every value enters the mixture as it is (the prior's admission rule applies).
    [[nodiscard]] std::optional<T> admit(T raw, const gates::gate_input<T>& in) const {
      return prior_.admit(raw, in);
    }

    /// The reported yaw from a candidate yaw psi (relative to the reference mount, either sign
    /// of the axis): once sure, psi or psi + pi, whichever forward axis
    /// fwd_S = L^T (cos psi, -sin psi, 0) points along the locked one; before, the prior's.
    [[nodiscard]] T resolve(T yaw) const {
      if (!locked_) return prior_.resolve(yaw);
      const Eigen::Vector3d fwd = forward_of(static_cast<double>(yaw));
      return fwd.dot(*locked_) >= 0 ? wrap_pi(yaw) : wrap_pi(yaw + pi_v<T>);
    }

    /// Feeds one sample to the turn statistics; true when a turn was completed.
    bool observe(const turn_observation<T>& o, double t) {
      up_mean_ = o.up_mean.template cast<double>();
      reference_ = o.reference;
      return stats_.add(t, static_cast<double>(o.dt), o.specific_force.template cast<double>(),
                        static_cast<double>(o.yaw_rate), static_cast<double>(o.tilt_change));
    }

    /// Weighs the evidence for candidate yaw psi (either sign) and locks the forward axis once
    /// sure. Returns the evidence for the candidate as given.
    turn_evidence decide(T yaw) {
      const double psi = static_cast<double>(yaw);
      turn_evidence e = stats_.evidence(left_of(psi));
      if (!locked_ && e.turns >= p_.min_turns && std::abs(e.z) >= p_.z_sure &&
          e.z * e.z_sum > 0) {
        // Lock the forward axis the turns point to, fwd = left x up with left the horizontal
        // part of C (not the candidate's: a later candidate is then flipped only if it is more
        // than 90 deg from the turns' own axis).
        const Eigen::Vector3d up = up_mean_.normalized();
        const Eigen::Vector3d c = stats_.covariance();
        const Eigen::Vector3d left = c - c.dot(up) * up;
        const int sign = e.z > 0 ? 1 : -1;
        if (left.norm() > 0 && left.allFinite() && left.dot(sign * left_of(psi)) > 0) {
          locked_ = Eigen::Vector3d(left.cross(up).normalized());
          decided_sign_ = sign;
          resolved_at_ = stats_.last_time();
        }
      }
      fill(e);
      return e;
    }

    /// The evidence for candidate yaw psi, without deciding.
    [[nodiscard]] turn_evidence evidence(T yaw) const {
      turn_evidence e = stats_.evidence(left_of(static_cast<double>(yaw)));
      fill(e);
      return e;
    }

    [[nodiscard]] bool resolved() const { return locked_.has_value(); }
    /// The yaw from the turns alone (see the file comment).
    [[nodiscard]] std::optional<turn_yaw_estimate> turn_yaw() const {
      return stats_.yaw(levelling(up_mean_, reference_), p_.min_turns);
    }
    [[nodiscard]] const turn_statistics& statistics() const { return stats_; }
    [[nodiscard]] reference_mount reference() const { return reference_; }
    /// The levelling L of the latest sample's long-term up direction and reference mount.
    [[nodiscard]] Eigen::Matrix3d levelling_matrix() const { return levelling(up_mean_, reference_); }

    void reset() { *this = type(p_); }

   private:
    void fill(turn_evidence& e) const {
      e.resolved = locked_.has_value();
      e.decided_sign = decided_sign_;
      e.resolved_at = resolved_at_;
    }
    /// The candidate's vehicle axes in phone coordinates: R_VS = Rz(psi) L, rows of R_VS.
    [[nodiscard]] Eigen::Vector3d forward_of(double psi) const {
      return levelling(up_mean_, reference_).transpose() *
             Eigen::Vector3d(std::cos(psi), -std::sin(psi), 0);
    }
    [[nodiscard]] Eigen::Vector3d left_of(double psi) const {
      return levelling(up_mean_, reference_).transpose() *
             Eigen::Vector3d(std::sin(psi), std::cos(psi), 0);
    }

    parameters p_;
    bind_t<Prior, T> prior_;
    turn_statistics stats_;
    Eigen::Vector3d up_mean_ = Eigen::Vector3d::UnitZ();
    reference_mount reference_ = reference_mount::landscape;
    std::optional<Eigen::Vector3d> locked_{};
    int decided_sign_ = 0;
    std::optional<double> resolved_at_{};
  };
};

namespace detail {
template <class P, class T, class = void>
struct has_turn_ambiguity_members : std::false_type {};
template <class P, class T>
struct has_turn_ambiguity_members<
    P, T,
    std::void_t<decltype(std::declval<bind_t<P, T>&>().observe(
                    std::declval<const turn_observation<T>&>(), 0.0)),
                decltype(std::declval<bind_t<P, T>&>().decide(T(0))),
                decltype(std::declval<const bind_t<P, T>&>().resolved()),
                decltype(std::declval<const bind_t<P, T>&>().turn_yaw()),
                decltype(std::declval<bind_t<P, T>&>().reset())>>
    : std::bool_constant<
          std::is_same_v<decltype(std::declval<bind_t<P, T>&>().decide(T(0))), turn_evidence> &&
          std::is_same_v<decltype(std::declval<const bind_t<P, T>&>().turn_yaw()),
                         std::optional<turn_yaw_estimate>>> {};
}  // namespace detail

/// An ambiguity policy that also learns from every sample (turns): `observe(turn_observation,
/// t)`, `decide(yaw)`, `resolved()`, `turn_yaw()`, `reset()` (see turn_direction).
template <class P, class = void>
inline constexpr bool is_turn_ambiguity_policy_v = false;
template <class P>
inline constexpr bool is_turn_ambiguity_policy_v<P, std::enable_if_t<is_ambiguity_policy_v<P>>> =
    detail::has_turn_ambiguity_members<P, float>::value &&
    detail::has_turn_ambiguity_members<P, double>::value;

}  // namespace autocal::yaw
