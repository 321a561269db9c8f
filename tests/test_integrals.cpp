#include <catch2/catch.hpp>
#include <cmath>

#include "swayless/estimate/integrals.hpp"
#include "test_helpers.hpp"

using swayless::IteratedIntegrals;
using swayless::SampleStatus;
using swayless::TrapezoidCascade;

namespace {
// Analytic iterated integrals from 0 of sin t: I1 = 1 − cos t, I2 = t − sin t, I3 = t²/2 + cos t − 1.
double sin_integral(int n, double t) {
  switch (n) {
    case 0: return std::sin(t);
    case 1: return 1 - std::cos(t);
    case 2: return t - std::sin(t);
    default: return t * t / 2 + std::cos(t) - 1;
  }
}
template <class Integrator>
double max_error_sin(double h, double t_end, double jitter, double w = 1.0) {
  Integrator in;
  const auto ts = swayless_test::sample_times(h, t_end, jitter, 7);
  double worst = 0;
  for (double t : ts) {
    in.update(t, std::sin(w * t));
    if (in.count() < 5) continue;
    for (int n = 1; n <= 3; ++n) {
      const double exact = sin_integral(n, w * t) / std::pow(w, n);
      worst = std::max(worst, std::abs(in.integral(n) - exact) / std::max(1.0, std::abs(exact)));
    }
  }
  return worst;
}
}  // namespace

TEST_CASE("integrals of a cubic are exact for any sample spacing", "[integrals]") {
  // x = 1 + 2t − 3t² + 0.5t³, integrals from 0 by hand.
  auto x = [](double t) { return 1 + 2 * t - 3 * t * t + 0.5 * t * t * t; };
  auto i1 = [](double t) { return t + t * t - t * t * t + t * t * t * t / 8; };
  auto i2 = [](double t) { return t * t / 2 + t * t * t / 3 - t * t * t * t / 4 + t * t * t * t * t / 40; };
  auto i3 = [](double t) {
    return t * t * t / 6 + t * t * t * t / 12 - t * t * t * t * t / 20 + t * t * t * t * t * t / 240;
  };
  for (double jitter : {0.0, 0.3, 0.6}) {
    IteratedIntegrals<double> in;
    for (double t : swayless_test::sample_times(0.01, 2.0, jitter, 3)) {
      REQUIRE(in.update(t, x(t)) == SampleStatus::ok);
      if (in.count() < 4) continue;  // start-up uses lower-order pieces until the 4th sample
      CHECK(in.integral(1) == Approx(i1(t)).epsilon(1e-12).margin(1e-13));
      CHECK(in.integral(2) == Approx(i2(t)).epsilon(1e-12).margin(1e-13));
      CHECK(in.integral(3) == Approx(i3(t)).epsilon(1e-12).margin(1e-13));
    }
  }
}

TEST_CASE("cubic-interpolant integrals converge at 4th order, the trapezoid cascade at 2nd", "[integrals]") {
  const double e1 = max_error_sin<IteratedIntegrals<double>>(0.02, 5.0, 0.0);
  const double e2 = max_error_sin<IteratedIntegrals<double>>(0.01, 5.0, 0.0);
  const double t1 = max_error_sin<TrapezoidCascade<double>>(0.02, 5.0, 0.0);
  const double t2 = max_error_sin<TrapezoidCascade<double>>(0.01, 5.0, 0.0);
  CHECK(std::log2(e1 / e2) > 3.7);
  CHECK(std::log2(t1 / t2) == Approx(2.0).margin(0.15));
  CHECK(e2 < 1e-3 * t2);
}

TEST_CASE("jittered sampling keeps the accuracy", "[integrals]") {
  const double uniform = max_error_sin<IteratedIntegrals<double>>(0.01, 5.0, 0.0);
  const double jittered = max_error_sin<IteratedIntegrals<double>>(0.01, 5.0, 0.3);
  CHECK(jittered < 1e-8);
  CHECK(jittered < 20 * uniform);
}

TEST_CASE("long runs stay accurate in double and float is usable", "[integrals]") {
  // 10^6 samples of sin at 1 kHz (1000 s): relative error of I1..I3 stays small.
  CHECK(max_error_sin<IteratedIntegrals<double>>(1e-3, 1000.0, 0.0) < 1e-9);
  // float over a 1 s identification-sized window at 300 Hz
  IteratedIntegrals<float> f;
  for (int k = 0; k <= 300; ++k) {
    const float t = static_cast<float>(k) / 300.0f;
    f.update(t, std::sin(4.0f * t));
  }
  const double t = 1.0;
  for (int n = 1; n <= 3; ++n) CHECK(f.integral(n) == Approx(sin_integral(n, 4 * t) / std::pow(4.0, n)).epsilon(2e-5));
}

TEST_CASE("higher orders follow Cauchy's formula", "[integrals]") {
  // x = 1: I_n = t^n / n!
  IteratedIntegrals<double, 6> in;
  for (double t : swayless_test::sample_times(0.05, 3.0, 0.2, 11)) in.update(t, 1.0);
  const double t = in.time();
  double fact = 1;
  for (int n = 1; n <= 6; ++n) {
    fact *= n;
    CHECK(in.integral(n) == Approx(std::pow(t, n) / fact).epsilon(1e-12));
  }
}

TEST_CASE("bad samples are rejected and change nothing", "[integrals]") {
  IteratedIntegrals<double> in;
  for (int k = 0; k < 10; ++k) in.update(0.1 * k, std::sin(0.1 * k));
  const auto before = in.values();
  CHECK(in.update(0.85, 1.0) == SampleStatus::rejected_time);  // earlier than the last
  CHECK(in.update(0.9, 1.0) == SampleStatus::rejected_time);   // equal to the last
  CHECK(in.update(std::nan(""), 1.0) == SampleStatus::rejected_time);
  CHECK(in.update(1.0, std::nan("")) == SampleStatus::rejected_value);
  CHECK(in.update(1.0, HUGE_VAL) == SampleStatus::rejected_value);
  CHECK(in.values() == before);
  CHECK(in.count() == 10);
  in.reset();
  CHECK(in.count() == 0);
  CHECK(in.integral(3) == 0.0);
}

TEST_CASE("integration starts at the first sample time", "[integrals]") {
  IteratedIntegrals<double> in;
  for (int k = 0; k <= 100; ++k) in.update(2.0 + 0.01 * k, 3.0);
  CHECK(in.start_time() == 2.0);
  CHECK(in.integral(1) == Approx(3.0).epsilon(1e-12));
  CHECK(in.integral(2) == Approx(1.5).epsilon(1e-12));
  // after reset() the start is the next first sample, from that sample on
  in.reset();
  CHECK(in.start_time() == 0.0);
  in.update(5.0, 1.0);
  CHECK(in.start_time() == 5.0);
  in.update(5.5, 1.0);
  CHECK(in.start_time() == 5.0);
}

TEST_CASE("the unrolled N = 3 path agrees with the general one", "[integrals]") {
  // N = 3 runs the closed-form steady-state update; N = 4 the general Newton/Taylor one.
  IteratedIntegrals<double, 3> fast;
  IteratedIntegrals<double, 4> general;
  IteratedIntegrals<float, 3> fast_f;
  IteratedIntegrals<float, 4> general_f;
  for (double t : swayless_test::sample_times(1.0 / 300, 3.0, 0.3, 5)) {
    const double x = std::sin(4.273 * t) + 0.2 * t * t;
    fast.update(t, x);
    general.update(t, x);
    fast_f.update(static_cast<float>(t), static_cast<float>(x));
    general_f.update(static_cast<float>(t), static_cast<float>(x));
    for (int n = 1; n <= 3; ++n) {
      CHECK(fast.integral(n) == Approx(general.integral(n)).epsilon(1e-13).margin(1e-15));
      CHECK(fast_f.integral(n) == Approx(general_f.integral(n)).epsilon(2e-5).margin(1e-6));
    }
  }
}
