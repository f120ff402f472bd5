"""A tiny coupled disperser end to end (inputs/disperser/scene.py, gas_model = coupled;
docs/disperser-scene.md, "The coupled gas"): 27 glass beads settle in the well (DEM only), then
the paper's pulse runs through cfd-coupler/run-coupled.py from the scene file the scene writes:
triboRhoGasFoam on a coarse snappyHexMesh mesh of the STL set, two-way, Syamlal-O'Brien drag and
the pressure-gradient force.  Checks that can fail: the gas mass balance closes (from the
solver's own patch fluxes, every step, and the cell volumes); particles + walls conserve charge;
inserted = inside + left through the outlet; no particle outside the walls; |q| <= |q_eq|; the
jet entering the nozzle against the isentropic estimate of design_estimates()."""
import json
import re
import sys

import numpy as np
import pytest

from harness import DRIVER, ROOT, thermo_rows
from test_disperser_scene import assert_inside_walls, run_tiny

sys.path.insert(0, str(ROOT / "inputs" / "disperser"))
sys.path.insert(0, str(ROOT / "postproc"))
sys.path.insert(0, str(ROOT / "cfd-coupler"))

import disperser_geometry as G  # noqa: E402
from tribocoupler import foamfield as FF  # noqa: E402
import scene as S  # noqa: E402
from tribopost import disperser_figures as F  # noqa: E402
from tribopost.dump import iter_snapshots  # noqa: E402

# 27 beads, 3 ms of deposition, 0.5 ms of the pulse; softened springs (1 %) and 0.4 us DEM steps;
# the coarse STL set and a coarse gas mesh (background cells of 1.1 mm, 0.55 mm in the holes and
# the nozzle and the capsule, the refined ring and jet at the defaults' widths, a thin ring above
# and below: 14.3k cells, all 12 holes; at 1.1 mm the capsule is cut off at the flat annulus); gas steps of 4 us (largest Courant number 22 from 0.15 ms on, in a
# few cells; on the open duct, session 11: 23.1, in 4 cells at the nozzle's exit edge; 3.5 on the
# previous geometry's 4-hole mesh, where 2.5 us gave the same jet mean to 0.02 % and the same
# balance), coupling every 20 us
SETS = ["gas_model=coupled", "n_particles=27", "dep_time=3e-3", "dt_dep=1e-6", "pulse_time=5e-4", "skin=3e-4",
        "dt=4e-7", "kscale=1e-2", "dump_time=5e-5", "ranks=1", "electro_every=1", "cfd_dt=4e-6",
        "interval=2e-5", "gas_write=5e-4", "timeout=900",
        "geom.stl_size=1.2", "geom.stl_curvature=12", "geom.cell=1.1", "geom.hole_level=1",
        "geom.ring_above=0.1", "geom.ring_below=0.1", "geom.capsule_level=1"]


def openfoam_ready():
    return (ROOT / "build" / "openfoam" / "bin" / "triboRhoGasFoam").exists()


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    import os
    if not os.path.exists(DRIVER) or not openfoam_ready():
        pytest.skip("liggghts-tribo or triboRhoGasFoam is not built")
    return run_tiny(tmp_path_factory, SETS, "disperser-coupled")


def _dat(path):
    """(t, value) rows of a function object's .dat file (vectors: the three components)."""
    rows = []
    for line in path.read_text().splitlines():
        if line.startswith("#") or not line.strip():
            continue
        rows.append([float(x) for x in re.sub(r"[()]", " ", line).split()])
    return np.array(rows)


def _fo(case, name):
    files = sorted((case / "postProcessing" / name / "0").glob("*.dat"))
    assert len(files) == 1, files
    return _dat(files[0])


def test_gas_mass_balance_closes(tiny):
    """Mass in through the inlet - out through the outlet = change of sum(eps rho V) in the domain,
    from the solver's own patch fluxes (every step, implicit Euler: dM = -dt sum_patches phi) and
    the cell volumes; to 1e-6 of the mass that came in (the solver's continuity errors are
    about 1e-12 of the gas mass per step)."""
    out, s, p = tiny
    case = out / "case"
    fin, fout = _fo(case, "inletFlux"), _fo(case, "outletFlux")
    n = int(round(s.pulse_time / s.cfd_dt))
    assert len(fin) == len(fout) == n
    assert np.allclose(np.diff(fin[:, 0]), s.cfd_dt, rtol=1e-6)
    m_in = -s.cfd_dt * fin[:, 1].sum()
    m_out = s.cfd_dt * fout[:, 1].sum()
    V = FF.array(case / "constant" / "V", 1)[:, 0]
    t_end = f"{s.pulse_time:g}"
    rho = FF.array(case / t_end / "rho", 1, len(V))[:, 0]
    eps = FF.array(case / t_end / "voidfraction", 1, len(V))[:, 0]
    m0 = V.sum() * G.P_OUTLET / (G.R_AIR * G.T0)        # air at rest, 1 bar, 25 C, no particle volume yet
    m1 = float(np.sum(eps * rho * V))
    print(f"mass in {m_in:.6e} kg, out {m_out:.6e} kg, in - out {m_in - m_out:.6e}, "
          f"gas mass change {m1 - m0:.6e} kg; mismatch {(m_in - m_out - (m1 - m0)) / m_in:.2e} of the inflow")
    assert m_in > 1e-7 and m_out > 0          # the pulse ran: air came in, and out at the outlet
    # the capsule pressurised: the domain gained at least half the mass of the capsule's isentropic
    # compression to the design's capsule pressure (1.051 bar: V rho0 ((p_c / p0)^(1/gamma) - 1),
    # 4.9e-8 kg; measured 5.2e-8, the duct's own rise included; the open duct lets the rest go)
    p_c = G.design_estimates(p)["capsule_pressure_bar"] * 1e5
    m_cap = G.analytic_volume(p)["capsule"] * 1e-9 * G.P_OUTLET / (G.R_AIR * G.T0) * ((p_c / G.P_OUTLET) ** (1 / G.GAMMA) - 1)
    assert 0.5 * m_cap < m1 - m0 < 2.0 * m_cap    # a throttled outlet fails: session 9's funnel held 8 m_cap
    assert abs(m_in - m_out - (m1 - m0)) < 1e-6 * m_in
    # the solver's own mass history agrees (volFieldValue of eps rho every step)
    mass = _fo(case, "gasMass")
    assert abs(mass[-1, 1] - m1) < 1e-9 * m1


def test_jet_against_the_isentropic_estimate(tiny):
    """The area-averaged speed entering the inlet nozzle, averaged over the hold (from the end of
    the 0.1 ms rise to 0.5 ms), against the isentropic quasi-steady estimates of design_estimates()
    (241 m/s once the capsule holds 1.051 bar, 256 m/s with the capsule at 1 bar): within
    [0.9 x 241, 1.15 x 256] m/s.  Why these bounds: the nozzle's slug of air and the capsule's
    compliance make a Helmholtz resonator (period 2 pi sqrt(V L / A) / c = 0.30 ms for the
    1148.5 mm^3 capsule and the 3 mm x 12.6 mm^2 nozzle), whose overshoot lifts the mean above
    the quasi-steady value (up to +15 %: on the previous geometry's throttled 4-hole capsule,
    0.58 ms, the first 0.5 ms held the overshooting half and the jet peaked near 310 m/s; here
    the hold spans 1.3 periods, measured 253 m/s, peak 262 m/s at 0.22 ms); the coarse nozzle
    (7 cells across) puts the no-slip wall's slow cells into the area mean (-10 %).  A pulse of
    0.25 barg (185 m/s) or a gas of the wrong gamma or R falls outside."""
    out, s, p = tiny
    est = G.design_estimates(p)
    a = _fo(out / "case", "inletU")
    t, u = a[:, 0], -a[:, 3]     # z component, downwards into the capsule
    lo, hi = est["inlet_jet_steady_m_per_s"], est["inlet_jet_first_m_per_s"]
    hold = u[t >= S.GC.PULSE_RISE].mean()
    print(f"inlet speed over the hold {hold:.1f} m/s, largest {u.max():.1f} at {t[u.argmax()] * 1e3:.3f} ms, "
          f"at the end {u[-1]:.1f}; isentropic {lo:.1f}-{hi:.1f} m/s")
    assert 0.9 * lo < hold < 1.15 * hi
    assert u.max() < 1.3 * hi


def _dem_thermo(out):
    rows = thermo_rows((out / "dem.log").read_text(errors="replace"))
    return [r for r in rows if "tc[1]" in r]


def test_charge_particles_outlet_walls(tiny):
    out, s, p = tiny
    meta = json.loads((out / "scene.json").read_text())
    assert meta["pulse_returncode"] == 0
    run = F.Run(out)
    n = meta["n_particles"]
    assert n == 27
    row = run.summary()
    assert row["n_pw_events"] > 0                       # the jet threw beads at the walls: charge moved
    last = run.snaps[-1]
    inside = set(np.asarray(last["id"]).tolist())
    left = set(run.exits.tolist())
    assert not inside & left
    assert inside | left == set(range(1, n + 1))        # inserted = inside + left through the outlet
    th = _dem_thermo(out)
    assert th and int(th[-1]["Step"]) == int(run.steps[-1])
    assert int(th[-1]["Atoms"]) == len(inside)
    scale = abs(n * run.q_eq)
    assert row["q_inside"] + row["q_left"] + row["q_walls_received"] == pytest.approx(0, abs=1e-12 * scale)
    assert row["q_walls_received"] == pytest.approx(th[-1]["qw"], rel=1e-8, abs=1e-12 * scale)
    assert abs(row["q_sample"]) > 1e-6 * scale
    for snap in run.snaps:
        q = np.asarray(snap["q"])
        assert np.all(np.abs(q) <= abs(run.q_eq) * (1 + 1e-9))
    # the coupler located every particle at every exchange and the gas took their momentum
    import h5py
    with h5py.File(out / "checks.h5", "r") as f:
        c = {k: f[k][()] for k in f}
    assert np.all(c["n_lost"] == 0) and np.all(c["n_located"] == n)
    assert np.all(c["p_residual"] < 1e-12)


def test_the_ci_mesh_carries_gas_through_all_twelve_holes(tiny):
    """The holes' check of the scene (disperser_gasmesh.hole_cells / hole_flow, in scene.json):
    the 2 mm throats are 3.6 cells of 0.55 mm across, so every hole has cells and after the pulse
    each carries about a twelfth of the gas (measured 0.84-1.12 of the mean hole's mass flux),
    their sum below the two ideal orifices' flow of design_estimates() (Cd = 1; measured 0.94 of
    its 4.11 g/s at 0.5 ms) and above 0.8 of it; the all-holes mesh's check and a mesh that closes
    holes are in tests/test_disperser_gasmesh.py."""
    out, s, p = tiny
    meta = json.loads((out / "scene.json").read_text())
    assert all(h["open"] for h in meta["gas_mesh"]["holes"])
    flow = meta["hole_flow"]
    assert flow["time_s"] == pytest.approx(s.pulse_time)
    assert flow["holes_carrying_gas"] == 12
    for h in flow["holes"]:
        assert 0.7 < h["of_mean"] < 1.3
    design = G.design_estimates(p)["mass_flow_g_per_s"] * 1e-3       # kg/s
    assert 0.8 * design < sum(h["mass_flux_kg_s"] for h in flow["holes"]) < 1.0 * design


def test_no_particle_outside_the_walls(tiny):
    out, s, p = tiny
    snaps = list(iter_snapshots(out / "dump.deposition")) + list(iter_snapshots(out / "dump.disperser"))
    _, pts = assert_inside_walls(out, p, snaps)
    assert len(pts) > 27 * 10
    # the particles moved with the gas: the pulse started them (the deposit rolls at up to
    # 5 cm/s; measured at 0.4-0.5 ms 0.76 m/s the fastest: the 4 mm jet's stagnation flow over the
    # 5 mm well; the previous geometry's 4-hole capsule, with its 310 m/s overshoot, above 1 m/s)
    v = np.concatenate([np.column_stack([s_["vx"], s_["vy"], s_["vz"]]) for s_ in snaps[-3:]])
    assert np.linalg.norm(v, axis=1).max() > 0.3


def test_the_pages_coupled_example_is_a_valid_scene(tmp_path):
    """The coupled example of docs/disperser-scene.md parses, and its scene file loads and passes
    the preflight (run-coupled.py --preflight-only on the file the scene writes)."""
    import subprocess
    from harness import PY
    page = (ROOT / "docs" / "disperser-scene.md").read_text()
    line = next(ln for ln in page.splitlines() if ln.startswith("inputs/disperser/scene.py run") and
                "gas_model=coupled" in ln)
    sets = line.split("--set ")[1:]
    s, p = S.parse_sets([x.strip() for x in sets])
    assert s.gas_model == "coupled" and S.S_whole(s.interval, s.dt) and S.S_whole(s.interval, s.cfd_dt)
    t = S.DP.load_materials()
    n = S.n_particles(s, t)
    toml, scene_in = S.scene_file(s, p, t, n, S.variables(s, p, t))
    (tmp_path / "gascase").mkdir()
    (tmp_path / "in.disperser").write_text("")
    (tmp_path / "scene.toml").write_text(toml)
    r = subprocess.run([PY, str(S.RUN_COUPLED), str(tmp_path / "scene.toml"), "--dir", str(tmp_path),
                        "--preflight-only"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stdout + r.stderr
    assert not re.search(r"\s{2}refuse\s{2}", r.stdout), r.stdout      # no verdict 'refuse'
    # every variable in.disperser reads under another name comes back through scene.in
    for k, v in S.SCENE_KEYS.items():
        assert f"variable {k} index ${{{v}}}" in scene_in


@pytest.mark.parametrize("sets,msg", [
    (["gas_model=coupled", "dt=3e-8"], "interval=1e-05: not a whole number of dt"),
    (["gas_model=coupled", "cfd_dt=3e-6"], "interval=1e-05: not a whole number of cfd_dt"),
    (["gas_model=coupled", "gas_write=1.5e-5"], "gas_write=1.5e-05: not a whole number of coupling"),
    (["gas_model=wind"], "expected coupled, replay, standin, none"),
    (["gas_model=replay"], "gas_model=replay needs --set gas_store=DIR"),
    (["gas_model=coupled", "cfd_dt=-1e-6"], "cfd_dt=-1e-06: must be positive"),
    (["gas_model=coupled", "outlet=wide"], "outlet=wide: expected blocked or open"),
    (["gas_model=coupled", "cfd_outer=0"], "cfd_outer=0: must be positive"),
    (["gas_model=coupled", "cfd_outer=1.5"], "cfd_outer=1.5: expected an integer"),
])
def test_bad_coupled_parameters_are_named(sets, msg):
    with pytest.raises(SystemExit) as e:
        S.parse_sets(sets)
    assert msg in str(e.value), str(e.value)
