"""The algebraic estimator (eqs. 11-14, 19-21) through Python."""
import math
import time

import numpy as np
import pytest

import swayless
from conftest import PAPER_K, PAPER_VMAX, PAPER_WN, PAPER_ZETA

V = PAPER_K * PAPER_VMAX
S = swayless.EstimateStatus


def test_paper_accuracy_at_100_hz(step_response):
    t, x = step_response
    est = swayless.AlgebraicEstimator(step="velocity", magnitude=V)
    for ti, xi in zip(t, x):
        if ti > 0.45 + 1e-12:
            break
        est.update(float(ti), float(xi))
    e = est.estimate
    assert e.status == S.valid and e.valid
    assert abs(e.wn / PAPER_WN - 1) <= 1e-5
    assert abs(e.zeta / PAPER_ZETA - 1) <= 1e-4
    assert e.time == pytest.approx(0.45)
    assert math.isfinite(e.condition) and e.condition > 1
    f = swayless.design_tdf(e.wn, e.zeta, PAPER_K)
    assert f.T == pytest.approx(0.50252, abs=1e-5)
    assert f.A1 * PAPER_VMAX == pytest.approx(122.5435, abs=5e-3)


def test_run_equals_update_bit_for_bit(step_response):
    t, x = step_response
    a = swayless.AlgebraicEstimator("velocity", V)
    res = a.run(t, x)
    b = swayless.AlgebraicEstimator("velocity", V)
    rows = []
    for ti, xi in zip(t, x):
        st = b.update(ti, xi)
        e = b.estimate
        assert st == e.status
        rows.append((e.wn, e.zeta, e.condition, e.time, int(e.status)))
    wn, zeta, cond, tt, status = map(np.array, zip(*rows))
    assert len(res) == len(t)
    # NaN == NaN for the not-yet-valid samples: compare with equal_nan
    assert np.array_equal(res.wn, wn, equal_nan=True)
    assert np.array_equal(res.zeta, zeta, equal_nan=True)
    assert np.array_equal(res.condition, cond)
    assert np.array_equal(res.time, tt)
    assert np.array_equal(res.status, status)
    assert res.status.dtype == np.int8
    assert np.array_equal(res.valid, res.status == S.valid)
    assert res.status[0] == S.not_yet_valid and res.status[-1] == S.valid


def test_run_in_chunks_equals_one_run(step_response):
    t, x = step_response
    whole = swayless.AlgebraicEstimator("velocity", V).run(t, x)
    est = swayless.AlgebraicEstimator("velocity", V)
    parts = [est.run(t[i : i + 7], x[i : i + 7]) for i in range(0, len(t), 7)]
    assert np.array_equal(np.concatenate([p.wn for p in parts]), whole.wn, equal_nan=True)
    assert np.array_equal(np.concatenate([p.status for p in parts]), whole.status)


def test_reset_and_inputs_of_other_dtypes(step_response):
    t, x = step_response
    est = swayless.AlgebraicEstimator("velocity", V)
    r1 = est.run(t, x)
    est.reset()
    assert est.estimate.status == S.not_yet_valid
    r2 = est.run(list(t), x.astype(np.float32).astype(np.float64))  # lists are fine too
    assert np.array_equal(r1.wn[:3], r2.wn[:3], equal_nan=True)
    est.reset()
    r3 = est.run(t[::-1].copy()[::-1], x)  # non-contiguous / reversed views get copied
    assert np.array_equal(r1.wn, r3.wn, equal_nan=True)
    ints = swayless.AlgebraicEstimator("velocity", 1.0).run(np.arange(5), np.zeros(5, dtype=np.int64))
    assert len(ints) == 5


def test_known_damping_form(step_response):
    t, x = step_response
    est = swayless.AlgebraicEstimator("velocity", V, known_damping=PAPER_ZETA)
    assert est.known_damping == PAPER_ZETA
    res = est.run(t[t <= 0.45 + 1e-12], x[t <= 0.45 + 1e-12])
    assert res.status[-1] == S.valid
    assert abs(res.wn[-1] / PAPER_WN - 1) < 1e-5
    assert np.all(res.zeta[res.valid] == PAPER_ZETA)


def test_position_step_spring_mass():
    # x'' + 2 zeta wn x' + wn^2 x = wn^2 K (eqs. 9-14): closed-form step response
    wn, zeta, K = 3.0, 0.05, 2.0
    wd = wn * math.sqrt(1 - zeta**2)
    t = np.arange(0, 301) / 300.0
    x = K * (1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta * wn / wd * np.sin(wd * t)))
    res = swayless.AlgebraicEstimator(step="position", magnitude=K).run(t, x)
    assert res.status[-1] == S.valid
    assert res.wn[-1] == pytest.approx(wn, rel=1e-6)
    assert res.zeta[-1] == pytest.approx(zeta, rel=1e-4)
    assert swayless.AlgebraicEstimator(swayless.StepInput.position, K).step == swayless.StepInput.position


def test_rejected_samples():
    est = swayless.AlgebraicEstimator("velocity", 1.0)
    assert est.update(0.0, 0.0) == S.not_yet_valid
    assert est.update(0.0, 1.0) == S.rejected_sample  # not later
    assert est.update(math.nan, 1.0) == S.rejected_sample
    assert est.update(0.1, math.inf) == S.rejected_sample
    assert est.update(-1.0, 0.0) == S.rejected_sample
    res = est.run([0.2, 0.2], [0.0, 0.0])
    assert res.status[1] == S.rejected_sample


def test_status_enum_compares_with_int_codes():
    assert S.valid == int(S.valid) and int(S.valid) == S.valid
    assert S.valid != S.singular and S.valid != swayless.ShaperPhase.shaping
    assert S.ok.name == "ok" and S.valid == S.ok  # the older name of ok
    codes = np.array([0, 1, 2], dtype=np.int8)
    np.testing.assert_array_equal(codes == S.valid, [False, True, False])
    assert {S.valid: 1}[S.valid] == 1


@pytest.mark.parametrize(
    "kwargs, exc, match",
    [
        (dict(step="velocity", magnitude=0.0), ValueError, "step magnitude must be finite and non-zero"),
        (dict(step="velocity", magnitude=math.nan), ValueError, "step magnitude"),
        (dict(step="velocity", magnitude=1.0, known_damping=1.0), ValueError,
         r"known damping ratio must be in \[0, 1\)"),
        (dict(step="velocity", magnitude=1.0, known_damping=-0.5), ValueError, "known damping ratio"),
        (dict(step="acceleration", magnitude=1.0), ValueError, "step must be 'velocity' or 'position'"),
        (dict(step=3, magnitude=1.0), TypeError, "step must be"),
        (dict(step="velocity", magnitude="big"), TypeError, ""),
    ],
)
def test_constructor_errors(kwargs, exc, match):
    with pytest.raises(exc, match=match):
        swayless.AlgebraicEstimator(**kwargs)


@pytest.mark.parametrize(
    "t, x, exc, match",
    [
        (np.zeros((3, 2)), np.zeros((3, 2)), ValueError, "t must be a 1-D array, got a 2-D array of shape \\(3, 2\\)"),
        (np.zeros(3), np.zeros((3, 1)), ValueError, "x must be a 1-D array"),
        (np.zeros(3), np.zeros(4), ValueError, "same length, got 3 and 4"),
        (1.0, 2.0, ValueError, "1-D"),
        (np.array(["a", "b"]), np.zeros(2), TypeError, "t must hold real numbers"),
        (np.zeros(2), [None, None], TypeError, "x must hold real numbers"),
        (np.zeros(2, dtype=complex), np.zeros(2), TypeError, "real numbers"),
        (np.zeros(2, dtype=bool), np.zeros(2), TypeError, "real numbers"),
        ("abc", np.zeros(2), TypeError, "real numbers"),
        ([[1.0, 2.0], [3.0]], np.zeros(2), ValueError, ""),  # ragged: numpy's ValueError
    ],
)
def test_run_rejects_bad_arrays(t, x, exc, match):
    est = swayless.AlgebraicEstimator("velocity", 1.0)
    with pytest.raises(exc, match=match):
        est.run(t, x)
    assert est.estimate.status == S.not_yet_valid  # nothing was fed


def test_run_one_million_samples_is_fast():
    n = 10**6
    t = np.arange(n) / 1e4
    x = swayless.LinearModePlant(PAPER_WN, PAPER_ZETA).follow(swayless.Profile([1e9], [V]), t).payload
    times = []
    for _ in range(5):
        est = swayless.AlgebraicEstimator("velocity", V)
        t0 = time.perf_counter()
        res = est.run(t, x)
        times.append(time.perf_counter() - t0)
    median = float(np.median(times))
    print(f"AlgebraicEstimator.run(10^6 samples): median {median * 1e3:.1f} ms of {len(times)} runs")
    assert median < 0.5
    assert res.wn[-1] == pytest.approx(PAPER_WN, rel=1e-6)


# ---- measured trolley input, either damping mechanism ------------------------------------


def driven_response(t, trolley_pva, wn, zeta, f, h_max=1e-4):
    """Truth for a measured trolley motion, independent of the library: classical RK4
    on the relative coordinate, r'' + 2 zeta wn r' + wn^2 r = -a - 2 f zeta wn v, from
    rest (the library works with the absolute one). trolley_pva(s, piece) -> (p, v, a)
    must be smooth between the sample times; piece is a time inside the sample
    interval being integrated (a piecewise motion evaluates that piece, so a kink
    on a sample time is never straddled). Returns (x = p + r, p) at the times t."""
    beta = 2 * f * zeta * wn
    r, rv = 0.0, -trolley_pva(0.0, 0.0)[1]
    mid = 0.0

    def acc(s, x, v):
        _, vel, a = trolley_pva(s, mid)
        return -2 * zeta * wn * v - wn * wn * x - a - beta * vel

    xs, ps, now = [], [], 0.0
    for tk in t:
        if tk > now:
            n = int(math.ceil((tk - now) / h_max))
            h, mid = (tk - now) / n, 0.5 * (now + tk)
            for i in range(n):
                s = now + i * h
                k1x, k1v = rv, acc(s, r, rv)
                k2x, k2v = rv + h / 2 * k1v, acc(s + h / 2, r + h / 2 * k1x, rv + h / 2 * k1v)
                k3x, k3v = rv + h / 2 * k2v, acc(s + h / 2, r + h / 2 * k2x, rv + h / 2 * k2v)
                k4x, k4v = rv + h * k3v, acc(s + h, r + h * k3x, rv + h * k3v)
                r += h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x)
                rv += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
            now = tk
        p = trolley_pva(tk, tk)[0]
        xs.append(p + r)
        ps.append(p)
    return np.array(xs), np.array(ps)


def smooth_move(V, w0):
    """A smooth move from rest: x_i = V (t - sin(w0 t)/w0) + 20 (1 - cos(1.7 w0 t))."""
    w1 = 1.7 * w0
    return lambda s, _piece: (
        V * (s - math.sin(w0 * s) / w0) + 20 * (1 - math.cos(w1 * s)),
        V * (1 - math.cos(w0 * s)) + 20 * w1 * math.sin(w1 * s),
        V * w0 * math.sin(w0 * s) + 20 * w1 * w1 * math.cos(w1 * s),
    )


@pytest.fixture(scope="module")
def relative_damping_move():
    """wn = 4.273, zeta = 0.03, damping on the swing (beta = 0), 300 Hz, 0.4 period."""
    wn, zeta = 4.273, 0.03
    t = np.arange(int(0.4 * 2 * math.pi / wn * 300) + 1) / 300.0
    x, p = driven_response(t, smooth_move(300.0, 3.0), wn, zeta, 0.0)
    return t, x, p, wn, zeta


def test_measured_trolley_any_motion_either_damping(relative_damping_move):
    t, x, p, wn, zeta = relative_damping_move
    est = swayless.AlgebraicEstimator("velocity", 1.0, damping="relative")
    for ti, xi, pi in zip(t, x, p):
        est.update(float(ti), float(xi), trolley=float(pi))
    e = est.estimate
    assert e.valid and est.measured_input and est.damping == "relative"
    assert abs(e.wn / wn - 1) <= 1e-5
    assert abs(e.zeta - zeta) <= 1e-5
    assert est.trolley_integrals[0] == p[-1]
    # run() with the trolley array is the same loop, bit for bit
    res = swayless.AlgebraicEstimator("velocity", 1.0, damping="relative").run(t, x, p)
    assert res.wn[-1] == e.wn and res.zeta[-1] == e.zeta and res.status[-1] == S.valid
    # the wrong declaration (absolute damping for beta = 0 data) biases wn upwards (about +3 zeta)
    wrong = swayless.AlgebraicEstimator("velocity", 1.0).run(t, x, p)
    assert wrong.wn[-1] / wn - 1 > 1.5 * zeta
    # the midpoint in between
    mid = swayless.AlgebraicEstimator("velocity", 1.0, damping="midpoint").run(t, x, p)
    assert 0 < mid.wn[-1] / wn - 1 < wrong.wn[-1] / wn - 1


def test_trolley_v_t_equals_the_ideal_step(step_response):
    t, x = step_response
    ideal = swayless.AlgebraicEstimator("velocity", V).run(t, x)
    measured = swayless.AlgebraicEstimator("velocity", V).run(t, x, V * t)
    assert np.array_equal(ideal.status, measured.status)
    ok = ideal.valid
    np.testing.assert_allclose(measured.wn[ok], ideal.wn[ok], rtol=1e-12)
    # trolley=None is the ideal step
    none = swayless.AlgebraicEstimator("velocity", V).run(t, x, None)
    assert np.array_equal(none.wn, ideal.wn, equal_nan=True)


def test_one_form_per_run_and_bad_trolley():
    est = swayless.AlgebraicEstimator("velocity", 1.0)
    assert est.update(0.0, 0.0) == S.not_yet_valid
    assert est.update(0.1, 0.0, 0.0) == S.rejected_sample  # the run is an ideal-step run
    est.reset()
    assert est.update(0.0, 0.0, trolley=0.0) == S.not_yet_valid
    assert est.update(0.1, 0.0) == S.rejected_sample
    assert est.update(0.1, 0.0, math.nan) == S.rejected_sample
    with pytest.raises(ValueError, match="t and trolley must have the same length, got 3 and 2"):
        est.run([0.2, 0.3, 0.4], [0, 0, 0], [0, 0])
    with pytest.raises(TypeError, match="trolley must hold real numbers"):
        est.run([0.2, 0.3], [0, 0], ["a", "b"])
    assert est.integrals[0] == 0.0 and len(est.trolley_integrals) == 4


@pytest.mark.parametrize(
    "damping, exc, match",
    [
        ("drag", ValueError, "damping must be 'absolute', 'relative' or 'midpoint', got 'drag'"),
        (1, TypeError, "damping must be"),
    ],
)
def test_damping_keyword_errors(damping, exc, match):
    with pytest.raises(exc, match=match):
        swayless.AlgebraicEstimator("velocity", 1.0, damping=damping)


def test_damping_keyword_is_keyword_only_and_shown():
    with pytest.raises(TypeError):
        swayless.AlgebraicEstimator("velocity", 1.0, None, "relative")
    assert swayless.AlgebraicEstimator("velocity", 1.0).damping == "absolute"
    assert "damping='midpoint'" in repr(swayless.AlgebraicEstimator("velocity", 1.0, damping="midpoint"))
    assert "damping" not in repr(swayless.AlgebraicEstimator("velocity", 1.0))
