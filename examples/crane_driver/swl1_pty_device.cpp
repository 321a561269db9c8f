// swl1_pty_device — a drive for crane_driver --stepper PATH without hardware: SWL1's
// DeviceModel (stepper/protocol.hpp) behind a pseudo-terminal, in wall-clock time.
//
//   swl1_pty_device            # prints the pty's slave path (the "serial device") on
//                              # stdout, answers every line on it, and when stdin closes
//                              # (or after 120 s) prints one JSON line with what it saw
//
// The device clock starts when a V is executed from idle (as the firmware's: at V's
// '\n'); every later line is handled at its arrival, µs since then. DeviceModel has no
// watchdog and no step generator: the position it reports is its reference.
// Exit codes: 0 ok, 1 the pty could not be set up.

#include <fcntl.h>
#include <poll.h>
#include <stdlib.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>

#include "stepper/protocol.hpp"

namespace {

int fail(const char* what) {
  std::fprintf(stderr, "swl1_pty_device: %s: %s\n", what, std::strerror(errno));
  return 1;
}

void raw(int fd) {
  termios tio{};
  if (::tcgetattr(fd, &tio) == 0) {
    ::cfmakeraw(&tio);
    tio.c_cc[VMIN] = 0;
    tio.c_cc[VTIME] = 0;
    ::tcsetattr(fd, TCSANOW, &tio);
  }
}

}  // namespace

int main() {
  using namespace swayless::stepper;
  using clock = std::chrono::steady_clock;
  const int master = ::posix_openpt(O_RDWR | O_NOCTTY);
  if (master < 0 || ::grantpt(master) != 0 || ::unlockpt(master) != 0) return fail("posix_openpt");
  const char* name = ::ptsname(master);
  if (!name) return fail("ptsname");
  const std::string slave_name = name;
  // Held open so that the master does not see a hang-up between the host's opens.
  const int slave = ::open(slave_name.c_str(), O_RDWR | O_NOCTTY);
  if (slave < 0) return fail("open the slave");
  raw(master);
  raw(slave);
  std::printf("%s\n", slave_name.c_str());
  std::fflush(stdout);

  DeviceModel device;
  std::string buffer;
  std::size_t lines = 0, refused = 0, queries = 0;
  bool clock_running = false;
  clock::time_point clock_start;
  std::int64_t last_now = 0;
  const auto give_up = clock::now() + std::chrono::seconds(120);
  bool stdin_open = true;
  while (stdin_open && clock::now() < give_up) {
    pollfd p[2] = {{master, POLLIN, 0}, {STDIN_FILENO, POLLIN, 0}};
    if (::poll(p, 2, 10) < 0 && errno != EINTR) return fail("poll");
    if (p[1].revents & (POLLIN | POLLHUP)) {
      char c[64];
      if (::read(STDIN_FILENO, c, sizeof c) <= 0) stdin_open = false;
    }
    if (!(p[0].revents & POLLIN)) continue;
    char buf[256];
    const ssize_t n = ::read(master, buf, sizeof buf);
    if (n <= 0) continue;
    const auto arrival = clock::now();
    buffer.append(buf, static_cast<std::size_t>(n));
    std::size_t nl;
    while ((nl = buffer.find('\n')) != std::string::npos) {
      const std::string line = buffer.substr(0, nl + 1);
      buffer.erase(0, nl + 1);
      const DeviceModel::State before = device.state();
      const std::int64_t now_us =
          clock_running ? std::chrono::duration_cast<std::chrono::microseconds>(arrival - clock_start).count() : 0;
      const std::string reply = device.handle(line, now_us);
      if (before == DeviceModel::State::idle && device.state() == DeviceModel::State::velocity) {
        clock_running = true;  // the clock starts at this V
        clock_start = arrival;
      }
      if (device.state() == DeviceModel::State::idle) clock_running = false;  // after Z
      ++lines;
      if (reply.rfind("N ", 0) == 0) ++refused;
      if (line.rfind("Q ", 0) == 0) ++queries;
      last_now = now_us;
      std::size_t done = 0;
      while (done < reply.size()) {
        const ssize_t w = ::write(master, reply.data() + done, reply.size() - done);
        if (w > 0)
          done += static_cast<std::size_t>(w);
        else if (errno != EINTR && errno != EAGAIN)
          return fail("write");
      }
    }
  }
  // the segments held (of a streamed schedule the last ones; segments_received and
  // steps_received count them all)
  std::int64_t schedule_steps = 0, schedule_end_us = 0;
  for (const WireSegment& s : device.segments()) {
    schedule_steps += s.steps;
    schedule_end_us = s.end_us;
  }
  std::printf(
      "{\"lines\": %zu, \"refused\": %zu, \"queries\": %zu, \"executed\": %zu, \"state\": %d, \"segments\": %zu, "
      "\"schedule_steps\": %lld, \"position_at_schedule_end\": %lld, \"last_line_us\": %lld, "
      "\"segments_received\": %zu, \"steps_received\": %lld}\n",
      lines, refused, queries, device.commands_executed(), static_cast<int>(device.state()), device.segments().size(),
      static_cast<long long>(schedule_steps), static_cast<long long>(std::llround(device.reference(schedule_end_us))),
      static_cast<long long>(last_now), device.segments_received(), static_cast<long long>(device.steps_received()));
  ::close(slave);
  ::close(master);
  return 0;
}
