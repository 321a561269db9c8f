"""crane_driver's recorded and hardware modes (run by ctest).

Usage:
  test_modes.py video    CRANE_DRIVER --replay ARUCO_REPLAY --render ARUCO_RENDER --dir SCRATCH
  test_modes.py hardware CRANE_DRIVER --device SWL1_PTY_DEVICE

video: `--camera video:DIR` replays a recorded sequence open loop through MarkerTracker and
the shaper. A sequence saved by `aruco_replay --save` (the paper's rig, wn = 4.273 rad/s,
zeta = 0) must give |wn/4.273 - 1| <= 2 % (the tolerance of ctest example_aruco_replay_files
on the same sequence); one rendered by the independent `aruco_render` (zeta = 0.01) must
give <= 0.2 % (example_aruco_independent_clean's). Then --dry-run on a recording, and the
recorded-input errors: exit 2 naming the directory, the line, the file.

hardware: --dry-run prints the SWL1 lines (checked here against an independent CRC-16 and
the reported schedule) and opens no port; the travel limits are required and enforced
(exit 2 with the values); --camera realsense without the SDK exits 2; --stepper PATH runs
the host in wall-clock time against swl1_pty_device (SWL1's DeviceModel on a pty) and the
drive must end the schedule at 6000 steps.
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile

ap = argparse.ArgumentParser()
ap.add_argument("part", choices=("video", "hardware"))
ap.add_argument("driver")
ap.add_argument("--replay")
ap.add_argument("--render")
ap.add_argument("--dir")
ap.add_argument("--device")
args = ap.parse_args()
failures = []
passed = 0
LIMITS = ("--travel-min", "-10", "--travel-max", "700")


def run(*a, timeout=120):
    if "--preset" not in a:  # the paper's preset: the numbers these checks were written for
        a = ("--preset", "paper", *a)
    return subprocess.run([args.driver, *a], capture_output=True, text=True, timeout=timeout)


def check(cond, what):
    global passed
    if cond:
        passed += 1
    else:
        failures.append(what)
        print("FAIL:", what)


def json_run(*a, codes=(0,), timeout=120):
    p = run("--json", *a, timeout=timeout)
    check(p.returncode in codes, f"{a}: exit {p.returncode}, stderr {p.stderr!r}")
    return json.loads(p.stdout) if p.stdout else None


def bad_input(a, *needles):
    p = run(*a)
    ok = p.returncode == 2 and p.stdout == "" and all(n in p.stderr for n in needles)
    check(ok, f"{a}: exit {p.returncode}, want 2 and {needles} in stderr {p.stderr!r}")
    return p


def crc16(body):  # CRC-16/CCITT-FALSE, independent of protocol.hpp
    crc = 0xFFFF
    for b in body.encode():
        crc ^= b << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) & 0xFFFF if crc & 0x8000 else (crc << 1) & 0xFFFF
    return crc


assert crc16("123456789") == 0x29B1


def on_pty_device(*flags):
    """crane_driver --stepper SLAVE FLAGS against a fresh swl1_pty_device: (slave, the
    driver's JSON or None, the device's summary)."""
    dev = subprocess.Popen([args.device], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        slave = dev.stdout.readline().strip()
        check(slave.startswith("/dev/"), f"swl1_pty_device: slave {slave!r}")
        j = json_run("--stepper", slave, *flags, timeout=60)
    finally:
        dev.stdin.close()
        summary = dev.stdout.readline()
        dev.wait(timeout=10)
    return slave, j, json.loads(summary)


def fields(line):
    body, _, crc = line.partition("*")
    check(len(crc) == 4 and int(crc, 16) == crc16(body), f"line {line!r}: CRC")
    return body.split()


def check_lines(host, schedule, what):
    """Z 1, V 2 at the first step, S ... E at the lock: against the reported schedule."""
    lines = host["lines"]
    f = [fields(l["line"]) for l in lines]
    check([x[0] for x in f[:2]] == ["Z", "V"] and f[0][1] == "1" and f[1][1] == "2", f"{what}: Z 1, V 2: {f[:2]}")
    v = schedule["velocities"][0]
    check(int(f[1][2]) == round(v * 10 * 1000), f"{what}: V at {v} mm/s = {f[1][2]} millisteps/s")
    segs = [x for x in f if x[0] == "S"]
    end = [x for x in f if x[0] == "E"]
    times = schedule["switch_times_from_step"]
    check(len(segs) == len(times) and len(end) == 1, f"{what}: {len(segs)} S lines for {len(times)} switches, E")
    check(all(int(s[3]) == round(t * 1e6) for s, t in zip(segs, times)), f"{what}: S end times {segs} vs {times}")
    total = sum(int(s[4]) for s in segs)
    check(total == schedule["total_steps"] == 6000 and end and int(end[0][3]) == total,
          f"{what}: {total} steps in S, E {end}")
    check([int(x[1]) for x in f] == list(range(1, len(f) + 1)), f"{what}: seqs 1..{len(f)}")


if args.part == "video":
    os.makedirs(args.dir, exist_ok=True)
    saved = os.path.join(args.dir, "saved")
    rendered = os.path.join(args.dir, "rendered")
    for d in (saved, rendered):
        shutil.rmtree(d, ignore_errors=True)
        os.makedirs(d)
    p = subprocess.run([args.replay, "--save", saved, "--seed", "5"], capture_output=True, text=True, timeout=120)
    check(p.returncode == 0, f"aruco_replay --save: exit {p.returncode} {p.stderr!r}")
    p = subprocess.run([args.render, "--out", rendered, "--duration", "0.7"], capture_output=True, text=True,
                       timeout=120)
    check(p.returncode == 0, f"aruco_render: exit {p.returncode} {p.stderr!r}")

    for d, tol, what in ((saved, 0.02, "aruco_replay --save"), (rendered, 0.002, "aruco_render")):
        j = json_run("--camera", "video:" + d)
        if j is None:
            continue
        err = j["estimate"]["wn"] / 4.273 - 1
        c = j["camera"]
        print(f"video {what}: wn {j['estimate']['wn']:.6f} ({100 * err:+.4f} %), zeta {j['estimate']['zeta']:.5f}, "
              f"{c['frames']} of {c['frames_in_sequence']} frames, {c['missed']} missed, tracker "
              f"{c['tracker_rms_error_mm']} mm rms about {c['tracker_offset_mm']} mm, lock at "
              f"{j['estimate']['t_lock']} s, {j['schedule']['total_steps']} steps")
        check(abs(err) <= tol, f"{what}: |wn/4.273 - 1| = {abs(err)} <= {tol}")
        check(j["open_loop"] and j["lock"]["locked"] and j["shaper"]["fault"] == "ok" and j["host"] is None,
              f"{what}: locked, open loop, no host: {j['lock']} {j['shaper']}")
        check(c["missed"] == 0 and c["frames"] == c["frames_tracked"], f"{what}: every frame tracked: {c}")
        check(j["schedule"]["total_steps"] == 6000 and len(j["profile"]["switch_times"]) == 5,
              f"{what}: schedule {j['schedule']}")
    # a recording whose clock does not start at 0: the shaper's clock starts at its first frame
    shifted = os.path.join(args.dir, "shifted")
    shutil.rmtree(shifted, ignore_errors=True)
    shutil.copytree(rendered, shifted)
    with open(os.path.join(shifted, "sequence.csv")) as f:
        rows = f.read().splitlines()
    with open(os.path.join(shifted, "sequence.csv"), "w") as f:
        f.write(rows[0] + "\n")
        for r in rows[1:]:
            c = r.split(",")
            c[1] = repr(float(c[1]) + 12.5)
            f.write(",".join(c) + "\n")
    a, b = json_run("--camera", "video:" + rendered), json_run("--camera", "video:" + shifted)
    if a and b:
        check(abs(a["estimate"]["wn"] - b["estimate"]["wn"]) <= 1e-9 * a["estimate"]["wn"]
              and abs(a["estimate"]["t_lock"] - b["estimate"]["t_lock"]) < 1e-9,
              f"times from 12.5 s: wn {b['estimate']['wn']} vs {a['estimate']['wn']}, lock {b['estimate']['t_lock']}")
    p = run("--camera", "video:" + saved)
    check(p.returncode == 0 and "recorded sequence" in p.stdout and "wn = " in p.stdout,
          f"video report: exit {p.returncode} {p.stdout!r}")

    # --dry-run on a recording: the lines the drive would get, no port
    j = json_run("--camera", "video:" + rendered, "--stepper", "/dev/ttyNOPE-swayless", "--dry-run", *LIMITS)
    if j:
        check(j["host"]["mode"] == "dry-run" and not j["host"]["port_opened"], f"video --dry-run: {j['host']}")
        check_lines(j["host"], j["schedule"], "video --dry-run")

    # --- recorded-input errors: exit 2, naming what is wrong ---
    with tempfile.TemporaryDirectory() as tmp:
        bad_input(("--camera", "video:" + os.path.join(tmp, "nope")), "cannot read", "nope/sequence.csv")

        def copy(name, edit=None, drop=None):
            d = os.path.join(tmp, name)
            shutil.copytree(rendered, d)
            if edit:
                path = os.path.join(d, "sequence.csv")
                with open(path) as f:
                    rows = f.read().splitlines()
                with open(path, "w") as f:
                    f.write("\n".join(edit(rows)) + "\n")
            if drop:
                os.remove(os.path.join(d, drop))
            return "video:" + d

        def bad_cell(rows):
            rows[3] = rows[3].replace(",", ",x", 1)
            return rows

        bad_input(("--camera", copy("cell", bad_cell)), "line 4", "column 't_s'", "is not a finite number")
        bad_input(("--camera", copy("cells", lambda r: r[:5] + ["7,0.1"] + r[6:])), "line 6", "2 cells")
        bad_input(("--camera", copy("header", lambda r: ["t,x"] + r[1:])), "line 1", "header")
        bad_input(("--camera", copy("order", lambda r: r[:3] + [r[4], r[3]] + r[5:])), "line 5", "must be after")
        bad_input(("--camera", copy("empty", lambda r: r[:1])), "has no frames")
        bad_input(("--camera", copy("short", lambda r: r[:60])), "no lock", "before the identification window")
        bad_input(("--camera", copy("frame", drop="frame_00010.png")), "cannot read frame", "frame_00010.png")
        with open(os.path.join(tmp, "garbage.png"), "w") as f:
            f.write("not a png")
        d = copy("garbage")
        shutil.copy(os.path.join(tmp, "garbage.png"), os.path.join(d[6:], "frame_00003.png"))
        bad_input(("--camera", d), "frame_00003.png")
    # the flags of the simulated crane, and the closed loop, are refused
    bad_input(("--camera", "video:" + saved, "--noise", "0.5"), "--noise", "recorded sequence")
    bad_input(("--camera", "video:" + saved, "--plant", "double"), "--plant")
    bad_input(("--camera", "video:" + saved, "--stepper", "sim"), "open loop", "--stepper sim")
    bad_input(("--camera", "video:" + saved, "--stepper", "/dev/ttyUSB0", *LIMITS), "--dry-run")
    bad_input(("--camera", "video:"), "--camera")

else:
    # --- --dry-run: the lines, no port ---
    for stepper in (("--stepper", "/dev/ttyNOPE-swayless"), ()):
        j = json_run(*stepper, "--dry-run", *LIMITS)
        if j is None:
            continue
        h = j["host"]
        check(h["mode"] == "dry-run" and not h["port_opened"] and h["port"] == (stepper[1] if stepper else None),
              f"--dry-run {stepper}: {h}")
        from_step = {"switch_times_from_step": j["profile"]["switch_times"],
                     "velocities": j["profile"]["velocities"], "total_steps": j["stepper"]["total_steps"]}
        check_lines(h, from_step, f"--dry-run {stepper}")
        check(h["profile_min_mm"] == 0 and abs(h["profile_max_mm"] - 600) < 1e-6, f"profile extent {h}")
        check(j["shaper"]["command_latency"] == 0.05 and j["residual"]["first_mode_reduction_percent"] > 99,
              f"--dry-run: latency {j['shaper']['command_latency']}, reduction {j['residual']}")
    p = run("--stepper", "/dev/ttyNOPE-swayless", "--dry-run", *LIMITS)
    check(p.returncode == 0 and "dry run: no port opened" in p.stdout and "Z 1*" in p.stdout and "E " in p.stdout,
          f"--dry-run report: {p.returncode} {p.stdout[-600:]!r}")
    print("dry run lines:\n" + "\n".join(l for l in p.stdout.splitlines() if l.startswith("  t = ")))

    # --- the travel limits ---
    bad_input(("--stepper", "/dev/ttyUSB0"), "needs explicit travel limits", "--travel-min (not given)",
              "--travel-max (not given)")
    bad_input(("--dry-run", "--travel-min", "-10"), "--travel-min -10 --travel-max (not given)")
    bad_input(("--dry-run", "--travel-min", "0", "--travel-max", "500"), "--distance 600", "outside",
              "--travel-min 0 --travel-max 500")
    bad_input(("--dry-run", "--travel-min", "0", "--travel-max", "700", "--distance", "-600"), "--distance -600")
    bad_input(("--dry-run", "--travel-min", "5", "--travel-max", "700"), "the start, 0 mm", "--travel-min 5")
    bad_input(("--dry-run", "--travel-min", "700", "--travel-max", "-10"), "--travel-min < --travel-max")
    bad_input(("--travel-min", "-10", "--travel-max", "700"), "need --stepper PATH or --dry-run")
    bad_input(("--stepper", "sim", "--dry-run", *LIMITS), "--dry-run with --stepper sim")
    bad_input(("--camera", "synthetic", "--dry-run", *LIMITS), "--camera synthetic")
    # a ramped drive: the first step's ramp as V lines, the ramped schedule streamed (E after
    # the first segments, the rest after it)
    j = json_run("--plant", "double", "--drive-accel", "800", "--dry-run", *LIMITS)
    if j:
        f = [fields(l["line"]) for l in j["host"]["lines"]]
        steps = [x for x in f if x[0] == "V"]
        segs = [x for x in f if x[0] == "S"]
        end = [i for i, x in enumerate(f) if x[0] == "E"]
        check(len(steps) >= 3 and int(steps[-1][2]) == 600000, f"--drive-accel 800 --dry-run: the ramp's V lines {steps}")
        check(len(segs) > 32 and len(end) == 1 and int(f[end[0]][2]) == len(segs) and end[0] < len(f) - 1
              and sum(int(x[4]) for x in segs) == int(f[end[0]][3]) == 6000,
              f"--drive-accel 800 --dry-run: {len(segs)} S lines, E {f[end[0]] if end else None}")
        check([int(x[1]) for x in f] == list(range(1, len(f) + 1)), "--drive-accel 800 --dry-run: seqs 1..n")
    # the whole profile: a backwards move whose profile is fine, then limits it leaves
    j = json_run("--dry-run", "--distance", "-600", "--travel-min", "-600", "--travel-max", "0")
    if j:
        check(abs(j["host"]["profile_min_mm"] + 600) < 1e-6, f"backwards profile {j['host']}")

    # --- --camera realsense: a build without the SDK refuses it; one with it needs a real drive ---
    p = run("--camera", "realsense")
    if "built without librealsense" in p.stderr:
        bad_input(("--camera", "realsense"), "--camera realsense", "built without librealsense")
        bad_input(("--camera", "realsense", "--stepper", "/dev/ttyUSB0", *LIMITS), "built without librealsense")
    else:
        bad_input(("--camera", "realsense"), "--camera realsense needs --stepper /dev/ttyX")

    # --- --stepper PATH: the wall-clock host against a DeviceModel on a pty ---
    bad_input(("--stepper", "/dev/ttyNOPE-swayless", *LIMITS), "/dev/ttyNOPE-swayless", "cannot open")
    bad_input(("--stepper", "/dev/ttyNOPE-swayless", *LIMITS, "--frame-drop", "0.1"), "--frame-drop 0.1")
    slave, j, d = on_pty_device(*LIMITS, "--noise", "0.05")
    if j:
        h = j["host"]
        print(f"--stepper {slave}: wn error {j['estimate']['wn_error_percent']:+.4f} %, {len(h['lines'])} lines, "
              f"{h['heartbeats']} heartbeats ({h['heartbeats_failed']} unanswered), {h['retries']} retries, frames "
              f"up to {1e3 * h['max_frame_lateness_s']:.2f} ms late; the drive {h['device']}; device saw {d}")
        check(h["mode"] == "serial" and h["completed"] and h["stop_reason"] == "", f"serial: completed {h}")
        check(h["scheduled_steps"] == 6000 and h["device"] and h["device"]["position_steps"] == 6000
              and h["device"]["state"] == 2, f"serial: the drive at {h['device']}")
        check(abs(j["estimate"]["wn_error_percent"]) < 1, f"serial: wn error {j['estimate']['wn_error_percent']}")
        check(h["heartbeats"] > 50 and h["heartbeats_failed"] == 0, f"serial: heartbeats {h['heartbeats']}")
        segs = [fields(l["line"]) for l in h["lines"] if l["event"] == "schedule"][:-1]
        check([int(x[3]) for x in segs] == [round(t * 1e6) for t in j["schedule"]["switch_times_from_step"]]
              and sum(int(x[4]) for x in segs) == 6000, f"serial: the S lines {segs}")
        events = [l["event"] for l in h["lines"]]
        check(events[:2] == ["zero", "step"] and events.count("schedule") == 6, f"serial: events {events}")
    check(d["refused"] == 0 and d["segments"] == 5 and d["schedule_steps"] == 6000
          and d["position_at_schedule_end"] == 6000 and d["state"] == 2, f"device summary {d}")

    # --- the same with a ramped drive: the schedule streamed on the wall clock ---
    slave, j, d = on_pty_device(*LIMITS, "--noise", "0.05", "--plant", "double", "--drive-accel", "800")
    if j:
        h = j["host"]
        check(h["completed"] and h["stop_reason"] == "" and h["scheduled_steps"] == 6000 and h["device"]
              and h["device"]["position_steps"] == 6000 and h["device"]["state"] == 2,
              f"serial --drive-accel 800: completed at the drive's {h['device']} ({h['stop_reason']})")
        print(f"--stepper {slave} --drive-accel 800: {len(h['lines'])} lines, {h['retries']} retries; device saw {d}")
    check(d["segments_received"] > 32 and d["steps_received"] == 6000 and d["state"] == 2,
          f"serial --drive-accel 800: the device received {d}")

print(f"{passed} checks passed, {len(failures)} failed")
sys.exit(1 if failures else 0)
