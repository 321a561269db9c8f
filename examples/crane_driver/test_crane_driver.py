"""Tests of the crane_driver example program (run by ctest).

Usage: test_crane_driver.py PATH_TO_crane_driver
Checks the issue's targets on the default run, the JSON schema, the pendulum
plant, that bad input exits 2 with a one-line error naming the flag and the
value (also for requests that would run without bound or that the simulation
cannot represent), that a shaper fault exits 3 and says why, the default
--window 0.35,0.6, and that the old flag names (--assume-zeta, --rate) still
work, the deprecated one with a warning.
"""
import json
import subprocess
import sys

DRIVER = sys.argv[1]
failures = []
passed = 0


def run(*args, timeout=120):
    # the checks below are of the paper's preset (its numbers); test_defaults() those of the default
    if "--preset" not in args:
        args = ("--preset", "paper", *args)
    return subprocess.run([DRIVER, *args], capture_output=True, text=True, timeout=timeout)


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
check(set(("wn", "zeta", "condition", "t_lock")) <= set(d["estimate"]), "estimate fields")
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
K_ARGS = ("--zeta", "0", "--window", "0.3,0.5", "--K", "0.4", "--distance", "-900", "--v-max", "300")
k = json_run("--known-damping", "0", "--sample-rate", "100", *K_ARGS)
check(k["estimate"]["zeta"] == 0 and k["estimate"]["damping_known"], "known damping used")
check(abs(k["final_position"] + 900) < 0.1, "negative move")
check(abs(k["filter"]["K"] - 0.4) < 1e-12, "K flag")
check(k["reduction_percent"] >= 99.0, f"K=0.4 run reduction {k['reduction_percent']}")
check(k["samples"]["sample_rate"] == 100, "--sample-rate honoured")

# The old names still work: --rate is an alias, --assume-zeta is deprecated (one warning line).
old = run("--json", "--assume-zeta", "0", "--rate", "100", *K_ARGS)
check(old.returncode == 0, f"old flags: exit {old.returncode}, stderr {old.stderr!r}")
check(old.returncode == 0 and json.loads(old.stdout) == k, "old flags give the same run as the new ones")
warn = old.stderr.strip().splitlines()
check(len(warn) == 1 and "warning" in warn[0] and "--assume-zeta" in warn[0] and "--known-damping" in warn[0],
      f"--assume-zeta warns once, naming the new flag: {old.stderr!r}")
alias = run("--json", "--rate", "100")
check(alias.returncode == 0 and alias.stderr == "" and json.loads(alias.stdout)["samples"]["sample_rate"] == 100,
      f"--rate is a plain alias of --sample-rate: {alias.stderr!r}")
both = run("--assume-zeta", "0", "--known-damping", "0")
check(both.returncode == 2 and both.stdout == "" and "--known-damping" in both.stderr
      and "excludes" in both.stderr, f"--assume-zeta with --known-damping: {both.stderr!r}")
old_bad = run("--assume-zeta", "1.2")
lines = old_bad.stderr.strip().splitlines()
check(old_bad.returncode == 2 and old_bad.stdout == "" and len(lines) == 2 and "deprecated" in lines[0]
      and "--known-damping" in lines[1] and "1.2" in lines[1], f"--assume-zeta 1.2: {old_bad.stderr!r}")

# The default identification window is 0.35,0.6 s: the lock is at the first sample at or after 0.6 s.
check(abs(d["estimate"]["t_lock"] - 0.6) < 1 / 300 + 1e-12, f"default lock at {d['estimate']['t_lock']} s")
check(json_run("--window", "0.35,0.6") == d, "--window 0.35,0.6 is the default run")
check("--window TEXT=0.35,0.6" in run("--help").stdout, "--help shows the default window 0.35,0.6")
n = json_run("--noise", "0.5", "--seed", "7")
check(n["samples"]["noise"] == 0.5 and n["samples"]["seed"] == 7, "noise and seed echoed")
n2 = json_run("--noise", "0.5", "--seed", "7")
check(n == n2, "same seed, same result")

# The late-lock case is handled, not silently wrong.
late = json_run("--window", "0.35,0.9", "--distance", "1200")
check(late["shaper"]["extra_periods"] >= 1, "late lock postpones")
check(late["reduction_percent"] >= 99.9, f"late lock still cancels: {late['reduction_percent']}")
check(abs(late["final_position"] - 1200) <= 0.1, "late lock reaches the target")
# ... a move that ends before the postponed filter does (T1 < t_f <= T2: the staircase's
# changes reordered) is still shaped exactly ...
within = json_run("--window", "0.35,0.9")
check(within["shaper"]["extra_periods"] == 1 and within["reduction_percent"] >= 99.9
      and abs(within["final_position"] - 600) <= 0.1, f"t_f <= T2 still cancels: {within['reduction_percent']}")
short_move = json_run("--distance", "200")  # t_f = 0.83 s < T2 = 1.47 s of the paper's rig
check(short_move["reduction_percent"] >= 99.9 and abs(short_move["final_position"] - 200) <= 0.1,
      f"a move shorter than the filter is shaped: {short_move['reduction_percent']}")
# ... and when the postponed filter no longer fits the move (t_f <= T1), the shaper stops (exit 3).
short = run("--json", "--window", "0.35,0.9", "--distance", "500")
check(short.returncode == 3, f"postponed filter too long: exit {short.returncode} (want 3)")
sj = json.loads(short.stdout)
check(sj["shaper"]["phase"] == "faulted" and sj["shaper"]["fault"] == "move_too_short"
      and "t_f" in sj["shaper"].get("fault_message", ""), f"fault reported: {sj['shaper']}")
check(sj["profile"] is None and sj["final_position"] < 500, "no profile executed, trolley stopped short")

# Human-readable output.
h = run()
check(h.returncode == 0 and "reduction" in h.stdout and "switch time" in h.stdout, "human output")

# Bad input: exit 2, one line naming the value.
for args, needle in [(("--K", "1.5"), "1.5"), (("--K", "0"), "0"), (("--distance", "150"), "t_f"),
                     (("--wn", "-3"), "-3"), (("--zeta", "1.2"), "1.2"), (("--sample-rate", "0"), "--sample-rate"),
                     (("--window", "0.5,0.4"), "window"), (("--plant", "rocket"), "rocket"),
                     (("--v-max", "abc"), "abc"), (("--bogus",), "bogus"), (("--noise", "-1"), "noise")]:
    r = run(*args)
    lines = r.stderr.strip().splitlines()
    check(r.returncode == 2, f"{args}: exit {r.returncode} (want 2)")
    check(len(lines) == 1 and needle in lines[0], f"{args}: one-line error naming {needle!r}: {r.stderr!r}")
    check(r.stdout == "", f"{args}: nothing on stdout")



def bad_input(args, *needles, timeout=120):
    """Exit 2, nothing on stdout, one line on stderr containing every needle."""
    try:
        r = run(*args, timeout=timeout)
    except subprocess.TimeoutExpired:
        check(False, f"{args}: still running after {timeout} s (want exit 2)")
        return
    lines = r.stderr.strip().splitlines()
    check(r.returncode == 2, f"{args}: exit {r.returncode} (want 2)")
    check(len(lines) == 1 and all(n in lines[0] for n in needles),
          f"{args}: one-line error naming {needles!r}: {r.stderr!r}")
    check(r.stdout == "", f"{args}: nothing on stdout")


# A bad value: the error starts with the flag that set it and gives the value
# (the library checks the value and names it; the driver adds the flag).
for args, value in [(("--K", "1.5"), "1.5"), (("--K", "0"), "0"), (("--v-max", "-1"), "-1"),
                    (("--distance", "0"), "0"), (("--window", "0.5,0.4"), "0.4"), (("--window", "-1,0.6"), "-1"),
                    (("--known-damping", "1.2"), "1.2"), (("--known-damping", "-0.1"), "-0.1"),
                    (("--sample-rate", "-5"), "-5"), (("--estimator", "pointwise", "--sample-rate", "-5"), "-5"),
                    (("--wn", "-3"), "-3"), (("--zeta", "1.2"), "1.2"), (("--noise", "-1"), "-1"),
                    (("--outliers", "2"), "2"), (("--offset", "inf"), "inf")]:
    flag = [a for a in args if a.startswith("--") and a != "--estimator"][0]
    bad_input(args, f"crane_driver: error: {flag}: ", f"got {value}")
# A negative speed is named as such (not "t_f = -600 s").
bad_input(("--v-max", "-1"), "--v-max", "v_max must be positive", "got -1")
# Empty values are not read as 0, for every numeric flag (an old name's error names the flag's new name).
for flag, named in [("--wn", "--wn"), ("--zeta", "--zeta"), ("--K", "--K"), ("--v-max", "--v-max"),
                    ("--distance", "--distance"), ("--sample-rate", "--sample-rate"), ("--rate", "--sample-rate"),
                    ("--noise", "--noise"), ("--seed", "--seed"), ("--offset", "--offset"),
                    ("--outliers", "--outliers"), ("--known-damping", "--known-damping"),
                    ("--assume-zeta", "--assume-zeta"), ("--window", "--window")]:
    bad_input((flag, ""), named)
    bad_input((flag + "=",), named)
# Seeds are non-negative 64-bit integers (-1 used to wrap to 2^64 - 1).
bad_input(("--seed", "-1"), "--seed")
bad_input(("--seed", "18446744073709551616"), "--seed")
bad_input(("--seed", "1.5"), "--seed")
# The window is exactly two numbers.
for w in ("0.35,0.6,", "0.35", "0.35,0.6,0.7", ",0.6", "0.35,,0.6", "0.35,x"):
    bad_input(("--window", w), "--window needs exactly two numbers")
# A swing the simulated camera cannot sample (used to end in "Profile: need as many velocities").
bad_input(("--wn", "1e300"), "--wn 1e+300 is too fast for --sample-rate 300")
bad_input(("--plant", "pendulum", "--wn", "1e6"), "--wn 1000000 is too fast")
bad_input(("--wn", "2000", "--zeta", "0.99997"), "at least 8 are needed")
# Requests that used to run without bound are refused at once.
for args in (("--v-max", "1e-9"), ("--distance", "1e9"), ("--sample-rate", "1e9"),
             ("--plant", "pendulum", "--v-max", "1e-9")):
    bad_input(args, "samples", timeout=20)
bad_input(("--sample-rate", "1e7"), "--sample-rate 10000000 with --window ending at 0.6 s", "capacity")

# The refined fit gets every sample up to the lock at a high rate (it used to
# keep the first 4096 only: wn 0.39 here).
hi = json_run("--sample-rate", "1e5", "--noise", "0.5")
check(hi["estimate"]["samples_used"] >= 0.6 * 1e5 - 1, f"high rate: {hi['estimate']['samples_used']} samples fitted")
check(abs(hi["estimate"]["wn"] - 4.273) < min(0.05, 6 * hi["estimate"]["wn_std"]),
      f"high rate: wn {hi['estimate']['wn']} +- {hi['estimate']['wn_std']}")
check(hi["reduction_percent"] > 99, f"high rate: reduction {hi['reduction_percent']}")

# Noise far above the swing: the shaper refuses the estimate (exit 3) and says why.
g = run("--json", "--noise", "1e6")
check(g.returncode == 3, f"--noise 1e6: exit {g.returncode} (want 3)")
gj = json.loads(g.stdout)
check(gj["shaper"]["fault"] == "estimate_too_uncertain", f"--noise 1e6: fault {gj['shaper']['fault']!r}")
check("too uncertain" in gj["shaper"].get("fault_message", ""), "--noise 1e6: fault message")
check((gj["estimate"].get("refined_fit") or {}).get("status") == "too_uncertain",
      "--noise 1e6: the fit's status is reported")
check(gj["profile"] is None and gj["filter"] is None, "--noise 1e6: no profile run")
gh = run("--noise", "1e6")
check(gh.returncode == 3 and "SHAPER FAULT" in gh.stdout and "too uncertain" in gh.stdout
      and "estimate_too_uncertain" in gh.stdout, f"--noise 1e6 report: {gh.stdout!r}")

# Near-critical damping: the closed-form filter is finite (it was A1 = NaN -> null).
c = run("--json", "--wn", "2000", "--zeta", "0.99997", "--sample-rate", "20000")
check(c.returncode in (0, 3), f"--wn 2000 --zeta 0.99997: exit {c.returncode}")
cf = json.loads(c.stdout)["closed_form_filter"]
check(cf is not None and cf["A1"] is not None and cf["T"] is not None, f"closed_form_filter {cf}")

# --- Real rigs (issue 12): the rig of sim/rig.hpp, the drive, the camera, the new flags ---
import math

RIG_G = 9810.0  # rig.hpp's g, mm/s^2


def modes_of_default_rig():
    """The default rig's undamped modes (rig.hpp: l1 425 mm, l2 120 mm, m1 0.5 kg, m2 1.5 kg) from
    the linearised Lagrangian M0 th'' + K th = -b x'' by hand: (wn, participation) of each, the
    participation G being the payload's share r = sum G_k q_k of a trolley velocity step (sum 1)."""
    l1, l2, m1, m2, g = 425.0, 120.0, 0.5, 1.5, RIG_G
    M = m1 + m2
    m0 = [[M * l1 * l1, m2 * l1 * l2], [m2 * l1 * l2, m2 * l2 * l2]]
    k = [M * g * l1, m2 * g * l2]
    b = [M * l1, m2 * l2]
    # det(K - X M0) = 0, a quadratic in X = w^2
    a2 = m0[0][0] * m0[1][1] - m0[0][1] ** 2
    a1 = -(k[0] * m0[1][1] + k[1] * m0[0][0])
    a0 = k[0] * k[1]
    disc = math.sqrt(a1 * a1 - 4 * a2 * a0)
    out = []
    for X in sorted(((-a1 - disc) / (2 * a2), (-a1 + disc) / (2 * a2))):
        ratio = X * m0[0][1] / (k[1] - X * m0[1][1])  # theta2 / theta1 from the second row
        phi = [1.0 / (l1 + l2 * ratio), ratio / (l1 + l2 * ratio)]  # payload displacement 1
        num = phi[0] * b[0] + phi[1] * b[1]
        den = sum(phi[i] * m0[i][j] * phi[j] for i in range(2) for j in range(2))
        out.append((math.sqrt(X), num / den))
    return out


(W1, G1), (W2, G2) = modes_of_default_rig()
check(abs(G1 + G2 - 1) < 1e-9, f"participations sum to 1: {G1} + {G2}")

# The unshaped pulse on the rig, against the linear theory: a velocity pulse v for t_f leaves
# each undamped mode swinging at 2 G v / w |sin(w t_f / 2)|; a drive ramping every change over
# tau = v / a multiplies that by |sinc(w tau / 2)|. Small moves (8 mm swing): nonlinearity < 1e-4.
SMALL = ("--zeta", "0", "--v-max", "24", "--distance", "60")
sp = json_run("--plant", "single", *SMALL)
w = sp["plant"]["wn"]
check(abs(w - W1) < 1e-9 and abs(sp["plant"]["wn_undamped"] - w) < 1e-12, f"single rig wn {w} (default rig's {W1})")
want = 2 * 24 / w * abs(math.sin(w * 2.5 / 2))
check(abs(sp["residual"]["pulse_first_mode_mm"] / want - 1) < 1e-4,
      f"single rig pulse: {sp['residual']['pulse_first_mode_mm']} mm, theory {want}")
check(sp["residual"]["pulse_second_mode_mm"] is None and sp["residual"]["second_mode_mm"] is None,
      "single rig: no second mode")
spr = json_run("--plant", "single", *SMALL, "--drive-accel", "100")
x = w * (24 / 100) / 2
want_r = want * abs(math.sin(x) / x)
check(abs(spr["residual"]["pulse_first_mode_mm"] / want_r - 1) < 1e-4,
      f"ramped pulse: {spr['residual']['pulse_first_mode_mm']} mm, theory {want_r}")
# the double's modes couple through the nonlinearity (O(theta^2)): a tenth of the move for mode 2
TINY = ("--zeta", "0", "--v-max", "2.4", "--distance", "6")
dp = json_run("--plant", "double", *TINY)
check(abs(dp["plant"]["wn"] - W1) < 1e-9 and abs(dp["plant"]["second_mode"]["wn"] - W2) < 1e-9,
      f"double rig modes {dp['plant']['wn']}, {dp['plant']['second_mode']}: theory {W1}, {W2}")
for k, (wk, gk) in enumerate(((W1, G1), (W2, G2))):
    key = ("pulse_first_mode_mm", "pulse_second_mode_mm")[k]
    want = 2 * abs(gk) * 2.4 / wk * abs(math.sin(wk * 2.5 / 2))
    check(abs(dp["residual"][key] / want - 1) < 1e-4, f"double rig pulse, mode {k + 1}: {dp['residual'][key]}, theory {want}")

# Shaped on the rigs, noise-free and ideal: the single pendulum is the model (up to its
# nonlinearity); the double's first mode is, but its second mode is not.
for plant in ("single", "double"):
    r = json_run("--plant", plant)
    check(r["shaper"]["phase"] == "finished" and abs(r["final_position_error"]) < 0.1,
          f"{plant}: finished on target ({r['final_position_error']})")
    check(r["stepper"]["total_steps"] == 6000, f"{plant}: 6000 steps")
    check(r["samples"]["encoder"] is True and r["lock"]["driven_model"] is True, f"{plant}: the encoder is on by default")
    check(r["commands"]["max_abs_velocity"] <= 240 and not r["commands"]["wrong_sign"], f"{plant}: commands {r['commands']}")
    check(r["residual"]["first_mode_mm"] is not None and r["residual"]["first_mode_reduction_percent"] is not None,
          f"{plant}: first-mode residual reported")
    print(f"{plant} rig, ideal, noise-free: wn error {r['estimate']['wn_error_percent']:+.3f} %, 1st-mode reduction "
          f"{r['residual']['first_mode_reduction_percent']:.3f} %")
single = json_run("--plant", "single")
check(abs(single["estimate"]["wn_error_percent"]) < 0.1, f"single rig: wn error {single['estimate']['wn_error_percent']} %")
check(single["residual"]["first_mode_reduction_percent"] >= 99.9, "single rig: 1st-mode reduction >= 99.9 %")
# the largest swing and the first mode's amplitude are two measures of one swing here
res = single["residual"]
check(abs(res["amplitude_mm"] - res["first_mode_mm"]) <= 0.05 * res["first_mode_mm"] + 1e-6,
      f"single rig: max |r| {res['amplitude_mm']} vs mode amplitude {res['first_mode_mm']}")
off = json_run("--plant", "single", "--encoder", "off")
check(off["samples"]["encoder"] is False and off["lock"]["driven_model"] is False, "--encoder off: the paper's fit")
check(abs(off["estimate"]["wn_error_percent"]) < 0.1, f"--encoder off: wn error {off['estimate']['wn_error_percent']}")
lin_enc = json_run("--encoder", "on")
check(lin_enc["lock"]["driven_model"] is True and lin_enc["samples"]["encoder"] is True
      and abs(lin_enc["estimate"]["wn"] - 4.273) < 1e-6 and lin_enc["reduction_percent"] >= 99.9,
      f"linear --encoder on: {lin_enc['estimate']['wn']}, {lin_enc['reduction_percent']}")
check(d["samples"]["encoder"] is False and d["lock"]["driven_model"] is False and d["lock"]["identified"] is None,
      "default run: no encoder, the paper's fit")

# A declared drive: the drive never needs more than its limit, the move ends tau after the last
# switch, the stepper gets every step, the rig ends on target.
for plant, accel in (("single", "2000"), ("double", "800"), ("single", "300")):
    r = json_run("--plant", plant, "--drive-accel", accel)
    a = float(accel)
    dr = r["drive"]
    check(dr["acceleration"] == a and dr["ramp_time"] > 0, f"--drive-accel {accel}: {dr}")
    check(dr["max_acceleration"] <= a * (1 + 1e-9), f"--drive-accel {accel}: the drive needed {dr['max_acceleration']}")
    check(abs(r["move_time"] - (r["profile"]["switch_times"][-1] + dr["ramp_time"])) < 1e-9,
          f"--drive-accel {accel}: the move ends ramp_time after the last switch")
    check(abs(r["final_position_error"]) < 0.1 and r["stepper"]["total_steps"] == 6000,
          f"--drive-accel {accel}: final error {r['final_position_error']}, steps {r['stepper']['total_steps']}")
    check(r["commands"]["max_abs_velocity"] <= 240 and not r["commands"]["wrong_sign"], f"--drive-accel {accel}: commands")
    check(r["lock"]["driven_model"], f"--drive-accel {accel}: the driven-mode fit")
    print(f"{plant} --drive-accel {accel}: wn error {r['estimate']['wn_error_percent']:+.3f} %, 1st-mode reduction "
          f"{r['residual']['first_mode_reduction_percent']:.3f} %")
ramp_single = json_run("--plant", "single", "--drive-accel", "2000")
check(abs(ramp_single["estimate"]["wn_error_percent"]) < 0.1 and
      ramp_single["residual"]["first_mode_reduction_percent"] >= 99.5,
      f"single --drive-accel 2000: {ramp_single['estimate']['wn_error_percent']} %, "
      f"{ramp_single['residual']['first_mode_reduction_percent']} %")

# The camera: lost frames (binomial count), stamp jitter (the lock waits for a stamp >= 0.6 s).
fd = json_run("--plant", "single", "--frame-drop", "0.2", "--seed", "5")
frames = fd["move_time"] * 300
n_drop = fd["samples"]["dropped_frames"]
check(abs(n_drop - 0.2 * frames) <= 4 * math.sqrt(frames * 0.2 * 0.8) + 2,
      f"--frame-drop 0.2: {n_drop} of ~{frames:.0f} frames dropped")
check(abs(fd["estimate"]["wn_error_percent"]) < 0.1 and fd["estimate"]["samples_used"] < 181,
      f"--frame-drop 0.2: fewer samples ({fd['estimate']['samples_used']}), still exact ({fd['estimate']['wn_error_percent']} %)")
check(json_run("--plant", "single")["samples"]["dropped_frames"] == 0, "no --frame-drop: none dropped")
lin_fd = json_run("--frame-drop", "0.1", "--seed", "2")
check(lin_fd["samples"]["dropped_frames"] > 0 and abs(lin_fd["estimate"]["wn"] - 4.273) < 1e-6,
      f"linear --frame-drop 0.1: wn {lin_fd['estimate']['wn']}")
jt = json_run("--plant", "single", "--jitter", "0.0003")
check(0.6 - 0.0003 <= jt["estimate"]["t_lock"] <= 0.6 + 1 / 300 + 0.0003, f"--jitter: lock at {jt['estimate']['t_lock']}")
check(jt["samples"]["jitter"] == 0.0003 and abs(jt["estimate"]["wn_error_percent"]) < 1.0,
      f"--jitter 0.3 ms: wn error {jt['estimate']['wn_error_percent']} %")
check(json_run("--plant", "single", "--jitter", "0.0003", "--seed", "2") != jt, "--jitter follows --seed")

# Pre-roll: the step comes pre_roll later; noise-free the same filter, the whole schedule shifted.
pr = json_run("--pre-roll", "0.5")
check(abs(pr["estimate"]["t_lock"] - 1.1) < 1 / 300 + 1e-9, f"--pre-roll 0.5: lock at {pr['estimate']['t_lock']}")
check(all(abs(a - b - 0.5) < 1e-6 for a, b in zip(pr["profile"]["switch_times"], d["profile"]["switch_times"])),
      f"--pre-roll 0.5: switches {pr['profile']['switch_times']} = default + 0.5")
check(pr["stepper"]["total_steps"] == 6000 and abs(pr["final_position_error"]) < 1e-6 and pr["reduction_percent"] >= 99.9,
      f"--pre-roll 0.5: steps {pr['stepper']['total_steps']}, reduction {pr['reduction_percent']}")
check(pr["shaper"]["pre_roll"] == 0.5 and pr["lock"]["driven_model"], "--pre-roll echoed, driven-mode fit")

# An already swinging payload: the pre-roll shows the swing, the shaper estimates it (its size
# is the one set) and cancels it; a shaper that assumes rest leaves much more.
SWING = ("--plant", "single", "--initial-swing", "6", "--swing-phase", "1", "--pre-roll", "0.5")
det = json_run(*SWING, "--initial-state", "detect")
check(det["lock"]["swing_estimated"] and abs(det["lock"]["initial_swing"] - 6) < 0.1,
      f"detect: swing {det['lock']['swing_estimated']}, {det['lock']['initial_swing']} mm (set 6)")
check(det["lock"]["identified"]["status"] == "ok" and det["lock"]["identified"]["wn_std"] > 0, "identified fields")
check(det["plant"]["initial_swing"] == 6 and det["plant"]["swing_phase"] == 1, "swing echoed")
est = json_run(*SWING, "--initial-state", "estimate")
check(est["lock"]["swing_estimated"], "estimate: swing estimated")
rest = json_run(*SWING)
check(not rest["lock"]["swing_estimated"], "rest: swing not estimated")
check(det["residual"]["first_mode_mm"] < 0.1 * rest["residual"]["first_mode_mm"],
      f"detect leaves {det['residual']['first_mode_mm']} mm, rest {rest['residual']['first_mode_mm']} mm")
print(f"single, 6 mm swing: 1st-mode residual detect {det['residual']['first_mode_mm']:.4f} mm, "
      f"rest {rest['residual']['first_mode_mm']:.4f} mm")
quiet = json_run("--plant", "single", "--pre-roll", "0.5", "--initial-state", "detect", "--noise", "0.5", "--seed", "3")
check(not quiet["lock"]["swing_estimated"], "detect: no swing at rest")
# the pulse starts from the same swinging rig: a different pulse residual than from rest
check(det["residual"]["pulse_first_mode_mm"] != single["residual"]["pulse_first_mode_mm"], "pulse on the swinging rig")

# The rig's damping mechanism and the shaper's assumption are separate.
rel = json_run("--plant", "single", "--rig-damping", "relative", "--damping", "relative")
check(rel["plant"]["rig_damping"] == "relative" and abs(rel["plant"]["zeta"] - 0.01) < 1e-9
      and rel["shaper"]["damping"] == "relative", f"relative rig, declared: {rel['plant']}, {rel['shaper']['damping']}")
check(abs(rel["estimate"]["wn_error_percent"]) < 0.1 and rel["residual"]["first_mode_reduction_percent"] >= 99.9,
      f"relative rig, declared: {rel['estimate']['wn_error_percent']} %, {rel['residual']['first_mode_reduction_percent']} %")
mid = json_run("--plant", "single", "--rig-damping", "relative", "--damping", "midpoint")
check(mid["shaper"]["damping"] == "midpoint", "--damping midpoint echoed")
check(d["shaper"]["damping"] == "absolute" and d["shaper"]["initial_state"] == "rest" and d["shaper"]["pre_roll"] == 0,
      "the shaper's defaults")

# A backward move: commands never of the wrong sign.
back = json_run("--plant", "double", "--distance", "-600", "--drive-accel", "2000")
check(abs(back["final_position"] + 600) < 0.1 and not back["commands"]["wrong_sign"]
      and back["commands"]["max_abs_velocity"] <= 240, f"backward: {back['final_position']}, {back['commands']}")

# The double pendulum with a ramping drive and a swinging payload, noisy camera: on target.
ALL = ("--plant", "double", "--drive-accel", "800", "--initial-swing", "6", "--swing-phase", "2", "--pre-roll", "0.5",
       "--initial-state", "detect", "--noise", "0.5", "--offset", "55", "--frame-drop", "0.02", "--jitter", "0.0003")
for seed in ("1", "2", "3"):
    a = json_run(*ALL, "--seed", seed)
    check(a["shaper"]["phase"] == "finished", f"everything at once, seed {seed}: {a['shaper']}")
    check(abs(a["final_position_error"]) <= 0.1, f"seed {seed}: final error {a['final_position_error']} mm")
    check(a["commands"]["max_abs_velocity"] <= 240 and not a["commands"]["wrong_sign"]
          and not a["commands"]["above_v_max"], f"seed {seed}: commands {a['commands']}")
    check(a["drive"]["max_velocity"] <= 240 and a["drive"]["max_acceleration"] <= 800 * (1 + 1e-9),
          f"seed {seed}: drive {a['drive']}")
    check(a["stepper"]["total_steps"] == 6000, f"seed {seed}: stepper steps {a['stepper']['total_steps']}")
    check(a["residual"]["second_mode_mm"] is not None, "second-mode residual reported")
    print(f"double, all at once, seed {seed}: wn error {a['estimate']['wn_error_percent']:+.2f} %, 1st-mode "
          f"reduction {a['residual']['first_mode_reduction_percent']:.2f} %, final error {a['final_position_error']:.2e}")
h = run(*ALL)
check(h.returncode == 0 and "first mode:" in h.stdout and "second mode:" in h.stdout and "ramp of" in h.stdout
      and "initial swing" in h.stdout and "frames dropped" in h.stdout, f"human report of the rig: {h.stdout!r}")

# Bad values of the new flags: exit 2, one line naming the flag and the value.
for args, needles in [
        (("--plant", "double", "--drive-accel", "-5"), ("--drive-accel", "-5")),
        (("--plant", "double", "--drive-accel", "0"), ("--drive-accel", "got 0")),
        (("--plant", "double", "--drive-accel", "abc"), ("--drive-accel", "abc")),
        (("--drive-accel", "800"), ("--drive-accel 800", "--plant linear")),
        (("--plant", "pendulum", "--drive-accel", "800"), ("--drive-accel 800", "--plant pendulum")),
        (("--plant", "double", "--initial-swing", "-3"), ("--initial-swing", "-3")),
        (("--plant", "double", "--initial-swing", "nan"), ("--initial-swing", "nan")),
        (("--initial-swing", "3"), ("--initial-swing 3", "--plant linear")),
        (("--plant", "double", "--swing-phase", "inf"), ("--swing-phase", "inf")),
        (("--plant", "double", "--rig-damping", "foo"), ("--rig-damping", "foo")),
        (("--rig-damping", "relative"), ("--rig-damping relative", "--plant linear")),
        (("--plant", "double", "--zeta", "0.5", "--rig-damping", "relative"), ("--zeta", "0.5")),
        (("--damping", "foo"), ("--damping", "foo")),
        (("--frame-drop", "1"), ("--frame-drop", "got 1")),
        (("--plant", "single", "--frame-drop", "-0.1"), ("--frame-drop", "-0.1")),
        (("--jitter", "0.01"), ("--jitter", "0.01")),
        (("--plant", "double", "--jitter", "-1"), ("--jitter", "-1")),
        (("--jitter", "0.002", "--sample-rate", "300"), ("--jitter", "0.002")),
        (("--encoder", "maybe"), ("--encoder", "maybe")),
        (("--pre-roll", "-1"), ("--pre-roll", "-1")),
        (("--pre-roll", "nan"), ("--pre-roll", "nan")),
        (("--initial-state", "estimate"), ("--pre-roll", "estimate", "got 0")),
        (("--plant", "double", "--initial-state", "estimate"), ("--pre-roll", "estimate")),
        (("--initial-state", "bogus"), ("--initial-state", "bogus")),
        (("--plant", "double", "--wn", "-2"), ("--wn", "-2")),
        (("--plant", "single", "--wn", "0"), ("--wn", "got 0")),
        (("--plant", "double", "--wn", "1e6"), ("--wn 1000000 is too fast for --sample-rate 300",)),
        (("--pre-roll", "1e9"), ("--pre-roll 1000000000", "--window ending at 0.6 s")),
]:
    bad_input(args, *needles)
for flag in ("--drive-accel", "--pre-roll", "--initial-swing", "--swing-phase", "--frame-drop", "--jitter"):
    bad_input((flag, ""), flag)
    bad_input((flag + "=",), flag)


# --preset default (crane_driver without flags): the shaper decides when to lock, listens
# 1 s before the move, and the JSON and the report say what it decided.
def test_defaults():
    for flags in ((), ("--plant", "single", "--rig-damping", "relative", "--noise", "0.5", "--offset", "55",
                       "--initial-swing", "6", "--swing-phase", "1"),
                  ("--plant", "double", "--noise", "0.5", "--drive-accel", "800")):
        p = run("--preset", "default", "--json", *flags)
        check(p.returncode == 0, f"default {flags}: exit {p.returncode}, stderr {p.stderr!r}")
        if p.returncode != 0:
            continue
        j = json.loads(p.stdout)
        lk = j["lock"]
        check(j["shaper"]["lock_timing"] == "adaptive" and j["shaper"]["damping_fit"] == "automatic"
              and j["shaper"]["late_lock"] == "reschedule" and j["shaper"]["initial_state"] == "detect",
              f"default {flags}: the library's defaults: {j['shaper']}")
        check(lk["reason"] in ("precision", "first_switch"), f"default {flags}: lock reason {lk['reason']}")
        check(abs(lk["listened"] - 1.0) < 0.01 and abs(lk["step_time"] - 1.0) < 0.01,
              f"default {flags}: listened {lk['listened']} s, step at {lk['step_time']} s")
        check(abs(lk["elapsed"] - (lk["time"] - lk["step_time"])) < 1e-9, f"default {flags}: elapsed")
        check(lk["trials"] >= 3 and lk["predicted_residual"] is not None, f"default {flags}: trials {lk['trials']}")
        check(j["shaper"]["phase"] == "finished" and abs(j["final_position_error"]) < 0.1,
              f"default {flags}: finished on target ({j['final_position_error']})")
        check(j["residual"]["first_mode_reduction_percent"] > 99, f"default {flags}: reduction "
              f"{j['residual']['first_mode_reduction_percent']}")
        if "--initial-swing" in flags:
            check(lk["swing_estimated"], f"default {flags}: the swing detected")
    h = run("--preset", "default")
    check(h.returncode == 0 and "decided: locked" in h.stdout and "listened 1 s" in h.stdout,
          f"default report says what the shaper decided: {h.stdout!r}")
    # --window alone is the paper's fixed window on the default model
    w = json.loads(run("--preset", "default", "--json", "--window", "0.35,0.6").stdout)
    check(w["shaper"]["lock_timing"] == "window" and w["lock"]["reason"] == "window_end"
          and abs(w["lock"]["elapsed"] - 0.6) < 0.01, f"--window implies --lock window: {w['lock']}")
    a = json.loads(run("--preset", "default", "--json", "--window", "0.35,0.6", "--lock", "adaptive").stdout)
    check(a["shaper"]["lock_timing"] == "adaptive", "--lock adaptive overrides")
    # the paper preset: the paper's window, model and filter
    pp = json.loads(run("--preset", "paper", "--json").stdout)
    check(pp["shaper"]["lock_timing"] == "window" and pp["shaper"]["damping_fit"] == "declared"
          and pp["lock"]["listened"] == 0, f"--preset paper: {pp['shaper']}")
    # --listen: refused where there are no simulated idle frames, or with a pre-roll
    for args, needles in [(("--preset", "default", "--listen", "-1"), ("--listen", "-1")),
                          (("--preset", "default", "--listen", "1", "--pre-roll", "0.5"), ("--listen 1", "--pre-roll")),
                          (("--preset", "default", "--listen", "1", "--camera", "synthetic"), ("--listen 1",)),
                          (("--preset", "bogus",), ("--preset", "bogus")),
                          (("--lock", "bogus",), ("--lock", "bogus")),
                          (("--target-residual", "2", "--preset", "default"), ("target_residual", "2"))]:
        bad_input(args, *needles)


test_defaults()

print(f"{passed} passed, {len(failures)} failed")
sys.exit(1 if failures else 0)
