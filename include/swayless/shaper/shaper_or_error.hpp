#pragma once
/// @file shaper_or_error.hpp
/// ShaperOrError: what RealTimeShaper::create() returns (real_time_shaper.hpp),
/// a shaper or the message its constructor would throw, for builds without
/// exceptions.

#include <optional>

#include "swayless/common/validate.hpp"

namespace swayless {

template <typename Scalar>
class RealTimeShaper;

/// What RealTimeShaper::create() returns: a shaper, or why there is none.
template <typename Scalar>
struct ShaperOrError {
  std::optional<RealTimeShaper<Scalar>> shaper;  ///< set iff status is ok
  validate::Status status;                       ///< the constructor's message when the config is rejected
  bool ok() const noexcept { return shaper.has_value(); }
  explicit operator bool() const noexcept { return ok(); }
};

}  // namespace swayless
