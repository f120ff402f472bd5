"""The gas mesh's check of the twelve holes (inputs/disperser/disperser_gasmesh.py: hole_cells,
holes_message; `disperser.py gas-mesh`; docs/disperser-scene.md, "Mesh convergence of the gas"):
a hole has cells when the cells whose centres lie in its tapered volume hold half its volume.
On the CI's coarse mesh (background cells of 1.1 mm, 0.55 mm in the ring) snappyHexMesh closes
the 8 holes off the x and y axes (measured: 0 cells in each, the 4 others 12 cells, 0.89 of the
frustum); on the all-holes mesh (0.275 mm in the ring) every hole fills 0.94-0.95 of its frustum.
The gas through the holes after a run (hole_flow) is checked on the CI run in
tests/test_disperser_coupled.py.  Real tools (gmsh, blockMesh, snappyHexMesh), no mocks."""
import json
import subprocess
import sys

import pytest

import harness

SCENE = harness.ROOT / "inputs" / "disperser"
sys.path.insert(0, str(SCENE))
import disperser_geometry as geo  # noqa: E402
import disperser_gasmesh as gm  # noqa: E402

CLI = SCENE / "disperser.py"
STL = ["stl_size=1.2", "stl_curvature=12"]
RING = ["ring_width=0.75", "ring_above=0.1", "ring_below=0.1", "jet_radius=1.0"]
MESHES = {"ci": ["cell=1.1", "hole_level=1"],           # tests/test_disperser_coupled.py's (11k cells)
          "all-holes": ["cell=1.1", "hole_level=2"]}    # the replay store's (27.5k cells)
OFF_AXIS = [1, 2, 4, 5, 7, 8, 10, 11]     # the holes at 30, 60, 120, ... deg


def _sets(name):
    return [f"--set={s}" for s in STL + RING + MESHES[name]]


@pytest.fixture(scope="module")
def stl(tmp_path_factory):
    out = tmp_path_factory.mktemp("disperser-holes-stl")
    geo.write_stl_set(geo.params(geo.parse_sets(STL + RING + MESHES["ci"])), out)
    return out


def _gas_mesh(stl, tmp_path, name, *extra):
    r = subprocess.run([sys.executable, str(CLI), "gas-mesh", str(tmp_path / name), "--stl", str(stl),
                        *_sets(name), *extra], capture_output=True, text=True, timeout=900)
    return r, (json.loads(r.stdout) if r.stdout.strip().startswith("{") else None)


def test_the_ci_mesh_is_reported_missing_eight_holes(stl, tmp_path):
    r, out = _gas_mesh(stl, tmp_path, "ci")
    assert r.returncode == 3, r.stderr[-2000:]
    assert out["cells"] == pytest.approx(11284, rel=0.02)
    holes = out["holes"]
    assert [h["hole"] for h in holes if not h["open"]] == OFF_AXIS
    assert out["holes_open"] == 4
    for h in holes:
        assert h["fill"] < 0.05 if h["hole"] in OFF_AXIS else h["fill"] > 0.8
    # the error names every missing hole with its angle and number
    assert "4 of the 12 holes have cells" in r.stderr
    for k in OFF_AXIS:
        assert f"hole {k} at {30 * k:g} deg (fill 0.00)" in r.stderr


def test_the_all_holes_mesh_passes(stl, tmp_path):
    r, out = _gas_mesh(stl, tmp_path, "all-holes")
    assert r.returncode == 0, r.stderr[-2000:]
    assert out["cells"] == pytest.approx(27512, rel=0.02)
    assert out["holes_open"] == 12
    assert all(0.9 < h["fill"] < 1.02 for h in out["holes"])
    assert "WARNING" not in r.stderr


def test_the_check_follows_the_holes_parameters(tmp_path):
    """The frustum test itself against a closed form: cell centres on a lattice of 0.04 mm cubes
    around each hole; the cells inside each frustum hold its closed-form volume to the lattice's
    resolution, and a lattice with one hole's cells removed reports exactly that hole."""
    import numpy as np
    p = geo.params(geo.parse_sets(STL + RING + MESHES["ci"]))
    h = 0.04
    a = np.arange(-p.d_hole_top, p.d_hole_top, h) + h / 2       # a box of cubes around each hole
    az = np.arange(-p.t_base - 0.2, 0.2, h) + h / 2             # and a little above and below the base
    X, Y, Z = np.meshgrid(a, a, az, indexing="ij")
    C = np.concatenate([np.column_stack([X.ravel() + x, Y.ravel() + y, Z.ravel()])
                        for x, y in p.hole_centres()]) * 1e-3
    V = np.full(len(C), (h * 1e-3) ** 3)
    holes = gm.hole_cells(C, V, p)
    assert all(abs(x["fill"] - 1) < 0.02 for x in holes)
    assert gm.holes_message(holes, "open", "have cells") is None
    k = gm.hole_of_cells(C, p)
    keep = k != 7
    holes = gm.hole_cells(C[keep], V[keep], p)
    assert [x["hole"] for x in holes if not x["open"]] == [7]
    assert "hole 7 at 210 deg (fill 0.00)" in gm.holes_message(holes, "open", "have cells")


def test_capsule_level_off_leaves_the_dictionaries_as_they_were(tmp_path):
    """capsule_level = 0 (the default) writes no capsule region: the snappyHexMeshDict of a level-2
    capsule is the level-0 one plus exactly the two entries of capsule_region()."""
    p0 = geo.params(geo.parse_sets(STL + RING + MESHES["all-holes"]))
    p2 = geo.params(geo.parse_sets(STL + RING + MESHES["all-holes"] + ["capsule_level=2"]))
    assert gm.capsule_region(p0) == ("", "")
    (tmp_path / "stl").mkdir()
    for k in geo.PATCHES:
        (tmp_path / "stl" / f"{k}.stl").write_text("solid x\nendsolid x\n")
    d0 = (gm.write_case(p0, tmp_path / "stl", tmp_path / "c0") / "system" / "snappyHexMeshDict").read_text()
    d2 = (gm.write_case(p2, tmp_path / "stl", tmp_path / "c2") / "system" / "snappyHexMeshDict").read_text()
    assert "capsule" not in d0
    g, r = gm.capsule_region(p2)
    assert d2.count(g) == 1 and d2.count(r) == 1 and d2.replace(g, "").replace(r, "") == d0


def test_capsule_level_refines_the_capsule_to_its_closed_form_volume(stl, tmp_path):
    """The CI's mesh with capsule_level = 1 (cells of 0.55 mm in the capsule): every cell whose
    centre lies in the capsule's cylinder (0 < z < h_centre, r < r_capsule) is at level >= 1, and
    those cells hold the closed-form volume of the capsule below h_centre (the capsule of
    analytic_volume() less the inlet pipe above it, pi r_inlet^2 l_inlet) to 1 %; their number is
    that volume over (0.55 mm)^3 to 10 % (the snapped cells at the walls are not cubes)."""
    import math
    import numpy as np
    r, out = _gas_mesh(stl, tmp_path, "ci", "--set=capsule_level=1")
    assert r.returncode in (0, 3), r.stderr[-2000:]
    case = tmp_path / "ci" / "case"
    p = geo.params(geo.parse_sets(STL + RING + MESHES["ci"] + ["capsule_level=1"]))
    C, V = gm.case_cells(case)
    lev = gm._cell_levels(case)
    z0, z1, rc = gm.capsule_cylinder(p)
    x, y, z = (C * 1e3).T
    cap = (z > z0) & (z < z1) & (np.hypot(x, y) < rc)
    closed = geo.analytic_volume(p)["capsule"] - math.pi * p.r_inlet ** 2 * p.l_inlet
    assert lev[cap].min() >= 1
    assert V[cap].sum() * 1e9 == pytest.approx(closed, rel=0.01)
    assert cap.sum() == pytest.approx(closed / (p.cell / 2) ** 3, rel=0.10)
