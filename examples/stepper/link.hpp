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
/// up to `retries` times with the same line (the device re-acks a byte-identical retry
/// of the line it executed last without executing it again), then throws
/// std::runtime_error naming the command and the reply. Sequence numbers start at 1
/// and increase; the device refuses V, S and E whose seq is not newer than the last it
/// executed (N <seq> SEQ), so a session (a new StepperLink) must begin with zero(): Z is
/// accepted with any seq and restarts the device's numbering. Validation (rates above
/// max_step_rate, a bad geometry or limit) throws std::invalid_argument before anything
/// is sent.
///
/// The firmware (stepper/firmware/) runs a watchdog: during a move, 200 ms without
/// a valid line brings the trolley to rest (query() then reports state 4). The host
/// must therefore send a heartbeat, query(), at least every ~50 ms while the trolley
/// moves, and an attempt must time out well inside 200 ms: ack_timeout defaults to
/// 50 ms (with 2 retries a lost reply costs ≤ 150 ms).
///
/// Latency budget on the rig: the schedule is 7 lines of ≤ 30 bytes; at 115200 baud
/// with per-line acks that is a few ms, well inside T̂1 − t_lock (≈ 0.14 s).

#include <chrono>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <swayless/profile.hpp>
#include <swayless/stepper_schedule.hpp>
#include <swayless/validate.hpp>
#include <vector>

#include "stepper/protocol.hpp"
#include "stepper/transport.hpp"

namespace swayless::stepper {

struct LinkConfig {
  StepperGeometry geometry;  ///< 400 steps/rev, 40 mm/rev (10 steps/mm)
  DriveLimits limits;
  /// per attempt; < 200 ms / (retries + 1) so that retries never trip the device's watchdog
  std::chrono::milliseconds ack_timeout{50};
  int retries = 2;
};

class StepperLink {
 public:
  /// @throws std::invalid_argument naming the bad value.
  StepperLink(LineTransport& transport, const LinkConfig& config = {}) : io_(transport), config_(config) {
    constexpr const char* who = "StepperLink";
    // start() converts with the geometry before send_schedule's to_step_segments would check it.
    swayless::validate::stepper_geometry(who, config_.geometry);
    validate(config_.limits, who);
    swayless::validate::count_in_range(who, "retries", config_.retries, 0, 10);
    swayless::validate::positive(who, "ack_timeout (ms)", static_cast<double>(config_.ack_timeout.count()));
  }

  /// Z: stop, clear, position 0. Also restarts the numbering at 1 once every seq is used.
  void zero() {
    if (seq_ == UINT32_MAX) seq_ = 0;  // the device accepts Z with any seq and takes it as its new base
    transact(encode_zero(next_seq()));
  }
  /// V at `velocity` (length unit/s): the identification step; starts the device clock.
  void start(double velocity) {
    transact(encode_velocity(next_seq(), millisteps_per_s(velocity, config_.geometry, config_.limits)));
  }
  /// X: stop now.
  void stop() { transact(encode_stop(next_seq())); }

  /// The lines send_schedule would send (no I/O; for logs and tests), numbered from first_seq.
  /// @throws std::invalid_argument on a rate above max_step_rate, or if first_seq is 0 or
  ///         the lines' seqs would pass 4294967295.
  std::vector<std::string> schedule_lines(const Profile<double>& profile, std::uint32_t first_seq) const {
    const std::vector<WireSegment> wire = to_wire_segments(to_step_segments(profile, config_.geometry), config_.limits);
    if (first_seq == 0 || UINT32_MAX - first_seq < wire.size())
      throw std::invalid_argument("StepperLink: " + std::to_string(wire.size() + 1) +
                                  " schedule lines cannot be numbered from seq " + std::to_string(first_seq) +
                                  " (1 … 4294967295); call zero() to restart the numbering");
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
    if (seq_ == UINT32_MAX) throw_exhausted();
    const std::vector<std::string> lines = schedule_lines(profile, seq_ + 1);
    seq_ += static_cast<std::uint32_t>(lines.size());
    for (const std::string& l : lines) transact(l);
    const ParseResult end = parse_line(lines.back());
    return end.message.args.at(1);
  }

  /// Q: the device's (t_us, position, state). Also the heartbeat of a move (file comment).
  Message query() {
    const std::string line = encode_query(next_seq());
    return transact(line, 'P');
  }

  std::uint32_t last_seq() const noexcept { return seq_; }
  std::size_t retries_used() const noexcept { return retries_used_; }

 private:
  std::uint32_t next_seq() {
    if (seq_ == UINT32_MAX) throw_exhausted();
    return ++seq_;
  }
  [[noreturn]] static void throw_exhausted() {
    throw std::runtime_error("StepperLink: sequence numbers exhausted at 4294967295; call zero() to restart them");
  }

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
