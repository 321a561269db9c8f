// The library's defaults on rigs nobody described (the adaptive lock, listen(),
// the damping and the swing decided by the data, the offset unknown), checked
// against the independent Lagrangian rig of sim/rig.hpp (a nonlinear pendulum,
// Dormand–Prince: no model or integrator shared with the estimators) and against
// analytic truths; and the pieces that make any lock time work.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <swayless/swayless.hpp>
#include <vector>

#include "test_helpers.hpp"

using namespace swayless;

namespace {

/// A single pendulum of `length` mm with 1 % damping on the swing (friction at the pivot).
RigParameters<double> rope(double length) {
  return with_first_mode_damping(RigParameters<double>::single_pendulum(length), 0.01, DampingMechanism::relative);
}

/// The first mode's |λ| of the rig's linearisation (what the shaper estimates).
double first_mode_wn(const RigPlant<double>& plant) {
  const auto& lin = plant.rig().linearisation();
  return std::hypot(lin.decay_rate(0), lin.damped_frequency(0));
}

/// The first-mode amplitude the unshaped pulse leaves, from the plant's state, the pulse from `start`.
double pulse_first_mode(const RigPlant<double>& plant, double start, double distance, double v_max) {
  PendulumRig<double> rig = plant.rig();
  const auto motion = PiecewiseLinearVelocity<double>::staircase({start, start + distance / v_max}, {v_max, 0.0},
                                                                 plant.drive_acceleration());
  rig.advance_to(motion.times().back(), motion);
  rig.advance_to(rig.time() + 5e-4, motion);
  return rig.modal_amplitudes()[0];
}

/// A camera of a real rig: σ 0.5 mm, 300 Hz, 2 % of the frames lost, ±0.3 ms stamps,
/// a 55 mm zero the shaper is not told, the trolley's encoder, 1 s of idle frames.
ManeuverOptions<double> real_camera(std::uint64_t seed) {
  ManeuverOptions<double> o;
  o.noise = 0.5;
  o.seed = seed;
  o.frame_drop = 0.02;
  o.timestamp_jitter = 3e-4;
  o.offset = 55;
  o.encoder = true;
  o.listen = 1.0;
  return o;
}

}  // namespace

TEST_CASE("the defaults on an independent rig: at rest, swinging, short and long ropes", "[default][rig]") {
  struct Case {
    const char* name;
    double length, swing, accel;
  };
  const Case cases[] = {{"lab rope 0.54 m at rest", 540, 0, 0},
                        {"lab rope swinging 6 mm", 540, 6, 0},
                        {"lab rope, drive 800 mm/s^2", 540, 0, 800},
                        {"short rope 0.15 m", 150, 0, 0},
                        {"long rope 2.5 m (the move shorter than the filter)", 2500, 0, 0}};
  for (const Case& c : cases) {
    std::vector<double> errors, reductions;
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      RigPlant<double> plant(rope(c.length), c.accel);
      if (c.swing > 0) plant.swing(c.swing, 2.1 * static_cast<double>(seed), 0);  // three phases
      ShaperConfig<double> config;  // the defaults: only what a user knows
      config.K = 0.25;
      config.v_max = 240;
      config.distance = 600;
      if (c.accel > 0) config.drive_acceleration = c.accel;
      const ManeuverResult<double> r = simulate_maneuver(plant, config, real_camera(seed));
      const double wn = first_mode_wn(plant);
      const double pulse = pulse_first_mode(plant, r.lock.step_time, 600, 240);
      INFO(c.name << ", seed " << seed << ": lock " << r.lock.elapsed << " s (" << to_string(r.lock.reason) << "), wn "
                  << r.lock.estimate.wn << " / " << wn << ", first mode left " << r.mode_residual[0] << " of " << pulse
                  << " mm, fault " << to_string(r.lock.fault));
      REQUIRE(r.phase == ShaperPhase::finished);
      errors.push_back(swayless_test::rel_err(r.lock.estimate.wn, wn));
      reductions.push_back(1 - r.mode_residual[0] / pulse);
      CHECK(errors.back() < 0.05);  // no run far off (scripts/default_targets.py: 20 seeds, the worst ones)
      CHECK(reductions.back() > 0.97);
      CHECK(std::abs(r.final_trolley_position - 600) < 0.1);
      CHECK(r.wrong_sign_commands == 0);
      // what the shaper decided, reported
      CHECK((r.lock.reason == LockReason::precision || r.lock.reason == LockReason::first_switch));
      CHECK(r.lock.step_time == Approx(1.0).margin(2.0 / 300));
      CHECK(r.lock.elapsed == Approx(r.lock.time - r.lock.step_time));
      CHECK(r.lock.listened == Approx(1.0).margin(0.02));
      CHECK(r.lock.trials >= 3);
      CHECK(r.lock.driven_model);
      CHECK(r.lock.identified.offset == Approx(55).margin(2));
      if (c.swing > 0) CHECK(r.lock.swing_estimated);
    }
    std::sort(errors.begin(), errors.end());
    std::sort(reductions.begin(), reductions.end());
    INFO(c.name << ": median wn error " << errors[1] << ", median first-mode reduction " << reductions[1]);
    CHECK(errors[1] < 0.02);  // the targets of docs/guide.md ("Any rig by default")
    CHECK(reductions[1] > 0.99);
  }
}

TEST_CASE("the 10 m rope of an industrial crane: 1 m/s, 20 m, a 30 Hz camera, sigma 3 mm", "[default][rig]") {
  RigPlant<double> plant(rope(10000));
  ShaperConfig<double> config;
  config.K = 0.25;
  config.v_max = 1000;
  config.distance = 20000;
  ManeuverOptions<double> o = real_camera(3);
  o.sample_rate = 30;
  o.noise = 3;
  const ManeuverResult<double> r = simulate_maneuver(plant, config, o);
  const double wn = first_mode_wn(plant);
  INFO("lock " << r.lock.elapsed << " s (" << to_string(r.lock.reason) << "), wn " << r.lock.estimate.wn << " / "
               << wn);
  REQUIRE(r.phase == ShaperPhase::finished);
  CHECK(swayless_test::rel_err(r.lock.estimate.wn, wn) < 0.025);
  CHECK(r.mode_residual[0] < 0.01 * pulse_first_mode(plant, r.lock.step_time, 20000, 1000));
  CHECK(std::abs(r.final_trolley_position - 20000) < 1);
}

TEST_CASE("listen(): idle samples on the caller's clock, then the step at the first update()", "[default][shaper]") {
  ShaperConfig<double> config;
  const double wn = 4.273, zeta = 0.01, origin = 1000;  // the caller's clock starts anywhere
  RealTimeShaper<double> s(config);
  for (int k = 0; k < 300; ++k) {
    const ShaperCommand<double> c = s.listen(origin + k / 300.0, 0.0);
    CHECK(c.velocity == 0);
    CHECK(c.phase == ShaperPhase::listening);
  }
  CHECK(s.start_time() == origin);
  // an unusable time while listening commands 0 (it once repeated the step's K·v_max: fuzz_shaper)
  CHECK(s.update(std::nan(""), 0.0).velocity == 0);
  CHECK(s.update(origin, 0.0).velocity == 0);  // before the latest time: unusable too
  CHECK(s.phase() == ShaperPhase::listening);
  const double step = origin + 1.0;
  const double V = s.first_step_velocity();
  for (int k = 300; s.phase() == ShaperPhase::identifying || s.phase() == ShaperPhase::listening; ++k) {
    const double t = origin + k / 300.0;
    const ShaperCommand<double> c = s.update(t, swayless_test::velocity_step_response(t - step, wn, zeta, V));
    if (c.phase == ShaperPhase::identifying) CHECK(c.velocity == V);
    REQUIRE(k < 3000);
  }
  REQUIRE(s.phase() == ShaperPhase::shaping);
  CHECK(s.step_time() == Approx(step));
  CHECK(s.lock_info().step_time == Approx(step));
  CHECK(s.lock_info().listened == Approx(1.0).margin(2.0 / 300));
  CHECK(s.lock_info().estimate.wn == Approx(wn).epsilon(1e-6));  // noise-free, the exact model
  CHECK(s.switch_times()[0] > s.lock_info().time);               // times out are the caller's
  CHECK(s.velocity_at(s.switch_times()[0] - 1e-9) == Approx(V));
  CHECK(s.velocity_at(s.end_time() + 1) == 0);
  CHECK(s.velocity_at(origin + 0.5) == 0);  // before the step
}

TEST_CASE("listen(): a sensor quieter at rest than in motion keeps its moving samples (idle samples scaled apart)",
          "[default][shaper][outliers]") {
  // A quantised encoder at rest reads one value, a camera sees no blur: the idle
  // history's residuals are all but zero. Judged against the median of every sample,
  // the moving ones were all outliers (no_valid_estimate at the lock, seen on camera
  // frames with a pre-roll). Here: 1 s idle reading exactly 0, then the analytic
  // response quantised to 1 mm (uniform error, 0.29 mm rms).
  const double wn = 4.273, zeta = 0.01, q = 1.0;
  for (const bool paper : {true, false}) {
    ShaperConfig<double> config = paper ? ShaperConfig<double>::paper() : ShaperConfig<double>{};
    RealTimeShaper<double> s(config);
    const double V = s.first_step_velocity();
    for (int k = -300; k < 0; ++k) s.listen(k / 300.0, 0.0);
    for (int k = 0; s.phase() == ShaperPhase::identifying || s.phase() == ShaperPhase::listening; ++k) {
      const double t = k / 300.0;
      s.update(t, q * std::round(swayless_test::velocity_step_response(t, wn, zeta, V) / q));
      REQUIRE(k < 3000);
    }
    const LockInfo<double>& lock = s.lock_info();
    INFO((paper ? "paper" : "default") << ": " << to_string(s.fault()) << ", wn " << lock.estimate.wn << " +- "
                                       << lock.refined.wn_std << ", outliers " << lock.refined.outliers << " of "
                                       << lock.refined.samples + lock.refined.outliers);
    REQUIRE(s.phase() == ShaperPhase::shaping);
    CHECK(lock.refined.outliers <= 0.02 * (lock.refined.samples + lock.refined.outliers));
    CHECK(swayless_test::rel_err(lock.estimate.wn, wn) < 0.02);
  }
}

TEST_CASE("a non-oscillatory mode (zeta -> 1) finishes its move without a filter", "[default][shaper]") {
  ShaperConfig<double> config;  // (the plant's model needs zeta < 1; the fit's domain ends at 0.99)
  const ManeuverResult<double> r = simulate_maneuver(LinearModePlant<double>(2 * pi<double>, 0.998), config);
  REQUIRE(r.phase == ShaperPhase::finished);
  CHECK(r.lock.non_oscillatory);
  CHECK(r.lock.fault == ShaperFault::ok);
  CHECK(r.final_trolley_position == Approx(600).margin(1e-6));
  CHECK(r.max_abs_command <= config.v_max);
}

TEST_CASE("any lock time works: a late lock reschedules the rest of the move (the peer's 30 pi case)",
          "[default][shaper]") {
  // K = 0.2, zeta = 0.2, wn = 30 pi (T = 0.068 s) with a 2 s window: the lock comes ~30 periods late.
  ShaperConfig<double> config = ShaperConfig<double>::paper();
  config.K = 0.2;
  config.window_start = 0.3;
  config.window_end = 2.0;
  config.distance = 1200;  // t_f = 5 s
  config.capacity = fit_samples_for(2.0, 300.0);
  const double wn = 30 * pi<double>, zeta = 0.2;
  SECTION("the paper's postponement is capped: late_first_switch") {
    const ManeuverResult<double> r = simulate_maneuver(LinearModePlant<double>(wn, zeta), config);
    CHECK(r.lock.fault == ShaperFault::late_first_switch);
  }
  SECTION("reschedule: designed from the lock, exact") {
    config.late_lock = LateLockPolicy::reschedule;
    const ManeuverResult<double> r = simulate_maneuver(LinearModePlant<double>(wn, zeta), config);
    REQUIRE(r.phase == ShaperPhase::finished);
    const double pulse_left = residual_amplitude(LinearModePlant<double>(wn, zeta), pulse(1200.0, 240.0));
    CHECK(r.residual_amplitude < 1e-6 * pulse_left);
    CHECK(r.final_trolley_position == Approx(1200).margin(1e-6));
    CHECK(r.switch_times.front() >= r.lock.time);
  }
}

TEST_CASE("a move shorter than the filter (T1 < t_f <= T2) is shaped exactly", "[default][profile]") {
  // a 2.5 m rope (T = 3.2 s) and a 2.5 s move: the pulse ends before the filter's last impulse
  const double wn = 1.98, zeta = 0.01;
  ShaperConfig<double> config = ShaperConfig<double>::paper();
  config.window_start = 0.5;
  config.window_end = 1.3;
  const ManeuverResult<double> r = simulate_maneuver(LinearModePlant<double>(wn, zeta), config);
  REQUIRE(r.phase == ShaperPhase::finished);
  REQUIRE(r.lock.filter.delays()[2] >= 2.5);
  const double pulse_left = residual_amplitude(LinearModePlant<double>(wn, zeta), pulse(600.0, 240.0));
  CHECK(r.residual_amplitude < 1e-6 * pulse_left);
  CHECK(r.final_trolley_position == Approx(600).margin(1e-6));
  for (double v : r.velocities) CHECK((v >= 0 && v <= 240));
}

TEST_CASE("the schedule is anchored to the sample at which the step was commanded", "[default][shaper]") {
  // a pre-roll whose end falls between frames (uneven intervals): the step comes at
  // the first frame after it, and the schedule counts from that frame
  ShaperConfig<double> config = ShaperConfig<double>::paper();
  config.pre_roll = 0.5;
  config.damping = DampingMechanism::relative;
  config.capacity = fit_samples_for(1.1, 300.0) * 2;
  ManeuverOptions<double> o;
  o.interval_jitter = 0.3;
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    o.seed = seed;
    const ManeuverResult<double> r = simulate_maneuver(LinearModePlant<double>(4.273, 0.01), config, o);
    REQUIRE(r.phase == ShaperPhase::finished);
    CHECK(r.lock.step_time >= 0.5);
    CHECK(r.final_trolley_position == Approx(600).margin(1e-6));
  }
}
