// libFuzzer target: the SWL1 decoder (parse_line) and the reference receiver
// (DeviceModel) on arbitrary input, with their invariants checked by abort().
//
// The input is split into lines at '\n'. Each line is
//   "@<digits>"  advance the device clock by that many µs (saturating)
//   "#<body>"    <body> framed with its correct CRC and sent (so the fuzzer gets past
//                the CRC to the grammar and the device's logic)
//   otherwise    sent as it is (framing, CRC and length checks)
// Everything runs on two devices: the default DriveLimits and a small one (3 segments,
// 1000 steps/s, a 10 s clock) whose buffer and clock ends are easy to reach.
//
// Invariants:
//  - nothing crashes or throws; every reply parses, is A, N or P, and carries the
//    line's seq (or 0 for an unreadable line or seq 0);
//  - a parsed line is the canonical encoding of its message, and re-encoding it gives
//    a line that parses to the same message;
//  - the sequence rules (protocol.hpp) hold: a well-formed X or Z is always acked; a
//    different V/S/E whose seq is not newer than the last executed one is refused with
//    SEQ; a byte-identical retry is acked without executing; a refusal changes nothing;
//  - the rate, the segments, the end times and the position never exceed the DriveLimits;
//  - a step generator that follows round(reference(t)) never has to step faster than
//    max_step_rate (one step of slack for rounding, one more when E takes over), and the
//    position a Q reports is exactly the steps it has issued since Z;
//  - after an accepted X the device is stopped: no rate, and the reference holds.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

#include "stepper/protocol.hpp"

namespace {

using swayless::stepper::DeviceModel;
using swayless::stepper::DriveLimits;
using swayless::stepper::Message;
using swayless::stepper::ParseResult;
using State = DeviceModel::State;

[[noreturn]] void fail(const char* what, std::string_view line) {
  std::fprintf(stderr, "fuzz_swl1: invariant violated: %s\n  line: '", what);
  for (char c : line) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (u >= 0x20 && u < 0x7F)
      std::fputc(u, stderr);
    else
      std::fprintf(stderr, "\\x%02X", u);
  }
  std::fprintf(stderr, "'\n");
  std::abort();
}
#define FUZZ_CHECK(cond, line)      \
  do {                              \
    if (!(cond)) fail(#cond, line); \
  } while (0)

/// <body>*CCCC\n for any bytes (frame_line refuses bodies that would not parse).
std::string framed(std::string_view body) {
  static const char hex[] = "0123456789ABCDEF";
  const std::uint16_t c = swayless::stepper::checksum(body);
  std::string line(body);
  line += '*';
  for (int shift = 12; shift >= 0; shift -= 4) line += hex[(c >> shift) & 15];
  line += '\n';
  return line;
}

/// Decoder invariants on any line.
void check_decoder(std::string_view line) {
  const ParseResult p = swayless::stepper::parse_line(line);
  if (!p.ok()) return;
  const std::string_view text = swayless::stepper::strip_terminator(line);
  FUZZ_CHECK(text.size() <= swayless::stepper::max_line_length, line);
  const std::string again = swayless::stepper::encode(p.message);
  FUZZ_CHECK(again.substr(0, again.size() - 1) == text, line);  // canonical: the only encoding
  const ParseResult q = swayless::stepper::parse_line(again);
  FUZZ_CHECK(q.ok() && q.message == p.message, line);
}

/// One device, its own clock and step generator, and an independent oracle of the seq rules.
class Harness {
 public:
  explicit Harness(const DriveLimits& limits)
      : dev_(limits),
        limits_(limits),
        rate_bound_(std::max(limits.max_step_rate, static_cast<double>(limits.max_millisteps_per_s()) * 1e-3)) {}

  void advance(std::int64_t dt_us) {
    const std::int64_t before = dev_.clock(clock_);
    clock_ = dev_.state() == State::idle ? 0 : std::min<std::int64_t>(clock_ + dt_us, std::int64_t{1} << 40);
    const std::int64_t dt = dev_.clock(clock_) - before;
    step_to(static_cast<double>(dt) * 1e-6 * rate_bound_ + 1.0, "@advance");
    check_limits("@advance");
  }

  void send(std::string_view line) {
    if (dev_.state() == State::idle) clock_ = 0;
    const ParseResult in = swayless::stepper::parse_line(line);
    const State state_before = dev_.state();
    const double ref_before = dev_.reference(clock_);
    const std::size_t segments_before = dev_.segments().size();
    const std::size_t executed_before = dev_.commands_executed();
    const std::int64_t rate_before = dev_.velocity_millisteps();

    const std::string reply_line = dev_.handle(line, clock_);
    const ParseResult reply = swayless::stepper::parse_line(reply_line);
    FUZZ_CHECK(reply.ok(), line);
    const Message& r = reply.message;
    FUZZ_CHECK(r.command == 'A' || r.command == 'N' || r.command == 'P', line);

    bool executed = false;
    if (!in.ok()) {
      FUZZ_CHECK(r.command == 'N' && r.seq == 0, line);
      FUZZ_CHECK(r.reason == (in.error == swayless::stepper::ParseError::bad_checksum ? "CHECKSUM" : "SYNTAX"), line);
    } else {
      const Message& m = in.message;
      const char c = m.command;
      const std::size_t arity = c == 'V' ? 1 : c == 'E' ? 2 : c == 'S' ? 3 : 0;
      const bool known = c == 'Z' || c == 'V' || c == 'S' || c == 'E' || c == 'X' || c == 'Q';
      const std::string_view text = swayless::stepper::strip_terminator(line);
      if (!known || m.args.size() != arity) {
        FUZZ_CHECK(r.command == 'N' && r.seq == m.seq && r.reason == "SYNTAX", line);
      } else if (m.seq == 0) {
        FUZZ_CHECK(r.command == 'N' && r.seq == 0 && r.reason == "SEQ", line);
      } else if (c == 'Q') {
        FUZZ_CHECK(r.command == 'P' && r.seq == m.seq && r.args.size() == 3, line);
        FUZZ_CHECK(r.args[0] == (state_before == State::idle ? 0 : dev_.clock(clock_)), line);
        FUZZ_CHECK(r.args[1] == motor_, line);  // the position reported = the steps issued since Z
        // a streamed schedule's underrun is decided at the line's time, before the reply
        FUZZ_CHECK(r.args[2] == static_cast<std::int64_t>(state_before) ||
                       (state_before == State::schedule && r.args[2] == static_cast<std::int64_t>(State::underrun)),
                   line);
      } else if (have_last_ && text == last_line_) {
        FUZZ_CHECK(r.command == 'A' && r.seq == m.seq, line);  // a retry: acked, not executed
      } else if (c == 'X' || c == 'Z') {
        FUZZ_CHECK(r.command == 'A' && r.seq == m.seq, line);  // never refused
        executed = true;
      } else if (m.seq <= last_seq_) {
        FUZZ_CHECK(r.command == 'N' && r.seq == m.seq && r.reason == "SEQ", line);
      } else {
        FUZZ_CHECK(r.seq == m.seq && (r.command == 'A' || r.command == 'N'), line);
        executed = r.command == 'A';
      }
      if (executed) {
        last_line_.assign(text);
        have_last_ = true;
        last_seq_ = c == 'Z' ? m.seq : std::max(last_seq_, m.seq);
      }
      FUZZ_CHECK(dev_.last_seq() == last_seq_, line);
      if (executed && c == 'X') {
        FUZZ_CHECK(dev_.state() == State::idle || dev_.state() == State::done, line);
        FUZZ_CHECK(dev_.velocity_millisteps() == 0 && dev_.segments().empty(), line);
        FUZZ_CHECK(dev_.reference(clock_) == dev_.reference(limits_.max_segment_us), line);  // holds
      }
      if (executed && c == 'Z') {
        FUZZ_CHECK(dev_.state() == State::idle && dev_.reference(clock_) == 0, line);
        motor_ = 0;  // position := 0 redefines the origin; no step is issued
        clock_ = 0;
      }
      if (executed && c == 'E') {
        FUZZ_CHECK(dev_.state() == State::schedule, line);
        FUZZ_CHECK(std::abs(dev_.reference(clock_) - ref_before) <= DeviceModel::max_takeover_steps + 1e-9, line);
      }
      if (executed && (c == 'V' || c == 'S' || c == 'X')) FUZZ_CHECK(dev_.reference(clock_) == ref_before, line);
    }
    FUZZ_CHECK(dev_.commands_executed() == executed_before + (executed ? 1 : 0), line);
    if (!executed) {  // refused, answered or re-acked: nothing changed (but an underrun seen)
      FUZZ_CHECK(dev_.state() == state_before || (state_before == State::schedule && dev_.state() == State::underrun),
                 line);
      FUZZ_CHECK(dev_.segments().size() == segments_before, line);
      FUZZ_CHECK(dev_.velocity_millisteps() == rate_before && dev_.reference(clock_) == ref_before, line);
    }
    step_to(executed && in.message.command == 'E' ? 2.0 : 1e-9, line);
    check_limits(line);
  }

 private:
  /// The step generator: move to round(reference(clock)), at most `max_steps` away.
  void step_to(double max_steps, std::string_view line) {
    const double ref = dev_.reference(clock_);
    FUZZ_CHECK(std::isfinite(ref), line);
    const std::int64_t target = std::llround(ref);
    const double issued = std::abs(static_cast<double>(target - motor_));
    FUZZ_CHECK(issued <= max_steps + 1e-6 + 1e-12 * std::abs(ref), line);
    motor_ = target;
  }

  void check_limits(std::string_view line) const {
    FUZZ_CHECK(std::abs(dev_.velocity_millisteps()) <= limits_.max_millisteps_per_s(), line);
    FUZZ_CHECK(dev_.schedule_complete() == (dev_.state() == State::schedule), line);
    const auto& segs = dev_.segments();
    FUZZ_CHECK(segs.size() <= limits_.max_segments, line);
    FUZZ_CHECK(dev_.state() != State::schedule || !segs.empty(), line);
    std::int64_t prev = 0;
    for (std::size_t i = 0; i < segs.size(); ++i) {
      // consecutive (a streamed schedule's finished segments are forgotten)
      FUZZ_CHECK(segs[i].index == segs[0].index + static_cast<std::int64_t>(i), line);
      FUZZ_CHECK(segs[i].end_us > prev && segs[i].end_us <= limits_.max_segment_us, line);
      FUZZ_CHECK(std::abs(segs[i].rate) <= limits_.max_step_rate, line);
      FUZZ_CHECK(std::abs(static_cast<double>(segs[i].steps)) <=
                     limits_.max_step_rate * static_cast<double>(segs[i].end_us - prev) * 1e-6 * (1 + 1e-12),
                 line);
      prev = segs[i].end_us;
    }
    // |r(t)| ≤ max rate · t: the reference starts at 0 and never moves faster than the limit
    const double t_now = static_cast<double>(dev_.clock(clock_));
    const double tol = 1e-6 + 1e-12 * limits_.max_position_steps();
    FUZZ_CHECK(std::abs(dev_.reference(clock_)) <= rate_bound_ * t_now * 1e-6 + tol, line);
    FUZZ_CHECK(std::abs(dev_.reference(limits_.max_segment_us)) <=
                   rate_bound_ * static_cast<double>(limits_.max_segment_us) * 1e-6 + tol,
               line);
  }

  DeviceModel dev_;
  DriveLimits limits_;
  double rate_bound_;
  std::int64_t clock_ = 0;  ///< µs since the clock start (0 while idle)
  std::int64_t motor_ = 0;  ///< steps issued since Z
  bool have_last_ = false;
  std::uint32_t last_seq_ = 0;
  std::string last_line_;
};

DriveLimits small_limits() {
  DriveLimits l;
  l.max_step_rate = 1000;
  l.max_segment_us = 10000000;
  l.max_segments = 3;
  return l;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  Harness devices[] = {Harness(DriveLimits{}), Harness(small_limits())};
  std::size_t i = 0;
  while (i < input.size()) {
    const std::size_t nl = input.find('\n', i);
    const std::size_t end = nl == std::string_view::npos ? input.size() : nl + 1;
    const std::string_view piece = input.substr(i, end - i);  // with its '\n', if any
    i = end;
    if (!piece.empty() && piece[0] == '@') {
      std::int64_t dt = 0;
      for (char c : piece.substr(1)) {
        if (c < '0' || c > '9') break;
        dt = std::min<std::int64_t>(dt * 10 + (c - '0'), std::int64_t{1} << 40);
      }
      for (Harness& h : devices) h.advance(dt);
      continue;
    }
    std::string line;
    if (!piece.empty() && piece[0] == '#') {
      std::string_view body = piece.substr(1);
      if (!body.empty() && body.back() == '\n') body.remove_suffix(1);
      line = framed(body);
    } else {
      line.assign(piece);
    }
    check_decoder(line);
    for (Harness& h : devices) h.send(line);
  }
  return 0;
}
