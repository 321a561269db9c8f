// crane_driver — one rest-to-rest maneuver with real-time identification and
// shaping (the paper's Algorithm 1), by default on a simulated crane with the
// paper's rig, compared with the same move as an unshaped pulse.
//
//   crane_driver                       # human-readable report
//   crane_driver --json                # one JSON object on stdout
//   crane_driver --plant pendulum --noise 0.5 --seed 3
//   crane_driver --plant double --drive-accel 800 --initial-swing 6 --pre-roll 0.5 --initial-state detect
//   crane_driver --camera video:DIR --json             # a recorded sequence, open loop
//   crane_driver --stepper /dev/ttyUSB0 --dry-run --travel-min -10 --travel-max 700
//   crane_driver --stepper /dev/ttyUSB0 --travel-min -10 --travel-max 700
//
// Units: mm, s, rad/s.
//
// Plants: linear (the paper's eq. 15, exact), pendulum (plant.hpp's nonlinear
// pendulum), and the independent rig of sim/rig.hpp: double (hook and payload,
// a second mode at 4.6 times the first) and single (one pendulum). On the rig the
// drive executes the shaper's velocity_at(t) exactly (ramps included), the camera
// sees the payload relative to the trolley (plus --offset and --noise), frames
// may be lost (--frame-drop) and their stamps jitter (--jitter), and an encoder
// (--encoder, on by default for the rig) gives the shaper the trolley position.
//
// The shaper's flags (--K, --v-max, --distance, --window, --known-damping,
// --estimator, --sample-rate, and the real-rig ones --drive-accel, --damping,
// --pre-roll, --initial-state, --sharp-first-ramp-up-to, --command-latency,
// --scale-unknown, --second-mode, --second-mode-share) are those of
// examples/common/shaper_options.hpp; --assume-zeta and --rate are their old
// names. --drive-accel is both the simulated drive's limit and what the shaper
// is told.
//
// The camera and the drive (docs/guide.md, "The whole rig in the loop"):
//   --camera none          the exact swing plus --noise (default)
//   --camera synthetic     rendered 848x100 IR frames tracked by MarkerTracker (full_chain.hpp; needs --stepper sim)
//   --camera video:DIR     a recorded sequence (DIR/frame_NNNNN.png + DIR/sequence.csv, as aruco_replay --save and
//                          aruco_render write it) through MarkerTracker and the shaper, open loop: the run stops at
//                          the lock and reports the identification and the schedule (video_replay.hpp); the
//                          crane's flags (--wn, --noise, --plant, ...) are refused
//   --camera realsense     the D435i's IR stream (with --stepper /dev/ttyX: the live rig, serial_host.hpp); a build
//                          without librealsense refuses it (exit 2)
//   --stepper none         the trolley follows the shaper's commands exactly (default)
//   --stepper sim          SWL1 over a pseudo-terminal to the stepper firmware's C core, in simulated time
//   --stepper /dev/ttyX    the real drive: SWL1 at 115200 baud in wall-clock time (serial_host.hpp), the crane
//                          simulated (--camera none) or the live camera (--camera realsense)
//   --dry-run              print the SWL1 lines the host would send (Z, V at the step, the schedule at the lock)
//                          and open no port (with --stepper PATH or none, --camera none or video:DIR)
// The hardware modes (--stepper /dev/ttyX, --dry-run) need --travel-min MM --travel-max MM (mm from where the
// trolley stands at the start): the start, the target and the whole shaped profile must lie within them
// (hardware.hpp), else exit 2 with the values, and default --command-latency to 0.05 s (the schedule crosses
// the line after the lock). With --drive-accel the firmware executes the ramps: the first step as a few V lines,
// the ramped schedule streamed through its 32-segment buffer (stepper/README.md).
//
// Exit codes:
//   0  the maneuver ran and the shaped move finished (also --help)
//   1  internal error: an exception the driver does not expect (a bug), one
//      line on stderr
//   2  bad input: an invalid flag value or an infeasible or unsimulable request;
//      one line on stderr naming the flag and the value (after a deprecation
//      warning if an old flag name was used), nothing on stdout
//   3  the shaper faulted at run time (e.g. the estimate was too uncertain), or
//      with --stepper sim or /dev/ttyX the move stopped before its end (a line
//      the drive did not acknowledge): the report (or JSON, shaper.fault = the
//      fault's identifier, chain.stop_reason / host.stop_reason) on stdout says
//      why; the trolley stopped where it was
//
// The program, one concept a file: options.hpp (the flags), checks.hpp (the
// refusals: exit 2), plants.hpp (the simulated crane), modes.hpp (the modes:
// simulated_run.cpp, chain.cpp, serial.cpp, video.cpp, replay.cpp), report_json.hpp
// and host_json.hpp (the JSON report), output_files.hpp (--log, --plot),
// text_report.hpp (the report without --json); this file parses, dispatches,
// prints and maps the outcome to the exit code.

#include <CLI/CLI.hpp>
#include <exception>
#include <iostream>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

#include "common/cli.hpp"
#include "crane_driver/checks.hpp"
#include "crane_driver/exit_codes.hpp"
#include "crane_driver/modes.hpp"
#include "crane_driver/options.hpp"
#include "crane_driver/text_report.hpp"

namespace {

using crane_driver::Options;

/// The report on stdout: one JSON object with --json, else `print`'s text.
void emit(const nlohmann::json& j, const Options& o, void (*print)(const nlohmann::json&)) {
  if (o.json)
    std::cout << j.dump(2) << "\n";
  else
    print(j);
}

bool shaper_ok(const nlohmann::json& j) {
  return j["shaper"]["fault"].get<std::string>() == swayless::to_string(swayless::ShaperFault::ok);
}

/// A recorded or live camera (--camera video:DIR, realsense): exit 3 on a shaper fault
/// or a real drive's move that did not complete.
int run_recorded_or_live(const Options& o) {
  using namespace crane_driver;
#if defined(SWAYLESS_CRANE_DRIVER_REALSENSE) && defined(SWAYLESS_CRANE_DRIVER_SERIAL)
  const nlohmann::json j = video_camera(o) ? run_video(o) : run_realsense(o);
#else
  const nlohmann::json j = run_video(o);  // check_modes refused realsense
#endif
  emit(j, o, print_open_run);
  const bool stopped = j["host"].is_object() && j["host"]["mode"] == "serial" && !j["host"]["completed"].get<bool>();
  return shaper_ok(j) && !stopped ? 0 : exit_shaper_fault;
}

/// The simulated crane (on a real drive with --stepper PATH): exit 3 on a shaper fault
/// or a move the chain or the drive stopped.
int run_simulated(const Options& o) {
  using namespace crane_driver;
  nlohmann::json j = run_simulation(o);
  const bool serial = j.contains("host") && j["host"]["mode"] == "serial";
  emit(j, o, serial ? print_open_run : print_human);
  if (serial) return shaper_ok(j) && j["host"]["completed"].get<bool>() ? 0 : exit_shaper_fault;
  const bool stopped = !j["chain"].is_null() && !j["chain"]["completed"].get<bool>();
  return shaper_ok(j) && !stopped ? 0 : exit_shaper_fault;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace crane_driver;
  Options o;
  CLI::App app{
      "swayless crane driver: identify the swing mode during the first step, then shape the rest of the "
      "move (a simulated crane, a recorded sequence or the live rig; units mm, s, rad/s). Exit codes: 0 ok, "
      "1 internal error, 2 bad input, 3 shaper fault or a move that did not complete."};
  add_options(app, o);
  if (const auto code = swayless::examples::parse_command_line(app, argc, argv, "crane_driver")) return *code;
  try {
    check_modes(o, app);
    if (video_camera(o) || o.camera == "realsense") return run_recorded_or_live(o);
    if (o.input) {
      const nlohmann::json j = replay(o);
      emit(j, o, print_replay);
      return shaper_ok(j) ? 0 : exit_shaper_fault;
    }
    // The plants, the shaper and the simulation check every value and name it.
    return run_simulated(o);
  } catch (const std::invalid_argument& e) {
    fail(named_flag_message(e.what()));
  } catch (const std::exception& e) {
    std::cerr << "crane_driver: internal error: " << e.what() << "\n";
    return exit_internal_error;
  }
}
