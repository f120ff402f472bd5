#!/usr/bin/env python3
"""Where the particles of a disperser run are over the pulse and why they stay (docs/disperser-scene.md,
"Why the particles leave late").

    inputs/disperser/residence.py RUN [--store CASE] [--times 1e-3 2e-3 ...] [--json OUT.json]

RUN is a `scene.py run` folder (its `scene.json`, `dump.disperser`, `exits.txt*`); `--store` the gas
case of a replay (`GAS/case`, default the run's `scene.json` gas store) with the cell centres of
the run's `gasmesh/constant/C`.  For each asked time it prints the particles in each region of the
device (`region()`: well, lip, capsule, holes, duct, funnel, outlet pipe, gone; a straight duct,
r_outlet == r_duct, is one region "duct" down to the outlet), their median
speed, the gas speed at them (the nearest cell centre of the nearest stored time), the slip,
the particle Reynolds number and the relaxation time of the scene's drag (Syamlal-O'Brien,
eps = 1: `relaxation_time()`), and per particle the times of its first entry into the holes,
the duct and its exit (medians over the particles that got there); the counts and times are those
up to the last asked time (later dumps and exits are not read).  `closed_form()` is the
closed-form residence estimate of a geometry (the gas's transit of each region from the mass
flow of `design_estimates()`, the particles' with their terminal speed added in the duct).
"""
import argparse
import glob
import json
import math
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(ROOT / "postproc"))
sys.path.insert(0, str(ROOT / "cfd-coupler"))
import disperser_geometry as G  # noqa: E402
from tribocoupler import drag as D  # noqa: E402
from tribocoupler import foamfield as FF  # noqa: E402
from tribocoupler.argtypes import finite  # noqa: E402
from scene import MU_AIR  # noqa: E402

G_ACC = 9.81
CROSS_DEPTHS_MM = (0.5, 2.0, 5.0, 10.0)
REGIONS = ("well", "lip", "capsule", "holes", "duct", "funnel", "outlet", "gone")
CONTRACTION = ("funnel", "outlet")          # the regions only a contraction (r_outlet < r_duct) has


def regions(p):
    """The names of the regions of Params p, in the order of REGIONS: a straight duct
    (`Params.straight_duct`) has no funnel and no outlet pipe."""
    return tuple(k for k in REGIONS if not (p.straight_duct and k in CONTRACTION))


def relaxation_time(d, rho_p, rho_g, mu, w):
    """Momentum relaxation time m / K (s) of a sphere in the scene's drag (Syamlal-O'Brien at
    eps = 1: C_D = (0.63 + 4.8 Re^-1/2)^2, Re = rho_g d w / mu) at slip w (m/s).  w -> 0:
    rho_p d^2 / (18 mu) x 24 / 4.8^2 (the law's Stokes limit is 23.04 / Re, not 24 / Re)."""
    w = np.maximum(np.asarray(w, float), 1e-12)
    m = rho_p * math.pi / 6 * d ** 3
    return m / D.syamlal(1.0, d, rho_g, mu, w)


def terminal_speed(d, rho_p, rho_g, mu, g=G_ACC):
    """Settling speed (m/s) in still gas: m g (1 - rho_g / rho_p) = K(w) w, by bisection."""
    m = rho_p * math.pi / 6 * d ** 3
    f = m * g * (1 - rho_g / rho_p)
    lo, hi = 0.0, 100.0
    for _ in range(200):
        w = 0.5 * (lo + hi)
        if D.syamlal(1.0, d, rho_g, mu, w) * w < f:
            lo = w
        else:
            hi = w
    return 0.5 * (lo + hi)


def region(p, x, y, z):
    """Region of each position (m) in the device of Params p (names of regions(p), 'gone' not
    assigned here): well r < r_well, lip r < r_well + 2 r_lip, capsule (z >= 0), holes
    (-t_base <= z < 0), duct, funnel, outlet pipe; a straight duct is "duct" from the holes down
    (and beyond the outlet)."""
    r = np.hypot(x, y) * 1e3
    z = np.asarray(z) * 1e3
    z1 = -p.t_base
    z2 = z1 - p.l_duct
    z3 = z2 - p.l_funnel
    out = np.empty(r.shape, dtype=object)
    if p.straight_duct:
        out[:] = "duct"
    else:
        out[:] = "outlet"
        out[z >= z3] = "funnel"
        out[z >= z2] = "duct"
    out[z >= z1] = "holes"
    cap = z >= 0
    out[cap] = "capsule"
    out[cap & (r < p.r_well + 2 * p.r_lip)] = "lip"
    out[cap & (r < p.r_well)] = "well"
    return out


def closed_form(p, d, rho_p, mu, mdot=None, t_gas=G.T0):
    """Closed-form residence of a geometry (ms): the gas's transit of the duct, funnel and outlet
    pipe at the mass flow `mdot` (kg/s; default design_estimates()'s) at 1 bar, and a particle's
    (gas speed + terminal speed, the flow being downward) through each
    (`disperser_geometry.transit_below_base`; keyed by regions(p): a straight duct's "duct" is the
    whole duct to the outlet, with no funnel and outlet keys), and their sum `below_base`; the
    capsule's flush time (`disperser_geometry.capsule_flush`: capsule volume / volume flow at the
    capsule pressure)."""
    est = G.design_estimates(p)
    mdot = est["mass_flow_g_per_s"] * 1e-3 if mdot is None else mdot
    rho_d = G.P_OUTLET / (G.R_AIR * t_gas)
    q = mdot / rho_d
    vt = terminal_speed(d, rho_p, rho_d, mu)
    gas = G.transit_below_base(p, q)
    part = G.transit_below_base(p, q, vt)
    flush = G.capsule_flush(p, est["capsule_pressure_bar"] * 1e5, mdot, t_gas)
    return {"mass_flow_g_per_s": mdot * 1e3, "duct_gas_speed_m_per_s": q / (math.pi * (p.r_duct * 1e-3) ** 2),
            "outlet_gas_speed_m_per_s": q / (math.pi * (p.r_outlet * 1e-3) ** 2), "terminal_speed_m_per_s": vt,
            "capsule_flush_ms": flush * 1e3,
            "gas_ms": _by_region(p, gas), "particle_ms": _by_region(p, part)}


def _by_region(p, t):
    """transit_below_base()'s times t (s) in ms, keyed by the regions of p: a straight duct's
    funnel and outlet pipe are duct (its transit the whole duct's, their sum)."""
    if p.straight_duct:
        return {"duct": t["below_base"] * 1e3, "below_base": t["below_base"] * 1e3}
    return {k: v * 1e3 for k, v in t.items()}


def duct_bands(p):
    """The duct's radial bands {name: (r_lo, r_hi)} (mm), tiling 0..r_duct in order: the axis
    (r < (r_holes - r_b) / 2), between it and the holes, under the holes (|r - r_holes| < r_b, the
    holes' bottom radius r_b = d_hole_bottom / 2), outside them (to r_duct).  Params' checks keep
    r_b < r_holes (holes that do not overlap on their circle) and r_holes + r_b < r_duct."""
    rb = p.d_hole_bottom / 2
    edges = (0.0, 0.5 * (p.r_holes - rb), p.r_holes - rb, p.r_holes + rb, p.r_duct)
    return {k: (edges[n], edges[n + 1]) for n, k in enumerate(("axis", "between", "under_holes", "outside"))}


def capsule_bands(p):
    """The capsule's radial bands (mm) outside the lip: from r_well + 2 r_lip to halfway to the
    holes' inner edge, from there to the holes (r_holes - r_t, r_t = d_hole_top / 2, their mouth's
    radius), from the holes' outer edge r_holes + r_t to r_capsule."""
    rt = p.d_hole_top / 2
    lo = p.r_well + 2 * p.r_lip
    mid = 0.5 * (lo + p.r_holes - rt)
    return ((lo, mid), (mid, p.r_holes - rt), (p.r_holes + rt, p.r_capsule))


def gas_profile(p, centres, volumes, U):
    """Volume means of the gas (m/s) in rings of the duct and the capsule: the duct's u_z in the
    bands of `duct_bands` (their edges `duct_bands_mm`, their volumes `duct_band_volume_mm3`), the
    fraction of the duct's and (a contraction only) the funnel's volume whose gas goes up, the
    capsule's radial speed in the bands of `capsule_bands` and there its return ratio (inward over
    outward radial flow, `_ratio`: the recirculation under the top) and its (r, z) map
    (`capsule_map`).  The duct is the region "duct"
    (a straight duct's to the outlet).  centres (N, 3) m, volumes (N,) m^3, U (N, 3) m/s."""
    x, y, z = (centres * 1e3).T
    r = np.hypot(x, y)
    reg = region(p, centres[:, 0], centres[:, 1], centres[:, 2])
    vm = lambda f, m: _vmean(f, volumes, m)  # noqa: E731
    duct = reg == "duct"
    bands = duct_bands(p)
    rings = {k: duct & (r >= lo) & (r < hi) for k, (lo, hi) in bands.items()}
    er = np.column_stack([x / np.maximum(r, 1e-9), y / np.maximum(r, 1e-9)])
    ur = np.sum(U[:, :2] * er, axis=1)
    cap = np.isin(reg, ("lip", "capsule"))
    out = {"duct_u_z": {k: vm(U[:, 2], m) for k, m in rings.items()},
           "duct_bands_mm": {k: list(v) for k, v in bands.items()},
           "duct_band_volume_mm3": {k: float(np.sum(volumes[m])) * 1e9 for k, m in rings.items()},
           "duct_upward_volume_fraction": vm((U[:, 2] > 0).astype(float), duct)}
    if not p.straight_duct:
        out["funnel_upward_volume_fraction"] = vm((U[:, 2] > 0).astype(float), reg == "funnel")
    cap_rings = {f"{lo:g}-{hi:g} mm": cap & (r >= lo) & (r < hi) for lo, hi in capsule_bands(p)}
    out["capsule_u_r"] = {k: vm(ur, m) for k, m in cap_rings.items()}
    out["capsule_return_ratio"] = {k: _ratio(ur, volumes, m) for k, m in cap_rings.items()}
    out["capsule_u_r_map"] = capsule_map(p, r, z, volumes, ur)
    return out


def _vmean(f, volumes, m):
    """The volume mean of f over the cells m (nan if m is empty)."""
    return float(np.sum(f[m] * volumes[m]) / np.sum(volumes[m])) if m.any() else float("nan")


def capsule_map(p, r, z, volumes, ur, dr=1.0, dz=0.5):
    """The capsule's radial gas speed on an (r, z) grid (mm; cells of dr x dz from the axis and the
    floor to r_capsule and h_centre): the volume mean of u_r (m/s) of the cells whose centres lie
    in each box (None where none does), rows from the floor up; shows where the gas goes out
    (the wall jet) and where it comes back (the return flow), which a band's mean hides."""
    re_ = np.append(np.arange(0.0, p.r_capsule, dr), p.r_capsule)
    ze = np.append(np.arange(0.0, p.h_centre, dz), p.h_centre)
    grid = []
    for z0, z1 in zip(ze[:-1], ze[1:]):
        row = []
        for r0, r1 in zip(re_[:-1], re_[1:]):
            m = (r >= r0) & (r < r1) & (z >= z0) & (z < z1)
            row.append(_vmean(ur, volumes, m) if m.any() else None)
        grid.append(row)
    return {"r_edges_mm": [float(x) for x in re_], "z_edges_mm": [float(x) for x in ze], "u_r": grid}


def _ratio(ur, volumes, m):
    """The gas's inward over its outward radial volume flow in the ring m: sum V max(-u_r, 0) /
    sum V max(u_r, 0) (a thin ring's flows through its cylinder, times its width); 0 for a capsule
    whose gas only flows out, near 1 where most of the gas that flows out comes back above it."""
    out = float(np.sum(np.maximum(ur[m], 0.0) * volumes[m]))
    back = float(np.sum(np.maximum(-ur[m], 0.0) * volumes[m]))
    return back / out if out > 0 else float("nan")


# --- the run --------------------------------------------------------------------------------------
def _snapshots(path):
    from tribopost.dump import iter_snapshots
    for s in iter_snapshots(path):
        yield s


def _store_times(case):
    """[(t, directory)] of the stored times holding U, ascending."""
    from tribocoupler.foamcase import stored_times
    return [(t, Path(case) / name) for t, name in stored_times(case) if (Path(case) / name / "U").exists()]


class StoredGas:
    """A run's stored gas: the stored time nearest a time, and its fields at the gas cells nearest
    positions (m) (the cell centres of the run's `gasmesh`).  Read by `analyse`, impacts.py and
    capsule_gas.py; one stored time's fields are kept, one row per cell (a uniform field too)."""

    def __init__(self, run, store):
        self.centres = FF.array(Path(run) / "gasmesh" / "constant" / "C", 3)
        self.times = _store_times(store)
        self.st = np.array([t for t, _ in self.times])
        self._k, self._fields, self._tree = None, {}, None

    def nearest(self, t):
        """(index, time s) of the stored time nearest t."""
        k = int(np.argmin(abs(self.st - t)))
        return k, self.times[k][0]

    def cells(self, x):
        """Indices of the cells whose centres are nearest the positions x (N, 3) m."""
        if self._tree is None:
            from scipy.spatial import cKDTree
            self._tree = cKDTree(self.centres)
        return self._tree.query(np.atleast_2d(x))[1]

    def field(self, t, name, ncomp):
        """The field `name` (ncomp components per value) of the stored time nearest t."""
        k, _ = self.nearest(t)
        if k != self._k:
            self._k, self._fields = k, {}
        if name not in self._fields:
            self._fields[name] = FF.array(self.times[k][1] / name, ncomp, n=len(self.centres))
        return self._fields[name]


def analyse(run, store=None, times=(1e-3, 2e-3, 4e-3, 8e-3, 12e-3), log=print):
    run = Path(run)
    meta = json.loads((run / "scene.json").read_text())
    p = G.params({k: v for k, v in meta["geometry"].items()})
    sc = meta["scene"]
    d, dt = float(sc["diameter"]), float(sc["dt"])
    rho_p = float(meta["vars"]["rho_p"])
    mu = MU_AIR
    n = int(meta["n_particles"])
    store = Path(store or sc["gas_store"])
    stored = StoredGas(run, store)
    exits = {}
    for f in glob.glob(str(run / "exits.txt*")):
        for line in Path(f).read_text().splitlines():
            tok = line.split()
            if tok and not tok[0].startswith("#"):
                exits[int(float(tok[0]))] = float(tok[1])
    # the run as it was at the last asked time: later exits and dumps are not read (a 20 ms run
    # analysed at 12 ms gives the 12 ms run's counts)
    t_end = max(times) + 0.5 * dt
    exits = {i: te for i, te in exits.items() if te <= t_end}
    first = {"holes": {}, "duct": {}}
    over_prev, visits, captured = set(), 0, 0      # passes over a hole mouth (capsule side)
    hc = p.hole_centres() * 1e-3
    rows = []
    want = sorted(times)
    last_ids = set()
    depths = CROSS_DEPTHS_MM
    crossed = {L: {} for L in depths}
    for s in _snapshots(run / "dump.disperser"):
        t = s.step * dt
        if t > t_end:
            break
        a = s.data
        ids = a["id"].astype(int)
        reg = region(p, a["x"], a["y"], a["z"])
        # over a mouth: in the capsule within d_hole_top / 2 of a hole axis; a pass is a run of
        # dumps over a mouth, captured when the next dump finds the particle in the holes (or below)
        dh = np.min(np.hypot(a["x"][:, None] - hc[:, 0], a["y"][:, None] - hc[:, 1]), axis=1)
        over = set(int(i) for i in ids[(a["z"] >= 0) & (dh < 0.5e-3 * p.d_hole_top)])
        went_down = set(int(i) for i in ids[a["z"] < 0]) | {i for i, te in exits.items() if te <= t}
        ended = over_prev - over
        visits += len(ended)
        captured += len(ended & went_down)
        over_prev = over
        for name in first:
            below = {"holes": ("holes", "duct", "funnel", "outlet"), "duct": ("duct", "funnel", "outlet")}[name]
            for i in ids[np.isin(reg, below)]:
                first[name].setdefault(int(i), t)
        for L in depths:
            for i in ids[a["z"] * 1e3 < -p.t_base - L]:
                crossed[L].setdefault(int(i), t)
        if not want or t < want[0] - 0.5 * dt:
            continue
        want.pop(0)
        U, rho = stored.field(t, "U", 3), stored.field(t, "rho", 1)
        c = stored.cells(np.column_stack([a["x"], a["y"], a["z"]]))
        v = np.column_stack([a["vx"], a["vy"], a["vz"]])
        u = U[c]
        rg = rho[c, 0] if rho.shape[0] > 1 else np.full(len(c), rho[0, 0])
        w = np.linalg.norm(u - v, axis=1)
        tau = relaxation_time(d, rho_p, rg, mu, w)
        rr = np.hypot(a["x"], a["y"])
        er = np.column_stack([a["x"] / np.maximum(rr, 1e-12), a["y"] / np.maximum(rr, 1e-12)])
        row = {"time_ms": t * 1e3, "store_time_ms": stored.nearest(t)[1] * 1e3, "regions": {}}
        for name in regions(p)[:-1]:
            m = reg == name
            if not m.any():
                row["regions"][name] = {"n": 0}
                continue
            med = lambda f: float(np.median(f[m]))   # noqa: E731
            row["regions"][name] = {
                "n": int(m.sum()),
                "speed": med(np.linalg.norm(v, axis=1)), "gas_speed": med(np.linalg.norm(u, axis=1)),
                "v_radial": med(np.sum(v[:, :2] * er, axis=1)), "u_radial": med(np.sum(u[:, :2] * er, axis=1)),
                "v_z": med(v[:, 2]), "u_z": med(u[:, 2]), "slip": med(w),
                "re_p": med(rg * d * w / mu), "tau_ms": med(tau) * 1e3,
                "r_mm": med(rr * 1e3), "z_mm": med(a["z"] * 1e3)}
        row["regions"]["gone"] = {"n": n - len(ids)}
        rows.append(row)
        last_ids = set(int(i) for i in ids)
        log(_fmt(row))
    tr = {"hole_entry_ms": sorted(first["holes"].values()), "duct_entry_ms": sorted(first["duct"].values()),
          "exit_ms": sorted(exits.values())}
    hole_to_duct = [first["duct"][i] - first["holes"][i] for i in first["duct"] if i in first["holes"]]
    duct_to_exit = [exits[i] - first["duct"][i] for i in exits if i in first["duct"]]
    t_last = rows[-1]["time_ms"] * 1e-3 if rows else float("nan")
    still = [t_last - first["duct"][i] for i in last_ids & set(first["duct"])] if rows else []
    he = np.array(tr["hole_entry_ms"])
    t0 = 0.5 * t_last
    rate = float(np.sum((he > t0) & (he <= t_last))) / (t_last - t0) if rows else float("nan")
    n_cap = sum(rows[-1]["regions"][k]["n"] for k in ("well", "lip", "capsule")) if rows else 0
    summ = {"particles": n, "reached_holes": len(first["holes"]), "reached_duct": len(first["duct"]),
            "last_time_ms": t_last * 1e3,
            "mouth_passes": visits, "mouth_passes_captured": captured,
            "hole_entries_per_ms_second_half": rate * 1e-3,
            "capsule_at_last": n_cap,
            "capsule_emptying_ms": (n_cap / rate * 1e3 if rate > 0 else float("inf")),
            "below_base_at_last": len(last_ids & set(first["duct"])),
            "median_age_below_base_ms": _med(still) * 1e3,
            "age_below_base_quartiles_ms": ([float(q) * 1e3 for q in np.percentile(still, [0, 25, 50, 75, 100])]
                                            if still else []),
            "entered_duct_before_half": int(sum(t <= t0 for t in first["duct"].values())),
            "of_them_left": int(sum(first["duct"][i] <= t0 for i in exits if i in first["duct"])),
            "left": len(exits),
            "median_hole_entry_ms": _med(tr["hole_entry_ms"]) * 1e3,
            "first_hole_entry_ms": (min(tr["hole_entry_ms"]) * 1e3 if tr["hole_entry_ms"] else None),
            "median_holes_to_duct_ms": _med(hole_to_duct) * 1e3,
            "median_duct_to_exit_ms": _med(duct_to_exit) * 1e3,
            "duct_to_exit_ms": sorted(x * 1e3 for x in duct_to_exit),
            "closed_form": closed_form(p, d, rho_p, mu)}
    # a plane L mm below the base: the particles that crossed it by each asked time (the leavers
    # counted at their exit if no dump saw them below it) - the count an outlet there would see in
    # this gas, an upper bound of what a duct of length L gives (its own gas not solved)
    for L in depths:
        for i, te in exits.items():
            crossed[L].setdefault(i, te)
    summ["crossed_plane_below_base"] = {
        f"{L:g} mm": {f"{t * 1e3:g} ms": int(sum(v <= t + 0.5 * dt for v in crossed[L].values()))
                      for t in sorted(times)} for L in depths}
    log(json.dumps({k: v for k, v in summ.items() if k != "closed_form"}))
    vol = FF.array(run / "gasmesh" / "constant" / "V", 1)[:, 0]
    gas = {}
    for row in rows:
        t = row["time_ms"] * 1e-3
        gas[f"{stored.nearest(t)[1] * 1e3:g} ms"] = gas_profile(p, stored.centres, vol, stored.field(t, "U", 3))
    log(json.dumps(gas))
    return {"rows": rows, "transit": summ, "gas": gas}


def _med(x):
    return float(np.median(x)) if len(x) else float("nan")


def _fmt(row):
    s = [f"t = {row['time_ms']:.2f} ms (gas {row['store_time_ms']:.2f} ms)"]
    for name, r in row["regions"].items():
        if r["n"] == 0 or name == "gone":
            s.append(f"  {name:8s} {r['n']:4d}")
            continue
        s.append(f"  {name:8s} {r['n']:4d}  r {r['r_mm']:5.2f} z {r['z_mm']:6.2f} mm  |v| {r['speed']:6.2f} "
                 f"|u| {r['gas_speed']:6.2f}  v_r {r['v_radial']:6.2f} u_r {r['u_radial']:6.2f}  "
                 f"v_z {r['v_z']:6.2f} u_z {r['u_z']:6.2f}  slip {r['slip']:6.2f} m/s  Re {r['re_p']:5.2f}  "
                 f"tau {r['tau_ms']:.2f} ms")
    return "\n".join(s)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run")
    ap.add_argument("--store")
    ap.add_argument("--times", nargs="+", type=finite, default=[1e-3, 2e-3, 4e-3, 8e-3, 12e-3])
    ap.add_argument("--json")
    a = ap.parse_args(argv)
    if any(not t > 0 for t in a.times):
        ap.error(f"--times: every time must be > 0, got {a.times}")
    res = analyse(a.run, a.store, a.times)
    if a.json:
        Path(a.json).write_text(json.dumps(res, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
