"""Plants, simulate_maneuver and the analysis helpers through Python."""
import copy
import math

import numpy as np
import pytest

import swayless
from conftest import PAPER_WN, PAPER_ZETA


def test_simulate_maneuver_paper_section_2b():
    r = swayless.simulate_maneuver(plant="linear", wn=PAPER_WN, zeta=PAPER_ZETA, K=0.25, v_max=240, distance=600,
                                   window=(0.35, 0.45), sample_rate=100, noise=0.0, interval_jitter=0.0, seed=1, record=True)
    assert r.phase == swayless.ShaperPhase.finished
    e = r.lock.estimate
    assert abs(e.wn / PAPER_WN - 1) <= 1e-5 and abs(e.zeta / PAPER_ZETA - 1) <= 1e-4
    assert r.lock.filter.T == pytest.approx(0.50252, abs=1e-5)
    assert r.final_trolley_position == pytest.approx(600, abs=1e-9)
    assert r.residual_amplitude < 1e-3  # mm, against ~40 mm for the pulse
    tr = r.trace
    assert len(tr) == len(tr.t) and tr.t.dtype == np.float64 and tr.status.dtype == np.int8
    for name in ("measured", "payload", "trolley", "command", "wn", "zeta", "condition"):
        assert getattr(tr, name).shape == tr.t.shape
    np.testing.assert_array_equal(tr.measured, tr.payload)  # no noise
    assert r.schedule.distance == pytest.approx(600)
    assert r.switch_times.shape == (5,) and r.velocities.shape == (5,)
    pulse_swing = swayless.residual_amplitude(swayless.LinearModePlant(PAPER_WN, PAPER_ZETA), swayless.pulse(600, 240))
    assert pulse_swing > 1000 * r.residual_amplitude


def test_simulate_maneuver_accepts_the_old_jitter_keyword_with_a_warning():
    kw = dict(sample_rate=300, noise=0.2, seed=7)
    new = swayless.simulate_maneuver("pendulum", 4.273, 0.0, interval_jitter=0.2, **kw)
    with pytest.warns(DeprecationWarning, match="interval_jitter"):
        old = swayless.simulate_maneuver("pendulum", 4.273, 0.0, jitter=0.2, **kw)
    assert old.lock.estimate.wn == new.lock.estimate.wn and old.end_time == new.end_time


def test_simulate_maneuver_pendulum_noise_jitter_and_plant_objects():
    r = swayless.simulate_maneuver("pendulum", 4.273, 0.0, sample_rate=300, noise=0.2, interval_jitter=0.2, seed=7,
                                   known_damping=0.0)
    assert r.phase == swayless.ShaperPhase.finished
    assert r.lock.estimate.zeta == 0.0
    assert r.lock.estimate.wn == pytest.approx(4.273, rel=0.05)
    assert not np.array_equal(r.trace.measured, r.trace.payload)
    r2 = swayless.simulate_maneuver("pendulum", 4.273, 0.0, sample_rate=300, noise=0.2, interval_jitter=0.2, seed=7,
                                    known_damping=0.0)
    assert np.array_equal(r.trace.measured, r2.trace.measured)  # seeded
    plant = swayless.PendulumPlant(4.273, 0.0)
    r3 = swayless.simulate_maneuver(plant, sample_rate=300, noise=0.2, interval_jitter=0.2, seed=7, known_damping=0.0)
    assert np.array_equal(r.trace.measured, r3.trace.measured)
    assert plant.time == 0.0  # the object passed in is copied, not advanced
    quiet = swayless.simulate_maneuver("linear", 4.0, 0.0, record=False)
    assert len(quiet.trace.t) == 0


@pytest.mark.parametrize(
    "kwargs, exc, match",
    [
        (dict(plant="linear", wn=0.0, zeta=0.1), ValueError, "natural frequency wn must be positive"),
        (dict(plant="linear", wn=1.0, zeta=1.0), ValueError, "damping ratio zeta must be in"),
        (dict(plant="linear"), ValueError, "wn and zeta are required"),
        (dict(plant="rope", wn=1.0, zeta=0.0), ValueError, "plant must be 'linear', 'pendulum'"),
        (dict(plant=3, wn=1.0, zeta=0.0), ValueError, "only with a plant name"),
        (dict(plant=3), TypeError, "plant must be"),
        (dict(plant="linear", wn=6.0, zeta=0.0, sample_rate=0.0), ValueError, "rate must be positive"),
        (dict(plant="linear", wn=6.0, zeta=0.0, noise=-1.0), ValueError, "noise must be >= 0"),
        (dict(plant="linear", wn=6.0, zeta=0.0, interval_jitter=1.0), ValueError, r"interval_jitter must be in \[0, 1\)"),
        (dict(plant="linear", wn=6.0, zeta=0.0, K=2.0), ValueError, "first-step gain"),
        (dict(plant="linear", wn=6.0, zeta=0.0, seed=-1), TypeError, ""),
    ],
)
def test_simulate_maneuver_errors(kwargs, exc, match):
    with pytest.raises(exc, match=match):
        swayless.simulate_maneuver(**kwargs)


def test_faulted_maneuver_reports_instead_of_moving():
    r = swayless.simulate_maneuver("linear", PAPER_WN, PAPER_ZETA, window=(0.35, 0.6), late_lock="stop",
                                   sample_rate=100)
    assert r.phase == swayless.ShaperPhase.faulted
    assert r.lock.fault == swayless.ShaperFault.late_first_switch
    assert r.schedule is None and r.switch_times.size == 0
    assert r.final_trolley_position == pytest.approx(60 * 0.6, rel=0.05)


def test_linear_plant_follow_matches_advance_and_closed_form():
    wn, zeta, v = 3.0, 0.05, 10.0
    a = swayless.LinearModePlant(wn, zeta)
    b = a.copy()
    t = np.linspace(0, 2, 201)
    tr = a.follow(swayless.Profile([10.0], [v]), t)
    assert tr.angle is None and tr.angular_velocity is None
    xs = []
    for ti in t:
        b.advance(ti - b.time, v)
        xs.append(b.payload_position)
    np.testing.assert_allclose(tr.payload, xs, rtol=0, atol=1e-12)
    np.testing.assert_allclose(tr.trolley, v * t, atol=1e-12)
    np.testing.assert_allclose(tr.relative, tr.payload - tr.trolley, atol=1e-12)
    # the error e = x - x_i of eq. 15 under constant v: e'' + 2 zeta wn e' + wn^2 e = -2 zeta wn v, e(0)=0, e'(0)=-v
    wd = wn * math.sqrt(1 - zeta**2)
    ep = -2 * zeta * v / wn
    z0, dz0 = -ep, -v
    z = np.exp(-zeta * wn * t) * (z0 * np.cos(wd * t) + (dz0 + zeta * wn * z0) / wd * np.sin(wd * t))
    np.testing.assert_allclose(tr.relative, ep + z, atol=1e-10)
    assert a.time == pytest.approx(2.0)
    c = copy.copy(a)
    c.advance(1.0, 0.0)
    assert a.time == pytest.approx(2.0) and c.time == pytest.approx(3.0)
    assert copy.deepcopy(a).time == a.time


def test_pendulum_small_angle_matches_linear():
    lin = swayless.LinearModePlant(4.273, 0.01)
    pen = swayless.PendulumPlant(4.273, 0.01, max_step=1e-4)
    assert pen.length == pytest.approx(9806.65 / 4.273**2)
    prof = swayless.pulse(1.0, 0.5)  # tiny move: small angles
    t = np.linspace(0, 4, 81)
    a, b = lin.follow(prof, t), pen.follow(prof, t)
    np.testing.assert_allclose(b.relative, a.relative, atol=2e-5 * np.abs(a.relative).max() + 1e-9)
    assert b.angle.shape == t.shape and b.angular_velocity.shape == t.shape


def test_plant_errors():
    with pytest.raises(ValueError, match="LinearModePlant: natural frequency wn must be positive"):
        swayless.LinearModePlant(-1.0, 0.0)
    with pytest.raises(ValueError, match="PendulumPlant: gravity must be positive"):
        swayless.PendulumPlant(1.0, 0.0, gravity=0.0)
    with pytest.raises(ValueError, match="max_step must be positive"):
        swayless.PendulumPlant(1.0, 0.0, max_step=-1.0)
    p = swayless.LinearModePlant(1.0, 0.0)
    prof = swayless.pulse(1.0, 1.0)
    with pytest.raises(ValueError, match="non-decreasing"):
        p.follow(prof, [0.2, 0.1])
    p.follow(prof, [0.5])
    with pytest.raises(ValueError, match="before the plant's time"):
        p.follow(prof, [0.1])
    with pytest.raises(ValueError, match="not finite"):
        p.follow(prof, [np.nan])
    with pytest.raises(ValueError, match="1-D"):
        p.follow(prof, np.ones((2, 2)))


def test_residual_amplitude_and_shaping_benefit():
    plant = swayless.LinearModePlant(4.273, 0.0)
    pulse_amp = swayless.residual_amplitude(plant, swayless.pulse(600, 240))
    shaped = swayless.residual_amplitude(plant, swayless.staircase(swayless.design_tdf(4.273, 0.0, 0.25), 600, 240))
    assert plant.time == 0.0
    # pulse: |2 (v/wn) sin(wn t_f / 2)|
    assert pulse_amp == pytest.approx(abs(2 * 240 / 4.273 * math.sin(4.273 * 2.5 / 2)), rel=1e-4)
    assert shaped < 1e-9 * pulse_amp + 1e-9
    pen_amp = swayless.residual_amplitude(swayless.PendulumPlant(4.273, 0.0), swayless.pulse(600, 240), observe=3.0)
    assert pen_amp == pytest.approx(pulse_amp, rel=0.02)
    with pytest.raises(ValueError, match="dt must be positive"):
        swayless.residual_amplitude(plant, swayless.pulse(600, 240), dt=0.0)
    with pytest.raises(TypeError, match="plant must be"):
        swayless.residual_amplitude("linear", swayless.pulse(600, 240))


def _rfft_amplitudes(x, gain):
    """numpy's reference: c |rfft(x)| / gain, c = 2 except at DC and Nyquist."""
    ref = np.abs(np.fft.rfft(x)) / gain
    n = len(x)
    ref[1:(n + 1) // 2] *= 2  # the Nyquist bin (n even) is not doubled
    return ref


def test_amplitude_spectrum():
    fs, n = 48.0, 480
    t = np.arange(n) / fs
    sig = 3.0 + 2.0 * np.sin(2 * np.pi * 0.7 * t)  # 0.7 Hz is bin 7
    f, a = swayless.amplitude_spectrum(sig, fs)
    assert f.shape == a.shape == (n // 2 + 1,)
    assert f[7] == pytest.approx(0.7)
    assert a[7] == pytest.approx(2.0, rel=1e-9) and a[0] == pytest.approx(3.0)
    _, a0 = swayless.amplitude_spectrum(sig, fs, remove_mean=True)
    assert a0[0] == pytest.approx(0.0, abs=1e-12)
    # agrees with numpy's FFT
    ref = np.abs(np.fft.rfft(sig)) / n
    ref[1:-1] *= 2
    np.testing.assert_allclose(a, ref, atol=1e-9)
    with pytest.raises(ValueError, match="the signal is empty"):
        swayless.amplitude_spectrum([], fs)
    with pytest.raises(ValueError, match="sample_rate must be positive"):
        swayless.amplitude_spectrum(sig, 0.0)
    with pytest.raises(ValueError, match="sample 1 is not finite"):
        swayless.amplitude_spectrum([0.0, np.nan], fs)
    with pytest.raises(ValueError, match="1-D"):
        swayless.amplitude_spectrum(np.ones((4, 4)), fs)


@pytest.mark.parametrize("n", [1, 2, 3, 16, 97, 100, 101, 1009, 4096, 5000])
@pytest.mark.parametrize("remove_mean", [False, True])
def test_amplitude_spectrum_matches_numpy_rfft(n, remove_mean):
    rng = np.random.default_rng(n)
    x = rng.normal(0.5, 2.0, n)
    fs = 300.0
    spec = swayless.amplitude_spectrum(x, fs, remove_mean)
    ref = _rfft_amplitudes(x - x.mean() if remove_mean else x, n)
    np.testing.assert_allclose(spec.amplitudes, ref, rtol=0, atol=1e-12 * max(1.0, ref.max()))
    np.testing.assert_allclose(spec.frequencies, np.fft.rfftfreq(n, 1 / fs), rtol=1e-15, atol=0)
    np.testing.assert_allclose(spec.angular_frequencies, 2 * np.pi * np.fft.rfftfreq(n, 1 / fs), rtol=1e-15, atol=0)


@pytest.mark.parametrize("n", [480, 481, 1009])
def test_amplitude_spectrum_hann(n):
    fs, k0, amp = 48.0, 37, 2.5
    t = np.arange(n) / fs
    x = 0.3 + amp * np.sin(2 * np.pi * k0 * fs / n * t + 0.4)
    spec = swayless.amplitude_spectrum(x, fs, window="hann")
    a = spec.amplitudes
    assert a[k0] == pytest.approx(amp, rel=1e-12)  # coherent gain corrected
    assert a[k0 - 1] == pytest.approx(amp / 2, rel=1e-12) and a[k0 + 1] == pytest.approx(amp / 2, rel=1e-12)
    assert a[0] == pytest.approx(0.3, rel=1e-12)
    w = 0.5 - 0.5 * np.cos(2 * np.pi * np.arange(n) / n)  # numpy's hanning is the symmetric one: build it
    np.testing.assert_allclose(a, _rfft_amplitudes(w * x, w.sum()), rtol=0, atol=1e-12)
    # remove_mean subtracts the mean before the window
    c = swayless.amplitude_spectrum(x, fs, True, window="hann").amplitudes
    np.testing.assert_allclose(c, _rfft_amplitudes(w * (x - x.mean()), w.sum()), rtol=0, atol=1e-12)


def test_amplitude_spectrum_result_object():
    fs = 48.0
    x = np.sin(2 * np.pi * 3.0 * np.arange(96) / fs)  # bin 6
    spec = swayless.amplitude_spectrum(x, fs)
    assert isinstance(spec, swayless._swayless.Spectrum)
    f, a = spec  # unpacks as (Hz, amplitudes)
    np.testing.assert_array_equal(f, spec.frequencies)
    np.testing.assert_array_equal(a, spec.amplitudes)
    assert len(spec) == 2 and spec[-1][6] == pytest.approx(1.0)
    with pytest.raises(IndexError):
        spec[2]
    assert spec.angular_frequencies[6] == pytest.approx(2 * np.pi * 3.0)
    d = spec.to_dict()
    assert set(d) == {"frequencies", "angular_frequencies", "amplitudes"}
    np.testing.assert_array_equal(d["angular_frequencies"], spec.angular_frequencies)
    assert spec == swayless.amplitude_spectrum(x, fs) and spec != swayless.amplitude_spectrum(x, fs, window="hann")
    assert copy.deepcopy(spec) == spec
    import pickle

    assert pickle.loads(pickle.dumps(spec)) == spec
    assert repr(spec) == "Spectrum(bins=49, df=0.5 Hz, peak=1 at 3 Hz)"
    with pytest.raises(ValueError, match='window must be "rectangular" or "hann", got "hamming"'):
        swayless.amplitude_spectrum(x, fs, window="hamming")
    with pytest.raises(ValueError, match="at least 2 samples"):
        swayless.amplitude_spectrum([1.0], fs, window="hann")
    with pytest.raises(TypeError):
        swayless.amplitude_spectrum(x, fs, False, "hann")  # window is keyword-only


def test_residual_vibration_curve_errors():
    f = swayless.design_tdf(1.0, 0.0, 0.25)
    with pytest.raises(ValueError, match="w must be a 1-D array"):
        swayless.residual_vibration_curve(f, np.ones((2, 2)), 0.0)
    with pytest.raises(TypeError):
        swayless.residual_vibration_curve(None, np.ones(2), 0.0)


def test_integrals_cubic_beats_trapezoid():
    t = np.linspace(0, 1, 101)
    x = np.sin(3 * t)
    cub, st = swayless.IteratedIntegrals().run(t, x)
    trap, _ = swayless.TrapezoidCascade().run(t, x)
    assert cub.shape == (101, 4) and st.dtype == np.int8
    ref = (1 - np.cos(3.0)) / 3  # I1 at t = 1
    err_cubic, err_trap = abs(cub[-1, 1] - ref), abs(trap[-1, 1] - ref)
    assert err_cubic < 1e-6 and err_trap > 100 * err_cubic
    one = swayless.IteratedIntegrals()
    for ti, xi in zip(t, x):
        one.update(ti, xi)
    assert np.array_equal(one.values, cub[-1])
    assert one.update(0.5, 0.0) == swayless.SampleStatus.rejected_time
    assert one.count == 101
