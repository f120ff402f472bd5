"""A tiny disperser end to end (inputs/disperser/scene.py, docs/disperser-scene.md): 27 glass
beads settle in the well, the stand-in gas carries them through the holes and down the duct,
they charge at the STL walls and between themselves, feel Coulomb and image forces, and leave
through the outlet.  Checks that can fail: particles + walls conserve charge; inserted = inside +
left through the outlet; no particle outside the walls; no charge beyond q_eq in magnitude; the
postproc figures of the run.  (The gas mass balance joins once the coupled gas replaces the
stand-in.)"""
import json
import sys

import numpy as np
import pytest

from harness import DRIVER, PNG_MAGIC, ROOT
from test_disperser_geometry import inside as ray_inside  # the ray parity test of the geometry

sys.path.insert(0, str(ROOT / "inputs" / "disperser"))
sys.path.insert(0, str(ROOT / "postproc"))

import disperser_geometry as G  # noqa: E402
import scene as S  # noqa: E402
from tribopost import disperser_figures as F  # noqa: E402
from tribopost.dump import iter_snapshots  # noqa: E402

# 27 beads; softened pulse springs (kscale 1e-2: contacts of 2.2 us) and 0.4 us steps; a strong
# stand-in gas (300 m/s over the well, 150 into the holes, 30 down the duct) so some leave within
# 6 ms; a coarse STL set (17k triangles); a skin of 0.3 mm (fewer rebuilds of the mesh neighbour lists)
SETS = ["n_particles=27", "dep_time=3e-3", "dt_dep=1e-6", "pulse_time=6e-3", "skin=3e-4", "dt=4e-7", "kscale=1e-2",
        "u_jet=300", "u_holes=150", "u_duct=30", "dump_time=5e-5", "ranks=1", "geom.stl_size=1.2", "geom.stl_curvature=12",
        "electro_every=1"]


def run_tiny(tmp_path_factory, sets, name="disperser"):
    """scene.py run of `sets` in a fresh folder: (folder, Scene, Params)."""
    out = tmp_path_factory.mktemp(name)
    s, p = S.parse_sets(sets)
    S.run(out, s, p, log=lambda m: None)
    return out, s, p


def assert_inside_walls(out, p, snaps):
    """Every position of the snapshots inside the STL solid (ray parity), or past the outlet disc
    in the outlet pipe (leaving)."""
    tri = np.concatenate([G.read_stl(out / f"{name}.stl")[0] for name in ("walls", "inlet", "outlet")])
    pts = np.concatenate([np.column_stack([s_["x"], s_["y"], s_["z"]]) for s_ in snaps])
    # a particle that crossed the outlet disc between two checks of fix massflow/mesh is leaving
    # (seen in a study run: 12 um below it), not outside the walls
    mm = 1e-3
    leaving = (pts[:, 2] < p.z_outlet * mm) & (np.hypot(pts[:, 0], pts[:, 1]) < p.r_outlet * mm)
    ok = ray_inside(pts, tri) | leaving
    assert ok.all(), pts[~ok][:5]
    return tri, pts


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    if not __import__("os").path.exists(DRIVER):
        pytest.skip("liggghts-tribo is not built")
    return run_tiny(tmp_path_factory, SETS)


def test_charge_particles_outlet_walls(tiny):
    out, s, p = tiny
    meta = json.loads((out / "scene.json").read_text())
    run = F.Run(out)
    n = meta["n_particles"]
    assert n == 27
    row = run.summary()
    # the check can fail: collisions with walls and between particles, charge moved, some left
    assert row["n_pw_events"] > 20 and row["n_pp_events"] > 0
    assert row["left_outlet"] > 0
    # inserted = inside + left through the outlet: the ids of the last dump and of the exits
    last = run.snaps[-1]
    inside = set(np.asarray(last["id"]).tolist())
    left = set(run.exits.tolist())
    assert not inside & left
    assert inside | left == set(range(1, n + 1))
    thermo = [ln.split() for ln in (out / "stdout.txt").read_text(errors="replace").splitlines()]
    # particles + walls conserve charge (started at 0): the charges inside, the charges the
    # leavers took away (from the event log) and what the walls received (the fix's counters)
    q_walls_fix = None
    for tok in thermo:
        if len(tok) == 9 and tok[0].isdigit() and int(tok[0]) == int(run.steps[-1]):
            q_walls_fix = float(tok[7])
    assert q_walls_fix is not None
    scale = abs(n * run.q_eq)
    assert row["q_inside"] + row["q_left"] + row["q_walls_received"] == pytest.approx(0, abs=1e-12 * scale)
    assert row["q_walls_received"] == pytest.approx(q_walls_fix, rel=1e-8, abs=1e-12 * scale)
    assert abs(row["q_sample"]) > 1e-3 * scale                  # charging happened
    # no charge beyond q_eq in magnitude (glass charges negatively against steel)
    for snap in run.snaps:
        q = np.asarray(snap["q"])
        assert np.all(q <= 0) and np.all(np.abs(q) <= abs(run.q_eq) * (1 + 1e-9))
    assert np.all(np.abs(run.q_final) <= abs(run.q_eq) * (1 + 1e-9))


def test_the_run_read_up_to_a_time_conserves_charge_and_particles(tiny):
    """Run(folder, t_end) (scene.py figures --until): the events, the snapshot and the exits up
    to t_end agree with each other as the whole run's do: at a snapshot time after the first
    particle left, inserted = inside + left and particles + leavers + walls conserve charge."""
    out, s, p = tiny
    full = F.Run(out)
    exit_t = sorted(float(ln.split()[1]) for f in out.glob("exits.txt*") for ln in f.read_text().splitlines()
                    if ln.split() and not ln.startswith("#"))
    t_mid = next(st * s.dt for st in full.steps if exit_t[0] < st * s.dt < full.steps[-1] * s.dt)
    run = F.Run(out, t_end=t_mid)
    row = run.summary()
    assert row["time_end"] == pytest.approx(t_mid)
    assert 0 < row["left_outlet"] <= full.summary()["left_outlet"]
    assert row["n_pw_events"] < full.summary()["n_pw_events"]
    inside = set(np.asarray(run.snaps[-1]["id"]).tolist())
    left = set(run.exits.tolist())
    assert not inside & left and inside | left == set(range(1, run.n + 1))
    scale = abs(run.n * run.q_eq)
    assert row["q_inside"] + row["q_left"] + row["q_walls_received"] == pytest.approx(0, abs=1e-12 * scale)


def test_no_particle_outside_the_walls(tiny):
    out, s, p = tiny
    snaps = list(iter_snapshots(out / "dump.deposition")) + list(iter_snapshots(out / "dump.disperser"))[::3]
    tri, pts = assert_inside_walls(out, p, snaps)
    assert len(pts) > 27 * 10
    # the test can fail: a point beyond the outer wall and one under the floor of the well
    assert not ray_inside(np.array([[0, 0, -0.5e-3], [0.0125, 0, 0.5e-3]]), tri).any()


def test_figures_of_the_tiny_run(tiny, tmp_path):
    out, s, p = tiny
    rows = F.all_figures([out], tmp_path, log=lambda m: None)
    for name in ("fig7_inside.png", "fig8_charge.png", "table4_6.csv"):
        assert (tmp_path / name).exists(), name
    pngs = sorted(tmp_path.glob("*.png"))
    assert all(f.read_bytes()[:8] == PNG_MAGIC for f in pngs)
    assert list(tmp_path.glob("particles_*.vtk"))
    r = rows[0]
    assert 0 < r["fraction_of_n_q_eq"] <= 1 + 1e-9                # (the strong stand-in saturates them)


def test_the_standin_duct_speed_is_the_designs():
    """u_duct = 0 (the default): the stand-in's duct speed carries the design's mass flow
    (design_estimates(), two ideal orifices) down the duct: u rho(1 bar, 25 C) pi r_duct^2 = mdot
    (4.11 g/s at the defaults, 7.8 m/s), and follows the geometry (a quarter of the flow with
    throats and nozzle half as wide); an explicit u_duct is used as given."""
    import math
    import re

    def speed(sets):
        s, p = S.parse_sets(sets)
        line = S.standin_field(s, p).strip().splitlines()[-1]
        return float(re.search(r"speeds (\S+) (\S+) (\S+)$", line).group(3)), p

    previous = ["geom.r_inlet=1.0", "geom.d_hole_bottom=1.0", "geom.d_hole_top=1.4", "geom.r_holes=10.0",
                "geom.ring_width=1.1"]
    for sets in ([], previous):
        u, p = speed(sets)
        mdot = G.design_estimates(p)["mass_flow_g_per_s"] * 1e-3
        rho = G.P_OUTLET / (G.R_AIR * G.T0)
        assert u * rho * math.pi * (p.r_duct * 1e-3) ** 2 == pytest.approx(mdot, rel=1e-12)
    assert speed([])[0] == pytest.approx(4 * speed(previous)[0], rel=1e-9)
    assert speed(["u_duct=30"])[0] == 30.0


def test_named_sets_expand_in_order_before_the_set_items():
    """--sets NAME (scene.SETS): the bundles' items in the order named, then the --set items, so a
    --set overrides a bundle and a later bundle an earlier one; the all-holes bundle gives the
    replay store's gas mesh and gas steps (with the capsule at 0.55 mm, as the flat annulus of the
    defaults needs on 1.1 mm background cells), the inclined-top bundle the top of the defaults until
    session 12, the fine-capsule bundle with all-holes the held study's mesh, the piso bundle its gas's
    numerics; an unknown name is refused by name."""
    s, p = S.parse_sets(S.expand_sets(["all-holes"]))
    assert (p.cell, p.hole_level, p.ring_above, p.ring_below, p.stl_size, p.stl_curvature) == (1.1, 2, 0.1, 0.1, 1.2, 12)
    assert (s.cfd_dt, s.interval) == (2e-6, 2e-5)
    assert (p.l_annulus, p.capsule_level) == (5.5, 1)
    assert p.r_top_end == pytest.approx(p.r_capsule - 5.5)
    assert S.parse_sets(S.expand_sets(["all-holes", "flat-annulus"]))[1] == p      # session 12's recipe
    q = S.parse_sets(S.expand_sets(["all-holes", "inclined-top"]))[1]
    assert (q.l_annulus, q.capsule_level, q.cell, q.hole_level) == (0.0, 0, 1.1, 2)
    assert q.r_top_end == pytest.approx(q.r_capsule)
    s, p = S.parse_sets(S.expand_sets(["all-holes", "flat-annulus"], ["geom.capsule_level=2", "cfd_dt=1e-6"]))
    assert (p.capsule_level, s.cfd_dt, s.interval) == (2, 1e-6, 2e-5)
    # the held study's mesh: all-holes with the capsule at 0.275 mm (N2); its gas PISO at steps of 1 us
    s, p = S.parse_sets(S.expand_sets(S.HELD_SETS))
    assert (p.capsule_level, p.cell, p.hole_level, p.l_annulus) == (2, 1.1, 2, 5.5)
    assert (s.cfd_dt, s.cfd_outer, s.interval) == (1e-6, 1, 2e-5)
    assert S.Scene().cfd_outer == 3 and S.parse_sets(S.expand_sets(["all-holes"]))[0].cfd_outer == 3
    assert p.cell / 2 ** p.capsule_level == 0.275
    s, p = S.parse_sets(S.expand_sets(["reduced"]))
    assert (s.kscale, s.dt, s.area, p.stl_size) == (1e-2, 4e-7, "hertz", 1.2)
    d = S.parse_sets([])[1]
    assert (d.l_annulus, d.capsule_level, d.cell) == (5.5, 0, 0.46)      # nothing named: the defaults
    with pytest.raises(SystemExit, match="--sets all_holes: unknown"):
        S.expand_sets(["all_holes"])


def test_named_sets_on_the_command_line():
    """scene.py params --sets all-holes --set cfd_dt=1e-6: the bundle's gas steps, the --set
    overriding it; --sets of an unknown name: exit non-zero, the name in the message."""
    import subprocess
    cli = [sys.executable, str(ROOT / "inputs" / "disperser" / "scene.py"), "params"]
    r = subprocess.run(cli + ["--sets", "all-holes", "--set", "cfd_dt=1e-6"], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    sc = json.loads(r.stdout)["scene"]
    assert (sc["cfd_dt"], sc["interval"]) == (1e-6, 2e-5)
    r = subprocess.run(cli + ["--sets", "wide"], capture_output=True, text=True, timeout=120)
    assert r.returncode != 0 and "--sets wide: unknown" in r.stderr


def test_study_held_gas_arguments_are_checked(tmp_path):
    """scene.py study: --hold without --gas held, a hold that is not a whole number of the held
    store's gas_write (4e-5 s) or after the pulse's end: exit non-zero, the option and its value in
    the message, before any run (nothing written)."""
    import subprocess
    cli = [sys.executable, str(ROOT / "inputs" / "disperser" / "scene.py"), "study", str(tmp_path / "o")]
    for extra, msg in ((["--hold", "1e-3"], "--hold 0.001 needs --gas held"),
                       (["--gas", "held", "--hold", "1e-5"], "--hold 1e-05 is not a whole number of gas_write"),
                       (["--gas", "held", "--hold", "3e-2"], "--hold 0.03 is after the pulse's end"),
                       (["--gas", "held", "--hold=-1e-3"], "--hold -0.001 must be a positive time"),
                       (["--gas", "wind"], "invalid choice: 'wind'")):
        r = subprocess.run(cli + extra, capture_output=True, text=True, timeout=120)
        assert r.returncode != 0 and msg in r.stderr, (extra, r.stderr[-500:])
    assert not (tmp_path / "o").exists()
    # a held gas in OUT made with another hold is refused, not replayed; a held folder without its
    # held.json (an interrupted run) too
    (tmp_path / "o2" / "held").mkdir(parents=True)
    cli2 = cli[:-1] + [str(tmp_path / "o2"), "--gas", "held"]
    r = subprocess.run(cli2, capture_output=True, text=True, timeout=120)
    assert r.returncode != 0 and "exists without held.json" in r.stderr, r.stderr[-500:]
    (tmp_path / "o2" / "held" / "held.json").write_text(json.dumps({"hold": 1e-3}))
    r = subprocess.run(cli2, capture_output=True, text=True, timeout=120)
    assert r.returncode != 0 and "holds a gas made with other gas, geometry, hold, pulse_time" in r.stderr, \
        r.stderr[-500:]
    assert sorted(x.name for x in (tmp_path / "o2").iterdir()) == ["held"]
