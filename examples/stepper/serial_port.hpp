#pragma once
/// @file stepper/serial_port.hpp
/// A thin POSIX serial port (termios): open and configure (raw 8N1, no flow
/// control, the given baud rate), write everything with a timeout, read a line
/// with a timeout. Nothing about the protocol lives here (protocol.hpp), so the
/// encoder is tested without hardware and this class over a pseudo-terminal.
///
/// Opening validates and throws: std::invalid_argument for an unsupported baud
/// rate (naming it), std::system_error naming the path and the OS error for a
/// device that cannot be opened or configured. read_line() reports a timeout as
/// std::nullopt; I/O errors after opening throw std::system_error.

#include <chrono>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

#include "stepper/transport.hpp"

namespace swayless::stepper {

class SerialPort final : public LineTransport {
 public:
  /// @throws std::invalid_argument if baud is not a supported rate (see is_supported_baud)
  /// @throws std::system_error naming `path` if it cannot be opened or configured as a tty
  SerialPort(const std::string& path, int baud);
  ~SerialPort() override;
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;
  SerialPort(SerialPort&& other) noexcept;
  SerialPort& operator=(SerialPort&& other) noexcept;

  /// 9600, 19200, 38400, 57600, 115200, 230400, 460800, 921600.
  static bool is_supported_baud(int baud) noexcept;

  /// Writes all of `data` or throws std::system_error (also on timeout).
  void write_all(std::string_view data, std::chrono::milliseconds timeout = std::chrono::milliseconds(1000));
  void write_line(std::string_view line) override { write_all(line); }
  /// One line without its "\r\n"; nullopt if none completes within the timeout
  /// (a partial line is kept for the next call).
  std::optional<std::string> read_line(std::chrono::milliseconds timeout) override;
  /// Discard pending input and output.
  void flush();

  const std::string& path() const noexcept { return path_; }
  int baud() const noexcept { return baud_; }
  int native_handle() const noexcept { return fd_; }

 private:
  void close() noexcept;
  int fd_ = -1;
  std::string path_;
  int baud_ = 0;
  std::string pending_;
};

}  // namespace swayless::stepper
