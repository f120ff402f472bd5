"""tribopost duct-paper analyses (duct-pdfs, duct-mean-charge, duct-picture; duct paper Figs. 2-4)
on small generated dumps with known distributions.

Run: cd /work/main && PYTHONPATH=postproc /usr/bin/python3 -m pytest -q tests/test_postproc_duct.py
"""
import re
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "postproc"))

from tribopost import analysis as A  # noqa: E402
from tribopost import pool_snapshots  # noqa: E402
from tribopost.output import read_csv, write_vtk_polydata  # noqa: E402

from harness import PNG_MAGIC, PY, tribopost_cli as cli  # noqa: E402

QSAT = 3.05e-13                     # duct paper, saturation charge of the 30 um particles
R = 30e-6
LY = 2e-3                           # plate distance
BOX = ((-5e-3, 5e-3), (0.0, LY), (0.0, 2e-2))
COLUMNS = ["id", "type", "x", "y", "z", "vx", "vy", "vz", "radius", "q"]


def write_dump(path, snapshots, box=BOX, header="pp ff pp"):
    """snapshots: list of (step, dict column -> array) -> LIGGGHTS custom dump text."""
    with open(path, "w") as f:
        for step, data in snapshots:
            n = len(data["id"])
            f.write(f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{n}\nITEM: BOX BOUNDS {header}\n")
            for lo, hi in box:
                f.write(f"{lo!r} {hi!r}\n")
            f.write("ITEM: ATOMS " + " ".join(COLUMNS) + "\n")
            for k in range(n):
                f.write(" ".join(str(int(data[c][k])) if c in ("id", "type") else repr(float(data[c][k]))
                                 for c in COLUMNS) + "\n")
    return path


def particles(q, y, seed=1):
    n = len(q)
    rng = np.random.default_rng(seed)
    return {"id": np.arange(1, n + 1), "type": np.ones(n, int), "x": rng.uniform(-4e-3, 4e-3, n),
            "y": np.asarray(y, float), "z": rng.uniform(0, 2e-2, n), "vx": rng.normal(0, 0.1, n),
            "vy": rng.normal(0, 0.1, n), "vz": rng.uniform(1, 5, n), "radius": np.full(n, R),
            "q": np.asarray(q, float)}


def uniform_charges(n, qmax=QSAT):
    """n charges evenly spread on [0, qmax]: exactly n/bins in each of `bins` equal bins (bins | n)."""
    return (np.arange(n) + 0.5) / n * qmax


def flat_y(n):
    """n positions evenly spread on [0, L_y]: exactly n/bins in each of `bins` equal bins (bins | n)."""
    return (np.arange(n) + 0.5) / n * LY


def near_lower_plate(n):
    """y within the lowest tenth of the gap (all in bin 0 of 10)."""
    return (np.arange(n) + 0.5) / n * (0.1 * LY)


def png_shape(path):
    data = Path(path).read_bytes()
    assert data[:8] == PNG_MAGIC and len(data) > 5000, path
    import matplotlib.image
    img = matplotlib.image.imread(str(path))
    assert img.ndim == 3 and img.shape[0] > 100 and img.shape[1] > 100
    assert np.ptp(img[..., :3]) > 0.5, "blank image"
    return img.shape[:2]


def rows_of(table, **match):
    m = np.ones(len(next(iter(table.values()))), bool)
    for k, v in match.items():
        m &= table[k] == v
    return m


# --------------------------------------------------------------------------- library


def test_parse_run_and_flow():
    assert A.parse_run("100:on:runs/a:b.dump", ["alpha", "images", "dump"]) == \
        {"alpha": "100", "images": "on", "dump": "runs/a:b.dump"}
    with pytest.raises(ValueError):
        A.parse_run("100:dump", ["alpha", "images", "dump"])
    assert A.parse_images("on") is True and A.parse_images("OFF") is False
    with pytest.raises(ValueError):
        A.parse_images("maybe")
    assert A.parse_mass_flow("10mg/s") == pytest.approx(1e-5, rel=1e-12)
    assert A.parse_mass_flow("0.1g/s") == pytest.approx(1e-4, rel=1e-12)
    assert A.parse_mass_flow("1e-5") == 1e-5


def test_pdf_normalisation():
    q = uniform_charges(200)
    edges = A.pdf_edges([q], 10, include=[0.0, QSAT])
    assert edges[0] == 0.0 and edges[-1] == pytest.approx(QSAT, rel=1e-15)
    dens, counts, out = A.pdf_on_edges(q, edges)
    assert out == 0 and counts.tolist() == [20] * 10
    np.testing.assert_allclose(dens, 1.0 / QSAT, rtol=1e-12)          # flat PDF of height 1/q_sat
    assert np.sum(dens * np.diff(edges)) == pytest.approx(1.0, rel=1e-12)
    # values outside the range lower the integral to the fraction inside (N counts all values)
    dens, counts, out = A.pdf_on_edges(np.r_[q, 2 * QSAT, -QSAT], edges)
    assert out == 2 and np.sum(dens * np.diff(edges)) == pytest.approx(200 / 202, rel=1e-12)
    st = A.charge_stats([1.0, 2.0, 3.0, 6.0])
    assert st["mean"] == 3.0 and st["n"] == 4 and st["std"] == pytest.approx(np.std([1, 2, 3, 6], ddof=1))
    # near the plates: within L_y/20 of y = -1 mm or +1 mm
    assert A.near_plates([-0.96e-3, -0.5e-3, 0.0, 0.91e-3, 0.89e-3], -1e-3, 1e-3) == pytest.approx(0.4)
    assert A.near_plates(np.linspace(-1e-3, 1e-3, 2001), -1e-3, 1e-3) == pytest.approx(0.1, abs=1e-3)


def test_pool_snapshots(tmp_path):
    n = 10
    snaps = [(1000 * k, particles(np.full(n, k * 1e-14), flat_y(n))) for k in range(4)]
    d = write_dump(tmp_path / "d.dump", snaps)
    data, idx, steps = pool_snapshots(d, ["q", "y"])
    assert idx == [3] and steps == [3000] and np.all(data["q"] == 3e-14) and len(data["y"]) == n
    data, idx, _ = pool_snapshots(d, ["q"], last=2)
    assert idx == [2, 3] and data["q"].mean() == pytest.approx(2.5e-14, rel=1e-12)
    data, idx, _ = pool_snapshots(d, ["q"], snapshots=[0, -1, 3])         # -1 and 3 are the same one
    assert idx == [0, 3] and data["q"].mean() == pytest.approx(1.5e-14, rel=1e-12) and len(data["q"]) == 2 * n
    with pytest.raises(IndexError):
        pool_snapshots(d, ["q"], snapshots=[4])
    with pytest.raises(IndexError):
        pool_snapshots(d, ["q"], last=5)


# --------------------------------------------------------------------------- duct-pdfs


def make_pdf_runs(tmp_path, n=200):
    """alpha 10 / 300, images off / on.  Charges: alpha 10 all 0.05 q_sat; alpha 300 uniform on
    [0, q_sat].  y: flat, except alpha 300 with images (all near the lower plate).  Two snapshots
    each; the first has other values (all at the upper plate, q = 0), so only the last is used.
    The plates are at y = -L_y/2 and L_y/2 (the box bounds): the PDF shows y + L_y/2."""
    runs = {}
    box = (BOX[0], (-LY / 2, LY / 2), BOX[2])
    for alpha in (10, 300):
        for images in ("off", "on"):
            q = np.full(n, 0.05 * QSAT) if alpha == 10 else uniform_charges(n)
            y = near_lower_plate(n) if (alpha, images) == (300, "on") else flat_y(n)
            first = particles(np.zeros(n), np.full(n, LY / 2 - R))
            path = write_dump(tmp_path / f"a{alpha}-{images}.dump", [(0, first), (5000, particles(q, y - LY / 2))],
                              box=box)
            runs[(alpha, images)] = path.name
    return runs


def test_duct_pdfs(tmp_path):
    n = 200
    runs = make_pdf_runs(tmp_path, n)
    spec = [f"{a}:{i}:{p}" for (a, i), p in runs.items()]
    p = cli("duct-pdfs", "--run", *spec, "--qsat", QSAT, "--bins", 10, "-o", "out/fig2.png", cwd=tmp_path)
    assert "alpha 300, images on" in p.stdout
    h, units = read_csv(tmp_path / "out/fig2.csv")
    assert units["density"] == "1/quantity" and units["alpha"] == "1"
    width = {"q": QSAT / 10, "y": LY / 10}
    for (alpha, images) in runs:
        for quantity in ("q", "y"):
            m = rows_of(h, alpha=alpha, images=images, quantity=quantity)
            assert m.sum() == 10, (alpha, images, quantity)
            np.testing.assert_allclose(h["bin_hi"][m] - h["bin_lo"][m], width[quantity], rtol=1e-9)
            assert np.sum(h["density"][m] * width[quantity]) == pytest.approx(1.0, rel=1e-12)
            assert h["count"][m].sum() == n
        mq = rows_of(h, alpha=alpha, images=images, quantity="q")
        my = rows_of(h, alpha=alpha, images=images, quantity="y")
        assert h["bin_lo"][mq][0] == 0.0 and h["bin_hi"][mq][-1] == pytest.approx(QSAT, rel=1e-12)
        # y is measured from the lower plate: 0 .. L_y (box bounds of the dump)
        assert h["bin_lo"][my][0] == 0.0 and h["bin_hi"][my][-1] == pytest.approx(LY, rel=1e-12)
        if alpha == 300:       # uniform on [0, q_sat]: flat PDF of height 1/q_sat
            np.testing.assert_allclose(h["density"][mq], 1.0 / QSAT, rtol=1e-9)
        else:                  # all at 0.05 q_sat: everything in the first bin
            assert h["density"][mq][0] == pytest.approx(10.0 / QSAT, rel=1e-9)
            assert np.all(h["density"][mq][1:] == 0)
        if (alpha, images) == (300, "on"):   # all within 0.1 L_y of the lower plate
            assert h["density"][my][0] == pytest.approx(10.0 / LY, rel=1e-9) and np.all(h["density"][my][1:] == 0)
        else:                                # flat in y
            np.testing.assert_allclose(h["density"][my], 1.0 / LY, rtol=1e-9)
    r, _ = read_csv(tmp_path / "out/fig2_runs.csv")
    assert len(r["alpha"]) == 4 and np.all(r["n_samples"] == n) and np.all(r["n_snapshots"] == 1)
    m = rows_of(r, alpha=300, images="on")
    assert r["mean_q"][m][0] == pytest.approx(0.5 * QSAT, rel=1e-9)
    assert np.all(r["q_outside"] == 0) and np.all(r["y_outside"] == 0)
    hh, ww = png_shape(tmp_path / "out/fig2.png")
    assert ww > hh                                           # two columns: without / with images

    # only the runs without images: one column; both snapshots pooled with --last 2
    cli("duct-pdfs", "--run", f"10:off:{runs[(10, 'off')]}", "--run", f"300:off:{runs[(300, 'off')]}",
        "--last", 2, "--bins", 10, "--ylo", -LY / 2, "--yhi", LY / 2, "--qrange", 0, QSAT, "-o", "one.png", cwd=tmp_path)
    hh, ww = png_shape(tmp_path / "one.png")
    assert hh > ww
    h, _ = read_csv(tmp_path / "one.csv")
    assert set(h["images"].tolist()) == {"off"}
    m = rows_of(h, alpha=300, images="off", quantity="q")
    assert h["count"][m].sum() == 2 * n and h["count"][m][0] == n + n // 10     # the q = 0 snapshot adds n
    my = rows_of(h, alpha=300, images="off", quantity="y")
    assert h["count"][my][-1] == n + n // 10                                      # ... at the upper plate
    r, _ = read_csv(tmp_path / "one_runs.csv")
    assert np.all(r["n_snapshots"] == 2) and np.all(r["n_samples"] == 2 * n)


def test_duct_pdfs_errors(tmp_path):
    runs = make_pdf_runs(tmp_path, 20)
    p = cli("duct-pdfs", "--run", f"10:maybe:{runs[(10, 'off')]}", "-o", "x.png", cwd=tmp_path, check=False)
    assert p.returncode != 0 and "IMAGES" in p.stderr
    p = cli("duct-pdfs", "--run", f"10:off:{runs[(10, 'off')]}", "--snapshots", 7, "-o", "x.png", cwd=tmp_path,
            check=False)
    assert p.returncode != 0 and "snapshot 7" in p.stderr
    p = cli("duct-pdfs", "--run", f"10:off:{runs[(10, 'off')]}", "--ylo", 1e-3, "--yhi", 0, "-o", "x.png",
            cwd=tmp_path, check=False)
    assert p.returncode != 0
    assert not (tmp_path / "x.png").exists()


# --------------------------------------------------------------------------- duct-mean-charge


def expected_mean(mdot_mg, alpha, images):
    return 1e-16 * alpha * (1 + mdot_mg / 10) * (2.0 if images == "on" else 1.0)


def test_duct_mean_charge(tmp_path):
    n = 50
    spec = []
    for mdot in (10, 100):
        for alpha in (10, 30, 100, 300):
            for images in ("off", "on"):
                mean = expected_mean(mdot, alpha, images)
                q = mean * (1 + np.linspace(-0.5, 0.5, n))       # symmetric spread: the mean is exact
                old = particles(np.full(n, 7e-13), flat_y(n))  # an earlier snapshot, not used by default
                path = write_dump(tmp_path / f"m{mdot}-a{alpha}-{images}.dump", [(0, old), (100, particles(q, flat_y(n)))])
                spec.append(f"{mdot}mg/s:{alpha}:{images}:{path.name}")
    p = cli("duct-mean-charge", "--run", *spec, "-o", "fig4.png", cwd=tmp_path)
    assert "mean q" in p.stdout
    t, units = read_csv(tmp_path / "fig4.csv")
    assert units["mean_q"] == "C" and units["mdot"] == "kg/s"
    assert len(t["alpha"]) == 16
    for k in range(16):
        mdot_mg = t["mdot"][k] * 1e6
        assert round(mdot_mg) in (10, 100)
        assert t["mean_q"][k] == pytest.approx(expected_mean(round(mdot_mg), t["alpha"][k], t["images"][k]),
                                               rel=1e-9)
        assert t["n_samples"][k] == n and t["n_snapshots"][k] == 1
    # alpha ascending within each (mdot, images) series
    m = rows_of(t, images="on") & (np.round(t["mdot"] * 1e6) == 100)
    assert t["alpha"][m].tolist() == [10, 30, 100, 300]
    png_shape(tmp_path / "fig4.png")

    # pooling both snapshots: mean of the two; the HDF5 form of a dump gives the same numbers
    one = spec[0].split(":")[-1]
    cli("dump2h5", one, "-o", "one.h5", cwd=tmp_path)
    for src, out in ((one, "a.png"), ("one.h5", "b.png")):
        cli("duct-mean-charge", "--run", f"1e-5:10:off:{src}", "--snapshots", 0, 1, "-o", out, cwd=tmp_path)
    a, _ = read_csv(tmp_path / "a.csv")
    b, _ = read_csv(tmp_path / "b.csv")
    assert a["mean_q"][0] == pytest.approx(0.5 * (7e-13 + expected_mean(10, 10, "off")), rel=1e-9)
    assert a["mean_q"][0] == b["mean_q"][0] and a["n_samples"][0] == 2 * n


def test_duct_mean_charge_repeated_runs_pool(tmp_path):
    n = 10
    a = write_dump(tmp_path / "s1.dump", [(0, particles(np.full(n, 1e-14), flat_y(n)))])
    b = write_dump(tmp_path / "s2.dump", [(0, particles(np.full(3 * n, 3e-14), flat_y(3 * n)))])
    cli("duct-mean-charge", "--run", f"1e-5:30:on:{a.name}", f"1e-5:30:on:{b.name}", "-o", "r.png", cwd=tmp_path)
    t, _ = read_csv(tmp_path / "r.csv")
    assert len(t["alpha"]) == 1 and t["n_samples"][0] == 4 * n
    assert t["mean_q"][0] == pytest.approx((n * 1e-14 + 3 * n * 3e-14) / (4 * n), rel=1e-12)


# --------------------------------------------------------------------------- duct-picture and VTK


def parse_vtk(path):
    """Independent reader of an ASCII legacy-VTK POLYDATA file with point data."""
    lines = Path(path).read_text().splitlines()
    assert lines[0].startswith("# vtk DataFile Version")
    assert lines[2] == "ASCII" and lines[3] == "DATASET POLYDATA"
    tok = " ".join(lines[4:]).split()
    out = {"scalars": {}, "vectors": {}}
    i = 0
    n = None
    while i < len(tok):
        key = tok[i]
        if key == "POINTS":
            n = int(tok[i + 1])
            out["points"] = np.array(tok[i + 3:i + 3 + 3 * n], float).reshape(n, 3)
            i += 3 + 3 * n
        elif key == "VERTICES":
            nc, size = int(tok[i + 1]), int(tok[i + 2])
            out["vertices"] = np.array(tok[i + 3:i + 3 + size], int).reshape(nc, 2)
            i += 3 + size
        elif key == "POINT_DATA":
            assert int(tok[i + 1]) == n
            i += 2
        elif key == "SCALARS":
            name, ncomp = tok[i + 1], int(tok[i + 3])
            assert ncomp == 1 and tok[i + 4] == "LOOKUP_TABLE"
            out["scalars"][name] = np.array(tok[i + 6:i + 6 + n], float)
            i += 6 + n
        elif key == "VECTORS":
            out["vectors"][tok[i + 1]] = np.array(tok[i + 3:i + 3 + 3 * n], float).reshape(n, 3)
            i += 3 + 3 * n
        else:
            raise AssertionError(f"unexpected token {key!r}")
    return out


def test_duct_picture(tmp_path):
    n = 64
    rng = np.random.default_rng(3)
    final = particles(rng.uniform(0, QSAT, n), flat_y(n), seed=5)
    write_dump(tmp_path / "duct.dump", [(0, particles(np.zeros(n - 4), flat_y(n - 4))), (2000, final)])
    p = cli("duct-picture", "duct.dump", "--qsat", QSAT, "--ylo", 0, "--yhi", LY, "-o", "pic/duct.png",
            cwd=tmp_path)
    assert "step 2000" in p.stdout
    hh, ww = png_shape(tmp_path / "pic/duct.png")
    assert ww > 2 * hh
    v = parse_vtk(tmp_path / "pic/duct.vtk")
    assert v["points"].shape == (n, 3)                           # the last snapshot (the first has n - 4)
    np.testing.assert_array_equal(v["points"], np.column_stack([final["x"], final["y"], final["z"]]))
    assert v["vertices"].tolist() == [[1, k] for k in range(n)]
    assert {"q", "radius", "id", "q_over_qsat"} <= set(v["scalars"])
    np.testing.assert_array_equal(v["scalars"]["q"], final["q"])
    np.testing.assert_array_equal(v["scalars"]["radius"], final["radius"])
    np.testing.assert_allclose(v["scalars"]["q_over_qsat"], final["q"] / QSAT, rtol=1e-15)
    np.testing.assert_array_equal(v["vectors"]["v"], np.column_stack([final["vx"], final["vy"], final["vz"]]))

    # first snapshot, colour in C, VTK elsewhere; --no-vtk writes none
    cli("duct-picture", "duct.dump", "--snapshot", 0, "--vtk", "first.vtk", "-o", "first.png", cwd=tmp_path)
    assert parse_vtk(tmp_path / "first.vtk")["points"].shape == (n - 4, 3)
    png_shape(tmp_path / "first.png")
    cli("duct-picture", "duct.dump", "--no-vtk", "-o", "novtk.png", cwd=tmp_path)
    assert not (tmp_path / "novtk.vtk").exists()
    # a dump without velocities cannot give the VTK vector v
    (tmp_path / "novel.dump").write_text(
        "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS ff ff ff\n0 1\n0 1\n0 1\n"
        "ITEM: ATOMS id x y z q\n1 0.1 0.2 0.3 1e-14\n")
    p = cli("duct-picture", "novel.dump", "-o", "nv.png", cwd=tmp_path, check=False)
    assert p.returncode != 0 and "vx" in p.stderr


def test_vtk_writer_empty_and_ints(tmp_path):
    write_vtk_polydata(tmp_path / "e.vtk", np.zeros((0, 3)))
    assert "POINTS 0 double" in (tmp_path / "e.vtk").read_text()
    write_vtk_polydata(tmp_path / "i.vtk", [[0, 0, 0], [1, 2, 3]], {"id": np.array([5, 7])}, {"v": [[1, 0, 0], [0, 1, 0]]})
    v = parse_vtk(tmp_path / "i.vtk")
    assert "SCALARS id int 1" in (tmp_path / "i.vtk").read_text()
    assert v["scalars"]["id"].tolist() == [5, 7] and v["vectors"]["v"][1].tolist() == [0, 1, 0]
    with pytest.raises(ValueError):
        write_vtk_polydata(tmp_path / "bad.vtk", [[0, 0, 0]], {"q": [1.0, 2.0]})


def test_docs_describe_duct_subcommands():
    text = (ROOT / "docs" / "postproc.md").read_text()
    syntax = re.search(r"^## Syntax\n(.*?)^## ", text, re.S | re.M).group(1)
    for sub in ("duct-pdfs", "duct-mean-charge", "duct-picture"):
        assert re.search(rf"^{sub}\s", syntax, re.M), sub
        assert f"**{sub}**" in text, sub


# --------------------------------------------------------------------------- time series (issue 15)

from tribopost import duct  # noqa: E402


def test_snapshot_measures_hand_values():
    """Four particles in a 2 mm x 2 mm duct: every measure by hand."""
    q = np.array([0.0, 0.5, 0.95, 1.0]) * QSAT
    y = np.array([-0.95, 0.0, 0.5, 0.95]) * 1e-3
    x = np.array([0.0, 0.95, -0.2, 0.3]) * 1e-3
    m = duct.snapshot_measures(q, x, y, QSAT, (-1e-3, 1e-3), (-1e-3, 1e-3))
    assert m["n"] == 4
    assert m["mean_q"] == pytest.approx(2.45 / 4 * QSAT, rel=1e-12)
    assert m["sem_q"] == pytest.approx(np.std(q, ddof=1) / 2, rel=1e-12)
    assert m["at_qsat"] == 0.25 and m["near_qsat"] == 0.5           # q >= 0.99 and >= 0.9 q_sat
    assert m["near_plates"] == 0.5 and m["near_walls"] == 0.25       # within 0.1 mm
    assert m["near_plates_sem"] == pytest.approx(0.25)               # sqrt(0.5 * 0.5 / 4)
    assert m["near_walls_sem"] == pytest.approx(np.sqrt(0.25 * 0.75 / 4))
    # <y^2> = 2.055/4, <x^2> = 1.0325/4 (mm^2)
    assert m["y2_x2"] == pytest.approx(2.055 / 1.0325 - 1, rel=1e-12)
    # the axis is the middle of the limits: shifted limits and positions give the same
    m2 = duct.snapshot_measures(q, x + 1e-3, y + 1e-3, QSAT, (0, 2e-3), (0, 2e-3))
    assert m2["y2_x2"] == pytest.approx(m["y2_x2"], rel=1e-9) and m2["near_plates"] == 0.5
    assert np.isnan(m["vy_rms"])
    v = duct.snapshot_measures(q, x, y, QSAT, (-1e-3, 1e-3), (-1e-3, 1e-3), vx=[1, -1, 1, -1], vy=[3, 0, 4, 0])
    assert v["vx_rms"] == 1.0 and v["vy_rms"] == pytest.approx(2.5)        # sqrt(25 / 4)
    empty = duct.snapshot_measures([], [], [], QSAT, (0, 1), (0, 1))
    assert empty["n"] == 0 and np.isnan(empty["mean_q"]) and np.isnan(empty["y2_x2"])


def test_y2_x2_standard_error_matches_the_scatter():
    """The delta-method standard error of <y^2>/<x^2> - 1 against the scatter of the measure
    over 400 independent snapshots of 500 uniform particles (expected value 0)."""
    rng = np.random.default_rng(12345)
    vals, sems = [], []
    for _ in range(400):
        x, y = rng.uniform(-1e-3, 1e-3, (2, 500))
        m = duct.snapshot_measures(np.zeros(500), x, y, QSAT, (-1e-3, 1e-3), (-1e-3, 1e-3))
        vals.append(m["y2_x2"])
        sems.append(m["y2_x2_sem"])
    # uniform: var(u^2)/<u^2>^2 = 4/5, so the SE of the ratio is sqrt(2 * 0.8 / 500) = 0.0566
    assert np.mean(sems) == pytest.approx(np.sqrt(1.6 / 500), rel=0.05)
    assert np.std(vals, ddof=1) == pytest.approx(np.mean(sems), rel=0.1)
    assert abs(np.mean(vals)) < 3 * np.mean(sems) / np.sqrt(400) + 0.01


def test_block_mean_hand_values():
    t = np.arange(10) * 1e-3                  # 0 .. 9 ms
    v = np.arange(10, dtype=float)
    mean, sem, n, nb = duct.block_mean(t, v, 0.0, 10e-3, 2e-3)
    # blocks {0,1}, {2,3}, ...: means 0.5, 2.5, 4.5, 6.5, 8.5: std sqrt(10), sem sqrt(10/5)
    assert (mean, n, nb) == (4.5, 10, 5) and sem == pytest.approx(np.sqrt(2.0), rel=1e-12)
    v[3] = np.nan                             # left out: block {2} has mean 2
    mean, sem, n, nb = duct.block_mean(t, v, 2e-3, 6e-3, 2e-3)
    assert (mean, n, nb) == (pytest.approx((2 + 4 + 5) / 3), 3, 2)
    assert sem == pytest.approx(np.std([2.0, 4.5], ddof=1) / np.sqrt(2))
    assert np.isnan(duct.block_mean(t, v, 0, 1e-3, 1e-3)[1])   # one block: no error
    assert duct.block_mean(t, v, 20e-3, 30e-3, 1e-3)[2] == 0


def test_duct_series_cli(tmp_path):
    """tribopost duct-series on a text dump of two snapshots: the series, window and y-PDF tables
    by hand, and the figures."""
    n = 100
    first = particles(uniform_charges(n), flat_y(n))                  # uniform q on [0, q_sat], flat y
    second = particles(np.full(n, QSAT), near_lower_plate(n), seed=2)  # all saturated, at the lower plate
    write_dump(tmp_path / "dump.duct", [(1000, first), (3000, second)])
    p = cli("duct-series", "--run", f"a:{tmp_path / 'dump.duct'}", "--qsat", QSAT, "--dt", 1e-6,
            "--window", 2e-3, "--block", 1e-3, "--ybins", 10, "-o", "out/s.png", cwd=tmp_path)
    assert "wrote" in p.stdout
    for f in ("s.png", "s_ypdf.png"):
        png_shape(tmp_path / "out" / f)
    s, units = read_csv(tmp_path / "out" / "s.csv")
    assert units["time"] == "s" and units["mean_q"] == "C"
    assert list(s["time"]) == pytest.approx([1e-3, 3e-3])
    assert s["mean_q"] == pytest.approx([0.5 * QSAT, QSAT])
    assert s["at_qsat"] == pytest.approx([0.01, 1.0])                  # of 100 evenly spread charges: 1 >= 0.99
    assert s["near_qsat"] == pytest.approx([0.1, 1.0])
    assert s["near_plates"] == pytest.approx([0.1, 0.5])               # y within 0.1 mm of 0 or 2 mm
    assert s["vy_rms"] == pytest.approx([np.sqrt(np.mean(first["vy"] ** 2)), np.sqrt(np.mean(second["vy"] ** 2))])
    w, _ = read_csv(tmp_path / "out" / "s_windows.csv")
    assert list(w["t_lo"]) == pytest.approx([0.0, 2e-3])
    assert w["mean_q"] == pytest.approx([0.5 * QSAT, QSAT]) and list(w["n_snapshots"]) == [1, 1]
    y, yu = read_csv(tmp_path / "out" / "s_ypdf.csv")
    assert yu["density"] == "1/m"
    late = y["t_lo"] == 2e-3
    assert y["density"][late][0] == pytest.approx(1 / (0.1 * LY))      # all in the lowest tenth
    assert y["density"][~late] == pytest.approx(np.full(10, 1 / LY))   # flat
    tr, tu = read_csv(tmp_path / "out" / "s_trend.csv")
    assert list(tr["measure"]) == ["mean_q", "near_qsat", "near_plates", "y2_x2"] and tu["slope"] == "measure/s"
    # over both snapshots, blocks of 1 ms: two blocks, the line through them: slope (q_sat - q_sat/2) / 2 ms
    p = cli("duct-series", "--run", f"a:{tmp_path / 'dump.duct'}", "--qsat", QSAT, "--dt", 1e-6, "--trend", 0, 4e-3,
            "--trend-block", 1e-3, "-o", "out/t.png", cwd=tmp_path)
    tr, _ = read_csv(tmp_path / "out" / "t_trend.csv")
    assert tr["slope"][0] == pytest.approx(0.5 * QSAT / 2e-3) and np.isnan(tr["slope_sem"][0])
    bad = cli("duct-series", "--run", f"a:{tmp_path / 'dump.duct'}", "--qsat", QSAT, "-o", "x.png",
              cwd=tmp_path, check=False)
    assert bad.returncode != 0 and "--dt" in bad.stderr


def test_block_trend_hand_values():
    t = np.arange(12) * 1e-3                  # 0 .. 11 ms, blocks of 3 ms: mean times 1, 4, 7, 10 ms
    v = np.repeat([1.0, 2.0, 2.0, 4.0], 3)
    mean, slope, sem, nb = duct.block_trend(t, v, 0.0, 12e-3, 3e-3)
    # line through (1, 1), (4, 2), (7, 2), (10, 4) ms: S_tt = 45 ms^2, S_tv = 13.5 ms -> 0.3 /ms
    assert (mean, nb) == (2.25, 4) and slope == pytest.approx(300.0)
    # intercept 2.25 - 0.3 * 5.5 = 0.6: the line 0.9, 1.8, 2.7, 3.6 at the block times
    res = np.array([1 - 0.9, 2 - 1.8, 2 - 2.7, 4 - 3.6])
    assert sem == pytest.approx(np.sqrt(np.sum(res ** 2) / 2 / 45e-6), rel=1e-9)
    assert duct.block_trend(t, v, 0.0, 6e-3, 3e-3)[2] != duct.block_trend(t, v, 0.0, 6e-3, 3e-3)[2]  # 2 blocks: NaN
    flat = duct.block_trend(t, np.full(12, 5.0), 0.0, 12e-3, 3e-3)
    assert flat[1] == pytest.approx(0.0, abs=1e-9) and flat[2] == pytest.approx(0.0, abs=1e-9)
