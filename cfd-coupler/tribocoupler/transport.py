"""The coupler's transport: one ZeroMQ ROUTER socket that every DEM and CFD rank connects
to, messages as multipart frames (a JSON header, then raw arrays: cfd-coupler/wire/wire.toml),
and a monitor that reports closed connections (a peer that died)."""
import json
import os
import time

import numpy as np
import zmq
import zmq.utils.monitor


class Abort(Exception):
    """Ends the run: every peer is told, the check log is closed."""


def decode_header(raw):
    """A message's JSON header (bytes): a dict with a string 'type', else ValueError."""
    hdr = json.loads(bytes(raw).decode("utf-8"))  # UnicodeDecodeError is a ValueError
    if not isinstance(hdr, dict) or not isinstance(hdr.get("type"), str):
        raise ValueError("not a JSON object with a 'type'")
    return hdr


def log(msg):
    print(f"coupler: {msg}", flush=True)


class Transport:
    def __init__(self, endpoint, token, allow_remote=False, max_message=1 << 30):
        self.ctx = zmq.Context()
        self.sock = self.ctx.socket(zmq.ROUTER)
        self.sock.setsockopt(zmq.ROUTER_MANDATORY, 1)
        self.sock.setsockopt(zmq.LINGER, 500)
        self.sock.setsockopt(zmq.MAXMSGSIZE, max_message)
        ep = endpoint
        if ep.startswith("tcp://"):
            if not token:
                raise SystemExit("coupler: a TCP endpoint needs a per-run token "
                                 "(--token or TRIBO_COUPLER_TOKEN)")
            host = ep[6:].rsplit(":", 1)[0]
            if host not in ("127.0.0.1", "localhost", "[::1]") and not allow_remote:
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
        self.closed = []       # (fd, time) of closed connections, newest last
        self.refused = 0

    def send(self, ident, name, header, arrays=()):
        """Sends a header and arrays to the peer `ident` (`name` for the error)."""
        frames = [ident, json.dumps(header).encode()]
        frames += [np.ascontiguousarray(x).tobytes() for x in arrays]
        try:
            self.sock.send_multipart(frames, flags=zmq.DONTWAIT)
        except zmq.ZMQError as e:
            raise Abort(f"cannot send to {name}: {e}") from None

    def refuse(self, ident, why, reply=None):
        """Counts and logs a message that is not taken; `reply` is sent as an error."""
        self.refused += 1
        if self.refused <= 20:
            log(f"refused a message: {why}")
        if reply is not None:
            try:
                self.sock.send_multipart([ident, json.dumps({"type": "error", "message": reply}).encode()],
                                         flags=zmq.DONTWAIT)
            except zmq.ZMQError:
                pass

    def poll(self, timeout_ms, known=lambda ident: None):
        """One message (ident, header dict, frames, fd) or None.  `known(ident)` names a
        connected peer (it is told about a malformed message) or returns None."""
        ev = dict(self.poller.poll(timeout_ms))
        if self.mon in ev:
            msg = zmq.utils.monitor.recv_monitor_message(self.mon)
            # a peer that says bye and exits: the bye may be read after the
            # event, so a closed connection counts after a grace time
            self.closed.append((msg.get("value"), time.time()))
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
            hdr = decode_header(frames[1].bytes)
        except (ValueError, UnicodeDecodeError) as e:
            name = known(ident)
            # a connected peer is told (it then stops with the message)
            self.refuse(ident, f"not a protocol message ({e})" + (f" from {name}" if name else ""),
                        "protocol error: not a JSON header" if name else None)
            return None
        return ident, hdr, [f.bytes for f in frames[2:]], fd

    def closed_since(self, grace):
        """File descriptors whose connection closed more than `grace` s ago (forgotten
        after that)."""
        now = time.time()
        old = [fd for fd, t in self.closed if now - t > grace]
        self.closed = [(fd, t) for fd, t in self.closed if now - t <= grace]
        return old

    def close(self):
        self.mon.close(0)
        self.sock.close()
        self.ctx.term()
