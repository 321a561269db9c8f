#pragma once
/// @file swayless.hpp
/// Everything in one include. A controller needs only the real-time core in
/// include/swayless/ (shaper.hpp pulls in the estimators, the filter and the
/// profiles; stepper_schedule.hpp converts a profile to steps); the headers in
/// include/swayless/sim/ are simulation and offline analysis (plants, maneuver
/// simulation, spectra, the Cramér–Rao bound). docs/architecture.md maps them.

#include "swayless/algebraic_estimator.hpp"
#include "swayless/driven_mode.hpp"
#include "swayless/identify.hpp"
#include "swayless/integrals.hpp"
#include "swayless/levenberg_marquardt.hpp"
#include "swayless/outlier_rejection.hpp"
#include "swayless/profile.hpp"
#include "swayless/ramped_profile.hpp"
#include "swayless/refined_estimator.hpp"
#include "swayless/shaper.hpp"
#include "swayless/sim/analysis.hpp"
#include "swayless/sim/cramer_rao.hpp"
#include "swayless/sim/maneuver.hpp"
#include "swayless/sim/plant.hpp"
#include "swayless/sim/rig.hpp"
#include "swayless/sim/spectrum.hpp"
#include "swayless/step_response.hpp"
#include "swayless/stepper_schedule.hpp"
#include "swayless/swing_cancellation.hpp"
#include "swayless/tdf.hpp"
#include "swayless/validate.hpp"
#include "swayless/version.hpp"
