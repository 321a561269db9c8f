#pragma once
/// @file core.hpp
/// Everything a controller needs and nothing it does not: the real-time core,
/// stage by stage (docs/architecture.md), without the simulation and offline
/// analysis of sim/. Header-only; Eigen and the standard library; compiles
/// without exceptions (common/errors.hpp).

// common: validation, names, constants, numerics
#include "swayless/common/constants.hpp"
#include "swayless/common/dual.hpp"
#include "swayless/common/enum_names.hpp"
#include "swayless/common/errors.hpp"
#include "swayless/common/levenberg_marquardt.hpp"
#include "swayless/common/outlier_rejection.hpp"
#include "swayless/common/statistics.hpp"
#include "swayless/common/validate.hpp"
#include "swayless/common/whiteness.hpp"
// model: the swing mode
#include "swayless/model/damping_mechanism.hpp"
#include "swayless/model/driven_mode.hpp"
#include "swayless/model/step_response.hpp"
// estimate: from samples to (ωn, ζ)
#include "swayless/estimate/algebraic_estimator.hpp"
#include "swayless/estimate/capacity.hpp"
#include "swayless/estimate/identify.hpp"
#include "swayless/estimate/identify_options.hpp"
#include "swayless/estimate/identify_result.hpp"
#include "swayless/estimate/integrals.hpp"
#include "swayless/estimate/mode_identifier.hpp"
#include "swayless/estimate/refined_estimator.hpp"
// design: from (ωn, ζ) to a move
#include "swayless/design/profile.hpp"
#include "swayless/design/ramped_profile.hpp"
#include "swayless/design/robust_shapers.hpp"
#include "swayless/design/stepper_schedule.hpp"
#include "swayless/design/swing_cancellation.hpp"
#include "swayless/design/tdf.hpp"
// shaper: the real-time algorithm
#include "swayless/shaper/config.hpp"
#include "swayless/shaper/lock_design.hpp"
#include "swayless/shaper/lock_info.hpp"
#include "swayless/shaper/real_time_shaper.hpp"
#include "swayless/shaper/status.hpp"
#include "swayless/version.hpp"
