/// @file crane_driver/plants.cpp
/// The simulated crane of --plant and what the reports compute on it (plants.hpp).

#include "crane_driver/plants.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <swayless/swayless.hpp>
#include <tuple>
#include <utility>
#include <variant>
#include <vector>

#include "crane_driver/payload_imu.hpp"

namespace crane_driver {
namespace {

/// The paper's rig (L = 0.53 m).
constexpr double paper_wn = 4.273;

/// The rig of sim/rig.hpp for --plant double|single with first mode ωn = wn
/// (undamped; the lengths scaled from the default rig's) and damping ratio zeta.
swayless::RigParameters<double> rig_parameters(const Options& o, double wn) {
  using namespace swayless;
  RigParameters<double> p;
  if (o.plant == "single") {
    p = RigParameters<double>::single_pendulum(p.gravity / (wn * wn));
  } else {
    const double scale = std::pow(RigLinearisation<double>(p).natural_frequency(0) / wn, 2);
    p.cable_length *= scale;
    p.sling_length *= scale;
  }
  return with_first_mode_damping(p, o.zeta,
                                 o.rig_damping == "relative" ? DampingMechanism::relative : DampingMechanism::absolute);
}

/// The rig's modes: the first as the shaper models it (|λ|, ζ), the second if it has one.
PlantInfo rig_info(const swayless::RigLinearisation<double>& lin, double requested_wn) {
  PlantInfo info;
  info.wn = std::hypot(lin.decay_rate(0), lin.damped_frequency(0));
  info.zeta = lin.damping_ratio(0);
  info.wn_undamped = lin.natural_frequency(0);
  info.requested_wn = requested_wn;
  if (lin.mode_count() > 1) {
    info.second_wn = std::hypot(lin.decay_rate(1), lin.damped_frequency(1));
    info.second_zeta = lin.damping_ratio(1);
    info.first_mode_share = lin.share(0);
  }
  return info;
}

/// The payload's swing relative to the trolley at the start, (r, r'): at rest on
/// the plants of plant.hpp; the rig's own (it may swing).
template <typename Plant>
std::pair<double, double> initial_swing_state(const Plant&) {
  return {0.0, 0.0};
}
std::pair<double, double> initial_swing_state(const swayless::RigPlant<double>& plant) {
  return {plant.relative_position(), plant.rig().relative_velocity()};
}

/// pulse_residual() on the plants of plant.hpp, from rest at t = 0, an ideal drive.
template <typename Plant>
PulseResidual pulse_residual_on(const Plant& plant, const swayless::ShaperConfig<double>& config, double) {
  using namespace swayless;
  const Profile<double> p = pulse(config.distance, config.v_max);
  PulseResidual r;
  r.amplitude = residual_amplitude(plant, p);
  Plant copy = plant;
  advance_along(copy, p.duration(), p.switch_times(), [&](double t) { return p.velocity(t); });
  // the trolley stops now; the payload's absolute velocity is then r'
  r.first = free_vibration_amplitude(copy.relative_position(), copy.payload_velocity(), copy.wn(), copy.zeta());
  return r;
}

/// pulse_residual() on the rig from its state at the start (it may swing), the pulse
/// from the pre-roll on, executed by the same drive (ramped at its limit).
PulseResidual pulse_residual_on(const swayless::RigPlant<double>& plant, const swayless::ShaperConfig<double>& config,
                                double start) {
  using namespace swayless;
  PendulumRig<double> rig = plant.rig();
  const double tf = validate::move_time("crane_driver", config.distance, config.v_max);
  const double v = config.distance > 0 ? config.v_max : -config.v_max;
  const auto motion =
      PiecewiseLinearVelocity<double>::staircase({start, start + tf}, {v, 0.0}, plant.drive_acceleration());
  rig.advance_to(motion.times().back(), motion);
  // as simulate_maneuver: the amplitudes after the first observation step (the
  // drive's last step to 0 acts there)
  PulseResidual r;
  const double dt = 5e-4, t0 = rig.time();
  const std::size_t n = observe_steps(0.0, dt, rig.linearisation().natural_frequency(0));
  r.amplitude = std::abs(rig.relative_position());
  for (std::size_t i = 1; i <= n; ++i) {
    rig.advance_to(t0 + static_cast<double>(i) * dt, motion);
    r.amplitude = std::max(r.amplitude, std::abs(rig.relative_position()));
    if (i == 1) {
      const auto a = rig.modal_amplitudes();
      r.first = a[0];
      if (rig.linearisation().mode_count() > 1) r.second = a[1];
    }
  }
  return r;
}

/// driven_crlb() on one plant type.
template <typename Plant>
double driven_crlb_on(const Plant& plant, const swayless::ManeuverResult<double>& r,
                      const swayless::ShaperConfig<double>& config, const Options& o, const PlantInfo& info) {
  using namespace swayless;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (!r.lock.driven_model || !r.lock.locked || !(o.noise > 0)) return nan;
  std::vector<double> times, trolley;
  const auto& tr = r.trace;
  for (std::size_t k = 0; k < tr.t.size(); ++k)
    if (tr.t[k] <= r.lock.time && std::isfinite(tr.measured[k])) {
      times.push_back(tr.t[k]);
      trolley.push_back(tr.trolley[k]);
    }
  IdentifyOptions<double> io;
  io.damping = config.damping;
  io.initial_state = r.lock.swing_estimated ? InitialState::estimate : InitialState::rest;
  io.offset_known = config.offset_known;
  io.scale_known = config.scale_known;
  io.known_damping = config.known_damping;
  // the model the shaper's fit chose: two modes if its automatic test picked them
  io.second_mode = r.lock.identified.second_mode ? SecondMode::on : SecondMode::off;
  io.second_mode_share = config.second_mode_share;
  DrivenModeTruth<double> truth;
  truth.wn = info.wn;
  truth.zeta = info.zeta;
  truth.second_wn = info.second_wn;
  truth.first_mode_share = info.first_mode_share;
  truth.offset = o.offset.value_or(0.0);
  std::tie(truth.initial_position, truth.initial_velocity) = initial_swing_state(plant);
  try {
    return cramer_rao_bound(times, trolley, io, truth, o.noise).wn_std;
  } catch (const std::invalid_argument&) {
    return nan;
  }
}

/// imu_after_move() on one plant type.
template <typename Plant>
std::vector<double> imu_after_move_on(Plant plant, const swayless::Profile<double>& motion, double rate = 48,
                                      double duration = 10) {
  using namespace swayless;
  const double end = motion.duration();
  advance_along(plant, end, motion.switch_times(), [&](double t) { return motion.velocity(t); });
  return examples::sample_payload_imu(plant, rate, duration);
}

}  // namespace

SimulatedCrane make_crane(const Options& o) {
  using namespace swayless;
  const double default_wn =
      rig_plant(o) ? RigLinearisation<double>(RigParameters<double>{}).natural_frequency(0) : paper_wn;
  const double wn = o.wn.value_or(default_wn);
  if (rig_plant(o)) {
    validate::positive("crane_driver", "natural frequency wn", wn);
    const RigParameters<double> p = rig_parameters(o, wn);
    const ShaperConfig<double> config = o.shaper.config();
    RigPlant<double> plant(p, config.drive_acceleration.value_or(0.0));
    if (o.initial_swing > 0) plant.swing(o.initial_swing, o.swing_phase, 0);
    const PlantInfo info = rig_info(plant.rig().linearisation(), wn);
    return {std::move(plant), info};
  }
  const PlantInfo info{wn, o.zeta, wn, wn, std::nullopt, std::nullopt};
  if (o.plant == "pendulum") {
    // The RK4 sub-steps resolve the period (the default 1 ms unless wn is fast).
    const double max_step = std::min(1e-3, 2 * pi<double> / wn / 64);
    return {PendulumPlant<double>(wn, o.zeta, 9806.65, max_step), info};
  }
  return {LinearModePlant<double>(wn, o.zeta), info};
}

PulseResidual pulse_residual(const CranePlant& plant, const swayless::ShaperConfig<double>& config, double start) {
  return std::visit([&](const auto& p) { return pulse_residual_on(p, config, start); }, plant);
}

double driven_crlb(const CranePlant& plant, const swayless::ManeuverResult<double>& r,
                   const swayless::ShaperConfig<double>& config, const Options& o, const PlantInfo& info) {
  return std::visit([&](const auto& p) { return driven_crlb_on(p, r, config, o, info); }, plant);
}

std::vector<double> imu_after_move(const CranePlant& plant, const swayless::Profile<double>& motion) {
  return std::visit([&](const auto& p) { return imu_after_move_on(p, motion); }, plant);
}

std::vector<double> imu_after_pulse(const CranePlant& plant, const swayless::ShaperConfig<double>& config,
                                    double start) {
  using namespace swayless;
  const double tf = validate::move_time("crane_driver", config.distance, config.v_max);
  const double v = config.distance > 0 ? config.v_max : -config.v_max;
  return imu_after_move(plant, start > 0 ? Profile<double>({start, start + tf}, {0.0, v}) : Profile<double>({tf}, {v}));
}

}  // namespace crane_driver
