"""The disperser with its gas replayed (gas_model = replay, docs/replay.md, docs/disperser-scene.md):
the tiny coupled disperser of test_disperser_coupled.py, its pulse's gas stored once by
`scene.py gas-store` (the gas alone, every coupling interval) and replayed one-way for the
particles.  The checks of the coupled run that do not need a solved gas hold for the replay
(charge conserved by particles + leavers + walls, inserted = inside + left, no particle outside
the walls, |q| <= |q_eq|), and the replayed pulse's gas is the stored one: the gas velocity each
particle gets at an exchange is the stored U interpolated at it by OpenFOAM's own probes."""
import json
import subprocess
import sys
from pathlib import Path

import pytest

from harness import DRIVER, ROOT
from test_disperser_coupled import SETS, openfoam_ready
from test_disperser_coupled import test_charge_particles_outlet_walls as charge_checks
from test_disperser_coupled import test_no_particle_outside_the_walls as walls_check
from test_disperser_scene import run_tiny

sys.path.insert(0, str(ROOT / "inputs" / "disperser"))
sys.path.insert(0, str(ROOT / "cfd-coupler"))

import scene as S  # noqa: E402
from tribocoupler import rundir  # noqa: E402

SCENE = ROOT / "inputs" / "disperser" / "scene.py"


@pytest.fixture(scope="module")
def replayed(tmp_path_factory):
    import os
    if not os.path.exists(DRIVER) or not openfoam_ready():
        pytest.skip("liggghts-tribo or triboRhoGasFoam is not built")
    store = tmp_path_factory.mktemp("disperser-gas")
    # the store at every exchange (gas_write = the coupling interval of SETS: replay then exact)
    iv = next(x.split("=", 1)[1] for x in SETS if x.startswith("interval="))
    sets = [x for x in SETS if not x.startswith("gas_write=")] + [f"gas_write={iv}"]
    r = subprocess.run([sys.executable, str(SCENE), "gas-store", str(store), *(a for x in sets for a in ("--set", x))],
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=1800)
    assert r.returncode == 0, r.stdout[-3000:]
    return run_tiny(tmp_path_factory, [x if x != "gas_model=coupled" else "gas_model=replay" for x in sets]
                    + [f"gas_store={store / 'case'}"], "disperser-replay")


def test_replay_charge_and_count(replayed):
    """particles + leavers + walls conserve the charge; inserted = inside + left; |q| <= |q_eq|
    (the coupled run's checks, on the replayed gas)."""
    charge_checks(replayed)


def test_replay_no_particle_outside_the_walls(replayed):
    walls_check(replayed)


def test_replay_is_one_way_from_the_store(replayed):
    """The replay's scene file is one-way from the store and steps once per coupling interval (it
    solves no gas), and the particles were all located."""
    import tomllib
    out, s, p = replayed
    toml = (out / "scene.toml").read_text()
    assert 'coupling = "one-way"' in toml and f'replay = "{s.gas_store}"' in toml
    sc = tomllib.loads(toml)
    assert sc["cfd"]["dt"] == sc["coupling"]["interval"] == s.interval and s.cfd_dt < s.interval
    import h5py
    with h5py.File(out / "checks.h5") as f:
        assert (f["n_lost"][()] == 0).all()


def _snapshots(path):
    """{step: rows of a text dump (id x y z ux uy uz)}."""
    import numpy as np
    snaps = {}
    for blk in path.read_text().split("ITEM: TIMESTEP\n")[1:]:
        lines = blk.splitlines()
        n = int(lines[2])
        snaps[int(lines[0])] = np.array([[float(v) for v in line.split()] for line in lines[8:8 + n]])
    return snaps


def _probe_store(store, times, points, where):
    """OpenFOAM's own cellPoint interpolation of the stored U at `points` at the stored `times`
    (postProcess -func probes on a copy of the store's mesh and those times): [time][point] -> U."""
    import re
    import shutil
    import numpy as np
    import disperser_gasmesh as GM
    shutil.copytree(store / "constant", where / "constant")
    shutil.copytree(store / "system", where / "system")
    for name in times:
        shutil.copytree(store / name, where / name)
    locs = "\n".join(f"({x!r} {y!r} {z!r})" for x, y, z in points)
    (where / "system" / "probes").write_text(
        "FoamFile { version 2.0; format ascii; class dictionary; object probes; }\n"
        f'type probes; libs ("libsampling.so"); fields (U); interpolationScheme cellPoint; probeLocations ({locs});\n')
    r = subprocess.run(["postProcess", "-func", "probes", "-time", ",".join(times)], cwd=where, env=GM.foam_env(),
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=300)
    assert r.returncode == 0, r.stdout[-2000:]
    (f,) = (where / "postProcessing" / "probes").rglob("U")
    rows = [line for line in f.read_text().splitlines() if not line.startswith("#")]
    return [np.array([float(v) for v in re.sub(r"[()]", " ", row).split()[1:]]).reshape(-1, 3) for row in rows]


def test_the_particles_see_the_stored_gas(replayed, tmp_path):
    """One-way from a store written at every exchange, the gas velocity each particle gets at an
    exchange (fix cfd/coupling's per-atom u, dumped at the exchange steps of a rerun of the
    replay's pulse) is the stored U at that time interpolated at the particle by OpenFOAM's own
    cellPoint interpolation (postProcess probes on the store), to round-off (measured: bitwise);
    the stored U one stored interval earlier differs by far more (the check can fail: a replay
    off by one interval, or a gas that felt the particles)."""
    import shutil
    import numpy as np
    out, s, p = replayed
    run = tmp_path / "rerun"
    rundir.copy(out, run, ignore=shutil.ignore_patterns("case"))
    every = round(s.interval / s.dt)                      # DEM steps per exchange
    src = (run / "in.disperser").read_text()
    i = src.rindex("run ${pulse_steps}")
    (run / "in.disperser").write_text(
        src[:i] + f"dump g all custom {every} dump.gas id x y z f_cpl[2] f_cpl[3] f_cpl[4]\n"
        + 'dump_modify g format "%d %.17g %.17g %.17g %.17g %.17g %.17g"\n' + src[i:])
    r = subprocess.run([sys.executable, str(ROOT / "cfd-coupler" / "run-coupled.py"), str(run / "scene.toml"),
                        "--dir", str(run), "--quiet"], cwd=run, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                       text=True, timeout=600)
    assert r.returncode == 0, r.stdout[-3000:]
    snaps = _snapshots(run / "dump.gas")
    store = Path(s.gas_store)
    names = {round(float(d.name) / s.interval): d.name for d in store.iterdir()
             if d.is_dir() and d.name.replace(".", "").replace("e-", "").isdigit()}
    nex = round(s.pulse_time / s.interval)
    for k in (nex // 5, nex // 2, nex):                    # the jet rising, at its peak, at the end
        d = snaps[k * every]
        u = d[:, 4:7]
        prev, here = _probe_store(store, [names[k - 1], names[k]], d[:, 1:4], tmp_path / f"probe{k}")
        inside = np.abs(here).max(axis=1) < 1e10            # OpenFOAM's probes outside the mesh: -VGREAT
        assert inside.sum() >= 0.9 * len(d), (k, inside.sum())
        scale = np.abs(here[inside]).max()
        assert scale > 1.0, (k, scale)                       # a jet, m/s
        assert np.abs(u[inside] - here[inside]).max() <= 1e-12 * scale, (k, np.abs(u[inside] - here[inside]).max())
        assert np.abs(u[inside] - prev[inside]).max() > 1e-3 * scale, k


def test_replay_without_a_store_is_an_error(tmp_path):
    r = subprocess.run([sys.executable, str(SCENE), "run", str(tmp_path / "x"), "--set", "gas_model=replay"],
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=120)
    assert r.returncode != 0 and "gas_model=replay needs --set gas_store=DIR" in r.stdout, r.stdout[-2000:]


def test_study_on_the_held_gas(tmp_path):
    """scene.py study --gas held: the tiny case's sets (its mesh over the all-holes set), one case,
    the gas held from 0.2 ms of its 0.5 ms pulse.  The gas alone is stored on two ranks to 0.24 ms
    and reconstructed (every cell's U at the hold, the gas still changing before it), every stored
    time after the hold is the hold's fields, and the case replayed one-way on it passes the
    coupled run's checks (charge conserved by particles + leavers + walls, inserted = inside +
    left, |q| <= |q_eq|, every particle located at every exchange)."""
    import os
    import numpy as np
    if not os.path.exists(DRIVER) or not openfoam_ready():
        pytest.skip("liggghts-tribo or triboRhoGasFoam is not built")
    sets = [x for x in SETS if not x.startswith(("gas_model=", "gas_write="))]
    out = tmp_path / "held"
    cli = [sys.executable, str(SCENE), "study", str(out), "--gas", "held", "--hold", "2e-4", "--cases", "glass-109",
           "--jobs", "1", *(a for x in sets for a in ("--set", x))]
    r = subprocess.run(cli, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=1800)
    assert r.returncode == 0, r.stdout[-3000:]
    held = out / "held" / "case"
    from tribocoupler import foamfield as FF
    n_cells = int(max(FF.labels(held / "constant" / "polyMesh" / "owner"))) + 1
    u = {t: FF.array(held / t / "U", 3) for t in ("0.00016", "0.0002")}
    times = sorted((float(d.name), d) for d in held.iterdir() if d.is_dir() and d.name[0].isdigit())
    assert 5e-4 <= times[-1][0] < 5.4e-4          # the pulse's end rounded up to the store's 4e-5 s
    for t, d in times:
        if t > 2e-4 + 1e-12:
            assert (d / "U").resolve() == (held / "0.0002" / "U").resolve()
    for t in ("0.00016", "0.0002"):
        assert len(u[t]) == n_cells
    assert np.abs(u["0.0002"] - u["0.00016"]).max() > 1.0          # m/s: the jet still growing at the hold
    # the case's parameters as the study wrote them (scene.json): a replay on the held store, one gas rank
    meta = json.loads((out / "glass-109" / "scene.json").read_text())
    s, p = S.Scene(**meta["scene"]), S.G.Params(**meta["geometry"])
    assert (s.gas_model, Path(s.gas_store), s.cfd_ranks) == ("replay", held.resolve(), 1)
    toml = (out / "glass-109" / "scene.toml").read_text()
    assert 'coupling = "one-way"' in toml and f'replay = "{held.resolve()}"' in toml
    charge_checks((out / "glass-109", s, p))
    # the held gas was solved with the held sets' one outer corrector (piso), and held.json says so:
    # a held gas of three outer correctors in OUT is refused, not replayed
    assert "nOuterCorrectors 1;" in (out / "gas" / "case" / "system" / "fvSolution").read_text()
    made = json.loads((out / "held" / "held.json").read_text())
    assert made["gas"]["cfd_outer"] == 1
    made["gas"]["cfd_outer"] = 3
    (out / "held" / "held.json").write_text(json.dumps(made))
    r = subprocess.run(cli, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=300)
    assert r.returncode != 0 and "holds a gas made with other gas" in r.stdout, r.stdout[-2000:]
