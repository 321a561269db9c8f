#pragma once
/// @file stepper/link.hpp
/// The last arrow of the data flow: shaper commands → the stepper driver, over
/// any LineTransport (SerialPort on the rig). One call per event of Algorithm 1:
///
///     link.zero();                               // before the move
///     link.start(shaper.first_step_velocity());  // t = 0: the identification step (V)
///     ... shaper.update(t, x) until it locks ...
///     link.send_schedule(shaper.schedule());     // the whole staircase (S ... E)
///
/// Every command waits for its ack (A <seq>); a refusal (N) or a timeout is retried
/// up to `retries` times with the same seq (the device re-acks a repeated seq without
/// re-executing it), then throws std::runtime_error naming the command and the reply.
/// Validation (rates above max_step_rate, a bad geometry) throws std::invalid_argument
/// before anything is sent.
///
/// Latency budget on the rig: the schedule is 7 lines of ≤ 30 bytes; at 115200 baud
/// with per-line acks that is a few ms, well inside T̂1 − t_lock (≈ 0.14 s).

#include <chrono>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <swayless/profile.hpp>
#include <vector>

#include "stepper/protocol.hpp"
#include "stepper/transport.hpp"

namespace swayless::stepper {

struct LinkConfig {
  StepperGeometry geometry;  ///< 400 steps/rev, 40 mm/rev (10 steps/mm)
  DriveLimits limits;
  std::chrono::milliseconds ack_timeout{200};
  int retries = 2;
};

class StepperLink {
 public:
  /// @throws std::invalid_argument naming the bad value.
  StepperLink(LineTransport& transport, const LinkConfig& config = {}) : io_(transport), config_(config) {
    const StepperGeometry& g = config_.geometry;
    if (!std::isfinite(g.steps_per_rev) || !(g.steps_per_rev > 0) || !std::isfinite(g.distance_per_rev) ||
        !(g.distance_per_rev > 0))
      throw std::invalid_argument("StepperLink: steps_per_rev and distance_per_rev must be positive, got " +
                                  std::to_string(g.steps_per_rev) + " and " + std::to_string(g.distance_per_rev));
    if (!std::isfinite(config_.limits.max_step_rate) || !(config_.limits.max_step_rate > 0))
      throw std::invalid_argument("StepperLink: max_step_rate must be positive, got " +
                                  std::to_string(config_.limits.max_step_rate));
    if (config_.retries < 0 || config_.retries > 10)
      throw std::invalid_argument("StepperLink: retries must be in [0, 10], got " + std::to_string(config_.retries));
    if (config_.ack_timeout.count() <= 0)
      throw std::invalid_argument("StepperLink: ack_timeout must be positive, got " +
                                  std::to_string(config_.ack_timeout.count()) + " ms");
  }

  /// Z: stop, clear, position 0.
  void zero() { transact(encode_zero(next_seq())); }
  /// V at `velocity` (length unit/s): the identification step; starts the device clock.
  void start(double velocity) {
    transact(encode_velocity(next_seq(), millisteps_per_s(velocity, config_.geometry, config_.limits)));
  }
  /// X: stop now.
  void stop() { transact(encode_stop(next_seq())); }

  /// The lines send_schedule would send (no I/O; for logs and tests).
  /// @throws std::invalid_argument on a rate above max_step_rate.
  std::vector<std::string> schedule_lines(const Profile<double>& profile, std::uint32_t first_seq) const {
    const std::vector<WireSegment> wire = to_wire_segments(to_step_segments(profile, config_.geometry), config_.limits);
    std::vector<std::string> lines;
    std::int64_t total = 0;
    std::uint32_t seq = first_seq;
    for (const WireSegment& w : wire) {
      lines.push_back(encode_segment(seq++, w.index, w.end_us, w.steps));
      total += w.steps;
    }
    lines.push_back(encode_end(seq, static_cast<std::int64_t>(wire.size()), total));
    return lines;
  }

  /// S … E: the whole schedule (switch times from the step at t = 0).
  /// @return the total step count sent.
  std::int64_t send_schedule(const Profile<double>& profile) {
    const std::vector<std::string> lines = schedule_lines(profile, seq_ + 1);
    seq_ += static_cast<std::uint32_t>(lines.size());
    for (const std::string& l : lines) transact(l);
    const ParseResult end = parse_line(lines.back());
    return end.message.args.at(1);
  }

  /// Q: the device's (t_us, position, state).
  Message query() {
    const std::string line = encode_query(next_seq());
    return transact(line, 'P');
  }

  std::uint32_t last_seq() const noexcept { return seq_; }
  std::size_t retries_used() const noexcept { return retries_used_; }

 private:
  std::uint32_t next_seq() noexcept { return ++seq_; }

  Message transact(const std::string& line, char expect = 'A') {
    const std::uint32_t seq = parse_line(line).message.seq;
    std::string last = "no reply";
    for (int attempt = 0; attempt <= config_.retries; ++attempt) {
      if (attempt > 0) ++retries_used_;
      io_.write_line(line);
      const auto deadline = std::chrono::steady_clock::now() + config_.ack_timeout;
      for (;;) {
        const auto left =
            std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
        if (left.count() <= 0) break;
        const std::optional<std::string> reply = io_.read_line(left);
        if (!reply) break;
        const ParseResult p = parse_line(*reply);
        if (!p.ok()) {
          last = "unreadable reply '" + *reply + "' (" + to_string(p.error) + ")";
          continue;
        }
        if (p.message.command == 'N' && (p.message.seq == seq || p.message.seq == 0)) {
          last = "refused: " + *reply;
          break;  // retry
        }
        if (p.message.seq != seq) continue;  // a late reply to an earlier attempt
        if (p.message.command == expect) return p.message;
        last = "unexpected reply '" + *reply + "'";
      }
    }
    std::string shown = line;
    if (!shown.empty() && shown.back() == '\n') shown.pop_back();
    throw std::runtime_error("StepperLink: '" + shown + "' not acknowledged after " +
                             std::to_string(config_.retries + 1) + " attempts (" + last + ")");
  }

  LineTransport& io_;
  LinkConfig config_;
  std::uint32_t seq_ = 0;
  std::size_t retries_used_ = 0;
};

}  // namespace swayless::stepper
