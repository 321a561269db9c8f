#pragma once
/// @file one_mode_fit.hpp
/// identify()'s one-mode fit (docs/identify.md, "The fit"): the start
/// frequencies' grid, Levenberg–Marquardt on DrivenModeProblem from its lowest
/// minima, outlier rejection, the covariance and the damping mechanism.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>

#include "swayless/common/constants.hpp"
#include "swayless/common/levenberg_marquardt.hpp"
#include "swayless/common/outlier_rejection.hpp"
#include "swayless/estimate/detail/fit_buffers.hpp"
#include "swayless/estimate/detail/fit_common.hpp"
#include "swayless/estimate/detail/one_mode_problem.hpp"
#include "swayless/estimate/identify_options.hpp"
#include "swayless/estimate/identify_result.hpp"

namespace swayless {
namespace detail {
namespace one_mode {

/// Start frequencies (docs/identify.md, "The fit"): from 0.1 period over the
/// span T to 25 periods or half the Nyquist rate of the mean sampling interval,
/// steps of grid_step(): at most max_grid points; Levenberg–Marquardt from the
/// max_starts lowest local minima.
inline constexpr std::size_t max_starts = 3;
/// Levenberg–Marquardt steps before a start is compared with the best so far,
/// and the ratio of costs beyond which it is abandoned.
inline constexpr int probe_iterations = 3;
inline constexpr double abandon_ratio = 2;
/// Levenberg–Marquardt steps per start of the screening fit (outlier rejection on).
inline constexpr int screen_iterations = 5;
inline constexpr int max_rejection_rounds = 3;
/// Outliers are never smaller than roundoff_floor · ε · (max |y| + 1).
inline constexpr double roundoff_floor = 1e3;

/// The grid of start frequencies over a window of `samples` spanning `span` s.
template <typename Scalar>
std::size_t start_frequencies(std::array<IdentifyReal<Scalar>, max_grid>& grid, IdentifyReal<Scalar> span,
                              std::size_t samples) noexcept {
  using Real = IdentifyReal<Scalar>;
  const Real mean_h = span / Real(samples - 1);
  const Real lo = Real(2) * pi<Real> * Real(0.1) / span;
  const Real hi = std::min(Real(2) * pi<Real> * Real(25) / span, Real(0.5) * pi<Real> / mean_h);
  std::size_t size = 0;
  for (Real w = lo; w <= hi && size < max_grid; w += grid_step(span, w)) grid[size++] = w;
  if (size == 0) grid[size++] = lo;
  return size;
}

/// Outlier marking (outlier_rejection.hpp) on the residuals of the window's m
/// samples from `first`.
template <typename Scalar>
std::size_t reject(FitBuffers<Scalar>& b, std::size_t first, std::size_t m, std::size_t kept,
                   IdentifyReal<Scalar> threshold) noexcept {
  using Real = IdentifyReal<Scalar>;
  using std::abs;
  Real largest = 0;
  for (std::size_t k = 0; k < m; ++k)
    if (b.keep[k]) largest = std::max(largest, Real(abs(b.y[first + k])));
  // never call round-off an outlier (noise-free data)
  const Real floor = Real(roundoff_floor) * std::numeric_limits<Scalar>::epsilon() * (largest + Real(1));
  // idle samples (the trolley where it was at the first sample: a pre-roll) get a scale of their own
  std::size_t split = 0;
  while (split < m && b.xi[first + split] == b.xi[first]) ++split;
  return reject_outliers(b.residual, b.keep, b.scratch, m, kept, threshold, floor, split);
}

/// The one-mode fit of the stored samples inside options.window (docs/identify.md,
/// "The fit"): the grid, Levenberg–Marquardt from its lowest minima and the
/// hint, outlier rejection, the covariance, the residual's whiteness test, a ζ̂ < 0
/// clamped, and β held at the midpoint or estimated where the log carries it.
/// noexcept, allocation-free.
template <typename Scalar>
IdentifyResult<Scalar> fit(FitBuffers<Scalar>& b, const IdentifyOptions<Scalar>& options,
                           std::optional<Scalar> wn_hint) noexcept {
  using Real = IdentifyReal<Scalar>;
  using Problem = DrivenModeProblem<Scalar>;
  using Vec = typename Problem::Vec;
  using Mat = typename Problem::Mat;
  using LinVec = typename Problem::LinVec;
  using std::isfinite;
  IdentifyResult<Scalar> best;
  // the window: a contiguous range of the stored samples
  std::size_t first = 0, last = b.n;
  b.window_range(options, first, last);
  const std::size_t m = last - first;
  std::size_t measured = 0;  // input-only samples (NaN relative) are never fitted
  for (std::size_t k = 0; k < m; ++k) {
    b.keep[k] = std::isfinite(b.y[first + k]) ? 1 : 0;
    measured += b.keep[k];
  }
  Problem problem(b.t.data() + first, b.y.data() + first, b.xi.data() + first, m, b.h.data(), b.velocity.data(),
                  b.keep.data(), options, b.exp_re.data(), b.exp_im.data());
  const int p = problem.parameters(), nl = problem.nonlinear();
  best.parameters = p;
  best.samples = measured;
  if (measured < static_cast<std::size_t>(p) + 2) {
    best.status = IdentifyStatus::too_short;
    return best;
  }
  const Real zeta_start = problem.damping_known() ? problem.known_damping() : Real(0.02);

  // 1. the grid of ωn, its three lowest local minima
  const Real span = Real(b.t[last - 1]) - Real(b.t[first]);
  std::array<Real, max_grid> grid{};
  const std::size_t grid_size = start_frequencies<Scalar>(grid, span, m);
  std::array<Real, max_grid> grid_cost{};
  problem.project(grid.data(), grid_size, zeta_start, grid_cost.data());
  std::array<std::size_t, max_starts> minima{};
  std::size_t found = 0;
  for (std::size_t i = 0; i < grid_size; ++i) {
    const bool left = i == 0 || grid_cost[i] <= grid_cost[i - 1];
    const bool right = i + 1 == grid_size || grid_cost[i] <= grid_cost[i + 1];
    if (!(left && right && isfinite(grid_cost[i]))) continue;
    insert_by_cost(minima, found, i, [&](std::size_t j) { return grid_cost[j]; });
  }

  // 2. Levenberg–Marquardt on (ωn[, ζ]) from each start (the hint first, then
  //    the grid minima by cost); the lowest cost wins. A start within one grid
  //    step of a solution already found is in its basin (skipped); a start
  //    whose cost after probe_iterations is still above abandon_ratio times the
  //    best is in a worse basin (abandoned).
  LevenbergMarquardtOptions<Real> settings = fit_settings<Real>(options.max_iterations);
  const int budget = settings.max_iterations;
  const auto evaluate = [&](const Vec& th, Mat& nm, Vec& gr) { return problem.pass(th, nm, gr); };
  const auto in_domain = [&](const Vec& th) { return problem.in_domain(th); };
  Vec theta(nl), best_theta;
  Mat normal(nl, nl);
  Vec gradient(nl);
  LinVec linear;
  typename Problem::Gram gram;
  Real best_cost = std::numeric_limits<Real>::infinity();
  int iterations = 0;
  const auto run = [&](Real wn, int limit) {
    if (isfinite(best_cost) && std::abs(wn - best_theta(0)) <= Real(1.5) * grid_step(span, best_theta(0))) return;
    theta(0) = wn;
    if (nl == 2) theta(1) = zeta_start;
    Real c = 0;
    settings.max_iterations = std::min(probe_iterations, limit);
    const auto probe = levenberg_marquardt(theta, normal, gradient, c, evaluate, in_domain, settings);
    const int tried = probe.iterations;
    iterations += tried;
    if (probe.status == LevenbergMarquardtStatus::iteration_limit && limit > tried) {
      if (isfinite(best_cost) && !(c <= Real(abandon_ratio) * best_cost)) return;
      settings.max_iterations = limit - tried;
      iterations += levenberg_marquardt(theta, normal, gradient, c, evaluate, in_domain, settings).iterations;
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
    for (std::size_t j = 0; j < found; ++j) run(grid[minima[j]], limit);
  };
  const auto refit = [&]() {  // the best solution, to convergence
    theta = best_theta;
    Real c = 0;
    settings.max_iterations = budget;
    iterations += levenberg_marquardt(theta, normal, gradient, c, evaluate, in_domain, settings).iterations;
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
    problem.residual_cost(best_theta, linear, b.residual.data());
    const std::size_t newly = reject(b, first, m, kept, Real(options.outlier_threshold));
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
    if (b.residual_test) {
      problem.residual_cost(best_theta, linear, b.residual.data());
      fill_whiteness(r, b.residual.data(), b.keep.data(), m);
    }
    r.outliers = rejected;
    r.iterations = iterations;
    if (!problem.damping_known() && r.ok() && r.zeta < Scalar(0)) clamp_negative_damping<Real>(r);
  };
  finish(best);

  // 6. β held at the midpoint (DampingMechanism::midpoint, or automatic):
  //    the free-β model's var(β̂), and var(d̂), cov(ω̂n, d̂), cov(ζ̂, d̂) of the
  //    midpoint's constraint d = β − ζωn, at the midpoint's solution with its
  //    noise level (its Fisher information: two sweeps). automatic estimates β
  //    instead if the log carries it (docs/identify.md: std β̂ ≤ ζ̂ω̂n), from
  //    the midpoint's solution to convergence; a result that keeps the
  //    midpoint carries ∂ω̂n/∂β and ∂ζ̂/∂β for its bias bound (fit()).
  const bool midpoint_held =
      options.damping_fit == DampingFit::automatic ||
      (options.damping_fit == DampingFit::declared && options.damping == DampingMechanism::midpoint);
  if (midpoint_held && best.ok() && kept >= static_cast<std::size_t>(p) + 3) {
    problem.set_input_damping_estimated(true);
    const Real noise = Real(best.noise_std);
    Real beta_variance = 0, constraint_variance = 0, wn_constraint_covariance = 0, zeta_constraint_covariance = 0;
    const bool moments = problem.input_damping_moments_at(best_theta, noise * noise, beta_variance, constraint_variance,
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
      iterations += levenberg_marquardt(theta, normal, gradient, c, evaluate, in_domain, settings).iterations;
      if (isfinite(c)) {
        best_theta = theta;
        linear = problem.last_linear();
        gram = problem.last_gram();
        best_cost = problem.residual_cost(best_theta, linear);
        IdentifyResult<Scalar> free;
        finish(free);
        if (free.ok()) return free;
      }
    }
    best.iterations = iterations;
  }
  return best;
}

}  // namespace one_mode
}  // namespace detail
}  // namespace swayless
