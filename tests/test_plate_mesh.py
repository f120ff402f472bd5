"""The mesh far field of two plates (liggghts-plugin/src/electro/plate_mesh.h) on its own: its split
kernel against K0 and an independent quadrature, and mesh + direct part against every pair of the
converged kernel for random charges in a bounded and in a periodic strip (tests/unit/test_plate_mesh.cpp)."""
import re
import subprocess

from harness import ROOT


def test_plate_mesh_unit(tmp_path):
    exe = tmp_path / "test_plate_mesh"
    subprocess.run(["g++", "-O2", "-std=c++17", "-Wall", "-Werror", "-o", str(exe),
                    str(ROOT / "tests/unit/test_plate_mesh.cpp"), "-I", str(ROOT / "liggghts-plugin/src"),
                    "-lfftw3"], check=True, timeout=300)
    out = subprocess.run([str(exe)], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stdout[-3000:]
    assert re.search(r"^\d+ passed, 0 failed$", out.stdout, re.M), out.stdout[-2000:]
