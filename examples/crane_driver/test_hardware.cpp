// crane_driver/hardware.hpp: the travel limits on a whole staircase and the lines of
// --dry-run, against hand-computed positions and the protocol's own parser.
#include <catch2/catch.hpp>
#include <cmath>
#include <string>
#include <vector>

#include "crane_driver/hardware.hpp"
#include "stepper/protocol.hpp"

using namespace swayless;
using namespace swayless::examples;
using Catch::Matchers::Contains;

TEST_CASE("staircase_extent: the extremes are at the knots", "[crane_driver][hardware]") {
  // 100 mm/s for 1 s (100 mm), -150 mm/s for 1 s (-50 mm), 20 mm/s for 2 s (-10 mm)
  const Profile<double> p({1.0, 2.0, 4.0}, {100.0, -150.0, 20.0});
  const StaircaseExtent e = staircase_extent(p);
  CHECK(e.max == Approx(100));
  CHECK(e.t_max == Approx(1));
  CHECK(e.min == Approx(-50));
  CHECK(e.t_min == Approx(2));
  // a forward move: from 0 to its end
  const StaircaseExtent f = staircase_extent(Profile<double>({0.5, 2.0}, {60.0, 240.0}));
  CHECK(f.min == 0);
  CHECK(f.max == Approx(30 + 360));
}

TEST_CASE("travel_violation names the point that leaves the limits", "[crane_driver][hardware]") {
  const Profile<double> p({1.0, 2.0, 4.0}, {100.0, -150.0, 20.0});  // ends at -10 mm
  // the target (-10) is inside [-20, 150], the overshoot to -50 is not
  const auto bad = travel_violation(TravelLimits{-20, 150}, p, "the shaped profile");
  REQUIRE(bad);
  CHECK_THAT(*bad, Contains("reaches -50 mm at t = 2 s") && Contains("--travel-min -20 --travel-max 150"));
  const auto high = travel_violation(TravelLimits{-60, 99}, p, "the shaped profile");
  REQUIRE(high);
  CHECK_THAT(*high, Contains("reaches 100 mm at t = 1 s"));
  CHECK_FALSE(travel_violation(TravelLimits{-50, 100}, p, "the shaped profile"));
}

TEST_CASE("maneuver_lines: Z, V at the step, the schedule at the lock", "[crane_driver][hardware]") {
  const Profile<double> from_step({0.5, 1.0, 2.0}, {60.0, 120.0, 60.0});  // 30 + 60 + 60 mm = 1500 steps
  const auto lines = maneuver_lines(60.0, 0.25, 0.85, from_step);
  REQUIRE(lines.size() == 2 + 3 + 1);
  CHECK(lines[0].event == "zero");
  CHECK(lines[0].t == 0);
  CHECK(lines[1].event == "step");
  CHECK(lines[1].t == 0.25);
  std::int64_t total = 0;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const stepper::ParseResult p = stepper::parse_line(lines[i].line);
    REQUIRE(p.ok());
    CHECK(p.message.seq == i + 1);
    if (p.message.command == 'S') {
      CHECK(lines[i].t == 0.85);
      total += p.message.args[2];
    }
  }
  CHECK(stepper::parse_line(lines[0].line).message.command == 'Z');
  CHECK(stepper::parse_line(lines[1].line).message.args.at(0) == 600000);  // 60 mm/s · 10 steps/mm, in millisteps
  CHECK(stepper::parse_line(lines[2].line).message.args.at(1) == 500000);  // the first switch, µs from the step
  CHECK(total == 1500);
  const stepper::ParseResult end = stepper::parse_line(lines.back().line);
  CHECK(end.message.command == 'E');
  CHECK(end.message.args.at(1) == 1500);
  // no lock: Z and V only
  CHECK(maneuver_lines(60.0, 0.0, std::nullopt, std::nullopt).size() == 2);
  // a step faster than the drive's max_step_rate (3000 steps/s) is refused
  CHECK_THROWS_AS(maneuver_lines(400.0, 0.0, std::nullopt, std::nullopt), std::invalid_argument);
}

TEST_CASE("schedule_from_step and staircase_from_start move the pre-roll", "[crane_driver][hardware]") {
  const Profile<double> s = schedule_from_step({1.0, 1.5}, {60.0, 0.0}, 0.5);
  CHECK(s.switch_times() == std::vector<double>{0.5, 1.0});
  const Profile<double> a = staircase_from_start(s, 0.5);
  CHECK(a.switch_times() == std::vector<double>{0.5, 1.0, 1.5});
  CHECK(a.velocities() == std::vector<double>{0.0, 60.0, 0.0});
  CHECK(staircase_extent(a).max == Approx(30));
}
