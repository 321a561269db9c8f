/// @file crane_driver/options.cpp
/// The registration of crane_driver's flags (options.hpp) and their validators.

#include "crane_driver/options.hpp"

#include <cerrno>
#include <cstdlib>
#include <string>

#include "common/cli.hpp"

namespace crane_driver {
namespace {

using swayless::examples::non_empty;

/// Digits only, within 64 bits: '--seed -1' would otherwise wrap to 2^64 - 1.
const CLI::Validator non_negative_integer(
    [](std::string& s) -> std::string {
      if (s.empty()) return "needs a non-negative integer, got an empty value";
      if (s.find_first_not_of("0123456789") != std::string::npos)
        return "must be a non-negative integer, got '" + s + "'";
      errno = 0;
      std::strtoull(s.c_str(), nullptr, 10);
      if (errno == ERANGE) return "must be at most 18446744073709551615, got " + s;
      return std::string();
    },
    "", "NON_NEGATIVE_INTEGER");

/// --camera: synthetic, none, realsense or video:DIR (DIR not empty).
const CLI::Validator camera_source(
    [](std::string& s) -> std::string {
      if (s == "synthetic" || s == "none" || s == "realsense") return std::string();
      if (s.rfind("video:", 0) == 0 && s.size() > 6) return std::string();
      return "must be synthetic, none, video:DIR or realsense, got '" + s + "'";
    },
    "synthetic|none|video:DIR|realsense", "CAMERA_SOURCE");

/// A numeric flag: an empty value is refused (it would be read as 0).
template <typename T>
CLI::Option* add_number(CLI::App& app, const char* flag, T& target, const char* help) {
  return app.add_option(flag, target, help)->check(non_empty);
}

/// The simulated crane and its camera, with the shaper's flags after --zeta.
void add_crane_options(CLI::App& app, Options& o) {
  add_number(app, "--wn", o.wn,
             "natural frequency of the simulated crane's (first) mode, rad/s (default: 4.273, the paper's rig; "
             "double and single: 4.3413, the rig of sim/rig.hpp)");
  add_number(app, "--zeta", o.zeta, "damping ratio of the simulated crane's (first) mode")->capture_default_str();
  o.shaper.add_to(app);
  o.shaper.add_rig_options_to(app);
  add_number(app, "--listen", o.listen,
             "seconds of idle camera frames before the move is commanded: the shaper listens (the swing, the "
             "camera's zero and the noise from them) and steps at the first frame after (default: 1 with --preset "
             "default on the simulated crane, 0 otherwise)");
  add_number(app, "--noise", o.noise, "measurement noise std, mm")->capture_default_str();
  app.add_option("--seed", o.seed, "random seed of the measurement noise (a non-negative integer)")
      ->check(non_negative_integer)
      ->capture_default_str();
  add_number(app, "--offset", o.offset,
             "add MM to every measurement (a mounting offset) and declare the offset unknown to the estimator");
  add_number(app, "--outliers", o.outliers, "fraction of samples to which a +-20 mm glitch is added, in [0, 1]")
      ->capture_default_str();
  app.add_option("--plant", o.plant,
                 "simulated crane model: linear (eq. 15), pendulum (nonlinear), double (hook and payload, the rig "
                 "of sim/rig.hpp), single (the rig's single pendulum)")
      ->check(CLI::IsMember({"linear", "pendulum", "double", "single"}))
      ->capture_default_str();
  add_number(app, "--initial-swing", o.initial_swing, "first-mode swing amplitude at the start, mm (rig plants)")
      ->capture_default_str();
  add_number(app, "--swing-phase", o.swing_phase, "its phase at the start, rad (0: the payload at +amplitude)")
      ->capture_default_str();
  app.add_option("--rig-damping", o.rig_damping,
                 "where the simulated rig's damping acts (--zeta its first-mode ratio): absolute (air drag) or "
                 "relative (friction on the swing)")
      ->check(CLI::IsMember({"absolute", "relative"}))
      ->capture_default_str();
  add_number(app, "--frame-drop", o.frame_drop, "probability that a camera frame is lost, in [0, 1)")
      ->capture_default_str();
  add_number(app, "--jitter", o.timestamp_jitter, "camera time stamps off by up to +-S seconds (uniform)")
      ->capture_default_str();
  add_number(app, "--drive-latency", o.drive_latency,
             "the simulated drive executes every command S seconds late (--plant single or double; the shaper "
             "is not told: see --latency-fit)")
      ->capture_default_str();
  add_number(app, "--quantisation", o.quantisation,
             "the sensor's step, mm: the relative swing rounded to multiples of it (an angle encoder's)")
      ->capture_default_str();
  app.add_option("--encoder", o.encoder,
                 "feed the shaper the simulated trolley position (default: on for double and single, off otherwise)")
      ->check(CLI::IsMember({"on", "off"}));
}

/// The camera and the drive (the modes), the hardware limits, the outputs.
void add_mode_options(CLI::App& app, Options& o) {
  app.add_option("--camera", o.camera,
                 "the camera: synthetic (rendered 848x100 IR frames of the marker, tracked by MarkerTracker; "
                 "scripts/demo's default), none (the exact swing plus --noise), video:DIR (a recorded sequence, "
                 "DIR/frame_NNNNN.png + DIR/sequence.csv as aruco_replay --save writes it, replayed open loop up to "
                 "the lock: the identification and the schedule it would command) or realsense (the D435i's IR "
                 "stream, live, with --stepper /dev/ttyX; needs a build with librealsense)")
      ->check(camera_source)
      ->capture_default_str();
  app.add_option("--stepper", o.stepper,
                 "the drive: sim (SWL1 over a pseudo-terminal to the stepper firmware's C core; scripts/demo's "
                 "default), none (the trolley follows the shaper's commands exactly) or the path of a serial device "
                 "(e.g. /dev/ttyUSB0: the real drive, SWL1 at 115200 baud in wall-clock time, the crane simulated with "
                 "--camera none or the live camera with --camera realsense; needs --travel-min and --travel-max)")
      ->check(non_empty)
      ->capture_default_str();
  app.add_flag("--dry-run", o.dry_run,
               "print the SWL1 lines the host would send (Z, V at the step, the schedule at the lock) and open no "
               "port; needs --travel-min and --travel-max");
  add_number(app, "--travel-min", o.travel_min,
             "hardware modes (--stepper PATH, --dry-run): the lowest trolley position allowed, mm from where it "
             "stands at the start; the start, the target and the whole profile must lie within the limits");
  add_number(app, "--travel-max", o.travel_max,
             "hardware modes: the highest trolley position allowed, mm from the start");
  add_number(app, "--wire-error", o.wire_error,
             "with --stepper sim: probability that a serial byte is corrupted (half) or dropped (half), in [0, 1)")
      ->capture_default_str();
  app.add_option("--log", o.log_path,
                 "write one CSV row per frame (time, measurement, estimate, command, trolley, payload)")
      ->check(non_empty);
  app.add_option("--plot", o.plot_dir,
                 "write DIR/run.csv (as --log), DIR/after_move.csv (a 48 Hz IMU on the payload for 10 s after the "
                 "shaped move and after the unshaped pulse) and the figures maneuver, estimate, residual and "
                 "spectrum (.png, by plot_run.py) into the existing directory DIR")
      ->check(non_empty);
  app.add_option("--input", o.input,
                 "replay a recorded log (the CSV of --log: t_s, measured_mm, trolley_mm; or t_s, relative_mm: the "
                 "swing relative to the trolley of a rig with no encoder, the trolley then the one the shaper "
                 "commands): identify and design again with the shaper's flags, the offset unknown; no crane is "
                 "simulated")
      ->check(non_empty);
  app.add_flag("--json", o.json, "print one JSON object instead of the report");
}

}  // namespace

void add_options(CLI::App& app, Options& o) {
  add_crane_options(app, o);
  add_mode_options(app, o);
}

}  // namespace crane_driver
