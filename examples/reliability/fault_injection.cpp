// fault_injection — a Monte-Carlo of whole maneuvers with the faults a real rig
// has, checking the shaper's safety contract (docs/reliability.md) on every
// command and the way every move ends.
//
//   fault_injection                  # 10 000 maneuvers (about a minute)
//   fault_injection --runs 400       # the short run of the test suite
//   fault_injection --json           # one JSON object on stdout
//   fault_injection --sample-rate 100  # a slower camera (--rate is an alias)
//
// Each maneuver draws a plant (linear eq. 15 mode or the nonlinear pendulum,
// wn 2-10 rad/s, zeta 0-0.1), a move (800-2000 mm, either direction), the
// shaper's Scalar (float or double) and its faults: white noise (0-1 mm),
// glitches (0-2 % of the samples, +-20 mm), 5 % dropped frames, marker-loss
// bursts (up to 100 ms, 0.5 per second), timestamp jitter (a spread of 30 % of the frame
// interval, i.e. ±15 %), in a third of the runs total sensor loss from a random time on, and
// in a third (drawn apart: the other runs' draws are unchanged) a drive that executes every
// command 0-80 ms late, the camera then reading the swing relative to the trolley (plus the
// commanded position, as a host without an encoder adds it), and in an eighth (drawn the same
// way) the shaper fitting a fast transient as its second mode (second_mode_decay = free).
// The controller ticks at the frame rate and passes NaN for a frame it did not
// get; the drive follows the schedule's exact switch times once it is known (a
// stepper with its own timer) and holds the command between ticks before that.
//
// Counted as violations (exit code 1 if any): a non-finite command, a command
// outside [0, v_max] (forward) or [-v_max, 0] (backward), a non-zero command
// while faulted, a completed move more than one step (0.1 mm) from its target,
// a faulted move whose trolley did not stop, a stop later than the documented
// bound (sample_timeout + one frame after the last usable sample, or one frame
// after the latest lock for a lock-time fault: the adaptive lock's deadline, the
// library's default, or the window's end). Exit code 2: bad flags.

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <swayless/swayless.hpp>
#include <vector>

#include "common/cli.hpp"
#include "common/shaper_options.hpp"

namespace {

using namespace swayless;

struct Options {
  long runs = 10000;
  std::uint64_t seed = 1;
  double rate = 300;  // frames per second
  bool json = false;
};

struct Tally {
  long runs = 0, finished_shaped = 0, finished_fallback = 0, stopped = 0;
  long commands = 0, non_finite = 0, outside_range = 0, nonzero_when_faulted = 0;
  long off_target = 0, not_at_rest = 0, late_stop = 0;
  long runs_float = 0, runs_double = 0, runs_sensor_loss = 0, runs_drive_latency = 0, runs_transient_fit = 0;
  double worst_target_error = 0;  // mm, completed moves
  double worst_stop_latency = 0;  // s past the documented bound's start (last usable sample or window end)
  std::map<std::string, long> reasons;
  std::vector<double> reductions;  // % vs the unshaped pulse, completed shaped moves
  double worst_reduction = 1e300;
  nlohmann::json worst_case;
  long violations() const {
    return non_finite + outside_range + nonzero_when_faulted + off_target + not_at_rest + late_stop;
  }
};

struct Faults {
  double noise = 0, glitch_fraction = 0, drop_fraction = 0.05, burst_rate = 0.5, burst_max = 0.1, jitter = 0.3;
  double sensor_loss_at = -1;  // s; < 0: none
  double drive_latency = 0;    // s the drive executes every command late
  bool transient_fit = false;  // the shaper fits a fast transient (ShaperConfig::second_mode_decay = free)
};

// A copy of the plant's kind and parameters, from rest.
LinearModePlant<double> plant_from_rest(const LinearModePlant<double>& p) {
  return LinearModePlant<double>(p.wn(), p.zeta());
}
PendulumPlant<double> plant_from_rest(const PendulumPlant<double>& p) {
  return PendulumPlant<double>(p.wn(), p.zeta());
}

// One maneuver. The plant runs in double (the physical rig); the shaper in Scalar.
template <typename Scalar, typename Plant>
void run_one(Plant plant, double distance, const Faults& f, double rate, std::mt19937_64& rng, Tally& tally) {
  std::normal_distribution<double> gauss(0, 1);
  std::uniform_real_distribution<double> unit(0, 1);
  ShaperConfig<Scalar> config;
  config.K = Scalar(0.25);
  config.v_max = Scalar(240);
  config.distance = static_cast<Scalar>(distance);
  config.window_start = Scalar(0.35);
  config.window_end = Scalar(0.6);
  config.offset_known = true;
  if (f.transient_fit) config.second_mode_decay = SecondModeDecay::free;
  RealTimeShaper<Scalar> shaper(config);
  const double v_max = static_cast<double>(config.v_max), h = 1.0 / rate;
  const double timeout = static_cast<double>(shaper.config().sample_timeout);

  // Marker-loss bursts: a Poisson process of starts, lengths U(0, burst_max).
  std::vector<std::pair<double, double>> bursts;
  for (double t = 0;;) {
    t += -std::log(1 - unit(rng)) / f.burst_rate;
    if (t > 30) break;
    bursts.emplace_back(t, t + f.burst_max * unit(rng));
  }
  auto in_burst = [&](double t) {
    for (const auto& b : bursts)
      if (t >= b.first && t < b.second) return true;
    return false;
  };

  bool violated_now = false;
  auto check = [&](const ShaperCommand<Scalar>& c) {
    ++tally.commands;
    const double v = static_cast<double>(c.velocity);
    if (!std::isfinite(v)) {
      ++tally.non_finite;
      violated_now = true;
      return;
    }
    const bool in_range = distance > 0 ? (v >= 0 && v <= v_max) : (v <= 0 && v >= -v_max);
    if (!in_range) ++tally.outside_range, violated_now = true;
    if (c.phase == ShaperPhase::faulted && v != 0) ++tally.nonzero_when_faulted, violated_now = true;
  };

  double last_usable = 0, fault_time = -1, command = 0;
  const double t_end_limit = 60;
  // the drive executes every command f.drive_latency late: the commands it has not yet
  // executed, and the one it executes now
  const double late = f.drive_latency;
  std::vector<std::pair<double, double>> pending;
  double acting = 0;
  const auto advance_held = [&](double to) {
    std::size_t i = 0;
    for (; i < pending.size() && pending[i].first <= to; ++i) {
      if (pending[i].first > plant.time()) plant.advance(pending[i].first - plant.time(), acting);
      acting = pending[i].second;
    }
    pending.erase(pending.begin(), pending.begin() + static_cast<std::ptrdiff_t>(i));
    if (to > plant.time()) plant.advance(to - plant.time(), acting);
  };
  // after the lock: the schedule, each level from its own switch time (a level read at
  // (switch + late) - late could fall an ulp before the switch, on the old level)
  const auto advance_late = [&](double to) {
    while (plant.time() < to) {
      const double s = plant.time();
      double end = to;
      Scalar level_at = static_cast<Scalar>(s - late);
      for (const auto v : shaper.switch_times()) {
        const double executed = static_cast<double>(v) + late;
        if (executed <= s) {
          level_at = v;
        } else {
          end = std::min(end, executed);
          break;
        }
      }
      if (!(end > s)) break;
      plant.advance(end - s, static_cast<double>(shaper.velocity_at(level_at)));
    }
  };
  for (long k = 0;; ++k) {
    // frame k is captured at a jittered time with an exact time stamp
    const double t = k == 0 ? 0.0 : (static_cast<double>(k) + f.jitter * (unit(rng) - 0.5)) * h;
    if (k > 0) {
      const bool scheduled = shaper.phase() == ShaperPhase::shaping || shaper.phase() == ShaperPhase::finished;
      if (scheduled && late > 0)
        advance_late(t);
      else if (scheduled)
        advance_along(plant, t, shaper.switch_times(),
                      [&](double s) { return static_cast<double>(shaper.velocity_at(static_cast<Scalar>(s))); });
      else if (late > 0)
        advance_held(t);
      else
        plant.advance(t - plant.time(), command);
    }
    bool have = k == 0 || (unit(rng) >= f.drop_fraction && !in_burst(t));
    if (f.sensor_loss_at >= 0 && t >= f.sensor_loss_at) have = false;
    double x = (late > 0 ? plant.relative_position() +
                               static_cast<double>(shaper.commanded_trolley_position(static_cast<Scalar>(t)))
                         : plant.payload_position()) +
               f.noise * gauss(rng);
    if (unit(rng) < f.glitch_fraction) x += unit(rng) < 0.5 ? -20 : 20;
    if (!have) x = std::nan("");
    const ShaperCommand<Scalar> c = shaper.update(static_cast<Scalar>(t), static_cast<Scalar>(x));
    check(c);
    if (have && shaper.phase() != ShaperPhase::faulted) last_usable = t;
    command = static_cast<double>(c.velocity);
    if (late > 0) pending.emplace_back(t + late, command);
    if (c.phase == ShaperPhase::faulted) {
      fault_time = t;
      break;
    }
    if (c.phase == ShaperPhase::finished) {
      if (late > 0)
        advance_late(static_cast<double>(shaper.switch_times().back()) + late);
      else
        advance_along(plant, static_cast<double>(shaper.switch_times().back()), shaper.switch_times(),
                      [&](double s) { return static_cast<double>(shaper.velocity_at(static_cast<Scalar>(s))); });
      break;
    }
    if (t > t_end_limit) break;  // neither finished nor faulted: counted below as not at rest
  }
  ++tally.runs;
  const auto& lock = shaper.lock_info();
  if (shaper.phase() == ShaperPhase::finished) {
    (lock.used_fallback ? tally.finished_fallback : tally.finished_shaped)++;
    const double error = std::abs(plant.trolley_position() - distance);
    tally.worst_target_error = std::max(tally.worst_target_error, error);
    if (error > 0.1) ++tally.off_target;
    if (!lock.used_fallback) {
      const double pulse_residual = residual_amplitude(plant_from_rest(plant), pulse(distance, v_max));
      const double residual = observe_residual(plant, 0.0, 5e-4);
      const double reduction = 100.0 * (1.0 - residual / pulse_residual);
      tally.reductions.push_back(reduction);
      if (reduction < tally.worst_reduction) {
        tally.worst_reduction = reduction;
        tally.worst_case = {{"reduction_percent", reduction},
                            {"residual_mm", residual},
                            {"pulse_residual_mm", pulse_residual},
                            {"wn", plant.wn()},
                            {"zeta", plant.zeta()},
                            {"wn_estimate", static_cast<double>(lock.estimate.wn)},
                            {"zeta_estimate", static_cast<double>(lock.estimate.zeta)},
                            {"wn_std", static_cast<double>(lock.refined.wn_std)},
                            {"noise_mm", f.noise},
                            {"glitch_fraction", f.glitch_fraction},
                            {"outliers_rejected", lock.refined.outliers},
                            {"distance", distance},
                            {"scalar", sizeof(Scalar) == 4 ? "float" : "double"}};
      }
    }
  } else if (shaper.phase() == ShaperPhase::faulted) {
    ++tally.stopped;
    std::string reason = to_string(shaper.fault());
    if (shaper.fault() == ShaperFault::no_valid_estimate)  // say why: the fit's status
      reason += std::string(" (refined fit: ") + to_string(lock.refined.status) + ")";
    ++tally.reasons[reason];
    // at rest: the command is 0 from the fault on; one more tick must say so
    const auto c = shaper.update(static_cast<Scalar>(fault_time + h), Scalar(0));
    check(c);
    if (c.velocity != Scalar(0)) ++tally.not_at_rest;
    // stopped within the documented bound
    const ShaperFault fault = shaper.fault();
    // sample_timeout: at the first tick past last usable sample + timeout;
    // a lock-time fault: at the lock itself, which is the first usable sample at
    // or after window_end (no later than window_end + timeout, or it timed out)
    double latency = 0;
    if (fault == ShaperFault::sample_timeout) {
      latency = fault_time - (last_usable + timeout);
    } else if (lock.locked) {
      // the latest lock: the window's end, or the adaptive lock's deadline (lock_timing.hpp)
      const double step = static_cast<double>(lock.step_time);
      const double latest_lock = config.lock_timing == LockTiming::window
                                     ? step + static_cast<double>(config.window_end)
                                     : step + AdaptiveLock<double>::deadline_share *
                                                  (static_cast<double>(shaper.identification_deadline()) - step);
      latency = fault_time - static_cast<double>(lock.time);
      if (static_cast<double>(lock.time) > latest_lock + timeout + h * (1 + f.jitter))
        latency = static_cast<double>(lock.time) - latest_lock - timeout;
    }
    tally.worst_stop_latency = std::max(tally.worst_stop_latency, latency);
    if (latency > h * (1 + f.jitter)) ++tally.late_stop;
  } else {
    ++tally.not_at_rest;  // ran out of time while moving: a runaway
    ++tally.reasons["runaway"];
  }
  (void)violated_now;
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1));
  return v[i];
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"swayless fault injection: Monte-Carlo maneuvers with rig faults, checking the safety contract"};
  app.add_option("--runs", o.runs, "number of maneuvers")->check(CLI::Range(1L, 100000000L))->capture_default_str();
  app.add_option("--seed", o.seed, "random seed")->check(CLI::NonNegativeNumber)->capture_default_str();
  swayless::examples::add_sample_rate_option(app, o.rate, "camera frame rate, Hz")->check(CLI::Range(10.0, 10000.0));
  app.add_flag("--json", o.json, "print one JSON object");
  if (const auto code = swayless::examples::parse_command_line(app, argc, argv, "fault_injection")) return *code;

  Tally tally;
  std::uniform_real_distribution<double> unit(0, 1);
  for (long i = 0; i < o.runs; ++i) {
    // one generator per maneuver: a maneuver's draws do not depend on how long the
    // ones before it ran (so a change to the shaper changes only the runs it affects)
    std::seed_seq seq{o.seed, static_cast<std::uint64_t>(i)};
    std::mt19937_64 rng(seq);
    const double wn = 2 + 8 * unit(rng), zeta = 0.1 * unit(rng);
    const double distance = (unit(rng) < 0.5 ? -1 : 1) * (800 + 1200 * unit(rng));
    Faults f;
    f.noise = unit(rng);
    f.glitch_fraction = 0.02 * unit(rng);
    if (unit(rng) < 1.0 / 3) {
      f.sensor_loss_at = 5 * unit(rng);
      ++tally.runs_sensor_loss;
    }
    const bool use_float = unit(rng) < 0.5, pendulum = unit(rng) < 0.5;
    {  // the drive's latency, from a generator of its own (the draws above and in run_one unchanged)
      std::seed_seq late_seq{o.seed, static_cast<std::uint64_t>(i), std::uint64_t{0x1a7e}};
      std::mt19937_64 late_rng(late_seq);
      if (unit(late_rng) < 1.0 / 3) {
        f.drive_latency = 0.08 * unit(late_rng);
        ++tally.runs_drive_latency;
      }
      if (unit(late_rng) < 0.125) {
        f.transient_fit = true;
        ++tally.runs_transient_fit;
      }
    }
    (use_float ? tally.runs_float : tally.runs_double)++;
    if (pendulum) {
      if (use_float)
        run_one<float>(PendulumPlant<double>(wn, zeta), distance, f, o.rate, rng, tally);
      else
        run_one<double>(PendulumPlant<double>(wn, zeta), distance, f, o.rate, rng, tally);
    } else {
      if (use_float)
        run_one<float>(LinearModePlant<double>(wn, zeta), distance, f, o.rate, rng, tally);
      else
        run_one<double>(LinearModePlant<double>(wn, zeta), distance, f, o.rate, rng, tally);
    }
    if (!o.json && o.runs >= 2000 && (i + 1) % (o.runs / 10) == 0)
      std::cerr << "fault_injection: " << (i + 1) << " / " << o.runs << " maneuvers\n";
  }

  const double n = static_cast<double>(tally.runs);
  nlohmann::json j;
  j["runs"] = tally.runs;
  j["seed"] = o.seed;
  j["sample_rate"] = o.rate;
  j["runs_float"] = tally.runs_float;
  j["runs_double"] = tally.runs_double;
  j["runs_with_sensor_loss"] = tally.runs_sensor_loss;
  j["runs_with_drive_latency"] = tally.runs_drive_latency;
  j["runs_with_transient_fit"] = tally.runs_transient_fit;
  j["commands_checked"] = tally.commands;
  j["outcome"] = {{"completed_shaped", tally.finished_shaped},
                  {"completed_fallback", tally.finished_fallback},
                  {"stopped", tally.stopped},
                  {"completed_shaped_percent", 100.0 * static_cast<double>(tally.finished_shaped) / n},
                  {"completed_fallback_percent", 100.0 * static_cast<double>(tally.finished_fallback) / n},
                  {"stopped_percent", 100.0 * static_cast<double>(tally.stopped) / n}};
  j["stop_reasons"] = tally.reasons;
  j["violations"] = {{"non_finite_commands", tally.non_finite},
                     {"commands_outside_range", tally.outside_range},
                     {"nonzero_commands_when_faulted", tally.nonzero_when_faulted},
                     {"completed_off_target", tally.off_target},
                     {"not_at_rest", tally.not_at_rest},
                     {"late_stops", tally.late_stop},
                     {"total", tally.violations()}};
  j["worst_target_error_mm"] = tally.worst_target_error;
  j["worst_stop_latency_s"] = tally.worst_stop_latency;
  j["reduction_percent"] = {{"median", percentile(tally.reductions, 0.5)},
                            {"p10", percentile(tally.reductions, 0.1)},
                            {"p1", percentile(tally.reductions, 0.01)},
                            {"worst", percentile(tally.reductions, 0.0)}};
  j["worst_reduction_case"] = tally.worst_case;
  if (o.json) {
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << "fault injection: " << tally.runs << " maneuvers (" << tally.runs_float << " float, "
              << tally.runs_double << " double; " << tally.runs_sensor_loss << " with total sensor loss, "
              << tally.runs_drive_latency << " with a late drive), " << tally.commands << " commands checked\n";
    std::cout << "  completed shaped:      " << tally.finished_shaped
              << "\n  completed on fallback: " << tally.finished_fallback
              << "\n  stopped:               " << tally.stopped << "\n";
    for (const auto& [reason, count] : tally.reasons) std::cout << "    " << reason << ": " << count << "\n";
    std::cout << "  violations: " << tally.violations() << " (non-finite " << tally.non_finite << ", out of range "
              << tally.outside_range << ", non-zero when faulted " << tally.nonzero_when_faulted << ", off target "
              << tally.off_target << ", not at rest " << tally.not_at_rest << ", late stops " << tally.late_stop
              << ")\n";
    std::cout << "  worst target error " << tally.worst_target_error << " mm; worst stop latency past the bound "
              << tally.worst_stop_latency << " s\n";
    std::cout << "  residual reduction vs the unshaped pulse (completed shaped): median "
              << percentile(tally.reductions, 0.5) << " %, p10 " << percentile(tally.reductions, 0.1) << " %, p1 "
              << percentile(tally.reductions, 0.01) << " %, worst " << percentile(tally.reductions, 0.0)
              << " %\n  worst case: " << tally.worst_case.dump() << "\n";
  }
  return tally.violations() == 0 ? 0 : 1;
}
