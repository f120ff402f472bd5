"""tribopost.disperser: Table 2 of the disperser paper (Eqs. 20-22) from the materials table,
k of Eq. 28 and q_eq of Eq. 24, checked against the paper's printed numbers; the scene
analyses (Figs. 5, 7, 8, 9b, 11, Tables 4-6) on hand-made data with hand-computed answers.

Run: PYTHONPATH=postproc /usr/bin/python3 -m pytest -q tests/test_postproc_disperser.py
"""
import math
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "postproc"))

from tribopost import disperser as DP  # noqa: E402
from tribopost.output import read_csv  # noqa: E402
from harness import tribopost_cli as cli  # noqa: E402

# Table 2 as printed: S_m p-p, p-w (um^2), K_n p-p, p-w (kN/m), 109 um at 10 m/s
PAPER_TABLE2 = {"glass": (60, 118, 170, 360), "aspirin": (116, 206, 25, 65), "alpha_lm": (83, 152, 55, 135)}


def test_table2_matches_the_paper():
    """Every entry within the paper's rounding (2-3 significant figures: 2.5 %; the A-LM p-w area
    152 printed, 150.5 from Eqs. 20 and 22 with Table 1: 1 %)."""
    rows = {r[0]: r for r in DP.table2(diameter=109e-6, v=10.0)}
    assert set(rows) == set(PAPER_TABLE2)
    for key, (spp, spw, kpp, kpw) in PAPER_TABLE2.items():
        _, _, Spp, Spw, Kpp, Kpw = rows[key]
        for ours, paper, scale in ((Spp, spp, 1e-12), (Spw, spw, 1e-12), (Kpp, kpp, 1e3), (Kpw, kpw, 1e3)):
            assert ours / scale == pytest.approx(paper, rel=0.025), (key, ours / scale, paper)


def test_linear_area_equals_hertz_area():
    """The matching criterion itself: with K of Eqs. 21/22 the linear model's largest area
    (Eq. 20, left) equals Hertz's (Eq. 20, right) at the matching speed, and not at another."""
    t = DP.load_materials()
    for mat in t["materials"].values():
        for d in mat["diameters"]:
            R, m = d / 2, DP.sphere_mass(d, mat["density"])
            c = DP.contact_parameters(mat, t["wall"], d, 10.0)
            assert c["S_pp"] == pytest.approx(DP.hertz_area(R / 2, m / 2, c["E_pp"], 10.0), rel=1e-12)
            assert c["S_pw"] == pytest.approx(DP.hertz_area(R, m, c["E_pw"], 10.0), rel=1e-12)
            # the p-w Hertz form of Eq. 20 as printed: pi R^2 (5 pi rho v^2/(4 E_eq))^(2/5)
            printed = math.pi * R ** 2 * (5 * math.pi * mat["density"] * 100.0 / (4 * c["E_pw"])) ** 0.4
            assert c["S_pw"] == pytest.approx(printed, rel=1e-12)
            # a linear spring has S ~ v, Hertz S ~ v^(4/5): they differ at 20 m/s by 2^(1/5)
            assert DP.linear_area(R, m, c["K_pw"], 20.0) / DP.hertz_area(R, m, c["E_pw"], 20.0) == \
                pytest.approx(2 ** 0.2, rel=1e-12)


def test_charging_coefficient_and_equilibrium_charge():
    """Section 3.2: glass on AISI 316 at 10 m/s, n_c = 7.5: k = 1.4e-3 C m^-2 V^-1 (printed to two
    figures) and dq_0/S_m = k (5.32 - 5.05) V = 3.78e-4 C/m^2 with the printed k.  q_eq (Eq. 24)
    by hand: 4 pi eps0 (54.5 um)^2 0.27 V/(2 x 130 nm) = 3.44e-13 C, negative."""
    t = DP.load_materials()
    glass = t["materials"]["glass"]
    k = DP.charging_coefficient(glass, t["wall"], t["charging"])
    assert k == pytest.approx(1.4e-3, rel=0.04)
    assert k == pytest.approx(1.44e-3, rel=0.005)     # docs/fix_tribo_condenser.md
    q = DP.equilibrium_charge(glass, t["wall"], t["charging"], 109e-6)
    assert q == pytest.approx(-4 * math.pi * 8.8541878128e-12 * 54.5e-6 ** 2 * 0.27 / 260e-9, rel=1e-9)
    assert q == pytest.approx(-3.44e-13, rel=2e-3)
    # aspirin and A-LM charge more (work function), all negative against steel
    for key in ("alpha_lm", "aspirin"):
        assert DP.equilibrium_charge(t["materials"][key], t["wall"], t["charging"], 109e-6) < q


def test_table3_counts():
    t = DP.load_materials()
    assert DP.sample_particles(t, 109e-6, 1) == 343 == 7 ** 3
    assert DP.sample_particles(t, 78e-6, 1) == 1331 == 11 ** 3
    assert DP.sample_particles(t, 53e-6, 7) == 43928
    with pytest.raises(DP.MaterialsError, match="2 mm"):
        DP.sample_particles(t, 109e-6, 2)
    with pytest.raises(DP.MaterialsError, match="60 um"):
        DP.sample_particles(t, 60e-6, 1)


def test_materials_file_is_checked(tmp_path):
    text = DP.MATERIALS_FILE.read_text()
    bad = tmp_path / "m.toml"
    bad.write_text(text.replace("youngs_modulus = 7.2e9", "youngs_modulus = -7.2e9"))
    with pytest.raises(DP.MaterialsError, match=r"materials.aspirin\] youngs_modulus = -7200000000.0"):
        DP.load_materials(bad)
    bad.write_text(text.replace("work_function = 5.05", "work_function = 5.05\ncolour = 1"))
    with pytest.raises(DP.MaterialsError, match=r"\[wall\]: unknown colour"):
        DP.load_materials(bad)


def test_table2_command_line(tmp_path):
    p = cli("disperser-table2", "-o", tmp_path / "t2.csv")
    assert "| glass ballotini | 60.2 | 117.8 | 171.7 | 358.3 |" in p.stdout
    cols, units = read_csv(tmp_path / "t2.csv")
    assert units["K_pw"] == "N/m" and list(cols["material"]) == ["glass", "alpha_lm", "aspirin"]
    # another speed: K ~ v^(2/5)
    p = cli("disperser-table2", "--speed", "20", "-o", tmp_path / "t20.csv")
    c20, _ = read_csv(tmp_path / "t20.csv")
    assert c20["K_pw"][0] / cols["K_pw"][0] == pytest.approx(2 ** 0.4, rel=1e-12)
    p = cli("disperser-table2", "--materials", tmp_path / "nope.toml", check=False)
    assert p.returncode == 1 and "nope.toml" in p.stderr


# --------------------------------------------------------------------------- the scene analyses


def _log():
    """Four events, by hand: t = 1, 2, 3, 4 (s)
    1. particle 1 hits wall 0: dq = 1 (to the wall), q1: 0 -> -1
    2. particles 1, 2 collide: dq = -0.5 (from 1 to 2), q1: -1 -> -0.5, q2: 0 -> -0.5
    3. particle 2 hits wall 1: dq = 0.25, q2: -0.5 -> -0.75
    4. particle 3 hits wall 0 (speed 4): dq = 2, q3: 0 -> -2"""
    import numpy as np
    return {"time": np.array([1.0, 2.0, 3.0, 4.0]), "id": np.array([1, 1, 2, 3]),
            "partner": np.array([-1, 2, -1, -1]), "wall": np.array([0, -1, 1, 0]),
            "vn": np.array([2.0, 1.0, 6.0, 4.0]), "dq": np.array([1.0, -0.5, 0.25, 2.0]),
            "q_before": np.array([0.0, -1.0, -0.5, 0.0]), "q_partner_before": np.array([0.0, 0.0, 0.0, 0.0])}


def test_cumulative_charge_and_final_charges():
    import numpy as np
    from tribopost import disperser_figures as F
    L = _log()
    t, Q = F.cumulative_wall_charge(L["time"][::-1], L["wall"][::-1], L["dq"][::-1])   # any order
    assert t.tolist() == [1.0, 3.0, 4.0] and Q.tolist() == [-1.0, -1.25, -3.25]
    q = F.final_sample_charges(np.array([1, 2, 3, 4]), L["id"], L["partner"], L["dq"], L["q_before"],
                               L["q_partner_before"])
    assert q.tolist() == [-0.5, -0.75, -2.0, 0.0]                  # particle 4: no event, 0
    assert q.sum() == Q[-1]                                          # pair events conserve
    st, fr = F.fraction_inside([0, 10, 20], [4, 3, 1], 4)
    assert fr.tolist() == [1.0, 0.75, 0.25]
    # Fig. 11: x = the sum of a particle's wall-impact speeds, y = q/q_eq (q_eq = -1)
    x, y = F.charge_fit_points(np.array([1, 2, 3, 4]), q, -1.0, L["id"], L["partner"], L["wall"], L["vn"])
    assert x.tolist() == [2.0, 6.0, 4.0] and y.tolist() == [0.5, 0.75, 2.0]
    assert F.pp_off_effect(-10.0, -9.92) == pytest.approx(-0.008)


def test_charge_to_mass_and_the_lines_of_fig9a(tmp_path):
    """Fig. 9a: |Q|/m of a sample by hand (343 glass spheres of 109 um, rho 2500 kg/m^3, Q = -1e-10 C:
    m = 343 x 2500 x 4/3 pi (54.5 um)^3 = 0.5815 mg, 172 nC/g), and the lines: one per material and
    size, sorted by volume, p-p charging off left out, one row per volume (the first)."""
    from tribopost import disperser_figures as F
    from tribopost import plots
    m = 343 * 2500.0 * 4.0 / 3.0 * math.pi * 54.5e-6 ** 3
    assert m == pytest.approx(5.815e-7, rel=1e-3)
    assert F.sample_charge_to_mass(-1e-10, 343, 109e-6, 2500.0) == pytest.approx(1e-10 / m, rel=1e-12)
    assert F.sample_charge_to_mass(-1e-10, 343, 109e-6, 2500.0) * 1e6 == pytest.approx(172.0, rel=2e-3)

    def row(run, d, v, qm, pair="yes"):
        return {"run": run, "material": "glass", "diameter": d, "volume_mm3": v, "q_over_m": qm,
                "pair_charging": pair}
    rows = [row("a7", 109e-6, 7.0, 1.0), row("b1", 78e-6, 1.0, 5.0), row("a1", 109e-6, 1.0, 2.0),
            row("a3", 109e-6, 3.0, 1.5), row("a1-off", 109e-6, 1.0, 9.0, pair="no"), row("a3-again", 109e-6, 3.0, 0.0)]
    lines = F.by_volume(rows)
    assert list(lines) == [("glass", 78e-6), ("glass", 109e-6)]
    assert [r["run"] for r in lines[("glass", 109e-6)]] == ["a1", "a3", "a7"]
    assert [r["run"] for r in lines[("glass", 78e-6)]] == ["b1"]
    png = plots.charge_to_mass_vs_volume([("glass 109 um", [1, 3, 7], [2e-4, 1.5e-4, 1e-4])], tmp_path / "f.png")
    assert png.stat().st_size > 0


def test_fig9b_fits_each_material_alone(tmp_path):
    """Fig. 9b: the slope of |Q| against the sample's area is a material's own. Two glass samples
    on sigma = 5 pC/mm^2 with an offset of 1 pC (|Q| = 1e-12 C + 5e-6 C/m^2 x A) and one aspirin
    sample of four times the charge at the first glass area: glass's line is exactly 5 pC/mm^2
    through (0, 1 pC); aspirin (one area) and the pair-charging-off run get no line. (Fitted all
    together, the three points would give a negative slope, the bug this test guards.)"""
    from tribopost import disperser_figures as F
    from tribopost import plots

    def row(run, m, a, q, pair="yes"):
        return {"run": run, "material": m, "surface_area": a, "abs_q_sample": q, "pair_charging": pair}
    a1, a2 = 1.28e-5, 2.54e-5
    rows = [row("glass-109", "glass", a1, 1e-12 + 5e-6 * a1), row("aspirin-109", "aspirin", a1, 4 * 5e-6 * a1),
            row("glass-78", "glass", a2, 1e-12 + 5e-6 * a2), row("glass-109-pp-off", "glass", a1, 1.0, pair="no")]
    fits = F.charge_vs_area_fits(rows)
    assert list(fits) == ["glass"]
    fit, fit0, n = fits["glass"]
    assert n == 2
    assert fit["slope"] == pytest.approx(5e-6, rel=1e-9)
    assert fit["intercept"] == pytest.approx(1e-12, rel=1e-6)
    assert fit["r2"] == pytest.approx(1.0)
    # through the origin: sum(A Q) / sum(A^2)
    q1, q2 = 1e-12 + 5e-6 * a1, 1e-12 + 5e-6 * a2
    assert fit0["slope"] == pytest.approx((a1 * q1 + a2 * q2) / (a1 ** 2 + a2 ** 2), rel=1e-9)
    png = plots.charge_vs_area([a1, a1, a2], [q1, 4 * 5e-6 * a1, q2], [("glass", fit)], tmp_path / "f.png",
                               labels=["glass-109", "aspirin-109", "glass-78"])
    assert png.stat().st_size > 0
