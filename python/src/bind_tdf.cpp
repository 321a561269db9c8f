// Bindings of design/tdf.hpp: DesignStatus, TimeDelayFilter, design_tdf(),
// try_design_tdf() and max_first_step_gain().

#include <complex>
#include <string>

#include "common.hpp"

namespace swayless_py {
namespace {

using Tdf = swayless::TimeDelayFilter<double>;

}  // namespace

void bind_tdf(py::module_& m) {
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
  picklable_value_object(tdf, tdf_fields);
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
}

}  // namespace swayless_py
