"""The duct scene end to end, tiny: coupler + liggghts-tribo + triboGasFoam with
images on (inputs/duct/run.sh).  Its outputs pass checks that can fail."""
import math
import re
import subprocess

import h5py
import numpy as np
import pytest

from harness import ROOT, thermo_rows

QSAT = 2.7e-5 * math.pi * 60e-6 ** 2


def test_tiny_coupled_duct_with_images(tmp_path):
    out = tmp_path / "duct"
    p = subprocess.run([str(ROOT / "inputs/duct/run.sh"), str(out), "lz", "0.004", "tend", "4.5e-4",
                        "mdot", "1e-4", "alpha", "300", "images", "1", "every", "500"],
                       capture_output=True, text=True, timeout=900)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    assert "all parts finished" in p.stdout + p.stderr
    rows = thermo_rows((out / "dem.log").read_text())
    assert len(rows) >= 5
    for r in rows:
        # inserted = in the domain + left through the outlet, at every output
        assert r["Atoms"] == r["ins[1]"] - r["ins[2]"]
        # charge: particles + carried out + walls = 0 (walls hold minus what they gave)
        scale = max(abs(r["qw"]), 1e-30)
        assert abs(r["tc[3]"] + r["ins[3]"] + r["qw"]) <= 1e-9 * scale
    last = rows[-1]
    assert last["ins[2]"] > 0, "particles must reach the outlet"
    assert last["tc[2]"] > 0, "particles must hit the walls"
    with h5py.File(out / "duct.h5") as f:
        snaps = f["snapshots"]
        for k in snaps:
            q = snaps[k]["q"][()]
            for name in snaps[k]:
                assert np.all(np.isfinite(snaps[k][name][()])), (k, name)
            assert np.all(q <= QSAT * (1 + 1e-9)) and np.all(q >= 0)   # never above q_sat
            # bounded speeds: inserted at the local gas velocity (<= 21 m/s) plus noise, no
            # collision may throw a particle faster (the paper's 1e-7 s step does, see
            # test_duct_contacts.py)
            if len(q):
                v = np.sqrt(sum(snaps[k][c][()] ** 2 for c in ("vx", "vy", "vz")))
                assert v.max() < 40.0, (k, v.max())
        assert snaps[sorted(snaps)[-1]]["q"].attrs["units"] in (b"C", "C")
    with h5py.File(out / "checks.h5") as f:
        # the coupler's checks every interval: momentum conserved, particle volume accounted for
        # (p_residual is |p_particles + p_gas| relative to the momentum exchanged)
        assert np.all(np.abs(f["p_residual"][()]) <= 1e-12)
        vp, vs, vd = f["v_particles"][()], f["v_solid_cells"][()], f["v_dropped"][()]
        assert np.allclose(vs + vd, vp, rtol=1e-9, atol=1e-30)
        assert np.all(f["n_located"][()] + f["n_lost"][()] == f["n"][()])
        for name in f:
            assert f[name].attrs["units"] not in (b"unknown", "unknown", None), name


@pytest.mark.parametrize("args,msg", [
    (["foo", "1"], "unknown variable 'foo' (value '1')"),
    (["cells", "x"], "variable 'cells' expects a positive integer, got 'x'"),
    (["dzcell", "-1"], "variable 'dzcell' expects a positive length in m, got '-1'"),
    (["ddt", "2"], "variable 'ddt' expects 0 or 1, got '2'"),
    (["dt", "7e-8"], "is not a whole number of DEM steps dem.dt 7e-08 s"),
    (["alpha"], "variable 'alpha' has no value"),
    (["tend", "abc"], "key 'run.end_time': expected a number, got 'abc'"),
    (["tend", "-1"], "key 'run.end_time': expected a positive number, got -1.0"),
    (["images", "2"], "variable 'images' expects 0 or 1, got '2'"),
    (["coupling.drag", "stokes"], "key 'coupling.drag': expected one of gidaspow"),
    (["lz", "-1"], "variable 'lz' expects a positive length in m, got '-1'"),
    (["restart", "1e-5"], "run.restart_interval 1e-05 s is not a whole number of coupling intervals"),
    (["resume", "yes"], "variable 'resume' expects 0 or 1, got 'yes'"),
])
def test_run_script_rejects_bad_input(tmp_path, args, msg):
    p = subprocess.run([str(ROOT / "inputs/duct/run.sh"), str(tmp_path / "o"), *args],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode != 0 and msg in p.stderr, p.stderr


def test_resume_continues_the_coupled_run(tmp_path):
    """A run stopped after its restart point and resumed reaches the same state as one that ran
    through: the same particles inserted, deleted and in the duct, the same wall collisions,
    charges to 1e-3 (LIGGGHTS does not restore the pair contacts' tangential history exactly),
    one snapshot per output step, the simulated time continued."""
    common = ["lz", "0.004", "mdot", "1e-4", "alpha", "300", "images", "1", "every", "500", "restart", "3e-4"]

    def go(out, *extra):
        p = subprocess.run([str(ROOT / "inputs/duct/run.sh"), str(out), *common, *extra],
                           capture_output=True, text=True, timeout=900)
        assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
        return p

    go(tmp_path / "through", "tend", "6e-4")
    go(tmp_path / "stopped", "tend", "4.5e-4")
    p = go(tmp_path / "stopped", "tend", "6e-4", "resume", "1")
    assert "resuming" in p.stdout and "from step 6000" in p.stdout
    a = thermo_rows((tmp_path / "through" / "dem.log").read_text())[-1]
    b = thermo_rows((tmp_path / "stopped" / "dem.log").read_text())[-1]
    assert a["Step"] == b["Step"] == 12000 and b["simtime"] == pytest.approx(6e-4, rel=1e-12)
    for k in ("Atoms", "ins[1]", "ins[2]", "tc[2]"):
        assert a[k] == b[k], k
    for k in ("tc[3]", "qw", "ins[3]"):
        assert b[k] == pytest.approx(a[k], rel=1e-3), k
    steps = [int(l) for l in re.findall(r"ITEM: TIMESTEP\n(\d+)", (tmp_path / "stopped" / "dump.duct").read_text())]
    assert steps == list(range(0, 12001, 500))
    with h5py.File(tmp_path / "stopped" / "duct.h5") as f:
        assert len(f["snapshots"]) == len(steps)
    # the resumed run's progress and check log count from its restart point (t = 3e-4 s, exchange
    # 20 of 40 of 1.5e-5 s), not from 0: first and last progress lines, the ETA at the end
    clog = (tmp_path / "stopped" / "coupler.log").read_text()
    lines = re.findall(r"exchange (\d+)/(\d+) t = (\S+) s", clog)
    assert lines[0] == ("20", "40", "0.0003") and lines[-1] == ("40", "40", "0.0006"), lines
    assert re.findall(r"exchange 40/40 t = .*", clog)[-1].endswith("ETA 0.0 s"), clog[-2000:]
    with h5py.File(tmp_path / "stopped" / "checks.h5") as f:
        t = f["time"][:]
    assert t[0] == pytest.approx(3e-4, rel=1e-12) and t[-1] == pytest.approx(6e-4, rel=1e-12)
    # nothing to resume: a clear message, no run
    p = subprocess.run([str(ROOT / "inputs/duct/run.sh"), str(tmp_path / "none"), "resume", "1"],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode != 0 and "holds no run to continue" in p.stderr
