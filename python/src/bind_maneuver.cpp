// Bindings of sim/maneuver.hpp: simulate_maneuver(), a whole move in closed
// loop on a simulated crane, and its ManeuverResult and ManeuverTrace.

#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include "common.hpp"

namespace swayless_py {
namespace {

using Linear = swayless::LinearModePlant<double>;
using Pendulum = swayless::PendulumPlant<double>;
using Profile = swayless::Profile<double>;

/// The numpy view of ManeuverTrace.
struct Trace {
  py::object t, measured, payload, trolley, command, wn, zeta, condition, status;
};

/// The numpy view of ManeuverResult.
struct Maneuver {
  swayless::LockInfo<double> lock;
  swayless::ShaperPhase phase = swayless::ShaperPhase::identifying;
  py::object switch_times, velocities;
  double end_time = 0, final_trolley_position = 0, final_payload_position = 0, residual_amplitude = 0;
  Trace trace;
};

template <typename Plant>
Maneuver run_maneuver(const Plant& plant, const swayless::ShaperConfig<double>& config,
                      const swayless::ManeuverOptions<double>& options) {
  swayless::ManeuverResult<double> r;
  {
    py::gil_scoped_release release;
    r = swayless::simulate_maneuver(plant, config, options);
  }
  Maneuver out;
  out.lock = r.lock;
  out.phase = r.phase;
  out.switch_times = to_numpy<double>(r.switch_times);
  out.velocities = to_numpy<double>(r.velocities);
  out.end_time = r.end_time;
  out.final_trolley_position = r.final_trolley_position;
  out.final_payload_position = r.final_payload_position;
  out.residual_amplitude = r.residual_amplitude;
  const auto& tr = r.trace;
  out.trace = Trace{to_numpy<double>(tr.t),       to_numpy<double>(tr.measured),  to_numpy<double>(tr.payload),
                    to_numpy<double>(tr.trolley), to_numpy<double>(tr.command),   to_numpy<double>(tr.wn),
                    to_numpy<double>(tr.zeta),    to_numpy<double>(tr.condition), to_numpy<std::int8_t>(tr.status)};
  return out;
}

Maneuver simulate(const py::object& plant, std::optional<double> wn, std::optional<double> zeta, double sample_rate,
                  double noise, double interval_jitter, std::optional<double> jitter, std::optional<std::uint64_t> seed,
                  const py::object& rng, bool record, double observe, double offset, double outlier_fraction,
                  double outlier_magnitude, long long max_simulated_samples, double listen, ShaperKwargs k) {
  constexpr const char* who = "simulate_maneuver";
  // With a window, the fit's buffer holds the whole of it (and the pre-roll) at this
  // rate unless told otherwise; the adaptive lock thins the library's default buffer.
  if (!k.capacity && shaper_config(k).lock_timing == swayless::LockTiming::window)
    k.capacity =
        static_cast<long long>(swayless::fit_samples_for(k.pre_roll + shaper_config(k).window_end, sample_rate));
  // Like the crane driver's --offset: an offset the caller adds must be declared
  // known or unknown to the estimator; guessing either way silently is wrong.
  // (the default preset does not know it anyway)
  if (!k.offset_known && shaper_config(k).offset_known && std::isfinite(offset) && offset != 0.0)
    throw py::value_error("simulate_maneuver: offset = " + fmt(offset) +
                          " is added to the measurements; say whether the estimator knows it: pass "
                          "offset_known=False to have it estimated (what the crane driver's --offset does), "
                          "or offset_known=True to leave it unmodelled");
  const auto config = shaper_config(k);
  swayless::ManeuverOptions<double> o;
  o.sample_rate = sample_rate;
  o.noise = noise;
  o.interval_jitter = interval_jitter;
  if (jitter) {  // the old name of interval_jitter
    PyErr_WarnEx(PyExc_DeprecationWarning, "simulate_maneuver: jitter is deprecated, use interval_jitter", 1);
    o.interval_jitter = *jitter;
  }
  o.seed = seed_from(seed, rng, who);
  o.record = record;
  o.observe = observe;
  o.offset = offset;
  o.outlier_fraction = outlier_fraction;
  o.outlier_magnitude = outlier_magnitude;
  o.max_simulated_samples = to_count(max_simulated_samples, who, "max_simulated_samples");
  o.listen = listen;
  if (py::isinstance<py::str>(plant)) {
    const std::string name = plant.cast<std::string>();
    if (name != "linear" && name != "pendulum")
      throw py::value_error("plant must be 'linear', 'pendulum' or a plant object, got '" + name + "'");
    if (!wn || !zeta) throw py::value_error("simulate_maneuver: wn and zeta are required with plant='" + name + "'");
    if (name == "linear") return run_maneuver(Linear(*wn, *zeta), config, o);
    return run_maneuver(Pendulum(*wn, *zeta), config, o);
  }
  if (wn || zeta)
    throw py::value_error("simulate_maneuver: pass wn and zeta only with a plant name, not with a plant object");
  if (py::isinstance<Linear>(plant)) return run_maneuver(plant.cast<const Linear&>(), config, o);
  if (py::isinstance<Pendulum>(plant)) return run_maneuver(plant.cast<const Pendulum&>(), config, o);
  throw py::type_error("plant must be 'linear', 'pendulum', a LinearModePlant or a PendulumPlant, got " +
                       py::str(py::type::of(plant)).cast<std::string>());
}

const char* simulate_doc = R"doc(
Run a whole rest-to-rest maneuver in closed loop on a simulated crane: the plant
is sampled at `sample_rate` Hz (optional Gaussian noise, timing jitter, a
constant offset, glitches), the samples drive a Shaper (paper Algorithm 1) whose
commands drive the plant. After the lock the drive executes the scheduled
switches at their exact times. The C++ loop runs with the GIL released (bounded
by max_simulated_samples; not interruptible).

Parameters
----------
plant : {"linear", "pendulum"} or LinearModePlant or PendulumPlant, default "linear"
    "linear": LinearModePlant(wn, zeta) (eqs. 15-16); "pendulum":
    PendulumPlant(wn, zeta); or a plant object (copied; then omit wn, zeta).
wn, zeta : float, optional
    The true mode, required with a plant name.
sample_rate : float, default 300
    Measurement rate, Hz. Keyword-only, as are all that follow.
noise : float, default 0
    Standard deviation of white Gaussian measurement noise (length units).
interval_jitter : float, default 0
    In [0, 1): each sample interval is (1 + interval_jitter u) / sample_rate,
    u ~ U[-1, 1] (the frames come unevenly; their time stamps are exact).
jitter : float, optional
    Deprecated: the old name of interval_jitter.
seed : int, optional
    Seeds noise, the interval jitter and glitches (default 1). Not together with rng.
rng : numpy.random.Generator, optional
    Draws the seed instead (one draw over the uint64 range): the same
    generator state gives the same run, and successive calls differ.
record : bool, default True
    Keep the per-sample traces (ManeuverResult.trace).
observe : float, default 0
    Residual observation time after the move, s (0: two periods); finite,
    >= 0, at most 1e7 steps of 0.5 ms.
offset : float, default 0
    Constant added to every measurement (a camera-to-marker mounting offset,
    length units).
outlier_fraction : float, default 0
    Fraction of samples, in [0, 1], hit by a glitch of +-outlier_magnitude.
outlier_magnitude : float, default 20
    Size of a glitch (random sign).
max_simulated_samples : int, default 1000000
    Most samples the run may simulate (bounds its time and, with record=True,
    its memory): a move that needs more (t_f * sample_rate, or the scheduled
    end * sample_rate at the lock) raises ValueError instead of running. Not
    the Shaper's capacity (the fit's buffer).
listen : float, default 0
    Seconds of idle frames before the move: Shaper.listen() for every frame
    before t = listen, update() from the first frame at or after it (the step).
preset, K, v_max, distance, window, lock_timing, target_residual, trial_spacing, known_damping, late_lock, max_extra_periods, estimator : see Shaper
    The Shaper configuration, with the Shaper's defaults (preset "default":
    the adaptive lock; preset="paper" or a window: the window (0.35, 0.6)).
outlier_threshold, max_relative_std, sample_timeout, max_consecutive_rejected, identification_travel_limit : see Shaper
    The Shaper's safety settings, with its defaults.
drive_acceleration, damping, damping_fit, pre_roll, initial_state, scale_known, sharp_first_ramp_up_to, second_mode, second_mode_share, second_mode_decay, command_latency, latency, latency_fit, max_latency : see Shaper
    The Shaper's real-rig settings, with its defaults.
offset_known : bool, optional
    Whether the estimator knows the offset (False: the refined fit estimates
    it, lock.refined.offset). Default: the preset's (the default preset
    False; the paper's True, and then with a non-zero offset it must be given,
    else ValueError: the crane driver's --offset always means offset_known=False).
capacity : int, optional
    The fit's buffer; None (default): with lock_timing "window" sized for the
    pre-roll and the window at this rate (fit_samples_for: ValueError beyond
    2**20 samples), else the Shaper's (the adaptive lock thins it).

Returns
-------
ManeuverResult
    lock, phase, switch_times, velocities, end_time, final positions,
    residual_amplitude, trace.

Raises
------
ValueError
    On invalid arguments (the C++ message names the value), a non-zero offset
    without offset_known, or a run longer than max_simulated_samples.
TypeError
    On an unknown plant type, both seed and rng, or an rng that is not a
    numpy.random.Generator.

Deprecated keywords (one release, DeprecationWarning): rate= (use
sample_rate=), zeta_known= (use known_damping=), max_samples= (use capacity=).

Examples
--------
Paper section II-B:

>>> r = swayless.simulate_maneuver("linear", 2*math.pi, 0.1, sample_rate=100, window=(0.35, 0.45))
>>> r.lock.estimate.wn, r.lock.filter.T      # ~6.28319, ~0.50252
>>> r = swayless.simulate_maneuver("linear", 4.273, 0.0, noise=1.0, offset=55.0, offset_known=False,
...                                rng=np.random.default_rng(1))
>>> r.lock.used, r.lock.refined.offset, r.lock.refined.wn_std     # 'refined', ~55, ...)doc";

}  // namespace

std::uint64_t seed_from(std::optional<std::uint64_t> seed, const py::object& rng, const char* who) {
  if (rng.is_none()) return seed.value_or(swayless::ManeuverOptions<double>{}.seed);
  if (seed) throw py::type_error(std::string(who) + ": pass seed or rng, not both");
  const py::object generator = py::module_::import("numpy.random").attr("Generator");
  if (!py::isinstance(rng, generator))
    throw py::type_error(std::string(who) + ": rng must be a numpy.random.Generator, got " +
                         py::str(py::type::of(rng)).cast<std::string>());
  const py::object draw =
      rng.attr("integers")(0, py::int_(std::numeric_limits<std::uint64_t>::max()),
                           py::arg("dtype") = py::module_::import("numpy").attr("uint64"), py::arg("endpoint") = true);
  return py::int_(draw).cast<std::uint64_t>();
}

void bind_maneuver(py::module_& m) {
  py::class_<Trace> trace(m, "ManeuverTrace", R"doc(
Per-sample traces of simulate_maneuver(record=True) (numpy arrays). A value
object: compares equal by value, pickles, to_dict().)doc");
  const auto trace_fields =
      std::make_tuple(member("t", &Trace::t, "sample times, s"),
                      member("measured", &Trace::measured, "measured payload position (with noise)"),
                      member("payload", &Trace::payload, "true payload position"),
                      member("trolley", &Trace::trolley, "trolley position"),
                      member("command", &Trace::command, "velocity commanded from that sample on"),
                      member("wn", &Trace::wn, "estimator's wn after the sample"),
                      member("zeta", &Trace::zeta, "estimator's zeta after the sample"),
                      member("condition", &Trace::condition, "condition number of matrix B after the sample"),
                      member("status", &Trace::status, "int8 EstimateStatus codes"));
  picklable_value_object(trace, trace_fields);
  trace.def("__len__", [](const Trace& t) { return py::len(t.t); }).def("__repr__", [](const Trace& t) {
    return samples_repr("ManeuverTrace", t.t);
  });

  py::class_<Maneuver> maneuver(m, "ManeuverResult", R"doc(
Outcome of simulate_maneuver(). A value object: compares equal by value,
pickles, to_dict() (nested: lock and trace as dicts).)doc");
  const auto maneuver_fields = std::make_tuple(
      member("lock", &Maneuver::lock, "LockInfo"),
      member("phase", &Maneuver::phase, "final ShaperPhase (finished, or faulted)"),
      member("switch_times", &Maneuver::switch_times, "executed schedule (empty on a fault)"),
      member("velocities", &Maneuver::velocities, "executed velocities (empty on a fault)"),
      member("end_time", &Maneuver::end_time, "when the commanded motion ended (last switch, or fault), s"),
      member("final_trolley_position", &Maneuver::final_trolley_position, "trolley position at the end"),
      member("final_payload_position", &Maneuver::final_payload_position, "payload position at the end"),
      member("residual_amplitude", &Maneuver::residual_amplitude, "max |x - x_i| after end_time"),
      member("trace", &Maneuver::trace, "ManeuverTrace (empty arrays unless record=True)"));
  picklable_value_object(maneuver, maneuver_fields);
  maneuver
      .def_property_readonly(
          "schedule",
          [](const Maneuver& r) -> py::object {
            if (py::len(r.switch_times) == 0) return py::none();
            return py::cast(
                Profile(r.switch_times.cast<std::vector<double>>(), r.velocities.cast<std::vector<double>>()));
          },
          "the executed staircase as a Profile, or None on a fault")
      .def("__repr__", [](const Maneuver& r) {
        return "ManeuverResult(phase='" + std::string(swayless::to_string(r.phase)) +
               "', wn=" + fmt(r.lock.estimate.wn) + ", zeta=" + fmt(r.lock.estimate.zeta) +
               ", end_time=" + fmt(r.end_time) + ", residual_amplitude=" + fmt(r.residual_amplitude) + ")";
      });

  const swayless::ManeuverOptions<double> sim;
  const auto simulate_args = std::tuple_cat(
      std::make_tuple(py::arg("plant") = "linear", py::arg("wn") = py::none(), py::arg("zeta") = py::none(),
                      py::kw_only(), py::arg("sample_rate") = sim.sample_rate, py::arg("noise") = sim.noise,
                      py::arg("interval_jitter") = sim.interval_jitter, py::arg("jitter") = py::none(),
                      py::arg("seed") = py::none(), py::arg("rng") = py::none(), py::arg("record") = true,
                      py::arg("observe") = sim.observe, py::arg("offset") = sim.offset,
                      py::arg("outlier_fraction") = sim.outlier_fraction,
                      py::arg("outlier_magnitude") = sim.outlier_magnitude,
                      py::arg("max_simulated_samples") = static_cast<long long>(sim.max_simulated_samples),
                      py::arg("listen") = sim.listen),
      shaper_kwargs_args(py::none(), py::none()));
  std::apply(
      [&](auto&&... args) {
        m.def("simulate_maneuver",
              taking_shaper_kwargs<const py::object&, std::optional<double>, std::optional<double>, double, double,
                                   double, std::optional<double>, std::optional<std::uint64_t>, const py::object&, bool,
                                   double, double, double, double, long long, double>(&simulate),
              args..., simulate_doc);
      },
      simulate_args);
}

}  // namespace swayless_py
