#pragma once
/// @file crane_driver/output_files.hpp
/// The files crane_driver writes besides its report: the per-frame log of --log and
/// the directory of --plot (the log, the payload IMU after the move, the report so
/// far, and plot_run.py's figures).

#include <nlohmann/json.hpp>
#include <string>
#include <swayless/shaper/config.hpp>
#include <swayless/sim/maneuver.hpp>
#include <vector>

#include "crane_driver/plants.hpp"

namespace crane_driver {

/// The per-frame log of --log: one CSV row per sample the shaper was given.
void write_log(const std::string& path, const swayless::ManeuverResult<double>& r);

/// --plot DIR: the log, the IMU after the shaped move (`shaped_imu`) and after the
/// unshaped pulse (the pulse from the pre-roll on, on the same plant), `report` (the
/// report so far: the truth and the lock, for the figures), then plot_run.py's figures.
/// The files it wrote, for the report's `plots`.
nlohmann::json write_plots(const std::string& dir, const CranePlant& plant, const swayless::ManeuverResult<double>& r,
                           const swayless::ShaperConfig<double>& config, const std::vector<double>& shaped_imu,
                           const nlohmann::json& report);

}  // namespace crane_driver
