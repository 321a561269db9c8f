#pragma once
/// @file bench_data.hpp
/// Realistic input data shared by the benchmarks and the jitter harness, all
/// precomputed before any timing: the paper's simulated crane (section II-B:
/// ωn = 2π rad/s, ζ = 0.1, K = 0.25, v_max = 240 mm/s, x_f = 600 mm, window
/// [0.35, 0.45] s) sampled at 300 Hz (the RealSense rate of section III), with
/// 0.05 mm of seeded white measurement noise.

#include <cstddef>
#include <random>
#include <vector>

#include "swayless/shaper/real_time_shaper.hpp"
#include "swayless/sim/maneuver.hpp"
#include "swayless/sim/plant.hpp"

namespace swayless_bench {

constexpr double kPi = 3.14159265358979323846;
constexpr double kWn = 2 * kPi;  ///< rad/s
constexpr double kZeta = 0.1;
constexpr double kK = 0.25;
constexpr double kVmax = 240;                 ///< mm/s
constexpr double kDistance = 600;             ///< mm
constexpr double kRate = 300;                 ///< Hz
constexpr double kStepVelocity = kK * kVmax;  ///< V of the identification step, 60 mm/s
constexpr double kNoise = 0.05;               ///< mm, std of the measurement noise
/// Samples of one identification run: 0.6 s at 300 Hz (the estimator
/// benchmarks reset every kWindow samples; batch_recompute uses this window).
constexpr std::size_t kWindow = 180;

/// Samples of the velocity-step response (the identification experiment).
struct StepResponse {
  std::vector<double> t;        ///< s, t[0] = 0
  std::vector<double> x;        ///< measured absolute payload position, mm
  std::vector<double> trolley;  ///< trolley position x_i, mm (the ARX input)
};

/// The response to v = V from t = 0, sampled at `rate` for n samples.
inline StepResponse step_response(std::size_t n, double noise = kNoise, double rate = kRate, std::uint64_t seed = 42) {
  swayless::LinearModePlant<double> plant(kWn, kZeta);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  StepResponse r;
  r.t.resize(n);
  r.x.resize(n);
  r.trolley.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) / rate;
    if (k > 0) plant.advance(t - plant.time(), kStepVelocity);
    r.t[k] = t;
    r.x[k] = plant.payload_position() + (noise > 0 ? noise * gauss(rng) : 0.0);
    r.trolley[k] = plant.trolley_position();
  }
  return r;
}

inline swayless::ShaperConfig<double> paper_shaper_config() {
  swayless::ShaperConfig<double> c;
  c.K = kK;
  c.v_max = kVmax;
  c.distance = kDistance;
  c.window_start = 0.35;
  c.window_end = 0.45;
  return c;
}

/// One whole closed-loop 600 mm maneuver (identify, lock, staircase) as the
/// shaper saw it: the (t, measured x) it was fed, in order. Replaying it into a
/// fresh RealTimeShaper reproduces the same decisions, including the lock.
struct ManeuverSamples {
  std::vector<double> t, x;
  std::size_t lock_index = 0;  ///< index of the sample that triggers the lock
};

inline ManeuverSamples maneuver_samples(double noise = kNoise) {
  swayless::ManeuverOptions<double> o;
  o.sample_rate = kRate;
  o.noise = noise;
  o.seed = 7;
  o.record = true;
  const auto r = swayless::simulate_maneuver(swayless::LinearModePlant<double>(kWn, kZeta), paper_shaper_config(), o);
  ManeuverSamples m;
  m.t = r.trace.t;
  m.x = r.trace.measured;
  for (std::size_t i = 0; i < m.t.size(); ++i)
    if (m.t[i] >= paper_shaper_config().window_end - 1e-12) {
      m.lock_index = i;
      break;
    }
  return m;
}

}  // namespace swayless_bench
