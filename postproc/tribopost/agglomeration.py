"""Collision, sticking and agglomerate statistics of particles in turbulence (turbulence paper,
section 3: Eqs. 3.1-3.12), as a library.  Every function takes plain arrays (SI units):

    saffman_turner_kernel(eps, nu, r_p)            Gamma_0, Eq. 3.2                    [m^3/s]
    collision_kernel(n_coll, n_p, volume, T)       Gamma = 2 Ndot_c / n0^2, Eq. 3.1    [m^3/s]
    rdf(x, box, edges)                             g(r) in a periodic box               [1]
    radial_relative_velocity(x, v, box, lo, hi)    <|w_r|> of pairs at lo <= r < hi     [m/s]
    spherical_kernel(R, g_R, wr_abs)               2 pi R^2 g(R) <|w_r|>                [m^3/s]
    kernel_decomposition(gamma_eq, gamma_0, g_d)   Gamma_pref, Gamma_sling, Eqs. 3.3-3.4
    grouped_collisions(vc, stuck, nbins)           N_c,i, N_s,i, theta_i, v_c,i, Eqs. 3.5, 3.8
    adhesion_number(gamma, rho_p, vc, r_p)         Ad_n = gamma / (rho_p v_c^2 r_p), Eq. 3.7
    sticking_probability(ad, a, ad_c)              logistic, Eq. 3.9
    fit_sticking(ad, theta, n)                     (a, Ad_C) and their standard errors
    agglomerates(n, bonds)                         cluster label of every particle (each in one)
    gyration_radii(x, labels, bonds, box)          R_g per agglomerate, Eq. 3.11
    fractal_fit(A, Rg, r_p)                        (D_f, k_f) with errors, Eq. 3.12
    read_local_dump(path)                          frames of a LIGGGHTS local dump
    contact_events(frames, box, stick_steps, dt)   collisions (v_c, stuck) and final bonds
    crossing_collisions(frames, box, R)            ghost collisions: pairs coming within R

The paper prints "log" in Eq. 3.9 without a base; `base` (default 10) says which.
"""
import math

import numpy as np


# ------------------------------------------------------------------ collision kernel
def saffman_turner_kernel(eps, nu, r_p):
    """Eq. 3.2: Gamma_0 = (8 pi eps / (15 nu))^(1/2) (2 r_p)^3 (inertia-free, neutral)."""
    return math.sqrt(8.0 * math.pi * eps / (15.0 * nu)) * (2.0 * r_p) ** 3


def collision_kernel(n_coll, n_p, volume, duration):
    """Eq. 3.1: Gamma = 2 Ndot_c / n0^2, Ndot_c = n_coll / (volume duration), n0 = n_p / volume."""
    n0 = n_p / volume
    return 2.0 * n_coll / (volume * duration) / n0 ** 2


def _pairs(x, box, rmax):
    """(i, j, d_ij) of all pairs closer than rmax in a periodic box (minimum image)."""
    from scipy.spatial import cKDTree
    x = np.mod(np.asarray(x, float), box)
    tree = cKDTree(x, boxsize=box)
    p = tree.query_pairs(rmax, output_type="ndarray")
    d = x[p[:, 1]] - x[p[:, 0]]
    d -= box * np.rint(d / box)
    return p[:, 0], p[:, 1], d


def rdf(x, box, edges):
    """Radial distribution function g on the shells [edges[k], edges[k+1]) of N points in a
    periodic box of side `box` (scalar or 3): pair counts over the ideal-gas count
    N (N - 1) / 2 * shell volume / V.  Returns (centres, g, counts)."""
    box = np.broadcast_to(np.asarray(box, float), (3,))
    edges = np.asarray(edges, float)
    n = len(x)
    i, j, d = _pairs(x, box, edges[-1])
    r = np.linalg.norm(d, axis=1)
    counts, _ = np.histogram(r, bins=edges)
    vol = float(np.prod(box))
    ideal = 0.5 * n * (n - 1) * (4.0 / 3.0 * math.pi * (edges[1:] ** 3 - edges[:-1] ** 3)) / vol
    return 0.5 * (edges[1:] + edges[:-1]), counts / ideal, counts


def radial_relative_velocity(x, v, box, r_lo, r_hi):
    """Mean |w_r| of the pairs at r_lo <= r < r_hi, w_r = (v_j - v_i) . (x_j - x_i) / r, and the
    mean approach speed <-w_r; w_r < 0> times the fraction approaching.  Returns
    (mean |w_r|, mean inward flux -<w_r H(-w_r)>, number of pairs)."""
    box = np.broadcast_to(np.asarray(box, float), (3,))
    v = np.asarray(v, float)
    i, j, d = _pairs(x, box, r_hi)
    r = np.linalg.norm(d, axis=1)
    keep = r >= r_lo
    i, j, d, r = i[keep], j[keep], d[keep], r[keep]
    wr = np.einsum("ij,ij->i", v[j] - v[i], d) / r
    if wr.size == 0:
        return 0.0, 0.0, 0
    return float(np.abs(wr).mean()), float(-np.minimum(wr, 0).mean()), int(wr.size)


def spherical_kernel(R, g_R, wr_abs):
    """The spherical formulation of the kernel: Gamma = 2 pi R^2 g(R) <|w_r|> (Wang, Wexler &
    Zhou 2000), R the collision distance (2 r_p)."""
    return 2.0 * math.pi * R * R * g_R * wr_abs


def kernel_decomposition(gamma_eq, gamma_0, g_contact):
    """Eqs. 3.3-3.4: Gamma_pref = Gamma_0 g(d_p), Gamma_sling = Gamma_eq - Gamma_pref."""
    pref = gamma_0 * g_contact
    return pref, gamma_eq - pref


# ------------------------------------------------------------------ sticking
def grouped_collisions(vc, stuck, nbins=10, lo=None, hi=None):
    """Collision events grouped by normal collision speed on `nbins` log-spaced intervals
    (section 3.3): dict of edges, v_ci (median speed of each group), N_c, N_s, theta = N_s/N_c
    (Eq. 3.8; nan where N_c = 0)."""
    vc = np.asarray(vc, float)
    stuck = np.asarray(stuck, bool)
    if vc.size == 0 or np.any(vc <= 0):
        raise ValueError("collision speeds must be positive (and some given)")
    lo = vc.min() if lo is None else lo
    hi = vc.max() if hi is None else hi
    edges = np.geomspace(lo, hi * (1 + 1e-12), nbins + 1)
    k = np.clip(np.searchsorted(edges, vc, side="right") - 1, 0, nbins - 1)
    nc = np.bincount(k, minlength=nbins)
    ns = np.bincount(k, weights=stuck.astype(float), minlength=nbins).astype(int)
    med = np.array([np.median(vc[k == b]) if nc[b] else np.nan for b in range(nbins)])
    with np.errstate(invalid="ignore", divide="ignore"):
        theta = np.where(nc > 0, ns / np.maximum(nc, 1), np.nan)
    return dict(edges=edges, v_ci=med, N_c=nc, N_s=ns, theta=theta)


def adhesion_number(gamma, rho_p, vc, r_p):
    """Eq. 3.7 (restated): Ad_n = gamma / (rho_p v_c^2 r_p), gamma the surface energy [J/m^2]."""
    return gamma / (rho_p * np.asarray(vc, float) ** 2 * r_p)


def sticking_probability(ad, a, ad_c, base=10.0):
    """Eq. 3.9: theta = 1 / (1 + exp(-a (log Ad_n - log Ad_C))), log to `base`."""
    lg = np.log(np.asarray(ad, float) / ad_c) / math.log(base)
    return 1.0 / (1.0 + np.exp(-a * lg))


def fit_sticking(ad, theta, n=None, base=10.0, guess=(10.0, None)):
    """Least-squares fit of Eq. 3.9 to grouped (Ad_n, theta) points, weighted by the binomial
    variance with n events per group.  Returns (a, Ad_C, sigma_a, sigma_Ad_C)."""
    from scipy.optimize import curve_fit
    ad = np.asarray(ad, float)
    theta = np.asarray(theta, float)
    n = np.ones_like(ad) if n is None else np.asarray(n, float)
    lg = np.log(ad) / math.log(base)
    p0 = (guess[0], np.median(lg) if guess[1] is None else math.log(guess[1]) / math.log(base))
    sig = np.sqrt(np.clip(theta * (1 - theta), 0.01, None) / n)

    def f(x, a, c):
        return 1.0 / (1.0 + np.exp(-a * (x - c)))
    (a, c), cov = curve_fit(f, lg, theta, p0=p0, sigma=sig, absolute_sigma=True, maxfev=20000)
    ad_c = base ** c
    return float(a), float(ad_c), float(math.sqrt(cov[0, 0])), float(ad_c * math.log(base) * math.sqrt(cov[1, 1]))


# ------------------------------------------------------------------ agglomerates
def agglomerates(n, bonds):
    """Cluster label (0..n_clusters-1) of each of n particles joined by the bonds (pairs of
    indices): connected components, every particle in exactly one agglomerate."""
    parent = np.arange(n)

    def find(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i
    for i, j in np.asarray(bonds, int).reshape(-1, 2):
        ri, rj = find(i), find(j)
        if ri != rj:
            parent[max(ri, rj)] = min(ri, rj)
    roots = np.array([find(i) for i in range(n)])
    _, labels = np.unique(roots, return_inverse=True)
    return labels


def size_fractions(labels):
    """P(A): the fraction of particles in agglomerates of A primary particles (dict A -> P)."""
    sizes = np.bincount(labels)
    a, count = np.unique(sizes, return_counts=True)
    return {int(k): float(k * c / len(labels)) for k, c in zip(a, count)}


def gyration_radii(x, labels, bonds, box=None):
    """R_g (Eq. 3.11) and size A of every agglomerate.  In a periodic box (side `box`) each
    agglomerate is unwrapped along its bonds (minimum image per bond) first."""
    x = np.asarray(x, float).copy()
    n = len(x)
    if box is not None:
        box = np.broadcast_to(np.asarray(box, float), (3,))
        adj = [[] for _ in range(n)]
        for i, j in np.asarray(bonds, int).reshape(-1, 2):
            adj[i].append(j)
            adj[j].append(i)
        seen = np.zeros(n, bool)
        for s in range(n):
            if seen[s]:
                continue
            seen[s] = True
            stack = [s]
            while stack:
                i = stack.pop()
                for j in adj[i]:
                    if not seen[j]:
                        d = x[j] - x[i]
                        x[j] = x[i] + d - box * np.rint(d / box)
                        seen[j] = True
                        stack.append(j)
    nclus = labels.max() + 1
    A = np.bincount(labels, minlength=nclus)
    centre = np.stack([np.bincount(labels, weights=x[:, k], minlength=nclus) for k in range(3)], axis=1) / A[:, None]
    r2 = np.bincount(labels, weights=((x - centre[labels]) ** 2).sum(axis=1), minlength=nclus) / A
    return A, np.sqrt(r2)


def fractal_fit(A, Rg, r_p, min_size=2):
    """Eq. 3.12, A = k_f (R_g / r_p)^D_f, fitted by least squares in log-log over agglomerates
    of at least min_size particles.  Returns (D_f, k_f, sigma_D_f, sigma_k_f)."""
    A = np.asarray(A, float)
    Rg = np.asarray(Rg, float)
    keep = A >= min_size
    X = np.log(Rg[keep] / r_p)
    Y = np.log(A[keep])
    if keep.sum() < 3 or np.ptp(X) == 0:
        raise ValueError("fractal_fit needs agglomerates of at least three different sizes")
    M = np.column_stack([X, np.ones_like(X)])
    coef, res, _, _ = np.linalg.lstsq(M, Y, rcond=None)
    dof = max(len(X) - 2, 1)
    s2 = float(((Y - M @ coef) ** 2).sum()) / dof
    cov = s2 * np.linalg.inv(M.T @ M)
    D, lnk = coef
    k = math.exp(lnk)
    return float(D), k, float(math.sqrt(cov[0, 0])), float(k * math.sqrt(cov[1, 1]))


# ------------------------------------------------------------------ events from DEM frames
def read_local_dump(path):
    """The frames of a LIGGGHTS local dump (`dump local`, e.g. of compute pair/gran/local):
    a list of (step, rows (m, k) float array)."""
    frames = []
    with open(path) as f:
        lines = f.read().split("\n")
    i, n = 0, len(lines)
    while i < n:
        if lines[i].startswith("ITEM: TIMESTEP"):
            step = int(lines[i + 1])
            m = int(lines[i + 3])
            j = i + 4
            while not lines[j].startswith("ITEM: ENTRIES"):
                j += 1
            rows = lines[j + 1:j + 1 + m]
            if len(rows) < m:          # cut short (a run still writing or killed)
                break
            arr = np.array([r.split() for r in rows], float).reshape(m, -1) if m else np.zeros((0, 14))
            frames.append((step, arr))
            i = j + 1 + m
        else:
            i += 1
    return frames


def contact_events(frames, box, stick_steps, dt):
    """Collisions from contact frames (rows: x1 (3), x2 (3), v1 (3), v2 (3), id1, id2 as written
    by compute pair/gran/local pos vel id): a collision is a pair in contact in a frame and not in
    the frame before.  Per collision: ids (lower first), time (s) of the first frame, v_c = the
    normal relative speed |(v1 - v2).n| there (m/s), and whether it stuck: still in contact
    `stick_steps` steps after it began (1), parted before (0), or undecided because the frames end
    first (-1).  Also the bonds (pairs in contact) of the last frame."""
    box = np.broadcast_to(np.asarray(box, float), (3,))
    prev = set()
    open_ = {}                 # pair -> index of its event
    ev_pair, ev_t, ev_vc, ev_step = [], [], [], []
    state = []
    last_step = frames[-1][0] if frames else 0
    for step, rows in frames:
        now = set()
        for r in rows:
            a, b = int(r[12]), int(r[13])
            p = (min(a, b), max(a, b))
            now.add(p)
            if p not in prev:
                d = r[3:6] - r[0:3]
                d -= box * np.rint(d / box)
                nrm = d / np.linalg.norm(d)
                vc = abs(float(np.dot(r[6:9] - r[9:12], nrm)))
                open_[p] = len(ev_pair)
                ev_pair.append(p)
                ev_t.append(step * dt)
                ev_vc.append(vc)
                ev_step.append(step)
                state.append(-1)
        for p in prev - now:           # parted
            k = open_.pop(p)
            if state[k] == -1:
                state[k] = 1 if step - ev_step[k] >= stick_steps else 0
        for p, k in open_.items():
            if state[k] == -1 and step - ev_step[k] >= stick_steps:
                state[k] = 1
        prev = now
    bonds = np.array(sorted(prev), int).reshape(-1, 2)
    return dict(pairs=np.array(ev_pair, int).reshape(-1, 2), time=np.array(ev_t), vc=np.array(ev_vc),
                stuck=np.array(state, int), bonds=bonds, last_step=last_step)


def crossing_collisions(frames, box, R):
    """Ghost collisions (section 3.1; Saffman & Turner 1956): the number of pairs of points that
    come closer than R between consecutive position frames (a list of (N, 3) arrays in the same
    particle order), minimum image in a periodic box.  Returns the count per frame gap."""
    from scipy.spatial import cKDTree
    box = np.broadcast_to(np.asarray(box, float), (3,))
    out = []
    before = None
    for x in frames:
        x = np.mod(np.asarray(x, float), box)
        tree = cKDTree(x, boxsize=box)
        now = set(map(tuple, tree.query_pairs(R, output_type="ndarray")))
        if before is not None:
            out.append(len(now - before))
        before = now
    return np.array(out, int)
