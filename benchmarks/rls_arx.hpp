#pragma once
/// @file rls_arx.hpp
/// Baseline identifier for the benchmarks (not part of the library): recursive
/// least squares with exponential forgetting on the ARX(2) model
///
///   x_k = a1 x_{k−1} + a2 x_{k−2} + b0 u_k + b1 u_{k−1} + b2 u_{k−2}
///
/// with x the payload position and u the trolley position x_i. For a trolley
/// velocity that is constant between samples, x_i is piecewise linear, and the
/// exact discretisation of eq. 15 under that (triangle) hold has exactly this
/// form, so the model is unbiased on noise-free data. ωn and ζ come from the
/// discrete poles z = r e^{±iθ} (roots of z² − a1 z − a2): the continuous poles
/// are s = ln(z)/h, so σ = −ln(r)/h, ωd = θ/h, ωn = √(σ² + ωd²), ζ = σ/ωn —
/// a sqrt, a log, an acos and a sqrt per sample, comparable to the algebraic
/// estimator's solve. update() is noexcept and allocation-free.

#include <array>
#include <cmath>
#include <cstddef>
#include <limits>

#include "swayless/estimate/algebraic_estimator.hpp"

namespace swayless_bench {

template <typename Scalar>
class RlsArx2 {
 public:
  static constexpr int P = 5;  ///< parameters a1, a2, b0, b1, b2

  /// @param h       sample period, s
  /// @param lambda  forgetting factor in (0, 1]
  /// @param p0      initial covariance P = p0·I
  RlsArx2(Scalar h, Scalar lambda = Scalar(0.995), Scalar p0 = Scalar(1e8)) noexcept
      : h_(h), lambda_(lambda), inv_lambda_(Scalar(1) / lambda), p0_(p0) {
    reset();
  }

  void reset() noexcept {
    theta_.fill(Scalar(0));
    p_.fill(Scalar(0));
    for (int i = 0; i < P; ++i) p_[i * P + i] = p0_;
    x1_ = x2_ = u1_ = u2_ = Scalar(0);
    count_ = 0;
    estimate_ = {};
  }

  /// Feed the payload position x and the trolley position u at sample k.
  swayless::EstimateStatus update(Scalar x, Scalar u) noexcept {
    if (count_ >= 2) {
      const std::array<Scalar, P> phi{x1_, x2_, u, u1_, u2_};
      // P φ and φᵀ P φ
      std::array<Scalar, P> pphi{};
      for (int i = 0; i < P; ++i) {
        Scalar s = 0;
        for (int j = 0; j < P; ++j) s += p_[i * P + j] * phi[j];
        pphi[i] = s;
      }
      Scalar denom = lambda_;
      for (int i = 0; i < P; ++i) denom += phi[i] * pphi[i];
      const Scalar inv_denom = Scalar(1) / denom;
      Scalar pred = 0;
      for (int i = 0; i < P; ++i) pred += theta_[i] * phi[i];
      const Scalar err = x - pred;
      std::array<Scalar, P> gain{};
      for (int i = 0; i < P; ++i) {
        gain[i] = pphi[i] * inv_denom;
        theta_[i] += gain[i] * err;
      }
      // P ← (P − g (Pφ)ᵀ) / λ   (P symmetric, so (Pφ)ᵀ = φᵀ P)
      for (int i = 0; i < P; ++i)
        for (int j = 0; j < P; ++j) p_[i * P + j] = (p_[i * P + j] - gain[i] * pphi[j]) * inv_lambda_;
      poles();
    } else {
      estimate_.status = swayless::EstimateStatus::not_yet_valid;
    }
    x2_ = x1_;
    x1_ = x;
    u2_ = u1_;
    u1_ = u;
    ++count_;
    return estimate_.status;
  }

  const swayless::ModeEstimate<Scalar>& estimate() const noexcept { return estimate_; }
  const std::array<Scalar, P>& parameters() const noexcept { return theta_; }

 private:
  void poles() noexcept {
    using std::acos;
    using std::log;
    using std::sqrt;
    using swayless::EstimateStatus;
    const Scalar a1 = theta_[0], a2 = theta_[1];
    estimate_.status = EstimateStatus::nonpositive_stiffness;
    // complex pair iff a1² + 4 a2 < 0; then r² = −a2
    if (!(a1 * a1 + Scalar(4) * a2 < Scalar(0))) return;
    const Scalar r = sqrt(-a2);
    Scalar c = a1 / (Scalar(2) * r);
    c = c > Scalar(1) ? Scalar(1) : (c < Scalar(-1) ? Scalar(-1) : c);
    const Scalar sigma = -log(r) / h_;
    const Scalar wd = acos(c) / h_;
    const Scalar wn = sqrt(sigma * sigma + wd * wd);
    estimate_.wn = wn;
    estimate_.zeta = sigma / wn;
    estimate_.status = (estimate_.zeta >= Scalar(0) && estimate_.zeta < Scalar(1))
                           ? EstimateStatus::ok
                           : EstimateStatus::damping_out_of_range;
  }

  Scalar h_, lambda_, inv_lambda_, p0_;
  std::array<Scalar, P> theta_{};
  std::array<Scalar, P * P> p_{};
  Scalar x1_ = 0, x2_ = 0, u1_ = 0, u2_ = 0;
  std::size_t count_ = 0;
  swayless::ModeEstimate<Scalar> estimate_;
};

}  // namespace swayless_bench
