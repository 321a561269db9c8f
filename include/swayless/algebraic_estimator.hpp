#pragma once
/// @file algebraic_estimator.hpp
/// Deprecated path, kept for one release: include "swayless/estimate/algebraic_estimator.hpp" (or "swayless/core.hpp").
#include "swayless/estimate/algebraic_estimator.hpp"  // IWYU pragma: export
