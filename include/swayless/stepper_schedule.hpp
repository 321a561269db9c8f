#pragma once
/// @file stepper_schedule.hpp
/// Deprecated path, kept for one release: include "swayless/design/stepper_schedule.hpp" (or "swayless/core.hpp").
#include "swayless/design/stepper_schedule.hpp"  // IWYU pragma: export
