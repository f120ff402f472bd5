"""Analyses of charge and collision data: plain functions on numpy arrays (SI units).

Equation numbers refer to the disperser paper (disperser-condenser-charging.md)
unless said otherwise; see docs/postproc.md.
"""
import numpy as np

# --------------------------------------------------------------------------- per-type values


def parse_per_type(tokens):
    """Parse a command-line value that may be given per particle type.

    ``["-2.9e-13"]`` -> -2.9e-13;  ``["1:-2.9e-13", "2:-9e-13"]`` -> {1: -2.9e-13, 2: -9e-13};
    a plain value next to TYPE:VALUE pairs is the default for the other types
    (key None).
    """
    if isinstance(tokens, (int, float)):
        return float(tokens)
    if isinstance(tokens, str):
        tokens = tokens.replace(",", " ").split()
    tokens = [t.strip() for t in tokens if t.strip()]
    if not tokens:
        raise ValueError("no value given")
    if len(tokens) == 1 and ":" not in tokens[0]:
        return float(tokens[0])
    out = {}
    for t in tokens:
        if ":" in t:
            k, v = t.split(":", 1)
            try:
                key = int(k)
            except ValueError:
                raise ValueError(f"'{t}': the type before ':' must be an integer") from None
        else:
            key, v = None, t
        if key in out:
            raise ValueError(f"type {key if key is not None else '(default)'} is given twice")
        try:
            out[key] = float(v)
        except ValueError:
            raise ValueError(f"'{t}': '{v}' is not a number") from None
    return out


def per_type_values(spec, types=None, n=None, name="value"):
    """Per-particle array from a scalar or a {type: value} dict (key None: default)."""
    if spec is None:
        return None
    if not isinstance(spec, dict):
        size = len(types) if types is not None else (n if n is not None else 1)
        return np.full(size, float(spec))
    if types is None:
        raise ValueError(f"{name} is given per type but the particle types are not known")
    types = np.asarray(types)
    out = np.empty(len(types))
    for t in np.unique(types):
        key = int(t)
        if key in spec:
            out[types == t] = spec[key]
        elif None in spec:
            out[types == t] = spec[None]
        else:
            raise ValueError(f"{name} is not given for particle type {key} "
                             f"(given for types {sorted(k for k in spec if k is not None)})")
    return out


# --------------------------------------------------------------------------- charges


def surface_area(radius):
    """Particle surface area pi d^2 = 4 pi r^2 (m^2)."""
    r = np.asarray(radius, float)
    return 4.0 * np.pi * r ** 2


def surface_charge_density(q, radius):
    """sigma = q / (pi d^2) (C/m^2)."""
    return np.asarray(q, float) / surface_area(radius)


def saturation_charge(radius, sigma_sat):
    """q_sat = sigma_sat pi d^2 (C) (duct paper Eq. 23)."""
    return np.asarray(sigma_sat, float) * surface_area(radius)


def histogram_pdf(values, bins=30, range=None):
    """Probability density of `values`: (edges, density, counts); density integrates to 1."""
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        raise ValueError("no finite values to histogram")
    if range is None and v.min() == v.max():
        c = v[0]
        half = 0.5 * abs(c) if c != 0 else 0.5
        range = (c - half, c + half)
    counts, edges = np.histogram(v, bins=bins, range=range)
    width = np.diff(edges)
    density = counts / (counts.sum() * width)
    return edges, density, counts


def charge_to_mass(q, mass):
    """(sample charge-to-mass ratio sum(q)/sum(m), per-particle q/m), both in C/kg."""
    q = np.asarray(q, float)
    m = np.asarray(mass, float)
    return q.sum() / m.sum(), q / m


def total_charge_and_area(q, radius, absolute=True):
    """(total charge |sum q| (or signed), total surface area sum pi d^2) of a sample: (C, m^2)."""
    Q = float(np.sum(np.asarray(q, float)))
    return (abs(Q) if absolute else Q), float(np.sum(surface_area(radius)))


def linear_fit(x, y, through_origin=False):
    """Least-squares line y = slope x + intercept (intercept 0 with through_origin).

    Returns dict(slope, intercept, r2); r2 = 1 - SS_res / SS_tot (SS_tot about the mean of y).
    """
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    if x.size != y.size or x.size == 0:
        raise ValueError("x and y must be non-empty and of equal length")
    if through_origin:
        slope, intercept = float(np.dot(x, y) / np.dot(x, x)), 0.0
    else:
        if x.size < 2 or np.all(x == x[0]):
            raise ValueError("a line with an intercept needs at least two different x values")
        slope, intercept = (float(c) for c in np.polyfit(x, y, 1))
    return {"slope": slope, "intercept": intercept, "r2": r_squared(y, slope * x + intercept)}


def r_squared(y, yfit):
    """Coefficient of determination 1 - SS_res/SS_tot (nan when y is constant)."""
    y = np.asarray(y, float)
    ss_res = float(np.sum((y - np.asarray(yfit, float)) ** 2))
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    return 1.0 - ss_res / ss_tot if ss_tot > 0 else float("nan")


def eq27(n, q_eq, n_c):
    """Charge after n wall impacts, q(n) = q_eq (1 - exp(-n/n_c)) (Eq. 27)."""
    return np.asarray(q_eq, float) * -np.expm1(-np.asarray(n, float) / np.asarray(n_c, float))


# --------------------------------------------------------------------------- collisions


def impacts_per_particle(ids, event_id, partner, wall):
    """(n_wall, n_pair): wall and pair impacts of each particle in `ids`, counted from events.

    A pair event counts once for `event_id` and once for `partner`.
    """
    ids = np.asarray(ids)
    event_id, partner, wall = (np.asarray(a) for a in (event_id, partner, wall))
    pw = wall >= 0
    pp = partner >= 0
    return _count(ids, event_id[pw]), _count(ids, np.concatenate([event_id[pp], partner[pp]]))


def _count(ids, hits):
    u, c = np.unique(hits, return_counts=True)
    pos = np.searchsorted(u, ids)
    pos = np.clip(pos, 0, max(len(u) - 1, 0))
    out = np.zeros(len(ids), dtype=np.int64)
    if len(u):
        found = u[pos] == ids
        out[found] = c[pos[found]]
    return out


def impact_statistics(partner, wall, speed, n_particles):
    """Impact statistics of a sample (disperser Table 4).

    partner, wall: the event-log columns; speed: impact speed of each event
    (m/s); n_particles: number of particles N in the sample.
    Per-particle p-p impacts = 2 n_pp / N (a pair event involves two
    particles), p-w impacts = n_pw / N.  Speeds are means and maxima over
    events (nan when there are none of that kind).
    """
    partner, wall = np.asarray(partner), np.asarray(wall)
    v = np.asarray(speed, float)
    pp, pw = partner >= 0, wall >= 0
    if n_particles <= 0:
        raise ValueError("the number of particles must be positive")

    def _m(a, f):
        return float(f(a)) if a.size else float("nan")

    return {
        "n_particles": int(n_particles),
        "n_pp_events": int(pp.sum()),
        "n_pw_events": int(pw.sum()),
        "pp_impacts_per_particle": 2.0 * pp.sum() / n_particles,
        "pw_impacts_per_particle": pw.sum() / n_particles,
        "pp_speed_mean": _m(v[pp], np.mean),
        "pp_speed_max": _m(v[pp], np.max),
        "pw_speed_mean": _m(v[pw], np.mean),
        "pw_speed_max": _m(v[pw], np.max),
    }


#: units of the impact_statistics entries
IMPACT_STAT_UNITS = {
    "n_particles": "1", "n_pp_events": "1", "n_pw_events": "1",
    "pp_impacts_per_particle": "1", "pw_impacts_per_particle": "1",
    "pp_speed_mean": "m/s", "pp_speed_max": "m/s", "pw_speed_mean": "m/s", "pw_speed_max": "m/s",
}


def cumulative_collisions(time, partner, wall, n_particles):
    """Cumulative collisions per particle against time (disperser Fig. 5).

    Returns (t, pp, pw): t the sorted distinct event times (s); pp[k] =
    2 * (pair events with time <= t[k]) / N; pw[k] = (wall events with time
    <= t[k]) / N.
    """
    time = np.asarray(time, float)
    partner, wall = np.asarray(partner), np.asarray(wall)
    t = np.unique(time)
    tpp = np.sort(time[partner >= 0])
    tpw = np.sort(time[wall >= 0])
    pp = 2.0 * np.searchsorted(tpp, t, side="right") / n_particles
    pw = np.searchsorted(tpw, t, side="right") / float(n_particles)
    return t, pp, pw


def moving_average(values, window, centered=True):
    """Moving average over `window` consecutive values (fewer at the ends).

    centered: the window is values[k - window//2 : k + window//2 + 1] (for
    odd window; an even window reaches one further back); else it trails,
    values[k - window + 1 : k + 1].
    """
    v = np.asarray(values, float)
    n = v.size
    if n == 0:
        return v.copy()
    w = int(max(1, window))
    c = np.concatenate([[0.0], np.cumsum(v)])
    k = np.arange(n)
    if centered:
        lo = np.maximum(k - w // 2, 0)
        hi = np.minimum(k - w // 2 + w, n)
    else:
        lo = np.maximum(k - w + 1, 0)
        hi = k + 1
    return (c[hi] - c[lo]) / (hi - lo)


def impact_speed_sums(ids, event_id, partner, wall, speed, impacts="wall"):
    """(n, sum_v) per particle of `ids`: number of impacts and the sum of their speeds.

    n * mean impact speed = sum_v (the x of disperser Fig. 11).  impacts:
    'wall' (only particle-wall events), 'pair' or 'all' (pair events count for
    both particles).
    """
    ids = np.asarray(ids)
    event_id, partner, wall = (np.asarray(a) for a in (event_id, partner, wall))
    v = np.asarray(speed, float)
    pw, pp = wall >= 0, partner >= 0
    who, vv = [], []
    if impacts in ("wall", "all"):
        who.append(event_id[pw])
        vv.append(v[pw])
    if impacts in ("pair", "all"):
        who += [event_id[pp], partner[pp]]
        vv += [v[pp], v[pp]]
    if impacts not in ("wall", "pair", "all"):
        raise ValueError(f"impacts must be 'wall', 'pair' or 'all', not '{impacts}'")
    who = np.concatenate(who) if who else np.zeros(0, int)
    vv = np.concatenate(vv) if vv else np.zeros(0)
    order = np.argsort(ids)
    sids = ids[order]
    pos = np.searchsorted(sids, who)
    ok = (pos < len(sids)) & (sids[np.clip(pos, 0, len(sids) - 1)] == who) if len(sids) else np.zeros(len(who), bool)
    n = np.zeros(len(ids), np.int64)
    s = np.zeros(len(ids))
    np.add.at(n, order[pos[ok]], 1)
    np.add.at(s, order[pos[ok]], vv[ok])
    return n, s


def final_charges(event_id, partner, dq, q_before, q_partner_before):
    """(ids, q): the charge of every particle after its last event in the log.

    `id` ends an event with q_before - dq, a partner with q_partner_before + dq
    (Eqs. 15-16).  Events are taken in the order given (the log's time order).
    """
    event_id, partner = np.asarray(event_id), np.asarray(partner)
    dq, qb, qpb = (np.asarray(a, float) for a in (dq, q_before, q_partner_before))
    k = np.arange(len(event_id))
    pp = partner >= 0
    who = np.concatenate([event_id, partner[pp]])
    when = np.concatenate([k, k[pp]])
    q_after = np.concatenate([qb - dq, qpb[pp] + dq[pp]])
    order = np.lexsort((when, who))
    who, q_after = who[order], q_after[order]
    last = np.ones(len(who), bool)
    last[:-1] = who[1:] != who[:-1]
    return who[last], q_after[last]


# --------------------------------------------------------------------------- Fig. 11 fit


def saturation_model(x, C):
    """y = 1 - exp(-x / C)."""
    return -np.expm1(-np.asarray(x, float) / C)


def fit_saturation(x, y, C0=None):
    """Least-squares fit of y = 1 - exp(-x/C) (disperser Fig. 11).

    Returns dict(C, r2, C_stderr, n).  C has the units of x (m/s when x is
    impacts times mean impact speed).
    """
    from scipy.optimize import curve_fit

    x = np.asarray(x, float)
    y = np.asarray(y, float)
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    if x.size < 1 or not np.any(x > 0):
        raise ValueError("the fit needs at least one point with x > 0")
    if C0 is None:
        sel = (x > 0) & (y > 0) & (y < 1)
        C0 = float(np.median(-x[sel] / np.log1p(-y[sel]))) if sel.any() else float(np.mean(x[x > 0]))
    scale = C0

    def f(xx, c):
        return -np.expm1(-xx / (c * scale))

    popt, pcov = curve_fit(f, x, y, p0=[1.0], bounds=(1e-12, np.inf), xtol=1e-15, ftol=1e-15, gtol=1e-15,
                           method="trf")
    C = float(popt[0] * scale)
    err = float(np.sqrt(pcov[0, 0]) * scale) if np.all(np.isfinite(pcov)) else float("nan")
    return {"C": C, "r2": r_squared(y, saturation_model(x, C)), "C_stderr": err, "n": int(x.size)}


# --------------------------------------------------------------------------- duct paper (Figs. 2-4)


def parse_run(text, fields):
    """Split a run specification 'A:B:...:PATH' into len(fields) parts; the last part (a path)
    may itself contain ':'.  Returns a dict field -> string."""
    parts = str(text).split(":", len(fields) - 1)
    if len(parts) != len(fields) or not all(parts):
        raise ValueError(f"'{text}': expected {':'.join(f.upper() for f in fields)}")
    return dict(zip(fields, parts))


def parse_images(text):
    """'on'/'off' (also yes/no, true/false, 1/0, with/without) -> bool."""
    t = str(text).strip().lower()
    if t in ("on", "yes", "true", "1", "with", "images"):
        return True
    if t in ("off", "no", "false", "0", "without", "noimages"):
        return False
    raise ValueError(f"'{text}': IMAGES must be on or off")


_MDOT_UNITS = {"kg/s": 1.0, "g/s": 1e-3, "mg/s": 1e-6, "ug/s": 1e-9}


def parse_mass_flow(text):
    """Mass flow rate in kg/s from '1e-5', '1e-5kg/s', '10mg/s', '0.01g/s'."""
    t = str(text).strip().lower().replace(" ", "")
    for u in sorted(_MDOT_UNITS, key=len, reverse=True):
        if t.endswith(u):
            return float(t[: -len(u)]) * _MDOT_UNITS[u]
    return float(t)


def pdf_edges(arrays, bins=30, range=None, include=()):
    """Common bin edges for several samples: `bins` equal bins over `range`, or over the
    smallest interval holding all values of `arrays` and the numbers in `include`."""
    if range is not None:
        lo, hi = float(range[0]), float(range[1])
    else:
        vals = [np.asarray(a, float)[np.isfinite(a)] for a in arrays]
        vals = [v for v in vals if v.size] + [np.asarray(include, float).reshape(-1)]
        allv = np.concatenate(vals) if vals else np.zeros(0)
        if allv.size == 0:
            raise ValueError("no finite values to histogram")
        lo, hi = float(allv.min()), float(allv.max())
        if lo == hi:
            half = 0.5 * abs(lo) if lo != 0 else 0.5
            lo, hi = lo - half, hi + half
    if not hi > lo:
        raise ValueError(f"empty histogram range [{lo}, {hi}]")
    return np.linspace(lo, hi, int(bins) + 1)


def pdf_on_edges(values, edges):
    """(density, counts, n_outside) of `values` on the given bin edges.

    density_k = counts_k / (N Delta_k) with N = all finite values, so that
    sum_k density_k Delta_k = 1 - n_outside / N (1 when every value is in range).
    """
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        raise ValueError("no finite values to histogram")
    edges = np.asarray(edges, float)
    counts, _ = np.histogram(v, bins=edges)
    density = counts / (v.size * np.diff(edges))
    return density, counts, int(v.size - counts.sum())


def near_plates(y, ylo, yhi, band=0.05):
    """Fraction of the positions y within band * (yhi - ylo) of either plate (the gathering of
    Figs. 2-3; a uniform spread of centres, which keep one radius from the plates, gives a bit
    less than 2 band)."""
    y = np.asarray(y, float)
    if y.size == 0:
        raise ValueError("no particles")
    w = band * (yhi - ylo)
    return float(np.mean((y < ylo + w) | (y > yhi - w)))


def charge_stats(q):
    """Mean charge per particle of a (pooled) sample: dict(n, mean, std, sem, mean_abs) in C."""
    q = np.asarray(q, float)
    if q.size == 0:
        raise ValueError("no particles")
    std = float(np.std(q, ddof=1)) if q.size > 1 else 0.0
    return {"n": int(q.size), "mean": float(np.mean(q)), "std": std, "sem": std / np.sqrt(q.size),
            "mean_abs": float(np.mean(np.abs(q)))}
