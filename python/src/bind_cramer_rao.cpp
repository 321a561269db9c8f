// Bindings of sim/cramer_rao.hpp: CramerRaoBound and cramer_rao_bound(), the
// bound of the velocity-step model (identify_cramer_rao_bound(), the bound of
// identify()'s model, is bound with identify() in bind_identify.cpp).

#include <string>
#include <vector>

#include "common.hpp"

namespace swayless_py {
namespace {

using Crlb = swayless::CramerRaoBound<double>;

}  // namespace

void bind_cramer_rao(py::module_& m) {
  py::class_<Crlb> crlb(m, "CramerRaoBound", R"doc(
Standard deviations the Cramer-Rao lower bound allows an unbiased estimator
(cramer_rao_bound()). A parameter that was not estimated is NaN.
A value object: compares equal by value (NaN equals NaN), pickles, to_dict().)doc");
  const auto crlb_fields = std::make_tuple(
      member("wn_std", &Crlb::wn_std, "lower bound on std(wn_hat), rad/s"),
      member("zeta_std", &Crlb::zeta_std, "lower bound on std(zeta_hat); NaN when zeta is known"),
      member("offset_std", &Crlb::offset_std, "lower bound on std(offset_hat); NaN when the offset is known"),
      member("input_damping_std", &Crlb::input_damping_std,
             "identify_cramer_rao_bound(): lower bound on std(beta_hat), rad/s; NaN when beta is declared"),
      member("input_damping_estimated", &Crlb::input_damping_estimated,
             "identify_cramer_rao_bound(): the bound is that of the model with beta estimated"));
  picklable_value_object(crlb, crlb_fields);
  crlb.def("__repr__", [](const Crlb& b) {
    return "CramerRaoBound(wn_std=" + fmt(b.wn_std) + ", zeta_std=" + fmt(b.zeta_std) +
           ", offset_std=" + fmt(b.offset_std) +
           (b.input_damping_estimated ? ", input_damping_std=" + fmt(b.input_damping_std) : std::string()) + ")";
  });

  const swayless::FitParameters fit_defaults;
  m.def(
      "cramer_rao_bound",
      [](const ArrayLike& times, double wn, double zeta, double magnitude, double sigma, bool damping, bool offset) {
        const std::vector<double> ts = vector_of(times, "times");
        py::gil_scoped_release release;
        // validates everything (and the Fisher matrix's conditioning); std::invalid_argument -> ValueError
        return swayless::cramer_rao_bound(ts, wn, zeta, magnitude, sigma, swayless::FitParameters{damping, offset});
      },
      py::arg("times"), py::arg("wn"), py::arg("zeta"), py::arg("magnitude"), py::arg("sigma"),
      py::arg("damping") = fit_defaults.damping, py::arg("offset") = fit_defaults.offset, R"doc(
Cramer-Rao lower bound (CRLB) of (wn[, zeta][, offset]) from samples
y_k = x(t_k) [+ offset] + n_k, n_k ~ N(0, sigma^2) white, x the analytic
velocity-step response (velocity_step_response(), eqs. 15-16): the inverse
of the Fisher information J^T J / sigma^2, J the Jacobian at the truth
(sim/cramer_rao.hpp).

Parameters
----------
times : array_like
    1-D array of sample times, s from the step (finite, >= 0).
wn, zeta : float
    The true mode (wn > 0, |zeta| < 1).
magnitude : float
    The velocity step V, non-zero.
sigma : float
    Noise standard deviation (> 0, units of x).
damping : bool, default True
    zeta estimated (False: known).
offset : bool, default False
    A constant offset estimated (offset_known=False).

Returns
-------
CramerRaoBound
    wn_std, zeta_std, offset_std; NaN where the parameter is not estimated
    (.to_dict() for a dict).

Raises
------
ValueError
    On invalid arguments, fewer times than parameters, or a singular or
    ill-conditioned Fisher information: a parameter no sample depends on (x and
    its derivatives vanish at t = 0), or a condition number of the column-scaled
    Jacobian above 1e8 (the parameters cannot be told apart on these times).

Deprecated keyword (one release, DeprecationWarning): V= (use magnitude=).

Examples
--------
S1: 300 Hz, sigma = 1 mm, lock 0.6 s:

>>> t = np.arange(181) / 300.0
>>> swayless.cramer_rao_bound(t, 4.273, 0.01, 60.0, 1.0).wn_std     # ~0.0935 rad/s)doc");
}

}  // namespace swayless_py
