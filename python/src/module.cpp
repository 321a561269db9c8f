// The swayless Python extension module (_swayless). See docs/python.md.

#include "common.hpp"

PYBIND11_MODULE(_swayless, m) {
  m.doc() = R"doc(swayless: real-time identification and reference shaping of suspended payloads.

C++ core (header-only) bound with pybind11; numpy in and out. Equation numbers
refer to the paper "real-time time-delay filtering ... ArUco" (docs/).)doc";
  m.attr("__version__") = swayless::version;
  // A type is registered before a signature or a default argument names it.
  swayless_py::bind_integrals(m);
  swayless_py::bind_algebraic_estimator(m);
  swayless_py::bind_tdf(m);
  swayless_py::bind_profile(m);  // after bind_tdf: staircase() takes a TimeDelayFilter
  swayless_py::bind_robust_shapers(m);
  swayless_py::bind_ramped_profile(m);
  swayless_py::bind_stepper_schedule(m);
  swayless_py::bind_refined_estimator(m);  // before the shaper: LockInfo.refined is a RefinedEstimate
  swayless_py::bind_step_response(m);
  swayless_py::bind_cramer_rao(m);
  swayless_py::bind_shaper_config(m);
  swayless_py::bind_shaper_status(m);
  swayless_py::bind_lock_info(m);
  swayless_py::bind_real_time_shaper(m);
  swayless_py::bind_plant(m);
  swayless_py::bind_maneuver(m);  // after bind_lock_info: ManeuverResult.lock is a LockInfo
  swayless_py::bind_analysis(m);
  swayless_py::bind_spectrum(m);
  // After bind_cramer_rao: returns its CramerRaoBound. After bind_lock_info, as it
  // always was: LockInfo.identified's signature names the C++ IdentifyResult type.
  swayless_py::bind_identify(m);
}
