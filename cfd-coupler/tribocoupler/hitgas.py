"""The turbulent gas of the coupler (`--mode hit`): the pseudo-spectral HIT gas (cfd-coupler/hit)
run inside the daemon as its gas source, in place of CFD ranks (docs/tribocoupler.md, "HIT gas").

Every exchange k the DEM ranks send their particles (x, v, d, rho and, with spin, omega) and the
drag impulse they took since exchange k-1.  The daemon

1. (k >= 1, two-way) gives the gas, over the interval just done, the forces the particles felt,
   minus: per particle F_j = K_j (u_j - v_j) + F_exp,j of exchange k-1, deposited at x_j(k-1),
   with the drag part corrected evenly so that its sum is the measured DEM impulse / T: the gas
   momentum then changes by exactly minus what the particles received;
2. (k >= 1) advances the gas by one interval T (its own CFL steps, landing on t_k);
3. interpolates the gas velocity u and vorticity w at the particles (Lagrange, `order` points);
4. answers per particle (turbulence paper, Eqs. 2.6-2.9, SI):
   K = 3 pi mu d f,  f = (1 - phi)^(1 - zeta) (Di Felice; `drag` difelice), or the law asked;
   F_exp = Saffman lift  1.615 d^2 (rho mu / |w|)^(1/2) (u - v) x w          (Eq. 2.8, `lift`)
         + Magnus        (pi/8) rho d^3 (Omega - w/2) x (v - u)              (Eq. 2.9, `magnus`);
   and, with spin, the drag torque M = K_r (w/2 - Omega), K_r = pi mu d^3  (Eq. 2.6b, `torque`)
   as (K_r, w/2) rows: the DEM applies both drag and torque implicitly between exchanges.

Each effect is off unless asked; with none of magnus/torque the DEM sends no spins and gets no
torques (the wire's optional frames), with none of lift/magnus F_exp is zero and not computed.
phi, the local solids fraction, is the particle volume in the averaging cell of the particle
over the cell volume; the averaging cells divide the box into m^3 cubes of side at least 5
particle diameters (a node cell of the gas grid is often no bigger than a particle), and
1 - phi is bounded below by --eps-min.

Restart (`--hit-save FILE`): at the end of a run the daemon writes the gas of the last exchange
(a hit checkpoint, marked as a coupled run's end); a run started from it (`--hit-state FILE`) with
the DEM restarted at that exchange continues as if it had not stopped: its exchange 0 is the old
last one (the gas is not advanced, the forces at the particles are computed again), and its first
interval is a whole one (the DEM's restart file carries the half step of drag taken after that
exchange, so no first-interval factor on F_exp).

The gas gets, per particle, the mean drag of the interval for a constant gas velocity,
K (u - v) (1 - exp(-a))/a with a = K T / m (the DEM's implicit drag relaxes a particle with
a >> 1 within the interval; K (u - v) would overstate its push by a), then corrected as above.
"""
import numpy as np

from . import drag as draglaws

EFFECTS = ("lift", "magnus", "torque")
RESTART_MARK = "tribocoupler_end_of_run"   # attribute of a gas state written by --hit-save
SAFFMAN = 2.18 * np.pi / 6.0 * np.sqrt(2.0)   # Eq. 2.8 with m rho_f/rho_p = rho_f pi d^3/6: 1.6144


def parse_effects(text):
    """'lift,magnus,torque' (or 'none', '') -> a set; ValueError naming the bad word."""
    words = [w for w in text.replace(" ", "").split(",") if w and w != "none"]
    for w in words:
        if w not in EFFECTS:
            raise ValueError(f"--hit-effects: unknown effect '{w}' (valid: {', '.join(EFFECTS)}, none)")
    return set(words)


def fluid_forces(u, w, v, omega, d, rho, mu, effects, drag="difelice", phi=None):
    """Per particle: K (kg/s), F_exp (N), and (K_r (N m s), w/2 (1/s)) or None, for gas velocity u,
    vorticity w, particle velocity v and spin omega (None without spin), all (n, 3), diameter d (n)."""
    n = len(d)
    eps = np.ones(n) if phi is None else np.clip(1.0 - phi, 1e-6, 1.0)
    rel = u - v
    wrel = np.linalg.norm(rel, axis=1)
    # the laws return K_A (model A); the particle here feels the total drag K_A / eps (no grad p)
    K = draglaws.law(drag)(eps, d, rho, mu, wrel) / eps
    fexp = np.zeros((n, 3))
    if "lift" in effects:
        wmag = np.linalg.norm(w, axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            c = np.where(wmag > 0, SAFFMAN * d ** 2 * np.sqrt(rho * mu / np.where(wmag > 0, wmag, 1.0)), 0.0)
        fexp += c[:, None] * np.cross(rel, w)
    if "magnus" in effects:
        fexp += (np.pi / 8.0) * rho * d[:, None] ** 3 * np.cross(omega - 0.5 * w, -rel)
    rot = None
    if "torque" in effects:
        rot = (np.pi * mu * d ** 3, 0.5 * w)
    elif "magnus" in effects:
        rot = (np.zeros(n), 0.5 * w)
    return K, fexp, rot


class HitGas:
    """The gas state and the per-exchange physics of `--mode hit`."""

    def __init__(self, a):
        import h5py
        import hit
        self.h = hit.HIT.load_checkpoint(a.hit_state, workers=a.hit_workers)
        with h5py.File(a.hit_state, "r") as f:
            self.restarted = bool(f.attrs.get(RESTART_MARK, 0))
        h = self.h
        g = h.grid
        lo, hi, n = np.asarray(a.grid[0:3], float), np.asarray(a.grid[3:6], float), a.grid[6:9]
        L = g.length
        if np.any(np.abs(hi - lo - L) > 1e-9 * L) or any(int(x) != g.n for x in n):
            raise ValueError(f"--grid {' '.join(f'{x:g}' for x in a.grid)} is not the HIT box of "
                             f"{a.hit_state}: side {L:g} m, {g.n}^3 nodes")
        if abs(h.rho - a.rho_g) > 1e-9 * a.rho_g:
            raise ValueError(f"gas density: {a.hit_state} has rho = {h.rho:g}, --rho-g {a.rho_g:g} kg/m3")
        if abs(h.rho * h.nu - a.mu_g) > 1e-9 * a.mu_g:
            raise ValueError(f"gas viscosity: {a.hit_state} has rho nu = {h.rho * h.nu:g} Pa s, "
                             f"--mu-g {a.mu_g:g} Pa s")
        h.origin = tuple(float(x) for x in lo)
        self.lo, self.L, self.n = lo, L, g.n
        self.effects = parse_effects(a.hit_effects)
        self.spin = bool(self.effects & {"magnus", "torque"})
        self.two_way = a.hit_coupling == "two-way"
        self.eps_min = a.eps_min
        self.order = a.hit_order
        self.kernel = a.hit_kernel
        self.drag = a.drag
        self.rho, self.mu = a.rho_g, a.mu_g
        self.interval = a.interval
        # the first interval of a fresh DEM run takes (1 - 1/(2 nsteps)) of F_exp; after a restart
        # (the gas of --hit-save, the DEM from its restart file) a whole one
        self.half_first = not self.restarted
        self.prev = None          # (x, drag force, F_exp) of the last exchange
        self._fe_sum_prev = np.zeros(3)

    def save(self, path, exchanges):
        """The gas of the last exchange, from which a restarted run continues (--hit-save)."""
        import h5py
        self.h.save_checkpoint(path)
        with h5py.File(path, "a") as f:
            f.attrs[RESTART_MARK] = 1
            f.attrs["tribocoupler_exchanges"] = exchanges
            f.attrs["tribocoupler_interval"] = self.interval

    def local_phi(self, x, d):
        if not len(d):
            return np.zeros(0)
        m = max(1, int(self.L // (5.0 * d.max())))
        h = self.L / m
        ijk = np.floor((x - self.lo) / h).astype(np.int64) % m
        flat = (ijk[:, 0] * m + ijk[:, 1]) * m + ijk[:, 2]
        vol = np.bincount(flat, weights=np.pi / 6.0 * d ** 3, minlength=m ** 3)
        return np.minimum(vol[flat] / h ** 3, 1.0 - self.eps_min)

    def compute(self, k, x, v, d, rhop, omega, impulse, nsteps=None):
        """Advances the gas to exchange k and returns (K, u, fexp, rot, checks).  nsteps: DEM
        steps per interval (velocity Verlet applies the force of a run's first step, its setup,
        for half a step only: the first interval gets (1 - 1/(2 nsteps)) of F_exp)."""
        h, T = self.h, self.interval
        p_before = h.momentum()
        if k >= 1:
            if self.two_way and self.prev is not None and len(self.prev[0]):
                xp, fd, fe = self.prev
                if k == 1 and nsteps and self.half_first:
                    fe = fe * (1.0 - 0.5 / nsteps)
                corr = (np.asarray(impulse, float) / T - fd.sum(axis=0)) / len(xp)
                h.set_particle_forces(xp, fd + corr + fe, kernel=self.kernel)
            else:
                h.set_particle_forces(None, None)
            h.advance(T)
        p_gas = h.momentum()
        u, w = h.interpolate(x, order=self.order, vorticity=True) if len(x) else (np.zeros((0, 3)),) * 2
        K, fexp, rot = fluid_forces(u, w, v, omega, d, self.rho, self.mu, self.effects, self.drag,
                                    self.local_phi(x, d))
        fd = K[:, None] * (u - v)
        # the gas side: the interval's mean drag for a constant u (implicit relaxation)
        mass = rhop * np.pi / 6.0 * d ** 3
        ak = K * T / mass
        with np.errstate(invalid="ignore", divide="ignore"):
            share = np.where(ak > 1e-8, -np.expm1(-ak) / np.where(ak > 1e-8, ak, 1.0), 1.0 - 0.5 * ak)
        self.prev = (x.copy(), fd * share[:, None], fexp)
        n = len(d)
        vp = np.pi / 6.0 * d ** 3
        scale = np.abs(fd).sum() + np.abs(fexp).sum() + 1e-300
        dp_gas = (p_gas - p_before) / T if k >= 1 else np.zeros(3)
        chk = dict(n=n, n_located=n, n_lost=0, v_particles=float(vp.sum()), v_solid_cells=float(vp.sum()),
                   v_dropped=0.0, p_particles=fd.sum(axis=0) + fexp.sum(axis=0), p_gas=dp_gas,
                   p_residual=0.0, gas_momentum=p_gas, gas_time=h.t,
                   gas_energy=h.energy(), gas_dissipation=h.dissipation())
        # the balance of the interval just done: gas change + DEM drag impulse + T sum F_exp(k-1)
        if k >= 1 and self.two_way:
            first = (1.0 - 0.5 / nsteps) if (k == 1 and nsteps and self.half_first) else 1.0
            res = (p_gas - p_before) + np.asarray(impulse, float) + T * first * self._fe_sum_prev
            chk["p_residual"] = float(np.abs(res).max() / (T * scale))
        self._fe_sum_prev = fexp.sum(axis=0)
        return K, u, fexp, rot, chk
