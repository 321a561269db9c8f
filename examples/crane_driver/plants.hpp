#pragma once
/// @file crane_driver/plants.hpp
/// The simulated crane of --plant: linear (the paper's eq. 15, exact), pendulum
/// (sim/plant.hpp's nonlinear pendulum), and the rig of sim/rig.hpp, double (hook and
/// payload) or single; its modes as the reports name them (PlantInfo), and what the
/// reports compute on it: the unshaped pulse's residual swing, the Cramér–Rao
/// bound of the shaper's fit, the payload IMU after a move.

#include <limits>
#include <optional>
#include <swayless/design/profile.hpp>
#include <swayless/shaper/config.hpp>
#include <swayless/sim/maneuver.hpp>
#include <swayless/sim/plant.hpp>
#include <swayless/sim/rig.hpp>
#include <variant>
#include <vector>

#include "crane_driver/options.hpp"

namespace crane_driver {

/// The simulated crane's first mode as the shaper models it (ωn = |λ|, ζ) and,
/// for the rig, its second mode.
struct PlantInfo {
  double wn = 0, zeta = 0;
  double wn_undamped = 0;   ///< the rig's undamped ω1 (= wn for linear and pendulum)
  double requested_wn = 0;  ///< --wn (or its default), as the messages name it
  std::optional<double> second_wn, second_zeta;
  double first_mode_share = 1;  ///< Γ1, the first mode's share of the payload's response (rig.hpp)
};

/// One of the plants, at its state at the start.
using CranePlant =
    std::variant<swayless::LinearModePlant<double>, swayless::PendulumPlant<double>, swayless::RigPlant<double>>;

/// The crane of --plant and its modes.
struct SimulatedCrane {
  CranePlant plant;
  PlantInfo info;
};

/// The crane of --plant with first mode --wn (or its default) and --zeta; the plants
/// check wn and zeta, and the rig the shaper's config (o.shaper.config()).
/// @throws std::invalid_argument naming a bad value.
SimulatedCrane make_crane(const Options& o);

/// The unshaped pulse's swing on the same crane: the largest |x − x_i| over two
/// periods after it (the existing measure) and each mode's amplitude at its end.
struct PulseResidual {
  double amplitude = 0, first = 0;
  double second = std::numeric_limits<double>::quiet_NaN();
};

/// The unshaped pulse on `plant`: on the plants of plant.hpp from rest at t = 0, an
/// ideal drive; on the rig from its state at the start (it may swing), the pulse from
/// `start` on (the shaped run's step: after the pre-roll or the idle frames),
/// executed by the same drive (ramped at its limit).
PulseResidual pulse_residual(const CranePlant& plant, const swayless::ShaperConfig<double>& config, double start);

/// The Cramér–Rao bound on ωn of the driven-mode fit the shaper made at the lock
/// (its samples, its trolley input, its model and free parameters) at the true
/// first mode: what no unbiased estimator could beat on these data. NaN if the
/// shaper did not fit the driven mode, without noise, or if the bound does not exist.
double driven_crlb(const CranePlant& plant, const swayless::ManeuverResult<double>& r,
                   const swayless::ShaperConfig<double>& config, const Options& o, const PlantInfo& info);

/// The payload IMU (payload_imu.hpp, 48 Hz for 10 s) from when `plant` has come to rest
/// under `motion` (a velocity staircase from the plant's start: level k until times[k], then 0).
std::vector<double> imu_after_move(const CranePlant& plant, const swayless::Profile<double>& motion);

/// The same after the unshaped pulse (from `start` on, as pulse_residual()).
std::vector<double> imu_after_pulse(const CranePlant& plant, const swayless::ShaperConfig<double>& config,
                                    double start);

}  // namespace crane_driver
