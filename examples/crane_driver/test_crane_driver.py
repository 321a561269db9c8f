"""Tests of the crane_driver example program (run by ctest).

Usage: test_crane_driver.py PATH_TO_crane_driver
Checks the issue's targets on the default run, the JSON schema, the pendulum
plant, and that bad input exits 2 with a one-line error naming the value.
"""
import json
import subprocess
import sys

DRIVER = sys.argv[1]
failures = []
passed = 0


def run(*args):
    return subprocess.run([DRIVER, *args], capture_output=True, text=True, timeout=120)


def check(cond, what):
    global passed
    if cond:
        passed += 1
    else:
        failures.append(what)
        print("FAIL:", what)


def json_run(*args):
    p = run("--json", *args)
    check(p.returncode == 0, f"{args}: exit {p.returncode}, stderr {p.stderr!r}")
    return json.loads(p.stdout)


# Default run: the paper's rig, noise-free 300 Hz.
d = json_run()
for key in ("plant", "estimate", "filter", "profile", "final_position", "residual_amplitude",
            "pulse_residual_amplitude", "reduction_percent"):
    check(key in d, f"JSON has {key}")
check(set(("wn", "zeta")) <= set(d["plant"]), "plant.wn, plant.zeta")
check(set(("wn", "zeta", "cond", "t_lock")) <= set(d["estimate"]), "estimate fields")
check(set(("K", "T", "A1")) <= set(d["filter"]), "filter fields")
check(len(d["profile"]["switch_times"]) == 5 and len(d["profile"]["velocities"]) == 5, "5 switches")
check(d["reduction_percent"] >= 99.9, f"default reduction {d['reduction_percent']} >= 99.9")
check(abs(d["final_position"] - 600) <= 0.1, f"final position {d['final_position']} within 0.1 mm of 600")
check(d["stepper"]["total_steps"] == 6000, "stepper gets exactly 6000 steps")
check(abs(d["estimate"]["wn"] - 4.273) / 4.273 < 1e-5, f"estimate wn {d['estimate']['wn']}")
check(abs(d["pulse_residual_amplitude"] - d["residual_amplitude"]) > 1, "pulse swings, shaped does not")
print(f"default: reduction {d['reduction_percent']:.5f} %, final {d['final_position']:.6f} mm, "
      f"wn {d['estimate']['wn']:.7f}")

p = json_run("--plant", "pendulum")
check(p["reduction_percent"] >= 99.0, f"pendulum reduction {p['reduction_percent']} >= 99")
print(f"pendulum: reduction {p['reduction_percent']:.4f} %")

# Other flags are honoured.
k = json_run("--assume-zeta", "0", "--zeta", "0", "--rate", "100", "--window", "0.3,0.5", "--K", "0.4",
             "--distance", "-900", "--v-max", "300")
check(k["estimate"]["zeta"] == 0 and k["estimate"]["damping_assumed"], "known damping used")
check(abs(k["final_position"] + 900) < 0.1, "negative move")
check(abs(k["filter"]["K"] - 0.4) < 1e-12, "K flag")
check(k["reduction_percent"] >= 99.0, f"K=0.4 run reduction {k['reduction_percent']}")
n = json_run("--noise", "0.5", "--seed", "7")
check(n["samples"]["noise"] == 0.5 and n["samples"]["seed"] == 7, "noise and seed echoed")
n2 = json_run("--noise", "0.5", "--seed", "7")
check(n == n2, "same seed, same result")

# The late-lock case is handled, not silently wrong.
late = json_run("--window", "0.35,0.9", "--distance", "1200")
check(late["shaper"]["extra_periods"] >= 1, "late lock postpones")
check(late["reduction_percent"] >= 99.9, f"late lock still cancels: {late['reduction_percent']}")
check(abs(late["final_position"] - 1200) <= 0.1, "late lock reaches the target")
# ... and when the postponed filter no longer fits the move, the shaper stops (exit 3).
short = run("--json", "--window", "0.35,0.9")
check(short.returncode == 3, f"postponed filter too long: exit {short.returncode} (want 3)")
sj = json.loads(short.stdout)
check(sj["shaper"]["phase"] == "faulted" and "t_f" in sj["shaper"]["fault"], "fault reported")
check(sj["profile"] is None and sj["final_position"] < 600, "no profile executed, trolley stopped short")

# Human-readable output.
h = run()
check(h.returncode == 0 and "reduction" in h.stdout and "switch time" in h.stdout, "human output")

# Bad input: exit 2, one line naming the value.
for args, needle in [(("--K", "1.5"), "1.5"), (("--K", "0"), "0"), (("--distance", "200"), "t_f"),
                     (("--wn", "-3"), "-3"), (("--zeta", "1.2"), "1.2"), (("--rate", "0"), "rate"),
                     (("--window", "0.5,0.4"), "window"), (("--plant", "rocket"), "rocket"),
                     (("--v-max", "abc"), "abc"), (("--bogus",), "bogus"), (("--noise", "-1"), "noise")]:
    r = run(*args)
    lines = r.stderr.strip().splitlines()
    check(r.returncode == 2, f"{args}: exit {r.returncode} (want 2)")
    check(len(lines) == 1 and needle in lines[0], f"{args}: one-line error naming {needle!r}: {r.stderr!r}")
    check(r.stdout == "", f"{args}: nothing on stdout")

print(f"{passed} passed, {len(failures)} failed")
sys.exit(1 if failures else 0)
