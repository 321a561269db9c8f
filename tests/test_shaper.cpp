#include <catch2/catch.hpp>
#include <cmath>

#include "alloc_counter.hpp"
#include "swayless/shaper/real_time_shaper.hpp"
#include "swayless/sim/maneuver.hpp"
#include "test_helpers.hpp"

using namespace swayless;
using swayless_test::rel_err;

namespace {
ShaperConfig<double> paper_config() {
  ShaperConfig<double> c = ShaperConfig<double>::paper();
  c.K = 0.25;
  c.v_max = 240;
  c.distance = 600;
  c.window_start = 0.35;
  c.window_end = 0.45;
  return c;
}
// Drives a shaper with the analytic step response (valid until the lock, where the
// command is still K v_max) sampled at `rate`.
template <typename Scalar>
void feed_until_lock(RealTimeShaper<Scalar>& s, double wn, double zeta, double rate) {
  const double V = static_cast<double>(s.first_step_velocity());
  for (int k = 0; s.phase() == ShaperPhase::identifying && k < 100000; ++k) {
    const double t = k / rate;
    const auto c =
        s.update(static_cast<Scalar>(t), static_cast<Scalar>(swayless_test::velocity_step_response(t, wn, zeta, V)));
    if (c.phase == ShaperPhase::identifying) REQUIRE(c.velocity == static_cast<Scalar>(V));
  }
}
}  // namespace

TEST_CASE("shaper reproduces the paper's simulation design", "[shaper][paper]") {
  RealTimeShaper<double> s(paper_config());
  feed_until_lock(s, 2 * M_PI, 0.1, 100);
  REQUIRE(s.phase() == ShaperPhase::shaping);
  const auto& lock = s.lock_info();
  CHECK(lock.time == Approx(0.45));
  CHECK(lock.extra_periods == 0);
  CHECK(rel_err(lock.estimate.wn, 2 * M_PI) <= 1e-5);
  CHECK(rel_err(lock.estimate.zeta, 0.1) <= 1e-4);
  const auto exact = design_tdf(2 * M_PI, 0.1, 0.25);
  CHECK(lock.filter.T == Approx(exact.T).epsilon(1e-5));
  CHECK(lock.filter.A1 * 240 == Approx(122.5435).margin(0.01));
  const auto p = s.schedule();
  const auto q = staircase(exact, 600.0, 240.0);
  for (int i = 0; i < 5; ++i) {
    CHECK(p.switch_times()[i] == Approx(q.switch_times()[i]).epsilon(1e-5));
    CHECK(p.velocities()[i] == Approx(q.velocities()[i]).epsilon(1e-4));
  }
  CHECK(p.distance() == Approx(600).epsilon(1e-14));
  // commands follow the schedule
  CHECK(s.update(0.46, 0).velocity == Approx(60));
  CHECK(s.velocity_at(0.6) == Approx(q.velocities()[1]).epsilon(1e-4));
  CHECK(s.velocity_at(2.0) == 240);
  CHECK(s.update(10.0, 0).phase == ShaperPhase::finished);
  CHECK(s.update(10.1, 0).velocity == 0);
}

TEST_CASE("late lock (the paper's failure case) is detected and handled", "[shaper]") {
  auto c = paper_config();
  c.window_end = 0.8;  // after T = 0.5025 s
  SECTION("postpone: delays move by whole periods and the mode is still cancelled") {
    RealTimeShaper<double> s(c);
    feed_until_lock(s, 2 * M_PI, 0.1, 100);
    REQUIRE(s.phase() == ShaperPhase::shaping);
    CHECK(s.lock_info().extra_periods == 1);
    CHECK(s.switch_times()[0] > s.lock_info().time);
    CHECK(s.switch_times()[0] == Approx(3 * s.lock_info().filter.T));
    const auto r = simulate_maneuver(LinearModePlant<double>(2 * M_PI, 0.1), c);
    const double pulse_residual = residual_amplitude(LinearModePlant<double>(2 * M_PI, 0.1), pulse(600.0, 240.0));
    CHECK(r.lock.extra_periods == 1);
    CHECK(r.residual_amplitude < 1e-3 * pulse_residual);
    CHECK(r.final_trolley_position == Approx(600).epsilon(1e-12));
  }
  SECTION("stop policy: fault, command zero") {
    c.late_lock = LateLockPolicy::stop;
    RealTimeShaper<double> s(c);
    feed_until_lock(s, 2 * M_PI, 0.1, 100);
    CHECK(s.phase() == ShaperPhase::faulted);
    CHECK(s.fault() == ShaperFault::late_first_switch);
    CHECK(s.update(0.9, 1.0).velocity == 0);
    REQUIRE_THROWS_WITH(s.schedule(), Catch::Contains("past"));
  }
  SECTION("too many periods needed: fault") {
    c.max_extra_periods = 0;
    RealTimeShaper<double> s(c);
    feed_until_lock(s, 2 * M_PI, 0.1, 100);
    CHECK(s.fault() == ShaperFault::late_first_switch);
  }
}

TEST_CASE("shaper faults instead of moving wrongly", "[shaper]") {
  SECTION("no valid estimate in the window") {
    auto c = paper_config();
    c.window_start = 0.0;
    c.window_end = 0.015;  // two samples at 100 Hz: never valid
    RealTimeShaper<double> s(c);
    feed_until_lock(s, 2 * M_PI, 0.1, 100);
    CHECK(s.fault() == ShaperFault::no_valid_estimate);
    CHECK(s.velocity_at(1.0) == 0);
  }
  SECTION("move shorter than the identified filter") {
    auto c = paper_config();
    c.distance = 200;  // t_f = 0.833 s < T1 = 1.005 s
    RealTimeShaper<double> s(c);
    feed_until_lock(s, M_PI, 0.1, 100);
    CHECK(s.fault() == ShaperFault::move_too_short);
    CHECK(std::string(describe(s.fault())).find("t_f") != std::string::npos);
    CHECK(std::string(to_string(s.fault())) == "move_too_short");
  }
  SECTION("K too large for the identified damping") {
    auto c = paper_config();
    c.K = 0.9;  // > M/(1+M) ≈ 0.58 for zeta = 0.1
    c.distance = 6000;
    RealTimeShaper<double> s(c);
    feed_until_lock(s, 2 * M_PI, 0.1, 100);
    CHECK(s.fault() == ShaperFault::design_failed);
  }
}

TEST_CASE("non-finite and out-of-order samples are ignored", "[shaper]") {
  RealTimeShaper<double> s(paper_config());
  s.update(0.0, 0.0);
  s.update(0.01, swayless_test::velocity_step_response(0.01, 2 * M_PI, 0.1, 60));
  CHECK(s.update(std::nan(""), 0.0).velocity == 60);
  CHECK(s.update(0.02, std::nan("")).velocity == 60);
  CHECK(s.update(0.005, 1.0).velocity == 60);
  CHECK(s.update(-1.0, 1.0).velocity == 60);
  CHECK(s.rejected_samples() == 4);
  feed_until_lock(s, 2 * M_PI, 0.1, 100);
  CHECK(rel_err(s.lock_info().estimate.wn, 2 * M_PI) < 1e-5);
}

TEST_CASE("negative moves and float shapers", "[shaper][float]") {
  auto c = paper_config();
  c.distance = -600;
  RealTimeShaper<double> s(c);
  CHECK(s.first_step_velocity() == -60);
  const auto r = simulate_maneuver(LinearModePlant<double>(4.273, 0.01), c);
  CHECK(r.final_trolley_position == Approx(-600).epsilon(1e-12));
  CHECK(r.phase == ShaperPhase::finished);

  ShaperConfig<float> cf = ShaperConfig<float>::paper();
  cf.window_start = 0.35f;
  cf.window_end = 0.6f;
  RealTimeShaper<float> sf(cf);
  feed_until_lock(sf, 4.273, 0.01, 300);
  REQUIRE(sf.phase() == ShaperPhase::shaping);
  CHECK(rel_err(sf.lock_info().estimate.wn, 4.273) < 1e-3);
}

TEST_CASE("shaper configuration errors name the value", "[shaper][errors]") {
  auto bad = paper_config();
  bad.K = 0;
  REQUIRE_THROWS_WITH(RealTimeShaper<double>(bad), Catch::Contains("K") && Catch::EndsWith("got 0"));
  bad = paper_config();
  bad.K = 1.2;
  REQUIRE_THROWS_WITH(RealTimeShaper<double>(bad), Catch::Contains("1.2"));
  bad = paper_config();
  bad.v_max = -3;
  REQUIRE_THROWS_WITH(RealTimeShaper<double>(bad), Catch::Contains("v_max") && Catch::Contains("-3"));
  bad = paper_config();
  bad.distance = 0;
  REQUIRE_THROWS_WITH(RealTimeShaper<double>(bad), Catch::Contains("distance"));
  bad = paper_config();
  bad.window_end = 0.3;
  REQUIRE_THROWS_WITH(RealTimeShaper<double>(bad), Catch::Contains("window_end") && Catch::Contains("0.3"));
  bad = paper_config();
  bad.window_start = -1;
  REQUIRE_THROWS_WITH(RealTimeShaper<double>(bad), Catch::Contains("window_start"));
  bad = paper_config();
  bad.known_damping = 1.0;
  REQUIRE_THROWS_WITH(RealTimeShaper<double>(bad), Catch::Contains("damping"));
  bad = paper_config();
  bad.distance = 50;  // t_f = 0.21 s, shorter than the window
  REQUIRE_THROWS_WITH(RealTimeShaper<double>(bad), Catch::Contains("t_f"));
}

TEST_CASE("update() never allocates, through a whole maneuver", "[shaper][realtime]") {
  RealTimeShaper<double> s(paper_config());
  AlgebraicEstimator<double> e(AlgebraicOptions<double>{StepInput::velocity, 60.0, {}});
  LinearModePlant<double> plant(2 * M_PI, 0.1);
  // warm up nothing: the first call must not allocate either
  swayless_test::arm_allocation_counter();
  double t = 0;
  long calls = 0;
  for (int k = 0; k < 1200; ++k) {
    t = k / 300.0;
    if (k > 0) plant.advance(1 / 300.0, s.velocity_at(t - 1 / 300.0));
    s.update(t, plant.payload_position());
    e.update(t, plant.payload_position());
    s.update(std::nan(""), 0.0);
    ++calls;
  }
  const long allocations = swayless_test::disarm_allocation_counter();
  CHECK(s.phase() == ShaperPhase::finished);
  CHECK(calls == 1200);
  CHECK(allocations == 0);
  // the counter itself works
  swayless_test::arm_allocation_counter();
  std::vector<int> v(10);
  CHECK(swayless_test::disarm_allocation_counter() >= 1);
}
