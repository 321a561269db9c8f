/// @file crane_driver/checks.cpp
/// crane_driver's refusals (checks.hpp).

#include "crane_driver/checks.hpp"

#include <cmath>
#include <initializer_list>
#include <optional>
#include <string>
#include <swayless/swayless.hpp>
#include <vector>

#include "common/shaper_options.hpp"
#include "crane_driver/exit_codes.hpp"
#include "crane_driver/hardware.hpp"
#include "crane_driver/plants.hpp"

namespace crane_driver {
namespace {

using swayless::detail::show_number;

/// The simulation's arguments, as its messages name them, and their flags.
const std::initializer_list<swayless::examples::FlagName> simulation_flag_names = {
    {"noise", "--noise"},
    {"offset", "--offset"},
    {"outlier fraction", "--outliers"},
    {"frame_drop", "--frame-drop"},
    {"timestamp_jitter (s)", "--jitter"},
    {"first-mode damping ratio zeta", "--zeta"},
    {"the first-mode damping ratio zeta", "--zeta"}};

/// The simulated camera must sample the swing: at least this many samples per
/// small-angle period 2π/ωn (the fastest time scale of the mode at any ζ).
constexpr double min_samples_per_period = 8;

/// --camera realsense: a build with librealsense (and serial ports) and a real drive.
void check_realsense(const Options& o) {
#if defined(SWAYLESS_CRANE_DRIVER_REALSENSE) && defined(SWAYLESS_CRANE_DRIVER_SERIAL)
  if (!serial_stepper(o) || o.dry_run)
    fail("--camera realsense needs --stepper /dev/ttyX without --dry-run (got --stepper " + o.stepper +
         (o.dry_run ? " --dry-run" : "") +
         "): the live payload swings only when the real trolley moves; replay a recording with --camera video:DIR");
#else
  (void)o;
  fail(
      "--camera realsense: crane_driver was built without librealsense (CMake's find_package(realsense2) found no "
      "SDK; Intel's librealsense2 is not packaged by Debian: install it and rebuild), or replay recorded frames "
      "with --camera video:DIR");
#endif
}

/// --camera video:DIR and realsense replace the simulated crane: its flags are refused.
void check_replaced_crane_flags(const Options& o, const CLI::App& app) {
  for (const char* flag :
       {"--wn", "--zeta", "--noise", "--seed", "--offset", "--outliers", "--plant", "--initial-swing", "--swing-phase",
        "--rig-damping", "--frame-drop", "--jitter", "--encoder", "--wire-error", "--log", "--plot"})
    if (app.count(flag) > 0)
      fail(std::string(flag) + " with --camera " + o.camera + ": the flag sets up the simulated crane, and " +
           (o.camera == "realsense" ? "the live camera" : "a recorded sequence") + " replaces it");
}

/// --camera video:DIR is open loop: no drive can follow it.
void check_recording_modes(const Options& o) {
  if (o.stepper == "sim")
    fail("--camera " + o.camera +
         " is open loop (the recording does not respond to the commands): --stepper sim cannot follow it; use "
         "--stepper none, or --stepper PATH --dry-run for the lines a drive would get");
  if (serial_stepper(o) && !o.dry_run)
    fail("--camera " + o.camera + " with --stepper " + o.stepper +
         ": a recording cannot close the loop of a real drive; add --dry-run to print the lines it would get");
}

/// --stepper PATH, --dry-run: explicit travel limits that hold the start, and no simulated
/// camera or serial line.
void check_hardware_mode(const Options& o) {
  const std::string mode = "--stepper " + o.stepper + (o.dry_run ? " --dry-run" : "");
  auto shown = [](const std::optional<double>& v) { return v ? show_number(*v) : std::string("(not given)"); };
  if (!o.travel_min || !o.travel_max)
    fail(mode +
         " needs explicit travel limits --travel-min MM --travel-max MM (the trolley's safe range, mm from "
         "where it stands at the start), got --travel-min " +
         shown(o.travel_min) + " --travel-max " + shown(o.travel_max));
  if (!(std::isfinite(*o.travel_min) && std::isfinite(*o.travel_max) && *o.travel_min < *o.travel_max))
    fail("--travel-min " + show_number(*o.travel_min) + " --travel-max " + show_number(*o.travel_max) +
         ": the limits must be finite numbers with --travel-min < --travel-max");
  const swayless::examples::TravelLimits limits{*o.travel_min, *o.travel_max};
  if (!limits.contains(0))
    fail("the start, 0 mm (the limits are from where the trolley stands at the start), is outside " +
         limits.describe());
  if (o.camera == "synthetic")
    fail("--camera synthetic with " + mode +
         ": the rendered frames follow the simulated trolley (--stepper sim); use --camera none or video:DIR");
  if (o.wire_error != 0)
    fail("--wire-error " + show_number(o.wire_error) + " needs --stepper sim (the simulated serial line)");
}

}  // namespace

void check_modes(const Options& o, const CLI::App& app) {
  if (o.camera == "realsense") check_realsense(o);
  if (!hardware_mode(o) && (o.travel_min || o.travel_max))
    fail("--travel-min/--travel-max limit a real trolley: they need --stepper PATH or --dry-run (got --stepper " +
         o.stepper + ")");
  if (o.dry_run && o.stepper == "sim")
    fail(
        "--dry-run with --stepper sim: the simulated stepper moves nothing real; --dry-run prints what the host would "
        "send to a real drive (--stepper PATH, or --stepper none)");
  if (o.input && (video_camera(o) || hardware_mode(o)))
    fail("--input " + *o.input + " replays a log (no camera, no stepper): drop --camera " + o.camera +
         (hardware_mode(o) ? " and --stepper/--dry-run" : ""));
  if (o.listen && (o.camera != "none" || o.stepper != "none" || o.dry_run || o.input))
    fail("--listen " + show_number(*o.listen) +
         " feeds idle frames of the simulated crane (--camera none --stepper none, not --dry-run or --input); "
         "use --pre-roll for the other modes");
  if (o.listen && !(std::isfinite(*o.listen) && *o.listen >= 0))
    fail("--listen: the idle time must be a finite number of seconds >= 0, got " + show_number(*o.listen));
  if (o.listen && *o.listen > 0 && app.count("--pre-roll") > 0)
    fail("--listen " + show_number(*o.listen) + " with --pre-roll: the idle frames are the pre-roll; give one");
  if (video_camera(o) || o.camera == "realsense") check_replaced_crane_flags(o, app);
  if (video_camera(o)) check_recording_modes(o);
  if (hardware_mode(o)) check_hardware_mode(o);
}

void check_rig_flags(const Options& o, const swayless::ShaperConfig<double>& config) {
  if (!std::isfinite(o.initial_swing) || o.initial_swing < 0)
    fail("--initial-swing: the initial swing amplitude must be finite and >= 0 mm (the sign is --swing-phase), got " +
         show_number(o.initial_swing));
  if (!std::isfinite(o.swing_phase))
    fail("--swing-phase: the swing phase must be finite, got " + show_number(o.swing_phase));
  if (rig_plant(o)) return;
  const std::string plants = " needs a rig plant (--plant double or single): --plant " + o.plant;
  if (config.drive_acceleration)
    fail("--drive-accel " + show_number(*config.drive_acceleration) + plants +
         " takes velocity steps only (an ideal drive)");
  if (o.initial_swing != 0) fail("--initial-swing " + show_number(o.initial_swing) + plants + " starts at rest");
  if (o.rig_damping != "absolute")
    fail("--rig-damping " + o.rig_damping + plants + " has absolute damping (air drag, eq. 15)");
}

void check_simulable(const Options& o, double wn) {
  const double rate = o.shaper.sample_rate();
  if (!(rate > 0)) return;
  const double period = 2 * swayless::pi<double> / wn;  // s, small-angle period
  const double per_period = period * rate;
  if (!(per_period >= min_samples_per_period))
    fail("--wn " + show_number(wn) + " is too fast for --sample-rate " + show_number(rate) +
         ": the swing period 2*pi/wn = " + show_number(period) + " s gets " + show_number(per_period) +
         " samples, at least " + show_number(min_samples_per_period) + " are needed (raise --sample-rate to " +
         show_number(min_samples_per_period / period) + " Hz or lower --wn)");
}

void check_feasible(const PlantInfo& p, const swayless::ShaperConfig<double>& config) {
  // the staircase needs its first switch inside the move (t_f > T1; profile.hpp)
  const auto exact = swayless::design_tdf(p.wn, p.zeta, config.K);
  const double tf = swayless::validate::move_time("crane_driver", config.distance, config.v_max);
  const double first_switch = exact.delays()[1];
  if (!(tf > first_switch))
    fail("infeasible move: t_f = |distance| / v_max = " + show_number(tf) +
         " s must exceed the filter's first switch T1 = " + show_number(first_switch) +
         " s of the plant (wn = " + show_number(p.wn) + ")");
}

void check_serial_flags(const Options& o) {
  const std::string needs =
      " needs --stepper none or sim (the host on a real drive simulates no more than the swing "
      "plus --noise and --offset)";
  if (o.outliers != 0) fail("--outliers " + show_number(o.outliers) + needs);
  if (o.frame_drop != 0) fail("--frame-drop " + show_number(o.frame_drop) + needs);
  if (o.timestamp_jitter != 0) fail("--jitter " + show_number(o.timestamp_jitter) + needs);
  if (o.encoder) fail("--encoder " + *o.encoder + needs);
  if (o.log_path || o.plot_dir) fail(std::string(o.log_path ? "--log" : "--plot") + needs);
}

void check_chain_flags(const Options& o) {
  if (o.stepper != "sim")
    fail("--camera " + o.camera + " needs --stepper sim (the camera in the loop drives the simulated stepper)");
  if (o.camera == "synthetic" && o.noise != 0)
    fail("--noise " + show_number(o.noise) +
         " with --camera synthetic: the rendered frames have their own sensor noise (use --camera none for --noise)");
  if (o.outliers != 0) fail("--outliers " + show_number(o.outliers) + " needs --camera none --stepper none");
  if (o.encoder && *o.encoder == "off")
    fail("--encoder off with --stepper sim: the shaper reads the stepper's step count");
}

void check_wire_error(const Options& o) {
  if (!full_chain(o) && o.wire_error != 0)
    fail("--wire-error " + show_number(o.wire_error) + " needs --stepper sim (the serial line in the loop)");
}

void check_travel(const Options& o, const swayless::ShaperConfig<double>& config) {
  const swayless::examples::TravelLimits limits{*o.travel_min, *o.travel_max};
  if (!limits.contains(config.distance))
    fail("--distance " + show_number(config.distance) + ": the target is outside " + limits.describe() +
         " (mm from where the trolley stands at the start)");
  // The identification step up to the lock, K·v_max·window_end, stays between the start
  // and the target: RealTimeShaper requires window_end < t_f = |distance| / v_max and K <= 1.
  // The schedule is checked at the lock (check_profile_travel, serial_host.hpp).
}

void check_profile_travel(const Options& o, const std::vector<double>& switch_times,
                          const std::vector<double>& velocities, double pre_roll) {
  using namespace swayless::examples;
  if (switch_times.empty()) return;
  const TravelLimits limits{*o.travel_min, *o.travel_max};
  if (const auto bad = travel_violation(
          limits, staircase_from_start(schedule_from_step(switch_times, velocities, pre_roll), pre_roll),
          "the shaped profile"))
    fail(*bad);
}

std::string named_flag_message(const std::string& message) {
  return swayless::examples::flag_message(message, simulation_flag_names);
}

}  // namespace crane_driver
