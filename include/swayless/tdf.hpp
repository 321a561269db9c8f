#pragma once
/// @file tdf.hpp
/// Deprecated path, kept for one release: include "swayless/design/tdf.hpp" (or "swayless/core.hpp").
#include "swayless/design/tdf.hpp"  // IWYU pragma: export
