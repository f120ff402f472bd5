"""One-way coupling from a stored gas history (cfd.replay, docs/replay.md): triboRhoGasFoam
replays the time directories of a gas-only run instead of solving, and the particles feel that
gas through the same locate/interpolate path as a live run.

The closed form: air at 10 m/s in a periodic box through fixed particles (the case
cfd-coupler/cases/rho-drag-decay, eps = 0.5, Ksl = 12 kg/(m^3 s)) slows down as the implicit
Euler sequence U_n = U0 (1 + dt/tau)^-n, tau = eps rho / Ksl (the solver reproduces it to 1e-11,
docs/triboRhoGasFoam.md).  A 109 um sphere held at rest in the replayed gas feels the
Syamlal-O'Brien drag of that U at the local density; between stored times the gas is linear in
time, and its error against the decay is the closed-form interpolation error of an exponential.
Replay at every exchange equals the live one-way run (the nozzle pulse) to round-off."""
import math
import re
import shutil
import subprocess
import sys

import numpy as np
import pytest

from coupling_util import PY, RR, RUNNER, bisect, foam_run, granular_head, k_syamlal
from harness import ROOT, rel
from test_coupling_cfd import openfoam_built  # noqa: F401

DECAY = ROOT / "cfd-coupler" / "cases" / "rho-drag-decay"
NOZZLE = ROOT / "cfd-coupler" / "cases" / "rho-nozzle"
D, MU = 109e-6, 1.827e-5
P0, T0, U0, KSL, EPS_GAS = 1e5, 298.15, 10.0, 12.0, 0.5
DT_CFD, DT_DEM, END = 1e-4, 1e-5, 0.02
XP = (0.055, 0.005, 0.005)        # a cell centre of the 10 x 1 x 1 box (cells of 10 mm)


def _template(dest, src=DECAY):
    """A scene template from a case: its mesh made, without the dictionaries the scene writes."""
    shutil.copytree(src, dest)
    foam_run(dest, "blockMesh")
    for rel_ in ("system/controlDict", "system/blockMeshDict", "constant/couplingProperties"):
        (dest / rel_).unlink()
    for log in dest.glob("log.*"):
        log.unlink()
    return dest


def _scene(tmp_path, write_interval=DT_CFD, replay=""):
    tmp_path.mkdir(parents=True, exist_ok=True)
    if not (tmp_path.parent / "template").exists():
        _template(tmp_path.parent / "template")
    (tmp_path / "in.dem").write_text(granular_head("0 0.1 0 0.01 0 0.01", DT_DEM, "neighbor 1e-4 bin") + f"""
create_atoms 1 single {XP[0]!r} {XP[1]!r} {XP[2]!r}
set group all diameter {D!r} density 2500
fix cpl all cfd/coupling timeout 60 force explicit
thermo_style custom step f_cpl[1] f_cpl[2]
thermo_modify format float %.17g
thermo ${{coupling_nsteps}}
run ${{run_nsteps}}
""")
    scene = tmp_path / "scene.toml"
    scene.write_text(scene_text("replay-decay", "../template", END, DT_DEM, DT_CFD, write_interval, DT_CFD,
                                replay, D, U0, 0.1))
    return scene


def scene_text(name, template, end, dem_dt, cfd_dt, write_interval, interval, replay, d_p, u_max, length):
    """The scene file of a one-way run on the template's own mesh (triboRhoGasFoam, located in
    the mesh, Syamlal-O'Brien drag); replay: the stored history ("" : the gas solved)."""
    return f"""[scene]
name = "{name}"
[run]
end_time = {end!r}
[dem]
input = "in.dem"
dt = {dem_dt!r}
[cfd]
case = "{template}"
dt = {cfd_dt!r}
write_interval = {write_interval!r}
mesh = "case"
solver = "triboRhoGasFoam"
replay = "{replay}"
[gas]
density = 1.2
viscosity = {MU!r}
[effects]
coupling = "one-way"
[coupling]
interval = {interval!r}
drag = "syamlal"
data_path = "direct"
locate = "mesh"
timeout = 60
[particles]
diameter = {d_p!r}
density = 2500.0
youngs_modulus = 5e6
poisson_ratio = 0.3
restitution = 0.9
[flow]
u_max = {u_max!r}
length = {length!r}
"""


def _run(scene, run, *extra, check=True):
    r = subprocess.run([PY, str(RUNNER), str(scene), "--dir", str(run), "--quiet", "--force", *extra],
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=300)
    if check:
        assert r.returncode == 0, r.stdout[-3000:] + _tail(run / "cfd.log") + _tail(run / "dem.log")
    return r


def _tail(p, n=3000):
    return p.read_text(errors="replace")[-n:] if p.exists() else ""


def _forces(run):
    """(step, x force on the particle) of the DEM's thermo lines."""
    rows = [l.split() for l in (run / "dem.log").read_text().splitlines()
            if re.match(r"\s*\d+\s+\S+\s+\S+\s*$", l)]
    return np.array([int(r[0]) for r in rows]), np.array([float(r[2]) for r in rows])


def _store(tmp_path):
    """The gas-only run of the decay case, every CFD step stored (once per module)."""
    store = tmp_path.parent / "store"
    if not (store / "case" / repr(END)).exists():
        scene = _scene(tmp_path.parent / "gas")
        _run(scene, store, "--gas-only")
    return store / "case"


def _subsampled(store, dest, m, step=DT_CFD):
    """A copy of the store (stored every `step` s) with every m-th time directory."""
    if dest.exists():
        shutil.rmtree(dest)
    shutil.copytree(store, dest, ignore=lambda d, names: [
        n for n in names if d == str(store) and re.fullmatch(r"[0-9.e-]+", n)
        and round(float(n) / step) % m != 0])
    return dest


def _felt_u(F, eps, rho):
    """The gas speed u whose Syamlal-O'Brien drag on the sphere at rest is F (K(u) u, monotone)."""
    return bisect(lambda u: k_syamlal(eps, D, u, rho=rho, mu=MU) * u - F, 1e-6, 2 * U0)


def _decay():
    rho = P0 * 28.96 / (RR * T0)
    tau = EPS_GAS * rho / KSL
    return rho, tau, lambda n: U0 * (1 + DT_CFD / tau) ** (-np.asarray(n, float))


def _replayed(d, store):
    """The decay scene replayed from `store` in d: the exchange numbers n, the force F on the
    sphere there, rho, tau, the decay U(n) and the eps of the sphere's cell."""
    _run(_scene(d, replay=str(store)), d / "run")
    steps, F = _forces(d / "run")
    rho, tau, U = _decay()
    return steps // round(DT_CFD / DT_DEM), F, rho, tau, U, 1 - math.pi / 6 * D ** 3 / 0.01 ** 3


@pytest.mark.usefixtures("openfoam_built")
def test_replay_gives_the_closed_form_drag(tmp_path):
    """Replay of the stored decay, one stored time per exchange: at every exchange the resting
    sphere feels K(U_n) U_n with U_n of the implicit Euler decay and rho = p M / (R T) (1e-9),
    although the run's own gas case would have stayed at 10 m/s (no solve: the particle's eps and
    no Ksl in the one-way gas).  The CFD side solved nothing (no gas fields written)."""
    n, F, rho, tau, U, eps = _replayed(tmp_path / "a", _store(tmp_path))
    assert len(F) == round(END / DT_CFD) + 1
    want = np.array([k_syamlal(eps, D, u, rho=rho, mu=MU) * u for u in U(n)])
    assert np.max(np.abs(F / want - 1)) < 1e-9, np.max(np.abs(F / want - 1))
    assert F[-1] < 0.7 * F[0]          # the decay is felt: U(0.02 s) = 0.66 U0
    assert not [d for d in (tmp_path / "a" / "run" / "case").iterdir() if re.fullmatch(r"[0-9.e-]+", d.name)
                and d.name != "0" and (d / "U").exists()]
    assert "Replay: the stored gas of" in (tmp_path / "a" / "run" / "cfd.log").read_text()


@pytest.mark.usefixtures("openfoam_built")
@pytest.mark.parametrize("m", [10, 40])
def test_replay_between_stored_times_is_linear(tmp_path, m):
    """Store interval m dt: the gas the sphere feels is the linear interpolation in time of the
    two stored gases around the exchange (1e-9 of U), and its largest error against the decay is
    the closed form of the linear interpolation of an exponential at the middle of an interval,
    (1 - q)^2 / (2 q) with q = (1 + dt/tau)^(-m/2) (to 1e-3 of itself)."""
    n, F, rho, tau, U, eps = _replayed(tmp_path / "b", _subsampled(_store(tmp_path), tmp_path / "store-sub", m))
    u = np.array([_felt_u(f, eps, rho) for f in F])
    a = (n // m) * m
    w = (n - a) / m
    lin = (1 - w) * U(a) + w * U(np.minimum(a + m, round(END / DT_CFD)))
    assert np.max(np.abs(u / lin - 1)) < 1e-9, np.max(np.abs(u / lin - 1))
    err = np.max(np.abs(u / U(n) - 1))
    q = (1 + DT_CFD / tau) ** (-m / 2)
    assert abs(err / ((1 - q) ** 2 / (2 * q)) - 1) < 1e-3, (err, (1 - q) ** 2 / (2 * q))


@pytest.mark.usefixtures("openfoam_built")
@pytest.mark.parametrize("m,reads,copies", [(10, 5, 15), (1, 50, 150)])
def test_replay_of_a_held_store_reads_each_directory_once(tmp_path, m, reads, copies):
    """The decay stored every m dt and held at 5 ms (freeze_store.py links the 5 ms directory
    under every later time, as the disperser's held gas): up to 5 ms the sphere feels the linear
    interpolation of the decay, from 5 ms on the decay's U(5 ms) (1e-9), and the solver reads each
    stored directory once: the times to 5 ms read (the start is the run's own state), the held
    ones copied from (or kept in) the snapshot of the same directory; m = 1: every exchange on a
    stored time."""
    sys.path.insert(0, str(ROOT / "inputs" / "disperser"))
    import freeze_store
    t_f = 5e-3
    sub = _subsampled(_store(tmp_path), tmp_path / f"store-{m}", m)
    freeze_store.freeze(sub, tmp_path / "held", t_f, END)
    n, F, rho, tau, U, eps = _replayed(tmp_path / "h", tmp_path / "held")
    u = np.array([_felt_u(f, eps, rho) for f in F])
    nf = round(t_f / DT_CFD)
    a = (np.minimum(n, nf) // m) * m
    w = (np.minimum(n, nf) - a) / m
    want = np.where(n >= nf, U(nf), (1 - w) * U(a) + w * U(np.minimum(a + m, nf)))
    assert len(u) == round(END / DT_CFD) + 1
    assert np.max(np.abs(u / want - 1)) < 1e-9, np.max(np.abs(u / want - 1))
    assert abs(u[-1] / U(nf) - 1) < 1e-9 and U(nf) < 0.95 * U0      # held at the decayed speed
    assert f"Replay: {reads} stored times read, {copies} copied" in (tmp_path / "h" / "run" / "cfd.log").read_text()


@pytest.mark.usefixtures("openfoam_built")
def test_replay_errors_name_the_key(tmp_path):
    """A history shorter than the run, one with a missing time and one without rho are refused
    before anything starts, naming cfd.replay and its value (exit 2); the solver refuses the
    same short history on its own (a hand-made case), naming the entry replay, and a replay
    without the coupler."""
    store = _store(tmp_path)
    short = tmp_path / "short"
    shutil.copytree(store, short, ignore=lambda d, names: [
        n for n in names if d == str(store) and re.fullmatch(r"[0-9.e-]+", n) and float(n) > 0.01 + 1e-9])
    gap = _subsampled(store, tmp_path / "gap", 1)
    shutil.rmtree(gap / "0.0051")
    norho = _subsampled(store, tmp_path / "norho", 10)
    (norho / "0.005" / "rho").unlink()
    for bad, why in ((short, "covers 0 to 0.01 s, the run needs 0 to 0.02 s"),
                     (gap, "not evenly spaced: 0.005 to 0.0052 s is 2 intervals"),
                     (norho, "the stored time 0.005 has no field rho")):
        scene = _scene(tmp_path / ("e-" + bad.name), replay=str(bad))
        r = _run(scene, tmp_path / ("e-" + bad.name) / "run", check=False)
        assert r.returncode == 2, r.stdout[-2000:]
        assert f"key 'cfd.replay' = '{bad}'" in r.stdout and why in r.stdout, r.stdout[-2000:]
    # the solver's own check: the written case of a replay scene, replayed against the short store
    run = tmp_path / "e-short" / "solver"
    scene = _scene(tmp_path / "e-ok", replay=str(store))
    subprocess.run([PY, str(RUNNER), str(scene), "--dir", str(run), "--gas-only"], stdout=subprocess.PIPE,
                   timeout=300)
    cp = run / "case" / "constant" / "couplingProperties"
    text = cp.read_text()
    for store_, why in ((short, f'replay "{short}": the stored history covers 0 to 0.01 s'),
                        (store, "replay needs coupler on")):
        cp.write_text(text + f'replay "{store_}";\n')
        r = subprocess.run(["bash", "-c", f". {ROOT}/cfd-coupler/openfoam-env.sh && triboRhoGasFoam -case {run}/case"],
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=120)
        assert r.returncode != 0 and why in r.stdout, r.stdout[-2000:]


def nozzle_box():
    """lo, hi (m) of the nozzle case's blockMesh (mm, scale 1e-3)."""
    bm = (NOZZLE / "system" / "blockMeshDict").read_text()
    pts = np.array([[float(x) for x in m.split()] for m in
                    re.findall(r"\(\s*([-0-9.e]+\s+[-0-9.e]+\s+[-0-9.e]+)\s*\)", bm)]) * 1e-3
    return pts.min(0), pts.max(0)


# four 53 um spheres in the contraction (fractions of the box)
NOZZLE_AT = ((0.2, 0.5, 0.5), (0.4, 0.45, 0.5), (0.6, 0.55, 0.5), (0.3, 0.6, 0.5))


def nozzle_scene(d, template, end, replay="", write_interval=1e-5, interval=1e-5, d_p=53e-6):
    """A one-way scene of the nozzle pulse (cfd-coupler/cases/rho-nozzle) with the spheres of
    NOZZLE_AT moving freely; dump.p: id x y z vx vy vz every exchange."""
    d.mkdir(parents=True, exist_ok=True)
    lo, hi = nozzle_box()
    atoms = "".join("create_atoms 1 single %r %r %r\n" % tuple(lo + (hi - lo) * np.array(f)) for f in NOZZLE_AT)
    (d / "in.dem").write_text(granular_head(" ".join(f"{a!r} {b!r}" for a, b in zip(lo, hi)), 1e-7,
                                            "neighbor 1e-5 bin") + atoms + f"""
set group all diameter {d_p!r} density 2500
fix integr all nve/sphere
fix cpl all cfd/coupling timeout 60
thermo_modify lost ignore
dump d all custom ${{coupling_nsteps}} dump.p id x y z vx vy vz
dump_modify d format "%d %.17g %.17g %.17g %.17g %.17g %.17g" sort id
run ${{run_nsteps}}
""")
    (d / "scene.toml").write_text(scene_text("replay-nozzle", template, end, 1e-7, 2e-6, write_interval, interval,
                                             replay, d_p, 300.0, 0.001))
    return d / "scene.toml"


def snapshots(dump):
    """{step: (N, 7) id x y z vx vy vz} of a dump of nozzle_scene."""
    out = {}
    for block in dump.read_text().split("ITEM: TIMESTEP")[1:]:
        lines = block.strip().splitlines()
        out[int(lines[0])] = np.array([[float(x) for x in l.split()] for l in
                                       lines[lines.index(next(l for l in lines if l.startswith("ITEM: ATOMS"))) + 1:]])
    return out


@pytest.mark.usefixtures("openfoam_built")
def test_replay_equals_the_live_one_way_run(tmp_path):
    """The nozzle pulse (cfd-coupler/cases/rho-nozzle: 1 -> 1.5 bar in 0.1 ms, jet above 200 m/s)
    with four 53 um spheres moving freely in the contraction: the live one-way run (the gas
    solved beside the particles) and the replay of a gas-only run stored at every exchange give
    the same positions and velocities at every exchange to round-off (1e-12), over the rise of
    the pulse to 0.2 ms."""
    tmpl = _template(tmp_path / "template", NOZZLE)
    lo, hi = nozzle_box()
    end = 2e-4
    _run(nozzle_scene(tmp_path / "gas", tmpl, end), tmp_path / "gas" / "run", "--gas-only")
    _run(nozzle_scene(tmp_path / "live", tmpl, end), tmp_path / "live" / "run")
    _run(nozzle_scene(tmp_path / "replay", tmpl, end, replay=tmp_path / "gas" / "run" / "case"),
         tmp_path / "replay" / "run")
    a, b = (snapshots(tmp_path / k / "run" / "dump.p") for k in ("live", "replay"))
    assert sorted(a) == sorted(b) and len(a) == round(end / 1e-5) + 1
    for step in a:
        assert a[step].shape == (4, 7)
        assert np.max(np.abs(a[step][:, 4:] - b[step][:, 4:])) <= 1e-12 * max(1.0, np.max(np.abs(a[step][:, 4:])))
        assert np.max(np.abs(a[step][:, 1:4] - b[step][:, 1:4])) <= 1e-12 * np.max(hi - lo)
    assert np.max(np.abs(a[max(a)][:, 4:])) > 1.0    # the jet did move them


@pytest.mark.usefixtures("openfoam_built")
def test_replay_on_two_cfd_ranks(tmp_path):
    """The nozzle on two CFD ranks: the gas-only run stores a decomposed history (each rank's
    processorN), the replay on two ranks reads it, and the spheres move as in the live one-way
    run on two ranks, bitwise (1e-12 bound) at every exchange."""
    tmpl = _template(tmp_path / "template", NOZZLE)
    end, two = 1e-4, ("--set", "cfd.ranks=2")
    _run(nozzle_scene(tmp_path / "gas", tmpl, end), tmp_path / "gas" / "run", "--gas-only", *two)
    assert (tmp_path / "gas" / "run" / "case" / "processor1" / "0.0001" / "rho").exists()
    _run(nozzle_scene(tmp_path / "live", tmpl, end), tmp_path / "live" / "run", *two)
    _run(nozzle_scene(tmp_path / "replay", tmpl, end, replay=tmp_path / "gas" / "run" / "case"),
         tmp_path / "replay" / "run", *two)
    a, b = (snapshots(tmp_path / k / "run" / "dump.p") for k in ("live", "replay"))
    assert sorted(a) == sorted(b) and len(a) == round(end / 1e-5) + 1
    for step in a:
        assert a[step].shape == (4, 7)
        assert np.max(np.abs(a[step][:, 4:] - b[step][:, 4:])) <= 1e-12 * max(1.0, np.max(np.abs(a[step][:, 4:])))
