// identify() with a second mode (IdentifyOptions::second_mode) on the hook-and-
// payload rig of sim/rig.hpp: the Lagrangian double pendulum with every
// trigonometric term, integrated by its own RK5(4), not the two-mode model the
// fit assumes. Checked: the rig's first_mode_share factors against two analytic
// sums, the fit noise-free and with noise against the two-mode Cramér–Rao bound
// (coverage of the reported std), and that automatic keeps the one-mode fit on
// a single pendulum.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "alloc_counter.hpp"
#include "swayless/estimate/identify.hpp"
#include "swayless/shaper/real_time_shaper.hpp"
#include "swayless/sim/cramer_rao.hpp"
#include "swayless/sim/rig.hpp"
#include "test_helpers.hpp"

using namespace swayless;

namespace {

// The rig's response to a velocity step at t = 0 (from rest; 240 mm/s: the
// shaper's first step on the example move; a ramp at `acceleration` mm/s², 0: a
// jump), sampled at 300 Hz to 0.6 s: the payload relative to the trolley
// (noise-free) and the trolley. Or with the step at `step_at` s, the first mode
// swinging `swing` mm (phase 0) from t = 0, to `samples` / 300 s.
struct RigLog {
  std::vector<double> t, y, trolley;
  double wn = 0, zeta = 0, w2 = 0, first_mode_share = 1;
};

RigLog rig_step(const RigParameters<double>& p, double speed = 240, double acceleration = 0, double step_at = 0,
                double swing = 0, int samples = 180) {
  RigOptions<double> tight;
  tight.relative_tolerance = 1e-11;
  tight.absolute_tolerance = 1e-12;
  PendulumRig<double> rig(p, tight);
  if (swing != 0) rig.swing(swing, 0.0);
  const auto motion = PiecewiseLinearVelocity<double>::staircase({step_at}, {speed}, acceleration);
  RigLog log;
  for (int k = 0; k <= samples; ++k) {
    const double t = k / 300.0;
    rig.advance_to(t, motion);
    log.t.push_back(t);
    log.y.push_back(rig.relative_position());
    log.trolley.push_back(motion.position(t));
  }
  const RigLinearisation<double>& lin = rig.linearisation();
  log.wn = std::hypot(lin.decay_rate(0), lin.damped_frequency(0));
  log.zeta = lin.damping_ratio(0);
  if (lin.mode_count() > 1) log.w2 = std::hypot(lin.decay_rate(1), lin.damped_frequency(1));
  log.first_mode_share = lin.share(0);
  return log;
}

// The default rig (ω1 = 4.34, ω2 = 20.0 rad/s) with air drag giving the first mode ζ = 0.01.
RigParameters<double> double_rig() {
  return with_first_mode_damping(RigParameters<double>{}, 0.01, DampingMechanism::absolute);
}

IdentifyOptions<double> rig_options(SecondMode second) {
  IdentifyOptions<double> o;
  o.damping = DampingMechanism::absolute;  // the rig's air drag, declared
  o.initial_state = InitialState::rest;
  o.offset_known = false;
  o.second_mode = second;
  return o;
}

std::vector<double> noisy(const std::vector<double>& y, double sigma, double offset, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0, sigma);
  std::vector<double> out(y);
  for (double& v : out) v += offset + n(rng);
  return out;
}

}  // namespace

TEST_CASE("rig: the first_mode_share factors sum to 1 and give the static deflection", "[rig][second-mode]") {
  // Γ1 + Γ2 = 1 (a velocity jump: r' = −Δv) and Σ Γk / ωk² = (l1 + l2) / g (a
  // constant acceleration a tilts both links by a / g), for three geometries.
  for (const double l2 : {120.0, 300.0, 40.0}) {
    RigParameters<double> p;
    p.sling_length = l2;
    const RigLinearisation<double> lin(p);
    const double g1 = lin.share(0), g2 = lin.share(1);
    const double w1 = lin.natural_frequency(0), w2 = lin.natural_frequency(1);
    INFO("l2 " << l2 << ": Gamma " << g1 << ", " << g2);
    CHECK(std::abs(g1 + g2 - 1) < 1e-12);
    CHECK(std::abs(g1 / (w1 * w1) + g2 / (w2 * w2) - (p.cable_length + l2) / p.gravity) <
          1e-12 * (p.cable_length + l2) / p.gravity);
  }
  CHECK(RigLinearisation<double>(RigParameters<double>{}).share(0) == Approx(1.0494).epsilon(1e-4));
  CHECK(RigLinearisation<double>(RigParameters<double>::single_pendulum(500)).share(0) == 1.0);
}

TEST_CASE("rig: the payload's share of the first mode is fixed by the two frequencies (the chain)",
          "[rig][second-mode]") {
  // Σ Γk ωk² = 0 (the payload's jerk after a velocity step is 0), so Γ1 =
  // ω2² / (ω2² − ω1²), the model of SecondModeShare::chain: held against the
  // rig's mode shapes (RigLinearisation, from its Lagrangian) over lengths and
  // mass ratios spanning real cranes.
  int cases = 0;
  for (const double l1 : {100.0, 400.0, 1000.0})
    for (const double l2 : {10.0, 120.0, 1000.0})
      for (const double ratio : {0.03, 0.3, 3.0}) {  // hook mass / payload mass
        RigParameters<double> p;
        p.cable_length = l1;
        p.sling_length = l2;
        p.hook_mass = ratio * p.payload_mass;
        const RigLinearisation<double> lin(p);
        const double w1 = lin.natural_frequency(0), w2 = lin.natural_frequency(1);
        const double g1 = lin.share(0), g2 = lin.share(1);
        INFO("l1 " << l1 << " l2 " << l2 << " m1/m2 " << ratio << ": Gamma1 " << g1 << ", w1 " << w1 << ", w2 " << w2);
        CHECK(std::abs(g1 * w1 * w1 + g2 * w2 * w2) <= 1e-9 * w2 * w2);
        CHECK(std::abs(detail::TwoModeProblem<double>::chain_share(w1, w2) - g1) <= 1e-9 * g1);
        ++cases;
      }
  CHECK(cases == 27);
}

TEST_CASE("identify: two modes on the double-pendulum rig, noise-free", "[identify][second-mode]") {
  // 24 mm/s (2.4 mm of swing): the rig is linear to ~1e-6; at 240 mm/s (55 mm)
  // its nonlinearity shifts the swing's frequency by ~0.3 % (the single
  // pendulum's one-mode fit shows the same 0.29 %)
  for (const double speed : {24.0, 240.0}) {
    const RigLog log = rig_step(double_rig(), speed);
    const std::vector<double> y = noisy(log.y, 0, 55, 1);
    const auto one = identify(log.t, y, log.trolley, rig_options(SecondMode::off));
    const auto two = identify(log.t, y, log.trolley, rig_options(SecondMode::on));
    INFO("speed " << speed << ": one mode: wn " << one.wn << "; two modes: wn " << two.wn << " +- " << two.wn_std
                  << ", w2 " << two.second_wn << ", Gamma1 " << two.first_mode_share << " (rig: wn " << log.wn
                  << ", w2 " << log.w2 << ", Gamma1 " << log.first_mode_share << ")");
    REQUIRE(one.ok());
    REQUIRE(two.ok());
    CHECK_FALSE(one.second_mode);
    CHECK(two.second_mode);
    const bool linear = speed < 100;
    // the one-mode fit with the gain held at 1 is biased by Γ1 ≠ 1; the two-mode fit is not
    CHECK(swayless_test::rel_err(one.wn, log.wn) > 0.03);
    CHECK(swayless_test::rel_err(two.wn, log.wn) < (linear ? 1e-4 : 5e-3));
    CHECK(swayless_test::rel_err(two.second_wn, log.w2) < (linear ? 1e-3 : 0.02));
    CHECK(std::abs(two.first_mode_share - log.first_mode_share) < (linear ? 1e-4 : 2e-3));
    CHECK(std::abs(two.offset - 55) < (linear ? 1e-3 : 0.05));
    CHECK(two.parameters == 4);  // ω1, ζ1, ω2, offset; Γ1 = ω2² / (ω2² − ω1²) (the chain)
    // the gain estimated too: g free, g = 1
    IdentifyOptions<double> o = rig_options(SecondMode::on);
    o.scale_known = false;
    const auto free_gain = identify(log.t, y, log.trolley, o);
    REQUIRE(free_gain.ok());
    CHECK(free_gain.parameters == 5);
    CHECK(swayless_test::rel_err(free_gain.wn, log.wn) < (linear ? 1e-4 : 5e-3));
    CHECK(std::abs(free_gain.scale - 1) < (linear ? 1e-3 : 0.02));
    CHECK(std::abs(free_gain.first_mode_share - log.first_mode_share) < (linear ? 1e-3 : 5e-3));
    // the free shares: Γ1 (and with the gain, g Γ1 and g Γ2) linear parameters
    for (const bool scale_known : {true, false}) {
      IdentifyOptions<double> f = rig_options(SecondMode::on);
      f.second_mode_share = SecondModeShare::free;
      f.scale_known = scale_known;
      const auto free_share = identify(log.t, y, log.trolley, f);
      REQUIRE(free_share.ok());
      CHECK(free_share.parameters == (scale_known ? 5 : 6));
      CHECK(swayless_test::rel_err(free_share.wn, log.wn) < (linear ? 1e-4 : 5e-3));
      CHECK(std::abs(free_share.first_mode_share - log.first_mode_share) < (linear ? 1e-3 : 5e-3));
    }
  }
}

TEST_CASE("identify: two modes behind a ramping drive, noise-free: the true basin", "[identify][second-mode]") {
  // crane_driver's first step (60 mm/s) ramped by the drive, the offset known
  // (as crane_driver has it) or not. At 1500 and 2000 mm/s² with the offset
  // known the one-mode fit is 9 % low with ζ̂ = −0.10, and a search over ω2 with
  // (ω1, ζ1) held there fitted ω̂2 = 47 rad/s and ω̂1 +2.35 / +2.22 % (the true
  // ω2: 20.0); the grid over (ω1, ω2) finds the true basin in every case (0.02 %)
  for (const double acceleration : {800.0, 1500.0, 2000.0, 5000.0})
    for (const bool offset_known : {true, false}) {
      const RigLog log = rig_step(double_rig(), 60, acceleration);
      IdentifyOptions<double> o = rig_options(SecondMode::automatic);
      o.offset_known = offset_known;
      const auto two = identify(log.t, log.y, log.trolley, o);
      INFO(acceleration << " mm/s^2, offset known " << offset_known << ": wn " << two.wn << ", w2 " << two.second_wn
                        << ", Gamma1 " << two.first_mode_share << " (rig: wn " << log.wn << ", w2 " << log.w2
                        << ", Gamma1 " << log.first_mode_share << ")");
      REQUIRE(two.ok());
      CHECK(two.second_mode);
      CHECK(swayless_test::rel_err(two.wn, log.wn) < 1e-3);
      CHECK(swayless_test::rel_err(two.second_wn, log.w2) < 5e-3);
      CHECK(std::abs(two.first_mode_share - log.first_mode_share) < 2e-3);
    }
}

TEST_CASE("identify: two modes with beta held at the midpoint, a ramping drive and a swing: the true basin",
          "[identify][second-mode]") {
  // rig_targets.py's "all at once" log at 300 Hz: the rig's damping on the swing
  // (beta = 0) not declared (midpoint held), a 6 mm first-mode swing watched for
  // 1.0 s, then the 60 mm/s step ramped at 800 mm/s^2; 0.5 mm noise, offset 55 mm
  // unknown. The one-mode fit's zeta-hat is 0.03-0.05 (truth 0.01): it absorbs the
  // second mode, the more so with beta tied to it. The two-mode grid at that
  // zeta-hat alone put both starts at w2 = 43-94 rad/s in 12 of these 12 seeds
  // (wn-hat +0.05 to +3.3 %); with the grid at zeta1 = 0 too, 8 of 12 found the
  // true basin (20 rad/s).
  const RigLog log = rig_step(with_first_mode_damping(RigParameters<double>{}, 0.01, DampingMechanism::relative), 60,
                              800, 1.0, 6.0, 480);
  IdentifyOptions<double> o;
  o.damping = DampingMechanism::midpoint;
  o.initial_state = InitialState::estimate;
  o.offset_known = false;
  o.second_mode = SecondMode::on;
  const int runs = 12;
  int in_basin = 0;
  for (int s = 0; s < runs; ++s) {
    const auto r = identify(log.t, noisy(log.y, 0.5, 55, 2000 + static_cast<unsigned>(s)), log.trolley, o);
    INFO("seed " << s << ": w2-hat " << r.second_wn << " (rig " << log.w2 << ")");
    REQUIRE(r.ok());
    REQUIRE(r.second_mode);
    in_basin += std::abs(r.second_wn / log.w2 - 1) < 0.2;
  }
  INFO("the true basin in " << in_basin << " of " << runs << " seeds");
  CHECK(in_basin >= runs / 2);
}

TEST_CASE("identify: two modes with 0.5 mm noise: efficient, honest, Gamma1 recovered", "[identify][second-mode]") {
  // the first step of rig_targets.py's move (K v_max = 60 mm/s, 14 mm of swing)
  const RigLog log = rig_step(double_rig(), 60);
  // the two-mode bound at the rig's truth (ζ2 held at the first mode's decay rate)
  IdentifyOptions<double> o = rig_options(SecondMode::on);
  DrivenModeTruth<double> truth;
  truth.wn = log.wn;
  truth.zeta = log.zeta;
  truth.offset = 55;
  truth.second_wn = log.w2;
  truth.first_mode_share = log.first_mode_share;
  const double sigma = 0.5;
  const double crlb = cramer_rao_bound(log.t, log.trolley, o, truth, sigma).wn_std;
  DrivenModeTruth<double> one_truth = truth;
  one_truth.second_wn.reset();
  const double crlb_one = cramer_rao_bound(log.t, log.trolley, rig_options(SecondMode::off), one_truth, sigma).wn_std;
  const int runs = swayless_test::plant_count(60);
  double sum = 0, sum2 = 0, gamma_sum = 0;
  int covered = 0, selected = 0;
  for (int s = 0; s < runs; ++s) {
    const std::vector<double> y = noisy(log.y, sigma, 55, 1000 + static_cast<unsigned>(s));
    const auto r = identify(log.t, y, log.trolley, o);
    REQUIRE(r.ok());
    REQUIRE(r.second_mode);
    const double e = r.wn - log.wn;
    sum += e;
    sum2 += e * e;
    gamma_sum += r.first_mode_share;
    covered += std::abs(e) <= 1.96 * r.wn_std;
    IdentifyOptions<double> a = o;
    a.second_mode = SecondMode::automatic;
    selected += identify(log.t, y, log.trolley, a).second_mode;
  }
  const double n = runs, bias = sum / n, rms = std::sqrt(sum2 / n), coverage = covered / n;
  INFO("two-mode CRLB " << 100 * crlb / log.wn << " % (one-mode " << 100 * crlb_one / log.wn << " %), RMS error "
                        << 100 * rms / log.wn << " %, bias " << 100 * bias / log.wn << " %, coverage " << coverage
                        << ", mean Gamma1 " << gamma_sum / n << " (rig " << log.first_mode_share
                        << "), automatic chose " << selected << "/" << runs);
  CHECK(crlb > crlb_one);  // the second mode's parameters cost information
  // near-efficient: the RMS error (bias included) within 1.3 of the bound. The
  // non-linear fit on 0.6 s has a finite-sample bias (+1.3 % here, +1.25 % over
  // 400 runs, with ζ̂1 high: the ω̂1–ζ̂1 correlation after one step), so the
  // mean is not checked against the bound.
  CHECK(rms <= 1.3 * crlb);
  CHECK(coverage >= 0.85);
  CHECK(std::abs(gamma_sum / n - log.first_mode_share) < 0.01);
  // automatic's power on this rig: the one-mode bias (−5 %) against the
  // test's σ (√(σ²two − σ²one) ≈ 1.5 %) is a noncentrality of ~12 for χ²₁
  CHECK(selected >= runs / 2);
}

TEST_CASE("identify: automatic keeps the one-mode fit on a single pendulum", "[identify][second-mode]") {
  const RigLog log = rig_step(
      with_first_mode_damping(RigParameters<double>::single_pendulum(521.0), 0.01, DampingMechanism::absolute), 60);
  const int runs = swayless_test::plant_count(60);
  int selected = 0;
  for (int s = 0; s < runs; ++s) {
    const std::vector<double> y = noisy(log.y, 0.5, 55, 2000 + static_cast<unsigned>(s));
    const auto off = identify(log.t, y, log.trolley, rig_options(SecondMode::off));
    const auto automatic = identify(log.t, y, log.trolley, rig_options(SecondMode::automatic));
    REQUIRE(off.ok());
    REQUIRE(automatic.ok());
    if (automatic.second_mode) {
      ++selected;
      continue;
    }
    // not selected: the one-mode fit, to the last bit
    CHECK(automatic.wn == off.wn);
    CHECK(automatic.wn_std == off.wn_std);
    CHECK(automatic.parameters == off.parameters);
  }
  INFO("automatic chose two modes in " << selected << " of " << runs << " runs");
  // the share's resolution is a one-sided 1 % test (the bias test's 5 % on top),
  // with the search over ω2
  CHECK(selected <= std::max(2, runs / 20));
}

TEST_CASE("ModeIdentifier: the two-mode fit without allocating; its option is checked", "[identify][second-mode]") {
  const RigLog log = rig_step(double_rig());
  const std::vector<double> y = noisy(log.y, 0.5, 55, 7);
  ModeIdentifier<double> id(1000);
  for (std::size_t k = 0; k < log.t.size(); ++k) REQUIRE(id.push(log.t[k], y[k], log.trolley[k]));
  IdentifyOptions<double> o = rig_options(SecondMode::on);
  o.outlier_threshold = 4.5;
  swayless_test::arm_allocation_counter();
  const auto r = id.fit(o);
  o.second_mode = SecondMode::automatic;
  const auto a = id.fit(o);
  const long allocations = swayless_test::disarm_allocation_counter();
  CHECK(allocations == 0);
  CHECK(r.ok());
  CHECK(a.ok());
  o.second_mode = static_cast<SecondMode>(7);
  try {
    identify(log.t, y, log.trolley, o);
    FAIL("no exception");
  } catch (const std::invalid_argument& e) {
    CHECK(std::string(e.what()) == "identify: second_mode must be off, on or automatic, got 7");
  }
  o.second_mode = SecondMode::on;
  o.second_mode_share = static_cast<SecondModeShare>(5);
  CHECK_THROWS_WITH(identify(log.t, y, log.trolley, o), "identify: second_mode_share must be chain or free, got 5");
  CHECK(std::string(to_string(SecondModeShare::chain)) == "chain");
  CHECK(std::string(to_string(SecondModeShare::free)) == "free");
  ShaperConfig<double> c = ShaperConfig<double>::paper();
  c.second_mode_share = static_cast<SecondModeShare>(5);
  CHECK_THROWS_WITH(RealTimeShaper<double>(c), Catch::Contains("second_mode_share") && Catch::Contains("got 5"));
}
