#pragma once
/// @file crane_driver/hardware.hpp
/// What crane_driver needs to drive a real stepper (--stepper /dev/ttyX) or to show what
/// it would send (--dry-run): the travel limits every hardware mode must be given, and
/// the SWL1 lines of one maneuver as the host sends them (stepper/link.hpp's encoder).
///
/// Positions are the trolley's, mm, from where it stands when the host sends Z (0).
/// A move is refused unless its start (0), its target (--distance) and every point of
/// the velocity staircase it would execute lie within [travel_min, travel_max]; the
/// staircase is piecewise linear in position, so its extremes are at its knots.

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <swayless/common/validate.hpp>
#include <swayless/design/profile.hpp>
#include <vector>

#include "stepper/link.hpp"
#include "stepper/protocol.hpp"
#include "stepper/transport.hpp"

namespace swayless::examples {

/// The trolley's safe range, mm from its position at the start.
struct TravelLimits {
  double min = 0, max = 0;

  bool contains(double x) const noexcept { return x >= min && x <= max; }
  std::string describe() const {
    return "--travel-min " + swayless::detail::show_number(min) + " --travel-max " + swayless::detail::show_number(max);
  }
};

/// The lowest and highest position of a velocity staircase from 0 at t = 0 (level k
/// until times[k]), and when each is reached.
struct StaircaseExtent {
  double min = 0, max = 0;
  double t_min = 0, t_max = 0;
};

inline StaircaseExtent staircase_extent(const Profile<double>& p) {
  StaircaseExtent e;
  double x = 0, t = 0;
  for (std::size_t k = 0; k < p.switch_times().size(); ++k) {
    x += p.velocities()[k] * (p.switch_times()[k] - t);
    t = p.switch_times()[k];
    if (x < e.min) e = {x, e.max, t, e.t_max};
    if (x > e.max) e = {e.min, x, e.t_min, t};
  }
  return e;
}

/// Why the staircase (from the start, 0 mm) leaves `limits`, naming the point and the
/// values; nullopt if it stays within them.
inline std::optional<std::string> travel_violation(const TravelLimits& limits, const Profile<double>& staircase,
                                                   const std::string& what) {
  const StaircaseExtent e = staircase_extent(staircase);
  auto out = [&](double x, double t) {
    return what + " reaches " + swayless::detail::show_number(x) + " mm at t = " + swayless::detail::show_number(t) +
           " s, outside " + limits.describe();
  };
  if (!limits.contains(e.min)) return out(e.min, e.t_min);
  if (!limits.contains(e.max)) return out(e.max, e.t_max);
  return std::nullopt;
}

/// One line the host sends, when (s of the shaper's clock), and why.
struct HostLine {
  double t = 0;
  std::string event;  ///< zero | step | schedule | stop
  std::string line;   ///< as sent, with its "\n"
};

/// A LineTransport that refuses I/O: StepperLink's encoder without a port.
class NoTransport final : public stepper::LineTransport {
 public:
  void write_line(std::string_view) override { throw std::logic_error("NoTransport: --dry-run opens no port"); }
  std::optional<std::string> read_line(std::chrono::milliseconds) override {
    throw std::logic_error("NoTransport: --dry-run opens no port");
  }
};

/// The lines of one maneuver without heartbeats: Z before the move (t = 0), V at the
/// step (t = pre_roll) and, if the shaper locked at t_lock, the schedule S … E
/// (`from_step`: switch times from the step, the drive clock's 0), numbered from 1 as a
/// new StepperLink numbers them. A live host also sends a Q every 30 ms while the
/// trolley moves, so its schedule lines carry higher sequence numbers. With
/// first_ramp_time > 0 (a declared drive acceleration): the first step's ramp as V lines
/// at its knots (StepperLink::first_step_rates) and the ramped schedule
/// (RampedProfile(from_step, ramp_time, first_ramp_time)), its lines in the order
/// StepperLink sends them (a streamed one: E after the first segments, the others after
/// it, each sent once a slot is free).
/// @throws std::invalid_argument if a rate exceeds the drive's max_step_rate or the
///         schedule does not fit the drive (stepper/protocol.hpp's messages).
inline std::vector<HostLine> maneuver_lines(double first_step_velocity, double pre_roll,
                                            const std::optional<double>& t_lock,
                                            const std::optional<Profile<double>>& from_step,
                                            const stepper::LinkConfig& config = {}, double ramp_time = 0,
                                            double first_ramp_time = 0) {
  using namespace swayless::stepper;
  NoTransport none;
  const StepperLink encoder(none, config);
  std::vector<HostLine> lines;
  lines.push_back({0.0, "zero", encode_zero(1)});
  std::uint32_t seq = 2;
  for (const RateKnot& k : encoder.first_step_rates(first_step_velocity, ramp_time, first_ramp_time))
    lines.push_back(
        {pre_roll + 1e-6 * static_cast<double>(k.t_us), "step", encode_velocity(seq++, k.millisteps_per_s)});
  if (t_lock && from_step) {
    const std::vector<std::string> schedule =
        first_ramp_time > 0
            ? encoder.schedule_lines(
                  encoder.ramp_segments(RampedProfile<double>(*from_step, ramp_time, first_ramp_time)), seq)
            : encoder.schedule_lines(*from_step, seq);
    for (const std::string& l : schedule) lines.push_back({*t_lock, "schedule", l});
  }
  return lines;
}

/// The shaper's schedule with its switch times from the step (the drive clock's 0).
inline Profile<double> schedule_from_step(const std::vector<double>& switch_times,
                                          const std::vector<double>& velocities, double pre_roll) {
  std::vector<double> times = switch_times;
  for (double& t : times) t -= pre_roll;
  return Profile<double>(times, velocities);
}

/// The staircase the trolley executes from the start (t = 0, 0 mm): the pre-roll at 0,
/// then the schedule (`from_step`).
inline Profile<double> staircase_from_start(const Profile<double>& from_step, double pre_roll) {
  std::vector<double> times, levels;
  if (pre_roll > 0) {
    times.push_back(pre_roll);
    levels.push_back(0.0);
  }
  for (std::size_t k = 0; k < from_step.switch_times().size(); ++k) {
    times.push_back(from_step.switch_times()[k] + pre_roll);
    levels.push_back(from_step.velocities()[k]);
  }
  return Profile<double>(times, levels);
}

}  // namespace swayless::examples
