#include "stepper/serial_port.hpp"

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <stdexcept>
#include <system_error>
#include <utility>

namespace swayless::stepper {

namespace {

speed_t speed_of(int baud) noexcept {
  switch (baud) {
    case 9600: return B9600;
    case 19200: return B19200;
    case 38400: return B38400;
    case 57600: return B57600;
    case 115200: return B115200;
    case 230400: return B230400;
    case 460800: return B460800;
    case 921600: return B921600;
    default: return B0;
  }
}

[[noreturn]] void throw_errno(int err, const std::string& what) {
  throw std::system_error(err, std::generic_category(), what);
}

int remaining_ms(std::chrono::steady_clock::time_point deadline) {
  const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
  return left.count() > 0 ? static_cast<int>(left.count()) : 0;
}

}  // namespace

bool SerialPort::is_supported_baud(int baud) noexcept { return speed_of(baud) != B0; }

SerialPort::SerialPort(const std::string& path, int baud) : path_(path), baud_(baud) {
  if (!is_supported_baud(baud))
    throw std::invalid_argument("SerialPort: unsupported baud rate " + std::to_string(baud) +
                                " (use 9600, 19200, 38400, 57600, 115200, 230400, 460800 or 921600)");
  if (path.empty()) throw std::invalid_argument("SerialPort: empty device path");
  fd_ = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) throw_errno(errno, "SerialPort: cannot open '" + path + "'");
  termios tio{};
  if (::tcgetattr(fd_, &tio) != 0) {
    const int err = errno;
    close();
    throw_errno(err, "SerialPort: '" + path + "' is not a terminal device");
  }
  ::cfmakeraw(&tio);  // 8 data bits, no parity, no echo, no line editing
  tio.c_cflag &= ~static_cast<tcflag_t>(CSTOPB | CRTSCTS);
  tio.c_cflag |= CLOCAL | CREAD;
  tio.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  if (::cfsetispeed(&tio, speed_of(baud)) != 0 || ::cfsetospeed(&tio, speed_of(baud)) != 0 ||
      ::tcsetattr(fd_, TCSANOW, &tio) != 0) {
    const int err = errno;
    close();
    throw_errno(err, "SerialPort: cannot configure '" + path + "' for " + std::to_string(baud) + " baud 8N1");
  }
  ::tcflush(fd_, TCIOFLUSH);
}

SerialPort::~SerialPort() { close(); }

SerialPort::SerialPort(SerialPort&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)),
      path_(std::move(other.path_)),
      baud_(other.baud_),
      pending_(std::move(other.pending_)) {}

SerialPort& SerialPort::operator=(SerialPort&& other) noexcept {
  if (this != &other) {
    close();
    fd_ = std::exchange(other.fd_, -1);
    path_ = std::move(other.path_);
    baud_ = other.baud_;
    pending_ = std::move(other.pending_);
  }
  return *this;
}

void SerialPort::close() noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

void SerialPort::flush() {
  pending_.clear();
  if (fd_ >= 0) ::tcflush(fd_, TCIOFLUSH);
}

void SerialPort::write_all(std::string_view data, std::chrono::milliseconds timeout) {
  if (fd_ < 0) throw std::logic_error("SerialPort: write on a closed port");
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  std::size_t done = 0;
  while (done < data.size()) {
    const ssize_t n = ::write(fd_, data.data() + done, data.size() - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK) throw_errno(errno, "SerialPort: write to '" + path_ + "'");
    pollfd p{fd_, POLLOUT, 0};
    const int left = remaining_ms(deadline);
    if (left == 0 || ::poll(&p, 1, left) == 0)
      throw std::system_error(
          std::make_error_code(std::errc::timed_out),
          "SerialPort: write to '" + path_ + "' timed out after " + std::to_string(timeout.count()) + " ms");
  }
}

std::optional<std::string> SerialPort::read_line(std::chrono::milliseconds timeout) {
  if (fd_ < 0) throw std::logic_error("SerialPort: read on a closed port");
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    const std::size_t nl = pending_.find('\n');
    if (nl != std::string::npos) {
      std::string line = pending_.substr(0, nl);
      pending_.erase(0, nl + 1);
      if (!line.empty() && line.back() == '\r') line.pop_back();
      return line;
    }
    pollfd p{fd_, POLLIN, 0};
    const int r = ::poll(&p, 1, remaining_ms(deadline));
    if (r < 0) {
      if (errno == EINTR) continue;
      throw_errno(errno, "SerialPort: poll on '" + path_ + "'");
    }
    if (r == 0) return std::nullopt;
    char buf[256];
    const ssize_t n = ::read(fd_, buf, sizeof buf);
    if (n > 0) {
      pending_.append(buf, static_cast<std::size_t>(n));
    } else if (n == 0 || errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) {
      if (remaining_ms(deadline) == 0) return std::nullopt;
      if (n == 0) ::usleep(1000);  // hang-up: poll returns at once, do not spin
    } else if (n < 0 && errno == EIO) {
      // a pty whose other side is closed; treat as nothing received
      if (remaining_ms(deadline) == 0) return std::nullopt;
      ::usleep(1000);
    } else {
      throw_errno(errno, "SerialPort: read from '" + path_ + "'");
    }
    if (pending_.size() > 4096) pending_.clear();  // garbage without newlines
  }
}

}  // namespace swayless::stepper
