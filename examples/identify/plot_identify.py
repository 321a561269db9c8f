#!/usr/bin/env python3
"""The figure of crane_identify --plot: the measured swing, the fitted model over
it, the residual and the trolley position, from the table crane_identify writes
(columns t, measured, trolley, model, residual; model and residual empty outside
the fitted window or without a valid fit).

    plot_identify.py TABLE.csv OUT.png [--title TEXT] [--measured-label TEXT]

crane_identify runs it with the python found at configure time; on failure the
last line on stderr says why (crane_identify quotes it).
"""
import argparse
import sys


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("table")
    parser.add_argument("out")
    parser.add_argument("--title", default="")
    parser.add_argument("--measured-label", default="measured")
    args = parser.parse_args()

    try:
        import numpy as np
        import matplotlib
    except ImportError as e:
        sys.exit(f"plot_identify.py: error: {sys.executable} lacks numpy or matplotlib ({e})")
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = np.genfromtxt(args.table, delimiter=",", names=True, dtype=float)
    data = np.atleast_1d(data)
    t, measured, trolley = data["t"], data["measured"], data["trolley"]
    model, residual = data["model"], data["residual"]
    fitted = np.isfinite(model)

    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(9, 7.5),
                             gridspec_kw={"height_ratios": [3, 1.3, 1.3]})
    ax = axes[0]
    ax.plot(t, measured, ".", ms=2.5, color="tab:gray", label=args.measured_label)
    if fitted.any():
        ax.plot(t[fitted], model[fitted], "-", lw=1.4, color="tab:blue", label="fitted model")
        t0, t1 = t[fitted][0], t[fitted][-1]
        for a in axes:
            a.axvspan(t0, t1, color="tab:blue", alpha=0.05, lw=0)
    ax.set_ylabel("payload relative\nto trolley [mm]")
    ax.legend(loc="upper right", fontsize=8)
    ax.grid(alpha=0.3)
    if args.title:
        ax.set_title(args.title, fontsize=9)

    ax = axes[1]
    if fitted.any():
        ax.plot(t[fitted], residual[fitted], ".", ms=2, color="tab:red")
        rms = float(np.sqrt(np.mean(residual[fitted] ** 2)))
        ax.axhline(0, color="k", lw=0.6)
        ax.text(0.01, 0.95, f"rms {rms:.3g}", transform=ax.transAxes, va="top", fontsize=8)
    else:
        ax.text(0.5, 0.5, "no valid fit", transform=ax.transAxes, ha="center", va="center")
    ax.set_ylabel("residual")
    ax.grid(alpha=0.3)

    ax = axes[2]
    ax.plot(t, trolley, "-", lw=1.2, color="tab:green")
    ax.set_ylabel("trolley [mm]")
    ax.set_xlabel("t [s]")
    ax.grid(alpha=0.3)

    fig.tight_layout()
    fig.savefig(args.out, dpi=110)


if __name__ == "__main__":
    try:
        main()
    except SystemExit:
        raise
    except Exception as e:  # one line for crane_identify to quote
        sys.exit(f"plot_identify.py: error: {type(e).__name__}: {e}")
