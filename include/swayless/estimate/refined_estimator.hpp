#pragma once
/// @file refined_estimator.hpp
/// A lock-time estimate of (ωn, ζ) at the statistical limit, with its uncertainty.
///
/// The algebraic estimate of eq. 21 is exact for noise-free data but uses the
/// data of one instant: measurement noise in x(t) at that instant goes straight
/// into it. RefinedEstimator keeps the algebraic O(1) estimator running (the
/// paper's "pointwise" estimate, also its starting point) and stores every sample
/// in a buffer whose capacity is fixed at construction. At lock time refine()
/// fits the analytic velocity-step response (step_response.hpp)
///
///   y_k = x(t_k; ωn, ζ) [+ c] + n_k
///
/// to all stored samples by Levenberg–Marquardt (maximum likelihood for white
/// Gaussian noise, which is efficient: it reaches the Cramér–Rao bound), with
///  - an unknown constant offset c (camera-to-marker mounting) as a third
///    parameter when the user declares the offset unknown, and not otherwise
///    (estimating a known offset would only cost accuracy);
///  - outlier rejection: after a fit, samples whose residual exceeds
///    `outlier_threshold` robust standard deviations (1.4826 · median |r|) are
///    dropped and the fit is repeated (at most three rounds);
///  - the covariance s² (JᵀJ)⁻¹ at the solution, s² = Σ r² / (n − p) over the
///    samples kept, giving wn_std, zeta_std and noise_std.
///
/// Per-sample update() is O(1), noexcept and allocation-free; refine() is O(n)
/// per iteration, noexcept and allocation-free (all buffers are sized at
/// construction). Construction validates and throws std::invalid_argument.

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "swayless/common/levenberg_marquardt.hpp"
#include "swayless/common/outlier_rejection.hpp"
#include "swayless/common/statistics.hpp"
#include "swayless/common/validate.hpp"
#include "swayless/estimate/algebraic_estimator.hpp"
#include "swayless/estimate/capacity.hpp"
#include "swayless/estimate/integrals.hpp"
#include "swayless/model/step_response.hpp"

namespace swayless {

template <typename Scalar>
struct RefinedOptions {
  /// Velocity step V (units of x per s), signed, non-zero.
  Scalar magnitude = Scalar(1);
  /// If set, ζ is known and only ωn (and the offset) is fitted.
  std::optional<Scalar> known_damping;
  /// false: the measurements carry an unknown constant offset (estimated).
  bool offset_known = true;
  /// Most samples stored for the fit; later samples still feed the algebraic
  /// estimator but are not stored (dropped_samples() counts them).
  std::size_t capacity = 4096;
  /// The fit is reported valid only if std(ωn) ≤ max_relative_std · ωn; above it
  /// the data cannot tell ωn (noise far above the swing, too short a window) and
  /// the status is too_uncertain. In (0, ∞]; +∞ disables the gate.
  Scalar max_relative_std = Scalar(0.25);
  /// Outlier threshold in robust standard deviations; ≤ 0 disables rejection.
  Scalar outlier_threshold = Scalar(4.5);
  int max_iterations = 50;
  /// Where the damping acts (driven_mode.hpp), for the pointwise (algebraic)
  /// estimate only; refine() fits the ideal velocity step of eq. 15 (absolute).
  DampingMechanism damping = DampingMechanism::absolute;
};

/// The uncertainty gate std(ωn)/ωn ≤ max_relative_std must be > 0; +inf disables it.
template <typename Scalar>
validate::Status check_relative_std_gate(const char* who, Scalar max_relative_std) {
  if (!(max_relative_std > Scalar(0)))
    return {validate::message(who, "max_relative_std", "be > 0 (inf disables the gate)",
                              static_cast<double>(max_relative_std))};
  return {};
}
/// @throws std::invalid_argument unless max_relative_std > 0.
template <typename Scalar>
void validate_relative_std_gate(const char* who, Scalar max_relative_std) {
  validate::require(check_relative_std_gate(who, max_relative_std), who, "max_relative_std");
}

/// A refined estimate. status: valid; damping_out_of_range (ζ̂ < 0 or ≥ 1, the
/// values are the unconstrained fit); too_uncertain (std(ωn) > max_relative_std ·
/// ωn; the values are the fit's); not_yet_valid (too few samples);
/// nonpositive_stiffness / singular (no usable start or a degenerate fit).
template <typename Scalar>
struct RefinedEstimate {
  Scalar wn = std::numeric_limits<Scalar>::quiet_NaN();
  Scalar zeta = std::numeric_limits<Scalar>::quiet_NaN();
  Scalar wn_std = std::numeric_limits<Scalar>::quiet_NaN();    ///< from the fit's covariance
  Scalar zeta_std = std::numeric_limits<Scalar>::quiet_NaN();  ///< 0 when ζ is known
  Scalar wn_zeta_correlation = Scalar(0);                      ///< of the fit's (ω̂n, ζ̂); 0 when ζ is held
  Scalar offset = Scalar(0);                                   ///< estimated offset (0 if known)
  Scalar offset_std = Scalar(0);
  Scalar noise_std = std::numeric_limits<Scalar>::quiet_NaN();  ///< s, from the residuals
  Scalar time = Scalar(0);                                      ///< newest sample used
  std::size_t samples = 0;                                      ///< samples in the fit (after rejection)
  std::size_t outliers = 0;                                     ///< samples rejected
  int iterations = 0;
  bool damping_known = false;  ///< ζ was not fitted (known, or fixed by the caller)
  EstimateStatus status = EstimateStatus::not_yet_valid;
  bool ok() const noexcept { return status == EstimateStatus::ok; }
  [[deprecated("use ok()")]] bool valid() const noexcept { return ok(); }
};

/// The options' rules, reported: a finite non-zero step magnitude, a known
/// damping in [0, 1), a capacity in [8, max_fit_capacity], max_relative_std > 0,
/// max_iterations in [1, 10⁶], a finite outlier threshold, a damping mechanism
/// of its enum.
template <typename Scalar>
validate::Status check(const RefinedOptions<Scalar>& o, const char* who = "RefinedEstimator") {
  namespace check = validate::check;
  validate::Status s;
  if (!(s = check::nonzero(who, "step magnitude", o.magnitude))) return s;
  if (o.known_damping && !(s = check::damping_ratio(who, "known damping ratio", *o.known_damping))) return s;
  if (!(s = check::count_in_range(who, "capacity (samples)", static_cast<long long>(o.capacity), 8,
                                  static_cast<long long>(max_fit_capacity))))
    return s;
  if (!(s = check_relative_std_gate(who, o.max_relative_std))) return s;
  if (!(s = check::count_in_range(who, "max_iterations", o.max_iterations, 1, 1000000))) return s;
  if (!(s = check::finite(who, "outlier_threshold", o.outlier_threshold))) return s;
  if (!(s = check::one_of(who, "damping mechanism", o.damping))) return s;
  return s;
}

namespace detail {
/// A refined fit's ζ̂ < 0 (noise on a lightly damped mode, status
/// damping_out_of_range) reported as ζ = 0: ω̂n stays the unconstrained fit's
/// (unbiased), its std widened for the constraint (clamped_damping_wn_std(),
/// common/statistics.hpp), the status ok or too_uncertain under the gate
/// std(ωn) ≤ max_relative_std · ωn.
template <typename Scalar>
void clamp_negative_damping(RefinedEstimate<Scalar>& r, Scalar max_relative_std) noexcept {
  r.wn_std = clamped_damping_wn_std(r.wn_std, r.zeta, r.zeta_std, r.wn_zeta_correlation);
  r.zeta = Scalar(0);
  r.status = r.wn_std <= max_relative_std * r.wn ? EstimateStatus::ok : EstimateStatus::too_uncertain;
}
}  // namespace detail

template <typename Scalar>
class RefinedEstimator {
 public:
  using Options = RefinedOptions<Scalar>;
  using Estimate = RefinedEstimate<Scalar>;

  /// @throws std::invalid_argument on a zero/non-finite magnitude, a known damping
  ///         outside [0, 1), a capacity outside [8, max_fit_capacity],
  ///         max_relative_std ≤ 0, max_iterations < 1 or a damping mechanism
  ///         that is not one of the enumerators.
  explicit RefinedEstimator(const Options& options)
      : options_(validated(options)), pointwise_(algebraic_options(options_)) {
    t_.resize(options_.capacity);
    y_.resize(options_.capacity);
    r_.resize(options_.capacity);
    keep_.resize(options_.capacity);
    scratch_.resize(options_.capacity);
    reset();
  }

  void reset() noexcept {
    pointwise_.reset();
    n_ = 0;
    dropped_ = 0;
    first_ = Scalar(0);
    have_first_ = false;
  }

  /// Feed the measurement y at time t (s from the step). O(1), noexcept.
  /// With an unknown offset, the algebraic (pointwise) estimator sees y − y(first
  /// sample): the payload is at rest at t = 0, so this removes the offset up to
  /// the noise of one sample; the fit estimates it properly.
  EstimateStatus update(Scalar t, Scalar y) noexcept { return feed(t, y, nullptr); }

  /// The same with the trolley's measured position at t (x_i(0) = 0), passed to
  /// the pointwise estimator (AlgebraicEstimator::update(t, x, trolley): any
  /// measured motion). The sample (t, y) is stored as by update(t, y); refine()
  /// still fits the ideal velocity step of magnitude V. The run's first sample
  /// fixes the form: a sample of the other form is rejected (not stored).
  EstimateStatus update(Scalar t, Scalar y, Scalar trolley) noexcept { return feed(t, y, &trolley); }

  /// The algebraic (eq. 21) estimate after the latest sample.
  const ModeEstimate<Scalar>& pointwise() const noexcept { return pointwise_.estimate(); }
  /// The algebraic estimator itself (integrals, options).
  const AlgebraicEstimator<Scalar>& algebraic() const noexcept { return pointwise_; }
  std::size_t stored_samples() const noexcept { return n_; }
  std::size_t dropped_samples() const noexcept { return dropped_; }
  const Options& options() const noexcept { return options_; }

  /// Fit all stored samples (see file comment). noexcept, no allocation.
  /// @param known_damping if set, ζ is held at this value (overrides the fit of
  ///        ζ and the options' known_damping).
  Estimate refine(std::optional<Scalar> known_damping = std::nullopt) noexcept {
    Estimate e;
    e.time = n_ > 0 ? t_[n_ - 1] : Scalar(0);
    const std::optional<Scalar> zeta_fixed = known_damping ? known_damping : options_.known_damping;
    e.damping_known = zeta_fixed.has_value();
    if (known_damping && !(*known_damping >= Scalar(0) && *known_damping < Scalar(1))) {
      e.status = EstimateStatus::damping_out_of_range;  // a held ζ outside [0, 1) (or NaN): no fit
      return e;
    }
    const int p = 1 + (zeta_fixed ? 0 : 1) + (options_.offset_known ? 0 : 1);
    if (n_ < static_cast<std::size_t>(p) + 4) return e;  // not_yet_valid
    Vec theta = Vec::Zero(p);
    if (!initial_guess(theta, zeta_fixed)) {
      e.status = EstimateStatus::nonpositive_stiffness;
      return e;
    }
    for (std::size_t i = 0; i < n_; ++i) keep_[i] = 1;
    std::size_t kept = n_, rejected = 0;
    Mat normal(p, p);
    Vec gradient(p);
    Scalar cost = 0;
    int iterations = zeta_fixed ? 0 : fit_with_damping_held(theta);
    for (int round = 0; round < max_fit_rounds; ++round) {
      iterations += fit(theta, zeta_fixed, normal, gradient, cost);
      if (!(options_.outlier_threshold > Scalar(0)) || round == max_fit_rounds - 1) break;
      const std::size_t newly = reject_outliers(kept);
      if (newly == 0) break;
      rejected += newly;
      kept -= newly;
      if (kept < static_cast<std::size_t>(p) + 4) {
        e.status = EstimateStatus::singular;
        return e;
      }
    }
    e.samples = kept;
    e.outliers = rejected;
    e.iterations = iterations;
    fill_from_solution(e, theta, zeta_fixed, normal, cost);
    return e;
  }

 private:
  using Mat = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, 0, 3, 3>;
  using Vec = Eigen::Matrix<Scalar, Eigen::Dynamic, 1, 0, 3, 1>;

  static Options validated(const Options& o) {
    validate::require(check(o), "RefinedEstimator", "options");
    return o;
  }
  static AlgebraicOptions<Scalar> algebraic_options(const Options& o) {
    AlgebraicOptions<Scalar> a;
    a.input = StepInput::velocity;
    a.magnitude = o.magnitude;
    a.known_damping = o.known_damping;
    a.damping = o.damping;
    return a;
  }

  // Both update() forms: checks, the pointwise estimator (which also rejects a
  // non-finite trolley position and a sample of the other form), the store.
  EstimateStatus feed(Scalar t, Scalar y, const Scalar* trolley) noexcept {
    using std::isfinite;
    if (!isfinite(t) || !isfinite(y) || t < Scalar(0) || (n_ + dropped_ > 0 && !(t > last_t_)))
      return EstimateStatus::rejected_sample;
    const Scalar first = have_first_ ? first_ : options_.offset_known ? Scalar(0) : y;
    const EstimateStatus s = trolley ? pointwise_.update(t, y - first, *trolley) : pointwise_.update(t, y - first);
    if (s == EstimateStatus::rejected_sample) return s;
    first_ = first;
    have_first_ = true;
    last_t_ = t;
    if (n_ < options_.capacity) {
      t_[n_] = t;
      y_[n_] = y;
      ++n_;
    } else {
      ++dropped_;
    }
    return s;
  }

  // Starting point. Candidates from the algebraic equations over the stored
  // samples, the best (lowest least-squares cost) wins:
  //  1. least squares of the second row (eq. 20, integrals only: little noise)
  //     over the second half of the samples, for (a, b) = (2ζωn, ωn²), on y − y₀
  //     when the offset is unknown (y₀ the first sample: the payload is at rest);
  //  2. offset c unknown: I_n(y) = I_n(x) + c tⁿ/n!, so eq. 20 is linear in
  //     (a, b, c, ac, bc):  I1 + a I2 + b (I3 − V t⁴/24) − c t − (ac) t²/2 − (bc) t³/6 = 0,
  //     least squares over the last three quarters of the samples;
  //  3. the pointwise estimate (eq. 21, or eq. 20 with ζ known) at the newest sample.
  bool initial_guess(Vec& theta, const std::optional<Scalar>& zeta_fixed) const noexcept {
    using std::isfinite;
    using std::sqrt;
    const Scalar V = options_.magnitude;
    const bool with_offset = !options_.offset_known;
    const Scalar y0 = with_offset ? y_[0] : Scalar(0);
    using Mat5 = Eigen::Matrix<Scalar, 5, 5>;
    using Vec5 = Eigen::Matrix<Scalar, 5, 1>;
    Mat5 n_plain = Mat5::Zero(), n_offset = Mat5::Zero();
    Vec5 r_plain = Vec5::Zero(), r_offset = Vec5::Zero(), phi;
    IteratedIntegrals<Scalar, 3> plain, raw;  // of y − y0, and of y
    if (t_[0] > Scalar(0)) {
      plain.update(Scalar(0), Scalar(0));
      raw.update(Scalar(0), y0);
    }
    const Scalar t_end = t_[n_ - 1];
    for (std::size_t k = 0; k < n_; ++k) {
      const Scalar t = t_[k], t4 = V * t * t * t * t / Scalar(24);
      plain.update(t, y_[k] - y0);
      if (t >= plain_start_fraction * t_end && plain.count() >= 4) {
        phi.head(2) << plain.integral(2), plain.integral(3) - t4;
        n_plain.topLeftCorner(2, 2).noalias() += phi.head(2) * phi.head(2).transpose();
        r_plain.head(2).noalias() -= phi.head(2) * plain.integral(1);
      }
      if (!with_offset) continue;
      raw.update(t, y_[k]);
      if (t >= offset_start_fraction * t_end && raw.count() >= 4) {
        phi << raw.integral(2), raw.integral(3) - t4, -t, -t * t / Scalar(2), -t * t * t / Scalar(6);
        n_offset.noalias() += phi * phi.transpose();
        r_offset.noalias() -= phi * raw.integral(1);
      }
    }
    Scalar best_cost = std::numeric_limits<Scalar>::infinity();
    auto consider = [&](Scalar wn, Scalar zeta) {
      if (!(isfinite(wn) && wn > Scalar(0))) return;
      if (zeta_fixed) zeta = *zeta_fixed;
      if (!isfinite(zeta)) zeta = Scalar(0);
      zeta = std::min(std::max(zeta, Scalar(0)), max_start_damping);
      Scalar offset = 0;
      const Scalar c = start_cost(wn, zeta, offset);
      if (!(c < best_cost)) return;
      best_cost = c;
      int i = 0;
      theta(i++) = wn;
      if (!zeta_fixed) theta(i++) = zeta;
      if (with_offset) theta(i++) = offset;
    };
    auto from_ls = [&](const Mat5& normal, const Vec5& rhs, int q) {
      Vec5 scale = Vec5::Ones();  // column equilibration: the columns differ by orders of magnitude
      for (int i = 0; i < q; ++i) scale(i) = normal(i, i) > Scalar(0) ? Scalar(1) / sqrt(normal(i, i)) : Scalar(1);
      const Mat5 scaled = scale.asDiagonal() * normal * scale.asDiagonal();
      const Eigen::Matrix<Scalar, Eigen::Dynamic, 1, 0, 5, 1> u =
          scale.head(q).asDiagonal() * scaled.topLeftCorner(q, q).ldlt().solve((scale.asDiagonal() * rhs).head(q));
      if (u.allFinite() && u(1) > Scalar(0)) consider(sqrt(u(1)), u(0) / (Scalar(2) * sqrt(u(1))));
    };
    from_ls(n_plain, r_plain, 2);
    // ζ = 0 in eq. 20: b alone (robust when the two-unknown solve is not)
    if (n_plain(1, 1) > Scalar(0) && r_plain(1) > Scalar(0)) consider(sqrt(r_plain(1) / n_plain(1, 1)), Scalar(0));
    if (with_offset) from_ls(n_offset, r_offset, 5);
    const auto& pe = pointwise_.estimate();
    consider(pe.wn, pe.zeta);
    // 4. The best point of a coarse log-spaced grid of ωn over what the data can
    //    tell (grid_min_periods to grid_max_periods periods in the window), costed
    //    on every grid_stride-th sample. Noise or a gap can throw all the algebraic
    //    starts out of the global minimum's basin, and LM then settles in a wrong
    //    local minimum that looks confident (seen: ωn 8.48 fitted as 42 rad/s).
    const Scalar span = t_end > Scalar(0) ? t_end : Scalar(1);
    const Scalar w_lo = Scalar(2) * pi<Scalar> * grid_min_periods / span;
    const Scalar ratio = std::pow(grid_max_periods / grid_min_periods, Scalar(1) / Scalar(grid_points - 1));
    const Scalar zeta_grid = zeta_fixed ? *zeta_fixed : Scalar(0.05);
    Scalar grid_best = std::numeric_limits<Scalar>::infinity(), grid_wn = 0, w = w_lo;
    for (int i = 0; i < grid_points; ++i, w *= ratio) {
      Scalar unused = 0;
      const Scalar c = start_cost(w, zeta_grid, unused, grid_stride);
      if (c < grid_best) grid_best = c, grid_wn = w;
    }
    consider(grid_wn, zeta_grid);
    return isfinite(best_cost);
  }

  static constexpr int grid_points = 16;
  static constexpr std::size_t grid_stride = 4;
  static constexpr Scalar grid_min_periods = Scalar(0.2), grid_max_periods = Scalar(20);

  // Least-squares cost of a start (ωn, ζ) on the kept samples, with the offset
  // (if unknown) at its optimum, the mean residual.
  // (stride > 1: every stride-th sample only, for a cheap comparison of starts).
  Scalar start_cost(Scalar wn, Scalar zeta, Scalar& offset, std::size_t stride = 1) const noexcept {
    const VelocityStepModel<Scalar> model(wn, zeta, options_.magnitude);
    Scalar sum = 0, sum2 = 0;
    std::size_t used = 0;
    for (std::size_t k = 0; k < n_; k += stride, ++used) {
      const Scalar r = y_[k] - model(t_[k]).x;
      sum += r;
      sum2 += r * r;
    }
    if (options_.offset_known) {
      offset = 0;
      return sum2;
    }
    offset = sum / Scalar(used);
    return sum2 - sum * offset;
  }

  // One pass: residuals r = y − model, normal matrix JᵀJ and gradient Jᵀr over
  // the kept samples; returns the cost Σ r².
  Scalar pass(const Vec& theta, const std::optional<Scalar>& zeta_fixed, Mat& normal, Vec& gradient) noexcept {
    const int p = static_cast<int>(theta.size());
    const Scalar wn = theta(0);
    const Scalar zeta = zeta_fixed ? *zeta_fixed : theta(1);
    const Scalar offset = options_.offset_known ? Scalar(0) : theta(p - 1);
    normal.setZero(p, p);
    gradient.setZero(p);
    Scalar cost = 0;
    Eigen::Matrix<Scalar, Eigen::Dynamic, 1, 0, 3, 1> j(p);
    const VelocityStepModel<Scalar> model(wn, zeta, options_.magnitude);
    for (std::size_t k = 0; k < n_; ++k) {
      const auto m = model(t_[k]);
      const Scalar r = y_[k] - m.x - offset;
      r_[k] = r;
      if (!keep_[k]) continue;
      int i = 0;
      j(i++) = m.d_wn;
      if (!zeta_fixed) j(i++) = m.d_zeta;
      if (!options_.offset_known) j(i++) = Scalar(1);
      normal.noalias() += j * j.transpose();
      gradient.noalias() += j * r;
      cost += r * r;
    }
    return cost;
  }

  // Levenberg–Marquardt from theta (levenberg_marquardt.hpp); leaves normal,
  // gradient, cost and the residuals r_ at the solution.
  int fit(Vec& theta, const std::optional<Scalar>& zeta_fixed, Mat& normal, Vec& gradient, Scalar& cost) noexcept {
    using std::isfinite;
    LevenbergMarquardtOptions<Scalar> settings;
    settings.max_iterations = options_.max_iterations;
    const auto evaluate = [&](const Vec& th, Mat& n, Vec& g) { return pass(th, zeta_fixed, n, g); };
    const auto in_domain = [&](const Vec& th) {
      return isfinite(th(0)) && th(0) > Scalar(0) &&
             (zeta_fixed || (th(1) > fit_damping_min && th(1) < fit_damping_max));
    };
    return levenberg_marquardt(theta, normal, gradient, cost, evaluate, in_domain, settings).iterations;
  }

  // Stage 1 of a fit with ζ free: ζ held at its starting value. With less than a
  // period of data ζ is weakly determined and a joint start far from the
  // optimum can wander; ωn (and the offset) first, then everything from there.
  int fit_with_damping_held(Vec& theta) noexcept {
    const int p = static_cast<int>(theta.size());
    Vec reduced(p - 1);
    reduced(0) = theta(0);
    if (p == 3) reduced(1) = theta(2);
    Mat normal(p - 1, p - 1);
    Vec gradient(p - 1);
    Scalar cost = 0;
    const int iterations = fit(reduced, std::optional<Scalar>(theta(1)), normal, gradient, cost);
    theta(0) = reduced(0);
    if (p == 3) theta(2) = reduced(1);
    return iterations;
  }

  // The estimate at the solution: covariance s² (JᵀJ)⁻¹ with s² = cost / (n − p)
  // over the kept samples, and the status (validity, damping, uncertainty gate).
  void fill_from_solution(Estimate& e, const Vec& theta, const std::optional<Scalar>& zeta_fixed, const Mat& normal,
                          Scalar cost) const noexcept {
    using std::isfinite;
    using std::sqrt;
    const int p = static_cast<int>(theta.size());
    const Scalar s2 = cost / (Scalar(e.samples) - Scalar(p));
    Eigen::LDLT<Mat> ldlt(normal);
    if (ldlt.info() != Eigen::Success || !(ldlt.isPositive())) {
      e.status = EstimateStatus::singular;
      return;
    }
    const Mat cov = ldlt.solve(Mat::Identity(p, p)) * s2;
    const auto std_of = [&](int i) { return sqrt(std::max(cov(i, i), Scalar(0))); };
    int i = 0;
    e.wn = theta(i);
    e.wn_std = std_of(i++);
    if (zeta_fixed) {
      e.zeta = *zeta_fixed;
      e.zeta_std = Scalar(0);
    } else {
      e.zeta = theta(i);
      e.zeta_std = std_of(i);
      const Scalar spread = e.wn_std * e.zeta_std;
      e.wn_zeta_correlation = spread > Scalar(0) ? std::clamp(cov(0, i) / spread, Scalar(-1), Scalar(1)) : Scalar(0);
      ++i;
    }
    if (!options_.offset_known) {
      e.offset = theta(i);
      e.offset_std = std_of(i);
    }
    e.noise_std = sqrt(std::max(s2, Scalar(0)));
    if (!isfinite(e.wn) || !isfinite(e.zeta) || !isfinite(e.wn_std) || !isfinite(e.zeta_std) ||
        !isfinite(e.noise_std) || !isfinite(e.offset) || !isfinite(e.offset_std))
      e.status = EstimateStatus::singular;
    else if (!(e.wn > Scalar(0)))
      e.status = EstimateStatus::nonpositive_stiffness;
    else if (!accept_damping(e.zeta))
      e.status = EstimateStatus::damping_out_of_range;
    else if (!(e.wn_std <= options_.max_relative_std * e.wn))
      e.status = EstimateStatus::too_uncertain;
    else
      e.status = EstimateStatus::ok;
  }

  // Outlier marking (outlier_rejection.hpp) on the residuals at the current fit.
  std::size_t reject_outliers(std::size_t kept) noexcept {
    using std::abs;
    Scalar largest = 0;
    for (std::size_t k = 0; k < n_; ++k)
      if (keep_[k]) largest = std::max(largest, abs(y_[k]));
    // never call round-off an outlier (noise-free data)
    const Scalar floor = roundoff_floor * std::numeric_limits<Scalar>::epsilon() * (largest + Scalar(1));
    return swayless::reject_outliers(r_, keep_, scratch_, n_, kept, options_.outlier_threshold, floor);
  }

  /// ζ range a trial step may reach during the fit (a negative ζ̂ is reported
  /// and projected by the caller; ζ ≥ 1 has no oscillation to fit).
  static constexpr Scalar fit_damping_min = Scalar(-0.9), fit_damping_max = Scalar(0.99);
  /// Fit → reject outliers → refit, at most this many fits.
  static constexpr int max_fit_rounds = 4;
  /// Outliers are never smaller than roundoff_floor · ε · (max |y| + 1).
  static constexpr Scalar roundoff_floor = Scalar(1e3);
  /// The algebraic starts use the last (1 − fraction) of the window: eq. 20
  /// without an offset over its second half, with an offset over the last three quarters.
  static constexpr Scalar plain_start_fraction = Scalar(0.5), offset_start_fraction = Scalar(0.25);
  /// Starts are clamped to ζ ∈ [0, max_start_damping].
  static constexpr Scalar max_start_damping = Scalar(0.5);

  Options options_;
  AlgebraicEstimator<Scalar> pointwise_;
  std::vector<Scalar> t_, y_, r_, scratch_;
  std::vector<unsigned char> keep_;
  std::size_t n_ = 0, dropped_ = 0;
  Scalar first_ = 0, last_t_ = 0;
  bool have_first_ = false;
};

}  // namespace swayless
