#include <Eigen/Dense>
#include <array>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <functional>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "alloc_counter.hpp"
#include "swayless/estimate/algebraic_estimator.hpp"
#include "swayless/estimate/refined_estimator.hpp"
#include "test_helpers.hpp"

using namespace swayless;
using swayless_test::rel_err;

namespace {
// Feeds the analytic velocity-step response sampled at `times` and returns the last
// valid estimate at or before t_lock.
template <typename Scalar>
ModeEstimate<Scalar> run_velocity(double wn, double zeta, double V, const std::vector<double>& times, double t_lock,
                                  std::optional<Scalar> known = {}) {
  AlgebraicOptions<Scalar> o;
  o.magnitude = static_cast<Scalar>(V);
  o.known_damping = known;
  AlgebraicEstimator<Scalar> est(o);
  ModeEstimate<Scalar> last;
  for (double t : times) {
    if (t > t_lock + 1e-12) break;
    est.update(static_cast<Scalar>(t), static_cast<Scalar>(swayless_test::velocity_step_response(t, wn, zeta, V)));
    if (est.estimate().ok()) last = est.estimate();
  }
  return last;
}
std::vector<double> uniform_times(double rate, double t_end) {
  std::vector<double> t;
  for (int k = 0; k / rate <= t_end + 1e-12; ++k) t.push_back(k / rate);
  return t;
}
}  // namespace

TEST_CASE("paper section II-B case: far below the paper's error", "[estimator][paper]") {
  const double wn = 2 * M_PI, zeta = 0.1, V = 0.25 * 240;
  SECTION("100 Hz, lock at 0.45 s: |dw|/w <= 1e-5, |dz|/z <= 1e-4 (paper: 2.2e-3, 2.9e-2)") {
    const auto e = run_velocity<double>(wn, zeta, V, uniform_times(100, 0.45), 0.45);
    REQUIRE(e.ok());
    CHECK(e.time == Approx(0.45));
    CHECK(rel_err(e.wn, wn) <= 1e-5);
    CHECK(rel_err(e.zeta, zeta) <= 1e-4);
    CHECK(e.condition > 1);
    CHECK(std::isfinite(e.condition));
  }
  SECTION("48 Hz: <= 2e-4 and <= 2e-3") {
    const auto e = run_velocity<double>(wn, zeta, V, uniform_times(48, 0.45), 0.45);
    REQUIRE(e.ok());
    CHECK(rel_err(e.wn, wn) <= 2e-4);
    CHECK(rel_err(e.zeta, zeta) <= 2e-3);
  }
  SECTION("the trapezoid cascade of the paper's level is two orders worse") {
    TrapezoidCascade<double> tc;
    for (double t : uniform_times(100, 0.45)) tc.update(t, swayless_test::velocity_step_response(t, wn, zeta, V));
    const double t = tc.time();
    Eigen::Matrix2d B;
    B << tc.integral(1), tc.integral(2) - V * t * t * t / 6, tc.integral(2), tc.integral(3) - V * std::pow(t, 4) / 24;
    const Eigen::Vector2d p = B.colPivHouseholderQr().solve(Eigen::Vector2d(-tc.x(), -tc.integral(1)));
    const double w = std::sqrt(p(1)), z = p(0) / (2 * w);
    CHECK(rel_err(w, wn) > 1e-3);  // ≈ 1.8e-3, the paper's 0.22 % level
    CHECK(rel_err(z, zeta) > 1e-2);
  }
}

TEST_CASE("float estimator is usable", "[estimator][float]") {
  const auto e = run_velocity<float>(2 * M_PI, 0.1, 60, uniform_times(100, 0.45), 0.45);
  REQUIRE(e.ok());
  CHECK(rel_err(e.wn, 2 * M_PI) < 1e-3);
  CHECK(rel_err(e.zeta, 0.1) < 2e-2);
}

TEST_CASE("condition number agrees with an SVD", "[estimator]") {
  for (int i = 0; i < 50; ++i) {
    Eigen::Matrix2d m = Eigen::Matrix2d::Random() * std::pow(10.0, i % 7 - 3);
    const Eigen::JacobiSVD<Eigen::Matrix2d> svd(m);
    const double ref = svd.singularValues()(0) / svd.singularValues()(1);
    CHECK(condition_number_2x2(m(0, 0), m(0, 1), m(1, 0), m(1, 1)) == Approx(ref).epsilon(1e-9));
  }
  CHECK(std::isinf(condition_number_2x2(1.0, 2.0, 2.0, 4.0)));
}

TEST_CASE("position-step form (matrix A, eq. 13-14) on the spring-mass model", "[estimator]") {
  const double wn = 3.0, zeta = 0.05, K = 20.0;
  AlgebraicOptions<double> o;
  o.input = StepInput::position;
  o.magnitude = K;
  AlgebraicEstimator<double> est(o);
  for (double t : uniform_times(200, 0.6)) est.update(t, swayless_test::position_step_response(t, wn, zeta, K));
  const auto e = est.estimate();
  REQUIRE(e.ok());
  CHECK(rel_err(e.wn, wn) < 1e-6);
  CHECK(rel_err(e.zeta, zeta) < 1e-4);
}

TEST_CASE("known-damping form solves for wn alone", "[estimator]") {
  SECTION("zeta = 0 plant, zeta = 0 assumed (the paper's experiment)") {
    const auto e = run_velocity<double>(4.273, 0.0, 60, uniform_times(300, 0.6), 0.6, 0.0);
    REQUIRE(e.ok());
    CHECK(e.zeta == 0.0);
    CHECK(rel_err(e.wn, 4.273) < 1e-7);
  }
  SECTION("known non-zero damping") {
    const auto e = run_velocity<double>(6.0, 0.2, 60, uniform_times(300, 0.5), 0.5, 0.2);
    REQUIRE(e.ok());
    CHECK(rel_err(e.wn, 6.0) < 1e-7);
  }
}

TEST_CASE("statuses: not yet valid, singular, non-positive stiffness, damping out of range", "[estimator]") {
  AlgebraicOptions<double> o;
  o.magnitude = 60;
  AlgebraicEstimator<double> est(o);
  CHECK(est.estimate().status == EstimateStatus::not_yet_valid);
  CHECK(est.update(0.0, 0.0) == EstimateStatus::not_yet_valid);
  CHECK(est.update(0.01, 0.0) == EstimateStatus::not_yet_valid);

  SECTION("no motion at all: singular") {
    for (int k = 2; k < 50; ++k) est.update(0.01 * k, 0.0);
    CHECK(est.estimate().status == EstimateStatus::singular);
    CHECK(std::isinf(est.estimate().condition));
  }
  SECTION("unstable plant (x'' - 4x = -4Vt): wn^2 <= 0") {
    // from rest: x = V t − (V/2) sinh(2t)
    for (int k = 2; k < 50; ++k) {
      const double t = 0.01 * k;
      est.update(t, 60 * t - 30 * std::sinh(2 * t));
    }
    CHECK(est.estimate().status == EstimateStatus::nonpositive_stiffness);
  }
  SECTION("over-damped plant: zeta out of [0, 1)") {
    // over-damped plant wn = 2, zeta = 1.25 (real poles -1, -4)
    for (int k = 2; k < 80; ++k) {
      const double t = 0.01 * k;
      // response of x'' + 5x' + 4x = 4 V t (wn = 2, zeta = 1.25), from rest
      const double V = 60;
      // particular: V t − 5V/4; homogeneous c1 e^{-t} + c2 e^{-4t} with x(0)=0, x'(0)=0
      const double c1 = V * 4.0 / 3.0 * (5.0 / 4.0 - 0.25), c2 = 5 * V / 4 - c1;
      est.update(t, V * t - 5 * V / 4 + c1 * std::exp(-t) + c2 * std::exp(-4 * t));
    }
    CHECK(est.estimate().status == EstimateStatus::damping_out_of_range);
    CHECK(est.estimate().zeta == Approx(1.25).epsilon(1e-4));
  }
  SECTION("rejected samples do not disturb the integrals") {
    for (int k = 2; k <= 40; ++k) est.update(0.01 * k, swayless_test::velocity_step_response(0.01 * k, 5, 0.1, 60));
    const auto before = est.estimate();
    CHECK(est.update(0.2, 1.0) == EstimateStatus::rejected_sample);
    CHECK(est.update(std::nan(""), 1.0) == EstimateStatus::rejected_sample);
    CHECK(est.update(0.5, HUGE_VAL) == EstimateStatus::rejected_sample);
    CHECK(est.update(0.41, swayless_test::velocity_step_response(0.41, 5, 0.1, 60)) == EstimateStatus::ok);
    CHECK(est.estimate().wn == Approx(5).epsilon(1e-4));
    CHECK(before.ok());
  }
}

TEST_CASE("estimator validation names the bad value", "[estimator][errors]") {
  AlgebraicOptions<double> o;
  o.magnitude = 0;
  REQUIRE_THROWS_WITH(AlgebraicEstimator<double>(o), Catch::Contains("magnitude") && Catch::EndsWith("got 0"));
  o.magnitude = std::nan("");
  REQUIRE_THROWS_AS(AlgebraicEstimator<double>(o), std::invalid_argument);
  o.magnitude = 60;
  o.known_damping = 1.0;
  REQUIRE_THROWS_WITH(AlgebraicEstimator<double>(o), Catch::Contains("damping") && Catch::EndsWith("got 1"));
  o.known_damping = -0.1;
  REQUIRE_THROWS_AS(AlgebraicEstimator<double>(o), std::invalid_argument);
}

TEST_CASE("first sample later than t = 0 uses the known rest state", "[estimator]") {
  std::vector<double> ts;
  for (int k = 1; k <= 150; ++k) ts.push_back(k / 300.0);
  const auto e = run_velocity<double>(4.273, 0.01, 60, ts, 0.5);
  REQUIRE(e.ok());
  CHECK(rel_err(e.wn, 4.273) < 1e-6);
}

TEST_CASE("seeded random plants, uniform and +-30% jittered sampling", "[estimator][random]") {
  const int plants = swayless_test::plant_count(200);
  std::mt19937_64 rng(20261212);
  std::uniform_real_distribution<double> uw(1.0, 20.0), uz(0.0, 0.3), ur(20.0, 60.0), ul(0.6, 1.0);
  double worst_w = 0, worst_z = 0;
  for (int i = 0; i < plants; ++i) {
    const double wn = uw(rng), zeta = uz(rng);
    const double period = 2 * M_PI / wn;
    const double h = period / ur(rng);       // 20-60 samples per period
    const double t_lock = ul(rng) * period;  // lock within the first period
    for (double jitter : {0.0, 0.3}) {
      const auto ts = swayless_test::sample_times(h, t_lock, jitter, 1000 + i);
      const auto e = run_velocity<double>(wn, zeta, 50, ts, t_lock);
      INFO("plant " << i << ": wn " << wn << " zeta " << zeta << " h " << h << " jitter " << jitter);
      REQUIRE(e.ok());
      worst_w = std::max(worst_w, rel_err(e.wn, wn));
      worst_z = std::max(worst_z, std::abs(e.zeta - zeta));
      CHECK(rel_err(e.wn, wn) <= 1e-3);
    }
  }
  WARN("random plants: worst relative wn error " << worst_w << ", worst absolute zeta error " << worst_z);
}

TEST_CASE("noise-free zeta = 0 data is valid, not 'damping out of range'", "[estimator]") {
  // round-off can put the solved ζ at −1e-15; it is snapped to 0
  for (double rate : {48.0, 100.0, 300.0}) {
    const auto e = run_velocity<double>(4.273, 0.0, 60, uniform_times(rate, 0.6), 0.6);
    INFO("rate " << rate);
    REQUIRE(e.ok());
    CHECK(e.zeta >= 0.0);
    CHECK(e.zeta < 1e-6);
  }
  double z = -1e-3;
  CHECK_FALSE(accept_damping(z));  // a genuinely negative estimate stays flagged
  z = -1e-12;
  CHECK(accept_damping(z));
  CHECK(z == 0.0);
}

// ---- measured trolley input, either damping mechanism (update(t, x, trolley)) ----

namespace {
// Trolley position, velocity and acceleration.
struct TrolleyState {
  double p, v, a;
};

// A trolley motion: piecewise-constant jerk with acceleration jumps between
// pieces (ramps, S-curves, a stop), or a smooth closed form. at(t, piece_time)
// evaluates the piece that contains piece_time at t (the one-sided values at a
// breakpoint), so that an integrator never straddles a jump.
struct TrolleyMotion {
  struct Piece {
    double start, p0, v0, a0, jerk;
  };
  std::vector<Piece> pieces;                   // piecewise form, by start time
  std::function<TrolleyState(double)> smooth;  // or this
  std::vector<double> breakpoints() const {
    std::vector<double> b;
    for (std::size_t i = 1; i < pieces.size(); ++i) b.push_back(pieces[i].start);
    return b;
  }
  TrolleyState at(double t, double piece_time) const {
    if (smooth) return smooth(t);
    std::size_t i = 0;
    while (i + 1 < pieces.size() && piece_time >= pieces[i + 1].start) ++i;
    const Piece& s = pieces[i];
    const double u = t - s.start;
    return {s.p0 + u * (s.v0 + u * (s.a0 / 2 + u * s.jerk / 6)), s.v0 + u * (s.a0 + u * s.jerk / 2), s.a0 + u * s.jerk};
  }
};

// Pieces from (duration, acceleration at its start, jerk) triples, the last one
// lasting forever; position and velocity continuous, from p = 0, v = v0.
TrolleyMotion piecewise_jerk(double v0, const std::vector<std::array<double, 3>>& spec) {
  TrolleyMotion m;
  double t = 0, p = 0, v = v0;
  for (const auto& s : spec) {
    m.pieces.push_back({t, p, v, s[1], s[2]});
    const double d = s[0];
    p += d * (v + d * (s[1] / 2 + d * s[2] / 6));
    v += d * (s[1] + d * s[2] / 2);
    t += d;
  }
  return m;
}

TrolleyMotion ideal_step(double V) { return piecewise_jerk(V, {{1e9, 0, 0}}); }
// ramp at acceleration A to V
TrolleyMotion ramp(double V, double A) { return piecewise_jerk(0, {{V / A, A, 0}, {1e9, 0, 0}}); }
// jerk-limited S-curve: jerk J up to acceleration A, hold, down to 0 at velocity V (needs V >= A²/J)
TrolleyMotion s_curve(double V, double A, double J) {
  const double tj = A / J, ta = (V - A * tj) / A;
  return piecewise_jerk(0, {{tj, 0, J}, {ta, A, 0}, {tj, A, -J}, {1e9, 0, 0}});
}
// ramp up at A to V, cruise for `cruise` s, ramp down at A to a stop
TrolleyMotion stop(double V, double A, double cruise) {
  return piecewise_jerk(0, {{V / A, A, 0}, {cruise, 0, 0}, {V / A, -A, 0}, {1e9, 0, 0}});
}
// seeded random smooth motion from rest: x_i = V (t − sin(w0 t)/w0) + Σ c_k (1 − cos(w_k t))
TrolleyMotion random_smooth(double V, double wn, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uw(0.3, 3.0), uc(-0.5, 0.5);
  const double w0 = uw(rng) * wn;
  std::array<double, 3> c{}, w{};
  for (int k = 0; k < 3; ++k) {
    w[k] = uw(rng) * wn;
    c[k] = uc(rng) * V / w[k];
  }
  TrolleyMotion m;
  m.smooth = [=](double t) {
    TrolleyState s{V * (t - std::sin(w0 * t) / w0), V * (1 - std::cos(w0 * t)), V * w0 * std::sin(w0 * t)};
    for (int k = 0; k < 3; ++k) {
      s.p += c[k] * (1 - std::cos(w[k] * t));
      s.v += c[k] * w[k] * std::sin(w[k] * t);
      s.a += c[k] * w[k] * w[k] * std::cos(w[k] * t);
    }
    return s;
  };
  return m;
}

struct DrivenSamples {
  std::vector<double> t, x, trolley;  // x = absolute payload position
};

// Independent simulation, in the relative coordinate r (the estimator works in
// the absolute one): r'' + 2ζωn r' + ωn² r = −x_i'' − 2fζωn x_i' from r(0) = 0 and
// the payload at rest, r'(0⁺) = −x_i'(0⁺), by classical RK4 with substeps of at
// most h_max that never straddle a breakpoint of the motion.
DrivenSamples simulate_driven(const TrolleyMotion& m, double wn, double zeta, double f, const std::vector<double>& t,
                              double h_max = 1e-4) {
  const double beta = 2 * f * zeta * wn;
  DrivenSamples out;
  const auto bp = m.breakpoints();
  double r = 0, rv = -m.at(0, 0).v, now = 0;
  const auto rk4 = [&](double a, double b) {
    const int n = static_cast<int>(std::ceil((b - a) / h_max));
    const double h = (b - a) / n, mid = 0.5 * (a + b);
    const auto acc = [&](double s, double x, double v) {
      const TrolleyState q = m.at(s, mid);
      return -2 * zeta * wn * v - wn * wn * x - q.a - beta * q.v;
    };
    for (int i = 0; i < n; ++i) {
      const double s = a + i * h;
      const double k1x = rv, k1v = acc(s, r, rv);
      const double k2x = rv + h / 2 * k1v, k2v = acc(s + h / 2, r + h / 2 * k1x, rv + h / 2 * k1v);
      const double k3x = rv + h / 2 * k2v, k3v = acc(s + h / 2, r + h / 2 * k2x, rv + h / 2 * k2v);
      const double k4x = rv + h * k3v, k4v = acc(s + h, r + h * k3x, rv + h * k3v);
      r += h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x);
      rv += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    }
  };
  for (double tk : t) {
    for (double b : bp)
      if (b > now && b < tk) {
        rk4(now, b);
        now = b;
      }
    if (tk > now) rk4(now, tk);
    now = tk;
    const double p = m.at(tk, tk).p;
    out.t.push_back(tk);
    out.x.push_back(p + r);
    out.trolley.push_back(p);
  }
  return out;
}

DampingMechanism mechanism_of(double f) {
  return f == 1 ? DampingMechanism::absolute : f == 0 ? DampingMechanism::relative : DampingMechanism::midpoint;
}

// The last estimate at or before t_lock, fed with (t, x, trolley) or, when
// `ideal` is set, with (t, x) as the response to the ideal velocity step `ideal`.
ModeEstimate<double> run_driven(const DrivenSamples& s, double t_lock, DampingMechanism declared,
                                std::optional<double> ideal = {}, std::optional<double> known = {}) {
  AlgebraicOptions<double> o;
  o.magnitude = ideal.value_or(1.0);
  o.damping = declared;
  o.known_damping = known;
  AlgebraicEstimator<double> est(o);
  for (std::size_t k = 0; k < s.t.size() && s.t[k] <= t_lock + 1e-12; ++k)
    if (ideal)
      est.update(s.t[k], s.x[k]);
    else
      est.update(s.t[k], s.x[k], s.trolley[k]);
  return est.estimate();
}
}  // namespace

TEST_CASE("the driven-mode simulation of these tests reproduces the analytic step response", "[estimator][driven]") {
  // the check of the test's own truth: RK4 in r against the closed form in x (test_helpers.hpp)
  for (double wn : {1.0, 10.0})
    for (double zeta : {0.0, 0.1}) {
      const auto ts = uniform_times(300, 0.4 * 2 * M_PI / wn);
      const auto s = simulate_driven(ideal_step(300), wn, zeta, 1.0, ts);
      double worst = 0;
      for (std::size_t k = 0; k < ts.size(); ++k)
        worst = std::max(worst, std::abs(s.x[k] - swayless_test::velocity_step_response(ts[k], wn, zeta, 300)));
      INFO("wn " << wn << " zeta " << zeta);
      CHECK(worst < 1e-9);  // mm, at positions up to ~200 mm
    }
}

TEST_CASE("measured input: ideal step with trolley = V t equals the ideal-step form to rounding",
          "[estimator][driven]") {
  double worst_w = 0, worst_z = 0;
  for (double f : {1.0, 0.0, 0.5})
    for (double wn : {1.0, 4.273, 10.0})
      for (double rate : {300.0, 1000.0}) {
        const double zeta = 0.05, V = 300, t_lock = 0.4 * 2 * M_PI / wn;
        const auto ts = uniform_times(rate, t_lock);
        DrivenSamples s = simulate_driven(ideal_step(V), wn, zeta, f, ts);
        for (std::size_t k = 0; k < ts.size(); ++k) s.trolley[k] = V * ts[k];  // exactly V t
        const auto ideal = run_driven(s, t_lock, mechanism_of(f), V);
        const auto measured = run_driven(s, t_lock, mechanism_of(f));
        INFO("f " << f << " wn " << wn << " rate " << rate);
        REQUIRE(ideal.ok());
        REQUIRE(measured.ok());
        CHECK(measured.time == ideal.time);
        worst_w = std::max(worst_w, rel_err(measured.wn, ideal.wn));
        worst_z = std::max(worst_z, rel_err(measured.zeta, ideal.zeta));
        // rounding: the integrals of V t by the cubic rule are exact but for round-off, amplified by cond(B)
        CHECK(rel_err(measured.wn, ideal.wn) <= 1e3 * ideal.condition * 2.2e-16);
        CHECK(rel_err(measured.zeta, ideal.zeta) <= 1e3 * ideal.condition * 2.2e-16);
      }
  WARN("ideal step, measured-input form against the ideal-step form: worst relative difference wn "
       << worst_w << ", zeta " << worst_z);
}

TEST_CASE("measured input: ramps, S-curve, stop, random motion, each damping mechanism declared",
          "[estimator][driven]") {
  // Noise-free, independent simulation, estimate at 0.4 of a period after the start.
  // Reference level: the ideal-step form on an ideal step at the same ωn, ζ, f and rate.
  const double V = 300;  // mm/s
  struct Named {
    const char* name;
    std::function<TrolleyMotion(double wn)> make;
  };
  const std::vector<Named> motions = {
      {"ideal step", [=](double) { return ideal_step(V); }},
      {"ramp 500 mm/s2", [=](double) { return ramp(V, 500); }},
      {"ramp 2000 mm/s2", [=](double) { return ramp(V, 2000); }},
      {"ramp 5000 mm/s2", [=](double) { return ramp(V, 5000); }},
      {"S-curve 2000 mm/s2, 20000 mm/s3", [=](double) { return s_curve(V, 2000, 20000); }},
      {"stop 2000 mm/s2", [=](double) { return stop(V, 2000, 0.05); }},
      {"random smooth", [=](double wn) { return random_smooth(V, wn, static_cast<std::uint64_t>(wn * 1000)); }},
  };
  // worst errors per motion and rate (index 0: 300 Hz, 1: 1 kHz); the reference per rate
  std::vector<std::array<double, 2>> worst_w(motions.size(), {0, 0}), worst_z(motions.size(), {0, 0});
  std::array<double, 2> ref_w{0, 0}, ref_z{0, 0};
  for (std::size_t i = 0; i < motions.size(); ++i)
    for (double f : {1.0, 0.0, 0.5})
      for (double wn : {1.0, 2.2, 4.273, 10.0})
        for (double zeta : {0.0, 0.02, 0.1})
          for (int r = 0; r < 2; ++r) {
            const double rate = r == 0 ? 300.0 : 1000.0, t_lock = 0.4 * 2 * M_PI / wn;
            const auto ts = uniform_times(rate, t_lock);
            const auto s = simulate_driven(motions[i].make(wn), wn, zeta, f, ts);
            const auto e = run_driven(s, t_lock, mechanism_of(f));
            const auto ref = run_driven(simulate_driven(ideal_step(V), wn, zeta, f, ts), t_lock, mechanism_of(f), V);
            INFO(motions[i].name << ", f " << f << ", wn " << wn << ", zeta " << zeta << ", " << rate << " Hz");
            REQUIRE(ref.ok());
            REQUIRE(e.ok());
            CHECK(e.time == ref.time);
            const double ew = rel_err(e.wn, wn), ez = std::abs(e.zeta - zeta);
            worst_w[i][r] = std::max(worst_w[i][r], ew);
            worst_z[i][r] = std::max(worst_z[i][r], ez);
            ref_w[r] = std::max(ref_w[r], rel_err(ref.wn, wn));
            ref_z[r] = std::max(ref_z[r], std::abs(ref.zeta - zeta));
            CHECK(ew <= 1e-4);  // the noise-free target
          }
  std::ostringstream table;
  table.precision(2);
  for (std::size_t i = 0; i < motions.size(); ++i) {
    table << "\n  " << motions[i].name << ": wn " << worst_w[i][0] << " / " << worst_w[i][1] << ", zeta "
          << worst_z[i][0] << " / " << worst_z[i][1];
    // the same order as the integration error of the ideal step at the same rate
    INFO(motions[i].name);
    for (int r = 0; r < 2; ++r) CHECK(worst_w[i][r] <= 10 * ref_w[r]);
  }
  WARN(
      "measured input, estimate at 0.4 period, worst |rel. error wn|, |error zeta| at 300 Hz / 1 kHz over "
      "wn 1-10, zeta 0-0.1, f 0, 1/2, 1:"
      << table.str() << "\n  reference (ideal-step form, ideal step): wn " << ref_w[0] << " / " << ref_w[1] << ", zeta "
      << ref_z[0] << " / " << ref_z[1]);
}

TEST_CASE("measured input: jittered sampling (+-30%) at 300 Hz", "[estimator][driven]") {
  const double V = 300, wn = 4.273, zeta = 0.02, t_lock = 0.4 * 2 * M_PI / wn;
  const auto ts = swayless_test::sample_times(1 / 300.0, t_lock, 0.3, 77);
  const std::vector<TrolleyMotion> motions = {ramp(V, 800), s_curve(V, 2000, 20000), stop(V, 5000, 0.05),
                                              random_smooth(V, wn, 5)};
  for (double f : {0.0, 0.5, 1.0})
    for (std::size_t i = 0; i < motions.size(); ++i) {
      const auto e = run_driven(simulate_driven(motions[i], wn, zeta, f, ts), t_lock, mechanism_of(f));
      INFO("motion " << i << ", f " << f);
      REQUIRE(e.ok());
      CHECK(rel_err(e.wn, wn) <= 1e-5);
      CHECK(std::abs(e.zeta - zeta) <= 1e-5);
    }
}

namespace {
// First-order (in ζ) prediction of the relative ωn bias when data with
// β = 2 f_true ζωn are solved declaring f_declared, at time t of an ideal
// velocity step. With g = 1 − f and the truth's rows
//   2α (I1 − g_t J1) + ωn² (I2 − J2) = −x,   2α (I2 − g_t J2) + ωn² (I3 − J3) = −I1,
// the estimate (2α + δa, ωn² + δb) solves the rows with g_d, so exactly
//   δa (I1 − g_d J1) + δb (I2 − J2) = 2α (g_d − g_t) J1,
//   δa (I2 − g_d J2) + δb (I3 − J3) = 2α (g_d − g_t) J2.
// To first order the integrals are those of the undamped response
// x = V (t − sin(ωn t)/ωn), and δωn/ωn = δb / (2ωn²).
double predicted_wn_bias(double f_true, double f_declared, double zeta, double wn, double t) {
  const double V = 1, s = std::sin(wn * t), c = std::cos(wn * t), w2 = wn * wn;
  const double i1 = V * (t * t / 2 - (1 - c) / w2), i2 = V * (t * t * t / 6 - (t / w2 - s / (w2 * wn)));
  const double j1 = V * t * t / 2, j2 = V * t * t * t / 6;
  const double d2 = -V * (t / w2 - s / (w2 * wn)), d3 = -V * (t * t / (2 * w2) - (1 - c) / (w2 * w2));
  const double gd = 1 - f_declared, gt = 1 - f_true, alpha = zeta * wn;
  const double a = i1 - gd * j1, b = d2, cc = i2 - gd * j2, d = d3;
  const double r0 = 2 * alpha * (gd - gt) * j1, r1 = 2 * alpha * (gd - gt) * j2;
  const double db = (a * r1 - cc * r0) / (a * d - b * cc);
  return db / (2 * w2);
}
}  // namespace

TEST_CASE("measured input: a wrong damping declaration biases wn with the derived sign", "[estimator][driven]") {
  // At 0.4 period the prediction (ideal step) is δωn/ωn ≈ +2.99 ζ for β = 0 data
  // declared absolute (more input damping declared than there is: ωn too high),
  // ≈ −1.01 ζ for β = 2ζωn data declared relative, and ≈ +0.77 ζ / −0.76 ζ with the
  // midpoint declared: the midpoint has the smallest worst case of the three.
  const double V = 300, zeta = 0.01;
  std::ostringstream report;
  report.precision(3);
  for (double wn : {1.0, 4.273, 10.0}) {
    const double t_lock = 0.4 * 2 * M_PI / wn;
    const auto ts = uniform_times(1000, t_lock);
    for (const auto& motion : {ideal_step(V), ramp(V, 2000)}) {
      const auto relative_data = simulate_driven(motion, wn, zeta, 0.0, ts);
      const auto absolute_data = simulate_driven(motion, wn, zeta, 1.0, ts);
      const auto rel_as_abs = run_driven(relative_data, t_lock, DampingMechanism::absolute);
      const auto abs_as_rel = run_driven(absolute_data, t_lock, DampingMechanism::relative);
      const auto rel_as_mid = run_driven(relative_data, t_lock, DampingMechanism::midpoint);
      const auto abs_as_mid = run_driven(absolute_data, t_lock, DampingMechanism::midpoint);
      INFO("wn " << wn);
      REQUIRE(rel_as_abs.ok());
      REQUIRE(abs_as_rel.ok());
      REQUIRE(rel_as_mid.ok());
      REQUIRE(abs_as_mid.ok());
      const double b1 = rel_as_abs.wn / wn - 1, b2 = abs_as_rel.wn / wn - 1;
      const double b3 = rel_as_mid.wn / wn - 1, b4 = abs_as_mid.wn / wn - 1;
      CHECK(b1 > 0.02);    // ≈ +3 %
      CHECK(b2 < -0.005);  // ≈ −1 %
      CHECK(b3 > 0);
      CHECK(b4 < 0);
      // the ideal step: the first-order prediction (second-order terms are O(ζ) relative)
      if (motion.pieces.size() == 1) {
        const double t = rel_as_abs.time;
        CHECK(predicted_wn_bias(0, 1, zeta, wn, t) == Approx(2.99 * zeta).epsilon(0.01));
        CHECK(b1 == Approx(predicted_wn_bias(0, 1, zeta, wn, t)).epsilon(0.05));
        CHECK(b2 == Approx(predicted_wn_bias(1, 0, zeta, wn, t)).epsilon(0.05));
        CHECK(b3 == Approx(predicted_wn_bias(0, 0.5, zeta, wn, t)).epsilon(0.05));
        CHECK(b4 == Approx(predicted_wn_bias(1, 0.5, zeta, wn, t)).epsilon(0.05));
      }
      // worst case over the two truths: midpoint declared < relative declared < half of absolute declared
      const double worst_mid = std::max(std::abs(b3), std::abs(b4));
      CHECK(worst_mid < std::abs(b2));
      CHECK(std::abs(b2) < 0.5 * std::abs(b1));
      report << "\n  wn " << wn << (motion.pieces.size() == 1 ? ", ideal step: " : ", ramp 2000 mm/s2: ") << b1 << ", "
             << b2 << ", " << b3 << ", " << b4;
    }
  }
  WARN(
      "relative wn bias at 0.4 period, zeta 0.01, 1 kHz (relative data declared absolute, absolute declared "
      "relative, relative / absolute data declared midpoint):"
      << report.str());
}

TEST_CASE("measured input, known damping (second row only)", "[estimator][driven]") {
  const double V = 300;
  double worst = 0;
  for (double f : {0.0, 0.5, 1.0})
    for (double zeta : {0.0, 0.05})
      for (double wn : {1.0, 4.273, 10.0}) {
        const double t_lock = 0.4 * 2 * M_PI / wn;
        const auto ts = uniform_times(300, t_lock);
        for (const auto& motion : {ramp(V, 800), s_curve(V, 2000, 20000), random_smooth(V, wn, 11)}) {
          const auto e = run_driven(simulate_driven(motion, wn, zeta, f, ts), t_lock, mechanism_of(f), {}, zeta);
          // the random motion at wn = 1 ends with I1 and I3 − J3 of the same sign: two positive
          // roots of the quadratic, told apart by the first row
          INFO("f " << f << ", zeta " << zeta << ", wn " << wn << ", motion pieces " << motion.pieces.size() << ": "
                    << to_string(e.status));
          REQUIRE(e.ok());
          CHECK(e.zeta == zeta);
          CHECK(rel_err(e.wn, wn) <= 1e-5);
          worst = std::max(worst, rel_err(e.wn, wn));
        }
      }
  WARN("measured input, known damping, 300 Hz, 0.4 period: worst relative wn error " << worst);
  // and the wrong mechanism biases this form too (β = 0 data declared absolute: too high)
  const double wn = 4.273, zeta = 0.05, t_lock = 0.4 * 2 * M_PI / wn;
  const auto data = simulate_driven(ramp(V, 2000), wn, zeta, 0.0, uniform_times(300, t_lock));
  const auto wrong = run_driven(data, t_lock, DampingMechanism::absolute, {}, zeta);
  REQUIRE(wrong.ok());
  CHECK(wrong.wn > wn * 1.01);
}

TEST_CASE("measured input: one form per run, rejected samples, validation", "[estimator][driven][errors]") {
  AlgebraicOptions<double> o;
  o.magnitude = 300;
  AlgebraicEstimator<double> est(o);
  CHECK_FALSE(est.measured_input());
  const double wn = 4.273, zeta = 0.02;
  const auto ts = uniform_times(300, 0.6);
  const auto s = simulate_driven(ramp(300, 2000), wn, zeta, 1.0, ts);
  SECTION("the first sample fixes the form; reset() frees it") {
    CHECK(est.update(0.0, 0.0, 0.0) == EstimateStatus::not_yet_valid);
    CHECK(est.measured_input());
    CHECK(est.update(ts[1], s.x[1]) == EstimateStatus::rejected_sample);
    CHECK(est.integrals().count() == 1);
    est.reset();
    CHECK_FALSE(est.measured_input());
    CHECK(est.update(0.0, 0.0) == EstimateStatus::not_yet_valid);
    CHECK(est.update(ts[1], s.x[1], s.trolley[1]) == EstimateStatus::rejected_sample);
    CHECK(est.integrals().count() == 1);
    CHECK(est.trolley_integrals().count() == 0);
  }
  SECTION("a non-finite trolley position is rejected and changes nothing") {
    for (std::size_t k = 0; k + 1 < ts.size(); ++k) est.update(ts[k], s.x[k], s.trolley[k]);
    const auto before = est.estimate();
    const auto integrals = est.integrals().values();
    const auto trolley = est.trolley_integrals().values();
    CHECK(est.update(0.7, 1.0, std::nan("")) == EstimateStatus::rejected_sample);
    CHECK(est.update(0.7, 1.0, HUGE_VAL) == EstimateStatus::rejected_sample);
    CHECK(est.update(ts[5], 1.0, 1.0) == EstimateStatus::rejected_sample);  // not later
    CHECK(est.integrals().values() == integrals);
    CHECK(est.trolley_integrals().values() == trolley);
    CHECK(est.update(ts.back(), s.x.back(), s.trolley.back()) == EstimateStatus::ok);
    CHECK(before.ok());
    CHECK(rel_err(est.estimate().wn, wn) < 1e-5);
  }
  SECTION("a first sample after t = 0 starts from x(0) = x_i(0) = 0") {
    for (std::size_t k = 1; k < ts.size(); ++k) est.update(ts[k], s.x[k], s.trolley[k]);
    REQUIRE(est.estimate().ok());
    CHECK(est.trolley_integrals().start_time() == 0.0);
    CHECK(rel_err(est.estimate().wn, wn) < 1e-5);
  }
  SECTION("the damping mechanism must be an enumerator") {
    o.damping = static_cast<DampingMechanism>(7);
    REQUIRE_THROWS_WITH(AlgebraicEstimator<double>(o),
                        Catch::StartsWith("AlgebraicEstimator: damping mechanism") && Catch::EndsWith("got 7"));
    RefinedOptions<double> r;
    r.magnitude = 300;
    r.damping = static_cast<DampingMechanism>(-1);
    REQUIRE_THROWS_WITH(RefinedEstimator<double>(r),
                        Catch::StartsWith("RefinedEstimator: damping mechanism") && Catch::EndsWith("got -1"));
  }
}

TEST_CASE("measured input: noexcept, no allocation", "[estimator][driven][realtime]") {
  AlgebraicEstimator<double> est(AlgebraicOptions<double>{});
  static_assert(noexcept(est.update(0.0, 0.0, 0.0)), "update(t, x, trolley) is noexcept");
  static_assert(noexcept(est.update(0.0, 0.0)), "update(t, x) is noexcept");
  RefinedOptions<double> ro;
  ro.capacity = 64;
  ro.damping = DampingMechanism::relative;
  RefinedEstimator<double> refined(ro);
  static_assert(noexcept(refined.update(0.0, 0.0, 0.0)), "RefinedEstimator::update(t, x, trolley) is noexcept");
  const auto ts = uniform_times(300, 0.5);
  const auto s = simulate_driven(s_curve(300, 2000, 20000), 4.273, 0.02, 0.0, ts);
  swayless_test::arm_allocation_counter();
  for (std::size_t k = 0; k < ts.size(); ++k) {
    est.update(ts[k], s.x[k], s.trolley[k]);
    refined.update(ts[k], s.x[k], s.trolley[k]);
  }
  const bool valid = est.estimate().ok();
  est.update(1.0, std::nan(""), 0.0);
  const long allocations = swayless_test::disarm_allocation_counter();
  CHECK(allocations == 0);
  CHECK(valid);
  CHECK(refined.stored_samples() == 64);
  CHECK(refined.dropped_samples() == ts.size() - 64);
}

TEST_CASE("RefinedEstimator forwards the trolley and the damping mechanism to its pointwise estimator",
          "[estimator][driven][refined]") {
  const double wn = 4.273, zeta = 0.03, V = 300;
  const auto ts = uniform_times(300, 0.6);
  const auto s = simulate_driven(ramp(V, 2000), wn, zeta, 0.0, ts);
  for (bool offset_known : {true, false}) {
    RefinedOptions<double> ro;
    ro.magnitude = V;
    ro.damping = DampingMechanism::relative;
    ro.offset_known = offset_known;
    RefinedEstimator<double> refined(ro);
    AlgebraicOptions<double> ao;
    ao.damping = DampingMechanism::relative;
    AlgebraicEstimator<double> plain(ao);
    const double offset = offset_known ? 0.0 : 12.5;
    for (std::size_t k = 0; k < ts.size(); ++k) {
      const EstimateStatus a = refined.update(ts[k], s.x[k] + offset, s.trolley[k]);
      const EstimateStatus b = plain.update(ts[k], s.x[k], s.trolley[k]);
      CHECK(a == b);
      const double wa = refined.pointwise().wn, wb = plain.estimate().wn;
      if (offset_known) CHECK((wa == wb || (std::isnan(wa) && std::isnan(wb))));  // the same computation, bit for bit
    }
    INFO("offset_known " << offset_known);
    REQUIRE(refined.pointwise().ok());
    CHECK(rel_err(refined.pointwise().wn, wn) < 1e-5);
    CHECK(refined.stored_samples() == ts.size());
    CHECK(refined.algebraic().measured_input());
    // one form per run, as the pointwise estimator: the other form is not stored
    CHECK(refined.update(0.7, 1.0) == EstimateStatus::rejected_sample);
    CHECK(refined.update(0.7, 1.0, std::nan("")) == EstimateStatus::rejected_sample);
    CHECK(refined.stored_samples() == ts.size());
  }
}

TEST_CASE("RefinedEstimator: update(t, x, V t) on an ideal step gives the 2-argument results", "[estimator][refined]") {
  const double wn = 4.273, zeta = 0.01, V = 60;
  RefinedOptions<double> ro;
  ro.magnitude = V;
  RefinedEstimator<double> a(ro), b(ro);
  for (double t : uniform_times(300, 0.6)) {
    const double x = swayless_test::velocity_step_response(t, wn, zeta, V);
    a.update(t, x);
    b.update(t, x, V * t);
  }
  REQUIRE(a.pointwise().ok());
  CHECK(rel_err(b.pointwise().wn, a.pointwise().wn) < 1e-12);
  const auto ra = a.refine(), rb = b.refine();
  REQUIRE(ra.ok());
  CHECK(rb.wn == ra.wn);  // the same stored samples; refine() fits the ideal step either way
  CHECK(rb.zeta == ra.zeta);
}

TEST_CASE("measured input in float is usable", "[estimator][driven][float]") {
  const double wn = 4.273, zeta = 0.02, t_lock = 0.4 * 2 * M_PI / wn;
  const auto ts = uniform_times(300, t_lock);
  const auto s = simulate_driven(ramp(300, 2000), wn, zeta, 0.0, ts);
  AlgebraicOptions<float> o;
  o.damping = DampingMechanism::relative;
  AlgebraicEstimator<float> est(o);
  for (std::size_t k = 0; k < ts.size(); ++k)
    est.update(static_cast<float>(ts[k]), static_cast<float>(s.x[k]), static_cast<float>(s.trolley[k]));
  REQUIRE(est.estimate().ok());
  CHECK(rel_err(est.estimate().wn, wn) < 1e-3);  // as the ideal-step form in float
  CHECK(std::abs(est.estimate().zeta - zeta) < 2e-3);
}
