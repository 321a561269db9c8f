// The shaper family of design/robust_shapers.hpp against truths the code does not
// contain: the closed-form sensitivity curves of the symmetric undamped shapers
// (|cos(θ/2)|^n), the EI family's defining property (every hump exactly V_tol, found
// here by a numerical maximisation), V = 0 at the design point for the damped ZV
// family, and the convolution's product rule V_{S⊗Z} = V_S · V_Z.
#include <catch2/catch.hpp>
#include <cmath>
#include <complex>
#include <string>
#include <swayless/swayless.hpp>
#include <vector>

#include "test_helpers.hpp"

using namespace swayless;

namespace {

// Local maxima of V over [lo, hi]·wn: a grid, then a golden-section refinement of each.
std::vector<double> family_hump_heights(const ImpulseShaper<double>& s, double wn, double zeta, double lo, double hi) {
  const int n = 4000;
  std::vector<double> w(n + 1), v(n + 1);
  for (int k = 0; k <= n; ++k) {
    w[k] = wn * (lo + (hi - lo) * k / n);
    v[k] = s.residual_vibration(w[k], zeta);
  }
  std::vector<double> out;
  for (int k = 1; k < n; ++k) {
    if (!(v[k] > v[k - 1] && v[k] >= v[k + 1])) continue;
    double a = w[k - 1], b = w[k + 1];
    const double g = (std::sqrt(5.0) - 1) / 2;
    for (int it = 0; it < 200; ++it) {
      const double c = b - g * (b - a), d = a + g * (b - a);
      if (s.residual_vibration(c, zeta) > s.residual_vibration(d, zeta))
        b = d;
      else
        a = c;
    }
    out.push_back(s.residual_vibration((a + b) / 2, zeta));
  }
  return out;
}

double family_sum(const ImpulseShaper<double>& s) {
  double total = 0;
  for (int i = 0; i < s.count; ++i) total += s.amplitudes[static_cast<std::size_t>(i)];
  return total;
}

}  // namespace

TEST_CASE("undamped ZV, ZVD, ZVDD: the closed-form curves |cos(theta/2)|^n, theta = pi w / wn", "[shapers]") {
  const double wn = 2.7;
  const std::pair<ShaperKind, int> cases[] = {{ShaperKind::zv, 1}, {ShaperKind::zvd, 2}, {ShaperKind::zvdd, 3}};
  for (const auto& [kind, power] : cases) {
    const ImpulseShaper<double> s = design_shaper(kind, wn, 0.0);
    INFO(to_string(kind));
    CHECK(s.count == power + 1);
    CHECK(s.duration() == Approx(power * pi<double> / wn).epsilon(1e-14));
    CHECK(family_sum(s) == Approx(1).epsilon(1e-15));
    for (double r = 0.05; r < 2.5; r += 0.0731) {
      const double theta = pi<double> * r;
      CHECK(s.residual_vibration(r * wn, 0.0) == Approx(std::pow(std::abs(std::cos(theta / 2)), power)).margin(1e-12));
    }
  }
  // the textbook amplitudes
  const ImpulseShaper<double> zvd = design_shaper(ShaperKind::zvd, wn, 0.0);
  CHECK(zvd.amplitudes[0] == Approx(0.25).margin(1e-15));
  CHECK(zvd.amplitudes[1] == Approx(0.5).margin(1e-15));
  CHECK(zvd.amplitudes[2] == Approx(0.25).margin(1e-15));
}

TEST_CASE("damped ZV, ZVD, ZVDD leave no vibration at the design point, ZVD and ZVDD none to first order",
          "[shapers]") {
  for (const double zeta : {0.01, 0.05, 0.2, 0.5, 0.9}) {
    const double wn = 3.3;
    for (const ShaperKind kind : {ShaperKind::zv, ShaperKind::zvd, ShaperKind::zvdd}) {
      const ImpulseShaper<double> s = design_shaper(kind, wn, zeta);
      INFO(to_string(kind) << " zeta " << zeta);
      CHECK(s.residual_vibration(wn, zeta) < 1e-12);
      CHECK(family_sum(s) == Approx(1).epsilon(1e-14));
      if (kind != ShaperKind::zv) {  // V(wn (1 + h)) = O(h^2) (ZVD), O(h^3) (ZVDD)
        const double h = 1e-3, v = s.residual_vibration(wn * (1 + h), zeta);
        CHECK(v < (kind == ShaperKind::zvd ? 5.0 : 10.0) * std::pow(h, kind == ShaperKind::zvd ? 2 : 3));
      }
    }
  }
}

TEST_CASE("undamped EI, two-hump and three-hump EI: every hump of the curve is exactly V_tol", "[shapers]") {
  const double wn = 4.273;
  for (const double v_tol : {0.02, 0.05, 0.1}) {
    const std::pair<ShaperKind, std::size_t> cases[] = {
        {ShaperKind::ei, 1}, {ShaperKind::two_hump_ei, 2}, {ShaperKind::three_hump_ei, 3}};
    for (const auto& [kind, humps] : cases) {
      const ImpulseShaper<double> s = design_shaper(kind, wn, 0.0, v_tol);
      INFO(to_string(kind) << " V_tol " << v_tol);
      CHECK(family_sum(s) == Approx(1).epsilon(1e-15));
      for (int i = 0; i < s.count; ++i) CHECK(s.amplitudes[static_cast<std::size_t>(i)] > 0);
      // the humps inside the insensitive band (the curve's next maxima, near 2 wn, are large)
      const std::vector<double> h = family_hump_heights(s, wn, 0.0, 0.3, 1.7);
      REQUIRE(h.size() == humps);
      for (const double height : h) CHECK(height == Approx(v_tol).margin(1e-12));
      // EI and three-hump: a hump at wn itself; two-hump: a zero there
      CHECK(s.residual_vibration(wn, 0.0) == Approx(humps == 2 ? 0.0 : v_tol).margin(1e-12));
    }
  }
  // EI's zeros: cos(pi w / wn) = -(1 - V)/(1 + V)
  const double v_tol = 0.05;
  const ImpulseShaper<double> ei = design_shaper(ShaperKind::ei, wn, 0.0, v_tol);
  const double theta = std::acos(-(1 - v_tol) / (1 + v_tol));
  CHECK(ei.residual_vibration(wn * theta / pi<double>, 0.0) < 1e-13);
  CHECK(ei.residual_vibration(wn * (2 - theta / pi<double>), 0.0) < 1e-13);
}

TEST_CASE("damped EI family (the weighted form in circulation): its humps measured", "[shapers]") {
  // The form used by motion firmware (the undamped amplitudes weighted by K_d^i),
  // not an EI design for zeta > 0: its humps drift below V_tol as zeta grows (the
  // numbers of docs/robust_shapers.md).
  const double wn = 4.273, v_tol = 0.05;
  for (const double zeta : {0.05, 0.1, 0.2}) {
    for (const ShaperKind kind : {ShaperKind::ei, ShaperKind::two_hump_ei, ShaperKind::three_hump_ei}) {
      const ImpulseShaper<double> s = design_shaper(kind, wn, zeta, v_tol);
      const std::vector<double> h = family_hump_heights(s, wn, zeta, 0.3, 1.7);
      double highest = 0;
      for (const double x : h) highest = std::max(highest, x);
      INFO(to_string(kind) << " zeta " << zeta << ": " << h.size() << " humps, highest " << 100 * highest << " %");
      CHECK(!h.empty());
      // measured: below V_tol (EI 4.25 / 3.55 / 2.37 %, two-hump 4.09 / 3.29 / 2.05 %,
      // three-hump 4.04 / 3.28 / 1.07 % at zeta 0.05 / 0.1 / 0.2): never above it here
      CHECK(highest <= v_tol);
      CHECK(highest > 0.2 * v_tol);
    }
  }
}

TEST_CASE("the real-time frame: the first impulse is K, S's insensitivity is kept (V_G = V_S V_Z <= V_S)",
          "[shapers]") {
  const double wn = 4.273;
  for (const double zeta : {0.0, 0.05, 0.3}) {
    for (const ShaperKind kind : {ShaperKind::zv, ShaperKind::zvd, ShaperKind::zvdd, ShaperKind::ei}) {
      const ImpulseShaper<double> s = design_shaper(kind, wn, zeta);
      for (const double K : {0.05, 0.125, 0.2, s.first_impulse()}) {
        if (K > s.first_impulse()) continue;
        const ImpulseShaper<double> g = real_time_shaper(kind, wn, zeta, K);
        INFO(to_string(kind) << " zeta " << zeta << " K " << K);
        CHECK(g.real_time_frame);
        CHECK(g.first_impulse() == K);
        CHECK(g.times[0] == 0);
        CHECK(family_sum(g) == Approx(1).epsilon(1e-14));
        for (int i = 0; i < g.count; ++i) CHECK(g.amplitudes[static_cast<std::size_t>(i)] >= 0);
        const double T = pi<double> / (wn * std::sqrt(1 - zeta * zeta));
        const bool same = K == s.first_impulse();
        CHECK(g.duration() == Approx(s.duration() + (same ? 0 : T)).epsilon(1e-14));
        // Z = K/a0 + (1 - K/a0) e^{-sT}: the product rule, and V_G <= V_S everywhere
        const double r = K / s.first_impulse();
        for (double x = 0.1; x < 3; x += 0.0173) {
          const double w = x * wn;
          const double wd = w * std::sqrt(1 - zeta * zeta);
          const std::complex<double> z =
              r * std::exp(-zeta * w * T) + (1 - r) * std::exp(std::complex<double>(0, wd * T));
          const double vz = same ? 1.0 : std::abs(z);
          CHECK(g.residual_vibration(w, zeta) == Approx(s.residual_vibration(w, zeta) * vz).margin(1e-12));
          CHECK(g.residual_vibration(w, zeta) <= s.residual_vibration(w, zeta) + 1e-14);
        }
      }
    }
  }
  // at K = a0 the design itself (ZVD at K = 1/4, undamped)
  const ImpulseShaper<double> zvd = real_time_shaper(ShaperKind::zvd, wn, 0.0, 0.25);
  CHECK(zvd.count == 3);
  CHECK(zvd.amplitudes[1] == Approx(0.5).margin(1e-15));
  // the K-family is the paper's filter
  const ImpulseShaper<double> kf = real_time_shaper(ShaperKind::k_family, wn, 0.02, 0.25);
  const TimeDelayFilter<double> tdf = design_tdf(wn, 0.02, 0.25);
  REQUIRE(kf.count == 3);
  for (std::size_t i = 0; i < 3; ++i) {
    CHECK(kf.amplitudes[i] == tdf.amplitudes()[i]);
    CHECK(kf.times[i] == tdf.delays()[i]);
  }
  CHECK(kf.residual_vibration(wn * 1.1, 0.02) == Approx(tdf.residual_vibration(wn * 1.1, 0.02)).epsilon(1e-14));
}

TEST_CASE("a design that cannot start with K is refused with the largest K it takes", "[shapers][bad_input]") {
  const double wn = 4.273;
  const ShaperDesign<double> d = try_real_time_shaper(ShaperKind::two_hump_ei, wn, 0.0, 0.25);
  CHECK(d.status == ShaperDesignStatus::first_step_too_large);
  CHECK(d.max_first_step == Approx(design_shaper(ShaperKind::two_hump_ei, wn, 0.0).first_impulse()));
  CHECK(d.max_first_step < 0.25);
  try {
    real_time_shaper(ShaperKind::three_hump_ei, wn, 0.0, 0.25);
    FAIL("no exception");
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    CHECK(m.find("three_hump_ei") != std::string::npos);
    CHECK(m.find("K = 0.25") != std::string::npos);
    CHECK(m.find("first impulse is 0.1") != std::string::npos);
  }
  // and every other bad value, named
  CHECK(try_design_shaper(ShaperKind::zv, -1.0, 0.0).status == ShaperDesignStatus::natural_frequency_not_positive);
  CHECK(try_design_shaper(ShaperKind::zv, std::nan(""), 0.0).status ==
        ShaperDesignStatus::natural_frequency_not_positive);
  CHECK(try_design_shaper(ShaperKind::zv, 1.0, 1.0).status == ShaperDesignStatus::damping_out_of_range);
  CHECK(try_design_shaper(ShaperKind::ei, 1.0, 0.0, 0.0).status == ShaperDesignStatus::tolerance_out_of_range);
  CHECK(try_design_shaper(ShaperKind::ei, 1.0, 0.0, 0.5).status == ShaperDesignStatus::tolerance_out_of_range);
  CHECK(try_design_shaper(ShaperKind::zv, 1.0, 0.0, 0.7).ok());  // V_tol only for the EI family
  CHECK(try_design_shaper(ShaperKind::zv, 1e-320, 0.0).status == ShaperDesignStatus::not_representable);
  CHECK(try_design_shaper(static_cast<ShaperKind>(42), 1.0, 0.0).status == ShaperDesignStatus::kind_unknown);
  CHECK(try_real_time_shaper(ShaperKind::zvd, 1.0, 0.0, 0.0).status == ShaperDesignStatus::gain_out_of_range);
  CHECK(try_real_time_shaper(ShaperKind::zvd, 1.0, 0.0, 1.5).status == ShaperDesignStatus::gain_out_of_range);
  CHECK(try_real_time_shaper(ShaperKind::k_family, 1.0, 0.0, 0.6).status == ShaperDesignStatus::gain_out_of_range);
  CHECK_THROWS_WITH(design_shaper(ShaperKind::zv, -2.0, 0.0), Catch::Contains("got -2"));
  CHECK_THROWS_WITH(design_shaper(ShaperKind::ei, 1.0, 0.0, 0.7),
                    Catch::Contains("v_tol must be in (0, 0.5), got 0.7"));
  CHECK_THROWS_WITH(real_time_shaper(ShaperKind::zvd, 1.0, 0.0, 2.0), Catch::Contains("got 2"));
}

TEST_CASE("worst_residual is the largest V over the interval, at both damping bounds", "[shapers]") {
  const ImpulseShaper<double> s = real_time_shaper(ShaperKind::ei, 4.273, 0.01, 0.25);
  const double lo = 4.273 * 0.9, hi = 4.273 * 1.1;
  double brute = 0;
  for (int k = 0; k <= 128; ++k)
    for (const double z : {0.0, 0.03}) brute = std::max(brute, s.residual_vibration(lo + (hi - lo) * k / 128, z));
  CHECK(s.worst_residual(lo, hi, 0.0, 0.03) == brute);
  CHECK(s.worst_residual(lo, hi, 0.0, 0.03, 1) >= s.residual_vibration(lo, 0.0));  // points < 2: both ends
}

TEST_CASE("recommend_shaper: the shortest design that holds V_tol over the interval, else the most robust",
          "[shapers]") {
  const double wn = 4.273, zeta = 0.01, K = 0.25;
  // a precise estimate: the K-family (the paper's filter, the shortest) holds 5 % over +-1.96 sigma
  const ShaperRecommendation<double> sure = recommend_shaper(wn, 0.002 * wn, zeta, 0.002, K);
  REQUIRE(sure.choice() != nullptr);
  CHECK(sure.choice()->meets);
  // the choice is the shortest of those that meet, checked here by brute force
  double shortest = 1e9;
  for (const ShaperChoice<double>& c : sure.table)
    if (c.status == ShaperDesignStatus::ok && c.meets) shortest = std::min(shortest, c.shaper.duration());
  CHECK(sure.choice()->shaper.duration() == shortest);
  // the rows: two- and three-hump EI cannot start with K = 1/4
  CHECK(sure.table[static_cast<std::size_t>(ShaperKind::two_hump_ei)].status ==
        ShaperDesignStatus::first_step_too_large);
  CHECK(sure.table[static_cast<std::size_t>(ShaperKind::three_hump_ei)].status ==
        ShaperDesignStatus::first_step_too_large);
  // an unsure one (sigma 8 %): no design of the frame holds 5 %; the most robust is chosen, flagged
  const ShaperRecommendation<double> unsure = recommend_shaper(wn, 0.08 * wn, zeta, 0.01, K);
  REQUIRE(unsure.choice() != nullptr);
  double most_robust = 1e9;
  for (const ShaperChoice<double>& c : unsure.table)
    if (c.status == ShaperDesignStatus::ok) most_robust = std::min(most_robust, c.worst_residual);
  CHECK(unsure.choice()->worst_residual == most_robust);
  if (!unsure.choice()->meets) CHECK(unsure.choice()->worst_residual > 0.05);
  // a lower first step opens the multi-hump designs and holds more
  const ShaperRecommendation<double> low = recommend_shaper(wn, 0.08 * wn, zeta, 0.01, 0.1);
  CHECK(low.table[static_cast<std::size_t>(ShaperKind::two_hump_ei)].status == ShaperDesignStatus::ok);
  CHECK(low.choice()->worst_residual < unsure.choice()->worst_residual);
  // invalid estimates: no recommendation
  CHECK(recommend_shaper(-1.0, 0.1, 0.0, 0.0, K).recommended == -1);
  CHECK(recommend_shaper(wn, std::nan(""), 0.0, 0.0, K).recommended == -1);
  CHECK(recommend_shaper(wn, 0.1, 0.0, 0.0, K, 0.0).recommended == -1);
}

TEST_CASE("worst_residual of a NaN interval is NaN, not the largest finite value", "[shapers][bad_input]") {
  const ImpulseShaper<double> s = design_shaper(ShaperKind::zvd, 4.273, 0.0);
  CHECK(std::isnan(s.worst_residual(std::nan(""), 5.0, 0.0, 0.0)));
  CHECK(std::isnan(s.worst_residual(4.0, 5.0, 0.0, std::nan(""))));
  CHECK(s.worst_residual(4.0, 5.0, 0.0, 0.0) > 0);
}
