#pragma once
/// @file config.hpp
/// ShaperConfig: everything a RealTimeShaper is told about a move and a rig, its
/// one rule set check(config) (the constructor throws on it, create() and
/// RealTimeShaper::check_config() report it), and, side by side, the two
/// mappings of a config onto the estimators the shaper runs: refined_options()
/// (the paper's ideal step, RefinedEstimator) and identify_options() (the
/// driven-mode fit of a real rig, ModeIdentifier).

#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>

#include "swayless/common/enum_names.hpp"
#include "swayless/common/validate.hpp"
#include "swayless/design/tdf.hpp"
#include "swayless/estimate/capacity.hpp"
#include "swayless/estimate/identify_options.hpp"
#include "swayless/estimate/refined_estimator.hpp"
#include "swayless/model/damping_mechanism.hpp"

namespace swayless {

/// What the shaper does when the identified first switch is already past at
/// the lock (the paper's failure case, T̂ ≤ t_lock).
enum class LateLockPolicy {
  postpone,  ///< postpone the delays by whole damped periods (still cancels the mode; the paper's filter, m > 0)
  stop,      ///< fault and stop
  /// design the acceleration phase after the lock, as many periods on as it
  /// takes (swing_cancellation.hpp), the deceleration the plain TDF: any lock time
  reschedule,
};

template <>
struct EnumNames<LateLockPolicy> {
  static constexpr EnumName<LateLockPolicy> names[] = {
      {LateLockPolicy::postpone, "postpone"},
      {LateLockPolicy::stop, "stop"},
      {LateLockPolicy::reschedule, "reschedule"},
  };
  static constexpr std::size_t canonical = 3;
};

/// When the shaper locks its estimate (LockInfo::reason says why it locked when it did).
enum class LockTiming {
  /// as soon as the estimate is precise enough for the move (target_residual),
  /// at the latest by the deadline of the first step's travel: any period, any rate
  adaptive,
  window,  ///< the paper's: at the first sample with t ≥ window_end after the step
};

template <>
struct EnumNames<LockTiming> {
  static constexpr EnumName<LockTiming> names[] = {
      {LockTiming::adaptive, "adaptive"},
      {LockTiming::window, "window"},
  };
  static constexpr std::size_t canonical = 2;
};

/// Which estimate the shaper locks.
enum class EstimatorKind {
  refined,    ///< least-squares fit of all samples at lock time (default)
  pointwise,  ///< the paper's eq. 21 solve: the latest valid one in the window
};

template <>
struct EnumNames<EstimatorKind> {
  static constexpr EnumName<EstimatorKind> names[] = {
      {EstimatorKind::refined, "refined"},
      {EstimatorKind::pointwise, "pointwise"},
  };
  static constexpr std::size_t canonical = 2;
};

/// What the shaper assumes about the swing when it starts: InitialState
/// (identify_options.hpp), its old name.
using InitialStatePolicy [[deprecated("use InitialState")]] = InitialState;

/// Everything a RealTimeShaper is told. The defaults serve a rig nobody
/// described (the damping mechanism, the swing at the start, the camera's zero
/// and the time to lock are the data's to decide; docs/guide.md, "Any rig by
/// default"); ShaperConfig::paper() is the paper's Algorithm 1 exactly.
template <typename Scalar>
struct ShaperConfig {
  Scalar K = Scalar(0.25);        ///< first-step gain, (0, 1]
  Scalar v_max = Scalar(240);     ///< maximum trolley speed (> 0)
  Scalar distance = Scalar(600);  ///< signed move length (≠ 0)
  /// When to lock: adaptive (default) or the paper's fixed window below.
  LockTiming lock_timing = LockTiming::adaptive;
  /// adaptive: lock at the first trial fit whose filter leaves at most this
  /// fraction of the unshaped swing anywhere in ω̂n ± 1.96 std(ω̂n) (the 95 %
  /// interval, residual_vibration() of design/tdf.hpp; lock_timing.hpp adds a
  /// quarter period and two agreeing trials). In (0, 1). The default 0.1 % is
  /// std(ω̂n)/ω̂n ≤ 1 % at K = 1/4; a larger target locks sooner (a shorter
  /// first step, a shorter move) for a larger residual (docs/guide.md).
  Scalar target_residual = Scalar(0.001);
  /// adaptive: a trial fit at least this fraction of the time since the step
  /// after the previous one (one fit every 10 % of the elapsed time: a few tens
  /// over any identification, whatever the period); > 0.
  Scalar trial_spacing = Scalar(0.1);
  /// Identification window [start, end], s from the step (LockTiming::window).
  /// The lock happens at the first sample with t ≥ window_end. The refined fit uses every sample from the
  /// step to the lock; window_start only gates the pointwise (eq. 21) candidate,
  /// which is the estimate with EstimatorKind::pointwise and the fallback otherwise.
  /// The default ends at 0.6 s: with 1 mm camera noise (ωn = 4.273, ζ = 0.01,
  /// 200 seeds; examples/python/window_choice.py) a lock at 0.45 s leaves a p90
  /// residual swing of 5.6 mm, at 0.6 s 0.70 mm (more of the first swing in the
  /// fit), for 0.15 s more of the first step.
  Scalar window_start = Scalar(0.35);
  Scalar window_end = Scalar(0.6);
  std::optional<Scalar> known_damping;  ///< set to estimate ωn alone
  /// The identified first switch already past at the lock: design after the
  /// lock (reschedule, default), postpone by whole periods (the paper's filter,
  /// at most max_extra_periods) or stop.
  LateLockPolicy late_lock = LateLockPolicy::reschedule;
  int max_extra_periods = 4;
  EstimatorKind estimator = EstimatorKind::refined;
  /// false (default): the measurements carry an unknown constant offset (a
  /// camera's zero is not the rope's rest), estimated by the fit (and removed
  /// from the pointwise one by subtracting the first sample).
  bool offset_known = false;
  /// Samples stored for the lock-time fit (allocated at construction); enough for
  /// (pre_roll + window_end) · rate samples (fit_samples_for(pre_roll + window_end, rate)):
  /// with a pre-roll the fit keeps every sample from the shaper's start. A
  /// buffer that fills before the lock: the driven-mode fit (every config but
  /// the paper's) thins it, every other sample dropped, and goes on (any rate,
  /// any period: the fit's cost stays bounded); the paper's ideal-step fit
  /// faults the shaper (fit_buffer_full). Idle samples (listen()) keep at most
  /// the newest half of it.
  std::size_t capacity = 1024;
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
  /// (rope, pivot) is β = 0; midpoint when not known. Used as declared with
  /// damping_fit = declared; automatic (default) decides from the data.
  DampingMechanism damping = DampingMechanism::absolute;
  /// How the driven-mode fit treats the damping mechanism (IdentifyOptions::damping_fit):
  /// automatic (default: β estimated where the log carries it, else the
  /// midpoint with its bias bound in std(ω̂n)), declared (`damping`), estimated.
  DampingFit damping_fit = DampingFit::automatic;
  /// Seconds the shaper watches the payload before it steps (commanding 0);
  /// update() times count from the shaper's start, the window from the step.
  Scalar pre_roll = Scalar(0);
  /// The payload's state at the start: detect (default) fits it both at rest
  /// and swinging and keeps the swing where the data show one; idle samples
  /// (listen(), or a pre-roll) are what tell it (without them the swing is nearly
  /// collinear with ωn: the CRLB of ω̂ grows about tenfold, and the adaptive
  /// lock waits for it). With LockTiming::window, estimate needs a pre-roll; detect
  /// without idle samples takes the payload at rest.
  InitialState initial_state = InitialState::detect;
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
  /// The second mode's decay (IdentifyOptions::second_mode_decay): tied to the
  /// first's (a chain), or free: a fast transient of the same input (rope, hook
  /// or sensor mount excited by the step's jerk, 10–15 Hz on the real crane of
  /// docs/real_rigs.md), both gains fitted; with the latency estimated its
  /// profile then fits the transient at every latency (a finer grid: costlier).
  SecondModeDecay second_mode_decay = SecondModeDecay::tied;
  /// The drive's latency, s: the swing sees the trolley's motion this late
  /// (IdentifyOptions::latency_fit): a drive that executes each command late,
  /// the trolley known as commanded. automatic (default) estimates it in [0,
  /// max_latency] where the trolley is not measured and keeps it where the log
  /// shows it (a χ²₁ test at 0.1 %), else `latency`; with an encoder fed the
  /// input is the measured motion: `latency` as declared (estimated: always
  /// estimated). A pure delay of every command moves the whole schedule alike,
  /// so the schedule needs no change; the fit does (ω̂n −74 % at 45 ms undeclared
  /// on docs/real_rigs.md's crane). ≥ 0; declared with `latency` 0: the paper's.
  LatencyFit latency_fit = LatencyFit::automatic;
  Scalar latency = Scalar(0);
  Scalar max_latency = Scalar(0.15);  ///< s, in [1 ms, 10 s]: the estimated latency's range

  /// The paper's Algorithm 1 (its model, its window, its filter) with the
  /// refined fit: the defaults before the adaptive ones, kept so that the
  /// paper's numbers are reproduced exactly (the README says which rows use it).
  static ShaperConfig paper() {
    ShaperConfig c;
    c.lock_timing = LockTiming::window;
    c.late_lock = LateLockPolicy::postpone;
    c.offset_known = true;
    c.capacity = 4096;
    c.damping = DampingMechanism::absolute;
    c.damping_fit = DampingFit::declared;
    c.initial_state = InitialState::rest;
    c.latency_fit = LatencyFit::declared;
    return c;
  }
};

/// The refined fit's options for a config (the paper's ideal velocity step of
/// K·v_max in the move's direction; its pointwise eq. 21 estimate also under
/// the config's damping mechanism: the driven-mode fit's start value and fallback).
template <typename Scalar>
RefinedOptions<Scalar> refined_options(const ShaperConfig<Scalar>& c) {
  RefinedOptions<Scalar> o;
  o.magnitude = c.K * (c.distance > 0 ? c.v_max : -c.v_max);
  o.known_damping = c.known_damping;
  o.offset_known = c.offset_known;
  o.capacity = c.capacity;
  o.outlier_threshold = c.outlier_threshold;
  o.max_relative_std = c.max_relative_std;
  o.damping = c.damping;
  return o;
}

/// The driven-mode fit's options for a config (identify_options.hpp): the
/// damping mechanism and its fit, the offset, scale and known ζ as the config
/// says, the outlier threshold, the second mode and the initial state.
template <typename Scalar>
IdentifyOptions<Scalar> identify_options(const ShaperConfig<Scalar>& c) {
  IdentifyOptions<Scalar> o;
  o.damping = c.damping;
  o.damping_fit = c.damping_fit;
  o.offset_known = c.offset_known;
  o.scale_known = c.scale_known;
  o.known_damping = c.known_damping;
  o.outlier_threshold = c.outlier_threshold;
  o.second_mode = c.second_mode;
  o.second_mode_share = c.second_mode_share;
  o.second_mode_decay = c.second_mode_decay;
  o.initial_state = c.initial_state;
  o.latency_fit = c.latency_fit;
  o.latency = c.latency;
  o.max_latency = c.max_latency;
  return o;
}

/// The config's rules, reported: an ok Status, or the message the shaper's
/// constructor throws as std::invalid_argument. A config that passes constructs
/// without error, the estimators the shaper holds included. May allocate (a
/// failed check's message): a start-up call, not one for the control loop.
template <typename Scalar>
validate::Status check(const ShaperConfig<Scalar>& c) {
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
  if (c.known_damping && !(s = validate::check::damping_ratio(who, "known damping ratio", *c.known_damping))) return s;
  if (!(s = validate::check::count_in_range(who, "max_extra_periods", c.max_extra_periods, 0, max_extra_periods_limit)))
    return s;
  if (!(s = validate::check::count_in_range(who, "capacity", static_cast<long long>(c.capacity), 8,
                                            static_cast<long long>(max_fit_capacity))))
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
  if (!(s = validate::check::one_of(who, "lock_timing", c.lock_timing))) return s;
  const bool window = c.lock_timing == LockTiming::window;
  if (!window && (!isfinite(c.target_residual) || !(c.target_residual > Scalar(0)) || !(c.target_residual < Scalar(1))))
    return failed("target_residual", "be in (0, 1)", c.target_residual);
  if (!window && !(s = validate::check::positive(who, "trial_spacing", c.trial_spacing))) return s;
  if (window && !(tf > c.window_end))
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
  if (!(s = validate::check::one_of(who, "damping", c.damping))) return s;
  if (!(s = validate::check::nonnegative(who, "pre_roll (s)", c.pre_roll))) return s;
  if (!(s = validate::check::one_of(who, "initial_state", c.initial_state))) return s;
  if (!(s = validate::check::one_of(who, "second_mode", c.second_mode))) return s;
  if (!(s = validate::check::one_of(who, "second_mode_share", c.second_mode_share))) return s;
  if (!(s = validate::check::one_of(who, "second_mode_decay", c.second_mode_decay))) return s;
  if (!(s = validate::check::one_of(who, "estimator", c.estimator))) return s;
  if (!(s = validate::check::one_of(who, "late_lock", c.late_lock))) return s;
  if (!(s = validate::check::one_of(who, "damping_fit", c.damping_fit))) return s;
  if (!(s = validate::check::one_of(who, "latency_fit", c.latency_fit))) return s;
  if (!(s = validate::check::nonnegative(who, "latency (s)", c.latency))) return s;
  if (!(s = validate::check::in_closed_range(who, "max_latency (s)", c.max_latency, Scalar(1e-3), Scalar(10))))
    return s;
  if (window && c.initial_state == InitialState::estimate && !(c.pre_roll > Scalar(0)))
    return failed("pre_roll (s)",
                  std::string("be > 0 when initial_state is ") + to_string(c.initial_state) +
                      " (a swing estimated from the move alone is nearly collinear with the natural frequency)",
                  c.pre_roll);
  const Scalar travel = c.window_end * c.K * c.v_max, allowed = c.identification_travel_limit * tf * c.v_max;
  if (window && !(travel < allowed))
    return failed("window_end",
                  "come before the first step travels identification_travel_limit * |distance| = " +
                      show_number(static_cast<double>(allowed)) + " (it travels " +
                      show_number(static_cast<double>(travel)) + "); shorten the window, lower K, or raise the limit",
                  c.window_end);
  // what the estimators the shaper holds check beyond the above (K·v_max may underflow to 0)
  return validate::check::nonzero("RefinedEstimator", "step magnitude", refined_options(c).magnitude);
}

/// The refined fit's buffer (ShaperConfig::capacity) that holds every sample
/// from the step to the lock at `rate` Hz: window_end · rate, 1 % for jitter, 16
/// more; never below the default 4096.
/// @throws std::invalid_argument if rate or window_end is not positive and
///         finite, or the window needs more than max_fit_capacity samples.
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
  if (!(needed <= static_cast<double>(max_fit_capacity)))
    SWAYLESS_THROW(std::invalid_argument,
                   "fit_samples_for: a window ending at " + show_number(static_cast<double>(window_end)) + " s at " +
                       show_number(static_cast<double>(rate)) + " Hz puts " + show_number(needed) +
                       " samples in the refined fit, more than its capacity of " + std::to_string(max_fit_capacity) +
                       " (lower the rate or end the window earlier)");
  return needed < 4096.0 ? std::size_t(4096) : static_cast<std::size_t>(needed);
}

}  // namespace swayless
