// crane_driver — one rest-to-rest maneuver with real-time identification and
// shaping (the paper's Algorithm 1), by default on a simulated crane with the
// paper's rig, compared with the same move as an unshaped pulse.
//
//   crane_driver                       # human-readable report
//   crane_driver --json                # one JSON object on stdout
//   crane_driver --plant pendulum --noise 0.5 --seed 3
//   crane_driver --plant double --drive-accel 800 --initial-swing 6 --pre-roll 0.5 --initial-state detect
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
// Exit codes:
//   0  the maneuver ran and the shaped move finished (also --help)
//   1  internal error: an exception the driver does not expect (a bug), one
//      line on stderr
//   2  bad input: an invalid flag value or an infeasible or unsimulable request;
//      one line on stderr naming the flag and the value (after a deprecation
//      warning if an old flag name was used), nothing on stdout
//   3  the shaper faulted at run time (e.g. the estimate was too uncertain): the
//      report (or JSON, shaper.fault = the fault's identifier) on stdout says
//      why; the simulated trolley stopped where it was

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
#include <tuple>
#include <utility>
#include <vector>

#include "common/cli.hpp"
#include "common/shaper_options.hpp"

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
};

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

/// The simulated crane's first mode as the shaper models it (ωn = |λ|, ζ) and,
/// for the rig, its second mode.
struct PlantInfo {
  double wn = 0, zeta = 0;
  double wn_undamped = 0;   ///< the rig's undamped ω1 (= wn for linear and pendulum)
  double requested_wn = 0;  ///< --wn (or its default), as the messages name it
  std::optional<double> second_wn, second_zeta;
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
  DrivenModeTruth<double> truth;
  truth.wn = info.wn;
  truth.zeta = info.zeta;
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
  const ManeuverResult<double> r = simulate_maneuver(plant, config, mo);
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
  if (r.lock.fault == ShaperFault::none && !r.switch_times.empty()) {
    j["filter"] = {{"K", r.lock.filter.K}, {"T", r.lock.filter.T}, {"A1", r.lock.filter.A1}, {"A2", r.lock.filter.A2}};
    j["profile"] = {{"switch_times", r.switch_times}, {"velocities", r.velocities}};
    // What the stepper link would be sent (400 steps/rev, 40 mm/rev): the
    // schedule from the start (the pre-roll at 0), ramped as the drive executes it.
    std::vector<StepSegment> segments;
    if (config.pre_roll > 0 || ramp_time > 0) {
      std::vector<double> times, levels;
      if (config.pre_roll > 0) {
        times.push_back(config.pre_roll);
        levels.push_back(0.0);
      }
      times.insert(times.end(), r.switch_times.begin(), r.switch_times.end());
      levels.insert(levels.end(), r.velocities.begin(), r.velocities.end());
      Profile<double> schedule(times, levels);
      segments = ramp_time > 0 ? to_step_segments(RampedProfile<double>(schedule, ramp_time, first_ramp_time))
                               : to_step_segments(schedule);
    } else {
      segments = to_step_segments(Profile<double>(r.switch_times, r.velocities));
    }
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
    s << "\nprofile:   switch time [s]   velocity [mm/s]\n";
    const auto& pr = j["profile"];
    for (std::size_t i = 0; i < pr["switch_times"].size(); ++i) {
      char line[96];
      std::snprintf(line, sizeof line, "           %10.4f        %9.3f\n", pr["switch_times"][i].get<double>(),
                    pr["velocities"][i].get<double>());
      s << line;
    }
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
  return with_first_mode_damping(p, o.zeta, o.rig_damping == "relative" ? RigDamping::relative : RigDamping::absolute);
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{
      "swayless crane driver: identify the swing mode during the first step, then shape the rest of the "
      "move (simulated crane; units mm, s, rad/s). Exit codes: 0 ok, 1 internal error, 2 bad input, "
      "3 shaper fault."};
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
  app.add_flag("--json", o.json, "print one JSON object instead of the report");
  if (const auto code = swayless::examples::parse_command_line(app, argc, argv, "crane_driver")) return *code;
  try {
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
    if (o.json)
      std::cout << j.dump(2) << "\n";
    else
      print_human(j);
    return j["shaper"]["fault"].get<std::string>() == "none" ? 0 : exit_shaper_fault;
  } catch (const std::invalid_argument& e) {
    fail(swayless::examples::flag_message(e.what(), simulation_flag_names));
  } catch (const std::exception& e) {
    std::cerr << "crane_driver: internal error: " << e.what() << "\n";
    return exit_internal_error;
  }
}
