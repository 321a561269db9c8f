// Bindings of design/stepper_schedule.hpp: StepSegment and to_step_segments().

#include <string>

#include "common.hpp"

namespace swayless_py {
namespace {

using Profile = swayless::Profile<double>;
using RampedProfile = swayless::RampedProfile<double>;
using Segment = swayless::StepSegment;

}  // namespace

void bind_stepper_schedule(py::module_& m) {
  py::class_<Segment> segment(m, "StepSegment", R"doc(
One segment of a stepper schedule (to_step_segments()). A value object: compares
equal by value, pickles, to_dict().)doc");
  const auto segment_fields =
      std::make_tuple(member("start", &Segment::start, "s"), member("duration", &Segment::duration, "s"),
                      member("steps", &Segment::steps, "signed step count of the segment"),
                      member("rate", &Segment::rate, "steps / s (signed)"));
  picklable_value_object(segment, segment_fields);
  segment.def("__repr__", [](const Segment& s) {
    return "StepSegment(start=" + fmt(s.start) + ", duration=" + fmt(s.duration) +
           ", steps=" + std::to_string(s.steps) + ", rate=" + fmt(s.rate) + ")";
  });

  m.def(
      "to_step_segments",
      [](const py::object& profile, double steps_per_rev, double distance_per_rev, double max_rate_change,
         double min_duration, double max_duration) {
        swayless::StepperGeometry g;
        g.steps_per_rev = steps_per_rev;
        g.distance_per_rev = distance_per_rev;
        if (py::isinstance<RampedProfile>(profile)) {
          swayless::RampSegmentation o;
          o.max_rate_change = max_rate_change;
          o.min_duration = min_duration;
          o.max_duration = max_duration;
          return swayless::to_step_segments(profile.cast<const RampedProfile&>(), g, o);
        }
        if (py::isinstance<Profile>(profile)) return swayless::to_step_segments(profile.cast<const Profile&>(), g);
        throw py::type_error("to_step_segments: profile must be a Profile or a RampedProfile, got " +
                             py::str(py::type::of(profile).attr("__name__")).cast<std::string>());
      },
      py::arg("profile"), py::arg("steps_per_rev") = swayless::StepperGeometry{}.steps_per_rev,
      py::arg("distance_per_rev") = swayless::StepperGeometry{}.distance_per_rev, py::kw_only(),
      py::arg("max_rate_change") = swayless::RampSegmentation{}.max_rate_change,
      py::arg("min_duration") = swayless::RampSegmentation{}.min_duration,
      py::arg("max_duration") = swayless::RampSegmentation{}.max_duration, R"doc(
Convert a profile to per-segment stepper step counts and rates. Steps are
assigned by rounding the cumulative position at each segment end, so none is
lost: the total is round(distance * steps_per_unit) and every end is within
half a step of the exact profile.

A Profile gives one segment per level. A RampedProfile gives one segment per
level and cuts every ramp into equal segments, as many as needed for the exact
step rate to change by at most max_rate_change within one and for none to last
longer than max_duration, but none shorter than min_duration (breakpoints
closer than that are merged). A segment's rate is then within
max_rate_change / 2 + 1 / duration of the exact ramp at every instant of it.

Parameters
----------
profile : Profile or RampedProfile
    The velocity profile.
steps_per_rev : float, default 400
    Motor steps per revolution (the paper's rig: 400).
distance_per_rev : float, default 40
    Travel per revolution, length units (the paper's rig: 40 mm).
max_rate_change : float, default 300
    RampedProfile only: largest change of the exact step rate within one
    segment, steps/s (> 0). Keyword-only.
min_duration : float, default 0.001
    RampedProfile only: shortest segment, s (> 0). Keyword-only.
max_duration : float, default 0.05
    RampedProfile only: longest segment of a ramp, s (> 0, may be inf). The
    constant-rate segments leave a swing growing as wn * max_duration^2 * step
    / 12 per ramp (about one 0.1 mm step on the paper's rig at the default).
    Keyword-only.

Returns
-------
list of StepSegment
    The segments, in order from t = 0.

Raises
------
ValueError
    On a non-positive geometry or option, a profile too long for the step
    counter, or more than 1e7 segments.
TypeError
    If profile is neither a Profile nor a RampedProfile.)doc");
}

}  // namespace swayless_py
