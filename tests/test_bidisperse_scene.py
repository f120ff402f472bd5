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


def test_figures_from_two_studies(tmp_path):
    """--figures-from merges a uniform-gas and a coupled results.csv: errors.md has the Fig. 5
    statistics per gas (hand-computed: |-150/-100 - 1| = 50 %, |-110/-100 - 1| = 10 %), ratio.csv
    the x_s = 0.3 cases with the paper's means, and the PNGs."""
    cols = ("case,phi,seed,n_s,n_l,T_s,T_l,g,gstar,chi_eq215,chi_meas,f_meas,f_err,f_eq213,f_eq51,f_eq52,"
            "nu_meas,nu_err,nu_eq214,ratio_pp_gas,l_s_over_dsl,g_local_over_g,f_eq213_local,f_eq49,"
            "x_s,size_ratio,re_p,Fc_meas,Fc_eq213,nu_norm_meas,nu_norm_eq214,coupled,loop_s")
    row = "1,0.1,10007,10,10,1e-3,1e-4,0.05,0.4,1.27,1.25,-100,1,{f213},-105,-40,50,1,{nu},0.3,1,0.8,-95,-90,0.3,2.0,70,1,{Fc},2,2.1,{c},100"
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    a.write_text(cols + "\n" + row.format(f213=-150, nu=55, Fc=1.5, c=0) + "\n")
    b.write_text(cols + "\n" + row.format(f213=-110, nu=50, Fc=1.1, c=1) + "\n")
    p = subprocess.run([PY, str(RUN), str(tmp_path / "fig"), "--figures-from", f"{a},{b}"],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    err = (tmp_path / "fig" / "errors.md").read_text()
    assert "| uniform | Eq. 2.13, <g> | 50% | 50% | 1 |" in err
    assert "| coupled | Eq. 2.13, <g> | 10% | 10% | 1 |" in err
    assert "| uniform | Eq. 2.14 (frequency) | 10% | 10% | 1 |" in err
    ratio = list(csv.DictReader(open(tmp_path / "fig" / "ratio.csv")))
    assert [(r["coupled"], r["paper_mean"]) for r in ratio] == [("0", "0.37"), ("1", "0.37")]
    for png in ("results.png", "fig1.png", "ratio.png"):
        assert (tmp_path / "fig" / png).read_bytes()[:8] == PNG_MAGIC
