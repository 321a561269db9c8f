// The lock-time least-squares refinement (issue: estimation at the statistical limit).
#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "alloc_counter.hpp"
#include "swayless/estimate/refined_estimator.hpp"
#include "swayless/shaper/real_time_shaper.hpp"
#include "swayless/sim/cramer_rao.hpp"
#include "test_helpers.hpp"

using namespace swayless;

namespace {
struct Stats {
  double sum = 0, sum2 = 0;
  int n = 0;
  void add(double x) {
    sum += x;
    sum2 += x * x;
    ++n;
  }
  double mean() const { return sum / n; }
  double std() const { return std::sqrt(std::max(0.0, sum2 / n - mean() * mean())); }
};

struct Scenario {
  double wn = 4.273, zeta = 0.01, V = 60, sigma = 1, rate = 300, t_lock = 0.6;
  std::optional<double> known_damping;
  double offset = 0;
  bool offset_known = true;
  double outlier_fraction = 0;
};

std::vector<double> times(const Scenario& s) {
  std::vector<double> t;
  for (int k = 0; k / s.rate <= s.t_lock + 1e-12; ++k) t.push_back(k / s.rate);
  return t;
}

struct MonteCarlo {
  Stats wn_error, zeta_error, normalized;
  int not_finite = 0, unflagged_invalid = 0;
};

// The truth comes from the analytic response in test_helpers (independent of the library).
MonteCarlo run(const Scenario& s, int runs) {
  MonteCarlo mc;
  const auto ts = times(s);
  for (int r = 0; r < runs; ++r) {
    std::mt19937_64 rng(1000003ull * static_cast<unsigned>(r) + 17);
    std::normal_distribution<double> gauss(0, 1);
    std::uniform_real_distribution<double> u(0, 1);
    RefinedOptions<double> o;
    o.magnitude = s.V;
    o.known_damping = s.known_damping;
    o.offset_known = s.offset_known;
    RefinedEstimator<double> est(o);
    for (double t : ts) {
      double y = swayless_test::velocity_step_response(t, s.wn, s.zeta, s.V) + s.offset + s.sigma * gauss(rng);
      if (u(rng) < s.outlier_fraction) y += u(rng) < 0.5 ? -20 : 20;
      est.update(t, y);
    }
    const auto e = est.refine();
    if (!std::isfinite(e.wn) || !std::isfinite(e.wn_std) || !std::isfinite(e.zeta)) {
      ++mc.not_finite;
      continue;
    }
    // an estimate flagged valid must be inside the valid domain
    if (e.ok() && !(e.wn > 0 && e.zeta >= 0 && e.zeta < 1)) ++mc.unflagged_invalid;
    mc.wn_error.add(e.wn - s.wn);
    mc.zeta_error.add(e.zeta - s.zeta);
    mc.normalized.add((e.wn - s.wn) / e.wn_std);
  }
  return mc;
}

void check_efficient(const char* name, const Scenario& s, const MonteCarlo& mc, double crlb, double std_factor,
                     int runs) {
  INFO(name << ": CRLB " << crlb << ", std " << mc.wn_error.std() << ", bias " << mc.wn_error.mean() << ", calibration "
            << mc.normalized.std());
  WARN(name << ": std(wn)/CRLB = " << mc.wn_error.std() / crlb << ", bias/CRLB = " << mc.wn_error.mean() / crlb
            << ", std of normalized error = " << mc.normalized.std() << " over " << mc.wn_error.n << " runs");
  CHECK(mc.not_finite == 0);
  CHECK(mc.unflagged_invalid == 0);
  CHECK(mc.wn_error.n == runs);
  CHECK(mc.wn_error.std() <= std_factor * crlb);
  CHECK(std::abs(mc.wn_error.mean()) <= 0.25 * crlb);
  CHECK(mc.normalized.std() >= 0.8);
  CHECK(mc.normalized.std() <= 1.25);
  (void)s;
}
}  // namespace

TEST_CASE("analytic step response and its derivatives", "[refined][step_response]") {
  double worst_x = 0, worst_dw = 0, worst_dz = 0;
  for (double zeta : {0.0, 0.01, 0.3})
    for (int k = 0; k <= 200; ++k) {
      const double t = k * 0.005, wn = 4.273, V = 60, h = 1e-6;
      const auto p = velocity_step_response(t, wn, zeta, V);
      worst_x = std::max(worst_x, std::abs(p.x - swayless_test::velocity_step_response(t, wn, zeta, V)));
      const double fd_w =
          (velocity_step_response(t, wn + h, zeta, V).x - velocity_step_response(t, wn - h, zeta, V).x) / (2 * h);
      const double fd_z =
          (velocity_step_response(t, wn, zeta + h, V).x - velocity_step_response(t, wn, zeta - h, V).x) / (2 * h);
      worst_dw = std::max(worst_dw, std::abs(p.d_wn - fd_w));
      worst_dz = std::max(worst_dz, std::abs(p.d_zeta - fd_z));
    }
  CHECK(worst_x < 1e-12);
  CHECK(worst_dw < 1e-6);
  CHECK(worst_dz < 1e-6);
}

TEST_CASE("noise-free data: the fit is exact", "[refined]") {
  Scenario s;
  s.sigma = 0;
  for (bool offset_known : {true, false}) {
    RefinedOptions<double> o;
    o.magnitude = 60;
    o.offset_known = offset_known;
    RefinedEstimator<double> est(o);
    for (double t : times(s))
      est.update(t, swayless_test::velocity_step_response(t, s.wn, s.zeta, 60) + (offset_known ? 0 : 55));
    const auto e = est.refine();
    REQUIRE(e.ok());
    CHECK(swayless_test::rel_err(e.wn, s.wn) < 1e-9);
    CHECK(std::abs(e.zeta - s.zeta) < 1e-9);
    CHECK(e.outliers == 0);
    CHECK(e.samples == times(s).size());
    if (!offset_known) CHECK(e.offset == Approx(55).epsilon(1e-9));
  }
}

TEST_CASE("S1 (zeta = 0.01 fitted, 300 Hz, sigma 1 mm, lock 0.6 s) reaches the CRLB, 1000 runs",
          "[refined][statistics]") {
  const int runs = swayless_test::plant_count(1000);
  Scenario s;
  const double crlb = cramer_rao_bound(times(s), s.wn, s.zeta, s.V, s.sigma).wn_std;
  CHECK(crlb == Approx(0.0935).margin(5e-4));  // 2.2 % of wn: half a period of data leaves zeta weakly determined
  check_efficient("S1", s, run(s, runs), crlb, 1.25, runs);
}

TEST_CASE("S2 (zeta = 0 known) reaches the CRLB, 1000 runs", "[refined][statistics]") {
  const int runs = swayless_test::plant_count(1000);
  Scenario s;
  s.zeta = 0;
  s.known_damping = 0.0;
  const double crlb = cramer_rao_bound(times(s), s.wn, s.zeta, s.V, s.sigma, {false, false}).wn_std;
  CHECK(crlb == Approx(0.0182).margin(2e-4));
  check_efficient("S2", s, run(s, runs), crlb, 1.25, runs);
}

TEST_CASE("S1 with an unknown 55 mm offset reaches the 3-parameter CRLB", "[refined][statistics][offset]") {
  const int runs = swayless_test::plant_count(1000);
  Scenario s;
  s.offset = 55;
  s.offset_known = false;
  const double crlb3 = cramer_rao_bound(times(s), s.wn, s.zeta, s.V, s.sigma, {true, true}).wn_std;
  const double crlb2 = cramer_rao_bound(times(s), s.wn, s.zeta, s.V, s.sigma, {true, false}).wn_std;
  CHECK(crlb3 > crlb2);  // estimating the offset costs accuracy, so a known offset is not estimated
  check_efficient("S1+offset", s, run(s, runs), crlb3, 1.25, runs);
}

TEST_CASE("S1 with 1 % of +-20 mm outliers stays within 1.5 CRLB", "[refined][statistics][outliers]") {
  const int runs = swayless_test::plant_count(1000);
  Scenario s;
  s.outlier_fraction = 0.01;
  const double crlb = cramer_rao_bound(times(s), s.wn, s.zeta, s.V, s.sigma).wn_std;
  const auto mc = run(s, runs);
  check_efficient("S1+outliers", s, mc, crlb, 1.5, runs);
  // without rejection the same data is far worse
  RefinedOptions<double> o;
  o.magnitude = 60;
  o.outlier_threshold = 0;
  Stats plain;
  for (int r = 0; r < 200; ++r) {
    std::mt19937_64 rng(1000003ull * static_cast<unsigned>(r) + 17);
    std::normal_distribution<double> gauss(0, 1);
    std::uniform_real_distribution<double> u(0, 1);
    RefinedEstimator<double> est(o);
    for (double t : times(s)) {
      double y = swayless_test::velocity_step_response(t, s.wn, s.zeta, s.V) + gauss(rng);
      if (u(rng) < 0.01) y += u(rng) < 0.5 ? -20 : 20;
      est.update(t, y);
    }
    plain.add(est.refine().wn - s.wn);
  }
  CHECK(plain.std() > 1.1 * mc.wn_error.std());
}

TEST_CASE("refined beats the pointwise eq. 21 estimate under noise", "[refined][statistics]") {
  Scenario s;
  Stats pointwise, refined;
  for (int r = 0; r < 300; ++r) {
    std::mt19937_64 rng(77 + r);
    std::normal_distribution<double> gauss(0, 1);
    RefinedOptions<double> o;
    o.magnitude = 60;
    RefinedEstimator<double> est(o);
    for (double t : times(s)) est.update(t, swayless_test::velocity_step_response(t, s.wn, s.zeta, 60) + gauss(rng));
    if (est.pointwise().ok()) pointwise.add(est.pointwise().wn - s.wn);
    refined.add(est.refine().wn - s.wn);
  }
  const double rms_p = std::sqrt(pointwise.sum2 / pointwise.n), rms_r = std::sqrt(refined.sum2 / refined.n);
  WARN("rms error of wn over 300 runs: pointwise " << rms_p << ", refined " << rms_r);
  CHECK(rms_r < 0.6 * rms_p);
}

TEST_CASE("refine() does not allocate; capacity is respected", "[refined][realtime]") {
  RefinedOptions<double> o;
  o.magnitude = 60;
  o.capacity = 100;
  o.offset_known = false;
  RefinedEstimator<double> est(o);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> gauss(0, 1);
  swayless_test::arm_allocation_counter();
  for (int k = 0; k <= 180; ++k) {
    const double t = k / 300.0;
    est.update(t, swayless_test::velocity_step_response(t, 4.273, 0.01, 60) + 0.5 * gauss(rng));
  }
  const auto e = est.refine();
  const long allocations = swayless_test::disarm_allocation_counter();
  CHECK(allocations == 0);
  CHECK(est.stored_samples() == 100);
  CHECK(est.dropped_samples() == 81);
  CHECK(e.samples + e.outliers == 100);
  CHECK(e.ok());
}

TEST_CASE("too few samples, bad options", "[refined][errors]") {
  RefinedOptions<double> o;
  o.magnitude = 60;
  RefinedEstimator<double> est(o);
  est.update(0, 0);
  est.update(0.01, 0.001);
  CHECK(est.refine().status == EstimateStatus::not_yet_valid);
  CHECK(est.update(0.005, 1) == EstimateStatus::rejected_sample);
  CHECK(est.update(std::nan(""), 1) == EstimateStatus::rejected_sample);
  o.magnitude = 0;
  REQUIRE_THROWS_WITH(RefinedEstimator<double>(o), Catch::Contains("magnitude"));
  o.magnitude = 60;
  o.capacity = 3;
  REQUIRE_THROWS_WITH(RefinedEstimator<double>(o), Catch::Contains("capacity") && Catch::Contains("3"));
  o.capacity = 100;
  o.known_damping = 1.5;
  REQUIRE_THROWS_WITH(RefinedEstimator<double>(o), Catch::Contains("1.5"));
}

TEST_CASE("shaper: refined by default, reports std, projects a negative zeta onto 0", "[refined][shaper]") {
  ShaperConfig<double> c = ShaperConfig<double>::paper();
  c.window_start = 0.35;
  c.window_end = 0.6;
  int clamped = 0, runs = 0;
  for (int seed = 0; seed < 40; ++seed) {
    RealTimeShaper<double> s(c);
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> gauss(0, 1);
    for (int k = 0; s.phase() == ShaperPhase::identifying; ++k) {
      const double t = k / 300.0;
      s.update(t, swayless_test::velocity_step_response(t, 4.273, 0.0, 60) + gauss(rng));
    }
    REQUIRE(s.phase() == ShaperPhase::shaping);
    const auto& lock = s.lock_info();
    CHECK(lock.used == EstimatorKind::refined);
    CHECK(lock.estimate.zeta >= 0);
    CHECK(lock.refined.wn_std > 0);
    CHECK(lock.refined.wn_std < 0.3);
    if (lock.damping_clamped) {
      ++clamped;
      CHECK(lock.estimate.zeta == 0);
      CHECK(lock.refined.zeta == 0);
      CHECK_FALSE(lock.refined.damping_known);
      // ω̂ is the unconstrained fit's; its std is widened for the constraint
      RefinedEstimator<double> copy = s.refined_estimator();
      const RefinedEstimate<double> free = copy.refine();
      CHECK(free.zeta < 0);
      CHECK(lock.refined.wn == free.wn);
      CHECK(lock.estimate.wn == free.wn);
      CHECK(lock.refined.wn_std >= free.wn_std);
      CHECK(lock.refined.wn_std ==
            clamped_damping_wn_std(free.wn_std, free.zeta, free.zeta_std, free.wn_zeta_correlation));
    }
    ++runs;
  }
  // zeta = 0 plant: about half the unconstrained fits give zeta < 0
  CHECK(clamped > runs / 5);
  CHECK(clamped < runs);
}

TEST_CASE("shaper: the lock's wn_std covers the truth, also where zeta is clamped", "[refined][shaper][coverage]") {
  // The shipped-path case (crane_driver --wn 3.1 --zeta 0.03 --rate 200
  // --noise 0.7 --window 0.35,0.7), on the analytic response of the eq. 15
  // model. With the old ζ-held refit after a clamp, ω̂ ± 1.96 wn_std held the
  // truth in 76 % of the runs (2 % of the clamped ones).
  ShaperConfig<double> c = ShaperConfig<double>::paper();
  c.window_start = 0.35;
  c.window_end = 0.7;
  const double wn = 3.1, zeta = 0.03, sigma = 0.7, rate = 200;
  const int runs = swayless_test::plant_count(2000);
  int covered = 0, valid = 0, clamped = 0, clamped_covered = 0;
  double sum2 = 0;
  std::mt19937_64 rng(31);
  std::normal_distribution<double> gauss(0, 1);
  for (int run = 0; run < runs; ++run) {
    RealTimeShaper<double> s(c);
    for (int k = 0; s.phase() == ShaperPhase::identifying; ++k) {
      const double t = k / rate;
      s.update(t, swayless_test::velocity_step_response(t, wn, zeta, 60) + sigma * gauss(rng));
    }
    const auto& lock = s.lock_info();
    if (s.phase() != ShaperPhase::shaping || lock.used != EstimatorKind::refined) continue;
    ++valid;
    const double e = lock.refined.wn - wn;
    sum2 += e * e;
    const bool in = std::abs(e) <= 1.96 * lock.refined.wn_std;
    covered += in;
    if (lock.damping_clamped) {
      ++clamped;
      clamped_covered += in;
    }
  }
  const double coverage = double(covered) / valid, clamped_coverage = clamped ? double(clamped_covered) / clamped : 1.0;
  // the target is a rate in [0.93, 0.97]: accepted if the sample is consistent
  // with one (2.58 binomial standard errors, a 1 % two-sided test at each end)
  const double se = std::sqrt(0.95 * 0.05 / valid), se_clamped = std::sqrt(0.9 * 0.1 / std::max(clamped, 1));
  const std::string summary = "runs " + std::to_string(valid) + "/" + std::to_string(runs) + ", coverage " +
                              std::to_string(coverage) + ", clamped " + std::to_string(clamped) + " covered " +
                              std::to_string(clamped_coverage) + ", rmse " + std::to_string(std::sqrt(sum2 / valid));
  INFO(summary);
  WARN(summary);
  CHECK(valid >= runs * 99 / 100);
  CHECK(coverage >= 0.93 - 2.58 * se);
  CHECK(coverage <= 0.97 + 2.58 * se);
  CHECK(clamped >= runs / 20);
  CHECK(clamped_coverage >= 0.90 - 2.58 * se_clamped);
}

TEST_CASE("the iteration count is the number of steps tried", "[refined]") {
  // With max_iterations = 1 and one fit (ζ known: no ζ-held stage; no outlier
  // rounds) exactly one step is tried, converged or not.
  RefinedOptions<double> o;
  o.magnitude = 60;
  o.known_damping = 0.01;
  o.outlier_threshold = 0;
  o.max_iterations = 1;
  RefinedEstimator<double> est(o);
  for (int k = 0; k <= 180; ++k) {
    const double t = k / 300.0;
    est.update(t, swayless_test::velocity_step_response(t, 4.273, 0.01, 60) + 0.3 * std::sin(97.0 * k));
  }
  CHECK(est.refine().iterations == 1);
}
