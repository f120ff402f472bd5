"""Helpers of the coupling tests: real coupler, liggghts-tribo and triboGasFoam
processes started by cfd-coupler/run-coupled.py (harness.py conventions)."""
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np

from harness import ROOT, Run, box_head

sys.path.insert(0, str(ROOT / "cfd-coupler"))
from tribocoupler import foamfield  # noqa: E402

PY = "/usr/bin/python3"
RUNNER = ROOT / "cfd-coupler" / "run-coupled.py"
COUPLER = ROOT / "cfd-coupler" / "coupler" / "tribocoupler.py"
FOAM_BIN = ROOT / "build" / "openfoam" / "bin" / "triboGasFoam"

MU, RHO_G = 1.8e-5, 1.2


class CoupledRun(Run):
    """A Run whose stdout is the DEM log; .runner is the run script's output."""

    def __init__(self, proc, workdir):
        self.runner = proc.stdout
        self.returncode = proc.returncode
        self.workdir = Path(workdir)
        dem = self.workdir / "dem.log"
        self.stdout = dem.read_text(errors="replace") if dem.exists() else ""
        c = self.workdir / "coupler.log"
        self.coupler = c.read_text(errors="replace") if c.exists() else ""

    def checks(self):
        import h5py
        with h5py.File(self.workdir / "checks.h5", "r") as f:
            return {k: f[k][()] for k in f}


def run_coupled(script, workdir, coupler_args, dem_np=1, cfd_case=None, cfd_np=1,
                transport="ipc", timeout=240, extra=()):
    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    (workdir / "in.dem").write_text(script)
    cmd = [PY, str(RUNNER), "--dir", str(workdir), "--dem-input", str(workdir / "in.dem"),
           "--dem-np", str(dem_np), "--transport", transport, "--quiet", *extra]
    if cfd_case:
        cmd += ["--cfd-case", str(cfd_case), "--cfd-np", str(cfd_np)]
    cmd += ["--", "--log", "checks.h5", *map(str, coupler_args)]
    proc = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                          errors="replace", timeout=timeout)
    return CoupledRun(proc, workdir)


def granular_head(region, dt, neighbor, boundary="f f f", ntypes=1, friction=0.5):
    """The start of a coupled test scene: a granular box (`region` is the bounds of
    `region reg block`, m) of one soft material, up to the time step."""
    return box_head(region, ntypes, neighbor.split(None, 1)[1], boundary, charge=False) + f"""fix m1 all property/global youngsModulus peratomtype 5e6
fix m2 all property/global poissonsRatio peratomtype 0.3
fix m3 all property/global coefficientRestitution peratomtypepair 1 0.5
fix m4 all property/global coefficientFriction peratomtypepair 1 {friction}
pair_style gran model hertz tangential history
pair_coeff * *
timestep {dt}
"""


def dem_script(body, L=0.05, dt=1e-5, fix="fix cpl all cfd/coupling timeout 10", ntypes=1,
               boundary="f f f", zlo=None, neighbor="neighbor 1e-3 nsq"):
    """A granular box with one material; `body` creates atoms and runs."""
    zl = -L if zlo is None else zlo
    return granular_head(f"-{L} {L} -{L} {L} {zl} {L}", dt, neighbor, boundary, ntypes) + \
        body.replace('FIXCPL', fix) + "\n"


# ---- textbook drag laws, written independently of cfd-coupler/tribocoupler/drag.py
def cd_schiller(re):
    return 24.0 / re * (1 + 0.15 * re ** 0.687) if re < 1000 else 0.44


def k_gidaspow(eps, d, w, rho=RHO_G, mu=MU):
    vp = math.pi * d ** 3 / 6
    if eps < 0.8:
        beta = 150 * (1 - eps) ** 2 * mu / (eps * d ** 2) + 1.75 * (1 - eps) * rho * w / d
    else:
        re = eps * rho * w * d / mu
        beta = 0.75 * cd_schiller(re) * eps * (1 - eps) / d * rho * w * eps ** -2.65
    return vp * beta / (1 - eps)


def k_syamlal(eps, d, w, rho=RHO_G, mu=MU):
    re = rho * d * w / mu
    A = eps ** 4.14
    B = 0.8 * eps ** 1.28 if eps <= 0.85 else eps ** 2.65
    vr = 0.5 * (A - 0.06 * re + math.sqrt((0.06 * re) ** 2 + 0.12 * re * (2 * B - A) + A ** 2))
    cd = (0.63 + 4.8 / math.sqrt(re / vr)) ** 2
    vp = math.pi * d ** 3 / 6
    return vp * 0.75 * eps * rho * cd * w / (vr ** 2 * d)


def k_bvk(eps, d, w, rho=RHO_G, mu=MU):
    phi = 1 - eps
    re = eps * rho * w * d / mu
    F = (10 * phi / (1 - phi) ** 2 + (1 - phi) ** 2 * (1 + 1.5 * math.sqrt(phi))
         + 0.413 * re / (24 * (1 - phi) ** 2)
         * (1 / (1 - phi) + 3 * phi * (1 - phi) + 8.4 * re ** -0.343)
         / (1 + 10 ** (3 * phi) * re ** (-(1 + 4 * phi) / 2)))
    return 3 * math.pi * mu * d * eps ** 2 * F


def k_difelice(eps, d, w, rho=RHO_G, mu=MU):
    re = eps * rho * w * d / mu
    zeta = 3.7 - 0.65 * math.exp(-0.5 * (1.5 - math.log10(re)) ** 2)
    return eps * 3 * math.pi * mu * d * eps ** (1 - zeta)


def k_bvk_poly(eps, d, w, dmean, rho=RHO_G, mu=MU):
    """Beetstra et al. (2007), polydisperse: the monodisperse F at Re of the Sauter mean diameter
    <d>, times eps y + phi y^2 + 0.064 eps y^3 (y = d / <d>); with one size it is k_bvk."""
    phi, y = 1 - eps, d / dmean
    poly = eps * y + phi * y * y + 0.064 * eps * y ** 3
    return k_bvk(eps, dmean, w, rho, mu) * (d / dmean) * poly


LAWS = {"gidaspow": k_gidaspow, "syamlal": k_syamlal, "bvk": k_bvk, "difelice": k_difelice}


def bisect(f, a, b, tol=1e-13):
    fa = f(a)
    for _ in range(200):
        m = 0.5 * (a + b)
        fm = f(m)
        if (fm > 0) == (fa > 0):
            a, fa = m, fm
        else:
            b = m
        if b - a < tol * max(abs(b), 1e-300):
            break
    return 0.5 * (a + b)


# ---- a uniform Cartesian channel case for triboGasFoam ---------------------
HEAD = """FoamFile {{ version 2.0; format ascii; class {cls}; location "{loc}"; object {obj}; }}
"""


def _w(path, cls, loc, body):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(HEAD.format(cls=cls, loc=loc, obj=path.name) + body)


def foam_case(case, lo, hi, n, u_in, model="A", end=0.02, dt=1e-4, nu=MU / RHO_G, rho=RHO_G,
              write=None, axis=0, walls="slip", timeout=60, eps0=1.0, eps_inlet=None,
              grading="(1 1 1)"):
    """Channel along `axis` from lo to hi with n cells: fixedValue inlet
    (interstitial u_in) at lo, p = 0 at the outlet, slip (or noSlip) side walls.
    Coupled through the socket coupler (`coupler on`).  grading: blockMesh's simpleGrading
    (e.g. "(((0.5 10 1) (0.5 5 1)) 1 1)" for 10 then 5 cells along x)."""
    case = Path(case)
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    nx, ny, nz = n
    pts = [(x0, y0, z0), (x1, y0, z0), (x1, y1, z0), (x0, y1, z0),
           (x0, y0, z1), (x1, y0, z1), (x1, y1, z1), (x0, y1, z1)]
    faces = {0: ("(0 4 7 3)", "(1 2 6 5)", "(0 1 5 4) (3 7 6 2) (0 3 2 1) (4 5 6 7)"),
             2: ("(0 3 2 1)", "(4 5 6 7)", "(0 4 7 3) (1 2 6 5) (0 1 5 4) (3 7 6 2)")}[axis]
    _w(case / "system" / "blockMeshDict", "dictionary", "system", f"""scale 1;
vertices ({' '.join('(%r %r %r)' % p for p in pts)});
blocks (hex (0 1 2 3 4 5 6 7) ({nx} {ny} {nz}) simpleGrading {grading});
edges ();
boundary
(
    inlet  {{ type patch; faces ({faces[0]}); }}
    outlet {{ type patch; faces ({faces[1]}); }}
    walls  {{ type wall; faces ({faces[2]}); }}
);
mergePatchPairs ();
""")
    nsteps = int(round(end / dt))
    _w(case / "system" / "controlDict", "dictionary", "system", f"""application triboGasFoam;
startFrom startTime; startTime 0; stopAt endTime; endTime {end!r}; deltaT {dt!r};
writeControl timeStep; writeInterval {write or nsteps}; purgeWrite 0; writeFormat ascii;
writePrecision 17; writeCompression off; timeFormat general; timePrecision 8;
runTimeModifiable false;
""")
    _w(case / "system" / "fvSchemes", "dictionary", "system", """ddtSchemes { default Euler; }
gradSchemes { default Gauss linear; }
divSchemes { default none; div(phi,U) Gauss linear; div((nuEps*dev2(T(grad(U))))) Gauss linear; }
laplacianSchemes { default Gauss linear corrected; }
interpolationSchemes { default linear; }
snGradSchemes { default corrected; }
""")
    _w(case / "system" / "fvSolution", "dictionary", "system", """solvers
{
    p { solver PCG; preconditioner DIC; tolerance 1e-12; relTol 0; }
    pFinal { $p; }
    U { solver smoothSolver; smoother symGaussSeidel; tolerance 1e-12; relTol 0; }
}
PISO { nCorrectors 2; nNonOrthogonalCorrectors 0; pRefCell 0; pRefValue 0; }
""")
    _w(case / "constant" / "transportProperties", "dictionary", "constant",
       f"nu [0 2 -1 0 0 0 0] {nu!r};\nrho [1 -3 0 0 0 0 0] {rho!r};\n")
    _w(case / "constant" / "couplingProperties", "dictionary", "constant",
       f"modelType {model};\nddtVoidfraction on;\nviscousStress full;\ncoupler on;\n"
       f"couplerTimeout {timeout};\n")
    uvec = [0.0, 0.0, 0.0]
    uvec[axis] = u_in
    uv = "(%r %r %r)" % tuple(uvec)
    wall_u = "slip" if walls == "slip" else "noSlip"
    _w(case / "0" / "U", "volVectorField", "0", f"""dimensions [0 1 -1 0 0 0 0];
internalField uniform {uv};
boundaryField
{{
    inlet  {{ type fixedValue; value uniform {uv}; }}
    outlet {{ type zeroGradient; }}
    walls  {{ type {wall_u}; }}
}}
""")
    _w(case / "0" / "p", "volScalarField", "0", """dimensions [0 2 -2 0 0 0 0];
internalField uniform 0;
boundaryField
{
    inlet  { type fixedFluxPressure; value uniform 0; }
    outlet { type fixedValue; value uniform 0; }
    walls  { type fixedFluxPressure; value uniform 0; }
}
""")
    inlet_eps = ("type zeroGradient;" if eps_inlet is None
                 else f"type fixedValue; value uniform {eps_inlet!r};")
    _w(case / "0" / "voidfraction", "volScalarField", "0", f"""dimensions [0 0 0 0 0 0 0];
internalField uniform {eps0!r};
boundaryField {{ inlet {{ {inlet_eps} }} outlet {{ type zeroGradient; }} walls {{ type zeroGradient; }} }}
""")
    return case


def foam_field(case, time, name):
    """Internal field values of an ASCII field file (a list of tuples, one a cell; a uniform field one)."""
    return foamfield.values(Path(case) / time / name)


def last_time(case):
    ts = [p.name for p in Path(case).iterdir() if p.is_dir() and p.name.replace(".", "").replace("e-", "").isdigit()]
    return max(ts, key=float)


# ---- any OpenFOAM mesh (coupling.locate = "mesh", docs/coupling-mesh.md) ----------
def foam_run(case, *args, timeout=300):
    """An OpenFOAM utility in `case` (its output in case/log.NAME); fails the test on error."""
    r = subprocess.run(["bash", "-c", f". {ROOT}/cfd-coupler/openfoam-env.sh && cd {case} && "
                        + " ".join(map(str, args)) + f" > log.{args[0]} 2>&1"], timeout=timeout)
    assert r.returncode == 0, (Path(case) / f"log.{args[0]}").read_text(errors="replace")[-3000:]


def _stl(path, name, quads):
    """An ASCII STL solid of planar quads (4 corners each, counter-clockwise seen from outside)."""
    out = [f"solid {name}"]
    for q in quads:
        for tri in ((q[0], q[1], q[2]), (q[0], q[2], q[3])):
            a, b, c = (np.array(v, float) for v in tri)
            n = np.cross(b - a, c - a)
            n /= np.linalg.norm(n)
            out += [f"  facet normal {n[0]:.9g} {n[1]:.9g} {n[2]:.9g}", "    outer loop"]
            out += [f"      vertex {v[0]!r} {v[1]!r} {v[2]!r}" for v in tri]
            out += ["    endloop", "  endfacet"]
    out.append(f"endsolid {name}")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(out) + "\n")


def snappy_box(case, lo, hi, cell, refine_lo, refine_hi, **kw):
    """The channel case of foam_case (patches inlet at x = lo, outlet at x = hi, walls), meshed by
    snappyHexMesh from three STL files of the box (constant/triSurface): a background blockMesh of
    cubes of `cell` one cell beyond the box (its faces on the box's faces), castellated, the cells
    in the box refine_lo..refine_hi split once (level 1: split-hex polyhedra at the level change).
    kw: foam_case's keywords."""
    case = Path(case)
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    n = np.rint((hi - lo) / cell).astype(int) + 2
    foam_case(case, tuple(lo - cell), tuple(hi + cell), tuple(n), **kw)
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    P = lambda x, y, z: (x, y, z)   # noqa: E731
    _stl(case / "constant" / "triSurface" / "inlet.stl", "inlet",
         [(P(x0, y0, z0), P(x0, y0, z1), P(x0, y1, z1), P(x0, y1, z0))])
    _stl(case / "constant" / "triSurface" / "outlet.stl", "outlet",
         [(P(x1, y0, z0), P(x1, y1, z0), P(x1, y1, z1), P(x1, y0, z1))])
    _stl(case / "constant" / "triSurface" / "walls.stl", "walls",
         [(P(x0, y0, z0), P(x1, y0, z0), P(x1, y0, z1), P(x0, y0, z1)),
          (P(x0, y1, z0), P(x0, y1, z1), P(x1, y1, z1), P(x1, y1, z0)),
          (P(x0, y0, z0), P(x0, y1, z0), P(x1, y1, z0), P(x1, y0, z0)),
          (P(x0, y0, z1), P(x1, y0, z1), P(x1, y1, z1), P(x0, y1, z1))])
    inside = lo + 0.37 * (hi - lo)
    (case / "system" / "meshQualityDict").write_text(
        HEAD.format(cls="dictionary", loc="system", obj="meshQualityDict")
        + '#includeEtc "caseDicts/meshQualityDict"\n')
    _w(case / "system" / "snappyHexMeshDict", "dictionary", "system", f"""
castellatedMesh true;
snap            false;   // the box faces are faces of the background mesh: castellated is exact
addLayers       false;
geometry
{{
    inlet.stl  {{ type triSurfaceMesh; name inlet; }}
    outlet.stl {{ type triSurfaceMesh; name outlet; }}
    walls.stl  {{ type triSurfaceMesh; name walls; }}
    refineBox  {{ type searchableBox; min ({' '.join(map(repr, refine_lo))}); max ({' '.join(map(repr, refine_hi))}); }}
}}
castellatedMeshControls
{{
    maxLocalCells 1000000; maxGlobalCells 2000000; minRefinementCells 0; maxLoadUnbalance 0.1;
    nCellsBetweenLevels 1;
    handleSnapProblems false;
    features ();
    refinementSurfaces
    {{
        inlet  {{ level (0 0); patchInfo {{ type patch; }} }}
        outlet {{ level (0 0); patchInfo {{ type patch; }} }}
        walls  {{ level (0 0); patchInfo {{ type wall; }} }}
    }}
    resolveFeatureAngle 30;
    refinementRegions {{ refineBox {{ mode inside; levels ((1e15 1)); }} }}
    locationInMesh ({inside[0]!r} {inside[1]!r} {inside[2]!r});
    allowFreeStandingZoneFaces true;
}}
snapControls
{{
    nSmoothPatch 3; tolerance 2.0; nSolveIter 30; nRelaxIter 5; nFeatureSnapIter 10;
    implicitFeatureSnap false; explicitFeatureSnap false; multiRegionFeatureSnap false;
}}
addLayersControls
{{
    relativeSizes true; layers {{ }} expansionRatio 1.0; finalLayerThickness 0.3; minThickness 0.1;
    nGrow 0; featureAngle 60; nRelaxIter 3; nSmoothSurfaceNormals 1; nSmoothNormals 3;
    nSmoothThickness 10; maxFaceThicknessRatio 0.5; maxThicknessToMedialRatio 0.3;
    minMedialAxisAngle 90; nBufferCellsNoExtrude 0; nLayerIter 50;
}}
meshQualityControls {{ #include "meshQualityDict" nSmoothScale 4; errorReduction 0.75; }}
mergeTolerance 1e-6;
""")
    foam_run(case, "blockMesh")
    foam_run(case, "snappyHexMesh", "-overwrite")
    # the background's outer patch has no face left: the fields need an entry all the same
    for f in (case / "0").iterdir():
        t = f.read_text()
        f.write_text(t.replace("boundaryField\n{", "boundaryField\n{\n    \".*\" { type zeroGradient; }", 1)
                     .replace("boundaryField {", "boundaryField { \".*\" { type zeroGradient; }", 1))
    return case


def read_polymesh(case):
    """points (P,3), faces (list of index arrays), owner (F,), neighbour (Fi,) of constant/polyMesh."""
    d = Path(case) / "constant" / "polyMesh"
    return (foamfield.points(d / "points"), [np.array(f, int) for f in foamfield.faces(d / "faces")],
            foamfield.labels(d / "owner"), foamfield.labels(d / "neighbour"))


def brute_force_cells(case, x):
    """The cell of each point x (M,3) by testing every cell of the mesh: a point is in a (convex)
    cell when it is on the inner side of the plane of each of the cell's faces (face centre and
    Newell normal); -1 in none, -2 in more than one.  Independent of OpenFOAM's search."""
    pts, faces, own, nei = read_polymesh(case)
    ncell = int(own.max()) + 1
    fc = np.array([pts[f].mean(axis=0) for f in faces])
    nrm = np.array([0.5 * np.cross(pts[f], pts[np.roll(f, -1)]).sum(axis=0) for f in faces])
    s = np.einsum("mfk,fk->mf", x[:, None, :] - fc[None, :, :], nrm)
    out = np.empty(len(x), int)
    tol = 1e-12 * np.linalg.norm(nrm, axis=1)
    for m in range(len(x)):
        bad = np.zeros(ncell, int)
        np.add.at(bad, own, s[m] > tol)               # outward normal of the owner
        np.add.at(bad, nei, s[m, :len(nei)] < -tol[:len(nei)])   # inward for the neighbour
        c = np.flatnonzero(bad == 0)
        out[m] = c[0] if len(c) == 1 else (-1 if len(c) == 0 else -2)
    return out


def cell_data(case):
    """Cell centres (N,3) and volumes (N,) of an undecomposed case (postProcess at time 0)."""
    foam_run(case, "postProcess", "-func", "writeCellCentres", "-time", "0")
    foam_run(case, "postProcess", "-func", "writeCellVolumes", "-time", "0")
    return (np.array(foam_field(case, "0", "C"), float),
            np.array(foam_field(case, "0", "V"), float)[:, 0])


RHO_CASE = ROOT / "cfd-coupler" / "cases" / "rho-drag-decay"
RR = 8314.47006650544     # J/(kmol K), OpenFOAM v1912's universal gas constant (1e3 N_A k of its constants)


def rho_box_case(case, L, n, p0=2e5, T0=298.15, model="A", end=1e-3, dt=1e-5, timeout=60):
    """A closed box 0..L (n^3 cells, no-slip walls) of air at rest (p0 Pa, T0 K; the perfect gas
    of cfd-coupler/cases/rho-drag-decay: M = 28.96, mu = 1.827e-5 Pa s) for triboRhoGasFoam,
    coupled through the socket coupler."""
    case = Path(case)
    for rel in ("constant/thermophysicalProperties", "constant/turbulenceProperties", "system/fvSchemes",
                "system/fvSolution"):
        (case / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(RHO_CASE / rel, case / rel)
    pts = [(0, 0, 0), (L, 0, 0), (L, L, 0), (0, L, 0), (0, 0, L), (L, 0, L), (L, L, L), (0, L, L)]
    _w(case / "system" / "blockMeshDict", "dictionary", "system", f"""scale 1;
vertices ({' '.join('(%r %r %r)' % p for p in pts)});
blocks (hex (0 1 2 3 4 5 6 7) ({n} {n} {n}) simpleGrading (1 1 1));
edges ();
boundary ( walls {{ type wall; faces ((0 4 7 3) (1 2 6 5) (0 1 5 4) (3 7 6 2) (0 3 2 1) (4 5 6 7)); }} );
mergePatchPairs ();
""")
    nsteps = int(round(end / dt))
    _w(case / "system" / "controlDict", "dictionary", "system", f"""application triboRhoGasFoam;
startFrom startTime; startTime 0; stopAt endTime; endTime {end!r}; deltaT {dt!r};
writeControl timeStep; writeInterval {nsteps}; purgeWrite 0; writeFormat ascii;
writePrecision 17; writeCompression off; timeFormat general; timePrecision 8;
runTimeModifiable false;
""")
    _w(case / "constant" / "couplingProperties", "dictionary", "constant",
       f"modelType {model};\nddtVoidfraction on;\nviscousStress full;\ncoupler on;\ncouplerTimeout {timeout};\n")
    for name, cls, dims, val, bc in (
            ("U", "volVectorField", "[0 1 -1 0 0 0 0]", "(0 0 0)", "noSlip;"),
            ("p", "volScalarField", "[1 -1 -2 0 0 0 0]", repr(p0), "zeroGradient;"),
            ("T", "volScalarField", "[0 0 0 1 0 0 0]", repr(T0), "zeroGradient;"),
            ("voidfraction", "volScalarField", "[0 0 0 0 0 0 0]", "1", "zeroGradient;")):
        _w(case / "0" / name, cls, "0", f"dimensions {dims};\ninternalField uniform {val};\n"
           f"boundaryField {{ walls {{ type {bc} }} }}\n")
    return case


def rho_channel_case(case, lo, hi, n, u_in, p0=1e5, T0=298.15, eps0=1.0, model="A", end=0.02, dt=1e-5,
                     grading="(1 1 1)", timeout=20):
    """foam_case's channel (inlet at x = lo: fixed velocity and T0; outlet: p0 Pa; slip walls) for
    triboRhoGasFoam with the air of cfd-coupler/cases/rho-drag-decay.  p is fixedFluxPressure at
    the inlet and the walls (its normal gradient follows the flux: zeroGradient would set
    grad(p) = 0 on the inlet face, which the particles of the first cells see through cellPoint)."""
    case = foam_case(case, lo, hi, n, u_in, model=model, end=end, dt=dt, eps0=eps0, grading=grading,
                     timeout=timeout)
    for rel in ("constant/thermophysicalProperties", "constant/turbulenceProperties", "system/fvSchemes",
                "system/fvSolution"):
        shutil.copy(RHO_CASE / rel, case / rel)
    (case / "constant" / "transportProperties").unlink()
    cd = case / "system" / "controlDict"
    cd.write_text(cd.read_text().replace("application triboGasFoam;", "application triboRhoGasFoam;"))
    _w(case / "0" / "p", "volScalarField", "0", f"""dimensions [1 -1 -2 0 0 0 0];
internalField uniform {p0!r};
boundaryField
{{
    inlet  {{ type fixedFluxPressure; value uniform {p0!r}; }}
    outlet {{ type fixedValue; value uniform {p0!r}; }}
    walls  {{ type fixedFluxPressure; value uniform {p0!r}; }}
}}
""")
    _w(case / "0" / "T", "volScalarField", "0", f"""dimensions [0 0 0 1 0 0 0];
internalField uniform {T0!r};
boundaryField
{{
    inlet  {{ type fixedValue; value uniform {T0!r}; }}
    outlet {{ type zeroGradient; }}
    walls  {{ type zeroGradient; }}
}}
""")
    return case


def pids_with(tag):
    """The lines 'PID ARGS' of the running processes whose command line holds tag."""
    out = subprocess.run(["ps", "-eo", "pid,args"], stdout=subprocess.PIPE, text=True).stdout
    return [l for l in out.splitlines() if tag in l and "ps -eo" not in l]


def kill_mid_run(run, logdir, tag, name):
    """Starts run() in a thread, waits until the coupler's handshake is done and a few exchanges
    ran (coupler.log in logdir), SIGKILLs the first process whose command line holds tag and name
    (not mpirun), and returns (seconds from the kill until run() returned, the thread still
    alive after 60 s). Asserts a victim was found within 90 s."""
    import signal
    import threading
    import time
    th = threading.Thread(target=run)
    th.start()
    deadline = time.time() + 90
    victims = []
    log = Path(logdir) / "coupler.log"
    while time.time() < deadline and not victims:
        if log.exists() and "handshake done" in log.read_text():
            time.sleep(1.0)   # a few exchanges in
            victims = [l for l in pids_with(tag) if name in l and "mpirun" not in l]
        time.sleep(0.2)
    assert victims, pids_with(tag)
    t0 = time.time()
    os.kill(int(victims[0].split()[0]), signal.SIGKILL)
    th.join(60)
    return time.time() - t0, th.is_alive()
