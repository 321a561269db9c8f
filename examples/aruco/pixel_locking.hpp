#pragma once
/// @file aruco/pixel_locking.hpp
/// The pixel-locking measurement shared by its test and by aruco_pixel_locking: the
/// marker swept across one pixel (steps + 1 phases, 0 … 1 px) in frames of the
/// independent renderer, the error of the measured image column against the
/// renderer's true centre, for the corner centre and for the refined one.
#include <algorithm>
#include <vector>

#include "aruco/camera_sim.hpp"
#include "aruco/marker_tracker.hpp"

namespace swayless::aruco {

struct PixelLockingCurve {
  std::vector<double> phase, corner, refined;  ///< px; errors with their mean removed
  double corner_pp = 0, refined_pp = 0;        ///< peak to peak, px
  int refined_converged = 0;                   ///< frames the refinement converged on (all but the reference)
};

inline PixelLockingCurve pixel_locking_curve(const CameraSimConfig& scene, int steps = 20,
                                             TrackerConfig tracker = TrackerConfig{}) {
  CameraSimulator sim(scene);
  tracker.camera = scene.camera;
  TrackerConfig corners_only = tracker;
  corners_only.refinement = Refinement::none;
  tracker.refinement = Refinement::ecc_translation;
  MarkerTracker corner_tracker(corners_only), refined_tracker(tracker);
  const double mm_per_px = scene.depth_mm / scene.camera.fx;
  PixelLockingCurve c;
  for (int k = 0; k <= steps; ++k) {
    const double r = mm_per_px * k / steps;
    const cv::Mat frame = sim.render_at(r);
    const double truth = sim.marker_centre_px(r).x;
    const MarkerObservation a = corner_tracker.track(frame), b = refined_tracker.track(frame);
    if (!a.detected() || !b.detected()) continue;
    if (b.refine == RefineStatus::converged) ++c.refined_converged;
    c.phase.push_back(static_cast<double>(k) / steps);
    c.corner.push_back(a.image_u - truth);
    c.refined.push_back(b.image_u - truth);
  }
  auto centre = [](std::vector<double>& e) {
    if (e.empty()) return 0.0;
    double mean = 0;
    for (double v : e) mean += v;
    mean /= static_cast<double>(e.size());
    for (double& v : e) v -= mean;
    const auto [lo, hi] = std::minmax_element(e.begin(), e.end());
    return *hi - *lo;
  };
  c.corner_pp = centre(c.corner);
  c.refined_pp = centre(c.refined);
  return c;
}

}  // namespace swayless::aruco
