#pragma once
/// @file lock_info.hpp
/// What a RealTimeShaper returns on every sample (ShaperCommand) and what it
/// reports about its lock (LockInfo): the estimate the filter was designed
/// from, the fits behind it, the filter, and the fault if there was one.

#include <cstddef>
#include <limits>

#include "swayless/common/enum_names.hpp"
#include "swayless/design/tdf.hpp"
#include "swayless/estimate/algebraic_estimator.hpp"
#include "swayless/estimate/identify_result.hpp"
#include "swayless/estimate/refined_estimator.hpp"
#include "swayless/shaper/config.hpp"
#include "swayless/shaper/status.hpp"

namespace swayless {

template <typename Scalar>
struct ShaperCommand {
  Scalar velocity = 0;  ///< velocity to command now
  ShaperPhase phase = ShaperPhase::identifying;
};

/// Why the shaper locked when it did.
enum class LockReason {
  none,        ///< not locked
  window_end,  ///< LockTiming::window: the end of the identification window
  precision,   ///< LockTiming::adaptive: a trial fit met ShaperConfig::target_residual
  deadline,    ///< LockTiming::adaptive: the first step's travel allows no later lock
  /// LockTiming::adaptive: the last sample at which the filter's first switch
  /// (of the latest trial's estimate, after command_latency) can still be
  /// scheduled, the estimate close enough to the target (lock_timing.hpp)
  first_switch,
};

template <>
struct EnumNames<LockReason> {
  static constexpr EnumName<LockReason> names[] = {
      {LockReason::none, "none"},
      {LockReason::window_end, "window_end"},
      {LockReason::precision, "precision"},
      {LockReason::deadline, "deadline"},
      {LockReason::first_switch, "first_switch"},
  };
  static constexpr std::size_t canonical = 5;
};

/// What happened at lock time.
template <typename Scalar>
struct LockInfo {
  bool locked = false;
  Scalar time = 0;                       ///< t of the sample that triggered the lock (the caller's clock)
  LockReason reason = LockReason::none;  ///< why then
  Scalar step_time = 0;                  ///< t at which the first step was commanded (the caller's clock)
  Scalar elapsed = 0;                    ///< time − step_time: how long the identification took
  Scalar listened = 0;                   ///< seconds of idle samples before the step (listen() or a pre-roll)
  int trials = 0;                        ///< LockTiming::adaptive: trial fits before the lock
  /// The filter's largest residual over ω̂n ± 1.96 std(ω̂n), a fraction of the
  /// unshaped swing (the adaptive lock's measure; NaN if not evaluated)
  Scalar predicted_residual = std::numeric_limits<Scalar>::quiet_NaN();
  /// The fit found no oscillation (ζ̂ ≥ 1): the move was finished as a plain
  /// step to v_max and a stop, no filter
  bool non_oscillatory = false;
  ModeEstimate<Scalar> estimate;                  ///< the estimate the filter was designed from (ωn, ζ, cond, t)
  RefinedEstimate<Scalar> refined;                ///< the refined fit (status not_yet_valid if only pointwise was used)
  EstimatorKind used = EstimatorKind::pointwise;  ///< where `estimate` came from
  /// the fit gave ζ̂ < 0: `refined` reports ζ = 0 with the unconstrained ω̂ and its
  /// std widened for the constraint (clamped_damping_wn_std(), common/statistics.hpp)
  bool damping_clamped = false;
  bool used_fallback = false;  ///< refined requested but failed; the pointwise estimate was used
  /// The filter designed at the lock: set once the design succeeded, so also
  /// when the move then proves too short for it (move_too_short) or its schedule
  /// not representable; default-constructed (K = 0) if no filter was designed.
  TimeDelayFilter<Scalar> filter;
  int extra_periods = 0;  ///< m > 0: the paper's failure case was handled by postponing
  ShaperFault fault = ShaperFault::ok;
  /// The driven-mode fit (identify.hpp) the filter was designed from, when the
  /// shaper used it (a measured trolley, a drive limit, a damping mechanism other
  /// than absolute, a pre-roll or an initial state other than rest).
  bool driven_model = false;
  /// That fit's result; when it failed, identified.status says why (`refined`
  /// maps every failure but damping_out_of_range onto singular, and the
  /// pointwise estimate was used: used_fallback).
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

/// The driven-mode fit's result as a RefinedEstimate (LockInfo::refined), for
/// the lock's `time`: its estimates and standard deviations, and the status
/// ok, damping_out_of_range, or singular for any other failure of the fit
/// (LockInfo::identified.status says which).
template <typename Scalar>
RefinedEstimate<Scalar> refined_estimate_of(const IdentifyResult<Scalar>& r, Scalar time, bool damping_known) noexcept {
  RefinedEstimate<Scalar> re;
  re.wn = r.wn;
  re.zeta = r.zeta;
  re.wn_std = r.wn_std;
  re.zeta_std = r.zeta_std;
  re.wn_zeta_correlation = r.wn_zeta_correlation;
  re.offset = r.offset;
  re.offset_std = r.offset_std;
  re.noise_std = r.noise_std;
  re.time = time;
  re.samples = r.samples;
  re.outliers = r.outliers;
  re.iterations = r.iterations;
  re.damping_known = damping_known;
  re.status = r.ok() ? EstimateStatus::ok
                     : (r.status == IdentifyStatus::damping_out_of_range ? EstimateStatus::damping_out_of_range
                                                                         : EstimateStatus::singular);
  return re;
}

}  // namespace swayless
