"""fix duct/inlet (duct paper II.D, Table I) on real liggghts-tribo runs:
mean insertion rate, velocity statistics against the closed forms of the
profile, no overlaps at insertion, particle bookkeeping with the outlet, rank
independence, restart continuity, input errors."""
import math
import re
import sys

import numpy as np
import pytest

from harness import ROOT, box_head, materials, run

sys.path.insert(0, str(ROOT / "cfd-coupler" / "tools"))
import duct_inlet  # noqa: E402

A, B = 4e-3, 2e-3          # duct section, m (x0 = y0 = 0)
D, RHO = 1e-4, 1050.0      # particles
R = D / 2
MP = RHO * 4 / 3 * math.pi * R ** 3
DT = 1e-6
U = 1.0

HEAD = box_head("0 {A} 0 {B} -1e-4 {L}", 2, "{D} bin", procs="{procs}")


def script(mdot, steps, every=10, zout=3e-3, extra="", fix_extra="", procs="",
           dump_every=None, charge=0.0, read=None, write=None, thermo=100, slab=None):
    L = zout + 1e-3
    head = HEAD.format(procs=procs, A=A, B=B, L=L, D=D)
    if read:
        head = "atom_modify map array\nnewton off\ncommunicate single vel yes\nunits si\n" + \
            f"{procs}\nread_restart {read}\nneighbor {D} bin\nneigh_modify delay 0\n"
    s = head + materials([5e6, 200e9], [0.3, 0.3], e=0.9, mu=0.3) + f"""
pair_style gran model hertz tangential history
pair_coeff * *
timestep {DT}
fix wx1 all wall/gran model hertz tangential history primitive type 2 xplane 0
fix wx2 all wall/gran model hertz tangential history primitive type 2 xplane {A}
fix wy1 all wall/gran model hertz tangential history primitive type 2 yplane 0
fix wy2 all wall/gran model hertz tangential history primitive type 2 yplane {B}
fix integr all nve/sphere
fix in all duct/inlet type 1 diameter {D} density {RHO} massrate {mdot} xlo 0 xhi {A} ylo 0 yhi {B} z0 0 zout {zout} umean {U} seed 4711 every {every} charge {charge} {'' if slab is None else f'slab {slab}'} {fix_extra}
{extra}
thermo_style custom step atoms f_in[1] f_in[2] f_in[3] f_in[4] f_in[5]
thermo_modify format float %.17g norm no lost error
thermo {thermo}
"""
    if dump_every:
        s += f"dump d all custom {dump_every} dump.txt id type x y z vx vy vz radius mass q\n" \
             "dump_modify d format \"%d %d %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g\" sort id\n"
    s += f"run {steps}\n"
    if write:
        s += f"write_restart {write}\n"
    return s


def snapshots(path):
    """Every snapshot of a custom dump: list of (step, dict column -> array)."""
    lines = path.read_text().splitlines()
    out, k = [], 0
    while k < len(lines):
        if lines[k].startswith("ITEM: TIMESTEP"):
            step = int(lines[k + 1])
            n = int(lines[k + 3])
            k2 = next(j for j in range(k, len(lines)) if lines[j].startswith("ITEM: ATOMS"))
            cols = lines[k2].split()[2:]
            data = np.array([[float(t) for t in l.split()] for l in lines[k2 + 1:k2 + 1 + n]])
            data = data.reshape(n, len(cols))
            out.append((step, {c: data[:, i] for i, c in enumerate(cols)}))
            k = k2 + 1 + n
        else:
            k += 1
    return out


def rows_of(out):
    assert out.returncode == 0, out.stdout[-3000:]
    return out.thermo()


Q = 1e-15
MDOT = 3000 * MP / 2e-3    # 3000 particles in 2000 steps


@pytest.fixture(scope="module")
def dense(tmp_path_factory):
    """Dense insertion (many rejections), outlet reached: rate, bookkeeping, overlaps."""
    wd = tmp_path_factory.mktemp("dense")
    return run(script(MDOT, 2000, dump_every=10, charge=Q, thermo=10), wd)


def test_rate_and_outlet_bookkeeping(dense):
    rows = rows_of(dense)
    assert rows[-1]["in[2]"] > 100, "the outlet must be reached"
    assert rows[-1]["in[5]"] > 100, "the dense case must reject candidates"
    for r in rows:
        due = MDOT * r["Step"] * DT / MP
        assert abs(r["in[1]"] - due) <= 1.0, (r, due)                 # mean rate = MDOT
        assert r["Atoms"] == r["in[1]"] - r["in[2]"], r                # inserted = inside + out
        assert abs(r["in[4]"] - r["in[2]"] * MP) <= 1e-12 * max(r["in[4]"], MP)
        assert abs(r["in[3]"] - r["in[2]"] * Q) <= 1e-12 * max(r["in[3]"], Q)


def test_no_overlap_at_insertion(dense):
    """Dumps at insertion steps show the new particles where they were placed."""
    prev = 0
    nnew = 0
    for step, s in snapshots(dense.workdir / "dump.txt"):
        if len(s["id"]) == 0:
            continue
        new = s["id"] > prev
        prev = max(prev, s["id"].max())
        if not new.any():
            continue
        nnew += new.sum()
        p = np.stack([s["x"], s["y"], s["z"]], axis=1)
        q = p[new]
        assert (q[:, 0] >= R - 1e-15).all() and (q[:, 0] <= A - R + 1e-15).all()
        assert (q[:, 1] >= R - 1e-15).all() and (q[:, 1] <= B - R + 1e-15).all()
        assert (q[:, 2] >= R - 1e-15).all() and (q[:, 2] <= R + D + 1e-15).all()
        d2 = ((q[:, None, :] - p[None, :, :]) ** 2).sum(axis=2)
        d2[np.arange(len(q)), np.nonzero(new)[0]] = np.inf
        assert d2.min() >= (2 * R) ** 2 * (1 - 1e-12), (step, math.sqrt(d2.min()))
        assert (s["radius"][new] == R).all() and np.allclose(s["mass"][new], MP, rtol=1e-14)
        assert (s["q"][new] == Q).all()
    assert nnew >= 2990


def section_means(lo=R):
    """<u_z> and <u_z^2> over [lo, A-lo] x [lo, B-lo] (midpoint rule, 400 x 200)."""
    nx, ny = 400, 200
    x = lo + (np.arange(nx) + 0.5) * (A - 2 * lo) / nx
    y = lo + (np.arange(ny) + 0.5) * (B - 2 * lo) / ny
    X, Y = np.meshgrid(x, y, indexing="ij")
    u = np.concatenate([duct_inlet.duct_profile(X[k], Y[k], A, B, U) for k in range(nx)])
    return u.mean(), (u ** 2).mean()


def test_velocity_statistics(tmp_path):
    """A dilute inlet (thick slab: few rejections, positions uniform): the
    closed forms of section II.D."""
    # each batch of 15 is inserted into an empty duct (slow particles at the
    # walls would otherwise stay in the slab and bias the accepted positions)
    loop = ("variable k loop 200\nlabel again\nrun 10 post no\n"
            "delete_atoms group all\nnext k\njump SELF again\n")
    out = run(script(MDOT, 0, dump_every=10, slab=1e-3, zout=3e-3, thermo=1000)
              .replace("run 0\n", loop), tmp_path)
    rows = rows_of(out)
    assert rows[-1]["in[1]"] >= 2990 and rows[-1]["in[5]"] < 0.02 * rows[-1]["in[1]"]
    prev, vel, pos = 0, [], []
    for step, s in snapshots(tmp_path / "dump.txt"):
        if len(s["id"]) == 0:
            continue
        new = s["id"] > prev
        prev = max(prev, s["id"].max())
        if not new.any():
            continue
        vel.append(np.stack([s["vx"][new], s["vy"][new], s["vz"][new]], axis=1))
        pos.append(np.stack([s["x"][new], s["y"][new]], axis=1))
    v, p = np.concatenate(vel), np.concatenate(pos)
    n = len(v)
    assert n >= 2990
    uz = duct_inlet.duct_profile(p[:, 0], p[:, 1], A, B, U)
    s = uz / 10
    # the Rayleigh part is positive: v_z >= u_z(x, y) of the Python profile
    assert (v[:, 2] - uz).min() > -1e-12 * U
    w = (v[:, 2] - uz) / s
    assert abs(w.mean() - math.sqrt(math.pi / 2)) < 4 * math.sqrt((4 - math.pi) / 2 / n)
    assert abs(w.var() - (4 - math.pi) / 2) < 4 * w.var() * math.sqrt(2.0 / n) * 1.5
    for c in (0, 1):
        g = v[:, c] / s
        assert abs(g.mean()) < 4 / math.sqrt(n)
        assert abs(g.std() - 1) < 4 / math.sqrt(2 * n)
    # section averages: <v_z> = <u_z> (1 + sqrt(pi/2)/10); std of v_x, v_y = sqrt(<u_z^2>)/10
    mu, mu2 = section_means()
    assert abs(v[:, 2].mean() - mu * (1 + math.sqrt(math.pi / 2) / 10)) < 4 * v[:, 2].std() / math.sqrt(n)
    for c in (0, 1):
        sd = math.sqrt((v[:, c] ** 2).mean())
        se = (v[:, c] ** 2).std() / math.sqrt(n) / (2 * sd)
        assert abs(sd - math.sqrt(mu2) / 10) < 4 * se, (sd, math.sqrt(mu2) / 10, se)
    # positions uniform over the reduced section
    assert abs(p[:, 0].mean() - A / 2) < 4 * (A - D) / math.sqrt(12 * n)
    assert abs(p[:, 1].mean() - B / 2) < 4 * (B - D) / math.sqrt(12 * n)


def test_ranks_give_the_same_particles(tmp_path):
    outs = []
    for np_, procs in ((1, ""), (2, "processors 2 1 1")):
        wd = tmp_path / f"np{np_}"
        out = run(script(MDOT / 2, 1600, zout=1.5e-3, dump_every=400, procs=procs), wd,
                  nprocs=np_)
        rows_of(out)
        outs.append(out)
    r1, r2 = outs[0].thermo(), outs[1].thermo()
    assert [r["Step"] for r in r1] == [r["Step"] for r in r2]
    for a, b in zip(r1, r2):
        for k in ("Atoms", "in[1]", "in[2]", "in[5]"):
            assert a[k] == b[k], (k, a, b)
        assert abs(a["in[4]"] - b["in[4]"]) <= 1e-12 * max(a["in[4]"], 1e-30)
    assert r1[-1]["in[2]"] > 0
    s1, s2 = outs[0].dump("dump.txt"), outs[1].dump("dump.txt")
    assert s1["id"] == s2["id"]
    for c in ("x", "y", "z"):
        assert np.abs(np.array(s1[c]) - np.array(s2[c])).max() < 1e-12
    for c in ("vx", "vy", "vz"):
        assert np.abs(np.array(s1[c]) - np.array(s2[c])).max() < 1e-9


def test_restart_continues_identically(tmp_path):
    kw = dict(zout=1.5e-3, dump_every=500, charge=Q)
    full = run(script(MDOT, 1000, write="half.restart", **kw).replace(
        "write_restart half.restart\n", "write_restart half.restart\nrun 1000\n"), tmp_path / "full")
    rf = rows_of(full)
    rest = run(script(MDOT, 1000, read=str(tmp_path / "full" / "half.restart"), **kw),
               tmp_path / "rest")
    rr = rows_of(rest)
    a, b = rf[-1], rr[-1]
    assert a["Step"] == b["Step"] == 2000
    assert a["in[2]"] > 0
    for k in ("Atoms", "in[1]", "in[2]", "in[5]"):
        assert a[k] == b[k], (k, a, b)
    for k in ("in[3]", "in[4]"):
        assert abs(a[k] - b[k]) <= 1e-12 * abs(a[k])
    # the restarted run starts from the saved counters
    first = rr[0]
    mid = next(r for r in rf if r["Step"] == 1000)
    for k in ("Atoms", "in[1]", "in[2]", "in[3]", "in[4]", "in[5]"):
        assert first[k] == mid[k], k
    s1, s2 = full.dump("dump.txt"), rest.dump("dump.txt")
    assert s1["id"] == s2["id"]
    for c in ("x", "y", "z"):
        assert np.abs(np.array(s1[c]) - np.array(s2[c])).max() < 1e-12


@pytest.mark.parametrize("extra, expect", [
    ("foo 3", ["fix in duct/inlet", "unknown keyword 'foo'", "'3'"]),
    ("massrate -1", ["fix in duct/inlet", "keyword 'massrate'", "'-1'"]),
    ("massrate 1e-6x", ["fix in duct/inlet", "keyword 'massrate'", "'1e-6x'"]),
    ("every 0", ["fix in duct/inlet", "keyword 'every'", "'0'"]),
    ("seed 0", ["fix in duct/inlet", "keyword 'seed'", "'0'"]),
])
def test_bad_input_errors(tmp_path, extra, expect):
    out = run(script(MDOT, 10, fix_extra=extra), tmp_path)
    assert out.returncode != 0 or "ERROR" in out.stdout
    line = next(l for l in out.stdout.splitlines() if "ERROR" in l)
    for e in expect:
        assert e in line, (e, line)


def test_with_condenser_charge_leaves_through_the_outlet(tmp_path):
    """New particles get the per-atom state of fix tribo/condenser; the charge
    the walls gave is on the particles or carried out: walls + particles + out = 0,
    on 1 and 2 ranks alike."""
    tc = ("fix tc all tribo/condenser k derive nc 7.5 density 1050 phi 5.32 5.05 "
          "wall wx1 phi 5.05 wall wx2 phi 5.05 wall wy1 phi 5.05 wall wy2 phi 5.05\n")
    cols = "f_in[5] f_tc[1] f_tc[2] f_tc[3] f_tc[4] f_tc[5] f_tc[6] f_tc[7]"
    last = []
    for np_, procs in ((1, ""), (2, "processors 2 1 1")):
        out = run(script(MDOT, 2000, zout=1.5e-3, extra=tc, procs=procs, thermo=500)
                  .replace("f_in[5]", cols), tmp_path / f"np{np_}", nprocs=np_)
        rows = rows_of(out)
        r = rows[-1]
        assert r["in[2]"] > 0 and r["tc[2]"] > 0 and abs(r["in[3]"]) > 0
        walls = sum(r[f"tc[{k}]"] for k in (4, 5, 6, 7))
        assert abs(walls + r["tc[3]"] + r["in[3]"]) < 1e-9 * abs(walls)
        last.append(r)
    for k in ("Atoms", "in[1]", "in[2]", "in[5]", "tc[1]", "tc[2]"):
        assert last[0][k] == last[1][k], k
