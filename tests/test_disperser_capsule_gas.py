"""The capsule-gas profile of a gas mesh (inputs/disperser/capsule_gas.py, docs/disperser-scene.md
"A finer capsule mesh") on a hand-made field whose answers are closed forms: a source flow
u_r = mdot / (rho 2 pi r h(r)), uniform over the gap, on a lattice of small cubes."""
import math
import sys

import numpy as np
import pytest

from harness import ROOT

sys.path.insert(0, str(ROOT / "inputs" / "disperser"))
import disperser_geometry as G  # noqa: E402
import capsule_gas as CG  # noqa: E402


def test_gap_profile_of_a_source_flow():
    p = G.Params()
    mdot, rho, r0, dr, h = 0.985e-3, 1.236, 7.5, 0.3, 0.05      # kg/s, kg/m^3, mm, mm, lattice mm
    a = np.arange(-r0 - 1.0, r0 + 1.0, h) + h / 2
    X, Y = np.meshgrid(a, a, indexing="ij")
    rr = np.hypot(X, Y)
    ring = np.abs(rr - r0) < dr + 2 * h                   # only the lattice near the cylinder
    X, Y = X[ring], Y[ring]
    zs = np.arange(0.0, p.h_centre, h) + h / 2
    C = np.column_stack([np.repeat(X, len(zs)), np.repeat(Y, len(zs)), np.tile(zs, len(X))])
    r = np.hypot(C[:, 0], C[:, 1])
    ur = mdot / (rho * 2 * math.pi * r * 1e-3 * p.top_height(r) * 1e-3)
    U = np.column_stack([ur * C[:, 0] / r, ur * C[:, 1] / r, np.zeros(len(r))])
    U[C[:, 2] < 0.3, 2] = 1.0                               # a vertical component near the floor: |u| only
    q = CG.gap_profile(p, C * 1e-3, np.full(len(C), (h * 1e-3) ** 3), U, np.full(len(C), rho), r0, dr=dr, nbins=5)
    closed = mdot / (rho * 2 * math.pi * r0 * 1e-3 * p.top_height(r0) * 1e-3)
    assert q["gap_mm"] == pytest.approx(p.top_height(r0))
    assert q["mass_flux_g_s"] == pytest.approx(mdot * 1e3, rel=5e-3)
    assert q["bulk_u_r"] == pytest.approx(closed, rel=5e-3)
    assert q["mean_u_r"] == pytest.approx(closed, rel=2e-2)      # 1 / (r h) varies over the ring
    for b in q["bins"]:
        assert b["u_r"] == pytest.approx(closed, rel=2e-2) and b["cells"] > 0
    assert q["near_floor_u_r"] == pytest.approx(closed, rel=2e-2)
    assert q["near_floor_speed"] == pytest.approx(math.hypot(q["near_floor_u_r"], 1.0), rel=2e-3)
