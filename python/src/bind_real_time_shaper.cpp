// Bindings of shaper/real_time_shaper.hpp: Shaper, the real-time shaper (paper
// Algorithm 1).

#include <cstdint>
#include <optional>
#include <string>
#include <utility>

#include "common.hpp"

namespace swayless_py {
namespace {

using Shaper = swayless::RealTimeShaper<double>;

const char* shaper_doc = R"doc(
The real-time identify-then-shape state machine of the paper's Algorithm 1
(C++ RealTimeShaper<double>, shaper.hpp).

0. Optionally listen(t, x) while the crane is idle: the idle history is the
   fit's pre-roll (the swing, the camera's zero, the noise level); the first
   update() after it is the step. Times are then the caller's clock.
1. From t = 0 (or the first update() after listening) command the first step
   K v_max.
2. Feed every measured payload position (t, x) to the algebraic estimator
   (eq. 21, or eq. 20 alone with known_damping). Every sample is also stored.
3. Lock (lock_info.reason): by default (lock_timing="adaptive") at the first
   trial fit precise enough for the move (target_residual), or at the last
   sample from which the filter's first switch can still be scheduled, or at
   the first step's travel deadline; with lock_timing="window" (the paper; a
   window= given implies it) at the first sample with t >= hi. The estimate:
   estimator="refined" (default): the least-squares fit of all samples since
   the step (RefinedEstimator; reaches the Cramer-Rao bound, reports wn_std);
   estimator="pointwise": the paper's eq. 21 solve, the latest valid one in
   the window. Design the TDF from it (eqs. 6, 8) and schedule the staircase:
   switches T1, T2, t_f, t_f+T1, t_f+T2 (t_f = |distance|/v_max).
   A refined zeta < 0 (noise, zeta ~ 0) is projected onto zeta = 0 by a refit
   with zeta held at 0 (lock_info.damping_clamped); if the fit fails, the
   pointwise estimate is used (lock_info.used_fallback).
4. Then command the scheduled staircase; 0 after the last switch.

If the identified first switch is already past at lock (the paper's failure
case), late_lock="reschedule" (default) designs the rest of the move from the
lock; "postpone" (the paper's preset) postpones both delays by the fewest whole
damped periods m <= max_extra_periods (lock_info.extra_periods = m); "stop"
faults. A non-oscillatory mode (zeta >= 0.98 identified) finishes the move
without a filter (lock_info.non_oscillatory). A fault commands velocity 0 from
then on; .fault names the reason.

All arguments are keyword-only. The defaults decide from the data what a user
does not know (preset="default"); preset="paper" is the paper's algorithm
exactly (ShaperConfig::paper(): its window, its model, its filter). Arguments
left at None take the preset's value.

Parameters
----------
preset : {"default", "paper"}, default "default"
    The defaults of every argument left at None (see above).
K : float, default 0.25
    First-step gain, in (0, 1]: the first command is K v_max.
v_max : float, default 240
    Maximum trolley speed (length/s), > 0.
distance : float, default 600
    Signed move length (length units), non-zero; t_f = |distance| / v_max must
    exceed the window end.
window : (float, float) or None, default None
    Identification window (lo, hi), s from the step, of lock_timing="window":
    the lock happens at the first sample with t >= hi. Given, it implies
    lock_timing="window"; None: (0.35, 0.6), used only by that timing.
lock_timing : {"adaptive", "window"} or None, default None
    When to lock: "adaptive" as soon as the estimate is precise enough
    (target_residual), "window" at the window's end. None: "window" if a
    window is given or preset="paper", else "adaptive".
target_residual : float, default 0.001
    lock_timing="adaptive": lock once the filter designed from a trial fit
    leaves at most this fraction of the unshaped swing anywhere in the
    estimate's 95 % interval, in (0, 1) (0.001: std(wn)/wn <= 1 % at K = 1/4).
    Larger locks sooner (a shorter move) for a larger residual.
trial_spacing : float, default 0.1
    lock_timing="adaptive": a trial fit every trial_spacing of the elapsed
    time, > 0.
known_damping : float or None, default None
    Known damping ratio in [0, 1): identify wn alone (eq. 20).
late_lock : {"reschedule", "postpone", "stop"} or LateLockPolicy or None, default None
    What to do when the identified first switch is already past at the lock
    (None: "reschedule"; the paper's preset "postpone").
max_extra_periods : int, default 4
    Longest postponement, damped periods, in [0, 1000].
estimator : {"refined", "pointwise"}, default "refined"
    Which estimate the lock takes.
offset_known : bool or None, default None (the default preset False, the paper's True)
    False: the measurements carry an unknown constant offset (camera-to-marker
    mounting), fitted by the refined estimator (and removed from the pointwise
    one by subtracting the first sample).
capacity : int or None, default None (1024; the paper's preset 4096)
    Samples stored for the fit (allocated here), in [8, 2**20]. The
    driven-mode fit thins a full buffer (every other sample); the paper's
    ideal-step fit needs window_end * sample rate.
outlier_threshold : float, default 4.5
    Outlier rejection of the fit, in robust standard deviations (<= 0: off).
max_relative_std : float, default 0.25
    The refined estimate is used only if wn_std <= max_relative_std * wn; else
    the shaper faults (ShaperFault.estimate_too_uncertain) and commands 0.
    inf disables the gate.
sample_timeout : float, default 0.2
    While identifying, no accepted sample for longer than this (s) faults the
    shaper (sample_timeout). Pass x = nan for a lost frame: its time still counts.
max_consecutive_rejected : int, default 32
    Samples in a row with an unusable time (nan, negative, backwards) before
    the shaper faults (sample_stream_lost), >= 1.
identification_travel_limit : float, default 0.5
    Fraction of the move, in (0, 1], the first step may travel before the lock
    (identification_overrun).
drive_acceleration : float or None, default None
    The drive's acceleration limit (length/s^2, > 0). Set: every velocity
    change is commanded as a ramp. The first step ramps at the limit, over
    first_ramp_time = K * v_max / drive_acceleration (a sharper step to
    identify from), every later change over ramp_time = v_max /
    drive_acceleration, and the remaining switches are designed to cancel the
    mode with those ramps (the move ends exactly on target). A slow drive
    (ramp_time > sharp_first_ramp_up_to) ramps every change over ramp_time:
    the staircase convolved with a boxcar, which keeps the filter's zeros.
    The identification uses the ramped input. None: ideal velocity steps.
damping : {"absolute", "relative", "midpoint"} or None, default None
    Declares where the swing's damping acts: "absolute" on the payload's
    absolute velocity (air drag; the paper's eq. 15), "relative" on the swing
    itself (rope, hook and pivot friction), "midpoint" when not known
    (halfway). Given, damping_fit is "declared". None: the preset's (the
    default decides from the data, damping_fit="automatic"; the paper's
    "absolute").
damping_fit : {"declared", "estimated", "automatic"} or None, default None
    The damping mechanism of the lock-time fit: "declared" (damping=),
    "estimated" (fitted), "automatic" (fitted where the data resolve it; the
    default preset's).
pre_roll : float, default 0
    Seconds the shaper watches the payload, commanding 0, before it steps.
    Times passed to update() count from the shaper's start; the window counts
    from the step.
initial_state : {"rest", "estimate", "detect"} or None, default None
    The payload's swing at the start: "rest" assumes it hangs still (the
    paper's preset); "estimate" fits the swing it has and designs the move to
    cancel it too; "detect" (the default preset) fits both and estimates the
    swing only if the idle samples (listen(), or a pre-roll) show one (a
    chi-square test at 0.1 %). With lock_timing="window", "estimate" needs
    pre_roll > 0.
scale_known : bool, default True
    False: the gain of the measurement is unknown and estimated with the mode
    (a signal in arbitrary units, or the payload's share of the first mode on
    a hook-and-payload rig, about 1.05 on the example rig, where a gain held at
    1 biases the estimate by about -5.6 %). Widens the scatter of the estimate.
sharp_first_ramp_up_to : float, default 0.5
    With drive_acceleration: the first step ramps at the drive's limit
    (K * v_max / drive_acceleration, a sharper step to identify from) only while
    the common ramp time v_max / drive_acceleration is at most this many
    seconds; a slower drive ramps every change over the common time. >= 0.
second_mode : {"off", "on", "automatic"}, default "automatic"
    A second mode of the same input in the lock-time fit (a hook-and-payload
    rig, where the payload follows Gamma1 r1 + (1 - Gamma1) r2 and the one-mode
    fit with the gain held at 1 is biased by Gamma1 != 1): "automatic" fits it
    only where the one-mode estimate is significantly biased (5 %) and the
    second mode's share is resolved (1 %), else the one-mode fit (a single
    pendulum).
second_mode_share : {"chain", "free"}, default "chain"
    The two-mode fit's share of the first mode: "chain" takes
    Gamma1 = w2^2 / (w2^2 - w1^2) (the camera on the payload of a
    hook-and-payload rig: the payload's jerk is 0 just after a velocity step),
    "free" fits it (a marker on the hook, or any other two-mode plant).
second_mode_decay : {"tied", "free"}, default "tied"
    The second mode's damping: "tied" to the first mode's decay rate (a
    chain); "free" fits it with both modes' gains (a fast transient of rope,
    hook or sensor mount excited by the step's jerk); with the latency
    estimated, its profile fits the transient at every latency (costlier).
command_latency : float, default 0.0
    s from a sample to the drive executing a command sent then (the host's
    cycle, the serial line, the drive's own buffer): the rest of the move is
    designed with no switch earlier than the lock plus this. >= 0.
latency : float, default 0.0
    s, >= 0: the drive's latency (the swing sees the trolley's motion this late:
    a drive that executes each command late), as declared.
latency_fit : {"declared", "estimated", "automatic"} or None, default None
    None: the preset's ("automatic" by default, "declared" for preset="paper").
    "automatic" estimates the latency in [0, max_latency] where the trolley is
    not measured (no encoder fed) and keeps it where the log shows it (a
    chi-square test at 0.1 %), else `latency`; "estimated" always estimates it;
    "declared" uses `latency`.
max_latency : float, default 0.15
    s, in [0.001, 10]: the estimated latency's range.

Raises
------
ValueError
    On an invalid configuration (the C++ message names the value).
TypeError
    If estimator is not a string, late_lock not a string or LateLockPolicy, or
    an argument is unknown or positional.

Deprecated keywords (one release, DeprecationWarning): zeta= (use
known_damping=), max_samples= (use capacity=).

Examples
--------
>>> sh = swayless.Shaper(K=0.25, v_max=240, distance=600)
>>> sh.listen(t_idle, x_idle)      # while the crane is idle (optional)
>>> v, phase = sh.update(t, x)     # per sample, in the control loop
>>> v_arr, phase_arr = sh.run(t_arr, x_arr)   # or whole arrays (offline)
)doc";

}  // namespace

void bind_real_time_shaper(py::module_& m) {
  py::class_<Shaper> shaper(m, "Shaper", shaper_doc);
  std::apply(
      [&](auto&&... args) {
        shaper.def(py::init(taking_shaper_kwargs<>([](const ShaperKwargs& k) { return Shaper(shaper_config(k)); })),
                   py::kw_only(), args...);
      },
      shaper_kwargs_args(py::none(), py::none()));
  shaper
      .def(
          "listen",
          [](Shaper& s, double t, double x, std::optional<double> trolley) {
            const auto c = trolley ? s.listen(t, x, *trolley) : s.listen(t, x);
            return py::make_tuple(c.velocity, c.phase);
          },
          py::arg("t"), py::arg("x"), py::arg("trolley") = py::none(), R"doc(
Feed one payload position measured while the crane is idle, before the move
(a camera runs before a move is commanded). Nothing is commanded: returns
(0.0, ShaperPhase.listening). The idle history is the fit's pre-roll: the
swing the payload has, the camera's zero and the noise level come from it.
The first listen() sets the shaper's origin (times are the caller's clock, any
origin); the first update() after it is the step. After the step, listen() is
update().

Parameters
----------
t : float
    Time stamp, the caller's clock, s.
x : float
    Measured absolute payload position (NaN for a lost frame).
trolley : float, optional
    The measured trolley position at t (an encoder).

Returns
-------
(velocity, phase) : (float, ShaperPhase)
)doc")
      .def(
          "update",
          [](Shaper& s, double t, double x, std::optional<double> trolley) {
            const auto c = trolley ? s.update(t, x, *trolley) : s.update(t, x);
            return py::make_tuple(c.velocity, c.phase);
          },
          py::arg("t"), py::arg("x"), py::arg("trolley") = py::none(), R"doc(
Feed one measured payload position (O(1), no allocation).

Non-finite, negative-time or out-of-order samples are ignored (counted in
rejected_samples) and the previous command is repeated.

Parameters
----------
t : float
    Time of the measurement, s from the shaper's start (= from the step
    without a pre-roll).
x : float
    Payload position (absolute, from its position at rest at the start), or
    nan for a lost frame.
trolley : float or None, default None
    The measured trolley position (encoder, step count) at t, from the start.
    Given, the identification uses it as its input; None: the commanded motion
    through the declared drive. The payload's swing is x - trolley.

Returns
-------
velocity : float
    The velocity to command now.
phase : ShaperPhase
    The state after this sample.)doc")
      .def(
          "run",
          [](Shaper& s, const ArrayLike& t, const ArrayLike& x, const py::object& trolley) {
            py::array_t<double> v;
            py::array_t<std::int8_t> ph;
            DoubleArray xi_array;
            const double* pxi = nullptr;
            if (!trolley.is_none()) {
              xi_array = vector_arg(trolley, "trolley");
              require_same_length(vector_arg(x.obj, "x"), "x", xi_array, "trolley");
              pxi = xi_array.data();
            }
            feed_samples(t, x, [&](py::ssize_t n) {
              v = py::array_t<double>(n);
              ph = py::array_t<std::int8_t>(n);
              return [&s, pxi, pv = v.mutable_data(), pp = ph.mutable_data()](py::ssize_t i, double ti, double xi) {
                const auto c = pxi ? s.update(ti, xi, pxi[i]) : s.update(ti, xi);
                pv[i] = c.velocity;
                pp[i] = static_cast<std::int8_t>(c.phase);
              };
            });
            return py::make_tuple(v, ph);
          },
          py::arg("t"), py::arg("x"), py::arg("trolley") = py::none(), R"doc(
Feed whole 1-D arrays in one C++ call, the GIL released; exactly equivalent to
update() per sample in order (continues from the current state).

Offline, x does not react to the commands; for a closed loop use
simulate_maneuver() or call update() inside your own loop.

Parameters
----------
t, x : array_like
    1-D arrays of the same length: sample times (s from the start) and positions.
trolley : array_like or None, default None
    The measured trolley positions at those times (update()'s trolley).

Returns
-------
velocity : numpy.ndarray
    float64 array of the commands after each sample.
phase : numpy.ndarray
    int8 array of ShaperPhase codes.

Raises
------
TypeError
    For non-numeric input.
ValueError
    For arrays that are not 1-D or have different lengths.)doc")
      .def(
          "velocity_at",
          [](const Shaper& s, const ArrayLike& t) {
            return map_unary<double>(t.obj, "t", [&s](double v) { return s.velocity_at(v); });
          },
          py::arg("t"), R"doc(
The command for time(s) t under the current state, without side effects.

Parameters
----------
t : float or array_like
    Time(s), s from the start (any shape).

Returns
-------
float or numpy.ndarray
    The velocity, of t's shape.)doc")
      .def("reset", &Shaper::reset, "Start a new move (the shaper's start is again t = 0).")
      .def_property_readonly("start_time", &Shaper::start_time,
                             "s, the shaper's origin: the first listen()'s time (0 if it never listened)")
      .def_property_readonly("step_time", &Shaper::step_time,
                             "s, when the first step is (or will be) commanded, the caller's clock")
      .def_property_readonly("ramp_time", &Shaper::ramp_time,
                             "s, the ramp of every velocity change after the first (0 without drive_acceleration)")
      .def_property_readonly("end_time", &Shaper::end_time,
                             "s from the start, the end of the scheduled move (last switch + ramp_time); valid after "
                             "the lock")
      .def(
          "commanded_trolley_position",
          [](const Shaper& s, const ArrayLike& t) {
            return map_unary<double>(t.obj, "t", [&s](double v) { return s.commanded_trolley_position(v); });
          },
          py::arg("t"), R"doc(
The trolley position the commands give from the start, while identifying (the
first step, ramped if declared): the identification's input without a
measured trolley.

Parameters
----------
t : float or array_like
    Time(s), s from the start.

Returns
-------
float or numpy.ndarray
    The position, of t's shape.)doc")
      .def_property_readonly("phase", &Shaper::phase, "ShaperPhase")
      .def_property_readonly("fault", &Shaper::fault, "ShaperFault (none unless faulted)")
      .def_property_readonly(
          "fault_message", [](const Shaper& s) { return std::string(swayless::describe(s.fault())); },
          "human-readable fault")
      .def_property_readonly(
          "lock_info", [](const Shaper& s) { return s.lock_info(); }, "LockInfo (a copy)")
      .def_property_readonly(
          "candidate", [](const Shaper& s) { return s.candidate(); },
          "latest valid ModeEstimate inside the window so far (what a lock would use)")
      .def_property_readonly(
          "estimate", [](const Shaper& s) { return s.pointwise_estimator().estimate(); },
          "the pointwise (eq. 21) estimator's latest ModeEstimate")
      .def_property_readonly(
          "refined_estimator", [](const Shaper& s) { return s.refined_estimator(); },
          "a copy of the shaper's RefinedEstimator (its stored samples; .refine() on the copy leaves the shaper "
          "untouched)")
      .def_property_readonly("rejected_samples", &Shaper::rejected_samples, "number of ignored samples")
      .def_property_readonly(
          "switch_times", [](const Shaper& s) { return to_numpy<double>(s.switch_times()); },
          "numpy array of the 5 scheduled switch times (zeros until a successful lock)")
      .def_property_readonly(
          "velocities", [](const Shaper& s) { return to_numpy<double>(s.velocities()); },
          "numpy array of the 5 scheduled velocities; velocities[i] holds until switch_times[i]")
      .def("schedule", &Shaper::schedule, R"doc(
The scheduled staircase as a Profile.

Returns
-------
Profile
    The five switch times and velocities (a drive that times its own switches
    executes this instead of sampling update()).

Raises
------
RuntimeError
    Before a successful lock (there is no schedule yet).)doc")
      .def_property_readonly("first_step_velocity", &Shaper::first_step_velocity, "K v_max, signed as distance")
      .def_property_readonly(
          "K", [](const Shaper& s) { return s.config().K; }, "first-step gain")
      .def_property_readonly(
          "v_max", [](const Shaper& s) { return s.config().v_max; }, "maximum trolley speed")
      .def_property_readonly(
          "distance", [](const Shaper& s) { return s.config().distance; }, "signed move length")
      .def_property_readonly(
          "window", [](const Shaper& s) { return std::make_pair(s.config().window_start, s.config().window_end); },
          "identification window (lo, hi), s")
      .def_property_readonly(
          "known_damping", [](const Shaper& s) { return s.config().known_damping; }, "known damping ratio, or None")
      .def_property_readonly(
          "late_lock", [](const Shaper& s) { return s.config().late_lock; }, "LateLockPolicy")
      .def_property_readonly(
          "max_extra_periods", [](const Shaper& s) { return s.config().max_extra_periods; },
          "longest postponement allowed, damped periods")
      .def_property_readonly(
          "estimator", [](const Shaper& s) { return std::string(swayless::to_string(s.config().estimator)); },
          "'refined' or 'pointwise': which estimate the lock takes")
      .def_property_readonly(
          "offset_known", [](const Shaper& s) { return s.config().offset_known; },
          "False: an unknown constant measurement offset is estimated")
      .def_property_readonly(
          "capacity", [](const Shaper& s) { return s.config().capacity; }, "samples stored for the fit")
      .def_property_readonly(
          "max_relative_std", [](const Shaper& s) { return s.config().max_relative_std; },
          "largest wn_std / wn the shaper shapes on")
      .def_property_readonly(
          "sample_timeout", [](const Shaper& s) { return s.config().sample_timeout; },
          "longest time without an accepted sample while identifying, s")
      .def_property_readonly(
          "max_consecutive_rejected", [](const Shaper& s) { return s.config().max_consecutive_rejected; },
          "samples in a row with an unusable time before the shaper faults")
      .def_property_readonly(
          "identification_travel_limit", [](const Shaper& s) { return s.config().identification_travel_limit; },
          "fraction of the move the first step may travel before the lock")
      .def_property_readonly(
          "identification_deadline", [](const Shaper& s) { return s.identification_deadline(); },
          "time from the start at which identification gives up, s")
      .def_property_readonly(
          "drive_acceleration", [](const Shaper& s) { return s.config().drive_acceleration; },
          "the declared drive acceleration limit (length/s^2), or None for ideal steps")
      .def_property_readonly(
          "damping", [](const Shaper& s) { return std::string(swayless::to_string(s.config().damping)); },
          "where the damping is assumed to act: 'absolute', 'relative' or 'midpoint'")
      .def_property_readonly(
          "pre_roll", [](const Shaper& s) { return s.config().pre_roll; }, "s the shaper watches before it steps")
      .def_property_readonly(
          "initial_state", [](const Shaper& s) { return std::string(swayless::to_string(s.config().initial_state)); },
          "'rest', 'estimate' or 'detect'")
      .def_property_readonly(
          "scale_known", [](const Shaper& s) { return s.config().scale_known; },
          "False: the measurement's gain is estimated with the mode")
      .def_property_readonly(
          "second_mode", [](const Shaper& s) { return std::string(swayless::to_string(s.config().second_mode)); },
          "'off', 'on' or 'automatic': a second mode in the lock-time fit")
      .def_property_readonly(
          "second_mode_share",
          [](const Shaper& s) { return std::string(swayless::to_string(s.config().second_mode_share)); },
          "'chain' or 'free': the two-mode fit's share of the first mode")
      .def_property_readonly(
          "second_mode_decay",
          [](const Shaper& s) { return std::string(swayless::to_string(s.config().second_mode_decay)); },
          "'tied' or 'free': the second mode's damping (free: a fast transient)")
      .def_property_readonly(
          "command_latency", [](const Shaper& s) { return s.config().command_latency; },
          "s: no switch is scheduled earlier than the lock plus this")
      .def_property_readonly(
          "latency", [](const Shaper& s) { return s.config().latency; }, "s: the declared drive latency")
      .def_property_readonly(
          "latency_fit", [](const Shaper& s) { return std::string(swayless::to_string(s.config().latency_fit)); },
          "'declared', 'estimated' or 'automatic': how the fit treats the drive's latency")
      .def_property_readonly(
          "max_latency", [](const Shaper& s) { return s.config().max_latency; }, "s: the estimated latency's range")
      .def_property_readonly(
          "first_ramp_time", [](const Shaper& s) { return s.first_ramp_time(); },
          "s the first step ramps over (0 for an ideal drive)")
      .def_property_readonly(
          "outlier_threshold", [](const Shaper& s) { return s.config().outlier_threshold; },
          "outlier threshold of the fit, robust standard deviations (<= 0: off)")
      .def("__repr__", [](const Shaper& s) {
        const auto& c = s.config();
        std::string r = "Shaper(K=" + fmt(c.K) + ", v_max=" + fmt(c.v_max) + ", distance=" + fmt(c.distance) +
                        ", window=(" + fmt(c.window_start) + ", " + fmt(c.window_end) + ")";
        if (c.known_damping) r += ", known_damping=" + fmt(*c.known_damping);
        r += ", estimator='" + std::string(swayless::to_string(c.estimator)) + "'";
        if (!c.offset_known) r += ", offset_known=False";
        return r + ", phase='" + swayless::to_string(s.phase()) + "')";
      });
}

}  // namespace swayless_py
