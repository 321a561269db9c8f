// The drive's latency (IdentifyOptions::latency_fit, ShaperConfig::latency_fit):
// the swing sees the trolley's motion late. Checked against the analytic response
// of a delayed velocity step, a Cramér–Rao bound computed here by finite
// differences of that response (not the library's model), and the closed loop on
// the independent Lagrangian rig of sim/rig.hpp under a drive that executes every
// command late, with a quantised relative sensor and no encoder.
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

namespace latency_test {

using swayless_test::delayed_step_response;

struct DelayedLog {
  std::vector<double> t, relative, trolley;
};

/// 1 s of idle samples, then `after` s of the step's response, at `rate` Hz; the
/// trolley column is the commanded motion v·max(t, 0).
DelayedLog delayed_step_log(double wn, double zeta, double v, double delay, double rate, double after, double noise,
                            std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  DelayedLog log;
  for (int k = -static_cast<int>(rate); k <= static_cast<int>(after * rate); ++k) {
    const double t = k / rate;
    log.t.push_back(t);
    log.relative.push_back(delayed_step_response(t, wn, zeta, v, delay) + noise * gauss(rng));
    log.trolley.push_back(v * std::max(t, 0.0));
  }
  return log;
}

IdentifyOptions<double> relative_damping_options() {
  IdentifyOptions<double> o;
  o.damping = DampingMechanism::relative;
  o.initial_state = InitialState::rest;
  o.offset_known = true;
  return o;
}

/// The CRLB of ωn with (ωn, ζ, latency) unknown, from central differences of
/// delayed_step_response (σ the noise).
double crlb_wn(const DelayedLog& log, double wn, double zeta, double v, double delay, double sigma) {
  const double p[3] = {wn, zeta, delay}, step[3] = {1e-6 * wn, 1e-6, 1e-7};
  Eigen::MatrixXd J(static_cast<Eigen::Index>(log.t.size()), 3);
  for (int j = 0; j < 3; ++j) {
    double hi[3] = {p[0], p[1], p[2]}, lo[3] = {p[0], p[1], p[2]};
    hi[j] += step[j];
    lo[j] -= step[j];
    for (std::size_t k = 0; k < log.t.size(); ++k)
      J(static_cast<Eigen::Index>(k), j) = (delayed_step_response(log.t[k], hi[0], hi[1], v, hi[2]) -
                                            delayed_step_response(log.t[k], lo[0], lo[1], v, lo[2])) /
                                           (2 * step[j]);
  }
  const Eigen::Matrix3d fisher = J.transpose() * J / (sigma * sigma);
  return std::sqrt(fisher.inverse()(0, 0));
}

/// A single pendulum of `length` mm, damping ratio `zeta` on the swing.
RigParameters<double> pendulum(double length, double zeta) {
  return with_first_mode_damping(RigParameters<double>::single_pendulum(length), zeta, DampingMechanism::relative);
}

}  // namespace latency_test

using namespace latency_test;

TEST_CASE("latency declared: a delayed step fitted exactly; undeclared, wn is far off", "[identify][latency]") {
  const double wn = 3.262, zeta = 0.002, v = 150;
  // the delay a whole number of samples: the delayed input is exact at every sample
  const DelayedLog log = delayed_step_log(wn, zeta, v, 0.04, 100, 0.96, 0, 1);
  IdentifyOptions<double> o = relative_damping_options();
  o.latency = 0.04;
  const IdentifyResult<double> r = identify(log.t, log.relative, log.trolley, o);
  REQUIRE(r.ok());
  CHECK(r.wn == Approx(wn).epsilon(1e-8));
  CHECK(r.zeta == Approx(zeta).margin(1e-8));
  CHECK(r.latency == 0.04);
  CHECK(r.latency_std == 0);
  CHECK_FALSE(r.latency_estimated);
  // between samples (45 ms at 100 Hz): the input's break spread over one interval
  const DelayedLog between = delayed_step_log(wn, zeta, v, 0.045, 100, 0.96, 0, 1);
  o.latency = 0.045;
  const IdentifyResult<double> b = identify(between.t, between.relative, between.trolley, o);
  REQUIRE(b.ok());
  CHECK(b.wn == Approx(wn).epsilon(2e-4));
  o.latency = 0;
  const IdentifyResult<double> none = identify(between.t, between.relative, between.trolley, o);
  REQUIRE(none.ok());
  CHECK(std::abs(none.wn / wn - 1) > 0.05);  // the latency ignored: several per cent off
}

TEST_CASE("latency estimated: noise-free, the latency and wn recovered", "[identify][latency]") {
  const double wn = 3.262, zeta = 0.002, v = 150;
  for (const double delay : {0.0, 0.013, 0.045, 0.08, 0.149}) {
    const DelayedLog log = delayed_step_log(wn, zeta, v, delay, 100, 0.96, 0, 1);
    IdentifyOptions<double> o = relative_damping_options();
    o.latency_fit = LatencyFit::estimated;
    const IdentifyResult<double> r = identify(log.t, log.relative, log.trolley, o);
    INFO("delay " << delay << ": latency " << r.latency << " +- " << r.latency_std << ", wn " << r.wn);
    REQUIRE(r.ok());
    CHECK(r.latency_estimated);
    CHECK(r.latency == Approx(delay).margin(2e-4));
    CHECK(r.wn == Approx(wn).epsilon(5e-4));
  }
}

TEST_CASE("latency estimated, 0.5 mm noise: efficient (the CRLB with the latency unknown) and honest",
          "[identify][latency][noise]") {
  const double wn = 3.262, zeta = 0.002, v = 150, delay = 0.045, sigma = 0.5;
  const DelayedLog truth = delayed_step_log(wn, zeta, v, delay, 100, 0.96, 0, 1);
  const double bound = crlb_wn(truth, wn, zeta, v, delay, sigma);
  std::vector<double> wn_hat, reported;
  int covered = 0, latency_covered = 0;
  const int seeds = 40;
  for (int seed = 1; seed <= seeds; ++seed) {
    const DelayedLog log = delayed_step_log(wn, zeta, v, delay, 100, 0.96, sigma, static_cast<std::uint64_t>(seed));
    IdentifyOptions<double> o = relative_damping_options();
    o.latency_fit = LatencyFit::automatic;
    const IdentifyResult<double> r = identify(log.t, log.relative, log.trolley, o);
    REQUIRE(r.ok());
    CHECK(r.latency_estimated);  // 45 ms on a 46 mm swing: far above the test's threshold
    wn_hat.push_back(r.wn);
    reported.push_back(r.wn_std);
    if (std::abs(r.wn - wn) <= 1.96 * r.wn_std) ++covered;
    if (std::abs(r.latency - delay) <= 1.96 * r.latency_std) ++latency_covered;
  }
  double mean = 0;
  for (const double w : wn_hat) mean += w / seeds;
  double var = 0;
  for (const double w : wn_hat) var += (w - mean) * (w - mean) / (seeds - 1);
  double mean_reported = 0;
  for (const double s : reported) mean_reported += s / seeds;
  INFO("CRLB " << bound << ", scatter " << std::sqrt(var) << ", reported " << mean_reported << ", bias " << mean - wn
               << ", covered " << covered << "/" << seeds << ", latency covered " << latency_covered);
  CHECK(std::sqrt(var) / bound == Approx(1).margin(0.3));  // 40 seeds: s/σ within ±22 % at 95 %
  CHECK(mean_reported / bound == Approx(1).margin(0.15));
  CHECK(std::abs(mean - wn) < 3 * bound / std::sqrt(double(seeds)) + 1e-4 * wn);
  CHECK(covered >= 34);
  CHECK(latency_covered >= 34);
}

TEST_CASE("latency automatic: no latency in the log, the declared fit unchanged", "[identify][latency]") {
  const double wn = 3.262, zeta = 0.002, v = 150;
  int kept = 0;
  for (int seed = 1; seed <= 40; ++seed) {
    const DelayedLog log = delayed_step_log(wn, zeta, v, 0, 100, 0.96, 0.5, static_cast<std::uint64_t>(seed));
    IdentifyOptions<double> o = relative_damping_options();
    const IdentifyResult<double> declared = identify(log.t, log.relative, log.trolley, o);
    o.latency_fit = LatencyFit::automatic;
    const IdentifyResult<double> r = identify(log.t, log.relative, log.trolley, o);
    REQUIRE(r.ok());
    CHECK(std::isfinite(r.latency_statistic));
    if (r.latency_estimated) {
      ++kept;
      continue;
    }
    CHECK(r.wn == declared.wn);
    CHECK(r.wn_std == declared.wn_std);
    CHECK(r.latency == 0);
  }
  CHECK(kept <= 2);  // the test's level is 0.1 % (and the latency is at its bound 0)
}

TEST_CASE("latency options are checked; ModeIdentifier estimates it without allocating", "[identify][latency]") {
  const DelayedLog log = delayed_step_log(3.262, 0.002, 150, 0.045, 100, 0.96, 0.5, 3);
  IdentifyOptions<double> o = relative_damping_options();
  o.latency = -0.01;
  CHECK_THROWS_WITH(identify(log.t, log.relative, log.trolley, o),
                    Catch::Contains("latency (s)") && Catch::Contains("-0.01"));
  o.latency = std::nan("");
  CHECK_THROWS_WITH(identify(log.t, log.relative, log.trolley, o), Catch::Contains("latency (s)"));
  o.latency = 0;
  o.max_latency = 0;
  CHECK_THROWS_WITH(identify(log.t, log.relative, log.trolley, o), Catch::Contains("max_latency (s)"));
  o.max_latency = 0.15;
  o.latency_fit = static_cast<LatencyFit>(7);
  CHECK_THROWS_WITH(identify(log.t, log.relative, log.trolley, o), Catch::Contains("latency_fit"));
  ShaperConfig<double> c;
  c.latency = -1;
  CHECK_THROWS_WITH(RealTimeShaper<double>(c), Catch::Contains("latency (s)"));
  c.latency = 0;
  c.max_latency = 20;
  CHECK_THROWS_WITH(RealTimeShaper<double>(c), Catch::Contains("max_latency (s)") && Catch::Contains("20"));

  // the simulation's late drive and quantised sensor
  ManeuverOptions<double> mo;
  mo.drive_latency = 0.05;
  CHECK_THROWS_WITH(simulate_maneuver(LinearModePlant<double>(4.273, 0.01), ShaperConfig<double>{}, mo),
                    Catch::Contains("drive_latency") && Catch::Contains("RigPlant"));
  mo.drive_latency = -0.01;
  CHECK_THROWS_WITH(simulate_maneuver(RigPlant<double>(pendulum(540, 0.01), 0), ShaperConfig<double>{}, mo),
                    Catch::Contains("drive_latency (s)") && Catch::Contains("-0.01"));
  mo.drive_latency = 0;
  mo.quantisation = std::nan("");
  CHECK_THROWS_WITH(simulate_maneuver(RigPlant<double>(pendulum(540, 0.01), 0), ShaperConfig<double>{}, mo),
                    Catch::Contains("quantisation"));

  o.latency_fit = LatencyFit::automatic;
  ModeIdentifier<double> id(log.t.size());
  for (std::size_t k = 0; k < log.t.size(); ++k) id.push(log.t[k], log.relative[k], log.trolley[k]);
  const IdentifyResult<double> expected = identify(log.t, log.relative, log.trolley, o);
  swayless_test::arm_allocation_counter();
  const IdentifyResult<double> r = id.fit(o);
  const long allocations = swayless_test::disarm_allocation_counter();
  CHECK(allocations == 0);
  REQUIRE(r.ok());
  CHECK(r.latency_estimated);
  CHECK(r.wn == expected.wn);
  CHECK(r.latency == expected.latency);
  // the stored column is restored: a declared fit after it is the declared fit
  o.latency_fit = LatencyFit::declared;
  CHECK(id.fit(o).wn == identify(log.t, log.relative, log.trolley, o).wn);
}

TEST_CASE("the shaper's defaults under a drive latency nobody declared (a crane of the public dataset)",
          "[shaper][latency][rig]") {
  // the rig of docs/real_rigs.md: ωn 3.262 rad/s (0.922 m), the 1.41 mm angle
  // encoder at 100 Hz, no trolley encoder, the drive executing every command
  // late, anywhere in 0–80 ms; the defaults with K, v_max and distance only
  const double length = 9810.0 / (3.262 * 3.262);
  std::vector<double> errors, reductions;
  const int seeds = 6;
  for (int seed = 1; seed <= seeds; ++seed) {
    const double latency = 0.08 * (seed - 1) / (seeds - 1);
    RigPlant<double> plant(pendulum(length, 0.002), 0);
    ShaperConfig<double> config;
    config.K = 0.25;
    config.v_max = 150;
    config.distance = 1000;
    ManeuverOptions<double> mo;
    mo.sample_rate = 100;
    mo.quantisation = 1.41;
    mo.noise = 0.2;
    mo.seed = static_cast<std::uint64_t>(seed);
    mo.listen = 1.0;
    mo.drive_latency = latency;
    const ManeuverResult<double> r = simulate_maneuver(plant, config, mo);
    const auto& lin = plant.rig().linearisation();
    const double wn = std::hypot(lin.decay_rate(0), lin.damped_frequency(0));
    // the unshaped pulse's first mode (the same rig, the same drive latency)
    PendulumRig<double> pulse_rig = plant.rig();
    const double start = r.lock.step_time + latency;
    const auto motion = PiecewiseLinearVelocity<double>::staircase({start, start + 1000 / 150.0}, {150.0, 0.0}, 0);
    pulse_rig.advance_to(motion.times().back() + 5e-4, motion);
    const double pulse = pulse_rig.modal_amplitudes()[0];
    INFO("latency " << latency << ": fault " << to_string(r.lock.fault) << ", lock " << r.lock.elapsed << " s ("
                    << to_string(r.lock.reason) << "), wn " << r.lock.estimate.wn << " / " << wn << ", latency "
                    << r.lock.identified.latency << " +- " << r.lock.identified.latency_std << ", final "
                    << r.final_trolley_position << ", left " << r.mode_residual[0] << " of " << pulse);
    REQUIRE(r.lock.fault == ShaperFault::ok);
    CHECK(r.phase == ShaperPhase::finished);
    CHECK(std::abs(r.final_trolley_position - 1000) <= 0.5);
    errors.push_back(std::abs(r.lock.estimate.wn / wn - 1));
    reductions.push_back(1 - r.mode_residual[0] / pulse);
    CHECK(reductions.back() >= 0.97);
  }
  std::sort(errors.begin(), errors.end());
  std::sort(reductions.begin(), reductions.end());
  CHECK(errors[seeds / 2] <= 0.01);
  CHECK(reductions[seeds / 2] >= 0.99);
}
