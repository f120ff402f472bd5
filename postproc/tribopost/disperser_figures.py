"""The disperser paper's figures and tables from runs of inputs/disperser/scene.py.

A run folder holds scene.json (the parameters, N, q_eq), events.h5 (the charging fix's event log),
dump.disperser (the particles every dump interval) and exits.txt* (fix massflow/mesh).  The
analyses are plain functions on arrays (tested in tests/test_postproc_disperser.py on hand-made
data); `all_figures` makes, for the runs given:

  fig5_collisions_RUN.png    cumulative p-p and p-w collisions per particle against time (Fig. 5)
  fig7_inside.png            fraction of the particles still inside against time (Fig. 7)
  fig8_charge.png            cumulative |charge| against time with N q_eq (Fig. 8)
  fig9a_charge_to_mass.png   |charge|/mass of the sample against its bulk volume, one line per
                             material and size (Fig. 9a; drawn when the runs have two volumes)
  fig9a_charge_to_mass.csv   its points with Table 5's fit (C, R^2) and the impacts per particle
                             of Fig. 5a, per run
  fig9b_charge_vs_area.png   total |charge| against total surface area, slope per material (Fig. 9b)
  fig11_charge_fit_RUN.png   q/q_eq against impacts x mean impact speed, 1 - exp(-x/C) (Fig. 11)
  table4_6.csv               impacts per particle and impact speeds p-p, p-w (Tables 4, 6), the
                             fit of Table 5, charge fractions, conservation checks, per run
  pp_off.csv                 the effect of switching particle-particle charging off (section 4.5)
  picture_RUN.png + particles_RUN_K.vtk   the particles in the capsule coloured by charge
  (ParaView: the .vtk series and the STL walls of the run folder)

SI units in the CSV files; the figures in ms, pC, mm^2.
"""
import glob
import json
from pathlib import Path

import numpy as np

from . import analysis as A
from . import output as O
from .dump import iter_snapshots
from .events import read_event_log

# --------------------------------------------------------------------------- analyses


def cumulative_wall_charge(time, wall, dq):
    """(t, Q): the charge of the sample (all particles, inside or gone) after each particle-wall
    event, Q(t) = -sum of dq over wall events up to t (pair events conserve the particles' total;
    dq is the charge moved from the particle to the wall)."""
    time, wall, dq = np.asarray(time, float), np.asarray(wall), np.asarray(dq, float)
    sel = wall >= 0
    order = np.argsort(time[sel], kind="stable")
    return time[sel][order], -np.cumsum(dq[sel][order])


def fraction_inside(steps, counts, n0):
    """(steps, fraction): particles still inside / particles inserted."""
    return np.asarray(steps), np.asarray(counts, float) / float(n0)


def final_sample_charges(ids, event_id, partner, dq, q_before, q_partner_before):
    """The charge of each particle of `ids` after its last event (0 without events): the charge
    a particle takes into the Faraday cup when it leaves (the paper's 'last recorded value')."""
    who, q = A.final_charges(event_id, partner, dq, q_before, q_partner_before)
    out = np.zeros(len(ids))
    pos = np.searchsorted(who, ids)
    ok = (pos < len(who)) & (who[np.clip(pos, 0, max(len(who) - 1, 0))] == ids) if len(who) else \
        np.zeros(len(ids), bool)
    out[ok] = q[pos[ok]]
    return out


def charge_fit_points(ids, q_final, q_eq, event_id, partner, wall, speed):
    """(x, y) of Fig. 11: x = wall impacts x their mean normal speed (the sum of the speeds, m/s),
    y = q_final/q_eq, for every particle with at least one wall impact."""
    n, s = A.impact_speed_sums(ids, event_id, partner, wall, speed, impacts="wall")
    ok = n > 0
    return s[ok], np.asarray(q_final)[ok] / q_eq


def sample_charge_to_mass(q_sample, n, diameter, density):
    """|Q| / (N rho pi d^3/6): the charge-to-mass ratio of a sample of N spheres (C/kg; Fig. 9a)."""
    return abs(q_sample) / (n * density * np.pi / 6 * diameter ** 3)


def by_volume(rows):
    """Fig. 9a's lines: {(material, diameter): rows sorted by sample volume} for the rows of
    Run.summary() with particle-particle charging on (one row per volume: the first given)."""
    lines = {}
    for row in rows:
        if row["pair_charging"] != "yes":
            continue
        line = lines.setdefault((row["material"], row["diameter"]), {})
        line.setdefault(row["volume_mm3"], row)
    return {k: [v[x] for x in sorted(v)] for k, v in sorted(lines.items())}


def charge_vs_area_fits(rows):
    """Fig. 9b: {material: (least-squares line, line through the origin, number of runs)} of |sample charge|
    against the sample's surface area, over the runs of `rows` with particle-particle charging,
    for each material with two or more distinct areas (the paper's slope is glass's; materials
    are never fitted together)."""
    on = [row for row in rows if row["pair_charging"] == "yes"]
    fits = {}
    for m in sorted({row["material"] for row in on}):
        mine = [row for row in on if row["material"] == m]
        if len({row["surface_area"] for row in mine}) < 2:
            continue
        area = np.array([row["surface_area"] for row in mine])
        q = np.array([row["abs_q_sample"] for row in mine])
        fits[m] = (A.linear_fit(area, q), A.linear_fit(area, q, through_origin=True), len(mine))
    return fits


def pp_off_effect(q_on, q_off):
    """Relative change of the final total charge when particle-particle charging is off,
    (Q_off - Q_on)/Q_on (the paper: < 0.8 %)."""
    return (q_off - q_on) / q_on


# --------------------------------------------------------------------------- one run


class Run:
    """A scene.py run folder, read; `t_end` (s of the pulse): only what happened up to then (the
    events, the snapshots and the particles that left), to compare runs of different lengths at
    one time."""

    def __init__(self, folder, t_end=None):
        self.dir = Path(folder)
        meta = json.loads((self.dir / "scene.json").read_text())
        self.meta = meta
        self.scene = meta["scene"]
        self.n = int(meta["n_particles"])
        self.q_eq = float(meta["q_eq"])
        self.d = float(self.scene["diameter"])
        self.dt = float(self.scene["dt"])
        self.name = self.dir.name          # the run folder's name (unique among the runs given)
        self.log = read_event_log(self.dir / "events.h5")
        self.t_end = t_end
        if t_end is not None:
            keep = self.log["time"] <= t_end + 0.5 * self.dt
            self.log.data = {k: v[keep] for k, v in self.log.data.items()}
        self.steps, self.counts, self.snaps = [], [], []
        for snap in iter_snapshots(self.dir / "dump.disperser"):
            if t_end is not None and snap.step * self.dt > t_end + 0.5 * self.dt:
                break
            self.steps.append(int(snap.step))
            self.counts.append(snap.natoms)
            self.snaps.append(snap)
        self.steps = np.array(self.steps)
        self.ids = np.arange(1, self.n + 1)
        L = self.log
        self.q_final = final_sample_charges(self.ids, L["id"], L["partner"], L["dq"], L["q_before"],
                                            L["q_partner_before"])
        self.exits = self._exits()

    def _exits(self):
        """Particles counted by fix massflow/mesh (one file per rank): ids and times."""
        ids = []
        for f in sorted(glob.glob(str(self.dir / "exits.txt*"))):
            for line in Path(f).read_text().splitlines():
                tok = line.split()
                if tok and not tok[0].startswith("#") and (
                        self.t_end is None or float(tok[1]) <= self.t_end + 0.5 * self.dt):
                    ids.append(int(float(tok[0])))
        return np.array(sorted(ids), dtype=np.int64)

    def summary(self):
        """Numbers of the run: Tables 4 and 6, Fig. 8's fraction of N q_eq, Fig. 9b's point,
        Table 5's fit and the balances of the CI test."""
        L = self.log
        st = A.impact_statistics(L["partner"], L["wall"], L["vn"], self.n)
        last = self.snaps[-1]
        Q = float(self.q_final.sum())
        area = self.n * np.pi * self.d ** 2
        x, y = charge_fit_points(self.ids, self.q_final, self.q_eq, L["id"], L["partner"], L["wall"], L["vn"])
        try:
            fit = A.fit_saturation(x, y)
        except (ValueError, RuntimeError):
            fit = {"C": float("nan"), "r2": float("nan"), "C_stderr": float("nan"), "n": int(len(x))}
        inside = set(np.asarray(last["id"]).tolist())
        gone = np.array([i for i in self.ids if i not in inside])
        q_walls_received = float(L["dq"][L["wall"] >= 0].sum())
        row = dict(st)
        row.update({
            "run": self.name, "material": self.scene["material"], "diameter": self.d,
            "volume_mm3": float(self.scene["volume"]), "pair_charging": self.scene["pair"],
            "kscale": float(self.scene.get("kscale", 1.0)), "dt": self.dt, "area_model": self.scene["area"],
            "time_end": float(self.steps[-1] * self.dt),
            "inside_end": int(last.natoms), "left_outlet": int(len(self.exits)),
            "q_sample": Q, "abs_q_sample": abs(Q), "n_q_eq": self.n * self.q_eq,
            "fraction_of_n_q_eq": Q / (self.n * self.q_eq), "surface_area": area,
            "sigma": abs(Q) / area,
            "q_over_m": sample_charge_to_mass(Q, self.n, self.d, float(self.meta["vars"]["rho_p"])),
            "q_inside": float(np.sum(last["q"])), "q_left": float(self.q_final[gone - 1].sum()) if len(gone) else 0.0,
            "q_walls_received": q_walls_received,
            "fit_C": fit["C"], "fit_r2": fit["r2"], "fit_n": fit["n"],
            "max_abs_q_over_q_eq": float(np.max(np.abs(self.q_final)) / abs(self.q_eq)),
        })
        return row


UNITS = {"diameter": "m", "volume_mm3": "mm^3", "time_end": "s", "q_sample": "C", "abs_q_sample": "C",
         "n_q_eq": "C", "surface_area": "m^2", "sigma": "C/m^2", "q_over_m": "C/kg", "q_inside": "C",
         "q_left": "C", "q_walls_received": "C", "fit_C": "m/s", "fraction_of_n_q_eq": "1",
         "max_abs_q_over_q_eq": "1", "fit_r2": "1", "fit_n": "1", "inside_end": "1", "left_outlet": "1",
         "run": "", "material": "", "pair_charging": "", "kscale": "1", "dt": "s", "area_model": "",
         **A.IMPACT_STAT_UNITS}


# --------------------------------------------------------------------------- figures


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def picture(run, path, snapshot=None, vtk_dir=None):
    """The particles in the device coloured by q/q_eq (at 3 ms unless `snapshot`): a top view and a
    side view (PNG), and
    every dump snapshot as legacy VTK (ParaView: open the series with the run's STL walls)."""
    plt = _plt()
    if snapshot is None:   # the snapshot nearest to 3 ms: the particles over the capsule and in the duct
        snapshot = int(np.argmin(np.abs(run.steps * run.dt - 3e-3)))
    s = run.snaps[snapshot]
    x, y, z, q = (np.asarray(s[c]) for c in ("x", "y", "z", "q"))
    c = q / run.q_eq
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4.5))
    for ax, (u, v, lu, lv) in ((a1, (x, y, "x", "y")), (a2, (x, z, "x", "z"))):
        sc = ax.scatter(u * 1e3, v * 1e3, c=c, s=4, cmap="viridis", vmin=0, vmax=max(float(c.max()), 1e-3))
        ax.set_xlabel(f"{lu} (mm)")
        ax.set_ylabel(f"{lv} (mm)")
        ax.set_aspect("equal")
    t = run.steps[snapshot] * run.dt
    a1.set_title(f"top view, t = {t * 1e3:.2f} ms")
    a2.set_title("side view")
    fig.colorbar(sc, ax=[a1, a2], label=r"$q/q_{eq}$")
    fig.savefig(path, dpi=130)
    plt.close(fig)
    if vtk_dir is not None:
        for k, sn in enumerate(run.snaps):
            pts = np.column_stack([sn["x"], sn["y"], sn["z"]])
            O.write_vtk_polydata(Path(vtk_dir) / f"particles_{run.name}_{k:04d}.vtk", pts,
                                 scalars={"q": np.asarray(sn["q"]), "q_over_q_eq": np.asarray(sn["q"]) / run.q_eq,
                                          "id": np.asarray(sn["id"]).astype(np.int64)},
                                 vectors={"v": np.column_stack([sn["vx"], sn["vy"], sn["vz"]])},
                                 title=f"{run.name} step {sn.step}")
    return path


def all_figures(folders, out, log=print, t_end=None):
    """Every figure and table of the module docstring for the runs in `folders` (up to `t_end`
    s of the pulse if given: Run's t_end)."""
    from . import plots
    plt = _plt()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    runs = [Run(f, t_end) for f in folders]
    rows = []
    f7, a7 = plt.subplots(figsize=(5.5, 4))
    f8, a8 = plt.subplots(figsize=(5.5, 4))
    for r in runs:
        L = r.log
        t, pp, pw = A.cumulative_collisions(L["time"], L["partner"], L["wall"], r.n)
        plots.cumulative_collisions(t, pp, pw, out / f"fig5_collisions_{r.name}.png", title=r.name)
        O.write_table(out / f"fig5_collisions_{r.name}.csv", {"time": t, "pp_per_particle": pp,
                                                              "pw_per_particle": pw},
                      {"time": "s", "pp_per_particle": "1", "pw_per_particle": "1"})
        st, fr = fraction_inside(r.steps, r.counts, r.n)
        a7.plot(st * r.dt * 1e3, 100 * fr, label=f"{r.name} ({r.n})")
        tq, Q = cumulative_wall_charge(L["time"], L["wall"], L["dq"])
        l8, = a8.plot(tq * 1e3, np.abs(Q) * 1e12, label=r.name)
        a8.axhline(abs(r.n * r.q_eq) * 1e12, ls="--", color=l8.get_color(), lw=0.8)
        O.write_table(out / f"fig8_charge_{r.name}.csv", {"time": tq, "q_sample": Q}, {"time": "s", "q_sample": "C"})
        row = r.summary()
        rows.append(row)
        x, y = charge_fit_points(r.ids, r.q_final, r.q_eq, L["id"], L["partner"], L["wall"], L["vn"])
        if np.isfinite(row["fit_C"]):
            plots.charge_fit(x, y, {"C": row["fit_C"], "r2": row["fit_r2"]}, out / f"fig11_charge_fit_{r.name}.png",
                             "wall impacts x mean normal impact speed (m/s)", title=r.name)
        picture(r, out / f"picture_{r.name}.png", vtk_dir=out)
        log(f"{r.name}: {row['fraction_of_n_q_eq'] * 100:.1f} % of N q_eq, sigma {row['sigma'] * 1e6:.3g} pC/mm^2, "
            f"{row['pw_impacts_per_particle']:.1f} p-w and {row['pp_impacts_per_particle']:.1f} p-p impacts per "
            f"particle, {row['inside_end']} of {r.n} inside at {row['time_end'] * 1e3:.2f} ms")
    a7.set_xlabel("time (ms)")
    a7.set_ylabel("particles inside (%)")
    a7.legend(fontsize="small")
    f7.tight_layout()
    f7.savefig(out / "fig7_inside.png", dpi=130)
    a8.set_xlabel("time (ms)")
    a8.set_ylabel("|total charge| (pC); dashed: N |q_eq|")
    a8.legend(fontsize="small")
    f8.tight_layout()
    f8.savefig(out / "fig8_charge.png", dpi=130)
    plt.close("all")
    cols = {k: [row[k] for row in rows] for k in rows[0]}
    O.write_table(out / "table4_6.csv", cols, UNITS)
    # Fig. 9b: the runs with particle-particle charging; one line per material with two or more
    # sample areas (the paper's 6.85 pC/mm^2 is glass's: materials are never fitted together)
    on = [row for row in rows if row["pair_charging"] == "yes"]
    fits, summary = [], []
    for m, (fit, fit0, n) in charge_vs_area_fits(rows).items():
        fits.append((m, fit))
        summary += [(f"{m}_slope", fit["slope"], "C/m^2"), (f"{m}_intercept", fit["intercept"], "C"),
                    (f"{m}_r2", fit["r2"], "1"), (f"{m}_slope_through_origin", fit0["slope"], "C/m^2"),
                    (f"{m}_r2_through_origin", fit0["r2"], "1"),
                    (f"{m}_points", n, "1")]
    if fits:
        plots.charge_vs_area([row["surface_area"] for row in on], [row["abs_q_sample"] for row in on], fits,
                             out / "fig9b_charge_vs_area.png", labels=[row["run"] for row in on])
        O.write_table(out / "fig9b_charge_vs_area.csv", {"run": [row["run"] for row in on],
                                                         "material": [row["material"] for row in on],
                                                         "surface_area": [row["surface_area"] for row in on],
                                                         "abs_q_sample": [row["abs_q_sample"] for row in on]}, UNITS)
        O.write_summary(out / "fig9b_charge_vs_area_fit.csv", summary)
    # Fig. 9a (with Table 5 and Fig. 5a per volume): the lines with two or more volumes
    lines = {k: v for k, v in by_volume(rows).items() if len(v) >= 2}
    if lines:
        plots.charge_to_mass_vs_volume(
            [(f"{m} {d * 1e6:g} um", [r["volume_mm3"] for r in v], [r["q_over_m"] for r in v])
             for (m, d), v in lines.items()], out / "fig9a_charge_to_mass.png")
        keys = ("run", "material", "diameter", "volume_mm3", "n_particles", "q_over_m", "fraction_of_n_q_eq", "sigma",
                "fit_C", "fit_r2", "fit_n", "pp_impacts_per_particle", "pw_impacts_per_particle", "time_end",
                "inside_end")
        sel = [r for v in lines.values() for r in v]
        O.write_table(out / "fig9a_charge_to_mass.csv", {k: [r[k] for r in sel] for k in keys}, UNITS)
    # section 4.5: pairs of runs that differ only in particle-particle charging
    pairs = {"run": [], "q_on": [], "q_off": [], "relative_change": []}
    for a in on:
        for b in rows:
            if b["pair_charging"] == "no" and all(a[k] == b[k] for k in ("material", "diameter", "volume_mm3",
                                                                            "kscale", "dt", "area_model")):
                pairs["run"].append(a["run"])
                pairs["q_on"].append(a["q_sample"])
                pairs["q_off"].append(b["q_sample"])
                pairs["relative_change"].append(pp_off_effect(a["q_sample"], b["q_sample"]))
    if pairs["run"]:
        O.write_table(out / "pp_off.csv", pairs, {"run": "", "q_on": "C", "q_off": "C", "relative_change": "1"})
    return rows
