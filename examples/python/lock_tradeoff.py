#!/usr/bin/env python3
"""When to lock: the adaptive lock's precision target against move time and residual swing.

    python3 examples/python/lock_tradeoff.py [--outdir DIR | --update-docs] [--runs N] [--check]

The library's default lock (lock_timing="adaptive") fits the samples every 10 %
of the elapsed time and locks once the filter designed from a fit leaves at most
target_residual of the unshaped swing anywhere in the estimate's 95 % interval
(or at the last sample from which the filter's first switch can still be
scheduled). A larger target locks sooner -- a shorter first step at K v_max, a
shorter move -- for a larger residual swing. This script runs the default shaper
(nothing declared but the move, 1 s of idle frames before it) on the nonlinear
pendulum (the paper's rig, wn = 4.273 rad/s, zeta = 0.01), sigma = 0.5 mm,
300 Hz, an unknown 55 mm camera offset, for several targets and N seeds, and
prints and plots the median lock time (from the step), move time and residual
swing reduction against the unshaped pulse, with the paper's fixed window
(0.35, 0.6) s for comparison. Writes (PNG, into --outdir, default
build/figures/; --update-docs writes docs/figures/):
  lock_tradeoff.png   left: residual reduction against the target; right: move
                      time and lock time against the target.

--check (the ctest): a few seeds; fails unless a larger target never locks
later in the median and every run completes.

Needs numpy, matplotlib and swayless (installed, on PYTHONPATH, or a build tree:
see example_support.py).
"""

import argparse
import statistics
import sys

from example_support import add_output_arguments, import_swayless, output_dir

swayless = import_swayless()

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

WN, ZETA = 4.273, 0.01
TARGETS = (0.0002, 0.0005, 0.001, 0.002, 0.005, 0.01, 0.02)
PULSE = swayless.residual_amplitude(swayless.PendulumPlant(WN, ZETA), swayless.pulse(600.0, 240.0))


def run(seed, **kw):
    r = swayless.simulate_maneuver("pendulum", WN, ZETA, noise=0.5, seed=seed, offset=55.0, listen=1.0,
                                   record=False, **kw)
    ok = r.phase == swayless.ShaperPhase.finished
    return dict(ok=ok, lock=r.lock.elapsed, move=r.end_time - r.lock.step_time,
                reduction=100 * (1 - r.residual_amplitude / PULSE), reason=r.lock.reason)


def summary(runs):
    return {k: statistics.median(r[k] for r in runs) for k in ("lock", "move", "reduction")}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--check", action="store_true")
    add_output_arguments(ap)
    args = ap.parse_args()
    seeds = range(1, (4 if args.check and args.runs == 20 else args.runs) + 1)
    rows, failures = [], []
    print("| target_residual | lock (median) | move time | residual reduction | lock reasons |")
    print("|---|---|---|---|---|")
    for target in TARGETS:
        runs = [run(s, target_residual=target) for s in seeds]
        failures += [f"target {target}: a run did not finish" for r in runs if not r["ok"]]
        m = summary(runs)
        rows.append((target, m))
        reasons = ", ".join(sorted({r["reason"] for r in runs}))
        print(f"| {target:g} | {m['lock']:.3f} s | {m['move']:.3f} s | {m['reduction']:.3f} % | {reasons} |")
    window = summary([run(s, window=(0.35, 0.6)) for s in seeds])
    print(f"| window (0.35, 0.6) s | {window['lock']:.3f} s | {window['move']:.3f} s | "
          f"{window['reduction']:.3f} % | window_end |")
    for (t0, a), (t1, b) in zip(rows, rows[1:]):
        if b["lock"] > a["lock"] + 1e-9:
            failures.append(f"target {t1} locks later ({b['lock']:.3f} s) than {t0} ({a['lock']:.3f} s)")
    if not args.check:
        out = output_dir(args)
        fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 3.8))
        ts = [t for t, _ in rows]
        ax1.semilogx(ts, [m["reduction"] for _, m in rows], "o-", color="#d62728", label="adaptive lock")
        ax1.axhline(window["reduction"], color="#1f77b4", ls="--", label="window (0.35, 0.6) s")
        ax1.set_xlabel("target_residual")
        ax1.set_ylabel("residual swing reduction [%]")
        ax1.set_title("median of %d seeds, sigma 0.5 mm, 300 Hz" % len(seeds))
        ax1.legend()
        ax2.semilogx(ts, [m["move"] for _, m in rows], "o-", color="#d62728", label="move time")
        ax2.semilogx(ts, [m["lock"] for _, m in rows], "s-", color="#2ca02c", label="lock time")
        ax2.axhline(window["move"], color="#1f77b4", ls="--", label="window: move time")
        ax2.set_xlabel("target_residual")
        ax2.set_ylabel("s from the step")
        ax2.legend()
        fig.tight_layout()
        fig.savefig(out / "lock_tradeoff.png")
        plt.close(fig)
        print("Figure written to %s" % (out / "lock_tradeoff.png"))
    if failures:
        print("\n".join(["lock_tradeoff: FAILED"] + failures), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
