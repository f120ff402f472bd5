"""The environment of Debian's OpenFOAM v1912 and the project's solvers, as a dict for subprocess:
the variables `cfd-coupler/openfoam-env.sh` sets (the one place that knows them), read back by
sourcing it in bash.  Every Python part that needs that environment as a dict takes it from here
(`cfd-coupler/run-coupled.py`, the disperser's meshing); shell lines in the tests source the script
themselves.
"""
import subprocess
from pathlib import Path

ENV_SH = Path(__file__).resolve().parent.parent / "openfoam-env.sh"


class FoamEnvError(RuntimeError):
    """openfoam-env.sh failed (with its own message) or set no WM_PROJECT_DIR."""


def foam_env(solvers=True, timeout=30):
    """The environment after sourcing openfoam-env.sh.  solvers: the project's solvers must be built
    (the script's own check); False for OpenFOAM's tools alone (blockMesh, snappyHexMesh,
    postProcess), where only Debian's OpenFOAM must be found (WM_PROJECT_DIR).  Raises
    FoamEnvError with the script's message."""
    script = f"unset WM_PROJECT_DIR; . '{ENV_SH}' >&2; rc=$?; env -0; exit $rc"
    try:
        r = subprocess.run(["bash", "-c", script], capture_output=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        raise FoamEnvError(f"sourcing {ENV_SH} took more than {timeout} s") from None
    env = {}
    for item in r.stdout.split(b"\0"):
        if b"=" in item:
            k, v = item.split(b"=", 1)
            env[k.decode()] = v.decode(errors="replace")
    msg = r.stderr.decode(errors="replace").strip()
    if "WM_PROJECT_DIR" not in env or (solvers and r.returncode != 0):
        hint = "" if "setup-openfoam.sh" in msg else f" (run {ENV_SH.parent / 'setup-openfoam.sh'})"
        raise FoamEnvError(f"the OpenFOAM environment ({ENV_SH}) is not ready: {msg or 'no WM_PROJECT_DIR'}{hint}")
    return env
