/// @file crane_driver/report_json.cpp
/// crane_driver's JSON report (report_json.hpp).

#include "crane_driver/report_json.hpp"

#include <cmath>
#include <cstdint>
#include <swayless/swayless.hpp>

#include "crane_driver/hardware.hpp"

namespace crane_driver {
namespace {

/// The simulated crane: --plant, its modes, the rig's damping and initial swing.
nlohmann::json plant_json(const Options& o, const PlantInfo& info) {
  nlohmann::json jp = {{"model", o.plant}, {"wn", info.wn}, {"zeta", info.zeta}};
  jp["wn_undamped"] = info.wn_undamped;
  jp["second_mode"] =
      info.second_wn ? nlohmann::json{{"wn", *info.second_wn}, {"zeta", *info.second_zeta}} : nlohmann::json(nullptr);
  jp["rig_damping"] = o.rig_damping;
  jp["initial_swing"] = o.initial_swing;
  jp["swing_phase"] = o.swing_phase;
  return jp;
}

/// The driven-mode fit's second mode (--second-mode), fitted or not.
nlohmann::json second_mode_json(const swayless::LockInfo<double>& lk, const swayless::ShaperConfig<double>& config,
                                const PlantInfo& info) {
  using namespace swayless;
  const auto& id = lk.identified;
  return {{"setting", to_string(config.second_mode)},
          {"share", to_string(config.second_mode_share)},
          {"share_from_frequencies", lk.driven_model && id.share_from_frequencies},
          {"fitted", lk.driven_model && id.second_mode},
          {"wn", id.second_mode ? num(id.second_wn) : nlohmann::json(nullptr)},
          {"wn_std", id.second_mode ? num(id.second_wn_std) : nlohmann::json(nullptr)},
          {"first_mode_share", num(id.first_mode_share)},
          {"first_mode_share_std", num(id.first_mode_share_std)},
          {"true_first_mode_share", info.first_mode_share},
          {"statistic", num(id.second_mode_statistic)},
          {"p_value", num(id.second_mode_p_value)}};
}

/// The estimate at the lock, its standard deviations, the fit as computed, its error
/// against the true mode and its bounds.
nlohmann::json estimate_json(const Options& o, const PlantInfo& info, const swayless::ShaperConfig<double>& config,
                             const swayless::LockInfo<double>& lk, double crlb) {
  using namespace swayless;
  const auto& e = lk.estimate;
  nlohmann::json je = {
      {"wn", num(e.wn)},   {"zeta", num(e.zeta)},           {"condition", num(e.condition)},
      {"t_lock", lk.time}, {"status", to_string(e.status)}, {"damping_known", config.known_damping.has_value()}};
  const auto& rf = lk.refined;
  je["estimator"] = to_string(lk.used);
  je["fallback_to_pointwise"] = lk.used_fallback;
  je["damping_clamped"] = lk.damping_clamped;
  // Standard deviations from the refined fit (null for the pointwise estimator).
  const bool refined = lk.used == EstimatorKind::refined;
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
  je["second_mode"] = second_mode_json(lk, config, info);
  // β held at the midpoint (not declared): ∂ω̂/∂β and the bias bound in wn_std (identify.hpp)
  const auto& id = lk.identified;
  je["damping_bias"] = {
      {"sensitivity", lk.driven_model ? num(id.wn_input_damping_sensitivity) : nlohmann::json(nullptr)},
      {"bound", lk.driven_model ? num(id.damping_bias_bound) : nlohmann::json(nullptr)},
      {"unwidened_wn_std", lk.driven_model ? num(id.unclamped_wn_std) : nlohmann::json(nullptr)}};
  je["crlb_wn_std"] = num(crlb);
  je["crlb_wn_percent"] = num(100.0 * crlb / info.wn);
  return je;
}

/// The shaper's phase and fault at the end, and its real-rig settings.
nlohmann::json shaper_json(const swayless::ManeuverResult<double>& r, const swayless::ShaperConfig<double>& config) {
  using namespace swayless;
  nlohmann::json js = {{"phase", to_string(r.phase)},
                       {"fault", to_string(r.lock.fault)},
                       {"fault_message", r.lock.fault == ShaperFault::ok ? "" : describe(r.lock.fault)},
                       {"extra_periods", r.lock.extra_periods}};
  js["damping"] = to_string(config.damping);
  js["damping_fit"] = to_string(config.damping_fit);
  js["pre_roll"] = config.pre_roll;
  js["initial_state"] = to_string(config.initial_state);
  js["command_latency"] = config.command_latency;
  js["latency_fit"] = to_string(config.latency_fit);
  js["latency"] = config.latency;
  js["lock_timing"] = to_string(config.lock_timing);
  js["target_residual"] = config.target_residual;
  js["late_lock"] = to_string(config.late_lock);
  js["offset_known"] = config.offset_known;
  return js;
}

/// filter, profile and stepper (what the stepper link would be sent) of a run with a
/// schedule; filter and profile null without one.
void add_schedule(nlohmann::json& j, const swayless::ManeuverResult<double>& r,
                  const swayless::ShaperConfig<double>& config) {
  using namespace swayless;
  if (r.lock.fault == ShaperFault::ok && !r.switch_times.empty()) {
    const double ramp_time = RealTimeShaper<double>(config).ramp_time();
    const double first_ramp_time = RealTimeShaper<double>(config).first_ramp_time();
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
}

/// The simulated camera: its rate, noise, seed, offset, glitches, lost frames, the encoder.
nlohmann::json samples_json(const Options& o, const swayless::ManeuverOptions<double>& mo,
                            const swayless::ManeuverResult<double>& r) {
  nlohmann::json jm = {{"sample_rate", mo.sample_rate},
                       {"noise", o.noise},
                       {"seed", o.seed},
                       {"offset", o.offset ? nlohmann::json(*o.offset) : nlohmann::json(nullptr)},
                       {"outliers", o.outliers}};
  jm["frame_drop"] = o.frame_drop;
  jm["jitter"] = o.timestamp_jitter;
  jm["drive_latency"] = o.drive_latency;
  jm["quantisation"] = o.quantisation;
  jm["dropped_frames"] = r.dropped_frames;
  jm["encoder"] = mo.encoder;
  return jm;
}

/// Where the move ended, how the drive and the commands went, and the residual swing
/// against the unshaped pulse's, overall and per mode.
void add_outcome(nlohmann::json& j, const swayless::ManeuverResult<double>& r,
                 const swayless::ShaperConfig<double>& config, const PulseResidual& pulse) {
  using namespace swayless;
  const double ramp_time = RealTimeShaper<double>(config).ramp_time();
  j["final_position"] = r.final_trolley_position;
  j["final_payload_position"] = r.final_payload_position;
  j["move_time"] = r.end_time;
  j["residual_amplitude"] = r.residual_amplitude;
  j["pulse_residual_amplitude"] = pulse.amplitude;
  j["reduction_percent"] = reduction(r.residual_amplitude, pulse.amplitude);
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
                   {"pulse_amplitude_mm", pulse.amplitude},
                   {"pulse_first_mode_mm", num(pulse.first)},
                   {"pulse_second_mode_mm", num(pulse.second)},
                   {"first_mode_reduction_percent", num(reduction(r.mode_residual[0], pulse.first))},
                   {"second_mode_reduction_percent", num(reduction(r.mode_residual[1], pulse.second))}};
}

}  // namespace

nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

double reduction(double shaped, double pulse) { return 100.0 * (1.0 - shaped / pulse); }

swayless::Profile<double> executed_staircase(const swayless::ManeuverResult<double>& r,
                                             const swayless::ShaperConfig<double>& config) {
  std::vector<double> times, levels;
  const double step = step_start(r, config);
  if (step > 0) {
    times.push_back(step);
    levels.push_back(0.0);
  }
  times.insert(times.end(), r.switch_times.begin(), r.switch_times.end());
  levels.insert(levels.end(), r.velocities.begin(), r.velocities.end());
  return swayless::Profile<double>(times, levels);
}

nlohmann::json maneuver_json(const Options& o, const PlantInfo& info, const swayless::ShaperConfig<double>& config,
                             const swayless::ManeuverOptions<double>& mo, const swayless::ManeuverResult<double>& r,
                             const PulseResidual& pulse, double crlb) {
  using namespace swayless;
  nlohmann::json j;
  j["plant"] = plant_json(o, info);
  j["estimate"] = estimate_json(o, info, config, r.lock, crlb);
  j["shaper"] = shaper_json(r, config);
  add_schedule(j, r, config);
  j["closed_form_filter"] = nullptr;
  const TdfDesign<double> exact = try_design_tdf(info.wn, info.zeta, config.K);
  if (exact.ok()) j["closed_form_filter"] = {{"T", exact.filter.T}, {"A1", exact.filter.A1}};
  j["samples"] = samples_json(o, mo, r);
  add_outcome(j, r, config, pulse);
  return j;
}

nlohmann::json lock_json(const swayless::LockInfo<double>& lk) {
  using namespace swayless;
  nlohmann::json jl = {{"driven_model", lk.driven_model},     {"swing_estimated", lk.swing_estimated},
                       {"initial_swing", lk.initial_swing},   {"swing_cancelled", lk.swing_cancelled},
                       {"residual_swing", lk.residual_swing}, {"identified", nullptr}};
  // what the shaper decided, and when
  jl["reason"] = to_string(lk.reason);
  jl["time"] = lk.time;
  jl["step_time"] = lk.step_time;
  jl["elapsed"] = lk.elapsed;
  jl["listened"] = lk.listened;
  jl["trials"] = lk.trials;
  jl["predicted_residual"] = num(lk.predicted_residual);
  jl["non_oscillatory"] = lk.non_oscillatory;
  jl["damping_estimated"] = lk.driven_model && lk.identified.input_damping_estimated;
  jl["input_damping_fraction"] = lk.driven_model ? num(lk.identified.input_damping_fraction) : nullptr;
  jl["modes"] = lk.driven_model && lk.identified.second_mode ? 2 : 1;
  jl["latency"] = lk.driven_model ? num(lk.identified.latency) : nullptr;
  jl["latency_std"] = lk.driven_model ? num(lk.identified.latency_std) : nullptr;
  jl["latency_estimated"] = lk.driven_model && lk.identified.latency_estimated;
  if (lk.driven_model) {
    const IdentifyResult<double>& id = lk.identified;
    jl["identified"] = {{"status", to_string(id.status)},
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
  return jl;
}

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
                   {"damping_known", config.known_damping.has_value()},
                   {"wn_std", refined ? num(lk.refined.wn_std) : nlohmann::json(nullptr)},
                   {"zeta_std", refined ? num(lk.refined.zeta_std) : nlohmann::json(nullptr)},
                   {"noise_std", refined ? num(lk.refined.noise_std) : nlohmann::json(nullptr)},
                   {"offset", refined ? num(lk.refined.offset) : nlohmann::json(nullptr)},
                   {"samples_used", refined ? lk.refined.samples : 0}};
  j["lock"] = {
      {"locked", lk.locked}, {"time", lk.time}, {"driven_model", lk.driven_model}, {"extra_periods", lk.extra_periods}};
  j["shaper"] = {{"phase", to_string(phase)},
                 {"fault", to_string(lk.fault)},
                 {"fault_message", lk.fault == ShaperFault::ok ? "" : describe(lk.fault)},
                 {"pre_roll", config.pre_roll},
                 {"command_latency", config.command_latency}};
  j["filter"] = nullptr;
  j["profile"] = nullptr;
  j["schedule"] = nullptr;
  if (lk.fault == ShaperFault::ok && !switch_times.empty()) {
    j["filter"] = {{"K", lk.filter.K}, {"T", lk.filter.T}, {"A1", lk.filter.A1}, {"A2", lk.filter.A2}};
    j["profile"] = {{"switch_times", switch_times}, {"velocities", velocities}};
    const Profile<double> from_step =
        examples::schedule_from_step(switch_times, velocities, lk.step_time > 0 ? lk.step_time : config.pre_roll);
    std::int64_t steps = 0;
    for (const auto& s : to_step_segments(from_step)) steps += s.steps;
    j["schedule"] = {{"switch_times_from_step", from_step.switch_times()},
                     {"velocities", from_step.velocities()},
                     {"total_steps", steps},
                     {"final_position", static_cast<double>(steps) / StepperGeometry{}.steps_per_unit()}};
  }
  return j;
}

nlohmann::json replay_json(const std::string& path, std::size_t rows, const swayless::RealTimeShaper<double>& shaper) {
  using namespace swayless;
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
                   {"driven_model", lk.driven_model},
                   {"latency", num(lk.identified.latency)},
                   {"latency_estimated", lk.identified.latency_estimated},
                   {"second_mode", lk.identified.second_mode},
                   {"second_decay_free", lk.identified.second_decay_free},
                   {"second_wn", num(lk.identified.second_wn)},
                   // does the lock's model explain the log? (IdentifyResult::residual_white())
                   {"residual_white", lk.identified.residual_white()},
                   {"residual_whiteness_p_value", num(lk.identified.residual_whiteness_p_value)}};
  j["shaper"] = {{"phase", to_string(shaper.phase())},
                 {"fault", to_string(lk.fault)},
                 {"fault_message", lk.fault == ShaperFault::ok ? "" : describe(lk.fault)}};
  j["filter"] = nullptr;
  j["profile"] = nullptr;
  if (lk.fault == ShaperFault::ok) {
    j["filter"] = {{"K", lk.filter.K}, {"T", lk.filter.T}, {"A1", lk.filter.A1}, {"A2", lk.filter.A2}};
    j["profile"] = {{"switch_times", std::vector<double>(shaper.switch_times().begin(), shaper.switch_times().end())},
                    {"velocities", std::vector<double>(shaper.velocities().begin(), shaper.velocities().end())}};
  }
  return j;
}

}  // namespace crane_driver
