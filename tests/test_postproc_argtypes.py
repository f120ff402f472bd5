"""Strict numbers on the command lines (postproc/tribopost/argtypes.py): every script of inputs/
and postproc/ and the HIT gas rejects a number that is not one (1e) or not finite (nan), naming
the command, the option and the value, with a non-zero exit."""
import argparse
import os
import re
import subprocess
import sys

import pytest

from harness import PY, ROOT

sys.path.insert(0, str(ROOT / "postproc"))
from tribopost.argtypes import finite, number  # noqa: E402


def test_number_parses_strictly():
    assert finite("-2.5e-3") == -2.5e-3 and finite("7") == 7.0
    for bad in ("nan", "NaN", "inf", "-inf", "1e", "2x", "", "1,5"):
        with pytest.raises(argparse.ArgumentTypeError, match=re.escape(repr(bad))):
            finite(bad)
    assert number(float, 0, True)("1e-9") == 1e-9 and number(int, 4)("4") == 4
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


@pytest.mark.parametrize("value", ["nan", "1e"])
@pytest.mark.parametrize("prog,cmd,opt", SCRIPTS, ids=[f"{c[0].split('/')[-1]}-{o}" for _, c, o in SCRIPTS])
def test_scripts_reject_bad_numbers(tmp_path, prog, cmd, opt, value):
    args = cmd + ([value] if not opt.startswith("-") else [opt, value])
    args = [str(ROOT / a) if a.endswith(".py") else a for a in args]
    env = dict(os.environ, PYTHONPATH=str(ROOT / "postproc"), MPLBACKEND="Agg")
    r = subprocess.run([PY] + args, capture_output=True, text=True, timeout=120, cwd=tmp_path, env=env)
    assert r.returncode == 2, r.stderr
    err = r.stderr.strip().splitlines()[-1]
    assert err.startswith(prog) and f"argument {opt}" in err and repr(value) in err, err
    assert not list(tmp_path.iterdir())
