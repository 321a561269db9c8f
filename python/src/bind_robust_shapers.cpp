// Bindings of design/robust_shapers.hpp: ShaperKind, ShaperDesignStatus, ImpulseShaper,
// design_shaper(), real_time_shaper(), residual_vibration() and recommend_shaper().

#include <algorithm>
#include <stdexcept>
#include <string>
#include <vector>

#include "common.hpp"

namespace swayless_py {
namespace {

using Impulses = swayless::ImpulseShaper<double>;

py::array_t<double> impulse_head(const std::array<double, swayless::max_shaper_impulses>& a, int count) {
  return to_numpy<double>(std::vector<double>(a.begin(), a.begin() + count));
}

/// V of a design over numpy-broadcast (w, zeta): the method and the module function.
py::object residual_grid(const Impulses& s, const ArrayLike& w, const ArrayLike& zeta) {
  return map_binary<double>(w.obj, "w", zeta.obj, "zeta",
                            [&s](double a, double z) { return s.residual_vibration(a, z); });
}

py::dict choice_row(const swayless::ShaperChoice<double>& c, double v_tol) {
  py::dict row;
  row["design"] = swayless::to_string(c.kind);
  row["status"] = swayless::to_string(c.status);
  const bool ok = c.status == swayless::ShaperDesignStatus::ok;
  row["impulses"] = ok ? py::object(py::int_(c.shaper.count)) : py::object(py::none());
  row["duration"] = ok ? py::object(py::float_(c.shaper.duration())) : py::object(py::none());
  row["worst_residual"] = ok ? py::object(py::float_(c.worst_residual)) : py::object(py::none());
  row["meets"] = ok && c.meets;
  row["v_tol"] = v_tol;
  return row;
}

}  // namespace

void bind_robust_shapers(py::module_& m) {
  py::enum_<swayless::ShaperKind> kind(m, "ShaperKind", py::arithmetic(),
                                       "The designs of the shaper family (design/robust_shapers.hpp).");
  for (const auto& n : swayless::EnumNames<swayless::ShaperKind>::names) kind.value(n.name, n.value);
  int_comparable(kind);
  py::enum_<swayless::ShaperDesignStatus> status(m, "ShaperDesignStatus", py::arithmetic(),
                                                 "Why a design of the shaper family was refused.");
  for (const auto& n : swayless::EnumNames<swayless::ShaperDesignStatus>::names) status.value(n.name, n.value);
  int_comparable(status);

  py::class_<Impulses> shaper(m, "ImpulseShaper", R"doc(
An impulse shaper G(s) = sum A_i e^{-s t_i} of the family (design_shaper(),
real_time_shaper(), recommend_shaper()): amplitudes >= 0 summing to 1, times from 0.
Made by those functions (no public constructor). A value object: compares equal by
value, pickles, to_dict().)doc");
  const auto fields =
      std::make_tuple(member("kind", &Impulses::kind, "the ShaperKind designed"),
                      computed(
                          "amplitudes", [](const Impulses& s) { return impulse_head(s.amplitudes, s.count); },
                          [](Impulses& s, const py::handle& h) {
                            const std::vector<double> a = h.cast<std::vector<double>>();
                            if (a.size() > static_cast<std::size_t>(swayless::max_shaper_impulses))
                              throw std::runtime_error("cannot unpickle: more than 8 impulses");
                            s.count = static_cast<int>(a.size());
                            std::copy(a.begin(), a.end(), s.amplitudes.begin());
                          },
                          "numpy array of the amplitudes A_i (>= 0, summing to 1)"),
                      computed(
                          "times", [](const Impulses& s) { return impulse_head(s.times, s.count); },
                          [](Impulses& s, const py::handle& h) {
                            const std::vector<double> t = h.cast<std::vector<double>>();
                            if (t.size() != static_cast<std::size_t>(s.count))
                              throw std::runtime_error("cannot unpickle: as many times as amplitudes needed");
                            std::copy(t.begin(), t.end(), s.times.begin());
                          },
                          "numpy array of the impulse times t_i, s (from 0, increasing)"),
                      member("wn", &Impulses::wn, "natural frequency designed for, rad/s"),
                      member("zeta", &Impulses::zeta, "damping ratio designed for"),
                      member("v_tol", &Impulses::v_tol, "vibration tolerance of the EI family (0 for the others)"),
                      member("real_time_frame", &Impulses::real_time_frame,
                             "True if made by real_time_shaper(): the first impulse is the first step K"));
  picklable_value_object(shaper, fields);
  shaper
      .def_property_readonly(
          "count", [](const Impulses& s) { return s.count; }, "number of impulses")
      .def_property_readonly("duration", &Impulses::duration, "the last impulse's time: what it adds to a move, s")
      .def_property_readonly("first_impulse", &Impulses::first_impulse, "A_0")
      .def("residual_vibration", &residual_grid, py::arg("w"), py::arg("zeta") = ArrayLike{py::float_(0.0)}, R"doc(
Residual vibration V(w, zeta) left in a mode (w, zeta), relative to the unshaped
step: e^{-zeta w t_N} |sum A_i e^{(zeta w + j w_d) t_i}|.

Parameters
----------
w : float or array_like
    Angular frequencies of the mode, rad/s.
zeta : float or array_like, default 0
    Damping ratios of the mode; broadcast against w numpy-style.

Returns
-------
float or numpy.ndarray
    A float for scalars, else a float64 array of the broadcast shape.)doc")
      .def("worst_residual", &Impulses::worst_residual, py::arg("w_lo"), py::arg("w_hi"), py::arg("zeta_lo"),
           py::arg("zeta_hi"), py::arg("points") = 129, R"doc(
The largest residual vibration over an interval of modes: the worst case of an
estimate's uncertainty.

Parameters
----------
w_lo, w_hi : float
    The frequency interval, rad/s.
zeta_lo, zeta_hi : float
    The damping ratios at which the frequencies are evaluated.
points : int, default 129
    Frequencies evaluated, evenly spaced with both ends (at least 2).

Returns
-------
float
    max V over the points at both damping ratios.)doc")
      .def("__repr__", [](const Impulses& s) {
        std::string a, t;
        for (int i = 0; i < s.count; ++i) {
          a += (i ? ", " : "") + fmt(s.amplitudes[static_cast<std::size_t>(i)]);
          t += (i ? ", " : "") + fmt(s.times[static_cast<std::size_t>(i)]);
        }
        return "ImpulseShaper(" + std::string(swayless::to_string(s.kind)) + ", amplitudes=[" + a + "], times=[" + t +
               "], wn=" + fmt(s.wn) + ", zeta=" + fmt(s.zeta) + ")";
      });

  m.def(
      "design_shaper",
      [](const py::object& kind, double wn, double zeta, double v_tol, double K) {
        return swayless::design_shaper(parse_enum<swayless::ShaperKind>(kind, "kind", "ShaperKind"), wn, zeta, v_tol,
                                       K);
      },
      py::arg("kind"), py::arg("wn"), py::arg("zeta") = 0.0, py::arg("v_tol") = 0.05, py::arg("K") = 0.25, R"doc(
A textbook design of the shaper family for the mode (wn, zeta).

Parameters
----------
kind : str or ShaperKind
    'zv', 'zvd', 'zvdd' (exact for any zeta), 'ei', 'two_hump_ei', 'three_hump_ei'
    (the closed forms at zeta = 0, every hump exactly v_tol; for zeta > 0 the
    weighted form of motion firmware, its humps measured in docs/robust_shapers.md)
    or 'k_family' (the paper's filter at first step K: eqs. 2, 6, 8, design_tdf()).
wn : float
    Natural frequency, rad/s (> 0).
zeta : float, default 0
    Damping ratio, in [0, 1).
v_tol : float, default 0.05
    Vibration tolerance of the EI family, in (0, 0.5).
K : float, default 0.25
    First-step gain of the K-family, in (0, 1].

Returns
-------
ImpulseShaper
    Amplitudes summing to 1, times from 0 (multiples of half the damped period).

Raises
------
ValueError
    Naming the bad value: wn <= 0, zeta outside [0, 1), v_tol outside (0, 0.5) for
    the EI family, K out of range for the K-family, an unknown kind.)doc");

  m.def(
      "real_time_shaper",
      [](const py::object& kind, double wn, double zeta, double K, double v_tol) {
        return swayless::real_time_shaper(parse_enum<swayless::ShaperKind>(kind, "kind", "ShaperKind"), wn, zeta, K,
                                          v_tol);
      },
      py::arg("kind"), py::arg("wn"), py::arg("zeta") = 0.0, py::arg("K") = 0.25, py::arg("v_tol") = 0.05, R"doc(
A design of the family in the real-time frame: its first impulse is the
identification step K, commanded before wn is known.

For a design S whose first impulse a0 >= K, G = S * (K/a0 + (1 - K/a0) e^{-sT}): the
first impulse is K and V_G = V_S V_Z <= V_S at every mode, for T (half the damped
period) more of move time (none when K = a0). The K-family is itself in that frame.

Parameters
----------
kind : str or ShaperKind
    A design of design_shaper().
wn : float
    Natural frequency, rad/s (> 0).
zeta : float, default 0
    Damping ratio, in [0, 1).
K : float, default 0.25
    The first step, in (0, 1].
v_tol : float, default 0.05
    Vibration tolerance of the EI family, in (0, 0.5).

Returns
-------
ImpulseShaper
    real_time_frame True, first_impulse == K.

Raises
------
ValueError
    K above the design's first impulse (the message gives it: lower K or choose
    another design), or a bad value as for design_shaper().)doc");

  m.def("residual_vibration", &residual_grid, py::arg("design"), py::arg("wn_grid"),
        py::arg("zeta") = ArrayLike{py::float_(0.0)}, R"doc(
The sensitivity curve of a design: its residual vibration over a grid of modes.

Parameters
----------
design : ImpulseShaper
    From design_shaper(), real_time_shaper() or recommend_shaper()['shaper'].
wn_grid : float or array_like
    Natural frequencies of the mode, rad/s.
zeta : float or array_like, default 0
    Damping ratios of the mode; broadcast against wn_grid numpy-style.

Returns
-------
float or numpy.ndarray
    V relative to the unshaped step (1: no reduction, 0: none left).

Raises
------
TypeError
    For non-numeric input.
ValueError
    If wn_grid and zeta cannot be broadcast together.)doc");

  m.def(
      "recommend_shaper",
      [](double wn, double wn_std, double zeta, double zeta_std, double K, double v_tol, double k) {
        if (!(wn > 0) || !std::isfinite(wn))
          throw py::value_error("recommend_shaper: wn must be positive, got " + fmt(wn));
        if (!(wn_std >= 0) || !std::isfinite(wn_std))
          throw py::value_error("recommend_shaper: wn_std must be finite and >= 0, got " + fmt(wn_std));
        if (!(zeta >= 0 && zeta < 1))
          throw py::value_error("recommend_shaper: zeta must be in [0, 1), got " + fmt(zeta));
        if (!(zeta_std >= 0) || !std::isfinite(zeta_std))
          throw py::value_error("recommend_shaper: zeta_std must be finite and >= 0, got " + fmt(zeta_std));
        if (!(K > 0 && K <= 1)) throw py::value_error("recommend_shaper: K must be in (0, 1], got " + fmt(K));
        if (!(v_tol > 0 && v_tol < 0.5))
          throw py::value_error("recommend_shaper: v_tol must be in (0, 0.5), got " + fmt(v_tol));
        if (!(k >= 0) || !std::isfinite(k))
          throw py::value_error("recommend_shaper: k must be finite and >= 0, got " + fmt(k));
        const swayless::ShaperRecommendation<double> r =
            swayless::recommend_shaper(wn, wn_std, zeta, zeta_std, K, v_tol, k);
        py::list table;
        for (const auto& c : r.table) table.append(choice_row(c, v_tol));
        py::dict out;
        out["table"] = table;
        out["recommended"] = r.choice() ? py::object(py::str(swayless::to_string(r.choice()->kind))) : py::none();
        out["meets"] = r.choice() != nullptr && r.choice()->meets;
        out["shaper"] = r.choice() ? py::cast(r.choice()->shaper) : py::none();
        out["interval"] = py::make_tuple(r.w_lo, r.w_hi, r.zeta_lo, r.zeta_hi);
        return out;
      },
      py::arg("wn"), py::arg("wn_std"), py::arg("zeta") = 0.0, py::arg("zeta_std") = 0.0, py::arg("K") = 0.25,
      py::arg("v_tol") = 0.005, py::arg("k") = 1.96, R"doc(
Score every design of the family in the real-time frame (first step K) against an
estimate's interval, wn +- k wn_std and zeta +- k zeta_std, and choose one.

Parameters
----------
wn, wn_std : float
    The estimate of the natural frequency and its standard deviation, rad/s.
zeta, zeta_std : float, default 0
    The estimate of the damping ratio and its standard deviation.
K : float, default 0.25
    The first step of the move, in (0, 1].
v_tol : float, default 0.005
    The residual vibration a design must hold over the interval, in (0, 0.5)
    (0.5 %: a 99.5 % reduction); the EI family is designed with humps at v_tol.
k : float, default 1.96
    The interval's half-width in standard deviations (1.96: 95 % of a calibrated std).

Returns
-------
dict
    'table': a row per design (design, status, impulses, duration in s,
    worst_residual over the interval, meets = worst_residual <= v_tol, v_tol);
    'recommended': the shortest design that meets v_tol, else the most robust
    feasible one ('meets' False: no design holds v_tol); 'shaper': its
    ImpulseShaper; 'interval': (w_lo, w_hi, zeta_lo, zeta_hi).

Raises
------
ValueError
    Naming a bad value (wn <= 0, a negative or non-finite std, zeta outside [0, 1),
    K outside (0, 1], v_tol outside (0, 0.5), k < 0).)doc");
}

}  // namespace swayless_py
