#!/usr/bin/env python3
"""Per-sample cost of the Python module's AlgebraicEstimator.run() against a
straightforward numpy implementation of the same estimator, on the same data.

Data: the paper's simulated crane (wn = 2*pi rad/s, zeta = 0.1) answering a
velocity step V = 60 mm/s, sampled at 300 Hz, 0.05 mm of seeded white noise
(closed-form step response, computed here with numpy).

Timed, per sample (median of --repeat runs, each run timed with perf_counter):
  module_run        swayless.AlgebraicEstimator.run(t, x): one C++ call over the arrays
                    (O(1) cubic-exact integrals + 2x2 solve + condition number, every sample)
  numpy_cumtrapz    the same estimator vectorised in numpy: cumulative trapezoid three times
                    (np.cumsum), then the 2x2 solve and condition number for every sample
  module_update     swayless.AlgebraicEstimator.update(t, x) called from a Python loop
                    (what a pure-Python real-time loop pays per sample)
  numpy_recompute   the literal port of Alg. 1: at every sample re-integrate the whole
                    record from scratch (cumtrapz x3) and solve - O(n) per sample; only
                    for the identification window (n <= 180)

usage: python_bench.py [--module-path DIR] [--sizes 180,10000,1000000] [--repeat 7] [--json FILE]
The module is found on --module-path, else on PYTHONPATH (e.g. build/bench/python).
If `import swayless` fails the script prints why and exits 0 ("skipped").
"""
import argparse
import json
import math
import statistics
import sys
import time

WN, ZETA, V, RATE, NOISE = 2 * math.pi, 0.1, 60.0, 300.0, 0.05


def step_response(np, n, seed=42, noise=NOISE):
    """x(t) of x'' + 2 zeta wn x' + wn^2 x = wn^2 V t, x(0) = x'(0) = 0, plus noise."""
    t = np.arange(n, dtype=np.float64) / RATE
    sigma = ZETA * WN
    wd = WN * math.sqrt(1 - ZETA * ZETA)
    a = 2 * ZETA * V / WN
    b = (sigma * a - V) / wd
    x = V * (t - 2 * ZETA / WN) + np.exp(-sigma * t) * (a * np.cos(wd * t) + b * np.sin(wd * t))
    rng = np.random.default_rng(seed)
    return t, x + noise * rng.standard_normal(n)


def numpy_estimator(np, t, x, v=V):
    """Eq. 21 for every sample, integrals by cumulative trapezoid (cumtrapz x3)."""
    h = np.diff(t)

    def cumtrapz(y):
        out = np.empty_like(y)
        out[0] = 0.0
        np.cumsum(0.5 * h * (y[1:] + y[:-1]), out=out[1:])
        return out

    i1 = cumtrapz(x)
    i2 = cumtrapz(i1)
    i3 = cumtrapz(i2)
    cp = v * t ** 3 / 6
    cq = cp * t / 4
    b00, b01, b10, b11 = i1, i2 - cp, i2, i3 - cq
    r0, r1 = -x, -i1
    with np.errstate(all="ignore"):
        det = b00 * b11 - b01 * b10
        fro = b00 * b00 + b01 * b01 + b10 * b10 + b11 * b11
        root = np.sqrt(np.maximum(fro * fro - 4 * det * det, 0.0))
        cond = (fro + root) / (2 * np.abs(det))
        two_zeta_wn = (r0 * b11 - b01 * r1) / det
        wn2 = (b00 * r1 - b10 * r0) / det
        wn = np.sqrt(np.where(wn2 > 0, wn2, np.nan))
        zeta = two_zeta_wn / (2 * wn)
    return wn, zeta, cond


def numpy_recompute(np, t, x, v=V):
    """Alg. 1 ported literally: every sample re-integrates everything seen so far."""
    wn = np.full(len(t), np.nan)
    for k in range(3, len(t)):
        w, _, _ = numpy_estimator(np, t[: k + 1], x[: k + 1], v)
        wn[k] = w[-1]
    return wn


def timed(fn, repeat, inner=1):
    """(median, min, max) seconds of one fn() call over `repeat` timings, each
    timing averaging `inner` back-to-back calls (so short calls are not lost in
    the timer's resolution); plus the last result."""
    out, times = None, []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(inner):
            out = fn()
        times.append((time.perf_counter() - t0) / inner)
    return statistics.median(times), min(times), max(times), out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--module-path", help="directory holding the swayless package (e.g. build/bench/python)")
    ap.add_argument("--sizes", default="180,10000,1000000", help="comma-separated sample counts")
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--json", help="write the results here")
    args = ap.parse_args()
    if args.module_path:
        sys.path.insert(0, args.module_path)
    try:
        import numpy as np
    except ImportError as e:
        print(f"python_bench: SKIPPED - numpy not importable with {sys.executable} ({e}); use /usr/bin/python3")
        return 0
    try:
        import swayless
        swayless.AlgebraicEstimator  # noqa: B018
    except (ImportError, AttributeError) as e:
        print(f"python_bench: SKIPPED - cannot import the swayless Python module ({e}).\n"
              "  Build it (cmake -DSWAYLESS_BUILD_PYTHON=ON) and pass --module-path <build>/python or set PYTHONPATH.")
        return 0

    sizes = [int(s) for s in args.sizes.split(",") if s]
    rows, accuracy = [], None
    print(f"python_bench: {sys.executable}, numpy {np.__version__}, swayless from {swayless.__file__}")
    print(f"{'n':>9} {'method':<16} {'ns/sample median':>17} {'min':>9} {'max':>9} {'vs module_run':>14}")
    for n in sizes:
        t, x = step_response(np, n)
        est = swayless.AlgebraicEstimator(step="velocity", magnitude=V)

        def run_module():
            est.reset()
            return est.run(t, x)

        res = {}
        inner = max(1, 100000 // n)
        res["module_run"] = timed(run_module, args.repeat, inner)
        res["numpy_cumtrapz"] = timed(lambda: numpy_estimator(np, t, x), args.repeat, inner)
        if n <= 20000:
            tl, xl = t.tolist(), x.tolist()
            est2 = swayless.AlgebraicEstimator(step="velocity", magnitude=V)

            def loop_update():
                est2.reset()
                upd = est2.update
                for a, b in zip(tl, xl):
                    upd(a, b)
                return est2.estimate

            res["module_update"] = timed(loop_update, max(3, args.repeat // 2), max(1, 20000 // n))
        if n <= 180:
            res["numpy_recompute"] = timed(lambda: numpy_recompute(np, t, x), max(3, args.repeat // 2))
        base = res["module_run"][0]
        for name, (med, lo, hi, _) in res.items():
            row = {"n": n, "method": name, "ns_per_sample": 1e9 * med / n, "min_ns_per_sample": 1e9 * lo / n,
                   "max_ns_per_sample": 1e9 * hi / n, "ratio_to_module_run": med / base}
            rows.append(row)
            print(f"{n:>9} {name:<16} {row['ns_per_sample']:>17.1f} {row['min_ns_per_sample']:>9.1f} "
                  f"{row['max_ns_per_sample']:>9.1f} {row['ratio_to_module_run']:>13.2f}x")
        if n >= 136 and accuracy is None:  # estimates at the lock sample t = 0.45 s (index 135)
            k = 135
            m = res["module_run"][3]
            wn_np, zeta_np, _ = res["numpy_cumtrapz"][3]
            accuracy = {"t": float(t[k]), "true_wn": WN, "true_zeta": ZETA,
                        "module_wn": float(m.wn[k]), "module_zeta": float(m.zeta[k]),
                        "numpy_trapezoid_wn": float(wn_np[k]), "numpy_trapezoid_zeta": float(zeta_np[k])}
    # Integration accuracy alone: the same comparison on noise-free data.
    t, x = step_response(np, 136, noise=0.0)
    m = swayless.AlgebraicEstimator(step="velocity", magnitude=V).run(t, x)
    wn_np, zeta_np, _ = numpy_estimator(np, t, x)
    noise_free = {"t": float(t[-1]), "module_wn": float(m.wn[-1]), "module_zeta": float(m.zeta[-1]),
                  "numpy_trapezoid_wn": float(wn_np[-1]), "numpy_trapezoid_zeta": float(zeta_np[-1])}
    print("noise-free, t = {t:.3f} s: module wn = {module_wn:.7f} zeta = {module_zeta:.7f}; numpy trapezoid "
          "wn = {numpy_trapezoid_wn:.7f} zeta = {numpy_trapezoid_zeta:.7f}".format(**noise_free))
    if accuracy:
        accuracy["noise_free"] = noise_free
        print("estimates at t = {t:.3f} s (true wn = {true_wn:.5f}, zeta = {true_zeta}): module wn = {module_wn:.5f} "
              "zeta = {module_zeta:.5f}; numpy trapezoid wn = {numpy_trapezoid_wn:.5f} "
              "zeta = {numpy_trapezoid_zeta:.5f}".format(**accuracy))
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"python": sys.executable, "numpy": np.__version__, "rows": rows, "accuracy": accuracy}, f,
                      indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
