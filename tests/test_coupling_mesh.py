"""The coupling on any OpenFOAM mesh (coupling.locate = "mesh", docs/coupling-mesh.md): the CFD
ranks locate the particles in their own cells.  On a graded blockMesh and on a snappyHexMesh mesh
(split-hex polyhedra) of the same channel: the located cells equal a brute-force point-in-cell
test, the fixed bed's pressure drop is Ergun's, 1 vs 2 CFD ranks and 2 DEM ranks agree to
round-off, a particle outside the mesh is reported."""
import math
import re
import subprocess

import numpy as np
import pytest

from coupling_util import (MU, RHO_G, brute_force_cells, cell_data, foam_case, foam_field, granular_head,
                           last_time, rho_box_case as rho_box, run_coupled, snappy_box)
from harness import rel
from test_coupling_cfd import D, H, LX, RHO_P, bed_atoms, ergun, openfoam_built  # noqa: F401
from test_coupling_direct import moving_atoms, p_field

W = 2 * H          # the channel's width and height (5 mm)
# graded: along x 10 cells of 2.5 mm then 5 of 5 mm; across 1.25 mm then 3.75 mm
GRADED = ("(((0.5 0.6666666666666666 1) (0.5 0.3333333333333333 1)) "
          "((0.25 0.5 1) (0.75 0.5 1)) ((0.25 0.5 1) (0.75 0.5 1)))")


def channel(case, mesh, **kw):
    """The channel 0..LX x 0..W x 0..W as a graded blockMesh or a snappyHexMesh mesh (2.5 mm
    cubes, split once between x = 15 and 35 mm)."""
    if mesh == "graded":
        return foam_case(case, (0, 0, 0), (LX, W, W), (15, 2, 2), grading=GRADED, **kw)
    return snappy_box(case, (0, 0, 0), (LX, W, W), H, (0.015, -1, -1), (0.035, 1, 1), **kw)


def coupler_args(model="A", mode="two-way", drag="gidaspow", samples=14, extra=()):
    return ["--mode", mode, "--interval", 1e-3, "--drag", drag, "--model", model,
            "--rho-g", RHO_G, "--mu-g", MU, "--timeout", 60, "--data-path", "direct",
            "--locate", "mesh", "--samples", samples, *extra]


def mesh_bed(tmp_path, mesh, model="A", dem_np=1, cfd_np=1, end=0.02, atoms=None, us=0.5, samples=14):
    eps = 1 - 8 * math.pi * D ** 3 / 6 / H ** 3
    case = channel(tmp_path / "case", mesh, u_in=us / eps, model=model, end=end, dt=1e-4, eps0=eps)
    script = granular_head(f"0 {LX!r} 0 {W!r} 0 {W!r}", 1e-5, "neighbor 1e-4 bin") + \
        (atoms or bed_atoms(ny=2, nz=2)) + f"""fix cpl all cfd/coupling timeout 20
thermo_style custom step f_cpl[1] f_cpl[2]
thermo_modify format float %.15g
thermo 500
run {int(round(end / 1e-5))}
"""
    out = run_coupled(script, tmp_path / "run", coupler_args(model, samples=samples), dem_np=dem_np,
                      cfd_case=case, cfd_np=cfd_np)
    return out, case, eps


def _thermo_forces(dem_log):
    """f_cpl[2] (the x force on the particles) of the thermo lines (step f_cpl[1] f_cpl[2])."""
    return [float(l.split()[2]) for l in dem_log.splitlines() if re.match(r"\s*\d+\s+\S+\s+\S+\s*$", l)]


def _first_force(dem_log):
    return _thermo_forces(dem_log)[0]


def _last_force(dem_log):
    return _thermo_forces(dem_log)[-1]


@pytest.mark.parametrize("mesh,dn,cn,samples", [("graded", 1, 1, 64), ("snappy", 2, 2, 64),
                                               ("snappy", 1, 1, 1)])
def test_locate_equals_brute_force(tmp_path, mesh, dn, cn, samples):
    """150 particles (d = 1 mm, cells of 1.25 to 5 mm) at random places: the solid volume of each
    cell (from the written void fraction) is that of the particles' sample points that a
    brute-force point-in-cell test puts there (the samples outside the mesh count as lost volume);
    two particles outside the mesh are counted lost at every exchange and named in the coupler's
    warning."""
    import sys
    from harness import ROOT
    sys.path.insert(0, str(ROOT / "cfd-coupler"))
    from tribocoupler.grid import sample_points
    d = 1e-3
    case = channel(tmp_path / "case", mesh, u_in=0.0, end=2e-3, dt=1e-4, write=10)
    rng = np.random.default_rng(10009)
    x = rng.uniform((0, 0, 0), (LX, W, W), (150, 3))
    outside = np.array([[LX + 2e-3, 0.5 * W, 0.5 * W], [-1e-3, 0.2 * W, 0.7 * W]])
    lines = [f"create_atoms 1 single {p[0]!r} {p[1]!r} {p[2]!r}" for p in np.vstack([x, outside])]
    script = granular_head(f"-4e-3 {LX + 4e-3!r} 0 {W!r} 0 {W!r}", 1e-5, "neighbor 1e-4 bin") + \
        "\n".join(lines) + f"""
set group all diameter {d} density {RHO_P}
fix cpl all cfd/coupling timeout 20
run 200
"""
    out = run_coupled(script, tmp_path / "run", coupler_args(samples=samples), dem_np=dn, cfd_case=case,
                      cfd_np=cn)
    assert out.returncode == 0, out.runner + out.coupler[-3000:] + out.stdout[-2000:]
    if cn > 1:
        p_field(case, cn)     # reconstructs the latest time
    C, V = cell_data(case)
    eps = np.array(foam_field(case, last_time(case), "voidfraction"), float)[:, 0]
    vs = math.pi * d ** 3 / 6 / samples
    count = (1 - eps) * V / vs
    assert np.abs(count - np.rint(count)).max() < 1e-6
    pts = (x[:, None, :] + 0.5 * d * sample_points(samples)[None, :, :]).reshape(-1, 3)
    ref = brute_force_cells(case, pts)
    assert np.all(ref >= -1), "a random point on a face"
    assert np.array_equal(np.rint(count).astype(int), np.bincount(ref[ref >= 0], minlength=len(V)))
    assert brute_force_cells(case, x).min() >= 0
    c = out.checks()
    assert np.all(c["n_lost"] == 2) and np.all(c["n_located"] == 150)
    # the volume: in the cells, or lost (outside the mesh: the 2 particles, samples beyond a wall)
    v_lost = (2 * samples + np.sum(ref < 0)) * vs
    assert np.allclose(c["v_dropped"], v_lost, rtol=1e-12, atol=0)
    assert np.allclose(c["v_solid_cells"], 150 * samples * vs - np.sum(ref < 0) * vs, rtol=1e-12)
    assert re.search(r"2 particle\(s\) in no cell of the gas mesh .*\(0\.052 0\.0025 0\.0025\)", out.coupler)
    if mesh == "snappy":   # split-hex polyhedra: cells of 1.25 and 2.5 mm, some with more than 6 faces
        assert set(np.round(V / 1.5625e-8, 6)) == {0.125, 1.0}


@pytest.mark.parametrize("mesh", ["graded", "snappy"])
def test_fixed_bed_ergun_any_mesh(tmp_path, mesh):
    """The fixed bed of test_coupling_cfd (eps = 0.732) on the graded and the snappy mesh:
    -dp/dx = Ergun (2 %), the momentum the gas takes = the particles' (1e-12), every particle
    located and its volume in the cells."""
    out, case, eps = mesh_bed(tmp_path, mesh)
    assert out.returncode == 0, out.runner + out.coupler[-3000:] + out.stdout[-2000:]
    C, V = cell_data(case)
    p = np.array(foam_field(case, last_time(case), "p"), float)[:, 0]
    sel = (C[:, 0] > 3 * H) & (C[:, 0] < LX - 3 * H)
    g = -np.polyfit(C[sel, 0], p[sel], 1)[0] * RHO_G
    assert rel(g, ergun(eps, 0.5)) < 0.02, (g, ergun(eps, 0.5))
    c = out.checks()
    n = 640
    assert np.all(c["p_residual"] < 1e-12)
    assert np.all(c["n_located"] == n) and np.all(c["n_lost"] == 0)
    vp = n * math.pi * D ** 3 / 6
    assert np.all(np.abs(c["v_solid_cells"] + c["v_dropped"] - vp) < 1e-12 * vp)
    ev = np.array(foam_field(case, last_time(case), "voidfraction"), float)[:, 0]
    assert np.abs(ev - eps).max() < 1e-12
    # model A: drag eps dp/L plus the pressure-gradient force -V_p grad(p) = (1 - eps) dp/L per bed
    # volume: the whole force on the particles is dp/L (grad(p) reaches them in Pa/m)
    assert rel(c["p_particles"][-1][0] / (LX * W * W), eps * ergun(eps, 0.5)) < 0.02
    assert rel(_last_force(out.stdout) / (LX * W * W), ergun(eps, 0.5)) < 0.02, _last_force(out.stdout)
    print(f"{mesh}: -dp/dx / Ergun = {g / ergun(eps, 0.5):.4f}, force / (Ergun V) = "
          f"{_last_force(out.stdout) / (LX * W * W) / ergun(eps, 0.5):.4f}")


def test_mesh_ranks_agree(tmp_path):
    """Moving particles (64 sample points each) across cells and ranks on the graded mesh: the drag
    of every interval and the gas pressure on 1x1, 1x2 and 2x2 DEM x CFD ranks agree to round-off
    (1e-9)."""
    res = {}
    for dn, cn in ((1, 1), (1, 2), (2, 2)):
        out, case, _ = mesh_bed(tmp_path / f"{dn}x{cn}", "graded", dem_np=dn, cfd_np=cn, end=0.006,
                                atoms=moving_atoms(2), samples=64)
        assert out.returncode == 0, out.runner + out.coupler[-3000:] + out.stdout[-2000:]
        res[(dn, cn)] = out.checks()["p_particles"], p_field(case, cn)
    f0, p0 = res[(1, 1)]
    for k, (f, p) in res.items():
        print(k, "drag", np.abs(f - f0).max() / np.abs(f0).max(), "p", np.abs(p - p0).max() / np.abs(p0).max())
        assert f.shape == f0.shape and np.abs(f - f0).max() <= 1e-9 * np.abs(f0).max(), k
        assert np.abs(p - p0).max() <= 1e-9 * np.abs(p0).max(), k


# ---- Syamlal-O'Brien drag and the pressure-gradient force with the local gas density ----------
# Hand evaluation of the disperser paper's Eq. 9 (MFIX theory guide) for d = 109 um, rho_g = 1.169
# kg/m^3, mu = 1.827e-5 Pa s, |u - v| = 10 m/s:
#   Re = rho d w / mu = 1.169 * 109e-6 * 10 / 1.827e-5 = 69.7433
#   eps = 0.9: A = eps^4.14 = 0.646493, B = eps^2.65 = 0.756385 (eps > 0.85),
#     V_r = (A - 0.06 Re + sqrt((0.06 Re)^2 + 0.12 Re (2B - A) + A^2)) / 2 = 0.739874,
#     C_D = (0.63 + 4.8 / sqrt(Re / V_r))^2 = 1.264251,
#     K_gs = 3/4 (1 - eps) eps rho C_D w / (V_r^2 d) = 16718.97 kg/(m^3 s),
#     per particle K = K_gs V_p / (1 - eps) = 1.133673e-7 kg/s
#   eps = 0.6: A = 0.120655, B = 0.8 eps^1.28 = 0.416029, V_r = 0.390800, C_D = 0.978731,
#     K = 2.097165e-7 kg/s
SYAMLAL_HAND = [(0.9, 1.1336725e-07), (0.6, 2.0971652e-07)]


def test_syamlal_hand_values():
    """The coupler's Syamlal-O'Brien law (tribocoupler/drag.py; the C++ twin is checked by the
    compressible run below) equals the hand evaluation of Eq. 9 (1e-7)."""
    import sys
    from harness import ROOT
    sys.path.insert(0, str(ROOT / "cfd-coupler"))
    from tribocoupler import drag
    for eps, k in SYAMLAL_HAND:
        got = float(drag.law("syamlal")(np.array([eps]), np.array([109e-6]), 1.169, 1.827e-5,
                                        np.array([10.0]))[0])
        assert rel(got, k) < 1e-7, (eps, got, k)




@pytest.mark.parametrize("mode", ["one-way", "two-way"])
def test_compressible_gas_syamlal_local_density(tmp_path, mode):
    """triboRhoGasFoam through the same path: a 109 um sphere at 1 m/s in air at rest at 2 bar
    (rho = p M / (R T) = 2.33646 kg/m^3, twice the coupler's --rho-g): the first drag force is
    -K v with K of Eq. 9 at the local density and the void fraction of the particle's cell
    (1e-9); two-way, the momentum the gas takes is the particles' (1e-12)."""
    from coupling_util import RR, k_syamlal
    L, n, d = 0.01, 4, 109e-6
    p0, T0, mu = 2e5, 298.15, 1.827e-5
    rho = p0 * 28.96 / (RR * T0)
    case = rho_box(tmp_path / "case", L, n, p0, T0)
    xc = 1.5 * L / n          # a cell centre: cellPoint gives the cell's value there
    script = granular_head(f"0 {L!r} 0 {L!r} 0 {L!r}", 1e-6, "neighbor 1e-4 bin") + f"""
create_atoms 1 single {xc!r} {xc!r} {xc!r}
set group all diameter {d} density 2500 vx 1.0
fix integr all nve/sphere
fix cpl all cfd/coupling timeout 20 force explicit
thermo_style custom step f_cpl[1] f_cpl[2]
thermo_modify format float %.15g
thermo 100
run 1000
"""
    out = run_coupled(script, tmp_path / "run",
                      ["--mode", mode, "--interval", 1e-5, "--drag", "syamlal", "--model", "A",
                       "--rho-g", 1.2, "--mu-g", mu, "--timeout", 60, "--data-path", "direct",
                       "--locate", "mesh"], cfd_case=case)
    assert out.returncode == 0, out.runner + out.coupler[-3000:] + out.stdout[-2000:]
    eps = 1 - math.pi / 6 * d ** 3 / (L / n) ** 3
    K = k_syamlal(eps, d, 1.0, rho=rho, mu=mu)
    assert rel(_first_force(out.stdout), -K * 1.0) < 1e-9, (_first_force(out.stdout), -K)
    c = out.checks()
    assert np.all(c["n_lost"] == 0)
    if mode == "two-way":
        assert np.all(c["p_residual"] < 1e-12)


def test_scene_on_a_snappy_mesh(tmp_path):
    """The coupled-bed scene (inputs/coupled-bed) on a snappyHexMesh mesh of its column, from a
    scene file: cfd.mesh = "case" (the template's constant/polyMesh), coupling.locate = "mesh".
    Every particle is located at every exchange and the gas takes the particles' momentum."""
    import shutil
    from harness import PY, ROOT
    from coupling_util import RUNNER
    src = ROOT / "inputs" / "coupled-bed"
    shutil.copytree(src / "case", tmp_path / "scene" / "case")
    shutil.copy(src / "in.bed", tmp_path / "scene" / "in.bed")
    mesh = snappy_box(tmp_path / "mesh", (0, 0, 0), (0.1, 0.005, 0.005), 2.5e-3, (0.04, -1, -1), (0.06, 1, 1),
                      u_in=0.0)
    shutil.copytree(mesh / "constant" / "polyMesh", tmp_path / "scene" / "case" / "constant" / "polyMesh")
    # the template's Laplacians are uncorrected (its block mesh is orthogonal): corrected on this one
    fvs = tmp_path / "scene" / "case" / "system" / "fvSchemes"
    fvs.write_text(fvs.read_text().replace("linear uncorrected", "linear corrected")
                   .replace("default uncorrected", "default corrected"))
    assert "uncorrected" not in fvs.read_text().split("\nddtSchemes")[1]
    text = (src / "scene.toml").read_text()
    text = re.sub(r"\n\[mesh\]\n(?:[^\[\n][^\n]*\n|\n)*", "\n", text)   # the mesh is the case's
    text = text.replace('input = "in.bed"', 'input = "in.bed"\nvars = { mesh_lo_x = 0.0, mesh_hi_x = 0.1, '
                        'mesh_lo_y = 0.0, mesh_hi_y = 0.005, mesh_lo_z = 0.0, mesh_hi_z = 0.005 }')
    text = text.replace('case = "case"', 'case = "case"\nmesh = "case"')
    text = text.replace('[coupling]\n', '[coupling]\ndata_path = "direct"\nlocate = "mesh"\n')
    assert "[mesh]" not in text and 'locate = "mesh"' in text
    (tmp_path / "scene" / "scene.toml").write_text(text)
    r = subprocess.run([PY, str(RUNNER), str(tmp_path / "scene" / "scene.toml"), "--dir", str(tmp_path / "run"),
                        "--set", "run.end_time=0.01"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                       text=True, timeout=300)
    log = (tmp_path / "run" / "coupler.log").read_text() if (tmp_path / "run" / "coupler.log").exists() else ""
    assert r.returncode == 0, r.stdout[-3000:] + log[-2000:]
    import h5py
    with h5py.File(tmp_path / "run" / "checks.h5", "r") as f:
        c = {k: f[k][()] for k in f}
    assert len(c["n"]) == 11 and np.all(c["n_located"] == 480) and np.all(c["n_lost"] == 0)
    assert np.all(c["p_residual"] < 1e-12)
    assert "located in the CFD mesh" in (tmp_path / "run" / "dem.log").read_text()


@pytest.mark.parametrize("locate", ["mesh", "grid"])
def test_compressible_fixed_bed_ergun(tmp_path, locate):
    """The fixed bed under triboRhoGasFoam (air at 1 bar, 25 C; Ergun with the local density and
    mu = 1.827e-5 Pa s), on the graded mesh (locate mesh) and on the uniform grid of the direct
    path (locate grid, which sends grad(p)/rho): -dp/dx = Ergun (2 %) and the whole force on the
    particles is dp/L times the bed volume (drag plus -V_p grad(p)), 2 %."""
    from coupling_util import RR, rho_channel_case
    mu, p0, T0 = 1.827e-5, 1e5, 298.15
    rho = p0 * 28.96 / (RR * T0)
    eps = 1 - 8 * math.pi * D ** 3 / 6 / H ** 3
    end = 0.02
    n = (15, 2, 2) if locate == "mesh" else (20, 2, 2)
    case = rho_channel_case(tmp_path / "case", (0, 0, 0), (LX, W, W), n, 0.5 / eps, p0, T0, eps0=eps,
                            end=end, dt=1e-4, grading=GRADED if locate == "mesh" else "(1 1 1)")
    script = granular_head(f"0 {LX!r} 0 {W!r} 0 {W!r}", 1e-5, "neighbor 1e-4 bin") + \
        bed_atoms(ny=2, nz=2) + f"""fix cpl all cfd/coupling timeout 20
thermo_style custom step f_cpl[1] f_cpl[2]
thermo_modify format float %.15g
thermo 500
run {int(round(end / 1e-5))}
"""
    out = run_coupled(script, tmp_path / "run",
                      ["--mode", "two-way", "--interval", 1e-3, "--drag", "gidaspow", "--model", "A",
                       "--mu-g", mu, "--timeout", 20, "--data-path", "direct", "--locate", locate,
                       *(["--rho-g", 1.2] if locate == "mesh" else
                         ["--rho-g", rho, "--voidfraction", "divided", "--grid", 0, 0, 0, LX, W, W, *n])],
                      cfd_case=case)
    assert out.returncode == 0, out.runner + out.coupler[-3000:] + out.stdout[-2000:]
    C, V = cell_data(case)
    p = np.array(foam_field(case, last_time(case), "p"), float)[:, 0]
    sel = (C[:, 0] > 3 * H) & (C[:, 0] < LX - 3 * H)
    g = -np.polyfit(C[sel, 0], p[sel], 1)[0]
    ref = ergun(eps, 0.5, mu=mu, rho=rho)
    f = _last_force(out.stdout) / (LX * W * W)
    print(f"compressible, locate {locate}: -dp/dx / Ergun = {g / ref:.4f}, force / (Ergun V) = {f / ref:.4f}")
    assert rel(g, ref) < 0.02, (g, ref)
    assert rel(f, ref) < 0.02, (f, ref)
    assert np.all(out.checks()["p_residual"] < 1e-12)


def test_one_way_on_a_snappy_mesh(tmp_path):
    """One-way on the snappy mesh: the gas sees eps = 1 and no source (p = 0 with slip walls), the
    particles still feel the drag of the gas through the bed."""
    eps = 1 - 8 * math.pi * D ** 3 / 6 / H ** 3
    case = channel(tmp_path / "case", "snappy", u_in=0.5 / eps, end=0.005, dt=1e-4, eps0=1.0)
    script = granular_head(f"0 {LX!r} 0 {W!r} 0 {W!r}", 1e-5, "neighbor 1e-4 bin") + bed_atoms(ny=2, nz=2) + \
        "fix cpl all cfd/coupling timeout 20\nrun 500\n"
    out = run_coupled(script, tmp_path / "run", coupler_args(mode="one-way"), cfd_case=case)
    assert out.returncode == 0, out.runner + out.coupler[-3000:] + out.stdout[-2000:]
    assert np.all(np.array(foam_field(case, last_time(case), "voidfraction"), float) == 1.0)
    assert np.abs(np.array(foam_field(case, last_time(case), "p"), float)).max() < 1e-9
    c = out.checks()
    assert np.all(c["n_lost"] == 0) and c["p_particles"][-1][0] > 0


# ---- particles in no cell at a wall (coupling.near_wall, docs/coupling-mesh.md) --------------
def _near_wall_run(tmp_path, case, atoms, d, cn):
    """The particles at the positions atoms (diameter d, at rest) in the channel of case on cn CFD
    ranks, --near-wall 0.5 and Syamlal-O'Brien drag, 200 DEM steps of 1e-5 s (the 2 ms of the
    case); the run, checked to have ended well.  The DEM waits up to 60 s for an exchange: the gas's
    first steps on two ranks took 21 s of wall at a load of 4-6 (10 s of CPU), past a 20 s deadline."""
    script = granular_head(f"-4e-3 {LX + 4e-3!r} -4e-3 {W!r} 0 {W!r}", 1e-5, "neighbor 1e-4 bin") + \
        "".join(f"create_atoms 1 single {x!r} {y!r} {z!r}\n" for x, y, z in atoms) + f"""
set group all diameter {d} density {RHO_P}
fix cpl all cfd/coupling timeout 60 force explicit
thermo_style custom step f_cpl[1] f_cpl[2]
thermo_modify format float %.15g
thermo 100
run 200
"""
    out = run_coupled(script, tmp_path / "run", coupler_args(drag="syamlal", extra=["--near-wall", 0.5]),
                      cfd_case=case, cfd_np=cn)
    assert out.returncode == 0, out.runner + out.coupler[-3000:] + out.stdout[-2000:]
    return out


@pytest.mark.parametrize("cn", [1, 2])
def test_near_wall_particle_takes_the_wall_cell(tmp_path, cn):
    """--near-wall 0.5 on a channel of 2.5 x 1.25 x 1.25 mm cells (h = V^(1/3) = 1.575 mm, the
    tolerance 0.79 mm): particle A (d = 0.2 mm, at rest) 0.3 mm outside the y = 0 wall and 0.2 mm
    past the 2-rank cut (x = LX/2) feels the drag of its wall cell's gas, K(eps = 1) u_in with
    Syamlal-O'Brien's K (1e-9), is counted n_near and named; its volume is in that cell's void
    fraction (1 - V_p/V_cell, 1e-12) and the gas takes its momentum (p_residual); particle B 1.2 mm
    outside stays in no cell (n_lost, the warning with its position); the same on 1 and 2 CFD
    ranks (the cut beside A: rank 0's wall face is 0.36 mm from it, rank 1's 0.3 mm)."""
    from coupling_util import k_syamlal
    d, u_in = 2e-4, 0.5
    case = foam_case(tmp_path / "case", (0, 0, 0), (LX, W, W), (20, 4, 4), u_in=u_in, end=2e-3, dt=1e-4,
                     write=10)
    xa = (0.5 * LX + 2e-4, -3e-4, 0.5 * W + 3e-4)
    xb = (0.25 * LX, -1.2e-3, 0.5 * W + 3e-4)
    out = _near_wall_run(tmp_path, case, (xa, xb), d, cn)
    K = k_syamlal(1.0, d, u_in)
    assert rel(_first_force(out.stdout), K * u_in) < 1e-9, (_first_force(out.stdout), K * u_in)
    c = out.checks()
    assert np.all(c["n_near"] == 1) and np.all(c["n_lost"] == 1) and np.all(c["n_located"] == 1)
    assert np.all(c["p_residual"] < 1e-12)
    vp = math.pi * d ** 3 / 6
    assert np.allclose(c["v_solid_cells"], vp, rtol=1e-12) and np.allclose(c["v_dropped"], vp, rtol=1e-12)
    assert re.search(r"NOTE: exchange \d+: 1 particle\(s\) in no cell .*near-wall 0\.5 .*up to 0\.0003 m\)"
                     r".*\(0\.0252 -0\.0003 0\.0028\)", out.coupler), out.coupler[-2000:]
    assert re.search(r"WARNING: exchange \d+: 1 particle\(s\) in no cell .*\(0\.0125 -0\.0012 0\.0028\)",
                     out.coupler)
    p_field(case, cn)
    _, V = cell_data(case)
    eps = np.array(foam_field(case, last_time(case), "voidfraction"), float)[:, 0]
    i = brute_force_cells(case, np.array([[xa[0], 1e-4, xa[2]]]))[0]
    assert i >= 0
    want = np.ones(len(V))
    want[i] = 1 - vp / V[i]
    assert np.abs(eps - want).max() < 1e-12, (np.argmin(eps), i, eps.min(), want[i])


@pytest.mark.parametrize("cn", [1, 2])
def test_near_wall_tolerance_is_the_nearest_faces_of_all_ranks(tmp_path, cn):
    """--near-wall 0.5 on a channel graded along x, 8 wall cells of 2.5 mm (h = 2.5 mm, tolerance
    1.25 mm) then 8 of 3.75 mm (h = 2.862 mm, 1.431 mm), 2.5 mm across; on 2 CFD ranks the cut is
    at the size change (x = 20 mm, 32 cells each).  A (x = 19.8 mm, 1.3 mm outside y = 0) is over
    a small cell: its nearest face is 1.3 mm away, beyond that face's 1.25 mm, so it stays lost,
    although the large cell's face across the cut (1.315 mm) is within the large cell's 1.431 mm:
    the nearest face of all ranks decides, on 1 and on 2 CFD ranks (the per-rank rule before
    736b946 let rank 1 take it on 2 ranks only).  B (x = 21 mm, 1.35 mm outside) is near the
    large cell (1.35 < 1.431 mm; the small cells' face 1.68 mm away, beyond the reach) and feels
    its gas, K(eps = 1) u_in of Syamlal-O'Brien."""
    from coupling_util import k_syamlal
    d, u_in = 2e-4, 0.5
    case = foam_case(tmp_path / "case", (0, 0, 0), (LX, W, W), (16, 2, 2), u_in=u_in, end=2e-3, dt=1e-4,
                     write=10, grading="(((0.4 0.5 1) (0.6 0.5 1)) 1 1)")
    xa = (0.0198, -1.3e-3, 0.5 * W + 3e-4)
    xb = (0.021, -1.35e-3, 0.5 * W + 3e-4)
    # the case tells the rules apart: A's nearest face (the small cell's, 1.3 mm) fails its 1.25 mm,
    # the large cell's face across the cut (to its edge at x = 20 mm) is within its 1.431 mm
    f, h_small, h_large = 0.5, 2.5e-3, np.cbrt(3.75e-3 * 2.5e-3 ** 2)
    assert -xa[1] > f * h_small and math.hypot(0.02 - xa[0], xa[1]) < f * h_large
    assert -xb[1] < f * h_large and math.hypot(xb[0] - 0.02, xb[1]) > f * h_large
    out = _near_wall_run(tmp_path, case, (xa, xb), d, cn)
    _, V = cell_data(case)
    h = np.cbrt(V)
    assert np.allclose(sorted(set(np.round(h, 9))), [2.5e-3, np.cbrt(3.75e-3 * 2.5e-3 ** 2)], rtol=1e-6)
    c = out.checks()
    assert np.all(c["n_near"] == 1) and np.all(c["n_lost"] == 1), (c["n_near"], c["n_lost"])
    assert re.search(r"WARNING: exchange \d+: 1 particle\(s\) in no cell .*\(0\.0198 -0\.0013 0\.0028\)", out.coupler)
    assert re.search(r"NOTE: exchange \d+: 1 particle\(s\) in no cell .*\(0\.021 -0\.00135 0\.0028\)", out.coupler)
    K = k_syamlal(1.0, d, u_in)
    assert rel(_first_force(out.stdout), K * u_in) < 1e-9, (_first_force(out.stdout), K * u_in)


def test_near_wall_option_checked(capsys):
    """--near-wall: a negative or non-finite fraction, or one without --locate mesh, is an error
    that names the option and the value; 0 (the default) is off."""
    import sys
    from harness import ROOT
    sys.path.insert(0, str(ROOT / "cfd-coupler"))
    from tribocoupler import daemon
    base = ["--endpoint", "ipc:///tmp/x", "--interval", "1e-4", "--rho-g", "1", "--mu-g", "1e-5",
            "--mode", "two-way", "--cfd-ranks", "1"]
    mesh = base + ["--data-path", "direct", "--locate", "mesh"]
    assert daemon.parse_args(mesh).near_wall == 0.0
    assert daemon.parse_args(mesh + ["--near-wall", "0.25"]).near_wall == 0.25
    for bad, why in ((mesh + ["--near-wall", "-0.1"], "--near-wall -0.1"), (mesh + ["--near-wall", "nan"], "argument --near-wall: not a finite number: 'nan'"),
                     (base + ["--grid", *["0"] * 3, *["1"] * 3, *["2"] * 3, "--near-wall", "0.5"], "needs --locate mesh")):
        with pytest.raises(SystemExit):
            daemon.parse_args(bad)
        assert why in capsys.readouterr().err
