"""The scene file of a coupled run: one TOML file that holds every fact of the run once.

    scene = load("inputs/duct/scene.toml", sets=["alpha=300", "run.end_time=6e-3"])
    scene["coupling"]["interval"]         # 1.5e-05
    liggghts_vars(scene)                  # [("alpha", "300"), ("dem_dt", "5e-08"), ...]

Every section and key is declared in SCHEMA below (type, default, meaning, units); a key that
is not declared, a value of the wrong type or out of range, or a missing required key is an
error (SceneError) that names the file, the key and the value.  `[dem.vars]` holds the free
variables of the DEM input script; everything else has a fixed meaning and is read by
run-coupled (the OpenFOAM dictionaries: tribocoupler.foamcase), the coupler daemon
(daemon_args), the DEM script (liggghts_vars: every value as a LIGGGHTS variable named
SECTION_KEY) and the preflight (tribocoupler.preflight).  docs/scene-file.md lists the keys.
"""
import math
import tomllib
from pathlib import Path

from . import drag as draglaws
from .grid import SAMPLE_SETS, VOIDFRACTION_MODELS

INPUTS = Path(__file__).resolve().parents[2] / "inputs"   # the scenes' shared DEM include files


class SceneError(Exception):
    pass


class K:
    """A declared key: kind (float, int, bool, str, path, float3, int3, choice), default
    (REQUIRED: must be given), a check on the value and its wording, the doc text."""

    def __init__(self, kind, default, doc, check=None, want=None, choices=None):
        self.kind, self.default, self.doc = kind, default, doc
        self.check, self.want, self.choices = check, want, choices


REQUIRED = object()
POS = (lambda v: v > 0, "a positive number")
NONNEG = (lambda v: v >= 0, "zero or a positive number")
POSINT = (lambda v: v >= 1, "a positive integer")


def k(kind, default, doc, rule=None, choices=None):
    c, w = rule if rule else (None, None)
    return K(kind, default, doc, c, w, choices)


FACES = ("xmin", "xmax", "ymin", "ymax", "zmin", "zmax")
PATCH_TYPES = ("patch", "wall", "symmetryPlane", "empty", "cyclic")
OPPOSITE = {"xmin": "xmax", "ymin": "ymax", "zmin": "zmax"}

SCHEMA = {
    "scene": {
        "name": k("str", REQUIRED, "name of the scene"),
        "description": k("str", "", "one line about it"),
    },
    "run": {
        "end_time": k("float", REQUIRED, "simulated time, s (rounded to whole coupling intervals)", POS),
        "max_wall_time": k("float", 0.0, "stop everything after this many s of wall time (0: no limit)", NONNEG),
        "restart_interval": k("float", 0.0, "simulated time between restart points, s: DEM restart files "
                              "(the DEM script's `restart`, variable run_restart_steps) and gas time "
                              "directories at the same times (0: none)", NONNEG),
    },
    "dem": {
        "input": k("path", REQUIRED, "the LIGGGHTS input script, relative to the scene file"),
        "ranks": k("int", 1, "MPI ranks of liggghts-tribo", POSINT),
        "dt": k("float", REQUIRED, "DEM time step, s", POS),
        "vars": k("table", {}, "free variables of the input script, passed as -var NAME VALUE"),
    },
    "cfd": {
        "case": k("path", "", "the OpenFOAM case template (0/, system/fvSchemes, fvSolution), relative "
                  "to the scene file; empty: no CFD (analytic gas)"),
        "ranks": k("int", 1, "MPI ranks of the gas solver", POSINT),
        "dt": k("float", 0.0, "CFD time step, s (0: no CFD)", NONNEG),
        "write_interval": k("float", 0.0, "time between written gas time directories, s (0: none)", NONNEG),
        "ddt_voidfraction": k("bool", True, "d(eps)/dt in the gas continuity equation"),
        "viscous_stress": k("choice", "full", "full or laplacian (docs/triboGasFoam.md)",
                            choices=("full", "laplacian")),
        "inlet_profile": k("choice", "none", "an inlet velocity profile written on patch inlet "
                           "(duct: Table I of the duct paper, with flow.u_mean)", choices=("none", "duct")),
        "timeout": k("float", 30.0, "the solver's deadline for each coupler answer, s", POS),
        "mean_flux_direction": k("float3", [0.0, 0.0, 0.0], "triboGasFoam meanFlux: the direction along "
                                 "which a uniform driving pressure gradient keeps the domain's mean "
                                 "superficial gas velocity at cfd.mean_flux (periodic boxes; the "
                                 "particles feel its buoyancy; zero: off)"),
        "mean_flux": k("float", 0.0, "meanFlux: the target mean superficial gas velocity <eps U> along "
                       "cfd.mean_flux_direction, m/s"),
        "mesh": k("choice", "blockMesh", "blockMesh: the uniform box of [mesh]; case: the template case's own "
                  "constant/polyMesh (any OpenFOAM mesh, e.g. snappyHexMesh; no [mesh] section; needs "
                  "coupling.locate = 'mesh')", choices=("blockMesh", "case")),
        "solver": k("choice", "triboGasFoam", "the gas solver: triboGasFoam (incompressible) or triboRhoGasFoam "
                    "(compressible: the template has constant/thermophysicalProperties and 0/T; the drag takes "
                    "the local density with coupling.locate = 'mesh')", choices=("triboGasFoam", "triboRhoGasFoam")),
        "replay": k("path", "", "one-way from a stored gas history: the case directory of a gas-only run "
                    "(`run-coupled.py SCENE --gas-only`) whose time directories (U, p, rho) the solver replays, "
                    "linear in time between them, instead of solving; relative to the scene file; needs "
                    "effects.coupling = 'one-way' and cfd.solver = 'triboRhoGasFoam' (docs/replay.md; "
                    "empty: the gas is solved)"),
    },
    "mesh": {
        "lo": k("float3", REQUIRED, "lower corner of the gas domain (and of the coupler's grid), m"),
        "hi": k("float3", REQUIRED, "upper corner, m"),
        "cells": k("int3", REQUIRED, "cells along x, y, z (uniform)"),
        "patches": k("patches", {}, "NAME = {type = patch|wall|symmetryPlane|empty|cyclic, faces = [xmin, ...]}; "
                     "cyclic: two opposite faces, written as the OpenFOAM patches NAME_xmin and NAME_xmax "
                     "(periodic)"),
    },
    "gas": {
        "density": k("float", REQUIRED, "gas density, kg/m^3", POS),
        "viscosity": k("float", REQUIRED, "dynamic viscosity, Pa s", POS),
        "velocity": k("float3", [0.0, 0.0, 0.0], "analytic gas: uniform velocity, m/s"),
        "pressure_gradient": k("float3", [0.0, 0.0, 0.0], "analytic gas: uniform dynamic grad p, Pa/m"),
    },
    "gravity": {
        "vector": k("float3", [0.0, 0.0, 0.0], "gravitational acceleration, m/s^2"),
    },
    "effects": {
        "coupling": k("choice", "two-way", "two-way, one-way (the gas ignores the particles) or "
                      "analytic (uniform gas from [gas], no CFD)", choices=("two-way", "one-way", "analytic")),
        "charging": k("choice", "none", "charging model of the DEM script", choices=("none", "area", "condenser")),
        "electrostatics": k("choice", "none", "electrostatics of the DEM script",
                            choices=("none", "plates", "coulomb")),
    },
    "coupling": {
        "interval": k("float", REQUIRED, "coupling interval, s (a whole number of DEM and CFD steps)", POS),
        "drag": k("choice", "gidaspow", "drag law", choices=tuple(draglaws.LAWS)),
        "dmean": k("float", 0.0, "drag bvk-poly: the Sauter mean diameter of the mixture, m", NONNEG),
        "model": k("choice", "A", "volume-averaged equations: A or B", choices=("A", "B")),
        "voidfraction": k("choice", "centre", "particle volume to cells", choices=tuple(VOIDFRACTION_MODELS)),
        "eps_min": k("float", 0.2, "smallest void fraction of a cell", (lambda v: 0 < v < 1, "a number in (0, 1)")),
        "force": k("choice", "implicit", "drag integration on the DEM side", choices=("implicit", "explicit")),
        "transport": k("choice", "ipc", "ipc (Unix socket) or tcp (loopback, with a token)", choices=("ipc", "tcp")),
        "timeout": k("float", 30.0, "deadline for each exchange's messages and for the coupler's start, s", POS),
        "strict_locate": k("bool", False, "abort when a particle is outside the grid"),
        "progress": k("float", 10.0, "seconds between progress lines", POS),
        "data_path": k("choice", "auto", "auto: direct with a CFD gas, daemon for the analytic gas; daemon: "
                       "every particle through the coupler process; direct: DEM and CFD ranks exchange point "
                       "to point (docs/tribocoupler.md)", choices=("auto", "daemon", "direct")),
        "overlap": k("bool", False, "direct path: the DEM uses the gas of the previous exchange and the CFD "
                     "interval runs while the DEM runs the next (explicit, one interval of lag; "
                     "docs/tribocoupler.md)"),
        "locate": k("choice", "grid", "grid: particles located in the uniform grid of [mesh]; mesh: the CFD ranks "
                    "locate them in their own cells, any mesh (needs data_path = 'direct'; "
                    "docs/coupling-mesh.md)", choices=("grid", "mesh")),
        "samples": k("int", 14, "locate = 'mesh': points per particle that spread its volume and sources over "
                     "the cells they fall in: 1 (the centre's cell), 14, 64 or 256 (docs/coupling-mesh.md)",
                     (lambda v: v in SAMPLE_SETS, "1, 14, 64 or 256")),
        "near_wall": k("float", 0.0, "locate = 'mesh': a particle in no cell within this fraction of the wall "
                       "cell's size of a wall face takes that cell's gas (0: off; docs/coupling-mesh.md)", NONNEG),
    },
    "particles": {
        "diameter": k("float", REQUIRED, "largest particle diameter, m", POS),
        "density": k("float", REQUIRED, "particle density, kg/m^3", POS),
        "youngs_modulus": k("float", REQUIRED, "Pa", POS),
        "poisson_ratio": k("float", REQUIRED, "1", (lambda v: -1 < v < 0.5, "a number in (-1, 0.5)")),
        "restitution": k("float", REQUIRED, "particle-particle restitution", (lambda v: 0 < v <= 1, "a number in (0, 1]")),
        "friction": k("float", 0.5, "particle-particle friction", NONNEG),
        "contact": k("choice", "hertz", "normal contact model: hertz (from the moduli) or hooke (the linear "
                     "spring `stiffness`, its damping from the restitution coefficients; inputs/contacts.in)",
                     choices=("hertz", "hooke")),
        "stiffness": k("float", 0.0, "hooke: spring constant, N/m", NONNEG),
    },
    "walls": {
        "youngs_modulus": k("float", REQUIRED, "Pa", POS),
        "poisson_ratio": k("float", REQUIRED, "1", (lambda v: -1 < v < 0.5, "a number in (-1, 0.5)")),
        "restitution": k("float", REQUIRED, "particle-wall restitution", (lambda v: 0 < v <= 1, "a number in (0, 1]")),
        "friction": k("float", 0.5, "particle-wall friction", NONNEG),
    },
    "charging": {
        "alpha": k("float", 1.0, "area model: charging efficiency", POS),
        "sigma_sat": k("float", 0.0, "area model: saturation charge density, C/m^2", NONNEG),
        "nc": k("float", 0.0, "condenser model: impacts to equilibrium n_c (0: derived from k)", NONNEG),
        "q_max": k("float", 0.0, "largest expected charge magnitude, C (0: from sigma_sat)", NONNEG),
    },
    "electrostatics": {
        "every": k("int", 1, "DEM steps between electrostatic updates", POSINT),
        "cutoff": k("float", 0.0, "cutoff of the pair forces, m", NONNEG),
        "mirror": k("bool", True, "plates, method paper: near the upper plate evaluate the mirror image of "
                    "the pair (false: the truncated image sum exactly as printed, the duct paper's literal "
                    "numerics, up to a few hundred per cent error there)"),
        "cutoff_distance": k("choice", "inplane", "plates, method paper: the distance z_ff and z_c apply to: "
                             "inplane (parallel to the plates) or axial (along flow.axis, the duct paper's "
                             "reading)", choices=("inplane", "axial")),
        "method": k("choice", "paper", "plates: paper (the duct paper's truncated image sum: `nim` image pairs, "
                    "the far-field form beyond `zff`, nothing beyond `cutoff`) or converged (a relative force "
                    "tolerance `tol`, its cutoff chosen from it; docs/fix_electro_plates.md)",
                    choices=("paper", "converged")),
        "nim": k("int", 2, "plates, method paper: image pairs N_im", POSINT),
        "zff": k("float", 1.5, "plates, method paper: the far-field form beyond zff x the plate gap", POS),
        "tol": k("float", 1e-6, "plates, method converged: relative force tolerance (1e-13 .. 0.1)",
                 (lambda v: 1e-13 <= v <= 0.1, "a number in [1e-13, 0.1]")),
        "cutoff_rms": k("float", 0.0, "plates, method converged: 0 (the cutoff from tol) or E: the cutoff measured on "
                        "the charged particles for an RMS error E of their total force (tol <= E <= 0.5; "
                        "docs/fix_electro_plates.md)", (lambda v: v == 0 or 0 < v <= 0.5, "0 or a number in (0, 0.5]")),
        "refresh": k("choice", "none", "charge: also update at a step where a particle's charge changed since "
                     "the last update (wall charging), not only every `every` steps; incremental: the same by updating "
                     "only the changed charges' terms (plates, and coulomb; docs/fix_electro_plates.md); none: every "
                     "`every` steps (docs/duct-scene.md: its error and cost)", choices=("none", "charge", "incremental")),
    },
    "flow": {
        "u_mean": k("float", 0.0, "mean gas speed, m/s", NONNEG),
        "u_max": k("float", REQUIRED, "largest gas speed, m/s", POS),
        "impact_speed": k("float", 0.0, "largest expected impact speed, m/s (0: u_max)", NONNEG),
        "length": k("float", REQUIRED, "length scale of the flow (duct width, bed size), m", POS),
        "axis": k("choice", "none", "main direction of the gas flow (the CFD Courant number along it; "
                  "none: along the smallest cell width)", choices=("none", "x", "y", "z")),
        "solids_fraction": k("float", 0.0, "expected mean solids volume fraction (0: from mass_rate)",
                             (lambda v: 0 <= v < 1, "a number in [0, 1)")),
        "mass_rate": k("float", 0.0, "mass flow rate of powder through `area`, kg/s (0: none)", NONNEG),
        "area": k("float", 0.0, "cross-section of the flow, m^2 (with mass_rate and u_mean)", NONNEG),
        "slip": k("float", 0.0, "expected gas-particle slip speed, m/s (0: the terminal speed)", NONNEG),
    },
}


# ------------------------------------------------------------------ values
def _typed(key, spec, v):
    """The value v checked against spec; SceneError naming key and value otherwise."""
    def bad(want):
        raise SceneError(f"key '{key}': expected {want}, got {v!r}")
    kind = spec.kind
    if kind == "float":
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            bad("a number")
        v = float(v)
    elif kind == "int":
        if isinstance(v, bool) or not isinstance(v, int):
            bad("an integer")
    elif kind == "bool":
        if not isinstance(v, bool):
            bad("true or false")
    elif kind in ("str", "path"):
        if not isinstance(v, str):
            bad("a string")
    elif kind == "choice":
        if v not in spec.choices:
            bad("one of " + ", ".join(spec.choices))
    elif kind in ("float3", "int3"):
        ok = isinstance(v, list) and len(v) == 3 and all(
            not isinstance(x, bool) and isinstance(x, int if kind == "int3" else (int, float)) for x in v)
        if not ok or not all(math.isfinite(x) for x in v):
            bad("three integers" if kind == "int3" else "three numbers, [x, y, z]")
        v = [int(x) for x in v] if kind == "int3" else [float(x) for x in v]
        if kind == "int3" and min(v) < 1:
            bad("three positive integers")
    elif kind == "table":
        if not isinstance(v, dict):
            bad("a table of NAME = VALUE")
        for name, x in v.items():
            if isinstance(x, (dict, list)) or not name.replace("_", "").isalnum():
                raise SceneError(f"key '{key}.{name}': a DEM variable is a word = a number, string or "
                                 f"boolean, got {x!r}")
    elif kind == "patches":
        if not isinstance(v, dict):
            bad("a table of patches")
        for name, p in v.items():
            if not isinstance(p, dict) or set(p) - {"type", "faces"} or "faces" not in p:
                raise SceneError(f"key '{key}.{name}': expected {{type = ..., faces = [...]}}, got {p!r}")
            if p.get("type", "patch") not in PATCH_TYPES:
                raise SceneError(f"key '{key}.{name}.type': expected one of {', '.join(PATCH_TYPES)}, "
                                 f"got {p.get('type')!r}")
            if not isinstance(p["faces"], list) or not all(f in FACES for f in p["faces"]):
                raise SceneError(f"key '{key}.{name}.faces': expected faces of {', '.join(FACES)}, "
                                 f"got {p['faces']!r}")
            if p.get("type") == "cyclic" and (len(p["faces"]) != 2 or set(p["faces"]) not in ({a, b} for a, b in OPPOSITE.items())):
                raise SceneError(f"key '{key}.{name}.faces': a cyclic patch is two opposite faces "
                                 f"(xmin and xmax, ...), got {p['faces']!r}")
    if spec.check is not None and not spec.check(v):
        bad(spec.want)
    return v


def _parse_value(text):
    """A --set value: a TOML value (number, boolean, string, [list]); a bare word is a string."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def apply_set(raw, item):
    """Applies one override 'KEY=VALUE' to the raw scene (KEY: section.key, or a name of
    [dem.vars])."""
    if "=" not in item:
        raise SceneError(f"--set '{item}': expected KEY=VALUE")
    key, text = (s.strip() for s in item.split("=", 1))
    value = _parse_value(text)
    parts = key.split(".")
    if len(parts) == 1:
        # a bare name: a variable of [dem.vars], else the one key of that name in the schema
        dvars = raw.setdefault("dem", {}).setdefault("vars", {})
        if key in dvars:
            dvars[key] = value
            return
        owners = [sec for sec, keys in SCHEMA.items() if key in keys and SCHEMA[sec][key].kind != "table"]
        if len(owners) != 1:
            known = ", ".join(sorted(dvars)) or "none"
            why = (f"'{key}' is a key of " + " and ".join(f"[{o}]" for o in owners) + ": say SECTION.KEY"
                   if owners else f"no DEM variable or key '{key}' (DEM variables: {known})")
            raise SceneError(f"--set {item}: {why}")
        parts = [owners[0], key]
    if parts[0] == "dem" and len(parts) == 3 and parts[1] == "vars":
        dvars = raw.setdefault("dem", {}).setdefault("vars", {})
        if parts[2] not in dvars:
            raise SceneError(f"--set {item}: no DEM variable '{parts[2]}' in [dem.vars]")
        dvars[parts[2]] = value
        return
    index = None
    if len(parts) == 2 and parts[1].endswith("]") and "[" in parts[1]:
        # one component of a vector: SECTION.KEY[i]=VALUE
        name, _, idx = parts[1][:-1].partition("[")
        if not idx.isdigit() or int(idx) > 2:
            raise SceneError(f"--set {item}: the index of '{key}' must be 0, 1 or 2")
        parts[1], index = name, int(idx)
    if len(parts) != 2 or parts[0] not in SCHEMA or parts[1] not in SCHEMA[parts[0]]:
        raise SceneError(f"--set {item}: unknown key '{key}'")
    if index is None:
        raw.setdefault(parts[0], {})[parts[1]] = value
        return
    spec = SCHEMA[parts[0]][parts[1]]
    if spec.kind not in ("float3", "int3"):
        raise SceneError(f"--set {item}: '{parts[0]}.{parts[1]}' is not a vector")
    vec = raw.setdefault(parts[0], {}).get(parts[1], spec.default)
    if not isinstance(vec, list) or len(vec) != 3:
        raise SceneError(f"--set {item}: '{parts[0]}.{parts[1]}' has no value to change a component of")
    vec = list(vec)
    vec[index] = value
    raw[parts[0]][parts[1]] = vec


class Scene(dict):
    """The checked scene: section -> key -> value, every declared key present; .path, .dir."""
    path = None
    dir = None

    def resolve(self, p):
        """A path of the scene file, absolute."""
        return (self.dir / p).resolve() if p else None


def load(path, sets=()):
    path = Path(path)
    try:
        raw = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise SceneError(f"scene file {path} does not exist") from None
    except tomllib.TOMLDecodeError as e:
        raise SceneError(f"scene {path}: not valid TOML: {e}") from None
    try:
        for item in sets:
            apply_set(raw, item)
        s = check(raw)
    except SceneError as e:
        raise SceneError(f"scene {path}: {e}") from None
    s.path = path.resolve()
    s.dir = s.path.parent
    for key in ("dem.input", "cfd.case", "cfd.replay"):
        sec, name = key.split(".")
        p = s.resolve(s[sec][name])
        if p is not None and not p.exists():
            raise SceneError(f"scene {path}: key '{key}': {p} does not exist")
    if s["cfd"]["replay"]:
        from .foamcase import replay_check
        why = replay_check(s.resolve(s["cfd"]["replay"]), s["run"]["end_time"], s["cfd"]["ranks"])
        if why:
            raise SceneError(f"scene {path}: key 'cfd.replay' = '{s['cfd']['replay']}': {why}")
    return s


def check(raw):
    s = Scene()
    for sec, val in raw.items():
        if sec not in SCHEMA:
            raise SceneError(f"unknown section [{sec}] (known: {', '.join(SCHEMA)})")
        if not isinstance(val, dict):
            raise SceneError(f"[{sec}] must be a table, got {val!r}")
        for key in val:
            if key not in SCHEMA[sec]:
                raise SceneError(f"unknown key '{sec}.{key}' (known in [{sec}]: {', '.join(SCHEMA[sec])})")
    for sec, keys in SCHEMA.items():
        given = raw.get(sec, {})
        out = {}
        for key, spec in keys.items():
            if key in given:
                out[key] = _typed(f"{sec}.{key}", spec, given[key])
            elif spec.default is REQUIRED:
                # sections a scene does not use may be left out whole
                if sec in raw or sec in ("scene", "run", "dem", "coupling", "flow"):
                    raise SceneError(f"missing key '{sec}.{key}' ({spec.doc})")
                out[key] = None
            else:
                out[key] = spec.default
        s[sec] = out
    _check_relations(s, raw)
    return s


def whole(T, dt):
    """T / dt as an integer if T is a whole multiple of dt, else None."""
    q = T / dt
    n = round(q)
    return n if n >= 1 and abs(q - n) <= 1e-6 * q else None


def _check_relations(s, raw):
    c, dem, cfd, eff = s["coupling"], s["dem"], s["cfd"], s["effects"]
    gas_needed = eff["coupling"] != "analytic"
    if cfd["mesh"] == "case":
        if "mesh" in raw:
            raise SceneError("cfd.mesh = 'case' takes the template case's constant/polyMesh: leave out [mesh]")
        if c["locate"] != "mesh":
            raise SceneError("cfd.mesh = 'case' needs coupling.locate = 'mesh' (the grid locator knows only "
                             "the uniform grid of [mesh])")
    if cfd["replay"] and (eff["coupling"] != "one-way" or cfd["solver"] != "triboRhoGasFoam"):
        raise SceneError(f"cfd.replay = '{cfd['replay']}' replays a stored gas one-way: it needs "
                         f"effects.coupling = 'one-way' (got '{eff['coupling']}') and cfd.solver = "
                         f"'triboRhoGasFoam' (got '{cfd['solver']}')")
    if c["locate"] == "mesh" and c["data_path"] != "direct":
        raise SceneError("coupling.locate = 'mesh' needs coupling.data_path = 'direct'")
    if gas_needed:
        for sec in (("gas",) if cfd["mesh"] == "case" else ("mesh", "gas")):
            if sec not in raw:
                raise SceneError(f"effects.coupling = '{eff['coupling']}' needs a [{sec}] section")
        if not cfd["case"] or cfd["dt"] <= 0:
            raise SceneError(f"effects.coupling = '{eff['coupling']}' needs cfd.case and cfd.dt > 0")
    elif "gas" not in raw:
        raise SceneError("effects.coupling = 'analytic' needs a [gas] section")
    if c["overlap"] and (c["data_path"] == "daemon" or not gas_needed):
        raise SceneError("coupling.overlap = true needs the direct data path and a CFD gas "
                         f"(got data_path '{c['data_path']}', effects.coupling '{eff['coupling']}')")
    if whole(c["interval"], dem["dt"]) is None:
        raise SceneError(f"coupling.interval {c['interval']:g} s is not a whole number of DEM steps "
                         f"dem.dt {dem['dt']:g} s (ratio {c['interval'] / dem['dt']:.6g})")
    if gas_needed and whole(c["interval"], cfd["dt"]) is None:
        raise SceneError(f"coupling.interval {c['interval']:g} s is not a whole number of CFD steps "
                         f"cfd.dt {cfd['dt']:g} s (ratio {c['interval'] / cfd['dt']:.6g})")
    for key, T in (("cfd.write_interval", cfd["write_interval"]), ("run.restart_interval", s["run"]["restart_interval"])):
        if T > 0 and whole(T, c["interval"]) is None:
            raise SceneError(f"{key} {T:g} s is not a whole number of coupling intervals {c['interval']:g} s")
    wi, ri = cfd["write_interval"], s["run"]["restart_interval"]
    if wi > 0 and ri > 0 and whole(ri, wi) is None:
        raise SceneError(f"run.restart_interval {ri:g} s is not a whole number of cfd.write_interval {wi:g} s "
                         "(the gas must be written at every restart point)")
    f = s["flow"]
    if f["mass_rate"] > 0:
        if f["area"] <= 0 or f["u_mean"] <= 0:
            raise SceneError("flow.mass_rate needs flow.area > 0 and flow.u_mean > 0 (for the solids fraction)")
        if f["solids_fraction"] == 0:
            f["solids_fraction"] = f["mass_rate"] / (s["particles"]["density"] * f["u_mean"] * f["area"])
    # the run ends at a whole number of coupling intervals
    s["run"]["end_time"] = max(1, round(s["run"]["end_time"] / c["interval"])) * c["interval"]
    m = s["mesh"]
    if m["lo"] is not None:
        if any(h <= l for l, h in zip(m["lo"], m["hi"])):
            raise SceneError(f"mesh.hi {m['hi']} must exceed mesh.lo {m['lo']} on every axis")
        seen = {}
        for name, p in m["patches"].items():
            for f in p["faces"]:
                if f in seen:
                    raise SceneError(f"mesh.patches: face {f} is in both '{seen[f]}' and '{name}'")
                seen[f] = name
        if m["patches"] and len(seen) != 6:
            raise SceneError("mesh.patches: faces " + ", ".join(f for f in FACES if f not in seen)
                             + " belong to no patch")
        md = cfd["mean_flux_direction"]
        for ax, comp in zip("xyz", md):
            f = ax + "min"
            if comp != 0 and (f not in seen or m["patches"][seen[f]].get("type") != "cyclic"):
                raise SceneError(f"cfd.mean_flux_direction {md} has a {ax} component: faces {ax}min and "
                                 f"{ax}max must be a cyclic patch of mesh.patches")
    if eff["charging"] == "area" and s["charging"]["sigma_sat"] <= 0:
        raise SceneError("effects.charging = 'area' needs charging.sigma_sat > 0")
    if eff["electrostatics"] != "none" and s["electrostatics"]["cutoff"] <= 0:
        raise SceneError(f"effects.electrostatics = '{eff['electrostatics']}' needs electrostatics.cutoff > 0")
    if s["electrostatics"]["cutoff_distance"] == "axial" and s["flow"]["axis"] == "none":
        raise SceneError("electrostatics.cutoff_distance = 'axial' needs flow.axis (x, y or z)")
    es = s["electrostatics"]
    if es["cutoff_rms"] > 0 and es["cutoff_rms"] < es["tol"]:
        raise SceneError(f"electrostatics.cutoff_rms = {es['cutoff_rms']!r} must be at least electrostatics.tol "
                         f"= {es['tol']!r}")
    if es["method"] == "converged" and (not es["mirror"] or es["cutoff_distance"] != "inplane"):
        raise SceneError("electrostatics.mirror = false and cutoff_distance = 'axial' are options of "
                         "electrostatics.method = 'paper' (got method 'converged')")
    if c["drag"] == "bvk-poly" and c["dmean"] <= 0:
        raise SceneError("coupling.drag = 'bvk-poly' needs coupling.dmean > 0 (the Sauter mean diameter, m)")
    p = s["particles"]
    if p["diameter"] is not None and p["contact"] == "hooke" and p["stiffness"] <= 0:
        raise SceneError("particles.contact = 'hooke' needs particles.stiffness > 0")


# ------------------------------------------------------------------ readers
def _fmt(v):
    if isinstance(v, bool):
        return "1" if v else "0"
    if isinstance(v, float):
        return repr(v)
    return str(v)


def liggghts_vars(s):
    """(name, value) of every variable the DEM script gets: [dem.vars] by their own names,
    every other value as SECTION_KEY (vectors as SECTION_KEY_X/Y/Z), and derived ones:
    gravity_mag and gravity_ux/uy/uz (unit vector; for `fix gravity`), coupling_nsteps (DEM
    steps per interval), run_nsteps (DEM steps of the run), inputs_dir (the project's inputs/, whose
    contacts.in every scene's DEM script includes)."""
    out = [(n, _fmt(v)) for n, v in s["dem"]["vars"].items()]
    for sec, keys in s.items():
        if sec == "scene":
            continue
        for key, v in keys.items():
            spec = SCHEMA[sec][key]
            if spec.kind in ("table", "patches", "path") or v is None:
                continue
            if spec.kind in ("float3", "int3"):
                out += [(f"{sec}_{key}_{ax}", _fmt(x)) for ax, x in zip("xyz", v)]
            else:
                out.append((f"{sec}_{key}", _fmt(v)))
    g = s["gravity"]["vector"]
    gm = math.sqrt(sum(x * x for x in g))
    out.append(("gravity_mag", _fmt(gm)))
    out += [(f"gravity_u{ax}", _fmt(x / gm if gm > 0 else (1.0 if ax == "x" else 0.0))) for ax, x in zip("xyz", g)]
    out.append(("coupling_nsteps", str(whole(s["coupling"]["interval"], s["dem"]["dt"]))))
    out.append(("run_restart_steps", str(round(s["run"]["restart_interval"] / s["dem"]["dt"]))))
    out.append(("run_nsteps", str(round(s["run"]["end_time"] / s["dem"]["dt"]))))
    out.append(("inputs_dir", str(INPUTS)))   # inputs/contacts.in: the scene's contacts, one place
    return out


def daemon_args(s):
    """The coupler daemon's options (the names of its command line) from the scene."""
    c, g, m = s["coupling"], s["gas"], s["mesh"]
    analytic = s["effects"]["coupling"] == "analytic"
    lo, hi, n = (m["lo"], m["hi"], m["cells"]) if m["lo"] is not None else ([-1.0] * 3, [1.0] * 3, [1, 1, 1])
    return dict(mode=s["effects"]["coupling"], dem_ranks=s["dem"]["ranks"],
                cfd_ranks=0 if analytic else s["cfd"]["ranks"], interval=c["interval"],
                intervals=int(round(s["run"]["end_time"] / c["interval"])),
                grid=[*lo, *hi, *n], drag=c["drag"], dmean=c["dmean"], model=c["model"], voidfraction=c["voidfraction"],
                rho_g=g["density"], mu_g=g["viscosity"], gravity=s["gravity"]["vector"],
                gas_u=g["velocity"], gas_gradp=g["pressure_gradient"], eps_min=c["eps_min"],
                strict_locate=c["strict_locate"], timeout=c["timeout"], progress=c["progress"],
                data_path="daemon" if analytic else "direct" if c["data_path"] == "auto" else c["data_path"],
                overlap=c["overlap"] and not analytic, locate=c["locate"],
                samples=c["samples"], near_wall=c["near_wall"])


def describe():
    """The declared keys as Markdown tables (docs/scene-file.md is checked against it)."""
    lines = []
    for sec, keys in SCHEMA.items():
        lines += [f"#### [{sec}]", "", "| key | type | default | meaning |", "|---|---|---|---|"]
        for key, spec in keys.items():
            d = "required" if spec.default is REQUIRED else f"`{spec.default}`"
            kind = spec.kind + (" (" + ", ".join(spec.choices) + ")" if spec.choices else "")
            lines.append(f"| `{key}` | {kind} | {d} | {spec.doc} |")
        lines.append("")
    return "\n".join(lines)
