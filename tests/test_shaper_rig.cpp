// The real-time shaper on rig conditions it did not assume before: a drive that
// ramps, damping on the swing, a payload already swinging, the measured trolley.
// The rig is simulated here apart from the library's plants and fits: the
// driven mode in absolute coordinates, x'' + 2αx' + ωn²(x − x_i) = (2α − β) v,
// integrated by RK4 on sub-steps that stop on every break of the trolley's
// acceleration, with the drive executing the shaper's velocity_at(t). The
// nonlinear rig of sim/rig.hpp (a single pendulum from its Lagrangian) is the
// second, through simulate_maneuver.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "alloc_counter.hpp"
#include "swayless/design/ramped_profile.hpp"
#include "swayless/shaper/real_time_shaper.hpp"
#include "swayless/sim/maneuver.hpp"
#include "swayless/sim/rig.hpp"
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

struct DriveLimits {
  double worst_acceleration = 0;  ///< largest |Δv|/h of velocity_at on a fine grid
  double max_speed = 0;           ///< largest |velocity_at|
  double min_velocity = 0;        ///< most negative velocity in the direction of the move
  double distance = 0;            ///< ∫ velocity_at (the trapezoid rule on the grid: exact on its linear pieces)
};

// The commanded motion of a locked shaper, sampled on a grid of h from 0 to its
// end (nothing of the design used: a ramp overlap or a missed corner shows up
// as a slope above the limit).
DriveLimits sample_drive(const RealTimeShaper<double>& sh, double h = 1e-4) {
  DriveLimits d;
  const double sign = sh.config().distance > 0 ? 1 : -1, end = sh.end_time() + 0.1;
  double previous = sh.velocity_at(0.0);
  const int n = static_cast<int>(std::ceil(end / h));
  for (int k = 1; k <= n; ++k) {
    const double v = sh.velocity_at(k * h);
    d.worst_acceleration = std::max(d.worst_acceleration, std::abs(v - previous) / h);
    d.max_speed = std::max(d.max_speed, std::abs(v));
    d.min_velocity = std::min(d.min_velocity, sign * v);
    d.distance += (v + previous) * h / 2;
    previous = v;
  }
  return d;
}

struct RigRun {
  LockInfo<double> lock;
  ShaperPhase phase = ShaperPhase::identifying;
  double final_trolley = 0, residual = 0, max_speed = 0, min_velocity = 0, end_time = 0;
  DriveLimits drive;  ///< the commanded motion on a fine grid (sample_drive)
  /// At rest at the start: the residual of the same commands on the rig with the identified ωn, ζ.
  double residual_on_identified_mode = std::nan("");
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
  std::vector<double> b{pre, pre + sh.first_ramp_time()};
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
    out.drive = sample_drive(sh);
    out.final_trolley = s.xi;
    out.residual = swing_amplitude(rig, s, 0.0);
    if (rig.r0 == 0 && rig.v0 == 0) {
      // the same commands on a rig whose mode is the identified one: what the
      // design leaves apart from the error of the estimate
      Rig as_identified = rig;
      as_identified.wn = out.lock.estimate.wn;
      as_identified.zeta = out.lock.estimate.zeta;
      RigState q = start_state(as_identified);
      advance(as_identified, q, 0, end, breaks_of(sh), [&](double tt) { return sh.velocity_at(tt); });
      out.residual_on_identified_mode = swing_amplitude(as_identified, q, 0.0);
    }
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
  ShaperConfig<double> c = ShaperConfig<double>::paper();  // the defaults: K 0.25, 240 mm/s, 600 mm, window (0.35, 0.6)
  c.capacity = 8192;
  return c;
}

}  // namespace

TEST_CASE("an acceleration-limited drive: the first step ramps at the limit, the rest cancels it", "[shaper][rig]") {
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
      CHECK(r.max_speed <= 240.0);
      CHECK(r.min_velocity >= 0.0);
      const double pulse = pulse_residual(c, rig);
      WARN("drive at " << accel << " mm/s^2, beta fraction " << beta << ": residual on the RK4 rig " << r.residual
                       << " mm (pulse " << pulse << " mm), predicted " << r.lock.residual_swing << " mm, wn error "
                       << rel_err(r.lock.estimate.wn, rig.wn));
      CHECK(r.residual <= 1e-3 * pulse);
      // the design is exact for the mode it identified (RK4 truncation aside); what
      // is left on the rig comes from the estimate's error
      WARN("  on a rig with the identified mode: " << r.residual_on_identified_mode << " mm");
      CHECK(r.residual_on_identified_mode <= 1e-7);
      CHECK(r.lock.swing_cancelled);
      CHECK(r.lock.residual_swing <= 1e-9);
      // the commanded motion, sampled: never above the limit, v_max or backwards, on target
      CHECK(r.drive.worst_acceleration <= accel * (1 + 1e-6));
      CHECK(r.drive.max_speed <= 240.0);
      CHECK(r.drive.min_velocity >= 0.0);
      CHECK(r.drive.distance == Approx(600).margin(1e-6));
      const RealTimeShaper<double> sh(c);
      CHECK(sh.first_ramp_time() == Approx(60 / accel).epsilon(1e-15));
      CHECK(sh.ramp_time() == Approx(240 / accel).epsilon(1e-15));
    }
  }
}

TEST_CASE("an acceleration-limited drive: the commanded motion keeps the limit, v_max, its sign and the distance",
          "[shaper][rig]") {
  for (const double accel : {5000.0, 2000.0, 800.0, 400.0, 250.0}) {
    for (const double distance : {600.0, -600.0, 1500.0}) {
      CAPTURE(accel, distance);
      ShaperConfig<double> c = rig_config();
      c.drive_acceleration = accel;
      // the sharp first ramp at every limit here (by default a drive with
      // v_max / a > 0.5 s, 400 and 250 mm/s², ramps every change alike)
      c.sharp_first_ramp_up_to = std::numeric_limits<double>::infinity();
      c.distance = distance;
      Rig rig;
      RealTimeShaper<double> sh(c);
      RigState st = start_state(rig);
      double t = 0;
      for (int k = 1; k < 200000 && sh.phase() == ShaperPhase::identifying; ++k) {
        advance(rig, st, t, k / rig.rate, breaks_of(sh), [&](double tt) { return sh.velocity_at(tt); });
        t = k / rig.rate;
        (void)sh.update(t, st.x);
      }
      REQUIRE(sh.phase() == ShaperPhase::shaping);
      const DriveLimits d = sample_drive(sh);
      CHECK(d.worst_acceleration <= accel * (1 + 1e-6));
      CHECK(d.worst_acceleration >= accel * (1 - 1e-6));  // the first ramp is at the limit
      CHECK(d.max_speed <= 240.0);
      CHECK(d.min_velocity >= 0.0);
      CHECK(d.distance == Approx(distance).margin(1e-6));
      // the exact profile (RampedProfile with the first ramp's own time) agrees
      const RampedProfile<double> profile(sh.schedule(), sh.ramp_time(), sh.first_ramp_time());
      CHECK(profile.distance() == Approx(distance).margin(1e-9));
      CHECK(profile.duration() == Approx(sh.end_time()).epsilon(1e-15));
      double worst_difference = 0, worst_profile_accel = 0;
      for (double tt = 0; tt < sh.end_time() + 0.05; tt += 1e-3) {
        worst_difference = std::max(worst_difference, std::abs(profile.velocity(tt) - sh.velocity_at(tt)));
        worst_profile_accel = std::max(worst_profile_accel, std::abs(profile.acceleration(tt)));
      }
      CHECK(worst_difference <= 1e-9);
      CHECK(worst_profile_accel <= accel * (1 + 1e-9));
      // the predicted residual: 0 where the design is exact
      if (sh.lock_info().swing_cancelled) CHECK(sh.lock_info().residual_swing <= 1e-9);
    }
  }
}

TEST_CASE("the ramp time bounds the acceleration of every commanded change", "[shaper][rig]") {
  ShaperConfig<double> c = rig_config();
  c.drive_acceleration = 1000;
  RealTimeShaper<double> sh(c);
  CHECK(sh.ramp_time() == Approx(240.0 / 1000));
  CHECK(sh.first_ramp_time() == Approx(60.0 / 1000));
  // during identification: the first step ramps at the limit
  CHECK(sh.velocity_at(0.0) == 0.0);
  CHECK(sh.velocity_at(0.03) == Approx(60 * 0.03 / 0.06));
  CHECK(sh.velocity_at(0.06) == 60.0);
  CHECK(sh.velocity_at(0.5) == 60.0);
  CHECK(sh.commanded_trolley_position(0.06) == Approx(60 * 0.06 / 2));
  CHECK(sh.commanded_trolley_position(0.5) == Approx(60 * (0.5 - 0.03)));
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
    if (accel < 200) {
      CHECK(s2.ramp_time() > s2.lock_info().filter.T);  // the ramps overlap
      // a slow drive (τ > sharp_first_ramp_up_to) ramps the first step over τ too:
      // the boxcar design, which cancels the identified mode exactly
      CHECK(s2.first_ramp_time() == s2.ramp_time());
      CHECK(s2.lock_info().swing_cancelled);
    } else {
      CHECK(s2.first_ramp_time() == Approx(60.0 / accel));
    }
    CHECK(worst_accel <= accel * (1 + 1e-9));
    CHECK(st.xi == Approx(600).margin(1e-6));
    const DriveLimits d = sample_drive(s2);
    CHECK(d.worst_acceleration <= accel * (1 + 1e-6));
    CHECK(d.max_speed <= 240.0);
    CHECK(d.min_velocity >= 0.0);
    // the swing left: none where the design is exact; else what LockInfo predicts
    const double residual = swing_amplitude(rig, st, 0.0), pulse = pulse_residual(c, rig);
    const auto& lock = s2.lock_info();
    WARN("drive at " << accel << " mm/s^2: cancelled " << lock.swing_cancelled << ", residual " << residual
                     << " mm (predicted " << lock.residual_swing << ", pulse " << pulse << ")");
    // the same commands on a rig with the identified mode: exactly the prediction
    Rig as_identified = rig;
    as_identified.wn = lock.estimate.wn;
    as_identified.zeta = lock.estimate.zeta;
    RigState q = start_state(as_identified);
    advance(as_identified, q, 0, s2.end_time(), breaks_of(s2), [&](double tt) { return s2.velocity_at(tt); });
    const double left = swing_amplitude(as_identified, q, 0.0);
    CHECK(left == Approx(lock.residual_swing).margin(1e-7).epsilon(1e-6));
    if (lock.swing_cancelled) CHECK(residual <= 1e-3 * pulse);
  }
}

namespace {

// The first mode's amplitude the unshaped pulse (v_max from the pre-roll on for
// |D|/v_max, ramped at the drive's limit) leaves on the rig of sim/rig.hpp.
double rig_pulse_first_mode(const RigPlant<double>& plant, const ShaperConfig<double>& c) {
  PendulumRig<double> rig = plant.rig();
  const double tf = std::abs(c.distance) / c.v_max, v = c.distance > 0 ? c.v_max : -c.v_max;
  const auto motion =
      PiecewiseLinearVelocity<double>::staircase({c.pre_roll, c.pre_roll + tf}, {v, 0.0}, plant.drive_acceleration());
  rig.advance_to(motion.times().back() + 5e-4, motion);
  return rig.modal_amplitudes()[0];
}

}  // namespace

TEST_CASE("an acceleration-limited drive on the Lagrangian rig: the first ramp at the limit is cancelled",
          "[shaper][rig]") {
  // the single pendulum of sim/rig.hpp (nonlinear; air drag, ζ = 0.01 of the
  // first mode), noise-free, the drive executing velocity_at() exactly
  const double wn = 4.273, g = 9810;
  const RigParameters<double> p =
      with_first_mode_damping(RigParameters<double>::single_pendulum(g / (wn * wn)), 0.01, DampingMechanism::absolute);
  for (const double accel : {800.0, 2000.0}) {
    for (const double swing : {0.0, 6.0}) {
      CAPTURE(accel, swing);
      ShaperConfig<double> c = rig_config();
      c.drive_acceleration = accel;
      if (swing > 0) {
        c.pre_roll = 0.5;
        c.initial_state = InitialState::estimate;
      }
      RigPlant<double> plant(p, accel);
      if (swing > 0) plant.swing(swing, 1.3);
      ManeuverOptions<double> o;
      o.encoder = swing > 0;  // one run each way: the commanded and the measured trolley
      const ManeuverResult<double> r = simulate_maneuver(plant, c, o);
      REQUIRE(r.phase == ShaperPhase::finished);
      CHECK(r.lock.swing_cancelled);
      CHECK(r.lock.swing_estimated == (swing > 0));
      CHECK(rel_err(r.lock.estimate.wn, wn) <= 2e-3);  // the rig is a nonlinear pendulum
      CHECK(r.final_trolley_position == Approx(600).margin(1e-6));
      CHECK(r.max_abs_drive_acceleration <= accel * (1 + 1e-9));
      CHECK(r.max_abs_drive_velocity <= 240.0);
      CHECK(r.wrong_sign_commands == 0);
      const double pulse = rig_pulse_first_mode(plant, c);
      WARN("Lagrangian rig, drive at " << accel << " mm/s^2, initial swing " << swing << " mm: first mode left "
                                       << r.mode_residual[0] << " mm, pulse " << pulse << " mm, wn error "
                                       << 100 * rel_err(r.lock.estimate.wn, wn) << " %");
      CHECK(r.mode_residual[0] <= 1e-2 * pulse);
    }
  }
}

TEST_CASE("an already swinging payload: the move cancels the swing it had and the one it excites",
          "[shaper][rig][swing]") {
  const double phases[] = {0.0, 1.3, 2.6, 3.9, 5.2};
  for (const auto policy : {InitialState::estimate, InitialState::detect}) {
    for (const double phase : phases) {
      for (const double accel : {0.0, 2000.0, 800.0}) {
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
        if (accel > 0) {
          // the designed motion keeps the limit, v_max, its sign and the distance
          CHECK(r.drive.worst_acceleration <= accel * (1 + 1e-6));
          CHECK(r.drive.max_speed <= 240.0);
          CHECK(r.drive.min_velocity >= 0.0);
          CHECK(r.drive.distance == Approx(600).margin(1e-6));
        }
      }
    }
  }
}

TEST_CASE("command_latency: no switch earlier than the lock plus the latency", "[shaper][rig][swing]") {
  // A swinging payload's acceleration switches come as early as the lock allows (the
  // first one 0.25 ms after it at phase 0 here): with a latency they move, the swing
  // is still cancelled on the Lagrangian rig, and the move still ends on target.
  const double wn = 4.273, g = 9810;
  const RigParameters<double> p =
      with_first_mode_damping(RigParameters<double>::single_pendulum(g / (wn * wn)), 0.01, DampingMechanism::absolute);
  for (const double latency : {0.0, 0.05, 0.12}) {
    for (const double phase : {0.0, 1.6, 3.1, 4.7}) {
      CAPTURE(latency, phase);
      ShaperConfig<double> c = rig_config();
      c.pre_roll = 0.5;
      c.initial_state = InitialState::estimate;
      c.command_latency = latency;
      RigPlant<double> plant(p);
      plant.swing(6, phase);
      ManeuverOptions<double> o;
      o.encoder = true;
      const ManeuverResult<double> r = simulate_maneuver(plant, c, o);
      REQUIRE(r.phase == ShaperPhase::finished);
      CHECK(r.lock.swing_cancelled);
      REQUIRE(!r.switch_times.empty());
      CHECK(r.switch_times.front() >= r.lock.time + latency);
      CHECK(r.final_trolley_position == Approx(600).margin(1e-6));
      CHECK(r.wrong_sign_commands == 0);
      CHECK(r.max_abs_command <= 240.0);
      CHECK(r.mode_residual[0] <= 1e-2 * rig_pulse_first_mode(plant, c));
    }
  }
  // The paper's path: a lock at 0.7 s plus 0.05 s passes T̂ = 0.735 s, so the delays
  // are postponed by a period (the late-lock rule), where without it they are not;
  // the swing is cancelled either way.
  for (const double latency : {0.0, 0.05}) {
    ShaperConfig<double> c = ShaperConfig<double>::paper();
    c.window_end = 0.7;
    c.distance = 1500;  // long enough for the postponed filter (2 T̂ more)
    c.command_latency = latency;
    const ManeuverResult<double> r = simulate_maneuver(LinearModePlant<double>(4.273, 0.01), c);
    REQUIRE(r.phase == ShaperPhase::finished);
    CHECK(r.lock.extra_periods == (latency > 0 ? 1 : 0));
    CHECK(r.switch_times.front() >= r.lock.time + latency);
    CHECK(r.residual_amplitude <= 1e-6);  // mm, noise-free on eq. 15
  }
  ShaperConfig<double> bad = ShaperConfig<double>::paper();
  bad.command_latency = -0.01;
  CHECK_THROWS_WITH(RealTimeShaper<double>(bad), Catch::Contains("command_latency") && Catch::Contains("-0.01"));
}

TEST_CASE("a filter designed for a payload at rest leaves an initial swing swinging", "[shaper][rig][swing]") {
  // the reference the previous case improves on: the same swing, the paper's design
  ShaperConfig<double> c = rig_config();
  c.pre_roll = 0.5;
  c.initial_state = InitialState::estimate;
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
  c.initial_state = InitialState::detect;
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
  c.initial_state = InitialState::estimate;
  Rig rig;
  rig.r0 = 4;
  rig.v0 = 10;
  const RigRun r = run(c, rig);
  REQUIRE(completed(r));
  CHECK(r.final_trolley == Approx(-600).margin(1e-6));
  CHECK(r.min_velocity >= 0.0);  // never forward
  CHECK(r.drive.min_velocity >= 0.0);
  CHECK(r.drive.worst_acceleration <= 2000 * (1 + 1e-6));
  CHECK(r.drive.distance == Approx(-600).margin(1e-6));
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
  c.initial_state = InitialState::estimate;
  CHECK_THAT(message(c), Catch::Contains("pre_roll") && Catch::Contains("estimate"));
  c = rig_config();
  c.damping = static_cast<DampingMechanism>(7);
  CHECK_THAT(message(c), Catch::Contains("damping") && Catch::Contains("7"));
}

TEST_CASE("the real-rig update path does not allocate", "[shaper][rig][alloc]") {
  ShaperConfig<double> c = rig_config();
  c.drive_acceleration = 2000;
  c.pre_roll = 0.5;
  c.initial_state = InitialState::detect;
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
