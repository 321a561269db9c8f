"""The whole rig in the loop (crane_driver --camera synthetic --stepper sim; run by ctest).

Usage: test_full_chain.py PATH_TO_crane_driver [--seeds N] [--ramped]

Through the full chain -- rendered frames, MarkerTracker, the shaper, SWL1 over a
pseudo-terminal, the firmware's C core, the trolley moved by its reference -- checks
scripts/demo's targets on the median of N seeds (5 by default, 20 with
SWAYLESS_TEST_FULL=1): |wn error| <= 1 % and first-mode reduction >= 99 %, and in every
run 6000 steps on the pins, no command above v_max or of the wrong sign. Then 1 % of the
serial bytes corrupted or dropped (camera none, 20 seeds): every run completes with
6000 steps or stops at rest with a reason, never a command above v_max. Then the rig
plants and frame losses through the chain, --log and its replay (--input), and the
refusals (exit 2). The ramped drive (--drive-accel 800 and 2000: the firmware executes the
ramps, the longer schedule streamed through its 32 segments) completes with 6000 steps,
no underrun, the swing cancelled; --ramped runs only that part (camera none: seconds).
"""
import argparse
import csv
import json
import os
import statistics
import subprocess
import sys
import tempfile

ap = argparse.ArgumentParser()
ap.add_argument("driver")
ap.add_argument("--seeds", type=int, default=20 if os.environ.get("SWAYLESS_TEST_FULL") == "1" else 5)
ap.add_argument("--ramped", action="store_true", help="only the ramped drive through the chain, camera none")
args = ap.parse_args()
failures = []
passed = 0
CHAIN = ("--camera", "synthetic", "--stepper", "sim")


def run(*a, timeout=300):
    if "--preset" not in a:  # the paper's preset: the numbers of the README's rows
        a = ("--preset", "paper", *a)
    return subprocess.run([args.driver, *a], capture_output=True, text=True, timeout=timeout)


def check(cond, what):
    global passed
    if cond:
        passed += 1
    else:
        failures.append(what)
        print("FAIL:", what)


def json_run(*a, codes=(0,)):
    p = run("--json", *a)
    check(p.returncode in codes, f"{a}: exit {p.returncode}, stderr {p.stderr!r}")
    return json.loads(p.stdout) if p.stdout else None


def safe_commands(j, what):
    c = j["commands"]
    check(not c["above_v_max"] and not c["wrong_sign"], f"{what}: commands {c}")


def ramped(camera, accel, seed=1):
    """A declared drive acceleration through the chain: the firmware ramps, streamed if long."""
    j = json_run("--camera", camera, "--stepper", "sim", "--plant", "double", "--drive-accel", accel,
                 "--seed", str(seed))
    if j is None:
        return
    ch, what = j["chain"], f"--camera {camera} --drive-accel {accel} seed {seed}"
    check(ch["completed"] and ch["stop_reason"] == "", f"{what}: completed ({ch['stop_reason']})")
    check(ch["pin_steps"] == 6000 and ch["scheduled_steps"] == 6000,
          f"{what}: 6000 steps ({ch['pin_steps']} of {ch['scheduled_steps']})")
    check(ch["underrun_stops"] == 0 and ch["watchdog_stops"] == 0 and ch["device_state"] == 2,
          f"{what}: no underrun, no watchdog stop, state {ch['device_state']}")
    if accel == "800":  # about 40 segments: more than the firmware's 32
        check(ch["segments_streamed"] > 0, f"{what}: the schedule was streamed ({ch['segments_streamed']} after E)")
    check(abs(j["final_position"] - 600) <= 0.2, f"{what}: trolley at {j['final_position']} mm")
    check(j["residual"]["first_mode_reduction_percent"] >= 99.0,
          f"{what}: first-mode reduction {j['residual']['first_mode_reduction_percent']}")
    check(abs(j["estimate"]["wn_error_percent"]) <= 3.0, f"{what}: wn error {j['estimate']['wn_error_percent']}")
    safe_commands(j, what)
    print(f"{what}: wn error {j['estimate']['wn_error_percent']:+.3f} %, first-mode reduction "
          f"{j['residual']['first_mode_reduction_percent']:.3f} %, {ch['segments_streamed']} segments streamed, "
          f"{ch['link_lines']} lines")


if args.ramped:
    for accel in ("800", "2000"):
        ramped("none", accel)
    print(f"{passed} checks passed, {len(failures)} failed")
    sys.exit(1 if failures else 0)

# --- scripts/demo's default: the paper's rig through the full chain ---
errors, reductions = [], []
for seed in range(1, args.seeds + 1):
    j = json_run(*CHAIN, "--seed", str(seed))
    if j is None:
        continue
    ch = j["chain"]
    errors.append(abs(j["estimate"]["wn_error_percent"]))
    reductions.append(j["residual"]["first_mode_reduction_percent"])
    check(ch["completed"] and ch["stop_reason"] == "", f"seed {seed}: completed ({ch['stop_reason']})")
    check(ch["pin_steps"] == 6000 and ch["scheduled_steps"] == 6000, f"seed {seed}: 6000 steps ({ch['pin_steps']})")
    check(ch["frames_tracked"] == ch["frames"], f"seed {seed}: every frame tracked ({ch['frames_tracked']})")
    check(abs(j["final_position"] - 600) <= 0.1, f"seed {seed}: trolley at {j['final_position']} mm")
    safe_commands(j, f"seed {seed}")
    if seed == 1:
        print(f"chain seed 1: wn error {j['estimate']['wn_error_percent']:+.4f} %, reduction "
              f"{reductions[-1]:.3f} %, tracker {ch['tracker_rms_error_mm']:.4f} mm rms, offset "
              f"{ch['tracker_offset_mm']:.3f} mm, {ch['link_lines']} lines, {ch['pty_bytes']} bytes over {ch['pty']}")
if errors:
    med_e, med_r = statistics.median(errors), statistics.median(reductions)
    print(f"chain, {len(errors)} seeds: median |wn error| {med_e:.4f} % (worst {max(errors):.4f}), "
          f"median reduction {med_r:.3f} % (worst {min(reductions):.3f})")
    check(med_e <= 1.0, f"median |wn error| {med_e} <= 1 %")
    check(med_r >= 99.0, f"median first-mode reduction {med_r} >= 99 %")

# --- 1 % of the serial bytes corrupted or dropped ---
completed = stopped = retries = 0
for seed in range(1, 21):
    j = json_run("--camera", "none", "--stepper", "sim", "--noise", "0.5", "--offset", "55", "--wire-error", "0.01",
                 "--seed", str(seed), codes=(0, 3))
    if j is None:
        continue
    ch = j["chain"]
    retries += ch["link_retries"]
    safe_commands(j, f"wire seed {seed}")
    check("still moving" not in ch["stop_reason"], f"wire seed {seed}: at rest ({ch['stop_reason']})")
    if ch["completed"]:
        completed += 1
        check(ch["pin_steps"] == 6000, f"wire seed {seed}: completed with {ch['pin_steps']} steps")
    else:
        stopped += 1
        check(ch["stop_reason"] != "", f"wire seed {seed}: a stop names its reason")
        print(f"wire seed {seed}: stopped at {j['final_position']:.2f} mm: {ch['stop_reason']}")
print(f"1 % wire errors, 20 seeds: {completed} completed, {stopped} stopped at rest, {retries} retries")

# --- the stops: a dead link (6 % byte errors: the firmware's watchdog ends the move) and a
# shaper fault (the host sends X) end at rest, with the reason ---
j = json_run("--camera", "none", "--stepper", "sim", "--noise", "0.5", "--wire-error", "0.06", "--seed", "1",
             codes=(0, 3))
ch = j["chain"]
check(not ch["completed"] and ch["stop_reason"].startswith("link: ") and ch["device_state"] == 4
      and ch["watchdog_stops"] == 1 and "still moving" not in ch["stop_reason"],
      f"6 % wire errors: stopped by the watchdog, at rest: {ch}")
safe_commands(j, "6 % wire errors")
dead_link_at = j["final_position"]
# the same stop in the human-readable report: exit 3 with the report (it once read the filter of a move that
# stopped before the lock and exited 1)
p = run("--camera", "none", "--stepper", "sim", "--noise", "0.5", "--wire-error", "0.06", "--seed", "1")
check(p.returncode == 3 and "no filter: the move stopped before the shaper locked" in p.stdout,
      f"6 % wire errors, text report: exit {p.returncode}, stderr {p.stderr!r}")
j = json_run("--camera", "none", "--stepper", "sim", "--plant", "double", "--estimator", "pointwise", codes=(3,))
ch = j["chain"]
check(j["shaper"]["fault"] != "ok" and ch["stop_reason"].startswith("shaper: ") and ch["device_state"] == 3
      and not ch["completed"] and "still moving" not in ch["stop_reason"],
      f"shaper fault: X, stopped at rest: {j['shaper']['fault']} {ch}")
print(f"stops: dead link at {dead_link_at:.2f} mm by the watchdog; shaper fault {j['shaper']['fault']} at "
      f"{j['final_position']:.2f} mm by X")

# --- a ramped drive through the chain (the rendered frames too) ---
for accel in ("800", "2000"):
    ramped("none", accel)
ramped("synthetic", "800")

# --- the rig plants, frame losses and stamp jitter through the chain ---
for plant in ("single", "double"):
    j = json_run(*CHAIN, "--plant", plant, "--frame-drop", "0.02", "--jitter", "0.0003")
    if j is None:
        continue
    ch = j["chain"]
    check(ch["completed"] and ch["pin_steps"] == 6000, f"{plant}: completed, {ch['pin_steps']} steps")
    check(ch["frames_lost"] > 0, f"{plant}: frames were dropped")
    safe_commands(j, plant)
    print(f"{plant} through the chain: wn error {j['estimate']['wn_error_percent']:+.3f} %, first-mode reduction "
          f"{j['residual']['first_mode_reduction_percent']:.2f} %, {ch['frames_lost']} frames lost")

# --- the log ---
with tempfile.TemporaryDirectory() as tmp:
    path = os.path.join(tmp, "run.csv")
    j = json_run("--camera", "none", "--stepper", "sim", "--log", path)
    with open(path) as f:
        rows = list(csv.DictReader(f))
    check(len(rows) == j["chain"]["frames"], f"--log: {len(rows)} rows for {j['chain']['frames']} frames")
    check(set(rows[0]) == {"t_s", "measured_mm", "wn_estimate_rad_s", "command_mm_s", "trolley_mm", "payload_mm"},
          f"--log columns {list(rows[0])}")
    check(abs(float(rows[-1]["trolley_mm"]) - 600) <= 0.1, f"--log: last trolley {rows[-1]['trolley_mm']}")
    # the replay: the same identification and design from the recorded frames
    orig = json_run(*CHAIN, "--seed", "4", "--log", path)
    rep = json_run("--input", path, "--command-latency", "0.05")
    check(rep["shaper"]["fault"] == "ok" and abs(rep["estimate"]["t_lock"] - orig["estimate"]["t_lock"]) <= 1e-9,
          f"--input: locked at {rep['estimate']['t_lock']} as the run did ({orig['estimate']['t_lock']})")
    check(abs(rep["estimate"]["wn"] - orig["estimate"]["wn"]) <= 1e-6 * orig["estimate"]["wn"],
          f"--input: wn {rep['estimate']['wn']} as the run's {orig['estimate']['wn']}")
    check(all(abs(a - b) <= 1e-6 for a, b in zip(rep["profile"]["switch_times"], orig["profile"]["switch_times"])),
          f"--input: switch times {rep['profile']['switch_times']} as the run's {orig['profile']['switch_times']}")
    print(f"replay of a chain log: wn {rep['estimate']['wn']:.9f} (run {orig['estimate']['wn']:.9f})")
    with open(os.path.join(tmp, "short.csv"), "w") as f:
        f.write("t_s,measured_mm,trolley_mm\n0,1,0\n0.1,1.2,0.6\n")
    p = run("--input", os.path.join(tmp, "short.csv"))
    check(p.returncode == 2 and "no lock" in p.stderr, f"--input too short: exit {p.returncode} {p.stderr!r}")
    with open(os.path.join(tmp, "bad.csv"), "w") as f:
        f.write("t_s,measured_mm,trolley_mm\n0,abc,0\n")
    p = run("--input", os.path.join(tmp, "bad.csv"))
    check(p.returncode == 2 and "'abc' is not a number" in p.stderr and "line 2" in p.stderr,
          f"--input with a bad cell: exit {p.returncode} {p.stderr!r}")
    # a relative log (no trolley column: the trolley as the shaper commands it), bad and short
    with open(os.path.join(tmp, "relative_bad.csv"), "w") as f:
        f.write("t_s,relative_mm\n0,0\n0.01,x\n")
    p = run("--input", os.path.join(tmp, "relative_bad.csv"))
    check(p.returncode == 2 and "'x' is not a number" in p.stderr and "relative_mm" in p.stderr,
          f"--input relative log with a bad cell: exit {p.returncode} {p.stderr!r}")
    with open(os.path.join(tmp, "relative_short.csv"), "w") as f:
        f.write("t_s,relative_mm\n0,0\n0.1,-1\n")
    p = run("--input", os.path.join(tmp, "relative_short.csv"))
    check(p.returncode == 2 and "no lock" in p.stderr, f"--input relative log too short: exit {p.returncode} {p.stderr!r}")
    with open(os.path.join(tmp, "no_measure.csv"), "w") as f:
        f.write("t_s,swing\n0,0\n")
    p = run("--input", os.path.join(tmp, "no_measure.csv"))
    check(p.returncode == 2 and "measured_mm" in p.stderr, f"--input without a measurement column: {p.stderr!r}")
    p = run("--input", os.path.join(tmp, "missing.csv"))
    check(p.returncode == 2 and "cannot open" in p.stderr, f"--input missing: exit {p.returncode} {p.stderr!r}")
    p = run("--log", os.path.join(tmp, "no", "such", "dir", "run.csv"))
    check(p.returncode == 2 and "--log" in p.stderr, f"--log to a missing directory: exit {p.returncode} {p.stderr!r}")

# --- refusals: exit 2, one line naming the flag and the value ---
for bad, needle in ((("--camera", "synthetic", "--stepper", "none"), "--stepper sim"),
                    ((*CHAIN, "--noise", "0.5"), "--noise 0.5"),
                    (("--wire-error", "0.01"), "--wire-error 0.01"),
                    (("--camera", "none", "--stepper", "sim", "--wire-error", "1.5"), "wire_error"),
                    (("--camera", "none", "--stepper", "sim", "--encoder", "off"), "--encoder off"),
                    (("--camera", "webcam"), "--camera")):
    p = run(*bad)
    check(p.returncode == 2 and needle in p.stderr and p.stdout == "",
          f"{bad}: exit {p.returncode}, stderr {p.stderr!r}, stdout {p.stdout[:80]!r}")

print(f"{passed} checks passed, {len(failures)} failed")
sys.exit(1 if failures else 0)
