// SerialPort over a pseudo-terminal: the host side opens the pty's slave as its
// "serial device"; the master side plays the microcontroller.
#include <fcntl.h>
#include <poll.h>
#include <stdlib.h>
#include <termios.h>
#include <unistd.h>

#include <atomic>
#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

#include "stepper/link.hpp"
#include "stepper/protocol.hpp"
#include "stepper/serial_port.hpp"
#include "test_helpers.hpp"

using namespace swayless::stepper;
using Catch::Matchers::Contains;
using namespace std::chrono_literals;

namespace {

/// A pty pair: master fd (the "device" side) and the slave's path.
struct Pty {
  int master = -1;
  std::string slave;
  Pty() {
    master = ::posix_openpt(O_RDWR | O_NOCTTY);
    if (master < 0 || ::grantpt(master) != 0 || ::unlockpt(master) != 0)
      throw std::system_error(errno, std::generic_category(), "posix_openpt/grantpt/unlockpt");
    const char* name = ::ptsname(master);
    if (!name) throw std::system_error(errno, std::generic_category(), "ptsname");
    slave = name;
    termios tio{};
    ::tcgetattr(master, &tio);
    ::cfmakeraw(&tio);
    ::tcsetattr(master, TCSANOW, &tio);
  }
  ~Pty() {
    if (master >= 0) ::close(master);
  }
  Pty(const Pty&) = delete;
  Pty& operator=(const Pty&) = delete;

  /// Lines read on the master side until `count` lines or the timeout.
  std::vector<std::string> read_lines(std::size_t count, std::chrono::milliseconds timeout) {
    std::vector<std::string> lines;
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (lines.size() < count) {
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) break;
      pollfd p{master, POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(left.count())) <= 0) break;
      char buf[256];
      const ssize_t n = ::read(master, buf, sizeof buf);
      if (n <= 0) continue;
      buffer.append(buf, static_cast<std::size_t>(n));
      std::size_t nl;
      while ((nl = buffer.find('\n')) != std::string::npos) {
        lines.push_back(buffer.substr(0, nl + 1));
        buffer.erase(0, nl + 1);
      }
    }
    return lines;
  }
  void write(const std::string& s) const {
    std::size_t done = 0;
    while (done < s.size()) {
      const ssize_t n = ::write(master, s.data() + done, s.size() - done);
      if (n > 0) done += static_cast<std::size_t>(n);
    }
  }
  std::string buffer;
};

}  // namespace

TEST_CASE("pty: a schedule written by SerialPort arrives intact on the device side", "[stepper][pty]") {
  Pty pty;
  SerialPort port(pty.slave, 115200);
  CHECK(port.path() == pty.slave);
  CHECK(port.baud() == 115200);
  StepperLink encoder(port);  // used only for its (I/O-free) schedule_lines
  const auto profile = stepper_test::rig_profile();
  const std::vector<std::string> sent = encoder.schedule_lines(profile, 1);
  for (const auto& l : sent) port.write_all(l);

  const std::vector<std::string> got = pty.read_lines(sent.size(), 2000ms);
  REQUIRE(got.size() == sent.size());
  std::int64_t total = 0;
  std::vector<std::int64_t> ends;
  for (std::size_t i = 0; i < got.size(); ++i) {
    CHECK(got[i] == sent[i]);
    const ParseResult p = parse_line(got[i]);
    REQUIRE(p.ok());
    if (p.message.command == 'S') {
      total += p.message.args[2];
      ends.push_back(p.message.args[1]);
    } else {
      CHECK(p.message.command == 'E');
      CHECK(p.message.args[0] == 5);
      CHECK(p.message.args[1] == 6000);
    }
  }
  CHECK(total == 6000);  // round(600 mm × 10 steps/mm)
  REQUIRE(ends.size() == 5);
  for (std::size_t i = 0; i < 5; ++i) CHECK(ends[i] == std::llround(profile.switch_times()[i] * 1e6));
  CHECK(ends[2] == 2500000);  // t_f = 600/240 s
}

TEST_CASE("pty: StepperLink's handshake with a device on the master side", "[stepper][pty]") {
  Pty pty;
  DeviceModel device;
  std::atomic<bool> stop{false};
  std::thread firmware([&] {
    while (!stop) {
      for (const std::string& line : pty.read_lines(1, 20ms)) pty.write(device.handle(line));
    }
  });
  std::int64_t total = 0;
  {
    SerialPort port(pty.slave, 115200);
    StepperLink link(port);
    link.zero();
    link.start(60);
    total = link.send_schedule(stepper_test::rig_profile());
    const Message q = link.query();
    CHECK(q.command == 'P');
    CHECK(q.args.at(2) == 2);  // following the schedule
  }
  stop = true;
  firmware.join();
  CHECK(total == 6000);
  CHECK(device.schedule_complete());
  std::int64_t sum = 0;
  for (const auto& s : device.segments()) sum += s.steps;
  CHECK(sum == 6000);
  CHECK(device.reference(device.segments().back().end_us) == Approx(6000));
}

TEST_CASE("pty: read_line times out, keeps partial lines, strips CRLF", "[stepper][pty]") {
  Pty pty;
  SerialPort port(pty.slave, 9600);
  const auto t0 = std::chrono::steady_clock::now();
  CHECK_FALSE(port.read_line(50ms).has_value());
  const auto waited = std::chrono::steady_clock::now() - t0;
  CHECK(waited >= 45ms);
  CHECK(waited < 1000ms);
  pty.write("A 1*C6");
  CHECK_FALSE(port.read_line(30ms).has_value());
  pty.write("95\r\nA 2*F6F6\n");
  const auto a = port.read_line(500ms);
  REQUIRE(a.has_value());
  CHECK(*a == "A 1*C695");
  CHECK(parse_line(*a).ok());
  const auto b = port.read_line(500ms);
  REQUIRE(b.has_value());
  CHECK(*b == "A 2*F6F6");
  CHECK(parse_line(*b).ok());
}

TEST_CASE("serial port: bad setup is a clear error naming the value", "[stepper][pty]") {
  CHECK_THROWS_AS(SerialPort("/dev/null", 12345), std::invalid_argument);
  CHECK_THROWS_WITH(SerialPort("/dev/null", 12345), Contains("12345"));
  CHECK_THROWS_WITH(SerialPort("/dev/ttyNOPE-swayless", 115200), Contains("/dev/ttyNOPE-swayless"));
  CHECK_THROWS_AS(SerialPort("/dev/ttyNOPE-swayless", 115200), std::system_error);
  CHECK_THROWS_WITH(SerialPort("/dev/null", 115200), Contains("/dev/null") && Contains("not a terminal"));
  CHECK(SerialPort::is_supported_baud(115200));
  CHECK_FALSE(SerialPort::is_supported_baud(0));
}
