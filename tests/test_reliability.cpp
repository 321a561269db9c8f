// Regression tests for the safety contract (docs/reliability.md) and the defects
// of the reliability issue: NaN commands, runaway when samples stop, UB on huge
// inputs, success reported on garbage, and float rounding past v_max.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>

#include "data/local_minimum_case.hpp"
#include "swayless/design/profile.hpp"
#include "swayless/design/stepper_schedule.hpp"
#include "swayless/design/tdf.hpp"
#include "swayless/estimate/integrals.hpp"
#include "swayless/estimate/refined_estimator.hpp"
#include "swayless/shaper/real_time_shaper.hpp"
#include "swayless/sim/maneuver.hpp"
#include "test_helpers.hpp"

using namespace swayless;

namespace {

// The contract, written out apart from the shaper's own check.
template <typename Scalar>
void require_contract(const RealTimeShaper<Scalar>& s, const ShaperCommand<Scalar>& c) {
  const Scalar v = c.velocity;
  REQUIRE(std::isfinite(v));
  const Scalar d = s.config().distance;
  REQUIRE(v * d >= Scalar(0));
  REQUIRE(std::abs(v) <= s.config().v_max);
  if (c.phase == ShaperPhase::faulted) REQUIRE(v == Scalar(0));
}

template <typename Scalar>
ShaperConfig<Scalar> rig_config() {
  ShaperConfig<Scalar> c = ShaperConfig<Scalar>::paper();
  c.K = Scalar(0.25);
  c.v_max = Scalar(240);
  c.distance = Scalar(600);
  c.window_start = Scalar(0.35);
  c.window_end = Scalar(0.6);
  return c;
}

}  // namespace

TEST_CASE("TDF design never returns ok with non-finite amplitudes", "[reliability][tdf]") {
  // ζ̂ → 1 and large m used to overflow M^(2+2m) into NaN amplitudes that passed as ok.
  for (double zeta : {0.9, 0.99, 0.999, 0.9999, 0.99996, 0.99997, 0.999999, 1 - 1e-12}) {
    for (int m : {0, 1, 4, 100, 1000}) {
      const auto d = try_design_tdf(2000.0, zeta, 0.25, m);
      INFO("zeta = " << zeta << ", m = " << m);
      if (!d.ok()) continue;
      const auto& f = d.filter;
      REQUIRE(std::isfinite(f.A1));
      REQUIRE(std::isfinite(f.A2));
      REQUIRE(std::isfinite(f.T));
      CHECK(f.A1 >= 0);
      CHECK(f.A1 <= 1);
      CHECK(f.A2 >= 0);
      CHECK(f.K + f.A1 + f.A2 == Approx(1).epsilon(1e-12));
    }
    for (int m : {0, 1, 1000}) {
      const auto d = try_design_tdf(2000.0f, static_cast<float>(zeta), 0.25f, m);
      if (!d.ok()) continue;
      REQUIRE(std::isfinite(d.filter.A1));
      REQUIRE(std::isfinite(d.filter.A2));
    }
  }
  // The overflow-free form is eq. 8 itself where eq. 8 is representable: compare
  // with the textbook expression (K + (1−K)M²)/(M + M²), M = exp(πζ/√(1−ζ²)).
  for (double zeta : {0.0, 0.01, 0.1, 0.3, 0.7, 0.95}) {
    for (double K : {0.0, 0.1, 0.25}) {
      const double M = std::exp(M_PI * zeta / std::sqrt(1 - zeta * zeta));
      const double a1 = (K + (1 - K) * M * M) / (M + M * M);
      if (1 - K - a1 < 0) continue;
      CHECK(design_tdf(3.0, zeta, K).A1 == Approx(a1).epsilon(1e-14));
    }
  }
  // The crane driver's report: --wn 2000 --zeta 0.99997 gave A1 = null.
  const auto d = try_design_tdf(2000.0, 0.99997, 0.25);
  REQUIRE(d.ok());
  CHECK(std::isfinite(d.filter.A1));
}

TEST_CASE("TDF design refuses what it cannot represent, without UB", "[reliability][tdf]") {
  CHECK(try_design_tdf(1.0, 0.1, 0.25, std::numeric_limits<int>::max()).status ==
        DesignStatus::extra_periods_out_of_range);
  CHECK(try_design_tdf(1.0, 0.1, 0.25, max_extra_periods_limit + 1).status == DesignStatus::extra_periods_out_of_range);
  CHECK(try_design_tdf(1e-310, 0.0, 0.25).status == DesignStatus::not_representable);
  CHECK(try_design_tdf(1e-40f, 0.0f, 0.25f).status == DesignStatus::not_representable);
  CHECK_THROWS_WITH(design_tdf(1e-310, 0.0, 0.25), Catch::Contains("overflow"));
  CHECK_THROWS_AS(max_first_step_gain(1.5), std::invalid_argument);
  CHECK_THROWS_WITH(max_first_step_gain(-0.1), Catch::Contains("-0.1"));
  CHECK_THROWS_AS(max_first_step_gain(0.1, -1), std::invalid_argument);
  for (double zeta : {0.0, 0.5, 0.99999, 1 - 1e-15}) {
    const double g = max_first_step_gain(zeta, max_extra_periods_limit);
    CHECK(std::isfinite(g));
    CHECK(g >= 0.5);
    CHECK(g <= 1.0);
  }
}

TEST_CASE("staircase levels stay within [0, v_max] with the sign of the move, also in float", "[reliability]") {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  const int plants = swayless_test::plant_count(2000);
  for (int i = 0; i < plants; ++i) {
    const float zeta = static_cast<float>(0.3 * u(rng));
    const float K = static_cast<float>(u(rng)) * max_first_step_gain(zeta);
    const auto d = try_design_tdf(static_cast<float>(1 + 19 * u(rng)), zeta, K, static_cast<int>(4 * u(rng)));
    if (!d.ok()) continue;
    const float v_max = static_cast<float>(1 + 1000 * u(rng));
    for (const float sign : {1.0f, -1.0f}) {
      const auto sw = staircase_switches(d.filter, 1e3f, sign * v_max);
      for (const float v : sw.velocities) {
        REQUIRE(v * sign >= 0);
        REQUIRE(std::abs(v) <= v_max);
      }
    }
  }
}

TEST_CASE("to_step_segments refuses step counts beyond a 64-bit counter", "[reliability][profile]") {
  CHECK_THROWS_WITH(to_step_segments(pulse(1e18, 240.0)), Catch::Contains("steps"));
  CHECK_THROWS_AS(to_step_segments(pulse(-1e18, 240.0)), std::invalid_argument);
  const auto ok = to_step_segments(pulse(1e12, 240.0));  // 1e13 steps: fits
  REQUIRE(ok.size() == 1);
  CHECK(ok[0].steps == 10000000000000LL);
}

TEST_CASE("staircase refuses a move too long for its filter's resolution", "[reliability][profile]") {
  const auto f = design_tdf(4.273f, 0.01f, 0.25f);
  CHECK_THROWS_WITH(staircase(f, 1e12f, 1.0f), Catch::Contains("cannot be told apart"));
}

TEST_CASE("shaper faults when the samples go bad or stop while identifying", "[reliability][shaper]") {
  SECTION("NaN measurements: sample_timeout within the timeout, then 0") {
    RealTimeShaper<float> s(rig_config<float>());
    const float rate = 300;
    double faulted_at = -1;
    for (int k = 0; k < 20 * 300; ++k) {
      const float t = static_cast<float>(k) / rate;
      const auto c = s.update(t, k == 0 ? 0.0f : std::numeric_limits<float>::quiet_NaN());
      require_contract(s, c);
      if (c.phase == ShaperPhase::faulted && faulted_at < 0) faulted_at = t;
    }
    REQUIRE(s.phase() == ShaperPhase::faulted);
    CHECK(s.fault() == ShaperFault::sample_timeout);
    CHECK(faulted_at <= s.config().sample_timeout + 1.0 / 300 + 1e-6);
    CHECK(s.update(30.0f, 0.0f).velocity == 0.0f);
  }
  SECTION("a gap in the stream longer than the timeout") {
    RealTimeShaper<double> s(rig_config<double>());
    s.update(0.0, 0.0);
    s.update(0.01, 0.0);
    CHECK(s.update(0.25, 0.0).phase == ShaperPhase::faulted);
    CHECK(s.fault() == ShaperFault::sample_timeout);
  }
  SECTION("a gap shorter than the timeout is survived") {
    RealTimeShaper<double> s(rig_config<double>());
    s.update(0.0, 0.0);
    CHECK(s.update(0.15, 0.0).phase == ShaperPhase::identifying);
  }
  SECTION("non-finite times: sample_stream_lost after max_consecutive_rejected") {
    auto cfg = rig_config<double>();
    cfg.max_consecutive_rejected = 10;
    RealTimeShaper<double> s(cfg);
    s.update(0.0, 0.0);
    for (int k = 0; k < 10; ++k) CHECK(s.update(std::nan(""), 0.0).phase == ShaperPhase::identifying);
    const auto c = s.update(std::numeric_limits<double>::infinity(), 0.0);
    CHECK(c.phase == ShaperPhase::faulted);
    CHECK(c.velocity == 0.0);
    CHECK(s.fault() == ShaperFault::sample_stream_lost);
  }
  SECTION("identification that never ends: identification_overrun at the travel limit") {
    auto cfg = rig_config<double>();
    cfg.sample_timeout = 1e6;  // the timeout alone would not fire
    RealTimeShaper<double> s(cfg);
    const double deadline = s.identification_deadline();
    CHECK(deadline == Approx(0.5 * 600 / 60));
    double x_trolley = 0, t_prev = 0;
    for (int k = 0; s.phase() == ShaperPhase::identifying && k < 100000; ++k) {
      const double t = k / 300.0;
      x_trolley += s.velocity_at(t_prev) * (t - t_prev);
      t_prev = t;
      require_contract(s, s.update(t, std::nan("")));
    }
    CHECK(s.fault() == ShaperFault::identification_overrun);
    CHECK(x_trolley <= 0.5 * 600 + 60.0 / 300 + 1e-9);
  }
  SECTION("a window the first step cannot finish within the travel limit is refused") {
    auto cfg = rig_config<double>();
    cfg.K = 1;
    cfg.window_end = 2;  // 480 mm of a 600 mm move before the lock
    CHECK_THROWS_WITH(RealTimeShaper<double>(cfg), Catch::Contains("identification_travel_limit"));
  }
  SECTION("bad settings of the watchdog are refused") {
    auto cfg = rig_config<double>();
    cfg.sample_timeout = 0;
    CHECK_THROWS_WITH(RealTimeShaper<double>(cfg), Catch::Contains("sample_timeout"));
    cfg = rig_config<double>();
    cfg.capacity = max_fit_capacity + 1;
    CHECK_THROWS_WITH(RealTimeShaper<double>(cfg), Catch::Contains("capacity"));
    cfg = rig_config<double>();
    cfg.max_extra_periods = 1 << 30;
    CHECK_THROWS_WITH(RealTimeShaper<double>(cfg), Catch::Contains("max_extra_periods"));
  }
}

TEST_CASE("after the lock the schedule runs on time alone; a lost clock still stops it", "[reliability][shaper]") {
  RealTimeShaper<double> s(rig_config<double>());
  const double V = s.first_step_velocity();
  int k = 0;
  for (; s.phase() == ShaperPhase::identifying; ++k) {
    const double t = k / 300.0;
    s.update(t, swayless_test::velocity_step_response(t, 4.273, 0.01, V));
  }
  REQUIRE(s.phase() == ShaperPhase::shaping);
  // measurements lost for the rest of the move: the move still completes
  for (; k < 300 * 10; ++k) require_contract(s, s.update(k / 300.0, std::nan("")));
  CHECK(s.phase() == ShaperPhase::finished);
  CHECK(s.fault() == ShaperFault::ok);
  // a backwards time during shaping is ignored (the previous command repeats)
  RealTimeShaper<double> s2(rig_config<double>());
  for (k = 0; s2.phase() == ShaperPhase::identifying; ++k) {
    const double t = k / 300.0;
    s2.update(t, swayless_test::velocity_step_response(t, 4.273, 0.01, V));
  }
  const double t_now = s2.switch_times()[1] + 0.01;  // in the cruise
  const double v_now = s2.update(t_now, 0.0).velocity;
  CHECK(v_now == 240.0);
  CHECK(s2.update(0.1, 0.0).velocity == v_now);  // not the first step's level again
  for (int i = 0; i < 40; ++i) s2.update(std::nan(""), 0.0);
  CHECK(s2.fault() == ShaperFault::sample_stream_lost);
  CHECK(s2.update(t_now + 0.1, 0.0).velocity == 0.0);
}

TEST_CASE("garbage data is not called a valid estimate and is not shaped on", "[reliability][refined]") {
  RefinedOptions<double> o;
  o.magnitude = 60;
  RefinedEstimator<double> e(o);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0, 1e6);
  for (int k = 0; k < 180; ++k) e.update(k / 300.0, n(rng));
  const auto r = e.refine();
  CHECK_FALSE(r.ok());

  // the same through the shaper: it stops at rest with a reason
  RealTimeShaper<double> s(rig_config<double>());
  for (int k = 0; s.phase() == ShaperPhase::identifying; ++k) {
    const double t = k / 300.0;
    require_contract(s, s.update(t, swayless_test::velocity_step_response(t, 4.273, 0.01, 60.0) + n(rng)));
  }
  CHECK(s.phase() == ShaperPhase::faulted);
  CHECK(s.fault() == ShaperFault::estimate_too_uncertain);
  CHECK(s.lock_info().refined.status == EstimateStatus::too_uncertain);
  CHECK_FALSE(s.lock_info().used_fallback);

  // capacity is bounded before anything is allocated
  o.capacity = std::size_t(1) << 30;
  CHECK_THROWS_WITH(RefinedEstimator<double>(o), Catch::Contains("capacity"));
}

TEST_CASE("fit_samples_for sizes the refined fit for the rate, within its capacity", "[reliability][shaper]") {
  CHECK(fit_samples_for(0.6, 300.0) == 4096);  // the default covers it
  CHECK(fit_samples_for(0.6, 1e5) == 60616);   // ceil(0.6 * 1e5 * 1.01) + 16
  CHECK_THROWS_WITH(fit_samples_for(0.6, 1e7), Catch::Contains("capacity"));
  CHECK_THROWS_WITH(fit_samples_for(0.6, -1.0), Catch::Contains("-1"));
  CHECK_THROWS_AS(fit_samples_for(std::nan(""), 300.0), std::invalid_argument);
  // sized that way, the fit sees the whole window at 100 kHz
  auto cfg = rig_config<double>();
  cfg.capacity = fit_samples_for(cfg.window_end, 1e5);
  RealTimeShaper<double> s(cfg);
  for (int k = 0; s.phase() == ShaperPhase::identifying; ++k) {
    const double t = k / 1e5;
    s.update(t, swayless_test::velocity_step_response(t, 4.273, 0.01, 60.0));
  }
  CHECK(s.refined_estimator().dropped_samples() == 0);
  CHECK(s.lock_info().refined.samples == 60001);
}

TEST_CASE("a move too long for the Scalar faults instead of scheduling equal switch times", "[reliability][shaper]") {
  auto cfg = rig_config<float>();
  cfg.distance = 4e10f;  // t_f = 1.7e8 s: t_f + T rounds to t_f in float
  RealTimeShaper<float> s(cfg);
  const float V = s.first_step_velocity();
  for (int k = 0; s.phase() == ShaperPhase::identifying; ++k) {
    const double t = k / 300.0;
    s.update(static_cast<float>(t), static_cast<float>(swayless_test::velocity_step_response(t, 4.273, 0.01, V)));
  }
  CHECK(s.fault() == ShaperFault::schedule_not_representable);
  CHECK(s.update(1.0f, 0.0f).velocity == 0.0f);
}

TEST_CASE("the postponement count is computed without integer overflow", "[reliability][shaper]") {
  // A lock long after T̂ (the earliest switch ≫ T): m would be huge; it must fault, not overflow.
  auto cfg = rig_config<double>();
  cfg.distance = 1e10;
  cfg.window_start = 1;
  cfg.window_end = 1e7;  // (t_lock − T̂) / 2T̂ ≈ 5e9 > INT_MAX
  LockContext<double> ctx;
  ctx.earliest = 1e7;
  ctx.move_time = cfg.distance / cfg.v_max;
  const LockDesign<double> d = design_rest_of_move(cfg, 3000.0, 0.01, ctx);
  CHECK(d.fault == ShaperFault::late_first_switch);
  CHECK(d.extra_periods == 0);
  ctx.earliest = 1.0;  // after T̂1 = 0.735 s, within max_extra_periods: postponed by one period
  const LockDesign<double> late = design_rest_of_move(cfg, 4.273, 0.01, ctx);
  CHECK(late.ok());
  CHECK(late.extra_periods == 1);
  CHECK(late.switches.switch_times[0] > 1.0);
}

TEST_CASE("a fit buffer that fills before the lock: the ideal-step fit faults, the driven-mode fit thins it",
          "[reliability][shaper]") {
  // 300 Hz with a 0.6 s window needs ~181 samples (fit_samples_for); 100 are stored.
  const auto run = [](ShaperConfig<double> cfg, bool trolley) {
    cfg.capacity = 100;
    RealTimeShaper<double> s(cfg);
    int k = 0;
    for (; (s.phase() == ShaperPhase::identifying || s.phase() == ShaperPhase::shaping) && k < 3000; ++k) {
      const double t = k / 300.0, step = std::max(t - cfg.pre_roll, 0.0);
      const double x = swayless_test::velocity_step_response(step, 4.273, 0.01, s.first_step_velocity());
      if (trolley)
        s.update(t, x, s.first_step_velocity() * step);
      else
        s.update(t, x);
    }
    return std::make_pair(k, s.lock_info());
  };
  SECTION("the paper's ideal step (RefinedEstimator): fit_buffer_full") {
    const auto r = run(rig_config<double>(), false);
    CHECK(r.first == 101);
    CHECK(r.second.fault == ShaperFault::fit_buffer_full);
  }
  SECTION("the driven mode (a measured trolley, ModeIdentifier): thinned, locked at the window's end") {
    const auto r = run(rig_config<double>(), true);
    CHECK(r.second.fault == ShaperFault::ok);
    CHECK(r.second.locked);
    CHECK(r.second.identified.samples < 100);
    CHECK(std::abs(r.second.estimate.wn / 4.273 - 1) < 1e-6);
  }
  SECTION("the driven mode with a pre-roll") {
    auto cfg = rig_config<double>();
    cfg.pre_roll = 0.2;
    cfg.damping = DampingMechanism::relative;
    const auto r = run(cfg, false);
    CHECK(r.second.fault == ShaperFault::ok);
    CHECK(r.second.locked);
  }
  CHECK(std::string(to_string(ShaperFault::fit_buffer_full)) == "fit_buffer_full");
  CHECK(std::string(describe(ShaperFault::fit_buffer_full)).find("fit_samples_for") != std::string::npos);
}

TEST_CASE("simulate_maneuver refuses unbounded runs and never runs away", "[reliability][maneuver]") {
  auto cfg = rig_config<double>();
  ManeuverOptions<double> o;
  SECTION("a move that needs more samples than max_simulated_samples") {
    cfg.v_max = 1e-9;
    cfg.window_end = 0.6;
    CHECK_THROWS_WITH(simulate_maneuver(LinearModePlant<double>(4.273, 0.01), cfg, o),
                      Catch::Contains("max_simulated_samples"));
  }
  SECTION("a sample interval beyond the timeout") {
    o.sample_rate = 1e-9;
    CHECK_THROWS_WITH(simulate_maneuver(LinearModePlant<double>(4.273, 0.01), cfg, o),
                      Catch::Contains("sample_timeout"));
  }
  SECTION("a plant whose output is not finite stops at rest") {
    const auto r = simulate_maneuver(LinearModePlant<double>(1e300, 0.01), cfg, o);
    CHECK(r.phase == ShaperPhase::faulted);
    CHECK(std::abs(r.final_trolley_position) <= 600);
    CHECK(r.final_trolley_position <= 60 * (0.2 + 2.0 / 300));
  }
}

TEST_CASE("a data gap and noise do not send the refined fit to a wrong, confident minimum", "[reliability][refined]") {
  RefinedOptions<double> o;
  o.magnitude = -60;
  RefinedEstimator<double> e(o);
  for (const auto& s : swayless_test::local_minimum_case)
    if (std::isfinite(s[1])) e.update(s[0], s[1]);
  const auto r = e.refine();
  REQUIRE(r.ok());
  // truth 8.4768 rad/s; the fit's own std is 0.05 rad/s
  CHECK(std::abs(r.wn - swayless_test::local_minimum_case_wn) < 3 * r.wn_std);
  CHECK(r.noise_std < 1.0);  // the true noise is 0.84 mm; the wrong minimum left 5 mm
}

TEST_CASE("core accessors refuse what the bindings used to guard", "[reliability]") {
  IteratedIntegrals<double, 3> integrals;
  integrals.update(0.0, 1.0);
  integrals.update(0.1, 2.0);
  CHECK(std::isnan(integrals.integral(-1)));
  CHECK(std::isnan(integrals.integral(4)));
  CHECK(integrals.integral(0) == 2.0);
  TrapezoidCascade<double, 3> cascade;
  cascade.update(0.0, 1.0);
  CHECK(std::isnan(cascade.integral(7)));

  for (const double dt : {std::numeric_limits<double>::infinity(), std::nan("")}) {
    PendulumPlant<double> pendulum(4.273, 0.01);
    pendulum.advance(dt, 60.0);  // returns (a non-finite step used to loop forever or give NaN)
    CHECK(pendulum.time() == 0.0);
    LinearModePlant<double> linear(4.273, 0.01);
    linear.advance(dt, 60.0);
    CHECK(linear.time() == 0.0);
  }

  RefinedOptions<double> o;
  o.magnitude = 60;
  RefinedEstimator<double> est(o);
  for (int k = 0; k <= 180; ++k) est.update(k / 300.0, 0.01 * k);
  for (const double zeta : {-0.1, 1.0, std::nan("")})
    CHECK(est.refine(zeta).status == EstimateStatus::damping_out_of_range);
}
