// crane_driver — one rest-to-rest maneuver with real-time identification and
// shaping (the paper's Algorithm 1), by default on a simulated crane with the
// paper's rig, compared with the same move as an unshaped pulse.
//
//   crane_driver                       # human-readable report
//   crane_driver --json                # one JSON object on stdout
//   crane_driver --plant pendulum --noise 0.5 --seed 3
//
// Units: mm, s, rad/s. Invalid flags or an infeasible request: a one-line error
// naming the value on stderr, exit code 2.

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <swayless/swayless.hpp>
#include <vector>

namespace {

struct Options {
  double wn = 4.273;  // rad/s, the paper's rig (L = 0.53 m)
  double zeta = 0.01;
  double K = 0.25;
  double v_max = 240;            // mm/s
  double distance = 600;         // mm
  double rate = 300;             // Hz
  double noise = 0;              // mm
  std::optional<double> offset;  // mm, unknown to the estimator
  double outliers = 0;           // fraction of samples with a +-20 mm glitch
  std::string estimator = "refined";
  std::uint64_t seed = 1;
  std::vector<double> window{0.35, 0.6};
  std::optional<double> assume_zeta;
  std::string plant = "linear";
  bool json = false;
};

[[noreturn]] void fail(const std::string& message) {
  std::cerr << "crane_driver: error: " << message << "\n";
  std::exit(2);
}

template <typename Plant>
nlohmann::json run(const Plant& plant, const Options& o) {
  using namespace swayless;
  ShaperConfig<double> config;
  config.K = o.K;
  config.v_max = o.v_max;
  config.distance = o.distance;
  config.window_start = o.window[0];
  config.window_end = o.window[1];
  config.known_damping = o.assume_zeta;
  config.estimator = o.estimator == "pointwise" ? EstimatorKind::pointwise : EstimatorKind::refined;
  config.offset_known = !o.offset.has_value();
  ManeuverOptions<double> mo;
  mo.rate = o.rate;
  mo.noise = o.noise;
  mo.seed = o.seed;
  mo.offset = o.offset.value_or(0.0);
  mo.outlier_fraction = o.outliers;
  const ManeuverResult<double> r = simulate_maneuver(plant, config, mo);
  const double pulse_residual = residual_amplitude(plant, pulse(o.distance, o.v_max));

  nlohmann::json j;
  j["plant"] = {{"model", o.plant}, {"wn", o.wn}, {"zeta", o.zeta}};
  const auto& e = r.lock.estimate;
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  j["estimate"] = {
      {"wn", num(e.wn)},       {"zeta", num(e.zeta)},           {"cond", num(e.condition)},
      {"t_lock", r.lock.time}, {"status", to_string(e.status)}, {"damping_assumed", o.assume_zeta.has_value()}};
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
  j["shaper"] = {{"phase", to_string(r.phase)},
                 {"fault", r.lock.fault == ShaperFault::none ? "none" : to_string(r.lock.fault)},
                 {"extra_periods", r.lock.extra_periods}};
  if (r.lock.fault == ShaperFault::none) {
    j["filter"] = {{"K", r.lock.filter.K}, {"T", r.lock.filter.T}, {"A1", r.lock.filter.A1}, {"A2", r.lock.filter.A2}};
    j["profile"] = {{"switch_times", r.switch_times}, {"velocities", r.velocities}};
    // What the stepper link would be sent (400 steps/rev, 40 mm/rev).
    const auto segments = to_step_segments(Profile<double>(r.switch_times, r.velocities));
    std::int64_t steps = 0;
    for (const auto& s : segments) steps += s.steps;
    j["stepper"] = {{"total_steps", steps},
                    {"final_position", static_cast<double>(steps) / StepperGeometry{}.steps_per_unit()}};
  } else {
    j["filter"] = nullptr;
    j["profile"] = nullptr;
  }
  j["closed_form_filter"] = nullptr;
  const TdfDesign<double> exact = try_design_tdf(o.wn, o.zeta, o.K);
  if (exact.ok()) j["closed_form_filter"] = {{"T", exact.filter.T}, {"A1", exact.filter.A1}};
  j["samples"] = {{"rate", o.rate},
                  {"noise", o.noise},
                  {"seed", o.seed},
                  {"offset", o.offset ? nlohmann::json(*o.offset) : nlohmann::json(nullptr)},
                  {"outliers", o.outliers}};
  j["final_position"] = r.final_trolley_position;
  j["final_payload_position"] = r.final_payload_position;
  j["move_time"] = r.end_time;
  j["residual_amplitude"] = r.residual_amplitude;
  j["pulse_residual_amplitude"] = pulse_residual;
  j["reduction_percent"] = 100.0 * (1.0 - r.residual_amplitude / pulse_residual);
  return j;
}

// Three significant digits, scientific when tiny (noise-free runs give std ~1e-15).
std::string short_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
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
      << (e["damping_assumed"].get<bool>() ? " (assumed)" : "") << ", cond(B) = " << e["cond"].get<double>() << " ["
      << e["estimator"].get<std::string>() << "]\n";
  if (!e["wn_std"].is_null())
    s << "  uncertainty: std(wn) = " << short_number(e["wn_std"].get<double>())
      << " rad/s, std(zeta) = " << short_number(e["zeta_std"].get<double>())
      << ", noise = " << short_number(e["noise_std"].get<double>())
      << " mm, outliers rejected: " << e["outliers_rejected"].get<int>()
      << (e["damping_clamped"].get<bool>() ? ", fitted zeta < 0 projected to 0" : "") << "\n";
  const auto& sh = j["shaper"];
  if (sh["fault"].get<std::string>() != "none") {
    s << "SHAPER FAULT: " << sh["fault"].get<std::string>() << " — the trolley was stopped at "
      << j["final_position"].get<double>() << " mm\n";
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
  std::cout << s.str();
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{
      "swayless crane driver: identify the swing mode during the first step, then shape the rest of the "
      "move (simulated crane; units mm, s, rad/s)"};
  app.add_option("--wn", o.wn, "natural frequency of the simulated crane, rad/s")->capture_default_str();
  app.add_option("--zeta", o.zeta, "damping ratio of the simulated crane")->capture_default_str();
  app.add_option("--K", o.K, "first-step gain K of the filter, in (0, 1]")->capture_default_str();
  app.add_option("--v-max", o.v_max, "maximum trolley speed, mm/s")->capture_default_str();
  app.add_option("--distance", o.distance, "move length, mm (negative: backwards)")->capture_default_str();
  app.add_option("--rate", o.rate, "measurement rate, Hz")->capture_default_str();
  app.add_option("--noise", o.noise, "measurement noise std, mm")->capture_default_str();
  app.add_option("--seed", o.seed, "random seed of the measurement noise")->capture_default_str();
  app.add_option("--offset", o.offset,
                 "add MM to every measurement (a mounting offset) and declare the offset unknown to the estimator");
  app.add_option("--outliers", o.outliers, "fraction of samples replaced by +-20 mm glitches, in [0, 1]")
      ->capture_default_str();
  app.add_option("--estimator", o.estimator,
                 "refined: least-squares fit at lock (default); pointwise: the paper's eq. 21 solve at lock")
      ->check(CLI::IsMember({"pointwise", "refined"}))
      ->capture_default_str();
  app.add_option("--window", o.window, "identification window LO,HI in s")
      ->delimiter(',')
      ->expected(2)
      ->capture_default_str();
  app.add_option("--assume-zeta", o.assume_zeta, "known damping ratio: estimate wn alone");
  app.add_option("--plant", o.plant, "simulated crane model")
      ->check(CLI::IsMember({"linear", "pendulum"}))
      ->capture_default_str();
  app.add_flag("--json", o.json, "print one JSON object instead of the report");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::string what = e.what();
    fail(what);
  }
  try {
    // Feasibility that the library cannot check before identification.
    if (!(o.rate > 0) || !std::isfinite(o.rate)) fail("--rate must be positive, got " + std::to_string(o.rate));
    if (!(o.noise >= 0) || !std::isfinite(o.noise)) fail("--noise must be >= 0, got " + std::to_string(o.noise));
    if (!(o.outliers >= 0 && o.outliers <= 1)) fail("--outliers must be in [0, 1], got " + std::to_string(o.outliers));
    if (o.offset && !std::isfinite(*o.offset)) fail("--offset must be finite");
    if (!(o.K > 0) || o.K > 1) fail("--K must be in (0, 1], got " + std::to_string(o.K));
    // The closed-form filter of the true plant must fit the move (t_f > 2T).
    const auto exact = swayless::design_tdf(o.wn, o.zeta, o.K);
    const double tf = std::abs(o.distance) / o.v_max;
    if (std::isfinite(tf) && !(tf > exact.duration()))
      fail("infeasible move: t_f = |distance| / v_max = " + std::to_string(tf) + " s must exceed 2T = " +
           std::to_string(exact.duration()) + " s of the plant (wn = " + std::to_string(o.wn) + ")");
    nlohmann::json j = o.plant == "pendulum" ? run(swayless::PendulumPlant<double>(o.wn, o.zeta), o)
                                             : run(swayless::LinearModePlant<double>(o.wn, o.zeta), o);
    if (o.json)
      std::cout << j.dump(2) << "\n";
    else
      print_human(j);
    return j["shaper"]["fault"].get<std::string>() == "none" ? 0 : 3;
  } catch (const std::invalid_argument& e) {
    fail(e.what());
  }
}
