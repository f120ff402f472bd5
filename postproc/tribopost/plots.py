"""Figures (PNG, matplotlib Agg, no display needed).

Every function takes numpy arrays in SI units and a PNG path; axes show
scaled units (pC, pC/mm^2, mm^2, ms, uC/kg) for readability.  The CSV files
keep SI units.
"""
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

PC = 1e12          # C -> pC
PC_MM2 = 1e6       # C/m^2 -> pC/mm^2
MM2 = 1e6          # m^2 -> mm^2
MS = 1e3           # s -> ms
UC_KG = 1e6        # C/kg -> uC/kg (= nC/g)

COLORS = ["tab:blue", "tab:red", "tab:green", "tab:orange", "tab:purple", "tab:brown", "tab:pink",
          "tab:gray", "tab:olive", "tab:cyan"]


def _figure(ncols=1, width=5.5, height=4.0):
    fig = Figure(figsize=(width * ncols, height), layout="constrained")
    FigureCanvasAgg(fig)
    axes = [fig.add_subplot(1, ncols, k + 1) for k in range(ncols)]
    return fig, axes


def _save(fig, path, title=None):
    if title:
        fig.suptitle(title)
    fig.savefig(path, dpi=120)
    return path


def charge_pdfs(panels, path, title=None):
    """panels: list of (xlabel, edges, density, scale) -> one histogram panel each."""
    fig, axes = _figure(len(panels), width=4.5)
    for ax, (label, edges, density, scale) in zip(axes, panels):
        e = np.asarray(edges) * scale
        ax.stairs(np.asarray(density) / scale, e, fill=True, alpha=0.6, color="tab:blue")
        ax.set_xlabel(label)
        ax.set_ylabel("probability density")
    return _save(fig, path, title)


def charge_to_mass(runs, path, bins=30, title=None):
    """runs: list of (label, per_particle_q_over_m, sample_q_over_m) in C/kg."""
    fig, (ax,) = _figure()
    for k, (label, per, sample) in enumerate(runs):
        c = COLORS[k % len(COLORS)]
        per = np.asarray(per) * UC_KG
        ax.hist(per, bins=bins, density=True, histtype="step", color=c, label=f"{label}")
        ax.axvline(sample * UC_KG, color=c, ls="--", lw=1)
    ax.set_xlabel(r"charge-to-mass ratio q/m ($\mu$C/kg = nC/g); dashed: sample $\Sigma q/\Sigma m$")
    ax.set_ylabel("probability density")
    ax.legend(fontsize="small")
    return _save(fig, path, title)


def charge_vs_area(area, charge, fit, path, labels=None, title=None):
    """Total charge against total surface area with the least-squares line (disperser Fig. 9b).
    fit: one fit (linear_fit's dict), or a list of (name, fit) pairs, one line each (one per
    material: the paper's slope is a material's)."""
    fig, (ax,) = _figure()
    a = np.asarray(area) * MM2
    q = np.asarray(charge) * PC
    ax.plot(a, q, "o", color="tab:blue")
    if labels:
        for x, y, s in zip(a, q, labels):
            ax.annotate(s, (x, y), textcoords="offset points", xytext=(4, 4), fontsize="x-small")
    xx = np.linspace(0, a.max() * 1.05, 50)
    fits = fit if isinstance(fit, list) else [(None, fit)]
    for k, (name, f) in enumerate(fits):
        slope = f["slope"] * PC / MM2
        ax.plot(xx, slope * xx + f["intercept"] * PC, "-", color=COLORS[(k + 1) % len(COLORS)],
                label=(f"{name}: " if name else "") + f"slope {f['slope'] * PC_MM2:.4g} pC/mm$^2$, $R^2$ = {f['r2']:.4f}")
    ax.set_xlabel(r"total surface area $\Sigma \pi d^2$ (mm$^2$)")
    ax.set_ylabel("total charge (pC)")
    ax.set_xlim(left=0)
    ax.legend(fontsize="small")
    return _save(fig, path, title)


def charge_to_mass_vs_volume(lines, path, title=None):
    """lines: list of (label, volumes in mm^3, |Q|/m in C/kg) -> one line each (disperser Fig. 9a)."""
    fig, (ax,) = _figure()
    for k, (label, vol, qm) in enumerate(lines):
        ax.plot(vol, np.asarray(qm) * UC_KG, "o-", color=COLORS[k % len(COLORS)], label=label)
    ax.set_xlabel(r"sample volume (mm$^3$)")
    ax.set_ylabel(r"|charge-to-mass ratio| (nC/g)")
    ax.set_ylim(bottom=0)
    ax.legend(fontsize="small")
    return _save(fig, path, title)


def cumulative_collisions(t, pp, pw, path, title=None):
    """Cumulative p-p and p-w collisions per particle against time, log-x (disperser Fig. 5)."""
    fig, (ax,) = _figure()
    t = np.asarray(t)
    pos = t > 0
    ax.step(t[pos] * MS, np.asarray(pp)[pos], where="post", color="tab:blue", label="particle-particle")
    ax.step(t[pos] * MS, np.asarray(pw)[pos], where="post", color="tab:red", label="particle-wall")
    if pos.any():
        ax.set_xscale("log")
    ax.set_xlabel("time (ms)")
    ax.set_ylabel("cumulative collisions per particle")
    ax.legend()
    return _save(fig, path, title)


def impact_speed(series, path, speed_label="normal impact speed $v_n$", title=None, max_points=200000):
    """series: list of (label, color, t, v, moving_average) -> scatter + moving average (Fig. 6).

    At most `max_points` events of each kind are drawn (evenly strided); the
    moving average is drawn from all.
    """
    fig, (ax,) = _figure(width=6.5)
    for label, color, t, v, ma in series:
        if len(t) == 0:
            continue
        t = np.asarray(t) * MS
        v, ma = np.asarray(v), np.asarray(ma)
        stride = max(1, -(-len(t) // max_points))
        ax.plot(t[::stride], v[::stride], ".", ms=2, color=color, alpha=0.4,
                label=label if stride == 1 else f"{label} (every {stride}th)")
        ax.plot(t[::stride], ma[::stride], "-", color=color, lw=1.5, label=f"{label}, moving average")
    ax.set_xlabel("time (ms)")
    ax.set_ylabel(f"{speed_label} (m/s)")
    ax.legend(fontsize="small")
    return _save(fig, path, title)


def charge_fit(x, y, fit, path, xlabel, title=None, units="m/s"):
    """q/q_eq against impacts x mean impact speed with y = 1 - exp(-x/C) (disperser Fig. 11)."""
    fig, (ax,) = _figure()
    x = np.asarray(x)
    ax.plot(x, y, ".", color="tab:red", ms=4, label="particles")
    xx = np.linspace(0, max(x.max(), 1e-300) * 1.05, 200)
    ax.plot(xx, -np.expm1(-xx / fit["C"]), "-", color="k",
            label=f"$1-e^{{-x/C}}$, C = {fit['C']:.4g} {units}, $R^2$ = {fit['r2']:.3f}")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(r"final charge / equilibrium charge $q/q_{eq}$")
    ax.set_xlim(left=0)
    ax.legend(fontsize="small")
    return _save(fig, path, title)


def charge_vs_impacts(n, q, types, curves, path, title=None):
    """Charge of each particle against its wall impacts, by type; curves: {type: (n, q_model)} (Eq. 27)."""
    fig, (ax,) = _figure()
    types = np.asarray(types)
    for k, t in enumerate(np.unique(types)):
        c = COLORS[k % len(COLORS)]
        m = types == t
        ax.plot(np.asarray(n)[m], np.asarray(q)[m] * PC, "o", ms=3, alpha=0.6, color=c, label=f"type {t}")
        if int(t) in curves:
            nn, qq = curves[int(t)]
            ax.plot(nn, np.asarray(qq) * PC, "-", color=c, label=f"type {t}: Eq. 27 $q_{{eq}}(1-e^{{-n/n_c}})$")
    ax.set_xlabel("particle-wall impacts n")
    ax.set_ylabel("particle charge q (pC)")
    ax.set_xlim(left=0)
    ax.legend(fontsize="small")
    return _save(fig, path, title)


MM = 1e3           # m -> mm
MG_S = 1e6         # kg/s -> mg/s


def _alpha_label(alpha):
    return rf"$\alpha$ = {alpha:g}"


def duct_pdfs(columns, path, q_edges, y_edges, ylo, qsat=None, title=None):
    """Duct paper Figs. 2/3: upper row PDF of q, lower row PDF of y - ylo; one column per
    image setting.  columns: list of (column title, [(alpha, q_density, y_density), ...])."""
    ncol = len(columns)
    fig = Figure(figsize=(5.0 * ncol, 7.5), layout="constrained")
    FigureCanvasAgg(fig)
    qe = np.asarray(q_edges) * PC
    ye = (np.asarray(y_edges) - ylo) * MM
    for c, (ctitle, curves) in enumerate(columns):
        axq = fig.add_subplot(2, ncol, c + 1)
        axy = fig.add_subplot(2, ncol, ncol + c + 1)
        for k, (alpha, qd, yd) in enumerate(curves):
            col = COLORS[k % len(COLORS)]
            axq.stairs(np.asarray(qd) / PC, qe, color=col, lw=1.5, label=_alpha_label(alpha))
            axy.stairs(np.asarray(yd) / MM, ye, color=col, lw=1.5, label=_alpha_label(alpha))
        if qsat is not None:
            axq.axvline(qsat * PC, color="k", ls="--", lw=0.8, label=r"$q_{sat}$")
        axq.set_title(ctitle)
        axq.set_xlabel("charge per particle q (pC)")
        axq.set_ylabel("PDF (1/pC)")
        axq.set_xlim(qe[0], qe[-1])
        axy.set_xlabel(r"position $y - y_{lo}$ (mm)")
        axy.set_ylabel("PDF (1/mm)")
        axy.set_xlim(ye[0], ye[-1])
        axq.legend(fontsize="small")
        axy.legend(fontsize="small")
    return _save(fig, path, title)


def duct_mean_charge(series, path, title=None):
    """Duct paper Fig. 4: mean charge per particle against alpha.
    series: list of (mdot kg/s, images bool, alpha array, mean q array, sem array)."""
    fig, (ax,) = _figure(width=6.0)
    mdots = sorted({s[0] for s in series})
    for mdot, images, alpha, mean, sem in series:
        col = COLORS[mdots.index(mdot) % len(COLORS)]
        ax.errorbar(alpha, np.asarray(mean) * PC, yerr=np.asarray(sem) * PC, fmt="o-" if images else "s--",
                    color=col, capsize=3, mfc=col if images else "none",
                    label=rf"$\dot m$ = {mdot * MG_S:g} mg/s, {'with' if images else 'without'} images")
    alphas = np.concatenate([np.asarray(s[2], float) for s in series])
    if np.all(alphas > 0) and alphas.max() > 3 * alphas.min():
        ax.set_xscale("log")
    ax.set_xlabel(r"charging efficiency $\alpha$")
    ax.set_ylabel("mean charge per particle (pC)")
    ax.legend(fontsize="small")
    return _save(fig, path, title)


def _smooth(v, w):
    """Moving average over w snapshots of the finite values (NaN stay NaN)."""
    from .analysis import moving_average
    v = np.asarray(v, float).copy()
    ok = np.isfinite(v)
    if w > 1 and ok.any():
        v[ok] = moving_average(v[ok], w)
    return v


def duct_series(series, path, qsat=None, title=None, smooth=1, ref_q=()):
    """Issue 15: per run against time, the mean charge, the fractions at and near q_sat, the
    fraction within L/20 of a plate (dashed: of an inert wall) and <y'^2>/<x'^2> - 1, with
    bands of one standard error; the rms transverse velocities and the number of particles.
    smooth: moving average over this many snapshots (the bands too, not narrowed); ref_q:
    reference mean charges (C), dotted lines (the paper's values).  series: {label: table of tribopost.duct.time_series}."""
    fig = Figure(figsize=(15.0, 7.5), layout="constrained")
    FigureCanvasAgg(fig)
    axes = [fig.add_subplot(2, 3, k + 1) for k in range(6)]
    for k, (label, s) in enumerate(series.items()):
        col = COLORS[k % len(COLORS)]
        t = np.asarray(s["time"], float) * MS
        for ax, key, sem, scale in ((axes[0], "mean_q", "sem_q", PC), (axes[1], "near_qsat", "near_qsat_sem", 100),
                                    (axes[2], "near_plates", "near_plates_sem", 100),
                                    (axes[3], "y2_x2", "y2_x2_sem", 100)):
            v, e = _smooth(s[key], smooth) * scale, _smooth(s[sem], smooth) * scale
            ax.plot(t, v, color=col, lw=1.2, label=label)
            ax.fill_between(t, v - e, v + e, color=col, alpha=0.2, lw=0)
        axes[1].plot(t, _smooth(s["at_qsat"], smooth) * 100, color=col, lw=0.8, ls=":")
        axes[2].plot(t, _smooth(s["near_walls"], smooth) * 100, color=col, lw=0.8, ls="--")
        axes[4].plot(t, _smooth(s["vy_rms"], smooth), color=col, lw=1.2)
        axes[4].plot(t, _smooth(s["vx_rms"], smooth), color=col, lw=0.8, ls="--")
        axes[5].plot(t, np.asarray(s["n"], float), color=col, lw=1.2)
    if qsat is not None:
        axes[0].axhline(qsat * PC, color="k", ls="--", lw=0.8, label=r"$q_{sat}$")
    for k, q in enumerate(ref_q):
        axes[0].axhline(q * PC, color="k", ls=":", lw=1.0, label=f"reference {q:.3g} C" if k == 0 else None)
    axes[0].set_ylabel("mean charge per particle (pC)")
    axes[1].set_ylabel(r"% with q >= 0.9 $q_{sat}$ (dotted: >= 0.99 $q_{sat}$)")
    axes[2].set_ylabel(r"% within L/20 of a plate (dashed: of an inert wall)")
    axes[3].set_ylabel(r"$\langle y^2\rangle / \langle x^2\rangle$ - 1 (%)")
    axes[3].axhline(0, color="k", lw=0.6)
    axes[4].set_ylabel(r"rms $v_y$ (dashed: $v_x$) (m/s)")
    axes[5].set_ylabel("particles in the duct")
    for ax in axes:
        ax.set_xlabel("time (ms)")
    axes[0].legend(fontsize="x-small")
    return _save(fig, path, title)


def duct_ypdf_windows(runs, path, title=None):
    """Issue 15: the PDF of y - ylo per time window, one panel per run.
    runs: [(label, bin edges of y - ylo (m), [(t_lo, t_hi, density or None)])]."""
    n = len(runs)
    ncol = min(n, 4)
    nrow = (n + ncol - 1) // ncol
    fig = Figure(figsize=(4.2 * ncol, 3.4 * nrow), layout="constrained")
    FigureCanvasAgg(fig)
    for k, (label, edges, curves) in enumerate(runs):
        ax = fig.add_subplot(nrow, ncol, k + 1)
        e = np.asarray(edges) * MM
        shown = [c for c in curves if c[2] is not None]
        for j, (lo, hi, d) in enumerate(shown):
            col = _cmap(j / max(1, len(shown) - 1))
            ax.stairs(np.asarray(d) / MM, e, color=col, lw=1.2, label=f"{lo * MS:g}-{hi * MS:g} ms")
        ax.set_title(label, fontsize="small")
        ax.set_xlabel(r"$y - y_{lo}$ (mm)")
        ax.set_ylabel("PDF (1/mm)")
        ax.set_xlim(e[0], e[-1])
        if len(shown) <= 10:
            ax.legend(fontsize="xx-small")
    return _save(fig, path, title)


def _cmap(x, name="viridis"):
    import matplotlib
    return matplotlib.colormaps[name](x)


def duct_picture(x, y, z, c, path, clabel, box=None, ylo=None, yhi=None, vmin=None, vmax=None,
                 title=None, cmap="viridis"):
    """Particles in the duct coloured by `c`: side view (z, y) and cross-section (x, y)."""
    fig = Figure(figsize=(11.0, 4.0), layout="constrained")
    FigureCanvasAgg(fig)
    gs = fig.add_gridspec(1, 2, width_ratios=[2.2, 1.0])
    side, cross = fig.add_subplot(gs[0]), fig.add_subplot(gs[1])
    x, y, z = (np.asarray(a) * MM for a in (x, y, z))
    size = 4.0 if len(x) > 2000 else 10.0
    sc = None
    for ax, h, hl, hk in ((side, z, "z (mm), flow direction", 2), (cross, x, "x (mm)", 0)):
        sc = ax.scatter(h, y, c=c, s=size, cmap=cmap, vmin=vmin, vmax=vmax, linewidths=0)
        ax.set_xlabel(hl)
        ax.set_ylabel("y (mm)")
        if box is not None:
            ax.set_xlim(box[hk][0] * MM, box[hk][1] * MM)
            ax.set_ylim(box[1][0] * MM, box[1][1] * MM)
        for w in (ylo, yhi):
            if w is not None:
                ax.axhline(w * MM, color="k", lw=1.2)
    side.set_title("side view")
    cross.set_title("cross-section")
    cross.set_aspect("equal", adjustable="box")
    fig.colorbar(sc, ax=[side, cross], label=clabel)
    return _save(fig, path, title)
