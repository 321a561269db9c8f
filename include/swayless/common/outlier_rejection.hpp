#pragma once
/// @file outlier_rejection.hpp
/// Robust outlier marking for a least-squares fit: residuals larger than a
/// threshold times a robust estimate of the noise's standard deviation,
/// σ̂ = 1.4826 · median |r| (the median absolute deviation, consistent for
/// Gaussian noise), never below a round-off floor. noexcept, no allocation.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

namespace swayless {

/// σ = mad_to_std · median |r| for zero-mean Gaussian residuals.
template <typename Scalar>
inline constexpr Scalar mad_to_std = Scalar(1.4826);

/// Marks (keep[k] = 0) every kept sample with |r_k| > max(threshold · σ̂, floor),
/// σ̂ = mad_to_std · median of |r| over the kept samples.
/// @param kept    the number of samples with keep[k] != 0 (checked; 0 returned on a mismatch)
/// @param scratch at least n elements of work space
/// @return the number of samples newly marked
template <typename Scalar>
std::size_t reject_outliers(const std::vector<Scalar>& residuals, std::vector<unsigned char>& keep,
                            std::vector<Scalar>& scratch, std::size_t n, std::size_t kept, Scalar threshold,
                            Scalar floor) noexcept {
  using std::abs;
  std::size_t m = 0;
  for (std::size_t k = 0; k < n; ++k)
    if (keep[k]) scratch[m++] = abs(residuals[k]);
  if (m == 0 || m != kept) return 0;
  const auto mid = scratch.begin() + static_cast<std::ptrdiff_t>(m / 2);
  std::nth_element(scratch.begin(), mid, scratch.begin() + static_cast<std::ptrdiff_t>(m));
  const Scalar limit = std::max(threshold * mad_to_std<Scalar> * *mid, floor);
  std::size_t newly = 0;
  for (std::size_t k = 0; k < n; ++k)
    if (keep[k] && abs(residuals[k]) > limit) {
      keep[k] = 0;
      ++newly;
    }
  return newly;
}

}  // namespace swayless
