"""The capsule-gas profile of a gas mesh (inputs/disperser/capsule_gas.py, docs/disperser-capsule-gas.md)
on a hand-made field whose answers are closed forms: a source flow u_r = mdot / (rho 2 pi r h(r)),
uniform over the gap, on a lattice of small cubes; the same as a stored gas read from its files
(the stored time nearest the asked one), and the page's examples on it."""
import json
import math
import sys

import numpy as np
import pytest

from harness import ROOT, foam_field_file, run_page_examples

sys.path.insert(0, str(ROOT / "inputs" / "disperser"))
import disperser_geometry as G  # noqa: E402
import capsule_gas as CG  # noqa: E402


MDOT, RHO = 0.985e-3, 1.236      # kg/s, kg/m^3


def source_flow(p, r0, dr, h, mdot=MDOT, rho=RHO):
    """Cell centres C (m) of a lattice of cubes of side h (mm) near the cylinder r = r0 (mm) over the
    capsule's height, their volumes V (m^3) and the source flow U (m/s) at them (a vertical 1 m/s
    below 0.3 mm)."""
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
    return C * 1e-3, np.full(len(C), (h * 1e-3) ** 3), U


def test_gap_profile_of_a_source_flow():
    p = G.Params()
    mdot, rho, r0, dr, h = MDOT, RHO, 7.5, 0.3, 0.05      # kg/s, kg/m^3, mm, mm, lattice mm
    C, V, U = source_flow(p, r0, dr, h)
    q = CG.gap_profile(p, C, V, U, np.full(len(C), rho), r0, dr=dr, nbins=5)
    closed = mdot / (rho * 2 * math.pi * r0 * 1e-3 * p.top_height(r0) * 1e-3)
    assert q["gap_mm"] == pytest.approx(p.top_height(r0))
    assert q["mass_flux_g_s"] == pytest.approx(mdot * 1e3, rel=5e-3)
    assert q["bulk_u_r"] == pytest.approx(closed, rel=5e-3)
    assert q["mean_u_r"] == pytest.approx(closed, rel=2e-2)      # 1 / (r h) varies over the ring
    for b in q["bins"]:
        assert b["u_r"] == pytest.approx(closed, rel=2e-2) and b["cells"] > 0
    assert q["near_floor_u_r"] == pytest.approx(closed, rel=2e-2)
    assert q["near_floor_speed"] == pytest.approx(math.hypot(q["near_floor_u_r"], 1.0), rel=2e-3)


def hand_made_store(out, r0=7.5, dr=0.4, h=0.2):
    """A stored gas OUT/case as `scene.py gas-store` leaves it (OUT/scene.json, OUT/gasmesh/constant
    C and V): the source flow at 2 ms, the gas at rest (rho 1.2) at 1 and 3 ms."""
    p = G.Params()
    C, V, U = source_flow(p, r0, dr, h)
    (out / "case").mkdir(parents=True)
    (out / "scene.json").write_text(json.dumps({"geometry": {}}))
    foam_field_file(out / "gasmesh" / "constant" / "C", "volVectorField", C)
    foam_field_file(out / "gasmesh" / "constant" / "V", "volScalarField", V[:, None])
    for t, u, rho in (("0.001", 0 * U, 1.2), ("0.002", U, RHO), ("0.003", 0 * U, 1.2)):
        foam_field_file(out / "case" / t / "U", "volVectorField", u)
        foam_field_file(out / "case" / t / "rho", "volScalarField", np.full((len(C), 1), rho))
    return p, C, V, U


def test_analyse_reads_the_nearest_stored_time(tmp_path):
    """analyse() at 2.3 ms reads the 2 ms store (the source flow): the profile of the arrays it was
    written from (and about the source's mass flux on this coarse lattice); at 2.6 ms the 3 ms one
    (rest)."""
    p, C, V, U = hand_made_store(tmp_path / "gas")
    res = CG.analyse(tmp_path / "gas" / "case", t=2.3e-3, radii=(7.5,), dr=0.4, nbins=4, log=lambda *a: None)
    (q,) = res["profiles"]
    assert res["time_ms"] == pytest.approx(2.0) and res["cells"] == len(C)
    assert q == CG.gap_profile(p, C, V, U, np.full(len(C), RHO), 7.5, dr=0.4, nbins=4)
    assert q["mass_flux_g_s"] == pytest.approx(MDOT * 1e3, rel=0.1) and q["rho"] == pytest.approx(RHO)
    assert q["gap_mm"] == pytest.approx(p.top_height(7.5))
    rest = CG.analyse(tmp_path / "gas" / "case", t=2.6e-3, radii=(7.5,), dr=0.4, nbins=4, log=lambda *a: None)
    assert rest["time_ms"] == pytest.approx(3.0) and rest["profiles"][0]["mass_flux_g_s"] == 0.0


def test_the_pages_examples_run(tmp_path):
    """The Examples of docs/disperser-capsule-gas.md on hand_made_store() in the folder `gas`."""
    hand_made_store(tmp_path / "gas")
    for r in run_page_examples("disperser-capsule-gas.md", "inputs/disperser/capsule_gas.py gas/case ", tmp_path):
        assert "at 2 ms" in r.stdout and "mass flux" in r.stdout
    (res,) = json.loads((tmp_path / "gap.json").read_text())
    assert res["profiles"][0]["mass_flux_g_s"] == pytest.approx(MDOT * 1e3, rel=0.1)
