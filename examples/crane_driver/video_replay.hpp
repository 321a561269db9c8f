#pragma once
/// @file crane_driver/video_replay.hpp
/// crane_driver --camera video:DIR: a recorded sequence (aruco/recorded_sequence.hpp:
/// frame_NNNNN.png + sequence.csv) through MarkerTracker and RealTimeShaper, open loop.
///
/// Each frame is tracked (the reading r, mm, relative to the trolley; the tracker is not
/// calibrated, so the camera's mounting offset is an unknown offset to the shaper) and
/// given to the shaper as update(t − t_first, trolley + r, trolley) (its clock starts at
/// the first frame), the trolley being the recording's trolley_mm column (the encoder);
/// a frame without a detected marker is a lost frame (x = NaN), as is one on which
/// OpenCV's detector failed. The recording does not respond to the commands: the run
/// stops at the lock and reports what the shaper identified and the schedule it would
/// command.

#include <cmath>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>
#include <swayless/swayless.hpp>

#include "aruco/marker_tracker.hpp"
#include "aruco/recorded_sequence.hpp"

namespace swayless::examples {

struct VideoReplayReport {
  std::size_t frames_in_sequence = 0;
  std::size_t frames = 0;          ///< given to the shaper (up to the lock)
  std::size_t frames_tracked = 0;  ///< with a detected marker
  std::size_t detections = 0;      ///< frames the ArUco detector ran on
  double last_t = 0;               ///< s, the last frame given to the shaper (from the first frame)
  /// The reading against the recording's truth_relative_mm (if it has the column): its
  /// mean (the offset the shaper saw) and the rms about it.
  double tracker_mean_error = std::numeric_limits<double>::quiet_NaN();
  double tracker_rms_error = std::numeric_limits<double>::quiet_NaN();
};

/// The tracker for recorded rig frames: the rig's camera (pinhole.hpp's CameraIntrinsics,
/// 848×100), the marker plane 533 mm away, the first marker detected, not calibrated.
inline aruco::TrackerConfig recorded_rig_tracker() {
  aruco::TrackerConfig tc;
  tc.plane.rest_offset_mm = 0;  // not calibrated: the shaper estimates the offset
  return tc;
}

/// Replays `seq` into `shaper` until it leaves identification or the frames end.
/// @throws std::invalid_argument naming the frame's file if an image cannot be read or
///         is not a frame of the configured camera.
inline VideoReplayReport replay_recorded_frames(const aruco::RecordedSequence& seq, RealTimeShaper<double>& shaper,
                                                const aruco::TrackerConfig& tc = recorded_rig_tracker()) {
  aruco::MarkerTracker tracker(tc);
  VideoReplayReport rep;
  rep.frames_in_sequence = seq.size();
  double error_sum = 0, error_sq = 0;
  std::size_t error_n = 0;
  const double t0 = seq.rows().front().t;  // the shaper's clock starts at the first frame
  for (std::size_t i = 0; i < seq.size() && shaper.phase() == ShaperPhase::identifying; ++i) {
    const aruco::RecordedFrame& row = seq.rows()[i];
    const cv::Mat image = seq.image(i);
    const aruco::MarkerObservation obs = tracker.track(image);
    const bool unusable = obs.status == aruco::TrackStatus::empty_image ||
                          obs.status == aruco::TrackStatus::wrong_image_type ||
                          obs.status == aruco::TrackStatus::wrong_image_size;
    if (unusable)
      throw std::invalid_argument("frame '" + seq.image_path(i) +
                                  "': " + aruco::describe_image_problem(image, tc.camera));
    if (obs.detector_ran) ++rep.detections;
    double x = std::numeric_limits<double>::quiet_NaN();
    if (obs.detected()) {
      ++rep.frames_tracked;
      x = row.trolley + obs.relative_mm;
      if (row.truth) {
        const double e = obs.relative_mm - *row.truth;
        error_sum += e;
        error_sq += e * e;
        ++error_n;
      }
    }
    ++rep.frames;
    rep.last_t = row.t - t0;
    (void)shaper.update(row.t - t0, x, row.trolley);
  }
  if (error_n > 0) {
    const double n = static_cast<double>(error_n);
    rep.tracker_mean_error = error_sum / n;
    rep.tracker_rms_error = std::sqrt(std::max(0.0, error_sq / n - rep.tracker_mean_error * rep.tracker_mean_error));
  }
  return rep;
}

}  // namespace swayless::examples
