// The SDK-free parts of the RealSense adapter: config, intrinsics, FrameClock.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "realsense/ir_stream.hpp"

using namespace swayless::realsense;
using Catch::Matchers::Contains;

TEST_CASE("realsense: the rig's defaults", "[realsense]") {
  const IrStreamConfig c;
  CHECK(c.width == 848);
  CHECK(c.height == 100);
  CHECK(c.fps == 300);
  CHECK(c.ir_index == 1);  // left imager
  CHECK_FALSE(c.emitter_enabled);
  CHECK_NOTHROW(c.validate());
  const IrIntrinsics k;
  CHECK(k.fx == 427.3);
  CHECK(k.ppx == 422.4);
  CHECK(k.ppy == 43.8);
  const auto cam = to_camera_intrinsics(k);
  CHECK(cam.cx == 422.4);
  CHECK(cam.cy == 43.8);
  CHECK(cam.width == 848);
}

TEST_CASE("realsense: validation names the value", "[realsense]") {
  IrStreamConfig c;
  c.fps = 400;
  CHECK_THROWS_WITH(c.validate(), Contains("fps") && Contains("400"));
  c = IrStreamConfig{};
  c.ir_index = 3;
  CHECK_THROWS_WITH(c.validate(), Contains("ir_index") && Contains("3"));
  c = IrStreamConfig{};
  c.width = 0;
  CHECK_THROWS_WITH(c.validate(), Contains("width"));
  c = IrStreamConfig{};
  c.timeout_ms = 0;
  CHECK_THROWS_AS(c.validate(), std::invalid_argument);
  IrIntrinsics k;
  k.coeffs[0] = 0.1;
  k.model = DistortionModel::inverse_brown_conrady;
  CHECK_THROWS_WITH(to_camera_intrinsics(k), Contains("distortion") && Contains("inverse Brown-Conrady"));
  k.model = DistortionModel::kannala_brandt4;
  CHECK_THROWS_WITH(to_camera_intrinsics(k), Contains("Kannala-Brandt4"));
  k.model = DistortionModel::none;  // coefficients with "no" model: refused too
  CHECK_THROWS_WITH(to_camera_intrinsics(k), Contains("none"));
  k = IrIntrinsics{};
  k.coeffs[1] = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH(to_camera_intrinsics(k), Contains("k2"));
  k = IrIntrinsics{};
  k.fx = 0;
  CHECK_THROWS_WITH(to_camera_intrinsics(k), Contains("fx"));
  CHECK_THROWS_WITH(FrameClock(0), Contains("fps"));
}

TEST_CASE("realsense: a Brown-Conrady stream's distortion goes to the tracker", "[realsense]") {
  IrIntrinsics k;
  k.model = DistortionModel::brown_conrady;
  k.coeffs = {-0.08, 0.01, 0.001, -0.002, 0.003};
  for (DistortionModel m : {DistortionModel::brown_conrady, DistortionModel::modified_brown_conrady}) {
    k.model = m;
    const auto cam = to_camera_intrinsics(k);
    CHECK(cam.distortion.k1 == -0.08);
    CHECK(cam.distortion.k2 == 0.01);
    CHECK(cam.distortion.p1 == 0.001);
    CHECK(cam.distortion.p2 == -0.002);
    CHECK(cam.distortion.k3 == 0.003);
    CHECK_FALSE(cam.distortion.none());
  }
  // A zero-coefficient stream is distortion-free whatever its model says.
  for (DistortionModel m : {DistortionModel::none, DistortionModel::inverse_brown_conrady, DistortionModel::ftheta}) {
    IrIntrinsics z;
    z.model = m;
    CHECK(to_camera_intrinsics(z).distortion.none());
  }
}

TEST_CASE("FrameClock: ms stamps to seconds since the first frame", "[realsense]") {
  FrameClock clock(300);
  const double t0 = 123456.789;  // the camera clock does not start at 0
  FrameTime r = clock.update(t0, 1000);
  CHECK(r.status == FrameTimeStatus::ok);
  CHECK(r.t == 0);
  for (int k = 1; k <= 300; ++k) {
    r = clock.update(t0 + k * 1000.0 / 300, 1000 + static_cast<unsigned>(k));
    REQUIRE(r.status == FrameTimeStatus::ok);
  }
  CHECK(r.t == Approx(1.0).margin(1e-9));
  // two frames lost: the frame counter says so, t stays the camera's
  r = clock.update(t0 + 303 * 1000.0 / 300, 1303);
  CHECK(r.status == FrameTimeStatus::dropped);
  CHECK(r.dropped == 2);
  CHECK(r.usable());
  CHECK(r.t == Approx(1.01).margin(1e-9));
  CHECK(clock.dropped_total() == 2);
  // a repeated or earlier stamp is rejected and does not move the clock
  r = clock.update(t0 + 303 * 1000.0 / 300, 1304);
  CHECK(r.status == FrameTimeStatus::non_monotonic);
  CHECK_FALSE(r.usable());
  r = clock.update(t0, 1305);
  CHECK(r.status == FrameTimeStatus::non_monotonic);
  r = clock.update(std::numeric_limits<double>::quiet_NaN(), 1306);
  CHECK(r.status == FrameTimeStatus::invalid);
  r = clock.update(t0 + 304 * 1000.0 / 300, 1307);
  CHECK(r.usable());
  CHECK(r.t == Approx(304.0 / 300).margin(1e-9));
  // without frame numbers, drops are inferred from the gap
  FrameClock bare(300);
  bare.update(0);
  CHECK(bare.update(3.3333).status == FrameTimeStatus::ok);
  const FrameTime g = bare.update(3.3333 + 4 * 3.3333);
  CHECK(g.status == FrameTimeStatus::dropped);
  CHECK(g.dropped == 3);
  bare.reset();
  CHECK(bare.update(5000).t == 0);
}
