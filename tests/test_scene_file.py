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


@pytest.mark.parametrize("contact", ["hooke", "hertz"])
def test_bed_contacts_come_from_the_scene(tmp_path, contact):
    """The coupled bed's DEM script takes its materials and its contact model from the scene file
    through inputs/contacts.in, as the duct does: with particles.contact = hooke the bottom wall
    is the linear spring of particles.stiffness K with the damping of walls.restitution e, so a
    particle (mass m) that hits it at 0.5 m/s stays in contact pi / (w0 sqrt(1 - z^2)),
    w0 = sqrt(K/m), z = -ln e / sqrt(pi^2 + ln^2 e), and leaves at e times its speed (closed form
    of the spring-dashpot, 1 %); with the default hertz (elastic: e = 1) the contact lasts the
    Hertz time 2.87 (m^2 / (R E*^2 v))^(1/5) (E* = E / (2 (1 - nu^2)), two equal materials), 3 %.
    Before, in.bed gave particles.contact to the pair style as it stood (LIGGGHTS's own hooke,
    not the scene's spring: the hooke case fails there)."""
    import math
    import re
    from harness import run
    K, v0 = 25.0, 0.5
    elastic = ["particles.restitution=1.0", "walls.restitution=1.0"] if contact == "hertz" else []
    s = scenes.load(BED, [f"particles.contact={contact}", f"particles.stiffness={K}", *elastic])
    var = dict(scenes.liggghts_vars(s))
    text = re.sub(r"\$\{(\w+)\}", lambda m: var.get(m.group(1), m.group(0)),
                  (ROOT / "inputs/coupled-bed/in.bed").read_text())
    lines = text.splitlines()
    head = "\n".join(lines[:next(k for k, l in enumerate(lines) if l.startswith("timestep")) + 1])
    bottom = next(l for l in lines if l.startswith("fix bottom"))
    d, rho, dt = s["particles"]["diameter"], s["particles"]["density"], s["dem"]["dt"]
    nsteps = 600
    script = f"""{head}
{bottom}
create_atoms 1 single {d / 2 + 2 * v0 * dt!r} 0.0025 0.0025
set atom 1 diameter {d!r} density {rho!r}
velocity all set {-v0} 0 0
fix integr all nve/sphere
variable gap equal x[1]-{d / 2!r}
variable vx equal vx[1]
thermo_style custom step v_gap v_vx
thermo_modify format float %.15g
thermo 1
run {nsteps}
"""
    # the included contacts.in gets the scene's values as the run script gives them: -var
    out = run(script, tmp_path, args=[x for kv in var.items() for x in ("-var", *kv)])
    assert out.returncode == 0, out.stdout[-3000:]
    rows = out.thermo()
    touching = [r for r in rows if r["gap"] < 0]
    t_c = len(touching) * dt
    m = rho * math.pi / 6 * d ** 3
    if contact == "hooke":
        e = s["walls"]["restitution"]
        z = -math.log(e) / math.sqrt(math.pi ** 2 + math.log(e) ** 2)
        expect = math.pi / (math.sqrt(K / m) * math.sqrt(1 - z * z))
        assert rows[-1]["vx"] == pytest.approx(e * v0, rel=0.01)
        assert t_c == pytest.approx(expect, rel=0.01), (t_c, expect)
    else:
        E, nu = s["particles"]["youngs_modulus"], s["particles"]["poisson_ratio"]
        Es = E / (2 * (1 - nu ** 2))
        expect = 2.87 * (m ** 2 / (d / 2 * Es ** 2 * v0)) ** 0.2
        assert t_c == pytest.approx(expect, rel=0.03), (t_c, expect)


def test_a_resume_applies_the_run_time_keys_and_refuses_physics_changes(tmp_path):
    """run-coupled --keep-case (the duct's `run.sh ... resume 1`): the kept case takes the scene's
    current cfd.timeout, end time and write interval (the start time the resume point set stays);
    a changed physics key is refused before anything runs, the message naming the key and both values."""
    import importlib.util
    spec = importlib.util.spec_from_file_location("run_coupled", RUNNER)
    rc = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(rc)
    small = ["mesh.cells=[2,2,4]"]
    case = tmp_path / "case"
    foamcase.write_case(scenes.load(DUCT, small), case, rc.foam_cfd_env(), tmp_path)
    cd = case / "system" / "controlDict"
    cd.write_text(cd.read_text().replace("startTime 0;", "startTime 0.0003;"))   # as resume_point --prune
    s = scenes.load(DUCT, small + ["cfd.timeout=123", "run.end_time=0.006", "cfd.write_interval=3e-4"])
    foamcase.resume_case(s, case)
    props = (case / "constant" / "couplingProperties").read_text()
    assert "couplerTimeout 123.0;" in props and "couplerTimeout 30.0;" not in props
    text = cd.read_text()
    assert "startTime 0.0003;" in text and "endTime 0.006;" in text
    assert f"writeInterval {round(3e-4 / s['cfd']['dt'])};" in text
    for bad, key, was, now in (("gas.viscosity=2e-5", "gas.viscosity", "1.8e-05", "2e-05"),
                               ("mesh.cells=[2,2,5]", "mesh.cells", "[2, 2, 4]", "[2, 2, 5]")):
        sets = small + [bad] if key != "mesh.cells" else [bad]
        r = subprocess.run([PY, str(RUNNER), str(DUCT), "--dir", str(tmp_path), "--keep-case", "--quiet"]
                           + [x for item in sets for x in ("--set", item)],
                           capture_output=True, text=True, timeout=60)
        assert r.returncode != 0 and f"key '{key}' is {now} but" in r.stderr and f"written with {was}" in r.stderr, \
            r.stderr
        assert not (tmp_path / "coupler.log").exists()
    assert "couplerTimeout 123.0;" in (case / "constant" / "couplingProperties").read_text()
