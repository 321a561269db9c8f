#pragma once
/// @file crane_driver/modes.hpp
/// crane_driver's modes, each returning its JSON report (report_json.hpp) after the
/// checks of what it takes (checks.hpp; bad input exits 2):
///
///   run_simulation()  the simulated crane of --plant (simulated_run.cpp), its camera
///                     none (simulate_maneuver), synthetic or its stepper sim (run_chain(),
///                     chain.cpp), or the real drive of --stepper PATH (run_serial(),
///                     serial.cpp); --dry-run adds the lines it would send
///   replay()          --input FILE: a recorded log identified and designed again (replay.cpp)
///   run_video()       --camera video:DIR: a recorded sequence, open loop (video.cpp)
///   run_realsense()   --camera realsense --stepper PATH: the live rig (serial.cpp)

#include <nlohmann/json.hpp>
#include <swayless/shaper/config.hpp>
#include <swayless/sim/maneuver.hpp>
#include <vector>

#include "crane_driver/options.hpp"
#include "crane_driver/plants.hpp"

namespace crane_driver {

/// The maneuver on the crane of --plant (make_crane()), compared with the unshaped pulse.
nlohmann::json run_simulation(const Options& o);

/// --input FILE: the identification and the design again on a recorded log (the CSV of
/// --log / --plot: t_s, measured_mm, trolley_mm; other columns are ignored), the
/// shaper's flags as given and the offset unknown (a camera's mounting offset is):
/// every row up to the lock through update(t, x, trolley).
nlohmann::json replay(const Options& o);

/// --camera video:DIR (video_replay.hpp): the recorded frames through the tracker and the
/// shaper, open loop, up to the lock; the identification and the schedule it would command.
nlohmann::json run_video(const Options& o);

/// The whole chain (full_chain.hpp) for --camera synthetic / --stepper sim on `plant`:
/// the maneuver's result; `config` as the chain ran it (the offset unknown to an
/// uncalibrated tracker, the serial line's command latency), `chain` its report and
/// `imu` the payload IMU after the move.
swayless::ManeuverResult<double> run_chain(const CranePlant& plant, swayless::ShaperConfig<double>& config,
                                           const Options& o, nlohmann::json& chain, std::vector<double>& imu);

#ifdef SWAYLESS_CRANE_DRIVER_SERIAL
/// --stepper PATH --camera none (serial_host.hpp): the simulated crane, the real drive on
/// the wall clock.
nlohmann::json run_serial(const SimulatedCrane& crane, const swayless::ShaperConfig<double>& config, const Options& o);
#endif

#if defined(SWAYLESS_CRANE_DRIVER_REALSENSE) && defined(SWAYLESS_CRANE_DRIVER_SERIAL)
/// --camera realsense --stepper PATH: the live rig (serial_host.hpp's RealSenseHostCamera).
nlohmann::json run_realsense(const Options& o);
#endif

}  // namespace crane_driver
