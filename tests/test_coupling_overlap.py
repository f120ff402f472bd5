"""The overlapped direct path (coupling.overlap = true, docs/tribocoupler.md): the DEM ranks
compute the drag of exchange n from the gas of exchange n - 1 and do not wait for the CFD ranks,
whose interval runs while the DEM runs the next.  Exact where it must be: the lag is exactly one
interval (a gas that does not see the particles), a steady state is the synchronous one, the
result does not depend on the DEM and CFD ranks, a dead peer still stops everything."""
import math
import time

import numpy as np
import pytest

from coupling_util import MU, RHO_G, foam_case, kill_mid_run, pids_with, run_coupled
from test_coupling_cfd import D, H, LX, NX, bed_atoms, box, ergun, openfoam_built  # noqa: F401
from test_coupling_direct import p_field

NYZ = 2


def bed(tmp, overlap, dem_np=1, cfd_np=1, mode="two-way", walls="slip", end=0.01, atoms=None, us=0.5):
    """A bed of 2 x 2 x 20 cells (fixed particles, 8 per cell, unless `atoms`), gas from x = 0."""
    eps = 1 - 8 * math.pi * D ** 3 / 6 / H ** 3
    case = foam_case(tmp / "case", (0, 0, 0), (LX, NYZ * H, NYZ * H), (NX, NYZ, NYZ), us / eps, end=end,
                     dt=1e-4, walls=walls, eps0=1.0 if mode == "one-way" else eps)
    script = box(NYZ) + (atoms or bed_atoms(ny=NYZ, nz=NYZ)) + f"""fix cpl all cfd/coupling timeout 20
thermo_style custom step f_cpl[1] f_cpl[2] f_cpl[6]
thermo_modify format float %.15g
thermo {int(round(end / 1e-5))}
run {int(round(end / 1e-5))}
"""
    out = run_coupled(script, tmp / "run",
                      ["--mode", mode, "--interval", 1e-3, "--drag", "gidaspow", "--voidfraction", "divided",
                       "--grid", 0, 0, 0, LX, NYZ * H, NYZ * H, NX, NYZ, NYZ, "--rho-g", RHO_G, "--mu-g", MU,
                       "--timeout", 60, "--data-path", "direct"] + (["--overlap"] if overlap else []),
                      dem_np=dem_np, cfd_case=case, cfd_np=cfd_np)
    assert out.returncode == 0, out.runner + out.coupler[-3000:] + out.stdout[-3000:]
    assert ("overlapped" in out.stdout) == overlap
    return out, case, eps


def test_overlap_lags_the_gas_by_exactly_one_interval(tmp_path):
    """One-way coupling (the gas never sees the particles, so both schemes have the same gas), a
    developing flow between no-slip walls, fixed particles: the drag of exchange n of the
    overlapped path is the synchronous path's drag of exchange n - 1 (to round-off), and that of
    exchange 0 is the synchronous one."""
    a = bed(tmp_path / "sync", False, mode="one-way", walls="noSlip")[0].checks()["p_particles"]
    b = bed(tmp_path / "overlap", True, mode="one-way", walls="noSlip")[0].checks()["p_particles"]
    scale = np.abs(a).max()
    assert np.abs(a[1:] - a[:-1]).max() > 1e-5 * scale   # the gas does change
    assert np.abs(b[0] - a[0]).max() <= 1e-12 * scale
    assert np.abs(b[1:] - a[:-1]).max() <= 1e-12 * scale, np.abs(b[1:] - a[:-1]).max() / scale


def test_overlap_steady_state_is_the_synchronous_one(tmp_path):
    """Two-way, a fixed bed run to its steady state: the gas pressure and the drag of the
    overlapped path equal the synchronous path's (1e-9); on the way they differ (the lag), and
    the bed's pressure gradient is Ergun's."""
    (sa, ca, eps), (sb, cb, _) = (bed(tmp_path / n, ov, end=0.03) for n, ov in (("sync", False), ("overlap", True)))
    pa, pb = p_field(ca, 1), p_field(cb, 1)
    assert np.abs(pb - pa).max() <= 1e-9 * np.abs(pa).max()
    a, b = sa.checks()["p_particles"], sb.checks()["p_particles"]
    scale = np.abs(a).max()
    assert np.abs(b[-1] - a[-1]).max() <= 1e-9 * scale
    assert np.abs(b[1:4] - a[1:4]).max() > 1e-9 * scale
    x = (np.arange(NX) + 0.5) * H
    g = -np.polyfit(x[3:-3], pb.reshape(NYZ, NYZ, NX).mean(axis=(0, 1))[3:-3], 1)[0] * RHO_G
    assert abs(g / ergun(eps, 0.5) - 1) < 0.05


def fast_atoms():
    """40 particles moving at up to 0.2 m/s in the first third of the channel (they cross cells
    and ranks) and one at 6 m/s along x into the empty rest: it leaves the cells requested for it
    (2.4 cells per interval) and its cells are fetched."""
    rng = np.random.default_rng(10009)
    lines = []
    for k in range(40):
        x = rng.uniform(0.6 * D, LX / 3)
        y, z = rng.uniform(0.6 * D, NYZ * H - 0.6 * D, 2)
        lines.append(f"create_atoms 1 single {x!r} {y!r} {z!r}")
    lines.append(f"create_atoms 1 single {LX / 3 + 1e-3!r} {2.4e-3!r} {2.6e-3!r}")
    lines.append(f"set group all diameter {D} density 2500")
    for k in range(40):
        vx, vy, vz = rng.uniform(-0.2, 0.2, 3)
        lines.append(f"set atom {k + 1} vx {vx!r} vy {vy!r} vz {vz!r}")
    lines.append("set atom 41 vx 6.0 vy 0.0 vz 0.0")
    lines.append("fix integr all nve/sphere")
    return "\n".join(lines) + "\n"


def test_overlap_does_not_depend_on_the_ranks(tmp_path):
    """Moving particles that cross cells and ranks, one of them fast (its cells fetched): the drag
    of every exchange on 2x1, 1x2, 2x2 DEM x CFD ranks equals 1x1's (1e-10)."""
    runs = {}
    for dn, cn in ((1, 1), (2, 1), (1, 2), (2, 2)):
        out = bed(tmp_path / f"{dn}x{cn}", True, dem_np=dn, cfd_np=cn, end=0.005, atoms=fast_atoms())[0]
        runs[dn, cn] = out.checks()["p_particles"]
        assert out.thermo()[-1]["cpl[6]"] > 0, "no cell was fetched"
    ref = runs[1, 1]
    for k, r in runs.items():
        assert r.shape == ref.shape and np.abs(r - ref).max() <= 1e-10 * np.abs(ref).max(), (k, np.abs(r - ref).max())


def test_overlap_dead_dem_rank_stops_everything(tmp_path):
    """Killing a DEM rank mid-run in the overlapped path ends the run within 10 s, nothing left."""
    res = {}

    def go():
        try:
            bed(tmp_path, True, dem_np=2, cfd_np=2, end=5.0)
        except AssertionError as e:   # bed() asserts success: here the run must fail
            res["failed"] = str(e)
    tag = str(tmp_path / "run")
    dt, alive = kill_mid_run(go, tmp_path / "run", tag, "liggghts-tribo")
    assert not alive
    assert dt < 10
    assert "failed" in res
    time.sleep(0.5)
    assert not pids_with(tag)
