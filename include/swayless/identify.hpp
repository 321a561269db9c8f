#pragma once
/// @file identify.hpp
/// Identification of the swing mode from a log: the payload's measured
/// displacement relative to the trolley and the trolley's measured position, at
/// the same (possibly non-uniform) times. Any trolley motion (ideal steps, drive
/// ramps, S-curves, a stop, an arbitrary move), either damping mechanism
/// (driven_mode.hpp), a payload that is already swinging when the log starts, an
/// unknown offset and an unknown gain of the measurement.
///
/// Two entry points share one fit: ModeIdentifier, for the control loop (buffers
/// sized at construction; push() per sample and fit() at the lock are noexcept
/// and allocation-free), and identify(), the offline call on a whole log that
/// validates and throws.
///
/// Model: y_k = g · r(t_k) + o + n_k, n_k white, with r the driven mode of
/// driven_mode.hpp and r(t_0), r'(t_0⁺) the initial state. The parameters are
/// split (variable projection): (ωn[, ζ]) enter non-linearly; the gain g, the
/// initial state (as g·r(t_0), g·r'(t_0⁺)) and the offset o enter linearly and
/// are always at their least-squares optimum for the current (ωn, ζ). So
///  1. for every ωn of a grid (ζ at a small start value, or the known one) the
///     cost with the linear parameters solved is kept: the grid is fine enough
///     (steps of π/(4T) and 5 %, T the log's span) that the true ωn lies in the
///     basin of one of its local minima;
///  2. Levenberg–Marquardt on (ωn[, ζ]) (Kaufman's Gauss–Newton step for the
///     projected problem: the Schur complement of the full normal matrix; exact
///     derivatives, the model is evaluated in dual numbers) from a caller's hint
///     and the three lowest grid minima; the lowest cost wins. A start within
///     1.5 grid steps of a solution already found lies in its basin and is
///     skipped; one whose cost after a few steps is still above twice the best
///     is in a worse basin and is abandoned;
///  3. optionally, outliers: a first fit with few steps per start (outliers pull
///     a fit towards a bound of ζ: converging it there is wasted work) marks the
///     samples whose residual exceeds the threshold times the robust noise level
///     (outlier_rejection.hpp); the starts are fitted again without them; then at
///     most twice more, drop and refit;
///  4. covariance s²(JᵀJ)⁻¹ of all p parameters at the estimate (s² = cost/(n − p));
///  5. a ζ̂ < 0 (noise on a mode with ζ ≈ 0) is reported as ζ = 0
///     (damping_clamped), with the unconstrained ω̂n (unbiased) and its standard
///     deviation widened for the constraint (clamped_damping_wn_std() below).
/// Least squares on white Gaussian noise is the maximum-likelihood estimate, so
/// the standard deviations approach the Cramér–Rao bound of the model fitted.
///
/// The damping mechanism (IdentifyOptions::damping_fit). For fixed (ωn, ζ) the
/// forced response is linear in β: f_β = f_0 + β w, f_0 the response to −x_i''
/// alone and w the response to −x_i' (sweep_driven_mode()). So a free β is one
/// more linear parameter g·β of the variable projection (estimated; the grid
/// keeps the midpoint: it only needs the basins). Its physical range is
/// [0, 2ζωn]; a β̂ outside is reported projected onto it (input_damping_clamped)
/// with ω̂n the unconstrained fit's (unbiased) and its std widened as for ζ̂ < 0
/// (clamped_damping_wn_std(), on β̂ ≥ 0 or on 2ζ̂ω̂n − β̂ ≥ 0). The price is
/// information: after one velocity step β is nearly collinear with the offset
/// and the initial state (exactly, with the initial state estimated: a constant
/// velocity drives a constant plus a free response), and on a 0.6 s window the
/// free fit's std of ω̂n is ~20 times the midpoint's (docs/accuracy.md).
/// automatic (the rule). To first order, holding β at a value Δβ off the truth
/// shifts ω̂n by ρ σω Δβ/σβ (σω, σβ, ρ of the free fit) and leaves it the
/// variance σω²(1 − ρ²); the free fit has variance σω². The midpoint's worst
/// case over the range is |Δβ| = ζωn, so its worst-case mean-square error
/// σω²(1 − ρ²) + ρ²σω² (ζωn/σβ)² is at least the free fit's σω² exactly when
///   σβ ≤ ζωn   (std of f = β/(2ζωn) ≤ ½),
/// whatever ρ. automatic fits the midpoint, evaluates σβ from the free model's
/// Fisher information at that solution (its noise level, two sweeps), and
/// refits with β free from there if σβ ≤ ζ̂ω̂n (input_damping_estimated), else
/// keeps the midpoint: a long log with several moves, or a rich motion, carries
/// β; a short window after one step does not (σβ ≈ 13 ζωn at σ = 0.5 mm).
/// A result that holds the midpoint (declared or kept by automatic) carries the
/// bias that may cost: to first order the fit is the free-β one projected onto
/// β = ζωn, so the same information gives ∂ω̂n/∂β and ∂ζ̂/∂β, the bound over the
/// physical range is IdentifyResult::damping_bias_bound, and wn_std is widened to
/// hold it (bias_bounded_std()).
///
/// A second mode (IdentifyOptions::second_mode). On a hook-and-payload rig
/// (sim/rig.hpp) the payload's displacement relative to the trolley is
/// Γ1 r1 + Γ2 r2, r_k the unit driven mode of (ω_k, ζ_k) under the same trolley
/// input, Γ1 + Γ2 = 1 (a velocity jump: r' = −Δv) and Γ1 ≈ 1.05 on the example
/// rig: the one-mode fit with the gain held at 1 is then biased (−5.6 % on ω̂n),
/// and with the gain free its CRLB grows from 1.40 % to 2.61 % (σ 0.5 mm, 300 Hz,
/// 0.6 s). The two-mode model
///   y = g (Γ1 r1 + (1 − Γ1) r2) + free responses of both modes + o
/// is affine in Γ1 for fixed modes (y − r2 = Γ1 (r1 − r2) + …), so Γ1 is one
/// more linear parameter of the variable projection (with the gain free, gΓ1
/// and gΓ2 are two); the free responses are two per mode with the initial state
/// estimated. Non-linear: (ω1[, ζ1], ω2). ζ2 is held at ζ1 ω1 / ω2 (the
/// modes decay alike: exact for air drag, whose damping is proportional to the
/// mass matrix, and the input damping β = 2fζ1ω1 is then that of both modes); the
/// log does not carry ζ2: Γ2 r2 is ~0.6 mm of a 20 rad/s mode over 0.6 s, whose
/// decay at any plausible ζ2 (≤ 0.05) changes it by less than the noise. The
/// second mode's content in the first 0.1–0.2 s after the step is what pins Γ1.
/// The shares (IdentifyOptions::second_mode_share). On a two-link chain
/// measured at its end (the payload under the hook) the payload's jerk right
/// after a velocity step is 0 (its acceleration follows the lower link's angle,
/// whose rate is the hook's velocity relative to the payload's, both still 0),
/// while each unit mode's is ω_k²·Δv: Σ Γ_k ω_k² = 0, and with Γ1 + Γ2 = 1
///   Γ1 = ω2² / (ω2² − ω1²)   (SecondModeShare::chain, the default)
/// (1.0494 on the example rig; RigLinearisation's mode shapes give the same to
/// 1e-9 over l1 100–1000 mm, l2 10–1000 mm, m1/m2 0.03–3: tests/test_second_mode.cpp). Γ1 is
/// then no parameter: the model has one linear parameter fewer, and a far ω2
/// can no longer carry the first mode's share (on the ramping-drive logs, 4–5 of
/// 20 noisy seeds fitted ω̂2 at 34–57 rad/s, true 20, with a free Γ1 ≈ 1.05 and
/// ω̂1 off by 4–6 %). SecondModeShare::free keeps Γ1 linear (a marker on the hook,
/// or any other two-mode plant).
/// The fit starts from a grid about the one-mode fit, whose (ω̂, ζ̂) the second
/// mode biases (on the example rig with a 2000 mm/s² drive: ω̂ −9 %, ζ̂ = −0.10;
/// a grid of ω2 alone with (ω1, ζ1) held there led to a wrong basin, ω̂1 +2.2 %):
/// ω1 = ω̂ (1 + 0.04 k), |k| ≤ 4, and ω2 from 1.5 ω̂ to 25 periods over the
/// span or 0.45 of the Nyquist rate (steps as above), at ζ1 = ζ̂ within
/// [0, 0.2] and, where ζ̂ω̂T ≥ 0.1 over the span T, at ζ1 = 0 too, the lower
/// cost per point (ζ̂ absorbs the second mode too: with β held at the midpoint,
/// a ramping drive and a swinging payload, ζ̂ = 0.03–0.05 for 0.01, and the grid
/// at ζ̂ alone missed ω2's basin in 8 of 8 noisy seeds, ω̂1 +1.2 to +5.7 %). Its
/// cost needs the modes' values only (8 signals: one real sweep per ω1 and per
/// ω2, then 9 products per sample and point; per grid: docs/benchmarks.md).
/// Levenberg–Marquardt from the
/// grid's two lowest local minima on the same kept samples (outliers as the
/// one-mode fit marked them); the lowest cost wins. Its covariance is
/// s²(JᵀJ)⁻¹ of all its parameters, ζ̂1 < 0 clamped as above.
/// automatic: a test of whether the one-mode ω̂1 is biased (Hausman's): under
/// a single mode both fits are consistent and the one-mode fit is efficient, so
/// d = ω̂1,two − ω̂1,one has variance σ²two − σ²one and d²/(σ²two − σ²one) is χ²₁;
/// the two-mode fit is the result when that is significant at 5 %
/// (second_mode_significance), it lowers the cost and the second mode is
/// resolved, Γ̂1 − 1 ≥ 2.326 std(Γ̂1) (its share nonzero, one-sided at 1 %)
/// and Γ̂1 − 1 ≥ 0.01 (second_mode_min_share: a share that matters; on
/// noise-free logs the statistical tests flag any model error, an integrator's
/// 2e-4), else the one-mode fit is returned unchanged. The test is always on
/// the free shares' fit (its law under a single mode is the standard one: one
/// mode is Γ1 = 1 at any ω2); with SecondModeShare::chain the chain's fit is
/// then the result, unless its std of ω̂1 exceeds the free fit's (one
/// constraint more cannot widen it at the same solution: a degenerate one). One-sided because a
/// hook-and-payload pendulum's
/// second mode always enters with Γ2 < 0 (Γ1 > 1: Γ1 = 1.0003 to 1.5 over
/// l1 ∈ [100, 1000] mm, l2 ∈ [10, 1000] mm, m1 / m2 ∈ [0.03, 3], computed from
/// RigLinearisation's formula); on the single pendulum of rig_targets.py the
/// two-sided test picked a spurious mode (Γ̂1 ≈ 0.96, near ω2 = 1.5 ω1) in 2 of
/// 20 seeds, with ω̂1 errors up to 7 %; one-sided in none, but without the
/// resolution condition in one seed of 20 at 60 Hz (Γ̂1 = 1.15 ± 0.17). It targets what the shaper needs (ω̂1), not the
/// residual alone: after one step the one-mode fit absorbs much of the second mode into ω̂1 and ζ̂1, and a
/// likelihood-ratio test with a look-elsewhere correction over ω2 detected the example rig in 7 of 20 seeds
/// (rig_targets.py, A double).
///
/// Cost. No n × p matrix: every point costs one or two sweeps over the samples
/// that accumulate the Gram matrix of the responses (and of the model's two
/// derivatives) sample by sample; the grid sweeps eight frequencies at once; the
/// mode's transition over an interval is computed once per distinct interval
/// length (uniform sampling: once per sweep) and, for jittered intervals, from a
/// reference interval by a series (no trigonometric call per sample).
/// O(n · (grid + iterations)) time; ModeIdentifier allocates O(capacity) at
/// construction only. 0.6 s at 300 Hz with every nuisance parameter on and
/// jittered times: ~0.2–0.35 ms on one core (benchmarks: refine_identify).

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "swayless/driven_mode.hpp"
#include "swayless/levenberg_marquardt.hpp"
#include "swayless/outlier_rejection.hpp"
#include "swayless/validate.hpp"

namespace swayless {

/// The state of the swing when the log starts.
enum class InitialState {
  rest,      ///< r(t_0) = 0, r'(t_0⁻) = 0 (the payload hangs still; the trolley may start moving at t_0)
  estimate,  ///< r(t_0), r'(t_0⁺) unknown, estimated (a payload already swinging)
};

/// How the fit treats the damping mechanism, the input damping β of
/// driven_mode.hpp (see "The damping mechanism" in the file comment).
enum class DampingFit {
  declared,   ///< β of IdentifyOptions::damping (absolute 2ζωn, relative 0, midpoint ζωn)
  estimated,  ///< β free, one more linear parameter, projected onto its physical range [0, 2ζωn]
  automatic,  ///< estimated where the log carries it (std β̂ ≤ ζ̂ω̂n), else DampingMechanism::midpoint
};

inline const char* to_string(DampingFit f) noexcept {
  switch (f) {
    case DampingFit::declared: return "declared";
    case DampingFit::estimated: return "estimated";
    case DampingFit::automatic: return "automatic";
  }
  return "unknown";
}

/// Whether the fit models a second mode (see "A second mode" in the file comment).
enum class SecondMode {
  off,        ///< one mode: the model above
  on,         ///< two modes, y = g (Γ1 r1 + (1 − Γ1) r2) + o (one mode if the two-mode fit fails)
  automatic,  ///< two modes where the log resolves a second one that explains significantly more, else one
};

inline const char* to_string(SecondMode m) noexcept {
  switch (m) {
    case SecondMode::off: return "off";
    case SecondMode::on: return "on";
    case SecondMode::automatic: return "automatic";
  }
  return "unknown";
}

/// The two-mode model's shares Γ1, Γ2 = 1 − Γ1 (see "A second mode" in the file comment).
enum class SecondModeShare {
  chain,  ///< Γ1 = ω2² / (ω2² − ω1²): the payload measured at the end of a two-link chain (a hook and its load)
  free,   ///< Γ1 one more linear parameter (any measured point of any two-mode plant)
};

inline const char* to_string(SecondModeShare s) noexcept {
  switch (s) {
    case SecondModeShare::chain: return "chain";
    case SecondModeShare::free: return "free";
  }
  return "unknown";
}

template <typename Scalar>
struct IdentifyOptions {
  DampingMechanism damping = DampingMechanism::midpoint;  ///< β; midpoint when not known (driven_mode.hpp)
  /// declared: β from `damping`; estimated / automatic: `damping` is not used
  /// (automatic falls back to the midpoint).
  DampingFit damping_fit = DampingFit::declared;
  InitialState initial_state = InitialState::estimate;
  bool offset_known = false;            ///< false: a constant offset o is estimated
  bool scale_known = true;              ///< false: the gain g of the measurement is estimated
  std::optional<Scalar> known_damping;  ///< set to estimate ωn alone
  /// Trolley velocity before t_0 (with InitialState::rest: the impulse at t_0 is
  /// the jump from it to the first interval's velocity). 0: the trolley was stopped.
  Scalar initial_trolley_velocity = Scalar(0);
  /// Only the samples with window.first ≤ t ≤ window.second are fitted.
  std::optional<std::pair<Scalar, Scalar>> window;
  int max_iterations = 100;
  /// Outlier rejection in robust standard deviations (≤ 0: off): after a fit the
  /// samples with |residual| > outlier_threshold · 1.4826 · median |residual| are
  /// dropped and the fit repeated, at most three rounds (as refined_estimator.hpp).
  Scalar outlier_threshold = Scalar(0);
  /// A second mode of the same input (a hook-and-payload rig): off (the model
  /// above), on, or automatic (the file comment's test).
  SecondMode second_mode = SecondMode::off;
  /// The two-mode model's share of the first mode: chain (its frequencies fix
  /// it: the payload of a hook-and-payload rig) or free (file comment).
  SecondModeShare second_mode_share = SecondModeShare::chain;
};

enum class IdentifyStatus {
  valid,                 ///< ωn > 0, 0 ≤ ζ < 1, covariance finite
  no_excitation,         ///< the Jacobian is rank-deficient: the log does not tell the parameters apart
  not_converged,         ///< no fit converged inside the domain (ωn > 0, |ζ| < 1)
  damping_out_of_range,  ///< ζ̂ ≥ 1 (no oscillatory mode)
  too_short,             ///< fewer samples (inside the window, after outlier rejection) than p + 2
};

inline const char* to_string(IdentifyStatus s) noexcept {
  switch (s) {
    case IdentifyStatus::valid: return "valid";
    case IdentifyStatus::no_excitation: return "no_excitation";
    case IdentifyStatus::not_converged: return "not_converged";
    case IdentifyStatus::damping_out_of_range: return "damping_out_of_range";
    case IdentifyStatus::too_short: return "too_short";
  }
  return "unknown";
}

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
  Scalar initial_position = 0;        ///< r(t_0) (0 with InitialState::rest)
  Scalar initial_velocity = 0;        ///< r'(t_0⁺)
  Scalar noise_std = nan;             ///< s = √(cost / (n − p))
  std::size_t samples = 0;            ///< samples fitted (inside the window, outliers excluded)
  std::size_t outliers = 0;           ///< samples rejected as outliers
  int parameters = 0;                 ///< p
  int iterations = 0;                 ///< Levenberg–Marquardt steps, all starts and rounds
  bool damping_clamped = false;       ///< ζ̂ < 0 was projected onto ζ = 0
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
  Scalar second_zeta = nan;                     ///< ζ2 = ζ̂1 ω̂1 / ω̂2, held (the first mode's decay rate)
  /// Γ1, the first mode's share of the unit response (Γ2 = 1 − Γ1), and its std:
  /// 1 / 0 for the one-mode fit. participation_from_frequencies: the chain's
  /// Γ1 = ω̂2² / (ω̂2² − ω̂1²) (SecondModeShare::chain; false: fitted).
  Scalar participation = 1, participation_std = 0;
  bool participation_from_frequencies = false;
  /// SecondMode::automatic: the test statistic (ω̂1,two − ω̂1,one)² / (σ²two − σ²one)
  /// (file comment, "A second mode") and its χ²₁ p-value (NaN when the two-mode
  /// fit was not tried or failed).
  Scalar second_mode_statistic = nan, second_mode_p_value = nan;
  IdentifyStatus status = IdentifyStatus::not_converged;
  bool valid() const noexcept { return status == IdentifyStatus::valid; }
};

/// Largest capacity of a ModeIdentifier: 2^20 samples (as max_refined_capacity
/// of refined_estimator.hpp).
inline constexpr std::size_t max_identifier_capacity = std::size_t(1) << 20;

/// The standard deviation reported for ω̂n when the fit's ζ̂ < 0 is clamped to
/// ζ = 0 (ω̂n itself stays the unconstrained least-squares estimate, unbiased).
///
/// The fit gives (ω̂, ζ̂) with standard deviations (σω, σζ) and correlation ρ:
/// to first order a bivariate normal around the truth. Given the true ζ,
/// ω̂ − ωn is normal with mean ρ σω/σζ · (ζ̂ − ζ) and standard deviation
/// σc = σω √(1 − ρ²) (the ζ-known fit). Within the runs with ζ̂ < 0 the mean
/// does not vanish: they are the runs whose ζ̂ fell below the truth, so with
/// |ρ| near 1 the interval ω̂ ± 1.96 σω misses the truth far more often than 5 %
/// (0.74 measured on a random trolley motion). The reported interval
/// ω̂ ± 1.96 σ̂ instead holds every shift ρ σω (ζ − ζ̂)/σζ of a plausible ζ in
/// [0, ζup] and the conditional noise, combined in quadrature:
///   1.96 σ̂ = √((1.96 σc)² + (|ρ| σω (ζup − ζ̂)/σζ)²).
/// Plausible is judged within the clamped runs, where x = −ζ̂/σζ > 0 follows the
/// normal truncated to ζ̂ < 0 (a = ζ/σζ its shift): the exact bound at 95 %,
/// Φ(−a − x) = 0.05 Φ(−a), is approximated by the line through its values at
/// a = 0 (x = 1.96) and a = ½ (x = 1.66):
///   ζup = max(0, κ ζ̂ + q σζ),  κ = 1.661, q = 3.256,
/// which, simulated on the bivariate normal model, holds the truth in 0.95–0.97
/// of the clamped runs for ζ ≤ σζ/2, 0.94 at ζ = σζ and 0.91–0.93 at ζ = 1.5 σζ,
/// for ρ from 0.3 to 0.98 (fewer than 7 % of all runs are clamped beyond);
/// tests/test_identify.cpp measures it on the rig (docs/accuracy.md).
/// (The midpoint of the union of the conditional intervals as the estimate,
/// instead of ω̂, covers as well but biases ω̂ by up to 0.57 of its bound.)
template <typename Scalar>
Scalar clamped_damping_wn_std(Scalar wn_std, Scalar zeta, Scalar zeta_std, Scalar correlation) noexcept {
  using std::abs;
  using std::sqrt;
  constexpr Scalar z95 = Scalar(1.959963984540054), slope = Scalar(1.661073185737670),
                   intercept = Scalar(3.255643619731046);
  if (!(zeta_std > Scalar(0)) || !(wn_std > Scalar(0)) || !(zeta < Scalar(0))) return wn_std;
  const Scalar rho = std::min(abs(correlation), Scalar(1));
  const Scalar x = -zeta / zeta_std;                                    // > 0
  const Scalar reach = x + std::max(Scalar(0), intercept - slope * x);  // (ζup − ζ̂)/σζ
  const Scalar conditional = z95 * sqrt(std::max(Scalar(0), Scalar(1) - rho * rho));
  const Scalar shift = rho * reach;
  return wn_std * sqrt(conditional * conditional + shift * shift) / z95;
}

/// The standard deviation reported for an estimate whose error is normal with
/// std σ about a bias of unknown size |b| ≤ bias_bound (a held midpoint β:
/// IdentifyResult::damping_bias_bound): the half-width h of the interval that
/// holds the truth with probability 95 % at the worst bias |b| = bias_bound,
///   Φ((h − b)/σ) − Φ((−h − b)/σ) = 0.95,
/// divided by 1.96, so that ±1.96 σ̂ is that interval (a smaller |b| is covered
/// more often). h = 1.96 σ at b = 0 and tends to b + 1.645 σ for b ≫ σ; the
/// root, in [max(1.96 σ, b + 1.645 σ), b + 1.96 σ], by bisection (60 halvings).
/// σ itself where bias_bound ≤ 0 or either is not finite.
template <typename Scalar>
Scalar bias_bounded_std(Scalar std_dev, Scalar bias_bound) noexcept {
  using std::erfc;
  using std::isfinite;
  using std::sqrt;
  constexpr Scalar z95 = Scalar(1.959963984540054), z90 = Scalar(1.644853626951472);
  if (!(bias_bound > Scalar(0)) || !(std_dev > Scalar(0)) || !isfinite(std_dev) || !isfinite(bias_bound))
    return std_dev;
  const Scalar b = bias_bound / std_dev;  // in units of σ
  const auto miss = [b](Scalar h) {       // P(outside ±h) at the bias b, minus 5 %: decreasing in h
    return Scalar(0.5) * (erfc((h - b) / sqrt(Scalar(2))) + erfc((h + b) / sqrt(Scalar(2)))) - Scalar(0.05);
  };
  Scalar low = std::max(z95, b + z90), high = b + z95;
  for (int i = 0; i < 60 && low < high; ++i) {
    const Scalar mid = Scalar(0.5) * (low + high);
    (miss(mid) > Scalar(0) ? low : high) = mid;
  }
  return std_dev * high / z95;
}

namespace detail {

/// The arithmetic of the fit: double for float samples (the normal equations
/// square the condition number), Scalar otherwise.
template <typename Scalar>
using IdentifyReal = std::conditional_t<std::is_same<Scalar, float>::value, double, Scalar>;

inline constexpr int identify_max_parameters = 8;
template <typename Real>
using IdMat = Eigen::Matrix<Real, Eigen::Dynamic, Eigen::Dynamic, 0, identify_max_parameters, identify_max_parameters>;
template <typename Real>
using IdVec = Eigen::Matrix<Real, Eigen::Dynamic, 1, 0, identify_max_parameters, 1>;

/// Tag of the unchecked ModeIdentifier constructor.
struct Unchecked {};
inline constexpr Unchecked unchecked{};

/// exp(λh), λ = −α + iωd (the free mode's eigenvalue), for a sequence of interval
/// lengths h: reused while h changes by no more than `same` (the rounding of the
/// sample times themselves); otherwise, while |λ(h − h_ref)| ≤ series_limit, the
/// value at the reference length h_ref (the last one computed by exp/cos/sin)
/// times the Taylor series of exp(λ(h − h_ref)), summed to rounding; else by
/// exp/cos/sin, which becomes the new reference. Jittered sampling then costs no
/// trigonometric call per sample.
template <typename Real>
class IntervalExponential {
 public:
  IntervalExponential(Real alpha, Real wd, Real wn, Real same) noexcept
      : alpha_(alpha), wd_(wd), wn_(wn), same_(same) {}

  /// Sets (re, im) = exp(λh); false if they are those of the previous call.
  bool operator()(Real h, Real& re, Real& im) noexcept {
    using std::abs;
    if (abs(h - h_) <= same_) {
      re = re_;
      im = im_;
      return false;
    }
    const Real d = h - h_ref_;
    if (wn_ * abs(d) <= series_limit) {
      const Real xr = -alpha_ * d, xi = wd_ * d;
      Real sr = 1, si = 0, tr = 1, ti = 0;
      for (int j = 1; j <= max_terms; ++j) {  // term *= x / j
        const Real inv = Real(1) / Real(j);
        const Real nr = (tr * xr - ti * xi) * inv;
        ti = (tr * xi + ti * xr) * inv;
        tr = nr;
        sr += tr;
        si += ti;
        if (abs(tr) + abs(ti) <= std::numeric_limits<Real>::epsilon() * Real(0.25)) break;  // |sum| ≈ 1
      }
      re = re_ref_ * sr - im_ref_ * si;
      im = re_ref_ * si + im_ref_ * sr;
    } else {
      using std::cos;
      using std::exp;
      using std::sin;
      const Real e = exp(-alpha_ * h);
      re = e * cos(wd_ * h);
      im = e * sin(wd_ * h);
      h_ref_ = h;
      re_ref_ = re;
      im_ref_ = im;
    }
    h_ = h;
    re_ = re;
    im_ = im;
    return true;
  }

 private:
  static constexpr Real series_limit = Real(0.25);
  static constexpr int max_terms = 24;  ///< 0.25^24/24! < 1e-37
  Real alpha_, wd_, wn_, same_;
  Real h_ = std::numeric_limits<Real>::quiet_NaN(), re_ = 0, im_ = 0;
  Real h_ref_ = std::numeric_limits<Real>::infinity(), re_ref_ = 0, im_ref_ = 0;
};

/// e^{−αh}(cos ωd h, sin ωd h) as numbers of type T: plain for Real; for a dual
/// number with the derivatives d(re + i·im) = h (re + i·im) dλ, dλ = −dα + i dωd.
template <typename Real>
void exponential_as(Real, Real re, Real im, const Real&, const Real&, Real& ec, Real& es) noexcept {
  ec = re;
  es = im;
}
template <typename Real, int P>
void exponential_as(Real h, Real re, Real im, const Dual<Real, P>& alpha, const Dual<Real, P>& wd, Dual<Real, P>& ec,
                    Dual<Real, P>& es) noexcept {
  ec.v = re;
  es.v = im;
  for (int j = 0; j < P; ++j) {
    const Real lr = -alpha.d[j], li = wd.d[j];
    ec.d[j] = h * (re * lr - im * li);
    es.d[j] = h * (re * li + im * lr);
  }
}

/// The driven mode's three responses (driven_mode_responses() of driven_mode.hpp)
/// at samples 0 … m−1 of a window, handed to visit(k, forced, free_r, free_v)
/// one sample at a time. h[k], velocity[k]: the length and the trolley's
/// velocity of the interval (t_k, t_{k+1}); `same`: see IntervalExponential.
/// The forced response follows the recursion of driven_mode.hpp; the free ones
/// are the first row of the transition over τ = t_k − t_0, from
/// z = e^{λτ} (z ← z · e^{λh} per interval): φr = Re z + (α/ωd) Im z,
/// φv = Im z / ωd, and in dual numbers dz = τ z dλ.
/// The interval exponentials e^{λh_k} of one sweep, kept for the next sweep at
/// the same (ωn, ζ) (the dual-number pass that follows the plain one).
template <typename Real>
struct ExponentialCache {
  Real* re = nullptr;
  Real* im = nullptr;
  Real wn = std::numeric_limits<Real>::quiet_NaN(), zeta = std::numeric_limits<Real>::quiet_NaN();
};

/// With velocity_response, visit(k, forced, free_r, free_v, w) also receives w,
/// the response to −x_i' alone (r'' + 2ζωn r' + ωn² r = −x_i', from rest): the
/// forced response with input damping β is then forced + β w (forced computed
/// with beta_fraction = 0), linear in β.
template <bool velocity_response = false, typename T, typename Real, typename Visit>
void sweep_driven_mode(const Real* h, const Real* velocity, std::size_t m, const T& wn, const T& zeta,
                       Real beta_fraction, Real initial_trolley_velocity, Real same, Visit&& visit,
                       ExponentialCache<Real>* cache = nullptr) noexcept {
  using std::sqrt;
  const T alpha = zeta * wn;
  const T wd = wn * sqrt(T(Real(1)) - zeta * zeta);
  const T inv_wd = T(Real(1)) / wd;
  const T alpha_wd = alpha * inv_wd, wn2_wd = wn * wn * inv_wd;
  const T beta_wn2 = T(Real(2) * beta_fraction) * zeta / wn;  // β / ωn²
  IntervalExponential<Real> exponential(value_of(alpha), value_of(wd), value_of(wn), same);
  // read the cache if it holds this (ωn, ζ), else fill it
  const bool cached = cache && cache->re && cache->wn == value_of(wn) && cache->zeta == value_of(zeta);
  if (cache && cache->re && !cached) {
    cache->wn = value_of(wn);
    cache->zeta = value_of(zeta);
  }
  T r(Real(0)), v(Real(0));
  T p11(Real(1)), p12(Real(0)), p21(Real(0)), p22(Real(1)), ec(Real(1)), es(Real(0)), zr_t, zi_t;
  Real zr = 1, zi = 0, tau = 0;  // e^{λτ}
  Real previous_velocity = initial_trolley_velocity;
  T rw(Real(0)), vw(Real(0));  // the velocity response (velocity_response only)
  T inv_wn2(Real(0));
  if constexpr (velocity_response) {
    inv_wn2 = T(Real(1)) / (wn * wn);
    visit(std::size_t(0), r, T(Real(1)), T(Real(0)), rw);
  } else {
    visit(std::size_t(0), r, T(Real(1)), T(Real(0)));
  }
  for (std::size_t k = 0; k + 1 < m; ++k) {
    const Real vk = velocity[k];
    v -= T(vk - previous_velocity);  // the acceleration impulse at t_k
    previous_velocity = vk;
    Real re, im;
    bool changed;
    if (cached) {
      re = cache->re[k];
      im = cache->im[k];
      changed = k == 0 || re != cache->re[k - 1] || im != cache->im[k - 1];
    } else {
      changed = exponential(h[k], re, im);
      if (cache && cache->re) {
        cache->re[k] = re;
        cache->im[k] = im;
      }
    }
    if (changed) {
      exponential_as(h[k], re, im, alpha, wd, ec, es);
      const T a_s = alpha_wd * es;
      p11 = ec + a_s;
      p12 = inv_wd * es;
      p21 = -(wn2_wd * es);
      p22 = ec - a_s;
    }
    const T particular = -(beta_wn2 * T(vk));
    r -= particular;
    const T r1 = p11 * r + p12 * v;
    v = p21 * r + p22 * v;
    r = r1 + particular;
    const Real nr = zr * re - zi * im;
    zi = zr * im + zi * re;
    zr = nr;
    tau += h[k];
    exponential_as(tau, zr, zi, alpha, wd, zr_t, zi_t);
    if constexpr (velocity_response) {
      const T particular_w = -(inv_wn2 * T(vk));
      rw -= particular_w;
      const T rw1 = p11 * rw + p12 * vw;
      vw = p21 * rw + p22 * vw;
      rw = rw1 + particular_w;
      visit(k + 1, r, zr_t + alpha_wd * zi_t, inv_wd * zi_t, rw);
    } else {
      visit(k + 1, r, zr_t + alpha_wd * zi_t, inv_wd * zi_t);
    }
  }
}

/// The least-squares problem of the fit over one window of samples, on
/// caller-owned buffers (no allocation). θ = (ωn, [ζ], [g], [g·r(t_0), g·r'(t_0⁺)], [o], [g·β]):
/// the non-linear part (ωn[, ζ]) is fitted by Levenberg–Marquardt on the cost
/// with the linear part c at its least-squares optimum (variable projection,
/// Kaufman's Gauss–Newton step: the Schur complement of the full normal
/// matrix). A point costs two sweeps over the samples, each accumulating its
/// part of the Gram matrix: one in plain numbers (the responses: c and the
/// cost), one in dual numbers (the model's derivatives at that c). With the
/// input damping estimated (set_input_damping_estimated()), g·β is one more
/// linear parameter: the column of the velocity response w (sweep_driven_mode()).
template <typename Scalar>
class DrivenModeProblem {
 public:
  using Real = IdentifyReal<Scalar>;
  using Mat = IdMat<Real>;
  using Vec = IdVec<Real>;
  using D = Dual<Real, 2>;
  /// Gram matrix (upper triangle) over the kept samples of u = (f, φr, φv, 1, y, w)
  /// and of the model's derivatives ∂m/∂ωn, ∂m/∂ζ (w: only with β estimated).
  using Gram = Eigen::Matrix<Real, 8, 8>;
  using LinMat = Eigen::Matrix<Real, Eigen::Dynamic, Eigen::Dynamic, 0, 5, 5>;
  using LinVec = Eigen::Matrix<Real, Eigen::Dynamic, 1, 0, 5, 1>;

  /// t, y, xi: the window's m samples; h, velocity: m − 1 elements, filled here;
  /// keep (m, may be null: all kept) marks the samples fitted; cache_re,
  /// cache_im (m − 1 elements, may be null) keep a sweep's interval exponentials.
  /// options.damping_fit: estimated starts with β estimated; declared and
  /// automatic with β declared (automatic: the midpoint).
  DrivenModeProblem(const Scalar* t, const Scalar* y, const Scalar* xi, std::size_t m, Real* h, Real* velocity,
                    const unsigned char* keep, const IdentifyOptions<Scalar>& o, Real* cache_re = nullptr,
                    Real* cache_im = nullptr) noexcept
      : y_(y), m_(m), h_(h), velocity_(velocity), keep_(keep) {
    cache_.re = cache_re;
    cache_.im = cache_im;
    using std::abs;
    fit_scale_ = !o.scale_known;
    fit_state_ = o.initial_state == InitialState::estimate;
    fit_offset_ = !o.offset_known;
    if (o.known_damping) zeta_held_ = Real(*o.known_damping);
    nonlinear_ = zeta_held_ ? 1 : 2;
    declared_fraction_ = o.damping_fit == DampingFit::declared ? input_damping_fraction<Real>(o.damping) : Real(0.5);
    initial_velocity_ = Real(o.initial_trolley_velocity);
    set_input_damping_estimated(o.damping_fit == DampingFit::estimated);
    for (std::size_t k = 0; k + 1 < m; ++k) {
      h_[k] = Real(t[k + 1]) - Real(t[k]);
      velocity_[k] = (Real(xi[k + 1]) - Real(xi[k])) / h_[k];
    }
    const Real largest_time = m > 0 ? std::max(abs(Real(t[0])), abs(Real(t[m - 1]))) : Real(0);
    span_ = m > 0 ? Real(t[m - 1]) - Real(t[0]) : Real(0);
    // Sample times are known to their rounding: intervals that differ by less are the same.
    same_ = Real(4) * std::numeric_limits<Scalar>::epsilon() * largest_time;
  }

  /// β free (one more linear parameter) or the declared fraction; the sums and
  /// the interval exponentials kept stay valid (they do not depend on β).
  void set_input_damping_estimated(bool on) noexcept {
    estimate_beta_ = on;
    beta_fraction_ = on ? Real(0) : declared_fraction_;
    q_ = 0;
    if (fit_scale_) basis_[q_++] = F;
    if (fit_state_) {
      basis_[q_++] = R;
      basis_[q_++] = V;
    }
    if (fit_offset_) basis_[q_++] = One;
    if (on) basis_[q_++] = W;
  }
  bool input_damping_estimated() const noexcept { return estimate_beta_; }

  int parameters() const noexcept { return nonlinear_ + q_; }
  int nonlinear() const noexcept { return nonlinear_; }
  bool damping_held() const noexcept { return zeta_held_.has_value(); }
  Real held_damping() const noexcept { return zeta_held_ ? *zeta_held_ : Real(0); }
  Real zeta_of(const Vec& theta) const noexcept { return zeta_held_ ? *zeta_held_ : theta(1); }

  /// The responses' part of the Gram matrix (u × u) at (ωn, ζ), one sweep in plain numbers.
  void responses(Real wn, Real zeta, Gram& g) const noexcept {
    if (estimate_beta_)
      responses_with<true>(wn, zeta, g);
    else
      responses_with<false>(wn, zeta, g);
  }

  /// Variable projection on plain numbers (the grid): the cost with the linear
  /// parameters at their optimum at (wn[i], ζ), i < count, several frequencies per
  /// sweep (the arithmetic of responses(), interleaved so that the compiler can
  /// use vector registers). With β estimated the grid takes the midpoint (it only
  /// needs the basins).
  void project(const Real* wn, std::size_t count, Real zeta, Real* cost) const noexcept {
    const std::size_t whole = count - count % lanes;
    for (std::size_t i = 0; i < whole; i += lanes) project_lanes(wn + i, zeta, cost + i);
    if (whole == count) return;
    // the rest, padded with copies of the last frequency
    std::array<Real, lanes> w, c;
    for (std::size_t l = 0; l < lanes; ++l) w[l] = wn[std::min(whole + l, count - 1)];
    project_lanes(w.data(), zeta, c.data());
    for (std::size_t i = whole; i < count; ++i) cost[i] = c[i - whole];
  }

  /// The derivatives' part of the Gram matrix (∂m/∂θ × (u, ∂m/∂θ)) at the
  /// non-linear parameters θ and the linear ones c, one sweep in dual numbers.
  void derivatives(const Vec& theta, const LinVec& c, Gram& g) const noexcept {
    if (estimate_beta_)
      derivatives_with<true>(theta, c, g);
    else
      derivatives_with<false>(theta, c, g);
  }

  /// The linear parameters c at their least-squares optimum for the responses'
  /// sums; returns the cost.
  Real solve_linear(const Gram& g, LinVec& c) const noexcept {
    using std::isfinite;
    using std::sqrt;
    const Real s = fit_scale_ ? Real(0) : Real(1);  // target τ = y − s·f
    const Real tt = at(g, Y, Y) - Real(2) * s * at(g, F, Y) + s * s * at(g, F, F);
    c.resize(q_);
    if (q_ == 0) return isfinite(tt) ? std::max(tt, Real(0)) : std::numeric_limits<Real>::infinity();
    LinMat a(q_, q_);
    LinVec rhs(q_), scale(q_);
    for (int i = 0; i < q_; ++i) {
      const Real d = at(g, basis_[i], basis_[i]);
      scale(i) = d > Real(0) ? Real(1) / sqrt(d) : Real(0);
    }
    for (int i = 0; i < q_; ++i) {
      rhs(i) = scale(i) * (at(g, basis_[i], Y) - s * at(g, basis_[i], F));
      for (int j = 0; j < q_; ++j) a(i, j) = scale(i) * scale(j) * at(g, basis_[i], basis_[j]);
    }
    const Eigen::LDLT<LinMat> ldlt(a);
    const LinVec u = ldlt.solve(rhs);
    c = scale.cwiseProduct(u);
    const Real cost = tt - rhs.dot(u);
    return isfinite(cost) && c.allFinite() ? std::max(cost, Real(0)) : std::numeric_limits<Real>::infinity();
  }

  /// The full normal matrix JᵀJ (p × p, θ's order) and Jᵀr from the sums at θ
  /// and c (derivatives() at the same c); returns the cost Σ r² (from the sums).
  Real full(const Gram& g, const LinVec& c, Mat& normal, Vec& gradient) const noexcept {
    using std::isfinite;
    const int p = parameters(), n = nonlinear_;
    const Coefficients k = coefficients(c);
    constexpr int columns[5] = {F, R, V, One, W};
    const Real weight[5] = {k.f, k.r, k.v, k.offset, k.w};  // the model Σ weight_j u_columns[j]
    const auto r_dot = [&](int column) {                    // rᵀ(column), r = y − model
      Real v = at(g, column, Y);
      for (int j = 0; j < 5; ++j) v -= weight[j] * at(g, column, columns[j]);
      return v;
    };
    Real cost = at(g, Y, Y);
    for (int i = 0; i < 5; ++i) {
      cost -= Real(2) * weight[i] * at(g, columns[i], Y);
      for (int j = 0; j < 5; ++j) cost += weight[i] * weight[j] * at(g, columns[i], columns[j]);
    }
    normal.resize(p, p);
    gradient.resize(p);
    for (int j = 0; j < n; ++j) {
      for (int l = j; l < n; ++l) normal(j, l) = normal(l, j) = at(g, Dw + j, Dw + l);
      for (int i = 0; i < q_; ++i) normal(j, n + i) = normal(n + i, j) = at(g, Dw + j, basis_[i]);
      gradient(j) = r_dot(Dw + j);
    }
    for (int i = 0; i < q_; ++i) {
      for (int l = i; l < q_; ++l) normal(n + i, n + l) = normal(n + l, n + i) = at(g, basis_[i], basis_[l]);
      gradient(n + i) = r_dot(basis_[i]);
    }
    return isfinite(cost) && normal.allFinite() && gradient.allFinite() ? std::max(cost, Real(0))
                                                                        : std::numeric_limits<Real>::infinity();
  }

  /// One Levenberg–Marquardt pass on the non-linear parameters (variable
  /// projection): the cost at the linear optimum, the reduced normal matrix (the
  /// Schur complement of the full one) and gradient. Keeps the sums and c.
  Real pass(const Vec& theta, Mat& normal, Vec& gradient) noexcept {
    responses(theta(0), zeta_of(theta), last_gram_);
    const Real cost = solve_linear(last_gram_, last_c_);
    if (!(cost < std::numeric_limits<Real>::infinity())) return cost;
    derivatives(theta, last_c_, last_gram_);
    Mat n_full;
    Vec g_full;
    full(last_gram_, last_c_, n_full, g_full);
    const int n = nonlinear_;
    normal = n_full.topLeftCorner(n, n);
    gradient = g_full.head(n);
    if (q_ > 0) {
      // Schur complement with the column-equilibrated linear block
      LinMat b = n_full.bottomRightCorner(q_, q_);
      LinVec scale(q_);
      for (int i = 0; i < q_; ++i) scale(i) = b(i, i) > Real(0) ? Real(1) / std::sqrt(b(i, i)) : Real(0);
      b = scale.asDiagonal() * b * scale.asDiagonal();
      const Eigen::LDLT<LinMat> ldlt(b);
      for (int j = 0; j < n; ++j) {
        const LinVec cj = scale.cwiseProduct(n_full.block(n, j, q_, 1));
        const LinVec sj = ldlt.solve(cj);
        for (int l = 0; l < n; ++l) normal(j, l) -= scale.cwiseProduct(n_full.block(n, l, q_, 1)).dot(sj);
      }
    }
    using std::isfinite;
    return normal.allFinite() && gradient.allFinite() ? cost : std::numeric_limits<Real>::infinity();
  }
  const Gram& last_gram() const noexcept { return last_gram_; }
  const LinVec& last_linear() const noexcept { return last_c_; }

  /// The full θ from the non-linear parameters and the linear ones.
  Vec full_parameters(const Vec& theta, const LinVec& c) const noexcept {
    Vec all(parameters());
    all.head(nonlinear_) = theta.head(nonlinear_);
    all.tail(q_) = c;
    return all;
  }

  /// The linear parameters c for given values of the nuisance parameters (and of
  /// β, rad/s, used with β estimated).
  LinVec linear_for(Real scale, Real initial_position, Real initial_velocity, Real offset,
                    Real input_damping = Real(0)) const noexcept {
    LinVec c(q_);
    for (int i = 0; i < q_; ++i) switch (basis_[i]) {
        case F: c(i) = scale; break;
        case R: c(i) = scale * initial_position; break;
        case V: c(i) = scale * initial_velocity; break;
        case One: c(i) = offset; break;
        default: c(i) = scale * input_damping; break;
      }
    return c;
  }

  /// ωn > 0, −0.9 < ζ < 0.99, and a free response that grows (ζ < 0) by less than
  /// e^max_growth over the window (beyond, the sums lose every digit to cancellation).
  bool in_domain(const Vec& theta) const noexcept {
    using std::isfinite;
    const Real z = zeta_of(theta);
    return theta(0) > Real(0) && isfinite(theta(0)) && z > Real(-0.9) && z < Real(0.99) &&
           -z * theta(0) * span_ < max_growth;
  }

  /// Σ r² over the kept samples computed from the residuals themselves (the
  /// sums' cost cancels digits when the fit is close); r stored in `out` if given.
  Real residual_cost(const Vec& theta, const LinVec& c, Real* out = nullptr) const noexcept {
    const Coefficients k = coefficients(c);
    Real cost = 0;
    const auto add = [&](std::size_t i, Real r) {
      if (out) out[i] = r;
      if (!keep_ || keep_[i]) cost += r * r;
    };
    if (estimate_beta_)
      sweep_driven_mode<true>(
          h_, velocity_, m_, theta(0), zeta_of(theta), beta_fraction_, initial_velocity_, same_,
          [&](std::size_t i, Real f, Real a, Real b, Real w) {
            add(i, Real(y_[i]) - (k.f * f + k.r * a + k.v * b + k.w * w + k.offset));
          },
          &cache_);
    else
      sweep_driven_mode(
          h_, velocity_, m_, theta(0), zeta_of(theta), beta_fraction_, initial_velocity_, same_,
          [&](std::size_t i, Real f, Real a, Real b) {
            add(i, Real(y_[i]) - (k.f * f + k.r * a + k.v * b + k.offset));
          },
          &cache_);
    using std::isfinite;
    return isfinite(cost) ? cost : std::numeric_limits<Real>::infinity();
  }

  /// The covariance of all p parameters, σ² (JᵀJ)⁻¹ from the column-equilibrated
  /// normal matrix (the parameters have different units: rank deficiency shows
  /// as a tiny pivot); false when it is (numerically) singular.
  bool covariance(const Mat& normal, Real s2, Mat& cov) const noexcept {
    using std::sqrt;
    const int p = parameters();
    Vec scale(p);
    for (int i = 0; i < p; ++i) scale(i) = normal(i, i) > Real(0) ? Real(1) / sqrt(normal(i, i)) : Real(0);
    const Mat scaled = scale.asDiagonal() * normal * scale.asDiagonal();
    const Eigen::SelfAdjointEigenSolver<Mat> eig(scaled);
    const Real smallest = eig.eigenvalues().minCoeff(), largest = eig.eigenvalues().maxCoeff();
    if (eig.info() != Eigen::Success || !(scale.minCoeff() > Real(0)) || !(smallest > Real(1e-14) * largest))
      return false;
    cov = scale.asDiagonal() * eig.eigenvectors() * eig.eigenvalues().cwiseInverse().asDiagonal() *
          eig.eigenvectors().transpose() * scale.asDiagonal() * s2;
    return true;
  }

  /// With β estimated: at θ (non-linear parameters) with the linear ones at
  /// their optimum there, for the noise variance s2 (one sweep in plain and one
  /// in dual numbers), var(β̂), and the variance of the declared constraint's
  /// violation d̂ = β̂ − 2fζ̂ω̂n (f the declared fraction) and its covariance with
  /// ω̂n; false if the information is singular. A fit that holds d = 0 while the
  /// truth has d = δ is shifted, to first order, by −δ cov(ω̂n, d̂)/var(d̂) (the
  /// constrained least-squares estimate: the free one projected onto d = 0 in
  /// the metric of the information).
  bool input_damping_moments_at(const Vec& theta, Real s2, Real& beta_variance, Real& constraint_variance,
                                Real& wn_constraint_covariance, Real& zeta_constraint_covariance) const noexcept {
    Gram g;
    LinVec c;
    responses(theta(0), zeta_of(theta), g);
    if (!(solve_linear(g, c) < std::numeric_limits<Real>::infinity())) return false;
    derivatives(theta, c, g);
    Mat normal, cov;
    Vec gradient;
    full(g, c, normal, gradient);
    if (!normal.allFinite() || !covariance(normal, s2, cov)) return false;
    const Vec a = input_damping_gradient(full_parameters(theta, c));
    beta_variance = std::max(Real(a.dot(cov * a)), Real(0));
    Vec d = a;  // ∂d̂/∂θ
    d(0) -= Real(2) * declared_fraction_ * zeta_of(theta);
    if (nonlinear_ == 2) d(1) -= Real(2) * declared_fraction_ * theta(0);
    const Vec cd = cov * d;
    constraint_variance = std::max(Real(d.dot(cd)), Real(0));
    wn_constraint_covariance = cd(0);
    zeta_constraint_covariance = nonlinear_ == 2 ? cd(1) : Real(0);
    return true;
  }

  /// Fills the result from the solution θ (all p parameters; normal = JᵀJ there);
  /// `kept` samples fitted. With β estimated, β̂ outside [0, 2ζ̂ω̂n] is projected
  /// onto it and the std of ω̂n widened as for ζ̂ < 0 (clamped_damping_wn_std()).
  void fill(IdentifyResult<Scalar>& r, const Vec& theta, const Mat& normal, Real cost,
            std::size_t kept) const noexcept {
    using std::sqrt;
    const int p = parameters();
    r.samples = kept;
    r.parameters = p;
    const Real wn = theta(0), zeta = zeta_of(theta);
    r.wn = Scalar(wn);
    r.zeta = Scalar(zeta);
    const Real noise = sqrt(std::max(cost, Real(0)) / (Real(kept) - Real(p)));
    r.noise_std = Scalar(noise);
    Mat cov;
    if (!covariance(normal, noise * noise, cov)) {
      r.status = IdentifyStatus::no_excitation;
      return;
    }
    const Real wn_std = sqrt(cov(0, 0));
    r.wn_std = Scalar(wn_std);
    r.zeta_std = Scalar(nonlinear_ == 2 ? sqrt(cov(1, 1)) : Real(0));
    if (nonlinear_ == 2) r.wn_zeta_correlation = Scalar(cov(0, 1) / (wn_std * sqrt(cov(1, 1))));
    const Real g = fit_scale_ ? theta(nonlinear_) : Real(1);
    for (int i = 0; i < q_; ++i) {
      const int c = nonlinear_ + i;
      switch (basis_[i]) {
        case F:
          r.scale = Scalar(g);
          r.scale_std = Scalar(sqrt(cov(c, c)));
          break;
        case R: r.initial_position = Scalar(theta(c) / g); break;
        case V: r.initial_velocity = Scalar(theta(c) / g); break;
        case One:
          r.offset = Scalar(theta(c));
          r.offset_std = Scalar(sqrt(cov(c, c)));
          break;
        default: break;
      }
    }
    r.unclamped_zeta = r.zeta;
    r.unclamped_wn_std = r.wn_std;
    r.input_damping_estimated = estimate_beta_;
    if (!estimate_beta_) {
      r.input_damping_fraction = Scalar(beta_fraction_);
      r.input_damping_fraction_std = Scalar(0);
      r.input_damping = Scalar(Real(2) * beta_fraction_ * zeta * wn);
      r.input_damping_std = Scalar(0);
      r.unclamped_input_damping = r.input_damping;
    } else {
      // β̂ = (g·β)/g; its gradient a over θ, var = aᵀ C a (delta method)
      const Vec a = input_damping_gradient(theta);
      const Real beta = theta(nonlinear_ + q_ - 1) / g;
      const Real beta_std = sqrt(std::max(Real(a.dot(cov * a)), Real(0)));
      r.unclamped_input_damping = Scalar(beta);
      r.input_damping_std = Scalar(beta_std);
      // the two constraints β ≥ 0 and e = 2ζωn − β ≥ 0, each a normal estimate
      // correlated with ω̂n: the projection of clamped_damping_wn_std()
      Vec e = -a;
      e(0) += Real(2) * zeta;
      if (nonlinear_ == 2) e(1) += Real(2) * wn;
      const Real upper = Real(2) * zeta * wn - beta;
      Real projected = beta;
      const auto widen = [&](Real value, const Vec& grad) {
        const Real s = sqrt(std::max(Real(grad.dot(cov * grad)), Real(0)));
        const Real rho = s > Real(0) ? Real((cov * grad)(0)) / (wn_std * s) : Real(0);
        r.wn_std = Scalar(clamped_damping_wn_std<Real>(wn_std, value, s, rho));
        r.input_damping_clamped = true;
      };
      if (beta < Real(0)) {
        projected = 0;
        widen(beta, a);
      } else if (upper < Real(0)) {
        projected = std::max(Real(2) * zeta * wn, Real(0));
        widen(upper, e);
      }
      r.input_damping = Scalar(projected);
      if (zeta > Real(0)) {
        const Real f = projected / (Real(2) * zeta * wn), f_free = beta / (Real(2) * zeta * wn);
        Vec af = a / (Real(2) * zeta * wn);
        af(0) -= f_free / wn;
        if (nonlinear_ == 2) af(1) -= f_free / zeta;
        r.input_damping_fraction = Scalar(f);
        r.input_damping_fraction_std = Scalar(sqrt(std::max(Real(af.dot(cov * af)), Real(0))));
      }
    }
    using std::isfinite;
    if (!(wn > Real(0)) || !isfinite(wn_std))
      r.status = IdentifyStatus::not_converged;
    else if (!(zeta < Real(1)))
      r.status = IdentifyStatus::damping_out_of_range;
    else
      r.status = IdentifyStatus::valid;
  }

 private:
  /// Indices into Gram.
  enum : int { F = 0, R = 1, V = 2, One = 3, Y = 4, W = 5, Dw = 6, Dz = 7 };
  static constexpr std::size_t lanes = 8;
  /// The grid's interval exponentials: the series up to |λd| ≤ 0.25, truncated
  /// below 1e-5 (an error that only moves a grid cost, never a basin).
  static constexpr Real grid_series_limit = Real(0.25), grid_series_tolerance = Real(1e-5);

  /// ∂β̂/∂θ for β̂ = θ_W / g (all p parameters; β estimated).
  Vec input_damping_gradient(const Vec& theta) const noexcept {
    Vec a = Vec::Zero(parameters());
    const int w = nonlinear_ + q_ - 1;
    const Real g = fit_scale_ ? theta(nonlinear_) : Real(1);
    a(w) = Real(1) / g;
    if (fit_scale_) a(nonlinear_) = -theta(w) / (g * g);
    return a;
  }

  template <bool with_w>
  void responses_with(Real wn, Real zeta, Gram& g) const noexcept {
    Real ff = 0, fa = 0, fb = 0, f1 = 0, fy = 0, aa = 0, ab = 0, a1 = 0, ay = 0, bb = 0, b1 = 0, by = 0, n1 = 0, y1 = 0,
         yy = 0;
    Real fw = 0, aw = 0, bw = 0, w1 = 0, wy = 0, ww = 0;
    const auto add = [&](std::size_t k, Real f, Real a, Real b) {
      if (keep_ && !keep_[k]) return false;
      const Real y = Real(y_[k]);
      ff += f * f;
      fa += f * a;
      fb += f * b;
      f1 += f;
      fy += f * y;
      aa += a * a;
      ab += a * b;
      a1 += a;
      ay += a * y;
      bb += b * b;
      b1 += b;
      by += b * y;
      n1 += Real(1);
      y1 += y;
      yy += y * y;
      return true;
    };
    if constexpr (with_w)
      sweep_driven_mode<true>(
          h_, velocity_, m_, wn, zeta, beta_fraction_, initial_velocity_, same_,
          [&](std::size_t k, Real f, Real a, Real b, Real w) {
            if (!add(k, f, a, b)) return;
            fw += f * w;
            aw += a * w;
            bw += b * w;
            w1 += w;
            wy += w * Real(y_[k]);
            ww += w * w;
          },
          &cache_);
    else
      sweep_driven_mode(
          h_, velocity_, m_, wn, zeta, beta_fraction_, initial_velocity_, same_,
          [&](std::size_t k, Real f, Real a, Real b) { add(k, f, a, b); }, &cache_);
    g.setZero();
    g.template topLeftCorner<5, 5>() << ff, fa, fb, f1, fy, 0, aa, ab, a1, ay, 0, 0, bb, b1, by, 0, 0, 0, n1, y1, 0, 0,
        0, 0, yy;
    if constexpr (with_w) {
      g(F, W) = fw;
      g(R, W) = aw;
      g(V, W) = bw;
      g(One, W) = w1;
      g(Y, W) = wy;
      g(W, W) = ww;
    }
  }

  template <bool with_w>
  void derivatives_with(const Vec& theta, const LinVec& c, Gram& g) const noexcept {
    const Real wn = theta(0), zeta = zeta_of(theta);
    const Coefficients k = coefficients(c);
    // ∂ω·(f, φr, φv, 1, y, ∂ω, ∂ζ), ∂ζ·(f, φr, φv, 1, y, ∂ζ), ∂ω·w, ∂ζ·w
    Real sums[15] = {};
    const auto add = [&](std::size_t i, Real dw, Real dz, Real f, Real a, Real b) {
      const Real y = Real(y_[i]);
      sums[0] += dw * f;
      sums[1] += dw * a;
      sums[2] += dw * b;
      sums[3] += dw;
      sums[4] += dw * y;
      sums[5] += dw * dw;
      sums[6] += dw * dz;
      sums[7] += dz * f;
      sums[8] += dz * a;
      sums[9] += dz * b;
      sums[10] += dz;
      sums[11] += dz * y;
      sums[12] += dz * dz;
    };
    const D w0 = D::variable(wn, 0), z0 = zeta_held_ ? D(zeta) : D::variable(zeta, 1);
    if constexpr (with_w)
      sweep_driven_mode<true>(
          h_, velocity_, m_, w0, z0, beta_fraction_, initial_velocity_, same_,
          [&](std::size_t i, const D& f, const D& a, const D& b, const D& w) {
            if (keep_ && !keep_[i]) return;
            const Real dw = k.f * f.d[0] + k.r * a.d[0] + k.v * b.d[0] + k.w * w.d[0];
            const Real dz = k.f * f.d[1] + k.r * a.d[1] + k.v * b.d[1] + k.w * w.d[1];
            add(i, dw, dz, f.v, a.v, b.v);
            sums[13] += dw * w.v;
            sums[14] += dz * w.v;
          },
          &cache_);
    else
      sweep_driven_mode(
          h_, velocity_, m_, w0, z0, beta_fraction_, initial_velocity_, same_,
          [&](std::size_t i, const D& f, const D& a, const D& b) {
            if (keep_ && !keep_[i]) return;
            const Real dw = k.f * f.d[0] + k.r * a.d[0] + k.v * b.d[0];
            const Real dz = k.f * f.d[1] + k.r * a.d[1] + k.v * b.d[1];
            add(i, dw, dz, f.v, a.v, b.v);
          },
          &cache_);
    for (int j = 0; j < 5; ++j) {
      g(j, Dw) = sums[j];
      g(j, Dz) = sums[7 + j];
    }
    g(W, Dw) = sums[13];
    g(W, Dz) = sums[14];
    g(Dw, Dw) = sums[5];
    g(Dw, Dz) = sums[6];
    g(Dz, Dz) = sums[12];
  }

  /// responses() and the projection at `lanes` frequencies in one sweep.
  void project_lanes(const Real* wn, Real zeta, Real* cost) const noexcept {
    using std::sqrt;
    using L = std::array<Real, lanes>;
    L alpha, wd, inv_wd, alpha_wd, wn2_wd, beta_wn2, r{}, v{}, zr, zi, p11, p12, p21, p22, re{}, im{};
    L re_ref{}, im_ref{};  // e^{λ h_ref}, the last interval computed by exp/cos/sin (IntervalExponential)
    Real h_ref = std::numeric_limits<Real>::infinity(), wn_max = 0;
    const Real root = sqrt(Real(1) - zeta * zeta);
    for (std::size_t l = 0; l < lanes; ++l) {
      alpha[l] = zeta * wn[l];
      wd[l] = wn[l] * root;
      inv_wd[l] = Real(1) / wd[l];
      alpha_wd[l] = alpha[l] * inv_wd[l];
      wn2_wd[l] = wn[l] * wn[l] * inv_wd[l];
      beta_wn2[l] = Real(2) * declared_fraction_ * zeta / wn[l];
      wn_max = std::max(wn_max, wn[l]);
      zr[l] = 1;
      zi[l] = 0;
      p11[l] = p22[l] = 1;
      p12[l] = p21[l] = 0;
    }
    // sums of (f, φr, φv) × (f, φr, φv, 1, y), per lane; n, Σy, Σy² shared
    L ff{}, fa{}, fb{}, f1{}, fy{}, aa{}, ab{}, a1{}, ay{}, bb{}, b1{}, by{};
    Real n1 = 0, y1 = 0, yy = 0;
    L f{}, a, b{};
    a.fill(Real(1));
    Real previous_velocity = initial_velocity_, h_last = std::numeric_limits<Real>::quiet_NaN();
    for (std::size_t k = 0; k < m_; ++k) {
      if (k > 0) {  // advance over (t_{k−1}, t_k)
        const Real vk = velocity_[k - 1], jump = vk - previous_velocity, hk = h_[k - 1];
        previous_velocity = vk;
        using std::abs;
        if (!(abs(hk - h_last) <= same_)) {  // a new interval length (all lanes)
          h_last = hk;
          const Real d = hk - h_ref;
          if (wn_max * abs(d) <= grid_series_limit) {
            // e^{λh} = e^{λh_ref} · e^{λd}, the series to grid_series_tolerance (the
            // grid only needs the basins): terms while (ωmax |d|)^j / j! is above it
            int terms = 0;
            for (Real term = 1, x = wn_max * abs(d); term > grid_series_tolerance && terms < 24;)
              term *= x / Real(++terms);
            L sr, si, tr, ti;
            sr.fill(Real(1));
            tr.fill(Real(1));
            si.fill(Real(0));
            ti.fill(Real(0));
            for (int j = 1; j <= terms; ++j) {
              const Real inv = Real(1) / Real(j);
              for (std::size_t l = 0; l < lanes; ++l) {
                const Real xr = -alpha[l] * d, xi = wd[l] * d;
                const Real nr = (tr[l] * xr - ti[l] * xi) * inv;
                ti[l] = (tr[l] * xi + ti[l] * xr) * inv;
                tr[l] = nr;
                sr[l] += tr[l];
                si[l] += ti[l];
              }
            }
            for (std::size_t l = 0; l < lanes; ++l) {
              re[l] = re_ref[l] * sr[l] - im_ref[l] * si[l];
              im[l] = re_ref[l] * si[l] + im_ref[l] * sr[l];
            }
          } else {
            using std::cos;
            using std::exp;
            using std::sin;
            for (std::size_t l = 0; l < lanes; ++l) {
              const Real e = exp(-alpha[l] * hk);
              re_ref[l] = re[l] = e * cos(wd[l] * hk);
              im_ref[l] = im[l] = e * sin(wd[l] * hk);
            }
            h_ref = hk;
          }
          for (std::size_t l = 0; l < lanes; ++l) {
            const Real a_s = alpha_wd[l] * im[l];
            p11[l] = re[l] + a_s;
            p12[l] = inv_wd[l] * im[l];
            p21[l] = -(wn2_wd[l] * im[l]);
            p22[l] = re[l] - a_s;
          }
        }
        for (std::size_t l = 0; l < lanes; ++l) {
          v[l] -= jump;
          const Real particular = -(beta_wn2[l] * vk);
          const Real rp = r[l] - particular;
          const Real r1 = p11[l] * rp + p12[l] * v[l];
          v[l] = p21[l] * rp + p22[l] * v[l];
          r[l] = r1 + particular;
          const Real nr = zr[l] * re[l] - zi[l] * im[l];
          zi[l] = zr[l] * im[l] + zi[l] * re[l];
          zr[l] = nr;
          f[l] = r[l];
          a[l] = zr[l] + alpha_wd[l] * zi[l];
          b[l] = inv_wd[l] * zi[l];
        }
      }
      if (keep_ && !keep_[k]) continue;
      const Real y = Real(y_[k]);
      n1 += Real(1);
      y1 += y;
      yy += y * y;
      for (std::size_t l = 0; l < lanes; ++l) {
        ff[l] += f[l] * f[l];
        fa[l] += f[l] * a[l];
        fb[l] += f[l] * b[l];
        f1[l] += f[l];
        fy[l] += f[l] * y;
        aa[l] += a[l] * a[l];
        ab[l] += a[l] * b[l];
        a1[l] += a[l];
        ay[l] += a[l] * y;
        bb[l] += b[l] * b[l];
        b1[l] += b[l];
        by[l] += b[l] * y;
      }
    }
    for (std::size_t l = 0; l < lanes; ++l) {
      Gram g = Gram::Zero();
      g.template topLeftCorner<5, 5>() << ff[l], fa[l], fb[l], f1[l], fy[l], 0, aa[l], ab[l], a1[l], ay[l], 0, 0, bb[l],
          b1[l], by[l], 0, 0, 0, n1, y1, 0, 0, 0, 0, yy;
      LinVec c;
      cost[l] = solve_linear(g, c);
    }
  }

  /// The model's coefficients of (f, φr, φv, 1, w) for the linear parameters c.
  struct Coefficients {
    Real f, r, v, offset, w;
  };
  Coefficients coefficients(const LinVec& c) const noexcept {
    Coefficients k{Real(1), Real(0), Real(0), Real(0), Real(0)};
    for (int i = 0; i < q_; ++i) switch (basis_[i]) {
        case F: k.f = c(i); break;
        case R: k.r = c(i); break;
        case V: k.v = c(i); break;
        case One: k.offset = c(i); break;
        default: k.w = c(i); break;
      }
    return k;
  }

  static Real at(const Gram& g, int i, int j) noexcept { return i <= j ? g(i, j) : g(j, i); }

  const Scalar* y_;
  std::size_t m_;
  Real* h_;
  Real* velocity_;
  const unsigned char* keep_;
  bool fit_scale_ = false, fit_state_ = false, fit_offset_ = false, estimate_beta_ = false;
  std::optional<Real> zeta_held_;
  int nonlinear_ = 2, q_ = 0;
  std::array<int, 5> basis_{};                   ///< the linear parameters' columns of u
  static constexpr Real max_growth = Real(9.2);  ///< e^9.2 ≈ 1e4
  /// β / (2ζωn) of the sweeps (0 with β estimated: f is then the acceleration's
  /// response alone) and of the declared model (the grid's, also with β estimated).
  Real beta_fraction_ = 0, declared_fraction_ = 0;
  Real initial_velocity_ = 0, same_ = 0, span_ = 0;
  Gram last_gram_ = Gram::Zero();
  mutable ExponentialCache<Real> cache_;
  LinVec last_c_;
};

/// Upper tail of the χ² distribution with k ≥ 1 degrees of freedom at x
/// (closed form for integer k: a finite sum, with erfc for odd k).
template <typename Real>
Real chi_square_tail(Real x, int k) noexcept {
  using std::erfc;
  using std::exp;
  using std::sqrt;
  if (!(x > Real(0))) return Real(1);
  const Real half = x / Real(2);
  Real sum = 0;
  if (k % 2 == 0) {
    Real term = exp(-half);
    for (int j = 0; j < k / 2; ++j) {
      sum += term;
      term *= half / Real(j + 1);
    }
  } else {
    sum = erfc(sqrt(half));
    Real term = Real(2) * sqrt(half / pi<Real>) * exp(-half);  // (x/2)^{1/2} e^{−x/2} / Γ(3/2)
    for (int j = 0; j < (k - 1) / 2; ++j) {
      sum += term;
      term *= half / (Real(j) + Real(1.5));
    }
  }
  return std::min(std::max(sum, Real(0)), Real(1));
}

/// The least-squares problem of the two-mode fit (file comment, "A second
/// mode") over one window, on caller-owned buffers (no allocation). Non-linear
/// θ = (ω1, [ζ1], ω2) with ζ2 = ζ1 ω1 / ω2 held (equal decay rates); linear c =
/// ([Γ1] or [g Γ1, g Γ2], [the free responses' coefficients of both modes], [o]).
/// A point costs two sweeps in dual numbers (the first mode's kept in `store`,
/// 9 values per sample, and reused while (ω1, ζ1) do not change) that accumulate
/// the Gram matrix of the 20 signals s = (u1, ∂u1, u2, ∂u2, 1, y), u = (f, φr, φv)
/// and ∂ their derivatives in (ω, ζ) of that mode; every product the fit needs
/// (the linear solve, JᵀJ, Jᵀr, the cost) is a quadratic form in it.
template <typename Scalar>
class TwoModeProblem {
 public:
  using Real = IdentifyReal<Scalar>;
  static constexpr int signals = 20, max_linear = 7, max_parameters = 10;
  /// At most this many values of ω1 in grid().
  static constexpr std::size_t max_grid_rows = 9;
  using D = Dual<Real, 2>;
  using Gram = Eigen::Matrix<Real, signals, signals>;
  using Signal = Eigen::Matrix<Real, signals, 1>;
  using Columns = Eigen::Matrix<Real, signals, Eigen::Dynamic, 0, signals, max_parameters>;
  using Mat = Eigen::Matrix<Real, Eigen::Dynamic, Eigen::Dynamic, 0, max_parameters, max_parameters>;
  using Vec = Eigen::Matrix<Real, Eigen::Dynamic, 1, 0, max_parameters, 1>;
  using NlMat = IdMat<Real>;
  using NlVec = IdVec<Real>;
  using LinMat = Eigen::Matrix<Real, Eigen::Dynamic, Eigen::Dynamic, 0, max_linear, max_linear>;
  using LinVec = Eigen::Matrix<Real, Eigen::Dynamic, 1, 0, max_linear, 1>;

  /// t, y, xi: the window's m samples; h, velocity (m − 1) filled here; keep
  /// (may be null); store: 9 m values. beta_fraction: β / (2ζωn) of both modes;
  /// w2_max: the largest ω2 of the domain.
  TwoModeProblem(const Scalar* t, const Scalar* y, const Scalar* xi, std::size_t m, Real* h, Real* velocity,
                 const unsigned char* keep, Real* store, const IdentifyOptions<Scalar>& o, Real beta_fraction,
                 Real w2_max) noexcept
      : y_(y),
        m_(m),
        h_(h),
        velocity_(velocity),
        keep_(keep),
        store_(store),
        fraction_(beta_fraction),
        w2_max_(w2_max) {
    using std::abs;
    fit_scale_ = !o.scale_known;
    fit_state_ = o.initial_state == InitialState::estimate;
    fit_offset_ = !o.offset_known;
    chain_ = o.second_mode_share == SecondModeShare::chain;
    if (o.known_damping) zeta_held_ = Real(*o.known_damping);
    nonlinear_ = zeta_held_ ? 2 : 3;
    q_ = share_columns() + (fit_state_ ? 4 : 0) + (fit_offset_ ? 1 : 0);
    initial_velocity_ = Real(o.initial_trolley_velocity);
    for (std::size_t k = 0; k + 1 < m; ++k) {
      h_[k] = Real(t[k + 1]) - Real(t[k]);
      velocity_[k] = (Real(xi[k + 1]) - Real(xi[k])) / h_[k];
    }
    const Real largest_time = m > 0 ? std::max(abs(Real(t[0])), abs(Real(t[m - 1]))) : Real(0);
    span_ = m > 0 ? Real(t[m - 1]) - Real(t[0]) : Real(0);
    same_ = Real(4) * std::numeric_limits<Scalar>::epsilon() * largest_time;
  }

  int parameters() const noexcept { return nonlinear_ + q_; }
  int nonlinear() const noexcept { return nonlinear_; }
  bool damping_held() const noexcept { return zeta_held_.has_value(); }
  Real zeta1(const NlVec& th) const noexcept { return zeta_held_ ? *zeta_held_ : th(1); }
  Real wn2(const NlVec& th) const noexcept { return th(nonlinear_ - 1); }
  Real zeta2(const NlVec& th) const noexcept { return zeta1(th) * th(0) / wn2(th); }
  /// SecondModeShare::chain: Γ1 = ω2² / (ω2² − ω1²) and its derivatives in ω1, ω2.
  static Real chain_share(Real w1, Real w2) noexcept { return w2 * w2 / (w2 * w2 - w1 * w1); }
  static Real chain_share_dw1(Real w1, Real w2) noexcept {
    const Real d = w2 * w2 - w1 * w1;
    return Real(2) * w1 * w2 * w2 / (d * d);
  }
  static Real chain_share_dw2(Real w1, Real w2) noexcept {
    const Real d = w2 * w2 - w1 * w1;
    return Real(-2) * w2 * w1 * w1 / (d * d);
  }

  /// ω1 > 0, −0.9 < ζ1 < 0.99, 1.2 ω1 < ω2 < w2_max, a growth below e^max_growth.
  bool in_domain(const NlVec& th) const noexcept {
    using std::isfinite;
    const Real z = zeta1(th), w1 = th(0), w2 = wn2(th);
    return w1 > Real(0) && isfinite(w1) && isfinite(w2) && z > Real(-0.9) && z < Real(0.99) && w2 > Real(1.2) * w1 &&
           w2 < w2_max_ && -z * w1 * span_ < max_growth;
  }

  /// The Gram matrix of the signals at θ (two sweeps; the first mode's reused
  /// from `store` if (ω1, ζ1) are those of the last call).
  void gram(const NlVec& th, Gram& g) noexcept {
    const Real w2 = wn2(th), z2 = zeta2(th);
    store_first_mode(th);
    g.setZero();
    Signal s;
    sweep_driven_mode(h_, velocity_, m_, D::variable(w2, 0), D::variable(z2, 1), fraction_, initial_velocity_, same_,
                      [&](std::size_t k, const D& f, const D& a, const D& b) {
                        if (keep_ && !keep_[k]) return;
                        for (int i = 0; i < 9; ++i) s(i) = store_[9 * k + static_cast<std::size_t>(i)];
                        s(F2) = f.v;
                        s(A2) = a.v;
                        s(B2) = b.v;
                        s(F2 + 3) = f.d[0];
                        s(F2 + 4) = f.d[1];
                        s(F2 + 5) = a.d[0];
                        s(F2 + 6) = a.d[1];
                        s(F2 + 7) = b.d[0];
                        s(F2 + 8) = b.d[1];
                        s(One) = 1;
                        s(Y) = Real(y_[k]);
                        g.template selfadjointView<Eigen::Upper>().rankUpdate(s);
                      });
    for (int i = 1; i < signals; ++i)
      for (int j = 0; j < i; ++j) g(i, j) = g(j, i);
  }

  /// The grid's costs (file comment): cost[r · stride + i] at (w1[r], ζ1 = z1,
  /// w2[i]) with the linear parameters at their optimum, from the signals' values
  /// alone (the linear solve needs no derivative); ∞ outside the domain. One real
  /// sweep per ω1 (its values into rows_store: 3 m per row) and per ω2; a point
  /// then costs the 9 products of the two modes' values per sample and an 8 × 8
  /// solve. For the grid only, ζ2 = z1 · w1_ref / ω2 in every row (the log barely
  /// carries ζ2, file comment; the fit from the starts holds ζ1 ω1 / ω2).
  void grid(const Real* w1, int rows, Real z1, Real w1_ref, const Real* w2, std::size_t columns, Real* rows_store,
            Real* cost, std::size_t stride) noexcept {
    using Small = Eigen::Matrix<Real, values, values>;
    if (zeta_held_) z1 = *zeta_held_;
    Small constant = Small::Zero();  // the blocks of 1 and y
    for (int r = 0; r < rows; ++r) {
      Real* u = rows_store + 3 * m_ * static_cast<std::size_t>(r);
      sweep_driven_mode(h_, velocity_, m_, w1[r], z1, fraction_, initial_velocity_, same_,
                        [&](std::size_t k, Real f, Real a, Real b) {
                          u[3 * k] = f;
                          u[3 * k + 1] = a;
                          u[3 * k + 2] = b;
                        });
    }
    for (std::size_t k = 0; k < m_; ++k) {
      if (keep_ && !keep_[k]) continue;
      const Real y = Real(y_[k]);
      constant(6, 6) += 1;
      constant(6, 7) += y;
      constant(7, 7) += y * y;
    }
    std::array<Small, max_grid_rows> row_blocks;  // the blocks of mode 1 with itself, 1 and y
    for (int r = 0; r < rows; ++r) {
      Small& g = row_blocks[static_cast<std::size_t>(r)];
      g.setZero();
      const Real* u = rows_store + 3 * m_ * static_cast<std::size_t>(r);
      for (std::size_t k = 0; k < m_; ++k) {
        if (keep_ && !keep_[k]) continue;
        const Real v[5] = {u[3 * k], u[3 * k + 1], u[3 * k + 2], Real(1), Real(y_[k])};
        for (int i = 0; i < 3; ++i)
          for (int j = i; j < 5; ++j) g(i, j < 3 ? j : j + 3) += v[i] * v[j];
      }
    }
    Columns l;
    Eigen::Matrix<Real, values, Eigen::Dynamic, 0, values, max_linear> l8(values, q_);
    Eigen::Matrix<Real, values, 1> t8;
    NlVec th(nonlinear_);
    if (nonlinear_ == 3) th(1) = z1;
    const auto restrict_to_values = [&]() {  // the columns and target at th, in the values' signals
      linear_columns(th, l);
      const Signal target = unit(Y) - fixed(th);
      for (int i = 0; i < values; ++i) {
        l8.row(i) = l.row(value_index[i]);
        t8(i) = target(value_index[i]);
      }
    };
    th(0) = w1_ref;
    th(nonlinear_ - 1) = Real(2) * w1_ref;
    restrict_to_values();  // free shares: the same at every point
    for (std::size_t c = 0; c < columns; ++c) {
      Small column = constant;  // the blocks of mode 2 with itself, 1 and y
      std::array<Eigen::Matrix<Real, 3, 3>, max_grid_rows> cross;
      for (int r = 0; r < rows; ++r) cross[static_cast<std::size_t>(r)].setZero();
      sweep_driven_mode(h_, velocity_, m_, w2[c], z1 * w1_ref / w2[c], fraction_, initial_velocity_, same_,
                        [&](std::size_t k, Real f, Real a, Real b) {
                          if (keep_ && !keep_[k]) return;
                          const Real v[5] = {f, a, b, Real(1), Real(y_[k])};
                          for (int i = 0; i < 3; ++i)
                            for (int j = i; j < 5; ++j) column(3 + i, 3 + j) += v[i] * v[j];
                          for (int r = 0; r < rows; ++r) {
                            const Real* u = rows_store + 3 * (m_ * static_cast<std::size_t>(r) + k);
                            Eigen::Matrix<Real, 3, 3>& x = cross[static_cast<std::size_t>(r)];
                            for (int i = 0; i < 3; ++i)
                              for (int j = 0; j < 3; ++j) x(i, j) += u[i] * v[j];
                          }
                        });
      th(nonlinear_ - 1) = w2[c];
      for (int r = 0; r < rows; ++r) {
        th(0) = w1[r];
        Real& out = cost[static_cast<std::size_t>(r) * stride + c];
        if (!in_domain(th)) {
          out = std::numeric_limits<Real>::infinity();
          continue;
        }
        Small g = column + row_blocks[static_cast<std::size_t>(r)];
        g.template block<3, 3>(0, 3) = cross[static_cast<std::size_t>(r)];
        if (chain_) restrict_to_values();  // Γ1 of this (ω1, ω2)
        out = solve_in(Small(g.template selfadjointView<Eigen::Upper>()), l8, t8);
      }
    }
  }

  /// The first mode's sweep (values and derivatives) into `store`, unless
  /// (ω1, ζ1) are those already stored.
  void store_first_mode(const NlVec& th) noexcept {
    const Real w1 = th(0), z1 = zeta1(th);
    if (!(stored_w1_ == w1 && stored_z1_ == z1)) {
      sweep_driven_mode(h_, velocity_, m_, D::variable(w1, 0), D::variable(z1, 1), fraction_, initial_velocity_, same_,
                        [&](std::size_t k, const D& f, const D& a, const D& b) {
                          Real* s = store_ + 9 * k;
                          s[0] = f.v;
                          s[1] = a.v;
                          s[2] = b.v;
                          s[3] = f.d[0];
                          s[4] = f.d[1];
                          s[5] = a.d[0];
                          s[6] = a.d[1];
                          s[7] = b.d[0];
                          s[8] = b.d[1];
                        });
      stored_w1_ = w1;
      stored_z1_ = z1;
    }
  }

  /// The linear parameters at their optimum at θ for its Gram matrix g; returns the cost.
  Real solve_linear(const NlVec& th, const Gram& g, LinVec& c) const noexcept {
    Columns l;
    linear_columns(th, l);
    return solve_in(g, l, Signal(unit(Y) - fixed(th)), &c);
  }

  /// Σ r² at the linear optimum for the Gram matrix g of some signals, the linear
  /// parameters' columns l and the fixed part's target in those signals; c if asked.
  template <typename G, typename L, typename T>
  Real solve_in(const G& g, const L& l, const T& target, LinVec* c_out = nullptr) const noexcept {
    using std::isfinite;
    using std::sqrt;
    const Real tt = target.dot(g * target);
    if (q_ == 0) {  // nothing linear (the chain's shares, scale, state and offset known)
      if (c_out) c_out->resize(0);
      return isfinite(tt) ? std::max(tt, Real(0)) : std::numeric_limits<Real>::infinity();
    }
    LinMat a = l.transpose() * g * l;
    LinVec rhs = l.transpose() * (g * target), scale(q_);
    for (int i = 0; i < q_; ++i) scale(i) = a(i, i) > Real(0) ? Real(1) / sqrt(a(i, i)) : Real(0);
    a = scale.asDiagonal() * a * scale.asDiagonal();
    rhs = scale.cwiseProduct(rhs);
    const Eigen::LDLT<LinMat> ldlt(a);
    const LinVec u = ldlt.solve(rhs);
    const LinVec c = scale.cwiseProduct(u);
    if (c_out) *c_out = c;
    const Real cost = tt - rhs.dot(u);
    return isfinite(cost) && c.allFinite() ? std::max(cost, Real(0)) : std::numeric_limits<Real>::infinity();
  }

  /// JᵀJ (p × p, θ then c) and Jᵀr at θ, c from the Gram matrix; returns Σ r².
  Real full(const Gram& g, const NlVec& th, const LinVec& c, Mat& normal, Vec& gradient) const noexcept {
    using std::isfinite;
    Columns j(signals, parameters()), l;
    derivative_columns(th, c, j);
    linear_columns(th, l);
    j.rightCols(q_) = l;
    const Signal r = unit(Y) - model(th, c);
    normal = j.transpose() * g * j;
    gradient = j.transpose() * (g * r);
    const Real cost = r.dot(g * r);
    return isfinite(cost) && normal.allFinite() && gradient.allFinite() ? std::max(cost, Real(0))
                                                                        : std::numeric_limits<Real>::infinity();
  }

  /// One Levenberg–Marquardt pass on θ (variable projection, Kaufman's step:
  /// the Schur complement of the full normal matrix). Keeps c and the Gram matrix.
  Real pass(const NlVec& th, NlMat& normal, NlVec& gradient) noexcept {
    gram(th, last_gram_);
    const Real cost = solve_linear(th, last_gram_, last_c_);
    if (!(cost < std::numeric_limits<Real>::infinity())) return cost;
    Mat n_full;
    Vec g_full;
    full(last_gram_, th, last_c_, n_full, g_full);
    const int n = nonlinear_;
    normal = n_full.topLeftCorner(n, n);
    gradient = g_full.head(n);
    if (q_ == 0) return normal.allFinite() && gradient.allFinite() ? cost : std::numeric_limits<Real>::infinity();
    LinMat b = n_full.bottomRightCorner(q_, q_);
    LinVec scale(q_);
    using std::sqrt;
    for (int i = 0; i < q_; ++i) scale(i) = b(i, i) > Real(0) ? Real(1) / sqrt(b(i, i)) : Real(0);
    b = scale.asDiagonal() * b * scale.asDiagonal();
    const Eigen::LDLT<LinMat> ldlt(b);
    for (int j = 0; j < n; ++j) {
      const LinVec sj = ldlt.solve(LinVec(scale.cwiseProduct(n_full.block(n, j, q_, 1))));
      for (int l = 0; l < n; ++l) normal(j, l) -= scale.cwiseProduct(n_full.block(n, l, q_, 1)).dot(sj);
    }
    return normal.allFinite() && gradient.allFinite() ? cost : std::numeric_limits<Real>::infinity();
  }
  const Gram& last_gram() const noexcept { return last_gram_; }
  const LinVec& last_linear() const noexcept { return last_c_; }

  /// Σ r² over the kept samples from the residuals themselves (the Gram
  /// matrix's cost cancels digits when the fit is close).
  Real residual_cost(const NlVec& th, const LinVec& c) noexcept {
    store_first_mode(th);
    const Signal k = model(th, c);
    Real cost = 0;
    sweep_driven_mode(h_, velocity_, m_, wn2(th), zeta2(th), fraction_, initial_velocity_, same_,
                      [&](std::size_t i, Real f, Real a, Real b) {
                        if (keep_ && !keep_[i]) return;
                        const Real* s = store_ + 9 * i;
                        const Real r = Real(y_[i]) - (k(F1) * s[0] + k(A1) * s[1] + k(B1) * s[2] + k(F2) * f +
                                                      k(A2) * a + k(B2) * b + k(One));
                        cost += r * r;
                      });
    using std::isfinite;
    return isfinite(cost) ? cost : std::numeric_limits<Real>::infinity();
  }

  /// σ²(JᵀJ)⁻¹ from the column-equilibrated normal matrix; false when singular.
  bool covariance(const Mat& normal, Real s2, Mat& cov) const noexcept {
    using std::sqrt;
    const int p = parameters();
    Vec scale(p);
    for (int i = 0; i < p; ++i) scale(i) = normal(i, i) > Real(0) ? Real(1) / sqrt(normal(i, i)) : Real(0);
    const Mat scaled = scale.asDiagonal() * normal * scale.asDiagonal();
    const Eigen::SelfAdjointEigenSolver<Mat> eig(scaled);
    const Real smallest = eig.eigenvalues().minCoeff(), largest = eig.eigenvalues().maxCoeff();
    if (eig.info() != Eigen::Success || !(scale.minCoeff() > Real(0)) || !(smallest > Real(1e-14) * largest))
      return false;
    cov = scale.asDiagonal() * eig.eigenvectors() * eig.eigenvalues().cwiseInverse().asDiagonal() *
          eig.eigenvectors().transpose() * scale.asDiagonal() * s2;
    return true;
  }

  /// The linear parameters for given values (for the Cramér–Rao bound): the
  /// gain g, Γ1, each mode's free response (r(t_0), r'(t_0⁺) of its unit-gain
  /// response), the offset.
  LinVec linear_for(Real scale, Real participation, Real r1, Real v1, Real r2, Real v2, Real offset) const noexcept {
    LinVec c(q_);
    int i = 0;
    const Real k1 = scale * participation, k2 = scale * (Real(1) - participation);
    if (chain_) {
      if (fit_scale_) c(i++) = scale;
    } else if (fit_scale_) {
      c(i++) = k1;
      c(i++) = k2;
    } else {
      c(i++) = participation;
    }
    if (fit_state_) {
      c(i++) = k1 * r1;
      c(i++) = k1 * v1;
      c(i++) = k2 * r2;
      c(i++) = k2 * v2;
    }
    if (fit_offset_) c(i++) = offset;
    return c;
  }

  /// Fills the result from θ, c and the full normal matrix there; `kept` samples.
  void fill(IdentifyResult<Scalar>& r, const NlVec& th, const LinVec& c, const Mat& normal, Real cost,
            std::size_t kept) const noexcept {
    using std::sqrt;
    const int p = parameters(), n = nonlinear_;
    r.samples = kept;
    r.parameters = p;
    r.second_mode = true;
    const Real w1 = th(0), z1 = zeta1(th);
    r.wn = Scalar(w1);
    r.zeta = Scalar(z1);
    r.second_wn = Scalar(wn2(th));
    r.second_zeta = Scalar(zeta2(th));
    const Real noise = sqrt(std::max(cost, Real(0)) / (Real(kept) - Real(p)));
    r.noise_std = Scalar(noise);
    Mat cov;
    if (!covariance(normal, noise * noise, cov)) {
      r.status = IdentifyStatus::no_excitation;
      return;
    }
    const Real wn_std = sqrt(cov(0, 0));
    r.wn_std = Scalar(wn_std);
    r.second_wn_std = Scalar(sqrt(cov(n - 1, n - 1)));
    r.zeta_std = Scalar(zeta_held_ ? Real(0) : sqrt(cov(1, 1)));
    r.wn_zeta_correlation = Scalar(zeta_held_ ? Real(0) : cov(0, 1) / (wn_std * sqrt(cov(1, 1))));
    const Signal k = model(th, c);
    int i = n;
    r.participation_from_frequencies = chain_;
    if (chain_) {
      // Γ1(ω1, ω2): its std by the delta method through ω̂1, ω̂2
      const Real w2 = wn2(th);
      Vec b = Vec::Zero(p);
      b(0) = chain_share_dw1(w1, w2);
      b(n - 1) = chain_share_dw2(w1, w2);
      r.participation = Scalar(chain_share(w1, w2));
      r.participation_std = Scalar(sqrt(std::max(Real(b.dot(cov * b)), Real(0))));
      if (fit_scale_) {
        r.scale = Scalar(c(0));
        r.scale_std = Scalar(sqrt(cov(i, i)));
        i += 1;
      }
    } else if (fit_scale_) {
      // g = c0 + c1, Γ1 = c0 / g (delta method)
      const Real g = c(0) + c(1);
      Vec a = Vec::Zero(p), b = Vec::Zero(p);
      a(i) = a(i + 1) = 1;
      b(i) = Real(1) / g - c(0) / (g * g);
      b(i + 1) = -c(0) / (g * g);
      r.scale = Scalar(g);
      r.scale_std = Scalar(sqrt(std::max(Real(a.dot(cov * a)), Real(0))));
      r.participation = Scalar(c(0) / g);
      r.participation_std = Scalar(sqrt(std::max(Real(b.dot(cov * b)), Real(0))));
      i += 2;
    } else {
      r.participation = Scalar(c(0));
      r.participation_std = Scalar(sqrt(cov(i, i)));
      i += 1;
    }
    if (fit_state_) {
      r.initial_position = Scalar(k(A1) / k(F1));
      r.initial_velocity = Scalar(k(B1) / k(F1));
      i += 4;
    }
    if (fit_offset_) {
      r.offset = Scalar(c(c.size() - 1));
      r.offset_std = Scalar(sqrt(cov(i, i)));
    }
    r.unclamped_zeta = r.zeta;
    r.unclamped_wn_std = r.wn_std;
    r.input_damping_estimated = false;
    r.input_damping_fraction = Scalar(fraction_);
    r.input_damping_fraction_std = Scalar(0);
    r.input_damping = Scalar(Real(2) * fraction_ * z1 * w1);
    r.input_damping_std = Scalar(0);
    r.unclamped_input_damping = r.input_damping;
    using std::isfinite;
    if (!(w1 > Real(0)) || !isfinite(wn_std))
      r.status = IdentifyStatus::not_converged;
    else if (!(z1 < Real(1)))
      r.status = IdentifyStatus::damping_out_of_range;
    else
      r.status = IdentifyStatus::valid;
  }

 private:
  /// Indices of the signals: mode 1's (f, φr, φv) then their (∂ω, ∂ζ) pairs, the same for mode 2, 1, y.
  enum : int { F1 = 0, A1 = 1, B1 = 2, F2 = 9, A2 = 10, B2 = 11, One = 18, Y = 19 };
  /// The grid's signals: the values (no derivative), in this order.
  static constexpr int values = 8;
  static constexpr int value_index[values] = {F1, A1, B1, F2, A2, B2, One, Y};
  static constexpr Real max_growth = Real(9.2);

  static Signal unit(int i) noexcept {
    Signal e = Signal::Zero();
    e(i) = 1;
    return e;
  }
  /// The columns of the shares: chain 1 (the gain) or 0; free 2 (g Γ1, g Γ2) or 1 (Γ1).
  int share_columns() const noexcept { return chain_ ? (fit_scale_ ? 1 : 0) : (fit_scale_ ? 2 : 1); }
  /// The part of the model without a linear parameter at θ: free, Γ2 = 1 − Γ1
  /// of f2 (as f2 − Γ1 f2); chain, Γ1 f1 + Γ2 f2 with the gain known.
  Signal fixed(const NlVec& th) const noexcept {
    if (fit_scale_) return Signal::Zero();
    if (!chain_) return unit(F2);
    const Real share = chain_share(th(0), wn2(th));
    return share * unit(F1) + (Real(1) - share) * unit(F2);
  }
  void linear_columns(const NlVec& th, Columns& l) const noexcept {
    l.setZero(signals, q_);
    int i = 0;
    if (chain_) {
      if (fit_scale_) {
        const Real share = chain_share(th(0), wn2(th));
        l(F1, i) = share;
        l(F2, i++) = Real(1) - share;
      }
    } else if (fit_scale_) {
      l(F1, i++) = 1;
      l(F2, i++) = 1;
    } else {
      l(F1, i) = 1;
      l(F2, i++) = -1;
    }
    if (fit_state_) {
      l(A1, i++) = 1;
      l(B1, i++) = 1;
      l(A2, i++) = 1;
      l(B2, i++) = 1;
    }
    if (fit_offset_) l(One, i++) = 1;
  }
  /// The model at θ as weights of the signals (its coefficients of f1, φr1, …, 1).
  Signal model(const NlVec& th, const LinVec& c) const noexcept {
    Columns l;
    linear_columns(th, l);
    return q_ > 0 ? Signal(fixed(th) + l * c) : fixed(th);
  }
  /// ∂model/∂θ as weights of the signals, into the first nonlinear_ columns of j:
  /// mode 2 through ζ2 = ζ1 ω1 / ω2 too, and the chain's Γ1(ω1, ω2) of f1 − f2.
  void derivative_columns(const NlVec& th, const LinVec& c, Columns& j) const noexcept {
    const Signal k = model(th, c);
    const Real w1 = th(0), z1 = zeta1(th), w2 = wn2(th), z2 = zeta2(th);
    Signal d1w = Signal::Zero(), d1z = Signal::Zero(), d2w = Signal::Zero(), d2z = Signal::Zero();
    for (int u = 0; u < 3; ++u) {  // f, φr, φv: ∂ω at 3 + 2u, ∂ζ at 4 + 2u
      d1w(3 + 2 * u) = k(F1 + u);
      d1z(4 + 2 * u) = k(F1 + u);
      d2w(F2 + 3 + 2 * u) = k(F2 + u);
      d2z(F2 + 4 + 2 * u) = k(F2 + u);
    }
    int i = 0;
    j.col(i++) = d1w + (z1 / w2) * d2z;
    if (!zeta_held_) j.col(i++) = d1z + (w1 / w2) * d2z;
    j.col(i) = d2w - (z2 / w2) * d2z;
    if (chain_) {
      const Real g = fit_scale_ ? c(0) : Real(1);
      const Signal split = g * (unit(F1) - unit(F2));
      j.col(0) += chain_share_dw1(w1, w2) * split;
      j.col(i) += chain_share_dw2(w1, w2) * split;
    }
  }

  const Scalar* y_;
  std::size_t m_;
  Real* h_;
  Real* velocity_;
  const unsigned char* keep_;
  Real* store_;
  Real fraction_, w2_max_;
  bool fit_scale_ = false, fit_state_ = false, fit_offset_ = false, chain_ = true;
  std::optional<Real> zeta_held_;
  int nonlinear_ = 3, q_ = 1;
  Real initial_velocity_ = 0, same_ = 0, span_ = 0;
  Real stored_w1_ = std::numeric_limits<Real>::quiet_NaN(), stored_z1_ = std::numeric_limits<Real>::quiet_NaN();
  Gram last_gram_ = Gram::Zero();
  LinVec last_c_;
};

}  // namespace detail

/// The fit of identify() on samples pushed one at a time, for the control loop:
/// buffers for `capacity` samples allocated at construction; push() and fit()
/// are noexcept and allocation-free.
template <typename Scalar>
class ModeIdentifier {
 public:
  using Real = detail::IdentifyReal<Scalar>;

  /// Buffers for `capacity` samples, allocated here only.
  /// @throws std::invalid_argument unless 8 ≤ capacity ≤ max_identifier_capacity.
  explicit ModeIdentifier(std::size_t capacity) : ModeIdentifier(checked_capacity(capacity), detail::unchecked) {}
  /// Any capacity ≥ 8, unchecked (identify() sizes one to its whole log).
  ModeIdentifier(std::size_t capacity, detail::Unchecked)
      : capacity_(std::max<std::size_t>(capacity, 8)),
        t_(capacity_),
        y_(capacity_),
        xi_(capacity_),
        h_(capacity_),
        velocity_(capacity_),
        residual_(capacity_),
        scratch_(capacity_),
        exp_re_(capacity_),
        exp_im_(capacity_),
        modes_(9 * capacity_),
        grid_rows_(3 * detail::TwoModeProblem<Scalar>::max_grid_rows * capacity_),
        keep_(capacity_) {}

  void clear() noexcept { n_ = 0; }

  /// Stores one sample; false (not stored) if full, non-finite, or t not after the previous one.
  /// A non-finite `relative` stores an input-only sample: the trolley's position
  /// at t shapes the input (e.g. the instant a move starts between two frames, or
  /// an encoder reading with the frame lost) but nothing is measured there.
  bool push(Scalar t, Scalar relative, Scalar trolley) noexcept {
    using std::isfinite;
    if (n_ >= capacity_ || !isfinite(t) || !isfinite(trolley)) return false;
    if (!isfinite(relative)) relative = std::numeric_limits<Scalar>::quiet_NaN();
    if (n_ > 0 && !(t > t_[n_ - 1])) return false;
    t_[n_] = t;
    y_[n_] = relative;
    xi_[n_] = trolley;
    ++n_;
    return true;
  }

  std::size_t size() const noexcept { return n_; }
  std::size_t capacity() const noexcept { return capacity_; }

  /// Fits the stored samples (those inside options.window if set); see the file
  /// comment. noexcept, allocation-free. The options are assumed validated by
  /// validate_identify_options() (the caller's job); too few samples for the
  /// parameters gives IdentifyStatus::too_short.
  /// @param wn_hint an extra Levenberg–Marquardt start (e.g. the pointwise eq. 21 estimate)
  IdentifyResult<Scalar> fit(const IdentifyOptions<Scalar>& options,
                             std::optional<Scalar> wn_hint = std::nullopt) noexcept {
    IdentifyResult<Scalar> r = fit_models(options, wn_hint);
    // β held at the midpoint: the bias bound |∂ω̂n/∂β| · ζ's reach · ω̂n in wn_std (IdentifyResult)
    using std::abs;
    using std::isfinite;
    if (r.valid() && !r.input_damping_estimated && isfinite(r.wn_input_damping_sensitivity) &&
        isfinite(r.zeta_input_damping_sensitivity)) {
      const Scalar zeta_reach =
          (std::max(r.zeta, Scalar(0)) + (isfinite(r.zeta_std) ? r.zeta_std : Scalar(0))) /
          std::max(Scalar(1) - abs(r.zeta_input_damping_sensitivity) * r.wn, Scalar(1) / Scalar(max_zeta_reach_factor));
      r.damping_bias_bound = abs(r.wn_input_damping_sensitivity) * zeta_reach * r.wn;
      r.wn_std = bias_bounded_std(r.wn_std, r.damping_bias_bound);
    }
    return r;
  }

  /// The bias bound's ζ reach (IdentifyResult::damping_bias_bound) is at most
  /// this many times ζ̂ + σζ (where |∂ζ̂/∂β| ω̂n nears 1 the log does not bound ζ).
  static constexpr double max_zeta_reach_factor = 10;

  /// The automatic second mode's level: the two-mode fit is kept when the
  /// one-mode ω̂1 differs from it significantly at this level (file comment).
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

 private:
  /// The one-mode fit, and the two-mode fit where options.second_mode asks for it.
  IdentifyResult<Scalar> fit_models(const IdentifyOptions<Scalar>& options, std::optional<Scalar> wn_hint) noexcept {
    IdentifyResult<Scalar> one = fit_one_mode(options, wn_hint);
    if (options.second_mode == SecondMode::off || !one.valid()) return one;
    if (options.second_mode == SecondMode::on) {
      IdentifyResult<Scalar> two = fit_two_modes(options, one);
      return two.valid() ? two : one;
    }
    // automatic: the test below on the free shares' fit, whichever the shares
    // (its law under a single mode is the standard one: one mode is Γ1 = 1 at
    // any ω2; the chain's fit is not nested so, and on a single pendulum a
    // spurious ω2 of 24–42 rad/s passed the test in 6 of 60 runs, against 0–3
    // with the free shares); the chain's fit is the result when it passes
    IdentifyOptions<Scalar> test_options = options;
    test_options.second_mode_share = SecondModeShare::free;
    IdentifyResult<Scalar> two = fit_two_modes(test_options, one);
    if (!two.valid()) return one;
    // automatic: the test of the file comment on the difference of the two ω̂1
    using std::isfinite;
    const Real one_std = Real(one.unclamped_wn_std), two_std = Real(two.unclamped_wn_std);
    const Real difference = Real(two.wn) - Real(one.wn);
    // var(ω̂1,two − ω̂1,one) = σ²two − σ²one when the one-mode fit is efficient
    // (H0); floored at a tenth of σ²two where the two are estimated alike
    const Real variance = std::max(two_std * two_std - one_std * one_std, Real(0.1) * two_std * two_std);
    const Real statistic = difference * difference / variance;
    const Real p_value = detail::chi_square_tail(statistic, 1);
    one.second_mode_statistic = two.second_mode_statistic = Scalar(statistic);
    one.second_mode_p_value = two.second_mode_p_value = Scalar(p_value);
    one.iterations = two.iterations;
    const Real cost_one = Real(one.noise_std) * Real(one.noise_std) * (Real(one.samples) - Real(one.parameters));
    const Real cost_two = Real(two.noise_std) * Real(two.noise_std) * (Real(two.samples) - Real(two.parameters));
    // one-sided: a pendulum's second mode enters with Γ2 < 0 (file comment),
    // and it must be resolved: Γ̂1 − 1 significant at the same level
    const Real share = Real(two.participation) - Real(1);  // −Γ2
    const bool resolved =
        share >= second_mode_resolution_z * Real(two.participation_std) && share >= Real(second_mode_min_share);
    if (!(isfinite(statistic) && p_value <= second_mode_significance && cost_two < cost_one && resolved)) return one;
    if (options.second_mode_share == SecondModeShare::free) return two;
    IdentifyResult<Scalar> chain = fit_two_modes(options, one);
    if (!chain.valid()) return two;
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

  /// The two-mode fit (file comment, "A second mode") from the one-mode fit
  /// `one` on the same window and kept samples: a grid of (ω1, ω2) about ω̂1 and
  /// above 1.5 ω̂1 with ζ1 at the one-mode ζ̂ within [0, max_grid_zeta],
  /// Levenberg–Marquardt on (ω1[, ζ1], ω2) from its two lowest local minima,
  /// the lowest cost wins.
  IdentifyResult<Scalar> fit_two_modes(const IdentifyOptions<Scalar>& options,
                                       const IdentifyResult<Scalar>& one) noexcept {
    using Problem = detail::TwoModeProblem<Scalar>;
    using NlVec = typename Problem::NlVec;
    using NlMat = typename Problem::NlMat;
    using std::isfinite;
    IdentifyResult<Scalar> two;
    std::size_t first = 0, last = n_;
    window_range(options, first, last);
    const std::size_t m = last - first;
    if (m < 2) return two;
    const Real span = Real(t_[last - 1]) - Real(t_[first]);
    const Real mean_h = span / Real(m - 1);
    const Real w2_max = Real(0.5) * pi<Real> / mean_h;  // half the Nyquist rate
    Real fraction = Real(0.5);                          // the midpoint, or the one-mode fit's β̂
    if (options.damping_fit == DampingFit::declared)
      fraction = input_damping_fraction<Real>(options.damping);
    else if (one.input_damping_estimated && isfinite(one.input_damping_fraction))
      fraction = Real(one.input_damping_fraction);
    Problem problem(t_.data() + first, y_.data() + first, xi_.data() + first, m, h_.data(), velocity_.data(),
                    keep_.data(), modes_.data(), options, fraction, w2_max);
    const int p = problem.parameters(), nl = problem.nonlinear();
    two.parameters = p;
    two.samples = one.samples;
    if (one.samples < static_cast<std::size_t>(p) + 3) {
      two.status = IdentifyStatus::too_short;
      return two;
    }
    // the grid (file comment): ω1 about the one-mode ω̂1, ζ1 at its ζ̂ within
    // [0, max_grid_zeta] and at 0, ω2 in steps of max(π/(4T), 5 %) from 1.5 ω̂1;
    // the lowest local minima (≤ their four neighbours) of the lower of the two
    // costs per point are the starts
    const Real zeta_fit = std::min(std::max(Real(one.unclamped_zeta), Real(0)), Real(max_grid_zeta));
    const Real lo = Real(1.5) * Real(one.wn), hi = std::min(Real(2) * pi<Real> * Real(25) / span, Real(0.9) * w2_max);
    std::array<Real, max_grid> w2{};
    std::size_t size = 0;
    for (Real w = lo; w <= hi && size < max_grid; w += std::max(pi<Real> / (Real(4) * span), Real(0.05) * w))
      w2[size++] = w;
    constexpr int rows = 2 * grid_w1_half_rows + 1;
    static_assert(static_cast<std::size_t>(rows) <= Problem::max_grid_rows, "the two-mode grid's rows");
    std::array<Real, rows> w1{};
    for (int r = 0; r < rows; ++r)
      w1[static_cast<std::size_t>(r)] = Real(one.wn) * (Real(1) + Real(r - grid_w1_half_rows) * Real(grid_w1_step));
    std::array<Real, rows * max_grid> cost{}, cost_low{};
    std::array<unsigned char, rows * max_grid> at_low{};
    problem.grid(w1.data(), rows, zeta_fit, Real(one.wn), w2.data(), size, grid_rows_.data(), cost.data(), max_grid);
    // and at ζ1 = 0 where ζ̂ decays the modes over the span by e^(−grid_zero_zeta_decay)
    // or more (the two grids differ): the better of the two per point
    if (nl == 3 && zeta_fit * Real(one.wn) * span >= Real(grid_zero_zeta_decay)) {
      problem.grid(w1.data(), rows, Real(0), Real(one.wn), w2.data(), size, grid_rows_.data(), cost_low.data(),
                   max_grid);
      for (std::size_t at = 0; at < cost.size(); ++at)
        if (cost_low[at] < cost[at] || !isfinite(cost[at])) {
          cost[at] = cost_low[at];
          at_low[at] = 1;
        }
    }
    NlVec theta(nl);
    std::array<std::size_t, max_two_mode_starts> minima{};  // r · max_grid + i, by cost
    std::size_t found = 0;
    for (int r = 0; r < rows; ++r) {
      for (std::size_t i = 0; i < size; ++i) {
        const std::size_t at = static_cast<std::size_t>(r) * max_grid + i;
        const Real c = cost[at];
        if (!isfinite(c)) continue;
        if ((i > 0 && cost[at - 1] < c) || (i + 1 < size && cost[at + 1] < c) || (r > 0 && cost[at - max_grid] < c) ||
            (r + 1 < rows && cost[at + max_grid] < c))
          continue;
        std::size_t place = found;  // insert into the sorted list of the best
        while (place > 0 && cost[minima[place - 1]] > c) --place;
        if (place >= max_two_mode_starts) continue;
        for (std::size_t j = std::min(found, max_two_mode_starts - 1); j > place; --j) minima[j] = minima[j - 1];
        minima[place] = at;
        found = std::min(found + 1, max_two_mode_starts);
      }
    }
    LevenbergMarquardtSettings<Real> settings;
    settings.step_tolerance = Real(1e-8);
    settings.cost_tolerance = Real(1e-10);
    settings.max_iterations = std::max(options.max_iterations, 1);
    const auto evaluate = [&](const NlVec& th, NlMat& nm, NlVec& gr) { return problem.pass(th, nm, gr); };
    const auto in_domain = [&](const NlVec& th) { return problem.in_domain(th); };
    NlVec best_theta;
    typename Problem::LinVec best_c;
    Real best_cost = std::numeric_limits<Real>::infinity();
    int iterations = one.iterations;
    for (std::size_t j = 0; j < found; ++j) {
      NlVec th = theta;
      if (nl == 3) th(1) = at_low[minima[j]] ? Real(0) : zeta_fit;
      th(0) = w1[minima[j] / max_grid];
      th(nl - 1) = w2[minima[j] % max_grid];
      NlMat normal(nl, nl);
      NlVec gradient(nl);
      Real c = 0;
      iterations += levenberg_marquardt(th, normal, gradient, c, evaluate, in_domain, settings);
      if (!isfinite(c)) continue;
      const typename Problem::LinVec at = problem.last_linear();
      c = problem.residual_cost(th, at);
      if (c < best_cost) {
        best_cost = c;
        best_theta = th;
        best_c = at;
      }
    }
    two.iterations = iterations;
    if (!isfinite(best_cost)) return two;
    typename Problem::Gram g;
    problem.gram(best_theta, g);
    typename Problem::Mat normal;
    typename Problem::Vec gradient;
    problem.full(g, best_theta, best_c, normal, gradient);
    problem.fill(two, best_theta, best_c, normal, best_cost, one.samples);
    two.wn_input_damping_sensitivity = one.wn_input_damping_sensitivity;  // β at the midpoint: fit()
    two.zeta_input_damping_sensitivity = one.zeta_input_damping_sensitivity;
    two.outliers = one.outliers;
    two.iterations = iterations;
    if (!problem.damping_held() && two.valid() && two.zeta < Scalar(0)) {
      two.wn_std =
          clamped_damping_wn_std<Scalar>(two.unclamped_wn_std, two.zeta, two.zeta_std, two.wn_zeta_correlation);
      two.zeta = Scalar(0);
      two.second_zeta = Scalar(0);
      two.damping_clamped = true;
      two.input_damping = Scalar(0);
    }
    return two;
  }

  /// The window's range [first, last) of the stored samples.
  void window_range(const IdentifyOptions<Scalar>& options, std::size_t& first, std::size_t& last) const noexcept {
    first = 0;
    last = n_;
    if (options.window) {
      while (first < n_ && !(t_[first] >= options.window->first)) ++first;
      last = first;
      while (last < n_ && t_[last] <= options.window->second) ++last;
    }
  }

  IdentifyResult<Scalar> fit_one_mode(const IdentifyOptions<Scalar>& options, std::optional<Scalar> wn_hint) noexcept {
    using Problem = detail::DrivenModeProblem<Scalar>;
    using Vec = typename Problem::Vec;
    using Mat = typename Problem::Mat;
    using LinVec = typename Problem::LinVec;
    using std::isfinite;
    IdentifyResult<Scalar> best;
    // the window: a contiguous range of the stored samples
    std::size_t first = 0, last = n_;
    window_range(options, first, last);
    const std::size_t m = last - first;
    std::size_t measured = 0;  // input-only samples (NaN relative) are never fitted
    for (std::size_t k = 0; k < m; ++k) {
      keep_[k] = std::isfinite(y_[first + k]) ? 1 : 0;
      measured += keep_[k];
    }
    Problem problem(t_.data() + first, y_.data() + first, xi_.data() + first, m, h_.data(), velocity_.data(),
                    keep_.data(), options, exp_re_.data(), exp_im_.data());
    const int p = problem.parameters(), nl = problem.nonlinear();
    best.parameters = p;
    best.samples = measured;
    if (measured < static_cast<std::size_t>(p) + 2) {
      best.status = IdentifyStatus::too_short;
      return best;
    }
    const Real zeta_start = problem.damping_held() ? problem.held_damping() : Real(0.02);

    // 1. the grid of ωn, its three lowest local minima
    const Real span = Real(t_[last - 1]) - Real(t_[first]);
    const std::size_t grid_size = start_frequencies(span, m);
    problem.project(grid_.data(), grid_size, zeta_start, grid_cost_.data());
    std::array<std::size_t, max_starts> minima{};
    std::size_t found = 0;
    for (std::size_t i = 0; i < grid_size; ++i) {
      const bool left = i == 0 || grid_cost_[i] <= grid_cost_[i - 1];
      const bool right = i + 1 == grid_size || grid_cost_[i] <= grid_cost_[i + 1];
      if (!(left && right && isfinite(grid_cost_[i]))) continue;
      // insert into the sorted list of the best max_starts
      std::size_t at = found;
      while (at > 0 && grid_cost_[minima[at - 1]] > grid_cost_[i]) --at;
      if (at >= max_starts) continue;
      for (std::size_t j = std::min(found, max_starts - 1); j > at; --j) minima[j] = minima[j - 1];
      minima[at] = i;
      found = std::min(found + 1, max_starts);
    }

    // 2. Levenberg–Marquardt on (ωn[, ζ]) from each start (the hint first, then
    //    the grid minima by cost); the lowest cost wins. A start within one grid
    //    step of a solution already found is in its basin (skipped); a start
    //    whose cost after probe_iterations is still above abandon_ratio times the
    //    best is in a worse basin (abandoned).
    LevenbergMarquardtSettings<Real> settings;
    // converged well below any statistical resolution (std(ω̂)/ωn ≥ 1e-5)
    settings.step_tolerance = Real(1e-8);
    settings.cost_tolerance = Real(1e-10);
    const int budget = std::max(options.max_iterations, 1);
    const auto evaluate = [&](const Vec& th, Mat& nm, Vec& gr) { return problem.pass(th, nm, gr); };
    const auto in_domain = [&](const Vec& th) { return problem.in_domain(th); };
    Vec theta(nl), best_theta;
    Mat normal(nl, nl);
    Vec gradient(nl);
    LinVec linear;
    typename Problem::Gram gram;
    Real best_cost = std::numeric_limits<Real>::infinity();
    int iterations = 0;
    const auto grid_step = [&](Real w) { return std::max(pi<Real> / (Real(4) * span), Real(0.05) * w); };
    const auto run = [&](Real wn, int limit) {
      if (isfinite(best_cost) && std::abs(wn - best_theta(0)) <= Real(1.5) * grid_step(best_theta(0))) return;
      theta(0) = wn;
      if (nl == 2) theta(1) = zeta_start;
      Real c = 0;
      settings.max_iterations = std::min(probe_iterations, limit);
      int tried = levenberg_marquardt(theta, normal, gradient, c, evaluate, in_domain, settings);
      iterations += tried;
      if (tried == settings.max_iterations && limit > tried) {
        if (isfinite(best_cost) && !(c <= abandon_ratio * best_cost)) return;
        settings.max_iterations = limit - tried;
        iterations += levenberg_marquardt(theta, normal, gradient, c, evaluate, in_domain, settings);
      }
      if (!isfinite(c)) return;
      const LinVec at_theta = problem.last_linear();
      c = problem.residual_cost(theta, at_theta);
      if (c < best_cost) {
        best_cost = c;
        best_theta = theta;
        linear = at_theta;
        gram = problem.last_gram();
      }
    };
    const bool hinted = wn_hint && isfinite(*wn_hint) && *wn_hint > Scalar(0);
    const auto run_all = [&](int limit) {  // the hint, then the grid minima
      best_cost = std::numeric_limits<Real>::infinity();
      if (hinted) run(Real(*wn_hint), limit);
      for (std::size_t j = 0; j < found; ++j) run(grid_[minima[j]], limit);
    };
    const auto refit = [&]() {  // the best solution, to convergence
      theta = best_theta;
      Real c = 0;
      settings.max_iterations = budget;
      iterations += levenberg_marquardt(theta, normal, gradient, c, evaluate, in_domain, settings);
      best_theta = theta;
      linear = problem.last_linear();
      gram = problem.last_gram();
      best_cost = problem.residual_cost(best_theta, linear);
    };

    // 3. outlier rejection. Outliers distort the least-squares landscape (a fit
    //    on them drifts towards a bound of ζ), so the first fit only screens:
    //    screen_iterations per start, its residuals mark the outliers, and the
    //    starts are fitted again on the samples kept. Then, at most twice more:
    //    drop, refit from the solution.
    std::size_t kept = measured, rejected = 0;
    const bool robust = options.outlier_threshold > Scalar(0);
    run_all(robust ? std::min(screen_iterations, budget) : budget);
    for (int round = 0; robust && isfinite(best_cost) && round < max_rejection_rounds; ++round) {
      problem.residual_cost(best_theta, linear, residual_.data());
      const std::size_t newly = reject(first, m, kept, Real(options.outlier_threshold));
      if (newly == 0) {
        if (round == 0) refit();  // the screening fit, to convergence
        break;
      }
      rejected += newly;
      kept -= newly;
      if (kept < static_cast<std::size_t>(p) + 2) {
        best.samples = kept;
        best.outliers = rejected;
        best.iterations = iterations;
        best.status = IdentifyStatus::too_short;
        return best;
      }
      if (round == 0)
        run_all(budget);
      else
        refit();
    }
    if (!isfinite(best_cost)) {
      best.iterations = iterations;
      return best;  // not_converged
    }

    // 4. covariance, status; 5. ζ̂ < 0: ζ = 0, the std of clamped_damping_wn_std()
    const auto finish = [&](IdentifyResult<Scalar>& r) {
      Mat full_normal;
      Vec full_gradient;
      problem.full(gram, linear, full_normal, full_gradient);
      problem.fill(r, problem.full_parameters(best_theta, linear), full_normal, best_cost, kept);
      r.outliers = rejected;
      r.iterations = iterations;
      if (!problem.damping_held() && r.valid() && r.zeta < Scalar(0)) {
        // the larger of this widening and that of a projected β̂ (fill())
        r.wn_std =
            std::max(r.wn_std, Scalar(clamped_damping_wn_std<Real>(Real(r.unclamped_wn_std), Real(r.zeta),
                                                                   Real(r.zeta_std), Real(r.wn_zeta_correlation))));
        r.zeta = Scalar(0);
        r.damping_clamped = true;
        if (!r.input_damping_estimated) r.input_damping = Scalar(0);  // 2fζωn at ζ = 0
      }
    };
    finish(best);

    // 6. β held at the midpoint (DampingMechanism::midpoint, or automatic):
    //    the free-β model's var(β̂), and var(d̂), cov(ω̂n, d̂), cov(ζ̂, d̂) of the
    //    midpoint's constraint d = β − ζωn, at the midpoint's solution with its
    //    noise level (its Fisher information: two sweeps). automatic estimates β
    //    instead if the log carries it (the file comment: std β̂ ≤ ζ̂ω̂n), from
    //    the midpoint's solution to convergence; a result that keeps the
    //    midpoint carries ∂ω̂n/∂β and ∂ζ̂/∂β for its bias bound (fit()).
    const bool midpoint_held =
        options.damping_fit == DampingFit::automatic ||
        (options.damping_fit == DampingFit::declared && options.damping == DampingMechanism::midpoint);
    if (midpoint_held && best.valid() && kept >= static_cast<std::size_t>(p) + 3) {
      problem.set_input_damping_estimated(true);
      const Real noise = Real(best.noise_std);
      Real beta_variance = 0, constraint_variance = 0, wn_constraint_covariance = 0, zeta_constraint_covariance = 0;
      const bool moments =
          problem.input_damping_moments_at(best_theta, noise * noise, beta_variance, constraint_variance,
                                           wn_constraint_covariance, zeta_constraint_covariance);
      if (moments && constraint_variance > Real(0)) {
        best.wn_input_damping_sensitivity = Scalar(-wn_constraint_covariance / constraint_variance);
        best.zeta_input_damping_sensitivity = Scalar(-zeta_constraint_covariance / constraint_variance);
      }
      using std::sqrt;
      const Real half_range = std::max(Real(best.unclamped_zeta), Real(0)) * Real(best.wn);
      if (options.damping_fit == DampingFit::automatic && moments && sqrt(beta_variance) <= half_range) {
        theta = best_theta;
        Real c = 0;
        settings.max_iterations = budget;
        iterations += levenberg_marquardt(theta, normal, gradient, c, evaluate, in_domain, settings);
        if (isfinite(c)) {
          best_theta = theta;
          linear = problem.last_linear();
          gram = problem.last_gram();
          best_cost = problem.residual_cost(best_theta, linear);
          IdentifyResult<Scalar> free;
          finish(free);
          if (free.valid()) return free;
        }
      }
      best.iterations = iterations;
    }
    return best;
  }

  /// Grid of ωn for the start values (file comment): from 0.1 period over the
  /// span T to 25 periods or half the Nyquist rate of the mean sampling interval,
  /// steps of max(π/(4T), 5 %): at most max_grid points.
  static constexpr std::size_t max_grid = 96;
  static constexpr std::size_t max_starts = 3;
  /// The two-mode fit's grid (file comment): ω1 = ω̂1 (1 + k · grid_w1_step) for
  /// |k| ≤ grid_w1_half_rows (±16 %: the one-mode ω̂1 is −9 % off on the example
  /// rig at 2000 mm/s², and the cost's valley in ω1 is a few % wide), ζ1 at most
  /// max_grid_zeta, and Levenberg–Marquardt from the max_two_mode_starts lowest minima.
  static constexpr int grid_w1_half_rows = 4;
  static constexpr double grid_w1_step = 0.04;
  static constexpr double max_grid_zeta = 0.2;
  /// The grid also at ζ1 = 0 where ζ̂ ω̂ T is at least this (T the span): the
  /// modes' amplitudes then differ by 10 % or more between the two grids. Below
  /// it the second grid would be the first one again, at +10–12 % of the
  /// two-mode fit's cost (docs/benchmarks.md).
  static constexpr double grid_zero_zeta_decay = 0.1;
  static constexpr std::size_t max_two_mode_starts = 2;
  /// Levenberg–Marquardt steps before a start is compared with the best so far.
  static constexpr int probe_iterations = 3;
  static constexpr Real abandon_ratio = Real(2);
  /// Levenberg–Marquardt steps per start of the screening fit (outlier rejection on).
  static constexpr int screen_iterations = 5;
  static constexpr int max_rejection_rounds = 3;
  /// Outliers are never smaller than roundoff_floor · ε · (max |y| + 1).
  static constexpr Real roundoff_floor = Real(1e3);

  static std::size_t checked_capacity(std::size_t capacity) {
    validate::count_in_range("ModeIdentifier", "capacity (samples)", static_cast<long long>(capacity), 8,
                             static_cast<long long>(max_identifier_capacity));
    return capacity;
  }
  std::size_t start_frequencies(Real span, std::size_t samples) noexcept {
    const Real mean_h = span / Real(samples - 1);
    const Real lo = Real(2) * pi<Real> * Real(0.1) / span;
    const Real hi = std::min(Real(2) * pi<Real> * Real(25) / span, Real(0.5) * pi<Real> / mean_h);
    std::size_t size = 0;
    for (Real w = lo; w <= hi && size < max_grid; w += std::max(pi<Real> / (Real(4) * span), Real(0.05) * w))
      grid_[size++] = w;
    if (size == 0) grid_[size++] = lo;
    return size;
  }

  /// Outlier marking (outlier_rejection.hpp) on the residuals of the window's m
  /// samples from `first`.
  std::size_t reject(std::size_t first, std::size_t m, std::size_t kept, Real threshold) noexcept {
    using std::abs;
    Real largest = 0;
    for (std::size_t k = 0; k < m; ++k)
      if (keep_[k]) largest = std::max(largest, Real(abs(y_[first + k])));
    // never call round-off an outlier (noise-free data)
    const Real floor = roundoff_floor * std::numeric_limits<Scalar>::epsilon() * (largest + Real(1));
    return reject_outliers(residual_, keep_, scratch_, m, kept, threshold, floor);
  }

  std::size_t capacity_ = 0, n_ = 0;
  std::vector<Scalar> t_, y_, xi_;
  std::vector<Real> h_, velocity_, residual_, scratch_, exp_re_, exp_im_;
  std::vector<Real> modes_;      ///< the two-mode fit's first-mode sweep, 9 per sample
  std::vector<Real> grid_rows_;  ///< the two-mode grid's first-mode values, 3 per sample and ω1
  std::vector<unsigned char> keep_;
  std::array<Real, max_grid> grid_{}, grid_cost_{};
};

/// Checks the options of identify() (and of its CRLB): known ζ in [0, 1), a finite
/// initial trolley velocity, an iteration limit in [1, 100000], a window with finite
/// ends in increasing order, a finite outlier threshold, a damping_fit of the enum.
/// @throws std::invalid_argument naming the value.
template <typename Scalar>
void validate_identify_options(const char* who, const IdentifyOptions<Scalar>& options) {
  if (options.damping_fit != DampingFit::declared && options.damping_fit != DampingFit::estimated &&
      options.damping_fit != DampingFit::automatic)
    validate::fail(who, "damping_fit", "be declared, estimated or automatic",
                   static_cast<double>(static_cast<int>(options.damping_fit)));
  if (options.second_mode_share != SecondModeShare::chain && options.second_mode_share != SecondModeShare::free)
    validate::fail(who, "second_mode_share", "be chain or free",
                   static_cast<double>(static_cast<int>(options.second_mode_share)));
  if (options.second_mode != SecondMode::off && options.second_mode != SecondMode::on &&
      options.second_mode != SecondMode::automatic)
    validate::fail(who, "second_mode", "be off, on or automatic",
                   static_cast<double>(static_cast<int>(options.second_mode)));
  if (options.known_damping) validate::damping_ratio(who, "known damping ratio", *options.known_damping);
  validate::finite(who, "initial_trolley_velocity", options.initial_trolley_velocity);
  validate::count_in_range(who, "max_iterations", options.max_iterations, 1, 100000);
  validate::finite(who, "outlier_threshold", options.outlier_threshold);
  if (options.window) {
    validate::finite(who, "window start", options.window->first);
    validate::finite(who, "window end", options.window->second);
    if (!(options.window->second > options.window->first))
      validate::fail(who, "window end", "be after the window start " + detail::show_number(options.window->first),
                     static_cast<double>(options.window->second));
  }
}

namespace detail {

/// The samples of a log inside the window.
template <typename Scalar>
struct ModeLog {
  std::vector<Scalar> t, y, xi;
};

/// Checks a log (same lengths, finite values, strictly increasing times) and
/// keeps the samples inside options.window; `relative` null: y is all zero (for
/// the CRLB, which needs the times and the trolley only).
template <typename Scalar>
ModeLog<Scalar> checked_log(const char* who, const std::vector<Scalar>& times, const std::vector<Scalar>* relative,
                            const std::vector<Scalar>& trolley, const IdentifyOptions<Scalar>& options) {
  if (trolley.size() != times.size())
    SWAYLESS_THROW(std::invalid_argument, std::string(who) + ": times and trolley must have the same length, got " +
                                              std::to_string(times.size()) + " and " + std::to_string(trolley.size()));
  ModeLog<Scalar> log;
  log.t.reserve(times.size());
  log.y.reserve(times.size());
  log.xi.reserve(times.size());
  for (std::size_t k = 0; k < times.size(); ++k) {
    const std::string at = "[" + std::to_string(k) + "]";
    validate::finite(who, "times" + at, times[k]);
    if (relative) validate::finite(who, "relative" + at, (*relative)[k]);
    validate::finite(who, "trolley" + at, trolley[k]);
    if (k > 0 && !(times[k] > times[k - 1]))
      validate::fail(
          who, "times" + at,
          "be after times[" + std::to_string(k - 1) + "] = " + detail::show_number(static_cast<double>(times[k - 1])),
          static_cast<double>(times[k]));
    if (options.window && (times[k] < options.window->first || times[k] > options.window->second)) continue;
    log.t.push_back(times[k]);
    log.y.push_back(relative ? (*relative)[k] : Scalar(0));
    log.xi.push_back(trolley[k]);
  }
  return log;
}

}  // namespace detail

/// Identifies (ωn, ζ) and the nuisance parameters from a log (file comment): a
/// ModeIdentifier of the log's size, every sample pushed, one fit.
/// @param times     s, finite, strictly increasing (any spacing; may start before the step)
/// @param relative  measured payload displacement relative to the trolley (length
///                  unit, or any unit with scale_known = false)
/// @param trolley   trolley position, length unit, at the same times
/// @throws std::invalid_argument on arrays of different lengths, too few samples
///   for the parameters, non-finite or non-increasing times, non-finite values,
///   a known damping outside [0, 1), or an empty window.
template <typename Scalar>
IdentifyResult<Scalar> identify(const std::vector<Scalar>& times, const std::vector<Scalar>& relative,
                                const std::vector<Scalar>& trolley, const IdentifyOptions<Scalar>& options = {}) {
  constexpr const char* who = "identify";
  if (relative.size() != times.size())
    SWAYLESS_THROW(std::invalid_argument, std::string(who) + ": times and relative must have the same length, got " +
                                              std::to_string(times.size()) + " and " + std::to_string(relative.size()));
  validate_identify_options(who, options);
  const detail::ModeLog<Scalar> log = detail::checked_log(who, times, &relative, trolley, options);
  const int p = (options.known_damping ? 1 : 2) + (options.scale_known ? 0 : 1) +
                (options.initial_state == InitialState::estimate ? 2 : 0) + (options.offset_known ? 0 : 1) +
                (options.damping_fit == DampingFit::estimated ? 1 : 0);
  const std::size_t needed = static_cast<std::size_t>(p) + 2;
  if (log.t.size() < needed)
    SWAYLESS_THROW(std::invalid_argument, std::string(who) + ": " + std::to_string(p) + " parameters need at least " +
                                              std::to_string(needed) + " samples" +
                                              (options.window ? " inside the window" : "") + ", got " +
                                              std::to_string(log.t.size()));
  ModeIdentifier<Scalar> identifier(log.t.size(), detail::unchecked);
  for (std::size_t k = 0; k < log.t.size(); ++k) identifier.push(log.t[k], log.y[k], log.xi[k]);
  IdentifyOptions<Scalar> all = options;
  all.window.reset();  // the log holds the window's samples only
  return identifier.fit(all);
}

}  // namespace swayless
