/// \file composition.hpp
/// Estimator composition: `gated<Gate, E>` (an estimator that sees only the samples its own gate
/// passes) and `with_fallback<Primary, Fallback>` (the primary's estimate once it has one, the
/// fallback's until then, e.g. when a log has no GNSS speed).
#pragma once

#include <optional>
#include <utility>

#include "autocal/estimators/estimator.hpp"
#include "autocal/gates/gate.hpp"

namespace autocal::estimators {

template <class Gate, class E>
struct gated {
  static_assert(gates::is_gate_policy_v<Gate>, "autocal: gated<Gate, E>: Gate must be a gate policy");
  static_assert(is_estimator_policy_v<E>, "autocal: gated<Gate, E>: E must be an estimator policy");
  using category = estimator_tag;
  struct parameters {
    typename Gate::parameters gate{};
    typename E::parameters estimator{};
  };
  template <class T>
  class type {
   public:
    explicit type(const parameters& p = {}) : gate_(p.gate), inner_(p.estimator) {}
    void add(const estimator_sample<T>& s) {
      estimator_sample<T> g = s;
      g.passed_gate = s.passed_gate && gate_(s.gate);
      inner_.add(g);
    }
    void add_fix(const gps_fix& f) { inner_.add_fix(f); }
    void refit() { inner_.refit(); }
    [[nodiscard]] estimator_result<T> result() const { return inner_.result(); }
    void reset() { inner_.reset(); }
    [[nodiscard]] const bind_t<E, T>& inner() const { return inner_; }

   private:
    bind_t<Gate, T> gate_;
    bind_t<E, T> inner_;
  };
};

template <class Primary, class Fallback>
struct with_fallback {
  static_assert(is_estimator_policy_v<Primary> && is_estimator_policy_v<Fallback>,
                "autocal: with_fallback<Primary, Fallback>: both must be estimator policies");
  using category = estimator_tag;
  struct parameters {
    typename Primary::parameters primary{};
    typename Fallback::parameters fallback{};
  };
  template <class T>
  class type {
   public:
    explicit type(const parameters& p = {}) : primary_(p.primary), fallback_(p.fallback) {}
    void add(const estimator_sample<T>& s) {
      primary_.add(s);
      fallback_.add(s);
      follow_primary_remounts();
    }
    void add_fix(const gps_fix& f) {
      primary_.add_fix(f);
      fallback_.add_fix(f);
      follow_primary_remounts();
    }
    void refit() {
      primary_.refit();
      fallback_.refit();
    }
    /// The primary's result while it holds a yaw (a best guess, or converged); the fallback's
    /// while the primary has no data, or holds no yaw and the fallback does; else the
    /// primary's, whose counts and progress then say what it still lacks.
    ///
    /// So the fallback speaks where the primary's data hold no yaw: a log without GNSS speed,
    /// or whose every speed was a placeholder 0, gives the GNSS regression only its stops.
    [[nodiscard]] estimator_result<T> result() const {
      const estimator_result<T> r = primary_.result();
      if (std::optional<estimator_result<T>> f = speaking_fallback(r)) return *f;
      return r;
    }
    [[nodiscard]] bool using_fallback() const { return speaking_fallback(primary_.result()).has_value(); }
    void reset() {
      primary_.reset();
      fallback_.reset();
      primary_remounts_ = autocal::detail::remounts_of(primary_);
    }
    [[nodiscard]] const bind_t<Primary, T>& primary() const { return primary_; }
    [[nodiscard]] const bind_t<Fallback, T>& fallback() const { return fallback_; }

   private:
    /// The fallback's result when it speaks (the rule of `result()`), given the primary's.
    [[nodiscard]] std::optional<estimator_result<T>> speaking_fallback(const estimator_result<T>& r) const {
      const bool no_data = r.status == calibration_status::no_data;
      if (!no_data && holds_yaw(r)) return std::nullopt;
      estimator_result<T> f = fallback_.result();
      if (no_data || holds_yaw(f)) return f;
      return std::nullopt;
    }
    /// A remount the primary detected is one for the fallback too: it forgets the old mount's
    /// data (a fallback that detects none of its own would otherwise mix the two mounts).
    void follow_primary_remounts() {
      const std::size_t n = autocal::detail::remounts_of(primary_);
      if (n == primary_remounts_) return;
      primary_remounts_ = n;
      fallback_.reset();
    }

    bind_t<Primary, T> primary_;
    bind_t<Fallback, T> fallback_;
    std::size_t primary_remounts_ = 0;
  };
};

}  // namespace autocal::estimators
