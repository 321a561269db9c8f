#pragma once
/// @file rig.hpp
/// An independent simulation of a crane rig: a trolley whose motion is prescribed,
/// a hook on a cable below it and a payload on a sling below the hook, a planar
/// double pendulum derived from its Lagrangian with every trigonometric term kept,
/// integrated by an adaptive Dormand–Prince RK5(4) scheme that steps exactly onto
/// the breakpoints of the trolley's motion. It shares no model and no integrator
/// with plant.hpp (whose pendulum is a single one, RK4 on fixed sub-steps) nor with
/// the swing model the estimators assume, so tests can hold those against it.
/// Units: mm, s, rad, kg (g = 9810 mm/s²).
///
/// ## Model
///
/// Trolley at x(t) (prescribed: position, velocity and acceleration of t); the
/// hook, mass m1, at the end of a massless rigid cable of length l1 from the
/// trolley, at angle θ1 from the downward vertical; the payload, mass m2, on a
/// massless rigid sling of length l2 below the hook, at absolute angle θ2. The
/// hook is at (x + l1 sin θ1, −l1 cos θ1), the payload at (x + l1 sin θ1 + l2 sin θ2,
/// −l1 cos θ1 − l2 cos θ2). With M = m1 + m2 and c12, s12 the cosine and sine of θ1 − θ2,
///
///   T = ½ M ẋ² + ½ M l1² θ1'² + ½ m2 l2² θ2'² + m2 l1 l2 c12 θ1' θ2' + M l1 cos θ1 ẋ θ1' + m2 l2 cos θ2 ẋ θ2',
///   V = M g l1 (1 − cos θ1) + m2 g l2 (1 − cos θ2),
///
/// and Lagrange's equations for θ1, θ2 (x is not a coordinate: it is prescribed) are
///
///   M l1² θ1'' + m2 l1 l2 c12 θ2'' + m2 l1 l2 s12 θ2'² + M g l1 sin θ1 = −M l1 cos θ1 ẍ + Q1,
///   m2 l1 l2 c12 θ1'' + m2 l2² θ2'' − m2 l1 l2 s12 θ1'² + m2 g l2 sin θ2 = −m2 l2 cos θ2 ẍ + Q2,
///
/// solved for (θ1'', θ2'') through the 2×2 mass matrix (determinant
/// m2 l1² l2² (m1 + m2 s12²) > 0). The generalised damping forces Q = −∂D/∂θ' come from
/// the Rayleigh function
///
///   D = ½ c1 θ1'² + ½ c2 (θ2' − θ1')² + ½ γ1 m1 |v_hook|² + ½ γ2 m2 |v_payload|²:
///
///  - relative damping, on the swing (rope, pivot and hook friction): a torque
///    c1 θ1' at the trolley's pivot and c2 (θ2' − θ1') at the hook; a trolley moving
///    at constant speed leaves a hanging payload hanging (Galilean invariance);
///  - absolute damping (air drag): a force −γ m v on each mass, v its absolute
///    velocity; at constant trolley speed v the rig settles at tan θ2 = −γ2 v / g,
///    tan θ1 = −(γ1 m1 + γ2 m2) v / (M g).
///
/// With the sling length l2 = 0 the rig is a single pendulum: the hook alone
/// (mass m1, length l1), m1 l1² θ1'' + m1 g l1 sin θ1 = −m1 l1 cos θ1 ẍ − c1 θ1'
/// − γ1 m1 l1 (ẋ cos θ1 + l1 θ1'); θ2 is then unused (held at 0) and the "payload"
/// is the hook.
///
/// A jump Δv of the trolley's velocity (an acceleration impulse) keeps the angles
/// and the generalised momenta p = ∂T/∂θ' (the impulse of the bounded forces is
/// zero), so A(θ) Δθ' = −(M l1 cos θ1, m2 l2 cos θ2)ᵀ Δv with A the mass matrix
/// (single pendulum: Δθ1' = −Δv cos θ1 / l1). At θ = 0 both masses keep their
/// absolute velocities: a massless rigid link transmits no impulse across itself.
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
///
/// ## Default rig
///
/// RigParameters{}: l1 = 425 mm, l2 = 120 mm, m1 = 0.5 kg, m2 = 1.5 kg, undamped:
/// ω1 = 4.3413 rad/s (a hook-and-payload rig with ωn ≈ 4.34 rad/s), ω2 = 20.012 rad/s
/// (4.6 ω1). The second mode swings hook and payload against each other.

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <cstddef>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "swayless/validate.hpp"

namespace swayless {

/// Geometry, masses and damping of a rig (see the file comment).
template <typename Scalar>
struct RigParameters {
  Scalar cable_length = Scalar(425);  ///< l1, trolley to hook, mm
  Scalar sling_length = Scalar(120);  ///< l2, hook to payload, mm; 0: a single pendulum (the hook alone)
  Scalar hook_mass = Scalar(0.5);     ///< m1, kg
  Scalar payload_mass = Scalar(1.5);  ///< m2, kg (unused when sling_length = 0)
  Scalar gravity = Scalar(9810);      ///< g, mm/s²
  Scalar pivot_friction = Scalar(0);  ///< c1: torque per rad/s of θ1' at the trolley's pivot, kg·mm²/s (relative)
  Scalar hook_friction = Scalar(0);   ///< c2: torque per rad/s of θ2' − θ1' at the hook, kg·mm²/s (relative)
  Scalar hook_drag = Scalar(0);       ///< γ1: air drag per unit mass on the hook's absolute velocity, 1/s
  Scalar payload_drag = Scalar(0);    ///< γ2: the same on the payload, 1/s

  bool single() const noexcept { return sling_length == Scalar(0); }

  /// A single pendulum of `length` (mass `mass`), undamped.
  static RigParameters single_pendulum(Scalar length, Scalar mass = Scalar(1), Scalar gravity = Scalar(9810)) {
    RigParameters p;
    p.cable_length = length;
    p.sling_length = Scalar(0);
    p.hook_mass = mass;
    p.payload_mass = Scalar(0);
    p.gravity = gravity;
    return p;
  }
};

/// Where the damping acts.
enum class RigDamping {
  relative,  ///< on the swing: friction at the trolley's pivot and at the hook (Galilean invariant)
  absolute,  ///< air drag on the absolute velocities of the hook and the payload
};

namespace detail {
/// @throws std::invalid_argument naming the parameter.
template <typename Scalar>
void check_rig(const char* who, const RigParameters<Scalar>& p) {
  validate::positive(who, "cable_length l1", p.cable_length);
  validate::nonnegative(who, "sling_length l2", p.sling_length);
  validate::positive(who, "hook_mass m1", p.hook_mass);
  if (!p.single()) validate::positive(who, "payload_mass m2", p.payload_mass);
  validate::positive(who, "gravity", p.gravity);
  validate::nonnegative(who, "pivot_friction", p.pivot_friction);
  validate::nonnegative(who, "hook_friction", p.hook_friction);
  validate::nonnegative(who, "hook_drag", p.hook_drag);
  validate::nonnegative(who, "payload_drag", p.payload_drag);
}
}  // namespace detail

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
  Scalar participation(int k) const noexcept {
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
/// @throws std::invalid_argument as scale_damping().
template <typename Scalar>
RigParameters<Scalar> with_first_mode_damping(RigParameters<Scalar> p, Scalar zeta, RigDamping mechanism) {
  const char* who = "with_first_mode_damping";
  detail::check_rig(who, p);
  validate::damping_ratio(who, "first-mode damping ratio zeta", zeta);
  p.pivot_friction = p.hook_friction = p.hook_drag = p.payload_drag = Scalar(0);
  const Scalar w1 = RigLinearisation<Scalar>(p).natural_frequency(0);
  const Scalar l1 = p.cable_length;
  if (mechanism == RigDamping::absolute) {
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

/// Trolley motion with a piecewise-linear velocity: knots (t_k, v_k) with
/// non-decreasing times, the velocity linear between them, v_0 before the first
/// and v_n after the last; two knots at one time are a velocity jump (a step of
/// the staircase; the acceleration is an impulse there). This is what an
/// acceleration-limited drive executes. Position is exact (piecewise quadratic).
/// At a breakpoint, position(), velocity() and acceleration() give the value of
/// the piece that starts there (right-continuous); velocity_before() and
/// acceleration_before() the left limits. A model of the Motion concept that
/// PendulumRig::advance_to() takes.
template <typename Scalar>
class PiecewiseLinearVelocity {
 public:
  /// At rest at x = 0.
  PiecewiseLinearVelocity() : times_{Scalar(0)}, velocities_{Scalar(0)}, positions_{Scalar(0)} {}

  /// Knots (times[k], velocities[k]); x(times[0]) = x0.
  /// @throws std::invalid_argument on empty or unequal vectors, non-finite values,
  ///         decreasing times or more than two knots at one time.
  PiecewiseLinearVelocity(std::vector<Scalar> times, std::vector<Scalar> velocities, Scalar x0 = Scalar(0))
      : times_(std::move(times)), velocities_(std::move(velocities)) {
    const char* who = "PiecewiseLinearVelocity";
    if (times_.empty() || times_.size() != velocities_.size())
      throw std::invalid_argument(std::string(who) + ": need as many velocities as knot times, at least one (got " +
                                  std::to_string(times_.size()) + " times, " + std::to_string(velocities_.size()) +
                                  " velocities)");
    validate::finite(who, "x0", x0);
    for (std::size_t k = 0; k < times_.size(); ++k) {
      validate::finite(who, "knot time " + std::to_string(k), times_[k]);
      validate::finite(who, "knot velocity " + std::to_string(k), velocities_[k]);
      if (k > 0 && times_[k] < times_[k - 1])
        validate::fail(who, "knot time " + std::to_string(k),
                       "not precede knot " + std::to_string(k - 1) + " at " +
                           detail::show_number(static_cast<double>(times_[k - 1])),
                       static_cast<double>(times_[k]));
      if (k > 1 && times_[k] == times_[k - 2])
        validate::fail(who, "knot time " + std::to_string(k), "be shared by at most two knots (one jump)",
                       static_cast<double>(times_[k]));
    }
    positions_.assign(times_.size(), x0);
    for (std::size_t k = 1; k < times_.size(); ++k)
      positions_[k] =
          positions_[k - 1] + (velocities_[k - 1] + velocities_[k]) / Scalar(2) * (times_[k] - times_[k - 1]);
  }

  /// The velocity staircase `levels[k]` from `times[k]` (0 before times[0]; x = x0
  /// until then), executed by a drive of acceleration limit `acceleration`
  /// (mm/s²; 0 or ∞: an ideal drive, velocity steps): each change ramps from the
  /// current velocity toward the new level at that rate, and a change that comes
  /// before the previous ramp has ended ramps from where the drive is.
  /// @throws std::invalid_argument on unequal or empty vectors, non-finite values,
  ///         times not strictly increasing or a negative acceleration.
  static PiecewiseLinearVelocity staircase(const std::vector<Scalar>& times, const std::vector<Scalar>& levels,
                                           Scalar acceleration = Scalar(0), Scalar x0 = Scalar(0)) {
    const char* who = "PiecewiseLinearVelocity::staircase";
    if (times.empty() || times.size() != levels.size())
      throw std::invalid_argument(std::string(who) + ": need as many levels as step times, at least one (got " +
                                  std::to_string(times.size()) + " times, " + std::to_string(levels.size()) +
                                  " levels)");
    for (std::size_t k = 0; k < times.size(); ++k) {
      validate::finite(who, "step time " + std::to_string(k), times[k]);
      if (k > 0 && !(times[k] > times[k - 1]))
        validate::fail(who, "step time " + std::to_string(k), "exceed the previous one", static_cast<double>(times[k]));
    }
    PiecewiseLinearVelocity m({times.front()}, {Scalar(0)}, x0);
    for (std::size_t k = 0; k < times.size(); ++k) m.command(times[k], levels[k], acceleration);
    return m;
  }

  /// From time t on, the drive goes from its velocity just before t toward `v`:
  /// at `acceleration` (mm/s²) or, with 0 or ∞, at once (a jump). Replaces every
  /// knot at or after t.
  /// @throws std::invalid_argument on non-finite t or v, or a negative acceleration.
  void command(Scalar t, Scalar v, Scalar acceleration = Scalar(0)) {
    using std::abs;
    using std::isfinite;
    const char* who = "PiecewiseLinearVelocity::command";
    validate::finite(who, "time", t);
    validate::finite(who, "velocity", v);
    if (!(acceleration >= Scalar(0))) validate::fail(who, "acceleration", "be >= 0", static_cast<double>(acceleration));
    const Scalar u = velocity_before(t), x = position(t);
    const std::size_t keep =
        static_cast<std::size_t>(std::lower_bound(times_.begin(), times_.end(), t) - times_.begin());
    times_.resize(keep);
    velocities_.resize(keep);
    positions_.resize(keep);
    push(t, u, x);
    if (v == u) return;
    if (acceleration > Scalar(0) && isfinite(acceleration)) {
      const Scalar d = abs(v - u) / acceleration;
      push(t + d, v, x + (u + v) / Scalar(2) * d);
    } else {
      push(t, v, x);
    }
  }

  /// Drops the knots no longer needed from time t on (keeps the one at or before
  /// t): bounds the memory of a long closed-loop run. Values before t are then
  /// extrapolated and no longer the original ones.
  void forget_before(Scalar t) noexcept {
    const auto it = std::upper_bound(times_.begin(), times_.end(), t);
    const std::ptrdiff_t j = (it - times_.begin()) - 1;
    if (j <= 0) return;
    times_.erase(times_.begin(), times_.begin() + j);
    velocities_.erase(velocities_.begin(), velocities_.begin() + j);
    positions_.erase(positions_.begin(), positions_.begin() + j);
  }

  Scalar position(Scalar t) const noexcept {
    const std::ptrdiff_t j = at_or_before(t);
    if (j < 0) return positions_.front() + velocities_.front() * (t - times_.front());
    const std::size_t k = static_cast<std::size_t>(j);
    const Scalar dt = t - times_[k];
    if (k + 1 == times_.size()) return positions_[k] + velocities_[k] * dt;
    return positions_[k] + velocities_[k] * dt + slope(k) * dt * dt / Scalar(2);
  }
  Scalar velocity(Scalar t) const noexcept { return velocity_on(at_or_before(t), t); }
  Scalar acceleration(Scalar t) const noexcept { return slope_on(at_or_before(t)); }
  /// Left limits at t (the value of the piece that ends at t).
  Scalar velocity_before(Scalar t) const noexcept { return velocity_on(before(t), t); }
  Scalar acceleration_before(Scalar t) const noexcept { return slope_on(before(t)); }
  /// The first knot time after t (strictly), or +∞.
  Scalar next_breakpoint(Scalar t) const noexcept {
    const auto it = std::upper_bound(times_.begin(), times_.end(), t);
    return it == times_.end() ? std::numeric_limits<Scalar>::infinity() : *it;
  }

  const std::vector<Scalar>& times() const noexcept { return times_; }
  const std::vector<Scalar>& velocities() const noexcept { return velocities_; }

 private:
  void push(Scalar t, Scalar v, Scalar x) {
    times_.push_back(t);
    velocities_.push_back(v);
    positions_.push_back(x);
  }
  /// index of the last knot with time ≤ t (−1: none)
  std::ptrdiff_t at_or_before(Scalar t) const noexcept {
    return (std::upper_bound(times_.begin(), times_.end(), t) - times_.begin()) - 1;
  }
  /// index of the last knot with time < t (−1: none)
  std::ptrdiff_t before(Scalar t) const noexcept {
    return (std::lower_bound(times_.begin(), times_.end(), t) - times_.begin()) - 1;
  }
  Scalar slope(std::size_t k) const noexcept {
    return (velocities_[k + 1] - velocities_[k]) / (times_[k + 1] - times_[k]);
  }
  // on the piece that starts at knot j (its end after t, or the last knot)
  Scalar velocity_on(std::ptrdiff_t j, Scalar t) const noexcept {
    if (j < 0) return velocities_.front();
    const std::size_t k = static_cast<std::size_t>(j);
    if (k + 1 == times_.size()) return velocities_[k];
    if (t == times_[k + 1]) return velocities_[k + 1];  // a left limit at the knot: its value, unrounded
    return velocities_[k] + slope(k) * (t - times_[k]);
  }
  Scalar slope_on(std::ptrdiff_t j) const noexcept {
    if (j < 0 || static_cast<std::size_t>(j) + 1 == times_.size()) return Scalar(0);
    return slope(static_cast<std::size_t>(j));
  }

  std::vector<Scalar> times_, velocities_, positions_;
};

/// Trolley motion given as functions of time, smooth between sorted
/// `breakpoints` (where the acceleration or the velocity may jump). The functions
/// must be right-continuous at a breakpoint; the left limits are taken one ulp
/// before it. A model of the Motion concept of PendulumRig::advance_to().
template <typename Scalar>
class FunctionMotion {
 public:
  using Function = std::function<Scalar(Scalar)>;
  /// @throws std::invalid_argument on an empty function or unsorted or non-finite breakpoints.
  FunctionMotion(Function position, Function velocity, Function acceleration, std::vector<Scalar> breakpoints = {})
      : x_(std::move(position)), v_(std::move(velocity)), a_(std::move(acceleration)), bp_(std::move(breakpoints)) {
    const char* who = "FunctionMotion";
    if (!x_ || !v_ || !a_)
      throw std::invalid_argument(std::string(who) + ": position, velocity and acceleration must all be given");
    for (std::size_t k = 0; k < bp_.size(); ++k) {
      validate::finite(who, "breakpoint " + std::to_string(k), bp_[k]);
      if (k > 0 && !(bp_[k] > bp_[k - 1]))
        validate::fail(who, "breakpoint " + std::to_string(k), "exceed the previous one", static_cast<double>(bp_[k]));
    }
  }
  Scalar position(Scalar t) const { return x_(t); }
  Scalar velocity(Scalar t) const { return v_(t); }
  Scalar acceleration(Scalar t) const { return a_(t); }
  Scalar velocity_before(Scalar t) const { return v_(prev(t)); }
  Scalar acceleration_before(Scalar t) const { return a_(prev(t)); }
  Scalar next_breakpoint(Scalar t) const noexcept {
    const auto it = std::upper_bound(bp_.begin(), bp_.end(), t);
    return it == bp_.end() ? std::numeric_limits<Scalar>::infinity() : *it;
  }

 private:
  static Scalar prev(Scalar t) noexcept { return std::nextafter(t, -std::numeric_limits<Scalar>::infinity()); }
  Function x_, v_, a_;
  std::vector<Scalar> bp_;
};

/// Tolerances of the Dormand–Prince integrator.
template <typename Scalar>
struct RigOptions {
  Scalar relative_tolerance = Scalar(1e-9);
  Scalar absolute_tolerance = Scalar(1e-10);  ///< on the angles (rad) and angular velocities (rad/s)
  Scalar max_step = Scalar(0.02);             ///< longest step, s
  Scalar initial_step = Scalar(1e-3);         ///< first trial step, s
};

/// The rig (see the file comment), integrated by Dormand–Prince RK5(4) with
/// error control (local extrapolation, FSAL), every step landing exactly on the
/// trolley motion's breakpoints, where a velocity jump is applied as an impulse.
/// The state is (θ1, θ2, θ1', θ2'), angles from the downward vertical.
template <typename Scalar>
class PendulumRig {
 public:
  using State = Eigen::Matrix<Scalar, 4, 1>;

  /// At rest, hanging, at t = 0, the trolley at rest at 0.
  /// @throws std::invalid_argument on invalid parameters (detail::check_rig,
  ///         RigLinearisation) or options.
  explicit PendulumRig(const RigParameters<Scalar>& p = RigParameters<Scalar>{},
                       const RigOptions<Scalar>& o = RigOptions<Scalar>{})
      : p_(checked(p)), o_(checked(o)), lin_(p_) {
    h_ = std::min(o_.initial_step, o_.max_step);
  }

  /// Sets the state now (and the trolley's velocity, from which the next motion's
  /// velocity at this time is a jump if it differs). θ2, θ2' are ignored (0) for
  /// a single pendulum.
  void set_state(const State& s, Scalar trolley_velocity = Scalar(0)) noexcept {
    y_ = s;
    if (p_.single()) y_(1) = y_(3) = Scalar(0);
    v_ = trolley_velocity;
  }
  void set_time(Scalar t) noexcept { t_ = t; }
  /// Sets the trolley's position now (it is read from the motion after every advance).
  void set_trolley_position(Scalar x) noexcept { x_ = x; }
  /// Swinging in mode k (0: first) alone with relative payload displacement
  /// r ≈ amplitude · cos(ω_d t' + phase), t' from now (the linearised mode,
  /// RigLinearisation::mode_state); the trolley's velocity is kept.
  void swing(Scalar amplitude, Scalar phase = Scalar(0), int mode = 0) noexcept {
    set_state(lin_.mode_state(mode, amplitude, phase), v_);
  }

  /// Integrates to t_end under the trolley `motion`, a type with position(t),
  /// velocity(t), acceleration(t) (right-continuous), velocity_before(t),
  /// acceleration_before(t) (left limits) and next_breakpoint(t) (first > t, or
  /// +∞): PiecewiseLinearVelocity, FunctionMotion. Steps land on every breakpoint;
  /// where the motion's velocity differs from the rig's trolley velocity (a jump)
  /// the impulse of the file comment is applied. t_end ≤ time() or non-finite
  /// does nothing.
  template <typename Motion>
  void advance_to(Scalar t_end, const Motion& motion) {
    using std::isfinite;
    if (!(t_end > t_) || !isfinite(t_end) || failed_) return;
    while (t_ < t_end) {
      const Scalar v = motion.velocity(t_);
      if (v != v_) {
        jump(v - v_);
        v_ = v;
      }
      const Scalar bp = motion.next_breakpoint(t_);
      const bool at_breakpoint = bp <= t_end;
      const Scalar tb = at_breakpoint ? bp : t_end;
      if (!segment(tb, at_breakpoint, motion)) {
        failed_ = true;
        return;
      }
      v_ = at_breakpoint ? motion.velocity_before(tb) : motion.velocity(tb);
    }
    x_ = motion.position(t_);
  }

  Scalar time() const noexcept { return t_; }
  const State& state() const noexcept { return y_; }
  Scalar theta1() const noexcept { return y_(0); }
  Scalar theta2() const noexcept { return y_(1); }
  Scalar omega1() const noexcept { return y_(2); }
  Scalar omega2() const noexcept { return y_(3); }
  Scalar trolley_position() const noexcept { return x_; }
  Scalar trolley_velocity() const noexcept { return v_; }

  /// Hook relative to the trolley, horizontal: l1 sin θ1.
  Scalar hook_relative_position() const noexcept {
    using std::sin;
    return p_.cable_length * sin(y_(0));
  }
  /// Payload relative to the trolley, horizontal: l1 sin θ1 + l2 sin θ2 (what a
  /// camera on the trolley sees of a marker on the payload). Single pendulum: the hook's.
  Scalar relative_position() const noexcept {
    using std::sin;
    return p_.cable_length * sin(y_(0)) + p_.sling_length * sin(y_(1));
  }
  /// Its time derivative.
  Scalar relative_velocity() const noexcept {
    using std::cos;
    return p_.cable_length * cos(y_(0)) * y_(2) + p_.sling_length * cos(y_(1)) * y_(3);
  }
  Scalar hook_position() const noexcept { return x_ + hook_relative_position(); }  ///< absolute
  Scalar payload_position() const noexcept { return x_ + relative_position(); }    ///< absolute
  Scalar payload_velocity() const noexcept { return v_ + relative_velocity(); }    ///< absolute, horizontal
  /// Payload below the trolley: l1 cos θ1 + l2 cos θ2.
  Scalar payload_depth() const noexcept {
    using std::cos;
    return p_.cable_length * cos(y_(0)) + p_.sling_length * cos(y_(1));
  }

  /// Mechanical energy T + V (absolute kinetic energy with the trolley's velocity,
  /// V = 0 hanging), kg·mm²/s².
  Scalar energy() const noexcept {
    using std::cos;
    using std::sin;
    const Scalar l1 = p_.cable_length, l2 = p_.sling_length, g = p_.gravity;
    const Scalar c1 = cos(y_(0)), s1 = sin(y_(0)), c2 = cos(y_(1)), s2 = sin(y_(1));
    const Scalar hx = v_ + l1 * c1 * y_(2), hy = l1 * s1 * y_(2);
    Scalar e = Scalar(0.5) * p_.hook_mass * (hx * hx + hy * hy) + p_.hook_mass * g * l1 * (Scalar(1) - c1);
    if (!p_.single()) {
      const Scalar px = hx + l2 * c2 * y_(3), py = hy + l2 * s2 * y_(3);
      e += Scalar(0.5) * p_.payload_mass * (px * px + py * py) +
           p_.payload_mass * g * (l1 * (Scalar(1) - c1) + l2 * (Scalar(1) - c2));
    }
    return e;
  }

  const RigParameters<Scalar>& parameters() const noexcept { return p_; }
  const RigLinearisation<Scalar>& linearisation() const noexcept { return lin_; }
  /// The swing amplitude of each mode now (RigLinearisation::modal_amplitudes), mm.
  std::array<Scalar, 2> modal_amplitudes() const noexcept { return lin_.modal_amplitudes(y_); }

  long accepted_steps() const noexcept { return accepted_; }
  long rejected_steps() const noexcept { return rejected_; }
  /// The integrator could not meet its tolerance (a non-finite state); the rig stopped.
  bool failed() const noexcept { return failed_; }

 private:
  static const RigParameters<Scalar>& checked(const RigParameters<Scalar>& p) {
    detail::check_rig("PendulumRig", p);
    return p;
  }
  static const RigOptions<Scalar>& checked(const RigOptions<Scalar>& o) {
    validate::positive("PendulumRig", "relative_tolerance", o.relative_tolerance);
    validate::positive("PendulumRig", "absolute_tolerance", o.absolute_tolerance);
    validate::positive("PendulumRig", "max_step", o.max_step);
    validate::positive("PendulumRig", "initial_step", o.initial_step);
    return o;
  }

  /// (θ1', θ2', θ1'', θ2'') for trolley acceleration a and velocity v.
  State derivative(const State& y, Scalar a, Scalar v) const noexcept {
    using std::cos;
    using std::sin;
    const Scalar l1 = p_.cable_length, g = p_.gravity, m1 = p_.hook_mass;
    const Scalar c1 = cos(y(0)), s1 = sin(y(0)), w1 = y(2);
    State d;
    if (p_.single()) {
      const Scalar q1 = -p_.pivot_friction * w1 - p_.hook_drag * m1 * l1 * (v * c1 + l1 * w1);
      d << w1, Scalar(0), (q1 - m1 * g * l1 * s1 - m1 * l1 * c1 * a) / (m1 * l1 * l1), Scalar(0);
      return d;
    }
    const Scalar l2 = p_.sling_length, m2 = p_.payload_mass, M = m1 + m2, w2 = y(3);
    const Scalar c2 = cos(y(1)), s2 = sin(y(1)), c12 = cos(y(0) - y(1)), s12 = sin(y(0) - y(1));
    const Scalar b1 = p_.hook_drag * m1, b2 = p_.payload_drag * m2;
    const Scalar hinge = p_.hook_friction * (w2 - w1);
    const Scalar q1 = -p_.pivot_friction * w1 + hinge - b1 * (v * l1 * c1 + l1 * l1 * w1) -
                      b2 * (v * l1 * c1 + l1 * l1 * w1 + l1 * l2 * c12 * w2);
    const Scalar q2 = -hinge - b2 * (v * l2 * c2 + l1 * l2 * c12 * w1 + l2 * l2 * w2);
    const Scalar f1 = q1 - m2 * l1 * l2 * s12 * w2 * w2 - M * g * l1 * s1 - M * l1 * c1 * a;
    const Scalar f2 = q2 + m2 * l1 * l2 * s12 * w1 * w1 - m2 * g * l2 * s2 - m2 * l2 * c2 * a;
    const Scalar a11 = M * l1 * l1, a12 = m2 * l1 * l2 * c12, a22 = m2 * l2 * l2;
    const Scalar det = a11 * a22 - a12 * a12;
    d << w1, w2, (a22 * f1 - a12 * f2) / det, (a11 * f2 - a12 * f1) / det;
    return d;
  }

  /// A trolley velocity jump dv: the generalised momenta are kept.
  void jump(Scalar dv) noexcept {
    using std::cos;
    const Scalar l1 = p_.cable_length, c1 = cos(y_(0));
    if (p_.single()) {
      y_(2) -= dv * c1 / l1;
      return;
    }
    const Scalar l2 = p_.sling_length, m2 = p_.payload_mass, M = p_.hook_mass + m2;
    const Scalar c12 = cos(y_(0) - y_(1)), c2 = cos(y_(1));
    const Scalar a11 = M * l1 * l1, a12 = m2 * l1 * l2 * c12, a22 = m2 * l2 * l2;
    const Scalar r1 = -M * l1 * c1 * dv, r2 = -m2 * l2 * c2 * dv, det = a11 * a22 - a12 * a12;
    y_(2) += (a22 * r1 - a12 * r2) / det;
    y_(3) += (a11 * r2 - a12 * r1) / det;
  }

  /// Integrates from t_ to tb (a breakpoint of the motion when at_breakpoint: the
  /// inputs at tb are then its left limits). False if the step size collapsed.
  template <typename Motion>
  bool segment(Scalar tb, bool at_breakpoint, const Motion& motion) {
    using std::abs;
    using std::max;
    using std::min;
    using std::pow;
    using std::sqrt;
    // Dormand–Prince 5(4) tableau
    static constexpr Scalar c2 = Scalar(1) / 5, c3 = Scalar(3) / 10, c4 = Scalar(4) / 5, c5 = Scalar(8) / 9;
    static constexpr Scalar a21 = Scalar(1) / 5;
    static constexpr Scalar a31 = Scalar(3) / 40, a32 = Scalar(9) / 40;
    static constexpr Scalar a41 = Scalar(44) / 45, a42 = Scalar(-56) / 15, a43 = Scalar(32) / 9;
    static constexpr Scalar a51 = Scalar(19372) / 6561, a52 = Scalar(-25360) / 2187, a53 = Scalar(64448) / 6561,
                            a54 = Scalar(-212) / 729;
    static constexpr Scalar a61 = Scalar(9017) / 3168, a62 = Scalar(-355) / 33, a63 = Scalar(46732) / 5247,
                            a64 = Scalar(49) / 176, a65 = Scalar(-5103) / 18656;
    static constexpr Scalar b1 = Scalar(35) / 384, b3 = Scalar(500) / 1113, b4 = Scalar(125) / 192,
                            b5 = Scalar(-2187) / 6784, b6 = Scalar(11) / 84;
    static constexpr Scalar e1 = Scalar(71) / 57600, e3 = Scalar(-71) / 16695, e4 = Scalar(71) / 1920,
                            e5 = Scalar(-17253) / 339200, e6 = Scalar(22) / 525, e7 = Scalar(-1) / 40;
    auto f = [&](Scalar t, const State& y) {
      if (at_breakpoint && !(t < tb)) return derivative(y, motion.acceleration_before(tb), motion.velocity_before(tb));
      return derivative(y, motion.acceleration(t), motion.velocity(t));
    };
    State k1 = f(t_, y_);
    while (t_ < tb) {
      const Scalar min_step = Scalar(64) * std::numeric_limits<Scalar>::epsilon() * max(Scalar(1), abs(t_));
      if (!(h_ >= min_step)) return false;
      const bool last = !(t_ + h_ < tb);
      const Scalar h = last ? tb - t_ : h_;
      const Scalar t = t_;
      const State k2 = f(t + c2 * h, y_ + h * a21 * k1);
      const State k3 = f(t + c3 * h, y_ + h * (a31 * k1 + a32 * k2));
      const State k4 = f(t + c4 * h, y_ + h * (a41 * k1 + a42 * k2 + a43 * k3));
      const State k5 = f(t + c5 * h, y_ + h * (a51 * k1 + a52 * k2 + a53 * k3 + a54 * k4));
      const State k6 = f(last ? tb : t + h, y_ + h * (a61 * k1 + a62 * k2 + a63 * k3 + a64 * k4 + a65 * k5));
      const State y5 = y_ + h * (b1 * k1 + b3 * k3 + b4 * k4 + b5 * k5 + b6 * k6);
      const State k7 = f(last ? tb : t + h, y5);
      const State err = h * (e1 * k1 + e3 * k3 + e4 * k4 + e5 * k5 + e6 * k6 + e7 * k7);
      Scalar sum = 0;
      for (int i = 0; i < 4; ++i) {
        const Scalar sc = o_.absolute_tolerance + o_.relative_tolerance * max(abs(y_(i)), abs(y5(i)));
        sum += (err(i) / sc) * (err(i) / sc);
      }
      const Scalar e = sqrt(sum / Scalar(4));
      if (e <= Scalar(1)) {
        ++accepted_;
        y_ = y5;
        k1 = k7;  // first same as last
        t_ = last ? tb : t + h;
        const Scalar grow = e > Scalar(0) ? min(Scalar(5), Scalar(0.9) * pow(e, Scalar(-0.2))) : Scalar(5);
        const Scalar next = min(o_.max_step, h * grow);
        // a step shortened to land on tb says little about the size to try next:
        // keep the proposal unless the error asks for less
        h_ = last ? min(h_, max(next, h_ * grow)) : next;
      } else {
        ++rejected_;
        const Scalar shrink = e == e ? max(Scalar(0.2), Scalar(0.9) * pow(e, Scalar(-0.2))) : Scalar(0.2);
        h_ = h * shrink;
      }
    }
    return true;
  }

  RigParameters<Scalar> p_;
  RigOptions<Scalar> o_;
  RigLinearisation<Scalar> lin_;
  State y_ = State::Zero();
  Scalar t_ = 0, x_ = 0, v_ = 0, h_ = 0;
  long accepted_ = 0, rejected_ = 0;
  bool failed_ = false;
};

/// The rig behind the interface of plant.hpp's plants (advance(dt, v), time(),
/// payload_position(), trolley_position(), relative_position(), wn(), zeta()), so
/// that simulate_maneuver(), residual_amplitude() and observe_residual() run on
/// it: advance(dt, v) commands the trolley velocity v for dt. With
/// drive_acceleration > 0 the trolley ramps toward each new command at that rate
/// (an acceleration-limited drive; a command that comes mid-ramp ramps from where
/// the drive is), else it jumps. wn() and zeta() are the first mode's (ω1 and ζ1
/// of the linearisation).
template <typename Scalar>
class RigPlant {
 public:
  /// @throws std::invalid_argument as PendulumRig, or on a negative drive_acceleration.
  explicit RigPlant(const RigParameters<Scalar>& p = RigParameters<Scalar>{}, Scalar drive_acceleration = Scalar(0),
                    const RigOptions<Scalar>& o = RigOptions<Scalar>{})
      : rig_(p, o), accel_(drive_acceleration) {
    using std::isnan;
    if (isnan(drive_acceleration) || drive_acceleration < Scalar(0))
      validate::fail("RigPlant", "drive_acceleration", "be >= 0 (0: an ideal drive)",
                     static_cast<double>(drive_acceleration));
  }

  /// Commands the trolley velocity v for dt (dt ≤ 0 or non-finite does nothing;
  /// a non-finite v keeps the previous command).
  void advance(Scalar dt, Scalar v) noexcept {
    using std::isfinite;
    if (!(dt > Scalar(0)) || !isfinite(dt)) return;
    const Scalar t = rig_.time();
    if (isfinite(v) && v != command_) {
      motion_.command(t, v, accel_);
      command_ = v;
    }
    rig_.advance_to(t + dt, motion_);
    motion_.forget_before(rig_.time());
  }

  /// Starts swinging in mode k (0: first) with relative payload amplitude
  /// `amplitude` and `phase` (PendulumRig::swing).
  void swing(Scalar amplitude, Scalar phase = Scalar(0), int mode = 0) noexcept { rig_.swing(amplitude, phase, mode); }

  Scalar time() const noexcept { return rig_.time(); }
  Scalar payload_position() const noexcept { return rig_.payload_position(); }
  Scalar payload_velocity() const noexcept { return rig_.payload_velocity(); }
  Scalar trolley_position() const noexcept { return rig_.trolley_position(); }
  Scalar trolley_velocity() const noexcept { return rig_.trolley_velocity(); }
  Scalar relative_position() const noexcept { return rig_.relative_position(); }
  Scalar wn() const noexcept { return rig_.linearisation().natural_frequency(0); }
  Scalar zeta() const noexcept { return rig_.linearisation().damping_ratio(0); }
  Scalar drive_acceleration() const noexcept { return accel_; }
  /// The drive's acceleration limit for the commands from now on (0: an ideal drive);
  /// e.g. 0 when the commands are already a ramped drive's velocity (a stepper
  /// firmware that executes the ramps, crane_driver's full chain).
  /// @throws std::invalid_argument on a negative or NaN value.
  void set_drive_acceleration(Scalar a) {
    using std::isnan;
    if (isnan(a) || a < Scalar(0))
      validate::fail("RigPlant", "drive_acceleration", "be >= 0 (0: an ideal drive)", static_cast<double>(a));
    accel_ = a;
  }
  const PendulumRig<Scalar>& rig() const noexcept { return rig_; }
  const PiecewiseLinearVelocity<Scalar>& motion() const noexcept { return motion_; }

 private:
  PendulumRig<Scalar> rig_;
  PiecewiseLinearVelocity<Scalar> motion_;
  Scalar accel_;
  Scalar command_ = 0;
};

}  // namespace swayless
