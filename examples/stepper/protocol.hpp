#pragma once
/// @file stepper/protocol.hpp
/// The line protocol between the host (the shaper) and a microcontroller stepper
/// driver, without any I/O: encoder, parser, schedule conversion, and a reference
/// receiver (the device's logic, used by the tests and as the firmware's spec).
///
/// Protocol "SWL1" (see README.md). ASCII lines, '\n'-terminated ('\r' ignored),
/// at most 80 characters:
///
///     <body>*<XX>\n        XX = XOR of the bytes of <body>, two upper-case hex digits
///     <body> = <letter> <seq> [<arg> ...]   single spaces, decimal integers
///
/// Host → device (seq: 1 … 4294967295, increasing; a repeated seq is re-acked, not re-executed)
///     Z <seq>                         stop, clear the schedule, position := 0, clock stopped
///     V <seq> <millisteps_per_s>      step at this signed rate from now; the first V after Z
///                                     starts the clock (t = 0: the shaper's step)
///     S <seq> <index> <end_us> <steps> schedule segment `index` (0, 1, … consecutive): `steps`
///                                     signed steps evenly from the previous segment's end (t = 0
///                                     for index 0) to end_us after the clock start
///     E <seq> <count> <total_steps>   end of schedule: check, then follow it; stop after the last
///     X <seq>                         stop now, keep the position
///     Q <seq>                         query
/// Device → host
///     A <seq>                         done
///     N <seq> <reason>                refused: CHECKSUM SYNTAX RANGE ORDER COUNT FULL STATE
///     P <seq> <t_us> <position> <state>  reply to Q (state: 0 idle, 1 velocity, 2 schedule, 3 done)
///
/// The device follows a position *reference*: under V, r(t) = rate·t; once segments
/// are known, r is the piecewise-linear interpolation of the knots (end_us_k,
/// Σ_{j≤k} steps_j), so a schedule sent while segment 0 is already running (the
/// shaper only knows T̂ at the lock) takes over without a jump of more than a
/// fraction of a step, and the position at each switch is an exact integer: no
/// step is lost (swayless::to_step_segments rounds the cumulative position).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <swayless/profile.hpp>
#include <vector>

namespace swayless::stepper {

inline constexpr std::size_t max_line_length = 80;

/// XOR of the bytes (the NMEA checksum).
inline std::uint8_t checksum(std::string_view body) noexcept {
  std::uint8_t x = 0;
  for (char c : body) x ^= static_cast<std::uint8_t>(c);
  return x;
}

/// body → "body*XX\n".
inline std::string frame_line(std::string_view body) {
  static const char hex[] = "0123456789ABCDEF";
  const std::uint8_t c = checksum(body);
  std::string line(body);
  line += '*';
  line += hex[c >> 4];
  line += hex[c & 15];
  line += '\n';
  return line;
}

enum class ParseError {
  none,
  too_long,
  no_checksum,   ///< no "*XX" at the end
  bad_checksum,  ///< XX does not match the body
  syntax,        ///< not "<letter> <seq> [int ...]"
};

inline const char* to_string(ParseError e) noexcept {
  switch (e) {
    case ParseError::none: return "none";
    case ParseError::too_long: return "line too long";
    case ParseError::no_checksum: return "no *XX checksum";
    case ParseError::bad_checksum: return "checksum mismatch";
    case ParseError::syntax: return "syntax error";
  }
  return "unknown";
}

/// One parsed line. For N replies, `reason` holds the word after the seq.
struct Message {
  char command = 0;
  std::uint32_t seq = 0;
  std::vector<std::int64_t> args;
  std::string reason;
};

struct ParseResult {
  ParseError error = ParseError::none;
  Message message;
  bool ok() const noexcept { return error == ParseError::none; }
};

/// Parses one line (with or without the trailing "\r\n").
inline ParseResult parse_line(std::string_view line) {
  ParseResult r;
  while (!line.empty() && (line.back() == '\n' || line.back() == '\r')) line.remove_suffix(1);
  if (line.size() > max_line_length) return {ParseError::too_long, {}};
  const std::size_t star = line.rfind('*');
  if (star == std::string_view::npos || star + 3 != line.size()) return {ParseError::no_checksum, {}};
  auto hexval = [](char c) -> int {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    return -1;
  };
  const int h = hexval(line[star + 1]), l = hexval(line[star + 2]);
  if (h < 0 || l < 0) return {ParseError::no_checksum, {}};
  const std::string_view body = line.substr(0, star);
  if (checksum(body) != static_cast<std::uint8_t>(h * 16 + l)) return {ParseError::bad_checksum, {}};
  // tokens
  std::vector<std::string_view> tok;
  std::size_t i = 0;
  while (i < body.size()) {
    const std::size_t j = body.find(' ', i);
    const std::size_t end = j == std::string_view::npos ? body.size() : j;
    if (end == i) return {ParseError::syntax, {}};  // double space
    tok.push_back(body.substr(i, end - i));
    i = end == body.size() ? end : end + 1;
    if (end != body.size() && i == body.size()) return {ParseError::syntax, {}};  // trailing space
  }
  if (tok.size() < 2 || tok[0].size() != 1 || !(tok[0][0] >= 'A' && tok[0][0] <= 'Z')) return {ParseError::syntax, {}};
  auto to_int = [](std::string_view s, std::int64_t& out) {
    if (s.empty() || s.size() > 19) return false;
    std::size_t k = 0;
    bool neg = false;
    if (s[0] == '-' || s[0] == '+') {
      neg = s[0] == '-';
      k = 1;
      if (s.size() == 1) return false;
    }
    std::int64_t v = 0;
    for (; k < s.size(); ++k) {
      if (s[k] < '0' || s[k] > '9') return false;
      v = v * 10 + (s[k] - '0');
    }
    out = neg ? -v : v;
    return true;
  };
  r.message.command = tok[0][0];
  std::int64_t seq = 0;
  if (!to_int(tok[1], seq) || seq < 0 || seq > 0xFFFFFFFFLL) return {ParseError::syntax, {}};
  r.message.seq = static_cast<std::uint32_t>(seq);
  for (std::size_t k = 2; k < tok.size(); ++k) {
    std::int64_t v = 0;
    if (to_int(tok[k], v)) {
      r.message.args.push_back(v);
    } else if (r.message.command == 'N' && k == 2) {
      r.message.reason = std::string(tok[k]);
    } else {
      return {ParseError::syntax, {}};
    }
  }
  return r;
}

// ---- encoder ----------------------------------------------------------------

inline std::string encode(char command, std::uint32_t seq, std::initializer_list<std::int64_t> args = {}) {
  std::string body(1, command);
  body += ' ';
  body += std::to_string(seq);
  for (std::int64_t a : args) {
    body += ' ';
    body += std::to_string(a);
  }
  return frame_line(body);
}
inline std::string encode_zero(std::uint32_t seq) { return encode('Z', seq); }
inline std::string encode_velocity(std::uint32_t seq, std::int64_t millisteps_per_s) {
  return encode('V', seq, {millisteps_per_s});
}
inline std::string encode_segment(std::uint32_t seq, std::int64_t index, std::int64_t end_us, std::int64_t steps) {
  return encode('S', seq, {index, end_us, steps});
}
inline std::string encode_end(std::uint32_t seq, std::int64_t count, std::int64_t total_steps) {
  return encode('E', seq, {count, total_steps});
}
inline std::string encode_stop(std::uint32_t seq) { return encode('X', seq); }
inline std::string encode_query(std::uint32_t seq) { return encode('Q', seq); }
inline std::string encode_ack(std::uint32_t seq) { return encode('A', seq); }
inline std::string encode_nack(std::uint32_t seq, std::string_view reason) {
  return frame_line("N " + std::to_string(seq) + " " + std::string(reason));
}

// ---- schedule conversion ----------------------------------------------------

/// The drive's limits, checked before anything is sent.
struct DriveLimits {
  double max_step_rate = 3000;                 ///< steps/s (the rig: 240 mm/s = 2400 steps/s, plus margin)
  std::int64_t max_segment_us = 3600000000LL;  ///< 1 h: keeps end_us in 32-bit-friendly range on the device
  std::size_t max_segments = 32;               ///< the device's schedule buffer
};

/// One "S" line's content.
struct WireSegment {
  std::int64_t index = 0;
  std::int64_t end_us = 0;  ///< from the clock start (t = 0)
  std::int64_t steps = 0;
  double rate = 0;  ///< steps/s over the rounded times (for checks and logs)
};

/// Step segments (swayless::to_step_segments) → wire segments. End times are
/// rounded to µs from t = 0 (absolute, so rounding does not accumulate).
/// @throws std::invalid_argument naming the segment and the value if a rate exceeds
///         max_step_rate, a segment vanishes at µs resolution, or there are too many.
inline std::vector<WireSegment> to_wire_segments(const std::vector<StepSegment>& segments,
                                                 const DriveLimits& limits = {}) {
  if (!std::isfinite(limits.max_step_rate) || !(limits.max_step_rate > 0))
    throw std::invalid_argument("to_wire_segments: max_step_rate must be positive, got " +
                                std::to_string(limits.max_step_rate));
  if (segments.empty()) throw std::invalid_argument("to_wire_segments: no segments");
  if (segments.size() > limits.max_segments)
    throw std::invalid_argument("to_wire_segments: " + std::to_string(segments.size()) +
                                " segments exceed the device's buffer of " + std::to_string(limits.max_segments));
  std::vector<WireSegment> out;
  out.reserve(segments.size());
  std::int64_t previous_us = 0;
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const StepSegment& s = segments[i];
    const double end_s = s.start + s.duration;
    if (!std::isfinite(end_s) || end_s * 1e6 > static_cast<double>(limits.max_segment_us))
      throw std::invalid_argument("to_wire_segments: segment " + std::to_string(i) + " ends at " +
                                  std::to_string(end_s) + " s, beyond the device's clock range");
    WireSegment w;
    w.index = static_cast<std::int64_t>(i);
    w.end_us = std::llround(end_s * 1e6);
    w.steps = s.steps;
    const std::int64_t dur = w.end_us - previous_us;
    if (dur <= 0)
      throw std::invalid_argument("to_wire_segments: segment " + std::to_string(i) + " lasts " +
                                  std::to_string(s.duration) + " s, nothing at microsecond resolution");
    w.rate = static_cast<double>(w.steps) * 1e6 / static_cast<double>(dur);
    if (std::abs(w.rate) > limits.max_step_rate)
      throw std::invalid_argument("to_wire_segments: segment " + std::to_string(i) + " needs " +
                                  std::to_string(w.rate) +
                                  " steps/s, above max_step_rate = " + std::to_string(limits.max_step_rate));
    out.push_back(w);
    previous_us = w.end_us;
  }
  return out;
}

/// Velocity (length unit / s) → the V line's millisteps/s.
/// @throws std::invalid_argument if the rate exceeds max_step_rate or is not finite.
inline std::int64_t millisteps_per_s(double velocity, const StepperGeometry& g, const DriveLimits& limits = {}) {
  const double rate = velocity * g.steps_per_unit();
  if (!std::isfinite(rate) || std::abs(rate) > limits.max_step_rate)
    throw std::invalid_argument("stepper: velocity " + std::to_string(velocity) + " needs " + std::to_string(rate) +
                                " steps/s, above max_step_rate = " + std::to_string(limits.max_step_rate));
  return std::llround(rate * 1000);
}

// ---- reference receiver -----------------------------------------------------

/// The device's side of the protocol, without timers or pins: handles one line
/// and answers it, and says where the motor must be at time t. The firmware
/// implements the same logic; the tests use this to check what went over the wire.
class DeviceModel {
 public:
  enum class State { idle = 0, velocity = 1, schedule = 2, done = 3 };

  explicit DeviceModel(std::size_t capacity = 32) : capacity_(capacity) {}

  /// Handle one received line at device time now_us (since the clock started;
  /// ignored while idle) and return the reply line.
  std::string handle(std::string_view line, std::int64_t now_us = 0) {
    const ParseResult p = parse_line(line);
    if (!p.ok()) return encode_nack(0, p.error == ParseError::bad_checksum ? "CHECKSUM" : "SYNTAX");
    const Message& m = p.message;
    if (have_seq_ && m.seq == last_seq_ && m.command != 'Q') return last_reply_;  // retry of a done command
    std::string reply = execute(m, now_us);
    if (reply[0] == 'A') {
      have_seq_ = true;
      last_seq_ = m.seq;
      last_reply_ = reply;
    }
    return reply;
  }

  State state() const noexcept { return state_; }
  const std::vector<WireSegment>& segments() const noexcept { return segments_; }
  bool schedule_complete() const noexcept { return complete_; }
  std::int64_t velocity_millisteps() const noexcept { return rate_milli_; }
  std::size_t commands_executed() const noexcept { return executed_; }

  /// Position reference (steps) at device time t_us: what the step generator tracks.
  double reference(std::int64_t t_us) const noexcept {
    if (state_ == State::idle) return 0;
    if (!segments_.empty() && complete_) {
      std::int64_t start = 0;
      double p = 0;
      for (const WireSegment& s : segments_) {
        if (t_us < s.end_us) {
          const double f =
              static_cast<double>(std::max<std::int64_t>(t_us - start, 0)) / static_cast<double>(s.end_us - start);
          return p + f * static_cast<double>(s.steps);
        }
        p += static_cast<double>(s.steps);
        start = s.end_us;
      }
      return p;
    }
    return static_cast<double>(rate_milli_) * 1e-3 * static_cast<double>(t_us) * 1e-6;
  }

 private:
  std::string execute(const Message& m, std::int64_t now_us) {
    auto need = [&](std::size_t n) { return m.args.size() == n; };
    switch (m.command) {
      case 'Z':
        if (!need(0)) return encode_nack(m.seq, "SYNTAX");
        state_ = State::idle;
        segments_.clear();
        complete_ = false;
        rate_milli_ = 0;
        break;
      case 'V':
        if (!need(1)) return encode_nack(m.seq, "SYNTAX");
        if (state_ == State::schedule) return encode_nack(m.seq, "STATE");
        rate_milli_ = m.args[0];
        state_ = State::velocity;
        break;
      case 'S': {
        if (!need(3)) return encode_nack(m.seq, "SYNTAX");
        if (complete_) return encode_nack(m.seq, "STATE");
        if (m.args[0] != static_cast<std::int64_t>(segments_.size())) return encode_nack(m.seq, "ORDER");
        const std::int64_t prev = segments_.empty() ? 0 : segments_.back().end_us;
        if (m.args[1] <= prev) return encode_nack(m.seq, "RANGE");
        if (segments_.size() >= capacity_) return encode_nack(m.seq, "FULL");
        WireSegment w;
        w.index = m.args[0];
        w.end_us = m.args[1];
        w.steps = m.args[2];
        w.rate = static_cast<double>(w.steps) * 1e6 / static_cast<double>(w.end_us - prev);
        segments_.push_back(w);
        break;
      }
      case 'E': {
        if (!need(2)) return encode_nack(m.seq, "SYNTAX");
        std::int64_t total = 0;
        for (const WireSegment& s : segments_) total += s.steps;
        if (m.args[0] != static_cast<std::int64_t>(segments_.size()) || m.args[1] != total)
          return encode_nack(m.seq, "COUNT");
        complete_ = true;
        state_ = State::schedule;
        break;
      }
      case 'X':
        if (!need(0)) return encode_nack(m.seq, "SYNTAX");
        rate_milli_ = 0;
        segments_.clear();
        complete_ = false;
        state_ = State::done;
        break;
      case 'Q': return encode('P', m.seq, {now_us, std::llround(reference(now_us)), static_cast<std::int64_t>(state_)});
      default: return encode_nack(m.seq, "SYNTAX");
    }
    ++executed_;
    return encode_ack(m.seq);
  }

  std::size_t capacity_;
  State state_ = State::idle;
  std::vector<WireSegment> segments_;
  bool complete_ = false;
  std::int64_t rate_milli_ = 0;
  bool have_seq_ = false;
  std::uint32_t last_seq_ = 0;
  std::string last_reply_;
  std::size_t executed_ = 0;
};

}  // namespace swayless::stepper
