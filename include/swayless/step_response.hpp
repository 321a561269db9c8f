#pragma once
/// @file step_response.hpp
/// Deprecated path, kept for one release: include "swayless/model/step_response.hpp" (or "swayless/core.hpp").
#include "swayless/model/step_response.hpp"  // IWYU pragma: export
