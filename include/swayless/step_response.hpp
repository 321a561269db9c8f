#pragma once
/// @file step_response.hpp
/// The analytic response of the mode (eq. 15-16) to a velocity step V at t = 0
/// from rest, its derivatives with respect to (ωn, ζ), and the Cramér–Rao lower
/// bound (CRLB) of (ωn, ζ) for samples of it in white Gaussian noise.
///
/// With α = ζωn and β = ωd = ωn√(1−ζ²), the payload position is
///   x(t) = V t + A + e^{−αt} (B cos βt + C sin βt),
///   A = −2ζV/ωn = −2αV/(α²+β²),   B = −A,   C = (−V − αA)/β
/// (x(0) = 0, x'(0) = 0). The derivatives are exact (no finite differences).

#include <Eigen/Dense>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

namespace swayless {

/// x(t) and its partial derivatives ∂x/∂ωn, ∂x/∂ζ.
template <typename Scalar>
struct StepResponsePoint {
  Scalar x = 0;
  Scalar d_wn = 0;
  Scalar d_zeta = 0;
};

/// The velocity-step response for fixed (ωn, ζ, V), with everything that does
/// not depend on t computed once (a fit evaluates it at many sample times).
template <typename Scalar>
class VelocityStepModel {
 public:
  /// Needs ωn > 0 and |ζ| < 1 (ζ may be slightly negative: the formula is smooth
  /// through ζ = 0, which the least-squares fit uses).
  VelocityStepModel(Scalar wn, Scalar zeta, Scalar V) noexcept : wn_(wn), zeta_(zeta), V_(V) {
    using std::sqrt;
    root_ = sqrt(Scalar(1) - zeta * zeta);
    a_ = zeta * wn;                           // α
    b_ = wn * root_;                          // β
    const Scalar w2 = wn * wn, w4 = w2 * w2;  // α² + β²
    A_ = -Scalar(2) * a_ * V / w2;
    A_a_ = -Scalar(2) * V * (b_ * b_ - a_ * a_) / w4;
    A_b_ = Scalar(4) * a_ * b_ * V / w4;
    C_ = (-V - a_ * A_) / b_;
    C_a_ = (-A_ - a_ * A_a_) / b_;
    C_b_ = -a_ * A_b_ / b_ - C_ / b_;
  }

  StepResponsePoint<Scalar> operator()(Scalar t) const noexcept {
    using std::cos;
    using std::exp;
    using std::sin;
    // B = −A, B_α = −A_α, B_β = −A_β
    const Scalar E = exp(-a_ * t), c = cos(b_ * t), s = sin(b_ * t);
    const Scalar osc = -A_ * c + C_ * s;
    StepResponsePoint<Scalar> p;
    p.x = V_ * t + A_ + E * osc;
    const Scalar x_a = A_a_ + E * (-A_a_ * c + C_a_ * s) - t * E * osc;
    const Scalar x_b = A_b_ + E * (-A_b_ * c + C_b_ * s) + E * t * (A_ * s + C_ * c);
    // chain rule: α = ζωn, β = ωn√(1−ζ²)
    p.d_wn = x_a * zeta_ + x_b * root_;
    p.d_zeta = (x_a - x_b * zeta_ / root_) * wn_;
    return p;
  }

 private:
  Scalar wn_, zeta_, V_, root_, a_, b_, A_, A_a_, A_b_, C_, C_a_, C_b_;
};

/// Velocity-step response of eq. 15-16 from rest at one time (see file comment).
template <typename Scalar>
StepResponsePoint<Scalar> velocity_step_response(Scalar t, Scalar wn, Scalar zeta, Scalar V) noexcept {
  return VelocityStepModel<Scalar>(wn, zeta, V)(t);
}

/// Which parameters a fit estimates, for the CRLB.
struct FitParameters {
  bool damping = true;  ///< ζ estimated (false: known)
  bool offset = false;  ///< a constant measurement offset estimated
};

/// Standard deviations the CRLB allows for an unbiased estimator.
struct CramerRaoBound {
  double wn_std = std::numeric_limits<double>::quiet_NaN();
  double zeta_std = std::numeric_limits<double>::quiet_NaN();    ///< NaN when ζ is known
  double offset_std = std::numeric_limits<double>::quiet_NaN();  ///< NaN when the offset is known
};

/// CRLB of (ωn[, ζ][, offset]) from samples y_k = x(t_k) [+ offset] + n_k,
/// n_k ~ N(0, σ²) white: the inverse of the Fisher information JᵀJ/σ², J the
/// Jacobian of the analytic response (velocity_step_response) at the truth.
inline CramerRaoBound cramer_rao_bound(const std::vector<double>& times, double wn, double zeta, double V, double sigma,
                                       FitParameters params = {}) {
  const int p = 1 + (params.damping ? 1 : 0) + (params.offset ? 1 : 0);
  Eigen::MatrixXd fisher = Eigen::MatrixXd::Zero(p, p);
  Eigen::VectorXd j(p);
  for (double t : times) {
    const auto r = velocity_step_response(t, wn, zeta, V);
    int i = 0;
    j(i++) = r.d_wn;
    if (params.damping) j(i++) = r.d_zeta;
    if (params.offset) j(i++) = 1.0;
    fisher.noalias() += j * j.transpose();
  }
  fisher /= sigma * sigma;
  const Eigen::MatrixXd cov = fisher.inverse();
  CramerRaoBound b;
  int i = 0;
  b.wn_std = std::sqrt(cov(i, i));
  ++i;
  if (params.damping) {
    b.zeta_std = std::sqrt(cov(i, i));
    ++i;
  }
  if (params.offset) b.offset_std = std::sqrt(cov(i, i));
  return b;
}

}  // namespace swayless
