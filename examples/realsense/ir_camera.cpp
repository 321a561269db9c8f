#include "realsense/ir_camera.hpp"

#include <exception>
#include <librealsense2/rs.hpp>
#include <stdexcept>
#include <utility>

namespace swayless::realsense {

struct RealSenseIrCamera::Impl {
  IrStreamConfig config;
  rs2::pipeline pipeline;
  rs2::frame held;  // keeps the buffer of the last returned image alive
  IrIntrinsics intrinsics;
  FrameClock clock;
  std::string last_error;
  explicit Impl(const IrStreamConfig& c) : config(c), clock(c.fps) {}
};

RealSenseIrCamera::RealSenseIrCamera(const IrStreamConfig& config) {
  config.validate();
  impl_ = std::make_unique<Impl>(config);
  try {
    rs2::config cfg;
    if (!config.serial.empty()) cfg.enable_device(config.serial);
    cfg.enable_stream(RS2_STREAM_INFRARED, config.ir_index, config.width, config.height, RS2_FORMAT_Y8, config.fps);
    rs2::pipeline_profile profile = impl_->pipeline.start(cfg);
    for (rs2::sensor& s : profile.get_device().query_sensors())
      if (s.supports(RS2_OPTION_EMITTER_ENABLED))
        s.set_option(RS2_OPTION_EMITTER_ENABLED, config.emitter_enabled ? 1.f : 0.f);
    const rs2_intrinsics k =
        profile.get_stream(RS2_STREAM_INFRARED, config.ir_index).as<rs2::video_stream_profile>().get_intrinsics();
    IrIntrinsics& out = impl_->intrinsics;
    out.width = k.width;
    out.height = k.height;
    out.fx = k.fx;
    out.fy = k.fy;
    out.ppx = k.ppx;
    out.ppy = k.ppy;
    for (int i = 0; i < 5; ++i) out.coeffs[static_cast<std::size_t>(i)] = k.coeffs[i];
    switch (k.model) {
      case RS2_DISTORTION_NONE: out.model = DistortionModel::none; break;
      case RS2_DISTORTION_MODIFIED_BROWN_CONRADY: out.model = DistortionModel::modified_brown_conrady; break;
      case RS2_DISTORTION_INVERSE_BROWN_CONRADY: out.model = DistortionModel::inverse_brown_conrady; break;
      case RS2_DISTORTION_FTHETA: out.model = DistortionModel::ftheta; break;
      case RS2_DISTORTION_BROWN_CONRADY: out.model = DistortionModel::brown_conrady; break;
      case RS2_DISTORTION_KANNALA_BRANDT4: out.model = DistortionModel::kannala_brandt4; break;
      default: out.model = DistortionModel::kannala_brandt4; break;  // a newer model: refused as not OpenCV's
    }
  } catch (const rs2::error& e) {
    throw std::runtime_error("RealSenseIrCamera: cannot start infrared stream " + std::to_string(config.ir_index) +
                             " at " + std::to_string(config.width) + "x" + std::to_string(config.height) + " Y8 " +
                             std::to_string(config.fps) + " fps: " + e.what() + " (in " + e.get_failed_function() +
                             ")");
  }
}

RealSenseIrCamera::~RealSenseIrCamera() {
  if (!impl_) return;
  try {
    impl_->pipeline.stop();
  } catch (...) {
  }
}

IrFrame RealSenseIrCamera::next() noexcept {
  IrFrame out;
  try {
    rs2::frameset fs;
    if (!impl_->pipeline.try_wait_for_frames(&fs, impl_->config.timeout_ms)) {
      out.status = CaptureStatus::timeout;
      return out;
    }
    rs2::video_frame f = fs.get_infrared_frame(impl_->config.ir_index);
    if (!f) {
      out.status = CaptureStatus::timeout;
      return out;
    }
    impl_->held = f;
    out.image = cv::Mat(f.get_height(), f.get_width(), CV_8UC1, const_cast<void*>(f.get_data()),
                        static_cast<std::size_t>(f.get_stride_in_bytes()));
    out.timestamp_ms = f.get_timestamp();
    out.frame_number = f.get_frame_number();
    out.hardware_clock = f.get_frame_timestamp_domain() == RS2_TIMESTAMP_DOMAIN_HARDWARE_CLOCK;
    if (impl_->config.require_hardware_clock && !out.hardware_clock) {
      out.status = CaptureStatus::wrong_clock;
      return out;
    }
    out.time = impl_->clock.update(out.timestamp_ms, out.frame_number);
    out.status = out.time.usable() ? CaptureStatus::ok : CaptureStatus::bad_time;
    return out;
  } catch (const std::exception& e) {
    try {
      impl_->last_error = e.what();
    } catch (...) {
    }
    out.status = CaptureStatus::sdk_error;
    return out;
  } catch (...) {
    out.status = CaptureStatus::sdk_error;
    return out;
  }
}

const IrIntrinsics& RealSenseIrCamera::intrinsics() const noexcept { return impl_->intrinsics; }
const IrStreamConfig& RealSenseIrCamera::config() const noexcept { return impl_->config; }
const std::string& RealSenseIrCamera::last_error() const noexcept { return impl_->last_error; }
void RealSenseIrCamera::reset_clock() noexcept { impl_->clock.reset(); }

}  // namespace swayless::realsense
