// Bindings of model/step_response.hpp: velocity_step_response(), the analytic
// response to a velocity step and its derivatives.

#include <cmath>
#include <string>
#include <vector>

#include "common.hpp"

namespace swayless_py {
namespace {

/// Times must be finite and >= 0 (the response is that of a step at t = 0 from
/// rest). The library's velocity_step_response() is noexcept and leaves this to
/// its callers.
void check_times(const char* fn, const double* t, py::ssize_t n, const char* name) {
  for (py::ssize_t i = 0; i < n; ++i)
    if (!std::isfinite(t[i]) || t[i] < 0)
      throw py::value_error(std::string(fn) + ": " + name + "[" + std::to_string(i) + "] = " + fmt(t[i]) +
                            " must be finite and >= 0 (s from the step)");
}

}  // namespace

void bind_step_response(py::module_& m) {
  m.def(
      "velocity_step_response",
      [](const ArrayLike& t_obj, double wn, double zeta, double magnitude) -> py::tuple {
        swayless::require_velocity_step_model("velocity_step_response", wn, zeta, magnitude);
        const bool scalar_in = !py::isinstance<py::array>(t_obj.obj) && !py::isinstance<py::sequence>(t_obj.obj);
        DoubleArray t = numeric_array(t_obj.obj, "t");
        const py::ssize_t n = t.size();
        check_times("velocity_step_response", t.data(), n, "t");
        const swayless::VelocityStepModel<double> model(wn, zeta, magnitude);
        if (scalar_in && t.ndim() == 0) {
          const auto p = model(*t.data());
          return py::make_tuple(p.x, p.d_wn, p.d_zeta);
        }
        const std::vector<py::ssize_t> shape(t.shape(), t.shape() + t.ndim());
        py::array_t<double> x(shape), dw(shape), dz(shape);
        const double* pt = t.data();
        double *px = x.mutable_data(), *pw = dw.mutable_data(), *pz = dz.mutable_data();
        {
          py::gil_scoped_release release;
          for (py::ssize_t i = 0; i < n; ++i) {
            const auto p = model(pt[i]);
            px[i] = p.x;
            pw[i] = p.d_wn;
            pz[i] = p.d_zeta;
          }
        }
        return py::make_tuple(x, dw, dz);
      },
      py::arg("t"), py::arg("wn"), py::arg("zeta"), py::arg("magnitude"), R"doc(
The analytic response of the mode (eqs. 15-16) to a velocity step V at t = 0
from rest, and its exact partial derivatives (step_response.hpp). With
alpha = zeta wn and beta = wd = wn sqrt(1 - zeta^2):

    x(t) = V t + A + e^{-alpha t} (B cos(beta t) + C sin(beta t)),
    A = -2 zeta V / wn,  B = -A,  C = (-V - alpha A) / beta     (x(0) = x'(0) = 0)

For wn t < 0.25 the values are summed as a power series in wn t (the closed form
cancels there), so they stay accurate for any wn.

Parameters
----------
t : float or array_like
    Times, s from the step (any shape; finite, >= 0).
wn : float
    Natural frequency, > 0.
zeta : float
    Damping ratio, |zeta| < 1 (slightly negative is allowed: the formula is
    smooth through zeta = 0).
magnitude : float
    The velocity step V (length/s), finite.

Returns
-------
x, dx_dwn, dx_dzeta : float or numpy.ndarray
    Three floats for a scalar t, else three float64 arrays of t's shape
    (vectorized in one C++ call, identical to per-sample calls).

Raises
------
ValueError
    On wn <= 0, |zeta| >= 1, a non-finite magnitude, parameters for which the
    closed form's coefficients overflow (e.g. wn = 1e-300: V/wn^2), or a
    negative or non-finite t.
TypeError
    For non-numeric t.

Deprecated keyword (one release, DeprecationWarning): V= (use magnitude=).)doc");
}

}  // namespace swayless_py
