#pragma once
/// @file version.hpp
#define SWAYLESS_VERSION_MAJOR 0
#define SWAYLESS_VERSION_MINOR 1
#define SWAYLESS_VERSION_PATCH 0

namespace swayless {
inline constexpr const char* version = "0.1.0";
}
