// Bindings of design/profile.hpp: Profile, pulse() and staircase().

#include <string>
#include <vector>

#include "common.hpp"

namespace swayless_py {
namespace {

using Profile = swayless::Profile<double>;

}  // namespace

void bind_profile(py::module_& m) {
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
      .def_property_readonly("distance", &Profile::distance, "total displacement, integral of v");
  def_function_of_time(profile, "velocity", &Profile::velocity, "The velocity v(t).", "v");
  def_function_of_time(profile, "position", &Profile::position,
                       "The position x(t) = integral of v from 0 to t (piecewise linear).", "x");
  profile.def("__len__", [](const Profile& p) { return p.switch_times().size(); })
      .def("__repr__", [](const Profile& p) {
        return "Profile(switch_times=" + list_repr(p.switch_times()) + ", velocities=" + list_repr(p.velocities()) +
               ")";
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
}

}  // namespace swayless_py
