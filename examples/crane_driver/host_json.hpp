#pragma once
/// @file crane_driver/host_json.hpp
/// The host's part of crane_driver's JSON report in the hardware modes (`host`):
/// the SWL1 lines --dry-run would send (no port opened), and the report of the host
/// on a real port (--stepper PATH).

#include <nlohmann/json.hpp>
#include <swayless/shaper/config.hpp>
#include <swayless/shaper/lock_info.hpp>
#include <vector>

#include "crane_driver/hardware.hpp"
#include "crane_driver/options.hpp"
#ifdef SWAYLESS_CRANE_DRIVER_SERIAL
#include "crane_driver/serial_host.hpp"
#endif

namespace crane_driver {

/// The lines a host wrote: time, event, the line without its line end.
nlohmann::json host_lines_json(const std::vector<swayless::examples::HostLine>& lines);

/// --dry-run: the SWL1 lines the host would send for this maneuver (hardware.hpp), no port.
nlohmann::json dry_run_json(const Options& o, const swayless::ShaperConfig<double>& config,
                            const swayless::LockInfo<double>& lk, const std::vector<double>& switch_times,
                            const std::vector<double>& velocities);

#ifdef SWAYLESS_CRANE_DRIVER_SERIAL
/// The host's report of --stepper PATH (`max_frame_lateness`: s, NaN if not known).
nlohmann::json serial_host_json(const Options& o, const swayless::examples::SerialHostOptions& so,
                                const swayless::examples::SerialHostReport& rep, double max_frame_lateness);
#endif

}  // namespace crane_driver
