#pragma once
/// @file aruco/synthetic_frames.hpp
/// Renders camera frames of a marker at a known sub-pixel position, to test the
/// tracker (and the whole tracker → shaper chain) without a camera.
///
/// The marker (cv::aruco::drawMarker, the 4.6 API) sits on a white card (its
/// quiet zone) in front of a dark background. It is warped with cv::warpAffine
/// onto a canvas `supersample` times finer than the image, box-filtered down
/// (cv::resize INTER_AREA: the pixel's area integral, as a sensor does), blurred
/// by a Gaussian point-spread function, given Gaussian pixel noise, and quantized
/// to 8 bits. Pixel-centre convention: pixel i's centre is at coordinate i.

#include <algorithm>
#include <cmath>
#include <opencv2/aruco.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>

#include "aruco/pinhole.hpp"

namespace swayless::aruco {

struct SyntheticScene {
  CameraIntrinsics camera;  ///< image size (width × height)
  int dictionary = cv::aruco::DICT_6X6_50;
  int marker_id = 0;
  double side_px = 40;       ///< marker side (outer black border) in the image, px
  double card_margin = 0.3;  ///< white card margin around the marker, in marker sides
  double background = 40;    ///< grey levels
  double black = 25;
  double white = 210;
  double blur_sigma = 0.5;  ///< Gaussian PSF, px (0: none)
  double noise_sigma = 0;   ///< Gaussian pixel noise, grey levels
  int supersample = 4;
};

class SyntheticMarkerRenderer {
 public:
  /// @throws std::invalid_argument naming the bad value.
  explicit SyntheticMarkerRenderer(const SyntheticScene& scene, unsigned seed = 1)
      : scene_(scene), rng_(seed == 0 ? 1 : seed) {
    scene_.camera.validate();
    if (!(scene_.side_px >= 8) || !std::isfinite(scene_.side_px))
      throw std::invalid_argument("SyntheticMarkerRenderer: side_px must be >= 8, got " +
                                  std::to_string(scene_.side_px));
    if (scene_.supersample < 1 || scene_.supersample > 16)
      throw std::invalid_argument("SyntheticMarkerRenderer: supersample must be in [1, 16], got " +
                                  std::to_string(scene_.supersample));
    if (!(scene_.noise_sigma >= 0) || !(scene_.blur_sigma >= 0) || !(scene_.card_margin >= 0))
      throw std::invalid_argument("SyntheticMarkerRenderer: noise_sigma, blur_sigma and card_margin must be >= 0");
    const int m = 8 * 32;  // 6×6 bits + 1-bit border on each side, 32 px per bit
    cv::Mat marker;
    cv::aruco::drawMarker(cv::aruco::getPredefinedDictionary(scene_.dictionary), scene_.marker_id, m, marker, 1);
    const int pad = static_cast<int>(std::lround(scene_.card_margin * m));
    cv::Mat card(m + 2 * pad, m + 2 * pad, CV_8UC1, cv::Scalar(255));
    marker.copyTo(card(cv::Rect(pad, pad, m, m)));
    card.convertTo(card_, CV_32F, (scene_.white - scene_.black) / 255.0, scene_.black);
    marker_bitmap_px_ = m;
  }

  /// A frame with the marker centre at image coordinates (u, v).
  cv::Mat render(double u, double v) {
    const int ss = scene_.supersample, W = scene_.camera.width, H = scene_.camera.height;
    cv::Mat canvas(H * ss, W * ss, CV_32F, cv::Scalar(scene_.background));
    const double a = ss * scene_.side_px / marker_bitmap_px_;
    const double cb = (card_.cols - 1) / 2.0;
    const double U = ss * u + (ss - 1) / 2.0, V = ss * v + (ss - 1) / 2.0;
    // Bounding box of the card on the canvas; warp only there.
    const double half = a * card_.cols / 2.0 + 2;
    const int x0 = std::max(0, static_cast<int>(std::floor(U - half))),
              y0 = std::max(0, static_cast<int>(std::floor(V - half)));
    const int x1 = std::min(canvas.cols, static_cast<int>(std::ceil(U + half))),
              y1 = std::min(canvas.rows, static_cast<int>(std::ceil(V + half)));
    if (x1 > x0 && y1 > y0) {
      cv::Mat roi = canvas(cv::Rect(x0, y0, x1 - x0, y1 - y0));
      const cv::Matx23d M(a, 0, U - a * cb - x0, 0, a, V - a * cb - y0);
      cv::warpAffine(card_, roi, M, roi.size(), cv::INTER_LINEAR, cv::BORDER_TRANSPARENT);
    }
    cv::Mat image;
    cv::resize(canvas, image, cv::Size(W, H), 0, 0, cv::INTER_AREA);
    if (scene_.blur_sigma > 0) cv::GaussianBlur(image, image, cv::Size(0, 0), scene_.blur_sigma);
    add_noise(image);
    cv::Mat out;
    image.convertTo(out, CV_8U);  // rounds and saturates
    return out;
  }

  /// A frame of the empty background (no marker).
  cv::Mat render_empty() {
    cv::Mat image(scene_.camera.height, scene_.camera.width, CV_32F, cv::Scalar(scene_.background));
    add_noise(image);
    cv::Mat out;
    image.convertTo(out, CV_8U);
    return out;
  }

  const SyntheticScene& scene() const noexcept { return scene_; }

 private:
  void add_noise(cv::Mat& image) {
    if (!(scene_.noise_sigma > 0)) return;
    noise_.create(image.size(), CV_32F);
    rng_.fill(noise_, cv::RNG::NORMAL, 0.0, scene_.noise_sigma);
    image += noise_;
  }

  SyntheticScene scene_;
  cv::RNG rng_;
  cv::Mat noise_;
  cv::Mat card_;
  int marker_bitmap_px_ = 256;
};

}  // namespace swayless::aruco
