"""Benchmark 6: DST wall time vs ball count, extrapolated to the paper scale, and the estimate
that ``srmyade run`` prints before it starts (``srmyade.run.estimate``).

Run: python benchmarks/bench_dst_scaling.py
"""
from __future__ import annotations

import math

import numpy as np
from bench_dst_common import THREADS, run, sample, table, workdir

from srmyade.run.estimate import estimate_run


def main() -> None:
    w = workdir("scaling")
    rows = []
    for dia, h in ((0.05, 0.03), (0.07, 0.045), (0.09, 0.06)):
        s = sample(w, diameter=dia, height=h)
        rd = w / f"run_{dia * 1e3:.0f}"
        r = run(s, rd, dst={"shear_strain": 0.03})
        est = estimate_run(rd, threads=THREADS)
        rows.append({"box_mm": f"{dia * 1e3:.0f}x{h * 1e3:.0f}", "balls": r["n_balls"], "steps": r["steps"],
                     "wall_s": r["wall_s"], "ps_per_s": r["n_balls"] * r["steps"] / r["wall_s"],
                     "estimate_s": est["wall_time_s"], "estimate_ratio": est["wall_time_s"] / r["wall_s"]})
    print(f"threads {THREADS}, soil only, 100 kPa, I = 1e-3, shear 3 % of D")
    print(table(rows, ["box_mm", "balls", "steps", "wall_s", "ps_per_s", "estimate_s", "estimate_ratio"]))
    # extrapolation (stated as such): paper soil DST 78 000 balls r 4.8-5 mm, 560 x 400 mm box, 56 mm
    ps = float(np.median([r["ps_per_s"] for r in rows]))
    n = 78000
    dt = 0.5 * 0.0048 * math.sqrt(1850 / (math.pi / 2 * 10e6))
    v = 1e-3 * 0.4 / (0.0098 * math.sqrt(1850 / 1e5))
    steps = 0.056 / (v * dt) + 20000
    print(f"extrapolated paper soil DST: {n} balls, dt {dt:.3g} s, v {v:.3g} m/s, ~{steps:.3g} steps, "
          f"~{n * steps / ps / 3600:.2f} h at the measured {ps:.3g} particle-steps/s (extrapolation)")
    dt_b = 0.5 * 0.0012 * math.sqrt(2500 / (math.pi / 2 * 110e6))
    steps_b = 0.056 / (v * dt_b) + 20000
    print(f"extrapolated paper S-RM DST (block balls r_min ~1.2 mm): dt {dt_b:.3g} s, ~{steps_b:.3g} steps; "
          f"ball count depends on the sample (~{n * 2} assumed): ~{2 * n * steps_b / ps / 3600:.1f} h (extrapolation)")


if __name__ == "__main__":
    main()
