"""tribocoupler daemon: the CFD-DEM coupling daemon (see docs/tribocoupler.md).

DEM ranks (fix cfd/coupling) and CFD ranks (triboGasFoam with `coupler on`)
connect to one ZeroMQ ROUTER socket (tribocoupler.transport).  Every coupling
interval each DEM rank sends only its own particles and each CFD rank only its
own cells; the daemon locates the particles in the (uniform Cartesian) grid,
computes the void fraction, interpolates gas velocity and pressure gradient,
evaluates the drag law (tribocoupler.physics) and answers each rank with its
part: per-particle K, u, F_exp to DEM ranks, per-cell voidfraction, Ksl, Us,
Fexp to CFD ranks.  Cost is linear in the number of particles and cells; no
rank ever sees all particles.  The message layout is cfd-coupler/wire/wire.toml
(tribocoupler.wire); the run's facts come from a scene file (tribocoupler.scene,
--scene) or from the command line.
"""
import argparse
import math
import os
import signal
import sys
import time

import numpy as np

from . import drag as draglaws
from .argtypes import finite, integer
from . import wire
from .checklog import CheckLog
from .hitgas import HitGas
from .grid import SAMPLE_SETS, VOIDFRACTION_MODELS
from .physics import Physics
from .transport import Abort, Transport, decode_header, log

PROTOCOL = wire.PROTOCOL
EXIT_ABORT = 2
# columns of the particles and forces tables (wire.toml)
P_X, P_V, P_D, P_RHO = wire.col("particles", "x"), wire.col("particles", "vx"), \
    wire.col("particles", "d"), wire.col("particles", "rho")
F_K, F_U, F_F = wire.col("forces", "K"), wire.col("forces", "ux"), wire.col("forces", "fx")
T_K, T_O = wire.col("torques", "Kr"), wire.col("torques", "Ox")
NO_CFD = ("analytic", "hit")   # modes whose gas lives in the daemon


class Peer:
    def __init__(self, ident, role, rank, nranks, fd):
        self.ident, self.role, self.rank, self.nranks, self.fd = ident, role, rank, nranks, fd
        self.bye = False
        self.cells = None      # CFD: flat grid indices of its cells
        self.pending = None    # message of the current interval
        self.early = {}        # direct path: checks of later exchanges (exchange -> header)

    def name(self):
        return f"{self.role} rank {self.rank}"


def is_multiple(T, dt):
    q = T / dt
    return dt > 0 and round(q) >= 1 and abs(q - round(q)) <= 1e-9 * max(1.0, q)


class Coupler:
    def __init__(self, a):
        self.a = a
        self.gas = None
        if a.mode == "hit":
            try:
                self.gas = HitGas(a)
            except (ValueError, OSError) as e:
                raise Abort(f"--mode hit: {e}") from None
            self.phys = None
        else:
            self.phys = Physics(a)
        self.net = Transport(a.endpoint, a.token, a.allow_remote, a.max_message)
        self.peers = {}
        self.checklog = CheckLog(a.log)
        self.nsteps = {}       # role -> time steps per interval
        self.t0 = time.time()
        self.last_progress = 0.0
        self.ncfd_cells = 0
        # a resumed run (--start-time) reports its exchanges and times counted from t = 0: exchange
        # k of this process is at t = start_time + k interval, exchange k0 + k of the run (the
        # messages' own count starts at 0)
        self.k0 = int(round(a.start_time / a.interval))

    def time_of(self, k):
        """The simulated time of this process's exchange k, s (a resumed run: from its start)."""
        return self.a.start_time + k * self.a.interval

    # -------------------------------------------------------------- transport
    def send(self, peer, header, arrays=()):
        self.net.send(peer.ident, peer.name(), header, arrays)

    def refuse(self, ident, why, reply=None):
        self.net.refuse(ident, why, reply)

    def poll_once(self, timeout_ms):
        """One message (ident, header dict, frames, fd) or None; a closed connection of
        a peer that has not said bye ends the run."""
        m = self.net.poll(timeout_ms, lambda ident: self.peers[ident].name() if ident in self.peers else None)
        for fd in self.net.closed_since(0.3):
            for p in self.peers.values():
                if p.fd == fd and not p.bye:
                    raise Abort(f"the connection of {p.name()} closed (the process died?)")
        return m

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
        if a.cfd_ranks and a.locate == "grid":
            cover = np.zeros(self.phys.grid.ncell, np.int64)
            for p in self.peers.values():
                if p.role == "cfd":
                    np.add.at(cover, p.cells, 1)
            if np.any(cover != 1):
                raise Abort(f"the CFD ranks' cells do not cover the coupler grid once: "
                            f"{int((cover == 0).sum())} grid cells missing, "
                            f"{int((cover > 1).sum())} given twice")
        if a.data_path == "direct":
            self.welcome_direct()
        else:
            spin = int(self.gas is not None and self.gas.spin)
            for p in self.peers.values():
                self.send(p, {"type": "welcome", "interval": a.interval, "datapath": "daemon",
                              "nsteps": self.nsteps[p.role], "model": a.model, "mode": a.mode,
                              "spin": spin})
        log(f"handshake done: {a.dem_ranks} DEM rank(s), {a.cfd_ranks} CFD rank(s), interval "
            f"{a.interval:g} s = {self.nsteps.get('dem', 0)} DEM steps"
            + (", data path direct" + (" overlapped" if a.overlap else "") if a.data_path == "direct" else "")
            + (f" = {self.nsteps['cfd']} CFD steps" if a.cfd_ranks else "")
            + f", mode {a.mode}, drag {a.drag}, model {a.model}, voidfraction {a.voidfraction}")

    def welcome_direct(self):
        """The direct data path: every DEM rank gets the grid, the physics and, per grid cell,
        the CFD rank that owns it and its index there; every CFD rank the number of DEM ranks."""
        a, g = self.a, self.phys.grid
        if a.locate == "mesh":
            return self.welcome_mesh()
        owner = np.full(g.ncell, -1.0)
        local = np.full(g.ncell, -1.0)
        cfd = sorted((p for p in self.peers.values() if p.role == "cfd"), key=lambda p: p.rank)
        for p in cfd:
            owner[p.cells] = p.rank
            local[p.cells] = np.arange(len(p.cells))
        common = {"type": "welcome", "interval": a.interval, "datapath": "direct", "model": a.model,
                  "mode": a.mode, "vcell": g.vcell, "eps_min": a.eps_min, "overlap": int(a.overlap)}
        layout = wire.fields_arrays("layout", {"grid": np.array(a.grid, float),
                                               "gravity": np.asarray(a.gravity, float),
                                               "owner": owner, "local": local})
        for p in self.peers.values():
            if p.role == "dem":
                self.send(p, dict(common, nsteps=self.nsteps["dem"], drag=a.drag, voidfraction=a.voidfraction,
                                  rho=a.rho_g, mu=a.mu_g, dmean=a.dmean, ncfd=len(cfd),
                                  peers=" ".join(q.peer for q in cfd)), layout)
            else:
                self.send(p, dict(common, nsteps=self.nsteps["cfd"], ndem=a.dem_ranks))

    def welcome_mesh(self):
        """The direct data path on any mesh (locate "mesh", docs/coupling-mesh.md): every DEM rank
        gets the physics and the bounding box of each CFD rank's cells; the CFD ranks locate."""
        a = self.a
        cfd = sorted((p for p in self.peers.values() if p.role == "cfd"), key=lambda p: p.rank)
        common = {"type": "welcome", "interval": a.interval, "datapath": "direct", "locate": "mesh",
                  "model": a.model, "mode": a.mode, "vcell": 0.0, "eps_min": a.eps_min, "near_wall": a.near_wall}
        layout = wire.fields_arrays("meshlayout", {"gravity": np.asarray(a.gravity, float),
                                                   "bbox": np.array([q.bbox for q in cfd], float)})
        for p in self.peers.values():
            if p.role == "dem":
                self.send(p, dict(common, nsteps=self.nsteps["dem"], drag=a.drag, voidfraction=a.voidfraction,
                                  rho=a.rho_g, mu=a.mu_g, ncfd=len(cfd),
                                  peers=" ".join(q.peer for q in cfd), samples=a.samples), layout)
            else:
                self.send(p, dict(common, nsteps=self.nsteps["cfd"], ndem=a.dem_ranks, samples=a.samples))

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
        if hdr.get("units") != wire.UNITS:
            reject(f"{role} uses units '{hdr.get('units')}', the coupler needs '{wire.UNITS}'")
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
            if a.locate == "grid" and not (isinstance(rho, (int, float)) and abs(rho - a.rho_g) <= 1e-9 * a.rho_g):
                reject(f"gas density: CFD has rho = {rho}, the coupler --rho-g {a.rho_g:g} kg/m3")
            if not (isinstance(nu, (int, float)) and abs(nu * rho - a.mu_g) <= 1e-9 * a.mu_g):
                reject(f"gas viscosity: CFD has nu*rho = {nu * rho if nu else nu} Pa s, "
                       f"the coupler --mu-g {a.mu_g:g} Pa s")
            if hdr.get("model") != a.model:
                reject(f"CFD uses model {hdr.get('model')}, the coupler --model {a.model}")
            try:
                nc = hdr.get("ncells")
                if not isinstance(nc, int) or nc < 0:
                    raise ValueError("ncells")
                cc, vol = wire.read_fields("cells", frames, nc)
            except ValueError:
                reject("CFD hello without cell centres and volumes")
            if a.locate == "mesh":
                bb = hdr.get("bbox")
                if not (isinstance(bb, list) and len(bb) == 6 and all(isinstance(v, (int, float)) for v in bb)):
                    reject(f"CFD rank {rank} gives no bounding box (an older solver?)")
                p.bbox = [float(v) for v in bb]
                if a.near_wall > 0:   # a centre up to near_wall wall cells outside this rank's mesh
                    wc = hdr.get("wall_cell")
                    if not (isinstance(wc, (int, float)) and not isinstance(wc, bool) and wc >= 0):
                        reject(f"CFD rank {rank} gives no wall_cell for --near-wall (an older solver?)")
                    grow = a.near_wall * float(wc)
                    p.bbox = [v - grow for v in p.bbox[:3]] + [v + grow for v in p.bbox[3:]]
                idx = np.arange(nc)
                bad = 0
            else:
                idx = self.phys.grid.centres_index(cc)
                bad = int((idx < 0).sum()) + int((np.abs(vol - self.phys.grid.vcell)
                                                  > 1e-6 * self.phys.grid.vcell).sum())
            if bad:
                reject(f"CFD rank {rank}: {bad} cells are not cells of the coupler grid "
                       f"(--grid {' '.join(f'{x:g}' for x in a.grid)}); the coupler supports "
                       "uniform Cartesian meshes that match --grid")
            p.cells = idx
            p.peer = hdr.get("peer", "")
            if a.data_path == "direct" and not (isinstance(p.peer, str) and p.peer):
                reject(f"CFD rank {rank} gives no endpoint for the direct data path (an older solver?)")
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
        if self.gas is not None and a.hit_save and k:
            self.gas.save(a.hit_save, k)
            log(f"gas of exchange {k - 1} (t = {self.gas.h.t:.9g} s) written to {a.hit_save}")
        log(f"done: {k} exchanges, {time.time() - self.t0:.1f} s wall, "
            f"{self.net.refused} refused message(s)")

    def collect(self, k):
        a = self.a
        deadline = time.time() + a.timeout
        direct = a.data_path == "direct"
        for p in self.peers.values():
            p.pending = p.early.pop(k, None) if direct else None
        while True:
            live = [p for p in self.peers.values() if not p.bye]
            if direct:
                # the ranks do not wait for the coupler: a rank may say bye right after the
                # checks of its last exchange
                have = [p for p in self.peers.values() if p.pending is not None]
                if not have and not live:
                    return "bye"
                if have and all(p.pending is not None or p.bye for p in self.peers.values()):
                    ended = [p for p in self.peers.values() if p.pending is None]
                    if ended:
                        done = sorted({p.role for p in ended})
                        raise Abort(f"{' and '.join(done)} finished before exchange {k} of the others: "
                                    "the run lengths of DEM and CFD do not match")
                    return "ok"
            elif not live:
                return "bye"
            if not direct and all(p.pending is not None for p in live):
                if any(p.bye for p in self.peers.values()):
                    done = sorted({p.role for p in self.peers.values() if p.bye})
                    raise Abort(f"{' and '.join(done)} finished before exchange {k} of the others: "
                                "the run lengths of DEM and CFD do not match")
                return "ok"
            if time.time() > deadline:
                late = [p.name() for p in live if p.pending is None]
                raise Abort(f"no data from {', '.join(late)} for {a.timeout:g} s at exchange {k} "
                            f"(t = {self.time_of(k):g} s): peer stalled or died")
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
                if not direct and any(q.pending is not None for q in self.peers.values() if not q.bye):
                    raise Abort(f"{p.name()} finished while others wait for exchange {k}: "
                                "the run lengths of DEM and CFD do not match")
                continue
            if t == "abort":
                raise Abort(f"{p.name()} aborted: {hdr.get('message', '')}")
            want = "checks" if self.a.data_path == "direct" else "particles" if p.role == "dem" else "gas"
            rows = [(hdr, frames)]
            if direct and t == want and frames:
                # the checks of several exchanges of a DEM rank in one message: the later rows
                # one frame each (docs/wire-format.md)
                try:
                    rows += [(self.checks_row(f, p), []) for f in frames]
                except ValueError as e:
                    self.refuse(ident, f"{p.name()}: bad '{t}' message ({e})", f"protocol error: {e}")
                    continue
            for hdr, frames in rows:
                t, ex = hdr.get("type"), hdr.get("exchange")
                if direct and t == want and isinstance(ex, int) and ex > k and p.pending is not None:
                    # the DEM ranks of the overlapped path run up to one interval ahead of the
                    # CFD's, and send the checks of several exchanges at once
                    p.early[ex] = hdr
                    continue
                if t != want or ex != k:
                    self.refuse(ident, f"{p.name()}: expected '{want}' of exchange {k}, got '{t}' "
                                f"of exchange {hdr.get('exchange')}",
                                f"protocol error: expected '{want}' of exchange {k}")
                    break
                try:
                    p.pending = self.parse(p, hdr, frames)
                except ValueError as e:
                    self.refuse(ident, f"{p.name()}: bad '{t}' message ({e})", f"protocol error: {e}")
                    break

    @staticmethod
    def checks_row(frame, p):
        """One later row of a checks message: the JSON header of that exchange's checks."""
        try:
            h = decode_header(frame)
        except ValueError as e:
            raise ValueError(f"a checks row is not JSON ({e})")
        if h.get("type") != "checks" or h.get("rank") != p.rank or h.get("role") != p.role:
            raise ValueError("a checks row of another type, role or rank")
        return h

    def parse(self, p, hdr, frames):
        if self.a.data_path == "direct":
            return hdr
        if p.role == "dem":
            n = hdr.get("n")
            spin = self.gas is not None and self.gas.spin
            if not isinstance(n, int) or n < 0 or len(frames) != 1 + spin:
                raise ValueError(f"particles: expected n = {n} rows of {wire.ncol('particles')} float64"
                                 + (f" and {n} rows of {wire.ncol('spins')} (spins)" if spin else ""))
            data = wire.read_table("particles", frames[0], n)
            if not np.all(np.isfinite(data)) or np.any(data[:, P_D] <= 0) or np.any(data[:, P_RHO] <= 0):
                raise ValueError("non-finite position/velocity or non-positive diameter/density")
            imp = hdr.get("impulse", [0.0, 0.0, 0.0])
            omega = wire.read_table("spins", frames[1], n) if spin else None
            if spin and not np.all(np.isfinite(omega)):
                raise ValueError("non-finite spin")
            return data, np.asarray(imp, float), omega
        U, gp = wire.read_fields("gas", frames, len(p.cells))
        if not (np.all(np.isfinite(U)) and np.all(np.isfinite(gp))):
            raise ValueError("non-finite gas velocity or pressure gradient")
        return U, gp

    def exchange(self, k):
        if self.a.data_path == "direct":
            return self.checks_direct(k)
        if self.gas is not None:
            return self.exchange_hit(k)
        t0 = time.time()
        ph = self.phys
        dem = sorted((p for p in self.peers.values() if p.role == "dem"), key=lambda p: p.rank)
        cfd = [p for p in self.peers.values() if p.role == "cfd"]
        for p in cfd:   # the gas state at the start of the interval (p is kinematic)
            U, gp = p.pending
            ph.U[p.cells] = U
            ph.gradp[p.cells] = gp * self.a.rho_g
        data = np.concatenate([p.pending[0] for p in dem]) if dem else np.zeros((0, wire.ncol("particles")))
        impulse = sum((p.pending[1] for p in dem), np.zeros(3))
        K, u, fexp, eps, Ksl, Us, Fexp, chk = ph.compute(data[:, P_X:P_X + 3], data[:, P_V:P_V + 3],
                                                         data[:, P_D], data[:, P_RHO])
        if chk["n_lost"] and self.a.strict_locate:
            raise Abort(f"exchange {k}: {chk['n_lost']} particle(s) outside the coupler grid")
        tcomp = time.time() - t0
        out = np.empty((len(K), wire.ncol("forces")))
        out[:, F_K], out[:, F_U:F_U + 3], out[:, F_F:F_F + 3] = K, u, fexp
        i0 = 0
        for p in dem:
            n = len(p.pending[0])
            self.send(p, {"type": "forces", "exchange": k, "n": n}, [out[i0:i0 + n]])
            i0 += n
        for p in cfd:
            c = p.cells
            self.send(p, {"type": "fields", "exchange": k},
                      wire.fields_arrays("fields", {"voidfraction": eps[c], "Ksl": Ksl[c],
                                                    "Us": Us[c], "Fexp": Fexp[c]}))
        self.checklog.write(k, self.time_of(k), chk, impulse, tcomp)
        self.last_chk = chk

    def exchange_hit(self, k):
        """--mode hit: the gas of the daemon (tribocoupler.hitgas) advanced to this exchange."""
        t0 = time.time()
        dem = sorted((p for p in self.peers.values() if p.role == "dem"), key=lambda p: p.rank)
        data = np.concatenate([p.pending[0] for p in dem])
        impulse = sum((p.pending[1] for p in dem), np.zeros(3))
        gas = self.gas
        omega = np.concatenate([p.pending[2] for p in dem]) if gas.spin else None
        K, u, fexp, rot, chk = gas.compute(k, data[:, P_X:P_X + 3], data[:, P_V:P_V + 3], data[:, P_D],
                                           data[:, P_RHO], omega, impulse, self.nsteps.get("dem"))
        tcomp = time.time() - t0
        out = np.empty((len(K), wire.ncol("forces")))
        out[:, F_K], out[:, F_U:F_U + 3], out[:, F_F:F_F + 3] = K, u, fexp
        if gas.spin:
            tq = np.empty((len(K), wire.ncol("torques")))
            tq[:, T_K], tq[:, T_O:T_O + 3] = rot
        i0 = 0
        for p in dem:
            n = len(p.pending[0])
            frames = [out[i0:i0 + n]] + ([tq[i0:i0 + n]] if gas.spin else [])
            self.send(p, {"type": "forces", "exchange": k, "n": n}, frames)
            i0 += n
        self.checklog.write(k, self.time_of(k), chk, impulse, tcomp)
        self.last_chk = chk

    def checks_direct(self, k):
        """The direct data path: the ranks did the exchange among themselves; their checks
        make the row of the check log."""
        dem = [p.pending for p in self.peers.values() if p.role == "dem"]
        cfd = [p.pending for p in self.peers.values() if p.role == "cfd"]

        def total(rows, key, shape=()):
            return sum((np.asarray(r.get(key, np.zeros(shape)), float) for r in rows), np.zeros(shape))
        n = int(total(dem, "n"))
        lost = int(total(dem, "n_lost"))
        pp, pg = total(dem, "p_particles", (3,)), total(cfd, "p_gas", (3,))
        near = int(total(dem, "n_near"))
        chk = dict(n=n, n_located=n - lost, n_lost=lost, n_near=near, v_particles=float(total(dem, "v_particles")),
                   v_solid_cells=float(total(cfd, "v_solid_cells")),
                   v_dropped=float(total(cfd, "v_dropped") + total(dem, "v_lost")),
                   p_particles=pp, p_gas=pg,
                   p_residual=float(np.abs(pp + pg).max() / (float(total(dem, "p_abs")) + 1e-300)))
        if lost:
            where = [x for r in dem for x in r.get("lost_at", [])][:10]
            msg = (f"exchange {k}: {lost} particle(s) in no cell of the gas mesh (no drag, not in the "
                   "void fraction), at " + ", ".join("(%.6g %.6g %.6g)" % tuple(x) for x in where)
                   + (" ..." if lost > len(where) else ""))
            if self.a.strict_locate:
                raise Abort(msg)
            log("WARNING: " + msg)
        if near:
            where = [x for r in dem for x in r.get("near_at", [])][:10]
            dmax = max(float(r.get("near_max", 0.0)) for r in dem)
            log(f"NOTE: exchange {k}: {near} particle(s) in no cell of the gas mesh but within --near-wall "
                f"{self.a.near_wall:g} cells of a wall face (up to {dmax:.3g} m) took the gas of that face's "
                "cell, at " + ", ".join("(%.6g %.6g %.6g)" % tuple(x) for x in where)
                + (" ..." if near > len(where) else ""))
        tcomp = max([float(r.get("t_compute", 0.0)) for r in dem + cfd] or [0.0])
        self.checklog.write(k, self.time_of(k), chk, total(dem, "impulse", (3,)), tcomp)
        self.last_chk = chk

    def progress(self, k, tc, twait):
        a = self.a
        now = time.time()
        kr = self.k0 + k        # the exchange of the run (a resumed run: counted from t = 0)
        if now - self.last_progress < a.progress and not (a.intervals and kr == a.intervals):
            return
        self.last_progress = now
        el = now - self.t0
        eta = ""
        if a.intervals and k > 0:   # the rate of this process's k exchanges, the run's remaining ones
            eta = f", ETA {el / k * max(a.intervals - kr, 0):.1f} s"
        c = self.last_chk
        tot = f"/{a.intervals}" if a.intervals else ""
        log(f"exchange {kr}{tot} t = {self.time_of(k):.6g} s, {c['n']} particles "
            f"({c['n_lost']} lost), compute {tc * 1e3:.2f} ms, momentum residual "
            f"{c['p_residual']:.1e}, wall {el:.1f} s{eta}")

    def watch_parent(self):
        if self.a.parent_pid and not os.path.exists(f"/proc/{self.a.parent_pid}"):
            raise Abort(f"the run script (pid {self.a.parent_pid}) is gone")

    def abort_all(self, msg):
        for p in self.peers.values():
            try:
                self.send(p, {"type": "abort", "message": msg})
            except Abort:
                pass
        self.checklog.close()

    def close(self):
        self.net.close()


def parse_args(argv=None):
    ap = argparse.ArgumentParser(prog="tribocoupler", description=__doc__.split("\n\n")[0])
    ap.add_argument("--endpoint", required=True, help="ipc:///path or tcp://127.0.0.1:PORT")
    ap.add_argument("--token", default=os.environ.get("TRIBO_COUPLER_TOKEN", ""))
    ap.add_argument("--allow-remote", action="store_true")
    ap.add_argument("--scene", default=None,
                    help="scene file (TOML, docs/scene-file.md): the run's facts; the options below "
                         "then only override what the scene does not say (endpoint, log, ...)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="override a value of the scene file (as run-coupled --set)")
    ap.add_argument("--mode", choices=("two-way", "one-way", "analytic", "hit"), default="two-way",
                    help="two-way/one-way: CFD ranks; analytic: uniform gas; hit: the turbulent "
                         "gas of cfd-coupler/hit in this process (the --hit-* options)")
    ap.add_argument("--dem-ranks", type=integer, default=1)
    ap.add_argument("--cfd-ranks", type=integer, default=None)
    ap.add_argument("--interval", type=finite, default=None, help="coupling interval, s")
    ap.add_argument("--intervals", type=integer, default=0, help="expected number (for the ETA)")
    ap.add_argument("--start-time", type=finite, default=0.0,
                    help="simulated time the run starts at, s (a resumed run: its restart point): the "
                         "progress, ETA and check log count from it")
    ap.add_argument("--grid", type=finite, nargs=9, default=None,
                    metavar=("X0", "Y0", "Z0", "X1", "Y1", "Z1", "NX", "NY", "NZ"))
    ap.add_argument("--drag", default="gidaspow", choices=draglaws.LAWS)
    ap.add_argument("--dmean", type=finite, default=0.0,
                    help="drag bvk-poly: the Sauter mean diameter of the mixture, m")
    ap.add_argument("--model", default="A", choices=("A", "B"))
    ap.add_argument("--voidfraction", default="centre", choices=VOIDFRACTION_MODELS)
    ap.add_argument("--rho-g", type=finite, default=None)
    ap.add_argument("--mu-g", type=finite, default=None)
    ap.add_argument("--gravity", type=finite, nargs=3, default=(0.0, 0.0, 0.0),
                    help="for the hydrostatic buoyancy -rho_g V_p g on the particles")
    ap.add_argument("--gas-u", type=finite, nargs=3, default=(0.0, 0.0, 0.0),
                    help="analytic mode: uniform gas velocity, m/s")
    ap.add_argument("--gas-gradp", type=finite, nargs=3, default=(0.0, 0.0, 0.0),
                    help="analytic mode: uniform dynamic pressure gradient, Pa/m")
    ap.add_argument("--hit-state", default="",
                    help="hit mode: the gas checkpoint (hit.HIT.save_checkpoint, `hit run`) to start from")
    ap.add_argument("--hit-coupling", choices=("two-way", "one-way"), default="one-way",
                    help="hit mode: two-way gives the particles' forces back to the gas")
    ap.add_argument("--hit-effects", default="none",
                    help="hit mode: comma list of lift, magnus, torque (Eqs. 2.6b, 2.8, 2.9) or none")
    ap.add_argument("--hit-order", type=integer, choices=(2, 4, 6, 8), default=4,
                    help="hit mode: interpolation points per axis")
    ap.add_argument("--hit-kernel", choices=("peskin4", "lagrange4"), default="peskin4",
                    help="hit mode: the kernel that spreads the particle forces on the gas nodes")
    ap.add_argument("--hit-save", default="",
                    help="hit mode: at the end, write the gas of the last exchange here; a run started "
                         "from it (--hit-state) with the DEM's restart continues the run")
    ap.add_argument("--hit-workers", type=integer, default=1, help="hit mode: FFT threads")
    ap.add_argument("--eps-min", type=finite, default=0.2)
    ap.add_argument("--data-path", choices=("auto", "daemon", "direct"), default="auto",
                    help="daemon: every particle through this process; direct: the DEM and CFD "
                         "ranks exchange point to point, this process only supervises; auto "
                         "(default): direct with CFD ranks, daemon for the analytic gas")
    ap.add_argument("--overlap", action="store_true",
                    help="direct path: the DEM ranks use the gas of the previous exchange and do not "
                         "wait for the CFD ranks' answer (explicit in time, one interval of lag)")
    ap.add_argument("--locate", choices=("grid", "mesh"), default="grid",
                    help="grid: the particles are located in the uniform --grid (the mesh must be that "
                         "grid); mesh: the CFD ranks locate them in their own cells, any OpenFOAM mesh "
                         "(needs --data-path direct; docs/coupling-mesh.md)")
    ap.add_argument("--samples", type=integer, default=14, choices=SAMPLE_SETS,
                    help="locate mesh: points per particle that spread its volume and sources over "
                         "the cells they fall in (1: all in the cell of the centre)")
    ap.add_argument("--strict-locate", action="store_true",
                    help="abort when a particle is outside the grid")
    ap.add_argument("--near-wall", type=finite, default=0.0,
                    help="locate mesh: a particle in no cell whose centre is within this fraction of "
                         "the wall cell's size V^(1/3) of a wall face takes that cell's gas, volume and "
                         "sources (counted as n_near; 0: off; docs/coupling-mesh.md)"),
    ap.add_argument("--log", default="", help="HDF5 file of the per-interval checks")
    ap.add_argument("--timeout", type=finite, default=30.0,
                    help="deadline for each exchange's messages, s")
    ap.add_argument("--connect-timeout", type=finite, default=60.0)
    ap.add_argument("--progress", type=finite, default=2.0, help="seconds between progress lines")
    ap.add_argument("--parent-pid", type=integer, default=0)
    ap.add_argument("--max-message", type=integer, default=1 << 30)
    argv = list(sys.argv[1:] if argv is None else argv)
    first, _ = ap.parse_known_args(argv)
    if first.scene:
        from . import scene as scenes
        try:
            s = scenes.load(first.scene, first.set)
        except scenes.SceneError as e:
            ap.error(str(e))
        # the scene's values are the defaults; the command line says the rest
        ap.set_defaults(**scenes.daemon_args(s))
    a = ap.parse_args(argv)
    if a.locate == "mesh" and a.grid is None:
        a.grid = [-1.0, -1.0, -1.0, 1.0, 1.0, 1.0, 1, 1, 1]   # not used: the CFD ranks locate
    for opt in ("interval", "grid", "rho_g", "mu_g"):
        if getattr(a, opt) is None:
            ap.error(f"--{opt.replace('_', '-')} is required (or --scene)")
    if a.cfd_ranks is None:
        a.cfd_ranks = 0 if a.mode in NO_CFD else 1
    if a.mode in NO_CFD and a.cfd_ranks:
        ap.error(f"--mode {a.mode} runs without CFD ranks")
    if a.mode not in NO_CFD and a.cfd_ranks < 1:
        ap.error(f"--mode {a.mode} needs --cfd-ranks >= 1")
    if a.dem_ranks < 1:
        ap.error("--dem-ranks must be >= 1")
    if a.data_path == "auto":
        a.data_path = "daemon" if a.mode in NO_CFD else "direct"
    if a.locate == "mesh" and a.data_path != "direct":
        ap.error("--locate mesh needs --data-path direct (the CFD ranks locate the particles)")
    if not (math.isfinite(a.near_wall) and a.near_wall >= 0):
        ap.error(f"--near-wall {a.near_wall}: must be a finite number >= 0")
    if a.near_wall > 0 and a.locate != "mesh":
        ap.error("--near-wall needs --locate mesh (the CFD ranks find the wall faces)")
    if a.locate == "mesh" and a.overlap:
        ap.error("--overlap needs --locate grid (the overlapped exchange is written for the uniform grid)")
    if a.drag == "bvk-poly" and not a.dmean > 0:
        ap.error(f"--drag bvk-poly needs --dmean > 0 (the Sauter mean diameter, m), got {a.dmean}")
    if a.data_path == "direct" and a.mode in NO_CFD:
        ap.error(f"--data-path direct needs CFD ranks (the {a.mode} gas runs through the daemon)")
    if a.mode == "hit":
        if not a.hit_state:
            ap.error("--mode hit needs --hit-state CHECKPOINT (a gas state of `hit run`)")
        try:
            from .hitgas import parse_effects
            parse_effects(a.hit_effects)
        except ValueError as e:
            ap.error(str(e))
        if a.hit_workers < 1:
            ap.error(f"--hit-workers must be >= 1, got {a.hit_workers}")
    elif a.hit_save:
        ap.error(f"--hit-save {a.hit_save}: only --mode hit has a gas in the daemon to save")
    if a.overlap and a.data_path != "direct":
        ap.error("--overlap needs --data-path direct")
    if not (a.interval > 0 and a.rho_g > 0 and a.mu_g > 0 and 0 < a.eps_min < 1):
        ap.error("--interval, --rho-g, --mu-g must be > 0 and 0 < --eps-min < 1")
    if not (a.start_time >= 0 and math.isfinite(a.start_time)):
        ap.error(f"--start-time must be a time >= 0 in s, got {a.start_time:g}")
    return a


def main(argv=None):
    a = parse_args(argv)
    signal.signal(signal.SIGTERM, lambda *_: (_ for _ in ()).throw(Abort("terminated (SIGTERM)")))
    try:
        c = Coupler(a)
    except Abort as e:
        log(f"ERROR: {e}")
        return EXIT_ABORT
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
