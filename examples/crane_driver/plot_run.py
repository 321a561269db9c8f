"""Figures of one crane_driver run (crane_driver --plot DIR calls this; or by hand).

Usage: plot_run.py DIR

Reads DIR/run.csv (one row per camera frame: t_s, measured_mm, wn_estimate_rad_s,
command_mm_s, trolley_mm, payload_mm) and DIR/after_move.csv (a 48 Hz IMU on the
payload for 10 s after the shaped move and after the unshaped pulse: t_s,
shaped_accel_mm_s2, pulse_accel_mm_s2) and writes
  maneuver.png  trolley, payload and the velocity command against time
  estimate.png  the pointwise estimate of wn (eq. 21) converging during the first step,
                the true first mode and the estimate used at the lock (DIR/run.json)
  residual.png  the payload's acceleration after the move, shaped and pulse
  spectrum.png  their amplitude spectra (the paper's Fig. 8), with the first-mode peak
and prints the first-mode peak's reduction.
"""
import csv
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def read(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    cols = {}
    for k in rows[0]:
        cols[k] = np.array([float(r[k]) if r[k] != "" else np.nan for r in rows])
    return cols


def amplitude_spectrum(x, rate):
    """One-sided amplitude spectrum of x (Hann window, amplitude-corrected)."""
    n = len(x)
    w = np.hanning(n)
    spec = np.abs(np.fft.rfft((x - np.mean(x)) * w)) * 2 / np.sum(w)
    return np.fft.rfftfreq(n, 1 / rate), spec


def main(d):
    run = read(os.path.join(d, "run.csv"))
    imu = read(os.path.join(d, "after_move.csv"))
    t = run["t_s"]

    fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    ax[0].plot(t, run["trolley_mm"], label="trolley (encoder)")
    ax[0].plot(t, run["payload_mm"], label="payload")
    ax[0].plot(t, run["measured_mm"], ".", ms=1, label="camera: trolley + marker reading")
    ax[0].set_ylabel("position [mm]")
    ax[0].legend(loc="lower right")
    ax[1].step(t, run["command_mm_s"], where="post")
    ax[1].set_ylabel("command [mm/s]")
    ax[1].set_xlabel("t [s]")
    fig.suptitle("The maneuver: identification during the first step, then the staircase")
    fig.tight_layout()
    fig.savefig(os.path.join(d, "maneuver.png"), dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(8, 4))
    cmd = run["command_mm_s"]
    moving = np.flatnonzero(cmd != 0)
    stop = len(t)
    if moving.size:  # the identification: up to the first change of the first step's level
        changed = np.flatnonzero(cmd[moving[0]:] != cmd[moving[0]])
        if changed.size:
            stop = moving[0] + changed[0]
    wn = run["wn_estimate_rad_s"]
    ax.plot(t[:stop], wn[:stop], label="pointwise estimate (eq. 21)")
    report_path = os.path.join(d, "run.json")
    report = json.load(open(report_path)) if os.path.exists(report_path) else None
    if report:
        truth = report["plant"]["wn"]
        ax.axhline(truth, color="k", lw=0.8, ls="--", label=f"true first mode {truth:.4f} rad/s")
        est = report["estimate"]
        if est["wn"] is not None:
            ax.plot([est["t_lock"]], [est["wn"]], "o", color="C3",
                    label=f"used at the lock ({est['estimator']}): {est['wn']:.4f} rad/s")
            ax.axvline(est["t_lock"], color="C3", lw=0.6, ls=":")
        ax.set_ylim(truth * 0.8, truth * 1.2)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("wn estimate [rad/s]")
    ax.legend()
    ax.set_title("Identification during the first step")
    fig.tight_layout()
    fig.savefig(os.path.join(d, "estimate.png"), dpi=110)
    plt.close(fig)

    ti = imu["t_s"]
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(ti, imu["pulse_accel_mm_s2"], label="unshaped pulse")
    ax.plot(ti, imu["shaped_accel_mm_s2"], label="shaped")
    ax.set_xlabel("t after the move [s]")
    ax.set_ylabel("payload acceleration [mm/s²]")
    ax.set_title("Residual swing (a 48 Hz IMU on the payload)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(d, "residual.png"), dpi=110)
    plt.close(fig)

    rate = 1 / (ti[1] - ti[0])
    f, sp = amplitude_spectrum(imu["pulse_accel_mm_s2"], rate)
    _, ss = amplitude_spectrum(imu["shaped_accel_mm_s2"], rate)
    k = int(np.argmax(sp[1:]) + 1)
    reduction = 100 * (1 - ss[k] / sp[k])
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.semilogy(f, sp, label="unshaped pulse")
    ax.semilogy(f, np.maximum(ss, 1e-9), label="shaped")
    ax.axvline(f[k], color="k", lw=0.6, ls=":")
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("amplitude [mm/s²]")
    ax.set_title(f"Amplitude spectrum after the move: first-mode peak ({f[k]:.2f} Hz) {reduction:.2f} % lower")
    ax.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(d, "spectrum.png"), dpi=110)
    plt.close(fig)
    print(f"plot_run: {d}/maneuver.png estimate.png residual.png spectrum.png; first-mode peak at {f[k]:.2f} Hz "
          f"reduced {reduction:.2f} %")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
