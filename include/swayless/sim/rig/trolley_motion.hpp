#pragma once
/// @file trolley_motion.hpp
/// The trolley motions a rig (rig/pendulum_rig.hpp) can follow: a piecewise-linear
/// velocity (an acceleration-limited drive; PiecewiseLinearVelocity) and any
/// motion given as functions of time (FunctionMotion). Both model the Motion
/// concept of PendulumRig::advance_to(): position, velocity, acceleration, their
/// left limits, and the next breakpoint.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "swayless/common/validate.hpp"

namespace swayless {

/// Trolley motion with a piecewise-linear velocity: knots (t_k, v_k) with
/// non-decreasing times, the velocity linear between them, v_0 before the first
/// and v_n after the last; two knots at one time are a velocity jump (a step of
/// the staircase; the acceleration is an impulse there). This is what an
/// acceleration-limited drive executes. Position is exact (piecewise quadratic).
/// At a breakpoint, position(), velocity() and acceleration() give the value of
/// the piece that starts there (right-continuous); velocity_before() and
/// acceleration_before() the left limits. A model of the Motion concept that
/// PendulumRig::advance_to() takes.
template <typename Scalar>
class PiecewiseLinearVelocity {
 public:
  /// At rest at x = 0.
  PiecewiseLinearVelocity() : times_{Scalar(0)}, velocities_{Scalar(0)}, positions_{Scalar(0)} {}

  /// Knots (times[k], velocities[k]); x(times[0]) = x0.
  /// @throws std::invalid_argument on empty or unequal vectors, non-finite values,
  ///         decreasing times or more than two knots at one time.
  PiecewiseLinearVelocity(std::vector<Scalar> times, std::vector<Scalar> velocities, Scalar x0 = Scalar(0))
      : times_(std::move(times)), velocities_(std::move(velocities)) {
    const char* who = "PiecewiseLinearVelocity";
    if (times_.empty() || times_.size() != velocities_.size())
      throw std::invalid_argument(std::string(who) + ": need as many velocities as knot times, at least one (got " +
                                  std::to_string(times_.size()) + " times, " + std::to_string(velocities_.size()) +
                                  " velocities)");
    validate::finite(who, "x0", x0);
    for (std::size_t k = 0; k < times_.size(); ++k) {
      validate::finite(who, "knot time " + std::to_string(k), times_[k]);
      validate::finite(who, "knot velocity " + std::to_string(k), velocities_[k]);
      if (k > 0 && times_[k] < times_[k - 1])
        validate::fail(who, "knot time " + std::to_string(k),
                       "not precede knot " + std::to_string(k - 1) + " at " +
                           detail::show_number(static_cast<double>(times_[k - 1])),
                       static_cast<double>(times_[k]));
      if (k > 1 && times_[k] == times_[k - 2])
        validate::fail(who, "knot time " + std::to_string(k), "be shared by at most two knots (one jump)",
                       static_cast<double>(times_[k]));
    }
    positions_.assign(times_.size(), x0);
    for (std::size_t k = 1; k < times_.size(); ++k)
      positions_[k] =
          positions_[k - 1] + (velocities_[k - 1] + velocities_[k]) / Scalar(2) * (times_[k] - times_[k - 1]);
  }

  /// The velocity staircase `levels[k]` from `times[k]` (0 before times[0]; x = x0
  /// until then), executed by a drive of acceleration limit `acceleration`
  /// (mm/s²; 0 or ∞: an ideal drive, velocity steps): each change ramps from the
  /// current velocity toward the new level at that rate, and a change that comes
  /// before the previous ramp has ended ramps from where the drive is.
  /// @throws std::invalid_argument on unequal or empty vectors, non-finite values,
  ///         times not strictly increasing or a negative acceleration.
  static PiecewiseLinearVelocity staircase(const std::vector<Scalar>& times, const std::vector<Scalar>& levels,
                                           Scalar acceleration = Scalar(0), Scalar x0 = Scalar(0)) {
    const char* who = "PiecewiseLinearVelocity::staircase";
    if (times.empty() || times.size() != levels.size())
      throw std::invalid_argument(std::string(who) + ": need as many levels as step times, at least one (got " +
                                  std::to_string(times.size()) + " times, " + std::to_string(levels.size()) +
                                  " levels)");
    for (std::size_t k = 0; k < times.size(); ++k) {
      validate::finite(who, "step time " + std::to_string(k), times[k]);
      if (k > 0 && !(times[k] > times[k - 1]))
        validate::fail(who, "step time " + std::to_string(k), "exceed the previous one", static_cast<double>(times[k]));
    }
    PiecewiseLinearVelocity m({times.front()}, {Scalar(0)}, x0);
    for (std::size_t k = 0; k < times.size(); ++k) m.command(times[k], levels[k], acceleration);
    return m;
  }

  /// From time t on, the drive goes from its velocity just before t toward `v`:
  /// at `acceleration` (mm/s²) or, with 0 or ∞, at once (a jump). Replaces every
  /// knot at or after t.
  /// @throws std::invalid_argument on non-finite t or v, or a negative acceleration.
  void command(Scalar t, Scalar v, Scalar acceleration = Scalar(0)) {
    using std::abs;
    using std::isfinite;
    const char* who = "PiecewiseLinearVelocity::command";
    validate::finite(who, "time", t);
    validate::finite(who, "velocity", v);
    if (!(acceleration >= Scalar(0))) validate::fail(who, "acceleration", "be >= 0", static_cast<double>(acceleration));
    const Scalar u = velocity_before(t), x = position(t);
    const std::size_t keep =
        static_cast<std::size_t>(std::lower_bound(times_.begin(), times_.end(), t) - times_.begin());
    times_.resize(keep);
    velocities_.resize(keep);
    positions_.resize(keep);
    push(t, u, x);
    if (v == u) return;
    if (acceleration > Scalar(0) && isfinite(acceleration)) {
      const Scalar d = abs(v - u) / acceleration;
      push(t + d, v, x + (u + v) / Scalar(2) * d);
    } else {
      push(t, v, x);
    }
  }

  /// Drops the knots no longer needed from time t on (keeps the one at or before
  /// t): bounds the memory of a long closed-loop run. Values before t are then
  /// extrapolated and no longer the original ones.
  void forget_before(Scalar t) noexcept {
    const auto it = std::upper_bound(times_.begin(), times_.end(), t);
    const std::ptrdiff_t j = (it - times_.begin()) - 1;
    if (j <= 0) return;
    times_.erase(times_.begin(), times_.begin() + j);
    velocities_.erase(velocities_.begin(), velocities_.begin() + j);
    positions_.erase(positions_.begin(), positions_.begin() + j);
  }

  Scalar position(Scalar t) const noexcept {
    const std::ptrdiff_t j = at_or_before(t);
    if (j < 0) return positions_.front() + velocities_.front() * (t - times_.front());
    const std::size_t k = static_cast<std::size_t>(j);
    const Scalar dt = t - times_[k];
    if (k + 1 == times_.size()) return positions_[k] + velocities_[k] * dt;
    return positions_[k] + velocities_[k] * dt + slope(k) * dt * dt / Scalar(2);
  }
  Scalar velocity(Scalar t) const noexcept { return velocity_on(at_or_before(t), t); }
  Scalar acceleration(Scalar t) const noexcept { return slope_on(at_or_before(t)); }
  /// Left limits at t (the value of the piece that ends at t).
  Scalar velocity_before(Scalar t) const noexcept { return velocity_on(before(t), t); }
  Scalar acceleration_before(Scalar t) const noexcept { return slope_on(before(t)); }
  /// The first knot time after t (strictly), or +∞.
  Scalar next_breakpoint(Scalar t) const noexcept {
    const auto it = std::upper_bound(times_.begin(), times_.end(), t);
    return it == times_.end() ? std::numeric_limits<Scalar>::infinity() : *it;
  }

  const std::vector<Scalar>& times() const noexcept { return times_; }
  const std::vector<Scalar>& velocities() const noexcept { return velocities_; }

 private:
  void push(Scalar t, Scalar v, Scalar x) {
    times_.push_back(t);
    velocities_.push_back(v);
    positions_.push_back(x);
  }
  /// index of the last knot with time ≤ t (−1: none)
  std::ptrdiff_t at_or_before(Scalar t) const noexcept {
    return (std::upper_bound(times_.begin(), times_.end(), t) - times_.begin()) - 1;
  }
  /// index of the last knot with time < t (−1: none)
  std::ptrdiff_t before(Scalar t) const noexcept {
    return (std::lower_bound(times_.begin(), times_.end(), t) - times_.begin()) - 1;
  }
  Scalar slope(std::size_t k) const noexcept {
    return (velocities_[k + 1] - velocities_[k]) / (times_[k + 1] - times_[k]);
  }
  // on the piece that starts at knot j (its end after t, or the last knot)
  Scalar velocity_on(std::ptrdiff_t j, Scalar t) const noexcept {
    if (j < 0) return velocities_.front();
    const std::size_t k = static_cast<std::size_t>(j);
    if (k + 1 == times_.size()) return velocities_[k];
    if (t == times_[k + 1]) return velocities_[k + 1];  // a left limit at the knot: its value, unrounded
    return velocities_[k] + slope(k) * (t - times_[k]);
  }
  Scalar slope_on(std::ptrdiff_t j) const noexcept {
    if (j < 0 || static_cast<std::size_t>(j) + 1 == times_.size()) return Scalar(0);
    return slope(static_cast<std::size_t>(j));
  }

  std::vector<Scalar> times_, velocities_, positions_;
};

/// Trolley motion given as functions of time, smooth between sorted
/// `breakpoints` (where the acceleration or the velocity may jump). The functions
/// must be right-continuous at a breakpoint; the left limits are taken one ulp
/// before it. A model of the Motion concept of PendulumRig::advance_to().
template <typename Scalar>
class FunctionMotion {
 public:
  using Function = std::function<Scalar(Scalar)>;
  /// @throws std::invalid_argument on an empty function or unsorted or non-finite breakpoints.
  FunctionMotion(Function position, Function velocity, Function acceleration, std::vector<Scalar> breakpoints = {})
      : x_(std::move(position)), v_(std::move(velocity)), a_(std::move(acceleration)), bp_(std::move(breakpoints)) {
    const char* who = "FunctionMotion";
    if (!x_ || !v_ || !a_)
      throw std::invalid_argument(std::string(who) + ": position, velocity and acceleration must all be given");
    for (std::size_t k = 0; k < bp_.size(); ++k) {
      validate::finite(who, "breakpoint " + std::to_string(k), bp_[k]);
      if (k > 0 && !(bp_[k] > bp_[k - 1]))
        validate::fail(who, "breakpoint " + std::to_string(k), "exceed the previous one", static_cast<double>(bp_[k]));
    }
  }
  Scalar position(Scalar t) const { return x_(t); }
  Scalar velocity(Scalar t) const { return v_(t); }
  Scalar acceleration(Scalar t) const { return a_(t); }
  Scalar velocity_before(Scalar t) const { return v_(prev(t)); }
  Scalar acceleration_before(Scalar t) const { return a_(prev(t)); }
  Scalar next_breakpoint(Scalar t) const noexcept {
    const auto it = std::upper_bound(bp_.begin(), bp_.end(), t);
    return it == bp_.end() ? std::numeric_limits<Scalar>::infinity() : *it;
  }

 private:
  static Scalar prev(Scalar t) noexcept { return std::nextafter(t, -std::numeric_limits<Scalar>::infinity()); }
  Function x_, v_, a_;
  std::vector<Scalar> bp_;
};

}  // namespace swayless
