#pragma once
/// @file validate.hpp
/// Deprecated path, kept for one release: include "swayless/common/validate.hpp" (or "swayless/core.hpp").
#include "swayless/common/validate.hpp"  // IWYU pragma: export
