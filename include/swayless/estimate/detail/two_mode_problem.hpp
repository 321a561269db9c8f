#pragma once
/// @file two_mode_problem.hpp
/// The least-squares problem of identify()'s two-mode fit over one window
/// (TwoModeProblem): a hook-and-payload rig's two modes under the same trolley
/// input, by variable projection (docs/identify.md, "A second mode").

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>

#include "swayless/common/dual.hpp"
#include "swayless/estimate/detail/exponential_sweep.hpp"
#include "swayless/estimate/detail/fit_common.hpp"
#include "swayless/estimate/identify_options.hpp"
#include "swayless/estimate/identify_result.hpp"

namespace swayless {
namespace detail {

/// The least-squares problem of the two-mode fit (docs/identify.md, "A second
/// mode") over one window, on caller-owned buffers (no allocation). Non-linear
/// θ = (ω1, [ζ1], ω2) with ζ2 = ζ1 ω1 / ω2 held (equal decay rates), or θ =
/// (ω1, [ζ1], ω2, ζ2) with SecondModeDecay::free (a fast transient, "A fast
/// transient"); linear c = ([Γ1] or [g Γ1, g Γ2] (always with a free decay),
/// [the free responses' coefficients of both modes], [o]).
/// A point costs two sweeps in dual numbers (the first mode's kept in `store`,
/// 9 values per sample, and reused while (ω1, ζ1) do not change) that accumulate
/// the Gram matrix of the 20 signals s = (u1, ∂u1, u2, ∂u2, 1, y), u = (f, φr, φv)
/// and ∂ their derivatives in (ω, ζ) of that mode; every product the fit needs
/// (the linear solve, JᵀJ, Jᵀr, the cost) is a quadratic form in it.
template <typename Scalar>
class TwoModeProblem : public FitWindow<Scalar> {
  using Base = FitWindow<Scalar>;
  using Base::fit_offset_, Base::fit_scale_, Base::fit_state_, Base::h_, Base::initial_velocity_, Base::keep_, Base::m_,
      Base::max_growth, Base::same_, Base::span_, Base::velocity_, Base::y_, Base::zeta_held_;

 public:
  using Real = IdentifyReal<Scalar>;
  using Base::covariance;
  using Base::damping_known;
  static constexpr int signals = 20, max_linear = 7, max_parameters = 11;
  /// At most this many values of ω1 in grid().
  static constexpr std::size_t max_grid_rows = detail::max_grid_rows;
  using D = Dual<Real, 2>;
  using Gram = Eigen::Matrix<Real, signals, signals>;
  using Signal = Eigen::Matrix<Real, signals, 1>;
  using Columns = Eigen::Matrix<Real, signals, Eigen::Dynamic, 0, signals, max_parameters>;
  using Mat = Eigen::Matrix<Real, Eigen::Dynamic, Eigen::Dynamic, 0, max_parameters, max_parameters>;
  using Vec = Eigen::Matrix<Real, Eigen::Dynamic, 1, 0, max_parameters, 1>;
  using NlMat = IdMat<Real>;
  using NlVec = IdVec<Real>;
  using LinMat = Eigen::Matrix<Real, Eigen::Dynamic, Eigen::Dynamic, 0, max_linear, max_linear>;
  using LinVec = Eigen::Matrix<Real, Eigen::Dynamic, 1, 0, max_linear, 1>;

  /// t, y, xi: the window's m samples; h, velocity (m − 1) filled here; keep
  /// (may be null); store: 9 m values. beta_fraction: β / (2ζωn) of both modes;
  /// w2_max: the largest ω2 of the domain.
  TwoModeProblem(const Scalar* t, const Scalar* y, const Scalar* xi, std::size_t m, Real* h, Real* velocity,
                 const unsigned char* keep, Real* store, const IdentifyOptions<Scalar>& o, Real beta_fraction,
                 Real w2_max) noexcept
      : Base(t, y, xi, m, h, velocity, keep, o), store_(store), fraction_(beta_fraction), w2_max_(w2_max) {
    free_decay_ = o.second_mode_decay == SecondModeDecay::free;
    chain_ = o.second_mode_share == SecondModeShare::chain && !free_decay_;
    gains_free_ = fit_scale_ || free_decay_;
    w2_at_ = zeta_held_ ? 1 : 2;
    nonlinear_ = w2_at_ + (free_decay_ ? 2 : 1);
    q_ = share_columns() + (fit_state_ ? 4 : 0) + (fit_offset_ ? 1 : 0);
  }

  int parameters() const noexcept { return nonlinear_ + q_; }
  int nonlinear() const noexcept { return nonlinear_; }
  Real zeta1(const NlVec& th) const noexcept { return zeta_held_ ? *zeta_held_ : th(1); }
  /// θ's index of ω2 (ζ2 follows it with a free decay).
  int w2_index() const noexcept { return w2_at_; }
  bool free_decay() const noexcept { return free_decay_; }
  Real wn2(const NlVec& th) const noexcept { return th(w2_at_); }
  Real zeta2(const NlVec& th) const noexcept { return free_decay_ ? th(w2_at_ + 1) : zeta1(th) * th(0) / wn2(th); }
  /// SecondModeShare::chain: Γ1 = ω2² / (ω2² − ω1²) and its derivatives in ω1, ω2.
  static Real chain_share(Real w1, Real w2) noexcept { return w2 * w2 / (w2 * w2 - w1 * w1); }
  static Real chain_share_dw1(Real w1, Real w2) noexcept {
    const Real d = w2 * w2 - w1 * w1;
    return Real(2) * w1 * w2 * w2 / (d * d);
  }
  static Real chain_share_dw2(Real w1, Real w2) noexcept {
    const Real d = w2 * w2 - w1 * w1;
    return Real(-2) * w2 * w1 * w1 / (d * d);
  }

  /// ω1 > 0, −0.9 < ζ1 < 0.99, 1.2 ω1 < ω2 < w2_max, a growth below e^max_growth
  /// (and the same bounds on a free ζ2).
  bool in_domain(const NlVec& th) const noexcept {
    using std::isfinite;
    const Real z = zeta1(th), w1 = th(0), w2 = wn2(th), z2 = zeta2(th);
    return w1 > Real(0) && isfinite(w1) && isfinite(w2) && z > Real(-0.9) && z < Real(0.99) && w2 > Real(1.2) * w1 &&
           w2 < w2_max_ && -z * w1 * span_ < max_growth &&
           (!free_decay_ || (isfinite(z2) && z2 > Real(-0.9) && z2 < Real(0.99) && -z2 * w2 * span_ < max_growth));
  }

  /// The Gram matrix of the signals at θ (two sweeps; the first mode's reused
  /// from `store` if (ω1, ζ1) are those of the last call).
  void gram(const NlVec& th, Gram& g) noexcept {
    const Real w2 = wn2(th), z2 = zeta2(th);
    store_first_mode(th);
    g.setZero();
    Signal s;
    sweep_driven_mode(h_, velocity_, m_, D::variable(w2, 0), D::variable(z2, 1), fraction_, initial_velocity_, same_,
                      [&](std::size_t k, const D& f, const D& a, const D& b) {
                        if (keep_ && !keep_[k]) return;
                        for (int i = 0; i < 9; ++i) s(i) = store_[9 * k + static_cast<std::size_t>(i)];
                        s(F2) = f.v;
                        s(A2) = a.v;
                        s(B2) = b.v;
                        s(F2 + 3) = f.d[0];
                        s(F2 + 4) = f.d[1];
                        s(F2 + 5) = a.d[0];
                        s(F2 + 6) = a.d[1];
                        s(F2 + 7) = b.d[0];
                        s(F2 + 8) = b.d[1];
                        s(One) = 1;
                        s(Y) = Real(y_[k]);
                        g.template selfadjointView<Eigen::Upper>().rankUpdate(s);
                      });
    for (int i = 1; i < signals; ++i)
      for (int j = 0; j < i; ++j) g(i, j) = g(j, i);
  }

  /// The grid's costs (docs/identify.md): cost[r · stride + i] at (w1[r], ζ1 = z1,
  /// w2[i]) with the linear parameters at their optimum, from the signals' values
  /// alone (the linear solve needs no derivative); ∞ outside the domain. One real
  /// sweep per ω1 (its values into rows_store: 3 m per row) and per ω2; a point
  /// then costs the 9 products of the two modes' values per sample and an 8 × 8
  /// solve. For the grid only, ζ2 = z1 · w1_ref / ω2 in every row (the log barely
  /// carries ζ2, docs/identify.md; the fit from the starts holds ζ1 ω1 / ω2); with
  /// a free decay ζ2 = z2 at every point.
  void grid(const Real* w1, int rows, Real z1, Real w1_ref, const Real* w2, std::size_t columns, Real* rows_store,
            Real* cost, std::size_t stride, Real z2 = Real(0)) noexcept {
    using Small = Eigen::Matrix<Real, values, values>;
    if (zeta_held_) z1 = *zeta_held_;
    Small constant = Small::Zero();  // the blocks of 1 and y
    // mode 1's value i at sample k on row r: rows_store[per_sample k + 3 r + i], a
    // sample's rows side by side (the column sweeps below read them sample by sample)
    const std::size_t per_sample = 3 * static_cast<std::size_t>(rows);
    for (int r = 0; r < rows; ++r) {
      Real* u = rows_store + 3 * static_cast<std::size_t>(r);
      sweep_driven_mode(h_, velocity_, m_, w1[r], z1, fraction_, initial_velocity_, same_,
                        [&](std::size_t k, Real f, Real a, Real b) {
                          Real* at = u + per_sample * k;
                          at[0] = f;
                          at[1] = a;
                          at[2] = b;
                        });
    }
    for (std::size_t k = 0; k < m_; ++k) {
      if (keep_ && !keep_[k]) continue;
      const Real y = Real(y_[k]);
      constant(6, 6) += 1;
      constant(6, 7) += y;
      constant(7, 7) += y * y;
    }
    std::array<Small, max_grid_rows> row_blocks;  // the blocks of mode 1 with itself, 1 and y
    for (int r = 0; r < rows; ++r) {
      Small& g = row_blocks[static_cast<std::size_t>(r)];
      g.setZero();
      const Real* u = rows_store + 3 * static_cast<std::size_t>(r);
      for (std::size_t k = 0; k < m_; ++k) {
        if (keep_ && !keep_[k]) continue;
        const Real* at = u + per_sample * k;
        const Real v[5] = {at[0], at[1], at[2], Real(1), Real(y_[k])};
        for (int i = 0; i < 3; ++i)
          for (int j = i; j < 5; ++j) g(i, j < 3 ? j : j + 3) += v[i] * v[j];
      }
    }
    Columns l;
    Eigen::Matrix<Real, values, Eigen::Dynamic, 0, values, max_linear> l8(values, q_);
    Eigen::Matrix<Real, values, 1> t8;
    NlVec th(nonlinear_);
    if (!zeta_held_) th(1) = z1;
    if (free_decay_) th(w2_at_ + 1) = z2;
    const auto restrict_to_values = [&]() {  // the columns and target at th, in the values' signals
      linear_columns(th, l);
      const Signal target = unit(Y) - fixed(th);
      for (int i = 0; i < values; ++i) {
        l8.row(i) = l.row(value_index[i]);
        t8(i) = target(value_index[i]);
      }
    };
    th(0) = w1_ref;
    th(w2_at_) = Real(2) * w1_ref;
    restrict_to_values();  // free shares: the same at every point
    for (std::size_t c = 0; c < columns; ++c) {
      Small column = constant;  // the blocks of mode 2 with itself, 1 and y
      // cross[3 q + j], q = 3 r + i: Σ mode 1's value i (row r) × mode 2's value j,
      // one contiguous run of the row values per sample
      std::array<Real, 9 * max_grid_rows> cross{};
      sweep_driven_mode(h_, velocity_, m_, w2[c], free_decay_ ? z2 : z1 * w1_ref / w2[c], fraction_, initial_velocity_,
                        same_, [&](std::size_t k, Real f, Real a, Real b) {
                          if (keep_ && !keep_[k]) return;
                          const Real v[5] = {f, a, b, Real(1), Real(y_[k])};
                          for (int i = 0; i < 3; ++i)
                            for (int j = i; j < 5; ++j) column(3 + i, 3 + j) += v[i] * v[j];
                          const Real* u = rows_store + per_sample * k;
                          Real* x = cross.data();
                          for (std::size_t q = 0; q < per_sample; ++q, x += 3) {
                            x[0] += u[q] * f;
                            x[1] += u[q] * a;
                            x[2] += u[q] * b;
                          }
                        });
      th(w2_at_) = w2[c];
      for (int r = 0; r < rows; ++r) {
        th(0) = w1[r];
        Real& out = cost[static_cast<std::size_t>(r) * stride + c];
        if (!in_domain(th)) {
          out = std::numeric_limits<Real>::infinity();
          continue;
        }
        Small g = column + row_blocks[static_cast<std::size_t>(r)];
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j) g(i, 3 + j) = cross[static_cast<std::size_t>(9 * r + 3 * i + j)];
        if (chain_) restrict_to_values();  // Γ1 of this (ω1, ω2)
        out = solve_in(Small(g.template selfadjointView<Eigen::Upper>()), l8, t8);
      }
    }
  }

  /// The first mode's sweep (values and derivatives) into `store`, unless
  /// (ω1, ζ1) are those already stored.
  void store_first_mode(const NlVec& th) noexcept {
    const Real w1 = th(0), z1 = zeta1(th);
    if (!(stored_w1_ == w1 && stored_z1_ == z1)) {
      sweep_driven_mode(h_, velocity_, m_, D::variable(w1, 0), D::variable(z1, 1), fraction_, initial_velocity_, same_,
                        [&](std::size_t k, const D& f, const D& a, const D& b) {
                          Real* s = store_ + 9 * k;
                          s[0] = f.v;
                          s[1] = a.v;
                          s[2] = b.v;
                          s[3] = f.d[0];
                          s[4] = f.d[1];
                          s[5] = a.d[0];
                          s[6] = a.d[1];
                          s[7] = b.d[0];
                          s[8] = b.d[1];
                        });
      stored_w1_ = w1;
      stored_z1_ = z1;
    }
  }

  /// The linear parameters at their optimum at θ for its Gram matrix g; returns the cost.
  Real solve_linear(const NlVec& th, const Gram& g, LinVec& c) const noexcept {
    Columns l;
    linear_columns(th, l);
    return solve_in(g, l, Signal(unit(Y) - fixed(th)), &c);
  }

  /// Σ r² at the linear optimum for the Gram matrix g of some signals, the linear
  /// parameters' columns l and the fixed part's target in those signals; c if asked.
  template <typename G, typename L, typename T>
  Real solve_in(const G& g, const L& l, const T& target, LinVec* c_out = nullptr) const noexcept {
    using std::isfinite;
    using std::sqrt;
    const Real tt = target.dot(g * target);
    if (q_ == 0) {  // nothing linear (the chain's shares, scale, state and offset known)
      if (c_out) c_out->resize(0);
      return isfinite(tt) ? std::max(tt, Real(0)) : std::numeric_limits<Real>::infinity();
    }
    LinMat a = l.transpose() * g * l;
    LinVec rhs = l.transpose() * (g * target), scale(q_);
    for (int i = 0; i < q_; ++i) scale(i) = a(i, i) > Real(0) ? Real(1) / sqrt(a(i, i)) : Real(0);
    a = scale.asDiagonal() * a * scale.asDiagonal();
    rhs = scale.cwiseProduct(rhs);
    const Eigen::LDLT<LinMat> ldlt(a);
    const LinVec u = ldlt.solve(rhs);
    const LinVec c = scale.cwiseProduct(u);
    if (c_out) *c_out = c;
    const Real cost = tt - rhs.dot(u);
    return isfinite(cost) && c.allFinite() ? std::max(cost, Real(0)) : std::numeric_limits<Real>::infinity();
  }

  /// JᵀJ (p × p, θ then c) and Jᵀr at θ, c from the Gram matrix; returns Σ r².
  Real full(const Gram& g, const NlVec& th, const LinVec& c, Mat& normal, Vec& gradient) const noexcept {
    using std::isfinite;
    Columns j(signals, parameters()), l;
    derivative_columns(th, c, j);
    linear_columns(th, l);
    j.rightCols(q_) = l;
    const Signal r = unit(Y) - model(th, c);
    normal = j.transpose() * g * j;
    gradient = j.transpose() * (g * r);
    const Real cost = r.dot(g * r);
    return isfinite(cost) && normal.allFinite() && gradient.allFinite() ? std::max(cost, Real(0))
                                                                        : std::numeric_limits<Real>::infinity();
  }

  /// One Levenberg–Marquardt pass on θ (variable projection, Kaufman's step:
  /// the Schur complement of the full normal matrix). Keeps c and the Gram matrix.
  Real pass(const NlVec& th, NlMat& normal, NlVec& gradient) noexcept {
    gram(th, last_gram_);
    const Real cost = solve_linear(th, last_gram_, last_c_);
    if (!(cost < std::numeric_limits<Real>::infinity())) return cost;
    Mat n_full;
    Vec g_full;
    full(last_gram_, th, last_c_, n_full, g_full);
    const int n = nonlinear_;
    normal = n_full.topLeftCorner(n, n);
    gradient = g_full.head(n);
    if (q_ > 0) Base::template reduce_to_nonlinear<LinMat, LinVec>(n_full, n, q_, normal);
    return normal.allFinite() && gradient.allFinite() ? cost : std::numeric_limits<Real>::infinity();
  }
  const Gram& last_gram() const noexcept { return last_gram_; }
  const LinVec& last_linear() const noexcept { return last_c_; }

  /// Σ r² over the kept samples from the residuals themselves (the Gram
  /// matrix's cost cancels digits when the fit is close); the kept samples'
  /// residuals stored in `out` if given.
  Real residual_cost(const NlVec& th, const LinVec& c, Real* out = nullptr) noexcept {
    store_first_mode(th);
    const Signal k = model(th, c);
    Real cost = 0;
    sweep_driven_mode(h_, velocity_, m_, wn2(th), zeta2(th), fraction_, initial_velocity_, same_,
                      [&](std::size_t i, Real f, Real a, Real b) {
                        if (keep_ && !keep_[i]) return;
                        const Real* s = store_ + 9 * i;
                        const Real r = Real(y_[i]) - (k(F1) * s[0] + k(A1) * s[1] + k(B1) * s[2] + k(F2) * f +
                                                      k(A2) * a + k(B2) * b + k(One));
                        if (out) out[i] = r;
                        cost += r * r;
                      });
    using std::isfinite;
    return isfinite(cost) ? cost : std::numeric_limits<Real>::infinity();
  }

  /// The linear parameters for given values (for the Cramér–Rao bound): the
  /// gain g, Γ1, each mode's free response (r(t_0), r'(t_0⁺) of its unit-gain
  /// response), the offset.
  LinVec linear_for(Real scale, Real first_mode_share, Real r1, Real v1, Real r2, Real v2, Real offset) const noexcept {
    LinVec c(q_);
    int i = 0;
    const Real k1 = scale * first_mode_share, k2 = scale * (Real(1) - first_mode_share);
    if (chain_) {
      if (fit_scale_) c(i++) = scale;
    } else if (gains_free_) {
      c(i++) = k1;
      c(i++) = k2;
    } else {
      c(i++) = first_mode_share;
    }
    if (fit_state_) {
      c(i++) = k1 * r1;
      c(i++) = k1 * v1;
      c(i++) = k2 * r2;
      c(i++) = k2 * v2;
    }
    if (fit_offset_) c(i++) = offset;
    return c;
  }

  /// Fills the result from θ, c and the full normal matrix there; `kept` samples.
  void fill(IdentifyResult<Scalar>& r, const NlVec& th, const LinVec& c, const Mat& normal, Real cost,
            std::size_t kept) const noexcept {
    using std::sqrt;
    const int p = parameters(), n = nonlinear_;
    r.samples = kept;
    r.parameters = p;
    r.second_mode = true;
    const Real w1 = th(0), z1 = zeta1(th);
    r.wn = Scalar(w1);
    r.zeta = Scalar(z1);
    r.second_wn = Scalar(wn2(th));
    r.second_zeta = Scalar(zeta2(th));
    r.second_decay_free = free_decay_;
    const Real noise = sqrt(std::max(cost, Real(0)) / (Real(kept) - Real(p)));
    r.noise_std = Scalar(noise);
    Mat cov;
    if (!covariance(normal, noise * noise, cov)) {
      r.status = IdentifyStatus::no_excitation;
      return;
    }
    const Real wn_std = sqrt(cov(0, 0));
    r.wn_std = Scalar(wn_std);
    r.second_wn_std = Scalar(sqrt(cov(w2_at_, w2_at_)));
    r.second_zeta_std = Scalar(free_decay_ ? sqrt(cov(w2_at_ + 1, w2_at_ + 1)) : Real(0));
    r.zeta_std = Scalar(zeta_held_ ? Real(0) : sqrt(cov(1, 1)));
    r.wn_zeta_correlation = Scalar(zeta_held_ ? Real(0) : cov(0, 1) / (wn_std * sqrt(cov(1, 1))));
    const Signal k = model(th, c);
    int i = n;
    r.share_from_frequencies = chain_;
    if (chain_) {
      // Γ1(ω1, ω2): its std by the delta method through ω̂1, ω̂2
      const Real w2 = wn2(th);
      Vec b = Vec::Zero(p);
      b(0) = chain_share_dw1(w1, w2);
      b(w2_at_) = chain_share_dw2(w1, w2);
      r.first_mode_share = Scalar(chain_share(w1, w2));
      r.first_mode_share_std = Scalar(sqrt(std::max(Real(b.dot(cov * b)), Real(0))));
      if (fit_scale_) {
        r.scale = Scalar(c(0));
        r.scale_std = Scalar(sqrt(cov(i, i)));
        i += 1;
      }
    } else if (gains_free_) {
      // g = c0 + c1, Γ1 = c0 / g (delta method)
      const Real g = c(0) + c(1);
      Vec a = Vec::Zero(p), b = Vec::Zero(p);
      a(i) = a(i + 1) = 1;
      b(i) = Real(1) / g - c(0) / (g * g);
      b(i + 1) = -c(0) / (g * g);
      r.scale = Scalar(g);
      r.scale_std = Scalar(sqrt(std::max(Real(a.dot(cov * a)), Real(0))));
      r.first_mode_share = Scalar(c(0) / g);
      r.first_mode_share_std = Scalar(sqrt(std::max(Real(b.dot(cov * b)), Real(0))));
      i += 2;
    } else {
      r.first_mode_share = Scalar(c(0));
      r.first_mode_share_std = Scalar(sqrt(cov(i, i)));
      i += 1;
    }
    if (fit_state_) {
      r.initial_position = Scalar(k(A1) / k(F1));
      r.initial_velocity = Scalar(k(B1) / k(F1));
      i += 4;
    }
    if (fit_offset_) {
      r.offset = Scalar(c(c.size() - 1));
      r.offset_std = Scalar(sqrt(cov(i, i)));
    }
    r.unclamped_zeta = r.zeta;
    r.unclamped_wn_std = r.wn_std;
    r.input_damping_estimated = false;
    r.input_damping_fraction = Scalar(fraction_);
    r.input_damping_fraction_std = Scalar(0);
    r.input_damping = Scalar(Real(2) * fraction_ * z1 * w1);
    r.input_damping_std = Scalar(0);
    r.unclamped_input_damping = r.input_damping;
    using std::isfinite;
    if (!(w1 > Real(0)) || !isfinite(wn_std))
      r.status = IdentifyStatus::not_converged;
    else if (!(z1 < Real(1)))
      r.status = IdentifyStatus::damping_out_of_range;
    else
      r.status = IdentifyStatus::ok;
  }

 private:
  /// Indices of the signals: mode 1's (f, φr, φv) then their (∂ω, ∂ζ) pairs, the same for mode 2, 1, y.
  enum : int { F1 = 0, A1 = 1, B1 = 2, F2 = 9, A2 = 10, B2 = 11, One = 18, Y = 19 };
  /// The grid's signals: the values (no derivative), in this order.
  static constexpr int values = 8;
  static constexpr int value_index[values] = {F1, A1, B1, F2, A2, B2, One, Y};

  static Signal unit(int i) noexcept {
    Signal e = Signal::Zero();
    e(i) = 1;
    return e;
  }
  /// The columns of the shares: chain 1 (the gain) or 0; free 2 (g Γ1, g Γ2: a
  /// free decay's always) or 1 (Γ1).
  int share_columns() const noexcept { return chain_ ? (fit_scale_ ? 1 : 0) : (gains_free_ ? 2 : 1); }
  /// The part of the model without a linear parameter at θ: free, Γ2 = 1 − Γ1
  /// of f2 (as f2 − Γ1 f2); chain, Γ1 f1 + Γ2 f2 with the gain known.
  Signal fixed(const NlVec& th) const noexcept {
    if (gains_free_) return Signal::Zero();
    if (!chain_) return unit(F2);
    const Real share = chain_share(th(0), wn2(th));
    return share * unit(F1) + (Real(1) - share) * unit(F2);
  }
  void linear_columns(const NlVec& th, Columns& l) const noexcept {
    l.setZero(signals, q_);
    int i = 0;
    if (chain_) {
      if (fit_scale_) {
        const Real share = chain_share(th(0), wn2(th));
        l(F1, i) = share;
        l(F2, i++) = Real(1) - share;
      }
    } else if (gains_free_) {
      l(F1, i++) = 1;
      l(F2, i++) = 1;
    } else {
      l(F1, i) = 1;
      l(F2, i++) = -1;
    }
    if (fit_state_) {
      l(A1, i++) = 1;
      l(B1, i++) = 1;
      l(A2, i++) = 1;
      l(B2, i++) = 1;
    }
    if (fit_offset_) l(One, i++) = 1;
  }
  /// The model at θ as weights of the signals (its coefficients of f1, φr1, …, 1).
  Signal model(const NlVec& th, const LinVec& c) const noexcept {
    Columns l;
    linear_columns(th, l);
    return q_ > 0 ? Signal(fixed(th) + l * c) : fixed(th);
  }
  /// ∂model/∂θ as weights of the signals, into the first nonlinear_ columns of j:
  /// mode 2 through ζ2 = ζ1 ω1 / ω2 too (a free ζ2: its own column), and the
  /// chain's Γ1(ω1, ω2) of f1 − f2.
  void derivative_columns(const NlVec& th, const LinVec& c, Columns& j) const noexcept {
    const Signal k = model(th, c);
    const Real w1 = th(0), z1 = zeta1(th), w2 = wn2(th), z2 = zeta2(th);
    Signal d1w = Signal::Zero(), d1z = Signal::Zero(), d2w = Signal::Zero(), d2z = Signal::Zero();
    for (int u = 0; u < 3; ++u) {  // f, φr, φv: ∂ω at 3 + 2u, ∂ζ at 4 + 2u
      d1w(3 + 2 * u) = k(F1 + u);
      d1z(4 + 2 * u) = k(F1 + u);
      d2w(F2 + 3 + 2 * u) = k(F2 + u);
      d2z(F2 + 4 + 2 * u) = k(F2 + u);
    }
    int i = 0;
    if (free_decay_) {
      j.col(i++) = d1w;
      if (!zeta_held_) j.col(i++) = d1z;
      j.col(i) = d2w;
      j.col(i + 1) = d2z;
      return;
    }
    j.col(i++) = d1w + (z1 / w2) * d2z;
    if (!zeta_held_) j.col(i++) = d1z + (w1 / w2) * d2z;
    j.col(i) = d2w - (z2 / w2) * d2z;
    if (chain_) {
      const Real g = fit_scale_ ? c(0) : Real(1);
      const Signal split = g * (unit(F1) - unit(F2));
      j.col(0) += chain_share_dw1(w1, w2) * split;
      j.col(i) += chain_share_dw2(w1, w2) * split;
    }
  }

  Real* store_;
  Real fraction_, w2_max_;
  bool chain_ = true, free_decay_ = false, gains_free_ = false;
  int w2_at_ = 2, nonlinear_ = 3, q_ = 1;
  Real stored_w1_ = std::numeric_limits<Real>::quiet_NaN(), stored_z1_ = std::numeric_limits<Real>::quiet_NaN();
  Gram last_gram_ = Gram::Zero();
  LinVec last_c_;
};

}  // namespace detail
}  // namespace swayless
