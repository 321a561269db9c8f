#pragma once
/// @file stepper/transport.hpp
/// What StepperLink needs from a byte stream: whole lines out, lines in with a
/// timeout. SerialPort implements it over termios; tests implement it in memory.

#include <chrono>
#include <optional>
#include <string>
#include <string_view>

namespace swayless::stepper {

class LineTransport {
 public:
  virtual ~LineTransport() = default;
  /// Send one complete line (including its '\n').
  virtual void write_line(std::string_view line) = 0;
  /// Next received line without "\r\n", or nullopt on timeout.
  virtual std::optional<std::string> read_line(std::chrono::milliseconds timeout) = 0;
};

}  // namespace swayless::stepper
