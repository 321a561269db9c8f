#pragma once
// The rig's move as the host runs it against a simulated drive (the C core in-process, or
// the firmware image under simavr), and what the STEP pin shows, measured against the
// schedule computed by swayless (not by the firmware). Shared by test_firmware_core.cpp
// and test_firmware_simavr.cpp.
#include <algorithm>
#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "stepper/link.hpp"
#include "stepper/protocol.hpp"
#include "stepper/stepper_sim.hpp"
#include "stepper/test_helpers.hpp"

namespace stepper_scenario {

using namespace swayless::stepper;

struct RigOptions {
  double lock_s = 0.6;                        ///< the schedule is sent this long after V (the shaper's lock)
  double end_s = 4.4;                         ///< the run ends (the schedule ends at 3.97 s)
  double heartbeat_s = 0.05;                  ///< a Q this often during the move (the device's watchdog is 200 ms)
  double silent_after_s = 1e9;                ///< the host stops sending this long after V (the watchdog test)
  std::chrono::milliseconds ack_timeout{50};  ///< simulated time per attempt
  int retries = 3;
};

struct RigRun {
  bool completed = false;     ///< every line acked and the final Q: schedule state at the total
  std::string reason;         ///< why not: the host's error (then it sent X), or the device's state
  int missed_heartbeats = 0;  ///< Q not answered after the retries (not fatal: the next one may be)
  double t0_us = -1;          ///< the device received V's '\n' (the clock start)
  double t0_done_us = -1;     ///< the device began its reply to V (it was stepping by then)
  double te_us = -1;          ///< … and E's
  double te_done_us = -1;     ///< the device began its reply to E (it had taken over by then)
  double last_frame_us = -1;  ///< … and the last line before the host fell silent
  std::int64_t total = 0;     ///< the schedule's steps (E)
  std::optional<Message> final_query;
  std::vector<StepEvent> steps;  ///< the STEP pin
  std::int64_t pin_position = 0;
};

/// The device's last word after a session: Q, up to five tries (a corrupted wire may
/// lose some); nothing if none was answered.
inline std::optional<Message> final_query(StepperLink& link) {
  for (int attempt = 0; attempt < 5; ++attempt) {
    try {
      return link.query();
    } catch (const std::runtime_error&) {
    }
  }
  return std::nullopt;
}

/// One heartbeat-carrying host session: Z, V at K·v_max = 60 mm/s, S…E at the lock, Q every
/// heartbeat_s until end_s. A heartbeat that fails is skipped (the device's watchdog decides
/// whether the gap was too long); any other link error ends the session with X (tried once).
inline RigRun run_rig(SimulatedDrive& drive, const RigOptions& o = {}) {
  LinkConfig config;
  // The ack timeout is counted by the drive in simulated time; StepperLink's own (wall
  // clock) timeout is only a guard, so the outcome does not depend on the machine's speed.
  config.ack_timeout = std::chrono::milliseconds(60000);
  config.retries = o.retries;
  drive.set_reply_wait(std::chrono::duration_cast<std::chrono::microseconds>(o.ack_timeout));
  StepperLink link(drive, config);
  RigRun run;
  const auto profile = stepper_test::rig_profile();
  const double start_us = drive.now_us();
  auto heartbeat_until = [&](double t_us) {
    while (drive.now_us() < t_us) {
      const double silent_at = run.t0_us + o.silent_after_s * 1e6;
      if (drive.now_us() < silent_at) {
        try {
          link.query();
        } catch (const std::runtime_error&) {
          ++run.missed_heartbeats;
        }
        run.last_frame_us = drive.last_newline_us();
      }
      drive.advance_to(std::min(t_us, drive.now_us() + o.heartbeat_s * 1e6));
    }
  };
  try {
    link.zero();
    drive.advance_to(drive.now_us() + 5e3);
    link.start(60.0);
    run.t0_us = drive.last_newline_us();
    run.t0_done_us = drive.last_reply_start_us();
    run.last_frame_us = run.t0_us;
    heartbeat_until(run.t0_us + o.lock_s * 1e6);
    if (drive.now_us() < run.t0_us + o.silent_after_s * 1e6) {
      run.total = link.send_schedule(profile);
      run.te_us = drive.last_newline_us();
      run.te_done_us = drive.last_reply_start_us();
      run.last_frame_us = run.te_us;
    }
    heartbeat_until(run.t0_us + o.end_s * 1e6);
  } catch (const std::runtime_error& e) {
    run.reason = e.what();
    try {
      link.stop();
    } catch (const std::runtime_error&) {
      // the device's watchdog stops the move when the host is silent
    }
    drive.advance_to(std::max(drive.now_us(), start_us + o.end_s * 1e6) + 0.3e6);
  }
  run.final_query = final_query(link);
  run.completed = run.reason.empty() && run.final_query && run.final_query->args.size() == 3 &&
                  run.final_query->args[2] == 2 && run.final_query->args[1] == run.total && run.total != 0;
  if (!run.completed && run.reason.empty())
    run.reason = run.final_query && run.final_query->args.size() == 3
                     ? "device state " + std::to_string(run.final_query->args[2]) +
                           (run.final_query->args[2] == 4 ? " (watchdog stop)" : "")
                     : "no final reply";
  run.steps = drive.steps();
  run.pin_position = drive.pin_position();
  return run;
}

/// The pulses against the schedule (rig_profile → to_step_segments → wire), device clock from t0.
struct Timing {
  std::size_t steps = 0;
  double worst_step_error_us = 0;    ///< |pulse − ideal crossing| over all steps (not before V was handled)
  double v_latency_us = 0;           ///< from V's '\n' to the start of its reply
  double worst_switch_error_us = 0;  ///< |estimated switch − profile switch| over the 5 switches
  std::vector<double> switch_error_us;
  std::vector<double> segment_rate;  ///< mean pulse rate per segment, steps/s
  std::vector<double> wire_rate;
  double min_interval_us = 1e18;
};

inline Timing measure(const RigRun& run) {
  Timing m;
  const auto profile = stepper_test::rig_profile();
  const auto wire = to_wire_segments(swayless::to_step_segments(profile));
  // device clock at E, and when the device had certainly taken over (the line's handling
  // takes the firmware up to a few hundred µs, during which V's reference still runs)
  const double te = run.te_us - run.t0_us, te_done = run.te_done_us - run.t0_us;
  const double v_done = run.t0_done_us - run.t0_us;  // no step can come before the device has handled V
  m.v_latency_us = v_done;
  m.steps = run.steps.size();
  std::vector<double> t(run.steps.size());
  for (std::size_t i = 0; i < t.size(); ++i) t[i] = run.steps[i].t_us - run.t0_us;
  for (std::size_t i = 1; i < t.size(); ++i) m.min_interval_us = std::min(m.min_interval_us, t[i] - t[i - 1]);
  // ideal crossing of n − ½ (n = 1 …): V's line until E, then the schedule's
  std::int64_t before = 0;
  double start = 0;
  std::size_t n = 1;
  for (const WireSegment& w : wire) {
    const double d = static_cast<double>(w.end_us) - start;
    for (std::int64_t j = 1; j <= w.steps && n <= t.size(); ++j, ++n) {
      const double scheduled = start + static_cast<double>(2 * j - 1) * d / static_cast<double>(2 * w.steps);
      const double by_v = (static_cast<double>(n) - 0.5) * 1e6 / 600.0;
      const double ideal = by_v < te || (by_v < te_done && t[n - 1] < te_done)
                               ? std::max(by_v, std::min(v_done, t[n - 1]))
                               : std::max(scheduled, te);
      m.worst_step_error_us = std::max(m.worst_step_error_us, std::abs(t[n - 1] - ideal));
    }
    start = static_cast<double>(w.end_us);
    before += w.steps;
  }
  // switch k from the pulses alone: the step that completes segment k, plus half of the
  // segment's mean pulse interval (the reference is at the whole step half an interval later)
  std::size_t first = 0;  // index of the segment's first step
  before = 0;
  for (std::size_t k = 0; k < wire.size(); ++k) {
    const std::size_t last = static_cast<std::size_t>(before + wire[k].steps) - 1;
    if (last >= t.size()) break;
    const double mean_interval = (t[last] - t[first]) / static_cast<double>(last - first);
    const double estimated = t[last] + 0.5 * mean_interval;
    const double error = estimated - profile.switch_times()[k] * 1e6;
    m.switch_error_us.push_back(error);
    m.worst_switch_error_us = std::max(m.worst_switch_error_us, std::abs(error));
    m.segment_rate.push_back(1e6 / mean_interval);
    m.wire_rate.push_back(wire[k].rate);
    before += wire[k].steps;
    first = last + 1;
  }
  return m;
}

/// The watchdog stop of a run whose host fell silent in segment 1 (1324 steps over
/// 0.735219 s of the rig schedule): when the last step came after the last line, the
/// bound (200 ms + one deceleration at swl1_default_limits' 10 000 steps/s²), and the
/// steps on the ramp against v²/2a.
struct WatchdogStop {
  double rate = 1324 / 0.735219;  ///< segment 1's steps/s
  double decel = 10000;           ///< steps/s²
  double stop_us = 0, bound_us = 0, expected_ramp_steps = 0;
  std::size_t ramp_steps = 0;
};

inline WatchdogStop watchdog_stop(const RigRun& run) {
  WatchdogStop w;
  w.stop_us = run.steps.back().t_us - run.last_frame_us;
  w.bound_us = 200e3 + w.rate / w.decel * 1e6;
  w.expected_ramp_steps = w.rate * w.rate / (2 * w.decel);
  for (const StepEvent& s : run.steps)
    if (s.t_us > run.last_frame_us + 200e3) ++w.ramp_steps;
  return w;
}

// ---- a streamed schedule: the rig's move ramped at a drive acceleration ----------------

/// The rig's move at `accel` mm/s² (every velocity change, the first step's too, a ramp
/// over τ = v_max / accel: RampedProfile keeps the 600 mm), cut into constant-rate
/// segments (to_step_segments) and delayed by `delay_s` behind a segment without steps,
/// so that it takes over from a V at rate 0 (the clock's start) whenever E arrives within
/// the delay: more segments than the device buffers.
inline std::vector<swayless::StepSegment> ramped_rig_segments(double accel = 800, double delay_s = 0.2) {
  const auto steps = stepper_test::rig_profile();
  const double tau = 240.0 / accel;
  std::vector<swayless::StepSegment> out{{0.0, delay_s, 0, 0.0}};
  for (swayless::StepSegment s : swayless::to_step_segments(swayless::RampedProfile<double>(steps, tau))) {
    s.start += delay_s;
    out.push_back(s);
  }
  return out;
}

struct StreamOptions {
  double accel = 800;                         ///< mm/s²
  double heartbeat_s = 0.02;                  ///< a pump() and a Q this often
  double stop_pumping_s = 1e9;                ///< the host sends no more segments after this (an underrun)
  double silent_after_s = 1e9;                ///< the host sends nothing at all after this (the watchdog)
  double end_s = 5.0;                         ///< from the clock start
  std::chrono::milliseconds ack_timeout{20};  ///< simulated time per attempt
  int retries = 3;
};

struct StreamRun {
  bool completed = false;  ///< the whole schedule sent and the final Q: schedule state at the total
  std::string reason;
  double t0_us = -1;              ///< V's '\n' (the clock start)
  double last_frame_us = -1;      ///< the last line before the host fell silent
  std::vector<WireSegment> wire;  ///< the schedule
  std::size_t segments_sent = 0;  ///< … of which the device accepted these (in order)
  std::int64_t sent_steps = 0;    ///< their steps
  std::size_t full_refusals = 0;  ///< pumps that found the buffer full
  std::int64_t total = 0;         ///< E's
  std::optional<Message> final_query;
  std::vector<StepEvent> steps;
  std::int64_t pin_position = 0;
};

/// Z, V 0 (the clock starts), the streamed schedule's first segments and E, then a pump()
/// and a Q every heartbeat_s until end_s.
inline StreamRun run_streamed_rig(SimulatedDrive& drive, const StreamOptions& o = {}) {
  LinkConfig config;
  config.ack_timeout = std::chrono::milliseconds(60000);  // wall clock: only a guard (see run_rig)
  config.retries = o.retries;
  drive.set_reply_wait(std::chrono::duration_cast<std::chrono::microseconds>(o.ack_timeout));
  StepperLink link(drive, config);
  StreamRun run;
  const std::vector<swayless::StepSegment> segments = ramped_rig_segments(o.accel);
  run.wire = to_wire_segments(segments, config.limits, true);
  const double start_us = drive.now_us();
  auto sent = [&] {
    const std::size_t n = run.wire.size() - link.pending_segments();
    run.segments_sent = n;
    run.sent_steps = 0;
    for (std::size_t i = 0; i < n; ++i) run.sent_steps += run.wire[i].steps;
  };
  try {
    link.zero();
    drive.advance_to(drive.now_us() + 5e3);
    link.set_rate(0);
    run.t0_us = drive.last_newline_us();
    drive.advance_to(run.t0_us + 20e3);
    run.total = link.send_schedule(segments);
    sent();
    run.last_frame_us = drive.last_newline_us();
    while (drive.now_us() < run.t0_us + o.end_s * 1e6) {
      const double t = drive.now_us() - run.t0_us;
      if (t < o.silent_after_s * 1e6) {
        if (t < o.stop_pumping_s * 1e6 && link.pending_segments() > 0) {
          if (link.pump() > 0) ++run.full_refusals;
          sent();
        }
        try {
          (void)link.query();
        } catch (const std::runtime_error&) {
          // a lost heartbeat: the next follows
        }
        run.last_frame_us = drive.last_newline_us();
      }
      drive.advance_to(std::min(run.t0_us + o.end_s * 1e6, drive.now_us() + o.heartbeat_s * 1e6));
    }
  } catch (const std::runtime_error& e) {
    run.reason = e.what();
    drive.advance_to(std::max(drive.now_us(), start_us + o.end_s * 1e6) + 0.3e6);
  }
  run.final_query = final_query(link);
  run.completed = run.reason.empty() && run.final_query && run.final_query->args.size() == 3 &&
                  run.final_query->args[2] == 2 && run.final_query->args[1] == run.total &&
                  run.segments_sent == run.wire.size();
  if (!run.completed && run.reason.empty())
    run.reason = run.final_query && run.final_query->args.size() == 3
                     ? "device state " + std::to_string(run.final_query->args[2])
                     : "no final reply";
  run.steps = drive.steps();
  run.pin_position = drive.pin_position();
  return run;
}

/// The pulses of a streamed run against its wire schedule (device clock from t0): every
/// pulse against its ideal crossing, and each segment's end from its last pulse plus half
/// its interval against the knot end_us.
struct StreamTiming {
  double worst_step_error_us = 0;
  double worst_knot_error_us = 0;
  std::size_t knots = 0;  ///< segments with steps, all measured
  double min_interval_us = 1e18;
};

inline StreamTiming measure_stream(const StreamRun& run) {
  StreamTiming m;
  std::vector<double> t(run.steps.size());
  for (std::size_t i = 0; i < t.size(); ++i) t[i] = run.steps[i].t_us - run.t0_us;
  for (std::size_t i = 1; i < t.size(); ++i) m.min_interval_us = std::min(m.min_interval_us, t[i] - t[i - 1]);
  double start = 0;
  std::size_t n = 0;  // pulses before the segment
  for (const WireSegment& w : run.wire) {
    const double d = static_cast<double>(w.end_us) - start;
    if (w.steps > 0 && n + static_cast<std::size_t>(w.steps) <= t.size()) {
      for (std::int64_t j = 1; j <= w.steps; ++j) {
        const double ideal = start + static_cast<double>(2 * j - 1) * d / static_cast<double>(2 * w.steps);
        m.worst_step_error_us =
            std::max(m.worst_step_error_us, std::abs(t[n + static_cast<std::size_t>(j) - 1] - ideal));
      }
      const double knot = t[n + static_cast<std::size_t>(w.steps) - 1] + 0.5 * d / static_cast<double>(w.steps);
      m.worst_knot_error_us = std::max(m.worst_knot_error_us, std::abs(knot - static_cast<double>(w.end_us)));
      ++m.knots;
    }
    if (w.steps > 0) n += static_cast<std::size_t>(w.steps);
    start = static_cast<double>(w.end_us);
  }
  return m;
}

/// The streamed rig move's contract on any drive (StepperSim, simavr): it completed
/// through more segments than the buffer holds, forward only, the ring filled at least
/// once, all 6000 steps issued, on the pins and reported, every knot within 100 µs.
/// Returns the timing for the drive's own bounds.
inline StreamTiming check_streamed_rig_move(const StreamRun& run) {
  INFO(run.reason);
  REQUIRE(run.completed);
  REQUIRE(run.wire.size() > SWL1_SEGMENT_CAPACITY);
  for (const WireSegment& w : run.wire) REQUIRE(w.steps >= 0);
  CHECK(run.total == 6000);
  CHECK(run.steps.size() == 6000);
  CHECK(run.pin_position == 6000);
  CHECK(run.final_query->args[1] == 6000);
  CHECK(run.full_refusals > 0);  // the buffer did fill: the stream waited for free slots
  const StreamTiming m = measure_stream(run);
  CHECK(m.worst_knot_error_us < 100);
  return m;
}

}  // namespace stepper_scenario
