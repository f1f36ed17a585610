"""Issue 18 item 1: the cost estimate against a timed run on slices of the real paper sample.

Slices (coaxial sub-cylinders, whole blocks: ``srmyade.pack.slice``) of a built paper sample
(``srmyade build docs/configs/paper_build.yaml --out DIR --no-balance``) are each exported as a
DST and stepped ``--steps`` times (``srmyade run dst --time-steps``: the scene built, the run's
engines, none of our control code). The table: balls, bonds, real interactions, scene build
time, measured s per step and particle-steps/s, measured / estimated cost per step, and the
whole paper sample's DST at the measured cost per ball-step (its ball count times its steps).

Run::

    python benchmarks/bench_paper_slice_timing.py PAPER_SAMPLE_DIR \\
        --slices 140x100 200x140 280x200 --steps 500 --variant fractured --threads 2
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from bench_dst_common import table

from srmyade.config import load_config
from srmyade.pack.slice import write_slice
from srmyade.run import run_dst
from srmyade.run.estimate import estimate_run


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("sample_dir")
    ap.add_argument("--slices", nargs="+", default=["140x100", "200x140", "280x200"],
                    help="DxH in mm")
    ap.add_argument("--steps", type=int, default=500)
    ap.add_argument("--variant", default="fractured")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--config", default="docs/configs/paper_build.yaml")
    ap.add_argument("--cut-blocks", action="store_true",
                    help="slices keep the inner part of the blocks they cut (the parent's density)")
    ap.add_argument("--max-soil-overlap", type=float, default=None,
                    help="drop soil with an Eq. 20 overlap degree above this (0: no soil in the "
                         "blocks: an unbalanced paper-protocol sample then stays at rest)")
    ap.add_argument("--out", default=None, help="work directory (default SAMPLE_DIR/slices)")
    a = ap.parse_args()
    base = Path(a.out or Path(a.sample_dir) / "slices")
    cfg = load_config(a.config)
    full = json.loads((Path(a.sample_dir) / "sample.json").read_text())
    n_full = int(full["counts"]["variants"][a.variant]["n_balls"])
    rows = []
    for sl in a.slices:
        d_mm, h_mm = (float(x) for x in sl.split("x"))
        tag = (f"{sl}{'_cut' if a.cut_blocks else ''}"
               f"{'' if a.max_soil_overlap is None else f'_O{a.max_soil_overlap:g}'}")
        sd = base / f"slice_{tag}"
        t0 = time.time()
        if not (sd / "sample.npz").is_file():
            write_slice(a.sample_dir, sd, 1e-3 * d_mm, 1e-3 * h_mm, whole_blocks=not a.cut_blocks,
                        max_soil_overlap=a.max_soil_overlap)
        t_slice = time.time() - t0
        meta = json.loads((sd / "sample.json").read_text())
        rd, summ = run_dst(sd, base / f"timed_{tag}_{a.variant}", variant=a.variant,
                           normal_stress_kpa=100.0, cfg=cfg, threads=a.threads,
                           show_progress=False, time_steps=a.steps)
        t = summ["timing"]
        cmp_ = json.loads((rd / "timing.json").read_text())
        per_ball_step = t["s_per_step"] / summ["n_balls"]
        # the paper sample's own DST: its balls, the estimate's steps for the whole sample
        rows.append({"slice_mm": tag, "porosity_balls": round(meta["porosity_balls"], 3),
                     "balls": summ["n_balls"], "bonds": summ["n_bonds"],
                     "interactions": t["n_interactions"], "slice_s": round(t_slice, 1),
                     "scene_build_s": round(t["scene_build_s"], 1),
                     "s_per_step": t["s_per_step"], "particle_steps_per_s": t["particle_steps_per_s"],
                     "us_per_ball_step": 1e6 * per_ball_step,
                     "measured_over_estimate": cmp_["ratio"],
                     "peak_rss_mb": round(t["peak_rss_mb"]),
                     "full_sample_s_per_step": per_ball_step * n_full})
    print(f"{a.variant}, {a.steps} steps, -j{a.threads}; the whole sample: {n_full} balls")
    print(table(rows, ["slice_mm", "porosity_balls", "balls", "bonds", "interactions", "slice_s", "scene_build_s",
                       "s_per_step", "particle_steps_per_s", "us_per_ball_step",
                       "measured_over_estimate", "peak_rss_mb", "full_sample_s_per_step"]))
    print(f"estimate of the largest slice: {estimate_run(rd, threads=a.threads)}")


if __name__ == "__main__":
    main()
