"""The script of the runs that decide issue 15 (inputs/duct/verdict.sh) on a tiny duct: the
correct and the paper-literal run of 10 mg/s, alpha 100, their time series; run again, it skips
the runs that reached their end time and continues them to a later one."""
import csv
import subprocess

import pytest

from harness import ROOT

VERDICT = str(ROOT / "inputs/duct/verdict.sh")


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def test_verdict_script_runs_skips_and_continues(tmp_path):
    out = tmp_path / "v"
    p = subprocess.run([VERDICT, str(out), "tiny", "2"], capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    assert "2 runs in" in p.stdout and "0 failed" in p.stdout
    s = rows(out / "verdict_10mg.csv")
    steps = {(r["run []"], round(float(r["time [s]"]) * 1e4)): int(r["step [1]"]) for r in s}
    # dumps every 0.2 ms in both; the literal run at the paper's DEM step 1e-7 s takes half the steps
    assert steps == {("correct_m1e-5_i1_a100", 0): 0, ("correct_m1e-5_i1_a100", 2): 4000,
                     ("correct_m1e-5_i1_a100", 4): 8000, ("literal-all_m1e-5_i1_a100", 0): 0,
                     ("literal-all_m1e-5_i1_a100", 2): 2000, ("literal-all_m1e-5_i1_a100", 4): 4000}
    for f in ("verdict_10mg.png", "verdict_10mg_ypdf.png", "verdict_10mg_windows.csv", "verdict_10mg_ypdf.csv"):
        assert (out / f).stat().st_size > 300, f
    p = subprocess.run([VERDICT, str(out), "tiny", "2"], capture_output=True, text=True, timeout=600)
    assert p.returncode == 0 and p.stdout.count("finished before") == 2, p.stdout[-3000:]
    # to a later end time: both continue from their restart point at 0.45 ms
    p = subprocess.run([VERDICT, str(out), "tiny", "2", "6e-4"], capture_output=True, text=True, timeout=600)
    assert p.returncode == 0 and p.stdout.count("verdict: resume") == 2, p.stdout[-3000:]
    s = rows(out / "verdict_10mg.csv")
    for run in ("correct_m1e-5_i1_a100", "literal-all_m1e-5_i1_a100"):
        t = [float(r["time [s]"]) for r in s if r["run []"] == run]
        assert t == pytest.approx([0, 2e-4, 4e-4, 6e-4]), (run, t)


@pytest.mark.parametrize("args, message", [
    (["huge"], "stage 'huge'"), (["10mg", "0"], "JOBS '0'"), (["10mg", "2", "-1"], "end time '-1'"),
    (["10mg", "2", "0.05", "x"], "end time 'x'")])
def test_verdict_script_rejects_bad_arguments(tmp_path, args, message):
    p = subprocess.run([VERDICT, str(tmp_path / "v"), *args], capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and message in p.stderr, p.stderr
    assert not (tmp_path / "v").exists()
