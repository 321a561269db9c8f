#pragma once
/// @file crane_driver/full_chain.hpp
/// The whole rig in the loop, in simulated time (crane_driver's default):
///
///   plant → rendered 848×100 IR frames (aruco/camera_sim.hpp: sub-pixel motion,
///   1 ms exposure blur, shot and read noise, the camera 55 mm beside the marker)
///   → MarkerTracker (uncalibrated: the 55 mm is an unknown offset to the shaper)
///   → RealTimeShaper → SWL1 lines over a real pseudo-terminal (pty_tunnel.hpp)
///   → the stepper firmware's own C core (stepper_sim.hpp) → STEP pulses
///   → the trolley → plant.
///
/// The trolley follows the firmware's position reference smoothly (its velocity is
/// swl1_reference_rate: a motor with a load does not jerk at every step); the encoder
/// the shaper reads is the step count (0.1 mm per step). The host does what a rig's
/// host does (stepper/link.hpp): Z before the move, V timed so that its '\n' reaches
/// the device at the step (the device clock starts there), heartbeats (Q) every
/// `heartbeat` s while the trolley moves, the schedule (S … E) at the lock, X on a
/// shaper fault. A line that is not acknowledged after the link's retries ends the
/// host's part: it stops talking, and the firmware's watchdog brings the trolley to
/// rest 200 ms later. Every run therefore completes or stops at rest with a reason.
///
/// With a declared drive acceleration (ShaperConfig::drive_acceleration) the drive
/// executes RampedProfile(schedule, ramp_time, first_ramp_time): the first step's ramp
/// is a few V lines, each timed to reach the device at a knot of the ramp as
/// to_step_segments cuts it (so the schedule, which cuts it the same way, takes over
/// within a fraction of a step), and the ramped schedule is more segments than the
/// firmware buffers, so it is streamed (StepperLink::pump at every heartbeat).

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>
#include <swayless/swayless.hpp>
#include <type_traits>
#include <vector>

#include "aruco/camera_sim.hpp"
#include "aruco/marker_tracker.hpp"
#include "crane_driver/payload_imu.hpp"
#include "stepper/link.hpp"
#include "stepper/pty_tunnel.hpp"

namespace swayless::examples {

struct FullChainOptions {
  bool camera = true;           ///< frames and the tracker; false: the exact swing plus Gaussian `noise`
  double noise = 0;             ///< mm, without the camera
  double offset = 0;            ///< mm added to every reading without the camera
  double sample_rate = 300;     ///< frames per second
  double frame_drop = 0;        ///< probability a frame is lost
  double timestamp_jitter = 0;  ///< s, ± uniform error of each frame's stamp
  double wire_error = 0;        ///< probability that a byte on the serial line is corrupted or dropped (half each)
  double heartbeat = 0.03;      ///< s between the host's Q lines while the trolley moves
  std::uint64_t seed = 1;
  bool record = true;  ///< keep the per-frame trace
};

/// What the chain adds to a ManeuverResult.
struct FullChainReport {
  std::int64_t pin_steps = 0;        ///< net STEP pulses (the firmware's position)
  std::int64_t scheduled_steps = 0;  ///< the schedule's total (E), 0 if none was sent
  std::size_t pulses = 0;            ///< STEP pulses issued
  std::size_t frames = 0, frames_tracked = 0, frames_lost = 0;
  std::size_t detections = 0;                                            ///< frames on which the detector ran
  double tracker_rms_error = std::numeric_limits<double>::quiet_NaN();   ///< mm, reading − true swing − its mean
  double tracker_mean_error = std::numeric_limits<double>::quiet_NaN();  ///< mm: the offset the shaper saw
  std::size_t link_lines = 0, link_retries = 0;
  std::size_t heartbeats_failed = 0;  ///< Q lines not acknowledged (not fatal)
  std::uint64_t pty_bytes = 0;
  std::string pty_name;
  std::string stop_reason;  ///< empty: the move completed
  int device_state = 0;     ///< Q's state at the end (0 idle, 2 schedule, 3 stopped, 4 watchdog, 5 underrun)
  double step_time = 0;     ///< s of simulated time when V reached the device (the step)
  std::uint32_t watchdog_stops = 0;
  std::uint32_t underrun_stops = 0;   ///< a streamed schedule's segments came too late
  std::size_t segments_streamed = 0;  ///< S lines sent after E (a streamed schedule)
  /// A 48 Hz IMU on the payload (horizontal acceleration, mm/s², over 1 ms) for 10 s
  /// from when the trolley has come to rest (crane_driver --plot).
  std::vector<double> imu_after_move;
};

namespace detail {

/// Relative swing velocity r' of a plant (payload minus trolley).
template <typename Plant>
double relative_velocity(const Plant& p, double trolley_velocity) {
  return static_cast<double>(p.payload_velocity()) - trolley_velocity;
}

/// The residual after the trolley has come to rest (as simulate_maneuver measures it).
template <typename Plant>
void measure_residual(Plant& plant, ManeuverResult<double>& r, bool completed) {
  if (completed)
    r.mode_residual[0] = free_vibration_amplitude(plant.relative_position(), plant.payload_velocity(),
                                                  static_cast<double>(plant.wn()), static_cast<double>(plant.zeta()));
  r.residual_amplitude = observe_residual(plant, 0.0, 5e-4);
}
inline void measure_residual(RigPlant<double>& plant, ManeuverResult<double>& r, bool) {
  plant.advance(5e-4, 0.0);  // as RigDrive::finish: after the first observation step
  const std::array<double, 2> a = plant.rig().modal_amplitudes();
  r.mode_residual[0] = a[0];
  if (plant.rig().linearisation().mode_count() > 1) r.mode_residual[1] = a[1];
  r.residual_amplitude = observe_residual(plant, 0.0, 5e-4);
}

}  // namespace detail

/// Runs one maneuver through the whole chain (file comment) on `plant` (at rest at
/// t = 0, or swinging) with the shaper's `config` (with a declared drive acceleration
/// the firmware executes the ramps, streamed). Fills the same ManeuverResult as
/// simulate_maneuver, its trace in the shaper's time (0 = its start).
/// @throws std::invalid_argument on options the chain cannot run;
///         std::runtime_error if the pty fails.
template <typename Plant>
ManeuverResult<double> run_full_chain(Plant plant, const ShaperConfig<double>& config, const FullChainOptions& o,
                                      FullChainReport& report) {
  using namespace swayless::stepper;
  constexpr const char* who = "full chain";
  // The trolley follows the firmware's reference, which already has the drive's ramps
  // (file comment): a rig plant's own drive model would ramp them a second time.
  if constexpr (std::is_same_v<Plant, RigPlant<double>>) plant.set_drive_acceleration(0.0);
  validate::positive(who, "sample_rate", o.sample_rate);
  if (!(o.wire_error >= 0 && o.wire_error < 1)) validate::fail(who, "wire_error", "be in [0, 1)", o.wire_error);
  if (!(o.frame_drop >= 0 && o.frame_drop < 1)) validate::fail(who, "frame_drop", "be in [0, 1)", o.frame_drop);
  const double h = 1.0 / o.sample_rate;
  if (!(o.timestamp_jitter >= 0 && 2 * o.timestamp_jitter < h))
    validate::fail(who, "timestamp_jitter (s)", "be >= 0 and below half the frame interval", o.timestamp_jitter);
  RealTimeShaper<double> shaper(config);

  // --- the camera and the tracker ---
  std::optional<aruco::CameraSimulator> camera;
  std::optional<aruco::MarkerTracker> tracker;
  if (o.camera) {
    aruco::CameraSimConfig cc = aruco::camera_like();
    // 2 canvas pixels per image pixel: the tracker's error stays at ≈ 0.006 mm rms (as
    // with 4, measured), and a frame renders in about half the time
    cc.supersample = 2;
    camera.emplace(cc, static_cast<unsigned>(o.seed * 2654435761u + 17u));
    aruco::TrackerConfig tc;
    tc.camera = cc.camera;
    tc.plane.depth_mm = cc.depth_mm;
    tc.plane.rest_offset_mm = 0;  // not calibrated: the shaper estimates the offset
    tc.marker_id = cc.marker_id;
    tc.marker_side_mm = cc.marker_side_mm;
    tracker.emplace(tc);
  }

  // --- the stepper behind the pty ---
  PtyStepperSim device;
  if (!device.ok()) throw std::runtime_error("full chain: the firmware core rejected its default limits");
  // The ack timeout, in simulated time: a reply is a line time (≈ 3 ms at 115200 baud) after
  // the line; 10 ms, and up to 6 retries, fit a corrupted schedule into the ≈ 0.14 s between
  // the lock and the first switch (the device refuses E once its reference has moved on).
  device.set_reply_wait(std::chrono::milliseconds(10));
  if (o.wire_error > 0) device.set_noise(WireNoise{o.wire_error / 2, o.wire_error / 2, o.seed ^ 0x5eedULL});
  LinkConfig lc;
  lc.ack_timeout = std::chrono::milliseconds(60000);  // wall clock: only the simulated wait counts
  lc.retries = 6;
  StepperLink link(device, lc);
  report.pty_name = device.tunnel().slave_name();
  const double steps_per_mm = lc.geometry.steps_per_unit();

  ManeuverResult<double> r;
  bool link_alive = true;
  // A command that is not acknowledged ends the host's part (it stops talking: the
  // firmware's watchdog stops the trolley); a heartbeat that is not is only counted (the
  // device saw the line if only its reply was lost, and the next heartbeat follows).
  auto transact = [&](auto&& call, bool critical = true) {
    if (!link_alive) return false;
    try {
      call();
      ++report.link_lines;
      return true;
    } catch (const std::runtime_error& e) {
      if (!critical) {
        ++report.heartbeats_failed;
        return false;
      }
      link_alive = false;
      if (report.stop_reason.empty()) report.stop_reason = std::string("link: ") + e.what();
      return false;
    }
  };
  transact([&] { link.zero(); });
  // The step: V's '\n' reaches the device at s_step (µs of simulated time) unless the
  // line has to be retried. Where it really started, the host learns as a rig's host
  // would: Q's reply carries the device clock (0 at the step) at the Q's arrival.
  const double v_first = shaper.first_step_velocity();
  // The first step as V lines: one, or with a declared drive acceleration the knots of
  // its ramp (file comment), then its level.
  const double tau = shaper.ramp_time(), tau0 = shaper.first_ramp_time();
  const std::vector<RateKnot> first_step = link.first_step_rates(v_first, tau, config.drive_acceleration ? tau0 : 0.0);
  std::size_t next_ramp_v = 1;
  const std::string v_line = encode_velocity(link.last_seq() + 1, first_step.front().millisteps_per_s);
  const double v_line_us = static_cast<double>(v_line.size()) * device.byte_us();
  double s0 = std::ceil(device.now_us()) + 1000.0;  // µs: the shaper's start
  const double s_step_planned = std::ceil(s0 + 1e6 * config.pre_roll + v_line_us);
  const double s_v = s_step_planned - v_line_us;  // µs: the V line starts
  if (config.pre_roll > 0) s0 = s_step_planned - 1e6 * config.pre_roll;
  bool v_sent = false, step_late = false;
  auto send_v = [&] {
    device.advance_to(s_v);
    v_sent = true;
    if (!transact([&] { link.set_rate(first_step.front().millisteps_per_s); })) return;
    std::optional<Message> p;
    transact([&] { p = link.query(); });
    if (!p) return;
    const double s_step = device.last_newline_us() - static_cast<double>(p->args.at(0));
    report.step_time = 1e-6 * s_step;
    if (config.pre_roll <= 0) {
      s0 = s_step;  // no frame yet: the shaper's clock starts at the real step
    } else if (std::abs(s_step - s_step_planned) > 100.0) {
      // the shaper has watched the pre-roll on its own clock: a step off by more than
      // the drive's timing tolerance would put every switch off by as much
      step_late = true;
      if (report.stop_reason.empty())
        report.stop_reason = "link: the step reached the drive " +
                             swayless::detail::show_number(1e-3 * (s_step - s_step_planned)) +
                             " ms after the pre-roll's end (V was retried)";
    }
  };
  if (config.pre_roll <= 0) send_v();

  // The trolley's velocity (mm/s) from the device's rate log, in shaper time.
  const auto& rates = device.rate_changes();
  std::size_t rate_index = 0;
  double trolley_v = 0, plant_time = 0;
  auto advance_plant = [&](double t) {  // shaper time
    while (plant_time < t) {
      double next = t;
      if (rate_index < rates.size()) next = std::min(next, (rates[rate_index].t_us - s0) * 1e-6);
      if (next > plant_time) {
        plant.advance(next - plant_time, trolley_v);
        plant_time = next;
      }
      while (rate_index < rates.size() && (rates[rate_index].t_us - s0) * 1e-6 <= plant_time) {
        trolley_v = rates[rate_index].steps_per_s / steps_per_mm;
        r.max_abs_drive_velocity = std::max(r.max_abs_drive_velocity, std::abs(trolley_v));
        ++rate_index;
      }
      if (next >= t) break;
    }
  };
  // The encoder: net steps issued up to shaper time t.
  const auto& pulses = device.steps();
  std::size_t pulse_index = 0;
  std::int64_t encoder_steps = 0;
  auto encoder_at = [&](double t) {
    while (pulse_index < pulses.size() && (pulses[pulse_index].t_us - s0) * 1e-6 <= t)
      encoder_steps += pulses[pulse_index++].direction;
    return static_cast<double>(encoder_steps) / steps_per_mm;
  };

  std::mt19937_64 rng(o.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::mt19937_64 frame_rng(o.seed ^ 0x9e3779b97f4a7c15ULL);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double direction = config.distance > 0 ? 1.0 : -1.0;
  double error_sum = 0, error_sq = 0;
  ShaperPhase phase = shaper.phase();
  bool schedule_sent = false, completed = false, stop_sent = false;
  double last_heartbeat = 0, end_time = 0;
  const std::size_t max_frames = static_cast<std::size_t>(
      (validate::move_time(who, config.distance, config.v_max) * 4 + config.pre_roll + 30) * o.sample_rate);

  for (std::size_t k = 0;; ++k) {
    if (k > max_frames) throw std::logic_error("full chain: the move did not end within its frame budget");
    const double t = static_cast<double>(k) * h;  // the frame is taken at t (shaper time)
    const double s = s0 + 1e6 * t;
    if (!v_sent && s >= s_v) {
      send_v();
      if (step_late && !stop_sent) {
        stop_sent = true;
        transact([&] { link.stop(); });
      }
    }
    // the first step's ramp: each V's '\n' at its knot (the step at report.step_time)
    while (v_sent && link_alive && !stop_sent && next_ramp_v < first_step.size()) {
      const RateKnot& rv = first_step[next_ramp_v];
      const double line_us =
          static_cast<double>(encode_velocity(link.last_seq() + 1, rv.millisteps_per_s).size()) * device.byte_us();
      const double at = 1e6 * report.step_time + static_cast<double>(rv.t_us) - line_us;
      if (at > s) break;
      device.advance_to(std::max(device.now_us(), at));
      ++next_ramp_v;
      transact([&] { link.set_rate(rv.millisteps_per_s); });
    }
    device.advance_to(s);
    // a late heartbeat or schedule may have run the device past s: the plant follows the log
    advance_plant(t);
    const double trolley_enc = encoder_at(t);
    const double rel = plant.relative_position();
    double measured = std::numeric_limits<double>::quiet_NaN();
    const bool lost = o.frame_drop > 0 && unit(frame_rng) < o.frame_drop;
    double stamp = t;
    if (o.timestamp_jitter > 0 && k > 0) stamp = t + o.timestamp_jitter * (2 * unit(frame_rng) - 1);
    ++report.frames;
    if (lost) {
      ++report.frames_lost;
      ++r.dropped_frames;
    } else if (o.camera) {
      const double rel_v = detail::relative_velocity(plant, trolley_v);
      const cv::Mat frame = camera->render(t, [&](double tau) { return rel + rel_v * (tau - t); });
      const aruco::MarkerObservation obs = tracker->track(frame);
      if (obs.detector_ran) ++report.detections;
      if (obs.detected()) {
        ++report.frames_tracked;
        measured = trolley_enc + obs.relative_mm;
        const double e = obs.relative_mm - rel;
        error_sum += e;
        error_sq += e * e;
      }
    } else {
      measured = trolley_enc + rel + o.offset + o.noise * gauss(rng);
      ++report.frames_tracked;
    }
    const ShaperCommand<double> c = shaper.update(stamp, measured, trolley_enc);
    r.max_abs_command = std::max(r.max_abs_command, std::abs(c.velocity));
    if (direction * c.velocity < 0) ++r.wrong_sign_commands;
    if (o.record) {
      auto& tr = r.trace;
      const auto& e = shaper.pointwise_estimator().estimate();
      tr.t.push_back(stamp);
      tr.measured.push_back(measured);
      tr.payload.push_back(plant.payload_position());
      tr.trolley.push_back(trolley_enc);
      tr.command.push_back(c.velocity);
      tr.wn.push_back(e.wn);
      tr.zeta.push_back(e.zeta);
      tr.condition.push_back(e.condition);
      tr.status.push_back(static_cast<int>(e.status));
    }
    if (c.phase != phase) {
      phase = c.phase;
      if (phase == ShaperPhase::shaping && !schedule_sent) {
        schedule_sent = true;
        // switch times from the step (the device clock's 0)
        std::vector<double> times(shaper.switch_times().begin(), shaper.switch_times().end());
        for (double& x : times) x -= config.pre_roll;
        const Profile<double> from_step(times,
                                        std::vector<double>(shaper.velocities().begin(), shaper.velocities().end()));
        if (config.drive_acceleration)  // the drive's ramps, streamed (file comment)
          transact([&] { report.scheduled_steps = link.send_schedule(RampedProfile<double>(from_step, tau, tau0)); });
        else
          transact([&] { report.scheduled_steps = link.send_schedule(from_step); });
      }
      if (phase == ShaperPhase::faulted && !stop_sent) {
        stop_sent = true;
        if (report.stop_reason.empty()) report.stop_reason = std::string("shaper: ") + describe(shaper.fault());
        transact([&] { link.stop(); });
      }
    }
    // the heartbeat while the trolley moves (or may: from V to the end of the schedule)
    const bool moving = v_sent && !stop_sent && !(schedule_sent && t > shaper.end_time());
    if (moving && link_alive && t - last_heartbeat >= o.heartbeat) {
      last_heartbeat = t;
      // a streamed schedule's next segments, as the device frees their slots
      if (link.pending_segments() > 0) transact([&] { (void)link.pump(); });
      transact([&] { (void)link.query(); }, false);
    }
    const bool host_done = stop_sent || !link_alive || (schedule_sent && t >= shaper.end_time());
    if (host_done) {
      end_time = t;
      completed = link_alive && !stop_sent && schedule_sent;
      break;
    }
  }
  // The device finishes (the schedule's end, an X, or its watchdog's ramp to rest).
  const double s_end = std::max(device.now_us(), s0 + 1e6 * end_time) + 1e6;
  device.advance_to(s_end);
  const double t_end = (s_end - s0) * 1e-6;
  advance_plant(t_end);
  if (trolley_v != 0) report.stop_reason += (report.stop_reason.empty() ? "" : "; ") + std::string("still moving");
  if (completed && shaper.phase() == ShaperPhase::shaping)
    (void)shaper.update(shaper.end_time(), std::numeric_limits<double>::quiet_NaN());
  r.lock = shaper.lock_info();
  r.phase = shaper.phase();
  if (shaper.fault() == ShaperFault::ok && shaper.lock_info().locked) {
    r.switch_times.assign(shaper.switch_times().begin(), shaper.switch_times().end());
    r.velocities.assign(shaper.velocities().begin(), shaper.velocities().end());
  }
  r.end_time = completed ? shaper.end_time() : end_time;
  r.final_trolley_position = plant.trolley_position();
  r.final_payload_position = plant.payload_position();
  {
    Plant copy = plant;
    report.imu_after_move = sample_payload_imu(copy);
  }
  detail::measure_residual(plant, r, completed && report.stop_reason.empty());
  report.pin_steps = device.pin_position();
  report.pulses = pulses.size();
  report.link_retries = link.retries_used();
  report.pty_bytes = device.tunnel().bytes_carried();
  report.device_state = swl1_state(&device.device());
  report.watchdog_stops = device.device().watchdog_stops;
  report.underrun_stops = device.device().underrun_stops;
  report.segments_streamed = link.segments_streamed();
  if (report.frames_tracked > 0 && o.camera) {
    const double n = static_cast<double>(report.frames_tracked - 0);
    report.tracker_mean_error = error_sum / n;
    report.tracker_rms_error =
        std::sqrt(std::max(0.0, error_sq / n - report.tracker_mean_error * report.tracker_mean_error));
  }
  return r;
}

}  // namespace swayless::examples
