#pragma once
/// @file statistics.hpp
/// The statistics the fits report with: the standard deviation of ω̂n after a
/// clamped ζ̂ < 0 (clamped_damping_wn_std), an interval that holds a bounded bias
/// (bias_bounded_std), and the χ² tail of the fits' tests (chi_square_tail).
/// Derivations and the simulations that check them: docs/identify.md.

#include <algorithm>
#include <cmath>

#include "swayless/common/constants.hpp"

namespace swayless {

/// The standard deviation reported for ω̂n when the fit's ζ̂ < 0 is clamped to
/// ζ = 0 (ω̂n itself stays the unconstrained least-squares estimate, unbiased).
///
/// The fit gives (ω̂, ζ̂) with standard deviations (σω, σζ) and correlation ρ:
/// to first order a bivariate normal around the truth. Given the true ζ,
/// ω̂ − ωn is normal with mean ρ σω/σζ · (ζ̂ − ζ) and standard deviation
/// σc = σω √(1 − ρ²) (the ζ-known fit). Within the runs with ζ̂ < 0 the mean
/// does not vanish: they are the runs whose ζ̂ fell below the truth, so with
/// |ρ| near 1 the interval ω̂ ± 1.96 σω misses the truth far more often than 5 %
/// (0.74 measured on a random trolley motion). The reported interval
/// ω̂ ± 1.96 σ̂ instead holds every shift ρ σω (ζ − ζ̂)/σζ of a plausible ζ in
/// [0, ζup] and the conditional noise, combined in quadrature:
///   1.96 σ̂ = √((1.96 σc)² + (|ρ| σω (ζup − ζ̂)/σζ)²).
/// Plausible is judged within the clamped runs, where x = −ζ̂/σζ > 0 follows the
/// normal truncated to ζ̂ < 0 (a = ζ/σζ its shift): the exact bound at 95 %,
/// Φ(−a − x) = 0.05 Φ(−a), is approximated by the line through its values at
/// a = 0 (x = 1.96) and a = ½ (x = 1.66):
///   ζup = max(0, κ ζ̂ + q σζ),  κ = 1.661, q = 3.256,
/// which, simulated on the bivariate normal model, holds the truth in 0.95–0.97
/// of the clamped runs for ζ ≤ σζ/2, 0.94 at ζ = σζ and 0.91–0.93 at ζ = 1.5 σζ,
/// for ρ from 0.3 to 0.98 (fewer than 7 % of all runs are clamped beyond);
/// tests/test_identify.cpp measures it on the rig (docs/accuracy.md).
/// (The midpoint of the union of the conditional intervals as the estimate,
/// instead of ω̂, covers as well but biases ω̂ by up to 0.57 of its bound.)
template <typename Scalar>
Scalar clamped_damping_wn_std(Scalar wn_std, Scalar zeta, Scalar zeta_std, Scalar correlation) noexcept {
  using std::abs;
  using std::sqrt;
  constexpr Scalar z95 = Scalar(1.959963984540054), slope = Scalar(1.661073185737670),
                   intercept = Scalar(3.255643619731046);
  if (!(zeta_std > Scalar(0)) || !(wn_std > Scalar(0)) || !(zeta < Scalar(0))) return wn_std;
  const Scalar rho = std::min(abs(correlation), Scalar(1));
  const Scalar x = -zeta / zeta_std;                                    // > 0
  const Scalar reach = x + std::max(Scalar(0), intercept - slope * x);  // (ζup − ζ̂)/σζ
  const Scalar conditional = z95 * sqrt(std::max(Scalar(0), Scalar(1) - rho * rho));
  const Scalar shift = rho * reach;
  return wn_std * sqrt(conditional * conditional + shift * shift) / z95;
}

/// The standard deviation reported for an estimate whose error is normal with
/// std σ about a bias of unknown size |b| ≤ bias_bound (a held midpoint β:
/// IdentifyResult::damping_bias_bound): the half-width h of the interval that
/// holds the truth with probability 95 % at the worst bias |b| = bias_bound,
///   Φ((h − b)/σ) − Φ((−h − b)/σ) = 0.95,
/// divided by 1.96, so that ±1.96 σ̂ is that interval (a smaller |b| is covered
/// more often). h = 1.96 σ at b = 0 and tends to b + 1.645 σ for b ≫ σ; the
/// root, in [max(1.96 σ, b + 1.645 σ), b + 1.96 σ], by bisection (60 halvings).
/// σ itself where bias_bound ≤ 0 or either is not finite.
template <typename Scalar>
Scalar bias_bounded_std(Scalar std_dev, Scalar bias_bound) noexcept {
  using std::erfc;
  using std::isfinite;
  using std::sqrt;
  constexpr Scalar z95 = Scalar(1.959963984540054), z90 = Scalar(1.644853626951472);
  if (!(bias_bound > Scalar(0)) || !(std_dev > Scalar(0)) || !isfinite(std_dev) || !isfinite(bias_bound))
    return std_dev;
  const Scalar b = bias_bound / std_dev;  // in units of σ
  const auto miss = [b](Scalar h) {       // P(outside ±h) at the bias b, minus 5 %: decreasing in h
    return Scalar(0.5) * (erfc((h - b) / sqrt(Scalar(2))) + erfc((h + b) / sqrt(Scalar(2)))) - Scalar(0.05);
  };
  Scalar low = std::max(z95, b + z90), high = b + z95;
  for (int i = 0; i < 60 && low < high; ++i) {
    const Scalar mid = Scalar(0.5) * (low + high);
    (miss(mid) > Scalar(0) ? low : high) = mid;
  }
  return std_dev * high / z95;
}

/// Upper tail of the χ² distribution with k ≥ 1 degrees of freedom at x
/// (closed form for integer k: a finite sum, with erfc for odd k).
template <typename Real>
Real chi_square_tail(Real x, int k) noexcept {
  using std::erfc;
  using std::exp;
  using std::sqrt;
  if (!(x > Real(0))) return Real(1);
  const Real half = x / Real(2);
  Real sum = 0;
  if (k % 2 == 0) {
    Real term = exp(-half);
    for (int j = 0; j < k / 2; ++j) {
      sum += term;
      term *= half / Real(j + 1);
    }
  } else {
    sum = erfc(sqrt(half));
    Real term = Real(2) * sqrt(half / pi<Real>) * exp(-half);  // (x/2)^{1/2} e^{−x/2} / Γ(3/2)
    for (int j = 0; j < (k - 1) / 2; ++j) {
      sum += term;
      term *= half / (Real(j) + Real(1.5));
    }
  }
  return std::min(std::max(sum, Real(0)), Real(1));
}

namespace detail {
using swayless::chi_square_tail;  // its old home
}  // namespace detail

}  // namespace swayless
