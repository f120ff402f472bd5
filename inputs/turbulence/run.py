#!/usr/bin/python3
"""The turbulence scene (docs/turbulence-scene.md): like-charged adhesive particles (JKR,
fix electro/ewald) in forced homogeneous isotropic turbulence (cfd-coupler/hit as the coupler's
gas, --mode hit, two-way), several populations in one run that do not touch or charge each other
(one atom type each: `neigh_modify exclude type`, one fix electro/ewald per charged population).

  inputs/turbulence/run.py [--profile tiny|reduced|paper] [--out DIR] [--np N] [--dry]
                           [--duration T_OVER_TAU_ETA] [--analyse-only]

Steps: (1) the gas: a stationary state spun up from a random field and cached in DIR/gas.h5;
(2) the particles from the gas statistics (St -> rho_p, kappa_q -> q, Ad -> gamma, Eqs. 2.21-2.23);
(3) the coupled run (cfd-coupler/run-coupled.py: the coupler daemon with the gas, liggghts-tribo
with in.turbulence); (4) the analysis (tribopost.agglomeration): collision kernels against the
Saffman-Turner value, RDF at contact, collision velocities, sticking against Ad_n, agglomerates,
the momentum balance of gas and particles; DIR/results.json, DIR/turbulence.h5 (units as
attributes), DIR/*.png.  --dry prints the parameters and the estimated cost and stops.
"""
import argparse
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
sys.path.insert(0, str(ROOT / "cfd-coupler"))
sys.path.insert(0, str(ROOT / "postproc"))
import hit  # noqa: E402
from tribopost import agglomeration as ag  # noqa: E402
from tribocoupler.argtypes import finite  # noqa: E402
from tribopost.dump import iter_snapshots  # noqa: E402

PY = "/usr/bin/python3"
EPS0 = 8.8541878128e-12
RHO_F, MU = 1.0, 1.0e-5            # Table 2: air-like gas
NU = MU / RHO_F

# Populations: name, St, kappa_q, Ad (Eqs. 2.21-2.23; the paper's values: St 1-6,
# kappa_q 0-1.13, Ad 0.14 (kernel runs) and 11.1, 22.2 (agglomeration runs)).  "tracer": a
# ghost population (no contacts, no charge) of nearly inertia-free points for the
# Saffman-Turner check; its collision radius is its diameter.
PROFILES = {
    "tiny": dict(
        n=16, kmax_eta=1.5, kf=2, spinup=40, duration=12, cpl_per_tau=20, steps_per_contact=12,
        E=1.26e6, tracers=dict(n=1500, St=0.01, d=10e-6),
        pops=[dict(name="neutral Ad 22", St=1.0, kappa=0.0, Ad=22.2, n=250),
              dict(name="charged Ad 22", St=1.0, kappa=1.13, Ad=22.2, n=250)],
        effects="lift,magnus,torque"),
    "reduced": dict(
        n=32, kmax_eta=1.5, kf=2, spinup=60, duration=30, cpl_per_tau=20, steps_per_contact=12,
        E=1.26e6, tracers=dict(n=3000, St=0.01, d=10e-6),
        pops=[dict(name="St 1 neutral", St=1.0, kappa=0.0, Ad=0.14, n=600),
              dict(name="St 1 kappa 0.635", St=1.0, kappa=0.635, Ad=0.14, n=600),
              dict(name="St 1 kappa 1.13", St=1.0, kappa=1.13, Ad=0.14, n=600),
              dict(name="St 1 neutral Ad 22", St=1.0, kappa=0.0, Ad=22.2, n=600),
              dict(name="St 1 kappa 1.13 Ad 22", St=1.0, kappa=1.13, Ad=22.2, n=600)],
        effects="lift,magnus,torque"),
    # the paper's set-up (Tables 1-2): 128^3, L = 2 pi mm, 10^4 particles per case, E = 1.26e8 Pa,
    # 12 T_e; --dry prints its cost measured from the per-step costs of the reduced run
    "paper": dict(
        n=128, L=2 * math.pi * 1e-3, power=1.3e4, kf=5, spinup=200, duration=12 * 5.40 / 0.280,
        cpl_per_tau=56, steps_per_contact=12, E=1.26e8, tracers=dict(n=0, St=0.01, d=10e-6),
        pops=[dict(name="St 1 neutral", St=1.0, kappa=0.0, Ad=0.14, n=10000)], effects="lift,magnus,torque"),
}
R_P = 10e-6           # Table 2
EPS_TARGET = 1.3e4    # Table 1: eps = 0.013 in units of U0^3/L0 = 1e6 m^2/s^3 -> 1.3e4 W/kg


def gas_setup(prof):
    """Box side, nodes and power: the paper's Kolmogorov scales (nu, eps) in a box of
    2 pi K eta / (k_max eta) so that k_max eta is as asked (fewer large scales: lower Re_lambda)."""
    n = prof["n"]
    if "L" in prof:
        return prof["L"], n, prof["power"]
    eta = (NU ** 3 / EPS_TARGET) ** 0.25
    K = (n - 1) // 3
    L = 2 * math.pi * K * eta / prof["kmax_eta"]
    return L, n, EPS_TARGET


def make_gas(out, prof, log):
    L, n, power = gas_setup(prof)
    path = out / "gas.h5"
    tau_eta = math.sqrt(NU / power)
    if path.exists():
        h = hit.HIT.load_checkpoint(path)
        if h.grid.n == n and abs(h.grid.length - L) < 1e-12 * L:
            log(f"gas: {path} (cached)")
            return h
    t0 = time.time()
    h = hit.HIT(n=n, length=L, nu=NU, rho=RHO_F, power=power, kf=prof["kf"], cfl=0.5, dt=tau_eta / 5)
    u_guess = (power * L) ** (1 / 3) * 0.5
    h.random_field(energy=1.5 * u_guess ** 2, k_peak=2, seed=12345)
    h.advance(prof["spinup"] * tau_eta)
    h.t = 0.0
    h.step_count = 0
    h.save_checkpoint(path)
    log(f"gas: spun up {prof['spinup']} tau_eta in {time.time() - t0:.1f} s -> {path}")
    return h


def particle_params(prof, st):
    """Per population: density (St), charge (kappa_q), surface energy (Ad) from the gas
    statistics st (Eqs. 2.21-2.23, r_p = 10 um)."""
    tau, ue, eta = st["tau_eta"], st["u_eta"], st["eta"]
    out = []
    for p in [dict(prof["tracers"], name="tracers", kappa=0.0, Ad=0.0)] + prof["pops"]:
        r = p.get("d", 2 * R_P) / 2
        rho = 9 * MU * tau * p["St"] / (2 * r ** 2)
        q = math.sqrt(p["kappa"] * 16 * math.pi ** 2 * rho * EPS0 * r ** 3 * ue ** 2 * eta / 3)
        gamma = p["Ad"] * rho * ue ** 2 * r
        out.append(dict(p, r=r, rho=rho, q=q, gamma=gamma, sigma_q=q / (4 * math.pi * r ** 2)))
    return out


def contact_time(E, nu_p, r, rho, v):
    """Hertz contact time of two equal spheres at impact speed v: 2.87 (m*^2/(R* E*^2 v))^(1/5)."""
    m = rho * 4 / 3 * math.pi * r ** 3
    Es = E / (2 * (1 - nu_p ** 2))
    return 2.87 * ((m / 2) ** 2 / (r / 2 * Es ** 2 * v)) ** 0.2


def write_pops(path, pops, L, E, seed):
    """The populations' LIGGGHTS lines: materials, the JKR pair style, exclusions between types,
    the particles (random, not overlapping, at rest), groups and one electro/ewald per charged
    population."""
    nt = len(pops)
    rng = np.random.default_rng(seed)
    lines = [f"fix m1 all property/global youngsModulus peratomtype {' '.join([repr(E)] * nt)}",
             f"fix m2 all property/global poissonsRatio peratomtype {' '.join(['0.33'] * nt)}"]

    def pairmat(vals):
        return " ".join(repr(vals(i, j)) for i in range(nt) for j in range(nt))
    gam = [max(p["gamma"], 1e-9) for p in pops]
    lines += [f"fix m3 all property/global coefficientRestitution peratomtypepair {nt} {pairmat(lambda i, j: 0.7)}",
              f"fix m4 all property/global coefficientFriction peratomtypepair {nt} {pairmat(lambda i, j: 0.3)}",
              f"fix m5 all property/global surfaceEnergy peratomtypepair {nt} "
              f"{pairmat(lambda i, j: math.sqrt(gam[i] * gam[j]))}",
              f"fix m6 all property/global criticalRollingAngle peratomtypepair {nt} {pairmat(lambda i, j: 0.02)}",
              f"fix m7 all property/global coefficientRollingViscousDamping peratomtypepair {nt} "
              f"{pairmat(lambda i, j: 0.3)}",
              "pair_style gran model jkr tangential jkr rolling_friction jkr",
              "pair_coeff * *"]
    excl = [f"type {i} {j}" for i in range(1, nt + 1) for j in range(i + 1, nt + 1)] + ["type 1 1"]
    lines.append("neigh_modify " + " ".join(f"exclude {e}" for e in excl))
    ids = 0
    x_all = []
    for t, p in enumerate(pops, start=1):
        placed = []
        # non-overlapping within the population (others do not touch it)
        from scipy.spatial import cKDTree
        while len(placed) < p["n"]:
            cand = rng.uniform(0, L, (2 * p["n"], 3))
            for c in cand:
                if len(placed) >= p["n"]:
                    break
                if placed:
                    d = np.asarray(placed) - c
                    d -= L * np.rint(d / L)
                    if np.min(np.einsum("ij,ij->i", d, d)) < (2.2 * p["r"]) ** 2:
                        continue
                placed.append(c)
        for c in placed:
            ids += 1
            lines.append(f"create_atoms {t} single {c[0]!r} {c[1]!r} {c[2]!r}")
        lines.append(f"group g{t} type {t}")
        lines.append(f"set group g{t} diameter {2 * p['r']!r} density {p['rho']!r} charge {p['q']!r}")
        x_all.append(np.asarray(placed))
    lines.append("group tracers type 1")
    for t, p in enumerate(pops, start=1):
        if p["q"] > 0:
            F = p["q"] ** 2 / (4 * math.pi * EPS0 * (2 * p["r"]) ** 2)
            lines.append(f"fix el{t} g{t} electro/ewald accuracy {1e-3 * F!r} cutoff {L / 4!r} every 5")
    path.write_text("\n".join(lines) + "\n")
    return ids


def run_case(out, prof, h, np_dem, duration, log):
    st = hit.statistics(h)
    pops = particle_params(prof, st)
    L, n, _ = gas_setup(prof)
    tau = st["tau_eta"]
    # time steps: the coupling interval tau_eta / cpl_per_tau, the DEM step a whole fraction of it
    # resolving the Hertz contact time at the speed u_eta with steps_per_contact steps
    T = tau / prof["cpl_per_tau"]
    tc = min(contact_time(prof["E"], 0.33, p["r"], p["rho"], st["u_eta"]) for p in pops[1:])
    nsub = max(1, math.ceil(T / (tc / prof["steps_per_contact"])))
    dt = T / nsub
    intervals = int(round(duration * tau / T))
    steps = intervals * nsub
    cdump = max(1, prof["steps_per_contact"] // 4)
    info = dict(L=L, n=n, tau_eta=tau, eta=st["eta"], u_eta=st["u_eta"], eps=st["eps"],
                Re_lambda=st["Re_lambda"], u_rms=st["u_rms"], kmax_eta=st["kmax_eta"], T_e=st["T_e"],
                interval=T, dt=dt, steps=steps, nsub=nsub, contact_time=tc, cdump=cdump,
                populations=pops, E=prof["E"], effects=prof["effects"], coupling=prof.get("coupling", "two-way"))
    log(f"gas: n {n}, L {L * 1e3:.3f} mm, Re_lambda {st['Re_lambda']:.1f}, eta {st['eta'] * 1e6:.1f} um, "
        f"tau_eta {tau * 1e6:.1f} us, u' {st['u_rms']:.3f} m/s, k_max eta {st['kmax_eta']:.2f}")
    for p in pops:
        log(f"  {p['name']:<24} n {p['n']:5d}  St {p['St']:<5g} rho_p {p['rho']:.4g} kg/m3  "
            f"q {p['q']:.3e} C ({p['sigma_q'] * 1e6:.2f} uC/m2)  gamma {p['gamma'] * 1e3:.4g} mJ/m2")
    log(f"  DEM dt {dt:.3e} s ({nsub} per coupling interval {T:.3e} s; Hertz contact {tc:.2e} s), "
        f"{steps} steps = {steps * dt / tau:.1f} tau_eta")
    return info


def dem_vars(info, out):
    L = info["L"]
    return [("L", repr(L)), ("ntypes", str(len(info["populations"]))), ("pops", str(out / "pops.in")),
            ("dt", repr(info["dt"])), ("steps", str(info["steps"])), ("every_cpl", str(info["nsub"])),
            ("skin", repr(0.4 * R_P)), ("cdump", str(info["cdump"])),
            ("pdump", str(info["nsub"] * 10)), ("tdump", str(info["nsub"]))]


def coupler_args(info, out):
    L, n = info["L"], info["n"]
    return ["--mode", "hit", "--hit-state", str(out / "gas.h5"), "--hit-coupling", info["coupling"],
            "--hit-effects", info["effects"], "--interval", repr(info["interval"]),
            "--grid", "0", "0", "0", repr(L), repr(L), repr(L), str(n), str(n), str(n),
            "--rho-g", repr(RHO_F), "--mu-g", repr(MU), "--drag", "difelice", "--timeout", "300",
            "--log", "checks.h5", "--intervals", str(info["steps"] // info["nsub"])]


def run_coupled(out, info, np_dem, log):
    cmd = [PY, str(ROOT / "cfd-coupler" / "run-coupled.py"), "--dir", str(out), "--dem-input",
           str(HERE / "in.turbulence"), "--dem-np", str(np_dem), "--quiet"]
    for k, v in dem_vars(info, out):
        cmd += ["--dem-var", k, v]
    cmd += ["--", *coupler_args(info, out)]
    t0 = time.time()
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    p = subprocess.run(cmd, cwd=out, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    wall = time.time() - t0
    (out / "run-coupled.log").write_text(p.stdout)
    if p.returncode != 0:
        raise SystemExit(f"turbulence: the coupled run failed (code {p.returncode}); see {out}/dem.log, "
                         f"{out}/coupler.log\n{p.stdout[-3000:]}")
    log(f"coupled run: {wall:.1f} s wall")
    return wall


# ------------------------------------------------------------------ analysis
def thermo_rows(text):
    rows, head = [], None
    for line in text.splitlines():
        w = line.split()
        if w[:2] == ["Step", "Time"]:
            head = w
            continue
        if head and len(w) == len(head):
            try:
                rows.append([float(x) for x in w])
            except ValueError:
                head = None
        elif head and w and not w[0].lstrip("-").replace(".", "").isdigit():
            head = None
    return np.array(rows)


def analyse(out, info, log):
    import h5py
    L = info["L"]
    V = L ** 3
    tau = info["tau_eta"]
    dt = info["dt"]
    pops = info["populations"]
    res = dict(info=info)
    # gas over the run (the check log of the coupler)
    with h5py.File(out / "checks.h5") as f:
        gas_p = f["gas_momentum"][...]
        gas_t = f["gas_time"][...]
        gas_eps = f["gas_dissipation"][...]
    t_end = info["steps"] * dt
    t_skip = min(0.25 * t_end, 5 * tau)      # initial transient (particles released at rest)
    win = gas_t >= t_skip
    eps_run = float(gas_eps[win].mean())
    res["eps_run"] = eps_run
    # momentum balance: gas + particles (Verlet: subtract dt/2 of the output step's force)
    th = thermo_rows((out / "dem.log").read_text(errors="replace"))
    pp = th[:, 2:5] - 0.5 * dt * th[:, 5:8]
    m = min(len(pp), len(gas_p))
    tot = gas_p[:m] + pp[:m]
    start = gas_p[0] + th[0, 2:5]          # before any force acted (the setup force acts half a step)
    moved = float(np.abs(gas_p[:m] - gas_p[0]).max())
    res["momentum"] = dict(gas_change_max=moved, drift_max=float(np.abs(tot[1:] - start).max()),
                           rows=int(m))
    log(f"momentum: gas moved by up to {moved:.3e} kg m/s, gas + particles drift {res['momentum']['drift_max']:.3e}")
    # tracers: ghost collisions against Saffman-Turner
    tr = pops[0]
    if tr["n"]:
        frames, times = [], []
        for s in iter_snapshots(out / "tracers.txt", progress=False):
            if s.step * dt >= t_skip:
                frames.append(np.column_stack([s["x"], s["y"], s["z"]]))
                times.append(s.step * dt)
        R = 2 * tr["r"]
        cross = ag.crossing_collisions(frames, L, R)
        T = times[-1] - times[0]
        g_tr = ag.collision_kernel(cross.sum(), tr["n"], V, T)
        g0 = ag.saffman_turner_kernel(eps_run, NU, tr["r"])
        res["tracers"] = dict(collisions=int(cross.sum()), duration=T, kernel=g_tr, saffman_turner=g0,
                              ratio=g_tr / g0, rel_error_stat=1 / math.sqrt(max(cross.sum(), 1)))
        log(f"tracers: {cross.sum()} ghost collisions in {T / tau:.1f} tau_eta, Gamma/Gamma_ST = {g_tr / g0:.3f} "
            f"(+- {1 / math.sqrt(max(cross.sum(), 1)):.3f} statistical)")
    # particle frames (RDF) and contacts (collisions, sticking, agglomerates)
    snaps = [s for s in iter_snapshots(out / "particles.txt", progress=False)]
    types = snaps[0]["type"].astype(int)
    ids = snaps[0]["id"].astype(int)
    cframes = ag.read_local_dump(out / "contacts.txt")
    stick_steps = max(int(round(10 * info["contact_time"] / dt)), 2 * info["cdump"])
    ev = ag.contact_events(cframes, L, stick_steps, dt)
    type_of = dict(zip(ids, types))
    ev_type = np.array([type_of[a] for a in ev["pairs"][:, 0]], int) if len(ev["pairs"]) else np.zeros(0, int)
    vmax = max(float(ev["vc"].max()) if len(ev["vc"]) else 1.0, 1e-9)
    vmin = max(float(ev["vc"][ev["vc"] > 0].min()) if np.any(ev["vc"] > 0) else 1e-3 * vmax, 1e-6 * vmax)
    res["pops"] = []
    labels_all = {}
    for t, p in enumerate(pops, start=1):
        if t == 1:
            continue
        sel = (ev_type == t) & (ev["time"] >= t_skip)
        ncol = int(sel.sum())
        g0 = ag.saffman_turner_kernel(eps_run, NU, p["r"])
        kern = ag.collision_kernel(ncol, p["n"], V, t_end - t_skip)
        # RDF at contact over the frames of the window
        gvals = []
        for s in snaps:
            if s.step * dt < t_skip:
                continue
            k = s["type"].astype(int) == t
            x = np.column_stack([s["x"][k], s["y"][k], s["z"][k]])
            _, g, _ = ag.rdf(x, L, np.array([2 * p["r"], 2.5 * p["r"]]))
            gvals.append(g[0])
        gR = float(np.mean(gvals)) if gvals else float("nan")
        vc = ev["vc"][sel]
        stuck = ev["stuck"][sel]
        grp = ag.grouped_collisions(np.maximum(vc, vmin), stuck == 1, nbins=10, lo=vmin, hi=vmax) if ncol else None
        # agglomerates of the last frame: each particle of the population in exactly one
        idx = {i: k for k, i in enumerate(ids[types == t])}
        bonds = [(idx[a], idx[b]) for a, b in ev["bonds"] if a in idx and b in idx]
        lab = ag.agglomerates(p["n"], bonds)
        labels_all[t] = lab
        sizes = np.bincount(lab)
        fractal = {}
        last = snaps[-1]
        if sizes.max() >= 4 and last.step == ev["last_step"]:
            k = last["type"].astype(int) == t
            xl = np.column_stack([last["x"][k], last["y"][k], last["z"][k]])
            A, Rg = ag.gyration_radii(xl, lab, np.array(bonds, int).reshape(-1, 2), L)
            try:
                D, kf, sD, sk = ag.fractal_fit(A, Rg, p["r"])
                fractal = dict(D_f=D, k_f=kf, sigma_D_f=sD, sigma_k_f=sk, n_agglomerates=int((A >= 2).sum()))
            except ValueError as e:
                fractal = dict(error=str(e))
        entry = dict(name=p["name"], St=p["St"], kappa=p["kappa"], Ad=p["Ad"], n=p["n"], collisions=ncol,
                     kernel=kern, gamma0=g0, kernel_ratio=kern / g0, g_contact=gR,
                     gamma_pref_ratio=gR, gamma_sling_ratio=kern / g0 - gR,
                     stuck=int((stuck == 1).sum()), rebound=int((stuck == 0).sum()),
                     undecided=int((stuck == -1).sum()),
                     vc_median=float(np.median(vc)) if ncol else float("nan"),
                     slow_fraction=float(np.mean(vc < info["u_eta"] * 0.1)) if ncol else float("nan"),
                     agglomerates=int(lab.max() + 1), singlets=int((sizes == 1).sum()),
                     largest=int(sizes.max()), particles_in_agglomerates=int(sizes.sum()), fractal=fractal)
        if grp is not None:
            entry["grouped"] = dict(v_ci=grp["v_ci"].tolist(), N_c=grp["N_c"].tolist(), N_s=grp["N_s"].tolist(),
                                    theta=grp["theta"].tolist(), edges=grp["edges"].tolist())
        res["pops"].append(entry)
        log(f"  {p['name']:<24} collisions {ncol:5d}  Gamma/Gamma0 {kern / g0:6.3f}  g(d) {gR:6.3f}  "
            f"stuck {entry['stuck']:4d} rebound {entry['rebound']:4d}  median v_c/u_eta "
            f"{entry['vc_median'] / info['u_eta']:.3f}  agglomerates {entry['agglomerates']} (largest {entry['largest']})"
            + (f"  D_f {fractal['D_f']:.2f} +- {fractal['sigma_D_f']:.2f}, k_f {fractal['k_f']:.2f}" if "D_f" in fractal else ""))
    # sticking against Ad_n: all adhesive populations' decided collisions, grouped by Ad_n
    ad_all, st_all = [], []
    for t, p in enumerate(pops, start=1):
        if t == 1:
            continue
        sel = (ev_type == t) & (ev["stuck"] >= 0) & (ev["vc"] > 0)
        ad_all.append(ag.adhesion_number(p["gamma"], p["rho"], ev["vc"][sel], p["r"]))
        st_all.append(ev["stuck"][sel] == 1)
    ad_all = np.concatenate(ad_all) if ad_all else np.zeros(0)
    st_all = np.concatenate(st_all) if st_all else np.zeros(0, bool)
    stick = dict(n=int(len(ad_all)))
    if len(ad_all) >= 20:
        edges = np.geomspace(ad_all.min(), ad_all.max() * (1 + 1e-12), 11)
        k = np.clip(np.searchsorted(edges, ad_all, side="right") - 1, 0, 9)
        nc = np.bincount(k, minlength=10)
        ns = np.bincount(k, weights=st_all.astype(float), minlength=10)
        cen = np.sqrt(edges[1:] * edges[:-1])
        ok = nc >= 5
        stick.update(Ad_n=cen[ok].tolist(), theta=(ns[ok] / nc[ok]).tolist(), N=nc[ok].tolist())
        th = ns[ok] / nc[ok]
        if ok.sum() >= 3 and th.min() < 0.5 < th.max():
            try:
                a, adc, sa, sadc = ag.fit_sticking(cen[ok], th, nc[ok])
                stick.update(a=a, Ad_C=adc, sigma_a=sa, sigma_Ad_C=sadc)
            except Exception as e:       # a fit that does not converge is reported, not fatal
                stick["fit_error"] = str(e)
    res["sticking"] = stick
    if "Ad_C" in stick:
        log(f"sticking: logistic fit a = {stick['a']:.2f}, Ad_C = {stick['Ad_C']:.3g} (paper 18.71, 58.7)")
    # the agglomerate bookkeeping check: every particle counted once
    res["agglomerate_check"] = {str(t): int(np.bincount(lab).sum()) for t, lab in labels_all.items()}
    write_h5(out, res, ev, ev_type)
    write_csv(out, res)
    figures(out, res)
    (out / "results.json").write_text(json.dumps(res, indent=1, default=float))
    return res


def write_h5(out, res, ev, ev_type):
    import h5py
    with h5py.File(out / "turbulence.h5", "w") as f:
        g = f.create_group("collisions")
        for name, data, unit in (("pairs", ev["pairs"], "1"), ("time", ev["time"], "s"), ("vc", ev["vc"], "m/s"),
                                 ("stuck", ev["stuck"], "1 (1 stuck, 0 rebound, -1 undecided)"),
                                 ("type", ev_type, "1")):
            d = g.create_dataset(name, data=data)
            d.attrs["units"] = unit
        p = f.create_group("populations")
        for e in res["pops"]:
            s = p.create_group(e["name"])
            for k in ("St", "kappa", "Ad", "n", "collisions", "kernel", "gamma0", "kernel_ratio", "g_contact"):
                s.attrs[k] = e[k]
            s.attrs["units"] = "kernel, gamma0: m^3/s; others 1"
        f.attrs["info"] = json.dumps(res["info"], default=float)


def write_csv(out, res):
    ue = res["info"]["u_eta"]
    cols = ["name", "St", "kappa", "Ad", "n", "collisions", "kernel_ratio", "g_contact", "gamma_sling_ratio",
            "slow_fraction", "vc_median", "stuck", "rebound", "undecided", "agglomerates", "largest"]
    lines = [",".join(cols[:10] + ["vc_median_over_u_eta"] + cols[11:])]
    for e in res["pops"]:
        row = [e[c] for c in cols]
        row[10] = e["vc_median"] / ue
        lines.append(",".join(f"{v:.6g}" if isinstance(v, float) else str(v) for v in row))
    (out / "turbulence-populations.csv").write_text("\n".join(lines) + "\n")
    s = res["sticking"]
    if "Ad_n" in s:
        rows = ["Ad_n,theta,N"] + [f"{a:.6g},{t:.6g},{n}" for a, t, n in zip(s["Ad_n"], s["theta"], s["N"])]
        (out / "turbulence-sticking.csv").write_text("\n".join(rows) + "\n")


def figures(out, res):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    pops = [e for e in res["pops"] if e["Ad"] < 1]
    ue = res["info"]["u_eta"]
    fig, ax = plt.subplots(1, 3, figsize=(13, 3.8))
    if pops:
        k = [e["kappa"] for e in pops]
        ax[0].plot(k, [e["kernel_ratio"] for e in pops], "o-", label=r"$\Gamma_{eq}/\Gamma_0$")
        ax[0].plot(k, [e["g_contact"] for e in pops], "s--", label=r"$\Gamma_{pref}/\Gamma_0 = g(d_p)$")
        ax[0].plot(k, [e["gamma_sling_ratio"] for e in pops], "^:", label=r"$\Gamma_{sling}/\Gamma_0$")
        ax[0].set_xlabel(r"$\kappa_q$")
        ax[0].set_title("collision kernel, St = 1, Ad = 0.14")
        ax[0].legend(fontsize=8)
        for e in pops:
            if "grouped" in e:
                v = np.array(e["grouped"]["v_ci"]) / ue
                ax[1].loglog(v, np.maximum(e["grouped"]["N_c"], 0.5), "o-", label=fr"$\kappa_q$ = {e['kappa']:g}")
        ax[1].set_xlabel(r"$v_{c,i}/u_\eta$")
        ax[1].set_ylabel(r"$N_{c,i}$")
        ax[1].set_title("collision velocities (cf. Fig. 5a)")
        ax[1].legend(fontsize=8)
    s = res["sticking"]
    if "Ad_n" in s:
        ax[2].semilogx(s["Ad_n"], s["theta"], "o", label="this run")
        x = np.geomspace(min(s["Ad_n"]) / 2, max(s["Ad_n"]) * 2, 200)
        ax[2].semilogx(x, ag.sticking_probability(x, 18.71, 58.7), "k--", label="paper fit (3.9)")
        if "Ad_C" in s:
            ax[2].semilogx(x, ag.sticking_probability(x, s["a"], s["Ad_C"]), "b-",
                           label=f"fit a = {s['a']:.1f}, Ad_C = {s['Ad_C']:.3g}")
    ax[2].set_xlabel(r"$Ad_n$")
    ax[2].set_ylabel(r"$\theta$")
    ax[2].set_title("sticking probability (cf. Fig. 6)")
    ax[2].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "turbulence.png", dpi=110)
    plt.close(fig)


def paper_cost(prof, log):
    """The paper's set-up and its cost from measured per-unit costs: the DEM cost per particle
    and step of the reduced run (out/turbulence-reduced/results.json, if there) and the 128^3 gas
    step (1.8 s on an idle core of this machine, 13.5 s measured while shared)."""
    L, n, power = gas_setup(prof)
    tau = math.sqrt(NU / power)
    u_eta = (NU * power) ** 0.25
    p = prof["pops"][0]
    rho = 9 * MU * tau * p["St"] / (2 * R_P ** 2)
    tc = contact_time(prof["E"], 0.33, R_P, rho, u_eta)
    dt = tc / prof["steps_per_contact"]
    t_run = prof["duration"] * tau
    steps = t_run / dt
    per = 4.3e-6
    red = ROOT / "out" / "turbulence-reduced" / "results.json"
    if red.exists():
        i = json.loads(red.read_text())["info"]
        if i.get("wall"):
            per = i["wall"] / (i["steps"] * sum(q["n"] for q in i["populations"]))
    dem_h = steps * p["n"] * per / 3600
    gas_steps = t_run / (tau / prof["cpl_per_tau"])
    log(f"paper: gas {n}^3, L {L * 1e3:.3f} mm, eps {power:g} W/kg, tau_eta {tau * 1e6:.1f} us; "
        f"{p['n']} particles, E {prof['E']:g} Pa: contact {tc:.2e} s, DEM dt {dt:.2e} s, "
        f"{steps:.3g} steps for {t_run * 1e3:.2f} ms (12 T_e)")
    log(f"paper: DEM {dem_h:.1f} h at {per * 1e6:.2f} us per particle-step (the reduced run), gas "
        f"{gas_steps:.0f} steps (the paper's dt_F = tau_eta/{prof['cpl_per_tau']}, one per coupling "
        f"interval) x 1.8-13.5 s = {gas_steps * 1.8 / 3600:.1f}-{gas_steps * 13.5 / 3600:.1f} h, per case "
        "on one core")


def main(argv=None):
    ap = argparse.ArgumentParser(prog="inputs/turbulence/run.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("--profile", choices=sorted(PROFILES), default="reduced")
    ap.add_argument("--out", default=None)
    ap.add_argument("--np", type=int, default=1, help="DEM ranks")
    ap.add_argument("--duration", type=finite, default=None, help="run length in tau_eta")
    ap.add_argument("--effects", default=None, help="lift,magnus,torque or none (default: the profile's)")
    ap.add_argument("--coupling", choices=("two-way", "one-way"), default="two-way")
    ap.add_argument("--dry", action="store_true", help="parameters and cost only")
    ap.add_argument("--analyse-only", action="store_true", help="analyse an existing run in --out")
    a = ap.parse_args(argv)
    prof = dict(PROFILES[a.profile])
    if a.effects is not None:
        prof["effects"] = a.effects
    prof["coupling"] = a.coupling
    out = Path(a.out or ROOT / "out" / f"turbulence-{a.profile}").resolve()
    out.mkdir(parents=True, exist_ok=True)

    def log(msg):
        print(f"turbulence: {msg}", flush=True)
    if a.dry and a.profile == "paper":
        paper_cost(prof, log)
        return 0
    h = make_gas(out, prof, log)
    info = run_case(out, prof, h, a.np, a.duration or prof["duration"], log)
    if a.dry:
        return 0
    if not a.analyse_only:
        write_pops(out / "pops.in", info["populations"], info["L"], info["E"], seed=4711)
        info["wall"] = run_coupled(out, info, a.np, log)
    else:
        info.update(json.loads((out / "results.json").read_text())["info"])
    res = analyse(out, info, log)
    log(f"results in {out} (results.json, turbulence.h5, turbulence.png)")
    return 0 if res else 1


if __name__ == "__main__":
    sys.exit(main())
