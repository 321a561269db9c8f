#pragma once
/// @file realsense/ir_stream.hpp
/// The SDK-free half of the RealSense adapter (builds and is tested without
/// librealsense2): the stream configuration with the rig's defaults, the IR
/// imager's intrinsics, and frame timestamps → seconds since the first frame.
///
/// The rig (paper, section III): D435i, left infrared imager (stream index 1),
/// 848×100 Y8 at 300 fps, emitter off (its dot pattern would cover the marker),
/// f_x = f_y = 427.3, c_x = 422.4, c_y = 43.8. librealsense stamps frames in
/// milliseconds; with frame metadata available the domain is the camera's
/// hardware clock, otherwise the host's arrival time (noisier). FrameClock turns
/// either into t = (ts − ts_first)/1000 s, rejects non-increasing stamps and
/// counts dropped frames from the frame counter.

#include <array>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "aruco/pinhole.hpp"

namespace swayless::realsense {

struct IrStreamConfig {
  int width = 848;
  int height = 100;
  int fps = 300;
  int ir_index = 1;                     ///< 1 = left imager (the depth origin), 2 = right
  bool emitter_enabled = false;         ///< RS2_OPTION_EMITTER_ENABLED
  std::string serial;                   ///< empty: the first device
  unsigned timeout_ms = 1000;           ///< per-frame wait
  bool require_hardware_clock = false;  ///< refuse frames stamped in another domain

  /// @throws std::invalid_argument naming the bad value.
  void validate() const {
    auto bad = [](const std::string& what, long long v) {
      throw std::invalid_argument("IrStreamConfig: " + what + ", got " + std::to_string(v));
    };
    if (width <= 0 || width > 1280) bad("width must be in (0, 1280]", width);
    if (height <= 0 || height > 800) bad("height must be in (0, 800]", height);
    if (fps <= 0 || fps > 300) bad("fps must be in (0, 300]", fps);
    if (ir_index != 1 && ir_index != 2) bad("ir_index must be 1 (left) or 2 (right)", ir_index);
    if (timeout_ms == 0 || timeout_ms > 60000) bad("timeout_ms must be in [1, 60000]", timeout_ms);
  }
};

/// Mirrors rs2_distortion.
enum class DistortionModel {
  none,                    ///< RS2_DISTORTION_NONE
  modified_brown_conrady,  ///< RS2_DISTORTION_MODIFIED_BROWN_CONRADY
  inverse_brown_conrady,   ///< RS2_DISTORTION_INVERSE_BROWN_CONRADY (maps distorted → undistorted)
  ftheta,                  ///< RS2_DISTORTION_FTHETA
  brown_conrady,           ///< RS2_DISTORTION_BROWN_CONRADY (OpenCV's model)
  kannala_brandt4,         ///< RS2_DISTORTION_KANNALA_BRANDT4
};

inline const char* to_string(DistortionModel m) noexcept {
  switch (m) {
    case DistortionModel::none: return "none";
    case DistortionModel::modified_brown_conrady: return "modified Brown-Conrady";
    case DistortionModel::inverse_brown_conrady: return "inverse Brown-Conrady";
    case DistortionModel::ftheta: return "F-theta";
    case DistortionModel::brown_conrady: return "Brown-Conrady";
    case DistortionModel::kannala_brandt4: return "Kannala-Brandt4";
  }
  return "unknown";
}

/// Mirrors rs2_intrinsics (the IR streams: Brown–Conrady with zero coefficients).
struct IrIntrinsics {
  int width = 848, height = 100;
  double fx = 427.3, fy = 427.3, ppx = 422.4, ppy = 43.8;
  DistortionModel model = DistortionModel::brown_conrady;
  std::array<double, 5> coeffs{};  ///< k1, k2, p1, p2, k3 for the Brown–Conrady models

  bool distortion_free() const noexcept {
    for (double c : coeffs)
      if (c != 0) return false;
    return true;
  }
};

/// For the marker tracker: the intrinsics and the lens distortion in OpenCV's model,
/// which MarkerTracker removes from the measured centre (cv::undistortPoints).
/// Brown–Conrady is OpenCV's model, coefficient for coefficient. Modified
/// Brown–Conrady (librealsense applies the tangential terms to the radially scaled
/// point) is passed on as Brown–Conrady: the two differ by terms of order
/// k·p·r³, below 1e-3 px for the D4xx's coefficients near the image centre.
/// @throws std::invalid_argument if the intrinsics are not usable, or the stream has
///         a non-zero distortion in a model that is not Brown–Conrady (inverse
///         Brown–Conrady, F-theta, Kannala–Brandt).
inline aruco::CameraIntrinsics to_camera_intrinsics(const IrIntrinsics& k) {
  aruco::CameraIntrinsics c;
  c.fx = k.fx;
  c.fy = k.fy;
  c.cx = k.ppx;
  c.cy = k.ppy;
  c.width = k.width;
  c.height = k.height;
  if (!k.distortion_free()) {
    if (k.model != DistortionModel::brown_conrady && k.model != DistortionModel::modified_brown_conrady)
      throw std::invalid_argument(std::string("to_camera_intrinsics: the stream's lens distortion model must be "
                                              "Brown-Conrady or modified Brown-Conrady (OpenCV's), got ") +
                                  to_string(k.model) + " (coeffs[0] = " + std::to_string(k.coeffs[0]) + ")");
    c.distortion.k1 = k.coeffs[0];
    c.distortion.k2 = k.coeffs[1];
    c.distortion.p1 = k.coeffs[2];
    c.distortion.p2 = k.coeffs[3];
    c.distortion.k3 = k.coeffs[4];
  }
  c.validate();
  return c;
}

enum class FrameTimeStatus {
  ok,             ///< t is valid, no frame dropped since the previous one
  dropped,        ///< t is valid, but frames were dropped before this one (see FrameTime::dropped)
  non_monotonic,  ///< the stamp is not later than the previous one: drop this frame
  invalid,        ///< not finite: drop this frame
};

inline const char* to_string(FrameTimeStatus s) noexcept {
  switch (s) {
    case FrameTimeStatus::ok: return "ok";
    case FrameTimeStatus::dropped: return "frames dropped before this one";
    case FrameTimeStatus::non_monotonic: return "timestamp not increasing";
    case FrameTimeStatus::invalid: return "timestamp not finite";
  }
  return "unknown";
}

struct FrameTime {
  FrameTimeStatus status = FrameTimeStatus::ok;
  double t = 0;              ///< s since the first frame (valid unless non_monotonic / invalid)
  std::int64_t dropped = 0;  ///< frames missing before this one
  bool usable() const noexcept { return status == FrameTimeStatus::ok || status == FrameTimeStatus::dropped; }
};

/// Frame timestamps (ms) → seconds since the first frame, with checks. update() is noexcept.
class FrameClock {
 public:
  /// @throws std::invalid_argument unless fps > 0.
  explicit FrameClock(double fps = 300) : period_ms_(1000.0 / fps) {
    if (!std::isfinite(fps) || !(fps > 0))
      throw std::invalid_argument("FrameClock: fps must be positive, got " + std::to_string(fps));
  }

  /// @param timestamp_ms  rs2::frame::get_timestamp()
  /// @param frame_number  rs2::frame::get_frame_number() (0 for none: drops are then
  ///                      inferred from the gap, > 1.5 nominal periods)
  FrameTime update(double timestamp_ms, std::uint64_t frame_number = 0) noexcept {
    FrameTime r;
    if (!std::isfinite(timestamp_ms)) {
      r.status = FrameTimeStatus::invalid;
      return r;
    }
    if (!started_) {
      started_ = true;
      first_ms_ = last_ms_ = timestamp_ms;
      last_number_ = frame_number;
      return r;  // t = 0
    }
    if (!(timestamp_ms > last_ms_)) {
      r.status = FrameTimeStatus::non_monotonic;
      r.t = (last_ms_ - first_ms_) * 1e-3;
      return r;
    }
    if (frame_number != 0 && last_number_ != 0 && frame_number > last_number_) {
      r.dropped = static_cast<std::int64_t>(frame_number - last_number_ - 1);
    } else {
      const double gap = (timestamp_ms - last_ms_) / period_ms_;
      if (gap > 1.5) r.dropped = static_cast<std::int64_t>(std::lround(gap)) - 1;
    }
    if (r.dropped > 0) {
      r.status = FrameTimeStatus::dropped;
      dropped_total_ += r.dropped;
    }
    last_ms_ = timestamp_ms;
    last_number_ = frame_number;
    r.t = (timestamp_ms - first_ms_) * 1e-3;
    return r;
  }

  void reset() noexcept {
    started_ = false;
    dropped_total_ = 0;
  }
  bool started() const noexcept { return started_; }
  std::int64_t dropped_total() const noexcept { return dropped_total_; }
  double period_ms() const noexcept { return period_ms_; }

 private:
  double period_ms_;
  bool started_ = false;
  double first_ms_ = 0, last_ms_ = 0;
  std::uint64_t last_number_ = 0;
  std::int64_t dropped_total_ = 0;
};

}  // namespace swayless::realsense
