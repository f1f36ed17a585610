"""Benchmark of ``dst.skip_buried_members``: an ``unbreakable`` DST with and without the clump
members buried inside their block (stand-ins keep each clump's mass, centre and inertia).

For each time-step rule and normal stress the sample's ``unbreakable`` variant is sheared twice,
buried members left out and kept (the config otherwise unchanged), and, first, each is timed over
``--timing-steps`` steps from the start (``srmyade run dst --time-steps``), ``--repeats`` times
alternating between the two (the median is the figure). Printed per run: the
balls YADE gets, the members left out and the stand-ins, the clumps' worst mass / centre / inertia
deviation from the whole blocks, the mean time step, steps, YADE wall time, seconds per step,
peak shear stress, its displacement and the vertical displacement at the end; then per pair the
speed-up and the differences (the round-off divergence of two runs that differ only in the
bodies' count and order).

Usage:
  python benchmarks/bench_clump_buried.py SAMPLE_DIR --out DIR [--config demo]
      [--rules pwave stiffness] [--stresses 100 500] [--threads 1] [--timing-steps 500] [--repeats 4]
      [--no-dst]
"""
from __future__ import annotations

import argparse
import json
import statistics
from pathlib import Path

import pandas as pd
from bench_dst_common import table


def _timing(sample, run_dir, cfg, stress, threads, steps):
    from srmyade.run import run_dst

    t_file = run_dir / "timing.json"  # written by run_dst: measured against estimated cost per step
    if not t_file.is_file():
        run_dst(sample, run_dir, variant="unbreakable", normal_stress_kpa=stress, cfg=cfg, threads=threads,
                show_progress=False, time_steps=steps)
    return json.loads(t_file.read_text())


def _timings(sample, out, cfgs, stress, threads, steps, repeats):
    """Median seconds per step of each config, the timings alternating between them ``repeats``
    times (a changing machine load then hits both alike); ``{tag: (n_balls, median, [all])}``."""
    got = {tag: [] for tag in cfgs}
    for rep in range(repeats):
        for tag, cfg in cfgs.items():
            got[tag].append(_timing(sample, out / f"{tag}_timing{rep}", cfg, stress, threads, steps))
    return {tag: (t[0]["estimate"]["n_balls"], statistics.median(x["measured_s_per_step"] for x in t),
                  [x["measured_s_per_step"] for x in t]) for tag, t in got.items()}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sample")
    ap.add_argument("--out", required=True)
    ap.add_argument("--config", default="demo")
    ap.add_argument("--rules", nargs="+", default=["pwave", "stiffness"])
    ap.add_argument("--stresses", nargs="+", type=float, default=[100.0, 500.0])
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--timing-steps", type=int, default=500)
    ap.add_argument("--repeats", type=int, default=1, help="alternating timings per setting (median)")
    ap.add_argument("--no-dst", action="store_true", help="only the timings")
    a = ap.parse_args(argv)

    from srmyade.config import load_config
    from srmyade.run import run_dst

    out = Path(a.out)
    rows = []
    for rule in a.rules:
        for stress in a.stresses:
            cfgs = {}
            for skip in (True, False):
                over = {"timestep_rule": rule, "skip_buried_members": skip}
                if rule == "stiffness":
                    over["density_scaling"] = False
                cfgs[f"{rule}_{stress:g}_{'skip' if skip else 'all'}"] = load_config(a.config, overrides={"dst": over})
            times = _timings(a.sample, out, cfgs, stress, a.threads, a.timing_steps, a.repeats)
            for (tag, cfg), skip in zip(cfgs.items(), (True, False)):
                n_balls, per_step, every = times[tag]
                row = {"rule": rule, "stress_kpa": stress, "buried": "left out" if skip else "kept",
                       "balls": n_balls, "s_per_step": per_step, "s_per_step_all": every}
                if not a.no_dst:
                    run_dir = out / tag
                    if (run_dir / "summary.json").is_file():  # a re-run reuses finished runs
                        s = json.loads((run_dir / "summary.json").read_text())
                    else:
                        run_dir, s = run_dst(a.sample, run_dir, variant="unbreakable", normal_stress_kpa=stress,
                                             cfg=cfg, threads=a.threads, show_progress=False)
                    ts = pd.read_csv(run_dir / "timeseries.csv")
                    c = s["clumps"]
                    chk = c["check"] or {}
                    row.update(status=s["status"], balls=s["n_balls"], left_out=c["n_buried_members_skipped"],
                               stand_ins=c["n_ghost_bodies"], mass_rel=chk.get("mass_rel"),
                               inertia_rel=chk.get("inertia_rel"), dt_mean_s=s["timestep_mean_s"],
                               steps=s["steps"], wall_s=s["wall_time_s"], peak_kpa=s["peak_shear_stress_kpa"],
                               disp_at_peak_mm=s["shear_disp_at_peak_mm"],
                               dv_end_mm=float(ts.vertical_disp_mm.iloc[-1]))
                rows.append(row)
                print(json.dumps(row), flush=True)
    print("\n" + table(rows, list(dict.fromkeys(k for r in rows for k in r))))
    pairs = []
    for (rule, st), g in pd.DataFrame(rows).groupby(["rule", "stress_kpa"], sort=False):
        cut, whole = g.iloc[0], g.iloc[1]
        p = {"rule": rule, "stress_kpa": float(st), "balls_ratio": float(cut.balls / whole.balls),
             "step_speed_up": float(whole.s_per_step / cut.s_per_step)}
        if not a.no_dst:
            p.update(wall_speed_up=float(whole.wall_s / cut.wall_s),
                     peak_diff_pct=float(100 * (cut.peak_kpa / whole.peak_kpa - 1)),
                     dv_end_diff_mm=float(cut.dv_end_mm - whole.dv_end_mm), steps_cut=int(cut.steps),
                     steps_whole=int(whole.steps))
        pairs.append(p)
    print("\n" + table(pairs, list(pairs[0])))
    (out / "bench_clump_buried.json").write_text(json.dumps({"runs": rows, "pairs": pairs}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
