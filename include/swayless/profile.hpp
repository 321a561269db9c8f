#pragma once
/// @file profile.hpp
/// Deprecated path, kept for one release: include "swayless/design/profile.hpp" (or "swayless/core.hpp").
#include "swayless/design/profile.hpp"  // IWYU pragma: export
