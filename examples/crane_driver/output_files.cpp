/// @file crane_driver/output_files.cpp
/// The files of --log and --plot (output_files.hpp).

#include "crane_driver/output_files.hpp"

#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <fstream>
#include <iostream>

#include "crane_driver/exit_codes.hpp"
#include "crane_driver/report_json.hpp"

namespace crane_driver {

void write_log(const std::string& path, const swayless::ManeuverResult<double>& r) {
  std::ofstream f(path);
  if (!f) fail("--log " + path + ": cannot open the file for writing");
  f << "t_s,measured_mm,wn_estimate_rad_s,command_mm_s,trolley_mm,payload_mm\n";
  f.precision(10);
  const auto& tr = r.trace;
  for (std::size_t k = 0; k < tr.t.size(); ++k) {
    f << tr.t[k] << ',';
    if (std::isfinite(tr.measured[k])) f << tr.measured[k];
    f << ',';
    if (std::isfinite(tr.wn[k])) f << tr.wn[k];
    f << ',' << tr.command[k] << ',' << tr.trolley[k] << ',' << tr.payload[k] << '\n';
  }
  if (!f) fail("--log " + path + ": write failed");
}

nlohmann::json write_plots(const std::string& dir, const CranePlant& plant, const swayless::ManeuverResult<double>& r,
                           const swayless::ShaperConfig<double>& config, const std::vector<double>& shaped_imu,
                           const nlohmann::json& report) {
  const std::vector<double> pulse_imu = imu_after_pulse(plant, config, step_start(r, config));
  const std::string run_csv = dir + "/run.csv", imu_csv = dir + "/after_move.csv";
  write_log(run_csv, r);
  std::ofstream f(imu_csv);
  if (!f) fail("--plot " + dir + ": cannot write " + imu_csv + " (does the directory exist?)");
  f << "t_s,shaped_accel_mm_s2,pulse_accel_mm_s2\n";
  f.precision(10);
  for (std::size_t i = 0; i < pulse_imu.size(); ++i)
    f << static_cast<double>(i) / 48.0 << ',' << (i < shaped_imu.size() ? shaped_imu[i] : 0.0) << ',' << pulse_imu[i]
      << '\n';
  if (!f) fail("--plot " + dir + ": write failed");
  f.close();
  const std::string json_path = dir + "/run.json";  // the report so far: the truth and the lock, for the figures
  std::ofstream(json_path) << report.dump(2) << "\n";
  nlohmann::json out = {{"dir", dir}, {"log", run_csv}, {"imu", imu_csv}, {"report", json_path}, {"figures", nullptr}};
#ifdef SWAYLESS_CRANE_DRIVER_PLOT_SCRIPT
  const std::string command = std::string("'") + SWAYLESS_CRANE_DRIVER_PYTHON + "' '" +
                              SWAYLESS_CRANE_DRIVER_PLOT_SCRIPT + "' '" + dir + "' >&2";
  if (std::system(command.c_str()) == 0)
    out["figures"] = {dir + "/maneuver.png", dir + "/estimate.png", dir + "/residual.png", dir + "/spectrum.png"};
  else
    std::cerr << "crane_driver: --plot: the figures were not drawn (" << command
              << " failed; it needs python3-matplotlib); the CSV files are written\n";
#endif
  return out;
}

}  // namespace crane_driver
