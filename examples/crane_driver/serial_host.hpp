#pragma once
/// @file crane_driver/serial_host.hpp
/// crane_driver --stepper /dev/ttyX: the host side of SWL1 against a real drive, in
/// wall-clock time, the bytes on a real serial port (SerialPort, 115200 baud 8N1). The
/// frames come from a HostCamera: SimulatedCraneCamera (--camera none: the simulated
/// crane's swing relative to the trolley plus --noise and --offset, at --sample-rate on
/// the wall clock, the trolley following the shaper's commands exactly; a bench test of
/// the drive and the link) or, in a build with librealsense, RealSenseHostCamera
/// (--camera realsense: the D435i's IR frames through MarkerTracker, the trolley's
/// position dead-reckoned from the commands).
///
/// A HostCamera has `std::optional<HostFrame> next(double commanded_velocity)` (blocks
/// until the next frame; nullopt: the camera failed, `failure()` says why) and
/// `double rate() const` (frames per second).
///
/// The host does what full_chain.hpp's does, on the wall clock: Z before the move, V at
/// the step (t = pre-roll), a Q heartbeat every `heartbeat` s while the trolley moves, the
/// schedule (S … E) at the lock after checking that it stays within the travel limits
/// (else X and a refusal), X on a shaper fault, and a final Q for the drive's position.
/// StepperLink's ack timeout is 50 ms with 2 retries (stepper/link.hpp): a line not
/// acknowledged ends the host's part (it stops talking; the firmware's watchdog brings
/// the trolley to rest within 200 ms).
///
/// With a declared drive acceleration the first step's ramp is a few V lines at its
/// knots (StepperLink::first_step_rates; the host sleeps to each knot's wall-clock time
/// from the step's), the schedule is the ramped one (RampedProfile; its positions are
/// moving averages of the staircase's, so the staircase's travel check covers it), and a
/// schedule longer than the firmware's buffer is streamed: pump() before every heartbeat.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>
#include <string_view>
#include <swayless/swayless.hpp>
#include <thread>
#include <utility>
#include <vector>

#include "crane_driver/hardware.hpp"
#include "stepper/link.hpp"
#include "stepper/serial_port.hpp"
#ifdef SWAYLESS_CRANE_DRIVER_REALSENSE
#include "aruco/marker_tracker.hpp"
#include "realsense/ir_camera.hpp"
#endif

namespace swayless::examples {

/// One frame for the host: its time (s on the camera's clock, 0 at the first frame), the
/// swing reading relative to the trolley (mm; NaN: lost) and the trolley's position the
/// shaper is told (mm).
struct HostFrame {
  double t = 0;
  double relative = std::numeric_limits<double>::quiet_NaN();
  double trolley = 0;
};

/// --camera none: the simulated crane, one frame every 1/rate s of wall-clock time from
/// the first call; the trolley moves at the commanded velocity between frames.
template <typename Plant>
class SimulatedCraneCamera {
 public:
  SimulatedCraneCamera(Plant plant, double rate, double noise, double offset, std::uint64_t seed)
      : plant_(std::move(plant)), rate_(rate), noise_(noise), offset_(offset), rng_(seed) {
    validate::positive("serial host", "sample_rate", rate);
  }
  double rate() const noexcept { return rate_; }
  std::optional<HostFrame> next(double velocity) {
    using clock = std::chrono::steady_clock;
    const double t = static_cast<double>(k_) / rate_;
    if (k_ == 0) t0_ = clock::now();
    std::this_thread::sleep_until(t0_ + std::chrono::duration_cast<clock::duration>(std::chrono::duration<double>(t)));
    max_lateness_ = std::max(max_lateness_, std::chrono::duration<double>(clock::now() - t0_).count() - t);
    if (k_ > 0) plant_.advance(1.0 / rate_, velocity);
    ++k_;
    HostFrame f;
    f.t = t;
    f.trolley = plant_.trolley_position();
    f.relative = plant_.relative_position() + offset_ + noise_ * gauss_(rng_);
    return f;
  }
  std::string failure() const { return std::string(); }
  /// s: the worst frame handled after its time (the host's transactions delay frames)
  double max_lateness() const noexcept { return max_lateness_; }
  const Plant& plant() const noexcept { return plant_; }

 private:
  Plant plant_;
  double rate_, noise_, offset_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> gauss_{0.0, 1.0};
  std::size_t k_ = 0;
  std::chrono::steady_clock::time_point t0_;
  double max_lateness_ = 0;
};

struct SerialHostOptions {
  std::string port;
  int baud = 115200;
  double heartbeat = 0.03;  ///< s between Q lines while the trolley moves
  TravelLimits travel;
};

/// A LineTransport that keeps every line written.
class LoggingTransport final : public stepper::LineTransport {
 public:
  explicit LoggingTransport(stepper::LineTransport& inner) : inner_(inner) {}
  void write_line(std::string_view line) override {
    written_.emplace_back(line);
    inner_.write_line(line);
  }
  std::optional<std::string> read_line(std::chrono::milliseconds timeout) override { return inner_.read_line(timeout); }
  const std::vector<std::string>& written() const noexcept { return written_; }

 private:
  stepper::LineTransport& inner_;
  std::vector<std::string> written_;
};

struct SerialHostReport {
  std::vector<HostLine> lines;  ///< every line written but the heartbeats (retries included), t on the host's clock
  std::size_t heartbeats = 0, heartbeats_failed = 0, retries = 0;
  std::size_t frames = 0, frames_tracked = 0;
  std::optional<stepper::Message> final_query;  ///< P t_us position state, if answered
  std::int64_t scheduled_steps = 0;
  std::string stop_reason;     ///< empty: the schedule ran to its end
  std::string travel_refusal;  ///< non-empty: the schedule left the travel limits (X was sent)
};

/// Runs one maneuver against the drive on o.port with the frames of `camera` (file
/// comment); `r` gets the lock and the schedule as simulate_maneuver fills them.
/// @throws std::system_error if the port cannot be opened or configured (naming it),
///         std::invalid_argument on bad options.
template <typename Camera>
SerialHostReport run_serial_host(Camera& camera, const ShaperConfig<double>& config, const SerialHostOptions& o,
                                 ManeuverResult<double>& r) {
  using namespace swayless::stepper;
  using clock = std::chrono::steady_clock;
  RealTimeShaper<double> shaper(config);
  SerialPort port(o.port, o.baud);
  LoggingTransport io(port);
  LinkConfig lc;  // 50 ms ack timeout, 2 retries
  StepperLink link(io, lc);
  SerialHostReport rep;
  const auto t0 = clock::now();  // the host's clock (the lines' times) starts at Z
  auto now_s = [&] { return std::chrono::duration<double>(clock::now() - t0).count(); };
  bool link_alive = true;
  // Every line but a heartbeat is logged; a command that is not acknowledged ends the
  // host's part, a heartbeat that is not is only counted.
  auto transact = [&](const char* event, auto&& call, bool critical = true) {
    if (!link_alive) return false;
    const std::size_t before = io.written().size();
    const double sent_at = now_s();
    bool ok = true;
    try {
      call();
    } catch (const std::runtime_error& e) {
      ok = false;
      if (critical) {
        link_alive = false;
        if (rep.stop_reason.empty()) rep.stop_reason = std::string("link: ") + e.what();
      } else {
        ++rep.heartbeats_failed;
      }
    }
    if (critical)
      for (std::size_t i = before; i < io.written().size(); ++i) rep.lines.push_back({sent_at, event, io.written()[i]});
    return ok;
  };
  transact("zero", [&] { link.zero(); });
  double trolley_v = 0, last_heartbeat = 0, step_at = 0;
  const double frame_s = 1.0 / camera.rate();
  const std::vector<RateKnot> first_step = link.first_step_rates(
      shaper.first_step_velocity(), shaper.ramp_time(), config.drive_acceleration ? shaper.first_ramp_time() : 0.0);
  std::size_t next_knot = 1;
  bool v_sent = false, schedule_sent = false, stop_sent = false, completed = false;
  const std::size_t max_frames = static_cast<std::size_t>(
      (validate::move_time("serial host", config.distance, config.v_max) * 4 + config.pre_roll + 30) * camera.rate());
  ShaperPhase phase = shaper.phase();
  for (std::size_t k = 0; k <= max_frames && link_alive; ++k) {
    const std::optional<HostFrame> f = camera.next(trolley_v);
    if (!f) {
      if (rep.stop_reason.empty()) rep.stop_reason = "camera: " + camera.failure();
      if (v_sent) transact("stop", [&] { link.stop(); });
      break;
    }
    if (!v_sent && f->t >= config.pre_roll - 1e-9) {
      v_sent = true;
      step_at = now_s();
      transact("step", [&] { link.set_rate(first_step.front().millisteps_per_s); });
    }
    // the first step's ramp: each V at its knot, by the host's clock from the step's V
    while (v_sent && !stop_sent && next_knot < first_step.size() &&
           step_at + 1e-6 * static_cast<double>(first_step[next_knot].t_us) < now_s() + frame_s) {
      const RateKnot k = first_step[next_knot++];
      std::this_thread::sleep_until(t0 + std::chrono::duration_cast<clock::duration>(std::chrono::duration<double>(
                                             step_at + 1e-6 * static_cast<double>(k.t_us))));
      transact("step", [&] { link.set_rate(k.millisteps_per_s); });
    }
    ++rep.frames;
    double measured = std::numeric_limits<double>::quiet_NaN();
    if (std::isfinite(f->relative)) {
      ++rep.frames_tracked;
      measured = f->trolley + f->relative;
    }
    const ShaperCommand<double> c = shaper.update(f->t, measured, f->trolley);
    trolley_v = c.velocity;
    r.final_trolley_position = f->trolley;
    if (c.phase != phase) {
      phase = c.phase;
      if (phase == ShaperPhase::shaping && !schedule_sent) {
        schedule_sent = true;
        const Profile<double> from_step = schedule_from_step(
            std::vector<double>(shaper.switch_times().begin(), shaper.switch_times().end()),
            std::vector<double>(shaper.velocities().begin(), shaper.velocities().end()), config.pre_roll);
        if (const auto bad =
                travel_violation(o.travel, staircase_from_start(from_step, config.pre_roll), "the shaped profile")) {
          rep.travel_refusal = *bad;
          stop_sent = true;
          transact("stop", [&] { link.stop(); });
          break;
        }
        if (config.drive_acceleration)  // the drive's ramps, streamed if longer than its buffer
          transact("schedule", [&] {
            rep.scheduled_steps =
                link.send_schedule(RampedProfile<double>(from_step, shaper.ramp_time(), shaper.first_ramp_time()));
          });
        else
          transact("schedule", [&] { rep.scheduled_steps = link.send_schedule(from_step); });
      }
      if (phase == ShaperPhase::faulted && !stop_sent) {
        stop_sent = true;
        if (rep.stop_reason.empty()) rep.stop_reason = std::string("shaper: ") + describe(shaper.fault());
        transact("stop", [&] { link.stop(); });
      }
    }
    if (stop_sent) break;
    if (schedule_sent && f->t >= shaper.end_time()) {
      completed = link_alive;
      break;
    }
    if (v_sent && now_s() - last_heartbeat >= o.heartbeat) {
      last_heartbeat = now_s();
      ++rep.heartbeats;
      if (link.pending_segments() > 0) transact("schedule", [&] { (void)link.pump(); });
      transact(
          "heartbeat", [&] { (void)link.query(); }, false);
    }
  }
  if (!completed && rep.stop_reason.empty() && rep.travel_refusal.empty())
    rep.stop_reason = "the move did not end within its frame budget";
  // the drive's own account: where it is, in what state
  if (link_alive) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    try {
      rep.final_query = link.query();
    } catch (const std::runtime_error& e) {
      if (rep.stop_reason.empty()) rep.stop_reason = std::string("link: the final query: ") + e.what();
    }
  }
  rep.retries = link.retries_used();
  r.lock = shaper.lock_info();
  r.phase = shaper.phase();
  if (shaper.fault() == ShaperFault::ok && shaper.lock_info().locked) {
    r.switch_times.assign(shaper.switch_times().begin(), shaper.switch_times().end());
    r.velocities.assign(shaper.velocities().begin(), shaper.velocities().end());
  }
  r.end_time = completed ? shaper.end_time() : 0.0;
  return rep;
}

#ifdef SWAYLESS_CRANE_DRIVER_REALSENSE
/// --camera realsense: the D435i's left IR stream (realsense/ir_camera.hpp, the rig's
/// 848×100 Y8 at 300 fps) through MarkerTracker with the stream's own intrinsics, the
/// marker plane at 533 mm, not calibrated (the shaper fits the offset). Frames whose
/// stamp the SDK's clock rejects are skipped; a timeout or an SDK error fails the camera.
/// The trolley's position is dead-reckoned from the commanded velocities (the drive
/// follows them; the shaper's trolley input).
class RealSenseHostCamera {
 public:
  /// @throws std::runtime_error from the SDK (no camera, the mode not available).
  RealSenseHostCamera() : camera_(realsense::IrStreamConfig{}), tracker_(tracker_config(camera_)) {}
  double rate() const { return static_cast<double>(camera_.config().fps); }
  std::optional<HostFrame> next(double velocity) {
    for (;;) {
      const realsense::IrFrame f = camera_.next();
      if (f.status == realsense::CaptureStatus::timeout) {
        failure_ = "no frame within " + std::to_string(camera_.config().timeout_ms) + " ms";
        return std::nullopt;
      }
      if (f.status == realsense::CaptureStatus::sdk_error) {
        failure_ = "librealsense: " + camera_.last_error();
        return std::nullopt;
      }
      if (!f.ok()) continue;  // a rejected stamp: skip the frame
      HostFrame h;
      h.t = f.time.t;
      trolley_ += velocity * (h.t - last_t_);
      last_t_ = h.t;
      h.trolley = trolley_;
      const aruco::MarkerObservation obs = tracker_.track(f.image);
      if (obs.detected()) h.relative = obs.relative_mm;
      return h;
    }
  }
  std::string failure() const { return failure_; }

 private:
  static aruco::TrackerConfig tracker_config(const realsense::RealSenseIrCamera& camera) {
    aruco::TrackerConfig tc;
    tc.camera = realsense::to_camera_intrinsics(camera.intrinsics());
    tc.plane.rest_offset_mm = 0;  // not calibrated: the shaper estimates the offset
    return tc;
  }
  realsense::RealSenseIrCamera camera_;
  aruco::MarkerTracker tracker_;
  double trolley_ = 0, last_t_ = 0;
  std::string failure_;
};
#endif

}  // namespace swayless::examples
