"""swayless: real-time identification and reference shaping of suspended payloads.

Python bindings (pybind11, numpy in and out) of the header-only C++ library.
Equation numbers in the docstrings are those of the paper the library
implements (docs/, DESIGN notes): eqs. 2, 6, 8 for the time-delay filter,
eqs. 11-14 and 19-21 for the algebraic estimator, Algorithm 1 for the shaper.

Quick start::

    import math, swayless
    tdf = swayless.design_tdf(2 * math.pi, 0.1, 0.25)       # eqs. 2, 6, 8
    prof = swayless.staircase(tdf, distance=600, v_max=240)   # TDF * pulse
    r = swayless.simulate_maneuver("linear", 2 * math.pi, 0.1, rate=100)
    r.lock.estimate.wn, r.residual_amplitude
    r.lock.used, r.lock.refined.wn_std                       # lock-time fit at the CRLB

    est = swayless.RefinedEstimator(magnitude=60.0)          # refined_estimator.hpp
    est.feed(t, x)                                           # whole arrays, one C++ call
    e = est.refine()                                         # e.wn, e.wn_std, e.zeta, ...

See docs/python.md for the full tour.
"""

from ._swayless import (  # noqa: F401  (re-exported API)
    AlgebraicEstimator,
    CramerRaoBound,
    DesignStatus,
    EstimateStatus,
    EstimatorRun,
    IteratedIntegrals,
    LateLockPolicy,
    LinearModePlant,
    LockInfo,
    ManeuverResult,
    ManeuverTrace,
    ModeEstimate,
    PendulumPlant,
    Profile,
    RefinedEstimate,
    RefinedEstimator,
    SampleStatus,
    Shaper,
    ShaperFault,
    ShaperPhase,
    StepInput,
    StepSegment,
    TimeDelayFilter,
    Trajectory,
    TrapezoidCascade,
    __version__,
    amplitude_spectrum,
    cramer_rao_bound,
    design_tdf,
    max_first_step_gain,
    pulse,
    residual_amplitude,
    residual_vibration_curve,
    simulate_maneuver,
    staircase,
    to_step_segments,
    try_design_tdf,
    velocity_step_response,
)

__all__ = [
    "AlgebraicEstimator",
    "CramerRaoBound",
    "DesignStatus",
    "EstimateStatus",
    "EstimatorRun",
    "IteratedIntegrals",
    "LateLockPolicy",
    "LinearModePlant",
    "LockInfo",
    "ManeuverResult",
    "ManeuverTrace",
    "ModeEstimate",
    "PendulumPlant",
    "Profile",
    "RefinedEstimate",
    "RefinedEstimator",
    "SampleStatus",
    "Shaper",
    "ShaperFault",
    "ShaperPhase",
    "StepInput",
    "StepSegment",
    "TimeDelayFilter",
    "Trajectory",
    "TrapezoidCascade",
    "__version__",
    "amplitude_spectrum",
    "cramer_rao_bound",
    "design_tdf",
    "max_first_step_gain",
    "pulse",
    "residual_amplitude",
    "residual_vibration_curve",
    "simulate_maneuver",
    "staircase",
    "to_step_segments",
    "try_design_tdf",
    "velocity_step_response",
]
