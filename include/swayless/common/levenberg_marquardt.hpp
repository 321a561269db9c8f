#pragma once
/// @file levenberg_marquardt.hpp
/// A small Levenberg–Marquardt minimiser of a sum of squares, noexcept and
/// allocation-free when used with fixed-capacity Eigen types (the refined
/// estimator fits at most three parameters). The caller supplies one "pass"
/// that evaluates the residuals at θ and fills the normal matrix JᵀJ and the
/// gradient Jᵀr; the minimiser only decides the steps.
///
/// Step: (JᵀJ + λ diag(JᵀJ)) δ = Jᵀr (Marquardt's scaling; λ is the method's
/// damping parameter, no damping of a mode). An accepted step (cost not
/// increased, inside the caller's domain) divides λ by `lambda_decrease`; a
/// rejected one multiplies it by `lambda_increase`. The minimiser returns a
/// LevenbergMarquardtSummary: the steps tried, the costs, and why it stopped.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>

#include "swayless/common/enum_names.hpp"

namespace swayless {

template <typename Scalar>
struct LevenbergMarquardtOptions {
  int max_iterations = 50;               ///< steps tried at most
  Scalar initial_lambda = Scalar(1e-4);  ///< λ at the start
  Scalar lambda_decrease = Scalar(10);   ///< λ /= this after an accepted step
  Scalar lambda_increase = Scalar(10);   ///< λ *= this after a rejected step
  Scalar min_lambda = Scalar(1e-12);     ///< λ never goes below
  Scalar max_lambda = Scalar(1e12);      ///< give up when λ exceeds it (no descent left)
  /// Converged when every accepted step is below step_tolerance relative to its
  /// parameter — |δ0| ≤ tol·|θ0| for the first (a positive scale such as ωn),
  /// |δi| ≤ tol·(1 + |θi|) for the others — far below any statistical resolution
  /// of realistic data (std(ω̂)/ωn ≥ 1e-5, std(ζ̂) ≥ 1e-5).
  Scalar step_tolerance = Scalar(1e-9);
  /// ... or when an accepted step lowers the cost by less than this fraction (a stall).
  Scalar cost_tolerance = Scalar(1e-12);
};

template <typename Scalar>
using LevenbergMarquardtSettings [[deprecated("renamed LevenbergMarquardtOptions")]] =
    LevenbergMarquardtOptions<Scalar>;

/// Why the minimiser stopped.
enum class LevenbergMarquardtStatus {
  ok,               ///< converged: an accepted step below step_tolerance, or a cost decrease below cost_tolerance
  stalled,          ///< λ exceeded max_lambda: no step inside the domain lowers the cost any more
  iteration_limit,  ///< max_iterations steps tried without converging
  abandoned,        ///< the caller's `keep_going` said stop (e.g. a start that cannot beat a better one)
};

template <>
struct EnumNames<LevenbergMarquardtStatus> {
  static constexpr EnumName<LevenbergMarquardtStatus> names[] = {
      {LevenbergMarquardtStatus::ok, "ok"},
      {LevenbergMarquardtStatus::stalled, "stalled"},
      {LevenbergMarquardtStatus::iteration_limit, "iteration_limit"},
      {LevenbergMarquardtStatus::abandoned, "abandoned"},
  };
  static constexpr std::size_t canonical = 4;
};

/// What levenberg_marquardt() did.
template <typename Scalar>
struct LevenbergMarquardtSummary {
  int iterations = 0;  ///< steps tried (accepted or rejected)
  Scalar initial_cost = std::numeric_limits<Scalar>::quiet_NaN(), final_cost = std::numeric_limits<Scalar>::quiet_NaN();
  LevenbergMarquardtStatus status = LevenbergMarquardtStatus::iteration_limit;
  bool ok() const noexcept { return status == LevenbergMarquardtStatus::ok; }
  /// The old return value, the steps tried.
  [[deprecated("use .iterations")]] operator int() const noexcept { return iterations; }  // NOLINT: implicit
};

/// levenberg_marquardt()'s default `keep_going`: never stops a run early.
struct KeepGoing {
  template <typename Scalar>
  bool operator()(int, Scalar, Scalar) const noexcept {
    return true;
  }
};

/// Minimises the cost returned by `pass` from `theta`.
/// @param pass      (const Vec& θ, Mat& normal, Vec& gradient) → cost Σ r²; may keep
///                  the residuals at θ as a side effect
/// @param in_domain (const Vec& θ) → bool: trial points outside are rejected unevaluated
/// @param keep_going (int steps tried, Scalar cost, Scalar its decrease) → bool, after
///                  every accepted step that has not converged: false stops the run
///                  there (LevenbergMarquardtStatus::abandoned)
/// @return the summary (steps tried, costs, status); on return theta, normal,
///         gradient and cost are those of the last accepted point, and `pass` was
///         last called there.
template <typename Scalar, typename Vec, typename Mat, typename Pass, typename InDomain,
          typename KeepGoingIf = KeepGoing>
LevenbergMarquardtSummary<Scalar> levenberg_marquardt(Vec& theta, Mat& normal, Vec& gradient, Scalar& cost, Pass&& pass,
                                                      InDomain&& in_domain,
                                                      const LevenbergMarquardtOptions<Scalar>& settings = {},
                                                      KeepGoingIf&& keep_going = {}) noexcept {
  using std::abs;
  using std::isfinite;
  const auto p = theta.size();
  LevenbergMarquardtSummary<Scalar> summary;
  cost = pass(theta, normal, gradient);
  summary.initial_cost = cost;
  bool last_pass_at_theta = true;
  Scalar lambda = settings.initial_lambda;
  Mat trial_normal(p, p);
  Vec trial_gradient(p);
  int tried = 0;
  while (tried < settings.max_iterations) {
    ++tried;
    Mat damped = normal;
    for (Eigen::Index i = 0; i < p; ++i) damped(i, i) *= (Scalar(1) + lambda);
    const Vec step = damped.ldlt().solve(gradient);
    const Vec trial = theta + step;
    Scalar trial_cost = std::numeric_limits<Scalar>::infinity();
    if (in_domain(trial)) {
      trial_cost = pass(trial, trial_normal, trial_gradient);
      last_pass_at_theta = false;
    }
    if (isfinite(trial_cost) && trial_cost <= cost) {
      bool small = abs(step(0)) <= settings.step_tolerance * abs(theta(0));
      for (Eigen::Index i = 1; i < p; ++i)
        small = small && abs(step(i)) <= settings.step_tolerance * (Scalar(1) + abs(theta(i)));
      const Scalar drop = cost - trial_cost;
      const bool converged = small || drop <= settings.cost_tolerance * cost;
      theta = trial;
      normal = trial_normal;
      gradient = trial_gradient;
      cost = trial_cost;
      last_pass_at_theta = true;
      lambda = std::max(lambda / settings.lambda_decrease, settings.min_lambda);
      if (converged) {
        summary.status = LevenbergMarquardtStatus::ok;
        break;
      }
      if (!keep_going(tried, cost, drop)) {
        summary.status = LevenbergMarquardtStatus::abandoned;
        break;
      }
    } else {
      lambda *= settings.lambda_increase;
      if (lambda > settings.max_lambda) {
        summary.status = LevenbergMarquardtStatus::stalled;
        break;
      }
    }
  }
  // the caller's side effects (residuals) must be those at theta
  if (!last_pass_at_theta) cost = pass(theta, normal, gradient);
  summary.iterations = tried;
  summary.final_cost = cost;
  return summary;
}

}  // namespace swayless
