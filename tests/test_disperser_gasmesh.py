"""The gas mesh's check of the twelve holes (inputs/disperser/disperser_gasmesh.py: hole_cells,
holes_message; `disperser.py gas-mesh`; docs/disperser-scene.md, "Mesh convergence of the gas"):
a hole has cells when the cells whose centres lie in its tapered volume hold half its volume.
On the CI's coarse mesh (background cells of 1.1 mm, 0.55 mm in the ring) the default 2 mm throats
are 3.6 cells across, the count that opened every hole on the previous geometry's meshes
(h0.275: 3.6 cells across its 1 mm throats), so all 12 holes have cells (measured: 50-52 cells
each, 0.85-0.88 of the frustum's 10.8 mm^3: about 65 cubes of 0.55 mm); with the previous
geometry's 1 mm throats (1.8 cells across) snappyHexMesh closes the 8 holes off the x and y axes
(measured: 0 cells in each, the 4 others 12 cells, 0.89 of the frustum), which the check names;
on the all-holes mesh (0.275 mm in the ring) every hole fills 0.97-0.98 of its frustum.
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
import scene  # noqa: E402

CLI = SCENE / "disperser.py"
STL = ["stl_size=1.2", "stl_curvature=12"]
RING = ["ring_above=0.1", "ring_below=0.1"]   # ring_width, jet_radius: the defaults (the mouths', the nozzle's)
MESHES = {"ci": ["cell=1.1", "hole_level=1", "capsule_level=1"],   # tests/test_disperser_coupled.py's (14.3k cells)
          # the replay store's (40.7k cells): scene.py's named set `all-holes`, its geometry items
          "all-holes": [x[len("geom."):] for x in scene.SETS["all-holes"] if x.startswith("geom.")]}
# the previous default geometry (1 mm throats, 1.4 mm mouths, the funnel to a 4 mm outlet) and its
# small refined regions
FUNNEL = [f"{k}={v:g}" for k, v in geo.FUNNEL.items()]
PREVIOUS = ["r_inlet=1.0", "d_hole_bottom=1.0", "r_holes=10.0", "d_hole_top=1.4", "ring_width=0.75", "jet_radius=1.0",
            "l_annulus=0", "capsule_level=0", *FUNNEL]
OFF_AXIS = [1, 2, 4, 5, 7, 8, 10, 11]     # the holes at 30, 60, 120, ... deg


def _sets(name, *extra):
    return [f"--set={s}" for s in STL + RING + MESHES[name] + list(extra)]


@pytest.fixture(scope="module")
def stl(tmp_path_factory):
    out = tmp_path_factory.mktemp("disperser-holes-stl")
    geo.write_stl_set(geo.params(geo.parse_sets(STL + RING + MESHES["ci"])), out)
    return out


def _gas_mesh(stl, tmp_path, name, *extra, sets=()):
    r = subprocess.run([sys.executable, str(CLI), "gas-mesh", str(tmp_path / name),
                        *(["--stl", str(stl)] if stl else []), *_sets(name, *sets), *extra],
                       capture_output=True, text=True, timeout=900)
    return r, (json.loads(r.stdout) if r.stdout.strip().startswith("{") else None)


def test_the_ci_mesh_has_all_twelve_holes(stl, tmp_path):
    r, out = _gas_mesh(stl, tmp_path, "ci")
    assert r.returncode == 0, r.stderr[-2000:]
    assert out["cells"] == pytest.approx(14262, rel=0.02)
    assert out["holes_open"] == 12
    assert all(0.8 < h["fill"] < 1.02 for h in out["holes"])
    assert "WARNING" not in r.stderr


def test_a_mesh_that_closes_holes_is_reported(tmp_path):
    """The previous geometry's 1 mm throats on the CI mesh (its own STL set): exit 3, the 8
    off-axis holes named."""
    r, out = _gas_mesh(None, tmp_path, "ci", sets=PREVIOUS)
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
    assert out["cells"] == pytest.approx(40368, rel=0.02)
    assert out["holes_open"] == 12
    assert all(0.9 < h["fill"] < 1.02 for h in out["holes"])
    assert "WARNING" not in r.stderr


def test_a_mesh_that_cuts_the_capsule_off_is_refused(stl, tmp_path):
    """The CI mesh without the capsule's refinement (capsule_level 0: cubes of 1.1 mm over the
    1.5 mm flat annulus): snappyHexMesh keeps only the region of locationInMesh, the duct, and the
    inner capsule with the inlet pipe is cut off (measured: 8361 of the closed form's 8764 mm^3, no
    inlet face; checkMesh passes it). The tool refuses it, naming the patch: exit 1, no JSON."""
    r, out = _gas_mesh(stl, tmp_path, "ci", sets=["capsule_level=0"])
    assert r.returncode == 1 and out is None
    assert "no faces on patch inlet" in r.stderr and "capsule_level" in r.stderr
    # the same mesh cached in a scene's gasmesh/mesh.json by a version before the check (the
    # numbers it wrote: the patches, the volumes, the geometry) is refused by the scene too
    case = tmp_path / "ci" / "case"
    p = geo.params(geo.parse_sets(STL + RING + MESHES["ci"] + ["capsule_level=0"]))
    _, _, vtot, _ = gm.parse_checkmesh((case / "log.checkMesh").read_text())
    cached = {"patches": gm.read_boundary(case), "volume_mm3": vtot * 1e9,
              "analytic_volume_mm3": geo.analytic_volume(p)["total"], "geometry": scene.asdict(p)}
    assert "inlet" not in cached["patches"] and cached["volume_mm3"] < 0.97 * cached["analytic_volume_mm3"]
    out = tmp_path / "scene"
    out.mkdir()
    (out / "gasmesh").symlink_to(case)
    (case / "mesh.json").write_text(json.dumps(cached))
    s, _ = scene.parse_sets(["gas_model=coupled"])
    with pytest.raises(SystemExit, match="no faces on patch inlet.*remove .*gasmesh"):
        scene.gas_mesh(out, s, p, log=lambda m: None)


def test_the_check_follows_the_holes_parameters(tmp_path):
    """The frustum test itself against a closed form: cell centres on a lattice of cubes of a
    25th of the throat (0.08 mm) around each hole; the cells inside each frustum hold its
    closed-form volume to the lattice's resolution, and a lattice with one hole's cells removed
    reports exactly that hole."""
    import numpy as np
    p = geo.params(geo.parse_sets(STL + RING + MESHES["ci"]))
    h = p.d_hole_bottom / 25
    # a box of cubes around each hole (narrower than the holes' spacing: no cube in two boxes),
    # three layers above and below the base (the floor and the duct side on cube faces)
    a = np.arange(-p.d_hole_top / 2 - 2 * h, p.d_hole_top / 2 + 2 * h, h) + h / 2
    az = (np.arange(-round(p.t_base / h) - 3, 3) + 0.5) * h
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
    p0 = geo.params(geo.parse_sets(STL + RING + MESHES["all-holes"] + ["capsule_level=0"]))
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
    analytic_volume() less the inlet pipe above it, pi r_inlet^2 l_inlet) to 2 % (measured: +1.35 %
    under the flat annulus, 2.7 cells high; the inclined top's within 1 %); their number is that
    volume over (0.55 mm)^3 to 10 % (the snapped cells at the walls are not cubes)."""
    import math
    import numpy as np
    r, out = _gas_mesh(stl, tmp_path, "ci")
    assert r.returncode in (0, 3), r.stderr[-2000:]
    case = tmp_path / "ci" / "case"
    p = geo.params(geo.parse_sets(STL + RING + MESHES["ci"]))
    assert p.capsule_level == 1
    C, V = gm.case_cells(case)
    lev = gm._cell_levels(case)
    z0, z1, rc = gm.capsule_cylinder(p)
    x, y, z = (C * 1e3).T
    cap = (z > z0) & (z < z1) & (np.hypot(x, y) < rc)
    closed = geo.analytic_volume(p)["capsule"] - math.pi * p.r_inlet ** 2 * p.l_inlet
    assert lev[cap].min() >= 1
    assert V[cap].sum() * 1e9 == pytest.approx(closed, rel=0.02)
    assert cap.sum() == pytest.approx(closed / (p.cell / 2) ** 3, rel=0.10)
