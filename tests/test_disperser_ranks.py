"""The coupled disperser on more than one rank (issue 11): the tiny coupled pulse of
test_disperser_coupled.py (27 beads, triboRhoGasFoam on the coarse snappyHexMesh mesh, two-way,
direct path, coupling.locate = mesh) on 1 DEM + 2 CFD ranks gives the particles of 1 + 1 ranks.
The 1 + 1 run is the scene's own (deposition, then the pulse); the 1 + 2 run repeats its pulse
from the same deposit with cfd.ranks = 2 (the gas mesh decomposed in two along x, across the
capsule's axis, so that the jets and the particles cross the cut)."""
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

from harness import DRIVER, ROOT
from test_disperser_coupled import SETS, openfoam_ready
from test_disperser_scene import run_tiny

sys.path.insert(0, str(ROOT / "postproc"))
sys.path.insert(0, str(ROOT / "cfd-coupler"))

from tribocoupler import rundir  # noqa: E402
from tribopost.dump import iter_snapshots  # noqa: E402

COLUMNS = ("x", "y", "z", "vx", "vy", "vz", "q")


@pytest.fixture(scope="module")
def one_and_two(tmp_path_factory):
    if not os.path.exists(DRIVER) or not openfoam_ready():
        pytest.skip("liggghts-tribo or triboRhoGasFoam is not built")
    sets = [x for x in SETS if not x.startswith(("pulse_time=", "gas_write="))] + ["pulse_time=2e-4", "gas_write=2e-4"]
    one, s, p = run_tiny(tmp_path_factory, sets, "disperser-1-1")
    two = tmp_path_factory.mktemp("disperser-1-2") / "run"
    rundir.copy(one, two, ignore=shutil.ignore_patterns("case", "dump.disperser", "checks.h5"))
    r = subprocess.run([sys.executable, str(ROOT / "cfd-coupler" / "run-coupled.py"), str(two / "scene.toml"),
                        "--dir", str(two), "--quiet", "--set", "cfd.ranks=2"], cwd=two,
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=1500,
                       env=dict(os.environ, OMPI_MCA_mpi_yield_when_idle="1"))   # 3 processes, 2 cores
    assert r.returncode == 0, r.stdout[-3000:]
    assert (two / "case" / "processor1").is_dir()
    return one, two


def test_two_cfd_ranks_give_the_particles_of_one(one_and_two):
    """Every snapshot of the pulse (0.2 ms: the jet rising, the first contacts): the same particles
    (ids), positions to 1e-10 of the box across the capsule, velocities and charges to 1e-6 of the
    largest (measured: positions equal to the dump's 10 digits, velocities 1.2e-7, charges 2.1e-8:
    the gas solve's sums in another order on two ranks), the same particles through the outlet;
    and the pulse moved the particles (the check can fail).  Later in the pulse the contacts grow
    the round-off (measured at 0.35 ms: velocities 1.8e-4, charges 3e-5): on 1 + 1 ranks a shift of
    one deposited bead by 1e-16 m (1e-12 of its x) grows at the same rate (velocities 1e-9 of the
    largest at 0.2 ms, 1.7e-6 at 0.35 ms, 3e-3 at 0.5 ms), hence the shortened pulse."""
    one, two = one_and_two
    a, b = list(iter_snapshots(one / "dump.disperser")), list(iter_snapshots(two / "dump.disperser"))
    assert len(a) == len(b) > 2
    worst = dict.fromkeys(COLUMNS, 0.0)
    for sa, sb in zip(a, b):
        assert sa.step == sb.step and list(sa["id"]) == list(sb["id"])
        for c in COLUMNS:
            worst[c] = max(worst[c], float(np.abs(np.asarray(sa[c]) - np.asarray(sb[c])).max(initial=0.0)))
    last = a[-1]
    size = 0.025                                                   # m, the box across the capsule
    vmax = max(float(np.abs(np.asarray(s_[c])).max(initial=0.0)) for s_ in a for c in ("vx", "vy", "vz"))
    qmax = max(float(np.abs(np.asarray(s_["q"])).max(initial=0.0)) for s_ in a)
    assert vmax > 0.01 and qmax > 0.0, (vmax, qmax)
    for c in ("x", "y", "z"):
        assert worst[c] <= 1e-10 * size, worst
    for c in ("vx", "vy", "vz"):
        assert worst[c] <= 1e-6 * vmax, (worst, vmax)
    assert worst["q"] <= 1e-6 * qmax, (worst, qmax)
    z0 = dict(zip(a[0]["id"], a[0]["z"]))
    moved = max(abs(z - z0[i]) for i, z in zip(last["id"], last["z"]) if i in z0)
    assert moved > 1e-6, moved                                    # m: the pulse moved the beads
    ex_a = [line.split()[0] for line in (one / "exits.txt").read_text().splitlines() if not line.startswith("#")]
    ex_b = [line.split()[0] for line in (two / "exits.txt").read_text().splitlines() if not line.startswith("#")]
    assert ex_a == ex_b
