// aruco_replay — the whole measurement chain offline: camera frames → MarkerTracker
// (pixels → mm relative to the trolley) → + trolley position → absolute x(t) →
// RealTimeShaper.update(t, x), until the shaper locks; then the identified mode and
// the schedule (also as stepper segments).
//
//   aruco_replay                          # synthetic sequence, the paper's rig, 300 Hz
//   aruco_replay --save DIR               # ... and write it (frame_NNNNN.png + sequence.csv)
//   aruco_replay --load DIR               # replay a saved or recorded sequence
//   aruco_replay --expect-wn 4.273 --tolerance 0.03   # exit 1 if |ω̂n/ωn − 1| > 3 %
//   aruco_replay --load DIR --json        # the results as one JSON object on stdout
//   aruco_replay --load DIR --k1 -0.08    # the camera's lens distortion, given to the tracker
//
// The synthetic sequence renders the marker where swayless::LinearModePlant puts the
// payload (relative to the trolley) under the shaper's first step K·v_max, with the
// tracker's real pixel quantization: anti-aliased 8-bit frames, PSF blur, Gaussian
// pixel noise. sequence.csv columns: frame,t_s,trolley_mm[,truth_relative_mm].
// The shaper's flags (--K, --v-max, --distance, --window LO,HI, --known-damping,
// --estimator, --sample-rate: the synthetic frame rate) are those of
// examples/common/shaper_options.hpp; the damping is known to be 0 unless
// --known-damping or --estimate-zeta says otherwise.
// --refinement none|ecc picks the tracker's centre (corners only, or aligned: the
// default); --max-rms-mm fails the run (exit 1) if the tracker's rms error against
// the truth column is larger. --json keys: frames, missed, tracker.{rms_mm, max_mm,
// rms_px, refined, fallback}, locked, estimate.{wn, zeta, wn_std, zeta_std, wn_error}
// (wn_error: relative, against --expect-wn or the synthetic truth).
// Exit codes: 0 ok, 1 identification outside the tolerance (or no lock), 2 bad input.

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <swayless/swayless.hpp>
#include <vector>

#include "aruco/marker_tracker.hpp"
#include "aruco/pinhole.hpp"
#include "aruco/recorded_sequence.hpp"
#include "aruco/synthetic_frames.hpp"
#include "common/cli.hpp"
#include "common/shaper_options.hpp"

namespace {

using namespace swayless;
using namespace swayless::aruco;

struct Options {
  // --known-damping 0 by default: the paper's experiment fixes ζ = 0.
  examples::ShaperOptions shaper{"aruco_replay", 0.0, "paper"};
  double wn = 4.273;  // rad/s, the rig (L = 0.53 m)
  double zeta = 0.0;
  bool estimate_zeta = false;
  double noise = 2.0;  // grey levels
  double blur = 0.5;   // px
  double side_mm = 50;
  double depth_mm = 533, rest_offset_mm = -55;
  unsigned seed = 1;
  std::string save_dir, load_dir, track_csv;
  std::optional<double> expect_wn;
  double tolerance = 0.03;
  LensDistortion distortion;
  std::string refinement = "ecc";
  bool json = false;
  std::optional<double> max_rms_mm;
};

[[noreturn]] void fail(const std::string& message) { examples::exit_with_bad_input("aruco_replay", message); }

struct Frame {
  double t = 0, trolley = 0;
  std::optional<double> truth;  // relative position, mm (synthetic only)
  cv::Mat image;
};

/// Source of frames: the synthetic plant (generated sample by sample, driven by
/// the shaper's command) or a directory.
class Sequence {
 public:
  virtual ~Sequence() = default;
  /// Next frame, given the velocity commanded since the previous one; nullopt at the end.
  virtual std::optional<Frame> next(double commanded_velocity) = 0;
};

class SyntheticSequence : public Sequence {
 public:
  SyntheticSequence(const Options& o, const TrackerConfig& tc)
      : o_(o), rate_(o.shaper.sample_rate()), tc_(tc), plant_(o.wn, o.zeta), renderer_(scene(o, tc), o.seed) {
    validate::positive("aruco_replay", "the sample rate", rate_);  // the pointwise estimator does not check it
  }
  std::optional<Frame> next(double v) override {
    if (k_ > 0) plant_.advance(Scalar(k_) / rate_ - plant_.time(), v);
    Frame f;
    f.t = static_cast<double>(k_) / rate_;
    f.trolley = plant_.trolley_position();
    f.truth = plant_.relative_position();
    f.image = renderer_.render(column_of_relative_mm(*f.truth, tc_.camera, tc_.plane), tc_.camera.cy);
    ++k_;
    return f;
  }

 private:
  using Scalar = double;
  static SyntheticScene scene(const Options& o, const TrackerConfig& tc) {
    SyntheticScene s;
    s.camera = tc.camera;
    s.dictionary = tc.dictionary;
    s.marker_id = 7;
    s.side_px = pixels_of_mm(o.side_mm, tc.camera, tc.plane);
    s.noise_sigma = o.noise;
    s.blur_sigma = o.blur;
    return s;
  }
  Options o_;
  double rate_;
  TrackerConfig tc_;
  LinearModePlant<double> plant_;
  SyntheticMarkerRenderer renderer_;
  long k_ = 0;
};

/// A saved or recorded sequence (aruco/recorded_sequence.hpp); its errors exit 2.
class DirectorySequence : public Sequence {
 public:
  explicit DirectorySequence(const std::string& dir) : recorded_(dir) {}
  std::optional<Frame> next(double) override {
    if (i_ >= recorded_.size()) return std::nullopt;
    const RecordedFrame& r = recorded_.rows()[i_];
    Frame f;
    f.t = r.t;
    f.trolley = r.trolley;
    f.truth = r.truth;
    try {
      f.image = recorded_.image(i_);
    } catch (const std::invalid_argument& e) {
      fail(e.what());
    }
    ++i_;
    return f;
  }

 private:
  RecordedSequence recorded_;
  std::size_t i_ = 0;
};

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"Replay camera frames through MarkerTracker and RealTimeShaper (the paper's Algorithm 1, offline)"};
  app.add_option("--wn", o.wn, "synthetic: true natural frequency, rad/s");
  app.add_option("--zeta", o.zeta, "synthetic: true damping ratio");
  o.shaper.add_to(app);
  app.add_flag("--estimate-zeta", o.estimate_zeta,
               "estimate zeta too (default: --known-damping 0, the paper's experiment)")
      ->excludes("--known-damping");
  app.add_option("--noise", o.noise, "synthetic: pixel noise, grey levels (std)");
  app.add_option("--blur", o.blur, "synthetic: PSF sigma, px");
  app.add_option("--side-mm", o.side_mm, "synthetic: marker side, mm");
  app.add_option("--depth-mm", o.depth_mm, "marker plane depth, mm");
  app.add_option("--rest-offset-mm", o.rest_offset_mm, "camera-frame x of the marker at rest, mm");
  app.add_option("--seed", o.seed, "synthetic: noise seed");
  app.add_option("--track-csv", o.track_csv,
                 "write every tracked frame (frame, t_s, measured relative position from the zero -- the pre-roll's "
                 "mean, else the first frame -- and the truth) to this CSV file");
  app.add_option("--save", o.save_dir, "write the frames and sequence.csv to this (existing) directory");
  app.add_option("--load", o.load_dir, "replay frames from this directory instead of synthesizing");
  app.add_option("--expect-wn", o.expect_wn, "exit 1 unless the identified wn is within --tolerance of this");
  app.add_option("--tolerance", o.tolerance, "relative tolerance for --expect-wn");
  app.add_option("--k1", o.distortion.k1, "the camera's radial distortion k1 (OpenCV's model), for the tracker");
  app.add_option("--k2", o.distortion.k2, "radial distortion k2");
  app.add_option("--p1", o.distortion.p1, "tangential distortion p1");
  app.add_option("--p2", o.distortion.p2, "tangential distortion p2");
  app.add_option("--k3", o.distortion.k3, "radial distortion k3");
  app.add_option("--refinement", o.refinement, "tracker centre: ecc (aligned marker region, default) or none (corners)")
      ->check(CLI::IsMember({"ecc", "none"}));
  app.add_flag("--json", o.json, "print the results as one JSON object");
  app.add_option("--max-rms-mm", o.max_rms_mm, "exit 1 if the tracker's rms error against the truth exceeds this");
  if (const auto code = examples::parse_command_line(app, argc, argv, "aruco_replay")) return *code;
  if (!o.load_dir.empty() && !o.save_dir.empty()) fail("--save and --load exclude each other");
  if (o.load_dir.empty() && !o.distortion.none())
    fail("--k1/--k2/--p1/--p2/--k3 need --load (the synthetic sequence has no lens distortion)");

  TrackerConfig tc;
  tc.plane.depth_mm = o.depth_mm;
  tc.plane.rest_offset_mm = o.rest_offset_mm;
  tc.marker_side_mm = o.side_mm;
  tc.camera.distortion = o.distortion;
  tc.refinement = o.refinement == "none" ? Refinement::none : Refinement::ecc_translation;

  // The tracker, the shaper and the plant check their values and name them.
  ShaperConfig<double> sc;
  std::optional<MarkerTracker> tracker;
  std::optional<RealTimeShaper<double>> shaper;
  std::unique_ptr<Sequence> seq;
  try {
    sc = o.shaper.config();
    if (o.estimate_zeta) sc.known_damping.reset();
    tracker.emplace(tc);
    shaper.emplace(sc);
    if (o.load_dir.empty())
      seq = std::make_unique<SyntheticSequence>(o, tc);
    else
      seq = std::make_unique<DirectorySequence>(o.load_dir);
  } catch (const std::invalid_argument& e) {
    fail(examples::flag_message(
        e.what(),
        {{"depth_mm", "--depth-mm"}, {"rest_offset_mm", "--rest-offset-mm"}, {"marker_side_mm", "--side-mm"}}));
  }
  std::ofstream csv;
  if (!o.save_dir.empty()) {
    csv.open(o.save_dir + "/sequence.csv");
    if (!csv) fail("cannot write '" + o.save_dir + "/sequence.csv' (does the directory exist?)");
    csv << "frame,t_s,trolley_mm,truth_relative_mm\n";
    csv.precision(12);
  }
  std::ofstream track_csv;
  if (!o.track_csv.empty()) {
    track_csv.open(o.track_csv);
    if (!track_csv) fail("cannot write --track-csv '" + o.track_csv + "'");
    track_csv << "frame,t_s,measured_relative_mm,truth_relative_mm\n";
    track_csv.precision(12);
  }

  // --- the loop of Algorithm 1 ---------------------------------------------------
  std::optional<double> rest;  // tracker reading at rest (first detected frame)
  double command = shaper->first_step_velocity();
  long frames = 0, missed = 0, refined = 0, fallback = 0;
  double err2 = 0, err_max = 0;
  long err_n = 0;
  const double t_limit = sc.window_end + 1.0;
  // Frames stamped before the step (t < 0, a pre-roll: the camera runs before the move)
  // are listened to, and the zero is the mean of their readings: the first frame after
  // them straddles the step when the exposure is centred on its stamp (its reading holds
  // part of the first motion, about K·v_max·exposure/8), so it is no zero for the rest.
  double pre_sum = 0;
  long pre_n = 0;
  while (shaper->phase() == ShaperPhase::identifying || shaper->phase() == ShaperPhase::listening) {
    std::optional<Frame> f = seq->next(command);
    if (!f || f->t > t_limit) break;
    if (!o.save_dir.empty()) {
      const std::string name = RecordedSequence::frame_name(frames);
      if (!cv::imwrite(o.save_dir + "/" + name, f->image)) fail("cannot write '" + o.save_dir + "/" + name + "'");
      csv << frames << ',' << f->t << ',' << f->trolley << ',' << f->truth.value_or(0.0) << '\n';
    }
    ++frames;
    const MarkerObservation obs = tracker->track(f->image);
    if (!obs.detected()) {
      ++missed;
      if (obs.status != TrackStatus::not_detected)
        fail("frame " + std::to_string(frames - 1) + ": " + describe_image_problem(f->image, tc.camera));
      continue;
    }
    if (obs.refine == RefineStatus::converged) ++refined;
    if (obs.refine == RefineStatus::not_converged) ++fallback;
    const bool before_step = f->t < 0;
    if (before_step) {
      pre_sum += obs.relative_mm;
      ++pre_n;
    }
    if (before_step)
      rest = pre_sum / static_cast<double>(pre_n);
    else if (!rest)
      rest = obs.relative_mm;
    if (f->truth) {
      const double e = (obs.relative_mm - *rest) - *f->truth;  // truth is 0 at rest
      err2 += e * e;
      err_max = std::max(err_max, std::abs(e));
      ++err_n;
    }
    if (track_csv.is_open()) {
      track_csv << frames - 1 << ',' << f->t << ',' << obs.relative_mm - *rest << ',';
      if (f->truth) track_csv << *f->truth;
      track_csv << '\n';
    }
    const double x = absolute_payload_position(obs.relative_mm, f->trolley, *rest);
    command = before_step ? shaper->listen(f->t, x).velocity : shaper->update(f->t, x).velocity;
  }

  const double rms = err_n > 0 ? std::sqrt(err2 / err_n) : 0;
  const LockInfo<double>& lock = shaper->lock_info();
  const double wn_std = std::isfinite(lock.refined.wn_std) ? lock.refined.wn_std : lock.identified.wn_std;
  const double zeta_std = std::isfinite(lock.refined.zeta_std) ? lock.refined.zeta_std : lock.identified.zeta_std;
  std::optional<double> truth_wn = o.expect_wn;
  if (o.load_dir.empty()) truth_wn = o.wn;
  int code = 0;
  if (o.expect_wn && (!lock.locked || !(std::abs(lock.estimate.wn / *o.expect_wn - 1) <= o.tolerance))) code = 1;
  if (o.max_rms_mm && (err_n == 0 || !(rms <= *o.max_rms_mm))) code = 1;
  if (!lock.locked || shaper->fault() != ShaperFault::ok) code = 1;
  if (o.json) {
    auto num = [](double v) {
      if (!std::isfinite(v)) return std::string("null");
      char b[40];
      std::snprintf(b, sizeof b, "%.10g", v);
      return std::string(b);
    };
    const double px = pixels_of_mm(1.0, tc.camera, tc.plane);
    std::cout << "{\"frames\": " << frames << ", \"missed\": " << missed
              << ", \"tracker\": {\"rms_mm\": " << (err_n ? num(rms) : "null")
              << ", \"max_mm\": " << (err_n ? num(err_max) : "null")
              << ", \"rms_px\": " << (err_n ? num(rms * px) : "null") << ", \"refined\": " << refined
              << ", \"fallback\": " << fallback << ", \"refinement\": \"" << o.refinement
              << "\"}, \"locked\": " << (lock.locked ? "true" : "false");
    if (lock.locked)
      std::cout << ", \"estimate\": {\"wn\": " << num(lock.estimate.wn) << ", \"zeta\": " << num(lock.estimate.zeta)
                << ", \"wn_std\": " << num(wn_std) << ", \"zeta_std\": " << num(zeta_std)
                << ", \"zeta_known\": " << (sc.known_damping ? "true" : "false")
                << ", \"wn_error\": " << (truth_wn ? num(lock.estimate.wn / *truth_wn - 1) : "null") << "}";
    std::cout << ", \"fault\": \"" << to_string(shaper->fault()) << "\", \"exit_code\": " << code << "}\n";
    return code;
  }
  std::cout.setf(std::ios::fixed);
  std::cout.precision(4);
  std::cout << "frames " << frames << " (" << missed << " without a detected marker)";
  if (err_n > 0) std::cout << ", tracker error vs truth: rms " << rms << " mm, max " << err_max << " mm";
  std::cout << "; refined " << refined << ", fell back to the corners " << fallback << "\n";
  if (!lock.locked) {
    std::cout << "no lock: the sequence ended before the identification window did\n";
    return 1;
  }
  std::cout << "locked at t = " << lock.time << " s: wn = " << lock.estimate.wn
            << " rad/s, zeta = " << lock.estimate.zeta << (sc.known_damping ? " (assumed)" : "") << ", condition "
            << lock.estimate.condition << ", std(wn) " << wn_std << " rad/s\n";
  if (shaper->fault() != ShaperFault::ok) {
    std::cout << "shaper fault: " << to_string(shaper->fault()) << "\n";
    return 1;
  }
  const Profile<double> profile = shaper->schedule();
  std::cout << "switch times [s]:";
  for (double t : profile.switch_times()) std::cout << ' ' << t;
  std::cout << "\nvelocities [mm/s]:";
  for (double v : profile.velocities()) std::cout << ' ' << v;
  std::cout << "\n";
  long long steps = 0;
  for (const StepSegment& s : to_step_segments(profile)) steps += s.steps;
  std::cout << "stepper: " << steps << " steps in " << profile.switch_times().size()
            << " segments (400 steps/rev, 40 mm/rev)\n";
  if (o.load_dir.empty()) {
    const double rel = lock.estimate.wn / o.wn - 1;
    const double res = residual_amplitude(LinearModePlant<double>(o.wn, o.zeta), profile);
    const double res_pulse = residual_amplitude(LinearModePlant<double>(o.wn, o.zeta), pulse(sc.distance, sc.v_max));
    std::cout << "truth wn = " << o.wn << " rad/s: error " << 100 * rel << " %; residual swing " << res
              << " mm (unshaped pulse: " << res_pulse << " mm)\n";
  }
  if (o.expect_wn) {
    const double rel = lock.estimate.wn / *o.expect_wn - 1;
    const bool ok = std::abs(rel) <= o.tolerance;
    std::cout << (ok ? "PASS" : "FAIL") << ": identified wn within " << 100 * o.tolerance << " % of " << *o.expect_wn
              << " (" << 100 * rel << " %)\n";
  }
  if (o.max_rms_mm)
    std::cout << (err_n > 0 && rms <= *o.max_rms_mm ? "PASS" : "FAIL") << ": tracker rms " << rms << " mm (limit "
              << *o.max_rms_mm << " mm)\n";
  return code;
}
