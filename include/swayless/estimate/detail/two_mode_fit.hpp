#pragma once
/// @file two_mode_fit.hpp
/// identify()'s two-mode fit (docs/identify.md, "A second mode"): a grid of
/// (ω1, ω2) about the one-mode fit, Levenberg–Marquardt on TwoModeProblem from
/// its lowest minima, the covariance.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>

#include "swayless/common/constants.hpp"
#include "swayless/common/levenberg_marquardt.hpp"
#include "swayless/estimate/detail/fit_buffers.hpp"
#include "swayless/estimate/detail/fit_common.hpp"
#include "swayless/estimate/detail/two_mode_problem.hpp"
#include "swayless/estimate/identify_options.hpp"
#include "swayless/estimate/identify_result.hpp"

namespace swayless {
namespace detail {
namespace two_mode {

/// The two-mode fit's grid (docs/identify.md, "A second mode"): ω1 = ω̂1 (1 + k ·
/// grid_w1_step) for |k| ≤ grid_w1_half_rows (±16 %: the one-mode ω̂1 is −9 % off
/// on the example rig at 2000 mm/s², and the cost's valley in ω1 is a few %
/// wide), ζ1 at most max_grid_zeta, and Levenberg–Marquardt from the max_starts
/// lowest minima.
inline constexpr int grid_w1_half_rows = 4;
inline constexpr double grid_w1_step = 0.04;
inline constexpr double max_grid_zeta = 0.2;
/// The grid also at ζ1 = 0 where ζ̂ ω̂ T is at least this (T the span): the
/// modes' amplitudes then differ by 10 % or more between the two grids. Below
/// it the second grid would be the first one again, at +10–12 % of the
/// two-mode fit's cost (docs/benchmarks.md).
inline constexpr double grid_zero_zeta_decay = 0.1;
inline constexpr std::size_t max_starts = 2;
/// SecondModeDecay::free: the grid at each of these ζ2 (docs/identify.md, "A fast
/// transient": the real crane's 10–15 Hz transient decays with ζ2 ≈ 0.03–0.10).
inline constexpr std::array<double, 2> grid_free_zeta2 = {0.03, 0.1};
/// A start after the first is abandoned when this many times its pace (its last
/// step's cost decrease, per step left) cannot reach the best cost so far.
inline constexpr double abandon_pace = 10;

/// A fast transient's solution at a neighbouring latency (SecondModeDecay::free,
/// the latency profile of mode_identifier.hpp): the next fit's one start instead
/// of its grid (continuation along the profile).
template <typename Real>
struct TransientStart {
  Real w1 = 0, zeta1 = 0, w2 = 0, zeta2 = 0;
};

/// The start of `r`, a fit that kept a fast transient.
template <typename Scalar>
TransientStart<IdentifyReal<Scalar>> transient_start(const IdentifyResult<Scalar>& r) noexcept {
  using Real = IdentifyReal<Scalar>;
  return {Real(r.wn), Real(r.unclamped_zeta), Real(r.second_wn), Real(r.second_zeta)};
}

/// The grid's starts (docs/identify.md, "A second mode") for `problem` on the
/// samples of `b`, spanning `span` s, about the one-mode fit `one`: the
/// (ω1[, ζ1], ω2) of its lowest local minima in `starts`; returns how many.
template <typename Scalar, typename Problem>
std::size_t grid_starts(Problem& problem, FitBuffers<Scalar>& b, const IdentifyResult<Scalar>& one,
                        IdentifyReal<Scalar> span, IdentifyReal<Scalar> w2_max,
                        std::array<typename Problem::NlVec, max_starts>& starts) noexcept {
  using Real = IdentifyReal<Scalar>;
  using std::isfinite;
  const int nl = problem.nonlinear();
  // the grid (docs/identify.md): ω1 about the one-mode ω̂1, ζ1 at its ζ̂ within
  // [0, max_grid_zeta] and at 0, ω2 in steps of max(π/(4T), 5 %) from 1.5 ω̂1;
  // the lowest local minima (≤ their four neighbours) of the lower of the two
  // costs per point are the starts
  const Real zeta_fit = std::min(std::max(Real(one.unclamped_zeta), Real(0)), Real(max_grid_zeta));
  // (a fast transient, SecondModeDecay::free, at any ω2 up to 0.9 w2_max: it dies
  // out early, so the span does not bound its number of cycles)
  const Real lo = Real(1.5) * Real(one.wn),
             hi = problem.free_decay() ? Real(0.9) * w2_max
                                       : std::min(Real(2) * pi<Real> * Real(25) / span, Real(0.9) * w2_max);
  std::array<Real, max_grid> w2{};
  std::size_t size = 0;
  for (Real w = lo; w <= hi && size < max_grid; w += grid_step(span, w)) w2[size++] = w;
  constexpr int rows = 2 * grid_w1_half_rows + 1;
  static_assert(static_cast<std::size_t>(rows) <= Problem::max_grid_rows, "the two-mode grid's rows");
  std::array<Real, rows> w1{};
  for (int r = 0; r < rows; ++r)
    w1[static_cast<std::size_t>(r)] = Real(one.wn) * (Real(1) + Real(r - grid_w1_half_rows) * Real(grid_w1_step));
  std::array<Real, rows * max_grid> cost{}, cost_other{};
  // per point: which ζ1 (bit 0: 0, else ζ̂) and which free ζ2 (the rest) gave its cost
  std::array<unsigned char, rows * max_grid> choice{};
  const bool free_decay = problem.free_decay();
  const std::size_t decays = free_decay ? grid_free_zeta2.size() : 1;
  // at ζ1 = 0 too where ζ̂ decays the modes over the span by e^(−grid_zero_zeta_decay)
  // or more (the two grids differ): the better of the grids per point
  const bool zero_zeta = !problem.damping_known() && zeta_fit * Real(one.wn) * span >= Real(grid_zero_zeta_decay);
  for (std::size_t d = 0; d < decays; ++d) {
    const Real z2 = free_decay ? Real(grid_free_zeta2[d]) : Real(0);
    for (int low = 0; low <= (zero_zeta ? 1 : 0); ++low) {
      const bool first_grid = d == 0 && low == 0;
      problem.grid(w1.data(), rows, low ? Real(0) : zeta_fit, Real(one.wn), w2.data(), size, b.grid_rows.data(),
                   first_grid ? cost.data() : cost_other.data(), max_grid, z2);
      if (first_grid) continue;
      for (std::size_t at = 0; at < cost.size(); ++at)
        if (cost_other[at] < cost[at] || !isfinite(cost[at])) {
          cost[at] = cost_other[at];
          choice[at] = static_cast<unsigned char>(2 * d + static_cast<std::size_t>(low));
        }
    }
  }
  std::array<std::size_t, max_starts> minima{};  // r · max_grid + i, by cost
  std::size_t found = 0;
  for (int r = 0; r < rows; ++r) {
    for (std::size_t i = 0; i < size; ++i) {
      const std::size_t at = static_cast<std::size_t>(r) * max_grid + i;
      const Real c = cost[at];
      if (!isfinite(c)) continue;
      if ((i > 0 && cost[at - 1] < c) || (i + 1 < size && cost[at + 1] < c) || (r > 0 && cost[at - max_grid] < c) ||
          (r + 1 < rows && cost[at + max_grid] < c))
        continue;
      insert_by_cost(minima, found, at, [&](std::size_t j) { return cost[j]; });
    }
  }
  for (std::size_t j = 0; j < found; ++j) {
    typename Problem::NlVec& th = starts[j];
    th.resize(nl);
    const unsigned char chose = choice[minima[j]];
    if (!problem.damping_known()) th(1) = (chose & 1) ? Real(0) : zeta_fit;
    th(0) = w1[minima[j] / max_grid];
    th(problem.w2_index()) = w2[minima[j] % max_grid];
    if (free_decay) th(problem.w2_index() + 1) = Real(grid_free_zeta2[chose / 2]);
  }
  return found;
}

/// The two-mode fit (docs/identify.md, "A second mode") from the one-mode fit
/// `one` on the same window and kept samples: a grid of (ω1, ω2) about ω̂1 and
/// above 1.5 ω̂1 with ζ1 at the one-mode ζ̂ within [0, max_grid_zeta],
/// Levenberg–Marquardt on (ω1[, ζ1], ω2) from its two lowest local minima,
/// the lowest cost wins. With a free decay and `start` given, Levenberg–Marquardt
/// from it alone (no grid).
template <typename Scalar>
IdentifyResult<Scalar> fit(FitBuffers<Scalar>& b, const IdentifyOptions<Scalar>& options,
                           const IdentifyResult<Scalar>& one,
                           const TransientStart<IdentifyReal<Scalar>>* start = nullptr) noexcept {
  using Real = IdentifyReal<Scalar>;
  using Problem = TwoModeProblem<Scalar>;
  using NlVec = typename Problem::NlVec;
  using NlMat = typename Problem::NlMat;
  using std::isfinite;
  IdentifyResult<Scalar> two;
  std::size_t first = 0, last = b.n;
  b.window_range(options, first, last);
  const std::size_t m = last - first;
  if (m < 2) return two;
  const Real span = Real(b.t[last - 1]) - Real(b.t[first]);
  const Real mean_h = span / Real(m - 1);
  const Real w2_max = Real(0.5) * pi<Real> / mean_h;  // half the Nyquist rate
  Real fraction = Real(0.5);                          // the midpoint, or the one-mode fit's β̂
  if (options.damping_fit == DampingFit::declared)
    fraction = input_damping_fraction<Real>(options.damping);
  else if (one.input_damping_estimated && isfinite(one.input_damping_fraction))
    fraction = Real(one.input_damping_fraction);
  Problem problem(b.t.data() + first, b.y.data() + first, b.xi.data() + first, m, b.h.data(), b.velocity.data(),
                  b.keep.data(), b.modes.data(), options, fraction, w2_max);
  const int p = problem.parameters(), nl = problem.nonlinear();
  two.parameters = p;
  two.samples = one.samples;
  if (one.samples < static_cast<std::size_t>(p) + 3) {
    two.status = IdentifyStatus::too_short;
    return two;
  }
  std::array<NlVec, max_starts> starts;
  std::size_t found = 0;
  if (start && problem.free_decay()) {
    NlVec& th = starts[0];
    th.resize(nl);
    th(0) = start->w1;
    if (!problem.damping_known()) th(1) = start->zeta1;
    th(problem.w2_index()) = start->w2;
    th(problem.w2_index() + 1) = start->zeta2;
    found = problem.in_domain(th) ? 1 : 0;
  }
  if (found == 0) found = grid_starts(problem, b, one, span, w2_max, starts);
  const LevenbergMarquardtOptions<Real> settings = fit_settings<Real>(options.max_iterations);
  const auto evaluate = [&](const NlVec& th, NlMat& nm, NlVec& gr) { return problem.pass(th, nm, gr); };
  const auto in_domain = [&](const NlVec& th) { return problem.in_domain(th); };
  NlVec best_theta;
  typename Problem::LinVec best_c;
  Real best_cost = std::numeric_limits<Real>::infinity();
  int iterations = one.iterations;
  for (std::size_t j = 0; j < found; ++j) {
    NlVec th = starts[j];
    NlMat normal(nl, nl);
    NlVec gradient(nl);
    Real c = 0;
    // a later start is abandoned once it cannot catch the best at its pace: ten
    // times its last decrease per step, over the steps it has left, would not
    // close the gap (on single-pendulum logs a second start crawled along a flat
    // valley in ω2 for 100 steps, 0.3 % above the first one's cost: 9 ms)
    const auto catching_up = [&](int tried, Real now, Real drop) {
      return !(now - best_cost > Real(abandon_pace) * drop * Real(settings.max_iterations - tried));
    };
    iterations += levenberg_marquardt(th, normal, gradient, c, evaluate, in_domain, settings, catching_up).iterations;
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
  if (b.residual_test) {
    problem.residual_cost(best_theta, best_c, b.residual.data());
    fill_whiteness(two, b.residual.data(), b.keep.data(), m);
  }
  two.wn_input_damping_sensitivity = one.wn_input_damping_sensitivity;  // β at the midpoint: fit()
  two.zeta_input_damping_sensitivity = one.zeta_input_damping_sensitivity;
  two.outliers = one.outliers;
  two.iterations = iterations;
  if (!problem.damping_known() && two.ok() && two.zeta < Scalar(0)) clamp_negative_damping<Real>(two);
  return two;
}

}  // namespace two_mode
}  // namespace detail
}  // namespace swayless
