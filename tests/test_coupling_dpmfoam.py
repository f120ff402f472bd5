"""triboGasFoam + fix cfd/coupling against Debian's DPMFoam on the same small
case and drag law: a homogeneous suspension in a fully periodic box (64
cells, one 100 um particle per cell, mass loading 16) released at 0.5 m/s into
gas at rest.  DPMFoam's ErgunWenYuDrag is Gidaspow's K_A/eps with the gas
under -grad(p): model B.  Both relax to the common velocity; the mean gas and
particle velocities are compared with each other and with the two-way ODE
  m dv/dt = K_B (u - v),  rho eps du/dt = n K_B (v - u)
(K_B(|u - v|) Gidaspow/eps), within 1 % of v0."""
import math
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest

from coupling_util import MU, RHO_G, granular_head, k_gidaspow, run_coupled
from harness import ROOT

N = 4            # cells per direction
H = 3e-4         # cell size, m (3 d)
L = N * H
D, RHO_P = 1e-4, 1000.0
V0 = 0.5
DT, END, WRITE = 1e-5, 6e-3, 100
NU = MU / RHO_G
FOAM_ENV = f". {ROOT}/cfd-coupler/openfoam-env.sh"


@pytest.fixture(scope="module", autouse=True)
def openfoam_built():
    r = subprocess.run([str(ROOT / "cfd-coupler" / "setup-openfoam.sh")], stdout=subprocess.PIPE,
                       stderr=subprocess.STDOUT, text=True, timeout=900)
    assert r.returncode == 0, r.stdout[-3000:]


HDR = 'FoamFile {{ version 2.0; format ascii; class {cls}; object {obj}; }}\n'


def w(path, cls, body):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(HDR.format(cls=cls, obj=path.name) + body)


def mesh(case):
    w(case / "system" / "blockMeshDict", "dictionary", f"""scale 1;
vertices ((0 0 0) ({L!r} 0 0) ({L!r} {L!r} 0) (0 {L!r} 0) (0 0 {L!r}) ({L!r} 0 {L!r}) ({L!r} {L!r} {L!r}) (0 {L!r} {L!r}));
blocks (hex (0 1 2 3 4 5 6 7) ({N} {N} {N}) simpleGrading (1 1 1));
edges ();
boundary
(
    x0 {{ type cyclic; neighbourPatch x1; faces ((0 4 7 3)); }}
    x1 {{ type cyclic; neighbourPatch x0; faces ((1 2 6 5)); }}
    y0 {{ type cyclic; neighbourPatch y1; faces ((0 1 5 4)); }}
    y1 {{ type cyclic; neighbourPatch y0; faces ((3 7 6 2)); }}
    z0 {{ type cyclic; neighbourPatch z1; faces ((0 3 2 1)); }}
    z1 {{ type cyclic; neighbourPatch z0; faces ((4 5 6 7)); }}
);
mergePatchPairs ();
""")
    w(case / "system" / "controlDict", "dictionary", f"""application none;
startFrom startTime; startTime 0; stopAt endTime; endTime {END!r}; deltaT {DT!r};
writeControl timeStep; writeInterval {WRITE}; purgeWrite 0; writeFormat ascii;
writePrecision 17; writeCompression off; timeFormat general; timePrecision 8;
runTimeModifiable false;
""")
    cyc = "boundaryField { \".*\" { type cyclic; } }\n"
    return cyc


def field(case, name, cls, dim, value, cyc):
    w(case / "0" / name, cls, f"dimensions {dim};\ninternalField uniform {value};\n{cyc}")


def tribo_case(case):
    cyc = mesh(case)
    (case / "system" / "controlDict").write_text(
        (case / "system" / "controlDict").read_text().replace("application none;",
                                                              "application triboGasFoam;"))
    w(case / "system" / "fvSchemes", "dictionary", """ddtSchemes { default Euler; }
gradSchemes { default Gauss linear; }
divSchemes { default none; div(phi,U) Gauss linear; div((nuEps*dev2(T(grad(U))))) Gauss linear; }
laplacianSchemes { default Gauss linear corrected; }
interpolationSchemes { default linear; }
snGradSchemes { default corrected; }
""")
    w(case / "system" / "fvSolution", "dictionary", """solvers
{
    p { solver PCG; preconditioner DIC; tolerance 1e-12; relTol 0; }
    pFinal { $p; }
    U { solver smoothSolver; smoother symGaussSeidel; tolerance 1e-12; relTol 0; }
}
PISO { nCorrectors 2; nNonOrthogonalCorrectors 0; pRefCell 0; pRefValue 0; }
""")
    w(case / "constant" / "transportProperties", "dictionary",
      f"nu [0 2 -1 0 0 0 0] {NU!r};\nrho [1 -3 0 0 0 0 0] {RHO_G!r};\n")
    w(case / "constant" / "couplingProperties", "dictionary",
      "modelType B;\nddtVoidfraction on;\nviscousStress full;\ncoupler on;\ncouplerTimeout 20;\n")
    field(case, "U", "volVectorField", "[0 1 -1 0 0 0 0]", "(0 0 0)", cyc)
    field(case, "p", "volScalarField", "[0 2 -2 0 0 0 0]", "0", cyc)
    field(case, "voidfraction", "volScalarField", "[0 0 0 0 0 0 0]", "1", cyc)
    return case


def dpm_case(case):
    cyc = mesh(case)
    (case / "system" / "controlDict").write_text(
        (case / "system" / "controlDict").read_text().replace("application none;",
                                                              "application DPMFoam;"))
    w(case / "system" / "fvSchemes", "dictionary", """ddtSchemes { default Euler; }
gradSchemes { default Gauss linear; }
divSchemes
{
    default none;
    div(alphaPhi.air,U.air) Gauss linear;
    div(((alpha.air*nuEff.air)*dev2(T(grad(U.air))))) Gauss linear;
}
laplacianSchemes { default Gauss linear corrected; }
interpolationSchemes { default linear; }
snGradSchemes { default corrected; }
""")
    w(case / "system" / "fvSolution", "dictionary", """solvers
{
    p { solver PCG; preconditioner DIC; tolerance 1e-12; relTol 0; }
    pFinal { $p; }
    "U.air.*" { solver smoothSolver; smoother symGaussSeidel; tolerance 1e-12; relTol 0; }
}
PIMPLE { nOuterCorrectors 1; nCorrectors 2; momentumPredictor yes; nNonOrthogonalCorrectors 0;
         pRefCell 0; pRefValue 0; }
relaxationFactors { }
""")
    w(case / "constant" / "transportProperties", "dictionary",
      f"continuousPhase air;\nrho.air {RHO_G!r};\ntransportModel Newtonian;\nnu {NU!r};\n")
    w(case / "constant" / "turbulenceProperties.air", "dictionary", "simulationType laminar;\n")
    w(case / "constant" / "g", "uniformDimensionedVectorField",
      "dimensions [0 1 -2 0 0 0 0];\nvalue (0 0 0);\n")
    pos = "\n".join(f"({(i + .5) * H!r} {(j + .5) * H!r} {(k + .5) * H!r})"
                    for k in range(N) for j in range(N) for i in range(N))
    w(case / "constant" / "kinematicCloudPositions", "vectorField", f"(\n{pos}\n)\n")
    w(case / "constant" / "kinematicCloudProperties", "dictionary", f"""solution
{{
    active true; coupled true; transient yes; cellValueSourceCorrection off;
    interpolationSchemes {{ rho.air cell; U.air cell; mu.air cell; }}
    integrationSchemes {{ U Euler; }}
    sourceTerms {{ schemes {{ U semiImplicit 1; }} }}
}}
constantProperties
{{
    parcelTypeId 1; rhoMin 1e-15; minParcelMass 1e-15; rho0 {RHO_P!r};
    youngsModulus 1e8; poissonsRatio 0.35; constantVolume false; alphaMax 0.99;
}}
subModels
{{
    particleForces {{ ErgunWenYuDrag {{ alphac alpha.air; }} }}
    injectionModels
    {{
        model1
        {{
            type manualInjection; massTotal 0; parcelBasisType fixed; nParticle 1; SOI 0;
            positionsFile "kinematicCloudPositions"; U0 ({V0!r} 0 0);
            sizeDistribution {{ type fixedValue; fixedValueDistribution {{ value {D!r}; }} }}
        }}
    }}
    dispersionModel none;
    patchInteractionModel none;
    heatTransferModel none;
    surfaceFilmModel none;
    collisionModel none;
    stochasticCollisionModel none;
    radiation off;
}}
cloudFunctions {{ }}
""")
    field(case, "U.air", "volVectorField", "[0 1 -1 0 0 0 0]", "(0 0 0)", cyc)
    field(case, "p", "volScalarField", "[0 2 -2 0 0 0 0]", "0", cyc)
    return case


def vector_list(path):
    text = re.sub(r"/\*.*?\*/|//[^\n]*", " ", Path(path).read_text(), flags=re.S)
    text = text[text.index("}") + 1:]
    return np.array([[float(x) for x in m.split()] for m in re.findall(r"\(([^()]*)\)", text)])


def ode(times):
    """The homogeneous two-way relaxation, RK4."""
    vp = math.pi * D ** 3 / 6
    m = RHO_P * vp
    eps = 1 - vp / H ** 3
    n = 1 / H ** 3

    def rhs(y):
        v, u = y
        kb = k_gidaspow(eps, D, abs(u - v)) / eps
        return np.array([kb * (u - v) / m, n * kb * (v - u) / (RHO_G * eps)])
    y, t, out, h = np.array([V0, 0.0]), 0.0, [], 1e-7
    for te in times:
        while t < te - 1e-15:
            s = min(h, te - t)
            k1 = rhs(y); k2 = rhs(y + s / 2 * k1); k3 = rhs(y + s / 2 * k2); k4 = rhs(y + s * k3)
            y = y + s / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            t += s
        out.append(y.copy())
    return np.array(out)


def test_triboGasFoam_vs_DPMFoam(tmp_path):
    times = [WRITE * DT * k for k in range(1, int(round(END / DT)) // WRITE + 1)]
    # --- DPMFoam (Debian)
    dpm = dpm_case(tmp_path / "dpm")
    r = subprocess.run(["bash", "-c", f"{FOAM_ENV} && blockMesh && DPMFoam"], cwd=dpm,
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=300)
    assert r.returncode == 0, r.stdout[-3000:]
    dpm_v, dpm_u = [], []
    for t in times:
        tn = f"{t:.8g}"
        dpm_v.append(vector_list(dpm / tn / "lagrangian" / "kinematicCloud" / "U")[:, 0].mean())
        from coupling_util import foam_field
        dpm_u.append(np.array(foam_field(dpm, tn, "U.air"), float)[:, 0].mean())
    # --- triboGasFoam + liggghts-tribo
    case = tribo_case(tmp_path / "tribo")
    atoms = "\n".join(f"create_atoms 1 single {(i + .5) * H!r} {(j + .5) * H!r} {(k + .5) * H!r}"
                      for k in range(N) for j in range(N) for i in range(N))
    script = granular_head(f"0 {L!r} 0 {L!r} 0 {L!r}", 1e-6, "neighbor 1e-5 bin", boundary="p p p") + f"""\
{atoms}
set group all diameter {D!r} density {RHO_P!r}
velocity all set {V0!r} 0 0
fix integr all nve/sphere
fix cpl all cfd/coupling timeout 20
variable vm equal vcm(all,x)
thermo_style custom step time v_vm
thermo_modify format float %.15g
thermo {WRITE * 10}
run {int(round(END / 1e-6))}
"""
    out = run_coupled(script, tmp_path / "run",
                      ["--mode", "two-way", "--interval", DT, "--drag", "gidaspow", "--model", "B",
                       "--grid", 0, 0, 0, L, L, L, N, N, N, "--rho-g", RHO_G, "--mu-g", MU],
                      cfd_case=case)
    assert out.returncode == 0, out.runner + out.coupler[-3000:] + out.stdout[-2000:]
    rows = {round(r["Time"] / DT): r["vm"] for r in out.thermo()}
    from coupling_util import foam_field
    our_v = [rows[round(t / DT)] for t in times]
    our_u = [np.array(foam_field(case, f"{t:.8g}", "U"), float)[:, 0].mean() for t in times]
    ref = ode(times)
    dv_ours = np.abs(np.array(our_v) - ref[:, 0]).max() / V0
    du_ours = np.abs(np.array(our_u) - ref[:, 1]).max() / V0
    dv_dpm = np.abs(np.array(dpm_v) - ref[:, 0]).max() / V0
    du_dpm = np.abs(np.array(dpm_u) - ref[:, 1]).max() / V0
    dv = np.abs(np.array(our_v) - np.array(dpm_v)).max() / V0
    du = np.abs(np.array(our_u) - np.array(dpm_u)).max() / V0
    print(f"\nmax |difference|/v0: ours-ODE v {dv_ours:.2e} u {du_ours:.2e}; DPMFoam-ODE v "
          f"{dv_dpm:.2e} u {du_dpm:.2e}; ours-DPMFoam v {dv:.2e} u {du:.2e}")
    print("t, v_ours, v_dpm, v_ode, u_ours, u_dpm, u_ode")
    for k, t in enumerate(times):
        print(f"{t:.4g} {our_v[k]:.6f} {dpm_v[k]:.6f} {ref[k, 0]:.6f} {our_u[k]:.6f} "
              f"{dpm_u[k]:.6f} {ref[k, 1]:.6f}")
    assert dv_dpm < 0.01 and du_dpm < 0.01     # DPMFoam solves the same problem
    assert dv_ours < 0.01 and du_ours < 0.01
    assert dv < 0.01 and du < 0.01
