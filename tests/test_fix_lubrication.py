"""fix lubrication (bidisperse paper Eq. 3.1) on real liggghts-tribo runs: the force of a pair
against the printed formula, equal and opposite; every pair closer than hmax is found on every step
even with a small neighbour skin (the fix asks for rebuilds); input errors."""
import math

import numpy as np
import pytest

from harness import box_head, run, thermo_rows

MU = 19.1e-6
D1, D2 = 1e-3, 2e-3

BASE = box_head("0 0.02 0 0.02 0 0.02", 2, "{skin} bin", boundary="p p p", charge=False) + """fix m1 all property/global youngsModulus peratomtype 5e7 5e7
fix m2 all property/global poissonsRatio peratomtype 0.3 0.3
fix m3 all property/global coefficientRestitution peratomtypepair 2 1 1 1 1
fix m4 all property/global coefficientFriction peratomtypepair 2 0 0 0 0
pair_style gran model hertz tangential no_history
pair_coeff * *
create_atoms 1 single 0.005 0.01 0.01
create_atoms 2 single {x2} 0.01 0.01
set atom 1 diameter 1e-3 density 1000
set atom 2 diameter {d2} density 1e7
velocity all set 0 0 0
set atom 1 vx {v1} vy 0 vz 0
timestep {dt}
fix integr all nve/sphere
fix lub all lubrication {lub}
thermo_style custom step f_lub
thermo_modify format float %.17g
thermo 1
dump d all custom {every} dump.f id x vx fx
dump_modify d format "%d %.17g %.17g %.17g"
run {nsteps}
"""


def _script(x2, v1, lub="viscosity 19.1e-6 hmax 2e-4 hmin 1e-6", skin=5e-4, dt=1e-6, nsteps=0, every=1, d2=D2):
    return BASE.format(x2=x2, v1=v1, lub=lub, skin=skin, dt=dt, nsteps=nsteps, every=every, d2=d2)


def test_force_matches_eq_3_1_and_is_equal_and_opposite(tmp_path):
    h = 1e-4                                   # gap
    x2 = 0.005 + 0.5 * (D1 + D2) + h
    out = run(_script(x2, 0.2), tmp_path)
    assert out.returncode == 0, out.stdout[-3000:]
    d = out.dump("dump.f")
    red = D1 * D2 / (D1 + D2)
    # g.k = (v1 - v2) . (+x) = 0.2 m/s approaching: force on 1 along -x
    expect = -1.5 * math.pi * MU * red ** 2 * 0.2 / h
    assert d["fx"][0] == pytest.approx(expect, rel=1e-12)
    assert d["fx"][1] == pytest.approx(-expect, rel=1e-12)
    assert thermo_rows(out.stdout)[0]["lub"] == 1


def test_saturates_below_hmin_and_vanishes_beyond_hmax(tmp_path):
    red = D1 * D2 / (D1 + D2)
    for h, expect in ((5e-7, -1.5 * math.pi * MU * red ** 2 * 0.2 / 1e-6), (3e-4, 0.0)):
        wd = tmp_path / f"h{h}"
        out = run(_script(0.005 + 0.5 * (D1 + D2) + h, 0.2), wd)
        assert out.returncode == 0, out.stdout[-3000:]
        assert out.dump("dump.f")["fx"][0] == pytest.approx(expect, rel=1e-12, abs=1e-300)


def test_every_close_pair_is_found_with_a_small_skin(tmp_path):
    """A 1 mm sphere flies at 2 m/s head-on at a heavy 1 mm one from a gap of 3 mm; skin 2.2e-4 m
    for hmax 2e-4 m (equal sizes: the list's cutoff is the contact distance plus the skin, no
    slack).  At every step the pair has a force iff its gap is below hmax (from the dumped
    positions, the ones the force used).  (Here LIGGGHTS' own list, rebuilt after 1.1e-4 m of
    travel, happened to hold the pair too: 28 builds without the fix's requests, 395 with them.)"""
    x2 = 0.005 + D1 + 3e-3
    out = run(_script(x2, 2.0, lub="viscosity 19.1e-6 hmax 2e-4 hmin 1e-6", skin=2.2e-4, dt=2e-6,
                      nsteps=800, every=1, d2=D1), tmp_path)
    assert out.returncode == 0, out.stdout[-3000:]
    rows = thermo_rows(out.stdout)
    lines = (tmp_path / "dump.f").read_text().splitlines()
    gaps = []
    k = 0
    while k < len(lines):
        if lines[k].startswith("ITEM: ATOMS"):
            a = lines[k + 1].split()
            b = lines[k + 2].split()
            xs = {int(a[0]): float(a[1]), int(b[0]): float(b[1])}
            gaps.append(xs[2] - xs[1] - D1)
            k += 3
        else:
            k += 1
    n = np.array([r["lub"] for r in rows])
    gaps = np.array(gaps)
    assert len(gaps) == len(n) == 801
    close = (gaps < 2e-4)
    assert close.sum() > 20 and (~close).sum() > 20
    assert np.array_equal(n == 1, close)


@pytest.mark.parametrize("lub,msg", [
    ("viscosity 0 hmax 2e-4 hmin 1e-6", "viscosity"),
    ("viscosity 1e-5 hmax 2e-4 hmin 3e-4", "hmin"),
    ("viscosity 1e-5 hmax 2e-4", "hmin"),
    ("viscosity 1e-5 hmax 1e-3 hmin 1e-6", "exceeds the neighbour skin"),
    ("viscosity 1e-5 hmax 2e-4 hmin 1e-6 cap 2", "unknown keyword 'cap' (followed by '2')"),
    ("viscosity 1e-5 hmax 2e-4x hmin 1e-6", "keyword 'hmax' expects a finite number, got '2e-4x'"),
    ("viscosity 1e-5 hmax 2e-4 hmin", "keyword 'hmin' expects 1 value(s), got 0"),
])
def test_input_errors(tmp_path, lub, msg):
    out = run(_script(0.0085, 0.1, lub=lub), tmp_path, timeout=60)
    assert out.returncode != 0
    # one message names the command, the keyword and the value
    assert any("lubrication:" in l and msg in l for l in out.stdout.splitlines()), out.stdout[-2000:]


def test_pair_across_two_ranks(tmp_path):
    # the two spheres on different ranks (cut at x = 0.01): the same forces as on one rank
    h = 1e-4
    s = _script(0.0092 + 0.5 * (D1 + D2) + h, 0.2).replace("create_atoms 1 single 0.005", "create_atoms 1 single 0.0092")
    s = s.replace("units si\n", "units si\nprocessors 2 1 1\n")
    out = run(s, tmp_path, nprocs=2)
    assert out.returncode == 0, out.stdout[-3000:]
    d = out.dump("dump.f")
    red = D1 * D2 / (D1 + D2)
    expect = -1.5 * math.pi * MU * red ** 2 * 0.2 / h
    assert d["x"][0] < 0.01 < d["x"][1]
    assert d["fx"][0] == pytest.approx(expect, rel=1e-12)
    assert d["fx"][1] == pytest.approx(-expect, rel=1e-12)
    assert thermo_rows(out.stdout)[0]["lub"] == 1
