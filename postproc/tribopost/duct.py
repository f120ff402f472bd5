"""The duct paper's tables (Figs. 2-4) from pooled runs: the charge and y PDFs per alpha with
and without images, and the mean charge per particle against alpha per mass flow rate.
`tribopost duct-pdfs` and `duct-mean-charge` (cli.py) read the dumps, call these and write the
tables and figures."""
import numpy as np

from . import analysis as A

PDF_UNITS = {"alpha": "1", "images": "", "quantity": "", "bin_lo": "quantity", "bin_hi": "quantity",
             "density": "1/quantity", "count": "1"}
RUN_UNITS = {"alpha": "1", "images": "", "files": "", "n_snapshots": "1", "n_samples": "1",
             "mean_q": "C", "std_q": "C", "near_plates": "1", "q_outside": "1", "y_outside": "1"}
MEAN_UNITS = {"mdot": "kg/s", "alpha": "1", "images": "", "files": "", "n_snapshots": "1",
              "n_samples": "1", "mean_q": "C", "std_q": "C", "sem_q": "C"}


def pdf_tables(groups, q_edges, y_edges, ylo, yhi):
    """groups: {(images, alpha): (data with 'q' and 'y', files, n_snapshots)}.  Returns the PDF
    table (columns of PDF_UNITS), the per-run summary (RUN_UNITS) and the curves per column of
    the figure: [(title, [(alpha, q density, y density)])]."""
    rows = {k: [] for k in PDF_UNITS}
    summ = {k: [] for k in RUN_UNITS}
    columns = []
    for images in (False, True):
        keys = sorted(a for (im, a) in groups if im == images)
        if not keys:
            continue
        curves = []
        for alpha in keys:
            data, files, ns = groups[(images, alpha)]
            qd, qc, qout = A.pdf_on_edges(data["q"], q_edges)
            yd, yc, yout = A.pdf_on_edges(data["y"], y_edges)
            curves.append((alpha, qd, yd))
            onoff = "on" if images else "off"
            for name, edges, d, c in (("q", q_edges, qd, qc), ("y", y_edges - ylo, yd, yc)):
                nb = len(d)
                rows["alpha"] += [alpha] * nb
                rows["images"] += [onoff] * nb
                rows["quantity"] += [name] * nb
                rows["bin_lo"] += list(edges[:-1])
                rows["bin_hi"] += list(edges[1:])
                rows["density"] += list(d)
                rows["count"] += list(c)
            st = A.charge_stats(data["q"])
            near = A.near_plates(data["y"], ylo, yhi)
            for k, v in (("alpha", alpha), ("images", onoff), ("files", " ".join(files)), ("n_snapshots", ns),
                         ("n_samples", st["n"]), ("mean_q", st["mean"]), ("std_q", st["std"]),
                         ("near_plates", near), ("q_outside", qout), ("y_outside", yout)):
                summ[k].append(v)
        columns.append(("with images" if images else "without images", curves))
    return rows, summ, columns


def mean_charge_table(groups):
    """groups: {(mdot, images, alpha): (data with 'q', files, n_snapshots)}.  Returns the table
    (MEAN_UNITS) and the series of the figure: [(mdot, images, alphas, means, sems)]."""
    rows = {k: [] for k in MEAN_UNITS}
    series = []
    for mdot, images in sorted({(m, i) for (m, i, _) in groups}):
        alphas = sorted(a for (m, i, a) in groups if m == mdot and i == images)
        means, sems = [], []
        for alpha in alphas:
            data, files, ns = groups[(mdot, images, alpha)]
            st = A.charge_stats(data["q"])
            means.append(st["mean"])
            sems.append(st["sem"])
            onoff = "on" if images else "off"
            for k, v in (("mdot", mdot), ("alpha", alpha), ("images", onoff), ("files", " ".join(files)),
                         ("n_snapshots", ns), ("n_samples", st["n"]), ("mean_q", st["mean"]),
                         ("std_q", st["std"]), ("sem_q", st["sem"])):
                rows[k].append(v)
        series.append((mdot, images, np.array(alphas), np.array(means), np.array(sems)))
    return rows, series


# --------------------------------------------------------------------------- time series (issue 15)

SERIES_UNITS = {"run": "", "step": "1", "time": "s", "n": "1", "mean_q": "C", "sem_q": "C",
                "at_qsat": "1", "at_qsat_sem": "1", "near_qsat": "1", "near_qsat_sem": "1",
                "near_plates": "1", "near_plates_sem": "1", "near_walls": "1", "near_walls_sem": "1",
                "y2_x2": "1", "y2_x2_sem": "1", "vx_rms": "m/s", "vy_rms": "m/s"}
WINDOW_UNITS = {"run": "", "t_lo": "s", "t_hi": "s", "n_snapshots": "1", "n_blocks": "1"}
# the measures of a snapshot that the windows average (each with a block standard error)
MEASURES = ("mean_q", "at_qsat", "near_qsat", "near_plates", "near_walls", "y2_x2", "vx_rms", "vy_rms")
MEASURE_UNITS = {"mean_q": "C", "at_qsat": "1", "near_qsat": "1", "near_plates": "1", "near_walls": "1",
                 "y2_x2": "1", "vx_rms": "m/s", "vy_rms": "m/s"}
AT_QSAT = 0.99       # "at q_sat": q >= 0.99 q_sat
NEAR_QSAT = 0.9      # "near q_sat": q >= 0.9 q_sat


def _fraction(mask):
    n = mask.size
    p = float(np.mean(mask))
    return p, float(np.sqrt(p * (1.0 - p) / n)) if n > 1 else float("nan")


def snapshot_measures(q, x, y, qsat, xlim, ylim, band=0.05, vx=None, vy=None):
    """The measures of one snapshot of the duct (conducting plates at y = ylim, inert walls at
    x = xlim): n, the mean charge and its standard error, the fractions at q_sat (q >= 0.99 q_sat)
    and near it (>= 0.9 q_sat), within band * L_y of a plate and within band * L_x of an inert
    wall (binomial standard errors), and <y'^2>/<x'^2> - 1 about the duct axis (the gathering at
    the plates beyond what the walls do to both directions), its standard error by the delta
    method; with vx and vy, their root mean squares (the transverse granular temperature: the
    paper's contacts at 1e-7 s return impacts faster than they went in).  Returns a dict; NaN for
    the measures of an empty snapshot (and for vx_rms, vy_rms without velocities)."""
    q, x, y = (np.asarray(a, float) for a in (q, x, y))
    n = q.size
    out = {"n": n}
    if n == 0:
        for k in SERIES_UNITS:
            if k not in ("run", "step", "time", "n"):
                out[k] = float("nan")
        return out
    out["mean_q"] = float(np.mean(q))
    out["sem_q"] = float(np.std(q, ddof=1) / np.sqrt(n)) if n > 1 else float("nan")
    out["at_qsat"], out["at_qsat_sem"] = _fraction(q >= AT_QSAT * qsat)
    out["near_qsat"], out["near_qsat_sem"] = _fraction(q >= NEAR_QSAT * qsat)
    wy, wx = band * (ylim[1] - ylim[0]), band * (xlim[1] - xlim[0])
    out["near_plates"], out["near_plates_sem"] = _fraction((y < ylim[0] + wy) | (y > ylim[1] - wy))
    out["near_walls"], out["near_walls_sem"] = _fraction((x < xlim[0] + wx) | (x > xlim[1] - wx))
    a = (y - 0.5 * (ylim[0] + ylim[1])) ** 2
    b = (x - 0.5 * (xlim[0] + xlim[1])) ** 2
    A_, B_ = a.mean(), b.mean()
    r = A_ / B_
    out["y2_x2"] = float(r - 1.0)
    if n > 1:
        cov = np.cov(a, b, ddof=1)
        var = r * r / n * (cov[0, 0] / A_ ** 2 + cov[1, 1] / B_ ** 2 - 2.0 * cov[0, 1] / (A_ * B_))
        out["y2_x2_sem"] = float(np.sqrt(max(var, 0.0)))
    else:
        out["y2_x2_sem"] = float("nan")
    for k, v in (("vx_rms", vx), ("vy_rms", vy)):
        out[k] = float(np.sqrt(np.mean(np.asarray(v, float) ** 2))) if v is not None else float("nan")
    return out


def time_series(snapshots, qsat, xlim, ylim, run="", band=0.05):
    """snapshots: iterable of (step, time s, dict with 'q', 'x', 'y' and optionally 'vx', 'vy')
    -> table (SERIES_UNITS), one row per snapshot."""
    rows = {k: [] for k in SERIES_UNITS}
    for step, time, d in snapshots:
        m = snapshot_measures(d["q"], d["x"], d["y"], qsat, xlim, ylim, band, d.get("vx"), d.get("vy"))
        m.update(run=run, step=int(step), time=float(time))
        for k in SERIES_UNITS:
            rows[k].append(m[k])
    return rows


def block_mean(t, v, t_lo, t_hi, block):
    """Mean of the values v(t) with t_lo <= t < t_hi (NaN values left out) and its standard
    error from the means of consecutive blocks of `block` seconds (the snapshots are
    correlated over about a residence time: the blocks should be longer). Returns
    (mean, sem, n_values, n_blocks); sem is NaN with fewer than two blocks."""
    t, v = np.asarray(t, float), np.asarray(v, float)
    sel = (t >= t_lo) & (t < t_hi) & np.isfinite(v)
    t, v = t[sel], v[sel]
    if v.size == 0:
        return float("nan"), float("nan"), 0, 0
    k = np.floor((t - t_lo) / block + 1e-9).astype(int)
    means = np.array([v[k == j].mean() for j in np.unique(k)])
    nb = means.size
    sem = float(np.std(means, ddof=1) / np.sqrt(nb)) if nb > 1 else float("nan")
    return float(v.mean()), sem, int(v.size), int(nb)


def window_table(series, edges, block):
    """series: {run: table of time_series}; edges: window bounds in s.  Returns the table of the
    window means with block standard errors (WINDOW_UNITS + MEASURE and MEASURE_sem columns)."""
    units = dict(WINDOW_UNITS)
    for m in MEASURES:
        units[m] = MEASURE_UNITS[m]
        units[m + "_sem"] = MEASURE_UNITS[m]
    rows = {k: [] for k in units}
    for run, s in series.items():
        for lo, hi in zip(edges[:-1], edges[1:]):
            nsnap = nblk = 0
            for m in MEASURES:
                mean, sem, nsnap, nblk = block_mean(s["time"], s[m], lo, hi, block)
                rows[m].append(mean)
                rows[m + "_sem"].append(sem)
            rows["run"].append(run)
            rows["t_lo"].append(lo)
            rows["t_hi"].append(hi)
            rows["n_snapshots"].append(nsnap)
            rows["n_blocks"].append(nblk)
    return rows, units


YPDF_UNITS = {"run": "", "t_lo": "s", "t_hi": "s", "n_samples": "1", "bin_lo": "m", "bin_hi": "m", "density": "1/m"}


def y_pdf_windows(snapshots, edges, windows, ylo, run=""):
    """The y distribution against time: snapshots as for time_series; the pooled PDF of y - ylo
    on `edges` (absolute y) in each window [t_lo, t_hi) of `windows`.  Returns (table of
    YPDF_UNITS, [(t_lo, t_hi, density or None)])."""
    edges = np.asarray(edges, float)
    pooled = [[] for _ in windows]
    for _, time, d in snapshots:
        for k, (lo, hi) in enumerate(windows):
            if lo <= time < hi:
                pooled[k].append(np.asarray(d["y"], float))
    rows = {k: [] for k in YPDF_UNITS}
    curves = []
    for (lo, hi), ys in zip(windows, pooled):
        y = np.concatenate(ys) if ys else np.zeros(0)
        if y.size == 0:
            curves.append((lo, hi, None))
            continue
        dens, _, _ = A.pdf_on_edges(y, edges)
        curves.append((lo, hi, dens))
        nb = len(dens)
        rows["run"] += [run] * nb
        rows["t_lo"] += [lo] * nb
        rows["t_hi"] += [hi] * nb
        rows["n_samples"] += [int(y.size)] * nb
        rows["bin_lo"] += list(edges[:-1] - ylo)
        rows["bin_hi"] += list(edges[1:] - ylo)
        rows["density"] += list(dens)
    return rows, curves


TREND_UNITS = {"run": "", "measure": "", "t_lo": "s", "t_hi": "s", "n_blocks": "1", "mean": "measure",
               "slope": "measure/s", "slope_sem": "measure/s"}


def block_trend(t, v, t_lo, t_hi, block):
    """The drift of v(t) over [t_lo, t_hi): the least-squares line through the means of blocks of
    `block` seconds (at the blocks' mean times), its slope and the slope's standard error
    sqrt(SS_res / (n - 2) / S_tt) (NaN with fewer than three blocks).  A runaway shows as a
    slope many standard errors above zero.  Returns (mean, slope, slope_sem, n_blocks)."""
    t, v = np.asarray(t, float), np.asarray(v, float)
    sel = (t >= t_lo) & (t < t_hi) & np.isfinite(v)
    t, v = t[sel], v[sel]
    if v.size == 0:
        return float("nan"), float("nan"), float("nan"), 0
    k = np.floor((t - t_lo) / block + 1e-9).astype(int)
    ids = np.unique(k)
    tb = np.array([t[k == j].mean() for j in ids])
    vb = np.array([v[k == j].mean() for j in ids])
    n = ids.size
    if n < 2:
        return float(v.mean()), float("nan"), float("nan"), int(n)
    fit = A.linear_fit(tb, vb)
    if n < 3:
        return float(v.mean()), fit["slope"], float("nan"), int(n)
    res = vb - (fit["slope"] * tb + fit["intercept"])
    stt = float(np.sum((tb - tb.mean()) ** 2))
    return float(v.mean()), fit["slope"], float(np.sqrt(np.sum(res ** 2) / (n - 2) / stt)), int(n)
