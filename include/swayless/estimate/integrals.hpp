#pragma once
/// @file integrals.hpp
/// Iterated integrals of a sampled signal, updated in O(1) per sample.
///
/// The algebraic identification of the paper (eqs. 11-14 and 19-21) needs
///   I_1(t) = ∫_0^t x,  I_2(t) = ∫_0^t ∫_0^σ x,  I_3(t) = ∫_0^t ∫_0^σ ∫_0^λ x,
/// which by Cauchy's formula for repeated integration are
///   I_n(t) = ∫_0^t (t − τ)^{n−1} / (n−1)! · x(τ) dτ.
///
/// Method: the samples are joined by a piecewise-cubic interpolant and every
/// piece is integrated *exactly*. On the newest interval [a, b] = [t_{k−1}, t_k]
/// the cubic through the four newest samples t_{k−3} … t_k (any spacing) is
///   p(s) = c0 + c1 s + c2 s² + c3 s³,   s = τ − a ∈ [0, h],
/// and the Taylor shift of Cauchy's kernel gives the exact update
///   I_n(b) = Σ_{j=0}^{n−1} h^j/j! · I_{n−j}(a) + Σ_i c_i · i! · h^{n+i} / (n+i)!.
/// The error is O(h⁴) globally, against O(h²) for the trapezoid rule applied n
/// times in cascade (the paper's level; kept as TrapezoidCascade for comparison).
/// The first three samples use the linear and quadratic interpolants; when the
/// fourth arrives the whole start [t_0, t_3] is re-integrated with the cubic, so
/// no low-order error from the start-up survives.
///
/// Non-uniform (jittered) sample times are handled natively: nothing assumes a
/// constant step. All state is fixed-size; update() is noexcept and never allocates.

#include <array>
#include <cmath>
#include <cstddef>
#include <limits>

#include "swayless/common/enum_names.hpp"

namespace swayless {

/// Result of feeding one sample to an integrator.
enum class SampleStatus {
  ok,              ///< sample used
  rejected_time,   ///< t not finite, or not strictly after the previous sample
  rejected_value,  ///< x not finite
  accepted [[deprecated("use ok")]] = ok,
};

template <>
struct EnumNames<SampleStatus> {
  static constexpr EnumName<SampleStatus> names[] = {
      {SampleStatus::ok, "ok"},
      {SampleStatus::rejected_time, "rejected_time"},
      {SampleStatus::rejected_value, "rejected_value"},
      {SampleStatus::ok, "accepted"},  // deprecated spelling
  };
  static constexpr std::size_t canonical = 3;
};

/// Iterated integrals I_1 … I_N of x(t) from t = t_0 (the first sample).
/// @tparam Scalar  float or double
/// @tparam N       highest order kept (≥ 1); the estimators use N = 3
template <typename Scalar, int N = 3>
class IteratedIntegrals {
  static_assert(N >= 1, "IteratedIntegrals needs N >= 1");

 public:
  using Values = std::array<Scalar, N + 1>;  ///< [0] = x(t), [n] = I_n(t)

  IteratedIntegrals() noexcept { reset(); }

  /// Forget all samples.
  void reset() noexcept {
    count_ = 0;
    t0_ = Scalar(0);
    values_.fill(Scalar(0));
    start_.fill(Scalar(0));
    times_.fill(Scalar(0));
    xs_.fill(Scalar(0));
  }

  /// Add the sample (t, x). The first sample fixes the lower integration limit
  /// t_0 (the integrals are zero there). Later samples must be strictly later.
  /// A rejected sample leaves the state untouched.
  SampleStatus update(Scalar t, Scalar x) noexcept {
    using std::isfinite;
    if (!isfinite(t)) return SampleStatus::rejected_time;
    if (!isfinite(x)) return SampleStatus::rejected_value;
    if (count_ > 0 && !(t > times_[0])) return SampleStatus::rejected_time;
    // history: times_[0] newest
    for (int i = 3; i > 0; --i) {
      times_[i] = times_[i - 1];
      xs_[i] = xs_[i - 1];
    }
    times_[0] = t;
    xs_[0] = x;
    ++count_;
    if (count_ == 1) {
      values_.fill(Scalar(0));
      values_[0] = x;
      t0_ = t;
      return SampleStatus::ok;
    }
    if (count_ == 4) {
      // Re-integrate the start [t_0, t_3] with the cubic through all four.
      values_ = start_;
      advance(times_[3], times_[0]);
    } else if (count_ > 4) {
      advance_cubic();
    } else {
      advance(times_[1], times_[0]);
    }
    values_[0] = x;
    return SampleStatus::ok;
  }

  /// x at the newest sample.
  Scalar x() const noexcept { return values_[0]; }
  /// I_n at the newest sample (n = 1 … N); n = 0 gives x.
  /// x (n = 0) or I_n; NaN for an n outside [0, N] (never an out-of-bounds read).
  Scalar integral(int n) const noexcept {
    return n >= 0 && n < static_cast<int>(values_.size()) ? values_[static_cast<std::size_t>(n)]
                                                          : std::numeric_limits<Scalar>::quiet_NaN();
  }
  const Values& values() const noexcept { return values_; }
  /// Time of the newest sample.
  Scalar time() const noexcept { return times_[0]; }
  /// Time of the first sample (the lower integration limit).
  Scalar start_time() const noexcept { return t0_; }
  /// Number of accepted samples.
  std::size_t count() const noexcept { return count_; }

 private:
  // Integrates the interpolant through the newest min(count_, 4) samples from
  // time a to time b (both sample times), starting from values_ at a.
  void advance(Scalar a, Scalar b) noexcept {
    if (count_ == 2) start_ = values_;  // values at t_0 (all zero but x)
    const Scalar h = b - a;
    // Newton divided differences on nodes expressed relative to a.
    const int m = count_ >= 4 ? 4 : static_cast<int>(count_);
    std::array<Scalar, 4> z{}, f{};
    for (int i = 0; i < m; ++i) {
      z[i] = times_[i] - a;
      f[i] = xs_[i];
    }
    for (int level = 1; level < m; ++level)
      for (int i = m - 1; i >= level; --i) f[i] = (f[i] - f[i - 1]) / (z[i] - z[i - level]);
    // Newton form p(s) = f0 + f1 (s − z0) + f2 (s − z0)(s − z1) + f3 (s − z0)(s − z1)(s − z2)
    // -> monomial coefficients in s.
    std::array<Scalar, 4> c{f[0], Scalar(0), Scalar(0), Scalar(0)};
    std::array<Scalar, 4> basis{Scalar(1), Scalar(0), Scalar(0), Scalar(0)};  // Π (s − z_j)
    for (int k = 1; k < m; ++k) {
      const Scalar zk = z[k - 1];
      for (int d = k; d > 0; --d) basis[d] = basis[d - 1] - zk * basis[d];
      basis[0] = -zk * basis[0];
      for (int d = 0; d <= k; ++d) c[d] += f[k] * basis[d];
    }
    // Powers h^p / p! for p = 0 … N + 3.
    std::array<Scalar, N + 4> hp{};
    hp[0] = Scalar(1);
    for (int p = 1; p < N + 4; ++p) hp[p] = hp[p - 1] * h / Scalar(p);
    // Descending n so that lower orders are still the values at a.
    for (int n = N; n >= 1; --n) {
      Scalar acc = Scalar(0);
      for (int j = 0; j < n; ++j) acc += hp[j] * values_[n - j];
      // ∫_0^h (h − s)^{n−1}/(n−1)! s^i ds = i! h^{n+i}/(n+i)!, and i!·h^{n+i}/(n+i)! = i!·hp[n+i]
      Scalar factorial_i = Scalar(1);
      for (int i = 0; i < 4; ++i) {
        if (i > 1) factorial_i *= Scalar(i);
        acc += c[i] * factorial_i * hp[n + i];
      }
      values_[n] = acc;
    }
  }

  // Steady state (count_ > 4, N = 3 used by the estimators): the same exact
  // integration of the cubic through the four newest samples over the newest
  // interval, unrolled in closed form: three independent divisions, the kernel
  // moments i!/(n+i)! as constants.
  void advance_cubic() noexcept {
    if constexpr (N != 3) {
      advance(times_[1], times_[0]);
    } else {
      const Scalar h0 = times_[0] - times_[1], h1 = times_[1] - times_[2], h2 = times_[2] - times_[3];
      const Scalar x0 = xs_[0], x1 = xs_[1], x2 = xs_[2], x3 = xs_[3];
      // Newton divided differences, nodes z = (h0, 0, −h1, −h1−h2) relative to a = t_{k−1}
      // f[t_{k-1}, t_{k-2}] and f[t_{k-1}, t_{k-2}, t_{k-3}] are the previous sample's
      // f01 and f012 (same operands, so bitwise the same values): carried.
      Scalar f12, f123;
      if (count_ > 5) {
        f12 = dd1_;
        f123 = dd2_;
      } else {
        const Scalar f23 = (x2 - x3) / h2;
        f12 = (x1 - x2) / h1;
        f123 = (f12 - f23) / (h1 + h2);
      }
      // three independent reciprocals (pipelined) instead of a chain of divisions
      const Scalar ra = Scalar(1) / h0, rb = Scalar(1) / (h0 + h1), rc = Scalar(1) / (h0 + h1 + h2);
      const Scalar f01 = (x0 - x1) * ra;
      const Scalar f012 = (f01 - f12) * rb;
      const Scalar f0123 = (f012 - f123) * rc;
      dd1_ = f01;
      dd2_ = f012;
      // p(s) = x1 + c1 s + c2 s² + c3 s³ on s ∈ [0, h0]
      const Scalar c0 = x1;
      const Scalar c1 = f01 - h0 * f012 - h0 * h1 * f0123;
      const Scalar c2 = f012 + (h1 - h0) * f0123;
      const Scalar c3 = f0123;
      const Scalar h = h0, hh = h * h, hhh = hh * h;
      const Scalar i1 = values_[1], i2 = values_[2], i3 = values_[3];
      values_[1] = i1 + h * (c0 + h * (c1 / Scalar(2) + h * (c2 * Scalar(1.0 / 3) + h * c3 / Scalar(4))));
      values_[2] =
          i2 + h * i1 +
          hh * (c0 / Scalar(2) + h * (c1 * Scalar(1.0 / 6) + h * (c2 * Scalar(1.0 / 12) + h * c3 * Scalar(1.0 / 20))));
      values_[3] = i3 + h * i2 + hh / Scalar(2) * i1 +
                   hhh * (c0 * Scalar(1.0 / 6) +
                          h * (c1 * Scalar(1.0 / 24) + h * (c2 * Scalar(1.0 / 60) + h * c3 * Scalar(1.0 / 120))));
    }
  }

  Scalar dd1_ = Scalar(0), dd2_ = Scalar(0);  // carried divided differences (advance_cubic)
  Values values_{};
  Values start_{};
  std::array<Scalar, 4> times_{};  // newest first
  std::array<Scalar, 4> xs_{};
  Scalar t0_ = Scalar(0);
  std::size_t count_ = 0;
};

/// The baseline: the trapezoid rule applied N times in cascade (each integral
/// is the trapezoid integral of the one below). O(h²) — this is the accuracy
/// level of the paper's results; kept for comparisons and benchmarks.
template <typename Scalar, int N = 3>
class TrapezoidCascade {
  static_assert(N >= 1, "TrapezoidCascade needs N >= 1");

 public:
  using Values = std::array<Scalar, N + 1>;
  TrapezoidCascade() noexcept { reset(); }
  void reset() noexcept {
    values_.fill(Scalar(0));
    t_ = Scalar(0);
    count_ = 0;
  }
  SampleStatus update(Scalar t, Scalar x) noexcept {
    using std::isfinite;
    if (!isfinite(t)) return SampleStatus::rejected_time;
    if (!isfinite(x)) return SampleStatus::rejected_value;
    if (count_ > 0 && !(t > t_)) return SampleStatus::rejected_time;
    if (count_ > 0) {
      const Scalar h = t - t_;
      Values next = values_;
      next[0] = x;
      for (int n = 1; n <= N; ++n) next[n] = values_[n] + Scalar(0.5) * h * (values_[n - 1] + next[n - 1]);
      values_ = next;
    } else {
      values_.fill(Scalar(0));
      values_[0] = x;
    }
    t_ = t;
    ++count_;
    return SampleStatus::ok;
  }
  Scalar x() const noexcept { return values_[0]; }
  /// x (n = 0) or I_n; NaN for an n outside [0, N] (never an out-of-bounds read).
  Scalar integral(int n) const noexcept {
    return n >= 0 && n < static_cast<int>(values_.size()) ? values_[static_cast<std::size_t>(n)]
                                                          : std::numeric_limits<Scalar>::quiet_NaN();
  }
  const Values& values() const noexcept { return values_; }
  Scalar time() const noexcept { return t_; }
  std::size_t count() const noexcept { return count_; }

 private:
  Values values_{};
  Scalar t_ = Scalar(0);
  std::size_t count_ = 0;
};

}  // namespace swayless
