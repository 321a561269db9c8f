"""swayless.identify(): the swing mode from a log of the relative displacement and
the trolley position, checked against a rig simulated here (RK4 on the continuous
ODE, not the library's exact discretisation), its noise behaviour against the
Cramer-Rao bound, its argument checks and its value semantics."""
import copy
import json
import math
import pickle

import numpy as np
import pytest

import swayless

WN, ZETA, V = 4.273, 0.01, 60.0  # the paper's rig; first step K v_max = 60 mm/s


def grid(rate, start, stop):
    """k / rate from start to stop (both included when on the grid), t = 0 a sample."""
    k = np.arange(math.ceil(start * rate - 1e-9), math.floor(stop * rate + 1e-9) + 1)
    return k / rate


def simulate(t, trolley, wn, zeta, beta_fraction, r0=0.0, v0=0.0, h_max=1e-4):
    """Relative displacement r at the times t of r'' + 2 zeta wn r' + wn^2 r = -a - beta v,
    beta = beta_fraction * 2 zeta wn, for a trolley moving at constant velocity between
    samples (piecewise linear `trolley`): its acceleration is an impulse at each sample,
    a jump of r' by minus the velocity change. The trolley is at rest before t[0]
    (r'(t[0]+) = v0 - velocity of the first interval). RK4, step <= h_max."""
    beta = beta_fraction * 2 * zeta * wn
    velocity = np.diff(trolley) / np.diff(t)
    r, v = float(r0), float(v0)
    out = [r]
    previous = 0.0
    for k in range(len(t) - 1):
        v -= velocity[k] - previous  # the acceleration impulse at t[k]
        previous = velocity[k]
        forcing = -beta * velocity[k]
        n = int(math.ceil((t[k + 1] - t[k]) / h_max))
        h = (t[k + 1] - t[k]) / n

        def f(r_, v_):
            return v_, forcing - 2 * zeta * wn * v_ - wn * wn * r_

        for _ in range(n):
            k1 = f(r, v)
            k2 = f(r + 0.5 * h * k1[0], v + 0.5 * h * k1[1])
            k3 = f(r + 0.5 * h * k2[0], v + 0.5 * h * k2[1])
            k4 = f(r + h * k3[0], v + h * k3[1])
            r += h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
            v += h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        out.append(r)
    return np.array(out)


def step_log(damping, start=0.0, stop=0.6, r0=0.0, v0=0.0, rate=300.0):
    """A velocity step V at t = 0 (the trolley stopped before), sampled at `rate`."""
    t = grid(rate, start, stop)
    trolley = V * np.maximum(t, 0.0)
    beta_fraction = {"absolute": 1.0, "relative": 0.0}[damping]
    return t, simulate(t, trolley, WN, ZETA, beta_fraction, r0, v0), trolley


def test_the_simulated_rig_is_the_closed_form_response():
    # relative damping (beta = 0) from rest: r = -V/wd e^{-zeta wn t} sin(wd t)
    t, r, _ = step_log("relative")
    wd = WN * math.sqrt(1 - ZETA**2)
    assert np.allclose(r, -V / wd * np.exp(-ZETA * WN * t) * np.sin(wd * t), rtol=0, atol=1e-9)
    # absolute damping: x = x_i + r is the paper's velocity-step response (eqs. 15-16)
    t, r, trolley = step_log("absolute")
    x, _, _ = swayless.velocity_step_response(t, WN, ZETA, V)
    assert np.allclose(trolley + r, x, rtol=0, atol=1e-9)


# ---- (1) noise-free: exact ------------------------------------------------------------------


@pytest.mark.parametrize("damping", ["absolute", "relative"])
def test_noise_free_step_gives_wn_to_1e_4(damping):
    t, r, trolley = step_log(damping)
    res = swayless.identify(t, r, trolley, damping=damping, initial_state="rest", offset_known=True)
    assert res.valid and res.ok and res.status == "ok"
    assert abs(res.wn - WN) <= 1e-4 * WN
    assert abs(res.zeta - ZETA) <= 1e-4
    assert res.samples == t.size and res.parameters == 2
    assert res.noise_std < 1e-6  # the model is exact for a step


def test_noise_free_step_with_unknown_offset_and_gain():
    t, r, trolley = step_log("absolute")
    res = swayless.identify(
        t, 0.5 * r + 55.0, trolley, damping="absolute", initial_state="rest", scale_known=False
    )
    assert res.valid and abs(res.wn - WN) <= 1e-4 * WN
    assert res.scale == pytest.approx(0.5, rel=1e-4) and res.offset == pytest.approx(55.0, abs=1e-3)
    assert res.parameters == 4


# ---- (2) a payload already swinging, watched before the step ----------------------------------


def test_initial_swing_with_a_pre_roll_is_estimated():
    swing = 6.0
    r0, v0 = swing * math.cos(2.0), swing * WN * math.sin(2.0)  # at t[0] = -0.5 s
    t, r, trolley = step_log("absolute", start=-0.5, r0=r0, v0=v0)
    assert t[0] == -0.5 and 0.0 in t and trolley[0] == 0.0
    res = swayless.identify(t, r + 55.0, trolley, damping="absolute", initial_state="estimate")
    assert res.valid
    assert abs(res.wn - WN) <= 1e-4 * WN
    assert res.initial_position == pytest.approx(r0, abs=1e-3)
    assert res.initial_velocity == pytest.approx(v0, abs=1e-2)
    assert res.offset == pytest.approx(55.0, abs=1e-3)
    # the same log read as "at rest at t[0]" is the wrong model: a visibly worse fit
    wrong = swayless.identify(t, r + 55.0, trolley, damping="absolute", initial_state="rest")
    assert not wrong.valid or wrong.noise_std > 1e3 * max(res.noise_std, 1e-9)


def test_detect_keeps_the_swing_only_where_the_log_shows_one():
    rng = np.random.default_rng(3)
    swing = 6.0
    r0, v0 = swing * math.cos(2.0), swing * WN * math.sin(2.0)
    for amplitude, expect in ((1.0, True), (0.0, False)):
        t, r, trolley = step_log("absolute", start=-0.5, r0=amplitude * r0, v0=amplitude * v0)
        y = r + 55.0 + rng.normal(0.0, 0.5, t.size)
        res = swayless.identify(t, y, trolley, damping="absolute", initial_state="detect")
        assert res.valid and res.initial_state_estimated is expect
        fixed = swayless.identify(t, y, trolley, damping="absolute", initial_state="estimate" if expect else "rest")
        # the model detect chose, fitted from another start (the other model's wn): the same minimum
        assert abs(res.wn - fixed.wn) <= 1e-3 * res.wn_std and res.samples == fixed.samples
        assert abs(res.wn - WN) <= 3 * res.wn_std


def test_window_keeps_only_the_samples_inside():
    t, r, trolley = step_log("absolute", start=-0.2, stop=0.8)
    res = swayless.identify(t, r, trolley, damping="absolute", window=(0.0, 0.6))
    assert res.samples == 181 and res.valid
    assert abs(res.wn - WN) <= 1e-4 * WN


# ---- (3) 1 mm noise: efficient and honest ------------------------------------------------------


def test_noise_errors_match_the_cramer_rao_bound_and_intervals_cover():
    sigma, offset, runs = 1.0, 55.0, 200
    t, r, trolley = step_log("absolute")  # 300 Hz, 0.6 s
    options = dict(damping="absolute", initial_state="rest", offset_known=False)
    crlb = swayless.identify_cramer_rao_bound(t, trolley, wn=WN, zeta=ZETA, sigma=sigma, offset=offset, **options)
    # A velocity step from rest with absolute damping is the paper's model: the
    # driven-mode bound equals the analytic one of (wn, zeta, offset).
    analytic = swayless.cramer_rao_bound(t, WN, ZETA, V, sigma, damping=True, offset=True)
    assert crlb.wn_std == pytest.approx(analytic.wn_std, rel=1e-6)
    assert crlb.zeta_std == pytest.approx(analytic.zeta_std, rel=1e-6)
    assert crlb.offset_std == pytest.approx(analytic.offset_std, rel=1e-6)

    rng = np.random.default_rng(2026)
    errors, covered = [], 0
    for _ in range(runs):
        y = r + offset + sigma * rng.standard_normal(t.size)
        res = swayless.identify(t, y, trolley, **options)
        assert res.valid, res
        e = res.wn - WN
        errors.append(e)
        covered += abs(e) <= 1.96 * res.wn_std
    std = float(np.std(errors))
    assert abs(std / crlb.wn_std - 1) <= 0.2, (std, crlb.wn_std)
    assert 0.90 <= covered / runs <= 0.99, covered


# ---- (4) bad input -----------------------------------------------------------------------------


T, R, X = step_log("absolute")


@pytest.mark.parametrize(
    "args, match",
    [
        ((T, R[:-1], X), "t and relative must have the same length, got 181 and 180"),
        ((T, R, X[:-1]), "t and trolley must have the same length, got 181 and 180"),
        ((T[:1], R[:1], X[:1]), "need at least"),
        ((T, np.where(np.arange(T.size) == 3, np.nan, R), X), r"relative\[3\]"),
        ((T, R, np.where(np.arange(T.size) == 5, np.inf, X)), r"trolley\[5\]"),
        ((T[::-1], R, X), r"times\[1\]"),
        ((np.stack([T, T]), R, X), "t must be a 1-D array"),
    ],
)
def test_bad_arrays_raise_value_error(args, match):
    with pytest.raises(ValueError, match=match):
        swayless.identify(*args)


def test_bad_options_raise_value_or_type_error():
    with pytest.raises(
        ValueError, match=r"damping must be 'auto', 'estimate', 'absolute', 'relative' or 'midpoint', got 'air'"
    ):
        swayless.identify(T, R, X, damping="air")
    with pytest.raises(ValueError, match=r"got 'free'"):
        swayless.identify(T, R, X, damping="free")
    with pytest.raises(ValueError, match=r"initial_state must be 'rest', 'estimate' or 'detect', got 'moving'"):
        swayless.identify(T, R, X, initial_state="moving")
    with pytest.raises(TypeError, match="damping must be the string"):
        swayless.identify(T, R, X, damping=1)
    with pytest.raises(ValueError, match="known damping ratio must be in"):
        swayless.identify(T, R, X, known_damping=1.5)
    with pytest.raises(ValueError, match="max_iterations"):
        swayless.identify(T, R, X, max_iterations=0)
    with pytest.raises(ValueError, match=r"second_mode_share must be 'chain' or 'free', got 'loose'"):
        swayless.identify(T, R, X, second_mode="on", second_mode_share="loose")
    with pytest.raises(ValueError, match=r"second_mode_decay must be 'tied' or 'free', got 'fast'"):
        swayless.identify(T, R, X, second_mode="on", second_mode_decay="fast")
    with pytest.raises(TypeError, match="second_mode_decay must be the string"):
        swayless.identify(T, R, X, second_mode_decay=1)
    # both shares are accepted; on this single-mode log 'off' and 'automatic' agree whichever
    for share in ("chain", "free"):
        assert swayless.identify(T, R, X, second_mode_share=share).valid
    with pytest.raises(ValueError, match=r"window\[1\] must be >= window\[0\]"):
        swayless.identify(T, R, X, window=(0.5, 0.1))
    with pytest.raises(ValueError, match=r"window\[0\] must be finite"):
        swayless.identify(T, R, X, window=(math.nan, 0.1))
    with pytest.raises(ValueError, match="inside the window"):
        swayless.identify(T, R, X, window=(10.0, 11.0))
    with pytest.raises(TypeError, match="must hold real numbers"):
        swayless.identify(["a"] * 3, R[:3], X[:3])


def test_unknown_keyword_is_the_usual_type_error():
    with pytest.raises(TypeError, match=r"^identify\(\) got an unexpected keyword argument 'xyz'$"):
        swayless.identify(T, R, X, xyz=1)
    with pytest.raises(TypeError, match=r"^identify_cramer_rao_bound\(\) got an unexpected keyword argument 'xyz'$"):
        swayless.identify_cramer_rao_bound(T, X, wn=WN, zeta=ZETA, sigma=1.0, xyz=1)
    with pytest.raises(TypeError):
        swayless.identify(T, R, X, "absolute")  # the options are keyword-only


def test_bound_rejects_bad_truth_and_a_motion_without_information():
    kw = dict(wn=WN, zeta=ZETA, sigma=1.0)
    for bad, match in [(dict(wn=-1.0), "wn"), (dict(zeta=1.0), "zeta"), (dict(sigma=0.0), "sigma"),
                       (dict(scale=0.0), "scale"), (dict(damping="air"), "'air'")]:
        with pytest.raises(ValueError, match=match):
            swayless.identify_cramer_rao_bound(T, X, **{**kw, **bad})
    with pytest.raises(ValueError, match="same length"):
        swayless.identify_cramer_rao_bound(T, X[:-1], **kw)
    # the trolley never moves and the payload hangs still: nothing to identify
    with pytest.raises(ValueError, match="singular"):
        swayless.identify_cramer_rao_bound(T, np.zeros_like(T), initial_state="rest", **kw)


# ---- (5) value semantics --------------------------------------------------------------------------

FIELDS = {
    "wn", "zeta", "wn_std", "zeta_std", "wn_zeta_correlation", "offset", "offset_std", "scale", "scale_std",
    "initial_position", "initial_velocity", "initial_state_estimated", "noise_std", "samples", "parameters",
    "iterations", "damping_clamped",
    "status", "outliers", "unclamped_zeta", "unclamped_wn_std", "wn_input_damping_sensitivity",
    "zeta_input_damping_sensitivity", "damping_bias_bound", "input_damping", "input_damping_std",
    "input_damping_fraction", "input_damping_fraction_std", "unclamped_input_damping", "input_damping_estimated",
    "input_damping_clamped", "second_mode", "second_wn", "second_wn_std", "second_zeta", "second_zeta_std",
    "second_decay_free", "first_mode_share",
    "first_mode_share_std", "share_from_frequencies", "second_mode_statistic", "second_mode_p_value",
    "latency", "latency_std", "latency_estimated", "latency_statistic", "residual_whiteness_statistic",
    "residual_whiteness_lags", "residual_whiteness_p_value",
}


def noisy_result(seed=1):
    y = R + 55.0 + np.random.default_rng(seed).standard_normal(T.size)
    return swayless.identify(T, y, X, damping="absolute")


def test_result_repr_eq_pickle_to_dict():
    res = noisy_result()
    text = repr(res)
    assert text.startswith("IdentifyResult(wn=") and text.endswith("status='ok')") and "offset=" in text
    assert "\n" not in text and len(text) < 400
    back = pickle.loads(pickle.dumps(res))
    assert type(back) is swayless.IdentifyResult and back is not res
    assert back == res and not (back != res) and repr(back) == repr(res)
    assert copy.deepcopy(res) == res
    assert noisy_result() == res  # computed afresh
    assert noisy_result(seed=2) != res
    assert res != "something else" and res != None  # noqa: E711
    with pytest.raises(TypeError):
        hash(res)
    d = res.to_dict()
    assert set(d) == FIELDS
    back_d = json.loads(json.dumps(d))  # plain values, status as its identifier; NaN: not fitted
    assert set(back_d) == set(d)
    for k, v in d.items():
        assert back_d[k] == v or (math.isnan(v) and math.isnan(back_d[k])), k
    assert d["status"] == "ok" and isinstance(d["samples"], int)
    assert d["parameters"] == 5  # wn, zeta, r(t0), r'(t0), offset
    for k, v in d.items():
        assert v == getattr(res, k) or (math.isnan(v) and math.isnan(getattr(res, k))), k
    with pytest.raises(AttributeError):
        res.wn = 1.0  # read-only


def test_an_invalid_result_pickles_with_its_status():
    # no excitation: the trolley stands still and the payload hangs still
    res = swayless.identify(T, np.zeros_like(T), np.zeros_like(T), initial_state="rest")
    assert not res.valid and res.status in ("no_excitation", "not_converged")
    back = pickle.loads(pickle.dumps(res))
    assert back == res and back.status == res.status and back.valid is False


# ---- (6) outliers, the clamped damping -----------------------------------------------------------


def test_outlier_threshold_drops_the_glitches_and_only_them():
    rng = np.random.default_rng(11)
    y = R + 55.0 + 0.5 * rng.standard_normal(T.size)
    glitched = y.copy()
    glitched[[40, 90, 140]] += [25.0, -25.0, 25.0]
    clean = swayless.identify(T, y, X, damping="absolute", initial_state="rest")
    plain = swayless.identify(T, glitched, X, damping="absolute", initial_state="rest")
    robust = swayless.identify(T, glitched, X, damping="absolute", initial_state="rest", outlier_threshold=4.5)
    assert plain.outliers == 0 and clean.outliers == 0  # off by default: identify() unchanged
    assert robust.valid and robust.outliers == 3 and robust.samples == T.size - 3
    assert abs(robust.wn - clean.wn) <= 0.2 * clean.wn_std
    assert plain.noise_std > 2 * clean.noise_std
    assert "outliers=3" in repr(robust)
    with pytest.raises(ValueError, match="outlier_threshold"):
        swayless.identify(T, y, X, outlier_threshold=float("nan"))


def test_a_clamped_damping_keeps_wn_and_widens_its_std():
    # zeta = 0.01 with 1 mm noise: zeta_hat < 0 in a good share of the runs
    rng = np.random.default_rng(7)
    seen = 0
    for _ in range(40):
        y = R + 55.0 + rng.standard_normal(T.size)
        res = swayless.identify(T, y, X, damping="absolute", initial_state="rest")
        assert res.valid
        if res.damping_clamped:
            seen += 1
            assert res.zeta == 0.0 and res.unclamped_zeta < 0.0
            assert res.wn_std > res.unclamped_wn_std  # |correlation| > 0: widened
        else:
            assert res.zeta == res.unclamped_zeta and res.wn_std == res.unclamped_wn_std
    assert seen >= 5


def test_the_residual_test_flags_what_the_model_leaves_out():
    # white noise on the rig simulated here: the Ljung-Box test passes (0.1 % level);
    # the same log with a 12 Hz transient the one-mode fit leaves out: flagged
    rng = np.random.default_rng(11)
    transient = 8.0 * np.exp(-6.0 * T) * np.sin(2 * math.pi * 12.0 * T) * (T > 0)
    flagged_white, flagged_transient = 0, 0
    for _ in range(20):
        noise = 0.5 * rng.standard_normal(T.size)
        white = swayless.identify(T, R + 55.0 + noise, X, damping="absolute", initial_state="rest")
        left_out = swayless.identify(T, R + 55.0 + transient + noise, X, damping="absolute", initial_state="rest")
        assert white.ok and left_out.ok
        assert white.residual_whiteness_lags == 10 and 0.0 <= white.residual_whiteness_p_value <= 1.0
        assert white.residual_white == (white.residual_whiteness_p_value >= 1e-3)
        flagged_white += not white.residual_white
        flagged_transient += not left_out.residual_white
    assert flagged_white <= 1 and flagged_transient == 20
    # too few samples for the test: not computed, called white
    short = swayless.identify(T[:7], R[:7], X[:7], damping="absolute", initial_state="rest", known_damping=ZETA,
                              offset_known=True)
    assert short.residual_whiteness_lags == 0 and math.isnan(short.residual_whiteness_p_value)
    assert short.residual_white


def test_a_held_midpoint_carries_its_bias_bound_in_wn_std():
    # damping not declared (the default 'midpoint'): the interval includes the
    # largest shift a beta anywhere in [0, 2 zeta wn] could cause; declared: none
    y = R + 55.0 + np.random.default_rng(3).standard_normal(T.size) * 0.5
    held = swayless.identify(T, y, X, initial_state="rest")
    assert held.valid and held.input_damping_fraction == 0.5
    assert held.damping_bias_bound > 0 and np.isfinite(held.wn_input_damping_sensitivity)
    assert np.isfinite(held.zeta_input_damping_sensitivity)
    assert held.wn_std > held.unclamped_wn_std
    declared = swayless.identify(T, y, X, damping="absolute", initial_state="rest")
    assert declared.damping_bias_bound == 0 and np.isnan(declared.wn_input_damping_sensitivity)


# ---- (7) the damping mechanism estimated ('estimate', 'auto') -------------------------------------


def moves_log(beta_fraction, duration=6.0, rate=150.0):
    """Drive moves: +-120 mm/s for 1 s, 0.5 s dwell, there and back, from rest at t = 0."""
    t = grid(rate, 0.0, duration)
    phase = np.mod(t, 3.0)
    velocity = np.where(phase < 1.0, 120.0, 0.0) - np.where((phase >= 1.5) & (phase < 2.5), 120.0, 0.0)
    trolley = np.concatenate([[0.0], np.cumsum(velocity[:-1] * np.diff(t))])
    return t, simulate(t, trolley, WN, ZETA, beta_fraction), trolley


@pytest.mark.parametrize("beta_fraction", [0.0, 0.5, 1.0])
def test_estimate_recovers_beta_on_a_long_log(beta_fraction):
    t, r, trolley = moves_log(beta_fraction)
    for damping in ("estimate", "auto"):
        res = swayless.identify(t, r + 55.0, trolley, damping=damping, initial_state="rest")
        assert res.valid and res.input_damping_estimated, (damping, res)
        assert abs(res.wn - WN) <= 1e-4 * WN
        assert abs(res.input_damping_fraction - beta_fraction) <= 0.01
        assert 0.0 <= res.input_damping <= 2 * res.zeta * res.wn
        assert res.parameters == 4  # wn, zeta, offset, beta


def test_auto_is_the_midpoint_on_a_short_step_and_the_default():
    t, r, trolley = step_log("absolute")
    rng = np.random.default_rng(3)
    for _ in range(10):
        y = r + 55.0 + 0.5 * rng.standard_normal(t.size)
        auto = swayless.identify(t, y, trolley, initial_state="rest")  # damping='auto' by default
        midpoint = swayless.identify(t, y, trolley, damping="midpoint", initial_state="rest")
        assert not auto.input_damping_estimated and auto == midpoint
        assert auto.input_damping_fraction == 0.5 and auto.input_damping_std == 0.0
    # the bound of 'auto' is the midpoint's there; 'estimate' costs ~20x on wn
    kw = dict(wn=WN, zeta=ZETA, sigma=0.5, initial_state="rest", offset=55.0)
    auto = swayless.identify_cramer_rao_bound(t, trolley, **kw)
    midpoint = swayless.identify_cramer_rao_bound(t, trolley, damping="midpoint", **kw)
    free = swayless.identify_cramer_rao_bound(t, trolley, damping="estimate", input_damping_fraction=1.0, **kw)
    assert auto.wn_std == midpoint.wn_std
    assert free.wn_std > 10 * midpoint.wn_std
    with pytest.raises(ValueError, match="input_damping_fraction"):
        swayless.identify_cramer_rao_bound(t, trolley, damping="estimate", input_damping_fraction=2.0, **kw)


def test_estimate_with_noise_is_near_its_bound_on_a_long_log():
    t, r, trolley = moves_log(1.0)
    bound = swayless.identify_cramer_rao_bound(
        t, trolley, wn=WN, zeta=ZETA, sigma=1.0, damping="estimate", initial_state="rest", offset=55.0,
        input_damping_fraction=1.0,
    )
    rng = np.random.default_rng(5)
    errors = []
    for _ in range(60):
        res = swayless.identify(t, r + 55.0 + rng.standard_normal(t.size), trolley, initial_state="rest")
        assert res.valid and res.input_damping_estimated
        errors.append(res.wn - WN)
    rmse = float(np.sqrt(np.mean(np.square(errors))))
    # 60 runs: the sample RMSE of an efficient estimator is within +-25 % of its bound
    # with probability > 0.99 (chi-square with 60 degrees of freedom)
    assert 0.75 * bound.wn_std <= rmse <= 1.25 * bound.wn_std


# ---- (6) a fast transient: a second mode with its own decay -------------------------------------

def _transient_log(noise, seed, delay=0.04):
    """A delayed 150 mm/s step into a 3.262 rad/s swing (gain 0.95) and an 84 rad/s
    transient (zeta 0.07, gain 10), 100 Hz over half a period: the analytic response,
    written here."""
    t = np.arange(-50, 97) / 100.0
    def mode(w, z):
        s = np.clip(t - delay, 0, None)
        wd = w * math.sqrt(1 - z * z)
        return -150.0 / wd * np.exp(-z * w * s) * np.sin(wd * s)
    y = 0.95 * mode(3.262, 0.003) + 10.0 * mode(84.0, 0.07) + 1.5
    y = y + noise * np.random.default_rng(seed).standard_normal(t.size)
    return t, y, 150.0 * np.clip(t, 0, None)


def test_a_fast_transient_is_fitted_with_its_own_decay():
    t, y, trolley = _transient_log(0.0, 1)
    kw = dict(damping="relative", initial_state="rest", second_mode="on", second_mode_share="free", latency=0.04)
    r = swayless.identify(t, y, trolley, second_mode_decay="free", **kw)
    assert r.valid and r.second_mode and r.second_decay_free
    assert r.wn == pytest.approx(3.262, rel=1e-6) and r.second_wn == pytest.approx(84.0, rel=1e-6)
    assert r.second_zeta == pytest.approx(0.07, rel=1e-6) and r.second_zeta_std >= 0
    assert r.scale == pytest.approx(10.95, rel=1e-6) and r.first_mode_share == pytest.approx(0.95 / 10.95, rel=1e-6)
    tied = swayless.identify(t, y, trolley, second_mode_decay="tied", scale_known=False, **kw)
    assert not tied.second_decay_free and tied.second_zeta_std == 0
    assert tied.noise_std > 100 * max(r.noise_std, 1e-9)  # a tied decay cannot follow it


def test_the_transient_with_the_latency_estimated():
    t, y, trolley = _transient_log(0.4, 2)
    r = swayless.identify(t, y, trolley, damping="relative", initial_state="rest", second_mode="automatic",
                          second_mode_decay="free", latency_fit="automatic")
    assert r.valid and r.second_decay_free and r.latency_estimated
    assert abs(r.latency - 0.04) <= 3 * r.latency_std + 1e-3
    assert abs(r.wn - 3.262) <= 3 * r.wn_std  # 0.11 % off, sigma 0.14 %
    one = swayless.identify(t, y, trolley, damping="relative", initial_state="rest", latency_fit="automatic")
    assert abs(one.wn / 3.262 - 1) > 0.005  # one mode is pulled by the transient (1.2 % here)
