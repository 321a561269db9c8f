#pragma once
/// @file crane_driver/report_json.hpp
/// crane_driver's JSON report (--json, and what the text report prints from): the
/// simulated maneuver against the unshaped pulse (maneuver_json(), lock_json()), the
/// lock and schedule of a run without a simulated comparison (shaped_schedule_json(),
/// --camera video:DIR and --stepper PATH), a replayed log (replay_json()). The hosts'
/// parts are in host_json.hpp, the files of --log and --plot in output_files.hpp.

#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>
#include <swayless/design/profile.hpp>
#include <swayless/shaper/config.hpp>
#include <swayless/shaper/lock_info.hpp>
#include <swayless/shaper/real_time_shaper.hpp>
#include <swayless/sim/maneuver.hpp>
#include <vector>

#include "crane_driver/options.hpp"
#include "crane_driver/plants.hpp"

namespace crane_driver {

/// A number, or null if it is not finite (JSON has no NaN).
nlohmann::json num(double v);

/// % by which `shaped` is smaller than `pulse`.
double reduction(double shaped, double pulse);

/// The staircase from the shaper's start (its pre-roll at 0, the first step, the switches).
/// When the run's first step was commanded: the shaper's (anchored) step time,
/// else the pre-roll.
inline double step_start(const swayless::ManeuverResult<double>& r, const swayless::ShaperConfig<double>& config) {
  return r.lock.step_time > 0 ? r.lock.step_time : config.pre_roll;
}

swayless::Profile<double> executed_staircase(const swayless::ManeuverResult<double>& r,
                                             const swayless::ShaperConfig<double>& config);

/// The simulated maneuver `r` on the crane `info` (run()): the plant, the estimate and
/// its bounds (`crlb`: driven_crlb()), the shaper, the filter and profile, the samples,
/// the drive and the commands, the residual swing against the unshaped `pulse`. The
/// keys run() adds: chain, host, plots, lock.
nlohmann::json maneuver_json(const Options& o, const PlantInfo& info, const swayless::ShaperConfig<double>& config,
                             const swayless::ManeuverOptions<double>& mo, const swayless::ManeuverResult<double>& r,
                             const PulseResidual& pulse, double crlb);

/// The shaper's lock: the initial swing it estimated and, with the driven-mode fit, that fit.
nlohmann::json lock_json(const swayless::LockInfo<double>& lk);

/// The lock and the schedule of a run without a simulated comparison (--camera
/// video:DIR, --stepper PATH): estimate, lock, shaper, filter, profile, schedule.
nlohmann::json shaped_schedule_json(const swayless::LockInfo<double>& lk, swayless::ShaperPhase phase,
                                    const std::vector<double>& switch_times, const std::vector<double>& velocities,
                                    const swayless::ShaperConfig<double>& config);

/// --input FILE: the `rows` of the log `path` the shaper was given up to its lock, and
/// what it identified and designed.
nlohmann::json replay_json(const std::string& path, std::size_t rows, const swayless::RealTimeShaper<double>& shaper);

}  // namespace crane_driver
