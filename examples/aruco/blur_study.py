#!/usr/bin/env python3
"""Motion blur and the camera path's zero: frames of the independent renderer
(aruco_render, camera-like) with an exposure centred on each frame's time stamp,
replayed by aruco_replay at locks of 0.25, 0.3, 0.4 and 0.6 s.

The frame at the step is exposed half before and half after it: during its second
half the marker already moves at -K*v_max (relative to the trolley), so its reading
is K*v_max*exposure/8 off the rest. Zeroing the rest on that frame (the paper's
zeroing of the first frame) offsets every later reading by as much, and the paper's
fit, which declares the offset known, turns it into an omega-n bias that grows as
the lock shortens (like a latency's). Two ways out, both measured here:
  - the zero from frames at rest before the step (--pre-roll: aruco_replay listens
    to frames stamped before the step and zeroes on their mean);
  - the library's defaults (--preset default), which estimate the offset.

Usage:
  blur_study.py --render BUILD/examples/aruco/aruco_render --replay BUILD/examples/aruco/aruco_replay
                [--seeds 8] [--exposures 0,1,3] [--pre-roll 0.3] [--work DIR] [--check [--quick]]

--check asserts (exit 1 otherwise):
  - the cause: with the step's frame as the zero, the readings of a 3 ms exposure sit
    K*v_max*e/8 (22.5 um) above those of an instantaneous one, within 20 %;
  - with a pre-roll the paper preset's omega-n no longer depends on the exposure
    (every lock: the largest and smallest median error within 0.1 % of each other);
  - the issue's camera targets on blurred frames with the library's defaults (no
    frame before the step): |omega-n error| <= 1 % at a 0.3 s lock and <= 0.2 % at
    0.6 s in every seed, and inside 1.96 sigma-hat in >= 90 % of the seeds at each lock.
What the check leaves out, measured (docs/camera.md): with a pre-roll the zero is the
tracker's reading at rest, which its pixel locking puts off the mean of its readings in
motion (about 7 um here); the paper's fit (offset known) and the defaults' (the offset
pinned by the idle frames) keep that error, and their sigma-hat does not include it.
"""
import argparse
import csv
import json
import os
import statistics
import subprocess
import sys
import tempfile

WN = 4.273
STEP_VELOCITY = 60.0  # aruco_render's default: the trolley's first step, mm/s
LOCKS = [(0.125, 0.25), (0.15, 0.3), (0.2, 0.4), (0.35, 0.6)]


def run(cmd):
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit("blur_study: %s failed (exit %d): %s%s" % (" ".join(cmd), p.returncode, p.stdout, p.stderr))
    return p.stdout


def render(args, directory, seed, exposure_ms, pre_roll):
    os.makedirs(directory, exist_ok=True)
    samples = max(5, int(round(exposure_ms * 5)))  # 5 sub-frames a millisecond, at least 5
    run([args.render, "--out", directory, "--camera-like", "--seed", str(seed), "--duration", repr(LOCKS[-1][1] + 0.01),
         "--exposure-ms", repr(exposure_ms), "--exposure-samples", str(samples), "--pre-roll", repr(pre_roll)])


def replay(args, directory, window, preset, track_csv=None):
    cmd = [args.replay, "--load", directory, "--window", "%g,%g" % window, "--estimate-zeta", "--preset", preset,
           "--json"]
    if track_csv:
        cmd += ["--track-csv", track_csv]
    p = subprocess.run(cmd, capture_output=True, text=True)
    out = json.loads(p.stdout)
    est = out.get("estimate") or {}
    if not out.get("locked") or est.get("wn") is None:
        sys.exit("blur_study: no estimate from %s: %s" % (" ".join(cmd), p.stdout))
    return 100 * (est["wn"] / WN - 1), 100 * est["wn_std"] / WN


def mean_reading_offset(track_csv):
    """Mean of measured - truth over the frames after the step (mm)."""
    with open(track_csv) as f:
        rows = [r for r in csv.DictReader(f) if float(r["t_s"]) > 0]
    return statistics.fmean(float(r["measured_relative_mm"]) - float(r["truth_relative_mm"]) for r in rows)


def needed_for_check(zero, preset, window):
    """The replays --check reads (--quick runs only these)."""
    if zero == "step frame":
        return preset == "default" or window == LOCKS[-1]
    return preset == "paper"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--render", required=True, help="aruco_render executable")
    ap.add_argument("--replay", required=True, help="aruco_replay executable")
    ap.add_argument("--seeds", type=int, default=8)
    ap.add_argument("--exposures", default="0,1,3", help="exposure times, ms (at 300 Hz: below 3.33)")
    ap.add_argument("--pre-roll", type=float, default=0.3, help="s of frames at rest before the step")
    ap.add_argument("--work", help="directory for the rendered frames (default: a temporary one)")
    ap.add_argument("--check", action="store_true", help="assert the targets (see above)")
    ap.add_argument("--quick", action="store_true", help="replay only what --check reads (the table has gaps)")
    args = ap.parse_args()
    exposures = [float(e) for e in args.exposures.split(",")]
    if args.seeds < 1 or any(not (0 <= e < 1000 / 300) for e in exposures):
        sys.exit("blur_study: --seeds must be >= 1 and every exposure in [0, 3.33) ms")
    work = args.work or tempfile.mkdtemp(prefix="blur_study_")
    failures = []

    # results[(exposure, zero, preset)][lock] = [(error %, sigma %)] over the seeds
    results = {}
    offsets = {}  # (exposure, seed) -> mean reading offset with the step's frame as the zero (mm)
    for e in exposures:
        for seed in range(1, args.seeds + 1):
            for zero, pre in (("step frame", 0.0), ("pre-roll", args.pre_roll)):
                d = os.path.join(work, "e%g_s%d_%s" % (e, seed, "pre" if pre else "step"))
                render(args, d, seed, e, pre)
                for preset in ("paper", "default"):
                    for window in LOCKS:
                        if args.quick and not needed_for_check(zero, preset, window):
                            continue
                        track = os.path.join(d, "track.csv") if (zero == "step frame" and preset == "paper" and
                                                                 window == LOCKS[-1]) else None
                        r = replay(args, d, window, preset, track)
                        results.setdefault((e, zero, preset), {}).setdefault(window[1], []).append(r)
                        if track:
                            offsets[(e, seed)] = mean_reading_offset(track)

    print("omega-n error through the camera path (camera-like frames, %d seeds): median (largest |error|), "
          "sigma-hat median, covered = |error| <= 1.96 sigma-hat" % args.seeds)
    print()
    print("| exposure | zero | preset | " + " | ".join("lock %g s" % w[1] for w in LOCKS) + " |")
    print("|---|---|---|" + "---|" * len(LOCKS))
    for (e, zero, preset), by_lock in results.items():
        cells = []
        for w in LOCKS:
            rows = by_lock.get(w[1])
            if not rows:
                cells.append("-")
                continue
            errs = [x[0] for x in rows]
            covered = sum(abs(x[0]) <= 1.96 * x[1] for x in rows)
            cells.append("%+.2f %% (%.2f), sigma %.2f %%, covered %d/%d" %
                         (statistics.median(errs), max(abs(x) for x in errs), statistics.median(x[1] for x in rows),
                          covered, len(rows)))
        print("| %g ms | %s | %s | %s |" % (e, zero, preset, " | ".join(cells)))
    print()
    if 0.0 in exposures:
        for e in exposures:
            if e == 0:
                continue
            shifts = [offsets[(e, s)] - offsets[(0.0, s)] for s in range(1, args.seeds + 1)]
            expected = STEP_VELOCITY * e * 1e-3 / 8  # the first step's K*v_max is aruco_render's 60 mm/s
            print("zero on the step's frame, %g ms exposure: readings %.2f um above the instantaneous exposure's "
                  "(median of %d seeds; K*v_max*e/8 = %.2f um)" %
                  (e, 1e3 * statistics.median(shifts), len(shifts), 1e3 * expected))
            if args.check and e >= 2 and not abs(statistics.median(shifts) - expected) <= 0.2 * expected:
                failures.append("the step frame's offset at %g ms is %.2f um, expected %.2f um +- 20 %%" %
                                (e, 1e3 * statistics.median(shifts), 1e3 * expected))

    if args.check:
        for w in LOCKS:
            medians = [statistics.median(x[0] for x in results[(e, "pre-roll", "paper")][w[1]]) for e in exposures]
            if len(medians) > 1 and not max(medians) - min(medians) <= 0.1:
                failures.append("with a pre-roll the paper preset still depends on the exposure at %g s: medians %s"
                                % (w[1], medians))
        for e in exposures:
            if e == 0:
                continue
            for zero in ("step frame",):
                by_lock = results[(e, zero, "default")]
                for lock, limit in ((0.3, 1.0), (0.6, 0.2)):
                    worst = max(abs(x[0]) for x in by_lock[lock])
                    if not worst <= limit:
                        failures.append("defaults, %g ms, zero %s: |error| %.3f %% at %g s (limit %g %%)" %
                                        (e, zero, worst, lock, limit))
                for w in LOCKS:
                    rows = by_lock[w[1]]
                    covered = sum(abs(x[0]) <= 1.96 * x[1] for x in rows)
                    if not covered >= 0.9 * len(rows):
                        failures.append("defaults, %g ms, zero %s: covered %d of %d at %g s" %
                                        (e, zero, covered, len(rows), w[1]))
        for f in failures:
            print("FAIL: " + f)
        if failures:
            return 1
        print("blur_study --check: the cause measured, and every target met")
    return 0


if __name__ == "__main__":
    sys.exit(main())
