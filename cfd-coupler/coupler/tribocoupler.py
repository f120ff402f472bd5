#!/usr/bin/python3
"""tribocoupler: the CFD-DEM coupling daemon (see docs/tribocoupler.md).

DEM ranks (fix cfd/coupling) and CFD ranks (triboGasFoam with `coupler on`)
connect to one ZeroMQ ROUTER socket.  Every coupling interval each DEM rank
sends only its own particles and each CFD rank only its own cells; the
daemon locates the particles in the (uniform Cartesian) grid, computes the
void fraction, interpolates gas velocity and pressure gradient, evaluates the
drag law and answers each rank with its part: per-particle K, u, F_exp to DEM
ranks, per-cell voidfraction, Ksl, Us, Fexp to CFD ranks.  Cost is linear in
the number of particles and cells; no rank ever sees all particles.

Messages are ZeroMQ multipart: a JSON header frame, then raw little-endian
float64/int64 arrays.
"""
import argparse
import json
import math
import os
import signal
import sys
import time

import numpy as np
import zmq
import zmq.utils.monitor

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import drag as draglaws  # noqa: E402

PROTOCOL = 1
EXIT_ABORT = 2


class Abort(Exception):
    pass


def log(msg):
    print(f"coupler: {msg}", flush=True)


# ----------------------------------------------------------------------- grid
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


# --------------------------------------------------------------------- physics
class Physics:
    def __init__(self, a):
        self.grid = Grid(a.grid[0:3], a.grid[3:6], [int(x) for x in a.grid[6:9]])
        self.vfmodel = a.voidfraction
        self.drag = draglaws.law(a.drag)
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


# ----------------------------------------------------------------------- HDF5
CHECK_UNITS = {"interval": "1", "time": "s", "n": "1", "n_located": "1", "n_lost": "1",
               "v_particles": "m^3", "v_solid_cells": "m^3", "v_dropped": "m^3",
               "p_particles": "N", "p_gas": "N", "p_residual": "1",
               "dem_impulse": "N s", "t_compute": "s"}


class CheckLog:
    """One row per exchange; rows are buffered and written at least every
    second and at the end (also when the run is aborted)."""

    def __init__(self, path):
        self.f = None
        self.rows = 0
        self.buf = []
        self.last_flush = time.time()
        if path:
            import h5py
            self.f = h5py.File(path, "w")

    def write(self, k, t, chk, impulse, twall):
        if self.f is None:
            return
        self.buf.append({"interval": k, "time": t, "n": chk["n"], "n_located": chk["n_located"],
                         "n_lost": chk["n_lost"], "v_particles": chk["v_particles"],
                         "v_solid_cells": chk["v_solid_cells"], "v_dropped": chk["v_dropped"],
                         "p_particles": chk["p_particles"], "p_gas": chk["p_gas"],
                         "p_residual": chk["p_residual"], "dem_impulse": impulse,
                         "t_compute": twall})
        if time.time() - self.last_flush > 1.0:
            self.flush()

    def flush(self):
        if self.f is None or not self.buf:
            return
        m = len(self.buf)
        for key in self.buf[0]:
            val = np.array([np.asarray(r[key], float) for r in self.buf])
            if key not in self.f:
                ds = self.f.create_dataset(key, shape=(0,) + val.shape[1:],
                                           maxshape=(None,) + val.shape[1:], dtype="f8")
                ds.attrs["units"] = CHECK_UNITS.get(key, "unknown")
            ds = self.f[key]
            ds.resize(self.rows + m, axis=0)
            ds[self.rows:] = val
        self.rows += m
        self.buf = []
        self.f.flush()
        self.last_flush = time.time()

    def close(self):
        if self.f is not None:
            self.flush()
            self.f.close()
            self.f = None


# ----------------------------------------------------------------------- peers
class Peer:
    def __init__(self, ident, role, rank, nranks, fd):
        self.ident, self.role, self.rank, self.nranks, self.fd = ident, role, rank, nranks, fd
        self.bye = False
        self.cells = None      # CFD: flat grid indices of its cells
        self.pending = None    # message of the current interval

    def name(self):
        return f"{self.role} rank {self.rank}"


def is_multiple(T, dt):
    q = T / dt
    return dt > 0 and round(q) >= 1 and abs(q - round(q)) <= 1e-9 * max(1.0, q)


class Coupler:
    def __init__(self, a):
        self.a = a
        self.phys = Physics(a)
        self.ctx = zmq.Context()
        self.sock = self.ctx.socket(zmq.ROUTER)
        self.sock.setsockopt(zmq.ROUTER_MANDATORY, 1)
        self.sock.setsockopt(zmq.LINGER, 500)
        self.sock.setsockopt(zmq.MAXMSGSIZE, a.max_message)
        ep = a.endpoint
        if ep.startswith("tcp://"):
            if not a.token:
                raise SystemExit("coupler: a TCP endpoint needs a per-run token "
                                 "(--token or TRIBO_COUPLER_TOKEN)")
            host = ep[6:].rsplit(":", 1)[0]
            if host not in ("127.0.0.1", "localhost", "[::1]") and not a.allow_remote:
                raise SystemExit(f"coupler: refusing to listen on non-loopback {ep} "
                                 "without --allow-remote")
        elif not ep.startswith("ipc://"):
            raise SystemExit(f"coupler: endpoint must be ipc://PATH or tcp://HOST:PORT, got '{ep}'")
        self.sock.bind(ep)
        if ep.startswith("ipc://"):
            os.chmod(ep[6:], 0o600)
        self.mon = self.sock.get_monitor_socket(zmq.EVENT_DISCONNECTED)
        self.poller = zmq.Poller()
        self.poller.register(self.sock, zmq.POLLIN)
        self.poller.register(self.mon, zmq.POLLIN)
        self.peers = {}
        self.closed = []
        self.refused = 0
        self.checklog = CheckLog(a.log)
        self.nsteps = {}       # role -> time steps per interval
        self.t0 = time.time()
        self.last_progress = 0.0
        self.ncfd_cells = 0

    # -------------------------------------------------------------- transport
    def send(self, peer, header, arrays=()):
        frames = [peer.ident, json.dumps(header).encode()]
        frames += [np.ascontiguousarray(x).tobytes() for x in arrays]
        try:
            self.sock.send_multipart(frames, flags=zmq.DONTWAIT)
        except zmq.ZMQError as e:
            raise Abort(f"cannot send to {peer.name()}: {e}") from None

    def refuse(self, ident, why, reply=None):
        self.refused += 1
        if self.refused <= 20:
            log(f"refused a message: {why}")
        if reply is not None:
            try:
                self.sock.send_multipart([ident, json.dumps({"type": "error", "message": reply}).encode()],
                                         flags=zmq.DONTWAIT)
            except zmq.ZMQError:
                pass

    def poll_once(self, timeout_ms):
        """One message (ident, header dict, frames, fd) or None."""
        ev = dict(self.poller.poll(timeout_ms))
        if self.mon in ev:
            msg = zmq.utils.monitor.recv_monitor_message(self.mon)
            # a peer that says bye and exits: the bye may be read after the
            # event, so a closed connection counts after a grace time
            self.closed.append((msg.get("value"), time.time()))
        self.check_closed()
        if self.sock not in ev:
            return None
        frames = self.sock.recv_multipart(copy=False)
        ident = frames[0].bytes
        try:
            fd = frames[1].get(zmq.SRCFD) if len(frames) > 1 else -1
        except Exception:
            fd = -1
        if len(frames) < 2:
            self.refuse(ident, "empty message")
            return None
        try:
            hdr = json.loads(frames[1].bytes.decode("utf-8"))
            if not isinstance(hdr, dict) or not isinstance(hdr.get("type"), str):
                raise ValueError("not a JSON object with a 'type'")
        except (ValueError, UnicodeDecodeError) as e:
            p = self.peers.get(ident)
            # a connected peer is told (it then stops with the message)
            self.refuse(ident, f"not a protocol message ({e})" + (f" from {p.name()}" if p else ""),
                        "protocol error: not a JSON header" if p else None)
            return None
        return ident, hdr, [f.bytes for f in frames[2:]], fd

    def check_closed(self):
        now = time.time()
        keep = []
        for fd, t in self.closed:
            for p in self.peers.values():
                if p.fd == fd and not p.bye and now - t > 0.3:
                    raise Abort(f"the connection of {p.name()} closed (the process died?)")
            if now - t <= 0.3:
                keep.append((fd, t))
        self.closed = keep

    # -------------------------------------------------------------- handshake
    def handshake(self):
        a = self.a
        want = {"dem": a.dem_ranks, "cfd": a.cfd_ranks}
        deadline = time.time() + a.connect_timeout
        while any(sum(1 for p in self.peers.values() if p.role == r) < n for r, n in want.items()):
            if time.time() > deadline:
                have = {r: sum(1 for p in self.peers.values() if p.role == r) for r in want}
                raise Abort(f"handshake: after {a.connect_timeout:g} s only {have['dem']} of "
                            f"{want['dem']} DEM and {have['cfd']} of {want['cfd']} CFD ranks connected")
            self.watch_parent()
            m = self.poll_once(200)
            if m is None:
                continue
            ident, hdr, frames, fd = m
            if ident in self.peers:
                self.refuse(ident, f"unexpected '{hdr['type']}' during the handshake")
                continue
            if hdr["type"] != "hello":
                self.refuse(ident, f"'{hdr['type']}' from a peer that has not said hello")
                continue
            self.hello(ident, hdr, frames, fd, want)
        if a.cfd_ranks:
            cover = np.zeros(self.phys.grid.ncell, np.int64)
            for p in self.peers.values():
                if p.role == "cfd":
                    np.add.at(cover, p.cells, 1)
            if np.any(cover != 1):
                raise Abort(f"the CFD ranks' cells do not cover the coupler grid once: "
                            f"{int((cover == 0).sum())} grid cells missing, "
                            f"{int((cover > 1).sum())} given twice")
        for p in self.peers.values():
            self.send(p, {"type": "welcome", "interval": a.interval,
                          "nsteps": self.nsteps[p.role], "model": a.model, "mode": a.mode})
        log(f"handshake done: {a.dem_ranks} DEM rank(s), {a.cfd_ranks} CFD rank(s), interval "
            f"{a.interval:g} s = {self.nsteps.get('dem', 0)} DEM steps"
            + (f" = {self.nsteps['cfd']} CFD steps" if a.cfd_ranks else "")
            + f", mode {a.mode}, drag {a.drag}, model {a.model}, voidfraction {a.voidfraction}")

    def hello(self, ident, hdr, frames, fd, want):
        a = self.a
        if a.token and hdr.get("token") != a.token:
            self.refuse(ident, "hello with a wrong token", "refused: wrong token")
            return

        def reject(msg):
            self.send(Peer(ident, "?", -1, 0, fd), {"type": "error", "message": msg})
            raise Abort(f"handshake rejected: {msg}")
        role = hdr.get("role")
        if role not in want:
            self.refuse(ident, f"hello with unknown role {role!r}", "refused: unknown role")
            return
        if hdr.get("protocol") != PROTOCOL:
            reject(f"{role} speaks protocol {hdr.get('protocol')}, the coupler {PROTOCOL}")
        if hdr.get("units") != "si":
            reject(f"{role} uses units '{hdr.get('units')}', the coupler needs 'si'")
        nr = hdr.get("nranks")
        rank = hdr.get("rank")
        if nr != want[role]:
            reject(f"{role} runs on {nr} ranks, the coupler was started for {want[role]} "
                   f"(--{role}-ranks)")
        if not isinstance(rank, int) or not 0 <= rank < nr or any(
                p.role == role and p.rank == rank for p in self.peers.values()):
            reject(f"{role} rank {rank!r} is invalid or connected twice")
        dt = hdr.get("dt")
        if not isinstance(dt, (int, float)) or not dt > 0:
            reject(f"{role} time step {dt!r} is not positive")
        if not is_multiple(a.interval, dt):
            reject(f"coupling interval {a.interval:g} s is not a whole multiple of the {role} "
                   f"time step {dt:g} s (ratio {a.interval / dt:.6g})")
        ns = int(round(a.interval / dt))
        if self.nsteps.setdefault(role, ns) != ns:
            reject(f"{role} ranks use different time steps")
        p = Peer(ident, role, rank, nr, fd)
        if role == "cfd":
            rho, nu = hdr.get("rho"), hdr.get("nu")
            if not (isinstance(rho, (int, float)) and abs(rho - a.rho_g) <= 1e-9 * a.rho_g):
                reject(f"gas density: CFD has rho = {rho}, the coupler --rho-g {a.rho_g:g} kg/m3")
            if not (isinstance(nu, (int, float)) and abs(nu * rho - a.mu_g) <= 1e-9 * a.mu_g):
                reject(f"gas viscosity: CFD has nu*rho = {nu * rho if nu else nu} Pa s, "
                       f"the coupler --mu-g {a.mu_g:g} Pa s")
            if hdr.get("model") != a.model:
                reject(f"CFD uses model {hdr.get('model')}, the coupler --model {a.model}")
            try:
                cc = np.frombuffer(frames[0], np.float64).reshape(-1, 3)
                vol = np.frombuffer(frames[1], np.float64)
                if len(vol) != len(cc) or len(cc) != hdr.get("ncells"):
                    raise ValueError("sizes")
            except (ValueError, IndexError):
                reject("CFD hello without cell centres and volumes")
            idx = self.phys.grid.centres_index(cc)
            bad = int((idx < 0).sum()) + int((np.abs(vol - self.phys.grid.vcell)
                                              > 1e-6 * self.phys.grid.vcell).sum())
            if bad:
                reject(f"CFD rank {rank}: {bad} cells are not cells of the coupler grid "
                       f"(--grid {' '.join(f'{x:g}' for x in a.grid)}); the coupler supports "
                       "uniform Cartesian meshes that match --grid")
            p.cells = idx
        self.peers[ident] = p
        log(f"{p.name()} of {nr} connected (dt {dt:g} s)")

    # -------------------------------------------------------------- main loop
    def run(self):
        a = self.a
        self.handshake()
        k = 0
        while True:
            t_wait = time.time()
            got = self.collect(k)
            if got == "bye":
                break
            t1 = time.time()
            self.exchange(k)
            tc = time.time() - t1
            self.progress(k, tc, t1 - t_wait)
            k += 1
        self.checklog.close()
        log(f"done: {k} exchanges, {time.time() - self.t0:.1f} s wall, "
            f"{self.refused} refused message(s)")

    def collect(self, k):
        a = self.a
        deadline = time.time() + a.timeout
        for p in self.peers.values():
            p.pending = None
        while True:
            live = [p for p in self.peers.values() if not p.bye]
            if not live:
                return "bye"
            if all(p.pending is not None for p in live):
                if any(p.bye for p in self.peers.values()):
                    done = sorted({p.role for p in self.peers.values() if p.bye})
                    raise Abort(f"{' and '.join(done)} finished before exchange {k} of the others: "
                                "the run lengths of DEM and CFD do not match")
                return "ok"
            if time.time() > deadline:
                late = [p.name() for p in live if p.pending is None]
                raise Abort(f"no data from {', '.join(late)} for {a.timeout:g} s at exchange {k} "
                            f"(t = {k * a.interval:g} s): peer stalled or died")
            self.watch_parent()
            m = self.poll_once(100)
            if m is None:
                continue
            ident, hdr, frames, fd = m
            p = self.peers.get(ident)
            if p is None:
                if hdr["type"] == "hello":
                    self.refuse(ident, "hello after the handshake", "refused: the run has started")
                else:
                    self.refuse(ident, f"'{hdr['type']}' from an unknown peer")
                continue
            t = hdr["type"]
            if t == "bye":
                p.bye = True
                if any(q.pending is not None for q in self.peers.values() if not q.bye):
                    raise Abort(f"{p.name()} finished while others wait for exchange {k}: "
                                "the run lengths of DEM and CFD do not match")
                continue
            if t == "abort":
                raise Abort(f"{p.name()} aborted: {hdr.get('message', '')}")
            want = "particles" if p.role == "dem" else "gas"
            if t != want or hdr.get("exchange") != k:
                self.refuse(ident, f"{p.name()}: expected '{want}' of exchange {k}, got '{t}' "
                            f"of exchange {hdr.get('exchange')}",
                            f"protocol error: expected '{want}' of exchange {k}")
                continue
            try:
                p.pending = self.parse(p, hdr, frames)
            except ValueError as e:
                self.refuse(ident, f"{p.name()}: bad '{t}' message ({e})", f"protocol error: {e}")

    def parse(self, p, hdr, frames):
        if p.role == "dem":
            n = hdr.get("n")
            if not isinstance(n, int) or n < 0 or len(frames) != 1 or len(frames[0]) != 64 * n:
                raise ValueError(f"particles: expected n = {n} rows of 8 float64")
            data = np.frombuffer(frames[0], np.float64).reshape(n, 8)
            if not np.all(np.isfinite(data)) or np.any(data[:, 6] <= 0) or np.any(data[:, 7] <= 0):
                raise ValueError("non-finite position/velocity or non-positive diameter/density")
            imp = hdr.get("impulse", [0.0, 0.0, 0.0])
            return data, np.asarray(imp, float)
        nc = len(p.cells)
        if len(frames) != 2 or len(frames[0]) != 24 * nc or len(frames[1]) != 24 * nc:
            raise ValueError(f"gas: expected U and grad(p) of {nc} cells")
        U = np.frombuffer(frames[0], np.float64).reshape(nc, 3)
        gp = np.frombuffer(frames[1], np.float64).reshape(nc, 3)
        if not (np.all(np.isfinite(U)) and np.all(np.isfinite(gp))):
            raise ValueError("non-finite gas velocity or pressure gradient")
        return U, gp

    def exchange(self, k):
        t0 = time.time()
        ph = self.phys
        dem = sorted((p for p in self.peers.values() if p.role == "dem"), key=lambda p: p.rank)
        cfd = [p for p in self.peers.values() if p.role == "cfd"]
        for p in cfd:   # the gas state at the start of the interval (p is kinematic)
            U, gp = p.pending
            ph.U[p.cells] = U
            ph.gradp[p.cells] = gp * self.a.rho_g
        data = np.concatenate([p.pending[0] for p in dem]) if dem else np.zeros((0, 8))
        impulse = sum((p.pending[1] for p in dem), np.zeros(3))
        K, u, fexp, eps, Ksl, Us, Fexp, chk = ph.compute(data[:, 0:3], data[:, 3:6],
                                                         data[:, 6], data[:, 7])
        if chk["n_lost"] and self.a.strict_locate:
            raise Abort(f"exchange {k}: {chk['n_lost']} particle(s) outside the coupler grid")
        tcomp = time.time() - t0
        out = np.column_stack([K, u, fexp])
        i0 = 0
        for p in dem:
            n = len(p.pending[0])
            self.send(p, {"type": "forces", "exchange": k, "n": n}, [out[i0:i0 + n]])
            i0 += n
        for p in cfd:
            c = p.cells
            self.send(p, {"type": "fields", "exchange": k},
                      [eps[c], Ksl[c], Us[c], Fexp[c]])
        self.checklog.write(k, k * self.a.interval, chk, impulse, tcomp)
        self.last_chk = chk

    def progress(self, k, tc, twait):
        a = self.a
        now = time.time()
        if now - self.last_progress < a.progress and not (a.intervals and k == a.intervals):
            return
        self.last_progress = now
        el = now - self.t0
        eta = ""
        if a.intervals and k > 0:
            eta = f", ETA {el / k * max(a.intervals - k, 0):.1f} s"
        c = self.last_chk
        tot = f"/{a.intervals}" if a.intervals else ""
        log(f"exchange {k}{tot} t = {k * a.interval:.6g} s, {c['n']} particles "
            f"({c['n_lost']} lost), compute {tc * 1e3:.2f} ms, momentum residual "
            f"{c['p_residual']:.1e}, wall {el:.1f} s{eta}")

    def watch_parent(self):
        if self.a.parent_pid and not os.path.exists(f"/proc/{self.a.parent_pid}"):
            raise Abort(f"the run script (pid {self.a.parent_pid}) is gone")

    def abort_all(self, msg):
        for p in self.peers.values():
            try:
                self.sock.send_multipart([p.ident, json.dumps({"type": "abort", "message": msg}).encode()],
                                         flags=zmq.DONTWAIT)
            except zmq.ZMQError:
                pass
        self.checklog.close()

    def close(self):
        self.mon.close(0)
        self.sock.close()
        self.ctx.term()


def parse_args(argv=None):
    ap = argparse.ArgumentParser(prog="tribocoupler", description=__doc__.split("\n\n")[0])
    ap.add_argument("--endpoint", required=True, help="ipc:///path or tcp://127.0.0.1:PORT")
    ap.add_argument("--token", default=os.environ.get("TRIBO_COUPLER_TOKEN", ""))
    ap.add_argument("--allow-remote", action="store_true")
    ap.add_argument("--mode", choices=("two-way", "one-way", "analytic"), default="two-way")
    ap.add_argument("--dem-ranks", type=int, default=1)
    ap.add_argument("--cfd-ranks", type=int, default=None)
    ap.add_argument("--interval", type=float, required=True, help="coupling interval, s")
    ap.add_argument("--intervals", type=int, default=0, help="expected number (for the ETA)")
    ap.add_argument("--grid", type=float, nargs=9, required=True,
                    metavar=("X0", "Y0", "Z0", "X1", "Y1", "Z1", "NX", "NY", "NZ"))
    ap.add_argument("--drag", default="gidaspow", choices=draglaws.LAWS)
    ap.add_argument("--model", default="A", choices=("A", "B"))
    ap.add_argument("--voidfraction", default="centre", choices=VOIDFRACTION_MODELS)
    ap.add_argument("--rho-g", type=float, required=True)
    ap.add_argument("--mu-g", type=float, required=True)
    ap.add_argument("--gravity", type=float, nargs=3, default=(0.0, 0.0, 0.0),
                    help="for the hydrostatic buoyancy -rho_g V_p g on the particles")
    ap.add_argument("--gas-u", type=float, nargs=3, default=(0.0, 0.0, 0.0),
                    help="analytic mode: uniform gas velocity, m/s")
    ap.add_argument("--gas-gradp", type=float, nargs=3, default=(0.0, 0.0, 0.0),
                    help="analytic mode: uniform dynamic pressure gradient, Pa/m")
    ap.add_argument("--eps-min", type=float, default=0.2)
    ap.add_argument("--strict-locate", action="store_true",
                    help="abort when a particle is outside the grid")
    ap.add_argument("--log", default="", help="HDF5 file of the per-interval checks")
    ap.add_argument("--timeout", type=float, default=30.0,
                    help="deadline for each exchange's messages, s")
    ap.add_argument("--connect-timeout", type=float, default=60.0)
    ap.add_argument("--progress", type=float, default=2.0, help="seconds between progress lines")
    ap.add_argument("--parent-pid", type=int, default=0)
    ap.add_argument("--max-message", type=int, default=1 << 30)
    a = ap.parse_args(argv)
    if a.cfd_ranks is None:
        a.cfd_ranks = 0 if a.mode == "analytic" else 1
    if a.mode == "analytic" and a.cfd_ranks:
        ap.error("--mode analytic runs without CFD ranks")
    if a.mode != "analytic" and a.cfd_ranks < 1:
        ap.error(f"--mode {a.mode} needs --cfd-ranks >= 1")
    if a.dem_ranks < 1:
        ap.error("--dem-ranks must be >= 1")
    if not (a.interval > 0 and a.rho_g > 0 and a.mu_g > 0 and 0 < a.eps_min < 1):
        ap.error("--interval, --rho-g, --mu-g must be > 0 and 0 < --eps-min < 1")
    return a


def main(argv=None):
    a = parse_args(argv)
    signal.signal(signal.SIGTERM, lambda *_: (_ for _ in ()).throw(Abort("terminated (SIGTERM)")))
    c = Coupler(a)
    code = 0
    try:
        c.run()
    except Abort as e:
        log(f"ERROR: {e}")
        c.abort_all(str(e))
        code = EXIT_ABORT
    except KeyboardInterrupt:
        c.abort_all("coupler interrupted")
        code = EXIT_ABORT
    finally:
        c.close()
        if a.endpoint.startswith("ipc://"):
            try:
                os.unlink(a.endpoint[6:])
            except OSError:
                pass
    return code


if __name__ == "__main__":
    sys.exit(main())
