// The independent renderer (camera_sim.hpp) and the tracker on its frames (issue 9):
// the renderer against the exact pixel-area integral of the marker, the pixel-locking
// amplitude of the corner and refined centres, lens distortion, refinement statuses.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <opencv2/aruco.hpp>
#include <opencv2/calib3d.hpp>

#include "aruco/camera_sim.hpp"
#include "aruco/marker_tracker.hpp"
#include "aruco/pixel_locking.hpp"

using namespace swayless::aruco;

namespace {
double overlap(double a0, double a1, double b0, double b1) {
  return std::max(0.0, std::min(a1, b1) - std::max(a0, b0));
}
}  // namespace

TEST_CASE("camera_sim: a frame is the exact pixel-area integral of the marker", "[aruco][camera_sim]") {
  // Axis-aligned, undistorted, noise-free: each pixel is paper − (paper − ink)·(area of
  // the black bits inside the pixel's square), computed here from the dictionary's bits.
  const CameraSimConfig sc;
  CameraSimulator sim(sc);
  cv::Mat bits;
  cv::aruco::drawMarker(cv::aruco::getPredefinedDictionary(sc.dictionary), sc.marker_id, 8, bits, 1);
  const double side = sc.camera.fx * sc.marker_side_mm / sc.depth_mm, cell = side / 8;
  const double card = side * (1 + 2 * sc.card_margin);
  for (double r : {0.0, 0.31, 0.62, 0.9, -7.3}) {
    const cv::Point2d c = sim.marker_centre_px(r);
    const cv::Mat img = sim.render_at(r);
    double worst = 0;
    for (int y = static_cast<int>(c.y - card / 2) + 2; y < c.y + card / 2 - 2; ++y)
      for (int x = static_cast<int>(c.x - card / 2) + 2; x < c.x + card / 2 - 2; ++x) {
        double dark = 0;
        for (int i = 0; i < 8; ++i)
          for (int j = 0; j < 8; ++j)
            if (bits.at<unsigned char>(j, i) == 0) {
              const double x0 = c.x - side / 2 + i * cell, y0 = c.y - side / 2 + j * cell;
              dark += overlap(x - 0.5, x + 0.5, x0, x0 + cell) * overlap(y - 0.5, y + 0.5, y0, y0 + cell);
            }
        worst = std::max(worst, std::abs(img.at<unsigned char>(y, x) - (sc.paper - (sc.paper - sc.ink) * dark)));
      }
    CAPTURE(r);
    CHECK(worst < 0.55);  // 8-bit rounding (0.5) plus the texture's 1.002 texels per canvas pixel
  }
}

TEST_CASE("camera_sim: the lens distortion is OpenCV's model", "[aruco][camera_sim]") {
  CameraSimConfig sc;
  sc.camera.distortion.k1 = -0.08;
  sc.camera.distortion.p1 = 0.001;
  CameraSimulator sim(sc);
  const cv::Mat K = (cv::Mat_<double>(3, 3) << sc.camera.fx, 0, sc.camera.cx, 0, sc.camera.fy, sc.camera.cy, 0, 0, 1);
  const cv::Mat D = (cv::Mat_<double>(1, 5) << -0.08, 0, 0.001, 0, 0);
  for (double r : {-300.0, 0.0, 250.0}) {
    const cv::Point2d d = sim.marker_centre_px(r);
    std::vector<cv::Point3d> obj{{sc.rest_offset_mm + r, sc.row_offset_mm, sc.depth_mm}};
    std::vector<cv::Point2d> img;
    cv::projectPoints(obj, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D, img);
    CHECK(d.x == Approx(img[0].x).margin(1e-9));
    CHECK(d.y == Approx(img[0].y).margin(1e-9));
  }
}

TEST_CASE("tracker: pixel locking, corners vs refined", "[aruco][tracker][locking]") {
  // Clean frames, the marker swept across one pixel in 1/20-px steps (issue 9: ≤ 0.03 px).
  const PixelLockingCurve c = pixel_locking_curve(CameraSimConfig{}, 20);
  std::printf("pixel locking (peak to peak over one pixel): corners %.4f px, refined %.4f px\n", c.corner_pp,
              c.refined_pp);
  REQUIRE(c.phase.size() == 21);
  CHECK(c.refined_converged == 20);
  CHECK(c.refined_pp <= 0.03);
  CHECK(c.corner_pp > 3 * c.refined_pp);
  // With k1 = −0.08 (given to the tracker) the same.
  CameraSimConfig d;
  d.camera.distortion.k1 = -0.08;
  const PixelLockingCurve e = pixel_locking_curve(d, 20);
  std::printf("pixel locking with k1 = -0.08: corners %.4f px, refined %.4f px\n", e.corner_pp, e.refined_pp);
  CHECK(e.refined_pp <= 0.03);
}

TEST_CASE("tracker: with lens distortion given, the undistorted centre is right", "[aruco][tracker][distortion]") {
  CameraSimConfig sc;
  sc.camera.distortion.k1 = -0.08;
  CameraSimulator sim(sc);
  TrackerConfig with, without;
  with.camera = sc.camera;
  without.refinement = with.refinement = Refinement::none;  // absolute accuracy: each frame on its own
  MarkerTracker good(with), naive(without);
  double worst_good = 0, worst_naive = 0;
  for (double r = -240; r <= 240; r += 40) {
    const cv::Mat f = sim.render_at(r);
    const MarkerObservation a = good.track(f), b = naive.track(f);
    REQUIRE(a.detected());
    REQUIRE(b.detected());
    worst_good = std::max(worst_good, std::abs(a.relative_mm - r));
    worst_naive = std::max(worst_naive, std::abs(b.relative_mm - r));
  }
  std::printf("k1 = -0.08 over +-240 mm: worst error %.3f mm with the distortion given, %.3f mm without\n", worst_good,
              worst_naive);
  CHECK(worst_good < 0.3);  // the corners' own pixel locking (≈ 0.1 px)
  CHECK(worst_naive > 5);
  // The refined centre over the swing, relative to the rest frame: within 0.05 mm.
  MarkerTracker refined([&] {
    TrackerConfig t = with;
    t.refinement = Refinement::ecc_translation;
    return t;
  }());
  const double rest = refined.track(sim.render_at(0)).relative_mm;
  double worst = 0;
  for (double r = -14; r <= 14; r += 0.7) {
    const MarkerObservation o = refined.track(sim.render_at(r));
    REQUIRE(o.refine == RefineStatus::converged);
    worst = std::max(worst, std::abs(o.relative_mm - rest - r));
  }
  std::printf("k1 = -0.08, refined over +-14 mm: worst error %.4f mm\n", worst);
  CHECK(worst < 0.05);
}

TEST_CASE("tracker: refinement statuses, fallback and re-acquisition", "[aruco][tracker]") {
  CameraSimulator sim(CameraSimConfig{});
  TrackerConfig tc;
  tc.detect_every = 5;
  MarkerTracker t(tc);
  MarkerObservation o = t.track(sim.render_at(0));
  REQUIRE(o.detected());
  CHECK(o.refine == RefineStatus::reference);
  CHECK(o.detector_ran);
  int detections = 0;
  for (int k = 1; k <= 10; ++k) {
    o = t.track(sim.render_at(0.05 * k));
    REQUIRE(o.detected());
    CHECK(o.refine == RefineStatus::converged);
    CHECK(o.correlation > 0.99);
    CHECK(o.iterations <= 4);
    detections += o.detector_ran;
  }
  CHECK(detections == 2);  // verified every 5 frames
  // A frame without the marker, then the marker 100 px away: detected and aligned
  // against the kept reference.
  const cv::Mat empty(100, 848, CV_8UC1, cv::Scalar(45));
  CHECK(t.track(empty).status == TrackStatus::not_detected);
  const double r = 100 * 533 / 427.3;
  o = t.track(sim.render_at(r));
  REQUIRE(o.detected());
  CHECK(o.detector_ran);
  CHECK(o.refine == RefineStatus::converged);
  CHECK(o.image_u == Approx(sim.marker_centre_px(r).x).margin(0.15));
  // A marker of 80 px in the 100-row frame: a smaller region, still aligned.
  CameraSimConfig big;
  big.marker_side_mm = 100;
  big.card_margin = 0.1;
  CameraSimulator big_sim(big);
  MarkerTracker big_tracker{TrackerConfig{}};
  const MarkerObservation big_ref = big_tracker.track(big_sim.render_at(0));
  REQUIRE(big_ref.refine == RefineStatus::reference);
  for (double s : {0.4, 1.3, 3.0}) {
    o = big_tracker.track(big_sim.render_at(s));
    REQUIRE(o.detected());
    CHECK(o.refine == RefineStatus::converged);
    const double moved = big_sim.marker_centre_px(s).x - big_sim.marker_centre_px(0).x;
    CHECK(o.image_u - big_ref.image_u == Approx(moved).margin(0.03));
  }
  // Refinement off: the corner centre, status off.
  tc.refinement = Refinement::none;
  MarkerTracker corners(tc);
  CHECK(corners.track(sim.render_at(0)).refine == RefineStatus::off);
  // Setup validation names the value.
  tc = TrackerConfig{};
  tc.refine_smoothing_px = 3;
  CHECK_THROWS_WITH(MarkerTracker(tc), Catch::Matchers::Contains("refine_smoothing_px"));
  tc = TrackerConfig{};
  tc.detect_every = 0;
  CHECK_THROWS_WITH(MarkerTracker(tc), Catch::Matchers::Contains("detect_every"));
  tc = TrackerConfig{};
  tc.camera.distortion.k1 = NAN;
  CHECK_THROWS_WITH(MarkerTracker(tc), Catch::Matchers::Contains("k1"));
}
