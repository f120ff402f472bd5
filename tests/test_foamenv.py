"""The OpenFOAM environment for Python (cfd-coupler/tribocoupler/foamenv.py) from the real
openfoam-env.sh: Debian's OpenFOAM v1912 and the project's solvers on PATH; without the solvers an
error (or, for meshing, the environment anyway); without OpenFOAM an error naming the script's
complaint."""
import os
import subprocess
import sys

import pytest

from harness import ROOT

sys.path.insert(0, str(ROOT / "cfd-coupler"))
from tribocoupler import foamenv  # noqa: E402
from test_coupling_cfd import openfoam_built  # noqa: E402,F401


@pytest.mark.usefixtures("openfoam_built")
def test_the_environment_runs_openfoam_and_the_solvers():
    env = foamenv.foam_env()
    assert env["WM_PROJECT_DIR"] == "/usr/share/openfoam" and env["WM_PROJECT_VERSION"] == "v1912"
    bin_ = env["TRIBO_OPENFOAM_BIN"]
    assert env["PATH"].split(":")[0] == bin_ and os.access(os.path.join(bin_, "triboRhoGasFoam"), os.X_OK)
    # the environment is one OpenFOAM's own tools accept: foamDictionary reads its controlDict
    r = subprocess.run(["foamDictionary", "-expand", "-entry", "DebugSwitches/fvSchemes",
                        os.path.join(env["FOAM_ETC"], "controlDict")], env=env, capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 0, r.stderr


def test_without_the_solvers(monkeypatch, tmp_path):
    monkeypatch.setenv("TRIBO_OPENFOAM_BUILD", str(tmp_path))
    with pytest.raises(foamenv.FoamEnvError, match="triboGasFoam missing") as e:
        foamenv.foam_env()
    assert str(e.value).count("setup-openfoam.sh") == 1, str(e.value)      # the script's own hint, once
    env = foamenv.foam_env(solvers=False)       # meshing needs only OpenFOAM's tools
    assert env["WM_PROJECT_DIR"] == "/usr/share/openfoam"


def test_without_openfoam(monkeypatch, tmp_path):
    monkeypatch.setenv("TRIBO_FOAM_PROJECT_DIR", str(tmp_path))
    for solvers in (True, False):
        with pytest.raises(foamenv.FoamEnvError, match="Debian OpenFOAM not found"):
            foamenv.foam_env(solvers=solvers)
