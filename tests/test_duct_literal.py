"""The duct scene's paper-literal numerics (inputs/duct/literal.sets, docs/duct-scene.md
"Paper-literal numerics"): each switch reaches the LIGGGHTS run of inputs/duct/in.duct and does
what the paper prints, checked against independent references.

The real in.duct runs DEM-only (coupled 0) with the scene file's values for one coupling
interval; then its particles are replaced by probes:
- contact: an impact on a wall at 1 and 10 m/s, resolved (dt 1e-9): a linear spring-dashpot of
  k = 1e4 N/m lasts pi / sqrt(k/m - gamma^2/4) at every speed and returns e = 0.85 (the closed
  forms), which Hertz does not (its contact shortens with speed);
- mirror: two charges near the upper plate; the force equals Eq. 17 as printed (an independent
  quadrature of the image sum and the residual integrals, below), far from the converged
  Fourier-Bessel reference, while the mirrored evaluation agrees with that reference; near the
  lower plate the two agree;
- axial: a pair with small axial and large transverse separation: the in-plane reading puts it
  in the far field (or beyond z_c), the axial one in the image sum (or the far field);
- every: the fix's update interval is 1 (and the run's time step the paper's 1e-7 s).
A few seconds of CPU."""
import math
import sys

import numpy as np
import pytest
from scipy import integrate

import plate_ref
from harness import ELECTRO_DUMP, ROOT, electro_forces, run

sys.path.insert(0, str(ROOT / "cfd-coupler"))
from tribocoupler import scene as scenes  # noqa: E402

SCENE = ROOT / "inputs/duct/scene.toml"
IN_DUCT = ROOT / "inputs/duct/in.duct"
L = 2e-3                 # plate gap (the scene's mesh), m
Y0 = -1e-3               # lower plate
R = 30e-6
Q = 3.05e-13
KC = 1.0 / (4 * math.pi * 8.8541878128e-12)


def literal_sets(switches="all"):
    """The --set overrides of the literal switches (inputs/duct/literal.sets)."""
    out = []
    for line in (ROOT / "inputs/duct/literal.sets").read_text().splitlines():
        if line.strip() and not line.startswith("#"):
            name, kv = line.split(None, 1)
            if switches == "all" or name in switches:
                out.append(kv.strip())
    return out


def duct_run(tmp_path, sets, probe, name):
    """in.duct DEM-only for one coupling interval with the scene's values (+ sets), then probe."""
    s = scenes.load(SCENE, sets=[*sets, "run.end_time=1.5e-5", "coupled=0", "every=100000"])
    args = []
    for k, v in scenes.liggghts_vars(s):
        args += ["-var", k, v]
    script = (f"include {IN_DUCT}\nundump d\nthermo_style custom step\nunfix ins\nunfix tc\nunfix grav\n"
              "delete_atoms group all\n" + probe)
    r = run(script, tmp_path / name, args=args)
    assert r.returncode == 0, r.stdout[-3000:]
    return r, s


# ------------------------------------------------------------------ contact
def impact(tmp_path, sets, v, name):
    """(restitution, contact duration in s) of a head-on wall impact at v, dt 1e-9."""
    dt = 1e-9
    gap = 1e-7
    steps = int((gap + 3e-6) / v / dt) + 1500
    probe = f"""create_atoms 1 single 0 {Y0 + R + gap!r} 0.01
set atom * diameter {2 * R!r} density 1050
velocity all set 0 0 0
set atom 1 vy {-v!r}
timestep {dt!r}
variable vy equal vy[1]
thermo_style custom step v_vy
thermo_modify format float %.17g
thermo 1
run {steps}
"""
    r, _ = duct_run(tmp_path, sets, probe, name)
    vy = np.array([row["vy"] for row in r.thermo()[-steps - 1:]])
    changed = np.nonzero(np.abs(np.diff(vy)) > 1e-12 * v)[0]
    return vy[-1] / v, (changed[-1] - changed[0]) * dt


def test_contact_switch_is_the_papers_linear_spring(tmp_path):
    m = 1050 * math.pi / 6 * (2 * R) ** 3
    k, e = 1e4, 0.85
    gamma = -2 * math.log(e) / math.sqrt(math.pi ** 2 + math.log(e) ** 2) * math.sqrt(k / m)
    t_closed = math.pi / math.sqrt(k / m - gamma ** 2 / 4)     # 3.43e-7 s
    sets = [x for x in literal_sets(["contact"]) if not x.startswith("dem.dt")]
    for v in (1.0, 10.0):
        e_lit, t_lit = impact(tmp_path, sets, v, f"hooke{v}")
        assert e_lit == pytest.approx(e, rel=2e-3), (v, e_lit)
        assert t_lit == pytest.approx(t_closed, rel=1e-2), (v, t_lit, t_closed)
    # Hertz (the scene's default): the same e, but a contact that shortens with speed
    t1 = impact(tmp_path, [], 1.0, "hertz1")[1]
    t10 = impact(tmp_path, [], 10.0, "hertz10")[1]
    assert t1 / t10 == pytest.approx(10 ** 0.2, rel=0.02)


# ------------------------------------------------------------------ electrostatics
def k_printed(s, a, b, self=False, N=2):
    """Eq. 17 as printed (README restatement), dimensionless L K: the image pairs n = -N..N of
    A- and A+ (y from the lower plate: A+ distances a + b + 2n), the n = 0 direct term left out
    for the self term, plus xi = (I(N) + I(N+1)) / 2, I(M) the integral of the same terms from
    M to infinity (numerical quadrature, not the closed form of the code)."""
    u, v = a - b, a + b

    def t(n):
        am = 1 / math.hypot(s, u + 2 * n) + 1 / math.hypot(s, u - 2 * n)
        ap = 1 / math.hypot(s, v + 2 * n) + 1 / math.hypot(s, v - 2 * n)
        return am - ap
    k = sum(1 / math.hypot(s, u + 2 * n) for n in range(-N, N + 1) if not (self and n == 0))
    k -= sum(1 / math.hypot(s, v + 2 * n) for n in range(-N, N + 1))
    xi = [integrate.quad(t, M, np.inf, epsabs=1e-14, epsrel=1e-13, limit=200)[0] for M in (N, N + 1)]
    return k + 0.5 * (xi[0] + xi[1])


def printed_force(p, q, N=2):
    """Force on each of the particles p = (x, y, z, charge) from the printed Eq. 17 with N image
    pairs (pair + own images), y measured in the duct: central differences of k_printed."""
    h = 1e-6
    out = []
    for (xi, yi, zi, qi), (xj, yj, zj, qj) in ((p, q), (q, p)):
        a, b = (yi - Y0) / L, (yj - Y0) / L
        d = np.array([xi - xj, zi - zj])
        s = math.hypot(*d) / L
        dks = (k_printed(s + h, a, b, N=N) - k_printed(s - h, a, b, N=N)) / (2 * h)
        dka = (k_printed(s, a + h, b, N=N) - k_printed(s, a - h, b, N=N)) / (2 * h)
        dself = (k_printed(0, a + h, a, True, N) - k_printed(0, a - h, a, True, N)) / (2 * h)
        c = -KC * qi * qj / L ** 2
        e = d / (s * L)
        out.append([c * dks * e[0], c * dka - KC * qi * qi / L ** 2 * dself, c * dks * e[1]])
    return np.array(out)


def exact_force(p, q):
    out = []
    for (xi, yi, zi, qi), (xj, yj, zj, qj) in ((p, q), (q, p)):
        f = plate_ref.pair_force(qi, qj, (xi - xj, zi - zj), yi - Y0, yj - Y0, L)
        f[1] += plate_ref.self_force(qi, yi - Y0, L)
        out.append(f)
    return np.array(out)


def farfield_force(p, q):
    """The far-field form sqrt(8 / (s)) sin(pi a) sin(pi b) exp(-pi s) (README Eq. 17), closed form,
    plus the particles' own images from the printed sum."""
    out = []
    for (xi, yi, zi, qi), (xj, yj, zj, qj) in ((p, q), (q, p)):
        a, b = (yi - Y0) / L, (yj - Y0) / L
        d = np.array([xi - xj, zi - zj])
        s = math.hypot(*d) / L
        k = math.sqrt(8 / s) * math.sin(math.pi * a) * math.sin(math.pi * b) * math.exp(-math.pi * s)
        dks = -k * (0.5 / s + math.pi)
        dka = math.sqrt(8 / s) * math.pi * math.cos(math.pi * a) * math.sin(math.pi * b) * math.exp(-math.pi * s)
        h = 1e-6
        dself = (k_printed(0, a + h, a, True) - k_printed(0, a - h, a, True)) / (2 * h)
        c = -KC * qi * qj / L ** 2
        e = d / (s * L)
        out.append([c * dks * e[0], c * dka - KC * qi * qi / L ** 2 * dself, c * dks * e[1]])
    return np.array(out)


def plate_forces(tmp_path, sets, p, q, name):
    probe = ""
    for n, (x, y, z, c) in enumerate((p, q), 1):
        probe += f"create_atoms 1 single {x!r} {y!r} {z!r}\nset atom {n} diameter {2 * R!r} density 1050 charge {c!r}\n"
    probe += "velocity all set 0 0 0\n" + ELECTRO_DUMP + "run 0\n"
    r, s = duct_run(tmp_path, sets, probe, name)
    return electro_forces(r), r


def scale(p, q):
    return KC * Q * Q / (math.hypot(p[0] - q[0], p[2] - q[2]) ** 2 + (p[1] - q[1]) ** 2)


def mirrored(p):
    return (p[0], 2 * Y0 + L - p[1], p[2], p[3])


def test_mirror_switch_is_the_printed_truncation(tmp_path):
    # near the upper plate (y/L = 0.95 both, in-plane 1.21 L): a + b > 1, where the printed
    # truncation keeps one far image too many on one side
    p, q = (-0.3 * L, Y0 + 0.95 * L, 0.01, Q), (0.3 * L, Y0 + 0.95 * L, 0.01 + 1.05 * L, 0.7 * Q)
    f_lit, _ = plate_forces(tmp_path, literal_sets(["mirror"]), p, q, "upper_lit")
    f_mir, _ = plate_forces(tmp_path, [], p, q, "upper_mir")
    ref_lit = printed_force(p, q)                                   # Eq. 17 as printed
    ref_mir = printed_force(mirrored(p), mirrored(q)) * [1, -1, 1]  # the same, mirrored
    ref_ex = exact_force(p, q)                                      # Fourier-Bessel, trigamma
    own = printed_self(p, q)
    tol = 1e-6 * np.max(np.abs(ref_lit))
    # each evaluation is what its reading says
    assert np.max(np.abs(f_lit - ref_lit)) < tol, (f_lit, ref_lit)
    assert np.max(np.abs(f_mir - ref_mir)) < tol, (f_mir, ref_mir)
    # they differ by the amount the references say: the printed truncation's pair force is far
    # from the converged one, the mirrored evaluation's close to it
    pair_lit, pair_mir = ref_lit - own, ref_mir - printed_self(mirrored(p), mirrored(q)) * [1, -1, 1]
    pair_ex = ref_ex - exact_self(p, q)
    big = np.max(np.abs(pair_ex))
    err_lit = np.max(np.abs(pair_lit - pair_ex)) / big
    err_mir = np.max(np.abs(pair_mir - pair_ex)) / big
    print(f"upper plate: pair force error of the printed truncation {100 * err_lit:.1f} %, "
          f"of the mirrored one {100 * err_mir:.2f} %")
    assert err_lit > 0.3 and err_mir < 0.03, (err_lit, err_mir)
    assert np.max(np.abs((f_lit - f_mir) - (ref_lit - ref_mir))) < tol
    # near the lower plate (the mirror image of the above) the two readings agree
    pl, ql = mirrored(p), mirrored(q)
    g_lit, _ = plate_forces(tmp_path, literal_sets(["mirror"]), pl, ql, "lower_lit")
    g_mir, _ = plate_forces(tmp_path, [], pl, ql, "lower_mir")
    assert np.max(np.abs(g_lit - g_mir)) <= 1e-12 * np.max(np.abs(g_mir))
    assert np.max(np.abs(g_mir * [1, -1, 1] - f_mir)) < 1e-9 * np.max(np.abs(g_mir))


def exact_self(p, q):
    return np.array([[0.0, plate_ref.self_force(c, y - Y0, L), 0.0] for (x, y, z, c) in (p, q)])


def test_axial_switch_applies_zff_and_zc_to_the_axial_distance(tmp_path):
    a, b = 0.3, 0.45    # a + b < 1: the mirror switch plays no part
    # axial 1.3 L, transverse 0.9 L: in-plane 1.58 L > z_ff = 1.5 L
    p, q = (-0.45 * L, Y0 + a * L, 0.01, Q), (0.45 * L, Y0 + b * L, 0.01 + 1.3 * L, Q)
    f_in, _ = plate_forces(tmp_path, [], p, q, "near_inplane")
    f_ax, _ = plate_forces(tmp_path, literal_sets(["axial"]), p, q, "near_axial")
    own = printed_self(p, q)
    ff, near = farfield_force(p, q) - own, printed_force(p, q) - own   # pair forces
    big = np.max(np.abs(near))
    assert np.max(np.abs(f_in - own - ff)) < 1e-5 * big         # far-field form
    assert np.max(np.abs(f_ax - own - near)) < 1e-5 * big       # image sum
    print(f"axial 1.3 L, in-plane 1.58 L: far-field and image-sum pair forces differ by "
          f"{100 * np.max(np.abs(ff - near)) / big:.2f} %")
    assert np.max(np.abs(ff - near)) > 1e-3 * big
    # axial 2.9 L, transverse 0.9 L: in-plane 3.04 L > z_c = 3 L
    q2 = (q[0], q[1], 0.01 + 2.9 * L, Q)
    f_in, _ = plate_forces(tmp_path, [], p, q2, "far_inplane")
    f_ax, _ = plate_forces(tmp_path, literal_sets(["axial"]), p, q2, "far_axial")
    own = printed_self(p, q2)
    pair = farfield_force(p, q2) - own
    big = np.max(np.abs(pair))
    assert np.max(np.abs(f_in - own)) < 1e-4 * big           # beyond z_c: only the own images
    assert np.max(np.abs(f_ax - own - pair)) < 1e-4 * big    # within z_c along the axis: far field


def printed_self(p, q):
    out = []
    h = 1e-6
    for (xi, yi, zi, qi) in (p, q):
        a = (yi - Y0) / L
        dself = (k_printed(0, a + h, a, True) - k_printed(0, a - h, a, True)) / (2 * h)
        out.append([0.0, -KC * qi * qi / L ** 2 * dself, 0.0])
    return np.array(out)


def evaluations(tmp_path, sets, name, steps=20):
    probe = ""
    for n, (x, y, z) in enumerate(((0.0, -2e-4, 0.01), (1e-4, 3e-4, 0.0105)), 1):
        probe += f"create_atoms 1 single {x!r} {y!r} {z!r}\nset atom {n} diameter {2 * R!r} density 1050 charge {Q!r}\n"
    probe += f"velocity all set 0 0 0\nthermo_style custom step dt f_el[1]\nthermo 1\nrun {steps}\n"
    r, s = duct_run(tmp_path, sets, probe, name)
    last = r.thermo()[-1]          # f_el[1]: the fix's evaluations in this run
    return int(last["el[1]"]), last["Dt"], s


def test_every_switch_and_the_papers_step_reach_the_run(tmp_path):
    """electrostatics.every = 1 and dem.dt = 1e-7 s reach the fix and the run (literal applied
    after another every); the preflight refuses that step (run.sh literal passes --force)."""
    n_lit, dt, s = evaluations(tmp_path, ["electrostatics.every=10"] + literal_sets(), "literal")
    n_10, _, _ = evaluations(tmp_path, ["electrostatics.every=10"], "every10")
    assert dt == 1e-7 and s["electrostatics"]["every"] == 1
    assert n_lit == 21 and n_10 == 3, (n_lit, n_10)   # setup + every step; setup + steps 10, 20
    from tribocoupler import preflight
    assert any(row.verdict == "refuse" for row in preflight.check(s))


def test_run_sh_rejects_an_unknown_switch(tmp_path):
    """run.sh literal LIST: an unknown switch stops the script before anything runs, naming it."""
    import subprocess
    p = subprocess.run([str(ROOT / "inputs/duct/run.sh"), str(tmp_path / "out"), "literal", "mirror,bogus"],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and "'literal'" in p.stderr and "mirror,bogus" in p.stderr, p.stderr
    assert not (tmp_path / "out" / "case").exists()
