#!/usr/bin/env python3
"""The shaper family in the real-time frame: sensitivity curves and what recommend_shaper() picks.

    python3 examples/python/shaper_family.py [--outdir DIR | --update-docs] [--check]

The move's first step K v_max is commanded before the mode is known, so every
design of the family starts with the impulse K (real_time_shaper()). This script
draws the residual vibration V(w) of each design that can start with K -- the
paper's K-family, ZV, ZVD, ZVDD, EI and, with a lower first step, the two- and
three-hump EI -- for the paper's mode (wn = 4.273 rad/s, zeta = 0.01), with an
estimate's 95 % interval shaded, and prints recommend_shaper()'s table for three
estimate uncertainties. Writes (PNG, into --outdir, default build/figures/;
--update-docs writes docs/figures/):
  shaper_family.png   left: K = 0.25, right: K = 0.1 (two- and three-hump EI too).

--study N: what choosing from the estimate's uncertainty would buy, offline: N
seeded runs of the paper's algorithm on the linear mode (sigma 1 mm, 300 Hz, the
window (0.35, 0.6) s, zeta fitted) for zeta = 0.01 (S1), 0.1 and 0.3; for each lock,
the residual vibration at the true mode of the K-family designed at the estimate
(what the shaper does), of ZVD and EI in the real-time frame, and of
recommend_shaper()'s choice; the 5th percentile and median of the reduction 1 - V,
and the median time the design adds to the move. (The shaper does not use the
family yet: this measures what it would give.)

--check (the ctest): the tables' claims -- each design's V at its own mode (0 for
the ZV family and the K-family, V_tol for EI), the recommendation the shortest
design holding V_tol over the interval, the most robust one when none does.

Needs numpy, matplotlib and swayless (installed, on PYTHONPATH, or a build tree:
see example_support.py).
"""

import argparse
import sys

import numpy as np
from example_support import add_output_arguments, import_swayless, output_dir

swayless = import_swayless()

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

WN, ZETA, V_TOL = 4.273, 0.01, 0.005
KINDS = ("k_family", "zv", "zvd", "zvdd", "ei", "two_hump_ei", "three_hump_ei")
COLORS = dict(zip(KINDS, ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2")))


def table(rel_std, K):
    r = swayless.recommend_shaper(WN, rel_std * WN, ZETA, 0.005, K=K, v_tol=V_TOL)
    print("\nestimate wn = %.3f rad/s +- %.1f %%, zeta = %.2f +- 0.005, K = %g: recommended %s%s" %
          (WN, 100 * rel_std, ZETA, K, r["recommended"], "" if r["meets"] else " (no design holds V_tol: the most "
                                                                            "robust)"))
    print("| design | impulses | duration | worst V over wn +- 1.96 sigma | holds %g %% |" % (100 * V_TOL))
    print("|---|---|---|---|---|")
    for row in r["table"]:
        if row["status"] != "ok":
            print("| %s | - | - | - | cannot start with K (%s) |" % (row["design"], row["status"]))
            continue
        print("| %s | %d | %.3f s | %.2f %% | %s |" % (row["design"], row["impulses"], row["duration"],
                                                     100 * row["worst_residual"], "yes" if row["meets"] else "no"))
    return r


def check(results, failures):
    for K in (0.25, 0.1):
        for kind in KINDS:
            try:
                s = swayless.real_time_shaper(kind, WN, ZETA, K=K, v_tol=V_TOL)
            except ValueError:
                continue
            v = s.residual_vibration(WN, ZETA)
            expected_zero = kind in ("k_family", "zv", "zvd", "zvdd")
            if expected_zero and not v < 1e-9:
                failures.append("%s at K = %g leaves %.3g at its own mode" % (kind, K, v))
            if abs(s.first_impulse - K) > 1e-15:
                failures.append("%s at K = %g starts with %.17g" % (kind, K, s.first_impulse))
    for r in results:
        ok = [row for row in r["table"] if row["status"] == "ok"]
        meeting = [row for row in ok if row["meets"]]
        chosen = next(row for row in r["table"] if row["design"] == r["recommended"])
        if meeting:
            if chosen["duration"] != min(row["duration"] for row in meeting) or not chosen["meets"]:
                failures.append("recommended %s is not the shortest design holding V_tol" % r["recommended"])
        elif chosen["worst_residual"] != min(row["worst_residual"] for row in ok):
            failures.append("recommended %s is not the most robust design" % r["recommended"])


def study(runs):
    print("\n| true zeta | design | reduction p5 | median | added move time (median) | chosen |")
    print("|---|---|---|---|---|---|")
    for zeta in (0.01, 0.1, 0.3):
        locks = []
        for seed in range(1, runs + 1):
            r = swayless.simulate_maneuver("linear", WN, zeta, noise=1.0, seed=seed, sample_rate=300, preset="paper",
                                           record=False)
            e = r.lock.estimate
            if r.lock.locked and np.isfinite(e.wn):
                locks.append((e.wn, max(e.zeta, 0.0), r.lock.refined.wn_std, r.lock.refined.zeta_std))
        designs = {
            "k_family at the true zeta": ([swayless.real_time_shaper("k_family", w, zeta, K=0.25) for w, _, _, _ in locks],
                                          ""),
            "k_family at zeta = 0": ([swayless.real_time_shaper("k_family", w, 0.0, K=0.25) for w, _, _, _ in locks], ""),
        }
        for kind in ("k_family", "zvd", "ei"):
            shapers = [swayless.real_time_shaper(kind, w, z, K=0.25, v_tol=V_TOL) for w, z, _, _ in locks]
            designs[kind] = (shapers, "")
        chosen, names = [], {}
        for w, z, sw_, sz in locks:
            rec = swayless.recommend_shaper(w, sw_, z, sz, K=0.25, v_tol=V_TOL)
            chosen.append(rec["shaper"])
            names[rec["recommended"]] = names.get(rec["recommended"], 0) + 1
        designs["recommend_shaper"] = (chosen, ", ".join("%s %d" % kv for kv in sorted(names.items())))
        for name, (shapers, note) in designs.items():
            red = [100 * (1 - s.residual_vibration(WN, zeta)) for s in shapers]
            print("| %g | %s | %.2f %% | %.3f %% | %.2f s | %s |" % (
                zeta, name, np.percentile(red, 5), np.median(red), np.median([s.duration for s in shapers]), note))
    print("(%d runs each; the unshaped pulse is 100 %% of the swing; the move's pulse time is %.2f s)" %
          (runs, 600 / 240))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--check", action="store_true")
    ap.add_argument("--study", type=int, default=0, metavar="N", help="the offline study over N seeds (see above)")
    add_output_arguments(ap)
    args = ap.parse_args()
    results = [table(rel, K) for K in (0.25, 0.1) for rel in (0.005, 0.02, 0.05)]
    if args.study:
        study(args.study)
    failures = []
    check(results, failures)
    if not args.check:
        out = output_dir(args)
        w = np.linspace(0.4, 1.6, 600) * WN
        fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
        for ax, K in zip(axes, (0.25, 0.1)):
            for kind in KINDS:
                try:
                    s = swayless.real_time_shaper(kind, WN, ZETA, K=K, v_tol=V_TOL)
                except ValueError:
                    continue
                ax.plot(w / WN, 100 * swayless.residual_vibration(s, w, ZETA), color=COLORS[kind],
                        label="%s (%.2f s)" % (kind, s.duration))
            ax.axvspan(1 - 1.96 * 0.05, 1 + 1.96 * 0.05, color="0.9", label="+-1.96 sigma at 5 %")
            ax.axhline(100 * V_TOL, color="k", ls=":", lw=1)
            ax.set_ylim(0, 10)
            ax.set_xlabel("true wn / estimated wn")
            ax.set_title("first step K = %g (real-time frame)" % K)
            ax.legend(fontsize=8)
        axes[0].set_ylabel("residual vibration V [% of the unshaped step]")
        fig.tight_layout()
        fig.savefig(out / "shaper_family.png")
        plt.close(fig)
        print("Figure written to %s" % (out / "shaper_family.png"))
    if failures:
        print("\n".join(["shaper_family: FAILED"] + failures), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
