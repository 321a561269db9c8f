"""The refined lock-time estimator (refined_estimator.hpp), the analytic step
response and the Cramer-Rao bound (step_response.hpp) through Python."""
import math

import numpy as np
import pytest

import swayless

ES = swayless.EstimateStatus

# Scenario S1 of the core's tests (tests/test_refined.cpp): a 4.273 rad/s mode
# (the paper's crane), zeta = 0.01 fitted, V = K v_max = 60 mm/s, 300 Hz,
# sigma = 1 mm, lock at 0.6 s (181 samples, less than half a period).
S1 = dict(wn=4.273, zeta=0.01, V=60.0, sigma=1.0, rate=300.0, t_lock=0.6)


def s1_times(rate=S1["rate"], t_lock=S1["t_lock"]):
    return np.arange(int(round(t_lock * rate)) + 1) / rate


def plant_response(t, wn, zeta, V):
    """Truth from the exactly integrated plant (independent of step_response.hpp)."""
    plant = swayless.LinearModePlant(wn, zeta)
    return plant.follow(swayless.Profile([1e6], [V]), t).payload


@pytest.fixture(scope="module")
def s1_truth():
    t = s1_times()
    return t, plant_response(t, S1["wn"], S1["zeta"], S1["V"])


# ---- analytic response ---------------------------------------------------------------


def test_velocity_step_response_matches_the_plant_and_its_derivatives():
    t = np.linspace(0, 2, 401)
    x, d_wn, d_zeta = swayless.velocity_step_response(t, 4.273, 0.05, 60.0)
    assert np.max(np.abs(x - plant_response(t, 4.273, 0.05, 60.0))) < 1e-9
    h = 1e-6  # central differences
    xp, _, _ = swayless.velocity_step_response(t, 4.273 + h, 0.05, 60.0)
    xm, _, _ = swayless.velocity_step_response(t, 4.273 - h, 0.05, 60.0)
    assert np.max(np.abs(d_wn - (xp - xm) / (2 * h))) < 1e-5
    xp, _, _ = swayless.velocity_step_response(t, 4.273, 0.05 + h, 60.0)
    xm, _, _ = swayless.velocity_step_response(t, 4.273, 0.05 - h, 60.0)
    assert np.max(np.abs(d_zeta - (xp - xm) / (2 * h))) < 1e-5
    assert x[0] == 0.0


def test_velocity_step_response_vectorized_equals_per_sample_calls_exactly():
    t = np.random.default_rng(5).uniform(0, 3, size=(7, 9))
    x, d_wn, d_zeta = swayless.velocity_step_response(t, 4.273, 0.01, -60.0)
    assert x.shape == d_wn.shape == d_zeta.shape == (7, 9)
    assert x.dtype == np.float64
    for idx in np.ndindex(t.shape):
        one = swayless.velocity_step_response(float(t[idx]), 4.273, 0.01, -60.0)
        assert isinstance(one[0], float)
        assert (x[idx], d_wn[idx], d_zeta[idx]) == one
    # lists and int arrays are accepted; a 0-d array gives 0-d arrays
    a = swayless.velocity_step_response([0, 1, 2], 4.273, 0.01, 60.0)
    b = swayless.velocity_step_response(np.array([0, 1, 2]), 4.273, 0.01, 60.0)
    assert all(np.array_equal(p, q) for p, q in zip(a, b))
    z = swayless.velocity_step_response(np.array(0.5), 4.273, 0.01, 60.0)
    assert z[0].shape == ()


# ---- Cramer-Rao bound ----------------------------------------------------------------


def test_cramer_rao_bound_values_and_nans():
    t = s1_times()
    b = swayless.cramer_rao_bound(t, S1["wn"], S1["zeta"], S1["V"], S1["sigma"])
    assert b.wn_std == pytest.approx(0.0935, abs=5e-4)  # the core's test value
    assert b.zeta_std > 0 and math.isnan(b.offset_std)
    known = swayless.cramer_rao_bound(t, S1["wn"], 0.0, S1["V"], S1["sigma"], damping=False)  # S2: zeta = 0 known
    assert known.wn_std == pytest.approx(0.0182, abs=2e-4) and math.isnan(known.zeta_std)
    off = swayless.cramer_rao_bound(t, S1["wn"], S1["zeta"], S1["V"], S1["sigma"], offset=True)
    assert off.wn_std > b.wn_std and off.offset_std > 0  # estimating the offset costs accuracy
    d = off.to_dict()
    assert set(d) == {"wn_std", "zeta_std", "offset_std", "input_damping_std", "input_damping_estimated"}
    assert d["wn_std"] == off.wn_std and math.isnan(d["input_damping_std"]) and not d["input_damping_estimated"]
    # scales with sigma
    b2 = swayless.cramer_rao_bound(t, S1["wn"], S1["zeta"], S1["V"], 2.0)
    assert b2.wn_std == pytest.approx(2 * b.wn_std, rel=1e-12)


# ---- RefinedEstimator ----------------------------------------------------------------


def test_refine_is_exact_on_noise_free_data(s1_truth):
    t, x = s1_truth
    est = swayless.RefinedEstimator(magnitude=S1["V"])
    est.feed(t, x)
    e = est.refine()
    assert e.valid and e.status == ES.valid
    assert abs(e.wn / S1["wn"] - 1) < 1e-9
    assert abs(e.zeta - S1["zeta"]) < 1e-9
    assert e.samples == len(t) and e.outliers == 0 and not e.damping_known
    assert e.offset == 0 and e.offset_std == 0 and e.time == pytest.approx(0.6)
    assert e.wn_std < 1e-9 and e.noise_std < 1e-9
    # known damping: wn alone, zeta_std = 0
    k = swayless.RefinedEstimator(S1["V"], known_damping=S1["zeta"])
    k.feed(t, x)
    ek = k.refine()
    assert ek.valid and ek.damping_known and ek.zeta == S1["zeta"] and ek.zeta_std == 0
    assert abs(ek.wn / S1["wn"] - 1) < 1e-9


def test_unknown_offset_recovers_55_mm(s1_truth):
    t, x = s1_truth
    est = swayless.RefinedEstimator(S1["V"], offset_known=False)
    est.feed(t, x + 55.0)
    e = est.refine()
    assert e.valid and abs(e.offset - 55.0) < 1e-9 and abs(e.wn / S1["wn"] - 1) < 1e-9
    # with noise: within the fit's own uncertainty, which is the 3-parameter CRLB
    bound = swayless.cramer_rao_bound(t, S1["wn"], S1["zeta"], S1["V"], S1["sigma"], offset=True)
    rng = np.random.default_rng(2024)
    errors = []
    for _ in range(50):
        est.reset()
        est.feed(t, x + 55.0 + rng.normal(0, S1["sigma"], t.size))
        e = est.refine()
        assert e.status in (ES.valid, ES.damping_out_of_range)
        assert abs(e.offset - 55.0) < 5 * e.offset_std
        assert e.offset_std == pytest.approx(bound.offset_std, rel=0.3)
        errors.append(e.offset - 55.0)
    assert np.std(errors) < 1.5 * bound.offset_std
    assert abs(np.mean(errors)) < 0.1  # mm
    # the same data with the offset wrongly declared known: wn is far off
    wrong = swayless.RefinedEstimator(S1["V"])
    wrong.feed(t, x + 55.0)
    assert not (wrong.refine().valid and abs(wrong.refine().wn / S1["wn"] - 1) < 0.05)


def test_monte_carlo_s1_reaches_the_cramer_rao_bound(s1_truth):
    """200 noisy runs of S1: std(wn_hat) within [0.8, 1.25] x CRLB (computed through the binding),
    the fit's own wn_std calibrated, and far better than the pointwise eq. 21 estimate."""
    t, x = s1_truth
    crlb = swayless.cramer_rao_bound(t, S1["wn"], S1["zeta"], S1["V"], S1["sigma"]).wn_std
    rng = np.random.default_rng(12345)
    est = swayless.RefinedEstimator(magnitude=S1["V"])
    wn, wn_std, pointwise = [], [], []
    for _ in range(200):
        est.reset()
        est.feed(t, x + rng.normal(0, S1["sigma"], t.size))
        e = est.refine()
        assert math.isfinite(e.wn) and math.isfinite(e.wn_std)
        wn.append(e.wn)
        wn_std.append(e.wn_std)
        pointwise.append(est.pointwise.wn)
    err = np.array(wn) - S1["wn"]
    ratio = err.std() / crlb
    assert 0.8 <= ratio <= 1.25, ratio
    assert abs(err.mean()) < 0.25 * crlb
    assert np.mean(wn_std) / crlb == pytest.approx(1.0, abs=0.2)
    pw = np.array(pointwise)
    pw = pw[np.isfinite(pw)] - S1["wn"]
    assert np.sqrt(np.mean(err**2)) < 0.6 * np.sqrt(np.mean(pw**2))


def test_feed_and_run_equal_update_loops_exactly(s1_truth):
    t, x = s1_truth
    y = x + np.random.default_rng(3).normal(0, 1, t.size)
    a, b, c = (swayless.RefinedEstimator(60.0, offset_known=False) for _ in range(3))
    statuses = np.array([int(a.update(ti, yi)) for ti, yi in zip(t, y)], dtype=np.int8)
    fed = b.feed(t[:50], y[:50])
    fed = np.concatenate([fed, b.feed(t[50:], y[50:])])  # in chunks
    assert fed.dtype == np.int8 and np.array_equal(fed, statuses)
    run = c.run(t, y)
    assert isinstance(run, swayless.EstimatorRun) and len(run) == t.size
    ea, eb, ec = a.refine(), b.refine(), c.refine()
    for f in ("wn", "zeta", "wn_std", "zeta_std", "offset", "offset_std", "noise_std", "iterations", "samples"):
        assert getattr(ea, f) == getattr(eb, f) == getattr(ec, f), f
    assert run.wn[-1] == a.pointwise.wn or (math.isnan(run.wn[-1]) and math.isnan(a.pointwise.wn))
    # with a known offset the pointwise trace is exactly AlgebraicEstimator.run()'s
    d = swayless.RefinedEstimator(60.0).run(t, y)
    alg = swayless.AlgebraicEstimator("velocity", 60.0).run(t, y)
    for f in ("wn", "zeta", "condition", "time", "status"):
        assert np.array_equal(getattr(d, f), getattr(alg, f), equal_nan=f != "status"), f


def test_capacity_dropped_samples_reset_and_rejected_samples(s1_truth):
    t, x = s1_truth
    est = swayless.RefinedEstimator(60.0, capacity=100)
    assert est.capacity == 100 and est.offset_known and est.known_damping is None
    est.feed(t, x)
    assert est.stored_samples == 100 and est.dropped_samples == len(t) - 100
    e = est.refine()
    assert e.valid and e.samples + e.outliers == 100
    assert est.update(0.1, 1.0) == ES.rejected_sample  # out of order
    assert est.update(float("nan"), 1.0) == ES.rejected_sample
    assert est.stored_samples == 100 and est.dropped_samples == len(t) - 100
    est.reset()
    assert est.stored_samples == 0 and est.dropped_samples == 0
    assert est.refine().status == ES.not_yet_valid
    assert not est.pointwise.valid
    assert "RefinedEstimator(magnitude=60" in repr(est)


def test_known_damping_and_outlier_rejection(s1_truth):
    t, x = s1_truth
    rng = np.random.default_rng(11)
    y = x + rng.normal(0, 1, t.size)
    est = swayless.RefinedEstimator(60.0)
    est.feed(t, y)
    e0 = est.refine(known_damping=0.0)
    with pytest.warns(DeprecationWarning, match="known_damping"):
        assert est.refine(fixed_damping=0.0) == e0  # the old keyword
    assert e0.damping_known and e0.zeta == 0.0 and e0.zeta_std == 0.0 and e0.valid
    # 1 % of +-20 mm glitches: rejected
    glitch = y.copy()
    idx = rng.choice(t.size, 4, replace=False)
    glitch[idx] += 20.0 * np.sign(rng.uniform(-1, 1, idx.size))
    robust = swayless.RefinedEstimator(60.0)
    robust.feed(t, glitch)
    er = robust.refine()
    assert er.outliers >= idx.size and er.samples == t.size - er.outliers
    plain = swayless.RefinedEstimator(60.0, outlier_threshold=0.0)
    plain.feed(t, glitch)
    assert plain.refine().outliers == 0
    assert "RefinedEstimate(wn=" in repr(er)


# ---- shaper and maneuver -------------------------------------------------------------


def test_shaper_refined_by_default_pointwise_on_request():
    t = np.arange(0, 181) / 300.0
    y = plant_response(t, 4.273, 0.0, 60.0) + np.random.default_rng(0).normal(0, 1, t.size)
    locks = {}
    for kind in ("refined", "pointwise", None):
        kw = {} if kind is None else {"estimator": kind}
        sh = swayless.Shaper(window=(0.35, 0.6), **kw)
        sh.run(t, y)
        assert sh.phase == swayless.ShaperPhase.shaping
        locks[kind] = sh.lock_info
        assert sh.estimator == (kind or "refined")
    assert locks[None].used == locks["refined"].used == "refined"
    assert locks["pointwise"].used == "pointwise"
    assert locks[None].estimate.wn == locks["refined"].estimate.wn
    assert locks["pointwise"].estimate.wn != locks["refined"].estimate.wn
    assert locks["refined"].refined.wn_std > 0 and not locks["refined"].used_fallback
    assert locks["pointwise"].refined.status == ES.not_yet_valid
    assert "used='refined'" in repr(locks["refined"])


def test_shaper_projects_a_negative_zeta_onto_zero_and_exposes_its_estimator():
    t = np.arange(0, 181) / 300.0
    x = plant_response(t, 4.273, 0.0, 60.0)
    clamped = 0
    for seed in range(40):
        sh = swayless.Shaper(window=(0.35, 0.6), capacity=512, preset="paper")
        assert sh.capacity == 512 and sh.offset_known and sh.outlier_threshold == 4.5
        sh.run(t, x + np.random.default_rng(seed).normal(0, 1, t.size))
        lock = sh.lock_info
        assert lock.used == "refined" and lock.estimate.zeta >= 0
        copy = sh.refined_estimator
        assert copy.stored_samples == t.size
        if lock.damping_clamped:
            clamped += 1
            # zeta taken as 0; wn the unconstrained fit's, its std widened for the constraint
            free = copy.refine()
            assert lock.estimate.zeta == 0 == lock.refined.zeta and not lock.refined.damping_known
            assert free.zeta < 0 and free.wn == lock.refined.wn == lock.estimate.wn
            assert lock.refined.wn_std >= free.wn_std
            assert -1 <= free.wn_zeta_correlation <= 1
        else:
            assert copy.refine().wn == lock.refined.wn == lock.estimate.wn
    assert 40 // 5 < clamped < 40  # zeta = 0 plant: about half the free fits give zeta < 0


def test_simulate_maneuver_offset_outliers_and_estimator():
    base = dict(plant="linear", wn=4.273, zeta=0.0, noise=1.0, seed=7, window=(0.35, 0.6), preset="paper")
    r = swayless.simulate_maneuver(**base, offset=55.0, offset_known=False)
    assert r.lock.used == "refined" and r.phase == swayless.ShaperPhase.finished
    assert abs(r.lock.refined.offset - 55.0) < 4 * r.lock.refined.offset_std
    assert abs(r.lock.estimate.wn / 4.273 - 1) < 0.1
    assert np.allclose(r.trace.measured - r.trace.payload, 55.0, atol=6.0)
    # the crane driver's --offset semantics need an explicit choice here
    with pytest.raises(ValueError, match="offset_known"):
        swayless.simulate_maneuver(**base, offset=55.0)
    unmodelled = swayless.simulate_maneuver(**base, offset=55.0, offset_known=True)
    assert unmodelled.lock.refined.offset == 0
    # outliers: rejected by the fit
    g = swayless.simulate_maneuver(**base, outlier_fraction=0.02, outlier_magnitude=25.0)
    assert g.lock.refined.outliers > 0
    p = swayless.simulate_maneuver(**base, estimator="pointwise")
    assert p.lock.used == "pointwise"
    # default call unchanged: offset 0, offset known
    d = swayless.simulate_maneuver(**base)
    assert d.lock.used == "refined" and d.lock.refined.offset == 0


# ---- errors --------------------------------------------------------------------------


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(magnitude=0.0), "magnitude"),
        (dict(magnitude=float("nan")), "magnitude"),
        (dict(magnitude=60.0, known_damping=1.5), "1.5"),
        (dict(magnitude=60.0, known_damping=-0.1), "damping"),
        (dict(magnitude=60.0, capacity=3), "capacity"),
        (dict(magnitude=60.0, capacity=-1), "capacity"),
        (dict(magnitude=60.0, max_iterations=0), "max_iterations"),
        (dict(magnitude=60.0, outlier_threshold=float("inf")), "outlier_threshold"),
    ],
)
def test_refined_estimator_rejects_bad_options(kwargs, match):
    with pytest.raises(ValueError, match=match):
        swayless.RefinedEstimator(**kwargs)


def test_error_paths():
    est = swayless.RefinedEstimator(60.0)
    with pytest.raises(TypeError):
        swayless.RefinedEstimator("sixty")
    with pytest.raises(TypeError):
        swayless.RefinedEstimator(60.0, True, False)  # offset_known is keyword-only
    with pytest.raises(TypeError, match="real numbers"):
        est.feed(["a", "b"], [1, 2])
    with pytest.raises(ValueError, match="1-D"):
        est.feed(np.zeros((2, 2)), np.zeros((2, 2)))
    with pytest.raises(ValueError, match="same length"):
        est.run([0, 1, 2], [0, 1])
    for bad in (1.0, -0.1, float("nan")):
        with pytest.raises(ValueError, match="known_damping"):
            est.refine(known_damping=bad)
    with pytest.raises(ValueError, match="wn"):
        swayless.velocity_step_response(0.1, 0.0, 0.0, 60.0)
    with pytest.raises(ValueError, match="zeta"):
        swayless.velocity_step_response(0.1, 4.0, 1.0, 60.0)
    with pytest.raises(ValueError, match=r"t\[1\]"):
        swayless.velocity_step_response([0.0, -0.1], 4.0, 0.0, 60.0)
    with pytest.raises(ValueError, match="finite"):
        swayless.velocity_step_response(float("nan"), 4.0, 0.0, 60.0)
    with pytest.raises(TypeError, match="real numbers"):
        swayless.velocity_step_response(["x"], 4.0, 0.0, 60.0)
    t = s1_times()
    with pytest.raises(ValueError, match="sigma"):
        swayless.cramer_rao_bound(t, 4.273, 0.01, 60.0, 0.0)
    with pytest.raises(ValueError, match="V"):
        swayless.cramer_rao_bound(t, 4.273, 0.01, 0.0, 1.0)
    with pytest.raises(ValueError, match="at least"):
        swayless.cramer_rao_bound([0.1], 4.273, 0.01, 60.0, 1.0)
    with pytest.raises(ValueError, match="singular"):
        swayless.cramer_rao_bound([0.0, 0.0, 0.0], 4.273, 0.01, 60.0, 1.0)
    with pytest.raises(ValueError, match="1-D"):
        swayless.cramer_rao_bound(np.zeros((3, 3)), 4.273, 0.01, 60.0, 1.0)
    with pytest.raises(ValueError, match="estimator"):
        swayless.Shaper(estimator="best")
    with pytest.raises(TypeError, match="estimator"):
        swayless.Shaper(estimator=1)
    for n in (3, -5):
        with pytest.raises(ValueError, match="capacity"):
            swayless.Shaper(capacity=n)
    with pytest.raises(ValueError, match="outlier_threshold"):
        swayless.Shaper(outlier_threshold=float("nan"))
    with pytest.raises(ValueError, match="outlier fraction"):
        swayless.simulate_maneuver("linear", 4.273, 0.0, outlier_fraction=1.5)
    with pytest.raises(ValueError, match="offset"):
        swayless.simulate_maneuver("linear", 4.273, 0.0, offset=float("inf"), offset_known=False)
    with pytest.raises(ValueError, match="estimator"):
        swayless.simulate_maneuver("linear", 4.273, 0.0, estimator="refind")


def test_docstrings_cite_the_paper_and_headers():
    assert "eq. 21" in swayless.RefinedEstimator.__doc__
    assert "eqs. 15-16" in swayless.RefinedEstimator.__doc__
    assert "refined_estimator.hpp" in swayless.RefinedEstimator.__doc__
    assert "GIL" in swayless.RefinedEstimator.feed.__doc__
    assert "numpy.typing.ArrayLike" in swayless.RefinedEstimator.feed.__doc__
    assert "step_response.hpp" in swayless.velocity_step_response.__doc__
    assert "Fisher" in swayless.cramer_rao_bound.__doc__
    assert "estimator=" in swayless.Shaper.__doc__ and "offset_known" in swayless.simulate_maneuver.__doc__


def test_trolley_and_damping_reach_the_pointwise_estimator():
    # a ramp at 2000 mm/s^2 to 300 mm/s, damping on the swing (beta = 0); the truth
    # from the independent RK4 of the estimator tests
    from test_estimator import driven_response

    wn, zeta, A, Vt = 4.273, 0.03, 2000.0, 300.0
    tr = Vt / A  # 0.15 s, the end of the ramp: a sample time at 300 Hz

    def ramp(s, piece):
        if piece < tr:
            return A * s * s / 2, A * s, A
        return Vt * tr / 2 + Vt * (s - tr), Vt, 0.0

    t = np.arange(int(0.4 * 2 * math.pi / wn * 300) + 1) / 300.0
    assert np.min(np.abs(t - tr)) < 1e-12
    x, p = driven_response(t, ramp, wn, zeta, 0.0)
    est = swayless.RefinedEstimator(Vt, damping="relative")
    assert est.damping == "relative" and "damping='relative'" in repr(est)
    status = est.feed(t, x, p)
    assert status[-1] == ES.valid
    assert est.stored_samples == len(t)
    assert abs(est.pointwise.wn / wn - 1) <= 1e-5
    plain = swayless.AlgebraicEstimator("velocity", 1.0, damping="relative").run(t, x, p)
    assert est.pointwise.wn == plain.wn[-1]
    # run() and update() are the same loop
    other = swayless.RefinedEstimator(Vt, damping="relative")
    res = other.run(t, x, p)
    assert np.array_equal(res.wn, plain.wn, equal_nan=True)
    third = swayless.RefinedEstimator(Vt, damping="relative")
    for ti, xi, pi in zip(t, x, p):
        third.update(float(ti), float(xi), trolley=float(pi))
    assert third.pointwise.wn == plain.wn[-1]
    # one form per run: a sample without trolley is neither used nor stored
    assert third.update(1.0, 0.0) == ES.rejected_sample
    assert third.stored_samples == len(t)
    with pytest.raises(ValueError, match="damping must be 'absolute', 'relative' or 'midpoint', got 'air'"):
        swayless.RefinedEstimator(Vt, damping="air")
    with pytest.raises(ValueError, match="t and trolley must have the same length"):
        swayless.RefinedEstimator(Vt).feed(t, x, p[:-1])
