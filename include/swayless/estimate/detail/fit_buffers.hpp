#pragma once
/// @file fit_buffers.hpp
/// The samples a ModeIdentifier stores and the work space of its fits, all
/// allocated at construction for `capacity` samples (the fits then allocate
/// nothing): the times, the measured swing and the trolley's position, and per
/// sample the intervals, the trolley's velocity, the residuals, the kept-sample
/// marks, the one-mode sweep's interval exponentials and the two-mode fit's
/// stored first-mode sweep and grid rows.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

#include "swayless/estimate/detail/fit_common.hpp"
#include "swayless/estimate/identify_options.hpp"

namespace swayless {
namespace detail {

template <typename Scalar>
struct FitBuffers {
  using Real = IdentifyReal<Scalar>;

  explicit FitBuffers(std::size_t capacity_)
      : capacity(std::max<std::size_t>(capacity_, 8)),
        t(capacity),
        y(capacity),
        xi(capacity),
        delayed(capacity),
        held(capacity),
        h(capacity),
        velocity(capacity),
        residual(capacity),
        scratch(capacity),
        exp_re(capacity),
        exp_im(capacity),
        modes(9 * capacity),
        grid_rows(3 * max_grid_rows * capacity),
        keep(capacity) {}

  /// Stores one sample (ModeIdentifier::push()).
  bool push(Scalar time, Scalar relative, Scalar trolley) noexcept {
    using std::isfinite;
    if (n >= capacity || !isfinite(time) || !isfinite(trolley)) return false;
    if (!isfinite(relative)) relative = std::numeric_limits<Scalar>::quiet_NaN();
    if (n > 0 && !(time > t[n - 1])) return false;
    t[n] = time;
    y[n] = relative;
    xi[n] = trolley;
    ++n;
    return true;
  }

  /// Halves the measured samples (every other one dropped, the first and the
  /// newest kept) and keeps every input-only sample (they mark the trolley's
  /// breaks); returns how many were dropped.
  std::size_t thin() noexcept {
    using std::isfinite;
    std::size_t w = 0, measured = 0;
    for (std::size_t k = 0; k < n; ++k) {
      const bool input_only = !isfinite(y[k]);
      const bool keep = input_only || measured % 2 == 0 || k + 1 == n;
      if (!input_only) ++measured;
      if (!keep) continue;
      t[w] = t[k];
      y[w] = y[k];
      xi[w] = xi[k];
      ++w;
    }
    const std::size_t dropped = n - w;
    n = w;
    return dropped;
  }

  /// Drops the `count` oldest samples.
  void drop_oldest(std::size_t count) noexcept {
    if (count >= n) {
      n = 0;
      return;
    }
    std::copy(t.begin() + static_cast<std::ptrdiff_t>(count), t.begin() + static_cast<std::ptrdiff_t>(n), t.begin());
    std::copy(y.begin() + static_cast<std::ptrdiff_t>(count), y.begin() + static_cast<std::ptrdiff_t>(n), y.begin());
    std::copy(xi.begin() + static_cast<std::ptrdiff_t>(count), xi.begin() + static_cast<std::ptrdiff_t>(n), xi.begin());
    n -= count;
  }

  /// The input delayed by `latency` s (IdentifyOptions::latency): xi[k] becomes
  /// the stored trolley column linearly interpolated at t[k] − latency (before the
  /// first sample: at the trolley's velocity v0 then); restore_input() undoes
  /// it. Between the stored samples the delayed input is linear again (the
  /// model's input): a break of the trolley's motion is spread over one
  /// interval with its impulse and its centroid kept, an error of the order
  /// (ωn h)² of the response (docs/identify.md, "The drive's latency").
  void delay_input(Scalar latency, Scalar v0) noexcept {
    std::size_t j = 0;
    for (std::size_t k = 0; k < n; ++k) {
      const Scalar s = t[k] - latency;
      if (!(s > t[0])) {
        delayed[k] = xi[0] + v0 * (s - t[0]);
        continue;
      }
      while (j + 1 < n && t[j + 1] < s) ++j;  // t[j] < s <= t[j + 1]
      const Scalar f = (s - t[j]) / (t[j + 1] - t[j]);
      delayed[k] = xi[j] + f * (xi[j + 1] - xi[j]);
    }
    xi.swap(delayed);
  }
  void restore_input() noexcept { xi.swap(delayed); }

  /// The samples of the window [first, first + m) that the last fit's outlier
  /// rejection dropped (keep[k] == 0) made input-only for the fits that follow
  /// (their y held aside): fits on one set of samples, whatever each would
  /// reject (the latency's profile compares their costs). unmask_rejected() undoes it.
  void mask_rejected(std::size_t first, std::size_t m) noexcept {
    for (std::size_t k = 0; k < m; ++k) {
      held[k] = y[first + k];
      if (!keep[k]) y[first + k] = std::numeric_limits<Scalar>::quiet_NaN();
    }
  }
  void unmask_rejected(std::size_t first, std::size_t m) noexcept {
    for (std::size_t k = 0; k < m; ++k) y[first + k] = held[k];
  }

  /// The window's range [first, last) of the stored samples.
  void window_range(const IdentifyOptions<Scalar>& options, std::size_t& first, std::size_t& last) const noexcept {
    first = 0;
    last = n;
    if (options.window) {
      while (first < n && !(t[first] >= options.window->first)) ++first;
      last = first;
      while (last < n && t[last] <= options.window->second) ++last;
    }
  }

  std::size_t capacity = 0, n = 0;
  /// The fits run the residual's whiteness test (off for the points of a latency
  /// profile, whose results only give their costs: ModeIdentifier::profile_latency()).
  bool residual_test = true;
  std::vector<Scalar> t, y, xi;
  std::vector<Scalar> delayed;  ///< delay_input()'s other buffer (the stored column while delayed)
  std::vector<Scalar> held;     ///< mask_rejected()'s copy of the window's y
  std::vector<Real> h, velocity, residual, scratch, exp_re, exp_im;
  std::vector<Real> modes;      ///< the two-mode fit's first-mode sweep, 9 per sample
  std::vector<Real> grid_rows;  ///< the two-mode grid's first-mode values, 3 per sample and ω1
  std::vector<unsigned char> keep;
};

}  // namespace detail
}  // namespace swayless
