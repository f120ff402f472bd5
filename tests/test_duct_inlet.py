"""The duct paper's inlet profile (Table I) as an OpenFOAM inlet: closed forms
of laminar duct flow, and a real triboGasFoam run carrying exactly the mean
velocity times the section."""
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from harness import ROOT

sys.path.insert(0, str(ROOT / "cfd-coupler" / "tools"))
import duct_inlet  # noqa: E402

sys.path.insert(0, str(ROOT / "cfd-coupler"))
from tribocoupler import foamfield  # noqa: E402


def test_square_duct_closed_forms():
    a = b = 2e-3
    # u_max / u_mean of a square duct: 2.0962 (e.g. White, Viscous Fluid Flow, Table 3-3)
    assert abs(duct_inlet.duct_profile(a / 2, b / 2, a, b, 1.0) - 2.0962) < 2e-4
    # face averages over any partition integrate to the mean exactly
    for n in (1, 3, 8, 40):
        e = np.linspace(0, a, n + 1)
        X1, Y1 = np.meshgrid(e[:-1], e[:-1])
        X2, Y2 = np.meshgrid(e[1:], e[1:])
        v = duct_inlet.face_average(X1, X2, Y1, Y2, a, b, 10.0)
        assert abs(v.mean() - 10.0) < 1e-9
    # no slip on the walls
    assert abs(duct_inlet.duct_profile(0.0, b / 3, a, b, 1.0)) < 1e-12
    # a wide duct tends to plane Poiseuille flow, u_max / u_mean = 3/2
    assert abs(duct_inlet.duct_profile(a / 2, 0.005 * a, a, 0.01 * a, 1.0) - 1.5) < 0.02


def test_openfoam_case_carries_the_mean_flow(tmp_path):
    subprocess.run([str(ROOT / "cfd-coupler" / "setup-openfoam.sh")], check=True, timeout=900,
                   stdout=subprocess.DEVNULL)
    case = tmp_path / "duct"
    shutil.copytree(ROOT / "cfd-coupler" / "cases" / "duct-inlet", case)
    env = f". {ROOT / 'cfd-coupler' / 'openfoam-env.sh'} && cd {case}"
    subprocess.run(["bash", "-c", f"{env} && blockMesh > log.blockMesh 2>&1"], check=True, timeout=120)
    out = subprocess.run(["/usr/bin/python3", str(ROOT / "cfd-coupler/tools/duct_inlet.py"), str(case),
                          "--umean", "10"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "area-weighted mean 10 m/s" in out.stdout
    subprocess.run(["bash", "-c", f"{env} && triboGasFoam > log.run 2>&1"], check=True, timeout=300)
    vals = np.array(foamfield.boundary(case / "5e-05" / "phi")["outlet"].value.rows)[:, 0]
    assert abs(vals.sum() - 10.0 * 2e-3 * 2e-3) < 1e-9 * 10.0 * 4e-6   # continuity: U_mean A
    with pytest.raises(SystemExit):
        duct_inlet.main([str(case), "--umean", "-1"])
