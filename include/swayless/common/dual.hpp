#pragma once
/// @file dual.hpp
/// Forward-mode dual numbers: a function's value and its partial derivatives in
/// one evaluation, exact to rounding (the fits' exact Jacobians:
/// model/driven_mode.hpp evaluated in Dual<Real, 2> gives ∂/∂ωn and ∂/∂ζ).

#include <array>
#include <cmath>
#include <cstddef>

namespace swayless {

/// A forward-mode dual number a + Σ d_i ε_i (ε_i ε_j = 0): the value of a
/// function and its P partial derivatives in one evaluation, exact to rounding.
template <typename Scalar, int P>
struct Dual {
  Scalar v = 0;
  std::array<Scalar, P> d{};

  Dual() = default;
  Dual(Scalar value) : v(value) { d.fill(Scalar(0)); }  // NOLINT: implicit from a constant
  /// The variable number `index` with value `value`.
  static Dual variable(Scalar value, int index) {
    Dual x(value);
    x.d[static_cast<std::size_t>(index)] = Scalar(1);
    return x;
  }
  friend Dual operator+(Dual a, const Dual& b) {
    a.v += b.v;
    for (int i = 0; i < P; ++i) a.d[i] += b.d[i];
    return a;
  }
  friend Dual operator-(Dual a, const Dual& b) {
    a.v -= b.v;
    for (int i = 0; i < P; ++i) a.d[i] -= b.d[i];
    return a;
  }
  friend Dual operator-(Dual a) {
    a.v = -a.v;
    for (int i = 0; i < P; ++i) a.d[i] = -a.d[i];
    return a;
  }
  friend Dual operator*(const Dual& a, const Dual& b) {
    Dual r(a.v * b.v);
    for (int i = 0; i < P; ++i) r.d[i] = a.d[i] * b.v + a.v * b.d[i];
    return r;
  }
  friend Dual operator/(const Dual& a, const Dual& b) {
    const Scalar inv = Scalar(1) / b.v;
    Dual r(a.v * inv);
    for (int i = 0; i < P; ++i) r.d[i] = (a.d[i] - r.v * b.d[i]) * inv;
    return r;
  }
  Dual& operator+=(const Dual& b) { return *this = *this + b; }
  Dual& operator-=(const Dual& b) { return *this = *this - b; }
  Dual& operator*=(const Dual& b) { return *this = *this * b; }
};

template <typename Scalar, int P>
Dual<Scalar, P> chain(const Dual<Scalar, P>& a, Scalar value, Scalar derivative) {
  Dual<Scalar, P> r(value);
  for (int i = 0; i < P; ++i) r.d[i] = derivative * a.d[i];
  return r;
}
template <typename Scalar, int P>
Dual<Scalar, P> sin(const Dual<Scalar, P>& a) {
  using std::cos;
  using std::sin;
  return chain(a, sin(a.v), cos(a.v));
}
template <typename Scalar, int P>
Dual<Scalar, P> cos(const Dual<Scalar, P>& a) {
  using std::cos;
  using std::sin;
  return chain(a, cos(a.v), -sin(a.v));
}
template <typename Scalar, int P>
Dual<Scalar, P> exp(const Dual<Scalar, P>& a) {
  using std::exp;
  const Scalar e = exp(a.v);
  return chain(a, e, e);
}
template <typename Scalar, int P>
Dual<Scalar, P> sqrt(const Dual<Scalar, P>& a) {
  using std::sqrt;
  const Scalar s = sqrt(a.v);
  return chain(a, s, Scalar(0.5) / s);
}

/// The value part of a number (itself for a plain Scalar).
template <typename Scalar>
Scalar value_of(Scalar x) noexcept {
  return x;
}
template <typename Scalar, int P>
Scalar value_of(const Dual<Scalar, P>& x) noexcept {
  return x.v;
}

}  // namespace swayless
