// aruco_pixel_locking — the tracker's error against the marker's sub-pixel phase:
// clean frames from the independent renderer (camera_sim.hpp), the marker swept
// across one pixel in 1/20-px steps, for the corner centre (Refinement::none) and
// the aligned one (Refinement::ecc_translation, reference = the phase-0 frame).
// Prints CSV: phase_px,corner_error_px,refined_error_px (errors in the image's u,
// each with its mean over the sweep removed), then the peak-to-peak on stderr.
//   aruco_pixel_locking > locking.csv   # then scripts/plot_pixel_locking.py
#include "aruco/pixel_locking.hpp"

#include <algorithm>
#include <cstdio>
#include <vector>

#include "aruco/camera_sim.hpp"
#include "aruco/marker_tracker.hpp"

int main() {
  using namespace swayless::aruco;
  const PixelLockingCurve c = pixel_locking_curve(CameraSimConfig{}, 20);
  std::printf("phase_px,corner_error_px,refined_error_px\n");
  for (std::size_t k = 0; k < c.phase.size(); ++k)
    std::printf("%.4f,%.6f,%.6f\n", c.phase[k], c.corner[k], c.refined[k]);
  std::fprintf(stderr, "pixel locking, peak to peak: corners %.4f px, refined %.4f px\n", c.corner_pp, c.refined_pp);
  return 0;
}
