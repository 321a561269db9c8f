#pragma once
/// @file tdf.hpp
/// The closed-form time-delay filter (TDF) of the paper, eqs. 2, 6 and 8:
///
///   G(s) = K + A1 e^{−s T1} + A2 e^{−s T2},   A2 = 1 − K − A1             (eq. 2)
///   T  = π / (ωn √(1−ζ²))   (half the damped period)                        (eq. 6)
///   M  = exp(πζ / √(1−ζ²))  (= e^{ζωn T}, the decay over T)
///   A1 = (K + (1−K) M²) / (M + M²)                                          (eq. 8)
///
/// with T1 = T, T2 = 2T. The zeros of G cancel the poles −ζωn ± iωd of the mode.
///
/// Generalisation used by the real-time shaper when identification ends after T
/// (the paper's failure case): both delays may be postponed by m whole damped
/// periods, T1 = (1+2m)T, T2 = (2+2m)T. The phases are unchanged, and cancelling
/// the poles then needs (the same derivation as eq. 7-8 with M^{1+2m}, M^{2+2m})
///
///   A1 = (K + (1−K) M^{2+2m}) / (M^{1+2m} + M^{2+2m}).
///
/// m = 0 is exactly eq. 8. Longer delays cost move time and robustness, not
/// cancellation of the identified mode.
///
/// design_tdf() validates and throws std::invalid_argument with a message that
/// names the value; try_design_tdf() is its noexcept twin returning a status.

#include <array>
#include <cmath>
#include <complex>
#include <cstddef>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

#include "swayless/common/enum_names.hpp"
#include "swayless/common/validate.hpp"

namespace swayless {

namespace detail {

/// V(ω, ζ) of impulses a[i] at t[i] (i < n, t[n−1] the last), the residual
/// vibration measure below; e^{−ζω t_N} folded into each term (no overflow).
template <typename Scalar>
Scalar impulse_residual_vibration(const Scalar* a, const Scalar* t, std::size_t n, Scalar w,
                                  Scalar zeta_mode) noexcept {
  using std::cos;
  using std::exp;
  using std::sin;
  using std::sqrt;
  const Scalar wd = w * sqrt(Scalar(1) - zeta_mode * zeta_mode);
  const Scalar tn = n > 0 ? t[n - 1] : Scalar(0);
  Scalar c = 0, s = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Scalar e = exp(zeta_mode * w * (t[i] - tn));
    c += a[i] * e * cos(wd * t[i]);
    s += a[i] * e * sin(wd * t[i]);
  }
  return sqrt(c * c + s * s);
}

}  // namespace detail

/// A designed TDF: amplitudes {K, A1, A2} at delays {0, T1, T2}.
template <typename Scalar>
struct TimeDelayFilter {
  Scalar K = 0;           ///< first-step gain (amplitude at delay 0)
  Scalar A1 = 0;          ///< amplitude at delay T1, eq. 8
  Scalar A2 = 0;          ///< amplitude at delay T2, 1 − K − A1
  Scalar T = 0;           ///< half damped period, eq. 6
  int extra_periods = 0;  ///< m: delays postponed by m damped periods (0 = the paper's filter)
  Scalar wn = 0;          ///< the mode it was designed for
  Scalar zeta = 0;

  std::array<Scalar, 3> amplitudes() const noexcept { return {K, A1, A2}; }
  std::array<Scalar, 3> delays() const noexcept {
    const Scalar m = Scalar(extra_periods);  // in Scalar: 2 + 2m must not overflow an int
    return {Scalar(0), T * (Scalar(1) + Scalar(2) * m), T * (Scalar(2) + Scalar(2) * m)};
  }
  /// Delay of the last impulse (the filter's added move time), T2.
  Scalar duration() const noexcept { return delays()[2]; }

  /// G(jω), eq. 2 on the imaginary axis (paper Fig. 9 plots |G(jω)|).
  std::complex<Scalar> frequency_response(Scalar w) const noexcept {
    using std::cos;
    using std::sin;
    const auto a = amplitudes();
    const auto d = delays();
    std::complex<Scalar> g(0, 0);
    for (int i = 0; i < 3; ++i) g += a[i] * std::complex<Scalar>(cos(w * d[i]), -sin(w * d[i]));
    return g;
  }

  /// Residual vibration V(ω, ζ): the amplitude of vibration left in a mode (ω, ζ)
  /// by the filtered step, relative to the unfiltered step (the classical
  /// input-shaping sensitivity measure). V = 0 at the design point.
  ///   V = e^{−ζω t_N} √(C² + S²),  C = Σ A_i e^{ζω t_i} cos(ωd t_i),  S = Σ A_i e^{ζω t_i} sin(ωd t_i)
  Scalar residual_vibration(Scalar w, Scalar zeta_mode) const noexcept {
    const auto a = amplitudes();
    const auto d = delays();
    return detail::impulse_residual_vibration(a.data(), d.data(), 3, w, zeta_mode);
  }
};

/// Why a design was refused.
enum class DesignStatus {
  ok,
  natural_frequency_not_positive,  ///< ωn ≤ 0 or not finite
  damping_out_of_range,            ///< ζ ∉ [0, 1)
  gain_out_of_range,               ///< K ∉ [0, 1]
  negative_amplitude,              ///< A2 < 0: the staircase would exceed v_max (K > M/(1+M))
  extra_periods_out_of_range,      ///< m < 0 or m > max_extra_periods_limit
  not_representable,               ///< T or T2 overflows the Scalar type (ωn far too small)
};

/// Largest number of postponed periods a design accepts (beyond it the move is
/// absurdly long and the delays lose their resolution).
inline constexpr int max_extra_periods_limit = 1000;

template <>
struct EnumNames<DesignStatus> {
  static constexpr EnumName<DesignStatus> names[] = {
      {DesignStatus::ok, "ok"},
      {DesignStatus::natural_frequency_not_positive, "natural_frequency_not_positive"},
      {DesignStatus::damping_out_of_range, "damping_out_of_range"},
      {DesignStatus::gain_out_of_range, "gain_out_of_range"},
      {DesignStatus::negative_amplitude, "negative_amplitude"},
      {DesignStatus::extra_periods_out_of_range, "extra_periods_out_of_range"},
      {DesignStatus::not_representable, "not_representable"},
  };
  static constexpr std::size_t canonical = 7;
};

template <typename Scalar>
struct TdfDesign {
  DesignStatus status = DesignStatus::ok;
  TimeDelayFilter<Scalar> filter;
  bool ok() const noexcept { return status == DesignStatus::ok; }
};

/// Largest K for which all amplitudes are ≥ 0: A2 ≥ 0 ⇔ K ≤ M^{1+2m}/(1+M^{1+2m})
/// (½ at ζ = 0), evaluated as 1/(1 + M^{−(1+2m)}) so that it never overflows.
/// @throws std::invalid_argument if ζ ∉ [0, 1) or m ∉ [0, max_extra_periods_limit].
template <typename Scalar>
Scalar max_first_step_gain(Scalar zeta, int extra_periods = 0) {
  using std::exp;
  using std::sqrt;
  validate::damping_ratio("max_first_step_gain", "damping ratio zeta", zeta);
  validate::count_in_range("max_first_step_gain", "extra_periods", extra_periods, 0, max_extra_periods_limit);
  // M^{−(1+2m)} = exp(−(1+2m) πζ/√(1−ζ²)) underflows gracefully to 0
  const Scalar inv =
      exp(-(Scalar(1) + Scalar(2) * Scalar(extra_periods)) * pi<Scalar> * zeta / sqrt(Scalar(1) - zeta * zeta));
  return Scalar(1) / (Scalar(1) + inv);
}

/// Eqs. 6 and 8 without throwing. `extra_periods` = m (see file comment).
template <typename Scalar>
TdfDesign<Scalar> try_design_tdf(Scalar wn, Scalar zeta, Scalar K, int extra_periods = 0) noexcept {
  using std::exp;
  using std::isfinite;
  using std::sqrt;
  TdfDesign<Scalar> d;
  if (!isfinite(wn) || !(wn > Scalar(0)))
    d.status = DesignStatus::natural_frequency_not_positive;
  else if (!isfinite(zeta) || zeta < Scalar(0) || zeta >= Scalar(1))
    d.status = DesignStatus::damping_out_of_range;
  else if (!isfinite(K) || K < Scalar(0) || K > Scalar(1))
    d.status = DesignStatus::gain_out_of_range;
  else if (extra_periods < 0 || extra_periods > max_extra_periods_limit)
    d.status = DesignStatus::extra_periods_out_of_range;
  if (!d.ok()) return d;
  const Scalar root = sqrt(Scalar(1) - zeta * zeta);
  const Scalar m = Scalar(extra_periods);
  auto& f = d.filter;
  f.K = K;
  f.wn = wn;
  f.zeta = zeta;
  f.extra_periods = extra_periods;
  f.T = pi<Scalar> / (wn * root);  // eq. 6
  if (!isfinite(f.T) || !isfinite(f.duration())) {
    d.status = DesignStatus::not_representable;
    return d;
  }
  // Eq. 8 (m = 0) divided through by M^{2+2m}, so that nothing overflows when
  // M^{2+2m} does (ζ → 1, large m):
  //   A1 = (K M^{−(2+2m)} + 1 − K) / (M^{−1} + 1),  M^{−1} = e^{−πζ/√(1−ζ²)} ∈ (0, 1].
  const Scalar log_m = pi<Scalar> * zeta / root;  // ln M = ζ ωn T
  const Scalar inv_m = exp(-log_m);
  const Scalar inv_m2 = exp(-(Scalar(2) + Scalar(2) * m) * log_m);
  f.A1 = (K * inv_m2 + (Scalar(1) - K)) / (inv_m + Scalar(1));
  f.A2 = Scalar(1) - K - f.A1;
  // A1 > 0 always (K ≤ 1, M ≥ 1). A2 may be slightly negative by rounding at K = K_max.
  if (f.A2 < -Scalar(16) * std::numeric_limits<Scalar>::epsilon())
    d.status = DesignStatus::negative_amplitude;
  else if (f.A2 < Scalar(0))
    f.A2 = Scalar(0);
  if (d.ok() && !(isfinite(f.A1) && isfinite(f.A2))) d.status = DesignStatus::not_representable;
  return d;
}

/// Eqs. 6 and 8. @throws std::invalid_argument naming the offending value.
template <typename Scalar>
TimeDelayFilter<Scalar> design_tdf(Scalar wn, Scalar zeta, Scalar K, int extra_periods = 0) {
  const TdfDesign<Scalar> d = try_design_tdf(wn, zeta, K, extra_periods);
  if (d.ok()) return d.filter;
  std::ostringstream msg;
  msg.precision(10);
  msg << "design_tdf: ";
  switch (d.status) {
    case DesignStatus::natural_frequency_not_positive:
      msg << "natural frequency wn must be positive and finite, got " << wn;
      break;
    case DesignStatus::damping_out_of_range: msg << "damping ratio zeta must be in [0, 1), got " << zeta; break;
    case DesignStatus::gain_out_of_range: msg << "first-step gain K must be in [0, 1], got " << K; break;
    case DesignStatus::negative_amplitude:
      msg << "amplitude A2 = 1 - K - A1 = " << d.filter.A2 << " < 0 for K = " << K << " (zeta = " << zeta
          << "): the staircase would exceed v_max; K must be <= " << max_first_step_gain(zeta, extra_periods);
      break;
    case DesignStatus::extra_periods_out_of_range:
      msg << "extra_periods must be in [0, " << max_extra_periods_limit << "], got " << extra_periods;
      break;
    case DesignStatus::not_representable:
      msg << "the filter delays overflow for wn = " << wn << " (zeta = " << zeta
          << ", extra_periods = " << extra_periods << "): T = pi / (wn sqrt(1 - zeta^2)) is not a finite number";
      break;
    case DesignStatus::ok: break;
  }
  SWAYLESS_THROW(std::invalid_argument, msg.str());
}

}  // namespace swayless
