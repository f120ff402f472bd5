"""fix electro/ewald (periodic Coulomb by P3M; the turbulence paper's image-box sum)
against independent numpy references (tests/ewald_ref.py): a plain Ewald sum, the
Madelung constant of rock salt, the surface term between the image-box sum and
Ewald; the requested accuracy met; ranks, cuts along two axes, restart."""
import math
import re

import numpy as np
import pytest

from ewald_ref import KE, ewald, image_sum, surface_term
from harness import ELECTRO_DUMP, electro_forces, electro_pair_list_builds, electro_snapshots, materials, run

L = 1e-3


def scene(x, q, fix, d=2e-5, steps=0, extra="", procs="", head_only=False):
    """Charges q (C) at x (m) in the periodic box [0, L)^3, diameters d (m, scalar or list)."""
    dd = np.broadcast_to(np.asarray(d, float), (len(q),))
    s = f"""atom_style hybrid granular charge
atom_modify map array
boundary p p p
newton off
communicate single vel yes
units si
{procs}
hard_particles yes
region reg block 0 {L!r} 0 {L!r} 0 {L!r} units box
create_box 1 reg
neighbor 1e-5 bin
""" + materials([70e9], [0.22]) + """pair_style gran model hertz tangential history
pair_coeff * *
timestep 1e-8
"""
    for k, (p, qk, dk) in enumerate(zip(x, q, dd), 1):
        s += (f"create_atoms 1 single {p[0]!r} {p[1]!r} {p[2]!r}\n"
              f"set atom {k} diameter {dk!r} density 2500 charge {qk!r}\n")
    if head_only:
        return s
    return (s + fix + "\n" + extra + "\nthermo_style custom step f_el f_el[1] f_el[3] f_el[4] f_el[5]\n"
            "thermo_modify format float %.15g\n" + ELECTRO_DUMP + f"run {steps}\n")


def charges(n, seed, like=False):
    rng = np.random.default_rng(seed)
    x = rng.uniform(0, L, (n, 3))
    q = rng.uniform(0.5, 1.0, n) * 1e-13
    if not like:
        q *= rng.choice([-1, 1], n)
    return x, q


def rms(f):
    return float(np.sqrt(np.mean(np.sum(f ** 2, axis=1))))


def ok(out):
    assert out.returncode == 0, out.stdout[-3000:]
    assert "ERROR" not in out.stdout, out.stdout[-3000:]
    return out


@pytest.mark.parametrize("rel_acc,order,like", [(1e-2, 5, False), (1e-4, 5, False), (1e-3, 3, True),
                                                (1e-5, 7, True)])
def test_requested_accuracy_against_plain_ewald(tmp_path, rel_acc, order, like):
    """RMS force error against a converged plain Ewald sum <= the requested absolute accuracy
    (mixed and like charges, some pairs overlapping: both clamp the bare part at contact);
    the energy (global scalar) agrees to the same relative order."""
    x, q = charges(120, 11 + order, like)
    d = np.where(np.arange(120) % 3 == 0, 1.2e-4, 2e-5)        # big ones overlap now and then
    fr, er = ewald(x, q, L, radius=d / 2)
    acc = rel_acc * rms(fr)
    out = ok(run(scene(x, q, f"fix el all electro/ewald accuracy {acc!r} cutoff 2.5e-4 order {order}", d=d),
                 tmp_path))
    f = electro_forces(out)
    err = rms(f - fr)
    assert err <= acc, (err, acc)
    assert err > 1e-3 * acc          # a real approximation, not a reference copy
    est = out.thermo()[-1]["el[3]"]
    assert 0.2 * acc < est <= 1.0001 * acc                      # the printed estimate
    assert re.search(r"P3M order %d, mesh \d+ x \d+ x \d+, alpha" % order, out.stdout)
    e = out.thermo()[-1]["el"]
    assert abs(e - er) <= 20 * rel_acc * abs(er), (e, er)


def test_user_alpha_and_mesh_match_ewald(tmp_path):
    """Given splitting and mesh: the estimate is printed, and a fine mesh of order 7 converges."""
    x, q = charges(60, 3)
    fr, _ = ewald(x, q, L, radius=np.full(60, 1e-5))
    out = ok(run(scene(x, q, "fix el all electro/ewald cutoff 4e-4 alpha 12000 mesh 40 40 40 order 7"), tmp_path))
    assert rms(electro_forces(out) - fr) < 1e-6 * rms(fr)


def test_madelung_constant_of_rock_salt(tmp_path):
    """2 x 2 x 2 conventional cells of NaCl (64 ions, +-q, nearest distance r0 = L/4): the energy
    is -(N/2) M k_e q^2 / r0 with M = 1.7475645946; the forces vanish by symmetry."""
    a = L / 2
    pts, qs = [], []
    for i in range(4):
        for j in range(4):
            for k in range(4):
                pts.append(((i + 0.5) * a / 2, (j + 0.5) * a / 2, (k + 0.5) * a / 2))
                qs.append(1e-13 if (i + j + k) % 2 == 0 else -1e-13)
    x, q = np.array(pts), np.array(qs)
    r0 = a / 2
    fscale = KE * 1e-26 / r0 ** 2
    out = ok(run(scene(x, q, f"fix el all electro/ewald accuracy {1e-6 * fscale!r} cutoff {0.9 * r0 * 2!r}"),
                 tmp_path))
    assert "net charge" not in out.stdout
    e = out.thermo()[-1]["el"]
    M = -e * r0 / (len(q) / 2 * KE * 1e-26)
    assert abs(M - 1.7475645946) < 3e-7, M
    assert np.abs(electro_forces(out)).max() < 1e-7 * fscale


def test_image_box_sum_and_surface_term(tmp_path):
    """images N reproduces the paper's sum over (2N+1)^3 boxes (numpy, Eq. 2.13); for like charges
    it differs from Ewald by the surface term (4 pi / 3V) k_e q_i (Q x_i - sum_j q_j x_j), which
    is most of the force and does not shrink with N; what is left shrinks with N."""
    x, q = charges(60, 5, like=True)
    fe, _ = ewald(x, q, L)
    s = surface_term(x, q, L)
    left = []
    for N in (1, 2):
        out = ok(run(scene(x, q, f"fix el all electro/ewald images {N}"), tmp_path / f"im{N}"))
        assert "net charge" in out.stdout and "image boxes" in out.stdout
        fi = electro_forces(out)
        fn = image_sum(x, q, L, N, radius=np.full(len(q), 1e-5))
        assert np.abs(fi - fn).max() <= 1e-10 * np.abs(fn).max()
        assert rms(fi - fe) > 0.5 * rms(fi)              # the bias is most of the force
        assert abs(rms(fi - fe) / rms(s) - 1) < 0.05
        left.append(rms(fi - fe - s))
    assert left[1] < 0.02 * rms(s) and left[1] < 0.7 * left[0], left
    out = ok(run(scene(x, q, f"fix el all electro/ewald accuracy {1e-5 * rms(fe)!r} cutoff 3e-4"),
                 tmp_path / "ew"))
    assert rms(electro_forces(out) - fe) < 1e-5 * rms(fe)


def test_net_charge_warning_only_for_charged_box(tmp_path):
    x, q = charges(40, 8)
    q[-1] = -q[:-1].sum()                                  # neutral
    out = ok(run(scene(x, q, "fix el all electro/ewald accuracy 1e-12 cutoff 3e-4"), tmp_path / "n"))
    assert "net charge" not in out.stdout
    q[-1] += 3e-14
    out = ok(run(scene(x, q, "fix el all electro/ewald accuracy 1e-12 cutoff 3e-4"), tmp_path / "c"))
    assert re.search(r"WARNING: fix el electro/ewald: the box carries a net charge of 3e-14 C", out.stdout)


@pytest.mark.parametrize("nprocs,procs", [(2, ""), (4, "processors 2 2 1")])
def test_ranks_and_cuts_same_forces(tmp_path, nprocs, procs):
    """1 rank against 2 ranks, and 4 ranks cut along x and y: the same forces to round-off."""
    x, q = charges(150, 9)
    fix = "fix el all electro/ewald accuracy 1e-12 cutoff 2.5e-4"
    a = ok(run(scene(x, q, fix), tmp_path / "np1"))
    b = ok(run(scene(x, q, fix, procs=procs), tmp_path / f"np{nprocs}", nprocs=nprocs))
    if procs:
        assert "2 by 2 by 1" in b.stdout
    fa, fb = electro_forces(a), electro_forces(b)
    assert np.abs(fa - fb).max() <= 1e-11 * np.abs(fa).max()
    assert abs(a.thermo()[-1]["el"] - b.thermo()[-1]["el"]) <= 1e-11 * abs(a.thermo()[-1]["el"])


def test_images_mode_same_on_two_ranks(tmp_path):
    x, q = charges(50, 4, like=True)
    a = ok(run(scene(x, q, "fix el all electro/ewald images 1"), tmp_path / "a"))
    b = ok(run(scene(x, q, "fix el all electro/ewald images 1"), tmp_path / "b", nprocs=2))
    fa, fb = electro_forces(a), electro_forces(b)
    assert np.abs(fa - fb).max() <= 1e-11 * np.abs(fa).max()


def test_restart_between_evaluations_and_motion(tmp_path):
    """every 3, moving charges: a run restarted at step 10 (between evaluations) ends where the
    run that went through does; the forces are held between evaluations."""
    x, q = charges(50, 6)
    q *= 100                                                # they move visibly in 20 steps
    fix = "fix el all electro/ewald accuracy 1e-9 cutoff 2.5e-4 every 3"
    extra = "fix integr all nve/sphere\n"
    full = ok(run(scene(x, q, fix, steps=20, extra=extra), tmp_path / "full"))
    ok(run(scene(x, q, fix, steps=10, extra=extra) + "write_restart r.10\n", tmp_path / "split"))
    cont = ok(run(f"""atom_modify map array
newton off
communicate single vel yes
read_restart r.10
neighbor 1e-5 bin
""" + materials([70e9], [0.22]) + f"""pair_style gran model hertz tangential history
pair_coeff * *
timestep 1e-8
{fix}
{extra}thermo_style custom step f_el[1]
{ELECTRO_DUMP}run 10
""", tmp_path / "split"))
    a, b = full.dump("dump.el"), cont.dump("dump.el")
    moved = max(abs(u - v) for u, v in zip(a["x"], x[:, 0]))
    assert moved > 1e-9
    for c in ("x", "y", "z", "f_el[1]", "f_el[2]", "f_el[3]"):
        scale = max(abs(u) for u in a[c])
        assert max(abs(u - v) for u, v in zip(a[c], b[c])) <= 1e-12 * scale, c
    ev = [r["el[1]"] for r in full.thermo()]
    assert ev[-1] == 7                                      # steps 0, 3, ..., 18


def test_dense_like_charged_cluster_stays_bounded(tmp_path):
    """Saturation charges packed and overlapping, all of one sign (hard case): finite forces,
    bounded by the clamped pair forces plus the smooth periodic part, equal to the reference."""
    rng = np.random.default_rng(12)
    R, qsat = 30e-6, 3.05e-13
    x = 0.5 * L + rng.uniform(-1e-4, 1e-4, (60, 3))
    x[1] = x[0] + 1e-12                                     # coincident centres
    q = np.full(60, qsat)
    fr, _ = ewald(x, q, L, radius=np.full(60, R))
    out = ok(run(scene(x, q, f"fix el all electro/ewald accuracy {1e-4 * rms(fr)!r} cutoff 3e-4", d=2 * R),
                 tmp_path))
    f = electro_forces(out)
    assert np.all(np.isfinite(f))
    assert np.abs(f).max() < KE * qsat ** 2 * 60 / (2 * R) ** 2
    assert rms(f - fr) <= 1e-4 * rms(fr)


@pytest.mark.parametrize("fix,msg", [
    ("electro/ewald accuracy 1e-12", "needs keyword 'cutoff RC'"),
    ("electro/ewald cutoff 3e-4", "needs keyword 'accuracy ACC'"),
    ("electro/ewald accuracy 1e-12 cutoff 3e-4 order 9", "keyword 'order' expects 2..7, got '9'"),
    ("electro/ewald accuracy 1e-12 cutoff 3e-4 colour red", "unknown keyword 'colour' (followed by 'red')"),
    ("electro/ewald accuracy -1 cutoff 3e-4", "keyword 'accuracy' expects a positive force in N, got '-1'"),
    ("electro/ewald images 2 cutoff 3e-4", "keyword 'images'"),
    ("electro/ewald accuracy 1e-12x cutoff 3e-4", "keyword 'accuracy' expects a finite number, got '1e-12x'"),
    ("electro/ewald accuracy 1e-12 cutoff 3e-4 mesh 8 8", "keyword 'mesh' expects 3 value(s), got 2"),
    ("electro/ewald accuracy 1e-12 cutoff 3e-4 mesh 8 1 8", "keyword 'mesh' expects three sizes 2..4096, got '1'"),
    ("electro/ewald accuracy 1e-12 cutoff 3e-4 kspace_every 0", "keyword 'kspace_every' expects 1..2147483647, got '0'"),
    ("electro/ewald images 51", "keyword 'images' expects a number of layers 0..50, got '51'"),
    ("electro/ewald accuracy 1e-12 cutoff 3e-4 every x", "keyword 'every' expects an integer, got 'x'"),
])
def test_bad_input_is_rejected(tmp_path, fix, msg):
    x, q = charges(4, 1)
    out = run(scene(x, q, "fix el all " + fix), tmp_path)
    assert out.returncode != 0
    # one message names the command, the keyword and the value
    assert any("fix el electro/ewald: " + msg in line for line in out.stdout.splitlines()), out.stdout[-2000:]


def test_non_periodic_box_is_rejected(tmp_path):
    x, q = charges(4, 1)
    s = scene(x, q, "fix el all electro/ewald accuracy 1e-12 cutoff 3e-4").replace("boundary p p p",
                                                                                   "boundary p p f")
    out = run(s, tmp_path)
    assert out.returncode != 0 and "requires a periodic box" in out.stdout


def test_mesh_part_held_between_its_updates(tmp_path):
    """kspace_every 5: the mesh part is recomputed at steps 0, 5, ..., the real-space part every
    step; on moving charges the held mesh part stays close to the fresh one, and a run restarted
    at step 12 (between mesh updates) ends where the run that went through does."""
    x, q = charges(50, 6)
    q *= 100
    extra = "fix integr all nve/sphere\n"
    fix5 = "fix el all electro/ewald accuracy 1e-9 cutoff 2.5e-4 kspace_every 5"
    full = ok(run(scene(x, q, fix5, steps=20, extra=extra), tmp_path / "full"))
    last = full.thermo()[-1]
    assert last["el[1]"] == 21 and last["el[5]"] == 5      # real space 0..20, mesh 0, 5, .., 20
    fresh = ok(run(scene(x, q, "fix el all electro/ewald accuracy 1e-9 cutoff 2.5e-4", steps=20, extra=extra),
                   tmp_path / "fresh"))
    a, b = electro_forces(full), electro_forces(fresh)
    assert 0 < np.abs(a - b).max() < 1e-3 * rms(b)
    ok(run(scene(x, q, fix5, steps=12, extra=extra) + "write_restart r.12\n", tmp_path / "split"))
    cont = ok(run(f"""atom_modify map array
newton off
communicate single vel yes
read_restart r.12
neighbor 1e-5 bin
""" + materials([70e9], [0.22]) + f"""pair_style gran model hertz tangential history
pair_coeff * *
timestep 1e-8
{fix5}
{extra}thermo_style custom step f_el[1] f_el[5]
{ELECTRO_DUMP}run 8
""", tmp_path / "split"))
    assert np.abs(electro_forces(cont) - a).max() <= 1e-12 * np.abs(a).max()
    assert cont.thermo()[-1]["el[5]"] == 3          # steps 12 (energy only: forces held), 15, 20


def test_held_mesh_forces_migrate_with_atoms(tmp_path):
    """kspace_every 7 on 2 ranks while the charges drift across the cut between the ranks (and the
    periodic boundary): the held mesh forces travel with their atoms, the run equals the 1-rank run."""
    x, q = charges(40, 13)
    x[:10, 0] = 0.5 * L - rng_offsets(10)               # just before the cut at x = L/2
    fix = "fix el all electro/ewald accuracy 1e-12 cutoff 2.5e-4 kspace_every 7"
    extra = "velocity all set 100 0 0\nfix integr all nve/sphere\n"
    a = ok(run(scene(x, q, fix, steps=20, extra=extra), tmp_path / "np1"))
    b = ok(run(scene(x, q, fix, steps=20, extra=extra, procs="processors 2 1 1"), tmp_path / "np2", nprocs=2))
    assert "2 by 1 by 1" in b.stdout
    da, db = a.dump("dump.el"), b.dump("dump.el")
    crossed = sum(1 for u in da["x"][:10] if u > 0.5 * L)
    assert crossed >= 5
    for c in ("x", "f_el[1]", "f_el[2]", "f_el[3]"):
        scale = max(abs(u) for u in da[c])
        assert max(abs(u - v) for u, v in zip(da[c], db[c])) <= 1e-11 * scale, c
    assert a.thermo()[-1]["el[5]"] == 3                  # steps 0, 7, 14


def rng_offsets(n):
    return np.linspace(1e-6, 1.5e-5, n)


def test_real_space_pair_list_exact_while_moving(tmp_path):
    """The real-space pair list kept across evaluations: with 40 charges moving on prescribed
    paths (fix move, up to 35 m/s, 0.35 um per step) through the periodic boundaries, the forces
    with a skin of 1 um (rebuilt every few steps) equal those of a list rebuilt at every
    evaluation (skin 0) to round-off at every step, on 1 rank and on 2 ranks cut along y."""
    x, q = charges(40, 21)
    x[:8, 1] = 0.5 * L + np.linspace(-3e-6, 3e-6, 8)      # across the cut y = L/2
    fwd = [k for k in range(8, 40) if math.sin(12.9898 * (k + 1)) > 0.5][:4]   # moving along +x
    x[fwd, 0] = L - np.linspace(1e-6, 4e-6, len(fwd))      # across the periodic boundary x = L
    extra = """variable dx atom 2e1*sin(12.9898*id)*step*dt
variable dy atom 2e1*sin(78.233*id)*step*dt
variable dz atom 2e1*sin(37.719*id)*step*dt
fix mv all move variable v_dx v_dy v_dz NULL NULL NULL
neigh_modify delay 0"""
    runs = {}
    for tag, skin, procs, nprocs in (("ref", 0, "", 1), ("list", 1e-6, "", 1),
                                     ("cuty", 1e-6, "processors 1 2 1", 2)):
        fix = f"fix el all electro/ewald accuracy 1e-12 cutoff 2.5e-4 skin {skin}"
        out = ok(run(scene(x, q, fix, steps=60, extra=extra, procs=procs), tmp_path / tag, nprocs=nprocs))
        runs[tag] = (out, electro_snapshots(tmp_path / tag / "dump.el"))
    ref = runs["ref"][1]
    assert electro_pair_list_builds(runs["ref"][0]) == 61
    assert 5 <= electro_pair_list_builds(runs["list"][0]) <= 40
    x0, x1 = ref[0][1][:, :3], ref[60][1][:, :3]
    assert np.any(np.sign(x0[:8, 1] - 0.5 * L) != np.sign(x1[:8, 1] - 0.5 * L))
    assert np.any(np.abs(x1[fwd, 0] - x0[fwd, 0]) > 0.5 * L)  # wrapped
    for tag in ("list", "cuty"):
        snaps = runs[tag][1]
        assert sorted(snaps) == sorted(ref)
        for s in sorted(ref):
            a, b = ref[s][1], snaps[s][1]
            assert np.array_equal(a[:, :3], b[:, :3])
            assert np.abs(a[:, 3:] - b[:, 3:]).max() <= 1e-12 * np.abs(a[:, 3:]).max(), (tag, s)
