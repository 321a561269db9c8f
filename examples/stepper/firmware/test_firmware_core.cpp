// The firmware's C core (swl1_device.c) on the host: the same replies as the protocol's
// reference receiver (DeviceModel) for every line of the fuzz corpus and ~40 000 random
// lines, and the rig's move through StepperLink over the simulated wire (StepperSim):
// 6000 steps, each pulse and each switch against the schedule swayless computed, the
// watchdog's stop, and 1 % of the bytes corrupted or dropped; streamed schedules (the same
// replies as DeviceModel through a small ring, the rig's move ramped at 800 mm/s² pulse by
// pulse, an underrun, the watchdog mid-stream).
#include <dirent.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "stepper/firmware/drive_scenarios.hpp"
#include "stepper/protocol.hpp"
#include "stepper/stepper_sim.hpp"

using namespace swayless::stepper;

namespace {

swl1_limits core_limits(const DriveLimits& l) {
  swl1_limits c = swl1_default_limits();
  c.max_millisteps_per_s = static_cast<std::uint32_t>(l.max_millisteps_per_s());
  c.max_segment_us = static_cast<std::uint32_t>(l.max_segment_us);
  c.max_segments = static_cast<std::uint8_t>(l.max_segments);
  c.watchdog_us = 0;  // DeviceModel has none
  c.min_step_interval_us = 1000000000u / c.max_millisteps_per_s - 25;
  return c;
}

/// The C core and DeviceModel side by side on one line stream.
class Twin {
 public:
  explicit Twin(const DriveLimits& limits) : model_(limits) {
    const swl1_limits c = core_limits(limits);
    REQUIRE(swl1_init(&core_, &c) == 0);
  }

  /// Advances both by dt µs; `dense`: tick the core every 25 µs (else in big strides).
  void advance(std::uint64_t dt, bool dense) {
    const std::uint64_t end = now_ + dt;
    const std::uint64_t stride = dense ? 25 : 600000000ULL;  // 10 min: the 32-bit µs clock never wraps unseen
    while (now_ < end) {
      now_ = std::min(end, now_ + stride);
      swl1_tick(&core_, static_cast<std::uint32_t>(now_));
    }
  }

  /// Sends bytes (lines split at '\n'; a last one without it is ended) to both; returns
  /// false if the replies differ.
  bool send(const std::string& bytes, bool compare_position, std::string* why) {
    for (std::size_t i = 0; i < bytes.size();) {
      const std::size_t nl = bytes.find('\n', i);
      const std::size_t end = nl == std::string::npos ? bytes.size() : nl + 1;
      if (!send_line(bytes.substr(i, end - i), compare_position, why)) return false;
      i = end;
    }
    return bytes.empty() ? send_line("", compare_position, why) : true;
  }

  std::uint64_t now() const noexcept { return now_ - clock_start_; }  ///< device clock, µs (once started)

  std::string last_reply;  ///< DeviceModel's reply to the last line
  std::size_t lines = 0, queries = 0, schedules_taken = 0, segments_taken = 0;
  std::int64_t worst_position_offset = 0;

 private:
  bool send_line(const std::string& line, bool compare_position, std::string* why) {
    const bool was_idle = model_.state() == DeviceModel::State::idle;
    const std::int64_t device_t = was_idle ? 0 : static_cast<std::int64_t>(now_ - clock_start_);
    const std::string expected = model_.handle(line, device_t);
    last_reply = expected;
    std::string got;
    char reply[SWL1_MAX_REPLY];
    for (char c : line) {
      if (swl1_receive_byte(&core_, static_cast<std::uint8_t>(c), static_cast<std::uint32_t>(now_), reply) != 0)
        got += reply;
    }
    if (line.empty() || line.back() != '\n')
      if (swl1_receive_byte(&core_, '\n', static_cast<std::uint32_t>(now_), reply) != 0) got += reply;
    if (was_idle && model_.state() != DeviceModel::State::idle) clock_start_ = now_;
    ++lines;
    if (!line.empty() && expected.rfind("A ", 0) == 0) {
      if (line[0] == 'E') ++schedules_taken;
      if (line[0] == 'S') ++segments_taken;
    }
    if (got == expected) return true;
    const ParseResult e = parse_line(expected), g = parse_line(got);
    if (e.ok() && g.ok() && e.message.command == 'P' && g.message.command == 'P' && e.message.seq == g.message.seq &&
        e.message.args[0] == g.message.args[0] && e.message.args[2] == g.message.args[2]) {
      ++queries;
      const std::int64_t off = std::abs(e.message.args[1] - g.message.args[1]);
      worst_position_offset = std::max(worst_position_offset, off);
      if (!compare_position || off <= 1) return true;
    }
    *why = "line '" + line + "': DeviceModel '" + expected + "', firmware core '" + got + "'";
    return false;
  }

  DeviceModel model_;
  swl1_device core_{};
  std::uint64_t now_ = 0, clock_start_ = 0;
};

std::string framed_any(const std::string& body) {
  static const char hex[] = "0123456789ABCDEF";
  const std::uint16_t c = checksum(body);
  std::string line = body + '*';
  for (int shift = 12; shift >= 0; shift -= 4) line += hex[(c >> shift) & 15];
  return line + '\n';
}

DriveLimits small_limits() {
  DriveLimits l;
  l.max_step_rate = 1000;
  l.max_segment_us = 10000000;
  l.max_segments = 3;
  return l;
}

}  // namespace

TEST_CASE("firmware core: the same replies as DeviceModel on the fuzz corpus", "[stepper][firmware]") {
  DIR* dir = opendir(SWL1_FUZZ_CORPUS);
  REQUIRE(dir != nullptr);
  std::vector<std::string> files;
  while (dirent* e = readdir(dir))
    if (e->d_name[0] != '.') files.push_back(std::string(SWL1_FUZZ_CORPUS) + "/" + e->d_name);
  closedir(dir);
  REQUIRE(files.size() >= 5);
  std::size_t lines = 0;
  for (const std::string& f : files) {
    std::ifstream in(f, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    const std::string input = ss.str();
    for (const DriveLimits& limits : {DriveLimits{}, small_limits()}) {
      Twin twin(limits);
      std::size_t i = 0;
      while (i < input.size()) {  // fuzz_swl1.cpp's input format
        const std::size_t nl = input.find('\n', i);
        const std::size_t end = nl == std::string::npos ? input.size() : nl + 1;
        std::string piece = input.substr(i, end - i);
        i = end;
        if (!piece.empty() && piece[0] == '@') {
          std::uint64_t dt = 0;
          for (char c : piece.substr(1)) {
            if (c < '0' || c > '9') break;
            dt = std::min<std::uint64_t>(dt * 10 + static_cast<std::uint64_t>(c - '0'), std::uint64_t{1} << 40);
          }
          twin.advance(dt, dt <= 200000);
          continue;
        }
        if (!piece.empty() && piece[0] == '#') {
          std::string body = piece.substr(1);
          if (!body.empty() && body.back() == '\n') body.pop_back();
          piece = framed_any(body);
        }
        std::string why;
        const bool same = twin.send(piece, false, &why);
        INFO(f << ": " << why);
        REQUIRE(same);
      }
      lines += twin.lines;
    }
  }
  std::printf("firmware core vs DeviceModel: %zu corpus lines, identical replies\n", lines);
}

TEST_CASE("firmware core: the same replies as DeviceModel on random sessions", "[stepper][firmware]") {
  std::mt19937_64 rng(20261212);
  auto uniform = [&](std::int64_t a, std::int64_t b) { return std::uniform_int_distribution<std::int64_t>(a, b)(rng); };
  std::size_t lines = 0, queries = 0, schedules = 0, segments = 0;
  std::int64_t worst = 0;
  for (int session = 0; session < 200; ++session) {
    const DriveLimits limits = session % 3 == 2 ? small_limits() : DriveLimits{};
    const std::int64_t max_milli = limits.max_millisteps_per_s();
    Twin twin(limits);
    std::uint32_t seq = 0;
    std::int64_t seg_index = 0, seg_end = 0, seg_total = 0, v_rate = 0;  // what DeviceModel accepted
    std::string previous;
    for (int k = 0; k < 200; ++k) {
      // mostly short gaps, so that a schedule can still take over from the V it follows
      twin.advance(static_cast<std::uint64_t>(uniform(0, 3) == 0 ? uniform(0, 40000) : uniform(0, 2000)), true);
      const int pick = static_cast<int>(uniform(0, 99));
      std::uint32_t s = ++seq;
      if (uniform(0, 19) == 0) s = static_cast<std::uint32_t>(uniform(0, seq));  // stale or 0
      std::string line;
      char kind = 0;
      std::int64_t steps = 0, end = 0;
      if (pick < 6) {
        line = encode_zero(s);
        seq = s;
      } else if (pick < 18) {
        line = encode_velocity(
            s, uniform(0, 3) == 0 ? uniform(-max_milli - 2, max_milli + 2) : uniform(-max_milli / 2, max_milli / 2));
      } else if (pick < 55) {  // a segment: mostly at the running V's rate, so that E can take over
        const std::int64_t dur = uniform(1, 400000);
        const std::int64_t most = max_milli * dur / 1000000000;
        steps = uniform(0, 2) != 0 ? v_rate * dur / 1000000000 + uniform(-1, 1) : uniform(-most, most);
        if (uniform(0, 9) == 0) steps = most + uniform(0, 2);
        std::int64_t index = seg_index;
        if (uniform(0, 14) == 0) index += uniform(-1, 1);
        end = seg_end + dur;
        line = encode_segment(s, index, end, steps);
        kind = 'S';
      } else if (pick < 68) {
        line = encode_end(s, seg_index + (uniform(0, 9) == 0 ? 1 : 0), seg_total + (uniform(0, 9) == 0 ? 1 : 0));
      } else if (pick < 74) {
        line = encode_stop(s);
      } else if (pick < 90) {
        line = encode_query(s);
      } else if (pick < 95 && !previous.empty()) {
        line = previous;  // a retry
      } else {            // a damaged line: a byte changed, dropped, doubled, or the line cut
        line = previous.empty() ? encode_query(s) : previous;
        const std::size_t at = static_cast<std::size_t>(uniform(0, static_cast<std::int64_t>(line.size()) - 1));
        switch (uniform(0, 3)) {
          case 0: line[at] = static_cast<char>(uniform(0, 255)); break;
          case 1: line.erase(at, 1); break;
          case 2: line.insert(at, 1, line[at]); break;
          default: line.resize(at); break;
        }
      }
      if (line == previous || (kind == 0 && pick >= 90)) kind = 'R';
      std::string why;
      const bool same = twin.send(line, true, &why);
      INFO("session " << session << " line " << k << ": " << why);
      REQUIRE(same);
      previous = line;
      if (twin.last_reply.rfind("A ", 0) == 0 && kind != 'R') {  // follow what the model executed
        if (line[0] == 'Z' || line[0] == 'X') seg_index = seg_end = seg_total = v_rate = 0;
        if (line[0] == 'V') v_rate = parse_line(line).message.args[0], seg_index = seg_end = seg_total = 0;
        if (kind == 'S') ++seg_index, seg_end = end, seg_total += steps;
        if (line[0] == 'E') seg_index = seg_end = seg_total = 0;
      }
    }
    lines += twin.lines;
    queries += twin.queries;
    schedules += twin.schedules_taken;
    segments += twin.segments_taken;
    worst = std::max(worst, twin.worst_position_offset);
  }
  std::printf(
      "firmware core vs DeviceModel: %zu random lines, identical replies (%zu segments and %zu schedules "
      "accepted; %zu replies to Q with positions apart, by at most %lld step)\n",
      lines, segments, schedules, queries, static_cast<long long>(worst));
  CHECK(schedules > 20);  // the sessions reach the schedule
}

TEST_CASE("firmware core: long lines are discarded up to their newline", "[stepper][firmware]") {
  Twin twin{DriveLimits{}};
  const std::string longest =
      encode_segment(4294967295u, -1000000000000000000LL, -1000000000000000000LL, -1000000000000000000LL);
  CHECK(longest.size() == 81);  // the longest line: 80 bytes and its '\n'
  for (const std::string& line : {std::string(200, '7') + "\n", encode_zero(1), longest, longest.substr(0, 79) + "\r\n",
                                  longest.substr(0, 80) + "\r\n", std::string(81, 'A') + "\r\n",
                                  std::string(80, 'A') + "\r\r\n", std::string("\n"), encode_query(2)}) {
    std::string why;
    const bool same = twin.send(line, true, &why);
    INFO(why);
    CHECK(same);
  }
}

TEST_CASE("StepperSim: the rig's move, pulse by pulse", "[stepper][firmware]") {
  StepperSim drive;
  REQUIRE(drive.ok());
  const stepper_scenario::RigRun run = stepper_scenario::run_rig(drive);
  INFO(run.reason);
  REQUIRE(run.completed);
  const stepper_scenario::Timing m = stepper_scenario::measure(run);
  std::printf(
      "StepperSim rig: %zu steps (pins %lld), worst pulse error %.1f us, worst switch error %.1f us, "
      "min interval %.1f us\n",
      m.steps, static_cast<long long>(run.pin_position), m.worst_step_error_us, m.worst_switch_error_us,
      m.min_interval_us);
  CHECK(m.steps == 6000);
  CHECK(run.pin_position == 6000);
  CHECK(run.total == 6000);
  CHECK(run.final_query->args[1] == 6000);
  REQUIRE(m.switch_error_us.size() == 5);
  CHECK(m.worst_switch_error_us < 100);
  CHECK(m.worst_step_error_us <= StepperSim::tick_us + 1);  // the tick's quantisation
  for (std::size_t k = 0; k < m.segment_rate.size(); ++k)
    CHECK(m.segment_rate[k] == Approx(m.wire_rate[k]).epsilon(1e-3));
  CHECK(m.min_interval_us >= 1e6 / 2400.0 * (1 - 1e-3) - StepperSim::tick_us);  // never above v_max
}

TEST_CASE("StepperSim: the watchdog brings a silent host's move to rest", "[stepper][firmware]") {
  StepperSim drive;
  stepper_scenario::RigOptions o;
  o.silent_after_s = 1.1;  // in segment 1, at 1800 steps/s
  o.end_s = 2.0;
  const stepper_scenario::RigRun run = stepper_scenario::run_rig(drive, o);
  REQUIRE(run.final_query);
  REQUIRE(!run.steps.empty());
  const stepper_scenario::WatchdogStop w = stepper_scenario::watchdog_stop(run);
  std::printf(
      "StepperSim watchdog: last line at %.1f ms, at rest %.1f ms later (bound 200 + %.1f ms), "
      "%zu steps on the ramp (v^2/2a = %.1f), state %lld, position %lld = pins %lld\n",
      (run.last_frame_us - run.t0_us) * 1e-3, w.stop_us * 1e-3, w.rate / w.decel * 1e3, w.ramp_steps,
      w.expected_ramp_steps, static_cast<long long>(run.final_query->args[2]),
      static_cast<long long>(run.final_query->args[1]), static_cast<long long>(run.pin_position));
  CHECK(run.final_query->args[2] == SWL1_STATE_WATCHDOG);
  CHECK(run.final_query->args[1] == run.pin_position);
  CHECK(w.stop_us <= w.bound_us + 1e3);
  CHECK(w.stop_us > 200e3);
  CHECK(std::abs(static_cast<double>(w.ramp_steps) - w.expected_ramp_steps) <= 2);
}

TEST_CASE("StepperSim: 1 % of the bytes corrupted or dropped", "[stepper][firmware]") {
  int completed = 0, stopped = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    StepperSim drive;
    drive.set_noise({0.005, 0.005, seed});
    const stepper_scenario::RigRun run = stepper_scenario::run_rig(drive);
    INFO("seed " << seed << ": " << run.reason);
    // at rest at the end: no pulse in the last 300 ms
    REQUIRE(!run.steps.empty());
    CHECK(run.steps.back().t_us < drive.now_us() - 300e3);
    if (run.completed) {
      ++completed;
      CHECK(run.pin_position == 6000);  // no step lost
      CHECK(run.steps.size() == 6000);
    } else {
      ++stopped;
      CHECK(!run.reason.empty());
      if (run.final_query) CHECK(run.final_query->args[1] == run.pin_position);
    }
    const stepper_scenario::Timing m = stepper_scenario::measure(run);
    CHECK(m.min_interval_us >= 1e6 / 3000.0 - StepperSim::tick_us);  // never above max_step_rate
  }
  std::printf(
      "StepperSim with 1%% byte errors: %d of 20 runs completed (6000 steps), %d stopped at rest with a reason\n",
      completed, stopped);
}

TEST_CASE("StepperSim: the reference's velocity changes at the schedule's knots", "[stepper][firmware]") {
  // swl1_reference_rate (what crane_driver's closed loop moves its trolley by) against the
  // schedule swayless computed: after E took over, every change is at a knot end_us (to
  // the µs) with the knot's rate, and the integral of the velocity is the move's steps.
  StepperSim drive;
  REQUIRE(drive.ok());
  const stepper_scenario::RigRun run = stepper_scenario::run_rig(drive);
  INFO(run.reason);
  REQUIRE(run.completed);
  const auto& changes = drive.rate_changes();
  REQUIRE(changes.size() >= 3);
  CHECK(changes.front().t_us == Approx(run.t0_us).margin(1.0));  // V: the clock start
  CHECK(changes.back().steps_per_s == 0);                        // at rest at the end
  double position = 0;
  for (std::size_t k = 0; k + 1 < changes.size(); ++k) {
    position += changes[k].steps_per_s * (changes[k + 1].t_us - changes[k].t_us) * 1e-6;
  }
  std::printf("StepperSim reference: %zu velocity changes, integral %.6f steps (pins %lld)\n", changes.size(), position,
              static_cast<long long>(run.pin_position));
  CHECK(position == Approx(6000).margin(0.2));  // V's reference may differ from segment 0's by < 1 step at E
  const std::vector<WireSegment> wire =
      to_wire_segments(swayless::to_step_segments(stepper_test::rig_profile()), DriveLimits{});
  std::size_t matched = 0;
  for (std::size_t k = 1; k < wire.size(); ++k) {  // the switches after segment 0
    const double knot = run.t0_us + static_cast<double>(wire[k - 1].end_us);
    const auto it = std::find_if(changes.begin(), changes.end(),
                                 [&](const StepperSim::RateChange& c) { return std::abs(c.t_us - knot) <= 1.0; });
    INFO("knot " << k << " at " << knot << " us");
    REQUIRE(it != changes.end());
    const double rate =
        static_cast<double>(wire[k].steps) * 1e6 / static_cast<double>(wire[k].end_us - wire[k - 1].end_us);
    CHECK(it->steps_per_s == Approx(rate).epsilon(1e-6));
    ++matched;
  }
  CHECK(matched == wire.size() - 1);
}

// ---- streamed schedules ---------------------------------------------------------------------

TEST_CASE("firmware core: a streamed schedule, the same replies as DeviceModel", "[stepper][firmware][stream]") {
  // A buffer of 6 slots and schedules of 40 segments streamed into it at random moments,
  // with retries, out-of-order lines and hosts that stop sending (underruns); the 25 µs
  // ticks of the drive (the freeing of a slot depends on the tick having left it).
  std::mt19937_64 rng(20261221);
  auto uniform = [&](std::int64_t a, std::int64_t b) { return std::uniform_int_distribution<std::int64_t>(a, b)(rng); };
  DriveLimits limits;
  limits.max_step_rate = 1000;
  limits.max_segment_us = 100000000;
  limits.max_segments = 6;
  std::size_t completed = 0, underruns = 0, fulls = 0, streamed = 0;
  for (int session = 0; session < 60; ++session) {
    Twin twin(limits);
    std::uint32_t seq = 0;
    std::string why;
    auto send = [&](const std::string& line) {
      const bool same = twin.send(line, true, &why);
      INFO("session " << session << ": " << why);
      REQUIRE(same);
      return twin.last_reply;
    };
    send(encode_zero(++seq));
    twin.advance(1000, true);
    send(encode_velocity(++seq, 0));
    // a ramp up, a cruise and a ramp down, in segments of 20 … 60 ms
    std::vector<WireSegment> wire;
    std::int64_t end = 0, total = 0;
    const int n = 40;
    for (int k = 0; k < n; ++k) {
      const std::int64_t dur = uniform(20000, 60000);
      const double rate = 600.0 * std::min({1.0, (k + 1) / 8.0, (n - k) / 8.0});
      WireSegment w;
      w.index = k;
      w.end_us = (end += dur);
      w.steps = k == 0 ? 0 : static_cast<std::int64_t>(rate * static_cast<double>(dur) * 1e-6);
      total += w.steps;
      wire.push_back(w);
    }
    for (int k = 0; k < 3; ++k) send(encode_segment(++seq, k, wire[k].end_us, wire[k].steps));
    ++seq;
    REQUIRE(send(encode_end(seq, n, total)) == encode_ack(seq));
    const bool starve = session % 3 == 0;  // the host stops sending partway
    const std::size_t stop_at = starve ? static_cast<std::size_t>(uniform(4, n - 2)) : n;
    std::size_t next = 3;
    std::string previous;
    while (twin.now() < static_cast<std::uint64_t>(end) + 500000) {
      twin.advance(static_cast<std::uint64_t>(uniform(1000, 12000)), true);
      const int pick = static_cast<int>(uniform(0, 9));
      if (pick < 6 && next < stop_at) {
        std::int64_t index = static_cast<std::int64_t>(next);
        if (uniform(0, 9) == 0) index += uniform(-1, 1);  // out of order
        const std::string line = encode_segment(++seq, index, wire[next].end_us, wire[next].steps);
        const std::string reply = send(line);
        if (reply == encode_ack(seq) && index == static_cast<std::int64_t>(next)) ++next, ++streamed;
        if (reply == encode_nack(seq, "FULL")) ++fulls;
        previous = line;
      } else if (pick < 7 && !previous.empty()) {
        // a retry: re-acked if it was executed last, else executed now if it can be
        const Message m = parse_line(previous).message;
        if (send(previous) == encode_ack(m.seq) && m.args[0] == static_cast<std::int64_t>(next)) ++next, ++streamed;
      } else {
        send(encode_query(++seq));
      }
    }
    const ParseResult q = parse_line(send(encode_query(++seq)));
    REQUIRE(q.ok());
    if (q.message.args[2] == static_cast<std::int64_t>(DeviceModel::State::underrun)) {
      ++underruns;
      CHECK(starve);
      CHECK(q.message.args[1] <= total);  // no step beyond what was sent (all positive)
      // X ends the stop; V is refused until then
      ++seq;
      CHECK(send(encode_velocity(seq, 1000)) == encode_nack(seq, "STATE"));
      ++seq;
      CHECK(send(encode_stop(seq)) == encode_ack(seq));
      ++seq;
      CHECK(send(encode_velocity(seq, 1000)) == encode_ack(seq));
    } else {
      CHECK(q.message.args[2] == static_cast<std::int64_t>(DeviceModel::State::schedule));
      if (!starve) {
        CHECK(q.message.args[1] == total);
        ++completed;
      }
    }
  }
  std::printf(
      "firmware core vs DeviceModel, streamed: %zu of 40 schedules completed, %zu underruns, %zu segments "
      "streamed, %zu FULL refusals, identical replies\n",
      completed, underruns, streamed, fulls);
  CHECK(completed == 40);
  CHECK(underruns == 20);
  CHECK(fulls > 0);
}

TEST_CASE("StepperSim: a streamed ramped schedule, pulse by pulse", "[stepper][firmware][stream]") {
  StepperSim drive;
  REQUIRE(drive.ok());
  const stepper_scenario::StreamRun run = stepper_scenario::run_streamed_rig(drive);
  INFO(run.reason);
  const stepper_scenario::StreamTiming m = stepper_scenario::check_streamed_rig_move(run);
  std::printf(
      "StepperSim streamed 800 mm/s^2: %zu segments (buffer %d), %zu pulses (pins %lld), %zu FULL, worst pulse "
      "error %.1f us, worst knot error %.1f us over %zu knots\n",
      run.wire.size(), SWL1_SEGMENT_CAPACITY, run.steps.size(), static_cast<long long>(run.pin_position),
      run.full_refusals, m.worst_step_error_us, m.worst_knot_error_us, m.knots);
  CHECK(m.worst_step_error_us <= StepperSim::tick_us + 1);
  // swl1_reference_rate (what crane_driver's trolley moves by) through the ring: every
  // change at a knot with the knot's rate, and its integral the move's steps
  const auto& changes = drive.rate_changes();
  double position = 0;
  for (std::size_t k = 0; k + 1 < changes.size(); ++k)
    position += changes[k].steps_per_s * (changes[k + 1].t_us - changes[k].t_us) * 1e-6;
  CHECK(changes.back().steps_per_s == 0);
  CHECK(position == Approx(6000).margin(0.2));
  std::size_t matched = 0, same = 0;
  double start = 0, previous_rate = 0;
  for (const WireSegment& w : run.wire) {
    const double rate = static_cast<double>(w.steps) * 1e6 / (static_cast<double>(w.end_us) - start);
    const double knot = run.t0_us + start;
    start = static_cast<double>(w.end_us);
    const bool change = rate != previous_rate;
    previous_rate = rate;
    if (w.index == 0) continue;
    if (!change) {  // a cruise cut into equal segments: no change to see
      ++same;
      continue;
    }
    const auto it = std::find_if(changes.begin(), changes.end(),
                                 [&](const StepperSim::RateChange& c) { return std::abs(c.t_us - knot) <= 1.0; });
    INFO("segment " << w.index << " from " << knot << " us");
    REQUIRE(it != changes.end());
    CHECK(it->steps_per_s == Approx(rate).margin(1e-3));  // the firmware's rate: whole millisteps/s
    ++matched;
  }
  CHECK(matched + same == run.wire.size() - 1);
  std::printf("StepperSim streamed reference: %zu velocity changes (%zu knots without one), integral %.6f steps\n",
              changes.size(), same, position);
}

TEST_CASE("StepperSim: a host that stops streaming: the underrun stops at rest", "[stepper][firmware][stream]") {
  StepperSim drive;
  stepper_scenario::StreamOptions o;
  o.stop_pumping_s = 0;  // only what send_schedule sent: a buffer's worth
  const stepper_scenario::StreamRun run = stepper_scenario::run_streamed_rig(drive, o);
  REQUIRE(run.final_query);
  REQUIRE(!run.steps.empty());
  std::printf(
      "StepperSim underrun: %zu of %zu segments sent (%lld steps), stopped at %lld = pins %lld, state %lld, last "
      "pulse %.1f ms before the end\n",
      run.segments_sent, run.wire.size(), static_cast<long long>(run.sent_steps),
      static_cast<long long>(run.final_query->args[1]), static_cast<long long>(run.pin_position),
      static_cast<long long>(run.final_query->args[2]), (drive.now_us() - run.steps.back().t_us) * 1e-3);
  CHECK(run.final_query->args[2] == SWL1_STATE_UNDERRUN);
  CHECK(run.final_query->args[1] == run.pin_position);
  CHECK(run.segments_sent < run.wire.size());
  CHECK(run.pin_position <= run.sent_steps);  // never beyond what it was told
  // It went on as long as it could stop inside what it had: through the last segment after
  // which the segments sent reach its stopping distance (DeviceModel::stop_steps), and
  // then ramped down from that segment's rate.
  const DeviceModel rule{DriveLimits{}};
  std::int64_t end_position = 0, ramp = 0, at = 0;
  double start = 0;
  for (std::size_t k = 0; k < run.segments_sent; ++k) {
    const WireSegment& w = run.wire[k];
    const std::int64_t need = rule.stop_steps(static_cast<std::uint64_t>(w.steps) * 1000000000ULL /
                                              static_cast<std::uint64_t>(w.end_us - start));
    std::int64_t beyond = 0;
    bool clear = w.steps == 0;
    for (std::size_t j = k + 1; j < run.segments_sent && !clear; ++j) clear = (beyond += run.wire[j].steps) >= need;
    if (!clear) break;
    at += w.steps;
    if (w.steps != 0) end_position = at, ramp = need - 1;
    start = static_cast<double>(w.end_us);
  }
  std::printf("StepperSim underrun: cleared up to %lld steps, ramp of at most %lld steps from there\n",
              static_cast<long long>(end_position), static_cast<long long>(ramp));
  CHECK(run.pin_position >= end_position + ramp - 3);
  CHECK(run.pin_position <= end_position + ramp);
  CHECK(run.steps.back().t_us < drive.now_us() - 0.5e6);  // at rest
  CHECK(drive.device().underrun_stops == 1);
  CHECK(drive.device().watchdog_stops == 0);
  CHECK(stepper_scenario::measure_stream(run).min_interval_us >= 1e6 / 2400.0 * (1 - 1e-3) - StepperSim::tick_us);
}

TEST_CASE("StepperSim: the watchdog stops a silent host's streamed schedule", "[stepper][firmware][stream]") {
  StepperSim drive;
  stepper_scenario::StreamOptions o;
  o.silent_after_s = 1.3;
  o.end_s = 2.5;
  const stepper_scenario::StreamRun run = stepper_scenario::run_streamed_rig(drive, o);
  REQUIRE(run.final_query);
  REQUIRE(!run.steps.empty());
  const double stop_ms = (run.steps.back().t_us - run.last_frame_us) * 1e-3;
  std::printf("StepperSim streamed, silent host: last line at %.1f ms, last step %.1f ms later, state %lld\n",
              (run.last_frame_us - run.t0_us) * 1e-3, stop_ms, static_cast<long long>(run.final_query->args[2]));
  CHECK(run.final_query->args[2] == SWL1_STATE_WATCHDOG);
  CHECK(run.final_query->args[1] == run.pin_position);
  CHECK(run.pin_position <= run.sent_steps);
  CHECK(stop_ms > 200);
  CHECK(stop_ms <= 200 + 2400.0 / 10000 * 1e3 + 1);  // 200 ms + one deceleration from 2400 steps/s
  CHECK(drive.device().watchdog_stops == 1);
  CHECK(drive.device().underrun_stops == 0);
}
