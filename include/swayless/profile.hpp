#pragma once
/// @file profile.hpp
/// Velocity profiles for a rest-to-rest move: the pulse and the TDF staircase.
///
/// Pulse (paper section II-A): v_max (1 − e^{−s t_f}),  t_f = x_f / v_max.
/// Staircase: the TDF of eq. 2 applied to the pulse,
///   v(s) = v_max · G(s) · (1 − e^{−s t_f}),
/// levels (times v_max) K, K+A1, 1, 1−K, 1−K−A1, 0 switching at T1, T2, t_f,
/// t_f+T1, t_f+T2 (T1 = T, T2 = 2T for the paper's filter). Needs t_f > T2.
/// Its displacement is v_max · t_f · G(0) = x_f exactly, whatever T and A1 are.
///
/// Convention (the paper's): velocities[i] is held from the previous switch
/// (t = 0 for i = 0) until switch_times[i]; the velocity is zero after the last
/// switch and before t = 0. Negative distances move backwards (signed velocities).

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "swayless/tdf.hpp"

namespace swayless {

/// A piecewise-constant velocity profile starting at t = 0.
template <typename Scalar>
class Profile {
 public:
  /// @throws std::invalid_argument unless both vectors have the same non-zero
  ///         length, all values are finite and the switch times increase strictly from > 0.
  Profile(std::vector<Scalar> switch_times, std::vector<Scalar> velocities)
      : switch_times_(std::move(switch_times)), velocities_(std::move(velocities)) {
    using std::isfinite;
    if (switch_times_.empty() || switch_times_.size() != velocities_.size())
      throw std::invalid_argument("Profile: need as many velocities as switch times (got " +
                                  std::to_string(switch_times_.size()) + " switch times, " +
                                  std::to_string(velocities_.size()) + " velocities)");
    Scalar previous = 0;
    for (std::size_t i = 0; i < switch_times_.size(); ++i) {
      if (!isfinite(switch_times_[i]) || !(switch_times_[i] > previous))
        throw std::invalid_argument("Profile: switch times must be finite and strictly increasing from > 0; switch " +
                                    std::to_string(i) + " is " + std::to_string(static_cast<double>(switch_times_[i])));
      if (!isfinite(velocities_[i]))
        throw std::invalid_argument("Profile: velocity " + std::to_string(i) + " is not finite");
      previous = switch_times_[i];
    }
  }

  const std::vector<Scalar>& switch_times() const noexcept { return switch_times_; }
  const std::vector<Scalar>& velocities() const noexcept { return velocities_; }
  /// Time of the last switch (the velocity is zero afterwards).
  Scalar duration() const noexcept { return switch_times_.back(); }
  /// Total displacement ∫ v dt.
  Scalar distance() const noexcept { return position(duration()); }

  /// v(t) under the convention above.
  Scalar velocity(Scalar t) const noexcept {
    if (!(t >= Scalar(0))) return Scalar(0);
    for (std::size_t i = 0; i < switch_times_.size(); ++i)
      if (t < switch_times_[i]) return velocities_[i];
    return Scalar(0);
  }

  /// x(t) = ∫_0^t v, piecewise linear.
  Scalar position(Scalar t) const noexcept {
    if (!(t > Scalar(0))) return Scalar(0);
    Scalar x = 0, start = 0;
    for (std::size_t i = 0; i < switch_times_.size(); ++i) {
      const Scalar end = switch_times_[i];
      if (t <= end) return x + velocities_[i] * (t - start);
      x += velocities_[i] * (end - start);
      start = end;
    }
    return x;
  }

 private:
  std::vector<Scalar> switch_times_;
  std::vector<Scalar> velocities_;
};

namespace detail {
/// A number as a person would write it (std::to_string prints 1e-9 as 0.000000).
inline std::string show_number(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

template <typename Scalar>
Scalar pulse_time(const char* who, Scalar distance, Scalar v_max) {
  using std::abs;
  using std::isfinite;
  if (!isfinite(v_max) || !(v_max > Scalar(0)))
    throw std::invalid_argument(std::string(who) + ": v_max must be positive and finite, got " +
                                std::to_string(static_cast<double>(v_max)));
  if (!isfinite(distance) || distance == Scalar(0))
    throw std::invalid_argument(std::string(who) + ": distance must be finite and non-zero, got " +
                                std::to_string(static_cast<double>(distance)));
  return abs(distance) / v_max;  // t_f
}
}  // namespace detail

/// The unshaped pulse: v_max (signed as `distance`) for t_f = |distance| / v_max.
template <typename Scalar>
Profile<Scalar> pulse(Scalar distance, Scalar v_max) {
  const Scalar tf = detail::pulse_time("pulse", distance, v_max);
  return Profile<Scalar>({tf}, {distance > 0 ? v_max : -v_max});
}

/// The five switches of TDF ⊗ pulse as fixed-size arrays (noexcept, no
/// allocation; shared by staircase() and the real-time shaper). Assumes t_f > T2.
template <typename Scalar>
struct StaircaseSwitches {
  std::array<Scalar, 5> switch_times{};
  std::array<Scalar, 5> velocities{};
};

/// Levels are clamped to [0, 1] · v_max, so that rounding (in `float` above all)
/// can never command more than v_max or reverse the last level's sign; the level
/// after t_f + T1 is v_max · A2 (not 1 − K − A1 recomputed).
/// @param tf            pulse duration t_f
/// @param signed_v_max  v_max with the sign of the move
template <typename Scalar>
StaircaseSwitches<Scalar> staircase_switches(const TimeDelayFilter<Scalar>& filter, Scalar tf,
                                             Scalar signed_v_max) noexcept {
  const auto d = filter.delays();
  const Scalar s = signed_v_max;
  auto level = [](Scalar fraction) {  // NaN maps to 0
    return fraction > Scalar(1) ? Scalar(1) : (fraction > Scalar(0) ? fraction : Scalar(0));
  };
  return {
      {d[1], d[2], tf, tf + d[1], tf + d[2]},
      {s * level(filter.K), s * level(filter.K + filter.A1), s, s * level(Scalar(1) - filter.K), s * level(filter.A2)}};
}

/// True if the five switch times are finite and strictly increasing (false when
/// t_f is so large that t_f + T1 rounds to t_f).
template <typename Scalar>
bool switches_increasing(const StaircaseSwitches<Scalar>& sw) noexcept {
  using std::isfinite;
  Scalar previous = 0;
  for (const Scalar t : sw.switch_times) {
    if (!isfinite(t) || !(t > previous)) return false;
    previous = t;
  }
  return true;
}

/// The staircase TDF ⊗ pulse. @throws std::invalid_argument if t_f ≤ T2 (the
/// move is too short for the filter) or on invalid distance / v_max.
template <typename Scalar>
Profile<Scalar> staircase(const TimeDelayFilter<Scalar>& filter, Scalar distance, Scalar v_max) {
  const Scalar tf = detail::pulse_time("staircase", distance, v_max);
  const auto d = filter.delays();
  if (!(tf > d[2])) {
    std::ostringstream msg;
    msg.precision(6);
    msg << "staircase: pulse time t_f = |distance| / v_max = " << tf << " s must exceed the filter length T2 = " << d[2]
        << " s (2T for T = " << filter.T << " s); lengthen the move or lower v_max below " << std::abs(distance) / d[2];
    throw std::invalid_argument(msg.str());
  }
  const auto sw = staircase_switches(filter, tf, distance > 0 ? v_max : -v_max);
  if (!switches_increasing(sw)) {
    std::ostringstream msg;
    msg.precision(10);
    msg << "staircase: the switch times t_f + T1 and t_f + T2 cannot be told apart from t_f = " << tf
        << " s in this floating-point type (T = " << filter.T << " s); the move is too long for its filter";
    throw std::invalid_argument(msg.str());
  }
  return Profile<Scalar>({sw.switch_times.begin(), sw.switch_times.end()},
                         {sw.velocities.begin(), sw.velocities.end()});
}

/// One segment of a stepper schedule.
struct StepSegment {
  double start = 0;        ///< s
  double duration = 0;     ///< s
  std::int64_t steps = 0;  ///< signed step count of the segment
  double rate = 0;         ///< steps / s (signed) = steps / duration
};

/// Stepper geometry; the paper's rig: 400 steps/rev on a 40 mm/rev belt.
struct StepperGeometry {
  double steps_per_rev = 400;
  double distance_per_rev = 40;  ///< mm (or the profile's length unit)
  double steps_per_unit() const noexcept { return steps_per_rev / distance_per_rev; }
};

/// Converts a profile to per-segment step counts and rates. Steps are assigned by
/// rounding the *cumulative* position at every switch, so no step is lost: the
/// total is round(distance · steps_per_unit) and each switch is within half a step
/// of the exact profile. @throws std::invalid_argument on a non-positive geometry.
template <typename Scalar>
std::vector<StepSegment> to_step_segments(const Profile<Scalar>& profile, const StepperGeometry& geometry = {}) {
  using std::isfinite;
  if (!isfinite(geometry.steps_per_rev) || !(geometry.steps_per_rev > 0) || !isfinite(geometry.distance_per_rev) ||
      !(geometry.distance_per_rev > 0))
    throw std::invalid_argument("to_step_segments: steps_per_rev and distance_per_rev must be positive, got " +
                                std::to_string(geometry.steps_per_rev) + " and " +
                                std::to_string(geometry.distance_per_rev));
  const double per_unit = geometry.steps_per_unit();
  // Every cumulative step count must fit an int64 with room to spare (no UB in
  // llround or in the differences below).
  constexpr double max_steps = 4.0e18;
  for (std::size_t i = 0; i < profile.switch_times().size(); ++i) {
    const double steps = static_cast<double>(profile.position(profile.switch_times()[i])) * per_unit;
    if (!isfinite(steps) || std::abs(steps) > max_steps)
      throw std::invalid_argument("to_step_segments: the profile reaches " + std::to_string(steps) +
                                  " steps at switch " + std::to_string(i) + ", beyond the +-4e18 a step counter holds");
  }
  std::vector<StepSegment> out;
  out.reserve(profile.switch_times().size());
  double start = 0;
  std::int64_t done = 0;
  for (std::size_t i = 0; i < profile.switch_times().size(); ++i) {
    const double end = static_cast<double>(profile.switch_times()[i]);
    const auto target = static_cast<std::int64_t>(
        std::llround(static_cast<double>(profile.position(profile.switch_times()[i])) * per_unit));
    StepSegment seg;
    seg.start = start;
    seg.duration = end - start;
    seg.steps = target - done;
    seg.rate = static_cast<double>(seg.steps) / seg.duration;
    out.push_back(seg);
    done = target;
    start = end;
  }
  return out;
}

}  // namespace swayless
