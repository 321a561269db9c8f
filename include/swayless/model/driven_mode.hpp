#pragma once
/// @file driven_mode.hpp
/// The swing mode driven by a measured trolley trajectory, the model a real rig
/// needs (any drive motion, either damping mechanism, any initial swing).
///
/// With r the payload's displacement relative to the trolley (what a camera on
/// the trolley or an angle sensor measures) and x_i the trolley position,
///   r'' + 2ζωn r' + ωn² r = −x_i'' − β x_i',
/// β = 2ζωn when the damping acts on the payload's absolute velocity (air drag:
/// eq. 15 of the paper, in absolute coordinates x = x_i + r:
/// x'' + 2ζωn x' + ωn² x = ωn² x_i) and β = 0 when it acts on the swing itself
/// (rope, hook and pivot friction). DampingMechanism::midpoint takes β = ζωn,
/// the middle of the physical range [0, 2ζωn]: when the mechanism is not known
/// it halves the worst-case bias of either extreme.
///
/// Exact discretisation. The trolley is sampled at t_0 < … < t_{n−1} and
/// interpolated linearly (exact for the ideal velocity steps of the paper's
/// profiles; for a smooth motion the error is that of the trapezoid rule on the
/// acceleration, O((ωn h)²/12) relative). Then x_i' = v_k is constant on
/// (t_k, t_{k+1}) and x_i'' is an impulse (v_k − v_{k−1}) δ(t − t_k), so from
/// sample to sample
///   r'(t_k⁺) = r'(t_k⁻) − (v_k − v_{k−1}),
///   s(t_{k+1}) = Φ(h)(s(t_k⁺) − s_p) + s_p,   s_p = (−β v_k / ωn², 0),
/// with s = (r, r') and Φ(h) the closed-form transition matrix of the free mode
/// (α = ζωn, ωd = ωn√(1−ζ²)):
///   Φ = e^{−αh} [[cos ωd h + (α/ωd) sin ωd h,  sin ωd h / ωd],
///                [−(ωn²/ωd) sin ωd h,          cos ωd h − (α/ωd) sin ωd h]].
/// No integrator, no step size: the result is exact for the interpolated input
/// at any (non-uniform) sampling.
///
/// The response splits into a part linear in the initial state,
///   r(t) = r_forced(t) + r(t_0) φ_r(t) + r'(t_0⁺) φ_v(t),
/// which lets a fit solve the initial state (and an offset and a gain) by linear
/// least squares (identify.hpp). All functions are templates on the number type,
/// so that the same code gives exact derivatives with a dual number (common/dual.hpp).

#include <cmath>
#include <cstddef>

#include "swayless/common/dual.hpp"
#include "swayless/model/damping_mechanism.hpp"

namespace swayless {

/// The free mode's transition over one interval (file comment), for 0 ≤ ζ < 1.
template <typename T>
struct ModeTransition {
  T p11, p12, p21, p22;

  template <typename Scalar>
  ModeTransition(const T& wn, const T& zeta, Scalar h) {
    using std::cos;
    using std::exp;
    using std::sin;
    using std::sqrt;
    const T alpha = zeta * wn;
    const T root = sqrt(T(Scalar(1)) - zeta * zeta);
    const T wd = wn * root;
    const T c = cos(wd * T(h)), s = sin(wd * T(h)), e = exp(-(alpha * T(h)));
    const T s_over_wd = s / wd, a_s = alpha * s_over_wd;
    p11 = e * (c + a_s);
    p12 = e * s_over_wd;
    p21 = -(e * wn * wn * s_over_wd);
    p22 = e * (c - a_s);
  }
  void apply(T& r, T& v) const {
    const T r1 = p11 * r + p12 * v;
    v = p21 * r + p22 * v;
    r = r1;
  }
};

/// The three responses of the driven mode at the samples (file comment):
/// forced[k] = r(t_k) from r(t_0) = 0, r'(t_0⁻) = 0 with the trolley moving at
/// `initial_trolley_velocity` before t_0 (so r'(t_0⁺) = −(v_0 − that)); free_r[k]
/// and free_v[k] the free responses to r(t_0) = 1 and r'(t_0⁺) = 1.
/// Preconditions (not checked here; identify() checks them): n ≥ 2, times
/// strictly increasing and finite, trolley finite, ωn > 0, 0 ≤ ζ < 1.
template <typename T, typename Scalar>
void driven_mode_responses(const Scalar* times, const Scalar* trolley, std::size_t n, const T& wn, const T& zeta,
                           Scalar beta_fraction, Scalar initial_trolley_velocity, T* forced, T* free_r, T* free_v) {
  const T beta = T(Scalar(2) * beta_fraction) * zeta * wn;
  const T inv_wn2 = T(Scalar(1)) / (wn * wn);
  T r(Scalar(0)), v(Scalar(0)), fr_r(Scalar(1)), fr_v(Scalar(0)), fv_r(Scalar(0)), fv_v(Scalar(1));
  Scalar previous_velocity = initial_trolley_velocity;
  forced[0] = r;
  free_r[0] = fr_r;
  free_v[0] = fv_r;
  for (std::size_t k = 0; k + 1 < n; ++k) {
    const Scalar h = times[k + 1] - times[k];
    const Scalar velocity = (trolley[k + 1] - trolley[k]) / h;
    v -= T(velocity - previous_velocity);  // the acceleration impulse at t_k
    previous_velocity = velocity;
    const ModeTransition<T> phi(wn, zeta, h);
    const T particular = -(beta * T(velocity) * inv_wn2);
    r -= particular;
    phi.apply(r, v);
    r += particular;
    phi.apply(fr_r, fr_v);
    phi.apply(fv_r, fv_v);
    forced[k + 1] = r;
    free_r[k + 1] = fr_r;
    free_v[k + 1] = fv_r;
  }
}

}  // namespace swayless
