"""The scene file of a coupled run (cfd-coupler/tribocoupler/scene.py, docs/scene-file.md):
each fact written once and read by every part; wrong keys and values are errors that name them."""
import subprocess
import sys

import pytest

from harness import PY, ROOT

sys.path.insert(0, str(ROOT / "cfd-coupler"))
from tribocoupler import foamcase, scene as scenes  # noqa: E402

DUCT = ROOT / "inputs" / "duct" / "scene.toml"
BED = ROOT / "inputs" / "coupled-bed" / "scene.toml"
RUNNER = ROOT / "cfd-coupler" / "run-coupled.py"
COUPLER = ROOT / "cfd-coupler" / "coupler" / "tribocoupler.py"


def test_the_scenes_load_and_give_every_part_the_same_facts():
    s = scenes.load(DUCT)
    v = dict(scenes.liggghts_vars(s))
    # the DEM script, the coupler and the gas case read the same numbers
    assert float(v["dem_dt"]) == s["dem"]["dt"] == 5e-8
    assert int(v["coupling_nsteps"]) == 300 and s["coupling"]["interval"] == 1.5e-5
    a = scenes.daemon_args(s)
    assert a["interval"] == s["coupling"]["interval"] and a["rho_g"] == float(v["gas_density"]) == 1.29
    assert a["grid"] == [-1e-3, -1e-3, 0.0, 1e-3, 1e-3, 0.02, 10, 10, 40]
    assert [float(v[f"gravity_u{c}"]) for c in "xyz"] == [-1.0, 0.0, 0.0] and float(v["gravity_mag"]) == 9.81
    d = foamcase.dictionaries(s)
    # nu = mu / rho exactly, written from the same two numbers the coupler uses
    assert f"nu [0 2 -1 0 0 0 0] {1.8e-5 / 1.29!r};" in d["constant/transportProperties"]
    assert "(10 10 40)" in d["system/blockMeshDict"] and "modelType A;" in d["constant/couplingProperties"]
    assert "deltaT 1.5e-05;" in d["system/controlDict"] and "endTime 0.003;" in d["system/controlDict"]
    b = scenes.load(BED)
    assert scenes.daemon_args(b)["grid"] == [0.0, 0.0, 0.0, 0.1, 0.005, 0.005, 40, 2, 2]


def test_mesh_locate_keys_reach_the_coupler_and_the_case():
    s = scenes.load(DUCT, ["coupling.data_path=direct", "coupling.locate=mesh", "coupling.samples=64",
                           "cfd.solver=triboRhoGasFoam"])
    a = scenes.daemon_args(s)
    assert a["locate"] == "mesh" and a["samples"] == 64 and a["data_path"] == "direct"
    assert "application triboRhoGasFoam;" in foamcase.dictionaries(s)["system/controlDict"]


def test_templates_hold_no_copy_of_a_scene_fact():
    for case in (ROOT / "inputs/duct/case", ROOT / "inputs/coupled-bed/case"):
        for rel in foamcase.WRITTEN:
            assert not (case / rel).exists(), f"{case / rel} repeats what the scene file says"
        assert not list(case.rglob("*.in")), case


def test_overrides():
    s = scenes.load(DUCT, ["alpha=300", "charging.alpha=30", "run.end_time=6.01e-3", "mesh.hi[2]=0.004",
                           "effects.electrostatics=coulomb"])
    assert s["charging"]["alpha"] == 30.0                      # the later override wins
    assert s["run"]["end_time"] == pytest.approx(401 * 1.5e-5, rel=1e-12)   # whole intervals
    assert s["mesh"]["hi"] == [1e-3, 1e-3, 0.004]
    assert s["effects"]["electrostatics"] == "coulomb"
    s = scenes.load(DUCT, ["seed=10007"])
    assert dict(scenes.liggghts_vars(s))["seed"] == "10007"


@pytest.mark.parametrize("sets,msg", [
    (["nosuch=1"], "no DEM variable or key 'nosuch'"),
    (["density=1"], "'density' is a key of [gas] and [particles]: say SECTION.KEY"),
    (["coupling.nosuch=1"], "unknown key 'coupling.nosuch'"),
    (["coupling.interval=abc"], "key 'coupling.interval': expected a number, got 'abc'"),
    (["coupling.drag=stokes"], "key 'coupling.drag': expected one of gidaspow"),
    (["dem.dt=7e-8"], "coupling.interval 1.5e-05 s is not a whole number of DEM steps dem.dt 7e-08 s"),
    (["dem.ranks=0"], "key 'dem.ranks': expected a positive integer, got 0"),
    (["mesh.cells=[10, 10]"], "key 'mesh.cells': expected three integers"),
    (["mesh.hi[3]=1"], "index of 'mesh.hi[3]' must be 0, 1 or 2"),
    (["run.restart_interval=1e-5"], "run.restart_interval 1e-05 s is not a whole number of coupling intervals"),
    (["alpha"], "expected KEY=VALUE"),
    (["cfd.mesh=case"], "cfd.mesh = 'case' takes the template case's constant/polyMesh: leave out [mesh]"),
    (["coupling.locate=mesh"], "coupling.locate = 'mesh' needs coupling.data_path = 'direct'"),
    (["coupling.samples=15"], "key 'coupling.samples': expected 1, 14, 64 or 256"),
])
def test_bad_overrides_name_key_and_value(sets, msg):
    with pytest.raises(scenes.SceneError) as e:
        scenes.load(DUCT, sets)
    assert msg in str(e.value) and str(DUCT) in str(e.value)


def test_bad_files(tmp_path):
    text = DUCT.read_text()
    cases = {
        "unknown section [cfdd]": text + "\n[cfdd]\nx = 1\n",
        "unknown key 'gas.densty'": text.replace("density = 1.29", "densty = 1.29"),
        "missing key 'gas.density'": text.replace("density = 1.29", ""),
        "not valid TOML": text + "\n[[[\n",
        "key 'dem.input'": text.replace('input = "in.duct"', 'input = "in.nosuch"'),
    }
    for msg, t in cases.items():
        f = tmp_path / "scene.toml"
        f.write_text(t)
        (tmp_path / "in.duct").write_text("")
        (tmp_path / "case").mkdir(exist_ok=True)
        with pytest.raises(scenes.SceneError) as e:
            scenes.load(f)
        assert msg in str(e.value), (msg, str(e.value))


def test_run_coupled_and_coupler_reject_bad_keys_without_hanging(tmp_path):
    r = subprocess.run([PY, str(RUNNER), str(DUCT), "--dir", str(tmp_path), "--set", "charging.alpha=lots"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "key 'charging.alpha': expected a number, got 'lots'" in r.stderr, r.stderr
    assert not (tmp_path / "case").exists() and not (tmp_path / "coupler.log").exists()
    r = subprocess.run([PY, str(COUPLER), "--endpoint", f"ipc://{tmp_path}/c.sock", "--scene", str(DUCT),
                        "--set", "coupling.model=C"], capture_output=True, text=True, timeout=60)
    assert r.returncode != 0 and "key 'coupling.model': expected one of A, B, got 'C'" in r.stderr, r.stderr
    r = subprocess.run([PY, str(RUNNER), str(DUCT), "--dir", str(tmp_path), "--get", "coupling.interval"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and float(r.stdout.split()[-1]) == 1.5e-5


def test_key_table_in_the_docs_is_the_schema():
    doc = (ROOT / "docs" / "scene-file.md").read_text()
    assert scenes.describe() in doc, "docs/scene-file.md: paste tribocoupler.scene.describe() into it"
