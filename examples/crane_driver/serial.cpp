/// @file crane_driver/serial.cpp
/// --stepper PATH: the host on a real serial port in wall-clock time (serial_host.hpp),
/// the crane simulated (run_serial()) or the live camera (run_realsense()). Compiled
/// into a build with POSIX serial ports (SWAYLESS_CRANE_DRIVER_SERIAL).

#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <swayless/swayless.hpp>
#include <system_error>
#include <variant>

#include "crane_driver/checks.hpp"
#include "crane_driver/exit_codes.hpp"
#include "crane_driver/host_json.hpp"
#include "crane_driver/modes.hpp"
#include "crane_driver/report_json.hpp"
#include "crane_driver/serial_host.hpp"

namespace crane_driver {
namespace {

swayless::examples::SerialHostOptions serial_host_options(const Options& o) {
  swayless::examples::SerialHostOptions so;
  so.port = o.stepper;
  so.travel = {*o.travel_min, *o.travel_max};
  return so;
}

/// Runs the host on the port; exit 2 if the port cannot be opened or the schedule
/// leaves the travel limits.
template <typename Camera>
swayless::examples::SerialHostReport run_host(Camera& camera, const swayless::ShaperConfig<double>& config,
                                              const swayless::examples::SerialHostOptions& so, const Options& o,
                                              swayless::ManeuverResult<double>& r) {
  swayless::examples::SerialHostReport rep;
  try {
    rep = swayless::examples::run_serial_host(camera, config, so, r);
  } catch (const std::system_error& e) {
    fail("--stepper " + o.stepper + ": " + e.what());
  }
  if (!rep.travel_refusal.empty())
    fail(rep.travel_refusal + " (at the lock: the host sent X, the trolley stopped where it was)");
  return rep;
}

/// run_serial() on one plant type.
template <typename Plant>
nlohmann::json run_serial_on(const Plant& plant, const swayless::ShaperConfig<double>& config, const Options& o,
                             const PlantInfo& info) {
  using namespace swayless;
  using namespace swayless::examples;
  const SerialHostOptions so = serial_host_options(o);
  SimulatedCraneCamera<Plant> camera(plant, o.shaper.sample_rate(), o.noise, o.offset.value_or(0.0), o.seed);
  ManeuverResult<double> r;
  const SerialHostReport rep = run_host(camera, config, so, o, r);
  nlohmann::json j = shaped_schedule_json(r.lock, r.phase, r.switch_times, r.velocities, config);
  j["plant"] = {{"model", o.plant}, {"wn", info.wn}, {"zeta", info.zeta}};
  j["estimate"]["wn_error_percent"] = num(100.0 * (r.lock.estimate.wn - info.wn) / info.wn);
  j["host"] = serial_host_json(o, so, rep, camera.max_lateness());
  j["open_loop"] = false;
  return j;
}

}  // namespace

nlohmann::json run_serial(const SimulatedCrane& crane, const swayless::ShaperConfig<double>& config, const Options& o) {
  return std::visit([&](const auto& plant) { return run_serial_on(plant, config, o, crane.info); }, crane.plant);
}

#ifdef SWAYLESS_CRANE_DRIVER_REALSENSE
nlohmann::json run_realsense(const Options& o) {
  using namespace swayless;
  using namespace swayless::examples;
  ShaperConfig<double> config = o.shaper.config();
  config.offset_known = false;  // the tracker is not calibrated: the mounting offset is fitted
  if (!o.shaper.command_latency_given()) config.command_latency = 0.05;
  (void)RealTimeShaper<double>(config);  // the shaper's flags, checked before the camera starts
  check_travel(o, config);
  std::optional<RealSenseHostCamera> camera;
  try {
    camera.emplace();
  } catch (const std::runtime_error& e) {
    fail(std::string("--camera realsense: ") + e.what());
  }
  const SerialHostOptions so = serial_host_options(o);
  ManeuverResult<double> r;
  const SerialHostReport rep = run_host(*camera, config, so, o, r);
  nlohmann::json j = shaped_schedule_json(r.lock, r.phase, r.switch_times, r.velocities, config);
  j["camera"] = {{"source", "realsense"},
                 {"frames", rep.frames},
                 {"frames_tracked", rep.frames_tracked},
                 {"missed", rep.frames - rep.frames_tracked}};
  j["host"] = serial_host_json(o, so, rep, std::numeric_limits<double>::quiet_NaN());
  j["open_loop"] = false;
  return j;
}
#endif

}  // namespace crane_driver
