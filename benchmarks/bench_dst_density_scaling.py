"""Benchmark 7: YADE density scaling (issue 18, item 2; the demo's speed setting, issue 20).

``dst.density_scaling`` adds ``GlobalStiffnessTimeStepper(densityScaling=True, targetDt=f x dt)``
to the DST: balls whose own stiffness-based time step is below the target get a larger inertia
(their weight is unchanged), the rest are untouched. This measures, on a real sample, peak τ,
the displacement at the peak, dilation and crack counts against the unscaled run (f = 1), and
the wall time, for several factors f.

Run::

    python benchmarks/bench_dst_density_scaling.py SAMPLE_DIR [--config demo] [--factors 1 2 4 8]
        [--variants fractured unbreakable] [--stresses 100 500] [--jobs 2] [--out DIR]
        [--reference-runs DIR]

``--reference-runs`` reuses finished unscaled run directories named ``<variant>_<stress>kpa``
(e.g. ``demo-out/runs`` of a demo on the same sample) instead of running f = 1 again.
"""
from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd
from bench_dst_common import table

from srmyade.config import load_config
from srmyade.pipeline import run_dst_batch, run_key
from srmyade.run.export import export_dst


def metrics(run_dir: Path) -> dict:
    """Peak, displacement at peak, dilation, cracks, steps and wall time of a finished run."""
    s = json.loads((run_dir / "summary.json").read_text())
    ts = pd.read_csv(run_dir / "timeseries.csv") if (run_dir / "timeseries.csv").is_file() else None
    if s["status"] != "ok" or ts is None or ts.empty:
        return {"status": s["status"], "steps": s["steps"], "wall_s": s["wall_time_s"],
                "dt_s": s["timestep_s"], "peak_kpa": float("nan")}
    dv = ts["vertical_disp_mm"].to_numpy()
    return {"peak_kpa": s["peak_shear_stress_kpa"], "disp_peak_mm": s["shear_disp_at_peak_mm"],
            "peak_at_end": s.get("peak_at_end"), "contraction_mm": float(max(0.0, dv[0] - dv.min())),
            "dv_end_mm": float(dv[-1]), "cracks": s["cracks_tensile"] + s["cracks_shear"],
            "steps": s["steps"], "dt_s": s["timestep_s"], "wall_s": s["wall_time_s"],
            "status": s["status"]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sample", type=Path)
    ap.add_argument("--config", default="demo")
    ap.add_argument("--factors", type=float, nargs="+", default=[1.0, 2.0, 4.0, 8.0])
    ap.add_argument("--variants", nargs="+", default=["fractured", "unbreakable"])
    ap.add_argument("--stresses", type=float, nargs="+", default=[100.0, 500.0])
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", type=Path, default=Path(tempfile.gettempdir()) / "srmyade_bench" / "density")
    ap.add_argument("--reference-runs", type=Path, default=None)
    args = ap.parse_args()
    todo, where = [], {}
    for f in args.factors:
        for v in args.variants:
            for s in args.stresses:
                ref = args.reference_runs / run_key(v, s) if args.reference_runs else None
                if f == 1.0 and ref is not None and (ref / "summary.json").is_file():
                    where[(f, v, s)] = ref
                    continue
                cfg = load_config(args.config, overrides={"dst": {"density_scaling": f > 1.0,
                                                                  "density_scaling_factor": max(f, 1.0),
                                                                  "threads": 1}})
                d = args.out / f"f{f:g}" / run_key(v, s)
                if not (d / "summary.json").is_file():
                    export_dst(args.sample, d, variant=v, normal_stress_kpa=s, cfg=cfg, threads=1)
                    todo.append(d)
                where[(f, v, s)] = d
    if todo:
        bad = {k: r for k, r in run_dst_batch(todo, jobs=args.jobs, threads=1).items()
               if r.get("status") != "ok"}
        for k, r in bad.items():
            print(f"{k}: {r.get('status')} {r.get('error', '')[:200]}")
    rows = []
    for (f, v, s), d in sorted(where.items()):
        if not (d / "summary.json").is_file():
            continue
        m = dict(metrics(d), factor=f, variant=v, stress_kpa=s)
        ref = where.get((1.0, v, s))
        if ref is not None and (ref / "summary.json").is_file() and m["status"] == "ok":
            r = metrics(ref)
            m["peak_err_pct"] = 100 * (m["peak_kpa"] / r["peak_kpa"] - 1)
            m["dv_end_diff_mm"] = m["dv_end_mm"] - r["dv_end_mm"]
            m["cracks_ref"] = r["cracks"]
            m["speed_up"] = r["wall_s"] / m["wall_s"] if m["wall_s"] else np.nan
            m["step_ratio"] = r["steps"] / m["steps"]
        rows.append(m)
    print(f"density scaling on {args.sample} ({args.config} preset), 1 thread per run, {args.jobs} at a time")
    print(table(rows, ["variant", "stress_kpa", "factor", "dt_s", "steps", "step_ratio", "wall_s",
                       "speed_up", "peak_kpa", "peak_err_pct", "disp_peak_mm", "peak_at_end",
                       "contraction_mm", "dv_end_mm", "dv_end_diff_mm", "cracks", "cracks_ref", "status"]))


if __name__ == "__main__":
    main()
