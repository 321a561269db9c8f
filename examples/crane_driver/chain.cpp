/// @file crane_driver/chain.cpp
/// --camera synthetic / --stepper sim: the whole rig in the loop in simulated time
/// (full_chain.hpp; modes.hpp's run_chain()).

#include <string>
#include <swayless/swayless.hpp>
#include <variant>
#include <vector>

#include "crane_driver/checks.hpp"
#include "crane_driver/exit_codes.hpp"
#include "crane_driver/modes.hpp"
#include "crane_driver/report_json.hpp"
#ifdef SWAYLESS_CRANE_DRIVER_FULL_CHAIN
#include "crane_driver/full_chain.hpp"
#endif

namespace crane_driver {

#ifdef SWAYLESS_CRANE_DRIVER_FULL_CHAIN
namespace {

/// The chain's report: the camera and the tracker, the serial line, the drive's pins
/// and state, and whether the move completed.
nlohmann::json chain_json(const Options& o, const swayless::examples::FullChainReport& rep) {
  return {{"camera", o.camera},
          {"stepper", o.stepper},
          {"pty", rep.pty_name},
          {"pty_bytes", rep.pty_bytes},
          {"step_time_s", rep.step_time},
          {"frames", rep.frames},
          {"frames_tracked", rep.frames_tracked},
          {"frames_lost", rep.frames_lost},
          {"detections", rep.detections},
          {"tracker_offset_mm", num(rep.tracker_mean_error)},
          {"tracker_rms_error_mm", num(rep.tracker_rms_error)},
          {"wire_error", o.wire_error},
          {"link_lines", rep.link_lines},
          {"link_retries", rep.link_retries},
          {"heartbeats_failed", rep.heartbeats_failed},
          {"pulses", rep.pulses},
          {"pin_steps", rep.pin_steps},
          {"scheduled_steps", rep.scheduled_steps},
          {"device_state", rep.device_state},
          {"watchdog_stops", rep.watchdog_stops},
          {"underrun_stops", rep.underrun_stops},
          {"segments_streamed", rep.segments_streamed},
          {"completed", rep.stop_reason.empty()},
          {"stop_reason", rep.stop_reason}};
}

}  // namespace

swayless::ManeuverResult<double> run_chain(const CranePlant& plant, swayless::ShaperConfig<double>& config,
                                           const Options& o, nlohmann::json& chain, std::vector<double>& imu) {
  using namespace swayless::examples;
  check_chain_flags(o);
  if (o.camera == "synthetic") config.offset_known = false;  // the tracker is not calibrated
  // the schedule crosses the serial line after the lock: 8 lines and their acks take
  // ≈ 35 ms at 115200 baud, a few retries of a corrupted line (10 ms each) fit in 50 ms
  if (!o.shaper.command_latency_given()) config.command_latency = 0.05;
  FullChainOptions co;
  co.camera = o.camera == "synthetic";
  co.noise = o.noise;
  co.offset = o.offset.value_or(0.0);
  co.sample_rate = o.shaper.sample_rate();
  co.frame_drop = o.frame_drop;
  co.timestamp_jitter = o.timestamp_jitter;
  co.wire_error = o.wire_error;
  co.seed = o.seed;
  FullChainReport rep;
  swayless::ManeuverResult<double> r =
      std::visit([&](const auto& p) { return run_full_chain(p, config, co, rep); }, plant);
  imu = rep.imu_after_move;
  chain = chain_json(o, rep);
  return r;
}

#else

swayless::ManeuverResult<double> run_chain(const CranePlant& plant, swayless::ShaperConfig<double>& config,
                                           const Options& o, nlohmann::json& chain, std::vector<double>& imu) {
  (void)plant;
  (void)config;
  (void)chain;
  (void)imu;
  fail("--camera " + o.camera + " --stepper " + o.stepper +
       ": this crane_driver was built without OpenCV (aruco) or a POSIX pty; only --camera none --stepper none");
}

#endif

}  // namespace crane_driver
