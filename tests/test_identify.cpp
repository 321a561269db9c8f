// identify(): the mode driven by a measured trolley motion, checked against a rig
// simulated here apart from the library (RK4 on the continuous trolley motion,
// not the exact discretisation of driven_mode.hpp), and its noise behaviour
// against the Cramér–Rao bound of the model fitted.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <functional>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "alloc_counter.hpp"
#include "swayless/common/levenberg_marquardt.hpp"
#include "swayless/estimate/identify.hpp"
#include "swayless/sim/cramer_rao.hpp"
#include "test_helpers.hpp"

using namespace swayless;

namespace {

// Trolley motion with analytic position, velocity and acceleration; `breaks`
// are the times where the acceleration jumps (the integrator steps onto them).
struct Motion {
  std::function<double(double)> x, v, a;
  std::vector<double> breaks;
};

// The same motion, with the trolley standing still before t = 0 (a pre-roll).
Motion after_rest(const Motion& m) {
  Motion r;
  r.x = [m](double t) { return t < 0 ? 0.0 : m.x(t); };
  r.v = [m](double t) { return t < 0 ? 0.0 : m.v(t); };
  r.a = [m](double t) { return t < 0 ? 0.0 : m.a(t); };
  r.breaks = m.breaks;
  r.breaks.push_back(0.0);
  return r;
}

// Sample times k/rate from `from` (≤ 0) to `to`, with t = 0 a sample.
std::vector<double> grid_times(double rate, double from, double to) {
  std::vector<double> t;
  for (long k = static_cast<long>(std::ceil(from * rate - 1e-9)); k <= static_cast<long>(to * rate + 1e-9); ++k)
    t.push_back(static_cast<double>(k) / rate);
  return t;
}

// A velocity step V at t = 0 (the trolley was stopped before).
Motion ideal_step(double V) {
  return {[=](double t) { return V * t; }, [=](double) { return V; }, [](double) { return 0.0; }, {}};
}

// Constant acceleration A up to speed V, then cruise (the ramp of a drive).
Motion ramp(double V, double A) {
  const double tr = V / A;
  return {[=](double t) { return t < tr ? 0.5 * A * t * t : 0.5 * A * tr * tr + V * (t - tr); },
          [=](double t) { return t < tr ? A * t : V; },
          [=](double t) { return t < tr ? A : 0.0; },
          {tr}};
}

// Jerk-limited S-curve: a = A (1 − cos(2π t/Ta)) / 2 for t < Ta, then cruise.
Motion s_curve(double A, double Ta) {
  const double w = 2 * M_PI / Ta;
  const auto v = [=](double t) { return t < Ta ? 0.5 * A * (t - std::sin(w * t) / w) : 0.5 * A * Ta; };
  const auto x = [=](double t) {
    if (t < Ta) return 0.5 * A * (0.5 * t * t + (std::cos(w * t) - 1) / (w * w));
    return 0.5 * A * 0.5 * Ta * Ta + 0.5 * A * Ta * (t - Ta);
  };
  return {x, v, [=](double t) { return t < Ta ? 0.5 * A * (1 - std::cos(w * t)) : 0.0; }, {Ta}};
}

// A random smooth motion: velocity a sum of three sinusoids (moving at t = 0).
Motion random_motion(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::array<double, 3> amp{}, w{}, ph{};
  for (int i = 0; i < 3; ++i) {
    amp[i] = 40 + 80 * u(rng);
    w[i] = 0.5 + 6 * u(rng);
    ph[i] = 2 * M_PI * u(rng);
  }
  return {[=](double t) {
            double s = 0;
            for (int i = 0; i < 3; ++i) s += amp[i] / w[i] * (std::cos(ph[i]) - std::cos(w[i] * t + ph[i]));
            return s;
          },
          [=](double t) {
            double s = 0;
            for (int i = 0; i < 3; ++i) s += amp[i] * std::sin(w[i] * t + ph[i]);
            return s;
          },
          [=](double t) {
            double s = 0;
            for (int i = 0; i < 3; ++i) s += amp[i] * w[i] * std::cos(w[i] * t + ph[i]);
            return s;
          },
          {}};
}

struct Rig {
  double jump_at_zero = 0;  // r' jumps by this at t = 0 (a velocity step of the trolley: −V)
  double wn = 4.273, zeta = 0.01;
  double beta_fraction = 1;  // β = fraction · 2ζωn
  double r0 = 0, v0 = 0;     // r(0), r'(0⁺)
  double gain = 1, offset = 0;
};

struct Log {
  std::vector<double> t, y, trolley;
};

// RK4 with step ≤ 1e-4 s between samples of r'' + 2ζωn r' + ωn² r = −a − β v.
// For the ideal step r'(0⁺) includes the −V jump (given in rig.v0 by the caller).
Log simulate(const Rig& rig, const Motion& m, const std::vector<double>& times, double noise = 0,
             std::uint64_t seed = 1) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss(0, 1);
  const double beta = rig.beta_fraction * 2 * rig.zeta * rig.wn;
  // The input is evaluated a hair inside each step, so that a step ending on a
  // break sees the acceleration before the jump (its left limit), not after.
  double step_start = 0;
  const auto f = [&](double t, double r, double v) {
    const double inside = step_start + (t - step_start) * (1 - 1e-9);
    return -2 * rig.zeta * rig.wn * v - rig.wn * rig.wn * r - m.a(inside) - beta * m.v(inside);
  };
  Log log;
  double r = rig.r0, v = rig.v0, t = times.front();
  for (const double tk : times) {
    while (t < tk) {
      double stop = tk;
      for (const double b : m.breaks)
        if (b > t && b < stop) stop = b;
      const double h = std::min(1e-4, stop - t);
      step_start = t;
      const double k1r = v, k1v = f(t, r, v);
      const double k2r = v + 0.5 * h * k1v, k2v = f(t + 0.5 * h, r + 0.5 * h * k1r, v + 0.5 * h * k1v);
      const double k3r = v + 0.5 * h * k2v, k3v = f(t + 0.5 * h, r + 0.5 * h * k2r, v + 0.5 * h * k2v);
      const double k4r = v + h * k3v, k4v = f(t + h, r + h * k3r, v + h * k3v);
      r += h / 6 * (k1r + 2 * k2r + 2 * k3r + k4r);
      v += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
      t = h == stop - t ? stop : t + h;
      if (t == 0 && times.front() < 0) v += rig.jump_at_zero;
    }
    t = tk;
    log.t.push_back(tk);
    log.y.push_back(rig.gain * r + rig.offset + noise * gauss(rng));
    log.trolley.push_back(m.x(tk));
  }
  return log;
}

DampingMechanism mechanism(double beta_fraction) {
  return beta_fraction == 1 ? DampingMechanism::absolute : DampingMechanism::relative;
}

}  // namespace

TEST_CASE("driven mode: the ideal step matches the analytic response of eq. 15-16", "[identify]") {
  // absolute damping, from rest: x = x_i + r is the paper's velocity-step response
  const double wn = 4.273, zeta = 0.05, V = 60;
  const auto t = swayless_test::sample_times(1.0 / 300, 1.5, 0.3, 3);
  std::vector<double> xi(t.size()), f(t.size()), fr(t.size()), fv(t.size());
  for (std::size_t k = 0; k < t.size(); ++k) xi[k] = V * t[k];
  driven_mode_responses(t.data(), xi.data(), t.size(), wn, zeta, 1.0, 0.0, f.data(), fr.data(), fv.data());
  double worst = 0;
  for (std::size_t k = 0; k < t.size(); ++k)
    worst = std::max(worst, std::abs(xi[k] + f[k] - swayless_test::velocity_step_response(t[k], wn, zeta, V)));
  INFO("worst |x - analytic| = " << worst << " mm");
  CHECK(worst < 1e-10);
}

TEST_CASE("identify: noise-free logs of an independent rig give wn to 1e-4", "[identify]") {
  struct Case {
    const char* name;
    Motion motion;
    double v0_jump;  // r'(0+) from a velocity jump at t = 0
    double trolley_velocity_at_start;
  };
  const std::vector<Case> cases = {
      {"ideal step", ideal_step(60), -60, 0},     {"ramp 500 mm/s2", ramp(240, 500), 0, 0},
      {"ramp 5000 mm/s2", ramp(240, 5000), 0, 0}, {"ramp 4800 mm/s2 (corner on a sample)", ramp(240, 4800), 0, 0},
      {"S-curve", s_curve(2000, 0.25), 0, 0},     {"random motion", random_motion(11), 0, 0},
  };
  double worst = 0;
  for (const auto& c : cases)
    for (const double beta_fraction : {1.0, 0.0})
      for (const double swing : {0.0, 10.0})
        for (const double wn : {1.0, 4.273, 10.0})
          for (const double zeta : {0.0, 0.03, 0.1}) {
            Rig rig;
            rig.wn = wn;
            rig.zeta = zeta;
            rig.beta_fraction = beta_fraction;
            rig.r0 = swing * std::cos(0.7);
            rig.v0 = c.v0_jump + swing * wn * std::sin(0.7);
            const double window = std::max(0.4 * 2 * M_PI / wn, 0.6);
            const auto times = swayless_test::sample_times(1.0 / 300, window, 0.0, 1);
            const Motion& m = c.motion;
            const Log log = simulate(rig, m, times);
            IdentifyOptions<double> o;
            o.damping = mechanism(beta_fraction);
            o.initial_state = swing != 0 ? InitialState::estimate : InitialState::rest;
            o.offset_known = true;
            o.initial_trolley_velocity = c.trolley_velocity_at_start;
            if (c.motion.v(0) != 0 && swing == 0) o.initial_trolley_velocity = c.v0_jump == 0 ? m.v(0) : 0;
            const auto r = identify(log.t, log.y, log.trolley, o);
            const double e = swayless_test::rel_err(r.wn, wn);
            INFO(c.name << " beta " << beta_fraction << " swing " << swing << " wn " << wn << " zeta " << zeta
                        << ": wn_hat " << r.wn << " zeta_hat " << r.zeta << " status " << to_string(r.status)
                        << " clamped " << r.damping_clamped << " iterations " << r.iterations << " noise "
                        << r.noise_std);
            CHECK(r.ok());
            CHECK(e <= 1e-4);
            CHECK(std::abs(r.zeta - zeta) <= 1e-3);
            worst = std::max(worst, e);
          }
  WARN("noise-free worst relative wn error over " << cases.size() * 36 << " logs: " << worst);
}

TEST_CASE("identify: with 1 mm noise, efficient and honest on every input", "[identify][noise]") {
  // σ = 1 mm at 300 Hz, lock 0.6 s after the step, ωn = 4.273, ζ = 0.01 (the
  // paper's rig); the first step is K·v_max = 60 mm/s through each drive.
  struct Input {
    const char* name;
    Motion motion;
    double v0_jump;
  };
  const std::vector<Input> inputs = {
      {"ideal step", ideal_step(60), -60}, {"ramp 2000 mm/s2", ramp(60, 2000), 0}, {"ramp 800 mm/s2", ramp(60, 800), 0},
      {"S-curve", s_curve(2000, 0.06), 0}, {"random motion", random_motion(5), 0},
  };
  // At least 3000 runs: the expected coverage is up to 0.967 where the clamped
  // runs are honest (measured with 20000 runs), so the 0.97 bound needs a standard
  // error of 0.0034. And more runs until 400 have ζ̂ < 0 (clamped to ζ = 0, the
  // subset the estimator treats differently): with 400 the standard error of
  // the subset's coverage is 0.013 at 0.93, so the assertion ≥ 0.90 below fails
  // with < 1 % probability for a true coverage of 0.93 (the lowest measured) and
  // catches a true 0.86 with > 99 %.
  const int runs = swayless_test::plant_count(3000), min_clamped = 400, max_runs = 12 * runs;
  const double sigma = 1.0;
  // A swinging payload is watched for 0.5 s before the step (a pre-roll): from
  // the post-step window alone its CRLB is 20-50 % of ωn (no estimator can help).
  const double pre_roll = 0.5;
  std::normal_distribution<double> gauss(0, 1);
  // ctest runs 6 of the 20 (input, damping, swing) combinations; all 20 with
  // SWAYLESS_TEST_FULL=1 (about 15 s).
  const bool full = std::getenv("SWAYLESS_TEST_FULL") != nullptr;
  const auto code_of = [](std::size_t input, double beta_fraction, double swing) {
    return static_cast<int>(input) * 4 + (beta_fraction == 1 ? 0 : 2) + (swing != 0 ? 1 : 0);
  };
  const auto in_short_run = [&](std::size_t input, double beta_fraction, double swing) {
    for (const int c : {0, 2, 9, 14, 16, 19})
      if (c == code_of(input, beta_fraction, swing)) return true;
    return false;
  };
  for (std::size_t input = 0; input < inputs.size(); ++input)
    for (const double beta_fraction : {1.0, 0.0})
      for (const double swing : {0.0, 6.0}) {
        if (!full && !in_short_run(input, beta_fraction, swing)) continue;
        const Input& in = inputs[input];
        Rig rig;
        rig.beta_fraction = beta_fraction;
        rig.r0 = swing * std::cos(2.0);
        rig.v0 = swing * rig.wn * std::sin(2.0);
        rig.offset = 55;
        const auto times = grid_times(300, swing != 0 ? -pre_roll : 0.0, 0.6);
        // the trolley's velocity jump at t = 0 is an impulse on r' (−Δv)
        if (swing != 0)
          rig.jump_at_zero = -in.motion.v(0);
        else
          rig.v0 += in.v0_jump;
        const Log clean = simulate(rig, swing != 0 ? after_rest(in.motion) : in.motion, times);
        // its own noise stream: the same runs with and without SWAYLESS_TEST_FULL
        std::mt19937_64 rng(2026 + static_cast<std::uint64_t>(code_of(input, beta_fraction, swing)));
        IdentifyOptions<double> o;
        o.damping = mechanism(beta_fraction);
        o.initial_state = swing != 0 ? InitialState::estimate : InitialState::rest;
        o.offset_known = false;
        if (swing == 0 && in.motion.v(0) != 0 && in.v0_jump == 0) o.initial_trolley_velocity = in.motion.v(0);
        DrivenModeTruth<double> truth;
        truth.wn = rig.wn;
        truth.zeta = rig.zeta;
        truth.offset = rig.offset;
        truth.initial_position = rig.r0;
        truth.initial_velocity = rig.v0;
        const double crlb = cramer_rao_bound(clean.t, clean.trolley, o, truth, sigma).wn_std;
        double sum = 0, sum2 = 0;
        int covered = 0, valid = 0, done = 0, projected = 0, projected_covered = 0;
        double projected_sum = 0, rho_sum = 0, zeta_std_sum = 0;
        for (; done < runs || (projected < min_clamped && done < max_runs); ++done) {
          std::vector<double> y = clean.y;
          for (double& v : y) v += sigma * gauss(rng);
          const auto r = identify(clean.t, y, clean.trolley, o);
          if (!r.ok()) continue;
          ++valid;
          rho_sum += r.wn_zeta_correlation;
          zeta_std_sum += r.zeta_std;
          const double e = r.wn - rig.wn;
          sum += e;
          sum2 += e * e;
          const bool in_interval = std::abs(e) <= 1.96 * r.wn_std;
          covered += in_interval;
          if (r.damping_clamped) {
            ++projected;
            projected_covered += in_interval;
            projected_sum += e;
          }
        }
        const double rmse = std::sqrt(sum2 / valid), bias = sum / valid;
        const double coverage = double(covered) / valid;
        const double projected_coverage = projected ? double(projected_covered) / projected : 1.0;
        std::ostringstream summary;
        summary << in.name << (beta_fraction == 1 ? ", absolute" : ", relative") << ", swing " << swing << ": CRLB "
                << crlb << " rad/s, rmse " << rmse << " (" << rmse / crlb << " x), bias " << bias / crlb
                << " x CRLB, coverage " << coverage << "; clamped " << projected << " covered " << projected_coverage
                << " bias " << (projected ? projected_sum / projected / crlb : 0.0) << " x CRLB; mean correlation "
                << rho_sum / valid << ", zeta / zeta_std " << rig.zeta / (zeta_std_sum / valid) << "; valid " << valid
                << "/" << done;
        INFO(summary.str());
        WARN(summary.str());
        CHECK(valid == done);
        CHECK(rmse <= 1.1 * crlb);
        CHECK(std::abs(bias) <= 0.3 * crlb);
        // The target is a coverage rate in [0.93, 0.97]; a sample of `valid` runs
        // is accepted if it is consistent with one (2.58 binomial standard errors
        // beyond each end, a 1 % test at each). The expected coverage reaches
        // 0.967 where the clamped runs' std is widened: a bare 0.97 bound on the
        // sample failed one SWAYLESS_TEST_FULL row at 0.9703 (3000+ runs).
        const double coverage_se = std::sqrt(0.95 * 0.05 / valid);
        CHECK(coverage >= 0.93 - 2.58 * coverage_se);
        CHECK(coverage <= 0.97 + 2.58 * coverage_se);
        // Within the runs with ζ̂ < 0 (ζ reported as 0, ω̂ the unconstrained fit's,
        // its std widened by clamped_damping_wn_std()); margin above.
        CHECK(projected >= min_clamped);
        CHECK(projected_coverage >= 0.90);
      }
}

TEST_CASE("identify: bad input names the argument and the value", "[identify][errors]") {
  const std::vector<double> t{0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7}, y(8, 0.0), xi{0, 6, 12, 18, 24, 30, 36, 42};
  IdentifyOptions<double> o;
  CHECK_THROWS_WITH(identify(t, std::vector<double>(7, 0.0), xi, o), Catch::Contains("same length"));
  auto bad_t = t;
  bad_t[3] = 0.1;
  CHECK_THROWS_WITH(identify(bad_t, y, xi, o), Catch::Contains("times[3]") && Catch::Contains("got 0.1"));
  auto nan_y = y;
  nan_y[2] = std::nan("");
  CHECK_THROWS_WITH(identify(t, nan_y, xi, o), Catch::Contains("relative[2]"));
  o.known_damping = 1.0;
  CHECK_THROWS_WITH(identify(t, y, xi, o), Catch::Contains("known damping ratio") && Catch::Contains("got 1"));
  o.known_damping.reset();
  o.window = std::make_pair(0.5, std::nan(""));
  CHECK_THROWS_WITH(identify(t, y, xi, o), Catch::Contains("window end"));
  o.window = std::make_pair(0.5, 0.55);
  CHECK_THROWS_WITH(identify(t, y, xi, o), Catch::Contains("samples inside the window"));
  o.window.reset();
  // no motion at all: nothing tells ωn; the fit says so instead of inventing one
  const auto r = identify(t, y, std::vector<double>(8, 0.0), o);
  CHECK_FALSE(r.ok());
}

namespace {

// A log of the rig with every nuisance parameter on (gain, offset, a swing
// watched for 0.2 s before a ramp), σ = 0.5 mm, with jittered sample times.
Log nuisance_log(std::uint64_t seed, double noise = 0.5) {
  Rig rig;
  rig.gain = 1.2;
  rig.offset = 55;
  rig.r0 = 6 * std::cos(1.0);
  rig.v0 = 6 * rig.wn * std::sin(1.0);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> jitter(-0.3e-3, 0.3e-3);
  std::vector<double> times;
  for (int k = -60; k <= 180; ++k) times.push_back(k / 300.0 + (k == 0 || k == -60 ? 0.0 : jitter(rng)));
  return simulate(rig, after_rest(ramp(60, 2000)), times, noise, seed);
}

IdentifyOptions<double> nuisance_options() {
  IdentifyOptions<double> o;
  o.damping = DampingMechanism::absolute;
  o.initial_state = InitialState::estimate;
  o.offset_known = false;
  o.scale_known = false;
  return o;
}

}  // namespace

TEST_CASE("ModeIdentifier: the fit of identify(), without allocating", "[identify][realtime]") {
  const Log log = nuisance_log(5);
  IdentifyOptions<double> o = nuisance_options();
  ModeIdentifier<double> id(1000);
  CHECK(id.capacity() == 1000);
  for (std::size_t k = 0; k < log.t.size(); ++k) REQUIRE(id.push(log.t[k], log.y[k], log.trolley[k]));
  CHECK(id.size() == log.t.size());
  // rejected samples: not after the previous one, a non-finite time or trolley
  CHECK_FALSE(id.push(log.t.back(), 0, 0));
  CHECK_FALSE(id.push(std::numeric_limits<double>::infinity(), 0, 0));
  CHECK_FALSE(id.push(log.t.back() + 1, 0, std::nan("")));
  CHECK(id.size() == log.t.size());

  swayless_test::arm_allocation_counter();
  const auto r = id.fit(o);
  const auto hinted = id.fit(o, 4.0);
  o.outlier_threshold = 4.5;
  const auto robust = id.fit(o);
  const long allocations = swayless_test::disarm_allocation_counter();
  CHECK(allocations == 0);

  // identify() on the same log: the same fit, to the last bit
  o.outlier_threshold = 0;
  const auto offline = identify(log.t, log.y, log.trolley, o);
  CHECK(r.ok());
  CHECK(r.wn == offline.wn);
  CHECK(r.wn_std == offline.wn_std);
  CHECK(r.scale == offline.scale);
  // the truth within its uncertainty; the hint changes nothing here
  INFO("wn " << r.wn << " +- " << r.wn_std << ", hinted " << hinted.wn << ", robust " << robust.wn << " ("
             << robust.outliers << " outliers)");
  CHECK(std::abs(r.wn - 4.273) <= 4 * r.wn_std);
  CHECK(std::abs(hinted.wn - r.wn) <= 1e-6 * r.wn);
  CHECK(std::abs(robust.wn - r.wn) <= 0.5 * r.wn_std);  // Gaussian noise: few samples rejected
  CHECK(robust.outliers <= 3);
  CHECK(robust.samples + robust.outliers == log.t.size());

  // a lost frame (non-finite relative) is stored for the trolley's input only
  ModeIdentifier<double> lossy(1000);
  std::size_t measured = 0;
  for (std::size_t k = 0; k < log.t.size(); ++k) {
    const bool lost = k % 10 == 3;
    REQUIRE(lossy.push(log.t[k], lost ? std::nan("") : log.y[k], log.trolley[k]));
    measured += !lost;
  }
  const auto dropped = lossy.fit(nuisance_options());
  CHECK(lossy.size() == log.t.size());
  CHECK(dropped.samples == measured);
  CHECK(std::abs(dropped.wn - r.wn) <= 0.5 * r.wn_std);
}

TEST_CASE("ModeIdentifier: a window, a hint far off, too few samples", "[identify][realtime]") {
  const Log log = nuisance_log(6, 0.0);
  IdentifyOptions<double> o = nuisance_options();
  ModeIdentifier<double> id(log.t.size());
  for (std::size_t k = 0; k < log.t.size(); ++k) id.push(log.t[k], log.y[k], log.trolley[k]);
  // the window's samples alone, as identify() of the cut log (noise-free: the truth)
  o.window = std::make_pair(-0.1, 0.5);
  const auto windowed = id.fit(o);
  std::vector<double> t, y, xi;
  for (std::size_t k = 0; k < log.t.size(); ++k)
    if (log.t[k] >= -0.1 && log.t[k] <= 0.5) {
      t.push_back(log.t[k]);
      y.push_back(log.y[k]);
      xi.push_back(log.trolley[k]);
    }
  IdentifyOptions<double> all = o;
  all.window.reset();
  const auto cut = identify(t, y, xi, all);
  CHECK(windowed.samples == t.size());
  CHECK(windowed.wn == cut.wn);
  CHECK(swayless_test::rel_err(windowed.wn, 4.273) <= 1e-4);
  // a hint three times too high does not pull the fit out of the global minimum
  o.window.reset();
  const auto far = id.fit(o, 3 * 4.273);
  CHECK(far.ok());
  CHECK(swayless_test::rel_err(far.wn, 4.273) <= 1e-4);
  // an empty window, or fewer samples than p + 2: too_short, nothing thrown
  o.window = std::make_pair(10.0, 11.0);
  const auto empty = id.fit(o);
  CHECK(empty.status == IdentifyStatus::too_short);
  CHECK(empty.samples == 0);
  o.window = std::make_pair(0.0, 6.5 / 300);  // 7 samples, p = 6
  CHECK(id.fit(o).status == IdentifyStatus::too_short);
  CHECK(std::string(to_string(IdentifyStatus::too_short)) == "too_short");
  id.clear();
  CHECK(id.size() == 0);
  CHECK(id.fit(nuisance_options()).status == IdentifyStatus::too_short);
  // capacity bounds
  CHECK_THROWS_WITH(ModeIdentifier<double>(7), Catch::Contains("capacity") && Catch::Contains("got 7"));
  CHECK_THROWS_AS(ModeIdentifier<double>(max_fit_capacity + 1), std::invalid_argument);
  ModeIdentifier<double> small(8);
  for (int k = 0; k < 8; ++k) CHECK(small.push(k, 0, 0));
  CHECK_FALSE(small.push(8, 0, 0));  // full
}

TEST_CASE("ModeIdentifier: outlier rejection drops the glitches and only them", "[identify][outliers]") {
  // 1 mm noise and six ±25 mm glitches (a marker lost for a frame)
  Log log = nuisance_log(7, 1.0);
  const std::vector<std::size_t> glitches = {30, 71, 112, 150, 190, 230};
  for (std::size_t i = 0; i < glitches.size(); ++i) log.y[glitches[i]] += i % 2 ? 25.0 : -25.0;
  Log clean = nuisance_log(7, 1.0);
  IdentifyOptions<double> o = nuisance_options();
  o.damping = DampingMechanism::absolute;
  const auto reference = identify(clean.t, clean.y, clean.trolley, o);
  const auto plain = identify(log.t, log.y, log.trolley, o);
  o.outlier_threshold = 4.5;
  const auto robust = identify(log.t, log.y, log.trolley, o);
  INFO("clean " << reference.wn << " +- " << reference.wn_std << ", with glitches " << plain.wn << " (noise "
                << plain.noise_std << "), rejected " << robust.wn << " (" << robust.outliers << " outliers, noise "
                << robust.noise_std << ")");
  CHECK(plain.outliers == 0);
  CHECK(robust.ok());
  CHECK(robust.outliers == glitches.size());
  CHECK(robust.samples == log.t.size() - glitches.size());
  CHECK(std::abs(robust.wn - reference.wn) <= 0.2 * reference.wn_std);
  CHECK(std::abs(robust.noise_std - reference.noise_std) <= 0.1 * reference.noise_std);
  CHECK(plain.noise_std > 2 * reference.noise_std);
}

TEST_CASE("clamped_damping_wn_std: no correlation or no clamp leaves the std alone", "[identify]") {
  CHECK(clamped_damping_wn_std(0.1, 0.02, 0.01, 0.9) == 0.1);  // ζ̂ ≥ 0: not clamped
  // ρ = 0: ω̂ does not depend on ζ̂, the std is the fit's
  CHECK(std::abs(clamped_damping_wn_std(0.1, -0.01, 0.01, 0.0) - 0.1) <= 1e-15);
  // |ρ| → 1: the std covers the shift to every plausible ζ, |ρ| σω (ζup − ζ̂)/σζ / 1.96
  const double x = 0.5, up = std::max(0.0, 3.255643619731046 - 1.661073185737670 * x);
  CHECK(std::abs(clamped_damping_wn_std(0.1, -x * 0.01, 0.01, -1.0) - 0.1 * (x + up) / 1.959963984540054) <= 1e-12);
  // far below zero (ζ̂ < −1.96 σζ): only ζ = 0 is plausible, the shift to it
  CHECK(std::abs(clamped_damping_wn_std(0.1, -0.03, 0.01, 1.0) - 0.1 * 3 / 1.959963984540054) <= 1e-12);
}

namespace {

// Moves of a drive: piecewise-constant acceleration (ramps to ±V at ±A, cruise,
// ramp down, dwell), from rest at t = 0; analytic x, v, a.
Motion moves(double V, double A, double cruise, double dwell, int count) {
  struct Segment {
    double start, x, v, a;
  };
  std::vector<Segment> seg;
  double t = 0, x = 0, v = 0;
  const auto push = [&](double duration, double a) {
    seg.push_back({t, x, v, a});
    x += v * duration + 0.5 * a * duration * duration;
    v += a * duration;
    t += duration;
  };
  const double ramp_time = V / A;
  for (int i = 0; i < count; ++i) {
    const double s = i % 2 ? -1.0 : 1.0;  // there and back
    push(ramp_time, s * A);
    push(cruise, 0);
    push(ramp_time, -s * A);
    push(dwell, 0);
  }
  seg.push_back({t, x, 0.0, 0.0});
  const auto find = [seg](double tk) {
    std::size_t i = 0;
    while (i + 1 < seg.size() && seg[i + 1].start <= tk) ++i;
    return seg[i];
  };
  Motion m{[find](double tk) {
             const Segment s = find(tk);
             const double d = tk - s.start;
             return s.x + s.v * d + 0.5 * s.a * d * d;
           },
           [find](double tk) {
             const Segment s = find(tk);
             return s.v + s.a * (tk - s.start);
           },
           [find](double tk) { return find(tk).a; },
           {}};
  for (const auto& s : seg) m.breaks.push_back(s.start);
  return m;
}

// A log of rich inputs whose β the fit can resolve: random motion over 3 s, or
// 10 s of drive moves (300 Hz, offset 55 mm, the payload at rest at t = 0).
struct RichCase {
  const char* name;
  Motion motion;
  double span;
};
std::vector<RichCase> rich_cases() {
  return {{"random motion 3 s", random_motion(11), 3.0}, {"moves 10 s", moves(240, 1000, 0.8, 0.6, 6), 10.0}};
}

}  // namespace

TEST_CASE("identify: the input damping estimated, noise-free on an independent rig", "[identify][damping]") {
  for (const auto& c : rich_cases())
    for (const double fraction : {0.0, 0.5, 1.0})
      for (const DampingFit fit : {DampingFit::estimated, DampingFit::automatic}) {
        Rig rig;
        rig.beta_fraction = fraction;
        rig.offset = 55;
        const auto times = grid_times(300, 0.0, c.span);
        const Log log = simulate(rig, c.motion, times);
        IdentifyOptions<double> o;
        o.damping_fit = fit;
        o.initial_state = InitialState::rest;
        o.initial_trolley_velocity = c.motion.v(0);
        const auto r = identify(log.t, log.y, log.trolley, o);
        INFO(c.name << ", fraction " << fraction << ", " << to_string(fit) << ": wn " << r.wn << " zeta " << r.zeta
                    << " beta " << r.input_damping << " (unclamped " << r.unclamped_input_damping << ") +- "
                    << r.input_damping_std << " fraction " << r.input_damping_fraction << " estimated "
                    << r.input_damping_estimated << " " << to_string(r.status));
        CHECK(r.ok());
        CHECK(r.input_damping_estimated);  // noise-free: automatic resolves β too
        CHECK(swayless_test::rel_err(r.wn, rig.wn) <= 1e-4);
        CHECK(std::abs(r.zeta - rig.zeta) <= 1e-4);
        // β to 1 % of its range 2ζωn (the rig is RK4 on the continuous motion; the
        // fit interpolates the sampled trolley linearly)
        CHECK(std::abs(r.input_damping_fraction - fraction) <= 0.01);
        CHECK(r.input_damping >= 0);
        CHECK(r.input_damping <= 2 * r.zeta * r.wn);
      }
}

TEST_CASE("identify: the input damping estimated, with 1 mm noise: efficient and honest",
          "[identify][damping][noise]") {
  // σ = 1 mm at 300 Hz on the rich logs (rich_cases()), DampingFit::automatic,
  // which picks the free β in every run here; against the CRLB of that model.
  // ctest: the moves with β at both ends of its range (where the projection
  // acts); SWAYLESS_TEST_FULL: both logs, β = 0, ζωn, 2ζωn, more runs.
  const bool full = std::getenv("SWAYLESS_TEST_FULL") != nullptr;
  const int runs = swayless_test::plant_count(full ? 2000 : 400);
  const double sigma = 1.0;
  const auto cases = rich_cases();
  for (std::size_t ci = 0; ci < cases.size(); ++ci)
    for (const double fraction : {0.0, 0.5, 1.0}) {
      if (!full && (ci != 1 || fraction == 0.5)) continue;
      const auto& c = cases[ci];
      Rig rig;
      rig.beta_fraction = fraction;
      rig.offset = 55;
      const Log clean = simulate(rig, c.motion, grid_times(300, 0.0, c.span));
      IdentifyOptions<double> o;
      o.damping_fit = DampingFit::automatic;
      o.initial_state = InitialState::rest;
      o.initial_trolley_velocity = c.motion.v(0);
      DrivenModeTruth<double> truth;
      truth.wn = rig.wn;
      truth.zeta = rig.zeta;
      truth.offset = rig.offset;
      truth.input_damping_fraction = fraction;
      const auto bound = cramer_rao_bound(clean.t, clean.trolley, o, truth, sigma);
      REQUIRE(bound.input_damping_estimated);
      const double crlb = bound.wn_std, beta_range = 2 * rig.zeta * rig.wn;
      std::mt19937_64 rng(4242 + ci * 10 + static_cast<std::uint64_t>(2 * fraction));
      std::normal_distribution<double> gauss(0, 1);
      double sum = 0, sum2 = 0, beta_sum2 = 0;
      int covered = 0, valid = 0, estimated = 0, projected = 0, projected_covered = 0;
      for (int run = 0; run < runs; ++run) {
        std::vector<double> y = clean.y;
        for (double& v : y) v += sigma * gauss(rng);
        const auto r = identify(clean.t, y, clean.trolley, o);
        if (!r.ok()) continue;
        ++valid;
        estimated += r.input_damping_estimated;
        const double e = r.wn - rig.wn;
        sum += e;
        sum2 += e * e;
        const double eb = r.input_damping - fraction * beta_range;
        beta_sum2 += eb * eb;
        const bool in_interval = std::abs(e) <= 1.96 * r.wn_std;
        covered += in_interval;
        if (r.input_damping_clamped) {
          ++projected;
          projected_covered += in_interval;
        }
      }
      const double rmse = std::sqrt(sum2 / valid), bias = sum / valid, coverage = double(covered) / valid;
      std::ostringstream summary;
      summary << c.name << ", fraction " << fraction << ": CRLB " << crlb << " rad/s (beta " << bound.input_damping_std
              << "), rmse " << rmse / crlb << " x, bias " << bias / crlb << " x CRLB, coverage " << coverage
              << "; beta rmse " << std::sqrt(beta_sum2 / valid) << " rad/s; projected " << projected << " covered "
              << (projected ? double(projected_covered) / projected : 1.0) << "; estimated " << estimated << "/"
              << valid << ", valid " << valid << "/" << runs;
      INFO(summary.str());
      WARN(summary.str());
      CHECK(valid == runs);
      CHECK(estimated == valid);
      CHECK(rmse <= 1.1 * crlb);
      CHECK(std::abs(bias) <= 0.3 * crlb);
      // consistent with a coverage rate in [0.93, 0.97] (as the test above)
      const double coverage_se = std::sqrt(0.95 * 0.05 / valid);
      CHECK(coverage >= 0.93 - 2.58 * coverage_se);
      CHECK(coverage <= 0.97 + 2.58 * coverage_se);
    }
}

namespace {
// The short window: the RK4 rig with β = 2fζωn, a 55 mm offset, at rest
// before an ideal 60 mm/s step at t = 0 (simulated at 300 Hz to 0.6 s).
Rig short_step_rig(double fraction) {
  Rig rig;
  rig.beta_fraction = fraction;
  rig.offset = 55;
  rig.v0 = -60;
  return rig;
}
}  // namespace

TEST_CASE("identify: automatic keeps the midpoint on a short step window", "[identify][damping]") {
  // The case: ideal step, lock 0.6 s, σ = 0.5 mm, 300 Hz, offset unknown:
  // the free β would multiply the std of ω̂n by ~20 (CRLB): automatic must give
  // the midpoint's fit itself, so its bias is the midpoint's.
  const double sigma = 0.5;
  const int runs = swayless_test::plant_count(100);
  for (const double fraction : {0.0, 1.0}) {
    const Rig rig = short_step_rig(fraction);
    const Log clean = simulate(rig, ideal_step(60), grid_times(300, 0.0, 0.6));
    IdentifyOptions<double> midpoint;
    midpoint.initial_state = InitialState::rest;
    IdentifyOptions<double> automatic = midpoint;
    automatic.damping_fit = DampingFit::automatic;
    DrivenModeTruth<double> truth;
    truth.wn = rig.wn;
    truth.zeta = rig.zeta;
    truth.offset = rig.offset;
    truth.input_damping_fraction = fraction;
    CHECK_FALSE(cramer_rao_bound(clean.t, clean.trolley, automatic, truth, sigma).input_damping_estimated);
    std::mt19937_64 rng(77 + static_cast<std::uint64_t>(fraction));
    std::normal_distribution<double> gauss(0, 1);
    int same = 0, estimated = 0;
    for (int run = 0; run < runs; ++run) {
      std::vector<double> y = clean.y;
      for (double& v : y) v += sigma * gauss(rng);
      const auto a = identify(clean.t, y, clean.trolley, automatic);
      const auto m = identify(clean.t, y, clean.trolley, midpoint);
      estimated += a.input_damping_estimated;
      same += a.wn == m.wn && a.wn_std == m.wn_std && a.zeta == m.zeta;
    }
    INFO("fraction " << fraction << ": the midpoint's fit in " << same << "/" << runs << ", estimated " << estimated);
    CHECK(estimated == 0);
    CHECK(same == runs);
  }
}

TEST_CASE("bias_bounded_std: the worst-bias 95 % interval (values from scipy's brentq on the normal law)",
          "[identify][damping]") {
  // h/1.96 for h solving Q(h − b) + Q(h + b) = 0.05, σ = 1 (scipy.stats.norm.sf)
  const std::vector<std::pair<double, double>> reference{{0.1, 1.0049804651398342},
                                                         {0.5, 1.1130191470533997},
                                                         {1.0, 1.3500990676807174},
                                                         {2.3, 2.012717407117924},
                                                         {10.0, 5.941361024388504}};
  for (const auto& [b, ratio] : reference) {
    INFO("bias " << b);
    CHECK(std::abs(bias_bounded_std(1.0, b) - ratio) <= 1e-12);
    CHECK(std::abs(bias_bounded_std(0.25, 0.25 * b) - 0.25 * ratio) <= 1e-12);  // scales with σ
  }
  CHECK(bias_bounded_std(0.3, 0.0) == 0.3);
  CHECK(bias_bounded_std(0.3, -1.0) == 0.3);
  CHECK(bias_bounded_std(0.3, std::numeric_limits<double>::quiet_NaN()) == 0.3);
  CHECK(std::isnan(bias_bounded_std(std::numeric_limits<double>::quiet_NaN(), 1.0)));
}

TEST_CASE("identify: a held midpoint's interval carries its bias (the short step window)", "[identify][damping]") {
  // The midpoint β = ζωn on a rig whose β is 0 or 2ζωn (the RK4 rig, not the
  // fit's model): noise-free, the first-order shift |∂ω̂/∂β| ζωn predicts the
  // bias the rig shows; with σ = 0.5 mm the ±1.96 wn_std interval holds the
  // truth in ≥ 95 % of the runs (one-sided: a bias below the worst is covered
  // more often). Declared absolute / relative: no bias bound, wn_std the fit's.
  const double sigma = 0.5;
  const int runs = swayless_test::plant_count(200);
  for (const double fraction : {0.0, 1.0}) {
    const Rig rig = short_step_rig(fraction);
    const Log clean = simulate(rig, ideal_step(60), grid_times(300, 0.0, 0.6));
    IdentifyOptions<double> midpoint;
    midpoint.initial_state = InitialState::rest;
    IdentifyOptions<double> declared = midpoint;
    declared.damping = fraction == 0.0 ? DampingMechanism::relative : DampingMechanism::absolute;
    const auto exact = identify(clean.t, clean.y, clean.trolley, midpoint);
    REQUIRE(exact.ok());
    const double bias = exact.wn - rig.wn, predicted = std::abs(exact.wn_input_damping_sensitivity) * rig.zeta * rig.wn;
    INFO("fraction " << fraction << ": noise-free bias " << bias << " rad/s, predicted " << predicted << ", bound "
                     << exact.damping_bias_bound << ", sensitivity " << exact.wn_input_damping_sensitivity);
    CHECK(std::abs(bias) >= 0.8 * predicted);
    CHECK(std::abs(bias) <= 1.25 * predicted);
    CHECK(std::abs(bias) <= exact.damping_bias_bound);
    CHECK(exact.wn_std == bias_bounded_std(exact.unclamped_wn_std, exact.damping_bias_bound));
    const auto right = identify(clean.t, clean.y, clean.trolley, declared);
    CHECK(std::isnan(right.wn_input_damping_sensitivity));
    CHECK(right.damping_bias_bound == 0.0);
    CHECK(right.wn_std == right.unclamped_wn_std);
    std::mt19937_64 rng(91 + static_cast<std::uint64_t>(fraction));
    std::normal_distribution<double> gauss(0, 1);
    int covered = 0, valid = 0;
    for (int run = 0; run < runs; ++run) {
      std::vector<double> y = clean.y;
      for (double& v : y) v += sigma * gauss(rng);
      const auto m = identify(clean.t, y, clean.trolley, midpoint);
      if (!m.ok()) continue;
      ++valid;
      const double e = std::abs(m.wn - rig.wn);
      covered += e <= 1.96 * m.wn_std;
    }
    const double coverage = double(covered) / valid, coverage_se = std::sqrt(0.95 * 0.05 / valid);
    INFO("coverage " << coverage << ", valid " << valid << "/" << runs);
    CHECK(valid == runs);
    CHECK(coverage >= 0.95 - 2.58 * coverage_se);
  }
}

TEST_CASE("identify: the input damping options are checked; the result reports beta", "[identify][damping]") {
  const std::vector<double> t{0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7}, y(8, 0.0), xi{0, 6, 12, 18, 24, 30, 36, 42};
  IdentifyOptions<double> o;
  o.damping_fit = static_cast<DampingFit>(7);
  CHECK_THROWS_WITH(identify(t, y, xi, o), Catch::Contains("damping_fit") && Catch::Contains("got 7"));
  CHECK(std::string(to_string(DampingFit::automatic)) == "automatic");
  // 7 parameters with β estimated (ωn, ζ, gain, state, offset, β): 8 samples are too few
  o.damping_fit = DampingFit::estimated;
  o.scale_known = false;
  CHECK_THROWS_WITH(identify(t, y, xi, o), Catch::Contains("7 parameters need at least 9"));
  DrivenModeTruth<double> truth;
  truth.wn = 4.273;
  truth.zeta = 0.01;
  truth.input_damping_fraction = 1.5;
  CHECK_THROWS_WITH(cramer_rao_bound(t, xi, o, truth, 1.0), Catch::Contains("input_damping_fraction"));
  // a declared mechanism: β = 2fζ̂ω̂n with std 0
  Rig rig;
  rig.beta_fraction = 1;
  rig.v0 = -60;
  const auto times = grid_times(300, 0.0, 0.6);
  const Log log = simulate(rig, ideal_step(60), times);
  IdentifyOptions<double> declared;
  declared.damping = DampingMechanism::absolute;
  declared.initial_state = InitialState::rest;
  const auto r = identify(log.t, log.y, log.trolley, declared);
  CHECK_FALSE(r.input_damping_estimated);
  CHECK(r.input_damping_fraction == 1.0);
  CHECK(r.input_damping_std == 0.0);
  CHECK(std::abs(r.input_damping - 2 * r.zeta * r.wn) <= 1e-15);
}

TEST_CASE("ModeIdentifier: the input damping estimated or automatic, without allocating", "[identify][damping]") {
  Rig rig;
  rig.beta_fraction = 0.3;
  rig.offset = 55;
  const auto c = rich_cases()[1];
  const Log log = simulate(rig, c.motion, grid_times(300, 0.0, c.span), 1.0, 3);
  ModeIdentifier<double> id(log.t.size());
  for (std::size_t k = 0; k < log.t.size(); ++k) REQUIRE(id.push(log.t[k], log.y[k], log.trolley[k]));
  IdentifyOptions<double> o;
  o.initial_state = InitialState::rest;
  o.damping_fit = DampingFit::automatic;
  IdentifyOptions<double> e = o;
  e.damping_fit = DampingFit::estimated;
  swayless_test::arm_allocation_counter();
  const auto automatic = id.fit(o);
  const auto estimated = id.fit(e);
  const long allocations = swayless_test::disarm_allocation_counter();
  CHECK(allocations == 0);
  INFO("automatic " << automatic.wn << " +- " << automatic.wn_std << ", estimated " << estimated.wn << ", fraction "
                    << estimated.input_damping_fraction << " +- " << estimated.input_damping_fraction_std);
  CHECK(automatic.ok());
  CHECK(automatic.input_damping_estimated);
  CHECK(estimated.input_damping_estimated);
  // the same solution from the midpoint's start and from the grid
  CHECK(std::abs(automatic.wn - estimated.wn) <= 1e-3 * estimated.wn_std);
  CHECK(identify(log.t, log.y, log.trolley, e).wn == estimated.wn);
  CHECK(std::abs(estimated.wn - rig.wn) <= 4 * estimated.wn_std);
  CHECK(std::abs(estimated.input_damping_fraction - 0.3) <= 4 * estimated.input_damping_fraction_std);
}

TEST_CASE("identify: bias and CRLB of each damping choice (the table of docs/accuracy.md)", "[.][damping-study]") {
  // Not run by ctest: `swayless_tests "[damping-study]"` prints the table. Bias:
  // the noise-free fit (the mean to first order in the noise) and the Monte-Carlo
  // mean; CRLB of the model fitted; RMSE measured.
  struct Choice {
    const char* name;
    DampingMechanism mechanism;
    DampingFit fit;
  };
  const std::vector<Choice> choices = {{"absolute", DampingMechanism::absolute, DampingFit::declared},
                                       {"relative", DampingMechanism::relative, DampingFit::declared},
                                       {"midpoint", DampingMechanism::midpoint, DampingFit::declared},
                                       {"estimated", DampingMechanism::midpoint, DampingFit::estimated},
                                       {"automatic", DampingMechanism::midpoint, DampingFit::automatic}};
  struct Setting {
    const char* name;
    Motion motion;
    double span, v0, sigma;
    InitialState state;
  };
  const std::vector<Setting> settings = {
      {"step 0.6 s, rest", ideal_step(60), 0.6, -60, 0.5, InitialState::rest},
      {"step 0.6 s, state estimated", ideal_step(60), 0.6, -60, 0.5, InitialState::estimate},
      {"moves 10 s", moves(240, 1000, 0.8, 0.6, 6), 10.0, 0, 0.5, InitialState::rest},
      {"random motion 3 s", random_motion(11), 3.0, 0, 0.5, InitialState::rest}};
  const int runs = swayless_test::plant_count(1000);
  for (const auto& s : settings)
    for (const double fraction : {0.0, 1.0}) {
      Rig rig;
      rig.beta_fraction = fraction;
      rig.offset = 55;
      rig.v0 = s.v0;
      const Log clean = simulate(rig, s.motion, grid_times(300, 0.0, s.span));
      for (const auto& ch : choices) {
        IdentifyOptions<double> o;
        o.damping = ch.mechanism;
        o.damping_fit = ch.fit;
        o.initial_state = s.state;
        o.initial_trolley_velocity = s.v0 == 0 ? s.motion.v(0) : 0.0;
        DrivenModeTruth<double> truth;
        truth.wn = rig.wn;
        truth.zeta = rig.zeta;
        truth.offset = rig.offset;
        truth.initial_velocity = s.state == InitialState::estimate ? s.v0 : 0.0;
        truth.input_damping_fraction = fraction;
        CramerRaoBound<double> bound;  // NaN: singular (β indistinguishable from the offset and the state)
        try {
          bound = cramer_rao_bound(clean.t, clean.trolley, o, truth, s.sigma);
        } catch (const std::invalid_argument&) {
        }
        const auto exact = identify(clean.t, clean.y, clean.trolley, o);
        std::mt19937_64 rng(99);
        std::normal_distribution<double> gauss(0, 1);
        double sum = 0, sum2 = 0;
        int valid = 0, estimated = 0, covered = 0;
        for (int run = 0; run < runs; ++run) {
          std::vector<double> y = clean.y;
          for (double& v : y) v += s.sigma * gauss(rng);
          const auto r = identify(clean.t, y, clean.trolley, o);
          if (!r.ok()) continue;
          ++valid;
          estimated += r.input_damping_estimated;
          sum += r.wn - rig.wn;
          sum2 += (r.wn - rig.wn) * (r.wn - rig.wn);
          covered += std::abs(r.wn - rig.wn) <= 1.96 * r.wn_std;
        }
        const double mean = sum / valid, rmse = std::sqrt(sum2 / valid);
        const double se = std::sqrt(std::max(0.0, rmse * rmse - mean * mean) / valid);
        std::ostringstream row;
        row.precision(3);
        row << "| " << s.name << " | " << (fraction == 0 ? "0" : "2ζωn") << " | " << ch.name << " | "
            << 100 * (exact.wn - rig.wn) / rig.wn << " | " << 100 * mean / rig.wn << " ± " << 100 * se / rig.wn << " | "
            << 100 * bound.wn_std / rig.wn << (bound.input_damping_estimated ? " (free)" : "") << " | "
            << 100 * rmse / rig.wn << " | " << double(covered) / valid << " | " << estimated << "/" << valid << " | "
            << to_string(exact.status) << " |";
        WARN(row.str());
      }
    }
}

TEST_CASE("levenberg_marquardt: an exponential fitted exactly; keep_going stops a run where the caller says",
          "[identify][levenberg_marquardt]") {
  using Vec = Eigen::Matrix<double, 2, 1>;
  using Mat = Eigen::Matrix<double, 2, 2>;
  std::vector<double> t, y;
  for (int k = 0; k < 20; ++k) {
    t.push_back(0.1 * k);
    y.push_back(3.0 * std::exp(-0.7 * t.back()));  // the truth: a = 3, b = -0.7
  }
  const auto pass = [&](const Vec& th, Mat& normal, Vec& gradient) {
    normal.setZero();
    gradient.setZero();
    double cost = 0;
    for (std::size_t k = 0; k < t.size(); ++k) {
      const double e = std::exp(th(1) * t[k]), r = y[k] - th(0) * e;
      const Vec j(e, th(0) * t[k] * e);
      normal += j * j.transpose();
      gradient += j * r;
      cost += r * r;
    }
    return cost;
  };
  const auto anywhere = [](const Vec&) { return true; };
  Vec theta(1.0, 0.0), gradient;
  Mat normal;
  double cost = 0;
  const auto full = swayless::levenberg_marquardt(theta, normal, gradient, cost, pass, anywhere);
  CHECK(full.status == swayless::LevenbergMarquardtStatus::ok);
  CHECK(theta(0) == Approx(3.0).epsilon(1e-9));
  CHECK(theta(1) == Approx(-0.7).epsilon(1e-9));
  CHECK(cost < 1e-16);
  REQUIRE(full.iterations > 3);  // so that the run below is cut short

  // stopped after the second accepted step: the state is that step's, the cost its own
  theta = Vec(1.0, 0.0);
  int accepted = 0, stopped_at = 0;
  double cost_at_stop = 0;
  const auto two_steps = [&](int tried, double now, double drop) {
    CHECK(drop >= 0);
    stopped_at = tried;
    cost_at_stop = now;
    return ++accepted < 2;
  };
  swayless::LevenbergMarquardtOptions<double> settings;
  const auto cut = swayless::levenberg_marquardt(theta, normal, gradient, cost, pass, anywhere, settings, two_steps);
  CHECK(cut.status == swayless::LevenbergMarquardtStatus::abandoned);
  CHECK(accepted == 2);
  CHECK(cut.iterations == stopped_at);
  CHECK(cost == cost_at_stop);
  CHECK(cut.final_cost == cost_at_stop);
  CHECK(cost < cut.initial_cost);
  Mat n2;
  Vec g2;
  CHECK(pass(theta, n2, g2) == cost);  // theta, normal, gradient and cost agree
  CHECK((n2 - normal).norm() == 0.0);
  CHECK(std::string(swayless::to_string(swayless::LevenbergMarquardtStatus::abandoned)) == "abandoned");
}
