// Bindings of estimate/algebraic_estimator.hpp: StepInput, EstimateStatus,
// ModeEstimate, the per-sample EstimatorRun and AlgebraicEstimator.

#include <optional>
#include <string>

#include "common.hpp"

namespace swayless_py {
namespace {

using Estimator = swayless::AlgebraicEstimator<double>;
using Estimate = swayless::ModeEstimate<double>;

const char* step_name(swayless::StepInput s) { return s == swayless::StepInput::velocity ? "velocity" : "position"; }

std::string estimate_repr(const Estimate& e) {
  return "ModeEstimate(wn=" + fmt(e.wn) + ", zeta=" + fmt(e.zeta) + ", condition=" + fmt(e.condition) +
         ", time=" + fmt(e.time) + ", status='" + swayless::to_string(e.status) + "')";
}

}  // namespace

swayless::StepInput parse_step(const py::handle& h) { return parse_enum<swayless::StepInput>(h, "step", "StepInput"); }

void bind_algebraic_estimator(py::module_& m) {
  py::enum_<swayless::StepInput> enum_StepInput(m, "StepInput", py::arithmetic(),
                                                "Which step the identification experiment applies at t = 0.");
  enum_StepInput.value("velocity", swayless::StepInput::velocity, "commanded velocity jumps to V (matrix B, eq. 21)")
      .value("position", swayless::StepInput::position, "commanded position jumps to K (matrix A, eqs. 13-14)");
  int_comparable(enum_StepInput);

  py::enum_<swayless::EstimateStatus> enum_EstimateStatus(
      m, "EstimateStatus", py::arithmetic(),
      "What an estimate is worth. The int codes are those of AlgebraicEstimator.run().status.");
  enum_EstimateStatus.value("not_yet_valid", swayless::EstimateStatus::not_yet_valid, "fewer than 4 samples, or t <= 0")
      .value("ok", swayless::EstimateStatus::ok, "a valid estimate: wn > 0 and 0 <= zeta < 1")
      .value("singular", swayless::EstimateStatus::singular, "the matrix is singular to working precision")
      .value("nonpositive_stiffness", swayless::EstimateStatus::nonpositive_stiffness, "the solve gave wn^2 <= 0")
      .value("damping_out_of_range", swayless::EstimateStatus::damping_out_of_range, "the solve gave zeta < 0 or >= 1")
      .value("rejected_sample", swayless::EstimateStatus::rejected_sample,
             "the sample was not finite, negative-time, not later than the last, or of the other update() form "
             "than the run's first; ignored")
      .value("too_uncertain", swayless::EstimateStatus::too_uncertain,
             "refined fit only: std(wn)/wn above the accepted limit (the data cannot tell wn)")
      .value("valid", swayless::EstimateStatus::ok, "deprecated spelling of ok");
  int_comparable(enum_EstimateStatus);

  py::class_<Estimate> estimate(m, "ModeEstimate", R"doc(
One estimate of the mode. wn and zeta are meaningful only when status is ok.
A value object: compares equal by value (NaN equals NaN), pickles, to_dict().)doc");
  const auto estimate_fields =
      std::make_tuple(member("wn", &Estimate::wn, "natural frequency, rad/s (NaN until a solve gave one)"),
                      member("zeta", &Estimate::zeta, "damping ratio"),
                      member("condition", &Estimate::condition,
                             "2-norm condition number of matrix A/B (paper Fig. 3); inf if singular"),
                      member("time", &Estimate::time, "time of the sample it was computed at, s"),
                      member("status", &Estimate::status, "EstimateStatus"));
  picklable_value_object(estimate, estimate_fields);
  estimate.def_property_readonly("ok", &Estimate::ok, "status == EstimateStatus.ok")
      .def_property_readonly("valid", &Estimate::ok, "status == EstimateStatus.ok (the older name of ok)")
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
             "int8 array of EstimateStatus codes (compare with int(EstimateStatus.ok))"));
  picklable_value_object(run, run_fields);
  const auto ok_mask = [](const EstimatorRun& r) {
    return r.status.attr("__eq__")(static_cast<int>(swayless::EstimateStatus::ok));
  };
  run.def_property_readonly("ok", ok_mask, "bool array: status == ok")
      .def_property_readonly("valid", ok_mask, "bool array: status == ok (the older name of ok)")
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
            const DoubleArray tr = trolley_array(t, *trolley);
            WithTrolley<Estimator> w{e, tr.data()};
            return run_estimator(
                w, t, x, [](const WithTrolley<Estimator>& wt) -> const auto& { return wt.e.estimate(); });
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
}

}  // namespace swayless_py
