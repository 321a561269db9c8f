#pragma once
/// @file validate.hpp
/// The argument checks every constructor and designer of the library uses, in
/// one place, so that one rule is written once and every error names the
/// function, the argument and the value in the same words:
///
///   "<who>: <what> must be positive and finite, got <value>"
///
/// All of them throw std::invalid_argument; none is used on the per-sample path
/// (which is noexcept and rejects bad samples by status instead). Adapters and
/// bindings call the library and translate its exception; they do not repeat
/// these checks. validate::check::* are the same rules reporting a Status
/// instead (RealTimeShaper::check_config() and create() build on them).
///
/// Without exceptions every place that would throw calls fatal_error() instead
/// (errors.hpp).

#include <cmath>
#include <cstddef>
#include <string>

#include "swayless/common/constants.hpp"
#include "swayless/common/errors.hpp"

namespace swayless {
namespace validate {

/// The outcome of a check that does not throw: ok, or the message the throwing
/// form would carry (an ok Status holds an empty string: no allocation).
struct Status {
  std::string message;  ///< empty: ok
  bool ok() const noexcept { return message.empty(); }
  explicit operator bool() const noexcept { return ok(); }
};

/// "<who>: <what> must <rule>, got <value>"
inline std::string message(const char* who, const std::string& what, const std::string& rule, double value) {
  return std::string(who) + ": " + what + " must " + rule + ", got " + detail::show_number(value);
}

/// Throws std::invalid_argument(status.message) unless status is ok (without
/// exceptions: fatal_error(who, what)).
inline void require(const Status& status, const char* who, const std::string& what) {
  if (status.ok()) return;
#if SWAYLESS_NO_EXCEPTIONS
  fatal_error(who, what.c_str());
#else
  (void)who;
  (void)what;
  SWAYLESS_THROW(std::invalid_argument, status.message);
#endif
}

/// "<who>: <what> must <rule>, got <value>"
[[noreturn]] inline void fail(const char* who, const std::string& what, const std::string& rule, double value) {
#if SWAYLESS_NO_EXCEPTIONS
  (void)rule;
  (void)value;
  fatal_error(who, what.c_str());
#else
  SWAYLESS_THROW(std::invalid_argument, message(who, what, rule, value));
#endif
}

/// The rules below, reporting instead of throwing.
namespace check {

template <typename Scalar>
Status finite(const char* who, const std::string& what, Scalar v) {
  using std::isfinite;
  if (!isfinite(v)) return {message(who, what, "be finite", static_cast<double>(v))};
  return {};
}

/// finite and > 0
template <typename Scalar>
Status positive(const char* who, const std::string& what, Scalar v) {
  using std::isfinite;
  if (!isfinite(v) || !(v > Scalar(0))) return {message(who, what, "be positive and finite", static_cast<double>(v))};
  return {};
}

/// finite and ≥ 0
template <typename Scalar>
Status nonnegative(const char* who, const std::string& what, Scalar v) {
  using std::isfinite;
  if (!isfinite(v) || !(v >= Scalar(0))) return {message(who, what, "be >= 0 and finite", static_cast<double>(v))};
  return {};
}

/// finite and ≠ 0 (a signed magnitude: a step, a distance)
template <typename Scalar>
Status nonzero(const char* who, const std::string& what, Scalar v) {
  using std::isfinite;
  if (!isfinite(v) || v == Scalar(0)) return {message(who, what, "be finite and non-zero", static_cast<double>(v))};
  return {};
}

/// A damping ratio the filter and the plants accept: finite, 0 ≤ ζ < 1 (an
/// underdamped or undamped mode).
template <typename Scalar>
Status damping_ratio(const char* who, const std::string& what, Scalar zeta) {
  using std::isfinite;
  if (!isfinite(zeta) || zeta < Scalar(0) || !(zeta < Scalar(1)))
    return {message(who, what, "be in [0, 1)", static_cast<double>(zeta))};
  return {};
}

/// lo ≤ v ≤ hi (and finite)
template <typename Scalar>
Status in_closed_range(const char* who, const std::string& what, Scalar v, Scalar lo, Scalar hi) {
  using std::isfinite;
  if (!isfinite(v) || !(v >= lo) || !(v <= hi))
    return {message(who, what,
                    "be in [" + detail::show_number(static_cast<double>(lo)) + ", " +
                        detail::show_number(static_cast<double>(hi)) + "]",
                    static_cast<double>(v))};
  return {};
}

/// A count (capacity, iterations, …) in [lo, hi].
inline Status count_in_range(const char* who, const std::string& what, long long v, long long lo, long long hi) {
  if (v < lo || v > hi)
    return {std::string(who) + ": " + what + " must be in [" + std::to_string(lo) + ", " + std::to_string(hi) +
            "], got " + std::to_string(v)};
  return {};
}

}  // namespace check

template <typename Scalar>
void finite(const char* who, const std::string& what, Scalar v) {
  require(check::finite(who, what, v), who, what);
}

/// finite and > 0
template <typename Scalar>
void positive(const char* who, const std::string& what, Scalar v) {
  require(check::positive(who, what, v), who, what);
}

/// finite and ≥ 0
template <typename Scalar>
void nonnegative(const char* who, const std::string& what, Scalar v) {
  require(check::nonnegative(who, what, v), who, what);
}

/// finite and ≠ 0 (a signed magnitude: a step, a distance)
template <typename Scalar>
void nonzero(const char* who, const std::string& what, Scalar v) {
  require(check::nonzero(who, what, v), who, what);
}

/// A damping ratio the filter and the plants accept: finite, 0 ≤ ζ < 1 (an
/// underdamped or undamped mode).
template <typename Scalar>
void damping_ratio(const char* who, const std::string& what, Scalar zeta) {
  require(check::damping_ratio(who, what, zeta), who, what);
}

/// lo ≤ v ≤ hi (and finite)
template <typename Scalar>
void in_closed_range(const char* who, const std::string& what, Scalar v, Scalar lo, Scalar hi) {
  require(check::in_closed_range(who, what, v, lo, hi), who, what);
}

/// A count (capacity, iterations, …) in [lo, hi].
inline void count_in_range(const char* who, const std::string& what, long long v, long long lo, long long hi) {
  require(check::count_in_range(who, what, v, lo, hi), who, what);
}

/// The pulse time of a rest-to-rest move at full speed, t_f = |distance| / v_max
/// (paper section II-A), after checking v_max > 0 and distance ≠ 0, both finite.
template <typename Scalar>
Scalar move_time(const char* who, Scalar distance, Scalar v_max) {
  using std::abs;
  positive(who, "v_max", v_max);
  nonzero(who, "distance", distance);
  return abs(distance) / v_max;
}

}  // namespace validate
}  // namespace swayless
