#pragma once
/// @file maneuver.hpp
/// A whole rest-to-rest maneuver in closed loop on a simulated crane: a plant
/// (plant.hpp) sampled at a given rate with optional noise and timing jitter,
/// fed to the real-time shaper (shaper.hpp), whose commands drive the plant.
/// This is the simulated crane of the example driver, the tests and the bindings.
///
/// Timing model: samples arrive at t_k; the shaper's command for t_k is applied
/// from t_k on. After the lock the drive executes the scheduled switches at their
/// exact times (advance_along), as a stepper controller with its own timer does.
/// While identifying and after a fault the command is constant between samples.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "swayless/analysis.hpp"
#include "swayless/plant.hpp"
#include "swayless/profile.hpp"
#include "swayless/shaper.hpp"

namespace swayless {

template <typename Scalar>
struct ManeuverOptions {
  Scalar rate = Scalar(300);              ///< measurement rate, Hz
  Scalar noise = Scalar(0);               ///< std of white Gaussian measurement noise (length unit)
  Scalar jitter = Scalar(0);              ///< each sample interval is (1 + jitter·u)/rate, u ~ U[−1, 1]; in [0, 1)
  std::uint64_t seed = 1;                 ///< seeds noise and jitter
  Scalar offset = Scalar(0);              ///< constant added to every measurement (mounting offset)
  Scalar outlier_fraction = Scalar(0);    ///< fraction of samples hit by a glitch
  Scalar outlier_magnitude = Scalar(20);  ///< a glitch adds ±outlier_magnitude (random sign)
  bool record = false;                    ///< keep per-sample traces
  Scalar observe = Scalar(0);             ///< residual observation time after the move; ≤ 0: two periods
};

template <typename Scalar>
struct ManeuverTrace {
  std::vector<Scalar> t, measured, payload, trolley, command, wn, zeta, condition;
  std::vector<int> status;  ///< EstimateStatus of each sample (as int)
};

template <typename Scalar>
struct ManeuverResult {
  LockInfo<Scalar> lock;
  ShaperPhase phase = ShaperPhase::identifying;
  std::vector<Scalar> switch_times, velocities;  ///< the executed schedule (empty on a fault)
  Scalar end_time = 0;                           ///< when the commanded motion ended (last switch, or fault)
  Scalar final_trolley_position = 0;
  Scalar final_payload_position = 0;
  Scalar residual_amplitude = 0;  ///< max |x − x_i| after end_time
  ManeuverTrace<Scalar> trace;
};

/// Runs the maneuver. @throws std::invalid_argument on bad options (and the
/// shaper's own validation errors).
template <typename Plant, typename Scalar>
ManeuverResult<Scalar> simulate_maneuver(Plant plant, const ShaperConfig<Scalar>& config,
                                         const ManeuverOptions<Scalar>& options = {}) {
  using std::abs;
  using std::isfinite;
  if (!isfinite(options.rate) || !(options.rate > Scalar(0)))
    throw std::invalid_argument("simulate_maneuver: rate must be positive, got " +
                                std::to_string(static_cast<double>(options.rate)));
  if (!isfinite(options.noise) || options.noise < Scalar(0))
    throw std::invalid_argument("simulate_maneuver: noise must be >= 0, got " +
                                std::to_string(static_cast<double>(options.noise)));
  if (!isfinite(options.offset))
    throw std::invalid_argument("simulate_maneuver: offset must be finite, got " +
                                std::to_string(static_cast<double>(options.offset)));
  if (!isfinite(options.outlier_fraction) || options.outlier_fraction < Scalar(0) ||
      options.outlier_fraction > Scalar(1))
    throw std::invalid_argument("simulate_maneuver: outlier fraction must be in [0, 1], got " +
                                std::to_string(static_cast<double>(options.outlier_fraction)));
  if (!isfinite(options.outlier_magnitude))
    throw std::invalid_argument("simulate_maneuver: outlier magnitude must be finite");
  if (!isfinite(options.jitter) || options.jitter < Scalar(0) || !(options.jitter < Scalar(1)))
    throw std::invalid_argument("simulate_maneuver: jitter must be in [0, 1), got " +
                                std::to_string(static_cast<double>(options.jitter)));
  RealTimeShaper<Scalar> shaper(config);
  std::mt19937_64 rng(options.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  ManeuverResult<Scalar> r;
  const Scalar h = Scalar(1) / options.rate;
  const Scalar t_f = abs(config.distance) / config.v_max;
  // A safe upper bound on the move: t_f + the longest possible filter, plus margin.
  const Scalar t_limit = t_f + config.window_end * Scalar(4) + Scalar(60);

  Scalar t = 0, command = 0;
  for (std::size_t k = 0;; ++k) {
    if (k > 0) {
      const Scalar step = options.jitter > Scalar(0) ? h * (Scalar(1) + options.jitter * Scalar(uniform(rng))) : h;
      const Scalar t_next = options.jitter > Scalar(0) ? t + step : Scalar(k) * h;
      if (shaper.phase() == ShaperPhase::shaping || shaper.phase() == ShaperPhase::finished)
        advance_along(plant, t_next, shaper.switch_times(), [&](Scalar s) { return shaper.velocity_at(s); });
      else
        plant.advance(t_next - plant.time(), command);
      t = t_next;
    }
    Scalar error = options.offset;
    if (options.noise > Scalar(0)) error += options.noise * Scalar(gauss(rng));
    if (options.outlier_fraction > Scalar(0) && Scalar(0.5 * (uniform(rng) + 1.0)) < options.outlier_fraction)
      error += uniform(rng) < 0.0 ? -options.outlier_magnitude : options.outlier_magnitude;
    const Scalar measured = plant.payload_position() + error;
    const ShaperCommand<Scalar> c = shaper.update(t, measured);
    command = c.velocity;
    if (options.record) {
      auto& tr = r.trace;
      const auto& e = shaper.estimator().estimate();
      tr.t.push_back(t);
      tr.measured.push_back(measured);
      tr.payload.push_back(plant.payload_position());
      tr.trolley.push_back(plant.trolley_position());
      tr.command.push_back(command);
      tr.wn.push_back(e.wn);
      tr.zeta.push_back(e.zeta);
      tr.condition.push_back(e.condition);
      tr.status.push_back(static_cast<int>(e.status));
    }
    if (c.phase == ShaperPhase::faulted) {
      r.end_time = t;
      break;
    }
    if (c.phase == ShaperPhase::finished || (c.phase == ShaperPhase::shaping && t >= shaper.switch_times().back())) {
      // finish the last switch exactly
      advance_along(plant, shaper.switch_times().back(), shaper.switch_times(),
                    [&](Scalar s) { return shaper.velocity_at(s); });
      r.end_time = shaper.switch_times().back();
      break;
    }
    if (t > t_limit) {  // cannot happen with a valid shaper; guard against an endless loop
      r.end_time = t;
      break;
    }
  }
  r.lock = shaper.lock_info();
  r.phase = shaper.phase();
  if (shaper.fault() == ShaperFault::none && shaper.lock_info().locked) {
    r.switch_times.assign(shaper.switch_times().begin(), shaper.switch_times().end());
    r.velocities.assign(shaper.velocities().begin(), shaper.velocities().end());
  }
  r.final_trolley_position = plant.trolley_position();
  r.final_payload_position = plant.payload_position();
  // Residual swing with the trolley at rest.
  r.residual_amplitude = observe_residual(plant, options.observe, Scalar(5e-4));
  return r;
}

}  // namespace swayless
