"""The preflight (cfd-coupler/tribocoupler/preflight.py, docs/preflight.md): its numbers
against closed forms and independent integrations, and its verdicts on the scenes."""
import math
import subprocess
import sys

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from harness import PY, ROOT

sys.path.insert(0, str(ROOT / "cfd-coupler"))
from tribocoupler import preflight, scene as scenes  # noqa: E402

DUCT = ROOT / "inputs" / "duct" / "scene.toml"
BED = ROOT / "inputs" / "coupled-bed" / "scene.toml"
RUNNER = ROOT / "cfd-coupler" / "run-coupled.py"


def rows(path, *sets):
    return {r.name: r for r in preflight.check(scenes.load(path, list(sets)))}


def test_hertz_duration_against_the_integrated_impact():
    """t_c of the preflight = the time an elastic Hertz contact m x'' = -(4/3) E* sqrt(R*) x^1.5
    lasts, integrated numerically (duct particles, pair, 20 m/s)."""
    m, r, e = 0.5 * 1050 * math.pi / 6 * 60e-6 ** 3, 15e-6, 0.5 * 3e9 / (1 - 0.35 ** 2)
    k = 4.0 / 3.0 * e * math.sqrt(r)
    v0 = 20.0

    def rhs(t, y):
        return [y[1], -k * max(y[0], 0.0) ** 1.5 / m]
    out = solve_ivp(rhs, [0, 1e-6], [0.0, v0], events=lambda t, y: y[0] if t > 0 else 1.0,
                    rtol=1e-12, atol=1e-20, max_step=1e-10)
    t_int = out.t_events[0][-1]
    assert preflight.hertz_duration(m, r, e, v0) == pytest.approx(t_int, rel=2e-3)
    # linear spring: half a period
    assert preflight.hooke_duration(m, 1e4) == pytest.approx(math.pi * math.sqrt(m / 1e4), rel=1e-15)


@pytest.mark.parametrize("c", [0.0, 0.02, 0.2])
def test_damped_duration_against_the_integrated_spring_dashpot(c):
    """m x'' = -k x - c x' from x = 0 at 1 m/s, integrated: it leaves (x = 0 again) after
    hooke_duration * damping_stretch(e) with e the speed it leaves with (c = 0: e = 1)."""
    m, k = 1e-3, 1e2
    out = solve_ivp(lambda t, y: [y[1], (-k * y[0] - c * y[1]) / m], [0, 1.0], [0.0, 1.0],
                    events=lambda t, y: y[0] if t > 1e-6 else 1.0, rtol=1e-12, atol=1e-15)
    t_out, v_out = out.t_events[0][0], out.y_events[0][0][1]
    e = -v_out
    assert 0 < e <= 1 + 1e-9
    assert preflight.hooke_duration(m, k) * preflight.damping_stretch(min(e, 1.0)) == pytest.approx(t_out, rel=1e-8)


def test_restitution_error_is_the_measured_table():
    import csv
    with open(preflight.CONTACT_TABLE) as f:
        for r in csv.DictReader(f):
            n = preflight.steps_per_contact_bench(float(r["dt"]), r["kind"])
            assert preflight.restitution_error(n, r["kind"]) == pytest.approx(float(r["max_rel_error"]), rel=1e-9)


def test_duct_dt_1e7_is_refused_and_5e8_passes(tmp_path):
    bad = rows(DUCT, "dem.dt=1e-7")
    assert bad["DEM steps per particle-wall contact"].verdict == "refuse"
    assert bad["DEM steps per particle-particle contact"].verdict == "refuse"
    good = rows(DUCT)
    assert all(r.verdict in ("ok", "info") for r in good.values()), good
    # the refusal stops the run before anything starts, and names the check
    r = subprocess.run([PY, str(RUNNER), str(DUCT), "--dir", str(tmp_path), "--set", "dem.dt=1e-7"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 3 and "preflight refuses" in r.stderr and "particle-wall contact" in r.stderr
    assert not (tmp_path / "case").exists() and not (tmp_path / "dem.log").exists()


def test_neutral_powder_says_electrostatics_can_be_off():
    r = rows(DUCT, "effects.charging=none")["electrostatic / (weight or drag)"]
    assert "electrostatics can be off" in r.why and r.verdict == "warn"    # on, for nothing
    r = rows(DUCT, "effects.charging=none", "effects.electrostatics=none")["electrostatic / (weight or drag)"]
    assert "electrostatics can be off" in r.why and r.verdict == "ok"
    r = rows(DUCT, "effects.electrostatics=none")["electrostatic / (weight or drag)"]
    assert r.verdict == "warn" and "electrostatics matter but are off" in r.why


def test_numbers_against_closed_forms():
    s = scenes.load(DUCT)
    r = rows(DUCT)
    # Courant along the duct: u_max dt / dz
    assert r["CFD Courant number"].number == pytest.approx(20.962 * 1.5e-5 / 5e-4, rel=1e-3)
    # cell width / diameter
    assert r["cell width / particle diameter"].number == pytest.approx(2e-4 / 60e-6, rel=1e-3)
    # the image force at contact: q^2 / (4 pi eps0 d^2), q = sigma pi d^2
    q = 2.7e-5 * math.pi * 60e-6 ** 2
    f_im = q * q / (4 * math.pi * 8.8541878128e-12 * (60e-6) ** 2)
    assert f"{f_im:.3g} N" in r["electrostatic / (weight or drag)"].why
    # relaxation time: the Stokes limit for a tiny slip, and the terminal-speed balance
    tau = preflight.relaxation_time(s)
    tau_st = 1050 * 60e-6 ** 2 / (18 * 1.8e-5)
    vt = 9.81 * tau
    re = 1.29 * vt * 60e-6 / 1.8e-5
    assert tau == pytest.approx(tau_st / (1 + 0.15 * re ** 0.687), rel=1e-9)
    # mass loading from the mass rate: mdot / (rho_g u A) against the gas
    load = 1e-5 / (1050 * 10 * 4e-6) * 1050 / ((1 - 1e-5 / (1050 * 10 * 4e-6)) * 1.29)
    assert r["mass loading (particle / gas mass)"].number == pytest.approx(load, rel=1e-3)


def test_explicit_drag_interval_graded_by_the_measured_error():
    # the bed at an interval of 0.3 tau_p with explicit drag: 1.5 T / tau = 45 %: refused
    s = scenes.load(BED)
    tau = preflight.relaxation_time(s)
    T = 1e-4 * round(0.3 * tau / 1e-4)
    r = rows(BED, "coupling.force=explicit", f"coupling.interval={T!r}", "cfd.write_interval=0")
    row = r["coupling interval / particle relaxation time"]
    assert row.verdict == "refuse" and row.number == pytest.approx(T / tau, rel=1e-3)
    assert rows(BED)["coupling interval / particle relaxation time"].verdict == "ok"


def test_every_coupled_scene_prints_its_preflight(tmp_path):
    """The table is the first thing a coupled run prints (tiny duct run: tests/test_duct_scene.py)."""
    r = subprocess.run([PY, str(RUNNER), str(BED), "--dir", str(tmp_path), "--preflight-only"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and r.stdout.startswith("preflight: coupled-bed"), r.stdout
    assert "cell width / particle diameter" in r.stdout
