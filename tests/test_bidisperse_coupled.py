"""The coupled bidisperse scene (inputs/bidisperse/scene.toml, docs/bidisperse-scene.md): a fully
periodic box (cyclic patches on all faces) whose gas triboGasFoam drives by a uniform pressure
gradient at a fixed mean superficial velocity (meanFlux), with the polydisperse Beetstra drag
(bvk-poly).  A fixed bidisperse lattice with the same content in every cell: the gas is uniform,
so the flux, the driving gradient and every particle's force have closed forms; the daemon and
direct data paths (drag.py and coupling_physics.cpp) give the same numbers."""
import math
import re
import subprocess

import numpy as np
import pytest

from coupling_util import MU as _MU, PY, RUNNER, k_bvk_poly  # noqa: F401
from harness import ROOT, rel

SCENE = ROOT / "inputs" / "bidisperse" / "scene.toml"
RHO_G, MU_G, RHO_P, G = 1.29, 19.1e-6, 1290.0, 9.81
D_S, D_L = 388e-6, 776e-6
H, NC = 2.5e-3, 2            # cell edge, cells per axis
U0 = 0.3                     # target mean superficial velocity, m/s (along z)


@pytest.fixture(scope="module", autouse=True)
def openfoam_built():
    r = subprocess.run([str(ROOT / "cfd-coupler" / "setup-openfoam.sh")], stdout=subprocess.PIPE,
                       stderr=subprocess.STDOUT, text=True, timeout=900)
    assert r.returncode == 0, r.stdout[-3000:]


def lattice(path):
    """2 x 2 x 2 sites per cell, small and large alternating: 4 + 4 in every cell."""
    n = 2 * NC
    s = H / 2
    rows, d = [], []
    for i in range(n):
        for j in range(n):
            for k in range(n):
                t = 1 if (i + j + k) % 2 else 2
                rows.append((t, (i + 0.5) * s, (j + 0.5) * s, (k + 0.5) * s))
                d.append(D_S if t == 1 else D_L)
    L = NC * H
    lines = ["bidisperse lattice", "", f"{len(rows)} atoms", "2 atom types", "",
             f"0 {L!r} xlo xhi", f"0 {L!r} ylo yhi", f"0 {L!r} zlo zhi", "", "Atoms", ""]
    lines += [f"{k + 1} {t} {dk!r} {RHO_P!r} {x!r} {y!r} {z!r}" for k, ((t, x, y, z), dk) in enumerate(zip(rows, d))]
    path.write_text("\n".join(lines) + "\n")
    return np.array(d)


def run_scene(tmp, data, dmean, data_path, steps=20, ranks=(1, 1)):
    L = NC * H
    sets = [f"mesh.hi=[{L!r}, {L!r}, {L!r}]", f"mesh.cells=[{NC}, {NC}, {NC}]",
            f"run.end_time={steps * 1e-4!r}", f"coupling.dmean={dmean!r}", f"cfd.mean_flux={U0!r}",
            f"coupling.data_path={data_path}", f"dem.vars.data={str(data)}", "dem.vars.integrate=0", "coupling.force=explicit",
            f"dem.vars.every={steps * 100}", f"flow.length={L!r}", f"dem.ranks={ranks[0]}",
            f"cfd.ranks={ranks[1]}"]
    cmd = [PY, str(RUNNER), str(SCENE), "--dir", str(tmp), "--quiet"]
    for s in sets:
        cmd += ["--set", s]
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=300)
    return p


def mean_flux_lines(cfd_log):
    pat = re.compile(r"meanFlux: flux (\S+) m/s, target (\S+), driving gradient (\S+) m/s\^2")
    return [tuple(map(float, m.groups())) for m in pat.finditer(cfd_log)]


def last_dump(path):
    import sys
    sys.path.insert(0, str(ROOT / "postproc"))
    from tribopost.dump import iter_snapshots
    snaps = list(iter_snapshots(path))
    s = snaps[-1]
    order = np.argsort(s["id"])
    return {k: np.asarray(s[k])[order] for k in ("id", "radius", "fz")}


def test_periodic_mean_flux_momentum_balance(tmp_path):
    """meanFlux holds <eps U>_z at U0 (1e-9); at the steady state the driving gradient carries
    the drag of the bed, A rho <eps> V = sum K_A(eps, d, U0/eps) U0/eps (closed form of bvk-poly,
    1e-6), which the exchanged momentum equals; each particle feels K_A u + V_p rho (A + g) - m g
    (the buoyancy of the driving gradient and of gravity); daemon and direct paths agree (1e-9),
    and so does the direct path on 2 DEM x 2 CFD ranks (meanFlux's sums over the CFD ranks)."""
    d = lattice(tmp_path / "lattice.data")
    dmean = (d ** 3).sum() / (d ** 2).sum()
    vcell = H ** 3
    eps = 1 - 4 * math.pi / 6 * (D_S ** 3 + D_L ** 3) / vcell
    u = U0 / eps
    K = np.array([k_bvk_poly(eps, dk, u, dmean, rho=RHO_G, mu=MU_G) for dk in d])
    vbox = (NC * H) ** 3
    A_expect = (K * u).sum() / (RHO_G * eps * vbox)
    res = {}
    for path, ranks in (("daemon", (1, 1)), ("direct", (1, 1)), ("direct", (2, 2))):
        wd = tmp_path / f"{path}{ranks[0]}x{ranks[1]}"
        p = run_scene(wd, tmp_path / "lattice.data", dmean, path, ranks=ranks)
        assert p.returncode == 0, p.stdout[-3000:]
        lines = mean_flux_lines((wd / "cfd.log").read_text())
        assert len(lines) >= 20
        flux, target, A = lines[-1]
        assert abs(flux - U0) < 1e-9 * U0 and target == U0
        assert rel(A, A_expect) < 1e-6, (A, A_expect)
        import h5py
        with h5py.File(wd / "checks.h5", "r") as f:
            pp, pg = f["p_particles"][-1], f["p_gas"][-1]
        assert rel(pp[2], (K * u).sum()) < 1e-6, (pp, (K * u).sum())
        assert abs(pp[2] + pg[2]) < 1e-9 * abs(pp[2])
        dump = last_dump(wd / "dump.bd")
        dd = 2 * dump["radius"]
        vp = math.pi / 6 * dd ** 3
        Kp = np.array([k_bvk_poly(eps, dk, u, dmean, rho=RHO_G, mu=MU_G) for dk in dd])
        # the drag of the last exchange (the gas there: the previous step's A, converged)
        f_expect = Kp * u + vp * RHO_G * (A + G) - RHO_P * vp * G
        assert np.max(np.abs(dump["fz"] - f_expect) / np.abs(Kp * u)) < 1e-6
        res[(path, ranks)] = (A, dump["fz"])
    ref = res[("daemon", (1, 1))]
    for key in (("direct", (1, 1)), ("direct", (2, 2))):
        assert rel(res[key][0], ref[0]) < 1e-9, key
        assert np.max(np.abs(res[key][1] - ref[1])) < 1e-9 * np.max(np.abs(ref[1])), key


def test_scene_rejects_mean_flux_without_cyclic_faces(tmp_path):
    """meanFlux along z needs zmin/zmax in a cyclic patch; a cyclic patch is two opposite faces;
    bvk-poly needs coupling.dmean."""
    import sys
    sys.path.insert(0, str(ROOT / "cfd-coupler"))
    from tribocoupler import scene as scenes
    s = scenes.load(SCENE)
    assert s["cfd"]["mean_flux_direction"] == [0.0, 0.0, 1.0]
    text = SCENE.read_text()
    pz = 'patches.pz = { type = "cyclic", faces = ["zmin", "zmax"] }'
    assert pz in text
    for new, word in (('patches.pz = { type = "wall", faces = ["zmin", "zmax"] }', "mean_flux_direction"),
                      ('patches.pz = { type = "cyclic", faces = ["zmin", "xmax"] }', "opposite")):
        f = tmp_path / "scene.toml"
        f.write_text(text.replace(pz, new))
        with pytest.raises(scenes.SceneError, match=word):
            scenes.load(f)
    with pytest.raises(scenes.SceneError, match="dmean"):
        scenes.load(SCENE, ["coupling.dmean=0"])
