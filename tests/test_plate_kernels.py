"""The two-plate kernels (liggghts-plugin/src/electro/plate_green.h) on their own:
the C++ unit test and the mpmath reference (tests/unit/)."""
import re
import subprocess

from harness import ROOT


def test_plate_kernels_unit_and_mpmath(tmp_path):
    exe = tmp_path / "test_plate_green"
    subprocess.run(["g++", "-O2", "-std=c++17", "-o", str(exe), str(ROOT / "tests/unit/test_plate_green.cpp"),
                    "-I", str(ROOT / "liggghts-plugin/src")], check=True, timeout=300)
    out = subprocess.run([str(exe)], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stdout[-3000:]
    assert re.search(r"^\d+ passed, 0 failed$", out.stdout, re.M), out.stdout[-2000:]
    ref = subprocess.run(["/usr/bin/python3", str(ROOT / "tests/unit/plate_reference.py"), "check", str(exe)],
                         capture_output=True, text=True, timeout=600)
    assert ref.returncode == 0, ref.stdout[-3000:] + ref.stderr[-2000:]
    assert re.search(r"\d+ passed, 0 failed", ref.stdout), ref.stdout[-2000:]
