#pragma once
/// @file lock_design.hpp
/// The rest of the move as the shaper designs it at the lock, from the locked
/// estimate (ωn, ζ): the time-delay filter of eqs. 2, 6, 8 (design/tdf.hpp) and
/// the five switches of its staircase after the first step.
///
///  - The paper's move (an ideal first step, the payload at rest): the switches
///    at T1, T2, t_f, t_f + T1, t_f + T2 (t_f = |x_f| / v_max). The paper's
///    failure case, T̂1 ≤ the earliest time a switch can still be executed (the
///    lock plus command_latency), is handled by LateLockPolicy: postpone both
///    remaining delays by the fewest whole damped periods m that put
///    T1 = (1+2m)T̂ after it (the amplitudes recomputed for the longer delays, so
///    the identified mode is still cancelled; the move takes 2mT̂ longer), at
///    most max_extra_periods (postpone), design the acceleration phase after it
///    as below with the deceleration the plain TDF (reschedule: any lock time,
///    the move only as much longer as the lock is late), or fault (stop).
///  - A payload that was already swinging, or a first step that ramped over a
///    time of its own (a drive limit): the acceleration phase's two switches
///    cancel the whole swing (the one the payload had, from the fit's initial
///    state, and the one the first ramp excites; design/swing_cancellation.hpp);
///    the deceleration is the plain TDF ramped over τ, placed so that the move
///    ends exactly on target.
///  - No oscillation (ζ̂ ≥ 1, design_pulse_remainder()): the rest of the move is
///    a plain step to v_max at the earliest switch and a stop placed so that the
///    move ends on target; there is no mode to cancel.
/// Every velocity is checked against the safety contract (within_contract()).

#include <cmath>
#include <cstddef>
#include <limits>

#include "swayless/design/profile.hpp"
#include "swayless/design/swing_cancellation.hpp"
#include "swayless/design/tdf.hpp"
#include "swayless/model/damping_mechanism.hpp"
#include "swayless/shaper/config.hpp"
#include "swayless/shaper/status.hpp"

namespace swayless {

/// True if v may be commanded on this move: finite, the sign of the move or 0, |v| ≤ v_max.
template <typename Scalar>
bool within_contract(const ShaperConfig<Scalar>& config, Scalar v) noexcept {
  using std::isfinite;
  if (!isfinite(v)) return false;
  return config.distance > Scalar(0) ? (v >= Scalar(0) && v <= config.v_max) : (v <= Scalar(0) && v >= -config.v_max);
}

/// What the lock-time design needs besides the config and the estimate. Times
/// are from the shaper's start.
template <typename Scalar>
struct LockContext {
  Scalar step_time = 0;        ///< when the first step K·v_max was commanded
  Scalar earliest = 0;         ///< the earliest time a switch can be executed (lock + command_latency)
  Scalar move_time = 0;        ///< t_f = |distance| / v_max
  Scalar ramp_time = 0;        ///< τ of every switch (0: velocity steps)
  Scalar first_ramp_time = 0;  ///< τ0 of the first step
  /// The fit estimated a swing to cancel: its state (r(t0), r'(t0⁺), the
  /// measured displacement relative to the trolley) at its first sample's time t0.
  bool swing = false;
  Scalar swing_time = 0, initial_position = 0, initial_velocity = 0;
  /// f = β / (2ζωn) of the mode the design cancels: the fit's where it decided
  /// the mechanism (DampingFit estimated / automatic); NaN: the config's `damping`.
  Scalar input_damping_fraction = std::numeric_limits<Scalar>::quiet_NaN();
};

/// The designed rest of the move: the switches (times from the shaper's start,
/// signed velocities), or the fault that refused it.
template <typename Scalar>
struct LockDesign {
  ShaperFault fault = ShaperFault::ok;
  /// The filter, set once it was designed (so also when the move then proves
  /// too short for it); default-constructed (K = 0) otherwise.
  TimeDelayFilter<Scalar> filter;
  int extra_periods = 0;  ///< m > 0: the paper's failure case postponed by m periods
  StaircaseSwitches<Scalar> switches{};
  /// Swing or own first ramp: the acceleration phase cancels the mode exactly
  /// (else it reduces it as much as it can), and the mode's residual amplitude predicted.
  bool swing_cancelled = true;
  Scalar residual_swing = 0;
  bool ok() const noexcept { return fault == ShaperFault::ok; }
};

namespace detail {

/// A designed staircase's last checks: strictly increasing switch times in this
/// Scalar and every velocity within the contract.
template <typename Scalar>
ShaperFault check_switches(const ShaperConfig<Scalar>& config, const StaircaseSwitches<Scalar>& sw) noexcept {
  if (!switches_increasing(sw)) return ShaperFault::schedule_not_representable;
  for (const Scalar v : sw.velocities)
    if (!within_contract(config, v)) return ShaperFault::contract_violation;
  return ShaperFault::ok;
}

/// The acceleration phase that cancels a swing or the first ramp's own transfer
/// (file comment, second case), for the plain TDF `filter` of the estimate.
template <typename Scalar>
LockDesign<Scalar> design_swing_cancelling(const ShaperConfig<Scalar>& config, Scalar wn, Scalar zeta,
                                           const LockContext<Scalar>& ctx,
                                           const TimeDelayFilter<Scalar>& filter) noexcept {
  using std::abs;
  using std::exp;
  LockDesign<Scalar> d;
  const bool swing = ctx.swing;
  const Scalar sign = config.distance > Scalar(0) ? Scalar(1) : Scalar(-1);
  const Scalar v_max = config.v_max, K = config.K;
  // the swing's state is the fit's at its first sample; at rest, from the step
  const Scalar t0 = swing ? ctx.swing_time : ctx.step_time;
  using std::isfinite;
  const Scalar fraction = isfinite(ctx.input_damping_fraction) ? ctx.input_damping_fraction
                                                               : input_damping_fraction<Scalar>(config.damping);
  const SwingMode<Scalar> mode{wn, zeta, fraction};
  const Scalar r0 = swing ? sign * ctx.initial_position : Scalar(0);
  const Scalar v0 = swing ? sign * ctx.initial_velocity : Scalar(0);
  const Scalar tau = ctx.ramp_time, tau0 = ctx.first_ramp_time;
  const auto delays = filter.delays();
  // At rest the TDF's shape first (the second switch half a damped period after
  // the first, both on the line of W): with K = 1/4 the TDF is insensitive to
  // a small error of ω̂ to first order, the earliest pair of the scan is not;
  // for a fast drive (B0/B ≈ e^{p(τ − τ0)/2}) it is the TDF moved (τ − τ0)/2 earlier.
  const AccelerationPhase<Scalar> a = design_acceleration_phase(
      mode, r0, v0, K * v_max, ctx.step_time - t0, (Scalar(1) - K) * v_max, tau, ctx.earliest - t0, tau0, !swing);
  if (!a.found) {
    d.fault = ShaperFault::design_failed;
    return d;
  }
  const Scalar s1 = t0 + a.u1, s2 = t0 + a.u2;
  // the deceleration start from the displacement, −Σ Δv_j (s_j + τ_j / 2):
  // |D| = v_max·t_c + v_max(A1 T1 + A2 T2) − Σ Δv_j s_j over the acceleration
  // steps + K·v_max (τ − τ0)/2 (0 when every change ramps alike)
  const Scalar moments = K * v_max * ctx.step_time + a.dv1 * s1 + a.dv2 * s2;
  const Scalar distance = sign * config.distance;
  const Scalar first_ramp_shift = tau0 == tau ? Scalar(0) : K * v_max * (tau - tau0) / Scalar(2);
  const Scalar tc = (distance + moments - first_ramp_shift) / v_max - (filter.A1 * delays[1] + filter.A2 * delays[2]);
  d.filter = filter;
  if (!(tc >= s2)) {
    d.fault = ShaperFault::move_too_short;
    return d;
  }
  d.switches = {{s1, s2, tc, tc + delays[1], tc + delays[2]},
                {sign * K * v_max, sign * (K * v_max + a.dv1), sign * v_max, sign * (Scalar(1) - K) * v_max,
                 sign * filter.A2 * v_max}};
  if ((d.fault = check_switches(config, d.switches)) != ShaperFault::ok) return d;
  d.swing_cancelled = a.exact;
  const Scalar u[6] = {ctx.step_time - t0, a.u1, a.u2, tc - t0, tc + delays[1] - t0, tc + delays[2] - t0};
  const Scalar dv[6] = {K * v_max, a.dv1, a.dv2, -K * v_max, -filter.A1 * v_max, -filter.A2 * v_max};
  const Scalar end = d.switches.switch_times[4] + tau;
  d.residual_swing = abs(residual_phasor(mode, r0, v0, u, dv, 6, tau, tau0)) * exp(-mode.alpha() * (end - t0));
  return d;
}

}  // namespace detail

/// The rest of a move with no mode to cancel (ζ̂ ≥ 1, file comment): the step
/// to v_max at ctx.earliest, the stop where the displacement is exact (each
/// change of duration τ_j displaces as its step delayed by τ_j / 2), three
/// no-op switches after it so that the staircase keeps its five.
template <typename Scalar>
LockDesign<Scalar> design_pulse_remainder(const ShaperConfig<Scalar>& config, const LockContext<Scalar>& ctx) noexcept {
  LockDesign<Scalar> d;
  const Scalar sign = config.distance > Scalar(0) ? Scalar(1) : Scalar(-1);
  const Scalar v = config.v_max, K = config.K, tau = ctx.ramp_time, tau0 = ctx.first_ramp_time;
  const Scalar s1 = ctx.earliest > ctx.step_time + tau0 ? ctx.earliest : ctx.step_time + tau0;
  // D = v (tc + τ/2) − K v (step + τ0/2) − (1 − K) v (s1 + τ/2)
  const Scalar distance = sign * config.distance;
  const Scalar tc =
      (distance + K * v * (ctx.step_time + tau0 / Scalar(2)) + (Scalar(1) - K) * v * (s1 + tau / Scalar(2))) / v -
      tau / Scalar(2);
  if (!(tc >= s1 + tau)) {
    d.fault = ShaperFault::move_too_short;
    return d;
  }
  const Scalar gap = Scalar(1e-3);  // the no-op switches: 1 ms apart
  d.switches = {{s1, tc, tc + gap, tc + Scalar(2) * gap, tc + Scalar(3) * gap},
                {sign * K * v, sign * v, Scalar(0), Scalar(0), Scalar(0)}};
  d.fault = detail::check_switches(config, d.switches);
  d.swing_cancelled = true;
  d.residual_swing = Scalar(0);
  return d;
}

/// The rest of the move for the locked estimate (wn, zeta) (file comment).
/// noexcept, allocation-free.
template <typename Scalar>
LockDesign<Scalar> design_rest_of_move(const ShaperConfig<Scalar>& config, Scalar wn, Scalar zeta,
                                       const LockContext<Scalar>& ctx) noexcept {
  using std::ceil;
  LockDesign<Scalar> out;
  TdfDesign<Scalar> d = try_design_tdf(wn, zeta, config.K);
  if (!d.ok()) {
    out.fault = ShaperFault::design_failed;
    return out;
  }
  // a swing to cancel, or a first ramp of its own: the acceleration phase is designed
  if (ctx.swing || ctx.first_ramp_time != ctx.ramp_time)
    return detail::design_swing_cancelling(config, wn, zeta, ctx, d.filter);
  const Scalar s = ctx.earliest - ctx.step_time;  // from the step
  int m = 0;
  if (!(d.filter.delays()[1] > s)) {  // the paper's failure case: T̂ already past
    if (config.late_lock == LateLockPolicy::reschedule)
      return detail::design_swing_cancelling(config, wn, zeta, ctx, d.filter);
    out.fault = ShaperFault::late_first_switch;
    if (config.late_lock == LateLockPolicy::stop) return out;
    const Scalar T = d.filter.T;
    // fewest m with (1 + 2m) T > s, compared in Scalar before any cast to int
    const Scalar need = ceil((s - T) / (Scalar(2) * T));
    if (!(need <= Scalar(config.max_extra_periods))) return out;
    m = static_cast<int>(need);
    if (!((Scalar(1) + Scalar(2) * Scalar(m)) * T > s)) ++m;
    if (m > config.max_extra_periods) return out;
    d = try_design_tdf(wn, zeta, config.K, m);
    out.fault = ShaperFault::design_failed;
    if (!d.ok()) return out;
    out.fault = ShaperFault::ok;
  }
  out.extra_periods = m;
  out.filter = d.filter;
  const auto delays = d.filter.delays();
  if (!(ctx.move_time > delays[1])) {  // T1 < t_f ≤ T2: the staircase's changes reordered (profile.hpp)
    out.fault = ShaperFault::move_too_short;
    return out;
  }
  out.switches =
      staircase_switches(d.filter, ctx.move_time, config.distance > Scalar(0) ? config.v_max : -config.v_max);
  if (ctx.step_time != Scalar(0))
    for (Scalar& time : out.switches.switch_times) time += ctx.step_time;
  out.fault = detail::check_switches(config, out.switches);
  return out;
}

}  // namespace swayless
