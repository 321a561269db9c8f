#pragma once
/// @file maneuver.hpp
/// A whole rest-to-rest maneuver in closed loop on a simulated crane: a plant
/// (plant.hpp) sampled at a given rate with optional noise and timing jitter,
/// fed to the real-time shaper (shaper.hpp), whose commands drive the plant.
/// This is the simulated crane of the example driver, the tests and the bindings.
///
/// Timing model: samples arrive at t_k; the shaper's command for t_k is applied
/// from t_k on. After the lock the drive executes the scheduled switches at their
/// exact times (advance_along), as a stepper controller with its own timer does.
/// While identifying and after a fault the command is constant between samples
/// (with a pre-roll or listen, the first step comes at the sample the shaper
/// commands it: the first at or after ShaperConfig::pre_roll or ManeuverOptions::listen).
///
/// Real rigs (the last block of ManeuverOptions, and simulate_maneuver on a
/// RigPlant of rig.hpp; all off by default, which leaves every result of the
/// plants above unchanged):
///  - the camera: each frame is lost with probability `frame_drop` (update() gets
///    x = NaN; its time still counts), its time stamp is off by up to
///    ±`timestamp_jitter` s (the frame itself is taken on time), and it sees the
///    payload relative to the trolley; the loop passes x = relative + the trolley
///    position: the simulated encoder's (`encoder`: update(t, x, x_trolley)) or,
///    without it, the commanded one (while identifying commanded_trolley_position()
///    at the stamp, after the lock, when x no longer matters, the drive's; on the
///    plants above, whose trolley is the commanded one, exactly the plant's
///    absolute payload position when the stamp is exact);
///  - on a RigPlant the drive executes the shaper's velocity_at(t) exactly: a
///    piecewise-linear velocity (with a declared drive_acceleration every change
///    is a ramp: the first step of first_ramp_time() τ0, every switch of
///    ramp_time() τ) whose breaks (pre_roll, pre_roll + τ0, every switch and
///    switch + τ) the rig's integrator steps onto. A RigPlant whose
///    drive_acceleration was not declared to the shaper ramps every commanded
///    step at its limit (the trolley then lags the command; PiecewiseLinearVelocity
///    ::command). After a fault the drive stops at its limit. The rig may swing
///    at the start (RigPlant::swing before the call). The swing left in each mode
///    is reported (ManeuverResult::mode_residual) next to the largest one.
///    With `drive_latency` every knot of that motion comes that much later (a
///    drive that executes each command late; a fault's stop too);
///  - `quantisation`: the sensor's steps (the relative swing rounded to them).
/// The plants of plant.hpp hold a velocity between steps: a declared
/// drive_acceleration needs a RigPlant (std::invalid_argument otherwise).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "swayless/design/profile.hpp"
#include "swayless/shaper/real_time_shaper.hpp"
#include "swayless/sim/analysis.hpp"
#include "swayless/sim/plant.hpp"
#include "swayless/sim/rig.hpp"

namespace swayless {

template <typename Scalar>
struct ManeuverOptions {
  Scalar sample_rate = Scalar(300);  ///< measurement rate, Hz
  Scalar noise = Scalar(0);          ///< std of white Gaussian measurement noise (length unit)
  /// Each sample interval is (1 + interval_jitter·u)/sample_rate, u ~ U[−1, 1]: the
  /// frames themselves come unevenly (their stamps are right); in [0, 1).
  Scalar interval_jitter = Scalar(0);
  std::uint64_t seed = 1;                 ///< seeds noise and the interval jitter
  Scalar offset = Scalar(0);              ///< constant added to every measurement (mounting offset)
  Scalar outlier_fraction = Scalar(0);    ///< fraction of samples hit by a glitch
  Scalar outlier_magnitude = Scalar(20);  ///< a glitch adds ±outlier_magnitude (random sign)
  bool record = false;                    ///< keep per-sample traces
  Scalar observe = Scalar(0);             ///< residual observation time after the move, ≥ 0; 0: two periods
  /// Most samples one run may simulate (bounds time and, with record, memory):
  /// a request that needs more is refused before it starts, and a schedule that
  /// would run past it is refused at the lock.
  std::size_t max_simulated_samples = 1000000;

  // --- real rigs (off by default; see the file comment) ---
  /// Probability in [0, 1) that a camera frame is lost: update() gets x = NaN.
  Scalar frame_drop = Scalar(0);
  /// Each frame's time stamp (not the frame) is off by timestamp_jitter·u s,
  /// u ~ U[−1, 1] (the first frame's, the start, is exact); ≥ 0 and below half
  /// the shortest sample interval, so that the stamps still increase.
  Scalar timestamp_jitter = Scalar(0);
  /// Pass the simulated trolley position to update(t, x, x_trolley).
  bool encoder = false;
  /// Seconds of idle frames before the move: the loop calls listen() for every
  /// frame before t = listen and update() from the first frame at or after it,
  /// the step (≥ 0; 0: the first frame is the step, or the config's pre_roll).
  Scalar listen = Scalar(0);
  /// s, ≥ 0: the drive executes every command this late (a RigPlant only; the
  /// swing follows the delayed motion, the host knows the commanded one).
  Scalar drive_latency = Scalar(0);
  /// ≥ 0: the sensor's step (an angle encoder's: the relative swing rounded to
  /// multiples of it before the noise; 0: none).
  Scalar quantisation = Scalar(0);
};

template <typename Scalar>
struct ManeuverTrace {
  std::vector<Scalar> t, measured, payload, trolley, command, wn, zeta, condition;
  std::vector<int> status;  ///< EstimateStatus of each sample (as int)
};

template <typename Scalar>
struct ManeuverResult {
  LockInfo<Scalar> lock;
  ShaperPhase phase = ShaperPhase::identifying;
  std::vector<Scalar> switch_times, velocities;  ///< the executed schedule (empty on a fault)
  Scalar end_time = 0;                           ///< when the commanded motion ended (end_time(), or fault)
  Scalar final_trolley_position = 0;
  Scalar final_payload_position = 0;
  Scalar residual_amplitude = 0;  ///< max |x − x_i| after end_time
  ManeuverTrace<Scalar> trace;
  /// Swing amplitude (length unit) of the first and second mode when the trolley
  /// has come to rest: a RigPlant's modal_amplitudes() (NaN for a single
  /// pendulum's second mode); a plant of plant.hpp: its mode's free-vibration
  /// amplitude after a completed move (NaN after a fault), second mode NaN.
  std::array<Scalar, 2> mode_residual{std::numeric_limits<Scalar>::quiet_NaN(),
                                      std::numeric_limits<Scalar>::quiet_NaN()};
  std::size_t dropped_frames = 0;         ///< frames lost (ManeuverOptions::frame_drop)
  Scalar max_abs_command = 0;             ///< largest |velocity| update() returned
  std::size_t wrong_sign_commands = 0;    ///< commands against the direction of the move
  Scalar max_abs_drive_velocity = 0;      ///< largest |trolley velocity| the drive executed
  Scalar max_abs_drive_acceleration = 0;  ///< largest |trolley acceleration| of its ramps (0: velocity steps only)
};

/// The options' own rules, reported (simulate_maneuver() checks them first,
/// then those that involve the config and the plant): a positive sample rate,
/// noise ≥ 0, a finite offset and glitch magnitude, fractions of glitches in
/// [0, 1] and of lost frames and interval jitter in [0, 1), and stamp errors
/// below half the shortest sample interval.
template <typename Scalar>
validate::Status check(const ManeuverOptions<Scalar>& options, const char* who = "simulate_maneuver") {
  namespace check = validate::check;
  using std::isfinite;
  validate::Status s;
  if (!(s = check::positive(who, "sample_rate", options.sample_rate))) return s;
  if (!(s = check::nonnegative(who, "noise", options.noise))) return s;
  if (!(s = check::finite(who, "offset", options.offset))) return s;
  if (!(s = check::nonnegative(who, "listen (s)", options.listen))) return s;
  if (!(s = check::nonnegative(who, "drive_latency (s)", options.drive_latency))) return s;
  if (!(s = check::nonnegative(who, "quantisation", options.quantisation))) return s;
  if (!(s = check::in_closed_range(who, "outlier fraction", options.outlier_fraction, Scalar(0), Scalar(1)))) return s;
  if (!(s = check::finite(who, "outlier magnitude", options.outlier_magnitude))) return s;
  if (!isfinite(options.interval_jitter) || options.interval_jitter < Scalar(0) ||
      !(options.interval_jitter < Scalar(1)))
    return {validate::message(who, "interval_jitter", "be in [0, 1)", static_cast<double>(options.interval_jitter))};
  if (!(options.frame_drop >= Scalar(0) && options.frame_drop < Scalar(1)))
    return {validate::message(who, "frame_drop", "be in [0, 1)", static_cast<double>(options.frame_drop))};
  const double shortest_interval =
      (1.0 - static_cast<double>(options.interval_jitter)) / static_cast<double>(options.sample_rate);
  if (!isfinite(options.timestamp_jitter) || options.timestamp_jitter < Scalar(0) ||
      !(2.0 * static_cast<double>(options.timestamp_jitter) < shortest_interval))
    return {validate::message(who, "timestamp_jitter (s)",
                              "be >= 0 and below half the shortest sample interval (" +
                                  detail::show_number(shortest_interval) + " s), so that the time stamps increase",
                              static_cast<double>(options.timestamp_jitter))};
  return s;
}

namespace detail {

/// The loop's crane when it is a plant of plant.hpp: the velocity is held
/// between samples and switches (advance_along).
template <typename Plant, typename Scalar>
class HeldVelocityDrive {
 public:
  /// The camera may read the plant's absolute payload position: the plant's
  /// trolley is exactly the commanded one.
  static constexpr bool trolley_is_commanded = true;

  explicit HeldVelocityDrive(Plant plant) : plant_(std::move(plant)) {}

  /// @throws std::invalid_argument if the shaper declares a drive that ramps,
  /// or the options a drive latency.
  static void check(const ShaperConfig<Scalar>& config, const ManeuverOptions<Scalar>& options) {
    if (options.drive_latency > Scalar(0))
      throw std::invalid_argument("simulate_maneuver: this plant executes every command at once; the drive_latency " +
                                  detail::show_number(static_cast<double>(options.drive_latency)) +
                                  " s needs a RigPlant (sim/rig.hpp)");
    if (config.drive_acceleration)
      throw std::invalid_argument(
          "simulate_maneuver: this plant holds its velocity between steps; the declared drive_acceleration " +
          detail::show_number(static_cast<double>(*config.drive_acceleration)) +
          " (ramps) needs a RigPlant (sim/rig.hpp)");
  }

  Scalar wn() const { return static_cast<Scalar>(plant_.wn()); }
  Scalar time() const { return plant_.time(); }
  Scalar relative_position() const { return plant_.relative_position(); }
  Scalar payload_position() const { return plant_.payload_position(); }
  Scalar trolley_position() const { return plant_.trolley_position(); }

  void start(const RealTimeShaper<Scalar>&) {}
  void changed(const RealTimeShaper<Scalar>&, Scalar) {}

  /// To t_next under the shaper's commands.
  void advance(Scalar t_next, const RealTimeShaper<Scalar>& shaper, Scalar command) {
    using std::abs;
    auto velocity = [&](Scalar s) {
      const Scalar v = shaper.velocity_at(s);
      top_ = std::max(top_, abs(v));
      return v;
    };
    const ShaperPhase p = shaper.phase();
    if (p == ShaperPhase::shaping || p == ShaperPhase::finished) {
      advance_along(plant_, t_next, shaper.switch_times(), velocity);
    } else {  // the step comes at a sample (the shaper anchors it there): held from it on
      top_ = std::max(top_, abs(command));
      plant_.advance(t_next - plant_.time(), command);
    }
  }

  void finish(ManeuverResult<Scalar>& r, bool completed, const ManeuverOptions<Scalar>& options) {
    r.final_trolley_position = plant_.trolley_position();
    r.final_payload_position = plant_.payload_position();
    // the trolley is at rest after a completed move: r' = the payload's velocity
    if (completed)
      r.mode_residual[0] =
          free_vibration_amplitude(plant_.relative_position(), plant_.payload_velocity(),
                                   static_cast<Scalar>(plant_.wn()), static_cast<Scalar>(plant_.zeta()));
    r.max_abs_drive_velocity = top_;
    // Residual swing with the trolley at rest.
    r.residual_amplitude = observe_residual(plant_, options.observe, Scalar(5e-4));
  }

 private:
  Plant plant_;
  Scalar top_ = 0;
};

/// The loop's crane when it is a RigPlant: the rig of rig.hpp under a drive
/// that executes the shaper's velocity_at(t) exactly (file comment).
template <typename Scalar>
class RigDrive {
 public:
  static constexpr bool trolley_is_commanded = false;

  /// @throws std::invalid_argument unless the rig is at t = 0 with its trolley at rest at 0.
  /// latency: s the drive executes every command late (ManeuverOptions::drive_latency).
  RigDrive(const RigPlant<Scalar>& plant, Scalar latency)
      : rig_(plant.rig()), limit_(plant.drive_acceleration()), latency_(latency) {
    if (!(rig_.time() == Scalar(0) && rig_.trolley_position() == Scalar(0) && rig_.trolley_velocity() == Scalar(0)))
      throw std::invalid_argument(
          "simulate_maneuver: the rig must start at t = 0 with its trolley at rest at 0 (got t = " +
          detail::show_number(static_cast<double>(rig_.time())) + " s, trolley at " +
          detail::show_number(static_cast<double>(rig_.trolley_position())) + ", velocity " +
          detail::show_number(static_cast<double>(rig_.trolley_velocity())) + ")");
  }

  static void check(const ShaperConfig<Scalar>&, const ManeuverOptions<Scalar>&) {}

  Scalar wn() const { return rig_.linearisation().natural_frequency(0); }
  Scalar time() const { return rig_.time(); }
  Scalar relative_position() const { return rig_.relative_position(); }
  Scalar payload_position() const { return rig_.payload_position(); }
  Scalar trolley_position() const { return rig_.trolley_position(); }

  void start(const RealTimeShaper<Scalar>& shaper) { follow(shaper); }

  /// The shaper's phase changed at t: follow its new commands, or stop (a fault).
  void changed(const RealTimeShaper<Scalar>& shaper, Scalar t) {
    if (shaper.phase() == ShaperPhase::faulted)
      motion_.command(t + latency_, Scalar(0), limit_);
    else
      follow(shaper);
  }

  /// To t_next under the drive's motion.
  void advance(Scalar t_next, const RealTimeShaper<Scalar>&, Scalar) { rig_.advance_to(t_next, motion_); }

  /// @throws std::runtime_error if the rig's integrator failed.
  void finish(ManeuverResult<Scalar>& r, bool, const ManeuverOptions<Scalar>& options) {
    using std::abs;
    const Scalar stopped = motion_.times().back();  // after a fault: the drive's stop
    if (stopped > rig_.time()) rig_.advance_to(stopped, motion_);
    // the drive's last step to 0 (an impulse) acts as the rig moves on: its
    // first observation step, which the mode amplitudes are read after
    const Scalar dt = Scalar(5e-4);
    const std::size_t n = observe_steps(options.observe, dt, wn());
    const Scalar t0 = rig_.time();
    Scalar peak = abs(rig_.relative_position());
    rig_.advance_to(t0 + dt, motion_);
    peak = std::max(peak, abs(rig_.relative_position()));
    r.final_trolley_position = rig_.trolley_position();
    r.final_payload_position = rig_.payload_position();
    const std::array<Scalar, 2> a = rig_.modal_amplitudes();
    r.mode_residual[0] = a[0];
    if (rig_.linearisation().mode_count() > 1) r.mode_residual[1] = a[1];
    const auto& kt = motion_.times();
    const auto& kv = motion_.velocities();
    for (std::size_t k = 0; k < kt.size(); ++k) {
      r.max_abs_drive_velocity = std::max(r.max_abs_drive_velocity, abs(kv[k]));
      if (k > 0 && kt[k] > kt[k - 1])
        r.max_abs_drive_acceleration =
            std::max(r.max_abs_drive_acceleration, abs(kv[k] - kv[k - 1]) / (kt[k] - kt[k - 1]));
    }
    // Residual swing with the trolley at rest (the motion holds 0 from here on).
    for (std::size_t i = 2; i <= n; ++i) {
      rig_.advance_to(t0 + Scalar(i) * dt, motion_);
      peak = std::max(peak, abs(rig_.relative_position()));
    }
    r.residual_amplitude = peak;
    if (rig_.failed())
      throw std::runtime_error("simulate_maneuver: the rig's integrator failed (non-finite state) at t = " +
                               detail::show_number(static_cast<double>(rig_.time())) + " s");
  }

 private:
  /// The motion of the shaper's velocity_at() over all t ≥ 0 (its current state
  /// agrees with every earlier one up to now): knots on its breaks; steps ramped
  /// at the drive's limit when the shaper does not ramp them itself.
  void follow(const RealTimeShaper<Scalar>& shaper) {
    // before the step nothing moves (the step comes at the sample the shaper commands
    // it, executed from that sample's time on: not before the rig's present)
    if (!shaper.stepped()) {
      motion_ = PiecewiseLinearVelocity<Scalar>({Scalar(0)}, {Scalar(0)});
      step_at_.reset();
      return;
    }
    if (!step_at_) step_at_ = std::max(shaper.step_time(), rig_.time());
    const Scalar tau = shaper.ramp_time(), pre = *step_at_;
    std::vector<Scalar> breaks{pre};
    if (tau > Scalar(0)) breaks.push_back(pre + shaper.first_ramp_time());
    const ShaperPhase p = shaper.phase();
    if (p == ShaperPhase::shaping || p == ShaperPhase::finished)
      for (const Scalar s : shaper.switch_times()) {
        breaks.push_back(s);
        if (tau > Scalar(0)) breaks.push_back(s + tau);
      }
    std::sort(breaks.begin(), breaks.end());
    breaks.erase(std::unique(breaks.begin(), breaks.end()), breaks.end());
    if (tau > Scalar(0) || !(limit_ > Scalar(0))) {
      // exactly: piecewise linear between the breaks, a jump at a break of a staircase
      std::vector<Scalar> times{Scalar(0)}, velocities{Scalar(0)};
      auto knot = [&](Scalar t, Scalar v) {
        if (times.back() == t && velocities.back() == v) return;
        times.push_back(t);
        velocities.push_back(v);
      };
      for (const Scalar b : breaks) {
        const Scalar after = shaper.velocity_at(b);
        const Scalar before = b == pre ? Scalar(0)  // at rest until the step
                              : tau > Scalar(0)
                                  ? after
                                  : shaper.velocity_at(std::nextafter(b, -std::numeric_limits<Scalar>::infinity()));
        knot(b, before);
        if (after != before) knot(b, after);
      }
      motion_ = PiecewiseLinearVelocity<Scalar>(std::move(times), std::move(velocities));
    } else {
      PiecewiseLinearVelocity<Scalar> m;
      for (const Scalar b : breaks) m.command(b, shaper.velocity_at(b), limit_);
      motion_ = std::move(m);
    }
    if (latency_ > Scalar(0)) {  // every knot latency_ later (at rest until then)
      std::vector<Scalar> times{Scalar(0)}, velocities{Scalar(0)};
      for (std::size_t k = 0; k < motion_.times().size(); ++k) {
        times.push_back(motion_.times()[k] + latency_);
        velocities.push_back(motion_.velocities()[k]);
      }
      motion_ = PiecewiseLinearVelocity<Scalar>(std::move(times), std::move(velocities));
    }
  }

  PendulumRig<Scalar> rig_;
  Scalar limit_;                   ///< the drive's acceleration limit (0: ideal)
  Scalar latency_ = 0;             ///< s every command is executed late
  std::optional<Scalar> step_at_;  ///< when the drive executed the first step
  PiecewiseLinearVelocity<Scalar> motion_;
};

/// The closed loop of simulate_maneuver on a drive of the two above.
template <typename Drive, typename Scalar>
ManeuverResult<Scalar> run_maneuver(Drive& drive, const ShaperConfig<Scalar>& config,
                                    const ManeuverOptions<Scalar>& options) {
  using std::abs;
  using std::isfinite;
  constexpr const char* who = "simulate_maneuver";
  validate::require(check(options, who), who, "options");
  RealTimeShaper<Scalar> shaper(config);
  Drive::check(config, options);
  observe_steps(options.observe, Scalar(5e-4), drive.wn());  // fail before the run
  const double longest_interval =
      (1.0 + static_cast<double>(options.interval_jitter)) / static_cast<double>(options.sample_rate);
  if (!(longest_interval < static_cast<double>(shaper.config().sample_timeout)))
    throw std::invalid_argument("simulate_maneuver: the sample interval (1 + interval_jitter) / rate = " +
                                detail::show_number(longest_interval) +
                                " s is not shorter than the shaper's sample_timeout " +
                                detail::show_number(static_cast<double>(shaper.config().sample_timeout)) +
                                " s: every sample would time out (raise the rate)");
  // The move lasts at least t_f (plus the filter, unknown until the lock).
  const double t_f_d = static_cast<double>(validate::move_time(who, config.distance, config.v_max));
  const double samples_needed = (t_f_d + static_cast<double>(config.pre_roll) + static_cast<double>(options.listen)) *
                                static_cast<double>(options.sample_rate);
  if (!(samples_needed < static_cast<double>(options.max_simulated_samples)))
    throw std::invalid_argument("simulate_maneuver: the move (t_f = " + detail::show_number(t_f_d) + " s at " +
                                detail::show_number(static_cast<double>(options.sample_rate)) + " Hz) needs at least " +
                                detail::show_number(samples_needed) + " samples, more than max_simulated_samples = " +
                                std::to_string(options.max_simulated_samples));

  std::mt19937_64 rng(options.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  // the camera's frame losses and stamps: a stream of their own, so that the
  // noise of a run without them is unchanged
  std::mt19937_64 camera_rng(options.seed ^ 0x9e3779b97f4a7c15ULL);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  ManeuverResult<Scalar> r;
  const Scalar h = Scalar(1) / options.sample_rate;
  const Scalar direction = config.distance > Scalar(0) ? Scalar(1) : Scalar(-1);
  bool schedule_checked = false, completed = false;

  drive.start(shaper);
  ShaperPhase phase = shaper.phase();
  bool stepped = shaper.stepped();
  Scalar t = 0, command = 0;
  for (std::size_t k = 0;; ++k) {
    if (k >= options.max_simulated_samples)  // cannot happen: the checks above and at the lock bound the run
      throw std::logic_error("simulate_maneuver: ran past max_simulated_samples = " +
                             std::to_string(options.max_simulated_samples));
    if (k > 0) {
      const Scalar step =
          options.interval_jitter > Scalar(0) ? h * (Scalar(1) + options.interval_jitter * Scalar(uniform(rng))) : h;
      const Scalar t_next = options.interval_jitter > Scalar(0) ? t + step : Scalar(k) * h;
      drive.advance(t_next, shaper, command);
      t = t_next;
    }
    Scalar error = options.offset;
    if (options.noise > Scalar(0)) error += options.noise * Scalar(gauss(rng));
    if (options.outlier_fraction > Scalar(0) && Scalar(0.5 * (uniform(rng) + 1.0)) < options.outlier_fraction)
      error += uniform(rng) < 0.0 ? -options.outlier_magnitude : options.outlier_magnitude;
    Scalar stamp = t;
    if (options.timestamp_jitter > Scalar(0) && k > 0)
      stamp = t + options.timestamp_jitter * Scalar(2.0 * unit(camera_rng) - 1.0);
    const bool lost = options.frame_drop > Scalar(0) && Scalar(unit(camera_rng)) < options.frame_drop;
    const Scalar trolley = drive.trolley_position();
    Scalar relative = drive.relative_position();
    if (options.quantisation > Scalar(0)) relative = options.quantisation * std::round(relative / options.quantisation);
    Scalar measured;
    if (options.encoder)
      measured = relative + error + trolley;
    else if (Drive::trolley_is_commanded && stamp == t && !(options.quantisation > Scalar(0)))
      measured = drive.payload_position() + error;
    else  // the host adds the trolley position it commanded, at the stamp
      measured =
          relative + error + (phase == ShaperPhase::identifying ? shaper.commanded_trolley_position(stamp) : trolley);
    if (lost) {
      measured = std::numeric_limits<Scalar>::quiet_NaN();
      ++r.dropped_frames;
    }
    const bool idle = t < options.listen;  // the camera runs before the move is commanded
    const ShaperCommand<Scalar> c =
        idle ? (options.encoder ? shaper.listen(stamp, measured, trolley) : shaper.listen(stamp, measured))
             : (options.encoder ? shaper.update(stamp, measured, trolley) : shaper.update(stamp, measured));
    command = c.velocity;
    r.max_abs_command = std::max(r.max_abs_command, abs(command));
    if (direction * command < Scalar(0)) ++r.wrong_sign_commands;
    if (c.phase != phase || shaper.stepped() != stepped) {  // a new phase, or the step commanded
      phase = c.phase;
      stepped = shaper.stepped();
      drive.changed(shaper, t);
    }
    if (c.phase == ShaperPhase::shaping && !schedule_checked) {
      schedule_checked = true;
      const double end = static_cast<double>(shaper.end_time());
      if (!(end * static_cast<double>(options.sample_rate) < static_cast<double>(options.max_simulated_samples)))
        throw std::invalid_argument("simulate_maneuver: the scheduled move lasts " + detail::show_number(end) + " s, " +
                                    detail::show_number(end * static_cast<double>(options.sample_rate)) +
                                    " samples at this rate, more than max_simulated_samples = " +
                                    std::to_string(options.max_simulated_samples));
    }
    if (options.record) {
      auto& tr = r.trace;
      const auto& e = shaper.pointwise_estimator().estimate();
      tr.t.push_back(stamp);
      tr.measured.push_back(measured);
      tr.payload.push_back(drive.payload_position());
      tr.trolley.push_back(trolley);
      tr.command.push_back(command);
      tr.wn.push_back(e.wn);
      tr.zeta.push_back(e.zeta);
      tr.condition.push_back(e.condition);
      tr.status.push_back(static_cast<int>(e.status));
    }
    if (c.phase == ShaperPhase::faulted) {
      r.end_time = t;
      break;
    }
    if (c.phase == ShaperPhase::finished || (c.phase == ShaperPhase::shaping && t >= shaper.end_time())) {
      r.end_time = shaper.end_time();  // the drive executed the last switch at its time
      completed = true;
      break;
    }
  }
  // the drive ended the schedule at end_time() while the last stamp, jittered,
  // came just before it: the shaper's own clock reaches the end there
  if (completed && shaper.phase() == ShaperPhase::shaping)
    (void)shaper.update(shaper.end_time(), std::numeric_limits<Scalar>::quiet_NaN());
  r.lock = shaper.lock_info();
  r.phase = shaper.phase();
  if (shaper.fault() == ShaperFault::ok && shaper.lock_info().locked) {
    r.switch_times.assign(shaper.switch_times().begin(), shaper.switch_times().end());
    r.velocities.assign(shaper.velocities().begin(), shaper.velocities().end());
  }
  drive.finish(r, completed, options);
  return r;
}

}  // namespace detail

/// Runs the maneuver on a plant of plant.hpp. @throws std::invalid_argument on
/// bad options (and the shaper's own validation errors), or a declared
/// drive_acceleration (these plants cannot ramp).
template <typename Plant, typename Scalar>
ManeuverResult<Scalar> simulate_maneuver(Plant plant, const ShaperConfig<Scalar>& config,
                                         const ManeuverOptions<Scalar>& options = {}) {
  detail::HeldVelocityDrive<Plant, Scalar> drive(std::move(plant));
  return detail::run_maneuver(drive, config, options);
}

/// Runs the maneuver on a rig (rig.hpp), from its current state (it may swing),
/// its drive executing the shaper's commands exactly at the plant's
/// drive_acceleration limit (file comment).
/// @throws std::invalid_argument on bad options (and the shaper's own validation
///         errors); std::runtime_error if the rig's integrator fails.
template <typename Scalar>
ManeuverResult<Scalar> simulate_maneuver(RigPlant<Scalar> plant, const ShaperConfig<Scalar>& config,
                                         const ManeuverOptions<Scalar>& options = {}) {
  validate::require(check(options), "simulate_maneuver", "options");
  detail::RigDrive<Scalar> drive(plant, options.drive_latency);
  return detail::run_maneuver(drive, config, options);
}

}  // namespace swayless
