#!/usr/bin/env python3
"""What the DEM time step costs the duct scene's contacts: head-on impacts (particle-particle
and particle-wall, the contact lines of inputs/duct/in.duct) at 2-40 m/s, eight phases of the
first overlapping step each; the rebound/impact speed ratio against the closed form
(e = 0.97 and 0.85) and the steps per simulated millisecond (the DEM cost is proportional to
them at a fixed particle count).

  bench/contact_timestep.py [--out docs]  -> contact-timestep.{csv,png}
"""
import argparse
import sys
import tempfile
import time
from pathlib import Path

import benchutil  # noqa: E402  (paths, driver, CSV, figures of the benches)

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
from test_duct_contacts import restitution  # noqa: E402
sys.path.insert(0, str(ROOT / "cfd-coupler"))
from tribocoupler.preflight import BENCH_SPEEDS  # noqa: E402  (the preflight reads this table)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--out", default=str(ROOT / "docs"))
    a = ap.parse_args()
    rows = []
    t0 = time.time()
    with tempfile.TemporaryDirectory() as tmp:
        for dt in (1e-7, 7.5e-8, 5e-8, 3e-8, 2.5e-8, 1e-8):
            for kind, e0 in (("pair", 0.97), ("wall", 0.85)):
                es = [restitution(Path(tmp), kind, v, dt, p / 8)
                      for v in BENCH_SPEEDS for p in range(8)]
                err = max(abs(e / e0 - 1) for e in es)
                rows.append(dict(dt=dt, kind=kind, e_min=min(es), e_max=max(es), max_rel_error=err,
                                 steps_per_ms=1e-3 / dt))
                print(f"dt {dt:8.2e} {kind}: e in [{min(es):.4f}, {max(es):.4f}] (closed form {e0}), "
                      f"max error {100 * err:5.1f} %, {1e-3 / dt:8.0f} steps per ms", flush=True)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    benchutil.write_csv(out / "contact-timestep.csv", rows)
    plt = benchutil.pyplot()
    fig, ax = plt.subplots(figsize=(5.5, 4))
    for kind in ("pair", "wall"):
        r = [x for x in rows if x["kind"] == kind]
        ax.loglog([x["steps_per_ms"] / 1e4 for x in r], [x["max_rel_error"] for x in r], "o-",
                  label=f"particle-{'particle' if kind == 'pair' else 'wall'}")
        for x in r:
            if x["e_max"] > 1:
                ax.annotate("e > 1", (x["steps_per_ms"] / 1e4, x["max_rel_error"]), fontsize=7)
    ax.set_xlabel("DEM cost (steps per simulated ms / 1e4; 1 = the paper's 1e-7 s)")
    ax.set_ylabel("max |e / e_closed - 1| over 2-40 m/s")
    ax.legend()
    ax.set_title("duct contacts: time step against restitution error", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "contact-timestep.png", dpi=120)
    print(f"wrote {out / 'contact-timestep.csv'} and .png in {time.time() - t0:.0f} s")


if __name__ == "__main__":
    main()
