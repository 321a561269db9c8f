"""TDF design (eqs. 2, 6, 8), profiles and stepper segments through Python."""
import math
import pickle

import numpy as np
import pytest

import swayless
from conftest import PAPER_K, PAPER_VMAX, PAPER_WN, PAPER_XF, PAPER_ZETA


def test_paper_simulation_filter():
    f = swayless.design_tdf(PAPER_WN, PAPER_ZETA, PAPER_K)
    # Section II-B: "T = 0.5025 s"; true A1 * v_max = 122.5435.
    assert f.T == pytest.approx(0.50252, abs=5e-6)
    assert f.A1 * PAPER_VMAX == pytest.approx(122.5435, abs=5e-5)
    assert f.K == PAPER_K
    assert f.A2 == pytest.approx(1 - f.K - f.A1, abs=1e-15)
    assert isinstance(f.amplitudes, np.ndarray) and f.amplitudes.shape == (3,)
    np.testing.assert_array_equal(f.amplitudes, [f.K, f.A1, f.A2])
    np.testing.assert_array_equal(f.delays, [0.0, f.T, 2 * f.T])
    assert f.duration == 2 * f.T
    assert f.extra_periods == 0 and f.wn == PAPER_WN and f.zeta == PAPER_ZETA


def test_experiment_staircase_section_3b():
    prof = swayless.staircase(swayless.design_tdf(3.779, 0.0, 60 / 240), PAPER_XF, PAPER_VMAX)
    np.testing.assert_allclose(prof.switch_times, [0.831, 1.662, 2.500, 3.331, 4.162], atol=1e-3)
    np.testing.assert_allclose(prof.velocities, [60, 180, 240, 180, 60], atol=1e-9)
    assert prof.duration == pytest.approx(4.162, abs=1e-3)
    assert prof.distance == pytest.approx(PAPER_XF, rel=1e-12)


def test_closed_form_staircase_section_3b():
    prof = swayless.staircase(swayless.design_tdf(4.273, 0.0, 0.25), PAPER_XF, PAPER_VMAX)
    np.testing.assert_allclose(prof.switch_times, [0.735, 1.471, 2.500, 3.235, 3.971], atol=1e-3)
    np.testing.assert_allclose(prof.velocities, [60, 180, 240, 180, 60], atol=1e-9)


def test_zv_and_zvd_amplitudes():
    zv = swayless.design_tdf(1.0, 0.0, 0.5)
    np.testing.assert_allclose(zv.amplitudes, [0.5, 0.5, 0.0], atol=1e-15)
    zvd = swayless.design_tdf(1.0, 0.0, 0.25)
    np.testing.assert_allclose(zvd.amplitudes, [0.25, 0.5, 0.25], atol=1e-15)
    assert swayless.max_first_step_gain(0.0) == pytest.approx(0.5)


def test_frequency_response_zero_at_the_mode_poles_and_shape():
    f = swayless.design_tdf(PAPER_WN, 0.0, PAPER_K)
    assert abs(f.frequency_response(PAPER_WN)) < 1e-12
    assert isinstance(f.frequency_response(1.0), complex)
    assert f.frequency_response(0.0) == pytest.approx(1.0)
    w = np.linspace(0, 30, 301)
    g = f.frequency_response(w)
    assert g.dtype == np.complex128 and g.shape == w.shape
    g2 = f.frequency_response(w.reshape(7, 43))
    assert g2.shape == (7, 43)
    np.testing.assert_array_equal(g2.ravel(), g)
    # closed form of eq. 2 in numpy
    d, a = f.delays, f.amplitudes
    np.testing.assert_allclose(g, (a[None, :] * np.exp(-1j * w[:, None] * d[None, :])).sum(axis=1), atol=1e-14)


def test_residual_vibration_vectorized_is_bitwise_equal_to_scalar():
    f = swayless.design_tdf(PAPER_WN, PAPER_ZETA, PAPER_K)
    w = np.linspace(0.1, 25, 997)
    v = f.residual_vibration(w, PAPER_ZETA)
    assert v.shape == w.shape
    assert np.array_equal(v, np.array([f.residual_vibration(float(x), PAPER_ZETA) for x in w]))
    assert np.array_equal(v, swayless.residual_vibration_curve(f, w, PAPER_ZETA))
    assert f.residual_vibration(PAPER_WN, PAPER_ZETA) < 1e-12
    assert f.residual_vibration(0.0, 0.0) == pytest.approx(1.0)
    # broadcasting w against zeta
    z = np.array([0.0, 0.05, 0.1])
    grid = f.residual_vibration(w[:, None], z[None, :])
    assert grid.shape == (w.size, 3)
    assert np.array_equal(grid[:, 2], v)


def test_profile_velocity_position_convention_and_vectorized():
    prof = swayless.staircase(swayless.design_tdf(3.779, 0.0, 0.25), 600, 240)
    st, vel = prof.switch_times, prof.velocities
    # velocities[i] holds until switch_times[i]
    assert prof.velocity(0.0) == vel[0]
    for i in range(5):
        assert prof.velocity(st[i] - 1e-9) == vel[i]
    assert prof.velocity(st[-1]) == 0.0 and prof.velocity(-1.0) == 0.0
    t = np.linspace(-1, 6, 7001)
    v = prof.velocity(t)
    x = prof.position(t)
    assert np.array_equal(v, np.array([prof.velocity(float(s)) for s in t]))
    assert np.array_equal(x, np.array([prof.position(float(s)) for s in t]))
    assert x[-1] == pytest.approx(600.0, rel=1e-12)
    assert isinstance(prof.velocity(1.0), float)
    assert prof.velocity([0.1, 0.2]).shape == (2,)
    assert len(prof) == 5


def test_pulse_and_negative_distance():
    p = swayless.pulse(600, 240)
    np.testing.assert_array_equal(p.switch_times, [2.5])
    np.testing.assert_array_equal(p.velocities, [240])
    back = swayless.staircase(swayless.design_tdf(4.0, 0.0, 0.25), -600, 240)
    assert np.all(back.velocities < 0)
    assert back.distance == pytest.approx(-600)


def test_custom_profile_and_step_segments():
    prof = swayless.Profile([1.0, 2.0], [10.0, -5.0])
    assert prof.distance == pytest.approx(5.0)
    segs = swayless.to_step_segments(swayless.staircase(swayless.design_tdf(3.779, 0, 0.25), 600, 240))
    assert len(segs) == 5
    assert sum(s.steps for s in segs) == 6000  # 600 mm * 10 steps/mm
    assert segs[0].start == 0.0
    assert segs[2].rate == pytest.approx(2400, rel=1e-2)
    segs2 = swayless.to_step_segments(prof, steps_per_rev=200, distance_per_rev=8)
    assert sum(s.steps for s in segs2) == 125


@pytest.mark.parametrize(
    "args, match",
    [
        ((0.0, 0.1, 0.25), "natural frequency wn must be positive"),
        ((-1.0, 0.1, 0.25), "natural frequency wn must be positive"),
        ((math.nan, 0.1, 0.25), "natural frequency"),
        ((1.0, 1.0, 0.25), "damping ratio zeta must be in"),
        ((1.0, -0.1, 0.25), "damping ratio zeta must be in"),
        ((1.0, 0.0, 1.5), "first-step gain K must be in"),
        ((1.0, 0.0, 0.9), "A2 = 1 - K - A1"),
    ],
)
def test_design_tdf_errors_carry_the_cpp_message(args, match):
    with pytest.raises(ValueError, match=match):
        swayless.design_tdf(*args)


def test_design_tdf_bad_extra_periods_and_try_design():
    with pytest.raises(ValueError, match=r"extra_periods must be in \[0, 1000\], got -1"):
        swayless.design_tdf(1.0, 0.0, 0.25, -1)
    status, f = swayless.try_design_tdf(1.0, 0.0, 0.9)
    assert status == swayless.DesignStatus.negative_amplitude and f is None
    status, f = swayless.try_design_tdf(1.0, 0.0, 0.25)
    assert status == swayless.DesignStatus.ok and f.T == pytest.approx(math.pi)
    with pytest.raises(TypeError):
        swayless.design_tdf("fast", 0.0, 0.25)


def test_profile_and_staircase_errors():
    f = swayless.design_tdf(1.0, 0.0, 0.25)  # T2 = 2 pi
    with pytest.raises(ValueError, match="must exceed the filter length"):
        swayless.staircase(f, 600, 240)
    with pytest.raises(ValueError, match="v_max must be positive"):
        swayless.pulse(600, 0)
    with pytest.raises(ValueError, match="distance must be finite and non-zero"):
        swayless.staircase(swayless.design_tdf(10.0, 0.0, 0.25), 0.0, 240)
    with pytest.raises(ValueError, match="need as many velocities as switch times"):
        swayless.Profile([1.0, 2.0], [1.0])
    with pytest.raises(ValueError, match="strictly increasing"):
        swayless.Profile([2.0, 1.0], [1.0, 1.0])
    with pytest.raises(ValueError, match="not finite"):
        swayless.Profile([1.0], [math.inf])
    with pytest.raises(ValueError, match="1-D"):
        swayless.Profile([[1.0, 2.0]], [[1.0, 2.0]])
    with pytest.raises(TypeError):
        swayless.Profile(["a"], [1.0])
    with pytest.raises(ValueError, match="steps_per_rev must be positive"):
        swayless.to_step_segments(swayless.pulse(1, 1), steps_per_rev=0)
    with pytest.raises(ValueError, match="distance_per_rev must be positive"):
        swayless.to_step_segments(swayless.pulse(1, 1), distance_per_rev=-1)
    with pytest.raises(TypeError):
        swayless.staircase("not a filter", 600, 240)
    with pytest.raises(TypeError, match="real numbers"):
        f.frequency_response("1.0")
    with pytest.raises(TypeError, match="real numbers"):
        f.frequency_response(np.array([1 + 1j]))
    with pytest.raises(ValueError, match="cannot be broadcast"):
        f.residual_vibration(np.ones(3), np.ones(4))


# ---- ramped profiles: the staircase through an acceleration-limited drive ------------------------


def rig_staircase(distance=600, v_max=240):
    return swayless.staircase(swayless.design_tdf(4.34, 0.01, 0.25), distance, v_max)


def boxcar_by_numpy(prof, tau, t, n=20000):
    """(1/tau) * integral of the staircase's v over [t - tau, t], midpoint rule in numpy."""
    u = t[:, None] - tau + (np.arange(n) + 0.5)[None, :] * tau / n
    return prof.velocity(u).mean(axis=1)


@pytest.mark.parametrize("tau", [0.15, 1.2])  # ramps apart, and overlapping (tau > T = 0.72 s)
def test_ramped_profile_is_the_staircase_convolved_with_a_boxcar(tau):
    steps = rig_staircase()
    p = swayless.RampedProfile(steps, tau)
    assert p.ramp_time == tau and p.steps == steps
    assert p.duration == steps.duration + tau and p.distance == steps.distance
    t = np.linspace(-0.3, p.duration + 0.3, 401)
    v = p.velocity(t)
    jumps = np.abs(np.diff(np.concatenate([[0], steps.velocities, [0]]))).sum()
    np.testing.assert_allclose(v, boxcar_by_numpy(steps, tau, t), atol=jumps / 20000 + 1e-12)
    assert np.array_equal(v, np.array([p.velocity(float(s)) for s in t]))
    assert v.min() >= 0 and v.max() <= 240
    # position: the trapezoid rule on a fine grid (exact on the linear pieces)
    fine = np.linspace(0, p.duration, 200001)
    vf = p.velocity(fine)
    x = np.concatenate([[0], np.cumsum(0.5 * (vf[1:] + vf[:-1]) * np.diff(fine))])
    np.testing.assert_allclose(p.position(fine), x, atol=1e-6)
    assert p.position(p.duration + 1) == steps.distance
    # acceleration: the slope between breakpoints, within the drive's limit
    bp, bv = p.breakpoints, p.breakpoint_velocities
    assert bp[0] == 0 and bp[-1] == p.duration and np.all(np.diff(bp) > 0)
    mid = 0.5 * (bp[1:] + bp[:-1])
    np.testing.assert_allclose(p.acceleration(mid), np.diff(bv) / np.diff(bp), rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(bv, p.velocity(bp), atol=1e-12)


def test_ramped_profile_from_the_acceleration_limit():
    steps = rig_staircase()
    T = swayless.design_tdf(4.34, 0.01, 0.25).T
    step = steps.velocities[1] - steps.velocities[0]  # the A1 step, 120 mm/s
    for a in (2000.0, 800.0):
        p = swayless.RampedProfile(steps, max_acceleration=a)
        assert p.ramp_time == pytest.approx(step / a, rel=1e-14)
    # overlapping ramps: v(t) - v(t - tau) spans two steps (0 to K + A1, K to 1) or all three
    p = swayless.RampedProfile(steps, max_acceleration=150.0)
    two = max(steps.velocities[1], 240 - steps.velocities[0])
    assert step / 150 > T and p.ramp_time == pytest.approx(two / 150, rel=1e-14)
    p = swayless.RampedProfile(steps, max_acceleration=100.0)
    assert p.ramp_time == pytest.approx(2.4, rel=1e-14)
    bp = p.breakpoints
    assert np.abs(p.acceleration(0.5 * (bp[1:] + bp[:-1]))).max() <= 100.0 * (1 + 1e-12)


def test_ramped_profile_backwards_is_the_mirror_image():
    fwd = swayless.RampedProfile(rig_staircase(), 0.5)
    back = swayless.RampedProfile(rig_staircase(-600), 0.5)
    t = np.linspace(0, fwd.duration, 1001)
    assert np.array_equal(back.velocity(t), -fwd.velocity(t))
    assert np.array_equal(back.position(t), -fwd.position(t))
    assert back.distance == pytest.approx(-600, rel=1e-14)


def test_ramped_profile_is_a_value_object():
    p = swayless.RampedProfile(rig_staircase(), 0.15)
    back = pickle.loads(pickle.dumps(p))
    assert back == p and repr(back) == repr(p) and back is not p
    assert p != swayless.RampedProfile(rig_staircase(), 0.16)
    assert p != swayless.RampedProfile(rig_staircase(-600), 0.15)
    d = p.to_dict()
    assert set(d) == {"steps", "ramp_time"} and d["ramp_time"] == 0.15
    assert set(d["steps"]) == {"switch_times", "velocities"}
    assert all(np.array_equal(d["steps"][k], getattr(p.steps, k)) for k in d["steps"])
    assert repr(p).startswith("RampedProfile(steps=Profile(") and len(repr(p)) < 400


def test_step_segments_of_a_ramped_profile():
    p = swayless.RampedProfile(rig_staircase(), max_acceleration=800)
    segs = swayless.to_step_segments(p)
    assert sum(s.steps for s in segs) == 6000
    ends = np.array([s.start + s.duration for s in segs])
    assert segs[0].start == 0 and ends[-1] == p.duration
    cum = np.cumsum([s.steps for s in segs])
    assert np.all(np.abs(cum - 10 * p.position(ends)) <= 0.5)
    # the rate follows the ramp: within max_rate_change / 2 + 1 / duration
    for s in segs:
        t = s.start + s.duration * np.linspace(0, 1, 51)
        assert np.all(np.abs(s.rate - 10 * p.velocity(t)) < 300 / 2 + 1 / s.duration + 1e-9)
        assert s.duration >= 1e-3
    coarse = swayless.to_step_segments(p, max_rate_change=1e6, max_duration=math.inf)
    assert len(coarse) == 11 and sum(s.steps for s in coarse) == 6000  # one per level and per ramp
    odd = swayless.to_step_segments(swayless.RampedProfile(rig_staircase(-323.456, 100), 0.4), 200, 8)
    assert sum(s.steps for s in odd) == round(-323.456 * 25)
    with pytest.raises(ValueError, match="max_rate_change must be positive"):
        swayless.to_step_segments(p, max_rate_change=0)
    with pytest.raises(ValueError, match="max_duration must be positive"):
        swayless.to_step_segments(p, max_duration=-1.0)
    with pytest.raises(TypeError, match="profile must be a Profile or a RampedProfile, got str"):
        swayless.to_step_segments("staircase")


def test_ramped_profile_errors():
    steps = rig_staircase()
    with pytest.raises(ValueError, match="ramp_time must be positive and finite, got 0"):
        swayless.RampedProfile(steps, 0.0)
    with pytest.raises(ValueError, match="ramp_time must be positive"):
        swayless.RampedProfile(steps, math.nan)
    with pytest.raises(ValueError, match="exactly one of ramp_time and max_acceleration"):
        swayless.RampedProfile(steps)
    with pytest.raises(ValueError, match="exactly one of ramp_time and max_acceleration"):
        swayless.RampedProfile(steps, 0.1, max_acceleration=800)
    with pytest.raises(ValueError, match="max_acceleration must be positive"):
        swayless.RampedProfile(steps, max_acceleration=-5)
    with pytest.raises(TypeError):
        swayless.RampedProfile([1.0, 2.0], 0.1)
