// Regression tests for the decoder's and the device model's input validation:
// integer overflow, physical limits, sequence-number rules, the CRC's error
// detection, and byte-level hygiene (length, NUL, non-ASCII, '+', leading zeros).
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "stepper/link.hpp"
#include "stepper/protocol.hpp"
#include "test_helpers.hpp"

using namespace swayless::stepper;
using Catch::Matchers::Contains;

namespace {

/// The position a Q reply reports.
std::int64_t queried_position(DeviceModel& d, std::uint32_t seq, std::int64_t now_us) {
  const ParseResult q = parse_line(d.handle(encode_query(seq), now_us));
  REQUIRE(q.ok());
  REQUIRE(q.message.command == 'P');
  REQUIRE(q.message.args.size() == 3);
  return q.message.args[1];
}

/// A random valid host line: what the encoder can produce.
std::string random_line(std::mt19937_64& rng) {
  std::uniform_int_distribution<int> pick(0, 5);
  std::uniform_int_distribution<std::uint32_t> seq(1, UINT32_MAX);
  std::uniform_int_distribution<std::int64_t> any(INT64_MIN, INT64_MAX);
  std::uniform_int_distribution<std::int64_t> small(-3000000, 3000000);
  auto arg = [&] { return (rng() & 1) ? any(rng) : small(rng); };
  switch (pick(rng)) {
    case 0: return encode_zero(seq(rng));
    case 1: return encode_velocity(seq(rng), arg());
    case 2: return encode_segment(seq(rng), arg(), arg(), arg());
    case 3: return encode_end(seq(rng), arg(), arg());
    case 4: return encode_stop(seq(rng));
    default: return encode_nack(seq(rng), "RANGE");
  }
}

}  // namespace

TEST_CASE("hardening: integers are parsed exactly, out of int64 is a syntax error", "[stepper][hardening]") {
  // the reported defect: 9999999999999999999 wrapped to -8.4e18 steps/s
  CHECK(parse_line(frame_line("V 1 9999999999999999999")).error == ParseError::syntax);
  CHECK(parse_line("V 1 9999999999999999999*4E3D").error == ParseError::syntax);
  CHECK(parse_line(frame_line("V 1 99999999999999999999")).error == ParseError::syntax);
  CHECK(parse_line(frame_line("V 1 9223372036854775808")).error == ParseError::syntax);   // INT64_MAX + 1
  CHECK(parse_line(frame_line("V 1 -9223372036854775809")).error == ParseError::syntax);  // INT64_MIN - 1
  const ParseResult max = parse_line(frame_line("V 1 9223372036854775807"));
  REQUIRE(max.ok());
  CHECK(max.message.args[0] == INT64_MAX);
  const ParseResult min = parse_line(frame_line("V 1 -9223372036854775808"));
  REQUIRE(min.ok());
  CHECK(min.message.args[0] == INT64_MIN);
  // seq: 0 … 4294967295 on the wire
  CHECK(parse_line(frame_line("Q 4294967295")).ok());
  CHECK(parse_line(frame_line("Q 4294967296")).error == ParseError::syntax);
  CHECK(parse_line(frame_line("Q 18446744073709551617")).error == ParseError::syntax);
  // the device refuses out-of-range values instead of wrapping them
  DeviceModel d;
  CHECK(d.handle(encode_zero(1)) == encode_ack(1));
  CHECK(d.handle(frame_line("V 2 9999999999999999999")) == encode_nack(0, "SYNTAX"));
  CHECK(d.handle(encode_velocity(2, INT64_MIN)) == encode_nack(2, "RANGE"));
  CHECK(d.handle(encode_velocity(2, INT64_MAX)) == encode_nack(2, "RANGE"));
  CHECK(d.state() == DeviceModel::State::idle);
}

TEST_CASE("hardening: rates, end times and sums are bounded by the DriveLimits", "[stepper][hardening]") {
  DeviceModel d;  // 3000 steps/s, clock range 1 h, 32 segments
  REQUIRE(d.handle(encode_zero(1)) == encode_ack(1));
  CHECK(d.handle(encode_velocity(2, 3000001)) == encode_nack(2, "RANGE"));
  CHECK(d.handle(encode_velocity(2, -3000001)) == encode_nack(2, "RANGE"));
  CHECK(d.handle(encode_velocity(2, -3000000)) == encode_ack(2));
  CHECK(d.handle(encode_velocity(3, 0)) == encode_ack(3));
  // the reported defect: two INT64_MAX segments, then E with the wrapped sum -2
  CHECK(d.handle(encode_segment(4, 0, 1, INT64_MAX)) == encode_nack(4, "RANGE"));
  CHECK(d.handle(encode_segment(4, 0, 1, INT64_MIN)) == encode_nack(4, "RANGE"));
  CHECK(d.handle(encode_segment(5, 1, 2, INT64_MAX)) == encode_nack(5, "ORDER"));
  CHECK(d.handle(encode_end(6, 2, -2)) == encode_nack(6, "COUNT"));
  CHECK(queried_position(d, 7, 1000000) == 0);
  // a segment's rate: 3000 steps in 1 s is the limit, one more is refused
  CHECK(d.handle(encode_segment(8, 0, 1000000, 3001)) == encode_nack(8, "RANGE"));
  CHECK(d.handle(encode_segment(8, 0, 1000000, -3001)) == encode_nack(8, "RANGE"));
  CHECK(d.handle(encode_segment(8, 0, 0, 0)) == encode_nack(8, "RANGE"));   // end_us must be > 0
  CHECK(d.handle(encode_segment(8, 0, -5, 0)) == encode_nack(8, "RANGE"));  // … and increasing
  CHECK(d.handle(encode_segment(8, 0, 1000000, 0)) == encode_ack(8));
  CHECK(d.handle(encode_segment(9, 1, 1000000, 0)) == encode_nack(9, "RANGE"));
  CHECK(d.handle(encode_segment(9, 1, 3600000001LL, 0)) == encode_nack(9, "RANGE"));  // beyond the clock
  CHECK(d.handle(encode_segment(9, 1, INT64_MAX, 0)) == encode_nack(9, "RANGE"));
  CHECK(d.handle(encode_segment(9, 1, 3600000000LL, 10797000)) == encode_ack(9));  // 3000 steps/s: the limit
  CHECK(d.handle(encode_end(10, 2, 10797000)) == encode_ack(10));
  CHECK(d.reference(3600000000LL) == Approx(10797000));
  CHECK(d.reference(INT64_MAX) == Approx(10797000));  // the clock stops at its range
  CHECK(d.reference(INT64_MIN) == 0);
  CHECK(queried_position(d, 11, INT64_MAX) == 10797000);
  CHECK(std::abs(d.reference(INT64_MAX)) <= d.limits().max_position_steps());
  // a full buffer
  DriveLimits two;
  two.max_segments = 2;
  DeviceModel small(two);
  small.handle(encode_zero(1));
  small.handle(encode_velocity(2, 0));
  CHECK(small.handle(encode_segment(3, 0, 10, 0)) == encode_ack(3));
  CHECK(small.handle(encode_segment(4, 1, 20, 0)) == encode_ack(4));
  CHECK(small.handle(encode_segment(5, 2, 30, 0)) == encode_nack(5, "FULL"));
}

TEST_CASE("hardening: the host's checked schedule is exactly what the device accepts", "[stepper][hardening]") {
  const auto steps = swayless::to_step_segments(stepper_test::rig_profile());
  double fastest = 0;
  for (const auto& w : to_wire_segments(steps)) fastest = std::max(fastest, std::abs(w.rate));
  CHECK(fastest == Approx(2399.08).margin(0.01));
  for (const double limit : {fastest, std::nextafter(fastest, 0.0)}) {
    DriveLimits tight;
    tight.max_step_rate = limit;
    const bool host_ok = limit == fastest;
    if (!host_ok) CHECK_THROWS_WITH(to_wire_segments(steps, tight), Contains("segment 2"));
    DriveLimits loose;  // to send what the tight host would refuse
    const auto wire = to_wire_segments(steps, loose);
    DeviceModel d(tight);
    REQUIRE(d.handle(encode_zero(1)) == encode_ack(1));
    REQUIRE(d.handle(encode_velocity(2, 600000)) == encode_ack(2));
    std::uint32_t seq = 2;
    std::size_t accepted = 0;
    for (const auto& w : wire) {
      ++seq;
      if (d.handle(encode_segment(seq, w.index, w.end_us, w.steps)) == encode_ack(seq)) ++accepted;
    }
    CHECK(accepted == (host_ok ? 5u : 2u));  // the device stops at segment 2 when the host would have
  }
}

TEST_CASE("hardening: bad limits are refused by name", "[stepper][hardening]") {
  DriveLimits l;
  l.max_step_rate = 2e6;
  CHECK_THROWS_WITH(DeviceModel(l), Contains("max_step_rate") && Contains("2000000"));
  l = DriveLimits{};
  l.max_segment_us = 0;
  CHECK_THROWS_WITH(DeviceModel(l), Contains("max_segment_us") && Contains("got 0"));
  l.max_segment_us = 4294967296LL;
  CHECK_THROWS_WITH(DeviceModel(l), Contains("max_segment_us") && Contains("4294967296"));
  l = DriveLimits{};
  l.max_segments = 0;
  CHECK_THROWS_WITH(DeviceModel(l), Contains("max_segments") && Contains("got 0"));
  CHECK_THROWS_WITH(to_wire_segments(swayless::to_step_segments(stepper_test::rig_profile()), l),
                    Contains("max_segments"));
}

TEST_CASE("hardening: a different command reusing a seq is refused, a stop never is", "[stepper][hardening]") {
  DeviceModel d;
  REQUIRE(d.handle(encode_zero(1)) == encode_ack(1));
  REQUIRE(d.handle(encode_velocity(7, 1000)) == encode_ack(7));
  // the reported defect: X 7 was acked as a "retry" and the motor kept moving
  CHECK(d.handle(encode_stop(7), 2000000) == encode_ack(7));
  CHECK(d.state() == DeviceModel::State::done);
  CHECK(d.velocity_millisteps() == 0);
  CHECK(d.reference(2000000) == Approx(2));  // 1 step/s for 2 s: kept, not moving
  CHECK(d.reference(9000000) == Approx(2));
  // a different V/S/E whose seq is not newer is refused and changes nothing
  CHECK(d.handle(encode_velocity(7, 1000), 2000000) == encode_nack(7, "SEQ"));
  CHECK(d.handle(encode_velocity(7, 2000), 2000000) == encode_nack(7, "SEQ"));
  CHECK(d.handle(encode_velocity(3, 2000), 2000000) == encode_nack(3, "SEQ"));
  CHECK(d.state() == DeviceModel::State::done);
  // a stop with an old seq still stops
  REQUIRE(d.handle(encode_velocity(8, 1000), 2000000) == encode_ack(8));
  CHECK(d.handle(encode_stop(2), 3000000) == encode_ack(2));
  CHECK(d.state() == DeviceModel::State::done);
  CHECK(d.reference(5000000) == Approx(3));
  CHECK(d.last_seq() == 8);  // X does not move the numbering back
  CHECK(d.handle(encode_velocity(8, 1000), 3000000) == encode_nack(8, "SEQ"));
  // a byte-identical retry of the last executed line is re-acked, not executed again
  REQUIRE(d.handle(encode_velocity(9, 1000), 3000000) == encode_ack(9));
  const std::size_t executed = d.commands_executed();
  CHECK(d.handle(encode_velocity(9, 1000), 4000000) == encode_ack(9));
  const std::string crlf = encode_velocity(9, 1000).substr(0, encode_velocity(9, 1000).size() - 1) + "\r\n";
  CHECK(d.handle(crlf, 4000000) == encode_ack(9));  // "\r\n" is the same line
  CHECK(d.commands_executed() == executed);
  CHECK(d.reference(4000000) == Approx(4));  // still the V from t = 3 s
  // Q is answered whatever its seq and changes nothing
  CHECK(queried_position(d, 1, 4000000) == 4);
  CHECK(d.last_seq() == 9);
  // seq 0 is refused for every command, a stop included (the spec's range is 1 … 4294967295)
  CHECK(d.handle(frame_line("V 0 0"), 4000000) == encode_nack(0, "SEQ"));
  CHECK(d.handle(frame_line("X 0"), 4000000) == encode_nack(0, "SEQ"));
  CHECK(d.handle(frame_line("Q 0"), 4000000) == encode_nack(0, "SEQ"));
  CHECK(d.state() == DeviceModel::State::velocity);
  // Z is always executed and restarts the numbering: a restarted host begins with Z 1
  CHECK(d.handle(encode_zero(1), 4000000) == encode_ack(1));
  CHECK(d.last_seq() == 1);
  CHECK(d.handle(encode_velocity(2, 1000)) == encode_ack(2));
}

TEST_CASE("hardening: a new StepperLink session on a device that has seen higher seqs", "[stepper][hardening]") {
  stepper_test::ModelTransport wire;
  {
    StepperLink first(wire);
    first.zero();
    first.start(60);
    first.send_schedule(stepper_test::rig_profile());
    first.stop();
    CHECK(first.last_seq() == 9);
  }
  StepperLink second(wire);  // numbering from 1 again
  second.zero();
  second.start(60);
  CHECK(second.send_schedule(stepper_test::rig_profile()) == 6000);
  CHECK(wire.device.schedule_complete());
  // a session that skips zero() is refused by seq, and the error says so
  StepperLink third(wire);
  CHECK_THROWS_WITH(third.start(60), Contains("SEQ"));
  CHECK_THROWS_WITH(second.schedule_lines(stepper_test::rig_profile(), 0), Contains("seq 0"));
  CHECK_THROWS_WITH(second.schedule_lines(stepper_test::rig_profile(), UINT32_MAX - 4), Contains("4294967291"));
  CHECK(second.schedule_lines(stepper_test::rig_profile(), UINT32_MAX - 5).back() == encode_end(UINT32_MAX, 5, 6000));
}

TEST_CASE("hardening: a refused streamed segment changes nothing", "[stepper][hardening]") {
  // fuzz_swl1 found it: S freed the finished segments' slots before its range check, so a
  // refused S still changed what the device held (fuzz_corpus/regress_refused_stream_segment)
  DriveLimits three;
  three.max_step_rate = 1000;
  three.max_segments = 3;
  DeviceModel d(three);
  d.handle(encode_zero(1));
  d.handle(encode_velocity(2, 0));
  REQUIRE(d.handle(encode_segment(3, 0, 100000, 0)) == encode_ack(3));
  REQUIRE(d.handle(encode_segment(4, 1, 200000, 50)) == encode_ack(4));
  REQUIRE(d.handle(encode_segment(5, 2, 300000, 50)) == encode_ack(5));
  REQUIRE(d.handle(encode_end(6, 5, 200)) == encode_ack(6));  // streamed: 5 > 3 slots
  const std::int64_t t = 150000;                              // segment 0 has finished
  const double reference = d.reference(t);
  CHECK(d.handle(encode_segment(7, 3, 300000, 50), t) == encode_nack(7, "RANGE"));   // ends with its predecessor
  CHECK(d.handle(encode_segment(7, 3, 301000, 900), t) == encode_nack(7, "RANGE"));  // 900 steps in 1 ms
  CHECK(d.segments().size() == 3);
  CHECK(d.segments().front().index == 0);  // still held: the refusals forgot nothing
  CHECK(d.reference(t) == Approx(reference));
  CHECK(d.handle(encode_segment(7, 3, 400000, 60), t) == encode_ack(7));  // and accepted (not the last one)
  CHECK(d.segments().front().index == 1);                                 // only now is the finished one forgotten
  // a last segment whose sum is not E's is refused, and changes nothing either
  const std::int64_t t2 = 250000;  // segment 1 has finished
  REQUIRE(d.segments().size() == 3);
  CHECK(d.handle(encode_segment(8, 4, 500000, 41), t2) == encode_nack(8, "COUNT"));
  CHECK(d.segments().size() == 3);
  CHECK(d.segments().front().index == 1);
  CHECK(d.reference(t) == Approx(reference));
  CHECK(d.handle(encode_segment(8, 4, 500000, 40), t2) == encode_ack(8));
  CHECK(d.segments().front().index == 2);
  CHECK(d.segments().size() == 3);
  CHECK(d.reference(500000) == Approx(200));
}

TEST_CASE("hardening: the device's states and a stop that keeps the position", "[stepper][hardening]") {
  DeviceModel d;
  // S and E only while a V runs
  CHECK(d.handle(encode_segment(1, 0, 1000, 0)) == encode_nack(1, "STATE"));
  CHECK(d.handle(encode_end(1, 0, 0)) == encode_nack(1, "STATE"));
  CHECK(d.handle(encode_stop(1)) == encode_ack(1));  // nothing to stop
  CHECK(d.state() == DeviceModel::State::idle);
  CHECK(d.handle(encode_velocity(2, 600000)) == encode_ack(2));  // starts the clock
  // a second V continues from where the first one is: no jump
  CHECK(d.handle(encode_velocity(3, 1200000), 1000000) == encode_ack(3));
  CHECK(d.reference(1000000) == Approx(600));
  CHECK(d.reference(2000000) == Approx(1800));
  CHECK(d.handle(encode_end(4, 0, 0), 2000000) == encode_nack(4, "COUNT"));  // no segments
  // X keeps the position (it used to drop the reference to 0)
  CHECK(d.handle(encode_stop(4), 2500000) == encode_ack(4));
  CHECK(d.reference(2500000) == Approx(2400));
  CHECK(d.reference(3600000000LL) == Approx(2400));
  CHECK(queried_position(d, 5, 3000000) == 2400);
  CHECK(d.handle(encode_segment(5, 0, 1000, 0), 3000000) == encode_nack(5, "STATE"));
  // V after X continues from the kept position
  CHECK(d.handle(encode_velocity(5, -1000000), 3000000) == encode_ack(5));
  CHECK(d.reference(4000000) == Approx(1400));
  // a schedule that would make the reference jump (sent too late) is refused
  DeviceModel late;
  late.handle(encode_zero(1));
  late.handle(encode_velocity(2, 600000));
  REQUIRE(late.handle(encode_segment(3, 0, 735219, 441)) == encode_ack(3));
  REQUIRE(late.handle(encode_segment(4, 1, 1470439, 1324)) == encode_ack(4));
  CHECK(late.handle(encode_end(5, 2, 1765), 1000000) == encode_nack(5, "RANGE"));  // 600 vs 918 steps
  CHECK(late.handle(encode_end(5, 2, 1765), 700000) == encode_ack(5));             // 420 vs 419.9
  CHECK(late.handle(encode_end(6, 2, 1765), 700000) == encode_nack(6, "STATE"));   // once
  CHECK(late.handle(encode_velocity(6, 0), 700000) == encode_nack(6, "STATE"));
  CHECK(late.handle(encode_stop(6), 800000) == encode_ack(6));
  CHECK(late.reference(900000) == Approx(late.reference(800000)));
}

TEST_CASE("hardening: bytes, length and number forms", "[stepper][hardening]") {
  // at most 80 bytes before the terminator: the longest encodable line is exactly 80
  const std::string longest = encode_segment(UINT32_MAX, INT64_MIN, INT64_MIN, INT64_MIN);
  CHECK(longest.size() == 81);
  CHECK(parse_line(longest).ok());
  CHECK(parse_line(longest + "\r\n").error == ParseError::too_long);  // "\n\r\n": one terminator only
  CHECK(parse_line(std::string(81, 'Z')).error == ParseError::too_long);
  CHECK_THROWS_WITH(frame_line(std::string(76, 'Z')), Contains("76") && Contains("75"));
  CHECK_THROWS_WITH(encode('V', 1, {INT64_MIN, INT64_MIN, INT64_MIN, INT64_MIN}), Contains("exceeds"));
  CHECK_THROWS_WITH(frame_line("v 1"), Contains("118"));
  // bytes outside A-Z 0-9 '-' ' ' are refused even under a correct CRC
  auto framed = [](const std::string& body) {  // frame_line without its checks
    static const char hex[] = "0123456789ABCDEF";
    const std::uint16_t c = checksum(body);
    return body + '*' + hex[c >> 12] + hex[(c >> 8) & 15] + hex[(c >> 4) & 15] + hex[c & 15];
  };
  CHECK(parse_line(framed(std::string("Z 1\0", 4))).error == ParseError::syntax);
  CHECK(parse_line(framed(std::string("Z\0 1", 4))).error == ParseError::syntax);
  CHECK(parse_line(framed("Z 1\xC3\xA9")).error == ParseError::syntax);
  CHECK(parse_line(framed("Z\t1")).error == ParseError::syntax);
  CHECK(parse_line(framed("Z 1\r")).error == ParseError::syntax);
  CHECK(parse_line(framed("Z 1\n")).error == ParseError::syntax);
  CHECK(parse_line(framed("Z 1*")).error == ParseError::syntax);
  CHECK(parse_line(framed("z 1")).error == ParseError::syntax);
  CHECK(parse_line(framed("")).error == ParseError::syntax);
  CHECK(parse_line(framed("V 1 +5")).error == ParseError::syntax);
  CHECK(parse_line(framed("V +1 5")).error == ParseError::syntax);
  CHECK(parse_line(framed("V 1 05")).error == ParseError::syntax);
  CHECK(parse_line(framed("V 01 5")).error == ParseError::syntax);
  CHECK(parse_line(framed("V 1 -0")).error == ParseError::syntax);
  CHECK(parse_line(framed("V 1 -")).error == ParseError::syntax);
  CHECK(parse_line(framed("V 1 --5")).error == ParseError::syntax);
  CHECK(parse_line(framed("V 1 5-")).error == ParseError::syntax);
  CHECK(parse_line(framed("V 1 0")).ok());
  CHECK(parse_line(framed("V 1 -10")).ok());
  CHECK(parse_line(framed("N 1")).error == ParseError::syntax);
  CHECK(parse_line(framed("N 1 5")).error == ParseError::syntax);
  CHECK(parse_line(framed("N 1 RANGE 5")).error == ParseError::syntax);
  CHECK(parse_line(framed("N 1 R4NGE")).error == ParseError::syntax);
  CHECK(parse_line(framed("V 1 RANGE")).error == ParseError::syntax);
  // terminators: "\n" or "\r\n", nothing else
  CHECK(parse_line("Z 1*7507\r\r\n").error == ParseError::no_checksum);
  CHECK(parse_line("Z 1*7507\n\n").error == ParseError::no_checksum);
  CHECK(parse_line("\n").error == ParseError::no_checksum);
  CHECK(parse_line("").error == ParseError::no_checksum);
  CHECK(parse_line("*FFFF").error == ParseError::syntax);  // the empty body's CRC
  // what the device answers
  DeviceModel d;
  CHECK(d.handle(framed(std::string("Z 1\0", 4))) == encode_nack(0, "SYNTAX"));
  CHECK(d.handle(framed("Z 1 5")) == encode_nack(1, "SYNTAX"));
  CHECK(d.handle(framed("A 1")) == encode_nack(1, "SYNTAX"));
  CHECK(d.handle(framed("N 1 SEQ")) == encode_nack(1, "SYNTAX"));
  CHECK(d.commands_executed() == 0);
}

TEST_CASE("hardening: the CRC catches every changed byte and every adjacent swap", "[stepper][hardening]") {
  // the reported defect: XOR gave both lines the checksum 54
  CHECK(frame_line("V 4 2400000") == "V 4 2400000*D8BC\n");
  CHECK(frame_line("V 4 4200000") == "V 4 4200000*F478\n");
  CHECK(parse_line("V 4 4200000*D8BC").error == ParseError::bad_checksum);
  CHECK(parse_line("V 4 2400000*F478").error == ParseError::bad_checksum);

  std::mt19937_64 rng(20240611);
  std::vector<std::string> lines = {
      encode_zero(1),         encode_velocity(2, 600000), encode_segment(3, 0, 735219, 441),
      encode_end(8, 5, 6000), encode_nack(0, "CHECKSUM"), encode_segment(UINT32_MAX, INT64_MIN, INT64_MIN, INT64_MIN)};
  for (int i = 0; i < 200; ++i) lines.push_back(random_line(rng));
  std::size_t substitutions = 0, swaps = 0, undetected = 0;
  for (const std::string& framed : lines) {
    const std::string line = framed.substr(0, framed.size() - 1);  // without the "\n"
    REQUIRE(parse_line(line).ok());
    for (std::size_t i = 0; i < line.size(); ++i) {
      for (int b = 0; b < 256; ++b) {
        if (static_cast<char>(b) == line[i]) continue;
        std::string m = line;
        m[i] = static_cast<char>(b);
        ++substitutions;
        if (parse_line(m).ok()) ++undetected;
      }
      if (i + 1 < line.size() && line[i] != line[i + 1]) {
        std::string m = line;
        std::swap(m[i], m[i + 1]);
        ++swaps;
        if (parse_line(m).ok()) ++undetected;
      }
    }
  }
  CHECK(substitutions > 1000000);
  CHECK(swaps > 4000);
  CHECK(undetected == 0);
}
