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
// --pre-roll, --initial-state) are those of examples/common/shaper_options.hpp;
// --assume-zeta and --rate are their old names. --drive-accel is both the
// simulated drive's limit and what the shaper is told.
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

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <swayless/swayless.hpp>
#include <system_error>
#include <tuple>
#include <utility>
#include <vector>

#include "common/cli.hpp"
#include "common/shaper_options.hpp"
#include "crane_driver/hardware.hpp"
#include "crane_driver/payload_imu.hpp"
#ifdef SWAYLESS_CRANE_DRIVER_FULL_CHAIN
#include "crane_driver/full_chain.hpp"
#include "crane_driver/video_replay.hpp"
#endif
#ifdef SWAYLESS_CRANE_DRIVER_SERIAL
#include "crane_driver/serial_host.hpp"
#endif
#include <fstream>

namespace {

using swayless::detail::show_number;

/// The simulated crane and its camera; the shaper's options are in `shaper`.
struct Options {
  swayless::examples::ShaperOptions shaper{"crane_driver"};
  /// rad/s; unset: the paper's rig 4.273 (L = 0.53 m) for linear and pendulum,
  /// the default rig's first mode (rig.hpp, 4.3413) for double and single
  std::optional<double> wn;
  double zeta = 0.01;
  double noise = 0;              // mm
  std::optional<double> offset;  // mm, unknown to the estimator
  double outliers = 0;           // fraction of samples with a +-20 mm glitch added
  std::uint64_t seed = 1;
  std::string plant = "linear";
  bool json = false;
  // real rigs
  double initial_swing = 0;              // mm, first mode, at the start
  double swing_phase = 0;                // rad
  std::string rig_damping = "absolute";  // the simulated rig's mechanism
  double frame_drop = 0;                 // probability a frame is lost
  double jitter = 0;                     // s, +- uniform time stamp error
  std::optional<std::string> encoder;    // on|off; unset: on for the rig plants
  // the rig in the loop (full_chain.hpp)
  std::string camera = "none";                   // synthetic | none | video:DIR | realsense
  std::string stepper = "none";                  // sim | none | a serial device's path
  bool dry_run = false;                          // print the SWL1 lines a hardware host would send, open no port
  std::optional<double> travel_min, travel_max;  // mm from the trolley's position at the start
  double wire_error = 0;                         // probability a serial byte is corrupted or dropped
  std::optional<std::string> log_path;
  std::optional<std::string> plot_dir;
  std::optional<std::string> input;  // replay a --log file
};

/// --camera video:DIR: a recorded sequence, open loop.
bool video_camera(const Options& o) { return o.camera.rfind("video:", 0) == 0; }
std::string video_dir(const Options& o) { return o.camera.substr(6); }
/// --stepper PATH: a real drive on a serial port.
bool serial_stepper(const Options& o) { return o.stepper != "sim" && o.stepper != "none"; }
/// The modes that would move (or show the lines for) a real trolley: travel limits needed.
bool hardware_mode(const Options& o) { return o.dry_run || serial_stepper(o); }
/// The simulated chain of full_chain.hpp (rendered frames and/or the simulated stepper).
bool full_chain(const Options& o) { return o.camera == "synthetic" || o.stepper == "sim"; }

/// The paper's rig (L = 0.53 m).
constexpr double paper_wn = 4.273;

bool rig_plant(const Options& o) { return o.plant == "double" || o.plant == "single"; }

/// The simulation's arguments, as its messages name them, and their flags.
const std::initializer_list<swayless::examples::FlagName> simulation_flag_names = {
    {"noise", "--noise"},
    {"offset", "--offset"},
    {"outlier fraction", "--outliers"},
    {"frame_drop", "--frame-drop"},
    {"timestamp_jitter (s)", "--jitter"},
    {"first-mode damping ratio zeta", "--zeta"},
    {"the first-mode damping ratio zeta", "--zeta"}};

constexpr int exit_internal_error = 1;
constexpr int exit_shaper_fault = 3;  // exit 2, bad input: swayless::examples::exit_bad_input

/// The simulated camera must sample the swing: at least this many samples per
/// small-angle period 2π/ωn (the fastest time scale of the mode at any ζ).
constexpr double min_samples_per_period = 8;

[[noreturn]] void fail(const std::string& message) { swayless::examples::exit_with_bad_input("crane_driver", message); }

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

/// The simulated crane's first mode as the shaper models it (ωn = |λ|, ζ) and,
/// for the rig, its second mode.
struct PlantInfo {
  double wn = 0, zeta = 0;
  double wn_undamped = 0;   ///< the rig's undamped ω1 (= wn for linear and pendulum)
  double requested_wn = 0;  ///< --wn (or its default), as the messages name it
  std::optional<double> second_wn, second_zeta;
  double participation = 1;  ///< Γ1, the first mode's share of the payload's response (rig.hpp)
};

/// What the simulation can represent: the camera (and the pendulum's
/// integrator) must resolve the swing period. The plant has checked wn; a
/// sample rate that is not positive is left to the simulation to name.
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

/// The closed-form filter of the true plant must fit the move (t_f > 2T).
void check_feasible(const PlantInfo& p, const swayless::ShaperConfig<double>& config) {
  const auto exact = swayless::design_tdf(p.wn, p.zeta, config.K);
  const double tf = swayless::validate::move_time("crane_driver", config.distance, config.v_max);
  if (!(tf > exact.duration()))
    fail("infeasible move: t_f = |distance| / v_max = " + show_number(tf) +
         " s must exceed 2T = " + show_number(exact.duration()) + " s of the plant (wn = " + show_number(p.wn) + ")");
}

/// The unshaped pulse's swing on the same crane: the largest |x − x_i| over two
/// periods after it (the existing measure) and each mode's amplitude at its end.
struct PulseResidual {
  double amplitude = 0, first = 0;
  double second = std::numeric_limits<double>::quiet_NaN();
};

/// The plants of plant.hpp, from rest at t = 0, an ideal drive.
template <typename Plant>
PulseResidual pulse_residual(const Plant& plant, const swayless::ShaperConfig<double>& config) {
  using namespace swayless;
  const Profile<double> p = pulse(config.distance, config.v_max);
  PulseResidual r;
  r.amplitude = residual_amplitude(plant, p);
  Plant copy = plant;
  advance_along(copy, p.duration(), p.switch_times(), [&](double t) { return p.velocity(t); });
  // the trolley stops now; the payload's absolute velocity is then r'
  r.first = free_vibration_amplitude(copy.relative_position(), copy.payload_velocity(), copy.wn(), copy.zeta());
  return r;
}

/// The rig from its state at the start (it may swing), the pulse from the
/// pre-roll on, executed by the same drive (ramped at its limit).
PulseResidual pulse_residual(const swayless::RigPlant<double>& plant, const swayless::ShaperConfig<double>& config) {
  using namespace swayless;
  PendulumRig<double> rig = plant.rig();
  const double tf = validate::move_time("crane_driver", config.distance, config.v_max);
  const double v = config.distance > 0 ? config.v_max : -config.v_max;
  const auto motion = PiecewiseLinearVelocity<double>::staircase({config.pre_roll, config.pre_roll + tf}, {v, 0.0},
                                                                 plant.drive_acceleration());
  rig.advance_to(motion.times().back(), motion);
  // as simulate_maneuver: the amplitudes after the first observation step (the
  // drive's last step to 0 acts there)
  PulseResidual r;
  const double dt = 5e-4, t0 = rig.time();
  const std::size_t n = observe_steps(0.0, dt, rig.linearisation().natural_frequency(0));
  r.amplitude = std::abs(rig.relative_position());
  for (std::size_t i = 1; i <= n; ++i) {
    rig.advance_to(t0 + static_cast<double>(i) * dt, motion);
    r.amplitude = std::max(r.amplitude, std::abs(rig.relative_position()));
    if (i == 1) {
      const auto a = rig.modal_amplitudes();
      r.first = a[0];
      if (rig.linearisation().mode_count() > 1) r.second = a[1];
    }
  }
  return r;
}

/// The payload's swing relative to the trolley at the start, (r, r'): at rest on
/// the plants of plant.hpp; the rig's own (it may swing).
template <typename Plant>
std::pair<double, double> initial_swing_state(const Plant&) {
  return {0.0, 0.0};
}
std::pair<double, double> initial_swing_state(const swayless::RigPlant<double>& plant) {
  return {plant.relative_position(), plant.rig().relative_velocity()};
}

/// The Cramér–Rao bound on ωn of the driven-mode fit the shaper made at the lock
/// (its samples, its trolley input, its model and free parameters) at the true
/// first mode: what no unbiased estimator could beat on these data. NaN if the
/// shaper did not fit the driven mode, without noise, or if the bound does not exist.
template <typename Plant>
double driven_crlb(const Plant& plant, const swayless::ManeuverResult<double>& r,
                   const swayless::ShaperConfig<double>& config, const Options& o, const PlantInfo& info) {
  using namespace swayless;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (!r.lock.driven_model || !r.lock.locked || !(o.noise > 0)) return nan;
  std::vector<double> times, trolley;
  const auto& tr = r.trace;
  for (std::size_t k = 0; k < tr.t.size(); ++k)
    if (tr.t[k] <= r.lock.time && std::isfinite(tr.measured[k])) {
      times.push_back(tr.t[k]);
      trolley.push_back(tr.trolley[k]);
    }
  IdentifyOptions<double> io;
  io.damping = config.damping;
  io.initial_state = r.lock.swing_estimated ? InitialState::estimate : InitialState::rest;
  io.offset_known = config.offset_known;
  io.scale_known = config.scale_known;
  io.known_damping = config.known_damping;
  // the model the shaper's fit chose: two modes if its automatic test picked them
  io.second_mode = r.lock.identified.second_mode ? SecondMode::on : SecondMode::off;
  io.second_mode_share = config.second_mode_share;
  DrivenModeTruth<double> truth;
  truth.wn = info.wn;
  truth.zeta = info.zeta;
  truth.second_wn = info.second_wn;
  truth.participation = info.participation;
  truth.offset = o.offset.value_or(0.0);
  std::tie(truth.initial_position, truth.initial_velocity) = initial_swing_state(plant);
  try {
    return cramer_rao_bound(times, trolley, io, truth, o.noise).wn_std;
  } catch (const std::invalid_argument&) {
    return nan;
  }
}

nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

double reduction(double shaped, double pulse) { return 100.0 * (1.0 - shaped / pulse); }

/// The flags only the rig plants simulate: exit 2 with the others.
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

/// The --camera and --stepper modes that exist and go together, and the flags each
/// takes, before anything runs (`app` tells which flags were given).
void check_modes(const Options& o, const CLI::App& app) {
  if (o.camera == "realsense") {
#if defined(SWAYLESS_CRANE_DRIVER_REALSENSE) && defined(SWAYLESS_CRANE_DRIVER_SERIAL)
    if (!serial_stepper(o) || o.dry_run)
      fail("--camera realsense needs --stepper /dev/ttyX without --dry-run (got --stepper " + o.stepper +
           (o.dry_run ? " --dry-run" : "") +
           "): the live payload swings only when the real trolley moves; replay a recording with --camera video:DIR");
#else
    fail(
        "--camera realsense: crane_driver was built without librealsense (CMake's find_package(realsense2) found no "
        "SDK; Intel's librealsense2 is not packaged by Debian: install it and rebuild), or replay recorded frames "
        "with --camera video:DIR");
#endif
  }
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
  if (video_camera(o) || o.camera == "realsense")
    for (const char* flag :
         {"--wn", "--zeta", "--noise", "--seed", "--offset", "--outliers", "--plant", "--initial-swing",
          "--swing-phase", "--rig-damping", "--frame-drop", "--jitter", "--encoder", "--wire-error", "--log", "--plot"})
      if (app.count(flag) > 0)
        fail(std::string(flag) + " with --camera " + o.camera + ": the flag sets up the simulated crane, and " +
             (o.camera == "realsense" ? "the live camera" : "a recorded sequence") + " replaces it");
  if (video_camera(o)) {
    if (o.stepper == "sim")
      fail("--camera " + o.camera +
           " is open loop (the recording does not respond to the commands): --stepper sim cannot follow it; use "
           "--stepper none, or --stepper PATH --dry-run for the lines a drive would get");
    if (serial_stepper(o) && !o.dry_run)
      fail("--camera " + o.camera + " with --stepper " + o.stepper +
           ": a recording cannot close the loop of a real drive; add --dry-run to print the lines it would get");
  }
  if (hardware_mode(o)) {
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
}

/// The hardware modes' checks on the move itself, before anything would be sent: the
/// target within the travel limits.
void check_travel(const Options& o, const swayless::ShaperConfig<double>& config) {
  const swayless::examples::TravelLimits limits{*o.travel_min, *o.travel_max};
  if (!limits.contains(config.distance))
    fail("--distance " + show_number(config.distance) + ": the target is outside " + limits.describe() +
         " (mm from where the trolley stands at the start)");
  // The identification step up to the lock, K·v_max·window_end, stays between the start
  // and the target: RealTimeShaper requires window_end < t_f = |distance| / v_max and K <= 1.
  // The schedule is checked at the lock (check_profile_travel, serial_host.hpp).
}

/// The whole shaped profile (the pre-roll, the first step, the schedule) within the limits.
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

nlohmann::json host_lines_json(const std::vector<swayless::examples::HostLine>& lines) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& l : lines) {
    std::string text = l.line;
    while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
    a.push_back({{"t_s", l.t}, {"event", l.event}, {"line", text}});
  }
  return a;
}

/// --dry-run: the SWL1 lines the host would send for this maneuver (hardware.hpp), no port.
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
  if (lk.locked && lk.fault != ShaperFault::none)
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

/// The lock and the schedule of a run without a simulated comparison (--camera
/// video:DIR, --stepper PATH): estimate, lock, shaper, filter, profile, schedule.
nlohmann::json shaped_schedule_json(const swayless::LockInfo<double>& lk, swayless::ShaperPhase phase,
                                    const std::vector<double>& switch_times, const std::vector<double>& velocities,
                                    const swayless::ShaperConfig<double>& config) {
  using namespace swayless;
  nlohmann::json j;
  const auto& e = lk.estimate;
  const bool refined = lk.used == EstimatorKind::refined;
  j["estimate"] = {{"wn", num(e.wn)},
                   {"zeta", num(e.zeta)},
                   {"condition", num(e.condition)},
                   {"t_lock", lk.time},
                   {"status", to_string(e.status)},
                   {"estimator", to_string(lk.used)},
                   {"damping_assumed", config.known_damping.has_value()},
                   {"wn_std", refined ? num(lk.refined.wn_std) : nlohmann::json(nullptr)},
                   {"zeta_std", refined ? num(lk.refined.zeta_std) : nlohmann::json(nullptr)},
                   {"noise_std", refined ? num(lk.refined.noise_std) : nlohmann::json(nullptr)},
                   {"offset", refined ? num(lk.refined.offset) : nlohmann::json(nullptr)},
                   {"samples_used", refined ? lk.refined.samples : 0}};
  j["lock"] = {
      {"locked", lk.locked}, {"time", lk.time}, {"driven_model", lk.driven_model}, {"extra_periods", lk.extra_periods}};
  j["shaper"] = {{"phase", to_string(phase)},
                 {"fault", to_string(lk.fault)},
                 {"fault_message", lk.fault == ShaperFault::none ? "" : describe(lk.fault)},
                 {"pre_roll", config.pre_roll},
                 {"command_latency", config.command_latency}};
  j["filter"] = nullptr;
  j["profile"] = nullptr;
  j["schedule"] = nullptr;
  if (lk.fault == ShaperFault::none && !switch_times.empty()) {
    j["filter"] = {{"K", lk.filter.K}, {"T", lk.filter.T}, {"A1", lk.filter.A1}, {"A2", lk.filter.A2}};
    j["profile"] = {{"switch_times", switch_times}, {"velocities", velocities}};
    const Profile<double> from_step = examples::schedule_from_step(switch_times, velocities, config.pre_roll);
    std::int64_t steps = 0;
    for (const auto& s : to_step_segments(from_step)) steps += s.steps;
    j["schedule"] = {{"switch_times_from_step", from_step.switch_times()},
                     {"velocities", from_step.velocities()},
                     {"total_steps", steps},
                     {"final_position", static_cast<double>(steps) / StepperGeometry{}.steps_per_unit()}};
  }
  return j;
}

/// The per-frame log of --log: one CSV row per sample the shaper was given.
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

/// The payload IMU (payload_imu.hpp) from when `plant` has come to rest under `motion`
/// (a velocity staircase from the plant's start: level k until times[k], then 0).
template <typename Plant>
std::vector<double> imu_after_move(Plant plant, const swayless::Profile<double>& motion, double rate = 48,
                                   double duration = 10) {
  using namespace swayless;
  const double end = motion.duration();
  advance_along(plant, end, motion.switch_times(), [&](double t) { return motion.velocity(t); });
  return examples::sample_payload_imu(plant, rate, duration);
}

/// The staircase from the shaper's start (its pre-roll at 0, the first step, the switches).
swayless::Profile<double> executed_staircase(const swayless::ManeuverResult<double>& r,
                                             const swayless::ShaperConfig<double>& config) {
  std::vector<double> times, levels;
  if (config.pre_roll > 0) {
    times.push_back(config.pre_roll);
    levels.push_back(0.0);
  }
  times.insert(times.end(), r.switch_times.begin(), r.switch_times.end());
  levels.insert(levels.end(), r.velocities.begin(), r.velocities.end());
  return swayless::Profile<double>(times, levels);
}

/// --plot DIR: the log, the IMU after the shaped move and after the unshaped pulse
/// (the pulse from the pre-roll on, on the same plant), then plot_run.py's figures.
template <typename Plant>
nlohmann::json write_plots(const std::string& dir, const Plant& plant, const swayless::ManeuverResult<double>& r,
                           const swayless::ShaperConfig<double>& config, const std::vector<double>& shaped_imu,
                           const nlohmann::json& report) {
  using namespace swayless;
  const double tf = validate::move_time("crane_driver", config.distance, config.v_max);
  const double v = config.distance > 0 ? config.v_max : -config.v_max;
  const std::vector<double> pulse_imu =
      imu_after_move(plant, config.pre_roll > 0 ? Profile<double>({config.pre_roll, config.pre_roll + tf}, {0.0, v})
                                                : Profile<double>({tf}, {v}));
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

/// --input FILE: the identification and the design again on a recorded log (the CSV of
/// --log / --plot: t_s, measured_mm, trolley_mm; other columns are ignored), the
/// shaper's flags as given and the offset unknown (a camera's mounting offset is):
/// every row up to the lock through update(t, x, trolley).
nlohmann::json replay(const Options& o) {
  using namespace swayless;
  const std::string& path = *o.input;
  std::ifstream f(path);
  if (!f) fail("--input " + path + ": cannot open the file");
  std::string line;
  if (!std::getline(f, line)) fail("--input " + path + ": empty file (a CSV with a header line is expected)");
  std::vector<std::string> header;
  {
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) header.push_back(c);
  }
  auto column = [&](const char* name) {
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end()) fail("--input " + path + ": no column '" + name + "' in the header line '" + line + "'");
    return static_cast<std::size_t>(it - header.begin());
  };
  const std::size_t ct = column("t_s"), cx = column("measured_mm"), ci = column("trolley_mm");
  ShaperConfig<double> config = o.shaper.config();
  config.offset_known = false;
  RealTimeShaper<double> shaper(config);
  std::size_t rows = 0;
  double last_t = 0;
  for (std::size_t number = 2; std::getline(f, line); ++number) {
    if (line.empty()) continue;
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) cells.push_back(c);
    if (line.back() == ',') cells.emplace_back();
    auto value = [&](std::size_t i, bool may_be_empty) {
      if (i >= cells.size()) fail("--input " + path + ": line " + std::to_string(number) + " has too few columns");
      if (cells[i].empty() && may_be_empty) return std::numeric_limits<double>::quiet_NaN();  // a lost frame
      char* end = nullptr;
      const double v = std::strtod(cells[i].c_str(), &end);
      if (cells[i].empty() || *end != '\0')
        fail("--input " + path + ": line " + std::to_string(number) + ", column '" + header[i] + "': '" + cells[i] +
             "' is not a number");
      return v;
    };
    const double t = value(ct, false), x = value(cx, true), trolley = value(ci, false);
    ++rows;
    last_t = t;
    const ShaperCommand<double> cmd = shaper.update(t, x, trolley);
    if (cmd.phase != ShaperPhase::identifying) break;
  }
  if (shaper.phase() == ShaperPhase::identifying)
    fail("--input " + path + ": the log ends at t = " + show_number(last_t) + " s (" + std::to_string(rows) +
         " rows), before the identification window's end " + show_number(config.pre_roll + config.window_end) +
         " s: no lock");
  const LockInfo<double>& lk = shaper.lock_info();
  const ModeEstimate<double>& e = lk.estimate;
  nlohmann::json j;
  j["input"] = {{"file", path}, {"rows_used", rows}};
  j["estimate"] = {{"wn", num(e.wn)},
                   {"zeta", num(e.zeta)},
                   {"t_lock", lk.time},
                   {"status", to_string(e.status)},
                   {"estimator", to_string(lk.used)},
                   {"wn_std", lk.used == EstimatorKind::refined ? num(lk.refined.wn_std) : nlohmann::json(nullptr)},
                   {"driven_model", lk.driven_model}};
  j["shaper"] = {{"phase", to_string(shaper.phase())},
                 {"fault", to_string(lk.fault)},
                 {"fault_message", lk.fault == ShaperFault::none ? "" : describe(lk.fault)}};
  j["filter"] = nullptr;
  j["profile"] = nullptr;
  if (lk.fault == ShaperFault::none) {
    j["filter"] = {{"K", lk.filter.K}, {"T", lk.filter.T}, {"A1", lk.filter.A1}, {"A2", lk.filter.A2}};
    j["profile"] = {{"switch_times", std::vector<double>(shaper.switch_times().begin(), shaper.switch_times().end())},
                    {"velocities", std::vector<double>(shaper.velocities().begin(), shaper.velocities().end())}};
  }
  return j;
}

/// The staircase of a report's `profile`, one row per switch.
void print_profile(std::ostringstream& s, const nlohmann::json& profile) {
  s << "profile:   switch time [s]   velocity [mm/s]\n";
  for (std::size_t i = 0; i < profile["switch_times"].size(); ++i) {
    char row[96];
    std::snprintf(row, sizeof row, "           %10.4f        %9.3f\n", profile["switch_times"][i].get<double>(),
                  profile["velocities"][i].get<double>());
    s << row;
  }
}

void print_replay(const nlohmann::json& j) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(4);
  const auto& e = j["estimate"];
  s << "swayless crane driver — replay of " << j["input"]["file"].get<std::string>() << " ("
    << j["input"]["rows_used"].get<std::size_t>() << " rows up to the lock)\n";
  s << "identified at t = " << e["t_lock"].get<double>() << " s: ";
  if (e["wn"].is_null())
    s << "no valid estimate (" << e["status"].get<std::string>() << ")\n";
  else
    s << "wn = " << e["wn"].get<double>() << " rad/s, zeta = " << e["zeta"].get<double>() << " ["
      << e["estimator"].get<std::string>() << "]\n";
  if (j["shaper"]["fault"].get<std::string>() != "none") {
    s << "SHAPER FAULT: " << j["shaper"]["fault_message"].get<std::string>() << "\n";
  } else {
    print_profile(s, j["profile"]);
  }
  std::cout << s.str();
}

/// The whole chain (full_chain.hpp) for --camera synthetic / --stepper sim.
template <typename Plant>
swayless::ManeuverResult<double> run_chain(const Plant& plant, swayless::ShaperConfig<double>& config, const Options& o,
                                           nlohmann::json& chain, std::vector<double>& imu) {
#ifdef SWAYLESS_CRANE_DRIVER_FULL_CHAIN
  using namespace swayless::examples;
  if (o.stepper != "sim")
    fail("--camera " + o.camera + " needs --stepper sim (the camera in the loop drives the simulated stepper)");
  if (o.camera == "synthetic" && o.noise != 0)
    fail("--noise " + show_number(o.noise) +
         " with --camera synthetic: the rendered frames have their own sensor noise (use --camera none for --noise)");
  if (o.outliers != 0) fail("--outliers " + show_number(o.outliers) + " needs --camera none --stepper none");
  if (o.encoder && *o.encoder == "off")
    fail("--encoder off with --stepper sim: the shaper reads the stepper's step count");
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
  co.timestamp_jitter = o.jitter;
  co.wire_error = o.wire_error;
  co.seed = o.seed;
  FullChainReport rep;
  swayless::ManeuverResult<double> r = run_full_chain(plant, config, co, rep);
  imu = rep.imu_after_move;
  chain = {{"camera", o.camera},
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
  return r;
#else
  (void)plant;
  (void)config;
  (void)chain;
  (void)imu;
  fail("--camera " + o.camera + " --stepper " + o.stepper +
       ": this crane_driver was built without OpenCV (aruco) or a POSIX pty; only --camera none --stepper none");
#endif
}

/// --camera video:DIR (video_replay.hpp): the recorded frames through the tracker and the
/// shaper, open loop, up to the lock; the identification and the schedule it would command.
nlohmann::json run_video(const Options& o) {
#ifdef SWAYLESS_CRANE_DRIVER_FULL_CHAIN
  using namespace swayless;
  ShaperConfig<double> config = o.shaper.config();
  config.offset_known = false;  // the tracker is not calibrated: the mounting offset is fitted
  if (hardware_mode(o) && !o.shaper.command_latency_given()) config.command_latency = 0.05;
  if (hardware_mode(o)) check_travel(o, config);
  std::optional<aruco::RecordedSequence> seq;
  std::optional<RealTimeShaper<double>> shaper_storage;
  examples::VideoReplayReport rep;
  try {
    seq.emplace(video_dir(o));
    // the refined fit keeps every sample up to the lock: as many as the recording has
    // (--sample-rate sized the buffer for the simulated camera)
    if (config.estimator == EstimatorKind::refined) {
      std::size_t n = 0;
      for (const aruco::RecordedFrame& row : seq->rows())
        if (row.t - seq->rows().front().t <= config.pre_roll + config.window_end) ++n;
      config.capacity = std::max(config.capacity, n + 1);
    }
    shaper_storage.emplace(config);
    rep = examples::replay_recorded_frames(*seq, *shaper_storage);
  } catch (const std::invalid_argument& e) {
    fail("--camera " + o.camera + ": " + e.what());
  }
  RealTimeShaper<double>& shaper = *shaper_storage;
  if (shaper.phase() == ShaperPhase::identifying)
    fail("--camera " + o.camera + ": the sequence ends at t = " + show_number(rep.last_t) + " s (" +
         std::to_string(rep.frames) + " frames, " + std::to_string(rep.frames_tracked) +
         " with the marker), before the identification window's end " +
         show_number(config.pre_roll + config.window_end) + " s: no lock");
  const LockInfo<double>& lk = shaper.lock_info();
  std::vector<double> switch_times, velocities;
  if (lk.fault == ShaperFault::none) {
    switch_times.assign(shaper.switch_times().begin(), shaper.switch_times().end());
    velocities.assign(shaper.velocities().begin(), shaper.velocities().end());
  }
  nlohmann::json j = shaped_schedule_json(lk, shaper.phase(), switch_times, velocities, config);
  j["camera"] = {{"source", "video"},
                 {"dir", video_dir(o)},
                 {"frames_in_sequence", rep.frames_in_sequence},
                 {"frames", rep.frames},
                 {"frames_tracked", rep.frames_tracked},
                 {"missed", rep.frames - rep.frames_tracked},
                 {"detections", rep.detections},
                 {"tracker_offset_mm", num(rep.tracker_mean_error)},
                 {"tracker_rms_error_mm", num(rep.tracker_rms_error)}};
  j["open_loop"] = true;
  j["host"] = nullptr;
  if (hardware_mode(o)) {
    check_profile_travel(o, switch_times, velocities, config.pre_roll);
    j["host"] = dry_run_json(o, config, lk, switch_times, velocities);
  }
  return j;
#else
  fail("--camera " + o.camera + ": this crane_driver was built without OpenCV (aruco), which reads the frames");
#endif
}

#ifdef SWAYLESS_CRANE_DRIVER_SERIAL
/// The host's report of --stepper PATH.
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

/// --stepper PATH --camera none (serial_host.hpp): the simulated crane, the real drive on the wall clock.
template <typename Plant>
nlohmann::json run_serial(const Plant& plant, const swayless::ShaperConfig<double>& config, const Options& o,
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
#endif

#if defined(SWAYLESS_CRANE_DRIVER_REALSENSE) && defined(SWAYLESS_CRANE_DRIVER_SERIAL)
/// --camera realsense --stepper PATH: the live rig (serial_host.hpp's RealSenseHostCamera).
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

/// Runs the maneuver on `plant` (which has validated --wn and --zeta); the
/// shaper's config is validated by the library before the checks of what only
/// the simulation needs.
template <typename Plant>
nlohmann::json run(const Plant& plant, const Options& o, const PlantInfo& info) {
  using namespace swayless;
  ShaperConfig<double> config = o.shaper.config();
  config.offset_known = !o.offset.has_value();
  check_rig_flags(o, config);
  check_simulable(o, info.requested_wn);
  check_feasible(info, config);
  if (hardware_mode(o)) {
    // the schedule crosses the serial line after the lock (as with --stepper sim)
    if (!o.shaper.command_latency_given()) config.command_latency = 0.05;
    check_travel(o, config);
  }
  if (serial_stepper(o) && !o.dry_run) {
    const std::string needs =
        " needs --stepper none or sim (the host on a real drive simulates no more than the swing "
        "plus --noise and --offset)";
    if (o.outliers != 0) fail("--outliers " + show_number(o.outliers) + needs);
    if (o.frame_drop != 0) fail("--frame-drop " + show_number(o.frame_drop) + needs);
    if (o.jitter != 0) fail("--jitter " + show_number(o.jitter) + needs);
    if (o.encoder) fail("--encoder " + *o.encoder + needs);
    if (o.log_path || o.plot_dir) fail(std::string(o.log_path ? "--log" : "--plot") + needs);
#ifdef SWAYLESS_CRANE_DRIVER_SERIAL
    return run_serial(plant, config, o, info);
#else
    fail("--stepper " + o.stepper + ": this crane_driver was built without POSIX serial ports");
#endif
  }
  ManeuverOptions<double> mo;
  mo.sample_rate = o.shaper.sample_rate();
  mo.noise = o.noise;
  mo.seed = o.seed;
  mo.offset = o.offset.value_or(0.0);
  mo.outlier_fraction = o.outliers;
  mo.frame_drop = o.frame_drop;
  mo.timestamp_jitter = o.jitter;
  mo.encoder = o.encoder ? *o.encoder == "on" : rig_plant(o);
  mo.record = true;  // the samples of the fit, for its Cramér–Rao bound
  if (!full_chain(o) && o.wire_error != 0)
    fail("--wire-error " + show_number(o.wire_error) + " needs --stepper sim (the serial line in the loop)");
  nlohmann::json chain = nullptr;
  std::vector<double> chain_imu;
  const ManeuverResult<double> r =
      full_chain(o) ? run_chain(plant, config, o, chain, chain_imu) : simulate_maneuver(plant, config, mo);
  const PulseResidual pulse_res = pulse_residual(plant, config);
  const double pulse_residual = pulse_res.amplitude;
  const double ramp_time = RealTimeShaper<double>(config).ramp_time();
  const double first_ramp_time = RealTimeShaper<double>(config).first_ramp_time();

  nlohmann::json j;
  j["plant"] = {{"model", o.plant}, {"wn", info.wn}, {"zeta", info.zeta}};
  const auto& e = r.lock.estimate;
  j["estimate"] = {
      {"wn", num(e.wn)},       {"zeta", num(e.zeta)},           {"condition", num(e.condition)},
      {"t_lock", r.lock.time}, {"status", to_string(e.status)}, {"damping_assumed", config.known_damping.has_value()}};
  const auto& rf = r.lock.refined;
  auto& je = j["estimate"];
  je["estimator"] = to_string(r.lock.used);
  je["fallback_to_pointwise"] = r.lock.used_fallback;
  je["damping_clamped"] = r.lock.damping_clamped;
  // Standard deviations from the refined fit (null for the pointwise estimator).
  const bool refined = r.lock.used == EstimatorKind::refined;
  je["wn_std"] = refined ? num(rf.wn_std) : nlohmann::json(nullptr);
  je["zeta_std"] = refined ? num(rf.zeta_std) : nlohmann::json(nullptr);
  je["noise_std"] = refined ? num(rf.noise_std) : nlohmann::json(nullptr);
  je["offset"] = refined && o.offset ? num(rf.offset) : nlohmann::json(nullptr);
  je["outliers_rejected"] = refined ? rf.outliers : 0;
  je["samples_used"] = refined ? rf.samples : 0;
  // The fit as computed, also when it was not used (e.g. too uncertain).
  je["refined_fit"] = nullptr;
  if (config.estimator == EstimatorKind::refined)
    je["refined_fit"] = {{"status", to_string(rf.status)},
                         {"wn", num(rf.wn)},
                         {"wn_std", num(rf.wn_std)},
                         {"zeta", num(rf.zeta)},
                         {"samples", rf.samples}};
  je["wn_error_percent"] = num(100.0 * (e.wn - info.wn) / info.wn);
  const auto& id = r.lock.identified;
  je["second_mode"] = {{"setting", to_string(config.second_mode)},
                       {"share", to_string(config.second_mode_share)},
                       {"share_from_frequencies", r.lock.driven_model && id.participation_from_frequencies},
                       {"fitted", r.lock.driven_model && id.second_mode},
                       {"wn", id.second_mode ? num(id.second_wn) : nlohmann::json(nullptr)},
                       {"wn_std", id.second_mode ? num(id.second_wn_std) : nlohmann::json(nullptr)},
                       {"participation", num(id.participation)},
                       {"participation_std", num(id.participation_std)},
                       {"true_participation", info.participation},
                       {"statistic", num(id.second_mode_statistic)},
                       {"p_value", num(id.second_mode_p_value)}};
  // β held at the midpoint (not declared): ∂ω̂/∂β and the bias bound in wn_std (identify.hpp)
  je["damping_bias"] = {
      {"sensitivity", r.lock.driven_model ? num(id.wn_input_damping_sensitivity) : nlohmann::json(nullptr)},
      {"bound", r.lock.driven_model ? num(id.damping_bias_bound) : nlohmann::json(nullptr)},
      {"unwidened_wn_std", r.lock.driven_model ? num(id.unclamped_wn_std) : nlohmann::json(nullptr)}};
  const double crlb = driven_crlb(plant, r, config, o, info);
  je["crlb_wn_std"] = num(crlb);
  je["crlb_wn_percent"] = num(100.0 * crlb / info.wn);
  j["shaper"] = {{"phase", to_string(r.phase)},
                 {"fault", to_string(r.lock.fault)},
                 {"fault_message", r.lock.fault == ShaperFault::none ? "" : describe(r.lock.fault)},
                 {"extra_periods", r.lock.extra_periods}};
  auto& js = j["shaper"];
  js["damping"] = to_string(config.damping);
  js["pre_roll"] = config.pre_roll;
  js["initial_state"] = to_string(config.initial_state);
  js["command_latency"] = config.command_latency;
  if (r.lock.fault == ShaperFault::none && !r.switch_times.empty()) {
    j["filter"] = {{"K", r.lock.filter.K}, {"T", r.lock.filter.T}, {"A1", r.lock.filter.A1}, {"A2", r.lock.filter.A2}};
    j["profile"] = {{"switch_times", r.switch_times}, {"velocities", r.velocities}};
    // What the stepper link would be sent (400 steps/rev, 40 mm/rev): the
    // schedule from the start (the pre-roll at 0), ramped as the drive executes it.
    const Profile<double> schedule = executed_staircase(r, config);
    const std::vector<StepSegment> segments =
        ramp_time > 0 ? to_step_segments(RampedProfile<double>(schedule, ramp_time, first_ramp_time))
                      : to_step_segments(schedule);
    std::int64_t steps = 0;
    for (const auto& s : segments) steps += s.steps;
    j["stepper"] = {{"total_steps", steps},
                    {"final_position", static_cast<double>(steps) / StepperGeometry{}.steps_per_unit()}};
  } else {
    j["filter"] = nullptr;
    j["profile"] = nullptr;
  }
  j["closed_form_filter"] = nullptr;
  const TdfDesign<double> exact = try_design_tdf(info.wn, info.zeta, config.K);
  if (exact.ok()) j["closed_form_filter"] = {{"T", exact.filter.T}, {"A1", exact.filter.A1}};
  j["samples"] = {{"sample_rate", mo.sample_rate},
                  {"noise", o.noise},
                  {"seed", o.seed},
                  {"offset", o.offset ? nlohmann::json(*o.offset) : nlohmann::json(nullptr)},
                  {"outliers", o.outliers}};
  auto& jm = j["samples"];
  jm["frame_drop"] = o.frame_drop;
  jm["jitter"] = o.jitter;
  jm["dropped_frames"] = r.dropped_frames;
  jm["encoder"] = mo.encoder;
  j["final_position"] = r.final_trolley_position;
  j["final_payload_position"] = r.final_payload_position;
  j["move_time"] = r.end_time;
  j["residual_amplitude"] = r.residual_amplitude;
  j["pulse_residual_amplitude"] = pulse_residual;
  j["reduction_percent"] = reduction(r.residual_amplitude, pulse_residual);

  // --- real rigs ---
  auto& jp = j["plant"];
  jp["wn_undamped"] = info.wn_undamped;
  jp["second_mode"] =
      info.second_wn ? nlohmann::json{{"wn", *info.second_wn}, {"zeta", *info.second_zeta}} : nlohmann::json(nullptr);
  jp["rig_damping"] = o.rig_damping;
  jp["initial_swing"] = o.initial_swing;
  jp["swing_phase"] = o.swing_phase;
  j["final_position_error"] = r.final_trolley_position - config.distance;
  j["drive"] = {{"acceleration",
                 config.drive_acceleration ? nlohmann::json(*config.drive_acceleration) : nlohmann::json(nullptr)},
                {"ramp_time", ramp_time},
                {"max_velocity", r.max_abs_drive_velocity},
                {"max_acceleration", r.max_abs_drive_acceleration}};
  j["commands"] = {{"max_abs_velocity", r.max_abs_command},
                   {"above_v_max", r.max_abs_command > config.v_max},
                   {"wrong_sign", r.wrong_sign_commands > 0},
                   {"wrong_sign_count", r.wrong_sign_commands}};
  j["residual"] = {{"amplitude_mm", r.residual_amplitude},
                   {"first_mode_mm", num(r.mode_residual[0])},
                   {"second_mode_mm", num(r.mode_residual[1])},
                   {"pulse_amplitude_mm", pulse_residual},
                   {"pulse_first_mode_mm", num(pulse_res.first)},
                   {"pulse_second_mode_mm", num(pulse_res.second)},
                   {"first_mode_reduction_percent", num(reduction(r.mode_residual[0], pulse_res.first))},
                   {"second_mode_reduction_percent", num(reduction(r.mode_residual[1], pulse_res.second))}};
  j["chain"] = chain;
  if (o.dry_run) {
    check_profile_travel(o, r.switch_times, r.velocities, config.pre_roll);
    j["host"] = dry_run_json(o, config, r.lock, r.switch_times, r.velocities);
  }
  if (o.log_path) write_log(*o.log_path, r);
  j["plots"] = nullptr;
  if (o.plot_dir) {
    if (r.switch_times.empty())
      std::cerr << "crane_driver: --plot: no schedule (the shaper faulted); only the log is written\n";
    std::vector<double> shaped =
        r.switch_times.empty() ? std::vector<double>{} : imu_after_move(plant, executed_staircase(r, config));
    if (!chain_imu.empty()) shaped = chain_imu;
    j["plots"] = write_plots(*o.plot_dir, plant, r, config, shaped, j);
  }
  const LockInfo<double>& lk = r.lock;
  j["lock"] = {{"driven_model", lk.driven_model},     {"swing_estimated", lk.swing_estimated},
               {"initial_swing", lk.initial_swing},   {"swing_cancelled", lk.swing_cancelled},
               {"residual_swing", lk.residual_swing}, {"identified", nullptr}};
  if (lk.driven_model) {
    const IdentifyResult<double>& id = lk.identified;
    j["lock"]["identified"] = {{"status", to_string(id.status)},
                               {"wn", num(id.wn)},
                               {"zeta", num(id.zeta)},
                               {"wn_std", num(id.wn_std)},
                               {"zeta_std", num(id.zeta_std)},
                               {"offset", num(id.offset)},
                               {"initial_position", num(id.initial_position)},
                               {"initial_velocity", num(id.initial_velocity)},
                               {"noise_std", num(id.noise_std)},
                               {"samples", id.samples},
                               {"outliers", id.outliers},
                               {"damping_clamped", id.damping_clamped}};
  }
  return j;
}

void print_host(std::ostringstream& s, const nlohmann::json& host);

void print_human(const nlohmann::json& j) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(4);
  const auto& p = j["plant"];
  s << "swayless crane driver — simulated " << p["model"].get<std::string>() << " crane, wn = " << p["wn"].get<double>()
    << " rad/s, zeta = " << p["zeta"].get<double>() << "\n";
  const auto& e = j["estimate"];
  s << "identified at t = " << e["t_lock"].get<double>() << " s: ";
  if (e["wn"].is_null())
    s << "no valid estimate (" << e["status"].get<std::string>() << ")\n";
  else
    s << "wn = " << e["wn"].get<double>() << " rad/s, zeta = " << e["zeta"].get<double>()
      << (e["damping_assumed"].get<bool>() ? " (assumed)" : "") << ", cond(B) = " << e["condition"].get<double>()
      << " [" << e["estimator"].get<std::string>() << "]\n";
  if (!e["wn_std"].is_null())
    s << "  uncertainty: std(wn) = " << show_number(e["wn_std"].get<double>())
      << " rad/s, std(zeta) = " << show_number(e["zeta_std"].get<double>())
      << ", noise = " << show_number(e["noise_std"].get<double>())
      << " mm, outliers rejected: " << e["outliers_rejected"].get<int>()
      << (e["damping_clamped"].get<bool>() ? ", fitted zeta < 0 projected to 0" : "") << "\n";
  const auto& lk = j["lock"];
  if (lk["swing_estimated"].get<bool>())
    s << "  initial swing: " << lk["initial_swing"].get<double>() << " mm at the start, "
      << (lk["swing_cancelled"].get<bool>() ? "cancelled by the acceleration phase"
                                            : "too large to cancel: the best feasible move")
      << " (predicted residual " << lk["residual_swing"].get<double>() << " mm)\n";
  const auto& dr = j["drive"];
  if (!dr["acceleration"].is_null())
    s << "drive: " << show_number(dr["acceleration"].get<double>())
      << " mm/s^2 declared: the first step ramps at that limit, every later velocity change is a ramp of "
      << dr["ramp_time"].get<double>() << " s\n";
  const auto& sh = j["shaper"];
  if (sh["fault"].get<std::string>() != "none") {
    const auto& fit = e["refined_fit"];
    if (!fit.is_null() && fit["status"].get<std::string>() != "valid" && !fit["wn"].is_null())
      s << "  refined fit (not used): wn = " << fit["wn"].get<double>() << " rad/s, std(wn) = "
        << (fit["wn_std"].is_null() ? std::string("n/a") : show_number(fit["wn_std"].get<double>())) << " rad/s ["
        << fit["status"].get<std::string>() << "]\n";
    s << "SHAPER FAULT: " << sh["fault_message"].get<std::string>() << " [" << sh["fault"].get<std::string>()
      << "] — the trolley was stopped at " << j["final_position"].get<double>() << " mm\n";
  } else {
    const auto& f = j["filter"];
    s << "filter: K = " << f["K"].get<double>() << ", T = " << f["T"].get<double>()
      << " s, A1 = " << f["A1"].get<double>();
    if (sh["extra_periods"].get<int>() > 0)
      s << "  (identification ended after T: delays postponed by " << sh["extra_periods"].get<int>() << " period(s))";
    s << "\n";
    print_profile(s, j["profile"]);
  }
  s << "final trolley position: " << j["final_position"].get<double>() << " mm (move time "
    << j["move_time"].get<double>() << " s)\n";
  s << "residual swing: shaped " << j["residual_amplitude"].get<double>() << " mm, unshaped pulse "
    << j["pulse_residual_amplitude"].get<double>() << " mm -> reduction " << j["reduction_percent"].get<double>()
    << " %\n";
  const auto& res = j["residual"];
  if (!res["second_mode_mm"].is_null() || p["model"].get<std::string>() == "single") {
    auto mode = [&](const char* name, const char* shaped, const char* pulse, const char* red) {
      if (res[shaped].is_null()) return;
      s << "  " << name << " mode: shaped " << res[shaped].get<double>() << " mm, pulse " << res[pulse].get<double>()
        << " mm -> reduction " << res[red].get<double>() << " %\n";
    };
    mode("first", "first_mode_mm", "pulse_first_mode_mm", "first_mode_reduction_percent");
    mode("second", "second_mode_mm", "pulse_second_mode_mm", "second_mode_reduction_percent");
  }
  if (j["samples"]["frame_drop"].get<double>() > 0)
    s << "camera: " << j["samples"]["dropped_frames"].get<int>() << " frames dropped\n";
  const auto& c = j["chain"];
  if (!c.is_null()) {
    s << "chain: camera " << c["camera"].get<std::string>() << ", stepper " << c["stepper"].get<std::string>()
      << " over " << c["pty"].get<std::string>() << " (" << c["pty_bytes"].get<std::uint64_t>() << " bytes, "
      << c["link_lines"].get<std::size_t>() << " lines, " << c["link_retries"].get<std::size_t>() << " retries)\n";
    if (c["camera"].get<std::string>() == "synthetic")
      s << "  frames: " << c["frames_tracked"].get<std::size_t>() << " of " << c["frames"].get<std::size_t>()
        << " tracked (detector on " << c["detections"].get<std::size_t>() << "), tracker error "
        << (c["tracker_rms_error_mm"].is_null() ? std::string("n/a")
                                                : show_number(c["tracker_rms_error_mm"].get<double>()))
        << " mm rms about an offset of "
        << (c["tracker_offset_mm"].is_null() ? std::string("n/a") : show_number(c["tracker_offset_mm"].get<double>()))
        << " mm (unknown to the shaper)\n";
    s << "  stepper: " << c["pin_steps"].get<std::int64_t>() << " steps on the pins (schedule "
      << c["scheduled_steps"].get<std::int64_t>() << ")"
      << (c["completed"].get<bool>() ? std::string(", move completed")
                                     : ", STOPPED: " + c["stop_reason"].get<std::string>())
      << "\n";
  }
  const auto& pl = j["plots"];
  if (!pl.is_null()) {
    s << "log: " << pl["log"].get<std::string>() << ", IMU after the move: " << pl["imu"].get<std::string>() << "\n";
    if (!pl["figures"].is_null()) {
      s << "figures:";
      for (const auto& f : pl["figures"]) s << " " << f.get<std::string>();
      s << "\n";
    }
  }
  if (j.contains("host")) print_host(s, j["host"]);
  std::cout << s.str();
}

/// The host's part of a hardware mode (--dry-run, --stepper PATH): the lines, the drive.
void print_host(std::ostringstream& s, const nlohmann::json& host) {
  if (host.is_null()) return;
  const std::string mode = host["mode"].get<std::string>();
  const std::string range = "[" + show_number(host["travel_min"].get<double>()) + ", " +
                            show_number(host["travel_max"].get<double>()) + "] mm";
  if (mode == "dry-run") {
    s << "dry run: no port opened"
      << (host["port"].is_null() ? "" : ", the lines for " + host["port"].get<std::string>()) << " (travel limits "
      << range << ", the profile spans [" << show_number(host["profile_min_mm"].get<double>()) << ", "
      << show_number(host["profile_max_mm"].get<double>()) << "] mm; a live host adds a Q every "
      << show_number(host["heartbeat_s"].get<double>()) << " s while the trolley moves):\n";
  } else {
    s << "drive on " << host["port"].get<std::string>() << " at " << host["baud"].get<int>() << " baud (travel limits "
      << range << "): " << host["heartbeats"].get<std::size_t>() << " heartbeats ("
      << host["heartbeats_failed"].get<std::size_t>() << " unanswered), " << host["retries"].get<std::size_t>()
      << " retries";
    if (!host["max_frame_lateness_s"].is_null())
      s << ", frames up to " << 1e3 * host["max_frame_lateness_s"].get<double>() << " ms late";
    s << "\n";
    const auto& d = host["device"];
    if (!d.is_null())
      s << "  the drive: " << d["position_steps"].get<std::int64_t>() << " steps (" << d["position_mm"].get<double>()
        << " mm), state " << d["state"].get<std::int64_t>() << "\n";
    s << "  "
      << (host["completed"].get<bool>() ? std::string("move completed")
                                        : "STOPPED: " + host["stop_reason"].get<std::string>())
      << "; the lines sent:\n";
  }
  for (const auto& l : host["lines"]) {
    char row[160];
    std::snprintf(row, sizeof row, "  t = %8.4f s  %-8s  %s\n", l["t_s"].get<double>(),
                  l["event"].get<std::string>().c_str(), l["line"].get<std::string>().c_str());
    s << row;
  }
}

/// The report of --camera video:DIR and --stepper PATH (shaped_schedule_json's keys).
void print_open_run(const nlohmann::json& j) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(4);
  if (j.contains("camera") && j["camera"]["source"] == "realsense") {
    const auto& c = j["camera"];
    s << "swayless crane driver — the D435i's IR stream, the real drive on " << j["host"]["port"].get<std::string>()
      << ": " << c["frames"].get<std::size_t>() << " frames, " << c["missed"].get<std::size_t>()
      << " without the marker\n";
  } else if (j.contains("camera")) {
    const auto& c = j["camera"];
    s << "swayless crane driver — recorded sequence " << c["dir"].get<std::string>() << ": "
      << c["frames"].get<std::size_t>() << " of " << c["frames_in_sequence"].get<std::size_t>()
      << " frames up to the lock, " << c["missed"].get<std::size_t>()
      << " without the marker (open loop: the recording did not respond to the commands)\n";
    if (!c["tracker_rms_error_mm"].is_null())
      s << "  tracker against the recording's truth: offset " << show_number(c["tracker_offset_mm"].get<double>())
        << " mm (unknown to the shaper), " << show_number(c["tracker_rms_error_mm"].get<double>()) << " mm rms\n";
  } else {
    const auto& p = j["plant"];
    s << "swayless crane driver — simulated " << p["model"].get<std::string>()
      << " crane (wn = " << p["wn"].get<double>() << " rad/s), the real drive on "
      << j["host"]["port"].get<std::string>() << "\n";
  }
  const auto& e = j["estimate"];
  s << "identified at t = " << e["t_lock"].get<double>() << " s: ";
  if (e["wn"].is_null())
    s << "no valid estimate (" << e["status"].get<std::string>() << ")\n";
  else
    s << "wn = " << e["wn"].get<double>() << " rad/s, zeta = " << e["zeta"].get<double>()
      << (e["damping_assumed"].get<bool>() ? " (assumed)" : "") << " [" << e["estimator"].get<std::string>() << "]"
      << (e["wn_std"].is_null() ? std::string() : ", std(wn) = " + show_number(e["wn_std"].get<double>()) + " rad/s")
      << "\n";
  const auto& sh = j["shaper"];
  if (sh["fault"].get<std::string>() != "none") {
    s << "SHAPER FAULT: " << sh["fault_message"].get<std::string>() << " [" << sh["fault"].get<std::string>() << "]\n";
  } else {
    const auto& f = j["filter"];
    s << "filter: K = " << f["K"].get<double>() << ", T = " << f["T"].get<double>()
      << " s, A1 = " << f["A1"].get<double>() << "\n";
    print_profile(s, j["profile"]);
    s << "schedule: " << j["schedule"]["total_steps"].get<std::int64_t>() << " steps ("
      << j["schedule"]["final_position"].get<double>() << " mm)\n";
  }
  print_host(s, j["host"]);
  std::cout << s.str();
}

/// The rig of sim/rig.hpp for --plant double|single with first mode ωn = wn
/// (undamped; the lengths scaled from the default rig's) and damping ratio zeta.
swayless::RigParameters<double> rig_parameters(const Options& o, double wn) {
  using namespace swayless;
  RigParameters<double> p;
  if (o.plant == "single") {
    p = RigParameters<double>::single_pendulum(p.gravity / (wn * wn));
  } else {
    const double scale = std::pow(RigLinearisation<double>(p).natural_frequency(0) / wn, 2);
    p.cable_length *= scale;
    p.sling_length *= scale;
  }
  return with_first_mode_damping(p, o.zeta,
                                 o.rig_damping == "relative" ? DampingMechanism::relative : DampingMechanism::absolute);
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{
      "swayless crane driver: identify the swing mode during the first step, then shape the rest of the "
      "move (a simulated crane, a recorded sequence or the live rig; units mm, s, rad/s). Exit codes: 0 ok, "
      "1 internal error, 2 bad input, 3 shaper fault or a move that did not complete."};
  using swayless::examples::non_empty;
  auto number = [&](const char* flag, auto& target, const char* help) {
    return app.add_option(flag, target, help)->check(non_empty);
  };
  number("--wn", o.wn,
         "natural frequency of the simulated crane's (first) mode, rad/s (default: 4.273, the paper's rig; "
         "double and single: 4.3413, the rig of sim/rig.hpp)");
  number("--zeta", o.zeta, "damping ratio of the simulated crane's (first) mode")->capture_default_str();
  o.shaper.add_to(app);
  o.shaper.add_rig_options_to(app);
  number("--noise", o.noise, "measurement noise std, mm")->capture_default_str();
  app.add_option("--seed", o.seed, "random seed of the measurement noise (a non-negative integer)")
      ->check(non_negative_integer)
      ->capture_default_str();
  number("--offset", o.offset,
         "add MM to every measurement (a mounting offset) and declare the offset unknown to the estimator");
  number("--outliers", o.outliers, "fraction of samples to which a +-20 mm glitch is added, in [0, 1]")
      ->capture_default_str();
  app.add_option("--plant", o.plant,
                 "simulated crane model: linear (eq. 15), pendulum (nonlinear), double (hook and payload, the rig "
                 "of sim/rig.hpp), single (the rig's single pendulum)")
      ->check(CLI::IsMember({"linear", "pendulum", "double", "single"}))
      ->capture_default_str();
  number("--initial-swing", o.initial_swing, "first-mode swing amplitude at the start, mm (rig plants)")
      ->capture_default_str();
  number("--swing-phase", o.swing_phase, "its phase at the start, rad (0: the payload at +amplitude)")
      ->capture_default_str();
  app.add_option("--rig-damping", o.rig_damping,
                 "where the simulated rig's damping acts (--zeta its first-mode ratio): absolute (air drag) or "
                 "relative (friction on the swing)")
      ->check(CLI::IsMember({"absolute", "relative"}))
      ->capture_default_str();
  number("--frame-drop", o.frame_drop, "probability that a camera frame is lost, in [0, 1)")->capture_default_str();
  number("--jitter", o.jitter, "camera time stamps off by up to +-S seconds (uniform)")->capture_default_str();
  app.add_option("--encoder", o.encoder,
                 "feed the shaper the simulated trolley position (default: on for double and single, off otherwise)")
      ->check(CLI::IsMember({"on", "off"}));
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
  number("--travel-min", o.travel_min,
         "hardware modes (--stepper PATH, --dry-run): the lowest trolley position allowed, mm from where it stands "
         "at the start; the start, the target and the whole profile must lie within the limits");
  number("--travel-max", o.travel_max, "hardware modes: the highest trolley position allowed, mm from the start");
  number("--wire-error", o.wire_error,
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
                 "replay a recorded log (the CSV of --log: t_s, measured_mm, trolley_mm): identify and design again "
                 "with the shaper's flags, the offset unknown; no crane is simulated")
      ->check(non_empty);
  app.add_flag("--json", o.json, "print one JSON object instead of the report");
  if (const auto code = swayless::examples::parse_command_line(app, argc, argv, "crane_driver")) return *code;
  try {
    check_modes(o, app);
    if (video_camera(o) || o.camera == "realsense") {
#if defined(SWAYLESS_CRANE_DRIVER_REALSENSE) && defined(SWAYLESS_CRANE_DRIVER_SERIAL)
      const nlohmann::json j = video_camera(o) ? run_video(o) : run_realsense(o);
#else
      const nlohmann::json j = run_video(o);  // check_modes refused realsense
#endif
      if (o.json)
        std::cout << j.dump(2) << "\n";
      else
        print_open_run(j);
      const bool stopped =
          j["host"].is_object() && j["host"]["mode"] == "serial" && !j["host"]["completed"].get<bool>();
      return j["shaper"]["fault"].get<std::string>() == "none" && !stopped ? 0 : exit_shaper_fault;
    }
    if (o.input) {
      const nlohmann::json j = replay(o);
      if (o.json)
        std::cout << j.dump(2) << "\n";
      else
        print_replay(j);
      return j["shaper"]["fault"].get<std::string>() == "none" ? 0 : exit_shaper_fault;
    }
    // The plants, the shaper and the simulation check every value and name it.
    using namespace swayless;
    const double default_wn =
        rig_plant(o) ? RigLinearisation<double>(RigParameters<double>{}).natural_frequency(0) : paper_wn;
    const double wn = o.wn.value_or(default_wn);
    nlohmann::json j;
    if (rig_plant(o)) {
      validate::positive("crane_driver", "natural frequency wn", wn);
      const RigParameters<double> p = rig_parameters(o, wn);
      const ShaperConfig<double> config = o.shaper.config();
      RigPlant<double> plant(p, config.drive_acceleration.value_or(0.0));
      if (o.initial_swing > 0) plant.swing(o.initial_swing, o.swing_phase, 0);
      const RigLinearisation<double>& lin = plant.rig().linearisation();
      PlantInfo info;
      info.wn = std::hypot(lin.decay_rate(0), lin.damped_frequency(0));
      info.zeta = lin.damping_ratio(0);
      info.wn_undamped = lin.natural_frequency(0);
      info.requested_wn = wn;
      if (lin.mode_count() > 1) {
        info.second_wn = std::hypot(lin.decay_rate(1), lin.damped_frequency(1));
        info.second_zeta = lin.damping_ratio(1);
        info.participation = lin.participation(0);
      }
      j = run(plant, o, info);
    } else if (o.plant == "pendulum") {
      // The RK4 sub-steps resolve the period (the default 1 ms unless wn is fast).
      const double max_step = std::min(1e-3, 2 * pi<double> / wn / 64);
      const PendulumPlant<double> plant(wn, o.zeta, 9806.65, max_step);
      j = run(plant, o, PlantInfo{wn, o.zeta, wn, wn, std::nullopt, std::nullopt});
    } else {
      const LinearModePlant<double> plant(wn, o.zeta);
      j = run(plant, o, PlantInfo{wn, o.zeta, wn, wn, std::nullopt, std::nullopt});
    }
    const bool serial = j.contains("host") && j["host"]["mode"] == "serial";
    if (o.json)
      std::cout << j.dump(2) << "\n";
    else if (serial)
      print_open_run(j);
    else
      print_human(j);
    if (serial)
      return j["shaper"]["fault"].get<std::string>() == "none" && j["host"]["completed"].get<bool>()
                 ? 0
                 : exit_shaper_fault;
    const bool stopped = !j["chain"].is_null() && !j["chain"]["completed"].get<bool>();
    return j["shaper"]["fault"].get<std::string>() == "none" && !stopped ? 0 : exit_shaper_fault;
  } catch (const std::invalid_argument& e) {
    fail(swayless::examples::flag_message(e.what(), simulation_flag_names));
  } catch (const std::exception& e) {
    std::cerr << "crane_driver: internal error: " << e.what() << "\n";
    return exit_internal_error;
  }
}
