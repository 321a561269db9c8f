"""The real-time shaper (Algorithm 1) through Python."""
import math

import numpy as np
import pytest

import swayless
from conftest import PAPER_K, PAPER_VMAX, PAPER_WINDOW, PAPER_WN, PAPER_XF, PAPER_ZETA

P = swayless.ShaperPhase


def paper_shaper(**kw):
    args = dict(K=PAPER_K, v_max=PAPER_VMAX, distance=PAPER_XF, window=PAPER_WINDOW, preset="paper")
    args.update(kw)
    return swayless.Shaper(**args)


def closed_loop(shaper, plant, rate=100.0):
    """The closed loop of simulate_maneuver written in Python with per-sample update()."""
    h = 1.0 / rate
    t, command, rows = 0.0, 0.0, []
    for k in range(100000):
        if k > 0:
            t_next = k * h
            if shaper.phase in (P.shaping, P.finished):
                plant.follow(shaper.schedule(), [t_next])
            else:
                plant.advance(t_next - plant.time, command)
            t = t_next
        x = plant.payload_position
        command, phase = shaper.update(t, x)
        rows.append((t, x, command, int(phase)))
        if phase in (P.finished, P.faulted) or (phase == P.shaping and t >= shaper.switch_times[-1]):
            break
    return [np.array(c) for c in zip(*rows)]


def test_closed_loop_in_python_matches_simulate_maneuver_bit_for_bit():
    sh = paper_shaper()
    t, x, cmd, _ = closed_loop(sh, swayless.LinearModePlant(PAPER_WN, PAPER_ZETA))
    r = swayless.simulate_maneuver("linear", PAPER_WN, PAPER_ZETA, window=PAPER_WINDOW, sample_rate=100, record=True,
                                   preset="paper")
    n = len(t)
    assert n == len(r.trace.t)
    assert np.array_equal(t, r.trace.t)
    assert np.array_equal(x, r.trace.payload)
    assert np.array_equal(cmd, r.trace.command)
    assert np.array_equal(sh.switch_times, r.switch_times)
    assert sh.lock_info.estimate.wn == r.lock.estimate.wn


def test_paper_simulation_lock():
    sh = paper_shaper()
    t, x, cmd, phase = closed_loop(sh, swayless.LinearModePlant(PAPER_WN, PAPER_ZETA))
    info = sh.lock_info
    assert info.locked and info.fault == swayless.ShaperFault.none and info.extra_periods == 0
    assert info.time == pytest.approx(0.45)
    assert abs(info.estimate.wn / PAPER_WN - 1) <= 1e-5
    assert abs(info.estimate.zeta / PAPER_ZETA - 1) <= 1e-4
    assert info.filter.T == pytest.approx(0.50252, abs=1e-5)
    assert info.filter.A1 * PAPER_VMAX == pytest.approx(122.5435, abs=5e-3)
    np.testing.assert_allclose(sh.velocities / PAPER_VMAX, [0.25, 0.25 + info.filter.A1, 1, 0.75, 0.75 - info.filter.A1])
    prof = sh.schedule()
    np.testing.assert_array_equal(prof.switch_times, sh.switch_times)
    assert prof.distance == pytest.approx(PAPER_XF)
    assert cmd[0] == PAPER_K * PAPER_VMAX and phase[0] == P.identifying
    assert sh.phase == P.finished or sh.phase == P.shaping
    assert sh.first_step_velocity == 60.0
    assert sh.window == PAPER_WINDOW and sh.K == PAPER_K and sh.known_damping is None
    assert sh.late_lock == swayless.LateLockPolicy.postpone


def test_run_equals_update_bit_for_bit():
    # open-loop data: the plant's response to the first step (the lock happens at 0.45 s)
    t = np.arange(0, 400) / 100.0
    x = swayless.LinearModePlant(PAPER_WN, PAPER_ZETA).follow(swayless.Profile([1e6], [60.0]), t).payload
    a = paper_shaper()
    v, ph = a.run(t, x)
    b = paper_shaper()
    out = [b.update(ti, xi) for ti, xi in zip(t, x)]
    assert np.array_equal(v, np.array([o[0] for o in out]))
    assert np.array_equal(ph, np.array([int(o[1]) for o in out]))
    assert ph.dtype == np.int8
    assert np.array_equal(a.switch_times, b.switch_times)
    assert set(np.unique(ph)) == {int(P.identifying), int(P.shaping), int(P.finished)}
    # velocity_at vectorized == scalar
    tt = np.linspace(0, 5, 501)
    assert np.array_equal(a.velocity_at(tt), np.array([a.velocity_at(float(s)) for s in tt]))
    a.reset()
    assert a.phase == P.identifying and a.lock_info.locked is False


def test_known_damping_shaper_and_rejected_samples():
    sh = paper_shaper(known_damping=0.1)
    assert sh.known_damping == 0.1
    sh.update(0.0, 0.0)
    v, phase = sh.update(math.nan, 0.0)
    assert v == 60.0 and phase == P.identifying and sh.rejected_samples == 1
    t, x, _, _ = closed_loop(paper_shaper(known_damping=0.1), swayless.LinearModePlant(PAPER_WN, PAPER_ZETA))
    assert x[-1] != 0


def test_late_lock_postpone_and_stop():
    # window ends after T = 0.5025 s: the paper's failure case
    post = paper_shaper(window=(0.35, 0.6))
    closed_loop(post, swayless.LinearModePlant(PAPER_WN, PAPER_ZETA))
    assert post.lock_info.extra_periods == 1 and post.fault == swayless.ShaperFault.none
    assert post.lock_info.filter.extra_periods == 1
    stop = paper_shaper(window=(0.35, 0.6), late_lock="stop")
    _, _, cmd, phase = closed_loop(stop, swayless.LinearModePlant(PAPER_WN, PAPER_ZETA))
    assert stop.phase == P.faulted and stop.fault == swayless.ShaperFault.late_first_switch
    assert "already in the past" in stop.fault_message
    assert cmd[-1] == 0.0 and phase[-1] == P.faulted
    assert stop.lock_info.filter is None
    with pytest.raises(RuntimeError, match="no schedule"):
        stop.schedule()
    assert swayless.Shaper(late_lock=swayless.LateLockPolicy.stop).late_lock == swayless.LateLockPolicy.stop


def test_schedule_before_lock_raises():
    with pytest.raises(RuntimeError, match="no schedule"):
        paper_shaper().schedule()


@pytest.mark.parametrize(
    "kwargs, exc, match",
    [
        (dict(K=0.0), ValueError, r"first-step gain K must be in \(0, 1\]"),
        (dict(K=1.5), ValueError, "first-step gain"),
        (dict(v_max=-1.0), ValueError, "v_max must be positive"),
        (dict(distance=0.0), ValueError, "distance must be finite and non-zero"),
        (dict(window=(0.5, 0.4)), ValueError, "window_end must be after window_start"),
        (dict(window=(-0.1, 0.4)), ValueError, "window_start must be >= 0"),
        (dict(known_damping=1.2), ValueError, "known damping ratio must be in"),
        (dict(max_extra_periods=-1), ValueError, r"max_extra_periods must be in \[0, 1000\]"),
        (dict(distance=50.0), ValueError, "must last longer than the identification window"),
        (dict(late_lock="later"), ValueError, "late_lock must be 'postpone', 'stop' or 'reschedule'"),
        (dict(late_lock=1), TypeError, "late_lock must be"),
        (dict(window=(0.1, 0.2, 0.3)), TypeError, ""),
        (dict(window=0.4), TypeError, ""),
        (dict(unknown=1), TypeError, "unexpected keyword argument 'unknown'"),
    ],
)
def test_shaper_errors(kwargs, exc, match):
    with pytest.raises(exc, match=match):
        paper_shaper(**kwargs)


def test_shaper_positional_arguments_are_refused():
    with pytest.raises(TypeError):
        swayless.Shaper(0.25, 240.0, 600.0)


def test_shaper_run_bad_arrays():
    sh = paper_shaper()
    with pytest.raises(ValueError, match="same length"):
        sh.run(np.zeros(3), np.zeros(2))
    with pytest.raises(ValueError, match="1-D"):
        sh.run(np.zeros((2, 2)), np.zeros((2, 2)))
    with pytest.raises(TypeError):
        sh.run(["x"], [1.0])
    with pytest.raises(TypeError):
        sh.update("0.1", 0.0)


def test_safety_settings_are_keywords_and_properties():
    sh = swayless.Shaper(sample_timeout=0.5, max_relative_std=0.1, max_consecutive_rejected=5,
                         identification_travel_limit=0.4)
    assert sh.sample_timeout == 0.5
    assert sh.max_relative_std == 0.1
    assert sh.max_consecutive_rejected == 5
    assert sh.identification_travel_limit == 0.4
    assert sh.identification_deadline == pytest.approx(0.4 * 600 / 60)
    with pytest.raises(ValueError, match="sample_timeout"):
        swayless.Shaper(sample_timeout=0.0)
    with pytest.raises(ValueError, match="max_consecutive_rejected"):
        swayless.Shaper(max_consecutive_rejected=0)
    with pytest.raises(ValueError, match="identification_travel_limit"):
        swayless.Shaper(identification_travel_limit=1.5)


def test_lost_samples_stop_the_move():
    sh = swayless.Shaper()
    t = np.arange(0, 20, 1 / 300.0)
    x = np.full(t.size, np.nan)
    x[0] = 0.0
    v, phase = sh.run(t, x)
    assert np.all(np.isfinite(v))
    assert sh.phase == swayless.ShaperPhase.faulted
    assert sh.fault == swayless.ShaperFault.sample_timeout
    stopped = np.flatnonzero(phase == int(swayless.ShaperPhase.faulted))[0]
    assert t[stopped] <= 0.2 + 1 / 300.0 + 1e-9
    assert np.all(v[stopped:] == 0.0)


def test_garbage_is_not_shaped_on():
    sh = swayless.Shaper(window=(0.35, 0.6))
    t = np.arange(0, 0.7, 1 / 300.0)
    x = np.random.default_rng(3).normal(0.0, 1e6, t.size)
    v, _ = sh.run(t, x)
    assert sh.fault == swayless.ShaperFault.estimate_too_uncertain
    assert sh.fault_message.startswith("the identified natural frequency is too uncertain")
    assert v[-1] == 0.0


def test_simulate_maneuver_sizes_the_fit_for_the_rate():
    r = swayless.simulate_maneuver("linear", 4.273, 0.01, sample_rate=20000.0, window=(0.35, 0.6), record=False)
    assert r.lock.refined.samples >= 12000  # the whole window, not the first 4096
    assert r.lock.estimate.wn == pytest.approx(4.273, rel=1e-6)
    with pytest.raises(ValueError, match="capacity"):
        swayless.simulate_maneuver("linear", 4.273, 0.01, sample_rate=1e7, window=(0.35, 0.6), record=False)


# ---- real rigs: drive limit, damping mechanism, pre-roll, initial swing, measured trolley ----

def _rk4_step(f, t0, y, h):
    """One RK4 step of y' = f(t, y) from t0 (the ends nudged inside the step: the command may jump there)."""
    k1 = f(t0 + 1e-12, y)
    k2 = f(t0 + h / 2, y + h / 2 * k1)
    k3 = f(t0 + h / 2, y + h / 2 * k2)
    k4 = f(t0 + h - 1e-12, y + h * k3)
    return y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def _rig_until_lock(shaper, wn=4.273, zeta=0.01, beta_fraction=1.0, r0=0.0, v0=0.0, rate=300.0, with_trolley=False):
    """Samples of a driven mode integrated here by RK4 (x'' + 2a x' + wn^2 (x - xi) = (2a - b) v), the
    trolley following the shaper's command, until the shaper locks."""
    a, b = zeta * wn, 2 * beta_fraction * zeta * wn
    x, dx, xi, t = r0, v0, 0.0, 0.0
    h_sample, sub = 1.0 / rate, 20
    for k in range(1, 100000):
        h = h_sample / sub
        for i in range(sub):
            t0 = t + i * h

            def f(tt, y):
                v = shaper.velocity_at(tt)
                return np.array([y[1], -2 * a * y[1] - wn * wn * (y[0] - y[2]) + (2 * a - b) * v, v])

            x, dx, xi = _rk4_step(f, t0, np.array([x, dx, xi]), h)
        t = k * h_sample
        _, phase = shaper.update(t, x, xi) if with_trolley else shaper.update(t, x)
        if phase != P.identifying:
            return phase
    return shaper.phase


def test_real_rig_keywords_and_properties():
    sh = swayless.Shaper(drive_acceleration=1000.0, damping="relative", pre_roll=0.4, initial_state="detect")
    assert sh.drive_acceleration == 1000.0 and sh.damping == "relative"
    assert sh.pre_roll == 0.4 and sh.initial_state == "detect"
    assert sh.ramp_time == pytest.approx(240.0 / 1000.0)
    # 0 during the pre-roll, then the first step ramps at the drive's limit: 60 mm/s over 0.06 s
    assert sh.first_ramp_time == pytest.approx(60.0 / 1000.0)
    assert sh.velocity_at(0.3) == 0.0
    assert sh.velocity_at(0.4 + 0.03) == pytest.approx(30.0)
    assert sh.velocity_at(0.4 + 0.12) == pytest.approx(60.0)
    assert sh.commanded_trolley_position(np.array([0.4, 1.0]))[1] == pytest.approx(60.0 * (0.6 - 0.03))
    # a slow drive (v_max / a above sharp_first_ramp_up_to) ramps the first step over ramp_time too
    slow = swayless.Shaper(drive_acceleration=150.0)
    assert slow.ramp_time == pytest.approx(1.6) and slow.first_ramp_time == slow.ramp_time
    assert swayless.Shaper(drive_acceleration=150.0, sharp_first_ramp_up_to=2.0).first_ramp_time == pytest.approx(0.4)
    with pytest.raises(ValueError, match="sharp_first_ramp_up_to"):
        swayless.Shaper(sharp_first_ramp_up_to=-1.0)
    d = swayless.Shaper()  # the default preset: the swing detected from idle samples, the damping from the data
    assert d.drive_acceleration is None and d.pre_roll == 0 and d.initial_state == "detect"
    p = swayless.Shaper(preset="paper")
    assert p.damping == "absolute" and p.initial_state == "rest"


@pytest.mark.parametrize("kw, words", [
    (dict(drive_acceleration=0.0), ["drive_acceleration", "got 0"]),
    (dict(pre_roll=-1.0), ["pre_roll", "-1"]),
    (dict(initial_state="estimate", preset="paper"), ["pre_roll", "estimate"]),
    (dict(damping="drag"), ["damping", "'drag'"]),
    (dict(initial_state="swinging", pre_roll=0.5), ["initial_state", "'swinging'"]),
])
def test_real_rig_keywords_are_validated(kw, words):
    with pytest.raises(ValueError) as e:
        swayless.Shaper(**kw)
    for w in words:
        assert w in str(e.value)


def test_command_latency_keeps_every_switch_after_the_lock_plus_the_latency():
    # The rig's default move: T^ = 2 pi / 4.273 / sqrt(1 - 0.01^2) = 1.4705 s; the
    # window ends at 0.6 s, so the TDF's first switch (T^/2 = 0.735 s) comes after
    # lock + 0.05 s, not after lock + 0.2 s: that latency postpones it by a period.
    for latency, extra in ((0.0, 0), (0.05, 0), (0.2, 1)):
        r = swayless.simulate_maneuver("linear", 4.273, 0.01, sample_rate=300.0, window=(0.35, 0.6),
                                       distance=1500.0, command_latency=latency, preset="paper")
        assert r.phase == P.finished
        assert r.switch_times[0] >= r.lock.time + latency
        assert r.lock.extra_periods == extra
        assert r.residual_amplitude < 1e-6
    assert swayless.Shaper(command_latency=0.05).command_latency == 0.05
    assert swayless.Shaper().command_latency == 0.0
    with pytest.raises(ValueError, match=r"command_latency.*-0\.01"):
        swayless.Shaper(command_latency=-0.01)


def test_ramped_drive_and_relative_damping_are_identified_exactly():
    sh = swayless.Shaper(drive_acceleration=2000.0, damping="relative", preset="paper")
    assert _rig_until_lock(sh, beta_fraction=0.0) == P.shaping
    lock = sh.lock_info
    assert lock.driven_model and lock.identified.valid
    assert abs(lock.estimate.wn / 4.273 - 1) < 3e-4
    # the sharp first ramp is cancelled by the designed switches (not a boxcar): residual at round-off
    assert not lock.swing_estimated and lock.swing_cancelled and lock.residual_swing < 1e-9
    assert pickle_roundtrip(lock) == lock


def test_unknown_scale_is_estimated_at_the_lock():
    sh = swayless.Shaper(scale_known=False)
    assert sh.scale_known is False and swayless.Shaper().scale_known is True
    assert _rig_until_lock(sh, with_trolley=True) == P.shaping
    lock = sh.lock_info
    assert lock.driven_model and lock.identified.valid
    assert lock.identified.scale == pytest.approx(1.0, abs=1e-3) and lock.identified.scale_std > 0
    assert abs(lock.estimate.wn / 4.273 - 1) < 3e-4


def test_initial_swing_is_estimated_from_the_pre_roll():
    sh = swayless.Shaper(pre_roll=0.5, initial_state="estimate")
    assert _rig_until_lock(sh, r0=5.0, with_trolley=True) == P.shaping
    lock = sh.lock_info
    assert lock.swing_estimated and lock.swing_cancelled
    assert lock.initial_swing == pytest.approx(5.0, rel=1e-3)
    assert abs(lock.estimate.wn / 4.273 - 1) < 3e-4
    s = sh.schedule()
    assert s.switch_times[0] == pytest.approx(0.5) and s.velocities[0] == 0.0  # the pre-roll
    assert s.distance == pytest.approx(600.0, abs=1e-9)


def test_run_with_trolley_is_update_per_sample():
    t = np.arange(1, 200) / 300.0
    x = 0.5 * np.sin(4 * t) + 60 * t
    xi = 60 * t
    a, b = swayless.Shaper(), swayless.Shaper()
    v, ph = a.run(t, x, trolley=xi)
    w = [b.update(ti, xi_, tr)[0] for ti, xi_, tr in zip(t, x, xi)]
    assert np.array_equal(v, np.array(w))
    with pytest.raises(ValueError):
        swayless.Shaper().run(t, x, trolley=xi[:-1])


def pickle_roundtrip(obj):
    import pickle
    return pickle.loads(pickle.dumps(obj))


def _two_mode_rig_until_lock(shaper, w1=4.34, w2=20.0, zeta1=0.01, rate=300.0):
    """The payload of a hook-and-payload chain: Gamma1 x1 + (1 - Gamma1) x2, each x_k a driven mode
    x'' + 2a x' + wk^2 (x - xi) = 0 (absolute damping: air drag on x') of the same decay rate a = zeta1 w1,
    with the chain's share Gamma1 = w2^2 / (w2^2 - w1^2); RK4, the trolley following the command."""
    a = zeta1 * w1
    g1 = w2 * w2 / (w2 * w2 - w1 * w1)
    y = np.zeros(5)  # x1, x1', x2, x2', xi
    t, h_sample, sub = 0.0, 1.0 / rate, 20

    def f(tt, s):
        v = shaper.velocity_at(tt)
        return np.array([s[1], -2 * a * s[1] - w1 * w1 * (s[0] - s[4]),
                         s[3], -2 * a * s[3] - w2 * w2 * (s[2] - s[4]), v])

    for k in range(1, 100000):
        h = h_sample / sub
        for i in range(sub):
            y = _rk4_step(f, t + i * h, y, h)
        t = k * h_sample
        _, phase = shaper.update(t, g1 * y[0] + (1 - g1) * y[2], y[4])
        if phase != P.identifying:
            return phase, g1
    return shaper.phase, g1


@pytest.mark.parametrize("share", ["chain", "free"])
def test_second_mode_share_reaches_the_lock_time_fit(share):
    sh = swayless.Shaper(second_mode="on", second_mode_share=share, preset="paper")
    assert sh.second_mode_share == share
    phase, g1 = _two_mode_rig_until_lock(sh)
    assert phase == P.shaping
    fit = sh.lock_info.identified
    assert fit.valid and fit.second_mode
    # chain: Gamma1 is w2^2 / (w2^2 - w1^2) of the fitted frequencies; free: a fitted linear parameter
    assert fit.share_from_frequencies == (share == "chain")
    # the log is the model (noise-free, RK4 at 6 kHz): both fits are exact to round-off
    assert fit.first_mode_share == pytest.approx(g1, rel=1e-9)
    assert fit.wn == pytest.approx(4.34, rel=1e-9) and fit.zeta == pytest.approx(0.01, rel=1e-7)
    assert fit.second_wn == pytest.approx(20.0, rel=1e-9)


def test_second_mode_decay_reaches_the_shaper_and_is_validated():
    assert swayless.Shaper().second_mode_decay == "tied"
    assert swayless.Shaper(second_mode_decay="free").second_mode_decay == "free"
    with pytest.raises(ValueError, match=r"second_mode_decay must be 'tied' or 'free', got 'loose'"):
        swayless.Shaper(second_mode_decay="loose")


def test_second_mode_share_is_validated():
    assert swayless.Shaper().second_mode_share == "chain"
    with pytest.raises(ValueError, match=r"second_mode_share must be 'chain' or 'free', got 'loose'"):
        swayless.Shaper(second_mode_share="loose")
