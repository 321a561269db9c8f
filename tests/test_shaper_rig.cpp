// The real-time shaper on rig conditions it did not assume before: a drive that
// ramps, damping on the swing, a payload already swinging, the measured trolley.
// The rig is simulated here apart from the library's plants and fits: the
// driven mode in absolute coordinates, x'' + 2αx' + ωn²(x − x_i) = (2α − β) v,
// integrated by RK4 on sub-steps that stop on every break of the trolley's
// acceleration, with the drive executing the shaper's velocity_at(t).
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <vector>

#include "alloc_counter.hpp"
#include "swayless/shaper.hpp"
#include "test_helpers.hpp"

using namespace swayless;
using swayless_test::rel_err;

namespace {

struct Rig {
  double wn = 4.273, zeta = 0.01;
  double beta_fraction = 1;      ///< of the simulated rig: 1 absolute, 0 relative
  double r0 = 0, v0 = 0;         ///< swing at t = 0 (relative to the trolley)
  double rate = 300, noise = 0;  ///< camera
  double offset = 0;             ///< added to every measurement
  bool measure_trolley = false;  ///< feed update(t, x, x_trolley)
  std::uint64_t seed = 1;
};

struct RigRun {
  LockInfo<double> lock;
  ShaperPhase phase = ShaperPhase::identifying;
  double final_trolley = 0, residual = 0, max_speed = 0, min_velocity = 0, end_time = 0;
};

// State of the simulated rig.
struct RigState {
  double x = 0, dx = 0, xi = 0;
};

double swing_amplitude(const Rig& rig, const RigState& s, double v) {
  const double a = rig.zeta * rig.wn, wd = rig.wn * std::sqrt(1 - rig.zeta * rig.zeta);
  const double r = s.x - s.xi, dr = s.dx - v;
  const double q = (dr + a * r) / wd;
  return std::sqrt(r * r + q * q);
}

// Advances the rig from t to t_end under v(t) (piecewise linear between the breaks).
template <typename Velocity>
void advance(const Rig& rig, RigState& s, double t, double t_end, const std::vector<double>& breaks,
             const Velocity& v) {
  const double a = rig.zeta * rig.wn, w2 = rig.wn * rig.wn, b = 2 * rig.beta_fraction * a;
  auto rhs = [&](double tt, const double* y, double* dy) {
    const double vel = v(tt);
    dy[0] = y[1];
    dy[1] = -2 * a * y[1] - w2 * (y[0] - y[2]) + (2 * a - b) * vel;
    dy[2] = vel;
  };
  while (t < t_end) {
    double stop = t_end;
    for (const double br : breaks)
      if (br > t + 1e-15 && br < stop) stop = br;
    const int n = std::max(1, static_cast<int>(std::ceil((stop - t) / 2e-4)));
    const double h = (stop - t) / n;
    double y[3] = {s.x, s.dx, s.xi};
    for (int i = 0; i < n; ++i) {
      // evaluate v inside the interval (left/right limits at the breaks are never sampled)
      const double t0 = t + i * h;
      double k1[3], k2[3], k3[3], k4[3], tmp[3];
      rhs(t0 + 1e-9 * h, y, k1);
      for (int j = 0; j < 3; ++j) tmp[j] = y[j] + 0.5 * h * k1[j];
      rhs(t0 + 0.5 * h, tmp, k2);
      for (int j = 0; j < 3; ++j) tmp[j] = y[j] + 0.5 * h * k2[j];
      rhs(t0 + 0.5 * h, tmp, k3);
      for (int j = 0; j < 3; ++j) tmp[j] = y[j] + h * k3[j];
      rhs(t0 + h - 1e-9 * h, tmp, k4);
      for (int j = 0; j < 3; ++j) y[j] += h / 6 * (k1[j] + 2 * k2[j] + 2 * k3[j] + k4[j]);
    }
    s = {y[0], y[1], y[2]};
    t = stop;
  }
}

std::vector<double> breaks_of(const RealTimeShaper<double>& sh) {
  const double tau = sh.ramp_time(), pre = sh.config().pre_roll;
  std::vector<double> b{pre, pre + tau};
  if (sh.phase() == ShaperPhase::shaping || sh.phase() == ShaperPhase::finished)
    for (const double s : sh.switch_times()) {
      b.push_back(s);
      b.push_back(s + tau);
    }
  return b;
}

// The payload at t = 0 swings with (r0, v0); the trolley is at rest.
RigState start_state(const Rig& rig) { return {rig.r0, rig.v0, 0.0}; }

RigRun run(const ShaperConfig<double>& config, const Rig& rig) {
  RealTimeShaper<double> sh(config);
  RigState s = start_state(rig);
  std::mt19937_64 rng(rig.seed);
  std::normal_distribution<double> gauss(0, 1);
  RigRun out;
  const double h = 1 / rig.rate;
  double t = 0;
  for (int k = 1; k < 200000; ++k) {
    const double t_next = k * h;
    const auto breaks = breaks_of(sh);
    advance(rig, s, t, t_next, breaks, [&](double tt) { return sh.velocity_at(tt); });
    t = t_next;
    const double measured = s.x + rig.offset + (rig.noise > 0 ? rig.noise * gauss(rng) : 0.0);
    const auto c = rig.measure_trolley ? sh.update(t, measured, s.xi) : sh.update(t, measured);
    out.max_speed = std::max(out.max_speed, std::abs(c.velocity));
    out.min_velocity = std::min(out.min_velocity, config.distance > 0 ? c.velocity : -c.velocity);
    if (c.phase == ShaperPhase::faulted) break;
    if (c.phase == ShaperPhase::shaping || c.phase == ShaperPhase::finished) {
      // the drive executes the schedule exactly to its end
      if (t >= sh.end_time()) break;
    }
  }
  out.phase = sh.phase();
  out.lock = sh.lock_info();
  if (out.phase == ShaperPhase::shaping || out.phase == ShaperPhase::finished) {
    const double end = sh.end_time();
    if (end > t) advance(rig, s, t, end, breaks_of(sh), [&](double tt) { return sh.velocity_at(tt); });
    out.end_time = end;
    out.final_trolley = s.xi;
    out.residual = swing_amplitude(rig, s, 0.0);
  }
  return out;
}

// The unshaped pulse (v_max for |D|/v_max from the pre-roll on) on the same rig.
double pulse_residual(const ShaperConfig<double>& config, const Rig& rig) {
  const double pre = config.pre_roll, tf = std::abs(config.distance) / config.v_max;
  const double v = config.distance > 0 ? config.v_max : -config.v_max;
  RigState s = start_state(rig);
  advance(rig, s, 0, pre + tf, {pre, pre + tf}, [&](double tt) { return tt >= pre && tt < pre + tf ? v : 0.0; });
  return swing_amplitude(rig, s, 0.0);
}

bool completed(const RigRun& r) { return r.phase == ShaperPhase::shaping || r.phase == ShaperPhase::finished; }

ShaperConfig<double> rig_config() {
  ShaperConfig<double> c;  // the defaults: K 0.25, 240 mm/s, 600 mm, window (0.35, 0.6)
  c.capacity = 8192;
  return c;
}

}  // namespace

TEST_CASE("an acceleration-limited drive: ramps of one duration keep the filter's zeros", "[shaper][rig]") {
  for (const double accel : {800.0, 2000.0, 5000.0}) {
    for (const double beta : {1.0, 0.0}) {
      CAPTURE(accel, beta);
      ShaperConfig<double> c = rig_config();
      c.drive_acceleration = accel;
      c.damping = beta == 1.0 ? DampingMechanism::absolute : DampingMechanism::relative;
      Rig rig;
      rig.beta_fraction = beta;
      const RigRun r = run(c, rig);
      REQUIRE(completed(r));
      CHECK(r.lock.driven_model);
      CHECK(rel_err(r.lock.estimate.wn, rig.wn) <= 1e-4);
      CHECK(r.final_trolley == Approx(600).margin(1e-6));
      // the ramps never need more than the declared acceleration
      CHECK(r.max_speed <= 240.0);
      CHECK(r.min_velocity >= 0.0);
      const double pulse = pulse_residual(c, rig);
      CHECK(r.residual <= 1e-3 * pulse);
      CHECK(r.lock.residual_swing == 0.0);
    }
  }
}

TEST_CASE("the ramp time bounds the acceleration of every commanded change", "[shaper][rig]") {
  ShaperConfig<double> c = rig_config();
  c.drive_acceleration = 1000;
  RealTimeShaper<double> sh(c);
  CHECK(sh.ramp_time() == Approx(240.0 / 1000));
  // during identification: the first step ramps
  CHECK(sh.velocity_at(0.0) == 0.0);
  CHECK(sh.velocity_at(0.03) == Approx(60 * 0.03 / 0.24));
  CHECK(sh.velocity_at(0.5) == 60.0);
  CHECK(sh.commanded_trolley_position(0.24) == Approx(60 * 0.24 / 2));
  CHECK(sh.commanded_trolley_position(0.5) == Approx(60 * (0.5 - 0.12)));
  // the drive never needs more than the limit, also when ramps overlap (τ > T)
  for (const double accel : {1000.0, 150.0}) {
    CAPTURE(accel);
    c.drive_acceleration = accel;
    Rig rig;
    RealTimeShaper<double> s2(c);
    RigState st = start_state(rig);
    double t = 0, previous_v = 0, worst_accel = 0;
    for (int k = 1; k < 6000; ++k) {
      const double tn = k / rig.rate;
      advance(rig, st, t, tn, breaks_of(s2), [&](double tt) { return s2.velocity_at(tt); });
      t = tn;
      const auto cmd = s2.update(t, st.x);
      worst_accel = std::max(worst_accel, std::abs(cmd.velocity - previous_v) * rig.rate);
      previous_v = cmd.velocity;
      if (cmd.phase == ShaperPhase::finished) break;
    }
    CHECK(s2.phase() == ShaperPhase::finished);
    if (accel < 200) CHECK(s2.ramp_time() > s2.lock_info().filter.T);  // the ramps overlap
    CHECK(worst_accel <= accel * (1 + 1e-9));
    CHECK(st.xi == Approx(600).margin(1e-6));
  }
}

TEST_CASE("an already swinging payload: the move cancels the swing it had and the one it excites",
          "[shaper][rig][swing]") {
  const double phases[] = {0.0, 1.3, 2.6, 3.9, 5.2};
  for (const auto policy : {InitialStatePolicy::estimate, InitialStatePolicy::detect}) {
    for (const double phase : phases) {
      for (const double accel : {0.0, 2000.0}) {
        CAPTURE(to_string(policy), phase, accel);
        ShaperConfig<double> c = rig_config();
        c.pre_roll = 0.5;
        c.initial_state = policy;
        if (accel > 0) c.drive_acceleration = accel;
        Rig rig;
        const double amplitude = 6, wd = rig.wn * std::sqrt(1 - rig.zeta * rig.zeta);
        rig.r0 = amplitude * std::cos(phase);
        rig.v0 = -amplitude * wd * std::sin(phase) - rig.zeta * rig.wn * rig.r0;
        const RigRun r = run(c, rig);
        REQUIRE(completed(r));
        CHECK(rel_err(r.lock.estimate.wn, rig.wn) <= 1e-4);
        CHECK(r.lock.swing_estimated);
        CHECK(r.lock.swing_cancelled);
        CHECK(r.lock.initial_swing == Approx(amplitude).epsilon(1e-3));
        CHECK(r.final_trolley == Approx(600).margin(1e-6));
        CHECK(r.min_velocity >= 0.0);
        CHECK(r.max_speed <= 240.0);
        const double pulse = pulse_residual(c, rig);
        CHECK(r.residual <= 1e-3 * pulse);
        CHECK(r.residual <= 2e-3);  // mm, of a 6 mm swing
      }
    }
  }
}

TEST_CASE("a filter designed for a payload at rest leaves an initial swing swinging", "[shaper][rig][swing]") {
  // the reference the previous case improves on: the same swing, the paper's design
  ShaperConfig<double> c = rig_config();
  c.pre_roll = 0.5;
  c.initial_state = InitialStatePolicy::estimate;
  Rig rig;
  rig.r0 = 6;
  const RigRun cancelled = run(c, rig);
  ShaperConfig<double> plain = rig_config();
  plain.pre_roll = 0.5;  // at rest assumed: the swing is not in the model
  const RigRun left = run(plain, rig);
  REQUIRE(completed(cancelled));
  REQUIRE(completed(left));
  CHECK(left.residual > 0.2 * rig.r0);
  CHECK(left.residual > 100 * cancelled.residual);
}

TEST_CASE("detect keeps the paper's design for a payload at rest", "[shaper][rig][swing]") {
  ShaperConfig<double> c = rig_config();
  c.pre_roll = 0.5;
  c.initial_state = InitialStatePolicy::detect;
  Rig rig;
  rig.noise = 0.5;
  int swings_seen = 0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    rig.seed = seed;
    const RigRun r = run(c, rig);
    REQUIRE(completed(r));
    swings_seen += r.lock.swing_estimated ? 1 : 0;
  }
  // the test is at the 0.1 % level: 10 runs at rest all keep the rest model (p ≈ 0.99)
  CHECK(swings_seen == 0);
}

TEST_CASE("the measured trolley is the identification's input", "[shaper][rig]") {
  for (const double accel : {0.0, 800.0}) {
    CAPTURE(accel);
    ShaperConfig<double> c = rig_config();
    if (accel > 0) c.drive_acceleration = accel;
    c.damping = DampingMechanism::relative;
    Rig rig;
    rig.beta_fraction = 0;
    rig.measure_trolley = true;
    const RigRun r = run(c, rig);
    REQUIRE(completed(r));
    CHECK(r.lock.driven_model);
    CHECK(rel_err(r.lock.estimate.wn, rig.wn) <= 1e-4);
    CHECK(r.residual <= 1e-3 * pulse_residual(c, rig));
  }
}

TEST_CASE("backward moves on a real rig mirror the forward ones", "[shaper][rig]") {
  ShaperConfig<double> c = rig_config();
  c.distance = -600;
  c.drive_acceleration = 2000;
  c.pre_roll = 0.5;
  c.initial_state = InitialStatePolicy::estimate;
  Rig rig;
  rig.r0 = 4;
  rig.v0 = 10;
  const RigRun r = run(c, rig);
  REQUIRE(completed(r));
  CHECK(r.final_trolley == Approx(-600).margin(1e-6));
  CHECK(r.min_velocity >= 0.0);  // never forward
  CHECK(r.residual <= 1e-3 * pulse_residual(c, rig));
}

TEST_CASE("real-rig options are validated", "[shaper][rig][validation]") {
  auto message = [](ShaperConfig<double> c) {
    try {
      RealTimeShaper<double> s(c);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  ShaperConfig<double> c = rig_config();
  c.drive_acceleration = 0;
  CHECK_THAT(message(c), Catch::Contains("drive_acceleration") && Catch::Contains("got 0"));
  c = rig_config();
  c.drive_acceleration = std::nan("");
  CHECK_THAT(message(c), Catch::Contains("drive_acceleration"));
  c = rig_config();
  c.pre_roll = -0.1;
  CHECK_THAT(message(c), Catch::Contains("pre_roll") && Catch::Contains("-0.1"));
  c = rig_config();
  c.initial_state = InitialStatePolicy::estimate;
  CHECK_THAT(message(c), Catch::Contains("pre_roll") && Catch::Contains("estimate"));
  c = rig_config();
  c.damping = static_cast<DampingMechanism>(7);
  CHECK_THAT(message(c), Catch::Contains("damping") && Catch::Contains("7"));
}

TEST_CASE("the real-rig update path does not allocate", "[shaper][rig][alloc]") {
  ShaperConfig<double> c = rig_config();
  c.drive_acceleration = 2000;
  c.pre_roll = 0.5;
  c.initial_state = InitialStatePolicy::detect;
  RealTimeShaper<double> sh(c);
  Rig rig;
  rig.r0 = 3;
  RigState s = start_state(rig);
  double t = 0;
  swayless_test::arm_allocation_counter();
  for (int k = 1; k < 2000 && sh.phase() != ShaperPhase::finished; ++k) {
    const double tn = k / rig.rate;
    // a simple Euler rig here: the point is the allocation count, not accuracy
    const double v = sh.velocity_at(t);
    s.dx += (-2 * rig.zeta * rig.wn * s.dx - rig.wn * rig.wn * (s.x - s.xi)) / rig.rate;
    s.x += s.dx / rig.rate;
    s.xi += v / rig.rate;
    t = tn;
    (void)sh.update(t, s.x, s.xi);
  }
  CHECK(swayless_test::disarm_allocation_counter() == 0);
  CHECK(sh.lock_info().locked);
}
