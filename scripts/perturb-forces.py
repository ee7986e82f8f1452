#!/usr/bin/env python3
"""Copies every true frame below ROOT (the `truth` folders `photonet validate --ensemble --keep`
writes) into OUT with each disk's force perturbed by Gaussian noise, f + sigma * <f> * N(0, 1)
(<f> the frame's mean force, negative results clipped at 0), so that `photonet analyze OUT` shows
what per-disk errors of that size alone do to S_max, f_p, phi and D_f.

    scripts/perturb-forces.py ROOT OUT SIGMA SEED
"""
import csv
import pathlib
import random
import shutil
import statistics
import sys


def main(root, out, sigma, seed):
    rng = random.Random(seed)
    root, out = pathlib.Path(root), pathlib.Path(out)
    frames = [f.parent for f in root.rglob("frame.json") if f.parent.name == "truth"]
    if not frames:
        sys.exit(f"error: {root}: no truth frames below it")
    for frame in frames:
        target = out / frame.relative_to(root)
        target.mkdir(parents=True, exist_ok=True)
        for f in frame.iterdir():
            if f.is_file() and f.name != "particles.csv":
                shutil.copy(f, target / f.name)
        with open(frame / "particles.csv", newline="") as f:
            rows = list(csv.reader(f))
        head, body = rows[0], rows[1:]
        k = head.index("force")
        mean = statistics.fmean(float(r[k]) for r in body)
        for r in body:
            r[k] = repr(max(0.0, float(r[k]) + sigma * mean * rng.gauss(0.0, 1.0)))
        with open(target / "particles.csv", "w", newline="") as f:
            csv.writer(f).writerows([head] + body)


if __name__ == "__main__":
    if len(sys.argv) != 5:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2], float(sys.argv[3]), int(sys.argv[4]))
