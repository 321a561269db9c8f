// MarkerTracker on synthetic frames: the paper's Fig. 6 check (a 6×6 marker moved
// along x from −200 to 200 mm at Z = 533 mm) with sub-pixel positions, pixel
// quantization and noise; then the per-frame failure statuses and the setup checks.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <opencv2/aruco.hpp>
#include <stdexcept>

#include "aruco/marker_tracker.hpp"
#include "aruco/synthetic_frames.hpp"

using namespace swayless::aruco;
using Catch::Matchers::Contains;

namespace {
SyntheticScene rig_scene(const TrackerConfig& tc, double side_mm, double noise, int id = 3) {
  SyntheticScene s;
  s.camera = tc.camera;
  s.dictionary = tc.dictionary;
  s.marker_id = id;
  s.side_px = pixels_of_mm(side_mm, tc.camera, tc.plane);
  s.noise_sigma = noise;
  return s;
}

struct Accuracy {
  double rms = 0, max = 0;
  int n = 0, missed = 0;
};

/// Fig. 6: 21 positions from −200 to 200 mm, each at 5 sub-pixel phases and row offsets.
Accuracy sweep(MarkerTracker& tracker, SyntheticMarkerRenderer& renderer) {
  const TrackerConfig& tc = tracker.config();
  Accuracy a;
  double sum2 = 0;
  for (int i = 0; i <= 20; ++i)
    for (int j = 0; j < 5; ++j) {
      const double x = -200 + 20 * i + 0.249 * j;  // 0.249 mm ≈ 0.2 px: sub-pixel phases
      const double u = column_of_relative_mm(x, tc.camera, tc.plane);
      const MarkerObservation o = tracker.track(renderer.render(u, tc.camera.cy + 0.37 * j - 0.7));
      if (!o.detected()) {
        ++a.missed;
        continue;
      }
      const double e = o.relative_mm - x;
      sum2 += e * e;
      a.max = std::max(a.max, std::abs(e));
      ++a.n;
    }
  a.rms = a.n ? std::sqrt(sum2 / a.n) : 0;
  return a;
}
}  // namespace

TEST_CASE("tracker: Fig. 6 sweep, pinhole method", "[aruco][tracker]") {
  TrackerConfig tc;  // the rig: 848×100, fx 427.3, Z = 533, rest offset −55 mm
  MarkerTracker tracker(tc);
  for (double noise : {0.0, 2.0}) {
    SyntheticMarkerRenderer renderer(rig_scene(tc, 50, noise), 11);
    const Accuracy a = sweep(tracker, renderer);
    std::printf(
        "tracker (pinhole, 50 mm marker = %.1f px, noise %.0f grey levels): %d frames, rms %.3f mm, max %.3f mm\n",
        renderer.scene().side_px, noise, a.n, a.rms, a.max);
    CHECK(a.missed == 0);
    CHECK(a.rms < 0.15);  // 1 px = 1.25 mm: about a tenth of a pixel
    CHECK(a.max < 0.35);
  }
}

TEST_CASE("tracker: Fig. 6 sweep, pose method", "[aruco][tracker]") {
  TrackerConfig tc;
  tc.method = PositionMethod::pose;
  tc.marker_side_mm = 50;
  MarkerTracker tracker(tc);
  SyntheticMarkerRenderer renderer(rig_scene(tc, 50, 2.0), 12);
  const Accuracy a = sweep(tracker, renderer);
  std::printf("tracker (pose, 50 mm marker, noise 2): %d frames, rms %.3f mm, max %.3f mm\n", a.n, a.rms, a.max);
  CHECK(a.missed == 0);
  CHECK(a.rms < 3.0);  // X from a full pose of a 40 px marker: depth errors leak into X
  // The estimated depth is near the true 533 mm.
  const MarkerObservation o =
      tracker.track(renderer.render(column_of_relative_mm(0, tc.camera, tc.plane), tc.camera.cy));
  REQUIRE(o.detected());
  CHECK(o.depth_mm == Approx(533).epsilon(0.03));
}

TEST_CASE("tracker: the observation describes the marker", "[aruco][tracker]") {
  TrackerConfig tc;
  MarkerTracker tracker(tc);
  SyntheticMarkerRenderer renderer(rig_scene(tc, 50, 0.0, 9), 1);
  const double u = 500.3, v = 41.6;
  const MarkerObservation o = tracker.track(renderer.render(u, v));
  REQUIRE(o.detected());
  CHECK(o.status == TrackStatus::detected);
  CHECK(o.id == 9);
  CHECK(o.u == Approx(u).margin(0.15));
  CHECK(o.v == Approx(v).margin(0.15));
  CHECK(o.side_px == Approx(renderer.scene().side_px).margin(0.5));
  CHECK(o.depth_mm == 533);
  CHECK(o.camera_x_mm == Approx((u - 422.4) * 533 / 427.3).margin(0.2));
  CHECK(o.relative_mm == Approx(o.camera_x_mm + 55).margin(1e-9));
}

TEST_CASE("tracker: frames without the marker are a status, not an exception", "[aruco][tracker]") {
  TrackerConfig tc;
  MarkerTracker tracker(tc);
  SyntheticMarkerRenderer renderer(rig_scene(tc, 50, 2.0), 2);
  MarkerObservation o = tracker.track(renderer.render_empty());
  CHECK(o.status == TrackStatus::not_detected);
  CHECK_FALSE(o.detected());
  // The marker half outside the image.
  o = tracker.track(renderer.render(-10, tc.camera.cy));
  CHECK(o.status == TrackStatus::not_detected);
  // Another marker than the payload's.
  tc.marker_id = 4;
  MarkerTracker only4(tc);
  CHECK(only4.track(renderer.render(400, tc.camera.cy)).status == TrackStatus::not_detected);
  SyntheticMarkerRenderer four(rig_scene(tc, 50, 2.0, 4), 2);
  CHECK(only4.track(four.render(400, tc.camera.cy)).status == TrackStatus::detected);
}

TEST_CASE("tracker: wrong image type or size", "[aruco][tracker]") {
  TrackerConfig tc;
  MarkerTracker tracker(tc);
  const cv::Mat colour(100, 848, CV_8UC3, cv::Scalar::all(128));
  const cv::Mat sixteen(100, 848, CV_16UC1, cv::Scalar::all(128));
  const cv::Mat small(480, 640, CV_8UC1, cv::Scalar::all(128));
  CHECK(tracker.track(colour).status == TrackStatus::wrong_image_type);
  CHECK(tracker.track(sixteen).status == TrackStatus::wrong_image_type);
  CHECK(tracker.track(small).status == TrackStatus::wrong_image_size);
  CHECK(tracker.track(cv::Mat()).status == TrackStatus::empty_image);
  CHECK_THAT(describe_image_problem(colour, tc.camera), Contains("CV_8UC3") && Contains("CV_8UC1"));
  CHECK_THAT(describe_image_problem(small, tc.camera), Contains("848x100") && Contains("640x480"));
  CHECK(describe_image_problem(cv::Mat(100, 848, CV_8UC1), tc.camera).empty());
  CHECK_THROWS_WITH(require_usable_image(sixteen, tc.camera), Contains("CV_16UC1"));
  CHECK_THAT(to_string(TrackStatus::wrong_image_type), Contains("CV_8UC1"));
  // Size check off: another resolution is accepted (the intrinsics are the caller's business).
  tc.check_size = false;
  MarkerTracker any_size(tc);
  CHECK(any_size.track(small).status == TrackStatus::not_detected);
}

TEST_CASE("tracker: setup validation names the value", "[aruco][tracker]") {
  TrackerConfig tc;
  tc.plane.depth_mm = -5;
  CHECK_THROWS_WITH(MarkerTracker(tc), Contains("depth_mm") && Contains("-5"));
  tc = TrackerConfig{};
  tc.marker_side_mm = 0;
  CHECK_THROWS_WITH(MarkerTracker(tc), Contains("marker_side_mm"));
  tc = TrackerConfig{};
  tc.dictionary = 99;
  CHECK_THROWS_WITH(MarkerTracker(tc), Contains("dictionary") && Contains("99"));
  tc = TrackerConfig{};
  tc.corner_refine_window = 0;
  CHECK_THROWS_WITH(MarkerTracker(tc), Contains("corner_refine_window"));
  tc = TrackerConfig{};
  tc.camera.fx = 0;
  CHECK_THROWS_WITH(MarkerTracker(tc), Contains("fx"));
  SyntheticScene s;
  s.side_px = 2;
  CHECK_THROWS_WITH(SyntheticMarkerRenderer(s), Contains("side_px"));
}
