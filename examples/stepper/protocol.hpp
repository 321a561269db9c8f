#pragma once
/// @file stepper/protocol.hpp
/// The line protocol between the host (the shaper) and a microcontroller stepper
/// driver, without any I/O: encoder, parser, schedule conversion, and a reference
/// receiver (the device's logic, used by the tests and as the firmware's spec).
///
/// Protocol "SWL1" (see README.md). ASCII lines of at most 80 bytes before the
/// terminator, which is "\n" or "\r\n":
///
///     <body>*<CCCC>\n     CCCC = CRC-16/CCITT-FALSE of the bytes of <body> (poly 0x1021,
///                         init 0xFFFF, not reflected, no final XOR), 4 upper-case hex digits
///     <body> = <letter> <seq> [<arg> ...]    single spaces; bytes A-Z 0-9 '-' ' ' only
///     <seq>  = decimal 0 … 4294967295 (the host sends 1 … 4294967295; 0 is refused)
///     <arg>  = a decimal int64 in canonical form: "0" or ["-"]<1-9>[<0-9> ...];
///              no '+', no leading zeros, no "-0"; outside int64 is a syntax error
///     N replies carry one word (A-Z) after the seq instead of integers.
/// Every valid line is the unique encoding of its message (encode(parse_line(l)) == l).
///
/// Host → device
///     Z <seq>                         stop, clear the schedule, position := 0, clock stopped
///     V <seq> <millisteps_per_s>      step at this signed rate from now, continuing from the
///                                     current position; the first V after Z starts the clock
///                                     (t = 0: the shaper's step). |rate| ≤ max_step_rate
///     S <seq> <index> <end_us> <steps> schedule segment `index` (0, 1, … consecutive): `steps`
///                                     signed steps evenly from the previous segment's end (t = 0
///                                     for index 0) to end_us after the clock start; only while
///                                     a V runs. end_us increasing and ≤ max_segment_us, the
///                                     segment's rate ≤ max_step_rate
///     E <seq> <count> <total_steps>   end of schedule: check count and sum, then follow it (stop
///                                     after the last segment); refused (RANGE) if the schedule's
///                                     position now is more than one step from the running V's.
///                                     count > max_segments: a streamed schedule (below)
///     X <seq>                         stop now, keep the position (while idle: nothing to stop)
///     Q <seq>                         query
/// Device → host
///     A <seq>                         done
///     N <seq> <reason>                refused: CHECKSUM SYNTAX SEQ RANGE ORDER COUNT FULL STATE
///                                     (seq 0: the line was unreadable, or its seq was 0)
///     P <seq> <t_us> <position> <state>  reply to Q (state: 0 idle, 1 velocity, 2 schedule, 3 stopped,
///                                     4 the firmware's watchdog stop, 5 a streamed schedule's underrun)
///
/// Sequence numbers. The device remembers the last line it executed and `last`, the
/// newest seq it has executed. For a readable, well-formed line, in this order:
///  1. seq 0 → N 0 SEQ.
///  2. Q is answered whatever its seq and changes nothing.
///  3. A line byte-identical to the last executed one (same command, seq and arguments)
///     is a retry: acked again, not executed again.
///  4. X is always executed (a stop is never refused for its seq); last := max(last, seq).
///  5. Z is always executed and starts a new numbering: last := seq (a restarted host
///     begins with Z 1).
///  6. V, S and E need seq > last, else N <seq> SEQ; executed, last := seq.
/// A refused line changes nothing, so the host may retry it with the same seq.
///
/// The device follows a position *reference*: under V, r(t) = r(t_V) + rate·(t − t_V);
/// once segments are known, r is the piecewise-linear interpolation of the knots
/// (end_us_k, Σ_{j≤k} steps_j), so a schedule sent while segment 0 is already running
/// (the shaper only knows T̂ at the lock) takes over without a jump of more than a
/// fraction of a step, and the position at each switch is an exact integer: no
/// step is lost (swayless::to_step_segments rounds the cumulative position). The
/// device clock runs from 0 to max_segment_us; past that the reference holds.
///
/// Streamed schedules (more segments than the buffer's max_segments, e.g. ramps cut by
/// to_step_segments(RampedProfile)). Unchanged for count ≤ max_segments. Else:
///  - E follows 1 … max_segments S lines and announces the whole count and total; RANGE
///    if count > 65535 or |total| > max_step_rate · max_segment_us; COUNT if the schedule
///    could not run on from here with what was received (see cleared): the host sends
///    more S and E again.
///  - After E the buffer is a ring: S with the next index (ORDER otherwise) takes the slot
///    of a finished segment (end_us passed and left by the step generator), else N FULL
///    (the host resends it later); the same checks as any S, and the last one
///    (index count − 1) is refused COUNT unless the sum of all is E's total.
///  - A segment is entered only once cleared: received, and followed by received segments
///    whose knots reach ⌊rate_milli² / (2·decel·1e9)⌋ + 1 steps (stop_steps) beyond its end
///    in its direction (rate_milli = |steps|·1e9 / duration, integer; decel =
///    DriveLimits::decel_millisteps_per_s_per_us), or once all are received. Reaching one
///    that is not (at the last step crossing of the last segment with steps before it) is
///    an underrun: the reference ramps down from that segment's rate at decel to rest,
///    within what was received; state 5; S, E and V are refused STATE until X (state 3) or Z.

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
#include <swayless/design/profile.hpp>
#include <swayless/design/stepper_schedule.hpp>
#include <vector>

namespace swayless::stepper {

inline constexpr std::size_t max_line_length = 80;  ///< bytes before the "\n" / "\r\n"
inline constexpr std::size_t crc_field_length = 5;  ///< "*CCCC"
inline constexpr std::size_t max_body_length = max_line_length - crc_field_length;

/// CRC-16/CCITT-FALSE of the bytes (poly 0x1021, init 0xFFFF, MSB first, no final XOR);
/// checksum("123456789") == 0x29B1. Detects every error burst of up to 16 bits, so every
/// changed byte and every swap of two adjacent bytes.
inline std::uint16_t checksum(std::string_view body) noexcept {
  std::uint16_t crc = 0xFFFF;
  for (char c : body) {
    crc = static_cast<std::uint16_t>(crc ^ (static_cast<std::uint8_t>(c) << 8));
    for (int bit = 0; bit < 8; ++bit) crc = static_cast<std::uint16_t>((crc & 0x8000) ? (crc << 1) ^ 0x1021 : crc << 1);
  }
  return crc;
}

/// Bytes a body may contain: A-Z, 0-9, '-' and ' '.
inline bool is_body_char(char c) noexcept {
  return (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' || c == ' ';
}

/// The line without its "\n" or "\r\n" (one terminator at most).
inline std::string_view strip_terminator(std::string_view line) noexcept {
  if (!line.empty() && line.back() == '\n') line.remove_suffix(1);
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  return line;
}

/// body → "body*CCCC\n".
/// @throws std::invalid_argument if the body is longer than max_body_length or has a
///         byte other than A-Z 0-9 '-' ' ' (the line would not parse).
inline std::string frame_line(std::string_view body) {
  if (body.size() > max_body_length)
    throw std::invalid_argument("frame_line: body of " + std::to_string(body.size()) + " bytes exceeds " +
                                std::to_string(max_body_length) + ": '" + std::string(body) + "'");
  for (char c : body)
    if (!is_body_char(c))
      throw std::invalid_argument("frame_line: byte " + std::to_string(static_cast<unsigned char>(c)) +
                                  " is not A-Z 0-9 '-' ' ' in '" + std::string(body) + "'");
  static const char hex[] = "0123456789ABCDEF";
  const std::uint16_t c = checksum(body);
  std::string line(body);
  line += '*';
  for (int shift = 12; shift >= 0; shift -= 4) line += hex[(c >> shift) & 15];
  line += '\n';
  return line;
}

enum class ParseError {
  none,
  too_long,      ///< more than max_line_length bytes before the terminator
  no_checksum,   ///< no "*CCCC" (4 upper-case hex digits) at the end
  bad_checksum,  ///< CCCC does not match the body
  syntax,        ///< not "<letter> <seq> [int ...]" in canonical form, or a byte outside A-Z 0-9 '-' ' '
};

inline const char* to_string(ParseError e) noexcept {
  switch (e) {
    case ParseError::none: return "none";
    case ParseError::too_long: return "line too long";
    case ParseError::no_checksum: return "no *CCCC checksum";
    case ParseError::bad_checksum: return "checksum mismatch";
    case ParseError::syntax: return "syntax error";
  }
  return "unknown";
}

/// One parsed line. For N replies, `reason` holds the word after the seq (and args is empty).
struct Message {
  char command = 0;
  std::uint32_t seq = 0;
  std::vector<std::int64_t> args;
  std::string reason;
  friend bool operator==(const Message& a, const Message& b) {
    return a.command == b.command && a.seq == b.seq && a.args == b.args && a.reason == b.reason;
  }
  friend bool operator!=(const Message& a, const Message& b) { return !(a == b); }
};

struct ParseResult {
  ParseError error = ParseError::none;
  Message message;
  bool ok() const noexcept { return error == ParseError::none; }
};

namespace detail {

/// Canonical decimal: "0" or [-]<1-9><0-9>*; exact int64 range, no overflow on any input.
inline bool parse_int64(std::string_view s, std::int64_t& out) noexcept {
  const bool neg = !s.empty() && s[0] == '-';
  if (neg) s.remove_prefix(1);
  if (s.empty() || s.size() > 19) return false;  // INT64_MAX has 19 digits
  if (s[0] == '0' && (s.size() > 1 || neg)) return false;
  std::uint64_t v = 0;
  for (char c : s) {
    if (c < '0' || c > '9') return false;
    v = v * 10 + static_cast<std::uint64_t>(c - '0');  // ≤ 19 digits: < 10^19 < 2^64
  }
  constexpr std::uint64_t max = static_cast<std::uint64_t>(INT64_MAX);
  if (v > max + (neg ? 1 : 0)) return false;
  // -(max + 1) without signed overflow
  out = neg ? (v == max + 1 ? INT64_MIN : -static_cast<std::int64_t>(v)) : static_cast<std::int64_t>(v);
  return true;
}

inline int upper_hex(char c) noexcept {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

}  // namespace detail

/// Parses one line (with or without its "\n" / "\r\n").
inline ParseResult parse_line(std::string_view line) {
  ParseResult r;
  line = strip_terminator(line);
  if (line.size() > max_line_length) return {ParseError::too_long, {}};
  if (line.size() < crc_field_length || line[line.size() - crc_field_length] != '*')
    return {ParseError::no_checksum, {}};
  const std::string_view body = line.substr(0, line.size() - crc_field_length);
  unsigned crc = 0;
  for (char c : line.substr(body.size() + 1)) {
    const int h = detail::upper_hex(c);
    if (h < 0) return {ParseError::no_checksum, {}};
    crc = crc * 16 + static_cast<unsigned>(h);
  }
  if (checksum(body) != crc) return {ParseError::bad_checksum, {}};
  for (char c : body)
    if (!is_body_char(c)) return {ParseError::syntax, {}};
  // tokens: single spaces, none leading or trailing
  if (body.empty() || body.front() == ' ' || body.back() == ' ' || body.find("  ") != std::string_view::npos)
    return {ParseError::syntax, {}};
  std::array<std::string_view, max_body_length / 2 + 1> tok;
  std::size_t n = 0;
  for (std::size_t i = 0; i <= body.size();) {
    const std::size_t j = std::min(body.find(' ', i), body.size());
    tok[n++] = body.substr(i, j - i);
    i = j + 1;
  }
  if (n < 2 || tok[0].size() != 1 || !(tok[0][0] >= 'A' && tok[0][0] <= 'Z')) return {ParseError::syntax, {}};
  r.message.command = tok[0][0];
  std::int64_t seq = 0;
  if (tok[1][0] == '-' || !detail::parse_int64(tok[1], seq) || seq > 0xFFFFFFFFLL) return {ParseError::syntax, {}};
  r.message.seq = static_cast<std::uint32_t>(seq);
  if (r.message.command == 'N') {
    if (n != 3) return {ParseError::syntax, {}};
    for (char c : tok[2])
      if (!(c >= 'A' && c <= 'Z')) return {ParseError::syntax, {}};
    r.message.reason = std::string(tok[2]);
    return r;
  }
  r.message.args.reserve(n - 2);
  for (std::size_t k = 2; k < n; ++k) {
    std::int64_t v = 0;
    if (!detail::parse_int64(tok[k], v)) return {ParseError::syntax, {}};
    r.message.args.push_back(v);
  }
  return r;
}

// ---- encoder ----------------------------------------------------------------

/// @throws std::invalid_argument if the line would exceed max_line_length (frame_line).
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
/// The line of a parsed message (the inverse of parse_line).
/// @throws std::invalid_argument as frame_line.
inline std::string encode(const Message& m) {
  std::string body(1, m.command);
  body += ' ';
  body += std::to_string(m.seq);
  if (!m.reason.empty()) {
    body += ' ';
    body += m.reason;
  }
  for (std::int64_t a : m.args) {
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

/// The drive's limits, checked by the host before anything is sent and by the device
/// on everything it receives.
struct DriveLimits {
  double max_step_rate = 3000;                 ///< steps/s (the rig: 240 mm/s = 2400 steps/s, plus margin)
  std::int64_t max_segment_us = 3600000000LL;  ///< 1 h: the device clock's range (end_us ≤ this; fits 32 bits)
  std::size_t max_segments = 32;               ///< the device's schedule buffer (a ring for a streamed schedule)
  /// The device's deceleration when it stops on its own (watchdog, underrun): 10 = 10 000 steps/s².
  std::int64_t decel_millisteps_per_s_per_us = 10;

  /// The V line's bound: |millisteps/s| ≤ round(1000 · max_step_rate).
  std::int64_t max_millisteps_per_s() const noexcept { return std::llround(max_step_rate * 1000); }
  /// |position| can never exceed this: max_step_rate over the whole clock range.
  double max_position_steps() const noexcept { return max_step_rate * static_cast<double>(max_segment_us) * 1e-6; }
};

/// @throws std::invalid_argument naming `who` and the bad value: max_step_rate must be in
///         (0, 1e6] steps/s, max_segment_us in [1, 4294967295], max_segments in [1, 65536].
inline void validate(const DriveLimits& limits, const std::string& who) {
  if (!std::isfinite(limits.max_step_rate) || !(limits.max_step_rate > 0) || limits.max_step_rate > 1e6)
    throw std::invalid_argument(who + ": max_step_rate must be in (0, 1e6] steps/s, got " +
                                std::to_string(limits.max_step_rate));
  if (limits.max_segment_us < 1 || limits.max_segment_us > 4294967295LL)
    throw std::invalid_argument(who + ": max_segment_us must be in [1, 4294967295] (a 32-bit µs clock), got " +
                                std::to_string(limits.max_segment_us));
  if (limits.max_segments < 1 || limits.max_segments > 65536)
    throw std::invalid_argument(who + ": max_segments must be in [1, 65536], got " +
                                std::to_string(limits.max_segments));
  if (limits.decel_millisteps_per_s_per_us < 1 || limits.decel_millisteps_per_s_per_us > 1000000)
    throw std::invalid_argument(who + ": decel_millisteps_per_s_per_us must be in [1, 1000000], got " +
                                std::to_string(limits.decel_millisteps_per_s_per_us));
}

/// The longest schedule E may announce (segment indices are 16 bits on the device).
inline constexpr std::size_t max_streamed_segments = 65535;

/// steps/s of `steps` spread over duration_us > 0: the same expression on both ends of the
/// wire, so the device accepts exactly the segments the host's check lets through.
inline double segment_rate(std::int64_t steps, std::int64_t duration_us) noexcept {
  return static_cast<double>(steps) * 1e6 / static_cast<double>(duration_us);
}

/// One "S" line's content.
struct WireSegment {
  std::int64_t index = 0;
  std::int64_t end_us = 0;  ///< from the clock start (t = 0)
  std::int64_t steps = 0;
  double rate = 0;  ///< steps/s over the rounded times (for checks and logs)
};

/// Step segments (swayless::to_step_segments) → wire segments. End times are
/// rounded to µs from t = 0 (absolute, so rounding does not accumulate). With
/// `streamed`, a schedule longer than the device's buffer is allowed (up to
/// max_streamed_segments): it is sent while it runs (StepperLink::pump).
/// @throws std::invalid_argument naming the segment and the value if a rate exceeds
///         max_step_rate, a segment vanishes at µs resolution, ends outside the device's
///         clock range, or there are too many; or naming a bad limit.
inline std::vector<WireSegment> to_wire_segments(const std::vector<StepSegment>& segments,
                                                 const DriveLimits& limits = {}, bool streamed = false) {
  validate(limits, "to_wire_segments");
  if (segments.empty()) throw std::invalid_argument("to_wire_segments: no segments");
  if (!streamed && segments.size() > limits.max_segments)
    throw std::invalid_argument("to_wire_segments: " + std::to_string(segments.size()) +
                                " segments exceed the device's buffer of " + std::to_string(limits.max_segments) +
                                " (a longer schedule must be streamed)");
  if (segments.size() > max_streamed_segments)
    throw std::invalid_argument("to_wire_segments: " + std::to_string(segments.size()) +
                                " segments exceed the longest schedule the device takes, " +
                                std::to_string(max_streamed_segments));
  std::vector<WireSegment> out;
  out.reserve(segments.size());
  std::int64_t previous_us = 0;
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const StepSegment& s = segments[i];
    const double end_s = s.start + s.duration;
    if (!std::isfinite(end_s) || !(end_s > 0) || end_s * 1e6 > static_cast<double>(limits.max_segment_us))
      throw std::invalid_argument("to_wire_segments: segment " + std::to_string(i) + " ends at " +
                                  std::to_string(end_s) + " s, outside the device's clock range (0, " +
                                  std::to_string(limits.max_segment_us) + " µs]");
    WireSegment w;
    w.index = static_cast<std::int64_t>(i);
    w.end_us = std::llround(end_s * 1e6);
    w.steps = s.steps;
    const std::int64_t dur = w.end_us - previous_us;
    if (dur <= 0)
      throw std::invalid_argument("to_wire_segments: segment " + std::to_string(i) + " lasts " +
                                  std::to_string(s.duration) + " s, nothing at microsecond resolution");
    w.rate = segment_rate(w.steps, dur);
    if (!(std::abs(w.rate) <= limits.max_step_rate))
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
  if (!std::isfinite(rate) || !(std::abs(rate) <= limits.max_step_rate))
    throw std::invalid_argument("stepper: velocity " + std::to_string(velocity) + " needs " + std::to_string(rate) +
                                " steps/s, above max_step_rate = " + std::to_string(limits.max_step_rate));
  return std::llround(rate * 1000);
}

// ---- reference receiver -----------------------------------------------------

/// The device's side of the protocol, without timers or pins: handles one line
/// and answers it, and says where the motor must be at time t. The firmware
/// implements the same logic; the tests use this to check what went over the wire.
/// Times are µs since the clock start (the first V after Z), clamped to
/// [0, max_segment_us]; every input is checked against the DriveLimits, and no
/// input makes any computation overflow. Calls to handle() come in time order (a
/// streamed schedule's underrun is decided from the line's time).
class DeviceModel {
 public:
  enum class State { idle = 0, velocity = 1, schedule = 2, done = 3, underrun = 5 };

  /// At most this far (steps) may E move the reference when the schedule takes over.
  static constexpr double max_takeover_steps = 1.0;

  /// @throws std::invalid_argument naming a bad limit (see validate()).
  explicit DeviceModel(const DriveLimits& limits = {}) : limits_(limits) {
    validate(limits_, "DeviceModel");
    max_milli_ = limits_.max_millisteps_per_s();
    segments_.reserve(limits_.max_segments);
  }

  /// Handle one received line at device time now_us (since the clock started;
  /// ignored while idle) and return the reply line.
  std::string handle(std::string_view line, std::int64_t now_us = 0) {
    const ParseResult p = parse_line(line);
    if (!p.ok()) return encode_nack(0, p.error == ParseError::bad_checksum ? "CHECKSUM" : "SYNTAX");
    const Message& m = p.message;
    std::size_t arity = 0;
    switch (m.command) {
      case 'Z':
      case 'X':
      case 'Q': arity = 0; break;
      case 'V': arity = 1; break;
      case 'E': arity = 2; break;
      case 'S': arity = 3; break;
      default: return encode_nack(m.seq, "SYNTAX");
    }
    if (m.args.size() != arity) return encode_nack(m.seq, "SYNTAX");
    if (m.seq == 0) return encode_nack(0, "SEQ");
    const std::int64_t now = state_ == State::idle ? 0 : clock(now_us);
    check_underrun(now);
    if (m.command == 'Q')
      return encode('P', m.seq, {now, std::llround(reference(now)), static_cast<std::int64_t>(state_)});
    const std::string_view text = strip_terminator(line);
    if (have_last_ && text == last_line_) return encode_ack(m.seq);  // a retry of what was just executed
    if (m.command != 'X' && m.command != 'Z' && m.seq <= last_seq_) return encode_nack(m.seq, "SEQ");
    if (const char* refused = execute(m, now)) return encode_nack(m.seq, refused);
    last_line_.assign(text);
    have_last_ = true;
    last_seq_ = m.command == 'Z' ? m.seq : std::max(last_seq_, m.seq);
    ++executed_;
    return encode_ack(m.seq);
  }

  State state() const noexcept { return state_; }
  const DriveLimits& limits() const noexcept { return limits_; }
  /// The segments held: all of a schedule that fits the buffer; of a streamed one, those
  /// not yet finished (at most max_segments; index is the segment's place in the schedule).
  const std::vector<WireSegment>& segments() const noexcept { return segments_; }
  bool schedule_complete() const noexcept { return state_ == State::schedule; }
  /// E's count (0 before E): more than max_segments for a streamed schedule.
  std::size_t schedule_count() const noexcept { return schedule_count_; }
  /// Segments received so far (of a streamed schedule: including the finished ones).
  std::size_t segments_received() const noexcept { return first_ + segments_.size(); }
  /// Segments the schedule may enter: received, and followed by enough to stop after them.
  std::size_t segments_cleared() const noexcept { return cleared_; }
  /// Σ steps of the segments received since the last V, Z or X (of a streamed schedule:
  /// including the finished ones).
  std::int64_t steps_received() const noexcept { return received_total_; }
  /// The running V's rate (0 unless state() is velocity).
  std::int64_t velocity_millisteps() const noexcept { return state_ == State::velocity ? rate_milli_ : 0; }
  std::size_t commands_executed() const noexcept { return executed_; }
  /// The newest seq executed (0: none yet); V, S and E need a newer one.
  std::uint32_t last_seq() const noexcept { return last_seq_; }

  /// t_us clamped to the clock's range [0, max_segment_us].
  std::int64_t clock(std::int64_t t_us) const noexcept {
    return std::clamp<std::int64_t>(t_us, 0, limits_.max_segment_us);
  }

  /// Position reference (steps) at device time t_us: what the step generator tracks.
  double reference(std::int64_t t_us) const noexcept {
    const std::int64_t t = clock(t_us);
    switch (state_) {
      case State::idle: return 0;
      case State::velocity:
        return p0_ + static_cast<double>(rate_milli_) * static_cast<double>(std::max<std::int64_t>(t - t0_, 0)) * 1e-9;
      case State::schedule: {  // an underrun not yet seen by a line has begun all the same
        const std::optional<Ramp> r = underrun_at(t);
        return r ? ramp_reference(*r, t) : schedule_reference(t);
      }
      case State::done: return held_;
      case State::underrun: return ramp_reference(under_, t);
    }
    return 0;
  }

  /// Steps the device's deceleration ramp needs to come to rest from rate_milli
  /// (millisteps/s): at most rate² / (2·decel) (the ramp's sum falls short of the integral),
  /// plus one. A streamed segment is entered only if the received ones after it reach this
  /// far beyond its end (the firmware's rule, swl1_device.c).
  std::int64_t stop_steps(std::uint64_t rate_milli) const noexcept {
    if (rate_milli == 0) return 0;
    // rate_milli ≤ 1e9 (max_step_rate ≤ 1e6): the square fits 64 bits
    const std::uint64_t per = 2 * static_cast<std::uint64_t>(limits_.decel_millisteps_per_s_per_us) * 1000000000ULL;
    return static_cast<std::int64_t>(rate_milli * rate_milli / per) + 1;
  }

 private:
  /// Where held segment i (of segments_) starts.
  std::int64_t start_of(std::size_t i) const noexcept { return i == 0 ? base_end_ : segments_[i - 1].end_us; }
  /// |steps|·1e9 / duration, as the firmware's integer rate_milli.
  std::uint64_t rate_milli(std::size_t i) const noexcept {
    const WireSegment& s = segments_[i];
    const std::uint64_t n = static_cast<std::uint64_t>(s.steps < 0 ? -s.steps : s.steps);
    const std::uint64_t d = static_cast<std::uint64_t>(s.end_us - start_of(i));
    return n / d * 1000000000ULL + n % d * 1000000000ULL / d;  // n % d < d < 2^33: no overflow
  }

  /// The piecewise-linear reference through the held segments' knots (t within the clock range).
  double schedule_reference(std::int64_t t) const noexcept {
    std::int64_t start = base_end_;
    double p = static_cast<double>(base_position_);
    for (const WireSegment& s : segments_) {
      if (t < s.end_us) {
        const double f =
            static_cast<double>(std::max<std::int64_t>(t - start, 0)) / static_cast<double>(s.end_us - start);
        return p + f * static_cast<double>(s.steps);
      }
      p += static_cast<double>(s.steps);
      start = s.end_us;
    }
    return p;
  }

  /// An underrun's deceleration ramp: from the last crossing at t_us (a half step before
  /// `position`) at `rate` steps/s down to rest at the limits' deceleration.
  struct Ramp {
    double t_us = 0, position = 0, direction = 1, rate = 0;
  };
  double ramp_reference(const Ramp& r, std::int64_t t) const noexcept {
    const double a = static_cast<double>(limits_.decel_millisteps_per_s_per_us) * 1e3;  // steps/s²
    const double tau = std::max(0.0, static_cast<double>(t) - r.t_us) * 1e-6;
    const double travel = tau < r.rate / a ? r.rate * tau - 0.5 * a * tau * tau : r.rate * r.rate / (2 * a);
    return r.position + r.direction * (travel - 0.5);
  }

  void clear_schedule() noexcept {
    segments_.clear();
    first_ = schedule_count_ = cleared_ = 0;
    base_end_ = base_position_ = received_total_ = schedule_total_ = 0;
  }

  /// Advances cleared_ (see stop_steps): once every segment is received, all are.
  void update_cleared() noexcept {
    const std::size_t received = segments_received();
    if (received >= schedule_count_) {
      cleared_ = received;
      return;
    }
    while (cleared_ < received) {
      const std::size_t i = cleared_ - first_;
      const WireSegment& s = segments_[i];
      if (s.steps != 0) {
        const std::int64_t need = stop_steps(rate_milli(i));
        std::int64_t beyond = 0;
        bool ok = false;
        for (std::size_t j = i + 1; j < segments_.size() && !ok; ++j) {
          beyond += segments_[j].steps;
          ok = (s.steps < 0 ? -beyond : beyond) >= need;
        }
        if (!ok) return;
      }
      ++cleared_;
    }
  }

  /// Whether the schedule has reached segment cleared_ (not cleared, the schedule not
  /// complete) by t: at the last crossing of the last segment with steps before it
  /// (segments without steps are passed at once), or at once if there is none.
  bool underrun_reached(std::int64_t t) const noexcept {
    if (cleared_ >= schedule_count_) return false;
    for (std::size_t j = cleared_ - first_; j > 0; --j)
      if (segments_[j - 1].steps != 0) return underrun_at(t).has_value();
    return true;
  }
  /// The ramp of an underrun that has begun by t (see underrun_reached), if any.
  std::optional<Ramp> underrun_at(std::int64_t t) const noexcept {
    if (cleared_ >= schedule_count_) return std::nullopt;
    for (std::size_t j = cleared_ - first_; j > 0; --j) {
      const WireSegment& s = segments_[j - 1];
      if (s.steps == 0) continue;
      const std::int64_t start = start_of(j - 1), duration = s.end_us - start;
      const std::int64_t n = s.steps < 0 ? -s.steps : s.steps;
      if (t < start) return std::nullopt;
      // the last crossing, at start + (2n − 1)·D / 2n (long double: 2n·D may pass 2^64)
      if (t < s.end_us && static_cast<long double>(2 * n) * static_cast<long double>(t - start) <
                              static_cast<long double>(2 * n - 1) * static_cast<long double>(duration))
        return std::nullopt;
      std::int64_t p = base_position_;
      for (std::size_t k = 0; k < j; ++k) p += segments_[k].steps;
      Ramp r;
      r.t_us = static_cast<double>(start) +
               static_cast<double>(2 * n - 1) * static_cast<double>(duration) / static_cast<double>(2 * n);
      r.position = static_cast<double>(p);
      r.direction = s.steps < 0 ? -1.0 : 1.0;
      r.rate = static_cast<double>(rate_milli(j - 1)) * 1e-3;
      return r;
    }
    return std::nullopt;  // nothing with steps before it (E refuses to start so: underrun_reached)
  }

  void check_underrun(std::int64_t now) {
    if (state_ != State::schedule) return;
    if (const std::optional<Ramp> r = underrun_at(now)) {
      under_ = *r;
      state_ = State::underrun;
    }
  }

  /// How many held segments of a streamed schedule have finished by now (their slots are free).
  std::size_t finished_segments(std::int64_t now) const noexcept {
    std::size_t n = 0;
    while (n < segments_.size() && segments_[n].end_us < now) ++n;
    return n;
  }
  /// Forget the first n held segments: their slots take new ones.
  void forget_segments(std::size_t n) noexcept {
    for (std::size_t k = 0; k < n; ++k) {
      base_end_ = segments_[k].end_us;
      base_position_ += segments_[k].steps;
    }
    segments_.erase(segments_.begin(), segments_.begin() + static_cast<std::ptrdiff_t>(n));
    first_ += n;
  }

  /// nullptr if executed, else the refusal's reason. `now` is within the clock range.
  const char* execute(const Message& m, std::int64_t now) {
    switch (m.command) {
      case 'Z':
        state_ = State::idle;
        clear_schedule();
        rate_milli_ = 0;
        p0_ = held_ = 0;
        t0_ = 0;
        return nullptr;
      case 'V':
        if (state_ == State::schedule || state_ == State::underrun) return "STATE";
        if (m.args[0] < -max_milli_ || m.args[0] > max_milli_) return "RANGE";
        p0_ = reference(now);  // 0 from idle (the clock starts: now = 0); the held position after X
        t0_ = now;
        rate_milli_ = m.args[0];
        state_ = State::velocity;
        return nullptr;
      case 'S': {
        const std::size_t received = segments_received();
        // a streamed schedule's later segments, into the slots of finished ones
        const bool streaming = state_ == State::schedule && received < schedule_count_;
        if (state_ != State::velocity && !streaming) return "STATE";
        if (m.args[0] != static_cast<std::int64_t>(received)) return "ORDER";
        // the finished segments' slots are free; they are forgotten only if S is accepted
        // (a refusal changes nothing), and forgetting them does not move prev
        const std::size_t finished = streaming ? finished_segments(now) : 0;
        if (segments_.size() - finished >= limits_.max_segments) return "FULL";
        const std::int64_t prev = segments_.empty() ? base_end_ : segments_.back().end_us;
        const std::int64_t end = m.args[1];
        if (end <= prev || end > limits_.max_segment_us) return "RANGE";
        WireSegment w;
        w.index = m.args[0];
        w.end_us = end;
        w.steps = m.args[2];
        w.rate = segment_rate(w.steps, end - prev);  // 0 ≤ prev < end ≤ max_segment_us: no overflow
        if (!(std::abs(w.rate) <= limits_.max_step_rate)) return "RANGE";
        // the last one completes the schedule: the sum must be E's (bounded by the rates)
        if (streaming && received + 1 == schedule_count_ && received_total_ + w.steps != schedule_total_)
          return "COUNT";
        forget_segments(finished);
        segments_.push_back(w);
        received_total_ += w.steps;
        if (streaming) update_cleared();
        return nullptr;
      }
      case 'E': {
        if (state_ != State::velocity) return "STATE";
        // a schedule longer than the buffer is streamed: its other segments follow E
        const bool streamed = m.args[0] > static_cast<std::int64_t>(limits_.max_segments);
        if (segments_.empty() || (!streamed && m.args[0] != static_cast<std::int64_t>(segments_.size())))
          return "COUNT";
        std::int64_t total = 0;  // bounded by the rate checks; checked all the same
        for (const WireSegment& s : segments_)
          if (__builtin_add_overflow(total, s.steps, &total)) return "RANGE";
        if (streamed) {
          // the sum is checked when the last segment arrives; one out of reach never matches
          const std::int64_t reach = max_milli_ * limits_.max_segment_us / 1000000000;  // ≤ 1e9 · 2^32
          if (m.args[0] > static_cast<std::int64_t>(max_streamed_segments) || m.args[1] > reach || m.args[1] < -reach)
            return "RANGE";
        } else if (m.args[1] != total) {
          return "COUNT";
        }
        if (!(std::abs(schedule_reference(now) - reference(now)) <= max_takeover_steps)) return "RANGE";
        schedule_count_ = static_cast<std::size_t>(m.args[0]);
        schedule_total_ = m.args[1];
        received_total_ = total;
        update_cleared();
        if (underrun_reached(now)) {  // too few segments to run on from here: the host sends more, then E again
          schedule_count_ = cleared_ = 0;
          return "COUNT";
        }
        state_ = State::schedule;
        return nullptr;
      }
      case 'X':
        if (state_ == State::velocity || state_ == State::schedule || state_ == State::underrun) {
          held_ = reference(now);
          state_ = State::done;
        }
        rate_milli_ = 0;
        clear_schedule();
        return nullptr;
    }
    return "SYNTAX";
  }

  DriveLimits limits_;
  std::int64_t max_milli_ = 0;
  State state_ = State::idle;
  std::vector<WireSegment> segments_;  ///< held: segments first_ … first_ + size − 1
  std::size_t first_ = 0;              ///< finished and forgotten before these
  std::int64_t base_end_ = 0;          ///< end_us of segment first_ − 1 (0 if none)
  std::int64_t base_position_ = 0;     ///< Σ steps before first_
  std::size_t schedule_count_ = 0;     ///< E's count
  std::size_t cleared_ = 0;
  std::int64_t received_total_ = 0, schedule_total_ = 0;
  Ramp under_;                   ///< the underrun's
  std::int64_t rate_milli_ = 0;  ///< under V: r(t) = p0_ + rate·(t − t0_)
  double p0_ = 0;
  std::int64_t t0_ = 0;
  double held_ = 0;  ///< the position kept by X
  bool have_last_ = false;
  std::uint32_t last_seq_ = 0;
  std::string last_line_;  ///< the last executed line without its terminator
  std::size_t executed_ = 0;
};

}  // namespace swayless::stepper
