#pragma once
/// @file status.hpp
/// Where a RealTimeShaper is (ShaperPhase) and why it stopped (ShaperFault),
/// each with to_string() / from_string() (enum_names.hpp) and, for the
/// faults, describe(): one sentence for people.

#include <cstddef>

#include "swayless/common/enum_names.hpp"

namespace swayless {

enum class ShaperPhase {
  identifying,  ///< commanding K·v_max, estimating
  shaping,      ///< locked; following the scheduled staircase
  finished,     ///< after the last switch; commanding 0
  faulted,      ///< stopped, see fault()
  listening,    ///< idle, before the move: listen() samples the swing, nothing is commanded
};

enum class ShaperFault {
  ok,                          ///< no fault
  no_valid_estimate,           ///< no valid estimate inside the window
  late_first_switch,           ///< T̂1 ≤ t_lock and postponing was not allowed or too long
  design_failed,               ///< the TDF could not be designed from the estimate (e.g. K > M/(1+M))
  move_too_short,              ///< the move is too short for the filter (t_f ≤ T̂1; or no room after a late lock)
  estimate_too_uncertain,      ///< the refined fit's std(ωn)/ωn exceeds max_relative_std
  sample_timeout,              ///< no accepted sample for more than sample_timeout while identifying
  sample_stream_lost,          ///< more than max_consecutive_rejected samples in a row without a usable time
  identification_overrun,      ///< the first step travelled identification_travel_limit of the move before the lock
  schedule_not_representable,  ///< the switch times are not strictly increasing in this Scalar (t_f ≫ T̂)
  contract_violation,          ///< a command broke the safety contract (a defect; 0 was commanded instead)
  /// the lock-time fit's buffer (ShaperConfig::capacity samples) filled before
  /// the lock: the config is too small for the rate (fit_samples_for())
  fit_buffer_full,
  none [[deprecated("use ok")]] = ok,
};

template <>
struct EnumNames<ShaperPhase> {
  static constexpr EnumName<ShaperPhase> names[] = {
      {ShaperPhase::identifying, "identifying"}, {ShaperPhase::shaping, "shaping"},
      {ShaperPhase::finished, "finished"},       {ShaperPhase::faulted, "faulted"},
      {ShaperPhase::listening, "listening"},
  };
  static constexpr std::size_t canonical = 5;
};

/// The fault's identifier ("ok", "sample_timeout", …), for logs and JSON: to_string().
template <>
struct EnumNames<ShaperFault> {
  static constexpr EnumName<ShaperFault> names[] = {
      {ShaperFault::ok, "ok"},
      {ShaperFault::no_valid_estimate, "no_valid_estimate"},
      {ShaperFault::late_first_switch, "late_first_switch"},
      {ShaperFault::design_failed, "design_failed"},
      {ShaperFault::move_too_short, "move_too_short"},
      {ShaperFault::estimate_too_uncertain, "estimate_too_uncertain"},
      {ShaperFault::sample_timeout, "sample_timeout"},
      {ShaperFault::sample_stream_lost, "sample_stream_lost"},
      {ShaperFault::identification_overrun, "identification_overrun"},
      {ShaperFault::schedule_not_representable, "schedule_not_representable"},
      {ShaperFault::contract_violation, "contract_violation"},
      {ShaperFault::fit_buffer_full, "fit_buffer_full"},
      {ShaperFault::ok, "none"},  // deprecated spelling
  };
  static constexpr std::size_t canonical = 12;
};

/// One sentence saying what the fault means, for people.
inline const char* describe(ShaperFault f) noexcept {
  switch (f) {
    case ShaperFault::ok: return "no fault";
    case ShaperFault::no_valid_estimate: return "no valid estimate inside the identification window";
    case ShaperFault::late_first_switch: return "the identified first switch time is already in the past at lock";
    case ShaperFault::design_failed: return "the time-delay filter cannot be designed from the estimate";
    case ShaperFault::move_too_short:
      return "the move is too short for the identified filter (t_f <= T1, or no room left after a late lock)";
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
    case ShaperFault::fit_buffer_full:
      return "the lock-time fit's sample buffer filled before the lock (raise capacity: fit_samples_for)";
  }
  return "unknown";
}

}  // namespace swayless
