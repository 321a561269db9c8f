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
///
/// Representable range: the coefficients scale like V/ωn and V/ωn², so a tiny ωn
/// overflows them (in double, V/ωn² must stay below ~1e308: ωn = 1e-300 is out).
/// require_velocity_step_model() checks this and throws naming the value; the
/// model itself is noexcept and leaves the check to its callers (the
/// least-squares fit evaluates it at trial values). For ωn·t < ¼ the closed form
/// cancels (V t against the oscillation, leaving ~V ωn² t³/6; the derivatives
/// worse), so there x and its derivatives are summed as a power series in ωn·t
/// instead: accurate to a few ε relative for any ωn (e.g. 1e-10 rad/s).

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "swayless/common/validate.hpp"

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
  /// No checks: see representable() and require_velocity_step_model().
  VelocityStepModel(Scalar wn, Scalar zeta, Scalar V) noexcept : wn_(wn), zeta_(zeta), V_(V) {
    using std::sqrt;
    root_ = sqrt(Scalar(1) - zeta * zeta);
    a_ = zeta * wn;   // α
    b_ = wn * root_;  // β
    // With α² + β² = ωn², in ratios that do not form ωn⁴ (which over/underflows first):
    const Scalar v1 = V / wn, v2 = v1 / wn;                          // V/ωn, V/ωn²
    A_ = -Scalar(2) * zeta * v1;                                     // −2αV/(α²+β²)
    A_a_ = -Scalar(2) * v2 * (Scalar(1) - Scalar(2) * zeta * zeta);  // −2V(β²−α²)/(α²+β²)²
    A_b_ = Scalar(4) * zeta * root_ * v2;                            // 4αβV/(α²+β²)²
    C_ = (-V - a_ * A_) / b_;
    C_a_ = (-A_ - a_ * A_a_) / b_;
    C_b_ = -a_ * A_b_ / b_ - C_ / b_;
    series_coefficients();
  }

  /// True if every coefficient is finite (and β > 0): the closed form can be
  /// evaluated in Scalar. False e.g. for ωn = 1e-300 in double (V/ωn² overflows).
  bool representable() const noexcept {
    using std::isfinite;
    return isfinite(root_) && isfinite(a_) && isfinite(b_) && b_ > Scalar(0) && isfinite(A_) && isfinite(A_a_) &&
           isfinite(A_b_) && isfinite(C_) && isfinite(C_a_) && isfinite(C_b_);
  }

  StepResponsePoint<Scalar> operator()(Scalar t) const noexcept {
    using std::cos;
    using std::exp;
    using std::sin;
    const Scalar u = wn_ * t;  // ωn t
    if (u < series_limit) return series(t, u);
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
  // For ωn t < series_limit the closed form cancels (V t against the
  // oscillation, leaving ~V ωn² t³/6; its derivatives cancel worse), so x is
  // summed as a power series instead: x = (V/ωn) f(ωn t) with
  // f'' + 2ζ f' + f = τ, f(0) = f'(0) = 0, i.e. f = Σ a_k τ^k, a_3 = 1/6,
  // a_{k+2} = −(2ζ(k+1) a_{k+1} + a_k) / ((k+2)(k+1)); d_k = ∂a_k/∂ζ.
  // series_terms makes the truncation error < 1e-18 relative for τ < series_limit,
  // where the closed form is accurate to ~ε/τ⁴ (the ζ derivative, worst).
  static constexpr int series_terms = 16;
  static constexpr Scalar series_limit = Scalar(0.25);

  // 1/((k+2)(k+1)), at compile time: the coefficients are recomputed for every
  // (ωn, ζ) the fit tries.
  struct InverseDenominators {
    Scalar v[series_terms + 1]{};
    constexpr InverseDenominators() {
      for (int k = 0; k + 2 <= series_terms; ++k) v[k] = Scalar(1) / Scalar((k + 2) * (k + 1));
    }
  };
  static constexpr InverseDenominators inverse_den{};

  void series_coefficients() noexcept {
    f_[0] = f_[1] = f_[2] = fz_[0] = fz_[1] = fz_[2] = fz_[3] = Scalar(0);
    f_[3] = Scalar(1) / Scalar(6);
    for (int k = 2; k + 2 <= series_terms; ++k) {
      const Scalar inv = inverse_den.v[k];
      f_[k + 2] = -(Scalar(2) * zeta_ * Scalar(k + 1) * f_[k + 1] + f_[k]) * inv;
      fz_[k + 2] = -(Scalar(2) * Scalar(k + 1) * (f_[k + 1] + zeta_ * fz_[k + 1]) + fz_[k]) * inv;
    }
  }

  // Out of line: only the first samples after the step take it, and inlining it
  // into every evaluation slows the closed-form path of the fit.
  [[gnu::noinline]] StepResponsePoint<Scalar> series(Scalar t, Scalar u) const noexcept {
    // x = V t Σ a_k u^{k−1}, ∂x/∂ωn = V t² Σ (k−1) a_k u^{k−2}, ∂x/∂ζ = V t Σ d_k u^{k−1}
    Scalar sx = 0, sw = 0, sz = 0;
    for (int k = series_terms; k >= 3; --k) {
      sx = sx * u + f_[k];
      sw = sw * u + Scalar(k - 1) * f_[k];
      sz = sz * u + fz_[k];  // fz_[3] = 0
    }
    const Scalar vt = V_ * t;
    StepResponsePoint<Scalar> p;
    p.x = vt * (u * u * sx);
    p.d_wn = vt * t * (u * sw);
    p.d_zeta = vt * (u * u * sz);
    return p;
  }

  Scalar wn_, zeta_, V_, root_, a_, b_, A_, A_a_, A_b_, C_, C_a_, C_b_;
  Scalar f_[series_terms + 1], fz_[series_terms + 1];
};

/// Checks that (ωn, ζ, V) define a velocity-step response the closed form can
/// evaluate in Scalar: ωn finite and > 0, |ζ| < 1 (slightly negative ζ is the
/// fit's business), V finite, and every coefficient finite (see the file
/// comment). `who` prefixes the message.
/// @throws std::invalid_argument naming the offending value.
template <typename Scalar>
void require_velocity_step_model(const char* who, Scalar wn, Scalar zeta, Scalar V) {
  using std::abs;
  using std::isfinite;
  const auto num = [](Scalar v) { return detail::show_number(static_cast<double>(v)); };
  if (!isfinite(wn) || !(wn > Scalar(0)))
    SWAYLESS_THROW(std::invalid_argument, std::string(who) + ": wn must be finite and > 0, got " + num(wn));
  if (!isfinite(zeta) || !(abs(zeta) < Scalar(1)))
    SWAYLESS_THROW(std::invalid_argument, std::string(who) + ": zeta must be finite with |zeta| < 1, got " + num(zeta));
  if (!isfinite(V))
    SWAYLESS_THROW(std::invalid_argument, std::string(who) + ": the step magnitude V must be finite, got " + num(V));
  if (!VelocityStepModel<Scalar>(wn, zeta, V).representable())
    SWAYLESS_THROW(std::invalid_argument,
                   std::string(who) + ": the closed-form response is not representable for wn = " + num(wn) +
                       ", zeta = " + num(zeta) + ", V = " + num(V) +
                       ": its coefficients (~V/wn^2, V/(wn sqrt(1-zeta^2))) overflow the floating-point type");
}

/// Velocity-step response of eq. 15-16 from rest at one time (see file comment).
/// Preconditions as require_velocity_step_model() (not checked here).
template <typename Scalar>
StepResponsePoint<Scalar> velocity_step_response(Scalar t, Scalar wn, Scalar zeta, Scalar V) noexcept {
  return VelocityStepModel<Scalar>(wn, zeta, V)(t);
}

}  // namespace swayless
