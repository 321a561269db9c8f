#pragma once
// Shared by the stepper tests: the rig's schedule and in-memory transports.
#include <chrono>
#include <cmath>
#include <deque>
#include <optional>
#include <string>
#include <swayless/swayless.hpp>

#include "stepper/protocol.hpp"
#include "stepper/transport.hpp"

namespace stepper_test {

/// The closed-form schedule of the paper's rig: ωn = 4.273 rad/s, ζ = 0, K = 60/240,
/// 600 mm at 240 mm/s → switches [0.735, 1.471, 2.500, 3.235, 3.971] s.
inline swayless::Profile<double> rig_profile() {
  const auto filter = swayless::design_tdf(4.273, 0.0, 0.25);
  return swayless::staircase(filter, 600.0, 240.0);
}

/// A device on the other end of an in-memory wire.
class ModelTransport : public swayless::stepper::LineTransport {
 public:
  swayless::stepper::DeviceModel device;
  int corrupt_first_n = 0;  ///< flip a byte in the first n lines sent
  bool dead = false;        ///< never answer
  std::size_t lines_sent = 0;

  void write_line(std::string_view line) override {
    ++lines_sent;
    std::string l(line);
    if (corrupt_first_n > 0) {
      --corrupt_first_n;
      l[0] = static_cast<char>(l[0] ^ 0x20);
    }
    if (!dead) replies_.push_back(device.handle(l));
  }
  std::optional<std::string> read_line(std::chrono::milliseconds) override {
    if (replies_.empty()) return std::nullopt;
    std::string r = replies_.front();
    replies_.pop_front();
    while (!r.empty() && (r.back() == '\n' || r.back() == '\r')) r.pop_back();
    return r;
  }

 private:
  std::deque<std::string> replies_;
};

}  // namespace stepper_test
