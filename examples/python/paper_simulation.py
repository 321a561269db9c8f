#!/usr/bin/env python3
"""Reproduce the paper's simulation (section II-B) with the swayless Python module
and write the figures of docs/python.md.

    python3 examples/python/paper_simulation.py [--outdir DIR | --update-docs]

Figures (PNG, into --outdir, default build/figures/; --update-docs writes the
committed docs/figures/ instead):
  fig2_paper_simulation.png  payload position/velocity and the trolley command (paper Fig. 2)
  fig3_estimates.png         estimated wn, zeta and cond(B) over time (paper Fig. 3)
  fig9_filter_magnitude.png  |G(jw)| of closed-form vs estimated filters (paper Fig. 9)
  sensitivity.png            residual vibration V(w / wn) of the TDF family
  crane_maneuver.png         a crane move on the nonlinear pendulum: pulse vs shaped

It also prints the numbers the README and docs/math.md quote: the noise-free
eq. 21 errors at 48, 100 and 300 Hz (cubic integrals vs the trapezoid cascade)
and the residual swings of the crane maneuver.

Needs numpy, matplotlib and swayless (installed, on PYTHONPATH, or a build tree:
see example_support.py; scripts/test builds build/test).
"""

import argparse
import math
import sys

import numpy as np

from example_support import add_output_arguments, import_swayless, output_dir

swayless = import_swayless()

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

# ---- the paper's numbers (section II-B and III-B) ------------------------------------
WN, ZETA = 2 * math.pi, 0.1  # true mode of the simulation
K, V_MAX, X_F = 0.25, 240.0, 600.0  # first-step gain, mm/s, mm
WINDOW = (0.35, 0.45)  # identification window, s
RATE = 100.0  # Hz (the paper's accuracy level is what a trapezoid cascade gives here)
PAPER_EST = dict(wn=6.2692, zeta=0.0971, T=0.5035, A1v=122.4086)  # what the paper reports
EXP_WN_TRUE, EXP_WN_EST = 4.273, 3.779  # section III-B, rad/s (zeta = 0)

C_CMD, C_POS, C_VEL, C_EST, C_TRAP, C_TRUE = "#444444", "#1f77b4", "#2ca02c", "#d62728", "#ff7f0e", "#000000"


def window_patch(ax, label=True):
    ax.axvspan(*WINDOW, color="#d62728", alpha=0.12, lw=0, label="identification window" if label else None)


def trapezoid_estimates(t, x, magnitude):
    """The paper's estimator level: eq. 21 on trapezoid-cascade integrals (numpy)."""
    vals, _ = swayless.TrapezoidCascade().run(t, x)
    xs, i1, i2, i3 = vals.T
    cp, cq = magnitude * t**3 / 6, magnitude * t**4 / 24
    b00, b01, b10, b11 = i1, i2 - cp, i2, i3 - cq
    det = b00 * b11 - b01 * b10
    with np.errstate(divide="ignore", invalid="ignore"):
        two_zeta_wn = (-xs * b11 + b01 * i1) / det
        wn2 = (-b00 * i1 + b10 * xs) / det
        wn = np.sqrt(np.where(wn2 > 0, wn2, np.nan))
        return wn, two_zeta_wn / (2 * wn)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_output_arguments(ap)
    ap.add_argument("--dpi", type=int, default=130)
    args = ap.parse_args()
    args.outdir = output_dir(args)
    plt.rcParams.update({"figure.dpi": args.dpi, "axes.grid": True, "grid.alpha": 0.3, "font.size": 9,
                         "legend.fontsize": 8, "axes.titlesize": 10})

    # ---- 1. the closed-loop simulation of section II-B ---------------------------------
    r = swayless.simulate_maneuver("linear", WN, ZETA, K=K, v_max=V_MAX, distance=X_F, window=WINDOW,
                                   sample_rate=RATE, record=True)
    true = swayless.design_tdf(WN, ZETA, K)
    est, f_est = r.lock.estimate, r.lock.filter
    print("Section II-B simulation at %.0f Hz (window %.2f-%.2f s, locked at t = %.3f s)" % (RATE, *WINDOW,
                                                                                            r.lock.time))
    print("  true       wn = %.6f  zeta = %.6f  T = %.6f s  A1*v_max = %.4f" % (WN, ZETA, true.T, true.A1 * V_MAX))
    print("  swayless   wn = %.6f  zeta = %.6f  T = %.6f s  A1*v_max = %.4f" % (est.wn, est.zeta, f_est.T,
                                                                              f_est.A1 * V_MAX))
    print("  paper      wn = %.4f    zeta = %.4f    T = %.4f s    A1*v_max = %.4f" % (
        PAPER_EST["wn"], PAPER_EST["zeta"], PAPER_EST["T"], PAPER_EST["A1v"]))
    print("  relative error  swayless: wn %.2e  zeta %.2e  |  paper: wn %.2e  zeta %.2e" % (
        abs(est.wn / WN - 1), abs(est.zeta / ZETA - 1), abs(PAPER_EST["wn"] / WN - 1),
        abs(PAPER_EST["zeta"] / ZETA - 1)))
    print("  switch times %s s, velocities %s mm/s" % (np.round(r.switch_times, 4), np.round(r.velocities, 2)))
    pulse = swayless.pulse(X_F, V_MAX)
    pulse_res = swayless.residual_amplitude(swayless.LinearModePlant(WN, ZETA), pulse)
    print("  residual swing: shaped %.2e mm, pulse %.2f mm; final trolley position %.6f mm" % (
        r.residual_amplitude, pulse_res, r.final_trolley_position))

    # fine-grid replay of the executed command (the command before the lock is K*v_max,
    # the staircase's first level, so the executed schedule is the whole command)
    sched = r.schedule
    t_fine = np.linspace(0, 5, 5001)
    traj = swayless.LinearModePlant(WN, ZETA).follow(sched, t_fine)
    assert np.allclose(np.interp(r.trace.t, t_fine, traj.payload), r.trace.payload, atol=1e-6)

    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7.5, 5.6), sharex=True)
    window_patch(ax1)
    ax1.plot(t_fine, traj.payload, color=C_POS, lw=1.6, label="payload x(t)")
    ax1.plot(t_fine, traj.trolley, color=C_CMD, lw=1.0, ls="--", label="trolley $x_i(t)$")
    ax1.plot(r.trace.t[r.trace.t <= r.lock.time], r.trace.measured[r.trace.t <= r.lock.time], ".", color=C_EST,
             ms=3, label="samples fed to the estimator (100 Hz)")
    ax1.axhline(X_F, color="k", lw=0.6, alpha=0.5)
    ax1.set_ylabel("position [mm]")
    ax1.set_title("Paper Fig. 2: identify-then-shape on the linear crane model "
                  "($\\omega_n=2\\pi$, $\\zeta=0.1$, $x_f$=600 mm)")
    ax1.legend(loc="lower right")
    window_patch(ax2, label=False)
    ax2.plot(t_fine, sched.velocity(t_fine), color=C_CMD, lw=1.2, drawstyle="steps-post",
             label="trolley velocity command")
    ax2.plot(t_fine, traj.payload_velocity, color=C_VEL, lw=1.6, label="payload velocity")
    for s in sched.switch_times:
        ax2.axvline(s, color="k", lw=0.5, alpha=0.3)
    ax2.set_xlabel("time [s]")
    ax2.set_ylabel("velocity [mm/s]")
    ax2.legend(loc="upper right")
    ax2.text(0.01, 0.04, "locked at %.2f s: $\\hat\\omega_n$=%.5f, $\\hat\\zeta$=%.5f, $\\hat T$=%.4f s; "
             "residual swing %.1e mm" % (r.lock.time, est.wn, est.zeta, f_est.T, r.residual_amplitude),
             transform=ax2.transAxes, fontsize=7.5)
    fig.tight_layout()
    fig.savefig(args.outdir / "fig2_paper_simulation.png")
    plt.close(fig)

    # ---- 2. estimates over time (Fig. 3) ----------------------------------------------
    # The shaper's estimator at 100 Hz (until the lock), a dense 1 kHz run of the same
    # estimator on the step response, and the paper-level trapezoid estimator.
    step = swayless.Profile([1e6], [K * V_MAX])
    t_dense = np.arange(0, 501) / 1000.0
    x_dense = swayless.LinearModePlant(WN, ZETA).follow(step, t_dense).payload
    dense = swayless.AlgebraicEstimator(step="velocity", magnitude=K * V_MAX).run(t_dense, x_dense)
    t100 = np.arange(0, 51) / RATE
    x100 = swayless.LinearModePlant(WN, ZETA).follow(step, t100).payload
    trap_wn, trap_zeta = trapezoid_estimates(t100, x100, K * V_MAX)
    i45 = int(round(0.45 * RATE))
    print("  trapezoid-cascade estimator at t = 0.45 s: wn = %.4f (%.2e), zeta = %.4f (%.2e)" % (
        trap_wn[i45], abs(trap_wn[i45] / WN - 1), trap_zeta[i45], abs(trap_zeta[i45] / ZETA - 1)))
    # eq. 21 at the lock, noise-free, at three rates: the integration error alone
    # (the table of README.md and docs/math.md)
    print("Noise-free eq. 21 at the lock (last sample at t <= 0.45 s): relative error of wn / zeta")
    for rate in (48.0, 100.0, 300.0):
        tk = np.arange(int(math.floor(0.45 * rate + 1e-9)) + 1) / rate
        xk, _, _ = swayless.velocity_step_response(tk, WN, ZETA, K * V_MAX)  # eqs. 15-16, closed form
        cubic = swayless.AlgebraicEstimator(step="velocity", magnitude=K * V_MAX).run(tk, xk)
        tw, tz = trapezoid_estimates(tk, xk, K * V_MAX)
        print("  %3.0f Hz, lock %.4f s: swayless %.1e / %.1e   trapezoid cascade %.1e / %.1e" % (
            rate, tk[-1], abs(cubic.wn[-1] / WN - 1), abs(cubic.zeta[-1] / ZETA - 1), abs(tw[-1] / WN - 1),
            abs(tz[-1] / ZETA - 1)))
    tr = r.trace
    ok = (tr.status == swayless.EstimateStatus.valid) & (tr.t <= r.lock.time + 1e-9)

    fig, axes = plt.subplots(3, 1, figsize=(7.5, 6.4), sharex=True)
    ax = axes[0]
    window_patch(ax)
    ax.axhline(WN, color=C_TRUE, lw=0.8, ls=":", label="true $\\omega_n = 2\\pi$")
    ax.plot(t_dense[dense.valid], dense.wn[dense.valid], color=C_POS, lw=1.2, label="swayless pointwise, 1 kHz")
    ax.plot(tr.t[ok], tr.wn[ok], "o", color=C_EST, ms=3.5, label="swayless pointwise (eq. 21), 100 Hz")
    ax.plot(t100, trap_wn, "s-", color=C_TRAP, ms=2.5, lw=0.8, label="trapezoid cascade, 100 Hz (paper's level)")
    ax.set_ylabel("$\\hat\\omega_n$ [rad/s]")
    ax.set_ylim(5.0, 7.5)
    ax.legend(loc="upper right", ncol=2)
    ax.set_title("Paper Fig. 3: estimates and condition number of $\\mathcal{B}$ (eq. 21b)")
    ax = axes[1]
    window_patch(ax, label=False)
    ax.axhline(ZETA, color=C_TRUE, lw=0.8, ls=":", label="true $\\zeta = 0.1$")
    ax.plot(t_dense[dense.valid], dense.zeta[dense.valid], color=C_POS, lw=1.2)
    ax.plot(tr.t[ok], tr.zeta[ok], "o", color=C_EST, ms=3.5)
    ax.plot(t100, trap_zeta, "s-", color=C_TRAP, ms=2.5, lw=0.8)
    ax.set_ylim(0.0, 0.2)
    ax.set_ylabel("$\\hat\\zeta$")
    ax.legend(loc="upper right")
    ax = axes[2]
    window_patch(ax, label=False)
    finite = np.isfinite(dense.condition)
    ax.semilogy(t_dense[finite], dense.condition[finite], color=C_POS, lw=1.2)
    okc = np.isfinite(tr.condition) & (tr.t <= r.lock.time + 1e-9)
    ax.semilogy(tr.t[okc], tr.condition[okc], "o", color=C_EST, ms=3.5)
    ax.set_ylabel("cond($\\mathcal{B}$)")
    ax.set_xlabel("time since the step [s]")
    ax.set_xlim(0, 0.5)
    fig.tight_layout()
    fig.savefig(args.outdir / "fig3_estimates.png")
    plt.close(fig)

    # ---- 3. |G(jw)| (Fig. 9) ----------------------------------------------------------
    w = np.linspace(0.01, 40, 4000)

    def db(g):
        return 20 * np.log10(np.maximum(np.abs(g), 1e-6))

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(9, 3.8))
    f_cf = swayless.design_tdf(EXP_WN_TRUE, 0.0, K)
    f_ar = swayless.design_tdf(EXP_WN_EST, 0.0, K)
    ax1.plot(w, db(f_cf.frequency_response(w)), color=C_TRUE, lw=1.2,
             label="closed form, $\\omega_n$ = %.3f rad/s" % EXP_WN_TRUE)
    ax1.plot(w, db(f_ar.frequency_response(w)), color=C_EST, lw=1.2, ls="--",
             label="ArUco estimate, $\\hat\\omega_n$ = %.3f rad/s" % EXP_WN_EST)
    ax1.set_title("Paper Fig. 9: experiment filters ($\\zeta$ = 0, K = 0.25)")
    ax1.set_xlabel("$\\omega$ [rad/s]")
    ax1.set_ylabel("$|G(j\\omega)|$ [dB]")
    ax1.set_ylim(-60, 5)
    ax1.legend(loc="lower right")
    f_trap = swayless.design_tdf(PAPER_EST["wn"], PAPER_EST["zeta"], K)
    ax2.plot(w, db(true.frequency_response(w)), color=C_TRUE, lw=2.2, alpha=0.5, label="closed form (true mode)")
    ax2.plot(w, db(f_est.frequency_response(w)), color=C_EST, lw=1.0, ls="--", label="swayless estimate")
    ax2.plot(w, db(f_trap.frequency_response(w)), color=C_TRAP, lw=1.0, ls="-.", label="paper's estimate")
    ax2.set_title("Simulation II-B filters ($\\omega_n = 2\\pi$, $\\zeta$ = 0.1)")
    ax2.set_xlabel("$\\omega$ [rad/s]")
    ax2.set_ylim(-60, 5)
    ax2.set_xlim(0, 20)
    ax2.legend(loc="lower right")
    ax2.text(0.03, 0.05, "$|G|$ is not zero on the $j\\omega$ axis\nfor $\\zeta > 0$: the zeros sit at the poles\n"
             "$-\\zeta\\omega_n \\pm j\\omega_d$", transform=ax2.transAxes, fontsize=7.5)
    fig.tight_layout()
    fig.savefig(args.outdir / "fig9_filter_magnitude.png")
    plt.close(fig)

    # ---- 4. residual vibration (sensitivity) --------------------------------------------
    ratio = np.linspace(0.0, 2.5, 1001)
    fig, ax = plt.subplots(figsize=(7.5, 3.8))
    for gain, style, label in [(0.5, "-", "K = 1/2 (ZV, shortest)"), (0.25, "-", "K = 1/4 (ZVD, most robust)"),
                               (0.1, "--", "K = 0.1")]:
        f = swayless.design_tdf(1.0, 0.0, gain)
        ax.plot(ratio, f.residual_vibration(ratio, 0.0), style, lw=1.4, label=label)
    f = swayless.design_tdf(WN, ZETA, K)
    ax.plot(ratio, swayless.residual_vibration_curve(f, ratio * WN, ZETA), ":", color="k", lw=1.4,
            label="K = 1/4 designed for $\\zeta$ = 0.1 (mode $\\zeta$ = 0.1)")
    e_ratio = EXP_WN_TRUE / EXP_WN_EST
    v_exp = swayless.design_tdf(EXP_WN_EST, 0.0, K).residual_vibration(EXP_WN_TRUE, 0.0)
    ax.axvline(e_ratio, color=C_EST, lw=0.8)
    ax.annotate("paper experiment: true / estimated $\\omega_n$ = %.3f\n$\\rightarrow$ V = %.1f %% for ZVD" % (
        e_ratio, 100 * v_exp), xy=(e_ratio, v_exp), xytext=(1.5, 0.16), fontsize=7.5,
        bbox=dict(boxstyle="round", fc="white", ec="0.7", lw=0.5),
        arrowprops=dict(arrowstyle="->", lw=0.7, color=C_EST))
    ax.axhline(0.05, color="gray", lw=0.6, ls="--")
    ax.text(2.45, 0.065, "5 %", ha="right", fontsize=7.5, color="gray")
    ax.set_xlabel("mode frequency / design frequency  $\\omega / \\omega_n$")
    ax.set_ylabel("residual vibration V (1 = unshaped step)")
    ax.set_title("Sensitivity of the TDF family (eq. 2, 6, 8) to a frequency error")
    ax.set_ylim(0, 1.05)
    ax.set_xlim(0, 2.5)
    ax.legend(loc="upper left")
    fig.tight_layout()
    fig.savefig(args.outdir / "sensitivity.png")
    plt.close(fig)
    print("Experiment III-B: ZVD filter designed at %.3f rad/s leaves V = %.2f %% at the true %.3f rad/s" % (
        EXP_WN_EST, 100 * v_exp, EXP_WN_TRUE))

    # ---- 5. crane maneuver on the nonlinear pendulum ------------------------------------
    # Section III-B rig: L = g / wn^2 = 53.7 cm; camera at 300 Hz with 0.5 mm noise and
    # 10 % timing jitter; zeta assumed 0 (known-damping estimator, as in the paper).
    wn_p, zeta_p = EXP_WN_TRUE, 0.002
    rt = swayless.simulate_maneuver("pendulum", wn_p, zeta_p, K=K, v_max=V_MAX, distance=X_F, window=WINDOW,
                                    sample_rate=300, noise=0.5, interval_jitter=0.1, seed=3, known_damping=0.0)
    cases = [
        ("pulse", swayless.pulse(X_F, V_MAX), "#7f7f7f", "-"),
        ("TDF at the paper's estimate 3.779 rad/s",
         swayless.staircase(swayless.design_tdf(EXP_WN_EST, 0.0, K), X_F, V_MAX), C_TRAP, "-"),
        ("closed-form TDF at the true $\\omega_n$",
         swayless.staircase(swayless.design_tdf(wn_p, 0.0, K), X_F, V_MAX), C_POS, "-"),
        ("real-time shaper (swayless, $\\hat\\omega_n$ = %.3f)" % rt.lock.estimate.wn, rt.schedule, C_EST, "--"),
    ]
    t_end = 12.0
    t_fine = np.linspace(0, t_end, 12001)
    fig, axes = plt.subplots(3, 1, figsize=(7.5, 7.6), gridspec_kw=dict(height_ratios=[1, 1.3, 1]))
    print("Crane maneuver on the pendulum (wn = %.3f rad/s, L = %.1f mm, 300 Hz, noise 0.5 mm):" % (
        wn_p, swayless.PendulumPlant(wn_p, zeta_p).length))
    pulse_amp = None
    for name, prof, color, ls in cases:
        tj = swayless.PendulumPlant(wn_p, zeta_p).follow(prof, t_fine)
        res = swayless.residual_amplitude(swayless.PendulumPlant(wn_p, zeta_p), prof, observe=8.0)
        pulse_amp = pulse_amp or res
        lw = 1.5 if ls == "--" else 1.1
        axes[0].plot(t_fine, prof.velocity(t_fine), color=color, lw=lw, ls=ls, label=name)
        axes[1].plot(t_fine, tj.relative, color=color, lw=lw, ls=ls,
                     label="%s: residual %.3g mm" % (name.split(" (")[0], res))
        # IMU-like log of the angular velocity: 50 Hz for 20 s after the move (paper Fig. 8: 48 Hz, 10 s)
        t_imu = prof.duration + 0.5 + np.arange(1000) / 50.0
        imu = swayless.PendulumPlant(wn_p, zeta_p).follow(prof, t_imu).angular_velocity
        f, a = swayless.amplitude_spectrum(imu, 50.0, remove_mean=True)
        axes[2].semilogy(f, np.maximum(a, 1e-12), color=color, lw=lw, ls=ls)
        print("  %-45s residual swing %8.3f mm (%5.1f %% less than the pulse), move ends %.3f s" % (
            name.replace("$", "").replace("\\", ""), res, 100 * (1 - res / pulse_amp), prof.duration))
    print("  real-time shaper: locked wn = %.4f rad/s at t = %.3f s (rel. error %.2e), end %.3f s, residual %.3f mm"
          % (rt.lock.estimate.wn, rt.lock.time, abs(rt.lock.estimate.wn / wn_p - 1), rt.end_time,
             rt.residual_amplitude))
    axes[0].set_ylabel("trolley velocity [mm/s]")
    axes[0].set_title("600 mm crane move, nonlinear pendulum L = 53.7 cm; shaper fed at 300 Hz, 0.5 mm noise")
    axes[0].legend(loc="upper right", fontsize=7)
    axes[0].set_xlim(0, t_end)
    axes[1].set_ylabel("swing $x - x_i$ [mm]")
    axes[1].set_xlabel("time [s]")
    axes[1].set_xlim(0, t_end)
    axes[1].legend(loc="lower right", fontsize=7)
    axes[2].set_xlim(0, 3)
    axes[2].set_xlabel("frequency [Hz]")
    axes[2].set_ylabel("|$\\dot\\theta$| [rad/s]")
    axes[2].set_title("Amplitude spectrum of the residual angular velocity (50 Hz, 20 s after the move; cf. Fig. 8)")
    axes[2].set_ylim(1e-6, 1)
    fig.tight_layout()
    fig.savefig(args.outdir / "crane_maneuver.png")
    plt.close(fig)

    print("Figures written to %s" % args.outdir)
    return 0


if __name__ == "__main__":
    sys.exit(main())
