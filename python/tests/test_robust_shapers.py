"""The shaper family's bindings (design/robust_shapers.hpp): designs, the real-time
frame, residual_vibration over grids, recommend_shaper's table, value semantics and
bad input -- against closed forms written here."""
import math
import pickle

import numpy as np
import pytest

import swayless

WN = 4.273


def test_undamped_zvd_curve_is_cos_squared():
    s = swayless.design_shaper("zvd", WN)
    assert s.kind == swayless.ShaperKind.zvd
    np.testing.assert_allclose(s.amplitudes, [0.25, 0.5, 0.25], atol=1e-15)
    np.testing.assert_allclose(s.times, [0, math.pi / WN, 2 * math.pi / WN], rtol=1e-15)
    w = np.linspace(0.2, 2.0, 91) * WN
    np.testing.assert_allclose(swayless.residual_vibration(s, w), np.cos(math.pi * w / WN / 2) ** 2, atol=1e-12)
    # the method and the function agree, broadcasting zeta
    z = np.array([[0.0], [0.1]])
    assert swayless.residual_vibration(s, w, z).shape == (2, 91)
    np.testing.assert_array_equal(s.residual_vibration(w, z), swayless.residual_vibration(s, w, z))
    assert isinstance(s.residual_vibration(WN), float)


def test_ei_hump_is_v_tol_and_real_time_frame_starts_with_K():
    ei = swayless.design_shaper("ei", WN, v_tol=0.05)
    assert ei.residual_vibration(WN) == pytest.approx(0.05, abs=1e-12)
    g = swayless.real_time_shaper("ei", WN, 0.0, K=0.25, v_tol=0.05)
    assert g.real_time_frame and g.first_impulse == 0.25 and g.count == 4
    assert g.amplitudes.sum() == pytest.approx(1, abs=1e-14)
    w = np.linspace(0.5, 1.5, 201) * WN
    assert np.all(g.residual_vibration(w) <= ei.residual_vibration(w) + 1e-14)
    assert g.duration == pytest.approx(ei.duration + math.pi / WN, rel=1e-14)


def test_k_family_is_the_papers_filter():
    g = swayless.real_time_shaper(swayless.ShaperKind.k_family, WN, 0.02, K=0.25)
    tdf = swayless.design_tdf(WN, 0.02, 0.25)
    np.testing.assert_array_equal(g.amplitudes, tdf.amplitudes)
    np.testing.assert_array_equal(g.times, tdf.delays)


def test_recommend_shaper_table():
    r = swayless.recommend_shaper(WN, 0.05 * WN, 0.01, 0.005, K=0.1)
    names = [row["design"] for row in r["table"]]
    assert names == ["k_family", "zv", "zvd", "zvdd", "ei", "two_hump_ei", "three_hump_ei"]
    ok = [row for row in r["table"] if row["status"] == "ok"]
    meeting = [row for row in ok if row["meets"]]
    chosen = next(row for row in r["table"] if row["design"] == r["recommended"])
    assert meeting and chosen["duration"] == min(row["duration"] for row in meeting)
    assert r["meets"] and r["shaper"].kind.name == r["recommended"]
    w_lo, w_hi, z_lo, z_hi = r["interval"]
    assert w_lo == pytest.approx(WN * (1 - 1.96 * 0.05)) and z_lo == pytest.approx(0.01 - 1.96 * 0.005)
    assert swayless.recommend_shaper(WN, 0.01, 0.0, 0.01)["interval"][2] == 0.0  # zeta clipped at 0
    assert chosen["worst_residual"] == pytest.approx(r["shaper"].worst_residual(w_lo, w_hi, z_lo, z_hi))
    # a design that cannot start with K has no numbers, only its status
    rows = {row["design"]: row for row in swayless.recommend_shaper(WN, 0.01 * WN)["table"]}
    assert rows["zvdd"]["status"] == "first_step_too_large" and rows["zvdd"]["duration"] is None


def test_value_semantics():
    s = swayless.real_time_shaper("zvd", WN, 0.05, K=0.2)
    t = pickle.loads(pickle.dumps(s))
    assert t == s and t is not s
    assert t.residual_vibration(1.1 * WN, 0.05) == s.residual_vibration(1.1 * WN, 0.05)
    d = s.to_dict()
    assert d["kind"] == "zvd" and d["real_time_frame"] is True and len(d["amplitudes"]) == s.count
    assert "ImpulseShaper(zvd" in repr(s)
    assert s != swayless.real_time_shaper("zvd", WN, 0.05, K=0.1)


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: swayless.design_shaper("zv", -1.0), r"natural frequency wn must be positive and finite, got -1"),
        (lambda: swayless.design_shaper("zv", WN, 1.0), r"zeta must be in \[0, 1\), got 1"),
        (lambda: swayless.design_shaper("ei", WN, v_tol=0.6), r"v_tol must be in \(0, 0.5\), got 0.6"),
        (lambda: swayless.design_shaper("zvq", WN), r"kind must be .*'zv'.*got 'zvq'"),
        (lambda: swayless.real_time_shaper("two_hump_ei", WN, K=0.25), r"cannot start with the first step K = 0.25"),
        (lambda: swayless.real_time_shaper("zvd", WN, K=0.0), r"K must be in \(0, 1\].*got 0"),
        (lambda: swayless.recommend_shaper(WN, -0.1), r"wn_std must be finite and >= 0, got -0.1"),
        (lambda: swayless.recommend_shaper(WN, 0.1, zeta_std=math.nan), r"zeta_std must be finite and >= 0, got nan"),
        (lambda: swayless.recommend_shaper(WN, 0.1, K=1.5), r"K must be in \(0, 1\], got 1.5"),
        (lambda: swayless.recommend_shaper(WN, 0.1, v_tol=0.0), r"v_tol must be in \(0, 0.5\), got 0"),
        (lambda: swayless.recommend_shaper(WN, 0.1, k=-1.0), r"k must be finite and >= 0, got -1"),
    ],
)
def test_bad_input_names_the_value(call, message):
    with pytest.raises(ValueError, match=message):
        call()


def test_non_numeric_grid_is_a_type_error():
    with pytest.raises(TypeError):
        swayless.residual_vibration(swayless.design_shaper("zv", WN), "fast")
