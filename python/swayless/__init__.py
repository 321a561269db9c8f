"""swayless: real-time identification and reference shaping of suspended payloads.

Python bindings (pybind11, numpy in and out) of the header-only C++ library.
Equation numbers in the docstrings are those of the paper the library
implements (docs/math.md; the headers and the data flow: docs/architecture.md):
eqs. 2, 6, 8 for the time-delay filter, eqs. 11-14 and 19-21 for the algebraic
estimator, Algorithm 1 for the shaper.

Quick start::

    import math
    import numpy as np
    import swayless

    tdf = swayless.design_tdf(2 * math.pi, 0.1, 0.25)            # eqs. 2, 6, 8
    prof = swayless.staircase(tdf, distance=600, v_max=240)        # TDF * pulse
    r = swayless.simulate_maneuver("linear", 2 * math.pi, 0.1, sample_rate=100)
    r.lock.estimate.wn, r.residual_amplitude
    r.lock.used, r.lock.refined.wn_std                            # lock-time fit at the CRLB

    t = np.arange(181) / 300.0                                    # 0.6 s at 300 Hz
    x, _, _ = swayless.velocity_step_response(t, 4.273, 0.01, magnitude=60.0)
    est = swayless.RefinedEstimator(magnitude=60.0)               # refined_estimator.hpp
    est.feed(t, x + np.random.default_rng(1).normal(0, 1, t.size))  # whole arrays, one C++ call
    e = est.refine()                                              # e.wn, e.wn_std, e.zeta, ...

Every result object (TimeDelayFilter, Profile, ModeEstimate, RefinedEstimate,
LockInfo, ManeuverResult, ...) compares by value, pickles and has to_dict().
Keywords renamed for one name per concept (known_damping, magnitude,
sample_rate, capacity, condition, wn / zeta of a plant) still accept their old
spelling for one release, with a DeprecationWarning naming the new one.

See docs/python.md for the full tour.
"""

import ast as _ast
import functools as _functools
import inspect as _inspect
import warnings as _warnings

from . import _swayless

# ---- one name per concept: the old spellings, kept for one release ------------------

#: Renamed keyword arguments: callable -> {old keyword: new keyword}.
_RENAMED_KEYWORDS = {
    "Shaper": {"zeta": "known_damping", "max_samples": "capacity"},
    "AlgebraicEstimator": {"zeta": "known_damping"},
    "RefinedEstimator": {"zeta": "known_damping"},
    "simulate_maneuver": {"zeta_known": "known_damping", "rate": "sample_rate", "max_samples": "capacity"},
    "velocity_step_response": {"V": "magnitude"},
    "cramer_rao_bound": {"V": "magnitude"},
}

#: Renamed attributes (properties and methods): class -> {old name: new name}.
_RENAMED_ATTRIBUTES = {
    "Shaper": {"zeta": "known_damping", "max_samples": "capacity"},
    "ModeEstimate": {"cond": "condition"},
    "EstimatorRun": {"cond": "condition"},
    "ManeuverTrace": {"cond": "condition"},
    "LinearModePlant": {"natural_frequency": "wn", "damping_ratio": "zeta"},
    "PendulumPlant": {"natural_frequency": "wn", "damping_ratio": "zeta"},
    "CramerRaoBound": {"as_dict": "to_dict"},
}

#: Per-sample methods of a Python control or simulation loop: called directly
#: (no Python-level wrapper, which would double their cost of ~0.3 us).
_PER_SAMPLE_METHODS = frozenset({"update", "advance"})


class _Text:
    """An annotation or default shown as written (help() prints it unquoted)."""

    def __init__(self, text):
        self.text = text

    def __repr__(self):
        return self.text


def _pybind11_signature(func, drop_self=False):
    """The signature pybind11 wrote as the first line of func's docstring
    ("name(a: float, *, b: int = 1) -> T"), as an inspect.Signature; None if
    the line cannot be read (an overloaded function, a default without a
    Python spelling)."""
    first = (func.__doc__ or "").lstrip().split("\n", 1)[0]
    if "(" not in first:
        return None
    source = "def _f" + first[first.index("(") :] + ": pass"
    try:
        tree = _ast.parse(source)
    except SyntaxError:
        return None
    fn = tree.body[0]
    a = fn.args
    P = _inspect.Parameter

    def text(node):
        return _Text(_ast.get_source_segment(source, node))

    def value(node):
        try:
            return _ast.literal_eval(node)
        except ValueError:
            return text(node)

    def param(arg, kind, default=None):
        return P(
            arg.arg,
            kind,
            default=P.empty if default is None else value(default),
            annotation=P.empty if arg.annotation is None else text(arg.annotation),
        )

    positional = a.posonlyargs + a.args
    defaults = [None] * (len(positional) - len(a.defaults)) + list(a.defaults)
    params = [
        param(arg, P.POSITIONAL_ONLY if i < len(a.posonlyargs) else P.POSITIONAL_OR_KEYWORD, d)
        for i, (arg, d) in enumerate(zip(positional, defaults))
    ]
    if a.vararg:
        params.append(param(a.vararg, P.VAR_POSITIONAL))
    params += [param(arg, P.KEYWORD_ONLY, d) for arg, d in zip(a.kwonlyargs, a.kw_defaults)]
    if a.kwarg:
        params.append(param(a.kwarg, P.VAR_KEYWORD))
    if drop_self and params and params[0].name == "self":
        params = params[1:]
    returns = _inspect.Signature.empty if fn.returns is None else text(fn.returns)
    return _inspect.Signature(params, return_annotation=returns)


def _checking_keywords(func, qualname, renamed, is_method):
    """func with Python's handling of keywords: an unknown keyword raises
    ``TypeError: qualname() got an unexpected keyword argument 'xyz'`` (pybind11
    would raise "incompatible function arguments"), and a renamed one is
    accepted with a DeprecationWarning naming the new keyword."""
    sig = _pybind11_signature(func)
    if sig is None:
        return func
    P = _inspect.Parameter
    accepted = frozenset(p.name for p in sig.parameters.values() if p.kind in (P.POSITIONAL_OR_KEYWORD, P.KEYWORD_ONLY))
    if is_method:
        accepted -= {"self"}
    any_keyword = any(p.kind == P.VAR_KEYWORD for p in sig.parameters.values())

    @_functools.wraps(func)
    def call(*args, **kwargs):
        if kwargs:
            for old, new in renamed.items():
                if old in kwargs:
                    if new in kwargs:
                        raise TypeError(f"{qualname}() got both {new}= and its deprecated spelling {old}=")
                    _warnings.warn(f"{old}= is deprecated, use {new}=", DeprecationWarning, stacklevel=2)
                    kwargs[new] = kwargs.pop(old)
            if not any_keyword:
                for k in kwargs:
                    if k not in accepted:
                        raise TypeError(f"{qualname}() got an unexpected keyword argument '{k}'")
        return func(*args, **kwargs)

    call.__signature__ = sig
    return call


def _deprecated_attribute(cls, old, new):
    """cls.old as a deprecated alias of cls.new (a property or a method)."""
    message = f"{cls.__name__}.{old} is deprecated, use {cls.__name__}.{new}"
    doc = f"Deprecated alias of {new} (one release; DeprecationWarning)."
    if isinstance(vars(cls)[new], property):

        def get(self):
            _warnings.warn(message, DeprecationWarning, stacklevel=2)
            return getattr(self, new)

        setattr(cls, old, property(get, doc=doc))
    else:

        def method(self, *args, **kwargs):
            _warnings.warn(message + "()", DeprecationWarning, stacklevel=2)
            return getattr(self, new)(*args, **kwargs)

        method.__name__ = old
        method.__qualname__ = f"{cls.__name__}.{old}"
        method.__doc__ = doc
        setattr(cls, old, method)


def _install():
    """Puts the keyword handling on every public function, constructor and
    method of the extension (in place, so swayless._swayless agrees; once)."""
    if getattr(_swayless, "_keywords_checked", False):
        return
    _swayless._keywords_checked = True
    for name in dir(_swayless):
        if name.startswith("_"):
            continue
        obj = getattr(_swayless, name)
        renamed = _RENAMED_KEYWORDS.get(name, {})
        if isinstance(obj, type):
            if hasattr(obj, "__members__"):  # an enum
                continue
            init = vars(obj).get("__init__")
            constructor = _pybind11_signature(init, drop_self=True) if init is not None else None
            if constructor is not None:  # a pybind11 constructor (not a slot wrapper)
                obj.__init__ = _checking_keywords(init, name, renamed, is_method=True)
                obj.__signature__ = constructor  # inspect.signature(cls): without self
            for attr, member in list(vars(obj).items()):
                if attr.startswith("_") or attr in _PER_SAMPLE_METHODS or not callable(member):
                    continue
                if isinstance(member, (property, type)):
                    continue
                setattr(obj, attr, _checking_keywords(member, f"{name}.{attr}", {}, is_method=True))
            for old, new in _RENAMED_ATTRIBUTES.get(name, {}).items():
                _deprecated_attribute(obj, old, new)
        elif callable(obj):
            setattr(_swayless, name, _checking_keywords(obj, name, renamed, is_method=False))


_install()

from ._swayless import (  # noqa: E402, F401  (re-exported API)
    AlgebraicEstimator,
    CramerRaoBound,
    DesignStatus,
    EstimateStatus,
    EstimatorRun,
    IdentifyResult,
    ImpulseShaper,
    IteratedIntegrals,
    LateLockPolicy,
    LinearModePlant,
    LockInfo,
    ManeuverResult,
    ManeuverTrace,
    ModeEstimate,
    PendulumPlant,
    Profile,
    RampedProfile,
    RefinedEstimate,
    RefinedEstimator,
    SampleStatus,
    Shaper,
    ShaperDesignStatus,
    ShaperFault,
    ShaperKind,
    ShaperPhase,
    Spectrum,
    StepInput,
    StepSegment,
    TimeDelayFilter,
    Trajectory,
    TrapezoidCascade,
    __version__,
    amplitude_spectrum,
    cramer_rao_bound,
    design_shaper,
    design_tdf,
    identify,
    identify_cramer_rao_bound,
    max_first_step_gain,
    pulse,
    real_time_shaper,
    recommend_shaper,
    residual_amplitude,
    residual_vibration,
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
    "IdentifyResult",
    "ImpulseShaper",
    "IteratedIntegrals",
    "LateLockPolicy",
    "LinearModePlant",
    "LockInfo",
    "ManeuverResult",
    "ManeuverTrace",
    "ModeEstimate",
    "PendulumPlant",
    "Profile",
    "RampedProfile",
    "RefinedEstimate",
    "RefinedEstimator",
    "SampleStatus",
    "Shaper",
    "ShaperDesignStatus",
    "ShaperFault",
    "ShaperKind",
    "ShaperPhase",
    "Spectrum",
    "StepInput",
    "StepSegment",
    "TimeDelayFilter",
    "Trajectory",
    "TrapezoidCascade",
    "__version__",
    "amplitude_spectrum",
    "cramer_rao_bound",
    "design_shaper",
    "design_tdf",
    "identify",
    "identify_cramer_rao_bound",
    "max_first_step_gain",
    "pulse",
    "real_time_shaper",
    "recommend_shaper",
    "residual_amplitude",
    "residual_vibration",
    "residual_vibration_curve",
    "simulate_maneuver",
    "staircase",
    "to_step_segments",
    "try_design_tdf",
    "velocity_step_response",
]
