#pragma once
/// @file baselines.hpp
/// The comparison estimators of the benchmark suite (not part of the library):
///  - solve_velocity_step(): the eq. 21 2×2 solve + condition number, operation
///    for operation the one in AlgebraicEstimator::solve(), so that the baselines
///    below pay for exactly the same solve and differ only in how they get I1..I3;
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

#include "swayless/algebraic_estimator.hpp"
#include "swayless/integrals.hpp"

namespace swayless_bench {

/// Eq. 21 (velocity step V) for the sample (t, x) with integrals i1..i3; the
/// same operations as AlgebraicEstimator<Scalar>::solve() without known damping.
template <typename Scalar>
swayless::ModeEstimate<Scalar> solve_velocity_step(Scalar t, Scalar x, Scalar i1, Scalar i2, Scalar i3,
                                                   Scalar V) noexcept {
  using std::abs;
  using std::sqrt;
  using swayless::EstimateStatus;
  swayless::ModeEstimate<Scalar> e;
  e.time = t;
  const Scalar cp = V * t * t * t / Scalar(6);
  const Scalar cq = cp * t / Scalar(4);
  const Scalar b00 = i1, b01 = i2 - cp, b10 = i2, b11 = i3 - cq;
  const Scalar r0 = -x, r1 = -i1;
  e.condition = swayless::condition_number_2x2(b00, b01, b10, b11);
  const Scalar det = b00 * b11 - b01 * b10;
  const Scalar scale = abs(b00 * b11) + abs(b01 * b10);
  if (!(abs(det) > Scalar(8) * std::numeric_limits<Scalar>::epsilon() * scale)) {
    e.status = EstimateStatus::singular;
    return e;
  }
  const Scalar two_zeta_wn = (r0 * b11 - b01 * r1) / det;
  const Scalar wn_squared = (b00 * r1 - b10 * r0) / det;
  if (!(wn_squared > Scalar(0))) {
    e.status = EstimateStatus::nonpositive_stiffness;
    return e;
  }
  e.wn = sqrt(wn_squared);
  e.zeta = two_zeta_wn / (Scalar(2) * e.wn);
  e.status = (e.zeta >= Scalar(0) && e.zeta < Scalar(1)) ? EstimateStatus::valid : EstimateStatus::damping_out_of_range;
  return e;
}

/// TrapezoidCascade<Scalar, 3> + the same input checks and 2×2 solve as
/// AlgebraicEstimator (velocity step of magnitude V).
template <typename Scalar>
class TrapezoidEstimator {
 public:
  explicit TrapezoidEstimator(Scalar V) noexcept : v_(V) {}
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
    estimate_ = solve_velocity_step(t, v[0], v[1], v[2], v[3], v_);
    return estimate_.status;
  }
  const swayless::ModeEstimate<Scalar>& estimate() const noexcept { return estimate_; }

 private:
  Scalar v_;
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
  explicit BatchRecompute(Scalar V) noexcept : v_(V) {}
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
    return solve_velocity_step(t_[n_ - 1], x_[n_ - 1], i1, i2, i3, v_);
  }

 private:
  Scalar v_;
  std::array<Scalar, W> t_{};
  std::array<Scalar, W> x_{};
  std::size_t n_ = 0;
};

}  // namespace swayless_bench
