/// @file swayless_bench.cpp
/// Google Benchmark suite of swayless (issue 4). Every benchmark reads
/// precomputed data (bench_data.hpp); nothing is simulated inside a timed loop
/// except in maneuver_sim, whose point is the simulation. Per-sample benchmarks
/// time one sample per iteration. See docs/benchmarks.md.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <map>
#include <random>
#include <utility>
#include <vector>

#include "baselines.hpp"
#include "bench_data.hpp"
#include "rls_arx.hpp"
#include "swayless/swayless.hpp"

namespace {

using namespace swayless_bench;

double max_of(const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); }
double min_of(const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); }

/// Every benchmark reports, with --benchmark_repetitions, median and max (the
/// worst repetition) besides Google Benchmark's mean / stddev / cv.
void common(benchmark::internal::Benchmark* b) {
  b->ComputeStatistics("max", max_of)->ComputeStatistics("min", min_of);
}

/// One 0.6 s identification run (kWindow samples), in double and in float.
template <typename Scalar>
struct IdData {
  std::vector<Scalar> t, x, trolley;
  static const IdData& get() {
    static const IdData d = [] {
      const StepResponse r = step_response(kWindow);
      IdData out;
      out.t.assign(r.t.begin(), r.t.end());
      out.x.assign(r.x.begin(), r.x.end());
      out.trolley.assign(r.trolley.begin(), r.trolley.end());
      return out;
    }();
    return d;
  }
};

template <typename Scalar>
swayless::AlgebraicOptions<Scalar> step_options() {
  swayless::AlgebraicOptions<Scalar> o;
  o.input = swayless::StepInput::velocity;
  o.magnitude = Scalar(kStepVelocity);
  return o;
}

/// Final estimate of the last completed run, as counters (shows the work is real).
template <typename Scalar>
void report_estimate(benchmark::State& state, const swayless::ModeEstimate<Scalar>& e) {
  state.counters["wn"] = static_cast<double>(e.wn);
  state.counters["zeta"] = static_cast<double>(e.zeta);
}

/// The per-sample loop shared by the estimator benchmarks: feed(est, i) puts
/// sample i in, the estimate is read after every sample, and the estimator is
/// reset when the n samples wrap (inside the timing, amortised over n).
template <typename Estimator, typename Feed>
void run_estimator_cycle(benchmark::State& state, Estimator& est, std::size_t n, Feed feed) {
  auto last = est.estimate();  // a copy of the estimate type
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(feed(est, i));
    benchmark::DoNotOptimize(est.estimate());
    if (++i == n) {
      last = est.estimate();
      est.reset();
      i = 0;
    }
  }
  report_estimate(state, last);
  state.SetItemsProcessed(state.iterations());
}

// ---- the library -------------------------------------------------------------

/// One sample into AlgebraicEstimator: O(1) integral update, eq. 21 2×2 solve,
/// condition number. The data wraps every kWindow = 180 samples; the reset at
/// the wrap (a few stores) is inside the timing, amortised over 180 samples.
template <typename Scalar>
void estimator_update(benchmark::State& state) {
  const auto& d = IdData<Scalar>::get();
  swayless::AlgebraicEstimator<Scalar> est(step_options<Scalar>());
  run_estimator_cycle(state, est, d.t.size(), [&](auto& e, std::size_t i) { return e.update(d.t[i], d.x[i]); });
}
BENCHMARK_TEMPLATE(estimator_update, double)->Apply(common);
BENCHMARK_TEMPLATE(estimator_update, float)->Apply(common);

/// Growth check: the cost of one update after `fed` samples already fed (no
/// reset in between), which must not depend on `fed`. The state after `fed`
/// samples is prepared untimed; the timed loop feeds the following samples and
/// restores that state every kBlock samples (a ~200-byte copy, amortised).
void estimator_update_growth(benchmark::State& state) {
  constexpr std::size_t kBlock = 256;
  const auto fed = static_cast<std::size_t>(state.range(0));
  // Prepared once per `fed` (Google Benchmark calls this function several times).
  struct Prepared {
    StepResponse r;
    swayless::AlgebraicEstimator<double> saved{step_options<double>()};
  };
  static std::map<std::size_t, Prepared> cache;
  auto it = cache.find(fed);
  if (it == cache.end()) {
    Prepared p;
    p.r = step_response(fed + kBlock);
    for (std::size_t k = 0; k < fed; ++k) p.saved.update(p.r.t[k], p.r.x[k]);
    it = cache.emplace(fed, std::move(p)).first;
  }
  const StepResponse& r = it->second.r;
  const auto& saved = it->second.saved;
  auto est = saved;
  std::size_t i = fed;
  std::size_t valid = 0, total = 0;
  for (auto _ : state) {
    const auto s = est.update(r.t[i], r.x[i]);
    benchmark::DoNotOptimize(s);
    benchmark::DoNotOptimize(est.estimate());
    if (++i == fed + kBlock) {
      valid += s == swayless::EstimateStatus::ok;
      ++total;
      est = saved;
      i = fed;
    }
  }
  state.counters["last_valid_frac"] = total ? static_cast<double>(valid) / static_cast<double>(total) : 0.0;
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(estimator_update_growth)->ArgName("fed")->Arg(10)->Arg(1000)->Arg(100000)->Arg(1000000)->Apply(common);

/// One sample through RealTimeShaper, replaying whole recorded 600 mm maneuvers
/// (identification, the lock with its TDF design, the staircase, finished). The
/// reset between maneuvers is inside the timing, amortised over the maneuver.
/// Feeds samples [0, n) of the maneuver to one shaper, reset after sample n − 1.
void run_shaper_cycle(benchmark::State& state, const ManeuverSamples& m, std::size_t n, const char* counter) {
  swayless::RealTimeShaper<double> shaper(paper_shaper_config());
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(shaper.update(m.t[i], m.x[i]));
    if (++i == n) {
      shaper.reset();
      i = 0;
    }
  }
  state.counters[counter] = static_cast<double>(n);
  state.SetItemsProcessed(state.iterations());
}

void shaper_update(benchmark::State& state) {
  static const ManeuverSamples m = maneuver_samples();
  run_shaper_cycle(state, m, m.t.size(), "samples_per_maneuver");
}
BENCHMARK(shaper_update)->Apply(common);

/// The identification phase alone: samples 0 … lock (inclusive) of the same
/// maneuver, then reset — the per-sample cost while the estimator is running
/// (estimator + window bookkeeping, and the lock once per 136 samples).
void shaper_update_identifying(benchmark::State& state) {
  static const ManeuverSamples m = maneuver_samples();
  run_shaper_cycle(state, m, m.lock_index + 1, "samples_per_cycle");
}
BENCHMARK(shaper_update_identifying)->Apply(common);

/// Eqs. 6 and 8 (throwing variant on valid input), over a sweep of modes.
void design_tdf(benchmark::State& state) {
  std::vector<double> wn, zeta;
  for (int k = 0; k < 64; ++k) {
    wn.push_back(2.0 + 0.1 * k);
    zeta.push_back(0.002 * k);
  }
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(swayless::design_tdf(wn[i], zeta[i], 0.25));
    i = (i + 1) & 63;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(design_tdf)->Apply(common);

/// staircase(): the Profile of TDF ⊗ pulse (validation + two std::vector allocations).
void staircase(benchmark::State& state) {
  const auto f = swayless::design_tdf(kWn, kZeta, kK);
  double distance = kDistance;
  for (auto _ : state) {
    benchmark::DoNotOptimize(distance);
    benchmark::DoNotOptimize(swayless::staircase(f, distance, kVmax));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(staircase)->Apply(common);

/// staircase_switches(): the noexcept, allocation-free core the shaper uses at lock.
void staircase_switches(benchmark::State& state) {
  const auto f = swayless::design_tdf(kWn, kZeta, kK);
  double tf = kDistance / kVmax;
  for (auto _ : state) {
    benchmark::DoNotOptimize(tf);
    benchmark::DoNotOptimize(swayless::staircase_switches(f, tf, kVmax));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(staircase_switches)->Apply(common);

/// One Profile::velocity(t) query on the paper's staircase, t swept over the move.
void profile_velocity(benchmark::State& state) {
  const auto p = swayless::staircase(swayless::design_tdf(kWn, kZeta, kK), kDistance, kVmax);
  std::vector<double> ts(1024);
  for (std::size_t k = 0; k < ts.size(); ++k)
    ts[k] = p.duration() * 1.1 * static_cast<double>(k) / static_cast<double>(ts.size());
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(p.velocity(ts[i]));
    i = (i + 1) & 1023;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(profile_velocity)->Apply(common);

/// A whole simulated 600 mm maneuver at 300 Hz: LinearModePlant + RealTimeShaper
/// via simulate_maneuver (no traces). Arg 0: default options, which include the
/// residual-swing observation after the move (two periods at 0.5 ms steps);
/// Arg 1: observation cut to 1 ms, i.e. the closed loop alone.
void maneuver_sim(benchmark::State& state) {
  swayless::ManeuverOptions<double> o;
  o.sample_rate = kRate;
  o.noise = kNoise;
  if (state.range(0) == 1) o.observe = 1e-3;
  const auto cfg = paper_shaper_config();
  // The samples one run feeds the shaper, counted once (untimed) from its trace.
  auto recorded = o;
  recorded.record = true;
  const auto samples =
      swayless::simulate_maneuver(swayless::LinearModePlant<double>(kWn, kZeta), cfg, recorded).trace.t.size();
  double residual = 0;
  for (auto _ : state) {
    auto r = swayless::simulate_maneuver(swayless::LinearModePlant<double>(kWn, kZeta), cfg, o);
    benchmark::DoNotOptimize(r);
    residual = r.residual_amplitude;
  }
  state.counters["residual_mm"] = residual;
  state.counters["samples"] = static_cast<double>(samples);  // samples per maneuver (summarize.py divides by it)
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(maneuver_sim)->ArgName("closed_loop_only")->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond)->Apply(common);

/// amplitude_spectrum() (spectrum.hpp) of a noisy 0.7 Hz sinusoid sampled at
/// 48 Hz: N = 50000 (= 2⁴·5⁵, KISS FFT directly) and N = 50021 (prime, Bluestein
/// on FFTs of 2¹⁷ points), rectangular window (0) and Hann (1). Each iteration is
/// one whole call (validation, window, transform and the result's allocation).
void amplitude_spectrum(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const auto window = state.range(1) == 1 ? swayless::SpectrumWindow::hann : swayless::SpectrumWindow::rectangular;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> gauss(0, 0.1);
  std::vector<double> x(n);
  for (std::size_t j = 0; j < n; ++j) x[j] = std::sin(2 * kPi * 0.7 * static_cast<double>(j) / 48.0) + gauss(rng);
  double peak = 0;
  for (auto _ : state) {
    const auto s = swayless::amplitude_spectrum(x, 48.0, true, window);
    benchmark::DoNotOptimize(s.amplitudes.data());
    peak = *std::max_element(s.amplitudes.begin(), s.amplitudes.end());
  }
  state.counters["peak"] = peak;
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(n));
}
BENCHMARK(amplitude_spectrum)
    ->ArgNames({"samples", "hann"})
    ->Args({50000, 0})
    ->Args({50000, 1})
    ->Args({50021, 0})
    ->Unit(benchmark::kMillisecond)
    ->Apply(common);

// ---- baselines ---------------------------------------------------------------

/// TrapezoidCascade (O(h²), the paper's accuracy) + the same checks and 2×2 solve.
void trapezoid_cascade_update(benchmark::State& state) {
  const auto& d = IdData<double>::get();
  TrapezoidEstimator<double> est(kStepVelocity);
  run_estimator_cycle(state, est, d.t.size(), [&](auto& e, std::size_t i) { return e.update(d.t[i], d.x[i]); });
}
BENCHMARK(trapezoid_cascade_update)->Apply(common);

/// Direct port of Alg. 1: re-integrate the whole record at every sample.
/// batch_recompute/window:180 — the cost at the last sample of the 180-sample
/// window (the worst cycle, every sample re-integrates 180 samples);
/// batch_recompute_mean/window:180 — samples 1..180 in turn (the average cycle over a run).
void batch_recompute(benchmark::State& state) {
  const auto& d = IdData<double>::get();
  BatchRecompute<double, kWindow> est(kStepVelocity);
  for (std::size_t k = 0; k < kWindow; ++k) est.update(d.t[k], d.x[k]);
  for (auto _ : state) {
    benchmark::ClobberMemory();
    benchmark::DoNotOptimize(est.recompute());
  }
  report_estimate(state, est.recompute());
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(batch_recompute)->ArgName("window")->Arg(static_cast<int>(kWindow))->Apply(common);

void batch_recompute_mean(benchmark::State& state) {
  const auto& d = IdData<double>::get();
  BatchRecompute<double, kWindow> est(kStepVelocity);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(est.update(d.t[i], d.x[i]));
    if (++i == kWindow) {
      est.reset();
      i = 0;
    }
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(batch_recompute_mean)->ArgName("window")->Arg(static_cast<int>(kWindow))->Apply(common);

/// RLS (λ = 0.995) on ARX(2) with 5 parameters + ωn, ζ from the discrete poles.
void rls_arx_update(benchmark::State& state) {
  const auto& d = IdData<double>::get();
  RlsArx2<double> est(1.0 / kRate);
  run_estimator_cycle(state, est, d.t.size(), [&](auto& e, std::size_t i) { return e.update(d.x[i], d.trolley[i]); });
}
BENCHMARK(rls_arx_update)->Apply(common);

}  // namespace

// ---- the lock-time refinement (refined_estimator.hpp) ---------------------------

/// refine(): the least-squares fit of a 0.6 s window at 300 Hz (181 samples) of
/// scenario S1 (ωn = 4.273 rad/s, ζ = 0.01, V = 60 mm/s, σ = 1 mm). The estimator is
/// filled once outside the timing; each iteration is one complete refine().
/// Arg: 0 = S1 (ζ fitted), 1 = S2 (ζ = 0 known), 2 = S1 with an unknown offset,
/// 3 = S1 with 1 % of ±20 mm outliers.
void refine(benchmark::State& state) {
  const int variant = static_cast<int>(state.range(0));
  swayless::RefinedOptions<double> o;
  o.magnitude = 60;
  if (variant == 1) o.known_damping = 0.0;
  if (variant == 2) o.offset_known = false;
  swayless::RefinedEstimator<double> est(o);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> gauss(0, 1);
  std::uniform_real_distribution<double> u(0, 1);
  const double zeta = variant == 1 ? 0.0 : 0.01;
  for (int k = 0; k <= 180; ++k) {
    const double t = k / 300.0;
    double y = swayless::velocity_step_response(t, 4.273, zeta, 60.0).x + gauss(rng);
    if (variant == 2) y += 55;
    if (variant == 3 && (k % 100 == 50)) y += (k % 200 == 50) ? 20 : -20;
    est.update(t, y);
  }
  swayless::RefinedEstimate<double> e;
  for (auto _ : state) {
    e = est.refine();
    benchmark::DoNotOptimize(e);
  }
  state.counters["wn"] = e.wn;
  state.counters["wn_std"] = e.wn_std;
  state.counters["iterations"] = e.iterations;
  state.counters["outliers"] = static_cast<double>(e.outliers);
}
BENCHMARK(refine)->ArgName("S1_S2_offset_outliers")->DenseRange(0, 3)->Unit(benchmark::kMicrosecond)->Apply(common);

// ---- the lock-time driven-mode fit (identify.hpp) --------------------------------

namespace {

/// 64 logs of 0.6 s at 300 Hz (181 samples) of the driven mode (ωn = 4.273 rad/s,
/// ζ = 0.01, absolute damping, V = 60 mm/s, σ = 0.5 mm, different noise per log),
/// generated once outside the timing with the library's exact discretisation:
///  0: ideal step from rest, offset unknown, ζ fitted (p = 3), uniform sampling;
///  1: every nuisance parameter on (ζ, gain 1.2, initial state, 55 mm offset; p = 6):
///     a swing of 6 mm watched for 0.2 s, then a drive ramping at 2000 mm/s²,
///     sample times jittered by ±0.3 ms;
///  2: as 1 with outlier rejection (4.5 robust σ) and two ±20 mm glitches per log.
///  3: the logs of 0 with SecondMode::automatic (the shaper's default): the
///     two-mode fit is tried and rejected on these one-mode logs, its price;
///  4: the logs of 0 with SecondMode::on;
///  5: the double pendulum of sim/rig.hpp (ω1 4.34, ω2 20.0 rad/s, air drag,
///     ζ1 = 0.01), the 60 mm/s step from rest, offset unknown, SecondMode::automatic
///     (the two-mode fit is tried, passes the test and is the result: the
///     chain's shares, SecondModeShare::chain, the default, a second two-mode fit);
///  6: the logs of 5 with SecondModeShare::free (the test's fit is the result);
///  7: the logs of 0 with LatencyFit::automatic (the shaper's default where no
///     encoder is fed): the latency's profile runs and is declined on logs without one;
///  8: the logs of 1 with LatencyFit::automatic;
///  9: the logs of 0 with SecondMode::automatic and SecondModeDecay::free (a fast
///     transient tried and declined: its grid over ζ2 and the free ω2 range);
/// 10: as 9 with LatencyFit::automatic: the transient at every latency of its
///     profile (30 grid intervals), declined, then the one-mode profile.
struct DrivenLogs {
  struct Log {
    std::vector<double> t, y, xi;
  };
  std::vector<Log> logs;
  swayless::IdentifyOptions<double> options;

  static const DrivenLogs& get(int variant) {
    static const DrivenLogs d[11] = {make(0),
                                     make(1),
                                     make(2),
                                     with_second_mode(make(0), swayless::SecondMode::automatic),
                                     with_second_mode(make(0), swayless::SecondMode::on),
                                     make_rig(swayless::SecondModeShare::chain),
                                     make_rig(swayless::SecondModeShare::free),
                                     with_latency(make(0), swayless::LatencyFit::automatic),
                                     with_latency(make(1), swayless::LatencyFit::automatic),
                                     with_transient(make(0), swayless::LatencyFit::declared),
                                     with_transient(make(0), swayless::LatencyFit::automatic)};
    return d[variant];
  }
  static DrivenLogs make_rig(swayless::SecondModeShare share) {
    DrivenLogs d;
    d.options.damping = swayless::DampingMechanism::absolute;
    d.options.offset_known = false;
    d.options.initial_state = swayless::InitialState::rest;
    d.options.second_mode = swayless::SecondMode::automatic;
    d.options.second_mode_share = share;
    const auto p = swayless::with_first_mode_damping(swayless::RigParameters<double>{}, 0.01,
                                                     swayless::DampingMechanism::absolute);
    swayless::PendulumRig<double> rig(p);
    const auto motion = swayless::PiecewiseLinearVelocity<double>::staircase({0.0}, {60.0}, 0.0);
    Log clean;
    for (int k = 0; k <= 180; ++k) {
      const double t = k / 300.0;
      rig.advance_to(t, motion);
      clean.t.push_back(t);
      clean.y.push_back(rig.relative_position());
      clean.xi.push_back(motion.position(t));
    }
    for (std::uint64_t seed = 0; seed < 64; ++seed) {
      std::mt19937_64 rng(300 + seed);
      std::normal_distribution<double> gauss(0, 0.5);
      Log l = clean;
      for (double& y : l.y) y += 55 + gauss(rng);
      d.logs.push_back(std::move(l));
    }
    return d;
  }
  static DrivenLogs with_latency(DrivenLogs d, swayless::LatencyFit f) {
    d.options.latency_fit = f;
    return d;
  }
  static DrivenLogs with_transient(DrivenLogs d, swayless::LatencyFit f) {
    d.options.second_mode = swayless::SecondMode::automatic;
    d.options.second_mode_decay = swayless::SecondModeDecay::free;
    d.options.latency_fit = f;
    return d;
  }
  static DrivenLogs with_second_mode(DrivenLogs d, swayless::SecondMode m) {
    d.options.second_mode = m;
    return d;
  }
  static DrivenLogs make(int variant) {
    DrivenLogs d;
    const double wn = 4.273, zeta = 0.01, V = 60, A = 2000, sigma = 0.5;
    d.options.damping = swayless::DampingMechanism::absolute;
    d.options.offset_known = false;
    d.options.scale_known = variant == 0;
    d.options.initial_state = variant == 0 ? swayless::InitialState::rest : swayless::InitialState::estimate;
    if (variant == 2) d.options.outlier_threshold = 4.5;
    const int first = variant == 0 ? 0 : -60, last = variant == 0 ? 180 : 120;
    for (std::uint64_t seed = 0; seed < 64; ++seed) {
      std::mt19937_64 rng(100 + seed);
      std::normal_distribution<double> gauss(0, 1);
      std::uniform_real_distribution<double> jitter(-0.3e-3, 0.3e-3);
      Log l;
      for (int k = first; k <= last; ++k) {
        const double t = k / 300.0 + (variant == 0 || k == first || k == 0 ? 0.0 : jitter(rng));
        const double tr = V / A;
        l.t.push_back(t);
        l.xi.push_back(variant == 0 ? V * std::max(t, 0.0)
                       : t < 0      ? 0.0
                       : t < tr     ? 0.5 * A * t * t
                                    : 0.5 * A * tr * tr + V * (t - tr));
      }
      const std::size_t n = l.t.size();
      std::vector<double> f(n), fr(n), fv(n);
      swayless::driven_mode_responses(l.t.data(), l.xi.data(), n, wn, zeta, 1.0, 0.0, f.data(), fr.data(), fv.data());
      const double gain = variant == 0 ? 1.0 : 1.2, offset = 55;
      const double r0 = variant == 0 ? 0.0 : 6 * std::cos(1.0), v0 = variant == 0 ? 0.0 : 6 * wn * std::sin(1.0);
      for (std::size_t k = 0; k < n; ++k)
        l.y.push_back(gain * (f[k] + r0 * fr[k] + v0 * fv[k]) + offset + sigma * gauss(rng));
      if (variant == 2) {
        l.y[n / 3] += 20;
        l.y[2 * n / 3] -= 20;
      }
      d.logs.push_back(std::move(l));
    }
    return d;
  }
};

double percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())))];
}

/// The wall time of every iteration (steady_clock around the call) as counters,
/// µs: p50, p99, p99.9 (meaningful past ~2000 iterations), max.
void report_latency(benchmark::State& state, const std::vector<double>& us) {
  if (us.empty()) return;
  state.counters["p50_us"] = percentile(us, 0.5);
  state.counters["p99_us"] = percentile(us, 0.99);
  state.counters["p999_us"] = percentile(us, 0.999);
  state.counters["max_us"] = *std::max_element(us.begin(), us.end());
}

/// Runs call(i) once per iteration (i = 0, 1, …), timing each call with
/// steady_clock for report_latency(); returns the last call's result.
template <typename Call>
auto timed_calls(benchmark::State& state, Call call) {
  std::vector<double> us;
  us.reserve(1 << 16);
  std::size_t i = 0;
  decltype(call(std::size_t(0))) r{};
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    r = call(i);
    const auto stop = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(r);
    if (us.size() < us.capacity()) us.push_back(std::chrono::duration<double, std::micro>(stop - start).count());
    ++i;
  }
  report_latency(state, us);
  return r;
}

}  // namespace

/// refine_identify: ModeIdentifier::fit() as the shaper calls it at the lock
/// (hint: its pointwise estimate, here the truth ± 5 %), on the samples already
/// stored (filled outside the timing); each iteration fits the next of the 64
/// logs. Arg: the case of DrivenLogs.
void refine_identify(benchmark::State& state) {
  const DrivenLogs& d = DrivenLogs::get(static_cast<int>(state.range(0)));
  std::vector<swayless::ModeIdentifier<double>> ids;
  for (const auto& l : d.logs) {
    ids.emplace_back(l.t.size());
    for (std::size_t k = 0; k < l.t.size(); ++k) ids.back().push(l.t[k], l.y[k], l.xi[k]);
  }
  const swayless::IdentifyResult<double> r = timed_calls(state, [&](std::size_t i) {
    const double hint = 4.273 * (1 + 0.05 * std::sin(static_cast<double>(i)));
    return ids[i % ids.size()].fit(d.options, hint);
  });
  state.counters["wn"] = r.wn;
  state.counters["iterations"] = r.iterations;
  state.counters["samples"] = static_cast<double>(r.samples);
  state.counters["second_mode"] = r.second_mode;
}
BENCHMARK(refine_identify)->ArgName("case")->DenseRange(0, 10)->Unit(benchmark::kMicrosecond)->Apply(common);

/// identify(): the offline call on the same logs (validation, copies, no hint).
void identify_log(benchmark::State& state) {
  const DrivenLogs& d = DrivenLogs::get(static_cast<int>(state.range(0)));
  const swayless::IdentifyResult<double> r = timed_calls(state, [&](std::size_t i) {
    const auto& l = d.logs[i % d.logs.size()];
    return swayless::identify(l.t, l.y, l.xi, d.options);
  });
  state.counters["wn"] = r.wn;
  state.counters["iterations"] = r.iterations;
}
BENCHMARK(identify_log)->ArgName("case")->DenseRange(0, 6)->Unit(benchmark::kMicrosecond)->Apply(common);

// ---- the library's defaults: the adaptive lock's per-frame cost ----------------------

namespace {

/// Frames of the first step as a rig feeds them with every real-rig option on:
/// 1 s of idle frames (listen()), then the step response of the driven mode
/// (ωn, ζ = 0.01, relative damping, the drive ramping at 800 mm/s² to 60 mm/s,
/// its encoder fed), σ noise, a 55 mm offset, 2 % of the frames lost, ±0.3 ms
/// stamps; enough frames for any lock. 8 seeds.
struct DefaultFrames {
  struct Move {
    std::vector<double> t, x, trolley;
    std::size_t idle = 0;
  };
  std::vector<Move> moves;
  swayless::ShaperConfig<double> config;

  static DefaultFrames make(double wn, double rate, double sigma, double v_max, double distance) {
    DefaultFrames d;
    d.config.K = 0.25;
    d.config.v_max = v_max;
    d.config.distance = distance;
    d.config.drive_acceleration = 800;
    const double V = d.config.K * v_max, tr = V / 800, zeta = 0.01;
    const double duration = 0.45 * distance / V;  // past the identification deadline
    for (std::uint64_t seed = 0; seed < 8; ++seed) {
      std::mt19937_64 rng(700 + seed);
      std::normal_distribution<double> gauss(0, sigma);
      std::uniform_real_distribution<double> unit(0, 1), jitter(-0.3e-3, 0.3e-3);
      Move m;
      std::vector<double> t, xi;
      for (int k = 0; k / rate < 1.0 + duration; ++k) t.push_back(k / rate);
      for (double s : t) {
        const double u = s - 1.0;
        xi.push_back(u < 0 ? 0.0 : u < tr ? 0.5 * 800 * u * u : 0.5 * 800 * tr * tr + V * (u - tr));
      }
      std::vector<double> f(t.size()), fr(t.size()), fv(t.size());
      swayless::driven_mode_responses(t.data(), xi.data(), t.size(), wn, zeta, 0.0, 0.0, f.data(), fr.data(),
                                      fv.data());
      for (std::size_t k = 0; k < t.size(); ++k) {
        m.t.push_back(t[k] + (k == 0 ? 0.0 : jitter(rng)));
        m.x.push_back(unit(rng) < 0.02 ? std::nan("") : f[k] + xi[k] + 55 + gauss(rng));
        m.trolley.push_back(xi[k]);
        if (t[k] < 1.0) ++m.idle;
      }
      d.moves.push_back(std::move(m));
    }
    return d;
  }
  static const DefaultFrames& get(int variant) {
    static const DefaultFrames d[2] = {make(4.262, 300, 0.5, 240, 600), make(0.9905, 30, 3, 1000, 20000)};
    return d[variant];
  }
};

}  // namespace

/// shaper_default_frame: one frame through a RealTimeShaper with the library's
/// defaults (the adaptive lock, the damping and the swing decided by the data,
/// the offset unknown), listen() for the idle frames, then update() with the
/// encoder until the lock; each iteration is one frame, timed alone (the reset
/// between moves is not). Counters: the per-frame latency over all frames
/// (p50/p99/p99.9/max, µs), the lock frame's (lock_p50_us, lock_max_us), the
/// trial fits per move and the lock time. Arg 0: the lab rope (ωn 4.26, 300 Hz,
/// σ 0.5 mm); 1: a 10 m rope (ωn 0.99, 30 Hz, σ 3 mm, 1 m/s, 20 m).
void shaper_default_frame(benchmark::State& state) {
  const DefaultFrames& d = DefaultFrames::get(static_cast<int>(state.range(0)));
  swayless::RealTimeShaper<double> shaper(d.config);
  std::vector<double> us, lock_us, trials, elapsed;
  us.reserve(1 << 18);
  std::size_t move = 0, k = 0;
  for (auto _ : state) {
    const DefaultFrames::Move& m = d.moves[move];
    const bool idle = k < m.idle;
    const auto start = std::chrono::steady_clock::now();
    const auto c = idle ? shaper.listen(m.t[k], m.x[k], m.trolley[k]) : shaper.update(m.t[k], m.x[k], m.trolley[k]);
    const auto stop = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(c);
    const double dt = std::chrono::duration<double, std::micro>(stop - start).count();
    if (us.size() < us.capacity()) us.push_back(dt);
    ++k;
    if (c.phase != swayless::ShaperPhase::identifying && c.phase != swayless::ShaperPhase::listening) {
      lock_us.push_back(dt);
      trials.push_back(shaper.lock_info().trials);
      elapsed.push_back(shaper.lock_info().elapsed);
    }
    if (k == m.t.size() ||
        (c.phase != swayless::ShaperPhase::identifying && c.phase != swayless::ShaperPhase::listening)) {
      state.PauseTiming();
      shaper.reset();
      k = 0;
      move = (move + 1) % d.moves.size();
      state.ResumeTiming();
    }
  }
  report_latency(state, us);
  if (!lock_us.empty()) {
    state.counters["lock_p50_us"] = percentile(lock_us, 0.5);
    state.counters["lock_max_us"] = max_of(lock_us);
    state.counters["trials_per_move"] = percentile(trials, 0.5);
    state.counters["lock_elapsed_s"] = percentile(elapsed, 0.5);
  }
}
BENCHMARK(shaper_default_frame)->ArgName("rig")->DenseRange(0, 1)->Unit(benchmark::kMicrosecond)->Apply(common);

BENCHMARK_MAIN();
