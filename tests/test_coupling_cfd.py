"""Two-way coupling of liggghts-tribo and triboGasFoam through tribocoupler
(real processes, tiny meshes): fixed-bed pressure drop (Ergun), momentum and
volume checks, one-way mode, DEM x CFD rank counts, a dead CFD peer."""
import math
import os
import signal
import subprocess
import time

import numpy as np
import pytest

from coupling_util import (MU, PY, RHO_G, RUNNER, dem_script, foam_case, granular_head, foam_field, last_time,
                           pids_with, run_coupled)
from harness import ROOT, rel


@pytest.fixture(scope="module", autouse=True)
def openfoam_built():
    r = subprocess.run([str(ROOT / "cfd-coupler" / "setup-openfoam.sh")], stdout=subprocess.PIPE,
                       stderr=subprocess.STDOUT, text=True, timeout=900)
    assert r.returncode == 0, r.stdout[-3000:]


D, RHO_P = 1e-3, 2500.0
H = 2.5e-3          # cell size (2.5 d)
NX = 20
LX = NX * H


def bed_atoms(nx_cells=NX, ny=1, nz=1, per=2, ox=0.0):
    """per^3 particles in each cell on a lattice of spacing H/per (fixed bed)."""
    s = H / per
    lines = []
    for i in range(nx_cells * per):
        for j in range(ny * per):
            for k in range(nz * per):
                lines.append(f"create_atoms 1 single {ox + (i + 0.5) * s!r} {(j + 0.5) * s!r} "
                             f"{(k + 0.5) * s!r}")
    return "\n".join(lines) + f"\nset group all diameter {D} density {RHO_P}\n"


def ergun(eps, us, d=D, mu=MU, rho=RHO_G):
    return (150 * (1 - eps) ** 2 * mu * us / (eps ** 3 * d ** 2)
            + 1.75 * (1 - eps) * rho * us ** 2 / (eps ** 3 * d))


def box(nyz=1):
    return granular_head(f"0 {LX!r} 0 {nyz * H!r} 0 {nyz * H!r}", 1e-5, "neighbor 1e-4 bin")


def fixed_bed(tmp_path, model="A", dem_np=1, cfd_np=1, mode="two-way", us=0.5, end=0.02,
              nyz=1, vf="centre", drag="gidaspow", data_path="daemon", atoms=None, extra=()):
    eps = 1 - 8 * math.pi * D ** 3 / 6 / H ** 3
    case = foam_case(tmp_path / "case", (0, 0, 0), (LX, nyz * H, nyz * H), (NX, nyz, nyz),
                     us / eps, model=model, end=end, dt=1e-4,
                     eps0=1.0 if mode == "one-way" else eps)
    script = box(nyz) + (atoms or bed_atoms(ny=nyz, nz=nyz)) + f"""fix cpl all cfd/coupling timeout 60
thermo_style custom step f_cpl[1] f_cpl[2]
thermo_modify format float %.15g
thermo 500
run {int(round(end / 1e-5))}
"""
    out = run_coupled(script, tmp_path / "run",
                      ["--mode", mode, "--interval", 1e-3, "--drag", drag, "--model", model,
                       "--voidfraction", vf,
                       "--grid", 0, 0, 0, LX, nyz * H, nyz * H, NX, nyz, nyz,
                       "--rho-g", RHO_G, "--mu-g", MU, "--timeout", 60, "--data-path", data_path, *extra],
                      dem_np=dem_np, cfd_case=case, cfd_np=cfd_np)
    return out, case, eps


def pressure_gradient(case, ncells_x=NX, nyz=1):
    t = last_time(case)
    p = np.array(foam_field(case, t, "p"), float).reshape(nyz, nyz, ncells_x)[:, :, :].mean(axis=(0, 1))
    x = (np.arange(ncells_x) + 0.5) * H
    sl = slice(3, ncells_x - 3)
    return -np.polyfit(x[sl], p[sl], 1)[0] * RHO_G


@pytest.mark.parametrize("model", ["A", "B"])
def test_fixed_bed_ergun(tmp_path, model):
    """A fixed bed (eps = 0.732, Re_p = 33): -dp/dx of the gas = Ergun, 2 %;
    and momentum, volume and location checks of every interval."""
    out, case, eps = fixed_bed(tmp_path, model)
    assert out.returncode == 0, out.runner + out.coupler[-2000:] + out.stdout[-2000:]
    g = pressure_gradient(case)
    assert rel(g, ergun(eps, 0.5)) < 0.02, (g, ergun(eps, 0.5))
    c = out.checks()
    assert len(c["interval"]) == 21
    assert np.all(c["p_residual"] < 1e-12)
    assert np.all(c["n_located"] == 160) and np.all(c["n_lost"] == 0)
    vp = 160 * math.pi * D ** 3 / 6
    assert np.all(np.abs(c["v_solid_cells"] + c["v_dropped"] - vp) < 1e-12 * vp)
    # the exchanged force per bed volume: model A the drag alone, eps dp/L (the
    # particles' share (1 - eps) dp/L is the pressure-gradient force);
    # model B the whole fluid force dp/L
    fx = c["p_particles"][-1][0] / (H * H * LX)
    assert rel(fx, (eps if model == "A" else 1.0) * ergun(eps, 0.5)) < 0.02, fx


def test_one_way_gas_ignores_particles(tmp_path):
    """One-way: the gas sees eps = 1 and no source (p = 0 for slip walls),
    the particles still feel the drag."""
    out, case, eps = fixed_bed(tmp_path, mode="one-way")
    assert out.returncode == 0, out.runner + out.coupler[-2000:] + out.stdout[-2000:]
    assert abs(pressure_gradient(case)) < 1e-9 * ergun(eps, 0.5)
    ev = np.array(foam_field(case, last_time(case), "voidfraction"), float)
    assert np.all(ev == 1.0)
    assert out.checks()["p_particles"][-1][0] > 0


def test_ranks_dem_x_cfd_agree(tmp_path):
    """DEM x CFD ranks 1x1, 2x1, 1x2 give the same pressure field (1e-8)."""
    res = {}
    for dn, cn in ((1, 1), (2, 1), (1, 2)):
        out, case, eps = fixed_bed(tmp_path / f"{dn}x{cn}", dem_np=dn, cfd_np=cn, end=0.005,
                                   nyz=2, vf="divided")
        assert out.returncode == 0, out.runner + out.coupler[-3000:] + out.stdout[-2000:]
        if cn > 1:
            subprocess.run(["bash", "-c", f". {ROOT}/cfd-coupler/openfoam-env.sh && "
                            f"reconstructPar -latestTime -case {case}"], check=True,
                           stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT, timeout=120)
        res[(dn, cn)] = np.array(foam_field(case, last_time(case), "p"), float)
        res[(dn, cn, "f")] = out.checks()["p_particles"][-1]
    ref = res[(1, 1)]
    scale = np.abs(ref).max()
    for k in ((2, 1), (1, 2)):
        assert np.abs(res[k] - ref).max() <= 1e-8 * scale, (k, np.abs(res[k] - ref).max(), scale)
        f0 = res[(1, 1, "f")]
        assert np.abs(res[k + ("f",)] - f0).max() <= 1e-9 * np.abs(f0).max(), (res[k + ("f",)], f0)


def test_kill_cfd_ends_everything(tmp_path):
    """SIGKILL of the CFD process mid-run: everything ends within 10 s,
    non-zero exit, no process left."""
    eps = 1 - 8 * math.pi * D ** 3 / 6 / H ** 3
    case = foam_case(tmp_path / "case", (0, 0, 0), (LX, H, H), (NX, 1, 1), 0.5 / eps,
                     end=100.0, dt=1e-4, eps0=eps, write=10 ** 9)
    (tmp_path / "in.dem").write_text(box() + bed_atoms() + "fix cpl all cfd/coupling\nrun 100000000\n")
    runner = subprocess.Popen([PY, str(RUNNER), "--dir", str(tmp_path / "run"), "--dem-input",
                               str(tmp_path / "in.dem"), "--cfd-case", str(case), "--quiet", "--",
                               "--mode", "two-way", "--interval", "1e-3",
                               "--grid", "0", "0", "0", str(LX), str(H), str(H), str(NX), "1", "1",
                               "--rho-g", str(RHO_G), "--mu-g", str(MU)],
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    log = tmp_path / "run" / "coupler.log"
    deadline = time.time() + 60
    while time.time() < deadline and not (log.exists() and "handshake done" in log.read_text()):
        assert runner.poll() is None, runner.communicate()[0]
        time.sleep(0.2)
    time.sleep(1.5)
    victims = [l for l in pids_with(str(case)) if "triboGasFoam" in l]
    assert victims, pids_with(str(tmp_path))
    t0 = time.time()
    os.kill(int(victims[0].split()[0]), signal.SIGKILL)
    out, _ = runner.communicate(timeout=30)
    assert runner.returncode != 0, out
    assert time.time() - t0 < 10
    time.sleep(0.5)
    assert not pids_with(str(tmp_path)), pids_with(str(tmp_path))


def test_fluidised_bed_weight(tmp_path):
    """A bed of 480 spheres (1 mm, 2500 kg/m3) fluidised at U = 1.4 U_mf
    (U = 0.8 m/s; Gidaspow, divided void fraction, cells of 2.5 d): the time-averaged gas
    pressure drop equals the buoyant weight per area, 5 %."""
    W = 2 * H                # 2 x 2 cells cross-section, periodic in DEM
    NXF = 40
    LF = NXF * H
    us = 0.8
    case = foam_case(tmp_path / "case", (0, 0, 0), (LF, W, W), (NXF, 2, 2), us, model="A",
                     end=0.6, dt=1e-4, write=50, eps0=1.0, eps_inlet=1.0)
    atoms = []
    s = W / 4
    rng = np.random.default_rng(7)   # jitter: no metastable columns
    for i in range(30):
        for j in range(4):
            for k in range(4):
                dy, dz = rng.uniform(-0.1e-3, 0.1e-3, 2)
                atoms.append(f"create_atoms 1 single {0.6e-3 + i * 1.1e-3!r} "
                             f"{(j + 0.5) * s + dy!r} {(k + 0.5) * s + dz!r}")
    n = len(atoms)
    script = granular_head(f"0 {LF!r} 0 {W!r} 0 {W!r}", 5e-6, "neighbor 2e-4 bin", boundary="f p p",
                           friction=0.3) + f"""\
{chr(10).join(atoms)}
set group all diameter {D} density {RHO_P}
fix integr all nve/sphere
fix grav all gravity 9.81 vector -1 0 0
fix bottom all wall/gran model hertz tangential history primitive type 1 xplane 0.0
fix cpl all cfd/coupling timeout 60
compute xm all reduce max x
thermo_style custom step f_cpl[1] f_cpl[2] c_xm
thermo 10000
run {int(round(0.6 / 5e-6))}
"""
    out = run_coupled(script, tmp_path / "run",
                      ["--mode", "two-way", "--interval", 1e-3, "--drag", "gidaspow",
                       "--model", "A", "--voidfraction", "divided", "--gravity", -9.81, 0, 0,
                       "--grid", 0, 0, 0, LF, W, W, NXF, 2, 2,
                       "--rho-g", RHO_G, "--mu-g", MU, "--timeout", 60], cfd_case=case)
    assert out.returncode == 0, out.runner + out.coupler[-3000:] + out.stdout[-2000:]
    times = sorted((p.name for p in case.iterdir() if p.is_dir()
                    and p.name.replace(".", "").isdigit() and 0.2 <= float(p.name) <= 0.6 + 1e-9),
                   key=float)
    assert len(times) >= 15, times
    dps = []
    for t in times:
        p = np.array(foam_field(case, t, "p"), float).reshape(2, 2, NXF).mean(axis=(0, 1))
        dps.append((1.5 * p[0] - 0.5 * p[1]) * RHO_G)
    dp = float(np.mean(dps))
    weight = n * (RHO_P - RHO_G) * math.pi * D ** 3 / 6 * 9.81 / (W * W)
    print(f"fluidised bed: dp = {dp:.2f} Pa, weight/area = {weight:.2f} Pa")
    assert rel(dp, weight) < 0.05, (dp, weight, dps)
    # fluidised, not a fixed bed: the Ergun drop of the initial packing at
    # this flow would exceed the weight
    c = out.checks()
    assert np.all(c["n_lost"] == 0) and np.all(c["p_residual"] < 1e-12)


def test_momentum_conservation_explicit(tmp_path):
    """Two-way, moving particles, explicit force: every interval the force given
    to the particles equals minus the source taken from the gas (round-off), and
    the impulse the DEM applied over an interval is that force times T (T - dt/2 in the first
    interval: velocity Verlet applies the setup's force for half a step)."""
    W = 2 * H
    NXF = 16
    LF = NXF * H
    T = 1e-3
    case = foam_case(tmp_path / "case", (0, 0, 0), (LF, W, W), (NXF, 2, 2), 0.8, end=0.03,
                     dt=1e-4, eps0=1.0, eps_inlet=1.0)
    rng = np.random.default_rng(3)
    atoms = [f"create_atoms 1 single {x!r} {y!r} {z!r}" for x, y, z in
             zip(rng.uniform(1e-3, LF - 1e-3, 60), rng.uniform(0, W, 60), rng.uniform(0, W, 60))]
    script = granular_head(f"0 {LF!r} 0 {W!r} 0 {W!r}", 5e-6, "neighbor 2e-4 bin", boundary="f p p",
                           friction=0.3) + f"""\
{chr(10).join(atoms)}
set group all diameter 5e-4 density {RHO_P}
fix integr all nve/sphere
fix grav all gravity 9.81 vector -1 0 0
fix bottom all wall/gran model hertz tangential history primitive type 1 xplane 0.0
fix cpl all cfd/coupling force explicit timeout 60
run {int(round(0.03 / 5e-6))}
"""
    out = run_coupled(script, tmp_path / "run",
                      ["--mode", "two-way", "--interval", T, "--drag", "syamlal",
                       "--voidfraction", "divided", "--grid", 0, 0, 0, LF, W, W, NXF, 2, 2,
                       "--rho-g", RHO_G, "--mu-g", MU], cfd_case=case)
    assert out.returncode == 0, out.runner + out.coupler[-3000:] + out.stdout[-2000:]
    c = out.checks()
    assert len(c["interval"]) == 31
    pp, pg, imp = c["p_particles"], c["p_gas"], c["dem_impulse"]
    scale = np.abs(pp).max()
    assert np.abs(pp + pg).max() <= 1e-12 * scale
    # velocity Verlet: the setup's force acts for half a step only, the others for T
    dt = 5e-6
    assert np.abs(imp[1] - pp[0] * (T - 0.5 * dt)).max() <= 1e-12 * scale * T
    assert np.abs(imp[2:] - pp[1:-1] * T).max() <= 1e-12 * scale * T
    assert np.abs(pp[:, 0]).min() > 0 and np.ptp(pp[:, 0]) > 0.01 * scale   # it moved
