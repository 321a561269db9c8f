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
/// The pieces: rig/parameters.hpp (geometry, masses, damping; the integrator's
/// tolerances), rig/linearisation.hpp (modes, damping ratios, modal amplitudes),
/// rig/trolley_motion.hpp (the trolley's prescribed motion), rig/pendulum_rig.hpp
/// (the Lagrangian model and its integrator), rig/rig_plant.hpp (the rig as a
/// plant of plant.hpp, for simulate_maneuver()).

#include "swayless/sim/rig/linearisation.hpp"
#include "swayless/sim/rig/parameters.hpp"
#include "swayless/sim/rig/pendulum_rig.hpp"
#include "swayless/sim/rig/rig_plant.hpp"
#include "swayless/sim/rig/trolley_motion.hpp"
