#!/usr/bin/env python3
"""The capsule's gas over the gap between the floor and the inclined top, for comparing gas meshes
(docs/disperser-scene.md, "A finer capsule mesh").

    inputs/disperser/capsule_gas.py CASE [CASE ...] [--time 2e-3] [--radii 5 7.5] [--json OUT.json]

CASE is a stored gas (`scene.py gas-store` OUT/case, with OUT/gasmesh/constant/C and V beside it).
At each radius r0 (mm) it takes the cells whose centres lie within `dr` of the cylinder r = r0 in the
capsule (0 < z < the top), and prints the volume mean of the radial velocity in bins of z over the
gap h(r0), the mass flux through the cylinder (the sum of rho u_r V over the ring / its width
2 dr), the bulk speed that flux gives, mdot / (rho 2 pi r0 h(r0)), and the mean speed of the gas
next to the floor (centres below `floor` mm, where the beads roll: their centre is at 0.055 mm).
Cell values, no interpolation: what the mesh holds, bin by bin.
"""
import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(ROOT / "cfd-coupler"))
import disperser_geometry as G  # noqa: E402
import residence as RES  # noqa: E402
from tribocoupler import foamfield as FF  # noqa: E402
sys.path.insert(0, str(ROOT / "postproc"))
from tribocoupler.argtypes import finite  # noqa: E402


def gap_profile(p, C, V, U, rho, r0, dr=0.25, nbins=8, floor=0.3):
    """The gas at the cylinder r = r0 (mm) of the capsule: C (N, 3) m, V (N,) m^3, U (N, 3) m/s,
    rho (N,) kg/m^3.  Returns the gap h, z bins (mm) with the volume mean u_r (m/s) and the cells in
    each, the mass flux through the cylinder (kg/s), the bulk speed mdot / (rho 2 pi r0 h) (m/s,
    rho the ring's volume mean), the volume mean u_r over the gap, and the near-floor mean |u| and
    u_r (centres below `floor` mm)."""
    x, y, z = (C * 1e3).T
    r = np.hypot(x, y)
    h = p.top_height(r0)
    m = (np.abs(r - r0) < dr) & (z > 0) & (z < p.top_height(r))
    ur = (U[:, 0] * x + U[:, 1] * y) / np.maximum(r, 1e-12)
    vm = lambda f, k: float(np.sum(f[k] * V[k]) / np.sum(V[k])) if k.any() else float("nan")  # noqa: E731
    edges = np.linspace(0.0, h, nbins + 1)
    bins = []
    for a, b in zip(edges[:-1], edges[1:]):
        k = m & (z >= a) & (z < b)
        bins.append({"z_mm": 0.5 * (a + b), "u_r": vm(ur, k), "cells": int(k.sum())})
    mdot = float(np.sum(rho[m] * ur[m] * V[m]) / (2 * dr * 1e-3))
    rho_m = vm(rho, m)
    near = m & (z < floor)
    return {"r_mm": r0, "gap_mm": h, "cells": int(m.sum()), "bins": bins, "mass_flux_g_s": mdot * 1e3,
            "rho": rho_m, "bulk_u_r": mdot / (rho_m * 2 * math.pi * r0 * 1e-3 * h * 1e-3),
            "mean_u_r": vm(ur, m), "near_floor_speed": vm(np.linalg.norm(U, axis=1), near),
            "near_floor_u_r": vm(ur, near), "near_floor_cells": int(near.sum())}


def analyse(case, t=2e-3, radii=(5.0, 7.5), dr=0.25, nbins=8, floor=0.3, log=print):
    case = Path(case)
    out = case.parent
    meta = json.loads((out / "scene.json").read_text())
    p = G.params(meta["geometry"])
    gas = RES.StoredGas(out, case)
    C = gas.centres
    V = FF.array(out / "gasmesh" / "constant" / "V", 1)[:, 0]
    U, rho = gas.field(t, "U", 3), gas.field(t, "rho", 1)[:, 0]
    res = {"case": str(case), "cells": len(C), "time_ms": gas.nearest(t)[1] * 1e3,
           "profiles": [gap_profile(p, C, V, U, rho, r0, dr, nbins, floor) for r0 in radii]}
    log(_fmt(res))
    return res


def _fmt(res):
    s = [f"{res['case']} ({res['cells']} cells) at {res['time_ms']:g} ms"]
    for q in res["profiles"]:
        s.append(f"  r = {q['r_mm']:g} mm, gap {q['gap_mm']:.3f} mm, {q['cells']} cells: mass flux "
                 f"{q['mass_flux_g_s']:.3f} g/s, bulk u_r {q['bulk_u_r']:.2f} m/s (rho {q['rho']:.3f}), volume mean "
                 f"u_r {q['mean_u_r']:.2f} m/s; near the floor (z < 0.3 mm, {q['near_floor_cells']} cells) |u| "
                 f"{q['near_floor_speed']:.2f}, u_r {q['near_floor_u_r']:.2f} m/s")
        s.append("    z (mm): " + " ".join(f"{b['z_mm']:6.3f}" for b in q["bins"]))
        s.append("    u_r   : " + " ".join(f"{b['u_r']:6.2f}" for b in q["bins"]))
        s.append("    cells : " + " ".join(f"{b['cells']:6d}" for b in q["bins"]))
    return "\n".join(s)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("cases", nargs="+")
    ap.add_argument("--time", type=finite, default=2e-3)
    ap.add_argument("--radii", type=finite, nargs="+", default=[5.0, 7.5])
    ap.add_argument("--dr", type=finite, default=0.25)
    ap.add_argument("--bins", type=int, default=8)
    ap.add_argument("--json")
    a = ap.parse_args(argv)
    if not a.dr > 0 or a.bins < 1:
        ap.error(f"--dr must be > 0 and --bins >= 1 (got {a.dr}, {a.bins})")
    res = [analyse(c, a.time, a.radii, a.dr, a.bins) for c in a.cases]
    if a.json:
        Path(a.json).write_text(json.dumps(res, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
