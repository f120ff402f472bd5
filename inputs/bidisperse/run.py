#!/usr/bin/python3
"""The bidisperse scene (bidisperse paper, Tables 1-2) and its tables and figures.

    inputs/bidisperse/run.py OUTDIR [--cases 1,2,3 | all] [--time T] [--transient T0] [--box-factor K]
                              [--seeds S1,S2] [--windows W] [--nprocs P] [--jobs J] [--reuse]
                              [--lubrication] [--coupled]

Case k (CASES below): the total solids fraction phi, the small particles' share x_s = phi_s/phi and
the size ratio d_l/d_s of the paper's Table 1; cases 1-3 are Table 2 (phi = 0.1, 0.2, 0.3; x_s =
0.3; d_l/d_s = 2; d_s = 388, 467, 564 um); the others keep d_l and the box of Table 2 at their phi
(box L = 3.84, 4.65, 5.64 mm, times --box-factor).  DEM only (default): the gas is uniform and at
rest, gravity is reduced by the mean pressure gradient, the polydisperse Beetstra-van der
Hoef-Kuipers drag acts on each particle (fix drag/bvk).  --coupled: the gas of triboGasFoam on
cyclic cells of about 2.5 d_l (scene.toml), driven at zero mean superficial velocity (meanFlux),
drag bvk-poly through fix cfd/coupling.  For each case and seed: one run of --time seconds; after
--transient, --windows windows give the measured drag between the species and the collision
frequency with their standard errors, against Eqs. 2.13, 5.1, 5.2, 4.9 and 2.14 at the measured
granular temperatures and relative velocity.
Outputs in OUTDIR: case<k>-s<seed>/ (run files), results.csv, results.md, results.png (Fig. 5),
fig1.png (Fig. 1), ratio.csv and ratio.png (particle-particle over gas-particle drag against
d_l/d_s), errors.md (the Fig. 5 error statistics).
"""
import argparse
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
sys.path.insert(0, str(ROOT / "postproc"))
sys.path.insert(0, str(ROOT / "cfd-coupler"))
from tribopost import bidisperse as bd  # noqa: E402
from tribopost import bidisperse_theory as bt  # noqa: E402
from tribocoupler.argtypes import finite  # noqa: E402
from tribopost.dump import iter_snapshots  # noqa: E402

# Table 2 of the paper: the physical parameters, and per phi (d_s, d_l, box L)
RHO_P, RHO_G, MU, G = 1290.0, 1.29, 19.1e-6, 9.81
TABLE2 = {0.1: (388e-6, 776e-6, 3.84e-3), 0.2: (467e-6, 933e-6, 4.65e-3), 0.3: (564e-6, 1129e-6, 5.64e-3)}
# Table 1's cases: k -> (phi, x_s, d_l/d_s); 1-3 are Table 2's
CASES = {1: (0.1, 0.3, 2.0), 2: (0.2, 0.3, 2.0), 3: (0.3, 0.3, 2.0),
         4: (0.1, 0.1, 2.0), 5: (0.2, 0.1, 2.0), 6: (0.3, 0.1, 2.0),
         7: (0.1, 0.5, 2.0), 8: (0.2, 0.5, 2.0), 9: (0.3, 0.5, 2.0),
         10: (0.1, 0.3, 1.2), 11: (0.2, 0.3, 1.2), 12: (0.3, 0.3, 1.2),
         13: (0.1, 0.3, 1.6), 14: (0.2, 0.3, 1.6), 15: (0.3, 0.3, 1.6)}


def case_geometry(k):
    """(phi, x_s, d_s, d_l, L) of case k: d_l and L of Table 2 at its phi, d_s = d_l / ratio
    (Table 2's d_s for ratio 2)."""
    phi, x_s, ratio = CASES[k]
    d_s, d_l, L = TABLE2[phi]
    if ratio != 2.0:
        d_s = d_l / ratio
    return phi, x_s, d_s, d_l, L


E_PART = 5e7       # Pa: Hertz contacts of ~2e-5 s, overlaps ~2 % of d_s at 1 m/s
DT = 1e-6          # s


def sauter(phi_s, phi_l, d_s, d_l):
    """<d>_32 = 1 / sum_i (x_i / d_i), m."""
    x_s = phi_s / (phi_s + phi_l)
    return 1.0 / (x_s / d_s + (1 - x_s) / d_l)


def counts(phi, x_s, d_s, d_l, box):
    vol = box ** 3
    n_s = round(x_s * phi * vol / bd.sphere_volume(d_s))
    n_l = round((1 - x_s) * phi * vol / bd.sphere_volume(d_l))
    return int(n_s), int(n_l)


def mean_driving_gradient(cfd_log, transient, time):
    """The mean of triboGasFoam's meanFlux driving gradient (m/s^2) after the transient."""
    import re
    G_ = [float(m.group(1)) for m in re.finditer(r"meanFlux: flux \S+ m/s, target \S+, driving gradient (\S+)",
                                                   cfd_log)]
    return float(np.mean(G_[int(len(G_) * transient / time):]))


def run_case(out, k, seed, time, box_factor, every, nprocs, driver, reuse=False, lub=False, coupled=False):
    phi, x_s, d_s, d_l, L = case_geometry(k)
    box = L * box_factor
    n_s, n_l = counts(phi, x_s, d_s, d_l, box)
    vol = box ** 3
    phi_s, phi_l = n_s * bd.sphere_volume(d_s) / vol, n_l * bd.sphere_volume(d_l) / vol
    wd = out / f"case{k}-s{seed}"
    wd.mkdir(parents=True, exist_ok=True)
    gas = bd.maxwellian_gas(box, [n_s, n_l], [d_s, d_l], [1e-8, 1e-8], seed=seed)
    bd.write_data(wd / "gas.data", gas, RHO_P)
    phi_t = phi_s + phi_l
    geff = G * (1 - phi_t) * (1 - RHO_G / RHO_P)
    nsteps = int(round(time / DT))
    variables = dict(data="gas.data", dt=DT, nsteps=nsteps, every=every, E=E_PART, phi=phi_t,
                     dsm=sauter(phi_s, phi_l, d_s, d_l), mu=MU, rhog=RHO_G, geff=geff,
                     lub=int(lub), hmax=d_s / 16, hmin=d_s / 1000)
    info = dict(wd=wd, k=k, phi=phi_t, x_s=x_s, phi_s=phi_s, phi_l=phi_l, d_s=d_s, d_l=d_l, n_s=n_s,
                n_l=n_l, box=box, vol=vol, geff=geff, dsm=variables["dsm"], coupled=coupled, time=time)
    done = (wd / "dem.log").exists() and "Loop time" in (wd / "dem.log").read_text()
    if coupled:
        # the scene file's run with this case's box, cells of about 2.5 d_l, counts and <d>_32
        ncell = max(1, round(box / (2.5 * d_l)))
        sets = [f"mesh.hi=[{box!r}, {box!r}, {box!r}]", f"mesh.cells=[{ncell}, {ncell}, {ncell}]",
                f"coupling.dmean={variables['dsm']!r}", f"dem.vars.data={(wd / 'gas.data').resolve()}",
                f"dem.vars.every={every}", f"run.end_time={time!r}", f"flow.length={box!r}",
                f"flow.solids_fraction={phi_t!r}", f"particles.diameter={d_l!r}", f"dem.ranks={nprocs}"]
        cmd = [sys.executable, str(ROOT / "cfd-coupler" / "run-coupled.py"), str(HERE / "scene.toml"),
               "--dir", str(wd), "--quiet"]
        for s in sets:
            cmd += ["--set", s]
        info["ncell"] = ncell
        if not (reuse and done):
            p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=14400,
                               env=dict(os.environ, TRIBO_LIGGGHTS=driver))
            if p.returncode != 0:
                sys.exit(f"run.py: coupled case {k} seed {seed} failed:\n{p.stdout[-3000:]}")
        return info
    if reuse and done:
        return info
    cmd = [driver, "-in", str(HERE / "in.bidisperse"), "-log", "dem.log", "-echo", "none"]
    for name, val in variables.items():
        cmd += ["-var", name, repr(val) if isinstance(val, float) else str(val)]
    if nprocs > 1:
        cmd = ["mpirun", "--oversubscribe", "-np", str(nprocs)] + cmd
    p = subprocess.run(cmd, cwd=wd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                       timeout=7200)
    if p.returncode != 0:
        sys.exit(f"run.py: case {k} seed {seed} failed:\n{p.stdout[-3000:]}")
    return info


def thermo(text):
    sys.path.insert(0, str(ROOT / "tests"))
    from harness import thermo_rows
    return thermo_rows(text)


def analyse(c, transient, windows):
    """Per-window measurements and the theories at the measured state."""
    if c["coupled"]:
        # the particles' gravity less the buoyancy of the driving gradient (mean after the transient)
        c["A"] = mean_driving_gradient((c["wd"] / "cfd.log").read_text(), transient, c["time"])
        c["geff"] = G - RHO_G / RHO_P * (c["A"] + G)
    rows = thermo((c["wd"] / "dem.log").read_text())
    t = np.array([r["si[16]"] for r in rows])
    J = np.array([[r["si[7]"], r["si[8]"], r["si[9]"]] for r in rows])
    N = np.array([r["si[13]"] for r in rows])
    Nss = np.array([r["si[14]"] for r in rows])
    snaps = list(iter_snapshots(c["wd"] / "dump.bd"))
    states, rdf = [], []
    for s in snaps:
        v = np.c_[s["vx"], s["vy"], s["vz"]]
        st = bd.species_state(v, s["type"], 1, 2, c["vol"])
        x = np.c_[s["x"], s["y"], s["z"]]
        rdf.append(bd.contact_rdf(x, 2 * np.asarray(s["radius"]), s["type"], 1, 2, c["box"], shell=0.1)[0])
        states.append(st)
    keep = np.nonzero(t >= transient - 1e-12)[0]
    edges = np.linspace(keep[0], len(t) - 1, windows + 1).round().astype(int)
    th_edges = np.linspace(0, math.pi, 7)
    m_s = RHO_P * bd.sphere_volume(c["d_s"])
    m_l = RHO_P * bd.sphere_volume(c["d_l"])
    n_s, n_l = c["n_s"] / c["vol"], c["n_l"] / c["vol"]
    d_sl = 0.5 * (c["d_s"] + c["d_l"])
    chi = bt.chi_binary(c["d_s"], c["d_l"], c["phi_s"], c["phi_l"])
    per = []
    for a, b in zip(edges[:-1], edges[1:]):
        dt = t[b] - t[a]
        f_meas = (J[b, 2] - J[a, 2]) / (dt * c["vol"])
        nu = (N[b] - N[a]) / (dt * c["n_s"])
        sts = states[a:b + 1]
        T_s = np.mean([s["T_a"] for s in sts])
        T_l = np.mean([s["T_b"] for s in sts])
        g = np.mean([s["g"] for s in sts], axis=0)
        args = (d_sl, m_s, m_l, n_s, n_l, T_s, T_l, chi)
        f_kt = bt.drag_kt(g, *args)[2]
        f_51 = bt.drag_corrected(g, *args, c["phi"], c["x_s"])[2]
        f_52 = bt.drag_syamlal(g, d_sl, m_s, m_l, n_s, n_l, chi)[2]
        nu_th = bt.collision_frequency(np.linalg.norm(g), d_sl, n_l, T_s, T_l, chi)
        g_meas = np.mean(rdf[a:b + 1])    # shell 0.1 d_sl (tribopost.bidisperse.contact_rdf)
        # the paper's local relative velocity: pairs closer than the mean free path of the small
        # particles (Eqs. 4.1-4.2 with the measured collision rates), per bin of theta_k
        nu_ss = 2 * (Nss[b] - Nss[a]) / (dt * c["n_s"])
        l_s = float(bt.mean_free_path(np.linalg.norm(g), T_s, n_s, nu_ss * n_s, nu * n_s))
        rmax = max(l_s, 1.05 * d_sl)
        e = g / np.linalg.norm(g)
        loc = [bd.local_relative_velocity(np.c_[s["x"], s["y"], s["z"]], np.c_[s["vx"], s["vy"], s["vz"]],
                                          s["type"], 1, 2, c["box"], rmax, e, th_edges) for s in snaps[a:b + 1]]
        npair = sum(q["npairs"] for q in loc)
        g_loc = sum(q["g"] * q["npairs"] for q in loc) / max(npair, 1)
        n_th = sum(q["n_theta"] for q in loc)
        g_th = sum(np.nan_to_num(q["g_theta"]) * q["n_theta"] for q in loc) / np.maximum(n_th, 1)
        f_loc = bt.drag_kt(g_loc @ e, *args)
        f_49 = bt.drag_anisotropic(th_edges, g_th, *args) * e[2]
        gas_s = -n_s * m_s * c["geff"] * -1.0 - f_meas   # steady: weight + gas drag + f_sl = 0 (z)
        # Table 1's Re_p on <d>_32 and <U> = sum x_i U_i, U_i = (1 - phi)(u_g - u_i), u_g = 0 (the
        # gas at rest, or its mean superficial velocity held at 0); Fig. 1's normalisations
        u_s = np.mean([s["u_a"][2] for s in sts])
        u_l = np.mean([s["u_b"][2] for s in sts])
        U_s, U_l = -(1 - c["phi"]) * u_s, -(1 - c["phi"]) * u_l
        x_s = c["phi_s"] / c["phi"]
        re_p = RHO_G * (x_s * U_s + (1 - x_s) * U_l) * c["dsm"] / MU
        stokes = 3 * math.pi * MU * c["d_s"] * U_s * n_s
        nu_unit = MU / RHO_G / d_sl ** 2
        per.append(dict(re_p=re_p, Fc=abs(f_meas) / stokes, Fc_213=abs(f_kt) / stokes,
                        nu_n=nu / nu_unit, nu_n_214=nu_th / nu_unit,
                        f=f_meas, nu=nu, T_s=T_s, T_l=T_l, g=g[2], gstar=np.linalg.norm(g) / math.sqrt(2 * (T_s + T_l)),
                        f_kt=f_kt, f_51=f_51, f_52=f_52, nu_th=nu_th, chi_meas=g_meas, gas_s=gas_s,
                        f_loc=f_loc * e[2], f_49=f_49, l_s=l_s / d_sl, g_ratio=(g_loc @ e) / np.linalg.norm(g),
                        nu_ss=2 * (Nss[b] - Nss[a]) / (dt * c["n_s"])))
    return per, chi


def loop_time(wd):
    """The DEM loop time of a finished run, s (LIGGGHTS' 'Loop time of X')."""
    import re
    m = re.findall(r"Loop time of (\S+)", (Path(wd) / "dem.log").read_text())
    return float(m[-1]) if m else float("nan")


def _rows(csv_path):
    import csv
    return list(csv.DictReader(open(csv_path)))


def error_statistics(csv_path):
    """The Fig. 5 statistics: mean and largest |predicted/measured - 1| of each relation over the cases."""
    allrows = _rows(csv_path)
    out = ["| gas | relation | mean error | max error | cases |", "|---|---|---|---|---|"]
    for coupled, gas in (("0", "uniform"), ("1", "coupled")):
        rows = [r for r in allrows if r.get("coupled", "0") == coupled]
        if not rows:
            continue
        for key, name in (("f_eq213", "Eq. 2.13, <g>"), ("f_eq213_local", "Eq. 2.13, <g>(r<l_s)"),
                          ("f_eq49", "Eq. 4.9"), ("f_eq51", "Eq. 5.1 (alpha of Eq. 4.11)"), ("f_eq52", "Eq. 5.2"),
                          ("nu_eq214", "Eq. 2.14 (frequency)")):
            meas = "nu_meas" if key == "nu_eq214" else "f_meas"
            e = np.array([abs(float(r[key]) / float(r[meas]) - 1) for r in rows])
            out.append(f"| {gas} | {name} | {e.mean():.0%} | {e.max():.0%} | {len(e)} |")
    return "\n".join(out) + "\n"


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def figure1(csv_path, png_path):
    """The paper's Fig. 1: (a) collision frequency over nu/d_sl^2, (b) |f_sl| over the Stokes drag
    3 pi mu d_s U_s n_s, against Re_p; filled: measured, open: Eq. 2.14 / Eq. 2.13; the cases of
    x_s = 0.3 and d_l/d_s = 2, one marker per phi."""
    rows = [r for r in _rows(csv_path) if float(r["x_s"]) == 0.3 and abs(float(r["size_ratio"]) - 2) < 0.01]
    plt = _plt()
    fig, ax = plt.subplots(1, 2, figsize=(8, 3.6))
    for r in rows:
        mk = {0.1: "o", 0.2: "s", 0.3: "^"}.get(round(float(r["phi"]), 1), "D")
        re_p = float(r["re_p"])
        coupled = r.get("coupled", "0") == "1"
        color = "b" if coupled else "k"
        lab = f"phi = {float(r['phi']):.1f}" + (", coupled" if coupled else ", uniform gas")
        ax[0].plot(re_p, float(r["nu_norm_meas"]), mk, color=color, label=lab)
        ax[0].plot(re_p, float(r["nu_norm_eq214"]), mk, color=color, mfc="none")
        ax[1].plot(re_p, float(r["Fc_meas"]), mk, color=color, label=lab)
        ax[1].plot(re_p, float(r["Fc_eq213"]), mk, color=color, mfc="none")
    ax[0].set_ylabel("N$_{sl}$/n$_s$ / ($\\nu$/d$_{sl}^2$)")
    ax[1].set_ylabel("|f$_{sl}$| / (3$\\pi\\mu$ d$_s$ U$_s$ n$_s$)")
    for a_, t in zip(ax, "ab"):
        a_.set_xlabel("<Re$_p$>")
        a_.set_title(f"({t}) filled: measured, open: Eq. 2.1{4 if t == 'a' else 3}", fontsize=9)
        a_.set_ylim(bottom=0)
    ax[1].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(png_path, dpi=120)
    plt.close(fig)


def ratio_figure(csv_path, out_csv, png_path):
    """|f_sl| over the gas-particle drag of the small species against d_l/d_s (x_s = 0.3), per phi;
    the paper's means: 0.16, 0.31, 0.37 at d_l/d_s = 1.2, 1.6, 2."""
    rows = [r for r in _rows(csv_path) if float(r["x_s"]) == 0.3]
    lines = ["case,phi,size_ratio,coupled,ratio_pp_gas,paper_mean"]
    paper = {1.2: 0.16, 1.6: 0.31, 2.0: 0.37}
    for r in rows:
        sr = round(float(r["size_ratio"]), 1)
        lines.append(f"{r['case']},{r['phi']},{sr},{r.get('coupled', '0')},{r['ratio_pp_gas']},{paper.get(sr, '')}")
    Path(out_csv).write_text("\n".join(lines) + "\n")
    plt = _plt()
    fig, ax = plt.subplots(figsize=(4.5, 3.6))
    for coupled, color, name in (("0", "k", "uniform gas"), ("1", "b", "coupled")):
        for phi, mk in ((0.1, "o"), (0.2, "s"), (0.3, "^")):
            sel = sorted((float(r["size_ratio"]), float(r["ratio_pp_gas"])) for r in rows
                         if round(float(r["phi"]), 1) == phi and r.get("coupled", "0") == coupled)
            if sel:
                ax.plot(*zip(*sel), mk + "-", color=color, mfc="none", label=f"{name}, phi = {phi}")
    ax.plot(list(paper), list(paper.values()), "*--", color="r", label="paper (mean over its cases)")
    ax.set_xlabel("d$_l$/d$_s$")
    ax.set_ylabel("|f$_{sl}$| / gas-particle drag of the small particles")
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(png_path, dpi=120)
    plt.close(fig)


def figure(csv_path, png_path):
    """Predicted versus measured particle-particle drag (the paper's Fig. 5 layout), |f_sl| in N/m^3."""
    import csv
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    rows = list(csv.DictReader(open(csv_path)))
    meas = np.array([abs(float(r["f_meas"])) for r in rows])
    err = np.array([float(r["f_err"]) for r in rows])
    fig, ax = plt.subplots(figsize=(4.5, 4.2))
    for key, mk, lab in (("f_eq213", "o", "Eq. 2.13, <g>"), ("f_eq213_local", "s", "Eq. 2.13, <g>(r<l_s)"),
                         ("f_eq49", "^", "Eq. 4.9"), ("f_eq51", "D", "Eq. 5.1 (alpha, Eq. 4.11)")):
        ax.errorbar(meas, [abs(float(r[key])) for r in rows], xerr=err, fmt=mk, mfc="none", label=lab)
    top = 1.2 * max(max(abs(float(r["f_eq213"])) for r in rows), meas.max())
    ax.plot([0, top], [0, top], "k:", lw=1)
    ax.set_xlim(0, top)
    ax.set_ylim(0, top)
    ax.set_xlabel("measured |f_sl| (N/m$^3$)")
    ax.set_ylabel("predicted |f_sl| (N/m$^3$)")
    ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    fig.savefig(png_path, dpi=120)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out")
    ap.add_argument("--cases", default="1,2,3")
    ap.add_argument("--time", type=finite, default=0.8)
    ap.add_argument("--transient", type=finite, default=0.4)
    ap.add_argument("--box-factor", type=finite, default=1.5)
    ap.add_argument("--seeds", default="10007")
    ap.add_argument("--windows", type=int, default=8)
    ap.add_argument("--every", type=int, default=2000)
    ap.add_argument("--nprocs", type=int, default=1, help="MPI ranks per run")
    ap.add_argument("--jobs", type=int, default=2, help="runs at a time (default 2: the cores of this machine)")
    ap.add_argument("--driver", default=str(ROOT / "build" / "bin" / "liggghts-tribo"))
    ap.add_argument("--lubrication", action="store_true",
                    help="switch on the lubrication force of Eq. 3.1 (fix lubrication, gaps below d_s/16)")
    ap.add_argument("--reuse", action="store_true", help="analyse finished runs in OUTDIR again instead of rerunning them")
    ap.add_argument("--coupled", action="store_true",
                    help="the gas of triboGasFoam (scene.toml: cyclic cells of about 2.5 d_l, meanFlux, bvk-poly) "
                         "instead of the uniform gas at rest")
    ap.add_argument("--figures-from", default="", metavar="CSV1,CSV2",
                    help="no runs: the figures and errors.md in OUTDIR from these results.csv files together "
                         "(e.g. a uniform-gas and a coupled study)")
    a = ap.parse_args(argv)
    if a.figures_from:
        out = Path(a.out)
        out.mkdir(parents=True, exist_ok=True)
        texts = [Path(f).read_text().splitlines() for f in a.figures_from.split(",")]
        if any(t[0] != texts[0][0] for t in texts):
            sys.exit("run.py: --figures-from: the CSV files have different columns")
        merged = out / "results.csv"
        merged.write_text("\n".join([texts[0][0]] + [r for t in texts for r in t[1:]]) + "\n")
        figure(merged, out / "results.png")
        figure1(merged, out / "fig1.png")
        ratio_figure(merged, out / "ratio.csv", out / "ratio.png")
        (out / "errors.md").write_text(error_statistics(merged))
        print(f"run.py: wrote the figures and errors.md of {a.figures_from} in {out}")
        return
    if a.cases == "all":
        a.cases = ",".join(map(str, CASES))
    if a.coupled and a.lubrication:
        sys.exit("run.py: --lubrication is for the DEM-only scene (in.bidisperse), not --coupled")
    try:
        cases = [int(s) for s in a.cases.split(",")]
        seeds = [int(s) for s in a.seeds.split(",")]
    except ValueError:
        sys.exit(f"run.py: --cases and --seeds expect comma-separated integers, got '{a.cases}', '{a.seeds}'")
    for k in cases:
        if k not in CASES:
            sys.exit(f"run.py: --cases: no case {k} (cases 1-{len(CASES)}, or all)")
    if not (0 < a.transient < a.time):
        sys.exit(f"run.py: --transient {a.transient} must lie in (0, --time {a.time})")
    if a.jobs < 1:
        sys.exit(f"run.py: --jobs expects at least 1, got {a.jobs}")
    if a.windows < 2:
        sys.exit(f"run.py: --windows expects at least 2, got {a.windows}")
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    lines = ["case,phi,seed,n_s,n_l,T_s,T_l,g,gstar,chi_eq215,chi_meas,f_meas,f_err,f_eq213,f_eq51,f_eq52,"
             "nu_meas,nu_err,nu_eq214,ratio_pp_gas,l_s_over_dsl,g_local_over_g,f_eq213_local,f_eq49,"
             "x_s,size_ratio,re_p,Fc_meas,Fc_eq213,nu_norm_meas,nu_norm_eq214,coupled,loop_s"]
    md = ["| case | phi | x_s | d_l/d_s | Re_p | T_s (m2/s2) | T_l | <g> (m/s) | g* | chi 2.15 / meas | f_sl meas (N/m3) | "
          "Eq. 2.13 | Eq. 5.1 | Eq. 5.2 | nu_sl meas (1/s) | Eq. 2.14 | f_sl / gas drag | l_s/d_sl | <g>(r<l_s)/<g> | "
          "Eq. 2.13 local | Eq. 4.9 | run (s) |",
          "|" + "---|" * 22]
    # the runs, --jobs at a time (each is one liggghts-tribo process), then the analysis
    from concurrent.futures import ThreadPoolExecutor
    jobs = [(k, seed) for k in sorted(cases, reverse=True) for seed in seeds]   # the dense (slow) cases first
    with ThreadPoolExecutor(max_workers=a.jobs) as pool:
        done = dict(zip(jobs, pool.map(lambda ks: run_case(out, ks[0], ks[1], a.time, a.box_factor, a.every,
                                                                 a.nprocs, a.driver, a.reuse, a.lubrication,
                                                                 a.coupled), jobs)))
    for k in cases:
        allw = []
        for seed in seeds:
            c = done[(k, seed)]
            per, chi = analyse(c, a.transient, a.windows)
            allw += per
        arr = lambda key: np.array([w[key] for w in allw])
        fm, fe = bd.window_mean(arr("f"))
        nm, ne = bd.window_mean(arr("nu"))
        rec = dict(T_s=arr("T_s").mean(), T_l=arr("T_l").mean(), g=arr("g").mean(), gstar=arr("gstar").mean(),
                   chi_meas=arr("chi_meas").mean(), f_kt=arr("f_kt").mean(), f_51=arr("f_51").mean(),
                   f_52=arr("f_52").mean(), nu_th=arr("nu_th").mean(), ratio=np.abs(arr("f") / arr("gas_s")).mean(),
                   l_s=arr("l_s").mean(), g_ratio=arr("g_ratio").mean(), f_loc=arr("f_loc").mean(),
                   f_49=arr("f_49").mean(), re_p=arr("re_p").mean(), Fc=arr("Fc").mean(),
                   Fc_213=arr("Fc_213").mean(), nu_n=arr("nu_n").mean(), nu_n_214=arr("nu_n_214").mean())
        loop = sum(loop_time(done[(k, seed)]["wd"]) for seed in seeds)
        ratio_d = c["d_l"] / c["d_s"]
        lines.append(f"{k},{c['phi']:.4f},{a.seeds.replace(',', ' ')},{c['n_s']},{c['n_l']},{rec['T_s']:.6g},{rec['T_l']:.6g},"
                     f"{rec['g']:.6g},{rec['gstar']:.4g},{chi:.4f},{rec['chi_meas']:.4f},{fm:.6g},{fe:.3g},{rec['f_kt']:.6g},"
                     f"{rec['f_51']:.6g},{rec['f_52']:.6g},{nm:.6g},{ne:.3g},{rec['nu_th']:.6g},{rec['ratio']:.4g},"
                     f"{rec['l_s']:.4g},{rec['g_ratio']:.4g},{rec['f_loc']:.6g},{rec['f_49']:.6g},"
                     f"{c['x_s']},{ratio_d:.4g},{rec['re_p']:.4g},{rec['Fc']:.5g},{rec['Fc_213']:.5g},{rec['nu_n']:.5g},"
                     f"{rec['nu_n_214']:.5g},{int(a.coupled)},{loop:.0f}")
        md.append(f"| {k} | {c['phi']:.3f} | {c['x_s']} | {ratio_d:.2g} | {rec['re_p']:.1f} | {rec['T_s']:.3g} | {rec['T_l']:.3g} | {rec['g']:.3g} | {rec['gstar']:.2f} | "
                  f"{chi:.3f} / {rec['chi_meas']:.3f} | {fm:.4g} +- {fe:.2g} | {rec['f_kt']:.4g} ({rec['f_kt'] / fm - 1:+.0%}) | "
                  f"{rec['f_51']:.4g} ({rec['f_51'] / fm - 1:+.0%}) | {rec['f_52']:.4g} ({rec['f_52'] / fm - 1:+.0%}) | "
                  f"{nm:.4g} +- {ne:.2g} | {rec['nu_th']:.4g} ({rec['nu_th'] / nm - 1:+.0%}) | {rec['ratio']:.3f} | "
                  f"{rec['l_s']:.2f} | {rec['g_ratio']:.3f} | {rec['f_loc']:.4g} ({rec['f_loc'] / fm - 1:+.0%}) | "
                  f"{rec['f_49']:.4g} ({rec['f_49'] / fm - 1:+.0%}) | {loop:.0f} |")
        print(md[-1], flush=True)
    (out / "results.csv").write_text("\n".join(lines) + "\n")
    figure(out / "results.csv", out / "results.png")
    figure1(out / "results.csv", out / "fig1.png")
    ratio_figure(out / "results.csv", out / "ratio.csv", out / "ratio.png")
    (out / "errors.md").write_text(error_statistics(out / "results.csv"))
    (out / "results.md").write_text("\n".join(md) + "\n")
    print(f"run.py: wrote {out / 'results.csv'}, {out / 'results.md'}, {out / 'errors.md'} and the figures")


if __name__ == "__main__":
    main()
