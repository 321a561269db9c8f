// aruco_render — a sequence of camera frames from the independent renderer
// (camera_sim.hpp, not the renderer MarkerTracker's first tests were tuned on),
// written as aruco_replay --load reads it: frame_NNNNN.png + sequence.csv
// (frame,t_s,trolley_mm,truth_relative_mm).
//
//   aruco_render --out DIR                      # clean: no noise, no blur, no vignetting
//   aruco_render --out DIR --camera-like        # vignetting, tilt, 1 ms exposure, shot+read noise, flicker
//   aruco_render --out DIR --k1 -0.08           # with radial lens distortion
//
// The swing is the closed form of eq. 15 under a velocity step V at t = 0 from rest:
// the relative position r = x − x_i obeys r'' + 2ζωn r' + ωn² r = −2ζωn V, r(0) = 0,
// r'(0) = −V, so r(t) = r∞ + e^{−ζωn t}(A cos ωd t + B sin ωd t) with r∞ = −2ζV/ωn,
// A = −r∞, B = (2ζ²V − V)/ωd, ωd = ωn√(1 − ζ²). The trolley is at V·t.
// Exit codes: 0 ok, 2 bad input.

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <string>
#include <swayless/common/errors.hpp>

#include "aruco/camera_sim.hpp"
#include "common/cli.hpp"

int main(int argc, char** argv) {
  using namespace swayless::aruco;
  std::string out;
  double duration = 0.7, rate = 300, wn = 4.273, zeta = 0.01, velocity = 60;
  bool like = false;
  unsigned seed = 1;
  double exposure_ms = -1, pre_roll = 0;
  int exposure_samples = 0;
  std::optional<double> tilt;
  CameraSimConfig c;
  CLI::App app{"Render a marker sequence with the independent camera simulator (for aruco_replay --load)"};
  app.add_option("--out", out, "existing directory for frame_NNNNN.png and sequence.csv")->required();
  app.add_option("--duration", duration, "s")->capture_default_str();
  app.add_option("--rate", rate, "frames per second")->capture_default_str();
  app.add_option("--wn", wn, "natural frequency, rad/s")->capture_default_str();
  app.add_option("--zeta", zeta, "damping ratio")->capture_default_str();
  app.add_option("--velocity", velocity, "trolley step velocity, mm/s")->capture_default_str();
  app.add_flag("--camera-like", like, "vignetting, tilt with the swing, 1 ms exposure, shot and read noise, flicker");
  app.add_option("--k1", c.camera.distortion.k1, "radial distortion k1 (OpenCV's model)");
  app.add_option("--k2", c.camera.distortion.k2, "radial distortion k2");
  app.add_option("--p1", c.camera.distortion.p1, "tangential distortion p1");
  app.add_option("--p2", c.camera.distortion.p2, "tangential distortion p2");
  app.add_option("--pre-roll", pre_roll,
                 "s of still frames before the step (stamped from -PRE_ROLL; the step is at t = 0)")
      ->capture_default_str();
  app.add_option("--exposure-ms", exposure_ms,
                 "exposure time (motion blur), ms, centred on the frame's time stamp (default: 0, --camera-like 1)");
  app.add_option("--exposure-samples", exposure_samples, "sub-frames averaged over the exposure (default 5)");
  app.add_option("--tilt-per-mm", tilt,
                 "in-plane roll of the card, rad per mm of swing (default: 0, --camera-like 1/530)");
  app.add_option("--seed", seed, "noise seed")->capture_default_str();
  if (const auto code = swayless::examples::parse_command_line(app, argc, argv, "aruco_render")) return *code;
  auto fail = [](const std::string& m) { swayless::examples::exit_with_bad_input("aruco_render", m); };
  if (!(duration > 0) || !(rate > 0) || !(wn > 0) || !(zeta >= 0 && zeta < 1))
    fail("--duration, --rate, --wn must be positive and --zeta in [0, 1)");
  using swayless::detail::show_number;
  if (!(pre_roll >= 0 && pre_roll <= 60)) fail("--pre-roll must be in [0, 60] s, got " + show_number(pre_roll));
  if (like) c = camera_like(c);
  if (tilt) {
    if (!std::isfinite(*tilt)) fail("--tilt-per-mm must be finite, got " + show_number(*tilt));
    c.tilt_per_mm = *tilt;
  }
  if (app.count("--exposure-ms")) {
    if (!(exposure_ms >= 0 && exposure_ms < 1000 / rate))
      fail("--exposure-ms must be in [0, " + show_number(1000 / rate) + ") ms (below the frame period at --rate " +
           show_number(rate) + "), got " + show_number(exposure_ms));
    c.exposure_s = exposure_ms * 1e-3;
  }
  if (app.count("--exposure-samples")) {
    if (exposure_samples < 1 || exposure_samples > 200)
      fail("--exposure-samples must be in [1, 200], got " + std::to_string(exposure_samples));
    c.exposure_samples = exposure_samples;
  }
  std::ofstream csv(out + "/sequence.csv");
  if (!csv) fail("cannot write '" + out + "/sequence.csv' (does the directory exist?)");
  csv << "frame,t_s,trolley_mm,truth_relative_mm\n";
  csv.precision(12);
  const double wd = wn * std::sqrt(1 - zeta * zeta), r_inf = -2 * zeta * velocity / wn;
  const double A = -r_inf, B = (2 * zeta * zeta * velocity - velocity) / wd;
  auto swing = [&](double t) {
    return t <= 0 ? 0.0 : r_inf + std::exp(-zeta * wn * t) * (A * std::cos(wd * t) + B * std::sin(wd * t));
  };
  try {
    CameraSimulator sim(c, seed);
    const long still = std::lround(pre_roll * rate), frames = still + std::lround(duration * rate);
    for (long k = 0; k < frames; ++k) {
      const double t = static_cast<double>(k - still) / rate;
      char name[32];
      std::snprintf(name, sizeof name, "frame_%05ld.png", k);
      if (!cv::imwrite(out + "/" + name, sim.render(t, swing))) fail("cannot write '" + out + "/" + name + "'");
      csv << k << ',' << t << ',' << velocity * std::max(t, 0.0) << ',' << swing(t) << '\n';
    }
    std::cout << "aruco_render: " << frames << " frames (" << (like ? "camera-like" : "clean")
              << (c.camera.distortion.none() ? "" : ", distorted") << ") in " << out << "\n";
  } catch (const std::invalid_argument& e) {
    fail(e.what());
  }
  return 0;
}
