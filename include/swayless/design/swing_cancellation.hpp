#pragma once
/// @file swing_cancellation.hpp
/// The rest of a move for a payload that was already swinging when it started:
/// the two remaining switches of the acceleration phase chosen so that the
/// whole move (the swing the payload had plus the one the move excites) leaves
/// the identified mode at rest.
///
/// The mode of driven_mode.hpp, r'' + 2αr' + ωn² r = −x_i'' − β x_i' (α = ζωn),
/// with the state (r0, r0') at t0 and a trolley velocity v(t) that is 0 before
/// t0 and after the move, has the Laplace transform (from t0)
///   (s² + 2αs + ωn²) R(s) = N(s),  N(s) = −(s + β) V(s) + (s + 2α) r0 + r0',
/// because x_i'' = v' transforms to s V(s). After the move r(t) is the free
/// mode 2 Re[N(p) e^{p(t−t0)} / (p − p̄)], p = −α + iωd: it swings with the
/// amplitude |N(p)| e^{−α(t−t0)} / ωd, and it is at rest iff N(p) = 0, i.e.
///   V(p) = C,   C = ((p + 2α) r0 + r0') / (p + β).
/// For a payload at rest C = 0, the condition the TDF (eq. 2) meets: every
/// velocity staircase v_max·G(s)·(step) has V(p) = 0 because G(p) = 0.
///
/// A staircase of velocity steps Δv_j at times u_j (from t0), each spread over a
/// ramp of duration τ (an acceleration-limited drive, profile.hpp), has
///   V(p) = B(p)/p · Σ Δv_j e^{−p u_j},   B(p) = (1 − e^{−pτ}) / (pτ)  (B = 1 at τ = 0).
/// The deceleration half is the plain TDF (its own sum is 0), so only the
/// acceleration half has to meet the condition. Its first step a0 = K·v_max at
/// u0 is already commanded, over its own ramp τ0 (transfer B0; τ0 = τ, B0 = B
/// when every change ramps alike); the remaining A = (1 − K) v_max is split into
/// a1 = λA at u1 and a2 = (1 − λ)A at u2, both after the lock and after the
/// first ramp's end u0 + τ0 (so that no two rising ramps add up):
///   a1 e^{−p u1} + a2 e^{−p u2} = W,   W = (p C − a0 B0(p) e^{−p u0}) / B(p).
/// For a payload at rest (C = 0) with τ0 = τ this is the TDF's own condition;
/// with a shorter first ramp (an acceleration-limited drive whose first step
/// ramps at the drive's limit, shaper.hpp) W = −a0 (B0/B) e^{−p u0}, and the
/// switches of the TDF's shape (u2 = u1 + π/ωd, both steps on the line of W:
/// z1 (a1 − a2 e^{απ/ωd}) = W, closed form) are the TDF's turned and scaled for
/// the first ramp's transfer; with K = 1/4 the TDF is insensitive to a small
/// error of ω̂ to first order, so that solution is preferred (least_sensitive)
/// unless its first switch falls too late after the lock.
/// Two vectors of lengths a_j e^{α u_j} that add up to W: a triangle, solvable
/// iff |a1 e^{αu1} − a2 e^{αu2}| ≤ |W| ≤ a1 e^{αu1} + a2 e^{αu2}, each angle
/// free modulo 2π (a later switch by whole damped periods; with damping a later
/// step also weighs more). The earliest end of the acceleration u2 is found by
/// a scan (steps of 1/64 damped period over three periods after the lock) and
/// polished by Newton on the exact complex equation.
/// With C = 0 the paper's TDF (λ = A1/(1−K), u = T1, T2) is one of the
/// solutions. If no split works (a swing too large for the remaining velocity
/// change), both steps are aligned with W one damped period apart, which
/// reduces the swing as much as that velocity change can; `exact` is false and
/// `residual` is the amplitude left.
///
/// Everything here is noexcept, allocation-free and works in the forward frame
/// (v ≥ 0); a backward move mirrors r0, r0' and the velocities.

#include <cmath>
#include <complex>
#include <limits>

#include "swayless/common/validate.hpp"

namespace swayless {

/// The identified mode as the design needs it.
template <typename Scalar>
struct SwingMode {
  Scalar wn = 0;             ///< rad/s, > 0
  Scalar zeta = 0;           ///< [0, 1)
  Scalar beta_fraction = 1;  ///< β / (2ζωn): 1 absolute, 0 relative (driven_mode.hpp)
  Scalar alpha() const noexcept { return zeta * wn; }
  Scalar wd() const noexcept {
    using std::sqrt;
    return wn * sqrt(Scalar(1) - zeta * zeta);
  }
  std::complex<Scalar> pole() const noexcept { return {-alpha(), wd()}; }
  Scalar beta() const noexcept { return Scalar(2) * beta_fraction * alpha(); }
};

/// B(p) = (1 − e^{−pτ}) / (pτ), the ramp's (boxcar's) transfer; 1 at τ = 0.
template <typename Scalar>
std::complex<Scalar> ramp_transfer(std::complex<Scalar> p, Scalar ramp_time) noexcept {
  using std::abs;
  const std::complex<Scalar> x = p * ramp_time;
  if (abs(x) < Scalar(1e-4)) return Scalar(1) - x / Scalar(2) + x * x / Scalar(6);
  return (Scalar(1) - std::exp(-x)) / x;
}

/// C = ((p + 2α) r0 + r0') / (p + β): the V(p) that leaves the mode at rest.
template <typename Scalar>
std::complex<Scalar> rest_condition(const SwingMode<Scalar>& m, Scalar r0, Scalar v0) noexcept {
  const std::complex<Scalar> p = m.pole();
  return ((p + Scalar(2) * m.alpha()) * r0 + v0) / (p + m.beta());
}

/// N(p)/ωd of a whole move: velocity steps dv[j] at times u[j] (from t0), each a
/// ramp of ramp_time, after the state (r0, r0') at t0. The mode then swings with
/// the amplitude |result|·e^{−α(t−t0)} (length unit) once the move is over.
template <typename Scalar>
std::complex<Scalar> residual_phasor(const SwingMode<Scalar>& m, Scalar r0, Scalar v0, const Scalar* u,
                                     const Scalar* dv, int n, Scalar ramp_time) noexcept {
  const std::complex<Scalar> p = m.pole();
  std::complex<Scalar> sum(0);
  for (int j = 0; j < n; ++j) sum += dv[j] * std::exp(-p * u[j]);
  const std::complex<Scalar> V = ramp_transfer(p, ramp_time) / p * sum;
  return (-(p + m.beta()) * V + (p + Scalar(2) * m.alpha()) * r0 + v0) / m.wd();
}

/// The same with the first step dv[0] ramped over its own first_ramp_time.
template <typename Scalar>
std::complex<Scalar> residual_phasor(const SwingMode<Scalar>& m, Scalar r0, Scalar v0, const Scalar* u,
                                     const Scalar* dv, int n, Scalar ramp_time, Scalar first_ramp_time) noexcept {
  if (n < 1 || first_ramp_time == ramp_time) return residual_phasor(m, r0, v0, u, dv, n, ramp_time);
  const std::complex<Scalar> p = m.pole();
  std::complex<Scalar> sum(0);
  for (int j = 1; j < n; ++j) sum += dv[j] * std::exp(-p * u[j]);
  const std::complex<Scalar> V =
      (ramp_transfer(p, first_ramp_time) * dv[0] * std::exp(-p * u[0]) + ramp_transfer(p, ramp_time) * sum) / p;
  return (-(p + m.beta()) * V + (p + Scalar(2) * m.alpha()) * r0 + v0) / m.wd();
}

/// The acceleration phase after the lock.
template <typename Scalar>
struct AccelerationPhase {
  Scalar u1 = 0, u2 = 0;    ///< switch times from t0, u1 < u2
  Scalar dv1 = 0, dv2 = 0;  ///< velocity steps at u1, u2 (≥ 0, sum (1 − K) v_max)
  bool found = false;       ///< a design exists (false: nothing usable, e.g. invalid inputs)
  bool exact = false;       ///< the mode is cancelled; false: best effort, see residual
  /// |N(p)|/ωd left by the acceleration phase (length unit, at t0; 0 when exact up to rounding).
  Scalar residual = 0;
};

namespace detail {

/// Smallest u ≥ u_min with e^{−iωd u} pointing along `angle`.
template <typename Scalar>
Scalar next_time_at_phase(Scalar angle, Scalar wd, Scalar u_min) noexcept {
  using std::ceil;
  using std::fmod;
  const Scalar two_pi = Scalar(2) * pi<Scalar>;
  Scalar base = fmod(-angle, two_pi);
  if (base < Scalar(0)) base += two_pi;
  base /= wd;
  const Scalar period = two_pi / wd;
  const Scalar k = u_min > base ? ceil((u_min - base) / period) : Scalar(0);
  return base + k * period;
}

/// Newton on a1 e^{−p u1} + a2 e^{−p u2} = W from (u1, u2); true if converged.
template <typename Scalar>
bool polish_switches(std::complex<Scalar> p, Scalar a1, Scalar a2, std::complex<Scalar> W, Scalar& u1,
                     Scalar& u2) noexcept {
  using std::abs;
  for (int it = 0; it < 30; ++it) {
    const std::complex<Scalar> e1 = std::exp(-p * u1), e2 = std::exp(-p * u2);
    const std::complex<Scalar> f = a1 * e1 + a2 * e2 - W;
    const Scalar scale = abs(W) + a1 * abs(e1) + a2 * abs(e2);
    if (abs(f) <= Scalar(64) * std::numeric_limits<Scalar>::epsilon() * scale) return true;
    const std::complex<Scalar> j1 = -p * a1 * e1, j2 = -p * a2 * e2;
    const Scalar det = j1.real() * j2.imag() - j2.real() * j1.imag();
    if (!(abs(det) > Scalar(0))) return false;
    const Scalar d1 = (f.real() * j2.imag() - j2.real() * f.imag()) / det;
    const Scalar d2 = (j1.real() * f.imag() - f.real() * j1.imag()) / det;
    u1 -= d1;
    u2 -= d2;
    if (!std::isfinite(u1) || !std::isfinite(u2)) return false;
  }
  const std::complex<Scalar> f = a1 * std::exp(-p * u1) + a2 * std::exp(-p * u2) - W;
  return abs(f) <= Scalar(1e-6) * (abs(W) + a1 + a2);
}

}  // namespace detail

/// The two remaining acceleration switches (file comment), forward frame.
/// @param mode      identified mode (ωn > 0, 0 ≤ ζ < 1)
/// @param r0, v0    swing state (r, r') at t0, before the move (forward frame)
/// @param a0, u0    the first step (K·v_max) and its time from t0
/// @param remaining (1 − K) v_max, the velocity change still to make (> 0)
/// @param ramp_time τ of every later step (0: ideal steps)
/// @param u_min     earliest allowed switch (the lock, from t0)
/// @param first_ramp_time τ0 of the first step (< 0, the default: ramp_time);
///        the switches come after its end u0 + τ0 as well
/// @param least_sensitive false: the earliest pair (the scan); true: of the
///        earliest pair and the two of the TDF's shape (u2 = u1 + π/ωd, both
///        steps on the line of W, one either way, each at its earliest after
///        u_min), the one whose acceleration phase leaves the least at ωn·(1 ± 2 %).
///        With K = 1/4 the TDF is insensitive to a small error of ω̂ to first
///        order; the earliest pair is not.
template <typename Scalar>
AccelerationPhase<Scalar> design_acceleration_phase(const SwingMode<Scalar>& mode, Scalar r0, Scalar v0, Scalar a0,
                                                    Scalar u0, Scalar remaining, Scalar ramp_time, Scalar u_min,
                                                    Scalar first_ramp_time = Scalar(-1),
                                                    bool least_sensitive = false) noexcept {
  using std::abs;
  using std::arg;
  using std::exp;
  using std::isfinite;
  AccelerationPhase<Scalar> best;
  if (first_ramp_time < Scalar(0)) first_ramp_time = ramp_time;
  if (!(mode.wn > Scalar(0)) || !(mode.zeta >= Scalar(0)) || !(mode.zeta < Scalar(1)) || !(remaining > Scalar(0)) ||
      !isfinite(r0) || !isfinite(v0) || !isfinite(a0) || !isfinite(u0) || !isfinite(u_min) ||
      !(ramp_time >= Scalar(0)) || !(first_ramp_time >= Scalar(0)) || !isfinite(first_ramp_time))
    return best;
  if (first_ramp_time != ramp_time && u0 + first_ramp_time > u_min) u_min = u0 + first_ramp_time;
  const std::complex<Scalar> p = mode.pole();
  const Scalar wd = mode.wd();
  const std::complex<Scalar> B = ramp_transfer(p, ramp_time);
  const std::complex<Scalar> W =
      first_ramp_time == ramp_time
          ? p * rest_condition(mode, r0, v0) / B - a0 * exp(-p * u0)
          : (p * rest_condition(mode, r0, v0) - a0 * ramp_transfer(p, first_ramp_time) * exp(-p * u0)) / B;
  const Scalar period = Scalar(2) * pi<Scalar> / wd, step = period / Scalar(64);
  // what the acceleration phase leaves if the mode is at ωn (1 ± 2 %) instead
  const auto sensitivity = [&](const AccelerationPhase<Scalar>& c) {
    Scalar sum = 0;
    for (const Scalar f : {Scalar(0.98), Scalar(1.02)}) {
      SwingMode<Scalar> m = mode;
      m.wn *= f;
      const std::complex<Scalar> q = m.pole();
      sum += abs((a0 * ramp_transfer(q, first_ramp_time) * exp(-q * u0) +
                  ramp_transfer(q, ramp_time) * (c.dv1 * exp(-q * c.u1) + c.dv2 * exp(-q * c.u2))) /
                     q -
                 rest_condition(m, r0, v0));
    }
    return sum;
  };
  Scalar least = std::numeric_limits<Scalar>::infinity();
  if (least_sensitive) {
    // e^{−p(u + π/ωd)} = −e^{απ/ωd} e^{−pu}: z1 (a1 − a2 e^{απ/ωd}) = W, so z1 along
    // W with a1 − a2 e^{απ/ωd} = |W| e^{−α u1}, or against it with −|W| e^{−α u1}; a1 + a2 = A
    const Scalar half = pi<Scalar> / wd, grow = exp(mode.alpha() * half);
    for (const Scalar side : {Scalar(1), Scalar(-1)}) {
      AccelerationPhase<Scalar> c;
      c.u1 = detail::next_time_at_phase(side > Scalar(0) ? arg(W) : arg(W) + pi<Scalar>, wd, u_min);
      c.u2 = c.u1 + half;
      c.dv1 = (remaining * grow + side * abs(W) * exp(-mode.alpha() * c.u1)) / (Scalar(1) + grow);
      c.dv2 = remaining - c.dv1;
      c.found = c.exact = c.dv1 > Scalar(0) && c.dv1 < remaining;
      if (c.found && sensitivity(c) < least) {
        least = sensitivity(c);
        best = c;
      }
    }
  }
  AccelerationPhase<Scalar> scan;
  // Scan the later switch u2 upwards from the lock; for each, the earlier one
  // u1 ∈ [u_min, u2) where a1 = (W − A z2)/(z1 − z2) is real (z = e^{−pu}), with
  // 0 ≤ a1 ≤ A; the first such pair (the earliest end of the acceleration) is
  // polished by Newton on the exact equation.
  const auto imag_part = [&](Scalar u1, std::complex<Scalar> z2) {
    return ((W - remaining * z2) * std::conj(exp(-p * u1) - z2)).imag();
  };
  for (int k = 1; k <= 192 && !scan.found; ++k) {
    const Scalar u2 = u_min + Scalar(k) * step;
    const std::complex<Scalar> z2 = exp(-p * u2);
    Scalar previous_u1 = u_min, previous_h = imag_part(u_min, z2);
    for (int j = 1; j < k && !scan.found; ++j) {
      const Scalar u1 = u_min + Scalar(j) * step;
      const Scalar h = imag_part(u1, z2);
      if ((previous_h <= Scalar(0)) != (h <= Scalar(0))) {
        Scalar lo = previous_u1, hi = u1, h_lo = previous_h;
        for (int it = 0; it < 60; ++it) {
          const Scalar mid = (lo + hi) / Scalar(2);
          const Scalar h_mid = imag_part(mid, z2);
          if ((h_mid <= Scalar(0)) == (h_lo <= Scalar(0))) {
            lo = mid;
            h_lo = h_mid;
          } else {
            hi = mid;
          }
        }
        Scalar v1 = (lo + hi) / Scalar(2), v2 = u2;
        const std::complex<Scalar> z1 = exp(-p * v1);
        const Scalar a1 = ((W - remaining * z2) / (z1 - z2)).real();
        if (a1 > Scalar(0) && a1 < remaining && detail::polish_switches(p, a1, remaining - a1, W, v1, v2) &&
            v1 >= u_min && v2 > v1 + Scalar(1e-6) * (Scalar(1) + v1)) {
          scan.found = true;
          scan.exact = true;
          scan.u1 = v1;
          scan.u2 = v2;
          scan.dv1 = a1;
          scan.dv2 = remaining - a1;
        }
      }
      previous_u1 = u1;
      previous_h = h;
    }
  }
  if (scan.found && (!best.found || sensitivity(scan) < least)) best = scan;
  if (!best.found) {
    // best effort: both halves aligned with W, one damped period apart
    const Scalar u = detail::next_time_at_phase(arg(W), wd, u_min);
    best.found = true;
    best.exact = false;
    best.u1 = u;
    best.u2 = u + Scalar(2) * pi<Scalar> / wd;
    best.dv1 = best.dv2 = remaining / Scalar(2);
  }
  const std::complex<Scalar> left = best.dv1 * exp(-p * best.u1) + best.dv2 * exp(-p * best.u2) - W;
  // back to N(p)/ωd: N = −(p + β) B(p)/p · (left)
  best.residual = abs(-(p + mode.beta()) * B / p * left) / wd;
  if (best.exact && !(best.residual <= Scalar(1e-6) * (Scalar(1) + abs(r0) + abs(v0) / mode.wn))) best.exact = false;
  return best;
}

}  // namespace swayless
