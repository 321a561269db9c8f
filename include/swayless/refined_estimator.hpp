#pragma once
/// @file refined_estimator.hpp
/// Deprecated path, kept for one release: include "swayless/estimate/refined_estimator.hpp" (or "swayless/core.hpp").
#include "swayless/estimate/refined_estimator.hpp"  // IWYU pragma: export
