#pragma once
/// @file aruco/pinhole.hpp
/// Pixels → millimetres for a marker moving in a plane parallel to the image
/// (no OpenCV needed), and the step from a trolley-relative reading to the
/// absolute payload position x(t) the shaper expects.
///
/// Geometry (the paper's rig, section III): a camera on the trolley looks at a
/// marker on the payload, the marker plane at depth Z from the camera. A point at
/// image column u (pixel-centre convention: pixel i's centre is at u = i) lies at
///
///     X = (u − c_x) · Z / f_x                       (pinhole model)
///
/// in the camera frame. At rest the marker centre is at X = rest_offset (the
/// paper: 55 mm between the camera centre and the marker centre, x_m + off_m = 0
/// at rest with off_m = 55, so rest_offset = −55 mm). The reading relative to the
/// rest point, along the trolley's +x axis, is
///
///     r = axis_sign · (X − rest_offset)
///
/// (axis_sign = −1 if the image's +u runs against the trolley's +x). The
/// payload's absolute position from rest — what RealTimeShaper::update takes — is
///
///     x(t) = x_i(t) + r(t) − r_rest
///
/// with x_i the trolley position since the start of the move and r_rest the
/// reading at rest (≈ 0 once the offset is calibrated; the paper zeroes it on the
/// first frame). Everything is in mm.

#include <cmath>
#include <stdexcept>
#include <string>

namespace swayless::aruco {

/// Lens distortion in OpenCV's model (the order of cv::undistortPoints' distCoeffs,
/// which is also rs2_intrinsics::coeffs' Brown–Conrady order): a normalized point
/// (x, y) = ((u − c_x)/f_x, (v − c_y)/f_y), r² = x² + y², is imaged at
///
///     x_d = x·(1 + k1 r² + k2 r⁴ + k3 r⁶) + 2 p1 x y + p2 (r² + 2x²)
///     y_d = y·(1 + k1 r² + k2 r⁴ + k3 r⁶) + p1 (r² + 2y²) + 2 p2 x y
///
/// All zero (the default, and the RealSense IR streams): no distortion.
struct LensDistortion {
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;

  bool none() const noexcept { return k1 == 0 && k2 == 0 && p1 == 0 && p2 == 0 && k3 == 0; }

  /// @throws std::invalid_argument naming the bad value.
  void validate() const {
    const double c[5] = {k1, k2, p1, p2, k3};
    const char* names[5] = {"k1", "k2", "p1", "p2", "k3"};
    for (int i = 0; i < 5; ++i)
      if (!std::isfinite(c[i]))
        throw std::invalid_argument(std::string("LensDistortion: ") + names[i] + " must be finite, got " +
                                    std::to_string(c[i]));
  }
};

/// Pinhole intrinsics of the image, and its lens distortion (zero: a rectified,
/// distortion-free image; otherwise MarkerTracker undistorts the measured centre
/// before the pinhole model below, which works on undistorted coordinates).
/// Defaults: the RealSense D435i left IR imager at 848×100 (paper, section III).
struct CameraIntrinsics {
  double fx = 427.3;  ///< px
  double fy = 427.3;  ///< px
  double cx = 422.4;  ///< px, principal point column
  double cy = 43.8;   ///< px, principal point row
  int width = 848;    ///< image size the intrinsics belong to
  int height = 100;
  LensDistortion distortion;  ///< OpenCV's model; zero for the rig's IR stream

  /// @throws std::invalid_argument naming the bad value.
  void validate() const {
    auto bad = [](const std::string& what, double v) {
      throw std::invalid_argument("CameraIntrinsics: " + what + ", got " + std::to_string(v));
    };
    if (!std::isfinite(fx) || !(fx > 0)) bad("fx must be positive", fx);
    if (!std::isfinite(fy) || !(fy > 0)) bad("fy must be positive", fy);
    if (!(width > 0)) bad("width must be positive", width);
    if (!(height > 0)) bad("height must be positive", height);
    if (!std::isfinite(cx) || cx < 0 || cx > width) bad("cx must lie inside the image width", cx);
    if (!std::isfinite(cy) || cy < 0 || cy > height) bad("cy must lie inside the image height", cy);
    distortion.validate();
  }
};

/// Where the marker plane is, and where the marker sits at rest.
struct MarkerPlane {
  double depth_mm = 533;        ///< Z of the marker plane (paper: 53.3 cm)
  double rest_offset_mm = -55;  ///< camera-frame X of the marker centre at rest
  int axis_sign = 1;            ///< +1 if +u is the trolley's +x, −1 if mirrored

  /// @throws std::invalid_argument naming the bad value.
  void validate() const {
    if (!std::isfinite(depth_mm) || !(depth_mm > 0))
      throw std::invalid_argument("MarkerPlane: depth_mm must be positive, got " + std::to_string(depth_mm));
    if (!std::isfinite(rest_offset_mm))
      throw std::invalid_argument("MarkerPlane: rest_offset_mm must be finite, got " + std::to_string(rest_offset_mm));
    if (axis_sign != 1 && axis_sign != -1)
      throw std::invalid_argument("MarkerPlane: axis_sign must be +1 or -1, got " + std::to_string(axis_sign));
  }
};

/// The functions below take undistorted image coordinates.

/// Camera-frame X (mm) of image column u on the marker plane: (u − c_x)·Z/f_x.
inline double camera_x_mm(double u, const CameraIntrinsics& k, const MarkerPlane& p) noexcept {
  return (u - k.cx) * p.depth_mm / k.fx;
}

/// Camera-frame Y (mm) of image row v on the marker plane: (v − c_y)·Z/f_y.
inline double camera_y_mm(double v, const CameraIntrinsics& k, const MarkerPlane& p) noexcept {
  return (v - k.cy) * p.depth_mm / k.fy;
}

/// Reading relative to the rest point along the trolley axis: axis_sign·(X − rest_offset).
inline double relative_position_mm(double u, const CameraIntrinsics& k, const MarkerPlane& p) noexcept {
  return p.axis_sign * (camera_x_mm(u, k, p) - p.rest_offset_mm);
}

/// Inverse of relative_position_mm: the image column of a marker at relative position r.
inline double column_of_relative_mm(double r, const CameraIntrinsics& k, const MarkerPlane& p) noexcept {
  return k.cx + k.fx * (p.axis_sign * r + p.rest_offset_mm) / p.depth_mm;
}

/// Size in pixels of a length `mm` on the marker plane (horizontal).
inline double pixels_of_mm(double mm, const CameraIntrinsics& k, const MarkerPlane& p) noexcept {
  return mm * k.fx / p.depth_mm;
}

/// x(t) = x_i(t) + r(t) − r_rest: the payload's absolute position from rest, as
/// RealTimeShaper::update expects (x = 0 at t = 0 with the payload at rest).
/// @param relative_mm      the tracker's reading now
/// @param trolley_mm       trolley position since the start of the move
/// @param rest_relative_mm the tracker's reading with the payload at rest
inline double absolute_payload_position(double relative_mm, double trolley_mm, double rest_relative_mm) noexcept {
  return trolley_mm + (relative_mm - rest_relative_mm);
}

}  // namespace swayless::aruco
