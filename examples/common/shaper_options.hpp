#pragma once
/// @file common/shaper_options.hpp
/// The shaper's command-line options, one set of names for every example
/// program, and the one place that turns them into a ShaperConfig:
///
///     --preset default|paper  --lock adaptive|window  --target-residual R
///     --K  --v-max  --distance  --window LO,HI  --known-damping Z  --estimator
///     --sample-rate HZ (alias --rate)
///
/// and, for programs that simulate or drive a real rig (add_rig_options_to()),
/// the options of ShaperConfig's real-rig block:
///
///     --drive-accel MM_S2  --damping absolute|relative|midpoint  --pre-roll S
///     --initial-state rest|estimate|detect  --sharp-first-ramp-up-to S
///     --command-latency S  --scale-unknown  --second-mode off|on|automatic
///     --second-mode-share chain|free  --second-mode-decay tied|free  --latency-fit declared|estimated|automatic
///     --latency S
///
/// `--assume-zeta` (the old name of --known-damping) still works and prints a
/// deprecation warning on stderr. The defaults are the library's
/// (ShaperConfig<double>{}, or ShaperConfig<double>::paper() with --preset
/// paper: every field no flag set), so a CLI default cannot drift from the
/// core's. --window implies --lock window.
///
/// Validation stays in the library: config() only parses what CLI11 cannot
/// (the LO,HI pair); RealTimeShaper, fit_samples_for and the simulation check
/// every value and throw std::invalid_argument naming it. flag_message() turns
/// such a message into the CLI's words by naming the flag that set the value.

#include <CLI/CLI.hpp>
#include <cstdlib>
#include <initializer_list>
#include <iostream>
#include <optional>
#include <stdexcept>
#include <string>
#include <swayless/common/validate.hpp>
#include <swayless/shaper/real_time_shaper.hpp>
#include <utility>
#include <vector>

#include "common/cli.hpp"

namespace swayless::examples {

/// "LO,HI": exactly two numbers, each the whole of its part.
/// @throws std::invalid_argument naming `flag` and the text otherwise.
inline std::vector<double> parse_number_pair(const std::string& text, const std::string& flag) {
  const auto bad = [&] { throw std::invalid_argument(flag + " needs exactly two numbers LO,HI, got '" + text + "'"); };
  std::vector<double> v;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = text.find(',', start);
    const std::string part = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    char* end = nullptr;
    const double x = std::strtod(part.c_str(), &end);
    if (part.empty() || end != part.c_str() + part.size()) bad();
    v.push_back(x);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  if (v.size() != 2) bad();
  return v;
}

/// --sample-rate (alias --rate): the measurement (camera) rate, Hz.
inline CLI::Option* add_sample_rate_option(CLI::App& app, double& rate, const std::string& help) {
  return app.add_option("--sample-rate,--rate", rate, help)->check(non_empty)->capture_default_str();
}

/// A library argument (as validate.hpp's messages name it) and the flag that sets it.
struct FlagName {
  const char* argument;
  const char* flag;
};

/// The arguments the options of this header set, and the simulated plant's
/// --wn and --zeta of the examples that have one.
inline constexpr FlagName shaper_flag_names[] = {
    {"first-step gain K", "--K"},
    {"v_max", "--v-max"},
    {"distance", "--distance"},
    {"window_start", "--window"},
    {"window_end", "--window"},
    {"known damping ratio", "--known-damping"},
    {"the sample rate", "--sample-rate"},
    {"sample_rate", "--sample-rate"},
    {"natural frequency wn", "--wn"},
    {"damping ratio zeta", "--zeta"},
    {"drive_acceleration", "--drive-accel"},
    {"pre_roll (s)", "--pre-roll"},
    {"command_latency (s)", "--command-latency"},
    {"latency (s)", "--latency"},
};

/// A library error in the CLI's words: "--flag: <message>" when the message
/// ("<who>: <argument> must …", validate.hpp) is about an argument a flag sets
/// (this header's table, then `more`), else the message as it is (also one
/// that starts with a flag already). The message already names the value.
inline std::string flag_message(const std::string& message, std::initializer_list<FlagName> more = {}) {
  if (message.rfind("--", 0) == 0) return message;  // already names its flag
  const std::size_t colon = message.find(": ");
  const std::size_t must = colon == std::string::npos ? std::string::npos : message.find(" must ", colon);
  if (must == std::string::npos) return message;
  const std::string argument = message.substr(colon + 2, must - colon - 2);
  for (const FlagName& f : shaper_flag_names)
    if (argument == f.argument) return std::string(f.flag) + ": " + message;
  for (const FlagName& f : more)
    if (argument == f.argument) return std::string(f.flag) + ": " + message;
  return message;
}

/// The shaper's options, bound to a ShaperConfig that starts at the library's defaults.
class ShaperOptions {
 public:
  /// `program` prefixes the deprecation warning; `known_damping` is the default
  /// of --known-damping (none: estimate ζ).
  explicit ShaperOptions(std::string program, std::optional<double> known_damping = std::nullopt,
                         std::string preset = "default")
      : program_(std::move(program)), preset_(std::move(preset)) {
    config_.known_damping = known_damping;
    window_ = detail::show_number(config_.window_start) + "," + detail::show_number(config_.window_end);
  }

  /// Registers the options of the file comment on `app`, bound to this object
  /// (which must outlive the parse and stay where it is).
  void add_to(CLI::App& app) {
    app.add_option("--preset", preset_,
                   "default: the library's defaults (the shaper decides when to lock, the damping, the swing, the "
                   "offset); paper: the paper's algorithm (its window, model and filter; ShaperConfig::paper())")
        ->check(CLI::IsMember({"default", "paper"}))
        ->capture_default_str();
    lock_ = add_enum_option(app, "--lock", lock_timing_,
                            "when to lock: adaptive (as soon as the estimate is precise enough for the move; the "
                            "default preset) or window (at the end of --window; the paper preset)");
    app.add_option("--target-residual", config_.target_residual,
                   "--lock adaptive: lock once the filter leaves at most this fraction of the unshaped swing over "
                   "the estimate's 95 % interval")
        ->check(non_empty)
        ->capture_default_str();
    app.add_option("--K", config_.K, "first-step gain K of the filter, in (0, 1]")
        ->check(non_empty)
        ->capture_default_str();
    app.add_option("--v-max", config_.v_max, "maximum trolley speed, mm/s")->check(non_empty)->capture_default_str();
    app.add_option("--distance", config_.distance, "move length, mm (negative: backwards)")
        ->check(non_empty)
        ->capture_default_str();
    window_option_ = app.add_option("--window", window_,
                                    "identification window LO,HI, s from the step (lock at HI; implies --lock window)")
                         ->capture_default_str();
    std::string known_help = "known damping ratio: estimate wn alone";
    if (!config_.known_damping) known_help += " (default: estimate zeta too)";
    CLI::Option* known = app.add_option("--known-damping", config_.known_damping, known_help)->check(non_empty);
    if (config_.known_damping) known->default_str(detail::show_number(*config_.known_damping));
    app.add_option("--assume-zeta", config_.known_damping, "deprecated name of --known-damping")
        ->group("Deprecated")
        ->check(non_empty)
        ->each([this](const std::string&) {
          std::cerr << program_ << ": warning: --assume-zeta is deprecated, use --known-damping\n";
        })
        ->excludes(known);
    add_enum_option(app, "--estimator", config_.estimator,
                    "refined: least-squares fit at lock (default); pointwise: the paper's eq. 21 solve at lock");
    add_sample_rate_option(app, sample_rate_, "measurement rate, Hz");
  }

  /// Registers the real-rig options of the file comment on `app` (as add_to()).
  void add_rig_options_to(CLI::App& app) {
    app.add_option("--drive-accel", config_.drive_acceleration,
                   "the drive's acceleration limit, mm/s^2, declared to the shaper: every velocity change is then a "
                   "ramp of one duration (default: an ideal drive, velocity steps)")
        ->check(non_empty);
    damping_ =
        add_enum_option(app, "--damping", config_.damping,
                        "where the shaper assumes the damping acts: absolute (air drag, the paper's eq. 15), relative "
                        "(on the swing), midpoint (not known)");
    app.add_option("--pre-roll", config_.pre_roll,
                   "seconds the shaper watches the payload (commanding 0) before it steps; times count from its start")
        ->check(non_empty)
        ->capture_default_str();
    initial_state_ = add_enum_option(
        app, "--initial-state", config_.initial_state,
        "the payload at the start: rest, estimate (it may swing; needs --pre-roll), detect (estimate the "
        "swing only if the pre-roll shows one)");
    app.add_option("--sharp-first-ramp-up-to", config_.sharp_first_ramp_up_to,
                   "with --drive-accel: the first step ramps at the drive's limit only while v_max/accel is at most "
                   "S seconds (a slower drive ramps every change over v_max/accel)")
        ->check(non_empty)
        ->capture_default_str();
    app.add_option("--command-latency", command_latency_,
                   "s from the lock until the drive can execute a switch (the schedule's transmission); no switch "
                   "is scheduled earlier (default 0; 0.05 with crane_driver --stepper sim)")
        ->check(non_empty);
    app.add_flag("--scale-unknown", scale_unknown_,
                 "the measurement's gain is unknown and estimated with the mode (arbitrary units, or the payload's "
                 "share of the first mode on a hook-and-payload rig)");
    add_enum_option(app, "--second-mode", config_.second_mode,
                    "a second mode of the same input in the lock-time fit (a hook-and-payload rig): off, on, "
                    "automatic (fitted where the log resolves it and it explains significantly more)");
    add_enum_option(app, "--second-mode-share", config_.second_mode_share,
                    "the two-mode fit's share of the first mode: chain (fixed by the two frequencies: the camera on "
                    "the payload of a hook-and-payload rig), free (fitted: a marker anywhere else)");
    add_enum_option(app, "--second-mode-decay", config_.second_mode_decay,
                    "the second mode's damping: tied (to the first mode's decay rate: a chain), free (fitted with "
                    "both gains: a fast transient of rope, hook or sensor mount excited by the step's jerk)");
    latency_fit_ =
        add_enum_option(app, "--latency-fit", config_.latency_fit,
                        "the drive's latency (the swing sees the trolley's motion late): automatic (estimated where no "
                        "encoder is fed, kept where the log shows it), estimated, declared (--latency)");
    app.add_option("--latency", config_.latency, "the drive's latency, s, declared (default 0)")->check(non_empty);
  }

  /// The ShaperConfig of the parsed options, as the library accepts it: RealTimeShaper
  /// has validated it, and the refined fit's buffer holds every sample to the lock at
  /// --sample-rate (fit_samples_for).
  /// @throws std::invalid_argument on a malformed --window, or the library's error
  ///         naming a bad value (flag_message() adds the flag).
  ShaperConfig<double> config() const {
    ShaperConfig<double> c = config_;
    if (paper()) {  // the paper's values where no flag set them
      const ShaperConfig<double> p = ShaperConfig<double>::paper();
      c.late_lock = p.late_lock;
      c.offset_known = p.offset_known;
      c.capacity = p.capacity;
      c.damping_fit = p.damping_fit;
      if (!given(damping_)) c.damping = p.damping;
      if (!given(initial_state_)) c.initial_state = p.initial_state;
      if (!given(latency_fit_)) c.latency_fit = p.latency_fit;
    } else if (given(damping_)) {
      c.damping_fit = DampingFit::declared;  // --damping declares the mechanism
    }
    c.lock_timing = given(lock_)                         ? lock_timing_
                    : (paper() || given(window_option_)) ? LockTiming::window
                                                         : LockTiming::adaptive;
    const std::vector<double> w = parse_number_pair(window_, "--window");
    c.window_start = w[0];
    c.window_end = w[1];
    c.scale_known = !scale_unknown_;
    c.command_latency = command_latency_.value_or(c.command_latency);
    RealTimeShaper<double>{c};  // the library's checks, before the window is used below
    // the fit keeps every sample from the shaper's start: the pre-roll's too
    // (the adaptive lock thins its buffer instead)
    if (c.estimator == EstimatorKind::refined && c.lock_timing == LockTiming::window)
      c.capacity = fit_buffer(c.pre_roll, c.window_end);
    return c;
  }

  /// --preset paper.
  bool paper() const noexcept { return preset_ == "paper"; }

  double sample_rate() const noexcept { return sample_rate_; }
  bool command_latency_given() const noexcept { return command_latency_.has_value(); }

 private:
  /// fit_samples_for at --sample-rate for the pre-roll and the window; its error names the flags.
  std::size_t fit_buffer(double pre_roll, double window_end) const {
    try {
      return fit_samples_for(pre_roll + window_end, sample_rate_);
    } catch (const std::invalid_argument& e) {
      const std::string named = flag_message(e.what());  // a bad rate
      if (named != e.what()) throw std::invalid_argument(named);
      const std::string after = pre_roll > 0 ? " after --pre-roll " + detail::show_number(pre_roll) : "";
      throw std::invalid_argument("--sample-rate " + detail::show_number(sample_rate_) + " with --window ending at " +
                                  detail::show_number(window_end) + " s" + after + ": " +
                                  e.what());  // more than the buffer holds
    }
  }

  static bool given(const CLI::Option* o) { return o != nullptr && o->count() > 0; }

  std::string program_;
  std::string preset_;
  ShaperConfig<double> config_;
  LockTiming lock_timing_ = LockTiming::adaptive;
  CLI::Option* lock_ = nullptr;
  CLI::Option* window_option_ = nullptr;
  CLI::Option* damping_ = nullptr;
  CLI::Option* initial_state_ = nullptr;
  CLI::Option* latency_fit_ = nullptr;
  std::string window_;
  bool scale_unknown_ = false;
  std::optional<double> command_latency_;
  double sample_rate_ = 300;  // Hz, the paper's camera
};

}  // namespace swayless::examples
