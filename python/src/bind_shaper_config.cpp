// Bindings of shaper/config.hpp: LateLockPolicy, and the ShaperConfig of the
// Shaper's keyword arguments (shaper_config(), with the parsers of its policies).

#include <string>

#include "common.hpp"

namespace swayless_py {

swayless::LateLockPolicy parse_late_lock(const py::handle& h) {
  return parse_enum<swayless::LateLockPolicy>(h, "late_lock", "LateLockPolicy");
}

swayless::LockTiming parse_lock_timing(const py::handle& h) {
  return parse_enum<swayless::LockTiming>(h, "lock_timing");
}

swayless::DampingFit parse_damping_fit(const py::handle& h) {
  return parse_enum<swayless::DampingFit>(h, "damping_fit");
}

swayless::EstimatorKind parse_estimator(const py::handle& h) {
  return parse_enum<swayless::EstimatorKind>(h, "estimator");
}

swayless::ShaperConfig<double> shaper_config(const ShaperKwargs& k) {
  constexpr const char* who = "RealTimeShaper";
  const bool paper = parse_choice<bool>(k.preset, "preset", {{"default", false}, {"paper", true}});
  swayless::ShaperConfig<double> c = paper ? swayless::ShaperConfig<double>::paper() : swayless::ShaperConfig<double>{};
  // window=(lo, hi) given: the paper's fixed window (lock_timing 'window') unless lock_timing says otherwise
  c.lock_timing = !k.lock_timing.is_none() ? parse_lock_timing(k.lock_timing)
                  : (k.window || paper)    ? swayless::LockTiming::window
                                           : swayless::LockTiming::adaptive;
  const std::pair<double, double> window = k.window.value_or(std::make_pair(c.window_start, c.window_end));
  c.K = k.K;
  c.v_max = k.v_max;
  c.distance = k.distance;
  c.window_start = window.first;
  c.window_end = window.second;
  c.known_damping = k.known_damping;
  if (!k.late_lock.is_none()) c.late_lock = parse_late_lock(k.late_lock);
  c.max_extra_periods = k.max_extra_periods;
  c.estimator = parse_estimator(k.estimator);
  c.offset_known = k.offset_known.value_or(c.offset_known);
  if (k.capacity) c.capacity = to_count(*k.capacity, who, "capacity");
  c.outlier_threshold = k.outlier_threshold;
  c.max_relative_std = k.max_relative_std;
  c.sample_timeout = k.sample_timeout;
  c.max_consecutive_rejected = to_count(k.max_consecutive_rejected, who, "max_consecutive_rejected");
  c.identification_travel_limit = k.identification_travel_limit;
  c.drive_acceleration = k.drive_acceleration;
  if (!k.damping.is_none()) {  // a declared mechanism
    c.damping = parse_damping(k.damping);
    c.damping_fit = swayless::DampingFit::declared;
  }
  c.pre_roll = k.pre_roll;
  if (!k.initial_state.is_none()) c.initial_state = parse_initial_state(k.initial_state);
  c.scale_known = k.scale_known;
  c.sharp_first_ramp_up_to = k.sharp_first_ramp_up_to;
  c.second_mode = parse_second_mode(k.second_mode);
  c.second_mode_share = parse_second_mode_share(k.second_mode_share);
  c.second_mode_decay = parse_second_mode_decay(k.second_mode_decay);
  c.command_latency = k.command_latency;
  c.target_residual = k.target_residual;
  c.trial_spacing = k.trial_spacing;
  if (!k.damping_fit.is_none()) c.damping_fit = parse_damping_fit(k.damping_fit);
  c.latency = k.latency;
  if (!k.latency_fit.is_none()) c.latency_fit = parse_latency_fit(k.latency_fit);
  c.max_latency = k.max_latency;
  return c;
}

void bind_shaper_config(py::module_& m) {
  py::enum_<swayless::LateLockPolicy> enum_LateLockPolicy(
      m, "LateLockPolicy", py::arithmetic(),
      "What the shaper does when the identified first switch is already past at lock.");
  enum_LateLockPolicy
      .value("postpone", swayless::LateLockPolicy::postpone,
             "postpone the delays by whole damped periods (still cancels the mode)")
      .value("stop", swayless::LateLockPolicy::stop, "fault and stop")
      .value("reschedule", swayless::LateLockPolicy::reschedule,
             "design the rest of the move from the lock (the acceleration phase after it; the default)");
  int_comparable(enum_LateLockPolicy);
}

}  // namespace swayless_py
