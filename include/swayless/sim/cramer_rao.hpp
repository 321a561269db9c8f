#pragma once
/// @file cramer_rao.hpp
/// The Cramér–Rao lower bound on (ωn[, ζ][, offset]) for a velocity step
/// measured in white Gaussian noise: the accuracy no unbiased estimator can
/// beat, against which the refined estimator is tested (offline analysis).

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "swayless/common/validate.hpp"
#include "swayless/estimate/identify.hpp"
#include "swayless/model/step_response.hpp"

namespace swayless {

/// Which parameters a fit estimates, for the CRLB.
struct FitParameters {
  bool damping = true;  ///< ζ estimated (false: known)
  bool offset = false;  ///< a constant measurement offset estimated
};

/// Standard deviations the CRLB allows for an unbiased estimator.
template <typename Scalar>
struct CramerRaoBound {
  Scalar wn_std = std::numeric_limits<Scalar>::quiet_NaN();
  Scalar zeta_std = std::numeric_limits<Scalar>::quiet_NaN();    ///< NaN when ζ is known
  Scalar offset_std = std::numeric_limits<Scalar>::quiet_NaN();  ///< NaN when the offset is known
  /// Driven mode only: the bound on the input damping β (rad/s) when the model
  /// estimates it (NaN when declared), and whether it does (DampingFit::automatic
  /// decides by its rule at the truth).
  Scalar input_damping_std = std::numeric_limits<Scalar>::quiet_NaN();
  bool input_damping_estimated = false;
};

/// Largest condition number of the column-equilibrated Jacobian for which
/// cramer_rao_bound() reports a bound (the Fisher matrix's is its square, 1e16):
/// beyond it the parameters cannot be told apart to working precision.
inline constexpr double max_crlb_condition = 1e8;

/// CRLB of (ωn[, ζ][, offset]) from samples y_k = x(t_k) [+ offset] + n_k,
/// n_k ~ N(0, σ²) white: the inverse of the Fisher information JᵀJ/σ², J the
/// Jacobian of the analytic response (velocity_step_response) at the truth.
/// Computed from the SVD of J with its columns scaled to unit norm, which also
/// gives the condition number that decides whether the bound exists.
/// @throws std::invalid_argument naming the value: (ωn, ζ, V) as in
///   require_velocity_step_model(), V = 0, σ not finite and > 0, a time not
///   finite and ≥ 0, fewer sample times than parameters, or a singular or
///   ill-conditioned Fisher information (a parameter no sample depends on, e.g.
///   all samples at t = 0 where x and its derivatives vanish; or parameters
///   indistinguishable on these times: condition number above max_crlb_condition).
template <typename Scalar>
CramerRaoBound<Scalar> cramer_rao_bound(const std::vector<Scalar>& times, Scalar wn, Scalar zeta, Scalar V,
                                        Scalar sigma, FitParameters params = {}) {
  using std::isfinite;
  using std::sqrt;
  using Matrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  const auto show_number = [](Scalar v) { return detail::show_number(static_cast<double>(v)); };
  const std::string who = "cramer_rao_bound";
  require_velocity_step_model(who.c_str(), wn, zeta, V);
  if (V == Scalar(0))
    throw std::invalid_argument(who + ": the step magnitude V must be non-zero (no step, no information)");
  validate::positive(who.c_str(), "sigma", sigma);
  const int p = 1 + (params.damping ? 1 : 0) + (params.offset ? 1 : 0);
  const auto n = static_cast<Eigen::Index>(times.size());
  if (n < p)
    throw std::invalid_argument(who + ": " + std::to_string(p) + " parameters need at least " + std::to_string(p) +
                                " sample times, got " + std::to_string(n));
  const char* names[3] = {"wn", params.damping ? "zeta" : "offset", "offset"};
  const VelocityStepModel<Scalar> model(wn, zeta, V);
  Matrix jac(n, p);
  for (Eigen::Index k = 0; k < n; ++k) {
    const Scalar t = times[static_cast<std::size_t>(k)];
    if (!isfinite(t) || t < Scalar(0))
      throw std::invalid_argument(who + ": times[" + std::to_string(k) + "] = " + show_number(t) +
                                  " must be finite and >= 0 (s from the step)");
    const auto r = model(t);
    int i = 0;
    jac(k, i++) = r.d_wn;
    if (params.damping) jac(k, i++) = r.d_zeta;
    if (params.offset) jac(k, i++) = Scalar(1);
  }
  if (!jac.allFinite())
    throw std::invalid_argument(who + ": the response's derivatives overflow at these sample times (largest " +
                                show_number(times.empty() ? Scalar(0) : *std::max_element(times.begin(), times.end())) +
                                " s)");
  // Column equilibration: the parameters have different units (rad/s, 1, length).
  Vector scale(p);
  for (int i = 0; i < p; ++i) {
    const Scalar norm = jac.col(i).stableNorm();
    if (!(norm > Scalar(0)))
      throw std::invalid_argument(who + ": the Fisher information is singular: no sample carries information about " +
                                  names[i] + " (" + std::to_string(n) +
                                  " sample times; x and its derivatives vanish at t = 0)");
    scale(i) = Scalar(1) / norm;
  }
  const Eigen::JacobiSVD<Matrix> svd(jac * scale.asDiagonal(), Eigen::ComputeThinV);
  const Vector& sv = svd.singularValues();
  const Scalar cond = sv(p - 1) > Scalar(0) ? sv(0) / sv(p - 1) : std::numeric_limits<Scalar>::infinity();
  if (!(cond <= Scalar(max_crlb_condition)))
    throw std::invalid_argument(who + ": the Fisher information is singular or ill-conditioned for these " +
                                std::to_string(n) + " sample times (condition number of the scaled Jacobian " +
                                show_number(cond) + " > " + detail::show_number(max_crlb_condition) + "): the " +
                                std::to_string(p) +
                                " parameters cannot be told apart; use more samples spread over the swing");
  // cov = σ² (JᵀJ)⁻¹ = σ² S V Σ⁻² Vᵀ S with J S = U Σ Vᵀ
  const Matrix w = svd.matrixV() * sv.cwiseInverse().asDiagonal();
  const Vector var = (scale.asDiagonal() * w).rowwise().squaredNorm() * (sigma * sigma);
  for (int i = 0; i < p; ++i)
    if (!isfinite(var(i)) || !(var(i) > Scalar(0)))
      throw std::invalid_argument(who + ": the bound on " + names[i] +
                                  " overflows: these sample times carry (almost) no information about it");
  CramerRaoBound<Scalar> b;
  int i = 0;
  b.wn_std = sqrt(var(i++));
  if (params.damping) b.zeta_std = sqrt(var(i++));
  if (params.offset) b.offset_std = sqrt(var(i));
  return b;
}

/// The true parameters of a driven-mode log (identify.hpp), for its CRLB.
template <typename Scalar>
struct DrivenModeTruth {
  Scalar wn = 0, zeta = 0;
  Scalar scale = 1, offset = 0;
  Scalar initial_position = 0, initial_velocity = 0;  ///< r(t_0), r'(t_0⁺)
  /// The true β / (2ζωn) in [0, 1] when the fit estimates β (DampingFit
  /// estimated or automatic); unset: that of options.damping.
  std::optional<Scalar> input_damping_fraction;
  /// A second mode (a hook-and-payload rig): ω2 (its ζ2 = ζ ωn / ω2, the
  /// first mode's decay rate, as the two-mode fit holds it), the first mode's
  /// share Γ1 (Γ2 = 1 − Γ1) and the second mode's free response. Used by the
  /// bound when options.second_mode is not off.
  std::optional<Scalar> second_wn;
  /// ζ2 with SecondModeDecay::free (a fast transient; unset: ζ ωn / ω2 there too).
  std::optional<Scalar> second_zeta;
  Scalar first_mode_share = 1;
  Scalar second_initial_position = 0, second_initial_velocity = 0;
};

namespace detail {
/// The bound from a fit problem's normal matrix at the truth: the covariance
/// σ²(JᵀJ)⁻¹ (into `cov`), the stds of ωn, ζ (unless known) and the offset
/// (unless known; at `offset_index`). @throws std::invalid_argument(singular)
/// when the information is singular.
template <typename Scalar, typename Fit, typename Mat>
CramerRaoBound<Scalar> bound_from_information(const Fit& fit, const Mat& normal, Scalar sigma, bool offset_known,
                                              int offset_index, Mat& cov, const std::string& singular) {
  using Real = typename Fit::Real;
  using std::sqrt;
  if (!normal.allFinite() || !fit.covariance(normal, Real(sigma * sigma), cov)) throw std::invalid_argument(singular);
  CramerRaoBound<Scalar> b;
  b.wn_std = Scalar(sqrt(cov(0, 0)));
  if (!fit.damping_known()) b.zeta_std = Scalar(sqrt(cov(1, 1)));
  if (!offset_known) b.offset_std = Scalar(sqrt(cov(offset_index, offset_index)));
  return b;
}
}  // namespace detail

/// CRLB of the parameters identify() fits with `options` (which parameters are
/// free, the damping mechanism, the window) from the relative displacement
/// sampled at `times` with white Gaussian noise σ, the trolley at `trolley`:
/// σ²(JᵀJ)⁻¹ with J the exact Jacobian at the truth. wn_std, zeta_std (NaN when
/// ζ is known) and offset_std (NaN when known) of the full model, so every
/// nuisance parameter fitted costs what it costs. options.damping_fit:
/// declared, the model with options.damping's β (the variance of that model;
/// a β that differs from the truth's adds a bias, not in the bound); estimated,
/// β one more parameter at truth.input_damping_fraction; automatic, the bound of
/// the model identify()'s rule picks at the truth (estimated if its bound on β is
/// ≤ ζωn, else the midpoint).
/// @throws std::invalid_argument as identify() on bad arrays, on a truth outside
///   ωn > 0, 0 ≤ ζ < 1, a fraction outside [0, 1], on σ not finite and > 0, or a
///   singular Fisher information.
template <typename Scalar>
CramerRaoBound<Scalar> cramer_rao_bound(const std::vector<Scalar>& times, const std::vector<Scalar>& trolley,
                                        const IdentifyOptions<Scalar>& options, const DrivenModeTruth<Scalar>& truth,
                                        Scalar sigma) {
  constexpr const char* who = "cramer_rao_bound (driven mode)";
  validate::positive(who, "wn", truth.wn);
  validate::damping_ratio(who, "zeta", truth.zeta);
  validate::positive(who, "sigma", sigma);
  validate::nonzero(who, "scale", truth.scale);
  validate::finite(who, "offset", truth.offset);
  validate::finite(who, "initial_position", truth.initial_position);
  validate::finite(who, "initial_velocity", truth.initial_velocity);
  if (truth.input_damping_fraction &&
      !(*truth.input_damping_fraction >= Scalar(0) && *truth.input_damping_fraction <= Scalar(1)))
    validate::fail(who, "input_damping_fraction", "be in [0, 1]", static_cast<double>(*truth.input_damping_fraction));
  validate_identify_options(who, options);
  const detail::ModeLog<Scalar> log = detail::checked_log<Scalar>(who, times, nullptr, trolley, options);
  const std::size_t n = log.t.size();
  if (options.second_mode != SecondMode::off && truth.second_wn) {
    // the two-mode model (identify.hpp, "A second mode") at the truth, β of options.damping
    validate::positive(who, "second_wn", *truth.second_wn);
    validate::finite(who, "first_mode_share", truth.first_mode_share);
    using Two = detail::TwoModeProblem<Scalar>;
    using Real = typename Two::Real;
    std::vector<Real> h(n), velocity(n), store(9 * n);
    const Real fraction = truth.input_damping_fraction ? Real(*truth.input_damping_fraction)
                                                       : input_damping_fraction<Real>(options.damping);
    Two fit(log.t.data(), log.y.data(), log.xi.data(), n, h.data(), velocity.data(), nullptr, store.data(), options,
            fraction, std::numeric_limits<Real>::infinity());
    if (n < static_cast<std::size_t>(fit.parameters()) + 1)
      throw std::invalid_argument(std::string(who) + ": " + std::to_string(fit.parameters()) +
                                  " parameters need more than " + std::to_string(n) + " samples");
    typename Two::NlVec th(fit.nonlinear());
    th(0) = Real(truth.wn);
    if (!fit.damping_known()) th(1) = Real(truth.zeta);
    th(fit.w2_index()) = Real(*truth.second_wn);
    if (fit.free_decay())
      th(fit.w2_index() + 1) =
          truth.second_zeta ? Real(*truth.second_zeta) : Real(truth.zeta) * Real(truth.wn) / Real(*truth.second_wn);
    const auto c = fit.linear_for(Real(truth.scale), Real(truth.first_mode_share), Real(truth.initial_position),
                                  Real(truth.initial_velocity), Real(truth.second_initial_position),
                                  Real(truth.second_initial_velocity), Real(truth.offset));
    typename Two::Gram g;
    fit.gram(th, g);
    typename Two::Mat normal, cov;
    typename Two::Vec gradient;
    fit.full(g, th, c, normal, gradient);
    return detail::bound_from_information<Scalar>(
        fit, normal, sigma, options.offset_known, fit.parameters() - 1, cov,
        std::string(who) +
            ": the Fisher information of the two-mode model is singular: these samples and this "
            "trolley motion do not tell its parameters apart");
  }
  using Problem = detail::DrivenModeProblem<Scalar>;
  using Real = typename Problem::Real;
  std::vector<Real> h(n), velocity(n);
  Problem fit(log.t.data(), log.y.data(), log.xi.data(), n, h.data(), velocity.data(), nullptr, options);
  using Vec = typename Problem::Vec;
  using Mat = typename Problem::Mat;
  Vec nonlinear(fit.nonlinear());
  nonlinear(0) = Real(truth.wn);
  if (!fit.damping_known()) nonlinear(1) = Real(truth.zeta);
  const Real fraction = truth.input_damping_fraction ? Real(*truth.input_damping_fraction)
                                                     : input_damping_fraction<Real>(options.damping);
  const Real beta = Real(2) * fraction * Real(truth.zeta) * Real(truth.wn);
  // the bound of the model as `fit` is set (β declared or estimated)
  const auto bound = [&]() {
    if (n < static_cast<std::size_t>(fit.parameters()) + 1)
      throw std::invalid_argument(std::string(who) + ": " + std::to_string(fit.parameters()) +
                                  " parameters need more than " + std::to_string(n) + " samples");
    const auto linear = fit.linear_for(Real(truth.scale), Real(truth.initial_position), Real(truth.initial_velocity),
                                       Real(truth.offset), beta);
    typename Problem::Gram gram;
    fit.responses(nonlinear(0), fit.damping_known() ? fit.known_damping() : nonlinear(1), gram);
    fit.derivatives(nonlinear, linear, gram);
    Mat normal;
    Vec gradient;
    fit.full(gram, linear, normal, gradient);
    const int p = fit.parameters();
    Mat cov;
    CramerRaoBound<Scalar> b = detail::bound_from_information<Scalar>(
        fit, normal, sigma, options.offset_known, p - (fit.input_damping_estimated() ? 2 : 1), cov,
        std::string(who) +
            ": the Fisher information is singular: these samples and this trolley motion do not "
            "tell the fitted parameters apart");
    using std::sqrt;
    if (fit.input_damping_estimated()) {
      // β = (g·β)/g (delta method, as identify())
      const Real g = Real(truth.scale);
      Vec a = Vec::Zero(p);
      a(p - 1) = Real(1) / g;
      if (!options.scale_known) a(fit.nonlinear()) = -beta / g;
      b.input_damping_std = Scalar(sqrt(std::max(Real(a.dot(cov * a)), Real(0))));
      b.input_damping_estimated = true;
    }
    return b;
  };
  if (options.damping_fit != DampingFit::automatic) return bound();
  fit.set_input_damping_estimated(true);
  try {
    const CramerRaoBound<Scalar> free = bound();
    if (free.input_damping_std <= truth.zeta * truth.wn) return free;
  } catch (const std::invalid_argument&) {  // β not identifiable at all: the midpoint
  }
  fit.set_input_damping_estimated(false);  // the midpoint (DrivenModeProblem with automatic)
  return bound();
}

}  // namespace swayless
