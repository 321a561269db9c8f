#pragma once
/// @file ramped_profile.hpp
/// Deprecated path, kept for one release: include "swayless/design/ramped_profile.hpp" (or "swayless/core.hpp").
#include "swayless/design/ramped_profile.hpp"  // IWYU pragma: export
