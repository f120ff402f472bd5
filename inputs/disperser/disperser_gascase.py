"""The disperser's coupled gas (docs/disperser-scene.md, "The coupled gas"): the template case of
triboRhoGasFoam on the snappyHexMesh mesh of disperser_gasmesh, with the paper's pulse, and the
scene file (docs/scene-file.md) that cfd-coupler/run-coupled.py runs.

write_template(case, mesh_case, pulse_time, mu) writes the template case: the mesh's
constant/polyMesh and cell volumes, 0/ (U, p, T, voidfraction with the pulse's boundary
conditions), constant/thermophysicalProperties (air, a perfect gas), system/fvSchemes,
system/fvSolution and system/functions (the solver's own patch fluxes, the gas mass and the
inlet speed every step, for the mass balance and the jet).  The air's constants are those of
disperser_geometry (GAMMA, R_AIR, T0, P_INLET, P_OUTLET) and the viscosity the scene's.

Boundary conditions (patches of disperser_gasmesh: inlet, walls, outlet):
  inlet   total pressure P_OUTLET -> P_INLET over PULSE_RISE, held to pulse_time, back over PULSE_RISE
          (uniformTotalPressure), total temperature T0, velocity from the flux (pressureInletOutletVelocity)
  outlet  (outlet="blocked", the default) static pressure P_OUTLET; U and T inletOutlet: gas that
          flows back in comes in at U = 0 (its mass through the pressure equation's face fluxes,
          without its momentum: the pressure inside falls by rho u^2, the whole dynamic head, a
          Borda-Carnot loss; tests/test_disperser_gascase.py);
          (outlet="open") total pressure P_OUTLET (totalPressure with psi and gamma: the static
          pressure P_OUTLET where the gas leaves, P_OUTLET / (1 + (gamma - 1) / (2 gamma) psi |U|^2)
          ^ (gamma / (gamma - 1)) where it comes back in, the isentropic stagnation relation), U
          from the flux (pressureInletOutletVelocity), T inletOutlet: gas comes back in from rest
          at P_OUTLET (the pressure inside falls by about rho u^2 / 2)
  walls   no-slip, adiabatic (T zeroGradient), p fixedFluxPressure (its normal gradient follows the
          zero flux, so the particles near a wall feel the pressure gradient of the gas)
"""
import shutil
from pathlib import Path

import disperser_geometry as G

RR = 8314.47006650544   # J/(kmol K), OpenFOAM v1912's universal gas constant (1e3 N_A k)
PR_AIR = 0.71           # Prandtl number of air at 25 C
PULSE_RISE = 1e-4       # s, the rise (and fall) of the inlet total pressure (the paper: a step)

OUTLETS = ("blocked", "open")   # the outlet's boundary conditions (the module's docstring)

HEAD = ('FoamFile {{ version 2.0; format ascii; class {cls}; location "{loc}"; object {obj}; }}\n'
        '// written by inputs/disperser/disperser_gascase.py: edit that file\n')


def _w(path, cls, loc, body):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(HEAD.format(cls=cls, loc=loc, obj=path.name) + body)


def pulse_table(pulse_time):
    """The inlet total pressure against time (s, Pa): 1 bar -> 1.5 bar over PULSE_RISE, held to
    pulse_time, back to 1 bar."""
    return [(0.0, G.P_OUTLET), (PULSE_RISE, G.P_INLET), (pulse_time, G.P_INLET),
            (pulse_time + PULSE_RISE, G.P_OUTLET), (pulse_time + 1.0, G.P_OUTLET)]


def thermo_constants():
    """(molWeight kg/kmol, Cp J/(kg K)) of air as OpenFOAM's perfect gas with R_AIR and GAMMA."""
    return RR / G.R_AIR, G.GAMMA / (G.GAMMA - 1.0) * G.R_AIR


def write_template(case, mesh_case, pulse_time, mu, outlet="blocked", outer=3):
    """The template case in `case` (replaced) on the mesh of `mesh_case` (made by
    disperser_gasmesh.mesh: constant/polyMesh and the cell volumes constant/V); `outlet` one of
    OUTLETS; `outer` the PIMPLE outer correctors per step (1: PISO)."""
    if outlet not in OUTLETS:
        raise ValueError(f"disperser_gascase: outlet {outlet!r}: expected one of {OUTLETS}")
    if not (isinstance(outer, int) and outer >= 1):
        raise ValueError(f"disperser_gascase: outer {outer!r}: expected a whole number >= 1")
    case, mesh_case = Path(case), Path(mesh_case)
    if case.exists():
        shutil.rmtree(case)
    shutil.copytree(mesh_case / "constant" / "polyMesh", case / "constant" / "polyMesh",
                    ignore=shutil.ignore_patterns("cellLevel", "pointLevel", "level0Edge", "surfaceIndex"))
    vfile = next(d / "V" for d in (mesh_case / "constant", mesh_case / "0") if (d / "V").exists())
    shutil.copy(vfile, case / "constant" / "V")       # the cell volumes (the mass balance)
    p0, p1, t0 = G.P_OUTLET, G.P_INLET, G.T0
    if outlet == "blocked":
        u_out = "{ type inletOutlet; inletValue uniform (0 0 0); value uniform (0 0 0); }"
        p_out = f"{{ type fixedValue; value uniform {p0!r}; }}"
    else:
        u_out = "{ type pressureInletOutletVelocity; value uniform (0 0 0); }"
        p_out = (f"{{ type totalPressure; p0 uniform {p0!r}; U U; phi phi; rho none; psi thermo:psi; "
                 f"gamma {G.GAMMA!r}; value uniform {p0!r}; }}")
    table = "\n".join(f"            ({t!r} {p!r})" for t, p in pulse_table(pulse_time))
    fields = {
        "U": ("volVectorField", "[0 1 -1 0 0 0 0]", "(0 0 0)", f"""
    inlet  {{ type pressureInletOutletVelocity; value uniform (0 0 0); }}
    outlet {u_out}
    walls  {{ type noSlip; }}"""),
        "p": ("volScalarField", "[1 -1 -2 0 0 0 0]", repr(p0), f"""
    inlet
    {{
        // the pulse: total pressure {p0:g} -> {p1:g} Pa in {PULSE_RISE:g} s, held to {pulse_time:g} s
        type            uniformTotalPressure;
        p0              table
        (
{table}
        );
        U U; phi phi; rho none; psi thermo:psi; gamma {G.GAMMA!r};
        value           uniform {p0!r};
    }}
    outlet {p_out}
    walls  {{ type fixedFluxPressure; value uniform {p0!r}; }}"""),
        "T": ("volScalarField", "[0 0 0 1 0 0 0]", repr(t0), f"""
    inlet  {{ type totalTemperature; T0 uniform {t0!r}; U U; phi phi; psi thermo:psi; gamma {G.GAMMA!r};
             value uniform {t0!r}; }}
    outlet {{ type inletOutlet; inletValue uniform {t0!r}; value uniform {t0!r}; }}
    walls  {{ type zeroGradient; }}"""),
        "voidfraction": ("volScalarField", "[0 0 0 0 0 0 0]", "1", """
    inlet  { type zeroGradient; }
    outlet { type zeroGradient; }
    walls  { type zeroGradient; }"""),
    }
    for name, (cls, dims, val, bc) in fields.items():
        _w(case / "0" / name, cls, "0", f"dimensions {dims};\ninternalField uniform {val};\n"
           f"boundaryField\n{{{bc}\n}}\n")
    mw, cp = thermo_constants()
    _w(case / "constant" / "thermophysicalProperties", "dictionary", "constant", f"""
// air at {t0:g} K as a perfect gas: R = {G.R_AIR!r} J/(kg K), gamma = {G.GAMMA!r}, mu = {mu!r} Pa s
thermoType
{{
    type hePsiThermo; mixture pureMixture; transport const; thermo hConst;
    equationOfState perfectGas; specie specie; energy sensibleEnthalpy;
}}
mixture
{{
    specie {{ molWeight {mw!r}; }}
    thermodynamics {{ Cp {cp!r}; Hf 0; }}
    transport {{ mu {mu!r}; Pr {PR_AIR!r}; }}
}}
""")
    _w(case / "system" / "fvSchemes", "dictionary", "system", """
ddtSchemes { default Euler; }
gradSchemes { default Gauss linear; grad(U) cellLimited Gauss linear 1; grad(h) cellLimited Gauss linear 1; }
divSchemes
{
    default none;
    div(phi,U) Gauss linearUpwind grad(U);
    div(phi,h) Gauss linearUpwind grad(h);
    div(phi,K) Gauss linear;
    div(phid,p) Gauss limitedLinear 1;
    div((muEps*dev2(T(grad(U))))) Gauss linear;
    div(((rho*nuEff)*dev2(T(grad(U))))) Gauss linear;   // rhoPimpleFoam's name (the same case runs it)
}
laplacianSchemes { default Gauss linear limited corrected 0.5; }
interpolationSchemes { default linear; }
snGradSchemes { default limited corrected 0.5; }
""")
    _w(case / "system" / "fvSolution", "dictionary", "system", f"""
solvers
{{
    "(p|pFinal)" {{ solver PCG; preconditioner DIC; tolerance 1e-10; relTol 0; }}
    "(U|h)(|Final)" {{ solver PBiCGStab; preconditioner DILU; tolerance 1e-10; relTol 0; }}
    "rho.*" {{ solver diagonal; }}
}}
PIMPLE
{{
    nOuterCorrectors {outer};
    nCorrectors 2;
    nNonOrthogonalCorrectors 1;
    transonic no;
}}
""")
    # every step: the patch mass fluxes (kg/s, outward positive), the gas mass sum(eps rho V) and
    # the inlet's area-averaged velocity (the jet entering the nozzle)
    _w(case / "system" / "functions", "dictionary", "system", """
inletFlux
{
    type surfaceFieldValue; libs ("libfieldFunctionObjects.so");
    writeControl timeStep; writeInterval 1; log false; writeFields false;
    regionType patch; name inlet; operation sum; fields (phi);
}
outletFlux { $inletFlux; name outlet; }
inletU { $inletFlux; operation areaAverage; fields (U); }
gasMass
{
    type volFieldValue; libs ("libfieldFunctionObjects.so");
    writeControl timeStep; writeInterval 1; log false; writeFields false;
    regionType all; operation weightedVolIntegrate; weightField voidfraction; fields (rho);
}
""")
    return case
