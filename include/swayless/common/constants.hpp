#pragma once
/// @file constants.hpp
/// Mathematical constants in the precision of the number type (the Sophus
/// pattern: one definition, `pi<Scalar>`, instead of literals at every use).

namespace swayless {

/// π in the precision of Scalar.
template <typename Scalar>
inline constexpr Scalar pi = Scalar(3.141592653589793238462643383279502884L);

}  // namespace swayless
