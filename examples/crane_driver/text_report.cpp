/// @file crane_driver/text_report.cpp
/// crane_driver's human-readable report (text_report.hpp).

#include "crane_driver/text_report.hpp"

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <string>
#include <swayless/common/errors.hpp>

namespace crane_driver {
namespace {

using swayless::detail::show_number;

/// A report's stream: 4 decimals, fixed.
std::ostringstream report_stream() {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(4);
  return s;
}

/// "identified at t = T s: " and, without a valid estimate, why (then false: the
/// caller prints the estimate only if this returns true).
bool print_identified(std::ostringstream& s, const nlohmann::json& e) {
  s << "identified at t = " << e["t_lock"].get<double>() << " s: ";
  if (!e["wn"].is_null()) return true;
  s << "no valid estimate (" << e["status"].get<std::string>() << ")\n";
  return false;
}

/// "filter: K = …, T = … s, A1 = …" (the caller ends the line).
void print_filter(std::ostringstream& s, const nlohmann::json& f) {
  s << "filter: K = " << f["K"].get<double>() << ", T = " << f["T"].get<double>()
    << " s, A1 = " << f["A1"].get<double>();
}

/// The staircase of a report's `profile`, one row per switch.
void print_profile(std::ostringstream& s, const nlohmann::json& profile) {
  s << "profile:   switch time [s]   velocity [mm/s]\n";
  for (std::size_t i = 0; i < profile["switch_times"].size(); ++i) {
    char row[96];
    std::snprintf(row, sizeof row, "           %10.4f        %9.3f\n", profile["switch_times"][i].get<double>(),
                  profile["velocities"][i].get<double>());
    s << row;
  }
}

/// The host's part of a hardware mode (--dry-run, --stepper PATH): the lines, the drive.
void print_host(std::ostringstream& s, const nlohmann::json& host) {
  if (host.is_null()) return;
  const std::string mode = host["mode"].get<std::string>();
  const std::string range = "[" + show_number(host["travel_min"].get<double>()) + ", " +
                            show_number(host["travel_max"].get<double>()) + "] mm";
  if (mode == "dry-run") {
    s << "dry run: no port opened"
      << (host["port"].is_null() ? "" : ", the lines for " + host["port"].get<std::string>()) << " (travel limits "
      << range << ", the profile spans [" << show_number(host["profile_min_mm"].get<double>()) << ", "
      << show_number(host["profile_max_mm"].get<double>()) << "] mm; a live host adds a Q every "
      << show_number(host["heartbeat_s"].get<double>()) << " s while the trolley moves):\n";
  } else {
    s << "drive on " << host["port"].get<std::string>() << " at " << host["baud"].get<int>() << " baud (travel limits "
      << range << "): " << host["heartbeats"].get<std::size_t>() << " heartbeats ("
      << host["heartbeats_failed"].get<std::size_t>() << " unanswered), " << host["retries"].get<std::size_t>()
      << " retries";
    if (!host["max_frame_lateness_s"].is_null())
      s << ", frames up to " << 1e3 * host["max_frame_lateness_s"].get<double>() << " ms late";
    s << "\n";
    const auto& d = host["device"];
    if (!d.is_null())
      s << "  the drive: " << d["position_steps"].get<std::int64_t>() << " steps (" << d["position_mm"].get<double>()
        << " mm), state " << d["state"].get<std::int64_t>() << "\n";
    s << "  "
      << (host["completed"].get<bool>() ? std::string("move completed")
                                        : "STOPPED: " + host["stop_reason"].get<std::string>())
      << "; the lines sent:\n";
  }
  for (const auto& l : host["lines"]) {
    char row[160];
    std::snprintf(row, sizeof row, "  t = %8.4f s  %-8s  %s\n", l["t_s"].get<double>(),
                  l["event"].get<std::string>().c_str(), l["line"].get<std::string>().c_str());
    s << row;
  }
}

/// print_human(): the estimate, its uncertainty, the initial swing, the declared drive.
void print_estimate(std::ostringstream& s, const nlohmann::json& j) {
  const auto& e = j["estimate"];
  if (print_identified(s, e))
    s << "wn = " << e["wn"].get<double>() << " rad/s, zeta = " << e["zeta"].get<double>()
      << (e["damping_known"].get<bool>() ? " (assumed)" : "") << ", cond(B) = " << e["condition"].get<double>() << " ["
      << e["estimator"].get<std::string>() << "]\n";
  if (!e["wn_std"].is_null())
    s << "  uncertainty: std(wn) = " << show_number(e["wn_std"].get<double>())
      << " rad/s, std(zeta) = " << show_number(e["zeta_std"].get<double>())
      << ", noise = " << show_number(e["noise_std"].get<double>())
      << " mm, outliers rejected: " << e["outliers_rejected"].get<int>()
      << (e["damping_clamped"].get<bool>() ? ", fitted zeta < 0 projected to 0" : "") << "\n";
  const auto& lk = j["lock"];
  if (lk.contains("reason") && lk["reason"].get<std::string>() != "none") {
    // what the shaper decided: when it locked and why, what it listened to, the model it chose
    s << "  decided: locked " << show_number(lk["elapsed"].get<double>()) << " s after the step ("
      << lk["reason"].get<std::string>();
    if (lk["trials"].get<int>() > 0) s << ", " << lk["trials"].get<int>() << " trial fits";
    s << ")";
    if (lk["listened"].get<double>() > 0) s << ", listened " << show_number(lk["listened"].get<double>()) << " s";
    if (lk["driven_model"].get<bool>())
      s << ", damping " << (lk["damping_estimated"].get<bool>() ? "estimated" : "declared") << ", "
        << lk["modes"].get<int>() << (lk["modes"].get<int>() == 1 ? " mode" : " modes") << ", swing "
        << (lk["swing_estimated"].get<bool>() ? "detected" : "none");
    if (lk.contains("latency_estimated") && lk["latency_estimated"].get<bool>())
      s << ", drive latency " << show_number(std::round(1e4 * lk["latency"].get<double>()) / 10) << " +- "
        << show_number(std::round(1e4 * lk["latency_std"].get<double>()) / 10) << " ms (estimated)";
    if (lk["non_oscillatory"].get<bool>()) s << ", no oscillation: the move finished without a filter";
    s << "\n";
  }
  if (lk["swing_estimated"].get<bool>())
    s << "  initial swing: " << lk["initial_swing"].get<double>() << " mm at the start, "
      << (lk["swing_cancelled"].get<bool>() ? "cancelled by the acceleration phase"
                                            : "too large to cancel: the best feasible move")
      << " (predicted residual " << lk["residual_swing"].get<double>() << " mm)\n";
  const auto& dr = j["drive"];
  if (!dr["acceleration"].is_null())
    s << "drive: " << show_number(dr["acceleration"].get<double>())
      << " mm/s^2 declared: the first step ramps at that limit, every later velocity change is a ramp of "
      << dr["ramp_time"].get<double>() << " s\n";
}

/// print_human(): the shaper's fault (and the fit it did not use), or the filter and profile.
void print_design(std::ostringstream& s, const nlohmann::json& j) {
  const auto& sh = j["shaper"];
  if (sh["fault"].get<std::string>() != swayless::to_string(swayless::ShaperFault::ok)) {
    const auto& fit = j["estimate"]["refined_fit"];
    if (!fit.is_null() && fit["status"].get<std::string>() != swayless::to_string(swayless::EstimateStatus::ok) &&
        !fit["wn"].is_null())
      s << "  refined fit (not used): wn = " << fit["wn"].get<double>() << " rad/s, std(wn) = "
        << (fit["wn_std"].is_null() ? std::string("n/a") : show_number(fit["wn_std"].get<double>())) << " rad/s ["
        << fit["status"].get<std::string>() << "]\n";
    s << "SHAPER FAULT: " << sh["fault_message"].get<std::string>() << " [" << sh["fault"].get<std::string>()
      << "] — the trolley was stopped at " << j["final_position"].get<double>() << " mm\n";
  } else if (j["filter"].is_null()) {  // the chain stopped before the lock (a lost link), no fault of the shaper's
    s << "no filter: the move stopped before the shaper locked\n";
  } else {
    print_filter(s, j["filter"]);
    if (sh["extra_periods"].get<int>() > 0)
      s << "  (identification ended after T: delays postponed by " << sh["extra_periods"].get<int>() << " period(s))";
    s << "\n";
    print_profile(s, j["profile"]);
  }
}

/// print_human(): where the trolley ended, the residual swing against the pulse's
/// (per mode on the rig), the frames the camera lost.
void print_residual(std::ostringstream& s, const nlohmann::json& j) {
  s << "final trolley position: " << j["final_position"].get<double>() << " mm (move time "
    << j["move_time"].get<double>() << " s)\n";
  s << "residual swing: shaped " << j["residual_amplitude"].get<double>() << " mm, unshaped pulse "
    << j["pulse_residual_amplitude"].get<double>() << " mm -> reduction " << j["reduction_percent"].get<double>()
    << " %\n";
  const auto& res = j["residual"];
  if (!res["second_mode_mm"].is_null() || j["plant"]["model"].get<std::string>() == "single") {
    auto mode = [&](const char* name, const char* shaped, const char* pulse, const char* red) {
      if (res[shaped].is_null()) return;
      s << "  " << name << " mode: shaped " << res[shaped].get<double>() << " mm, pulse " << res[pulse].get<double>()
        << " mm -> reduction " << res[red].get<double>() << " %\n";
    };
    mode("first", "first_mode_mm", "pulse_first_mode_mm", "first_mode_reduction_percent");
    mode("second", "second_mode_mm", "pulse_second_mode_mm", "second_mode_reduction_percent");
  }
  if (j["samples"]["frame_drop"].get<double>() > 0)
    s << "camera: " << j["samples"]["dropped_frames"].get<int>() << " frames dropped\n";
}

/// print_human(): the chain of --camera synthetic / --stepper sim.
void print_chain(std::ostringstream& s, const nlohmann::json& c) {
  if (c.is_null()) return;
  s << "chain: camera " << c["camera"].get<std::string>() << ", stepper " << c["stepper"].get<std::string>() << " over "
    << c["pty"].get<std::string>() << " (" << c["pty_bytes"].get<std::uint64_t>() << " bytes, "
    << c["link_lines"].get<std::size_t>() << " lines, " << c["link_retries"].get<std::size_t>() << " retries)\n";
  if (c["camera"].get<std::string>() == "synthetic")
    s << "  frames: " << c["frames_tracked"].get<std::size_t>() << " of " << c["frames"].get<std::size_t>()
      << " tracked (detector on " << c["detections"].get<std::size_t>() << "), tracker error "
      << (c["tracker_rms_error_mm"].is_null() ? std::string("n/a")
                                              : show_number(c["tracker_rms_error_mm"].get<double>()))
      << " mm rms about an offset of "
      << (c["tracker_offset_mm"].is_null() ? std::string("n/a") : show_number(c["tracker_offset_mm"].get<double>()))
      << " mm (unknown to the shaper)\n";
  s << "  stepper: " << c["pin_steps"].get<std::int64_t>() << " steps on the pins (schedule "
    << c["scheduled_steps"].get<std::int64_t>() << ")"
    << (c["completed"].get<bool>() ? std::string(", move completed")
                                   : ", STOPPED: " + c["stop_reason"].get<std::string>())
    << "\n";
}

/// print_human(): the files of --plot.
void print_plots(std::ostringstream& s, const nlohmann::json& pl) {
  if (pl.is_null()) return;
  s << "log: " << pl["log"].get<std::string>() << ", IMU after the move: " << pl["imu"].get<std::string>() << "\n";
  if (!pl["figures"].is_null()) {
    s << "figures:";
    for (const auto& f : pl["figures"]) s << " " << f.get<std::string>();
    s << "\n";
  }
}

/// print_open_run(): where the frames came from (the live camera, a recording, the
/// simulated crane on a real drive).
void print_source(std::ostringstream& s, const nlohmann::json& j) {
  if (j.contains("camera") && j["camera"]["source"] == "realsense") {
    const auto& c = j["camera"];
    s << "swayless crane driver — the D435i's IR stream, the real drive on " << j["host"]["port"].get<std::string>()
      << ": " << c["frames"].get<std::size_t>() << " frames, " << c["missed"].get<std::size_t>()
      << " without the marker\n";
  } else if (j.contains("camera")) {
    const auto& c = j["camera"];
    s << "swayless crane driver — recorded sequence " << c["dir"].get<std::string>() << ": "
      << c["frames"].get<std::size_t>() << " of " << c["frames_in_sequence"].get<std::size_t>()
      << " frames up to the lock, " << c["missed"].get<std::size_t>()
      << " without the marker (open loop: the recording did not respond to the commands)\n";
    if (!c["tracker_rms_error_mm"].is_null())
      s << "  tracker against the recording's truth: offset " << show_number(c["tracker_offset_mm"].get<double>())
        << " mm (unknown to the shaper), " << show_number(c["tracker_rms_error_mm"].get<double>()) << " mm rms\n";
  } else {
    const auto& p = j["plant"];
    s << "swayless crane driver — simulated " << p["model"].get<std::string>()
      << " crane (wn = " << p["wn"].get<double>() << " rad/s), the real drive on "
      << j["host"]["port"].get<std::string>() << "\n";
  }
}

}  // namespace

void print_human(const nlohmann::json& j) {
  std::ostringstream s = report_stream();
  const auto& p = j["plant"];
  s << "swayless crane driver — simulated " << p["model"].get<std::string>() << " crane, wn = " << p["wn"].get<double>()
    << " rad/s, zeta = " << p["zeta"].get<double>() << "\n";
  print_estimate(s, j);
  print_design(s, j);
  print_residual(s, j);
  print_chain(s, j["chain"]);
  print_plots(s, j["plots"]);
  if (j.contains("host")) print_host(s, j["host"]);
  std::cout << s.str();
}

void print_open_run(const nlohmann::json& j) {
  std::ostringstream s = report_stream();
  print_source(s, j);
  const auto& e = j["estimate"];
  if (print_identified(s, e))
    s << "wn = " << e["wn"].get<double>() << " rad/s, zeta = " << e["zeta"].get<double>()
      << (e["damping_known"].get<bool>() ? " (assumed)" : "") << " [" << e["estimator"].get<std::string>() << "]"
      << (e["wn_std"].is_null() ? std::string() : ", std(wn) = " + show_number(e["wn_std"].get<double>()) + " rad/s")
      << "\n";
  const auto& sh = j["shaper"];
  if (sh["fault"].get<std::string>() != swayless::to_string(swayless::ShaperFault::ok)) {
    s << "SHAPER FAULT: " << sh["fault_message"].get<std::string>() << " [" << sh["fault"].get<std::string>() << "]\n";
  } else {
    print_filter(s, j["filter"]);
    s << "\n";
    print_profile(s, j["profile"]);
    s << "schedule: " << j["schedule"]["total_steps"].get<std::int64_t>() << " steps ("
      << j["schedule"]["final_position"].get<double>() << " mm)\n";
  }
  print_host(s, j["host"]);
  std::cout << s.str();
}

void print_replay(const nlohmann::json& j) {
  std::ostringstream s = report_stream();
  const auto& e = j["estimate"];
  s << "swayless crane driver — replay of " << j["input"]["file"].get<std::string>() << " ("
    << j["input"]["rows_used"].get<std::size_t>() << " rows up to the lock)\n";
  if (print_identified(s, e))
    s << "wn = " << e["wn"].get<double>() << " rad/s, zeta = " << e["zeta"].get<double>() << " ["
      << e["estimator"].get<std::string>() << "]\n";
  if (j["shaper"]["fault"].get<std::string>() != swayless::to_string(swayless::ShaperFault::ok)) {
    s << "SHAPER FAULT: " << j["shaper"]["fault_message"].get<std::string>() << "\n";
  } else {
    print_profile(s, j["profile"]);
  }
  std::cout << s.str();
}

}  // namespace crane_driver
