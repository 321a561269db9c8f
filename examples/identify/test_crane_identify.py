"""Tests of crane_identify (run by ctest, plain python3: no numpy needed).

Usage: test_crane_identify.py PATH_TO_crane_identify PART [--plot-python PYTHON]
  PART accuracy: logs from an independent simulation (RK4 with a small fixed step
       of the driven mode r'' + 2ζωn r' + ωn² r = −x_i'' − β x_i', written here,
       not the library's exact discretisation): noise-free, ω̂ to 1e-4; with
       noise, over seeds, ω̂ ± 1.96·wn_std covers the truth at about its nominal
       rate and wn_std matches the spread of ω̂ (two scenarios: a drive ramp,
       relative damping, an initial swing, an offset; an ideal velocity step,
       absolute damping, a payload at rest).
  format: columns by name and by index, an angle column with --length, comments,
       blank lines, CRLF, --scale-unknown, --window, --fit-csv (the fitted model
       against the simulated truth), the report, a fit that is not valid (exit 3).
  errors: bad input exits 2 with one line on stderr naming the flag or the line
       and column and the value, nothing on stdout.
  plot: --plot writes a non-empty PNG; without its python it exits 2.
  example-log OUT.csv: writes the README's example log (not a test).
"""
import csv
import json
import math
import os
import random
import subprocess
import sys
import tempfile

TOOL = sys.argv[1]
PART = sys.argv[2]
PLOT_PYTHON = sys.argv[sys.argv.index("--plot-python") + 1] if "--plot-python" in sys.argv else ""
WORK_DIR = tempfile.TemporaryDirectory(prefix="crane_identify_test_")
WORK = WORK_DIR.name
failures = []
passed = 0


def check(cond, what):
    global passed
    if cond:
        passed += 1
    else:
        failures.append(what)
        print("FAIL:", what)


def run(*args, env=None):
    e = dict(os.environ)
    if env:
        e.update(env)
    return subprocess.run([TOOL, *args], capture_output=True, text=True, timeout=60, env=e)


def json_run(*args, expect=0):
    p = run(*args, "--json")
    check(p.returncode == expect, f"{args}: exit {p.returncode} (expected {expect}), stderr {p.stderr!r}")
    try:
        return json.loads(p.stdout)
    except ValueError:
        check(False, f"{args}: stdout is not JSON: {p.stdout[:200]!r}")
        return None


# ---------------------------------------------------------------- the simulation

class Scenario:
    """A driven mode and a trolley motion: the trolley rests until t_start, then
    accelerates at `accel` (mm/s², None: an ideal velocity step) to `speed`.
    beta_fraction: β / (2ζωn), 0 relative damping, 1 absolute (eq. 15)."""

    def __init__(self, wn, zeta, beta_fraction, t_start, speed, accel, swing, phase):
        self.wn, self.zeta, self.bf = wn, zeta, beta_fraction
        self.t_start, self.speed, self.accel = t_start, speed, accel
        self.t_ramp_end = t_start + (speed / accel if accel else 0.0)
        wd = wn * math.sqrt(1 - zeta * zeta)
        # a free swing of amplitude `swing` at phase `phase` at t = 0
        self.r0 = swing * math.cos(phase)
        self.v0 = -swing * (wd * math.sin(phase) + zeta * wn * math.cos(phase))

    def trolley(self, t):
        if t <= self.t_start:
            return 0.0
        if self.accel is None:
            return self.speed * (t - self.t_start)
        if t <= self.t_ramp_end:
            return 0.5 * self.accel * (t - self.t_start) ** 2
        ramp = self.t_ramp_end - self.t_start
        return 0.5 * self.accel * ramp * ramp + self.speed * (t - self.t_ramp_end)

    def velocity_acceleration(self, t, after):
        """x_i', x_i'' on the piece that starts at `after` (a breakpoint or earlier)."""
        if after < self.t_start:
            return 0.0, 0.0
        if self.accel is not None and after < self.t_ramp_end:
            return self.accel * (t - self.t_start), self.accel
        return self.speed, 0.0

    def states(self, times, step=2e-4):
        """r at the given increasing times (from t = 0) by RK4, split at the breakpoints."""
        wn, zeta, beta = self.wn, self.zeta, 2 * self.bf * self.zeta * self.wn
        breaks = sorted({self.t_start, self.t_ramp_end})
        r, v, t = self.r0, self.v0, 0.0
        out = []

        def f(tt, rr, vv, piece):
            xv, xa = self.velocity_acceleration(tt, piece)
            return vv, -2 * zeta * wn * vv - wn * wn * rr - xa - beta * xv

        def advance(r, v, t0, t1):
            n = max(1, int(math.ceil((t1 - t0) / step)))
            h = (t1 - t0) / n
            for i in range(n):
                a = t0 + i * h
                k1 = f(a, r, v, t0)
                k2 = f(a + h / 2, r + h / 2 * k1[0], v + h / 2 * k1[1], t0)
                k3 = f(a + h / 2, r + h / 2 * k2[0], v + h / 2 * k2[1], t0)
                k4 = f(a + h, r + h * k3[0], v + h * k3[1], t0)
                r += h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
                v += h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
            return r, v

        for target in times:
            while True:
                nxt = next((b for b in breaks if t < b <= target), None)
                end = target if nxt is None else nxt
                if end > t:
                    r, v = advance(r, v, t, end)
                    t = end
                if nxt is None:
                    break
                if self.accel is None and nxt == self.t_start:
                    v -= self.speed  # the ideal step: x_i'' = speed · δ(t − t_start)
            out.append(r)
        return out


def sample_times(rate, duration, jitter, seed):
    rng = random.Random(seed)
    n = int(round(duration * rate))
    return [k / rate + (rng.uniform(-jitter, jitter) if k > 0 else 0.0) for k in range(n)]


def write_log(path, times, relative, trolley, header="t,relative,trolley", extra=None, newline="\n"):
    with open(path, "w", newline="") as f:
        f.write(header + newline)
        for k, (t, y, x) in enumerate(zip(times, relative, trolley)):
            row = [repr(t), repr(y), repr(x)] + ([] if extra is None else [extra(k)])
            f.write(",".join(row) + newline)
    return path


# Scenario A: a drive that ramps at 2000 mm/s², damping on the swing (β = 0), the
# payload already swinging 5 mm when the log starts, a 1.5 mm camera offset.
WN, ZETA = 4.273, 0.02
A = Scenario(WN, ZETA, 0.0, t_start=0.3, speed=300.0, accel=2000.0, swing=5.0, phase=1.1)
A_ARGS = ("--damping", "relative")
A_OFFSET = 1.5
# Scenario B: the paper's ideal velocity step between two samples, air drag (eq. 15), at rest.
B = Scenario(3.1, 0.03, 1.0, t_start=0.2 + 1 / 600, speed=200.0, accel=None, swing=0.0, phase=0.0)
B_ARGS = ("--damping", "absolute", "--initial-state", "rest")

RATE, DURATION, JITTER = 300.0, 1.2, 5e-4
TIMES = sample_times(RATE, DURATION, JITTER, seed=11)
A_TRUE = A.states(TIMES)
A_TROLLEY = [A.trolley(t) for t in TIMES]
B_TRUE = B.states(TIMES)
B_TROLLEY = [B.trolley(t) for t in TIMES]


def noisy(truth, sigma, offset, seed):
    rng = random.Random(seed)
    return [y + offset + rng.gauss(0.0, sigma) for y in truth]


def path(name):
    return os.path.join(WORK, name)


# ---------------------------------------------------------------- parts

def part_accuracy():
    # noise-free: the estimate is exact up to the simulation and the linear
    # interpolation of the sampled trolley (issue 13's target: 1e-4)
    for name, sc, truth, trolley, offset, args in (
            ("A", A, A_TRUE, A_TROLLEY, A_OFFSET, A_ARGS), ("B", B, B_TRUE, B_TROLLEY, 0.0, B_ARGS)):
        log = write_log(path(f"{name}_clean.csv"), TIMES, [y + offset for y in truth], trolley)
        d = json_run(log, *args)
        if d is None:
            continue
        err = abs(d["wn"] - sc.wn) / sc.wn
        print(f"{name} noise-free: wn {d['wn']:.8f} (true {sc.wn}), relative error {err:.2e}, "
              f"zeta {d['zeta']:.6f} (true {sc.zeta}), offset {d['offset']:.5f}")
        check(d["valid"] and d["status"] == "ok", f"{name} noise-free valid")
        check(err <= 1e-4, f"{name} noise-free wn relative error {err:.2e} <= 1e-4")
        check(abs(d["zeta"] - sc.zeta) <= 1e-3, f"{name} noise-free zeta {d['zeta']} vs {sc.zeta}")
        check(abs(d["offset"] - offset) <= 1e-2, f"{name} noise-free offset {d['offset']} vs {offset}")
        if name == "A":
            check(abs(d["initial_swing"] - 5.0) <= 0.05, f"A initial swing {d['initial_swing']} vs 5 mm")

    # with noise, over seeds: coverage and the spread of ω̂ against the reported wn_std
    for name, sc, truth, trolley, offset, sigma, seeds, args in (
            ("A", A, A_TRUE, A_TROLLEY, A_OFFSET, 0.5, 40, A_ARGS),
            ("B", B, B_TRUE, B_TROLLEY, 0.0, 0.5, 24, B_ARGS)):
        z, errors, stds, correlated = [], [], [], 0
        for seed in range(seeds):
            log = write_log(path(f"{name}_noisy.csv"), TIMES, noisy(truth, sigma, offset, 1000 + seed), trolley)
            d = json_run(log, *args)
            if d is None or not d["valid"]:
                check(False, f"{name} seed {seed}: no valid fit ({d and d['status']})")
                continue
            errors.append(d["wn"] - sc.wn)
            stds.append(d["wn_std"])
            z.append(errors[-1] / d["wn_std"])
            check(0.7 * sigma <= d["noise_std"] <= 1.3 * sigma, f"{name} seed {seed}: noise_std {d['noise_std']}")
            correlated += not d["residual_white"]
        # white noise on the model's own response: the residual test (at 0.1 %) flags
        # a log in 1 of 1000; 2 of these 40 or 24 would happen with p < 1e-3
        check(correlated <= 1, f"{name}: residual called correlated in {correlated} of {seeds} white-noise logs")
        if not z:
            continue
        n = len(z)
        covered = sum(abs(x) <= 1.96 for x in z) / n
        rmse = math.sqrt(sum(e * e for e in errors) / n)
        median_std = sorted(stds)[n // 2]
        bias = sum(errors) / n
        print(f"{name} noisy ({n} seeds, sigma {sigma} mm): rmse(wn) {rmse:.5f}, median wn_std {median_std:.5f}, "
              f"ratio {rmse / median_std:.3f}, bias {bias:+.5f}, coverage {covered:.3f}, "
              f"worst |z| {max(abs(x) for x in z):.2f}")
        # binomial(n, 0.95): 0.85 is more than three standard deviations below the nominal rate
        check(covered >= 0.85, f"{name} coverage {covered:.3f} >= 0.85")
        check(max(abs(x) for x in z) <= 4.5, f"{name} worst |z| {max(abs(x) for x in z):.2f} <= 4.5")
        # the spread of n normal errors: rmse/sigma within [0.65, 1.45] at n >= 24 (beyond 3 sd of its chi law)
        check(0.65 <= rmse / median_std <= 1.45, f"{name} rmse/wn_std {rmse / median_std:.3f} in [0.65, 1.45]")
        check(abs(bias) <= 3 * median_std / math.sqrt(n) + 1e-4 * sc.wn, f"{name} bias {bias:+.5f}")


def part_format():
    # the reference: scenario A by header names, with noise
    y = noisy(A_TRUE, 0.5, A_OFFSET, 7)
    ref_log = write_log(path("ref.csv"), TIMES, y, A_TROLLEY)
    ref = json_run(ref_log, *A_ARGS)
    for key in ("wn", "zeta", "wn_std", "zeta_std", "offset", "scale", "noise_std", "valid", "status", "samples",
                "wn_hz", "wn_hz_std", "initial_swing", "verdict", "outliers", "residual_rms",
                "residual_whiteness_statistic", "residual_whiteness_lags", "residual_whiteness_p_value",
                "residual_white"):
        check(key in ref, f"JSON has {key}")
    check(ref["samples"] == len(TIMES), f"samples {ref['samples']} == {len(TIMES)}")
    check(abs(ref["wn_hz"] - ref["wn"] / (2 * math.pi)) <= 1e-12, "wn_hz = wn / 2 pi")
    check(ref["scale"] == 1 and ref["scale_std"] == 0, "scale known: 1 +- 0")
    # the fitted model of the table (the one the plot draws) is the fit's own:
    # its residuals give noise_std = sqrt(sum r^2 / (n - p))
    n, p = ref["samples"], ref["parameters"]
    s = ref["residual_rms"] * math.sqrt(n / (n - p))
    check(abs(s - ref["noise_std"]) <= 1e-6 * ref["noise_std"], f"residual rms {s} vs noise_std {ref['noise_std']}")
    # the residual test: Ljung-Box over min(10, n / 4) lags of the --fit-csv residuals
    # (mean removed), computed here; the chi-square tail by its series
    d = json_run(ref_log, *A_ARGS, "--fit-csv", path("ref_fit.csv"))
    with open(path("ref_fit.csv")) as f:
        res = [float(r["residual"]) for r in csv.DictReader(f) if r["residual"] not in ("", "nan")]
    mean = sum(res) / len(res)
    e = [v - mean for v in res]
    n, lags = len(e), min(10, len(e) // 4)
    c0 = sum(v * v for v in e)
    q = n * (n + 2) * sum((sum(e[i] * e[i - k] for i in range(k, n)) / c0) ** 2 / (n - k) for k in range(1, lags + 1))
    tail = math.exp(-q / 2) * sum((q / 2) ** j / math.factorial(j) for j in range(lags // 2))  # even lags
    check(d is not None and d["residual_whiteness_lags"] == lags == 10
          and abs(d["residual_whiteness_statistic"] - q) <= 1e-9 * q
          and abs(d["residual_whiteness_p_value"] - tail) <= 1e-9 and d["residual_white"] == (tail >= 1e-3),
          f"residual test: {d and (d['residual_whiteness_statistic'], d['residual_whiteness_p_value'])} vs Q {q}, p {tail}")

    def same(d, what, tol=1e-9):
        check(d is not None and abs(d["wn"] - ref["wn"]) <= tol * ref["wn"]
              and abs(d["wn_std"] - ref["wn_std"]) <= 1e-6 * ref["wn_std"],
              f"{what}: wn {d and d['wn']} wn_std {d and d['wn_std']} vs {ref['wn']} {ref['wn_std']}")

    # columns reordered, extra columns, by index; comments, blank lines, CRLF, spaces
    lines = ["# a log from the rig", "", "  trolley_mm , t_s , camera , encoder_ticks  "]
    for k, (t, yy, x) in enumerate(zip(TIMES, y, A_TROLLEY)):
        lines.append(f"{x!r}, {t!r} ,{yy!r},{k * 10}")
        if k == 100:
            lines += ["", "# a comment in the middle", "   "]
    with open(path("reordered.csv"), "w", newline="") as f:
        f.write("\r\n".join(lines) + "\r\n")
    same(json_run(path("reordered.csv"), "--time", "1", "--relative", "2", "--trolley", "0", *A_ARGS), "by index")
    same(json_run(path("reordered.csv"), "--time", "t_s", "--relative", "camera", "--trolley", "trolley_mm", *A_ARGS),
         "by name")

    # an angle sensor: angle = asin(r / L); relative = L sin(angle)
    L = 530.0
    write_log(path("angle.csv"), TIMES, [math.asin(v / L) for v in y], A_TROLLEY, header="t,theta,trolley")
    same(json_run(path("angle.csv"), "--angle", "theta", "--length", str(L), *A_ARGS), "angle", tol=1e-7)

    # an uncalibrated measurement (0.8 units per mm): the gain is estimated
    clean = [v + A_OFFSET for v in A_TRUE]
    write_log(path("scaled.csv"), TIMES, [0.8 * v for v in clean], A_TROLLEY)
    d = json_run(path("scaled.csv"), "--scale-unknown", *A_ARGS)
    if d:
        check(abs(d["wn"] - WN) / WN <= 1e-4, f"scale unknown: wn {d['wn']}")
        check(abs(d["scale"] - 0.8) <= 1e-3, f"scale unknown: scale {d['scale']} vs 0.8")
        check(d["scale_std"] > 0, "scale unknown: scale_std > 0")

    # a window: only its samples are fitted, and the fitted model (--fit-csv) is
    # the simulated truth there (noise-free), empty outside
    write_log(path("clean.csv"), TIMES, clean, A_TROLLEY)
    inside = [k for k, t in enumerate(TIMES) if 0.2 <= t <= 1.0]
    d = json_run(path("clean.csv"), "--window", "0.2,1.0", "--fit-csv", path("fit.csv"), *A_ARGS)
    if d:
        check(d["samples"] == len(inside), f"window samples {d['samples']} == {len(inside)}")
        check(d["options"]["window"] == [0.2, 1.0], "window in the JSON options")
        check(abs(d["wn"] - WN) / WN <= 1e-4, f"window: wn {d['wn']}")
        with open(path("fit.csv")) as f:
            rows = [r.strip().split(",") for r in f][1:]
        check(len(rows) == len(TIMES), "fit table: every row")
        worst = 0.0
        for k, row in enumerate(rows):
            if k in inside:
                worst = max(worst, abs(float(row[3]) - clean[k]))
            else:
                check(row[3] == "", f"fit table row {k} outside the window has no model")
        print(f"window 0.2..1.0: fitted model vs simulated truth: worst {worst:.2e} mm")
        check(worst <= 2e-3, f"fitted model within 2e-3 mm of the truth (worst {worst:.2e})")

    # options reach the fit: a known damping leaves wn alone (zeta_std 0), rest + known offset
    d = json_run(ref_log, "--known-damping", str(ZETA), *A_ARGS)
    if d:
        check(d["zeta"] == ZETA and d["zeta_std"] == 0 and d["parameters"] == 4, "known damping: 4 parameters")
    d = json_run(path("B_clean.csv") if os.path.exists(path("B_clean.csv")) else
                 write_log(path("B_clean.csv"), TIMES, B_TRUE, B_TROLLEY), *B_ARGS, "--offset-known")
    if d:
        check(d["parameters"] == 2 and abs(d["wn"] - 3.1) / 3.1 <= 1e-4, f"B rest, offset known: {d['wn']}")

    # a log (window) that starts mid-move, after B's velocity step: the trolley's
    # velocity before the first sample declared, the swing at that sample is the
    # step's, decayed (the envelope of a damped mode: e^(-zeta wn t))
    d = json_run(path("B_clean.csv"), "--window", "0.25,1.2", "--damping", "absolute",
                 "--initial-trolley-velocity", str(B.speed))
    if d:
        wd = B.wn * math.sqrt(1 - B.zeta ** 2)
        r_eq = -2 * B.zeta * B.speed / B.wn  # -beta v / wn^2
        q = (-B.speed + B.zeta * B.wn * (0 - r_eq)) / wd
        t0 = min(t for t in TIMES if t >= 0.25)
        truth = math.hypot(r_eq, q) * math.exp(-B.zeta * B.wn * (t0 - B.t_start))
        check(abs(d["initial_swing"] - truth) <= 1e-3 * truth and abs(d["wn"] - B.wn) <= 1e-4 * B.wn,
              f"mid-move start: initial swing {d['initial_swing']} vs {truth}, wn {d['wn']}")

    # the report
    p = run(ref_log, *A_ARGS)
    check(p.returncode == 0, f"report exit {p.returncode}")
    for word in ("wn", "+-", "rad/s", "Hz", "zeta", "offset", "noise std", "initial swing", "status: ok",
                 "verdict"):
        check(word in p.stdout, f"report has {word!r}")
    print(p.stdout)

    # a fit that cannot be valid: the trolley stands still and the payload hangs
    # still (pure noise): exit 3, valid false, a verdict that is not 'valid'
    rng = random.Random(5)
    write_log(path("still.csv"), TIMES, [rng.gauss(0, 0.5) for _ in TIMES], [0.0] * len(TIMES))
    p = run(path("still.csv"), "--json", "--initial-state", "rest")
    d = json.loads(p.stdout) if p.stdout else None
    check(d is not None and p.returncode == 3 and not d["valid"] and d["status"] != "ok"
          and not d["verdict"].startswith("valid"),
          f"still log: exit {p.returncode}, {d and (d['status'], d['verdict'])}")
    if d:
        print(f"still log: exit 3, status {d['status']}: {d['verdict']}")
    p = run(path("still.csv"), "--initial-state", "rest")
    check(p.returncode == 3 and "verdict" in p.stdout, "still log report: exit 3 with a verdict")

    # the trolley as commanded (no trolley column) and a sensor on its own clock: scenario B's
    # step, the sensor's stamps 5 s ahead of the controller's ticks, each sample read twice
    y = noisy(B_TRUE, 0.3, 0.0, 13)
    with_trolley = json_run(write_log(path("b_ref.csv"), TIMES, y, B_TROLLEY), *B_ARGS)
    with open(path("b_command.csv"), "w") as f:
        f.write("tick,stamp,swing\n")
        for t, yy in zip(TIMES, y):
            for late in (0.0, 0.002):  # the tick that reads the sample, and the next one
                f.write(f"{t + late!r},{t + 5.0!r},{yy!r}\n")
    cmd = ("--time", "stamp", "--clock", "tick", "--relative", "swing", "--command-velocity", repr(B.speed),
           "--command-start", repr(B.t_start), "--latency-fit", "declared")
    d = json_run(path("b_command.csv"), *cmd, *B_ARGS)
    check(d is not None and d["log"]["repeated_rows"] == len(TIMES) and abs(d["log"]["clock_offset"] - 5.0) < 1e-9
          and d["samples"] == len(TIMES) and abs(d["wn"] - with_trolley["wn"]) <= 1e-9 * with_trolley["wn"],
          f"commanded trolley and two clocks: {d and (d['log'], d['wn'])} vs wn {with_trolley['wn']}")
    # the drive executing 30 ms late: the command 30 ms before the motion the log saw
    late = ("--command-start", repr(B.t_start - 0.03))
    ignored = json_run(path("b_command.csv"), *cmd[:-4], *late, "--latency-fit", "declared", *B_ARGS)
    d = json_run(path("b_command.csv"), *cmd[:-4], *late, *B_ARGS)  # automatic with a command
    check(d is not None and d["latency_estimated"] and abs(d["latency"] - 0.03) <= 3 * d["latency_std"]
          and abs(d["wn"] - B.wn) <= 3 * d["wn_std"] and abs(ignored["wn"] / B.wn - 1) > 0.01
          and d["options"]["latency_fit"] == "automatic",
          f"a 30 ms drive latency: estimated {d and (d['latency'], d['latency_std'], d['wn'], d['wn_std'])}, "
          f"ignored wn {ignored and ignored['wn']}")
    p = run(path("b_command.csv"), *cmd[:-4], *late, *B_ARGS)
    check(p.returncode == 0 and "latency = " in p.stdout and "estimated" in p.stdout, "report: the latency")

    # a fast transient at the step (a second mode of its own decay, gain 10), commanded
    # at 150 mm/s, 100 Hz, half a period: analytic, written here
    def mode(t, w, z, delay=0.04):
        s = t - delay
        return 0.0 if s <= 0 else -150.0 / (w * math.sqrt(1 - z * z)) * math.exp(-z * w * s) * math.sin(
            w * math.sqrt(1 - z * z) * s)
    ts = [k / 100.0 for k in range(-50, 97)]
    ys = [0.95 * mode(t, 3.262, 0.003) + 10.0 * mode(t, 84.0, 0.07) + 1.5 for t in ts]
    with open(path("transient.csv"), "w") as f:
        f.write("t,swing\n")
        for t, yy in zip(ts, ys):
            f.write(f"{t!r},{yy!r}\n")
    tr = ("--relative", "swing", "--command-velocity", "150", "--initial-state", "rest", "--damping", "relative",
          "--latency", "0.04", "--latency-fit", "declared")
    d = json_run(path("transient.csv"), *tr, "--second-mode", "on", "--second-mode-share", "free",
                 "--second-mode-decay", "free", "--fit-csv", path("transient_fit.csv"))
    with open(path("transient_fit.csv")) as f:
        worst = max(abs(float(r["residual"])) for r in csv.DictReader(f) if r["residual"] not in ("", "nan"))
    check(d is not None and d["second_mode"] and d["second_decay_free"] and abs(d["wn"] / 3.262 - 1) < 1e-6
          and abs(d["second_wn"] / 84.0 - 1) < 1e-6 and abs(d["second_zeta"] / 0.07 - 1) < 1e-6 and worst < 1e-6
          and d["options"]["second_mode_decay"] == "free",
          f"a fast transient: {d and (d['wn'], d['second_wn'], d['second_zeta'])}, fit-csv residual {worst}")
    # fitted with one mode, the transient stays in the residual: the test flags it and the verdict says so
    d = json_run(path("transient.csv"), *tr)
    check(d is not None and not d["residual_white"] and d["residual_whiteness_p_value"] < 1e-3
          and "does not explain the log" in d["verdict"] and "--second-mode-decay free" in d["verdict"],
          f"one mode on a transient: {d and (d['residual_white'], d['residual_whiteness_p_value'], d['verdict'])}")
    p = run(path("transient.csv"), *tr, "--second-mode", "automatic", "--second-mode-decay", "free")
    check(p.returncode == 0 and "second mode: wn2 = " in p.stdout and "a fast transient" in p.stdout,
          f"report: the transient ({p.stdout[-300:]!r})")


def part_errors():
    good = write_log(path("good.csv"), TIMES, noisy(A_TRUE, 0.5, 0, 3), A_TROLLEY)
    with open(path("bad_cell.csv"), "w") as f:
        f.write("t,relative,trolley\n# comment\n0,1,0\n0.01,abc,0\n")
    with open(path("short_row.csv"), "w") as f:
        f.write("t,relative,trolley\n0,1,0\n0.01,1\n")
    with open(path("backwards.csv"), "w") as f:
        f.write("t,relative,trolley\n0,1,0\n0.02,1,0\n\n0.01,1,0\n")
    with open(path("header_only.csv"), "w") as f:
        f.write("# nothing\nt,relative,trolley\n\n")
    with open(path("empty.csv"), "w") as f:
        f.write("\n# only a comment\n")
    with open(path("nan.csv"), "w") as f:
        f.write("t,relative,trolley\n0,1,0\n0.01,nan,0\n")
    cases = [
        ((path("missing.csv"),), ["missing.csv"]),
        ((good, "--trolley", "nosuch"), ["--trolley", "nosuch"]),
        ((good, "--time", "7"), ["--time", "7"]),
        ((path("bad_cell.csv"),), ["bad_cell.csv:4", "relative", "abc"]),
        ((path("nan.csv"),), ["nan.csv:3", "relative", "nan"]),
        ((path("short_row.csv"),), ["short_row.csv:3", "trolley"]),
        ((path("backwards.csv"),), ["backwards.csv:5", "--time", "0.01"]),
        ((path("header_only.csv"),), ["header_only.csv", "no data"]),
        ((path("empty.csv"),), ["empty.csv", "no header"]),
        ((good, "--window", "10,20"), ["--window", "10,20", "0 sample"]),
        ((good, "--window", "0.5"), ["--window", "0.5"]),
        ((good, "--window", "1,0.5"), ["--window", "0.5"]),
        ((good, "--window", "0.5,0.51"), ["--window", "0.5,0.51", "needs at least"]),
        ((good, "--damping", "bogus"), ["--damping", "bogus"]),
        ((good, "--initial-state", "swinging"), ["--initial-state", "swinging"]),
        ((good, "--known-damping", "1.5"), ["--known-damping", "1.5"]),
        ((good, "--known-damping", "x"), ["--known-damping", "x"]),
        ((good, "--angle", "relative"), ["--angle", "--length"]),
        ((good, "--length", "500"), ["--length", "--angle"]),
        ((good, "--relative", "relative", "--angle", "relative", "--length", "5"), ["--relative", "--angle"]),
        ((good, "--angle", "relative", "--length", "-3"), ["--length", "-3"]),
        ((good, "--outlier-threshold", "inf"), ["--outlier-threshold", "inf"]),
        ((good, "--command-velocity", "150", "--trolley", "trolley"), ["--command-velocity", "--trolley"]),
        ((good, "--command-start", "0.1"), ["--command-start", "--command-velocity"]),
        ((good, "--latency", "-0.01"), ["--latency", "-0.01"]),
        ((good, "--latency-fit", "bogus"), ["--latency-fit", "bogus"]),
        ((good, "--second-mode", "twice"), ["--second-mode", "twice"]),
        ((good, "--second-mode-decay", "fast"), ["--second-mode-decay", "fast"]),
        ((good, "--second-mode-share", "half"), ["--second-mode-share", "half"]),
        ((good, "--clock", "nosuch"), ["--clock", "nosuch"]),
        ((good, "--no-such-flag"), ["--no-such-flag"]),
        ((), ["LOG"]),
    ]
    for args, words in cases:
        p = run(*args)
        lines = p.stderr.strip().splitlines()
        check(p.returncode == 2, f"{args}: exit {p.returncode}, stderr {p.stderr!r}")
        check(p.stdout == "", f"{args}: nothing on stdout, got {p.stdout[:100]!r}")
        check(len(lines) == 1, f"{args}: one line on stderr, got {lines}")
        check(all(w in p.stderr for w in words), f"{args}: stderr {p.stderr.strip()!r} names {words}")
        print(f"exit {p.returncode}: {p.stderr.strip()}")
    check(run("--help").returncode == 0, "--help exits 0")


def part_plot():
    log = write_log(path("plot.csv"), TIMES, noisy(A_TRUE, 0.5, A_OFFSET, 9), A_TROLLEY)
    png = path("fit.png")
    if PLOT_PYTHON:
        p = run(log, "--plot", png, *A_ARGS)
        check(p.returncode == 0, f"--plot: exit {p.returncode}, stderr {p.stderr!r}")
        check("plot: " + png in p.stdout, "the report names the plot")
        with open(png, "rb") as f:
            data = f.read()
        check(data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10000, f"--plot wrote a PNG of {len(data)} bytes")
        print(f"--plot: {len(data)} bytes")
        # a fit that is not valid still draws the measured swing (exit 3)
        rng = random.Random(5)
        still = write_log(path("still.csv"), TIMES, [rng.gauss(0, 0.5) for _ in TIMES], [0.0] * len(TIMES))
        png2 = path("still.png")
        p = run(still, "--plot", png2, "--initial-state", "rest")
        check(p.returncode == 3 and os.path.getsize(png2) > 0, f"--plot of a failed fit: exit {p.returncode}")
        # an output the script cannot write: exit 2 naming --plot
        p = run(log, "--plot", path("no/such/dir/x.png"), *A_ARGS)
        check(p.returncode == 2 and "--plot" in p.stderr and p.stdout == "" and len(p.stderr.strip().splitlines()) == 1,
              f"--plot into a missing directory: exit {p.returncode}, {p.stderr!r}")
    # without its python: exit 2, a clear message, nothing on stdout, no image
    for python, words in (("/nonexistent/python3", ["--plot", "/nonexistent/python3"]),
                          ("", ["--plot", "python", "numpy", "matplotlib"])):
        png3 = path("none.png")
        p = run(log, "--plot", png3, *A_ARGS, env={"CRANE_IDENTIFY_PYTHON": python})
        check(p.returncode == 2 and p.stdout == "" and all(w in p.stderr for w in words)
              and not os.path.exists(png3), f"python {python!r}: exit {p.returncode}, {p.stderr!r}")
        print(f"python {python!r}: {p.stderr.strip()}")


def part_example_log():
    """Writes the README's example log (scenario A, sigma 0.5 mm, seed 1) to the path after the part."""
    out = sys.argv[3]
    y = noisy(A_TRUE, 0.5, A_OFFSET, 1)
    with open(out, "w") as f:
        f.write("# crane_identify example log (examples/identify/test_crane_identify.py example-log): a simulated rig,\n"
                f"# wn = {WN} rad/s, zeta = {ZETA}, damping on the swing (relative), a drive ramping at 2000 mm/s^2\n"
                "# to 300 mm/s from t = 0.3 s, the payload swinging 5 mm at the start, a 1.5 mm camera offset,\n"
                "# 0.5 mm camera noise, 300 Hz with +-0.5 ms time stamp jitter.\n")
        f.write("t,relative,trolley\n")
        for t, yy, x in zip(TIMES, y, A_TROLLEY):
            f.write(f"{t:.6f},{yy:.4f},{x:.4f}\n")
    check(True, "written")


{"accuracy": part_accuracy, "format": part_format, "errors": part_errors, "plot": part_plot,
 "example-log": part_example_log}[PART]()
print(f"{PART}: {passed} checks passed, {len(failures)} failed")
WORK_DIR.cleanup()
sys.exit(1 if failures else 0)
