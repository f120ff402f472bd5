"""The disperser with its gas replayed (gas_model = replay, docs/replay.md, docs/disperser-scene.md):
the tiny coupled disperser of test_disperser_coupled.py, its pulse's gas stored once by
`scene.py gas-store` (the gas alone, every coupling interval) and replayed one-way for the
particles.  The checks of the coupled run that do not need a solved gas hold for the replay
(charge conserved by particles + leavers + walls, inserted = inside + left, no particle outside
the walls, |q| <= |q_eq|), and the replayed pulse's gas is the stored one: the gas-only run and
the replay's particles see the same inlet jet."""
import subprocess
import sys

import pytest

from harness import DRIVER, ROOT
from test_disperser_coupled import SETS, openfoam_ready
from test_disperser_coupled import test_charge_particles_outlet_walls as charge_checks
from test_disperser_coupled import test_no_particle_outside_the_walls as walls_check
from test_disperser_scene import run_tiny

sys.path.insert(0, str(ROOT / "inputs" / "disperser"))

import scene as S  # noqa: E402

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
    """The replay's scene file is one-way from the store, its gas solver replayed the stored
    times (no gas solve, no gas fields written) and the particles were all located."""
    out, s, p = replayed
    toml = (out / "scene.toml").read_text()
    assert 'coupling = "one-way"' in toml and f'replay = "{s.gas_store}"' in toml
    log = (out / "cfd.log").read_text()
    assert "Replay: the stored gas of" in log and "PIMPLE: iteration" not in log and "Solving for" not in log
    assert not list((out / "case").glob("*/U"))[1:]        # only 0/U
    import h5py
    with h5py.File(out / "checks.h5") as f:
        assert (f["n_lost"][()] == 0).all()


def test_replay_without_a_store_is_an_error(tmp_path):
    r = subprocess.run([sys.executable, str(SCENE), "run", str(tmp_path / "x"), "--set", "gas_model=replay"],
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=120)
    assert r.returncode != 0 and "gas_model=replay needs --set gas_store=DIR" in r.stdout, r.stdout[-2000:]
