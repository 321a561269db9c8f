#pragma once
/// @file linearisation.hpp
/// A rig (rig/parameters.hpp) linearised about its hanging equilibrium: the
/// natural frequencies and mode shapes, the damping ratios, the modal
/// decomposition of a state; and the damping coefficients that give the first
/// mode a chosen damping ratio.
///
/// ## Linearisation
///
/// About the hanging equilibrium: M0 θ'' + C θ' + K θ = −(M l1, m2 l2)ᵀ ẍ −
/// ((γ1 m1 + γ2 m2) l1, γ2 m2 l2)ᵀ ẋ with M0 = [M l1², m2 l1 l2; m2 l1 l2, m2 l2²],
/// K = diag(M g l1, m2 g l2), C = [c1 + c2 + (γ1 m1 + γ2 m2) l1², γ2 m2 l1 l2 − c2;
/// γ2 m2 l1 l2 − c2, c2 + γ2 m2 l2²]. The undamped frequencies are the roots of
/// m1 l1 l2 ω⁴ − M g (l1 + l2) ω² + M g² = 0 (RigLinearisation, closed form); the
/// damping ratios and the modal decomposition come from the eigenvectors of the
/// damped first-order system (Eigen). The payload displacement r = l1 θ1 + l2 θ2
/// of each mode is what the residual swing of a mode measures.
///
/// ## How exact the damping ratio is
///
/// with_first_mode_damping(p, ζ, mechanism) sets the damping coefficients so the
/// damped linearisation's first mode has damping ratio ζ: exactly (γ = 2ζω1, the
/// damping is then proportional to M0 and both modes decay at e^{−γt/2}) for air
/// drag, and to ~1e-12 (bisection on the coefficient scale) for friction on the
/// swing. The nonlinear rig's measured log decrement differs from it by the
/// nonlinearity, O(θ²): by < 1e-6 relative at 1 mm of swing, by 0.02–0.1 % at
/// 50 mm (θ ≈ 0.09 rad) (tests/test_rig.cpp measures both).
#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>

#include "swayless/common/validate.hpp"
#include "swayless/model/damping_mechanism.hpp"
#include "swayless/sim/rig/parameters.hpp"

namespace swayless {

/// The rig linearised about the hanging equilibrium with the trolley at rest:
/// natural frequencies and mode shapes (undamped, closed form), the damping
/// ratios of the damped linearisation, and the decomposition of a state into the
/// swing amplitudes of the modes. The state is (θ1, θ2, θ1', θ2').
template <typename Scalar>
class RigLinearisation {
 public:
  using State = Eigen::Matrix<Scalar, 4, 1>;
  using Vector2 = Eigen::Matrix<Scalar, 2, 1>;
  using Matrix2 = Eigen::Matrix<Scalar, 2, 2>;
  using Complex = std::complex<Scalar>;

  /// @throws std::invalid_argument on invalid parameters or a damping that
  ///         leaves a mode overdamped.
  explicit RigLinearisation(const RigParameters<Scalar>& p) : p_(p) {
    detail::check_rig("RigLinearisation", p);
    using std::sqrt;
    const Scalar g = p.gravity, l1 = p.cable_length;
    if (p.single()) {
      modes_ = 1;
      wn_[0] = sqrt(g / l1);
      shape_[0] = Vector2(Scalar(1) / l1, Scalar(0));
      const Scalar d = p.pivot_friction / (p.hook_mass * l1 * l1) + p.hook_drag;  // θ'' + d θ' + ω² θ = 0
      sigma_[0] = d / Scalar(2);
      if (!(sigma_[0] < wn_[0]))
        throw std::invalid_argument(
            "RigLinearisation: the damping must leave the single pendulum underdamped, got zeta = " +
            detail::show_number(static_cast<double>(sigma_[0] / wn_[0])));
      wd_[0] = sqrt(wn_[0] * wn_[0] - sigma_[0] * sigma_[0]);
      zeta_[0] = sigma_[0] / wn_[0];
      return;
    }
    modes_ = 2;
    const Scalar l2 = p.sling_length, m1 = p.hook_mass, m2 = p.payload_mass, M = m1 + m2;
    // m1 l1 l2 X² − M g (l1 + l2) X + M g² = 0, X = ω²; the smaller root in the
    // form that does not cancel.
    const Scalar S = M * (l1 + l2), D = sqrt(S * S - Scalar(4) * M * m1 * l1 * l2);
    const Scalar X1 = Scalar(2) * M * g / (S + D), X2 = g * (S + D) / (Scalar(2) * m1 * l1 * l2);
    const Scalar X[2] = {X1, X2};
    for (int k = 0; k < 2; ++k) {
      wn_[k] = sqrt(X[k]);
      // first row of (K − ω² M0) φ = 0: φ2 / φ1 = M (g − ω² l1) / (ω² m2 l2); then l1 φ1 + l2 φ2 = 1
      const Scalar ratio = M * (g - X[k] * l1) / (X[k] * m2 * l2);
      const Scalar phi1 = Scalar(1) / (l1 + l2 * ratio);
      shape_[k] = Vector2(phi1, ratio * phi1);
    }
    // damped first-order system s' = A s
    const Matrix2 Minv = mass_matrix().inverse();
    Eigen::Matrix<Scalar, 4, 4> A = Eigen::Matrix<Scalar, 4, 4>::Zero();
    A.template block<2, 2>(0, 2) = Matrix2::Identity();
    A.template block<2, 2>(2, 0) = -Minv * stiffness_matrix();
    A.template block<2, 2>(2, 2) = -Minv * damping_matrix();
    Eigen::EigenSolver<Eigen::Matrix<Scalar, 4, 4>> es(A);
    if (es.info() != Eigen::Success)
      throw std::invalid_argument("RigLinearisation: the eigen-decomposition of the linearised rig failed");
    const auto lambda = es.eigenvalues();
    int up[2] = {-1, -1}, n_up = 0;
    for (int j = 0; j < 4; ++j)
      if (lambda(j).imag() > Scalar(0) && n_up < 2) up[n_up++] = j;
    if (n_up != 2)
      throw std::invalid_argument("RigLinearisation: the damping (pivot_friction " +
                                  detail::show_number(static_cast<double>(p.pivot_friction)) + ", hook_friction " +
                                  detail::show_number(static_cast<double>(p.hook_friction)) + ", hook_drag " +
                                  detail::show_number(static_cast<double>(p.hook_drag)) + ", payload_drag " +
                                  detail::show_number(static_cast<double>(p.payload_drag)) +
                                  ") must leave both modes underdamped");
    if (lambda(up[0]).imag() > lambda(up[1]).imag()) std::swap(up[0], up[1]);
    V_ = es.eigenvectors();
    Vinv_ = V_.inverse();
    for (int k = 0; k < 2; ++k) {
      index_[k] = up[k];
      const Complex lk = lambda(up[k]);
      sigma_[k] = -lk.real();
      wd_[k] = lk.imag();
      zeta_[k] = -lk.real() / std::abs(lk);
      rho_[k] = l1 * V_(0, up[k]) + l2 * V_(1, up[k]);  // payload displacement of the eigenvector
    }
  }

  /// 1 for a single pendulum, else 2.
  int mode_count() const noexcept { return modes_; }
  /// Undamped natural frequency of mode k (0: first, 1: second; a single
  /// pendulum has no second mode: 0), rad/s.
  Scalar natural_frequency(int k) const noexcept { return valid(k) ? wn_[k] : Scalar(0); }
  /// Damping ratio of mode k of the damped linearisation (−Re λ / |λ|).
  Scalar damping_ratio(int k) const noexcept { return valid(k) ? zeta_[k] : Scalar(0); }
  /// Damped frequency Im λ of mode k, rad/s.
  Scalar damped_frequency(int k) const noexcept { return valid(k) ? wd_[k] : Scalar(0); }
  /// Decay rate −Re λ of mode k, 1/s.
  Scalar decay_rate(int k) const noexcept { return valid(k) ? sigma_[k] : Scalar(0); }
  /// Undamped mode shape (θ1, θ2) of mode k, scaled so that its payload
  /// displacement l1 θ1 + l2 θ2 is 1 mm.
  Vector2 mode_shape(int k) const noexcept { return valid(k) ? shape_[k] : Vector2::Zero(); }

  /// The share Γ_k of mode k in the payload's response to the trolley's
  /// acceleration (undamped modes): r = Σ Γ_k q_k with q_k'' + ω_k² q_k = −ẍ, so
  /// Γ_k = φ_kᵀ b / (φ_kᵀ M0 φ_k), φ_k the mode shape of mode_shape() and
  /// b = (M l1, m2 l2) the input. Γ1 + Γ2 = 1 (a velocity jump moves both masses
  /// with the trolley's old speed: r' jumps by −Δv); a single pendulum: {1, 0}.
  Scalar share(int k) const noexcept {
    if (!valid(k)) return Scalar(0);
    if (modes_ == 1) return Scalar(1);
    const Scalar m2 = p_.payload_mass, M = p_.hook_mass + m2;
    const Vector2 b(M * p_.cable_length, m2 * p_.sling_length);
    const Vector2& phi = shape_[k];
    return phi.dot(b) / phi.dot(mass_matrix() * phi);
  }

  /// M0, K and C of the file comment (2×2; a single pendulum's in the top-left entry).
  Matrix2 mass_matrix() const noexcept {
    const Scalar l1 = p_.cable_length, l2 = p_.sling_length, m2 = p_.single() ? Scalar(0) : p_.payload_mass;
    const Scalar M = p_.hook_mass + m2;
    Matrix2 m;
    m << M * l1 * l1, m2 * l1 * l2, m2 * l1 * l2, m2 * l2 * l2;
    return m;
  }
  Matrix2 stiffness_matrix() const noexcept {
    const Scalar m2 = p_.single() ? Scalar(0) : p_.payload_mass, g = p_.gravity;
    Matrix2 k;
    k << (p_.hook_mass + m2) * g * p_.cable_length, Scalar(0), Scalar(0), m2 * g * p_.sling_length;
    return k;
  }
  Matrix2 damping_matrix() const noexcept {
    const Scalar l1 = p_.cable_length, l2 = p_.sling_length;
    const Scalar m2 = p_.single() ? Scalar(0) : p_.payload_mass;
    const Scalar c1 = p_.pivot_friction, c2 = p_.single() ? Scalar(0) : p_.hook_friction;
    const Scalar b1 = p_.hook_drag * p_.hook_mass, b2 = p_.payload_drag * m2;
    Matrix2 c;
    c << c1 + c2 + (b1 + b2) * l1 * l1, b2 * l1 * l2 - c2, b2 * l1 * l2 - c2, c2 + b2 * l2 * l2;
    return c;
  }

  /// The swing amplitude each mode contributes to the payload's displacement
  /// relative to the trolley (mm): the state s = (θ1, θ2, θ1', θ2') written as a
  /// sum of the damped linearisation's modes, r_k(t) = A_k e^{−σ_k t} cos(ω_dk t + φ_k),
  /// and A_k returned (the envelope now). {A_1, A_2}; a single pendulum's A_2 = 0.
  /// Linear: exact for small swings about the hanging equilibrium with the trolley
  /// at rest (or moving at constant speed with relative damping).
  std::array<Scalar, 2> modal_amplitudes(const State& s) const noexcept {
    using std::sqrt;
    if (modes_ == 1) {
      const Scalar q = (s(2) + sigma_[0] * s(0)) / wd_[0];
      return {p_.cable_length * sqrt(s(0) * s(0) + q * q), Scalar(0)};
    }
    const Eigen::Matrix<Complex, 4, 1> c = Vinv_ * s.template cast<Complex>();
    std::array<Scalar, 2> a{};
    for (int k = 0; k < 2; ++k) a[k] = Scalar(2) * std::abs(c(index_[k]) * rho_[k]);
    return a;
  }

  /// The state that swings in mode k alone with payload displacement
  /// r(t) = amplitude · e^{−σt} cos(ω_d t + phase) (t from now): phase 0 starts at
  /// r = +amplitude. The inverse of modal_amplitudes().
  State mode_state(int k, Scalar amplitude, Scalar phase) const noexcept {
    using std::cos;
    using std::sin;
    State s = State::Zero();
    if (!valid(k)) return s;
    if (modes_ == 1) {
      const Scalar a = amplitude / p_.cable_length;
      s(0) = a * cos(phase);
      s(2) = a * (-sigma_[0] * cos(phase) - wd_[0] * sin(phase));
      return s;
    }
    const Complex w = amplitude * std::polar(Scalar(1), phase) / rho_[k];
    for (int i = 0; i < 4; ++i) s(i) = (w * V_(i, index_[k])).real();
    return s;
  }

 private:
  bool valid(int k) const noexcept { return k >= 0 && k < modes_; }

  RigParameters<Scalar> p_;
  int modes_ = 1;
  std::array<Scalar, 2> wn_{}, zeta_{}, wd_{}, sigma_{};
  std::array<Vector2, 2> shape_{Vector2::Zero(), Vector2::Zero()};
  Eigen::Matrix<Complex, 4, 4> V_ = Eigen::Matrix<Complex, 4, 4>::Zero(), Vinv_ = Eigen::Matrix<Complex, 4, 4>::Zero();
  std::array<int, 2> index_{};
  std::array<Complex, 2> rho_{};
};

/// `p` with all four damping coefficients scaled by one factor so that the
/// damped linearisation's first mode has damping ratio `zeta` (bisection on the
/// factor, to ~1e-12 relative). The coefficients of `p` give the shape (which
/// mechanisms, in which proportion); at least one must be positive unless zeta = 0.
/// @throws std::invalid_argument on zeta ∉ [0, 1), no damping to scale, or a ζ
///         that this shape cannot reach with both modes underdamped.
template <typename Scalar>
RigParameters<Scalar> scale_damping(RigParameters<Scalar> p, Scalar zeta) {
  const char* who = "scale_damping";
  detail::check_rig(who, p);
  validate::damping_ratio(who, "first-mode damping ratio zeta", zeta);
  const std::array<Scalar, 4> shape{p.pivot_friction, p.hook_friction, p.hook_drag, p.payload_drag};
  auto scaled = [&](Scalar s) {
    RigParameters<Scalar> q = p;
    q.pivot_friction = s * shape[0];
    q.hook_friction = s * shape[1];
    q.hook_drag = s * shape[2];
    q.payload_drag = s * shape[3];
    return q;
  };
  if (zeta == Scalar(0)) return scaled(Scalar(0));
  if (!(shape[0] > Scalar(0) || shape[1] > Scalar(0) || shape[2] > Scalar(0) || shape[3] > Scalar(0)))
    throw std::invalid_argument(std::string(who) +
                                ": the parameters have no damping to scale (all four coefficients are 0)");
  auto zeta1 = [&](Scalar s, bool& ok) {
    try {
      ok = true;
      return RigLinearisation<Scalar>(scaled(s)).damping_ratio(0);
    } catch (const std::invalid_argument&) {
      ok = false;
      return Scalar(0);
    }
  };
  // below(s): the scale s is feasible (both modes underdamped) and short of zeta.
  // ζ1 grows with the scale from 0; bisect on the boundary of below(), then check
  // that it is the crossing of zeta and not the edge of feasibility.
  bool ok = true;
  auto below = [&](Scalar s) {
    const Scalar z = zeta1(s, ok);
    return ok && z < zeta;
  };
  Scalar s0 = 1, z0 = zeta1(s0, ok);
  for (int i = 0; i < 200 && !(ok && z0 > Scalar(0)); ++i) z0 = zeta1(s0 /= Scalar(2), ok);  // huge coefficients
  Scalar lo = 0, hi = ok && z0 > Scalar(0) ? s0 * zeta / z0 : s0;  // ζ1 ∝ the scale to first order
  for (int i = 0; i < 200 && below(hi); ++i) {
    lo = hi;
    hi *= Scalar(2);
  }
  for (int i = 0; i < 200 && hi - lo > Scalar(4) * std::numeric_limits<Scalar>::epsilon() * hi; ++i) {
    const Scalar mid = (lo + hi) / Scalar(2);
    (below(mid) ? lo : hi) = mid;
  }
  const Scalar z = zeta1(lo, ok);
  using std::abs;
  if (!ok || !(abs(z - zeta) <= Scalar(1e-6) * zeta))
    validate::fail(who, "the first-mode damping ratio zeta",
                   "be reachable with both modes underdamped for this damping shape (pivot_friction " +
                       detail::show_number(static_cast<double>(shape[0])) + ", hook_friction " +
                       detail::show_number(static_cast<double>(shape[1])) + ", hook_drag " +
                       detail::show_number(static_cast<double>(shape[2])) + ", payload_drag " +
                       detail::show_number(static_cast<double>(shape[3])) + "; it reaches " +
                       detail::show_number(static_cast<double>(ok ? z : Scalar(0))) + ")",
                   static_cast<double>(zeta));
  return scaled(lo);
}

/// `p` (its geometry and masses) damped by one mechanism so that the damped
/// linearisation's first mode has damping ratio `zeta`:
///  - absolute: air drag γ1 = γ2 = 2 ζ ω1 on both masses (exact; the damping is
///    proportional to the mass matrix, so the second mode gets ζ ω1 / ω2);
///  - relative: friction at the pivot and at the hook, each proportional to the
///    inertia it swings (c1 = κ (m1 + m2) l1², c2 = κ m2 l2²), κ found by
///    scale_damping() (single pendulum: c1 = 2 ζ ω1 m1 l1², exact); on the default
///    rig ζ1 up to 0.29, beyond which the second mode is overdamped.
/// The other coefficients are set to 0.
/// @throws std::invalid_argument as scale_damping(), and for a mechanism other
///         than absolute or relative (a rig's damping acts somewhere: midpoint is
///         what an estimator assumes when it does not know where).
template <typename Scalar>
RigParameters<Scalar> with_first_mode_damping(RigParameters<Scalar> p, Scalar zeta, DampingMechanism mechanism) {
  const char* who = "with_first_mode_damping";
  detail::check_rig(who, p);
  validate::damping_ratio(who, "first-mode damping ratio zeta", zeta);
  if (mechanism != DampingMechanism::absolute && mechanism != DampingMechanism::relative)
    validate::fail(who, "mechanism", "be absolute or relative", static_cast<double>(static_cast<int>(mechanism)));
  p.pivot_friction = p.hook_friction = p.hook_drag = p.payload_drag = Scalar(0);
  const Scalar w1 = RigLinearisation<Scalar>(p).natural_frequency(0);
  const Scalar l1 = p.cable_length;
  if (mechanism == DampingMechanism::absolute) {
    p.hook_drag = Scalar(2) * zeta * w1;
    p.payload_drag = p.single() ? Scalar(0) : p.hook_drag;
    return p;
  }
  if (p.single()) {
    p.pivot_friction = Scalar(2) * zeta * w1 * p.hook_mass * l1 * l1;
    return p;
  }
  p.pivot_friction = (p.hook_mass + p.payload_mass) * l1 * l1;
  p.hook_friction = p.payload_mass * p.sling_length * p.sling_length;
  return scale_damping(p, zeta);
}

}  // namespace swayless
