"""tribopost: post-processing of tribo-electric charging simulations (LIGGGHTS 3.8 + tribo fixes).

Library first, thin command line (``python3 -m tribopost --help``).  All
functions take and return numpy arrays in SI units.

    from tribopost import read_snapshot, read_event_log, analysis
    snap = read_snapshot("dump.box")               # last snapshot
    qm, per = analysis.charge_to_mass(snap["q"], snap["mass"])
    log = read_event_log("events.h5")
    stats = analysis.impact_statistics(log["partner"], log["wall"], log["vn"], n_particles=512)
"""
__version__ = "0.1.0"

from . import analysis, units  # noqa: F401
from .dump import (DumpFormatError, Snapshot, dump_to_hdf5, iter_h5_snapshots,  # noqa: F401
                   iter_snapshots, pool_snapshots, read_h5_snapshot, read_snapshot, read_snapshots)
from .events import (EVENT_FIELDS, EventLog, EventLogError, EventLogWriter,  # noqa: F401
                     read_event_log, read_event_logs, write_event_log)
