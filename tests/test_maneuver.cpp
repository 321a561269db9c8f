#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "swayless/sim/maneuver.hpp"
#include "test_helpers.hpp"

using namespace swayless;

namespace {
ShaperConfig<double> rig() {
  ShaperConfig<double> c = ShaperConfig<double>::paper();  // defaults: K 0.25, v_max 240, 600 mm
  c.window_start = 0.35;
  c.window_end = 0.6;
  return c;
}
}  // namespace

TEST_CASE("default crane: paper rig at 300 Hz, noise-free", "[maneuver]") {
  const double wn = 4.273, zeta = 0.01;
  const double pulse_res = residual_amplitude(LinearModePlant<double>(wn, zeta), pulse(600.0, 240.0));
  SECTION("linear plant: >= 99.9 % reduction, final position exact") {
    const auto r = simulate_maneuver(LinearModePlant<double>(wn, zeta), rig());
    REQUIRE(r.phase == ShaperPhase::finished);
    CHECK(100 * (1 - r.residual_amplitude / pulse_res) >= 99.9);
    CHECK(std::abs(r.final_trolley_position - 600) < 0.1);
    CHECK(swayless_test::rel_err(r.lock.estimate.wn, wn) < 1e-6);
  }
  SECTION("pendulum: >= 99 %") {
    const double pend_pulse = residual_amplitude(PendulumPlant<double>(wn, zeta), pulse(600.0, 240.0));
    const auto r = simulate_maneuver(PendulumPlant<double>(wn, zeta), rig());
    REQUIRE(r.phase == ShaperPhase::finished);
    CHECK(100 * (1 - r.residual_amplitude / pend_pulse) >= 99.0);
  }
}

TEST_CASE("seeded random plants through the whole closed loop", "[maneuver][random]") {
  const int plants = swayless_test::plant_count(60);
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> uw(1.0, 20.0), uz(0.0, 0.3);
  for (int i = 0; i < plants; ++i) {
    const double wn = uw(rng), zeta = uz(rng);
    const double T = M_PI / (wn * std::sqrt(1 - zeta * zeta));
    ShaperConfig<double> c = ShaperConfig<double>::paper();
    c.window_start = 0.5 * T;
    c.window_end = 0.8 * T;  // lock before the first switch
    c.K = 0.25;
    c.v_max = 240;
    c.distance = 240 * (2 * T + 1.0);
    ManeuverOptions<double> o;
    o.sample_rate = 30 * wn / (2 * M_PI) + 20;  // >= 20 samples per period
    o.interval_jitter = (i % 2) ? 0.3 : 0.0;
    o.seed = static_cast<std::uint64_t>(i);
    INFO("plant " << i << " wn " << wn << " zeta " << zeta << " rate " << o.sample_rate << " jitter "
                  << o.interval_jitter);
    const auto r = simulate_maneuver(LinearModePlant<double>(wn, zeta), c, o);
    REQUIRE(r.phase == ShaperPhase::finished);
    const double pulse_res = residual_amplitude(LinearModePlant<double>(wn, zeta), pulse(c.distance, 240.0));
    CHECK(swayless_test::rel_err(r.lock.estimate.wn, wn) < 1e-3);
    CHECK(r.residual_amplitude <= 2e-2 * pulse_res + 1e-9);
    CHECK(r.final_trolley_position == Approx(c.distance).epsilon(1e-12));
  }
}

TEST_CASE("maneuver options are validated", "[maneuver][errors]") {
  ManeuverOptions<double> o;
  o.sample_rate = 0;
  REQUIRE_THROWS_WITH(simulate_maneuver(LinearModePlant<double>(4.0, 0.0), rig(), o), Catch::Contains("rate"));
  o = {};
  o.noise = -1;
  REQUIRE_THROWS_WITH(simulate_maneuver(LinearModePlant<double>(4.0, 0.0), rig(), o), Catch::Contains("noise"));
  o = {};
  o.interval_jitter = 1;
  REQUIRE_THROWS_WITH(simulate_maneuver(LinearModePlant<double>(4.0, 0.0), rig(), o), Catch::Contains("jitter"));
}

TEST_CASE("recorded traces are consistent", "[maneuver]") {
  ManeuverOptions<double> o;
  o.record = true;
  o.sample_rate = 100;
  const auto r = simulate_maneuver(LinearModePlant<double>(4.273, 0.01), rig(), o);
  const auto& tr = r.trace;
  REQUIRE(tr.t.size() > 300);
  CHECK(tr.t.size() == tr.command.size());
  CHECK(tr.command.front() == 60);
  CHECK(tr.t[60] == Approx(0.6));
}

TEST_CASE("1 mm camera noise over 100 seeds: median reduction >= 99.5 %, 5th percentile >= 98 %", "[maneuver][noise]") {
  // The crane driver's default run with --noise 1 --seed 1..100 (the paper's experiment: 92.81 %).
  ShaperConfig<double> c = ShaperConfig<double>::paper();
  c.window_start = 0.35;
  c.window_end = 0.6;
  const double pulse_res = residual_amplitude(LinearModePlant<double>(4.273, 0.01), pulse(600.0, 240.0));
  std::vector<double> reduction;
  for (std::uint64_t seed = 1; seed <= 100; ++seed) {
    ManeuverOptions<double> o;
    o.noise = 1.0;
    o.seed = seed;
    const auto r = simulate_maneuver(LinearModePlant<double>(4.273, 0.01), c, o);
    REQUIRE(r.phase == ShaperPhase::finished);
    CHECK(std::abs(r.final_trolley_position - 600) < 1e-9);
    reduction.push_back(100 * (1 - r.residual_amplitude / pulse_res));
  }
  std::sort(reduction.begin(), reduction.end());
  const double median = 0.5 * (reduction[49] + reduction[50]), p5 = reduction[4];
  WARN("noise 1 mm, 100 seeds: median reduction " << median << " %, 5th percentile " << p5 << " %, worst "
                                                  << reduction.front() << " %");
  CHECK(median >= 99.5);
  CHECK(p5 >= 98.0);
}
