#include <catch2/catch.hpp>
#include <cmath>
#include <complex>

#include "swayless/design/tdf.hpp"

using namespace swayless;

namespace {
// G(s) of eq. 2 at a complex s, evaluated independently of the library.
// |G(s)| relative to the size of its terms (the terms grow like e^{ζω d} at the pole).
double relative_G(const TimeDelayFilter<double>& f, std::complex<double> s) {
  const auto a = f.amplitudes();
  const auto d = f.delays();
  std::complex<double> g = 0;
  double size = 0;
  for (int i = 0; i < 3; ++i) {
    g += a[i] * std::exp(-s * d[i]);
    size += std::abs(a[i] * std::exp(-s * d[i]));
  }
  return std::abs(g) / size;
}
std::complex<double> G(const TimeDelayFilter<double>& f, std::complex<double> s) {
  const auto a = f.amplitudes();
  const auto d = f.delays();
  std::complex<double> g = 0;
  for (int i = 0; i < 3; ++i) g += a[i] * std::exp(-s * d[i]);
  return g;
}
}  // namespace

TEST_CASE("paper section II-B numbers: T and A1 v_max", "[tdf][paper]") {
  const auto f = design_tdf(2 * M_PI, 0.1, 0.25);
  CHECK(f.T == Approx(0.50252).margin(5e-6));
  CHECK(f.A1 * 240 == Approx(122.5435).margin(5e-4));
  // The paper's own estimates give its reported design (T̂ = 0.5035 s, Â1·v_max = 122.4086).
  const auto g = design_tdf(6.2692, 0.0971, 0.25);
  CHECK(g.T == Approx(0.5035).margin(5e-5));
  CHECK(g.A1 * 240 == Approx(122.4086).margin(2e-3));
}

TEST_CASE("amplitudes sum to one and the zeros cancel the mode's poles", "[tdf]") {
  for (double zeta : {0.0, 0.01, 0.1, 0.3, 0.7})
    for (double K : {0.0, 0.1, 0.25, 0.4})
      for (int m : {0, 1, 3}) {
        const double wn = 3.7;
        if (K > max_first_step_gain(zeta, m)) continue;
        const auto f = design_tdf(wn, zeta, K, m);
        INFO("zeta " << zeta << " K " << K << " m " << m);
        CHECK(f.K + f.A1 + f.A2 == Approx(1.0));
        CHECK(f.A1 > 0);
        CHECK(f.A2 >= 0);
        const std::complex<double> pole(-zeta * wn, wn * std::sqrt(1 - zeta * zeta));
        CHECK(relative_G(f, pole) < 1e-13);
        CHECK(f.residual_vibration(wn, zeta) < 1e-12);
        CHECK(f.delays()[1] == Approx((1 + 2 * m) * f.T));
        CHECK(f.delays()[2] == Approx((2 + 2 * m) * f.T));
      }
}

TEST_CASE("zeta = 0: K = 1/2 is ZV, K = 1/4 is ZVD", "[tdf]") {
  const auto zv = design_tdf(1.0, 0.0, 0.5);
  CHECK(zv.A1 == Approx(0.5));
  CHECK(zv.A2 == Approx(0.0).margin(1e-15));
  const auto zvd = design_tdf(1.0, 0.0, 0.25);
  CHECK(zvd.A1 == Approx(0.5));
  CHECK(zvd.A2 == Approx(0.25));
  // ZVD has zero slope of V at the design point, ZV does not: it is more robust.
  CHECK(zvd.residual_vibration(1.1, 0.0) < 0.5 * zv.residual_vibration(1.1, 0.0));
  // Robustness is symmetric in K and 1/2 − K.
  const auto a = design_tdf(1.0, 0.0, 0.1), b = design_tdf(1.0, 0.0, 0.4);
  for (double w : {0.5, 0.8, 1.2, 1.7}) CHECK(a.residual_vibration(w, 0.0) == Approx(b.residual_vibration(w, 0.0)));
}

TEST_CASE("frequency response: G(j0) = 1, notch at the damped frequency for zeta = 0", "[tdf]") {
  const auto f = design_tdf(4.273, 0.0, 0.25);
  CHECK(std::abs(f.frequency_response(0.0)) == Approx(1.0));
  CHECK(std::abs(f.frequency_response(4.273)) < 1e-12);
  for (double w : {0.3, 2.0, 7.0}) CHECK(std::abs(f.frequency_response(w) - G(f, {0, w})) < 1e-12);
  // periodic in 2π/T
  CHECK(std::abs(f.frequency_response(1.0)) == Approx(std::abs(f.frequency_response(1.0 + 2 * M_PI / f.T))));
}

TEST_CASE("residual vibration of the plain step is one", "[tdf]") {
  TimeDelayFilter<double> step;
  step.K = 1;
  step.T = 0;  // a single impulse at t = 0
  CHECK(step.residual_vibration(3.0, 0.05) == Approx(1.0));
}

TEST_CASE("design validation names the value", "[tdf][errors]") {
  REQUIRE_THROWS_WITH(design_tdf(0.0, 0.1, 0.25), Catch::Contains("wn") && Catch::Contains("0"));
  REQUIRE_THROWS_WITH(design_tdf(-2.0, 0.1, 0.25), Catch::Contains("-2"));
  REQUIRE_THROWS_WITH(design_tdf(std::nan(""), 0.1, 0.25), Catch::Contains("wn"));
  REQUIRE_THROWS_WITH(design_tdf(2.0, 1.0, 0.25), Catch::Contains("zeta") && Catch::Contains("1"));
  REQUIRE_THROWS_WITH(design_tdf(2.0, -0.1, 0.25), Catch::Contains("-0.1"));
  REQUIRE_THROWS_WITH(design_tdf(2.0, 0.1, 1.5), Catch::Contains("K") && Catch::Contains("1.5"));
  REQUIRE_THROWS_WITH(design_tdf(2.0, 0.1, -0.5), Catch::Contains("-0.5"));
  REQUIRE_THROWS_WITH(design_tdf(2.0, 0.0, 0.75),
                      Catch::Contains("A2") && Catch::Contains("exceed v_max") && Catch::Contains("0.5"));
  REQUIRE_THROWS_WITH(design_tdf(2.0, 0.0, 0.25, -1), Catch::Contains("extra_periods"));
  CHECK(try_design_tdf(2.0, 0.0, 0.75).status == DesignStatus::negative_amplitude);
  CHECK(try_design_tdf(2.0, 0.0, 0.5).ok());  // the boundary K = M/(1+M) itself is allowed
  CHECK(max_first_step_gain(0.0) == Approx(0.5));
}

TEST_CASE("float designer", "[tdf][float]") {
  const auto f = design_tdf(6.2831853f, 0.1f, 0.25f);
  CHECK(f.T == Approx(0.50252f).margin(1e-5));
  CHECK(f.A1 * 240.0f == Approx(122.5435f).margin(1e-3));
}
