"""The disperser paper's critical model parameters and scene analyses (disperser-condenser-charging.md).

The materials (Table 1) and samples (Table 3) are read from the one table
``inputs/disperser/materials.toml``; from them:

* Table 2: the Hertz-matched linear spring stiffness (Eqs. 21-22) and the maximum contact
  area of the linear model (Eq. 20) at an impact speed v (10 m/s);
* k of Eq. 28 (n_c = 7.5), q_eq of Eq. 24, the particle counts of Table 3.

`tribopost disperser-table2` (cli.py) prints Table 2.  SI units throughout.
"""
import math
import tomllib
from pathlib import Path

from scipy.constants import e as E_CHARGE, epsilon_0 as EPS0  # noqa: F401  (E_CHARGE: docs)

MATERIALS_FILE = Path(__file__).resolve().parents[2] / "inputs" / "disperser" / "materials.toml"

_MATERIAL_KEYS = ("name", "diameters", "density", "youngs_modulus", "poisson_ratio", "friction_pp",
                  "friction_pw", "restitution_pp", "restitution_pw", "work_function")
_WALL_KEYS = ("name", "density", "youngs_modulus", "poisson_ratio", "work_function")
_CHARGING_KEYS = ("zs", "zp", "xi", "nc", "vref")


class MaterialsError(ValueError):
    pass


def _check(table, keys, where, path):
    missing = [k for k in keys if k not in table]
    extra = [k for k in table if k not in keys]
    if missing or extra:
        raise MaterialsError(f"{path}: [{where}]: " + "; ".join(
            ([f"missing {', '.join(missing)}"] if missing else []) +
            ([f"unknown {', '.join(extra)}"] if extra else [])))
    for k in keys:
        v = table[k]
        if k == "name":
            continue
        vals = v if isinstance(v, list) else [v]
        for x in vals:
            if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x) or \
                    (x <= 0 and k != "poisson_ratio"):
                raise MaterialsError(f"{path}: [{where}] {k} = {v!r}: expected positive numbers")


def load_materials(path=None):
    """The materials table as a dict: 'charging', 'wall', 'materials' (name -> properties),
    'samples' ({diameter in m: {volume in mm^3: particles}}).  Checked: every key known, numbers
    positive; a MaterialsError names the file, the table and the key."""
    path = Path(path) if path else MATERIALS_FILE
    with open(path, "rb") as f:
        t = tomllib.load(f)
    unknown = set(t) - {"charging", "wall", "materials", "samples"}
    if unknown:
        raise MaterialsError(f"{path}: unknown table(s) {', '.join(sorted(unknown))}")
    _check(t["charging"], _CHARGING_KEYS, "charging", path)
    _check(t["wall"], _WALL_KEYS, "wall", path)
    for name, m in t["materials"].items():
        _check(m, _MATERIAL_KEYS, f"materials.{name}", path)
    s = t["samples"]
    vols = s.pop("volumes_mm3")
    samples = {}
    for key, counts in s.items():
        if not key.startswith("d") or len(counts) != len(vols):
            raise MaterialsError(f"{path}: [samples] {key}: expected dUM = [one count per volume]")
        samples[float(key[1:]) * 1e-6] = dict(zip([float(v) for v in vols], [int(c) for c in counts]))
    t["samples"] = samples
    return t


# --------------------------------------------------------------------------- contact (Eqs. 20-22)


def e_eq(E1, nu1, E2, nu2):
    """E_eq = ((1 - nu1^2)/E1 + (1 - nu2^2)/E2)^-1, Pa."""
    return 1.0 / ((1.0 - nu1 ** 2) / E1 + (1.0 - nu2 ** 2) / E2)


def sphere_mass(diameter, density):
    return density * math.pi * diameter ** 3 / 6.0


def stiffness_pp(E_eq, R_eq, m_eq, v):
    """Eq. 21: K_n^PP = [(16/15)^4 E_eq^4 R_eq^2 m_eq v^2]^(1/5), N/m."""
    return ((16.0 / 15.0) ** 4 * E_eq ** 4 * R_eq ** 2 * m_eq * v ** 2) ** 0.2


def stiffness_pw(E_eq, R, density, v):
    """Eq. 22: K_n^PW = (16/15) R [(5/4) rho pi E_eq^4 v^2]^(1/5), N/m."""
    return 16.0 / 15.0 * R * (1.25 * density * math.pi * E_eq ** 4 * v ** 2) ** 0.2


def linear_area(R_eq, m_eq, K, v):
    """Eq. 20, left: S_m = pi R_eq sqrt(m_eq/K) v, the largest contact area of the linear spring, m^2."""
    return math.pi * R_eq * math.sqrt(m_eq / K) * v


def hertz_area(R_eq, m_eq, E_eq, v):
    """Eq. 20, right: S_m = pi R_eq^2 (15 m_eq v^2 / (16 E_eq R_eq^3))^(2/5), Hertz's largest area, m^2
    (for a wall R_eq = R, m_eq = m: the p-w form pi R^2 (5 pi rho v^2/(4 E_eq))^(2/5))."""
    return math.pi * R_eq ** 2 * (15.0 * m_eq * v ** 2 / (16.0 * E_eq * R_eq ** 3)) ** 0.4


def contact_parameters(mat, wall, diameter, v):
    """Stiffness and contact area of a particle of `mat` (a materials-table entry) of `diameter`
    against an equal particle (pp) and against `wall` (pw) at impact speed v: a dict with
    K_pp, K_pw (N/m), S_pp, S_pw (m^2, Eq. 20 of the linear model with that K, equal to Hertz's)."""
    R = diameter / 2.0
    m = sphere_mass(diameter, mat["density"])
    Epp = e_eq(mat["youngs_modulus"], mat["poisson_ratio"], mat["youngs_modulus"], mat["poisson_ratio"])
    Epw = e_eq(mat["youngs_modulus"], mat["poisson_ratio"], wall["youngs_modulus"], wall["poisson_ratio"])
    Kpp = stiffness_pp(Epp, R / 2.0, m / 2.0, v)
    Kpw = stiffness_pw(Epw, R, mat["density"], v)
    return {"K_pp": Kpp, "K_pw": Kpw, "S_pp": linear_area(R / 2.0, m / 2.0, Kpp, v),
            "S_pw": linear_area(R, m, Kpw, v), "E_pp": Epp, "E_pw": Epw}


def table2(tables=None, diameter=109e-6, v=None):
    """Table 2 of the paper: [(material key, name, S_pp, S_pw, K_pp, K_pw)] in SI units, for every
    material of the table at `diameter` and impact speed v (default: [charging] vref)."""
    t = tables or load_materials()
    v = t["charging"]["vref"] if v is None else v
    rows = []
    for key, mat in t["materials"].items():
        c = contact_parameters(mat, t["wall"], diameter, v)
        rows.append((key, mat["name"], c["S_pp"], c["S_pw"], c["K_pp"], c["K_pw"]))
    return rows


def table2_markdown(rows, diameter, v):
    out = [f"Table 2: {diameter * 1e6:g} um particles at v = {v:g} m/s (Eqs. 20-22)", "",
           "| material | S_m p-p (um^2) | S_m p-w (um^2) | K_n p-p (kN/m) | K_n p-w (kN/m) |",
           "|---|---|---|---|---|"]
    for _, name, spp, spw, kpp, kpw in rows:
        out.append(f"| {name} | {spp * 1e12:.1f} | {spw * 1e12:.1f} | {kpp / 1e3:.1f} | {kpw / 1e3:.1f} |")
    return "\n".join(out)


# --------------------------------------------------------------------------- charging (Eqs. 24, 28)


def charging_coefficient(mat, wall, charging, v=None):
    """Eq. 28: k = (1/n_c) (4 E_eq/(5 rho pi))^0.4 v^-0.8 4 eps0/(xi z_s), C m^-2 V^-1."""
    v = charging["vref"] if v is None else v
    Epw = e_eq(mat["youngs_modulus"], mat["poisson_ratio"], wall["youngs_modulus"], wall["poisson_ratio"])
    return (1.0 / charging["nc"]) * (4.0 * Epw / (5.0 * mat["density"] * math.pi)) ** 0.4 * v ** -0.8 * \
        4.0 * EPS0 / (charging["xi"] * charging["zs"])


def equilibrium_charge(mat, wall, charging, diameter):
    """Eq. 24: q_eq = -4 pi eps0 R^2 (phi_i - phi_s)/(e xi z_s), C (phi in eV, so phi/e in V)."""
    R = diameter / 2.0
    return -4.0 * math.pi * EPS0 * R ** 2 * (mat["work_function"] - wall["work_function"]) / \
        (charging["xi"] * charging["zs"])


def sample_particles(tables, diameter, volume_mm3):
    """Particles of a sample of Table 3 (diameter in m, bulk volume in mm^3)."""
    for d, counts in tables["samples"].items():
        if abs(d - diameter) < 1e-9:
            if float(volume_mm3) not in counts:
                raise MaterialsError(f"no sample of {volume_mm3} mm^3 in Table 3 (volumes: "
                                     f"{', '.join(f'{v:g}' for v in counts)})")
            return counts[float(volume_mm3)]
    raise MaterialsError(f"no sample of diameter {diameter * 1e6:g} um in Table 3 (diameters: "
                         f"{', '.join(f'{d * 1e6:g}' for d in tables['samples'])} um)")
