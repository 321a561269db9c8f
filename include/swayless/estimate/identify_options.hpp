#pragma once
/// @file identify_options.hpp
/// What identify() and ModeIdentifier::fit() are told about the log: the
/// damping mechanism and how to treat it, the swing at the start, which
/// nuisance parameters are known, a window, outlier rejection and a second
/// mode; and check(options), the one rule set (identify() and the Cramér–Rao
/// bound throw on it, the shaper maps its config onto it). The model and the
/// reasons for each default: docs/identify.md.

#include <cstddef>
#include <optional>
#include <string>
#include <utility>

#include "swayless/common/enum_names.hpp"
#include "swayless/common/validate.hpp"
#include "swayless/model/damping_mechanism.hpp"

namespace swayless {

/// The state of the swing when the log starts (the shaper: when it starts watching).
enum class InitialState {
  rest,      ///< r(t_0) = 0, r'(t_0⁻) = 0 (the payload hangs still; the trolley may start moving at t_0)
  estimate,  ///< r(t_0), r'(t_0⁺) unknown, estimated (a payload already swinging)
  /// fit both; the swing is estimated only if it explains significantly more
  /// (χ² test at 0.1 %: IdentifyResult::initial_state_estimated says which)
  detect,
};

template <>
struct EnumNames<InitialState> {
  static constexpr EnumName<InitialState> names[] = {
      {InitialState::rest, "rest"},
      {InitialState::estimate, "estimate"},
      {InitialState::detect, "detect"},
  };
  static constexpr std::size_t canonical = 3;
};

/// How the fit treats the damping mechanism, the input damping β of
/// driven_mode.hpp (docs/identify.md, "The damping mechanism").
enum class DampingFit {
  declared,   ///< β of IdentifyOptions::damping (absolute 2ζωn, relative 0, midpoint ζωn)
  estimated,  ///< β free, one more linear parameter, projected onto its physical range [0, 2ζωn]
  automatic,  ///< estimated where the log carries it (std β̂ ≤ ζ̂ω̂n), else DampingMechanism::midpoint
};

template <>
struct EnumNames<DampingFit> {
  static constexpr EnumName<DampingFit> names[] = {
      {DampingFit::declared, "declared"},
      {DampingFit::estimated, "estimated"},
      {DampingFit::automatic, "automatic"},
  };
  static constexpr std::size_t canonical = 3;
};

/// Whether the fit models a second mode (docs/identify.md, "A second mode").
enum class SecondMode {
  off,        ///< one mode: the model above
  on,         ///< two modes, y = g (Γ1 r1 + (1 − Γ1) r2) + o (one mode if the two-mode fit fails)
  automatic,  ///< two modes where the log resolves a second one that explains significantly more, else one
};

template <>
struct EnumNames<SecondMode> {
  static constexpr EnumName<SecondMode> names[] = {
      {SecondMode::off, "off"},
      {SecondMode::on, "on"},
      {SecondMode::automatic, "automatic"},
  };
  static constexpr std::size_t canonical = 3;
};

/// The two-mode model's shares Γ1, Γ2 = 1 − Γ1 (docs/identify.md, "A second mode").
enum class SecondModeShare {
  chain,  ///< Γ1 = ω2² / (ω2² − ω1²): the payload measured at the end of a two-link chain (a hook and its load)
  free,   ///< Γ1 one more linear parameter (any measured point of any two-mode plant)
};

template <>
struct EnumNames<SecondModeShare> {
  static constexpr EnumName<SecondModeShare> names[] = {
      {SecondModeShare::chain, "chain"},
      {SecondModeShare::free, "free"},
  };
  static constexpr std::size_t canonical = 2;
};

/// The two-mode model's second decay rate (docs/identify.md, "A fast transient").
enum class SecondModeDecay {
  tied,  ///< ζ2 = ζ1 ω1 / ω2: both modes decay alike (the two links of a hook-and-payload chain)
  /// ζ2 one more nonlinear parameter, and each mode's gain fitted: a fast
  /// transient of the same input (the rope, hook or sensor mount excited by the
  /// step's jerk) that dies out in a fraction of a second; the shares are free
  free,
};

template <>
struct EnumNames<SecondModeDecay> {
  static constexpr EnumName<SecondModeDecay> names[] = {
      {SecondModeDecay::tied, "tied"},
      {SecondModeDecay::free, "free"},
  };
  static constexpr std::size_t canonical = 2;
};

/// The dead time of the input (docs/identify.md, "The drive's latency"): the
/// swing sees the trolley's motion `latency` s after the log's trolley column
/// (a drive that executes each command late, the trolley known as commanded).
enum class LatencyFit {
  declared,   ///< the latency is IdentifyOptions::latency (0: the input as logged)
  estimated,  ///< estimated in [0, max_latency] (a profile of the fit's cost)
  /// estimated, and kept only where it lowers the cost by more than χ²₁ at
  /// 0.1 % of the noise variance, else the declared latency
  automatic,
};

template <>
struct EnumNames<LatencyFit> {
  static constexpr EnumName<LatencyFit> names[] = {
      {LatencyFit::declared, "declared"},
      {LatencyFit::estimated, "estimated"},
      {LatencyFit::automatic, "automatic"},
  };
  static constexpr std::size_t canonical = 3;
};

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
  /// above), on, or automatic (docs/identify.md, "A second mode": the test).
  SecondMode second_mode = SecondMode::off;
  /// The two-mode model's share of the first mode: chain (its frequencies fix
  /// it: the payload of a hook-and-payload rig) or free (docs/identify.md).
  SecondModeShare second_mode_share = SecondModeShare::chain;
  /// The second mode's decay: tied to the first's (a chain) or free (a fast
  /// transient: then the shares are free and both gains fitted, docs/identify.md).
  SecondModeDecay second_mode_decay = SecondModeDecay::tied;
  /// s, ≥ 0: the swing sees the trolley column delayed by this (LatencyFit::declared;
  /// with automatic, the latency kept when the estimate is not significant).
  Scalar latency = Scalar(0);
  LatencyFit latency_fit = LatencyFit::declared;
  /// s, > 0: the estimated latency's range [0, max_latency].
  Scalar max_latency = Scalar(0.15);
};

/// The options' rules, reported: known ζ in [0, 1), a finite initial trolley
/// velocity, an iteration limit in [1, 100000], a window with finite ends in
/// increasing order, a finite outlier threshold, a latency ≥ 0 and a latency
/// range in [1 ms, 10 s], every enum one of its enumerators. `who` names the caller in the message.
template <typename Scalar>
validate::Status check(const IdentifyOptions<Scalar>& options, const char* who = "IdentifyOptions") {
  namespace check = validate::check;
  validate::Status s;
  if (!(s = check::one_of(who, "damping_fit", options.damping_fit))) return s;
  if (!(s = check::one_of(who, "second_mode_share", options.second_mode_share))) return s;
  if (!(s = check::one_of(who, "second_mode", options.second_mode))) return s;
  if (!(s = check::one_of(who, "second_mode_decay", options.second_mode_decay))) return s;
  if (!(s = check::one_of(who, "damping", options.damping))) return s;
  if (!(s = check::one_of(who, "initial_state", options.initial_state))) return s;
  if (!(s = check::one_of(who, "latency_fit", options.latency_fit))) return s;
  if (!(s = check::nonnegative(who, "latency (s)", options.latency))) return s;
  if (!(s = check::in_closed_range(who, "max_latency (s)", options.max_latency, Scalar(1e-3), Scalar(10)))) return s;
  if (options.known_damping && !(s = check::damping_ratio(who, "known damping ratio", *options.known_damping)))
    return s;
  if (!(s = check::finite(who, "initial_trolley_velocity", options.initial_trolley_velocity))) return s;
  if (!(s = check::count_in_range(who, "max_iterations", options.max_iterations, 1, 100000))) return s;
  if (!(s = check::finite(who, "outlier_threshold", options.outlier_threshold))) return s;
  if (options.window) {
    if (!(s = check::finite(who, "window start", options.window->first))) return s;
    if (!(s = check::finite(who, "window end", options.window->second))) return s;
    if (!(options.window->second > options.window->first))
      return {validate::message(who, "window end",
                                "be after the window start " + detail::show_number(options.window->first),
                                static_cast<double>(options.window->second))};
  }
  return s;
}

/// check() that throws: std::invalid_argument naming the value.
template <typename Scalar>
void validate_identify_options(const char* who, const IdentifyOptions<Scalar>& options) {
  validate::require(check(options, who), who, "options");
}

}  // namespace swayless
