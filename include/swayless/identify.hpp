#pragma once
/// @file identify.hpp
/// Deprecated path, kept for one release: include "swayless/estimate/identify.hpp" (or "swayless/core.hpp").
#include "swayless/estimate/identify.hpp"  // IWYU pragma: export
