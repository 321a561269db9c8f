#pragma once
/// @file swayless.hpp
/// Umbrella header: real-time identification and reference shaping for
/// suspended payloads (see README.md and docs/).

#include "swayless/algebraic_estimator.hpp"
#include "swayless/analysis.hpp"
#include "swayless/integrals.hpp"
#include "swayless/maneuver.hpp"
#include "swayless/plant.hpp"
#include "swayless/profile.hpp"
#include "swayless/refined_estimator.hpp"
#include "swayless/shaper.hpp"
#include "swayless/step_response.hpp"
#include "swayless/tdf.hpp"
#include "swayless/version.hpp"
