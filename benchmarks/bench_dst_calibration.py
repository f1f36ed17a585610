"""Calibration figure (issue 9): soil-only DST at 100-500 kPa -> Mohr-Coulomb c and phi,
against the paper's DEM (21.4 kPa, 29.6 deg) and lab (20.8 kPa, 29.6 deg).

SCALED BOX, stated as such: the paper's 560 x 400 mm box with 78 000 balls takes hours here
(see bench_dst_scaling.py); this runs a 80 x 50 mm box of synthetic FCC-start soil
(r 2.4-2.5 mm, Table 3 soil parameters) sheared 5 % of D. Peak values are the maxima over
the sheared range.
Run: python benchmarks/bench_dst_calibration.py
"""
from __future__ import annotations

import math

import numpy as np
from bench_dst_common import run, sample, table, workdir


def main() -> None:
    w = workdir("calibration")
    s = sample(w, diameter=0.08, height=0.05)
    rows = []
    for sig in (100.0, 200.0, 300.0, 400.0, 500.0):
        r = run(s, w / f"soil_{sig:.0f}", stress=sig, dst={"shear_strain": 0.05, "record_interval_mm": 0.1})
        rows.append({"sigma_kpa": sig, "peak_kpa": r["peak_shear_stress_kpa"],
                     "d_peak_mm": r["shear_disp_at_peak_mm"], "balls": r["n_balls"], "wall_s": r["wall_s"]})
    x = np.array([r["sigma_kpa"] for r in rows])
    y = np.array([r["peak_kpa"] for r in rows])
    slope, c = np.polyfit(x, y, 1)
    phi = math.degrees(math.atan(slope))
    r2 = 1 - np.sum((y - (slope * x + c)) ** 2) / np.sum((y - y.mean()) ** 2)
    print("SCALED box 80 x 50 mm (not the paper's 560 x 400 mm), soil only, Table 3 soil")
    print(table(rows, ["sigma_kpa", "peak_kpa", "d_peak_mm", "balls", "wall_s"]))
    print(f"Mohr-Coulomb: c = {c:.1f} kPa, phi = {phi:.1f} deg (R^2 {r2:.3f}); "
          f"paper DEM 21.4 kPa / 29.6 deg, lab 20.8 kPa / 29.6 deg")


if __name__ == "__main__":
    main()
