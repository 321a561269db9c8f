// crane_identify — offline identification of the swing mode from a log: the
// payload's displacement relative to the trolley (or its swing angle) and the
// trolley's position, at the same (possibly non-uniform) times. The fit is
// swayless::identify() (include/swayless/identify.hpp): any trolley motion,
// either damping mechanism, a payload already swinging when the log starts, an
// unknown offset and, optionally, an unknown gain of the measurement.
//
//   crane_identify LOG.csv                              # report
//   crane_identify LOG.csv --json                       # one JSON object on stdout
//   crane_identify LOG.csv --time 0 --relative 2 --trolley 1 --window 0.2,1.4
//   crane_identify LOG.csv --angle theta --length 530 --damping relative --plot fit.png
//   crane_identify raw.csv --time payload_sample_time_s --clock move_time_sec
//       --relative swing_mm --command-velocity 150 --command-stop 6.667 --window -0.5,3.6
//
// A log with no trolley column (the trolley known as commanded): --command-velocity
// V [--command-start T0] [--command-stop T1] gives it as V (t - T0) between T0 and
// T1 (held outside). A log whose sensor stamps its samples on its own clock, read
// by a controller that logs its own (a row per tick, repeating the latest sample):
// --time names the sensor's stamp, --clock the controller's; repeated samples are
// dropped and the sensor's times moved onto the controller's clock by their
// largest difference (a sample is never newer than the tick that reads it).
// --latency-fit declared|estimated|automatic (default: automatic with
// --command-velocity, else declared) and --latency S: the drive's latency
// (identify_options.hpp, LatencyFit). --second-mode off|on|automatic,
// --second-mode-share chain|free and --second-mode-decay tied|free: a second mode
// of the same input (a hook's, or with a free decay a fast transient at the step).
//
// The log: comma separated, a header line naming the columns, then one sample a
// line; blank lines and lines starting with '#' are skipped. Columns are chosen
// by header name or by 0-based index. Units: s, mm (rad for --angle), rad/s.
//
// Exit codes:
//   0  the fit is valid (also --help)
//   1  internal error (a bug), one line on stderr
//   2  bad input: a flag, the log (a missing file or column, a cell that is not
//      a number, times that do not increase), a window without enough samples,
//      --plot without a python that has matplotlib; one line on stderr naming
//      the flag or the line and column and the value, nothing on stdout
//   3  the log was read but the fit is not valid: the report (or JSON) says why

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <swayless/estimate/identify.hpp>
#include <swayless/model/driven_mode.hpp>
#include <swayless/sim/analysis.hpp>
#include <utility>
#include <vector>

#include "common/cli.hpp"
#include "common/shaper_options.hpp"

extern char** environ;

namespace {

using swayless::detail::show_number;

constexpr const char* program = "crane_identify";
constexpr int exit_internal_error = 1;
constexpr int exit_not_valid = 3;    // exit 2, bad input: swayless::examples::exit_bad_input
constexpr double gravity = 9806.65;  // mm/s², for the equivalent pendulum length
constexpr double two_pi = 2 * swayless::pi<double>;

// Set by CMake: the python with numpy and matplotlib found at configure time
// ("" if none) and the plot script in the source tree (the copy next to the
// executable is preferred).
#ifndef CRANE_IDENTIFY_PYTHON
#define CRANE_IDENTIFY_PYTHON ""
#endif
#ifndef CRANE_IDENTIFY_PLOT_SCRIPT
#define CRANE_IDENTIFY_PLOT_SCRIPT ""
#endif
constexpr const char* plot_script_name = "plot_identify.py";
/// Environment variable that overrides the configured python.
constexpr const char* python_variable = "CRANE_IDENTIFY_PYTHON";

[[noreturn]] void fail(const std::string& message) { swayless::examples::exit_with_bad_input(program, message); }

struct Options {
  std::string log;
  std::string time = "t", relative = "relative", trolley = "trolley";
  std::optional<std::string> angle;
  std::optional<double> length;  // mm
  std::optional<std::string> window;
  std::string damping = swayless::to_string(swayless::IdentifyOptions<double>{}.damping);
  std::string initial_state = "estimate";
  bool offset_known = false, scale_unknown = false;
  std::optional<double> known_damping;
  double outlier_threshold = 0;
  double initial_trolley_velocity = 0;     // mm/s, before the first fitted sample
  std::optional<double> command_velocity;  // mm/s: the trolley as commanded (no --trolley column)
  double command_start = 0;                // s
  std::optional<double> command_stop;      // s (none: the command never returns to 0)
  std::optional<std::string> clock;        // the controller's clock column (--time: the sensor's stamps)
  std::optional<std::string> latency_fit;  // declared | estimated | automatic
  double latency = 0;                      // s
  std::string second_mode = "off", second_mode_share = "chain", second_mode_decay = "tied";
  bool json = false;
  std::optional<std::string> plot, fit_csv;
};

// ---------------------------------------------------------------- the log

std::string trim(const std::string& s) {
  const char* space = " \t\r\n";
  const std::size_t a = s.find_first_not_of(space);
  if (a == std::string::npos) return std::string();
  return s.substr(a, s.find_last_not_of(space) - a + 1);
}

std::vector<std::string> split_cells(const std::string& line) {
  std::vector<std::string> cells;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    cells.push_back(trim(line.substr(start, comma == std::string::npos ? std::string::npos : comma - start)));
    if (comma == std::string::npos) return cells;
    start = comma + 1;
  }
}

/// A column of the log, as a flag chose it.
struct Column {
  std::string flag;  ///< e.g. "--time"
  std::size_t index = 0;
  std::string name;  ///< the header's name of it
};

/// The column `spec` names (a header name first, else a 0-based index).
Column resolve_column(const std::string& flag, const std::string& spec, const std::vector<std::string>& header,
                      const std::string& file) {
  const std::string want = trim(spec);
  for (std::size_t i = 0; i < header.size(); ++i)
    if (header[i] == want) return {flag, i, header[i]};
  if (!want.empty() && want.find_first_not_of("0123456789") == std::string::npos) {
    errno = 0;
    const unsigned long long i = std::strtoull(want.c_str(), nullptr, 10);
    if (errno == 0 && i < header.size()) return {flag, static_cast<std::size_t>(i), header[i]};
    fail(flag + " " + spec + ": column index " + want + " is beyond the " + std::to_string(header.size()) +
         " columns of the header of " + file + " (indices from 0)");
  }
  std::string names;
  for (const std::string& h : header) names += (names.empty() ? "" : ", ") + h;
  fail(flag + " " + spec + ": no column '" + spec + "' in the header of " + file + " (columns: " + names + ")");
}

/// The log's samples: the chosen columns of every data line.
struct Log {
  std::vector<double> t, relative, trolley;
  std::vector<std::size_t> line;  ///< 1-based line number of each sample
  Column time, measured, position, clock;
  bool angle = false;
  std::size_t repeated = 0;  ///< rows that repeated the previous sensor sample (--clock), dropped
  double clock_offset = 0;   ///< s subtracted from the sensor's times (--clock)
};

/// The commanded trolley position at t (--command-velocity).
double commanded_position(const Options& o, double t) {
  const double stop = o.command_stop.value_or(std::numeric_limits<double>::infinity());
  return *o.command_velocity * (std::min(std::max(t, o.command_start), stop) - o.command_start);
}

double parse_cell(const std::vector<std::string>& cells, const Column& c, const std::string& file, std::size_t line) {
  const std::string where = file + ":" + std::to_string(line) + ": column '" + c.name + "' (" + c.flag + ", index " +
                            std::to_string(c.index) + ")";
  if (c.index >= cells.size()) fail(where + " is missing: the line has " + std::to_string(cells.size()) + " cell(s)");
  const std::string& cell = cells[c.index];
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(cell.c_str(), &end);
  if (cell.empty() || end != cell.c_str() + cell.size()) fail(where + ": '" + cell + "' is not a number");
  if (!std::isfinite(v)) fail(where + ": " + cell + " is not a finite number");
  return v;
}

Log read_log(const Options& o) {
  std::ifstream in(o.log, std::ios::binary);
  if (!in) fail("LOG " + o.log + ": cannot open it: " + std::strerror(errno));
  Log log;
  log.angle = o.angle.has_value();
  std::vector<std::string> header;
  std::string text;
  std::size_t line = 0;
  while (std::getline(in, text)) {
    ++line;
    if (line == 1 && text.rfind("\xEF\xBB\xBF", 0) == 0) text.erase(0, 3);  // a UTF-8 byte order mark
    const std::string content = trim(text);
    if (content.empty() || content[0] == '#') continue;
    const std::vector<std::string> cells = split_cells(content);
    if (header.empty()) {
      header = cells;
      log.time = resolve_column("--time", o.time, header, o.log);
      log.measured = o.angle ? resolve_column("--angle", *o.angle, header, o.log)
                             : resolve_column("--relative", o.relative, header, o.log);
      if (!o.command_velocity) log.position = resolve_column("--trolley", o.trolley, header, o.log);
      if (o.clock) log.clock = resolve_column("--clock", *o.clock, header, o.log);
      continue;
    }
    const double t = parse_cell(cells, log.time, o.log, line);
    const double y = parse_cell(cells, log.measured, o.log, line);
    const double x = o.command_velocity ? 0.0 : parse_cell(cells, log.position, o.log, line);
    if (o.clock) {
      const double tick = parse_cell(cells, log.clock, o.log, line);
      if (!log.t.empty() && t == log.t.back()) {  // the tick read the previous sample again
        ++log.repeated;
        continue;
      }
      log.clock_offset = log.t.empty() ? t - tick : std::max(log.clock_offset, t - tick);
    }
    if (!log.t.empty() && !(t > log.t.back()))
      fail(o.log + ":" + std::to_string(line) + ": column '" + log.time.name + "' (--time): the time " +
           show_number(t) + " s must be after " + show_number(log.t.back()) + " s on line " +
           std::to_string(log.line.back()));
    log.t.push_back(t);
    log.relative.push_back(o.angle ? *o.length * std::sin(y) : y);
    log.trolley.push_back(x);
    log.line.push_back(line);
  }
  if (in.bad()) fail("LOG " + o.log + ": read error: " + std::strerror(errno));
  if (header.empty()) fail("LOG " + o.log + ": no header line (the file holds no line that is not blank or a comment)");
  if (log.t.empty()) fail("LOG " + o.log + ": no data line after the header");
  if (o.clock)
    for (double& t : log.t) t -= log.clock_offset;
  if (o.command_velocity)
    for (std::size_t k = 0; k < log.t.size(); ++k) log.trolley[k] = commanded_position(o, log.t[k]);
  return log;
}

// ---------------------------------------------------------------- the fit

swayless::IdentifyOptions<double> identify_options(const Options& o, const Log& log) {
  using namespace swayless;
  IdentifyOptions<double> io;
  for (const DampingMechanism m : {DampingMechanism::absolute, DampingMechanism::relative, DampingMechanism::midpoint})
    if (o.damping == to_string(m)) io.damping = m;
  // β fitted in [0, 2ζωn] (estimate), or where the log carries it, else the midpoint (auto)
  if (o.damping == "estimate") io.damping_fit = DampingFit::estimated;
  if (o.damping == "auto") io.damping_fit = DampingFit::automatic;
  io.initial_state = o.initial_state == "rest" ? InitialState::rest : InitialState::estimate;
  io.offset_known = o.offset_known;
  io.scale_known = !o.scale_unknown;
  io.known_damping = o.known_damping;
  io.outlier_threshold = o.outlier_threshold;
  io.initial_trolley_velocity = o.initial_trolley_velocity;
  io.latency = o.latency;
  const std::string latency_fit = o.latency_fit.value_or(o.command_velocity ? "automatic" : "declared");
  if (!swayless::from_string(latency_fit, io.latency_fit)) fail("--latency-fit " + latency_fit + ": not a choice");
  if (!swayless::from_string(o.second_mode, io.second_mode)) fail("--second-mode " + o.second_mode + ": not a choice");
  if (!swayless::from_string(o.second_mode_share, io.second_mode_share))
    fail("--second-mode-share " + o.second_mode_share + ": not a choice");
  if (!swayless::from_string(o.second_mode_decay, io.second_mode_decay))
    fail("--second-mode-decay " + o.second_mode_decay + ": not a choice");
  if (o.window) {
    const std::vector<double> w = examples::parse_number_pair(*o.window, "--window");
    io.window = std::make_pair(w[0], w[1]);
  }
  try {
    validate_identify_options(program, io);
  } catch (const std::invalid_argument& e) {
    fail(examples::flag_message(e.what(), {{"window start", "--window"},
                                           {"window end", "--window"},
                                           {"outlier_threshold", "--outlier-threshold"},
                                           {"initial_trolley_velocity", "--initial-trolley-velocity"},
                                           {"latency (s)", "--latency"}}));
  }
  // as identify(): the fit's parameters need p + 2 samples (inside the window)
  const int p = (io.known_damping ? 1 : 2) + (io.scale_known ? 0 : 1) +
                (io.initial_state == InitialState::estimate ? 2 : 0) + (io.offset_known ? 0 : 1) +
                (io.damping_fit == DampingFit::estimated ? 1 : 0);
  std::size_t inside = log.t.size();
  if (io.window)
    inside = static_cast<std::size_t>(std::count_if(
        log.t.begin(), log.t.end(), [&](double t) { return t >= io.window->first && t <= io.window->second; }));
  if (inside < static_cast<std::size_t>(p) + 2) {
    const std::string span =
        " (its times span " + show_number(log.t.front()) + " to " + show_number(log.t.back()) + " s)";
    const std::string need =
        ": the fit of " + std::to_string(p) + " parameters needs at least " + std::to_string(p + 2) + " samples";
    if (io.window)
      fail("--window " + *o.window + ": " + std::to_string(inside) + " sample(s) of " + o.log + " inside" + span +
           need);
    fail("LOG " + o.log + ": " + std::to_string(inside) + " sample(s)" + span + need);
  }
  return io;
}

/// The fitted model at the window's samples (NaN outside the window or without a valid fit).
std::vector<double> fitted_model(const Log& log, const swayless::IdentifyOptions<double>& io,
                                 const swayless::IdentifyResult<double>& r) {
  using namespace swayless;
  const std::size_t n = log.t.size();
  std::vector<double> model(n, std::numeric_limits<double>::quiet_NaN());
  if (!r.ok()) return model;
  std::size_t first = 0, last = n;
  if (io.window) {
    while (first < n && !(log.t[first] >= io.window->first)) ++first;
    last = first;
    while (last < n && log.t[last] <= io.window->second) ++last;
  }
  const std::size_t m = last - first;
  if (m < 2) return model;
  // the fit's own ζ and β (before a clamp of ζ̂ < 0 to 0 or a projection of β̂):
  // the least-squares model
  const double zeta = std::isfinite(r.unclamped_zeta) ? r.unclamped_zeta : r.zeta;
  const double beta = std::isfinite(r.unclamped_input_damping) ? r.unclamped_input_damping : r.input_damping;
  const double fraction = zeta != 0 ? beta / (2 * zeta * r.wn) : input_damping_fraction<double>(io.damping);
  std::vector<double> forced(m), free_r(m), free_v(m);
  // the input the fit saw: the trolley column delayed by the latency (FitBuffers::delay_input)
  std::vector<double> input(log.trolley);
  if (r.latency > 0)
    for (std::size_t k = 0; k < n; ++k) {
      const double s = log.t[k] - r.latency;
      const auto after = std::upper_bound(log.t.begin(), log.t.end(), s);
      if (after == log.t.begin()) {
        input[k] = log.trolley[0] + io.initial_trolley_velocity * (s - log.t[0]);
      } else if (after == log.t.end()) {
        input[k] = log.trolley[n - 1];
      } else {
        const std::size_t j = static_cast<std::size_t>(after - log.t.begin()) - 1;
        const double f = (s - log.t[j]) / (log.t[j + 1] - log.t[j]);
        input[k] = log.trolley[j] + f * (log.trolley[j + 1] - log.trolley[j]);
      }
    }
  driven_mode_responses(log.t.data() + first, input.data() + first, m, r.wn, zeta, fraction,
                        io.initial_trolley_velocity, forced.data(), free_r.data(), free_v.data());
  // a second mode: g Γ1 times the first mode's response plus g (1 − Γ1) times the
  // second's forced one, ζ2 its fitted or tied value (with the initial state
  // estimated, the second mode's free response is not reported: not drawn)
  const double first_gain = r.second_mode ? r.scale * r.first_mode_share : r.scale;
  std::vector<double> second(m, 0.0);
  if (r.second_mode) {
    const double zeta2 = r.second_decay_free ? r.second_zeta : zeta * r.wn / r.second_wn;
    std::vector<double> unused_r(m), unused_v(m);
    driven_mode_responses(log.t.data() + first, input.data() + first, m, r.second_wn, zeta2, fraction,
                          io.initial_trolley_velocity, second.data(), unused_r.data(), unused_v.data());
    for (double& v : second) v *= r.scale * (1 - r.first_mode_share);
  }
  for (std::size_t k = 0; k < m; ++k)
    model[first + k] = first_gain * (forced[k] + r.initial_position * free_r[k] + r.initial_velocity * free_v[k]) +
                       second[k] + r.offset;
  return model;
}

/// The residual test in words: "Ljung-Box Q = ... over L lags, p = ...".
std::string residual_test_text(double statistic, int lags, double p_value) {
  char text[96];
  std::snprintf(text, sizeof text, "Ljung-Box Q = %.4g over %d lags, p = %.2g", statistic, lags, p_value);
  return text;
}

/// What went wrong, in a rig builder's words (or what the estimate is worth).
std::string verdict(const swayless::IdentifyResult<double>& r) {
  using swayless::IdentifyStatus;
  switch (r.status) {
    case IdentifyStatus::ok: {
      char percent[32];
      std::snprintf(percent, sizeof percent, "%.3g", 100 * r.wn_std / r.wn);
      std::string s = std::string("valid: wn known to ") + percent + " % (1 sigma)";
      if (r.damping_clamped)
        s += "; the fitted zeta was negative and is reported as 0 (wn_std widened for the constraint zeta >= 0)";
      if (!r.residual_white()) {
        s += "; but the model does not explain the log: its residual is correlated (" +
             residual_test_text(r.residual_whiteness_statistic, r.residual_whiteness_lags,
                                r.residual_whiteness_p_value) +
             "), so wn_std, computed for white noise, may understate the error (what the model leaves out: a fast "
             "transient, the drive's latency, a second mode; or noise that is not white: a quantised or stale "
             "sensor";
        // the transient where it is not fitted (on the real crane of docs/real_rigs.md it takes half a
        // period from 7.5 % to 1.8 %; an estimated latency without its test there is worse: 15.5 %)
        s += r.second_mode && r.second_decay_free
                 ? std::string("; --fit-csv shows the residual)")
                 : std::string("; --fit-csv shows the residual; try --second-mode automatic --second-mode-decay free)");
      }
      return s;
    }
    case IdentifyStatus::too_short:
      return "too few samples: " + std::to_string(r.samples) + " fitted (after " + std::to_string(r.outliers) +
             " outliers) for " + std::to_string(r.parameters) + " parameters; log longer or widen --window";
    case IdentifyStatus::no_excitation:
      return "the log does not tell the parameters apart: inside the window the trolley hardly moves and the payload "
             "hardly swings, or a nuisance parameter is collinear with the mode (try --offset-known, --initial-state "
             "rest or --known-damping, or a longer window)";
    case IdentifyStatus::not_converged:
      return "no fit converged: check the columns and their units (--time in s, --relative and --trolley in mm) and "
             "that the window holds at least half a swing period";
    case IdentifyStatus::damping_out_of_range:
      return "the fitted damping ratio is >= 1: no oscillating mode in the window (a wrong column, or a window much "
             "shorter than a swing period?)";
  }
  return "unknown status";
}

/// The amplitude of the free swing at the first fitted sample: (r, r') before the
/// trolley's velocity change there, about the equilibrium r = −β v/ωn² of the
/// trolley's velocity v before it (driven_mode.hpp).
double initial_swing(const swayless::IdentifyOptions<double>& io, const swayless::IdentifyResult<double>& r) {
  const double beta = r.input_damping;  // the declared 2fζωn, or the fitted one
  const double equilibrium = -beta * io.initial_trolley_velocity / (r.wn * r.wn);
  return swayless::free_vibration_amplitude(r.initial_position - equilibrium, r.initial_velocity, r.wn, r.zeta);
}

nlohmann::ordered_json num(double v) {
  return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json(nullptr);
}

nlohmann::ordered_json to_json(const Options& o, const Log& log, const swayless::IdentifyOptions<double>& io,
                               const swayless::IdentifyResult<double>& r, double residual_rms) {
  using namespace swayless;
  const bool ok = r.ok();
  nlohmann::ordered_json j;
  j["wn"] = num(r.wn);
  j["wn_std"] = num(r.wn_std);
  j["wn_hz"] = num(r.wn / two_pi);
  j["wn_hz_std"] = num(r.wn_std / two_pi);
  j["period"] = ok ? num(two_pi / r.wn) : nlohmann::ordered_json(nullptr);
  j["pendulum_length_mm"] = ok ? num(gravity / (r.wn * r.wn)) : nlohmann::ordered_json(nullptr);
  j["zeta"] = num(r.zeta);
  j["zeta_std"] = num(r.zeta_std);
  j["damping_clamped"] = r.damping_clamped;
  j["unclamped_zeta"] = num(r.unclamped_zeta);
  j["unclamped_wn_std"] = num(r.unclamped_wn_std);
  j["wn_zeta_correlation"] = num(r.wn_zeta_correlation);
  j["input_damping"] = num(r.input_damping);
  j["input_damping_std"] = num(r.input_damping_std);
  j["input_damping_fraction"] = num(r.input_damping_fraction);
  j["input_damping_fraction_std"] = num(r.input_damping_fraction_std);
  j["input_damping_estimated"] = r.input_damping_estimated;
  j["input_damping_clamped"] = r.input_damping_clamped;
  j["offset"] = num(r.offset);
  j["offset_std"] = num(r.offset_std);
  j["scale"] = num(r.scale);
  j["scale_std"] = num(r.scale_std);
  j["initial_position"] = num(r.initial_position);
  j["initial_velocity"] = num(r.initial_velocity);
  j["initial_swing"] = ok ? num(initial_swing(io, r)) : nlohmann::ordered_json(nullptr);
  j["latency"] = num(r.latency);
  j["latency_std"] = num(r.latency_std);
  j["latency_estimated"] = r.latency_estimated;
  j["latency_statistic"] = num(r.latency_statistic);
  j["second_mode"] = r.second_mode;
  j["second_wn"] = num(r.second_wn);
  j["second_wn_std"] = num(r.second_wn_std);
  j["second_zeta"] = num(r.second_zeta);
  j["second_zeta_std"] = num(r.second_zeta_std);
  j["second_decay_free"] = r.second_decay_free;
  j["first_mode_share"] = num(r.first_mode_share);
  j["second_mode_statistic"] = num(r.second_mode_statistic);
  j["noise_std"] = num(r.noise_std);
  j["residual_rms"] = num(residual_rms);
  j["residual_whiteness_statistic"] = num(r.residual_whiteness_statistic);
  j["residual_whiteness_lags"] = r.residual_whiteness_lags;
  j["residual_whiteness_p_value"] = num(r.residual_whiteness_p_value);
  j["residual_white"] = r.residual_white();
  j["samples"] = r.samples;
  j["outliers"] = r.outliers;
  j["parameters"] = r.parameters;
  j["iterations"] = r.iterations;
  j["valid"] = ok;
  j["status"] = to_string(r.status);
  j["verdict"] = verdict(r);
  j["options"] = {
      {"damping", o.damping},
      {"initial_state", io.initial_state == InitialState::rest ? "rest" : "estimate"},
      {"offset_known", io.offset_known},
      {"scale_known", io.scale_known},
      {"known_damping", io.known_damping ? nlohmann::ordered_json(*io.known_damping) : nlohmann::ordered_json(nullptr)},
      {"outlier_threshold", io.outlier_threshold},
      {"initial_trolley_velocity", io.initial_trolley_velocity},
      {"latency_fit", to_string(io.latency_fit)},
      {"latency", io.latency},
      {"second_mode", to_string(io.second_mode)},
      {"second_mode_share", to_string(io.second_mode_share)},
      {"second_mode_decay", to_string(io.second_mode_decay)},
      {"window",
       io.window ? nlohmann::ordered_json{io.window->first, io.window->second} : nlohmann::ordered_json(nullptr)}};
  j["log"] = {
      {"file", o.log},
      {"rows", log.t.size()},
      {"t_first", log.t.front()},
      {"t_last", log.t.back()},
      {"time_column", log.time.name},
      {log.angle ? "angle_column" : "relative_column", log.measured.name},
      {"trolley_column",
       o.command_velocity ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(log.position.name)},
      {"command",
       o.command_velocity
           ? nlohmann::ordered_json{{"velocity", *o.command_velocity},
                                    {"start", o.command_start},
                                    {"stop", num(o.command_stop.value_or(std::numeric_limits<double>::quiet_NaN()))}}
           : nlohmann::ordered_json(nullptr)},
      {"clock_column", o.clock ? nlohmann::ordered_json(log.clock.name) : nlohmann::ordered_json(nullptr)},
      {"repeated_rows", log.repeated},
      {"clock_offset", log.clock_offset},
      {"length", o.length ? nlohmann::ordered_json(*o.length) : nlohmann::ordered_json(nullptr)}};
  j["plot"] = o.plot ? nlohmann::ordered_json(*o.plot) : nlohmann::ordered_json(nullptr);
  return j;
}

void print_report(const nlohmann::ordered_json& j) {
  std::ostringstream s;
  const auto opt = j["options"];
  const auto lg = j["log"];
  const auto value = [&](const char* key, int precision) {
    if (j[key].is_null()) return std::string("n/a");
    char b[64];
    std::snprintf(b, sizeof b, "%.*f", precision, j[key].get<double>());
    return std::string(b);
  };
  s << "crane_identify: " << lg["file"].get<std::string>() << ", " << lg["rows"].get<std::size_t>()
    << " rows, t = " << show_number(lg["t_first"].get<double>()) << " .. " << show_number(lg["t_last"].get<double>())
    << " s";
  if (!opt["window"].is_null())
    s << ", window " << show_number(opt["window"][0].get<double>()) << " .. "
      << show_number(opt["window"][1].get<double>()) << " s";
  s << "\n  model: damping " << opt["damping"].get<std::string>() << ", initial state "
    << opt["initial_state"].get<std::string>() << ", offset "
    << (opt["offset_known"].get<bool>() ? "known (0)" : "estimated") << ", scale "
    << (opt["scale_known"].get<bool>() ? "known (1)" : "estimated");
  if (!opt["known_damping"].is_null()) s << ", zeta known = " << show_number(opt["known_damping"].get<double>());
  s << "\n";
  if (!j["wn"].is_null()) {
    s << "  estimates +- one standard deviation:\n";
    s << "  wn      = " << value("wn", 5) << " +- " << value("wn_std", 5) << " rad/s   (" << value("wn_hz", 5) << " +- "
      << value("wn_hz_std", 5) << " Hz";
    if (!j["period"].is_null())
      s << ", period " << value("period", 4) << " s, pendulum length g/wn^2 = " << value("pendulum_length_mm", 1)
        << " mm";
    s << ")\n";
    s << "  zeta    = " << value("zeta", 5) << " +- " << value("zeta_std", 5)
      << (j["damping_clamped"].get<bool>() ? "   (fitted " + value("unclamped_zeta", 5) + " < 0, projected to 0)" : "")
      << "\n";
    if (j["input_damping_estimated"].get<bool>())
      s << "  beta    = " << value("input_damping", 5) << " +- " << value("input_damping_std", 5)
        << " rad/s   (beta / (2 zeta wn) = " << value("input_damping_fraction", 3) << " +- "
        << value("input_damping_fraction_std", 3) << ": 0 relative, 1 absolute"
        << (j["input_damping_clamped"].get<bool>() ? "; projected onto [0, 2 zeta wn]" : "") << ")\n";
    else if (opt["damping"].get<std::string>() == "auto")
      s << "  beta    = zeta wn (midpoint): this log does not resolve the damping mechanism\n";
  }
  if (j["valid"].get<bool>()) {
    if (opt["offset_known"].get<bool>())
      s << "  offset  = 0 (known)\n";
    else
      s << "  offset  = " << value("offset", 3) << " +- " << value("offset_std", 3) << " mm\n";
    if (opt["scale_known"].get<bool>())
      s << "  scale   = 1 (known)\n";
    else
      s << "  scale   = " << value("scale", 5) << " +- " << value("scale_std", 5) << " (measurement units per mm)\n";
    if (opt["initial_state"].get<std::string>() == "rest")
      s << "  initial swing: none (at rest at the first fitted sample, as declared)\n";
    else
      s << "  initial swing: " << value("initial_swing", 3) << " mm (r = " << value("initial_position", 3)
        << " mm, r' = " << value("initial_velocity", 3) << " mm/s at the first fitted sample)\n";
    if (j["latency_estimated"].get<bool>())
      s << "  latency = " << show_number(std::round(1e4 * j["latency"].get<double>()) / 10) << " +- "
        << show_number(std::round(1e4 * j["latency_std"].get<double>()) / 10)
        << " ms (estimated: the swing sees the trolley this late)\n";
    else if (j["latency"].get<double>() > 0)
      s << "  latency = " << show_number(1e3 * j["latency"].get<double>()) << " ms (declared)\n";
    else if (opt["latency_fit"].get<std::string>() != "declared")
      s << "  latency: none kept (the estimate did not lower the cost significantly)\n";
    if (j["second_mode"].get<bool>())
      s << "  second mode: wn2 = " << value("second_wn", 5) << " +- " << value("second_wn_std", 5)
        << " rad/s, zeta2 = " << value("second_zeta", 4)
        << (j["second_decay_free"].get<bool>() ? " +- " + value("second_zeta_std", 4) + " (a fast transient)"
                                               : std::string(" (the first mode's decay rate)"))
        << ", first mode's share " << value("first_mode_share", 4) << "\n";
    else if (opt["second_mode"].get<std::string>() == "automatic")
      s << "  second mode: none kept (it did not explain the log significantly better)\n";
  }
  s << "  noise std = " << value("noise_std", 4) << " (residual rms " << value("residual_rms", 4) << "), "
    << j["samples"].get<std::size_t>() << " samples fitted, " << j["outliers"].get<std::size_t>() << " outliers, "
    << j["parameters"].get<int>() << " parameters, " << j["iterations"].get<int>() << " iterations\n";
  if (j["residual_whiteness_lags"].get<int>() > 0)
    s << "  residual: " << (j["residual_white"].get<bool>() ? "white" : "correlated") << " ("
      << residual_test_text(j["residual_whiteness_statistic"].get<double>(), j["residual_whiteness_lags"].get<int>(),
                            j["residual_whiteness_p_value"].get<double>())
      << ")\n";
  s << "  status: " << j["status"].get<std::string>() << "\n";
  s << "  verdict: " << j["verdict"].get<std::string>() << "\n";
  if (!j["plot"].is_null()) s << "  plot: " << j["plot"].get<std::string>() << "\n";
  std::cout << s.str();
}

// ---------------------------------------------------------------- the fit's table and the plot

/// The table the plot draws (and --fit-csv writes): every log row.
void write_fit_table(const std::string& path, const std::string& flag, const Log& log,
                     const std::vector<double>& model) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) fail(flag + " " + path + ": cannot write it: " + std::strerror(errno));
  std::fprintf(f, "t,measured,trolley,model,residual\n");
  for (std::size_t k = 0; k < log.t.size(); ++k) {
    const bool has = std::isfinite(model[k]);
    std::fprintf(f, "%.17g,%.17g,%.17g,", log.t[k], log.relative[k], log.trolley[k]);
    if (has)
      std::fprintf(f, "%.17g,%.17g\n", model[k], log.relative[k] - model[k]);
    else
      std::fprintf(f, ",\n");
  }
  const bool ok = std::ferror(f) == 0;
  if (std::fclose(f) != 0 || !ok) fail(flag + " " + path + ": cannot write it: " + std::strerror(errno));
}

std::string plot_python() {
  const char* env = std::getenv(python_variable);
  return env ? std::string(env) : std::string(CRANE_IDENTIFY_PYTHON);
}

/// The python and the script of --plot; exit 2 if either is missing.
std::pair<std::string, std::string> plot_tools(const std::string& file) {
  const std::string python = plot_python();
  if (python.empty())
    fail("--plot " + file +
         ": needs a python3 with numpy and matplotlib: none was found when crane_identify was configured (or " +
         python_variable + " is empty); install python3-matplotlib and re-run cmake, or set " + python_variable +
         " to one");
  if (::access(python.c_str(), X_OK) != 0)
    fail("--plot " + file + ": the python '" + python + "' (" +
         (std::getenv(python_variable) ? std::string(python_variable) : std::string("found at configure time")) +
         ") cannot be run: " + std::strerror(errno));
  std::string script;
  char exe[4096];
  const ssize_t n = ::readlink("/proc/self/exe", exe, sizeof exe - 1);
  if (n > 0) {
    std::string dir(exe, static_cast<std::size_t>(n));
    dir = dir.substr(0, dir.find_last_of('/') + 1);
    if (::access((dir + plot_script_name).c_str(), R_OK) == 0) script = dir + plot_script_name;
  }
  if (script.empty() && ::access(CRANE_IDENTIFY_PLOT_SCRIPT, R_OK) == 0) script = CRANE_IDENTIFY_PLOT_SCRIPT;
  if (script.empty())
    fail("--plot " + file + ": the plot script " + plot_script_name + " is neither next to crane_identify nor at " +
         CRANE_IDENTIFY_PLOT_SCRIPT);
  return {python, script};
}

/// A temporary file of the given suffix (mkstemps); its name.
std::string temporary_file(const char* suffix) {
  const char* dir = std::getenv("TMPDIR");
  std::string name = std::string(dir && *dir ? dir : "/tmp") + "/crane_identify_XXXXXX" + suffix;
  std::vector<char> buffer(name.begin(), name.end());
  buffer.push_back('\0');
  const int fd = ::mkstemps(buffer.data(), static_cast<int>(std::strlen(suffix)));
  if (fd < 0) throw std::runtime_error("cannot create a temporary file in " + name + ": " + std::strerror(errno));
  ::close(fd);
  return std::string(buffer.data());
}

/// The last non-empty line of a file ("" if none).
std::string last_line(const std::string& path) {
  std::ifstream in(path);
  std::string line, last;
  while (std::getline(in, line))
    if (!trim(line).empty()) last = trim(line);
  return last;
}

/// Draws the measured swing, the fitted model and the residual into `file` with
/// the plot script (its stderr kept; its last line is the error message).
void plot(const std::string& file, const std::pair<std::string, std::string>& tools, const Log& log,
          const std::vector<double>& model, const std::string& title) {
  const std::string table = temporary_file(".csv"), errors = temporary_file(".txt");
  struct Cleanup {
    std::string a, b;
    ~Cleanup() {
      std::remove(a.c_str());
      std::remove(b.c_str());
    }
  } cleanup{table, errors};
  write_fit_table(table, "--plot", log, model);
  std::vector<std::string> args = {tools.first,
                                   tools.second,
                                   table,
                                   file,
                                   "--title",
                                   title,
                                   "--measured-label",
                                   log.angle ? "length * sin(angle)" : "measured"};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, errors.c_str(), O_WRONLY | O_TRUNC, 0);
  pid_t pid = 0;
  const int spawned = posix_spawn(&pid, tools.first.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0) fail("--plot " + file + ": cannot run the python '" + tools.first + "': " + std::strerror(spawned));
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) throw std::runtime_error(std::string("waitpid: ") + std::strerror(errno));
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    const std::string why = last_line(errors);
    fail("--plot " + file + ": the plot script failed" +
         (WIFEXITED(status) ? " (exit " + std::to_string(WEXITSTATUS(status)) + ")" : std::string(" (killed)")) +
         (why.empty() ? std::string() : ": " + why));
  }
  std::ifstream png(file, std::ios::binary | std::ios::ate);
  if (!png || png.tellg() <= 0) fail("--plot " + file + ": the plot script wrote no image");
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{
      "swayless crane_identify: identify the swing mode (wn, zeta and their uncertainty) from a log of the payload's "
      "displacement relative to the trolley and the trolley's position (CSV with a header; units s, mm, rad). "
      "Exit codes: 0 valid fit, 1 internal error, 2 bad input, 3 the fit is not valid."};
  using swayless::examples::non_empty;
  app.add_option("LOG", o.log, "the log: CSV, a header line, '#' comments")->required();
  app.add_option("--time", o.time, "column of the time, s (header name or 0-based index)")->capture_default_str();
  CLI::Option* relative =
      app.add_option("--relative", o.relative,
                     "column of the payload's displacement relative to the trolley, mm (name or index)")
          ->capture_default_str();
  CLI::Option* angle = app.add_option("--angle", o.angle,
                                      "column of the swing angle, rad, instead of --relative (needs --length): "
                                      "relative = length * sin(angle)");
  CLI::Option* length = app.add_option("--length", o.length, "pendulum length, mm, for --angle")->check(non_empty);
  angle->excludes(relative)->needs(length);
  length->needs(angle);
  CLI::Option* trolley = app.add_option("--trolley", o.trolley, "column of the trolley position, mm (name or index)")
                             ->capture_default_str();
  CLI::Option* command =
      app.add_option("--command-velocity", o.command_velocity,
                     "no trolley column: the trolley as commanded, V mm/s from --command-start to --command-stop")
          ->check(non_empty)
          ->excludes(trolley);
  app.add_option("--command-start", o.command_start, "s: when the commanded velocity starts (default 0)")
      ->check(non_empty)
      ->needs(command);
  app.add_option("--command-stop", o.command_stop, "s: when the commanded velocity returns to 0 (default: never)")
      ->check(non_empty)
      ->needs(command);
  app.add_option("--clock", o.clock,
                 "the controller's clock column: --time is the sensor's own stamp, repeated samples are dropped and "
                 "the sensor's times moved onto this clock");
  app.add_option("--latency-fit", o.latency_fit,
                 "the drive's latency: declared (--latency), estimated, automatic (estimated and kept where the log "
                 "shows it; the default with --command-velocity, else declared)")
      ->check(CLI::IsMember({"declared", "estimated", "automatic"}));
  app.add_option("--latency", o.latency, "s: the drive's latency, declared (default 0)")->check(non_empty);
  app.add_option("--second-mode", o.second_mode,
                 "a second mode of the same input: off, on, automatic (kept where it explains the log significantly "
                 "better)")
      ->check(CLI::IsMember({"off", "on", "automatic"}))
      ->capture_default_str();
  app.add_option("--second-mode-share", o.second_mode_share,
                 "its share of the first mode: chain (fixed by the two frequencies: a hook and its payload), free")
      ->check(CLI::IsMember({"chain", "free"}))
      ->capture_default_str();
  app.add_option("--second-mode-decay", o.second_mode_decay,
                 "its damping: tied (the first mode's decay rate: a chain), free (fitted with both gains: a fast "
                 "transient of rope, hook or sensor mount at the step)")
      ->check(CLI::IsMember({"tied", "free"}))
      ->capture_default_str();
  app.add_option("--window", o.window, "fit only the samples with T0 <= t <= T1 (T0,T1 in s)");
  app.add_option("--damping", o.damping,
                 "where the damping acts: absolute (air drag, the paper's eq. 15), relative (rope, hook, pivot "
                 "friction), midpoint (not known); estimate (beta fitted in [0, 2 zeta wn]); auto (estimated "
                 "where the log carries it, else midpoint)")
      ->check(CLI::IsMember({"absolute", "relative", "midpoint", "estimate", "auto"}))
      ->capture_default_str();
  app.add_option("--initial-state", o.initial_state,
                 "the payload at the log's (window's) start: rest, or estimate (it may already swing)")
      ->check(CLI::IsMember({"rest", "estimate"}))
      ->capture_default_str();
  app.add_flag("--offset-known", o.offset_known, "the measurement has no offset (default: estimate one)");
  app.add_flag("--scale-unknown", o.scale_unknown,
               "the measurement's gain is unknown (arbitrary units): estimate it (default: mm, gain 1)");
  app.add_option("--known-damping", o.known_damping, "known damping ratio zeta: estimate wn alone")->check(non_empty);
  app.add_option("--outlier-threshold", o.outlier_threshold,
                 "drop samples whose residual exceeds K robust standard deviations and refit (0: off)")
      ->check(non_empty)
      ->capture_default_str();
  app.add_option("--initial-trolley-velocity", o.initial_trolley_velocity,
                 "the trolley's velocity before the first fitted sample, mm/s (0: it was stopped; a log that starts "
                 "mid-move: its velocity there)")
      ->check(non_empty)
      ->capture_default_str();
  app.add_flag("--json", o.json, "print one JSON object instead of the report");
  app.add_option("--plot", o.plot, "draw the measured swing, the fitted model and the residual into FILE.png");
  app.add_option("--fit-csv", o.fit_csv, "write t, measured, trolley, model, residual of every row to FILE.csv");
  if (const auto code = swayless::examples::parse_command_line(app, argc, argv, program)) return *code;
  try {
    if (o.length && !(std::isfinite(*o.length) && *o.length > 0))
      fail("--length " + show_number(*o.length) + ": the pendulum length must be positive and finite, in mm");
    if (o.plot && o.plot->empty()) fail("--plot needs a file name, got an empty value");
    if (o.fit_csv && o.fit_csv->empty()) fail("--fit-csv needs a file name, got an empty value");
    const auto tools = o.plot ? plot_tools(*o.plot) : std::pair<std::string, std::string>();
    const Log log = read_log(o);
    const swayless::IdentifyOptions<double> io = identify_options(o, log);
    swayless::IdentifyResult<double> r;
    try {
      r = swayless::identify(log.t, log.relative, log.trolley, io);
    } catch (const std::invalid_argument& e) {
      fail("LOG " + o.log + ": " + e.what());  // the checks above leave none expected
    }
    const std::vector<double> model = fitted_model(log, io, r);
    double sum = 0;
    std::size_t count = 0;
    for (std::size_t k = 0; k < model.size(); ++k)
      if (std::isfinite(model[k])) {
        sum += (log.relative[k] - model[k]) * (log.relative[k] - model[k]);
        ++count;
      }
    const double rms =
        count > 0 ? std::sqrt(sum / static_cast<double>(count)) : std::numeric_limits<double>::quiet_NaN();
    const nlohmann::ordered_json j = to_json(o, log, io, r, rms);
    if (o.fit_csv) write_fit_table(*o.fit_csv, "--fit-csv", log, model);
    if (o.plot) {
      std::string title = o.log.substr(o.log.find_last_of('/') + 1) + ": ";
      if (r.ok())
        title += "wn = " + show_number(std::round(r.wn * 1e4) / 1e4) + " +- " +
                 show_number(std::round(r.wn_std * 1e4) / 1e4) +
                 " rad/s, zeta = " + show_number(std::round(r.zeta * 1e4) / 1e4) + " (" +
                 (r.input_damping_estimated ? std::string("damping estimated")
                                            : swayless::to_string(io.damping) + std::string(" damping")) +
                 ")";
      else
        title += std::string("no valid fit (") + swayless::to_string(r.status) + ")";
      plot(*o.plot, tools, log, model, title);
    }
    if (o.json)
      std::cout << j.dump(2) << "\n";
    else
      print_report(j);
    return r.ok() ? 0 : exit_not_valid;
  } catch (const std::invalid_argument& e) {
    fail(swayless::examples::flag_message(e.what()));
  } catch (const std::exception& e) {
    std::cerr << program << ": internal error: " << e.what() << "\n";
    return exit_internal_error;
  }
}
