#!/usr/bin/env python3
"""Mesh convergence of the disperser's compressible pulse (gas only, no particles).

    inputs/disperser/mesh_convergence.py OUT [--meshes M1 M2 M3] [--time 2.4e-3] [--window 1.4e-3 2.4e-3]
                                             [--csv docs/disperser/gas-mesh-convergence.csv]

For each mesh of MESHES: `scene.py gas-store OUT/NAME` (the coupled pulse's gas alone, the
snappy mesh of the geometry's cell-size parameters, the first --time s of the pulse), then from
the run's own function objects and written fields:

* the capsule pressure: the volume mean of p over the capsule's cells outside the lip
  (0 < z < h_centre, r_well + 2 r_lip < r < r_capsule: the jet's stagnation point on the well
  and its turn over the lip are not in it, whatever r_inlet < r_well; the rows before session 10
  used r > 2 r_inlet, which reached into the well (r > 2 mm) at the previous r_inlet of 1 mm and is
  this region's inner edge (4 mm) at the current 2 mm);
* the impinging jet: the inlet's area-averaged speed (function object `inletU`, every step), and
  the volume mean of |U| over the nozzle's cells (r < r_inlet, h_centre < z < z_inlet);
* the holes that carry gas (disperser_gasmesh.hole_flow: a hole's mass flux at least a fifth of
  the mean hole's; on the coarse meshes snappyHexMesh leaves the 8 holes off the x and y axes
  closed);
* the hole jets: the volume mean of |U| over the cells of the holes' throat half
  (-t_base < z < -t_base/2, within d_hole_bottom/2 + (d_top - d_bottom)/4 of a hole axis);
* the mass flow: the inlet's mass flux (function object `inletFlux`);
* the gas mass balance: in - out - (change of the gas mass), as a fraction of the inflow;

each averaged over --window (stored fields: every written time in it; function objects: every
step in it), against design_estimates().  Prints a Markdown table and writes the CSV.
"""
import argparse
import csv
import json
import re
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent.parent / "cfd-coupler"))
import disperser_geometry as G      # noqa: E402
import disperser_gasmesh as GM      # noqa: E402
from tribocoupler import foamfield as FF  # noqa: E402
from tribocoupler.foamlog import solver_cpu  # noqa: E402
sys.path.insert(0, str(HERE.parent.parent / "postproc"))
from tribocoupler.argtypes import finite  # noqa: E402

# the CI's coarse mesh (tests/test_disperser_coupled.py) and two refinements of it: background cells
# (geom.cell) and the level of the holes' ring and the nozzle cylinder (geom.hole_level), the
# refined regions as small as the CI's; the gas step keeps the largest Courant number of the CI's
# (4 us in 0.55 mm cells) roughly constant; the ring's and the jet's widths are the defaults' (the
# mouths' radius and the nozzle's: the previous geometry's table on the page used 0.75 and 1.0 mm)
RING = ["geom.ring_above=0.1", "geom.ring_below=0.1"]
STL = ["geom.stl_size=1.2", "geom.stl_curvature=12"]
MESHES = {   # named by the refined cell size (holes and nozzle), mm
    "h0.55": ["geom.cell=1.1", "geom.hole_level=1", "cfd_dt=4e-6"],     # the CI's: 1.8 cells across the throat
    "h0.4": ["geom.cell=0.8", "geom.hole_level=1", "cfd_dt=2.5e-6"],    # 2.5 cells
    "h0.275": ["geom.cell=1.1", "geom.hole_level=2", "cfd_dt=2e-6"],    # 3.6 cells
    "h0.2": ["geom.cell=0.8", "geom.hole_level=2", "cfd_dt=2e-6"],      # 5 cells
    "h0.1": ["geom.cell=0.8", "geom.hole_level=3", "cfd_dt=1e-6"],      # 10 cells (not run: ~1 h of CPU)
}


def sets_of(name, t_end):
    return (["gas_model=coupled", "interval=2e-5", "gas_write=1e-4", f"pulse_time={t_end!r}", "timeout=3000"]
            + STL + RING + MESHES[name])


def fo(case, name):
    f = sorted((case / "postProcessing" / name / "0").glob("*.dat"))[0]
    rows = [ln.replace("(", " ").replace(")", " ").split() for ln in f.read_text().splitlines()
            if ln.strip() and not ln.startswith("#")]
    return np.array(rows, dtype=float)


def regions(C, p):
    """Boolean masks of the capsule, nozzle and hole-throat cells (C in m): the capsule outside the
    lip (0 < z < h_centre, r_well + 2 r_lip < r < r_capsule; Params keep r_inlet < r_well, so the
    jet's stagnation point is never in it), the nozzle (r < r_inlet, h_centre < z < z_inlet), the
    throat half of the holes."""
    x, y, z = (C[:, i] * 1e3 for i in range(3))
    r = np.hypot(x, y)
    capsule = (z > 0) & (z < p.h_centre) & (r > p.r_well + 2 * p.r_lip) & (r < p.r_capsule)
    nozzle = (r < p.r_inlet) & (z > p.h_centre) & (z < p.z_inlet)
    rh = p.d_hole_bottom / 2 + (p.d_hole_top - p.d_hole_bottom) / 4
    d = np.min([np.hypot(x - hx, y - hy) for hx, hy in p.hole_centres()], axis=0)
    throat = (d < rh) & (z > -p.t_base) & (z < -p.t_base / 2)
    return capsule, nozzle, throat


def analyse(out, window):
    out = Path(out)
    meta = json.loads((out / "scene.json").read_text())
    p = G.Params(**meta["geometry"])
    dt = meta["scene"]["cfd_dt"]
    case = out / "case"
    if not (case / "0" / "C").exists():
        GM.run_tool(case, ["postProcess", "-func", "writeCellCentres", "-time", "0"], "writeCellCentres", 600)
    C = FF.array(case / "0" / "C", 3)
    V = FF.array(case / "constant" / "V", 1)[:, 0]
    cap, noz, thr = regions(C, p)
    x, y, z = (C[:, i] * 1e3 for i in range(3))
    dh = np.min([np.hypot(x - hx, y - hy) for hx, hy in p.hole_centres()], axis=0)
    holes_mm3 = float(V[(z > -p.t_base) & (z < 0) & (dh < p.d_hole_top)].sum() * 1e9)   # the gas in the holes
    times = sorted((d for d in case.iterdir() if re.fullmatch(r"[0-9.eE+-]+", d.name) and float(d.name) > 0
                    and (d / "p").exists()), key=lambda d: float(d.name))
    pc, un, uh, uhmax, hist = [], [], [], [], []
    for d in times:
        t = float(d.name)
        pf = FF.array(d / "p", 1, len(C))[:, 0]
        U = np.linalg.norm(FF.array(d / "U", 3, len(C)), axis=1)
        row = (t, np.average(pf[cap], weights=V[cap]) / 1e5, np.average(U[noz], weights=V[noz]),
               np.average(U[thr], weights=V[thr]), U[thr].max())
        hist.append(row)
        if window[0] - 1e-12 <= t <= window[1] + 1e-12:
            pc.append(row[1]); un.append(row[2]); uh.append(row[3]); uhmax.append(row[4])
    # the holes that carry gas at the last written time (disperser_gasmesh.hole_flow: a hole's mass
    # flux at least HOLE_MIN_FLOW of the mean hole's)
    flow = GM.hole_flow(C, V, FF.array(times[-1] / "U", 3, len(C)), FF.array(times[-1] / "rho", 1, len(C))[:, 0], p)
    flowing = sum(h["carries_gas"] for h in flow)
    fin, fout, fu, mass = fo(case, "inletFlux"), fo(case, "outletFlux"), fo(case, "inletU"), fo(case, "gasMass")
    w = (fin[:, 0] > window[0]) & (fin[:, 0] <= window[1] + 1e-12)
    m_in, m_out = -dt * fin[:, 1].sum(), dt * fout[:, 1].sum()
    m0 = V.sum() * G.P_OUTLET / (G.R_AIR * G.T0)
    t_end = times[-1]
    rho = FF.array(t_end / "rho", 1, len(V))[:, 0]
    eps = FF.array(t_end / "voidfraction", 1, len(V))[:, 0]
    m1 = float(np.sum(eps * rho * V))
    gm = json.loads((out / "gasmesh" / "mesh.json").read_text())
    txt = (out / "cfd.log").read_text(errors="replace")      # the solver's log (run-coupled --gas-only)
    cpu = solver_cpu(txt)
    cpu = float("nan") if cpu is None else cpu
    co = max((float(c) for c in re.findall(r"Courant Number mean: \S+ max: (\S+)", txt)), default=float("nan"))
    return {
        "cells": gm["cells"], "refined_size_mm": gm["refined_size_mm"],
        "cells_across_throat": p.d_hole_bottom / gm["refined_size_mm"],
        "gas_dt_us": dt * 1e6, "max_courant": co, "steps": len(fin), "gas_cpu_s": cpu,
        "us_per_cell_step": cpu / len(fin) / gm["cells"] * 1e6,
        "capsule_bar": float(np.mean(pc)), "inlet_jet_area_mean_m_s": float(np.linalg.norm(fu[w, 1:4], axis=1).mean()),
        "nozzle_jet_volume_mean_m_s": float(np.mean(un)), "hole_jet_m_s": float(np.mean(uh)),
        "hole_jet_max_m_s": float(np.mean(uhmax)),
        "mass_flow_g_s": float(-fin[w, 1].mean() * 1e3),
        "holes_flowing": flowing, "hole_of_mean_flux": [h["of_mean"] for h in flow],
        "holes_volume_mm3": holes_mm3, "holes_volume_of_analytic": holes_mm3 / G.analytic_volume(p)["holes"],
        "mass_balance_of_inflow": (m_in - m_out - (m1 - m0)) / m_in,
        "inlet_jet_peak_m_s": float(np.linalg.norm(fu[:, 1:4], axis=1).max()),
        "history": hist,
    }


def main(argv=None):
    ap = argparse.ArgumentParser(prog="mesh_convergence.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("out")
    ap.add_argument("--meshes", nargs="+", default=["h0.55", "h0.4", "h0.275", "h0.2"], choices=list(MESHES))
    ap.add_argument("--time", type=finite, default=2.4e-3)
    ap.add_argument("--window", type=finite, nargs=2, default=[1.4e-3, 2.4e-3])
    ap.add_argument("--csv", default=str(HERE.parent.parent / "docs" / "disperser" / "gas-mesh-convergence.csv"))
    ap.add_argument("--analyse-only", action="store_true", help="do not run, analyse OUT/NAME as they are")
    a = ap.parse_args(argv)
    est = G.design_estimates(G.Params())
    rows = []
    for name in a.meshes:
        run = Path(a.out) / name
        if not a.analyse_only and not (run / "case" / "postProcessing").exists():
            t0, r0 = time.time(), resource.getrusage(resource.RUSAGE_CHILDREN)
            # the top inclined down to the outer wall (scene.py's named set; the defaults until
            # session 12): on 1.1 mm background cells the defaults' flat annulus needs the capsule
            # refined, a second knob this table of the holes' and nozzle's cell size leaves out
            args = [sys.executable, str(HERE / "scene.py"), "gas-store", str(run), "--sets", "inclined-top"]
            for s in sets_of(name, a.time):
                args += ["--set", s]
            subprocess.run(args, check=True)
            r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
            print(f"{name}: {time.time() - t0:.0f} s wall, {r1.ru_utime + r1.ru_stime - r0.ru_utime - r0.ru_stime:.0f} s "
                  f"CPU (mesh + gas)", flush=True)
        res = analyse(run, a.window)
        res["mesh"] = name
        res["sets"] = " ".join(MESHES[name])
        (run / "convergence.json").write_text(json.dumps(res, indent=1))
        rows.append(res)
    keys = ["mesh", "sets", "cells", "refined_size_mm", "cells_across_throat", "gas_dt_us", "max_courant", "steps", "gas_cpu_s", "us_per_cell_step",
            "capsule_bar", "inlet_jet_area_mean_m_s", "nozzle_jet_volume_mean_m_s", "hole_jet_m_s",
            "hole_jet_max_m_s", "mass_flow_g_s", "holes_flowing", "holes_volume_mm3", "holes_volume_of_analytic", "mass_balance_of_inflow", "inlet_jet_peak_m_s"]
    design = {"mesh": "design_estimates()", "capsule_bar": est["capsule_pressure_bar"],
              "inlet_jet_area_mean_m_s": est["inlet_jet_steady_m_per_s"],
              "nozzle_jet_volume_mean_m_s": est["inlet_jet_steady_m_per_s"],
              "hole_jet_m_s": est["hole_jet_steady_m_per_s"], "mass_flow_g_s": est["mass_flow_g_per_s"]}
    # the trend: f(h) = f0 + c h^2 through the two finest meshes (h the refined cell size)
    # (of the meshes whose 12 holes all carry gas: a closed hole is a different device, not an error of order h^2)
    fine = sorted((r for r in rows if r["holes_flowing"] == len(r["hole_of_mean_flux"])),
                  key=lambda r: r["refined_size_mm"])[:2]
    q = ["capsule_bar", "inlet_jet_area_mean_m_s", "nozzle_jet_volume_mean_m_s", "hole_jet_m_s", "hole_jet_max_m_s",
         "mass_flow_g_s"]
    extra = {"mesh": "h -> 0 (h^2 through the two finest)"}
    if len(fine) == 2:
        k = (fine[1]["refined_size_mm"] / fine[0]["refined_size_mm"]) ** 2
        extra.update({n: fine[0][n] + (fine[0][n] - fine[1][n]) / (k - 1) for n in q})
    Path(a.csv).parent.mkdir(parents=True, exist_ok=True)
    with open(a.csv, "w", newline="") as f:
        wr = csv.DictWriter(f, fieldnames=keys, extrasaction="ignore")
        wr.writeheader()
        for r in rows + ([extra] if len(fine) == 2 else []) + [design]:
            wr.writerow({k: (f"{v:.4g}" if isinstance(v, float) else v) for k, v in r.items() if k in keys})
    print(f"window {a.window[0] * 1e3:g}-{a.window[1] * 1e3:g} ms; csv {a.csv}")
    print("| mesh | cells | refined (mm) | cells across throat | gas dt (us) | gas CPU (s) | capsule (bar) "
          "| inlet jet (m/s) | nozzle jet (m/s) | hole jet mean / max (m/s) | mass flow (g/s) | mass balance "
          "| holes' gas volume (of the closed form) | holes with flow |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['mesh']} | {r['cells']} | {r['refined_size_mm']:.3g} | {r['cells_across_throat']:.1f} | "
              f"{r['gas_dt_us']:g} | {r['gas_cpu_s']:.0f} | {r['capsule_bar']:.3f} | {r['inlet_jet_area_mean_m_s']:.0f} | "
              f"{r['nozzle_jet_volume_mean_m_s']:.0f} | {r['hole_jet_m_s']:.0f} / {r['hole_jet_max_m_s']:.0f} | "
              f"{r['mass_flow_g_s']:.3f} | {r['mass_balance_of_inflow']:.1e} | "
              f"{r['holes_volume_mm3']:.1f} mm^3 ({100 * r['holes_volume_of_analytic']:.0f} %) | {r['holes_flowing']} of {len(r['hole_of_mean_flux'])} |")
    if len(fine) == 2:
        print(f"| {extra['mesh']} | | 0 | | | | {extra['capsule_bar']:.3f} | {extra['inlet_jet_area_mean_m_s']:.0f} | "
              f"{extra['nozzle_jet_volume_mean_m_s']:.0f} | {extra['hole_jet_m_s']:.0f} / {extra['hole_jet_max_m_s']:.0f} | "
              f"{extra['mass_flow_g_s']:.3f} | | | |")
    print(f"| design_estimates() | | | | | | {est['capsule_pressure_bar']:.3f} | {est['inlet_jet_steady_m_per_s']:.0f} | "
          f"{est['inlet_jet_steady_m_per_s']:.0f} | {est['hole_jet_steady_m_per_s']:.0f} | "
          f"{est['mass_flow_g_per_s']:.3f} | | {G.analytic_volume(G.Params())['holes']:.1f} mm^3 | 12 |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
