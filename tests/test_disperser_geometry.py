"""The disperser's geometry (inputs/disperser/): the STL set is a closed, outward-oriented surface
whose volume is the closed-form volume of the parametric solid, with the twelve tapered holes where
the parameters put them; LIGGGHTS reads it and keeps particles inside; snappyHexMesh meshes it
with the named patches and checkMesh passes; bad parameters are refused by name.
Real tools (gmsh/OpenCASCADE, liggghts-tribo, Debian's OpenFOAM v1912), no mocks."""
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import harness

SCENE = harness.ROOT / "inputs" / "disperser"
sys.path.insert(0, str(SCENE))
import disperser_geometry as geo  # noqa: E402

CLI = SCENE / "disperser.py"

# The STL is the parametric surface to within the chords of its triangles: the largest chord
# (stl_size 0.6 mm) on the smallest radius of curvature of the big surfaces (the 12 mm capsule and
# duct walls) cuts off h^2/(6 R^2) = 4e-4 of their volume, the hole and lip curvatures
# (20 chords per 2 pi) less in absolute terms.  Stated tolerance: 0.1 %, below the holes'
# 1.43 % share (129.7 of 9059.3 mm^3), so a missing or unfused set of holes fails the check.
VOLUME_TOL = 1e-3


@pytest.fixture(scope="module")
def stl_set(tmp_path_factory):
    out = tmp_path_factory.mktemp("disperser-stl")
    p = geo.Params()
    summary = geo.write_stl_set(p, out)
    return p, out, summary


def _soup(out):
    return {k: geo.read_stl(out / f"{k}.stl") for k in geo.PATCHES}


def test_cad_volume_is_the_closed_form(stl_set):
    p, _, s = stl_set
    v = geo.analytic_volume(p)
    assert s["cad_volume_mm3"] == pytest.approx(v["total"], rel=1e-9)
    # the closed form itself: a plain cylinder of the capsule's radius and the mean height, less
    # the lip, bounds the capsule part from above and below (it is a cone frustum, not a cylinder)
    lo = math.pi * p.r_capsule ** 2 * p.h_rim
    hi = math.pi * p.r_capsule ** 2 * p.h_centre
    assert lo < v["capsule"] < hi
    assert v["holes"] / v["total"] > 3 * VOLUME_TOL     # the check below can see the holes


def test_the_funnel_solid_is_the_closed_form(tmp_path):
    """Session 9's duct (geo.FUNNEL: a cone from r_duct 12 to a 4 mm outlet pipe), which the
    defaults' straight duct no longer exercises: the CAD solid's volume is the closed form's, the
    STL set's to VOLUME_TOL, and the outlet disc faces down inside r_outlet."""
    p = geo.Params(**geo.FUNNEL)
    s = geo.write_stl_set(p, tmp_path)
    v = geo.analytic_volume(p)
    assert s["cad_volume_mm3"] == pytest.approx(v["total"], rel=1e-9)
    # the duct part: the cylinder, the cone frustum pi L (r1^2 + r1 r2 + r2^2) / 3 and the pipe
    r1, r2 = p.r_duct, p.r_outlet
    assert v["duct"] == pytest.approx(math.pi * (r1 ** 2 * p.l_duct + p.l_funnel * (r1 * r1 + r1 * r2 + r2 * r2) / 3
                                                 + r2 ** 2 * p.l_outlet), rel=1e-12)
    soups = _soup(tmp_path)
    pts, tri = geo.weld(np.concatenate([x for x, _ in soups.values()]))
    assert abs(geo.signed_volume(pts, tri) * 1e9 / v["total"] - 1) < VOLUME_TOL
    ov, on = soups["outlet"]
    assert np.all(on[:, 2] < 0)
    assert np.hypot(ov[..., 0], ov[..., 1]).max() * 1e3 <= p.r_outlet + 1e-6
    assert ov[..., 2].ravel() * 1e3 == pytest.approx(np.full(ov[..., 2].size, p.z_outlet), abs=1e-6)


def test_the_flat_annulus_solid_is_the_closed_form(tmp_path):
    """A flat annulus (l_annulus > 0: the top inclined from h_centre at r_inlet to h_rim at
    r_capsule - l_annulus, flat beyond): the CAD solid's volume is the closed form's, and the
    capsule's closed form (with the inlet pipe) is the cylinder of the nozzle's radius up to z_inlet,
    the cone frustum of the incline and the flat ring, by hand, less the lip's half torus;
    top_height is flat over the annulus."""
    p = geo.Params(l_annulus=5.5)
    s = geo.write_stl_set(p, tmp_path)
    v = geo.analytic_volume(p)
    assert s["cad_volume_mm3"] == pytest.approx(v["total"], rel=1e-9)
    a, b, R = p.r_inlet, p.r_capsule - p.l_annulus, p.r_capsule
    hc, hr = p.h_centre, p.h_rim
    # the frustum between r = a and r = b under the linear top: 2 pi int r h(r) dr
    k = (hc - hr) / (b - a)
    frustum = 2 * math.pi * ((hc + k * a) * (b * b - a * a) / 2 - k * (b ** 3 - a ** 3) / 3)
    cap = math.pi * a * a * p.z_inlet + frustum + math.pi * (R * R - b * b) * hr
    lip = math.pi ** 2 * (p.r_well + p.r_lip) * p.r_lip ** 2
    assert v["capsule"] == pytest.approx(cap - lip, rel=1e-12)
    assert v["capsule"] < geo.analytic_volume(geo.Params(l_annulus=0))["capsule"]
    assert p.top_height(b) == pytest.approx(hr) and p.top_height(b + 2.0) == pytest.approx(hr)
    assert p.top_height(a) == pytest.approx(hc) and p.top_height(0.5 * (a + b)) == pytest.approx(0.5 * (hc + hr))
    soups = _soup(tmp_path)
    pts, tri = geo.weld(np.concatenate([x for x, _ in soups.values()]))
    assert abs(geo.signed_volume(pts, tri) * 1e9 / v["total"] - 1) < VOLUME_TOL
    # no wall point above the top (the flat part included)
    r = np.hypot(pts[:, 0], pts[:, 1]) * 1e3
    cap_pts = (pts[:, 2] > 0) & (r < p.r_capsule - 1e-6) & (r > p.r_inlet + 1e-6)
    assert np.all(pts[cap_pts, 2] * 1e3 <= p.top_height(r[cap_pts]) + 1e-6)


def test_stl_set_is_closed_oriented_and_has_the_volume(stl_set):
    p, out, s = stl_set
    soups = _soup(out)
    verts = np.concatenate([v for v, _ in soups.values()])
    norms = np.concatenate([n for _, n in soups.values()])
    pts, tri = geo.weld(verts)
    # every edge in exactly two triangles, traversed once each way (consistent orientation)
    de = geo.edges_of(tri)
    n = len(pts)
    und = np.sort(de, axis=1)
    _, cnt = np.unique(und[:, 0] * n + und[:, 1], return_counts=True)
    assert np.all(cnt == 2), f"{int((cnt != 2).sum())} edges not shared by exactly two triangles"
    _, dcnt = np.unique(de[:, 0] * n + de[:, 1], return_counts=True)
    assert np.all(dcnt == 1), "an edge traversed twice the same way: inconsistent orientation"
    # no degenerate triangle; the stored normals agree with the winding
    cr = np.cross(verts[:, 1] - verts[:, 0], verts[:, 2] - verts[:, 0])
    area = 0.5 * np.linalg.norm(cr, axis=1)
    assert area.min() > 1e-14
    assert np.all(np.einsum("ij,ij->i", cr, norms) > 0)
    # outward: the enclosed volume is positive and equals the closed form
    vol = geo.signed_volume(pts, tri) * 1e9     # mm^3
    ref = geo.analytic_volume(p)["total"]
    assert vol > 0
    assert abs(vol / ref - 1) < VOLUME_TOL, (vol, ref)
    # outward, locally: a point just outside every inlet/outlet triangle lies beyond the solid
    for k, sign in (("inlet", 1), ("outlet", -1)):
        assert np.all(np.sign(soups[k][1][:, 2]) == sign)
    assert s["triangles"] == {k: len(soups[k][0]) for k in geo.PATCHES}


def _circle_centre(loop):
    """Centre of the least-squares circle through a loop's points (x^2 + y^2 = 2 a x + 2 b y + c):
    the vertex mean drifts by 0.1 mm on the 3.2 mm mouths, whose cut points are unevenly spaced."""
    x, y = loop[:, 0], loop[:, 1]
    (a, b, _), *_ = np.linalg.lstsq(np.column_stack([2 * x, 2 * y, np.ones_like(x)]), x * x + y * y, rcond=None)
    return np.array([a, b])


def test_twelve_tapered_holes(stl_set):
    p, out, _ = stl_set
    walls = geo.read_stl(out / "walls.stl")[0] * 1e3
    r1, r2 = p.d_hole_top / 2, p.d_hole_bottom / 2
    for frac in (0.1, 0.5, 0.9):      # fraction of the way down through the base
        z = -frac * p.t_base
        lp = geo.loops(geo.section(walls, 2, z))
        assert len(lp) == p.n_holes == 12      # only the holes cross the base
        centres = np.array([_circle_centre(l) for l in lp])
        # angles folded to [-15, 345) deg: the hole on the +x axis may sit a hair below it (its
        # loop's vertex mean, 359.94 deg on the 3.2 mm mouths)
        ang = np.sort((np.degrees(np.arctan2(centres[:, 1], centres[:, 0])) + 15) % 360 - 15)
        assert np.allclose(ang, 360 * np.arange(12) / 12, atol=1.0)
        assert np.allclose(np.hypot(centres[:, 0], centres[:, 1]), p.r_holes, atol=0.1)
        # the cut points of each hole lie on the circle of the taper's radius about the hole's
        # axis, or inside it by at most the sagitta of a chord (<= 3 %)
        r_ref = r1 + (r2 - r1) * frac
        axes = p.hole_centres()
        for l, c in zip(lp, centres):
            axis = axes[np.argmin(np.linalg.norm(axes - c[:2], axis=1))]
            rad = np.linalg.norm(l[:, :2] - axis, axis=1)
            assert rad.max() < r_ref * 1.001 and rad.min() > r_ref * 0.97, (frac, rad.min(), rad.max(), r_ref)
    # above the floor: the outer wall and the two flanks of the lip, nothing else
    lp = geo.loops(geo.section(walls, 2, 0.5 * p.r_lip))
    radii = sorted(float(np.hypot(l[:, 0], l[:, 1]).mean()) for l in lp)
    half = p.r_lip * math.sqrt(1 - 0.25)
    assert radii == pytest.approx([p.r_well + p.r_lip - half, p.r_well + p.r_lip + half, p.r_capsule], abs=0.02)


def test_bad_parameters_are_refused_by_name():
    cases = [("r_holes=13", "r_holes"), ("n_holes=60", "n_holes"), ("h_rim=5", "h_rim"),
             ("d_hole_top=-1", "d_hole_top"), ("d_hole_top=abc", "d_hole_top"), ("n_holes=12.5", "n_holes"),
             ("r_duct=10.2", "r_duct"), ("r_inlet=3", "r_inlet"), ("l_duct=nan", "l_duct"),
             ("bogus=1", "bogus"), ("cell=2", "cell"), ("capsule_level=-1", "capsule_level"),
             ("capsule_level=5", "capsule_level"), ("capsule_level=1.5", "capsule_level"),
             ("l_annulus=-1", "l_annulus"), ("l_annulus=8", "l_annulus")]
    for s, name in cases:
        r = subprocess.run([harness.PY, str(CLI), "info", "--set", s], capture_output=True, text=True, timeout=60)
        assert r.returncode == 2, (s, r.stdout, r.stderr)
        assert name in r.stderr and r.stdout == "", (s, r.stderr)
    r = subprocess.run([harness.PY, str(CLI), "info", "--set", "n_holes=8"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr


def test_bad_parameters_in_a_file_are_refused_by_name(tmp_path):
    for text, name in (("r_holes = 13\n", "r_holes"), ("[capsule]\nr_holes = 9\n", "capsule"),
                       ("n_holes = true\n", "n_holes"), ("r_well = 2.0\nr_inlet = 2.5\n", "r_inlet")):
        f = tmp_path / "p.toml"
        f.write_text(text)
        r = subprocess.run([harness.PY, str(CLI), "stl", str(tmp_path / "stl"), "--params", str(f)],
                           capture_output=True, text=True, timeout=60)
        assert r.returncode == 2 and name in r.stderr, (text, r.stderr)
        assert not (tmp_path / "stl").exists()


def test_docs_table_is_the_parameters():
    """The dimensions table of the page is printed from Params (each value once)."""
    page = (harness.ROOT / "docs" / "disperser-scene.md").read_text()
    assert geo.table_markdown() in page


# --- DEM: LIGGGHTS reads the STL walls and keeps particles inside --------------------------------
def inside(pts, soup):
    """Ray parity test of points (N, 3) against a closed triangle soup (M, 3, 3)."""
    d = np.array([1.0, 0.0123, 0.0071])
    d /= np.linalg.norm(d)
    a, b, c = soup[:, 0], soup[:, 1], soup[:, 2]
    e1, e2 = b - a, c - a
    h = np.cross(d, e2)
    det = np.einsum("ij,ij->i", e1, h)
    lo, hi = soup.min(axis=1), soup.max(axis=1)
    pad = 0.02 * (soup[..., 0].max() - soup[..., 0].min())    # the ray's tilt over the box
    out = np.zeros(len(pts), dtype=bool)
    for k, q in enumerate(pts):
        m = ((lo[:, 1] - pad <= q[1]) & (hi[:, 1] + pad >= q[1]) & (lo[:, 2] - pad <= q[2])
             & (hi[:, 2] + pad >= q[2]) & (hi[:, 0] >= q[0]))
        s = q - a[m]
        u = np.einsum("ij,ij->i", s, h[m]) / det[m]
        qq = np.cross(s, e1[m])
        v = (qq @ d) / det[m]
        t = np.einsum("ij,ij->i", e2[m], qq) / det[m]
        hit = (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0)
        out[k] = hit.sum() % 2 == 1
    return out


DEM = """atom_style granular
atom_modify map array
boundary f f f
newton off
communicate single vel yes
units si
region box block {xl} {xh} {xl} {xh} {zl} {zh} units box
create_box 1 box
neighbor 0.0001 bin
neigh_modify delay 0
{materials}
pair_style gran model hertz tangential history
pair_coeff * *
timestep 1e-6
fix gr all gravity 9.81 vector 0 0 -1
fix walls all mesh/surface file walls.stl type 1
fix inlet all mesh/surface file inlet.stl type 1
fix wall all wall/gran model hertz tangential history mesh n_meshes 2 meshes walls inlet
region well cylinder z 0 0 {rw} {z0} {z1} units box
lattice sc 0.0003
create_atoms 1 region well
group A region well
{above_holes}
group B subtract all A
set group all diameter 0.000109 density 2500
velocity A set 0 0 -0.3 units box
velocity B set 0 0 0 units box
fix hold B setforce 0 0 0
fix integr all nve/sphere
thermo_style custom step atoms
thermo 500
thermo_modify lost ignore norm no
dump d all custom 500 dump.dem id x y z
run 2000
unfix hold
variable vx atom 4.0*random(-1,1,15485863)
variable vy atom 4.0*random(-1,1,32452843)
variable vz atom 4.0*random(0,1,49979687)
velocity A set v_vx v_vy v_vz units box
velocity B set 0 0 -3 units box
run 2000
"""


def test_dem_particles_stay_inside_the_walls(stl_set, tmp_path):
    p, out, _ = stl_set
    for k in geo.PATCHES:
        (tmp_path / f"{k}.stl").write_bytes((out / f"{k}.stl").read_bytes())
    mm = 1e-3
    box = dict(xl=-(p.r_capsule + 0.5) * mm, xh=(p.r_capsule + 0.5) * mm, zl=(p.z_outlet - 0.01) * mm,
               zh=(p.z_inlet + 0.5) * mm, rw=(p.r_well - 0.3) * mm, z0=0.15 * mm, z1=0.8 * mm)
    above = "\n".join(f"create_atoms 1 single {x * mm:.9g} {y * mm:.9g} {0.5 * mm:.9g} units box"
                      for x, y in p.hole_centres())
    script = DEM.format(materials=harness.materials([5e6], [0.3], e=0.7, mu=0.5), above_holes=above, **box)
    # A settles in the well (B, one particle over each hole, held); then the blast: A gets up to
    # 4 m/s in random directions (out of the well, onto the lip, the top, the outer wall, up the
    # inlet, into the holes), B falls through the holes at 3 m/s; the outlet is open
    r = harness.run(script, tmp_path, timeout=600)
    assert r.returncode == 0, r.stdout[-3000:]
    rows = r.thermo()
    n0 = int(rows[0]["Atoms"])
    assert n0 > 50
    frames = _frames(tmp_path / "dump.dem")
    soup = np.concatenate([geo.read_stl(tmp_path / f"{k}.stl")[0] for k in geo.PATCHES])
    rad = 0.5 * 0.109 * mm
    n_a = n0 - p.n_holes
    for step, xyz, ids in frames:
        ins = inside(xyz, soup)
        assert ins.all(), f"step {step}: {int((~ins).sum())} particles outside the walls: {xyz[~ins][:5]}"
        if step == 2000:
            # settled in the well: resting on the floor (centres a radius up, overlap < 1 %),
            # held by the lip
            a = xyz[np.array(ids) <= n_a]
            assert np.hypot(a[:, 0], a[:, 1]).max() < (p.r_well + p.r_lip) * mm
            assert a[:, 2].min() > 0.99 * rad
    # the holes are open to the DEM: every particle over a hole passed into the duct
    ids_b = range(n0 - p.n_holes + 1, n0 + 1)
    zb = np.array([frames[-1][1][frames[-1][2].index(i)][2] for i in ids_b if i in frames[-1][2]])
    assert len(zb) == p.n_holes and np.all(zb < -p.t_base * mm), zb / mm
    last_ids = set(frames[-1][2])
    # particles gone only through the outlet: each one's last position was in the duct or funnel
    gone = [i for i in frames[0][2] if i not in last_ids]
    assert int(rows[-1]["Atoms"]) == len(last_ids)
    assert frames[-1][1].shape[0] + len(gone) == n0
    for i in gone:
        zlast = next(f[1][f[2].index(i)][2] for f in reversed(frames) if i in f[2])
        assert zlast < -p.t_base * mm


def _frames(path):
    lines = Path(path).read_text().splitlines()
    frames = []
    k = 0
    while k < len(lines):
        if lines[k].startswith("ITEM: TIMESTEP"):
            step = int(lines[k + 1])
            n = int(lines[k + 3])
            rows = [l.split() for l in lines[k + 9:k + 9 + n]]
            ids = [int(r[0]) for r in rows]
            xyz = np.array([[float(x) for x in r[1:4]] for r in rows]).reshape(-1, 3)
            frames.append((step, xyz, ids))
            k += 9 + n
        else:
            k += 1
    return [(s, x, i) for s, x, i in frames]


# --- the gas mesh: snappyHexMesh on the same STL set -------------------------------------------------
# Full size (cell 0.46 mm, hole_level 1), one run (docs/disperser-scene.md): 172,529 cells, mean
# size (V/N)^(1/3) = 0.374 mm, 91,453 cells of 0.229 mm in the ring of the holes and the jet,
# checkMesh OK.  The test meshes at twice the cell size (8x fewer cells, ~25 s) and checks the
# count against the closed form (V + (8^level - 1) V_refined) / cell^3 of cubes filling the gas
# volume V, those in the refined regions (the ring of the holes within the gas, the holes, the
# jet's cylinder) split into 8^level: snapped cells at the walls are smaller than cubes, so the
# mesh has more (measured: 1.06 of it at full size, 1.15 at twice the cell size; the previous
# geometry's 1.08 and 1.26), and the refined cells' median size against the level's cell.
COARSE = 2


def refined_volume(p):
    """Closed form (mm^3) of the gas in snappyHexMesh's refined regions: the ring r_holes +-
    ring_width from ring_below under the base to ring_above over the floor (or the top, if lower),
    the holes, and the jet's cylinder (jet_radius, floor to inlet, within the gas). With the
    capsule refined to the same level (capsule_level = hole_level) the capsule's cylinder below
    h_centre holds the ring's part over the floor and the jet's below h_centre, the jet's rest is
    the inlet pipe: the refined gas is the capsule, the holes and the ring under the base."""
    w = p.ring_width
    duct = np.pi * ((p.r_holes + w) ** 2 - (p.r_holes - w) ** 2) * p.ring_below
    if p.capsule_level:
        assert p.capsule_level == p.hole_level and p.jet_radius == p.r_inlet
        v = geo.analytic_volume(p)
        return v["capsule"] + v["holes"] + duct
    r = np.linspace(p.r_holes - w, p.r_holes + w, 2001)
    cap = np.trapz(2 * np.pi * r * np.minimum(p.ring_above, [p.top_height(x) for x in r]), r)
    rj = np.linspace(0, p.jet_radius, 2001)
    jet = np.trapz(2 * np.pi * rj * np.array([p.z_inlet if x < p.r_inlet else p.top_height(x) for x in rj]), rj)
    return cap + duct + geo.analytic_volume(p)["holes"] + jet


def test_gas_mesh_patches_checkmesh_and_cell_sizes(stl_set, tmp_path):
    import disperser_gasmesh as gm
    p0, out, _ = stl_set
    # the capsule refined too: cubes of 0.92 mm over the 1.5 mm flat annulus cut the capsule off
    # (disperser_gasmesh.mesh refuses such a mesh)
    p = geo.params({"cell": p0.cell * COARSE, "capsule_level": 1})
    r = gm.mesh(gm.write_case(p, out, tmp_path / "case"), p, timeout=600)
    assert r["mesh_ok"] and r["failed_checks"] == 0
    assert set(r["patches"]) == {"inlet", "outlet", "walls"}
    assert r["patches"]["walls"][0] == "wall"
    assert r["patches"]["inlet"][0] == r["patches"]["outlet"][0] == "patch"
    assert min(n for _, n in r["patches"].values()) > 0
    # the mesh fills the parametric solid (snapped to within 1 %)
    v = geo.analytic_volume(p)["total"]
    assert r["volume_mm3"] == pytest.approx(v, rel=0.01)
    # the cells: the closed form's cubes, more at the snapped walls; the refined ones half the cell
    # (the paper's ~230 um near the holes at full size)
    closed = (v + (8 ** p.hole_level - 1) * refined_volume(p)) / p.cell ** 3
    assert 0.95 * closed < r["cells"] < 1.3 * closed, (r["cells"], closed)
    assert r["size_median_ring_mm"] == pytest.approx(0.230 * COARSE, rel=0.02)
    assert r["refined_cells"] > 0.2 * r["cells"]


def test_docs_page_sections_and_example(stl_set, tmp_path):
    import re
    page = (harness.ROOT / "docs" / "disperser-scene.md").read_text()
    heads = re.findall(r"^## (\w+)", page, re.M)
    assert heads == ["Syntax", "Examples", "Description", "Output", "Restart", "Restrictions", "Related"]
    (block,) = re.findall(r"```liggghts-disperser\n(.*?)```", page, re.S)
    p, out, _ = stl_set
    for k in geo.PATCHES:
        (tmp_path / f"{k}.stl").write_bytes((out / f"{k}.stl").read_bytes())
    # on two ranks: the STL walls are imported and cut between the ranks (LIGGGHTS' own
    # parallelisation of the mesh); the containment runs on one rank above
    r = harness.run(block, tmp_path, nprocs=2, timeout=300)
    assert r.returncode == 0 and "ERROR" not in r.stdout, r.stdout[-3000:]
    assert "Import and parallelization of mesh walls containing" in r.stdout
    frames = _frames(tmp_path / "dump.example")
    soup = np.concatenate([geo.read_stl(tmp_path / f"{k}.stl")[0] for k in geo.PATCHES])
    assert len(frames[0][2]) > 20 and len(frames[-1][2]) == len(frames[0][2])
    assert inside(frames[-1][1], soup).all()


def test_pulse_estimates_against_the_energy_equation():
    """The quasi-steady jet estimate of the page (isentropic orifices in series, Mach-number form)
    against the energy equation u^2/2 = cp (T0 - T), T = T0 (p/p0)^((g-1)/g); and the paper's
    statement it is chosen for: jets above 200 m/s at 0.5 barg."""
    p = geo.Params()
    e = geo.design_estimates(p)
    g, R, T0 = 1.4, 287.05, 298.15
    cp = g * R / (g - 1)

    def u(p0, p1):
        return math.sqrt(2 * cp * T0 * (1 - (p1 / p0) ** ((g - 1) / g)))
    pc = e["capsule_pressure_bar"]
    assert e["inlet_jet_first_m_per_s"] == pytest.approx(u(1.5, 1.0), rel=1e-9)
    assert e["inlet_jet_steady_m_per_s"] == pytest.approx(u(1.5, pc), rel=1e-9)
    assert e["hole_jet_steady_m_per_s"] == pytest.approx(u(pc, 1.0), rel=1e-9)
    # continuity through the two orifices: rho u A equal, rho from the isentrope of each orifice's
    # reservoir (the inlet's at 1.5 bar, the capsule's at p_c; both at T0: the inlet jet's kinetic
    # energy is dissipated in the capsule)
    a_in = math.pi * (p.r_inlet * 1e-3) ** 2
    a_h = p.n_holes * math.pi * (p.d_hole_bottom * 0.5e-3) ** 2
    m_in = 1.5e5 / (R * T0) * (pc / 1.5) ** (1 / g) * e["inlet_jet_steady_m_per_s"] * a_in
    m_h = pc * 1e5 / (R * T0) * (1.0 / pc) ** (1 / g) * e["hole_jet_steady_m_per_s"] * a_h
    assert m_in == pytest.approx(m_h, rel=1e-6)
    assert m_in * 1e3 == pytest.approx(e["mass_flow_g_per_s"], rel=1e-6)
    assert 1.0 < pc < 1.5
    assert e["inlet_jet_steady_m_per_s"] > 200 and e["inlet_jet_first_m_per_s"] > 200
    assert e["cells_at_400um"] == pytest.approx(140e3, rel=0.05)


def test_the_parameters_drive_the_solid(tmp_path):
    """The page's example `stl DIR --set n_holes=16 --set r_holes=9.5`: 16 holes on the new
    circle, and the closed form follows."""
    r = subprocess.run([harness.PY, str(CLI), "stl", str(tmp_path), "--set", "n_holes=16", "--set", "r_holes=9.5"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    p = geo.params({"n_holes": 16, "r_holes": 9.5})
    soups = _soup(tmp_path)
    pts, tri = geo.weld(np.concatenate([v for v, _ in soups.values()]))
    ref = geo.analytic_volume(p)["total"]
    assert abs(geo.signed_volume(pts, tri) * 1e9 / ref - 1) < VOLUME_TOL
    lp = geo.loops(geo.section(soups["walls"][0] * 1e3, 2, -p.t_base / 2))
    assert len(lp) == 16
    # each hole's centre: the least-squares circle through its section's points (the points' mean
    # leans towards where the triangulation puts more points)
    def centre(l):
        A = np.column_stack([2 * l[:, 0], 2 * l[:, 1], np.ones(len(l))])
        return np.linalg.lstsq(A, l[:, 0] ** 2 + l[:, 1] ** 2, rcond=None)[0][:2]
    c = np.array([centre(l) for l in lp])
    assert np.allclose(np.hypot(c[:, 0], c[:, 1]), 9.5, atol=0.1)
