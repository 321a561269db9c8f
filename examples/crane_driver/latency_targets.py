"""A drive that executes every command late, nobody told: the crane driver's defaults on a model of a real crane.

Usage:
    latency_targets.py CRANE_DRIVER [--seeds N] [--out FILE.md] [--check]

The rig is a model of the lab crane of the public dataset (Kryptopher/adaptive-
input-shaping; docs/real_rigs.md, "A drive that executes late"): sim/rig.hpp's
Lagrangian pendulum with its first mode at 3.262 rad/s (the 0.9 m rope), damping
0.2 % on the swing, an angle encoder on the trolley (the swing relative to the
trolley in steps of 1.41 mm, 0.2 mm of electrical noise) at 100 Hz with
default_targets.py's 2 % lost frames, +-0.3 ms stamps and unknown 55 mm zero, no trolley
encoder (the shaper knows the trolley as commanded), and the drive executing
every command D late. Seed k of N draws D = 80 ms * (k - 1) / (N - 1): latencies
anywhere in 0-80 ms. The shaper gets K = 0.25, v_max = 150 mm/s, distance 1000
mm and nothing else (the default preset: 1 s of idle frames, the adaptive lock,
the latency estimated where no encoder is fed).

Reported: faults, the median and worst |error| of the identified wn against the
rig's first mode, the first mode's reduction against the unshaped pulse of the
same late drive, the largest |final position error|, the estimated latency
against the drive's, and the same rows with --latency-fit declared (the latency
ignored, the behaviour before it was estimated).

--check (the ctest): fails unless no run faults, every move ends within 0.5 mm of
the target, the median wn error is at most 1 % and the median reduction at least
99 % (the targets of the issue "Real hardware" for this rig); with fewer than 20
seeds the medians are checked with the same targets (the full run meets them
with a wide margin: docs/real_rigs.md).
"""
import argparse
import math
import statistics
import sys

from default_targets import run

RIG = ("--plant", "single", "--wn", "3.262", "--zeta", "0.002", "--rig-damping", "relative", "--sample-rate", "100",
       "--quantisation", "1.41", "--noise", "0.2", "--encoder", "off", "--K", "0.25", "--v-max", "150", "--distance",
       "1000")
MAX_LATENCY = 0.08  # s


def latency_of(seed, seeds):
    return MAX_LATENCY * (seed - 1) / max(seeds - 1, 1)


def rows(driver, seeds, extra):
    out = []
    for seed in range(1, seeds + 1):
        d = latency_of(seed, seeds)
        r = run(driver, RIG + ("--drive-latency", repr(d)) + extra, seed)
        r["latency"] = d
        out.append(r)
    return out


def summary(name, rs):
    ok = [r for r in rs if r["ok"]]
    faults = len(rs) - len(ok)
    errs = sorted(r["wn_error"] for r in rs)
    reds = sorted(r["reduction"] for r in rs)
    final = max(r["final_error"] for r in rs)
    line = (f"| {name} | {faults} | {statistics.median(errs):.2f} % / {errs[-1]:.2f} % | "
            f"{statistics.median(reds):.2f} % / {reds[0]:.2f} % | {final:.3f} mm |")
    return line, faults, statistics.median(errs), statistics.median(reds), final


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("driver")
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--out")
    ap.add_argument("--check", action="store_true")
    a = ap.parse_args()
    estimated = rows(a.driver, a.seeds, ())
    ignored = rows(a.driver, a.seeds, ("--latency-fit", "declared"))
    lines = ["| shaper | faults | wn error (median / worst) | first-mode reduction (median / worst) | "
             "largest final error |", "|---|---|---|---|---|"]
    est_line, faults, err, red, final = summary("defaults (latency estimated)", estimated)
    lines.append(est_line)
    lines.append(summary("--latency-fit declared (ignored)", ignored)[0])
    lines.append("")
    lines.append("| drive latency | estimated | wn error | reduction | lock |")
    lines.append("|---|---|---|---|---|")
    for r in estimated:
        lat = f"{1e3 * r['latency_estimate']:.1f} ms" if r["latency_estimated"] else "not kept"
        lines.append(f"| {1e3 * r['latency']:.1f} ms | {lat} | {r['wn_error']:.2f} % | {r['reduction']:.2f} % | "
                     f"{r['elapsed']:.2f} s ({r['reason']}) |")
    text = "\n".join(lines)
    print(text)
    if a.out:
        with open(a.out, "w") as f:
            f.write(text + "\n")
    if a.check:
        problems = []
        if faults:
            problems.append(f"{faults} runs faulted")
        if not final <= 0.5:
            problems.append(f"a move ended {final:.3f} mm from the target (> 0.5 mm)")
        if not err <= 1.0:
            problems.append(f"median wn error {err:.2f} % > 1 %")
        if not red >= 99.0:
            problems.append(f"median reduction {red:.2f} % < 99 %")
        if any(r["above_v_max"] or r["wrong_sign"] for r in estimated):
            problems.append("a command above v_max or of the wrong sign")
        if problems:
            sys.exit("latency_targets: " + "; ".join(problems))


if __name__ == "__main__":
    main()
