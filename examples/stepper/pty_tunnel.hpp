#pragma once
/// @file stepper/pty_tunnel.hpp
/// The stepper simulator behind a real pseudo-terminal: PtyStepperSim is StepperSim
/// (the firmware's C core in simulated time) whose every byte, both ways, is written
/// into one end of a pty pair (raw mode, as SerialPort sets a serial port) and read
/// back from the other before it reaches the wire model and the device. The bytes the
/// host sends therefore cross the kernel's tty layer exactly as they would to a USB
/// serial adapter, while the times stay the simulation's (byte times at the baud rate,
/// ack timeouts in simulated time), so a run does not depend on how fast the machine is.
///
///     PtyStepperSim drive;                      // opens /dev/ptmx and its slave
///     StepperLink link(drive, config);          // as over SerialPort
///     drive.tunnel().slave_name();              // e.g. /dev/pts/3
///     drive.tunnel().bytes_carried();

#include <fcntl.h>
#include <poll.h>
#include <stdlib.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <system_error>

#include "stepper/stepper_sim.hpp"

namespace swayless::stepper {

/// A pty pair in raw mode; carry() passes one byte through it.
class PtyTunnel {
 public:
  /// @throws std::system_error if the pty cannot be opened or set to raw mode.
  PtyTunnel() {
    master_ = ::posix_openpt(O_RDWR | O_NOCTTY);
    if (master_ < 0 || ::grantpt(master_) != 0 || ::unlockpt(master_) != 0) fail("posix_openpt/grantpt/unlockpt");
    const char* name = ::ptsname(master_);
    if (!name) fail("ptsname");
    slave_name_ = name;
    slave_ = ::open(name, O_RDWR | O_NOCTTY);
    if (slave_ < 0) fail("open " + slave_name_);
    raw(master_);
    raw(slave_);
  }
  ~PtyTunnel() {
    if (slave_ >= 0) ::close(slave_);
    if (master_ >= 0) ::close(master_);
  }
  PtyTunnel(const PtyTunnel&) = delete;
  PtyTunnel& operator=(const PtyTunnel&) = delete;

  /// Writes `byte` on the host's end (the slave, where SerialPort would open) if
  /// to_device, else on the device's end (the master), and returns what the other
  /// end reads. @throws std::runtime_error if it does not arrive within a second.
  std::uint8_t carry(std::uint8_t byte, bool to_device) {
    const int from = to_device ? slave_ : master_, to = to_device ? master_ : slave_;
    while (::write(from, &byte, 1) != 1)
      if (errno != EINTR && errno != EAGAIN) fail("write to the pty");
    pollfd p{to, POLLIN, 0};
    for (;;) {
      const int n = ::poll(&p, 1, 1000);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) throw std::runtime_error("PtyTunnel: a byte written to " + slave_name_ + " did not arrive in 1 s");
      std::uint8_t got = 0;
      const ssize_t r = ::read(to, &got, 1);
      if (r == 1) {
        ++carried_;
        return got;
      }
      if (r < 0 && errno != EINTR && errno != EAGAIN) fail("read from the pty");
    }
  }

  const std::string& slave_name() const noexcept { return slave_name_; }
  std::uint64_t bytes_carried() const noexcept { return carried_; }

 private:
  [[noreturn]] void fail(const std::string& what) {
    const int e = errno;
    throw std::system_error(e, std::generic_category(), "PtyTunnel: " + what);
  }
  void raw(int fd) {
    termios tio{};
    if (::tcgetattr(fd, &tio) != 0) fail("tcgetattr");
    ::cfmakeraw(&tio);  // 8 data bits, no echo, no line editing, no CR/LF translation
    tio.c_cc[VMIN] = 0;
    tio.c_cc[VTIME] = 0;
    if (::tcsetattr(fd, TCSANOW, &tio) != 0) fail("tcsetattr");
  }

  int master_ = -1, slave_ = -1;
  std::string slave_name_;
  std::uint64_t carried_ = 0;
};

/// StepperSim with every byte carried through a PtyTunnel (file comment).
class PtyStepperSim : public StepperSim {
 public:
  explicit PtyStepperSim(const swl1_limits* limits = nullptr, double baud = 115200) : StepperSim(limits, baud) {}
  const PtyTunnel& tunnel() const noexcept { return tunnel_; }

 protected:
  std::uint8_t carry(std::uint8_t byte, bool to_device) override { return tunnel_.carry(byte, to_device); }

 private:
  PtyTunnel tunnel_;
};

}  // namespace swayless::stepper
