// Bindings of shaper/status.hpp: ShaperPhase and ShaperFault.

#include "common.hpp"

namespace swayless_py {

void bind_shaper_status(py::module_& m) {
  py::enum_<swayless::ShaperPhase> enum_ShaperPhase(
      m, "ShaperPhase", py::arithmetic(),
      "State of the shaper. The int codes are those of Shaper.run()'s phase array.");
  enum_ShaperPhase.value("identifying", swayless::ShaperPhase::identifying, "commanding K v_max, estimating")
      .value("shaping", swayless::ShaperPhase::shaping, "locked; following the scheduled staircase")
      .value("finished", swayless::ShaperPhase::finished, "after the last switch; commanding 0")
      .value("faulted", swayless::ShaperPhase::faulted, "stopped (velocity 0), see Shaper.fault")
      .value("listening", swayless::ShaperPhase::listening, "idle before the move (Shaper.listen); commanding 0");
  int_comparable(enum_ShaperPhase);

  py::enum_<swayless::ShaperFault> enum_ShaperFault(m, "ShaperFault", py::arithmetic(), "Why the shaper faulted.");
  enum_ShaperFault.value("ok", swayless::ShaperFault::ok, "no fault")
      .value("no_valid_estimate", swayless::ShaperFault::no_valid_estimate, "no valid estimate inside the window")
      .value("late_first_switch", swayless::ShaperFault::late_first_switch,
             "T1 <= t_lock and postponing was not allowed or too long")
      .value("design_failed", swayless::ShaperFault::design_failed, "the TDF could not be designed from the estimate")
      .value("move_too_short", swayless::ShaperFault::move_too_short, "t_f <= T1, or no room after a late lock")
      .value("estimate_too_uncertain", swayless::ShaperFault::estimate_too_uncertain,
             "the refined fit's std(wn)/wn exceeds max_relative_std")
      .value("sample_timeout", swayless::ShaperFault::sample_timeout,
             "no accepted sample for longer than the sample timeout while identifying")
      .value("sample_stream_lost", swayless::ShaperFault::sample_stream_lost,
             "too many samples in a row without a usable time")
      .value("identification_overrun", swayless::ShaperFault::identification_overrun,
             "the first step travelled the allowed fraction of the move before the lock")
      .value("schedule_not_representable", swayless::ShaperFault::schedule_not_representable,
             "the switch times cannot be told apart in this floating-point type")
      .value("contract_violation", swayless::ShaperFault::contract_violation,
             "a command broke the safety contract (a defect; 0 was commanded instead)")
      .value("fit_buffer_full", swayless::ShaperFault::fit_buffer_full,
             "the lock-time fit's sample buffer filled before the lock (raise capacity)")
      .value("none", swayless::ShaperFault::ok, "deprecated spelling of ok");
  int_comparable(enum_ShaperFault);
}

}  // namespace swayless_py
