#pragma once
/// @file shaper.hpp
/// Deprecated path, kept for one release: include "swayless/shaper/real_time_shaper.hpp" (or "swayless/core.hpp").
#include "swayless/shaper/real_time_shaper.hpp"  // IWYU pragma: export
