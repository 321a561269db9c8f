#pragma once
/// @file lock_timing.hpp
/// When the adaptive lock (LockTiming::adaptive) tries a fit and when a fit is
/// good enough to lock on.
///
/// Trials. After the step the shaper fits the samples so far (the driven-mode
/// fit of estimate/mode_identifier.hpp, one mode) at elapsed times s_1 < s_2 <
/// … with s_{j+1} ≥ (1 + trial_spacing) s_j: a fit every 10 % of the elapsed
/// time by default, so a few tens of fits over any identification whatever the
/// period (0.5 s or 30 s) and the rate (10 Hz or 1 kHz), the first once
/// min_trial_samples samples and min_trial_time have passed. A trial costs one
/// fit (benchmarks: docs/benchmarks.md); every other frame is O(1).
///
/// Enough. A fit is enough when the filter designed from it (eqs. 6, 8 at the
/// config's K) leaves at most ShaperConfig::target_residual of the unshaped
/// swing anywhere in the 95 % interval ω̂n ± 1.96 std(ω̂n) (at ζ̂: the
/// residual_vibration() of design/tdf.hpp, the classical sensitivity measure),
/// and two more conditions guard against a fit of too little data, whose
/// linearised std is not yet trustworthy: the identification has lasted (from
/// the end of the first step's ramp, as every elapsed time here) a quarter of
/// the trial's period 2π/ω̂n (the paper's window ends at 0.4 of one), and the two
/// previous trials (≥ 21 % of the elapsed time back) also succeeded and agree
/// with this one (|ω̂_j − ω̂_i| ≤ 1.96 √(σ_j² + σ_i²)); a fit of the noise is
/// never enough (resolved()). The shaper then locks at once, with the full fit
/// (detect, a second mode). With K = 1/4 and ζ = 0, V(ω̂(1 + δ)) = sin²(πδ/2),
/// so the default 0.1 % is std(ω̂n)/ω̂n ≤ 1.0 %.
///
/// The first switch. A lock after the filter's first switch (T̂1 from the
/// step) can only reschedule the rest of the move, at the cost of about a
/// period (LateLockPolicy::reschedule). So while the latest trial predicts at
/// most first_switch_factor × the target, the shaper locks at the last sample
/// from which T̂1 (that trial's) can still be reached: elapsed + command_latency
/// + two sample intervals ≥ T̂1 (LockReason::first_switch). A worse estimate
/// keeps identifying: a longer move rather than a larger residual.
///
/// Deadline. The first step travels K·v_max per second; the lock comes, precise
/// or not, once it has used deadline_share of identification_travel_limit ·
/// |distance| (the identification_overrun watchdog fires at all of it).

#include <cmath>
#include <cstddef>
#include <limits>

#include "swayless/design/tdf.hpp"
#include "swayless/estimate/identify_result.hpp"

namespace swayless {

template <typename Scalar>
class AdaptiveLock {
 public:
  /// The first trial: at least this many samples after the step ...
  static constexpr std::size_t min_trial_samples = 8;
  /// ... and this long after it, s.
  static constexpr double min_trial_time = 0.05;
  /// The lock comes at this share of the identification deadline at the latest.
  static constexpr double deadline_share = 0.9;
  /// ... and this long after the step, s, at the latest (a first step so slow that its
  /// travel never runs out: K·v_max → 0).
  static constexpr double longest_identification = 120;
  /// At the first switch the lock takes a trial predicting up to this many times the target.
  static constexpr double first_switch_factor = 4;
  /// Two trials agree within this relative difference whatever their stds (noise-free data).
  static constexpr double agreement_floor = 1e-4;

  /// `spacing`: ShaperConfig::trial_spacing.
  explicit AdaptiveLock(Scalar spacing = Scalar(0.1)) noexcept : spacing_(spacing) {}

  void reset() noexcept {
    next_ = Scalar(min_trial_time);
    samples_ = 0;
    latest_ = earlier_ = IdentifyResult<Scalar>{};
    latest_ok_ = earlier_ok_ = false;
    switch_deadline_ = std::numeric_limits<Scalar>::infinity();
  }

  /// One more sample at `elapsed` s after the step; true if a trial fit is due.
  bool sample(Scalar elapsed) noexcept {
    if (!(elapsed >= Scalar(0))) return false;
    ++samples_;
    return samples_ >= min_trial_samples && elapsed >= next_;
  }

  /// A trial was fitted at `elapsed`: the next one is due (1 + spacing) times later.
  void tried(Scalar elapsed) noexcept {
    const Scalar later = elapsed * (Scalar(1) + spacing_);
    next_ = later > next_ ? later : next_;
  }

  /// The trial fit `r` at `elapsed` (from the end of the first ramp), for
  /// first-step gain K, ShaperConfig::target_residual `target` and the first
  /// step's velocity and the mean sample interval h (resolved()): records it
  /// (the next trial is due, it becomes the latest, the first switch's last
  /// chance follows from it) and returns its predicted residual (NaN if the fit
  /// failed); `enough` says whether to lock on it now.
  Scalar judge(const IdentifyResult<Scalar>& r, Scalar elapsed, Scalar K, Scalar target, Scalar step_velocity, Scalar h,
               bool& enough) noexcept {
    tried(elapsed);
    enough = false;
    switch_deadline_ = std::numeric_limits<Scalar>::infinity();
    if (!r.ok() || !resolved(r, step_velocity, h)) {
      latest_ok_ = earlier_ok_ = false;
      return std::numeric_limits<Scalar>::quiet_NaN();
    }
    const Scalar residual = predicted_residual(K, r.wn, r.zeta, r.wn_std);
    // the two previous trials agree (they span ≥ 21 % of the elapsed time)
    const bool previous = latest_ok_ && earlier_ok_;
    const auto agrees = [&](Scalar bound) {
      return this->enough(bound, residual, elapsed, r.wn, r.wn_std, latest_.wn, latest_.wn_std, previous) &&
             this->enough(bound, residual, elapsed, r.wn, r.wn_std, earlier_.wn, earlier_.wn_std, previous);
    };
    enough = agrees(target);
    if (agrees(Scalar(first_switch_factor) * target)) {
      const TdfDesign<Scalar> d = try_design_tdf(r.wn, r.zeta, K);
      if (d.ok()) switch_deadline_ = d.filter.delays()[1];
    }
    earlier_ = latest_;
    earlier_ok_ = latest_ok_;
    latest_ = r;
    latest_ok_ = true;
    return residual;
  }

  /// The fit resolved a mode: the swing the first step excites, |V|/ω̂n, stands
  /// above the fit's noise level (its residual std), and the samples (their mean
  /// interval h) resolve its period, 8 per 2π/ω̂n at least. Otherwise any ω̂n it
  /// reports (with however small a std) is a fit of the noise: with noise far
  /// above the swing, or a period of a few samples, a free sinusoid finds a peak.
  static bool resolved(const IdentifyResult<Scalar>& r, Scalar step_velocity, Scalar h) noexcept {
    using std::abs;
    using std::isfinite;
    constexpr Scalar eighth_turn = Scalar(0.7853981633974483);
    if (!(r.wn * h <= eighth_turn)) return false;
    return !isfinite(r.noise_std) || abs(step_velocity) / r.wn > r.noise_std;
  }

  /// The latest trial fit, if it succeeded.
  const IdentifyResult<Scalar>* latest() const noexcept { return latest_ok_ ? &latest_ : nullptr; }
  /// Its filter's first switch, s from the step (∞ unless it was close enough to
  /// the target: first_switch_factor).
  Scalar switch_deadline() const noexcept { return switch_deadline_; }

  /// A trial is enough to lock on (file comment): its predicted residual at most
  /// `target`, `elapsed` at least a quarter of its period, and the previous
  /// trial (`previous`) agreeing with it.
  static bool enough(Scalar target, Scalar residual, Scalar elapsed, Scalar wn, Scalar wn_std, Scalar previous_wn,
                     Scalar previous_std, bool previous) noexcept {
    using std::sqrt;
    constexpr Scalar z95 = Scalar(1.959963984540054), quarter_turn = Scalar(1.5707963267948966);
    if (!(residual <= target) || !(elapsed * wn >= quarter_turn) || !previous) return false;
    // (agreement within the rounding of a fit on noise-free data: a 1e-4 relative floor)
    const Scalar d = wn - previous_wn, floor = Scalar(agreement_floor) * wn;
    return d * d <= z95 * z95 * (wn_std * wn_std + previous_std * previous_std) + floor * floor;
  }

  /// The filter's largest residual (a fraction of the unshaped swing) over
  /// wn ± 1.96 wn_std at zeta, for first-step gain K; NaN if no filter can be
  /// designed from (wn, zeta).
  static Scalar predicted_residual(Scalar K, Scalar wn, Scalar zeta, Scalar wn_std) noexcept {
    using std::isfinite;
    const TdfDesign<Scalar> d = try_design_tdf(wn, zeta, K);
    if (!d.ok() || !isfinite(wn_std)) return std::numeric_limits<Scalar>::quiet_NaN();
    constexpr Scalar z95 = Scalar(1.959963984540054);
    const Scalar low = wn - z95 * wn_std, high = wn + z95 * wn_std;
    if (!(low > Scalar(0))) return Scalar(1);
    const Scalar a = d.filter.residual_vibration(low, zeta), b = d.filter.residual_vibration(high, zeta);
    return a > b ? a : b;
  }

 private:
  Scalar spacing_;
  Scalar next_ = Scalar(min_trial_time);
  std::size_t samples_ = 0;
  IdentifyResult<Scalar> latest_, earlier_;  ///< the last two trials (valid if *_ok_)
  bool latest_ok_ = false, earlier_ok_ = false;
  Scalar switch_deadline_ = std::numeric_limits<Scalar>::infinity();
};

}  // namespace swayless
