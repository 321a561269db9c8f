#pragma once
/// @file pendulum_rig.hpp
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
#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>

#include "swayless/common/validate.hpp"
#include "swayless/sim/rig/linearisation.hpp"
#include "swayless/sim/rig/parameters.hpp"

namespace swayless {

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
    validate::require(check(o, "PendulumRig"), "PendulumRig", "options");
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

}  // namespace swayless
