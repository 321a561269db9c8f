#pragma once
/// @file integrals.hpp
/// Deprecated path, kept for one release: include "swayless/estimate/integrals.hpp" (or "swayless/core.hpp").
#include "swayless/estimate/integrals.hpp"  // IWYU pragma: export
