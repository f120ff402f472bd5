"""The bidisperse scene (inputs/bidisperse/run.py) on a tiny version of Table 2's case 1 (uniform gas,
and coupled to triboGasFoam): it runs, writes its tables and figures, and what it measures has the
physics' signs and balances."""
import csv
import math
import subprocess

import pytest

from harness import DRIVER, PNG_MAGIC, PY, ROOT

RUN = ROOT / "inputs" / "bidisperse" / "run.py"


@pytest.mark.parametrize("extra", [[], ["--lubrication"], ["--coupled"]], ids=["plain", "lubrication", "coupled"])
def test_tiny_case_runs_and_is_physical(tmp_path, extra):
    # box 3.84 mm (56 small + 16 large spheres), 0.06 s: long enough for the species to separate
    p = subprocess.run([PY, str(RUN), str(tmp_path), "--cases", "1", "--time", "0.06", "--transient", "0.03",
                        "--windows", "3", "--every", "1000", "--box-factor", "1", "--driver", DRIVER, *extra],
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-2000:]
    rows = list(csv.DictReader(open(tmp_path / "results.csv")))
    assert len(rows) == 1
    r = rows[0]
    assert (int(r["n_s"]), int(r["n_l"])) == (56, 16)
    # Eq. 2.15 for phi_s = 0.03, phi_l = 0.07 of the actual counts (Table 2: 1/0.9 + 0.13/0.81 = 1.272)
    assert float(r["chi_eq215"]) == pytest.approx(1.272, abs=0.01)
    # the large spheres settle faster: <g> = u_s - u_l > 0 along z, the drag on the small ones is
    # downward, and every relation agrees on the sign
    assert float(r["g"]) > 0
    for key in ("f_meas", "f_eq213", "f_eq51", "f_eq52"):
        assert float(r[key]) < 0, (key, r)
    assert float(r["nu_meas"]) > 0 and float(r["nu_eq214"]) > 0
    assert (tmp_path / "results.md").read_text().count("\n") == 3
    for png in ("results.png", "fig1.png", "ratio.png"):
        assert (tmp_path / png).read_bytes()[:8] == PNG_MAGIC
    assert float(r["size_ratio"]) == pytest.approx(2.0, abs=0.01) and float(r["re_p"]) > 0
    if extra == ["--coupled"]:
        # the gas of triboGasFoam: the driving gradient is upward and below its steady value
        # phi (rho_p - rho_g) g / rho_g (the particles are still accelerating at 0.06 s)
        import re
        log = (tmp_path / "case1-s10007" / "cfd.log").read_text()
        A = [float(x) for x in re.findall(r"driving gradient (\S+) m/s", log)]
        assert 0 < A[-1] < 0.1 * (1290 - 1.29) * 9.81 / 1.29


@pytest.mark.parametrize("args,msg", [
    (["--cases", "99"], "no case 99"),
    (["--cases", "one"], "comma-separated integers"),
    (["--time", "0.1", "--transient", "0.2"], "--transient"),
    (["--windows", "1"], "--windows"),
    (["--jobs", "0"], "--jobs"),
    (["--coupled", "--lubrication"], "--lubrication"),
])
def test_bad_arguments(tmp_path, args, msg):
    p = subprocess.run([PY, str(RUN), str(tmp_path), *args], capture_output=True, text=True, timeout=60)
    assert p.returncode != 0
    assert msg in p.stderr, p.stderr
