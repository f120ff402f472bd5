#!/usr/bin/python3
"""Accuracy of the sample points that spread a particle over cells on the mesh-locate path
(coupling.locate = "mesh", coupling.samples, docs/coupling-mesh.md).  Each of the n points of the
set (tribocoupler/grid.py sample_points, the solver's own set) carries V_p / n to the cell it is
in.  On a uniform grid of cell size h, for random particle positions, the error is
sum over cells |V_cell - V_exact| / V_p (the fraction of the particle's volume in wrong cells:
0 exact, 2 all of it in cells it does not touch); V_exact: a 48^3 midpoint sampling of the
particle's bounding cube (1e-4 of V_p).  The divided model of the uniform-grid path
(tribocoupler/grid.py deposit_weights) is printed for comparison.

  bench/coupling_samples.py [--positions 200] [--csv docs/coupling-samples.csv]
"""
import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "cfd-coupler"))
from tribocoupler.argtypes import integer  # noqa: E402
from tribocoupler.grid import SAMPLE_SETS, Grid, deposit_weights, sample_points  # noqa: E402

N = 9   # cells per axis of the test box (the particle in the middle cell)


def flat(ijk):
    return (ijk[..., 2] * N + ijk[..., 1]) * N + ijk[..., 0]


def exact_cells(x, r, h, m=48):
    """Volume of the sphere (centre x, radius r) in each cell of the N^3 grid of size h."""
    s = (np.arange(m) + 0.5) / m * 2 * r - r
    X, Y, Z = np.meshgrid(s, s, s, indexing="ij")
    inside = X ** 2 + Y ** 2 + Z ** 2 <= r * r
    p = np.stack([X[inside], Y[inside], Z[inside]], axis=1) + x
    v = np.bincount(flat(np.floor(p / h).astype(int)), minlength=N ** 3).astype(float)
    return v / v.sum() * (4 / 3 * np.pi * r ** 3)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--positions", type=integer, default=200)
    ap.add_argument("--csv", default="")
    a = ap.parse_args()
    rng = np.random.default_rng(10007)
    ratios = (0.5, 1.0, 2.0, 4.0)
    print("mean error (fraction of V_p in wrong cells) against h/d, cell size over diameter")
    print("samples  " + "  ".join(f"h/d={q:<4}" for q in ratios))
    res = {}
    for q in ratios:
        r, h = 0.5, q
        xs = rng.uniform(4 * h, 5 * h, (a.positions, 3))
        ref = np.array([exact_cells(x, r, h) for x in xs])
        vp = 4 / 3 * np.pi * r ** 3
        for n in SAMPLE_SETS:
            pts = xs[:, None, :] + r * sample_points(n)[None, :, :]
            cells = flat(np.floor(pts / h).astype(int))
            err = [np.abs(np.bincount(c, minlength=N ** 3) * vp / n - e).sum() / vp for c, e in zip(cells, ref)]
            res[(n, q)] = float(np.mean(err))
        g = Grid([0, 0, 0], [N * h] * 3, [N] * 3)
        c, w = deposit_weights(g, xs, np.full(len(xs), r), "divided")
        res[("divided", q)] = float(np.mean([np.abs(np.bincount(ci, wi * vp, minlength=N ** 3) - e).sum() / vp
                                             for ci, wi, e in zip(c, w, ref)]))
    for n in (*SAMPLE_SETS, "divided"):
        print(f"{n!s:8} " + "  ".join(f"{res[(n, q)]:8.4f}" for q in ratios))
    if a.csv:
        with open(a.csv, "w") as f:
            f.write("samples," + ",".join(f"h_over_d_{q}" for q in ratios) + "\n")
            f.writelines(f"{n}," + ",".join(f"{res[(n, q)]:.4f}" for q in ratios) + "\n"
                         for n in (*SAMPLE_SETS, "divided"))


if __name__ == "__main__":
    main()
