#pragma once
// Shared helpers for the swayless tests.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <random>
#include <vector>

namespace swayless_test {

inline double rel_err(double estimate, double truth) { return std::abs(estimate - truth) / std::abs(truth); }

// Number of random plants in property tests: SWAYLESS_TEST_PLANTS overrides the default.
inline int plant_count(int fallback) {
  if (const char* s = std::getenv("SWAYLESS_TEST_PLANTS")) {
    const int n = std::atoi(s);
    if (n > 0) return n;
  }
  return fallback;
}

// Sample times from 0 with step h, optionally jittered by ±jitter·h (uniform), up to t_end.
inline std::vector<double> sample_times(double h, double t_end, double jitter, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<double> t{0.0};
  while (t.back() < t_end) t.push_back(t.back() + h * (1.0 + jitter * u(rng)));
  return t;
}

// The swing relative to the trolley after a velocity step of v at `delay` from
// rest, damping on the swing (r'' + 2ζωn r' + ωn² r = −ẍ), analytic.
inline double delayed_step_response(double t, double wn, double zeta, double v, double delay) {
  const double s = t - delay;
  if (s <= 0) return 0;
  const double wd = wn * std::sqrt(1 - zeta * zeta);
  return -v / wd * std::exp(-zeta * wn * s) * std::sin(wd * s);
}

// Analytic response of eq. 15-16 to a velocity step V at t = 0 from rest
// (independent of the library's plant): with e = x − V t,
// e'' + 2ζω e' + ω² e = −2ζω V, e(0) = 0, e'(0) = −V.
inline double velocity_step_response(double t, double wn, double zeta, double V) {
  const double wd = wn * std::sqrt(1 - zeta * zeta), s = zeta * wn;
  const double ep = -2 * zeta * V / wn;
  const double z0 = -ep, dz0 = -V;
  const double z = std::exp(-s * t) * (z0 * std::cos(wd * t) + (dz0 + s * z0) / wd * std::sin(wd * t));
  return V * t + ep + z;
}

// Analytic response of eq. 9 to a position step K: x = K (1 − e^{−σt}(cos ωd t + σ/ωd sin ωd t)).
inline double position_step_response(double t, double wn, double zeta, double K) {
  const double wd = wn * std::sqrt(1 - zeta * zeta), s = zeta * wn;
  return K * (1 - std::exp(-s * t) * (std::cos(wd * t) + s / wd * std::sin(wd * t)));
}

}  // namespace swayless_test
