#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <complex>
#include <random>
#include <vector>

#include "alloc_counter.hpp"
#include "swayless/design/profile.hpp"
#include "swayless/design/ramped_profile.hpp"
#include "swayless/design/stepper_schedule.hpp"

using namespace swayless;

TEST_CASE("paper section III-B: the experiment's staircase", "[profile][paper]") {
  const std::vector<double> v_expected{60, 180, 240, 180, 60};
  SECTION("identified wn = 3.779 rad/s, zeta = 0") {
    const auto p = staircase(design_tdf(3.779, 0.0, 60.0 / 240.0), 600.0, 240.0);
    const std::vector<double> t_expected{0.831, 1.662, 2.500, 3.331, 4.162};
    REQUIRE(p.switch_times().size() == 5);
    for (int i = 0; i < 5; ++i) {
      CHECK(p.switch_times()[i] == Approx(t_expected[i]).margin(1e-3));
      CHECK(p.velocities()[i] == Approx(v_expected[i]).margin(1e-9));
    }
  }
  SECTION("closed form, wn = 4.273 rad/s") {
    const auto p = staircase(design_tdf(4.273, 0.0, 0.25), 600.0, 240.0);
    const std::vector<double> t_expected{0.735, 1.471, 2.500, 3.235, 3.971};
    for (int i = 0; i < 5; ++i) CHECK(p.switch_times()[i] == Approx(t_expected[i]).margin(1e-3));
  }
}

TEST_CASE("displacement is exactly the distance for any filter", "[profile]") {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> uw(1, 20), uz(0, 0.5), uk(0, 1), ud(-2000, 2000);
  for (int i = 0; i < 500; ++i) {
    const double wn = uw(rng), zeta = uz(rng);
    const double K = uk(rng) * max_first_step_gain(zeta);
    const double d = ud(rng);
    const double vmax = 240;
    const auto f = design_tdf(wn, zeta, K);
    if (std::abs(d) / vmax <= f.duration()) continue;
    const auto p = staircase(f, d, vmax);
    CHECK(p.distance() == Approx(d).epsilon(1e-13));
    CHECK(p.position(p.duration() + 5) == Approx(d).epsilon(1e-13));
    for (double v : p.velocities()) {
      CHECK(std::abs(v) <= vmax * (1 + 1e-15));
      CHECK(v * d >= 0);  // never moves backwards
    }
  }
}

TEST_CASE("velocity convention: velocities[i] holds until switch_times[i]", "[profile]") {
  const Profile<double> p({1.0, 2.0, 4.0}, {10.0, 30.0, 5.0});
  CHECK(p.velocity(-0.1) == 0);
  CHECK(p.velocity(0.0) == 10);
  CHECK(p.velocity(0.999) == 10);
  CHECK(p.velocity(1.0) == 30);
  CHECK(p.velocity(3.99) == 5);
  CHECK(p.velocity(4.0) == 0);
  CHECK(p.position(0.5) == Approx(5));
  CHECK(p.position(1.5) == Approx(25));
  CHECK(p.position(3.0) == Approx(10 + 30 + 5));
  CHECK(p.position(10.0) == Approx(10 + 30 + 10));
  CHECK(p.duration() == 4.0);
}

TEST_CASE("pulse", "[profile]") {
  const auto p = pulse(600.0, 240.0);
  CHECK(p.switch_times() == std::vector<double>{2.5});
  CHECK(p.velocities() == std::vector<double>{240.0});
  const auto back = pulse(-600.0, 240.0);
  CHECK(back.velocities()[0] == -240.0);
  CHECK(back.distance() == Approx(-600));
}

TEST_CASE("profile validation names the value", "[profile][errors]") {
  const auto f = design_tdf(4.273, 0.0, 0.25);  // 2T = 1.4705 s
  REQUIRE_THROWS_WITH(staircase(f, 300.0, 240.0),
                      Catch::Contains("t_f") && Catch::Contains("1.25") && Catch::Contains("1.47"));
  REQUIRE_THROWS_WITH(staircase(f, 0.0, 240.0), Catch::Contains("distance"));
  REQUIRE_THROWS_WITH(staircase(f, 600.0, 0.0), Catch::Contains("v_max"));
  REQUIRE_THROWS_WITH(pulse(600.0, -1.0), Catch::Contains("-1"));
  REQUIRE_THROWS_WITH(pulse(std::nan(""), 240.0), Catch::Contains("distance"));
  REQUIRE_THROWS_WITH(Profile<double>({1.0, 0.5}, {1.0, 2.0}), Catch::Contains("switch 1"));
  REQUIRE_THROWS_WITH(Profile<double>({1.0}, {1.0, 2.0}), Catch::Contains("1 switch times, 2 velocities"));
  REQUIRE_THROWS_AS(Profile<double>({0.0}, {1.0}), std::invalid_argument);
  REQUIRE_THROWS_AS(Profile<double>({1.0}, {std::nan("")}), std::invalid_argument);
}

TEST_CASE("stepper step rates lose no step", "[profile][stepper]") {
  const auto p = staircase(design_tdf(4.273, 0.01, 0.25), 600.0, 240.0);
  const auto segs = to_step_segments(p);  // 400 steps/rev, 40 mm/rev: 10 steps/mm
  REQUIRE(segs.size() == 5);
  std::int64_t total = 0;
  for (std::size_t i = 0; i < segs.size(); ++i) {
    total += segs[i].steps;
    // cumulative steps within half a step of the exact profile at every switch
    CHECK(std::abs(static_cast<double>(total) - 10 * p.position(p.switch_times()[i])) <= 0.5);
    CHECK(segs[i].rate == Approx(segs[i].steps / segs[i].duration));
    CHECK(std::abs(segs[i].rate) <= 2400 * (1 + 1e-2));
  }
  CHECK(total == 6000);
  // an odd geometry and a distance that is not a whole number of steps
  const auto q = staircase(design_tdf(5.0, 0.0, 0.3), -323.456, 100.0);
  const auto s2 = to_step_segments(q, StepperGeometry{200, 8});
  std::int64_t sum = 0;
  for (const auto& s : s2) sum += s.steps;
  CHECK(sum == std::llround(-323.456 * 25));
  REQUIRE_THROWS_WITH(to_step_segments(p, StepperGeometry{0, 40}), Catch::Contains("steps_per_rev"));
}

// ---- the ramped profile (ramped_profile.hpp) -------------------------------------------

namespace {

// The convolution of the staircase with the boxcar written the other way round
// (linearity): v_τ(t) = Σ_k Δ_k R((t − s_k)/τ_k), R the unit ramp clamp(u, 0, 1),
// one term per velocity change Δ_k at s_k (the first from 0 at t = 0, the last to 0),
// x_τ(t) = Σ_k Δ_k P_k(t − s_k) with P_k its integral. With every τ_k = τ this is the
// ramped profile; with τ_k = |Δ_k| / a_max it is what a rate-limited drive makes of
// the staircase command (while its ramps do not overlap).
struct Jumps {
  std::vector<double> at, by;
};

Jumps jumps_of(const Profile<double>& p) {
  Jumps j;
  double before = 0, at = 0;
  for (std::size_t i = 0; i < p.switch_times().size(); ++i) {
    j.at.push_back(at);
    j.by.push_back(p.velocities()[i] - before);
    before = p.velocities()[i];
    at = p.switch_times()[i];
  }
  j.at.push_back(at);
  j.by.push_back(-before);
  return j;
}

double superposed_velocity(const Jumps& j, const std::vector<double>& ramp, double t) {
  double v = 0;
  for (std::size_t k = 0; k < j.at.size(); ++k) {
    const double u = t - j.at[k];
    v += j.by[k] * (ramp[k] > 0 ? std::min(std::max(u / ramp[k], 0.0), 1.0) : (u >= 0 ? 1.0 : 0.0));
  }
  return v;
}

double superposed_position(const Jumps& j, const std::vector<double>& ramp, double t) {
  double x = 0;
  for (std::size_t k = 0; k < j.at.size(); ++k) {
    const double u = t - j.at[k], r = ramp[k];
    if (u <= 0) continue;
    x += j.by[k] * (u < r ? u * u / (2 * r) : u - r / 2);
  }
  return x;
}

// (1/τ) ∫_{t−τ}^{t} v(u) du by the midpoint rule on n points: off by at most
// |Δv| / n per jump inside the window.
double dense_convolution(const Profile<double>& p, double tau, double t, int n) {
  double sum = 0;
  for (int i = 0; i < n; ++i) sum += p.velocity(t - tau + (i + 0.5) * tau / n);
  return sum / n;
}

Profile<double> random_profile(std::mt19937_64& rng, double mean_gap) {
  std::uniform_int_distribution<int> un(1, 8);
  std::exponential_distribution<double> gap(1 / mean_gap);
  std::uniform_real_distribution<double> uv(-300, 300);
  const int n = un(rng);
  std::vector<double> st, v;
  double t = 0;
  for (int i = 0; i < n; ++i) {
    t += gap(rng) + 1e-3;
    st.push_back(t);
    v.push_back(uv(rng));
  }
  return Profile<double>(st, v);
}

double total_jump(const Profile<double>& p) {
  const Jumps j = jumps_of(p);
  double s = 0;
  for (double d : j.by) s += std::abs(d);
  return s;
}

// The mode of the rig, eq. 15 with absolute damping:
// x'' + 2ζωn x' + ωn² x = ωn² x_i(t), from rest, integrated by RK4 with step h
// (nothing of plant.hpp); returns the amplitude of the free swing r = x − x_i that
// remains once the trolley has stopped (at t_end, the trolley at rest from before).
template <typename Trolley>
double residual_swing(Trolley x_i, double wn, double zeta, double t_end, double h = 1e-4) {
  double x = 0, v = 0, t = 0;
  auto f = [&](double tt, double xx, double vv, double& dx, double& dv) {
    dx = vv;
    dv = wn * wn * (x_i(tt) - xx) - 2 * zeta * wn * vv;
  };
  const int steps = static_cast<int>(std::ceil(t_end / h));
  const double dt = t_end / steps;
  for (int i = 0; i < steps; ++i) {
    double k1x, k1v, k2x, k2v, k3x, k3v, k4x, k4v;
    f(t, x, v, k1x, k1v);
    f(t + dt / 2, x + dt / 2 * k1x, v + dt / 2 * k1v, k2x, k2v);
    f(t + dt / 2, x + dt / 2 * k2x, v + dt / 2 * k2v, k3x, k3v);
    f(t + dt, x + dt * k3x, v + dt * k3v, k4x, k4v);
    x += dt / 6 * (k1x + 2 * k2x + 2 * k3x + k4x);
    v += dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    t += dt;
  }
  const double r = x - x_i(t_end), wd = wn * std::sqrt(1 - zeta * zeta);
  return std::hypot(r, (v + zeta * wn * r) / wd);  // the trolley is at rest: r' = x'
}

// max over t of |v(t) − v(t − τ)| / τ, the ramped profile's peak acceleration,
// from the staircase alone: v(t) − v(t − τ) is constant between consecutive
// points of {s_k} ∪ {s_k + τ}, so its midpoints see every value.
double peak_acceleration(const Profile<double>& p, double tau) {
  std::vector<double> pts{0.0};
  for (double s : p.switch_times()) pts.push_back(s);
  const std::size_t n = pts.size();
  for (std::size_t i = 0; i < n; ++i) pts.push_back(pts[i] + tau);
  std::sort(pts.begin(), pts.end());
  double peak = 0;
  for (std::size_t i = 0; i + 1 < pts.size(); ++i) {
    if (!(pts[i + 1] > pts[i])) continue;
    const double t = 0.5 * (pts[i] + pts[i + 1]);
    peak = std::max(peak, std::abs(p.velocity(t) - p.velocity(t - tau)) / tau);
  }
  return peak;
}

}  // namespace

TEST_CASE("ramp_time 0 is the staircase, bit for bit", "[profile][ramped]") {
  std::mt19937_64 rng(11);
  std::vector<Profile<double>> profiles{staircase(design_tdf(4.273, 0.01, 0.25), 600.0, 240.0),
                                        staircase(design_tdf(3.0, 0.0, 0.3), -323.4, 80.0)};
  for (int i = 0; i < 50; ++i) profiles.push_back(random_profile(rng, 0.5));
  for (const auto& p : profiles) {
    std::uniform_real_distribution<double> ut(-1, p.duration() + 1);
    for (int i = 0; i < 200; ++i) {
      const double t = i < 2 * static_cast<int>(p.switch_times().size())
                           ? p.switch_times()[static_cast<std::size_t>(i / 2)] * (i % 2 ? 1 : (1 - 1e-16))
                           : ut(rng);
      const auto* st = p.switch_times().data();
      const auto* v = p.velocities().data();
      const std::size_t n = p.switch_times().size();
      CHECK(ramped_velocity(st, v, n, 0.0, t) == p.velocity(t));
      CHECK(ramped_position(st, v, n, 0.0, t) == p.position(t));
    }
  }
}

TEST_CASE("the ramped velocity is the staircase convolved with a boxcar", "[profile][ramped]") {
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> uf(0.05, 3.0);
  int overlapping = 0;
  for (int c = 0; c < 60; ++c) {
    const auto steps = random_profile(rng, 0.4);
    double shortest = steps.switch_times()[0];
    for (std::size_t i = 1; i < steps.switch_times().size(); ++i)
      shortest = std::min(shortest, steps.switch_times()[i] - steps.switch_times()[i - 1]);
    const double tau = uf(rng) * 0.4;  // often longer than a level: overlapping ramps
    if (tau > shortest) ++overlapping;
    const RampedProfile<double> p(steps, tau);
    const Jumps j = jumps_of(steps);
    const std::vector<double> common(j.at.size(), tau);
    const double jumps = total_jump(steps);
    const int n_dense = 20000;
    CHECK(p.duration() == steps.duration() + tau);
    CHECK(p.distance() == steps.distance());
    std::uniform_real_distribution<double> ut(-0.2, p.duration() + 0.2);
    double lo = 0, hi = 0;
    for (double v : steps.velocities()) lo = std::min(lo, v), hi = std::max(hi, v);
    for (int i = 0; i < 150; ++i) {
      const double t = ut(rng);
      const double v = p.velocity(t);
      CHECK(v == Approx(superposed_velocity(j, common, t)).margin(1e-9 * jumps));
      CHECK(v == Approx(dense_convolution(steps, tau, t, n_dense)).margin(jumps / n_dense + 1e-12));
      CHECK(p.position(t) == Approx(superposed_position(j, common, t)).margin(1e-9 * jumps * p.duration()));
      CHECK(v >= lo);
      CHECK(v <= hi);
      // the acceleration: the slope of the velocity where no breakpoint is near
      const double h = 1e-6;
      bool near = false;
      for (std::size_t k = 0; k < j.at.size(); ++k)
        near = near || std::abs(t - j.at[k]) < 2 * h || std::abs(t - j.at[k] - tau) < 2 * h;
      if (!near)
        CHECK(p.acceleration(t) ==
              Approx((p.velocity(t + h) - p.velocity(t - h)) / (2 * h)).margin(1e-5 * jumps / tau));
    }
    // breakpoints: increasing, with the velocity there, linear in between
    const auto& bp = p.breakpoints();
    REQUIRE(bp.size() == p.breakpoint_velocities().size());
    CHECK(bp.front() == 0.0);
    CHECK(bp.back() == p.duration());
    for (std::size_t k = 0; k + 1 < bp.size(); ++k) {
      CHECK(bp[k + 1] > bp[k]);
      CHECK(p.breakpoint_velocities()[k] == Approx(superposed_velocity(j, common, bp[k])).margin(1e-9 * jumps));
      const double mid = 0.5 * (bp[k] + bp[k + 1]);
      CHECK(p.velocity(mid) ==
            Approx(0.5 * (p.breakpoint_velocities()[k] + p.breakpoint_velocities()[k + 1])).margin(1e-9 * jumps));
    }
    // at rest before and after, the staircase's distance to the bit once stopped
    CHECK(p.velocity(-1e-3) == 0.0);
    CHECK(p.velocity(p.duration()) == 0.0);
    CHECK(p.position(-1.0) == 0.0);
    CHECK(p.position(p.duration()) == steps.distance());
    CHECK(p.position(p.duration() + 7) == steps.distance());
  }
  CHECK(overlapping >= 20);  // the cases above did exercise overlapping ramps
}

TEST_CASE("a first velocity change of its own ramp time: the changes superposed, each over its own ramp",
          "[profile][ramped]") {
  std::mt19937_64 rng(14);
  std::uniform_real_distribution<double> uf(0.02, 1.0);
  for (int c = 0; c < 40; ++c) {
    auto steps = random_profile(rng, 0.4);
    if (c % 4 == 0) {  // a pre-roll: the first change comes at the first switch
      std::vector<double> st{0.3}, v{0.0};
      for (const double s : steps.switch_times()) st.push_back(s + 0.3);
      for (const double x : steps.velocities()) v.push_back(x);
      steps = Profile<double>(st, v);
    }
    const double tau = uf(rng) * 0.5, tau0 = uf(rng) * 0.5;
    CAPTURE(c, tau, tau0);
    const RampedProfile<double> p(steps, tau, tau0);
    CHECK(p.ramp_time() == tau);
    CHECK(p.first_ramp_time() == tau0);
    Jumps j = jumps_of(steps);
    std::vector<double> ramps(j.at.size(), tau);
    std::size_t first = 0;
    while (j.by[first] == 0.0) ++first;
    ramps[first] = tau0;
    const double first_gap = first + 1 < j.at.size() ? j.at[first + 1] - j.at[first] : 1e300;
    const double jumps = total_jump(steps);
    // displacement: each ramp of duration τ_k moves as its step delayed by τ_k / 2
    const double moved = steps.distance() + j.by[first] * (tau - tau0) / 2;
    CHECK(p.distance() == Approx(moved).margin(1e-12 * jumps * p.duration()));
    CHECK(p.duration() == std::max(steps.duration() + tau, j.at[first] + tau0));
    double lo = 0, hi = 0;
    for (double v : steps.velocities()) lo = std::min(lo, v), hi = std::max(hi, v);
    std::uniform_real_distribution<double> ut(-0.2, p.duration() + 0.2);
    for (int i = 0; i < 150; ++i) {
      const double t = ut(rng);
      const double v = p.velocity(t), exact = superposed_velocity(j, ramps, t);
      CHECK(v == Approx(exact).margin(1e-9 * jumps));
      if (tau0 <= first_gap) {  // no later change inside the first ramp: within the levels
        CHECK(v >= lo - 1e-9 * jumps);
        CHECK(v <= hi + 1e-9 * jumps);
      }
      CHECK(p.position(t) == Approx(superposed_position(j, ramps, t)).margin(1e-9 * jumps * p.duration()));
      const double h = 1e-6;
      bool near = false;
      for (std::size_t k = 0; k < j.at.size(); ++k)
        near = near || std::abs(t - j.at[k]) < 2 * h || std::abs(t - j.at[k] - ramps[k]) < 2 * h;
      if (!near)
        CHECK(p.acceleration(t) ==
              Approx((superposed_velocity(j, ramps, t + h) - superposed_velocity(j, ramps, t - h)) / (2 * h))
                  .margin(1e-5 * jumps / std::min(tau, tau0)));
    }
    // breakpoints: the velocity is linear between them
    const auto& bp = p.breakpoints();
    CHECK(bp.front() == 0.0);
    CHECK(bp.back() == p.duration());
    CHECK(std::find(bp.begin(), bp.end(), j.at[first] + tau0) != bp.end());
    for (std::size_t k = 0; k + 1 < bp.size(); ++k) {
      CHECK(bp[k + 1] > bp[k]);
      const double mid = 0.5 * (bp[k] + bp[k + 1]);
      CHECK(p.velocity(mid) ==
            Approx(0.5 * (p.breakpoint_velocities()[k] + p.breakpoint_velocities()[k + 1])).margin(1e-9 * jumps));
    }
    CHECK(p.velocity(p.duration()) == 0.0);
    CHECK(p.position(p.duration() + 3) == Approx(moved).margin(1e-12 * jumps * p.duration()));
  }
  // equal ramp times: the common-τ profile, to the bit
  const auto steps = staircase(design_tdf(4.34, 0.01, 0.25), 600.0, 240.0);
  const RampedProfile<double> same(steps, 0.3, 0.3), common(steps, 0.3);
  for (double t = -0.1; t < common.duration() + 0.1; t += 0.01) {
    CHECK(same.velocity(t) == common.velocity(t));
    CHECK(same.position(t) == common.position(t));
  }
  CHECK(same.distance() == steps.distance());
  CHECK_THROWS_WITH(RampedProfile<double>(steps, 0.3, 0.0), Catch::Contains("first_ramp_time must be positive"));
}

TEST_CASE("the ramped position integrates the ramped velocity", "[profile][ramped]") {
  std::mt19937_64 rng(13);
  for (int c = 0; c < 20; ++c) {
    const auto steps = random_profile(rng, 0.3);
    const double tau = std::uniform_real_distribution<double>(0.02, 1.0)(rng);
    const RampedProfile<double> p(steps, tau);
    const double t_end = p.duration() + 0.1, h = 1e-4;
    double x = 0, worst = 0, t = -0.05;
    double v_prev = p.velocity(t);
    while (t < t_end) {  // trapezoid rule: exact on the linear pieces, O(h²) at the kinks
      const double v = p.velocity(t + h);
      x += 0.5 * h * (v_prev + v);
      t += h;
      v_prev = v;
      worst = std::max(worst, std::abs(x - p.position(t)));
    }
    CHECK(worst < 1e-6 * total_jump(steps));
  }
}

TEST_CASE("the ramped TDF staircase still cancels the mode; a rate-limited staircase does not", "[profile][ramped]") {
  // The rig: wn = 4.34 rad/s, 600 mm at 240 mm/s, K = 0.25, a filter at the true mode.
  const double wn = 4.34, zeta = 0.01;
  const auto steps = staircase(design_tdf(wn, zeta, 0.25), 600.0, 240.0);
  const double pulse_swing = residual_swing([](double t) { return pulse(600.0, 240.0).position(t); }, wn, zeta, 4.0);
  const double ideal = residual_swing([&](double t) { return steps.position(t); }, wn, zeta, steps.duration() + 0.5);
  // the integrator against the closed form of an undamped mode: (V / ωn) · 2 |sin(ωn t_f / 2)|
  CHECK(residual_swing([](double t) { return pulse(600.0, 240.0).position(t); }, wn, 0.0, 4.0) ==
        Approx(240 / wn * 2 * std::abs(std::sin(wn * 2.5 / 2))).epsilon(1e-9));
  CHECK(ideal < 1e-6 * pulse_swing);
  for (const double a_max : {2000.0, 800.0, 100.0}) {
    CAPTURE(a_max);
    const double tau = RampedProfile<double>::ramp_time_for(steps, a_max);
    const RampedProfile<double> ramped(steps, tau);
    CHECK(peak_acceleration(steps, tau) <= a_max * (1 + 1e-12));
    const double shaped =
        residual_swing([&](double t) { return ramped.position(t); }, wn, zeta, ramped.duration() + 0.5);
    CHECK(shaped < 1e-6 * pulse_swing);
    // the drive ramping every step of the staircase at a_max (each step its own ramp time)
    if (a_max >= 800) {
      const Jumps j = jumps_of(steps);
      std::vector<double> own;
      for (double d : j.by) own.push_back(std::abs(d) / a_max);
      const double limited =
          residual_swing([&](double t) { return superposed_position(j, own, t); }, wn, zeta, ramped.duration() + 0.5);
      CHECK(limited > 1e-3 * pulse_swing);  // mm of swing, as the issue measured
      CHECK(limited > 1e3 * shaped);
    }
  }
}

TEST_CASE("the boxcar multiplies the transform by (1 - e^{-s tau}) / (s tau)", "[profile][ramped]") {
  // V(s) = ∫ v(t) e^{−st} dt: closed form for the staircase, Simpson's rule on the ramped velocity.
  const auto steps = staircase(design_tdf(4.273, 0.05, 0.25), 600.0, 240.0);
  for (const double tau : {0.1, 0.9, 2.0}) {
    const RampedProfile<double> p(steps, tau);
    for (const std::complex<double> s :
         {std::complex<double>(0, 1.7), std::complex<double>(-0.2, 6.0), std::complex<double>(0.3, 0.0)}) {
      std::complex<double> stair = 0;
      double start = 0;
      for (std::size_t i = 0; i < steps.switch_times().size(); ++i) {
        stair += steps.velocities()[i] * (std::exp(-s * start) - std::exp(-s * steps.switch_times()[i])) / s;
        start = steps.switch_times()[i];
      }
      const int n = 200000;  // even
      const double h = p.duration() / n;
      std::complex<double> ramped = 0;
      for (int i = 0; i <= n; ++i) {
        const double t = i * h, w = (i == 0 || i == n) ? 1 : (i % 2 ? 4 : 2);
        ramped += w * p.velocity(t) * std::exp(-s * t);
      }
      ramped *= h / 3;
      const std::complex<double> boxcar = (1.0 - std::exp(-s * tau)) / (s * tau);
      CHECK(std::abs(ramped - stair * boxcar) < 1e-6 * std::abs(stair));
    }
  }
}

TEST_CASE("ramp_time_for: max step / a_max, longer where the ramps would overlap", "[profile][ramped]") {
  // The TDF staircase 60, 180, 240, 180, 60 mm/s: while A1 v_max / a ≤ T the ramps
  // stay apart; beyond, v(t) − v(t − τ) spans two steps (180) and then all three (240).
  const auto f = design_tdf(4.273, 0.0, 0.25);
  const auto steps = staircase(f, 600.0, 240.0);
  const double T = f.T;
  for (const double a : {3000.0, 800.0, 163.3, 150.0, 130.0, 123.0, 100.0, 50.0}) {
    CAPTURE(a);
    const double expected = 120 / a <= T ? 120 / a : (180 / a <= 2 * T ? 180 / a : 240 / a);
    CHECK(RampedProfile<double>::ramp_time_for(steps, a) == Approx(expected).epsilon(1e-14));
  }
  // random staircases: the limit holds at τ, and every shorter τ breaks it somewhere
  std::mt19937_64 rng(14);
  std::uniform_real_distribution<double> ua(50, 5000);
  int longer = 0, shorter = 0, apart = 0;
  for (int c = 0; c < 200; ++c) {
    const auto p = random_profile(rng, 0.3);
    const double a = ua(rng);
    const double tau = RampedProfile<double>::ramp_time_for(p, a);
    double biggest = 0, shortest = p.switch_times()[0];
    for (double d : jumps_of(p).by) biggest = std::max(biggest, std::abs(d));
    for (std::size_t i = 1; i < p.switch_times().size(); ++i)
      shortest = std::min(shortest, p.switch_times()[i] - p.switch_times()[i - 1]);
    if (biggest / a <= shortest) {  // the ramps stay apart
      CHECK(tau == Approx(biggest / a).epsilon(1e-14));
      ++apart;
    }
    // else longer (a window spanning two steps of one sign) or shorter (a window averaging out a brief level)
    if (tau > biggest / a * (1 + 1e-9)) ++longer;
    if (tau < biggest / a * (1 - 1e-9)) ++shorter;
    CHECK(peak_acceleration(p, tau) <= a * (1 + 1e-12));
    for (int k = 1; k <= 50; ++k) {
      const double shorter = tau * (k == 50 ? 1 - 1e-9 : k / 50.0);
      CHECK(peak_acceleration(p, shorter) > a);
    }
    const RampedProfile<double> r(p, tau);  // the profile itself agrees
    for (std::size_t k = 0; k + 1 < r.breakpoints().size(); ++k)
      CHECK(std::abs(r.acceleration(0.5 * (r.breakpoints()[k] + r.breakpoints()[k + 1]))) <= a * (1 + 1e-12));
  }
  CHECK(longer >= 20);
  CHECK(shorter >= 5);
  CHECK(apart >= 20);
  CHECK(RampedProfile<double>::ramp_time_for(Profile<double>({1.0, 2.0}, {0.0, 0.0}), 10.0) == 0.0);
}

TEST_CASE("ramped moves backwards are the mirror image", "[profile][ramped]") {
  const auto f = design_tdf(4.273, 0.01, 0.25);
  const auto fwd = staircase(f, 600.0, 240.0), back = staircase(f, -600.0, 240.0);
  for (const double tau : {0.15, 1.2}) {  // apart, and overlapping (τ > T = 0.735 s)
    const RampedProfile<double> p(fwd, tau), q(back, tau);
    CHECK(q.distance() == -p.distance());
    CHECK(q.distance() == Approx(-600).epsilon(1e-14));
    double previous = 0;
    for (int i = 0; i <= 6000; ++i) {
      const double t = i * q.duration() / 6000;
      CHECK(q.velocity(t) == -p.velocity(t));
      CHECK(q.position(t) == -p.position(t));
      CHECK(q.acceleration(t) == -p.acceleration(t));
      CHECK(q.velocity(t) <= 0.0);
      CHECK(q.velocity(t) >= -240.0);
      CHECK(q.position(t) <= previous);  // never moves forwards
      previous = q.position(t);
    }
  }
}

TEST_CASE("the free functions are allocation-free and work in float", "[profile][ramped][realtime]") {
  const auto sw = staircase_switches(design_tdf(4.273f, 0.01f, 0.25f), 2.5f, 240.0f);
  const auto steps = staircase(design_tdf(4.273, 0.01, 0.25), 600.0, 240.0);
  const RampedProfile<double> p(steps, 0.3);
  double sum = 0;
  swayless_test::arm_allocation_counter();
  for (int i = 0; i <= 1000; ++i) {
    const float t = static_cast<float>(i) * 0.005f;
    const float v = ramped_velocity(sw.switch_times.data(), sw.velocities.data(), 5, 0.3f, t);
    const float x = ramped_position(sw.switch_times.data(), sw.velocities.data(), 5, 0.3f, t);
    const float a = ramped_acceleration(sw.switch_times.data(), sw.velocities.data(), 5, 0.3f, t);
    sum += v + x + a + required_ramp_time(sw.switch_times.data(), sw.velocities.data(), 5, 800.0f);
    CHECK(v == Approx(p.velocity(t)).margin(1e-3));
    CHECK(x == Approx(p.position(t)).margin(2e-3));
  }
  CHECK(swayless_test::disarm_allocation_counter() == 0);
  CHECK(std::isfinite(sum));
  CHECK(ramped_position(sw.switch_times.data(), sw.velocities.data(), 5, 0.3f, 10.0f) ==
        detail::staircase_position(sw.switch_times.data(), sw.velocities.data(), 5, 10.0f));
}

TEST_CASE("ramped profile validation names the value", "[profile][ramped][errors]") {
  const auto steps = staircase(design_tdf(4.273, 0.0, 0.25), 600.0, 240.0);
  REQUIRE_THROWS_WITH(RampedProfile<double>(steps, 0.0), Catch::Contains("ramp_time") && Catch::Contains("got 0"));
  REQUIRE_THROWS_WITH(RampedProfile<double>(steps, -0.5), Catch::Contains("-0.5"));
  REQUIRE_THROWS_AS(RampedProfile<double>(steps, std::nan("")), std::invalid_argument);
  REQUIRE_THROWS_AS(RampedProfile<double>(steps, HUGE_VAL), std::invalid_argument);
  REQUIRE_THROWS_WITH(RampedProfile<double>(steps, 1e-300), Catch::Contains("lengthen the move"));
  REQUIRE_THROWS_WITH(RampedProfile<double>::ramp_time_for(steps, 0.0), Catch::Contains("max_acceleration"));
  REQUIRE_THROWS_AS(RampedProfile<double>::ramp_time_for(steps, std::nan("")), std::invalid_argument);
  CHECK(std::isnan(required_ramp_time(steps.switch_times().data(), steps.velocities().data(), 5, -1.0)));
}

namespace {
RampSegmentation cut(double max_rate_change, double min_duration, double max_duration = HUGE_VAL) {
  RampSegmentation o;
  o.max_rate_change = max_rate_change;
  o.min_duration = min_duration;
  o.max_duration = max_duration;
  return o;
}
}  // namespace

TEST_CASE("stepper segments of a ramped profile lose no step and follow the ramp", "[profile][stepper][ramped]") {
  struct Case {
    Profile<double> steps;
    double tau;
    StepperGeometry geometry;
    RampSegmentation options;
  };
  const auto f = design_tdf(4.273, 0.01, 0.25);
  const std::vector<Case> cases{
      {staircase(f, 600.0, 240.0), 0.15, {}, {}},                          // the rig at 800 mm/s²
      {staircase(f, 600.0, 240.0), 1.2, {}, {}},                           // overlapping ramps
      {staircase(f, -323.456, 100.0), 0.4, {200, 8}, cut(50, 1e-3)},       // odd geometry, backwards
      {staircase(f, 600.0, 240.0), f.T + 2e-4, {}, cut(300, 1e-3, 0.02)},  // breakpoints 0.2 ms apart: merged
      {staircase(f, 600.0, 240.0), 0.004, {}, cut(100, 1e-3)},             // ramps cut no finer than 1 ms
      {staircase(f, 600.0, 240.0), 0.6, {}, cut(1e6, 1e-3, 0.01)},         // by duration only
  };
  for (std::size_t c = 0; c < cases.size(); ++c) {
    CAPTURE(c);
    const auto& k = cases[c];
    const RampedProfile<double> p(k.steps, k.tau);
    const auto segs = to_step_segments(p, k.geometry, k.options);
    const double spu = k.geometry.steps_per_unit();
    const Jumps j = jumps_of(k.steps);
    const std::vector<double> common(j.at.size(), k.tau);
    std::int64_t total = 0;
    double peak_a = 0;
    for (double d : j.by) peak_a = std::max(peak_a, std::abs(d) / k.tau);  // no overlap: one ramp at a time
    peak_a = std::max(peak_a, peak_acceleration(k.steps, k.tau));
    REQUIRE(!segs.empty());
    CHECK(segs.front().start == 0.0);
    for (std::size_t i = 0; i < segs.size(); ++i) {
      const auto& s = segs[i];
      const double end = s.start + s.duration;
      if (i + 1 < segs.size()) CHECK(segs[i + 1].start == end);
      CHECK(s.duration >= k.options.min_duration * (1 - 1e-9));
      total += s.steps;
      // within half a step of the exact profile (the superposition, not the code under test)
      CHECK(std::abs(static_cast<double>(total) - spu * superposed_position(j, common, end)) <= 0.5 + 1e-9);
      CHECK(s.rate == Approx(s.steps / s.duration));
      // the exact rate over the segment, sampled
      double lo = HUGE_VAL, hi = -HUGE_VAL, worst = 0;
      for (int q = 0; q <= 200; ++q) {
        const double r = spu * superposed_velocity(j, common, s.start + s.duration * q / 200);
        lo = std::min(lo, r), hi = std::max(hi, r);
        worst = std::max(worst, std::abs(s.rate - r));
      }
      const double W = hi - lo;
      CHECK(worst < W + 1 / s.duration + 1e-9);
      if (W > 1e-6 && s.duration >= 2 * k.options.min_duration)
        CHECK(s.duration <= k.options.max_duration * (1 + 1e-9));
      if (s.duration >= 2 * k.options.min_duration)
        CHECK(W <= k.options.max_rate_change * (1 + 1e-9));
      else
        CHECK(W <= spu * peak_a * s.duration * (1 + 1e-9) + 1e-9);
    }
    CHECK(segs.back().start + segs.back().duration == p.duration());
    CHECK(total == std::llround(k.steps.distance() * spu));
    // ramps apart: ceil(10 |Δv| / 300) = 2, 5, 2, 2, 5, 2 segments (steps of 60, 120.03, 59.97 mm/s
    // at zeta = 0.01), or 0.15 s / 0.05 s = 3 if more; one per level
    if (c == 0) CHECK(segs.size() == 3 + 5 + 3 + 3 + 5 + 3 + 5);
  }
  // the linear-ramp bound W/2 + 1/δ: the rig's ramps, apart
  const RampedProfile<double> p(staircase(f, 600.0, 240.0), 0.15);
  const auto segs = to_step_segments(p, {}, cut(300, 1e-3));
  for (const auto& s : segs)
    for (int q = 0; q <= 100; ++q)
      CHECK(std::abs(s.rate - 10 * p.velocity(s.start + s.duration * q / 100)) < 300.0 / 2 + 1 / s.duration + 1e-9);
  REQUIRE_THROWS_WITH(to_step_segments(p, StepperGeometry{0, 40}), Catch::Contains("steps_per_rev must be positive"));
  REQUIRE_THROWS_WITH(to_step_segments(p, StepperGeometry{400, -1}), Catch::Contains("distance_per_rev"));
  REQUIRE_THROWS_WITH(to_step_segments(p, {}, cut(0.0, 1e-3)), Catch::Contains("max_rate_change"));
  REQUIRE_THROWS_WITH(to_step_segments(p, {}, cut(300, 0.0)), Catch::Contains("min_duration"));
  REQUIRE_THROWS_WITH(to_step_segments(p, {}, cut(300, 1e-3, 0.0)), Catch::Contains("max_duration"));
  REQUIRE_THROWS_WITH(to_step_segments(p, {}, cut(1e-9, 1e-9)), Catch::Contains("1e7 segments"));
  REQUIRE_THROWS_WITH(to_step_segments(p, StepperGeometry{1e300, 1e-300}),
                      Catch::Contains("steps_per_rev / distance_per_rev"));
  REQUIRE_THROWS_WITH(to_step_segments(RampedProfile<double>(Profile<double>({1.0}, {1e18}), 1.0)),
                      Catch::Contains("step counter"));
}

TEST_CASE("stepper segments of a ramp leave the mode still to about a step", "[profile][stepper][ramped]") {
  // The segments are themselves a staircase (rate / steps_per_unit until each end):
  // its swing on the rig, by the RK4 integrator above.
  const double wn = 4.34, zeta = 0.01;
  const auto steps = staircase(design_tdf(wn, zeta, 0.25), 600.0, 240.0);
  auto swing_of = [&](const std::vector<StepSegment>& segs) {
    std::vector<double> ends, v;
    for (const auto& s : segs) ends.push_back(s.start + s.duration), v.push_back(s.rate / 10);
    const Profile<double> executed(ends, v);
    return residual_swing([&](double t) { return executed.position(t); }, wn, zeta, executed.duration() + 0.5);
  };
  for (const double a_max : {2000.0, 800.0, 200.0}) {
    CAPTURE(a_max);
    const RampedProfile<double> p(steps, RampedProfile<double>::ramp_time_for(steps, a_max));
    CHECK(swing_of(to_step_segments(p)) < 0.15);                                         // mm; one step is 0.1 mm
    if (a_max == 200.0) CHECK(swing_of(to_step_segments(p, {}, cut(300, 1e-3))) > 1.0);  // long segments swing
  }
}
