// Bindings of estimate/integrals.hpp: SampleStatus, IteratedIntegrals and the
// trapezoid cascade it is compared with.

#include <cstdint>
#include <string>

#include "common.hpp"

namespace swayless_py {
namespace {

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
void bind_integrals_class(py::module_& m, const char* name, const char* doc) {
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

}  // namespace

void bind_integrals(py::module_& m) {
  py::enum_<swayless::SampleStatus> enum_SampleStatus(m, "SampleStatus", py::arithmetic(),
                                                      "Result of feeding one sample to an integrator.");
  enum_SampleStatus.value("ok", swayless::SampleStatus::ok, "sample used")
      .value("rejected_time", swayless::SampleStatus::rejected_time, "t not finite or not after the previous sample")
      .value("rejected_value", swayless::SampleStatus::rejected_value, "x not finite")
      .value("accepted", swayless::SampleStatus::ok, "deprecated spelling of ok");
  int_comparable(enum_SampleStatus);

  bind_integrals_class<swayless::IteratedIntegrals<double, 3>>(
      m, "IteratedIntegrals",
      R"doc(Iterated integrals I1, I2, I3 of a sampled signal, O(1) per sample.

Cauchy's formula I_n(t) = int_0^t (t - tau)^(n-1)/(n-1)! x(tau) dtau evaluated
exactly on a piecewise-cubic interpolant of the samples (O(h^4); any spacing).
These are the integrals of the paper's eqs. 11-14 and 19-21. The constructor
takes no arguments.)doc");
  bind_integrals_class<swayless::TrapezoidCascade<double, 3>>(
      m, "TrapezoidCascade",
      "The trapezoid rule applied three times in cascade (O(h^2), the paper's accuracy level); for comparison. "
      "The constructor takes no arguments.");
}

}  // namespace swayless_py
