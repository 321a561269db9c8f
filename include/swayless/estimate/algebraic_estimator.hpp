#pragma once
/// @file algebraic_estimator.hpp
/// Algebraic identification of one vibration mode (ωn, ζ) from the response to a
/// step command, or to any measured trolley motion, updated at O(1) cost per sample.
///
/// Plant (paper eqs. 9 and 15-16): x'' + 2ζωn x' + ωn² x = ωn² u, with zero initial
/// conditions and a step applied at t = 0:
///  - position step u = K (spring-mass, eqs. 11-14):   c_p(t) = K t²/2,  c_q(t) = K t³/6
///  - velocity step u' = V (crane trolley, eqs. 19-21): c_p(t) = V t³/6,  c_q(t) = V t⁴/24
/// Dividing the Laplace-domain equation by s² and s³ and returning to time gives,
/// with I_n the n-fold integrals of x,
///
///   [ I1   I2 − c_p ] [2ζωn]   [ −x  ]
///   [ I2   I3 − c_q ] [ωn² ] = [ −I1 ]           (matrix A, eq. 13-14; matrix B, eq. 21)
///
/// solved at every sample. The known-damping form (the paper's experiment fixes
/// ζ = 0) keeps only the second row (eqs. 12 / 20, which contain no raw sample of
/// x and so less noise) and solves the quadratic
///   (I3 − c_q) ωn² + 2ζ I2 ωn + I1 = 0   for ωn > 0.
///
/// Measured input, either damping mechanism. With the trolley position x_i and
/// the damping acting partly on the payload's absolute velocity (driven_mode.hpp:
/// r'' + 2αr' + ωn² r = −x_i'' − β x_i', α = ζωn, β = 2fα, f = 1 absolute (eq. 15),
/// 0 relative, ½ midpoint), the absolute position x = x_i + r obeys
///   x'' + 2αx' + ωn² x = ωn² x_i + 2α(1 − f) x_i'.
/// Integrating twice and three times from rest (x(0) = x'(0) = 0, x_i(0) = 0)
/// gives, with J_n the n-fold integrals of x_i and g = 1 − f,
///
///   [ I1 − g J1   I2 − J2 ] [2ζωn]   [ −x  ]
///   [ I2 − g J2   I3 − J3 ] [ωn² ] = [ −I1 ]
///
/// (second row alone with ζ known). The ideal steps are the special cases
/// J2 = c_p, J3 = c_q (velocity step: J1 = V t²/2; position step: J1 = K t), so
/// with f = 1 this is eq. 13 / 21 exactly. update(t, x, trolley) integrates the
/// measured x_i with the same piecewise-cubic rule as x (integrals.hpp), so the
/// two truncation errors match; update(t, x) uses the ideal step's closed forms.
///
/// Construction validates and throws std::invalid_argument; update() is noexcept,
/// allocation-free, and reports expected numerical failures as a status.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>

#include "swayless/common/enum_names.hpp"
#include "swayless/common/validate.hpp"
#include "swayless/estimate/integrals.hpp"
#include "swayless/model/driven_mode.hpp"

namespace swayless {

/// Which step the identification experiment applies at t = 0.
enum class StepInput {
  velocity,  ///< commanded velocity jumps to V (matrix B, eq. 21)
  position,  ///< commanded position jumps to K (matrix A, eq. 13-14)
};

template <>
struct EnumNames<StepInput> {
  static constexpr EnumName<StepInput> names[] = {
      {StepInput::velocity, "velocity"},
      {StepInput::position, "position"},
  };
  static constexpr std::size_t canonical = 2;
};

/// What an estimate is worth.
enum class EstimateStatus {
  not_yet_valid,          ///< not enough data yet (fewer than 4 samples, or t ≤ 0)
  ok,                     ///< a valid estimate: ωn > 0 and 0 ≤ ζ < 1
  singular,               ///< the matrix is singular to working precision
  nonpositive_stiffness,  ///< the solve gave ωn² ≤ 0 (no oscillatory mode)
  damping_out_of_range,   ///< the solve gave ζ < 0 or ζ ≥ 1
  rejected_sample,        ///< not finite, not later than the last, or the other update() form than the run's; ignored
  too_uncertain,          ///< refined fit only: std(ωn)/ωn above the accepted limit (the data cannot tell ωn)
  valid [[deprecated("use ok")]] = ok,
};

/// The status's names ("ok", "singular", …): to_string(), from_string().
template <>
struct EnumNames<EstimateStatus> {
  static constexpr EnumName<EstimateStatus> names[] = {
      {EstimateStatus::not_yet_valid, "not_yet_valid"},
      {EstimateStatus::ok, "ok"},
      {EstimateStatus::singular, "singular"},
      {EstimateStatus::nonpositive_stiffness, "nonpositive_stiffness"},
      {EstimateStatus::damping_out_of_range, "damping_out_of_range"},
      {EstimateStatus::rejected_sample, "rejected_sample"},
      {EstimateStatus::too_uncertain, "too_uncertain"},
      {EstimateStatus::ok, "valid"},  // deprecated spelling
  };
  static constexpr std::size_t canonical = 7;
};

/// One estimate of the mode. wn and zeta are meaningful only when status == valid
/// (otherwise they hold whatever the solve gave, possibly NaN).
template <typename Scalar>
struct ModeEstimate {
  Scalar wn = std::numeric_limits<Scalar>::quiet_NaN();        ///< natural frequency, rad/s
  Scalar zeta = std::numeric_limits<Scalar>::quiet_NaN();      ///< damping ratio
  Scalar condition = std::numeric_limits<Scalar>::infinity();  ///< 2-norm condition number of A or B (paper Fig. 3)
  Scalar time = Scalar(0);                                     ///< time of the sample it was computed at
  EstimateStatus status = EstimateStatus::not_yet_valid;
  bool ok() const noexcept { return status == EstimateStatus::ok; }
  [[deprecated("use ok()")]] bool valid() const noexcept { return ok(); }
};

/// Settings of an estimator.
template <typename Scalar>
struct AlgebraicOptions {
  StepInput input = StepInput::velocity;
  /// Step magnitude: V (velocity step, units of x per second) or K (position step,
  /// units of x). Signed; must be finite and non-zero.
  Scalar magnitude = Scalar(1);
  /// If set, ζ is known and only ωn is estimated (paper section III uses ζ = 0).
  std::optional<Scalar> known_damping;
  /// Where the damping acts (driven_mode.hpp): absolute is eq. 15, the paper's
  /// plant; relative is β = 0 (rope, hook, pivot friction); midpoint β = ζωn.
  /// Applies to both update() forms (the ideal step is x_i = V t or K).
  DampingMechanism damping = DampingMechanism::absolute;
};

template <typename Scalar>
using EstimatorOptions [[deprecated("renamed AlgebraicOptions")]] = AlgebraicOptions<Scalar>;

/// True if ζ is a usable damping ratio, 0 ≤ ζ < 1, after snapping a slightly
/// negative ζ (−max(1e-4, √ε) ≤ ζ < 0) to 0. Noise-free ζ = 0 data gives such
/// values: −1e-15 from round-off, about −7e-6 from the integration error of
/// eq. 21 at 48 Hz. A damping ratio below 1e-4 is zero for every purpose here
/// (at K = 1/4 it changes T by 5e-9 and A1 by 1.2e-8); larger negative values stay flagged.
template <typename Scalar>
bool accept_damping(Scalar& zeta) noexcept {
  using std::sqrt;
  const Scalar tolerance = std::max(Scalar(1e-4), sqrt(std::numeric_limits<Scalar>::epsilon()));
  if (zeta < Scalar(0) && zeta >= -tolerance) zeta = Scalar(0);
  return zeta >= Scalar(0) && zeta < Scalar(1);
}

namespace detail {
/// condition_number_2x2 for entries whose squares overflow: the entries scaled by
/// the largest first (the condition number is scale-invariant). Kept out of line:
/// it never runs on ordinary data, and inlined it slowed the per-sample solve by half.
template <typename Scalar>
#if defined(__GNUC__)
__attribute__((noinline, cold))
#endif
Scalar
condition_number_2x2_scaled(Scalar a, Scalar b, Scalar c, Scalar d) noexcept {
  using std::abs;
  using std::isfinite;
  using std::sqrt;
  const Scalar m = std::max(std::max(abs(a), abs(b)), std::max(abs(c), abs(d)));
  if (!isfinite(m) || !(m > Scalar(0))) return std::numeric_limits<Scalar>::infinity();
  a /= m;
  b /= m;
  c /= m;
  d /= m;
  const Scalar det = abs(a * d - b * c);
  if (!(det > Scalar(0))) return std::numeric_limits<Scalar>::infinity();
  const Scalar s = a * a + b * b + c * c + d * d;
  const Scalar disc = s * s - Scalar(4) * det * det;
  const Scalar root = disc > Scalar(0) ? sqrt(disc) : Scalar(0);
  return (s + root) / (Scalar(2) * det);
}
}  // namespace detail

/// 2-norm condition number of [[a, b], [c, d]] from its singular values
/// (σ²max,min = (s ± √(s² − 4 det²))/2, s = Frobenius norm²). ∞ if singular.
/// Entries so large that s² overflows (a long run of huge samples) are scaled
/// first (detail::condition_number_2x2_scaled): the result is never NaN.
template <typename Scalar>
Scalar condition_number_2x2(Scalar a, Scalar b, Scalar c, Scalar d, Scalar determinant) noexcept {
  using std::abs;
  using std::sqrt;
  const Scalar det = abs(determinant);
  if (!(det > Scalar(0))) return std::numeric_limits<Scalar>::infinity();
  const Scalar s = a * a + b * b + c * c + d * d;
  const Scalar disc = s * s - Scalar(4) * det * det;
  const Scalar root = disc > Scalar(0) ? sqrt(disc) : Scalar(0);
  const Scalar condition = (s + root) / (Scalar(2) * det);
  // s² ≥ 4 det²: only an overflow of s² (or of s) makes the result non-finite
  if (condition < std::numeric_limits<Scalar>::infinity()) return condition;
  return detail::condition_number_2x2_scaled(a, b, c, d);
}

/// The same, computing the determinant a·d − b·c.
template <typename Scalar>
Scalar condition_number_2x2(Scalar a, Scalar b, Scalar c, Scalar d) noexcept {
  return condition_number_2x2(a, b, c, d, a * d - b * c);
}

namespace detail {
// Second row only (eq. 12 / 20): (I3 − c_q) ωn² + 2ζ I2 ωn + I1 = 0.
// A measured input can give two positive roots (I1 and I3 − J3 of the same sign;
// noise-free, an ideal step never does): then first_row = (b00, b01, r0) of the
// first row, if given, picks the root that satisfies it best; without it there
// is no answer (nonpositive_stiffness).
template <typename Scalar>
void solve_known_damping(ModeEstimate<Scalar>& e, Scalar zeta, Scalar i2, Scalar alpha, Scalar minus_i1,
                         const Scalar* first_row = nullptr) noexcept {
  using std::abs;
  using std::sqrt;
  const Scalar beta = Scalar(2) * zeta * i2, gamma = -minus_i1;
  e.zeta = zeta;
  if (!(abs(alpha) > std::numeric_limits<Scalar>::epsilon() * (abs(i2) + abs(gamma)))) {
    e.status = EstimateStatus::singular;
    return;
  }
  const Scalar disc = beta * beta - Scalar(4) * alpha * gamma;
  if (!(disc >= Scalar(0))) {
    e.status = EstimateStatus::nonpositive_stiffness;
    return;
  }
  // Stable roots: q = −(β + sign(β)√disc)/2, roots q/α and γ/q.
  const Scalar root = sqrt(disc);
  const Scalar q = -(beta + (beta >= Scalar(0) ? root : -root)) / Scalar(2);
  const Scalar w1 = q / alpha;
  const Scalar w2 = q != Scalar(0) ? gamma / q : -std::numeric_limits<Scalar>::infinity();
  // Exactly one positive root when α and γ have opposite signs (the physical case).
  const bool p1 = w1 > Scalar(0) && std::isfinite(w1), p2 = w2 > Scalar(0) && std::isfinite(w2);
  if (p1 && p2 && first_row) {
    const auto residual = [&](Scalar w) {
      return abs(first_row[0] * Scalar(2) * zeta * w + first_row[1] * w * w - first_row[2]);
    };
    e.wn = residual(w1) <= residual(w2) ? w1 : w2;
    e.status = EstimateStatus::ok;
    return;
  }
  if (p1 == p2) {
    e.status = EstimateStatus::nonpositive_stiffness;
    return;
  }
  e.wn = p1 ? w1 : w2;
  e.status = EstimateStatus::ok;
}

// Both solves; resolve_two_roots: the known-damping form may pick one of two
// positive roots by the first row (the measured input only: an ideal step keeps
// eq. 20's behaviour bit for bit).
template <typename Scalar>
ModeEstimate<Scalar> solve_with_input(const AlgebraicOptions<Scalar>& options, Scalar t, Scalar x, Scalar i1, Scalar i2,
                                      Scalar i3, Scalar j1, Scalar j2, Scalar j3, bool resolve_two_roots) noexcept {
  using std::abs;
  using std::isfinite;
  using std::sqrt;
  ModeEstimate<Scalar> e;
  e.time = t;
  // g = 1 − f: the share of 2ζωn x_i' on the right-hand side. g = 0 (absolute,
  // eq. 15) leaves I1 and I2 untouched, bit for bit.
  const Scalar g = Scalar(1) - input_damping_fraction<Scalar>(options.damping);
  const Scalar b00 = g != Scalar(0) ? i1 - g * j1 : i1, b01 = i2 - j2;  // eq. 13 / 21b with f = 1
  const Scalar b10 = g != Scalar(0) ? i2 - g * j2 : i2, b11 = i3 - j3;
  const Scalar r0 = -x, r1 = -i1;  // eq. 13 / 21a
  if (options.known_damping) {
    e.condition = condition_number_2x2(b00, b01, b10, b11);
    const Scalar first_row[3] = {b00, b01, r0};
    solve_known_damping(e, *options.known_damping, b10, b11, r1, resolve_two_roots ? first_row : nullptr);
    return e;
  }
  const Scalar det = b00 * b11 - b01 * b10;
  const Scalar scale = abs(b00 * b11) + abs(b01 * b10);
  if (!(abs(det) > Scalar(8) * std::numeric_limits<Scalar>::epsilon() * scale)) {
    e.condition = condition_number_2x2(b00, b01, b10, b11);
    e.status = EstimateStatus::singular;
    return e;
  }
  const Scalar inv_det = Scalar(1) / det;
  e.condition = condition_number_2x2(b00, b01, b10, b11, det);
  const Scalar two_zeta_wn = (r0 * b11 - b01 * r1) * inv_det;
  const Scalar wn_squared = (b00 * r1 - b10 * r0) * inv_det;
  if (!isfinite(wn_squared) || !isfinite(two_zeta_wn)) {  // overflow: nothing is known
    e.status = EstimateStatus::singular;
    return e;
  }
  if (!(wn_squared > Scalar(0))) {
    e.wn = std::numeric_limits<Scalar>::quiet_NaN();
    e.status = EstimateStatus::nonpositive_stiffness;
    return e;
  }
  e.wn = sqrt(wn_squared);
  e.zeta = two_zeta_wn / (Scalar(2) * e.wn);
  e.status = accept_damping(e.zeta) ? EstimateStatus::ok : EstimateStatus::damping_out_of_range;
  return e;
}
}  // namespace detail

/// The solve of the measured-input equations (file comment; with known damping,
/// their second row) at time t > 0 from the sample x, its integrals I1, I2, I3
/// and the integrals J1, J2, J3 of the input x_i (the trolley position, x_i(0) = 0).
/// Uses options.known_damping and options.damping; options.input and
/// options.magnitude play no part (the input is J). noexcept; failures are
/// reported as the status. With known damping, two positive roots of the
/// quadratic (possible for a general motion, never for an ideal step) are told
/// apart by the first row.
template <typename Scalar>
ModeEstimate<Scalar> solve_mode_driven(const AlgebraicOptions<Scalar>& options, Scalar t, Scalar x, Scalar i1,
                                       Scalar i2, Scalar i3, Scalar j1, Scalar j2, Scalar j3) noexcept {
  return detail::solve_with_input(options, t, x, i1, i2, i3, j1, j2, j3, true);
}

/// The solve of eq. 13 / 21 (with known damping, the second row, eq. 12 / 20) at
/// time t > 0 from the sample x and its integrals I1, I2, I3: what
/// AlgebraicEstimator::update(t, x) runs after every sample, for any source of
/// the integrals. The ideal step of options.input and options.magnitude is the
/// input (its integrals in closed form); options.damping as in solve_mode_driven().
/// noexcept; failures are reported as the status.
template <typename Scalar>
ModeEstimate<Scalar> solve_mode(const AlgebraicOptions<Scalar>& options, Scalar t, Scalar x, Scalar i1, Scalar i2,
                                Scalar i3) noexcept {
  const Scalar m = options.magnitude;
  // c_p = m t^p/p!, c_q = m t^{p+1}/(p+1)!, p = 3 (velocity step, eq. 19-20) or 2 (eq. 11-12);
  // J1 = m t^{p−1}/(p−1)! (needed only when the damping is not absolute)
  Scalar j1, cp, cq;
  if (options.input == StepInput::velocity) {
    j1 = m * t * t / Scalar(2);
    cp = m * t * t * t / Scalar(6);
    cq = cp * t / Scalar(4);
  } else {
    j1 = m * t;
    cp = m * t * t / Scalar(2);
    cq = cp * t / Scalar(3);
  }
  return detail::solve_with_input(options, t, x, i1, i2, i3, j1, cp, cq, false);
}

/// The options' rules, reported: a finite non-zero step magnitude, a known
/// damping in [0, 1), an input and a damping mechanism of their enums.
template <typename Scalar>
validate::Status check(const AlgebraicOptions<Scalar>& options, const char* who = "AlgebraicEstimator") {
  namespace check = validate::check;
  validate::Status s;
  if (!(s = check::nonzero(who, "step magnitude", options.magnitude))) return s;
  if (options.known_damping && !(s = check::damping_ratio(who, "known damping ratio", *options.known_damping)))
    return s;
  if (!(s = check::one_of(who, "damping mechanism", options.damping))) return s;
  if (!(s = check::one_of(who, "step input", options.input))) return s;
  return s;
}

/// A damping mechanism must be one of the listed enumerators (a value cast from
/// an integer may not be). @throws std::invalid_argument naming the value.
inline void validate_damping_mechanism(const char* who, DampingMechanism m) {
  validate::one_of(who, "damping mechanism", m);
}

/// The algebraic estimator of eqs. 13/21 (and the known-damping variant), for an
/// ideal step (update(t, x)) or a measured trolley motion (update(t, x, trolley)).
/// The first sample accepted after construction or reset() fixes the form for
/// the run: a sample of the other form is rejected (rejected_sample, nothing
/// changes), since the two describe the input differently.
template <typename Scalar>
class AlgebraicEstimator {
 public:
  using Options = AlgebraicOptions<Scalar>;
  using Estimate = ModeEstimate<Scalar>;

  /// @throws std::invalid_argument if the magnitude is zero or not finite, the
  ///         known damping is outside [0, 1), or the damping mechanism is not
  ///         one of the enumerators.
  explicit AlgebraicEstimator(const Options& options) : options_(options) {
    validate::require(check(options), "AlgebraicEstimator", "options");
    reset();
  }

  /// Forget all samples (start a new experiment; the step is again at t = 0).
  void reset() noexcept {
    integrals_.reset();
    trolley_.reset();
    form_ = Form::open;
    estimate_ = Estimate{};
  }

  /// Feed the sample x(t) of the response to the ideal step of the options
  /// (velocity V or position K), t measured from the step (t ≥ 0), x from rest
  /// (x(0) = 0). If the first sample is later than t = 0, the known initial
  /// condition x(0) = 0 is used as the integration start.
  /// @return the status of the estimate now held (rejected_sample leaves it unchanged
  ///         apart from the status and the state of the integrals untouched).
  EstimateStatus update(Scalar t, Scalar x) noexcept {
    using std::isfinite;
    if (form_ == Form::measured || !isfinite(t) || !isfinite(x) || t < Scalar(0) ||
        (integrals_.count() > 0 && !(t > integrals_.time()))) {
      estimate_.status = EstimateStatus::rejected_sample;
      return estimate_.status;
    }
    form_ = Form::ideal_step;
    if (integrals_.count() == 0 && t > Scalar(0)) integrals_.update(Scalar(0), Scalar(0));
    integrals_.update(t, x);
    solve();
    return estimate_.status;
  }

  /// Feed the sample x(t) of the payload's absolute position with the trolley's
  /// measured position x_i(t) = trolley at the same instant (encoder, step count,
  /// or the command through a drive model), both from the start of the motion:
  /// payload and trolley at rest at t = 0, x(0) = x_i(0) = 0. Any motion (ramps,
  /// S-curves, a stop, an arbitrary move); options.input and options.magnitude
  /// play no part. If the first sample is later than t = 0, x(0) = x_i(0) = 0 is
  /// used as the integration start. O(1), noexcept, no allocation.
  /// @return as update(t, x); a non-finite trolley position is rejected too.
  EstimateStatus update(Scalar t, Scalar x, Scalar trolley) noexcept {
    using std::isfinite;
    if (form_ == Form::ideal_step || !isfinite(t) || !isfinite(x) || !isfinite(trolley) || t < Scalar(0) ||
        (integrals_.count() > 0 && !(t > integrals_.time()))) {
      estimate_.status = EstimateStatus::rejected_sample;
      return estimate_.status;
    }
    form_ = Form::measured;
    if (integrals_.count() == 0 && t > Scalar(0)) {
      integrals_.update(Scalar(0), Scalar(0));
      trolley_.update(Scalar(0), Scalar(0));
    }
    integrals_.update(t, x);
    trolley_.update(t, trolley);
    solve();
    return estimate_.status;
  }

  /// The estimate after the latest sample.
  const Estimate& estimate() const noexcept { return estimate_; }
  const Options& options() const noexcept { return options_; }
  /// The integrals I_1 … I_3 (for inspection and plots).
  const IteratedIntegrals<Scalar, 3>& integrals() const noexcept { return integrals_; }
  /// The integrals J_1 … J_3 of the measured trolley position (all zero in an
  /// ideal-step run).
  const IteratedIntegrals<Scalar, 3>& trolley_integrals() const noexcept { return trolley_; }
  /// True once the run's first sample came with a trolley position (update(t, x, trolley)).
  bool measured_input() const noexcept { return form_ == Form::measured; }

 private:
  enum class Form : unsigned char { open, ideal_step, measured };

  void solve() noexcept {
    const Scalar t = integrals_.time();
    if (integrals_.count() < 4 || !(t > Scalar(0))) {
      estimate_ = Estimate{};
      estimate_.time = t;
      estimate_.status = EstimateStatus::not_yet_valid;
      return;
    }
    if (form_ == Form::measured)
      estimate_ =
          solve_mode_driven(options_, t, integrals_.integral(0), integrals_.integral(1), integrals_.integral(2),
                            integrals_.integral(3), trolley_.integral(1), trolley_.integral(2), trolley_.integral(3));
    else
      estimate_ = solve_mode(options_, t, integrals_.integral(0), integrals_.integral(1), integrals_.integral(2),
                             integrals_.integral(3));
  }

  Options options_;
  IteratedIntegrals<Scalar, 3> integrals_;
  IteratedIntegrals<Scalar, 3> trolley_;
  Form form_ = Form::open;
  Estimate estimate_;
};

}  // namespace swayless
