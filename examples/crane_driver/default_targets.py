"""Any rig by default: the crane driver without the shaper's flags on rigs nobody described.

Usage:
    default_targets.py CRANE_DRIVER [--seeds N] [--out FILE.md] [--only REGEX] [--check]

Every row runs `crane_driver --json` with only what a user knows -- the move (K,
v_max, distance), the drive's acceleration where it has one -- and the rig's
camera: sigma = 0.5 mm, 300 Hz, 2 % dropped frames, +-0.3 ms stamps, an unknown
55 mm zero, the trolley's encoder, and 1 s of idle frames before the move (the
default preset's --listen 1). The rigs are sim/rig.hpp's Lagrangian rig (a
nonlinear pendulum, its damping on the swing, 1 % of critical), written apart from
the estimator's model:

  lab        a 0.54 m rope, at rest
  hook       hook and payload (425 + 120 mm), a second mode
  lab 800    the lab rope, a drive ramping at 800 mm/s^2
  swing P    the lab rope already swinging 6 mm at phase P (0, pi/2, pi, 3pi/2)
  short      a 0.15 m rope (wn 8.1 rad/s)
  long       a 2.5 m rope (wn 1.98): the 2.5 s move is shorter than the filter
  10 m       a 10 m rope, 1 m/s, a 20 m move, a 30 Hz camera, sigma 3 mm

For each row: the median and worst |error| of the identified wn against the rig's
first mode, the first mode's reduction against the unshaped pulse (same rig, same
drive, same swing), the largest |final position error|, the median move time
(from the step) and, for the short and long ropes, the move time of the best
declared window (--window 0.35,0.6 or 0.5,1.3 with the same flags), and what the
shaper decided (the lock's reasons, the median lock time).

--check (the ctest): fails unless every run completes on target (0.1 mm; 1 mm for
the 10 m rope), no command exceeds v_max or has the wrong sign, and the medians
meet the targets of docs/guide.md ("Any rig by default") -- with fewer than 20
seeds only on the rows the full run met with a margin (MET_WITH_MARGIN: a median
error at most 80 % of its target and a median residual at most 80 % of the one
the target allows), since a median of 3 seeds is not one of 20.
"""
import argparse
import json
import math
import re
import statistics
import subprocess
import sys

CAMERA = ("--noise", "0.5", "--sample-rate", "300", "--frame-drop", "0.02", "--jitter", "0.0003",
          "--offset", "55", "--rig-damping", "relative", "--zeta", "0.01")

G = 9810.0  # mm/s^2, sim/rig.hpp's gravity


def rope(length_mm):
    return ("--plant", "single", "--wn", repr(math.sqrt(G / length_mm)))


PHASES = (("0", 0.0), ("pi/2", math.pi / 2), ("pi", math.pi), ("3pi/2", 3 * math.pi / 2))

# (|wn error| %, first-mode reduction %, final position mm): the targets, medians of 20 seeds
ROWS = [
    ("lab", rope(540), (1.5, 99.5, 0.1)),
    ("hook", ("--plant", "double"), (1.5, 99.5, 0.1)),
    ("lab 800", rope(540) + ("--drive-accel", "800"), (1.5, 99.5, 0.1)),
    *[(f"swing {name}", rope(540) + ("--initial-swing", "6", "--swing-phase", repr(phase)), (2.0, 99.0, 0.1))
      for name, phase in PHASES],
    ("short", rope(150), (2.0, 99.0, 0.1)),
    ("long", rope(2500), (2.0, 99.0, 0.1)),
    ("10 m", rope(10000) + ("--v-max", "1000", "--distance", "20000", "--sample-rate", "30", "--noise", "3"),
     (2.5, 99.0, 1.0)),
]

WINDOWS = ("0.35,0.6", "0.5,1.3")

# Filled in from the full run (default_targets.py DRIVER --seeds 20), not tuned.
MET_WITH_MARGIN = ("lab", "hook", "swing 0", "swing pi/2", "swing pi", "swing 3pi/2", "short", "long", "10 m")


def run(driver, flags, seed):
    common = [x for i in range(0, len(CAMERA), 2) if CAMERA[i] not in flags for x in CAMERA[i:i + 2]]
    args = [driver, "--json", *common, *flags, "--seed", str(seed)]
    p = subprocess.run(args, capture_output=True, text=True, timeout=300)
    if p.returncode not in (0, 3):
        raise SystemExit(f"{' '.join(args)}: exit {p.returncode}: {p.stderr.strip()}")
    j = json.loads(p.stdout)
    ok = j["shaper"]["fault"] == "ok" and j["shaper"]["phase"] == "finished"
    err = j["estimate"]["wn_error_percent"]
    lock = j["lock"]
    return {
        "ok": ok,
        "fault": j["shaper"]["fault"],
        "wn_error": abs(err) if ok and err is not None else math.inf,
        "reduction": j["residual"]["first_mode_reduction_percent"] if ok else -math.inf,
        "final_error": abs(j["final_position_error"]),
        "move_time": j["move_time"] - lock["step_time"],
        "above_v_max": j["commands"]["above_v_max"],
        "wrong_sign": j["commands"]["wrong_sign"],
        "reason": lock["reason"],
        "elapsed": lock["elapsed"],
        "swing": lock["swing_estimated"],
        "damping_estimated": lock["damping_estimated"],
        "modes": lock["modes"],
        "latency_estimated": lock.get("latency_estimated", False),
        "latency_estimate": lock.get("latency"),
    }


def med(values):
    return statistics.median(values)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("driver")
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--out")
    ap.add_argument("--only")
    ap.add_argument("--check", action="store_true")
    a = ap.parse_args()
    lines = ["| rig | wn error median (worst) | 1st-mode reduction median (worst) | final error max | "
             "move time (declared-window best) | locked (median, reasons) | decided |",
             "|---|---|---|---|---|---|---|"]
    failures = []
    for name, flags, (err_target, red_target, final_target) in ROWS:
        if a.only and not re.search(a.only, name):
            continue
        runs = [run(a.driver, flags, s) for s in range(1, a.seeds + 1)]
        errs = [r["wn_error"] for r in runs]
        reds = [r["reduction"] for r in runs]
        finals = [r["final_error"] for r in runs]
        moves = [r["move_time"] for r in runs if r["ok"]]
        reasons = sorted({r["reason"] for r in runs})
        best = ""
        if name in ("short", "long"):
            window_moves = []
            for w in WINDOWS:
                wr = [run(a.driver, flags + ("--window", w), s) for s in range(1, a.seeds + 1)]
                if all(r["ok"] for r in wr):
                    window_moves.append(med([r["move_time"] for r in wr]))
            if window_moves:
                best = f" ({min(window_moves):.2f} s)"
                if moves and med(moves) > 1.1 * min(window_moves):
                    failures.append(f"{name}: move time {med(moves):.2f} s > 1.1 x the window's {min(window_moves):.2f} s")
        decided = (f"swing {sum(r['swing'] for r in runs)}/{len(runs)}, damping estimated "
                   f"{sum(r['damping_estimated'] for r in runs)}/{len(runs)}, two modes "
                   f"{sum(r['modes'] == 2 for r in runs)}/{len(runs)}")
        lines.append(f"| {name} | {med(errs):.2f} % ({max(errs):.2f} %) | {med(reds):.2f} % ({min(reds):.2f} %) | "
                     f"{max(finals):.3f} mm | {med(moves) if moves else math.nan:.2f} s{best} | "
                     f"{med([r['elapsed'] for r in runs]):.2f} s, {', '.join(reasons)} | {decided} |")
        print(lines[-1], flush=True)
        for r in runs:
            if not r["ok"]:
                failures.append(f"{name}: a run faulted ({r['fault']})")
            if r["above_v_max"] or r["wrong_sign"]:
                failures.append(f"{name}: a command above v_max or of the wrong sign")
        if max(finals) > final_target:
            failures.append(f"{name}: final position {max(finals):.3f} mm off (target {final_target} mm)")
        if a.seeds < 20 and name not in MET_WITH_MARGIN:
            continue
        if med(errs) > err_target:
            failures.append(f"{name}: median wn error {med(errs):.2f} % > {err_target} %")
        if med(reds) < red_target:
            failures.append(f"{name}: median first-mode reduction {med(reds):.2f} % < {red_target} %")
    if a.out:
        with open(a.out, "w") as f:
            f.write("\n".join(lines) + "\n")
    if a.check and failures:
        print("\n".join(["default_targets: FAILED"] + failures), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
