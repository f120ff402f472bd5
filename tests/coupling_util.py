"""Helpers of the coupling tests: real coupler, liggghts-tribo and triboGasFoam
processes started by cfd-coupler/run-coupled.py (harness.py conventions)."""
import math
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np

from harness import ROOT, Run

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
    return f"""atom_style granular
atom_modify map array
boundary {boundary}
newton off
communicate single vel yes
units si
region reg block {region} units box
create_box {ntypes} reg
{neighbor}
neigh_modify delay 0
fix m1 all property/global youngsModulus peratomtype 5e6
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
              write=None, axis=0, walls="slip", timeout=20, eps0=1.0, eps_inlet=None):
    """Channel along `axis` from lo to hi with n cells: fixedValue inlet
    (interstitial u_in) at lo, p = 0 at the outlet, slip (or noSlip) side walls.
    Coupled through the socket coupler (`coupler on`)."""
    case = Path(case)
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    nx, ny, nz = n
    pts = [(x0, y0, z0), (x1, y0, z0), (x1, y1, z0), (x0, y1, z0),
           (x0, y0, z1), (x1, y0, z1), (x1, y1, z1), (x0, y1, z1)]
    faces = {0: ("(0 4 7 3)", "(1 2 6 5)", "(0 1 5 4) (3 7 6 2) (0 3 2 1) (4 5 6 7)"),
             2: ("(0 3 2 1)", "(4 5 6 7)", "(0 4 7 3) (1 2 6 5) (0 1 5 4) (3 7 6 2)")}[axis]
    _w(case / "system" / "blockMeshDict", "dictionary", "system", f"""scale 1;
vertices ({' '.join('(%r %r %r)' % p for p in pts)});
blocks (hex (0 1 2 3 4 5 6 7) ({nx} {ny} {nz}) simpleGrading (1 1 1));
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
    """Internal field values of an ASCII field file (list of floats or tuples)."""
    import sys
    sys.path.insert(0, str(ROOT / "cfd-coupler" / "tests"))
    import foamfield
    kind, vals = foamfield.read_internal_field(str(Path(case) / time / name))
    return vals


def last_time(case):
    ts = [p.name for p in Path(case).iterdir() if p.is_dir() and p.name.replace(".", "").replace("e-", "").isdigit()]
    return max(ts, key=float)
