// Bindings of design/ramped_profile.hpp: RampedProfile.

#include <optional>
#include <string>

#include "common.hpp"

namespace swayless_py {
namespace {

using Profile = swayless::Profile<double>;
using RampedProfile = swayless::RampedProfile<double>;

}  // namespace

void bind_ramped_profile(py::module_& m) {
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
          "numpy array: the velocity at each breakpoint");
  def_function_of_time(ramped, "velocity", &RampedProfile::velocity,
                       "The velocity v(t): exact, piecewise linear, continuous.", "v");
  def_function_of_time(ramped, "acceleration", &RampedProfile::acceleration,
                       "The acceleration (v(t) - v(t - ramp_time)) / ramp_time: piecewise constant, the\n"
                       "right limit at breakpoints.",
                       "a");
  def_function_of_time(ramped, "position", &RampedProfile::position,
                       "The position x(t) = integral of v from 0 to t: exact, piecewise quadratic;\n"
                       "exactly distance from duration on.",
                       "x");
  ramped.def("__repr__", [](const RampedProfile& p) {
    return "RampedProfile(steps=Profile(switch_times=" + list_repr(p.steps().switch_times()) +
           ", velocities=" + list_repr(p.steps().velocities()) + "), ramp_time=" + fmt(p.ramp_time()) + ")";
  });
}

}  // namespace swayless_py
