"""Benchmark 3: shear velocity (inertial number) vs peak shear stress and wall time, one sample.

The default is the fastest rate whose peak lies within 2 % of the slowest tested rate.
Run: python benchmarks/bench_dst_rate.py   (SRMYADE_BENCH_THREADS=1|2)
"""
from __future__ import annotations

from bench_dst_common import run, sample, table, workdir


def main() -> None:
    w = workdir("rate")
    s = sample(w)
    rows = []
    for inertial in (8e-3, 4e-3, 2e-3, 1e-3, 5e-4):
        r = run(s, w / f"I_{inertial:g}", dst={"inertial_number": inertial})
        rows.append({"I_target": inertial, "v_m_s": r["shear_velocity_m_s"],
                     "I_max": r["inertial_number_max"], "peak_kpa": r["peak_shear_stress_kpa"],
                     "d_peak_mm": r["shear_disp_at_peak_mm"], "shear_steps": r["shear_steps"],
                     "wall_s": r["wall_s"], "median_unbalanced": r["unbalanced_force_median_shear"]})
    ref = rows[-1]["peak_kpa"]
    for r in rows:
        r["peak_vs_slowest_pct"] = 100 * (r["peak_kpa"] / ref - 1)
    ok = [r for r in rows if abs(r["peak_vs_slowest_pct"]) <= 2.0]
    best = max(ok, key=lambda r: r["v_m_s"])
    print(f"soil sample 60 x 40 mm, 935 balls, 100 kPa, shear 2.4 mm, {rows[0]['shear_steps']} steps at the fastest")
    print(table(rows, ["I_target", "v_m_s", "I_max", "peak_kpa", "peak_vs_slowest_pct", "d_peak_mm",
                       "shear_steps", "wall_s", "median_unbalanced"]))
    print(f"fastest rate within 2 % of the slowest: I = {best['I_target']:g} (v = {best['v_m_s']:.4g} m/s)")


if __name__ == "__main__":
    main()
