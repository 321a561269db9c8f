#pragma once
/// @file crane_driver/text_report.hpp
/// crane_driver's human-readable report (without --json) on stdout, printed from the
/// JSON report of each mode (report_json.hpp): 4 decimals, one line per fact.

#include <nlohmann/json.hpp>

namespace crane_driver {

/// The simulated maneuver (run_simulation() without --stepper PATH): the crane, the
/// estimate, the filter and profile or the fault, the residual swing against the
/// pulse's, the chain, the files of --plot, the lines of --dry-run.
void print_human(const nlohmann::json& j);

/// A run without a simulated comparison (--camera video:DIR, realsense, --stepper PATH;
/// shaped_schedule_json()'s keys): the source, the estimate, the schedule, the host.
void print_open_run(const nlohmann::json& j);

/// --input FILE: the log, the estimate, the profile or the fault.
void print_replay(const nlohmann::json& j);

}  // namespace crane_driver
