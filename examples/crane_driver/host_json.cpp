/// @file crane_driver/host_json.cpp
/// The host's part of crane_driver's JSON report (host_json.hpp).

#include "crane_driver/host_json.hpp"

#include <optional>
#include <string>
#include <swayless/swayless.hpp>

#include "crane_driver/report_json.hpp"

namespace crane_driver {

nlohmann::json host_lines_json(const std::vector<swayless::examples::HostLine>& lines) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& l : lines) {
    std::string text = l.line;
    while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
    a.push_back({{"t_s", l.t}, {"event", l.event}, {"line", text}});
  }
  return a;
}

nlohmann::json dry_run_json(const Options& o, const swayless::ShaperConfig<double>& config,
                            const swayless::LockInfo<double>& lk, const std::vector<double>& switch_times,
                            const std::vector<double>& velocities) {
  using namespace swayless;
  using namespace swayless::examples;
  std::optional<Profile<double>> from_step;
  if (!switch_times.empty()) from_step = schedule_from_step(switch_times, velocities, config.pre_roll);
  std::optional<double> t_lock;
  if (lk.locked) t_lock = lk.time;
  const RealTimeShaper<double> shaper(config);
  std::vector<HostLine> lines =
      maneuver_lines(shaper.first_step_velocity(), config.pre_roll, t_lock, from_step, stepper::LinkConfig{},
                     shaper.ramp_time(), config.drive_acceleration ? shaper.first_ramp_time() : 0.0);
  if (lk.locked && lk.fault != ShaperFault::ok)
    lines.push_back({lk.time, "stop", stepper::encode_stop(stepper::parse_line(lines.back().line).message.seq + 1)});
  StaircaseExtent e;
  if (from_step) e = staircase_extent(staircase_from_start(*from_step, config.pre_roll));
  return {{"mode", "dry-run"},
          {"port", serial_stepper(o) ? nlohmann::json(o.stepper) : nlohmann::json(nullptr)},
          {"port_opened", false},
          {"travel_min", *o.travel_min},
          {"travel_max", *o.travel_max},
          {"profile_min_mm", e.min},
          {"profile_max_mm", e.max},
          {"heartbeat_s", 0.03},
          {"lines", host_lines_json(lines)}};
}

#ifdef SWAYLESS_CRANE_DRIVER_SERIAL
nlohmann::json serial_host_json(const Options& o, const swayless::examples::SerialHostOptions& so,
                                const swayless::examples::SerialHostReport& rep, double max_frame_lateness) {
  nlohmann::json device = nullptr;
  if (rep.final_query && rep.final_query->args.size() >= 3) {
    const auto& a = rep.final_query->args;
    device = nlohmann::json{{"t_us", a[0]},
                            {"position_steps", a[1]},
                            {"position_mm", static_cast<double>(a[1]) / swayless::StepperGeometry{}.steps_per_unit()},
                            {"state", a[2]}};
  }
  return {{"mode", "serial"},
          {"port", o.stepper},
          {"baud", so.baud},
          {"port_opened", true},
          {"travel_min", *o.travel_min},
          {"travel_max", *o.travel_max},
          {"lines", host_lines_json(rep.lines)},
          {"heartbeats", rep.heartbeats},
          {"heartbeats_failed", rep.heartbeats_failed},
          {"retries", rep.retries},
          {"frames", rep.frames},
          {"max_frame_lateness_s", num(max_frame_lateness)},
          {"scheduled_steps", rep.scheduled_steps},
          {"device", device},
          {"completed", rep.stop_reason.empty()},
          {"stop_reason", rep.stop_reason}};
}
#endif

}  // namespace crane_driver
