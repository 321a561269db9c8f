#pragma once
/// @file aruco/camera_sim.hpp
/// A second, independent renderer of the rig's camera frames, written apart from
/// MarkerTracker and from synthetic_frames.hpp (which the tracker's first tests were
/// tuned on): it shares no code with either, only the plain data of CameraIntrinsics.
///
/// Scene: OpenCV's own marker bitmap (cv::aruco::drawMarker) on a white card,
/// facing the camera at the marker-plane depth, its centre at camera-frame
/// X = rest_offset + r (r: the swing relative to the trolley), Y = 0, optionally
/// rolled in its plane by tilt_per_mm·r (the pendulum angle r/L). Optics and sensor:
///
///  1. perspective warp of the card onto a canvas `supersample` times finer than the
///     image: every canvas pixel's centre is mapped, through the lens distortion
///     inverted (Newton) and the inverse homography, to card texture coordinates, and
///     the texture is sampled bilinearly (in double precision). The texture has one texel per
///     canvas pixel (rounded), so a bilinear edge is a one-canvas-pixel ramp: the
///     canvas then holds the pixel-area integral of a sharp edge without a staircase;
///  2. exposure: the average of `exposure_samples` such canvases over the exposure
///     time (motion blur), each scaled by the light's flicker at its instant;
///  3. area downsampling (cv::resize INTER_AREA: the pixel's area integral);
///  4. natural vignetting cos⁴ of the ray angle (to the power vignetting_strength);
///  5. shot noise (Gaussian, variance = electrons) and read noise, 8-bit rounding.
///
/// Pixel-centre convention: pixel i's centre is at coordinate i. The true image
/// position of the marker centre (a point of the scene, distorted if the lens is)
/// is marker_centre_px().

#include <algorithm>
#include <cmath>
#include <opencv2/aruco.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "aruco/pinhole.hpp"

namespace swayless::aruco {

struct CameraSimConfig {
  CameraIntrinsics camera;  ///< intrinsics and lens distortion of the rendered image
  int dictionary = cv::aruco::DICT_6X6_50;
  int marker_id = 7;
  double marker_side_mm = 50;
  double card_margin = 0.25;  ///< white card border around the marker, in marker sides
  double depth_mm = 533;
  double rest_offset_mm = -55;  ///< camera-frame X of the marker centre at r = 0
  double row_offset_mm = 0;     ///< camera-frame Y of the marker centre
  double tilt_per_mm = 0;       ///< in-plane roll, rad per mm of r (1/L for a pendulum)
  // Photometry: irradiance in grey levels before vignetting, flicker and noise.
  double background = 45;          ///< behind the card
  double paper = 205;              ///< the card and the marker's white bits
  double ink = 28;                 ///< the marker's black bits
  double vignetting_strength = 0;  ///< 0: none; 1: cos⁴ of the ray angle
  double flicker_amplitude = 0;    ///< relative, e.g. 0.05
  double flicker_hz = 100;
  double flicker_phase = 0.3;   ///< rad
  double exposure_s = 0;        ///< 0: an instantaneous exposure
  int exposure_samples = 5;     ///< sub-frames averaged over the exposure
  double electrons_per_dn = 0;  ///< 0: no shot noise; else variance = signal·electrons_per_dn (in e⁻²)
  double read_noise_dn = 0;     ///< Gaussian read noise, grey levels
  int supersample = 4;
};

/// The "camera-like" frames: vignetting, tilt with the swing (L = 530 mm),
/// 1 ms exposure, shot noise (20 e⁻/DN: ≈ 3.2 DN at the white card) and 1.5 DN read
/// noise, 5 % flicker at 100 Hz.
inline CameraSimConfig camera_like(CameraSimConfig c = {}) {
  c.vignetting_strength = 1;
  c.tilt_per_mm = 1.0 / 530;
  c.exposure_s = 1e-3;
  c.electrons_per_dn = 20;
  c.read_noise_dn = 1.5;
  c.flicker_amplitude = 0.05;
  return c;
}

class CameraSimulator {
 public:
  /// @throws std::invalid_argument naming the bad value.
  explicit CameraSimulator(const CameraSimConfig& config, unsigned seed = 1) : c_(config), rng_(seed) {
    c_.camera.validate();
    auto bad = [](const std::string& what, double v) {
      throw std::invalid_argument("CameraSimulator: " + what + ", got " + std::to_string(v));
    };
    if (!(c_.marker_side_mm > 0)) bad("marker_side_mm must be positive", c_.marker_side_mm);
    if (!(c_.depth_mm > 0)) bad("depth_mm must be positive", c_.depth_mm);
    if (!(c_.card_margin >= 0)) bad("card_margin must be >= 0", c_.card_margin);
    if (c_.supersample < 1 || c_.supersample > 8) bad("supersample must be in [1, 8]", c_.supersample);
    if (c_.exposure_samples < 1) bad("exposure_samples must be >= 1", c_.exposure_samples);
    if (!(c_.exposure_s >= 0)) bad("exposure_s must be >= 0", c_.exposure_s);
    if (!(c_.electrons_per_dn >= 0) || !(c_.read_noise_dn >= 0)) bad("noise parameters must be >= 0", 0);
    const cv::Ptr<cv::aruco::Dictionary> dict = cv::aruco::getPredefinedDictionary(c_.dictionary);
    const int cells = dict->markerSize + 2;
    const double ss = c_.supersample;
    // Texels per bit: one texel per canvas pixel at the card's scale.
    const double canvas_px_per_bit = ss * c_.camera.fx * c_.marker_side_mm / c_.depth_mm / cells;
    const int texels_per_bit = std::max(2, static_cast<int>(std::lround(canvas_px_per_bit)));
    const int m = cells * texels_per_bit;
    cv::Mat marker;
    cv::aruco::drawMarker(dict, c_.marker_id, m, marker, 1);
    const int pad = static_cast<int>(std::lround(c_.card_margin * m));
    cv::Mat card8(m + 2 * pad, m + 2 * pad, CV_8UC1, cv::Scalar(255));
    marker.copyTo(card8(cv::Rect(pad, pad, m, m)));
    card8.convertTo(card_, CV_32F, (c_.paper - c_.ink) / 255.0, c_.ink);
    mm_per_texel_ = c_.marker_side_mm / m;
    card_centre_texel_ = (card_.cols - 1) / 2.0;
    const int W = c_.camera.width * c_.supersample, H = c_.camera.height * c_.supersample;
    // Undistorted image coordinates of every canvas pixel's centre (the lens, inverted once).
    undist_u_.create(H, W, CV_64F);
    undist_v_.create(H, W, CV_64F);
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        double u = (x + 0.5) / ss - 0.5, v = (y + 0.5) / ss - 0.5;
        undistort_pixel(u, v);
        undist_u_.at<double>(y, x) = u;
        undist_v_.at<double>(y, x) = v;
      }
    vignette_.create(c_.camera.height, c_.camera.width, CV_32F);
    for (int y = 0; y < c_.camera.height; ++y)
      for (int x = 0; x < c_.camera.width; ++x) {
        double u = x, v = y;
        undistort_pixel(u, v);
        const double a = (u - c_.camera.cx) / c_.camera.fx, b = (v - c_.camera.cy) / c_.camera.fy;
        vignette_.at<float>(y, x) = static_cast<float>(std::pow(1 + a * a + b * b, -2 * c_.vignetting_strength));
      }
  }

  /// Camera-frame position (mm) → ideal (undistorted) pixel.
  cv::Point2d project(double X, double Y) const noexcept {
    return {c_.camera.cx + c_.camera.fx * X / c_.depth_mm, c_.camera.cy + c_.camera.fy * Y / c_.depth_mm};
  }

  /// Apply the lens distortion to an undistorted pixel (OpenCV's model).
  cv::Point2d distort(cv::Point2d p) const noexcept {
    const LensDistortion& d = c_.camera.distortion;
    const double x = (p.x - c_.camera.cx) / c_.camera.fx, y = (p.y - c_.camera.cy) / c_.camera.fy;
    const double r2 = x * x + y * y;
    const double radial = 1 + r2 * (d.k1 + r2 * (d.k2 + r2 * d.k3));
    const double xd = x * radial + 2 * d.p1 * x * y + d.p2 * (r2 + 2 * x * x);
    const double yd = y * radial + d.p1 * (r2 + 2 * y * y) + 2 * d.p2 * x * y;
    return {c_.camera.cx + c_.camera.fx * xd, c_.camera.cy + c_.camera.fy * yd};
  }

  /// Where the marker centre is imaged (distorted pixel coordinates) at swing r.
  cv::Point2d marker_centre_px(double relative_mm) const noexcept {
    return distort(project(c_.rest_offset_mm + relative_mm, c_.row_offset_mm));
  }

  /// One frame at time t (mid-exposure); r(τ) is the swing (mm) at time τ.
  template <class Swing>
  cv::Mat render(double t, Swing&& relative_mm_at) {
    const int ss = c_.supersample;
    const int W = c_.camera.width * ss, H = c_.camera.height * ss;
    const int n = c_.exposure_s > 0 ? c_.exposure_samples : 1;
    double mean_light = 0;
    for (int k = 0; k < n; ++k) mean_light += light_at(sub_time(t, k, n)) / n;
    // Outside the card every sub-frame is the background: the canvas starts as its
    // exposure, and each sub-frame adds its card's difference inside its box only.
    canvas_.create(H, W, CV_32F);
    canvas_.setTo(cv::Scalar(c_.background * mean_light));
    for (int k = 0; k < n; ++k) {
      const double tau = sub_time(t, k, n);
      const cv::Rect box = warp_card(relative_mm_at(tau));
      if (box.empty()) continue;
      cv::Mat dst = canvas_(box);
      const double w = light_at(tau) / n;
      cv::scaleAdd(sub_(box), w, dst, dst);
      dst -= cv::Scalar(w * c_.background);
    }
    cv::resize(canvas_, image_, cv::Size(c_.camera.width, c_.camera.height), 0, 0, cv::INTER_AREA);
    image_ = image_.mul(vignette_);
    cv::Mat out(image_.size(), CV_8UC1);
    std::normal_distribution<double> unit(0.0, 1.0);
    for (int y = 0; y < image_.rows; ++y)
      for (int x = 0; x < image_.cols; ++x) {
        double dn = image_.at<float>(y, x);
        // shot noise (variance: the signal in electrons, in DN²) and read noise, one Gaussian
        const double var = (c_.electrons_per_dn > 0 ? std::max(dn, 0.0) / c_.electrons_per_dn : 0.0) +
                           c_.read_noise_dn * c_.read_noise_dn;
        if (var > 0) dn += std::sqrt(var) * unit(rng_);
        out.at<unsigned char>(y, x) = static_cast<unsigned char>(std::clamp(std::lround(dn), 0L, 255L));
      }
    return out;
  }

  /// A still frame (no motion, no flicker phase change) at swing r.
  cv::Mat render_at(double relative_mm) {
    return render(0.0, [relative_mm](double) { return relative_mm; });
  }

  const CameraSimConfig& config() const noexcept { return c_; }

 private:
  // Undistorted pixel of a distorted one: Newton on the distortion model, to 1e-12 px.
  void undistort_pixel(double& u, double& v) const {
    const LensDistortion& d = c_.camera.distortion;
    if (d.none()) return;
    const double xd = (u - c_.camera.cx) / c_.camera.fx, yd = (v - c_.camera.cy) / c_.camera.fy;
    double x = xd, y = yd;
    for (int it = 0; it < 50; ++it) {
      const double r2 = x * x + y * y;
      const double radial = 1 + r2 * (d.k1 + r2 * (d.k2 + r2 * d.k3));
      const double dr = 2 * (d.k1 + r2 * (2 * d.k2 + 3 * r2 * d.k3));  // d radial / d(r²) · 2
      const double fx = x * radial + 2 * d.p1 * x * y + d.p2 * (r2 + 2 * x * x) - xd;
      const double fy = y * radial + d.p1 * (r2 + 2 * y * y) + 2 * d.p2 * x * y - yd;
      const double a = radial + x * x * dr + 2 * d.p1 * y + 6 * d.p2 * x;
      const double b = x * y * dr + 2 * d.p1 * x + 2 * d.p2 * y;
      const double c = x * y * dr + 2 * d.p1 * x + 2 * d.p2 * y;
      const double e = radial + y * y * dr + 6 * d.p1 * y + 2 * d.p2 * x;
      const double det = a * e - b * c;
      const double sx = (e * fx - b * fy) / det, sy = (a * fy - c * fx) / det;
      x -= sx;
      y -= sy;
      if (std::abs(sx) + std::abs(sy) < 1e-15) break;
    }
    u = c_.camera.cx + c_.camera.fx * x;
    v = c_.camera.cy + c_.camera.fy * y;
  }

  double sub_time(double t, int k, int n) const noexcept {
    return n == 1 ? t : t + c_.exposure_s * ((k + 0.5) / n - 0.5);
  }
  double light_at(double tau) const noexcept {
    return 1 + c_.flicker_amplitude * std::sin(2 * M_PI * c_.flicker_hz * tau + c_.flicker_phase);
  }

  // The card at swing r onto sub_ (canvas size), inside the returned box of the
  // canvas (background there outside the card); sub_ is not written outside it.
  cv::Rect warp_card(double r) {
    const int ss = c_.supersample;
    const int W = c_.camera.width * ss, H = c_.camera.height * ss;
    sub_.create(H, W, CV_32F);
    const double theta = c_.tilt_per_mm * r;
    const double cs = std::cos(theta), sn = std::sin(theta);
    const double Xc = c_.rest_offset_mm + r, Yc = c_.row_offset_mm;
    // Bounding box of the (rolled) card on the canvas, + 2 px for the lens's curvature.
    const double half_mm = 0.5 * card_.cols * mm_per_texel_;
    double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
    for (int k = 0; k < 4; ++k) {
      const double a = (k & 1 ? 1 : -1) * half_mm, b = (k & 2 ? 1 : -1) * half_mm;
      const cv::Point2d p = distort(project(Xc + cs * a - sn * b, Yc + sn * a + cs * b));
      x0 = std::min(x0, p.x), x1 = std::max(x1, p.x), y0 = std::min(y0, p.y), y1 = std::max(y1, p.y);
    }
    const int cx0 = std::clamp(static_cast<int>(std::floor(ss * (x0 - 2))), 0, W),
              cx1 = std::clamp(static_cast<int>(std::ceil(ss * (x1 + 2))), 0, W);
    const int cy0 = std::clamp(static_cast<int>(std::floor(ss * (y0 - 2))), 0, H),
              cy1 = std::clamp(static_cast<int>(std::ceil(ss * (y1 + 2))), 0, H);
    if (cx1 <= cx0 || cy1 <= cy0) return {};
    for (int y = cy0; y < cy1; ++y) {
      float* row = sub_.ptr<float>(y);
      const double* uu = undist_u_.ptr<double>(y);
      const double* vv = undist_v_.ptr<double>(y);
      for (int x = cx0; x < cx1; ++x) {
        // undistorted pixel → camera-frame point on the plane → card-centred mm → texel
        const double X = (uu[x] - c_.camera.cx) * c_.depth_mm / c_.camera.fx;
        const double Y = (vv[x] - c_.camera.cy) * c_.depth_mm / c_.camera.fy;
        const double dx = X - Xc, dy = Y - Yc;
        const double a = cs * dx + sn * dy, b = -sn * dx + cs * dy;  // rotate back by −θ
        row[x] = static_cast<float>(
            bilinear(card_centre_texel_ + a / mm_per_texel_, card_centre_texel_ + b / mm_per_texel_));
      }
    }
    return cv::Rect(cx0, cy0, cx1 - cx0, cy1 - cy0);
  }

  // The card texture at (tx, ty) texels, bilinear in double precision (cv::remap
  // would round the coordinates to 1/32 texel); the background outside the card.
  double bilinear(double tx, double ty) const noexcept {
    const double fx = std::floor(tx), fy = std::floor(ty);
    const int ix = static_cast<int>(fx), iy = static_cast<int>(fy);
    const double ax = tx - fx, ay = ty - fy;
    if (ix >= 0 && iy >= 0 && ix + 1 < card_.cols && iy + 1 < card_.rows) {
      const float* r0 = card_.ptr<float>(iy) + ix;
      const float* r1 = card_.ptr<float>(iy + 1) + ix;
      return (1 - ay) * ((1 - ax) * r0[0] + ax * r0[1]) + ay * ((1 - ax) * r1[0] + ax * r1[1]);
    }
    auto at = [&](int i, int j) -> double {
      if (i < 0 || j < 0 || i >= card_.cols || j >= card_.rows) return c_.background;
      return card_.at<float>(j, i);
    };
    return (1 - ay) * ((1 - ax) * at(ix, iy) + ax * at(ix + 1, iy)) +
           ay * ((1 - ax) * at(ix, iy + 1) + ax * at(ix + 1, iy + 1));
  }

  CameraSimConfig c_;
  std::mt19937 rng_;
  cv::Mat card_, undist_u_, undist_v_, vignette_, canvas_, sub_, image_;
  double mm_per_texel_ = 1, card_centre_texel_ = 0;
};

}  // namespace swayless::aruco
