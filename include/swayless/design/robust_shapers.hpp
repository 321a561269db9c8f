#pragma once
/// @file robust_shapers.hpp
/// A family of input shapers beside the paper's time-delay filter (eqs. 2, 6, 8),
/// each with its residual-vibration (sensitivity) curve, and their form in the
/// real-time frame of the paper's algorithm, where the first impulse is the
/// identification step K and cannot change.
///
/// An impulse shaper G(s) = Σ A_i e^{−s t_i} (A_i ≥ 0, Σ A_i = 1, t_0 = 0) leaves in a
/// mode (ω, ζ) the residual vibration (relative to the unshaped step)
///
///   V(ω, ζ) = e^{−ζω t_N} √(C² + S²),  C = Σ A_i e^{ζω t_i} cos(ω_d t_i),  S = Σ A_i e^{ζω t_i} sin(ω_d t_i).
///
/// Designs (T = π/ω_d, half the damped period; K_d = e^{−ζπ/√(1−ζ²)}; V_tol the
/// vibration tolerance of the EI family):
///  - ZV   [1, K_d] / (1 + K_d) at 0, T (exact for any ζ);
///  - ZVD  [1, 2K_d, K_d²] / (1 + K_d)² at 0, T, 2T (exact);
///  - ZVDD [1, 3K_d, 3K_d², K_d³] / (1 + K_d)³ at 0 … 3T (exact);
///  - EI   [(1+V)/4, (1−V)/2, (1+V)/4] at 0, T, 2T (ζ = 0: V(ω̂) = V_tol, V'(ω̂) = 0,
///    zeros either side);
///  - two-hump EI, X = (V²(√(1−V²) + 1))^{1/3}: A1 = A4 = (3X² + 2X + 3V²)/(16X),
///    A2 = A3 = 1/2 − A1 at 0 … 3T (ζ = 0: two humps of V_tol, V(ω̂) = 0);
///  - three-hump EI: A1 = A5 = (1 + 3V + 2√(2V(V+1)))/16, A2 = A4 = (1−V)/4,
///    A3 = (1+V)/2 − 2A1 at 0 … 4T (ζ = 0: three humps of V_tol);
///  - the K-family, the paper's filter (design_tdf(ωn, ζ, K)).
/// For ζ > 0 the EI family takes the form in circulation in motion-control
/// firmware: the ζ = 0 amplitudes weighted by K_d^i at impulse i and normalised.
/// It does not hold the humps at V_tol exactly (tests/test_robust_shapers.cpp
/// measures them: docs/robust_shapers.md).
///
/// The real-time frame: the first step K·v_max is commanded before ωn is known, so
/// a design must start with the impulse K. For a design S whose first impulse a0 ≥ K,
///
///   G = S ⊗ Z,   Z = K/a0 + (1 − K/a0) e^{−sT}
///
/// starts with K, keeps every amplitude ≥ 0 and Σ = 1, and leaves at every (ω, ζ)
/// V_G = V_S · V_Z ≤ V_S (|V_Z| ≤ 1 for a non-negative Z): S's insensitivity holds,
/// for T more of move time (none when K = a0, where G = S). A design whose a0 < K
/// (two- and three-hump EI at the default K = 1/4) cannot start with K: it is refused
/// (ShaperDesignStatus::first_step_too_large, with the largest K it takes).
///
/// try_* functions are noexcept and allocation-free; design_* throw
/// std::invalid_argument naming the value.

#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

#include "swayless/common/constants.hpp"
#include "swayless/common/enum_names.hpp"
#include "swayless/common/validate.hpp"
#include "swayless/design/tdf.hpp"

namespace swayless {

/// The most impulses an ImpulseShaper holds (a three-hump EI in the real-time frame: 6).
inline constexpr int max_shaper_impulses = 8;

/// The designs of the family (file comment).
enum class ShaperKind { k_family, zv, zvd, zvdd, ei, two_hump_ei, three_hump_ei };

template <>
struct EnumNames<ShaperKind> {
  static constexpr EnumName<ShaperKind> names[] = {
      {ShaperKind::k_family, "k_family"},
      {ShaperKind::zv, "zv"},
      {ShaperKind::zvd, "zvd"},
      {ShaperKind::zvdd, "zvdd"},
      {ShaperKind::ei, "ei"},
      {ShaperKind::two_hump_ei, "two_hump_ei"},
      {ShaperKind::three_hump_ei, "three_hump_ei"},
  };
  static constexpr std::size_t canonical = 7;
};

/// Why a design was refused.
enum class ShaperDesignStatus {
  ok,
  natural_frequency_not_positive,  ///< ωn ≤ 0 or not finite
  damping_out_of_range,            ///< ζ ∉ [0, 1)
  tolerance_out_of_range,          ///< V_tol ∉ (0, 0.5) (the EI family)
  gain_out_of_range,               ///< K ∉ (0, 1]
  first_step_too_large,            ///< K above the design's first impulse a0 (real-time frame)
  kind_unknown,                    ///< not a ShaperKind
  not_representable,               ///< T overflows the Scalar type, or a non-finite amplitude
};

template <>
struct EnumNames<ShaperDesignStatus> {
  static constexpr EnumName<ShaperDesignStatus> names[] = {
      {ShaperDesignStatus::ok, "ok"},
      {ShaperDesignStatus::natural_frequency_not_positive, "natural_frequency_not_positive"},
      {ShaperDesignStatus::damping_out_of_range, "damping_out_of_range"},
      {ShaperDesignStatus::tolerance_out_of_range, "tolerance_out_of_range"},
      {ShaperDesignStatus::gain_out_of_range, "gain_out_of_range"},
      {ShaperDesignStatus::first_step_too_large, "first_step_too_large"},
      {ShaperDesignStatus::kind_unknown, "kind_unknown"},
      {ShaperDesignStatus::not_representable, "not_representable"},
  };
  static constexpr std::size_t canonical = 8;
};

/// G(s) = Σ A_i e^{−s t_i}: `count` impulses, times increasing from 0.
template <typename Scalar>
struct ImpulseShaper {
  ShaperKind kind = ShaperKind::zv;
  int count = 0;
  std::array<Scalar, max_shaper_impulses> amplitudes{};
  std::array<Scalar, max_shaper_impulses> times{};
  Scalar wn = 0, zeta = 0;       ///< the mode it was designed for
  Scalar v_tol = 0;              ///< the EI family's tolerance (0 for the others)
  bool real_time_frame = false;  ///< built by try_real_time_shaper(): the first impulse is K

  /// The impulses in use: count, within [0, max_shaper_impulses].
  std::size_t size() const noexcept {
    return count < 0 ? 0 : static_cast<std::size_t>(count < max_shaper_impulses ? count : max_shaper_impulses);
  }
  /// The time the shaper adds to a move: its last impulse's delay.
  Scalar duration() const noexcept { return size() > 0 ? times[size() - 1] : Scalar(0); }
  Scalar first_impulse() const noexcept { return size() > 0 ? amplitudes[0] : Scalar(0); }

  /// V(ω, ζ) of the file comment (folded e^{−ζω t_N}: no overflow for long shapers).
  Scalar residual_vibration(Scalar w, Scalar zeta_mode) const noexcept {
    return detail::impulse_residual_vibration(amplitudes.data(), times.data(), size(), w, zeta_mode);
  }

  /// The largest V over ω ∈ [w_lo, w_hi] (`points` ≥ 2 evenly spaced, both ends
  /// included) at each of ζ_lo and ζ_hi: the worst case over an estimate's interval.
  Scalar worst_residual(Scalar w_lo, Scalar w_hi, Scalar zeta_lo, Scalar zeta_hi, int points = 129) const noexcept {
    Scalar worst = 0;
    if (points < 2) points = 2;
    for (int k = 0; k < points; ++k) {
      const Scalar w = w_lo + (w_hi - w_lo) * Scalar(k) / Scalar(points - 1);
      for (const Scalar z : {zeta_lo, zeta_hi}) {
        const Scalar v = residual_vibration(w, z);
        if (std::isnan(v)) return v;  // a NaN bound or mode: no worst case
        if (v > worst) worst = v;
      }
    }
    return worst;
  }
};

template <typename Scalar>
struct ShaperDesign {
  ShaperDesignStatus status = ShaperDesignStatus::ok;
  ImpulseShaper<Scalar> shaper;
  /// first_step_too_large: the largest K the design takes (its first impulse a0).
  Scalar max_first_step = 0;
  bool ok() const noexcept { return status == ShaperDesignStatus::ok; }
};

/// The default vibration tolerance of the EI family (5 %, the textbook value).
template <typename Scalar>
inline constexpr Scalar default_vibration_tolerance = Scalar(0.05);

namespace detail {

template <typename Scalar>
ShaperDesignStatus check_mode(Scalar wn, Scalar zeta) noexcept {
  using std::isfinite;
  if (!isfinite(wn) || !(wn > Scalar(0))) return ShaperDesignStatus::natural_frequency_not_positive;
  if (!isfinite(zeta) || zeta < Scalar(0) || zeta >= Scalar(1)) return ShaperDesignStatus::damping_out_of_range;
  return ShaperDesignStatus::ok;
}

inline bool is_ei_family(ShaperKind kind) noexcept {
  return kind == ShaperKind::ei || kind == ShaperKind::two_hump_ei || kind == ShaperKind::three_hump_ei;
}

/// Impulses `amplitudes[i]` at i·T, weighted by K_d^i (1 at ζ = 0), normalised to Σ = 1.
template <typename Scalar>
void set_uniform(ImpulseShaper<Scalar>& s, const Scalar* amplitudes, int count, Scalar T, Scalar kd) noexcept {
  Scalar sum = 0, w = 1;
  for (int i = 0; i < count; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    s.amplitudes[k] = amplitudes[i] * w;
    s.times[k] = T * Scalar(i);
    sum += s.amplitudes[k];
    w *= kd;
  }
  for (int i = 0; i < count; ++i) s.amplitudes[static_cast<std::size_t>(i)] /= sum;
  s.count = count;
}

}  // namespace detail

/// The textbook design `kind` for the mode (wn, zeta) (file comment); `K` is used
/// by the K-family only, `v_tol` by the EI family. noexcept, allocation-free.
template <typename Scalar>
ShaperDesign<Scalar> try_design_shaper(ShaperKind kind, Scalar wn, Scalar zeta,
                                       Scalar v_tol = default_vibration_tolerance<Scalar>,
                                       Scalar K = Scalar(0.25)) noexcept {
  using std::cbrt;
  using std::exp;
  using std::isfinite;
  using std::sqrt;
  ShaperDesign<Scalar> d;
  if ((d.status = detail::check_mode(wn, zeta)) != ShaperDesignStatus::ok) return d;
  if (detail::is_ei_family(kind) && !(v_tol > Scalar(0) && v_tol < Scalar(0.5))) {
    d.status = ShaperDesignStatus::tolerance_out_of_range;
    return d;
  }
  ImpulseShaper<Scalar>& s = d.shaper;
  s.kind = kind;
  s.wn = wn;
  s.zeta = zeta;
  s.v_tol = detail::is_ei_family(kind) ? v_tol : Scalar(0);
  const Scalar root = sqrt(Scalar(1) - zeta * zeta);
  const Scalar T = pi<Scalar> / (wn * root);
  if (!isfinite(T) || !isfinite(Scalar(4) * T)) {
    d.status = ShaperDesignStatus::not_representable;
    return d;
  }
  const Scalar kd = exp(-zeta * pi<Scalar> / root);
  const Scalar V = v_tol;
  switch (kind) {
    case ShaperKind::k_family: {
      if (!(K > Scalar(0) && K <= Scalar(1))) {
        d.status = ShaperDesignStatus::gain_out_of_range;
        return d;
      }
      const TdfDesign<Scalar> t = try_design_tdf(wn, zeta, K);
      if (!t.ok()) {
        d.status = t.status == DesignStatus::negative_amplitude ? ShaperDesignStatus::gain_out_of_range
                                                                : ShaperDesignStatus::not_representable;
        return d;
      }
      const auto a = t.filter.amplitudes();
      const auto times = t.filter.delays();
      s.count = 0;
      for (std::size_t i = 0; i < 3; ++i) {
        if (a[i] == Scalar(0) && i > 0) continue;  // K = K_max: A2 = 0 (ZV)
        s.amplitudes[static_cast<std::size_t>(s.count)] = a[i];
        s.times[static_cast<std::size_t>(s.count)] = times[i];
        ++s.count;
      }
      break;
    }
    case ShaperKind::zv: {
      const Scalar a[2] = {1, 1};
      detail::set_uniform(s, a, 2, T, kd);
      break;
    }
    case ShaperKind::zvd: {
      const Scalar a[3] = {1, 2, 1};
      detail::set_uniform(s, a, 3, T, kd);
      break;
    }
    case ShaperKind::zvdd: {
      const Scalar a[4] = {1, 3, 3, 1};
      detail::set_uniform(s, a, 4, T, kd);
      break;
    }
    case ShaperKind::ei: {
      const Scalar a[3] = {(Scalar(1) + V) / Scalar(4), (Scalar(1) - V) / Scalar(2), (Scalar(1) + V) / Scalar(4)};
      detail::set_uniform(s, a, 3, T, kd);
      break;
    }
    case ShaperKind::two_hump_ei: {
      const Scalar V2 = V * V;
      const Scalar X = cbrt(V2 * (sqrt(Scalar(1) - V2) + Scalar(1)));
      const Scalar a1 = (Scalar(3) * X * X + Scalar(2) * X + Scalar(3) * V2) / (Scalar(16) * X);
      const Scalar a[4] = {a1, Scalar(0.5) - a1, Scalar(0.5) - a1, a1};
      detail::set_uniform(s, a, 4, T, kd);
      break;
    }
    case ShaperKind::three_hump_ei: {
      const Scalar a1 = (Scalar(1) + Scalar(3) * V + Scalar(2) * sqrt(Scalar(2) * V * (V + Scalar(1)))) / Scalar(16);
      const Scalar a2 = (Scalar(1) - V) / Scalar(4);
      const Scalar a[5] = {a1, a2, (Scalar(1) + V) / Scalar(2) - Scalar(2) * a1, a2, a1};
      detail::set_uniform(s, a, 5, T, kd);
      break;
    }
    default: d.status = ShaperDesignStatus::kind_unknown; return d;
  }
  for (int i = 0; i < s.count; ++i)
    if (!isfinite(s.amplitudes[static_cast<std::size_t>(i)]) || s.amplitudes[static_cast<std::size_t>(i)] < Scalar(0))
      d.status = ShaperDesignStatus::not_representable;
  return d;
}

/// The design `kind` in the real-time frame (file comment): first impulse K, the
/// rest S ⊗ (K/a0 + (1 − K/a0) e^{−sT}), T the design's impulse spacing. The K-family is itself in that frame
/// (design_tdf at K). noexcept, allocation-free.
template <typename Scalar>
ShaperDesign<Scalar> try_real_time_shaper(ShaperKind kind, Scalar wn, Scalar zeta, Scalar K,
                                          Scalar v_tol = default_vibration_tolerance<Scalar>) noexcept {
  using std::isfinite;
  using std::sqrt;
  ShaperDesign<Scalar> d;
  if (!isfinite(K) || !(K > Scalar(0) && K <= Scalar(1))) {
    if ((d.status = detail::check_mode(wn, zeta)) == ShaperDesignStatus::ok)
      d.status = ShaperDesignStatus::gain_out_of_range;
    return d;
  }
  d = try_design_shaper(kind, wn, zeta, v_tol, K);
  if (!d.ok()) return d;
  d.shaper.real_time_frame = true;
  if (kind == ShaperKind::k_family) return d;
  const Scalar a0 = d.shaper.first_impulse();
  // K = a0 up to rounding of the closed form: the design itself
  const Scalar slack = Scalar(64) * std::numeric_limits<Scalar>::epsilon();
  if (K > a0 * (Scalar(1) + slack)) {
    d.status = ShaperDesignStatus::first_step_too_large;
    d.max_first_step = a0;
    return d;
  }
  if (K >= a0 * (Scalar(1) - slack)) {
    d.shaper.amplitudes[0] = K;  // exactly K (the first step the shaper commands)
    Scalar rest = 0;
    for (std::size_t i = 1; i < d.shaper.size(); ++i) rest += d.shaper.amplitudes[i];
    for (std::size_t i = 1; i < d.shaper.size(); ++i) d.shaper.amplitudes[i] *= (Scalar(1) - K) / rest;
    return d;
  }
  // Every design here has its N impulses at i·T (set_uniform), so S ⊗ (r + (1 − r) e^{−sT})
  // is N + 1 impulses at i·T: g_i = r a_i + (1 − r) a_{i−1}, with g_0 = r a0 = K exactly.
  ImpulseShaper<Scalar>& s = d.shaper;
  const std::size_t n = s.size();
  if (n + 1 > static_cast<std::size_t>(max_shaper_impulses)) {
    d.status = ShaperDesignStatus::not_representable;
    return d;
  }
  const Scalar r = K / a0, T = s.times[1];
  for (std::size_t i = n; i > 0; --i)
    s.amplitudes[i] = r * (i < n ? s.amplitudes[i] : Scalar(0)) + (Scalar(1) - r) * s.amplitudes[i - 1];
  s.amplitudes[0] = K;
  s.times[n] = T * Scalar(n);
  s.count = static_cast<int>(n + 1);
  return d;
}

/// One row of recommend_shaper(): a design of the family in the real-time frame and
/// its worst residual vibration over the estimate's interval.
template <typename Scalar>
struct ShaperChoice {
  ShaperKind kind = ShaperKind::k_family;
  ShaperDesignStatus status = ShaperDesignStatus::ok;                ///< not ok: the design cannot start with K
  ImpulseShaper<Scalar> shaper;                                      ///< its duration() the time it adds to the move
  Scalar worst_residual = std::numeric_limits<Scalar>::quiet_NaN();  ///< max V over the interval
  bool meets = false;                                                ///< worst_residual ≤ v_tol
};

/// The whole family for one estimate: every design's row, and the one chosen.
template <typename Scalar>
struct ShaperRecommendation {
  static constexpr int kinds = static_cast<int>(EnumNames<ShaperKind>::canonical);
  std::array<ShaperChoice<Scalar>, kinds> table{};  ///< in ShaperKind order
  /// The shortest design that meets v_tol over the interval; if none does, the
  /// feasible design with the smallest worst residual (`meets` false: say so). −1:
  /// the estimate itself is invalid.
  int recommended = -1;
  Scalar w_lo = 0, w_hi = 0, zeta_lo = 0, zeta_hi = 0;  ///< the interval judged
  const ShaperChoice<Scalar>* choice() const noexcept {
    return recommended >= 0 ? &table[static_cast<std::size_t>(recommended)] : nullptr;
  }
};

/// The residual a recommended design must hold over the estimate's interval by
/// default: 0.5 % of the unshaped swing (a 99.5 % reduction, the robust-shaping
/// target at the 5th percentile). The EI family is designed at the same tolerance.
template <typename Scalar>
inline constexpr Scalar default_recommend_tolerance = Scalar(0.005);

/// Scores every design of the family, in the real-time frame with first step K, at
/// the estimate (ω̂n, ζ̂) against the interval ω ∈ ω̂n ± k·σ̂ω (the low end at least
/// ω̂n/1000), ζ ∈ [ζ̂ − k·σ̂ζ, ζ̂ + k·σ̂ζ] ∩ [0, 0.99] (worst_residual(): 129 frequencies
/// at both ζ ends), the EI family designed with humps at v_tol, and picks one
/// (ShaperRecommendation::recommended). k = 1.96: the 95 % interval of a calibrated
/// σ̂. noexcept, allocation-free.
template <typename Scalar>
ShaperRecommendation<Scalar> recommend_shaper(Scalar wn, Scalar wn_std, Scalar zeta, Scalar zeta_std, Scalar K,
                                              Scalar v_tol = default_recommend_tolerance<Scalar>,
                                              Scalar k = Scalar(1.96)) noexcept {
  using std::isfinite;
  ShaperRecommendation<Scalar> r;
  if (detail::check_mode(wn, zeta) != ShaperDesignStatus::ok || !isfinite(wn_std) || wn_std < Scalar(0) ||
      !isfinite(zeta_std) || zeta_std < Scalar(0) || !isfinite(k) || k < Scalar(0) || !(v_tol > Scalar(0)) ||
      !(v_tol < Scalar(0.5)))
    return r;
  r.w_lo = wn - k * wn_std > wn / Scalar(1000) ? wn - k * wn_std : wn / Scalar(1000);
  r.w_hi = wn + k * wn_std;
  r.zeta_lo = zeta - k * zeta_std > Scalar(0) ? zeta - k * zeta_std : Scalar(0);
  r.zeta_hi = zeta + k * zeta_std < Scalar(0.99) ? zeta + k * zeta_std : Scalar(0.99);
  Scalar best_short = std::numeric_limits<Scalar>::infinity(), best_robust = best_short;
  int shortest = -1, most_robust = -1;
  for (int i = 0; i < ShaperRecommendation<Scalar>::kinds; ++i) {
    ShaperChoice<Scalar>& c = r.table[static_cast<std::size_t>(i)];
    c.kind = static_cast<ShaperKind>(i);
    const ShaperDesign<Scalar> d = try_real_time_shaper(c.kind, wn, zeta, K, v_tol);
    c.status = d.status;
    if (!d.ok()) continue;
    c.shaper = d.shaper;
    c.worst_residual = d.shaper.worst_residual(r.w_lo, r.w_hi, r.zeta_lo, r.zeta_hi);
    c.meets = c.worst_residual <= v_tol;
    if (c.meets && c.shaper.duration() < best_short) {
      best_short = c.shaper.duration();
      shortest = i;
    }
    if (c.worst_residual < best_robust) {
      best_robust = c.worst_residual;
      most_robust = i;
    }
  }
  r.recommended = shortest >= 0 ? shortest : most_robust;
  return r;
}

namespace detail {

template <typename Scalar>
[[noreturn]] void throw_shaper_design(const char* who, const ShaperDesign<Scalar>& d, ShaperKind kind, Scalar wn,
                                      Scalar zeta, Scalar v_tol, Scalar K) {
  std::ostringstream msg;
  msg.precision(10);
  msg << who << ": ";
  switch (d.status) {
    case ShaperDesignStatus::natural_frequency_not_positive:
      msg << "natural frequency wn must be positive and finite, got " << wn;
      break;
    case ShaperDesignStatus::damping_out_of_range: msg << "damping ratio zeta must be in [0, 1), got " << zeta; break;
    case ShaperDesignStatus::tolerance_out_of_range:
      msg << "vibration tolerance v_tol must be in (0, 0.5), got " << v_tol;
      break;
    case ShaperDesignStatus::gain_out_of_range:
      msg << "first-step gain K must be in (0, 1]" << (kind == ShaperKind::k_family ? " and at most M/(1+M)" : "")
          << ", got " << K;
      break;
    case ShaperDesignStatus::first_step_too_large:
      msg << "the " << to_string(kind) << " design cannot start with the first step K = " << K
          << ": its first impulse is " << d.max_first_step << " (lower K to at most that, or choose a design whose "
          << "first impulse is at least K)";
      break;
    case ShaperDesignStatus::kind_unknown: msg << "unknown shaper kind " << static_cast<int>(kind); break;
    default: msg << "the design is not representable for wn = " << wn << ", zeta = " << zeta; break;
  }
  SWAYLESS_THROW(std::invalid_argument, msg.str());
}

}  // namespace detail

/// try_design_shaper() that throws std::invalid_argument naming the value.
template <typename Scalar>
ImpulseShaper<Scalar> design_shaper(ShaperKind kind, Scalar wn, Scalar zeta,
                                    Scalar v_tol = default_vibration_tolerance<Scalar>, Scalar K = Scalar(0.25)) {
  const ShaperDesign<Scalar> d = try_design_shaper(kind, wn, zeta, v_tol, K);
  if (!d.ok()) detail::throw_shaper_design("design_shaper", d, kind, wn, zeta, v_tol, K);
  return d.shaper;
}

/// try_real_time_shaper() that throws std::invalid_argument naming the value.
template <typename Scalar>
ImpulseShaper<Scalar> real_time_shaper(ShaperKind kind, Scalar wn, Scalar zeta, Scalar K,
                                       Scalar v_tol = default_vibration_tolerance<Scalar>) {
  const ShaperDesign<Scalar> d = try_real_time_shaper(kind, wn, zeta, K, v_tol);
  if (!d.ok()) detail::throw_shaper_design("real_time_shaper", d, kind, wn, zeta, v_tol, K);
  return d.shaper;
}

}  // namespace swayless
