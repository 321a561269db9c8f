// Does the model explain the log? The Ljung–Box test of a fit's residuals
// (common/whiteness.hpp, IdentifyResult::residual_white()): its statistic against
// closed forms and a computation written here, its law on white noise through
// identify(), and its power where the noise is not white or the model leaves a
// fast transient out (the analytic logs of tests/test_helpers.hpp).
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <swayless/swayless.hpp>
#include <vector>

#include "alloc_counter.hpp"
#include "test_helpers.hpp"

using namespace swayless;

namespace whiteness_test {

/// Q of the kept values, written apart from the library: the kept sequence, its
/// mean, its autocorrelations, over min(10, n / 4) lags.
double reference_statistic(const std::vector<double>& r, const std::vector<unsigned char>& keep, int& lags) {
  std::vector<double> e;
  for (std::size_t i = 0; i < r.size(); ++i)
    if (keep[i]) e.push_back(r[i]);
  double mean = 0;
  for (const double v : e) mean += v / double(e.size());
  for (double& v : e) v -= mean;
  const auto n = static_cast<int>(e.size());
  lags = std::min(10, n / 4);
  double c0 = 0;
  for (const double v : e) c0 += v * v;
  double q = 0;
  for (int k = 1; k <= lags; ++k) {
    double c = 0;
    for (int i = k; i < n; ++i) c += e[static_cast<std::size_t>(i)] * e[static_cast<std::size_t>(i - k)];
    q += (c / c0) * (c / c0) / double(n - k);
  }
  return double(n) * double(n + 2) * q;
}

/// The χ² tail for an even number of degrees of freedom: e^{−x/2} Σ_{j<k/2} (x/2)^j / j!.
double even_chi_square_tail(double x, int k) {
  double term = std::exp(-x / 2), sum = 0;
  for (int j = 0; j < k / 2; ++j) {
    sum += term;
    term *= x / 2 / double(j + 1);
  }
  return sum;
}

/// A velocity step of 60 mm/s into the paper's mode (0.6 s at 300 Hz, the offset
/// 55 mm) with noise e_k = ρ e_{k−1} + √(1 − ρ²) σ w_k (white at ρ = 0).
struct StepLog {
  std::vector<double> t, relative, trolley;
};
StepLog step_log(double rho, double sigma, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  StepLog log;
  const double wn = 4.2, zeta = 0.01, v = 60;
  double e = sigma * gauss(rng);
  for (int k = 0; k <= 180; ++k) {
    const double t = k / 300.0;
    if (k > 0) e = rho * e + std::sqrt(1 - rho * rho) * sigma * gauss(rng);
    log.t.push_back(t);
    log.trolley.push_back(v * t);
    log.relative.push_back(swayless_test::velocity_step_response(t, wn, zeta, v) - v * t + 55 + e);
  }
  return log;
}

IdentifyOptions<double> step_options() {
  IdentifyOptions<double> o;
  o.damping = DampingMechanism::absolute;
  o.initial_state = InitialState::rest;
  o.offset_known = false;
  return o;
}

}  // namespace whiteness_test

using namespace whiteness_test;

TEST_CASE("ljung_box: the statistic as computed apart, closed forms, the kept samples only", "[whiteness]") {
  // an alternating sequence: ρ_k = (−1)^k (n − k) / n, so Q = (n + 2) / n Σ_k (n − k)
  std::vector<double> alternating(40);
  for (std::size_t i = 0; i < alternating.size(); ++i) alternating[i] = i % 2 ? 1.0 : -1.0;
  const Whiteness<double> a = ljung_box(alternating.data(), static_cast<const unsigned char*>(nullptr), 40);
  CHECK(a.lags == 10);
  CHECK(std::abs(a.statistic - 42.0 / 40.0 * (400 - 55)) <= 1e-9);
  CHECK(a.p_value < 1e-60);

  // random values with a third of them not kept: the kept ones as one sequence
  std::mt19937_64 rng(7);
  std::normal_distribution<double> gauss(0.0, 1.0);
  for (const std::size_t m : {std::size_t(57), std::size_t(200), std::size_t(30)}) {
    std::vector<double> r(m);
    std::vector<unsigned char> keep(m);
    for (std::size_t i = 0; i < m; ++i) {
      r[i] = gauss(rng) + (i > 0 ? 0.4 * r[i - 1] : 0.0);
      keep[i] = i % 3 != 1;
    }
    int lags = 0;
    const double q = reference_statistic(r, keep, lags);
    const Whiteness<double> w = ljung_box(r.data(), keep.data(), m);
    INFO("m " << m << ": Q " << w.statistic << " vs " << q << ", lags " << w.lags << " vs " << lags);
    CHECK(w.lags == lags);
    CHECK(std::abs(w.statistic - q) <= 1e-12 * q);
    if (lags % 2 == 0)
      CHECK(std::abs(w.p_value - even_chi_square_tail(q, lags)) <= 1e-12);
    else
      CHECK(w.p_value == chi_square_tail(q, lags));
  }

  // too few samples, or no variation: not computed (NaN, 0 lags), and called white
  const std::vector<double> few = {1, -1, 2, 0, 1, -2, 1};
  CHECK(ljung_box(few.data(), static_cast<const unsigned char*>(nullptr), few.size()).lags == 0);
  const std::vector<double> flat(50, 3.0);
  const Whiteness<double> f = ljung_box(flat.data(), static_cast<const unsigned char*>(nullptr), flat.size());
  CHECK(f.lags == 0);
  CHECK(std::isnan(f.statistic));
  IdentifyResult<double> untested;
  CHECK(untested.residual_white());

  // allocation-free
  std::vector<double> r(300, 0.0);
  for (std::size_t i = 0; i < r.size(); ++i) r[i] = std::sin(0.1 * double(i));
  swayless_test::arm_allocation_counter();
  const Whiteness<double> s = ljung_box(r.data(), static_cast<const unsigned char*>(nullptr), r.size());
  CHECK(swayless_test::disarm_allocation_counter() == 0);
  CHECK(s.p_value < 1e-10);
}

TEST_CASE("identify's residual test: white noise passes at its level; coloured noise and a left-out transient do not",
          "[whiteness][identify]") {
  // white noise on the model's own response: Q is χ²₁₀-like (the fitted parameters
  // take little from it), 0.1 % are flagged
  const int runs = 400;
  int flagged = 0, below_5 = 0;
  double q_sum = 0;
  for (int seed = 0; seed < runs; ++seed) {
    const StepLog log = step_log(0.0, 0.5, 100 + static_cast<std::uint64_t>(seed));
    const IdentifyResult<double> r = identify(log.t, log.relative, log.trolley, step_options());
    REQUIRE(r.ok());
    REQUIRE(r.residual_whiteness_lags == 10);
    q_sum += r.residual_whiteness_statistic;
    flagged += !r.residual_white();
    below_5 += r.residual_whiteness_p_value < 0.05;
  }
  const double mean_q = q_sum / runs;
  INFO("white: mean Q " << mean_q << ", flagged " << flagged << ", p < 5 % in " << below_5 << " of " << runs);
  WARN("white noise: mean Q " << mean_q << " (chi2_10: 10), p < 0.1 % in " << flagged << ", p < 5 % in " << below_5
                              << " of " << runs);
  // the mean of 400 χ²₁₀ has a std of 0.22; the fitted parameters raise Q a little
  // in small samples (10.3 over 300 logs of a Python run, 10.6 here)
  CHECK(mean_q >= 9.0);
  CHECK(mean_q <= 11.5);
  CHECK(flagged <= 3);  // Bin(400, 0.001) ≥ 4: p < 0.001
  CHECK(below_5 >= 8);  // Bin(400, 0.05) outside [8, 35]: p < 0.002
  CHECK(below_5 <= 35);

  // AR(1) noise (ρ = 0.5, the same σ): the fit's wn_std assumes white noise; flagged
  int coloured = 0;
  for (int seed = 0; seed < 100; ++seed) {
    const StepLog log = step_log(0.5, 0.5, 900 + static_cast<std::uint64_t>(seed));
    const IdentifyResult<double> r = identify(log.t, log.relative, log.trolley, step_options());
    REQUIRE(r.ok());
    coloured += !r.residual_white();
  }
  WARN("AR(1) noise, rho 0.5: flagged in " << coloured << " of 100");
  CHECK(coloured >= 95);

  // a fast transient at the step (84 rad/s, ten times the swing's gain, 40 ms
  // late, 100 Hz, half a period, 0.4 mm): one mode leaves it in the residual; the
  // fit with the transient explains the log
  int one_flagged = 0, two_flagged = 0;
  const int transient_runs = 10;
  for (int seed = 0; seed < transient_runs; ++seed) {
    std::mt19937_64 rng(3000 + static_cast<std::uint64_t>(seed));
    std::normal_distribution<double> gauss(0.0, 0.4);
    std::vector<double> t, y, x;
    for (int k = -50; k <= 96; ++k) {
      const double s = k / 100.0;
      t.push_back(s);
      y.push_back(0.95 * swayless_test::delayed_step_response(s, 3.262, 0.003, 150, 0.04) +
                  10 * swayless_test::delayed_step_response(s, 84, 0.07, 150, 0.04) + 1.5 + gauss(rng));
      x.push_back(150 * std::max(s, 0.0));
    }
    IdentifyOptions<double> o;
    o.damping = DampingMechanism::relative;
    o.initial_state = InitialState::rest;
    o.latency = 0.04;
    o.scale_known = false;
    const IdentifyResult<double> one = identify(t, y, x, o);
    o.second_mode = SecondMode::on;
    o.second_mode_share = SecondModeShare::free;
    o.second_mode_decay = SecondModeDecay::free;
    const IdentifyResult<double> two = identify(t, y, x, o);
    REQUIRE(one.ok());
    REQUIRE(two.ok());
    REQUIRE(two.second_mode);
    one_flagged += !one.residual_white();
    two_flagged += !two.residual_white();
  }
  WARN("a fast transient: one mode flagged in " << one_flagged << ", with the transient in " << two_flagged << " of "
                                                << transient_runs);
  CHECK(one_flagged == transient_runs);
  CHECK(two_flagged <= 1);
}
