// Bindings of sim/plant.hpp: LinearModePlant, PendulumPlant and the Trajectory
// that Plant.follow() returns.

#include <cmath>
#include <string>

#include "common.hpp"

namespace swayless_py {
namespace {

using Linear = swayless::LinearModePlant<double>;
using Pendulum = swayless::PendulumPlant<double>;
using Profile = swayless::Profile<double>;

/// Sampled states of a plant along a profile (Plant.follow()).
struct Trajectory {
  py::object t, payload, payload_velocity, trolley, relative, angle, angular_velocity;
};

template <typename Plant>
Trajectory follow(Plant& plant, const Profile& profile, const ArrayLike& t_obj) {
  DoubleArray t = vector_arg(t_obj.obj, "t");
  const py::ssize_t n = t.shape(0);
  const double* pt = t.data();
  // The library's advance_along() is noexcept and does not check the times.
  for (py::ssize_t i = 0; i < n; ++i) {
    if (!std::isfinite(pt[i])) throw py::value_error("t[" + std::to_string(i) + "] is not finite");
    if (i == 0 && pt[0] < plant.time())
      throw py::value_error("t[0] = " + fmt(pt[0]) + " is before the plant's time " + fmt(plant.time()));
    if (i > 0 && pt[i] < pt[i - 1])
      throw py::value_error("t must be non-decreasing; t[" + std::to_string(i) + "] = " + fmt(pt[i]) + " < t[" +
                            std::to_string(i - 1) + "]");
  }
  py::array_t<double> xp(n), vp(n), xt(n), xr(n), th(n), om(n);
  double *pxp = xp.mutable_data(), *pvp = vp.mutable_data(), *pxt = xt.mutable_data(), *pxr = xr.mutable_data(),
         *pth = th.mutable_data(), *pom = om.mutable_data();
  {
    py::gil_scoped_release release;
    for (py::ssize_t i = 0; i < n; ++i) {
      advance_along_interruptibly(plant, pt[i], profile.switch_times(), [&](double s) { return profile.velocity(s); });
      pxp[i] = plant.payload_position();
      pvp[i] = plant.payload_velocity();
      pxt[i] = plant.trolley_position();
      pxr[i] = plant.relative_position();
      if constexpr (is_pendulum<Plant>()) {
        pth[i] = plant.angle();
        pom[i] = plant.angular_velocity();
      }
    }
  }
  Trajectory r{t, xp, vp, xt, xr, py::none(), py::none()};
  if constexpr (is_pendulum<Plant>()) {
    r.angle = th;
    r.angular_velocity = om;
  }
  return r;
}

const char* follow_doc = R"doc(
Advance the plant (in place) from its current time through the sample times t
under the velocity profile (profile time = plant time), switching exactly at the
profile's switch times. A long call on a PendulumPlant can be interrupted (Ctrl-C).

Parameters
----------
profile : Profile
    The trolley velocity profile.
t : array_like
    1-D, finite, non-decreasing sample times with t[0] >= plant.time, s.

Returns
-------
Trajectory
    The state at every t: payload, payload_velocity, trolley, relative
    (= payload - trolley) and, for a PendulumPlant, angle and angular_velocity.

Raises
------
ValueError
    If t is not 1-D, not finite, decreasing, or starts before plant.time.)doc";

const char* advance_doc = R"doc(
Hold the trolley velocity v for dt seconds (dt <= 0 does nothing). A long dt
on a PendulumPlant can be interrupted (Ctrl-C).

Parameters
----------
dt : float
    Duration, s.
v : float
    Trolley velocity.

Raises
------
ValueError
    If dt is infinite.)doc";

template <typename Plant, typename Class>
void plant_common(Class& c) {
  c.def(
       "advance",
       [](Plant& p, double dt, double v) {
         // The library's advance() is noexcept; an infinite dt would never return.
         if (std::isinf(dt)) throw py::value_error("advance: dt must be finite, got " + fmt(dt));
         if constexpr (is_pendulum<Plant>()) {
           // a long dt in pendulum_chunk pieces, with a signal check after each
           py::gil_scoped_release release;
           const double chunks = std::ceil(dt / pendulum_chunk);
           for (double i = 1; i < chunks; ++i) {
             p.advance(pendulum_chunk, v);
             dt -= pendulum_chunk;
             check_signals();
           }
           p.advance(dt, v);
         } else {
           p.advance(dt, v);
         }
       },
       py::arg("dt"), py::arg("v"), advance_doc)
      .def("follow", &follow<Plant>, py::arg("profile"), py::arg("t"), follow_doc)
      .def_property_readonly("time", &Plant::time, "simulated time, s")
      .def_property_readonly("payload_position", &Plant::payload_position, "absolute payload position x")
      .def_property_readonly("payload_velocity", &Plant::payload_velocity, "absolute payload velocity x'")
      .def_property_readonly("trolley_position", &Plant::trolley_position, "trolley position x_i")
      .def_property_readonly("relative_position", &Plant::relative_position,
                             "payload relative to the trolley, x - x_i (what a trolley camera sees)")
      .def_property_readonly("wn", &Plant::wn, "the true natural frequency, rad/s")
      .def_property_readonly("zeta", &Plant::zeta, "the true damping ratio")
      .def(
          "copy", [](const Plant& p) { return Plant(p); }, "An independent copy (same state).")
      .def("__copy__", [](const Plant& p) { return Plant(p); })
      .def(
          "__deepcopy__", [](const Plant& p, const py::dict&) { return Plant(p); }, py::arg("memo"));
}

}  // namespace

void bind_plant(py::module_& m) {
  py::class_<Trajectory> trajectory(m, "Trajectory", R"doc(
Plant states sampled by Plant.follow() (numpy arrays). A value object: compares
equal by value, pickles, to_dict().)doc");
  const auto trajectory_fields =
      std::make_tuple(member("t", &Trajectory::t, "sample times, s"),
                      member("payload", &Trajectory::payload, "absolute payload position x"),
                      member("payload_velocity", &Trajectory::payload_velocity, "absolute payload velocity"),
                      member("trolley", &Trajectory::trolley, "trolley position x_i"),
                      member("relative", &Trajectory::relative, "x - x_i"),
                      member("angle", &Trajectory::angle, "pendulum angle theta, rad (None for a LinearModePlant)"),
                      member("angular_velocity", &Trajectory::angular_velocity,
                             "pendulum angular velocity, rad/s (None for a LinearModePlant)"));
  picklable_value_object(trajectory, trajectory_fields);
  trajectory.def("__len__", [](const Trajectory& r) { return py::len(r.t); }).def("__repr__", [](const Trajectory& r) {
    return samples_repr("Trajectory", r.t);
  });

  py::class_<Linear> linear(m, "LinearModePlant", R"doc(
The paper's crane model, eqs. 15-16:  x'' + 2 zeta wn x' + wn^2 x = wn^2 x_i,  x_i' = v,
x the payload's absolute position, x_i the trolley's, v the commanded trolley
velocity. Integrated exactly for piecewise-constant v (only rounding error).
Starts at rest at the origin.

Parameters
----------
wn : float
    Natural frequency, rad/s, > 0.
zeta : float
    Damping ratio, in [0, 1).

Raises
------
ValueError
    Unless wn > 0 and 0 <= zeta < 1.

The properties natural_frequency and damping_ratio are deprecated (one release,
DeprecationWarning): use wn and zeta.)doc");
  linear.def(py::init<double, double>(), py::arg("wn"), py::arg("zeta"));
  plant_common<Linear>(linear);
  linear.def("__repr__", [](const Linear& p) {
    return "LinearModePlant(wn=" + fmt(p.wn()) + ", zeta=" + fmt(p.zeta()) + ", time=" + fmt(p.time()) + ")";
  });

  py::class_<Pendulum> pendulum(m, "PendulumPlant", R"doc(
A nonlinear pendulum of length L = g / wn^2 hanging from the trolley, its bob
damped by viscous drag on its absolute velocity:
  theta'' = -(g/L) sin(theta) - (a/L) cos(theta) - 2 zeta wn (theta' + v cos(theta) / L),
  x = x_i + L sin(theta);  small-angle limit = eq. 15. RK4 on sub-steps <= max_step.

Parameters
----------
wn : float
    Small-angle natural frequency sqrt(g/L), rad/s, > 0.
zeta : float
    Damping ratio, in [0, 1).
gravity : float, default 9806.65
    g in the length unit per s^2 (mm/s^2 by default), > 0.
max_step : float, default 1e-3
    Longest RK4 sub-step, s, > 0.

Raises
------
ValueError
    On wn <= 0, zeta outside [0, 1), gravity <= 0 or max_step <= 0.

The properties natural_frequency and damping_ratio are deprecated (one release,
DeprecationWarning): use wn and zeta.)doc");
  pendulum.def(py::init<double, double, double, double>(), py::arg("wn"), py::arg("zeta"), py::arg("gravity") = 9806.65,
               py::arg("max_step") = 1e-3);
  plant_common<Pendulum>(pendulum);
  pendulum.def_property_readonly("angle", &Pendulum::angle, "theta, rad")
      .def_property_readonly("angular_velocity", &Pendulum::angular_velocity, "theta', rad/s")
      .def_property_readonly("length", &Pendulum::length, "L = g / wn^2")
      .def("__repr__", [](const Pendulum& p) {
        return "PendulumPlant(wn=" + fmt(p.wn()) + ", zeta=" + fmt(p.zeta()) + ", length=" + fmt(p.length()) +
               ", time=" + fmt(p.time()) + ")";
      });
}

}  // namespace swayless_py
