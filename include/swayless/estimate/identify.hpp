#pragma once
/// @file identify.hpp
/// Identification of the swing mode from a log: the payload's measured
/// displacement relative to the trolley and the trolley's measured position, at
/// the same (possibly non-uniform) times. Any trolley motion (ideal steps, drive
/// ramps, S-curves, a stop, an arbitrary move), either damping mechanism
/// (model/driven_mode.hpp), a payload that is already swinging when the log
/// starts, an unknown offset and an unknown gain of the measurement, a second mode.
///
/// Model: y_k = g · r(t_k) + o + n_k, n_k white, with r the driven mode of
/// model/driven_mode.hpp and r(t_0), r'(t_0⁺) the initial state. (ωn[, ζ]) enter
/// non-linearly; the gain, the initial state and the offset linearly (variable
/// projection). Least squares on white Gaussian noise is the maximum-likelihood
/// estimate: the standard deviations approach the Cramér–Rao bound of the model
/// fitted. The algorithm, the damping mechanism, the second mode and what each
/// costs: docs/identify.md.
///
/// Two entry points share one fit: ModeIdentifier (mode_identifier.hpp), for the
/// control loop (buffers sized at construction; push() per sample and fit() at
/// the lock are noexcept and allocation-free), and identify() below, the offline
/// call on a whole log that validates and throws. The pieces: the options and
/// their check (identify_options.hpp), the result (identify_result.hpp), the
/// problems and fits (detail/).

#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include "swayless/common/errors.hpp"
#include "swayless/common/validate.hpp"
#include "swayless/estimate/identify_options.hpp"
#include "swayless/estimate/identify_result.hpp"
#include "swayless/estimate/mode_identifier.hpp"

namespace swayless {

namespace detail {

/// The samples of a log inside the window.
template <typename Scalar>
struct ModeLog {
  std::vector<Scalar> t, y, xi;
};

/// Checks a log (same lengths, finite values, strictly increasing times) and
/// keeps the samples inside options.window; `relative` null: y is all zero (for
/// the CRLB, which needs the times and the trolley only).
template <typename Scalar>
ModeLog<Scalar> checked_log(const char* who, const std::vector<Scalar>& times, const std::vector<Scalar>* relative,
                            const std::vector<Scalar>& trolley, const IdentifyOptions<Scalar>& options) {
  if (trolley.size() != times.size())
    SWAYLESS_THROW(std::invalid_argument, std::string(who) + ": times and trolley must have the same length, got " +
                                              std::to_string(times.size()) + " and " + std::to_string(trolley.size()));
  ModeLog<Scalar> log;
  log.t.reserve(times.size());
  log.y.reserve(times.size());
  log.xi.reserve(times.size());
  for (std::size_t k = 0; k < times.size(); ++k) {
    const std::string at = "[" + std::to_string(k) + "]";
    validate::finite(who, "times" + at, times[k]);
    if (relative) validate::finite(who, "relative" + at, (*relative)[k]);
    validate::finite(who, "trolley" + at, trolley[k]);
    if (k > 0 && !(times[k] > times[k - 1]))
      validate::fail(
          who, "times" + at,
          "be after times[" + std::to_string(k - 1) + "] = " + detail::show_number(static_cast<double>(times[k - 1])),
          static_cast<double>(times[k]));
    if (options.window && (times[k] < options.window->first || times[k] > options.window->second)) continue;
    log.t.push_back(times[k]);
    log.y.push_back(relative ? (*relative)[k] : Scalar(0));
    log.xi.push_back(trolley[k]);
  }
  return log;
}

}  // namespace detail

/// Identifies (ωn, ζ) and the nuisance parameters from a log (docs/identify.md): a
/// ModeIdentifier of the log's size, every sample pushed, one fit.
/// @param times     s, finite, strictly increasing (any spacing; may start before the step)
/// @param relative  measured payload displacement relative to the trolley (length
///                  unit, or any unit with scale_known = false)
/// @param trolley   trolley position, length unit, at the same times
/// @throws std::invalid_argument on arrays of different lengths, too few samples
///   for the parameters, non-finite or non-increasing times, non-finite values,
///   a known damping outside [0, 1), or an empty window.
template <typename Scalar>
IdentifyResult<Scalar> identify(const std::vector<Scalar>& times, const std::vector<Scalar>& relative,
                                const std::vector<Scalar>& trolley, const IdentifyOptions<Scalar>& options = {}) {
  constexpr const char* who = "identify";
  if (relative.size() != times.size())
    SWAYLESS_THROW(std::invalid_argument, std::string(who) + ": times and relative must have the same length, got " +
                                              std::to_string(times.size()) + " and " + std::to_string(relative.size()));
  validate_identify_options(who, options);
  const detail::ModeLog<Scalar> log = detail::checked_log(who, times, &relative, trolley, options);
  const int p = (options.known_damping ? 1 : 2) + (options.scale_known ? 0 : 1) +
                (options.initial_state != InitialState::rest ? 2 : 0) + (options.offset_known ? 0 : 1) +
                (options.damping_fit == DampingFit::estimated ? 1 : 0);
  const std::size_t needed = static_cast<std::size_t>(p) + 2;
  if (log.t.size() < needed)
    SWAYLESS_THROW(std::invalid_argument, std::string(who) + ": " + std::to_string(p) + " parameters need at least " +
                                              std::to_string(needed) + " samples" +
                                              (options.window ? " inside the window" : "") + ", got " +
                                              std::to_string(log.t.size()));
  ModeIdentifier<Scalar> identifier(log.t.size(), detail::unchecked);
  for (std::size_t k = 0; k < log.t.size(); ++k) identifier.push(log.t[k], log.y[k], log.xi[k]);
  IdentifyOptions<Scalar> all = options;
  all.window.reset();  // the log holds the window's samples only
  return identifier.fit(all);
}

}  // namespace swayless
