"""LIGGGHTS custom dump files: a streaming reader and the HDF5 converter.

A dump holds one or more snapshots::

    ITEM: TIMESTEP
    1000
    ITEM: NUMBER OF ATOMS
    64
    ITEM: BOX BOUNDS ff ff ff
    -0.001 0.001
    ...
    ITEM: ATOMS id type x y z vx vy vz radius mass q f_tc[1] f_tc[2]
    1 2 -0.00075 ...

`iter_snapshots` yields them one at a time (only one snapshot is in memory),
`dump_to_hdf5` writes them to HDF5 as they are read.
"""
import collections
import gzip
import os
import sys
import time as _time
import warnings

import numpy as np

from . import units as _units

#: files larger than this (bytes) show a progress bar unless told otherwise
PROGRESS_THRESHOLD = 4 * 1024 * 1024

H5_FORMAT = "tribopost-dump-1"


class DumpFormatError(ValueError):
    """The dump file is not a well-formed LIGGGHTS custom dump."""


class Snapshot:
    """One dump snapshot: step, box and a dict of per-particle column arrays.

    ``snap["q"]`` is the column array; ``snap.columns`` the names in dump
    order; ``snap.units`` the SI unit of each column.
    """

    def __init__(self, step, data, box=None, box_header="", units=None, time=None, index=None):
        self.step = int(step)
        self.data = data
        self.box = box
        self.box_header = box_header
        self.units = units if units is not None else _units.column_units(list(data))
        self.time = time
        self.index = index

    @property
    def columns(self):
        return list(self.data)

    @property
    def natoms(self):
        return len(next(iter(self.data.values()))) if self.data else 0

    def __getitem__(self, name):
        try:
            return self.data[name]
        except KeyError:
            raise KeyError(f"column '{name}' is not in the dump (columns: {' '.join(self.data)})") from None

    def __contains__(self, name):
        return name in self.data

    def get(self, name, default=None):
        return self.data.get(name, default)

    def radius(self):
        """Particle radii (m), from the 'radius' or the 'diameter' column."""
        if "radius" in self.data:
            return np.asarray(self.data["radius"], float)
        if "diameter" in self.data:
            return 0.5 * np.asarray(self.data["diameter"], float)
        raise KeyError("the dump has neither a 'radius' nor a 'diameter' column")

    def mass(self, density=None):
        """Particle masses (kg): the 'mass' column, else density * 4/3 pi r^3."""
        if "mass" in self.data:
            return np.asarray(self.data["mass"], float)
        rho = density if density is not None else self.data.get("density")
        if rho is None:
            raise KeyError("the dump has no 'mass' column (and no 'density' column): give the density")
        return np.asarray(rho, float) * 4.0 / 3.0 * np.pi * self.radius() ** 3

    def select(self, mask):
        """A new Snapshot with the particles where `mask` is true."""
        return Snapshot(self.step, {k: v[mask] for k, v in self.data.items()}, self.box,
                        self.box_header, self.units, self.time, self.index)

    def __repr__(self):
        return f"Snapshot(step={self.step}, natoms={self.natoms}, columns={self.columns})"


class Progress:
    """A text progress bar on stderr: ``dump2h5 [######    ]  60%  12.0/20.0 MB``."""

    def __init__(self, total, label="", stream=None, enabled=True, width=30):
        self.total = max(int(total), 1)
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = enabled
        self.width = width
        self._last = -1
        self._t0 = _time.monotonic()

    def update(self, done):
        if not self.enabled:
            return
        pct = int(100 * min(done, self.total) / self.total)
        if pct == self._last:
            return
        self._last = pct
        n = self.width * pct // 100
        self.stream.write(f"\r{self.label} [{'#' * n}{' ' * (self.width - n)}] {pct:3d}%  "
                          f"{done / 1e6:.1f}/{self.total / 1e6:.1f} MB")
        self.stream.flush()

    def close(self, done=None):
        if not self.enabled:
            return
        self.update(self.total if done is None else done)
        self.stream.write(f"  {_time.monotonic() - self._t0:.1f} s\n")
        self.stream.flush()


def _want_progress(path, progress):
    if progress is None:  # by default only for large files and a terminal (no bars in log files)
        try:
            return sys.stderr.isatty() and os.path.getsize(path) > PROGRESS_THRESHOLD
        except OSError:
            return False
    return bool(progress)


def _parse_block(lines, ncol, first_line_no, path):
    text = b" ".join(lines)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            arr = np.fromstring(text, dtype=float, sep=" ")
        except (ValueError, DeprecationWarning):
            arr = None
    if arr is not None and arr.size == len(lines) * ncol:
        return arr.reshape(len(lines), ncol)
    # find the offending line for a useful message
    for k, line in enumerate(lines):
        tok = line.split()
        if len(tok) != ncol:
            raise DumpFormatError(f"{path}:{first_line_no + k}: expected {ncol} values, found {len(tok)}")
        try:
            [float(t) for t in tok]
        except ValueError:
            raise DumpFormatError(f"{path}:{first_line_no + k}: not a number in "
                                  f"'{line.decode(errors='replace').strip()}'") from None
    raise DumpFormatError(f"{path}:{first_line_no}: cannot parse the ATOMS block")


class _Reader:
    def __init__(self, path):
        self.path = str(path)
        if not os.path.exists(self.path):
            raise FileNotFoundError(f"{self.path}: no such file")
        self.raw = open(self.path, "rb")
        self.f = gzip.GzipFile(fileobj=self.raw) if self.path.endswith(".gz") else self.raw
        self.line_no = 0

    def readline(self):
        line = self.f.readline()
        if line:
            self.line_no += 1
        return line

    def position(self):
        return self.raw.tell()

    def close(self):
        if self.f is not self.raw:
            self.f.close()
        self.raw.close()


def iter_snapshots(path, progress=None, sort=True, impact_fix=None, dt=None):
    """Yield the snapshots of a LIGGGHTS custom dump one at a time (streaming).

    progress: None (bar on stderr when the file is larger than
    PROGRESS_THRESHOLD), True or False.  sort: order the particles by id.
    impact_fix: ID of the charging fix (for the units of its columns).
    dt: time-step size (s); sets ``snap.time = step * dt``.
    A snapshot cut short by the end of the file (a run still writing, or
    killed) is dropped with a warning on stderr; any other malformation raises
    DumpFormatError.
    """
    r = _Reader(path)
    bar = Progress(os.path.getsize(path), "reading " + os.path.basename(str(path)),
                   enabled=_want_progress(path, progress))
    index = 0
    try:
        step = None
        natoms = None
        box, box_header, dump_time = None, "", None
        while True:
            line = r.readline()
            if not line:
                if step is not None:
                    _truncated(path, r.line_no, step)
                break
            s = line.strip()
            if not s:
                continue
            if not s.startswith(b"ITEM:"):
                raise DumpFormatError(f"{path}:{r.line_no}: expected an 'ITEM:' line, found "
                                      f"'{s[:60].decode(errors='replace')}'")
            item = s[5:].strip().decode()
            if item.startswith("TIMESTEP"):
                if step is not None:
                    raise DumpFormatError(f"{path}:{r.line_no}: new TIMESTEP before the ATOMS of step {step}")
                v = r.readline()
                if not v:
                    _truncated(path, r.line_no, "?")
                    break
                try:
                    step = int(v.split()[0])
                except (ValueError, IndexError):
                    raise DumpFormatError(f"{path}:{r.line_no}: bad time step '{v.strip().decode()}'") from None
                natoms, box, box_header, dump_time = None, None, "", None
            elif step is None:
                raise DumpFormatError(f"{path}:{r.line_no}: 'ITEM: {item}' before 'ITEM: TIMESTEP'")
            elif item.startswith("NUMBER OF ATOMS"):
                v = r.readline()
                if not v:
                    _truncated(path, r.line_no, step)
                    break
                natoms = int(v.split()[0])
            elif item.startswith("TIME"):
                v = r.readline()
                dump_time = float(v.split()[0]) if v else None
            elif item.startswith("UNITS"):
                r.readline()
            elif item.startswith("BOX BOUNDS"):
                box_header = item[len("BOX BOUNDS"):].strip()
                rows = [r.readline() for _ in range(3)]
                if not rows[-1]:
                    _truncated(path, r.line_no, step)
                    step = None
                    break
                box = np.array([[float(t) for t in row.split()] for row in rows])
            elif item.startswith("ATOMS"):
                cols = item[len("ATOMS"):].split()
                if natoms is None:
                    raise DumpFormatError(f"{path}:{r.line_no}: ATOMS before NUMBER OF ATOMS")
                first = r.line_no + 1
                lines = []
                while len(lines) < natoms:          # in chunks, so that the bar moves within a snapshot
                    lines += [r.readline() for _ in range(min(65536, natoms - len(lines)))]
                    bar.update(r.position())
                if natoms and not lines[-1].strip():
                    _truncated(path, r.line_no, step)
                    step = None
                    break
                try:
                    arr = _parse_block(lines, len(cols), first, path) if natoms else np.zeros((0, len(cols)))
                except DumpFormatError:
                    if not lines[-1].endswith(b"\n") and not r.readline():   # last line cut by the end of file
                        _truncated(path, r.line_no, step)
                        step = None
                        break
                    raise
                data = {}
                for k, c in enumerate(cols):
                    col = arr[:, k]
                    data[c] = np.rint(col).astype(np.int64) if c in _units.INTEGER_COLUMNS else col.copy()
                if sort and "id" in data and natoms:
                    order = np.argsort(data["id"], kind="stable")
                    data = {c: v[order] for c, v in data.items()}
                t = step * dt if dt is not None else dump_time
                yield Snapshot(step, data, box, box_header, _units.column_units(cols, impact_fix), t, index)
                index += 1
                step = None
                bar.update(r.position())
            else:
                raise DumpFormatError(f"{path}:{r.line_no}: unknown item 'ITEM: {item}'")
    finally:
        bar.close(r.position())
        r.close()


def _truncated(path, line_no, step):
    sys.stderr.write(f"tribopost: warning: {path}:{line_no}: the snapshot of step {step} is cut short "
                     "by the end of the file; it is dropped\n")


def read_snapshot(path, index=-1, **kw):
    """One snapshot of a text dump or of a dump2h5 HDF5 file (`index` as in a Python list)."""
    if not os.path.exists(path):
        raise FileNotFoundError(f"{path}: no such file")
    if _is_hdf5(path):
        return read_h5_snapshot(path, index)
    if index >= 0:
        for snap in iter_snapshots(path, **kw):
            if snap.index == index:
                return snap
        raise IndexError(f"{path}: there is no snapshot {index}")
    last = collections.deque(iter_snapshots(path, **kw), maxlen=-index)
    if len(last) < -index:
        raise IndexError(f"{path}: there is no snapshot {index} ({len(last)} in the file)")
    return last[0]


def read_snapshots(path, **kw):
    """All snapshots (a list: for small files; use iter_snapshots for large ones)."""
    if _is_hdf5(path):
        return list(iter_h5_snapshots(path))
    return list(iter_snapshots(path, **kw))


def _is_hdf5(path):
    import h5py
    try:
        return h5py.is_hdf5(str(path))
    except OSError:
        return False


def dump_to_hdf5(dump_path, h5_path, dt=None, progress=None, sort=True, impact_fix=None,
                 compression=None):
    """Convert a LIGGGHTS custom dump to HDF5, one snapshot at a time.

    Layout: root datasets ``step`` (1), ``natoms`` (1) and, with `dt` or a
    dump that has ITEM: TIME, ``time`` (s), one entry per snapshot; group
    ``snapshots/<k:06d>`` per snapshot with attributes ``step``, ``natoms``
    (and ``time``), a ``box`` dataset (m) and one dataset per dump column.
    Every dataset has a ``units`` attribute.  Returns the number of snapshots.
    """
    import h5py
    n = 0
    with h5py.File(h5_path, "w") as h5:
        h5.attrs["format"] = H5_FORMAT
        h5.attrs["source"] = os.path.abspath(str(dump_path))
        h5.attrs["creator"] = "tribopost dump2h5"
        if dt is not None:
            h5.attrs["dt"] = float(dt)
            h5.attrs["dt_units"] = "s"
        steps = h5.create_dataset("step", (0,), maxshape=(None,), dtype="i8", chunks=(1024,))
        steps.attrs["units"] = "1"
        nat = h5.create_dataset("natoms", (0,), maxshape=(None,), dtype="i8", chunks=(1024,))
        nat.attrs["units"] = "1"
        times = None
        snaps = h5.create_group("snapshots")
        for snap in iter_snapshots(dump_path, progress=progress, sort=sort, impact_fix=impact_fix, dt=dt):
            g = snaps.create_group(f"{snap.index:06d}")
            g.attrs["step"] = snap.step
            g.attrs["natoms"] = snap.natoms
            g.attrs["columns"] = np.array(snap.columns, dtype=h5py.string_dtype())
            if snap.box is not None:
                b = g.create_dataset("box", data=snap.box)
                b.attrs["units"] = "m"
                b.attrs["header"] = snap.box_header
            for c in snap.columns:
                d = g.create_dataset(c.replace("/", "_"), data=snap[c], compression=compression)
                d.attrs["units"] = snap.units[c]
            if snap.time is not None:
                g.attrs["time"] = snap.time
                if times is None:
                    times = h5.create_dataset("time", (n,), maxshape=(None,), dtype="f8", chunks=(1024,),
                                              fillvalue=np.nan)
                    times.attrs["units"] = "s"
            for ds, v in ((steps, snap.step), (nat, snap.natoms), (times, snap.time)):
                if ds is not None:
                    ds.resize((n + 1,))
                    ds[n] = v if v is not None else np.nan
            if n == 0:
                h5.attrs["columns"] = np.array(snap.columns, dtype=h5py.string_dtype())
            n += 1
    return n


def iter_h5_snapshots(path):
    """Yield the snapshots of a dump2h5 file in order."""
    import h5py
    with h5py.File(path, "r") as h5:
        if "snapshots" not in h5:
            raise ValueError(f"{path}: not a tribopost dump2h5 file (no 'snapshots' group)")
        for name in sorted(h5["snapshots"], key=int):
            yield _h5_snapshot(h5["snapshots"][name], int(name))


def read_h5_snapshot(path, index=-1):
    import h5py
    with h5py.File(path, "r") as h5:
        if "snapshots" not in h5:
            raise ValueError(f"{path}: not a tribopost dump2h5 file (no 'snapshots' group)")
        names = sorted(h5["snapshots"], key=int)
        try:
            name = names[index]
        except IndexError:
            raise IndexError(f"{path}: there is no snapshot {index} ({len(names)} in the file)") from None
        return _h5_snapshot(h5["snapshots"][name], int(name))


def _h5_snapshot(g, index):
    data, units = {}, {}
    names = [c.decode() if isinstance(c, bytes) else str(c) for c in g.attrs["columns"]] \
        if "columns" in g.attrs else [c for c in g if c != "box"]
    for c in names:
        d = g[c.replace("/", "_")]
        data[c] = d[()]
        u = d.attrs.get("units", _units.UNKNOWN)
        units[c] = u.decode() if isinstance(u, bytes) else str(u)
    box = g["box"][()] if "box" in g else None
    header = g["box"].attrs.get("header", "") if "box" in g else ""
    return Snapshot(g.attrs["step"], data, box, header, units, g.attrs.get("time"), index)


def pool_snapshots(path, columns, snapshots=None, last=None, types=None):
    """Pool columns over several snapshots of a dump (text or dump2h5), reading one at a time.

    `snapshots`: indices as in a Python list (negative from the end), or
    `last`: the last N snapshots (default: the last one).  `types`: keep only
    particles of these types.  Returns (dict column -> float64 array with the
    pooled values of all chosen snapshots, list of chosen snapshot indices,
    list of their steps).  Only the chosen columns of at most the needed
    snapshots are kept in memory.
    """
    if snapshots is not None and last is not None:
        raise ValueError("give either snapshots or last, not both")
    if snapshots is None:
        last = 1 if last is None else int(last)
        if last < 1:
            raise ValueError(f"last = {last}: must be at least 1")
    else:
        snapshots = [int(k) for k in snapshots]
        if not snapshots:
            raise ValueError("no snapshot index given")
    want_pos = set(k for k in snapshots if k >= 0) if snapshots is not None else set()
    tail_len = last if snapshots is None else max([-k for k in snapshots if k < 0] or [0])
    tail = collections.deque(maxlen=tail_len) if tail_len else None
    hits = {}
    n = 0
    it = iter_h5_snapshots(path) if _is_hdf5(path) else iter_snapshots(path)
    for snap in it:
        if types is not None:
            if "type" not in snap:
                raise KeyError(f"{path} has no 'type' column for the particle types")
            snap = snap.select(np.isin(snap["type"], list(types)))
        item = (n, snap.step, {c: np.asarray(snap[c], float) for c in columns})
        if n in want_pos:
            hits[n] = item
        if tail is not None:
            tail.append(item)
        n += 1
    if n == 0:
        raise ValueError(f"{path}: no snapshot")
    if snapshots is None:
        if len(tail) < last:
            raise IndexError(f"{path}: {last} snapshots asked for, the file has {n}")
        chosen = list(tail)
    else:
        idx = []
        for k in snapshots:
            j = k if k >= 0 else n + k
            if not 0 <= j < n:
                raise IndexError(f"{path}: there is no snapshot {k} ({n} in the file)")
            if j not in idx:
                idx.append(j)
        chosen = [hits[j] if j in hits else tail[j - (n - len(tail))] for j in sorted(idx)]
    data = {c: np.concatenate([ch[2][c] for ch in chosen]) for c in columns}
    return data, [ch[0] for ch in chosen], [ch[1] for ch in chosen]
