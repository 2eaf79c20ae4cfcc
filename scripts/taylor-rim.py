#!/usr/bin/env python3
"""The rim of a Taylor bar's impact face, from a run's final.csv (issue 9; docs/scenes.md,
"Why the SPH rim runs out").

For the outermost particles it prints where each started (its reference radius and layer,
from x - u), the hoop log strain of its move outwards, ln(r / r0), beside its effective
plastic strain, and how many neighbours it has within the kernel's support now against at
t = 0. An isochoric hoop stretch ln(r / r0) = e alone needs an effective strain of at
least e, so a rim particle whose plastic strain is well below its hoop strain moved out
without its velocity gradient seeing the stretch.

    python3 scripts/taylor-rim.py OUT_DIR [--h-over-dx 1.3] [--count 40] [--every 4]

OUT_DIR is a `calor run` output folder of a bar along z on a wall at z = 0 (taylor-bar,
taylor-bar-jc). Needs numpy.
"""
import argparse
import csv
import math
import os
import sys

try:
    import numpy as np
except ImportError:
    sys.exit("taylor-rim: needs numpy (pip install numpy)")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out", help="a calor run output folder (its final.csv)")
    ap.add_argument("--h-over-dx", type=float, default=1.3,
                    help="the run's sph.h_over_dx (support 2h); default 1.3")
    ap.add_argument("--count", type=int, default=40, help="how many outermost particles")
    ap.add_argument("--every", type=int, default=4,
                    help="print every k-th of them (the lattice's symmetry repeats rows)")
    a = ap.parse_args()
    path = os.path.join(a.out, "final.csv")
    try:
        rows = list(csv.DictReader(open(path)))
    except OSError as e:
        sys.exit(f"taylor-rim: cannot read {path}: {e.strerror}")
    need = {"x", "y", "z", "ux", "uy", "uz", "dx", "plastic_strain"}
    if not rows or not need <= set(rows[0]):
        sys.exit(f"taylor-rim: {path} lacks the columns {sorted(need)}")
    x = np.array([[float(r[k]) for k in "xyz"] for r in rows])
    x0 = x - np.array([[float(r["u" + k]) for k in "xyz"] for r in rows])
    ep = np.array([float(r["plastic_strain"]) for r in rows])
    dx = float(rows[0]["dx"])
    support = 2.0 * a.h_over_dx * dx
    r = np.hypot(x[:, 0], x[:, 1])
    r0 = np.hypot(x0[:, 0], x0[:, 1])

    def within(p, i):
        d = np.linalg.norm(p - p[i], axis=1)
        return set(np.nonzero((d < support) & (d > 0))[0].tolist())

    print(f"{a.out}: {len(rows)} particles, dx {dx * 1e3:g} mm, support {support * 1e3:.3g} mm")
    print("  r mm   z mm | r0 mm layer | ep    ln(r/r0) | neighbours now / t=0 / kept")
    for i in np.argsort(-r)[: a.count : a.every]:
        now, then = within(x, i), within(x0, i)
        layer = round(x0[i, 2] / dx - 0.5)
        print(f"  {r[i] * 1e3:5.2f} {x[i, 2] * 1e3:5.2f} | {r0[i] * 1e3:5.2f} L{layer:<3d} |"
              f" {ep[i]:.2f}  {math.log(r[i] / r0[i]):.2f}     | {len(now)} / {len(then)} /"
              f" {len(now & then)}")


if __name__ == "__main__":
    try:
        main()
    except BrokenPipeError:
        # The reader (`| head`) closed the pipe: not an error of this script.
        sys.stderr.close()
        sys.exit(0)
