#!/usr/bin/env python3
"""What the DEM time step costs the charging models: a glass bead hitting a
steel wall at 10 m/s (real Hertz contact, fix tribo/condenser), for several
time steps; the charge of the first impact with `area overlap` (pi R delta_max)
and `area hertz` (Eq. 20 from the impact speed) against the closed form, and
the loop time.

  bench/charging_timestep.py [--out docs]  -> charging-timestep.{csv,png}
"""
import argparse
import re
import sys
import tempfile
import time
from pathlib import Path

import benchutil  # noqa: E402  (paths, driver, CSV, figures of the benches)

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
from harness import rel, run  # noqa: E402
from test_fix_tribo_condenser import GLASS, STEEL, bounce_script, glass_steel_closed_form, sequence  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--out", default=str(ROOT / "docs"))
    a = ap.parse_args()
    k = 1.44e-3
    _, _, S = glass_steel_closed_form(k)
    q_exact = -k * S * (GLASS["phi"] - STEEL["phi"])
    rows = []
    for dt in (2e-8, 1e-8, 5e-9, 2e-9, 1e-9, 5e-10):
        for area in ("overlap", "hertz"):
            script = bounce_script(f"k {k}", impacts=1, area=area, motion="dynamic")
            script = re.sub(r"timestep \S+", f"timestep {dt}", script)
            steps = int(re.search(r"run (\d+)", script).group(1)) * 1e-9 / dt
            script = re.sub(r"run \d+", f"run {int(steps)}", script)
            script = re.sub(r"thermo \d+", f"thermo {max(1, int(steps // 50))}", script)
            with tempfile.TemporaryDirectory() as tmp:
                out = run(script, tmp)
            loop = float(re.search(r"Loop time of (\S+)", out.stdout).group(1))
            q1 = sequence(out.thermo())[1]
            err = rel(q1, q_exact)
            t_c = 2.87 * ((4 / 3 * 3.14159 * 50e-6 ** 3 * 2500) ** 2 / (50e-6 * 5.486e10 ** 2 * 10)) ** 0.2
            rows.append((dt, area, t_c / dt, err, loop))
            print(f"dt {dt:8.1e} s ({t_c / dt:6.1f} steps per collision)  area {area:7s}  "
                  f"first-impact charge error {err:9.2e}  loop {loop:.4f} s", flush=True)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    benchutil.write_csv(out / "charging-timestep.csv", rows,
                        ["dt_s", "area", "steps_per_collision", "rel_error_first_impact", "loop_time_s"])
    plt = benchutil.pyplot()
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for area, m in (("overlap", "o-"), ("hertz", "s-")):
        sel = [r for r in rows if r[1] == area]
        ax.loglog([r[2] for r in sel], [max(r[3], 1e-17) for r in sel], m,
                  label=f"area {area}" + (" (exact: plotted at 1e-17)" if area == "hertz" else ""))
    ax.set_xlabel("DEM steps per collision (the cost of a run is proportional)")
    ax.set_ylabel("relative error of the first-impact charge")
    ax.legend()
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "charging-timestep.png", dpi=120)


if __name__ == "__main__":
    main()
