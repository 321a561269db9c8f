#pragma once
/// @file whiteness.hpp
/// Does the model explain the log? The Ljung–Box portmanteau test of a fit's
/// residuals (docs/identify.md, "Does the model explain the log?"): a fit whose
/// residual is white has left only noise; a correlated residual is structure the
/// model leaves out (a transient, the drive's lag, a second mode) or noise that
/// is not white (a quantised or stale sensor), and either way the fit's standard
/// deviations, computed for white noise, are too small.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>

#include "swayless/common/statistics.hpp"

namespace swayless {

/// The test's lags: min(residual_whiteness_max_lags, n / residual_whiteness_samples_per_lag)
/// for n fitted samples (10 from 40 samples on; none below residual_whiteness_min_samples).
inline constexpr int residual_whiteness_max_lags = 10;
inline constexpr std::size_t residual_whiteness_samples_per_lag = 4;
inline constexpr std::size_t residual_whiteness_min_samples = 8;
/// A residual is called correlated (IdentifyResult::residual_white() false)
/// where the test's p-value is below this: 0.1 %, the fits' other tests' level.
inline constexpr double residual_whiteness_level = 1e-3;

/// The Ljung–Box test's outcome: Q = n (n + 2) Σ_{k=1..L} ρ̂_k² / (n − k), its
/// lags L and its p-value, the χ²_L tail (NaN / 0 / NaN: not computed).
template <typename Real>
struct Whiteness {
  Real statistic = std::numeric_limits<Real>::quiet_NaN();
  int lags = 0;
  Real p_value = std::numeric_limits<Real>::quiet_NaN();
};

/// The Ljung–Box test of the residuals r[0..m) in time order, over the samples
/// with keep[i] ≠ 0 (all if keep is null) taken as one sequence; ρ̂_k is the
/// lag-k autocorrelation of the kept residuals about their mean (by index: a
/// dropped frame shortens one lag). O(m L), noexcept, allocation-free.
template <typename Real>
Whiteness<Real> ljung_box(const Real* r, const unsigned char* keep, std::size_t m) noexcept {
  Whiteness<Real> w;
  std::size_t n = 0;
  Real mean = 0;
  for (std::size_t i = 0; i < m; ++i)
    if (!keep || keep[i]) mean += r[i], ++n;
  if (n < residual_whiteness_min_samples) return w;
  mean /= Real(n);
  const int lags = static_cast<int>(
      std::min<std::size_t>(std::size_t(residual_whiteness_max_lags), n / residual_whiteness_samples_per_lag));
  // the last `lags` kept deviations in a ring: each new one is multiplied with them
  Real ring[residual_whiteness_max_lags] = {};
  Real products[residual_whiteness_max_lags + 1] = {};  // Σ e_i e_{i−k}, k = 0..lags
  std::size_t seen = 0;
  for (std::size_t i = 0; i < m; ++i) {
    if (keep && !keep[i]) continue;
    const Real e = r[i] - mean;
    products[0] += e * e;
    for (int k = 1; k <= lags && std::size_t(k) <= seen; ++k)
      products[k] += e * ring[(seen - std::size_t(k)) % std::size_t(residual_whiteness_max_lags)];
    ring[seen % std::size_t(residual_whiteness_max_lags)] = e;
    ++seen;
  }
  using std::isfinite;
  if (!(products[0] > Real(0)) || !isfinite(products[0])) return w;
  Real q = 0;
  for (int k = 1; k <= lags; ++k) {
    const Real rho = products[k] / products[0];
    q += rho * rho / (Real(n) - Real(k));
  }
  w.statistic = Real(n) * (Real(n) + Real(2)) * q;
  w.lags = lags;
  w.p_value = chi_square_tail(w.statistic, lags);
  return w;
}

}  // namespace swayless
