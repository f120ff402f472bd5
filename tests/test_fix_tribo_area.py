"""fix tribo/area (duct paper, Eqs. 21-25) and the per-collision event log."""
import math
import re

import h5py
import numpy as np
import pytest

from harness import rel, run
from test_fix_tribo_condenser import (GLASS, HEAD, LACTOSE, STEEL, bounce_script, box_run, materials,
                            sequence, two_sphere_script)

SIGMA = 2.7e-5


def eq24_area(m_i, m_j, R_i, R_j, E_i, nu_i, E_j, nu_j, vn):
    """Eq. 24 with the definitions of Eq. 25, written as printed (E_ij with 4/3)."""
    m = 1 / (1 / m_i + (1 / m_j if m_j else 0))
    R = 1 / (1 / R_i + (1 / R_j if R_j else 0))
    E = 4 / 3 / ((1 - nu_i ** 2) / E_i + (1 - nu_j ** 2) / E_j)
    return math.pi * (5 * m * R ** 2 / (4 * E)) ** 0.4 * vn ** 0.8


def area_fix(alpha, log=""):
    return (f"fix tc all tribo/area alpha {alpha} sigma {SIGMA} {SIGMA} "
            f"wall w1 sign -1 1 wall w2 sign -1 1 {log}")


def wall_area(R=50e-6, v=10.0):
    m = GLASS["rho"] * 4 / 3 * math.pi * R ** 3
    return eq24_area(m, 0, R, 0, GLASS["E"], GLASS["nu"], STEEL["E"], STEEL["nu"], v)


def test_repeated_impacts_charge_fresh_area(tmp_path):
    alpha, R = 30.0, 50e-6
    out = run(bounce_script(None, fix=area_fix(alpha, "log ev.h5 log_every 100")), tmp_path)
    assert out.returncode == 0, out.stdout[-3000:]
    seq = sequence(out.thermo())
    assert max(seq) == 20
    Ap = 4 * math.pi * R ** 2
    Ac = wall_area(R)
    for n in range(1, 21):
        a_n = Ap * (1 - (1 - alpha * Ac / Ap) ** n)
        assert rel(seq[n], -SIGMA * a_n) < 1e-9, (n, seq[n], -SIGMA * a_n)
    # the log: exactly one record per collision, with the Eq. 24 area
    with h5py.File(tmp_path / "ev.h5") as f:
        ev = f["events"]
        assert len(ev["id"]) == 20
        assert set(ev["wall"][:]) == {0, 1} and set(ev["partner"][:]) == {-1}
        assert np.allclose(ev["area"][:], Ac, rtol=1e-12)
        assert np.allclose(ev["vn"][:], 10.0, rtol=1e-12)
        assert ev["area"].attrs["units"] in (b"m^2", "m^2")
        assert ev["dq"].attrs["units"] in (b"C", "C")
        # dq is charge moved from the particle to the wall: sum equals -(particle charge)
        assert rel(-ev["dq"][:].sum(), seq[20]) < 1e-12
        qb = ev["q_before"][:]
        assert qb[0] == 0.0 and rel(qb[-1], seq[19]) < 1e-12
        assert list(f.attrs["walls"]) in ([b"w1", b"w2"], ["w1", "w2"])


def test_q_sat_for_duct_particles(tmp_path):
    """Table III: D = 60 um, sigma_sat = 2.7e-5 C/m^2 -> q_sat = 3.05e-13 C."""
    script = bounce_script(None, R=30e-6, impacts=1, fix=area_fix(30.0))
    out = run(script, tmp_path)
    assert out.returncode == 0, out.stdout[-3000:]
    qsat = float(re.search(r"type 1: q_sat = sigma_sat A_p = (\S+) C", out.stdout).group(1))
    assert rel(qsat, SIGMA * math.pi * 60e-6 ** 2) < 1e-9
    assert round(qsat, 15) == 3.05e-13


def test_one_impact_larger_than_the_particle_is_bounded(tmp_path):
    """alpha A_c > A_p in one impact: A_charged stops at A_p, q at q_sat."""
    R = 50e-6
    Ap = 4 * math.pi * R ** 2
    alpha = 5 * Ap / wall_area(R)
    script = bounce_script(None, impacts=4, fix=area_fix(alpha))
    script = script.replace("thermo_style custom step", "compute ac all reduce sum f_tc[3]\n"
                            "thermo_style custom step c_ac")
    out = run(script, tmp_path)
    assert out.returncode == 0, out.stdout[-3000:]
    rows = out.thermo()
    assert max(r["ac"] for r in rows) <= Ap * (1 + 1e-15)
    seq = sequence(rows)
    for n in range(1, 5):
        assert rel(seq[n], -SIGMA * Ap) < 1e-12


def test_pair_hertz_area_and_log(tmp_path):
    """A particle-particle collision: the logged area is Eq. 24 for the pair; with
    pair charging and a sign the charge moved is sigma A_c* of the fresher side."""
    R1, R2, v = 50e-6, 40e-6, 1.0
    script = two_sphere_script(0.0, 0.0, R1, R2, v)
    script = re.sub(r"fix tc all tribo/condenser .*\n",
                    f"fix tc all tribo/area alpha 10 sigma {SIGMA} {SIGMA} {SIGMA} pair yes "
                    "pair_sign 1 2 -1 log ev.h5\n", script)
    out = run(script, tmp_path)
    assert out.returncode == 0, out.stdout[-3000:]
    m1 = GLASS["rho"] * 4 / 3 * math.pi * R1 ** 3
    m2 = LACTOSE["rho"] * 4 / 3 * math.pi * R2 ** 3
    Ac = eq24_area(m1, m2, R1, R2, GLASS["E"], GLASS["nu"], LACTOSE["E"], LACTOSE["nu"], 2 * v)
    with h5py.File(tmp_path / "ev.h5") as f:
        ev = f["events"]
        assert len(ev["id"]) == 1
        assert ev["id"][0] == 1 and ev["partner"][0] == 2 and ev["wall"][0] == -1
        assert rel(ev["area"][0], Ac) < 1e-12
        assert rel(ev["vn"][0], 2 * v) < 1e-12
    d = out.dump("dump.pp")
    dq = SIGMA * 10 * Ac                      # both fresh: min(sigma A*_1, sigma A*_2)
    assert rel(d["q"][0], -dq) < 1e-9 and rel(d["q"][1], dq) < 1e-9


def test_persisting_contact_logs_nothing(tmp_path):
    from test_fix_tribo_condenser import resting_script
    fix = f"fix tc all tribo/area alpha 30 sigma {SIGMA} {SIGMA} wall w1 sign -1 1 log ev.h5 log_every 1000"
    out = run(resting_script(fix, steps=30000), tmp_path)
    assert out.returncode == 0, out.stdout[-3000:]
    with h5py.File(tmp_path / "ev.h5") as f:
        assert len(f["events"]["id"]) == 0
    assert all(r["q1"] == 0.0 for r in out.thermo())


def test_log_survives_a_crash(tmp_path):
    """A run killed mid-way (SIGKILL, the file never closed) leaves a readable log holding every
    record up to the last flush: the script kills its own process at step 55000 (about 25
    impacts; `run ... every` with `shell 'kill -KILL $PPID'`, after the flush that ends the run's
    chunk), so the test does not depend on timing, and the log equals, record for record, the
    log of the same steps in a run that ended normally.  Between flushes the records are only in
    memory (the file is not touched), so the file of a kill between flushes is this one."""
    import subprocess
    from harness import DRIVER
    script = bounce_script(None, impacts=2000, fix=area_fix(1.0, "log ev.h5 log_every 200"))
    head, last = script.rstrip("\n").rsplit("\n", 1)
    assert last.startswith("run ")
    logs = {}
    for name, run_cmd in (("killed", "run 110000 every 55000 \"shell 'kill -KILL $PPID'\""), ("ended", "run 55000")):
        d = tmp_path / name
        d.mkdir()
        (d / "in.test").write_text(head + "\n" + run_cmd + "\n")
        p = subprocess.run([DRIVER, "-in", "in.test", "-log", "none", "-echo", "none"], cwd=d,
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=300)
        with h5py.File(d / "ev.h5") as f:
            logs[name] = {k: f["events"][k][:] for k in f["events"]}
        logs[name + "_rc"] = p.returncode
    assert logs["killed_rc"] == -9 and logs["ended_rc"] == 0       # killed, not finished
    a, b = logs["killed"], logs["ended"]
    assert len(a["id"]) == len(b["id"]) >= 20, len(a["id"])   # measured 25
    for k in b:
        assert np.array_equal(a[k], b[k]), k
    assert np.all(np.diff(a["step"]) > 0) and a["step"][-1] <= 55000
