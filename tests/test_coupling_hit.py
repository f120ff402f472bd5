"""The HIT gas as the coupler's gas (tribocoupler --mode hit) with fix cfd/coupling: the fluid
forces of the turbulence paper (Eqs. 2.6-2.9) against closed forms written here independently
(Stokes relaxation, Saffman 1965, Rubinow & Keller 1961, the rotational Stokes drag 8 pi mu a^3),
each effect off by default, and the momentum balance of gas and particles in two-way mode."""
import math
import sys

import numpy as np
import pytest

from coupling_util import run_coupled
from harness import ROOT, box_head

sys.path.insert(0, str(ROOT / "cfd-coupler"))
import hit  # noqa: E402
from tribocoupler import hitgas  # noqa: E402

RHO, MU = 1.0, 1e-5            # the paper's gas (Table 2)
NU = MU / RHO


def gas_state(path, n, L, u=None, energy=0.0, power=0.0, seed=12345, cfl=0.5, dt=1e-4):
    h = hit.HIT(n=n, length=L, nu=NU, rho=RHO, power=power, kf=2 if n <= 16 else 5, cfl=cfl, dt=dt)
    if energy:
        h.random_field(energy, k_peak=2, seed=seed)
    if u is not None:
        h.set_velocity(u(h))
    h.save_checkpoint(path)
    return h


def nodes(h):
    x = h.grid.length * np.arange(h.grid.n) / h.grid.n
    return np.meshgrid(x, x, x, indexing="ij")


def dem(L, body, dt, ntypes=1):
    return box_head(f"0 {L} 0 {L} 0 {L}", ntypes, "2e-5 bin", boundary="p p p", charge=False) + f"""fix m1 all property/global youngsModulus peratomtype 1e7
fix m2 all property/global poissonsRatio peratomtype 0.3
fix m3 all property/global coefficientRestitution peratomtypepair 1 0.7
fix m4 all property/global coefficientFriction peratomtypepair 1 0.3
pair_style gran model hertz tangential history
pair_coeff * *
timestep {dt}
{body}
"""


def hit_args(state, L, n, T, *extra):
    return ["--mode", "hit", "--hit-state", state, "--interval", T, "--drag", "difelice",
            "--grid", 0, 0, 0, L, L, L, n, n, n, "--rho-g", RHO, "--mu-g", MU, *extra]


# ------------------------------------------------------------------ the force formulas alone
def test_fluid_forces_closed_forms():
    """Saffman (1965): F = 6.46 mu a^2 V (G/nu)^(1/2) towards the faster gas for a particle that
    lags; Rubinow & Keller (1961): F = pi a^3 rho Omega x V_rel; torque = 8 pi mu a^3 (w/2 - Omega);
    all zero unless asked."""
    d = np.array([20e-6])
    a = d[0] / 2
    G, V, W = 300.0, 0.05, 2000.0
    u = np.zeros((1, 3))
    w = np.array([[0.0, 0.0, -G]])          # u = (G y, 0, 0) has curl (0, 0, -G)
    v = np.array([[-V, 0.0, 0.0]])          # lags the gas by V
    om = np.array([[0.0, 0.0, W]])
    K, f, rot = hitgas.fluid_forces(u, w, v, om, d, RHO, MU, {"lift"})
    assert f[0, 1] > 0 and abs(f[0, 0]) < 1e-30 and abs(f[0, 2]) < 1e-30
    assert f[0, 1] == pytest.approx(6.46 * MU * a ** 2 * V * math.sqrt(G / NU), rel=1e-3)
    assert rot is None
    assert K[0] == pytest.approx(3 * math.pi * MU * d[0], rel=1e-12)
    # Magnus: Omega x (v - u) with the gas rotation w/2 subtracted
    _, f, rot = hitgas.fluid_forces(u, w, v, om, d, RHO, MU, {"magnus"})
    expect = math.pi * a ** 3 * RHO * np.cross(om[0] - 0.5 * w[0], v[0] - u[0])
    assert np.allclose(f[0], expect, rtol=1e-12, atol=0)
    assert rot[0][0] == 0.0                  # no torque unless asked
    _, f, rot = hitgas.fluid_forces(u, w, v, om, d, RHO, MU, {"torque"})
    assert not f.any()
    assert rot[0][0] == pytest.approx(8 * math.pi * MU * a ** 3, rel=1e-12)
    assert np.allclose(rot[1][0], 0.5 * w[0])
    _, f, rot = hitgas.fluid_forces(u, w, v, om, d, RHO, MU, set())
    assert not f.any() and rot is None
    with pytest.raises(ValueError, match="unknown effect 'lfit'"):
        hitgas.parse_effects("lift,lfit")


# ------------------------------------------------------------------ with the DEM
def one(d, rho_p, x, v=(0, 0, 0), spin=None, integrate=True):
    """One particle; `spin` W (1/s, about z): held spinning by `fix move rotate` about its own
    centre (integrate False) or spun up in one step and then free."""
    s = f"""create_atoms 1 single {x[0]} {x[1]} {x[2]}
set atom 1 diameter {d} density {rho_p}
velocity all set {v[0]} {v[1]} {v[2]}
"""
    if spin is not None:
        s += f"fix spin all move rotate {x[0]} {x[1]} {x[2]} 0 0 1 {2 * math.pi / spin!r}\n"
        if integrate:
            s += "run 1\nunfix spin\nreset_timestep 0\n"
    if integrate:
        s += "fix integr all nve/sphere\n"
    return s


def thermo_body(steps, every, fix="fix cpl all cfd/coupling timeout 20"):
    return f"""{fix}
variable vx equal vx[1]
variable vy equal vy[1]
variable wz equal omegaz[1]
thermo_style custom step time v_vx v_vy v_wz f_cpl[2] f_cpl[3] f_cpl[4]
thermo_modify format float %.15g
thermo {every}
run {steps}
"""


def test_stokes_relaxation_uniform_gas(tmp_path):
    """Uniform gas U (the k = 0 mode only, no forcing): dv/dt = (U - v) f / tau, tau = rho_p d^2 /
    (18 mu), f = (1 - phi)^(1 - zeta(Re)) the Di Felice factor (log10; the lone particle's phi is
    its volume in an averaging cube of L / floor(L / 5 d)), integrated here with scipy, 0.6 %;
    plain Stokes (f = 1) is more than 2 % off."""
    from scipy.integrate import solve_ivp
    L, n, U = 2e-3, 8, 0.1
    gas_state(tmp_path / "gas.h5", n, L, u=lambda h: np.stack([np.full((n,) * 3, U), *np.zeros((2,) + (n,) * 3)]))
    d, rho_p = 20e-6, 500.0
    tau = rho_p * d ** 2 / (18 * MU)
    h = L / math.floor(L / (5 * d))
    phi = math.pi / 6 * d ** 3 / h ** 3

    def rhs(t, v):
        re = max(abs(U - v[0]) * d / NU, 1e-300)
        zeta = 3.7 - 0.65 * math.exp(-0.5 * (1.5 - math.log10(re)) ** 2)
        return [(U - v[0]) * (1 - phi) ** (1 - zeta) / tau]
    T = tau / 20
    dt = T / 5
    steps = int(round(3 * tau / dt))
    ref = solve_ivp(rhs, (0, 3.2 * tau), [0.0], rtol=1e-11, atol=1e-14, dense_output=True)
    out = run_coupled(dem(L, one(d, rho_p, (L / 3, L / 2, L / 2)) + thermo_body(steps, 5), dt),
                      tmp_path, hit_args(tmp_path / "gas.h5", L, n, T))
    assert out.returncode == 0, out.runner + out.coupler[-2000:] + out.stdout[-2000:]
    rows = [r for r in out.thermo() if r["Time"] > 0.2 * tau]
    assert len(rows) > 50
    worst = max(abs((U - r["vx"]) - (U - ref.sol(r["Time"])[0])) / (U - ref.sol(r["Time"])[0]) for r in rows)
    assert worst < 6e-3, worst                       # measured 4.9e-3 (K held over the interval)
    stokes = max(abs((U - r["vx"]) / U - math.exp(-r["Time"] / tau)) / math.exp(-r["Time"] / tau) for r in rows)
    assert stokes > 2e-2, stokes


def shear_gas(tmp_path, n, L, A):
    """u_x = A sin(2 pi y / L): at y = 0 the shear G = 2 pi A / L, u = 0, and the profile is
    linear to third order; it decays as exp(-nu k^2 t)."""
    return gas_state(tmp_path / "gas.h5", n, L,
                     u=lambda h: np.stack([A * np.sin(2 * np.pi * nodes(h)[1] / L),
                                           *np.zeros((2,) + (n,) * 3)]))


@pytest.mark.parametrize("effects", ["lift", "none"])
def test_saffman_lift_linear_shear(tmp_path, effects):
    """A particle held at y = 0 moving at V along the flow in the shear G: lift along -y (it leads
    the gas, so it is pushed to the slower side), |F| = 6.46 mu a^2 V (G/nu)^(1/2) (Saffman 1965)
    with G(t) = G0 exp(-nu k^2 t), 0.5 %; none without `lift`."""
    L, n, A = 2e-3, 16, 0.2
    shear_gas(tmp_path, n, L, A)
    k = 2 * np.pi / L
    G0 = A * k
    d, V = 20e-6, 0.05
    a = d / 2
    T = 1e-4
    out = run_coupled(dem(L, one(d, 500.0, (L / 4, 0.0, L / 2), v=(V, 0, 0), integrate=False)
                          + thermo_body(50, 10), 2e-5),
                      tmp_path, hit_args(tmp_path / "gas.h5", L, n, T, "--hit-effects", effects))
    assert out.returncode == 0, out.runner + out.coupler[-2000:] + out.stdout[-2000:]
    rows = out.thermo()
    assert len(rows) == 6
    for r in rows:
        t_ex = T * math.floor(r["Time"] / T + 1e-9)     # the forces of the last exchange
        G = G0 * math.exp(-NU * k ** 2 * t_ex)
        expect = -6.46 * MU * a ** 2 * V * math.sqrt(G / NU)
        if effects == "none":                           # only the drag of the FFT's round-off u_y
            assert abs(r["cpl[3]"]) < 1e-9 * abs(expect)
            continue
        assert r["cpl[3]"] == pytest.approx(expect, rel=5e-3), (r, expect)
    # the drag along x: -3 pi mu d V (u = 0 at y = 0)
    assert rows[-1]["cpl[2]"] == pytest.approx(-3 * math.pi * MU * d * V, rel=1e-3)


def test_magnus_and_spin_decay(tmp_path):
    """Uniform gas U, a particle at rest spinning at W about z: Magnus F = pi a^3 rho W z x (-U x)
    = -pi a^3 rho W U y (Rubinow & Keller), held particle; a free one's spin decays as
    exp(-t/tau_r), tau_r = I / (8 pi mu a^3) = rho_p d^2 / (60 mu), 1 %."""
    L, n, U, W = 2e-3, 8, 0.1, 3000.0
    gas_state(tmp_path / "gas.h5", n, L, u=lambda h: np.stack([np.full((n,) * 3, U), *np.zeros((2,) + (n,) * 3)]))
    d, rho_p = 20e-6, 500.0
    a = d / 2
    T = 1e-5
    out = run_coupled(dem(L, one(d, rho_p, (L / 3, L / 2, L / 2), spin=W, integrate=False)
                          + thermo_body(20, 10), 2e-6),
                      tmp_path / "held", hit_args(tmp_path / "gas.h5", L, n, T, "--hit-effects", "magnus"))
    assert out.returncode == 0, out.runner + out.coupler[-2000:] + out.stdout[-2000:]
    r = out.thermo()[-1]
    assert r["wz"] == pytest.approx(W, rel=1e-12)
    assert r["cpl[3]"] == pytest.approx(-math.pi * a ** 3 * RHO * W * U, rel=1e-9)
    # free spin in still gas
    gas_state(tmp_path / "still.h5", n, L)
    tau_r = rho_p * d ** 2 / (60 * MU)
    T = tau_r / 20
    dt = T / 5
    steps = int(round(3 * tau_r / dt))
    out = run_coupled(dem(L, one(d, rho_p, (L / 3, L / 2, L / 2), spin=W) + thermo_body(steps, 5), dt),
                      tmp_path / "free", hit_args(tmp_path / "still.h5", L, n, T, "--hit-effects", "torque"))
    assert out.returncode == 0, out.runner + out.coupler[-2000:] + out.stdout[-2000:]
    rows = [r for r in out.thermo() if "wz" in r]      # not the spin-up step's
    assert rows[0]["wz"] == pytest.approx(W, rel=1e-12)
    worst = max(abs(r["wz"] / W - math.exp(-r["Time"] / tau_r)) / math.exp(-r["Time"] / tau_r)
                for r in rows if r["Time"] > 0.2 * tau_r)
    assert worst < 0.01, worst


def momentum_run(tmp_path, nranks, effects="lift,magnus,torque"):
    """30 particles in a turbulent gas (16^3), two-way; per thermo row (one per exchange) the
    particle momentum, the coupling force of that step and the gas momentum of the check log."""
    L, n = 2e-3, 16
    tmp_path.mkdir(parents=True, exist_ok=True)
    gas_state(tmp_path / "gas.h5", n, L, energy=0.02, power=1e3, cfl=0.5, dt=1e-4)
    rng = np.random.default_rng(7)
    x = rng.uniform(0.05 * L, 0.95 * L, (30, 3))
    body = "".join(f"create_atoms 1 single {p[0]} {p[1]} {p[2]}\n" for p in x)
    body += "set group all diameter 20e-6 density 300\nfix integr all nve/sphere\n"
    body += """variable px atom mass*vx
variable py atom mass*vy
variable pz atom mass*vz
compute p all reduce sum v_px v_py v_pz
fix cpl all cfd/coupling timeout 30
thermo_style custom step time c_p[1] c_p[2] c_p[3] f_cpl[1] f_cpl[2] f_cpl[3] f_cpl[4]
thermo_modify format float %.17g
thermo 10
run 200
"""
    T, dt = 2e-5, 2e-6
    out = run_coupled(dem(L, body, dt), tmp_path, hit_args(tmp_path / "gas.h5", L, n, T, "--hit-coupling",
                                                           "two-way", "--hit-effects", effects),
                      dem_np=nranks)
    assert out.returncode == 0, out.runner + out.coupler[-2000:] + out.stdout[-2000:]
    return out, dt


def test_two_way_momentum_balance(tmp_path):
    """Two-way: the gas momentum (check log) plus the particle momentum at each exchange is
    constant to round-off, with lift, Magnus and torque on (Verlet: the particles hold half of the
    step's force, dt/2 F, at the output step; the setup's force acts only half a step, which the
    DEM's impulse counts).  The gas did get the particles' push (it moved by
    much more than the round-off) and 2 DEM ranks give the same gas."""
    out, dt = momentum_run(tmp_path / "r1", 1)
    rows = out.thermo()
    chk = out.checks()
    pg = chk["gas_momentum"]
    assert len(rows) == len(pg) == 21
    pp = np.array([[r[f"p[{c}]"] - 0.5 * dt * r[f"cpl[{c + 1}]"] for c in (1, 2, 3)] for r in rows])
    total = pg + pp
    start = pg[0] + np.array([rows[0][f"p[{c}]"] for c in (1, 2, 3)])   # before any force acted
    moved = np.abs(pg - pg[0]).max()
    assert moved > 1e-14, moved                       # the particles did push the gas
    drift = np.abs(total[1:] - start).max()
    assert drift < 1e-9 * moved, (drift, moved)
    assert np.all(chk["p_residual"] < 1e-9)
    out2, _ = momentum_run(tmp_path / "r2", 2)
    pg2 = out2.checks()["gas_momentum"]
    assert np.allclose(pg2, pg, rtol=0, atol=1e-9 * moved)


def test_hit_mode_errors(tmp_path):
    """A grid that is not the gas box, a wrong viscosity and a missing state are refused naming
    the value; the run ends and does not hang."""
    L, n = 2e-3, 8
    gas_state(tmp_path / "gas.h5", n, L)
    script = dem(L, one(20e-6, 500.0, (L / 3, L / 2, L / 2)) + thermo_body(10, 5), 1e-6)
    args = hit_args(tmp_path / "gas.h5", L, n, 1e-5)
    bad = list(args)
    bad[bad.index("--grid") + 7] = 16
    out = run_coupled(script, tmp_path / "grid", bad, timeout=60)
    assert out.returncode != 0 and "is not the HIT box" in out.coupler, out.coupler[-1000:]
    bad = list(args)
    bad[bad.index("--mu-g") + 1] = 2e-5
    out = run_coupled(script, tmp_path / "mu", bad, timeout=60)
    assert out.returncode != 0 and "gas viscosity" in out.coupler and "2e-05" in out.coupler
    bad = [x for x in args if x not in ("--hit-state", tmp_path / "gas.h5")]
    out = run_coupled(script, tmp_path / "state", bad, timeout=60)
    assert out.returncode != 0 and "--hit-state" in out.coupler + out.runner


def test_two_way_stiff_heavy_loading(tmp_path):
    """Hard case: 500 particles at rest in a uniform gas U0, mass loading 1/2, stiff drag
    (K T / m = 2.4: each relaxes within a coupling interval), two-way.  Momentum is conserved,
    so all end at the common speed U0 rho V / (rho V + sum m) = 2/3 U0 (2 %), the gas energy rings
    down and never exceeds its start (no instability of the explicit gas update), and the
    exchanged momentum is exact."""
    L, n, U0 = 2e-3, 8, 0.1
    gas_state(tmp_path / "gas.h5", n, L, u=lambda h: np.stack([np.full((n,) * 3, U0), *np.zeros((2,) + (n,) * 3)]))
    d, N = 100e-6, 500
    m_gas = RHO * L ** 3
    rho_p = 0.5 * m_gas / (N * math.pi / 6 * d ** 3)
    rng = np.random.default_rng(3)
    x = rng.uniform(0, L, (N, 3))
    body = "".join(f"create_atoms 1 single {p[0]} {p[1]} {p[2]}\n" for p in x)
    body += f"set group all diameter {d} density {rho_p}\nfix integr all nve/sphere\n"
    body += """variable vxa equal vcm(all,x)
variable px atom mass*vx
compute p all reduce sum v_px
neigh_modify exclude type 1 1
fix cpl all cfd/coupling timeout 30
thermo_style custom step time v_vxa c_p f_cpl[2]
thermo_modify format float %.17g
thermo 10
run 250
"""
    tau_p = rho_p * d ** 2 / (18 * MU)
    T = 3 * tau_p
    out = run_coupled(dem(L, body, T / 10), tmp_path,
                      hit_args(tmp_path / "gas.h5", L, n, T, "--hit-coupling", "two-way"))
    assert out.returncode == 0, out.runner + out.coupler[-2000:] + out.stdout[-2000:]
    rows = out.thermo()
    chk = out.checks()
    U_end = U0 * m_gas / (m_gas + N * rho_p * math.pi / 6 * d ** 3)
    assert rows[-1]["vxa"] == pytest.approx(U_end, rel=0.02), (rows[-1]["vxa"], U_end)
    e = chk["gas_energy"]
    # the explicit exchange over an interval of 3 tau_p overshoots and rings, damped (measured
    # ratio about 0.5 per interval), never above the start
    assert e[1:].max() < e[0] and abs(e[-1] - e[-2]) < 1e-5 * e[0], e   # measured 3.5e-6
    pp = np.array([r["p"] - 0.5 * T / 10 * r["cpl[2]"] for r in rows])
    tot = chk["gas_momentum"][:, 0] + pp
    start = chk["gas_momentum"][0, 0] + rows[0]["p"]
    assert np.abs(tot[1:] - start).max() < 1e-10 * abs(start)


def restart_body(x, steps, held, save=""):
    """30 particles at x in the gas, two-way with lift; held (no integrator: x and v stay) or
    free; per exchange a thermo row of the coupling force and the particle momentum."""
    body = "".join(f"create_atoms 1 single {p[0]} {p[1]} {p[2]}\n" for p in x) if x is not None else ""
    if x is not None:
        body += "set group all diameter 20e-6 density 300\n"
    if not held:
        body += "fix integr all nve/sphere\n"
    body += f"""variable px atom mass*vx
variable py atom mass*vy
variable pz atom mass*vz
compute p all reduce sum v_px v_py v_pz
fix cpl all cfd/coupling timeout 30
thermo_style custom step time c_p[1] c_p[2] c_p[3] f_cpl[2] f_cpl[3] f_cpl[4]
thermo_modify format float %.17g
thermo 10
run {steps}
"""
    if save:
        body += f"write_restart {save}\n"
    return body


def restarted(script, L, path):
    """The DEM head of `script` with its box and atoms read from the restart file `path`."""
    head, rest = script.split("region reg", 1)
    rest = rest.split("\n", 2)[2]          # drop the region and create_box lines
    return head + f"read_restart {path}\n" + rest


@pytest.mark.parametrize("held", [True, False], ids=["held", "free"])
def test_restart_continues_the_run(tmp_path, held):
    """--hit-save + the DEM's restart file: 10 + 10 intervals equal 20 in one run, two-way with
    lift.  Held particles (the DEM state is the restart file's exactly; the second run on 2 DEM
    ranks): the gas (its Fourier coefficients) and the coupling forces to round-off.  Free particles: LIGGGHTS's setup of the
    second run computes the step's force with the full-step velocity v(t) where the uninterrupted
    run used v(t - dt/2) (the exchange of that step too), so they agree to O(dt/tau_p) of the
    first interval's forces: measured 1.3e-3 at the restart step, 5e-5 after it, 1.1e-5 of the
    gas momentum."""
    L, n, T, dt = 2e-3, 16, 2e-5, 2e-6
    gas_state(tmp_path / "gas.h5", n, L, energy=0.02, power=1e3, cfl=0.5, dt=1e-4)
    x = np.random.default_rng(7).uniform(0.05 * L, 0.95 * L, (30, 3))
    args = lambda state, save: hit_args(state, L, n, T, "--hit-coupling", "two-way", "--hit-effects",
                                        "lift", "--hit-save", save)
    go = lambda script, d, state, save: run_coupled(dem(L, script, dt), tmp_path / d, args(state, save))
    full = go(restart_body(x, 200, held), "full", tmp_path / "gas.h5", tmp_path / "full.h5")
    first = go(restart_body(x, 100, held, save=tmp_path / "dem.100"), "first", tmp_path / "gas.h5",
               tmp_path / "half.h5")
    second = run_coupled(restarted(dem(L, restart_body(None, 100, held), dt), L, tmp_path / "dem.100"),
                         tmp_path / "second", args(tmp_path / "half.h5", tmp_path / "end.h5"),
                         dem_np=2 if held else 1)
    for out in (full, first, second):
        assert out.returncode == 0, out.runner + out.coupler[-2000:] + out.stdout[-2000:]
    a, b = hit.HIT.load_checkpoint(tmp_path / "full.h5"), hit.HIT.load_checkpoint(tmp_path / "end.h5")
    assert b.t == pytest.approx(200 * dt, rel=1e-12) and a.step_count == b.step_count
    moved = np.abs(a.u_hat - hit.HIT.load_checkpoint(tmp_path / "gas.h5").u_hat).max()
    du = np.abs(a.u_hat - b.u_hat).max()
    rf, rs = full.thermo(), first.thermo()[:-1] + second.thermo()
    assert [r["Step"] for r in rf] == [r["Step"] for r in rs] == list(range(0, 201, 10))
    cols = ("cpl[2]", "cpl[3]", "cpl[4]") + (() if held else ("p[1]", "p[2]", "p[3]"))
    F = np.array([[r[c] for c in cols] for r in rf])
    G = np.array([[r[c] for c in cols] for r in rs])
    rel = np.abs(F - G) / np.abs(F).max(axis=0)
    dF = np.delete(rel, 10, axis=0).max(axis=0)          # the restart step's row apart
    chk = full.checks()["gas_momentum"][10:], second.checks()["gas_momentum"]
    dp = np.abs(chk[0] - chk[1]).max() / np.abs(chk[0]).max()
    print(f"held={held}: gas moved {moved:.3g}, |du_hat| {du:.3g}, forces/momenta {dF}, gas p {dp:.3g}")
    if held:
        assert du <= 1e-12 * moved and dp < 1e-12 and rel.max() < 1e-12
    else:     # measured: u_hat 1.8e-7 of its change, gas momentum 1.1e-5, forces 7e-6, particle
        # momenta 5e-5, the restart step's forces 1.3e-3 (computed from v(t), not v(t - dt/2);
        # dt/tau_p = 3e-3), the F_exp of that exchange held over the first interval
        assert du <= 1e-6 * moved and dp < 1e-4 and dF.max() < 2e-4 and rel[10].max() < 3e-3
    # the restarted gas is the saved one: a second run from the start state would be far off
    assert np.abs(a.u_hat - hit.HIT.load_checkpoint(tmp_path / "half.h5").u_hat).max() > 1e3 * max(du, 1e-300)


def test_hit_save_needs_hit_mode():
    from tribocoupler import daemon
    base = ["--endpoint", "ipc:///tmp/x", "--interval", "1e-4", "--grid", *["0"] * 3, *["1"] * 3,
            *["2"] * 3, "--rho-g", "1", "--mu-g", "1e-5", "--mode", "analytic"]
    with pytest.raises(SystemExit):
        daemon.parse_args(base + ["--hit-save", "end.h5"])
    assert daemon.parse_args(base).hit_save == ""
