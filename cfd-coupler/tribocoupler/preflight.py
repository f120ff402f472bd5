"""Preflight: the numbers of a scene that decide which effects matter and whether the set-up
can be right, each with a verdict, computed before anything runs.

    rows = check(scene)          # [Row(name, value, verdict, why)], verdict ok|warn|refuse|info
    print(table(rows))

Verdicts: ok (resolved / needed and on), info (a number to know), warn (works, but costs or
loses accuracy: the text says how much), refuse (cannot be right: run-coupled stops unless
--force).  docs/preflight.md gives the formulas; the restitution error of an under-resolved
contact is the project's own measurement (docs/contact-timestep.csv, bench/contact_timestep.py).
"""
import csv
import functools
import math
from dataclasses import dataclass
from pathlib import Path

from scipy.constants import epsilon_0 as EPS0

ROOT = Path(__file__).resolve().parents[2]
CONTACT_TABLE = ROOT / "docs" / "contact-timestep.csv"

# the thresholds of the verdicts (one place; docs/preflight.md quotes them)
RESTITUTION_WARN, RESTITUTION_REFUSE = 0.05, 0.15     # relative restitution error
COURANT_WARN, COURANT_REFUSE = 0.8, 1.0
CELL_OK, CELL_REFUSE = 3.0, 1.0                        # cell width / particle diameter
EXPLICIT_WARN, EXPLICIT_REFUSE = 0.02, 0.10            # explicit drag error ~ 1.5 T / tau_p
ELECTRO_OFF, ELECTRO_NEEDED = 1e-3, 1e-2               # electrostatic / (weight or drag)
TWO_WAY_MASS_LOADING = 0.01                            # below: the gas hardly feels the particles


@dataclass
class Row:
    name: str
    number: float
    verdict: str
    why: str

    @property
    def value(self):
        return f"{self.number:.3g}"


# ------------------------------------------------------------------ contacts
def hertz_duration(m_eff, r_eff, e_eff, v):
    """Duration of an elastic Hertz impact at speed v (Johnson 1985): 2.868 (m*^2/(R* E*^2 v))^(1/5), s."""
    return 2.868 * (m_eff ** 2 / (r_eff * e_eff ** 2 * v)) ** 0.2


def hooke_duration(m_eff, k):
    """Half period of the linear spring pi sqrt(m*/k), s (undamped)."""
    return math.pi * math.sqrt(m_eff / k)


def damping_stretch(e):
    """How much the dashpot of a linear spring-dashpot with restitution e (0 < e <= 1) lengthens
    its contact: the damped half period over the undamped one, sqrt(1 + (ln e / pi)^2)."""
    return math.sqrt(1 + (math.log(e) / math.pi) ** 2)


def pair_and_wall(p, w):
    """(m*, R*, E*) of a particle-particle and of a particle-wall contact."""
    r = 0.5 * p["diameter"]
    m = p["density"] * math.pi / 6.0 * p["diameter"] ** 3
    ep = p["youngs_modulus"] / (1.0 - p["poisson_ratio"] ** 2)
    pair = (0.5 * m, 0.5 * r, 0.5 * ep)
    wall = None
    if w is not None and w.get("youngs_modulus"):
        ew = w["youngs_modulus"] / (1.0 - w["poisson_ratio"] ** 2)
        wall = (m, r, 1.0 / (1.0 / ep + 1.0 / ew))
    return pair, wall


# the measured table: bench/contact_timestep.py, the duct scene's contact lines (its scene file's
# particles and walls) at these impact speeds
BENCH_SCENE = ROOT / "inputs" / "duct" / "scene.toml"
BENCH_SPEEDS = (2.0, 5.0, 10.0, 20.0, 40.0)


@functools.lru_cache(maxsize=None)
def _bench_contacts():
    from .scene import load
    b = load(BENCH_SCENE)
    return pair_and_wall(b["particles"], b["walls"])


def steps_per_contact_bench(dt, kind):
    """Steps per contact of the measured table's material at its fastest impact."""
    pair, wall = _bench_contacts()
    return hertz_duration(*(pair if kind == "pair" else wall), max(BENCH_SPEEDS)) / dt


def restitution_error(steps, kind):
    """The measured largest relative restitution error at `steps` DEM steps per contact
    (log-log interpolation in docs/contact-timestep.csv; clamped at its ends)."""
    pts = []
    with open(CONTACT_TABLE) as f:
        for r in csv.DictReader(f):
            if r["kind"] == kind:
                pts.append((steps_per_contact_bench(float(r["dt"]), kind), float(r["max_rel_error"])))
    pts.sort()
    if steps <= pts[0][0]:
        return pts[0][1]
    if steps >= pts[-1][0]:
        return pts[-1][1]
    for (s0, e0), (s1, e1) in zip(pts, pts[1:]):
        if s0 <= steps <= s1:
            f = math.log(steps / s0) / math.log(s1 / s0)
            return math.exp(math.log(e0) + f * (math.log(e1) - math.log(e0)))


def grade(x, warn, refuse):
    return "refuse" if x > refuse else "warn" if x > warn else "ok"


def contact_rows(s):
    p, w, dt = s["particles"], s["walls"], s["dem"]["dt"]
    v = s["flow"]["impact_speed"] or s["flow"]["u_max"]
    pair, wall = pair_and_wall(p, w if w["youngs_modulus"] else None)
    rows = []
    for kind, eff in (("pair", pair), ("wall", wall)):
        if eff is None:
            continue
        if p["contact"] == "hooke":
            tc = hooke_duration(eff[0], p["stiffness"])
            law = f"linear spring k = {p['stiffness']:g} N/m"
        else:
            tc = hertz_duration(*eff, v)
            law = f"Hertz at {v:g} m/s"
        n = tc / dt
        err = restitution_error(n, kind)
        verdict = grade(err, RESTITUTION_WARN, RESTITUTION_REFUSE)
        rows.append(Row(f"DEM steps per {'particle-particle' if kind == 'pair' else 'particle-wall'} contact",
                        n, verdict,
                        f"contact {tc:.3g} s ({law}), dt {dt:g} s: measured restitution error up to "
                        f"{100 * err:.2g} % (ok <= {100 * RESTITUTION_WARN:g} %, refused above "
                        f"{100 * RESTITUTION_REFUSE:g} %)"
                        + ("; the paper's numerics return impacts faster than they went in" if err > 0.5 else "")))
    return rows


# ------------------------------------------------------------------ gas
def relaxation_time(s):
    """Particle relaxation time at the scene's slip speed, s: Stokes' rho_p d^2 / (18 mu)
    with the Schiller-Naumann factor 1 + 0.15 Re^0.687 (Re < 1000).  The slip is flow.slip,
    or the terminal speed under gravity (solved by fixed-point iteration), or none (Stokes)."""
    p, g, f = s["particles"], s["gas"], s["flow"]
    tau_st = p["density"] * p["diameter"] ** 2 / (18.0 * g["viscosity"])
    grav = math.sqrt(sum(x * x for x in s["gravity"]["vector"]))

    def factor(w):
        re = min(g["density"] * w * p["diameter"] / g["viscosity"], 1000.0)
        return 1.0 + 0.15 * re ** 0.687
    if f["slip"] > 0:
        return tau_st / factor(f["slip"])
    if grav == 0:
        return tau_st
    tau = tau_st
    for _ in range(100):
        tau = tau_st / factor(grav * tau)
    return tau


def slip_speed(s):
    return s["flow"]["slip"] or relaxation_time(s) * math.sqrt(sum(x * x for x in s["gravity"]["vector"]))


def gas_rows(s):
    rows = []
    p, g, c, f = s["particles"], s["gas"], s["coupling"], s["flow"]
    tau = relaxation_time(s)
    T = c["interval"]
    ratio = T / tau
    if c["force"] == "explicit":
        err = 1.5 * ratio
        rows.append(Row("coupling interval / particle relaxation time", ratio,
                        grade(err, EXPLICIT_WARN, EXPLICIT_REFUSE),
                        f"T = {T:g} s, tau_p = {tau:.3g} s at {slip_speed(s):.3g} m/s slip; explicit drag: error about 1.5 T/tau_p = "
                        f"{100 * err:.2g} % (docs/coupling-interval.png)"))
    else:
        rows.append(Row("coupling interval / particle relaxation time", ratio,
                        "ok" if ratio <= 1 else "warn",
                        f"T = {T:g} s, tau_p = {tau:.3g} s at {slip_speed(s):.3g} m/s slip; implicit drag is stable at any ratio and "
                        "exact in a steady gas" + ("" if ratio <= 1 else "; the gas seen by a particle changes "
                                                   "within an interval: shorten it")))
    st = tau * f["u_max"] / f["length"]
    rows.append(Row("Stokes number tau_p U / L", st, "info",
                    f"U = {f['u_max']:g} m/s, L = {f['length']:g} m: "
                    + ("the particles follow the gas" if st < 0.1 else
                       "the particles answer the gas slowly (over many flow times L/U)" if st > 10 else
                       "partly following the gas")))
    if s["effects"]["coupling"] != "analytic" and s["cfd"]["mesh"] == "case":
        rows.append(Row("cell width / particle diameter", float("nan"), "info",
                        "the template case's own mesh (cfd.mesh = 'case'): not checked here; see its checkMesh and "
                        "the sample-point accuracy of docs/coupling-mesh.md"))
    if s["effects"]["coupling"] != "analytic" and s["cfd"]["mesh"] == "blockMesh":
        m = s["mesh"]
        h = [(hi - lo) / n for lo, hi, n in zip(m["lo"], m["hi"], m["cells"])]
        wmin = min(h) / p["diameter"]
        vr = h[0] * h[1] * h[2] / (math.pi / 6.0 * p["diameter"] ** 3)
        rows.append(Row("cell width / particle diameter", wmin,
                        "refuse" if wmin < CELL_REFUSE else "warn" if wmin < CELL_OK else "ok",
                        f"smallest cell {min(h):.3g} m, cell volume {vr:.3g} particle volumes; volume "
                        f"averaging needs cells of at least {CELL_OK:g} diameters (one at least for "
                        "the divided void fraction)"))
        hf = min(h) if f["axis"] == "none" else h["xyz".index(f["axis"])]
        co = f["u_max"] * s["cfd"]["dt"] / hf
        rows.append(Row("CFD Courant number", co, grade(co, COURANT_WARN, COURANT_REFUSE),
                        f"u_max {f['u_max']:g} m/s, dt {s['cfd']['dt']:g} s, cell {hf:.3g} m "
                        + (f"along {f['axis']}" if f["axis"] != "none" else "(the smallest)")
                        + f" (PISO needs <= {COURANT_REFUSE:g})"))
    if s["effects"]["coupling"] != "analytic":
        load = f["solids_fraction"] * p["density"] / ((1.0 - f["solids_fraction"]) * g["density"])
        two = s["effects"]["coupling"] == "two-way"
        rows.append(Row("mass loading (particle / gas mass)", load,
                        "warn" if two and load < TWO_WAY_MASS_LOADING else "ok",
                        f"solids fraction {f['solids_fraction']:g}: "
                        + ("the gas hardly feels the particles: one-way coupling would do, two-way "
                           "costs the exchange of the sources" if load < TWO_WAY_MASS_LOADING else
                           "the particles change the gas: two-way coupling" + ("" if two else " is needed (one-way is on)"))))
    return rows


# ------------------------------------------------------------------ charge
def q_max(s):
    ch, p = s["charging"], s["particles"]
    if ch["q_max"] > 0:
        return ch["q_max"]
    if s["effects"]["charging"] == "area":
        return ch["sigma_sat"] * math.pi * p["diameter"] ** 2
    return 0.0


def electro_rows(s):
    p, f, e = s["particles"], s["flow"], s["electrostatics"]
    on = s["effects"]["electrostatics"] != "none"
    rows = []
    if s["effects"]["charging"] == "condenser" and s["charging"]["nc"] > 0:
        nc = s["charging"]["nc"]
        rows.append(Row("condenser n_c (impacts to equilibrium)", nc, "info",
                        "n_c < 1: one impact reaches q_eq, transfers stop there" if nc < 1 else
                        f"a particle needs about {nc:.3g} impacts to reach q_eq"))
    q = q_max(s)
    if q == 0.0:
        rows.append(Row("electrostatic / (weight or drag)", 0.0, "warn" if on else "ok",
                        "neutral powder (no charging, no charge given): electrostatics can be off"
                        + (" - it is on and costs time for no force" if on else "")))
        return rows
    r = 0.5 * p["diameter"]
    m = p["density"] * math.pi / 6.0 * p["diameter"] ** 3
    ke = 1.0 / (4.0 * math.pi * EPS0)
    f_image = ke * q * q / (2.0 * r) ** 2              # at contact with a grounded wall
    n = f["solids_fraction"] / (math.pi / 6.0 * p["diameter"] ** 3)
    f_space = q * (n * q) * (0.5 * f["length"]) / EPS0   # slab of space charge, at its edge
    g = math.sqrt(sum(x * x for x in s["gravity"]["vector"]))
    weight, drag = m * g, m * slip_speed(s) / relaxation_time(s)
    ref = max(weight, drag)
    fe = max(f_image, f_space)
    ratio = fe / ref if ref > 0 else math.inf
    need = ratio >= ELECTRO_NEEDED
    verdict = ("ok" if on else "warn") if need else ("warn" if on and ratio < ELECTRO_OFF else "ok")
    rows.append(Row("electrostatic / (weight or drag)", ratio, verdict,
                    f"at q = {q:.3g} C: image force at contact {f_image:.3g} N, space charge {f_space:.3g} N "
                    f"against weight {weight:.3g} N and drag {drag:.3g} N: "
                    + ("electrostatics matter" + ("" if on else " but are off")
                       if need else "electrostatics can be off" if ratio < ELECTRO_OFF else "a small effect")))
    if on and e["cutoff"] > 0:
        v = f["impact_speed"] or f["u_max"]
        t_cross = 0.1 * e["cutoff"] / v
        t_upd = e["every"] * s["dem"]["dt"]
        ratio = t_upd / t_cross
        rows.append(Row("electrostatic update / time to cross cutoff/10", ratio,
                        "ok" if ratio <= 1 else "warn",
                        f"every {e['every']} steps = {t_upd:.3g} s; a particle at {v:g} m/s crosses a tenth of "
                        f"the cutoff {e['cutoff']:g} m in {t_cross:.3g} s"))
    return rows


def check(s):
    return contact_rows(s) + gas_rows(s) + electro_rows(s)


def table(rows, title=None):
    w0 = max(len(r.name) for r in rows)
    w1 = max(len(r.value) for r in rows)
    out = [f"preflight{': ' + title if title else ''}",
           f"  {'check':<{w0}}  {'value':>{w1}}  verdict  why"]
    out += [f"  {r.name:<{w0}}  {r.value:>{w1}}  {r.verdict:<7}  {r.why}" for r in rows]
    return "\n".join(out)


def refused(rows):
    return [r for r in rows if r.verdict == "refuse"]
