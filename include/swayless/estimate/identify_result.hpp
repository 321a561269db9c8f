#pragma once
/// @file identify_result.hpp
/// What identify() and ModeIdentifier::fit() report: the estimate of (ωn, ζ) and
/// of the nuisance parameters, each with its standard deviation, the fit's
/// bookkeeping, and IdentifyStatus, why a fit is not valid.

#include <algorithm>
#include <cstddef>
#include <limits>

#include "swayless/common/enum_names.hpp"
#include "swayless/common/statistics.hpp"
#include "swayless/common/whiteness.hpp"

namespace swayless {

enum class IdentifyStatus {
  ok,                    ///< a valid fit: ωn > 0, 0 ≤ ζ < 1, covariance finite
  no_excitation,         ///< the Jacobian is rank-deficient: the log does not tell the parameters apart
  not_converged,         ///< no fit converged inside the domain (ωn > 0, |ζ| < 1)
  damping_out_of_range,  ///< ζ̂ ≥ 1 (no oscillatory mode)
  too_short,             ///< fewer samples (inside the window, after outlier rejection) than p + 2
  valid [[deprecated("use ok")]] = ok,
};

template <>
struct EnumNames<IdentifyStatus> {
  static constexpr EnumName<IdentifyStatus> names[] = {
      {IdentifyStatus::ok, "ok"},
      {IdentifyStatus::no_excitation, "no_excitation"},
      {IdentifyStatus::not_converged, "not_converged"},
      {IdentifyStatus::damping_out_of_range, "damping_out_of_range"},
      {IdentifyStatus::too_short, "too_short"},
      {IdentifyStatus::ok, "valid"},  // deprecated spelling
  };
  static constexpr std::size_t canonical = 5;
};

template <typename Scalar>
struct IdentifyResult {
  static constexpr Scalar nan = std::numeric_limits<Scalar>::quiet_NaN();
  Scalar wn = nan, zeta = nan;  ///< zeta: 0 when damping_clamped
  /// std of ω̂n; with damping_clamped widened by clamped_damping_wn_std(). zeta_std
  /// is the fit's (0 when ζ is known).
  Scalar wn_std = nan, zeta_std = nan;
  Scalar wn_zeta_correlation = 0;  ///< of the fit's (ω̂n, ζ̂); 0 when ζ is known
  /// The fit's ζ̂ and std of ω̂n before the clamp and the bias widening (equal
  /// to zeta, wn_std unless damping_clamped or damping_bias_bound > 0).
  Scalar unclamped_zeta = nan, unclamped_wn_std = nan;
  /// β held at the midpoint ζωn (DampingMechanism::midpoint declared, or
  /// DampingFit::automatic keeping it): ∂ω̂n/∂β and ∂ζ̂/∂β, the shifts of ω̂n
  /// and ζ̂ per rad/s that the true β lies off ζωn (first order: −cov(·, d̂)/var(d̂)
  /// of the free-β model at the solution, d̂ = β̂ − ζ̂ω̂n; the two-mode fit takes
  /// the one-mode fit's), NaN otherwise; and damping_bias_bound, the largest
  /// shift of ω̂n over the physical range |β − ζωn| ≤ ζωn (rad/s, 0 otherwise):
  /// ζ̂ is shifted too, so the true ζ reaches (ζ̂ + σζ) / (1 − |∂ζ̂/∂β| ω̂n)
  /// (one std above, the factor at most max_zeta_reach_factor), and the bound is
  /// |∂ω̂n/∂β| times that reach times ω̂n. wn_std includes it (bias_bounded_std()):
  /// ω̂n ± 1.96 wn_std holds the truth in ≥ 95 % of the runs wherever β lies in
  /// the range (docs/accuracy.md).
  Scalar wn_input_damping_sensitivity = nan, zeta_input_damping_sensitivity = nan, damping_bias_bound = 0;
  Scalar offset = 0, offset_std = 0;  ///< 0 / 0 when the offset is known
  Scalar scale = 1, scale_std = 0;    ///< 1 / 0 when the scale is known
  /// The fit estimated the initial state (InitialState::estimate, or detect
  /// finding a swing); false: the payload was taken at rest.
  bool initial_state_estimated = false;
  Scalar initial_position = 0;   ///< r(t_0) (0 with InitialState::rest)
  Scalar initial_velocity = 0;   ///< r'(t_0⁺)
  Scalar noise_std = nan;        ///< s = √(cost / (n − p))
  std::size_t samples = 0;       ///< samples fitted (inside the window, outliers excluded)
  std::size_t outliers = 0;      ///< samples rejected as outliers
  int parameters = 0;            ///< p
  int iterations = 0;            ///< Levenberg–Marquardt steps, all starts and rounds
  bool damping_clamped = false;  ///< ζ̂ < 0 was projected onto ζ = 0
  /// The input damping β (rad/s) of the model reported and its std: the declared
  /// 2fζ̂ω̂n with std 0, or the free fit's β̂ projected onto [0, 2ζ̂ω̂n].
  Scalar input_damping = nan, input_damping_std = nan;
  /// f = β / (2ζωn) (1 absolute, 0 relative, ½ midpoint) and its std (delta
  /// method, through ζ̂ and ω̂n too); NaN when ζ̂ ≤ 0 for a free fit.
  Scalar input_damping_fraction = nan, input_damping_fraction_std = nan;
  /// The free fit's β̂ before the projection (= input_damping unless input_damping_clamped).
  Scalar unclamped_input_damping = nan;
  bool input_damping_estimated = false;  ///< the result is the free-β fit (estimated, or chosen by automatic)
  bool input_damping_clamped = false;    ///< β̂ outside [0, 2ζ̂ω̂n] was projected onto it; wn_std widened
  /// The two-mode model (IdentifyOptions::second_mode) was fitted and is the
  /// result: wn, zeta and their stds are the first mode's, initial_position and
  /// initial_velocity its free response (in units of its unit-gain response).
  bool second_mode = false;
  Scalar second_wn = nan, second_wn_std = nan;  ///< ω̂2 and its std (two-mode fit)
  /// ζ2: ζ̂1 ω̂1 / ω̂2, held (the first mode's decay rate), or fitted with
  /// SecondModeDecay::free (second_decay_free), and its std (0 where held).
  Scalar second_zeta = nan, second_zeta_std = nan;
  bool second_decay_free = false;
  /// Γ1, the first mode's share of the unit response (Γ2 = 1 − Γ1), and its std:
  /// 1 / 0 for the one-mode fit. share_from_frequencies: the chain's
  /// Γ1 = ω̂2² / (ω̂2² − ω̂1²) (SecondModeShare::chain; false: fitted).
  Scalar first_mode_share = 1, first_mode_share_std = 0;
  bool share_from_frequencies = false;
  /// SecondMode::automatic: the test statistic (ω̂1,two − ω̂1,one)² / (σ²two − σ²one)
  /// (docs/identify.md, "A second mode") and its χ²₁ p-value, or with a free decay
  /// the cost the transient removes in noise variances and its χ²₈ p-value ("A
  /// fast transient"); NaN when the two-mode fit was not tried or failed.
  Scalar second_mode_statistic = nan, second_mode_p_value = nan;
  /// The input's dead time the result was fitted with (s; IdentifyOptions::latency
  /// where declared) and its std (0 where declared). latency_estimated: the
  /// profile's estimate is the result (estimated, or kept by automatic); wn_std
  /// and zeta_std then include the latency's uncertainty (docs/identify.md).
  Scalar latency = 0, latency_std = 0;
  bool latency_estimated = false;
  /// LatencyFit::automatic: the cost the estimated latency removes, in noise
  /// variances (kept above χ²₁ at 0.1 %, 10.83); NaN where not tried.
  Scalar latency_statistic = nan;
  /// Does the model explain the log (docs/identify.md)? The Ljung–Box test
  /// (whiteness.hpp) of the result's residuals over the fitted samples: its
  /// statistic Q, its lags L (0: not computed, fewer than 8 samples) and its χ²_L
  /// p-value. residual_white() false (p < 0.1 %): the residual is correlated —
  /// the log holds what the model leaves out (a transient, the drive's lag) or
  /// noise that is not white (a quantised or stale sensor), and wn_std, computed
  /// for white noise, may understate the error.
  Scalar residual_whiteness_statistic = nan, residual_whiteness_p_value = nan;
  int residual_whiteness_lags = 0;
  IdentifyStatus status = IdentifyStatus::not_converged;
  bool ok() const noexcept { return status == IdentifyStatus::ok; }
  /// The residual passed the whiteness test (or it was not computed).
  bool residual_white() const noexcept { return !(residual_whiteness_p_value < Scalar(residual_whiteness_level)); }
  [[deprecated("use ok()")]] bool valid() const noexcept { return ok(); }
};

namespace detail {
/// Fills r's whiteness test from the residuals of its m window samples (keep: those fitted).
template <typename Real, typename Scalar>
void fill_whiteness(IdentifyResult<Scalar>& r, const Real* residual, const unsigned char* keep,
                    std::size_t m) noexcept {
  const Whiteness<Real> w = ljung_box(residual, keep, m);
  r.residual_whiteness_statistic = Scalar(w.statistic);
  r.residual_whiteness_p_value = Scalar(w.p_value);
  r.residual_whiteness_lags = w.lags;
}

/// A valid fit's ζ̂ < 0 (noise on a mode with ζ ≈ 0) reported as ζ = 0: ω̂n
/// stays the unconstrained fit's (unbiased); its std becomes the larger of the
/// one it has (a projected β̂ may have widened it) and clamped_damping_wn_std()
/// of the unconstrained fit's (statistics.hpp), computed in Real; the input
/// damping 2fζωn (unless estimated) and a second mode's ζ2 = ζ1 ω1 / ω2 (unless free) are 0 with it.
template <typename Real, typename Scalar>
void clamp_negative_damping(IdentifyResult<Scalar>& r) noexcept {
  r.wn_std = std::max(r.wn_std, Scalar(clamped_damping_wn_std<Real>(Real(r.unclamped_wn_std), Real(r.zeta),
                                                                    Real(r.zeta_std), Real(r.wn_zeta_correlation))));
  r.zeta = Scalar(0);
  r.damping_clamped = true;
  if (!r.input_damping_estimated) r.input_damping = Scalar(0);
  if (r.second_mode && !r.second_decay_free) r.second_zeta = Scalar(0);
}
}  // namespace detail

}  // namespace swayless
