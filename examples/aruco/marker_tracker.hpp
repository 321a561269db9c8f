#pragma once
/// @file aruco/marker_tracker.hpp
/// Camera frame → marker position in mm relative to the trolley (the first arrow
/// of the data flow camera → tracker → shaper → stepper). OpenCV 4.6 contrib cv::aruco (the pre-4.7 API:
/// getPredefinedDictionary, detectMarkers, estimatePoseSingleMarkers).
///
/// Detection finds the marker and its four sub-pixel refined corners; their
/// diagonals intersect at a first centre. The corners are pixel-locked: their error
/// depends on where the edges sit relative to the pixel grid (≈ 0.19 px peak to peak
/// over one pixel of phase on clean frames), and under the rig's ±11 px swing that
/// error correlates with the swing and biases ω̂. The refinement stage
/// (Refinement::ecc_translation, the default) therefore aligns the whole marker region
/// against a reference patch, the first detected frame's, with every pixel of it
/// (MarkerRefiner below): a translation plus a gain and an offset (so brightness and
/// contrast changes do not matter, as in ECC), Gauss–Newton on both images seen
/// through the same Gaussian, which interpolates the frame at sub-pixel shifts without
/// an interpolation kernel's own locking; what locking remains is the aliasing already
/// in the sampled frames (≈ 0.016 px peak to peak on sharp, area-sampled edges at
/// σ = 1.1 px; docs/camera.md). While the refinement converges, the next frame starts
/// from it (no detection; a detection in a window around the marker verifies it every
/// detect_every frames); when it does not, the frame falls back to detection.
///
/// The centre (lens distortion removed by cv::undistortPoints when the camera has
/// some) becomes millimetres either with the pinhole model at the
/// known marker-plane depth (PositionMethod::pinhole, pinhole.hpp, the default:
/// one scalar per frame and the depth is fixed by the rig) or from a full pose
/// estimate with the marker's side length (PositionMethod::pose: X = t_x of
/// estimatePoseSingleMarkers, noisier along X for a small marker because the
/// depth is estimated too, but needs no depth measurement).
///
/// Construction validates and throws std::invalid_argument naming the value;
/// track() is noexcept and returns a status: a frame without the marker is
/// TrackStatus::not_detected, a frame of the wrong type or size is
/// wrong_image_type / wrong_image_size (describe_image_problem() gives the words).
/// OpenCV allocates inside detectMarkers; the tracker reuses its buffers, and the
/// refinement allocates only when it takes a reference.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <opencv2/aruco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <stdexcept>
#include <string>
#include <swayless/common/validate.hpp>
#include <vector>

#include "aruco/pinhole.hpp"

namespace swayless::aruco {

enum class PositionMethod {
  pinhole,  ///< X = (u − c_x)·Z/f_x at the configured depth
  pose,     ///< X = t_x of the marker pose (needs marker_side_mm)
};

/// How the centre of a detected marker is measured.
enum class Refinement {
  none,             ///< the diagonals of the four refined corners (pixel-locked)
  ecc_translation,  ///< + alignment of the marker region against the reference patch
};

/// What the refinement did in one frame.
enum class RefineStatus {
  off,            ///< Refinement::none, or the marker was not detected
  reference,      ///< this frame became the reference: the centre is its corners'
  converged,      ///< the centre is the aligned one
  not_converged,  ///< no convergence (or a poor match): the centre is the corners'
};

inline const char* to_string(RefineStatus s) noexcept {
  switch (s) {
    case RefineStatus::off: return "off";
    case RefineStatus::reference: return "reference frame";
    case RefineStatus::converged: return "converged";
    case RefineStatus::not_converged: return "not converged (corner centre used)";
  }
  return "unknown";
}

enum class TrackStatus {
  detected,          ///< the marker was found; the observation is valid
  not_detected,      ///< no (matching) marker in the frame
  empty_image,       ///< the frame has no pixels
  wrong_image_type,  ///< not 8-bit single-channel (CV_8UC1)
  wrong_image_size,  ///< not the size the intrinsics belong to
  detector_error,    ///< OpenCV threw (reported, never propagated)
};

inline const char* to_string(TrackStatus s) noexcept {
  switch (s) {
    case TrackStatus::detected: return "detected";
    case TrackStatus::not_detected: return "marker not detected";
    case TrackStatus::empty_image: return "empty image";
    case TrackStatus::wrong_image_type: return "wrong image type (need 8-bit single-channel CV_8UC1)";
    case TrackStatus::wrong_image_size: return "wrong image size (not the size of the intrinsics)";
    case TrackStatus::detector_error: return "OpenCV error in the detector";
  }
  return "unknown";
}

struct TrackerConfig {
  CameraIntrinsics camera;
  MarkerPlane plane;
  /// A cv::aruco::PREDEFINED_DICTIONARY_NAME; the paper's 6×6 markers.
  int dictionary = cv::aruco::DICT_6X6_50;
  int marker_id = -1;          ///< the payload's marker; −1 accepts the first detected
  double marker_side_mm = 50;  ///< black square's side (pose method; sanity of the pinhole one)
  PositionMethod method = PositionMethod::pinhole;
  int corner_refine_window = 5;  ///< half-size (px) of the cornerSubPix window (OpenCV's default)
  bool check_size = true;        ///< reject frames whose size differs from camera.width × height
  Refinement refinement = Refinement::ecc_translation;
  double refine_margin_bits = 1;        ///< the aligned region: the marker plus this many bits of its quiet zone
  double refine_smoothing_px = 1.1;     ///< σ of the Gaussian both images are sampled through
  int refine_max_iterations = 10;       ///< Gauss–Newton iterations per frame
  double refine_tolerance_px = 5e-3;    ///< converged when a step is below this (what remains is ≈ its square)
  double refine_min_correlation = 0.9;  ///< normalized correlation with the reference; below: fall back
  int detect_every = 30;  ///< while the refinement tracks: verify by a detection every this many frames (1: always)
};

/// One frame's result. Fields other than status are meaningful only if detected().
struct MarkerObservation {
  TrackStatus status = TrackStatus::not_detected;
  int id = -1;
  double u = 0, v = 0;     ///< marker centre, px
  double camera_x_mm = 0;  ///< X in the camera frame
  double relative_mm = 0;  ///< axis_sign·(X − rest_offset): the swing reading
  double depth_mm = 0;     ///< Z used (configured, or estimated by the pose method)
  double side_px = 0;      ///< mean side length of the detected square, px
  double image_u = 0,
         image_v = 0;  ///< the centre as measured in the frame (distorted if the lens is); u, v: undistorted
  std::array<cv::Point2f, 4> corners{};  ///< the detection's (or, between detections, the reference's moved along)
  RefineStatus refine = RefineStatus::off;
  double correlation = 0;     ///< normalized correlation of the aligned region with the reference
  int iterations = 0;         ///< Gauss–Newton iterations this frame
  bool detector_ran = false;  ///< detectMarkers ran this frame
  bool detected() const noexcept { return status == TrackStatus::detected; }
};

/// Why a frame is unusable ("" if it is fine). Allocates: for logs and setup checks.
inline std::string describe_image_problem(const cv::Mat& image, const CameraIntrinsics& camera,
                                          bool check_size = true) {
  if (image.empty()) return "empty image";
  if (image.type() != CV_8UC1)
    return "expected an 8-bit single-channel image (CV_8UC1, e.g. RealSense Y8), got " + cv::typeToString(image.type());
  if (check_size && (image.cols != camera.width || image.rows != camera.height))
    return "expected a " + std::to_string(camera.width) + "x" + std::to_string(camera.height) +
           " image (the intrinsics' size), got " + std::to_string(image.cols) + "x" + std::to_string(image.rows);
  return {};
}

/// @throws std::invalid_argument with describe_image_problem()'s words if the frame is unusable.
inline void require_usable_image(const cv::Mat& image, const CameraIntrinsics& camera, bool check_size = true) {
  const std::string problem = describe_image_problem(image, camera, check_size);
  if (!problem.empty()) throw std::invalid_argument("MarkerTracker: " + problem);
}

/// Sub-pixel translation of a marker region against a reference patch, with every
/// pixel of the region: minimizes Σ (I_σ(x + p) − α T_σ(x) − β)² over the shift p,
/// a gain α and an offset β (ECC's invariance to brightness and contrast), where
/// I_σ, T_σ are the frame and the reference frame seen through a Gaussian of σ px.
/// I_σ(s) = Σ_k I(k) G_σ(s − k) is evaluated at any sub-pixel s by a separable
/// 10-tap filter whose taps are the Gaussian sampled at the fractional shift (the
/// larger σ, the less of the frames' own aliasing passes: measured 0.026 px of pixel
/// locking at σ = 0.8, 0.016 px at 1.1). Inverse-compositional Gauss–Newton: the
/// Jacobian [T_σ, ∂T_σ/∂x, ∂T_σ/∂y, 1] and its normal matrix are computed once
/// with the reference; an iteration filters the region once and solves a 4×4.
/// align() is noexcept and allocation-free.
class MarkerRefiner {
 public:
  static constexpr int taps = 10;            ///< filter taps m = −4 … 5 around the integer part
  static constexpr int lead = taps / 2 - 1;  ///< taps before the integer part
  static constexpr int lanes = 8;            ///< the region's width is a multiple of this (vectorized loops)

  struct Result {
    bool converged = false;
    double dx = 0, dy = 0;  ///< shift of the frame relative to the reference, px
    double correlation = 0;
    double gain = 0;
    int iterations = 0;
  };

  /// Take the reference: the region of `reference` around pixel (bx, by), 2·half + 1
  /// rows by the nearest multiple of 8 columns (at most 2·half + 1), seen through the
  /// Gaussian. Allocates.
  /// @return false if the region (with the filter's reach) leaves the image.
  bool set_reference(const cv::Mat& reference, int bx, int by, int half, double sigma) {
    valid_ = false;
    sigma_ = sigma;
    bx_ = bx;
    by_ = by;
    rows_n_ = 2 * half + 1;
    cols_n_ = std::max(lanes, (2 * half + 1) / lanes * lanes);
    left_ = cols_n_ / 2;
    top_ = half;
    if (!inside(reference, bx, by)) return false;
    const std::size_t N = static_cast<std::size_t>(rows_n_) * cols_n_;
    t_.assign(N, 0);
    tx_.assign(N, 0);
    ty_.assign(N, 0);
    rows_.assign(static_cast<std::size_t>(rows_n_ + taps) * cols_n_, 0);
    window_.create(rows_n_ + taps, cols_n_ + taps, CV_32F);
    float g[taps], dg[taps];
    kernel(0.0, g, dg);
    load_window(reference, bx, by);
    // Horizontal pass with G and G' over the rows the vertical pass needs.
    std::vector<float> hg(rows_.size()), hd(rows_.size());
    for (int r = 0; r < rows_n_ + taps; ++r) {
      const float* row = window_.ptr<float>(r);
      for (int c = 0; c < cols_n_; ++c) {
        float sg = 0, sd = 0;
        for (int m = 0; m < taps; ++m) sg += g[m] * row[c + m], sd += dg[m] * row[c + m];
        hg[static_cast<std::size_t>(r) * cols_n_ + c] = sg;
        hd[static_cast<std::size_t>(r) * cols_n_ + c] = sd;
      }
    }
    for (int r = 0; r < rows_n_; ++r)
      for (int c = 0; c < cols_n_; ++c) {
        float st = 0, sx = 0, sy = 0;
        for (int m = 0; m < taps; ++m) {
          const std::size_t k = static_cast<std::size_t>(r + m) * cols_n_ + c;
          st += g[m] * hg[k];
          sx += g[m] * hd[k];
          sy += dg[m] * hg[k];
        }
        const std::size_t k = static_cast<std::size_t>(r) * cols_n_ + c;
        t_[k] = st, tx_[k] = sx, ty_[k] = sy;
      }
    // Normal matrix of J = [T, Tx, Ty, 1], inverted once.
    cv::Matx44d H = cv::Matx44d::zeros();
    for (std::size_t k = 0; k < N; ++k) {
      const double j[4] = {t_[k], tx_[k], ty_[k], 1.0};
      for (int i = 0; i < 4; ++i)
        for (int l = 0; l < 4; ++l) H(i, l) += j[i] * j[l];
    }
    bool ok = false;
    h_inv_ = H.inv(cv::DECOMP_CHOLESKY, &ok);
    double mean = 0, var = 0;
    for (float v : t_) mean += v;
    mean /= static_cast<double>(N);
    for (float v : t_) var += (v - mean) * (v - mean);
    t_mean_ = mean;
    t_ss_ = var;
    valid_ = ok && var > 0;
    return valid_;
  }

  /// Align `frame` starting from the shift (dx0, dy0).
  Result align(const cv::Mat& frame, double dx0, double dy0, int max_iterations, double tolerance,
               double min_correlation) noexcept {
    Result r;
    r.dx = dx0;
    r.dy = dy0;
    if (!valid_) return r;
    int loaded_x = std::numeric_limits<int>::min(), loaded_y = 0;
    for (int it = 0; it < max_iterations; ++it) {
      r.iterations = it + 1;
      if (!std::isfinite(r.dx) || !std::isfinite(r.dy) || std::abs(r.dx) > 1e4 || std::abs(r.dy) > 1e4) return r;
      const double fx = std::floor(r.dx), fy = std::floor(r.dy);
      const int ix = bx_ + static_cast<int>(fx), iy = by_ + static_cast<int>(fy);
      if (!inside(frame, ix, iy)) return r;
      if (ix != loaded_x || iy != loaded_y) {
        load_window(frame, ix, iy);
        loaded_x = ix, loaded_y = iy;
      }
      float gx[taps], gy[taps], unused[taps];
      kernel(r.dx - fx, gx, unused);
      kernel(r.dy - fy, gy, unused);
      // Horizontal pass, blocks of `lanes` columns (fixed-size loops the compiler vectorizes).
      for (int row = 0; row < rows_n_ + taps; ++row) {
        const float* src = window_.ptr<float>(row);
        float* dst = &rows_[static_cast<std::size_t>(row) * cols_n_];
        for (int c = 0; c < cols_n_; c += lanes) {
          float acc[lanes] = {};
          for (int m = 0; m < taps; ++m)
            for (int j = 0; j < lanes; ++j) acc[j] += gx[m] * src[c + j + m];
          for (int j = 0; j < lanes; ++j) dst[c + j] = acc[j];
        }
      }
      // Vertical pass and the sums J^T I, Σ I, Σ I².
      float s0[lanes] = {}, s1[lanes] = {}, s2[lanes] = {}, s3[lanes] = {}, s4[lanes] = {};
      for (int row = 0; row < rows_n_; ++row) {
        const std::size_t base = static_cast<std::size_t>(row) * cols_n_;
        for (int c = 0; c < cols_n_; c += lanes) {
          float acc[lanes] = {};
          for (int m = 0; m < taps; ++m) {
            const float* src = &rows_[static_cast<std::size_t>(row + m) * cols_n_ + c];
            for (int j = 0; j < lanes; ++j) acc[j] += gy[m] * src[j];
          }
          const float *t = &t_[base + c], *tx = &tx_[base + c], *ty = &ty_[base + c];
          for (int j = 0; j < lanes; ++j) {
            s0[j] += t[j] * acc[j];
            s1[j] += tx[j] * acc[j];
            s2[j] += ty[j] * acc[j];
            s3[j] += acc[j];
            s4[j] += acc[j] * acc[j];
          }
        }
      }
      double g0 = 0, g1 = 0, g2 = 0, g3 = 0, ss = 0;
      for (int j = 0; j < lanes; ++j) g0 += s0[j], g1 += s1[j], g2 += s2[j], g3 += s3[j], ss += s4[j];
      const cv::Vec4d q = h_inv_ * cv::Vec4d(g0, g1, g2, g3);
      const double N = static_cast<double>(rows_n_) * cols_n_;
      const double cov = g0 - t_mean_ * g3, var = ss - g3 * g3 / N;
      r.correlation = var > 0 ? cov / std::sqrt(var * t_ss_) : 0;
      r.gain = q[0];
      if (!(q[0] > 0.2 && q[0] < 5)) return r;
      const double sx = q[1] / q[0], sy = q[2] / q[0];
      r.dx -= sx;
      r.dy -= sy;
      if (std::abs(sx) > rows_n_ || std::abs(sy) > rows_n_) return r;
      if (std::hypot(sx, sy) < tolerance) {
        r.converged = r.correlation >= min_correlation;
        return r;
      }
    }
    return r;
  }

  bool valid() const noexcept { return valid_; }

 private:
  // Taps m = −4 … 5: G(f − m) normalized, and dG/ds at s = f − m (for the template's gradient).
  void kernel(double f, float* g, float* dg) const noexcept {
    double w[taps], d[taps], sum = 0;
    for (int m = 0; m < taps; ++m) {
      const double s = f - (m - lead);
      w[m] = std::exp(-0.5 * s * s / (sigma_ * sigma_));
      d[m] = -s / (sigma_ * sigma_) * w[m];
      sum += w[m];
    }
    for (int m = 0; m < taps; ++m) g[m] = static_cast<float>(w[m] / sum), dg[m] = static_cast<float>(d[m] / sum);
  }

  // The frame's pixels the filters of a region based at (bx, by) read, as floats.
  void load_window(const cv::Mat& img, int bx, int by) noexcept {
    img(cv::Rect(bx - left_ - lead, by - top_ - lead, cols_n_ + taps, rows_n_ + taps)).convertTo(window_, CV_32F);
  }

  bool inside(const cv::Mat& img, int bx, int by) const noexcept {
    return bx - left_ - lead >= 0 && by - top_ - lead >= 0 && bx - left_ - lead + cols_n_ + taps <= img.cols &&
           by - top_ - lead + rows_n_ + taps <= img.rows;
  }

  bool valid_ = false;
  double sigma_ = 1.1;
  int bx_ = 0, by_ = 0, rows_n_ = 0, cols_n_ = 0, left_ = 0, top_ = 0;
  std::vector<float> t_, tx_, ty_, rows_;
  cv::Mat window_;
  cv::Matx44d h_inv_;
  double t_mean_ = 0, t_ss_ = 0;
};

class MarkerTracker {
 public:
  /// @throws std::invalid_argument naming the bad value.
  explicit MarkerTracker(const TrackerConfig& config) : config_(validated(config)) {
    dictionary_ = cv::aruco::getPredefinedDictionary(config_.dictionary);
    params_ = cv::aruco::DetectorParameters::create();
    params_->cornerRefinementMethod = cv::aruco::CORNER_REFINE_SUBPIX;
    params_->cornerRefinementWinSize = config_.corner_refine_window;
    params_->cornerRefinementMaxIterations = 50;
    params_->cornerRefinementMinAccuracy = 0.01;
    camera_matrix_ = (cv::Mat_<double>(3, 3) << config_.camera.fx, 0, config_.camera.cx, 0, config_.camera.fy,
                      config_.camera.cy, 0, 0, 1);
    const LensDistortion& d = config_.camera.distortion;
    dist_coeffs_ = (cv::Mat_<double>(1, 5) << d.k1, d.k2, d.p1, d.p2, d.k3);
    point_in_.create(1, 1, CV_64FC2);
    point_out_.create(1, 1, CV_64FC2);
  }

  /// Find the marker in one frame. noexcept: every failure is a status.
  MarkerObservation track(const cv::Mat& gray) noexcept {
    MarkerObservation obs;
    if (gray.empty()) return status(obs, TrackStatus::empty_image);
    if (gray.type() != CV_8UC1) return status(obs, TrackStatus::wrong_image_type);
    if (config_.check_size && (gray.cols != config_.camera.width || gray.rows != config_.camera.height))
      return status(obs, TrackStatus::wrong_image_size);
    try {
      const bool refining = config_.refinement == Refinement::ecc_translation;
      // 1. Tracking: align from the last shift (plus the last step), no detection.
      if (refining && tracking_ && refiner_.valid()) {
        const MarkerRefiner::Result r = refiner_.align(gray, dx_ + vx_, dy_ + vy_, config_.refine_max_iterations,
                                                       config_.refine_tolerance_px, config_.refine_min_correlation);
        if (r.converged) {
          ++since_detection_;
          if (since_detection_ >= config_.detect_every) {
            since_detection_ = 0;
            obs.detector_ran = true;
            const int found = detect(gray, ref_u_ + r.dx, ref_v_ + r.dy);
            // Another marker, or one more than a pixel away: re-acquire from the detection.
            if (found >= 0 && (std::abs(centre_.x - (ref_u_ + r.dx)) > 1 || std::abs(centre_.y - (ref_v_ + r.dy)) > 1))
              return from_detection(gray, obs, found);
          }
          return from_refinement(obs, r);
        }
        tracking_ = false;
      }
      // 2. Detection (around the last position first, then the whole frame).
      obs.detector_ran = true;
      since_detection_ = 0;
      const int found = have_position_ ? detect(gray, last_u_, last_v_) : detect(gray);
      if (found < 0) {
        tracking_ = false;
        return status(obs, TrackStatus::not_detected);
      }
      return from_detection(gray, obs, found);
    } catch (...) {
      tracking_ = false;
      return status(obs, TrackStatus::detector_error);
    }
  }

  /// Forget the reference patch and the track (e.g. a new marker, or a new scene).
  void reset() noexcept {
    tracking_ = have_position_ = have_reference_ = false;
    dx_ = dy_ = vx_ = vy_ = 0;
    since_detection_ = 0;
  }

  const TrackerConfig& config() const noexcept { return config_; }

  /// Intersection of the diagonals 0–2 and 1–3 (the projected centre of the
  /// square, exact under perspective; the corner mean is not).
  static cv::Point2d diagonal_intersection(const std::vector<cv::Point2f>& c) noexcept {
    const cv::Point2d p0(c[0]), p1(c[1]), p2(c[2]), p3(c[3]);
    const cv::Point2d d1 = p2 - p0, d2 = p3 - p1, w = p1 - p0;
    const double den = d1.x * d2.y - d1.y * d2.x;
    if (std::abs(den) < 1e-12) return (p0 + p1 + p2 + p3) * 0.25;
    const double s = (w.x * d2.y - w.y * d2.x) / den;
    return p0 + s * d1;
  }

 private:
  static MarkerObservation status(MarkerObservation o, TrackStatus s) noexcept {
    o.status = s;
    return o;
  }

  // detectMarkers in a window around (u, v) (falling back to the whole frame), or in
  // the whole frame; the picked marker's index in ids_ (corners in frame coordinates,
  // centre_ and side_ set), or −1.
  int detect(const cv::Mat& gray, double u, double v) {
    const double reach = 0.5 * (side_ > 0 ? side_ : 0.25 * gray.rows) * 1.9 + 12;
    const int x0 = std::max(0, static_cast<int>(u - reach)), x1 = std::min(gray.cols, static_cast<int>(u + reach) + 1);
    const int y0 = std::max(0, static_cast<int>(v - reach)), y1 = std::min(gray.rows, static_cast<int>(v + reach) + 1);
    if (x1 - x0 > 16 && y1 - y0 > 16) {
      const int found = detect_in(gray(cv::Rect(x0, y0, x1 - x0, y1 - y0)), cv::Point2f(float(x0), float(y0)));
      if (found >= 0) return found;
    }
    return detect(gray);
  }
  int detect(const cv::Mat& gray) { return detect_in(gray, cv::Point2f(0, 0)); }

  int detect_in(const cv::Mat& region, cv::Point2f offset) {
    corners_.clear();
    ids_.clear();
    cv::aruco::detectMarkers(region, dictionary_, corners_, ids_, params_);
    std::size_t pick = ids_.size();
    for (std::size_t i = 0; i < ids_.size(); ++i)
      if ((config_.marker_id < 0 || ids_[i] == config_.marker_id) && corners_[i].size() == 4) {
        pick = i;
        break;
      }
    if (pick == ids_.size()) return -1;
    for (cv::Point2f& p : corners_[pick]) p += offset;
    const std::vector<cv::Point2f>& c = corners_[pick];
    centre_ = diagonal_intersection(c);
    double side = 0;
    for (int k = 0; k < 4; ++k) side += std::hypot(c[(k + 1) % 4].x - c[k].x, c[(k + 1) % 4].y - c[k].y);
    side_ = side / 4;
    return static_cast<int>(pick);
  }

  MarkerObservation from_detection(const cv::Mat& gray, MarkerObservation& obs, int found) {
    const std::vector<cv::Point2f>& c = corners_[static_cast<std::size_t>(found)];
    for (int k = 0; k < 4; ++k) obs.corners[k] = c[k];
    obs.id = ids_[static_cast<std::size_t>(found)];
    obs.side_px = side_;
    obs.detector_ran = true;
    double u = centre_.x, v = centre_.y;
    if (config_.refinement == Refinement::ecc_translation) {
      const bool same = have_reference_ && obs.id == ref_id_ && std::abs(side_ / ref_side_ - 1) < 0.1;
      if (!same) {
        take_reference(gray, obs.id, c);
        obs.refine = have_reference_ ? RefineStatus::reference : RefineStatus::not_converged;
        tracking_ = have_reference_;
      } else {
        const MarkerRefiner::Result r = refiner_.align(gray, u - ref_u_, v - ref_v_, config_.refine_max_iterations,
                                                       config_.refine_tolerance_px, config_.refine_min_correlation);
        obs.correlation = r.correlation;
        obs.iterations = r.iterations;
        if (r.converged) {
          vx_ = vy_ = 0;
          dx_ = r.dx, dy_ = r.dy;
          u = ref_u_ + r.dx, v = ref_v_ + r.dy;
          obs.refine = RefineStatus::converged;
          tracking_ = true;
        } else {
          obs.refine = RefineStatus::not_converged;
          tracking_ = false;
        }
      }
    }
    return finish(obs, u, v, &c);
  }

  MarkerObservation from_refinement(MarkerObservation& obs, const MarkerRefiner::Result& r) {
    vx_ = r.dx - dx_, vy_ = r.dy - dy_;
    dx_ = r.dx, dy_ = r.dy;
    obs.id = ref_id_;
    obs.side_px = ref_side_;
    obs.refine = RefineStatus::converged;
    obs.correlation = r.correlation;
    obs.iterations = r.iterations;
    for (int k = 0; k < 4; ++k)
      obs.corners[k] = ref_corners_[k] + cv::Point2f(static_cast<float>(r.dx), static_cast<float>(r.dy));
    return finish(obs, ref_u_ + r.dx, ref_v_ + r.dy, nullptr);
  }

  void take_reference(const cv::Mat& gray, int id, const std::vector<cv::Point2f>& corners) {
    const double bit = side_ / (dictionary_->markerSize + 2);
    const int bx = static_cast<int>(std::lround(centre_.x)), by = static_cast<int>(std::lround(centre_.y));
    int half = static_cast<int>(std::lround(0.5 * side_ + config_.refine_margin_bits * bit));
    // A marker filling most of the frame's height: a smaller region (any part of the
    // marker aligns), leaving the filter's reach and 2 px of vertical motion.
    const int room = std::min(by, gray.rows - 1 - by) - MarkerRefiner::taps / 2 - 2;
    half = std::max(8, std::min(half, room));
    // The region is centred on the pixel nearest the detected centre; a shift d of
    // the frame against it puts the centre at the detected one + d.
    have_reference_ = refiner_.set_reference(gray, bx, by, half, config_.refine_smoothing_px);
    if (!have_reference_) return;
    ref_u_ = centre_.x;
    ref_v_ = centre_.y;
    ref_side_ = side_;
    ref_id_ = id;
    for (int k = 0; k < 4; ++k) ref_corners_[k] = corners[static_cast<std::size_t>(k)];
    dx_ = dy_ = vx_ = vy_ = 0;
  }

  // Centre (u, v) in the frame → undistorted → mm.
  MarkerObservation finish(MarkerObservation& obs, double u, double v, const std::vector<cv::Point2f>* corners) {
    obs.image_u = u;
    obs.image_v = v;
    last_u_ = u, last_v_ = v;
    have_position_ = true;
    if (!config_.camera.distortion.none()) {
      point_in_.at<cv::Vec2d>(0, 0) = cv::Vec2d(u, v);
      cv::undistortPoints(point_in_, point_out_, camera_matrix_, dist_coeffs_, cv::noArray(), camera_matrix_,
                          cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 1e-12));
      const cv::Vec2d p = point_out_.at<cv::Vec2d>(0, 0);
      u = p[0], v = p[1];
    }
    obs.u = u;
    obs.v = v;
    if (config_.method == PositionMethod::pinhole) {
      obs.depth_mm = config_.plane.depth_mm;
      obs.camera_x_mm = camera_x_mm(obs.u, config_.camera, config_.plane);
    } else {
      one_marker_.assign(1, corners ? *corners : std::vector<cv::Point2f>(obs.corners.begin(), obs.corners.end()));
      cv::aruco::estimatePoseSingleMarkers(one_marker_, static_cast<float>(config_.marker_side_mm), camera_matrix_,
                                           dist_coeffs_, rvecs_, tvecs_);
      if (tvecs_.empty()) return status(obs, TrackStatus::not_detected);
      obs.camera_x_mm = tvecs_[0][0];
      obs.depth_mm = tvecs_[0][2];
    }
    obs.relative_mm = config_.plane.axis_sign * (obs.camera_x_mm - config_.plane.rest_offset_mm);
    if (!std::isfinite(obs.relative_mm)) return status(obs, TrackStatus::not_detected);
    obs.status = TrackStatus::detected;
    return obs;
  }

  static TrackerConfig validated(const TrackerConfig& c) {
    constexpr const char* who = "MarkerTracker";
    c.camera.validate();
    c.plane.validate();
    validate::count_in_range(who, "dictionary (a cv::aruco::PREDEFINED_DICTIONARY_NAME)", c.dictionary,
                             cv::aruco::DICT_4X4_50, cv::aruco::DICT_ARUCO_ORIGINAL);
    validate::count_in_range(who, "marker_id (-1: any)", c.marker_id, -1, std::numeric_limits<int>::max());
    validate::positive(who, "marker_side_mm", c.marker_side_mm);
    validate::count_in_range(who, "corner_refine_window (px)", c.corner_refine_window, 1, 20);
    validate::count_in_range(who, "refine_max_iterations", c.refine_max_iterations, 1, 100);
    validate::count_in_range(who, "detect_every (frames)", c.detect_every, 1, std::numeric_limits<int>::max());
    if (!(c.refine_margin_bits >= 0 && c.refine_margin_bits <= 3))
      throw std::invalid_argument("MarkerTracker: refine_margin_bits must be in [0, 3], got " +
                                  std::to_string(c.refine_margin_bits));
    if (!(c.refine_smoothing_px >= 0.5 && c.refine_smoothing_px <= 1.2))
      throw std::invalid_argument("MarkerTracker: refine_smoothing_px must be in [0.5, 1.2] (10 taps), got " +
                                  std::to_string(c.refine_smoothing_px));
    validate::positive(who, "refine_tolerance_px", c.refine_tolerance_px);
    if (!(c.refine_min_correlation >= -1 && c.refine_min_correlation <= 1))
      throw std::invalid_argument("MarkerTracker: refine_min_correlation must be in [-1, 1], got " +
                                  std::to_string(c.refine_min_correlation));
    return c;
  }

  TrackerConfig config_;
  cv::Ptr<cv::aruco::Dictionary> dictionary_;
  cv::Ptr<cv::aruco::DetectorParameters> params_;
  cv::Mat camera_matrix_, dist_coeffs_, point_in_, point_out_;
  std::vector<std::vector<cv::Point2f>> corners_, one_marker_;
  std::vector<int> ids_;
  std::vector<cv::Vec3d> rvecs_, tvecs_;
  // detection
  cv::Point2d centre_;
  double side_ = 0;
  // refinement: the reference and the track
  MarkerRefiner refiner_;
  bool have_reference_ = false, tracking_ = false, have_position_ = false;
  double ref_u_ = 0, ref_v_ = 0, ref_side_ = 0;
  int ref_id_ = -1;
  std::array<cv::Point2f, 4> ref_corners_{};
  double dx_ = 0, dy_ = 0, vx_ = 0, vy_ = 0;  // last shift and its last step
  double last_u_ = 0, last_v_ = 0;
  int since_detection_ = 0;
};

}  // namespace swayless::aruco
