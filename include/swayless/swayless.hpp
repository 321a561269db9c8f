#pragma once
/// @file swayless.hpp
/// Everything in one include: the real-time core (core.hpp) and the simulation
/// and offline analysis of sim/ (plants, rigs, maneuver simulation, spectra, the
/// Cramér–Rao bound). A controller needs only core.hpp; docs/architecture.md
/// maps the headers.

#include "swayless/core.hpp"
#include "swayless/sim/analysis.hpp"
#include "swayless/sim/cramer_rao.hpp"
#include "swayless/sim/maneuver.hpp"
#include "swayless/sim/plant.hpp"
#include "swayless/sim/rig.hpp"
#include "swayless/sim/spectrum.hpp"
