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

/// Fewest kept samples a segment needs for a scale of its own (segmented form below).
inline constexpr std::size_t min_segment_samples = 16;

namespace detail {

/// max(threshold · mad_to_std · median |r| over the kept samples of [begin, end), floor);
/// the kept count of the range in `count`. scratch from index `begin` is overwritten.
template <typename Scalar>
Scalar outlier_limit(const std::vector<Scalar>& residuals, const std::vector<unsigned char>& keep,
                     std::vector<Scalar>& scratch, std::size_t begin, std::size_t end, Scalar threshold, Scalar floor,
                     std::size_t& count) noexcept {
  using std::abs;
  std::size_t m = begin;
  for (std::size_t k = begin; k < end; ++k)
    if (keep[k]) scratch[m++] = abs(residuals[k]);
  count = m - begin;
  if (count == 0) return floor;
  const auto first = scratch.begin() + static_cast<std::ptrdiff_t>(begin);
  const auto mid = first + static_cast<std::ptrdiff_t>(count / 2);
  std::nth_element(first, mid, first + static_cast<std::ptrdiff_t>(count));
  return std::max(threshold * mad_to_std<Scalar> * *mid, floor);
}

}  // namespace detail

/// Marks (keep[k] = 0) every kept sample with |r_k| > max(threshold · σ̂, floor),
/// σ̂ = mad_to_std · median of |r| over the kept samples.
///
/// With `split` in (0, n), samples [0, split) and [split, n) are judged each
/// against its own σ̂ when both hold at least min_segment_samples kept samples:
/// the idle samples before a move (a pre-roll: a sensor at rest, often quieter
/// than in motion — a quantised encoder reads one value, a camera sees no blur)
/// would otherwise set the scale for the moving ones, and every moving sample
/// would be an outlier.
/// @param kept    the number of samples with keep[k] != 0 (checked; 0 returned on a mismatch)
/// @param scratch at least n elements of work space
/// @return the number of samples newly marked
template <typename Scalar>
std::size_t reject_outliers(const std::vector<Scalar>& residuals, std::vector<unsigned char>& keep,
                            std::vector<Scalar>& scratch, std::size_t n, std::size_t kept, Scalar threshold,
                            Scalar floor, std::size_t split = 0) noexcept {
  using std::abs;
  std::size_t before = 0, after = 0;
  Scalar limit_before = 0, limit_after = 0;
  bool segmented = split > 0 && split < n;
  if (segmented) {
    limit_before = detail::outlier_limit(residuals, keep, scratch, 0, split, threshold, floor, before);
    limit_after = detail::outlier_limit(residuals, keep, scratch, split, n, threshold, floor, after);
    if (before + after != kept) return 0;
    segmented = before >= min_segment_samples && after >= min_segment_samples;
  }
  if (!segmented) {
    std::size_t m = 0;
    limit_before = limit_after = detail::outlier_limit(residuals, keep, scratch, 0, n, threshold, floor, m);
    if (m == 0 || m != kept) return 0;
    split = 0;
  }
  std::size_t newly = 0;
  for (std::size_t k = 0; k < n; ++k)
    if (keep[k] && abs(residuals[k]) > (k < split ? limit_before : limit_after)) {
      keep[k] = 0;
      ++newly;
    }
  return newly;
}

}  // namespace swayless
