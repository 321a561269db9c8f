// The firmware image itself (SWL1_FIRMWARE_ELF, built by avr-gcc) under simavr, driven by
// the host's StepperLink: the rig's move pulse by pulse against the schedule swayless
// computed, the watchdog's stop when the host falls silent, and 1 % of the serial bytes
// corrupted or dropped; the rig's move ramped at 800 mm/s², streamed through the 32-slot
// ring, an underrun and the watchdog mid-stream.
#include <catch2/catch.hpp>
#include <cstdint>
#include <cstdio>

#include "stepper/firmware/drive_scenarios.hpp"
#include "stepper/firmware/simavr_drive.hpp"

using stepper_simavr::AvrDrive;
using swayless::stepper::StepEvent;

namespace {
constexpr double tick_us = 25;  // main_avr.c's Timer1 period
}

TEST_CASE("firmware under simavr: the rig's move", "[stepper][firmware][simavr][rig]") {
  AvrDrive drive(SWL1_FIRMWARE_ELF);
  const stepper_scenario::RigRun run = stepper_scenario::run_rig(drive);
  INFO(run.reason);
  REQUIRE(run.completed);
  const stepper_scenario::Timing m = stepper_scenario::measure(run);
  std::printf("simavr rig: %zu steps (pins %lld, device %lld), worst pulse error %.1f us, switch errors [", m.steps,
              static_cast<long long>(run.pin_position), static_cast<long long>(run.final_query->args[1]),
              m.worst_step_error_us);
  for (double e : m.switch_error_us) std::printf(" %.1f", e);
  std::printf(" ] us (worst %.1f), segment rates [", m.worst_switch_error_us);
  for (std::size_t k = 0; k < m.segment_rate.size(); ++k) std::printf(" %.2f/%.2f", m.segment_rate[k], m.wire_rate[k]);
  std::printf(
      " ] steps/s (pins/wire), min interval %.1f us; V handled %.1f us after its newline; tick ISR: "
      "longest %llu cycles, %.1f %% of the CPU\n",
      m.min_interval_us, m.v_latency_us, static_cast<unsigned long long>(drive.longest_tick_cycles()),
      100 * drive.tick_load());
  CHECK(m.steps == 6000);
  CHECK(run.pin_position == 6000);
  CHECK(run.final_query->args[1] == 6000);
  REQUIRE(m.switch_error_us.size() == 5);
  CHECK(m.worst_switch_error_us < 100);
  CHECK(m.worst_step_error_us < 100);
  for (std::size_t k = 0; k < m.segment_rate.size(); ++k)
    CHECK(m.segment_rate[k] == Approx(m.wire_rate[k]).epsilon(1e-3));
  CHECK(m.min_interval_us >= 1e6 / 2400.0 * (1 - 1e-3) - tick_us);
}

TEST_CASE("firmware under simavr: the watchdog stops a silent host's move", "[stepper][firmware][simavr][watchdog]") {
  AvrDrive drive(SWL1_FIRMWARE_ELF);
  stepper_scenario::RigOptions o;
  o.silent_after_s = 1.1;  // in segment 1, at 1800 steps/s
  o.end_s = 2.0;
  const stepper_scenario::RigRun run = stepper_scenario::run_rig(drive, o);
  REQUIRE(run.final_query);
  REQUIRE(!run.steps.empty());
  const stepper_scenario::WatchdogStop w = stepper_scenario::watchdog_stop(run);
  std::printf(
      "simavr watchdog: last line at %.1f ms, last step %.1f ms later (bound 200 + %.1f ms), %zu steps on "
      "the ramp (v^2/2a = %.1f), state %lld, position %lld = pins %lld\n",
      (run.last_frame_us - run.t0_us) * 1e-3, w.stop_us * 1e-3, w.rate / w.decel * 1e3, w.ramp_steps,
      w.expected_ramp_steps, static_cast<long long>(run.final_query->args[2]),
      static_cast<long long>(run.final_query->args[1]), static_cast<long long>(run.pin_position));
  CHECK(run.final_query->args[2] == 4);
  CHECK(run.final_query->args[1] == run.pin_position);
  CHECK(w.stop_us > 200e3);
  CHECK(w.stop_us <= w.bound_us + 1e3);
  CHECK(std::abs(static_cast<double>(w.ramp_steps) - w.expected_ramp_steps) <= 2);
}

TEST_CASE("firmware under simavr: 1 % of the serial bytes corrupted or dropped",
          "[stepper][firmware][simavr][corrupt]") {
  const int seeds = 3;  // ~7 s of simavr each
  int completed = 0, stopped = 0;
  for (int seed = 1; seed <= seeds; ++seed) {
    AvrDrive drive(SWL1_FIRMWARE_ELF);
    drive.set_noise({0.005, 0.005, static_cast<std::uint64_t>(seed)});
    const stepper_scenario::RigRun run = stepper_scenario::run_rig(drive);
    INFO("seed " << seed << ": " << run.reason);
    REQUIRE(!run.steps.empty());
    CHECK(run.steps.back().t_us < drive.now_us() - 300e3);  // at rest
    if (run.completed) {
      ++completed;
      CHECK(run.pin_position == 6000);  // no step lost
      CHECK(run.steps.size() == 6000);
    } else {
      ++stopped;
      CHECK(!run.reason.empty());
      if (run.final_query) CHECK(run.final_query->args[1] == run.pin_position);
    }
    std::printf("simavr 1%% byte errors, seed %d: %s, %lld steps, %d heartbeats missed\n", seed,
                run.completed ? "completed" : run.reason.c_str(), static_cast<long long>(run.pin_position),
                run.missed_heartbeats);
    CHECK(stepper_scenario::measure(run).min_interval_us >= 1e6 / 3000.0 - tick_us);
  }
  std::printf("simavr with 1%% byte errors: %d of %d runs completed, %d stopped at rest with a reason\n", completed,
              seeds, stopped);
}

TEST_CASE("firmware under simavr: a streamed ramped schedule", "[stepper][firmware][simavr][stream]") {
  // The rig's move ramped at 800 mm/s²: 50 segments through the 32-slot ring, sent while it
  // runs; every pulse and every knot against the schedule swayless computed.
  AvrDrive drive(SWL1_FIRMWARE_ELF);
  const stepper_scenario::StreamRun run = stepper_scenario::run_streamed_rig(drive);
  INFO(run.reason);
  const stepper_scenario::StreamTiming m = stepper_scenario::check_streamed_rig_move(run);
  std::printf(
      "simavr streamed 800 mm/s^2: %zu segments (buffer %d), %zu pulses (pins %lld, device %lld), %zu FULL, worst "
      "pulse error %.1f us, worst knot error %.1f us over %zu knots, min interval %.1f us; tick ISR longest %llu "
      "cycles\n",
      run.wire.size(), SWL1_SEGMENT_CAPACITY, run.steps.size(), static_cast<long long>(run.pin_position),
      static_cast<long long>(run.final_query->args[1]), run.full_refusals, m.worst_step_error_us, m.worst_knot_error_us,
      m.knots, m.min_interval_us, static_cast<unsigned long long>(drive.longest_tick_cycles()));
  CHECK(m.knots == run.wire.size() - 1);  // all but the leading segment without steps
  CHECK(m.worst_step_error_us < 100);
  CHECK(m.min_interval_us >= 1e6 / 2400.0 * (1 - 1e-3) - tick_us);
}

TEST_CASE("firmware under simavr: an underrun stops at rest; the watchdog still stops a silent host",
          "[stepper][firmware][simavr][underrun]") {
  {
    AvrDrive drive(SWL1_FIRMWARE_ELF);
    stepper_scenario::StreamOptions o;
    o.stop_pumping_s = 0;  // only what send_schedule sent
    o.end_s = 3.5;
    const stepper_scenario::StreamRun run = stepper_scenario::run_streamed_rig(drive, o);
    REQUIRE(run.final_query);
    REQUIRE(!run.steps.empty());
    std::printf("simavr underrun: %zu of %zu segments sent (%lld steps), state %lld at %lld = pins %lld\n",
                run.segments_sent, run.wire.size(), static_cast<long long>(run.sent_steps),
                static_cast<long long>(run.final_query->args[2]), static_cast<long long>(run.final_query->args[1]),
                static_cast<long long>(run.pin_position));
    CHECK(run.final_query->args[2] == SWL1_STATE_UNDERRUN);
    CHECK(run.final_query->args[1] == run.pin_position);
    CHECK(run.segments_sent < run.wire.size());
    CHECK(run.pin_position <= run.sent_steps);
    CHECK(run.steps.back().t_us < drive.now_us() - 0.5e6);  // at rest
  }
  {
    AvrDrive drive(SWL1_FIRMWARE_ELF);
    stepper_scenario::StreamOptions o;
    o.silent_after_s = 1.3;
    o.end_s = 2.2;
    const stepper_scenario::StreamRun run = stepper_scenario::run_streamed_rig(drive, o);
    REQUIRE(run.final_query);
    REQUIRE(!run.steps.empty());
    const double stop_ms = (run.steps.back().t_us - run.last_frame_us) * 1e-3;
    std::printf("simavr streamed, silent host: last step %.1f ms after the last line, state %lld\n", stop_ms,
                static_cast<long long>(run.final_query->args[2]));
    CHECK(run.final_query->args[2] == SWL1_STATE_WATCHDOG);
    CHECK(run.final_query->args[1] == run.pin_position);
    CHECK(run.pin_position <= run.sent_steps);
    CHECK(stop_ms > 200);
    CHECK(stop_ms <= 200 + 2400.0 / 10000 * 1e3 + 1);
  }
}
