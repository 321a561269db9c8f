#pragma once
/// @file plant.hpp
/// Simulation models driven by a commanded trolley velocity v(t), for tests,
/// benchmarks and the example crane driver. Units are the caller's (the examples
/// use mm and s).
///
///  - LinearModePlant: the paper's model, eqs. 15-16,
///      x'' + 2ζωn x' + ωn² x = ωn² x_i,   x_i' = v,
///    integrated exactly for piecewise-constant v (closed-form solution of the
///    damped oscillator), so its only error is rounding.
///  - PendulumPlant: a nonlinear pendulum of length L = g/ωn² hanging from the
///    trolley, its bob damped by a viscous drag on its absolute velocity (air
///    drag, coefficient 2ζωn per unit mass):
///      θ'' = −(g/L) sin θ − (a/L) cos θ − 2ζωn (θ' + v cos θ / L),   x = x_i + L sin θ,
///    where a = x_i'' is the trolley acceleration. Its small-angle limit is
///    exactly eq. 15 (r = Lθ: r'' + 2ζωn (r' + v) + ωn² r = −a). A step of v is an impulse of a,
///    so θ' jumps by −Δv cos θ / L; between steps the ODE is integrated with the
///    classical 4th-order Runge-Kutta scheme on sub-steps of at most `max_step`.
///
/// Both expose the same interface: advance(duration, velocity) holds `velocity`
/// for `duration`, and the positions are read back. Construction validates and
/// throws; advance() is noexcept.

#include <cmath>
#include <stdexcept>
#include <string>

#include "swayless/common/validate.hpp"

namespace swayless {

namespace detail {
template <typename Scalar>
void require_mode(const char* who, Scalar wn, Scalar zeta) {
  validate::positive(who, "natural frequency wn", wn);
  validate::damping_ratio(who, "damping ratio zeta", zeta);
}
}  // namespace detail

/// Eq. 15-16, integrated exactly.
template <typename Scalar>
class LinearModePlant {
 public:
  /// @throws std::invalid_argument unless wn > 0 and 0 ≤ zeta < 1.
  LinearModePlant(Scalar wn, Scalar zeta) : wn_(wn), zeta_(zeta) {
    detail::require_mode("LinearModePlant", wn, zeta);
    using std::sqrt;
    wd_ = wn * sqrt(Scalar(1) - zeta * zeta);
  }

  /// Hold the trolley velocity v for dt ≥ 0 (dt ≤ 0 does nothing).
  void advance(Scalar dt, Scalar v) noexcept {
    using std::cos;
    using std::exp;
    using std::sin;
    if (!(dt > Scalar(0)) || !std::isfinite(dt)) return;  // a non-finite step would never end
    // e = x − x_i obeys e'' + 2ζωn e' + ωn² e = −2ζωn v (x_i'' = 0 on the interval);
    // z = e − e_p, e_p = −2ζ v / ωn, is a free damped oscillation.
    const Scalar sigma = zeta_ * wn_;
    const Scalar ep = -Scalar(2) * zeta_ * v / wn_;
    const Scalar z0 = (x_ - xi_) - ep;
    const Scalar dz0 = v_payload_ - v;
    const Scalar decay = exp(-sigma * dt), c = cos(wd_ * dt), s = sin(wd_ * dt);
    const Scalar z = decay * (z0 * c + (dz0 + sigma * z0) / wd_ * s);
    const Scalar dz = decay * (dz0 * c - (wn_ * wn_ * z0 + sigma * dz0) / wd_ * s);
    xi_ += v * dt;
    x_ = xi_ + ep + z;
    v_payload_ = v + dz;
    t_ += dt;
  }

  Scalar time() const noexcept { return t_; }
  Scalar payload_position() const noexcept { return x_; }  ///< absolute x
  Scalar payload_velocity() const noexcept { return v_payload_; }
  Scalar trolley_position() const noexcept { return xi_; }  ///< x_i
  /// Payload relative to the trolley, x − x_i (what a trolley-mounted camera sees).
  Scalar relative_position() const noexcept { return x_ - xi_; }
  Scalar wn() const noexcept { return wn_; }
  Scalar zeta() const noexcept { return zeta_; }

 private:
  Scalar wn_, zeta_, wd_;
  Scalar t_ = 0, x_ = 0, v_payload_ = 0, xi_ = 0;
};

/// Nonlinear pendulum on a trolley (see file comment).
template <typename Scalar>
class PendulumPlant {
 public:
  /// @param wn       small-angle natural frequency √(g/L), rad/s
  /// @param zeta     damping ratio of the swing
  /// @param gravity  g in the caller's length unit per s² (default 9806.65 mm/s²)
  /// @param max_step longest Runge-Kutta sub-step, s
  /// @throws std::invalid_argument on wn ≤ 0, zeta ∉ [0, 1), gravity ≤ 0 or max_step ≤ 0
  PendulumPlant(Scalar wn, Scalar zeta, Scalar gravity = Scalar(9806.65), Scalar max_step = Scalar(1e-3))
      : wn_(wn), zeta_(zeta), g_(gravity), max_step_(max_step) {
    detail::require_mode("PendulumPlant", wn, zeta);
    validate::positive("PendulumPlant", "gravity", gravity);
    validate::positive("PendulumPlant", "max_step", max_step);
    length_ = g_ / (wn * wn);
  }

  void advance(Scalar dt, Scalar v) noexcept {
    using std::ceil;
    using std::cos;
    if (!(dt > Scalar(0)) || !std::isfinite(dt)) return;  // a non-finite step would never end
    if (v != v_) {                                        // velocity step = acceleration impulse
      omega_ -= (v - v_) * cos(theta_) / length_;
      v_ = v;
    }
    // sub-steps counted in Scalar first: a huge dt must not overflow the count (UB);
    // beyond max_substeps the sub-step grows instead (the run stays bounded)
    const Scalar wanted = ceil(dt / max_step_);
    const long n = wanted < Scalar(max_substeps) ? static_cast<long>(wanted) : max_substeps;
    const Scalar h = dt / Scalar(n);
    for (long i = 0; i < n; ++i) rk4(h);
    xi_ += v * dt;
    t_ += dt;
  }

  Scalar time() const noexcept { return t_; }
  Scalar payload_position() const noexcept {
    using std::sin;
    return xi_ + length_ * sin(theta_);
  }
  Scalar payload_velocity() const noexcept {
    using std::cos;
    return v_ + length_ * cos(theta_) * omega_;
  }
  Scalar trolley_position() const noexcept { return xi_; }
  Scalar relative_position() const noexcept {
    using std::sin;
    return length_ * sin(theta_);
  }
  Scalar angle() const noexcept { return theta_; }
  Scalar angular_velocity() const noexcept { return omega_; }
  Scalar length() const noexcept { return length_; }
  Scalar wn() const noexcept { return wn_; }
  Scalar zeta() const noexcept { return zeta_; }

 private:
  // θ'' = −ωn² sin θ − 2ζωn (θ' + v cos θ / L) (no acceleration between velocity steps)
  void rk4(Scalar h) noexcept {
    using std::cos;
    using std::sin;
    auto acc = [this](Scalar th, Scalar om) {
      return -wn_ * wn_ * sin(th) - Scalar(2) * zeta_ * wn_ * (om + v_ * cos(th) / length_);
    };
    const Scalar k1t = omega_, k1o = acc(theta_, omega_);
    const Scalar k2t = omega_ + Scalar(0.5) * h * k1o, k2o = acc(theta_ + Scalar(0.5) * h * k1t, k2t);
    const Scalar k3t = omega_ + Scalar(0.5) * h * k2o, k3o = acc(theta_ + Scalar(0.5) * h * k2t, k3t);
    const Scalar k4t = omega_ + h * k3o, k4o = acc(theta_ + h * k3t, k4t);
    theta_ += h / Scalar(6) * (k1t + Scalar(2) * k2t + Scalar(2) * k3t + k4t);
    omega_ += h / Scalar(6) * (k1o + Scalar(2) * k2o + Scalar(2) * k3o + k4o);
  }

  static constexpr long max_substeps = 100000000;  ///< per advance() call
  Scalar wn_, zeta_, g_, max_step_, length_;
  Scalar t_ = 0, theta_ = 0, omega_ = 0, xi_ = 0, v_ = 0;
};

/// Advance `plant` from its current time to t_end under a piecewise-constant
/// velocity command, splitting the interval exactly at the command's switches so
/// that a switch between two samples happens at its own time (as a drive with
/// its own timer would execute it).
/// @param switch_times ascending switch times (any container), e.g. Profile::switch_times()
/// @param velocity     callable t -> velocity held from t (left-continuous steps)
template <typename Plant, typename Scalar, typename Switches, typename Velocity>
void advance_along(Plant& plant, Scalar t_end, const Switches& switch_times, Velocity&& velocity) noexcept {
  Scalar t = plant.time();
  for (const auto sw : switch_times) {
    if (!(t < t_end)) return;
    if (sw > t && sw < t_end) {
      plant.advance(sw - t, velocity(t));
      t = sw;
    }
  }
  if (t < t_end) plant.advance(t_end - t, velocity(t));
}

}  // namespace swayless
