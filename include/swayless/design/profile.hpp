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
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "swayless/common/validate.hpp"
#include "swayless/design/tdf.hpp"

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
      SWAYLESS_THROW(std::invalid_argument, "Profile: need as many velocities as switch times (got " +
                                                std::to_string(switch_times_.size()) + " switch times, " +
                                                std::to_string(velocities_.size()) + " velocities)");
    Scalar previous = 0;
    for (std::size_t i = 0; i < switch_times_.size(); ++i) {
      if (!isfinite(switch_times_[i]) || !(switch_times_[i] > previous))
        SWAYLESS_THROW(std::invalid_argument,
                       "Profile: switch times must be finite and strictly increasing from > 0; switch " +
                           std::to_string(i) + " is " + detail::show_number(static_cast<double>(switch_times_[i])));
      if (!isfinite(velocities_[i]))
        SWAYLESS_THROW(std::invalid_argument, "Profile: velocity " + std::to_string(i) + " is not finite");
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

/// The unshaped pulse: v_max (signed as `distance`) for t_f = |distance| / v_max.
template <typename Scalar>
Profile<Scalar> pulse(Scalar distance, Scalar v_max) {
  const Scalar tf = validate::move_time("pulse", distance, v_max);
  return Profile<Scalar>({tf}, {distance > 0 ? v_max : -v_max});
}

/// The five switches of TDF ⊗ pulse as fixed-size arrays (noexcept, no
/// allocation; shared by staircase() and the real-time shaper). Assumes t_f > T1:
/// for T1 < t_f ≤ T2 (a move shorter than the filter, a long period) the pulse's
/// end comes before the filter's last impulse, and the same five changes, in
/// time order, give the levels K, K + A1, A1, 1 − K, A2.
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
  if (!(tf > d[2]))
    return {{d[1], tf, d[2], tf + d[1], tf + d[2]},
            {s * level(filter.K), s * level(filter.K + filter.A1), s * level(filter.A1),
             s * level(Scalar(1) - filter.K), s * level(filter.A2)}};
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
  const Scalar tf = validate::move_time("staircase", distance, v_max);
  const auto d = filter.delays();
  if (!(tf > d[2])) {
    std::ostringstream msg;
    msg.precision(6);
    msg << "staircase: pulse time t_f = |distance| / v_max = " << tf << " s must exceed the filter length T2 = " << d[2]
        << " s (2T for T = " << filter.T << " s); lengthen the move or lower v_max below " << std::abs(distance) / d[2];
    SWAYLESS_THROW(std::invalid_argument, msg.str());
  }
  const auto sw = staircase_switches(filter, tf, distance > 0 ? v_max : -v_max);
  if (!switches_increasing(sw)) {
    std::ostringstream msg;
    msg.precision(10);
    msg << "staircase: the switch times t_f + T1 and t_f + T2 cannot be told apart from t_f = " << tf
        << " s in this floating-point type (T = " << filter.T << " s); the move is too long for its filter";
    SWAYLESS_THROW(std::invalid_argument, msg.str());
  }
  return Profile<Scalar>({sw.switch_times.begin(), sw.switch_times.end()},
                         {sw.velocities.begin(), sw.velocities.end()});
}

}  // namespace swayless
