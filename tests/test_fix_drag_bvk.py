"""fix drag/bvk on real liggghts-tribo runs: the force against the printed Beetstra-van der
Hoef-Kuipers formula written out here, its Stokes limit, a terminal settling velocity solved here
independently, the per-type sums, input errors."""
import math

import pytest
from scipy.optimize import brentq

from harness import box_head, run

MU, RHOG = 19.1e-6, 1.29

BASE = box_head("0 0.01 0 0.01 0 0.01", 2, "1e-4 bin", boundary="p p p", charge=False, delay0=False) + """fix m1 all property/global youngsModulus peratomtype 5e7 5e7
fix m2 all property/global poissonsRatio peratomtype 0.3 0.3
fix m3 all property/global coefficientRestitution peratomtypepair 2 1 1 1 1
fix m4 all property/global coefficientFriction peratomtypepair 2 0 0 0 0
pair_style gran model hertz tangential no_history
pair_coeff * *
create_atoms 1 single 0.002 0.002 0.002
create_atoms 2 single 0.007 0.007 0.007
set atom 1 diameter 388e-6 density 1290
set atom 2 diameter 776e-6 density 1290
velocity all set {vx} {vy} {vz}
timestep {dt}
fix integr all nve/sphere
{extra}
fix drag all drag/bvk {drag}
thermo_style custom step f_drag[1] f_drag[2] f_drag[3] f_drag[4] f_drag[5] f_drag[6]
thermo_modify format float %.17g
thermo {every}
dump d all custom {every} dump.f id type vx vy vz fx fy fz
dump_modify d format "%d %d %.17g %.17g %.17g %.17g %.17g %.17g"
run {nsteps}
"""


def bvk_by_hand(phi, re, y):
    """Beetstra, van der Hoef & Kuipers (2007), F(phi, Re) and the polydisperse factor, as printed."""
    eps = 1 - phi
    f_low = 10 * phi / eps ** 2 + eps ** 2 * (1 + 1.5 * math.sqrt(phi))
    f_re = 0.413 * re / (24 * eps ** 2) * (1 / eps + 3 * eps * phi + 8.4 * re ** -0.343) / \
        (1 + 10 ** (3 * phi) * re ** (-(1 + 4 * phi) / 2))
    return (f_low + f_re) * (eps * y + phi * y ** 2 + 0.064 * eps * y ** 3)


def _run(tmp_path, v, phi, dmean, dt=1e-6, nsteps=0, every=1, extra="", ug=(0, 0, 0)):
    drag = f"gas_velocity {ug[0]} {ug[1]} {ug[2]} viscosity {MU} density {RHOG} phi {phi} dmean {dmean}"
    out = run(BASE.format(vx=v[0], vy=v[1], vz=v[2], dt=dt, extra=extra, drag=drag, nsteps=nsteps,
                          every=every), tmp_path)
    assert out.returncode == 0, out.stdout[-3000:]
    return out


@pytest.mark.parametrize("phi", [0.1, 0.3])
def test_force_matches_the_printed_formula(tmp_path, phi):
    dmean = 500e-6
    v = (0.3, -0.4, 1.2)                     # particle velocity; gas moving at ug
    ug = (0.1, 0.0, -0.5)
    out = _run(tmp_path, v, phi, dmean, ug=ug)
    d = out.dump("dump.f")
    slip = [ug[k] - v[k] for k in range(3)]
    s = math.sqrt(sum(c * c for c in slip))
    for i, diam in enumerate((388e-6, 776e-6)):
        re = RHOG * (1 - phi) * s * dmean / MU
        c = 3 * math.pi * MU * diam * (1 - phi) * bvk_by_hand(phi, re, diam / dmean)
        for k, col in enumerate(("fx", "fy", "fz")):
            assert d[col][i] == pytest.approx(c * slip[k], rel=1e-12)
    # global vector: the force on each type
    row = out.thermo()[0]
    assert row["drag[3]"] == pytest.approx(d["fz"][0], rel=1e-12)
    assert row["drag[6]"] == pytest.approx(d["fz"][1], rel=1e-12)


def test_stokes_limit(tmp_path):
    # phi = 0, Re ~ 1e-6: F -> 1; the polydisperse factor at y = 1 is 1 + 0.064 (MFIX's reading of
    # Beetstra et al., docs/fix_drag_bvk.md), so the force is 1.064 x Stokes
    out = _run(tmp_path, (0, 0, 1e-6), 0.0, 388e-6)
    d = out.dump("dump.f")
    stokes = -3 * math.pi * MU * 388e-6 * 1e-6
    assert d["fz"][0] == pytest.approx(stokes * 1.064, rel=1e-3)


def test_terminal_settling_velocity(tmp_path):
    """One 388 um particle of 1290 kg/m^3 settling under g in gas at rest, phi = 0.1 in the law:
    m g = 3 pi mu d (1-phi) F_i(Re) v_t, solved here by root finding; after 3 s (~23 relaxation
    times v_t/g) the particle moves at v_t."""
    phi, d, dmean = 0.1, 388e-6, 388e-6
    m = 1290 * math.pi / 6 * d ** 3

    def balance(vt):
        re = RHOG * (1 - phi) * vt * dmean / MU
        return 3 * math.pi * MU * d * (1 - phi) * bvk_by_hand(phi, re, 1.0) * vt - m * 9.81

    vt = brentq(balance, 1e-6, 10.0, xtol=1e-14)
    out = _run(tmp_path, (0, 0, 0), phi, dmean, dt=1e-4, nsteps=30000, every=30000,
               extra="fix grav all gravity 9.81 vector 0 0 -1")
    d_ = out.dump("dump.f")
    assert vt > 0.1
    assert -d_["vz"][0] == pytest.approx(vt, rel=1e-6)


@pytest.mark.parametrize("args,msg", [
    ("viscosity 0 density 1.29 phi 0.1 dmean 5e-4", "viscosity"),
    ("viscosity 1e-5 density 1.29 phi 1.0 dmean 5e-4", "phi"),
    ("viscosity 1e-5 density 1.29 phi 0.1", "dmean"),
    ("viscosity 1e-5 density 1.29 phi 0.1 dmean 5e-4 colour red", "unknown keyword 'colour' (followed by 'red')"),
    ("viscosity 1e-5x density 1.29 phi 0.1 dmean 5e-4", "keyword 'viscosity' expects a finite number, got '1e-5x'"),
    ("viscosity 1e-5 density 1.29 phi 0.1 dmean 5e-4 gas_velocity 1 2", "keyword 'gas_velocity' expects 3 value(s), got 2"),
    ("gas_velocity 1 2 viscosity 1e-5 density 1.29 phi 0.1 dmean 5e-4", "gas_velocity"),
])
def test_input_errors(tmp_path, args, msg):
    script = BASE.format(vx=0, vy=0, vz=0, dt=1e-6, extra="", drag=args, nsteps=1, every=1)
    out = run(script, tmp_path, timeout=60)
    assert out.returncode != 0
    # one message names the command, the keyword and the value
    assert any("drag/bvk:" in l and msg in l for l in out.stdout.splitlines()), out.stdout[-2000:]
