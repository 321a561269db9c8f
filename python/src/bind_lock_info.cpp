// Bindings of shaper/lock_info.hpp: LockInfo, what the shaper reports about its
// lock.

#include <string>

#include "common.hpp"

namespace swayless_py {
namespace {

using Lock = swayless::LockInfo<double>;
using Tdf = swayless::TimeDelayFilter<double>;

std::string lock_repr(const Lock& l) {
  return "LockInfo(locked=" + std::string(l.locked ? "True" : "False") + ", time=" + fmt(l.time) + ", used='" +
         swayless::to_string(l.used) + "'" + (l.used_fallback ? " (fallback)" : "") + ", wn=" + fmt(l.estimate.wn) +
         ", zeta=" + fmt(l.estimate.zeta) +
         (l.used == swayless::EstimatorKind::refined ? ", wn_std=" + fmt(l.refined.wn_std) : std::string()) +
         (l.damping_clamped ? ", damping_clamped=True" : "") + ", extra_periods=" + std::to_string(l.extra_periods) +
         ", fault='" + swayless::to_string(l.fault) + "')";
}

}  // namespace

void bind_lock_info(py::module_& m) {
  py::class_<Lock> lock(m, "LockInfo", R"doc(
What happened when the shaper locked its estimate (at the end of the window):
Shaper.lock_info, ManeuverResult.lock. A value object: compares equal by value,
pickles, and converts to a dict with to_dict().)doc");
  const auto lock_fields = std::make_tuple(
      member("locked", &Lock::locked, "whether the lock has happened"),
      member("time", &Lock::time, "t of the sample that triggered the lock, s (the caller's clock)"),
      computed(
          "reason", [](const Lock& l) { return std::string(swayless::to_string(l.reason)); },
          [](Lock& l, const py::handle& h) { l.reason = parse_enum<swayless::LockReason>(h, "reason"); },
          "why the shaper locked then: 'window_end' (lock_timing 'window'), 'precision' (a trial fit met "
          "target_residual), 'first_switch' (the last sample from which the filter's first switch can still be "
          "scheduled), 'deadline' (the first step's travel), 'none' (not locked)"),
      member("step_time", &Lock::step_time, "t at which the first step was commanded, s (the caller's clock)"),
      member("elapsed", &Lock::elapsed, "time - step_time: how long the identification took, s"),
      member("listened", &Lock::listened, "seconds of idle samples before the step (listen() or a pre-roll)"),
      member("trials", &Lock::trials, "lock_timing 'adaptive': trial fits before the lock"),
      member("predicted_residual", &Lock::predicted_residual,
             "the filter's largest residual over wn +- 1.96 wn_std, a fraction of the unshaped swing (NaN if not "
             "evaluated)"),
      member("non_oscillatory", &Lock::non_oscillatory,
             "the fit found no oscillation to cancel (zeta >= 0.98): the move was finished without a filter"),
      member("estimate", &Lock::estimate,
             "the ModeEstimate the filter was designed from (wn, zeta of the refined fit when used == "
             "'refined'; its condition is the pointwise estimator's at the lock)"),
      member("refined", &Lock::refined,
             "the RefinedEstimate of the lock-time fit (with wn_std, zeta_std, noise_std); status "
             "not_yet_valid when estimator='pointwise'. After damping_clamped, the refit with zeta = 0"),
      computed(
          "used", [](const Lock& l) { return std::string(swayless::to_string(l.used)); },
          [](Lock& l, const py::handle& h) { l.used = parse_estimator(h); },
          "where `estimate` came from: 'refined' (the least-squares fit) or 'pointwise' (eq. 21, the latest "
          "valid one in the window; also before the lock)"),
      member("damping_clamped", &Lock::damping_clamped,
             "the fit gave zeta < 0 (noise, zeta ~ 0); `refined` is the refit with zeta held at 0"),
      member("used_fallback", &Lock::used_fallback,
             "estimator='refined' was asked for but the fit failed; the pointwise estimate was used"),
      computed(
          "filter",
          // The library leaves the filter default-constructed (K = 0) unless the design succeeded.
          [](const Lock& l) -> py::object { return l.filter.K != 0 ? py::cast(l.filter) : py::none(); },
          [](Lock& l, const py::handle& h) { l.filter = h.is_none() ? Tdf{} : h.cast<Tdf>(); },
          "the designed TimeDelayFilter (also when the move then proved too short for it), or None if none "
          "was designed"),
      member("extra_periods", &Lock::extra_periods,
             "m > 0: the paper's failure case (T1 <= t_lock) was handled by postponing m periods"),
      member("fault", &Lock::fault, "ShaperFault"),
      member("driven_model", &Lock::driven_model,
             "the lock-time fit was the driven-mode one (identify(); a measured trolley, a drive limit, a damping "
             "other than absolute, a pre-roll or an initial state other than rest)"),
      member("identified", &Lock::identified,
             "the IdentifyResult of that fit (wn, zeta, wn_std, offset, initial_position, initial_velocity, ...)"),
      member("swing_estimated", &Lock::swing_estimated,
             "the fit estimated the payload's initial swing and the design cancels it too"),
      member("initial_swing", &Lock::initial_swing, "amplitude of the swing the payload had at the start (length)"),
      member("swing_cancelled", &Lock::swing_cancelled,
             "with swing_estimated: the move cancels it exactly; False: the swing was too large for the remaining "
             "velocity change and residual_swing is what is left"),
      member("residual_swing", &Lock::residual_swing,
             "predicted residual amplitude of the identified mode after the move (length)"));
  picklable_value_object(lock, lock_fields);
  lock.def_property_readonly(
          "fault_message", [](const Lock& l) { return std::string(swayless::describe(l.fault)); },
          "human-readable fault")
      .def("__repr__", &lock_repr);
}

}  // namespace swayless_py
