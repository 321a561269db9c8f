// Bindings: enums, the algebraic estimator, iterated integrals, the TDF designer
// and velocity profiles.

#include <cstdint>
#include <optional>
#include <string>

#include "common.hpp"

namespace swayless_py {
namespace {

using Estimator = swayless::AlgebraicEstimator<double>;
using Estimate = swayless::ModeEstimate<double>;
using Tdf = swayless::TimeDelayFilter<double>;
using Profile = swayless::Profile<double>;
using RampedProfile = swayless::RampedProfile<double>;
using Segment = swayless::StepSegment;

const char* step_name(swayless::StepInput s) { return s == swayless::StepInput::velocity ? "velocity" : "position"; }

/// e with a trolley array: update(t, x) feeds update(t, x, trolley[i]), i counting
/// the calls (run_estimator() calls it once per sample, in order).
struct WithTrolley {
  Estimator& e;
  const double* trolley;
  py::ssize_t i = 0;
  void update(double t, double x) { e.update(t, x, trolley[i++]); }
};

/// Feeds whole arrays to `integrals`; row i of values is [x, I1, I2, I3] after sample i.
template <typename Integrals>
py::tuple run_integrals(Integrals& in, const ArrayLike& t, const ArrayLike& x) {
  py::array_t<double> values;
  py::array_t<std::int8_t> status;
  feed_samples(t, x, [&](py::ssize_t n) {
    values = py::array_t<double>({n, py::ssize_t(4)});
    status = py::array_t<std::int8_t>(n);
    return [&in, pv = values.mutable_data(), ps = status.mutable_data()](py::ssize_t i, double ti, double xi) {
      ps[i] = static_cast<std::int8_t>(in.update(ti, xi));
      const auto& v = in.values();
      for (int j = 0; j < 4; ++j) pv[4 * i + j] = v[static_cast<std::size_t>(j)];
    };
  });
  return py::make_tuple(values, status);
}

template <typename Integrals>
void bind_integrals(py::module_& m, const char* name, const char* doc) {
  py::class_<Integrals>(m, name, doc)
      .def(py::init<>())
      .def("reset", &Integrals::reset, "Forget all samples.")
      .def("update", &Integrals::update, py::arg("t"), py::arg("x"), R"doc(
Add one sample (rejected samples leave the state untouched).

Parameters
----------
t : float
    Sample time; finite and later than the previous sample.
x : float
    Sample value; finite.

Returns
-------
SampleStatus
    accepted, rejected_time or rejected_value.)doc")
      .def_property_readonly(
          "values", [](const Integrals& in) { return to_numpy<double>(in.values()); },
          "numpy array [x, I1, I2, I3] at the newest sample.")
      .def(
          "integral",
          [](const Integrals& in, int n) {
            // the C++ accessor is unchecked (values_[n]); out of range would read past the array
            if (n < 0 || n > 3) throw py::value_error("integral: n must be 0, 1, 2 or 3, got " + std::to_string(n));
            return in.integral(n);
          },
          py::arg("n"), R"doc(
One iterated integral at the newest sample.

Parameters
----------
n : int
    0 (x itself), 1, 2 or 3.

Returns
-------
float
    I_n at the newest sample.

Raises
------
ValueError
    If n is not 0, 1, 2 or 3.)doc")
      .def_property_readonly("time", &Integrals::time, "Time of the newest sample.")
      .def_property_readonly("count", &Integrals::count, "Number of accepted samples.")
      .def("run", &run_integrals<Integrals>, py::arg("t"), py::arg("x"), R"doc(
Feed whole arrays (same as calling update() per sample, in order), the GIL released.

Parameters
----------
t, x : array_like
    1-D arrays of the same length.

Returns
-------
values : numpy.ndarray
    (n, 4) float64 array whose row i is [x, I1, I2, I3] after sample i.
status : numpy.ndarray
    int8 array of SampleStatus codes.

Raises
------
TypeError
    For non-numeric input.
ValueError
    For arrays that are not 1-D or have different lengths.)doc");
}

std::string estimate_repr(const Estimate& e) {
  return "ModeEstimate(wn=" + fmt(e.wn) + ", zeta=" + fmt(e.zeta) + ", condition=" + fmt(e.condition) +
         ", time=" + fmt(e.time) + ", status='" + swayless::to_string(e.status) + "')";
}

std::string list_repr(const std::vector<double>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + fmt(v[i]);
  return s + "]";
}

}  // namespace

swayless::StepInput parse_step(const py::handle& h) {
  using swayless::StepInput;
  return parse_choice<StepInput>(h, "step", {{"velocity", StepInput::velocity}, {"position", StepInput::position}},
                                 "StepInput");
}

void bind_core(py::module_& m) {
  // ---- enums ------------------------------------------------------------------
  py::enum_<swayless::StepInput> enum_StepInput(m, "StepInput", py::arithmetic(),
                                                "Which step the identification experiment applies at t = 0.");
  enum_StepInput.value("velocity", swayless::StepInput::velocity, "commanded velocity jumps to V (matrix B, eq. 21)")
      .value("position", swayless::StepInput::position, "commanded position jumps to K (matrix A, eqs. 13-14)");
  int_comparable(enum_StepInput);

  py::enum_<swayless::EstimateStatus> enum_EstimateStatus(
      m, "EstimateStatus", py::arithmetic(),
      "What an estimate is worth. The int codes are those of AlgebraicEstimator.run().status.");
  enum_EstimateStatus.value("not_yet_valid", swayless::EstimateStatus::not_yet_valid, "fewer than 4 samples, or t <= 0")
      .value("valid", swayless::EstimateStatus::valid, "wn > 0 and 0 <= zeta < 1")
      .value("singular", swayless::EstimateStatus::singular, "the matrix is singular to working precision")
      .value("nonpositive_stiffness", swayless::EstimateStatus::nonpositive_stiffness, "the solve gave wn^2 <= 0")
      .value("damping_out_of_range", swayless::EstimateStatus::damping_out_of_range, "the solve gave zeta < 0 or >= 1")
      .value("rejected_sample", swayless::EstimateStatus::rejected_sample,
             "the sample was not finite, negative-time, not later than the last, or of the other update() form "
             "than the run's first; ignored")
      .value("too_uncertain", swayless::EstimateStatus::too_uncertain,
             "refined fit only: std(wn)/wn above the accepted limit (the data cannot tell wn)");
  int_comparable(enum_EstimateStatus);

  py::enum_<swayless::SampleStatus> enum_SampleStatus(m, "SampleStatus", py::arithmetic(),
                                                      "Result of feeding one sample to an integrator.");
  enum_SampleStatus.value("accepted", swayless::SampleStatus::accepted, "sample used")
      .value("rejected_time", swayless::SampleStatus::rejected_time, "t not finite or not after the previous sample")
      .value("rejected_value", swayless::SampleStatus::rejected_value, "x not finite");
  int_comparable(enum_SampleStatus);

  py::enum_<swayless::DesignStatus> enum_DesignStatus(m, "DesignStatus", py::arithmetic(),
                                                      "Why try_design_tdf() refused a design.");
  enum_DesignStatus.value("ok", swayless::DesignStatus::ok)
      .value("natural_frequency_not_positive", swayless::DesignStatus::natural_frequency_not_positive)
      .value("damping_out_of_range", swayless::DesignStatus::damping_out_of_range)
      .value("gain_out_of_range", swayless::DesignStatus::gain_out_of_range)
      .value("negative_amplitude", swayless::DesignStatus::negative_amplitude)
      .value("extra_periods_out_of_range", swayless::DesignStatus::extra_periods_out_of_range)
      .value("not_representable", swayless::DesignStatus::not_representable,
             "T or T2 overflows the floating-point type (wn far too small)");
  int_comparable(enum_DesignStatus);

  // ---- integrals ------------------------------------------------------------------
  bind_integrals<swayless::IteratedIntegrals<double, 3>>(
      m, "IteratedIntegrals",
      R"doc(Iterated integrals I1, I2, I3 of a sampled signal, O(1) per sample.

Cauchy's formula I_n(t) = int_0^t (t - tau)^(n-1)/(n-1)! x(tau) dtau evaluated
exactly on a piecewise-cubic interpolant of the samples (O(h^4); any spacing).
These are the integrals of the paper's eqs. 11-14 and 19-21. The constructor
takes no arguments.)doc");
  bind_integrals<swayless::TrapezoidCascade<double, 3>>(
      m, "TrapezoidCascade",
      "The trapezoid rule applied three times in cascade (O(h^2), the paper's accuracy level); for comparison. "
      "The constructor takes no arguments.");

  // ---- estimate + estimator ----------------------------------------------------------
  py::class_<Estimate> estimate(m, "ModeEstimate", R"doc(
One estimate of the mode. wn and zeta are meaningful only when status is valid.
A value object: compares equal by value (NaN equals NaN), pickles, to_dict().)doc");
  const auto estimate_fields =
      std::make_tuple(member("wn", &Estimate::wn, "natural frequency, rad/s (NaN until a solve gave one)"),
                      member("zeta", &Estimate::zeta, "damping ratio"),
                      member("condition", &Estimate::condition,
                             "2-norm condition number of matrix A/B (paper Fig. 3); inf if singular"),
                      member("time", &Estimate::time, "time of the sample it was computed at, s"),
                      member("status", &Estimate::status, "EstimateStatus"));
  std::apply([&](const auto&... f) { value_object(estimate, f...); }, estimate_fields);
  std::apply([&](const auto&... f) { picklable(estimate, f...); }, estimate_fields);
  estimate.def_property_readonly("valid", &Estimate::valid, "status == EstimateStatus.valid")
      .def("__repr__", &estimate_repr);

  py::class_<EstimatorRun> run(m, "EstimatorRun", R"doc(
Per-sample results of AlgebraicEstimator.run() and RefinedEstimator.run() (numpy
arrays). A value object: compares equal by value, pickles, to_dict().)doc");
  const auto run_fields = std::make_tuple(
      member("wn", &EstimatorRun::wn, "float64 array: estimate.wn after each sample"),
      member("zeta", &EstimatorRun::zeta, "float64 array: estimate.zeta after each sample"),
      member("condition", &EstimatorRun::condition, "float64 array: condition number after each sample"),
      member("time", &EstimatorRun::time, "float64 array: estimate.time after each sample"),
      member("status", &EstimatorRun::status,
             "int8 array of EstimateStatus codes (compare with int(EstimateStatus.valid))"));
  std::apply([&](const auto&... f) { value_object(run, f...); }, run_fields);
  std::apply([&](const auto&... f) { picklable(run, f...); }, run_fields);
  run.def_property_readonly(
         "valid",
         [](const EstimatorRun& r) {
           return r.status.attr("__eq__")(static_cast<int>(swayless::EstimateStatus::valid));
         },
         "bool array: status == valid")
      .def("__len__", [](const EstimatorRun& r) { return r.wn.shape(0); })
      .def("__repr__", [](const EstimatorRun& r) { return samples_repr("EstimatorRun", r.time); });

  py::class_<Estimator>(m, "AlgebraicEstimator", R"doc(
Algebraic identification of one mode (wn, zeta) from the response to a step
applied at t = 0, or to any measured trolley motion, updated at O(1) cost per
sample (paper eqs. 11-14 and 19-21).

Plant (eqs. 9, 15-16): x'' + 2 zeta wn x' + wn^2 x = wn^2 u, zero initial
conditions. With I1, I2, I3 the single, double and triple integrals of x,

    [ I1   I2 - c_p ] [2 zeta wn]   [ -x  ]
    [ I2   I3 - c_q ] [  wn^2   ] = [ -I1 ]      (matrix A, eq. 13-14; B, eq. 21b)

velocity step u' = V ("velocity", the crane): c_p = V t^3/6, c_q = V t^4/24;
position step u = K ("position", spring-mass):  c_p = K t^2/2, c_q = K t^3/6.
With a known damping ratio (known_damping given; the paper's experiment uses
0) only the second row is used (eq. 12 / 20) and solved for wn alone.

Measured input: update(t, x, trolley) with the trolley position x_i replaces
c_p, c_q by the integrals J2, J3 of x_i (same integration rule as x), and with
the damping mechanism declared (f = 1 absolute, 0 relative, 1/2 midpoint;
x'' + 2 zeta wn x' + wn^2 x = wn^2 x_i + 2 zeta wn (1 - f) x_i') the first
column becomes I1 - (1 - f) J1, I2 - (1 - f) J2. The first sample after
construction or reset() fixes the form of the run (with or without trolley);
a sample of the other form is rejected.

Parameters
----------
step : {"velocity", "position"} or StepInput
    The step applied at t = 0 (update(t, x)); unused with a trolley.
magnitude : float
    V (velocity step, length/s) or K (position step, length); finite, non-zero.
known_damping : float or None, default None
    Known damping ratio in [0, 1): estimate wn only.
damping : {"absolute", "relative", "midpoint"}, default "absolute"
    Where the damping acts: on the payload's absolute velocity (eq. 15, the
    paper's plant), on the swing (rope, hook, pivot friction: beta = 0), or the
    midpoint beta = zeta wn when not known. Keyword-only.

Raises
------
ValueError
    On a zero/non-finite magnitude, known_damping outside [0, 1), an unknown
    step name or an unknown damping name.
TypeError
    If step is neither a string nor a StepInput, or damping is not a string.

Deprecated keyword (one release, DeprecationWarning): zeta= (use known_damping=).

Examples
--------
>>> est = swayless.AlgebraicEstimator(step="velocity", magnitude=60.0)
>>> res = est.run(t, x)            # whole arrays in one C++ call
>>> res.wn[-1], res.zeta[-1], res.condition[-1]
>>> est = swayless.AlgebraicEstimator("velocity", 1.0, damping="relative")
>>> res = est.run(t, x, trolley)   # the measured trolley motion)doc")
      .def(py::init([](const py::object& step, double magnitude, std::optional<double> known_damping,
                       const py::object& damping) {
             swayless::AlgebraicOptions<double> o;
             o.input = parse_step(step);
             o.magnitude = magnitude;
             o.known_damping = known_damping;
             o.damping = parse_damping(damping);
             return Estimator(o);
           }),
           py::arg("step"), py::arg("magnitude"), py::arg("known_damping") = py::none(), py::kw_only(),
           py::arg("damping") = py::str("absolute"))
      .def(
          "update",
          [](Estimator& e, double t, double x, std::optional<double> trolley) {
            return trolley ? e.update(t, x, *trolley) : e.update(t, x);
          },
          py::arg("t"), py::arg("x"), py::arg("trolley") = py::none(), R"doc(
Feed one sample (O(1)). Samples that are not finite, at t < 0, not later than
the previous one, or of the other form (with / without trolley) than the run's
first sample are ignored (rejected_sample). If the first sample is later than
t = 0, x(0) = 0 (and trolley(0) = 0) is used as the start.

Parameters
----------
t : float
    Time, s from the step (>= 0).
x : float
    Response (the payload's absolute position), from rest at t = 0.
trolley : float or None, default None
    The measured trolley position at t, from rest at 0 at t = 0 (encoder, step
    count, or the command through a drive model): any motion. None: the ideal
    step of the constructor.

Returns
-------
EstimateStatus
    The status of the estimate now held.)doc")
      .def(
          "run",
          [](Estimator& e, const ArrayLike& t, const ArrayLike& x, const std::optional<ArrayLike>& trolley) {
            const auto estimate_of = [](const auto& est) -> const auto& { return est.estimate(); };
            if (!trolley) return run_estimator(e, t, x, estimate_of);
            const DoubleArray tr = vector_arg(trolley->obj, "trolley"), tt = vector_arg(t.obj, "t");
            require_same_length(tt, "t", tr, "trolley");
            WithTrolley w{e, tr.data()};
            return run_estimator(
                w, t, x, [](const WithTrolley& wt) -> const auto& { return wt.e.estimate(); });
          },
          py::arg("t"), py::arg("x"), py::arg("trolley") = py::none(), R"doc(
Feed whole 1-D arrays t and x (same length) in one C++ call, the GIL released.

Exactly equivalent to calling update(t[i], x[i]) (or update(t[i], x[i],
trolley[i])) for i = 0, 1, ... in order (bit-identical results); it continues
from the current state, so a signal can be fed in chunks.

Parameters
----------
t, x : array_like
    1-D arrays of the same length: times (s from the step) and the response.
trolley : array_like or None, default None
    1-D array of the measured trolley positions, the same length; None: the
    ideal step.

Returns
-------
EstimatorRun
    Per-sample arrays wn, zeta, condition, time and status (int8 EstimateStatus codes).

Raises
------
TypeError
    For non-numeric input.
ValueError
    For arrays that are not 1-D or have different lengths.)doc")
      .def("reset", &Estimator::reset, "Forget all samples (a new experiment; the step is again at t = 0).")
      .def_property_readonly(
          "estimate", [](const Estimator& e) { return e.estimate(); }, "The ModeEstimate after the latest sample.")
      .def_property_readonly(
          "step", [](const Estimator& e) { return e.options().input; }, "StepInput")
      .def_property_readonly(
          "magnitude", [](const Estimator& e) { return e.options().magnitude; }, "step magnitude V or K")
      .def_property_readonly(
          "known_damping", [](const Estimator& e) { return e.options().known_damping; },
          "the known damping ratio, or None")
      .def_property_readonly(
          "damping", [](const Estimator& e) { return swayless::to_string(e.options().damping); },
          "the damping mechanism: 'absolute', 'relative' or 'midpoint'")
      .def_property_readonly(
          "integrals", [](const Estimator& e) { return to_numpy<double>(e.integrals().values()); },
          "numpy array [x, I1, I2, I3] at the newest sample")
      .def_property_readonly(
          "trolley_integrals", [](const Estimator& e) { return to_numpy<double>(e.trolley_integrals().values()); },
          "numpy array [x_i, J1, J2, J3] of the measured trolley position at the newest sample (zeros without)")
      .def_property_readonly("measured_input", &Estimator::measured_input,
                             "True once the run's first sample came with a trolley position")
      .def("__repr__", [](const Estimator& e) {
        std::string s = "AlgebraicEstimator(step='" + std::string(step_name(e.options().input)) +
                        "', magnitude=" + fmt(e.options().magnitude);
        if (e.options().known_damping) s += ", known_damping=" + fmt(*e.options().known_damping);
        if (e.options().damping != swayless::DampingMechanism::absolute)
          s += std::string(", damping='") + swayless::to_string(e.options().damping) + "'";
        return s + ")";
      });

  // ---- TDF ------------------------------------------------------------------------
  py::class_<Tdf> tdf(m, "TimeDelayFilter", R"doc(
A designed time-delay filter G(s) = K + A1 e^{-s T1} + A2 e^{-s T2} (eq. 2).

T1 = (1 + 2m) T, T2 = (2 + 2m) T with T the half damped period (eq. 6) and
m = extra_periods (0 for the paper's filter). Made by design_tdf() (no public
constructor). A value object: compares equal by value, pickles, to_dict().)doc");
  const auto tdf_fields =
      std::make_tuple(member("K", &Tdf::K, "first-step gain (amplitude at delay 0)"),
                      member("A1", &Tdf::A1, "amplitude at delay T1 (eq. 8)"),
                      member("A2", &Tdf::A2, "amplitude at delay T2, 1 - K - A1"),
                      member("T", &Tdf::T, "half damped period pi / (wn sqrt(1 - zeta^2)) (eq. 6), s"),
                      member("extra_periods", &Tdf::extra_periods, "m: delays postponed by m damped periods"),
                      member("wn", &Tdf::wn, "natural frequency it was designed for, rad/s"),
                      member("zeta", &Tdf::zeta, "damping ratio it was designed for"));
  std::apply([&](const auto&... f) { value_object(tdf, f...); }, tdf_fields);
  std::apply([&](const auto&... f) { picklable(tdf, f...); }, tdf_fields);
  tdf.def_property_readonly(
         "amplitudes", [](const Tdf& f) { return to_numpy<double>(f.amplitudes()); }, "numpy array [K, A1, A2]")
      .def_property_readonly(
          "delays", [](const Tdf& f) { return to_numpy<double>(f.delays()); }, "numpy array [0, T1, T2], s")
      .def_property_readonly("duration", &Tdf::duration, "T2, the time the filter adds to a move, s")
      .def(
          "frequency_response",
          [](const Tdf& f, const ArrayLike& w) {
            return map_unary<std::complex<double>>(w.obj, "w", [&f](double v) { return f.frequency_response(v); });
          },
          py::arg("w"), R"doc(
G(j w) of eq. 2 on the imaginary axis (paper Fig. 9 plots |G(j w)|).

Parameters
----------
w : float or array_like
    Angular frequencies, rad/s (any shape).

Returns
-------
complex or numpy.ndarray
    A complex for a scalar w, else a complex128 array of w's shape.

Raises
------
TypeError
    For non-numeric (or complex) w.)doc")
      .def(
          "residual_vibration",
          [](const Tdf& f, const ArrayLike& w, const ArrayLike& zeta) {
            return map_binary<double>(w.obj, "w", zeta.obj, "zeta",
                                      [&f](double a, double z) { return f.residual_vibration(a, z); });
          },
          py::arg("w"), py::arg("zeta") = ArrayLike{py::float_(0.0)}, R"doc(
Residual vibration V(w, zeta): the vibration amplitude the filtered step leaves
in a mode (w, zeta), relative to the unfiltered step (the classical input-shaping
sensitivity measure; 0 at the design point):

    V = e^{-zeta w t_N} sqrt(C^2 + S^2),
    C = sum A_i e^{zeta w t_i} cos(w_d t_i),  S = sum A_i e^{zeta w t_i} sin(w_d t_i).

Parameters
----------
w : float or array_like
    Angular frequencies of the mode, rad/s.
zeta : float or array_like, default 0
    Damping ratios of the mode; broadcast against w numpy-style.

Returns
-------
float or numpy.ndarray
    A float for scalars, else a float64 array of the broadcast shape.

Raises
------
TypeError
    For non-numeric input.
ValueError
    If w and zeta cannot be broadcast together.)doc")
      .def("__repr__", [](const Tdf& f) {
        return "TimeDelayFilter(K=" + fmt(f.K) + ", A1=" + fmt(f.A1) + ", A2=" + fmt(f.A2) + ", T=" + fmt(f.T) +
               ", wn=" + fmt(f.wn) + ", zeta=" + fmt(f.zeta) +
               (f.extra_periods ? ", extra_periods=" + std::to_string(f.extra_periods) : std::string()) + ")";
      });

  m.def("design_tdf", &swayless::design_tdf<double>, py::arg("wn"), py::arg("zeta"), py::arg("K"),
        py::arg("extra_periods") = 0, R"doc(
Design the closed-form time-delay filter of the paper (eqs. 2, 6, 8).

    G(s) = K + A1 e^{-sT} + A2 e^{-2sT},  A2 = 1 - K - A1          (eq. 2)
    T  = pi / (wn sqrt(1 - zeta^2))                                (eq. 6)
    M  = exp(pi zeta / sqrt(1 - zeta^2))
    A1 = (K + (1 - K) M^2) / (M + M^2)                             (eq. 8)

The zeros of G cancel the mode's poles -zeta wn +- i wd. At zeta = 0, K = 1/2 gives
the ZV shaper (shortest), K = 1/4 ZVD (most robust of the family).
With extra_periods = m > 0 both delays are postponed by m damped periods
(T1 = (1+2m)T, T2 = (2+2m)T) and A1 = (K + (1-K) M^{2+2m}) / (M^{1+2m} + M^{2+2m}).

Parameters
----------
wn : float
    Natural frequency, rad/s, > 0.
zeta : float
    Damping ratio, 0 <= zeta < 1.
K : float
    First-step gain, 0 <= K <= M/(1+M) (so that A2 >= 0; 1/2 at zeta = 0).
extra_periods : int, default 0
    m, in [0, 1000].

Returns
-------
TimeDelayFilter
    The filter (K, A1, A2, T, ...).

Raises
------
ValueError
    On any invalid argument (the C++ message names the value), e.g. K too large
    for A2 >= 0.

Examples
--------
Paper section III-B: design_tdf(3.779, 0.0, 0.25).T == 0.8313...)doc");

  m.def(
      "try_design_tdf",
      [](double wn, double zeta, double K, int extra_periods) {
        const auto d = swayless::try_design_tdf(wn, zeta, K, extra_periods);
        return py::make_tuple(d.status, d.ok() ? py::cast(d.filter) : py::none());
      },
      py::arg("wn"), py::arg("zeta"), py::arg("K"), py::arg("extra_periods") = 0, R"doc(
Like design_tdf() but reports a refused design instead of raising.

Parameters
----------
wn, zeta, K : float
    As design_tdf().
extra_periods : int, default 0
    As design_tdf().

Returns
-------
status : DesignStatus
    ok, or why the design was refused.
filter : TimeDelayFilter or None
    The filter when status is ok, else None.

Raises
------
TypeError
    Only for arguments that are not numbers.)doc");

  m.def("max_first_step_gain", &swayless::max_first_step_gain<double>, py::arg("zeta"), py::arg("extra_periods") = 0,
        R"doc(
Largest first-step gain K with all amplitudes >= 0: A2 >= 0 <=> K <= M/(1+M).

Parameters
----------
zeta : float
    Damping ratio, 0 <= zeta < 1.
extra_periods : int, default 0
    m, in [0, 1000].

Returns
-------
float
    M/(1+M) (1/2 at zeta = 0).

Raises
------
ValueError
    On zeta outside [0, 1) or extra_periods outside [0, 1000].)doc");

  // ---- profiles -------------------------------------------------------------------
  py::class_<Profile> profile(m, "Profile", R"doc(
A piecewise-constant velocity profile starting at t = 0.

Convention (the paper's): velocities[i] is held from the previous switch (t = 0
for i = 0) until switch_times[i]; the velocity is zero before t = 0 and after the
last switch. Made by pulse(), staircase(), Shaper.schedule(), or directly.
A value object: compares equal by value, pickles, to_dict().

Parameters
----------
switch_times : array_like
    1-D, finite, strictly increasing from > 0, s.
velocities : array_like
    1-D, finite, as many as switch_times.

Raises
------
ValueError
    Unless both have the same non-zero length, are finite, and the switch times
    increase strictly from > 0; or if they are not 1-D.
TypeError
    For non-numeric input.)doc");
  profile.def(py::init([](const ArrayLike& st, const ArrayLike& v) {
                return Profile(vector_of(st, "switch_times"), vector_of(v, "velocities"));
              }),
              py::arg("switch_times"), py::arg("velocities"));
  value_object(profile,
               computed(
                   "switch_times", [](const Profile& p) { return to_numpy<double>(p.switch_times()); }, nullptr,
                   "numpy array of switch times, s (increasing)"),
               computed(
                   "velocities", [](const Profile& p) { return to_numpy<double>(p.velocities()); }, nullptr,
                   "numpy array: velocities[i] holds until switch_times[i]"));
  profile
      .def(py::pickle([](const Profile& p) { return py::make_tuple(p.switch_times(), p.velocities()); },
                      [](const py::tuple& s) {
                        return Profile(s[0].cast<std::vector<double>>(), s[1].cast<std::vector<double>>());
                      }))
      .def_property_readonly("duration", &Profile::duration, "time of the last switch, s")
      .def_property_readonly("distance", &Profile::distance, "total displacement, integral of v")
      .def(
          "velocity",
          [](const Profile& p, const ArrayLike& t) {
            return map_unary<double>(t.obj, "t", [&p](double s) { return p.velocity(s); });
          },
          py::arg("t"), R"doc(
The velocity v(t).

Parameters
----------
t : float or array_like
    Time(s), s (any shape).

Returns
-------
float or numpy.ndarray
    v(t), of t's shape.)doc")
      .def(
          "position",
          [](const Profile& p, const ArrayLike& t) {
            return map_unary<double>(t.obj, "t", [&p](double s) { return p.position(s); });
          },
          py::arg("t"), R"doc(
The position x(t) = integral of v from 0 to t (piecewise linear).

Parameters
----------
t : float or array_like
    Time(s), s (any shape).

Returns
-------
float or numpy.ndarray
    x(t), of t's shape.)doc")
      .def("__len__", [](const Profile& p) { return p.switch_times().size(); })
      .def("__repr__", [](const Profile& p) {
        return "Profile(switch_times=" + list_repr(p.switch_times()) + ", velocities=" + list_repr(p.velocities()) +
               ")";
      });

  py::class_<RampedProfile> ramped(m, "RampedProfile", R"doc(
A staircase as a drive with an acceleration limit executes it exactly: every
velocity change becomes a linear ramp of one common duration ramp_time.

The ramped velocity is the staircase convolved with a unit-area boxcar of length
tau = ramp_time, v_tau(t) = (1/tau) * integral of v over [t - tau, t], whose
transform is the staircase's times (1 - e^{-s tau}) / (s tau): the time-delay
filter's zeros (eqs. 2, 6, 8) stay, so the ramped TDF staircase still cancels
the mode; the displacement is the staircase's and the move takes tau longer.
Ramps closer than tau overlap; that is handled exactly (the velocity stays
piecewise linear and continuous, with more breakpoints). Give ramp_time, or
max_acceleration for the shortest ramp time that keeps |acceleration| <=
max_acceleration: max |step| / max_acceleration (the first step from 0 and the
last to 0 included) while the ramps stay apart; where they would overlap, the
shortest tau with |v(t) - v(t - tau)| <= max_acceleration * tau (longer where
two steps of one sign add up, shorter where a level briefer than tau averages out).
A value object: compares equal by value, pickles, to_dict().

Parameters
----------
steps : Profile
    The staircase.
ramp_time : float or None, default None
    The common ramp duration, s (> 0, finite).
max_acceleration : float or None, default None
    Instead of ramp_time: the drive's acceleration limit (> 0, length/s^2).
    Keyword-only.

Raises
------
ValueError
    Unless exactly one of ramp_time and max_acceleration is given, positive and
    finite (and the ramp time long enough to lengthen the move in float64).
TypeError
    If steps is not a Profile.

Examples
--------
>>> steps = swayless.staircase(swayless.design_tdf(4.34, 0.01, 0.25), 600, 240)
>>> p = swayless.RampedProfile(steps, max_acceleration=800)
>>> p.ramp_time, p.duration, p.distance        # 0.15 s (120 mm/s / 800 mm/s^2), ..., 600)doc");
  ramped.def(
      py::init([](const Profile& steps, std::optional<double> ramp_time, std::optional<double> max_acceleration) {
        if (ramp_time.has_value() == max_acceleration.has_value())
          throw py::value_error("RampedProfile: give exactly one of ramp_time and max_acceleration");
        const double tau = ramp_time ? *ramp_time : RampedProfile::ramp_time_for(steps, *max_acceleration);
        return RampedProfile(steps, tau);
      }),
      py::arg("steps"), py::arg("ramp_time") = py::none(), py::kw_only(), py::arg("max_acceleration") = py::none());
  value_object(
      ramped,
      computed(
          "steps", [](const RampedProfile& p) { return p.steps(); }, nullptr, "the staircase (a Profile)"),
      computed(
          "ramp_time", [](const RampedProfile& p) { return p.ramp_time(); }, nullptr, "the common ramp duration, s"));
  ramped
      .def(py::pickle([](const RampedProfile& p) { return py::make_tuple(p.steps(), p.ramp_time()); },
                      [](const py::tuple& s) { return RampedProfile(s[0].cast<Profile>(), s[1].cast<double>()); }))
      .def_property_readonly("duration", &RampedProfile::duration,
                             "steps.duration + ramp_time, s: the velocity is zero from here on")
      .def_property_readonly("distance", &RampedProfile::distance, "total displacement: exactly steps.distance")
      .def_property_readonly(
          "breakpoints", [](const RampedProfile& p) { return to_numpy<double>(p.breakpoints()); },
          "numpy array of the times where the velocity may bend (increasing, from 0 to duration); linear between")
      .def_property_readonly(
          "breakpoint_velocities", [](const RampedProfile& p) { return to_numpy<double>(p.breakpoint_velocities()); },
          "numpy array: the velocity at each breakpoint")
      .def(
          "velocity",
          [](const RampedProfile& p, const ArrayLike& t) {
            return map_unary<double>(t.obj, "t", [&p](double s) { return p.velocity(s); });
          },
          py::arg("t"), R"doc(
The velocity v(t): exact, piecewise linear, continuous.

Parameters
----------
t : float or array_like
    Time(s), s (any shape).

Returns
-------
float or numpy.ndarray
    v(t), of t's shape.)doc")
      .def(
          "acceleration",
          [](const RampedProfile& p, const ArrayLike& t) {
            return map_unary<double>(t.obj, "t", [&p](double s) { return p.acceleration(s); });
          },
          py::arg("t"), R"doc(
The acceleration (v(t) - v(t - ramp_time)) / ramp_time: piecewise constant, the
right limit at breakpoints.

Parameters
----------
t : float or array_like
    Time(s), s (any shape).

Returns
-------
float or numpy.ndarray
    a(t), of t's shape.)doc")
      .def(
          "position",
          [](const RampedProfile& p, const ArrayLike& t) {
            return map_unary<double>(t.obj, "t", [&p](double s) { return p.position(s); });
          },
          py::arg("t"), R"doc(
The position x(t) = integral of v from 0 to t: exact, piecewise quadratic;
exactly distance from duration on.

Parameters
----------
t : float or array_like
    Time(s), s (any shape).

Returns
-------
float or numpy.ndarray
    x(t), of t's shape.)doc")
      .def("__repr__", [](const RampedProfile& p) {
        return "RampedProfile(steps=Profile(switch_times=" + list_repr(p.steps().switch_times()) +
               ", velocities=" + list_repr(p.steps().velocities()) + "), ramp_time=" + fmt(p.ramp_time()) + ")";
      });

  m.def("pulse", &swayless::pulse<double>, py::arg("distance"), py::arg("v_max"), R"doc(
The unshaped pulse (paper section II-A): v_max (signed as distance) for
t_f = |distance| / v_max.

Parameters
----------
distance : float
    Signed move length, non-zero.
v_max : float
    Speed, > 0.

Returns
-------
Profile
    One switch at t_f.

Raises
------
ValueError
    On v_max <= 0 or distance == 0 (or either not finite).)doc");

  m.def("staircase", &swayless::staircase<double>, py::arg("tdf"), py::arg("distance"), py::arg("v_max"), R"doc(
The TDF staircase: v(s) = v_max G(s) (1 - e^{-s t_f}), t_f = |distance| / v_max.

Levels (times v_max) K, K+A1, 1, 1-K, 1-K-A1 until the switch times
T1, T2, t_f, t_f+T1, t_f+T2; zero afterwards. The displacement is exactly
distance.

Parameters
----------
tdf : TimeDelayFilter
    The filter (design_tdf()).
distance : float
    Signed move length, non-zero.
v_max : float
    Top speed, > 0.

Returns
-------
Profile
    The five-switch staircase.

Raises
------
ValueError
    If t_f <= T2 (move too short for the filter) or on invalid distance / v_max.

Examples
--------
Paper III-B: staircase(design_tdf(3.779, 0, 0.25), 600, 240).switch_times
-> [0.831, 1.662, 2.500, 3.331, 4.162], velocities [60, 180, 240, 180, 60].)doc");

  py::class_<Segment> segment(m, "StepSegment", R"doc(
One segment of a stepper schedule (to_step_segments()). A value object: compares
equal by value, pickles, to_dict().)doc");
  const auto segment_fields =
      std::make_tuple(member("start", &Segment::start, "s"), member("duration", &Segment::duration, "s"),
                      member("steps", &Segment::steps, "signed step count of the segment"),
                      member("rate", &Segment::rate, "steps / s (signed)"));
  std::apply([&](const auto&... f) { value_object(segment, f...); }, segment_fields);
  std::apply([&](const auto&... f) { picklable(segment, f...); }, segment_fields);
  segment.def("__repr__", [](const Segment& s) {
    return "StepSegment(start=" + fmt(s.start) + ", duration=" + fmt(s.duration) +
           ", steps=" + std::to_string(s.steps) + ", rate=" + fmt(s.rate) + ")";
  });

  m.def(
      "to_step_segments",
      [](const py::object& profile, double steps_per_rev, double distance_per_rev, double max_rate_change,
         double min_duration, double max_duration) {
        swayless::StepperGeometry g;
        g.steps_per_rev = steps_per_rev;
        g.distance_per_rev = distance_per_rev;
        if (py::isinstance<RampedProfile>(profile)) {
          swayless::RampSegmentation o;
          o.max_rate_change = max_rate_change;
          o.min_duration = min_duration;
          o.max_duration = max_duration;
          return swayless::to_step_segments(profile.cast<const RampedProfile&>(), g, o);
        }
        if (py::isinstance<Profile>(profile)) return swayless::to_step_segments(profile.cast<const Profile&>(), g);
        throw py::type_error("to_step_segments: profile must be a Profile or a RampedProfile, got " +
                             py::str(py::type::of(profile).attr("__name__")).cast<std::string>());
      },
      py::arg("profile"), py::arg("steps_per_rev") = swayless::StepperGeometry{}.steps_per_rev,
      py::arg("distance_per_rev") = swayless::StepperGeometry{}.distance_per_rev, py::kw_only(),
      py::arg("max_rate_change") = swayless::RampSegmentation{}.max_rate_change,
      py::arg("min_duration") = swayless::RampSegmentation{}.min_duration,
      py::arg("max_duration") = swayless::RampSegmentation{}.max_duration, R"doc(
Convert a profile to per-segment stepper step counts and rates. Steps are
assigned by rounding the cumulative position at each segment end, so none is
lost: the total is round(distance * steps_per_unit) and every end is within
half a step of the exact profile.

A Profile gives one segment per level. A RampedProfile gives one segment per
level and cuts every ramp into equal segments, as many as needed for the exact
step rate to change by at most max_rate_change within one and for none to last
longer than max_duration, but none shorter than min_duration (breakpoints
closer than that are merged). A segment's rate is then within
max_rate_change / 2 + 1 / duration of the exact ramp at every instant of it.

Parameters
----------
profile : Profile or RampedProfile
    The velocity profile.
steps_per_rev : float, default 400
    Motor steps per revolution (the paper's rig: 400).
distance_per_rev : float, default 40
    Travel per revolution, length units (the paper's rig: 40 mm).
max_rate_change : float, default 300
    RampedProfile only: largest change of the exact step rate within one
    segment, steps/s (> 0). Keyword-only.
min_duration : float, default 0.001
    RampedProfile only: shortest segment, s (> 0). Keyword-only.
max_duration : float, default 0.05
    RampedProfile only: longest segment of a ramp, s (> 0, may be inf). The
    constant-rate segments leave a swing growing as wn * max_duration^2 * step
    / 12 per ramp (about one 0.1 mm step on the paper's rig at the default).
    Keyword-only.

Returns
-------
list of StepSegment
    The segments, in order from t = 0.

Raises
------
ValueError
    On a non-positive geometry or option, a profile too long for the step
    counter, or more than 1e7 segments.
TypeError
    If profile is neither a Profile nor a RampedProfile.)doc");
}

}  // namespace swayless_py
