#!/usr/bin/env python3
"""Writes the seed inputs of the fuzz targets (deterministic; run from anywhere).

    tests/fuzz/make_seeds.py            # (re)writes tests/fuzz/corpus/<target>/seed-*

The seeds only give libFuzzer long, well-formed starting points for every mode
selected by the first byte (see the targets' file comments); the bytes after it
are random but mostly "regular sample" bytes, so that moves run to the end.
Inputs found by fuzzing that are worth keeping as regressions go next to them
(under any other name); inputs that still crash belong in tests/fuzz/crashes-found/.
"""
import pathlib
import random

HERE = pathlib.Path(__file__).resolve().parent


def body(rng, n, regular=0.9):
    """n bytes: sample bytes mostly < 192 (regular frames), the rest anything."""
    return bytes(rng.randrange(192) if rng.random() < regular else rng.randrange(256) for _ in range(n))


def write(target, name, data):
    d = HERE / "corpus" / target
    d.mkdir(parents=True, exist_ok=True)
    (d / f"seed-{name}").write_bytes(data)


def main():
    rng = random.Random(20240601)
    # fuzz_shaper, first byte: bit 0 float, bits 1-3 tail (0 clean, 5 lost frames, 7 stop), bits 4-5 style
    for scalar in (0, 1):
        for style in (0, 1, 2):
            for tail in (0, 5, 7):
                for length, regular in ((64, 0.9), (1000, 0.98)):
                    first = scalar | (tail << 1) | (style << 4)
                    name = f"{'float' if scalar else 'double'}-style{style}-tail{tail}-{length}"
                    write("fuzz_shaper", name, bytes([first]) + body(rng, length, regular))
    # fuzz_estimators, first byte: bits 0-1 the part (algebraic, refined, tdf, profiles), bit 2 float
    for part, pname in enumerate(("algebraic", "refined", "tdf", "profiles")):
        for scalar in (0, 1):
            lengths = (16, 64) if part >= 2 else (64, 400, 1200)
            for length in lengths:
                first = part | (scalar << 2)
                name = f"{pname}-{'float' if scalar else 'double'}-{length}"
                write("fuzz_estimators", name, bytes([first]) + body(rng, length, 0.95))


if __name__ == "__main__":
    main()
