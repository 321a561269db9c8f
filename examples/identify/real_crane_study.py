"""identify() on the runs of a real lab crane: the drive's latency, and what the first second holds.

Usage:
    real_crane_study.py [--data DIR] [--out FILE.md] [--check] [--crane-driver CRANE_DRIVER]
                        [--plot FILE.png] [--plot-residual FILE.png] [--crane-identify CRANE_IDENTIFY]

The runs: tests/data/ais-hardware (a public dataset, MIT licence; its README),
the unshaped pulse runs: 1000 mm commanded at 150 mm/s from move time 0, an angle
encoder on the trolley at about 100 Hz, no trolley encoder. For each run the
reference is the natural frequency of its own free swing after the stop, by an
independent method (no swayless code): a damped sinusoid fitted by Gauss-Newton
over 10 s from 0.5 s after the stop (4-7 periods), ωn = |decay rate + i ωd|.

Each run is then fitted from 0.5 s before the step to 0.4 and 0.5 of its period,
1.0 s and 3.6 s after it (the peer's own window), with the trolley as commanded,
damping decided by the data, at rest, the offset unknown: with the latency
ignored (latency_fit='declared', 0), with latency_fit='automatic' (the shaper's
default where no encoder is fed), with 'estimated' (kept whatever the test
says), and automatic with the fast transient at the step fitted (second_mode=
'automatic', second_mode_decay='free': a second mode of its own decay and gain,
at every latency of the profile). Reported: the median and largest
|error| of wn, how often |error| <= 1.96 sigma, in how many runs the latency was
kept, its median, and in how many the fit's residual test (Ljung-Box at 0.1 %)
says the model does not explain the log.

--check (the ctest) asserts what this study measured, with margins (not the
issue's targets: at half a period they are not met, docs/real_rigs.md says why):
the references of a length agree within 0.1 %; at 3.6 s the automatic latency is
kept in every run, with a median error <= 0.5 %, a largest <= 1 % and coverage >=
90 %; at every window the automatic fit is no worse than the latency ignored
(median within 0.1 point); with the transient, at 0.4 period a median <= 2 %,
at 0.5 period a median <= 2 % and a largest <= 3.5 % (the issue's 1 % / 3 % are
not met), at 1.0 s a median <= 2.5 % and a largest <= 4 % (the issue's 1 % is not met);
the residual test flags the automatic one-mode fit in at least 13 of 15 runs at
every window (15 measured: the model leaves the transient out).

--crane-driver: the shaper's own lock on each run, replayed by crane_driver --input
(the run as a relative log, the trolley the one the shaper commands: no encoder), with
the defaults and with the transient (--second-mode-decay free); --check asserts the
transient's median <= 1 % and largest <= 2 %.

--plot: the first two seconds of one run per length with crane_identify's fits (its
--fit-csv): the measured swing, the one-mode model over 3.6 s with the estimated
latency and what it leaves (the fast transient at the step), and the fit with the
transient over half a period.

--plot-residual: the autocorrelation of the residual (lags up to 0.3 s) of the
one-mode and the transient fits over 1.0 s, one run per length, against the band
a white residual stays in (95 %), with each fit's Ljung-Box p-value.
"""
import argparse
import glob
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_DATA = os.path.join(HERE, "..", "..", "tests", "data", "ais-hardware")
V = 150.0  # mm/s, the commanded velocity
STOP = 1000.0 / V  # s, when the command returns to 0 (summary.txt: 6.667)
FITS = ("declared", "automatic", "estimated", "transient")
# each fit's identify() keywords beyond the common ones
FIT_OPTIONS = {
    "declared": dict(latency_fit="declared"),
    "automatic": dict(latency_fit="automatic"),
    "estimated": dict(latency_fit="estimated"),
    # the fast transient at the step fitted as a second mode of its own decay,
    # decided by the two-mode test, at every latency of the automatic profile
    "transient": dict(latency_fit="automatic", second_mode="automatic", second_mode_decay="free"),
}
WINDOWS = (("0.4 period", 0.4, None), ("0.5 period", 0.5, None), ("1.0 s", None, 1.0), ("3.6 s", None, 3.6))


def load(run):
    """Unique sensor samples on the controller's clock (crane_identify --clock does the same)."""
    a = np.genfromtxt(os.path.join(run, "raw.csv"), delimiter=",", names=True)
    tick, stamp, swing = a["move_time_sec"], a["payload_sample_time_s"], a["swing_mm"]
    keep = np.concatenate(([True], np.diff(stamp) != 0))
    offset = np.max(stamp - tick)
    return stamp[keep] - offset, swing[keep]


def free_swing_wn(t, x):
    """wn of the free swing after the stop (10 s from 0.5 s after it): a damped sinusoid
    e^(-s t)(A cos wd t + B sin wd t) + c fitted by Gauss-Newton from the zero crossings' period."""
    m = (t >= STOP + 0.5) & (t <= STOP + 10.5)
    tt, xx = t[m] - t[m][0], x[m]
    centred = xx - np.mean(xx)
    crossings = [tt[k] for k in range(len(tt) - 1) if centred[k] < 0 <= centred[k + 1]]
    p = np.array([2 * math.pi / np.mean(np.diff(crossings)), 0.0])  # wd, decay rate

    def columns(p):
        e = np.exp(-p[1] * tt)
        return np.column_stack((e * np.cos(p[0] * tt), e * np.sin(p[0] * tt), np.ones_like(tt)))

    def residual(p):
        c = columns(p)
        return c @ np.linalg.lstsq(c, xx, rcond=None)[0] - xx

    for _ in range(30):  # Gauss-Newton on (wd, decay) with the linear part solved (variable projection)
        r = residual(p)
        J = np.column_stack([(residual(p + d) - r) / d[i] for i, d in enumerate(np.diag([1e-7, 1e-7]))])
        step = np.linalg.lstsq(J, -r, rcond=None)[0]
        p = p + step
        if np.all(np.abs(step) < 1e-12):
            break
    return math.hypot(p[0], p[1])


def study(data):
    import swayless  # noqa: E402 (the binding, found through PYTHONPATH)

    runs = sorted(glob.glob(os.path.join(data, "L*", "*_pulse_*")))
    if not runs:
        sys.exit(f"real_crane_study: no pulse runs under {data}")
    rows = []
    for run in runs:
        t, x = load(run)
        wn = free_swing_wn(t, x)
        fits = {}
        for name, share, seconds in WINDOWS:
            end = share * 2 * math.pi / wn if share else seconds
            m = (t >= -0.5) & (t <= end)
            for fit in FITS:
                r = swayless.identify(t[m], x[m], V * np.clip(t[m], 0, STOP), damping="auto", initial_state="rest",
                                      offset_known=False, **FIT_OPTIONS[fit])
                fits[(name, fit)] = r
        rows.append({"run": os.path.basename(run), "length": os.path.basename(os.path.dirname(run)), "wn": wn,
                     "fits": fits})
    return rows


REPLAYS = (("defaults", ()), ("with the transient", ("--second-mode-decay", "free")))
# --check: the shaper's lock with the transient (measured 0.42 % / 1.15 %; the 1 % / 3 %)
REPLAY_MEDIAN, REPLAY_LARGEST = 1.0, 2.0


def replay_locks(data, crane_driver):
    """The shaper's own lock on each pulse run: crane_driver --input with the run as a
    relative log (t_s, relative_mm; a row at the command's instant 0 added, at rest), the
    trolley the one the shaper commands (no encoder): K 0.25 of 600 mm/s is the runs'
    150 mm/s first step (the distance only has to leave room for the schedule: the
    replay stops at the lock). Returns {replay name: [(lock time, % error, covered, residual
    correlated)]}."""
    out = {name: [] for name, _ in REPLAYS}
    with tempfile.TemporaryDirectory() as tmp:
        for run in sorted(glob.glob(os.path.join(data, "L*", "*_pulse_*"))):
            t, x = load(run)
            wn = free_swing_wn(t, x)
            path = os.path.join(tmp, "run.csv")
            with open(path, "w") as f:
                f.write("t_s,relative_mm\n0,0\n")
                for a, b in zip(t, x):
                    if 0 < a < STOP:
                        f.write(f"{a:.6f},{b:.6f}\n")
            for name, flags in REPLAYS:
                p = subprocess.run([crane_driver, "--input", path, "--json", "--K", "0.25", "--v-max", "600",
                                    "--distance", "4000", *flags], capture_output=True, text=True)
                if p.returncode != 0:
                    sys.exit(f"real_crane_study: crane_driver --input {run} {' '.join(flags)}: exit "
                             f"{p.returncode}: {p.stderr.strip()}")
                e = json.loads(p.stdout)["estimate"]
                covered = e["wn_std"] is not None and abs(e["wn"] - wn) <= 1.96 * e["wn_std"]
                out[name].append((e["t_lock"] * wn / (2 * math.pi), 100 * (e["wn"] / wn - 1), covered,
                                  not e["residual_white"]))
    return out


def replay_table(locks):
    lines = ["| the shaper's lock (crane_driver --input) | lock, in periods (median, range) | wn error median / max "
             "| within 1.96 sigma | residual correlated |", "|---|---|---|---|---|"]
    stats = {}
    for name, rows in locks.items():
        at = [row[0] for row in rows]
        errs = [abs(row[1]) for row in rows]
        cover = sum(row[2] for row in rows)
        correlated = sum(row[3] for row in rows)
        stats[name] = (statistics.median(errs), max(errs), cover)
        lines.append(f"| {name} | {statistics.median(at):.2f} ({min(at):.2f}-{max(at):.2f}) | "
                     f"{statistics.median(errs):.2f} % / {max(errs):.2f} % | {cover} of {len(rows)} | "
                     f"{correlated} of {len(rows)} |")
    return "\n".join(lines), stats


def peer_errors(data, refs):
    """(lock time, % error) of the peer's own identification in its shaped runs (summary.txt),
    against the median free-swing reference of the rope length."""
    out = []
    for summary in sorted(glob.glob(os.path.join(data, "L*", "*_is2_*", "summary.txt"))):
        length = os.path.basename(os.path.dirname(os.path.dirname(summary)))
        values = {}
        with open(summary) as f:
            for line in f:
                key, _, value = line.partition(":")
                values[key.strip()] = value.strip()
        try:
            wn, at = float(values["id_omega_n_rad_s"]), float(values["chosen_id_time_s"])
        except (KeyError, ValueError):
            continue
        if length in refs and math.isfinite(wn):
            out.append((at, 100 * (wn / statistics.median(refs[length]) - 1)))
    return out


def table(rows):
    lines = ["| window after the step | latency | wn error median / max | within 1.96 sigma | latency kept | "
             "its median | residual correlated |", "|---|---|---|---|---|---|---|"]
    stats = {}
    for name, _, _ in WINDOWS:
        for fit in FITS:
            errs = [100 * abs(r["fits"][(name, fit)].wn / r["wn"] - 1) for r in rows]
            cover = sum(abs(r["fits"][(name, fit)].wn - r["wn"]) <= 1.96 * r["fits"][(name, fit)].wn_std for r in rows)
            kept = [1e3 * r["fits"][(name, fit)].latency for r in rows if r["fits"][(name, fit)].latency_estimated]
            # the fit's residual test (Ljung-Box at 0.1 %): the model does not explain the log
            correlated = sum(not r["fits"][(name, fit)].residual_white for r in rows)
            stats[(name, fit)] = (statistics.median(errs), max(errs), cover, len(kept), correlated)
            label = {"declared": "ignored", "automatic": "automatic", "estimated": "estimated (no test)",
                     "transient": "automatic, with the transient"}[fit]
            median_latency = f"{statistics.median(kept):.0f} ms" if kept else "-"
            lines.append(f"| {name} | {label} | {statistics.median(errs):.2f} % / {max(errs):.2f} % | "
                         f"{cover} of {len(rows)} | {len(kept)} of {len(rows)} | {median_latency} | "
                         f"{correlated} of {len(rows)} |")
    return "\n".join(lines), stats


def plot(rows, data, crane_identify, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    def fit(raw, window, *extra):
        with tempfile.TemporaryDirectory() as tmp:
            csv = os.path.join(tmp, "fit.csv")
            args = [crane_identify, raw, "--time", "payload_sample_time_s", "--clock", "move_time_sec", "--relative",
                    "swing_mm", "--command-velocity", repr(V), "--command-stop", repr(STOP), "--window",
                    f"-0.5,{window!r}", "--initial-state", "rest", "--damping", "auto", "--json", "--fit-csv", csv,
                    *extra]
            p = subprocess.run(args, capture_output=True, text=True, timeout=120)
            if p.returncode != 0:
                sys.exit(f"{' '.join(args)}: exit {p.returncode}: {p.stderr.strip()}")
            return json.loads(p.stdout), np.genfromtxt(csv, delimiter=",", names=True)

    chosen = []
    for length in ("L050", "L090", "L130"):
        chosen += [r for r in rows if r["length"] == length][:1]
    fig, axes = plt.subplots(len(chosen), 1, figsize=(9, 2.8 * len(chosen)), sharex=True)
    for ax, r in zip(np.atleast_1d(axes), chosen):
        raw = os.path.join(data, r["length"], r["run"], "raw.csv")
        j, long = fit(raw, 3.6)
        half = math.pi / r["wn"]
        jt, short = fit(raw, half, "--second-mode", "automatic", "--second-mode-decay", "free")
        m = (long["t"] >= -0.2) & (long["t"] <= 2.0)
        ax.plot(long["t"][m], long["measured"][m], ".", ms=3, color="0.3", label="measured swing")
        ax.plot(long["t"][m], long["model"][m], "-", color="C0",
                label=f"one mode over 3.6 s: latency {1e3 * j['latency']:.0f} ms, wn {100 * (j['wn'] / r['wn'] - 1):+.2f} %")
        ax.plot(long["t"][m], long["residual"][m], "-", lw=0.8, color="C3", label="left by it: the fast transient")
        ax.plot(short["t"][m], short["model"][m], "-", lw=1.2, color="C1",
                label=f"with the transient over half a period: {jt['second_wn'] / (2 * math.pi):.1f} Hz, "
                      f"zeta2 {jt['second_zeta']:.2f}, latency {1e3 * jt['latency']:.0f} ms, "
                      f"wn {100 * (jt['wn'] / r['wn'] - 1):+.2f} %")
        ax.axvline(0, color="0.6", lw=0.8)
        ax.set_ylabel(f"{r['length']}: mm")
        low, high = ax.get_ylim()
        ax.set_ylim(low, high + 0.4 * (high - low))  # room for the legend above the curves
        ax.legend(fontsize=6.5, loc="upper left", ncol=2)
        ax.grid(alpha=0.3)
    np.atleast_1d(axes)[-1].set_xlabel("s from the commanded step (wn errors against the run's own free swing)")
    fig.suptitle("Real crane runs (Kryptopher/adaptive-input-shaping): the first two seconds", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def plot_residual(rows, data, crane_identify, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    chosen = []
    for length in ("L050", "L090", "L130"):
        chosen += [r for r in rows if r["length"] == length][:1]
    fig, axes = plt.subplots(1, len(chosen), figsize=(11, 3.4), sharey=True)
    lags = np.arange(1, 31)
    for ax, r in zip(np.atleast_1d(axes), chosen):
        raw = os.path.join(data, r["length"], r["run"], "raw.csv")
        for label, extra, color in (("one mode", (), "C3"),
                                    ("with the transient", ("--second-mode", "automatic", "--second-mode-decay",
                                                            "free"), "C0")):
            with tempfile.TemporaryDirectory() as tmp:
                csv = os.path.join(tmp, "fit.csv")
                args = [crane_identify, raw, "--time", "payload_sample_time_s", "--clock", "move_time_sec",
                        "--relative", "swing_mm", "--command-velocity", repr(V), "--command-stop", repr(STOP),
                        "--window", "-0.5,1.0", "--initial-state", "rest", "--damping", "auto", "--json",
                        "--fit-csv", csv, *extra]
                p = subprocess.run(args, capture_output=True, text=True, timeout=120)
                if p.returncode != 0:
                    sys.exit(f"{' '.join(args)}: exit {p.returncode}: {p.stderr.strip()}")
                j = json.loads(p.stdout)
                table = np.genfromtxt(csv, delimiter=",", names=True)
            e = table["residual"][np.isfinite(table["residual"])]
            e = e - e.mean()
            acf = [float(e[k:] @ e[:-k] / (e @ e)) for k in lags]
            ax.plot(lags * 10, acf, "o-", ms=3, color=color,
                    label=f"{label}: wn {100 * (j['wn'] / r['wn'] - 1):+.2f} %, "
                          f"Ljung-Box p = {j['residual_whiteness_p_value']:.1g}")
        band = 1.96 / math.sqrt(len(e))
        ax.axhspan(-band, band, color="0.85", label="a white residual (95 %)")
        ax.axhline(0, color="0.5", lw=0.8)
        ax.set_title(f"{r['length']}: {r['run'][:15]}", fontsize=8)
        ax.set_xlabel("lag, ms (100 Hz samples)")
        ax.legend(fontsize=6.5, loc="upper right")
        ax.grid(alpha=0.3)
    np.atleast_1d(axes)[0].set_ylabel("residual autocorrelation")
    fig.suptitle("Does the model explain the log? The residual of the fits over the first second "
                 "(real crane runs)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--data", default=DEFAULT_DATA)
    ap.add_argument("--out")
    ap.add_argument("--check", action="store_true")
    ap.add_argument("--plot")
    ap.add_argument("--plot-residual")
    ap.add_argument("--crane-identify")
    ap.add_argument("--crane-driver", help="also replay the shaper's lock on every run (crane_driver --input)")
    a = ap.parse_args()
    rows = study(a.data)
    text, stats = table(rows)
    refs = {}
    for r in rows:
        refs.setdefault(r["length"], []).append(r["wn"])
    ref_line = ", ".join(f"{k} {statistics.median(v):.3f} rad/s" for k, v in sorted(refs.items()))
    print(f"{len(rows)} pulse runs; free-swing references: {ref_line}\n")
    noise = [r["fits"][("1.0 s", "declared")].noise_std for r in rows]
    clamped = sum(r["fits"][("0.5 period", "transient")].damping_clamped for r in rows)
    print(f"with the transient at 0.5 period: zeta < 0 (reported as 0, wn the unconstrained fit's) in {clamped} "
          f"of {len(rows)} runs\n")
    print(f"residual noise_std over 1.0 s (the latency ignored): median {statistics.median(noise):.1f} mm, "
          f"{min(noise):.1f}-{max(noise):.1f} mm (the encoder's 1.41 mm steps alone: 0.41 mm)\n")
    peer = peer_errors(a.data, refs)
    if peer:
        text += (f"\n| {statistics.median(t for t, _ in peer):.1f} s | the peer's own lock ({len(peer)} shaped runs' "
                 f"summary.txt) | {statistics.median(abs(e) for _, e in peer):.2f} % / "
                 f"{max(abs(e) for _, e in peer):.2f} % | | | | |")
    replay_stats = None
    if a.crane_driver:
        replay_text, replay_stats = replay_table(replay_locks(a.data, a.crane_driver))
        text += "\n\n" + replay_text
    print(text)
    if a.out:
        with open(a.out, "w") as f:
            f.write(text + "\n")
    if a.plot:
        if not a.crane_identify:
            sys.exit("real_crane_study: --plot needs --crane-identify")
        plot(rows, a.data, a.crane_identify, a.plot)
    if a.plot_residual:
        if not a.crane_identify:
            sys.exit("real_crane_study: --plot-residual needs --crane-identify")
        plot_residual(rows, a.data, a.crane_identify, a.plot_residual)
    if a.check:
        problems = []
        for length, v in refs.items():
            if (max(v) - min(v)) / statistics.median(v) > 1e-3:
                problems.append(f"{length}: the free-swing references spread {min(v):.4f}-{max(v):.4f} rad/s")
        median, largest, cover, kept, _ = stats[("3.6 s", "automatic")]
        if kept != len(rows):
            problems.append(f"3.6 s: the latency kept in {kept} of {len(rows)} runs")
        if not (median <= 0.5 and largest <= 1.0):
            problems.append(f"3.6 s, automatic: median {median:.2f} %, largest {largest:.2f} % (<= 0.5, 1.0)")
        if not cover >= 0.9 * len(rows):
            problems.append(f"3.6 s, automatic: {cover} of {len(rows)} within 1.96 sigma (< 90 %)")
        for name, _, _ in WINDOWS:
            if stats[(name, "automatic")][0] > stats[(name, "declared")][0] + 0.1:
                problems.append(f"{name}: the automatic latency is worse than none")
            # the one-mode model does not explain these logs (15 of 15 measured at every window)
            if stats[(name, "automatic")][4] < len(rows) - 2:
                problems.append(f"{name}: the residual test flags {stats[(name, 'automatic')][4]} of {len(rows)} "
                                "one-mode fits (the model leaves the transient out)")
        for name, most_median, most_largest in (("0.4 period", 2.0, None), ("0.5 period", 2.0, 3.5),
                                                ("1.0 s", 2.5, 4.0)):
            median, largest, _, _, _ = stats[(name, "transient")]
            if median > most_median or (most_largest is not None and largest > most_largest):
                problems.append(f"{name}, with the transient: median {median:.2f} %, largest {largest:.2f} %")
        if replay_stats:
            median, largest, _ = replay_stats["with the transient"]
            if median > REPLAY_MEDIAN or largest > REPLAY_LARGEST:
                problems.append(f"the shaper's lock with the transient: median {median:.2f} %, largest {largest:.2f} %")
        if problems:
            sys.exit("real_crane_study: " + "; ".join(problems))


if __name__ == "__main__":
    main()
