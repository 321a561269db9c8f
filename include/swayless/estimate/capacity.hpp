#pragma once
/// @file capacity.hpp
/// The sample buffers of the lock-time fits (RefinedEstimator, ModeIdentifier)
/// are allocated at construction for a capacity of samples: at most
/// max_fit_capacity (2^20 samples: 0.6 s of data at 1.7 MHz; 33 MiB of buffers
/// in double for the refined fit).

#include <cstddef>

namespace swayless {

inline constexpr std::size_t max_fit_capacity = std::size_t(1) << 20;

[[deprecated("use max_fit_capacity")]] inline constexpr std::size_t max_refined_capacity = max_fit_capacity;
[[deprecated("use max_fit_capacity")]] inline constexpr std::size_t max_identifier_capacity = max_fit_capacity;

}  // namespace swayless
