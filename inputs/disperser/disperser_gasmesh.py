"""The disperser's gas mesh: an OpenFOAM v1912 snappyHexMesh case built from the STL set.

write_case() writes the case (blockMeshDict of a background box of `cell`-sized cubes,
surfaceFeatureExtractDict, snappyHexMeshDict with the patches inlet, outlet, walls, the ring of
the holes refined to `hole_level` and, if `capsule_level` > 0, the capsule to that level); mesh() runs blockMesh, surfaceFeatureExtract, snappyHexMesh,
checkMesh and writeCellVolumes + writeCellCentres (Debian's binaries) with a deadline each and
returns the numbers, with the check of the holes (hole_cells; after a gas run: hole_flow).
"""
import math
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np

import disperser_geometry as geo

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
sys.path.insert(0, str(ROOT / "cfd-coupler"))
from tribocoupler import foamfield as FF  # noqa: E402
from tribocoupler import foamenv as FE  # noqa: E402

HEADER = """FoamFile
{{
    version     2.0;
    format      ascii;
    class       {cls};
    object      {obj};
}}
"""


def _dict(cls, obj, body):
    return HEADER.format(cls=cls, obj=obj) + body


def foam_env():
    """The environment of Debian's OpenFOAM v1912 (tribocoupler.foamenv; the project's solvers need not
    be built for meshing)."""
    try:
        return FE.foam_env(solvers=False, timeout=60)
    except FE.FoamEnvError as e:
        raise RuntimeError(f"disperser: {e}") from None


def background(p):
    """(origin (3,), counts (3,)) of the blockMesh box in mm: cubes of p.cell covering the STL with
    a margin, its planes offset from z = 0 (the floor) by 0.37 cell so no cell face lies on a
    plane of the surface."""
    R = max(p.r_capsule, p.r_duct) + 1.5 * p.cell
    nx = int(math.ceil(2 * R / p.cell))
    z0 = p.z_outlet - 1.5 * p.cell
    z1 = p.z_inlet + 1.5 * p.cell
    k0 = math.floor(z0 / p.cell) - 1
    nz = int(math.ceil(z1 / p.cell)) - k0 + 1
    origin = np.array([-nx * p.cell / 2, -nx * p.cell / 2, (k0 + 0.37) * p.cell])
    return origin, np.array([nx, nx, nz])


def inside_point(p):
    """A point of the gas (mm) in the middle of the duct, off every cell face."""
    z = -p.t_base - 0.5 * p.l_duct + 0.113 * p.cell
    return (0.217 * p.r_duct + 0.131 * p.cell, 0.173 * p.r_duct + 0.079 * p.cell, z)


def write_case(p, stl_dir, case):
    """Writes the snappyHexMesh case for params p into `case` (the STL set copied from stl_dir)."""
    case = Path(case)
    if case.exists():
        shutil.rmtree(case)
    (case / "system").mkdir(parents=True)
    tri = case / "constant" / "triSurface"
    tri.mkdir(parents=True)
    for k in geo.PATCHES:
        shutil.copy(Path(stl_dir) / f"{k}.stl", tri / f"{k}.stl")
    mm = 1e-3
    o, n = background(p)
    ext = o + n * p.cell
    verts = [(o[0], o[1], o[2]), (ext[0], o[1], o[2]), (ext[0], ext[1], o[2]), (o[0], ext[1], o[2]),
             (o[0], o[1], ext[2]), (ext[0], o[1], ext[2]), (ext[0], ext[1], ext[2]), (o[0], ext[1], ext[2])]
    vtxt = "\n".join(f"    ({x * mm:.9g} {y * mm:.9g} {z * mm:.9g})" for x, y, z in verts)
    (case / "system" / "blockMeshDict").write_text(_dict("dictionary", "blockMeshDict", f"""
scale 1;
vertices
(
{vtxt}
);
blocks ( hex (0 1 2 3 4 5 6 7) ({n[0]} {n[1]} {n[2]}) simpleGrading (1 1 1) );
edges ();
boundary ( background {{ type patch; faces ((0 3 2 1) (4 5 6 7) (0 1 5 4) (2 3 7 6) (1 2 6 5) (0 4 7 3)); }} );
"""))
    (case / "system" / "controlDict").write_text(_dict("dictionary", "controlDict", """
application snappyHexMesh;
startFrom startTime; startTime 0; stopAt endTime; endTime 0; deltaT 1;
writeControl timeStep; writeInterval 1; writeFormat ascii; writePrecision 10;
"""))
    (case / "system" / "fvSchemes").write_text(_dict("dictionary", "fvSchemes", """
ddtSchemes { default steadyState; }
gradSchemes { default Gauss linear; }
divSchemes { default none; }
laplacianSchemes { default Gauss linear corrected; }
interpolationSchemes { default linear; }
snGradSchemes { default corrected; }
"""))
    (case / "system" / "fvSolution").write_text(_dict("dictionary", "fvSolution", "\n"))
    (case / "system" / "meshQualityDict").write_text(_dict("dictionary", "meshQualityDict",
                                                           '\n#includeEtc "caseDicts/meshQualityDict"\n'))
    (case / "system" / "surfaceFeatureExtractDict").write_text(_dict("dictionary", "surfaceFeatureExtractDict", """
walls.stl
{
    extractionMethod    extractFromSurface;
    includedAngle       150;
    writeObj            no;
}
"""))
    # the ring of the holes: an annular cylinder from ring_below under the base to ring_above over
    # the floor, r_holes +- ring_width
    rin, rout = (p.r_holes - p.ring_width) * mm, (p.r_holes + p.ring_width) * mm
    za, zb = p.ring_above * mm, -(p.t_base + p.ring_below) * mm
    x, y, z = (c * mm for c in inside_point(p))
    cap_geom, cap_region = capsule_region(p)
    geom = "\n".join(f"    {k}.stl {{ type triSurfaceMesh; name {k}; }}" for k in geo.PATCHES)
    (case / "system" / "snappyHexMeshDict").write_text(_dict("dictionary", "snappyHexMeshDict", f"""
castellatedMesh true;
snap            true;
addLayers       false;

geometry
{{
{geom}
    holeRing
    {{
        type searchableCone;
        point1 (0 0 {zb:.9g}); radius1 {rout:.9g}; innerRadius1 {rin:.9g};
        point2 (0 0 {za:.9g}); radius2 {rout:.9g}; innerRadius2 {rin:.9g};
    }}
    inletJet
    {{
        type searchableCylinder;
        point1 (0 0 0); point2 (0 0 {p.z_inlet * mm + p.cell * mm:.9g}); radius {p.jet_radius * mm:.9g};
    }}{cap_geom}
}}

castellatedMeshControls
{{
    maxLocalCells 5000000;
    maxGlobalCells 20000000;
    minRefinementCells 0;
    maxLoadUnbalance 0.10;
    nCellsBetweenLevels 2;
    features ( {{ file "walls.eMesh"; level 0; }} );
    refinementSurfaces
    {{
        walls  {{ level (0 0); patchInfo {{ type wall; }} }}
        inlet  {{ level (0 0); patchInfo {{ type patch; }} }}
        outlet {{ level (0 0); patchInfo {{ type patch; }} }}
    }}
    resolveFeatureAngle 30;
    refinementRegions
    {{
        holeRing {{ mode inside; levels ((1e15 {p.hole_level})); }}
        inletJet {{ mode inside; levels ((1e15 {p.hole_level})); }}{cap_region}
    }}
    locationInMesh ({x:.9g} {y:.9g} {z:.9g});
    allowFreeStandingZoneFaces true;
}}

snapControls
{{
    nSmoothPatch 3;
    tolerance 2.0;
    nSolveIter 100;
    nRelaxIter 5;
    nFeatureSnapIter 10;
    implicitFeatureSnap false;
    explicitFeatureSnap true;
    multiRegionFeatureSnap true;
}}

addLayersControls
{{
    relativeSizes true;
    layers {{ }}
    expansionRatio 1.0;
    finalLayerThickness 0.3;
    minThickness 0.1;
    nGrow 0;
    featureAngle 60;
    nRelaxIter 3;
    nSmoothSurfaceNormals 1;
    nSmoothNormals 3;
    nSmoothThickness 10;
    maxFaceThicknessRatio 0.5;
    maxThicknessToMedialRatio 0.3;
    minMedialAxisAngle 90;
    nBufferCellsNoExtrude 0;
    nLayerIter 50;
}}

meshQualityControls
{{
    #include "meshQualityDict"
    nSmoothScale 4;
    errorReduction 0.75;
}}

mergeTolerance 1e-6;
"""))
    return case


def capsule_cylinder(p):
    """(z0, z1, radius) in mm of the capsule's refinement region: the cylinder 0 < z < h_centre,
    r < r_capsule (the well, the lip, the gap under the inclined top, the annulus)."""
    return 0.0, p.h_centre, p.r_capsule


def capsule_region(p):
    """The snappyHexMeshDict text of the capsule's refinement (geometry entry, region entry): empty
    when capsule_level is 0, so the dictionaries of every other mesh stay as they were."""
    if not p.capsule_level:
        return "", ""
    mm = 1e-3
    z0, z1, r = capsule_cylinder(p)
    return ("\n    capsule\n    {\n        type searchableCylinder;\n"
            f"        point1 (0 0 {z0 * mm:.9g}); point2 (0 0 {z1 * mm:.9g}); radius {r * mm:.9g};\n    }}",
            f"\n        capsule {{ mode inside; levels ((1e15 {p.capsule_level})); }}")


class ToolError(RuntimeError):
    """An OpenFOAM tool failed or passed its deadline (run_tool)."""


class MeshError(ToolError):
    """A mesh the scene cannot use (a failed check, a patch without faces)."""


def run_tool(case, args, log, timeout, env=None):
    """Runs one OpenFOAM tool `args` in `case` (output in case/log.LOG) within `timeout` s, in
    Debian's OpenFOAM environment (`env`, default foam_env()); returns the log's text.  Raises
    ToolError naming the tool and its log if it fails or is not done by the deadline."""
    env = env or foam_env()
    with open(Path(case) / f"log.{log}", "w") as fh:
        try:
            r = subprocess.run(args, cwd=case, env=env, stdout=fh, stderr=subprocess.STDOUT, timeout=timeout)
        except subprocess.TimeoutExpired:
            raise ToolError(f"disperser: {' '.join(args)} did not finish within {timeout} s "
                            f"(log: {case}/log.{log})") from None
    if r.returncode != 0:
        tail = (Path(case) / f"log.{log}").read_text(errors="replace")[-2000:]
        raise ToolError(f"disperser: {' '.join(args)} failed (exit {r.returncode}); log {case}/log.{log}:\n{tail}")
    return (Path(case) / f"log.{log}").read_text(errors="replace")


def read_boundary(case):
    """{patch: (type, nFaces)} of constant/polyMesh/boundary."""
    b = FF.patches(Path(case) / "constant" / "polyMesh" / "boundary")
    return {k: (v["type"], v["nFaces"]) for k, v in b.items() if "type" in v}


# --- the twelve holes: cells in each, gas through each ---------------------------------------------
# A hole has cells when the cells whose centres lie in its tapered volume (the frustum of
# d_hole_top at z = 0 to d_hole_bottom at z = -t_base) hold at least HOLE_MIN_FILL of the frustum's
# volume; it carries gas when its mass flux is at least HOLE_MIN_FLOW of the mean hole's.  On the
# CI's coarse mesh snappyHexMesh closes the 8 holes off the x and y axes (their fill is 0); an open
# hole of the meshes measured fills 0.8-1.0 of its frustum.
HOLE_MIN_FILL = 0.5
HOLE_MIN_FLOW = 0.2


def hole_of_cells(C, p):
    """The hole (0 .. n_holes-1) each cell centre C (N x 3, m) lies in, -1 outside every hole."""
    x, y, z = (C[:, i] * 1e3 for i in range(3))
    out = np.full(len(C), -1)
    near = np.flatnonzero((z > -p.t_base) & (z < 0) & (np.abs(np.hypot(x, y) - p.r_holes)
                                                       < max(p.d_hole_top, p.d_hole_bottom) / 2))
    hc = p.hole_centres()
    k = np.rint(np.arctan2(y[near], x[near]) / (2 * np.pi / p.n_holes)).astype(int) % p.n_holes
    r = np.hypot(x[near] - hc[k, 0], y[near] - hc[k, 1])
    zeta = (z[near] + p.t_base) / p.t_base            # 0 at the duct side, 1 at the floor
    inside = r < 0.5 * (p.d_hole_bottom + (p.d_hole_top - p.d_hole_bottom) * zeta)
    out[near[inside]] = k[inside]
    return out


def hole_angle(p, k):
    return 360.0 * k / p.n_holes


def hole_cells(C, V, p):
    """Per hole: the cells whose centres lie in it, their volume (mm^3) and its fraction of the
    frustum's volume ('fill'), and whether the hole has cells (fill >= HOLE_MIN_FILL)."""
    h = hole_of_cells(C, p)
    frustum = geo.analytic_volume(p)["holes"] / p.n_holes
    out = []
    for k in range(p.n_holes):
        vol = float(V[h == k].sum() * 1e9)
        out.append({"hole": k, "angle_deg": hole_angle(p, k), "cells": int((h == k).sum()),
                    "volume_mm3": vol, "fill": vol / frustum, "open": vol / frustum >= HOLE_MIN_FILL})
    return out


def hole_flow(C, V, U, rho, p):
    """Per hole: its mass flux down into the duct (kg/s), the mean over the hole's length of the
    flux through its cross-sections (sum of -rho U_z V over its cells / t_base), its fraction of
    the mean hole's, and whether it carries gas (>= HOLE_MIN_FLOW)."""
    h = hole_of_cells(C, p)
    rho = np.broadcast_to(rho, (len(C),))
    q = np.array([float(np.sum(-rho[h == k] * U[h == k, 2] * V[h == k])) / (p.t_base * 1e-3)
                  for k in range(p.n_holes)])
    mean = q.mean()
    return [{"hole": k, "angle_deg": hole_angle(p, k), "mass_flux_kg_s": float(q[k]),
             "of_mean": float(q[k] / mean) if mean > 0 else 0.0,
             "carries_gas": bool(mean > 0 and q[k] >= HOLE_MIN_FLOW * mean)} for k in range(p.n_holes)]


def holes_message(holes, key, what):
    """None if every hole passes `key`, else a warning naming the holes that do not, with numbers."""
    bad = [h for h in holes if not h[key]]
    if not bad:
        return None
    num = "fill" if key == "open" else "of_mean"
    return (f"disperser: WARNING: {len(holes) - len(bad)} of the {len(holes)} holes {what}; missing: "
            + ", ".join(f"hole {h['hole']} at {h['angle_deg']:g} deg ({num} {h[num]:.2f})" for h in bad)
            + f"; the other holes' {num} {min(h[num] for h in holes if h[key]):.2f}-"
              f"{max(h[num] for h in holes if h[key]):.2f}" * (len(bad) < len(holes)))


def case_cells(case, env=None):
    """Cell centres (m) and volumes (m^3) of a meshed case (constant/C, constant/V; written by
    postProcess writeCellCentres / writeCellVolumes if missing)."""
    case = Path(case)
    d = case / "constant"
    if not (d / "C").exists() or not (d / "V").exists():
        run_tool(case, ["postProcess", "-constant", "-funcs", "(writeCellVolumes writeCellCentres)"],
                 "writeCells", 600, env)
    return FF.array(d / "C", 3), FF.array(d / "V", 1)[:, 0]


def parse_checkmesh(log):
    """(cells, failed checks, total volume m^3, ok) from checkMesh's output."""
    cells = int(re.search(r"^\s*cells:\s+(\d+)", log, re.M).group(1))
    m = re.search(r"Failed (\d+) mesh checks", log)
    failed = int(m.group(1)) if m else 0
    ok = "Mesh OK." in log and failed == 0
    tv = re.search(r"Total volume = ([0-9.eE+-]+[0-9])", log)
    return cells, failed, float(tv.group(1)) if tv else float("nan"), ok


def mesh(case, p, timeout=900):
    """Runs the meshing tools in `case`; returns the numbers (cells, patches, sizes, checks).
    Raises ToolError (naming the log) if a tool fails or passes the deadline, MeshError if checkMesh
    reports a failed check or a patch has no faces (check_patches)."""
    case = Path(case)
    env = foam_env()
    run_tool(case, ["blockMesh"], "blockMesh", timeout, env)
    run_tool(case, ["surfaceFeatureExtract"], "surfaceFeatureExtract", timeout, env)
    run_tool(case, ["snappyHexMesh", "-overwrite"], "snappyHexMesh", timeout, env)
    log = run_tool(case, ["checkMesh", "-constant"], "checkMesh", timeout, env)
    cells, failed, vtot, ok = parse_checkmesh(log)
    C, vol = case_cells(case, env)
    h = np.cbrt(vol) * 1e3      # mm
    lev = _cell_levels(case)
    boundary = read_boundary(case)
    out = {
        "cells": cells, "failed_checks": failed, "mesh_ok": ok, "patches": boundary,
        "volume_mm3": vtot * 1e9, "analytic_volume_mm3": geo.analytic_volume(p)["total"],
        "mean_size_mm": float(np.cbrt(vol.sum() / len(vol)) * 1e3),
        "refined_size_mm": p.cell / 2 ** p.hole_level,
        "refined_cells": int((lev >= p.hole_level).sum()) if lev is not None else -1,
        "size_p01_mm": float(np.quantile(h, 0.01)),
        "size_median_mm": float(np.median(h)),
        "size_p01_ring_mm": float(np.quantile(h[lev >= p.hole_level], 0.01)) if lev is not None and p.hole_level else float("nan"),
        "size_median_ring_mm": float(np.median(h[lev >= p.hole_level])) if lev is not None and p.hole_level else float("nan"),
    }
    out["holes"] = hole_cells(C, vol, p)
    out["holes_open"] = sum(h["open"] for h in out["holes"])
    if not ok:
        raise MeshError(f"disperser: checkMesh reports {failed} failed checks (log {case}/log.checkMesh)")
    check_patches(out, case)
    return out


def check_patches(r, case):
    """Raises MeshError if a patch of the STL set has no faces in the mesh of numbers `r` (mesh()'s
    result, or the one cached in a scene's gasmesh/mesh.json).  snappyHexMesh keeps only the region
    of locationInMesh: a part of the gas cut off from it (a gap of the STL narrower than the cells
    there) takes its patches along, and checkMesh passes the rest."""
    missing = [k for k in geo.PATCHES if r["patches"].get(k, ("", 0))[1] == 0]
    if missing:
        raise MeshError(f"disperser: the gas mesh has no faces on patch {', '.join(missing)} (volume "
                        f"{r['volume_mm3']:.1f} of the closed form's {r['analytic_volume_mm3']:.1f} mm^3: "
                        f"snappyHexMesh cut a part of the gas off; refine it, e.g. capsule_level; "
                        f"log {case}/log.snappyHexMesh)")


def _cell_levels(case):
    f = Path(case) / "constant" / "polyMesh" / "cellLevel"
    return FF.labels(f) if f.exists() else None
