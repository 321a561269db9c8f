#pragma once
/// @file commanded_motion.hpp
/// What the real-time shaper commands at a time, as free functions of its state
/// (real_time_shaper.hpp): the ramp durations of a declared drive, the first
/// step's position, and the scheduled staircase with every change ramped.
/// noexcept, allocation-free.

#include <array>
#include <cstddef>

#include "swayless/shaper/config.hpp"

namespace swayless {

/// τ = v_max / a_max of the later changes. The drive's acceleration on them is
/// (v(t) − v(t − τ))/τ with v their staircase (the schedule less the first
/// step, which is a0 = K·v_max from the step on), and the schedule stays within
/// [0, v_max]: so it never exceeds a_max, whatever the identified filter (a τ
/// from the largest single step alone would let two changes closer than τ add
/// up); the first ramp (slope exactly a_max) ends before the first switch, and
/// while the later ramps overlap the span [step, step + τ] their sum less a0/τ
/// is (v(t) − a0)/τ ∈ [−a0/τ, (v_max − a0)/τ]. 0 without a declared drive.
template <typename Scalar>
Scalar common_ramp_time(const ShaperConfig<Scalar>& c) noexcept {
  if (!c.drive_acceleration) return Scalar(0);
  return c.v_max / *c.drive_acceleration;
}

/// τ0 = K·v_max / a_max of the first step: the drive's limit, exactly; the
/// common τ for a slow drive (τ > sharp_first_ramp_up_to).
template <typename Scalar>
Scalar first_step_ramp_time(const ShaperConfig<Scalar>& c) noexcept {
  if (!c.drive_acceleration) return Scalar(0);
  const Scalar common = common_ramp_time(c);
  if (!(common <= c.sharp_first_ramp_up_to)) return common;
  return c.K * c.v_max / *c.drive_acceleration;
}

/// Share of a velocity change made s after it starts (0 before, 1 after tau; a step if tau = 0).
template <typename Scalar>
Scalar ramp_fraction(Scalar s, Scalar tau) noexcept {
  if (s < Scalar(0)) return Scalar(0);
  if (!(tau > Scalar(0)) || s >= tau) return Scalar(1);
  return s / tau;
}

/// The trolley's travel s after the first step to velocity v (0 before it), the
/// step ramped over tau.
template <typename Scalar>
Scalar first_step_position(Scalar s, Scalar v, Scalar tau) noexcept {
  if (!(s > Scalar(0))) return Scalar(0);
  if (!(tau > Scalar(0))) return v * s;
  return v * (s < tau ? s * s / (Scalar(2) * tau) : s - tau / Scalar(2));
}

/// The scheduled staircase at t: 0 before the step, the first step to
/// `first_velocity` (ramped over first_ramp), then velocities[i] from switch i
/// on (switch_times[i]: the end of level i; each change ramped over `ramp`), 0
/// after the last; clamped to [0, signed_v_max] (the rounding of the ramped sum).
template <typename Scalar, std::size_t N>
Scalar staircase_velocity(Scalar t, Scalar step_time, Scalar first_velocity, Scalar first_ramp, Scalar ramp,
                          const std::array<Scalar, N>& switch_times, const std::array<Scalar, N>& velocities,
                          Scalar signed_v_max) noexcept {
  if (t < step_time) return Scalar(0);
  if (!(ramp > Scalar(0))) {
    for (std::size_t i = 0; i < N; ++i)
      if (t < switch_times[i]) return velocities[i];
    return Scalar(0);
  }
  // the staircase convolved with the boxcar: a sum of ramped changes
  Scalar v = first_velocity * ramp_fraction(t - step_time, first_ramp);
  for (std::size_t i = 0; i < N; ++i) {
    const Scalar next = i + 1 < N ? velocities[i + 1] : Scalar(0);
    v += (next - velocities[i]) * ramp_fraction(t - switch_times[i], ramp);
  }
  const Scalar top = signed_v_max;
  if (top > Scalar(0)) return v < Scalar(0) ? Scalar(0) : (v > top ? top : v);
  return v > Scalar(0) ? Scalar(0) : (v < top ? top : v);
}

}  // namespace swayless
