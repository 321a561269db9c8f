#pragma once
/// @file parameters.hpp
/// The geometry, masses and damping coefficients of a simulated crane rig
/// (RigParameters: a trolley, a hook on a cable, a payload on a sling; sim/rig.hpp),
/// the tolerances of its integrator (RigOptions), and their checks.
/// Units: mm, s, rad, kg (g = 9810 mm/s²).
///
/// ## Default rig
///
/// RigParameters{}: l1 = 425 mm, l2 = 120 mm, m1 = 0.5 kg, m2 = 1.5 kg, undamped:
/// ω1 = 4.3413 rad/s (a hook-and-payload rig with ωn ≈ 4.34 rad/s), ω2 = 20.012 rad/s
/// (4.6 ω1). The second mode swings hook and payload against each other.
#include "swayless/common/validate.hpp"
#include "swayless/model/damping_mechanism.hpp"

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

/// Where a rig's damping acts: the mechanisms of model/damping_mechanism.hpp
/// (absolute: air drag on the absolute velocities of the hook and the payload;
/// relative: friction on the swing, at the trolley's pivot and at the hook,
/// Galilean invariant). RigDamping is its old name.
using RigDamping [[deprecated("use DampingMechanism")]] = DampingMechanism;

/// The parameters' rules, reported: positive lengths (l2 ≥ 0: 0 is a single
/// pendulum), masses and gravity, damping coefficients ≥ 0.
template <typename Scalar>
validate::Status check(const RigParameters<Scalar>& p, const char* who = "RigParameters") {
  namespace check = validate::check;
  validate::Status s;
  if (!(s = check::positive(who, "cable_length l1", p.cable_length))) return s;
  if (!(s = check::nonnegative(who, "sling_length l2", p.sling_length))) return s;
  if (!(s = check::positive(who, "hook_mass m1", p.hook_mass))) return s;
  if (!p.single() && !(s = check::positive(who, "payload_mass m2", p.payload_mass))) return s;
  if (!(s = check::positive(who, "gravity", p.gravity))) return s;
  if (!(s = check::nonnegative(who, "pivot_friction", p.pivot_friction))) return s;
  if (!(s = check::nonnegative(who, "hook_friction", p.hook_friction))) return s;
  if (!(s = check::nonnegative(who, "hook_drag", p.hook_drag))) return s;
  if (!(s = check::nonnegative(who, "payload_drag", p.payload_drag))) return s;
  return s;
}

namespace detail {
/// check() that throws: std::invalid_argument naming the parameter.
template <typename Scalar>
void check_rig(const char* who, const RigParameters<Scalar>& p) {
  validate::require(check(p, who), who, "rig parameters");
}
}  // namespace detail

/// Tolerances of the Dormand–Prince integrator.
template <typename Scalar>
struct RigOptions {
  Scalar relative_tolerance = Scalar(1e-9);
  Scalar absolute_tolerance = Scalar(1e-10);  ///< on the angles (rad) and angular velocities (rad/s)
  Scalar max_step = Scalar(0.02);             ///< longest step, s
  Scalar initial_step = Scalar(1e-3);         ///< first trial step, s
};

/// The tolerances' rules, reported: all positive and finite.
template <typename Scalar>
validate::Status check(const RigOptions<Scalar>& o, const char* who = "RigOptions") {
  namespace check = validate::check;
  validate::Status s;
  if (!(s = check::positive(who, "relative_tolerance", o.relative_tolerance))) return s;
  if (!(s = check::positive(who, "absolute_tolerance", o.absolute_tolerance))) return s;
  if (!(s = check::positive(who, "max_step", o.max_step))) return s;
  if (!(s = check::positive(who, "initial_step", o.initial_step))) return s;
  return s;
}

}  // namespace swayless
