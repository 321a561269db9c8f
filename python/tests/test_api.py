"""The Python API's conventions: one name per concept (old names warn for one
release), Python's usual keyword errors, value semantics of the result objects
(repr, ==, pickle, to_dict) and numpy Generators for the simulation's noise."""
import copy
import functools
import inspect
import json
import math
import pickle

import numpy as np
import pytest

import swayless

T = np.arange(181) / 300.0  # 0.6 s at 300 Hz


def quick_maneuver(**kw):
    args = dict(plant="linear", wn=4.273, zeta=0.01, noise=1.0, seed=3, record=True)
    args.update(kw)
    return swayless.simulate_maneuver(**args)


# ---- defaults --------------------------------------------------------------------------


def test_default_window_is_0_35_to_0_6_everywhere():
    assert swayless.Shaper().window == (0.35, 0.6)
    r = swayless.simulate_maneuver("linear", 4.273, 0.01, record=False, preset="paper")
    assert r.lock.time == pytest.approx(0.6) and r.lock.reason == "window_end"  # the first sample at t >= 0.6 s
    for f in (swayless.Shaper, swayless.simulate_maneuver):
        assert inspect.signature(f).parameters["window"].default is None  # the window of lock_timing="window"
        assert inspect.signature(f).parameters["preset"].default == "default"


def test_the_default_preset_decides_when_to_lock_and_the_paper_preset_is_the_paper():
    d = swayless.simulate_maneuver("linear", 4.273, 0.01, noise=0.5, seed=2, record=False)
    assert d.lock.reason in ("precision", "first_switch") and d.lock.trials >= 3
    assert d.lock.elapsed == pytest.approx(d.lock.time - d.lock.step_time)
    assert d.lock.predicted_residual <= 4 * 0.001 and d.phase == swayless.ShaperPhase.finished
    p = swayless.simulate_maneuver("linear", 4.273, 0.01, noise=0.5, seed=2, record=False, preset="paper")
    assert p.lock.reason == "window_end" and p.lock.trials == 0 and not p.lock.driven_model
    sh, pp = swayless.Shaper(), swayless.Shaper(preset="paper")
    assert sh.late_lock == swayless.LateLockPolicy.reschedule and pp.late_lock == swayless.LateLockPolicy.postpone
    assert not sh.offset_known and pp.offset_known and sh.capacity == 1024 and pp.capacity == 4096
    # a window given is the paper's fixed window on the default model
    w = swayless.simulate_maneuver("linear", 4.273, 0.01, noise=0.5, seed=2, record=False, window=(0.35, 0.6))
    assert w.lock.reason == "window_end" and w.lock.time == pytest.approx(0.6)
    with pytest.raises(ValueError, match="preset"):
        swayless.Shaper(preset="bogus")


def test_listen_then_update_on_the_callers_clock():
    sh = swayless.Shaper(K=0.25, v_max=240, distance=600)
    origin = 1000.0
    for k in range(300):
        v, phase = sh.listen(origin + k / 300, 0.0)
        assert v == 0.0 and phase == swayless.ShaperPhase.listening
    assert sh.start_time == origin
    t = origin + 1.0 + np.arange(1, 900) / 300
    x = swayless.velocity_step_response(t - origin - 1.0, 4.273, 0.01, 60.0)[0]
    for ti, xi in zip(t, x):
        sh.update(ti, xi)
        if sh.phase != swayless.ShaperPhase.identifying:
            break
    info = sh.lock_info
    assert sh.phase == swayless.ShaperPhase.shaping and info.reason == "precision"
    assert info.step_time == pytest.approx(origin + 1.0 + 1 / 300) and sh.step_time == info.step_time
    assert info.listened == pytest.approx(1.0 + 1 / 300, abs=1e-9)
    assert sh.switch_times[0] > info.time > origin
    assert abs(info.estimate.wn / 4.273 - 1) < 1e-3


# ---- renamed keywords and attributes ------------------------------------------------------


RENAMED_KEYWORDS = [
    # (callable, positional args, old keyword, new keyword, value)
    (swayless.Shaper, (), "zeta", "known_damping", 0.01),
    (swayless.Shaper, (), "max_samples", "capacity", 512),
    (swayless.AlgebraicEstimator, ("velocity", 60.0), "zeta", "known_damping", 0.1),
    (swayless.RefinedEstimator, (60.0,), "zeta", "known_damping", 0.1),
    (swayless.simulate_maneuver, ("linear", 4.273, 0.0), "zeta_known", "known_damping", 0.0),
    (swayless.simulate_maneuver, ("linear", 4.273, 0.0), "rate", "sample_rate", 200.0),
    (swayless.simulate_maneuver, ("linear", 4.273, 0.0), "max_samples", "capacity", 5000),
    (swayless.velocity_step_response, (T, 4.273, 0.01), "V", "magnitude", 60.0),
    (swayless.cramer_rao_bound, (T, 4.273, 0.01), "V", "magnitude", 60.0),
]


def same(a, b):
    if isinstance(a, tuple):
        return all(np.array_equal(x, y) for x, y in zip(a, b))
    if isinstance(a, (swayless.Shaper, swayless.AlgebraicEstimator, swayless.RefinedEstimator)):
        return repr(a) == repr(b)  # their repr shows the configuration
    return a == b


@pytest.mark.parametrize("f, args, old, new, value", RENAMED_KEYWORDS, ids=lambda v: getattr(v, "__name__", None))
def test_old_keyword_warns_names_the_new_one_and_does_the_same(f, args, old, new, value):
    kwargs = {"sigma": 1.0} if f is swayless.cramer_rao_bound else {}
    with pytest.warns(DeprecationWarning, match=f"^{old}= is deprecated, use {new}=$") as record:
        a = f(*args, **{old: value}, **kwargs)
    assert record[0].filename == __file__  # points at the caller
    b = f(*args, **{new: value}, **kwargs)
    assert same(a, b)
    with pytest.raises(TypeError, match=f"both {new}= and its deprecated spelling {old}="):
        f(*args, **{old: value, new: value}, **kwargs)


def test_old_keywords_reach_the_configuration():
    with pytest.warns(DeprecationWarning):
        sh = swayless.Shaper(zeta=0.02, max_samples=600)
    assert sh.known_damping == 0.02 and sh.capacity == 600
    with pytest.warns(DeprecationWarning):
        assert swayless.RefinedEstimator(60.0, zeta=0.3).known_damping == 0.3


def renamed_attribute_cases():
    plant = swayless.LinearModePlant(4.273, 0.01)
    est = swayless.AlgebraicEstimator("velocity", 60.0)
    run = est.run(T, plant.follow(swayless.Profile([1e6], [60.0]), T).payload)
    r = quick_maneuver()
    crlb = swayless.cramer_rao_bound(T, 4.273, 0.01, 60.0, 1.0)
    return [
        (swayless.Shaper(known_damping=0.05), "zeta", "known_damping"),
        (swayless.Shaper(capacity=700), "max_samples", "capacity"),
        (est.estimate, "cond", "condition"),
        (run, "cond", "condition"),
        (r.trace, "cond", "condition"),
        (plant, "natural_frequency", "wn"),
        (plant, "damping_ratio", "zeta"),
        (swayless.PendulumPlant(3.0, 0.02), "natural_frequency", "wn"),
        (swayless.PendulumPlant(3.0, 0.02), "damping_ratio", "zeta"),
        (crlb, "as_dict", "to_dict"),
    ]


@pytest.mark.parametrize("case", range(10))
def test_old_attribute_warns_and_gives_the_new_one(case):
    obj, old, new = renamed_attribute_cases()[case]
    cls = type(obj).__name__
    with pytest.warns(DeprecationWarning, match=f"^{cls}.{old} is deprecated, use {cls}.{new}") as record:
        value = getattr(obj, old)
        if callable(value):
            value = value()
    assert record[0].filename == __file__
    expected = getattr(obj, new)
    expected = expected() if callable(expected) else expected
    if isinstance(value, np.ndarray):
        assert np.array_equal(value, expected, equal_nan=True)
    elif isinstance(value, dict):  # to_dict(): NaN entries
        assert json.dumps(value) == json.dumps(expected)
    else:
        assert value == expected


def test_plant_exposes_its_true_mode_as_wn_and_zeta():
    p = swayless.PendulumPlant(3.0, 0.02)
    assert p.wn == 3.0 and p.zeta == 0.02


# ---- unknown keywords ----------------------------------------------------------------------

TDF = swayless.design_tdf(4.273, 0.0, 0.25)
PROFILE = swayless.pulse(600, 240)

# Every public function and constructor, and every method with optional
# arguments, with arguments that make a valid call.
KEYWORD_CALLS = {
    "AlgebraicEstimator": (swayless.AlgebraicEstimator, ("velocity", 60.0)),
    "RefinedEstimator": (swayless.RefinedEstimator, (60.0,)),
    "Shaper": (swayless.Shaper, ()),
    "Profile": (swayless.Profile, ([1.0], [1.0])),
    "RampedProfile": (swayless.RampedProfile, (swayless.pulse(600, 240), 0.1)),
    "LinearModePlant": (swayless.LinearModePlant, (4.0, 0.0)),
    "PendulumPlant": (swayless.PendulumPlant, (4.0, 0.0)),
    "IteratedIntegrals": (swayless.IteratedIntegrals, ()),
    "TrapezoidCascade": (swayless.TrapezoidCascade, ()),
    "amplitude_spectrum": (swayless.amplitude_spectrum, ([0.0, 1.0, 0.0, -1.0], 4.0)),
    "cramer_rao_bound": (swayless.cramer_rao_bound, (T, 4.273, 0.01, 60.0, 1.0)),
    "design_tdf": (swayless.design_tdf, (4.0, 0.0, 0.25)),
    "design_shaper": (swayless.design_shaper, ("zvd", 4.0)),
    "real_time_shaper": (swayless.real_time_shaper, ("ei", 4.0)),
    "recommend_shaper": (swayless.recommend_shaper, (4.0, 0.04)),
    "residual_vibration": (swayless.residual_vibration, (swayless.design_shaper("zv", 4.0), [3.0, 4.0])),
    "identify": (swayless.identify, (T, swayless.velocity_step_response(T, 4.273, 0.01, 60.0)[0] - 60 * T, 60 * T)),
    "identify_cramer_rao_bound": (
        functools.partial(swayless.identify_cramer_rao_bound, wn=4.273, zeta=0.01, sigma=1.0),
        (T, 60 * T),
    ),
    "max_first_step_gain": (swayless.max_first_step_gain, (0.0,)),
    "pulse": (swayless.pulse, (600.0, 240.0)),
    "residual_amplitude": (swayless.residual_amplitude, (swayless.LinearModePlant(4.0, 0.0), PROFILE)),
    "residual_vibration_curve": (swayless.residual_vibration_curve, (TDF, [1.0, 2.0])),
    "simulate_maneuver": (swayless.simulate_maneuver, ("linear", 4.273, 0.0)),
    "staircase": (swayless.staircase, (TDF, 600.0, 240.0)),
    "to_step_segments": (swayless.to_step_segments, (PROFILE,)),
    "try_design_tdf": (swayless.try_design_tdf, (4.0, 0.0, 0.25)),
    "velocity_step_response": (swayless.velocity_step_response, (0.5, 4.0, 0.0, 60.0)),
    "RefinedEstimator.refine": (swayless.RefinedEstimator(60.0).refine, ()),
    "TimeDelayFilter.residual_vibration": (TDF.residual_vibration, (1.0,)),
}


@pytest.mark.parametrize("name", sorted(KEYWORD_CALLS))
def test_unknown_keyword_is_the_usual_type_error(name):
    f, args = KEYWORD_CALLS[name]
    f(*args)  # valid without it
    with pytest.raises(TypeError, match=rf"^{name}\(\) got an unexpected keyword argument 'xyz'$"):
        f(*args, xyz=1)


def test_every_public_callable_is_in_the_keyword_test():
    public = {n: getattr(swayless, n) for n in swayless.__all__}
    functions = {n for n, f in public.items() if callable(f) and not isinstance(f, type)}
    constructors = {n for n, c in public.items() if isinstance(c, type) and "__signature__" in vars(c)}
    assert functions | constructors <= set(KEYWORD_CALLS)
    assert "ModeEstimate" not in constructors  # results have no public constructor


def test_methods_with_arguments_check_keywords_but_per_sample_ones_stay_direct():
    sh = swayless.Shaper()
    with pytest.raises(TypeError, match=r"^Shaper.run\(\) got an unexpected keyword argument 'y'$"):
        sh.run(t=[0.0], x=[0.0], y=1)
    v, phase = sh.run(t=[0.0], x=[0.0])  # keywords by name still work
    assert v[0] == 60.0
    # update() is called per sample in control loops: pybind11's own TypeError, no Python wrapper
    assert type(vars(swayless.Shaper)["update"]).__name__ == "instancemethod"
    with pytest.raises(TypeError):
        sh.update(t=0.1, x=0.0, y=1)


def test_signatures_are_introspectable():
    sig = inspect.signature(swayless.Shaper)
    assert list(sig.parameters) == [
        "K", "v_max", "distance", "window", "known_damping", "late_lock", "max_extra_periods", "estimator",
        "offset_known", "capacity", "outlier_threshold", "max_relative_std", "sample_timeout",
        "max_consecutive_rejected", "identification_travel_limit", "drive_acceleration", "damping", "pre_roll",
        "initial_state", "scale_known", "sharp_first_ramp_up_to", "second_mode", "second_mode_share",
        "second_mode_decay", "command_latency",
        "lock_timing", "target_residual", "trial_spacing", "damping_fit", "latency", "latency_fit", "max_latency",
        "preset",
    ]
    assert all(p.kind == p.KEYWORD_ONLY for p in sig.parameters.values())
    sm = inspect.signature(swayless.simulate_maneuver).parameters
    assert set(sig.parameters) < set(sm)  # simulate_maneuver takes every Shaper keyword
    assert sm["capacity"].default is None and sm["seed"].default is None and sm["rng"].default is None
    assert list(inspect.signature(swayless.design_tdf).parameters) == ["wn", "zeta", "K", "extra_periods"]


def test_positional_arguments_are_unchanged():
    a = swayless.AlgebraicEstimator("velocity", 60.0, 0.1)  # the third is known_damping
    assert a.known_damping == 0.1
    b = swayless.RefinedEstimator(60.0, 0.2)
    assert b.known_damping == 0.2
    x1 = swayless.velocity_step_response(T, 4.273, 0.01, 60.0)
    x2 = swayless.velocity_step_response(T, 4.273, 0.01, magnitude=60.0)
    assert all(np.array_equal(p, q) for p, q in zip(x1, x2))


# ---- result objects: repr, ==, pickle, to_dict ------------------------------------------------


def results():
    """One of each result object, with the attributes to_dict() must give (from the docs)."""
    plant = swayless.PendulumPlant(4.273, 0.01)
    traj = plant.follow(swayless.Profile([1e6], [60.0]), T)
    r = quick_maneuver()
    est = swayless.RefinedEstimator(60.0)
    est.feed(T, traj.payload)
    run = swayless.AlgebraicEstimator("velocity", 60.0).run(T, traj.payload)
    estimate_fields = {"wn", "zeta", "condition", "time", "status"}
    refined_fields = {"wn", "zeta", "wn_std", "zeta_std", "wn_zeta_correlation", "offset", "offset_std", "noise_std",
                      "time", "samples", "outliers", "iterations", "damping_known", "status"}
    lock_fields = {"locked", "time", "estimate", "refined", "used", "damping_clamped", "used_fallback", "filter",
                   "extra_periods", "fault", "driven_model", "identified", "swing_estimated", "initial_swing",
                   "swing_cancelled", "residual_swing", "reason", "step_time", "elapsed", "listened", "trials",
                   "predicted_residual", "non_oscillatory"}
    trace_fields = {"t", "measured", "payload", "trolley", "command", "wn", "zeta", "condition", "status"}
    return {
        "TimeDelayFilter": (TDF, {"K", "A1", "A2", "T", "extra_periods", "wn", "zeta"}),
        "Profile": (swayless.staircase(TDF, 600, 240), {"switch_times", "velocities"}),
        "ModeEstimate": (r.lock.estimate, estimate_fields),
        "RefinedEstimate": (est.refine(), refined_fields),
        "LockInfo": (r.lock, lock_fields),
        "ManeuverResult": (r, {"lock", "phase", "switch_times", "velocities", "end_time", "final_trolley_position",
                               "final_payload_position", "residual_amplitude", "trace"}),
        "ManeuverTrace": (r.trace, trace_fields),
        "EstimatorRun": (run, {"wn", "zeta", "condition", "time", "status"}),
        "StepSegment": (swayless.to_step_segments(swayless.staircase(TDF, 600, 240))[1],
                        {"start", "duration", "steps", "rate"}),
        "CramerRaoBound": (swayless.cramer_rao_bound(T, 4.273, 0.01, 60.0, 1.0),
                           {"wn_std", "zeta_std", "offset_std", "input_damping_std", "input_damping_estimated"}),
        "Trajectory": (traj, {"t", "payload", "payload_velocity", "trolley", "relative", "angle", "angular_velocity"}),
    }


RESULTS = sorted(results())
SCALAR_RESULTS = {"TimeDelayFilter", "ModeEstimate", "RefinedEstimate", "LockInfo", "StepSegment", "CramerRaoBound"}


@pytest.mark.parametrize("name", RESULTS)
def test_result_repr_is_readable(name):
    obj, _ = results()[name]
    text = repr(obj)
    assert text.startswith(name + "(") and text.endswith(")") and " object at 0x" not in text
    assert "\n" not in text and len(text) < 400


@pytest.mark.parametrize("name", RESULTS)
def test_result_pickles_round_trip_and_compares_by_value(name):
    obj, _ = results()[name]
    back = pickle.loads(pickle.dumps(obj))
    assert type(back) is type(obj) and back is not obj
    assert back == obj and not (back != obj)
    assert repr(back) == repr(obj)
    assert copy.deepcopy(obj) == obj
    assert results()[name][0] == obj  # an equal one computed afresh
    assert obj != "something else" and obj != None  # noqa: E711
    with pytest.raises(TypeError):
        hash(obj)


def same_values(a, b):
    """a == b for nested dicts of numbers, with NaN equal to NaN (an unset fit's fields)."""
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(same_values(a[k], b[k]) for k in a)
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return np.array_equal(a, b, equal_nan=np.asarray(a).dtype.kind == "f")
    return a == b


@pytest.mark.parametrize("name", RESULTS)
def test_result_to_dict_holds_every_attribute(name):
    obj, fields = results()[name]
    d = obj.to_dict()
    assert set(d) == fields
    for k, v in d.items():
        attr = getattr(obj, k)
        if isinstance(v, dict):
            assert same_values(v, attr.to_dict())
        elif isinstance(attr, np.ndarray):
            assert isinstance(v, np.ndarray) and np.array_equal(v, attr, equal_nan=attr.dtype.kind == "f")
        elif hasattr(type(attr), "__members__"):
            assert v == attr.name and isinstance(v, str)  # enums by name
        elif isinstance(attr, float) and math.isnan(attr):
            assert math.isnan(v)
        else:
            assert v == attr
    if name in SCALAR_RESULTS:
        assert json.loads(json.dumps(d)).keys() == d.keys()  # JSON-serialisable


def test_equality_sees_every_field():
    a = swayless.design_tdf(4.273, 0.0, 0.25)
    assert a == swayless.design_tdf(4.273, 0.0, 0.25)
    assert a != swayless.design_tdf(4.273, 0.0, 0.25, 1)  # extra_periods
    assert a != swayless.design_tdf(4.273, 0.01, 0.25)
    assert swayless.Profile([1.0, 2.0], [1.0, 2.0]) != swayless.Profile([1.0, 2.0], [1.0, 3.0])
    assert swayless.Profile([1.0], [1.0]) != swayless.Profile([1.0, 2.0], [1.0, 1.0])  # shapes differ
    r1, r2 = quick_maneuver(seed=1), quick_maneuver(seed=2)
    assert r1 != r2 and r1.lock != r2.lock and r1.trace != r2.trace
    assert quick_maneuver(seed=1) == r1


def test_not_yet_valid_estimates_with_nan_equal_their_copies():
    e = swayless.AlgebraicEstimator("velocity", 60.0).estimate
    assert math.isnan(e.wn) and e.status == swayless.EstimateStatus.not_yet_valid
    assert pickle.loads(pickle.dumps(e)) == e
    assert e.to_dict()["status"] == "not_yet_valid"
    crlb = swayless.cramer_rao_bound(T, 4.273, 0.01, 60.0, 1.0)
    assert math.isnan(crlb.offset_std) and pickle.loads(pickle.dumps(crlb)) == crlb


def test_a_faulted_lock_pickles_without_a_filter():
    r = quick_maneuver(window=(0.35, 0.6), late_lock="stop", wn=2 * math.pi, zeta=0.1, noise=0.0)
    assert r.lock.fault == swayless.ShaperFault.late_first_switch and r.lock.filter is None
    back = pickle.loads(pickle.dumps(r))
    assert back.lock.filter is None and back.lock.fault == swayless.ShaperFault.late_first_switch
    assert back.schedule is None and back == r
    d = r.to_dict()
    assert d["lock"]["filter"] is None and d["lock"]["fault"] == "late_first_switch" and d["phase"] == "faulted"
    ok = quick_maneuver()
    assert pickle.loads(pickle.dumps(ok)).schedule.switch_times.tolist() == ok.switch_times.tolist()
    assert ok.to_dict()["lock"]["filter"] == ok.lock.filter.to_dict()


def test_to_dict_of_a_lock_is_json_with_identifiers():
    d = json.loads(json.dumps(quick_maneuver().lock.to_dict()))
    assert d["used"] == "refined" and d["fault"] == "ok" and d["estimate"]["status"] == "ok"
    assert d["filter"]["K"] == 0.25


# ---- rng= ------------------------------------------------------------------------------------


def test_simulate_maneuver_accepts_a_numpy_generator():
    a = quick_maneuver(seed=None, rng=np.random.default_rng(42))
    b = quick_maneuver(seed=None, rng=np.random.default_rng(42))
    assert a == b  # the same generator state, the same run
    g = np.random.default_rng(42)
    first, second = quick_maneuver(seed=None, rng=g), quick_maneuver(seed=None, rng=g)
    assert first == a and second != first  # the generator advances
    # the documented derivation: one draw over the whole uint64 range
    seed = int(np.random.default_rng(42).integers(0, 2**64 - 1, dtype=np.uint64, endpoint=True))
    assert quick_maneuver(seed=seed) == a


def test_simulate_maneuver_seed_default_and_rng_errors():
    assert quick_maneuver(seed=None) == quick_maneuver(seed=1)  # default seed 1
    with pytest.raises(TypeError, match="seed or rng, not both"):
        quick_maneuver(seed=3, rng=np.random.default_rng(1))
    for bad in (5, np.random.RandomState(1), "rng"):
        with pytest.raises(TypeError, match="rng must be a numpy.random.Generator"):
            quick_maneuver(seed=None, rng=bad)
