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
import tempfile
from pathlib import Path

import numpy as np
from bench_dst_common import metrics, sweep, table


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
    settings = {f: {"density_scaling": f > 1.0, "density_scaling_factor": max(f, 1.0)}
                for f in args.factors}
    where = sweep(args.sample, args.config, settings, args.variants, args.stresses, args.out,
                  jobs=args.jobs, reference=(1.0, args.reference_runs) if args.reference_runs else None)
    rows = []
    for (f, v, s), d in sorted(where.items()):
        m = dict(metrics(d), factor=f, variant=v, stress_kpa=s)
        ref = where.get((1.0, v, s))
        if ref is not None and m["status"] == "ok":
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
