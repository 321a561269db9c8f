#pragma once
/// @file damping_mechanism.hpp
/// Where a swing mode's damping acts, as the input damping β of the driven mode
/// (model/driven_mode.hpp): r'' + 2ζωn r' + ωn² r = −x_i'' − β x_i', β = 2fζωn
/// with f = 1 for damping on the payload's absolute velocity (air drag; eq. 15 of
/// the paper), 0 for damping on the swing itself (rope, hook and pivot friction),
/// ½ when it is not known (the middle of the physical range halves the worst-case
/// bias of either extreme).

#include <cstddef>

#include "swayless/common/enum_names.hpp"

namespace swayless {

/// Where the mode's damping acts (see the file comment).
enum class DampingMechanism {
  absolute,  ///< on the payload's absolute velocity (air drag): β = 2ζωn (eq. 15)
  relative,  ///< on the swing (rope, hook, pivot friction): β = 0
  midpoint,  ///< not declared: β = ζωn, the middle of [0, 2ζωn]
};

template <>
struct EnumNames<DampingMechanism> {
  static constexpr EnumName<DampingMechanism> names[] = {
      {DampingMechanism::absolute, "absolute"},
      {DampingMechanism::relative, "relative"},
      {DampingMechanism::midpoint, "midpoint"},
  };
  static constexpr std::size_t canonical = 3;
};

/// β / (2ζωn) for a mechanism: 1, 0 or ½.
template <typename Scalar>
Scalar input_damping_fraction(DampingMechanism m) noexcept {
  return m == DampingMechanism::absolute ? Scalar(1) : m == DampingMechanism::relative ? Scalar(0) : Scalar(0.5);
}

}  // namespace swayless
