#!/usr/bin/env python3
"""Where and when the particle-wall impacts of a disperser run happen (docs/disperser-scene.md,
"Where the fastest impacts are").

    inputs/disperser/impacts.py RUN [RUN ...] [--top 20] [--store CASE] [--json OUT.json]

RUN is a `scene.py run` folder (its `scene.json`, `events.h5`, `dump.disperser`).  Every p-w
event of the event log (docs/event-log.md) is placed at the particle's centre at first touch,
reconstructed from the dumps: the straight line from the last dump before the impact (the
particle's velocity there), or back from the first dump after it when the particle had another
collision in between; its relaxation time (6-20 ms) is long against the 0.1 ms between dumps, so
the line is the path to a few tens of um.  `wall_of()` names the nearest wall of the device's
closed-form surfaces (well, lip, floor, top, outer wall, inlet pipe, holes, duct ceiling, duct
wall, funnel, outlet pipe, inlet disc; a straight duct's wall, r_outlet == r_duct, is all "duct
wall" down to the outlet) and gives the centre's distance to it (the particle's
radius for a well placed impact) and the wall's normal, so the normal speed of the dump's
velocity can be set beside the log's `vn`.  Printed: the impacts by wall (count, median, 99 %
and largest normal speed, counts above 10 and 20 m/s) and the `--top` fastest with their path
(region, speed and the gas speed at the particle, from the stored gas nearest each dump).
"""
import argparse
import json
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(ROOT / "postproc"))
sys.path.insert(0, str(ROOT / "cfd-coupler"))
import disperser_geometry as G  # noqa: E402
import residence as RES  # noqa: E402
from tribocoupler import foamfield as FF  # noqa: E402
from tribocoupler import preflight as PF  # noqa: E402
from tribopost.disperser import sphere_mass  # noqa: E402

WALLS = ("well", "lip", "floor", "top", "annulus top", "outer wall", "inlet pipe", "holes", "duct ceiling", "duct wall",
         "funnel", "outlet pipe", "inlet disc")
SPEED_LIMITS = (10.0, 20.0)
# the wall each edge of Params.capsule_profile() and duct_profile() is (None: the axis, the outlet disc);
# a straight duct's (Params.straight_duct) are STRAIGHT_DUCT_EDGES: one duct wall to the outlet
CAPSULE_EDGES = ("well", "lip", "floor", "outer wall", "top", "inlet pipe", "inlet disc", None)
# with a flat annulus (Params.l_annulus > 0) its top is the edge after the outer wall
CAPSULE_EDGES_ANNULUS = CAPSULE_EDGES[:4] + ("annulus top",) + CAPSULE_EDGES[4:]
DUCT_EDGES = (None, None, "outlet pipe", "funnel", "duct wall", "duct ceiling")
STRAIGHT_DUCT_EDGES = (None, None, "duct wall", "duct wall", "duct wall", "duct ceiling")
# the order the walls are tried in (the first of equally near ones is named)
_NEAREST_ORDER = ("well", "lip", "floor", "top", "annulus top", "outer wall", "inlet pipe", "inlet disc", "holes", "duct ceiling",
                  "duct wall", "funnel", "outlet pipe")


def walls(p):
    """The names of the walls of Params p, in the order of WALLS (a straight duct has no funnel
    and no outlet pipe)."""
    return tuple(w for w in WALLS if w in _capsule_edges(p) + _duct_edges(p) + ("holes",))


def _capsule_edges(p):
    """The wall names of Params.capsule_profile()'s edges (a flat annulus adds its top)."""
    return CAPSULE_EDGES_ANNULUS if p.l_annulus > 0 else CAPSULE_EDGES


def _duct_edges(p):
    """The wall names of Params.duct_profile()'s edges (a straight duct's are all duct wall)."""
    return STRAIGHT_DUCT_EDGES if p.straight_duct else DUCT_EDGES


def _edges(p):
    """{wall name: (a, b)}: the segment of each wall of the half sections (Params.capsule_profile,
    duct_profile), consecutive edges of one name (a straight duct's wall) joined into one."""
    out = {}
    for P, names in ((p.capsule_profile(), _capsule_edges(p)),
                     (p.duct_profile(), _duct_edges(p))):
        for i, name in enumerate(names):
            if not name:
                continue
            a, b = P[i], P[(i + 1) % len(P)]
            if name in out and names[i - 1] == name:
                a = out[name][0]                   # the same wall on: one segment, collinear
            out[name] = (a, b)
    return out


def _segment(pr, pz, a, b):
    """Distance (mm) of the points (pr, pz) of a half section to the segment a-b, and the unit normal
    (nr, nz) from the segment towards the points."""
    ar, az = a
    br, bz = b
    dr, dz = br - ar, bz - az
    s = np.clip(((pr - ar) * dr + (pz - az) * dz) / (dr * dr + dz * dz), 0.0, 1.0)
    er, ez = pr - (ar + s * dr), pz - (az + s * dz)
    d = np.hypot(er, ez)
    dd = np.maximum(d, 1e-300)
    return d, er / dd, ez / dd


def wall_of(p, x, y, z):
    """For positions (mm) in the device of Params p: (names, distance mm, normal (N, 3)) of the
    nearest of the closed-form wall surfaces (WALLS) and the centre's distance to it; the normal
    points from the wall into the gas (towards the position)."""
    x, y, z = (np.atleast_1d(np.asarray(v, float)) for v in (x, y, z))
    r = np.hypot(x, y)
    er = np.column_stack([x / np.maximum(r, 1e-300), y / np.maximum(r, 1e-300)])
    # the nearest hole axis and the position's local radius about it
    hc = p.hole_centres()
    k = np.rint(np.arctan2(y, x) / (2 * np.pi / p.n_holes)).astype(int) % p.n_holes
    hx, hy = x - hc[k, 0], y - hc[k, 1]
    rho = np.hypot(hx, hy)
    eh = np.column_stack([hx / np.maximum(rho, 1e-300), hy / np.maximum(rho, 1e-300)])
    # the walls are the edges of the device's half sections (Params.capsule_profile, duct_profile)
    edge = _edges(p)
    present = walls(p)
    (lip_r0, _), (lip_r1, _) = edge["lip"]
    lip_c, lip_a = 0.5 * (lip_r0 + lip_r1), 0.5 * (lip_r1 - lip_r0)
    inf = np.full(r.shape, np.inf)
    cand = {}            # name: (distance, n_radial (about the device axis or the hole axis), n_z, axis)
    for name in _NEAREST_ORDER:
        if name not in present:
            continue
        if name == "lip":
            # the upper half of the torus about the circle (lip_c, 0), its minor radius the bulge
            dl = np.hypot(r - lip_c, z)
            cand[name] = (np.where(z >= 0, np.abs(dl - lip_a), inf), (r - lip_c) / np.maximum(dl, 1e-300),
                          z / np.maximum(dl, 1e-300), "dev")
        elif name == "holes":
            d, nr, nz = _segment(rho, z, (p.d_hole_top / 2, 0.0), (p.d_hole_bottom / 2, -p.t_base))
            cand[name] = (d, nr, nz, "hole")
        else:
            d, nr, nz = _segment(r, z, *edge[name])
            if name == "floor":                    # no floor over a mouth
                d = np.where(rho < p.d_hole_top / 2, inf, d)
            elif name == "duct ceiling":           # nor a ceiling under a throat
                d = np.where(rho < p.d_hole_bottom / 2, inf, d)
            cand[name] = (d, nr, nz, "dev")
    names = list(cand)
    D = np.column_stack([cand[n][0] for n in names])
    j = np.argmin(D, axis=1)
    dist = D[np.arange(len(j)), j]
    n = np.zeros((len(j), 3))
    for i, name in enumerate(names):
        m = j == i
        _, nr, nz, axis = cand[name]
        e = er if axis == "dev" else eh
        nr, nz = np.broadcast_to(nr, r.shape), np.broadcast_to(nz, r.shape)
        n[m, 0], n[m, 1], n[m, 2] = nr[m] * e[m, 0], nr[m] * e[m, 1], nz[m]
    # a normal along the wall's own line (the centre over the end of a segment) keeps its direction;
    # the gas side of a wall is where the particle is, so the normal from the wall to the centre is it
    return np.array(names, dtype=object)[j], dist, n


def jet_fall_speed(d, rho_p, rho_g, mu, u, L, drag=None):
    """Speed (m/s) of a sphere (diameter d m, density rho_p) after it has moved the distance L (m)
    from rest along a uniform stream of speed u (m/s): m v dv/dz = K(w) w, w = u - v, so
    z(v) = int_0^v m v' / (K(u - v') (u - v')) dv', solved for z(v) = L on a fine grid of v.  K(w)
    (kg/s) is `drag` (default the scene's Syamlal-O'Brien at eps = 1); gravity and the pressure
    gradient left out."""
    m = sphere_mass(d, rho_p)
    K = drag or (lambda w: RES.D.syamlal(1.0, d, rho_g, mu, w))
    v = np.linspace(0.0, u * (1 - 1e-6), 200001)
    w = u - v
    f = m * v / (np.asarray(K(w), float) * w)
    z = np.concatenate([[0.0], np.cumsum(0.5 * (f[1:] + f[:-1]) * np.diff(v))])
    if L >= z[-1]:
        return float(v[-1])
    return float(np.interp(L, z, v))


def fall_through_profile(d, rho_p, mu, z0, z_end, zp, up, rhop, dt=1e-7):
    """Speed (m/s) at z_end of a sphere released at rest at height z0 (m) in a vertical stream whose
    downward speed up(z) and density rhop(z) are given at the heights zp (m, ascending), linearly
    interpolated: m dv/dt = K(w) w, w = u(z) - v, the scene's drag (Syamlal-O'Brien at eps = 1),
    RK4 in time (dt s); gravity and the pressure gradient left out.  A stream uniform in z gives
    jet_fall_speed()."""
    m = sphere_mass(d, rho_p)

    def acc(z, v):
        u = float(np.interp(z, zp, up))
        w = u - v
        return float(RES.D.syamlal(1.0, d, float(np.interp(z, zp, rhop)), mu, abs(w))) * w / m

    z, v = z0, 0.0
    for _ in range(int(1e6)):
        k1v = acc(z, v)
        k1z = -v
        k2v = acc(z + 0.5 * dt * k1z, v + 0.5 * dt * k1v)
        k2z = -(v + 0.5 * dt * k1v)
        k3v = acc(z + 0.5 * dt * k2z, v + 0.5 * dt * k2v)
        k3z = -(v + 0.5 * dt * k2v)
        k4v = acc(z + dt * k3z, v + dt * k3v)
        k4z = -(v + dt * k3v)
        zn = z + dt / 6 * (k1z + 2 * k2z + 2 * k3z + k4z)
        vn = v + dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        if zn <= z_end:
            return float(v + (vn - v) * (z - z_end) / (z - zn))
        z, v = zn, vn
    raise RuntimeError("fall_through_profile: no arrival within 1e6 steps")


def contact_time(meta):
    """Duration (s) of a p-w contact of the run's linear spring-dashpot (the pulse's springs):
    pi sqrt(m / k) sqrt(1 + (ln e / pi)^2)."""
    v = meta["vars"]
    m = sphere_mass(float(meta["scene"]["diameter"]), float(v["rho_p"]))
    k = float(v["kn_pw"]) * float(v["kscale_pulse"])
    return PF.hooke_duration(m, k) * PF.damping_stretch(float(v["e_pw"]))


def _trajectories(run, n):
    """times (S,), positions (S, n+1, 3) m and velocities (S, n+1, 3) m/s by particle id (NaN when absent)."""
    times, X, V = [], [], []
    meta = json.loads((Path(run) / "scene.json").read_text())
    dt = float(meta["scene"]["dt"])
    for s in RES._snapshots(Path(run) / "dump.disperser"):
        a = s.data
        ids = a["id"].astype(int)
        x = np.full((n + 1, 3), np.nan)
        v = np.full((n + 1, 3), np.nan)
        x[ids] = np.column_stack([a["x"], a["y"], a["z"]])
        v[ids] = np.column_stack([a["vx"], a["vy"], a["vz"]])
        times.append(s.step * dt)
        X.append(x)
        V.append(v)
    return np.array(times), np.array(X), np.array(V)


def place(ev_t, ev_id, all_t, all_ids, times, X, V, t_contact):
    """Centre (m) of each p-w event's particle at first touch, from the dumps: forward from the last
    dump before (x + v (t_touch - t_dump)) if the particle has no other event in between, else back
    from the first dump after (x - v (t_dump - t_end)) if it has none there, else forward anyway.
    Returns (positions (E, 3), the velocity used (E, 3), index of the dump before (E,), how ('fwd',
    'back', 'fwd?'))."""
    k0 = np.clip(np.searchsorted(times, ev_t, side="right") - 1, 0, len(times) - 1)
    k1 = np.minimum(k0 + 1, len(times) - 1)
    order = np.argsort(all_ids, kind="stable")
    sid, st = all_ids[order], all_t[order]
    pos, vel, how = np.empty((len(ev_t), 3)), np.empty((len(ev_t), 3)), []
    for e, (t, i) in enumerate(zip(ev_t, ev_id)):
        lo, hi = np.searchsorted(sid, i, "left"), np.searchsorted(sid, i, "right")
        ti = st[lo:hi]
        t0, t1 = times[k0[e]], times[k1[e]]
        before = np.any((ti > t0) & (ti < t - 1e-12))
        after = np.any((ti > t + 1e-12) & (ti <= t1))
        tt = t - t_contact
        if not before or after or k1[e] == k0[e] or np.isnan(X[k1[e], i, 0]):
            pos[e] = X[k0[e], i] + V[k0[e], i] * (tt - t0)
            vel[e] = V[k0[e], i]
            how.append("fwd" if not before else "fwd?")
        else:
            pos[e] = X[k1[e], i] - V[k1[e], i] * (t1 - t)
            vel[e] = np.nan                    # the approach velocity is not in the dumps
            how.append("back")
    return pos, vel, k0, how


def analyse(run, top=20, store=None, path_dumps=4, log=print):
    from tribopost.events import read_event_log
    run = Path(run)
    meta = json.loads((run / "scene.json").read_text())
    p = G.params(meta["geometry"])
    n = int(meta["n_particles"])
    R = 0.5 * float(meta["scene"]["diameter"])
    ev = read_event_log(run / "events.h5")
    t_all = ev["time"]
    pw = ev.is_pw
    # every event a particle takes part in (as id or as partner) ends its straight line
    all_t = np.concatenate([t_all, t_all[~pw]])
    all_ids = np.concatenate([ev["id"], ev["partner"][~pw]]).astype(int)
    times, X, V = _trajectories(run, n)
    tc = contact_time(meta)
    et, eid, vn, wall = t_all[pw], ev["id"][pw].astype(int), ev["vn"][pw], ev["wall"][pw]
    pos, vel, k0, how = place(et, eid, all_t, all_ids, times, X, V, tc)
    names, dist, normal = wall_of(p, *(pos.T * 1e3))
    names = np.where(np.array([ev.walls[w] for w in wall]) == "inlet", "inlet disc", names)
    vn_dump = np.abs(np.sum(vel * normal, axis=1))
    ok = np.isfinite(vn_dump) & (vn > 10)
    good = np.array([h != "fwd?" for h in how])
    res = {"run": str(run), "pw_events": int(pw.sum()), "contact_time_us": tc * 1e6, "radius_um": R * 1e6,
           "distance_to_wall_um_median": float(np.median(dist) * 1e3),
           "placed_within_25um_of_R": float(np.mean(abs(dist * 1e-3 - R) < 25e-6)),
           "by_wall": {}, "top": []}
    # where the particle was 0.3 ms (3 dumps of 0.1 ms) before: the height it came from
    kb = np.maximum(k0 - int(round(3e-4 / np.median(np.diff(times)))) + 1, 0) if len(times) > 1 else k0
    z_before = X[kb, eid, 2] * 1e3
    for w in walls(p):
        m = names == w
        if not m.any():
            continue
        s = vn[m]
        f = m & (vn > SPEED_LIMITS[0])
        res["by_wall"][w] = {"n": int(m.sum()), "median": float(np.median(s)), "p99": float(np.quantile(s, 0.99)),
                             "max": float(s.max()), **{f"above_{L:g}": int((s > L).sum()) for L in SPEED_LIMITS},
                             "first_ms": float(et[m].min() * 1e3),
                             "z_before_above_10_mm": float(np.nanmedian(z_before[f])) if f.any() else float("nan")}
    for lo, hi in ((0, 1e-3), (1e-3, 2e-3), (2e-3, 3e-3), (3e-3, 4e-3), (4e-3, 8e-3), (8e-3, 12e-3), (12e-3, 1.0)):
        m = (et >= lo) & (et < hi)
        res.setdefault("by_time", {})[f"{lo * 1e3:g}-{hi * 1e3:g} ms"] = {
            "n": int(m.sum()), "max": float(vn[m].max()) if m.any() else 0.0,
            "above_20": int((vn[m] > 20).sum())}
    gas = RES.StoredGas(run, store or meta["scene"]["gas_store"]) if (store or meta["scene"].get("gas_store")) else None
    for e in np.argsort(-vn)[:top]:
        i, k = eid[e], k0[e]
        path = []
        for j in range(max(0, k - path_dumps + 1), k + 1):
            x, v = X[j, i], V[j, i]
            u = gas.field(times[j], "U", 3)[gas.cells(x)[0]] if gas is not None else np.full(3, np.nan)
            rr = float(np.hypot(x[0], x[1]))
            path.append({"t_ms": times[j] * 1e3, "r_mm": rr * 1e3, "z_mm": float(x[2] * 1e3),
                         "region": str(RES.region(p, x[:1], x[1:2], x[2:3])[0]),
                         "speed": float(np.linalg.norm(v)), "gas_speed": float(np.linalg.norm(u)),
                         "v_r": float((v[0] * x[0] + v[1] * x[1]) / max(rr, 1e-12)), "v_z": float(v[2]),
                         "u_r": float((u[0] * x[0] + u[1] * x[1]) / max(rr, 1e-12)), "u_z": float(u[2])})
        res["top"].append({"t_ms": float(et[e] * 1e3), "id": int(i), "vn": float(vn[e]), "vt": float(ev["vt"][pw][e]),
                           "wall": str(names[e]), "r_mm": float(np.hypot(*pos[e, :2]) * 1e3),
                           "z_mm": float(pos[e, 2] * 1e3), "distance_um": float(dist[e] * 1e3),
                           "vn_from_dump": float(vn_dump[e]), "placed": how[e], "path": path})
    res["placed_without_other_collision"] = float(good.mean())
    res["vn_dump_over_log_median_above_10"] = float(np.median(vn_dump[ok] / vn[ok])) if ok.any() else float("nan")
    log(_fmt(res))
    return res


def _fmt(res):
    s = [f"{res['run']}: {res['pw_events']} p-w impacts; centre at touch {res['distance_to_wall_um_median']:.0f} um "
         f"from the nearest wall (median; radius {res['radius_um']:.1f} um; within 25 um of it: "
         f"{100 * res['placed_within_25um_of_R']:.0f} %); |v.n| of the dump / vn of the log above 10 m/s: "
         f"{res['vn_dump_over_log_median_above_10']:.3f} (median)",
         "| wall | impacts | median vn | 99 % | largest | > 10 m/s | > 20 m/s | first (ms) | z 0.3 ms before (> 10 m/s) |",
         "|---|---|---|---|---|---|---|---|---|"]
    for w, b in res["by_wall"].items():
        s.append(f"| {w} | {b['n']} | {b['median']:.2f} | {b['p99']:.1f} | {b['max']:.1f} | {b['above_10']} | "
                 f"{b['above_20']} | {b['first_ms']:.2f} | {b['z_before_above_10_mm']:.2f} |")
    s.append("by time: " + "; ".join(f"{k} {v['n']} (max {v['max']:.1f}, >20: {v['above_20']})"
                                      for k, v in res["by_time"].items()))
    for e in res["top"]:
        s.append(f"t {e['t_ms']:.4f} ms id {e['id']:5d} vn {e['vn']:5.2f} (dump {e['vn_from_dump']:5.2f}) vt {e['vt']:5.2f} "
                 f"{e['wall']:12s} r {e['r_mm']:5.2f} z {e['z_mm']:5.2f} mm d {e['distance_um']:4.0f} um {e['placed']}")
        for q in e["path"]:
            s.append(f"     {q['t_ms']:7.2f} ms {q['region']:8s} r {q['r_mm']:5.2f} z {q['z_mm']:5.2f}  |v| {q['speed']:5.1f} "
                     f"(v_r {q['v_r']:6.1f} v_z {q['v_z']:6.1f})  |u| {q['gas_speed']:6.1f} (u_r {q['u_r']:6.1f} u_z {q['u_z']:6.1f})")
    return "\n".join(s)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--top", type=int, default=20)
    ap.add_argument("--store")
    ap.add_argument("--json")
    a = ap.parse_args(argv)
    if a.top < 0:
        ap.error(f"--top: must be >= 0, got {a.top}")
    out = [analyse(r, a.top, a.store) for r in a.runs]
    if a.json:
        Path(a.json).write_text(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
