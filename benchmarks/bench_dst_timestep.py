"""Benchmark 4: time step (fraction of the critical P-wave step) vs peak stress and energy balance.

Density scaling is not used (dt from the stiffest ball; ``timestep_safety`` only).
Run: python benchmarks/bench_dst_timestep.py
"""
from __future__ import annotations

from bench_dst_common import run, sample, table, workdir

from srmyade.errors import DivergenceError


def main() -> None:
    w = workdir("timestep")
    s = sample(w)
    rows = []
    for safety in (0.25, 0.5, 0.8, 1.2):
        try:
            r = run(s, w / f"dt_{safety:g}", dst={"timestep_safety": safety})
            e = run(s, w / f"en_{safety:g}", dst={"timestep_safety": safety, "shear_strain": 0.005,
                                               "max_consolidation_steps": int(2500 * 0.5 / safety)},
                    numerics={"energy_check": True, "damping": 0.0})
        except DivergenceError:
            rows.append({"dt_over_crit": safety, "status": "diverged"})
            continue
        rows.append({"dt_over_crit": safety, "dt_s": r["timestep_s"], "peak_kpa": r["peak_shear_stress_kpa"],
                     "steps": r["steps"], "wall_s": r["wall_s"], "status": r["status"],
                     "energy_error_pct": 100 * e["energy_consolidation"]["relative_error"]})
    ref = rows[0]["peak_kpa"]
    for r in rows:
        if "peak_kpa" in r:
            r["peak_vs_finest_pct"] = 100 * (r["peak_kpa"] / ref - 1)
    print("soil sample 60 x 40 mm, 935 balls, 100 kPa, I = 1e-3; energy: undamped consolidation")
    print(table(rows, ["dt_over_crit", "dt_s", "peak_kpa", "peak_vs_finest_pct", "energy_error_pct",
                       "steps", "wall_s", "status"]))


if __name__ == "__main__":
    main()
