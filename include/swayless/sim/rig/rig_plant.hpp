#pragma once
/// @file rig_plant.hpp
/// RigPlant: a PendulumRig (rig/pendulum_rig.hpp) behind the plant interface of
/// sim/plant.hpp, its trolley driven by velocity commands through an optional
/// acceleration-limited drive (PiecewiseLinearVelocity).
#include <cmath>
#include <limits>
#include <stdexcept>

#include "swayless/common/validate.hpp"
#include "swayless/sim/rig/parameters.hpp"
#include "swayless/sim/rig/pendulum_rig.hpp"
#include "swayless/sim/rig/trolley_motion.hpp"

namespace swayless {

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
