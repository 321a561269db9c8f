#pragma once
/// @file stepper/stepper_sim.hpp
/// A simulated stepper drive on the other end of a serial line, in simulated time:
/// SimulatedDrive is the wire (a LineTransport for StepperLink: 8N1 byte times, optional
/// corrupted and dropped bytes in both directions, ack timeouts counted in simulated
/// time) and StepperSim runs the firmware's own C core (firmware/swl1_device.c) on it,
/// ticked every 25 µs like the ATmega328P's Timer1 (and, like its interrupt, calling
/// swl1_tick only when swl1_tick_due, for the tick six ahead, whose pulse goes out then). The simavr harness
/// (firmware/simavr_drive.hpp) puts the real firmware image behind the same wire.
///
///     StepperSim drive;
///     StepperLink link(drive, config);
///     link.zero(); link.start(60.0);          // the device clock starts at V's '\n'
///     drive.advance_to(drive.now_us() + 6e5); // simulated time passes; pulses are logged
///     link.send_schedule(profile);
///     drive.steps();                          // every STEP pulse: its time and direction

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <deque>
#include <optional>
#include <random>
#include <string>
#include <string_view>
#include <vector>

#include "stepper/firmware/swl1_device.h"
#include "stepper/transport.hpp"

namespace swayless::stepper {

/// One STEP pulse: when (µs of simulated time) and which way (+1 / −1, from the DIR pin).
struct StepEvent {
  double t_us = 0;
  int direction = 1;
};

/// Byte errors on the wire, each byte independently.
struct WireNoise {
  double corrupt = 0;  ///< probability that a byte has one bit flipped
  double drop = 0;     ///< probability that a byte is lost
  std::uint64_t seed = 1;
};

/// The wire and the logs; a backend runs the device (run_until) and reports bytes and pulses.
class SimulatedDrive : public LineTransport {
 public:
  explicit SimulatedDrive(double baud = 115200) : byte_us_(10e6 / baud) {}

  void set_noise(const WireNoise& noise) {
    noise_ = noise;
    rng_.seed(noise.seed);
  }
  /// How long read_line waits (simulated time) for the reply to the last line written.
  /// StepperLink measures its ack_timeout on the wall clock; give it a long one and the
  /// wait here, and the run does not depend on how fast the simulation runs.
  void set_reply_wait(std::chrono::microseconds wait) { reply_wait_us_ = static_cast<double>(wait.count()); }

  /// The host writes a line: its bytes leave back to back at the baud rate.
  void write_line(std::string_view line) override {
    double t = std::max(now_us(), host_wire_free_us_);
    for (char c : line) {
      t += byte_us_;
      std::uint8_t b = carry(static_cast<std::uint8_t>(c), true);
      if (!pass(b)) continue;
      to_device_.push_back({b, t});
    }
    host_wire_free_us_ = t;
    reply_deadline_us_ = now_us() + reply_wait_us_;
  }

  /// The next reply line, or nullopt once the reply wait (from the last write) or `timeout`
  /// has passed in simulated time.
  std::optional<std::string> read_line(std::chrono::milliseconds timeout) override {
    const double deadline = std::min(now_us() + 1e3 * static_cast<double>(timeout.count()), reply_deadline_us_);
    while (replies_.empty() && now_us() < deadline) run_until(std::min(deadline, now_us() + 100));
    if (replies_.empty()) return std::nullopt;
    std::string r = std::move(replies_.front());
    replies_.pop_front();
    return r;
  }

  /// Runs the device until simulated time t_us.
  void advance_to(double t_us) {
    if (t_us > now_us()) run_until(t_us);
  }
  virtual double now_us() const = 0;

  const std::vector<StepEvent>& steps() const noexcept { return steps_; }
  /// Net steps on the pins (Σ direction).
  std::int64_t pin_position() const noexcept { return pin_position_; }
  /// When the device received the last '\n' (µs of simulated time; −1: none yet).
  double last_newline_us() const noexcept { return last_newline_us_; }
  /// When the device began sending the last complete reply line (after it executed the line).
  double last_reply_start_us() const noexcept { return last_reply_start_us_; }
  double byte_us() const noexcept { return byte_us_; }

 protected:
  struct TimedByte {
    std::uint8_t byte;
    double t_us;  ///< earliest arrival
  };
  /// The backend: run until t_us, taking bytes from to_device_ no earlier than their
  /// t_us, and calling device_received / device_sent / device_stepped.
  virtual void run_until(double t_us) = 0;

  void device_received(std::uint8_t byte, double t_us) {
    if (byte == '\n') last_newline_us_ = t_us;
  }
  /// A byte the device sent, arriving at the host at t_us.
  void device_sent(std::uint8_t byte, double t_us) {
    if (partial_.empty()) reply_start_us_ = t_us;
    byte = carry(byte, false);
    if (!pass(byte)) return;
    if (byte == '\n') {
      last_reply_start_us_ = reply_start_us_;
      while (!partial_.empty() && partial_.back() == '\r') partial_.pop_back();
      replies_.push_back(std::move(partial_));
      partial_.clear();
    } else if (partial_.size() < 1000) {
      partial_ += static_cast<char>(byte);
    }
  }
  void device_stepped(double t_us, int direction) {
    steps_.push_back({t_us, direction});
    pin_position_ += direction;
  }

  /// The medium every byte crosses (host → device if to_device), before the wire's
  /// noise: here none; PtyStepperSim (pty_tunnel.hpp) sends it through a pseudo-terminal.
  virtual std::uint8_t carry(std::uint8_t byte, bool /*to_device*/) { return byte; }

  std::deque<TimedByte> to_device_;

 private:
  /// Applies the noise; false if the byte is lost.
  bool pass(std::uint8_t& b) {
    if (noise_.drop <= 0 && noise_.corrupt <= 0) return true;
    std::uniform_real_distribution<double> u(0, 1);
    const double x = u(rng_);
    if (x < noise_.drop) return false;
    if (x < noise_.drop + noise_.corrupt)
      b = static_cast<std::uint8_t>(b ^ (1u << std::uniform_int_distribution<int>(0, 7)(rng_)));
    return true;
  }

  double byte_us_;
  double reply_wait_us_ = 200e3;
  double reply_deadline_us_ = 0;
  double host_wire_free_us_ = 0;
  double last_newline_us_ = -1;
  double reply_start_us_ = -1, last_reply_start_us_ = -1;
  WireNoise noise_;
  std::mt19937_64 rng_{1};
  std::deque<std::string> replies_;
  std::string partial_;
  std::vector<StepEvent> steps_;
  std::int64_t pin_position_ = 0;
};

/// The firmware's C core in-process: Timer1's 25 µs tick, a UART receiving a byte per
/// byte time, the replies sent back at the baud rate.
class StepperSim : public SimulatedDrive {
 public:
  static constexpr std::uint32_t tick_us = 25;  ///< as main_avr.c

  /// @param limits the core's (swl1_default_limits() if null)
  explicit StepperSim(const swl1_limits* limits = nullptr, double baud = 115200) : SimulatedDrive(baud) {
    const swl1_limits l = limits ? *limits : swl1_default_limits();
    ok_ = swl1_init(&device_, &l) == 0;
  }
  bool ok() const noexcept { return ok_; }
  double now_us() const override { return static_cast<double>(now_); }
  /// Every change of the reference's velocity (swl1_reference_rate) with its time: the
  /// motion of a trolley that follows the reference smoothly (a plant model's input).
  struct RateChange {
    double t_us = 0;
    double steps_per_s = 0;
  };
  const std::vector<RateChange>& rate_changes() const noexcept { return rate_changes_; }
  const swl1_device& device() const noexcept { return device_; }

 protected:
  void run_until(double t_us) override {
    while (static_cast<double>(now_) < t_us) {
      // the next event: a tick, a byte arriving; time advances in whole µs
      std::uint64_t next = (now_ / tick_us + 1) * tick_us;
      if (!to_device_.empty())
        next = std::min<std::uint64_t>(next, std::max<std::uint64_t>(now_ + 1, arrival(to_device_.front())));
      if (!tx_.empty()) next = std::min<std::uint64_t>(next, std::max<std::uint64_t>(now_ + 1, arrival_tx()));
      now_ = std::min<std::uint64_t>(next, static_cast<std::uint64_t>(std::ceil(t_us)));
      const std::uint32_t now32 = static_cast<std::uint32_t>(now_);
      while (!to_device_.empty() && arrival(to_device_.front()) <= now_) {
        const std::uint8_t b = to_device_.front().byte;
        to_device_.pop_front();
        device_received(b, static_cast<double>(now_));
        char reply[SWL1_MAX_REPLY];
        const std::size_t n = swl1_receive_byte(&device_, b, now32, reply);
        double t = std::max(static_cast<double>(now_), tx_free_us_);
        for (std::size_t i = 0; i < n; ++i) tx_.push_back({static_cast<std::uint8_t>(reply[i]), t += byte_us()});
        tx_free_us_ = t;
        note_rate();
      }
      while (!tx_.empty() && arrival_tx() <= now_) {
        device_sent(tx_.front().byte, tx_.front().t_us);
        tx_.pop_front();
      }
      if (now_ % tick_us == 0) {  // as main_avr.c's interrupt
        if (step_pending_ && now_ >= step_at_) {
          device_stepped(static_cast<double>(now_), dir_negative_ ? -1 : 1);
          step_pending_ = false;
        }
        if (!step_pending_) dir_negative_ = dir_decided_;
        const std::uint32_t t = now32 + lookahead_ticks * tick_us + tick_us / 2;
        if (swl1_tick_due(&device_, t)) {
          const std::uint8_t out = swl1_tick(&device_, t);
          dir_decided_ = (out & SWL1_DIR_NEGATIVE) != 0;
          if (out & SWL1_STEP) {
            step_pending_ = true;
            step_at_ = now_ + lookahead_ticks * tick_us;
          }
        }
        note_rate();
      }
    }
  }

 private:
  static std::uint64_t arrival(const TimedByte& b) { return static_cast<std::uint64_t>(std::ceil(b.t_us)); }
  std::uint64_t arrival_tx() const { return static_cast<std::uint64_t>(std::ceil(tx_.front().t_us)); }
  /// Logs a change of the reference's velocity at the time it happened: its `since`
  /// (a knot, V's start) if that is after the previous check, else now.
  void note_rate() {
    std::uint32_t since = 0;
    const std::uint32_t now32 = static_cast<std::uint32_t>(now_);
    const double r = 1e-3 * static_cast<double>(swl1_reference_rate(&device_, now32, &since));
    if (rate_changes_.empty() ? r != 0 : r != rate_changes_.back().steps_per_s) {
      const double at = static_cast<double>(static_cast<std::uint32_t>(device_.clock_start + since));
      rate_changes_.push_back({std::clamp(at, last_note_us_, static_cast<double>(now_)), r});
    }
    last_note_us_ = static_cast<double>(now_);
  }

  swl1_device device_{};
  bool ok_ = false;
  std::uint64_t now_ = 0;
  static constexpr std::uint32_t lookahead_ticks = 6;  ///< as main_avr.c
  bool step_pending_ = false, dir_negative_ = false, dir_decided_ = false;
  std::uint64_t step_at_ = 0;
  std::deque<TimedByte> tx_;
  double tx_free_us_ = 0;
  std::vector<RateChange> rate_changes_;
  double last_note_us_ = 0;
};

}  // namespace swayless::stepper
