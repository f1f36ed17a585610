"""Seed scatter of finished DSTs, and where a setting's runs fall in it (issue 18 item 3).

A setting (a resolution policy, a density-scaling factor) is only "within 2 %" of its reference
if the difference is read against the reference's own scatter: the same blocks rebuilt with other
ball-model and soil seeds (``srmyade build ... --seed N``) give other peaks. This script reads
finished run directories in groups and prints, per group and normal stress, the mean, sample
standard deviation and range of the peak shear stress, the vertical displacement at the peak and
the fraction of each block-size class's bonds broken; then, for every group after the first (the
reference), its mean peak's difference from the reference mean in % and in reference standard
deviations, and whether each of its runs lies inside the reference's seed range.

Usage::

    python benchmarks/bench_seed_scatter.py --group "uniform D/20" RUN_DIR... \
        --group "D<=30 mm at D/15" RUN_DIR... [--edges-mm 20 30 45] [--recorded CSV]

``p_welch`` is the two-sided p-value of Welch's t-test of the two groups' means (NaN with
fewer than two runs in either); ``n_pairs, paired_diff_pct, paired_sd_pct, p_paired`` compare the
runs of the seeds both groups have (the seed fixes most of the block placement: at seeds 12-14
of the demo 14-16 of its 17 blocks sit in the same place under D/20 and under the D/15 policy,
so a seed's runs share much of their scatter). ``--recorded`` adds runs whose directories are gone, from a CSV
of their recorded figures (columns ``group, run, stress_kpa, seed`` and any of the metric
columns this script prints, e.g. ``docs/data/policy_seed7_runs.csv``); its rows join the groups
of the same name.

Runs that did not finish (``status`` not ``ok``) are listed and left out of the statistics.
"""
from __future__ import annotations

import argparse
import json
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd
from bench_dst_common import table
from scipy.stats import ttest_ind, ttest_rel

from srmyade.post.cracks_by_size import cracks_by_size


def run_row(run_dir: Path, edges_mm: Sequence[float] | None) -> dict:
    """Peak, displacement at peak, δv at peak and bond fraction broken per class of one run."""
    s = json.loads((run_dir / "summary.json").read_text())
    spec = json.loads((run_dir / "spec.json").read_text())
    row = {"run": str(run_dir), "stress_kpa": float(spec["normal_stress_kpa"]), "status": s["status"],
           "seed": (spec.get("sample_stats") or {}).get("sample_seed")}
    if s["status"] != "ok":
        return row
    ts = pd.read_csv(run_dir / "timeseries.csv")
    at_peak = int(np.argmin(np.abs(ts["shear_disp_mm"].to_numpy() - float(s["shear_disp_at_peak_mm"]))))
    row.update(peak_kpa=float(s["peak_shear_stress_kpa"]), disp_peak_mm=float(s["shear_disp_at_peak_mm"]),
               dv_peak_mm=float(ts["vertical_disp_mm"].iloc[at_peak]),
               dv_end_mm=float(ts["vertical_disp_mm"].iloc[-1]),
               ball_steps=float(s["steps"]) * float(s["n_balls"]))
    for c in cracks_by_size(run_dir, edges_mm=edges_mm):
        row[f"broken_{c['D_min_mm']:g}-{c['D_max_mm']:g}_pct"] = 100.0 * c["fraction_bonds_broken"]
    return row


def stats(values: Sequence[float]) -> dict:
    """Mean, sample standard deviation (NaN for one value), min and max of finite ``values``."""
    v = np.asarray([x for x in values if np.isfinite(x)], float)
    if v.size == 0:
        return {"n": 0, "mean": math.nan, "sd": math.nan, "min": math.nan, "max": math.nan}
    return {"n": int(v.size), "mean": float(v.mean()), "sd": float(v.std(ddof=1)) if v.size > 1 else math.nan,
            "min": float(v.min()), "max": float(v.max())}


def compare(ref: Sequence[float], other: Sequence[float]) -> dict:
    """``other``'s mean against ``ref``'s: difference in %, in reference SDs, and the count of
    ``other`` values inside the reference's range."""
    r, o = stats(ref), stats(other)
    diff = o["mean"] - r["mean"]
    inside = sum(r["min"] <= x <= r["max"] for x in other if np.isfinite(x))
    a = [x for x in ref if np.isfinite(x)]
    b = [x for x in other if np.isfinite(x)]
    p = float(ttest_ind(a, b, equal_var=False).pvalue) if len(a) > 1 and len(b) > 1 else math.nan
    rel = r["mean"] != 0 and np.isfinite(r["mean"])  # a class with no bond broken has mean 0
    return {"diff_pct": 100.0 * diff / r["mean"] if rel else math.nan,
            "diff_sd": diff / r["sd"] if r["sd"] > 0 else math.nan,
            "inside": f"{inside} of {o['n']}", "ref_cv_pct": 100.0 * r["sd"] / r["mean"] if rel else math.nan,
            "p_welch": p}


def paired(ref: dict, other: dict) -> dict:
    """Per-seed differences ``other - ref`` over the seeds both have (the seed fixes most of the
    block placement, so runs of one seed share much of their scatter): their count, mean in % of the
    reference mean of those seeds, standard deviation in %, and the paired t-test's p-value."""
    seeds = [s for s in other if s in ref and np.isfinite(other[s]) and np.isfinite(ref[s])]
    if len(seeds) < 2:
        return {"n_pairs": len(seeds), "paired_diff_pct": math.nan, "paired_sd_pct": math.nan,
                "p_paired": math.nan}
    a = np.array([ref[s] for s in seeds])
    b = np.array([other[s] for s in seeds])
    base = a.mean()
    if base == 0:
        return {"n_pairs": len(seeds), "paired_diff_pct": math.nan, "paired_sd_pct": math.nan,
                "p_paired": float(ttest_rel(b, a).pvalue)}
    d = 100.0 * (b - a) / base
    return {"n_pairs": len(seeds), "paired_diff_pct": float(d.mean()), "paired_sd_pct": float(d.std(ddof=1)),
            "p_paired": float(ttest_rel(b, a).pvalue)}


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--group", nargs="+", action="append", required=True, metavar=("NAME", "RUN_DIR"),
                    help="a group name then its run directories; the first group is the reference")
    ap.add_argument("--edges-mm", type=float, nargs="+", help="block-size class edges (default: gradation)")
    ap.add_argument("--recorded", help="CSV of recorded runs (group, run, stress_kpa, seed, metrics...)")
    a = ap.parse_args(argv)
    groups = {}
    for name, *dirs in a.group:
        groups[name] = [run_row(Path(d), a.edges_mm) for d in dirs]
    if a.recorded:
        for r in pd.read_csv(a.recorded).to_dict("records"):
            if r["group"] not in groups:
                ap.error(f"--recorded {a.recorded}: group {r['group']!r} is not a --group name")
            groups[r["group"]].insert(0, dict({k: v for k, v in r.items() if k != "group"}, status="ok"))
    for name, rows in groups.items():
        if not rows:
            ap.error(f"--group {name}: no run directories (and no --recorded rows)")
    runs = [dict(group=g, **r) for g, rows in groups.items() for r in rows]
    print(table(runs, list(dict.fromkeys(k for r in runs for k in r))))
    bad = [r["run"] for r in runs if r["status"] != "ok"]
    if bad:
        print(f"\nnot finished (left out): {', '.join(bad)}")
    metrics = [k for r in runs for k in r if k in ("peak_kpa", "dv_peak_mm", "dv_end_mm") or k.startswith("broken_")]
    metrics = list(dict.fromkeys(metrics))
    summary, ref_name = [], next(iter(groups))
    for stress in sorted({r["stress_kpa"] for r in runs}):
        by = {g: [r for r in rows if r["stress_kpa"] == stress and r["status"] == "ok"]
              for g, rows in groups.items()}
        for g, rows in by.items():
            for m in metrics:
                line = {"stress_kpa": stress, "group": g, "metric": m,
                        **stats([r.get(m, math.nan) for r in rows])}
                if g != ref_name and by[ref_name]:
                    line.update(compare([r.get(m, math.nan) for r in by[ref_name]],
                                        [r.get(m, math.nan) for r in rows]))
                    line.update(paired({r["seed"]: r.get(m, math.nan) for r in by[ref_name]},
                                       {r["seed"]: r.get(m, math.nan) for r in rows}))
                summary.append(line)
    cols = ["stress_kpa", "group", "metric", "n", "mean", "sd", "min", "max",
            "diff_pct", "diff_sd", "inside", "ref_cv_pct", "p_welch",
            "n_pairs", "paired_diff_pct", "paired_sd_pct", "p_paired"]
    print("\n" + table([{c: s.get(c, "") for c in cols} for s in summary], cols))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
