"""fix electro/coulomb (disperser paper Eqs. 17-19) against Coulomb's law and
the method of images; hard cases stay finite."""
import math

import numpy as np
import pytest

from harness import (EPS0, ELECTRO_DUMP, electro_forces, electro_pair_list_builds, electro_snapshots,
                     box_head, materials, rel, run)

K = 1.0 / (4 * math.pi * EPS0)

HEAD = box_head("-{L} {L} -{L} {L} -{L} {L}", 2, "1e-5 bin", boundary="{bnd}", delay0=False)


def scene(atoms, fix, L=1e-3, walls="", bnd="f f f", steps=0, extra=""):
    """atoms: list of (x, y, z, diameter, q)."""
    s = HEAD.format(L=L, bnd=bnd) + materials([70e9, 200e9], [0.22, 0.27]) + """
pair_style gran model hertz tangential history
pair_coeff * *
timestep 1e-9
""" + walls + "\n"
    for n, (x, y, z, d, q) in enumerate(atoms, 1):
        s += f"create_atoms 1 single {x!r} {y!r} {z!r}\nset atom {n} diameter {d!r} density 2500 charge {q!r}\n"
    s += fix + "\n" + extra + "\n" + ELECTRO_DUMP + f"run {steps}\n"
    return s


forces = electro_forces


def test_two_charges_follow_coulomb(tmp_path):
    q1, q2 = 1e-12, -2e-12
    p2 = np.array([2e-4, -1e-4, 1.5e-4])
    out = run(scene([(0, 0, 0, 1e-4, q1), (*p2, 5e-5, q2)], "fix el all electro/coulomb cutoff 1e-3"),
              tmp_path)
    assert out.returncode == 0, out.stdout[-3000:]
    f = forces(out)
    r = np.linalg.norm(p2)
    expect = K * q1 * q2 / r ** 2 * (-p2 / r)           # on particle 1, Eq. 17
    assert np.allclose(f[0], expect, rtol=1e-12, atol=0)
    assert np.allclose(f[1], -expect, rtol=1e-12, atol=0)


def test_cutoff_and_radii_cutoff(tmp_path):
    atoms = [(0, 0, 0, 1e-4, 1e-12), (3.5e-4, 0, 0, 1e-4, 1e-12)]
    out = run(scene(atoms, "fix el all electro/coulomb cutoff 3e-4"), tmp_path / "a")
    assert np.all(forces(out) == 0)
    # the disperser paper's rule: centres closer than twice the sum of the radii
    near = [(0, 0, 0, 1e-4, 1e-12), (1.9e-4, 0, 0, 1e-4, 1e-12)]
    out = run(scene(near, "fix el all electro/coulomb cutoff radii 2"), tmp_path / "b")
    assert rel(forces(out)[0, 0], -K * 1e-24 / 1.9e-4 ** 2) < 1e-12
    out = run(scene([(0, 0, 0, 1e-4, 1e-12), (2.1e-4, 0, 0, 1e-4, 1e-12)],
                    "fix el all electro/coulomb cutoff radii 2"), tmp_path / "c")
    assert np.all(forces(out) == 0)


def test_image_of_a_grounded_plane(tmp_path):
    q, d = 3e-13, 2.5e-4
    wall = "fix w1 all wall/gran model hertz tangential history primitive type 2 zplane -5e-4"
    out = run(scene([(0, 0, -5e-4 + d, 1e-4, q)], "fix el all electro/coulomb cutoff 1e-3 image w1",
                    walls=wall), tmp_path)
    assert out.returncode == 0, out.stdout[-3000:]
    f = forces(out)[0]
    assert rel(f[2], -K * q * q / (2 * d) ** 2) < 1e-12       # Eq. 18, toward the wall
    assert f[0] == 0 and f[1] == 0


def test_hard_cases_closed_forms(tmp_path):
    """Hard cases against closed forms (Eqs. 17-18 with the contact clamping), each group further
    than the cutoff from the others: a centre inside the wall's contact distance (image at d = R:
    q^2/(16 pi eps0 R^2)) and one just outside it (d = 1.5 R); two touching huge charges (1e-9 C,
    3300 q_sat) at 2R; an overlapping and a nearly coincident pair of them (evaluated at 2R along
    their line of centres); a dense cluster of 60 saturation charges of one sign, many
    overlapping (every pair by Coulomb's law at max(r, 2R))."""
    wall_z, R, qsat, qbig, rc = -5e-4, 30e-6, 3.05e-13, 1e-9, 2e-4
    wall = f"fix w1 all wall/gran model hertz tangential history primitive type 2 zplane {wall_z}"
    u = np.ones(3) / math.sqrt(3)
    atoms = [(-6e-4, -6e-4, wall_z + 0.5 * R, 2 * R, qsat),         # 0: inside the wall's contact
             (-6e-4, 6e-4, wall_z + 1.5 * R, 2 * R, -qsat),         # 1: 1.5 R from the wall
             (0.0, 0.0, 0.0, 2 * R, qbig), (2 * R, 0.0, 0.0, 2 * R, qbig),      # 2, 3: touching
             (6e-4, 6e-4, 3e-4, 2 * R, qbig),                                   # 4, 5: overlapping
             (*(np.array([6e-4, 6e-4, 3e-4]) + 0.3 * R * u), 2 * R, -qbig),
             (6e-4, -6e-4, 3e-4, 2 * R, qbig), (6e-4, -6e-4, 3e-4 + 1e-12, 2 * R, qbig)]  # 6, 7
    rng = np.random.default_rng(1)
    for k in range(60):                                                 # 8..: dense cluster
        atoms.append((*(rng.uniform(-7.5e-5, 7.5e-5, 3) + [-6e-4, 0, 6e-4]), 2 * R, qsat))
    out = run(scene(atoms, f"fix el all electro/coulomb cutoff {rc} image w1", walls=wall), tmp_path)
    assert out.returncode == 0, out.stdout[-3000:]
    f = forces(out)
    # images: F_z = -q^2/(4 pi eps0 (2 d)^2), d clamped at the radius
    assert rel(f[0, 2], -K * qsat ** 2 / (2 * R) ** 2) < 1e-12 and f[0, 0] == 0 and f[0, 1] == 0
    assert rel(f[0, 2], -qsat ** 2 / (16 * math.pi * EPS0 * R ** 2)) < 1e-9
    assert rel(f[1, 2], -K * qsat ** 2 / (3 * R) ** 2) < 1e-12
    # touching: Coulomb's law at 2R, repulsive along x
    fc = K * qbig ** 2 / (2 * R) ** 2
    assert rel(f[2, 0], -fc) < 1e-12 and rel(f[3, 0], fc) < 1e-12
    assert np.all(f[2:4, 1:] == 0)
    # overlapping (0.3 R apart, opposite signs): at 2R along the line of centres, attractive
    assert np.allclose(f[4], fc * u, rtol=1e-12, atol=0) and np.allclose(f[5], -fc * u, rtol=1e-12, atol=0)
    # nearly coincident: at 2R along their line (z)
    assert rel(f[6, 2], -fc) < 1e-9 and rel(f[7, 2], fc) < 1e-9
    # the cluster: Coulomb's law summed, each pair at max(r, 2R); all within one group
    x = np.array([a[:3] for a in atoms[8:]])
    ref = np.zeros_like(x)
    for i in range(len(x)):
        d = x[i] - x
        r = np.linalg.norm(d, axis=1)
        m = r > 0
        ref[i] = (K * qsat ** 2 / np.maximum(r[m], 2 * R) ** 2 / r[m])[:, None].T @ d[m]
    assert np.abs(f[8:] - ref).max() <= 1e-12 * np.abs(ref).max()
    assert np.sum(np.linalg.norm(x[:, None] - x[None], axis=2) < 2 * R) > len(x)   # overlaps exist


def test_one_and_two_ranks_same_forces(tmp_path):
    rng = np.random.default_rng(7)
    atoms = [(*rng.uniform(-9e-4, 9e-4, 3), 5e-5, float(rng.choice([-1, 1]) * 1e-13))
             for _ in range(200)]
    fix = "fix el all electro/coulomb cutoff 4e-4"
    a = run(scene(atoms, fix), tmp_path / "np1")
    b = run(scene(atoms, fix), tmp_path / "np2", nprocs=2)
    assert a.returncode == 0 and b.returncode == 0, b.stdout[-2000:]
    assert "1 by 1 by 2" in b.stdout or "2 by 1 by 1" in b.stdout or "1 by 2 by 1" in b.stdout
    fa, fb = forces(a), forces(b)
    assert np.abs(fa).max() > 0
    assert np.abs(fa - fb).max() <= 1e-12 * np.abs(fa).max()


def coulomb_reference(x, q, r, F, wall_x):
    """All pairs closer than F (r_i + r_j), evaluated at r_i + r_j at most, and the image of the
    grounded plane x = wall_x for centres closer than F r_i (the pair rule for the particle and
    its image, 2 d < F (r_i + r_i)), evaluated at d = r_i at most (Eqs. 17-18)."""
    f = np.zeros((len(q), 3))
    for i in range(len(q)):
        for j in range(len(q)):
            d = x[i] - x[j]
            dist = np.linalg.norm(d)
            if i != j and dist < F * (r[i] + r[j]):
                f[i] += K * q[i] * q[j] / max(dist, r[i] + r[j]) ** 2 * d / dist
        dw = x[i, 0] - wall_x
        if dw < F * r[i]:
            f[i, 0] -= K * q[i] ** 2 / (2 * max(dw, r[i])) ** 2
    return f


@pytest.mark.parametrize("start", ["empty", "small"])
def test_cutoff_radii_follows_late_insertion(tmp_path, start):
    """`cutoff radii 2` with no particle at the start, or only a small one (d = 20 um), and 20
    charged 100 um spheres inserted later by fix duct/inlet next to a grounded wall, across the
    cut of 2 ranks: every pair closer than 2 (r_i + r_j) and every image within 2 r_i are there
    (issue 10: the cutoff was 2 F r_max of the particles at init, 0 for none: images off and pairs
    across ranks lost)."""
    D, n, every, qi = 1e-4, 20, 5, 1e-12
    mpart = 2500 * math.pi / 6 * D ** 3
    mdot = (n + 0.5) * mpart / (1e-9 * every)
    wall = "fix w1 all wall/gran model hertz tangential history primitive type 2 xplane -3e-4"
    ins = (f"fix ins all duct/inlet type 1 diameter {D} density 2500 massrate {mdot!r} xlo -3e-4 "
           f"xhi 3e-4 ylo -3e-4 yhi 3e-4 z0 -3e-4 zout 9e-4 umean 1e-3 seed 4711 every {every} "
           f"slab 3e-4 charge {qi}")
    atoms = [] if start == "empty" else [(8e-4, 8e-4, 8e-4, 2e-5, 1e-13)]
    fix = "fix el all electro/coulomb cutoff radii 2 image w1"
    res = []
    for nprocs in (1, 2):
        script = scene(atoms, fix, walls=wall, steps=every + 1, extra=ins).replace(
            "create_box", "processors 2 1 1\ncreate_box" if nprocs == 2 else "create_box")
        out = run(script, tmp_path / f"np{nprocs}", nprocs=nprocs)
        assert out.returncode == 0, out.stdout[-3000:]
        d = out.dump("dump.el")
        x = np.array([d["x"], d["y"], d["z"]]).T
        res.append((x, forces(out)))
    x, f = res[0]
    assert len(x) == n + len(atoms)
    q = np.full(len(x), qi)
    r = np.full(len(x), D / 2)
    if atoms:
        q[0], r[0] = 1e-13, 1e-5
    ref = coulomb_reference(x, q, r, 2.0, -3e-4)
    scale = np.abs(ref).max()
    # the check can fail: images within reach, pairs within reach across the cut x = 0
    assert np.any(x[:, 0] - (-3e-4) < D)
    dist = np.linalg.norm(x[:, None] - x[None], axis=2)
    assert np.any((dist < 2 * (r[:, None] + r[None])) & (x[:, None, 0] < 0) & (x[None, :, 0] > 0))
    for xn, fn in res:
        assert np.array_equal(xn, x)
        assert np.abs(fn - ref).max() <= 1e-12 * scale, np.abs(fn - ref).max() / scale


def test_update_interval_holds_forces(tmp_path):
    """every N: forces recomputed every N steps and held in between."""
    atoms = [(0, 0, 0, 1e-4, 1e-12), (2e-4, 0, 0, 1e-4, 1e-12)]
    fix = "fix el all electro/coulomb cutoff 1e-3 every 10"
    extra = "fix integr all nve/sphere\nthermo_style custom step f_el[1]\nthermo 1"
    out = run(scene(atoms, fix, steps=25, extra=extra), tmp_path)
    assert out.returncode == 0, out.stdout[-3000:]
    ev = [r["el[1]"] for r in out.thermo()]
    assert ev[0] == 1 and ev[9] == 1 and ev[10] == 2 and ev[20] == 3 and ev[-1] == 3


@pytest.mark.parametrize("nprocs", [1, 2])
def test_refresh_charge_updates_at_a_changed_charge(tmp_path, nprocs):
    """every 100 refresh charge: the held force follows a changed charge at the next step
    (Coulomb's law with the new charge), not only at the next multiple of 100; while no charge
    changes nothing is evaluated; refresh none holds the force of the old charge. 1 and 2 ranks
    (the two charges on different ranks)."""
    q1, q2, q2new, r = 1e-12, 1e-12, -3e-12, 4e-4
    atoms = [(-r / 2, 0, 0, 1e-4, q1), (r / 2, 0, 0, 1e-4, q2)]
    got = {}
    for refresh in ("none", "charge"):
        fix = f"fix el all electro/coulomb cutoff 1e-3 every 100 refresh {refresh}"
        extra = "thermo_style custom step f_el[1]\nthermo 1"
        script = scene(atoms, fix, steps=5, extra=extra) + f"set atom 2 charge {q2new!r}\nrun 5\n"
        out = run(script, tmp_path / refresh, nprocs=nprocs)
        assert out.returncode == 0, out.stdout[-3000:]
        got[refresh] = (forces(out), [r_["el[1]"] for r_ in out.thermo()])
    f_new = K * q1 * q2new / r ** 2     # force on 1 along +x is -F (2 sits at +x)
    f_old = K * q1 * q2 / r ** 2
    f, ev = got["charge"]
    assert rel(f[0, 0], -f_new) < 1e-12 and rel(f[1, 0], f_new) < 1e-12, f
    # evaluations per run: the first run's at its start, then one for the changed charge
    assert ev == [1] * 12, ev
    f, ev = got["none"]
    assert rel(f[0, 0], -f_old) < 1e-12 and ev == [1] * 6 + [0] * 6, (f, ev)


def test_refresh_charge_survives_a_restart(tmp_path):
    """A charge changed after the last evaluation and a restart written before the refresh: the
    run read from the restart refreshes as the one that went through (the charges of the last
    evaluation are in the restart file)."""
    q1, q2, q2new, r = 1e-12, 1e-12, -3e-12, 4e-4
    atoms = [(-r / 2, 0, 0, 1e-4, q1), (r / 2, 0, 0, 1e-4, q2)]
    fix = "fix el all electro/coulomb cutoff 1e-3 every 100 refresh charge"
    first = scene(atoms, fix, steps=10) + f"set atom 2 charge {q2new!r}\n"
    through = run(first + "run 5\n", tmp_path / "through")
    run(first + "write_restart r.10\n", tmp_path / "split")
    cont = run(f"""
atom_modify map array
newton off
communicate single vel yes
read_restart r.10
neighbor 1e-5 bin
""" + materials([70e9, 200e9], [0.22, 0.27]) + f"""
pair_style gran model hertz tangential history
pair_coeff * *
timestep 1e-9
{fix}
{ELECTRO_DUMP}run 5
""", tmp_path / "split")
    assert through.returncode == 0 and cont.returncode == 0, cont.stdout[-3000:]
    f_new = K * q1 * q2new / r ** 2
    for out in (through, cont):
        f = forces(out)
        assert rel(f[0, 0], -f_new) < 1e-12 and rel(f[1, 0], f_new) < 1e-12, f


@pytest.mark.parametrize("nprocs", [1, 2])
def test_periodic_images_across_the_boundary(tmp_path, nprocs):
    """Two charges 0.2 mm apart through a periodic boundary of a 2 mm box: the
    force is that of the nearest image, on 1 and 2 ranks."""
    q1, q2 = 1e-12, 2e-12
    atoms = [(-0.9e-3, 0, 0, 1e-4, q1), (0.9e-3, 1e-4, 0, 1e-4, q2)]
    out = run(scene(atoms, "fix el all electro/coulomb cutoff 5e-4", bnd="p f f"), tmp_path, nprocs=nprocs)
    assert out.returncode == 0, out.stdout[-3000:]
    f = forces(out)
    d = np.array([-0.9e-3 - (0.9e-3 - 2e-3), -1e-4, 0.0])   # from the image of 2 to 1
    expect = K * q1 * q2 / np.linalg.norm(d) ** 2 * d / np.linalg.norm(d)
    assert np.allclose(f[0], expect, rtol=1e-9, atol=0)
    assert np.allclose(f[1], -expect, rtol=1e-9, atol=0)


@pytest.mark.parametrize("style", ["electro/coulomb cutoff 5e-3",
                                   "electro/plates axis y lo -1e-3 hi 1e-3 method converged tol 1e-9"])
def test_released_charges_conserve_energy(tmp_path, style):
    """The held force is the one applied: two like charges released from rest fly apart with
    1/2 m (v1^2 + v2^2) = q^2/(4 pi eps0) (G(r0) - G(r)), G = 1/r in free space; between the
    plates, at mid-gap (no force across the gap, by symmetry), G = (4/L) sum_{k odd} K0(k pi r/L)."""
    q, d, r0 = 1e-10, 1e-4, 2e-4
    extra = """variable ke equal 0.5*mass[1]*(vx[1]^2+vy[1]^2+vz[1]^2)+0.5*mass[2]*(vx[2]^2+vy[2]^2+vz[2]^2)
variable r equal x[2]-x[1]
fix integr all nve/sphere
thermo_style custom step v_ke v_r
thermo_modify format float %.15g
thermo 20000"""
    out = run(scene([(-r0 / 2, 0, 0, d, q), (r0 / 2, 0, 0, d, q)], f"fix el all {style}", steps=20000,
                    extra=extra), tmp_path)
    assert out.returncode == 0, out.stdout[-3000:]
    last = out.thermo()[-1]
    r = last["r"]
    assert r > 2 * r0                                   # they did fly apart
    if "coulomb" in style:
        G = lambda s: 1 / s
    else:
        from scipy import special
        k = np.arange(1, 4000, 2)
        G = lambda s: 4 / 2e-3 * np.sum(special.k0(k * math.pi * s / 2e-3))
    expect = K * q * q * (G(r0) - G(r))
    assert rel(last["ke"], expect) < 1e-6, (last["ke"], expect)


@pytest.mark.parametrize("fix,msg", [
    ("electro/coulomb cutoff 1e-3 colour red", "unknown keyword 'colour' (followed by 'red')"),
    ("electro/coulomb cutoff 1e-3x", "keyword 'cutoff' expects a finite number, got '1e-3x'"),
    ("electro/coulomb cutoff -1", "keyword 'cutoff' expects a positive distance in m, got '-1'"),
    ("electro/coulomb cutoff radii 0.5", "keyword 'cutoff radii' expects a factor >= 1, got '0.5'"),
    ("electro/coulomb cutoff radii", "keyword 'cutoff radii' expects 2 value(s), got 1"),
    ("electro/coulomb cutoff 1e-3 image", "keyword 'image' expects 1 value(s), got 0"),
    ("electro/coulomb cutoff 1e-3 skin -1", "keyword 'skin' expects 'auto' or a distance >= 0 in m, got '-1'"),
    ("electro/coulomb cutoff 1e-3 skin 1e-5m", "keyword 'skin' expects a finite number, got '1e-5m'"),
    ("electro/coulomb every 2", "needs keyword 'cutoff RC' (m) or 'cutoff radii F'"),
    # the keyword of every electro style (FixElectroBase), through both kinds of keyword loop
    ("electro/coulomb cutoff 1e-3 every 0", "keyword 'every' expects 1..2147483647, got '0'"),
    ("electro/coulomb cutoff 1e-3 every 2.5", "keyword 'every' expects an integer, got '2.5'"),
    ("electro/plates axis y lo -1e-3 hi 1e-3 method converged every 0",
     "keyword 'every' expects 1..2147483647, got '0'"),
    ("electro/coulomb cutoff 1e-3 refresh charges",
     "keyword 'refresh' expects none, charge or incremental, got 'charges'"),
    ("electro/plates axis y lo -1e-3 hi 1e-3 method converged refresh 1",
     "keyword 'refresh' expects none, charge or incremental, got '1'"),
    ("electro/coulomb cutoff radii 2 refresh incremental",
     "keyword 'refresh' value 'incremental' needs pair forces of the charges' positions only"),
])
def test_bad_input_is_named_and_exits(tmp_path, fix, msg):
    """An error names the command, the keyword and the value in one message and exits non-zero."""
    out = run(scene([(0, 0, 0, 1e-4, 1e-12), (2e-4, 0, 0, 1e-4, 1e-12)], "fix el all " + fix), tmp_path)
    assert out.returncode != 0
    cmd = "fix el " + fix.split()[0] + ": "
    assert any(cmd + msg in line for line in out.stdout.splitlines()), out.stdout[-2000:]


def moving_scene(skin, procs=""):
    """120 charges moved by prescribed paths (fix move: the same positions whatever the forces,
    so that runs can be compared at every step) with speeds up to 20 m/s, some crossing the
    cuts x = 0 and y = 0 and the periodic boundary x = +-1 mm, in a LIGGGHTS neighbour skin of
    0.1 um (LIGGGHTS re-neighbours, sorts and exchanges every few steps), and 8-9 charged spheres
    inserted by fix duct/inlet every 50 steps."""
    rng = np.random.default_rng(11)
    atoms = [(*rng.uniform(-9e-4, 9e-4, 3), 5e-5, float(rng.choice([-1, 1]) * rng.uniform(0.2, 1) * 1e-13))
             for _ in range(104)]
    atoms += [(float(rng.uniform(-3e-6, 3e-6)), *rng.uniform(-9e-4, 9e-4, 2), 5e-5, 1e-13) for _ in range(8)]
    atoms += [(float(rng.uniform(-9e-4, 9e-4)), float(rng.uniform(-3e-6, 3e-6)), float(rng.uniform(-9e-4, 9e-4)),
               5e-5, -1e-13) for _ in range(4)]
    atoms += [(float(s * rng.uniform(9.97e-4, 9.99e-4)), *rng.uniform(-9e-4, 9e-4, 2), 5e-5, 1e-13)
              for s in (-1, 1, -1, 1)]
    D, n, every = 1e-4, 8, 50
    mdot = (n + 0.5) * 2500 * math.pi / 6 * D ** 3 / (1e-9 * every)
    skin_kw = f" skin {skin}" if skin is not None else ""
    extra = f"""group movers id <= {len(atoms)}
variable dx atom 2e1*sin(12.9898*id)*step*dt
variable dy atom 2e1*sin(78.233*id)*step*dt
variable dz atom 2e1*sin(37.719*id)*step*dt
fix mv movers move variable v_dx v_dy v_dz NULL NULL NULL
fix ins all duct/inlet type 1 diameter {D} density 2500 massrate {mdot!r} xlo -3e-4 xhi 3e-4 ylo -3e-4 yhi 3e-4 z0 -3e-4 zout 9e-4 umean 1e-3 seed 4711 every {every} slab 3e-4 charge 2e-13"""
    s = scene(atoms, f"fix el all electro/coulomb cutoff 8e-4{skin_kw}", bnd="p f f", steps=200, extra=extra)
    s = s.replace("neighbor 1e-5 bin", "neighbor 1e-7 bin\nneigh_modify delay 0")
    return s.replace("create_box", f"{procs}\ncreate_box") if procs else s


def test_pair_list_exact_while_moving(tmp_path):
    """The pair list kept across evaluations gives the forces of a list rebuilt at every
    evaluation (skin 0) to round-off at every step, with particles moving up to 35 m/s (a
    skin of 0.5 um: rebuilt every few steps; a skin of 10 nm, less than one step's motion:
    rebuilt at every step, the hard case), across LIGGGHTS' re-neighbouring and exchange, an
    insertion, the periodic boundary, and on 2 ranks cut along x and along y."""
    runs = {}
    for tag, skin, procs, nprocs in (("ref", 0, "", 1), ("list", 5e-7, "", 1), ("fast", 1e-8, "", 1),
                                     ("auto", None, "", 1), ("cutx", 5e-7, "processors 2 1 1", 2),
                                     ("cuty", 5e-7, "processors 1 2 1", 2)):
        out = run(moving_scene(skin, procs), tmp_path / tag, nprocs=nprocs)
        assert out.returncode == 0, out.stdout[-3000:]
        runs[tag] = (out, electro_snapshots(tmp_path / tag / "dump.el"))
    ref = runs["ref"][1]
    steps = sorted(ref)
    # inserted at steps 50, 100, 150 and 200
    assert len(steps) == 201 and [len(ref[s][0]) for s in (49, 50, 99, 100, 200)] == [120, 128, 128, 137, 154]
    # the reference rebuilt at every evaluation; the list only now and then; the hard case always
    assert electro_pair_list_builds(runs["ref"][0]) == 201 and electro_pair_list_builds(runs["fast"][0]) == 201
    # (between two insertions particles move further than the skin: the list must be rebuilt)
    assert 5 <= electro_pair_list_builds(runs["list"][0]) <= 100
    # the case can fail: particles crossed the cuts and the periodic boundary, pairs across them
    x0, x1 = ref[0][1][:120, :3], ref[200][1][:120, :3]
    assert np.any(np.sign(x0[:, 0]) != np.sign(x1[:, 0])) and np.any(np.sign(x0[:, 1]) != np.sign(x1[:, 1]))
    assert np.any(np.abs(x1[:, 0] - x0[:, 0]) > 1e-3)
    for tag in ("list", "fast", "auto", "cutx", "cuty"):
        snaps = runs[tag][1]
        assert sorted(snaps) == steps
        worst = 0.0
        for s in steps:
            ids, a = ref[s]
            ids2, b = snaps[s]
            assert np.array_equal(ids, ids2) and np.array_equal(a[:, :3], b[:, :3])
            scale = np.abs(a[:, 3:]).max()
            assert scale > 0
            worst = max(worst, np.abs(a[:, 3:] - b[:, 3:]).max() / scale)
        assert worst <= 1e-12, (tag, worst)


# --------------------------------------------------------------------------- images in STL meshes


def write_stl(path, triangles):
    """ASCII STL of triangles (each three corners)."""
    with open(path, "w") as f:
        f.write("solid t\n")
        for a, b, c in triangles:
            n = np.cross(np.subtract(b, a), np.subtract(c, a))
            n = n / np.linalg.norm(n)
            f.write(f"facet normal {n[0]!r} {n[1]!r} {n[2]!r}\nouter loop\n")
            for p in (a, b, c):
                f.write(f"vertex {p[0]!r} {p[1]!r} {p[2]!r}\n")
            f.write("endloop\nendfacet\n")
        f.write("endsolid t\n")


def square_grid(z, half, n):
    """The square |x|, |y| <= half in the plane z as 2 n^2 triangles."""
    g = np.linspace(-half, half, n + 1)
    tris = []
    for i in range(n):
        for j in range(n):
            a, b, c, d = ((g[i], g[j], z), (g[i + 1], g[j], z), (g[i + 1], g[j + 1], z), (g[i], g[j + 1], z))
            tris += [(a, b, c), (a, c, d)]
    return tris


def cube(h):
    """The closed cube |x|, |y|, |z| <= h as 12 triangles."""
    tris = []
    for ax in range(3):
        for s in (-1.0, 1.0):
            u, v = [k for k in range(3) if k != ax]
            corners = []
            for cu, cv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                p = [0.0, 0.0, 0.0]
                p[ax], p[u], p[v] = s * h, cu * h, cv * h
                corners.append(tuple(p))
            tris += [(corners[0], corners[1], corners[2]), (corners[0], corners[2], corners[3])]
    return tris


@pytest.mark.parametrize("cut", ["cutoff 1e-3", "cutoff radii 2"])
def test_image_of_a_flat_mesh_equals_the_plane(tmp_path, cut):
    """A plane given as an STL mesh (an 8 x 8 grid of squares, 128 triangles, given as the
    fix mesh/surface or as the mesh fix wall/gran) has the image of the primitive plane wall
    (Eq. 18, the same closed form): particles above triangle interiors, edges and vertices, one
    inside its contact distance (d clamped at R), one beyond reach; on 1 rank and on 2 ranks
    (the mesh distributed: the image triangle of a particle may belong to the other rank)."""
    zw, R = -5e-4, 5e-5
    write_stl(tmp_path / "floor.stl", square_grid(zw, 9e-4, 8))
    g = 9e-4 / 4                                    # grid spacing 0.225 mm
    atoms = [(1e-4, 2e-4, zw + 7e-5, 2 * R, 3e-13),        # above a triangle
             (g, 3e-5, zw + 9e-5, 2 * R, -2e-13),          # above an edge x = g
             (g, g, zw + 6e-5, 2 * R, 1e-13),              # above a vertex (and the diagonal)
             (-4e-4, 1e-4, zw + 0.6 * R, 2 * R, 4e-13),    # inside the contact distance
             (-2e-4, -3e-4, zw + 3e-4, 2 * R, 5e-13),      # beyond reach with radii 2 (2R = 1e-4)
             (4e-4, -4e-4, zw + 1.5 * R, 2 * R, -3e-13)]   # the other rank's half
    prim = f"fix w1 all wall/gran model hertz tangential history primitive type 2 zplane {zw}"
    mesh = ("fix floor all mesh/surface file floor.stl type 2\n"
            "fix w1 all wall/gran model hertz tangential history mesh n_meshes 1 meshes floor")
    res = {}
    for name, walls, img in (("prim", prim, "w1"), ("surf", mesh, "floor"), ("wall", mesh, "w1")):
        for nprocs in (1, 2):
            if name == "prim" and nprocs == 2:
                continue
            script = scene(atoms, f"fix el all electro/coulomb {cut} image {img}", walls=walls)
            if nprocs == 2:
                script = script.replace("create_box", "processors 2 1 1\ncreate_box")
            wd = tmp_path / f"{name}{nprocs}"
            wd.mkdir()
            (wd / "floor.stl").write_text((tmp_path / "floor.stl").read_text())
            out = run(script, wd, nprocs=nprocs)
            assert out.returncode == 0, out.stdout[-3000:]
            res[(name, nprocs)] = forces(out)
    ref = res[("prim", 1)]
    # the closed form: Eq. 18 with d clamped at R, plus the pairs within the cutoff (Eq. 17)
    x = np.array([a[:3] for a in atoms])
    q = np.array([a[4] for a in atoms])
    rc = 1e-3 if cut == "cutoff 1e-3" else 4 * R
    expect = np.zeros_like(x)
    for n in range(len(atoms)):
        dw = x[n, 2] - zw
        if dw < rc / 2:
            expect[n, 2] = -K * q[n] ** 2 / (2 * max(dw, R)) ** 2
        for m in range(len(atoms)):
            r = np.linalg.norm(x[n] - x[m])
            if m != n and r < rc:
                expect[n] += K * q[n] * q[m] / r ** 3 * (x[n] - x[m])
    assert np.allclose(ref, expect, rtol=1e-12, atol=1e-12 * np.abs(expect).max())
    if cut == "cutoff radii 2":
        assert ref[4, 2] == 0                       # the check can fail: one beyond reach
    for key, f in res.items():
        assert np.allclose(f, ref, rtol=1e-12, atol=1e-14 * np.abs(ref).max()), key


def test_image_in_a_mesh_corner_is_the_nearest_wall(tmp_path):
    """Inside a closed cube given as 12 triangles: each particle has one image, in the nearest
    face (the paper's image in the nearest wall): near a corner, along an edge and at a face
    centre; the force is Eq. 18 with d the distance to that face, along its normal, on 1 and 2
    ranks (the cube split between them)."""
    h, R = 4e-4, 5e-5
    write_stl(tmp_path / "cube.stl", cube(h))
    atoms = [(h - 6e-5, h - 8e-5, h - 9e-5, 2 * R, 2e-13),     # corner: nearest x = +h
             (-h + 7e-5, 0.0, h - 5e-5, 2 * R, -3e-13),        # edge: nearest z = +h
             (0.0, -h + 8e-5, 0.0, 2 * R, 1e-13),              # face y = -h
             (-h + 9e-5, -h + 6e-5, -h + 3e-5, 2 * R, 4e-13)]  # corner, inside contact of z = -h
    mesh = "fix box all mesh/surface file cube.stl type 2"
    res = []
    for nprocs in (1, 2):
        wd = tmp_path / f"np{nprocs}"
        wd.mkdir()
        (wd / "cube.stl").write_text((tmp_path / "cube.stl").read_text())
        script = scene(atoms, "fix el all electro/coulomb cutoff radii 2 image box", walls=mesh)
        if nprocs == 2:
            script = script.replace("create_box", "processors 1 1 2\ncreate_box")
        out = run(script, wd, nprocs=nprocs)
        assert out.returncode == 0, out.stdout[-3000:]
        res.append(forces(out))
    for n, (x, y, z, d, q) in enumerate(atoms):
        p = np.array([x, y, z])
        dist = np.concatenate([h - p, p + h])         # to the faces +x, +y, +z, -x, -y, -z
        k = int(np.argmin(dist))
        normal = np.zeros(3)
        normal[k % 3] = 1.0 if k < 3 else -1.0        # toward the face
        expect = K * q * q / (2 * max(dist[k], R)) ** 2 * normal
        for f in res:
            assert np.allclose(f[n], expect, rtol=1e-12, atol=1e-12 * np.abs(expect).max()), (n, f[n], expect)


def test_image_names_a_wrong_fix(tmp_path):
    out = run(scene([(0, 0, 0, 1e-4, 1e-12)], "fix el all electro/coulomb cutoff 1e-3 image integr",
                    extra="fix integr all nve/sphere"), tmp_path)
    assert out.returncode != 0
    assert ("fix el electro/coulomb: keyword 'image' names 'integr', which is no fix wall/gran and no "
            "fix mesh/surface") in out.stdout, out.stdout[-2000:]


def test_uncharged_particles_stay_out_of_the_pair_list(tmp_path):
    """200 uncharged particles around 2 charged ones within the cutoff: the list holds the one
    pair of charged particles (counted for both), nothing else; with none charged it is empty."""
    rng = np.random.default_rng(3)
    atoms = [(*rng.uniform(-9e-4, 9e-4, 3), 2e-5, 0.0) for _ in range(200)]
    extra = "thermo_style custom step f_el[2]\nthermo 1"
    for charged, pairs in (([(0, 0, 0, 2e-5, 1e-13), (1e-4, 0, 0, 2e-5, -1e-13)], 2), ([], 0)):
        out = run(scene(atoms + charged, "fix el all electro/coulomb cutoff 1e-3", steps=2, extra=extra),
                  tmp_path / str(pairs))
        assert out.returncode == 0, out.stdout[-3000:]
        assert [r["el[2]"] for r in out.thermo()] == [pairs] * 3


# refresh incremental: the plates' checks (tests/test_fix_electro_plates.py) on the same 80
# particles, x periodic, with the images of two grounded plane walls at y = 0 and y = L (the
# self term) and a cutoff of L (a pair across the periodic boundary, many pairs per particle)
def coulomb_incremental_fix(every):
    from test_fix_electro_plates import L
    return (f"fix w1 all wall/gran model hertz tangential history primitive type 2 yplane 0.0\n"
            f"fix w2 all wall/gran model hertz tangential history primitive type 2 yplane {L!r}\n"
            f"fix el all electro/coulomb cutoff {L!r} image w1 image w2 every {every} refresh ")


@pytest.mark.parametrize("nprocs", [1, 2])
def test_refresh_incremental_is_a_full_evaluation(tmp_path, nprocs):
    """refresh incremental (every 100, the particles at rest): at every step the held forces equal
    refresh charge's full evaluations to 1e-12 (a charge changed twice, neutral ones charged, one
    discharged, two neighbours at a wall at once, a pair across the periodic boundary and, on 2
    ranks, across the cut) with a single full evaluation: 7 incremental updates for 10 charges."""
    from test_fix_electro_plates import check_incremental_equals_full, incremental_counts
    inc = check_incremental_equals_full(tmp_path, coulomb_incremental_fix(100), nprocs)
    assert incremental_counts(inc) == (1, 7, 10), inc.stdout[-1500:]


def test_refresh_incremental_survives_a_restart(tmp_path):
    """every 10, moving particles, charges changed between evaluations: a restart at step 15
    continues as the run that went through (to 1e-12)."""
    from test_fix_electro_plates import check_incremental_restart
    check_incremental_restart(tmp_path, coulomb_incremental_fix(10) + "incremental")
