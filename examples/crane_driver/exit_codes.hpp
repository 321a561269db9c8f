#pragma once
/// @file crane_driver/exit_codes.hpp
/// crane_driver's exit codes (crane_driver.cpp's file comment says when each is
/// returned) and fail(), the one way it reports bad input.

#include <string>

#include "common/cli.hpp"

namespace crane_driver {

constexpr int exit_internal_error = 1;
constexpr int exit_shaper_fault = 3;  // exit 2, bad input: swayless::examples::exit_bad_input

/// "crane_driver: error: <message>" on stderr, then exit 2 (bad input).
[[noreturn]] inline void fail(const std::string& message) {
  swayless::examples::exit_with_bad_input("crane_driver", message);
}

}  // namespace crane_driver
