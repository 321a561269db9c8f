// Fuzz target: the identification and design building blocks, double and float.
// The first byte picks the scalar type and one of
//  0  AlgebraicEstimator: random options (any damping mechanism), a sample
//     stream (step responses with noise, gaps, broken times and values), fed
//     either as update(t, x) or as update(t, x, trolley) with a measured trolley
//     (the step's, or garbage: specials, jumps), with the other form mixed in;
//     every update's status is checked.
//  1  RefinedEstimator: the same stream (either form), refine() and refine(held ζ)
//     at random points, held ζ anywhere (negative, ≥ 1, NaN); every estimate is
//     checked.
//  2  try_design_tdf / design_tdf / max_first_step_gain with random and extreme
//     arguments: ok() ⇒ T and the amplitudes finite, amplitudes in [0, 1]
//     summing to 1; design_tdf agrees and throws only std::invalid_argument.
//     Then the shaper family (robust_shapers.hpp) at the same mode and K, with any
//     kind (also out of range) and V_tol: try_design_shaper / try_real_time_shaper
//     ok ⇒ amplitudes ≥ 0 summing to 1, times from 0 increasing, the real-time
//     frame's first impulse K exactly; the throwing twins agree; recommend_shaper
//     chooses a feasible row, and its worst residual is ≥ 0 and not NaN.
//  3  pulse / staircase / to_step_segments: only std::invalid_argument; the
//     profile's distance is the requested one; steps add up and follow the sign.
//  4  identify() on a random log (times with gaps, repeats and specials; any
//     trolley motion; any options): only std::invalid_argument, and a valid
//     result has ωn > 0, 0 ≤ ζ < 1 and finite, non-negative standard deviations
//     (an estimated latency: in [0, max_latency], its std finite and > 0; a
//     second mode, a fast transient's too: ω2 > ωn, ζ2 finite).
// Any other exception escapes and aborts; ASan/UBSan abort on memory errors / UB.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <optional>
#include <stdexcept>
#include <vector>

#include "fuzz_input.hpp"
#include "swayless/design/profile.hpp"
#include "swayless/design/robust_shapers.hpp"
#include "swayless/design/stepper_schedule.hpp"
#include "swayless/design/tdf.hpp"
#include "swayless/estimate/algebraic_estimator.hpp"
#include "swayless/estimate/identify.hpp"
#include "swayless/estimate/refined_estimator.hpp"
#include "swayless/model/step_response.hpp"

namespace {

using namespace swayless;
using swayless_fuzz::Input;
using swayless_fuzz::to_scalar;

// SWAYLESS_FUZZ_VERBOSE=1: print the options and every sample (fuzz_input.hpp).
using swayless_fuzz::verbose;

template <typename Scalar>
constexpr double eps() {
  return std::numeric_limits<Scalar>::epsilon();
}

double magnitude(Input& in) {
  const double sign = in.boolean() ? -1 : 1;
  switch (in.byte() % 8) {
    case 6: return sign * in.log_uniform(1e-9, 1e9);
    case 7: return in.special();
    default: return sign * in.log_uniform(1e-2, 1e3);
  }
}

std::optional<double> damping(Input& in) {
  switch (in.byte() % 8) {
    case 4: return 0.0;
    case 5: return in.uniform(0, 1);
    case 6: return 1 - std::pow(10.0, -in.uniform(0, 16));
    case 7: return in.special();
    default: return std::nullopt;
  }
}

DampingMechanism mechanism(Input& in) {
  switch (in.byte() % 4) {
    case 1: return DampingMechanism::relative;
    case 2: return DampingMechanism::midpoint;
    default: return DampingMechanism::absolute;
  }
}

// The trolley position fed with a sample at t of a measured-input run: the
// ideal velocity step's (V t), or now and then a special value or a jump.
double trolley_at(Input& in, double t, double step) {
  const std::uint8_t b = in.byte();
  if (b < 240) return step * t;
  if (b < 248) return in.special();
  return step * t + (b % 2 ? 1 : -1) * in.log_uniform(1e-6, 1e6);
}

// A sample stream: the step response of a mode (velocity or position step) with
// noise, then per byte a regular sample, a gap, or a broken time / value.
class Stream {
 public:
  Stream(Input& in, double step, bool velocity_input) : in_(in), step_(step), velocity_(velocity_input) {
    wn_ = in.byte() % 8 == 7 ? in.log_uniform(1e-3, 1e4) : in.log_uniform(0.3, 60);
    zeta_ = in.byte() % 8 == 7 ? 1 - std::pow(10.0, -in.uniform(0.5, 16)) : in.uniform(0, 0.3);
    if (!(zeta_ < 1)) zeta_ = 0.5;
    dt_ = in.log_uniform(1e-3, 0.1);
    const double swing = std::abs(step) / (velocity_ ? wn_ : 1.0);
    noise_ = in.byte() % 4 == 0 ? 0.0 : swing * in.log_uniform(1e-7, 1);
    offset_ = in.byte() % 4 == 0 ? in.uniform(-100, 100) * swing : 0.0;
    gauss_.emplace(in.u64());
  }

  // The next (t, x), or false at the end of the input.
  bool next(double& t, double& x) {
    if (in_.empty() || ++count_ > 5000) return false;
    const std::uint8_t b = in_.byte();
    t_ += dt_ * (1 + ((b % 16) - 7.5) / 30);
    t = t_;
    x = truth(t_) + offset_ + noise_ * (*gauss_)();
    if (b < 200) return true;
    if (b < 212) {
      t_ += dt_ * std::ldexp(1.0, b % 16);
      t = t_;
      x = truth(t_) + offset_;
    } else if (b < 220)
      t -= dt_ * (b % 8);  // repeated or stale
    else if (b < 228)
      t = in_.special();
    else if (b < 240)
      x = in_.special();
    else if (b < 248)
      x += (b % 2 ? 20 : -20) * (noise_ + 1e-3 * std::abs(step_));
    else
      x = in_.raw_double();
    return true;
  }

 private:
  double truth(double t) const {
    if (velocity_) return VelocityStepModel<double>(wn_, zeta_, step_)(t).x;
    const double a = zeta_ * wn_, b = wn_ * std::sqrt(1 - zeta_ * zeta_);
    return step_ * (1 - std::exp(-a * t) * (std::cos(b * t) + a / b * std::sin(b * t)));
  }
  Input& in_;
  double step_;
  bool velocity_;
  double wn_ = 1, zeta_ = 0, dt_ = 0.01, noise_ = 0, offset_ = 0, t_ = 0;
  int count_ = 0;
  std::optional<swayless_fuzz::Gaussian> gauss_;
};

template <typename Scalar>
void check_mode_estimate(const ModeEstimate<Scalar>& e, const char* who) {
  if (!e.ok()) return;
  SWAYLESS_FUZZ_CHECK(std::isfinite(e.wn) && e.wn > Scalar(0), "%s: valid estimate with wn = %.17g", who, double(e.wn));
  SWAYLESS_FUZZ_CHECK(e.zeta >= Scalar(0) && e.zeta < Scalar(1), "%s: valid estimate with zeta = %.17g", who,
                      double(e.zeta));
  SWAYLESS_FUZZ_CHECK(!std::isnan(e.condition) && e.condition >= Scalar(0.999),
                      "%s: valid estimate with condition number %.17g", who, double(e.condition));
}

template <typename Scalar>
void fuzz_algebraic(Input& in) {
  AlgebraicOptions<Scalar> o;
  o.input = in.boolean() ? StepInput::position : StepInput::velocity;
  const double m = magnitude(in);
  o.magnitude = to_scalar<Scalar>(m);
  if (const auto z = damping(in)) o.known_damping = to_scalar<Scalar>(*z);
  o.damping = mechanism(in);
  const bool measured = in.byte() % 3 == 0;  // update(t, x, trolley)
  std::optional<AlgebraicEstimator<Scalar>> est;
  try {
    est.emplace(o);
  } catch (const std::invalid_argument&) {
    return;
  }
  if (verbose())
    std::fprintf(stderr, "AlgebraicEstimator<%s>: %s step %.17g, known damping %s%.17g\n",
                 std::is_same<Scalar, float>::value ? "float" : "double",
                 o.input == StepInput::velocity ? "velocity" : "position", double(o.magnitude),
                 o.known_damping ? "" : "(none) ", o.known_damping ? double(*o.known_damping) : 0.0);
  const double step = std::isfinite(m) ? m : 1.0;
  Stream stream(in, step, o.input == StepInput::velocity);
  double td, xd;
  bool any = false, measured_form = measured;
  Scalar last = 0;
  while (stream.next(td, xd)) {
    const Scalar t = to_scalar<Scalar>(td), x = to_scalar<Scalar>(xd);
    // a measured run: now and then a sample of the other form (rejected), and
    // the trolley position may be garbage (rejected if not finite)
    const bool other_form = in.byte() >= 248;
    const bool three = measured != other_form;
    const Scalar xi = three ? to_scalar<Scalar>(trolley_at(in, td, step)) : Scalar(0);
    // the run's first accepted sample fixes its form; the other form is rejected
    const bool reject = !std::isfinite(t) || !std::isfinite(x) || t < Scalar(0) || (any && !(t > last)) ||
                        (three && !std::isfinite(xi)) || (any && three != measured_form);
    const EstimateStatus s = three ? est->update(t, x, xi) : est->update(t, x);
    if (verbose())
      std::fprintf(stderr, "  update(%.17g, %.17g%s%.17g) -> %s wn %.17g zeta %.17g\n", double(t), double(x),
                   three ? ", trolley " : ", ", three ? double(xi) : 0.0, to_string(s), double(est->estimate().wn),
                   double(est->estimate().zeta));
    if (!reject && !any) measured_form = three;
    SWAYLESS_FUZZ_CHECK(!(any || !reject) || est->measured_input() == measured_form,
                        "measured_input() %d in a run of the %s form", int(est->measured_input()),
                        measured_form ? "measured" : "ideal-step");
    SWAYLESS_FUZZ_CHECK((s == EstimateStatus::rejected_sample) == reject,
                        "update(%.17g, %.17g) after t = %.17g: status %s", double(t), double(x), double(last),
                        to_string(s));
    SWAYLESS_FUZZ_CHECK(s == est->estimate().status, "update() returned %s, estimate().status is %s", to_string(s),
                        to_string(est->estimate().status));
    if (!reject) {
      any = true;
      last = t;
    }
    check_mode_estimate(est->estimate(), "AlgebraicEstimator");
  }
}

template <typename Scalar>
void check_refined(const RefinedEstimator<Scalar>& est, const RefinedEstimate<Scalar>& e, bool held) {
  const bool fixed = held || est.options().known_damping.has_value();
  SWAYLESS_FUZZ_CHECK(e.damping_known == fixed, "damping_known %d, expected %d", int(e.damping_known), int(fixed));
  if (!e.ok()) return;
  SWAYLESS_FUZZ_CHECK(std::isfinite(e.wn) && e.wn > Scalar(0), "refine: valid with wn = %.17g", double(e.wn));
  SWAYLESS_FUZZ_CHECK(e.zeta >= Scalar(0) && e.zeta < Scalar(1), "refine: valid with zeta = %.17g", double(e.zeta));
  SWAYLESS_FUZZ_CHECK(std::isfinite(e.wn_std) && e.wn_std >= Scalar(0), "refine: valid with wn_std = %.17g",
                      double(e.wn_std));
  SWAYLESS_FUZZ_CHECK(std::isfinite(e.zeta_std) && e.zeta_std >= Scalar(0), "refine: valid with zeta_std = %.17g",
                      double(e.zeta_std));
  SWAYLESS_FUZZ_CHECK(std::isfinite(e.noise_std) && e.noise_std >= Scalar(0), "refine: valid with noise_std = %.17g",
                      double(e.noise_std));
  SWAYLESS_FUZZ_CHECK(std::isfinite(e.offset) && std::isfinite(e.offset_std),
                      "refine: valid with offset %.17g +- %.17g", double(e.offset), double(e.offset_std));
  SWAYLESS_FUZZ_CHECK(e.samples + e.outliers == est.stored_samples(),
                      "refine: %zu samples + %zu outliers != %zu stored", e.samples, e.outliers, est.stored_samples());
  SWAYLESS_FUZZ_CHECK(e.iterations >= 1, "refine: valid after %d iterations", e.iterations);
}

template <typename Scalar>
void fuzz_refined(Input& in) {
  RefinedOptions<Scalar> o;
  const double m = magnitude(in);
  o.magnitude = to_scalar<Scalar>(m);
  if (const auto z = damping(in)) o.known_damping = to_scalar<Scalar>(*z);
  o.offset_known = in.boolean();
  const std::uint8_t c = in.byte();
  o.capacity = c < 8 ? c : std::size_t(8 + in.u32() % 1017);  // ≤ 1024: keep refine() fast
  switch (in.byte() % 8) {
    case 5: o.outlier_threshold = 0; break;
    case 6: o.outlier_threshold = to_scalar<Scalar>(in.uniform(-1, 2)); break;
    case 7: o.outlier_threshold = to_scalar<Scalar>(in.special()); break;
    default: o.outlier_threshold = to_scalar<Scalar>(in.uniform(2, 10));
  }
  o.max_iterations = in.byte() % 8 == 7 ? in.integer(-2, 2) : in.integer(1, 60);
  o.damping = mechanism(in);
  const bool measured = in.byte() % 3 == 0;  // update(t, y, trolley)
  std::optional<RefinedEstimator<Scalar>> est;
  try {
    est.emplace(o);
  } catch (const std::invalid_argument&) {
    return;
  }
  if (verbose())
    std::fprintf(stderr,
                 "RefinedEstimator<%s>: step %.17g, known damping %s%.17g, offset_known %d, capacity %zu, "
                 "outlier_threshold %.17g, max_iterations %d\n",
                 std::is_same<Scalar, float>::value ? "float" : "double", double(o.magnitude),
                 o.known_damping ? "" : "(none) ", o.known_damping ? double(*o.known_damping) : 0.0,
                 int(o.offset_known), o.capacity, double(o.outlier_threshold), o.max_iterations);
  const double step = std::isfinite(m) ? m : 1.0;
  Stream stream(in, step, true);
  double td, xd;
  std::size_t accepted = 0;
  bool any = false, measured_form = measured;
  Scalar last = 0;
  int refines = 0;
  while (stream.next(td, xd)) {
    const Scalar t = to_scalar<Scalar>(td), x = to_scalar<Scalar>(xd);
    const bool other_form = in.byte() >= 248;
    const bool three = measured != other_form;
    const Scalar xi = three ? to_scalar<Scalar>(trolley_at(in, td, step)) : Scalar(0);
    // the run's first accepted sample fixes its form; the other form is rejected
    const bool reject = !std::isfinite(t) || !std::isfinite(x) || t < Scalar(0) || (any && !(t > last)) ||
                        (three && !std::isfinite(xi)) || (any && three != measured_form);
    if (three)
      est->update(t, x, xi);
    else
      est->update(t, x);
    if (verbose())
      std::fprintf(stderr, "  update(%.17g, %.17g) -> pointwise %s wn %.17g\n", double(t), double(x),
                   to_string(est->pointwise().status), double(est->pointwise().wn));
    if (!reject && !any) measured_form = three;
    if (!reject) {
      any = true;
      last = t;
      ++accepted;
    }
    SWAYLESS_FUZZ_CHECK(
        est->stored_samples() + est->dropped_samples() == accepted && est->stored_samples() <= o.capacity,
        "%zu stored + %zu dropped, %zu accepted, capacity %zu", est->stored_samples(), est->dropped_samples(), accepted,
        o.capacity);
    check_mode_estimate(est->pointwise(), "RefinedEstimator::pointwise");
    const std::uint8_t r = in.byte();
    if (r < 250 || refines >= 4) continue;  // refine() is O(n): a few per input
    ++refines;
    if (r < 252) {
      check_refined(*est, est->refine(), false);
    } else {
      double held;
      switch (r) {
        case 252: held = 0; break;
        case 253: held = in.uniform(-1, 2); break;
        case 254: held = 1 - std::pow(10.0, -in.uniform(0, 16)); break;
        default: held = in.special();
      }
      check_refined(*est, est->refine(to_scalar<Scalar>(held)), true);
    }
  }
  check_refined(*est, est->refine(), false);
  if (in.boolean()) {
    est->reset();
    SWAYLESS_FUZZ_CHECK(est->stored_samples() == 0 && est->dropped_samples() == 0, "reset() kept samples");
    SWAYLESS_FUZZ_CHECK(!est->refine().ok(), "refine() valid after reset()");
  }
}

double design_wn(Input& in) {
  switch (in.byte() % 8) {
    case 6: return in.log_uniform(1e-300, 1e300);
    case 7: return in.special();
    default: return in.log_uniform(1e-2, 1e3);
  }
}

double design_zeta(Input& in) {
  switch (in.byte() % 8) {
    case 4: return 0;
    case 5: return 1 - std::pow(10.0, -in.uniform(0, 17));
    case 6: return in.uniform(-0.1, 1.1);
    case 7: return in.special();
    default: return in.uniform(0, 0.5);
  }
}

int design_periods(Input& in) {
  switch (in.byte() % 8) {
    case 6: return in.integer(-3, 1000);
    case 7: return in.integer(std::numeric_limits<int>::min(), std::numeric_limits<int>::max());
    default: return in.integer(0, 4);
  }
}

template <typename Scalar>
void check_impulses(const ShaperDesign<Scalar>& d, const char* who, int kind, double wn, double zeta, double K,
                    double v_tol, bool real_time) {
  if (!d.ok()) return;
  const ImpulseShaper<Scalar>& s = d.shaper;
  SWAYLESS_FUZZ_CHECK(s.count >= 1 && s.count <= max_shaper_impulses && s.times[0] == Scalar(0),
                      "%s(kind %d, wn %.17g, zeta %.17g, K %.17g, v_tol %.17g): %d impulses, first at %.17g", who, kind,
                      wn, zeta, K, v_tol, s.count, double(s.times[0]));
  double total = 0;
  for (int i = 0; i < s.count; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    SWAYLESS_FUZZ_CHECK(std::isfinite(s.amplitudes[k]) && s.amplitudes[k] >= Scalar(0) && std::isfinite(s.times[k]) &&
                            (i == 0 || s.times[k] > s.times[k - 1]),
                        "%s(kind %d, wn %.17g, zeta %.17g, K %.17g, v_tol %.17g): impulse %d = %.17g at %.17g", who,
                        kind, wn, zeta, K, v_tol, i, double(s.amplitudes[k]), double(s.times[k]));
    total += double(s.amplitudes[k]);
  }
  SWAYLESS_FUZZ_CHECK(std::abs(total - 1) <= 256 * eps<Scalar>(),
                      "%s(kind %d, wn %.17g, zeta %.17g, K %.17g, v_tol %.17g): amplitudes sum to 1 %+.3g", who, kind,
                      wn, zeta, K, v_tol, total - 1);
  if (real_time)
    SWAYLESS_FUZZ_CHECK(s.real_time_frame && double(s.amplitudes[0]) == K,
                        "%s(kind %d, wn %.17g, zeta %.17g, K %.17g): first impulse %.17g", who, kind, wn, zeta, K,
                        double(s.amplitudes[0]));
}

template <typename Scalar>
void fuzz_family(Input& in, Scalar wn, Scalar zeta, Scalar K) {
  const int kind = in.byte() % 9;  // 7, 8: not a ShaperKind
  const Scalar v_tol = to_scalar<Scalar>(in.byte() % 8 == 7 ? in.special() : in.uniform(-0.05, 0.55));
  const ShaperKind k = static_cast<ShaperKind>(kind);
  const ShaperDesign<Scalar> d = try_design_shaper(k, wn, zeta, v_tol, K);
  check_impulses(d, "try_design_shaper", kind, double(wn), double(zeta), double(K), double(v_tol), false);
  const ShaperDesign<Scalar> r = try_real_time_shaper(k, wn, zeta, K, v_tol);
  check_impulses(r, "try_real_time_shaper", kind, double(wn), double(zeta), double(K), double(v_tol), true);
  try {
    (void)real_time_shaper(k, wn, zeta, K, v_tol);
    SWAYLESS_FUZZ_CHECK(r.ok(), "real_time_shaper succeeded where try_real_time_shaper says %s", to_string(r.status));
  } catch (const std::invalid_argument&) {
    SWAYLESS_FUZZ_CHECK(!r.ok(), "real_time_shaper threw where try_real_time_shaper is ok");
  }
  const Scalar wn_std = to_scalar<Scalar>(in.byte() % 8 == 7 ? in.special() : in.uniform(0, 0.3) * double(wn));
  const Scalar zeta_std = to_scalar<Scalar>(in.byte() % 8 == 7 ? in.special() : in.uniform(0, 0.1));
  const ShaperRecommendation<Scalar> rec = recommend_shaper(wn, wn_std, zeta, zeta_std, K, v_tol);
  if (const ShaperChoice<Scalar>* c = rec.choice()) {
    SWAYLESS_FUZZ_CHECK(
        c->status == ShaperDesignStatus::ok && !(c->worst_residual < Scalar(0)) && !std::isnan(c->worst_residual),
        "recommend_shaper(wn %.17g +- %.17g, zeta %.17g +- %.17g, K %.17g): chose %s, status %s, "
        "worst %.17g",
        double(wn), double(wn_std), double(zeta), double(zeta_std), double(K), to_string(c->kind), to_string(c->status),
        double(c->worst_residual));
    check_impulses(ShaperDesign<Scalar>{ShaperDesignStatus::ok, c->shaper, Scalar(0)}, "recommend_shaper", kind,
                   double(wn), double(zeta), double(K), double(v_tol), true);
  }
}

template <typename Scalar>
void check_design(const TdfDesign<Scalar>& d, Scalar wn, Scalar zeta, Scalar K, int m) {
  // design_tdf is the throwing twin: same result or std::invalid_argument
  try {
    const TimeDelayFilter<Scalar> f = design_tdf(wn, zeta, K, m);
    SWAYLESS_FUZZ_CHECK(d.ok(), "design_tdf succeeded where try_design_tdf says %s", to_string(d.status));
    SWAYLESS_FUZZ_CHECK((f.A1 == d.filter.A1 || (std::isnan(f.A1) && std::isnan(d.filter.A1))) && f.T == d.filter.T,
                        "design_tdf and try_design_tdf disagree");
  } catch (const std::invalid_argument&) {
    SWAYLESS_FUZZ_CHECK(!d.ok(), "design_tdf threw where try_design_tdf is ok");
  }
  if (!d.ok()) return;
  const auto& f = d.filter;
  const double K_ = double(f.K), A1 = double(f.A1), A2 = double(f.A2), T = double(f.T);
  SWAYLESS_FUZZ_CHECK(
      std::isfinite(f.T) && f.T > Scalar(0) && std::isfinite(f.K) && std::isfinite(f.A1) && std::isfinite(f.A2),
      "try_design_tdf(wn %.17g, zeta %.17g, K %.17g, m %d) ok with T %.17g, K %.17g, A1 %.17g, A2 %.17g", double(wn),
      double(zeta), double(K), m, T, K_, A1, A2);
  for (const Scalar a : f.amplitudes())
    SWAYLESS_FUZZ_CHECK(a >= Scalar(0) && a <= Scalar(1),
                        "try_design_tdf(wn %.17g, zeta %.17g, K %.17g, m %d): amplitude %.17g outside [0, 1]",
                        double(wn), double(zeta), double(K), m, double(a));
  SWAYLESS_FUZZ_CHECK(std::abs(K_ + A1 + A2 - 1) <= 64 * eps<Scalar>(),
                      "try_design_tdf(wn %.17g, zeta %.17g, K %.17g, m %d): amplitudes sum to 1 %+.3g", double(wn),
                      double(zeta), double(K), m, K_ + A1 + A2 - 1);
  SWAYLESS_FUZZ_CHECK(f.extra_periods == m && f.wn == wn && f.zeta == zeta && f.K == K, "design echoes wrong inputs");
  // Moderate designs cancel the mode they were designed for.
  if (wn >= Scalar(1e-2) && wn <= Scalar(1e3) && zeta < Scalar(0.5) && m <= 4) {
    const double V = double(f.residual_vibration(wn, zeta));
    const double tol = std::is_same<Scalar, float>::value ? 1e-3 : 1e-8;
    SWAYLESS_FUZZ_CHECK(V <= tol, "try_design_tdf(wn %.17g, zeta %.17g, K %.17g, m %d): residual vibration %.3g",
                        double(wn), double(zeta), double(K), m, V);
  }
}

template <typename Scalar>
void fuzz_tdf(Input& in) {
  const Scalar wn = to_scalar<Scalar>(design_wn(in)), zeta = to_scalar<Scalar>(design_zeta(in));
  const int m = design_periods(in);
  Scalar kmax = Scalar(0.5);
  try {  // throws std::invalid_argument outside its domain
    if (m >= 0 && m <= 1000) kmax = max_first_step_gain(zeta, m);
  } catch (const std::invalid_argument&) {
  }
  Scalar K;
  switch (in.byte() % 8) {
    case 4: K = kmax; break;  // the documented largest K: A2 = 0
    case 5: K = std::nextafter(kmax, Scalar(0)); break;
    case 6: K = std::nextafter(kmax, Scalar(2)); break;
    case 7: K = to_scalar<Scalar>(in.special()); break;
    default: K = to_scalar<Scalar>(in.unit());
  }
  const TdfDesign<Scalar> d = try_design_tdf(wn, zeta, K, m);
  check_design(d, wn, zeta, K, m);
  fuzz_family(in, wn, zeta, K);
  // the documented largest K is designable (moderate ωn: tiny ones make T overflow)
  if (wn >= Scalar(1e-6) && wn <= Scalar(1e6) && zeta >= Scalar(0) && zeta < Scalar(0.9) && m >= 0 && m <= 4 &&
      K == kmax)
    SWAYLESS_FUZZ_CHECK(d.ok(), "try_design_tdf(wn %.17g, zeta %.17g, K = max_first_step_gain %.17g, m %d): %s",
                        double(wn), double(zeta), double(K), m, to_string(d.status));
}

template <typename Scalar>
void check_segments(const Profile<Scalar>& p, Input& in) {
  StepperGeometry g;
  switch (in.byte() % 8) {
    case 6:
      g.steps_per_rev = in.log_uniform(1e-6, 1e12);
      g.distance_per_rev = in.log_uniform(1e-6, 1e6);
      break;
    case 7:
      g.steps_per_rev = in.special();
      g.distance_per_rev = in.special();
      break;
    default: g.steps_per_rev = in.integer(1, 25600); g.distance_per_rev = in.log_uniform(1, 100);
  }
  std::vector<StepSegment> segments;
  try {
    segments = to_step_segments(p, g);
  } catch (const std::invalid_argument&) {
    return;
  }
  SWAYLESS_FUZZ_CHECK(segments.size() == p.switch_times().size(), "%zu segments for %zu switches", segments.size(),
                      p.switch_times().size());
  const double total = double(p.distance()) * g.steps_per_unit();
  if (!(std::abs(total) < 9e18)) return;  // the count does not fit an int64 (only UB is checked then)
  std::int64_t sum = 0;
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const StepSegment& s = segments[i];
    sum += s.steps;
    const double v = double(p.velocities()[i]);
    const double start = i == 0 ? 0.0 : double(p.switch_times()[i - 1]);
    SWAYLESS_FUZZ_CHECK(s.steps == 0 || (s.steps > 0) == (v > 0), "segment %zu: %lld steps at velocity %.17g", i,
                        static_cast<long long>(s.steps), v);
    SWAYLESS_FUZZ_CHECK(s.start == start && s.duration > 0, "segment %zu: start %.17g (expected %.17g), duration %.17g",
                        i, s.start, start, s.duration);
  }
  SWAYLESS_FUZZ_CHECK(sum == std::llround(total), "steps add up to %lld, the distance is %.17g steps",
                      static_cast<long long>(sum), total);
}

template <typename Scalar>
void fuzz_profiles(Input& in) {
  const double dd = magnitude(in) * (in.boolean() ? 1 : 1e3);
  const double vd = std::abs(magnitude(in));
  const Scalar distance = to_scalar<Scalar>(dd), v_max = to_scalar<Scalar>(in.byte() % 8 == 7 ? -vd : vd);
  const double tol =
      64 * eps<Scalar>() * std::abs(double(distance)) + 4 * double(v_max) * double(std::numeric_limits<Scalar>::min());
  if (in.boolean()) {
    try {
      const Profile<Scalar> p = pulse(distance, v_max);
      SWAYLESS_FUZZ_CHECK(p.switch_times().size() == 1 && p.velocities()[0] == (distance > 0 ? v_max : -v_max),
                          "pulse(%.17g, %.17g): wrong shape", double(distance), double(v_max));
      SWAYLESS_FUZZ_CHECK(std::abs(double(p.distance()) - double(distance)) <= tol, "pulse(%.17g, %.17g) moves %.17g",
                          double(distance), double(v_max), double(p.distance()));
      check_segments(p, in);
    } catch (const std::invalid_argument&) {
    }
    return;
  }
  // A designed filter, or an arbitrary one (staircase() does not validate it).
  TimeDelayFilter<Scalar> f;
  const bool designed = in.boolean();
  if (designed) {
    const TdfDesign<Scalar> d = try_design_tdf(to_scalar<Scalar>(design_wn(in)), to_scalar<Scalar>(design_zeta(in)),
                                               to_scalar<Scalar>(in.unit()), design_periods(in));
    if (!d.ok()) return;
    f = d.filter;
  } else {
    f.K = to_scalar<Scalar>(in.special());
    f.A1 = to_scalar<Scalar>(in.special());
    f.A2 = to_scalar<Scalar>(in.special());
    f.T = to_scalar<Scalar>(in.boolean() ? in.log_uniform(1e-6, 1e6) : in.special());
    f.extra_periods = design_periods(in);
  }
  try {
    const Profile<Scalar> p = staircase(f, distance, v_max);
    SWAYLESS_FUZZ_CHECK(p.switch_times().size() == 5, "staircase with %zu switches", p.switch_times().size());
    if (designed && std::isfinite(f.A1)) {
      for (const Scalar v : p.velocities())
        SWAYLESS_FUZZ_CHECK(v == Scalar(0) || (v > Scalar(0)) == (distance > Scalar(0)),
                            "staircase(K %.17g, A1 %.17g, A2 %.17g): level %.17g against the move %.17g", double(f.K),
                            double(f.A1), double(f.A2), double(v), double(distance));
      const double move_tol = tol + 64 * eps<Scalar>() * double(v_max) * double(p.duration());
      SWAYLESS_FUZZ_CHECK(std::abs(double(p.distance()) - double(distance)) <= move_tol,
                          "staircase(K %.17g, A1 %.17g, A2 %.17g, T %.17g) moves %.17g instead of %.17g", double(f.K),
                          double(f.A1), double(f.A2), double(f.T), double(p.distance()), double(distance));
    }
    check_segments(p, in);
  } catch (const std::invalid_argument&) {
  }
}

template <typename Scalar>
void fuzz_identify(Input& in) {
  const int n = in.integer(2, 300);
  std::vector<Scalar> t(static_cast<std::size_t>(n)), y(t.size()), xi(t.size());
  const double wn = in.log_uniform(0.1, 100), h = in.log_uniform(1e-4, 0.05), v = in.uniform(-300, 300);
  double time = in.boolean() ? 0.0 : -in.uniform(0, 1);
  for (std::size_t k = 0; k < t.size(); ++k) {
    const std::uint8_t r = in.byte();
    time += r == 255 ? 0.0 : r == 254 ? -h : h * (1 + 0.3 * (in.unit() - 0.5));
    t[k] = to_scalar<Scalar>(r == 253 ? in.special() : time);
    const double swing = (time > 0 ? -v / wn * std::sin(wn * time) : 0) + in.uniform(-1, 1);
    y[k] = to_scalar<Scalar>(r == 252 ? in.special() : swing);
    xi[k] = to_scalar<Scalar>(r == 251 ? in.special() : time > 0 ? v * time : 0.0);
  }
  IdentifyOptions<Scalar> o;
  o.damping = static_cast<DampingMechanism>(in.byte() % 3);
  o.initial_state = in.boolean() ? InitialState::rest : InitialState::estimate;
  o.offset_known = in.boolean();
  o.scale_known = in.boolean();
  if (in.boolean()) {
    const auto z = damping(in);
    if (z) o.known_damping = to_scalar<Scalar>(*z);
  }
  if (in.byte() % 4 == 0)
    o.window = std::make_pair(to_scalar<Scalar>(in.uniform(-1, 1)), to_scalar<Scalar>(in.uniform(-1, 2)));
  o.max_iterations = in.integer(0, 60);
  // the input's latency (read last: older inputs decode as before)
  switch (in.byte() % 8) {
    case 1: o.latency = to_scalar<Scalar>(in.uniform(0, 0.2)); break;
    case 2: o.latency_fit = LatencyFit::estimated; break;
    case 3: o.latency_fit = LatencyFit::automatic; break;
    case 4: o.latency = to_scalar<Scalar>(in.special()); break;
    case 5:
      o.latency_fit = LatencyFit::estimated;
      o.max_latency = to_scalar<Scalar>(in.boolean() ? in.special() : in.log_uniform(1e-4, 20));
      break;
    case 6: o.latency_fit = static_cast<LatencyFit>(4); break;
    default: break;
  }
  // a second mode: its share and decay (a fast transient); read after the latency
  switch (in.byte() % 8) {
    case 1: o.second_mode = SecondMode::on; break;
    case 2: o.second_mode = SecondMode::automatic; break;
    case 3:
      o.second_mode = SecondMode::on;
      o.second_mode_share = SecondModeShare::free;
      break;
    case 4:
    case 5:
      o.second_mode = in.boolean() ? SecondMode::on : SecondMode::automatic;
      o.second_mode_decay = SecondModeDecay::free;
      break;
    case 6: o.second_mode_decay = static_cast<SecondModeDecay>(2 + in.byte() % 3); break;
    default: break;
  }
  try {
    const IdentifyResult<Scalar> r = identify(t, y, xi, o);
    if (r.ok() && r.second_mode)
      SWAYLESS_FUZZ_CHECK(std::isfinite(double(r.second_wn)) && r.second_wn > r.wn &&
                              std::isfinite(double(r.second_zeta)) &&
                              r.second_decay_free == (o.second_mode_decay == SecondModeDecay::free),
                          "identify: second mode wn2 %.17g zeta2 %.17g (wn %.17g)", double(r.second_wn),
                          double(r.second_zeta), double(r.wn));
    if (r.ok() && r.latency_estimated)
      SWAYLESS_FUZZ_CHECK(r.latency >= Scalar(0) && r.latency <= o.max_latency &&
                              std::isfinite(double(r.latency_std)) && r.latency_std > Scalar(0),
                          "identify: estimated latency %.17g +- %.17g outside [0, %.17g]", double(r.latency),
                          double(r.latency_std), double(o.max_latency));
    if (r.ok()) {
      SWAYLESS_FUZZ_CHECK(std::isfinite(double(r.wn)) && r.wn > Scalar(0), "identify: valid with wn %.17g",
                          double(r.wn));
      SWAYLESS_FUZZ_CHECK(r.zeta >= Scalar(0) && r.zeta < Scalar(1), "identify: valid with zeta %.17g", double(r.zeta));
      SWAYLESS_FUZZ_CHECK(std::isfinite(double(r.wn_std)) && r.wn_std >= Scalar(0), "identify: wn_std %.17g",
                          double(r.wn_std));
      SWAYLESS_FUZZ_CHECK(std::isfinite(double(r.noise_std)) && r.noise_std >= Scalar(0), "identify: noise_std %.17g",
                          double(r.noise_std));
    }
    // the residual test: computed with 1-10 lags and a p-value in [0, 1], or not at all (NaN, 0 lags)
    if (r.residual_whiteness_lags > 0)
      SWAYLESS_FUZZ_CHECK(
          r.residual_whiteness_lags <= residual_whiteness_max_lags && r.residual_whiteness_statistic >= Scalar(0) &&
              r.residual_whiteness_p_value >= Scalar(0) && r.residual_whiteness_p_value <= Scalar(1),
          "identify: residual test Q %.17g over %d lags, p %.17g", double(r.residual_whiteness_statistic),
          r.residual_whiteness_lags, double(r.residual_whiteness_p_value));
    else
      SWAYLESS_FUZZ_CHECK(std::isnan(double(r.residual_whiteness_p_value)) && r.residual_white(),
                          "identify: residual test without lags, p %.17g", double(r.residual_whiteness_p_value));
  } catch (const std::invalid_argument&) {
  }
}

template <typename Scalar>
void fuzz(Input& in, int which) {
  switch (which) {
    case 0: return fuzz_algebraic<Scalar>(in);
    case 1: return fuzz_refined<Scalar>(in);
    case 2: return fuzz_tdf<Scalar>(in);
    case 4: return fuzz_identify<Scalar>(in);
    default: return fuzz_profiles<Scalar>(in);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Input in(data, size);
  const std::uint8_t b = in.byte();
  const int which = (b & 3) | ((b >> 3) & 4);  // bit 5 selects identify()
  if (b & 4)
    fuzz<float>(in, which);
  else
    fuzz<double>(in, which);
  return 0;
}
