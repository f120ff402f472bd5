"""The direct data path (coupling.data_path = "direct", docs/tribocoupler.md): DEM and CFD ranks
exchange point to point, the coupler only supervises.  It gives today's results (the coupler
daemon's data path) to round-off on every combination of DEM and CFD ranks, and a dead peer
still stops everything within seconds."""
import math
import subprocess
import time

import numpy as np
import pytest

from coupling_util import PY, RUNNER, foam_field, kill_mid_run, last_time, pids_with
from harness import ROOT
from test_coupling_cfd import D, H, LX, NX, RHO_P, bed_atoms, ergun, fixed_bed, openfoam_built  # noqa: F401


def p_field(case, cn):
    if cn > 1:
        subprocess.run(["bash", "-c", f". {ROOT}/cfd-coupler/openfoam-env.sh && "
                        f"reconstructPar -latestTime -case {case}"], check=True,
                       stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT, timeout=120)
    return np.array(foam_field(case, last_time(case), "p"), float)


def moving_atoms(nyz):
    """A loose bed of 60 moving particles (random positions and velocities up to 0.2 m/s): they
    cross cells and the DEM and CFD ranks' boundaries."""
    rng = np.random.default_rng(10007)
    lines = []
    for k in range(60):
        x = rng.uniform(0.6 * D, LX - 0.6 * D)
        y, z = rng.uniform(0.6 * D, nyz * H - 0.6 * D, 2)
        lines.append(f"create_atoms 1 single {x!r} {y!r} {z!r}")
    lines.append(f"set group all diameter {D} density {RHO_P}")
    for k in range(60):
        vx, vy, vz = rng.uniform(-0.2, 0.2, 3)
        lines.append(f"set atom {k + 1} vx {vx!r} vy {vy!r} vz {vz!r}")
    lines.append("fix integr all nve/sphere")
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("model,vf", [("A", "divided"), ("B", "centre")])
def test_direct_equals_daemon_on_any_ranks(tmp_path, model, vf):
    """A fixed bed (2 x 2 cells across): the gas pressure and the drag of every interval from the
    direct path on 1x1, 2x1, 1x2 and 2x2 DEM x CFD ranks equal the daemon path's (1e-10)."""
    ref, case, eps = fixed_bed(tmp_path / "daemon", model=model, end=0.005, nyz=2, vf=vf)
    assert ref.returncode == 0, ref.runner + ref.coupler[-2000:]
    p0 = p_field(case, 1)
    c0 = ref.checks()
    for dn, cn in ((1, 1), (2, 1), (1, 2), (2, 2)):
        out, case, _ = fixed_bed(tmp_path / f"direct{dn}x{cn}", model=model, end=0.005, nyz=2, vf=vf,
                                 dem_np=dn, cfd_np=cn, data_path="direct")
        assert out.returncode == 0, out.runner + out.coupler[-3000:] + out.stdout[-2000:]
        assert "direct data path" in out.stdout
        p = p_field(case, cn)
        assert np.abs(p - p0).max() <= 1e-10 * np.abs(p0).max(), ((dn, cn), np.abs(p - p0).max())
        c = out.checks()
        # one row per exchange in order, as the daemon path's (the DEM ranks send several at once)
        assert np.array_equal(c["interval"], c0["interval"]) and np.array_equal(c["n"], c0["n"])
        assert np.abs(c["p_particles"] - c0["p_particles"]).max() <= 1e-10 * np.abs(c0["p_particles"]).max()
        assert np.all(c["p_residual"] < 1e-12) and np.all(c["n_located"] == 640)
        vp = 640 * math.pi * D ** 3 / 6
        assert np.all(np.abs(c["v_solid_cells"] + c["v_dropped"] - vp) < 1e-12 * vp)
    # and the physics: Ergun's pressure drop (the daemon path's own test, here for direct)
    if model == "A" and vf == "divided":
        x = (np.arange(NX) + 0.5) * H
        pm = p0.reshape(2, 2, NX).mean(axis=(0, 1))
        g = -np.polyfit(x[3:-3], pm[3:-3], 1)[0] * 1.2
        assert abs(g / ergun(eps, 0.5) - 1) < 0.05


def test_direct_moving_particles_and_one_way(tmp_path):
    """Particles that move across cells and ranks: the same trajectories as the daemon path over
    20 intervals (DEM 2 ranks, CFD 2 ranks); one-way: the gas sees eps = 1."""
    runs = {}
    for path in ("daemon", "direct"):
        out, case, _ = fixed_bed(tmp_path / path, end=0.02, nyz=2, vf="divided", dem_np=2, cfd_np=2,
                                 data_path=path, atoms=moving_atoms(2))
        assert out.returncode == 0, out.runner + out.coupler[-3000:] + out.stdout[-2000:]
        runs[path] = out.checks()["p_particles"]
    a, b = runs["daemon"], runs["direct"]
    assert a.shape == b.shape and np.abs(a - b).max() <= 1e-9 * np.abs(a).max()
    out, case, _ = fixed_bed(tmp_path / "oneway", mode="one-way", end=0.005, data_path="direct")
    assert out.returncode == 0, out.runner + out.coupler[-2000:]
    assert np.all(np.array(foam_field(case, last_time(case), "voidfraction"), float) == 1.0)
    assert out.checks()["p_particles"][-1][0] > 0


def test_direct_dead_cfd_rank_stops_everything(tmp_path):
    """Killing a CFD rank mid-run in the direct path ends the run within 10 s, nothing left."""
    res = {}

    def go():
        res["out"] = fixed_bed(tmp_path, end=5.0, nyz=2, vf="divided", dem_np=2, cfd_np=2, data_path="direct")
    tag = str(tmp_path / "case")
    dt, alive = kill_mid_run(go, tmp_path / "run", tag, "triboGasFoam")
    assert not alive
    assert dt < 10
    out = res["out"][0]
    assert out.returncode != 0
    time.sleep(0.5)
    assert not pids_with(tag)
