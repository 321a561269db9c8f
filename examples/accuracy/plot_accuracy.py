#!/usr/bin/env python3
"""Figures of the accuracy study (docs/accuracy.md) from the CSV of accuracy_study.

    /usr/bin/python3 examples/accuracy/plot_accuracy.py CSV [--out-dir docs/figures]

writes accuracy_wn_std.png (std of ω̂ vs σ, one panel per rate, ζ = 0.01, with the
CRLB), accuracy_zeta_std.png (the same for ζ̂) and accuracy_efficiency.png
(std(ω̂)/CRLB for every ζ of the grid).
"""
import argparse
import csv
import math
import os
import sys


def _ensure_matplotlib():
    # The first python3 on PATH may lack numpy/matplotlib; Debian's has them.
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        alt = "/usr/bin/python3"
        if os.path.exists(alt) and os.path.realpath(sys.executable) != os.path.realpath(alt):
            os.execv(alt, [alt] + sys.argv)
        raise


_ensure_matplotlib()
import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

METHODS = [
    # name, label, colour, marker
    ("pointwise_eq21", "pointwise eq. 21 (paper)", "tab:red", "o"),
    ("refined", "swayless refined (ζ fitted)", "tab:blue", "s"),
    ("refined_zeta_known", "swayless refined, ζ KNOWN", "tab:green", "^"),
    ("rls_arx2", "RLS ARX(2)", "tab:purple", "v"),
    ("fft_peak", "FFT peak", "tab:orange", "D"),
]


def load(path):
    rows = []
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            for k, v in r.items():
                if k in ("scenario", "method", "invalid_statuses"):
                    continue
                try:
                    r[k] = float(v)
                except ValueError:
                    r[k] = math.nan
            rows.append(r)
    return rows


def grid(rows, method, rate, zeta):
    sel = [r for r in rows if r["scenario"] == "grid" and r["method"] == method and r["rate_hz"] == rate
           and r["zeta"] == zeta and r["sigma_mm"] > 0]
    return sorted(sel, key=lambda r: r["sigma_mm"])


def usable(r, max_invalid=0.5):
    """A point is drawn only if at least half of the runs gave an estimate."""
    return r["invalid_fraction"] <= max_invalid and math.isfinite(r["wn_std"])


def values(rows, key):
    return [r[key] for r in rows]


def fig_std(rows, rates, zeta, quantity, out):
    key, crlb_key = ("wn_std", "crlb_wn") if quantity == "wn" else ("zeta_std", "crlb_zeta")
    fig, axes = plt.subplots(1, len(rates), figsize=(4.6 * len(rates), 4.4), sharey=True, squeeze=False)
    axes = axes[0]
    for ax, rate in zip(axes, rates):
        ref = grid(rows, "refined", rate, zeta)
        if not ref:
            continue
        sig = values(ref, "sigma_mm")
        ax.plot(sig, values(ref, crlb_key), "k-", lw=5, alpha=0.22, label="CRLB, (ωn, ζ) unknown", zorder=1)
        if quantity == "wn":
            known = grid(rows, "refined_zeta_known", rate, zeta)
            ax.plot(sig, values(known, "crlb_wn"), "k--", lw=5, alpha=0.22, label="CRLB, ζ known", zorder=1)
        notes = []
        for name, label, colour, marker in METHODS:
            if quantity == "zeta" and name in ("refined_zeta_known", "fft_peak"):
                continue  # ζ is not estimated
            sel = grid(rows, name, rate, zeta)
            pts = [r for r in sel if usable(r)]
            missing = [r["sigma_mm"] for r in sel if not usable(r)]
            if name == "fft_peak" and pts:
                bias = sum(r["wn_bias"] for r in pts) / len(pts)
                notes.append(f"FFT peak: bias {bias:+.1f} rad/s (ω̂ ≈ {4.273 + bias:.1f}), not visible in a std")
            if name == "rls_arx2":
                if missing:
                    notes.append(f"RLS: no estimate (real poles) in > 50 % of runs for σ ≥ {min(missing):g} mm")
                for r in pts:
                    b = r["wn_bias"] if quantity == "wn" else r["zeta_bias"]
                    notes.append(f"RLS at σ = {r['sigma_mm']:g}: bias {b:+.2g}, "
                                 f"{100 * r['invalid_fraction']:.0f} % without estimate")
            if not pts:
                continue
            ax.plot(values(pts, "sigma_mm"), values(pts, key), color=colour, marker=marker, ms=6, lw=1.4,
                    label=label, zorder=3)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_title(f"{rate:g} Hz ({int(ref[0]['samples'])} samples to 0.6 s)")
        ax.set_xlabel("measurement noise σ (mm)")
        ax.grid(True, which="both", alpha=0.25)
        ax.set_xticks(sig)
        ax.set_xticklabels([f"{s:g}" for s in sig])
        if notes:
            ax.text(0.97, 0.03, "\n".join(notes), transform=ax.transAxes, va="bottom", ha="right", fontsize=7.5,
                    bbox=dict(boxstyle="round", fc="white", ec="0.8", alpha=0.9))
    axes[0].set_ylabel("std of ω̂ (rad/s)" if quantity == "wn" else "std of ζ̂")
    lo, hi = axes[0].get_ylim()
    axes[0].set_ylim(lo / 4, hi)  # room for the notes below the curves
    handles, labels = [], []
    for ax in axes:  # union over panels (a method may be missing from one)
        for h, l in zip(*ax.get_legend_handles_labels()):
            if l not in labels:
                handles.append(h)
                labels.append(l)
    fig.legend(handles, labels, loc="lower center", ncol=4, fontsize=8.5, frameon=False)
    what = "ω̂" if quantity == "wn" else "ζ̂"
    fig.suptitle(f"Spread of {what} at lock (t = 0.6 s), ωn = 4.273 rad/s, ζ = {zeta:g}, V = 60 mm/s "
                 f"({int(ref[0]['runs'])} runs per point)", fontsize=11)
    fig.tight_layout(rect=(0, 0.12, 1, 0.95))
    fig.savefig(out, dpi=130)
    plt.close(fig)
    print("wrote", out)


def fig_efficiency(rows, rates, zetas, out):
    fig, axes = plt.subplots(1, len(zetas), figsize=(4.6 * len(zetas), 4.2), sharey=True, squeeze=False)
    axes = axes[0]
    styles = {"pointwise_eq21": ("tab:red", "o"), "refined": ("tab:blue", "s"),
              "refined_zeta_known": ("tab:green", "^")}
    dashes = {rates[i]: ls for i, ls in enumerate(["-", "--", ":", "-."][: len(rates)])}
    for ax, zeta in zip(axes, zetas):
        for name, label, _, _ in METHODS[:3]:
            colour, marker = styles[name]
            for rate in rates:
                sel = [r for r in grid(rows, name, rate, zeta) if usable(r)]
                if not sel:
                    continue
                ax.plot(values(sel, "sigma_mm"), values(sel, "wn_std_over_crlb"), color=colour, marker=marker,
                        ls=dashes[rate], ms=5, lw=1.3, label=f"{label}, {rate:g} Hz")
        ax.axhline(1.0, color="k", lw=1, alpha=0.5)
        ax.axhline(1.25, color="k", lw=0.8, ls=":", alpha=0.5)
        ax.set_xscale("log")
        ax.set_title(f"ζ = {zeta:g}")
        ax.set_xlabel("measurement noise σ (mm)")
        ax.grid(True, which="both", alpha=0.25)
        sig = sorted({r["sigma_mm"] for r in rows if r["scenario"] == "grid" and r["sigma_mm"] > 0})
        ax.set_xticks(sig)
        ax.set_xticklabels([f"{s:g}" for s in sig])
    axes[0].set_ylabel("std(ω̂) / CRLB")
    axes[0].set_ylim(0, None)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=3, fontsize=8, frameon=False)
    fig.suptitle("Efficiency of ω̂ against its own CRLB (ζ known: 1-parameter bound); 1 = efficient, dotted = 1.25", fontsize=11)
    fig.tight_layout(rect=(0, 0.15, 1, 0.95))
    fig.savefig(out, dpi=130)
    plt.close(fig)
    print("wrote", out)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("csv", help="CSV written by accuracy_study")
    ap.add_argument("--out-dir", default="docs/figures")
    ap.add_argument("--zeta", type=float, default=0.01, help="plant ζ of the std figures (default 0.01)")
    a = ap.parse_args()
    rows = load(a.csv)
    g = [r for r in rows if r["scenario"] == "grid"]
    if not g:
        sys.exit("no grid rows in " + a.csv)
    rates = sorted({r["rate_hz"] for r in g})
    zetas = sorted({r["zeta"] for r in g})
    os.makedirs(a.out_dir, exist_ok=True)
    fig_std(rows, rates, a.zeta, "wn", os.path.join(a.out_dir, "accuracy_wn_std.png"))
    fig_std(rows, rates, a.zeta, "zeta", os.path.join(a.out_dir, "accuracy_zeta_std.png"))
    fig_efficiency(rows, rates, zetas, os.path.join(a.out_dir, "accuracy_efficiency.png"))


if __name__ == "__main__":
    main()
