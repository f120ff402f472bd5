"""Command line: ``python3 -m tribopost <subcommand> ...`` (thin wrappers over the library)."""
import argparse
import os
import re
import sys
from pathlib import Path

import numpy as np

from . import __version__
from . import analysis as A
from . import disperser, duct
from . import output as O
from .dump import dump_to_hdf5, iter_h5_snapshots, iter_snapshots, pool_snapshots, read_snapshot, _is_hdf5
from .events import read_event_logs
from .units import impact_columns

# the one strict parser of numbers on the command lines is the coupler's (tribocoupler.argtypes,
# which imports nothing of the project): the post-processing depends on the coupler, never back
sys.path.append(str(Path(__file__).resolve().parents[2] / "cfd-coupler"))
from tribocoupler.argtypes import finite  # noqa: E402


class _Parser(argparse.ArgumentParser):
    """Accepts values such as -2.9e-13 (argparse 3.11 takes them for options)."""

    def __init__(self, *a, **kw):
        super().__init__(*a, **kw)
        self._negative_number_matcher = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-inf$")


def _log(msg):
    sys.stdout.write(msg + "\n")


# --------------------------------------------------------------------------- helpers


def _snapshot(path, index, types=None):
    snap = read_snapshot(path, index)
    if types:
        if "type" not in snap:
            raise SystemExit(f"tribopost: {path} has no 'type' column for --types")
        snap = snap.select(np.isin(snap["type"], types))
        if snap.natoms == 0:
            raise SystemExit(f"tribopost: {path}: no particles of types {types} in snapshot {index}")
    return snap


def _spec(tokens, name):
    if tokens is None:
        return None
    try:
        return A.parse_per_type(tokens)
    except ValueError as e:
        raise SystemExit(f"tribopost: {name}: {e}")


def _per_particle(spec, snap, name):
    try:
        return A.per_type_values(spec, snap.get("type"), snap.natoms, name)
    except ValueError as e:
        raise SystemExit(f"tribopost: {e}")


def _n_particles(args, log):
    if args.natoms is not None:
        return args.natoms
    if args.dump:
        ids = set()
        for snap in iter_snapshots(args.dump) if not _is_hdf5(args.dump) else _h5_iter(args.dump):
            ids.update(np.asarray(snap["id"]).tolist())
        return len(ids)
    n = len(log.particle_ids())
    sys.stderr.write(f"tribopost: note: N = {n}, the particles seen in the event log; give --natoms or "
                     "--dump to count particles that never collided\n")
    return n


def _h5_iter(path):
    from .dump import iter_h5_snapshots
    return iter_h5_snapshots(path)


def _out(path):
    d = os.path.dirname(os.path.abspath(path))
    os.makedirs(d, exist_ok=True)
    return path


# --------------------------------------------------------------------------- subcommands


def cmd_dump2h5(args):
    n = dump_to_hdf5(args.dump, _out(args.output), dt=args.dt, progress=args.progress,
                     sort=not args.no_sort, impact_fix=args.fix,
                     compression="gzip" if args.compress else None)
    _log(f"{args.output}: {n} snapshots")


def cmd_info(args):
    import h5py
    if _is_hdf5(args.file):
        with h5py.File(args.file, "r") as h5:
            for k, v in h5.attrs.items():
                _log(f"attr {k} = {v}")

            def show(name, obj):
                if isinstance(obj, h5py.Dataset):
                    _log(f"{name} {obj.shape} {obj.dtype} [{obj.attrs.get('units', '?')}]")
            if "snapshots" in h5:
                for name in ("step", "time", "natoms"):
                    if name in h5:
                        show(name, h5[name])
                names = sorted(h5["snapshots"], key=int)
                _log(f"snapshots: {len(names)}")
                if names:
                    h5["snapshots"][names[0]].visititems(lambda n, o: show(f"snapshots/{names[0]}/{n}", o))
            else:
                h5.visititems(show)
        return
    n, first, last = 0, None, None
    for snap in iter_snapshots(args.file, progress=args.progress):
        first = first or snap
        last = snap
        n += 1
    if not n:
        raise SystemExit(f"tribopost: {args.file}: no snapshot")
    _log(f"{args.file}: {n} snapshots, steps {first.step} .. {last.step}, {last.natoms} atoms in the last")
    for c in last.columns:
        _log(f"  {c} [{last.units[c]}]")


def cmd_charge_pdf(args):
    snap = _snapshot(args.dump, args.snapshot, args.types)
    q = np.asarray(snap["q"], float)
    r = snap.radius()
    quantities = [("q", q, "charge q (pC)", 1e12, "C"),
                  ("sigma", A.surface_charge_density(q, r), r"surface charge density $\sigma = q/\pi d^2$ (pC/mm$^2$)",
                   1e6, "C/m^2")]
    qsat = None
    if args.qsat is not None:
        qsat = _per_particle(_spec(args.qsat, "--qsat"), snap, "--qsat")
    elif args.sigma_sat is not None:
        qsat = A.saturation_charge(r, _per_particle(_spec(args.sigma_sat, "--sigma-sat"), snap, "--sigma-sat"))
    if qsat is not None:
        quantities.append(("q_over_qsat", q / qsat, r"$q/q_{sat}$", 1.0, "1"))
    if args.quantity != "all":
        quantities = [x for x in quantities if x[0] == args.quantity]
        if not quantities:
            raise SystemExit("tribopost: --quantity q_over_qsat needs --qsat or --sigma-sat")
    rows = {"quantity": [], "bin_lo": [], "bin_hi": [], "density": [], "count": []}
    panels = []
    from . import plots
    for name, v, label, scale, unit in quantities:
        edges, dens, counts = A.histogram_pdf(v, args.bins)
        panels.append((label, edges, dens, scale))
        rows["quantity"] += [name] * len(dens)
        rows["bin_lo"] += list(edges[:-1])
        rows["bin_hi"] += list(edges[1:])
        rows["density"] += list(dens)
        rows["count"] += list(counts)
        _log(f"{name}: mean {np.mean(v):.6g} {unit}, std {np.std(v):.6g} {unit}, "
             f"min {np.min(v):.6g}, max {np.max(v):.6g} ({len(v)} particles)")
    plots.charge_pdfs(panels, _out(args.output), args.title)
    csv = O.sibling(args.output, ".csv")
    O.write_table(csv, rows, {"quantity": "", "bin_lo": "quantity", "bin_hi": "quantity",
                              "density": "1/quantity", "count": "1"})
    _log(f"wrote {args.output} and {csv}")


def cmd_charge_to_mass(args):
    from . import plots
    runs, summary = [], {"file": [], "n_particles": [], "total_charge": [], "total_mass": [], "q_over_m": []}
    per = {"file": [], "id": [], "type": [], "q": [], "mass": [], "q_over_m": []}
    for path in args.dumps:
        snap = _snapshot(path, args.snapshot, args.types)
        try:
            m = snap.mass(args.density)
        except KeyError as e:
            raise SystemExit(f"tribopost: {path}: {e.args[0]}")
        q = np.asarray(snap["q"], float)
        sample, pp = A.charge_to_mass(q, m)
        label = os.path.basename(path)
        runs.append((label, pp, sample))
        summary["file"].append(label)
        summary["n_particles"].append(snap.natoms)
        summary["total_charge"].append(q.sum())
        summary["total_mass"].append(m.sum())
        summary["q_over_m"].append(sample)
        per["file"] += [label] * snap.natoms
        per["id"] += list(snap.get("id", np.arange(1, snap.natoms + 1)))
        per["type"] += list(snap.get("type", np.ones(snap.natoms, int)))
        per["q"] += list(q)
        per["mass"] += list(m)
        per["q_over_m"] += list(pp)
        _log(f"{path}: N = {snap.natoms}, total charge {q.sum():.6g} C, mass {m.sum():.6g} kg, "
             f"q/m = {sample:.6g} C/kg ({sample * 1e6:.6g} nC/g)")
    plots.charge_to_mass(runs, _out(args.output), args.bins, args.title)
    csv, pcsv = O.sibling(args.output, ".csv"), O.sibling(args.output, ".csv", "_particles")
    O.write_table(csv, summary, {"file": "", "n_particles": "1", "total_charge": "C", "total_mass": "kg",
                                 "q_over_m": "C/kg"})
    O.write_table(pcsv, per, {"file": "", "id": "1", "type": "1", "q": "C", "mass": "kg", "q_over_m": "C/kg"})
    _log(f"wrote {args.output}, {csv} and {pcsv}")


def cmd_charge_vs_area(args):
    from . import plots
    Q, S, labels = [], [], []
    for path in args.dumps:
        snap = _snapshot(path, args.snapshot, args.types)
        q, a = A.total_charge_and_area(snap["q"], snap.radius(), absolute=not args.signed)
        Q.append(q)
        S.append(a)
        labels.append(os.path.basename(path))
    Q, S = np.array(Q), np.array(S)
    origin = A.linear_fit(S, Q, through_origin=True)
    line = A.linear_fit(S, Q) if len(S) >= 2 and np.ptp(S) > 0 else None
    fit = origin if (args.through_origin or line is None) else line
    plots.charge_vs_area(S, Q, fit, _out(args.output), labels, args.title)
    csv, scsv = O.sibling(args.output, ".csv"), O.sibling(args.output, ".csv", "_fit")
    O.write_table(csv, {"file": labels, "total_area": S, "total_charge": Q},
                  {"file": "", "total_area": "m^2", "total_charge": "C"})
    rows = [("slope_through_origin", origin["slope"], "C/m^2"), ("r2_through_origin", origin["r2"], "1")]
    if line is not None:
        rows += [("slope", line["slope"], "C/m^2"), ("intercept", line["intercept"], "C"), ("r2", line["r2"], "1")]
    O.write_summary(scsv, rows)
    for q, v, u in rows:
        _log(f"{q} = {v:.6g} {u}" + (f" ({v * 1e6:.6g} pC/mm^2)" if u == "C/m^2" else ""))
    _log(f"wrote {args.output}, {csv} and {scsv}")


def cmd_impact_stats(args):
    log = read_event_logs(args.events)
    n = _n_particles(args, log)
    st = A.impact_statistics(log["partner"], log["wall"], log.speed(args.speed), n)
    rows = [(k, v, A.IMPACT_STAT_UNITS[k]) for k, v in st.items()]
    if log.walls:
        w = np.asarray(log["wall"])
        rows += [(f"pw_events_wall_{name}", int(np.sum(w == k)), "1") for k, name in enumerate(log.walls)]
    for q, v, u in rows:
        _log(f"{q:28s} {v:.6g} {u}" if isinstance(v, float) else f"{q:28s} {v} {u}")
    if args.output:
        O.write_summary(_out(args.output), rows)
        _log(f"wrote {args.output}")


def cmd_collisions(args):
    from . import plots
    log = read_event_logs(args.events)
    n = _n_particles(args, log)
    t, pp, pw = A.cumulative_collisions(log["time"], log["partner"], log["wall"], n)
    plots.cumulative_collisions(t, pp, pw, _out(args.output), args.title)
    csv = O.sibling(args.output, ".csv")
    O.write_table(csv, {"time": t, "pp_per_particle": pp, "pw_per_particle": pw},
                  {"time": "s", "pp_per_particle": "1", "pw_per_particle": "1"})
    if len(t):
        _log(f"N = {n}; at t = {t[-1]:.6g} s: {pp[-1]:.6g} p-p and {pw[-1]:.6g} p-w collisions per particle")
    _log(f"wrote {args.output} and {csv}")


def cmd_impact_speed(args):
    from . import plots
    log = read_event_logs(args.events)
    v = log.speed(args.speed)
    t = np.asarray(log["time"])
    cols = {"time": [], "speed": [], "kind": [], "moving_average": []}
    series = []
    for kind, mask, color, label in (("pp", log.is_pp, "tab:blue", "particle-particle"),
                                     ("pw", log.is_pw, "tab:red", "particle-wall")):
        tt, vv = t[mask], v[mask]
        ma = A.moving_average(vv, args.window)
        series.append((label, color, tt, vv, ma))
        cols["time"] += list(tt)
        cols["speed"] += list(vv)
        cols["kind"] += [kind] * len(tt)
        cols["moving_average"] += list(ma)
        if len(vv):
            _log(f"{label}: {len(vv)} impacts, mean {vv.mean():.6g} m/s, max {vv.max():.6g} m/s")
    label = "normal impact speed $v_n$" if args.speed == "vn" else r"impact speed $\sqrt{v_n^2+v_t^2}$"
    plots.impact_speed(series, _out(args.output), label, args.title)
    csv = O.sibling(args.output, ".csv")
    O.write_table(csv, cols, {"time": "s", "speed": "m/s", "kind": "", "moving_average": "m/s"})
    _log(f"wrote {args.output} and {csv}")


def cmd_charge_fit(args):
    from . import plots
    log = read_event_logs(args.events)
    types = radius = None
    if args.dump:
        snap = read_snapshot(args.dump, args.snapshot)
        ids = np.asarray(snap["id"])
        q = np.asarray(snap["q"], float)
        types = snap.get("type")
        radius = snap.radius() if ("radius" in snap or "diameter" in snap) else None
    else:
        ids, q = A.final_charges(log["id"], log["partner"], log["dq"], log["q_before"], log["q_partner_before"])
    if args.qeq is not None:
        spec = _spec(args.qeq, "--qeq")
        try:
            qeq = A.per_type_values(spec, types, len(ids), "--qeq")
        except ValueError as e:
            raise SystemExit(f"tribopost: {e} (give --dump for per-type values)")
    else:
        if radius is None:
            raise SystemExit("tribopost: --sigma-eq needs the particle radii: give --dump")
        sig = _spec(args.sigma_eq, "--sigma-eq")
        qeq = A.saturation_charge(radius, A.per_type_values(sig, types, len(ids), "--sigma-eq"))
    n, s = A.impact_speed_sums(ids, log["id"], log["partner"], log["wall"], log.speed(args.speed), args.impacts)
    y = q / qeq
    try:
        fit = A.fit_saturation(s, y)
    except ValueError as e:
        raise SystemExit(f"tribopost: {e}")
    mean_v = np.divide(s, n, out=np.zeros_like(s), where=n > 0)
    xlabel = {"wall": "p-w impacts", "pair": "p-p impacts", "all": "impacts"}[args.impacts] + \
        r" $\times$ mean impact speed (m/s)"
    plots.charge_fit(s, y, fit, _out(args.output), xlabel, args.title)
    csv, fcsv = O.sibling(args.output, ".csv"), O.sibling(args.output, ".csv", "_fit")
    O.write_table(csv, {"id": ids, "n_impacts": n, "mean_speed": mean_v, "x": s, "q": q, "q_eq": qeq,
                        "q_over_qeq": y},
                  {"id": "1", "n_impacts": "1", "mean_speed": "m/s", "x": "m/s", "q": "C", "q_eq": "C",
                   "q_over_qeq": "1"})
    O.write_summary(fcsv, [("C", fit["C"], "m/s"), ("C_stderr", fit["C_stderr"], "m/s"),
                           ("r2", fit["r2"], "1"), ("n_particles", fit["n"], "1")])
    _log(f"C = {fit['C']:.6g} m/s (+- {fit['C_stderr']:.2g}), R^2 = {fit['r2']:.6g}, {fit['n']} particles")
    _log(f"wrote {args.output}, {csv} and {fcsv}")


def cmd_charge_vs_impacts(args):
    from . import plots
    snap = _snapshot(args.dump, args.snapshot, args.types)
    try:
        pw_col, pp_col = impact_columns(snap.columns, args.fix)
    except ValueError as e:
        raise SystemExit(f"tribopost: {args.dump}: {e}")
    n = np.asarray(snap[pw_col], float)
    npp = np.asarray(snap[pp_col], float)
    q = np.asarray(snap["q"], float)
    types = np.asarray(snap["type"]) if "type" in snap else np.ones(snap.natoms, int)
    if (args.qeq is None) != (args.nc is None):
        raise SystemExit("tribopost: give both --qeq and --nc for the Eq. 27 curve (or neither)")
    cols = {"id": snap.get("id", np.arange(1, snap.natoms + 1)), "type": types, "n_wall": n, "n_pair": npp,
            "q": q}
    units = {"id": "1", "type": "1", "n_wall": "1", "n_pair": "1", "q": "C", "q_model": "C"}
    curves = {}
    qeq_s, nc_s = _spec(args.qeq, "--qeq"), _spec(args.nc, "--nc")
    if qeq_s is not None:
        qeq = _per_particle(qeq_s, snap, "--qeq")
        nc = _per_particle(nc_s, snap, "--nc")
        if np.any(nc <= 0):
            raise SystemExit("tribopost: --nc must be positive")
        cols["q_model"] = A.eq27(n, qeq, nc)
        nn = np.linspace(0, max(n.max(), 1.0) * 1.05, 200)
        for t in np.unique(types):
            m = types == t
            curves[int(t)] = (nn, A.eq27(nn, qeq[m][0], nc[m][0]))
    for t in np.unique(types):
        m = types == t
        line = f"type {t}: {m.sum()} particles, mean wall impacts {n[m].mean():.4g}, mean q {q[m].mean():.6g} C"
        if "q_model" in cols:
            dev = q[m] - cols["q_model"][m]
            line += f", Eq. 27 mean {cols['q_model'][m].mean():.6g} C, rms(q - Eq. 27) {np.sqrt(np.mean(dev ** 2)):.3g} C"
        _log(line)
    plots.charge_vs_impacts(n, q, types, curves, _out(args.output), args.title)
    csv = O.sibling(args.output, ".csv")
    O.write_table(csv, cols, units)
    _log(f"wrote {args.output} and {csv}")


# --------------------------------------------------------------------------- duct paper (Figs. 2-4)


def _pool(path, args, columns):
    try:
        data, idx, _ = pool_snapshots(path, columns, snapshots=args.snapshots, last=args.last, types=args.types)
    except IndexError as e:
        raise SystemExit(f"tribopost: {e}")
    if data[columns[0]].size == 0:
        raise SystemExit(f"tribopost: {path}: no particles in the chosen snapshots")
    return data, idx


def _runs(tokens, fields):
    runs = []
    for t in tokens:
        try:
            r = A.parse_run(t, fields)
            r["images"] = A.parse_images(r["images"])
            r["alpha"] = float(r["alpha"])
            if "mdot" in r:
                r["mdot"] = A.parse_mass_flow(r["mdot"])
        except ValueError as e:
            raise SystemExit(f"tribopost: --run {e}")
        runs.append(r)
    return runs


def _group(runs, key, args, columns):
    """Pool the runs with equal key (repeated runs of one case); returns {key: (data, files, n_snapshots)}."""
    groups = {}
    for r in runs:
        data, idx = _pool(r["dump"], args, columns)
        k = key(r)
        if k in groups:
            old, files, ns = groups[k]
            groups[k] = ({c: np.concatenate([old[c], data[c]]) for c in columns}, files + [r["dump"]], ns + len(idx))
        else:
            groups[k] = (data, [r["dump"]], len(idx))
    return groups


def _box_y(path):
    snap = read_snapshot(path, -1)
    if snap.box is None:
        raise SystemExit(f"tribopost: {path} has no box bounds: give --ylo and --yhi")
    return float(snap.box[1][0]), float(snap.box[1][1])


def cmd_duct_pdfs(args):
    from . import plots
    runs = _runs(args.run, ["alpha", "images", "dump"])
    groups = _group(runs, lambda r: (r["images"], r["alpha"]), args, ["q", "y"])
    ylo, yhi = args.ylo, args.yhi
    if ylo is None or yhi is None:
        blo, bhi = _box_y(runs[0]["dump"])
        ylo = blo if ylo is None else ylo
        yhi = bhi if yhi is None else yhi
    if not yhi > ylo:
        raise SystemExit(f"tribopost: --yhi {yhi} must be above --ylo {ylo}")
    qs = [g[0]["q"] for g in groups.values()]
    include = [0.0] + ([args.qsat] if args.qsat is not None else [])
    try:
        q_edges = A.pdf_edges(qs, args.bins, args.qrange, include=include)
        y_edges = A.pdf_edges([], args.ybins or args.bins, (ylo, yhi))
    except ValueError as e:
        raise SystemExit(f"tribopost: {e}")
    rows, summ, columns = duct.pdf_tables(groups, q_edges, y_edges, ylo, yhi)
    for k, alpha in enumerate(summ["alpha"]):
        onoff, n, ns = summ["images"][k], summ["n_samples"][k], summ["n_snapshots"][k]
        _log(f"alpha {alpha:g}, images {onoff}: {n} samples from {ns} snapshots, "
             f"mean q {summ['mean_q'][k]:.6g} C, std {summ['std_q'][k]:.3g} C, "
             f"{100 * summ['near_plates'][k]:.2f} % within L_y/20 of a plate")
        qout, yout = summ["q_outside"][k], summ["y_outside"][k]
        if qout or yout:
            sys.stderr.write(f"tribopost: warning: alpha {alpha:g}, images {onoff}: {qout} charges and "
                             f"{yout} y positions outside the histogram range (not in the PDF)\n")
    plots.duct_pdfs(columns, _out(args.output), q_edges, y_edges, ylo, args.qsat, args.title)
    csv, rcsv = O.sibling(args.output, ".csv"), O.sibling(args.output, ".csv", "_runs")
    O.write_table(csv, rows, duct.PDF_UNITS)
    O.write_table(rcsv, summ, duct.RUN_UNITS)
    _log(f"y from the lower plate: ylo = {ylo:.6g} m, L_y = {yhi - ylo:.6g} m")
    _log(f"wrote {args.output}, {csv} and {rcsv}")


def cmd_duct_mean_charge(args):
    from . import plots
    runs = _runs(args.run, ["mdot", "alpha", "images", "dump"])
    groups = _group(runs, lambda r: (r["mdot"], r["images"], r["alpha"]), args, ["q"])
    rows, series = duct.mean_charge_table(groups)
    for k, mdot in enumerate(rows["mdot"]):
        _log(f"mdot {mdot:.6g} kg/s, alpha {rows['alpha'][k]:g}, images {rows['images'][k]}: mean q "
             f"{rows['mean_q'][k]:.6g} C (+- {rows['sem_q'][k]:.2g}), {rows['n_samples'][k]} samples from "
             f"{rows['n_snapshots'][k]} snapshots")
    plots.duct_mean_charge(series, _out(args.output), args.title)
    csv = O.sibling(args.output, ".csv")
    O.write_table(csv, rows, duct.MEAN_UNITS)
    _log(f"wrote {args.output} and {csv}")


def _series_snapshots(path, dt):
    """(step, time, {'q','x','y'}) of each snapshot of a dump (text: time = step dt) or dump2h5 file."""
    h5 = _is_hdf5(path)
    if not h5 and dt is None:
        raise SystemExit(f"tribopost: {path} is a text dump: give --dt (or convert it with dump2h5 --dt)")
    out, box = [], None
    for snap in (iter_h5_snapshots(path) if h5 else iter_snapshots(path)):
        t = snap.time if (h5 and snap.time is not None) else (None if dt is None else snap.step * dt)
        if t is None:
            raise SystemExit(f"tribopost: {path} has no snapshot times: give --dt")
        cols = [c for c in ("q", "x", "y", "vx", "vy") if c in snap or c in ("q", "x", "y")]
        if snap.natoms:
            out.append((snap.step, float(t), {c: np.asarray(snap[c], float) for c in cols}))
        else:
            out.append((snap.step, float(t), {c: np.zeros(0) for c in cols}))
        if snap.box is not None:
            box = snap.box
    return out, box


def cmd_duct_series(args):
    from . import plots
    runs = []
    for t in args.run:
        try:
            runs.append(A.parse_run(t, ["label", "dump"]))
        except ValueError as e:
            raise SystemExit(f"tribopost: --run {e}")
    series, ypdfs = {}, []
    tmax = 0.0
    loaded = []
    for r in runs:
        snaps, box = _series_snapshots(r["dump"], args.dt)
        if not snaps:
            raise SystemExit(f"tribopost: {r['dump']}: no snapshot")
        xlim = tuple(args.xlim) if args.xlim else (None if box is None else (float(box[0][0]), float(box[0][1])))
        ylim = tuple(args.ylim) if args.ylim else (None if box is None else (float(box[1][0]), float(box[1][1])))
        if xlim is None or ylim is None:
            raise SystemExit(f"tribopost: {r['dump']} has no box bounds: give --xlim and --ylim")
        if not (xlim[1] > xlim[0] and ylim[1] > ylim[0]):
            raise SystemExit(f"tribopost: empty duct cross-section x {xlim}, y {ylim}")
        series[r["label"]] = duct.time_series(snaps, args.qsat, xlim, ylim, r["label"], args.band)
        tmax = max(tmax, max(s[1] for s in snaps))
        loaded.append((r["label"], snaps, ylim))
    if args.window <= 0 or args.block <= 0 or args.trend_block <= 0:
        raise SystemExit(f"tribopost: --window {args.window}, --block {args.block} and --trend-block "
                         f"{args.trend_block} must be positive (s)")
    # windows of --window from 0; the last one closed, so that a snapshot at its end is in it
    nwin = max(1, int(np.ceil(tmax / args.window - 1e-6)))
    edges = args.window * np.arange(nwin + 1, dtype=float)
    edges[-1] = max(edges[-1], tmax) * (1 + 1e-9) + 1e-15
    wrows, wunits = duct.window_table(series, edges, args.block)
    windows = list(zip(edges[:-1], edges[1:]))
    yrows = {k: [] for k in duct.YPDF_UNITS}
    for label, snaps, ylim in loaded:
        yedges = np.linspace(ylim[0], ylim[1], args.ybins + 1)
        rows, curves = duct.y_pdf_windows(snaps, yedges, windows, ylim[0], label)
        for k in yrows:
            yrows[k] += rows[k]
        ypdfs.append((label, yedges - ylim[0], curves))
    for k, run in enumerate(wrows["run"]):
        if wrows["n_snapshots"][k]:
            _log(f"{run}: t {1e3 * wrows['t_lo'][k]:g}-{1e3 * wrows['t_hi'][k]:g} ms: mean q "
                 f"{wrows['mean_q'][k]:.4g} +- {wrows['mean_q_sem'][k]:.2g} C, at q_sat "
                 f"{100 * wrows['at_qsat'][k]:.2f} %, near q_sat {100 * wrows['near_qsat'][k]:.2f} %, near the plates "
                 f"{100 * wrows['near_plates'][k]:.2f} +- {100 * wrows['near_plates_sem'][k]:.2f} % (inert walls "
                 f"{100 * wrows['near_walls'][k]:.2f} %), <y2>/<x2> - 1 {100 * wrows['y2_x2'][k]:.2f} +- "
                 f"{100 * wrows['y2_x2_sem'][k]:.2f} %, rms v_y {wrows['vy_rms'][k]:.3g} m/s")
    if args.smooth < 0:
        raise SystemExit(f"tribopost: --smooth {args.smooth} must not be negative (s)")
    spacing = min((float(np.median(np.diff(s["time"]))) for s in series.values() if len(s["time"]) > 1), default=0.0)
    nsmooth = max(1, int(round(args.smooth / spacing))) if spacing > 0 else 1
    plots.duct_series(series, _out(args.output), args.qsat, args.title, nsmooth, args.ref_q or ())
    yfig = O.sibling(args.output, ".png", "_ypdf")
    plots.duct_ypdf_windows(ypdfs, yfig, args.title)
    tlo, thi = (args.trend if args.trend else (0.5 * tmax, tmax + 1.0))
    trows = {k: [] for k in duct.TREND_UNITS}
    for run, s in series.items():
        for m in ("mean_q", "near_qsat", "near_plates", "y2_x2"):
            mean, slope, sem, nb = duct.block_trend(s["time"], s[m], tlo, thi, args.trend_block)
            for k, v in (("run", run), ("measure", m), ("t_lo", tlo), ("t_hi", min(thi, tmax)), ("n_blocks", nb),
                         ("mean", mean), ("slope", slope), ("slope_sem", sem)):
                trows[k].append(v)
            if m == "mean_q":
                _log(f"{run}: drift of the mean charge over {1e3 * tlo:g}-{1e3 * min(thi, tmax):g} ms: "
                     f"{slope:.3g} +- {sem:.2g} C/s about {mean:.4g} C ({nb} blocks)")
    allrows = {k: sum((list(s[k]) for s in series.values()), []) for k in duct.SERIES_UNITS}
    csv, wcsv, ycsv, tcsv = (O.sibling(args.output, ".csv", t) for t in ("", "_windows", "_ypdf", "_trend"))
    O.write_table(tcsv, trows, duct.TREND_UNITS)
    O.write_table(csv, allrows, duct.SERIES_UNITS)
    O.write_table(wcsv, wrows, wunits)
    O.write_table(ycsv, yrows, duct.YPDF_UNITS)
    _log(f"wrote {args.output}, {yfig}, {csv}, {wcsv}, {ycsv} and {tcsv}")


def cmd_duct_picture(args):
    from . import plots
    snap = _snapshot(args.dump, args.snapshot, args.types)
    q = np.asarray(snap["q"], float)
    pos = [np.asarray(snap[c], float) for c in ("x", "y", "z")]
    if args.qsat is not None:
        c, clabel = q / args.qsat, r"$q/q_{sat}$"
        vmin, vmax = min(0.0, float(c.min(initial=0.0))), max(1.0, float(c.max(initial=1.0)))
    else:
        c, clabel = q * plots.PC, "charge q (pC)"
        vmin = vmax = None
    vtk = None if args.no_vtk else (args.vtk or O.sibling(args.output, ".vtk"))
    if vtk:
        missing = [k for k in ("vx", "vy", "vz") if k not in snap]
        if "radius" not in snap and "diameter" not in snap:
            missing.append("radius")
        if missing:
            raise SystemExit(f"tribopost: {args.dump}: no column {', '.join(missing)} for the VTK file "
                             "(give --no-vtk for the picture only)")
    plots.duct_picture(*pos, c, _out(args.output), clabel, snap.box, args.ylo, args.yhi, vmin, vmax, args.title,
                       args.cmap)
    _log(f"{args.dump}: step {snap.step}, {snap.natoms} particles, q from {q.min(initial=0):.6g} to "
         f"{q.max(initial=0):.6g} C, mean {q.mean() if q.size else 0:.6g} C")
    if vtk:
        scalars = {"q": q, "radius": snap.radius()}
        if "id" in snap:
            scalars["id"] = np.asarray(snap["id"], np.int64)
        if "type" in snap:
            scalars["type"] = np.asarray(snap["type"], np.int64)
        if args.qsat is not None:
            scalars["q_over_qsat"] = q / args.qsat
        v = np.column_stack([np.asarray(snap[k], float) for k in ("vx", "vy", "vz")])
        O.write_vtk_polydata(_out(vtk), np.column_stack(pos), scalars, {"v": v},
                             f"tribopost duct-picture {os.path.basename(args.dump)} step {snap.step}")
        _log(f"wrote {args.output} and {vtk}")
    else:
        _log(f"wrote {args.output}")


def cmd_disperser_table2(args):
    t = disperser.load_materials(args.materials)
    v = t["charging"]["vref"] if args.speed is None else args.speed
    rows = disperser.table2(t, args.diameter, v)
    _log(disperser.table2_markdown(rows, args.diameter, v))
    if args.output:
        _out(args.output)
        cols = {"material": [r[0] for r in rows], "S_pp": [r[2] for r in rows], "S_pw": [r[3] for r in rows],
                "K_pp": [r[4] for r in rows], "K_pw": [r[5] for r in rows]}
        O.write_table(args.output, cols, {"material": "", "S_pp": "m^2", "S_pw": "m^2", "K_pp": "N/m",
                                          "K_pw": "N/m"})
        _log(f"wrote {args.output}")


# --------------------------------------------------------------------------- parser


def build_parser():
    p = _Parser(prog="python3 -m tribopost",
                description="Post-processing of tribo-electric charging runs (LIGGGHTS dumps, event logs).")
    p.add_argument("--version", action="version", version=f"tribopost {__version__}")
    sub = p.add_subparsers(dest="command", metavar="SUBCOMMAND", required=True)

    def fig(sp):
        sp.add_argument("-o", "--output", required=True, help="PNG file; the numbers go to CSV beside it")
        sp.add_argument("--title", help="figure title")

    def snap(sp):
        sp.add_argument("--snapshot", type=int, default=-1, help="snapshot index, as in a Python list (default -1: last)")
        sp.add_argument("--types", type=int, nargs="+", metavar="T", help="only particles of these types")

    def natoms(sp):
        g = sp.add_mutually_exclusive_group()
        g.add_argument("--natoms", type=int, help="number of particles N in the sample")
        g.add_argument("--dump", help="dump whose distinct particle IDs give N")

    def speed(sp):
        sp.add_argument("--speed", choices=["vn", "total"], default="vn",
                        help="impact speed: vn (normal, default) or total sqrt(vn^2+vt^2)")

    s = sub.add_parser("dump2h5", help="convert a LIGGGHTS custom dump to HDF5")
    s.add_argument("dump")
    s.add_argument("-o", "--output", required=True, help="HDF5 file to write")
    s.add_argument("--dt", type=finite, help="time-step size (s): also store time = step * dt")
    g = s.add_mutually_exclusive_group()
    g.add_argument("--progress", action="store_true", default=None, help="always show the progress bar")
    g.add_argument("--no-progress", dest="progress", action="store_false", help="never show it")
    s.add_argument("--no-sort", action="store_true", help="keep the dump's particle order (default: sort by id)")
    s.add_argument("--fix", help="ID of the charging fix (its columns [1], [2] are impact counts); default: detected")
    s.add_argument("--compress", action="store_true", help="gzip-compress the datasets")
    s.set_defaults(func=cmd_dump2h5)

    s = sub.add_parser("info", help="summary of a dump, dump2h5 or event-log file")
    s.add_argument("file")
    s.add_argument("--progress", action="store_true", default=None)
    s.set_defaults(func=cmd_info)

    s = sub.add_parser("charge-pdf", help="PDFs of q, sigma = q/(pi d^2) and q/q_sat")
    s.add_argument("dump")
    snap(s)
    s.add_argument("--bins", type=int, default=30)
    g = s.add_mutually_exclusive_group()
    g.add_argument("--qsat", nargs="+", metavar="[T:]Q", help="saturation charge (C), or per type T:Q")
    g.add_argument("--sigma-sat", nargs="+", metavar="[T:]S", help="saturation charge density (C/m^2): q_sat = S pi d^2")
    s.add_argument("--quantity", choices=["all", "q", "sigma", "q_over_qsat"], default="all")
    fig(s)
    s.set_defaults(func=cmd_charge_pdf)

    s = sub.add_parser("charge-to-mass", help="charge-to-mass ratio of samples and of each particle")
    s.add_argument("dumps", nargs="+")
    snap(s)
    s.add_argument("--density", type=finite, help="particle density (kg/m^3) when the dump has no mass column")
    s.add_argument("--bins", type=int, default=30)
    fig(s)
    s.set_defaults(func=cmd_charge_to_mass)

    s = sub.add_parser("charge-vs-area", help="total charge against total surface area, with the slope (Fig. 9b)")
    s.add_argument("dumps", nargs="+", help="one dump per run")
    snap(s)
    s.add_argument("--signed", action="store_true", help="signed total charge (default: absolute value)")
    s.add_argument("--through-origin", action="store_true", help="plot the fit through the origin")
    fig(s)
    s.set_defaults(func=cmd_charge_vs_area)

    s = sub.add_parser("impact-stats", help="impact statistics from an event log (Table 4)")
    s.add_argument("events", nargs="+")
    natoms(s)
    speed(s)
    s.add_argument("-o", "--output", help="CSV file (quantity,value,units)")
    s.set_defaults(func=cmd_impact_stats)

    s = sub.add_parser("collisions", help="cumulative collisions per particle against time (Fig. 5)")
    s.add_argument("events", nargs="+")
    natoms(s)
    fig(s)
    s.set_defaults(func=cmd_collisions)

    s = sub.add_parser("impact-speed", help="impact speed against time with moving average (Fig. 6)")
    s.add_argument("events", nargs="+")
    speed(s)
    s.add_argument("--window", type=int, default=101, help="moving-average window, in events (default 101)")
    fig(s)
    s.set_defaults(func=cmd_impact_speed)

    s = sub.add_parser("charge-fit", help="q/q_eq against impacts x mean speed, fit 1 - exp(-x/C) (Fig. 11)")
    s.add_argument("events", nargs="+")
    g = s.add_mutually_exclusive_group(required=True)
    g.add_argument("--qeq", nargs="+", metavar="[T:]Q", help="equilibrium charge (C), or per type T:Q (needs --dump)")
    g.add_argument("--sigma-eq", nargs="+", metavar="[T:]S", help="equilibrium charge density (C/m^2); needs --dump")
    s.add_argument("--dump", help="final charges, types and radii from this dump (default: charges from the log)")
    s.add_argument("--snapshot", type=int, default=-1, help="snapshot of --dump (default -1: last)")
    s.add_argument("--impacts", choices=["wall", "pair", "all"], default="wall",
                   help="impacts counted in x (default wall)")
    speed(s)
    fig(s)
    s.set_defaults(func=cmd_charge_fit)

    s = sub.add_parser("charge-vs-impacts", help="charge of each particle against its wall impacts, with Eq. 27")
    s.add_argument("dump")
    snap(s)
    s.add_argument("--qeq", nargs="+", metavar="[T:]Q", help="equilibrium charge q_eq (C), or per type T:Q")
    s.add_argument("--nc", nargs="+", metavar="[T:]N", help="characteristic number of impacts n_c, or per type T:N")
    s.add_argument("--fix", help="ID of the charging fix (default: the fix with columns f_ID[1] and f_ID[2])")
    fig(s)
    s.set_defaults(func=cmd_charge_vs_impacts)
    def pool(sp):
        g = sp.add_mutually_exclusive_group()
        g.add_argument("--snapshots", type=int, nargs="+", metavar="K",
                       help="pool these snapshots, indices as in a Python list")
        g.add_argument("--last", type=int, metavar="N", help="pool the last N snapshots (default 1)")
        sp.add_argument("--types", type=int, nargs="+", metavar="T", help="only particles of these types")

    s = sub.add_parser("duct-pdfs", help="PDFs of charge and y position per alpha, without/with images (duct Figs. 2, 3)")
    s.add_argument("--run", nargs="+", action="extend", required=True, metavar="ALPHA:IMAGES:DUMP",
                   help="one run: charging efficiency alpha, images on|off, dump")
    pool(s)
    s.add_argument("--ylo", type=finite, help="lower plate y (m); default: the dump's lower y box bound")
    s.add_argument("--yhi", type=finite, help="upper plate y (m); default: the dump's upper y box bound")
    s.add_argument("--qsat", type=finite, help="saturation charge (C): marked, and the charge axis spans 0..q_sat")
    s.add_argument("--qrange", type=finite, nargs=2, metavar=("LO", "HI"), help="charge histogram range (C)")
    s.add_argument("--bins", type=int, default=30, help="bins of the charge (and y) histograms (default 30)")
    s.add_argument("--ybins", type=int, help="bins of the y histogram (default: --bins)")
    fig(s)
    s.set_defaults(func=cmd_duct_pdfs)

    s = sub.add_parser("duct-mean-charge", help="mean charge per particle against alpha per mass flow rate (duct Fig. 4)")
    s.add_argument("--run", nargs="+", action="extend", required=True, metavar="MDOT:ALPHA:IMAGES:DUMP",
                   help="one run: mass flow rate (kg/s, or with unit: 10mg/s), alpha, images on|off, dump")
    pool(s)
    fig(s)
    s.set_defaults(func=cmd_duct_mean_charge)

    s = sub.add_parser("duct-series", help="mean charge, fraction at q_sat, near-plate fraction and y PDF against "
                       "time of duct runs (issue 15)")
    s.add_argument("--run", nargs="+", action="extend", required=True, metavar="LABEL:DUMP",
                   help="one run: its label and its dump2h5 file (or text dump with --dt)")
    s.add_argument("--qsat", type=finite, required=True, help="saturation charge (C)")
    s.add_argument("--dt", type=finite, help="DEM step (s) of text dumps (dump2h5 files carry their times)")
    s.add_argument("--xlim", type=finite, nargs=2, metavar=("LO", "HI"), help="inert walls x (m); default: the box")
    s.add_argument("--ylim", type=finite, nargs=2, metavar=("LO", "HI"), help="plates y (m); default: the box")
    s.add_argument("--band", type=finite, default=0.05, help="near a plate/wall: within BAND L (default 0.05)")
    s.add_argument("--window", type=finite, default=5e-3, help="window of the averages and y PDFs (s, default 5e-3)")
    s.add_argument("--block", type=finite, default=1e-3,
                   help="block of the standard errors (s, default 1e-3: longer than the snapshots' correlation)")
    s.add_argument("--ybins", type=int, default=20, help="bins of the y PDFs (default 20)")
    s.add_argument("--trend", type=finite, nargs=2, metavar=("LO", "HI"),
                   help="interval of the drift fits (s; default: the second half of the longest run)")
    s.add_argument("--trend-block", type=finite, default=2e-3, help="block of the drift fits (s, default 2e-3)")
    s.add_argument("--smooth", type=finite, default=0.0,
                   help="figure only: moving average over this time (s, default 0: the snapshots as they are)")
    s.add_argument("--ref-q", type=finite, nargs="+", metavar="Q",
                   help="figure only: reference mean charges (C) drawn dotted (e.g. the paper's)")
    fig(s)
    s.set_defaults(func=cmd_duct_series)

    s = sub.add_parser("duct-picture", help="particles in the duct coloured by charge (PNG) and a VTK file")
    s.add_argument("dump")
    snap(s)
    s.add_argument("--qsat", type=finite, help="saturation charge (C): colour by q/q_sat (default: q in pC)")
    s.add_argument("--ylo", type=finite, help="lower plate y (m), drawn as a line")
    s.add_argument("--yhi", type=finite, help="upper plate y (m), drawn as a line")
    s.add_argument("--cmap", default="viridis", help="matplotlib colour map (default viridis)")
    g = s.add_mutually_exclusive_group()
    g.add_argument("--vtk", help="legacy-VTK file to write (default: FIG.vtk beside the PNG)")
    g.add_argument("--no-vtk", action="store_true", help="write no VTK file")
    fig(s)
    s.set_defaults(func=cmd_duct_picture)

    s = sub.add_parser("disperser-table2", help="Table 2 of the disperser paper: Hertz-matched stiffness and "
                       "contact areas (Eqs. 20-22) from the materials table")
    s.add_argument("--materials", help="materials table (default inputs/disperser/materials.toml)")
    s.add_argument("--diameter", type=finite, default=109e-6, help="particle diameter, m (default 109e-6)")
    s.add_argument("--speed", type=finite, help="impact speed, m/s (default: the table's vref, 10)")
    s.add_argument("-o", "--output", help="CSV file of the table (SI units)")
    s.set_defaults(func=cmd_disperser_table2)
    return p


def main(argv=None):
    args = build_parser().parse_args(argv)
    try:
        args.func(args)
    except (OSError, ValueError, KeyError) as e:
        msg = e.args[0] if isinstance(e, KeyError) and e.args else e
        sys.stderr.write(f"tribopost {args.command}: error: {msg}\n")
        return 1
    return 0
