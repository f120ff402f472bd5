"""fix electro/plates (duct paper, section II.B) against an independent
reference (plate_ref.py: Fourier-Bessel and image series, trigamma)."""
import math
import re

import numpy as np
import pytest
from scipy import special

import plate_ref
from harness import ELECTRO_DUMP, electro_forces, materials, rel, run

L = 2e-3
R = 30e-6
Q = 3.05e-13          # saturation charge of the duct particles (Table III)
SPACING = 12 * L      # independent pairs: further apart than any cutoff


def scene(atoms, fix, steps=0, extra="", bnd="f f f", zmax=None):
    zmax = zmax or max(a[2] for a in atoms) + 5 * L
    s = f"""
atom_style hybrid granular charge
atom_modify map array
boundary {bnd}
newton off
communicate single vel yes
units si
hard_particles yes
region reg block {-5 * L!r} {5 * L!r} {-0.2 * L!r} {1.2 * L!r} {-5 * L!r} {zmax!r} units box
create_box 2 reg
neighbor 1e-5 nsq
""" + materials([3e9, 69e9], [0.35, 0.35], e=1.0, mu=0.0) + """
pair_style gran model hertz tangential no_history
pair_coeff * *
timestep 1e-8
"""
    for n, (x, y, z, q) in enumerate(atoms, 1):
        s += f"create_atoms 1 single {x!r} {y!r} {z!r}\nset atom {n} diameter {2 * R!r} density 1050 charge {q!r}\n"
    s += fix + "\n" + extra + "\n" + ELECTRO_DUMP + f"run {steps}\n"
    return s


forces = electro_forces


def random_pairs(n, rng, rmax):
    """n independent pairs; y anywhere between the plates, some within a radius."""
    atoms = []
    for k in range(n):
        z0 = k * SPACING
        ys = rng.uniform(R, L - R, 2)
        if k % 4 == 0:
            ys[0] = R * rng.uniform(1.0, 1.5)              # next to the lower plate
        if k % 4 == 1:
            ys[1] = L - R * rng.uniform(1.0, 1.5)          # next to the upper plate
        r = rng.uniform(2.2 * R, rmax)
        phi = rng.uniform(0, 2 * math.pi)
        qi, qj = Q * rng.choice([-1, 1]), Q * rng.uniform(-1, 1)
        atoms.append((0.0, ys[0], z0, qi))
        atoms.append((r * math.cos(phi), ys[1], z0 + r * math.sin(phi), qj))
    return atoms


def reference(atoms):
    f = np.zeros((len(atoms), 3))
    for k in range(0, len(atoms), 2):
        (xi, yi, zi, qi), (xj, yj, zj, qj) = atoms[k], atoms[k + 1]
        fi = plate_ref.pair_force(qi, qj, (xi - xj, zi - zj), yi, yj, L)
        fj = plate_ref.pair_force(qj, qi, (xj - xi, zj - zi), yj, yi, L)
        f[k] = [fi[0], fi[1] + plate_ref.self_force(qi, yi, L), fi[2]]
        f[k + 1] = [fj[0], fj[1] + plate_ref.self_force(qj, yj, L), fj[2]]
    return f


@pytest.mark.parametrize("method", ["converged", "paper"])
def test_self_image_closed_form(tmp_path, method):
    ys = [R, 1.2 * R, 0.1 * L, 0.3 * L, 0.5 * L, 0.77 * L, L - 1.5 * R]
    atoms = [(0.0, y, k * SPACING, Q) for k, y in enumerate(ys)]
    out = run(scene(atoms, f"fix el all electro/plates axis y lo 0 hi {L!r} method {method}"), tmp_path)
    assert out.returncode == 0, out.stdout[-3000:]
    f = forces(out)
    scale = abs(plate_ref.self_force(Q, 0.25 * L, L))
    for k, y in enumerate(ys):
        expect = plate_ref.self_force(Q, y, L)
        assert f[k, 0] == 0 and f[k, 2] == 0
        # converged: the closed form; paper: N_im images plus the integral tail
        tol = 1e-12 if method == "converged" else 5e-3
        assert abs(f[k, 1] - expect) <= tol * max(abs(expect), scale), (y, f[k, 1], expect)
    assert f[0, 1] < 0 and f[-1, 1] > 0          # pulled to the nearer plate


@pytest.mark.parametrize("tol", [1e-4, 1e-6, 1e-9])
def test_converged_method_meets_its_tolerance(tmp_path, tol):
    rng = np.random.default_rng(11)
    atoms = random_pairs(24, rng, rmax=4 * L)
    out = run(scene(atoms, f"fix el all electro/plates axis y lo 0 hi {L!r} method converged tol {tol}"),
              tmp_path)
    assert out.returncode == 0, out.stdout[-3000:]
    f, ref = forces(out), reference(atoms)
    err = np.linalg.norm(f - ref, axis=1) / np.linalg.norm(ref, axis=1)
    assert err.max() <= tol, (err.max(), int(err.argmax()))
    # in-plane components of a pair are equal and opposite (normal ones need not be)
    for k in range(0, len(atoms), 2):
        for c in (0, 2):
            assert abs(f[k, c] + f[k + 1, c]) <= 1e-12 * abs(f[k, c]) + 1e-30


def test_paper_method_within_its_far_field_accuracy(tmp_path):
    """N_im = 2 images plus the residual up to z_ff = 1.5 L, the far-field form up
    to z_c = 3 L: within the paper's ~10 % (measured bound in the docs)."""
    rng = np.random.default_rng(5)
    atoms = random_pairs(24, rng, rmax=2.9 * L)
    out = run(scene(atoms, f"fix el all electro/plates axis y lo 0 hi {L!r} method paper nim 2 zff 1.5 zc 3"),
              tmp_path)
    assert out.returncode == 0, out.stdout[-3000:]
    f, ref = forces(out), reference(atoms)
    err = np.linalg.norm(f - ref, axis=1) / np.linalg.norm(ref, axis=1)
    assert err.max() < 0.1, err.max()
    near = [k for k in range(len(atoms)) if math.hypot(atoms[k - k % 2][0] - atoms[k - k % 2 + 1][0],
                                                      atoms[k - k % 2][2] - atoms[k - k % 2 + 1][2]) < 1.5 * L]
    assert err[near].max() < 0.05, err[near].max()   # measured 2.2 % (N_im = 2 + residual)


def test_cutoff_is_chosen_and_printed(tmp_path):
    atoms = [(0.0, 0.4 * L, 0.0, Q), (0.5 * L, 0.6 * L, 0.0, -Q)]
    out = run(scene(atoms, f"fix el all electro/plates axis y lo 0 hi {L!r} method converged tol 1e-6"),
              tmp_path / "tol")
    assert "cutoff" in out.stdout and "= 4.9" in out.stdout
    out = run(scene(atoms, f"fix el all electro/plates axis y lo 0 hi {L!r} method converged cutoff gravity 0.01"),
              tmp_path / "g")
    assert out.returncode == 0 and "of the weight" in out.stdout


def inlet_scene(fix, n, diameter=2 * R, charge=Q, every=5, steps=6, y0=0.0, y1=L, x0=-2 * L, x1=2 * L,
                slab=2 * L, atoms=()):
    """No particles (or only `atoms`) at the start: fix duct/inlet inserts n spheres of `diameter` and
    `charge` at step `every`, with centres in [x0 + r, x1 - r] x [y0 + r, y1 - r] x a slab along z.
    No time integration: they stay where they were inserted; the last dump is at step `steps`."""
    rho = 1050.0
    mpart = rho * math.pi / 6 * diameter ** 3
    mdot = (n + 0.5) * mpart / (1e-8 * every)
    ins = (f"fix ins all duct/inlet type 1 diameter {diameter!r} density {rho} massrate {mdot!r} "
           f"xlo {x0!r} xhi {x1!r} ylo {y0!r} yhi {y1!r} z0 0 zout {20 * L!r} umean 1e-3 seed 4711 "
           f"every {every} slab {slab!r} charge {charge!r}")
    s = scene(list(atoms) or [(0.0, 0.5 * L, 15 * L, 0.0)], fix, steps=steps, zmax=21 * L,
              extra=ins)
    return s, mpart


def full_reference(x, q, radius=R):
    """Every pair (no cutoff) and the self term from plate_ref; centres closer to a plate than
    their radius are evaluated at the radius. Returns (total force per particle, pair forces
    [i, j, 3])."""
    n = len(q)
    y = np.clip(x[:, 1], radius, L - radius)
    fp = np.zeros((n, n, 3))
    for i in range(n):
        for j in range(n):
            if i != j and q[i] != 0 and q[j] != 0:
                fp[i, j] = plate_ref.pair_force(q[i], q[j], (x[i, 0] - x[j, 0], x[i, 2] - x[j, 2]), y[i], y[j], L)
    f = fp.sum(axis=1)
    f[:, 1] += [plate_ref.self_force(qi, yi, L) if qi else 0.0 for qi, yi in zip(q, y)]
    return f, fp


def inserted(out):
    """Positions of the particles of the last snapshot (id order) and their electrostatic forces."""
    d = out.dump("dump.el")
    return np.array([d["x"], d["y"], d["z"]]).T, electro_forces(out)


def test_cutoff_gravity_follows_late_charges(tmp_path):
    """`cutoff gravity F`: no charged particle at the start (one neutral particle), 15 charged ones
    inserted later; the cutoff must follow them, so that every neglected pair force is below F times
    the weight of the lightest charged particle (issue 10: it stayed at 0.3 L, computed at init)."""
    frac = 0.01
    fix = f"fix el all electro/plates axis y lo 0 hi {L!r} method converged cutoff gravity {frac}"
    script, mpart = inlet_scene(fix, 15)
    out = run(script, tmp_path)
    assert out.returncode == 0, out.stdout[-3000:]
    x, f = inserted(out)
    q = np.where(np.arange(len(x)) == 0, 0.0, Q)          # id 1 is the neutral one
    assert len(x) == 16
    ref, fp = full_reference(x, q)
    w = frac * mpart * 9.81
    npart = (q != 0).sum() - 1
    bound = npart * w + 1e-6 * np.abs(fp).sum(axis=1).max(axis=1)
    err = np.abs(f - ref).max(axis=1)
    assert np.all(err <= bound), (err / bound).max()
    # the check can fail: truncating at the stale 0.3 L breaks the bound
    s = np.hypot(x[:, None, 0] - x[None, :, 0], x[:, None, 2] - x[None, :, 2]) / L
    stale = ref - (fp * (s >= 0.3)[:, :, None]).sum(axis=1)
    assert np.any(np.abs(stale - ref).max(axis=1) > 2 * bound)
    # the cutoff is global: the same forces on 2 ranks cut along the plates' normal
    two = run(script.replace("create_box", "processors 1 2 1\ncreate_box"), tmp_path / "np2", nprocs=2)
    assert two.returncode == 0, two.stdout[-3000:]
    x2, f2 = inserted(two)
    assert np.array_equal(x2, x)
    assert np.abs(f2 - f).max() <= 1e-12 * np.abs(f).max()


def test_cutoff_gravity_reads_the_runs_gravity(tmp_path):
    """`cutoff gravity F` weighs with the run's `fix gravity` (9.81 m/s^2 without one): F = 0.01
    with no gravity fix and F = 1e-4 with g = 981 m/s^2 ask for the same weight F m g, so the
    forces are the same; F = 0.01 with g = 981 (100 times the weight) cuts shorter: its error
    stays within its own bound and breaks the bound of g = 9.81."""
    def forces(frac, grav, d):
        fix = f"fix el all electro/plates axis y lo 0 hi {L!r} method converged cutoff gravity {frac}"
        if grav:      # no integrator here: the particles stay where they were inserted
            fix = f"fix g all gravity {grav} vector 0 0 -1\n" + fix
        script, mpart = inlet_scene(fix, 15)
        out = run(script, tmp_path / d)
        assert out.returncode == 0, out.stdout[-3000:]
        return (*inserted(out), mpart)
    x, f, mpart = forces(0.01, 0, "none")
    x2, f2, _ = forces(1e-4, 981.0, "g981")
    x3, f3, _ = forces(0.01, 981.0, "g981big")
    assert np.array_equal(x2, x) and np.array_equal(x3, x)
    assert np.abs(f2 - f).max() <= 1e-14 * np.abs(f).max()
    q = np.where(np.arange(len(x)) == 0, 0.0, Q)
    ref, fp = full_reference(x, q)
    npart = (q != 0).sum() - 1
    err = np.abs(f3 - ref).max(axis=1)
    small = npart * 0.01 * mpart * 9.81 + 1e-6 * np.abs(fp).sum(axis=1).max(axis=1)
    big = npart * 0.01 * mpart * 981.0 + 1e-6 * np.abs(fp).sum(axis=1).max(axis=1)
    assert np.all(err <= big), (err / big).max()
    assert np.any(err > small), (err / small).max()


@pytest.mark.parametrize("method", ["converged", "paper"])
def test_clamping_at_each_particles_radius_late_insertion(tmp_path, method):
    """Large spheres (radius 0.15 L) inserted later into a duct holding one 60 um particle, with
    centres down to 0.2 radii from a plate: each is evaluated at its own radius from the plate
    (issue 10: the clamping distance was the smallest radius present at init, here 30 um, and
    1e-9 L with none)."""
    Rb, n = 0.15 * L, 8
    fix = f"fix el all electro/plates axis y lo 0 hi {L!r} method {method}"
    script, _ = inlet_scene(fix, n, diameter=2 * Rb, y0=-0.8 * Rb, y1=L + 0.8 * Rb)
    out = run(script, tmp_path)
    assert out.returncode == 0, out.stdout[-3000:]
    x, f = inserted(out)
    assert len(x) == n + 1
    x, f = x[1:], f[1:]                                    # id 1: the neutral 60 um particle
    q = np.full(n, Q)
    gap = np.minimum(x[:, 1], L - x[:, 1])
    assert np.any(gap < 0.9 * Rb)                          # the check can fail
    if method == "converged":
        ref, _ = full_reference(x, q, radius=Rb)
        assert np.abs(f - ref).max() <= 1e-5 * np.abs(ref).max(), np.abs(f - ref).max() / np.abs(ref).max()
    else:
        # the paper's self term (within 0.5 %, test_self_image_closed_form) dominates next to a plate
        for k in np.flatnonzero(gap < Rb):
            expect = plate_ref.self_force(Q, np.clip(x[k, 1], Rb, L - Rb), L)
            assert rel(f[k, 1], expect) < 0.05, (k, f[k, 1], expect)


def test_cutoff_gravity_needs_the_converged_method(tmp_path):
    """`cutoff gravity F` chooses the converged method's cutoff; with `method paper` (cut at z_c)
    it was silently ignored: now an error naming the command, the keyword and the method."""
    atoms = [(0.0, 0.4 * L, 0.0, Q), (0.5 * L, 0.6 * L, 0.0, -Q)]
    out = run(scene(atoms, f"fix el all electro/plates axis y lo 0 hi {L!r} method paper cutoff gravity 0.01"),
              tmp_path)
    assert out.returncode != 0 or "ERROR" in out.stdout
    line = next(l for l in out.stdout.splitlines() if "ERROR" in l)
    for e in ("fix el electro/plates", "cutoff gravity", "'0.01'", "method paper"):
        assert e in line, (e, line)


def test_hard_cases_finite(tmp_path):
    """Centres on or inside a plate, overlapping particles, a dense cluster of
    saturation charges of one sign."""
    atoms = [(0.0, 0.0, 0.0, Q), (0.0, -0.5 * R, 5 * L, Q), (1e-12, 0.5 * L, 9 * L, Q),
             (0.0, 0.5 * L, 9 * L, Q), (0.0, L + 0.3 * R, 15 * L, -Q)]
    rng = np.random.default_rng(3)
    for k in range(80):
        atoms.append((*rng.uniform(-3 * R, 3 * R, 1), rng.uniform(0, L), 20 * L + rng.uniform(-3 * R, 3 * R), Q))
    for method in ("converged", "paper"):
        out = run(scene(atoms, f"fix el all electro/plates axis y lo 0 hi {L!r} method {method}"),
                  tmp_path / method)
        assert out.returncode == 0, out.stdout[-3000:]
        f = forces(out)
        assert np.all(np.isfinite(f))
        # bounded by the value at contact: every pair at 2R, self at R
        assert np.abs(f).max() < plate_ref.K * Q * Q * (85 / (2 * R) ** 2 + 1 / R ** 2)


def test_one_and_two_ranks_same_forces(tmp_path):
    rng = np.random.default_rng(9)
    atoms = [(rng.uniform(-1.8 * L, 1.8 * L), rng.uniform(R, L - R), rng.uniform(0, 30 * L),
              Q * rng.uniform(-1, 1)) for _ in range(150)]
    fix = f"fix el all electro/plates axis y lo 0 hi {L!r} method converged tol 1e-6"
    a = run(scene(atoms, fix, zmax=31 * L), tmp_path / "np1")
    b = run(scene(atoms, fix, zmax=31 * L), tmp_path / "np2", nprocs=2)
    assert a.returncode == 0 and b.returncode == 0, b.stdout[-2000:]
    fa, fb = forces(a), forces(b)
    assert np.abs(fa - fb).max() <= 1e-12 * np.abs(fa).max()


@pytest.mark.parametrize("method", ["converged", "paper"])
def test_cuts_along_two_axes_same_forces(tmp_path, method):
    """4 ranks cut along the plate normal and an in-plane axis (2 2 1, 1 2 2) or two in-plane
    axes (2 1 2): the same forces as on 1 rank (issue 10: sources were sent by their 3-D distance
    to a rank's box while the cutoff is in-plane, so cuts along the normal dropped pairs)."""
    rng = np.random.default_rng(9)
    atoms = [(rng.uniform(-1.8 * L, 1.8 * L), rng.uniform(R, L - R), rng.uniform(0, 20 * L),
              Q * rng.uniform(-1, 1)) for _ in range(120)]
    # pairs closer than the cutoff in the plane whose partners lie further than it in 3-D from the
    # other's sub-domain (the cuts are at x = 0, y = L/2, z = 8 L): next to opposite plates, across
    # a cut along x and one along z, one partner just beside the cut, the other just inside rc
    rc = {"converged": 4.95123, "paper": 3.0}[method] * L
    atoms += [(-0.005 * L, 0.1 * L, 2 * L, Q), (rc - 0.015 * L, 0.9 * L, 2 * L, Q),
              (-3 * L, 0.1 * L, 8 * L - 0.005 * L, Q), (-3 * L, 0.9 * L, 8 * L + rc - 0.015 * L, -Q)]
    fix = f"fix el all electro/plates axis y lo 0 hi {L!r} method {method}"
    a = run(scene(atoms, fix, zmax=21 * L), tmp_path / "np1")
    assert a.returncode == 0, a.stdout[-2000:]
    fa = forces(a)
    for cut in ("2 2 1", "1 2 2", "2 1 2"):
        b = run(scene(atoms, fix, zmax=21 * L).replace("create_box", f"processors {cut}\ncreate_box"),
                tmp_path / cut.replace(" ", ""), nprocs=4)
        assert b.returncode == 0, b.stdout[-2000:]
        assert cut.replace(" ", " by ") in b.stdout
        fb = forces(b)
        assert np.abs(fa - fb).max() <= 1e-12 * np.abs(fa).max(), (cut, np.abs(fa - fb).max() / np.abs(fa).max())


@pytest.mark.parametrize("cut", ["", " cutoff rms 1e-3", " cutoff rms 1e-3 modes rms", " tol 1e-3 farfield mesh"])
def test_restart_between_evaluations(tmp_path, cut):
    """every 10: a restart at step 15 continues with the held forces; `cutoff rms` with the
    cutoff measured at step 0 (not measured again after the restart); `farfield mesh` with its grid
    built again from the settings."""
    rng = np.random.default_rng(2)
    atoms = [(rng.uniform(-L, L), rng.uniform(2 * R, L - 2 * R), rng.uniform(0, 10 * L), Q * rng.uniform(-1, 1))
             for _ in range(40)]
    fix = f"fix el all electro/plates axis y lo 0 hi {L!r} method converged every 10{cut}"
    extra = "fix integr all nve/sphere\n"
    full = run(scene(atoms, fix, steps=30, extra=extra), tmp_path / "full")
    first = scene(atoms, fix, steps=15, extra=extra) + "write_restart r.15\n"
    run(first, tmp_path / "split")
    cont = run(f"""
atom_modify map array
newton off
communicate single vel yes
read_restart r.15
neighbor 1e-5 nsq
""" + materials([3e9, 69e9], [0.35, 0.35], e=1.0, mu=0.0) + f"""
pair_style gran model hertz tangential no_history
pair_coeff * *
timestep 1e-8
{fix}
{extra}
{ELECTRO_DUMP}run 15
""", tmp_path / "split")
    assert full.returncode == 0 and cont.returncode == 0, cont.stdout[-3000:]
    if "rms" in cut:
        assert calibrated_cutoff(full)[1] == 1 and calibrated_cutoff(cont)[1] == 0
    a, b = full.dump("dump.el"), cont.dump("dump.el")
    for c in ("x", "y", "z", "f_el[1]", "f_el[2]"):
        assert max(abs(u - v) for u, v in zip(a[c], b[c])) <= 1e-12 * max(abs(u) for u in a[c])


def strip(n, rng, length, width=L, pos=0.8):
    """n non-overlapping charged particles at random in a strip of the duct (width along x, length
    along z), charges 0.2..1 Q, a fraction `pos` of them positive (as bench/electro_accuracy.py)."""
    pts = []
    while len(pts) < n:
        p = rng.uniform([-width / 2 + R, R, 0.0], [width / 2 - R, L - R, length])
        if all(np.sum((p - o) ** 2) >= (2.5 * R) ** 2 for o in pts):
            pts.append(p)
    q = Q * rng.uniform(0.2, 1.0, n) * rng.choice([-1, 1], n, p=[1 - pos, pos])
    return [(*p, qk) for p, qk in zip(pts, q)]


def calibrated_cutoff(out):
    """The cutoff (m) of the last 'cutoff rms' calibration printed, and the number of calibrations."""
    lines = [l for l in out.stdout.splitlines() if "calibrated at step" in l]
    return (float(lines[-1].split("cutoff ")[2].split(" m")[0]) if lines else None), len(lines)


@pytest.fixture(scope="module")
def dense_strip():
    """220 charges in 12 L of a duct 1 L wide, with the independent reference (every pair)."""
    atoms = strip(220, np.random.default_rng(21), 12 * L)
    x, q = np.array([a[:3] for a in atoms]), np.array([a[3] for a in atoms])
    ref, fp = full_reference(x, q)
    return atoms, x, ref, fp


@pytest.mark.parametrize("target", [1e-2, 1e-4])
def test_cutoff_rms_meets_its_target(tmp_path, dense_strip, target):
    """`cutoff rms E`: the cutoff is measured on the charged particles so that the RMS force error
    is at most E of the mean force, against the independent reference with every pair; it is much
    shorter than the per-pair cutoff of tol, and a cutoff 0.7 times as long misses the target
    (the check can fail). The same forces and cutoff on 2 ranks."""
    atoms, x, ref, fp = dense_strip
    fix = f"fix el all electro/plates axis y lo 0 hi {L!r} method converged tol 1e-6 cutoff rms {target}"
    script = scene(atoms, fix, extra="run 0", zmax=13 * L)    # the second run: after the calibration
    out = run(script, tmp_path / "np1")
    assert out.returncode == 0, out.stdout[-3000:]
    rc, ncal = calibrated_cutoff(out)
    assert ncal == 1 and rc < 0.8 * 4.95 * L, (ncal, rc / L)
    f = forces(out)
    err = np.linalg.norm(f - ref, axis=1)
    mean = np.linalg.norm(ref, axis=1).mean()
    assert np.sqrt(np.mean(err ** 2)) <= target * mean, np.sqrt(np.mean(err ** 2)) / mean
    s = np.hypot(x[:, None, 0] - x[None, :, 0], x[:, None, 2] - x[None, :, 2])
    short = (fp * (s >= 0.7 * rc)[:, :, None]).sum(axis=1)
    assert np.sqrt(np.mean(np.sum(short ** 2, axis=1))) > target * mean
    two = run(script.replace("create_box", "processors 1 2 1\ncreate_box"), tmp_path / "np2", nprocs=2)
    assert two.returncode == 0, two.stdout[-3000:]
    assert calibrated_cutoff(two) == (rc, 1)
    assert np.abs(forces(two) - f).max() <= 1e-12 * np.abs(f).max()


def mode_pair_forces(x, q, m, radius=R):
    """Force on i from j of Fourier-Bessel mode m alone, [i, j, 3] (scipy's K0, K1; heights clamped
    at the radius as full_reference does), and the in-plane distances s = r/L."""
    y = np.clip(x[:, 1], radius, L - radius) / L
    d = x[:, None, :] - x[None, :, :]
    s = np.hypot(d[..., 0], d[..., 2]) / L
    with np.errstate(divide="ignore", invalid="ignore"):
        k0, k1 = special.k0(m * np.pi * s), special.k1(m * np.pi * s)
        sa, ca, sb = np.sin(m * np.pi * y)[:, None], np.cos(m * np.pi * y)[:, None], np.sin(m * np.pi * y)[None, :]
        c = -plate_ref.K * q[:, None] * q[None, :] / L ** 2
        fr = c * 4 * m * np.pi * sa * sb * (-k1)
        fp = np.stack([fr * d[..., 0] / (s * L), c * 4 * m * np.pi * ca * sb * k0, fr * d[..., 2] / (s * L)], axis=-1)
    fp[~np.isfinite(fp)] = 0.0
    return fp, s


def mode_seff(m, s):
    """ConvergedParams::mode_seff: m times the lower edge of s's term-count bin minus ln(m)/pi."""
    return m * (0.65 + np.floor((s - 0.65) * 64) / 64) - np.log(m) / np.pi


@pytest.mark.parametrize("target", [1e-5, 1e-6])
def test_modes_rms_meets_its_target(tmp_path, dense_strip, target):
    """`cutoff rms E modes rms`: the Fourier-Bessel modes m >= 2 of a pair are summed only where
    their effective distance m s - ln(m)/pi is below the cutoff measured in the same calibration (from
    s = 0.65 on, where the Fourier-Bessel series takes over from the images with modes rms); the
    RMS force error stays within E of the mean force against the independent reference with every
    pair.  The check can fail: the modes the same rule with a cut 0.7 times as long would drop
    (reference forces of each mode alone) miss the target.  The same forces and cutoff on 2 ranks."""
    atoms, x, ref, fp = dense_strip
    fix = (f"fix el all electro/plates axis y lo 0 hi {L!r} method converged tol 1e-6 cutoff rms {target} "
           "modes rms")
    script = scene(atoms, fix, extra="run 0", zmax=13 * L)
    out = run(script, tmp_path / "np1")
    assert out.returncode == 0, out.stdout[-3000:]
    rc, ncal = calibrated_cutoff(out)
    assert ncal == 1 and "mode m >= 2 of a pair summed where" in out.stdout
    f = forces(out)
    mean = np.linalg.norm(ref, axis=1).mean()
    err = np.sqrt(np.mean(np.linalg.norm(f - ref, axis=1) ** 2))
    assert err <= target * mean, err / mean
    q = np.array([a[3] for a in atoms])
    short = np.zeros((len(q), 3))
    for m in range(2, 9):
        fm, s = mode_pair_forces(x, q, m)
        drop = (s >= 0.65) & (s * L < rc) & (mode_seff(m, s) >= 0.7 * rc / L)   # kModesSwitch 0.65
        short += (fm * drop[:, :, None]).sum(axis=1)
    assert np.sqrt(np.mean(np.sum(short ** 2, axis=1))) > target * mean
    two = run(script.replace("create_box", "processors 1 2 1\ncreate_box"), tmp_path / "np2", nprocs=2)
    assert two.returncode == 0, two.stdout[-3000:]
    assert calibrated_cutoff(two) == (rc, 1)
    assert np.abs(forces(two) - f).max() <= 1e-12 * np.abs(f).max()


def test_cutoff_rms_follows_late_charges(tmp_path):
    """No charged particle at the start: the cutoff is measured at the first evaluation with charged
    ones (15 inserted by fix duct/inlet at step 5), and the forces then meet the target against the
    independent reference."""
    target = 1e-3
    fix = f"fix el all electro/plates axis y lo 0 hi {L!r} method converged cutoff rms {target}"
    script, _ = inlet_scene(fix, 15, x0=-0.5 * L, x1=0.5 * L, slab=6 * L)
    out = run(script, tmp_path)
    assert out.returncode == 0, out.stdout[-3000:]
    assert "calibrated at step 5 on 15 charged particles" in out.stdout
    x, f = inserted(out)
    q = np.where(np.arange(len(x)) == 0, 0.0, Q)          # id 1 is the neutral one
    ref, _ = full_reference(x, q)
    err = np.linalg.norm(f - ref, axis=1)[1:]
    assert np.sqrt(np.mean(err ** 2)) <= target * np.linalg.norm(ref, axis=1)[1:].mean()
    assert np.all(f[0] == 0.0)                            # uncharged: no force


def calibrated_cutoffs(out):
    """The cutoffs (m) of every 'cutoff rms' calibration printed, in order."""
    return [float(l.split("cutoff ")[2].split(" m")[0]) for l in out.stdout.splitlines() if "calibrated at step" in l]


def tail_rms(fp, x, rc):
    """RMS over the particles of the force of their pairs at in-plane distance >= rc."""
    s = np.hypot(x[:, None, 0] - x[None, :, 0], x[:, None, 2] - x[None, :, 2])
    return np.sqrt(np.mean(np.sum((fp * (s >= rc)[:, :, None]).sum(axis=1) ** 2, axis=1)))


@pytest.mark.parametrize("move", ["to the mid-plane", "compacts"])
def test_cutoff_rms_follows_a_rearranging_cloud(tmp_path, move):
    """`cutoff rms E` measured on a cloud that then rearranges at constant number and charge (moves
    from next to the plates to the mid-plane, or compacts 3 times along the duct): the change of the
    charged particles' height or in-plane spread measures the cutoff again, and the forces of the new
    arrangement meet the target against the independent reference.  The check can fail: from the
    plates to the mid-plane the first arrangement's cutoff (0.62 L) misses the target 64 times on
    the second one (the new cutoff 1.78 L); the compacted cloud needs the cutoff of the spread one."""
    target = 1e-3
    rng = np.random.default_rng(7)
    n, pts = 100, []
    while len(pts) < n:               # in-plane 2.5 R apart: no overlap at any heights
        p = rng.uniform([-L / 2 + R, 0.0], [L / 2 - R, 4 * L])
        if all(np.sum((p - o) ** 2) >= (2.5 * R) ** 2 for o in pts):
            pts.append(p)
    pts = np.array(pts)
    q = Q * rng.uniform(0.2, 1.0, n) * rng.choice([-1, 1], n, p=[0.2, 0.8])
    y = rng.uniform(0.4 * L, 0.6 * L, n)
    a = np.column_stack([pts[:, 0], y, pts[:, 1], q])
    b = a.copy()
    if move == "to the mid-plane":    # from next to the plates (large self forces) to the mid band
        a[:, 1] = np.where(rng.choice([0, 1], n), L - R * rng.uniform(1.0, 1.5, n), R * rng.uniform(1.0, 1.5, n))
    else:                             # from 3 times as far apart along the duct
        a[:, 2] *= 3.0
    lines = "".join(f"set atom {n} x {p[0]!r} y {p[1]!r} z {p[2]!r}\n" for n, p in enumerate(b, 1))
    fix = f"fix el all electro/plates axis y lo 0 hi {L!r} method converged tol 1e-6 cutoff rms {target}"
    out = run(scene([tuple(p) for p in a], fix, extra="run 0\n" + lines, zmax=16 * L), tmp_path)
    assert out.returncode == 0, out.stdout[-3000:]
    cuts = calibrated_cutoffs(out)
    assert len(cuts) == 2, out.stdout[-3000:]
    x, q = b[:, :3], b[:, 3]
    ref, fp = full_reference(x, q)
    mean = np.linalg.norm(ref, axis=1).mean()
    err = np.linalg.norm(forces(out) - ref, axis=1)
    assert np.sqrt(np.mean(err ** 2)) <= target * mean, (np.sqrt(np.mean(err ** 2)) / mean, cuts)
    if move == "to the mid-plane":    # the compacted cloud happens to need the same cutoff (measured)
        assert tail_rms(fp, x, cuts[0]) > target * mean, (tail_rms(fp, x, cuts[0]) / mean, cuts)


@pytest.mark.parametrize("bad, expect", [
    ("method paper cutoff rms 1e-3", ["cutoff rms", "'0.001'", "method paper"]),
    ("method converged tol 1e-2 cutoff rms 1e-3", ["cutoff rms", "'0.001'", "tol", "'0.01'"]),
    ("method converged cutoff rms 0", ["cutoff rms", "'0'"]),
    ("method converged cutoff rms 1e-3x", ["cutoff rms", "'1e-3x'"]),
    ("method converged cutoff rms 1e-3 modes all", ["modes", "'all'"]),
    ("method converged modes rms", ["modes", "'rms'", "cutoff rms"]),
    ("method paper modes tol", ["modes", "'tol'", "method paper"]),
])
def test_cutoff_rms_bad_input(tmp_path, bad, expect):
    check_bad_input(tmp_path, bad, expect)


def check_bad_input(tmp_path, bad, expect):
    """The fix with the arguments `bad` stops with an error line naming the command and `expect`."""
    atoms = [(0.0, 0.4 * L, 0.0, Q), (0.5 * L, 0.6 * L, 0.0, -Q)]
    out = run(scene(atoms, f"fix el all electro/plates axis y lo 0 hi {L!r} {bad}"), tmp_path)
    assert out.returncode != 0 or "ERROR" in out.stdout
    line = next(l for l in out.stdout.splitlines() if "ERROR" in l)
    for e in ["fix el electro/plates"] + expect:
        assert e in line, (e, line)


def incremental_scene(fix, extra="", steps=10, procs=""):
    """80 charged or neutral particles between the plates, x periodic (pairs across x = +-5 L), 
    charges changed during the run by fix adapt (pre_force, before the fix sees them): a charged
    particle every 2 steps, a neutral one charged at step 3, two neighbours at a plate at once at
    step 4, one discharged at step 5, a neutral one beside the periodic boundary charged at step 6."""
    rng = np.random.default_rng(14)
    atoms = []
    while len(atoms) < 80:
        x, y, z = rng.uniform(-5 * L, 5 * L), rng.uniform(R, L - R), rng.uniform(0, 6 * L)
        if all((x - a[0]) ** 2 + (y - a[1]) ** 2 + (z - a[2]) ** 2 > (2.2 * R) ** 2 for a in atoms):
            atoms.append((x, y, z, 0.0 if len(atoms) < 10 else Q * rng.uniform(-1, 1)))
    atoms[1] = (5 * L - 0.2 * R, 0.5 * L, 3 * L, 0.0)           # beside the periodic boundary
    atoms[2] = (-5 * L + 0.3 * L, 0.4 * L, 3.1 * L, Q)          # its partner across it
    atoms[11] = (0.1 * L, 1.05 * R, 2 * L, Q)                   # two neighbours at the lower plate
    atoms[12] = (0.1 * L + 2.1 * R, 1.1 * R, 2 * L, -Q)
    adapt = """group ga id 11
group gb id 1
group gc id 12 13
group gd id 14
group ge id 2
variable qa equal {Q}*(0.5+0.1*floor(step/2))
variable qb equal (step>=3)*0.7*{Q}
variable qc equal {Q}*(1-1.3*(step>=4))
variable qd equal {Q}*0.9*(step<5)
variable qe equal (step>=6)*(-0.8)*{Q}
fix ada ga adapt 1 atom charge v_qa reset no
fix adb gb adapt 1 atom charge v_qb reset no
fix adc gc adapt 1 atom charge v_qc reset no
fix add gd adapt 1 atom charge v_qd reset no
fix ade ge adapt 1 atom charge v_qe reset no
""".format(Q=repr(Q))
    s = scene(atoms, adapt + fix, steps=steps, extra=extra, bnd="p f f", zmax=7 * L)
    return s.replace("create_box", procs + "\ncreate_box") if procs else s


def incremental_counts(out):
    """(evaluations, incremental updates, changed charges) the fix printed at the end of its run."""
    m = re.search(r"in (\d+) evaluations.*? and (\d+) incremental updates for (\d+) changed charges", out.stdout)
    return tuple(int(v) for v in m.groups())


@pytest.mark.parametrize("nprocs,cut", [(1, ""), (2, ""), (1, " cutoff rms 3e-3")])
def test_refresh_incremental_is_a_full_evaluation(tmp_path, nprocs, cut):
    """refresh incremental (every 100, the particles at rest): at every step the held forces equal
    a full evaluation with the changed charges (refresh charge) to round-off - a charge changed
    twice, neutral ones charged, one discharged, two neighbours at a plate (image terms) at once, a
    pair across the periodic boundary and, on 2 ranks, across the cut - with a single evaluation.
    cutoff rms: the held terms of the calibrating evaluation have the cutoff of tol, so the first
    change is a full evaluation (with the measured cutoff), the later ones incremental."""
    fix = f"fix el all electro/plates axis y lo 0 hi {L!r} method converged tol 1e-3{cut} every 100 refresh "
    inc = check_incremental_equals_full(tmp_path, fix, nprocs)
    # charge changes at steps 2, 3, 4 (3 charges), 5, 6 (2), 8, 10: 10 changed charges in 7 updates
    assert incremental_counts(inc) == ((2, 6, 9) if cut else (1, 7, 10)), inc.stdout[-1500:]


def check_incremental_equals_full(tmp_path, fix, nprocs):
    """The runs of incremental_scene with `fix` + "charge" and `fix` + "incremental" (on nprocs
    ranks): the same forces at every step to 1e-12 of the largest, and the charges' changes show
    in them. Returns the incremental run."""
    from harness import electro_snapshots
    full = run(incremental_scene(fix + "charge"), tmp_path / "full")
    inc = run(incremental_scene(fix + "incremental", procs="processors 2 1 1" if nprocs == 2 else ""),
              tmp_path / "inc", nprocs=nprocs)
    assert full.returncode == 0 and inc.returncode == 0, inc.stdout[-3000:]
    a, b = electro_snapshots(tmp_path / "full/dump.el"), electro_snapshots(tmp_path / "inc/dump.el")
    assert sorted(a) == sorted(b) == list(range(11))
    for s in a:
        fa, fb = a[s][1][:, 3:], b[s][1][:, 3:]
        assert np.abs(fa - fb).max() <= 1e-12 * np.abs(fa).max(), (s, np.abs(fa - fb).max() / np.abs(fa).max())
    # the changes are in the forces (not a test of zeros): the neutral particles 1 and 2 charged at
    # steps 3 and 6 feel a force from then on
    for s, n in ((3, 0), (6, 1)):
        assert np.all(b[s - 1][1][n, 3:] == 0) and np.abs(b[s][1][n, 3:]).max() > 1e-12, (s, b[s][1][n])
    return inc


def test_refresh_incremental_survives_a_restart(tmp_path):
    """every 10, moving particles, charges changed between evaluations: a restart at step 15 (after
    the change at step 14, the held terms at the positions of steps 10 and 14) continues as the run
    that went through (the held positions are in the restart file)."""
    check_incremental_restart(tmp_path, f"fix el all electro/plates axis y lo 0 hi {L!r} method converged tol 1e-3 "
                                        "every 10 refresh incremental")


def check_incremental_restart(tmp_path, fix):
    """incremental_scene with `fix` (every 10, refresh incremental), moving particles: 30 steps in
    one run equal 15 + 15 through a restart file to 1e-12 (positions and forces of every step)."""
    extra = "velocity all set 0.5 0.2 0.3 sum yes\nfix integr all nve/sphere\n"
    through = run(incremental_scene(fix, extra, steps=30), tmp_path / "through")
    first = incremental_scene(fix, extra, steps=15) + "write_restart r.15\n"
    head = first[:first.index("create_atoms")].split("region reg")[0].replace("boundary p f f\n", "")
    head = head.replace("atom_style hybrid granular charge\n", "")
    adapt = first[first.index("group ga"):first.index("\n" + fix.split("\n")[0]) + 1]
    run(first, tmp_path / "split")
    cont = run(head + "read_restart r.15\nneighbor 1e-5 nsq\n" + materials([3e9, 69e9], [0.35, 0.35], e=1.0, mu=0.0)
               + "pair_style gran model hertz tangential no_history\npair_coeff * *\ntimestep 1e-8\n"
               + adapt + fix + "\nfix integr all nve/sphere\n" + ELECTRO_DUMP + "run 15\n", tmp_path / "split")
    assert through.returncode == 0 and cont.returncode == 0, cont.stdout[-3000:]
    from harness import electro_snapshots
    a, b = electro_snapshots(tmp_path / "through/dump.el"), electro_snapshots(tmp_path / "split/dump.el")
    assert sorted(b) == list(range(15, 31))
    for s in b:
        assert np.array_equal(a[s][0], b[s][0])
        xa, xb, fa, fb = a[s][1][:, :3], b[s][1][:, :3], a[s][1][:, 3:], b[s][1][:, 3:]
        assert np.abs(xa - xb).max() <= 1e-12 * np.abs(xa).max(), s
        assert np.abs(fa - fb).max() <= 1e-12 * np.abs(fa).max(), (s, np.abs(fa - fb).max() / np.abs(fa).max())
    # the run read from the restart file evaluated only at its scheduled steps (20, 30)
    assert incremental_counts(cont)[0] == 2, cont.stdout[-1500:]


def periodic_reference(x, q, period, radius=R):
    """Every pair and its images along a periodic z (period `period`, images up to 3 periods away:
    beyond, K0 is below e^-(3 pi period / L)) plus the self term from plate_ref."""
    n = len(q)
    y = np.clip(x[:, 1], radius, L - radius)
    f = np.zeros((n, 3))
    for i in range(n):
        for j in range(n):
            for m in range(-3, 4):
                if (i != j or m != 0) and q[i] != 0 and q[j] != 0:
                    f[i] += plate_ref.pair_force(q[i], q[j], (x[i, 0] - x[j, 0], x[i, 2] - x[j, 2] + m * period),
                                                 y[i], y[j], L)
    f[:, 1] += [plate_ref.self_force(qi, yi, L) if qi else 0.0 for qi, yi in zip(q, y)]
    return f


@pytest.mark.parametrize("meshtol", [1e-3, 1e-4])
def test_farfield_mesh_meets_its_target(tmp_path, dense_strip, meshtol):
    """`farfield mesh`: the pairs within `near` (0.5 L) summed directly, the far parts of the
    Fourier-Bessel modes on an in-plane grid (electro/plate_mesh.h): against the independent
    reference with every pair the RMS force error is within meshtol of the mean force, while the
    direct part alone misses it by far (the check can fail); the same forces on 2 ranks cut along
    the duct, along the plates' normal and across the duct."""
    atoms, x, ref, fp = dense_strip
    fix = (f"fix el all electro/plates axis y lo 0 hi {L!r} method converged tol {meshtol} farfield mesh")
    script = scene(atoms, fix, zmax=13 * L)
    out = run(script, tmp_path / "np1")
    assert out.returncode == 0, out.stdout[-3000:]
    assert "farfield mesh: pairs within 0.001 m = 0.5 L summed directly" in out.stdout
    f = forces(out)
    mean = np.linalg.norm(ref, axis=1).mean()
    err = np.sqrt(np.mean(np.sum((f - ref) ** 2, axis=1))) / mean
    assert err <= meshtol, err
    s = np.hypot(x[:, None, 0] - x[None, :, 0], x[:, None, 2] - x[None, :, 2])
    far = (fp * (s >= 0.5 * L)[:, :, None]).sum(axis=1)
    assert np.sqrt(np.mean(np.sum(far ** 2, axis=1))) > 30 * meshtol * mean
    for procs in ("1 1 2", "1 2 1", "2 1 1"):
        two = run(script.replace("create_box", f"processors {procs}\ncreate_box"), tmp_path / procs.replace(" ", ""),
                  nprocs=2)
        assert two.returncode == 0, two.stdout[-3000:]
        assert np.abs(forces(two) - f).max() <= 1e-12 * np.abs(f).max()


def test_farfield_mesh_periodic_duct(tmp_path):
    """A duct periodic along z, 4 L long: the mesh's grid is the period (the kernel summed over its
    images); the forces against every pair and its images (independent reference) within meshtol,
    the same on 2 ranks cut along z."""
    rng = np.random.default_rng(33)
    period = 4 * L
    atoms = strip(70, rng, period)
    x, q = np.array([a[:3] for a in atoms]), np.array([a[3] for a in atoms])
    ref = periodic_reference(x, q, period)
    fix = f"fix el all electro/plates axis y lo 0 hi {L!r} method converged tol 1e-3 farfield mesh"
    script = scene(atoms, fix, bnd="f f p", zmax=period).replace(f"{-5 * L!r} {period!r} units box",
                                                                   f"0.0 {period!r} units box")
    out = run(script, tmp_path / "np1")
    assert out.returncode == 0, out.stdout[-3000:]
    f = forces(out)
    mean = np.linalg.norm(ref, axis=1).mean()
    err = np.sqrt(np.mean(np.sum((f - ref) ** 2, axis=1))) / mean
    assert err <= 1e-3, err
    two = run(script.replace("create_box", "processors 1 1 2\ncreate_box"), tmp_path / "np2", nprocs=2)
    assert two.returncode == 0, two.stdout[-3000:]
    assert np.abs(forces(two) - f).max() <= 1e-12 * np.abs(f).max()


@pytest.mark.parametrize("bad, expect", [
    ("method paper farfield mesh", ["farfield", "'mesh'", "method paper"]),
    ("method converged farfield mesh cutoff rms 1e-3", ["cutoff", "'rms'", "farfield mesh"]),
    ("method converged near 1e-3", ["near", "'0.001'", "farfield mesh"]),
    ("method converged farfield meshes", ["farfield", "'meshes'"]),
    ("method converged farfield mesh meshtol 0", ["meshtol", "'0'"]),
    ("method converged farfield mesh near -1", ["near", "'-1'"]),
    ("method converged farfield mesh refresh incremental", ["refresh", "'incremental'", "farfield mesh"]),
])
def test_farfield_mesh_bad_input(tmp_path, bad, expect):
    check_bad_input(tmp_path, bad, expect)
