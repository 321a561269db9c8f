#pragma once
/// @file stepper_schedule.hpp
/// A velocity profile (profile.hpp, ramped_profile.hpp) as a stepper drive
/// executes it: whole steps per segment at a constant rate, with no step lost to
/// rounding.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "swayless/common/validate.hpp"
#include "swayless/design/profile.hpp"
#include "swayless/design/ramped_profile.hpp"

namespace swayless {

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

namespace validate {
/// steps_per_rev and distance_per_rev positive and finite, and so their ratio
/// (steps per length unit). The one rule of every stepper conversion.
inline void stepper_geometry(const char* who, const StepperGeometry& geometry) {
  positive(who, "steps_per_rev", geometry.steps_per_rev);
  positive(who, "distance_per_rev", geometry.distance_per_rev);
  positive(who, "steps_per_rev / distance_per_rev", geometry.steps_per_unit());
}
}  // namespace validate

namespace detail {
/// Every cumulative step count must fit an int64 with room to spare (no UB in
/// llround or in the differences of consecutive counts).
inline void check_step_count(double steps, const std::string& where) {
  using std::isfinite;
  constexpr double max_steps = 4.0e18;
  if (!isfinite(steps) || std::abs(steps) > max_steps)
    SWAYLESS_THROW(std::invalid_argument, "to_step_segments: the profile reaches " + detail::show_number(steps) +
                                              " steps " + where + ", beyond the +-4e18 a step counter holds");
}
}  // namespace detail

namespace detail {
/// Appends the segment from `start` to `end` that brings the cumulative step
/// count from `done` to `target` (rounded from the exact position, so no step is
/// lost), and moves `start` and `done` on to its end.
inline void append_segment(std::vector<StepSegment>& out, double& start, double end, std::int64_t target,
                           std::int64_t& done) {
  StepSegment seg;
  seg.start = start;
  seg.duration = end - start;
  seg.steps = target - done;
  seg.rate = static_cast<double>(seg.steps) / seg.duration;
  out.push_back(seg);
  done = target;
  start = end;
}
}  // namespace detail

/// Converts a profile to per-segment step counts and rates. Steps are assigned by
/// rounding the *cumulative* position at every switch, so no step is lost: the
/// total is round(distance · steps_per_unit) and each switch is within half a step
/// of the exact profile. @throws std::invalid_argument on a non-positive geometry.
template <typename Scalar>
std::vector<StepSegment> to_step_segments(const Profile<Scalar>& profile, const StepperGeometry& geometry = {}) {
  validate::stepper_geometry("to_step_segments", geometry);
  const double per_unit = geometry.steps_per_unit();
  for (std::size_t i = 0; i < profile.switch_times().size(); ++i)
    detail::check_step_count(static_cast<double>(profile.position(profile.switch_times()[i])) * per_unit,
                             "at switch " + std::to_string(i));
  std::vector<StepSegment> out;
  out.reserve(profile.switch_times().size());
  double start = 0;
  std::int64_t done = 0;
  for (std::size_t i = 0; i < profile.switch_times().size(); ++i) {
    const double end = static_cast<double>(profile.switch_times()[i]);
    const auto target = static_cast<std::int64_t>(
        std::llround(static_cast<double>(profile.position(profile.switch_times()[i])) * per_unit));
    detail::append_segment(out, start, end, target, done);
  }
  return out;
}

/// How to_step_segments() cuts the ramps of a RampedProfile into constant-rate segments.
struct RampSegmentation {
  /// Largest change of the exact step rate within one segment, steps/s (> 0).
  /// The default cuts the paper's rig's 120 mm/s step (1200 steps/s) into 4
  /// segments.
  double max_rate_change = 300;
  /// Shortest segment, s (> 0): a breakpoint closer than this to the previous
  /// segment boundary is not one, and no ramp is cut finer than this.
  double min_duration = 1e-3;
  /// Longest segment of a ramp, s (> 0, may be infinite; min_duration wins over
  /// it). A ramp cut into segments of duration δ drives the pendulum with a
  /// velocity sawtooth of zero mean per segment, whose residual swing grows as
  /// ωn δ² |Δv| / 12 per ramp: on the rig (ωn = 4.34 rad/s, 240 mm/s,
  /// 10 steps/mm) the default leaves 0.03 to 0.1 mm at 100 to 2000 mm/s², about
  /// one step, against 3.3 mm at 200 mm/s² with no cap. Levels are one segment
  /// whatever their length.
  double max_duration = 0.05;
};

/// A ramped profile as constant-rate segments: each linear piece of the velocity
/// (between consecutive RampedProfile::breakpoints()) is cut into m equal segments,
/// m = ceil(steps_per_unit · max|a| · length / max_rate_change) or, on a ramp,
/// ceil(length / max_duration) if that is more; at most length / min_duration
/// (and at least 1: a level is one segment). Steps are
/// assigned by rounding the exact cumulative position at every segment end, so
///  - no step is lost: the total is round(distance · steps_per_unit);
///  - every segment end is within half a step of the exact profile;
///  - a segment's rate (steps / duration δ) is its mean exact rate ± 1/δ, so at
///    every instant t of it |rate − steps_per_unit · v(t)| < W/2 + 1/δ where the
///    velocity is linear on it (W + 1/δ in general), W being the exact rate's
///    change over the segment: W ≤ max_rate_change and δ ≤ max_duration on a ramp
///    (both up to a relative 1e-12), except on ramps cut no finer than
///    min_duration (then δ < 2 min_duration and W ≤ steps_per_unit · max|a| · δ).
/// @throws std::invalid_argument on a non-positive geometry or option, a profile
///         beyond the step counter, or more than 10⁷ segments.
template <typename Scalar>
std::vector<StepSegment> to_step_segments(const RampedProfile<Scalar>& profile, const StepperGeometry& geometry = {},
                                          const RampSegmentation& options = {}) {
  const char* who = "to_step_segments";
  validate::stepper_geometry(who, geometry);
  validate::positive(who, "max_rate_change", options.max_rate_change);
  validate::positive(who, "min_duration", options.min_duration);
  if (!(options.max_duration > 0)) validate::fail(who, "max_duration", "be positive", options.max_duration);
  const double per_unit = geometry.steps_per_unit();
  {  // |x_τ(t)| ≤ Σ |v_i| (t_i − t_{i−1}) at every t
    const auto& st = profile.steps().switch_times();
    const auto& v = profile.steps().velocities();
    double travel = 0, start = 0;
    for (std::size_t i = 0; i < st.size(); ++i) {
      travel += std::abs(static_cast<double>(v[i])) * (static_cast<double>(st[i]) - start);
      start = static_cast<double>(st[i]);
    }
    detail::check_step_count(travel * per_unit, "in its total travel");
  }
  const auto& bp = profile.breakpoints();
  const auto& bv = profile.breakpoint_velocities();
  const std::size_t last = bp.size() - 1;  // bp[0] = 0, bp[last] = duration
  // Segment boundaries: the breakpoints at least min_duration apart (the end always).
  std::vector<std::size_t> kept{0};
  for (std::size_t k = 1; k < last; ++k)
    if (static_cast<double>(bp[k] - bp[kept.back()]) >= options.min_duration) kept.push_back(k);
  if (kept.size() > 1 && static_cast<double>(bp[last] - bp[kept.back()]) < options.min_duration)
    kept.back() = last;
  else
    kept.push_back(last);
  // Cuts per piece.
  std::vector<std::size_t> cuts(kept.size() - 1);
  double total = 0;
  for (std::size_t p = 0; p + 1 < kept.size(); ++p) {
    const double length = static_cast<double>(bp[kept[p + 1]] - bp[kept[p]]);
    double change = std::abs(static_cast<double>(bv[kept[p + 1]] - bv[kept[p]]));  // linear: its velocity change
    if (kept[p + 1] > kept[p] + 1) {  // merged breakpoints: max |a| times the length
      double slope = 0;
      for (std::size_t k = kept[p]; k < kept[p + 1]; ++k)
        slope =
            std::max(slope, std::abs(static_cast<double>(bv[k + 1] - bv[k])) / static_cast<double>(bp[k + 1] - bp[k]));
      change = slope * length;
    }
    // ceil, forgiving the rounding of a ratio that is a whole number (0.15 / 0.05 = 3.0000000000000004)
    auto cuts_for = [](double ratio) { return std::ceil(ratio * (1 - 1e-12)); };
    const double by_rate = cuts_for(per_unit * change / options.max_rate_change);
    const double by_duration = change > 0 ? cuts_for(length / options.max_duration) : 1.0;
    const double by_length = std::floor(length / options.min_duration);
    const double m = std::max(1.0, std::min(std::max(by_rate, by_duration), by_length));
    total += m;
    if (!(total <= 1e7))
      SWAYLESS_THROW(std::invalid_argument,
                     "to_step_segments: the ramps need more than 1e7 segments at max_rate_change = " +
                         detail::show_number(options.max_rate_change) +
                         " steps/s and min_duration = " + detail::show_number(options.min_duration) + " s");
    cuts[p] = static_cast<std::size_t>(m);
  }
  std::vector<StepSegment> out;
  out.reserve(static_cast<std::size_t>(total));
  double start = 0;
  std::int64_t done = 0;
  for (std::size_t p = 0; p + 1 < kept.size(); ++p) {
    const Scalar from = bp[kept[p]], to = bp[kept[p + 1]];
    for (std::size_t j = 1; j <= cuts[p]; ++j) {
      const Scalar end_time =
          j == cuts[p] ? to : from + (to - from) * static_cast<Scalar>(j) / static_cast<Scalar>(cuts[p]);
      const double end = static_cast<double>(end_time);
      const auto target =
          static_cast<std::int64_t>(std::llround(static_cast<double>(profile.position(end_time)) * per_unit));
      detail::append_segment(out, start, end, target, done);
    }
  }
  return out;
}

}  // namespace swayless
