// Bindings of sim/analysis.hpp: the residual swing after a move
// (residual_amplitude()) and the sensitivity curve of a filter
// (residual_vibration_curve()).

#include <string>

#include "common.hpp"

namespace swayless_py {
namespace {

using Linear = swayless::LinearModePlant<double>;
using Pendulum = swayless::PendulumPlant<double>;
using Profile = swayless::Profile<double>;

/// swayless::residual_amplitude, interruptible along the profile (see
/// advance_along_interruptibly); the same result.
template <typename Plant>
double residual_amplitude_of(Plant plant, const Profile& profile, double observe, double dt) {
  swayless::observe_steps(observe, dt, plant.wn());  // throws before the plant moves
  py::gil_scoped_release release;
  advance_along_interruptibly(plant, profile.duration(), profile.switch_times(),
                              [&](double t) { return profile.velocity(t); });
  return swayless::observe_residual(plant, observe, dt);
}

}  // namespace

void bind_analysis(py::module_& m) {
  m.def(
      "residual_amplitude",
      [](const py::object& plant, const Profile& profile, double observe, double dt) {
        if (py::isinstance<Linear>(plant)) return residual_amplitude_of(plant.cast<Linear>(), profile, observe, dt);
        if (py::isinstance<Pendulum>(plant)) return residual_amplitude_of(plant.cast<Pendulum>(), profile, observe, dt);
        throw py::type_error("plant must be a LinearModePlant or a PendulumPlant, got " +
                             py::str(py::type::of(plant)).cast<std::string>());
      },
      py::arg("plant"), py::arg("profile"), py::arg("observe") = 0.0, py::arg("dt") = 5e-4, R"doc(
Swing left after a move: runs a copy of `plant` (its current state; normally at
rest) through `profile` with exact switch times, then, with the trolley stopped,
samples x - x_i every dt for `observe` seconds and returns the largest swing.
The plant passed in is not modified. Runs with the GIL released; a long profile
on a PendulumPlant can be interrupted (Ctrl-C).

Parameters
----------
plant : LinearModePlant or PendulumPlant
    The plant (copied).
profile : Profile
    The move.
observe : float, default 0
    Observation time after the move, s; 0: two periods, 4 pi / wn.
dt : float, default 5e-4
    Observation step, s, > 0.

Returns
-------
float
    max |x - x_i| while observing.

Raises
------
ValueError
    Before simulating, if observe is negative or not finite, dt <= 0, or the
    observation would take more than 1e7 steps of dt.
TypeError
    If plant is not a plant object.)doc");

  m.def(
      "residual_vibration_curve",
      [](const swayless::TimeDelayFilter<double>& f, const ArrayLike& w, double zeta) {
        return to_numpy<double>(swayless::residual_vibration_curve(f, vector_of(w, "w"), zeta));
      },
      py::arg("filter"), py::arg("w"), py::arg("zeta") = 0.0, R"doc(
The sensitivity curve V(w, zeta) of a filter over frequencies w; see
TimeDelayFilter.residual_vibration.

Parameters
----------
filter : TimeDelayFilter
    The filter.
w : array_like
    1-D array of angular frequencies, rad/s.
zeta : float, default 0
    Damping ratio of the mode.

Returns
-------
numpy.ndarray
    float64 array V(w[i], zeta).

Raises
------
ValueError
    If w is not 1-D.
TypeError
    If filter is not a TimeDelayFilter or w is not numeric.)doc");
}

}  // namespace swayless_py
