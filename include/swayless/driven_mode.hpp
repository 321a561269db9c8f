#pragma once
/// @file driven_mode.hpp
/// Deprecated path, kept for one release: include "swayless/model/driven_mode.hpp" (or "swayless/core.hpp").
#include "swayless/model/driven_mode.hpp"  // IWYU pragma: export
