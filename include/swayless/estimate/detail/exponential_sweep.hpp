#pragma once
/// @file exponential_sweep.hpp
/// The inner loop of every fit of identify(): the driven mode's responses
/// (model/driven_mode.hpp) swept over a window of samples, one sample at a time,
/// with the interval exponentials e^{λh} computed once per distinct interval
/// length (and, for jittered intervals, from a reference interval by a series:
/// no trigonometric call per sample), in plain or in dual numbers.

#include <array>
#include <cmath>
#include <cstddef>
#include <limits>

#include "swayless/common/dual.hpp"

namespace swayless {
namespace detail {

/// exp(λh), λ = −α + iωd (the free mode's eigenvalue), for a sequence of interval
/// lengths h: reused while h changes by no more than `same` (the rounding of the
/// sample times themselves); otherwise, while |λ(h − h_ref)| ≤ series_limit, the
/// value at the reference length h_ref (the last one computed by exp/cos/sin)
/// times the Taylor series of exp(λ(h − h_ref)), summed to rounding; else by
/// exp/cos/sin, which becomes the new reference. Jittered sampling then costs no
/// trigonometric call per sample.
template <typename Real>
class IntervalExponential {
 public:
  IntervalExponential(Real alpha, Real wd, Real wn, Real same) noexcept
      : alpha_(alpha), wd_(wd), wn_(wn), same_(same) {}

  /// Sets (re, im) = exp(λh); false if they are those of the previous call.
  bool operator()(Real h, Real& re, Real& im) noexcept {
    using std::abs;
    if (abs(h - h_) <= same_) {
      re = re_;
      im = im_;
      return false;
    }
    const Real d = h - h_ref_;
    if (wn_ * abs(d) <= series_limit) {
      const Real xr = -alpha_ * d, xi = wd_ * d;
      Real sr = 1, si = 0, tr = 1, ti = 0;
      for (int j = 1; j <= max_terms; ++j) {  // term *= x / j
        const Real inv = Real(1) / Real(j);
        const Real nr = (tr * xr - ti * xi) * inv;
        ti = (tr * xi + ti * xr) * inv;
        tr = nr;
        sr += tr;
        si += ti;
        if (abs(tr) + abs(ti) <= std::numeric_limits<Real>::epsilon() * Real(0.25)) break;  // |sum| ≈ 1
      }
      re = re_ref_ * sr - im_ref_ * si;
      im = re_ref_ * si + im_ref_ * sr;
    } else {
      using std::cos;
      using std::exp;
      using std::sin;
      const Real e = exp(-alpha_ * h);
      re = e * cos(wd_ * h);
      im = e * sin(wd_ * h);
      h_ref_ = h;
      re_ref_ = re;
      im_ref_ = im;
    }
    h_ = h;
    re_ = re;
    im_ = im;
    return true;
  }

 private:
  static constexpr Real series_limit = Real(0.25);
  static constexpr int max_terms = 24;  ///< 0.25^24/24! < 1e-37
  Real alpha_, wd_, wn_, same_;
  Real h_ = std::numeric_limits<Real>::quiet_NaN(), re_ = 0, im_ = 0;
  Real h_ref_ = std::numeric_limits<Real>::infinity(), re_ref_ = 0, im_ref_ = 0;
};

/// e^{−αh}(cos ωd h, sin ωd h) as numbers of type T: plain for Real; for a dual
/// number with the derivatives d(re + i·im) = h (re + i·im) dλ, dλ = −dα + i dωd.
template <typename Real>
void exponential_as(Real, Real re, Real im, const Real&, const Real&, Real& ec, Real& es) noexcept {
  ec = re;
  es = im;
}
template <typename Real, int P>
void exponential_as(Real h, Real re, Real im, const Dual<Real, P>& alpha, const Dual<Real, P>& wd, Dual<Real, P>& ec,
                    Dual<Real, P>& es) noexcept {
  ec.v = re;
  es.v = im;
  for (int j = 0; j < P; ++j) {
    const Real lr = -alpha.d[j], li = wd.d[j];
    ec.d[j] = h * (re * lr - im * li);
    es.d[j] = h * (re * li + im * lr);
  }
}

/// The driven mode's three responses (driven_mode_responses() of driven_mode.hpp)
/// at samples 0 … m−1 of a window, handed to visit(k, forced, free_r, free_v)
/// one sample at a time. h[k], velocity[k]: the length and the trolley's
/// velocity of the interval (t_k, t_{k+1}); `same`: see IntervalExponential.
/// The forced response follows the recursion of driven_mode.hpp; the free ones
/// are the first row of the transition over τ = t_k − t_0, from
/// z = e^{λτ} (z ← z · e^{λh} per interval): φr = Re z + (α/ωd) Im z,
/// φv = Im z / ωd, and in dual numbers dz = τ z dλ.
/// The interval exponentials e^{λh_k} of one sweep, kept for the next sweep at
/// the same (ωn, ζ) (the dual-number pass that follows the plain one).
template <typename Real>
struct ExponentialCache {
  Real* re = nullptr;
  Real* im = nullptr;
  Real wn = std::numeric_limits<Real>::quiet_NaN(), zeta = std::numeric_limits<Real>::quiet_NaN();
};

/// With velocity_response, visit(k, forced, free_r, free_v, w) also receives w,
/// the response to −x_i' alone (r'' + 2ζωn r' + ωn² r = −x_i', from rest): the
/// forced response with input damping β is then forced + β w (forced computed
/// with beta_fraction = 0), linear in β.
template <bool velocity_response = false, typename T, typename Real, typename Visit>
void sweep_driven_mode(const Real* h, const Real* velocity, std::size_t m, const T& wn, const T& zeta,
                       Real beta_fraction, Real initial_trolley_velocity, Real same, Visit&& visit,
                       ExponentialCache<Real>* cache = nullptr) noexcept {
  using std::sqrt;
  const T alpha = zeta * wn;
  const T wd = wn * sqrt(T(Real(1)) - zeta * zeta);
  const T inv_wd = T(Real(1)) / wd;
  const T alpha_wd = alpha * inv_wd, wn2_wd = wn * wn * inv_wd;
  const T beta_wn2 = T(Real(2) * beta_fraction) * zeta / wn;  // β / ωn²
  IntervalExponential<Real> exponential(value_of(alpha), value_of(wd), value_of(wn), same);
  // read the cache if it holds this (ωn, ζ), else fill it
  const bool cached = cache && cache->re && cache->wn == value_of(wn) && cache->zeta == value_of(zeta);
  if (cache && cache->re && !cached) {
    cache->wn = value_of(wn);
    cache->zeta = value_of(zeta);
  }
  T r(Real(0)), v(Real(0));
  T p11(Real(1)), p12(Real(0)), p21(Real(0)), p22(Real(1)), ec(Real(1)), es(Real(0)), zr_t, zi_t;
  Real zr = 1, zi = 0, tau = 0;  // e^{λτ}
  Real previous_velocity = initial_trolley_velocity;
  T rw(Real(0)), vw(Real(0));  // the velocity response (velocity_response only)
  T inv_wn2(Real(0));
  if constexpr (velocity_response) {
    inv_wn2 = T(Real(1)) / (wn * wn);
    visit(std::size_t(0), r, T(Real(1)), T(Real(0)), rw);
  } else {
    visit(std::size_t(0), r, T(Real(1)), T(Real(0)));
  }
  for (std::size_t k = 0; k + 1 < m; ++k) {
    const Real vk = velocity[k];
    v -= T(vk - previous_velocity);  // the acceleration impulse at t_k
    previous_velocity = vk;
    Real re, im;
    bool changed;
    if (cached) {
      re = cache->re[k];
      im = cache->im[k];
      changed = k == 0 || re != cache->re[k - 1] || im != cache->im[k - 1];
    } else {
      changed = exponential(h[k], re, im);
      if (cache && cache->re) {
        cache->re[k] = re;
        cache->im[k] = im;
      }
    }
    if (changed) {
      exponential_as(h[k], re, im, alpha, wd, ec, es);
      const T a_s = alpha_wd * es;
      p11 = ec + a_s;
      p12 = inv_wd * es;
      p21 = -(wn2_wd * es);
      p22 = ec - a_s;
    }
    const T particular = -(beta_wn2 * T(vk));
    r -= particular;
    const T r1 = p11 * r + p12 * v;
    v = p21 * r + p22 * v;
    r = r1 + particular;
    const Real nr = zr * re - zi * im;
    zi = zr * im + zi * re;
    zr = nr;
    tau += h[k];
    exponential_as(tau, zr, zi, alpha, wd, zr_t, zi_t);
    if constexpr (velocity_response) {
      const T particular_w = -(inv_wn2 * T(vk));
      rw -= particular_w;
      const T rw1 = p11 * rw + p12 * vw;
      vw = p21 * rw + p22 * vw;
      rw = rw1 + particular_w;
      visit(k + 1, r, zr_t + alpha_wd * zi_t, inv_wd * zi_t, rw);
    } else {
      visit(k + 1, r, zr_t + alpha_wd * zi_t, inv_wd * zi_t);
    }
  }
}

/// The Gram matrices of the one-mode grid (one_mode_problem.hpp, project()):
/// the sums over the kept samples of (f, φr, φv) × (f, φr, φv, 1, y) and of 1,
/// y, y², at `Lanes` frequencies wn[l] and one ζ, in one sweep (the arithmetic
/// of sweep_driven_mode() interleaved so that the compiler can use vector
/// registers). The interval exponentials come from the series about a
/// reference interval up to |λd| ≤ series_limit, truncated below `tolerance` (an
/// error that only moves a grid cost, never a basin). `beta_fraction`: β / (2ζωn).
/// gram[l] gets the upper triangle of its top-left 5 × 5 block (the rest 0).
template <std::size_t Lanes, typename Real, typename Scalar, typename Gram>
void sweep_grid_lanes(const Real* h, const Real* velocity, std::size_t m, const unsigned char* keep, const Scalar* y,
                      Real same, Real initial_velocity, Real beta_fraction, Real series_limit, Real tolerance,
                      const Real* wn, Real zeta, Gram* gram) noexcept {
  constexpr std::size_t lanes = Lanes;
  using std::sqrt;
  using L = std::array<Real, lanes>;
  L alpha, wd, inv_wd, alpha_wd, wn2_wd, beta_wn2, r{}, v{}, zr, zi, p11, p12, p21, p22, re{}, im{};
  L re_ref{}, im_ref{};  // e^{λ h_ref}, the last interval computed by exp/cos/sin (IntervalExponential)
  Real h_ref = std::numeric_limits<Real>::infinity(), wn_max = 0;
  const Real root = sqrt(Real(1) - zeta * zeta);
  for (std::size_t l = 0; l < lanes; ++l) {
    alpha[l] = zeta * wn[l];
    wd[l] = wn[l] * root;
    inv_wd[l] = Real(1) / wd[l];
    alpha_wd[l] = alpha[l] * inv_wd[l];
    wn2_wd[l] = wn[l] * wn[l] * inv_wd[l];
    beta_wn2[l] = Real(2) * beta_fraction * zeta / wn[l];
    wn_max = std::max(wn_max, wn[l]);
    zr[l] = 1;
    zi[l] = 0;
    p11[l] = p22[l] = 1;
    p12[l] = p21[l] = 0;
  }
  // sums of (f, φr, φv) × (f, φr, φv, 1, y), per lane; n, Σy, Σy² shared
  L ff{}, fa{}, fb{}, f1{}, fy{}, aa{}, ab{}, a1{}, ay{}, bb{}, b1{}, by{};
  Real n1 = 0, y1 = 0, yy = 0;
  L f{}, a, b{};
  a.fill(Real(1));
  Real previous_velocity = initial_velocity, h_last = std::numeric_limits<Real>::quiet_NaN();
  for (std::size_t k = 0; k < m; ++k) {
    if (k > 0) {  // advance over (t_{k−1}, t_k)
      const Real vk = velocity[k - 1], jump = vk - previous_velocity, hk = h[k - 1];
      previous_velocity = vk;
      using std::abs;
      if (!(abs(hk - h_last) <= same)) {  // a new interval length (all lanes)
        h_last = hk;
        const Real d = hk - h_ref;
        if (wn_max * abs(d) <= series_limit) {
          // e^{λh} = e^{λh_ref} · e^{λd}, the series to tolerance (the
          // grid only needs the basins): terms while (ωmax |d|)^j / j! is above it
          int terms = 0;
          for (Real term = 1, x = wn_max * abs(d); term > tolerance && terms < 24;) term *= x / Real(++terms);
          L sr, si, tr, ti;
          sr.fill(Real(1));
          tr.fill(Real(1));
          si.fill(Real(0));
          ti.fill(Real(0));
          for (int j = 1; j <= terms; ++j) {
            const Real inv = Real(1) / Real(j);
            for (std::size_t l = 0; l < lanes; ++l) {
              const Real xr = -alpha[l] * d, xi = wd[l] * d;
              const Real nr = (tr[l] * xr - ti[l] * xi) * inv;
              ti[l] = (tr[l] * xi + ti[l] * xr) * inv;
              tr[l] = nr;
              sr[l] += tr[l];
              si[l] += ti[l];
            }
          }
          for (std::size_t l = 0; l < lanes; ++l) {
            re[l] = re_ref[l] * sr[l] - im_ref[l] * si[l];
            im[l] = re_ref[l] * si[l] + im_ref[l] * sr[l];
          }
        } else {
          using std::cos;
          using std::exp;
          using std::sin;
          for (std::size_t l = 0; l < lanes; ++l) {
            const Real e = exp(-alpha[l] * hk);
            re_ref[l] = re[l] = e * cos(wd[l] * hk);
            im_ref[l] = im[l] = e * sin(wd[l] * hk);
          }
          h_ref = hk;
        }
        for (std::size_t l = 0; l < lanes; ++l) {
          const Real a_s = alpha_wd[l] * im[l];
          p11[l] = re[l] + a_s;
          p12[l] = inv_wd[l] * im[l];
          p21[l] = -(wn2_wd[l] * im[l]);
          p22[l] = re[l] - a_s;
        }
      }
      for (std::size_t l = 0; l < lanes; ++l) {
        v[l] -= jump;
        const Real particular = -(beta_wn2[l] * vk);
        const Real rp = r[l] - particular;
        const Real r1 = p11[l] * rp + p12[l] * v[l];
        v[l] = p21[l] * rp + p22[l] * v[l];
        r[l] = r1 + particular;
        const Real nr = zr[l] * re[l] - zi[l] * im[l];
        zi[l] = zr[l] * im[l] + zi[l] * re[l];
        zr[l] = nr;
        f[l] = r[l];
        a[l] = zr[l] + alpha_wd[l] * zi[l];
        b[l] = inv_wd[l] * zi[l];
      }
    }
    if (keep && !keep[k]) continue;
    const Real yk = Real(y[k]);
    n1 += Real(1);
    y1 += yk;
    yy += yk * yk;
    for (std::size_t l = 0; l < lanes; ++l) {
      ff[l] += f[l] * f[l];
      fa[l] += f[l] * a[l];
      fb[l] += f[l] * b[l];
      f1[l] += f[l];
      fy[l] += f[l] * yk;
      aa[l] += a[l] * a[l];
      ab[l] += a[l] * b[l];
      a1[l] += a[l];
      ay[l] += a[l] * yk;
      bb[l] += b[l] * b[l];
      b1[l] += b[l];
      by[l] += b[l] * yk;
    }
  }
  for (std::size_t l = 0; l < lanes; ++l) {
    Gram& g = gram[l];
    g.setZero();
    g.template topLeftCorner<5, 5>() << ff[l], fa[l], fb[l], f1[l], fy[l], 0, aa[l], ab[l], a1[l], ay[l], 0, 0, bb[l],
        b1[l], by[l], 0, 0, 0, n1, y1, 0, 0, 0, 0, yy;
  }
}

}  // namespace detail
}  // namespace swayless
