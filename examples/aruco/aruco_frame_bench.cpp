// aruco_frame — per-frame cost of the camera path on one thread (cv::setNumThreads(1)):
// 848×100 frames of the rig's swing from the independent renderer (camera-like), in
// a loop over a pre-rendered 300 Hz sequence.
//
//   BM_aruco_frame_tracker      MarkerTracker::track(): the default (refinement from
//                               the last shift, a detection in a window around the
//                               marker every detect_every = 30 frames)
//   BM_aruco_frame_detect_roi   detection in the window around the last position +
//                               alignment, every frame (detect_every = 1)
//   BM_aruco_frame_corners      the corner centre only, detection every frame
//                               (Refinement::none; window around the last position)
//   BM_aruco_frame_opencv_full  baseline: cv::aruco::detectMarkers with OpenCV's
//                               default parameters on the full frame
//   BM_frame_to_command         end to end, frame → command: track() and
//                               RealTimeShaper::update(t, trolley + reading, trolley)
//                               over 1.2 s maneuvers (the identification, the lock
//                               at 0.6 s with its refined fit, the shaping); max_us
//                               is the lock's frame
//
// Each reports the median (Google Benchmark's own repetitions aside) through the
// counters p50_us, p99_us and max_us over every frame timed with steady_clock.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <opencv2/aruco.hpp>
#include <opencv2/core.hpp>
#include <swayless/shaper/real_time_shaper.hpp>
#include <vector>

#include "aruco/camera_sim.hpp"
#include "aruco/marker_tracker.hpp"

namespace {
using namespace swayless::aruco;

const std::vector<cv::Mat>& frames() {
  static const std::vector<cv::Mat> f = [] {
    cv::setNumThreads(1);
    CameraSimulator sim(camera_like(), 7);
    const double wn = 4.273, V = 60;
    std::vector<cv::Mat> out;
    for (int k = 0; k < 300; ++k) {
      const double t = k / 300.0;
      out.push_back(sim.render(t, [&](double s) { return s <= 0 ? 0.0 : -V / wn * std::sin(wn * s); }));
    }
    return out;
  }();
  return f;
}

void report(benchmark::State& state, std::vector<double>& us) {
  std::sort(us.begin(), us.end());
  if (us.empty()) return;
  state.counters["p50_us"] = us[us.size() / 2];
  state.counters["p99_us"] = us[std::min(us.size() - 1, us.size() * 99 / 100)];
  state.counters["max_us"] = us.back();
}

void run_tracker(benchmark::State& state, TrackerConfig tc) {
  cv::setNumThreads(1);
  const std::vector<cv::Mat>& f = frames();
  MarkerTracker tracker(tc);
  tracker.track(f[0]);
  std::vector<double> us;
  us.reserve(1 << 16);
  std::size_t k = 1;
  long missed = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    const MarkerObservation o = tracker.track(f[k]);
    const auto t1 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(o.u);
    missed += !o.detected();
    if (us.size() < us.capacity()) us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    if (++k == f.size()) k = 0;
  }
  state.counters["missed"] = static_cast<double>(missed);
  report(state, us);
}

void BM_aruco_frame_tracker(benchmark::State& state) { run_tracker(state, TrackerConfig{}); }

void BM_aruco_frame_detect_roi(benchmark::State& state) {
  TrackerConfig tc;
  tc.detect_every = 1;
  run_tracker(state, tc);
}

void BM_aruco_frame_corners(benchmark::State& state) {
  TrackerConfig tc;
  tc.refinement = Refinement::none;
  run_tracker(state, tc);
}

void BM_aruco_frame_opencv_full(benchmark::State& state) {
  cv::setNumThreads(1);
  const std::vector<cv::Mat>& f = frames();
  const cv::Ptr<cv::aruco::Dictionary> dict = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_6X6_50);
  const cv::Ptr<cv::aruco::DetectorParameters> params = cv::aruco::DetectorParameters::create();
  std::vector<std::vector<cv::Point2f>> corners;
  std::vector<int> ids;
  std::vector<double> us;
  us.reserve(1 << 14);
  std::size_t k = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    cv::aruco::detectMarkers(f[k], dict, corners, ids, params);
    const auto t1 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(ids.data());
    if (us.size() < us.capacity()) us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    if (++k == f.size()) k = 0;
  }
  report(state, us);
}

/// The first 1.2 s of the rig's move as the camera sees it: the trolley at
/// K·v_max = 60 mm/s from t = 0 and the payload's swing relative to it (eq. 15 at
/// ζ = 0.01 from rest), the marker 55 mm beside the camera.
const std::vector<cv::Mat>& maneuver_frames() {
  static const std::vector<cv::Mat> f = [] {
    cv::setNumThreads(1);
    CameraSimulator sim(camera_like(), 11);
    const double wn = 4.273, z = 0.01, V = 60, wd = wn * std::sqrt(1 - z * z);
    std::vector<cv::Mat> out;
    for (int k = 0; k < 360; ++k)
      out.push_back(sim.render(
          k / 300.0, [&](double s) { return s <= 0 ? 0.0 : -V / wd * std::exp(-z * wn * s) * std::sin(wd * s); }));
    return out;
  }();
  return f;
}

void BM_frame_to_command(benchmark::State& state) {
  cv::setNumThreads(1);
  const std::vector<cv::Mat>& f = maneuver_frames();
  TrackerConfig tc;
  tc.plane.rest_offset_mm = 0;  // not calibrated: the shaper fits the offset
  swayless::ShaperConfig<double> config;
  config.offset_known = false;
  std::vector<double> us;
  us.reserve(1 << 16);
  long locks = 0;
  std::size_t k = 0;
  auto tracker = std::make_unique<MarkerTracker>(tc);
  auto shaper = std::make_unique<swayless::RealTimeShaper<double>>(config);
  for (auto _ : state) {
    const double t = static_cast<double>(k) / 300.0, trolley = 60.0 * t;
    const auto t0 = std::chrono::steady_clock::now();
    const MarkerObservation o = tracker->track(f[k]);
    const double x = o.detected() ? trolley + o.relative_mm : std::nan("");
    const swayless::ShaperCommand<double> c = shaper->update(t, x, trolley);
    const auto t1 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(c.velocity);
    if (us.size() < us.capacity()) us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    if (++k == f.size()) {  // a new maneuver (not timed)
      state.PauseTiming();
      locks += shaper->phase() == swayless::ShaperPhase::shaping;
      k = 0;
      tracker = std::make_unique<MarkerTracker>(tc);
      shaper = std::make_unique<swayless::RealTimeShaper<double>>(config);
      state.ResumeTiming();
    }
  }
  state.counters["locked"] = static_cast<double>(locks);
  report(state, us);
}

BENCHMARK(BM_aruco_frame_tracker)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_aruco_frame_detect_roi)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_aruco_frame_corners)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_aruco_frame_opencv_full)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_frame_to_command)->Unit(benchmark::kMicrosecond);
}  // namespace

BENCHMARK_MAIN();
