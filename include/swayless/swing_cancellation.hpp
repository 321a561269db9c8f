#pragma once
/// @file swing_cancellation.hpp
/// Deprecated path, kept for one release: include "swayless/design/swing_cancellation.hpp" (or "swayless/core.hpp").
#include "swayless/design/swing_cancellation.hpp"  // IWYU pragma: export
