/// @file crane_driver/simulated_run.cpp
/// The maneuver on the simulated crane of --plant, compared with the unshaped pulse
/// (modes.hpp's run_simulation()).

#include <iostream>
#include <string>
#include <swayless/swayless.hpp>
#include <variant>
#include <vector>

#include "crane_driver/checks.hpp"
#include "crane_driver/exit_codes.hpp"
#include "crane_driver/host_json.hpp"
#include "crane_driver/modes.hpp"
#include "crane_driver/output_files.hpp"
#include "crane_driver/report_json.hpp"

namespace crane_driver {
namespace {

/// The shaper's config for the simulated crane: the library has validated it; then the
/// checks of what only the simulation needs, and of the hardware modes' travel limits.
swayless::ShaperConfig<double> simulation_config(const Options& o, const PlantInfo& info) {
  swayless::ShaperConfig<double> config = o.shaper.config();
  config.offset_known = config.offset_known && !o.offset.has_value();  // --preset default: unknown
  check_rig_flags(o, config);
  check_simulable(o, info.requested_wn);
  check_feasible(info, config);
  if (hardware_mode(o)) {
    // the schedule crosses the serial line after the lock (as with --stepper sim)
    if (!o.shaper.command_latency_given()) config.command_latency = 0.05;
    check_travel(o, config);
  }
  return config;
}

/// The simulated camera and drive of simulate_maneuver.
swayless::ManeuverOptions<double> maneuver_options(const Options& o) {
  swayless::ManeuverOptions<double> mo;
  mo.sample_rate = o.shaper.sample_rate();
  mo.noise = o.noise;
  mo.seed = o.seed;
  mo.offset = o.offset.value_or(0.0);
  mo.outlier_fraction = o.outliers;
  mo.frame_drop = o.frame_drop;
  mo.timestamp_jitter = o.timestamp_jitter;
  mo.drive_latency = o.drive_latency;
  mo.quantisation = o.quantisation;
  mo.encoder = o.encoder ? *o.encoder == "on" : rig_plant(o);
  mo.record = true;  // the samples of the fit, for its Cramér–Rao bound
  mo.listen = listen_seconds(o);
  return mo;
}

/// Runs the maneuver on `crane` (whose plant has validated --wn and --zeta).
nlohmann::json run(const SimulatedCrane& crane, const Options& o) {
  using namespace swayless;
  const PlantInfo& info = crane.info;
  ShaperConfig<double> config = simulation_config(o, info);
  if (serial_stepper(o) && !o.dry_run) {
    check_serial_flags(o);
#ifdef SWAYLESS_CRANE_DRIVER_SERIAL
    return run_serial(crane, config, o);
#else
    fail("--stepper " + o.stepper + ": this crane_driver was built without POSIX serial ports");
#endif
  }
  const ManeuverOptions<double> mo = maneuver_options(o);
  check_wire_error(o);
  nlohmann::json chain = nullptr;
  std::vector<double> chain_imu;
  const ManeuverResult<double> r =
      full_chain(o) ? run_chain(crane.plant, config, o, chain, chain_imu)
                    : std::visit([&](const auto& plant) { return simulate_maneuver(plant, config, mo); }, crane.plant);
  const PulseResidual pulse = pulse_residual(crane.plant, config, step_start(r, config));
  nlohmann::json j = maneuver_json(o, info, config, mo, r, pulse, driven_crlb(crane.plant, r, config, o, info));
  j["chain"] = chain;
  if (o.dry_run) {
    check_profile_travel(o, r.switch_times, r.velocities, config.pre_roll);
    j["host"] = dry_run_json(o, config, r.lock, r.switch_times, r.velocities);
  }
  if (o.log_path) write_log(*o.log_path, r);
  j["plots"] = nullptr;
  if (o.plot_dir) {
    if (r.switch_times.empty())
      std::cerr << "crane_driver: --plot: no schedule (the shaper faulted); only the log is written\n";
    std::vector<double> shaped =
        r.switch_times.empty() ? std::vector<double>{} : imu_after_move(crane.plant, executed_staircase(r, config));
    if (!chain_imu.empty()) shaped = chain_imu;
    j["plots"] = write_plots(*o.plot_dir, crane.plant, r, config, shaped, j);
  }
  j["lock"] = lock_json(r.lock);
  return j;
}

}  // namespace

nlohmann::json run_simulation(const Options& o) { return run(make_crane(o), o); }

}  // namespace crane_driver
