#pragma once
/// @file lock_info.hpp
/// What a RealTimeShaper returns on every sample (ShaperCommand) and what it
/// reports about its lock (LockInfo): the estimate the filter was designed
/// from, the fits behind it, the filter, and the fault if there was one.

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

/// What happened at lock time.
template <typename Scalar>
struct LockInfo {
  bool locked = false;
  Scalar time = 0;                                ///< t of the sample that triggered the lock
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

}  // namespace swayless
