// Bindings of estimate/refined_estimator.hpp: RefinedEstimate and the refined
// lock-time estimator RefinedEstimator.

#include <cstdint>
#include <optional>
#include <string>

#include "common.hpp"

namespace swayless_py {
namespace {

using Refined = swayless::RefinedEstimator<double>;
using RefinedEst = swayless::RefinedEstimate<double>;

std::string refined_repr(const RefinedEst& e) {
  std::string s =
      "RefinedEstimate(wn=" + fmt(e.wn) + " +- " + fmt(e.wn_std) + ", zeta=" + fmt(e.zeta) + " +- " + fmt(e.zeta_std);
  if (e.offset != 0 || e.offset_std != 0) s += ", offset=" + fmt(e.offset) + " +- " + fmt(e.offset_std);
  return s + ", noise_std=" + fmt(e.noise_std) + ", samples=" + std::to_string(e.samples) +
         ", outliers=" + std::to_string(e.outliers) + ", status='" + swayless::to_string(e.status) + "')";
}

const char* refined_estimator_doc = R"doc(
Lock-time estimation of (wn, zeta) at the statistical limit, with its
uncertainty (C++ RefinedEstimator<double>, refined_estimator.hpp).

The algebraic estimate of eq. 21 is exact for noise-free data but uses the data
of one instant, so noise at that instant goes straight into it. This estimator
keeps the algebraic O(1) estimator running (the "pointwise" estimate, also the
fit's starting point) and stores every sample (up to `capacity`). refine()
then fits the analytic velocity-step response of eqs. 15-16

    x(t) = V t + A + e^{-zeta wn t} (B cos wd t + C sin wd t),
    A = -2 zeta V / wn,  B = -A,  C = (-V - zeta wn A) / wd

(+ an unknown constant offset if offset_known=False) to all stored samples by
Levenberg-Marquardt: maximum likelihood for white Gaussian noise, which reaches
the Cramer-Rao bound (cramer_rao_bound()). Samples whose residual exceeds
outlier_threshold robust standard deviations (1.4826 median|r|) are dropped
and the fit repeated.

Parameters
----------
magnitude : float
    Velocity step V (length/s), signed, finite, non-zero (the shaper's K v_max).
known_damping : float or None, default None
    Known damping ratio in [0, 1): fit wn (and the offset) only.
damping : {"absolute", "relative", "midpoint"}, default "absolute"
    Where the damping acts, for the pointwise estimate only (the algebraic
    estimator's damping): absolute (eq. 15), relative (beta = 0) or midpoint.
    refine() fits the ideal velocity step of eq. 15 either way. Keyword-only,
    as are the following.
offset_known : bool, default True
    False: the measurements carry an unknown constant offset (camera-to-marker
    mounting), fitted as a third parameter; the pointwise estimator then sees
    y - y(first sample). A known (zero) offset is not estimated: that would
    only cost accuracy.
capacity : int, default 4096
    Most samples stored (allocated here), in [8, 2**20] (larger raises
    ValueError before allocating); later samples still feed the pointwise
    estimator but are not stored (dropped_samples).
outlier_threshold : float, default 4.5
    In robust standard deviations; <= 0 disables rejection.
max_iterations : int, default 50
    Levenberg-Marquardt iterations per round, >= 1.

Raises
------
ValueError
    On a zero or non-finite magnitude, known_damping outside [0, 1), capacity
    outside [8, 2**20], max_iterations < 1, a non-finite outlier_threshold
    (the C++ message names the value) or an unknown damping name.
TypeError
    If damping is not a string.

Deprecated keyword (one release, DeprecationWarning): zeta= (use known_damping=).

Examples
--------
Scenario S1 of the core's tests:

>>> est = swayless.RefinedEstimator(magnitude=60.0)
>>> est.feed(t, x)                 # whole arrays, one C++ call, GIL released
>>> e = est.refine()               # RefinedEstimate
>>> e.wn, e.wn_std, e.zeta, e.noise_std
>>> est.pointwise.wn               # the eq. 21 estimate at the newest sample
)doc";

}  // namespace

void bind_refined_estimator(py::module_& m) {
  // ---- RefinedEstimate ------------------------------------------------------------
  py::class_<RefinedEst> estimate(m, "RefinedEstimate", R"doc(
A lock-time estimate of (wn, zeta) from RefinedEstimator.refine(): the
Levenberg-Marquardt least-squares fit of the analytic velocity-step response
(eqs. 15-16 solved in closed form, step_response.hpp)

    y_k = x(t_k; wn, zeta) [+ offset] + n_k

to every stored sample, with its standard deviations from the covariance
s^2 (J^T J)^-1 at the solution, s^2 = sum r^2 / (n - p) over the samples kept.
For white Gaussian noise this is the maximum-likelihood estimate, which reaches
the Cramer-Rao bound (cramer_rao_bound()).

status: valid; damping_out_of_range (zeta < 0 or >= 1: the values are the
unconstrained fit); too_uncertain (wn_std above the accepted share of wn);
not_yet_valid (too few samples); nonpositive_stiffness / singular (no usable
starting point or a degenerate fit). The numbers are meaningful only when valid.
A value object: compares equal by value (NaN equals NaN), pickles, to_dict().)doc");
  const auto estimate_fields = std::make_tuple(
      member("wn", &RefinedEst::wn, "natural frequency, rad/s (NaN if no fit)"),
      member("zeta", &RefinedEst::zeta, "damping ratio (the known value when damping_known)"),
      member("wn_std", &RefinedEst::wn_std, "standard deviation of wn from the fit's covariance, rad/s"),
      member("zeta_std", &RefinedEst::zeta_std, "standard deviation of zeta (0 when zeta was not fitted)"),
      member("wn_zeta_correlation", &RefinedEst::wn_zeta_correlation,
             "correlation of the fit's (wn, zeta) estimates (0 when zeta was not fitted)"),
      member("offset", &RefinedEst::offset, "estimated constant measurement offset (0 if declared known)"),
      member("offset_std", &RefinedEst::offset_std, "its standard deviation (0 if known)"),
      member("noise_std", &RefinedEst::noise_std, "s: the measurement noise std estimated from the residuals"),
      member("time", &RefinedEst::time, "time of the newest sample used, s"),
      member("samples", &RefinedEst::samples, "samples in the fit (after outlier rejection)"),
      member("outliers", &RefinedEst::outliers, "samples rejected as outliers"),
      member("iterations", &RefinedEst::iterations, "Levenberg-Marquardt iterations, all rounds"),
      member("damping_known", &RefinedEst::damping_known,
             "zeta was not fitted (known at construction, or refine(known_damping=...))"),
      member("status", &RefinedEst::status, "EstimateStatus"));
  picklable_value_object(estimate, estimate_fields);
  estimate.def_property_readonly("ok", &RefinedEst::ok, "status == EstimateStatus.ok")
      .def_property_readonly("valid", &RefinedEst::ok, "status == EstimateStatus.ok (the older name of ok)")
      .def_property_readonly(
          "damping_fixed", [](const RefinedEst& e) { return e.damping_known; }, "the older name of damping_known")
      .def("__repr__", &refined_repr);

  // ---- RefinedEstimator -----------------------------------------------------------
  const swayless::RefinedOptions<double> defaults;
  py::class_<Refined>(m, "RefinedEstimator", refined_estimator_doc)
      .def(py::init([](double magnitude, std::optional<double> known_damping, const py::object& damping,
                       bool offset_known, long long capacity, double outlier_threshold, int max_iterations) {
             swayless::RefinedOptions<double> o;
             o.magnitude = magnitude;
             o.known_damping = known_damping;
             o.damping = parse_damping(damping);
             o.offset_known = offset_known;
             o.capacity = to_count(capacity, "RefinedEstimator", "capacity");
             o.outlier_threshold = outlier_threshold;
             o.max_iterations = max_iterations;
             return Refined(o);
           }),
           py::arg("magnitude"), py::arg("known_damping") = py::none(), py::kw_only(),
           py::arg("damping") = py::str(swayless::to_string(defaults.damping)),
           py::arg("offset_known") = defaults.offset_known,
           py::arg("capacity") = static_cast<long long>(defaults.capacity),
           py::arg("outlier_threshold") = defaults.outlier_threshold,
           py::arg("max_iterations") = defaults.max_iterations)
      .def(
          "update",
          [](Refined& e, double t, double x, std::optional<double> trolley) {
            return trolley ? e.update(t, x, *trolley) : e.update(t, x);
          },
          py::arg("t"), py::arg("x"), py::arg("trolley") = py::none(), R"doc(
Feed one measurement. O(1), no allocation. Samples that are not finite, at
t < 0, not later than the previous one, or of the other form (with / without
trolley) than the run's first sample are ignored (neither stored nor counted
as dropped).

Parameters
----------
t : float
    Time, s from the step.
x : float
    Measured position (the payload's absolute position).
trolley : float or None, default None
    The measured trolley position at t (0 at t = 0), passed to the pointwise
    estimator (AlgebraicEstimator.update(t, x, trolley)); the sample (t, x) is
    stored as without it, and refine() still fits the ideal velocity step.

Returns
-------
EstimateStatus
    The status of the pointwise (eq. 21) estimate now held, or rejected_sample.)doc")
      .def(
          "feed",
          [](Refined& e, const ArrayLike& t, const ArrayLike& x, const std::optional<ArrayLike>& trolley) {
            py::array_t<std::int8_t> status;
            const auto feed = [&](auto& target) {
              feed_samples(t, x, [&](py::ssize_t n) {
                status = py::array_t<std::int8_t>(n);
                return [&target, ps = status.mutable_data()](py::ssize_t i, double ti, double xi) {
                  ps[i] = static_cast<std::int8_t>(target.update(ti, xi));
                };
              });
            };
            if (trolley) {
              const DoubleArray tr = trolley_array(t, *trolley);
              WithTrolley<Refined> w{e, tr.data()};
              feed(w);
            } else {
              feed(e);
            }
            return status;
          },
          py::arg("t"), py::arg("x"), py::arg("trolley") = py::none(), R"doc(
Feed whole 1-D arrays t and x (same length) in one C++ call, the GIL released.
Exactly equivalent to update(t[i], x[i]) (or update(t[i], x[i], trolley[i]))
for i = 0, 1, ... in order; continues from the current state (a log can be fed
in chunks). Use run() to also get the per-sample pointwise estimates.

Parameters
----------
t, x : array_like
    1-D arrays of the same length: times (s from the step) and measurements.
trolley : array_like or None, default None
    1-D array of the measured trolley positions, the same length.

Returns
-------
numpy.ndarray
    int8 array of what update() returned (EstimateStatus codes).

Raises
------
TypeError
    For non-numeric input.
ValueError
    For arrays that are not 1-D or have different lengths.)doc")
      .def(
          "run",
          [](Refined& e, const ArrayLike& t, const ArrayLike& x, const std::optional<ArrayLike>& trolley) {
            if (!trolley)
              return run_estimator(
                  e, t, x, [](const Refined& est) -> const auto& { return est.pointwise(); });
            const DoubleArray tr = trolley_array(t, *trolley);
            WithTrolley<Refined> w{e, tr.data()};
            return run_estimator(
                w, t, x, [](const WithTrolley<Refined>& wt) -> const auto& { return wt.e.pointwise(); });
          },
          py::arg("t"), py::arg("x"), py::arg("trolley") = py::none(), R"doc(
Like feed() (one C++ call, the GIL released, exactly a loop of update()), but
returns the per-sample pointwise (eq. 21) estimates, as AlgebraicEstimator.run().

Parameters
----------
t, x : array_like
    1-D arrays of the same length.
trolley : array_like or None, default None
    1-D array of the measured trolley positions, the same length.

Returns
-------
EstimatorRun
    Arrays wn, zeta, condition, time and status (int8 EstimateStatus codes of
    the estimate held after each sample).

Raises
------
TypeError
    For non-numeric input.
ValueError
    For arrays that are not 1-D or have different lengths.)doc")
      .def(
          "refine",
          [](Refined& e, std::optional<double> known_damping, std::optional<double> fixed_damping) {
            if (fixed_damping) {  // the old name of known_damping
              PyErr_WarnEx(PyExc_DeprecationWarning, "refine: fixed_damping is deprecated, use known_damping", 1);
              if (!known_damping) known_damping = fixed_damping;
            }
            // The library's refine() is noexcept and does not check known_damping.
            if (known_damping)
              swayless::validate::damping_ratio("RefinedEstimator.refine", "known_damping", *known_damping);
            py::gil_scoped_release release;
            return e.refine(known_damping);
          },
          py::arg("known_damping") = py::none(), py::arg("fixed_damping") = py::none(), R"doc(
Fit all stored samples (see the class docstring). O(n) per iteration, GIL
released; the stored samples are kept (refine() can be called again, e.g. after
more samples). Fewer than p + 4 stored samples (p = fitted parameters) give
status not_yet_valid.

Parameters
----------
known_damping : float or None, default None
    Hold zeta at this value, in [0, 1) (overrides the fit of zeta and the
    estimator's known_damping).
fixed_damping : float or None, default None
    Deprecated: the old name of known_damping.

Returns
-------
RefinedEstimate
    The fit and its standard deviations.

Raises
------
ValueError
    On known_damping outside [0, 1).)doc")
      .def("reset", &Refined::reset, "Forget all samples (a new experiment; the step is again at t = 0).")
      .def_property_readonly(
          "pointwise", [](const Refined& e) { return e.pointwise(); },
          "The algebraic (eq. 21) ModeEstimate after the latest sample.")
      .def_property_readonly("stored_samples", &Refined::stored_samples, "samples stored for the fit")
      .def_property_readonly(
          "dropped_samples", &Refined::dropped_samples,
          "accepted samples not stored because the buffer was full (they fed the pointwise estimate)")
      .def_property_readonly(
          "integrals", [](const Refined& e) { return to_numpy<double>(e.algebraic().integrals().values()); },
          "numpy array [x, I1, I2, I3] of the pointwise estimator at the newest sample")
      .def_property_readonly(
          "magnitude", [](const Refined& e) { return e.options().magnitude; }, "velocity step V")
      .def_property_readonly(
          "known_damping", [](const Refined& e) { return e.options().known_damping; },
          "the known damping ratio, or None")
      .def_property_readonly(
          "damping", [](const Refined& e) { return swayless::to_string(e.options().damping); },
          "the pointwise estimator's damping mechanism: 'absolute', 'relative' or 'midpoint'")
      .def_property_readonly(
          "offset_known", [](const Refined& e) { return e.options().offset_known; },
          "False: a constant offset is fitted")
      .def_property_readonly(
          "capacity", [](const Refined& e) { return e.options().capacity; }, "most samples stored")
      .def_property_readonly(
          "outlier_threshold", [](const Refined& e) { return e.options().outlier_threshold; },
          "outlier threshold, robust standard deviations (<= 0: off)")
      .def_property_readonly(
          "max_iterations", [](const Refined& e) { return e.options().max_iterations; },
          "Levenberg-Marquardt iterations per round")
      .def("__repr__", [](const Refined& e) {
        const auto& o = e.options();
        std::string s = "RefinedEstimator(magnitude=" + fmt(o.magnitude);
        if (o.known_damping) s += ", known_damping=" + fmt(*o.known_damping);
        if (o.damping != swayless::DampingMechanism::absolute)
          s += std::string(", damping='") + swayless::to_string(o.damping) + "'";
        return s + ", offset_known=" + (o.offset_known ? "True" : "False") +
               ", capacity=" + std::to_string(o.capacity) + ", stored_samples=" + std::to_string(e.stored_samples()) +
               ")";
      });
}

}  // namespace swayless_py
