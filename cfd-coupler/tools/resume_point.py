#!/usr/bin/env python3
"""The latest point from which a coupled run can continue: the latest time that has both a DEM
restart file (ROOT.<step>, written by LIGGGHTS `restart N ROOT.*`) and an OpenFOAM time
directory in the case. Prints "<step> <time>"; with --prune, removes the case's later time
directories (so the gas starts from that time) and the dump's snapshots from that step on (they
are written again), and sets the case's startTime to it.

  resume_point.py --restart-root OUT/restart --case OUT/case --dt 5e-8 [--dump OUT/dump.duct] [--prune]
"""
import argparse
import re
import shutil
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from tribocoupler.argtypes import finite  # noqa: E402


def dem_steps(root):
    root = Path(root)
    steps = []
    for f in root.parent.glob(root.name + ".*"):
        m = re.fullmatch(re.escape(root.name) + r"\.(\d+)", f.name)
        if m and f.stat().st_size > 0:
            steps.append(int(m.group(1)))
    return sorted(steps)


def case_times(case):
    times = {}
    for d in Path(case).iterdir():
        if d.is_dir() and (d / "U").is_file() and (d / "p").is_file():
            try:
                times[float(d.name)] = d
            except ValueError:
                pass
    return times


def latest_common(steps, times, dt):
    """The largest (step, time, dir) with step * dt equal to a case time (to 1e-9 of a step)."""
    for step in reversed(steps):
        t = step * dt
        for tc, d in times.items():
            if abs(tc - t) <= 1e-9 * dt + 1e-12 * t and tc > 0:
                return step, tc, d
    return None


def truncate_dump(path, step):
    """Keep the snapshots of a LIGGGHTS text dump before `step` (the resumed run writes the one at
    `step` again, if it is due); a torn last snapshot goes too."""
    path = Path(path)
    if not path.is_file():
        return 0
    lines = path.read_text().splitlines(keepends=True)
    keep = len(lines)
    for i, line in enumerate(lines):
        if line.startswith("ITEM: TIMESTEP") and i + 1 < len(lines):
            try:
                if int(lines[i + 1]) >= step:
                    keep = i
                    break
            except ValueError:
                keep = i
                break
    path.write_text("".join(lines[:keep]))
    return len(lines) - keep


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--restart-root", required=True)
    ap.add_argument("--case", required=True)
    ap.add_argument("--dt", type=finite, required=True, help="DEM time step, s")
    ap.add_argument("--dump", help="LIGGGHTS text dump to cut back to the resume point")
    ap.add_argument("--prune", action="store_true")
    a = ap.parse_args(argv)
    if not a.dt > 0:
        sys.exit(f"resume_point: --dt expects a positive time step, got {a.dt}")
    if not Path(a.case, "system", "controlDict").is_file():
        sys.exit(f"resume_point: {a.case} is not an OpenFOAM case (no system/controlDict): nothing to resume")
    steps, times = dem_steps(a.restart_root), case_times(a.case)
    found = latest_common(steps, times, a.dt)
    if found is None:
        sys.exit(f"resume_point: no time has both a DEM restart file {a.restart_root}.<step> "
                 f"({len(steps)} found) and a gas time directory in {a.case} ({len(times)} found)")
    step, t, tdir = found
    if a.prune:
        for tc, d in times.items():
            if tc > t:
                shutil.rmtree(d)
        cd = Path(a.case, "system", "controlDict")
        text = cd.read_text()
        text = re.sub(r"\bstartFrom\s+\w+\s*;", "startFrom startTime;", text)
        text = re.sub(r"\bstartTime\s+[^;]+;", f"startTime {tdir.name};", text)
        cd.write_text(text)
        if a.dump:
            truncate_dump(a.dump, step)
    print(step, tdir.name)


if __name__ == "__main__":
    main()
