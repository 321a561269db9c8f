#pragma once
/// @file shaper.hpp
/// The real-time identify-then-shape state machine of the paper's Algorithm 1.
///
///  1. From t = 0 command the first step K·v_max (the TDF's first amplitude).
///  2. Feed every measured payload position (t, x) to the algebraic estimator
///     (eq. 21, or eq. 20 alone with a known ζ); inside the window
///     [window_start, window_end] keep the latest valid estimate.
///  3. At the first sample with t ≥ window_end ("lock"), take the estimate —
///     EstimatorKind::refined (default): the least-squares fit of all samples
///     since the step (refined_estimator.hpp), which reaches the Cramér–Rao bound
///     and reports its standard deviation; EstimatorKind::pointwise: the paper's
///     eq. 21 solve, the latest valid one in the window — design the TDF from it
///     (eqs. 6, 8) and schedule the rest of the staircase: switches at
///     T1, T2, t_f, t_f + T1, t_f + T2 (t_f = |x_f| / v_max).
///     A refined ζ̂ < 0 (possible with noise when ζ ≈ 0) is projected onto ζ = 0
///     by refitting with ζ held at 0 (LockInfo::damping_clamped). If the refined
///     fit fails, the pointwise estimate is used (LockInfo::used_fallback).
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
/// when the estimate is locked), is detected. With LateLockPolicy::postpone (the
/// default) both remaining delays are postponed by the fewest whole damped
/// periods m that put T1 = (1+2m)T̂ after the lock (tdf.hpp: the amplitudes are
/// recomputed for the longer delays, so the identified mode is still cancelled;
/// the move takes 2mT̂ longer) and lock_info().extra_periods reports m. With
/// LateLockPolicy::stop, or if m would exceed max_extra_periods, the shaper
/// faults. A fault (also: no valid estimate in the window, an infeasible design,
/// a move too short for the filter) commands velocity 0 from that sample on:
/// the trolley stops where it is rather than run a profile designed on a wrong
/// or missing estimate; fault() names the reason.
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
#include <sstream>
#include <stdexcept>
#include <string>

#include "swayless/algebraic_estimator.hpp"
#include "swayless/driven_mode.hpp"
#include "swayless/identify.hpp"
#include "swayless/profile.hpp"
#include "swayless/refined_estimator.hpp"
#include "swayless/swing_cancellation.hpp"
#include "swayless/tdf.hpp"

namespace swayless {

enum class LateLockPolicy {
  postpone,  ///< postpone the delays by whole damped periods (still cancels the mode)
  stop,      ///< fault and stop
};

/// Which estimate the shaper locks.
enum class EstimatorKind {
  refined,    ///< least-squares fit of all samples at lock time (default)
  pointwise,  ///< the paper's eq. 21 solve: the latest valid one in the window
};

inline const char* to_string(EstimatorKind k) noexcept { return k == EstimatorKind::refined ? "refined" : "pointwise"; }

/// What the shaper assumes about the swing when it starts.
enum class InitialStatePolicy {
  rest,      ///< the payload hangs still at the start (the paper's assumption)
  estimate,  ///< the payload may swing: its state is estimated (needs a pre-roll)
  detect,    ///< fit both; estimate the swing only if the pre-roll shows one (χ² test, 0.1 %)
};

inline const char* to_string(InitialStatePolicy p) noexcept {
  switch (p) {
    case InitialStatePolicy::rest: return "rest";
    case InitialStatePolicy::estimate: return "estimate";
    case InitialStatePolicy::detect: return "detect";
  }
  return "unknown";
}

enum class ShaperPhase {
  identifying,  ///< commanding K·v_max, estimating
  shaping,      ///< locked; following the scheduled staircase
  finished,     ///< after the last switch; commanding 0
  faulted,      ///< stopped, see fault()
};

enum class ShaperFault {
  none,
  no_valid_estimate,           ///< no valid estimate inside the window
  late_first_switch,           ///< T̂1 ≤ t_lock and postponing was not allowed or too long
  design_failed,               ///< the TDF could not be designed from the estimate (e.g. K > M/(1+M))
  move_too_short,              ///< t_f ≤ T̂2: the move ends before the filter does
  estimate_too_uncertain,      ///< the refined fit's std(ωn)/ωn exceeds max_relative_std
  sample_timeout,              ///< no accepted sample for more than sample_timeout while identifying
  sample_stream_lost,          ///< more than max_consecutive_rejected samples in a row without a usable time
  identification_overrun,      ///< the first step travelled identification_travel_limit of the move before the lock
  schedule_not_representable,  ///< the switch times are not strictly increasing in this Scalar (t_f ≫ T̂)
  contract_violation,          ///< a command broke the safety contract (a defect; 0 was commanded instead)
};

inline const char* to_string(ShaperPhase p) noexcept {
  switch (p) {
    case ShaperPhase::identifying: return "identifying";
    case ShaperPhase::shaping: return "shaping";
    case ShaperPhase::finished: return "finished";
    case ShaperPhase::faulted: return "faulted";
  }
  return "unknown";
}

/// The fault's identifier ("none", "sample_timeout", …), for logs and JSON.
inline const char* to_string(ShaperFault f) noexcept {
  switch (f) {
    case ShaperFault::none: return "none";
    case ShaperFault::no_valid_estimate: return "no_valid_estimate";
    case ShaperFault::late_first_switch: return "late_first_switch";
    case ShaperFault::design_failed: return "design_failed";
    case ShaperFault::move_too_short: return "move_too_short";
    case ShaperFault::estimate_too_uncertain: return "estimate_too_uncertain";
    case ShaperFault::sample_timeout: return "sample_timeout";
    case ShaperFault::sample_stream_lost: return "sample_stream_lost";
    case ShaperFault::identification_overrun: return "identification_overrun";
    case ShaperFault::schedule_not_representable: return "schedule_not_representable";
    case ShaperFault::contract_violation: return "contract_violation";
  }
  return "unknown";
}

/// One sentence saying what the fault means, for people.
inline const char* describe(ShaperFault f) noexcept {
  switch (f) {
    case ShaperFault::none: return "no fault";
    case ShaperFault::no_valid_estimate: return "no valid estimate inside the identification window";
    case ShaperFault::late_first_switch: return "the identified first switch time is already in the past at lock";
    case ShaperFault::design_failed: return "the time-delay filter cannot be designed from the estimate";
    case ShaperFault::move_too_short: return "the move is shorter than the identified filter (t_f <= T2)";
    case ShaperFault::estimate_too_uncertain:
      return "the identified natural frequency is too uncertain to shape on (std(wn)/wn above max_relative_std)";
    case ShaperFault::sample_timeout:
      return "no usable measurement for longer than the sample timeout while identifying";
    case ShaperFault::sample_stream_lost: return "too many samples in a row without a usable time stamp";
    case ShaperFault::identification_overrun:
      return "the first step travelled the allowed fraction of the move before the identification ended";
    case ShaperFault::schedule_not_representable:
      return "the switch times cannot be told apart in this floating-point type (the move is too long for its filter)";
    case ShaperFault::contract_violation: return "a command broke the safety contract (a defect: report it)";
  }
  return "unknown";
}

template <typename Scalar>
struct ShaperConfig {
  Scalar K = Scalar(0.25);        ///< first-step gain, (0, 1]
  Scalar v_max = Scalar(240);     ///< maximum trolley speed (> 0)
  Scalar distance = Scalar(600);  ///< signed move length (≠ 0)
  /// Identification window [start, end], s from the step. The lock happens at the
  /// first sample with t ≥ window_end. The refined fit uses every sample from the
  /// step to the lock; window_start only gates the pointwise (eq. 21) candidate,
  /// which is the estimate with EstimatorKind::pointwise and the fallback otherwise.
  /// The default ends at 0.6 s: with 1 mm camera noise (ωn = 4.273, ζ = 0.01,
  /// 200 seeds; examples/python/window_choice.py) a lock at 0.45 s leaves a p90
  /// residual swing of 5.6 mm, at 0.6 s 0.70 mm (more of the first swing in the
  /// fit), for 0.15 s more of the first step.
  Scalar window_start = Scalar(0.35);
  Scalar window_end = Scalar(0.6);
  std::optional<Scalar> known_damping;  ///< set to estimate ωn alone
  LateLockPolicy late_lock = LateLockPolicy::postpone;
  int max_extra_periods = 4;
  EstimatorKind estimator = EstimatorKind::refined;
  /// false: the measurements carry an unknown constant offset, estimated by the
  /// refined fit (and removed from the pointwise one by subtracting the first sample).
  bool offset_known = true;
  /// Samples stored for the refined fit (allocated at construction); enough for
  /// (pre_roll + window_end) · rate samples (fit_samples_for(pre_roll + window_end, rate)):
  /// with a pre-roll the fit keeps every sample from the shaper's start.
  std::size_t capacity = 4096;
  /// Outlier rejection threshold of the refined fit, robust standard deviations (≤ 0: off).
  Scalar outlier_threshold = Scalar(4.5);
  /// The refined estimate is used only if std(ωn) ≤ max_relative_std · ωn (else
  /// fault estimate_too_uncertain). > 0; +∞ disables the gate.
  Scalar max_relative_std = Scalar(0.25);
  /// While identifying: longest time, s, without an accepted sample before the
  /// shaper faults (sample_timeout). > 0; must exceed the sample interval.
  Scalar sample_timeout = Scalar(0.2);
  /// Samples in a row whose time is unusable (non-finite, negative, backwards)
  /// before the shaper faults (sample_stream_lost), in any phase before finished.
  std::size_t max_consecutive_rejected = 32;
  /// Fraction of |distance| in (0, 1] the first step may travel before the lock;
  /// reaching it while identifying faults (identification_overrun). The window
  /// must end before it: window_end · K · v_max < limit · |distance|.
  Scalar identification_travel_limit = Scalar(0.5);

  // --- real rigs (all unset / default: the paper's ideal model) ---
  /// The drive's acceleration limit a (length unit/s², > 0). Set: every velocity
  /// change is commanded as a ramp. The first step K·v_max ramps at the limit,
  /// over τ0 = K·v_max / a (first_ramp_time()): the identification happens
  /// during it, and a slower ramp carries less of the mode (the Cramér–Rao bound
  /// of ω̂ on the default move with σ 0.5 mm at 300 Hz, docs/real_rigs.md: 1.40 %
  /// for an ideal step, 1.69 % ramped over 0.075 s, 3.54 % over 0.3 s). Every
  /// later change ramps over one common τ = v_max / a (ramp_time()): their
  /// staircase stays within [0, v_max],
  /// so together they never need more than a, even where they come closer than
  /// τ, and they start after the first ramp has ended. The identified mode is
  /// cancelled with the first ramp's own transfer: the two remaining
  /// acceleration switches come from swing_cancellation.hpp (of the TDF's shape,
  /// turned for that transfer, or the earliest pair if that is less sensitive to
  /// an error of ω̂), the deceleration is the plain TDF ramped over τ, and the
  /// cruise lasts what the exact distance needs (each ramp of duration τ_k
  /// displaces as its step delayed by τ_k / 2). If no such pair of switches
  /// exists (a very slow drive, whose τ-ramps barely reach the mode), the move
  /// reduces the swing as much as it can: LockInfo::swing_cancelled is false and
  /// residual_swing says what is left (on the default move with ωn = 4.273 rad/s:
  /// below about 220 mm/s²). The late_lock policy does not apply: the switches
  /// are the earliest suitable ones after the lock. The identification uses the
  /// ramped input. A slow drive (τ > sharp_first_ramp_up_to) ramps every change,
  /// the first too, over τ: the staircase convolved with a boxcar, which keeps the
  /// filter's zeros at any τ (exact cancellation, a less accurate identification).
  std::optional<Scalar> drive_acceleration;
  /// The first step ramps at the drive's limit (τ0 = K·v_max / a) only while the
  /// common ramp τ = v_max / a is at most this many seconds; above it every change
  /// ramps over τ. ≥ 0 (0: always the common ramp; +∞: always the sharp one).
  /// The default 0.5 s keeps the sharp first ramp where the rest of the move can
  /// still cancel it (on the default move with ωn = 4.273 rad/s it can up to τ ≈ 1.07 s).
  Scalar sharp_first_ramp_up_to = Scalar(0.5);
  /// Time, s, from the lock until the drive can execute a new switch: the schedule's
  /// transmission (a serial link: lines, acks, retries). No switch is scheduled
  /// earlier than lock + command_latency (the acceleration phase's switches of a
  /// swinging payload or a sharp first ramp; the paper's T̂1 and the late-lock
  /// rule). ≥ 0; 0: a drive in the same process.
  Scalar command_latency = Scalar(0);
  /// Where the damping acts (driven_mode.hpp): absolute is eq. 15; relative
  /// (rope, pivot) is β = 0; midpoint when not known.
  DampingMechanism damping = DampingMechanism::absolute;
  /// Seconds the shaper watches the payload before it steps (commanding 0);
  /// update() times count from the shaper's start, the window from the step.
  Scalar pre_roll = Scalar(0);
  /// The payload's state at the start; anything but rest needs a pre-roll
  /// (without one the swing is nearly collinear with ωn: the CRLB of ω̂ grows
  /// about tenfold).
  InitialStatePolicy initial_state = InitialStatePolicy::rest;
  /// false: the measurement's gain is unknown and estimated with the mode
  /// (IdentifyOptions::scale_known): a signal in arbitrary units, or the
  /// payload's share of the first mode on a hook-and-payload rig (1.05 on the
  /// example rig, a −5.6 % bias of ω̂ with the gain held at 1; docs/real_rigs.md).
  /// Widens the scatter of ω̂; uses the driven-mode fit.
  bool scale_known = true;
  /// A second mode of the same input in the driven-mode fit
  /// (IdentifyOptions::second_mode): on a hook-and-payload rig the payload
  /// follows Γ1 r1 + (1 − Γ1) r2, and the one-mode fit with the gain held at 1 is
  /// biased by Γ1 ≠ 1 (−5.6 % on the example rig). automatic fits it only where
  /// the log resolves it and it explains significantly more (identify.hpp, "A
  /// second mode"); a single pendulum keeps the one-mode fit.
  SecondMode second_mode = SecondMode::automatic;
  /// The two-mode model's share of the first mode (IdentifyOptions::second_mode_share):
  /// chain, Γ1 = ω2² / (ω2² − ω1²), for the payload at the end of hook and rope
  /// (the camera on the payload); free, a fitted Γ1 (a marker elsewhere).
  SecondModeShare second_mode_share = SecondModeShare::chain;
};

/// The refined fit's buffer (ShaperConfig::capacity) that holds every sample
/// from the step to the lock at `rate` Hz: window_end · rate, 1 % for jitter, 16
/// more; never below the default 4096.
/// @throws std::invalid_argument if rate or window_end is not positive and
///         finite, or the window needs more than max_refined_capacity samples.
template <typename Scalar>
std::size_t fit_samples_for(Scalar window_end, Scalar rate) {
  using detail::show_number;
  using std::ceil;
  using std::isfinite;
  if (!isfinite(rate) || !(rate > Scalar(0)))
    SWAYLESS_THROW(std::invalid_argument, "fit_samples_for: the sample rate must be positive and finite, got " +
                                              show_number(static_cast<double>(rate)));
  if (!isfinite(window_end) || !(window_end > Scalar(0)))
    SWAYLESS_THROW(std::invalid_argument, "fit_samples_for: window_end must be positive and finite, got " +
                                              show_number(static_cast<double>(window_end)));
  const double needed = ceil(static_cast<double>(window_end) * static_cast<double>(rate) * 1.01) + 16.0;
  if (!(needed <= static_cast<double>(max_refined_capacity)))
    SWAYLESS_THROW(std::invalid_argument,
                   "fit_samples_for: a window ending at " + show_number(static_cast<double>(window_end)) + " s at " +
                       show_number(static_cast<double>(rate)) + " Hz puts " + show_number(needed) +
                       " samples in the refined fit, more than its capacity of " +
                       std::to_string(max_refined_capacity) + " (lower the rate or end the window earlier)");
  return needed < 4096.0 ? std::size_t(4096) : static_cast<std::size_t>(needed);
}

template <typename Scalar>
struct ShaperCommand {
  Scalar velocity = 0;  ///< velocity to command now
  ShaperPhase phase = ShaperPhase::identifying;
};

/// What happened at lock time.
template <typename Scalar>
struct LockInfo {
  bool locked = false;
  Scalar time = 0;                                ///< t of the sample that triggered the lock
  ModeEstimate<Scalar> estimate;                  ///< the estimate the filter was designed from (ωn, ζ, cond, t)
  RefinedEstimate<Scalar> refined;                ///< the refined fit (status not_yet_valid if only pointwise was used)
  EstimatorKind used = EstimatorKind::pointwise;  ///< where `estimate` came from
  /// the fit gave ζ̂ < 0: `refined` reports ζ = 0 with the unconstrained ω̂ and its
  /// std widened for the constraint (clamped_damping_wn_std(), identify.hpp)
  bool damping_clamped = false;
  bool used_fallback = false;  ///< refined requested but failed; the pointwise estimate was used
  /// The filter designed at the lock: set once the design succeeded, so also
  /// when the move then proves too short for it (move_too_short) or its schedule
  /// not representable; default-constructed (K = 0) if no filter was designed.
  TimeDelayFilter<Scalar> filter;
  int extra_periods = 0;  ///< m > 0: the paper's failure case was handled by postponing
  ShaperFault fault = ShaperFault::none;
  /// The driven-mode fit (identify.hpp) the filter was designed from, when the
  /// shaper used it (a measured trolley, a drive limit, a damping mechanism other
  /// than absolute, a pre-roll or an initial state other than rest).
  bool driven_model = false;
  IdentifyResult<Scalar> identified;
  /// The swing the payload had at the start (from the fit; 0 if assumed at rest).
  bool swing_estimated = false;  ///< the fit estimated the initial state and the design used it
  Scalar initial_swing = 0;      ///< amplitude of that swing (length unit)
  /// With swing_estimated or a drive_acceleration (whose first ramp the design
  /// has to cancel too): true if the acceleration phase cancels the identified
  /// mode exactly; false: the swing (or the first ramp's) was too large for the
  /// remaining velocity change, the move reduces it as much as it can and
  /// residual_swing says what is left.
  bool swing_cancelled = true;
  Scalar residual_swing = 0;  ///< predicted residual amplitude of the identified mode after the move
};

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
      case ShaperPhase::identifying: identify(t, x, x_trolley, trolley_given); break;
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
    if (!lock_.locked || lock_.fault != ShaperFault::none)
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
  /// The constructor's checks, reported instead of thrown: an ok Status, or the
  /// message the constructor's std::invalid_argument would carry. A config that
  /// passes constructs without error (also the estimators the shaper holds), so
  /// a build without exceptions that checks first never reaches fatal_error().
  /// May allocate (argument names beyond std::string's small buffer, a failed
  /// check's message): a start-up call, not one for the control loop.
  static validate::Status check_config(const Config& c) {
    using detail::show_number;
    using std::abs;
    using std::isfinite;
    constexpr const char* who = "RealTimeShaper";
    const auto failed = [](const std::string& what, const std::string& rule, Scalar value) {
      return validate::Status{validate::message("RealTimeShaper", what, rule, static_cast<double>(value))};
    };
    validate::Status s;
    if (!isfinite(c.K) || !(c.K > Scalar(0)) || c.K > Scalar(1))
      return failed("first-step gain K", "be in (0, 1] (K = 0 gives no motion to identify from)", c.K);
    if (!(s = validate::check::positive(who, "v_max", c.v_max))) return s;
    if (!(s = validate::check::nonzero(who, "distance", c.distance))) return s;
    const Scalar tf = abs(c.distance) / c.v_max;  // validate::move_time()
    if (!(s = validate::check::nonnegative(who, "window_start", c.window_start))) return s;
    if (!isfinite(c.window_end) || !(c.window_end > c.window_start))
      return failed("window_end", "be after window_start = " + show_number(static_cast<double>(c.window_start)),
                    c.window_end);
    if (c.known_damping && !(s = validate::check::damping_ratio(who, "known damping ratio", *c.known_damping)))
      return s;
    if (!(s = validate::check::count_in_range(who, "max_extra_periods", c.max_extra_periods, 0,
                                              max_extra_periods_limit)))
      return s;
    if (!(s = validate::check::count_in_range(who, "capacity", static_cast<long long>(c.capacity), 8,
                                              static_cast<long long>(max_refined_capacity))))
      return s;
    if (!(s = validate::check::finite(who, "outlier_threshold", c.outlier_threshold))) return s;
    if (!(s = check_relative_std_gate(who, c.max_relative_std))) return s;
    if (!(s = validate::check::positive(who, "sample_timeout (s)", c.sample_timeout))) return s;
    if (!(s = validate::check::count_in_range(who, "max_consecutive_rejected",
                                              static_cast<long long>(c.max_consecutive_rejected), 1,
                                              std::numeric_limits<int>::max())))
      return s;
    if (!isfinite(c.identification_travel_limit) || !(c.identification_travel_limit > Scalar(0)) ||
        c.identification_travel_limit > Scalar(1))
      return failed("identification_travel_limit", "be in (0, 1]", c.identification_travel_limit);
    if (!(tf > c.window_end))
      return failed("window_end",
                    "end before the move does (t_f = |distance| / v_max = " + show_number(static_cast<double>(tf)) +
                        " s must last longer than the identification window)",
                    c.window_end);
    if (c.drive_acceleration && !(s = validate::check::positive(who, "drive_acceleration", *c.drive_acceleration)))
      return s;
    if (!(c.command_latency >= Scalar(0)) || !isfinite(c.command_latency))
      return failed("command_latency (s)", "be finite and >= 0", c.command_latency);
    if (!(c.sharp_first_ramp_up_to >= Scalar(0)))
      return failed("sharp_first_ramp_up_to", "be >= 0 s (+inf: always)", c.sharp_first_ramp_up_to);
    if (c.damping != DampingMechanism::absolute && c.damping != DampingMechanism::relative &&
        c.damping != DampingMechanism::midpoint)
      return failed("damping", "be absolute, relative or midpoint", Scalar(static_cast<int>(c.damping)));
    if (!(s = validate::check::nonnegative(who, "pre_roll (s)", c.pre_roll))) return s;
    if (c.initial_state != InitialStatePolicy::rest && c.initial_state != InitialStatePolicy::estimate &&
        c.initial_state != InitialStatePolicy::detect)
      return failed("initial_state", "be rest, estimate or detect", Scalar(static_cast<int>(c.initial_state)));
    if (c.second_mode != SecondMode::off && c.second_mode != SecondMode::on && c.second_mode != SecondMode::automatic)
      return failed("second_mode", "be off, on or automatic", Scalar(static_cast<int>(c.second_mode)));
    if (c.second_mode_share != SecondModeShare::chain && c.second_mode_share != SecondModeShare::free)
      return failed("second_mode_share", "be chain or free", Scalar(static_cast<int>(c.second_mode_share)));
    if (c.initial_state != InitialStatePolicy::rest && !(c.pre_roll > Scalar(0)))
      return failed("pre_roll (s)",
                    std::string("be > 0 when initial_state is ") + to_string(c.initial_state) +
                        " (a swing estimated from the move alone is nearly collinear with the natural frequency)",
                    c.pre_roll);
    const Scalar travel = c.window_end * c.K * c.v_max, allowed = c.identification_travel_limit * tf * c.v_max;
    if (!(travel < allowed))
      return failed("window_end",
                    "come before the first step travels identification_travel_limit * |distance| = " +
                        show_number(static_cast<double>(allowed)) + " (it travels " +
                        show_number(static_cast<double>(travel)) + "); shorten the window, lower K, or raise the limit",
                    c.window_end);
    // what the estimators the shaper holds check beyond the above (K·v_max may underflow to 0)
    return validate::check::nonzero("RefinedEstimator", "step magnitude", refined_options(c).magnitude);
  }

  /// Construction that cannot throw: the shaper, or (status not ok) no shaper
  /// and the message the constructor would throw (check_config()).
  static ShaperOrError<Scalar> create(const Config& config);

 private:
  static RefinedOptions<Scalar> refined_options(const Config& c) {
    RefinedOptions<Scalar> o;
    o.magnitude = c.K * (c.distance > 0 ? c.v_max : -c.v_max);
    o.known_damping = c.known_damping;
    o.offset_known = c.offset_known;
    o.capacity = c.capacity;
    o.outlier_threshold = c.outlier_threshold;
    o.max_relative_std = c.max_relative_std;
    return o;
  }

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
           config_.pre_roll > Scalar(0) || config_.initial_state != InitialStatePolicy::rest || !config_.scale_known;
  }

  /// True if v may be commanded: finite, the sign of the move or 0, |v| ≤ v_max.
  bool within_contract(Scalar v) const noexcept {
    using std::isfinite;
    if (!isfinite(v)) return false;
    return config_.distance > Scalar(0) ? (v >= Scalar(0) && v <= config_.v_max)
                                        : (v <= Scalar(0) && v >= -config_.v_max);
  }

  /// The one place every command passes: enforces the safety contract.
  ShaperCommand<Scalar> checked(Scalar v) noexcept {
    if (phase_ == ShaperPhase::faulted) {
      v = Scalar(0);
    } else if (!within_contract(v)) {
      fail(ShaperFault::contract_violation);
      v = Scalar(0);
    }
    last_velocity_ = v;
    return {v, phase_};
  }

  void identify(Scalar t, Scalar x, Scalar x_trolley, bool trolley_given) noexcept {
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
      } else {
        push_input_knots(t, trolley_given);
        if (identifier_.size() == 0) first_fit_time_ = t;
        accepted = identifier_.push(t, x - trolley, trolley);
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
    if (e.valid() && s >= config_.window_start - tol && s <= config_.window_end + tol) candidate_ = e;
    if (s >= config_.window_end - tol) return lock(t);
  }

  /// −2 ln(0.001): the 99.9 % quantile of χ² with 2 degrees of freedom (the
  /// initial state's two parameters), the detect policy's threshold.
  static constexpr double swing_detection_chi2 = 13.815510557964274;

  /// The lock-time fit on the driven-mode model (identify.hpp) of every sample
  /// since the start. False if it faulted the shaper.
  bool lock_driven_fit() noexcept {
    IdentifyOptions<Scalar> o;
    o.damping = config_.damping;
    o.offset_known = config_.offset_known;
    o.scale_known = config_.scale_known;
    o.known_damping = config_.known_damping;
    o.outlier_threshold = config_.outlier_threshold;
    o.second_mode = config_.second_mode;
    o.second_mode_share = config_.second_mode_share;
    std::optional<Scalar> hint;
    if (candidate_.valid()) hint = candidate_.wn;
    IdentifyResult<Scalar> r;
    bool swing = false;
    if (config_.initial_state == InitialStatePolicy::rest) {
      o.initial_state = InitialState::rest;
      r = identifier_.fit(o, hint);
    } else {
      o.initial_state = InitialState::estimate;
      r = identifier_.fit(o, hint);
      swing = true;
      if (config_.initial_state == InitialStatePolicy::detect) {
        IdentifyOptions<Scalar> q = o;
        q.initial_state = InitialState::rest;
        const IdentifyResult<Scalar> at_rest = identifier_.fit(q, r.valid() ? std::optional<Scalar>(r.wn) : hint);
        if (at_rest.valid() && r.valid()) {
          // the swing is estimated only if it explains significantly more of the data
          const Scalar drop = residual_cost(at_rest) - residual_cost(r);
          if (!(drop > Scalar(swing_detection_chi2) * r.noise_std * r.noise_std)) {
            r = at_rest;
            swing = false;
          }
        } else if (at_rest.valid()) {
          r = at_rest;
          swing = false;
        }
      }
    }
    lock_.driven_model = true;
    lock_.identified = r;
    RefinedEstimate<Scalar>& re = lock_.refined;
    re.wn = r.wn;
    re.zeta = r.zeta;
    re.wn_std = r.wn_std;
    re.zeta_std = r.zeta_std;
    re.wn_zeta_correlation = r.wn_zeta_correlation;
    re.offset = r.offset;
    re.offset_std = r.offset_std;
    re.noise_std = r.noise_std;
    re.time = lock_.time;
    re.samples = r.samples;
    re.outliers = r.outliers;
    re.iterations = r.iterations;
    re.damping_fixed = static_cast<bool>(config_.known_damping);
    re.status = r.valid() ? EstimateStatus::valid
                          : (r.status == IdentifyStatus::damping_out_of_range ? EstimateStatus::damping_out_of_range
                                                                              : EstimateStatus::singular);
    lock_.damping_clamped = r.valid() && r.damping_clamped;
    if (r.valid() && !(r.wn_std <= config_.max_relative_std * r.wn)) {
      re.status = EstimateStatus::too_uncertain;
      fail(ShaperFault::estimate_too_uncertain);
      return false;
    }
    if (!r.valid()) {
      lock_.used_fallback = true;
      return true;
    }
    lock_.estimate.wn = r.wn;
    lock_.estimate.zeta = r.zeta;
    lock_.estimate.time = lock_.time;
    lock_.estimate.status = EstimateStatus::valid;
    lock_.estimate.condition = refined_.pointwise().condition;
    lock_.used = EstimatorKind::refined;
    if (swing) {
      using std::sqrt;
      const Scalar alpha = r.zeta * r.wn, wd = r.wn * sqrt(Scalar(1) - r.zeta * r.zeta);
      const Scalar q = (r.initial_velocity + alpha * r.initial_position) / wd;
      lock_.swing_estimated = true;
      lock_.initial_swing = sqrt(r.initial_position * r.initial_position + q * q);
    }
    return true;
  }

  static Scalar residual_cost(const IdentifyResult<Scalar>& r) noexcept {
    return r.noise_std * r.noise_std * (Scalar(r.samples) - Scalar(r.parameters));
  }

  void lock(Scalar t) noexcept {
    using std::ceil;
    lock_.locked = true;
    lock_.time = t;
    lock_.estimate = candidate_;
    lock_.used = EstimatorKind::pointwise;
    if (config_.estimator == EstimatorKind::refined && uses_driven_model()) {
      if (!lock_driven_fit()) return;
    } else if (config_.estimator == EstimatorKind::refined) {
      lock_.refined = refined_.refine();
      auto& r = lock_.refined;
      if (r.status == EstimateStatus::damping_out_of_range && r.zeta < Scalar(0)) {
        // ζ̂ < 0 (noise on a lightly damped mode): ζ is taken as 0, ω̂ stays the
        // unconstrained fit's (unbiased) and its std is widened for the
        // constraint (clamped_damping_wn_std, identify.hpp). The ζ-held refit
        // reported the ζ-known std: its interval held the truth in 2 % of the
        // clamped runs (crane_driver --wn 3.1 --zeta 0.03 --rate 200 --noise 0.7).
        r.wn_std = clamped_damping_wn_std(r.wn_std, r.zeta, r.zeta_std, r.wn_zeta_correlation);
        r.zeta = Scalar(0);
        r.status = r.wn_std <= config_.max_relative_std * r.wn ? EstimateStatus::valid : EstimateStatus::too_uncertain;
        lock_.damping_clamped = true;
      }
      // The data say ωn cannot be told: no fallback to the (noisier) pointwise one.
      if (r.status == EstimateStatus::too_uncertain) return fail(ShaperFault::estimate_too_uncertain);
      if (r.valid()) {
        lock_.estimate.wn = r.wn;
        lock_.estimate.zeta = r.zeta;
        lock_.estimate.time = r.time;
        lock_.estimate.status = EstimateStatus::valid;
        lock_.estimate.condition = refined_.pointwise().condition;
        lock_.used = EstimatorKind::refined;
      } else {
        lock_.used_fallback = true;
      }
    }
    const ModeEstimate<Scalar>& est = lock_.estimate;
    if (!est.valid()) return fail(ShaperFault::no_valid_estimate);
    TdfDesign<Scalar> d = try_design_tdf(est.wn, est.zeta, config_.K);
    if (!d.ok()) return fail(ShaperFault::design_failed);
    // a swing to cancel, or a first ramp of its own: the acceleration phase is designed
    // the earliest switch the drive can still execute
    const Scalar earliest = t + config_.command_latency;
    if (lock_.swing_estimated || first_ramp_time_ != ramp_time_) return design_for_swing(earliest, d.filter);
    const Scalar s = earliest - config_.pre_roll;  // from the step
    int m = 0;
    if (!(d.filter.delays()[1] > s)) {  // the paper's failure case: T̂ already past
      if (config_.late_lock == LateLockPolicy::stop) return fail(ShaperFault::late_first_switch);
      const Scalar T = d.filter.T;
      // fewest m with (1 + 2m) T > s, compared in Scalar before any cast to int
      const Scalar need = ceil((s - T) / (Scalar(2) * T));
      if (!(need <= Scalar(config_.max_extra_periods))) return fail(ShaperFault::late_first_switch);
      m = static_cast<int>(need);
      if (!((Scalar(1) + Scalar(2) * Scalar(m)) * T > s)) ++m;
      if (m > config_.max_extra_periods) return fail(ShaperFault::late_first_switch);
      d = try_design_tdf(est.wn, est.zeta, config_.K, m);
      if (!d.ok()) return fail(ShaperFault::design_failed);
    }
    lock_.extra_periods = m;
    lock_.filter = d.filter;
    const auto delays = d.filter.delays();
    if (!(move_time_ > delays[2])) return fail(ShaperFault::move_too_short);
    auto sw = staircase_switches(d.filter, move_time_, signed_v_max());
    if (config_.pre_roll > Scalar(0))
      for (Scalar& time : sw.switch_times) time += config_.pre_roll;
    if (!switches_increasing(sw)) return fail(ShaperFault::schedule_not_representable);
    for (const Scalar v : sw.velocities)
      if (!within_contract(v)) return fail(ShaperFault::contract_violation);
    switch_times_ = sw.switch_times;
    velocities_ = sw.velocities;
    phase_ = ShaperPhase::shaping;
  }

  /// The rest of the move for a payload that was already swinging, or whose
  /// first step ramped over its own first_ramp_time_ (swing_cancellation.hpp):
  /// the acceleration phase's two switches cancel the whole swing (the one the
  /// payload had, from the fit's initial state, and the one the first ramp
  /// excites); the deceleration is the plain TDF `filter`, ramped over
  /// ramp_time_, placed so that the move ends exactly on target.
  void design_for_swing(Scalar t, const TimeDelayFilter<Scalar>& filter) noexcept {
    using std::abs;
    using std::exp;
    const IdentifyResult<Scalar>& r = lock_.identified;
    const bool swing = lock_.swing_estimated;
    const Scalar sign = config_.distance > Scalar(0) ? Scalar(1) : Scalar(-1);
    const Scalar v_max = config_.v_max, K = config_.K;
    // the swing's state is the fit's at its first sample; at rest, from the step
    const Scalar t0 = swing ? first_fit_time_ : config_.pre_roll;
    const SwingMode<Scalar> mode{lock_.estimate.wn, lock_.estimate.zeta,
                                 input_damping_fraction<Scalar>(config_.damping)};
    const Scalar r0 = swing ? sign * r.initial_position : Scalar(0);
    const Scalar v0 = swing ? sign * r.initial_velocity : Scalar(0);
    const Scalar tau = ramp_time_, tau0 = first_ramp_time_;
    const auto delays = filter.delays();
    // At rest the TDF's shape first (the second switch half a damped period after
    // the first, both on the line of W): with K = 1/4 the TDF is insensitive to
    // a small error of ω̂ to first order, the earliest pair of the scan is not;
    // for a fast drive (B0/B ≈ e^{p(τ − τ0)/2}) it is the TDF moved (τ − τ0)/2 earlier.
    const AccelerationPhase<Scalar> a = design_acceleration_phase(mode, r0, v0, K * v_max, config_.pre_roll - t0,
                                                                  (Scalar(1) - K) * v_max, tau, t - t0, tau0, !swing);
    if (!a.found) return fail(ShaperFault::design_failed);
    const Scalar s1 = t0 + a.u1, s2 = t0 + a.u2;
    // the deceleration start from the displacement, −Σ Δv_j (s_j + τ_j / 2):
    // |D| = v_max·t_c + v_max(A1 T1 + A2 T2) − Σ Δv_j s_j over the acceleration
    // steps + K·v_max (τ − τ0)/2 (0 when every change ramps alike)
    const Scalar moments = K * v_max * config_.pre_roll + a.dv1 * s1 + a.dv2 * s2;
    const Scalar distance = sign * config_.distance;
    const Scalar first_ramp_shift = tau0 == tau ? Scalar(0) : K * v_max * (tau - tau0) / Scalar(2);
    const Scalar tc = (distance + moments - first_ramp_shift) / v_max - (filter.A1 * delays[1] + filter.A2 * delays[2]);
    lock_.filter = filter;
    if (!(tc >= s2)) return fail(ShaperFault::move_too_short);
    StaircaseSwitches<Scalar> sw{{s1, s2, tc, tc + delays[1], tc + delays[2]},
                                 {sign * K * v_max, sign * (K * v_max + a.dv1), sign * v_max,
                                  sign * (Scalar(1) - K) * v_max, sign * filter.A2 * v_max}};
    if (!switches_increasing(sw)) return fail(ShaperFault::schedule_not_representable);
    for (const Scalar v : sw.velocities)
      if (!within_contract(v)) return fail(ShaperFault::contract_violation);
    switch_times_ = sw.switch_times;
    velocities_ = sw.velocities;
    lock_.swing_cancelled = a.exact;
    const Scalar u[6] = {config_.pre_roll - t0, a.u1, a.u2, tc - t0, tc + delays[1] - t0, tc + delays[2] - t0};
    const Scalar dv[6] = {K * v_max, a.dv1, a.dv2, -K * v_max, -filter.A1 * v_max, -filter.A2 * v_max};
    lock_.residual_swing =
        abs(residual_phasor(mode, r0, v0, u, dv, 6, tau, tau0)) * exp(-mode.alpha() * (end_time() - t0));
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
  explicit operator bool() const noexcept { return shaper.has_value(); }
};

template <typename Scalar>
ShaperOrError<Scalar> RealTimeShaper<Scalar>::create(const Config& config) {
  ShaperOrError<Scalar> r;
  r.status = check_config(config);
  if (r.status.ok()) r.shaper.emplace(config);
  return r;
}

}  // namespace swayless
