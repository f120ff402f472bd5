"""Strict numbers on the command lines (cfd-coupler/tribocoupler/argtypes.py, the one parser): every
script of inputs/ and postproc/, the HIT gas, the coupler daemon, run-coupled.py, cfd-coupler's
tools and checks and the benches reject a number that is not one (1e) or not finite (nan, inf),
naming the command, the option and the value, with a non-zero exit."""
import argparse
import os
import re
import subprocess
import sys

import pytest

from harness import PY, ROOT

sys.path.insert(0, str(ROOT / "cfd-coupler"))
from tribocoupler.argtypes import finite, integer, number  # noqa: E402


def test_number_parses_strictly():
    assert finite("-2.5e-3") == -2.5e-3 and finite("7") == 7.0
    for bad in ("nan", "NaN", "inf", "-inf", "1e", "2x", "", "1,5"):
        with pytest.raises(argparse.ArgumentTypeError, match=re.escape(repr(bad))):
            finite(bad)
    assert number(float, 0, True)("1e-9") == 1e-9 and number(int, 4)("4") == 4 and integer("-3") == -3
    for kind, lo, strict, bad in ((float, 0, True, "0"), (float, 0, False, "-1e-300"), (int, 4, False, "3"),
                                  (int, None, False, "2.0"), (int, None, False, "nan")):
        with pytest.raises(argparse.ArgumentTypeError, match=re.escape(bad)):
            number(kind, lo, strict)(bad)


# (the command's name in its messages, the command line up to the option, the option)
SCRIPTS = [
    ("capsule_gas.py", ["inputs/disperser/capsule_gas.py", "CASE"], "--time"),
    ("capsule_gas.py", ["inputs/disperser/capsule_gas.py", "CASE"], "--dr"),
    ("residence.py", ["inputs/disperser/residence.py", "RUN"], "--times"),
    ("freeze_store.py", ["inputs/disperser/freeze_store.py", "SRC", "DST", "1e-3"], "t_end"),
    ("mesh_convergence.py", ["inputs/disperser/mesh_convergence.py", "OUT"], "--time"),
    ("scene.py figures", ["inputs/disperser/scene.py", "figures", "RUN", "-o", "X.png"], "--until"),
    ("disperser.py", ["inputs/disperser/disperser.py", "info"], "--timeout"),
    ("run.py", ["inputs/bidisperse/run.py", "OUT"], "--time"),
    ("inputs/turbulence/run.py", ["inputs/turbulence/run.py"], "--duration"),
    ("python3 -m tribopost dump2h5", ["-m", "tribopost", "dump2h5", "DUMP", "-o", "X.h5"], "--dt"),
    ("python3 -m tribopost disperser-table2", ["-m", "tribopost", "disperser-table2"], "--diameter"),
    ("hit run", ["cfd-coupler/hit/cli.py", "run", "--out", "X", "--t-end", "1"], "--nu"),
]


# the coupler's command lines and the benches (each value of nan, inf, 1e)
COUPLER = [
    ("tribocoupler", ["cfd-coupler/coupler/tribocoupler.py", "--endpoint", "ipc:///tmp/x"], "--interval"),
    ("tribocoupler", ["cfd-coupler/coupler/tribocoupler.py", "--endpoint", "ipc:///tmp/x"], "--dem-ranks"),
    ("run-coupled", ["cfd-coupler/run-coupled.py"], "--max-time"),
    ("duct_inlet.py", ["cfd-coupler/tools/duct_inlet.py"], "--umean"),
    ("resume_point.py", ["cfd-coupler/tools/resume_point.py"], "--dt"),
    ("check_results.py drag", ["cfd-coupler/tests/check_results.py", "drag", "CASE"], "--G"),
    ("hit_knobs.py", ["bench/hit_knobs.py"], "--t"),
    ("electro_accuracy.py", ["bench/electro_accuracy.py"], "--n"),
    ("disperser_hold_time.py", ["bench/disperser_hold_time.py", "OUT"], "--holds"),
]


@pytest.mark.parametrize("value", ["nan", "1e"])
@pytest.mark.parametrize("prog,cmd,opt", SCRIPTS, ids=[f"{c[0].split('/')[-1]}-{o}" for _, c, o in SCRIPTS])
def test_scripts_reject_bad_numbers(tmp_path, prog, cmd, opt, value):
    _rejects(tmp_path, prog, cmd, opt, value)


@pytest.mark.parametrize("value", ["nan", "inf", "1e"])
@pytest.mark.parametrize("prog,cmd,opt", COUPLER, ids=[f"{c[0].split('/')[-1]}-{o}" for _, c, o in COUPLER])
def test_coupler_and_benches_reject_bad_numbers(tmp_path, prog, cmd, opt, value):
    _rejects(tmp_path, prog, cmd, opt, value)


def _rejects(tmp_path, prog, cmd, opt, value):
    args = cmd + ([value] if not opt.startswith("-") else [opt, value])
    args = [str(ROOT / a) if a.endswith(".py") else a for a in args]
    env = dict(os.environ, PYTHONPATH=str(ROOT / "postproc"), MPLBACKEND="Agg")
    r = subprocess.run([PY] + args, capture_output=True, text=True, timeout=120, cwd=tmp_path, env=env)
    assert r.returncode == 2, r.stderr
    err = r.stderr.strip().splitlines()[-1]
    assert err.startswith(prog) and f"argument {opt}" in err and repr(value) in err, err
    assert not list(tmp_path.iterdir())


# the channel-ddt-eps case's voidfraction writer (run_solver_checks.sh runs it on a copy of the case)
PRESCRIBE = ["cfd-coupler/cases/channel-ddt-eps/prescribeVoidfraction.py", "CASE"]


@pytest.mark.parametrize("value", ["nan", "inf", "1e", ""])
@pytest.mark.parametrize("opt", ["--eps0", "--rate", "--dt", "--steps"])
def test_prescribe_voidfraction_rejects_bad_numbers(tmp_path, opt, value):
    _rejects(tmp_path, "prescribeVoidfraction.py", PRESCRIBE, opt, value)


def test_prescribe_voidfraction_writes_the_ramp_and_refuses_a_bad_one(tmp_path):
    """eps(t) = eps0 - rate t at t = k dt, k = 1..steps, in the case's time folders; a ramp that
    leaves (0, 1] is refused naming both options, and nothing is written."""
    cmd = [PY, str(ROOT / PRESCRIBE[0]), str(tmp_path / "case")]
    subprocess.run(cmd + ["--eps0", "0.9", "--rate", "2", "--dt", "0.1", "--steps", "4"], check=True, timeout=60)
    assert sorted(p.name for p in (tmp_path / "case").iterdir()) == ["0.1", "0.2", "0.3", "0.4"]
    for k in range(1, 5):
        text = (tmp_path / "case" / f"{0.1 * k:g}" / "voidfraction").read_text()
        v = float(re.search(r"internalField\s+uniform\s+(\S+);", text).group(1))
        assert v == pytest.approx(0.9 - 2 * 0.1 * k, abs=1e-15)
    r = subprocess.run(cmd + ["--eps0", "0.9", "--rate", "2", "--dt", "0.1", "--steps", "5"],
                       capture_output=True, text=True, timeout=60, cwd=tmp_path)
    err = r.stderr.strip().splitlines()[-1]
    assert r.returncode == 2 and "--eps0 0.9 --rate 2.0" in err and "not in (0, 1]" in err, err
    assert sorted(p.name for p in (tmp_path / "case").iterdir()) == ["0.1", "0.2", "0.3", "0.4"]
