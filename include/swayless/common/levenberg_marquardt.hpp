#pragma once
/// @file levenberg_marquardt.hpp
/// A small Levenberg–Marquardt minimiser of a sum of squares, noexcept and
/// allocation-free when used with fixed-capacity Eigen types (the refined
/// estimator fits at most three parameters). The caller supplies one "pass"
/// that evaluates the residuals at θ and fills the normal matrix JᵀJ and the
/// gradient Jᵀr; the minimiser only decides the steps.
///
/// Step: (JᵀJ + λ diag(JᵀJ)) δ = Jᵀr (Marquardt's scaling). An accepted step
/// (cost not increased, inside the caller's domain) divides λ by
/// `damping_decrease`; a rejected one multiplies it by `damping_increase`.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>

namespace swayless {

template <typename Scalar>
struct LevenbergMarquardtSettings {
  int max_iterations = 50;                ///< steps tried at most
  Scalar initial_damping = Scalar(1e-4);  ///< λ at the start
  Scalar damping_decrease = Scalar(10);   ///< λ /= this after an accepted step
  Scalar damping_increase = Scalar(10);   ///< λ *= this after a rejected step
  Scalar min_damping = Scalar(1e-12);     ///< λ never goes below
  Scalar max_damping = Scalar(1e12);      ///< give up when λ exceeds it (no descent left)
  /// Converged when every accepted step is below step_tolerance relative to its
  /// parameter — |δ0| ≤ tol·|θ0| for the first (a positive scale such as ωn),
  /// |δi| ≤ tol·(1 + |θi|) for the others — far below any statistical resolution
  /// of realistic data (std(ω̂)/ωn ≥ 1e-5, std(ζ̂) ≥ 1e-5).
  Scalar step_tolerance = Scalar(1e-9);
  /// ... or when an accepted step lowers the cost by less than this fraction (a stall).
  Scalar cost_tolerance = Scalar(1e-12);
};

/// Minimises the cost returned by `pass` from `theta`.
/// @param pass      (const Vec& θ, Mat& normal, Vec& gradient) → cost Σ r²; may keep
///                  the residuals at θ as a side effect
/// @param in_domain (const Vec& θ) → bool: trial points outside are rejected unevaluated
/// @return the number of steps tried; on return theta, normal, gradient and cost
///         are those of the last accepted point, and `pass` was last called there.
template <typename Scalar, typename Vec, typename Mat, typename Pass, typename InDomain>
int levenberg_marquardt(Vec& theta, Mat& normal, Vec& gradient, Scalar& cost, Pass&& pass, InDomain&& in_domain,
                        const LevenbergMarquardtSettings<Scalar>& settings = {}) noexcept {
  using std::abs;
  using std::isfinite;
  const auto p = theta.size();
  cost = pass(theta, normal, gradient);
  bool last_pass_at_theta = true;
  Scalar lambda = settings.initial_damping;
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
      const bool converged = small || (cost - trial_cost) <= settings.cost_tolerance * cost;
      theta = trial;
      normal = trial_normal;
      gradient = trial_gradient;
      cost = trial_cost;
      last_pass_at_theta = true;
      lambda = std::max(lambda / settings.damping_decrease, settings.min_damping);
      if (converged) break;
    } else {
      lambda *= settings.damping_increase;
      if (lambda > settings.max_damping) break;
    }
  }
  // the caller's side effects (residuals) must be those at theta
  if (!last_pass_at_theta) cost = pass(theta, normal, gradient);
  return tried;
}

}  // namespace swayless
