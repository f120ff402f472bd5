#!/usr/bin/env python3
"""A stored gas history held at one of its times (docs/disperser-scene.md, "Why the particles
leave late": the pulse's gas is quasi-steady after about 2 ms, so a short store held at its last
time stands in for a long one when a candidate geometry is compared).

    inputs/disperser/freeze_store.py SRC DST T_FREEZE T_END

DST (a new directory) gets SRC's `constant` and `system` and its time directories up to T_FREEZE
(symbolic links), then the T_FREEZE directory linked under every later store time up to T_END
(rounded up to SRC's spacing): a case that `foamcase.replay_check` accepts for a replay to T_END
(`scene.py run --set gas_model=replay --set gas_store=DST`).  Nothing is copied.
"""
import argparse
import math
import shutil
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent.parent / "cfd-coupler"))
from tribocoupler.foamcase import replay_check, stored_times  # noqa: E402
from tribocoupler.argtypes import finite  # noqa: E402


def freeze(src, dst, t_freeze, t_end):
    """Writes the held case DST (see the module); returns the name of the held time."""
    src, dst = Path(src).resolve(), Path(dst)
    times = stored_times(src)
    if len(times) < 2:
        raise ValueError(f"freeze_store: fewer than two stored times in {src}")
    dt = times[1][0] - times[0][0]
    by_k = {round(t / dt): name for t, name in times}
    # T_END rounded up to the store's spacing: the held case covers it
    kf, ke = round(t_freeze / dt), math.ceil(t_end / dt * (1 - 1e-9))
    if abs(kf * dt - t_freeze) > 1e-6 * dt:
        raise ValueError(f"freeze_store: T_FREEZE = {t_freeze:g} s is not one of the stored times of {src} "
                         f"(every {dt:g} s; the nearest {kf * dt:g} s)")
    if kf not in by_k or any(k not in by_k for k in range(kf + 1)):
        raise ValueError(f"freeze_store: T_FREEZE = {t_freeze:g} s: {src} does not hold every time to it "
                         f"at its spacing {dt:g} s")
    if ke < kf:
        raise ValueError(f"freeze_store: T_END = {t_end:g} s is before T_FREEZE = {t_freeze:g} s")
    if dst.exists():
        raise ValueError(f"freeze_store: DST {dst} exists")
    dst.mkdir(parents=True)
    for n in ("constant", "system"):
        (dst / n).symlink_to(src / n)
    for k in range(ke + 1):
        name = by_k[k] if k <= kf else by_k.get(k, f"{k * dt:.6g}")
        (dst / name).symlink_to(src / by_k[min(k, kf)])
    why = replay_check(dst, t_end)
    if why:
        shutil.rmtree(dst)      # links only: nothing of SRC goes
        raise ValueError(f"freeze_store: the held case does not replay: {why}")
    return by_k[kf]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("src")
    ap.add_argument("dst")
    ap.add_argument("t_freeze", type=finite)
    ap.add_argument("t_end", type=finite)
    a = ap.parse_args(argv)
    try:
        held = freeze(a.src, a.dst, a.t_freeze, a.t_end)
    except ValueError as e:
        print(e, file=sys.stderr)
        return 2
    print(f"{a.dst}: {a.src} to {held} s, then {held} s held to {a.t_end:g} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
