#!/usr/bin/env python3
"""The disperser scene (docs/disperser-scene.md): deposition in the sample well, the pulse,
charging, electrostatics on the STL walls, outputs.

    inputs/disperser/scene.py run OUT [--sets NAME ...] [--set NAME=VALUE ...]   # STL set, inputs, liggghts-tribo
    inputs/disperser/scene.py study OUT [--sets ...] [--set ...] [--jobs 2]    # the reduced study + figures
    inputs/disperser/scene.py study OUT --gas held [--hold 2e-3] ...  # the same on the device's gas, held
    inputs/disperser/scene.py figures OUT [OUT2 ...] -o FIGDIR   # the paper's figures and tables
    inputs/disperser/scene.py params [--sets ...] [--set ...]    # the run's parameters (JSON)

The materials are those of inputs/disperser/materials.toml (read through tribopost.disperser),
the geometry that of disperser_geometry.Params (its --set names are given as geom.NAME).

The gas: gas_model = "coupled" is the paper's compressible pulse, triboRhoGasFoam on the
snappyHexMesh mesh of the STL set, coupled two-way (Syamlal-O'Brien drag and the pressure-gradient
force): the deposition runs alone (DEM only), then cfd-coupler/run-coupled.py runs the pulse from
the scene file OUT/scene.toml that `scene_file()` writes (the gas case of disperser_gascase).
gas_model = "replay" runs the same pulse one-way against a stored gas (gas_store: the case that
`scene.py gas-store` wrote with the coupled pulse's gas alone; docs/replay.md): one gas solve for
many cases.  gas_model = "standin" is an analytic velocity field (fix drag/disperser, `standin_field()` below)
acting through the Syamlal-O'Brien drag, NOT the paper's compressible pulse; "none" runs the
particles without gas.
"""
import argparse
import json
import math
import re
import os
import shutil
import subprocess
import sys
import time
from dataclasses import asdict, dataclass, fields
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(ROOT / "postproc"))
sys.path.insert(0, str(ROOT / "cfd-coupler"))

import disperser_gascase as GC  # noqa: E402
import disperser_geometry as G  # noqa: E402
from tribopost import disperser as DP  # noqa: E402
from tribocoupler.argtypes import finite  # noqa: E402

DRIVER = os.environ.get("TRIBO_LIGGGHTS", str(ROOT / "build" / "bin" / "liggghts-tribo"))
RUN_COUPLED = ROOT / "cfd-coupler" / "run-coupled.py"
sys.path.insert(0, str(ROOT / "cfd-coupler"))
from tribocoupler import foamfield as FF  # noqa: E402
from tribocoupler.scene import whole as S_whole  # noqa: E402

# air at 25 C and 1 bar (section 4.1): mu of the paper, rho = p/(R T)
MU_AIR = 1.827e-5
RHO_AIR = G.P_OUTLET / (G.R_AIR * G.T0)


@dataclass
class Scene:
    """The run's parameters (the reduced default); --set NAME=VALUE changes one."""
    material: str = "glass"          # a key of [materials] in materials.toml
    diameter: float = 109e-6         # m, one of the material's diameters
    volume: float = 1.0              # bulk sample volume, mm^3 (Table 3)
    n_particles: int = 0             # 0: Table 3's count for diameter and volume
    spacing: float = 1.3             # lattice spacing of the initial ordered configuration, diameters
    jitter: float = 0.05             # random shift of each lattice site, diameters (0: columns stay stacked)
    seed: int = 4711                 # of the jitter
    dep_time: float = 50e-3          # deposition, s (the paper: 50 ms)
    dt_dep: float = 1e-6             # deposition time step, s
    kscale_dep: float = 1e-4         # deposition springs: this fraction of Table 2's
    pulse_time: float = 20e-3        # the pulse, s (the paper: 20 ms)
    dt: float = 2e-8                 # pulse time step, s (contact 2.2e-7 s with Table 2's springs)
    kscale: float = 1.0              # pulse springs: this fraction of Table 2's (1: the paper's)
    pair: str = "yes"                # particle-particle charging
    electro: int = 1                 # Coulomb + images (Eqs. 17-19)
    electro_every: int = 10          # steps between electrostatic updates
    area: str = "overlap"            # contact area of a collision: overlap (the linear model's) or hertz
    gas_model: str = "standin"       # coupled (the compressible pulse), standin (analytic field, labelled) or none
    cfd_dt: float = 1e-6             # coupled: gas time step, s (replay: the store's; the replay steps at
                                     # the coupling interval, it solves nothing in between)
    interval: float = 1e-5           # coupled: coupling interval, s (whole DEM and gas steps)
    samples: int = 14                # coupled: sample points per particle (docs/coupling-mesh.md)
    near_wall: float = 0.0           # coupled: wall tolerance of the locate, wall cells (0: off; docs/coupling-mesh.md)
    gas_write: float = 1e-3          # coupled: s between written gas fields (a whole number of intervals)
    cfd_ranks: int = 1               # coupled: MPI ranks of the gas solver
    cfd_outer: int = 3               # coupled: the gas's PIMPLE outer correctors per step (1: PISO)
    outlet: str = "blocked"          # coupled: gas flowing back in at the outlet: blocked (at U = 0) or open
                                     # (disperser_gascase.OUTLETS)
    gas_store: str = ""              # replay: the stored gas, the case directory a `gas-store` run wrote
    u_jet: float = 100.0             # stand-in: radial speed over the well edge, m/s
    u_holes: float = 90.0            # stand-in: speed into the nearest hole (design estimate 92), m/s
    u_duct: float = 0.0              # stand-in: speed down the duct, m/s (0: the design's, design_estimates()'
                                     # duct_speed_m_per_s: 7.8 at the default geometry)
    ring: float = 2.0                # stand-in: the holes draw from within this distance of r_holes, mm
    dump_time: float = 1e-4          # s between dumps and event-log flushes of the pulse
    ranks: int = 1                   # the DEM on one rank: two were 9x slower (the mesh wall's communication)
    skin: float = 0.0                # neighbour skin, m (0: two diameters: rebuilds of the mesh
                                     # neighbour lists dominate the cost)
    binsize: float = 5e-4            # neighbour bin size, m (LIGGGHTS' default, half the cutoff, makes
                                     # millions of bins in this box: 6x slower with 17k triangles)
    timeout: float = 3600.0          # s, deadline of liggghts-tribo


GAS_MODELS = ("coupled", "replay", "standin", "none")
COUPLED = ("coupled", "replay")      # the pulse through run-coupled.py (replay: one-way, docs/replay.md)


def parse_sets(items):
    """--set NAME=VALUE: Scene fields and geom.NAME (disperser_geometry.Params)."""
    scene, geom = {}, []
    types = {f.name: f.type for f in fields(Scene)}
    for it in items or []:
        if "=" not in it:
            raise SystemExit(f"scene.py: --set '{it}': expected NAME=VALUE")
        k, v = it.split("=", 1)
        if k.startswith("geom."):
            geom.append(f"{k[5:]}={v}")
            continue
        if k not in types:
            raise SystemExit(f"scene.py: --set {k}: unknown parameter (known: {', '.join(types)}, geom.NAME)")
        t = types[k]
        try:
            val = {"float": float, "int": int, "str": str}[t if isinstance(t, str) else t.__name__](v)
        except ValueError:
            kind = {"float": "a number", "int": "an integer", "str": "a string"}[
                t if isinstance(t, str) else t.__name__]
            raise SystemExit(f"scene.py: --set {k}={v}: expected {kind}")
        if isinstance(val, float) and not math.isfinite(val):
            raise SystemExit(f"scene.py: --set {k}={v}: not finite")
        scene[k] = val
    s = Scene(**scene)
    if s.pair not in ("yes", "no"):
        raise SystemExit(f"scene.py: --set pair={s.pair}: expected yes or no")
    if s.area not in ("overlap", "hertz"):
        raise SystemExit(f"scene.py: --set area={s.area}: expected overlap or hertz")
    if s.outlet not in GC.OUTLETS:
        raise SystemExit(f"scene.py: --set outlet={s.outlet}: expected {' or '.join(GC.OUTLETS)}")
    if s.gas_model not in GAS_MODELS:
        raise SystemExit(f"scene.py: --set gas_model={s.gas_model}: expected {', '.join(GAS_MODELS)}")
    if s.gas_model == "replay" and not s.gas_store:
        raise SystemExit("scene.py: gas_model=replay needs --set gas_store=DIR (the case directory of "
                         "`scene.py gas-store`)")
    for k in ("diameter", "volume", "spacing", "dep_time", "dt_dep", "kscale_dep", "kscale", "dt", "dump_time",
              "cfd_dt", "interval", "gas_write", "cfd_ranks", "cfd_outer"):
        if getattr(s, k) <= 0:
            raise SystemExit(f"scene.py: --set {k}={getattr(s, k)}: must be positive")
    if s.gas_model in COUPLED:
        for k in ("dt", "cfd_dt"):
            if S_whole(s.interval, getattr(s, k)) is None:
                raise SystemExit(f"scene.py: --set interval={s.interval:g}: not a whole number of {k} "
                                 f"= {getattr(s, k):g} s")
        # (a replay writes no gas: its store's times are the gas-store run's, checked by the coupler)
        for k in ("pulse_time", "gas_write") if s.gas_model == "coupled" else ("pulse_time",):
            if S_whole(getattr(s, k), s.interval) is None:
                raise SystemExit(f"scene.py: --set {k}={getattr(s, k):g}: not a whole number of coupling "
                                 f"intervals (interval = {s.interval:g} s)")
    return s, G.params(G.parse_sets(geom)) if geom else G.params()


def lattice(n, d, spacing, p, jitter=0.0, seed=4711):
    """The initial ordered configuration: a cube of n sites (bottom layers first) of spacing
    `spacing` d about the axis (shifted by a quarter spacing in x and y, so that no column
    stands on the axis, where the stand-in's radial flow stagnates), its lowest layer one
    diameter above the well floor (z = 0), m."""
    s = spacing * d
    m = math.ceil(n ** (1 / 3) - 1e-9)
    half = (m - 1) * s / 2
    if math.hypot(half + s, half + s) + d > p.r_well * 1e-3:
        raise SystemExit(f"scene.py: {n} particles at spacing {spacing} d make a cube {2 * half * 1e3:.2f} mm "
                         f"wide, wider than the well (r_well = {p.r_well} mm)")
    pts = []
    for k in range(m):
        for j in range(m):
            for i in range(m):
                if len(pts) < n:
                    pts.append((-half + (i + 0.25) * s, -half + (j + 0.25) * s, d + k * s))
    if jitter > 0:   # a perfect lattice settles into stacked columns (nothing breaks the symmetry)
        import numpy as np
        rng = np.random.default_rng(seed)
        sh = rng.uniform(-jitter * d, jitter * d, (len(pts), 3))
        pts = [tuple(np.add(q, dq)) for q, dq in zip(pts, sh)]
    top = pts[-1][2] + d
    if top > p.top_height(math.hypot(half, half) * 1e3) * 1e-3:
        raise SystemExit(f"scene.py: the lattice reaches z = {top * 1e3:.2f} mm, above the capsule's top")
    return pts


def standin_field(s, p):
    """gas.in of the analytic gas STAND-IN: fix drag/disperser (docs/fix_drag_disperser.md) in this
    geometry: in the capsule radial outward at u_jet min(r/r_well, r_well/r), within `ring` mm
    of the circle of hole axes toward the nearest hole's throat at u_holes, down the holes at
    u_holes, down the duct at u_duct (0: the design's duct speed of this geometry, the mass flow
    of design_estimates() at 1 bar over the duct's section; and inward along the funnel);
    Syamlal-O'Brien drag (Eqs. 8-9) at void fraction 1, air at 25 C and 1 bar.  Not the paper's
    compressible pulse."""
    mm = 1e-3
    u_duct = s.u_duct or G.design_estimates(p)["duct_speed_m_per_s"]
    z_funnel = -(p.t_base + p.l_duct) * mm
    return ("# THE GAS STAND-IN (inputs/disperser/scene.py standin_field): an analytic velocity field,\n"
            "# not the coupled compressible pulse\n"
            f"fix gas all drag/disperser viscosity {MU_AIR!r} density {RHO_AIR!r} law syamlal "
            f"well {p.r_well * mm!r} holes {p.n_holes} {p.r_holes * mm!r} {p.t_base * mm!r} {s.ring * mm!r} "
            f"duct {z_funnel!r} {p.r_duct * mm!r} {p.r_outlet * mm!r} {p.l_funnel * mm!r} "
            f"speeds {s.u_jet!r} {s.u_holes!r} {u_duct!r}\n")


def variables(s, p, t):
    """The -var NAME VALUE pairs of in.disperser."""
    mat, wall, ch = t["materials"][s.material], t["wall"], t["charging"]
    if not any(abs(d - s.diameter) < 1e-9 for d in mat["diameters"]):
        raise SystemExit(f"scene.py: {s.material} has the diameters "
                         f"{', '.join(f'{d * 1e6:g}' for d in mat['diameters'])} um in Table 1, not "
                         f"{s.diameter * 1e6:g} um")
    c = DP.contact_parameters(mat, wall, s.diameter, ch["vref"])
    mm = 1e-3
    skin = s.skin or 2.0 * s.diameter
    px, py, pz = {1: (1, 1, 1), 2: (2, 1, 1), 4: (2, 2, 1)}.get(s.ranks, ("*", "*", "*"))
    steps = lambda T, dt: int(round(T / dt))
    v = {
        "px": px, "py": py, "pz": pz,
        "xlo": -(p.r_capsule + 0.5) * mm, "xhi": (p.r_capsule + 0.5) * mm,
        "ylo": -(p.r_capsule + 0.5) * mm, "yhi": (p.r_capsule + 0.5) * mm,
        "zlo": (p.z_outlet - 1.0) * mm, "zhi": (p.z_inlet + 0.5) * mm, "skin": skin, "binsize": s.binsize,
        "E_p": mat["youngs_modulus"], "E_w": wall["youngs_modulus"],
        "nu_p": mat["poisson_ratio"], "nu_w": wall["poisson_ratio"],
        "e_pp": mat["restitution_pp"], "e_pw": mat["restitution_pw"],
        "mu_pp": mat["friction_pp"], "mu_pw": mat["friction_pw"],
        "rho_p": mat["density"], "d_p": s.diameter,
        "kn_pp": c["K_pp"], "kn_pw": c["K_pw"], "kscale": s.kscale_dep, "kscale_pulse": s.kscale,
        "dt_dep": s.dt_dep, "dep_steps": steps(s.dep_time, s.dt_dep), "dep_time": s.dep_time,
        "thermo_dep": max(1, steps(s.dep_time, s.dt_dep) // 10), "dump_dep": max(1, steps(s.dep_time, s.dt_dep) // 10),
        "dt": s.dt, "pulse_steps": steps(s.pulse_time, s.dt), "pulse_time": s.pulse_time,
        "dump_every": max(1, steps(s.dump_time, s.dt)),
        "nc": ch["nc"], "vref": ch["vref"], "zs": ch["zs"], "zp": ch["zp"], "xi": ch["xi"],
        "phi_p": mat["work_function"], "phi_w": wall["work_function"],
        "pair": s.pair, "area": s.area, "electro": s.electro, "electro_every": s.electro_every,
    }
    return {k: (repr(x) if isinstance(x, float) else str(x)) for k, x in v.items()}


# in.disperser's variables that the scene file of a coupled run (scene_file) holds under its own
# keys: coupled.in gives them back to the script (variable NAME index ${SECTION_KEY})
SCENE_KEYS = {
    "dt": "dem_dt", "d_p": "particles_diameter", "rho_p": "particles_density",
    "E_p": "particles_youngs_modulus", "nu_p": "particles_poisson_ratio", "e_pp": "particles_restitution",
    "mu_pp": "particles_friction", "E_w": "walls_youngs_modulus", "nu_w": "walls_poisson_ratio",
    "e_pw": "walls_restitution", "mu_pw": "walls_friction", "kn_pp": "particles_stiffness",
    "nc": "charging_nc", "electro_every": "electrostatics_every", "pulse_steps": "run_nsteps",
    "pulse_time": "run_end_time",
}


def _toml(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    return json.dumps(str(v))


def _num(text):
    """A LIGGGHTS variable's text as a TOML number where it is one."""
    for conv in (int, float):
        try:
            return conv(text)
        except ValueError:
            pass
    return text


def scene_file(s, p, t, n, var):
    """The scene file (docs/scene-file.md) of the coupled pulse: in.disperser from the deposit
    (coupled = 1), the gas case `gascase` (disperser_gascase) on its own snappy mesh, triboRhoGasFoam,
    two-way, Syamlal-O'Brien drag with the pressure-gradient force (model A), particles located in
    the gas mesh.  The values in.disperser reads under other names are in the sections of the
    scene file (SCENE_KEYS); the springs are those of the pulse (Table 2 times kscale)."""
    mat, wall, ch = t["materials"][s.material], t["wall"], t["charging"]
    c = DP.contact_parameters(mat, wall, s.diameter, ch["vref"])
    est = G.design_estimates(p)
    q_eq = DP.equilibrium_charge(mat, wall, ch, s.diameter)
    v_p = math.pi / 6 * s.diameter ** 3
    dvars = {k: _num(v) for k, v in var.items() if k not in SCENE_KEYS}
    dvars.update(coupled=1, particles="deposit.in", kscale=1.0, kscale_pulse=1.0, kn_pw=s.kscale * c["K_pw"])
    sec = {
        "scene": {"name": "disperser", "description": f"the disperser's pulse: {n} particles of "
                  f"{s.diameter * 1e6:g} um {s.material}, the coupled compressible gas (written by "
                  "inputs/disperser/scene.py: change its parameters, not this file)"},
        "run": {"end_time": s.pulse_time, "max_wall_time": s.timeout},
        "dem": {"input": "in.disperser", "ranks": s.ranks, "dt": s.dt},
        # a replay solves no gas: one step per coupling interval (docs/replay.md: its step is free)
        "cfd": {"case": "gascase", "ranks": s.cfd_ranks, "dt": s.interval if s.gas_model == "replay" else s.cfd_dt,
                "write_interval": s.gas_write,
                "mesh": "case", "solver": "triboRhoGasFoam", "timeout": s.timeout,
                **({"replay": str(Path(s.gas_store).resolve())} if s.gas_model == "replay" else {})},
        "gas": {"density": RHO_AIR, "viscosity": MU_AIR},
        "gravity": {"vector": [0.0, 0.0, -9.81]},
        "effects": {"coupling": "one-way" if s.gas_model == "replay" else "two-way", "charging": "condenser",
                    "electrostatics": "coulomb" if s.electro else "none"},
        "coupling": {"interval": s.interval, "drag": "syamlal", "model": "A", "data_path": "direct",
                     "locate": "mesh", "samples": s.samples, "near_wall": s.near_wall, "timeout": s.timeout},
        "particles": {"diameter": s.diameter, "density": mat["density"], "youngs_modulus": mat["youngs_modulus"],
                      "poisson_ratio": mat["poisson_ratio"], "restitution": mat["restitution_pp"],
                      "friction": mat["friction_pp"], "contact": "hooke", "stiffness": s.kscale * c["K_pp"]},
        "walls": {"youngs_modulus": wall["youngs_modulus"], "poisson_ratio": wall["poisson_ratio"],
                  "restitution": mat["restitution_pw"], "friction": mat["friction_pw"]},
        "charging": {"nc": ch["nc"], "q_max": abs(q_eq)},
        "electrostatics": {"every": s.electro_every, "cutoff": 2 * s.diameter},   # cutoff radii 2: 2 (R_i + R_j)
        "flow": {"u_max": est["inlet_jet_first_m_per_s"], "length": 2 * p.r_inlet * 1e-3, "axis": "z",
                 "solids_fraction": n * v_p / (G.analytic_volume(p)["total"] * 1e-9)},
    }
    lines = ["# The disperser's coupled pulse (docs/disperser-scene.md), written by inputs/disperser/scene.py",
             "#   cfd-coupler/run-coupled.py scene.toml --dir ."]
    for name, keys in sec.items():
        lines.append(f"\n[{name}]")
        lines += [f"{k} = " + ("[" + ", ".join(_toml(x) for x in v) + "]" if isinstance(v, list) else _toml(v))
                  for k, v in keys.items()]
        if name == "dem":
            lines.append("[dem.vars]   # in.disperser's own variables (the springs are already scaled by kscale)")
            lines += [f"{k} = {_toml(v)}" for k, v in dvars.items()]
    names = "".join(f'if "${{coupled}} == 1" then "variable {k} index ${{{v}}}"\n' for k, v in SCENE_KEYS.items())
    return "\n".join(lines) + "\n", SCENE_IN + "# the scene file's values under in.disperser's names\n" + names


SCENE_IN = "# written by inputs/disperser/scene.py (included by in.disperser)\n"
# the coupled pulse starts from the deposit (a deposition-only run wrote deposited.dump)
DEPOSIT_IN = ("# written by inputs/disperser/scene.py: the deposit of the deposition run\n"
              "read_dump deposited.dump ${dep_steps} x y z vx vy vz radius box no add yes\n")


def gas_mesh(out, s, p, log=print):
    """The snappyHexMesh mesh of the STL set in OUT/gasmesh (made once; `gasmesh/mesh.json` holds
    its numbers and the parameters it was made for), and the template gas case OUT/gascase."""
    import disperser_gasmesh as GM
    out = Path(out)
    done = out / "gasmesh" / "mesh.json"
    fresh = not done.exists() or json.loads(done.read_text()).get("geometry") != asdict(p)
    if fresh:       # mesh() checks its patches and holes
        GM.write_case(p, out / "stl", out / "gasmesh")
        try:
            r = GM.mesh(out / "gasmesh", p, timeout=s.timeout)
        except GM.ToolError as e:     # a tool failed or the mesh is unfit: the message names the log
            raise SystemExit(str(e)) from None
        r["geometry"] = asdict(p)
        done.write_text(json.dumps(r, indent=1))
        log(f"disperser: gas mesh of {r['cells']} cells (mean {r['mean_size_mm']:.3f} mm)")
    r = json.loads(done.read_text())
    if not fresh:       # a cached mesh, perhaps made before the patch check
        try:
            GM.check_patches(r, out / "gasmesh")
        except GM.MeshError as e:
            raise SystemExit(f"{e} (remove {out / 'gasmesh'} to mesh again)") from None
    if "holes" not in r:      # a mesh made before the holes' check: check it now (cell centres, volumes)
        C, V = GM.case_cells(out / "gasmesh")
        r["holes"] = GM.hole_cells(C, V, p)
        r["holes_open"] = sum(h["open"] for h in r["holes"])
        done.write_text(json.dumps(r, indent=1))
    msg = GM.holes_message(r["holes"], "open", "have cells in the gas mesh")
    if msg:
        log(msg)
    GC.write_template(out / "gascase", out / "gasmesh", s.pulse_time, MU_AIR, outlet=s.outlet, outer=s.cfd_outer)
    return r


def hole_flow(out, p, log=print):
    """The gas through each hole at the last written time of the run's case OUT/case (a serial
    case; None for a decomposed one): disperser_gasmesh.hole_flow, a warning naming the holes
    that carry no gas."""
    import disperser_gasmesh as GM
    case = Path(out) / "case"
    times = sorted((float(d.name), d) for d in case.iterdir()
                   if re.fullmatch(r"[0-9.eE+-]+", d.name) and (d / "U").exists() and (d / "rho").exists())
    if not times:
        log(f"disperser: the gas through the holes is not checked: no serial time of {case} holds U and rho")
        return None
    t, d = times[-1]
    C, V = GM.case_cells(Path(out) / "gasmesh")
    flow = GM.hole_flow(C, V, FF.array(d / "U", 3, len(C)), FF.array(d / "rho", 1, len(C))[:, 0], p)
    msg = GM.holes_message(flow, "carries_gas", f"carry gas at {t:g} s")
    log(msg or f"disperser: all {len(flow)} holes carry gas at {t:g} s (of the mean hole's mass flux: "
               f"{min(h['of_mean'] for h in flow):.2f}-{max(h['of_mean'] for h in flow):.2f})")
    return {"time_s": t, "holes": flow, "holes_carrying_gas": sum(h["carries_gas"] for h in flow)}


def n_particles(s, t):
    return s.n_particles or DP.sample_particles(t, s.diameter, s.volume)


def run(outdir, s, p, log=print, gas_only=False):
    """Writes the run folder OUT (stl/, in.disperser, particles.in, gas.in, scene.json) and runs
    liggghts-tribo in it on s.ranks ranks.  Returns the wall time (s).  gas_only (gas_model
    coupled): only the pulse's gas, stored in OUT/case for replays (run-coupled.py --gas-only)."""
    out = Path(outdir).resolve()     # run-coupled runs with cwd=OUT: a relative OUT would not be found
    out.mkdir(parents=True, exist_ok=True)
    t = DP.load_materials()
    n = n_particles(s, t)
    stl = out / "stl"
    if not (stl / "walls.stl").exists():
        G.write_stl_set(p, stl)
    for name in ("walls", "inlet", "outlet"):
        shutil.copyfile(stl / f"{name}.stl", out / f"{name}.stl")
    pts = lattice(n, s.diameter, s.spacing, p, s.jitter, s.seed)
    (out / "particles.in").write_text("".join(f"create_atoms 1 single {x!r} {y!r} {z!r} units box\n"
                                              for x, y, z in pts))
    (out / "gas.in").write_text(
        standin_field(s, p) if s.gas_model == "standin" else
        f"# gas_model coupled: the compressible pulse of triboRhoGasFoam (scene.toml)\n"
        f"fix cpl all cfd/coupling timeout {s.timeout!r}\n" if s.gas_model in COUPLED else
        "# gas_model none: no gas acts on the particles\n")
    shutil.copyfile(HERE / "in.disperser", out / "in.disperser")
    scene_in = SCENE_IN
    var = variables(s, p, t)
    meta = {"scene": asdict(s), "n_particles": n, "geometry": asdict(p), "vars": var,
            "q_eq": DP.equilibrium_charge(t["materials"][s.material], t["wall"], t["charging"], s.diameter),
            "k": DP.charging_coefficient(t["materials"][s.material], t["wall"], t["charging"]),
            "gas": {"standin": "analytic stand-in (not the coupled pulse)", "none": "none",
                    "coupled": "coupled compressible pulse (triboRhoGasFoam, two-way)",
                    "replay": f"the stored compressible pulse {s.gas_store} (one-way)"}[s.gas_model]}
    if s.gas_model in COUPLED:
        meta["gas_mesh"] = gas_mesh(out, s, p, log)
        toml, scene_in = scene_file(s, p, t, n, var)
        (out / "scene.toml").write_text(toml)
        (out / "deposit.in").write_text(DEPOSIT_IN)
    (out / "scene.in").write_text(scene_in)
    (out / "scene.json").write_text(json.dumps(meta, indent=1))
    if gas_only:     # the stored gas of a replay: the pulse's gas alone, its fields every gas_write
        t0 = time.time()
        r = subprocess.run([sys.executable, str(RUN_COUPLED), str(out / "scene.toml"), "--dir", str(out),
                            "--gas-only", "--quiet"], cwd=out, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                           text=True, timeout=s.timeout + 120)
        (out / "run-coupled.txt").write_text(r.stdout)
        if r.returncode != 0:
            raise SystemExit(f"scene.py: the gas-only run failed (exit {r.returncode}) in {out}:\n{r.stdout[-3000:]}")
        log(f"disperser: the stored gas is {out / 'case'} ({time.time() - t0:.0f} s)")
        meta["hole_flow"] = hole_flow(out, p, log)
        (out / "scene.json").write_text(json.dumps(meta, indent=1))
        return time.time() - t0
    cmd = [DRIVER, "-in", "in.disperser", "-log", "log.disperser", "-echo", "none"]
    for k, v in var.items():
        cmd += ["-var", k, "0" if s.gas_model in COUPLED and k == "pulse_steps" else v]
    if s.ranks > 1:
        cmd = ["mpirun", "--allow-run-as-root", "--oversubscribe", "-np", str(s.ranks)] + cmd
    log(f"disperser: {n} particles of {s.diameter * 1e6:g} um {s.material} in {out}; "
        f"deposition {s.dep_time * 1e3:g} ms, pulse {s.pulse_time * 1e3:g} ms ({var['pulse_steps']} steps); "
        f"gas: {meta['gas']}")
    t0 = time.time()
    with open(out / "stdout.txt", "w") as f:
        proc = subprocess.run(cmd, cwd=out, stdout=f, stderr=subprocess.STDOUT, timeout=s.timeout,
                              env=dict(os.environ, OMPI_MCA_rmaps_base_oversubscribe="1"))
    wall = time.time() - t0
    meta["wall_time_s"] = wall
    meta["returncode"] = proc.returncode
    (out / "scene.json").write_text(json.dumps(meta, indent=1))
    if proc.returncode != 0:
        tail = (out / "stdout.txt").read_text(errors="replace")[-3000:]
        raise SystemExit(f"scene.py: liggghts-tribo failed (exit {proc.returncode}) in {out}:\n{tail}")
    if s.gas_model in COUPLED:    # the pulse: DEM + gas + coupler from the scene file
        log(f"disperser: deposition done in {wall:.0f} s; the coupled pulse (run-coupled.py scene.toml)")
        t1 = time.time()
        r = subprocess.run([sys.executable, str(RUN_COUPLED), str(out / "scene.toml"), "--dir", str(out), "--quiet"],
                           cwd=out, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                           timeout=s.timeout + 120)
        (out / "run-coupled.txt").write_text(r.stdout)
        meta["pulse_wall_time_s"] = time.time() - t1
        meta["pulse_returncode"] = r.returncode
        if r.returncode == 0 and s.gas_model == "coupled":
            meta["hole_flow"] = hole_flow(out, p, log)
        wall = time.time() - t0
        meta["wall_time_s"] = wall
        (out / "scene.json").write_text(json.dumps(meta, indent=1))
        if r.returncode != 0:
            raise SystemExit(f"scene.py: run-coupled failed (exit {r.returncode}) in {out}:\n{r.stdout[-3000:]}")
    log(f"disperser: done in {wall:.0f} s")
    return wall


# The reduced study's numerics (make run-disperser, on the held gas): the paper's 1 mm^3 samples, with
# the pulse springs at 1 % of Table 2's (contacts of 2.2 us instead of 0.22 us, steps of 0.4 us) and the contact area
# from the impact speed (area hertz: Eq. 20's Hertz area, independent of the spring), a coarse
# STL set; two runs at a time on one rank each.
REDUCED = ["kscale=1e-2", "dt=4e-7", "area=hertz", "ranks=1", "geom.stl_size=1.2", "geom.stl_curvature=12",
           "dump_time=1e-4"]
# Named bundles of --set (`--sets NAME`, repeatable, applied in order before the --set items: a later
# item wins): the one place of the page's recipes (docs/disperser-scene.md, "Named sets").
SETS = {
    # the reduced study's numerics (the study applies them to every case itself)
    "reduced": REDUCED,
    # the replay store's gas mesh: every hole carries gas (40,368 cells at the defaults; background cells
    # of 1.1 mm, 0.275 mm in the ring of the holes and the inlet jet, 0.55 mm in the capsule: at 1.1 mm
    # the corner of the flat annulus fails checkMesh), and its gas steps
    "all-holes": ["geom.stl_size=1.2", "geom.stl_curvature=12", "geom.cell=1.1", "geom.hole_level=2",
                  "geom.ring_above=0.1", "geom.ring_below=0.1", "geom.capsule_level=1", "cfd_dt=2e-6",
                  "interval=2e-5"],
    # session 11's flat annulus, the default since session 13 (session 12's recipes name it)
    "flat-annulus": ["geom.l_annulus=5.5", "geom.capsule_level=1"],
    # the top inclined down to the outer wall (the defaults until session 12: the open duct of session
    # 10, with the all-holes mesh 40,763 cells) and no capsule refinement
    "inclined-top": ["geom.l_annulus=0", "geom.capsule_level=0"],
    # the capsule's cells at 0.275 mm, the paper's smallest (about 230 um): with all-holes 63,193 cells
    # (N2 of "The capsule's mesh, its annulus and the outlet"), the held study's mesh since session 14
    "fine-capsule": ["geom.capsule_level=2"],
    # the gas's cheap numerics: one outer corrector per step (PISO) at steps of 1 us (largest Courant
    # number 2.2 on N2; at 2 us PISO diverges at 1 ms), a third of the gas CPU of three outer correctors
    # for the same charge within two samples' scatter; the held study's since session 15 ("The gas's
    # numerics on the held study's mesh")
    "piso": ["cfd_outer=1", "cfd_dt=1e-6"],
}


def expand_sets(names, items=()):
    """The --set items of the named bundles `names` (SETS, in order), then `items`."""
    out = []
    for n in names or []:
        if n not in SETS:
            raise SystemExit(f"scene.py: --sets {n}: unknown (known: {', '.join(SETS)})")
        out += SETS[n]
    return out + list(items or [])


STUDY = {
    "glass-109": ["material=glass", "diameter=109e-6"],
    "glass-109-pp-off": ["material=glass", "diameter=109e-6", "pair=no"],
    "glass-78": ["material=glass", "diameter=78e-6"],
    "glass-53": ["material=glass", "diameter=53e-6"],
    "aspirin-109": ["material=aspirin", "diameter=109e-6"],
    "alpha_lm-109": ["material=alpha_lm", "diameter=109e-6"],
}
# make run-disperser: all but glass-53 (4096 particles; `--cases ... glass-53` adds it)
DEFAULT_CASES = ["glass-109", "glass-109-pp-off", "aspirin-109", "alpha_lm-109", "glass-78"]


# The held gas of `study --gas held`: the pulse's gas alone on the all-holes mesh with the capsule at
# 0.275 mm (named sets), stored every HELD_WRITE to the hold time on HELD_RANKS ranks, then held there to
# the end of the pulse (freeze_store): the capsule's state is set after about 2 ms ("The real 20 ms store
# of the flat annulus": held at 2 ms it stood in for the real store to 2 points); one gas solve of
# minutes instead of a 20 ms store of hours.  The capsule at 0.55 mm (all-holes alone, the held study of
# session 13) charged glass 109 um to 55 % of N q_eq, at 0.275 mm 69 % (the paper: 79 %; "The capsule at
# the paper's cell size"), 66 % with the PISO gas of session 15 (the named set piso)
HELD_SETS = ["all-holes", "fine-capsule", "piso"]
HELD_WRITE = 4e-5
HELD_RANKS = 2
HELD_HOLD = 2e-3      # s, the default hold


def hold_steps(hold, s, who="scene.py study", opt="--hold"):
    """The hold time `hold` (s) as a number of the held store's intervals s.gas_write; an error (by
    `who`, naming `opt`) unless it is a positive time, a whole number of them and not after the
    pulse's end."""
    if not (math.isfinite(hold) and hold > 0):
        raise SystemExit(f"{who}: {opt} {hold!r} must be a positive time (s)")
    if hold > s.pulse_time:
        raise SystemExit(f"{who}: {opt} {hold!r} is after the pulse's end ({s.pulse_time!r} s)")
    k = round(hold / s.gas_write)
    if abs(k * s.gas_write - hold) > 1e-9 * hold:
        raise SystemExit(f"{who}: {opt} {hold!r} is not a whole number of gas_write ({s.gas_write!r} s)")
    return k


def held_sets(extra=()):
    """The --set items of the held gas's solve: HELD_SETS, its ranks and store interval, then `extra`
    (parse_sets of them with gas_model=coupled is the gas's Scene)."""
    return expand_sets(HELD_SETS, [f"cfd_ranks={HELD_RANKS}", f"gas_write={HELD_WRITE!r}", *extra])


def held_gas(out, extra=(), hold=HELD_HOLD, log=print):
    """The held gas of `study --gas held` in OUT (OUT/gas: the store to `hold` on the HELD_SETS mesh, reconstructed;
    OUT/held/case: it held to the pulse's end), made once (an existing OUT/held/case is reused).
    `extra`: the study's --set items (the geometry, the pulse's length, the gas's numerics).
    Returns the held case, the gas_store of the replays."""
    import disperser_gasmesh as GM
    import freeze_store
    out = Path(out).resolve()
    held = out / "held" / "case"
    sets = held_sets(extra)
    s, p = parse_sets(sets + ["gas_model=coupled"])
    k = hold_steps(hold, s)
    # what the held gas is made of, as held.json reads back
    made = json.loads(json.dumps({"hold": hold, "pulse_time": s.pulse_time, "geometry": asdict(p),
                                  "gas": {n: getattr(s, n) for n in ("cfd_dt", "cfd_outer", "interval", "gas_write",
                                                                          "outlet")}}))
    if (out / "held" / "held.json").exists():
        old = json.loads((out / "held" / "held.json").read_text())
        if old != made:
            diff = sorted(n for n in made if old.get(n) != made[n])
            raise SystemExit(f"scene.py study --gas held: {out / 'held'} holds a gas made with other {', '.join(diff)} "
                             f"(held.json); remove it or choose another OUT")
        log(f"disperser: the held gas {held} exists: reused")
        return held
    if (out / "held").exists():
        raise SystemExit(f"scene.py study --gas held: {out / 'held'} exists without held.json (an interrupted "
                         f"run?): remove it")
    # the store one written interval past the hold: the hold time is written whatever the last step
    s_gas, _ = parse_sets(sets + ["gas_model=coupled", f"pulse_time={(k + 1) * s.gas_write!r}"])
    t0 = time.time()
    log(f"disperser: the held gas: {hold * 1e3:g} ms of the pulse's gas on {s.cfd_ranks} ranks in {out / 'gas'}")
    run(out / "gas", s_gas, p, log=log, gas_only=True)
    case = out / "gas" / "case"
    if s.cfd_ranks > 1:
        try:
            GM.run_tool(case, ["reconstructPar", "-fields", "(U p rho T)"], "reconstructPar", s.timeout)
        except GM.ToolError as e:
            raise SystemExit(f"scene.py study --gas held: {e}") from None
        meta = json.loads((out / "gas" / "scene.json").read_text())
        meta["hole_flow"] = hole_flow(out / "gas", p, log)       # on the reconstructed times
        (out / "gas" / "scene.json").write_text(json.dumps(meta, indent=1))
    try:
        freeze_store.freeze(case, held, hold, s.pulse_time)
    except ValueError as e:
        raise SystemExit(f"scene.py study --gas held: {e}") from None
    (out / "held" / "held.json").write_text(json.dumps(made, indent=1))
    log(f"disperser: the gas held at {hold * 1e3:g} ms to {s.pulse_time * 1e3:g} ms: {held} "
        f"({time.time() - t0:.0f} s)")
    return held


def replay_sets(out, extra, store, gasmesh):
    """The sets of cases replayed one-way on a held (or a real) gas `store` (a reconstructed case)
    whose gas mesh is `gasmesh`: the HELD_SETS mesh, `extra`, the store read on one gas rank; the
    gas mesh copied to OUT/gasmesh, the one the cases use."""
    if not (Path(out) / "gasmesh").exists():
        shutil.copytree(gasmesh, Path(out) / "gasmesh", symlinks=True)
    return expand_sets(HELD_SETS, list(extra) + ["gas_model=replay", f"gas_store={store}", "cfd_ranks=1"])


def study(out, extra=(), jobs=2, cases=None, log=print, gas="standin", hold=HELD_HOLD):
    """The reduced study: the cases DEFAULT_CASES (or `cases` of STUDY) in OUT/CASE, `jobs` at a time, then the
    figures in OUT/figures.  gas "held": the cases replayed one-way on the gas of held_gas() (the
    HELD_SETS mesh, `extra` after it); "standin": the stand-in of `extra`.  Returns {case: wall time, s}."""
    if gas not in ("standin", "held"):
        raise SystemExit(f"scene.py study: --gas {gas!r}: standin or held")
    if gas == "held":
        # the replays read the reconstructed store on one gas rank, on the store's own gas mesh
        extra = replay_sets(out, extra, held_gas(out, extra, hold, log), Path(out) / "gas" / "gasmesh")
    from concurrent.futures import ThreadPoolExecutor
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    names = list(cases or DEFAULT_CASES)
    stl = out / "stl"
    s0, p0 = parse_sets(REDUCED + list(extra))
    if gas == "held" and json.loads((out / "held" / "held.json").read_text())["geometry"] != asdict(p0):
        raise SystemExit("scene.py study --gas held: the cases' geometry (the reduced set, then the study's sets) is "
                         "not the held gas's (held/held.json)")
    if not (stl / "walls.stl").exists():
        G.write_stl_set(p0, stl)
    if s0.gas_model in COUPLED:     # one gas mesh for every case (the cases differ in their particles only)
        gas_mesh(out, s0, p0, log)

    def one(name):
        d = out / name
        d.mkdir(exist_ok=True)
        if not (d / "stl").exists():
            shutil.copytree(stl, d / "stl")
        if s0.gas_model in COUPLED and not (d / "gasmesh").exists():
            shutil.copytree(out / "gasmesh", d / "gasmesh", symlinks=True)
        s, p = parse_sets(REDUCED + STUDY[name] + list(extra))
        return name, run(d, s, p, log=log)

    # the largest samples first (longest processing time first: the two lanes end together;
    # the default's 1331-particle glass-78 last made the study 517 s instead of 413 s here)
    tab = DP.load_materials()
    order = sorted(names, key=lambda m: -n_particles(parse_sets(REDUCED + STUDY[m] + list(extra))[0], tab))
    with ThreadPoolExecutor(max_workers=jobs) as ex:
        walls = dict(ex.map(one, order))
    walls = {m: walls[m] for m in names}
    (out / "wall_times.json").write_text(json.dumps(walls, indent=1))
    from tribopost import disperser_figures
    disperser_figures.all_figures([out / n for n in names], out / "figures", log=log)
    return walls


def main(argv=None):
    ap = argparse.ArgumentParser(prog="scene.py", description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("out")
    r.add_argument("--set", action="append", default=[])
    g = sub.add_parser("gas-store", help="the pulse's gas alone, stored for gas_model=replay")
    g.add_argument("out")
    g.add_argument("--set", action="append", default=[])
    q = sub.add_parser("params")
    q.add_argument("--set", action="append", default=[])
    st = sub.add_parser("study")
    st.add_argument("out")
    st.add_argument("--set", action="append", default=[], help="applied to every case")
    for x in (r, g, q, st):
        x.add_argument("--sets", action="append", default=[], metavar="NAME",
                       help=f"a named bundle of --set, before the --set items ({', '.join(SETS)})")
    st.add_argument("--jobs", type=int, default=2)
    st.add_argument("--gas", default="standin", choices=["standin", "held"],
                    help="the cases' gas: the analytic stand-in, or the device's pulse on the all-holes mesh with the "
                         "capsule at 0.275 mm, held from --hold on (one short gas solve, replayed one-way)")
    st.add_argument("--hold", type=finite, help=f"s, --gas held: the time the gas is held from (default {HELD_HOLD:g})")
    st.add_argument("--cases", nargs="+", choices=list(STUDY))
    f = sub.add_parser("figures")
    f.add_argument("runs", nargs="+")
    f.add_argument("-o", "--output", required=True)
    f.add_argument("--until", type=finite, help="s of the pulse: the runs up to this time only (compare runs of "
                                                 "different lengths)")
    a = ap.parse_args(argv)
    if a.cmd == "figures":
        from tribopost import disperser_figures
        if a.until is not None and not (math.isfinite(a.until) and a.until > 0):
            raise SystemExit(f"scene.py figures: --until {a.until!r} must be a positive time (s)")
        disperser_figures.all_figures([Path(x) for x in a.runs], Path(a.output), log=print, t_end=a.until)
        return 0
    sets = expand_sets(a.sets, a.set)
    if a.cmd == "study":
        if a.hold is not None and a.gas != "held":
            raise SystemExit(f"scene.py study: --hold {a.hold!r} needs --gas held")
        study(a.out, sets, a.jobs, a.cases, gas=a.gas, hold=HELD_HOLD if a.hold is None else a.hold)
        return 0
    s, p = parse_sets(sets)
    if a.cmd == "params":
        t = DP.load_materials()
        print(json.dumps({"scene": asdict(s), "n_particles": n_particles(s, t),
                          "vars": variables(s, p, t)}, indent=1))
        return 0
    if a.cmd == "gas-store":
        if s.gas_model != "coupled":
            raise SystemExit("scene.py gas-store: the stored gas is the coupled pulse's: --set gas_model=coupled")
        run(a.out, s, p, gas_only=True)
        return 0
    run(a.out, s, p)
    return 0


if __name__ == "__main__":
    sys.exit(main())
