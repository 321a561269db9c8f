// A fast transient of the same input (IdentifyOptions::second_mode_decay = free):
// a second mode with its own decay and gain, as the jerk of a velocity step
// excites in the rope, hook or sensor mount of a real crane. Checked against the
// analytic response of a delayed velocity step into two damped modes written
// here (not the library's sweep), a Cramér–Rao bound by finite differences of
// that response, and the automatic test on logs with and without a transient.
#include <Eigen/Dense>
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <swayless/swayless.hpp>
#include <vector>

#include "alloc_counter.hpp"
#include "test_helpers.hpp"

using namespace swayless;

namespace transient_test {

/// The measured swing: g1 times the slow mode's response, g2 times the fast
/// one's, plus an offset (the log's parameters p = ω1, ζ1, ω2, ζ2, g1, g2, o).
struct TransientTruth {
  double w1 = 3.262, z1 = 0.003, w2 = 84, z2 = 0.07, g1 = 0.95, g2 = 10, offset = 1.5, delay = 0.04, v = 150;
  double at(double t) const {
    return g1 * swayless_test::delayed_step_response(t, w1, z1, v, delay) +
           g2 * swayless_test::delayed_step_response(t, w2, z2, v, delay) + offset;
  }
};

struct TransientLog {
  std::vector<double> t, relative, trolley;
};

/// 0.5 s at rest, then `after` s of the step's response, at `rate` Hz; the
/// trolley column is the commanded motion v·max(t, 0).
TransientLog transient_log(const TransientTruth& truth, double rate, double after, double noise, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  TransientLog data;
  for (int k = -static_cast<int>(rate / 2); k <= static_cast<int>(after * rate); ++k) {
    const double t = k / rate;
    data.t.push_back(t);
    data.relative.push_back(truth.at(t) + noise * gauss(rng));
    data.trolley.push_back(truth.v * std::max(t, 0.0));
  }
  return data;
}

IdentifyOptions<double> transient_options() {
  IdentifyOptions<double> o;
  o.damping = DampingMechanism::relative;
  o.initial_state = InitialState::rest;
  o.second_mode = SecondMode::on;
  o.second_mode_share = SecondModeShare::free;
  o.second_mode_decay = SecondModeDecay::free;
  return o;
}

/// The CRLB of ω1 with (ω1, ζ1, ω2, ζ2, g1, g2, o) unknown, from central
/// differences of TransientTruth::at (σ the noise), at the log's times.
double crlb_w1(const TransientLog& data, const TransientTruth& truth, double sigma) {
  constexpr int p = 7;
  Eigen::MatrixXd J(static_cast<Eigen::Index>(data.t.size()), p);
  for (int j = 0; j < p; ++j) {
    TransientTruth hi = truth, lo = truth;
    double* fields_hi[p] = {&hi.w1, &hi.z1, &hi.w2, &hi.z2, &hi.g1, &hi.g2, &hi.offset};
    double* fields_lo[p] = {&lo.w1, &lo.z1, &lo.w2, &lo.z2, &lo.g1, &lo.g2, &lo.offset};
    const double step = 1e-6 * std::max(1.0, std::abs(*fields_hi[j]));
    *fields_hi[j] += step;
    *fields_lo[j] -= step;
    for (std::size_t k = 0; k < data.t.size(); ++k)
      J(static_cast<Eigen::Index>(k), j) = (hi.at(data.t[k]) - lo.at(data.t[k])) / (2 * step);
  }
  const Eigen::MatrixXd fisher = J.transpose() * J / (sigma * sigma);
  return std::sqrt(fisher.inverse()(0, 0));
}

}  // namespace transient_test

using namespace transient_test;

TEST_CASE("fast transient: a free decay fits two modes of one delayed step exactly", "[identify][transient]") {
  const TransientTruth truth;
  // half a period of the slow mode, the delay a whole number of samples: the input is exact at every sample
  const TransientLog data = transient_log(truth, 100, 0.96, 0, 1);
  IdentifyOptions<double> o = transient_options();
  o.latency = truth.delay;
  const IdentifyResult<double> r = identify(data.t, data.relative, data.trolley, o);
  INFO("wn " << r.wn << " zeta " << r.zeta << " w2 " << r.second_wn << " z2 " << r.second_zeta);
  REQUIRE(r.ok());
  CHECK(r.second_mode);
  CHECK(r.second_decay_free);
  CHECK(r.wn == Approx(truth.w1).epsilon(1e-6));
  CHECK(r.zeta == Approx(truth.z1).margin(1e-6));
  CHECK(r.second_wn == Approx(truth.w2).epsilon(1e-6));
  CHECK(r.second_zeta == Approx(truth.z2).epsilon(1e-6));
  CHECK(r.scale == Approx(truth.g1 + truth.g2).epsilon(1e-6));  // the gains: g1 + g2, and g1's share
  CHECK(r.first_mode_share == Approx(truth.g1 / (truth.g1 + truth.g2)).epsilon(1e-6));
  CHECK(r.offset == Approx(truth.offset).margin(1e-6));
  // the tied decay (a chain's) cannot follow it: ζ2 = ζ1 ω1 / ω2 never decays in the window
  IdentifyOptions<double> tied = o;
  tied.second_mode_decay = SecondModeDecay::tied;
  tied.scale_known = false;
  const IdentifyResult<double> t = identify(data.t, data.relative, data.trolley, tied);
  REQUIRE(t.ok());
  CHECK(t.noise_std > 100 * std::max(r.noise_std, 1e-9));
  // neither can one mode: it leaves the transient in the residual, and ω̂n off
  IdentifyOptions<double> one = o;
  one.second_mode = SecondMode::off;
  one.scale_known = false;
  const IdentifyResult<double> single = identify(data.t, data.relative, data.trolley, one);
  REQUIRE(single.ok());
  CHECK(single.noise_std > 1.0);                     // mm, on a noise-free log
  CHECK(std::abs(single.wn / truth.w1 - 1) > 1e-3);  // (0.3 % here, the latency declared)
}

TEST_CASE("fast transient, 0.4 mm noise: at the Cramér–Rao bound, the stds honest", "[identify][transient][noise]") {
  const TransientTruth truth;
  const double sigma = 0.4;
  const TransientLog clean = transient_log(truth, 100, 0.96, 0, 1);
  const double bound = crlb_w1(clean, truth, sigma);
  std::vector<double> errors, reported;
  int covered = 0;
  const int seeds = 40;
  for (int seed = 1; seed <= seeds; ++seed) {
    const TransientLog data = transient_log(truth, 100, 0.96, sigma, static_cast<std::uint64_t>(seed));
    IdentifyOptions<double> o = transient_options();
    o.latency = truth.delay;
    const IdentifyResult<double> r = identify(data.t, data.relative, data.trolley, o);
    REQUIRE(r.ok());
    REQUIRE(r.second_mode);
    errors.push_back(r.wn - truth.w1);
    reported.push_back(r.wn_std);
    covered += std::abs(r.wn - truth.w1) <= 1.96 * r.wn_std;
  }
  double square = 0;
  for (double e : errors) square += e * e;
  const double rms = std::sqrt(square / seeds);
  std::sort(reported.begin(), reported.end());
  const double median_std = reported[seeds / 2];
  INFO("CRLB " << bound << " rad/s, rms error " << rms << ", median wn_std " << median_std << ", covered " << covered);
  // the library's own bound agrees with the one differenced here
  DrivenModeTruth<double> at;
  at.wn = truth.w1;
  at.zeta = truth.z1;
  at.scale = truth.g1 + truth.g2;
  at.offset = truth.offset;
  at.second_wn = truth.w2;
  at.second_zeta = truth.z2;
  at.first_mode_share = truth.g1 / (truth.g1 + truth.g2);
  IdentifyOptions<double> o = transient_options();
  o.latency = truth.delay;
  std::vector<double> delayed(clean.t.size());
  for (std::size_t k = 0; k < clean.t.size(); ++k) delayed[k] = truth.v * std::max(clean.t[k] - truth.delay, 0.0);
  IdentifyOptions<double> undelayed = o;
  undelayed.latency = 0;
  const CramerRaoBound<double> library = cramer_rao_bound(clean.t, delayed, undelayed, at, sigma);
  CHECK(library.wn_std == Approx(bound).epsilon(1e-3));
  CHECK(median_std == Approx(bound).epsilon(0.1));  // σ̂ at the bound (its noise estimate scatters)
  CHECK(rms < 1.3 * bound);                         // 40 seeds: the rms within its sampling scatter
  CHECK(covered >= 34);                             // ≥ 85 % of 40 (95 % expected)
}

TEST_CASE("fast transient, automatic: kept where the log has one, declined on a single mode",
          "[identify][transient][noise]") {
  const double sigma = 0.4;
  int kept_with = 0, kept_without = 0, better = 0;
  std::vector<double> drops;  // the test's statistic on the single-mode logs
  // 20 seeds at the declared latency; the first 4 also with the latency estimated
  // (its profile fits the transient at 30 latencies: a second under the sanitizers)
  const int seeds = 20, profiled = 4;
  for (int seed = 1; seed <= seeds; ++seed) {
    TransientTruth with;
    TransientTruth without;
    without.g2 = 0;
    IdentifyOptions<double> o = transient_options();
    o.second_mode = SecondMode::automatic;
    // the gain unknown to both models (the transient's fit has each mode's gain
    // free: with the gain held at 1 a single mode of gain 0.95 "needs" it)
    o.scale_known = false;
    const TransientLog a = transient_log(with, 100, 0.96, sigma, static_cast<std::uint64_t>(seed));
    const TransientLog b = transient_log(without, 100, 0.96, sigma, static_cast<std::uint64_t>(100 + seed));
    for (const LatencyFit fit : {LatencyFit::declared, LatencyFit::automatic}) {
      if (fit == LatencyFit::automatic && seed > profiled) break;
      o.latency_fit = fit;
      o.latency = fit == LatencyFit::declared ? with.delay : 0.0;
      const IdentifyResult<double> r = identify(a.t, a.relative, a.trolley, o);
      REQUIRE(r.ok());
      kept_with += r.second_mode && r.second_decay_free;
      better += std::abs(r.wn / with.w1 - 1) < 0.01;
      const IdentifyResult<double> s = identify(b.t, b.relative, b.trolley, o);
      REQUIRE(s.ok());
      kept_without += s.second_mode;
      if (fit == LatencyFit::declared) drops.push_back(s.second_mode_statistic);
      if (!s.second_mode) {
        // declined: the one-mode fit (and, the latency estimated, the one-mode
        // profile), exactly as with the transient not asked for
        IdentifyOptions<double> plain = o;
        plain.second_mode = SecondMode::off;
        const IdentifyResult<double> p = identify(b.t, b.relative, b.trolley, plain);
        REQUIRE(p.ok());
        CHECK(s.wn == Approx(p.wn).epsilon(1e-9));
        CHECK(s.latency == p.latency);
      }
    }
  }
  std::sort(drops.begin(), drops.end());
  const double median_drop = 0.5 * (drops[seeds / 2 - 1] + drops[seeds / 2]);
  INFO("kept with a transient " << kept_with << ", without " << kept_without << ", within 1 %: " << better
                                << "; the drop without: median " << median_drop << ", largest " << drops.back());
  // the threshold's law (ModeIdentifier::transient_detection_chi2): χ²₈-like, median 7.3
  CHECK(median_drop > 4);
  CHECK(median_drop < 12);
  CHECK(kept_with == seeds + profiled);
  CHECK(better == seeds + profiled);
  CHECK(kept_without <= 2);  // a 0.1 % test, its share resolved at 1 %: 0–1 of 20 seen
}

TEST_CASE("fast transient: bad options named, the fit allocation-free", "[identify][transient]") {
  const TransientTruth truth;
  const TransientLog data = transient_log(truth, 100, 0.96, 0.4, 3);
  IdentifyOptions<double> o = transient_options();
  o.second_mode_decay = static_cast<SecondModeDecay>(7);
  CHECK_THROWS_WITH(identify(data.t, data.relative, data.trolley, o),
                    "identify: second_mode_decay must be tied or free, got 7");
  ShaperConfig<double> c;
  c.second_mode_decay = static_cast<SecondModeDecay>(7);
  CHECK_THROWS_WITH(RealTimeShaper<double>(c), Catch::Contains("second_mode_decay") && Catch::Contains("got 7"));
  o.second_mode_decay = SecondModeDecay::free;
  o.latency_fit = LatencyFit::estimated;
  ModeIdentifier<double> id(data.t.size());
  for (std::size_t k = 0; k < data.t.size(); ++k) REQUIRE(id.push(data.t[k], data.relative[k], data.trolley[k]));
  swayless_test::arm_allocation_counter();
  const IdentifyResult<double> r = id.fit(o);
  const long allocations = swayless_test::disarm_allocation_counter();
  CHECK(allocations == 0);
  REQUIRE(r.ok());
  CHECK(r.second_decay_free);
  CHECK(r.latency_estimated);
  CHECK(r.latency == Approx(truth.delay).margin(3 * r.latency_std + 1e-3));
  CHECK(r.wn == Approx(truth.w1).epsilon(0.01));
}
