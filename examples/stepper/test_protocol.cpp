// The SWL1 line protocol (CRC-16 framing) without hardware: framing, parsing, schedule conversion,
// the reference receiver, and StepperLink's ack/retry logic over an in-memory wire.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "stepper/link.hpp"
#include "stepper/protocol.hpp"
#include "test_helpers.hpp"

using namespace swayless::stepper;
using Catch::Matchers::Contains;
using stepper_test::ModelTransport;
using stepper_test::rig_profile;

TEST_CASE("protocol: framing and checksum", "[stepper][protocol]") {
  // CRC-16/CCITT-FALSE: the standard check value, and the empty body (the init value)
  CHECK(checksum("123456789") == 0x29B1);
  CHECK(checksum("") == 0xFFFF);
  CHECK(frame_line("Z 1") == "Z 1*7507\n");
  CHECK(encode_zero(1) == "Z 1*7507\n");
  const std::string s = encode_segment(7, 2, 2500000, -1234);
  CHECK(s.rfind("S 7 2 2500000 -1234*", 0) == 0);
  CHECK(s.size() == std::string("S 7 2 2500000 -1234*CCCC\n").size());
  const ParseResult p = parse_line(s);
  REQUIRE(p.ok());
  CHECK(p.message.command == 'S');
  CHECK(p.message.seq == 7);
  REQUIRE(p.message.args.size() == 3);
  CHECK(p.message.args[0] == 2);
  CHECK(p.message.args[1] == 2500000);
  CHECK(p.message.args[2] == -1234);
  CHECK(encode(p.message) == s);
  // CRLF is accepted; lower-case hex is not (the spec says upper-case)
  CHECK(parse_line("Z 1*7507\r\n").ok());
  CHECK(parse_line("V 2 600000*0073").ok());
  CHECK(parse_line("V 2 600000*0073\n").ok());
  CHECK(parse_line("A 1*C695").ok());
  CHECK(parse_line("A 1*c695").error == ParseError::no_checksum);
  const ParseResult n = parse_line(encode_nack(9, "COUNT"));
  REQUIRE(n.ok());
  CHECK(n.message.command == 'N');
  CHECK(n.message.reason == "COUNT");
  CHECK(n.message.args.empty());
  CHECK(encode(n.message) == encode_nack(9, "COUNT"));
}

TEST_CASE("protocol: malformed lines", "[stepper][protocol]") {
  CHECK(parse_line("Z 1*7508").error == ParseError::bad_checksum);
  CHECK(parse_line("Z 1").error == ParseError::no_checksum);
  CHECK(parse_line("Z 1*75").error == ParseError::no_checksum);  // the old two-digit field
  CHECK(parse_line("Z 1*G507").error == ParseError::no_checksum);
  CHECK(parse_line("Z 1*07507").error == ParseError::no_checksum);  // five digits
  CHECK(parse_line(frame_line("Z  1")).error == ParseError::syntax);
  CHECK(parse_line(frame_line("Z")).error == ParseError::syntax);
  CHECK(parse_line(frame_line("ZZ 1")).error == ParseError::syntax);
  CHECK(parse_line(frame_line("V 1 12X")).error == ParseError::syntax);
  CHECK(parse_line(frame_line("V")).error == ParseError::syntax);
  CHECK(parse_line(frame_line("V -1 5")).error == ParseError::syntax);
  CHECK(parse_line(frame_line("V 1 5 ")).error == ParseError::syntax);
  CHECK(parse_line(frame_line(" V 1 5")).error == ParseError::syntax);
  CHECK(parse_line(std::string(100, 'A')).error == ParseError::too_long);
}

TEST_CASE("protocol: the rig's schedule on the wire loses no step", "[stepper][protocol]") {
  const auto profile = rig_profile();
  const auto st = profile.switch_times();
  CHECK(st[0] == Approx(0.735).margin(5e-4));
  CHECK(st[4] == Approx(3.971).margin(1e-3));  // the paper rounds 3.9704
  const auto wire = to_wire_segments(swayless::to_step_segments(profile));
  REQUIRE(wire.size() == 5);
  std::int64_t total = 0;
  for (std::size_t i = 0; i < wire.size(); ++i) {
    CHECK(wire[i].index == static_cast<std::int64_t>(i));
    CHECK(wire[i].end_us == std::llround(st[i] * 1e6));
    CHECK(std::abs(wire[i].rate) <= 2400 * 1.01);  // v_max = 240 mm/s = 2400 steps/s
    CHECK(wire[i].rate == Approx(profile.velocities()[i] * 10).epsilon(0.01));
    total += wire[i].steps;
  }
  CHECK(total == 6000);  // round(600 mm × 10 steps/mm)
  // cumulative positions at the switches are the rounded exact ones
  std::int64_t cum = 0;
  for (std::size_t i = 0; i < wire.size(); ++i) {
    cum += wire[i].steps;
    CHECK(cum == std::llround(profile.position(st[i]) * 10));
  }
}

TEST_CASE("protocol: limits are checked and named", "[stepper][protocol]") {
  DriveLimits slow;
  slow.max_step_rate = 2000;
  CHECK_THROWS_WITH(to_wire_segments(swayless::to_step_segments(rig_profile()), slow),
                    Contains("segment 2") && Contains("2399.08") && Contains("2000"));
  CHECK_THROWS_WITH(millisteps_per_s(350, swayless::StepperGeometry{}), Contains("3500") && Contains("3000"));
  CHECK(millisteps_per_s(60, swayless::StepperGeometry{}) == 600000);
  CHECK(millisteps_per_s(-60, swayless::StepperGeometry{}) == -600000);
  DriveLimits tiny;
  tiny.max_segments = 3;
  CHECK_THROWS_WITH(to_wire_segments(swayless::to_step_segments(rig_profile()), tiny), Contains("5 segments"));
  DriveLimits bad;
  bad.max_step_rate = 0;
  CHECK_THROWS_WITH(to_wire_segments(swayless::to_step_segments(rig_profile()), bad), Contains("max_step_rate"));
}

TEST_CASE("device model: states, checks and retries", "[stepper][device]") {
  DeviceModel d;
  CHECK(d.handle(encode_zero(1)) == encode_ack(1));
  CHECK(d.handle(encode_velocity(2, 600000)) == encode_ack(2));
  CHECK(d.state() == DeviceModel::State::velocity);
  CHECK(d.reference(500000) == Approx(300));  // 600 steps/s for 0.5 s
  CHECK(d.handle(encode_segment(3, 1, 100, 5)) == encode_nack(3, "ORDER"));
  CHECK(d.handle(encode_segment(3, 0, 735000, 441)) == encode_ack(3));
  CHECK(d.handle(encode_segment(3, 0, 735000, 441)) == encode_ack(3));  // repeated seq: re-ack only
  CHECK(d.segments().size() == 1);
  CHECK(d.handle(encode_segment(4, 1, 700000, 5)) == encode_nack(4, "RANGE"));
  CHECK(d.handle(encode_segment(4, 1, 1471000, 1323)) == encode_ack(4));
  CHECK(d.handle(encode_end(5, 2, 1000)) == encode_nack(5, "COUNT"));
  CHECK(d.handle(encode_end(5, 2, 1764)) == encode_ack(5));
  CHECK(d.state() == DeviceModel::State::schedule);
  CHECK(d.reference(735000) == Approx(441));
  CHECK(d.reference(1471000) == Approx(1764));
  CHECK(d.reference(9000000) == Approx(1764));
  CHECK(d.handle("garbage") == encode_nack(0, "SYNTAX"));
  CHECK(d.handle("Z 9*0000") == encode_nack(0, "CHECKSUM"));
  CHECK(d.handle("Z 9*00") == encode_nack(0, "SYNTAX"));
  const ParseResult q = parse_line(d.handle(encode_query(6), 735000));
  REQUIRE(q.ok());
  CHECK(q.message.command == 'P');
  CHECK(q.message.args == std::vector<std::int64_t>{735000, 441, 2});
}

TEST_CASE("device model: a schedule sent mid-step takes over without a jump", "[stepper][device]") {
  const auto profile = rig_profile();
  const auto wire = to_wire_segments(swayless::to_step_segments(profile));
  DeviceModel d;
  d.handle(encode_zero(1));
  d.handle(encode_velocity(2, millisteps_per_s(60, swayless::StepperGeometry{})));
  const std::int64_t lock_us = 600000;  // the shaper locks at t = 0.6 s < T1
  const double before = d.reference(lock_us);
  std::uint32_t seq = 3;
  std::int64_t total = 0;
  for (const auto& w : wire) {
    REQUIRE(d.handle(encode_segment(seq, w.index, w.end_us, w.steps)) == encode_ack(seq));
    ++seq;
    total += w.steps;
  }
  REQUIRE(d.handle(encode_end(seq, 5, total)) == encode_ack(seq));
  CHECK(std::abs(d.reference(lock_us) - before) < 1.0);
  CHECK(d.reference(wire.back().end_us) == Approx(6000));
}

TEST_CASE("StepperLink: the whole move over an in-memory wire", "[stepper][link]") {
  ModelTransport wire;
  StepperLink link(wire);
  link.zero();
  link.start(60);  // K·v_max
  CHECK(wire.device.velocity_millisteps() == 600000);
  const std::int64_t total = link.send_schedule(rig_profile());
  CHECK(total == 6000);
  CHECK(wire.device.schedule_complete());
  CHECK(wire.device.segments().size() == 5);
  CHECK(link.retries_used() == 0);
  const Message q = link.query();
  CHECK(q.command == 'P');
  link.stop();
  CHECK(wire.device.state() == DeviceModel::State::done);
  // schedule_lines is what went over the wire
  const auto lines = link.schedule_lines(rig_profile(), 100);
  REQUIRE(lines.size() == 6);
  CHECK(lines.back() == encode_end(105, 5, 6000));
}

TEST_CASE("StepperLink: corrupted lines are retried, a silent device is an error", "[stepper][link]") {
  ModelTransport noisy;
  noisy.corrupt_first_n = 2;  // the device answers N 0 CHECKSUM twice
  StepperLink link(noisy);
  link.zero();
  CHECK(link.retries_used() == 2);
  CHECK(noisy.device.commands_executed() == 1);

  ModelTransport dead;
  dead.dead = true;
  LinkConfig c;
  c.ack_timeout = std::chrono::milliseconds(5);
  c.retries = 1;
  StepperLink silent(dead, c);
  CHECK_THROWS_WITH(silent.zero(), Contains("Z 1*7507") && Contains("2 attempts"));
  CHECK(dead.lines_sent == 2);
}

TEST_CASE("StepperLink: setup validation names the value", "[stepper][link]") {
  ModelTransport wire;
  LinkConfig c;
  c.geometry.steps_per_rev = 0;
  CHECK_THROWS_WITH(StepperLink(wire, c), Contains("steps_per_rev"));
  c = LinkConfig{};
  c.retries = -1;
  CHECK_THROWS_WITH(StepperLink(wire, c), Contains("retries") && Contains("-1"));
  c = LinkConfig{};
  c.limits.max_step_rate = -3;
  CHECK_THROWS_WITH(StepperLink(wire, c), Contains("max_step_rate") && Contains("-3"));
  StepperLink link(wire);
  CHECK_THROWS_WITH(link.start(500), Contains("5000") && Contains("max_step_rate"));
  CHECK(wire.lines_sent == 0);  // validated before sending
}
