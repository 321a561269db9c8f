// pinhole.hpp: pixels → mm on the marker plane, and the absolute payload position.
#include <catch2/catch.hpp>
#include <stdexcept>
#include <string>
#include <swayless/swayless.hpp>

#include "aruco/pinhole.hpp"

using namespace swayless::aruco;
using Catch::Matchers::Contains;

TEST_CASE("pinhole: the rig's numbers", "[aruco][pinhole]") {
  const CameraIntrinsics k;  // D435i left IR, 848×100
  const MarkerPlane p;       // Z = 533 mm, marker 55 mm left of the camera centre at rest
  CHECK(k.fx == 427.3);
  CHECK(k.cx == 422.4);
  CHECK(k.cy == 43.8);
  CHECK(p.depth_mm == 533);
  // At rest the marker centre is at X = −55 mm: u = c_x − 55·f_x/Z.
  const double u_rest = 422.4 - 55 * 427.3 / 533;
  CHECK(column_of_relative_mm(0, k, p) == Approx(u_rest).epsilon(1e-12));
  CHECK(relative_position_mm(u_rest, k, p) == Approx(0).margin(1e-12));
  CHECK(camera_x_mm(u_rest, k, p) == Approx(-55).epsilon(1e-12));
  // One pixel is Z/f_x = 1.247 mm on the marker plane.
  CHECK(relative_position_mm(u_rest + 1, k, p) == Approx(533 / 427.3).epsilon(1e-12));
  CHECK(pixels_of_mm(533 / 427.3, k, p) == Approx(1).epsilon(1e-12));
  CHECK(camera_y_mm(k.cy, k, p) == 0);
}

TEST_CASE("pinhole: inverse and mirrored axis", "[aruco][pinhole]") {
  const CameraIntrinsics k;
  MarkerPlane p;
  for (int sign : {1, -1}) {
    p.axis_sign = sign;
    for (double r = -200; r <= 200; r += 20)
      CHECK(relative_position_mm(column_of_relative_mm(r, k, p), k, p) == Approx(r).margin(1e-9));
  }
  p.axis_sign = -1;  // image +u against the trolley's +x
  CHECK(relative_position_mm(column_of_relative_mm(0, k, p) + 10, k, p) < 0);
}

TEST_CASE("absolute_payload_position: x(t) from rest", "[aruco][pinhole]") {
  // The trolley moved 12 mm; the payload lags 3 mm behind its rest reading of 0.4 mm.
  CHECK(absolute_payload_position(0.4 - 3, 12, 0.4) == Approx(9));
  CHECK(absolute_payload_position(0.4, 0, 0.4) == 0);  // at rest, t = 0: x = 0 as the shaper expects
}

TEST_CASE("absolute_payload_position feeds the shaper the plant's absolute x", "[aruco][pinhole]") {
  // A camera on the trolley sees the relative swing; trolley + swing is the plant's x.
  swayless::LinearModePlant<double> plant(4.273, 0.0);
  const CameraIntrinsics k;
  const MarkerPlane p;
  const double rest = 0.25;  // an uncalibrated rest reading
  for (int i = 0; i < 100; ++i) {
    plant.advance(1.0 / 300, 60);
    const double u = column_of_relative_mm(plant.relative_position() + rest, k, p);
    const double x = absolute_payload_position(relative_position_mm(u, k, p), plant.trolley_position(), rest);
    CHECK(x == Approx(plant.payload_position()).margin(1e-9));
  }
}

TEST_CASE("pinhole: validation names the value", "[aruco][pinhole]") {
  CameraIntrinsics k;
  k.fx = -1;
  CHECK_THROWS_WITH(k.validate(), Contains("fx") && Contains("-1"));
  k = CameraIntrinsics{};
  k.cx = 900;
  CHECK_THROWS_WITH(k.validate(), Contains("cx") && Contains("900"));
  k = CameraIntrinsics{};
  k.height = 0;
  CHECK_THROWS_AS(k.validate(), std::invalid_argument);
  MarkerPlane p;
  p.depth_mm = 0;
  CHECK_THROWS_WITH(p.validate(), Contains("depth_mm") && Contains("0"));
  p = MarkerPlane{};
  p.axis_sign = 2;
  CHECK_THROWS_WITH(p.validate(), Contains("axis_sign") && Contains("2"));
  CHECK_NOTHROW(CameraIntrinsics{}.validate());
  CHECK_NOTHROW(MarkerPlane{}.validate());
}
