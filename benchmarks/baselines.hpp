#pragma once
/// @file baselines.hpp
/// The comparison estimators of the benchmark suite (not part of the library):
///  - the library's eq. 21 solve (swayless::solve_mode(), the one AlgebraicEstimator
///    runs), so that the baselines below pay for exactly the same solve and differ
///    only in how they get I1..I3;
///  - TrapezoidEstimator: TrapezoidCascade (the paper's O(h²) accuracy level) + that solve;
///  - BatchRecompute: the direct port of the paper's Alg. 1: at every sample,
///    re-integrate the whole record from t = 0 (cumtrapz applied three times),
///    then solve. Implemented as tight scalar loops over preallocated storage —
///    cheaper than a real cumtrapz (no temporary arrays) or a Dormand–Prince
///    re-integration, so it is a *lower bound* on what such a port costs.

#include <array>
#include <cmath>
#include <cstddef>
#include <limits>

#include "swayless/estimate/algebraic_estimator.hpp"
#include "swayless/estimate/integrals.hpp"

namespace swayless_bench {

/// The library's eq. 21 options for a velocity step V, ζ estimated.
template <typename Scalar>
swayless::AlgebraicOptions<Scalar> velocity_step_options(Scalar V) noexcept {
  swayless::AlgebraicOptions<Scalar> o;
  o.input = swayless::StepInput::velocity;
  o.magnitude = V;
  return o;
}

/// TrapezoidCascade<Scalar, 3> + the same input checks and 2×2 solve as
/// AlgebraicEstimator (velocity step of magnitude V).
template <typename Scalar>
class TrapezoidEstimator {
 public:
  explicit TrapezoidEstimator(Scalar V) noexcept : options_(velocity_step_options(V)) {}
  void reset() noexcept {
    integrals_.reset();
    estimate_ = {};
  }
  swayless::EstimateStatus update(Scalar t, Scalar x) noexcept {
    using std::isfinite;
    if (!isfinite(t) || !isfinite(x) || t < Scalar(0) || (integrals_.count() > 0 && !(t > integrals_.time()))) {
      estimate_.status = swayless::EstimateStatus::rejected_sample;
      return estimate_.status;
    }
    if (integrals_.count() == 0 && t > Scalar(0)) integrals_.update(Scalar(0), Scalar(0));
    integrals_.update(t, x);
    if (integrals_.count() < 4 || !(t > Scalar(0))) {
      estimate_ = {};
      estimate_.time = t;
      return estimate_.status;
    }
    const auto& v = integrals_.values();
    estimate_ = swayless::solve_mode(options_, t, v[0], v[1], v[2], v[3]);
    return estimate_.status;
  }
  const swayless::ModeEstimate<Scalar>& estimate() const noexcept { return estimate_; }

 private:
  swayless::AlgebraicOptions<Scalar> options_;
  swayless::TrapezoidCascade<Scalar, 3> integrals_;
  swayless::ModeEstimate<Scalar> estimate_;
};

/// Alg. 1 ported literally: keep the record, and at every sample re-integrate
/// it from scratch (trapezoid rule three times in cascade — what cumtrapz(cumtrapz(
/// cumtrapz(x))) computes at the last sample), then the same 2×2 solve. O(n) per
/// sample, where n is the number of samples since the step. Capacity W samples.
template <typename Scalar, std::size_t W>
class BatchRecompute {
 public:
  explicit BatchRecompute(Scalar V) noexcept : options_(velocity_step_options(V)) {}
  void reset() noexcept { n_ = 0; }
  std::size_t size() const noexcept { return n_; }
  /// Appends (t, x) (ignored when full) and re-solves over the whole record.
  swayless::ModeEstimate<Scalar> update(Scalar t, Scalar x) noexcept {
    if (n_ < W) {
      t_[n_] = t;
      x_[n_] = x;
      ++n_;
    }
    return recompute();
  }
  /// Re-integrates all n samples from scratch and solves.
  swayless::ModeEstimate<Scalar> recompute() const noexcept {
    if (n_ < 4) return {};
    Scalar i1 = 0, i2 = 0, i3 = 0;
    for (std::size_t k = 1; k < n_; ++k) {
      const Scalar h = t_[k] - t_[k - 1];
      const Scalar half = Scalar(0.5) * h;
      const Scalar i1n = i1 + half * (x_[k - 1] + x_[k]);
      const Scalar i2n = i2 + half * (i1 + i1n);
      const Scalar i3n = i3 + half * (i2 + i2n);
      i1 = i1n;
      i2 = i2n;
      i3 = i3n;
    }
    return swayless::solve_mode(options_, t_[n_ - 1], x_[n_ - 1], i1, i2, i3);
  }

 private:
  swayless::AlgebraicOptions<Scalar> options_;
  std::array<Scalar, W> t_{};
  std::array<Scalar, W> x_{};
  std::size_t n_ = 0;
};

}  // namespace swayless_bench
