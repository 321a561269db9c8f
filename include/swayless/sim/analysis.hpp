#pragma once
/// @file analysis.hpp
/// Measures of a maneuver: residual swing and sensitivity curves of a filter
/// (amplitude spectra, paper Fig. 8, are in spectrum.hpp).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "swayless/common/validate.hpp"
#include "swayless/design/profile.hpp"
#include "swayless/design/tdf.hpp"
#include "swayless/sim/plant.hpp"

namespace swayless {

/// Amplitude of the free damped oscillation r'' + 2ζωn r' + ωn² r = 0 that starts
/// from (r, r'): √(r² + ((r' + ζωn r)/ωd)²) — the envelope at that instant.
template <typename Scalar>
Scalar free_vibration_amplitude(Scalar r, Scalar r_dot, Scalar wn, Scalar zeta) noexcept {
  using std::sqrt;
  const Scalar wd = wn * sqrt(Scalar(1) - zeta * zeta);
  const Scalar q = (r_dot + zeta * wn * r) / wd;
  return sqrt(r * r + q * q);
}

/// Most steps one residual observation may take (observe / dt): bounds its time
/// (and keeps a typo like observe = 1e9 from running for hours).
inline constexpr double max_observe_steps = 1e7;

/// The number of steps of `dt` that observe_residual() takes to watch a plant
/// of natural frequency `wn` for `observe` seconds (0: the default, two
/// small-angle periods 4π/ωn). Call it before a simulation to fail early.
/// @throws std::invalid_argument naming the value if observe is negative or not
///         finite, dt is not positive and finite, or the observation would take
///         more than max_observe_steps steps.
template <typename Scalar>
std::size_t observe_steps(Scalar observe, Scalar dt, Scalar wn) {
  using std::isfinite;
  const auto num = detail::show_number;
  if (!isfinite(observe) || observe < Scalar(0))
    throw std::invalid_argument("residual observation: observe must be finite and >= 0 s (0: two periods), got " +
                                num(static_cast<double>(observe)));
  if (!isfinite(dt) || !(dt > Scalar(0)))
    throw std::invalid_argument("residual observation: the sampling step dt must be positive, got " +
                                num(static_cast<double>(dt)));
  const double span = observe > Scalar(0) ? static_cast<double>(observe) : 4.0 * pi<double> / static_cast<double>(wn);
  const double steps = std::ceil(span / static_cast<double>(dt));
  if (!(steps <= max_observe_steps))
    throw std::invalid_argument(
        "residual observation: watching the swing for " + num(span) + " s every dt = " + num(static_cast<double>(dt)) +
        " s takes " + num(steps) + " steps, more than " + num(max_observe_steps) +
        (observe > Scalar(0) ? "" : " (two periods of wn = " + num(static_cast<double>(wn)) + " rad/s)") +
        "; shorten observe or raise dt");
  return static_cast<std::size_t>(steps);
}

/// With the trolley stopped, the largest payload swing |x − x_i| seen while
/// `plant` runs free for `observe` seconds (0: two small-angle periods, 4π/ωn),
/// sampled every `dt`. Advances `plant`. The arguments are checked by
/// observe_steps() before the plant moves.
/// @throws std::invalid_argument as observe_steps().
template <typename Plant, typename Scalar>
Scalar observe_residual(Plant& plant, Scalar observe, Scalar dt) {
  using std::abs;
  const std::size_t n = observe_steps(observe, dt, static_cast<Scalar>(plant.wn()));
  Scalar peak = abs(plant.relative_position());
  for (std::size_t i = 0; i < n; ++i) {
    plant.advance(dt, Scalar(0));
    peak = std::max(peak, abs(plant.relative_position()));
  }
  return peak;
}

/// Swing left after a move: runs a copy of `plant` (from rest) through `profile`
/// with exact switch times, then returns observe_residual() — max |x − x_i| over
/// `observe` seconds (0: two periods) sampled every `dt` (the residual
/// amplitude, in the profile's length unit).
/// @throws std::invalid_argument as observe_steps(), before the plant moves.
template <typename Plant, typename Scalar>
Scalar residual_amplitude(Plant plant, const Profile<Scalar>& profile, Scalar observe = Scalar(0),
                          Scalar dt = Scalar(5e-4)) {
  observe_steps(observe, dt, static_cast<Scalar>(plant.wn()));
  advance_along(plant, profile.duration(), profile.switch_times(), [&](Scalar t) { return profile.velocity(t); });
  return observe_residual(plant, observe, dt);
}

/// The sensitivity curve V(ω, ζ) of a filter over a set of frequencies.
template <typename Scalar>
std::vector<Scalar> residual_vibration_curve(const TimeDelayFilter<Scalar>& filter, const std::vector<Scalar>& w,
                                             Scalar zeta) {
  std::vector<Scalar> v(w.size());
  for (std::size_t i = 0; i < w.size(); ++i) v[i] = filter.residual_vibration(w[i], zeta);
  return v;
}

}  // namespace swayless
