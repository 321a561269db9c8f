/// @file crane_driver/video.cpp
/// --camera video:DIR: a recorded sequence through the tracker and the shaper, open loop
/// (modes.hpp's run_video()).

#include <algorithm>
#include <cstddef>
#include <optional>
#include <stdexcept>
#include <string>
#include <swayless/swayless.hpp>
#include <vector>

#include "crane_driver/checks.hpp"
#include "crane_driver/exit_codes.hpp"
#include "crane_driver/host_json.hpp"
#include "crane_driver/modes.hpp"
#include "crane_driver/report_json.hpp"
#ifdef SWAYLESS_CRANE_DRIVER_FULL_CHAIN
#include "crane_driver/video_replay.hpp"
#endif

namespace crane_driver {

#ifdef SWAYLESS_CRANE_DRIVER_FULL_CHAIN
namespace {

using swayless::detail::show_number;

/// The recorded camera: the sequence, the frames up to the lock, the tracker against
/// the recording's truth.
nlohmann::json video_camera_json(const Options& o, const swayless::examples::VideoReplayReport& rep) {
  return {{"source", "video"},
          {"dir", video_dir(o)},
          {"frames_in_sequence", rep.frames_in_sequence},
          {"frames", rep.frames},
          {"frames_tracked", rep.frames_tracked},
          {"missed", rep.frames - rep.frames_tracked},
          {"detections", rep.detections},
          {"tracker_offset_mm", num(rep.tracker_mean_error)},
          {"tracker_rms_error_mm", num(rep.tracker_rms_error)}};
}

}  // namespace

nlohmann::json run_video(const Options& o) {
  using namespace swayless;
  ShaperConfig<double> config = o.shaper.config();
  config.offset_known = false;  // the tracker is not calibrated: the mounting offset is fitted
  if (hardware_mode(o) && !o.shaper.command_latency_given()) config.command_latency = 0.05;
  if (hardware_mode(o)) check_travel(o, config);
  std::optional<aruco::RecordedSequence> seq;
  std::optional<RealTimeShaper<double>> shaper_storage;
  examples::VideoReplayReport rep;
  try {
    seq.emplace(video_dir(o));
    // the refined fit keeps every sample up to the lock: as many as the recording has
    // (--sample-rate sized the buffer for the simulated camera)
    if (config.estimator == EstimatorKind::refined) {
      std::size_t n = 0;
      for (const aruco::RecordedFrame& row : seq->rows())
        if (row.t - seq->rows().front().t <= config.pre_roll + config.window_end) ++n;
      config.capacity = std::max(config.capacity, n + 1);
    }
    shaper_storage.emplace(config);
    rep = examples::replay_recorded_frames(*seq, *shaper_storage);
  } catch (const std::invalid_argument& e) {
    fail("--camera " + o.camera + ": " + e.what());
  }
  RealTimeShaper<double>& shaper = *shaper_storage;
  if (shaper.phase() == ShaperPhase::identifying)
    fail("--camera " + o.camera + ": the sequence ends at t = " + show_number(rep.last_t) + " s (" +
         std::to_string(rep.frames) + " frames, " + std::to_string(rep.frames_tracked) +
         " with the marker), before the identification window's end " +
         show_number(config.pre_roll + config.window_end) + " s: no lock");
  const LockInfo<double>& lk = shaper.lock_info();
  std::vector<double> switch_times, velocities;
  if (lk.fault == ShaperFault::ok) {
    switch_times.assign(shaper.switch_times().begin(), shaper.switch_times().end());
    velocities.assign(shaper.velocities().begin(), shaper.velocities().end());
  }
  nlohmann::json j = shaped_schedule_json(lk, shaper.phase(), switch_times, velocities, config);
  j["camera"] = video_camera_json(o, rep);
  j["open_loop"] = true;
  j["host"] = nullptr;
  if (hardware_mode(o)) {
    check_profile_travel(o, switch_times, velocities, config.pre_roll);
    j["host"] = dry_run_json(o, config, lk, switch_times, velocities);
  }
  return j;
}

#else

nlohmann::json run_video(const Options& o) {
  fail("--camera " + o.camera + ": this crane_driver was built without OpenCV (aruco), which reads the frames");
}

#endif

}  // namespace crane_driver
