"""fix tribo/condenser against the closed forms of the disperser paper
(Eqs. 13, 14, 20, 24-28), on real liggghts-tribo runs."""
import math
import re
from pathlib import Path

import pytest

from harness import EPS0, box_head, e_eq, hertz_area, materials, rel, run

GLASS = dict(E=70e9, nu=0.22, rho=2500.0, phi=5.32)
STEEL = dict(E=200e9, nu=0.27, phi=5.05)
ZS, XI, ZP = 130e-9, 2.0, 260e-9

HEAD = box_head("-{L} {L} -{L} {L} -{L} {L}", "{ntypes}", "{skin} bin")


def bounce_script(k_spec, v=10.0, R=50e-6, gap=10e-6, dmax=1e-6, impacts=20, area="hertz",
                  extra="", walls="primitive", motion="prescribed", workdir=None, fix=None,
                  diameter_cmd=None):
    """One sphere moved at constant speed between two plane walls (prescribed
    triangle-wave motion, so every impact has exactly the speed v)."""
    W = R + gap                      # wall position
    A = W - R + dmax                 # amplitude of the centre: overlap dmax at the turn
    T = 4 * A / v
    dt = 1e-9
    steps = int((impacts * T / 2 + T / 8) / dt)
    if walls == "primitive":
        wall_cmds = (f"fix w1 all wall/gran model hertz tangential history primitive type 2 xplane -{W}\n"
                     f"fix w2 all wall/gran model hertz tangential history primitive type 2 xplane {W}")
    else:
        for name, xw in (("w1", -W), ("w2", W)):
            write_plane_stl(Path(workdir) / f"{name}.stl", xw, 4 * R)
        wall_cmds = ("fix w1 all mesh/surface file w1.stl type 2\n"
                     "fix w2 all mesh/surface file w2.stl type 2\n"
                     "fix walls all wall/gran model hertz tangential history mesh n_meshes 2 meshes w1 w2")
    if motion == "prescribed":
        motion_cmds = f"""variable th equal 2*PI*elapsed*dt/{T}
variable dx equal {A}*2/PI*asin(sin(v_th))
variable vx equal {v}*cos(v_th)/abs(cos(v_th))
fix mv all move variable v_dx NULL NULL v_vx NULL NULL"""
    else:
        motion_cmds = f"velocity all set {v} 0 0\nfix integr all nve/sphere"
    return HEAD.format(L=4 * W, ntypes=2, skin=R / 5) + materials(
        [GLASS["E"], STEEL["E"]], [GLASS["nu"], STEEL["nu"]]) + f"""
pair_style gran model hertz tangential history
pair_coeff * *
timestep {dt}
{wall_cmds}
create_atoms 1 single 0.0 0.0 0.0
set atom 1 diameter {2 * R} density {GLASS['rho']} charge 0.0
{motion_cmds}
{fix or f"fix tc all tribo/condenser {k_spec} phi {GLASS['phi']} {STEEL['phi']} wall w1 phi {STEEL['phi']} wall w2 phi {STEEL['phi']} area {area} {extra}"}
compute qa all property/atom q
compute q1 all reduce sum c_qa
thermo_style custom step f_tc[1] f_tc[2] f_tc[3] f_tc[4] f_tc[5] c_q1
thermo_modify format float %.17g
thermo 20
run {steps}
"""


def write_plane_stl(path, x, half):
    """A square plane x = const of two triangles (ASCII STL)."""
    c = [(x, -half, -half), (x, half, -half), (x, half, half), (x, -half, half)]
    tris = [(c[0], c[1], c[2]), (c[0], c[2], c[3])]
    out = ["solid plane"]
    for t in tris:
        out.append("  facet normal 1 0 0\n    outer loop")
        out += [f"      vertex {p[0]:.17g} {p[1]:.17g} {p[2]:.17g}" for p in t]
        out.append("    endloop\n  endfacet")
    out.append("endsolid plane")
    Path(path).write_text("\n".join(out) + "\n")


def sequence(rows):
    """Charge after each impact: {n_pw: q}."""
    seq = {}
    for r in rows:
        seq[int(r["tc[2]"])] = r["q1"]
    return seq


def glass_steel_closed_form(k, v=10.0, R=50e-6):
    m = GLASS["rho"] * 4 / 3 * math.pi * R ** 3
    Eeq = e_eq(GLASS["E"], GLASS["nu"], STEEL["E"], STEEL["nu"])
    S = hertz_area(R, m, Eeq, v)
    dphi = GLASS["phi"] - STEEL["phi"]
    qeq = -4 * math.pi * EPS0 * R ** 2 * dphi / (XI * ZS)          # Eq. 24
    nc = 4 * math.pi * EPS0 * R ** 2 / (k * S * XI * ZS)             # Eq. 25
    return qeq, nc, S


def check_eq26(out, k, impacts=20, tol=1e-9):
    assert out.returncode == 0, out.stdout[-3000:]
    rows = out.thermo()
    seq = sequence(rows)
    qeq, nc, _ = glass_steel_closed_form(k)
    n_imp = max(seq)
    assert n_imp == impacts, f"expected exactly {impacts} wall impacts, counted {n_imp}"
    assert all(int(r["tc[1]"]) == 0 for r in rows)
    for n in range(1, n_imp + 1):
        expect = qeq * (1 - (1 - 1 / nc) ** n)                       # Eq. 26
        assert rel(seq[n], expect) < tol, (n, seq[n], expect)
    last = rows[-1]
    # particles + walls conserve charge
    assert abs(last["tc[3]"] + last["tc[4]"] + last["tc[5]"]) < 1e-12 * abs(qeq)
    return seq


@pytest.mark.parametrize("walls", ["primitive", "mesh"])
def test_repeated_impacts_follow_eq26(tmp_path, walls):
    k = 1.44e-3
    out = run(bounce_script(f"k {k}", walls=walls, workdir=tmp_path), tmp_path)
    check_eq26(out, k)


def test_k_from_eq28_and_first_impact(tmp_path):
    """Eq. 28 for glass on AISI 316 at 10 m/s, n_c = 7.5, xi = 2, z_s = 130 nm."""
    Eeq = e_eq(GLASS["E"], GLASS["nu"], STEEL["E"], STEEL["nu"])
    k28 = (1 / 7.5) * (4 * Eeq / (5 * GLASS["rho"] * math.pi)) ** 0.4 * 10.0 ** -0.8 \
        * 4 * EPS0 / (XI * ZS)
    assert round(k28, 5) == 1.44e-3          # the paper rounds it to 1.4e-3
    out = run(bounce_script("k derive nc 7.5 type 1 wall w1", impacts=1), tmp_path)
    assert out.returncode == 0, out.stdout[-3000:]
    k = float(re.search(r"k = (\S+) C m\^-2 V\^-1 \(Eq. 28\)", out.stdout).group(1))
    assert rel(k, k28) < 1e-9
    nc = float(re.search(r"n_c = (\S+) at 10 m/s", out.stdout).group(1))
    assert rel(nc, 7.5) < 1e-9
    # first impact of a neutral particle: dq / S_m = k (phi_i - phi_s) / e
    q1 = sequence(out.thermo())[1]
    _, _, S = glass_steel_closed_form(k28)
    assert rel(-q1 / S, k28 * (GLASS["phi"] - STEEL["phi"])) < 1e-9


@pytest.mark.parametrize("factor", [1.0 / 0.8 * 7.5, 100.0])
def test_nc_below_one_stays_bounded(tmp_path, factor):
    """k so large that n_c < 1: the explicit Eq. 23 would overshoot q_eq (and for
    n_c < 1/2 diverge); the transfer stops at q_eq instead."""
    k = 1.44e-3 * factor
    out = run(bounce_script(f"k {k}", impacts=6), tmp_path)
    assert out.returncode == 0, out.stdout[-3000:]
    qeq, nc, _ = glass_steel_closed_form(k)
    assert nc < 1
    assert "never pass it" in out.stdout
    seq = sequence(out.thermo())
    for n in range(1, 7):
        assert abs(seq[n]) <= abs(qeq) * (1 + 1e-12)
        assert rel(seq[n], qeq) < 1e-12


def test_dynamic_impact_overlap_area_is_hertz(tmp_path):
    """A real Hertz impact (nve/sphere, no prescribed motion): the area from the
    recorded maximum overlap, pi R delta_max, equals Hertz's Eq. 20."""
    k = 1.44e-3
    out = run(bounce_script(f"k {k}", impacts=1, area="overlap", motion="dynamic"), tmp_path)
    assert out.returncode == 0, out.stdout[-3000:]
    q1 = sequence(out.thermo())[1]
    _, _, S = glass_steel_closed_form(k)
    S_sim = -q1 / (k * (GLASS["phi"] - STEEL["phi"]))
    assert rel(S_sim, S) < 1e-3, (S_sim, S)


LACTOSE = dict(E=18e9, nu=0.30, rho=1525.0, phi=5.89)


def two_sphere_script(q1, q2, R1, R2, v, area="hertz"):
    gap = 30e-6
    x1, x2 = -(R1 + gap / 2), R2 + gap / 2
    steps = int((gap / (2 * v) + 40e-6) / 1e-9)
    return HEAD.format(L=1e-3, ntypes=3, skin=R2 / 5) + materials(
        [GLASS["E"], LACTOSE["E"], STEEL["E"]], [GLASS["nu"], LACTOSE["nu"], STEEL["nu"]]) + f"""
pair_style gran model hertz tangential history
pair_coeff * *
timestep 1e-9
create_atoms 1 single {x1} 0.0 0.0
create_atoms 2 single {x2} 0.0 0.0
set atom 1 diameter {2 * R1} density {GLASS['rho']} charge {q1}
set atom 2 diameter {2 * R2} density {LACTOSE['rho']} charge {q2}
velocity all set {v} 0 0
set atom 2 vx {-v}
fix integr all nve/sphere
fix tc all tribo/condenser k 1.44e-3 phi {GLASS['phi']} {LACTOSE['phi']} 5.05 area {area}
compute qa all property/atom q
compute q1 all reduce sum c_qa
dump d all custom {steps} dump.pp id q f_tc[1] f_tc[2]
dump_modify d format "%d %.17g %.17g %.17g"
thermo_style custom step f_tc[1] f_tc[2] f_tc[3] c_q1
thermo_modify format float %.17g
thermo {steps}
run {steps}
"""


def test_particle_particle_transfer_eq14(tmp_path):
    k, v = 1.44e-3, 1.0
    q1, q2, R1, R2 = 1e-14, -2e-14, 50e-6, 40e-6
    out = run(two_sphere_script(q1, q2, R1, R2, v), tmp_path)
    assert out.returncode == 0, out.stdout[-3000:]
    rows = out.thermo()
    assert int(rows[-1]["tc[1]"]) == 1 and int(rows[-1]["tc[2]"]) == 0
    d = out.dump("dump.pp")
    m1 = GLASS["rho"] * 4 / 3 * math.pi * R1 ** 3
    m2 = LACTOSE["rho"] * 4 / 3 * math.pi * R2 ** 3
    S = hertz_area(R1 * R2 / (R1 + R2), m1 * m2 / (m1 + m2),
                   e_eq(GLASS["E"], GLASS["nu"], LACTOSE["E"], LACTOSE["nu"]), 2 * v)
    V = (GLASS["phi"] - LACTOSE["phi"]) + ZP / (4 * math.pi * EPS0) * (q1 / R1 ** 2 - q2 / R2 ** 2)
    dq = k * S * V                                                   # Eq. 14
    assert rel(d["q"][0], q1 - dq) < 1e-9 and rel(d["q"][1], q2 + dq) < 1e-9
    assert d["f_tc[2]"] == [1.0, 1.0] and d["f_tc[1]"] == [0.0, 0.0]
    assert abs(d["q"][0] + d["q"][1] - (q1 + q2)) < 1e-15 * abs(q1)  # conserved to round-off


def resting_script(fix_cmd, steps=50000):
    """A sphere resting, then sliding and rolling on a wall under gravity: one
    long contact that never ends."""
    R = 50e-6
    return HEAD.format(L=1e-3, ntypes=2, skin=R / 5) + materials(
        [GLASS["E"], STEEL["E"]], [GLASS["nu"], STEEL["nu"]], e=0.3, mu=0.5) + f"""
pair_style gran model hertz tangential history
pair_coeff * *
timestep 1e-8
fix w1 all wall/gran model hertz tangential history primitive type 2 zplane 0.0
create_atoms 1 single 0.0 0.0 {R - 1e-11}
set atom 1 diameter {2 * R} density {GLASS['rho']} charge 0.0
velocity all set 0.2 0 0
fix g all gravity 9.81 vector 0 0 -1
fix integr all nve/sphere
{fix_cmd}
compute qa all property/atom q
compute q1 all reduce sum c_qa
thermo_style custom step f_tc[2] c_q1
thermo_modify format float %.17g
thermo 5000
run {steps}
"""


def test_persisting_contact_does_not_charge(tmp_path):
    """One long contact: no collision ends, so no charge moves."""
    fix = (f"fix tc all tribo/condenser k 1.44e-3 phi {GLASS['phi']} {STEEL['phi']} "
           f"wall w1 phi {STEEL['phi']} area overlap")
    out = run(resting_script(fix), tmp_path)
    assert out.returncode == 0, out.stdout[-3000:]
    rows = out.thermo()
    assert len(rows) == 11
    assert all(r["tc[2]"] == 0 and r["q1"] == 0.0 for r in rows)


BAD = [
    ("unknown keyword", "fix tc all tribo/condenser k 1e-3 phi 5.3 5.0 wall w1 phi 5.0 foo 3",
     ["fix tc tribo/condenser", "foo", "3"]),
    ("missing type work function", "fix tc all tribo/condenser k 1e-3 phi 5.3 wall w1 phi 5.0",
     ["fix tc tribo/condenser", "'phi'", "'wall'"]),
    ("missing wall work function", "fix tc all tribo/condenser k 1e-3 phi 5.3 5.0",
     ["fix tc tribo/condenser", "wall 'w1'", "phi VALUE"]),
    ("negative k", "fix tc all tribo/condenser k -1e-3 phi 5.3 5.0 wall w1 phi 5.0",
     ["fix tc tribo/condenser", "'k'", "'-1e-3'"]),
    ("not a number", "fix tc all tribo/condenser k 1e-3x phi 5.3 5.0 wall w1 phi 5.0",
     ["fix tc tribo/condenser", "'k'", "'1e-3x'"]),
    ("no charge", "fix tc all tribo/condenser k 1e-3 phi 5.3 5.0 wall w1 phi 5.0",
     ["fix tc tribo/condenser", "charge", "atom_style 'granular'"]),
    ("bad area mode", "fix tc all tribo/condenser k 1e-3 phi 5.3 5.0 wall w1 phi 5.0 area big",
     ["fix tc tribo/condenser", "'area'", "'big'"]),
    ("bad derive type", "fix tc all tribo/condenser k derive nc 7.5 type 3 phi 5.3 5.0 wall w1 phi 5.0",
     ["fix tc tribo/condenser", "'k derive type'", "'3'"]),
    ("bad wall sign", "fix tc all tribo/area alpha 30 sigma 1e-5 1e-5 wall w1 sign 2 1",
     ["fix tc tribo/area", "'wall w1 sign'", "'2'"]),
    ("same pair_sign types", "fix tc all tribo/area alpha 30 sigma 1e-5 1e-5 wall w1 sign -1 1 pair_sign 1 1 1",
     ["fix tc tribo/area", "'pair_sign'", "'1 1 1'"]),
    ("too few sigmas", "fix tc all tribo/area alpha 30 sigma 1e-5",
     ["fix tc tribo/area", "'sigma'", "2 value(s)"]),
    ("zero max_contacts", "fix tc all tribo/area alpha 30 sigma 1e-5 1e-5 wall w1 sign -1 1 max_contacts 0",
     ["fix tc tribo/area", "'max_contacts'", "'0'"]),
]


@pytest.mark.parametrize("nprocs", [1, 2])
@pytest.mark.parametrize("name,cmd,words", BAD, ids=[b[0] for b in BAD])
def test_bad_input_is_named_and_exits(tmp_path, name, cmd, words, nprocs):
    head = HEAD.format(L=1e-3, ntypes=2, skin=1e-5)
    if name == "no charge":
        head = head.replace("hybrid granular charge", "granular")
    script = head + materials([GLASS["E"], STEEL["E"]], [GLASS["nu"], STEEL["nu"]]) + f"""
pair_style gran model hertz tangential history
pair_coeff * *
timestep 1e-8
fix w1 all wall/gran model hertz tangential history primitive type 2 zplane 0.0
create_atoms 1 single 0.0 0.0 1e-4
set atom 1 diameter 1e-4 density 2500
{cmd}
run 10
"""
    out = run(script, tmp_path, nprocs=nprocs, timeout=60)
    assert out.returncode != 0
    err = [l for l in out.stdout.splitlines() if "ERROR" in l]
    assert err, out.stdout[-2000:]
    for w in words:
        assert w in err[0], (w, err[0])


BOX = str(__import__("harness").ROOT / "inputs" / "box-flow" / "in.box")


def box_run(tmp, nprocs=1, **var):
    from harness import DRIVER
    args = []
    for k, v in var.items():
        args += ["-var", k, str(v)]
    import subprocess, os
    tmp.mkdir(parents=True, exist_ok=True)
    cmd = [DRIVER, "-in", BOX, "-log", "none", "-echo", "none", *args]
    if nprocs > 1:
        cmd = ["mpirun", "--allow-run-as-root", "--oversubscribe", "-np", str(nprocs), *cmd]
    p = subprocess.run(cmd, cwd=tmp, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, errors="replace",
                       timeout=600)
    from harness import Run
    r = Run(p, tmp)
    assert r.returncode == 0, r.stdout[-3000:]
    return r


def assert_same_charges(a, b, tol=1e-12):
    da, db = a.dump("dump.box"), b.dump("dump.box")
    assert da["id"] == db["id"]
    qscale = max(abs(q) for q in da["q"])
    assert qscale > 0
    worst = max(abs(x - y) for x, y in zip(da["q"], db["q"])) / qscale
    assert worst < tol, f"charges differ by {worst:.3g} (relative to max |q|)"
    assert da["f_tc[1]"] == db["f_tc[1]"] and da["f_tc[2]"] == db["f_tc[2]"]
    ta, tb = a.thermo()[-1], b.thermo()[-1]
    assert (ta["npp"], ta["npw"]) == (tb["npp"], tb["npw"])
    return worst


def test_one_and_two_ranks_agree(tmp_path):
    one = box_run(tmp_path / "np1", steps=10000)
    two = box_run(tmp_path / "np2", nprocs=2, steps=10000)
    assert "1 by 1 by 2 MPI processor grid" in two.stdout
    t = one.thermo()[-1]
    assert t["npp"] > 200 and t["npw"] > 200, "the scene must have many collisions"
    assert_same_charges(one, two)
    # particles + walls conserve charge
    for r in (one, two):
        t = r.thermo()[-1]
        assert abs(t["qp"] + t["qw"]) < 1e-12 * abs(t["qw"])


def test_candidate_pairs_find_every_contact(tmp_path):
    """`detect distance`: between passes over the neighbour list only candidate
    pairs are checked; with a skin so small that every step makes a pass, the
    result is the same.  (in.box puts ${dskin} after 'detect_skin'.)"""
    fast = box_run(tmp_path / "default", steps=10000, dskin="0.1 detect distance")
    full = box_run(tmp_path / "full", steps=10000, dskin="1e-9 detect distance")
    passes = lambda r: int(re.search(r"(\d+) passes over the pair list", r.stdout).group(1))
    assert passes(full) >= 10000 and passes(fast) < 1000
    assert_same_charges(fast, full)


def test_restart_continues_the_run(tmp_path):
    # LIGGGHTS 3.8 itself does not continue a dissipative granular flow exactly
    # (after read_restart it evaluates damping and friction with full-step
    # velocities, and drops the tangential history of pair contacts), so the
    # scene runs elastic and frictionless here; contacts are open at the split.
    el = dict(tang="no_history", rest=1.0, mu=0.0)
    full = box_run(tmp_path / "full", steps=6000, **el)
    box_run(tmp_path / "split", steps=3000, write=1, **el)
    cont = box_run(tmp_path / "split", steps=3000, read=1, **el)
    assert int(cont.thermo()[-1]["Step"]) == 6000
    assert_same_charges(full, cont)


def write_box_stl(path, h):
    """The six faces of the cube [-h, h]^3 as one ASCII STL (12 triangles)."""
    out = ["solid box"]
    for axis in range(3):
        for s in (-h, h):
            a, b = [k for k in range(3) if k != axis]
            quad = []
            for u, v in ((-h, -h), (h, -h), (h, h), (-h, h)):
                p = [0.0, 0.0, 0.0]
                p[axis], p[a], p[b] = s, u, v
                quad.append(p)
            for t in ((quad[0], quad[1], quad[2]), (quad[0], quad[2], quad[3])):
                out.append("  facet normal 0 0 0\n    outer loop")
                out += [f"      vertex {q[0]:.17g} {q[1]:.17g} {q[2]:.17g}" for q in t]
                out.append("    endloop\n  endfacet")
    out.append("endsolid box")
    Path(path).write_text("\n".join(out) + "\n")


def detection_script(packing, walls, detect, workdir, n=8, steps=3000, runs=1):
    """n^3 spheres (two materials) in a closed box with random velocities:
    `dense` - a lattice of spacing 1.02 d under gravity (a packed bed with
    long-lasting and repeated contacts); `dilute` - spacing 3 d, a gas.
    Walls: six primitive planes or one STL mesh box.  Condenser charging at
    pair and wall contacts, with the overlap area (so delta_max matters).
    runs: the steps as that many consecutive `run` commands."""
    d = 100e-6
    a = (1.02 if packing == "dense" else 3.0) * d
    h = n * a / 2
    speed = 1.0 if packing == "dense" else 10.0
    if walls == "primitive":
        names = ["xlo", "xhi", "ylo", "yhi", "zlo", "zhi"]
        wall_cmds = "\n".join(
            f"fix {nm} all wall/gran model hertz tangential history primitive type 3 "
            f"{ax}plane {sg}{h}" for nm, (ax, sg) in zip(names, [(x, s) for x in "xyz" for s in "-+"]))
    else:
        write_box_stl(Path(workdir) / "box.stl", h)
        names = ["box"]
        wall_cmds = ("fix box all mesh/surface file box.stl type 3\n"
                     "fix walls all wall/gran model hertz tangential history mesh n_meshes 1 meshes box")
    wall_phis = " ".join(f"wall {nm} phi 5.05" for nm in names)
    return HEAD.format(L=h * 1.5, ntypes=3, skin=d / 2) + materials(
        [GLASS["E"], LACTOSE["E"], STEEL["E"]], [GLASS["nu"], LACTOSE["nu"], STEEL["nu"]],
        e=0.9, mu=0.5) + f"""
pair_style gran model hertz tangential history
pair_coeff * *
timestep 1e-8
{wall_cmds}
lattice sc {a} origin 0.5 0.5 0.5
region lat block {-h + a / 2} {h - a / 2 + 1e-12} {-h + a / 2} {h - a / 2 + 1e-12} {-h + a / 2} {h - a / 2 + 1e-12} units box
create_atoms 1 region lat
set group all type/fraction 2 0.5 10007
set group all diameter {d} density 2500 charge 0.0
variable vx atom {speed}*sin(12.9898*id+1)
variable vy atom {speed}*sin(78.233*id+2)
variable vz atom {speed}*sin(37.719*id+3)
velocity all set v_vx v_vy v_vz
{"fix g all gravity 9.81 vector 0 0 -1" if packing == "dense" else ""}
fix integr all nve/sphere
fix tc all tribo/condenser k 1.44e-3 phi 5.32 5.89 5.05 area overlap {wall_phis} {detect}
variable npp equal f_tc[1]
variable npw equal f_tc[2]
dump d all custom {steps} dump.box id q f_tc[1] f_tc[2]
dump_modify d format "%d %.17g %.17g %.17g"
thermo_style custom step atoms v_npp v_npw
thermo_modify format float %.17g
thermo {steps}
""" + "".join(f"run {steps // runs}\n" for _ in range(runs))


@pytest.mark.parametrize("walls", ["primitive", "mesh"])
@pytest.mark.parametrize("packing", ["dense", "dilute"])
def test_pair_style_contacts_equal_a_distance_pass(tmp_path, packing, walls):
    """The default detection reads the contacts the granular pair style found in
    its force loop; the reference is a distance pass over the neighbour list
    every step (detect distance, detect_skin 1e-9).  Same collisions (per atom
    and in all), same charges to 1e-12, on 1 and on 2 ranks (each against the
    reference on as many ranks: LIGGGHTS' own trajectory of a dense flow at a
    mesh differs between 1 and 2 ranks by round-off, which the flow amplifies)."""
    for nprocs in (1, 2):
        runs = {}
        for name, detect in (("pair", ""), ("distance", "detect distance detect_skin 1e-9")):
            wd = tmp_path / f"{name}{nprocs}"
            wd.mkdir()
            runs[name] = out = run(detection_script(packing, walls, detect, wd), wd, nprocs=nprocs)
            assert out.returncode == 0, out.stdout[-3000:]
            passes = int(re.search(r"(\d+) passes over the pair list", out.stdout).group(1))
            assert (passes >= 3000) if name == "distance" else (passes == 0), (name, passes)
            assert "by a distance pass" not in out.stdout
        t = runs["distance"].thermo()[-1]
        assert t["npp"] > (1000 if packing == "dense" else 30) and t["npw"] > 30, t
        assert_same_charges(runs["pair"], runs["distance"])


def test_pair_style_contacts_across_runs(tmp_path):
    """The detector zeroes the partner counts of the pair style's contact store
    itself between neighbour-list builds (only the atoms it saw with partners;
    the store's own reset clears all atoms every step) and hands the reset back
    at the end of each run.  A flow split into three runs (each run's setup
    rebuilds the lists and the store) gives the collisions and charges of the
    distance pass every step, split the same way."""
    runs = {}
    for name, detect in (("pair", ""), ("distance", "detect distance detect_skin 1e-9")):
        wd = tmp_path / name
        wd.mkdir()
        runs[name] = out = run(detection_script("dense", "primitive", detect, wd, runs=3), wd)
        assert out.returncode == 0, out.stdout[-3000:]
        assert out.stdout.count("Loop time") == 3
    t = runs["distance"].thermo()[-1]
    assert t["npp"] > 1000 and t["npw"] > 30, t
    assert_same_charges(runs["pair"], runs["distance"])
