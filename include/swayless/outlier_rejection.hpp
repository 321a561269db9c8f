#pragma once
/// @file outlier_rejection.hpp
/// Deprecated path, kept for one release: include "swayless/common/outlier_rejection.hpp" (or "swayless/core.hpp").
#include "swayless/common/outlier_rejection.hpp"  // IWYU pragma: export
