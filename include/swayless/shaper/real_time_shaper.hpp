#pragma once
/// @file real_time_shaper.hpp
/// The real-time identify-then-shape state machine of the paper's Algorithm 1.
///
///  1. From t = 0 command the first step K·v_max (the TDF's first amplitude).
///  2. Feed every measured payload position (t, x) to the algebraic estimator
///     (eq. 21, or eq. 20 alone with a known ζ); inside the window
///     [window_start, window_end] keep the latest valid estimate.
///  3. At the first sample with t ≥ window_end ("lock"), take the estimate —
///     EstimatorKind::refined (default): the least-squares fit of all samples
///     since the step (estimate/refined_estimator.hpp), which reaches the Cramér–Rao bound
///     and reports its standard deviation; EstimatorKind::pointwise: the paper's
///     eq. 21 solve, the latest valid one in the window — design the TDF from it
///     (eqs. 6, 8) and schedule the rest of the staircase: switches at
///     T1, T2, t_f, t_f + T1, t_f + T2 (t_f = |x_f| / v_max).
///     A refined ζ̂ < 0 (possible with noise when ζ ≈ 0) is reported as ζ = 0
///     with the unconstrained ω̂n and its standard deviation widened for the
///     constraint (LockInfo::damping_clamped; clamped_damping_wn_std()). If the
///     refined fit fails, the pointwise estimate is used (LockInfo::used_fallback).
///  4. update() then returns the scheduled velocity; after the last switch, 0.
///
/// Real rigs (ShaperConfig's last block; all off by default, which is exactly
/// the paper's model above):
///  - drive_acceleration: every velocity change is a ramp; the first step at
///    the drive's limit (τ0 = K·v_max / a, so the identification sees a step as
///    sharp as the drive can make), the later ones over one duration
///    τ = v_max / a, and the rest of the move is designed for the first ramp's
///    own transfer (swing_cancellation.hpp);
///  - update(t, x, x_trolley): the measured trolley is the identification's input;
///  - damping: where the damping acts (driven_mode.hpp);
///  - pre_roll: the shaper watches (commanding 0) before it steps;
///  - initial_state estimate / detect: the payload may already swing; the
///    acceleration phase is then designed to cancel that swing as well
///    (swing_cancellation.hpp; LockInfo::swing_estimated, swing_cancelled).
/// With any of these the lock-time fit is the driven-mode one of identify.hpp
/// (ModeIdentifier: exact for any sampled trolley motion; the pointwise eq. 21
/// estimate, fed the trolley's motion, is its start value and fallback).
///
/// The paper's failure case, T̂ ≤ t_lock (the first switch is already in the past
/// when the estimate is locked), is detected and handled by LateLockPolicy
/// (lock_design.hpp; lock_info().extra_periods reports the postponement). A
/// fault (also: no valid estimate in the window, an infeasible design, a move
/// too short for the filter) commands velocity 0 from that sample on: the
/// trolley stops where it is rather than run a profile designed on a wrong or
/// missing estimate; fault() names the reason.
///
/// Safety contract (docs/reliability.md), checked on every command at one place
/// in update(): the command is finite, has the sign of the move (or is 0), and
/// |v| ≤ v_max exactly (also in float); once faulted it is exactly 0 until
/// reset(). A command that would break it faults the shaper (contract_violation)
/// and 0 is commanded instead. While identifying, the sample stream is watched:
/// no accepted sample for more than `sample_timeout` s (pass x = NaN for a lost
/// frame: its time still counts), more than `max_consecutive_rejected` samples in
/// a row without a usable time, or the first step travelling
/// `identification_travel_limit` of the move before the lock, each fault and stop.
/// A refined estimate whose std(ωn)/ωn exceeds `max_relative_std` is not used
/// (estimate_too_uncertain). After the lock the schedule depends on time alone:
/// lost measurements no longer matter, a lost clock (non-finite or backwards
/// times) still faults. The caller must keep calling update(); if it cannot (a
/// dead host), the drive's own watchdog has to stop the motor.
///
/// Commands are evaluated at sample times by update(t, x). A drive that can time
/// its own switches (a stepper controller with a timer) should execute the exact
/// schedule (switch_times(), velocities(), or schedule()) after the lock instead
/// of sampling update(): that removes the up-to-one-sample timing error.
///
/// Construction validates and throws; update() is noexcept and never allocates.

#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "swayless/common/statistics.hpp"
#include "swayless/common/validate.hpp"
#include "swayless/design/profile.hpp"
#include "swayless/estimate/algebraic_estimator.hpp"
#include "swayless/estimate/mode_identifier.hpp"
#include "swayless/estimate/refined_estimator.hpp"
#include "swayless/model/damping_mechanism.hpp"
#include "swayless/shaper/config.hpp"
#include "swayless/shaper/lock_design.hpp"
#include "swayless/shaper/lock_info.hpp"
#include "swayless/shaper/status.hpp"

namespace swayless {

template <typename Scalar>
struct ShaperOrError;

template <typename Scalar>
class RealTimeShaper {
 public:
  using Config = ShaperConfig<Scalar>;
  static constexpr std::size_t switch_count = 5;

  /// @throws std::invalid_argument naming the bad value (check_config(); create()
  ///         does not throw).
  explicit RealTimeShaper(const Config& config)
      : config_(validated(config)), refined_(refined_options(config_)), identifier_(config_.capacity) {
    reset();
  }

  /// Start a new move (the step is again at t = 0).
  void reset() noexcept {
    refined_.reset();
    identifier_.clear();
    trolley_measured_ = false;
    first_fit_time_ = last_fit_time_ = Scalar(0);
    candidate_ = ModeEstimate<Scalar>{};
    lock_ = LockInfo<Scalar>{};
    phase_ = ShaperPhase::identifying;
    rejected_ = 0;
    rejected_in_a_row_ = 0;
    last_time_ = Scalar(0);
    last_sample_time_ = Scalar(0);
    switch_times_.fill(Scalar(0));
    velocities_.fill(Scalar(0));
    last_velocity_ = velocity_at(Scalar(0));
  }

  /// Feed the payload position x measured at time t (from the step, x from rest)
  /// and get the velocity to command now. A sample with a non-finite x (pass NaN
  /// for a lost frame) or one the estimator rejects is counted in
  /// rejected_samples(); its time still drives the schedule and the timeouts. A
  /// time that is not finite, negative, or before the previous one is unusable:
  /// the previous command is repeated, and too many in a row fault the shaper.
  /// Every command returned satisfies the safety contract (file comment).
  ShaperCommand<Scalar> update(Scalar t, Scalar x) noexcept { return update_sample(t, x, Scalar(0), false); }

  /// The same with the trolley position measured at t (encoder, step count; the
  /// length unit of x, from its position at the start): the identification then
  /// uses it as the input of the driven mode (driven_mode.hpp) instead of the
  /// commanded motion through the declared drive. x stays the payload's absolute
  /// position (its displacement relative to the trolley is x − x_trolley). A
  /// non-finite x_trolley makes the sample a lost one.
  ShaperCommand<Scalar> update(Scalar t, Scalar x, Scalar x_trolley) noexcept {
    return update_sample(t, x, x_trolley, true);
  }

 private:
  ShaperCommand<Scalar> update_sample(Scalar t, Scalar x, Scalar x_trolley, bool trolley_given) noexcept {
    using std::isfinite;
    if (!isfinite(t) || t < Scalar(0) || t < last_time_) {
      ++rejected_;
      if (++rejected_in_a_row_ > config_.max_consecutive_rejected &&
          (phase_ == ShaperPhase::identifying || phase_ == ShaperPhase::shaping))
        fail(ShaperFault::sample_stream_lost);
      return checked(last_velocity_);
    }
    rejected_in_a_row_ = 0;
    last_time_ = t;
    switch (phase_) {
      case ShaperPhase::identifying: identify_sample(t, x, x_trolley, trolley_given); break;
      case ShaperPhase::shaping:
        if (t >= switch_times_[switch_count - 1] + ramp_time_) phase_ = ShaperPhase::finished;
        break;
      case ShaperPhase::finished:
      case ShaperPhase::faulted: break;
    }
    return checked(velocity_at(t));
  }

 public:
  /// The command for time t under the current state (no side effects): 0 during
  /// the pre-roll, then K·v_max while identifying, the scheduled staircase after
  /// the lock, 0 when faulted; with a declared drive_acceleration the first step
  /// is a ramp of first_ramp_time() and every later velocity change one of
  /// ramp_time() (piecewise linear, bending only at pre_roll, pre_roll +
  /// first_ramp_time() and every switch s and s + ramp_time()).
  Scalar velocity_at(Scalar t) const noexcept {
    switch (phase_) {
      case ShaperPhase::identifying:
        return first_step_velocity() * ramp_fraction(t - config_.pre_roll, first_ramp_time_);
      case ShaperPhase::faulted: return Scalar(0);
      case ShaperPhase::shaping:
      case ShaperPhase::finished: return scheduled_velocity(t);
    }
    return Scalar(0);
  }

  /// The trolley position the commands of velocity_at() give from the start
  /// (while identifying: the first step, ramped if declared); the identification's
  /// input when the trolley is not measured.
  Scalar commanded_trolley_position(Scalar t) const noexcept {
    const Scalar s = t - config_.pre_roll;
    if (!(s > Scalar(0))) return Scalar(0);
    const Scalar tau = first_ramp_time_;
    if (!(tau > Scalar(0))) return first_step_velocity() * s;
    return first_step_velocity() * (s < tau ? s * s / (Scalar(2) * tau) : s - tau / Scalar(2));
  }

  /// τ = v_max / drive_acceleration of every velocity change after the first
  /// step, i.e. of every scheduled switch (0 without a declared drive_acceleration).
  Scalar ramp_time() const noexcept { return ramp_time_; }
  /// τ0 = K·v_max / drive_acceleration of the first step (0 without a declared
  /// drive_acceleration): it ramps at the drive's limit.
  Scalar first_ramp_time() const noexcept { return first_ramp_time_; }
  /// Time from the shaper's start at which the move ends (last switch + ramp_time()); valid after a lock.
  Scalar end_time() const noexcept { return switch_times_[switch_count - 1] + ramp_time_; }

  ShaperPhase phase() const noexcept { return phase_; }
  ShaperFault fault() const noexcept { return lock_.fault; }
  const LockInfo<Scalar>& lock_info() const noexcept { return lock_; }
  /// Latest valid estimate inside the window so far (the one a lock would use).
  const ModeEstimate<Scalar>& candidate() const noexcept { return candidate_; }
  /// The pointwise (algebraic, eq. 21) estimator; its per-sample estimate is
  /// pointwise_estimator().estimate().
  const AlgebraicEstimator<Scalar>& pointwise_estimator() const noexcept { return refined_.algebraic(); }
  /// The refined estimator (sample buffer and lock-time fit), which feeds the pointwise one.
  const RefinedEstimator<Scalar>& refined_estimator() const noexcept { return refined_; }
  [[deprecated("use pointwise_estimator() (or refined_estimator())")]] const AlgebraicEstimator<Scalar>& estimator()
      const noexcept {
    return pointwise_estimator();
  }
  const Config& config() const noexcept { return config_; }
  std::size_t rejected_samples() const noexcept { return rejected_; }
  /// Time from the start at which identification gives up (identification_overrun):
  /// pre_roll + identification_travel_limit · |distance| / (K · v_max).
  Scalar identification_deadline() const noexcept { return deadline_; }
  /// Scheduled switches (valid after a successful lock), the paper's convention.
  const std::array<Scalar, switch_count>& switch_times() const noexcept { return switch_times_; }
  const std::array<Scalar, switch_count>& velocities() const noexcept { return velocities_; }
  /// The scheduled staircase as a Profile from the start (allocates; not for the
  /// real-time loop): with a pre-roll its first segment is the pre-roll at 0;
  /// with a declared drive_acceleration the drive executes it with the first
  /// step ramped over first_ramp_time() and every later change over ramp_time()
  /// (RampedProfile(schedule(), ramp_time(), first_ramp_time()); the move then
  /// ends at end_time()).
  /// @throws std::logic_error if the shaper has not locked successfully.
  Profile<Scalar> schedule() const {
    if (!lock_.locked || lock_.fault != ShaperFault::ok)
      SWAYLESS_THROW(std::logic_error, "RealTimeShaper::schedule: no schedule (phase " +
                                           std::string(to_string(phase_)) + ", fault: " + describe(lock_.fault) + ")");
    std::vector<Scalar> times, levels;
    if (config_.pre_roll > Scalar(0)) {
      times.push_back(config_.pre_roll);
      levels.push_back(Scalar(0));
    }
    times.insert(times.end(), switch_times_.begin(), switch_times_.end());
    levels.insert(levels.end(), velocities_.begin(), velocities_.end());
    return Profile<Scalar>(std::move(times), std::move(levels));
  }
  Scalar first_step_velocity() const noexcept { return config_.K * signed_v_max(); }

 private:
  Scalar signed_v_max() const noexcept { return config_.distance > Scalar(0) ? config_.v_max : -config_.v_max; }

  static Config validated(const Config& c) {
    const validate::Status s = check_config(c);
    validate::require(s, "RealTimeShaper", "config");
    return c;
  }

 public:
  /// check(config) (config.hpp): the constructor's checks, reported instead of
  /// thrown. A config that passes constructs without error (also the estimators
  /// the shaper holds), so a build without exceptions that checks first never
  /// reaches fatal_error().
  static validate::Status check_config(const Config& c) { return check(c); }

  /// Construction that cannot throw: the shaper, or (status not ok) no shaper
  /// and the message the constructor would throw (check_config()).
  static ShaperOrError<Scalar> create(const Config& config);

 private:
  void fail(ShaperFault f) noexcept {
    lock_.fault = f;
    phase_ = ShaperPhase::faulted;
  }

  /// τ = v_max / a_max of the later changes. The drive's acceleration on them is
  /// (v(t) − v(t − τ))/τ with v their staircase (the schedule less the first
  /// step, which is a0 = K·v_max from pre_roll on), and the schedule stays within
  /// [0, v_max]: so it never exceeds a_max, whatever the identified filter (a τ
  /// from the largest single step alone would let two changes closer than τ add
  /// up); the first ramp (slope exactly a_max) ends before the first switch, and
  /// while the later ramps overlap the span [pre_roll, pre_roll + τ] their sum
  /// less a0/τ is (v(t) − a0)/τ ∈ [−a0/τ, (v_max − a0)/τ].
  static Scalar ramp_time_for(const Config& c) noexcept {
    if (!c.drive_acceleration) return Scalar(0);
    return c.v_max / *c.drive_acceleration;
  }

  /// τ0 = K·v_max / a_max of the first step: the drive's limit, exactly; the
  /// common τ for a slow drive (τ > sharp_first_ramp_up_to).
  static Scalar first_ramp_time_for(const Config& c) noexcept {
    if (!c.drive_acceleration) return Scalar(0);
    const Scalar common = ramp_time_for(c);
    if (!(common <= c.sharp_first_ramp_up_to)) return common;
    return c.K * c.v_max / *c.drive_acceleration;
  }

  /// Share of a velocity change made s after it starts: 0 before, 1 after the
  /// ramp of duration tau (a step when tau is 0: 1 from s = 0 on).
  static Scalar ramp_fraction(Scalar s, Scalar tau) noexcept {
    if (s < Scalar(0)) return Scalar(0);
    if (!(tau > Scalar(0)) || s >= tau) return Scalar(1);
    return s / tau;
  }

  /// The scheduled staircase (switch_times_, velocities_ after the first step at
  /// pre_roll), the first step ramped over first_ramp_time_, each later change
  /// over ramp_time_.
  Scalar scheduled_velocity(Scalar t) const noexcept {
    if (t < config_.pre_roll) return Scalar(0);
    if (!(ramp_time_ > Scalar(0))) {
      for (std::size_t i = 0; i < switch_count; ++i)
        if (t < switch_times_[i]) return velocities_[i];
      return Scalar(0);
    }
    // the staircase convolved with the boxcar: a sum of ramped changes
    Scalar v = first_step_velocity() * ramp_fraction(t - config_.pre_roll, first_ramp_time_);
    for (std::size_t i = 0; i < switch_count; ++i) {
      const Scalar next = i + 1 < switch_count ? velocities_[i + 1] : Scalar(0);
      v += (next - velocities_[i]) * ramp_fraction(t - switch_times_[i], ramp_time_);
    }
    // the exact value lies between 0 and ±v_max; clamp the rounding of the sum
    const Scalar top = signed_v_max();
    if (top > Scalar(0)) return v < Scalar(0) ? Scalar(0) : (v > top ? top : v);
    return v > Scalar(0) ? Scalar(0) : (v < top ? top : v);
  }

  /// Input-only samples (no measurement) where the trolley's motion has a break
  /// between two frames, so that the fit's piecewise-linear trolley is exact
  /// there: the start of the move (t = 0 without a pre-roll: the trolley rests
  /// at 0 before it), and, for the commanded input, the start and end of the
  /// first step's ramp (pre_roll, pre_roll + first_ramp_time()).
  void push_input_knots(Scalar t, bool trolley_given) noexcept {
    const Scalar nan = std::numeric_limits<Scalar>::quiet_NaN();
    if (identifier_.size() == 0 && t > Scalar(0) && !(config_.pre_roll > Scalar(0))) {
      if (identifier_.push(Scalar(0), nan, Scalar(0))) {
        first_fit_time_ = Scalar(0);
        last_fit_time_ = Scalar(0);
      }
    }
    if (trolley_given || identifier_.size() == 0) return;
    for (const Scalar b : {config_.pre_roll, config_.pre_roll + first_ramp_time_})
      if (b > last_fit_time_ && b < t && identifier_.push(b, nan, commanded_trolley_position(b))) last_fit_time_ = b;
  }

  /// True if the lock-time fit must be the driven-mode one (identify.hpp).
  bool uses_driven_model() const noexcept {
    return trolley_measured_ || config_.drive_acceleration || config_.damping != DampingMechanism::absolute ||
           config_.pre_roll > Scalar(0) || config_.initial_state != InitialState::rest || !config_.scale_known;
  }

  /// The one place every command passes: enforces the safety contract.
  ShaperCommand<Scalar> checked(Scalar v) noexcept {
    if (phase_ == ShaperPhase::faulted) {
      v = Scalar(0);
    } else if (!within_contract(config_, v)) {
      fail(ShaperFault::contract_violation);
      v = Scalar(0);
    }
    last_velocity_ = v;
    return {v, phase_};
  }

  /// One sample while identifying: the watchdogs, the estimators, the lock.
  void identify_sample(Scalar t, Scalar x, Scalar x_trolley, bool trolley_given) noexcept {
    using std::isfinite;
    const Scalar tol = Scalar(64) * std::numeric_limits<Scalar>::epsilon() *
                       (config_.window_end > Scalar(1) ? config_.window_end : Scalar(1));
    if (t - last_sample_time_ > config_.sample_timeout) return fail(ShaperFault::sample_timeout);
    if (t >= deadline_) return fail(ShaperFault::identification_overrun);
    if (trolley_given) trolley_measured_ = true;
    const Scalar trolley = trolley_given ? x_trolley : commanded_trolley_position(t);
    const Scalar s = t - config_.pre_roll;  // from the step
    bool accepted = isfinite(x) && isfinite(trolley);
    if (accepted) {
      if (!uses_driven_model()) {
        // the paper's model: the ideal step from t = 0 (numbers unchanged)
        accepted = refined_.update(t, x) != EstimateStatus::rejected_sample;
        if (refined_.dropped_samples() > 0) return fail(ShaperFault::fit_buffer_full);
      } else {
        push_input_knots(t, trolley_given);
        if (identifier_.size() == 0) first_fit_time_ = t;
        accepted = identifier_.push(t, x - trolley, trolley);
        if (!accepted && identifier_.size() == identifier_.capacity()) return fail(ShaperFault::fit_buffer_full);
        if (accepted) last_fit_time_ = t;
        // the pointwise estimate (the fit's start and the fallback) from the step on
        if (accepted && s > Scalar(0)) refined_.update(s, x, trolley);
      }
    }
    if (!accepted) {
      ++rejected_;
      return;
    }
    last_sample_time_ = t;
    const auto& e = refined_.pointwise();
    if (e.ok() && s >= config_.window_start - tol && s <= config_.window_end + tol) candidate_ = e;
    if (s >= config_.window_end - tol) return lock(t);
  }

  /// The lock-time fit on the driven-mode model (estimate/mode_identifier.hpp)
  /// of every sample since the start. False if it faulted the shaper.
  bool lock_driven_fit() noexcept {
    std::optional<Scalar> hint;
    if (candidate_.ok()) hint = candidate_.wn;
    const IdentifyResult<Scalar> r = identifier_.fit(identify_options(config_), hint);
    lock_.driven_model = true;
    lock_.identified = r;
    lock_.refined = refined_estimate_of(r, lock_.time, config_.known_damping.has_value());
    lock_.damping_clamped = r.ok() && r.damping_clamped;
    if (r.ok() && !(r.wn_std <= config_.max_relative_std * r.wn)) {
      lock_.refined.status = EstimateStatus::too_uncertain;
      fail(ShaperFault::estimate_too_uncertain);
      return false;
    }
    if (!r.ok()) {
      lock_.used_fallback = true;
      return true;
    }
    use_refined(r.wn, r.zeta, lock_.time);
    if (r.initial_state_estimated) {
      using std::sqrt;
      const Scalar alpha = r.zeta * r.wn, wd = r.wn * sqrt(Scalar(1) - r.zeta * r.zeta);
      const Scalar q = (r.initial_velocity + alpha * r.initial_position) / wd;
      lock_.swing_estimated = true;
      lock_.initial_swing = sqrt(r.initial_position * r.initial_position + q * q);
    }
    return true;
  }

  /// The lock-time fit of the paper's ideal step (estimate/refined_estimator.hpp).
  /// False if it faulted the shaper.
  bool lock_ideal_step_fit() noexcept {
    lock_.refined = refined_.refine();
    RefinedEstimate<Scalar>& r = lock_.refined;
    if (r.status == EstimateStatus::damping_out_of_range && r.zeta < Scalar(0)) {
      // ζ̂ < 0 (noise on a lightly damped mode): reported as ζ = 0. A ζ-held refit
      // would report the ζ-known std: its interval held the truth in 2 % of the
      // clamped runs (crane_driver --wn 3.1 --zeta 0.03 --rate 200 --noise 0.7).
      detail::clamp_negative_damping(r, config_.max_relative_std);
      lock_.damping_clamped = true;
    }
    // The data say ωn cannot be told: no fallback to the (noisier) pointwise one.
    if (r.status == EstimateStatus::too_uncertain) {
      fail(ShaperFault::estimate_too_uncertain);
      return false;
    }
    if (r.ok())
      use_refined(r.wn, r.zeta, r.time);
    else
      lock_.used_fallback = true;
    return true;
  }

  /// The refined estimate (wn, zeta) at `time` becomes the one the filter is designed from.
  void use_refined(Scalar wn, Scalar zeta, Scalar time) noexcept {
    lock_.estimate.wn = wn;
    lock_.estimate.zeta = zeta;
    lock_.estimate.time = time;
    lock_.estimate.status = EstimateStatus::ok;
    lock_.estimate.condition = refined_.pointwise().condition;
    lock_.used = EstimatorKind::refined;
  }

  void lock(Scalar t) noexcept {
    lock_.locked = true;
    lock_.time = t;
    lock_.estimate = candidate_;
    lock_.used = EstimatorKind::pointwise;
    if (config_.estimator == EstimatorKind::refined && uses_driven_model()) {
      if (!lock_driven_fit()) return;
    } else if (config_.estimator == EstimatorKind::refined) {
      if (!lock_ideal_step_fit()) return;
    }
    const ModeEstimate<Scalar>& est = lock_.estimate;
    if (!est.ok()) return fail(ShaperFault::no_valid_estimate);
    LockContext<Scalar> ctx;
    ctx.earliest = t + config_.command_latency;  // the earliest switch the drive can still execute
    ctx.move_time = move_time_;
    ctx.ramp_time = ramp_time_;
    ctx.first_ramp_time = first_ramp_time_;
    ctx.swing = lock_.swing_estimated;
    ctx.swing_time = first_fit_time_;
    ctx.initial_position = lock_.identified.initial_position;
    ctx.initial_velocity = lock_.identified.initial_velocity;
    const LockDesign<Scalar> d = design_rest_of_move(config_, est.wn, est.zeta, ctx);
    lock_.filter = d.filter;
    lock_.extra_periods = d.extra_periods;
    if (!d.ok()) return fail(d.fault);
    switch_times_ = d.switches.switch_times;
    velocities_ = d.switches.velocities;
    lock_.swing_cancelled = d.swing_cancelled;
    lock_.residual_swing = d.residual_swing;
    phase_ = ShaperPhase::shaping;
  }

  Config config_;
  RefinedEstimator<Scalar> refined_;
  ModeIdentifier<Scalar> identifier_;                      ///< samples since the start for the driven-mode fit
  bool trolley_measured_ = false;                          ///< update(t, x, x_trolley) was called
  Scalar first_fit_time_ = 0;                              ///< time of the first sample in identifier_
  Scalar last_fit_time_ = 0;                               ///< time of the latest sample in identifier_
  Scalar ramp_time_ = ramp_time_for(config_);              ///< τ of every switch
  Scalar first_ramp_time_ = first_ramp_time_for(config_);  ///< τ0 of the first step
  ModeEstimate<Scalar> candidate_;
  LockInfo<Scalar> lock_;
  ShaperPhase phase_ = ShaperPhase::identifying;
  std::size_t rejected_ = 0;
  std::size_t rejected_in_a_row_ = 0;
  Scalar last_time_ = 0;         ///< latest usable time seen
  Scalar last_sample_time_ = 0;  ///< latest accepted sample (0: the start)
  /// t_f = |distance| / v_max (paper section II-A), fixed by the config
  Scalar move_time_ = (config_.distance > Scalar(0) ? config_.distance : -config_.distance) / config_.v_max;
  /// identification_travel_limit · |distance| / (K · v_max), fixed by the config
  Scalar deadline_ = config_.pre_roll + config_.identification_travel_limit *
                                            (config_.distance > Scalar(0) ? config_.distance : -config_.distance) /
                                            (config_.K * config_.v_max);
  std::array<Scalar, switch_count> switch_times_{};
  std::array<Scalar, switch_count> velocities_{};
  Scalar last_velocity_ = 0;
};

/// What RealTimeShaper::create() returns: a shaper, or why there is none.
template <typename Scalar>
struct ShaperOrError {
  std::optional<RealTimeShaper<Scalar>> shaper;  ///< set iff status is ok
  validate::Status status;                       ///< the constructor's message when the config is rejected
  bool ok() const noexcept { return shaper.has_value(); }
  explicit operator bool() const noexcept { return ok(); }
};

template <typename Scalar>
ShaperOrError<Scalar> RealTimeShaper<Scalar>::create(const Config& config) {
  ShaperOrError<Scalar> r;
  r.status = check_config(config);
  if (r.status.ok()) r.shaper.emplace(config);
  return r;
}

}  // namespace swayless
