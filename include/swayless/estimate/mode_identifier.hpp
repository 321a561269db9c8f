#pragma once
/// @file mode_identifier.hpp
/// ModeIdentifier: identify()'s fit for the control loop. Samples are pushed one
/// at a time into buffers allocated at construction; fit() at the lock is
/// noexcept and allocation-free: the one-mode fit (detail/one_mode_fit.hpp), the
/// two-mode fit where asked or where the log resolves a second mode
/// (detail/two_mode_fit.hpp), and the bias bound of a held midpoint β. The
/// model, the algorithm and the reasons for its constants: docs/identify.md.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>

#include "swayless/common/statistics.hpp"
#include "swayless/common/validate.hpp"
#include "swayless/estimate/capacity.hpp"
#include "swayless/estimate/detail/fit_buffers.hpp"
#include "swayless/estimate/detail/fit_common.hpp"
#include "swayless/estimate/detail/one_mode_fit.hpp"
#include "swayless/estimate/detail/two_mode_fit.hpp"
#include "swayless/estimate/identify_options.hpp"
#include "swayless/estimate/identify_result.hpp"

namespace swayless {

/// The fit of identify() on samples pushed one at a time, for the control loop:
/// buffers for `capacity` samples allocated at construction; push() and fit()
/// are noexcept and allocation-free.
template <typename Scalar>
class ModeIdentifier {
 public:
  using Real = detail::IdentifyReal<Scalar>;

  /// Buffers for `capacity` samples, allocated here only.
  /// @throws std::invalid_argument unless 8 ≤ capacity ≤ max_fit_capacity.
  explicit ModeIdentifier(std::size_t capacity) : ModeIdentifier(checked_capacity(capacity), detail::unchecked) {}
  /// Any capacity ≥ 8, unchecked (identify() sizes one to its whole log).
  ModeIdentifier(std::size_t capacity, detail::Unchecked) : buffers_(capacity) {}

  void clear() noexcept { buffers_.n = 0; }

  /// Stores one sample; false (not stored) if full, non-finite, or t not after the previous one.
  /// A non-finite `relative` stores an input-only sample: the trolley's position
  /// at t shapes the input (e.g. the instant a move starts between two frames, or
  /// an encoder reading with the frame lost) but nothing is measured there.
  bool push(Scalar t, Scalar relative, Scalar trolley) noexcept { return buffers_.push(t, relative, trolley); }

  std::size_t size() const noexcept { return buffers_.n; }
  std::size_t capacity() const noexcept { return buffers_.capacity; }
  /// The time of stored sample i < size().
  Scalar time(std::size_t i) const noexcept { return buffers_.t[i]; }

  /// A full buffer made room: every other measured sample dropped (the first and
  /// the newest kept, input-only samples kept); the fit then sees the whole
  /// history at half the rate. Returns how many were dropped.
  std::size_t thin() noexcept { return buffers_.thin(); }
  /// Drops the `count` oldest samples (a bounded history of idle samples).
  void drop_oldest(std::size_t count) noexcept { buffers_.drop_oldest(count); }

  /// Fits the stored samples (those inside options.window if set): the one-mode
  /// fit, then the two-mode one where options.second_mode asks for it
  /// (docs/identify.md). noexcept, allocation-free. The options are assumed validated by
  /// validate_identify_options() (the caller's job); too few samples for the
  /// parameters gives IdentifyStatus::too_short.
  /// @param wn_hint an extra Levenberg–Marquardt start (e.g. the pointwise eq. 21 estimate)
  IdentifyResult<Scalar> fit(const IdentifyOptions<Scalar>& options,
                             std::optional<Scalar> wn_hint = std::nullopt) noexcept {
    if (options.latency_fit == LatencyFit::declared) return fit_delayed(options, options.latency, wn_hint);
    return fit_latency(options, wn_hint);
  }

  /// −2 ln(0.001) for one degree of freedom: LatencyFit::automatic keeps the
  /// estimated latency where it lowers the cost by more than this many noise variances.
  static constexpr double latency_detection_chi2 = 10.827566170662733;
  /// The latency profile's grid: this many intervals over [0, max_latency] (30 ms
  /// of the default 150: the profile is smooth, one minimum over a few tens of ms) ...
  static constexpr int latency_grid_intervals = 5;
  /// With a fast transient fitted (SecondModeDecay::free) the profile is no longer
  /// smooth: a latency half the transient's period later fits it again with the
  /// opposite gain (minima every π/ω2, 33 ms on the real crane of docs/real_rigs.md),
  /// so the grid's intervals are at most this long (s) ...
  static constexpr double latency_transient_grid_step = 0.005;
  /// ... and at most this many. The transient's own search (its grid of ω2, ζ2)
  /// runs at every this-many-th of them (15 ms at 5 ms: under half the π/ω2
  /// between its basins); each other latency starts from its neighbour's
  /// solution (continuation: one Levenberg–Marquardt start, no grid), as do the
  /// golden section, the curvature and the whole fit at τ̂ from the best so far.
  /// On the real crane's 15 runs the results are those of a search at every
  /// latency (a search every 6th point moved 4 shaper locks by 1–3 %), at 0.42 of its cost.
  static constexpr int latency_transient_max_intervals = 60;
  static constexpr int latency_transient_search_every = 3;
  /// ... then golden-section steps in the best grid point's neighbourhood (its
  /// two intervals shrink to 0.618^steps: 0.3 % of max_latency, 0.5 ms) ...
  static constexpr int latency_golden_steps = 10;
  /// ... and the curvature and the slopes of ω̂n, ζ̂ over ±this share of max_latency.
  static constexpr double latency_step_share = 0.02;

 private:
  /// The fit with the input delayed by `latency` (fit_input() at 0).
  IdentifyResult<Scalar> fit_delayed(const IdentifyOptions<Scalar>& options, Scalar latency,
                                     std::optional<Scalar> wn_hint) noexcept {
    if (!(latency > Scalar(0))) return fit_input(options, wn_hint);
    buffers_.delay_input(latency, options.initial_trolley_velocity);
    IdentifyResult<Scalar> r = fit_input(options, wn_hint);
    buffers_.restore_input();
    r.latency = latency;
    return r;
  }

  /// LatencyFit::estimated / automatic (docs/identify.md, "The drive's
  /// latency"): the latency τ by a profile of the one-mode fit's cost over [0,
  /// max_latency] (a grid, then golden-section steps), the whole fit at τ̂; its
  /// std from the profile's curvature, var τ̂ = 2 s² / c''(τ̂), and the fit's
  /// stds widened by the slopes of the profile's ω̂n(τ), ζ̂(τ):
  /// var ω̂n = var(ω̂n | τ̂) + (dω̂n/dτ)² var τ̂, the joint Fisher information's.
  IdentifyResult<Scalar> fit_latency(const IdentifyOptions<Scalar>& options, std::optional<Scalar> wn_hint) noexcept {
    // a fast transient asked for (SecondModeDecay::free): the profile fits it at
    // every latency; where the whole fit at τ̂ then declines it, the result is the
    // one-mode profile's, exactly as with second_mode off (the τ̂ of a profile
    // fitted with a transient the log does not have is chosen for that model:
    // ω̂n up to 1.2 % off on the single-mode logs of tests/test_transient.cpp, 0.2 %
    // with one mode), with the declined test's statistic
    if (options.second_mode != SecondMode::off && options.second_mode_decay == SecondModeDecay::free) {
      const IdentifyResult<Scalar> with = profile_latency(options, true, wn_hint);
      if (with.ok() && with.second_mode && with.second_decay_free) return with;
      IdentifyOptions<Scalar> single = options;
      single.second_mode = SecondMode::off;
      IdentifyResult<Scalar> r = profile_latency(single, false, wn_hint);
      r.second_mode_statistic = with.second_mode_statistic;
      r.second_mode_p_value = with.second_mode_p_value;
      return r;
    }
    return profile_latency(options, false, wn_hint);
  }

  /// fit_latency()'s profile: a fast transient fitted at every latency (`transient`) or none.
  IdentifyResult<Scalar> profile_latency(const IdentifyOptions<Scalar>& options, bool transient,
                                         std::optional<Scalar> wn_hint) noexcept {
    using std::isfinite;
    using std::sqrt;
    constexpr Scalar inf = std::numeric_limits<Scalar>::infinity();
    // the declared fit first: the result where the latency is not kept, and its
    // outlier marks fix the samples every latency is judged on (each fit would
    // reject its own, and a cost over fewer samples is lower)
    IdentifyResult<Scalar> declared = fit_delayed(options, options.latency, wn_hint);
    std::size_t first = 0, last = buffers_.n;
    buffers_.window_range(options, first, last);
    const std::size_t m = last - first;
    const bool masked = options.outlier_threshold > Scalar(0) && declared.outliers > 0;
    if (masked) buffers_.mask_rejected(first, m);
    IdentifyOptions<Scalar> profile = options;
    // the whole fit at τ̂ decides on a second mode; a fast transient is fitted at
    // every latency (its 10–15 Hz swing at the step is what moves the one-mode τ̂)
    profile.second_mode = transient ? SecondMode::on : SecondMode::off;
    profile.outlier_threshold = Scalar(0);
    const Scalar range = options.max_latency;
    std::optional<Scalar> hint = declared.ok() ? std::optional<Scalar>(declared.wn) : wn_hint;
    // a transient's search (its grid) at every latency_transient_search_every-th
    // grid point and at the declared latency; elsewhere continuation: the
    // previous grid point's transient (`previous`), or for the golden section and
    // the curvature the best so far (`best_start`), is the fit's one start
    using Start = detail::two_mode::TransientStart<Real>;
    std::optional<Start> previous, best_start;
    Scalar lowest = inf;
    // (a point's result gives its cost, slopes and noise level: no residual test)
    const auto cost_at = [&](Scalar tau, IdentifyResult<Scalar>* out, const std::optional<Start>& from) {
      transient_start_ = transient ? from : std::nullopt;
      buffers_.residual_test = false;
      const IdentifyResult<Scalar> r = fit_delayed(profile, tau, hint);
      buffers_.residual_test = true;
      transient_start_.reset();
      if (out) *out = r;
      previous.reset();
      if (!r.ok()) return inf;
      hint = r.wn;
      const Scalar c = residual_cost(r);
      if (r.second_mode && r.second_decay_free) {
        previous = detail::two_mode::transient_start(r);
        if (c < lowest) lowest = c, best_start = previous;
      }
      return c;
    };
    const std::optional<Start> search;
    const int intervals =
        transient ? std::min(latency_transient_max_intervals,
                             std::max(latency_grid_intervals,
                                      static_cast<int>(std::ceil(double(range) / latency_transient_grid_step))))
                  : latency_grid_intervals;
    Scalar best_tau = 0, best_cost = inf, cost_at_zero = inf;
    for (int j = 0; j <= intervals; ++j) {
      const Scalar tau = range * Scalar(j) / Scalar(intervals);
      const Scalar c = cost_at(tau, nullptr, j % latency_transient_search_every == 0 ? search : previous);
      if (j == 0) cost_at_zero = c;
      if (c < best_cost) best_cost = c, best_tau = tau;
    }
    if (!isfinite(best_cost)) {  // no fit at any latency
      if (masked) buffers_.unmask_rejected(first, m);
      return declared;
    }
    // golden section on the grid point's two intervals
    const Scalar step = range / Scalar(intervals);
    Scalar a = std::max(best_tau - step, Scalar(0)), b = std::min(best_tau + step, range);
    const Scalar g = Scalar(0.6180339887498949);
    Scalar c1 = b - g * (b - a), c2 = a + g * (b - a);
    Scalar f1 = cost_at(c1, nullptr, best_start), f2 = cost_at(c2, nullptr, best_start);
    for (int i = 0; i < latency_golden_steps; ++i) {
      if (f1 <= f2) {
        b = c2, c2 = c1, f2 = f1;
        c1 = b - g * (b - a);
        f1 = cost_at(c1, nullptr, best_start);
      } else {
        a = c1, c1 = c2, f1 = f2;
        c2 = a + g * (b - a);
        f2 = cost_at(c2, nullptr, best_start);
      }
    }
    Scalar tau = f1 <= f2 ? c1 : c2;
    if (!(std::min(f1, f2) <= best_cost)) tau = best_tau;
    // the curvature and the slopes, centred where the range allows; the cost at the declared latency
    const Scalar d = Scalar(latency_step_share) * range;
    const Scalar centre = std::min(std::max(tau, d), range - d);
    IdentifyResult<Scalar> lo, mid, hi;
    const Scalar c_lo = cost_at(centre - d, &lo, best_start), c_hi = cost_at(centre + d, &hi, best_start),
                 c_tau = cost_at(tau, &mid, best_start);
    const Scalar c_mid = centre == tau ? c_tau : cost_at(centre, nullptr, best_start);
    const Scalar c_declared = options.latency > Scalar(0) ? cost_at(options.latency, nullptr, search) : cost_at_zero;
    if (masked) buffers_.unmask_rejected(first, m);
    const Scalar s2 = mid.ok() ? mid.noise_std * mid.noise_std : Scalar(0);
    const Scalar curvature = (c_lo - Scalar(2) * c_mid + c_hi) / (d * d);
    // a profile without curvature there does not determine the latency: the declared fit
    if (!(curvature > Scalar(0) && isfinite(curvature) && s2 > Scalar(0))) return declared;
    // automatic: kept where it lowers the cost significantly; a log the declared
    // model fits to 1e-6 of its swing (a noise-free simulation) is not tested
    const Scalar drop = isfinite(c_declared) ? (c_declared - c_tau) / s2 : inf;
    declared.latency_statistic = drop;
    // (and only against a valid declared fit: a latency that rescues a fit the
    // declared input cannot make is one parameter too many for the log, as in the
    // adaptive lock's first trials a few samples after the step)
    if (options.latency_fit == LatencyFit::automatic &&
        (!declared.ok() || !(drop > Scalar(latency_detection_chi2) && isfinite(drop)) ||
         fitted_to_rounding(declared, first, m)))
      return declared;
    // (the transient from the profile's solution: the basin it chose τ̂ in)
    transient_start_ = transient ? best_start : std::nullopt;
    IdentifyResult<Scalar> r = fit_delayed(options, tau, hint);
    transient_start_.reset();
    if (!r.ok()) return declared;
    const Scalar var_tau = Scalar(2) * s2 / curvature;
    const bool slopes = lo.ok() && hi.ok();
    const Scalar dwn = slopes ? (hi.wn - lo.wn) / (Scalar(2) * d) : Scalar(0);
    const Scalar dzeta = slopes ? (hi.zeta - lo.zeta) / (Scalar(2) * d) : Scalar(0);
    r.latency = tau;
    r.latency_std = sqrt(var_tau);
    r.latency_estimated = true;
    r.latency_statistic = drop;
    const auto widened = [var_tau](Scalar std, Scalar slope) {
      return slope == Scalar(0) ? std : std::sqrt(std * std + slope * slope * var_tau);
    };
    r.wn_std = widened(r.wn_std, dwn);
    r.unclamped_wn_std = widened(r.unclamped_wn_std, dwn);
    r.zeta_std = widened(r.zeta_std, dzeta);
    return r;
  }

  /// The fit leaves no noise a sensor has: its noise below 1e-6 of the largest |y| of the window
  /// (a simulated, noise-free log; there any model error, an integrator's, would pass the test).
  bool fitted_to_rounding(const IdentifyResult<Scalar>& r, std::size_t first, std::size_t m) const noexcept {
    using std::abs;
    using std::isfinite;
    Scalar largest = 0;
    for (std::size_t k = 0; k < m; ++k)
      if (isfinite(buffers_.y[first + k])) largest = std::max(largest, Scalar(abs(buffers_.y[first + k])));
    return r.noise_std <= std::max(Scalar(1e-6), Scalar(100) * std::numeric_limits<Scalar>::epsilon()) * largest;
  }

  /// fit() on the input as it stands (the latency applied or none).
  IdentifyResult<Scalar> fit_input(const IdentifyOptions<Scalar>& options, std::optional<Scalar> wn_hint) noexcept {
    if (options.initial_state != InitialState::detect) {
      IdentifyResult<Scalar> r = fit_state(options, wn_hint);
      r.initial_state_estimated = options.initial_state == InitialState::estimate;
      return r;
    }
    // detect: the swing estimated, then the payload at rest (from the first's
    // ω̂n); the swing is kept only if it lowers the cost by more than χ²₂ at 0.1 %
    // of the noise variance. The one-mode fits decide first: at rest, the second
    // mode's search (the costly part: its grid) runs once, for that state; a swing,
    // or a second mode found, and the whole fits of both states decide (a one-mode
    // fit with the swing free absorbs some of a second mode: on the hook-and-payload
    // rig of docs/guide.md it "detected" a swing in 2 of 20 seeds, and the
    // swinging fit then found one mode)
    IdentifyOptions<Scalar> q = options;
    q.initial_state = InitialState::estimate;
    const IdentifyResult<Scalar> swinging = detail::one_mode::fit(buffers_, q, wn_hint);
    q.initial_state = InitialState::rest;
    const IdentifyResult<Scalar> at_rest =
        detail::one_mode::fit(buffers_, q, swinging.ok() ? std::optional<Scalar>(swinging.wn) : wn_hint);
    if (at_rest.ok() && swinging.ok() && !swing_kept(at_rest, swinging)) {
      IdentifyResult<Scalar> r = bias_bounded(second_mode(q, at_rest));
      if (!r.ok() || !r.second_mode) return r;  // one mode at rest
      // the whole fits decide; the one at rest is r where it started where r did
      q.initial_state = InitialState::estimate;
      IdentifyResult<Scalar> swinging_full = fit_state(q, wn_hint);
      swinging_full.initial_state_estimated = true;
      if (swinging_full.ok() && swinging_full.wn == swinging.wn)
        return swing_kept(r, swinging_full) ? swinging_full : r;
      return whole_fits_decide(options, wn_hint, &swinging_full);
    }
    return whole_fits_decide(options, wn_hint, nullptr);
  }

 public:
  /// −2 ln(0.001): the 99.9 % quantile of χ² with 2 degrees of freedom (the
  /// initial state's two parameters), InitialState::detect's threshold.
  static constexpr double swing_detection_chi2 = 13.815510557964274;

  /// The bias bound's ζ reach (IdentifyResult::damping_bias_bound) is at most
  /// this many times ζ̂ + σζ (where |∂ζ̂/∂β| ω̂n nears 1 the log does not bound ζ).
  static constexpr double max_zeta_reach_factor = 10;

  /// The automatic second mode's level: the two-mode fit is kept when the
  /// one-mode ω̂1 differs from it significantly at this level (docs/identify.md).
  /// 5 %, not 1 %: both fits are consistent on a single pendulum, so a false
  /// pick costs scatter only, a missed one a bias (−5.6 % on the example rig;
  /// at 1 % it missed 3 of 20 seeds there, p = 0.010 and 0.016 among them); the
  /// share's resolution below, at 1 %, is what keeps a single pendulum's fit.
  static constexpr double second_mode_significance = 5e-2;
  /// The one-sided normal quantile at 1 %: Γ̂1 − 1 ≥ this · std(Γ̂1).
  static constexpr double second_mode_resolution_z = 2.3263478740408408;
  /// ... and |Γ̂2| ≥ this: a smaller share biases the one-mode ω̂1 by about as
  /// much (−5.6 % for Γ2 = −0.049 on the example rig), below any target; on
  /// noise-free logs the tests above flag any model error (an integrator's).
  static constexpr double second_mode_min_share = 0.01;
  /// The two-sided normal quantile at 1 %: a fast transient's |Γ̂2| ≥ this · std(Γ̂1).
  static constexpr double transient_resolution_z = 2.5758293035489004;
  /// A fast transient is kept where it lowers the cost by more than this many
  /// noise variances: χ²₈ at 0.1 %. Its law on single-mode logs (a search over ω2
  /// and ζ2 with the gains and, in a profile, the latency) is χ²₈-like: on
  /// tests/test_transient.cpp's logs, median 7.4–8.3 and 95 % point 12.8–16.7 over
  /// 60 seeds with the latency declared or estimated, as χ²₈'s 7.3 and 15.5 (that
  /// test checks the median of its 20); a transient of the real crane's size
  /// lowers the cost by thousands.
  static constexpr double transient_detection_chi2 = 26.12448155837614;
  static constexpr int transient_detection_dof = 8;

 private:
  /// InitialState::detect on the whole fits (second mode included): the swing
  /// estimated (`swinging`, if already fitted), then at rest from its ω̂n.
  IdentifyResult<Scalar> whole_fits_decide(const IdentifyOptions<Scalar>& options, std::optional<Scalar> wn_hint,
                                           const IdentifyResult<Scalar>* swinging_fitted) noexcept {
    IdentifyOptions<Scalar> q = options;
    q.initial_state = InitialState::estimate;
    IdentifyResult<Scalar> swinging = swinging_fitted ? *swinging_fitted : fit_state(q, wn_hint);
    swinging.initial_state_estimated = true;
    q.initial_state = InitialState::rest;
    IdentifyResult<Scalar> at_rest = fit_state(q, swinging.ok() ? std::optional<Scalar>(swinging.wn) : wn_hint);
    if (at_rest.ok() && swinging.ok()) return swing_kept(at_rest, swinging) ? swinging : at_rest;
    return at_rest.ok() ? at_rest : swinging;
  }

  /// The swing lowers the cost by more than χ²₂ at 0.1 % of the noise variance.
  static bool swing_kept(const IdentifyResult<Scalar>& at_rest, const IdentifyResult<Scalar>& swinging) noexcept {
    const Scalar drop = residual_cost(at_rest) - residual_cost(swinging);
    return drop > Scalar(swing_detection_chi2) * swinging.noise_std * swinging.noise_std;
  }

  /// Σ r² of a fit, from its noise level.
  static Scalar residual_cost(const IdentifyResult<Scalar>& r) noexcept {
    return r.noise_std * r.noise_std * (Scalar(r.samples) - Scalar(r.parameters));
  }

  /// fit() for a known initial state (rest or estimate): the models, then a
  /// held midpoint β's bias bound.
  IdentifyResult<Scalar> fit_state(const IdentifyOptions<Scalar>& options, std::optional<Scalar> wn_hint) noexcept {
    return bias_bounded(second_mode(options, detail::one_mode::fit(buffers_, options, wn_hint)));
  }

  /// β held at the midpoint: the bias bound |∂ω̂n/∂β| · ζ's reach · ω̂n in wn_std (IdentifyResult).
  static IdentifyResult<Scalar> bias_bounded(IdentifyResult<Scalar> r) noexcept {
    using std::abs;
    using std::isfinite;
    if (r.ok() && !r.input_damping_estimated && isfinite(r.wn_input_damping_sensitivity) &&
        isfinite(r.zeta_input_damping_sensitivity)) {
      const Scalar zeta_reach =
          (std::max(r.zeta, Scalar(0)) + (isfinite(r.zeta_std) ? r.zeta_std : Scalar(0))) /
          std::max(Scalar(1) - abs(r.zeta_input_damping_sensitivity) * r.wn, Scalar(1) / Scalar(max_zeta_reach_factor));
      r.damping_bias_bound = abs(r.wn_input_damping_sensitivity) * zeta_reach * r.wn;
      r.wn_std = bias_bounded_std(r.wn_std, r.damping_bias_bound);
    }
    return r;
  }

  /// The two-mode fit where options.second_mode asks for it, from the one-mode fit `one`.
  IdentifyResult<Scalar> second_mode(const IdentifyOptions<Scalar>& options, IdentifyResult<Scalar> one) noexcept {
    if (options.second_mode == SecondMode::off || !one.ok()) return one;
    if (options.second_mode == SecondMode::on) {
      IdentifyResult<Scalar> two =
          detail::two_mode::fit(buffers_, options, one, transient_start_ ? &*transient_start_ : nullptr);
      return two.ok() ? two : one;
    }
    // automatic: the test below on the free shares' fit, whichever the shares
    // (its law under a single mode is the standard one: one mode is Γ1 = 1 at
    // any ω2; the chain's fit is not nested so, and on a single pendulum a
    // spurious ω2 of 24–42 rad/s passed the test in 6 of 60 runs, against 0–3
    // with the free shares); the chain's fit is the result when it passes
    IdentifyOptions<Scalar> test_options = options;
    test_options.second_mode_share = SecondModeShare::free;
    IdentifyResult<Scalar> two =
        detail::two_mode::fit(buffers_, test_options, one, transient_start_ ? &*transient_start_ : nullptr);
    if (!two.ok()) return one;
    using std::isfinite;
    const Real cost_one = Real(one.noise_std) * Real(one.noise_std) * (Real(one.samples) - Real(one.parameters));
    const Real cost_two = Real(two.noise_std) * Real(two.noise_std) * (Real(two.samples) - Real(two.parameters));
    if (options.second_mode_decay == SecondModeDecay::free) return transient_kept(one, two, cost_one, cost_two);
    // automatic: the test of docs/identify.md on the difference of the two ω̂1
    const Real one_std = Real(one.unclamped_wn_std), two_std = Real(two.unclamped_wn_std);
    const Real difference = Real(two.wn) - Real(one.wn);
    // var(ω̂1,two − ω̂1,one) = σ²two − σ²one when the one-mode fit is efficient
    // (H0); floored at a tenth of σ²two where the two are estimated alike
    const Real variance = std::max(two_std * two_std - one_std * one_std, Real(0.1) * two_std * two_std);
    const Real statistic = difference * difference / variance;
    const Real p_value = chi_square_tail(statistic, 1);
    one.second_mode_statistic = two.second_mode_statistic = Scalar(statistic);
    one.second_mode_p_value = two.second_mode_p_value = Scalar(p_value);
    one.iterations = two.iterations;
    // one-sided: a pendulum's second mode enters with Γ2 < 0 (file comment),
    // and it must be resolved: Γ̂1 − 1 significant at the same level
    const Real share = Real(two.first_mode_share) - Real(1);  // −Γ2
    const bool resolved =
        share >= second_mode_resolution_z * Real(two.first_mode_share_std) && share >= Real(second_mode_min_share);
    if (!(isfinite(statistic) && p_value <= second_mode_significance && cost_two < cost_one && resolved)) return one;
    if (options.second_mode_share == SecondModeShare::free) return two;
    IdentifyResult<Scalar> chain = detail::two_mode::fit(buffers_, options, one);
    if (!chain.ok()) return two;
    // the chain is the free shares' fit with Γ1 held at ω2² / (ω2² − ω1²), one
    // constraint: at the same solution its std of ω̂1 is at most the free fit's.
    // A larger one marks a degenerate solution (seen with a swing the model
    // leaves out: std 5.2 rad/s, a fault, where the free fit shaped): the free fit
    if (!(Real(chain.unclamped_wn_std) <= Real(two.unclamped_wn_std))) return two;
    chain.second_mode_statistic = two.second_mode_statistic;
    chain.second_mode_p_value = two.second_mode_p_value;
    chain.iterations += two.iterations - one.iterations;  // both count the one-mode fit's
    return chain;
  }

  /// SecondMode::automatic with a free decay (docs/identify.md, "A fast
  /// transient"): the transient's fit `two` is kept where it lowers the one-mode
  /// cost by more than transient_detection_chi2 of its noise variance and its share
  /// is resolved two-sided (either sign). Not the ω̂1 test of a chain's mode: a
  /// transient moves ω̂1 mostly through the latency, which a fit at one latency
  /// does not see (on the real crane's runs at 45 ms, with the gain free, the two
  /// ω̂1 agree within 0.5 % while the transient is 90 % of the residual).
  static IdentifyResult<Scalar> transient_kept(IdentifyResult<Scalar> one, IdentifyResult<Scalar> two, Real cost_one,
                                               Real cost_two) noexcept {
    using std::abs;
    using std::isfinite;
    const Real variance = Real(two.noise_std) * Real(two.noise_std);
    const Real drop = variance > Real(0) ? (cost_one - cost_two) / variance : std::numeric_limits<Real>::infinity();
    const Real p_value = chi_square_tail(drop, transient_detection_dof);
    one.second_mode_statistic = two.second_mode_statistic = Scalar(drop);
    one.second_mode_p_value = two.second_mode_p_value = Scalar(p_value);
    one.iterations = two.iterations;
    const Real size = abs(Real(two.first_mode_share) - Real(1));  // |Γ2|
    const bool resolved =
        size >= Real(transient_resolution_z) * Real(two.first_mode_share_std) && size >= Real(second_mode_min_share);
    return isfinite(drop) && drop > Real(transient_detection_chi2) && resolved ? two : one;
  }

  static std::size_t checked_capacity(std::size_t capacity) {
    validate::count_in_range("ModeIdentifier", "capacity (samples)", static_cast<long long>(capacity), 8,
                             static_cast<long long>(max_fit_capacity));
    return capacity;
  }

  detail::FitBuffers<Scalar> buffers_;
  /// profile_latency()'s continuation: the start of the transient's fit at the
  /// latency being fitted (SecondMode::on, a free decay), instead of its grid.
  std::optional<detail::two_mode::TransientStart<Real>> transient_start_;
};

}  // namespace swayless
