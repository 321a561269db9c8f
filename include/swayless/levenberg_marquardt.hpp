#pragma once
/// @file levenberg_marquardt.hpp
/// Deprecated path, kept for one release: include "swayless/common/levenberg_marquardt.hpp" (or "swayless/core.hpp").
#include "swayless/common/levenberg_marquardt.hpp"  // IWYU pragma: export
