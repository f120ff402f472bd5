"""What the benches share: the paths (tests/ and cfd-coupler/ importable), the liggghts-tribo
driver ($TRIBO_LIGGGHTS or build/bin/liggghts-tribo) and its command line, the CPU time of
finished child processes, CSV files, matplotlib without a display and a figure's labels and file."""
import csv
import os
import resource
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
for _p in (ROOT / "tests", ROOT / "cfd-coupler"):
    if str(_p) not in sys.path:
        sys.path.insert(0, str(_p))
DRIVER = Path(os.environ.get("TRIBO_LIGGGHTS", ROOT / "build" / "bin" / "liggghts-tribo"))


def driver_cmd(infile, driver=None):
    """The command that runs the input script `infile` (in the working directory) quietly."""
    return [str(driver or DRIVER), "-in", str(infile), "-log", "none", "-echo", "none"]


def children_cpu():
    """CPU seconds (user + system) of the finished child processes so far."""
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def write_csv(path, rows, header=None):
    """rows (dicts: their keys are the header; or sequences under `header`) to the file path,
    its folder made if missing; returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as fh:
        if header is None:
            w = csv.DictWriter(fh, fieldnames=list(rows[0]))
            w.writeheader()
        else:
            w = csv.writer(fh)
            w.writerow(header)
        w.writerows(rows)
    return path


def pyplot():
    """matplotlib.pyplot on the Agg backend (no display)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def save_figure(fig, ax, path, xlabel, ylabel, title=None):
    """The axes' labels (and title), a legend, the layout, and the figure as PNG at `path`
    (120 dpi, like the docs' figures); prints and returns the path."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title, fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    print(f"wrote {path}")
    return path
