#pragma once
/// @file crane_driver/options.hpp
/// crane_driver's command line: Options (the simulated crane and its camera, the
/// camera and drive modes, the outputs; the shaper's flags in `shaper`, those of
/// common/shaper_options.hpp), add_options(), which registers every flag on the
/// CLI::App, and the predicates that tell the modes of crane_driver.cpp's file
/// comment apart.

#include <CLI/CLI.hpp>
#include <cstdint>
#include <optional>
#include <string>

#include "common/shaper_options.hpp"

namespace crane_driver {

/// The simulated crane and its camera; the shaper's options are in `shaper`.
struct Options {
  swayless::examples::ShaperOptions shaper{"crane_driver"};  // --preset default
  /// rad/s; unset: the paper's rig 4.273 (L = 0.53 m) for linear and pendulum,
  /// the default rig's first mode (rig.hpp, 4.3413) for double and single
  std::optional<double> wn;
  double zeta = 0.01;
  double noise = 0;              // mm
  std::optional<double> offset;  // mm, unknown to the estimator
  double outliers = 0;           // fraction of samples with a +-20 mm glitch added
  std::uint64_t seed = 1;
  std::string plant = "linear";
  bool json = false;
  // real rigs
  double initial_swing = 0;              // mm, first mode, at the start
  double swing_phase = 0;                // rad
  std::string rig_damping = "absolute";  // the simulated rig's mechanism
  double frame_drop = 0;                 // probability a frame is lost
  double drive_latency = 0;              // --drive-latency, s: the simulated drive executes every command late
  double quantisation = 0;               // --quantisation: the sensor's step (ManeuverOptions::quantisation)
  double timestamp_jitter = 0;           // --jitter, s: +- uniform time stamp error (ManeuverOptions::timestamp_jitter)
  std::optional<std::string> encoder;    // on|off; unset: on for the rig plants
  // the rig in the loop (full_chain.hpp)
  std::string camera = "none";                   // synthetic | none | video:DIR | realsense
  std::string stepper = "none";                  // sim | none | a serial device's path
  bool dry_run = false;                          // print the SWL1 lines a hardware host would send, open no port
  std::optional<double> travel_min, travel_max;  // mm from the trolley's position at the start
  double wire_error = 0;                         // probability a serial byte is corrupted or dropped
  std::optional<std::string> log_path;
  std::optional<std::string> plot_dir;
  std::optional<std::string> input;  // replay a --log file
  std::optional<double> listen;      // s of idle frames before the move; unset: listen_seconds()
};

/// Registers every flag of crane_driver on `app`, bound to `o` (which must outlive
/// the parse and stay where it is), in the order --help lists them.
void add_options(CLI::App& app, Options& o);

/// --camera video:DIR: a recorded sequence, open loop.
inline bool video_camera(const Options& o) { return o.camera.rfind("video:", 0) == 0; }
inline std::string video_dir(const Options& o) { return o.camera.substr(6); }
/// --stepper PATH: a real drive on a serial port.
inline bool serial_stepper(const Options& o) { return o.stepper != "sim" && o.stepper != "none"; }
/// The modes that would move (or show the lines for) a real trolley: travel limits needed.
inline bool hardware_mode(const Options& o) { return o.dry_run || serial_stepper(o); }
/// The simulated chain of full_chain.hpp (rendered frames and/or the simulated stepper).
inline bool full_chain(const Options& o) { return o.camera == "synthetic" || o.stepper == "sim"; }
/// Seconds of idle camera frames the simulated crane's shaper listens to before the
/// move: --listen, else 1 s with --preset default on the simulated crane (--camera
/// none, --stepper none, not a hardware mode), 0 otherwise.
inline double listen_seconds(const Options& o) {
  if (o.listen) return *o.listen;
  const bool simulated = o.camera == "none" && o.stepper == "none" && !o.dry_run && !o.input;
  return simulated && !o.shaper.paper() && !(o.shaper.config().pre_roll > 0) ? 1.0 : 0.0;
}

/// The rig plants of sim/rig.hpp (--plant double or single).
inline bool rig_plant(const Options& o) { return o.plant == "double" || o.plant == "single"; }

}  // namespace crane_driver
