"""The disperser's outlet boundary conditions (inputs/disperser/disperser_gascase.py, the scene's
`outlet = blocked | open`; docs/disperser-scene.md) against a closed form: a tube of air at rest
at 0.8 bar, closed at one end, whose other end is the template's outlet on 1 bar.  Gas flows in
through the outlet, a shock runs into the tube and behind it p and u are uniform up to the outlet
(cfd-coupler/tests/gasdynamics.py `open_end_filling`: the shock's Hugoniot with the face's
relation).

* `open` (totalPressure with psi and gamma, pressureInletOutletVelocity, T inletOutlet at T0): the
  inflow comes in from rest at 1 bar total pressure, the face pressure p0 / (1 + (gamma - 1) /
  (2 gamma) psi |u|^2)^(gamma / (gamma - 1)): p2 = 0.984 bar, 52.1 m/s into the tube.
* `blocked` (p fixed at 1 bar, U inletOutlet at 0): the face holds the static 1 bar and the gas
  comes in without momentum, so the momentum rho u^2 it carries into the tube comes from the
  pressure (`open_end_filling` face "momentless": p = p0 - rho u^2, a Borda-Carnot loss of the whole
  dynamic head): p2 = 0.973 bar, 49.0 m/s, 6 % slower than the open outlet's inflow.

Both from the real triboRhoGasFoam on a 1-D blockMesh tube with the template's own 0/, thermo and
schemes (the template's inlet patch is absent; the tube's sides are empty).  The checks can fail
for wrong inflow physics: the plateau's p and u, the shocked gas's temperature and the mass that
came in against the closed forms, and the two outlets told apart (6 % in u)."""
import shutil
import sys

import numpy as np
import pytest

import harness
from coupling_util import RHO_CASE, _w, foam_field, foam_run

sys.path.insert(0, str(harness.ROOT / "inputs" / "disperser"))
sys.path.insert(0, str(harness.ROOT / "cfd-coupler" / "tests"))
import disperser_gascase as GC  # noqa: E402
import disperser_geometry as G  # noqa: E402
import gasdynamics as GD  # noqa: E402

L, N, SIDE = 0.2, 400, 1e-3        # the tube (m), its cells, the side of its square section (m)
P1 = 0.8e5                         # Pa, the tube's gas at rest (T0)
DT, END = 5e-7, 3e-4               # s: acoustic Courant 0.46; the shock is 114 mm in at END
MU = 1.827e-5                      # Pa s, the paper's air


def _tube(case, outlet, outer=3):
    """The tube's mesh (blockMesh, cell volumes), then the template's case on it, the tube's gas
    at P1, the sides empty, no coupler."""
    mesh = case.parent / (case.name + "-mesh")
    pts = [(0, 0, 0), (L, 0, 0), (L, SIDE, 0), (0, SIDE, 0), (0, 0, SIDE), (L, 0, SIDE), (L, SIDE, SIDE), (0, SIDE, SIDE)]
    _w(mesh / "system" / "blockMeshDict", "dictionary", "system", f"""scale 1;
vertices ({' '.join('(%r %r %r)' % p for p in pts)});
blocks (hex (0 1 2 3 4 5 6 7) ({N} 1 1) simpleGrading (1 1 1));
edges ();
boundary
(
    walls  {{ type wall; faces ((0 4 7 3)); }}
    outlet {{ type patch; faces ((1 2 6 5)); }}
    sides  {{ type empty; faces ((0 1 5 4) (3 7 6 2) (0 3 2 1) (4 5 6 7)); }}
);
mergePatchPairs ();
""")
    _w(mesh / "system" / "controlDict", "dictionary", "system",
       "application triboRhoGasFoam; startFrom startTime; startTime 0; stopAt endTime; endTime 0; deltaT 1;\n"
       "writeControl timeStep; writeInterval 1;\n")
    for rel in ("system/fvSchemes", "system/fvSolution"):
        shutil.copy(RHO_CASE / rel, mesh / rel)
    foam_run(mesh, "blockMesh")
    foam_run(mesh, "postProcess", "-constant", "-func", "writeCellVolumes")
    GC.write_template(case, mesh, pulse_time=1.0, mu=MU, outlet=outlet, outer=outer)
    for name in ("U", "p", "T", "voidfraction"):
        f = case / "0" / name
        txt = f.read_text().replace("boundaryField\n{", "boundaryField\n{\n    sides { type empty; }", 1)
        if name == "p":
            txt = txt.replace(f"internalField uniform {G.P_OUTLET!r};", f"internalField uniform {P1!r};", 1)
        f.write_text(txt)
    assert f"internalField uniform {P1!r};" in (case / "0" / "p").read_text()
    shutil.copytree(mesh / "system", case / "system", dirs_exist_ok=True,
                    ignore=shutil.ignore_patterns("controlDict", "fvSchemes", "fvSolution", "functions"))
    _w(case / "system" / "controlDict", "dictionary", "system", f"""application triboRhoGasFoam;
startFrom startTime; startTime 0; stopAt endTime; endTime {END!r}; deltaT {DT!r};
writeControl timeStep; writeInterval {round(END / DT)}; purgeWrite 0; writeFormat ascii;
writePrecision 17; writeCompression off; timeFormat general; timePrecision 8; runTimeModifiable false;
""")
    shutil.copy(RHO_CASE / "constant" / "turbulenceProperties", case / "constant" / "turbulenceProperties")
    _w(case / "constant" / "couplingProperties", "dictionary", "constant",
       "modelType A;\nddtVoidfraction on;\nviscousStress full;\ncoupler off;\n")
    return case


def _state(case, time):
    """x (m), u_x (m/s), p (Pa), T (K), rho = p/(R T) of the tube's cells at `time`."""
    def field(name):
        v = np.asarray(foam_field(case, time, name), float)
        return np.broadcast_to(v, (N,) + v.shape[1:]) if len(v) == 1 else v
    x = (np.arange(N) + 0.5) * L / N
    p, T = field("p"), field("T")
    return x, field("U")[:, 0], p, T, p / (G.R_AIR * T)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    out = {}
    for outlet, outer in [(o, 3) for o in GC.OUTLETS] + [("blocked", 1)]:
        name = outlet if outer == 3 else f"{outlet}-outer{outer}"
        case = _tube(tmp_path_factory.mktemp("outlet") / name, outlet, outer)
        foam_run(case, "triboRhoGasFoam", timeout=600)
        out[name] = case
    return out


def _plateau(case, exact):
    """The run's state at END between the shock and the contact (state 2) and between the contact
    and the outlet (the inflow), 10 cells clear of each; the shock's position (p halfway)."""
    x, u, p, T, rho = _state(case, f"{END:g}")
    dx = L / N
    xs = L - exact["shock"] * END               # the shock runs into gas at rest
    xc = L - exact["u2"] * END                  # the contact moves with the gas
    two = (x > xs + 10 * dx) & (x < xc - 10 * dx)
    inflow = (x > xc + 10 * dx) & (x < L - 3 * dx)
    half = x[np.argmax(p > 0.5 * (P1 + exact["p2"]))]
    return {"u": -u[two].mean(), "p": p[two].mean(), "T": T[two].mean(), "T_in": T[inflow].mean(),
            "u_in": -u[inflow].mean(), "shock_x": half, "xs": xs, "n2": int(two.sum()),
            "mass_in": ((rho - P1 / (G.R_AIR * G.T0)) * dx * SIDE ** 2).sum()}


def test_open_outlet_fills_the_tube_as_the_closed_form(runs):
    ex = GD.open_end_filling(P1, G.T0, G.P_OUTLET, G.T0, G.GAMMA, G.R_AIR)
    got = _plateau(runs["open"], ex)
    assert got["n2"] > 100
    assert got["p"] == pytest.approx(ex["p2"], rel=2e-3)            # 0.984 bar
    assert got["u"] == pytest.approx(ex["u2"], rel=1e-2)            # 52.1 m/s into the tube
    assert got["u_in"] == pytest.approx(ex["u2"], rel=1e-2)
    assert got["T"] == pytest.approx(ex["T2"], rel=3e-3)            # the shocked gas, 316 K
    assert got["T_in"] == pytest.approx(G.T0, rel=3e-3)             # the inflow from rest at T0
    assert abs(got["shock_x"] - got["xs"]) < 0.02 * (L - got["xs"])  # where the shock is
    # the mass that came in: the inflow's rho u A t (the shocked gas's excess is counted in it)
    assert got["mass_in"] == pytest.approx(ex["G"] * SIDE ** 2 * END, rel=2e-2)


def test_blocked_outlet_lets_the_gas_in_without_its_momentum(runs):
    """The default outlet lets the gas in (its mass through the pressure equation's fluxes) at
    U = 0 on the face: the tube's pressure behind the shock is p0 - rho u^2, not the open outlet's
    p0 - rho u^2 / 2, and the inflow 6 % slower; the open outlet's closed form does not fit it."""
    ex = GD.open_end_filling(P1, G.T0, G.P_OUTLET, G.T0, G.GAMMA, G.R_AIR, face="momentless")
    got = _plateau(runs["blocked"], ex)
    assert got["n2"] > 100
    assert got["p"] == pytest.approx(ex["p2"], rel=2e-3)            # 0.973 bar
    assert got["u"] == pytest.approx(ex["u2"], rel=1e-2)            # 49.0 m/s
    assert got["T"] == pytest.approx(ex["T2"], rel=3e-3)
    assert abs(got["shock_x"] - got["xs"]) < 0.02 * (L - got["xs"])
    assert got["mass_in"] == pytest.approx(ex["G"] * SIDE ** 2 * END, rel=2e-2)
    opn = GD.open_end_filling(P1, G.T0, G.P_OUTLET, G.T0, G.GAMMA, G.R_AIR)
    assert got["u"] < 0.96 * opn["u2"] and got["p"] < opn["p2"] - 0.5 * (G.P_OUTLET - opn["p2"])
    with pytest.raises(ValueError, match="face 'static'"):
        GD.open_end_filling(P1, G.T0, G.P_OUTLET, G.T0, G.GAMMA, G.R_AIR, face="static")


def test_one_outer_corrector_fills_the_tube_as_three(runs):
    """cfd_outer = 1 (PISO: one pressure-velocity pass per step, the gas's cheap numerics): the
    blocked outlet's tube against the same closed form, to the same bounds, and against the
    default's three outer correctors (the plateau's p to 1e-3, u to 1 %)."""
    assert "nOuterCorrectors 1;" in (runs["blocked-outer1"] / "system" / "fvSolution").read_text()
    ex = GD.open_end_filling(P1, G.T0, G.P_OUTLET, G.T0, G.GAMMA, G.R_AIR, face="momentless")
    got, three = _plateau(runs["blocked-outer1"], ex), _plateau(runs["blocked"], ex)
    assert got["n2"] > 100
    assert got["p"] == pytest.approx(ex["p2"], rel=2e-3)
    assert got["u"] == pytest.approx(ex["u2"], rel=1e-2)
    assert got["T"] == pytest.approx(ex["T2"], rel=3e-3)
    assert abs(got["shock_x"] - got["xs"]) < 0.02 * (L - got["xs"])
    assert got["mass_in"] == pytest.approx(ex["G"] * SIDE ** 2 * END, rel=2e-2)
    assert got["p"] == pytest.approx(three["p"], rel=1e-3) and got["u"] == pytest.approx(three["u"], rel=1e-2)
    with pytest.raises(ValueError, match="outer 0"):
        GC.write_template(runs["blocked"].parent / "bad", runs["blocked"], pulse_time=1.0, mu=MU, outer=0)
