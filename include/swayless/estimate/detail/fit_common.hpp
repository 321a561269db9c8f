#pragma once
/// @file fit_common.hpp
/// What the one-mode and the two-mode least-squares problems of identify()
/// share (one_mode_problem.hpp, two_mode_problem.hpp): the arithmetic type, the
/// window of samples they fit (FitWindow: the intervals, the trolley's velocity
/// on each, the span and the rounding of the times), the covariance from the
/// normal matrix, the reduction of the normal matrix to the non-linear
/// parameters (variable projection), and the fits' common settings: the grid
/// step of the start frequencies, the Levenberg–Marquardt tolerances and the
/// sorted list of the grid's lowest minima.

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>
#include <type_traits>

#include "swayless/common/constants.hpp"
#include "swayless/common/levenberg_marquardt.hpp"
#include "swayless/estimate/identify_options.hpp"

namespace swayless {
namespace detail {

/// The arithmetic of the fit: double for float samples (the normal equations
/// square the condition number), Scalar otherwise.
template <typename Scalar>
using IdentifyReal = std::conditional_t<std::is_same<Scalar, float>::value, double, Scalar>;

inline constexpr int identify_max_parameters = 8;
template <typename Real>
using IdMat = Eigen::Matrix<Real, Eigen::Dynamic, Eigen::Dynamic, 0, identify_max_parameters, identify_max_parameters>;
template <typename Real>
using IdVec = Eigen::Matrix<Real, Eigen::Dynamic, 1, 0, identify_max_parameters, 1>;

/// The start frequencies' grids (one_mode_fit.hpp, two_mode_fit.hpp) hold at most
/// this many points (of ωn; of ω2 per row), the two-mode grid at most
/// max_grid_rows rows (values of ω1).
inline constexpr std::size_t max_grid = 96;
inline constexpr std::size_t max_grid_rows = 9;

/// Tag of the unchecked ModeIdentifier constructor.
struct Unchecked {};
inline constexpr Unchecked unchecked{};

/// The step of the start frequencies' grids about ω over a log of span T:
/// max(π/(4T), 5 % of ω) (docs/identify.md: fine enough that the true ωn lies
/// in the basin of one of the grid's local minima).
template <typename Real>
Real grid_step(Real span, Real w) noexcept {
  return std::max(pi<Real> / (Real(4) * span), Real(0.05) * w);
}

/// The fits' Levenberg–Marquardt settings: converged well below any statistical
/// resolution (std(ω̂)/ωn ≥ 1e-5), at most max_iterations steps (≥ 1).
template <typename Real>
LevenbergMarquardtOptions<Real> fit_settings(int max_iterations) noexcept {
  LevenbergMarquardtOptions<Real> settings;
  settings.step_tolerance = Real(1e-8);
  settings.cost_tolerance = Real(1e-10);
  settings.max_iterations = std::max(max_iterations, 1);
  return settings;
}

/// Inserts grid point `index` into `list`, the `found` ≤ N best points so far
/// sorted by cost (cost_of(i)); a point no better than the N-th is not kept.
template <std::size_t N, typename Cost>
void insert_by_cost(std::array<std::size_t, N>& list, std::size_t& found, std::size_t index, Cost&& cost_of) noexcept {
  const auto c = cost_of(index);
  std::size_t place = found;
  while (place > 0 && cost_of(list[place - 1]) > c) --place;
  if (place >= N) return;
  for (std::size_t j = std::min(found, N - 1); j > place; --j) list[j] = list[j - 1];
  list[place] = index;
  found = std::min(found + 1, N);
}

/// The window of samples a problem fits, on caller-owned buffers (no
/// allocation): the measurements y (m), the intervals h and the trolley's
/// velocity on each (m − 1, filled here from the times t and the positions xi),
/// the kept samples (keep, may be null: all), and which nuisance parameters the
/// options leave to estimate.
template <typename Scalar>
class FitWindow {
 public:
  using Real = IdentifyReal<Scalar>;

  /// The covariance of all parameters, σ² (JᵀJ)⁻¹ from the column-equilibrated
  /// normal matrix (the parameters have different units: rank deficiency shows
  /// as a tiny pivot); false when it is (numerically) singular.
  template <typename Mat>
  static bool covariance(const Mat& normal, Real s2, Mat& cov) noexcept {
    using std::sqrt;
    using Vec = Eigen::Matrix<Real, Eigen::Dynamic, 1, 0, Mat::MaxRowsAtCompileTime, 1>;
    const auto p = normal.rows();
    Vec scale(p);
    for (Eigen::Index i = 0; i < p; ++i) scale(i) = normal(i, i) > Real(0) ? Real(1) / sqrt(normal(i, i)) : Real(0);
    const Mat scaled = scale.asDiagonal() * normal * scale.asDiagonal();
    const Eigen::SelfAdjointEigenSolver<Mat> eig(scaled);
    const Real smallest = eig.eigenvalues().minCoeff(), largest = eig.eigenvalues().maxCoeff();
    if (eig.info() != Eigen::Success || !(scale.minCoeff() > Real(0)) || !(smallest > Real(1e-14) * largest))
      return false;
    cov = scale.asDiagonal() * eig.eigenvectors() * eig.eigenvalues().cwiseInverse().asDiagonal() *
          eig.eigenvectors().transpose() * scale.asDiagonal() * s2;
    return true;
  }

  bool damping_known() const noexcept { return zeta_held_.has_value(); }

 protected:
  FitWindow(const Scalar* t, const Scalar* y, const Scalar* xi, std::size_t m, Real* h, Real* velocity,
            const unsigned char* keep, const IdentifyOptions<Scalar>& o) noexcept
      : y_(y), m_(m), h_(h), velocity_(velocity), keep_(keep) {
    using std::abs;
    fit_scale_ = !o.scale_known;
    fit_state_ = o.initial_state != InitialState::rest;  // detect: ModeIdentifier fits both
    fit_offset_ = !o.offset_known;
    if (o.known_damping) zeta_held_ = Real(*o.known_damping);
    initial_velocity_ = Real(o.initial_trolley_velocity);
    for (std::size_t k = 0; k + 1 < m; ++k) {
      h_[k] = Real(t[k + 1]) - Real(t[k]);
      velocity_[k] = (Real(xi[k + 1]) - Real(xi[k])) / h_[k];
    }
    const Real largest_time = m > 0 ? std::max(abs(Real(t[0])), abs(Real(t[m - 1]))) : Real(0);
    span_ = m > 0 ? Real(t[m - 1]) - Real(t[0]) : Real(0);
    // Sample times are known to their rounding: intervals that differ by less are the same.
    same_ = Real(4) * std::numeric_limits<Scalar>::epsilon() * largest_time;
  }

  /// The normal matrix of the non-linear parameters for variable projection
  /// (Kaufman's Gauss–Newton step): the Schur complement of the full normal
  /// matrix's first n rows and columns, with the q × q linear block
  /// column-equilibrated. `normal` holds the first n × n block on entry.
  template <typename LinMat, typename LinVec, typename Full, typename Normal>
  static void reduce_to_nonlinear(const Full& n_full, int n, int q, Normal& normal) noexcept {
    using std::sqrt;
    LinMat b = n_full.bottomRightCorner(q, q);
    LinVec scale(q);
    for (int i = 0; i < q; ++i) scale(i) = b(i, i) > Real(0) ? Real(1) / sqrt(b(i, i)) : Real(0);
    b = scale.asDiagonal() * b * scale.asDiagonal();
    const Eigen::LDLT<LinMat> ldlt(b);
    for (int j = 0; j < n; ++j) {
      const LinVec cj = scale.cwiseProduct(n_full.block(n, j, q, 1));
      const LinVec sj = ldlt.solve(cj);
      for (int l = 0; l < n; ++l) normal(j, l) -= scale.cwiseProduct(n_full.block(n, l, q, 1)).dot(sj);
    }
  }

  /// A free response that grows (ζ < 0) by more than e^max_growth over the
  /// window is outside the domain (beyond, the sums lose every digit to cancellation).
  static constexpr Real max_growth = Real(9.2);  ///< e^9.2 ≈ 1e4

  const Scalar* y_;
  std::size_t m_;
  Real* h_;
  Real* velocity_;
  const unsigned char* keep_;
  bool fit_scale_ = false, fit_state_ = false, fit_offset_ = false;
  std::optional<Real> zeta_held_;
  Real initial_velocity_ = 0, same_ = 0, span_ = 0;
};

}  // namespace detail
}  // namespace swayless
