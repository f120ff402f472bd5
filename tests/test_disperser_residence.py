"""The disperser's residence analysis (inputs/disperser/residence.py, docs/disperser-scene.md "Why
the particles leave late"): the relaxation time and terminal speed of the scene's drag against
the Syamlal-O'Brien law's closed limits and its force balance, the closed-form transit against the
cone volume, and the bookkeeping of a run (regions, first entries, plane crossings, exits, the gas
at the particles) on a hand-made run whose answers are known."""
import json
import math
import sys

import numpy as np
import pytest

from harness import ROOT, foam_field_file

sys.path.insert(0, str(ROOT / "inputs" / "disperser"))
import disperser_geometry as G  # noqa: E402
import residence as R  # noqa: E402

D, RHO_P, MU, RHO_G = 109e-6, 2500.0, 1.827e-5, 1.17


def test_relaxation_time_limits():
    # Stokes limit of the law: C_D -> 4.8^2 / Re, so tau -> rho_p d^2 / (18 mu) * 24 / 23.04
    w = 1e-9
    stokes = RHO_P * D ** 2 / (18 * MU) * 24 / 4.8 ** 2
    assert float(R.relaxation_time(D, RHO_P, RHO_G, MU, w)) == pytest.approx(stokes, rel=1e-3)
    # Newton limit: C_D -> 0.63^2, tau = 4 rho_p d / (3 rho_g C_D w)
    w = 1e9
    newton = 4 * RHO_P * D / (3 * RHO_G * 0.63 ** 2 * w)
    assert float(R.relaxation_time(D, RHO_P, RHO_G, MU, w)) == pytest.approx(newton, rel=5e-3)
    # 109 um glass at the capsule's slip (20 m/s, Re ~ 140): an order below the Stokes 90 ms
    tau = float(R.relaxation_time(D, RHO_P, RHO_G, MU, 20.0))
    assert 5e-3 < tau < 20e-3


def test_terminal_speed_balances_weight_and_drag():
    vt = R.terminal_speed(D, RHO_P, RHO_G, MU)
    re = RHO_G * D * vt / MU
    cd_balance = 4 * 9.81 * D * (RHO_P - RHO_G) / (3 * RHO_G * vt ** 2)
    cd_law = (0.63 + 4.8 / math.sqrt(re)) ** 2
    assert cd_balance == pytest.approx(cd_law, rel=1e-6)
    assert vt < RHO_P * D ** 2 * 9.81 / (18 * MU)        # below Stokes' 0.89 m/s (Re ~ 4)


# the defaults' straight duct and session 9's funnel (l_duct 14, a 6 mm cone from 12 to 4 mm, a 3 mm pipe)
FUNNEL = G.FUNNEL


@pytest.mark.parametrize("duct", [{}, FUNNEL], ids=["straight", "funnel"])
def test_closed_form_transit_is_volume_over_flow(duct):
    p = G.Params(**duct)
    cf = R.closed_form(p, D, RHO_P, MU)
    q = cf["mass_flow_g_per_s"] * 1e-3 / (G.P_OUTLET / (G.R_AIR * G.T0))
    r1, r2, L = p.r_duct * 1e-3, p.r_outlet * 1e-3, p.l_funnel * 1e-3
    vt = cf["terminal_speed_m_per_s"]
    est = G.design_estimates(p)
    # below the base (duct + cone + outlet pipe) over the volume flow; design_estimates() quotes
    # the same transit (one function)
    funnel = math.pi * L * (r1 * r1 + r1 * r2 + r2 * r2) / 3 / q      # the cone's volume / flow
    below = (math.pi * r1 ** 2 * p.l_duct * 1e-3 + funnel * q + math.pi * r2 ** 2 * p.l_outlet * 1e-3) / q
    assert est["below_base_transit_ms"] == pytest.approx(below * 1e3, rel=1e-9)
    assert cf["gas_ms"]["below_base"] == pytest.approx(below * 1e3, rel=1e-9)
    if p.straight_duct:
        # one region, the whole duct: its length over the duct's speed (the particle's: plus v_t)
        length = (p.l_duct + p.l_funnel + p.l_outlet) * 1e-3
        u = q / (math.pi * r1 ** 2)
        assert set(cf["gas_ms"]) == set(cf["particle_ms"]) == {"duct", "below_base"}
        assert cf["gas_ms"]["duct"] == pytest.approx(length / u * 1e3, rel=1e-12)
        assert cf["particle_ms"]["duct"] == pytest.approx(length / (u + vt) * 1e3, rel=1e-12)
        assert est["below_base_transit_ms"] == pytest.approx(length / est["duct_speed_m_per_s"] * 1e3, rel=1e-12)
        return
    assert set(cf["gas_ms"]) == {"duct", "funnel", "outlet", "below_base"}
    assert cf["gas_ms"]["funnel"] == pytest.approx(funnel * 1e3, rel=1e-5)
    assert cf["gas_ms"]["duct"] == pytest.approx(math.pi * r1 ** 2 * p.l_duct * 1e-3 / q * 1e3, rel=1e-12)
    assert cf["particle_ms"]["duct"] < cf["gas_ms"]["duct"]          # falling adds the terminal speed
    # the particle's funnel (closed form with the terminal speed) against a quadrature of dz / u(z)
    z = np.linspace(0.0, L, 20001)
    r = r1 + (r2 - r1) * z / L
    f = 1.0 / (q / (math.pi * r * r) + vt)
    quad = float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(z)))
    assert cf["particle_ms"]["funnel"] == pytest.approx(quad * 1e3, rel=1e-6)
    assert est["duct_transit_ms"] == pytest.approx(cf["gas_ms"]["duct"], rel=1e-12)
    # a contraction speeds the gas up against a straight duct of its length
    straight = (p.l_duct + p.l_funnel + p.l_outlet) * 1e-3 / est["duct_speed_m_per_s"] * 1e3
    assert est["below_base_transit_ms"] < straight


@pytest.mark.parametrize("duct", [{}, FUNNEL], ids=["straight", "funnel"])
def test_regions_of_hand_placed_points(duct):
    """Points 0.1 mm inside each region's bounds (z from the base's top at 0 down): the straight
    duct is one region "duct" from the holes to the outlet (and beyond it), a contraction has its
    funnel and outlet pipe."""
    p = G.Params(**duct)
    z1 = -p.t_base
    z2, z3, z4 = z1 - p.l_duct, z1 - p.l_duct - p.l_funnel, p.z_outlet
    e = 0.1
    pts = [((0.5 * p.r_well, 0.1), "well"), ((p.r_well + p.r_lip, 0.1), "lip"), ((p.r_capsule - e, 0.1), "capsule"),
           ((p.r_holes, -e), "holes"), ((p.r_holes, z1 + e), "holes"), ((p.r_holes, z1 - e), "duct"),
           ((1.0, z2 + e), "duct"), ((1.0, z2 - e), "funnel"), ((1.0, z3 - e), "outlet"),
           ((1.0, z4 + e), "outlet"), ((1.0, z4 - e), "outlet")]
    if p.straight_duct:
        pts = [(q, "duct" if w in R.CONTRACTION else w) for q, w in pts]
        assert R.regions(p) == ("well", "lip", "capsule", "holes", "duct", "gone")
    else:
        assert R.regions(p) == R.REGIONS
    (r, z), want = np.array([q for q, _ in pts]).T * 1e-3, [w for _, w in pts]
    got = R.region(p, r, np.zeros_like(r), z)
    assert list(got) == want
    assert set(got) <= set(R.regions(p))


def hand_made_run(tmp_path):
    """A run folder tmp_path/run of three beads and its gas store tmp_path/case (see
    test_run_bookkeeping); returns the run's path."""
    run = tmp_path / "run"
    run.mkdir()
    dt = 1e-6
    (run / "scene.json").write_text(json.dumps({
        "geometry": {}, "n_particles": 3, "vars": {"rho_p": RHO_P},
        "scene": {"diameter": D, "dt": dt, "gas_store": str(tmp_path / "case")}}))
    # particle 1 stays on the well, 2 goes capsule -> hole (1 ms) -> duct (2 ms) -> exit (2.5 ms),
    # 3 sits in the capsule at r = 6 mm but at 1 ms; the gas: 10 m/s in +x everywhere
    # 2 starts over the mouth of hole 0 (captured), 3 passes over the mouth of hole 3 at 1 ms (not)
    pos = {0: {1: (1e-3, 0, 1e-4), 2: (10e-3, 3e-4, 1e-3), 3: (0, 6e-3, 1e-3)},
           1: {1: (1e-3, 0, 1e-4), 2: (10e-3, 0, -1e-3), 3: (2e-4, 10e-3, 1e-3)},
           2: {1: (1e-3, 0, 1e-4), 2: (10e-3, 0, -8e-3), 3: (0, 6e-3, 1e-3)},
           3: {1: (1e-3, 0, 1e-4), 3: (0, 6e-3, 1e-3)}}
    lines = []
    for k, snap in pos.items():
        lines += ["ITEM: TIMESTEP", str(int(round(k * 1e-3 / dt))), "ITEM: NUMBER OF ATOMS", str(len(snap)),
                  "ITEM: BOX BOUNDS ff ff ff", "-0.02 0.02", "-0.02 0.02", "-0.03 0.01",
                  "ITEM: ATOMS id type x y z vx vy vz radius q"]
        lines += [f"{i} 1 {x!r} {y!r} {z!r} 0 0 0 {D / 2!r} 0" for i, (x, y, z) in snap.items()]
    (run / "dump.disperser").write_text("\n".join(lines) + "\n")
    (run / "exits.txt").write_text("# ID time ...\n2 0.0025 0.000109 0 0 -0.025 0 0 -5\n")
    cells = np.array([[x, y, z] for x in (-0.01, 0, 0.01) for y in (-0.01, 0, 0.01) for z in (-0.02, -0.005, 0.001)])
    foam_field_file(run / "gasmesh" / "constant" / "C", "volVectorField", cells)
    foam_field_file(run / "gasmesh" / "constant" / "V", "volScalarField", np.full((len(cells), 1), 1e-9))
    for t in ("0", "0.001", "0.002", "0.003"):
        foam_field_file(tmp_path / "case" / t / "U", "volVectorField", np.tile([10.0, 0, 0], (len(cells), 1)))
        foam_field_file(tmp_path / "case" / t / "rho", "volScalarField", np.full((len(cells), 1), RHO_G))
    return run


def test_run_bookkeeping(tmp_path):
    run = hand_made_run(tmp_path)
    res = R.analyse(run, times=(1e-3, 3e-3), log=lambda *a: None)
    r1, r3 = res["rows"]
    assert {k: v["n"] for k, v in r1["regions"].items() if v["n"]} == {"well": 1, "holes": 1, "capsule": 1}
    # the defaults' straight duct: no funnel and no outlet rows
    assert list(r1["regions"]) == ["well", "lip", "capsule", "holes", "duct", "gone"]
    assert r3["regions"]["gone"]["n"] == 1 and r3["regions"]["capsule"]["n"] == 1
    cap = r3["regions"]["capsule"]
    assert cap["slip"] == pytest.approx(10.0) and cap["gas_speed"] == pytest.approx(10.0)
    assert cap["tau_ms"] == pytest.approx(float(R.relaxation_time(D, RHO_P, RHO_G, MU, 10.0)) * 1e3)
    tr = res["transit"]
    assert tr["mouth_passes"] == 2 and tr["mouth_passes_captured"] == 1
    assert tr["reached_holes"] == 1 and tr["reached_duct"] == 1 and tr["left"] == 1
    assert tr["median_hole_entry_ms"] == pytest.approx(1.0)
    assert tr["median_holes_to_duct_ms"] == pytest.approx(1.0)
    assert tr["median_duct_to_exit_ms"] == pytest.approx(0.5)
    g = res["gas"]["3 ms"]
    assert g["duct_upward_volume_fraction"] == 0.0 and g["duct_u_z"]["axis"] == pytest.approx(0.0)
    c = tr["crossed_plane_below_base"]
    assert c["0.5 mm"] == {"1 ms": 0, "3 ms": 1}       # z = -1 mm is 1 mm above the base's -2 mm
    assert c["5 mm"]["3 ms"] == 1 and c["10 mm"]["3 ms"] == 1     # seen at -8 mm (6 mm below); 10 mm: its exit
    # analysed at 1 ms the same run is the run as it was at 1 ms: 2 in a hole (its pass over the
    # mouth captured), 3's pass over hole 3 not ended yet, nothing in the duct or gone
    tr1 = R.analyse(run, times=(1e-3,), log=lambda *a: None)["transit"]
    assert tr1["mouth_passes"] == 1 and tr1["mouth_passes_captured"] == 1
    assert tr1["reached_holes"] == 1 and tr1["reached_duct"] == 0 and tr1["left"] == 0
    assert tr1["last_time_ms"] == pytest.approx(1.0) and tr1["crossed_plane_below_base"]["10 mm"] == {"1 ms": 0}



def _rings(edges, z_lo, z_hi, n_sub=4, n_theta=8, n_z=3):
    """Cells of a polar grid (centres m, volumes m^3, centre radii mm) between the radial edges
    (mm, each interval split in n_sub) and z_lo..z_hi (mm); a cell's centre sits at the radius
    sqrt((r_i^2 + r_i+1^2) / 2), where r^2 takes its ring's mean, so a field u = r^2 has exact
    cell means."""
    r = np.unique(np.concatenate([np.linspace(a, b, n_sub + 1) for a, b in zip(edges[:-1], edges[1:])]))
    rc = np.sqrt(0.5 * (r[:-1] ** 2 + r[1:] ** 2))
    dv = np.pi * (r[1:] ** 2 - r[:-1] ** 2) / n_theta * (z_hi - z_lo) / n_z
    th = 2 * np.pi * (np.arange(n_theta) + 0.5) / n_theta
    zc = z_lo + (z_hi - z_lo) * (np.arange(n_z) + 0.5) / n_z
    R_, T_, Z_ = np.meshgrid(rc, th, zc, indexing="ij")
    V_ = np.broadcast_to(dv[:, None, None], R_.shape)
    cen = np.column_stack([(R_ * np.cos(T_)).ravel(), (R_ * np.sin(T_)).ravel(), Z_.ravel()]) * 1e-3
    return cen, V_.ravel() * 1e-9, R_.ravel()


@pytest.mark.parametrize("over", [{}, {"r_duct": 15.0, "d_hole_bottom": 2.6, "l_duct": 30.0, "r_holes": 9.0}, FUNNEL],
                         ids=["straight", "wide", "funnel"])
def test_gas_profile_bands_tile_the_duct_and_average_exactly(over):
    p = G.params(over)
    bands = R.duct_bands(p)
    edges = [lo for lo, _ in bands.values()] + [p.r_duct]
    assert edges[0] == 0.0 and all(a < b for a, b in zip(edges[:-1], edges[1:]))      # tile, in order
    assert all(bands[k][1] == bands[j][0] for k, j in zip(list(bands)[:-1], list(bands)[1:]))
    rb = p.d_hole_bottom / 2
    assert bands["under_holes"] == (p.r_holes - rb, p.r_holes + rb)
    z1 = -p.t_base
    # the region "duct": a straight duct's down to the outlet, a contraction's to its funnel
    L = p.l_duct + (p.l_funnel + p.l_outlet if p.straight_duct else 0.0)
    duct = _rings(edges, z1 - L, z1)
    cap_edges = sorted({e for b in R.capsule_bands(p) for e in b} | {0.0})
    cap = _rings(cap_edges, 0.0, 0.5)
    # a contraction's funnel: cells across r < r_outlet, its gas up inside r_outlet / 2 (a quarter
    # of the volume), down outside
    ro = p.r_outlet
    fun = _rings([0.0, ro / 2, ro], z1 - p.l_duct - p.l_funnel, z1 - p.l_duct) if not p.straight_duct \
        else (np.zeros((0, 3)), np.zeros(0), np.zeros(0))
    cen = np.vstack([duct[0], cap[0], fun[0]])
    vol = np.concatenate([duct[1], cap[1], fun[1]])
    rc = np.concatenate([duct[2], cap[2], fun[2]])
    is_duct = np.arange(len(rc)) < len(duct[2])
    is_fun = np.arange(len(rc)) >= len(rc) - len(fun[2])
    # u_z = r^2 (m/s, r in mm) in the duct, -1 in the capsule; u_r = r^2 in the capsule, 0 in the duct
    phi = np.arctan2(cen[:, 1], cen[:, 0])
    U = np.zeros((len(rc), 3))
    U[:, 2] = np.where(is_duct, rc ** 2, -1.0)
    U[~is_duct, 0] = rc[~is_duct] ** 2 * np.cos(phi[~is_duct])
    U[~is_duct, 1] = rc[~is_duct] ** 2 * np.sin(phi[~is_duct])
    U[is_fun] = 0.0
    U[is_fun, 2] = np.where(rc[is_fun] < ro / 2, 1.0, -1.0)
    g = R.gas_profile(p, cen, vol, U)
    # the volume mean of r^2 over the annulus lo..hi: (lo^2 + hi^2) / 2
    for k, (lo, hi) in bands.items():
        assert g["duct_u_z"][k] == pytest.approx(0.5 * (lo * lo + hi * hi), rel=1e-12), k
        assert g["duct_band_volume_mm3"][k] == pytest.approx(math.pi * (hi * hi - lo * lo) * L, rel=1e-12)
    assert sum(g["duct_band_volume_mm3"].values()) == pytest.approx(math.pi * p.r_duct ** 2 * L, rel=1e-12)
    assert g["duct_upward_volume_fraction"] == 1.0
    # no funnel in a straight duct, none reported
    if p.straight_duct:
        assert "funnel_upward_volume_fraction" not in g
    else:
        assert g["funnel_upward_volume_fraction"] == pytest.approx(0.25, rel=1e-12)
    for (lo, hi), v in zip(R.capsule_bands(p), g["capsule_u_r"].values()):
        assert lo < hi <= p.r_capsule
        assert v == pytest.approx(0.5 * (lo * lo + hi * hi), rel=1e-12)
    assert all(v == 0.0 for v in g["capsule_return_ratio"].values())      # all outward
    # a recirculating capsule: u_r = +a in the lower half of a gap of 2 mm, -b in the upper half
    # (a ring of 1 mm cells each): the return ratio is b / a in every band
    cap_lo = _rings(cap_edges, 0.0, 1.0)
    cap_hi = _rings(cap_edges, 1.0, 2.0)
    cen2 = np.vstack([cap_lo[0], cap_hi[0]])
    vol2 = np.concatenate([cap_lo[1], cap_hi[1]])
    a, b = 90.0, 30.0
    sgn = np.concatenate([np.full(len(cap_lo[1]), a), np.full(len(cap_hi[1]), -b)])
    phi2 = np.arctan2(cen2[:, 1], cen2[:, 0])
    U2 = np.column_stack([sgn * np.cos(phi2), sgn * np.sin(phi2), np.zeros(len(sgn))])
    g2 = R.gas_profile(p, cen2, vol2, U2)
    for v in g2["capsule_return_ratio"].values():
        assert v == pytest.approx(b / a, rel=1e-12)
    # the map: +a in every box of the lower millimetre, -b in the upper one, None above 2 mm
    cm = g2["capsule_u_r_map"]
    assert cm["r_edges_mm"][0] == 0.0 and cm["r_edges_mm"][-1] == p.r_capsule
    assert cm["z_edges_mm"][-1] == p.h_centre
    for row, (z0, z1) in zip(cm["u_r"], zip(cm["z_edges_mm"][:-1], cm["z_edges_mm"][1:])):
        want = a if z1 <= 1.0 else -b if z1 <= 2.0 else None
        for (r0, r1), v in zip(zip(cm["r_edges_mm"][:-1], cm["r_edges_mm"][1:]), row):
            inside = r1 > cap_edges[1] and r0 < p.r_capsule     # the rings start at the lip's outer foot
            if want is None or not inside:
                continue
            assert v == pytest.approx(want, rel=1e-12), (z0, r0)
        if want is None:
            assert all(v is None for v in row)


def test_the_pages_examples_run(tmp_path):
    """The Examples of docs/disperser-residence.md on hand_made_run() in the folder `run`: the
    regions' table and the JSON of the two asked times."""
    from harness import run_page_examples
    hand_made_run(tmp_path)
    for r in run_page_examples("disperser-residence.md", "inputs/disperser/residence.py run ", tmp_path):
        assert "t = 1.00 ms" in r.stdout and "well" in r.stdout
    res = json.loads((tmp_path / "residence.json").read_text())
    assert [row["time_ms"] for row in res["rows"]] == pytest.approx([1.0, 3.0])
    assert res["transit"]["left"] == 1 and res["transit"]["reached_duct"] == 1
