"""fix tribo/condenser against the closed forms of the disperser paper
(Eqs. 13, 14, 20, 24-28), on real liggghts-tribo runs."""
import math
import re

import pytest

from harness import EPS0, e_eq, hertz_area, materials, rel, run

GLASS = dict(E=70e9, nu=0.22, rho=2500.0, phi=5.32)
STEEL = dict(E=200e9, nu=0.27, phi=5.05)
ZS, XI, ZP = 130e-9, 2.0, 260e-9

HEAD = """
atom_style hybrid granular charge
atom_modify map array
boundary f f f
newton off
communicate single vel yes
units si
region reg block -{L} {L} -{L} {L} -{L} {L} units box
create_box {ntypes} reg
neighbor {skin} bin
neigh_modify delay 0
"""


def bounce_script(k_spec, v=10.0, R=50e-6, gap=10e-6, dmax=1e-6, impacts=20, area="hertz",
                  extra=""):
    """One sphere moved at constant speed between two plane walls (prescribed
    triangle-wave motion, so every impact has exactly the speed v)."""
    W = R + gap                      # wall position
    A = W - R + dmax                 # amplitude of the centre: overlap dmax at the turn
    T = 4 * A / v
    dt = 1e-9
    steps = int((impacts * T / 2 + T / 8) / dt)
    return HEAD.format(L=4 * W, ntypes=2, skin=R / 5) + materials(
        [GLASS["E"], STEEL["E"]], [GLASS["nu"], STEEL["nu"]]) + f"""
pair_style gran model hertz tangential history
pair_coeff * *
timestep {dt}
fix w1 all wall/gran model hertz tangential history primitive type 2 xplane -{W}
fix w2 all wall/gran model hertz tangential history primitive type 2 xplane {W}
create_atoms 1 single 0.0 0.0 0.0
set atom 1 diameter {2 * R} density {GLASS['rho']} charge 0.0
variable th equal 2*PI*elapsed*dt/{T}
variable dx equal {A}*2/PI*asin(sin(v_th))
variable vx equal {v}*cos(v_th)/abs(cos(v_th))
fix mv all move variable v_dx NULL NULL v_vx NULL NULL
fix tc all tribo/condenser {k_spec} phi {GLASS['phi']} {STEEL['phi']} wall w1 phi {STEEL['phi']} wall w2 phi {STEEL['phi']} area {area} {extra}
compute qa all property/atom q
compute q1 all reduce sum c_qa
thermo_style custom step f_tc[1] f_tc[2] f_tc[3] f_tc[4] f_tc[5] c_q1
thermo_modify format float %.17g
thermo 20
run {steps}
"""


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


def test_repeated_impacts_follow_eq26(tmp_path):
    k = 1.44e-3
    out = run(bounce_script(f"k {k}"), tmp_path)
    assert out.returncode == 0, out.stdout[-3000:]
    rows = out.thermo()
    seq = sequence(rows)
    qeq, nc, _ = glass_steel_closed_form(k)
    n_imp = max(seq)
    assert n_imp == 20, f"expected exactly 20 wall impacts, counted {n_imp}"
    assert all(int(r["tc[1]"]) == 0 for r in rows)
    for n in range(1, n_imp + 1):
        expect = qeq * (1 - (1 - 1 / nc) ** n)                       # Eq. 26
        assert rel(seq[n], expect) < 1e-9, (n, seq[n], expect)
    last = rows[-1]
    # particles + walls conserve charge
    assert abs(last["tc[3]"] + last["tc[4]"] + last["tc[5]"]) < 1e-12 * abs(qeq)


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
    p = subprocess.run(cmd, cwd=tmp, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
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


def test_restart_continues_the_run(tmp_path):
    # LIGGGHTS 3.8 itself does not restore the tangential history of pair
    # contacts from a restart file (the granular flow alone diverges), so the
    # scene runs without tangential history here.
    full = box_run(tmp_path / "full", steps=6000, tang="no_history")
    box_run(tmp_path / "split", steps=3000, write=1, tang="no_history")
    cont = box_run(tmp_path / "split", steps=3000, read=1, tang="no_history")
    assert int(cont.thermo()[-1]["Step"]) == 6000
    assert_same_charges(full, cont)
