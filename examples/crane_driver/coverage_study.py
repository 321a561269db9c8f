"""Does the crane driver's reported uncertainty hold the truth? (the shipped path)

Usage:
    coverage_study.py CRANE_DRIVER [--seeds N] [--first-seed S] [--only REGEX] [--out FILE.md] [--check]

For every scenario below, runs `crane_driver --json` for N seeds (default 1000,
seeds S..S+N-1, S = 1000) and counts how often the interval
estimate.wn +- 1.96 estimate.wn_std holds the simulated mode's wn (plant.wn):
over all the runs that locked, and within the runs whose fit gave zeta < 0
(estimate.damping_clamped: reported as zeta = 0, the subset the estimator treats
differently). It also reports the root-mean-square error of wn and its bias.

The target is a coverage rate in [0.93, 0.97] overall and >= 0.90 in the clamped
subset; for a mechanism not declared (--damping midpoint, whose wn_std carries a
bound on the bias of the held beta: a bias below the bound is covered more often,
so the rate has no upper end) >= 0.93 overall. With --check (the ctest) the study fails unless every scenario's
sample is consistent with such a rate: the observed coverage within 2.58
binomial standard errors of [0.93, 0.97] (>= 0.90 for the clamped runs), a 1 %
test at each end; and no run may fail to lock.
"""
import argparse
import json
import math
import re
import statistics
import subprocess
import sys

# name -> crane_driver flags. "issue": the case the reliability of wn_std was
# found wanting on (its interval held the truth in 76 % of the runs, 2 % of the
# clamped ones, when a clamped fit reported the zeta-held refit's std).
SCENARIOS = {
    "issue: wn 3.1, zeta 0.03, 200 Hz, 0.7 mm, lock 0.7 s": (
        "--wn", "3.1", "--zeta", "0.03", "--sample-rate", "200", "--noise", "0.7", "--window", "0.35,0.7"),
    "S1: wn 4.273, zeta 0.01, 300 Hz, 1 mm, lock 0.6 s": ("--noise", "1"),
    "S1 + unknown 55 mm offset": ("--noise", "1", "--offset", "55"),
    "S1 on the undamped mode (zeta 0)": ("--noise", "1", "--zeta", "0"),
    "single-pendulum rig, drive at 2000 mm/s^2, encoder, 1 mm": (
        "--plant", "single", "--drive-accel", "2000", "--noise", "1"),
    "single-pendulum rig, beta = 0 declared (relative), 1 mm": (
        "--plant", "single", "--rig-damping", "relative", "--damping", "relative", "--noise", "1"),
    # one-sided (ONE_SIDED): its 95 % intervals held the truth in 0.39-0.40 of
    # the runs before wn_std carried the bias bound (docs/accuracy.md)
    "single-pendulum rig, beta = 0 not declared (midpoint), 1 mm": (
        "--plant", "single", "--rig-damping", "relative", "--damping", "midpoint", "--noise", "1"),
}
ONE_SIDED = {"single-pendulum rig, beta = 0 not declared (midpoint), 1 mm"}


def run(driver, flags, seed):
    out = subprocess.run([driver, "--preset", "paper", *flags, "--seed", str(seed), "--json"], capture_output=True,
                         text=True)
    if out.returncode not in (0, 3):
        raise SystemExit(f"{driver} {' '.join(flags)} --seed {seed}: exit {out.returncode}: {out.stderr.strip()}")
    return json.loads(out.stdout)


def study(driver, flags, seeds):
    errors, covered, clamped, clamped_covered, failed = [], 0, 0, 0, 0
    for seed in seeds:
        r = run(driver, flags, seed)
        est, truth = r["estimate"], r["plant"]["wn"]
        if est.get("wn") is None or est.get("wn_std") is None or not r["lock"] or est.get("status") != "ok":
            failed += 1
            continue
        e = est["wn"] - truth
        inside = abs(e) <= 1.96 * est["wn_std"]
        errors.append(e)
        covered += inside
        if est.get("damping_clamped"):
            clamped += 1
            clamped_covered += inside
    n = len(errors)
    return {
        "runs": len(seeds), "locked": n, "failed": failed,
        "coverage": covered / n if n else float("nan"),
        "clamped": clamped, "clamped_coverage": clamped_covered / clamped if clamped else float("nan"),
        "rmse": math.sqrt(sum(e * e for e in errors) / n) if n else float("nan"),
        "bias": statistics.fmean(errors) if n else float("nan"),
        "truth": truth,
    }


def consistent(observed, low, high, n):
    """Is `observed` of n runs consistent with a rate in [low, high] (2.58 binomial s.e.)?"""
    if n == 0:
        return True
    se_low = math.sqrt(low * (1 - low) / n)
    se_high = math.sqrt(high * (1 - high) / n) if high < 1 else 0.0
    return low - 2.58 * se_low <= observed <= high + 2.58 * se_high


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("driver")
    ap.add_argument("--seeds", type=int, default=1000)
    ap.add_argument("--first-seed", type=int, default=1000)
    ap.add_argument("--only", default=None, help="run the scenarios whose name matches this regex")
    ap.add_argument("--out", default=None, help="also write the table to this markdown file")
    ap.add_argument("--check", action="store_true", help="fail unless every scenario meets the target")
    a = ap.parse_args()
    if a.seeds < 1:
        ap.error(f"--seeds must be >= 1, got {a.seeds}")
    seeds = range(a.first_seed, a.first_seed + a.seeds)
    lines = ["| scenario | locked | coverage | clamped runs | their coverage | rmse rad/s | bias rad/s |",
             "|---|---|---|---|---|---|---|"]
    failures = []
    for name, flags in SCENARIOS.items():
        if a.only and not re.search(a.only, name):
            continue
        s = study(a.driver, flags, seeds)
        line = (f"| {name} | {s['locked']}/{s['runs']} | {s['coverage']:.3f} | {s['clamped']} | "
                f"{s['clamped_coverage']:.3f} | {s['rmse']:.4f} | {s['bias']:+.4f} |")
        lines.append(line)
        print(line, flush=True)
        if s["failed"]:
            failures.append(f"{name}: {s['failed']} of {s['runs']} runs did not lock a valid estimate")
        high = 1.0 if name in ONE_SIDED else 0.97
        if not consistent(s["coverage"], 0.93, high, s["locked"]):
            failures.append(f"{name}: coverage {s['coverage']:.3f} of {s['locked']} runs is not consistent "
                            f"with a rate in [0.93, {high:.2f}]")
        if s["clamped"] and not consistent(s["clamped_coverage"], 0.90, 1.0, s["clamped"]):
            failures.append(f"{name}: the {s['clamped']} clamped runs cover {s['clamped_coverage']:.3f}, "
                            "not consistent with a rate >= 0.90")
    if a.out:
        with open(a.out, "w") as f:
            f.write("\n".join(lines) + "\n")
    if a.check and failures:
        print("\n".join(["FAILED:"] + failures), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
