"""pair_style gran model jkr (and the walls) against the closed forms of the JKR
contact in Marshall's form (turbulence paper Eqs. 2.16-2.18), on real
liggghts-tribo runs: pull-off force, force-overlap curve, hysteresis, equilibrium
overlap, critical sticking velocity, the hysteresis energy and energy conservation
inside the loop, damping against stock hertz, sphere-wall contact (primitive and
mesh), the springs, dashpots and limits of sliding, rolling and twisting, 1 vs 2
ranks, restart, bad input."""
import math

import numpy as np
import pytest

import jkr_ref as J
from harness import box_head, rel, run

# the paper's particles (Table 2): r_p = 10 um, E_p ~ 1e8 Pa, sigma_p = 0.33; a
# larger surface energy than the paper's 0.5-6 mJ/m^2 for a visible hysteresis
R_P, E_P, NU_P, RHO = 10e-6, 1e8, 0.33, 1000.0
E_W, NU_W = 2e8, 0.3                 # wall material (type 2)
GAMMA = 0.01                         # J/m^2
TAU_F = 0.3

HEAD = box_head("-{L} {L} -{L} {L} -{L} {L}", 2, "{skin} bin", charge=False, procs="{procs}") + """fix m1 all property/global youngsModulus peratomtype {E} {Ew}
fix m2 all property/global poissonsRatio peratomtype {nu} {nuw}
fix m3 all property/global coefficientRestitution peratomtypepair 2 {e} {e} {e} {e}
fix m4 all property/global coefficientFriction peratomtypepair 2 {mu} {mu} {mu} {mu}
fix m5 all property/global surfaceEnergy peratomtypepair 2 {g} {g} {g} {g}
fix m6 all property/global criticalRollingAngle peratomtypepair 2 0.02 0.02 0.02 0.02
fix m7 all property/global coefficientRollingViscousDamping peratomtypepair 2 {zr} {zr} {zr} {zr}
"""


def head(e=1.0, gamma=GAMMA, mu=TAU_F, zr=0.0, L=1e-4, skin=2e-6, procs=""):
    return HEAD.format(L=L, skin=skin, procs=procs, E=E_P, Ew=E_W, nu=NU_P, nuw=NU_W, e=e, g=gamma,
                       mu=mu, zr=zr)


E_PP = J.reduced_modulus(E_P, NU_P, E_P, NU_P)
E_PW = J.reduced_modulus(E_P, NU_P, E_W, NU_W)
R_PP = R_P / 2
M_P = J.sphere_mass(R_P, RHO)


def pair_model(tangential="jkr", rolling="off"):
    return f"pair_style gran model jkr tangential {tangential} rolling_friction {rolling}\npair_coeff * *\n"


def dump_series(out, name):
    """All snapshots of a one-atom custom dump: dict column -> array over the snapshots."""
    lines = (out.workdir / name).read_text().splitlines()
    heads = [k for k, l in enumerate(lines) if l.startswith("ITEM: ATOMS")]
    cols = lines[heads[0]].split()[2:]
    rows = np.array([[float(t) for t in lines[k + 1].split()] for k in heads])
    steps = np.array([int(lines[k + 1]) for k, l in enumerate(lines) if l.startswith("ITEM: TIMESTEP")])
    d = {c: rows[:, n] for n, c in enumerate(cols)}
    d["step"] = steps
    return d


def shear_modulus_eff(E1, nu1, E2, nu2):
    """G_s = ((2 - nu1)/G1 + (2 - nu2)/G2)^-1, G = E / (2 (1 + nu))."""
    return 1.0 / ((2 - nu1) * 2 * (1 + nu1) / E1 + (2 - nu2) * 2 * (1 + nu2) / E2)


G_PW = shear_modulus_eff(E_P, NU_P, E_W, NU_W)


def printed(out, name):
    """Rows of a fix print file as an array."""
    return np.loadtxt(out.workdir / name, ndmin=2)


# ---------------------------------------------------------------------------
# pull-off: two spheres pressed together and pulled apart slowly (prescribed motion)

def pull_script(v=1e-3, dt=1e-9, press=3e-8, gap=1e-8):
    n_in = int(round((gap + press) / (v * dt)))
    n_out = int(round((gap + press + 4e-8) / (v * dt)))
    return head() + pair_model() + f"""timestep {dt}
create_atoms 1 single 0 0 0
create_atoms 1 single {2 * R_P + gap} 0 0
set atom * diameter {2 * R_P} density {RHO}
group g1 id 1
group g2 id 2
variable f1 equal fx[1]
variable dx equal x[2]-x[1]
fix pr all print 20 "${{dx}} ${{f1}}" file pull.txt screen no
fix f1 g1 move linear 0 0 0
fix f2 g2 move linear -{v} 0 0
run {n_in}
unfix f2
fix f2 g2 move linear {v} 0 0
run {n_out}
"""


@pytest.fixture(scope="module")
def pull(tmp_path_factory):
    out = run(pull_script(), tmp_path_factory.mktemp("pull"))
    assert out.returncode == 0, out.stdout[-3000:]
    d = printed(out, "pull.txt")
    delta = 2 * R_P - d[:, 0]
    tension = d[:, 1]          # force on sphere 1 along +x: > 0 pulls it toward sphere 2
    return delta, tension


def test_pull_off_force_is_FC(pull):
    delta, tension = pull
    FC, a0, dc = J.scales(GAMMA, R_PP, E_PP)
    assert rel(tension.max(), FC) < 2e-3, (tension.max(), FC)
    # the largest tension is where a/a0 = 4^(-1/3) (dF/da = 0)
    k = np.argmax(tension)
    assert abs(delta[k] - J.overlap(4 ** (-1 / 3), dc)) < 0.03 * dc


def test_hysteresis_forms_at_contact_breaks_at_minus_delta_c(pull):
    delta, tension = pull
    FC, a0, dc = J.scales(GAMMA, R_PP, E_PP)
    touching = np.nonzero(tension)[0]
    first, last = touching[0], touching[-1]
    # approach: no force in the gap, -8/9 F_C on touching
    assert delta[first] >= -1e-12 and delta[first] < 0.05 * dc
    assert rel(tension[first], 8 / 9 * FC) < 0.02
    # separation: the neck holds down to -delta_c, then the force drops to zero
    assert -dc <= delta[last] < -0.97 * dc, (delta[last] / dc)
    assert delta[last + 1] < -dc
    assert np.all(tension[last + 1:] == 0.0)
    # the tensile branch holds in the gap (the hysteresis): force there on the way out
    gap_out = (delta < -0.1 * dc) & (np.arange(len(delta)) > np.argmin(delta))
    assert np.all(tension[gap_out & (delta > -0.99 * dc)] > 0.5 * FC)


def test_force_overlap_curve(pull):
    """Every recorded (delta, F) of the contact lies on the closed-form curve."""
    delta, tension = pull
    FC, a0, dc = J.scales(GAMMA, R_PP, E_PP)
    x = np.linspace(6 ** (-2 / 3), 3.0, 20001)
    d_ref, f_ref = J.overlap(x, dc), -J.force(x, FC)       # tension = -F_ne
    on = tension != 0.0
    f_interp = np.interp(delta[on], d_ref, f_ref)
    assert np.max(np.abs(tension[on] - f_interp)) < 2e-3 * FC
    assert delta.max() > 1.5 * dc        # the curve was probed in compression too


# ---------------------------------------------------------------------------
# free impacts: two spheres (or a sphere and a wall) flying at each other

def impact_script(v, e=1.0, dt=5e-10, t_end=1.2e-5, gap=2e-7, wall=None, extra="", procs="",
                  tangential="jkr", rolling="off", gamma=GAMMA):
    """Head-on impact along x at relative speed v: two spheres placed symmetrically
    about x = 0 (the cut of `processors 2 1 1`), or one sphere and the plane x = 0
    (wall "primitive" or "mesh": workdir must then hold plane.stl, see write_plane)."""
    steps = int(round(t_end / dt))
    model = f"model jkr tangential {tangential} rolling_friction {rolling}"
    if wall:
        walldef = (f"fix w all wall/gran {model} primitive type 2 xplane 0" if wall == "primitive" else
                   f"fix p all mesh/surface file plane.stl type 2\nfix w all wall/gran {model} mesh n_meshes 1 meshes p")
        atoms = f"""create_atoms 1 single {R_P + gap} 0 0
set atom * diameter {2 * R_P} density {RHO}
velocity all set -{v} 0 0
{walldef}
variable sep equal x[1]-{R_P}
variable vr equal vx[1]
"""
    else:
        atoms = f"""create_atoms 1 single {-R_P - gap / 2} 0 0
create_atoms 1 single {R_P + gap / 2} 0 0
set atom * diameter {2 * R_P} density {RHO}
group g1 id 1
group g2 id 2
velocity g1 set {v / 2} 0 0
velocity g2 set -{v / 2} 0 0
variable sep equal x[2]-x[1]-{2 * R_P}
variable vr equal vx[2]-vx[1]
"""
    return head(e=e, procs=procs, gamma=gamma) + pair_model(tangential, rolling) + f"""timestep {dt}
{atoms}
fix integr all nve/sphere
{extra}
run {steps}
print "RESULT ${{sep}} ${{vr}}"
"""


def write_plane(workdir, half=9e-5):
    """The plane x = 0 as two triangles (ASCII STL)."""
    c = [(0, -half, -half), (0, half, -half), (0, half, half), (0, -half, half)]
    out = ["solid plane"]
    for t in ((c[0], c[1], c[2]), (c[0], c[2], c[3])):
        out.append("  facet normal 1 0 0\n    outer loop")
        out += [f"      vertex {p[0]} {p[1]} {p[2]}" for p in t]
        out.append("    endloop\n  endfacet")
    out.append("endsolid plane")
    workdir.mkdir(parents=True, exist_ok=True)
    (workdir / "plane.stl").write_text("\n".join(out) + "\n")


def impact(tmp_path, name, v, nprocs=1, **kw):
    if kw.get("wall") == "mesh":
        write_plane(tmp_path / name)
    out = run(impact_script(v, **kw), tmp_path / name, nprocs=nprocs)
    assert out.returncode == 0, out.stdout[-3000:]
    line = [l for l in out.stdout.splitlines() if l.startswith("RESULT")][-1]
    sep, vr = map(float, line.split()[1:])
    return sep, vr


def test_equilibrium_overlap_at_zero_load(tmp_path):
    """A slow damped impact sticks and settles at the zero-load overlap
    delta_0 = a_0^2 / (3 R) (a = a_0)."""
    FC, a0, dc = J.scales(GAMMA, R_PP, E_PP)
    sep, vr = impact(tmp_path, "eq", 0.02, e=0.3, t_end=3e-5, dt=1e-9)
    d0 = J.zero_load_overlap(a0, R_PP)
    assert rel(-sep, d0) < 2e-3, (-sep, d0)
    assert abs(vr) < 1e-5


def test_unequal_spheres_of_two_types(tmp_path):
    """Radii 10 and 5 um of types 1 and 2 with their own surface energy of the type
    pair (gamma_12 = 2 gamma_11) and moduli: the damped pair settles at the
    zero-load overlap of R = r_1 r_2/(r_1 + r_2), E of types 1-2, gamma_12."""
    r2, g12 = 0.5 * R_P, 2 * GAMMA
    R = R_P * r2 / (R_P + r2)
    FC, a0, dc = J.scales(g12, R, E_PW)
    script = head(e=0.3).replace(f"surfaceEnergy peratomtypepair 2 {GAMMA} {GAMMA} {GAMMA} {GAMMA}",
                                 f"surfaceEnergy peratomtypepair 2 {GAMMA} {g12} {g12} {GAMMA}")
    assert str(g12) in script
    script += pair_model() + f"""timestep 1e-9
create_atoms 1 single {-R_P - 1e-7} 0 0
create_atoms 2 single {r2 + 1e-7} 0 0
set atom 1 diameter {2 * R_P} density {RHO}
set atom 2 diameter {2 * r2} density {RHO}
group g1 id 1
group g2 id 2
velocity g1 set 0.005 0 0
velocity g2 set -0.005 0 0
fix integr all nve/sphere
variable sep equal x[2]-x[1]-{R_P + r2}
run 40000
print "RESULT ${{sep}}"
"""
    out = run(script, tmp_path)
    assert out.returncode == 0, out.stdout[-3000:]
    sep = float([l for l in out.stdout.splitlines() if l.startswith("RESULT")][-1].split()[1])
    assert rel(-sep, J.zero_load_overlap(a0, R)) < 2e-3, (-sep, J.zero_load_overlap(a0, R))


def test_critical_sticking_velocity(tmp_path):
    """Undamped head-on impacts: bisect the impact speed between sticking and
    rebound; the boundary is v_c = sqrt(2 W / m*) with W the hysteresis energy."""
    FC, a0, dc = J.scales(GAMMA, R_PP, E_PP)
    vc = J.critical_velocity(GAMMA, R_PP, E_PP, M_P / 2)
    lo, hi = 0.8 * vc, 1.2 * vc

    def sticks(v, k):
        sep, vr = impact(tmp_path, f"b{k}", v)
        return not (sep > dc and vr > 0)

    assert sticks(lo, "lo") and not sticks(hi, "hi")
    for k in range(7):
        mid = 0.5 * (lo + hi)
        if sticks(mid, k):
            lo = mid
        else:
            hi = mid
    v_meas = 0.5 * (lo + hi)
    assert rel(v_meas, vc) < 0.01, (v_meas, vc)


def test_rebound_energy_is_hysteresis_energy(tmp_path):
    """Without damping the only loss of an impact above v_c is the hysteresis
    energy: (1/2) m* (v_in^2 - v_out^2) = W."""
    W = J.hysteresis_energy(GAMMA, R_PP, E_PP)
    vc = J.critical_velocity(GAMMA, R_PP, E_PP, M_P / 2)
    v = 3 * vc
    sep, vr = impact(tmp_path, "reb", v)
    assert sep > 0 and vr > 0
    lost = 0.5 * (M_P / 2) * (v ** 2 - vr ** 2)
    assert rel(lost, W) < 0.01, (lost, W)
    # and without adhesion outside the hysteresis loop nothing is lost: a wall-free
    # check that the loss is not numerical dissipation of the elastic part
    assert vr < v


@pytest.mark.parametrize("wall", ["primitive", "mesh"])
def test_wall_contact_uses_R_eq_r(tmp_path, wall):
    """Sphere on a plane (fix wall/gran model jkr, primitive and mesh): R_eq = r,
    m* = m, the reduced modulus of sphere and wall material."""
    W = J.hysteresis_energy(GAMMA, R_P, E_PW)
    vc = J.critical_velocity(GAMMA, R_P, E_PW, M_P)
    v = 3 * vc
    sep, vr = impact(tmp_path, "wall", v, wall=wall)
    assert sep > 0 and vr > 0
    lost = 0.5 * M_P * (v ** 2 - vr ** 2)
    assert rel(lost, W) < 0.01, (lost, W)
    # a damped slow impact sticks at the zero-load overlap of R = r
    FC, a0, dc = J.scales(GAMMA, R_P, E_PW)
    sep, vr = impact(tmp_path, "wall_eq", 0.2 * vc, e=0.3, t_end=3e-5, dt=1e-9, wall=wall)
    assert rel(-sep, J.zero_load_overlap(a0, R_P)) < 2e-3
    # undamped below v_c: held, swinging into the gap and back, never beyond -delta_c
    trace = 'fix pr all print 20 "${sep}" file sep.txt screen no'
    sep, vr = impact(tmp_path, "wall_held", 0.7 * vc, wall=wall, extra=trace)
    s = np.loadtxt(tmp_path / "wall_held" / "sep.txt")
    touched = np.cumsum(s < 0) > 0
    assert s[touched].max() > 0.2 * dc and s[touched].max() < dc


def test_sphere_shrunk_after_init_keeps_its_gap_range(tmp_path):
    """The gap range is set at `run` from the smallest sphere then (r = 10 um); a
    sphere made smaller during the run (fix adapt, as a late insertion would) needs a
    range 2.9x larger on a wall: the model enlarges it at the first touch, so the
    undamped rebound still loses the full hysteresis energy of r = 2 um (with the
    range of 10 um spheres the neck would break at about half of delta_c)."""
    r = 2e-6
    m = J.sphere_mass(r, RHO)
    W = J.hysteresis_energy(GAMMA, r, E_PW)
    v = 3 * J.critical_velocity(GAMMA, r, E_PW, m)
    script = head() + pair_model() + f"""timestep 5e-10
create_atoms 1 single {r + 2e-7} 0 0
set atom 1 diameter {2 * R_P} density {RHO}
fix w all wall/gran model jkr tangential jkr primitive type 2 xplane 0
variable dd equal {2 * r}
fix ad all adapt 1 atom diameter v_dd reset no
velocity all set -{v} 0 0
fix integr all nve/sphere
variable sep equal x[1]-{r}
variable vr equal vx[1]
variable m equal mass[1]
run 20000
print "RESULT ${{sep}} ${{vr}} ${{m}}"
"""
    out = run(script, tmp_path)
    assert out.returncode == 0, out.stdout[-3000:]
    sep, vr, mass = map(float, [l for l in out.stdout.splitlines() if l.startswith("RESULT")][-1].split()[1:])
    assert rel(mass, m) < 1e-12                 # fix adapt kept the density
    assert sep > 0 and vr > 0
    assert rel(0.5 * m * (v ** 2 - vr ** 2), W) < 0.01


def test_sliding_spring_and_limit_at_zero_load(tmp_path):
    """A sphere held at the zero-load overlap on a wall and dragged along it at speed
    u: the tangential force grows as k_T u t with k_T = 8 G_s a_0 (Eq. 2.17a) and
    saturates at tau_F |F_ne + 2 F_C| = 2 tau_F F_C (Eq. 2.18a, F_ne = 0); the stock
    Coulomb limit tau_F |F_n| would be zero there."""
    FC, a0, dc = J.scales(GAMMA, R_P, E_PW)
    d0 = J.zero_load_overlap(a0, R_P)
    u, dt = 1e-3, 1e-9
    kT = 8 * G_PW * a0
    t_slip = 2 * TAU_F * FC / (kT * u)
    script = head() + f"""pair_style gran model jkr tangential jkr
pair_coeff * *
timestep {dt}
create_atoms 1 single 0 0 {R_P - d0!r}
set atom * diameter {2 * R_P} density {RHO}
fix w all wall/gran model jkr tangential jkr primitive type 2 zplane 0
fix mv all move linear {u} 0 0
dump d all custom 100 dump.s id fx fz omegay
dump_modify d format "%d %.17g %.17g %.17g"
run {int(3 * t_slip / dt)}
"""
    out = run(script, tmp_path)
    assert out.returncode == 0, out.stdout[-3000:]
    d = dump_series(out, "dump.s")
    t = d["step"] * dt
    assert np.max(np.abs(d["fz"])) < 1e-4 * FC            # zero load
    assert np.all(d["omegay"] == 0.0)                      # fix move holds the spin at zero
    early = (t > 0) & (t < 0.8 * t_slip)
    assert np.max(np.abs(-d["fx"][early] / (kT * u * t[early]) - 1)) < 1e-9
    late = t > 1.2 * t_slip
    assert np.max(np.abs(-d["fx"][late] / (2 * TAU_F * FC) - 1)) < 1e-6


@pytest.mark.parametrize("kind", ["sliding", "rolling"])
def test_dashpots(tmp_path, kind):
    """The dashpots of the resistances, before the limits: sliding eta_T = eta_N =
    2 sqrt(5/6) |beta| sqrt(2 E a m*) (beta from e = 0.5), rolling
    eta_R = 2 zeta_R sqrt(k_R I / R) (zeta_R = 0.3, I = 2/5 m r^2): the force (torque)
    is the spring's plus eta times the sliding (rolling) velocity."""
    FC, a0, dc = J.scales(GAMMA, R_P, E_PW)
    z0 = R_P - J.zero_load_overlap(a0, R_P)
    e, zr, dt = 0.5, 0.3, 1e-9
    if kind == "sliding":
        beta = math.log(e) / math.sqrt(math.log(e) ** 2 + math.pi ** 2)
        eta = 2 * math.sqrt(5 / 6) * abs(beta) * math.sqrt(2 * E_PW * a0 * M_P)
        speed, k = 1e-3, 8 * G_PW * a0                      # u; F = k u t + eta u
        motion, cols, tangential, rolling = f"fix mv all move linear {speed} 0 0", "fx", "jkr", "off"
        limit = 2 * TAU_F * FC
    else:
        kR = 4 * FC
        eta = 2 * zr * math.sqrt(kR * 0.4 * M_P * R_P ** 2 / R_P)
        w = 2 * math.pi / 1e-3
        speed, k = R_P * w, kR                              # v_L = R w; M = k v_L t + eta v_L
        motion, cols, tangential, rolling = (f"fix mv all move rotate 0 0 {z0!r} 1 0 0 1e-3", "tqx", "off", "jkr")
        limit = 4 * FC * 0.02 * R_P
    t_lim = (limit - eta * speed) / (k * speed)
    script = head(e=e, zr=zr) + f"""pair_style gran model jkr
pair_coeff * *
timestep {dt}
create_atoms 1 single 0 0 {z0!r}
set atom * diameter {2 * R_P} density {RHO}
fix w all wall/gran model jkr tangential {tangential} rolling_friction {rolling} primitive type 2 zplane 0
{motion}
dump d all custom 20 dump.s id {cols}
dump_modify d format "%d %.17g"
run {int(0.8 * t_lim / dt)}
"""
    out = run(script, tmp_path)
    assert out.returncode == 0, out.stdout[-3000:]
    d = dump_series(out, "dump.s")
    t = d["step"] * dt
    got = -d[cols][t > 0]
    want = k * speed * t[t > 0] + eta * speed
    assert eta * speed > 0.5 * want.min()                 # the dashpot dominates the first samples
    assert np.max(np.abs(got / want - 1)) < 1e-9, kind


@pytest.mark.parametrize("axis,kind", [((1, 0, 0), "rolling"), ((0, 0, 1), "twisting")])
def test_rolling_and_twisting_limits_at_zero_load(tmp_path, axis, kind):
    """A sphere held at the zero-load overlap on a wall and spun about an axis in the
    wall plane (rolling) or normal to it (twisting): the resisting torque saturates at
    4 F_C (a/a_0)^(3/2) theta_crit R (Eq. 2.18c) and (3 pi/16) a tau_F |F_ne + 2 F_C|
    (Eq. 2.18b), with a = a_0 and F_ne = 0."""
    FC, a0, dc = J.scales(GAMMA, R_P, E_PW)
    d0 = J.zero_load_overlap(a0, R_P)
    limit = 4 * FC * 0.02 * R_P if kind == "rolling" else 3 * math.pi / 16 * a0 * TAU_F * 2 * FC
    # springs: rolling M = k_R R w t, k_R = 4 F_C (a/a0)^(3/2); twisting M = (k_T a^2/2) w t
    w, dt = 2 * math.pi / 1e-3, 1e-9
    slope = 4 * FC * R_P * w if kind == "rolling" else 8 * G_PW * a0 * a0 ** 2 / 2 * w
    t_sat = limit / slope
    z0 = R_P - d0
    script = head() + f"""pair_style gran model jkr
pair_coeff * *
timestep 1e-9
create_atoms 1 single 0 0 {z0!r}
set atom * diameter {2 * R_P} density {RHO}
fix w all wall/gran model jkr tangential off rolling_friction jkr primitive type 2 zplane 0
fix mv all move rotate 0 0 {z0!r} {axis[0]} {axis[1]} {axis[2]} 1e-3
dump d all custom 50 dump.s id tqx tqy tqz fz
dump_modify d format "%d %.17g %.17g %.17g %.17g"
run {int(3 * t_sat / dt)}
"""
    out = run(script, tmp_path)
    assert out.returncode == 0, out.stdout[-3000:]
    series = dump_series(out, "dump.s")
    t = series["step"] * dt
    m = -(series["tqx"] * axis[0] + series["tqy"] * axis[1] + series["tqz"] * axis[2])
    early = (t > 0) & (t < 0.8 * t_sat)
    assert early.sum() > 5
    assert np.max(np.abs(m[early] / (slope * t[early]) - 1)) < 1e-9, kind
    d = {c: [v[-1]] for c, v in series.items()}
    tq = np.array([d["tqx"][0], d["tqy"][0], d["tqz"][0]])
    assert abs(d["fz"][0]) < 1e-4 * FC
    # opposes the spin, at the limit
    assert rel(-float(np.dot(tq, axis)), limit) < 1e-6, (tq, limit)
    assert np.linalg.norm(tq - np.dot(tq, axis) * np.array(axis)) < 1e-9 * limit


def test_damping_weak_adhesion_rebounds_like_hertz(tmp_path):
    """With weak adhesion (a_0 << a) JKR tends to Hertz: an impact with the paper's
    e = 0.7 rebounds like the stock model hertz with the same Tsuji-type damping,
    and the gap closes as (a_0/a)^(3/2) ~ gamma^(1/2) (the attractive term)."""
    v, kw = 1.0, dict(e=0.7, t_end=2e-6, dt=2e-10, gap=1e-7)
    out = run(impact_script(v, **kw).replace(pair_model(), "pair_style gran model hertz tangential history\n"
                                                               "pair_coeff * *\n"), tmp_path / "hertz")
    assert out.returncode == 0, out.stdout[-3000:]
    e_hertz = float([l for l in out.stdout.splitlines() if l.startswith("RESULT")][-1].split()[2]) / v
    assert 0.65 < e_hertz < 0.75
    diff = {}
    for g in (1e-4, 1e-6):
        sep, vr = impact(tmp_path, f"g{g}", v, gamma=g, **kw)
        assert sep > 0 and vr < e_hertz * v
        diff[g] = e_hertz - vr / v
    assert diff[1e-6] < 0.005, diff
    assert 5 < diff[1e-4] / diff[1e-6] < 20, diff


# ---------------------------------------------------------------------------
# MPI and restart: a small cluster of sticky spheres with all three models

def cluster_atoms(a=2 * R_P + 2e-7, v=0.03):
    """Six spheres on the axes flying at speed v (below v_c) at a seventh at rest in
    the origin, two of them off-centre: they stick into one cluster, with sliding,
    rolling and twisting in the contacts."""
    pos = [(a, 0, 0), (-a, 0, 0), (0, a, 0), (0, -a, 2e-6), (0, 0, a), (1e-6, -1e-6, -a)]
    lines = ["create_atoms 1 single 0 0 0"]
    for k, p in enumerate(pos, 2):
        n = math.sqrt(sum(c * c for c in p))
        vel = " ".join(f"{-v * c / n:.17g}" for c in p)
        lines.append(f"create_atoms 1 single {p[0]} {p[1]} {p[2]}\ngroup a{k} id {k}\nvelocity a{k} set {vel}")
    lines.append(f"set atom * diameter {2 * R_P} density {RHO}")
    return "\n".join(lines) + "\n"


def cluster_script(steps, procs="", tail="", first=True, restart_file=None):
    body = head(e=0.5, zr=0.3, procs=procs) + pair_model("jkr", "jkr") + "timestep 1e-9\n"
    if first:
        body += cluster_atoms()
    body += f"""fix integr all nve/sphere
dump d all custom {steps} dump.c id x y z vx vy vz omegax omegay omegaz
dump_modify d format "%d %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g" sort id
run {steps}
{tail}"""
    return body


def dump_last(out, name="dump.c"):
    lines = (out.workdir / name).read_text().splitlines()
    k = max(i for i, l in enumerate(lines) if l.startswith("ITEM: ATOMS"))
    return np.array([[float(t) for t in l.split()] for l in lines[k + 1:]])


def test_one_vs_two_ranks_same_trajectories(tmp_path):
    outs = {}
    for name, n, procs in (("np1", 1, ""), ("np2x", 2, "processors 2 1 1"), ("np2y", 2, "processors 1 2 1")):
        out = run(cluster_script(14000, procs=procs), tmp_path / name, nprocs=n)
        assert out.returncode == 0, out.stdout[-3000:]
        outs[name] = dump_last(out)
    ref = outs["np1"]
    # the cluster collided and stuck: every sphere holds to the centre one
    FC, a0, dc = J.scales(GAMMA, R_PP, E_PP)
    x = ref[:, 1:4]
    assert np.all(np.linalg.norm(x[1:] - x[0], axis=1) < 2 * R_P + dc)
    assert np.abs(ref[:, 7:]).max() > 1.0       # the off-centre hits set spheres spinning
    for name in ("np2x", "np2y"):
        assert np.allclose(outs[name][:, 1:4], ref[:, 1:4], rtol=0, atol=1e-15), name
        assert np.allclose(outs[name][:, 4:], ref[:, 4:], rtol=1e-9, atol=1e-12), name


def test_held_pair_across_the_rank_cut(tmp_path):
    """An undamped pair below v_c swinging into the gap (held only by the contact
    history) straddles the cut of 2 ranks: the same trajectory as on 1 rank; and
    inside the hysteresis loop energy is conserved: each swing turns at the gap of
    the closed form."""
    FC, a0, dc = J.scales(GAMMA, R_PP, E_PP)
    vc = J.critical_velocity(GAMMA, R_PP, E_PP, M_P / 2)
    trace = 'fix pr all print 20 "${sep}" file sep.txt screen no'
    one = impact(tmp_path, "np1", 0.7 * vc, extra=trace)
    two = impact(tmp_path, "np2", 0.7 * vc, nprocs=2, procs="processors 2 1 1", extra=trace)
    s1 = np.loadtxt(tmp_path / "np1" / "sep.txt")
    s2 = np.loadtxt(tmp_path / "np2" / "sep.txt")
    touched = np.cumsum(s1 < 0) > 0
    assert s1[touched].max() > 0.2 * dc             # it did swing into the gap
    # energy is conserved inside the loop: every swing turns where the tensile work
    # from delta = 0 equals the kinetic energy (0.7 v_c)^2 / v_c^2 = 0.49 W
    s_turn = -J.turning_overlap(0.49, dc)
    peaks = [s1[k] for k in range(1, len(s1) - 1) if touched[k] and s1[k] > 0 and s1[k - 1] < s1[k] >= s1[k + 1]]
    assert len(peaks) >= 3
    assert np.max(np.abs(np.array(peaks) - s_turn)) < 2e-3 * dc, (peaks, s_turn)
    assert np.max(np.abs(s1 - s2)) < 1e-9 * dc and abs(one[1] - two[1]) < 1e-9 * vc


@pytest.mark.parametrize("wall", [None, "primitive"])
def test_restart_continues_with_contact_history(tmp_path, wall):
    """A run split by write_restart/read_restart ends where the straight run ends;
    the split falls where a pair (or a sphere and a wall) holds in the gap
    (0 < separation < delta_c), which only the contact history keeps together."""
    R, E, m = (R_PP, E_PP, M_P / 2) if wall is None else (R_P, E_PW, M_P)
    FC, a0, dc = J.scales(GAMMA, R, E)
    vc = J.critical_velocity(GAMMA, R, E, m)
    dt, n = 5e-10, 24000
    trace = 'fix pr all print 20 "$(step) ${sep}" file sep.txt screen no'
    straight = impact_script(0.7 * vc, t_end=n * dt, extra=trace, wall=wall)
    out = run(straight, tmp_path / "straight")
    assert out.returncode == 0, out.stdout[-3000:]
    ref = [float(t) for t in [l for l in out.stdout.splitlines() if l.startswith("RESULT")][-1].split()[1:]]
    tr = printed(out, "sep.txt")
    touched = np.cumsum(tr[:, 1] < 0) > 0
    in_gap = touched & (tr[:, 1] > 0.2 * dc) & (tr[:, 1] < dc)
    assert in_gap.any(), "the stuck pair never swings into the gap"
    n1 = int(tr[np.argmax(in_gap), 0])

    out1 = run(impact_script(0.7 * vc, t_end=n1 * dt, wall=wall) + "write_restart jkr.restart\n", tmp_path / "split")
    assert out1.returncode == 0, out1.stdout[-3000:]
    sep1 = float([l for l in out1.stdout.splitlines() if l.startswith("RESULT")][-1].split()[1])
    assert 0 < sep1 < dc
    # the second part: materials, models, the wall and the variables again
    again = [l for l in straight.splitlines() if l.startswith(("fix m", "fix w ", "fix p ", "variable "))]
    second = """atom_modify map array
read_restart jkr.restart
newton off
neighbor 2e-6 bin
neigh_modify delay 0
communicate single vel yes
""" + pair_model() + "\n".join(again) + f"""
timestep {dt}
fix integr all nve/sphere
run {n - n1}
print "RESULT ${{sep}} ${{vr}}"
"""
    out2 = run(second, tmp_path / "split")
    assert out2.returncode == 0, out2.stdout[-3000:]
    got = [float(t) for t in [l for l in out2.stdout.splitlines() if l.startswith("RESULT")][-1].split()[1:]]
    assert abs(got[0] - ref[0]) < 1e-6 * dc and abs(got[1] - ref[1]) < 1e-9 * vc, (got, ref)


# ---------------------------------------------------------------------------
# bad input

def test_missing_surface_energy_names_the_keyword(tmp_path):
    script = "\n".join(l for l in head().splitlines() if "surfaceEnergy" not in l) + "\n" + pair_model() + """
create_atoms 1 single 0 0 0
run 1
"""
    out = run(script, tmp_path, timeout=60)
    assert out.returncode != 0
    assert "surfaceEnergy" in out.stdout, out.stdout[-2000:]


@pytest.mark.parametrize("value,nprocs", [("-0.01", 1), ("0", 1), ("-0.01", 2)])
def test_non_positive_surface_energy_is_refused(tmp_path, value, nprocs):
    procs = "processors 2 1 1" if nprocs == 2 else ""
    out = run(head(gamma=value, procs=procs) + pair_model() + "create_atoms 1 single 0 0 0\nrun 1\n", tmp_path,
              nprocs=nprocs, timeout=60)
    assert out.returncode != 0
    msg = [l for l in out.stdout.splitlines() if "ERROR" in l]
    assert msg and "surfaceEnergy" in msg[0] and value in msg[0], out.stdout[-2000:]


@pytest.mark.parametrize("prop,model", [("criticalRollingAngle", "rolling_friction jkr"),
                                        ("coefficientFriction", "tangential jkr")])
def test_missing_property_of_tangential_or_rolling_is_named(tmp_path, prop, model):
    script = "\n".join(l for l in head().splitlines() if prop not in l) + f"""
pair_style gran model jkr {model}
pair_coeff * *
create_atoms 1 single 0 0 0
run 1
"""
    out = run(script, tmp_path, timeout=60)
    assert out.returncode != 0
    msg = [l for l in out.stdout.splitlines() if "ERROR" in l]
    assert msg and prop in msg[0] and model in msg[0], out.stdout[-2000:]


@pytest.mark.parametrize("cmd", ["pair_style gran model hertz tangential jkr",
                                 "pair_style gran model jkr tangential history",
                                 "pair_style gran model jkr cohesion sjkr",
                                 "fix w all wall/gran model jkr rolling_friction epsd2 primitive type 2 zplane 0"])
def test_unregistered_combination_is_refused_by_name(tmp_path, cmd):
    """Without its own refusal the library would fall back to its generic variant
    and stop with "Unknown normal model"."""
    script = head() + ("" if cmd.startswith("pair") else pair_model()) + cmd + "\n" + (
        "pair_coeff * *\n" if cmd.startswith("pair") else "") + "create_atoms 1 single 0 0 1e-5\nrun 1\n"
    out = run(script, tmp_path, timeout=60)
    assert out.returncode != 0
    msg = [l for l in out.stdout.splitlines() if "ERROR" in l]
    assert msg and "is not available" in msg[0] and cmd.split()[1 if cmd.startswith("pair") else 3] in msg[0], \
        out.stdout[-2000:]


def test_unknown_model_option_is_refused(tmp_path):
    out = run(head() + "pair_style gran model jkr tangential jkr stiff yes\npair_coeff * *\nrun 1\n", tmp_path,
              timeout=60)
    assert out.returncode != 0
    assert "ERROR" in out.stdout


@pytest.mark.parametrize("value", ["0", "-0.02"])
def test_non_positive_critical_rolling_angle_is_refused(tmp_path, value):
    script = head().replace("criticalRollingAngle peratomtypepair 2 0.02 0.02 0.02 0.02",
                            f"criticalRollingAngle peratomtypepair 2 {value} 0.02 0.02 0.02")
    out = run(script + pair_model(rolling="jkr") + "create_atoms 1 single 0 0 0\n"
         f"set atom * diameter {2 * R_P} density {RHO}\nrun 1\n", tmp_path, timeout=60)
    assert out.returncode != 0
    msg = [l for l in out.stdout.splitlines() if "ERROR" in l]
    assert msg and "criticalRollingAngle for types 1 1 is " + value in msg[0] and "rad" in msg[0], \
        out.stdout[-2000:]
