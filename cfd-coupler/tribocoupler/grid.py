"""The coupler's grid: a uniform Cartesian grid, locating points in its cells, and the
deposition of particle volume onto cells (void-fraction models)."""
import numpy as np


class Grid:
    """Uniform Cartesian grid: lo (3), hi (3), n (3 ints)."""

    def __init__(self, lo, hi, n):
        self.lo = np.asarray(lo, float)
        self.hi = np.asarray(hi, float)
        self.n = np.asarray(n, np.int64)
        if np.any(self.hi <= self.lo) or np.any(self.n < 1):
            raise ValueError(f"bad grid {lo} {hi} {n}")
        self.h = (self.hi - self.lo) / self.n
        self.ncell = int(np.prod(self.n))
        self.vcell = float(np.prod(self.h))

    def locate(self, p):
        """Flat cell index of points p (M,3); -1 outside."""
        ijk = np.floor((p - self.lo) / self.h).astype(np.int64)
        ok = np.all((ijk >= 0) & (ijk < self.n), axis=1)
        ijk = np.where(ok[:, None], ijk, 0)
        flat = (ijk[:, 2] * self.n[1] + ijk[:, 1]) * self.n[0] + ijk[:, 0]
        return np.where(ok, flat, -1)

    def flat(self, ijk):
        """Flat index of integer cell coordinates (M,3); -1 outside."""
        ok = np.all((ijk >= 0) & (ijk < self.n), axis=1)
        ijk = np.where(ok[:, None], ijk, 0)
        flat = (ijk[:, 2] * self.n[1] + ijk[:, 1]) * self.n[0] + ijk[:, 0]
        return np.where(ok, flat, -1)

    def centres_index(self, c):
        """Flat index of the cell whose centre is c (M,3); -1 if c is not a centre."""
        f = (c - self.lo) / self.h - 0.5
        ijk = np.rint(f).astype(np.int64)
        ok = np.all(np.abs(f - ijk) < 1e-6, axis=1) & np.all((ijk >= 0) & (ijk < self.n), axis=1)
        ijk = np.where(ok[:, None], ijk, 0)
        flat = (ijk[:, 2] * self.n[1] + ijk[:, 1]) * self.n[0] + ijk[:, 0]
        return np.where(ok, flat, -1)


VOIDFRACTION_MODELS = ("centre", "divided")


def cap_fraction(t):
    """Fraction of a sphere's volume beyond a plane at distance t*r from its
    centre (0 <= t <= 1): the spherical cap (1 - t)^2 (2 + t) / 4."""
    return (1.0 - t) ** 2 * (2.0 + t) / 4.0


def deposit_weights(grid, x, r, model):
    """Cells (n,S) (flat index, -1 outside) and weights (n,S) summing to 1.

    centre:  the cell of the centre, weight 1.
    divided: the up to 8 cells (2 per axis: the centre's cell and the one
             across its nearer face) with the product of the exact 1-D cap
             fractions along x, y and z.  Exact for a sphere cut by one face,
             a product approximation at edges and corners; needs cells of at
             least one diameter."""
    f = (x - grid.lo) / grid.h
    i0 = np.floor(f).astype(np.int64)
    if model == "centre":
        return grid.flat(i0)[:, None], np.ones((len(x), 1))
    frac = f - i0
    dlo, dhi = frac * grid.h, (1.0 - frac) * grid.h
    side = np.where(dlo < dhi, -1, 1)
    dist = np.minimum(dlo, dhi)
    q = cap_fraction(np.clip(dist / r[:, None], 0.0, 1.0))   # share across the near face
    cells, wts = [], []
    for b in range(8):
        bits = np.array([(b >> 0) & 1, (b >> 1) & 1, (b >> 2) & 1])
        cells.append(grid.flat(i0 + side * bits[None, :]))
        wts.append(np.prod(np.where(bits[None, :] == 1, q, 1.0 - q), axis=1))
    return np.stack(cells, axis=1), np.stack(wts, axis=1)


# ---- the sample points of a particle on the mesh-locate path (coupling.locate = "mesh") -----
# The CFD ranks spread a particle's volume and sources over the cells of a fixed set of points in
# its sphere, each of weight 1/n (cfd-coupler/solver/common/triboGasCoupler.H makes the same
# points; docs/coupling-mesh.md measures the accuracy).  n = 1: the centre; 14: one shell at
# radius (1/2)^(1/3) r along the 6 face and 8 corner directions of a cube; 64 and 256: 2 and 4
# shells of equal volume (radius ((k + 1/2)/K)^(1/3) r) along 32 and 64 Fibonacci directions.
SAMPLE_SETS = (1, 14, 64, 256)


def fibonacci_directions(m):
    k = np.arange(m) + 0.5
    z = 1.0 - 2.0 * k / m
    phi = np.pi * (1.0 + np.sqrt(5.0)) * k
    s = np.sqrt(1.0 - z * z)
    return np.stack([s * np.cos(phi), s * np.sin(phi), z], axis=1)


def sample_points(n):
    """The (n, 3) points of the unit sphere's sample set n (SAMPLE_SETS)."""
    if n == 1:
        return np.zeros((1, 3))
    if n == 14:
        d = [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)]
        d += [(a, b, c) for a in (-1, 1) for b in (-1, 1) for c in (-1, 1)]
        d = np.array(d, float)
        return 0.5 ** (1 / 3) * d / np.linalg.norm(d, axis=1)[:, None]
    shells, m = {64: (2, 32), 256: (4, 64)}[n]
    dirs = fibonacci_directions(m)
    return np.vstack([((k + 0.5) / shells) ** (1 / 3) * dirs for k in range(shells)])
