"""fix drag/disperser (the analytic gas stand-in of the disperser scene) on real liggghts-tribo
runs: the field in each region of the device at hand-computed points, the Syamlal-O'Brien force
(disperser Eqs. 8-9, the coupler's drag.py) on particles at rest and moving, input errors."""
import math
import sys

import numpy as np
import pytest

from harness import ROOT, box_head, run

sys.path.insert(0, str(ROOT / "cfd-coupler"))
from tribocoupler import drag as D  # noqa: E402

MU, RHO, d = 1.827e-5, 1.1685, 109e-6
# the default geometry of inputs/disperser, m
RW, NH, RH, TB, RING, ZF, RD, RO, LF = 2.5e-3, 12, 10e-3, 2e-3, 2e-3, -16e-3, 12e-3, 4e-3, 6e-3
UJ, UH, UD = 100.0, 90.0, 2.0
FIX = (f"fix gas all drag/disperser viscosity {MU} density {RHO} well {RW} holes {NH} {RH} {TB} {RING} "
       f"duct {ZF} {RD} {RO} {LF} speeds {UJ} {UH} {UD}")

HEAD = box_head("-0.0125 0.0125 -0.0125 0.0125 -0.026 0.008", 1, "1e-5 bin", charge=False,
                delay0=False) + """fix m1 all property/global youngsModulus peratomtype 5e7
fix m2 all property/global poissonsRatio peratomtype 0.3
fix m3 all property/global coefficientRestitution peratomtypepair 1 1
fix m4 all property/global coefficientFriction peratomtypepair 1 0
pair_style gran model hertz tangential no_history
pair_coeff * *
timestep 1e-8
"""


def hand_field(p):
    """The stand-in's velocity at p by hand (docs/fix_drag_disperser.md)."""
    x, y, z = p
    r = math.hypot(x, y)
    if z > 0:
        if abs(r - RH) < RING:
            k = math.floor(math.atan2(y, x) / (2 * math.pi / NH) + 0.5)
            t = np.array([RH * math.cos(2 * math.pi * k / NH), RH * math.sin(2 * math.pi * k / NH), -TB])
            dv = t - np.array(p)
            return UH * dv / np.linalg.norm(dv)
        ur = UJ * (r / RW if r < RW else RW / r)
        return np.array([ur * x / r, ur * y / r, 0.0])
    if z > -TB:
        return np.array([0, 0, -UH])
    u = np.array([0, 0, -UD])
    if z < ZF:
        u[:2] = -UD * (RD - RO) / LF * np.array([x, y]) / RD
    return u


POINTS = [(1e-3, 0.5e-3, 0.2e-3),            # over the well: r/r_well
          (0, 4e-3, 0.5e-3),                 # beyond the well: r_well/r
          (9.2e-3, 2.6e-3, 0.3e-3),          # the ring: toward the hole at 15 degrees... nearest
          (RH * math.cos(math.radians(200)), RH * math.sin(math.radians(200)), 1e-3),   # over a gap
          (RH, 0.0, -1e-3),                  # in a hole
          (3e-3, -2e-3, -10e-3),             # the duct
          (2e-3, 1e-3, -19e-3)]              # the funnel


def test_field_and_syamlal_force(tmp_path):
    s = HEAD
    vel = [(0, 0, 0), (3.0, -1.0, 0.5), (0, 0, 0), (-2.0, 0, 0), (0, 0, -10.0), (0, 0, 0), (0.5, 0, -1)]
    for n, (p, v) in enumerate(zip(POINTS, vel), 1):
        s += f"create_atoms 1 single {p[0]!r} {p[1]!r} {p[2]!r} units box\n"
        s += f"set atom {n} diameter {d} density 2500\n"
    for n, v in enumerate(vel, 1):
        s += f"group g{n} id {n}\nvelocity g{n} set {v[0]} {v[1]} {v[2]} units box\n"
    s += FIX + "\nfix integr all nve/sphere\n"
    s += "thermo_style custom step f_gas[1] f_gas[2] f_gas[3] f_gas[4]\nthermo_modify format float %.17g\n"
    s += 'dump f all custom 1 dump.f id fx fy fz\ndump_modify f format "%d %.17g %.17g %.17g"\nrun 0\n'
    out = run(s, tmp_path)
    assert out.returncode == 0, out.stdout[-3000:]
    dmp = out.dump("dump.f")
    f = np.array([dmp["fx"], dmp["fy"], dmp["fz"]]).T
    tot = np.zeros(3)
    for n, (p, v) in enumerate(zip(POINTS, vel)):
        u = hand_field(p)
        w = u - np.array(v, float)
        K = float(D.syamlal(1.0, d, RHO, MU, np.linalg.norm(w)))
        assert np.allclose(f[n], K * w, rtol=1e-12, atol=1e-25), (n, f[n], K * w)
        tot += K * w
    # the ring point goes toward the hole at 15 degrees' neighbour: hole k = 1 (30 degrees)
    u2 = hand_field(POINTS[2])
    assert u2[1] > 0 and u2[2] < 0
    th = out.thermo()[-1]
    assert th["gas[4]"] == len(POINTS)
    assert np.allclose([th["gas[1]"], th["gas[2]"], th["gas[3]"]], tot, rtol=1e-10)
    # Syamlal-O'Brien's Stokes limit (V_r = 1 at eps = 1): C_D -> 4.8^2/Re, K -> (4.8^2/24) 3 pi mu d
    assert float(D.syamlal(1.0, d, RHO, MU, 1e-9)) == pytest.approx(4.8 ** 2 / 24 * 3 * math.pi * MU * d, rel=1e-3)


@pytest.mark.parametrize("args,msg", [
    ("viscosity 1e-5 density 1.2", "needs keyword 'well'"),
    (FIX.split("drag/disperser ")[1] + " colour red", "unknown keyword 'colour'"),
    (FIX.split("drag/disperser ")[1].replace("law", "") + " law stokes", "keyword 'law' expects gidaspow, syamlal, bvk or difelice, got 'stokes'"),
    (FIX.split("drag/disperser ")[1].replace(f"duct {ZF}", "duct 0.001"), "keyword 'duct': the funnel top z = 0.001 m must lie below"),
])
def test_bad_input(tmp_path, args, msg):
    out = run(HEAD + "create_atoms 1 single 0 0 0.001 units box\nset atom 1 diameter 1e-4 density 2500\n"
              f"fix gas all drag/disperser {args}\nrun 0\n", tmp_path)
    assert out.returncode != 0
    assert f"fix gas drag/disperser: {msg}" in out.stdout, out.stdout[-2000:]
