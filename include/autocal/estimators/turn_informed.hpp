/// \file turn_informed.hpp
/// A GNSS-free estimator that uses turns: `turn_informed<Inner, Ambiguity>`.
///
/// `Inner` is any estimator that reports a yaw relative to the reference mount (or a whole
/// rotation) up to the 180 deg ambiguity: the straight-line principal axis
/// (estimators/straight_line_axis.hpp, configs::gnss_free) or the paper's mixture on levelled
/// raw yaw values, each behind its own straight-line gate (`gated`). Every sample, whatever the
/// calibrator's gate said, also goes to the `Ambiguity` policy
/// (yaw/ambiguity/turn_direction.hpp), which learns from the turns:
///
/// - the 180 deg ambiguity: the inner's candidate psi is reported as psi or psi + pi, whichever
///   puts the vehicle's left axis along the covariance of the specific force with the yaw rate
///   (a_lat = v omega_up, v > 0), once the turns are sure (sign test over turns); until then
///   the ambiguity policy's prior answers. Immune to a constant accelerometer bias (means
///   removed); no GNSS needed at all (no fixes, or fixes without speed);
/// - the turns' own yaw (`ambiguity().turn_yaw()`, the direction of that covariance) is kept as
///   a diagnostic, not combined: combined with the straight-line axis by inverse variance it did
///   not make the yaw better on simulated drives (docs/gnss_free.md), so it is not.
///
/// Status: the inner's; with `require_resolved`, `converged` only once the turns have resolved
/// the ambiguity (before that: warming_up, no yaw reported).
#pragma once

#include <algorithm>
#include <cmath>
#include <optional>

#include "autocal/estimators/estimator.hpp"
#include "autocal/yaw/ambiguity/turn_direction.hpp"

namespace autocal::estimators {

template <class Inner, class Ambiguity = yaw::turn_direction<>>
struct turn_informed {
  static_assert(is_estimator_policy_v<Inner>,
                "autocal: turn_informed<Inner, Ambiguity>: Inner must be an estimator policy "
                "(estimators/estimator.hpp)");
  static_assert(yaw::is_turn_ambiguity_policy_v<Ambiguity>,
                "autocal: turn_informed<Inner, Ambiguity>: Ambiguity must be a turn-aware "
                "ambiguity policy (yaw/ambiguity/turn_direction.hpp)");
  using category = estimator_tag;
  struct parameters {
    typename Inner::parameters inner{};
    typename Ambiguity::parameters ambiguity{};
    /// Report `converged` only once the turns have resolved the ambiguity (the default: an
    /// answer whose sign only the prior gave is a guess, never reported as converged; a drive
    /// without turns then stays `warming_up`, with the prior's best guess as its axes).
    bool require_resolved = true;
  };

  template <class T>
  class type {
   public:
    explicit type(const parameters& p = {}) : p_(p), inner_(p.inner), ambiguity_(p.ambiguity) {}

    void add(const estimator_sample<T>& s) {
      inner_.add(s);
      // Every sample, whatever the calibrator's gate said: turns are what straight-line gates
      // leave out.
      yaw::turn_observation<T> o;
      o.dt = s.dt;
      o.specific_force = s.specific_force;
      o.yaw_rate = s.dt > T(0) ? s.gate.delta_heading / s.dt : T(0);
      o.tilt_change = s.gate.tilt_change;
      o.up_mean = s.up_mean;
      o.reference = s.reference;
      const bool turn_completed = ambiguity_.observe(o, s.t);
      if (turn_completed || !ambiguity_.resolved()) decide();
    }
    void add_fix(const gps_fix& f) { inner_.add_fix(f); }
    void refit() {
      inner_.refit();
      decide();
    }

    [[nodiscard]] estimator_result<T> result() const {
      estimator_result<T> r = inner_.result();
      const bool has_yaw = r.status == calibration_status::converged ||
                           (r.status == calibration_status::warming_up && r.rotation);
      if (!has_yaw) return r;
      if (r.rotation) {
        // A whole rotation: turned by pi about the vehicle's up axis when its yaw resolves so.
        const T psi = candidate(r);
        const T resolved = ambiguity_.resolve(psi);
        if (std::abs(wrap_pi(resolved - psi)) > pi_v<T> / T(2))
          r.rotation = mat3<T>(rot_z(pi_v<T>) * *r.rotation);
      } else {
        r.yaw = ambiguity_.resolve(r.yaw);
      }
      if (p_.require_resolved && !ambiguity_.resolved() && r.status == calibration_status::converged) {
        r.status = calibration_status::warming_up;  // the prior's best guess, not an answer
        r.best_guess = true;
        r.converged_at.reset();
        r.progress = std::min(r.progress, 0.5);
      }
      // Until the turns resolve it, a best guess's yaw is known modulo pi only: its sigma,
      // about the candidate, says nothing of a flip (pi: unknown).
      if (!ambiguity_.resolved() && r.status != calibration_status::converged) r.sigma_yaw = pi_v<T>;
      return r;
    }

    void reset() {
      inner_.reset();
      ambiguity_.reset();
    }

    /// Where the turn evidence stands for the inner's current candidate.
    [[nodiscard]] yaw::turn_evidence evidence() const {
      return ambiguity_.evidence(candidate(inner_.result()));
    }
    [[nodiscard]] const bind_t<Inner, T>& inner() const { return inner_; }
    [[nodiscard]] const bind_t<Ambiguity, T>& ambiguity() const { return ambiguity_; }

   private:
    /// The inner's candidate yaw relative to the ambiguity's levelled reference frame: its yaw,
    /// or for a rotation R the yaw of R L^T (L: the levelling, yaw/ambiguity/turn_direction.hpp).
    [[nodiscard]] T candidate(const estimator_result<T>& r) const {
      if (!r.rotation) return r.yaw;
      const mat3<T> m = *r.rotation * ambiguity_.levelling_matrix().transpose().template cast<T>();
      return std::atan2(m(1, 0), m(0, 0));
    }
    void decide() {
      const estimator_result<T> r = inner_.result();
      const bool has_yaw = r.status == calibration_status::converged ||
                           (r.status == calibration_status::warming_up && r.rotation);
      if (has_yaw) ambiguity_.decide(candidate(r));
    }

    parameters p_;
    bind_t<Inner, T> inner_;
    bind_t<Ambiguity, T> ambiguity_;
  };
};

}  // namespace autocal::estimators
