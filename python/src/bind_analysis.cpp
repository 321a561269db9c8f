// Bindings: simulation plants, the closed-loop maneuver and the analysis helpers.

#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

#include "common.hpp"

namespace swayless_py {
namespace {

using Linear = swayless::LinearModePlant<double>;
using Pendulum = swayless::PendulumPlant<double>;
using Profile = swayless::Profile<double>;

/// Sampled states of a plant along a profile (Plant.follow()).
struct Trajectory {
  py::object t, payload, payload_velocity, trolley, relative, angle, angular_velocity;
};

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
constexpr bool is_pendulum() {
  return std::is_same<Plant, Pendulum>::value;
}

/// Runs Python's signal handlers from a loop that has released the GIL (Ctrl-C
/// raises KeyboardInterrupt instead of being ignored until the loop ends).
void check_signals() {
  py::gil_scoped_acquire gil;
  if (PyErr_CheckSignals() != 0) throw py::error_already_set();
}

/// Simulated time a PendulumPlant advances between signal checks: 1e4 RK4
/// sub-steps at the default max_step of 1 ms.
constexpr double pendulum_chunk = 10.0;

/// swayless::advance_along, interruptible (call with the GIL released). A
/// LinearModePlant is integrated in closed form (O(1) per segment); a
/// PendulumPlant's cost grows with the interval, so a long one is advanced in
/// pendulum_chunk pieces with a signal check after each.
template <typename Plant, typename Switches, typename Velocity>
void advance_along_interruptibly(Plant& plant, double t_end, const Switches& switches, Velocity&& velocity) {
  if constexpr (is_pendulum<Plant>()) {
    const double start = plant.time();
    const double chunks = std::ceil((t_end - start) / pendulum_chunk);
    for (double i = 1; i < chunks; ++i) {
      swayless::advance_along(plant, start + i * pendulum_chunk, switches, velocity);
      check_signals();
    }
  }
  swayless::advance_along(plant, t_end, switches, velocity);
}

template <typename Plant>
Trajectory follow(Plant& plant, const Profile& profile, const ArrayLike& t_obj) {
  DoubleArray t = vector_arg(t_obj.obj, "t");
  const py::ssize_t n = t.shape(0);
  const double* pt = t.data();
  // The library's advance_along() is noexcept and does not check the times.
  for (py::ssize_t i = 0; i < n; ++i) {
    if (!std::isfinite(pt[i])) throw py::value_error("t[" + std::to_string(i) + "] is not finite");
    if (i == 0 && pt[0] < plant.time())
      throw py::value_error("t[0] = " + fmt(pt[0]) + " is before the plant's time " + fmt(plant.time()));
    if (i > 0 && pt[i] < pt[i - 1])
      throw py::value_error("t must be non-decreasing; t[" + std::to_string(i) + "] = " + fmt(pt[i]) + " < t[" +
                            std::to_string(i - 1) + "]");
  }
  py::array_t<double> xp(n), vp(n), xt(n), xr(n), th(n), om(n);
  double *pxp = xp.mutable_data(), *pvp = vp.mutable_data(), *pxt = xt.mutable_data(), *pxr = xr.mutable_data(),
         *pth = th.mutable_data(), *pom = om.mutable_data();
  {
    py::gil_scoped_release release;
    for (py::ssize_t i = 0; i < n; ++i) {
      advance_along_interruptibly(plant, pt[i], profile.switch_times(), [&](double s) { return profile.velocity(s); });
      pxp[i] = plant.payload_position();
      pvp[i] = plant.payload_velocity();
      pxt[i] = plant.trolley_position();
      pxr[i] = plant.relative_position();
      if constexpr (is_pendulum<Plant>()) {
        pth[i] = plant.angle();
        pom[i] = plant.angular_velocity();
      }
    }
  }
  Trajectory r{t, xp, vp, xt, xr, py::none(), py::none()};
  if constexpr (is_pendulum<Plant>()) {
    r.angle = th;
    r.angular_velocity = om;
  }
  return r;
}

const char* follow_doc = R"doc(
Advance the plant (in place) from its current time through the sample times t
under the velocity profile (profile time = plant time), switching exactly at the
profile's switch times. A long call on a PendulumPlant can be interrupted (Ctrl-C).

Parameters
----------
profile : Profile
    The trolley velocity profile.
t : array_like
    1-D, finite, non-decreasing sample times with t[0] >= plant.time, s.

Returns
-------
Trajectory
    The state at every t: payload, payload_velocity, trolley, relative
    (= payload - trolley) and, for a PendulumPlant, angle and angular_velocity.

Raises
------
ValueError
    If t is not 1-D, not finite, decreasing, or starts before plant.time.)doc";

const char* advance_doc = R"doc(
Hold the trolley velocity v for dt seconds (dt <= 0 does nothing). A long dt
on a PendulumPlant can be interrupted (Ctrl-C).

Parameters
----------
dt : float
    Duration, s.
v : float
    Trolley velocity.

Raises
------
ValueError
    If dt is infinite.)doc";

template <typename Plant, typename Class>
void plant_common(Class& c) {
  c.def(
       "advance",
       [](Plant& p, double dt, double v) {
         // The library's advance() is noexcept; an infinite dt would never return.
         if (std::isinf(dt)) throw py::value_error("advance: dt must be finite, got " + fmt(dt));
         if constexpr (is_pendulum<Plant>()) {
           // a long dt in pendulum_chunk pieces, with a signal check after each
           py::gil_scoped_release release;
           const double chunks = std::ceil(dt / pendulum_chunk);
           for (double i = 1; i < chunks; ++i) {
             p.advance(pendulum_chunk, v);
             dt -= pendulum_chunk;
             check_signals();
           }
           p.advance(dt, v);
         } else {
           p.advance(dt, v);
         }
       },
       py::arg("dt"), py::arg("v"), advance_doc)
      .def("follow", &follow<Plant>, py::arg("profile"), py::arg("t"), follow_doc)
      .def_property_readonly("time", &Plant::time, "simulated time, s")
      .def_property_readonly("payload_position", &Plant::payload_position, "absolute payload position x")
      .def_property_readonly("payload_velocity", &Plant::payload_velocity, "absolute payload velocity x'")
      .def_property_readonly("trolley_position", &Plant::trolley_position, "trolley position x_i")
      .def_property_readonly("relative_position", &Plant::relative_position,
                             "payload relative to the trolley, x - x_i (what a trolley camera sees)")
      .def_property_readonly("wn", &Plant::wn, "the true natural frequency, rad/s")
      .def_property_readonly("zeta", &Plant::zeta, "the true damping ratio")
      .def(
          "copy", [](const Plant& p) { return Plant(p); }, "An independent copy (same state).")
      .def("__copy__", [](const Plant& p) { return Plant(p); })
      .def(
          "__deepcopy__", [](const Plant& p, const py::dict&) { return Plant(p); }, py::arg("memo"));
}

/// swayless::residual_amplitude, interruptible along the profile (see
/// advance_along_interruptibly); the same result.
template <typename Plant>
double residual_amplitude_of(Plant plant, const Profile& profile, double observe, double dt) {
  swayless::observe_steps(observe, dt, plant.wn());  // throws before the plant moves
  py::gil_scoped_release release;
  advance_along_interruptibly(plant, profile.duration(), profile.switch_times(),
                              [&](double t) { return profile.velocity(t); });
  return swayless::observe_residual(plant, observe, dt);
}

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
                  double noise, double jitter, std::optional<std::uint64_t> seed, const py::object& rng, bool record,
                  double observe, double offset, double outlier_fraction, double outlier_magnitude,
                  long long max_simulated_samples, ShaperKwargs k) {
  constexpr const char* who = "simulate_maneuver";
  // The fit's buffer holds the whole window at this rate unless told otherwise.
  if (!k.capacity) k.capacity = static_cast<long long>(swayless::fit_samples_for(k.window.second, sample_rate));
  // Like the crane driver's --offset: an offset the caller adds must be declared
  // known or unknown to the estimator; guessing either way silently is wrong.
  if (!k.offset_known && std::isfinite(offset) && offset != 0.0)
    throw py::value_error("simulate_maneuver: offset = " + fmt(offset) +
                          " is added to the measurements; say whether the estimator knows it: pass "
                          "offset_known=False to have it estimated (what the crane driver's --offset does), "
                          "or offset_known=True to leave it unmodelled");
  const auto config = shaper_config(k);
  swayless::ManeuverOptions<double> o;
  o.sample_rate = sample_rate;
  o.noise = noise;
  o.jitter = jitter;
  o.seed = seed_from(seed, rng, who);
  o.record = record;
  o.observe = observe;
  o.offset = offset;
  o.outlier_fraction = outlier_fraction;
  o.outlier_magnitude = outlier_magnitude;
  o.max_simulated_samples = to_count(max_simulated_samples, who, "max_simulated_samples");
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
jitter : float, default 0
    In [0, 1): each sample interval is (1 + jitter u) / sample_rate, u ~ U[-1, 1].
seed : int, optional
    Seeds noise, jitter and glitches (default 1). Not together with rng.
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
K, v_max, distance, window, known_damping, late_lock, max_extra_periods, estimator : see Shaper
    The Shaper configuration, with the Shaper's defaults (window (0.35, 0.6)).
outlier_threshold, max_relative_std, sample_timeout, max_consecutive_rejected, identification_travel_limit : see Shaper
    The Shaper's safety settings, with its defaults.
drive_acceleration, damping, pre_roll, initial_state, scale_known, sharp_first_ramp_up_to, second_mode, second_mode_share, command_latency : see Shaper
    The Shaper's real-rig settings, with its defaults (the paper's ideal model).
offset_known : bool, optional
    Whether the estimator knows the offset (False: the refined fit estimates
    it, lock.refined.offset). Default: True when offset == 0; with a non-zero
    offset it must be given, else ValueError (the crane driver's --offset
    always means offset_known=False).
capacity : int, optional
    The fit's buffer; None (default) sizes it for the window at this rate
    (fit_samples_for: ValueError beyond 2**20 samples).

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

void bind_analysis(py::module_& m) {
  py::class_<Trajectory> trajectory(m, "Trajectory", R"doc(
Plant states sampled by Plant.follow() (numpy arrays). A value object: compares
equal by value, pickles, to_dict().)doc");
  const auto trajectory_fields =
      std::make_tuple(member("t", &Trajectory::t, "sample times, s"),
                      member("payload", &Trajectory::payload, "absolute payload position x"),
                      member("payload_velocity", &Trajectory::payload_velocity, "absolute payload velocity"),
                      member("trolley", &Trajectory::trolley, "trolley position x_i"),
                      member("relative", &Trajectory::relative, "x - x_i"),
                      member("angle", &Trajectory::angle, "pendulum angle theta, rad (None for a LinearModePlant)"),
                      member("angular_velocity", &Trajectory::angular_velocity,
                             "pendulum angular velocity, rad/s (None for a LinearModePlant)"));
  std::apply([&](const auto&... f) { value_object(trajectory, f...); }, trajectory_fields);
  std::apply([&](const auto&... f) { picklable(trajectory, f...); }, trajectory_fields);
  trajectory.def("__len__", [](const Trajectory& r) { return py::len(r.t); }).def("__repr__", [](const Trajectory& r) {
    return samples_repr("Trajectory", r.t);
  });

  py::class_<Linear> linear(m, "LinearModePlant", R"doc(
The paper's crane model, eqs. 15-16:  x'' + 2 zeta wn x' + wn^2 x = wn^2 x_i,  x_i' = v,
x the payload's absolute position, x_i the trolley's, v the commanded trolley
velocity. Integrated exactly for piecewise-constant v (only rounding error).
Starts at rest at the origin.

Parameters
----------
wn : float
    Natural frequency, rad/s, > 0.
zeta : float
    Damping ratio, in [0, 1).

Raises
------
ValueError
    Unless wn > 0 and 0 <= zeta < 1.

The properties natural_frequency and damping_ratio are deprecated (one release,
DeprecationWarning): use wn and zeta.)doc");
  linear.def(py::init<double, double>(), py::arg("wn"), py::arg("zeta"));
  plant_common<Linear>(linear);
  linear.def("__repr__", [](const Linear& p) {
    return "LinearModePlant(wn=" + fmt(p.wn()) + ", zeta=" + fmt(p.zeta()) + ", time=" + fmt(p.time()) + ")";
  });

  py::class_<Pendulum> pendulum(m, "PendulumPlant", R"doc(
A nonlinear pendulum of length L = g / wn^2 hanging from the trolley, its bob
damped by viscous drag on its absolute velocity:
  theta'' = -(g/L) sin(theta) - (a/L) cos(theta) - 2 zeta wn (theta' + v cos(theta) / L),
  x = x_i + L sin(theta);  small-angle limit = eq. 15. RK4 on sub-steps <= max_step.

Parameters
----------
wn : float
    Small-angle natural frequency sqrt(g/L), rad/s, > 0.
zeta : float
    Damping ratio, in [0, 1).
gravity : float, default 9806.65
    g in the length unit per s^2 (mm/s^2 by default), > 0.
max_step : float, default 1e-3
    Longest RK4 sub-step, s, > 0.

Raises
------
ValueError
    On wn <= 0, zeta outside [0, 1), gravity <= 0 or max_step <= 0.

The properties natural_frequency and damping_ratio are deprecated (one release,
DeprecationWarning): use wn and zeta.)doc");
  pendulum.def(py::init<double, double, double, double>(), py::arg("wn"), py::arg("zeta"), py::arg("gravity") = 9806.65,
               py::arg("max_step") = 1e-3);
  plant_common<Pendulum>(pendulum);
  pendulum.def_property_readonly("angle", &Pendulum::angle, "theta, rad")
      .def_property_readonly("angular_velocity", &Pendulum::angular_velocity, "theta', rad/s")
      .def_property_readonly("length", &Pendulum::length, "L = g / wn^2")
      .def("__repr__", [](const Pendulum& p) {
        return "PendulumPlant(wn=" + fmt(p.wn()) + ", zeta=" + fmt(p.zeta()) + ", length=" + fmt(p.length()) +
               ", time=" + fmt(p.time()) + ")";
      });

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
  std::apply([&](const auto&... f) { value_object(trace, f...); }, trace_fields);
  std::apply([&](const auto&... f) { picklable(trace, f...); }, trace_fields);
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
  std::apply([&](const auto&... f) { value_object(maneuver, f...); }, maneuver_fields);
  std::apply([&](const auto&... f) { picklable(maneuver, f...); }, maneuver_fields);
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
                      py::arg("jitter") = sim.jitter, py::arg("seed") = py::none(), py::arg("rng") = py::none(),
                      py::arg("record") = true, py::arg("observe") = sim.observe, py::arg("offset") = sim.offset,
                      py::arg("outlier_fraction") = sim.outlier_fraction,
                      py::arg("outlier_magnitude") = sim.outlier_magnitude,
                      py::arg("max_simulated_samples") = static_cast<long long>(sim.max_simulated_samples)),
      shaper_kwargs_args(py::none(), py::none()));
  std::apply(
      [&](auto&&... args) {
        m.def("simulate_maneuver",
              taking_shaper_kwargs<const py::object&, std::optional<double>, std::optional<double>, double, double,
                                   double, std::optional<std::uint64_t>, const py::object&, bool, double, double,
                                   double, double, long long>(&simulate),
              args..., simulate_doc);
      },
      simulate_args);

  m.def(
      "residual_amplitude",
      [](const py::object& plant, const Profile& profile, double observe, double dt) {
        if (py::isinstance<Linear>(plant)) return residual_amplitude_of(plant.cast<Linear>(), profile, observe, dt);
        if (py::isinstance<Pendulum>(plant)) return residual_amplitude_of(plant.cast<Pendulum>(), profile, observe, dt);
        throw py::type_error("plant must be a LinearModePlant or a PendulumPlant, got " +
                             py::str(py::type::of(plant)).cast<std::string>());
      },
      py::arg("plant"), py::arg("profile"), py::arg("observe") = 0.0, py::arg("dt") = 5e-4, R"doc(
Swing left after a move: runs a copy of `plant` (its current state; normally at
rest) through `profile` with exact switch times, then, with the trolley stopped,
samples x - x_i every dt for `observe` seconds and returns the largest swing.
The plant passed in is not modified. Runs with the GIL released; a long profile
on a PendulumPlant can be interrupted (Ctrl-C).

Parameters
----------
plant : LinearModePlant or PendulumPlant
    The plant (copied).
profile : Profile
    The move.
observe : float, default 0
    Observation time after the move, s; 0: two periods, 4 pi / wn.
dt : float, default 5e-4
    Observation step, s, > 0.

Returns
-------
float
    max |x - x_i| while observing.

Raises
------
ValueError
    Before simulating, if observe is negative or not finite, dt <= 0, or the
    observation would take more than 1e7 steps of dt.
TypeError
    If plant is not a plant object.)doc");

  using Spectrum = swayless::Spectrum<double>;
  auto spectrum_vector = [](const py::handle& obj, const char* name) {
    DoubleArray a = vector_arg(obj, name);
    return std::vector<double>(a.data(), a.data() + a.shape(0));
  };
  auto spectrum_array = [spectrum_vector](const char* name, std::vector<double> Spectrum::*v, const char* doc) {
    return computed(
        name, [v](const Spectrum& s) { return to_numpy<double>(s.*v); },
        [v, name, spectrum_vector](Spectrum& s, const py::handle& h) { s.*v = spectrum_vector(h, name); }, doc);
  };
  py::class_<Spectrum> spectrum(m, "Spectrum", R"doc(
Single-sided amplitude spectrum returned by amplitude_spectrum(): bins
k = 0 .. N//2 of an N-sample signal. Unpacks as ``freqs, amps = spectrum``
(Hz and signal units); the frequencies in rad/s are ``angular_frequencies``.
A value object: compares equal by value, pickles, to_dict().)doc");
  const auto spectrum_fields = std::make_tuple(
      spectrum_array("frequencies", &Spectrum::frequencies, "bin frequencies f_k = k fs / N, Hz (float64 array)"),
      spectrum_array("angular_frequencies", &Spectrum::angular_frequencies,
                     "bin frequencies 2 pi f_k, rad/s, the unit of wn (float64 array)"),
      spectrum_array("amplitudes", &Spectrum::amplitudes,
                     "amplitude of the sinusoid at each bin, signal units (float64 array)"));
  std::apply([&](const auto&... f) { value_object(spectrum, f...); }, spectrum_fields);
  std::apply([&](const auto&... f) { picklable(spectrum, f...); }, spectrum_fields);
  spectrum.def("__len__", [](const Spectrum&) { return 2; })
      .def("__getitem__",
           [](const Spectrum& s, py::ssize_t i) {
             if (i < 0) i += 2;
             if (i == 0) return to_numpy<double>(s.frequencies);
             if (i == 1) return to_numpy<double>(s.amplitudes);
             throw py::index_error("Spectrum unpacks as (frequencies, amplitudes): index " + std::to_string(i));
           })
      .def("__iter__",
           [](const Spectrum& s) {
             return py::iter(py::make_tuple(to_numpy<double>(s.frequencies), to_numpy<double>(s.amplitudes)));
           })
      .def("__repr__", [](const Spectrum& s) {
        std::ostringstream os;
        os.precision(6);
        const std::size_t n = s.amplitudes.size() < s.frequencies.size() ? s.amplitudes.size() : s.frequencies.size();
        std::size_t peak = 0;  // the largest amplitude apart from DC
        for (std::size_t k = 1; k < n; ++k)
          if (peak == 0 || s.amplitudes[k] > s.amplitudes[peak]) peak = k;
        os << "Spectrum(bins=" << s.amplitudes.size();
        if (n > 1)
          os << ", df=" << s.frequencies[1] << " Hz, peak=" << s.amplitudes[peak] << " at " << s.frequencies[peak]
             << " Hz";
        os << ")";
        return os.str();
      });

  m.def(
      "amplitude_spectrum",
      [spectrum_vector](const ArrayLike& signal, double sample_rate, bool remove_mean, const std::string& window) {
        const swayless::SpectrumWindow w = swayless::spectrum_window(window);
        std::vector<double> v = spectrum_vector(signal.obj, "signal");
        py::gil_scoped_release release;
        return swayless::amplitude_spectrum(v, sample_rate, remove_mean, w);
      },
      py::arg("signal"), py::arg("sample_rate"), py::arg("remove_mean") = false, py::kw_only(),
      py::arg("window") = "rectangular", R"doc(
Single-sided amplitude spectrum of a uniformly sampled 1-D signal (paper Fig. 8),
by FFT: O(N log N) for any length N (50 000 samples take about a millisecond).

Parameters
----------
signal : array_like, 1-D
    The samples, uniformly spaced in time.
sample_rate : float
    fs, Hz.
remove_mean : bool
    Subtract the mean before the window and the transform (the DC bin is then ~0).
window : {"rectangular", "hann"}, keyword-only
    "rectangular": no window; "hann": the periodic Hann window
    1/2 (1 - cos(2 pi j / N)), far less leakage between bins.

Returns
-------
Spectrum
    Bins k = 0 .. N//2: ``frequencies`` (Hz, k fs / N), ``angular_frequencies``
    (rad/s, 2 pi k fs / N) and ``amplitudes`` (signal units); unpacks as
    ``freqs, amps = amplitude_spectrum(...)``. Amplitudes are corrected for the
    window's coherent gain: a sinusoid of amplitude a at a bin frequency reads a
    at its bin with either window, a constant reads itself at DC (the DC and
    Nyquist bins are not doubled); amps = c |rfft(w x)| / sum(w), c = 2 except
    at DC and Nyquist.

Raises
------
ValueError
    On an empty or non-finite signal, sample_rate <= 0, an unknown window, or
    the Hann window on a single sample. Runs with the GIL released.)doc");

  m.def(
      "residual_vibration_curve",
      [](const swayless::TimeDelayFilter<double>& f, const ArrayLike& w, double zeta) {
        return to_numpy<double>(swayless::residual_vibration_curve(f, vector_of(w, "w"), zeta));
      },
      py::arg("filter"), py::arg("w"), py::arg("zeta") = 0.0, R"doc(
The sensitivity curve V(w, zeta) of a filter over frequencies w; see
TimeDelayFilter.residual_vibration.

Parameters
----------
filter : TimeDelayFilter
    The filter.
w : array_like
    1-D array of angular frequencies, rad/s.
zeta : float, default 0
    Damping ratio of the mode.

Returns
-------
numpy.ndarray
    float64 array V(w[i], zeta).

Raises
------
ValueError
    If w is not 1-D.
TypeError
    If filter is not a TimeDelayFilter or w is not numeric.)doc");
}

}  // namespace swayless_py
