// The independent rig simulation (sim/rig.hpp) against truths it does not contain:
// a generalised eigenproblem solved here, the exact elliptic-integral period of the
// pendulum, energy conservation, a fixed-step RK4 of the double pendulum written
// here in another form (the textbook equations under a tilted effective gravity),
// analytic steady states and the limit of short ramps.
#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <catch2/catch.hpp>
#include <cmath>
#include <functional>
#include <limits>
#include <vector>

#include "swayless/design/profile.hpp"
#include "swayless/sim/analysis.hpp"
#include "swayless/sim/plant.hpp"
#include "swayless/sim/rig.hpp"

using namespace swayless;

namespace {

using Rig = PendulumRig<double>;
using Params = RigParameters<double>;
using Motion = PiecewiseLinearVelocity<double>;
const double g = 9810;
const double pi_ = 3.141592653589793;

RigOptions<double> tight() {
  RigOptions<double> o;
  o.relative_tolerance = 1e-12;
  o.absolute_tolerance = 1e-14;
  return o;
}

// The undamped modes from K φ = ω² M0 φ, built here from the rig's geometry
// (T and V of the double pendulum linearised about the hanging equilibrium).
struct TestModes {
  std::array<double, 2> w;
  std::array<Eigen::Vector2d, 2> shape;  // l1 φ1 + l2 φ2 = 1
};
TestModes solve_modes(const Params& p) {
  const double l1 = p.cable_length, l2 = p.sling_length, m1 = p.hook_mass, m2 = p.payload_mass, M = m1 + m2;
  Eigen::Matrix2d M0, K;
  M0 << M * l1 * l1, m2 * l1 * l2, m2 * l1 * l2, m2 * l2 * l2;
  K << M * p.gravity * l1, 0, 0, m2 * p.gravity * l2;
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::Matrix2d> es(K, M0);
  TestModes m{};
  for (int k = 0; k < 2; ++k) {
    m.w[k] = std::sqrt(es.eigenvalues()(k));
    Eigen::Vector2d v = es.eigenvectors().col(k);
    m.shape[k] = v / (l1 * v(0) + l2 * v(1));
  }
  return m;
}

// Root in [0, 1] of the cubic Hermite interpolant of (y0, d0) at t0 and (y1, d1) at t1.
double hermite_root(double t0, double y0, double d0, double t1, double y1, double d1) {
  const double h = t1 - t0;
  auto p = [&](double s) {
    const double s2 = s * s, s3 = s2 * s;
    return (2 * s3 - 3 * s2 + 1) * y0 + (s3 - 2 * s2 + s) * h * d0 + (-2 * s3 + 3 * s2) * y1 + (s3 - s2) * h * d1;
  };
  double lo = 0, hi = 1;
  const bool rising = y0 < y1;
  for (int i = 0; i < 80; ++i) {
    const double mid = 0.5 * (lo + hi);
    ((p(mid) < 0) == rising ? lo : hi) = mid;
  }
  return t0 + 0.5 * (lo + hi) * h;
}

// Zero crossings of a sampled signal with its derivative.
template <typename Sample>
std::vector<double> zero_crossings(double dt, double t_end, Sample&& sample) {
  std::vector<double> crossings;
  double t0 = 0, y0, d0;
  sample(0.0, y0, d0);
  for (int k = 1; k * dt <= t_end; ++k) {
    double y1, d1;
    const double t1 = k * dt;
    sample(t1, y1, d1);
    if ((y0 < 0) != (y1 < 0)) crossings.push_back(hermite_root(t0, y0, d0, t1, y1, d1));
    t0 = t1;
    y0 = y1;
    d0 = d1;
  }
  return crossings;
}

// Angular frequency from the crossings (half a period apart).
double frequency_from_crossings(const std::vector<double>& c) {
  const double half = (c.back() - c.front()) / static_cast<double>(c.size() - 1);
  return pi_ / half;
}

// Interpolated local maxima of r sampled every dt.
std::vector<double> peaks(Rig rig, double dt, double t_end) {
  const Motion rest;
  std::vector<double> r{rig.relative_position()}, out;
  for (int k = 1; k * dt <= t_end; ++k) {
    rig.advance_to(k * dt, rest);
    r.push_back(rig.relative_position());
  }
  for (std::size_t i = 1; i + 1 < r.size(); ++i)
    if (r[i] > r[i - 1] && r[i] >= r[i + 1]) {
      const double a = 0.5 * (r[i - 1] - 2 * r[i] + r[i + 1]), b = 0.5 * (r[i + 1] - r[i - 1]);
      out.push_back(r[i] - b * b / (4 * a));
    }
  return out;
}

double zeta_from_decrement(const std::vector<double>& pk) {
  const double delta = std::log(pk.front() / pk.back()) / static_cast<double>(pk.size() - 1);
  return delta / std::sqrt(4 * pi_ * pi_ + delta * delta);
}

// The textbook double pendulum (angles from the downward vertical, massless rods)
// in the trolley's frame, where gravity is tilted by the trolley's acceleration a:
// G = √(g² + a²), the "down" direction at α with sin α = −a/G, cos α = g/G; the
// angles enter the gravity terms as θ − α. Undamped.
Eigen::Vector4d textbook(const Eigen::Vector4d& s, double a, const Params& p) {
  const double m1 = p.hook_mass, m2 = p.payload_mass, L1 = p.cable_length, L2 = p.sling_length;
  const double G = std::hypot(p.gravity, a), alpha = std::atan2(-a, p.gravity);
  const double t1 = s(0) - alpha, t2 = s(1) - alpha, w1 = s(2), w2 = s(3), d = s(0) - s(1);
  const double den = 2 * m1 + m2 - m2 * std::cos(2 * d);
  const double acc1 = (-G * (2 * m1 + m2) * std::sin(t1) - m2 * G * std::sin(t1 - 2 * t2) -
                       2 * std::sin(d) * m2 * (w2 * w2 * L2 + w1 * w1 * L1 * std::cos(d))) /
                      (L1 * den);
  const double acc2 =
      (2 * std::sin(d) * (w1 * w1 * L1 * (m1 + m2) + G * (m1 + m2) * std::cos(t1) + w2 * w2 * L2 * m2 * std::cos(d))) /
      (L2 * den);
  return {w1, w2, acc1, acc2};
}

// A motion that hides its breakpoints from the integrator (which then steps across them).
struct HiddenBreakpoints {
  const Motion& m;
  double position(double t) const { return m.position(t); }
  double velocity(double t) const { return m.velocity(t); }
  double acceleration(double t) const { return m.acceleration(t); }
  double velocity_before(double t) const { return m.velocity_before(t); }
  double acceleration_before(double t) const { return m.acceleration_before(t); }
  double next_breakpoint(double) const { return std::numeric_limits<double>::infinity(); }
};

}  // namespace

TEST_CASE("rig: the default rig's modes solve the generalised eigenproblem", "[rig]") {
  const Params p;
  const RigLinearisation<double> lin(p);
  const TestModes m = solve_modes(p);
  REQUIRE(lin.mode_count() == 2);
  for (int k = 0; k < 2; ++k) {
    CHECK(lin.natural_frequency(k) == Approx(m.w[k]).epsilon(1e-12));
    CHECK((lin.mode_shape(k) - m.shape[k]).norm() < 1e-12 * m.shape[k].norm());
    CHECK(lin.damping_ratio(k) == Approx(0).margin(1e-14));  // Re λ = 0 up to rounding
  }
  CHECK(lin.natural_frequency(0) == Approx(4.34).margin(0.01));
  const double ratio = lin.natural_frequency(1) / lin.natural_frequency(0);
  CHECK(ratio > 3);
  CHECK(ratio < 6);
  WARN("default rig: w1 = " << lin.natural_frequency(0) << " rad/s, w2 = " << lin.natural_frequency(1)
                            << " rad/s (ratio " << ratio << ")");
  // the first mode swings hook and payload together, the second against each other
  CHECK(m.shape[0](0) * m.shape[0](1) > 0);
  CHECK(m.shape[1](0) * m.shape[1](1) < 0);

  // drag proportional to the masses: damping proportional to M0, both modes decay at γ/2
  const Params d = with_first_mode_damping(p, 0.03, DampingMechanism::absolute);
  const RigLinearisation<double> ld(d);
  CHECK(d.hook_drag == Approx(2 * 0.03 * m.w[0]).epsilon(1e-12));
  CHECK(ld.damping_ratio(0) == Approx(0.03).epsilon(1e-12));
  CHECK(ld.damping_ratio(1) == Approx(d.hook_drag / (2 * m.w[1])).epsilon(1e-12));
  CHECK(ld.decay_rate(1) == Approx(d.hook_drag / 2).epsilon(1e-12));

  // friction on the swing: the bisection hits the requested first-mode ratio
  const Params r = with_first_mode_damping(p, 0.02, DampingMechanism::relative);
  CHECK(RigLinearisation<double>(r).damping_ratio(0) == Approx(0.02).epsilon(1e-11));
  CHECK(r.hook_drag == 0);
  CHECK(r.payload_drag == 0);
  Params pivot_only = p;
  pivot_only.pivot_friction = 1;
  CHECK(RigLinearisation<double>(scale_damping(pivot_only, 0.01)).damping_ratio(0) == Approx(0.01).epsilon(1e-11));
  CHECK(scale_damping(pivot_only, 0.01).hook_friction == 0);

  // single pendulum: ω = √(g/l), ζ exact in closed form
  const Params s = Params::single_pendulum(500, 2);
  const RigLinearisation<double> ls(s);
  CHECK(ls.mode_count() == 1);
  CHECK(ls.natural_frequency(0) == Approx(std::sqrt(g / 500)).epsilon(1e-14));
  CHECK(ls.natural_frequency(1) == 0);
  const Params sr = with_first_mode_damping(s, 0.04, DampingMechanism::relative);
  CHECK(sr.pivot_friction / (2 * 500.0 * 500.0) / (2 * std::sqrt(g / 500)) == Approx(0.04).epsilon(1e-12));
  CHECK(RigLinearisation<double>(sr).damping_ratio(0) == Approx(0.04).epsilon(1e-12));
}

TEST_CASE("rig: small-amplitude frequencies match the linearised eigenvalues (zero crossings)", "[rig]") {
  const Params p;
  const TestModes m = solve_modes(p);
  for (int k = 0; k < 2; ++k) {
    Rig rig(p, tight());
    // the largest angle 1e-4 rad (0.05 mm in mode 1, 0.0025 mm in mode 2, whose
    // hook and payload swing against each other): the nonlinear shift is O(θ²)
    const double amplitude = 1e-4 / m.shape[k].cwiseAbs().maxCoeff();
    rig.swing(amplitude, 0.3, k);
    const Motion rest;
    double peak = 0;
    const auto c = zero_crossings(1e-3, 20 * pi_ / m.w[k], [&](double t, double& y, double& d) {
      rig.advance_to(t, rest);
      y = rig.relative_position();
      d = rig.relative_velocity();
      peak = std::max(peak, std::abs(y));
    });
    REQUIRE(c.size() >= 19);
    const double w = frequency_from_crossings(c);
    WARN("mode " << k + 1 << ": measured w = " << w << " rad/s, eigenvalue " << m.w[k] << ", relative error "
                 << std::abs(w - m.w[k]) / m.w[k]);
    CHECK(std::abs(w - m.w[k]) < 1e-7 * m.w[k]);
    // a pure mode keeps its amplitude (a mixture would beat)
    CHECK(peak == Approx(amplitude).epsilon(1e-4));
  }
}

TEST_CASE("rig: energy is conserved without damping (nonlinear, large swing)", "[rig]") {
  const Params p;
  const double periods = 100, t_end = periods * 2 * pi_ / RigLinearisation<double>(p).natural_frequency(0);
  for (const bool tight_tolerance : {true, false}) {
    Rig rig(p, tight_tolerance ? tight() : RigOptions<double>{});
    Rig::State s;
    s << 0.6, -0.4, 0.5, -2.0;  // a large, chaotic-looking swing
    rig.set_state(s);
    const double e0 = rig.energy();
    const Motion rest;
    double worst = 0;
    for (int k = 1; k * 0.05 <= t_end; ++k) {
      rig.advance_to(k * 0.05, rest);
      worst = std::max(worst, std::abs(rig.energy() - e0) / e0);
    }
    WARN((tight_tolerance ? "rtol 1e-12" : "default tolerances")
         << ": relative energy drift over " << periods << " first-mode periods " << worst << " ("
         << rig.accepted_steps() << " steps, " << rig.rejected_steps() << " rejected)");
    CHECK(worst < (tight_tolerance ? 1e-9 : 1e-6));
    CHECK(!rig.failed());
  }
}

TEST_CASE("rig: single pendulum period, small-angle and exact (elliptic integral)", "[rig]") {
  const double l = g / (4.34 * 4.34);
  const Params p = Params::single_pendulum(l, 1.0);
  const double T0 = 2 * pi_ * std::sqrt(l / g);
  for (const double theta0 : {1e-4, 0.5, 1.0, 2.0, 3.0}) {
    const double exact = 4 * std::sqrt(l / g) * std::comp_ellint_1(std::sin(theta0 / 2));
    Rig rig(p, tight());
    Rig::State s;
    s << theta0, 0, 0, 0;
    rig.set_state(s);
    const Motion rest;
    const auto c = zero_crossings(1e-3, 6 * exact, [&](double t, double& y, double& d) {
      rig.advance_to(t, rest);
      y = rig.theta1();
      d = rig.omega1();
    });
    REQUIRE(c.size() >= 11);
    const double T = 2 * pi_ / frequency_from_crossings(c);
    CHECK(std::abs(T - exact) < 1e-9 * exact);
    if (theta0 < 1e-3) CHECK(std::abs(T - T0) < 1e-8 * T0);  // exact − T0 = T0 θ0²/16 ≈ 6e-10 T0
    WARN("single pendulum, amplitude " << theta0 << " rad: T = " << T << " s, elliptic " << exact << ", relative error "
                                       << std::abs(T - exact) / exact << ", T/T0 = " << T / T0);
  }
}

TEST_CASE("rig: the linearised first-mode damping ratio matches the measured log decrement", "[rig]") {
  struct Case {
    const char* name;
    Params p;
  };
  const Params base;
  const Params single = Params::single_pendulum(g / (4.34 * 4.34));
  Params pivot = base;
  pivot.pivot_friction = 1;
  Params hook_heavy = base;  // drag on the payload only, friction at the hook
  hook_heavy.payload_drag = 1;
  hook_heavy.hook_friction = 1000;
  const std::vector<Case> cases{
      {"double, relative 0.02", with_first_mode_damping(base, 0.02, DampingMechanism::relative)},
      {"double, absolute 0.02", with_first_mode_damping(base, 0.02, DampingMechanism::absolute)},
      {"double, pivot friction only 0.01", scale_damping(pivot, 0.01)},
      {"double, payload drag + hook friction 0.05", scale_damping(hook_heavy, 0.05)},
      {"single, relative 0.03", with_first_mode_damping(single, 0.03, DampingMechanism::relative)},
      {"single, absolute 0.03", with_first_mode_damping(single, 0.03, DampingMechanism::absolute)},
  };
  for (const auto& c : cases) {
    Rig rig(c.p, tight());
    const double zeta = rig.linearisation().damping_ratio(0);
    for (const double amplitude : {1.0, 50.0}) {
      rig.swing(amplitude, 0);
      const auto pk = peaks(rig, 1e-3, 10 * 2 * pi_ / rig.linearisation().damped_frequency(0));
      REQUIRE(pk.size() >= 9);
      const double measured = zeta_from_decrement(pk);
      WARN(c.name << ", amplitude " << amplitude << " mm: linearised zeta1 = " << zeta << ", log decrement gives "
                  << measured << " (relative difference " << (measured - zeta) / zeta << ")");
      if (amplitude == 1.0) CHECK(std::abs(measured - zeta) < 1e-4 * zeta);  // θ ~ 2e-3 rad: O(θ²) effects
    }
  }
}

TEST_CASE("rig: modal decomposition recovers the modes of a constructed state", "[rig]") {
  const Params p;
  const TestModes m = solve_modes(p);
  auto state = [&](double a1, double p1, double a2, double p2, double sigma) {
    // modal coordinates η_k = A_k e^{−σt} cos(ω_dk t + p_k) at t = 0 (damping ∝ M0)
    Rig::State s = Rig::State::Zero();
    const double a[2] = {a1, a2}, ph[2] = {p1, p2};
    for (int k = 0; k < 2; ++k) {
      const double wd = std::sqrt(m.w[k] * m.w[k] - sigma * sigma);
      s.head<2>() += a[k] * std::cos(ph[k]) * m.shape[k];
      s.tail<2>() += a[k] * (-sigma * std::cos(ph[k]) - wd * std::sin(ph[k])) * m.shape[k];
    }
    return s;
  };
  const RigLinearisation<double> undamped(p);
  const Params drag = with_first_mode_damping(p, 0.05, DampingMechanism::absolute);
  const RigLinearisation<double> damped(drag);
  struct Mix {
    double a1, p1, a2, p2;
  };
  for (const Mix& x : {Mix{3, 0.7, 0, 0}, Mix{0, 0, 2, -1.1}, Mix{6, 2.5, 1.5, 0.4}, Mix{4, -2.0, 0, 1.0}}) {
    const auto u = undamped.modal_amplitudes(state(x.a1, x.p1, x.a2, x.p2, 0));
    CHECK(u[0] == Approx(x.a1).margin(1e-11));
    CHECK(u[1] == Approx(x.a2).margin(1e-11));
    const auto d = damped.modal_amplitudes(state(x.a1, x.p1, x.a2, x.p2, drag.hook_drag / 2));
    CHECK(d[0] == Approx(x.a1).margin(1e-11));
    CHECK(d[1] == Approx(x.a2).margin(1e-11));
  }
  // the rig's own mode-1 state is mode-2 free: the nonlinear rig then swings as
  // one damped sinusoid, r = A e^{−σt} cos(ω_d t + phase) (σ = γ/2 here)
  Rig rig(drag, tight());
  const double A = 0.01, phase = 1.2, sigma = drag.hook_drag / 2;
  const double wd = std::sqrt(m.w[0] * m.w[0] - sigma * sigma);
  rig.swing(A, phase);
  CHECK(rig.modal_amplitudes()[0] == Approx(A).epsilon(1e-12));
  CHECK(rig.modal_amplitudes()[1] < 1e-14);
  const Motion rest;
  double worst = 0;
  for (int k = 0; k <= 3000; ++k) {
    rig.advance_to(k * 1e-3, rest);
    const double t = k * 1e-3;
    worst = std::max(worst, std::abs(rig.relative_position() - A * std::exp(-sigma * t) * std::cos(wd * t + phase)));
  }
  CHECK(worst < 1e-6 * A);
  // round trip with friction on the swing (non-proportional damping)
  const RigLinearisation<double> rel(with_first_mode_damping(p, 0.05, DampingMechanism::relative));
  const auto s2 = rel.mode_state(1, 2.0, 0.3);
  CHECK(rel.modal_amplitudes(s2)[0] < 1e-13);
  CHECK(rel.modal_amplitudes(s2)[1] == Approx(2.0).epsilon(1e-12));
  // single pendulum: the free-vibration envelope
  const RigLinearisation<double> one(
      with_first_mode_damping(Params::single_pendulum(400), 0.1, DampingMechanism::relative));
  Rig::State s1;
  s1 << 0.01, 0, -0.02, 0;
  const double w0 = std::sqrt(g / 400), sg = 0.1 * w0, wd1 = w0 * std::sqrt(1 - 0.01);
  CHECK(one.modal_amplitudes(s1)[0] == Approx(400 * std::hypot(0.01, (-0.02 + sg * 0.01) / wd1)).epsilon(1e-12));
  CHECK(one.modal_amplitudes(s1)[1] == 0);
}

TEST_CASE("rig: steps onto ramp breakpoints (against a fixed-step RK4 of the textbook equations)", "[rig]") {
  const Params p;  // undamped
  // accelerate at 2000 mm/s² to 240 mm/s from 0.1 s, cruise, decelerate at 800 mm/s² from 2.0 s
  const Motion motion({0.1, 0.22, 2.0, 2.3}, {0, 240, 240, 0});
  auto accel = [](double t) { return t < 0.1 ? 0.0 : t < 0.22 ? 2000.0 : t < 2.0 ? 0.0 : t < 2.3 ? -800.0 : 0.0; };
  Eigen::Vector4d s0(0.2, -0.1, 0.0, 0.3);
  Rig rig(p, tight());
  rig.set_state(s0);
  // loose tolerances, with the breakpoints and with the same motion hiding them
  RigOptions<double> loose;
  loose.relative_tolerance = 1e-6;
  loose.absolute_tolerance = 1e-7;
  Rig seen(p, loose), hidden(p, loose);
  seen.set_state(s0);
  hidden.set_state(s0);
  const HiddenBreakpoints hide{motion};
  // reference: RK4, h = 1e-4 (the breakpoints are whole steps), the acceleration
  // of each step taken at its midpoint (constant across the step)
  const double h = 1e-4;
  Eigen::Vector4d y = s0;
  double worst = 0, worst_seen = 0, worst_hidden = 0;
  for (int n = 0; n < 30000; ++n) {
    const double a = accel((n + 0.5) * h);
    const Eigen::Vector4d k1 = textbook(y, a, p), k2 = textbook(y + 0.5 * h * k1, a, p),
                          k3 = textbook(y + 0.5 * h * k2, a, p), k4 = textbook(y + h * k3, a, p);
    y += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    if ((n + 1) % 50 == 0) {
      const double t = (n + 1) * h;
      rig.advance_to(t, motion);
      seen.advance_to(t, motion);
      hidden.advance_to(t, hide);
      const double r_ref = p.cable_length * std::sin(y(0)) + p.sling_length * std::sin(y(1));
      worst = std::max(worst, std::abs(rig.relative_position() - r_ref));
      worst_seen = std::max(worst_seen, std::abs(seen.relative_position() - r_ref));
      worst_hidden = std::max(worst_hidden, std::abs(hidden.relative_position() - r_ref));
    }
  }
  WARN("ramp input: worst |r_rig - r_RK4| = "
       << worst << " mm (" << rig.accepted_steps() << " steps); rtol 1e-6: " << worst_seen << " mm in "
       << seen.accepted_steps() << " + " << seen.rejected_steps() << " rejected steps on the breakpoints, "
       << worst_hidden << " mm in " << hidden.accepted_steps() << " + " << hidden.rejected_steps() << " across them");
  CHECK(worst < 1e-7);
  // stepping onto the kinks of the input is both more accurate and cheaper
  CHECK(worst_seen < worst_hidden);
  CHECK(seen.accepted_steps() + seen.rejected_steps() < hidden.accepted_steps() + hidden.rejected_steps());
  CHECK(rig.time() == 3.0);
  CHECK(rig.trolley_position() == Approx(0.5 * 0.12 * 240 + 1.78 * 240 + 0.5 * 0.3 * 240).epsilon(1e-14));
  CHECK(rig.trolley_velocity() == 0);

  // a single pendulum under the same ramps: θ'' = −(G/l) sin(θ − α) in the trolley's frame
  const Params single = Params::single_pendulum(500);
  Rig one(single, tight());
  Rig::State s1;
  s1 << 0.3, 0, -0.2, 0;
  one.set_state(s1);
  Eigen::Vector2d z(0.3, -0.2);
  auto pend = [&](const Eigen::Vector2d& q, double a) {
    return Eigen::Vector2d(q(1), -std::hypot(g, a) / 500 * std::sin(q(0) - std::atan2(-a, g)));
  };
  double worst_single = 0;
  for (int n = 0; n < 30000; ++n) {
    const double a = accel((n + 0.5) * h);
    const Eigen::Vector2d k1 = pend(z, a), k2 = pend(z + 0.5 * h * k1, a), k3 = pend(z + 0.5 * h * k2, a),
                          k4 = pend(z + h * k3, a);
    z += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    if ((n + 1) % 50 == 0) {
      one.advance_to((n + 1) * h, motion);
      worst_single = std::max(worst_single, std::abs(one.relative_position() - 500 * std::sin(z(0))));
    }
  }
  CHECK(worst_single < 1e-7);

  // the same motion as functions of time with their breakpoints
  const FunctionMotion<double> fm([&](double t) { return motion.position(t); },
                                  [&](double t) { return motion.velocity(t); }, accel, {0.1, 0.22, 2.0, 2.3});
  Rig rf(p, tight());
  rf.set_state(s0);
  rf.advance_to(3.0, fm);
  CHECK(std::abs(rf.relative_position() - rig.relative_position()) < 1e-9);
}

TEST_CASE("rig: a velocity jump is the limit of short steep ramps (impulse-momentum)", "[rig]") {
  const Params p;
  Eigen::Vector4d s0(0.4, -0.3, 0.5, -1.0);
  const double t0 = 0.3, dv = 240, t_end = 1.0;
  Rig jump(p, tight());
  jump.set_state(s0);
  jump.advance_to(t_end, Motion::staircase({t0}, {dv}));
  // ramps of duration τ centred on t0 and starting at t0: both converge to the
  // jump, at first order in τ (the state moves during the ramp)
  for (const bool centred : {true, false}) {
    std::vector<double> err;
    for (const double tau : {1e-4, 1e-5, 1e-6}) {
      const double start = centred ? t0 - tau / 2 : t0;
      Rig ramp(p, tight());
      ramp.set_state(s0);
      ramp.advance_to(t_end, Motion({start, start + tau}, {0, dv}));
      err.push_back((ramp.state() - jump.state()).cwiseAbs().maxCoeff());
    }
    WARN("jump vs " << (centred ? "centred" : "one-sided") << " ramps of 1e-4, 1e-5, 1e-6 s: state differences "
                    << err[0] << ", " << err[1] << ", " << err[2]);
    CHECK(err[1] < err[0] / 8);
    CHECK(err[2] < err[1] / 8);
    CHECK(err[2] < (centred ? 1e-7 : 1e-4));
  }

  // hanging at rest: a massless rigid link passes no impulse, both masses keep still
  Rig still(p, tight());
  still.advance_to(1e-12, Motion::staircase({0.0}, {dv}));
  CHECK(still.omega1() == Approx(-dv / p.cable_length).epsilon(1e-9));
  CHECK(std::abs(still.omega2()) < 1e-9);
  CHECK(std::abs(still.payload_velocity()) < 1e-6);

  // single pendulum: Δθ' = −Δv cos θ / l
  Rig one(Params::single_pendulum(500), tight());
  Rig::State s1;
  s1 << 0.7, 0, 0.2, 0;
  one.set_state(s1);
  one.advance_to(0.5, Motion::staircase({0.5}, {dv}));  // the jump at the end: applied on the next advance
  const double theta = one.theta1(), omega = one.omega1();
  one.advance_to(0.5 + 1e-12, Motion::staircase({0.5}, {dv}));
  CHECK(one.omega1() - omega == Approx(-dv * std::cos(theta) / 500).epsilon(1e-8));
}

TEST_CASE("rig: constant trolley speed (Galilean with friction on the swing, steady deflection with drag)", "[rig]") {
  const Params base;
  const double v = 300;
  const Motion moving({0.0}, {v}), rest;
  // friction on the swing: the relative motion does not see the trolley's speed
  {
    const Params rel = with_first_mode_damping(base, 0.05, DampingMechanism::relative);
    Rig a(rel, tight()), b(rel, tight()), hanging(rel, tight());
    a.swing(5, 0.4);
    b.swing(5, 0.4);
    b.set_state(b.state(), v);
    hanging.set_state(Rig::State::Zero(), v);
    double worst = 0, worst_hanging = 0;
    for (int k = 1; k <= 500; ++k) {
      a.advance_to(k * 0.01, rest);
      b.advance_to(k * 0.01, moving);
      hanging.advance_to(k * 0.01, moving);
      worst = std::max(worst, std::abs(a.relative_position() - b.relative_position()));
      worst_hanging = std::max(worst_hanging, std::abs(hanging.relative_position()));
    }
    CHECK(worst < 1e-10);
    CHECK(worst_hanging < 1e-12);
    CHECK(b.trolley_position() == Approx(5 * v));
  }
  // air drag: the rig trails at tan θ2 = −γ2 v / g, tan θ1 = −(γ1 m1 + γ2 m2) v / (M g)
  {
    const Params drag = with_first_mode_damping(base, 0.1, DampingMechanism::absolute);
    const double theta = -std::atan(drag.hook_drag * v / g);
    Rig settle(drag, tight()), swinging(drag, tight());
    settle.set_state(Rig::State::Zero(), v);
    swinging.swing(5, 0.4);
    swinging.set_state(swinging.state(), v);
    settle.advance_to(45, moving);
    CHECK(settle.theta1() == Approx(theta).epsilon(1e-6));
    CHECK(settle.theta2() == Approx(theta).epsilon(1e-6));
    CHECK(settle.relative_position() ==
          Approx((base.cable_length + base.sling_length) * std::sin(theta)).epsilon(1e-6));
    WARN("air drag zeta1 = 0.1 at " << v << " mm/s: steady payload deflection " << settle.relative_position()
                                    << " mm (analytic " << (base.cable_length + base.sling_length) * std::sin(theta)
                                    << ")");
    // and it differs from the relative-damping (Galilean) case
    Rig at_rest(drag, tight());
    at_rest.swing(5, 0.4);
    swinging.advance_to(2, moving);
    at_rest.advance_to(2, rest);
    CHECK(std::abs(swinging.relative_position() - at_rest.relative_position()) > 1.0);
  }
  // unequal drag rates: start on the analytic steady state, which must hold
  {
    Params drag = base;
    drag.hook_drag = 0.3;
    drag.payload_drag = 0.6;
    const double M = drag.hook_mass + drag.payload_mass;
    const double th2 = -std::atan(drag.payload_drag * v / g);
    const double th1 =
        -std::atan((drag.hook_drag * drag.hook_mass + drag.payload_drag * drag.payload_mass) * v / (M * g));
    Rig rig(drag, tight());
    rig.set_state(Rig::State(th1, th2, 0, 0), v);
    double worst = 0;
    for (int k = 1; k <= 50; ++k) {
      rig.advance_to(k * 0.1, moving);
      worst = std::max({worst, std::abs(rig.theta1() - th1), std::abs(rig.theta2() - th2)});
    }
    CHECK(worst < 1e-12);
    // and a slightly wrong guess does not (the check can fail)
    Rig off(drag, tight());
    off.set_state(Rig::State(th1, th1, 0, 0), v);
    off.advance_to(0.5, moving);
    CHECK(std::abs(off.theta2() - th1) > 1e-4);
  }
}

TEST_CASE("rig: piecewise-linear trolley velocity and the acceleration-limited staircase", "[rig]") {
  const Motion m({0, 1, 1, 2}, {0, 100, 50, 50}, 10);
  CHECK(m.velocity(1) == 50);  // right-continuous at the jump
  CHECK(m.velocity_before(1) == 100);
  CHECK(m.acceleration(0.5) == 100);
  CHECK(m.acceleration_before(1) == 100);
  CHECK(m.acceleration(1.5) == 0);
  CHECK(m.velocity(-1) == 0);
  CHECK(m.velocity(5) == 50);
  CHECK(m.position(1) == Approx(10 + 50));
  CHECK(m.position(2) == Approx(10 + 50 + 50));
  CHECK(m.position(3) == Approx(10 + 50 + 100));
  CHECK(m.next_breakpoint(0.5) == 1);
  CHECK(m.next_breakpoint(1) == 2);
  CHECK(std::isinf(m.next_breakpoint(2)));
  // position is the integral of the velocity (midpoint rule on a fine grid, exact on pieces)
  double x = m.position(-0.5);
  const int n = 35000;
  for (int k = 0; k < n; ++k) x += m.velocity(-0.5 + (k + 0.5) * 3.5 / n) * 3.5 / n;
  CHECK(x == Approx(m.position(3.0)).epsilon(1e-6));

  // a drive at 2000 mm/s² executing a two-step staircase: the ramps have one
  // duration, so the distance is the ideal staircase's
  const Motion d = Motion::staircase({0.0, 1.0}, {240, 0}, 2000);
  CHECK(d.velocity(0.06) == Approx(120));
  CHECK(d.velocity(0.5) == 240);
  CHECK(d.velocity(1.06) == Approx(120));
  CHECK(d.position(2.0) == Approx(240).epsilon(1e-14));
  // a change before the ramp ends ramps from where the drive is
  const Motion cut = Motion::staircase({0.0, 0.05}, {240, 0}, 2000);
  CHECK(cut.velocity(0.05) == Approx(100));
  CHECK(cut.velocity(0.075) == Approx(50));
  CHECK(cut.velocity(0.2) == 0);
  CHECK(cut.position(1.0) == Approx(0.5 * 0.05 * 100 * 2).epsilon(1e-14));
  // ideal drive: jumps
  const Motion ideal = Motion::staircase({0.0, 1.0}, {240, 0});
  CHECK(ideal.velocity(0) == 240);
  CHECK(ideal.velocity_before(0) == 0);
  CHECK(ideal.position(3.0) == Approx(240));

  CHECK_THROWS_WITH(Motion({0, 1, 0.5}, {0, 1, 2}), Catch::Contains("knot time 2 must not precede knot 1"));
  CHECK_THROWS_WITH(Motion({0, 1, 1, 1}, {0, 1, 2, 3}), Catch::Contains("at most two knots"));
  CHECK_THROWS_WITH(Motion({0, 1}, {0}), Catch::Contains("as many velocities"));
  CHECK_THROWS_WITH(Motion::staircase({0.0, 0.0}, {1, 2}), Catch::Contains("step time 1 must exceed"));
  Motion c;
  CHECK_THROWS_WITH(c.command(0, 1, -5), Catch::Contains("acceleration must be >= 0, got -5"));
}

TEST_CASE("rig: as a plant it matches plant.hpp's pendulum and drives like a ramping drive", "[rig]") {
  const double wn = 4.34, zeta = 0.02;
  const Params single =
      with_first_mode_damping(Params::single_pendulum(g / (wn * wn)), zeta, DampingMechanism::absolute);
  RigPlant<double> rig(single);
  PendulumPlant<double> pend(wn, zeta, g, 1e-4);
  CHECK(rig.wn() == Approx(wn).epsilon(1e-14));
  CHECK(rig.zeta() == Approx(zeta).epsilon(1e-14));
  double worst = 0;
  for (int k = 0; k < 1500; ++k) {  // 240 mm/s for 2.5 s, then stop; 300 Hz
    const double v = k < 750 ? 240 : 0;
    rig.advance(1.0 / 300, v);
    pend.advance(1.0 / 300, v);
    worst = std::max(worst, std::abs(rig.relative_position() - pend.relative_position()));
  }
  WARN("RigPlant (single, air drag) vs PendulumPlant: worst |r| difference " << worst << " mm");
  CHECK(worst < 1e-6);
  CHECK(rig.trolley_position() == Approx(pend.trolley_position()).epsilon(1e-12));
  CHECK(rig.time() == Approx(5.0).epsilon(1e-12));
  // the analysis functions take it
  const auto move = pulse(600.0, 240.0);
  CHECK(residual_amplitude(RigPlant<double>(single), move) ==
        Approx(residual_amplitude(PendulumPlant<double>(wn, zeta, g, 1e-4), move)).epsilon(1e-6));
  RigPlant<double> swinging{Params{}};
  swinging.swing(6, 0);
  CHECK(observe_residual(swinging, 0.0, 5e-4) == Approx(6).epsilon(1e-4));

  // an acceleration-limited drive
  RigPlant<double> ramped(Params{}, 2000);
  for (int k = 0; k < 300; ++k) ramped.advance(1.0 / 300, k < 150 ? 240 : 0);
  CHECK(ramped.trolley_velocity() == 0);
  CHECK(ramped.trolley_position() == Approx(240 * 0.5).epsilon(1e-12));
  RigPlant<double> mid(Params{}, 2000);
  mid.advance(0.06, 240);
  CHECK(mid.trolley_velocity() == Approx(120).epsilon(1e-12));
  CHECK(mid.trolley_position() == Approx(0.5 * 0.06 * 120).epsilon(1e-12));
  CHECK(mid.motion().times().size() <= 3);  // old knots are forgotten
}

TEST_CASE("rig: invalid parameters are refused with their name", "[rig]") {
  Params bad;
  bad.cable_length = -1;
  CHECK_THROWS_WITH(Rig(bad), "PendulumRig: cable_length l1 must be positive and finite, got -1");
  bad = Params{};
  bad.payload_mass = 0;
  CHECK_THROWS_WITH(Rig(bad), Catch::Contains("payload_mass m2 must be positive"));
  bad = Params{};
  bad.hook_drag = -0.1;
  CHECK_THROWS_WITH(Rig(bad), Catch::Contains("hook_drag must be >= 0"));
  RigOptions<double> o;
  o.max_step = 0;
  CHECK_THROWS_WITH(Rig(Params{}, o), Catch::Contains("max_step must be positive"));
  CHECK_THROWS_WITH(RigPlant<double>(Params{}, -1.0), Catch::Contains("drive_acceleration must be >= 0"));
  CHECK_THROWS_WITH(with_first_mode_damping(Params{}, 1.0, DampingMechanism::relative),
                    Catch::Contains("must be in [0, 1)"));
  CHECK_THROWS_WITH(scale_damping(Params{}, 0.1), Catch::Contains("no damping to scale"));
  Params hook_only;  // friction at the hook barely damps the first mode: the second overdamps first
  hook_only.hook_friction = 1;
  CHECK_THROWS_WITH(scale_damping(hook_only, 0.01), Catch::Contains("must be reachable with both modes underdamped"));
  CHECK_THROWS_WITH(with_first_mode_damping(Params{}, 0.5, DampingMechanism::relative), Catch::Contains("reachable"));
  Params over = Params::single_pendulum(500);
  over.hook_drag = 100;
  CHECK_THROWS_WITH(RigLinearisation<double>(over), Catch::Contains("underdamped"));
  CHECK_THROWS_WITH(FunctionMotion<double>(nullptr, nullptr, nullptr), Catch::Contains("must all be given"));
  // the single pendulum ignores the payload mass
  CHECK_NOTHROW(Rig(Params::single_pendulum(500)));
}
