#pragma once
// examples/mcu: the rig's move (the paper's rig: ωn = 4.273 rad/s, ζ = 0.01, 600 mm at
// 240 mm/s, K = 1/4, a 300 Hz camera) closed around the shaper on the linear plant of
// sim/plant.hpp, in one source for both builds: the bare-metal program (float, Cortex-M4F
// under QEMU, main_mcu.cpp) and the host program (double and float, host_rig.cpp) whose
// results it is checked against (compare.cmake). Between samples the plant holds the
// command; after the lock it follows the schedule with every switch at its own time (a
// drive with its own timer, as sim/maneuver.hpp's held-velocity drive). The measurement
// noise is a 32-bit xorshift (the same integers in both builds) through the Irwin–Hall
// sum of 12 uniforms, so both builds see the same noise up to rounding.
// Uses only the core and sim/plant.hpp: no exceptions, no heap after the shaper is made.
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>

#include "swayless/shaper/real_time_shaper.hpp"
#include "swayless/sim/plant.hpp"

namespace mcu_rig {

constexpr double plant_wn = 4.273, plant_zeta = 0.01, rate = 300.0;
constexpr double observe_s = 1.0;  ///< the plant runs on this long after the move's end
constexpr std::size_t max_samples = 4000;

/// The paper's configuration (ShaperConfig::paper(): its window, model and filter), with
/// a fit buffer sized for the 0.6 s window at 300 Hz (fit_samples_for() would give 4096:
/// 96 KiB of float buffers a small part lacks). The library's defaults (the adaptive
/// lock's trial fits, the driven-mode fit with every decision automatic) cost far more
/// per frame on this core: README.md.
template <typename Scalar>
swayless::ShaperConfig<Scalar> config() {
  swayless::ShaperConfig<Scalar> c = swayless::ShaperConfig<Scalar>::paper();
  c.capacity = 256;
  return c;
}

/// One run's outcome, the numbers compare.cmake checks.
template <typename Scalar>
struct Run {
  swayless::ShaperPhase phase = swayless::ShaperPhase::identifying;
  swayless::ShaperFault fault = swayless::ShaperFault::ok;
  Scalar lock_time = 0, wn = 0, zeta = 0, wn_std = 0;
  std::array<Scalar, 5> switch_times{}, velocities{};
  Scalar end_time = 0, final_trolley = 0, final_payload = 0;
  Scalar residual_swing = 0;  ///< free-vibration amplitude of x − x_i at the end (trolley at rest)
  std::size_t samples = 0, rejected = 0;
};

/// Deterministic measurement noise: N(0, 1) approximated by Σ of 12 U[0, 1) − 6.
class Noise {
 public:
  template <typename Scalar>
  Scalar next() noexcept {
    Scalar sum = 0;
    for (int i = 0; i < 12; ++i) sum += Scalar(bits() >> 8) * Scalar(1.0 / 16777216.0);
    return sum - Scalar(6);
  }

 private:
  std::uint32_t bits() noexcept {
    state_ ^= state_ << 13;
    state_ ^= state_ >> 17;
    state_ ^= state_ << 5;
    return state_;
  }
  std::uint32_t state_ = 2463534242u;
};

/// The rig's payload (its construction validates, and allocates the names of the checks:
/// the bare-metal program makes its plants at start-up).
template <typename Scalar>
swayless::LinearModePlant<Scalar> plant() {
  return swayless::LinearModePlant<Scalar>(Scalar(plant_wn), Scalar(plant_zeta));
}

/// Runs the move with `shaper` (reset here) on `plant` (at rest at t = 0). `timed(f)`
/// calls f() (the update) and may measure it; `noise_std` in mm.
template <typename Scalar, typename Timed>
Run<Scalar> run(swayless::RealTimeShaper<Scalar>& shaper, swayless::LinearModePlant<Scalar>& plant, Scalar noise_std,
                Timed&& timed) {
  using std::cos;
  using std::exp;
  using std::sqrt;
  using swayless::ShaperPhase;
  shaper.reset();
  Noise noise;
  const Scalar h = Scalar(1) / Scalar(rate);
  Run<Scalar> r;
  Scalar command = 0;
  for (std::size_t k = 0; k < max_samples; ++k) {
    const Scalar t = Scalar(k) * h;
    const ShaperPhase p = shaper.phase();
    if (k > 0) {
      if (p == ShaperPhase::shaping || p == ShaperPhase::finished)
        swayless::advance_along(plant, t, shaper.switch_times(), [&](Scalar s) { return shaper.velocity_at(s); });
      else
        plant.advance(t - plant.time(), command);
    }
    if ((p == ShaperPhase::finished && t > shaper.end_time() + Scalar(observe_s)) || p == ShaperPhase::faulted) break;
    const Scalar measured = plant.payload_position() + noise_std * noise.template next<Scalar>();
    command = timed([&] { return shaper.update(t, measured); }).velocity;
    ++r.samples;
  }
  const auto& lock = shaper.lock_info();
  r.phase = shaper.phase();
  r.fault = shaper.fault();
  r.lock_time = lock.time;
  r.wn = lock.estimate.wn;
  r.zeta = lock.estimate.zeta;
  r.wn_std = lock.refined.wn_std;
  r.switch_times = shaper.switch_times();
  r.velocities = shaper.velocities();
  r.end_time = shaper.end_time();
  r.final_trolley = plant.trolley_position();
  r.final_payload = plant.payload_position();
  const Scalar e = plant.relative_position(), de = plant.payload_velocity();  // the trolley is at rest
  const Scalar sigma = Scalar(plant_zeta * plant_wn), wd = Scalar(plant_wn * std::sqrt(1.0 - plant_zeta * plant_zeta));
  const Scalar q = (de + sigma * e) / wd;
  r.residual_swing = sqrt(e * e + q * q);
  r.rejected = shaper.rejected_samples();
  return r;
}

/// The lines compare.cmake reads: "<label>.<case>.<key> <value>".
template <typename Scalar>
void print(const char* label, const char* name, const Run<Scalar>& r) {
  auto line = [&](const char* key, double v) { std::printf("%s.%s.%s %.9g\n", label, name, key, v); };
  std::printf("%s.%s.phase %s\n", label, name, swayless::to_string(r.phase));
  std::printf("%s.%s.fault %s\n", label, name, swayless::to_string(r.fault));
  line("lock_time", double(r.lock_time));
  line("wn", double(r.wn));
  line("zeta", double(r.zeta));
  line("wn_std", double(r.wn_std));
  char key[24];
  for (std::size_t i = 0; i < r.switch_times.size(); ++i) {
    std::snprintf(key, sizeof key, "switch_time_%u", unsigned(i));
    line(key, double(r.switch_times[i]));
    std::snprintf(key, sizeof key, "velocity_%u", unsigned(i));
    line(key, double(r.velocities[i]));
  }
  line("end_time", double(r.end_time));
  line("final_trolley", double(r.final_trolley));
  line("final_payload", double(r.final_payload));
  line("residual_swing", double(r.residual_swing));
  line("samples", double(r.samples));
  line("rejected", double(r.rejected));
}

/// The two cases: exact positions, and a camera with 0.5 mm of noise.
constexpr double case_noise[2] = {0.0, 0.5};
constexpr const char* case_name[2] = {"clean", "noisy"};

}  // namespace mcu_rig
