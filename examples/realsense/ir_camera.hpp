#pragma once
/// @file realsense/ir_camera.hpp
/// RealSenseIrCamera: the D435i's left IR stream (848×100 Y8 at 300 fps by
/// default) as cv::Mat frames stamped in seconds since the first frame — the
/// input of aruco::MarkerTracker. Needs librealsense2 and OpenCV; built only
/// where find_package(realsense2) succeeds.
///
/// The constructor starts the pipeline (rs2::config::enable_stream(RS2_STREAM_INFRARED,
/// ir_index, width, height, RS2_FORMAT_Y8, fps)), switches the emitter as configured
/// and reads the stream's intrinsics; it throws std::runtime_error with the SDK's
/// message if the camera or the mode is not available. next() is noexcept: a
/// timeout, an SDK error or a bad timestamp is a status.

#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "realsense/ir_stream.hpp"

namespace swayless::realsense {

enum class CaptureStatus {
  ok,           ///< frame and time are valid (time.status may still report dropped frames)
  timeout,      ///< no frame within timeout_ms
  bad_time,     ///< the frame's timestamp was rejected (see time.status); skip it
  wrong_clock,  ///< require_hardware_clock and the frame is not stamped by the camera clock
  sdk_error,    ///< librealsense threw; see RealSenseIrCamera::last_error()
};

struct IrFrame {
  CaptureStatus status = CaptureStatus::timeout;
  cv::Mat image;            ///< CV_8UC1, wraps the SDK's buffer: valid until the next next()
  FrameTime time;           ///< t in s since the first frame
  double timestamp_ms = 0;  ///< the raw stamp
  std::uint64_t frame_number = 0;
  bool hardware_clock = false;  ///< stamped by the camera (RS2_TIMESTAMP_DOMAIN_HARDWARE_CLOCK)
  bool ok() const noexcept { return status == CaptureStatus::ok; }
};

class RealSenseIrCamera {
 public:
  /// @throws std::invalid_argument on a bad config, std::runtime_error from the SDK.
  explicit RealSenseIrCamera(const IrStreamConfig& config = {});
  ~RealSenseIrCamera();
  RealSenseIrCamera(const RealSenseIrCamera&) = delete;
  RealSenseIrCamera& operator=(const RealSenseIrCamera&) = delete;

  /// Wait for the next frame (up to config.timeout_ms).
  IrFrame next() noexcept;

  const IrIntrinsics& intrinsics() const noexcept;
  const IrStreamConfig& config() const noexcept;
  const std::string& last_error() const noexcept;
  /// Restart the time origin (the next frame is t = 0).
  void reset_clock() noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace swayless::realsense
