"""Benchmark of ``dst.timestep_rule`` (pwave / stiffness): run time against peak error per variant.

Each variant and normal stress of a built sample is sheared under three time-step settings (the
config otherwise unchanged): ``pwave`` unscaled (the reference), ``pwave`` with density scaling
at ``--ds-factor`` x the unscaled step, and ``stiffness`` unscaled. Printed per run: the mean
time step, steps, YADE wall time, peak shear stress, its displacement, the vertical
displacement at the end and the cracks; then per setting against the reference: the time-step
ratio, the speed-up and the peak, dilation and crack differences; and the Mohr-Coulomb c and phi
of each variant and setting over the stresses.

Usage:
  python benchmarks/bench_dst_timestep_rule.py SAMPLE_DIR --out DIR [--config demo]
      [--variants unbreakable intact fractured] [--stresses 100 300 500] [--threads 1] [--ds-factor 2]
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pandas as pd
from bench_dst_common import table


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sample")
    ap.add_argument("--out", required=True)
    ap.add_argument("--config", default="demo")
    ap.add_argument("--variants", nargs="+", default=["unbreakable", "intact", "fractured"])
    ap.add_argument("--stresses", nargs="+", type=float, default=[100.0, 300.0, 500.0])
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--ds-factor", type=float, default=2.0)
    a = ap.parse_args(argv)

    from srmyade.config import load_config
    from srmyade.run import run_dst

    out = Path(a.out)
    settings = {"pwave": {"timestep_rule": "pwave", "density_scaling": False},
                f"pwave_ds{a.ds_factor:g}": {"timestep_rule": "pwave", "density_scaling": True,
                                             "density_scaling_factor": a.ds_factor},
                "stiffness": {"timestep_rule": "stiffness", "density_scaling": False}}
    rows = []
    for variant in a.variants:
        for stress in a.stresses:
            for name, dst in settings.items():
                cfg = load_config(a.config, overrides={"dst": dst})
                run_dir = out / f"{variant}_{stress:g}_{name}"
                if (run_dir / "summary.json").is_file():  # a re-run reuses finished runs
                    s = json.loads((run_dir / "summary.json").read_text())
                else:
                    run_dir, s = run_dst(a.sample, run_dir, variant=variant, normal_stress_kpa=stress,
                                         cfg=cfg, threads=a.threads, show_progress=False)
                ts = pd.read_csv(run_dir / "timeseries.csv")
                rows.append({"variant": variant, "stress_kpa": stress, "setting": name,
                             "status": s["status"], "dt_mean_s": s["timestep_mean_s"],
                             "steps": s["steps"], "wall_s": s["wall_time_s"],
                             "peak_kpa": s["peak_shear_stress_kpa"],
                             "disp_at_peak_mm": s["shear_disp_at_peak_mm"],
                             "dv_end_mm": float(ts.vertical_disp_mm.iloc[-1]),
                             "cracks": s["cracks_tensile"] + s["cracks_shear"]})
                print(json.dumps(rows[-1]), flush=True)
    print("\n" + table(rows, list(rows[0])))
    pairs = []
    for (v, st), g in pd.DataFrame(rows).groupby(["variant", "stress_kpa"], sort=False):
        p = g.iloc[0]
        for _, q in g.iloc[1:].iterrows():
            pairs.append({"variant": v, "stress_kpa": float(st), "setting": q.setting,
                          "dt_ratio": float(q.dt_mean_s / p.dt_mean_s),
                          "speed_up": float(p.wall_s / q.wall_s),
                          "peak_error_pct": float(100 * (q.peak_kpa / p.peak_kpa - 1)),
                          "dv_end_diff_mm": float(q.dv_end_mm - p.dv_end_mm),
                          "cracks_ref": int(p.cracks), "cracks": int(q.cracks)})
    print("\n" + table(pairs, list(pairs[0])))
    fits = []  # Mohr-Coulomb over the stresses, per variant and setting (least squares)
    for (v, name), g in pd.DataFrame(rows).groupby(["variant", "setting"], sort=False):
        if len(g) >= 2:
            slope, c = np.polyfit(g.stress_kpa, g.peak_kpa, 1)
            fits.append({"variant": v, "setting": name, "c_kpa": float(c),
                         "phi_deg": float(np.degrees(np.arctan(slope))),
                         "wall_s_total": float(g.wall_s.sum()), "steps_total": int(g.steps.sum())})
    if fits:
        print("\n" + table(fits, list(fits[0])))
    (out / "bench_dst_timestep_rule.json").write_text(json.dumps({"runs": rows, "pairs": pairs, "fits": fits},
                                                                 indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
