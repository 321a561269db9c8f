#pragma once
/// @file shaper.hpp
/// Deprecated path, kept for one release: include "swayless/shaper/real_time_shaper.hpp" (or "swayless/core.hpp",
/// which this forwards to: the old header also brought identify() and the designers).
#include "swayless/core.hpp"  // IWYU pragma: export
