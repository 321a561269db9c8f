#pragma once
/// @file one_mode_problem.hpp
/// The least-squares problem of identify()'s one-mode fit over one window
/// (DrivenModeProblem): the driven mode of model/driven_mode.hpp with its
/// nuisance parameters, by variable projection (docs/identify.md, "The fit").

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>

#include "swayless/common/dual.hpp"
#include "swayless/common/statistics.hpp"
#include "swayless/estimate/detail/exponential_sweep.hpp"
#include "swayless/estimate/detail/fit_common.hpp"
#include "swayless/estimate/identify_options.hpp"
#include "swayless/estimate/identify_result.hpp"
#include "swayless/model/damping_mechanism.hpp"

namespace swayless {
namespace detail {

/// The least-squares problem of the fit over one window of samples, on
/// caller-owned buffers (no allocation). θ = (ωn, [ζ], [g], [g·r(t_0), g·r'(t_0⁺)], [o], [g·β]):
/// the non-linear part (ωn[, ζ]) is fitted by Levenberg–Marquardt on the cost
/// with the linear part c at its least-squares optimum (variable projection,
/// Kaufman's Gauss–Newton step: the Schur complement of the full normal
/// matrix). A point costs two sweeps over the samples, each accumulating its
/// part of the Gram matrix: one in plain numbers (the responses: c and the
/// cost), one in dual numbers (the model's derivatives at that c). With the
/// input damping estimated (set_input_damping_estimated()), g·β is one more
/// linear parameter: the column of the velocity response w (sweep_driven_mode()).
template <typename Scalar>
class DrivenModeProblem : public FitWindow<Scalar> {
  using Base = FitWindow<Scalar>;
  using Base::fit_offset_, Base::fit_scale_, Base::fit_state_, Base::h_, Base::initial_velocity_, Base::keep_, Base::m_,
      Base::max_growth, Base::same_, Base::span_, Base::velocity_, Base::y_, Base::zeta_held_;

 public:
  using Real = IdentifyReal<Scalar>;
  using Base::covariance;
  using Base::damping_known;
  using Mat = IdMat<Real>;
  using Vec = IdVec<Real>;
  using D = Dual<Real, 2>;
  /// Gram matrix (upper triangle) over the kept samples of u = (f, φr, φv, 1, y, w)
  /// and of the model's derivatives ∂m/∂ωn, ∂m/∂ζ (w: only with β estimated).
  using Gram = Eigen::Matrix<Real, 8, 8>;
  using LinMat = Eigen::Matrix<Real, Eigen::Dynamic, Eigen::Dynamic, 0, 5, 5>;
  using LinVec = Eigen::Matrix<Real, Eigen::Dynamic, 1, 0, 5, 1>;

  /// t, y, xi: the window's m samples; h, velocity: m − 1 elements, filled here;
  /// keep (m, may be null: all kept) marks the samples fitted; cache_re,
  /// cache_im (m − 1 elements, may be null) keep a sweep's interval exponentials.
  /// options.damping_fit: estimated starts with β estimated; declared and
  /// automatic with β declared (automatic: the midpoint).
  DrivenModeProblem(const Scalar* t, const Scalar* y, const Scalar* xi, std::size_t m, Real* h, Real* velocity,
                    const unsigned char* keep, const IdentifyOptions<Scalar>& o, Real* cache_re = nullptr,
                    Real* cache_im = nullptr) noexcept
      : Base(t, y, xi, m, h, velocity, keep, o) {
    cache_.re = cache_re;
    cache_.im = cache_im;
    nonlinear_ = zeta_held_ ? 1 : 2;
    declared_fraction_ = o.damping_fit == DampingFit::declared ? input_damping_fraction<Real>(o.damping) : Real(0.5);
    set_input_damping_estimated(o.damping_fit == DampingFit::estimated);
  }

  /// β free (one more linear parameter) or the declared fraction; the sums and
  /// the interval exponentials kept stay valid (they do not depend on β).
  void set_input_damping_estimated(bool on) noexcept {
    estimate_beta_ = on;
    beta_fraction_ = on ? Real(0) : declared_fraction_;
    q_ = 0;
    if (fit_scale_) basis_[q_++] = F;
    if (fit_state_) {
      basis_[q_++] = R;
      basis_[q_++] = V;
    }
    if (fit_offset_) basis_[q_++] = One;
    if (on) basis_[q_++] = W;
  }
  bool input_damping_estimated() const noexcept { return estimate_beta_; }

  int parameters() const noexcept { return nonlinear_ + q_; }
  int nonlinear() const noexcept { return nonlinear_; }
  Real known_damping() const noexcept { return zeta_held_ ? *zeta_held_ : Real(0); }
  Real zeta_of(const Vec& theta) const noexcept { return zeta_held_ ? *zeta_held_ : theta(1); }

  /// The responses' part of the Gram matrix (u × u) at (ωn, ζ), one sweep in plain numbers.
  void responses(Real wn, Real zeta, Gram& g) const noexcept {
    if (estimate_beta_)
      responses_with<true>(wn, zeta, g);
    else
      responses_with<false>(wn, zeta, g);
  }

  /// Variable projection on plain numbers (the grid): the cost with the linear
  /// parameters at their optimum at (wn[i], ζ), i < count, several frequencies per
  /// sweep (the arithmetic of responses(), interleaved so that the compiler can
  /// use vector registers). With β estimated the grid takes the midpoint (it only
  /// needs the basins).
  void project(const Real* wn, std::size_t count, Real zeta, Real* cost) const noexcept {
    const std::size_t whole = count - count % lanes;
    for (std::size_t i = 0; i < whole; i += lanes) project_lanes(wn + i, zeta, cost + i);
    if (whole == count) return;
    // the rest, padded with copies of the last frequency
    std::array<Real, lanes> w, c;
    for (std::size_t l = 0; l < lanes; ++l) w[l] = wn[std::min(whole + l, count - 1)];
    project_lanes(w.data(), zeta, c.data());
    for (std::size_t i = whole; i < count; ++i) cost[i] = c[i - whole];
  }

  /// The derivatives' part of the Gram matrix (∂m/∂θ × (u, ∂m/∂θ)) at the
  /// non-linear parameters θ and the linear ones c, one sweep in dual numbers.
  void derivatives(const Vec& theta, const LinVec& c, Gram& g) const noexcept {
    if (estimate_beta_)
      derivatives_with<true>(theta, c, g);
    else
      derivatives_with<false>(theta, c, g);
  }

  /// The linear parameters c at their least-squares optimum for the responses'
  /// sums; returns the cost.
  Real solve_linear(const Gram& g, LinVec& c) const noexcept {
    using std::isfinite;
    using std::sqrt;
    const Real s = fit_scale_ ? Real(0) : Real(1);  // target τ = y − s·f
    const Real tt = at(g, Y, Y) - Real(2) * s * at(g, F, Y) + s * s * at(g, F, F);
    c.resize(q_);
    if (q_ == 0) return isfinite(tt) ? std::max(tt, Real(0)) : std::numeric_limits<Real>::infinity();
    LinMat a(q_, q_);
    LinVec rhs(q_), scale(q_);
    for (int i = 0; i < q_; ++i) {
      const Real d = at(g, basis_[i], basis_[i]);
      scale(i) = d > Real(0) ? Real(1) / sqrt(d) : Real(0);
    }
    for (int i = 0; i < q_; ++i) {
      rhs(i) = scale(i) * (at(g, basis_[i], Y) - s * at(g, basis_[i], F));
      for (int j = 0; j < q_; ++j) a(i, j) = scale(i) * scale(j) * at(g, basis_[i], basis_[j]);
    }
    const Eigen::LDLT<LinMat> ldlt(a);
    const LinVec u = ldlt.solve(rhs);
    c = scale.cwiseProduct(u);
    const Real cost = tt - rhs.dot(u);
    return isfinite(cost) && c.allFinite() ? std::max(cost, Real(0)) : std::numeric_limits<Real>::infinity();
  }

  /// The full normal matrix JᵀJ (p × p, θ's order) and Jᵀr from the sums at θ
  /// and c (derivatives() at the same c); returns the cost Σ r² (from the sums).
  Real full(const Gram& g, const LinVec& c, Mat& normal, Vec& gradient) const noexcept {
    using std::isfinite;
    const int p = parameters(), n = nonlinear_;
    const Coefficients k = coefficients(c);
    constexpr int columns[5] = {F, R, V, One, W};
    const Real weight[5] = {k.f, k.r, k.v, k.offset, k.w};  // the model Σ weight_j u_columns[j]
    const auto r_dot = [&](int column) {                    // rᵀ(column), r = y − model
      Real v = at(g, column, Y);
      for (int j = 0; j < 5; ++j) v -= weight[j] * at(g, column, columns[j]);
      return v;
    };
    Real cost = at(g, Y, Y);
    for (int i = 0; i < 5; ++i) {
      cost -= Real(2) * weight[i] * at(g, columns[i], Y);
      for (int j = 0; j < 5; ++j) cost += weight[i] * weight[j] * at(g, columns[i], columns[j]);
    }
    normal.resize(p, p);
    gradient.resize(p);
    for (int j = 0; j < n; ++j) {
      for (int l = j; l < n; ++l) normal(j, l) = normal(l, j) = at(g, Dw + j, Dw + l);
      for (int i = 0; i < q_; ++i) normal(j, n + i) = normal(n + i, j) = at(g, Dw + j, basis_[i]);
      gradient(j) = r_dot(Dw + j);
    }
    for (int i = 0; i < q_; ++i) {
      for (int l = i; l < q_; ++l) normal(n + i, n + l) = normal(n + l, n + i) = at(g, basis_[i], basis_[l]);
      gradient(n + i) = r_dot(basis_[i]);
    }
    return isfinite(cost) && normal.allFinite() && gradient.allFinite() ? std::max(cost, Real(0))
                                                                        : std::numeric_limits<Real>::infinity();
  }

  /// One Levenberg–Marquardt pass on the non-linear parameters (variable
  /// projection): the cost at the linear optimum, the reduced normal matrix (the
  /// Schur complement of the full one) and gradient. Keeps the sums and c.
  Real pass(const Vec& theta, Mat& normal, Vec& gradient) noexcept {
    responses(theta(0), zeta_of(theta), last_gram_);
    const Real cost = solve_linear(last_gram_, last_c_);
    if (!(cost < std::numeric_limits<Real>::infinity())) return cost;
    derivatives(theta, last_c_, last_gram_);
    Mat n_full;
    Vec g_full;
    full(last_gram_, last_c_, n_full, g_full);
    const int n = nonlinear_;
    normal = n_full.topLeftCorner(n, n);
    gradient = g_full.head(n);
    if (q_ > 0) Base::template reduce_to_nonlinear<LinMat, LinVec>(n_full, n, q_, normal);
    using std::isfinite;
    return normal.allFinite() && gradient.allFinite() ? cost : std::numeric_limits<Real>::infinity();
  }
  const Gram& last_gram() const noexcept { return last_gram_; }
  const LinVec& last_linear() const noexcept { return last_c_; }

  /// The full θ from the non-linear parameters and the linear ones.
  Vec full_parameters(const Vec& theta, const LinVec& c) const noexcept {
    Vec all(parameters());
    all.head(nonlinear_) = theta.head(nonlinear_);
    all.tail(q_) = c;
    return all;
  }

  /// The linear parameters c for given values of the nuisance parameters (and of
  /// β, rad/s, used with β estimated).
  LinVec linear_for(Real scale, Real initial_position, Real initial_velocity, Real offset,
                    Real input_damping = Real(0)) const noexcept {
    LinVec c(q_);
    for (int i = 0; i < q_; ++i) switch (basis_[i]) {
        case F: c(i) = scale; break;
        case R: c(i) = scale * initial_position; break;
        case V: c(i) = scale * initial_velocity; break;
        case One: c(i) = offset; break;
        default: c(i) = scale * input_damping; break;
      }
    return c;
  }

  /// ωn > 0, −0.9 < ζ < 0.99, and a free response that grows (ζ < 0) by less than
  /// e^max_growth over the window (beyond, the sums lose every digit to cancellation).
  bool in_domain(const Vec& theta) const noexcept {
    using std::isfinite;
    const Real z = zeta_of(theta);
    return theta(0) > Real(0) && isfinite(theta(0)) && z > Real(-0.9) && z < Real(0.99) &&
           -z * theta(0) * span_ < max_growth;
  }

  /// Σ r² over the kept samples computed from the residuals themselves (the
  /// sums' cost cancels digits when the fit is close); r stored in `out` if given.
  Real residual_cost(const Vec& theta, const LinVec& c, Real* out = nullptr) const noexcept {
    const Coefficients k = coefficients(c);
    Real cost = 0;
    const auto add = [&](std::size_t i, Real r) {
      if (out) out[i] = r;
      if (!keep_ || keep_[i]) cost += r * r;
    };
    if (estimate_beta_)
      sweep_driven_mode<true>(
          h_, velocity_, m_, theta(0), zeta_of(theta), beta_fraction_, initial_velocity_, same_,
          [&](std::size_t i, Real f, Real a, Real b, Real w) {
            add(i, Real(y_[i]) - (k.f * f + k.r * a + k.v * b + k.w * w + k.offset));
          },
          &cache_);
    else
      sweep_driven_mode(
          h_, velocity_, m_, theta(0), zeta_of(theta), beta_fraction_, initial_velocity_, same_,
          [&](std::size_t i, Real f, Real a, Real b) {
            add(i, Real(y_[i]) - (k.f * f + k.r * a + k.v * b + k.offset));
          },
          &cache_);
    using std::isfinite;
    return isfinite(cost) ? cost : std::numeric_limits<Real>::infinity();
  }

  /// With β estimated: at θ (non-linear parameters) with the linear ones at
  /// their optimum there, for the noise variance s2 (one sweep in plain and one
  /// in dual numbers), var(β̂), and the variance of the declared constraint's
  /// violation d̂ = β̂ − 2fζ̂ω̂n (f the declared fraction) and its covariance with
  /// ω̂n; false if the information is singular. A fit that holds d = 0 while the
  /// truth has d = δ is shifted, to first order, by −δ cov(ω̂n, d̂)/var(d̂) (the
  /// constrained least-squares estimate: the free one projected onto d = 0 in
  /// the metric of the information).
  bool input_damping_moments_at(const Vec& theta, Real s2, Real& beta_variance, Real& constraint_variance,
                                Real& wn_constraint_covariance, Real& zeta_constraint_covariance) const noexcept {
    Gram g;
    LinVec c;
    responses(theta(0), zeta_of(theta), g);
    if (!(solve_linear(g, c) < std::numeric_limits<Real>::infinity())) return false;
    derivatives(theta, c, g);
    Mat normal, cov;
    Vec gradient;
    full(g, c, normal, gradient);
    if (!normal.allFinite() || !covariance(normal, s2, cov)) return false;
    const Vec a = input_damping_gradient(full_parameters(theta, c));
    beta_variance = std::max(Real(a.dot(cov * a)), Real(0));
    Vec d = a;  // ∂d̂/∂θ
    d(0) -= Real(2) * declared_fraction_ * zeta_of(theta);
    if (nonlinear_ == 2) d(1) -= Real(2) * declared_fraction_ * theta(0);
    const Vec cd = cov * d;
    constraint_variance = std::max(Real(d.dot(cd)), Real(0));
    wn_constraint_covariance = cd(0);
    zeta_constraint_covariance = nonlinear_ == 2 ? cd(1) : Real(0);
    return true;
  }

  /// Fills the result from the solution θ (all p parameters; normal = JᵀJ there);
  /// `kept` samples fitted. With β estimated, β̂ outside [0, 2ζ̂ω̂n] is projected
  /// onto it and the std of ω̂n widened as for ζ̂ < 0 (clamped_damping_wn_std()).
  void fill(IdentifyResult<Scalar>& r, const Vec& theta, const Mat& normal, Real cost,
            std::size_t kept) const noexcept {
    using std::sqrt;
    const int p = parameters();
    r.samples = kept;
    r.parameters = p;
    const Real wn = theta(0), zeta = zeta_of(theta);
    r.wn = Scalar(wn);
    r.zeta = Scalar(zeta);
    const Real noise = sqrt(std::max(cost, Real(0)) / (Real(kept) - Real(p)));
    r.noise_std = Scalar(noise);
    Mat cov;
    if (!covariance(normal, noise * noise, cov)) {
      r.status = IdentifyStatus::no_excitation;
      return;
    }
    const Real wn_std = sqrt(cov(0, 0));
    r.wn_std = Scalar(wn_std);
    r.zeta_std = Scalar(nonlinear_ == 2 ? sqrt(cov(1, 1)) : Real(0));
    if (nonlinear_ == 2) r.wn_zeta_correlation = Scalar(cov(0, 1) / (wn_std * sqrt(cov(1, 1))));
    const Real g = fit_scale_ ? theta(nonlinear_) : Real(1);
    for (int i = 0; i < q_; ++i) {
      const int c = nonlinear_ + i;
      switch (basis_[i]) {
        case F:
          r.scale = Scalar(g);
          r.scale_std = Scalar(sqrt(cov(c, c)));
          break;
        case R: r.initial_position = Scalar(theta(c) / g); break;
        case V: r.initial_velocity = Scalar(theta(c) / g); break;
        case One:
          r.offset = Scalar(theta(c));
          r.offset_std = Scalar(sqrt(cov(c, c)));
          break;
        default: break;
      }
    }
    r.unclamped_zeta = r.zeta;
    r.unclamped_wn_std = r.wn_std;
    r.input_damping_estimated = estimate_beta_;
    if (!estimate_beta_) {
      r.input_damping_fraction = Scalar(beta_fraction_);
      r.input_damping_fraction_std = Scalar(0);
      r.input_damping = Scalar(Real(2) * beta_fraction_ * zeta * wn);
      r.input_damping_std = Scalar(0);
      r.unclamped_input_damping = r.input_damping;
    } else {
      // β̂ = (g·β)/g; its gradient a over θ, var = aᵀ C a (delta method)
      const Vec a = input_damping_gradient(theta);
      const Real beta = theta(nonlinear_ + q_ - 1) / g;
      const Real beta_std = sqrt(std::max(Real(a.dot(cov * a)), Real(0)));
      r.unclamped_input_damping = Scalar(beta);
      r.input_damping_std = Scalar(beta_std);
      // the two constraints β ≥ 0 and e = 2ζωn − β ≥ 0, each a normal estimate
      // correlated with ω̂n: the projection of clamped_damping_wn_std()
      Vec e = -a;
      e(0) += Real(2) * zeta;
      if (nonlinear_ == 2) e(1) += Real(2) * wn;
      const Real upper = Real(2) * zeta * wn - beta;
      Real projected = beta;
      const auto widen = [&](Real value, const Vec& grad) {
        const Real s = sqrt(std::max(Real(grad.dot(cov * grad)), Real(0)));
        const Real rho = s > Real(0) ? Real((cov * grad)(0)) / (wn_std * s) : Real(0);
        r.wn_std = Scalar(clamped_damping_wn_std<Real>(wn_std, value, s, rho));
        r.input_damping_clamped = true;
      };
      if (beta < Real(0)) {
        projected = 0;
        widen(beta, a);
      } else if (upper < Real(0)) {
        projected = std::max(Real(2) * zeta * wn, Real(0));
        widen(upper, e);
      }
      r.input_damping = Scalar(projected);
      if (zeta > Real(0)) {
        const Real f = projected / (Real(2) * zeta * wn), f_free = beta / (Real(2) * zeta * wn);
        Vec af = a / (Real(2) * zeta * wn);
        af(0) -= f_free / wn;
        if (nonlinear_ == 2) af(1) -= f_free / zeta;
        r.input_damping_fraction = Scalar(f);
        r.input_damping_fraction_std = Scalar(sqrt(std::max(Real(af.dot(cov * af)), Real(0))));
      }
    }
    using std::isfinite;
    if (!(wn > Real(0)) || !isfinite(wn_std))
      r.status = IdentifyStatus::not_converged;
    else if (!(zeta < Real(1)))
      r.status = IdentifyStatus::damping_out_of_range;
    else
      r.status = IdentifyStatus::ok;
  }

 private:
  /// Indices into Gram.
  enum : int { F = 0, R = 1, V = 2, One = 3, Y = 4, W = 5, Dw = 6, Dz = 7 };
  static constexpr std::size_t lanes = 8;
  /// The grid's interval exponentials: the series up to |λd| ≤ 0.25, truncated
  /// below 1e-5 (an error that only moves a grid cost, never a basin).
  static constexpr Real grid_series_limit = Real(0.25), grid_series_tolerance = Real(1e-5);

  /// ∂β̂/∂θ for β̂ = θ_W / g (all p parameters; β estimated).
  Vec input_damping_gradient(const Vec& theta) const noexcept {
    Vec a = Vec::Zero(parameters());
    const int w = nonlinear_ + q_ - 1;
    const Real g = fit_scale_ ? theta(nonlinear_) : Real(1);
    a(w) = Real(1) / g;
    if (fit_scale_) a(nonlinear_) = -theta(w) / (g * g);
    return a;
  }

  template <bool with_w>
  void responses_with(Real wn, Real zeta, Gram& g) const noexcept {
    Real ff = 0, fa = 0, fb = 0, f1 = 0, fy = 0, aa = 0, ab = 0, a1 = 0, ay = 0, bb = 0, b1 = 0, by = 0, n1 = 0, y1 = 0,
         yy = 0;
    Real fw = 0, aw = 0, bw = 0, w1 = 0, wy = 0, ww = 0;
    const auto add = [&](std::size_t k, Real f, Real a, Real b) {
      if (keep_ && !keep_[k]) return false;
      const Real y = Real(y_[k]);
      ff += f * f;
      fa += f * a;
      fb += f * b;
      f1 += f;
      fy += f * y;
      aa += a * a;
      ab += a * b;
      a1 += a;
      ay += a * y;
      bb += b * b;
      b1 += b;
      by += b * y;
      n1 += Real(1);
      y1 += y;
      yy += y * y;
      return true;
    };
    if constexpr (with_w)
      sweep_driven_mode<true>(
          h_, velocity_, m_, wn, zeta, beta_fraction_, initial_velocity_, same_,
          [&](std::size_t k, Real f, Real a, Real b, Real w) {
            if (!add(k, f, a, b)) return;
            fw += f * w;
            aw += a * w;
            bw += b * w;
            w1 += w;
            wy += w * Real(y_[k]);
            ww += w * w;
          },
          &cache_);
    else
      sweep_driven_mode(
          h_, velocity_, m_, wn, zeta, beta_fraction_, initial_velocity_, same_,
          [&](std::size_t k, Real f, Real a, Real b) { add(k, f, a, b); }, &cache_);
    g.setZero();
    g.template topLeftCorner<5, 5>() << ff, fa, fb, f1, fy, 0, aa, ab, a1, ay, 0, 0, bb, b1, by, 0, 0, 0, n1, y1, 0, 0,
        0, 0, yy;
    if constexpr (with_w) {
      g(F, W) = fw;
      g(R, W) = aw;
      g(V, W) = bw;
      g(One, W) = w1;
      g(Y, W) = wy;
      g(W, W) = ww;
    }
  }

  template <bool with_w>
  void derivatives_with(const Vec& theta, const LinVec& c, Gram& g) const noexcept {
    const Real wn = theta(0), zeta = zeta_of(theta);
    const Coefficients k = coefficients(c);
    // ∂ω·(f, φr, φv, 1, y, ∂ω, ∂ζ), ∂ζ·(f, φr, φv, 1, y, ∂ζ), ∂ω·w, ∂ζ·w
    Real sums[15] = {};
    const auto add = [&](std::size_t i, Real dw, Real dz, Real f, Real a, Real b) {
      const Real y = Real(y_[i]);
      sums[0] += dw * f;
      sums[1] += dw * a;
      sums[2] += dw * b;
      sums[3] += dw;
      sums[4] += dw * y;
      sums[5] += dw * dw;
      sums[6] += dw * dz;
      sums[7] += dz * f;
      sums[8] += dz * a;
      sums[9] += dz * b;
      sums[10] += dz;
      sums[11] += dz * y;
      sums[12] += dz * dz;
    };
    const D w0 = D::variable(wn, 0), z0 = zeta_held_ ? D(zeta) : D::variable(zeta, 1);
    if constexpr (with_w)
      sweep_driven_mode<true>(
          h_, velocity_, m_, w0, z0, beta_fraction_, initial_velocity_, same_,
          [&](std::size_t i, const D& f, const D& a, const D& b, const D& w) {
            if (keep_ && !keep_[i]) return;
            const Real dw = k.f * f.d[0] + k.r * a.d[0] + k.v * b.d[0] + k.w * w.d[0];
            const Real dz = k.f * f.d[1] + k.r * a.d[1] + k.v * b.d[1] + k.w * w.d[1];
            add(i, dw, dz, f.v, a.v, b.v);
            sums[13] += dw * w.v;
            sums[14] += dz * w.v;
          },
          &cache_);
    else
      sweep_driven_mode(
          h_, velocity_, m_, w0, z0, beta_fraction_, initial_velocity_, same_,
          [&](std::size_t i, const D& f, const D& a, const D& b) {
            if (keep_ && !keep_[i]) return;
            const Real dw = k.f * f.d[0] + k.r * a.d[0] + k.v * b.d[0];
            const Real dz = k.f * f.d[1] + k.r * a.d[1] + k.v * b.d[1];
            add(i, dw, dz, f.v, a.v, b.v);
          },
          &cache_);
    for (int j = 0; j < 5; ++j) {
      g(j, Dw) = sums[j];
      g(j, Dz) = sums[7 + j];
    }
    g(W, Dw) = sums[13];
    g(W, Dz) = sums[14];
    g(Dw, Dw) = sums[5];
    g(Dw, Dz) = sums[6];
    g(Dz, Dz) = sums[12];
  }

  /// responses() and the projection at `lanes` frequencies in one sweep.
  void project_lanes(const Real* wn, Real zeta, Real* cost) const noexcept {
    std::array<Gram, lanes> gram;
    sweep_grid_lanes<lanes>(h_, velocity_, m_, keep_, y_, same_, initial_velocity_, declared_fraction_,
                            grid_series_limit, grid_series_tolerance, wn, zeta, gram.data());
    for (std::size_t l = 0; l < lanes; ++l) {
      LinVec c;
      cost[l] = solve_linear(gram[l], c);
    }
  }

  /// The model's coefficients of (f, φr, φv, 1, w) for the linear parameters c.
  struct Coefficients {
    Real f, r, v, offset, w;
  };
  Coefficients coefficients(const LinVec& c) const noexcept {
    Coefficients k{Real(1), Real(0), Real(0), Real(0), Real(0)};
    for (int i = 0; i < q_; ++i) switch (basis_[i]) {
        case F: k.f = c(i); break;
        case R: k.r = c(i); break;
        case V: k.v = c(i); break;
        case One: k.offset = c(i); break;
        default: k.w = c(i); break;
      }
    return k;
  }

  static Real at(const Gram& g, int i, int j) noexcept { return i <= j ? g(i, j) : g(j, i); }

  bool estimate_beta_ = false;
  int nonlinear_ = 2, q_ = 0;
  std::array<int, 5> basis_{};  ///< the linear parameters' columns of u
  /// β / (2ζωn) of the sweeps (0 with β estimated: f is then the acceleration's
  /// response alone) and of the declared model (the grid's, also with β estimated).
  Real beta_fraction_ = 0, declared_fraction_ = 0;
  Gram last_gram_ = Gram::Zero();
  mutable ExponentialCache<Real> cache_;
  LinVec last_c_;
};

}  // namespace detail
}  // namespace swayless
