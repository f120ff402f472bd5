"""The per-interval physics of the coupler: void fraction, gas values at the particles,
drag (tribocoupler.drag), and the particle sources of the gas (models A and B), with the
momentum and volume checks of every exchange."""
import numpy as np

from . import drag as draglaws
from .grid import Grid, deposit_weights


class Physics:
    def __init__(self, a):
        self.grid = Grid(a.grid[0:3], a.grid[3:6], [int(x) for x in a.grid[6:9]])
        self.vfmodel = a.voidfraction
        self.drag = draglaws.law(a.drag, a.dmean)
        self.model = a.model
        self.mode = a.mode
        self.rho = a.rho_g
        self.mu = a.mu_g
        self.g = np.asarray(a.gravity, float)
        self.eps_min = a.eps_min
        nc = self.grid.ncell
        # gas state (interstitial U [m/s], dynamic grad p [Pa/m])
        self.U = np.tile(np.asarray(a.gas_u, float), (nc, 1))
        self.gradp = np.tile(np.asarray(a.gas_gradp, float), (nc, 1))

    def compute(self, x, v, d, rhop):
        """Returns (per-particle K, u, fexp; per-cell eps, Ksl, Us, Fexp; checks)."""
        G = self.grid
        nc = G.ncell
        n = len(d)
        vc = G.vcell
        r = 0.5 * d
        vp = np.pi / 6.0 * d ** 3
        cells, w = deposit_weights(G, x, r, self.vfmodel)
        S = cells.shape[1]
        inside = cells >= 0
        w = np.where(inside, w, 0.0)
        wsum = w.sum(axis=1)
        # a particle whose centre is outside the grid is lost (reported)
        located = (cells[:, 0] >= 0) & (wsum > 0)
        wn = np.where(located[:, None], w / np.where(located, wsum, 1.0)[:, None], 0.0)
        c = np.where(inside, cells, 0).ravel()
        wf = wn.ravel()
        # void fraction (the volume of a particle cut by the domain boundary
        # goes to its cells inside; a particle outside is lost, reported)
        solid = np.bincount(c, weights=(wn * vp[:, None]).ravel(), minlength=nc)
        cap = (1.0 - self.eps_min) * vc
        excess = np.maximum(solid - cap, 0.0)
        eps = 1.0 - np.minimum(solid, cap) / vc
        # values at the particles: the transpose of the deposition weights
        cc = cells.clip(0)

        def at_p(field):
            return np.einsum("ij,ijk->ik", wn, field[cc])
        epsp = np.where(located, (wn * eps[cc]).sum(axis=1), 1.0)
        u = at_p(self.U)
        gp = at_p(self.gradp)
        w = np.linalg.norm(u - v, axis=1)
        KA = np.where(located, self.drag(epsp, d, self.rho, self.mu, w), 0.0)
        buoy = -self.rho * vp[:, None] * self.g[None, :] * located[:, None]
        if self.model == "A":
            K = KA
            fexp = -vp[:, None] * gp * located[:, None] + buoy
        else:
            K = KA / epsp
            fexp = buoy
        fd = K[:, None] * (u - v)
        # gas side: S = Ksl (Us - U) + Fexp per cell (model-A convention)
        kw = (wn * K[:, None]).ravel()
        ksum = np.bincount(c, weights=kw, minlength=nc)
        kv = np.stack([np.bincount(c, weights=kw * np.repeat(v[:, j], S), minlength=nc)
                       for j in range(3)], axis=1)
        du = (self.U[cc] - u[:, None, :]).reshape(-1, 3)
        corr = np.stack([np.bincount(c, weights=kw * du[:, j], minlength=nc)
                         for j in range(3)], axis=1)
        Ksl = ksum / vc
        with np.errstate(invalid="ignore", divide="ignore"):
            Us = np.where(ksum[:, None] > 0, kv / np.where(ksum > 0, ksum, 1.0)[:, None], 0.0)
        Fexp = corr / vc
        if self.model == "B":   # the solver divides by eps for model B
            Ksl = Ksl * eps
            Fexp = Fexp * eps[:, None]
        # checks
        src = Ksl[:, None] * (Us - self.U) + Fexp
        if self.model == "B":
            src = src / eps[:, None]
        p_part = fd.sum(axis=0)
        p_gas = (src * vc).sum(axis=0)
        scale = np.abs(fd).sum() + 1e-300
        chk = dict(n=n, n_located=int(located.sum()), n_lost=int(n - located.sum()),
                   v_particles=float(vp.sum()), v_solid_cells=float(((1 - eps) * vc).sum()),
                   v_dropped=float(excess.sum() + vp[~located].sum()),
                   p_particles=p_part, p_gas=p_gas,
                   p_residual=float(np.abs(p_part + p_gas).max() / scale))
        if self.mode == "one-way":
            eps_out = np.ones(nc)
            Ksl, Us, Fexp = np.zeros(nc), np.zeros((nc, 3)), np.zeros((nc, 3))
        else:
            eps_out = eps
        return K, u, fexp, eps_out, Ksl, Us, Fexp, chk
