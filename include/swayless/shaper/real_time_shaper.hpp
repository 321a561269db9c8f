#pragma once
/// @file real_time_shaper.hpp
/// The real-time identify-then-shape state machine of the paper's Algorithm 1.
///
///  0. Optionally listen(t, x): idle samples before the move (the camera runs
///     before a move is commanded) give the fit the swing the payload has, the
///     camera's zero and the noise level; the first update() is then the step.
///  1. Command the first step K·v_max (the TDF's first amplitude), from t = 0,
///     after a pre-roll, or at the first update() after listening.
///  2. Feed every measured payload position (t, x) to the algebraic estimator
///     (eq. 21, or eq. 20 alone with a known ζ) and store it for the fit.
///  3. Lock (LockInfo::reason): LockTiming::adaptive (default) at the first
///     trial fit precise enough for the move, or at the deadline of the first
///     step's travel (lock_timing.hpp); LockTiming::window at the first sample
///     with t ≥ window_end. The estimate: the least-squares fit of the samples
///     (EstimatorKind::refined; at the Cramér–Rao bound, with its standard
///     deviation) — the paper's ideal step (estimate/refined_estimator.hpp) on
///     the paper's model, the driven mode of a real rig (estimate/mode_identifier.hpp:
///     any sampled trolley motion, the damping mechanism, a swing at the start,
///     the offset, a second mode) on any other config — or the paper's eq. 21
///     solve (pointwise). A ζ̂ < 0 is reported as ζ = 0 with ω̂n unconstrained and
///     its std widened (damping_clamped); a failed fit falls back to the
///     pointwise estimate (used_fallback); ζ̂ ≥ 1 finishes the move without a
///     filter (non_oscillatory).
///  4. Design the rest of the move (lock_design.hpp): the TDF of eqs. 2, 6, 8 and
///     its staircase, for a late lock, a swing or a ramped first step the
///     acceleration phase designed after the lock (swing_cancellation.hpp).
///     update() then returns the scheduled velocity; after the last switch, 0.
/// ShaperConfig::paper() is the paper's algorithm exactly (its window, model
/// and filter); the defaults decide from the data what a user does not know.
///
/// A fault (no valid estimate, an infeasible design, a move too short for the
/// filter, a watchdog) commands velocity 0 from that sample on: the trolley
/// stops where it is rather than run a profile designed on a wrong or missing
/// estimate; fault() names the reason.
///
/// Safety contract (docs/reliability.md, checked on every command in checked()):
/// finite, of the move's sign or 0, |v| ≤ v_max exactly (also in float), exactly 0
/// once faulted (contract_violation otherwise). While identifying the watchdogs
/// fault and stop: sample_timeout (pass x = NaN for a lost frame: its time still
/// counts), max_consecutive_rejected unusable times, identification_travel_limit,
/// max_relative_std (estimate_too_uncertain). After the lock the schedule depends
/// on time alone; the caller must keep calling update() (or the drive execute the
/// exact schedule: switch_times(), velocities(), schedule()).
///
/// Construction validates and throws; listen() and update() are noexcept and
/// never allocate.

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
#include "swayless/shaper/commanded_motion.hpp"
#include "swayless/shaper/config.hpp"
#include "swayless/shaper/lock_design.hpp"
#include "swayless/shaper/lock_info.hpp"
#include "swayless/shaper/lock_timing.hpp"
#include "swayless/shaper/shaper_or_error.hpp"
#include "swayless/shaper/status.hpp"

namespace swayless {

template <typename Scalar>
class RealTimeShaper {
 public:
  using Config = ShaperConfig<Scalar>;
  static constexpr std::size_t switch_count = 5;

  /// @throws std::invalid_argument naming the bad value (check_config(); create()
  ///         does not throw).
  explicit RealTimeShaper(const Config& config)
      : config_(validated(config)),
        refined_(refined_options(config_)),
        identifier_(config_.capacity),
        timer_(config_.trial_spacing) {
    reset();
  }

  /// Start a new move: the shaper forgets every sample and waits again for
  /// listen() or the first update() (without listening, the step is again at t = 0).
  void reset() noexcept {
    refined_.reset();
    identifier_.clear();
    timer_.reset();
    trolley_measured_ = false;
    listened_ = false;
    stepped_ = false;
    start_time_ = Scalar(0);
    step_time_ = config_.pre_roll;
    deadline_ = step_time_ + travel_time_;
    first_fit_time_ = last_fit_time_ = Scalar(0);
    candidate_ = ModeEstimate<Scalar>{};
    hint_.reset();
    lock_ = LockInfo<Scalar>{};
    phase_ = ShaperPhase::identifying;
    rejected_ = 0;
    rejected_in_a_row_ = 0;
    last_time_ = Scalar(0);
    last_sample_time_ = Scalar(0);
    switch_times_.fill(Scalar(0));
    caller_switch_times_.fill(Scalar(0));
    velocities_.fill(Scalar(0));
    last_velocity_ = local_velocity(Scalar(0));
  }

  /// Feed x (the payload's absolute position, as update()) measured at t while the
  /// crane is idle, before the move: commands 0 (phase listening). The idle history
  /// is the fit's pre-roll (the swing, the camera's zero, the noise level: no
  /// pre_roll or initial_state to declare; the newest half of `capacity` kept). The
  /// first listen() sets the origin (times are the caller's clock); the first
  /// update() is the step. After the step listen() is update().
  ShaperCommand<Scalar> listen(Scalar t, Scalar x) noexcept { return listen_sample(t, x, Scalar(0), false); }
  /// The same with the trolley position measured at t (an encoder).
  ShaperCommand<Scalar> listen(Scalar t, Scalar x, Scalar x_trolley) noexcept {
    return listen_sample(t, x, x_trolley, true);
  }

  /// Feed the payload position x measured at time t (from the step, x from rest;
  /// after listen(): the caller's clock, the first update() being the step) and
  /// get the velocity to command now. A sample with a non-finite x (pass NaN
  /// for a lost frame) or one the estimator rejects is counted in
  /// rejected_samples(); its time still drives the schedule and the timeouts. A
  /// time that is not finite, before the start, or before the previous one is
  /// unusable: the previous command is repeated, and too many in a row fault the
  /// shaper. Every command returned satisfies the safety contract (file comment).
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
  /// A usable time (finite, not before the start or the previous sample), as
  /// the shaper's own time from its start; false counts a rejected sample.
  bool usable(Scalar t, Scalar& local) noexcept {
    using std::isfinite;
    local = t - start_time_;
    if (!isfinite(local) || local < Scalar(0) || local < last_time_) {
      ++rejected_;
      if (++rejected_in_a_row_ > config_.max_consecutive_rejected &&
          (phase_ == ShaperPhase::identifying || phase_ == ShaperPhase::shaping))
        fail(ShaperFault::sample_stream_lost);
      return false;
    }
    rejected_in_a_row_ = 0;
    last_time_ = local;
    return true;
  }

  ShaperCommand<Scalar> listen_sample(Scalar t, Scalar x, Scalar x_trolley, bool trolley_given) noexcept {
    using std::isfinite;
    if (!listened_) {
      if (phase_ != ShaperPhase::identifying || stepped_ || identifier_.size() > 0 || rejected_ > 0)
        return update_sample(t, x, x_trolley, trolley_given);  // the move has begun
      if (!isfinite(t)) {
        ++rejected_;
        return {Scalar(0), phase_};
      }
      listened_ = true;
      start_time_ = t;
      phase_ = ShaperPhase::listening;
      last_velocity_ = Scalar(0);  // an unusable update() while listening repeats 0, not the step
    }
    if (phase_ != ShaperPhase::listening) return update_sample(t, x, x_trolley, trolley_given);
    Scalar local;
    if (!usable(t, local)) return {Scalar(0), phase_};
    if (trolley_given) trolley_measured_ = true;
    const Scalar trolley = trolley_given ? x_trolley : Scalar(0);
    if (!(isfinite(x) && isfinite(trolley))) {
      ++rejected_;
      return {Scalar(0), phase_};
    }
    if (identifier_.size() >= identifier_.capacity() / 2) {  // the newest half of the buffer for idle history
      identifier_.drop_oldest(identifier_.capacity() / 4);
      first_fit_time_ = identifier_.size() > 0 ? identifier_.time(0) : local;
    }
    if (identifier_.size() == 0) first_fit_time_ = local;
    if (identifier_.push(local, x - trolley, trolley)) {
      last_fit_time_ = local;
      last_sample_time_ = local;
    } else {
      ++rejected_;
    }
    return {Scalar(0), phase_};
  }

  ShaperCommand<Scalar> update_sample(Scalar t, Scalar x, Scalar x_trolley, bool trolley_given) noexcept {
    Scalar local;
    if (!usable(t, local)) return checked(last_velocity_);
    if (phase_ == ShaperPhase::listening) {  // the step, now
      phase_ = ShaperPhase::identifying;
      start_step(local);
    } else if (!stepped_ && phase_ == ShaperPhase::identifying && local >= step_time_ - step_tolerance()) {
      // the first step is commanded at this sample: with a pre-roll, the schedule counts
      // from it (from pre_roll itself when the sample is there but for rounding)
      // (without a pre-roll or listen() the step is at t = 0, the paper's convention)
      start_step(config_.pre_roll > Scalar(0) && local > step_time_ + step_tolerance() ? local : step_time_);
    }
    switch (phase_) {
      case ShaperPhase::identifying: identify_sample(local, x, x_trolley, trolley_given); break;
      case ShaperPhase::shaping:
        if (local >= switch_times_[switch_count - 1] + ramp_time_) phase_ = ShaperPhase::finished;
        break;
      case ShaperPhase::finished:
      case ShaperPhase::faulted:
      case ShaperPhase::listening: break;
    }
    return checked(local_velocity(local));
  }

  Scalar step_tolerance() const noexcept {  // a sample this close to pre_roll is at it (the rounding of k/rate)
    return Scalar(64) * std::numeric_limits<Scalar>::epsilon() * (step_time_ > Scalar(1) ? step_time_ : Scalar(1));
  }

  /// The first step starts at `at` (the shaper's time).
  void start_step(Scalar at) noexcept {
    stepped_ = true;
    step_time_ = at;
    deadline_ = step_time_ + travel_time_;
    lock_.step_time = start_time_ + at;
    lock_.listened = listened_ ? at - (identifier_.size() > 0 ? identifier_.time(0) : at) : config_.pre_roll;
  }

 public:
  /// The command for time t under the current state (no side effects): 0 while
  /// listening and during the pre-roll, then K·v_max while identifying, the
  /// scheduled staircase after the lock, 0 when faulted; with a declared
  /// drive_acceleration the first step is a ramp of first_ramp_time() and every
  /// later velocity change one of ramp_time() (piecewise linear, bending only at
  /// the step, the step + first_ramp_time() and every switch s and s + ramp_time()).
  Scalar velocity_at(Scalar t) const noexcept { return local_velocity(t - start_time_); }

  /// The trolley position the commands of velocity_at() give from the start
  /// (while identifying: the first step, ramped if declared); the identification's
  /// input when the trolley is not measured.
  Scalar commanded_trolley_position(Scalar t) const noexcept { return local_trolley_position(t - start_time_); }

  /// τ = v_max / drive_acceleration of every velocity change after the first
  /// step, i.e. of every scheduled switch (0 without a declared drive_acceleration).
  Scalar ramp_time() const noexcept { return ramp_time_; }
  /// τ0 = K·v_max / drive_acceleration of the first step (0 without a declared
  /// drive_acceleration): it ramps at the drive's limit.
  Scalar first_ramp_time() const noexcept { return first_ramp_time_; }
  /// Time at which the move ends (last switch + ramp_time()); valid after a lock.
  Scalar end_time() const noexcept { return start_time_ + switch_times_[switch_count - 1] + ramp_time_; }
  /// The shaper's origin: the first listen()'s time (0 if it never listened; schedule() counts from it).
  Scalar start_time() const noexcept { return start_time_; }
  /// When the first step is (or, before it, will be) commanded, the caller's
  /// clock: the first update() after listening, the first sample at or after
  /// pre_roll, else the start.
  Scalar step_time() const noexcept { return start_time_ + step_time_; }
  bool stepped() const noexcept { return stepped_; }  ///< the first step has been commanded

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
  /// Time at which identification gives up (identification_overrun): the step +
  /// identification_travel_limit · |distance| / (K · v_max).
  Scalar identification_deadline() const noexcept { return start_time_ + deadline_; }
  /// Scheduled switches (valid after a successful lock), the paper's convention.
  const std::array<Scalar, switch_count>& switch_times() const noexcept { return caller_switch_times_; }
  const std::array<Scalar, switch_count>& velocities() const noexcept { return velocities_; }
  /// The scheduled staircase as a Profile from the shaper's start (start_time();
  /// allocates; not for the real-time loop): before the step its first segment
  /// is at 0; with a declared drive_acceleration the drive executes it with the
  /// first step ramped over first_ramp_time() and every later change over
  /// ramp_time() (RampedProfile(schedule(), ramp_time(), first_ramp_time()); the
  /// move then ends at end_time()).
  /// @throws std::logic_error if the shaper has not locked successfully.
  Profile<Scalar> schedule() const {
    if (!lock_.locked || lock_.fault != ShaperFault::ok)
      SWAYLESS_THROW(std::logic_error, "RealTimeShaper::schedule: no schedule (phase " +
                                           std::string(to_string(phase_)) + ", fault: " + describe(lock_.fault) + ")");
    std::vector<Scalar> times, levels;
    if (step_time_ > Scalar(0)) {
      times.push_back(step_time_);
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

  /// velocity_at() at the shaper's time t.
  Scalar local_velocity(Scalar t) const noexcept {
    switch (phase_) {
      case ShaperPhase::identifying: return first_step_velocity() * ramp_fraction(t - step_time_, first_ramp_time_);
      case ShaperPhase::faulted:
      case ShaperPhase::listening: return Scalar(0);
      case ShaperPhase::shaping:
      case ShaperPhase::finished: return scheduled_velocity(t);
    }
    return Scalar(0);
  }

  /// commanded_trolley_position() at the shaper's time t.
  Scalar local_trolley_position(Scalar t) const noexcept {
    if (phase_ == ShaperPhase::listening) return Scalar(0);
    return first_step_position(t - step_time_, first_step_velocity(), first_ramp_time_);
  }

  /// The scheduled staircase after the first step (commanded_motion.hpp).
  Scalar scheduled_velocity(Scalar t) const noexcept {
    return staircase_velocity(t, step_time_, first_step_velocity(), first_ramp_time_, ramp_time_, switch_times_,
                              velocities_, signed_v_max());
  }

  /// Input-only samples (no measurement) at the trolley's breaks between frames, for
  /// an exact piecewise-linear input: t = 0 without a pre-roll (at rest before it)
  /// and, commanded, the first ramp's start and end (step, step + first_ramp_time()).
  void push_input_knots(Scalar t, bool trolley_given) noexcept {
    const Scalar nan = std::numeric_limits<Scalar>::quiet_NaN();
    if (identifier_.size() == 0 && t > Scalar(0) && !(config_.pre_roll > Scalar(0))) {
      if (identifier_.push(Scalar(0), nan, Scalar(0))) {
        first_fit_time_ = Scalar(0);
        last_fit_time_ = Scalar(0);
      }
    }
    if (trolley_given || identifier_.size() == 0) return;
    for (const Scalar b : {step_time_, step_time_ + first_ramp_time_})
      if (b > last_fit_time_ && b < t && identifier_.push(b, nan, local_trolley_position(b))) last_fit_time_ = b;
  }

  /// True if the lock-time fit must be the driven-mode one (estimate/mode_identifier.hpp):
  /// every config but the paper's model (an ideal step from a payload at rest,
  /// damping absolute and declared, the paper's window).
  bool uses_driven_model() const noexcept {
    return trolley_measured_ || listened_ || config_.drive_acceleration ||
           config_.damping != DampingMechanism::absolute || config_.damping_fit != DampingFit::declared ||
           config_.pre_roll > Scalar(0) || config_.initial_state != InitialState::rest || !config_.scale_known ||
           config_.lock_timing != LockTiming::window;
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

  /// Stores a sample for the driven-mode fit; a full buffer is thinned first
  /// (ShaperConfig::capacity). False if it was not stored.
  bool store(Scalar t, Scalar x, Scalar trolley, bool trolley_given) noexcept {
    push_input_knots(t, trolley_given);
    if (identifier_.size() + 3 > identifier_.capacity()) identifier_.thin();
    if (identifier_.size() == 0) first_fit_time_ = t;
    if (!identifier_.push(t, x - trolley, trolley)) return false;
    last_fit_time_ = t;
    return true;
  }

  /// One sample while identifying: the watchdogs, the estimators, the lock.
  void identify_sample(Scalar t, Scalar x, Scalar x_trolley, bool trolley_given) noexcept {
    using std::isfinite;
    const Scalar tol = Scalar(64) * std::numeric_limits<Scalar>::epsilon() *
                       (config_.window_end > Scalar(1) ? config_.window_end : Scalar(1));
    if (t - last_sample_time_ > config_.sample_timeout) return fail(ShaperFault::sample_timeout);
    if (t >= deadline_) return fail(ShaperFault::identification_overrun);
    if (trolley_given) trolley_measured_ = true;
    const Scalar trolley = trolley_given ? x_trolley : local_trolley_position(t);
    const Scalar s = t - step_time_;  // from the step
    bool accepted = isfinite(x) && isfinite(trolley);
    if (accepted) {
      if (!uses_driven_model()) {
        // the paper's model: the ideal step from t = 0 (numbers unchanged)
        accepted = refined_.update(t, x) != EstimateStatus::rejected_sample;
        if (refined_.dropped_samples() > 0) return fail(ShaperFault::fit_buffer_full);
      } else {
        accepted = store(t, x, trolley, trolley_given);
        if (!accepted && identifier_.size() == identifier_.capacity()) return fail(ShaperFault::fit_buffer_full);
        // the pointwise estimate (the fit's start and the fallback) from the step on
        if (accepted && s > Scalar(0)) refined_.update(s, x, trolley);
      }
    }
    if (!accepted) {
      ++rejected_;
      return;
    }
    const Scalar interval = t - last_sample_time_;
    last_sample_time_ = t;
    const auto& e = refined_.pointwise();
    if (config_.lock_timing == LockTiming::window) {
      if (e.ok() && s >= config_.window_start - tol && s <= config_.window_end + tol) candidate_ = e;
      if (s >= config_.window_end - tol) return lock(t, LockReason::window_end);
      return;
    }
    if (e.ok() && s > Scalar(0)) candidate_ = e;
    if (s >= Scalar(AdaptiveLock<Scalar>::deadline_share) * travel_time_ ||
        s >= Scalar(AdaptiveLock<Scalar>::longest_identification))
      return lock(t, LockReason::deadline);
    if (timer_.sample(s - first_ramp_time_) && trial_fit(s)) return lock(t, LockReason::precision);
    // the next sample may come too late for the first switch: lock now if the estimate is close enough
    if (s + config_.command_latency + Scalar(2) * interval >= timer_.switch_deadline())
      return lock(t, LockReason::first_switch);
  }

  /// LockTiming::adaptive: a one-mode fit of the samples so far; true if it is
  /// enough to lock on (AdaptiveLock::judge, lock_timing.hpp).
  bool trial_fit(Scalar s) noexcept {
    IdentifyOptions<Scalar> o = fit_options();
    o.second_mode = SecondMode::off;  // the lock's own fit decides on a second mode
    if (o.initial_state == InitialState::detect)
      o.initial_state = idle_history() ? InitialState::estimate : InitialState::rest;
    if (!hint_ && candidate_.ok()) hint_ = candidate_.wn;
    const IdentifyResult<Scalar> r = identifier_.fit(o, hint_);
    ++lock_.trials;
    if (r.ok()) hint_ = r.wn;
    bool enough = false;
    lock_.predicted_residual = timer_.judge(r, s - first_ramp_time_, config_.K, config_.target_residual,
                                            first_step_velocity(), mean_interval(), enough);
    return enough;
  }

  /// The mean interval of the stored samples (after thinning, theirs).
  Scalar mean_interval() const noexcept {
    const std::size_t n = identifier_.size();
    return n > 1 ? (last_fit_time_ - first_fit_time_) / Scalar(n - 1) : Scalar(0);
  }

  /// The driven-mode fit's options (identify_options()); LatencyFit::automatic
  /// estimates the drive's latency only where the trolley is not measured.
  IdentifyOptions<Scalar> fit_options() const noexcept {
    IdentifyOptions<Scalar> o = identify_options(config_);
    if (o.latency_fit == LatencyFit::automatic && trolley_measured_) o.latency_fit = LatencyFit::declared;
    return o;
  }

  /// Idle samples before the step: listened, or a pre-roll.
  bool idle_history() const noexcept { return listened_ || config_.pre_roll > Scalar(0); }

  /// The lock-time fit on the driven-mode model (estimate/mode_identifier.hpp)
  /// of every sample since the start. False if it faulted the shaper.
  bool lock_driven_fit() noexcept {
    std::optional<Scalar> hint = hint_;
    if (!hint && candidate_.ok()) hint = candidate_.wn;
    IdentifyOptions<Scalar> o = fit_options();  // no idle samples: no swing to detect (trial_fit)
    if (o.initial_state == InitialState::detect && !idle_history()) o.initial_state = InitialState::rest;
    IdentifyResult<Scalar> r = identifier_.fit(o, hint);
    // at a precision (or first-switch) lock the last trial was good enough: a full fit that fails
    // (or leaves the oscillatory domain) does not overrule it
    const IdentifyResult<Scalar>* trial = timer_.latest();
    if ((lock_.reason == LockReason::precision || lock_.reason == LockReason::first_switch) && trial &&
        (!r.ok() || r.zeta >= Scalar(non_oscillatory_zeta) || !(r.wn_std <= config_.max_relative_std * r.wn)))
      r = *trial;
    lock_.driven_model = true;
    lock_.identified = r;
    lock_.refined = refined_estimate_of(r, lock_.time, config_.known_damping.has_value());
    lock_.damping_clamped = r.ok() && r.damping_clamped;
    // no oscillation the log can show (ζ̂ at the fit's bound 0.99, or beyond 1): nothing to cancel
    if (r.status == IdentifyStatus::damping_out_of_range || (r.ok() && r.zeta >= non_oscillatory_zeta)) {
      lock_.non_oscillatory = true;
      return true;
    }
    if (r.ok() && !(r.wn_std <= config_.max_relative_std * r.wn &&
                    AdaptiveLock<Scalar>::resolved(r, first_step_velocity(), mean_interval()))) {  // or noise
      lock_.refined.status = EstimateStatus::too_uncertain;
      fail(ShaperFault::estimate_too_uncertain);
      return false;
    }
    if (!r.ok()) {
      lock_.used_fallback = true;
      return true;
    }
    use_refined(r.wn, r.zeta, lock_.time);
    if (lock_timing_adaptive())
      lock_.predicted_residual = AdaptiveLock<Scalar>::predicted_residual(config_.K, r.wn, r.zeta, r.wn_std);
    if (r.initial_state_estimated) {
      using std::sqrt;
      const Scalar alpha = r.zeta * r.wn, wd = r.wn * sqrt(Scalar(1) - r.zeta * r.zeta);
      const Scalar q = (r.initial_velocity + alpha * r.initial_position) / wd;
      lock_.swing_estimated = true;
      lock_.initial_swing = sqrt(r.initial_position * r.initial_position + q * q);
    }
    return true;
  }

  /// A driven-mode fit whose ζ̂ reaches this has no oscillation to cancel (the
  /// fit's domain ends at 0.99).
  static constexpr double non_oscillatory_zeta = 0.98;

  bool lock_timing_adaptive() const noexcept { return config_.lock_timing == LockTiming::adaptive; }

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

  /// The lock at the sample at t (the shaper's time) for `reason`.
  void lock(Scalar t, LockReason reason) noexcept {
    lock_.locked = true;
    lock_.time = start_time_ + t;
    lock_.reason = reason;
    lock_.elapsed = t - step_time_;
    lock_.estimate = candidate_;
    lock_.used = EstimatorKind::pointwise;
    if (config_.estimator == EstimatorKind::refined && uses_driven_model()) {
      if (!lock_driven_fit()) return;
    } else if (config_.estimator == EstimatorKind::refined) {
      if (!lock_ideal_step_fit()) return;
    }
    LockContext<Scalar> ctx;
    ctx.step_time = step_time_;
    ctx.earliest = t + config_.command_latency;  // the earliest switch the drive can still execute
    ctx.move_time = move_time_;
    ctx.ramp_time = ramp_time_;
    ctx.first_ramp_time = first_ramp_time_;
    ctx.swing = lock_.swing_estimated;
    ctx.swing_time = first_fit_time_;
    ctx.initial_position = lock_.identified.initial_position;
    ctx.initial_velocity = lock_.identified.initial_velocity;
    if (lock_.driven_model && lock_.identified.ok() && config_.damping_fit != DampingFit::declared) {
      const Scalar f = lock_.identified.input_damping_fraction;  // the mechanism the fit decided (NaN: 0)
      ctx.input_damping_fraction = f > Scalar(1) ? Scalar(1) : (f > Scalar(0) ? f : Scalar(0));
    }
    const ModeEstimate<Scalar>& est = lock_.estimate;
    if (!lock_.non_oscillatory && !est.ok()) return fail(ShaperFault::no_valid_estimate);
    const LockDesign<Scalar> d = lock_.non_oscillatory ? design_pulse_remainder(config_, ctx)
                                                       : design_rest_of_move(config_, est.wn, est.zeta, ctx);
    lock_.filter = d.filter;
    lock_.extra_periods = d.extra_periods;
    if (!d.ok()) return fail(d.fault);
    switch_times_ = d.switches.switch_times;
    for (std::size_t i = 0; i < switch_count; ++i) caller_switch_times_[i] = start_time_ + switch_times_[i];
    velocities_ = d.switches.velocities;
    lock_.swing_cancelled = d.swing_cancelled;
    lock_.residual_swing = d.residual_swing;
    phase_ = ShaperPhase::shaping;
  }

  Config config_;
  RefinedEstimator<Scalar> refined_;
  ModeIdentifier<Scalar> identifier_;             ///< samples since the start for the driven-mode fit
  AdaptiveLock<Scalar> timer_;                    ///< LockTiming::adaptive: when to try a fit
  bool trolley_measured_ = false;                 ///< update(t, x, x_trolley) was called
  bool listened_ = false;                         ///< listen() came first: the caller's clock, idle history
  bool stepped_ = false;                          ///< the first step has been commanded
  Scalar start_time_ = 0;                         ///< the caller's time of the shaper's 0 (the first listen())
  Scalar step_time_ = 0;                          ///< when the first step was commanded (shaper's time)
  Scalar first_fit_time_ = 0;                     ///< time of the first sample in identifier_
  Scalar last_fit_time_ = 0;                      ///< time of the latest sample in identifier_
  Scalar ramp_time_ = common_ramp_time(config_);  ///< τ of every switch
  Scalar first_ramp_time_ = first_step_ramp_time(config_);  ///< τ0 of the first step
  ModeEstimate<Scalar> candidate_;
  std::optional<Scalar> hint_;  ///< the latest trial fit's ω̂n, the next fit's start
  LockInfo<Scalar> lock_;
  ShaperPhase phase_ = ShaperPhase::identifying;
  std::size_t rejected_ = 0;
  std::size_t rejected_in_a_row_ = 0;
  Scalar last_time_ = 0;         ///< latest usable time seen
  Scalar last_sample_time_ = 0;  ///< latest accepted sample (0: the start)
  /// t_f = |distance| / v_max (paper section II-A), fixed by the config
  Scalar move_time_ = (config_.distance > Scalar(0) ? config_.distance : -config_.distance) / config_.v_max;
  /// identification_travel_limit · |distance| / (K · v_max): the first step's time budget
  Scalar travel_time_ = config_.identification_travel_limit *
                        (config_.distance > Scalar(0) ? config_.distance : -config_.distance) /
                        (config_.K * config_.v_max);
  Scalar deadline_ = 0;                                     ///< step_time_ + travel_time_ (identification_overrun)
  std::array<Scalar, switch_count> switch_times_{};         ///< the shaper's time
  std::array<Scalar, switch_count> caller_switch_times_{};  ///< the caller's clock
  std::array<Scalar, switch_count> velocities_{};
  Scalar last_velocity_ = 0;
};

template <typename Scalar>
ShaperOrError<Scalar> RealTimeShaper<Scalar>::create(const Config& config) {
  ShaperOrError<Scalar> r;
  r.status = check_config(config);
  if (r.status.ok()) r.shaper.emplace(config);
  return r;
}

}  // namespace swayless
