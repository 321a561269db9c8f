#pragma once
/// @file ramped_profile.hpp
/// The staircase (profile.hpp) as a drive with an acceleration limit executes it
/// exactly: every velocity change becomes a linear ramp of one common duration τ.
///
/// The ramped velocity is the staircase convolved with a unit-area boxcar of length τ,
///   v_τ(t) = (1/τ) ∫_{t−τ}^{t} v(u) du,   V_τ(s) = V(s) · (1 − e^{−sτ}) / (sτ),
/// so every zero of the staircase's transform stays: for the TDF staircase
/// v(s) = v_max G(s) (1 − e^{−s t_f}) (paper eq. 2 applied to the pulse), G's zeros
/// at the mode's poles (eqs. 6, 8) still cancel the swing. The displacement is the
/// staircase's (the boxcar has unit area) and the move takes τ longer. Where two
/// switches are closer than τ the ramps overlap; the convolution handles that
/// exactly (more breakpoints, the velocity is still piecewise linear and continuous).
///
///   acceleration  a_τ(t) = (v(t) − v(t−τ)) / τ           piecewise constant
///   position      x_τ(t) = (1/τ) ∫_{t−τ}^{t} x(u) du      piecewise quadratic
///
/// A drive that makes the first velocity change (the step from rest) over its
/// own, shorter ramp τ0 (the real-time shaper ramps its first step K·v_max over
/// K·v_max / a_max, shaper.hpp) is the same with that change's ramp replaced:
///   v(t) = v_τ(t) + Δv0 (ρ_{τ0}(t − s0) − ρ_τ(t − s0)),   ρ_τ(s) = min(max(s/τ, 0), 1),
/// which moves the displacement by Δv0 (τ − τ0)/2 (each ramp of duration τ_k
/// displaces as its step delayed by τ_k/2) and changes the transform of that
/// change by B0(s)/B(s), B_τ(s) = (1 − e^{−sτ})/(sτ): the zeros are no longer the
/// staircase's, the staircase has to be designed for it (swing_cancellation.hpp).
///
/// The free functions take the staircase as arrays (the real-time shaper keeps
/// its schedule in std::array) and are noexcept and allocation-free; with
/// ramp_time = 0 they return the staircase's own v(t), x(t) (the same arithmetic
/// as Profile, bit for bit), so one code path serves the ideal and the ramping drive.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <utility>
#include <vector>

#include "swayless/common/validate.hpp"
#include "swayless/design/profile.hpp"

namespace swayless {

namespace detail {

/// Profile::velocity on arrays (the same arithmetic).
template <typename Scalar>
Scalar staircase_velocity(const Scalar* switch_times, const Scalar* velocities, std::size_t n, Scalar t) noexcept {
  if (!(t >= Scalar(0))) return Scalar(0);
  for (std::size_t i = 0; i < n; ++i)
    if (t < switch_times[i]) return velocities[i];
  return Scalar(0);
}

/// Profile::position on arrays (the same arithmetic, so the same bits).
template <typename Scalar>
Scalar staircase_position(const Scalar* switch_times, const Scalar* velocities, std::size_t n, Scalar t) noexcept {
  if (!(t > Scalar(0))) return Scalar(0);
  Scalar x = 0, start = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Scalar end = switch_times[i];
    if (t <= end) return x + velocities[i] * (t - start);
    x += velocities[i] * (end - start);
    start = end;
  }
  return x;
}

/// ρ_τ(s): the share of a velocity change made s after it starts over a ramp of τ.
template <typename Scalar>
Scalar ramp_share(Scalar s, Scalar ramp_time) noexcept {
  if (!(s > Scalar(0))) return Scalar(0);
  if (!(s < ramp_time)) return Scalar(1);
  return s / ramp_time;
}

/// ∫_0^s ρ_τ: the displacement per unit velocity change s after it starts.
template <typename Scalar>
Scalar ramp_travel(Scalar s, Scalar ramp_time) noexcept {
  if (!(s > Scalar(0))) return Scalar(0);
  if (!(s < ramp_time)) return s - ramp_time / Scalar(2);
  return s * s / (Scalar(2) * ramp_time);
}

}  // namespace detail

/// v_τ(t): the staircase (velocities[i] held until switch_times[i], zero before
/// t = 0 and after the last switch) convolved with a boxcar of length ramp_time.
/// Exact: the mean of the levels over [t − τ, t], clamped to the levels it
/// averages, so it never leaves [min, max] of the staircase (nor 0 if the window
/// reaches outside the move): never above v_max, never of the wrong sign.
/// ramp_time ≤ 0 (or NaN) gives the staircase itself.
template <typename Scalar>
Scalar ramped_velocity(const Scalar* switch_times, const Scalar* velocities, std::size_t n, Scalar ramp_time,
                       Scalar t) noexcept {
  if (!(ramp_time > Scalar(0))) return detail::staircase_velocity(switch_times, velocities, n, t);
  if (n == 0 || !(t > Scalar(0)) || !(t < switch_times[n - 1] + ramp_time)) return Scalar(0);
  const Scalar t0 = t - ramp_time;
  Scalar sum = 0, lo = 0, hi = 0;
  bool any = t0 < Scalar(0) || t > switch_times[n - 1];  // the window sees the zero level
  Scalar start = 0;
  for (std::size_t i = 0; i < n && start < t; ++i) {
    const Scalar end = switch_times[i];
    const Scalar a = t0 > start ? t0 : start;
    const Scalar b = t < end ? t : end;
    if (b > a) {
      sum += velocities[i] * (b - a);
      if (!any) {
        lo = hi = velocities[i];
        any = true;
      } else {
        lo = std::min(lo, velocities[i]);
        hi = std::max(hi, velocities[i]);
      }
    }
    start = end;
  }
  const Scalar v = sum / ramp_time;
  return v < lo ? lo : (v > hi ? hi : v);
}

/// a_τ(t) = (v(t) − v(t − τ)) / τ, the right limit at breakpoints (up to the
/// rounding of t − τ). ramp_time ≤ 0 gives 0 (the staircase's acceleration
/// away from its switches).
template <typename Scalar>
Scalar ramped_acceleration(const Scalar* switch_times, const Scalar* velocities, std::size_t n, Scalar ramp_time,
                           Scalar t) noexcept {
  if (!(ramp_time > Scalar(0))) return Scalar(0);
  return (detail::staircase_velocity(switch_times, velocities, n, t) -
          detail::staircase_velocity(switch_times, velocities, n, t - ramp_time)) /
         ramp_time;
}

/// x_τ(t) = ∫_0^t v_τ, exact: x(t − τ) + (1/τ) ∫_{t−τ}^{t} (x(u) − x(t − τ)) du with
/// x the staircase's position, the integral summed piece by piece (each piece of
/// x is linear). From t = last switch + τ on it is the staircase's total
/// displacement, the same bits as Profile::distance(). ramp_time ≤ 0 (or NaN)
/// gives the staircase's x(t).
template <typename Scalar>
Scalar ramped_position(const Scalar* switch_times, const Scalar* velocities, std::size_t n, Scalar ramp_time,
                       Scalar t) noexcept {
  if (!(ramp_time > Scalar(0))) return detail::staircase_position(switch_times, velocities, n, t);
  if (n == 0 || !(t > Scalar(0))) return Scalar(0);
  const Scalar last = switch_times[n - 1];
  if (!(t < last + ramp_time)) return detail::staircase_position(switch_times, velocities, n, last);
  const Scalar t0 = t - ramp_time;
  const Scalar base = detail::staircase_position(switch_times, velocities, n, t0);
  Scalar excess = 0;  // ∫_{t0}^{t} (x(u) − x(t0)) du
  Scalar rise = 0;    // x(u) − x(t0) at the start of the current piece
  Scalar start = 0;
  for (std::size_t i = 0; i < n && start < t; ++i) {
    const Scalar end = switch_times[i];
    const Scalar a = t0 > start ? t0 : start;
    const Scalar b = t < end ? t : end;
    if (b > a) {
      const Scalar len = b - a;
      excess += len * (rise + velocities[i] * len / Scalar(2));
      rise += velocities[i] * len;
    }
    start = end;
  }
  if (t > last) excess += rise * (t - (t0 > last ? t0 : last));  // at rest after the last switch
  return base + excess / ramp_time;
}

/// The shortest common ramp time τ with which the ramped staircase never exceeds
/// the acceleration limit: the smallest τ > 0 with |v(t) − v(t − τ)| ≤ a_max τ for
/// all t. If max |Δv| / a_max over the velocity changes (from 0 at t = 0 and to 0
/// at the end included) is no longer than the shortest level, that is τ and the
/// ramps do not overlap. Otherwise the window [t − τ, t] can span more than one
/// change: τ is longer where two changes of one sign add up (for the TDF
/// staircase with levels K, K+A1, 1 (times v_max): A1 v_max / a_max while that is
/// ≤ T, else (1 − K) v_max / a_max while that is ≤ 2T, else v_max / a_max), and
/// can be shorter where the window averages out a level briefer than τ.
/// Exact up to rounding: the ramped profile's |a_τ| ≤ a_max (1 + 4ε).
/// O(n⁴) in the worst case (n + 2 levels, counting the rest before and after),
/// about 80 ns for the five-switch staircase; no allocation.
/// @return 0 for an all-zero staircase; NaN unless max_acceleration > 0 and finite.
template <typename Scalar>
Scalar required_ramp_time(const Scalar* switch_times, const Scalar* velocities, std::size_t n,
                          Scalar max_acceleration) noexcept {
  using std::isfinite;
  if (!isfinite(max_acceleration) || !(max_acceleration > Scalar(0))) return std::numeric_limits<Scalar>::quiet_NaN();
  const Scalar inf = std::numeric_limits<Scalar>::infinity();
  // Level k = 0 … n+1: k = 0 is the rest before t = 0, k = n+1 the rest after the last switch.
  auto level = [&](std::size_t k) { return (k == 0 || k == n + 1) ? Scalar(0) : velocities[k - 1]; };
  auto begins = [&](std::size_t k) { return k == 0 ? -inf : (k == 1 ? Scalar(0) : switch_times[k - 2]); };
  auto ends = [&](std::size_t k) { return k == 0 ? Scalar(0) : (k == n + 1 ? inf : switch_times[k - 1]); };
  // t − τ on level i and t on level j > i happen together for τ in the open interval
  // (begins(j) − ends(i), ends(j) − begins(i)); there |v_j − v_i| ≤ a_max τ must hold,
  // so τ is forbidden in (begins(j) − ends(i), min(ends(j) − begins(i), |v_j − v_i| / a_max)).
  // The answer is the smallest τ > 0 outside every forbidden interval: sweep.
  Scalar tau = 0;
  for (bool moved = true; moved;) {
    moved = false;
    for (std::size_t i = 0; i + 1 < n + 2; ++i)
      for (std::size_t j = i + 1; j < n + 2; ++j) {
        const Scalar step = std::abs(level(j) - level(i));
        if (!(step > Scalar(0))) continue;
        const Scalar lo = begins(j) - ends(i);
        const Scalar hi = std::min(ends(j) - begins(i), step / max_acceleration);
        const bool covers = (tau == Scalar(0) ? lo <= tau : lo < tau) && tau < hi;
        if (covers) {
          tau = hi;
          moved = true;
        }
      }
  }
  return tau;
}

/// The staircase `steps` with every velocity change spread over one ramp time τ
/// (the staircase convolved with a unit-area boxcar of length τ, see the file's
/// comment), or with the first change (the step from rest) over its own
/// first_ramp_time τ0 and every later one over τ. What a drive with
/// acceleration limit a_max executes exactly when τ ≥ ramp_time_for(steps, a_max)
/// (and, with a first ramp of its own, its |Δv0| / τ0 ≤ a_max with the later
/// changes starting after it ends; velocity_at() of the real-time shaper is one).
template <typename Scalar>
class RampedProfile {
 public:
  /// @throws std::invalid_argument unless ramp_time is positive and finite and
  ///         long enough to lengthen the move in this floating-point type.
  RampedProfile(Profile<Scalar> steps, Scalar ramp_time) : RampedProfile(std::move(steps), ramp_time, ramp_time) {}

  /// The first velocity change (the first switch where the velocity leaves 0)
  /// over first_ramp_time, every later one over ramp_time.
  /// @throws std::invalid_argument unless both are positive and finite and
  ///         ramp_time is long enough to lengthen the move in this floating-point type.
  RampedProfile(Profile<Scalar> steps, Scalar ramp_time, Scalar first_ramp_time)
      : steps_(std::move(steps)), ramp_time_(ramp_time), first_ramp_time_(first_ramp_time) {
    validate::positive("RampedProfile", "ramp_time", ramp_time_);
    validate::positive("RampedProfile", "first_ramp_time", first_ramp_time_);
    duration_ = steps_.duration() + ramp_time_;
    using std::isfinite;
    if (!isfinite(duration_) || !(duration_ > steps_.duration()))
      validate::fail("RampedProfile", "ramp_time",
                     "lengthen the move (last switch " + detail::show_number(static_cast<double>(steps_.duration())) +
                         " s) in this floating-point type",
                     static_cast<double>(ramp_time_));
    // The velocity bends where a velocity change starts (s_k) and where it ends (s_k + τ).
    const auto& st = steps_.switch_times();
    const auto& v = steps_.velocities();
    const std::size_t n = st.size();
    breakpoints_ = {Scalar(0), duration_};
    bool first = true;
    for (std::size_t k = 0; k <= n; ++k) {
      const Scalar at = k == 0 ? Scalar(0) : st[k - 1];
      const Scalar before = k == 0 ? Scalar(0) : v[k - 1];
      const Scalar after = k == n ? Scalar(0) : v[k];
      if (after != before) {
        breakpoints_.push_back(at);
        breakpoints_.push_back(at + ramp_time_);
        if (first && first_ramp_time_ != ramp_time_) {
          first_change_ = after - before;
          first_change_time_ = at;
          breakpoints_.push_back(at + first_ramp_time_);
          if (at + first_ramp_time_ > duration_) duration_ = at + first_ramp_time_;
        }
        first = false;
      }
    }
    std::sort(breakpoints_.begin(), breakpoints_.end());
    breakpoints_.erase(std::unique(breakpoints_.begin(), breakpoints_.end()), breakpoints_.end());
    breakpoint_velocities_.reserve(breakpoints_.size());
    for (const Scalar b : breakpoints_) breakpoint_velocities_.push_back(velocity(b));
  }

  /// The ramp time a drive with acceleration limit max_acceleration (> 0) needs
  /// for this staircase: max |Δv| / a_max (the first step from 0 and the last to 0
  /// included) when the ramps do not overlap, else the shortest τ that keeps
  /// |a_τ| ≤ a_max (see required_ramp_time()). 0 for an all-zero staircase.
  /// @throws std::invalid_argument unless max_acceleration is positive and finite.
  static Scalar ramp_time_for(const Profile<Scalar>& steps, Scalar max_acceleration) {
    validate::positive("RampedProfile::ramp_time_for", "max_acceleration", max_acceleration);
    return required_ramp_time(steps.switch_times().data(), steps.velocities().data(), steps.switch_times().size(),
                              max_acceleration);
  }

  /// v_τ(t), exact, piecewise linear and continuous (ramped_velocity()). With a
  /// first ramp of its own: that plus Δv0 (ρ_{τ0} − ρ_τ)(t − s0), the changes
  /// superposed each over its own ramp (file comment), which stays within the
  /// staircase's levels and 0 when no later change starts before the first ramp
  /// ends (as the real-time shaper schedules them) but need not otherwise.
  Scalar velocity(Scalar t) const noexcept {
    const Scalar v = ramped_velocity(steps_.switch_times().data(), steps_.velocities().data(), size(), ramp_time_, t);
    if (first_change_ == Scalar(0)) return v;
    const Scalar s = t - first_change_time_;
    return v + first_change_ * (detail::ramp_share(s, first_ramp_time_) - detail::ramp_share(s, ramp_time_));
  }
  /// a_τ(t) = (v(t) − v(t − τ)) / τ (plus Δv0/τ0 on the first ramp and less
  /// Δv0/τ on the span its common ramp would take), piecewise constant (the right
  /// limit at breakpoints).
  Scalar acceleration(Scalar t) const noexcept {
    const Scalar a =
        ramped_acceleration(steps_.switch_times().data(), steps_.velocities().data(), size(), ramp_time_, t);
    if (first_change_ == Scalar(0)) return a;
    const Scalar s = t - first_change_time_;
    const auto on = [&](Scalar tau) { return s >= Scalar(0) && s < tau ? first_change_ / tau : Scalar(0); };
    return a + on(first_ramp_time_) - on(ramp_time_);
  }
  /// x_τ(t) = ∫_0^t v_τ, exact, piecewise quadratic (ramped_position()).
  Scalar position(Scalar t) const noexcept {
    const Scalar x = ramped_position(steps_.switch_times().data(), steps_.velocities().data(), size(), ramp_time_, t);
    if (first_change_ == Scalar(0)) return x;
    const Scalar s = t - first_change_time_;
    return x + first_change_ * (detail::ramp_travel(s, first_ramp_time_) - detail::ramp_travel(s, ramp_time_));
  }
  /// Total displacement: exactly (the same bits as) steps().distance(), which is
  /// Σ v_i (t_i − t_{i−1}) summed in order (relative rounding ≲ 2n ε Σ|v_i| (t_i − t_{i−1}) / |distance|);
  /// with a first ramp of its own, that plus Δv0 (τ − τ0) / 2.
  Scalar distance() const noexcept {
    if (first_change_ == Scalar(0)) return steps_.distance();
    return steps_.distance() + first_change_ * (ramp_time_ - first_ramp_time_) / Scalar(2);
  }
  /// steps().duration() + ramp_time() (or the first ramp's end if that is later):
  /// the velocity is zero from here on.
  Scalar duration() const noexcept { return duration_; }
  /// τ of every velocity change (after the first, if that has its own).
  Scalar ramp_time() const noexcept { return ramp_time_; }
  /// τ0 of the first velocity change (ramp_time() unless given apart).
  Scalar first_ramp_time() const noexcept { return first_ramp_time_; }
  const Profile<Scalar>& steps() const noexcept { return steps_; }
  /// The times where the velocity may bend (strictly increasing): 0, the duration,
  /// and s_k, s_k + τ for every velocity change s_k (and s_0 + τ0 with a first
  /// ramp of its own); the velocity is linear between
  /// consecutive ones and zero outside [0, duration()].
  const std::vector<Scalar>& breakpoints() const noexcept { return breakpoints_; }
  /// velocity() at each of breakpoints().
  const std::vector<Scalar>& breakpoint_velocities() const noexcept { return breakpoint_velocities_; }

 private:
  std::size_t size() const noexcept { return steps_.switch_times().size(); }

  Profile<Scalar> steps_;
  Scalar ramp_time_;
  Scalar first_ramp_time_;
  Scalar first_change_ = 0;       ///< Δv0 when the first change has a ramp of its own (else 0)
  Scalar first_change_time_ = 0;  ///< s_0
  Scalar duration_ = 0;
  std::vector<Scalar> breakpoints_;
  std::vector<Scalar> breakpoint_velocities_;
};

}  // namespace swayless
