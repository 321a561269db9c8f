#!/usr/bin/env python3
"""Pixel locking of the marker tracker: error against the marker's sub-pixel phase.

Runs aruco_pixel_locking (built with the examples: clean frames of the independent
renderer, the marker swept across one pixel in 1/20-px steps) and plots the error of
the corner centre and of the refined (aligned) centre against the phase.

    python3 examples/aruco/plot_pixel_locking.py build/examples/aruco/aruco_pixel_locking \
        --out docs/figures/pixel_locking.png

A CSV written by aruco_pixel_locking can be given instead of the program (--csv).
"""
import argparse
import csv
import io
import subprocess
import sys


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("program", nargs="?", help="path of aruco_pixel_locking")
    ap.add_argument("--csv", help="read this CSV instead of running the program")
    ap.add_argument("--out", default="docs/figures/pixel_locking.png")
    a = ap.parse_args()
    if a.csv:
        text = open(a.csv).read()
    elif a.program:
        run = subprocess.run([a.program], capture_output=True, text=True, check=True)
        text = run.stdout
        sys.stderr.write(run.stderr)
    else:
        ap.error("give the program or --csv")
    rows = list(csv.DictReader(io.StringIO(text)))
    phase = [float(r["phase_px"]) for r in rows]
    corner = [float(r["corner_error_px"]) for r in rows]
    refined = [float(r["refined_error_px"]) for r in rows]

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pp = lambda e: max(e) - min(e)
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    ax.plot(phase, corner, "o-", label=f"corners (diagonal intersection): {pp(corner):.3f} px p-p")
    ax.plot(phase, refined, "s-", label=f"refined (aligned region): {pp(refined):.3f} px p-p")
    ax.axhspan(-0.015, 0.015, color="0.9", zorder=0, label="±0.015 px (0.03 px p-p target)")
    ax.set_xlabel("sub-pixel phase of the marker centre [px]")
    ax.set_ylabel("error of the image column [px]\n(mean over the sweep removed)")
    ax.set_title("Pixel locking, clean 848×100 frames, 40 px marker")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(a.out, dpi=120)
    print(f"wrote {a.out}: corners {pp(corner):.4f} px, refined {pp(refined):.4f} px peak to peak")


if __name__ == "__main__":
    main()
