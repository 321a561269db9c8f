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
///
/// Streaming. A schedule of more segments than the device buffers (a ramped one:
/// to_step_segments of a RampedProfile) is streamed: send_schedule sends the first
/// stream_lead segments and E (which announces the whole count and total), and pump()
/// sends the rest while the schedule runs, as the device frees the slots of finished
/// segments (a refusal "N <seq> FULL" only means "later": pump stops and resends that
/// line at its next call). Call pump() at every heartbeat: the device stops the trolley
/// with its deceleration ramp (state 5, underrun) rather than run into a segment it
/// has not been sent in time.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <iterator>
#include <optional>
#include <stdexcept>
#include <string>
#include <swayless/common/validate.hpp>
#include <swayless/design/profile.hpp>
#include <swayless/design/ramped_profile.hpp>
#include <swayless/design/stepper_schedule.hpp>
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
  /// A streamed schedule's segments sent before its E (at most limits.max_segments are): E
  /// must reach the device before the schedule leaves the V it takes over from, so the
  /// fewer lines the better, but the device enters a segment only once the ones after it
  /// reach its stopping distance (pump() sends the rest right after E).
  std::size_t stream_lead = 12;
};

/// A V line's rate from a moment of the device clock (µs from the step) on.
struct RateKnot {
  std::int64_t t_us = 0;
  std::int64_t millisteps_per_s = 0;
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
    swayless::validate::count_in_range(who, "stream_lead", static_cast<long long>(config_.stream_lead), 1,
                                       static_cast<long long>(max_streamed_segments));
  }

  /// Z: stop, clear, position 0. Also restarts the numbering at 1 once every seq is used.
  void zero() {
    pending_.clear();
    if (seq_ == UINT32_MAX) seq_ = 0;  // the device accepts Z with any seq and takes it as its new base
    transact(encode_zero(next_seq()));
  }
  /// V at `velocity` (length unit/s): the identification step; starts the device clock.
  void start(double velocity) { set_rate(millisteps_per_s(velocity, config_.geometry, config_.limits)); }
  /// V at `millisteps_per_s`: a later V continues from the reference where it is (a host
  /// ramps the first step up by a few of them, see crane_driver/full_chain.hpp).
  /// @throws std::invalid_argument if the rate exceeds max_step_rate.
  void set_rate(std::int64_t millisteps_per_s) {
    if (std::abs(millisteps_per_s) > config_.limits.max_millisteps_per_s())
      throw std::invalid_argument(
          "StepperLink: V at " + std::to_string(millisteps_per_s) +
          " millisteps/s, above max_step_rate = " + std::to_string(config_.limits.max_step_rate));
    pending_.clear();
    transact(encode_velocity(next_seq(), millisteps_per_s));
  }
  /// The first step (`velocity`, length unit/s) as V lines: one at t = 0, or, ramped over
  /// first_ramp_time > 0 (a declared drive acceleration; the later changes over ramp_time),
  /// one per segment of its ramp as to_step_segments(RampedProfile) cuts it, then the
  /// level. Sent each at its time (its '\n' at the device then: set_rate), the V lines'
  /// reference reaches the integer position at the ramp's end that any ramped schedule
  /// has there, so such a schedule's E takes over within a step.
  /// @throws std::invalid_argument on a rate above max_step_rate or a bad time.
  std::vector<RateKnot> first_step_rates(double velocity, double ramp_time = 0, double first_ramp_time = 0) const {
    const std::int64_t level = millisteps_per_s(velocity, config_.geometry, config_.limits);
    if (!(first_ramp_time > 0)) return {{0, level}};
    swayless::validate::positive("StepperLink", "ramp_time", ramp_time);
    // the first step alone, long enough that only its ramp up matters
    const double far = first_ramp_time + 1.0;
    const std::vector<WireSegment> cut = to_wire_segments(
        to_step_segments(RampedProfile<double>(Profile<double>({far}, {velocity}), ramp_time, first_ramp_time),
                         config_.geometry),
        config_.limits, true);
    const std::int64_t ramp_end = std::llround(first_ramp_time * 1e6);
    std::vector<RateKnot> out;
    std::int64_t start = 0;
    for (const WireSegment& w : cut) {
      if (start >= ramp_end) break;
      out.push_back({start, std::llround(static_cast<double>(w.steps) * 1e9 / static_cast<double>(w.end_us - start))});
      start = w.end_us;
    }
    out.push_back({start, level});
    return out;
  }

  /// X: stop now (and send no more of a streamed schedule).
  void stop() {
    pending_.clear();
    transact(encode_stop(next_seq()));
  }

  /// The lines send_schedule would send (no I/O; for logs and tests), numbered from first_seq:
  /// S … E, or for a streamed schedule the first stream_lead S, E, then the other S.
  /// @throws std::invalid_argument on a rate above max_step_rate, or if first_seq is 0 or
  ///         the lines' seqs would pass 4294967295.
  std::vector<std::string> schedule_lines(const Profile<double>& profile, std::uint32_t first_seq) const {
    return schedule_lines(to_step_segments(profile, config_.geometry), first_seq);
  }
  std::vector<std::string> schedule_lines(const std::vector<StepSegment>& segments, std::uint32_t first_seq) const {
    const std::vector<WireSegment> wire = to_wire_segments(segments, config_.limits, true);
    if (first_seq == 0 || UINT32_MAX - first_seq < wire.size())
      throw std::invalid_argument("StepperLink: " + std::to_string(wire.size() + 1) +
                                  " schedule lines cannot be numbered from seq " + std::to_string(first_seq) +
                                  " (1 … 4294967295); call zero() to restart the numbering");
    const std::size_t before_end = wire.size() > config_.limits.max_segments
                                       ? std::min(config_.stream_lead, config_.limits.max_segments)
                                       : wire.size();
    std::vector<std::string> lines;
    std::int64_t total = 0;
    for (const WireSegment& w : wire) total += w.steps;
    std::uint32_t seq = first_seq;
    for (std::size_t i = 0; i < wire.size(); ++i) {
      if (i == before_end) lines.push_back(encode_end(seq++, static_cast<std::int64_t>(wire.size()), total));
      lines.push_back(encode_segment(seq++, wire[i].index, wire[i].end_us, wire[i].steps));
    }
    if (before_end == wire.size()) lines.push_back(encode_end(seq, static_cast<std::int64_t>(wire.size()), total));
    return lines;
  }

  /// S … E: the whole schedule (switch times from the step at t = 0).
  /// @return the total step count sent.
  std::int64_t send_schedule(const Profile<double>& profile) {
    return send_schedule(to_step_segments(profile, config_.geometry));
  }
  /// A ramped schedule, cut into constant-rate segments (more than the device buffers:
  /// streamed, see the file comment).
  std::int64_t send_schedule(const RampedProfile<double>& profile, const RampSegmentation& cut = {}) {
    return send_schedule(ramp_segments(profile, cut));
  }
  /// The segments send_schedule(RampedProfile) sends: `cut`, or if that gives more than
  /// stream_lead segments but no more than the buffer holds (all of them would have to
  /// go before E, several times the lead's transmission time, while the schedule must
  /// take over before its first switch), cut finer (max_rate_change and max_duration
  /// halved, up to 8 times) until it is streamed.
  std::vector<StepSegment> ramp_segments(const RampedProfile<double>& profile, RampSegmentation cut = {}) const {
    std::vector<StepSegment> segments = to_step_segments(profile, config_.geometry, cut);
    for (int k = 0; k < 8 && segments.size() > config_.stream_lead && segments.size() <= config_.limits.max_segments;
         ++k) {
      cut.max_rate_change /= 2;
      cut.max_duration /= 2;
      segments = to_step_segments(profile, config_.geometry, cut);
    }
    return segments;
  }
  /// Step segments: S … E, or for more than limits.max_segments the first stream_lead S,
  /// E, and as many more as the device takes now (pump() sends the rest).
  /// @return the total step count (E's).
  std::int64_t send_schedule(const std::vector<StepSegment>& segments) {
    if (seq_ == UINT32_MAX) throw_exhausted();
    std::vector<std::string> lines = schedule_lines(segments, seq_ + 1);
    seq_ += static_cast<std::uint32_t>(lines.size());
    pending_.clear();
    std::int64_t total = 0;
    std::size_t i = 0;
    for (; i < lines.size(); ++i) {
      transact(lines[i]);
      if (lines[i][0] == 'E') {
        total = parse_line(lines[i]).message.args.at(1);
        ++i;
        break;
      }
    }
    pending_.assign(std::make_move_iterator(lines.begin() + static_cast<std::ptrdiff_t>(i)),
                    std::make_move_iterator(lines.end()));
    pending_next_ = 0;
    pump();
    return total;
  }

  /// Sends the streamed schedule's next segments while the device has free slots.
  /// @return the segments still to send (0: the whole schedule is on the device).
  /// @throws std::runtime_error as any command (then the rest is dropped: the device
  ///         stops on its own at the last segment it has).
  std::size_t pump() {
    while (pending_next_ < pending_.size()) {
      bool accepted = false;
      try {
        accepted = transact(pending_[pending_next_], 'A', "FULL").has_value();
      } catch (const std::runtime_error&) {
        pending_.clear();
        pending_next_ = 0;
        throw;
      }
      if (!accepted) break;  // no free slot yet
      ++pending_next_;
      ++streamed_;
    }
    if (pending_next_ >= pending_.size()) {
      pending_.clear();
      pending_next_ = 0;
    }
    return pending_.size() - pending_next_;
  }
  /// Segments of a streamed schedule still to send.
  std::size_t pending_segments() const noexcept { return pending_.size() - pending_next_; }
  /// Segments sent by pump() (after E) since this link was made.
  std::size_t segments_streamed() const noexcept { return streamed_; }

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

  Message transact(const std::string& line, char expect = 'A') { return *transact(line, expect, nullptr); }

  /// As transact, but a refusal for `later` (e.g. FULL) returns nullopt at once.
  std::optional<Message> transact(const std::string& line, char expect, const char* later) {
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
        if (later && p.message.command == 'N' && p.message.seq == seq && p.message.reason == later) return std::nullopt;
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
  std::vector<std::string> pending_;  ///< a streamed schedule's S lines after E, numbered
  std::size_t pending_next_ = 0;
  std::size_t streamed_ = 0;
};

}  // namespace swayless::stepper
