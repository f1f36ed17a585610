"""Benchmark of ``srmyade generate``: wall time, counts against Table 2, and what each skip saves.

Usage::

    python benchmarks/bench_generate.py                 # paper preset, builtin:vcctl, 2 jobs
    python benchmarks/bench_generate.py --preset demo --jobs 1
    python benchmarks/bench_generate.py --skips-only    # only the skip study (small class)

Prints (1) the run of the preset: per class generated count / Table 2 count, volume / target,
acceptance rate, fracture total against the paper's 2335, wall time per stage; (2) the skip
study on one small class: per-candidate cost of the grid pre-check vs the full SH/mesh
description, roundness on/off, and the fracture work skipped for blocks out of the range.
"""
from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np


def _run_preset(preset: str, jobs: int, out: Path, library: str) -> dict:
    from srmyade.config import load_config
    from srmyade.generate import generate
    from srmyade.sh import load_library

    cfg = load_config(preset)
    lib = load_library(library)
    t0 = time.perf_counter()
    gs = generate(cfg, lib, out, jobs=jobs)
    wall = time.perf_counter() - t0
    s = json.loads((out / "generation_summary.json").read_text())
    print(f"\n== generate {preset} (library {library}, {len(lib)} entries, jobs={jobs}) ==")
    print(f"{'class (mm)':>12} {'count':>7} {'Table 2':>8} {'ratio':>6} {'b':>7} {'V/target':>9} "
          f"{'accept %':>9} {'candidates':>10}")
    for c in s["classes"]:
        a = c["acceptance"]
        ratio = f"{c['count_ratio_to_paper']:.3f}" if c["count_ratio_to_paper"] else "-"
        print(f"{c['d_min_mm']:>5g}-{c['d_max_mm']:<6g} {c['generated_count']:>7d} "
              f"{c['paper_count'] or '-':>8} {ratio:>6} {c['b']:>7.2f} "
              f"{c['generated_volume_mm3'] / c['target_volume_mm3']:>9.4f} "
              f"{100 * (a['acceptance_rate'] or 0):>9.1f} {a['candidates']:>10d}")
    f = s["fractures"]
    print(f"blocks {gs.n_blocks} (paper {cfg.paper.n_blocks}); fractures {gs.n_fractures} "
          f"(paper {cfg.paper.n_fractures}) in {f['blocks_in_range']} blocks; "
          f"mean position tries {f['mean_position_tries']:.2f}, placement redraws "
          f"{f['redrawn_for_placement']}")
    t = s["timing_s"]
    print("wall time (s): " + ", ".join(f"{k} {v:.1f}" for k, v in t.items()) + f"; call {wall:.1f}")
    a = s["acceptance"]
    print(f"worker CPU (s): precheck {a['time_precheck_s']:.1f}, describe {a['time_describe_s']:.1f}, "
          f"roundness+r_ins {a['time_roundness_s']:.1f}; roundness evaluations "
          f"{a['roundness_evaluations']} (descriptors then skipped for the "
          f"{a['final_reject_roundness']} rejected by Eq. 6)")
    return s


def _skip_study(library: str) -> None:
    from srmyade.config import load_config
    from srmyade.generate import generate_set
    from srmyade.sh import load_library

    lib = load_library(library)
    print("\n== skip study: one class 10-20 mm, 0.05 % of the paper box, jobs=1 ==")
    rows = []
    for label, use_r, pre in (("pre-check + roundness", True, True),
                              ("no pre-check + roundness", True, False),
                              ("pre-check, no roundness", False, True)):
        cfg = load_config("paper")
        cfg.generation.gradation = [cfg.generation.gradation[0]]
        cfg.generation.gradation[0].vbp_pct = 0.05
        cfg.generation.gradation[0].count = None
        cfg.bounds.use_roundness = use_r
        t0 = time.perf_counter()
        gs, _, s = generate_set(cfg, lib, jobs=1, precheck=pre)
        wall = time.perf_counter() - t0
        a = s["acceptance"]
        rows.append((label, gs.n_blocks, a["candidates"], a["precheck_rejected"], a["final_rejected"],
                     a["time_precheck_s"], a["time_describe_s"], a["time_roundness_s"],
                     s["timing_s"]["blocks"], wall))
    print(f"{'variant':<26} {'blocks':>6} {'cand.':>6} {'pre-rej':>7} {'fin-rej':>7} {'t_pre':>6} "
          f"{'t_desc':>6} {'t_R':>6} {'blocks s':>8} {'total s':>8}")
    for r in rows:
        print(f"{r[0]:<26} {r[1]:>6d} {r[2]:>6d} {r[3]:>7d} {r[4]:>7d} {r[5]:>6.2f} {r[6]:>6.2f} "
              f"{r[7]:>6.2f} {r[8]:>8.2f} {r[9]:>8.2f}")
    pre, nopre = rows[0], rows[1]
    per_pre = pre[5] / max(pre[2], 1)
    per_desc = nopre[6] / max(nopre[2], 1)
    per_r = pre[7] / max(rows[0][2] - rows[0][3], 1)
    print(f"per candidate: grid pre-check {1000 * per_pre:.1f} ms; SH scaling + mesh + descriptors "
          f"{1000 * per_desc:.1f} ms; roundness + inscribed sphere {1000 * per_r:.1f} ms")

    cfg = load_config("paper")
    cfg.generation.gradation = [cfg.generation.gradation[1]]
    cfg.generation.gradation[0].vbp_pct = 0.2
    cfg.generation.gradation[0].count = None
    cfg.bounds.use_roundness = False
    for rng_mm in ([40.0, 80.0], [10.0, 80.0]):
        cfg.fractures.block_size_range_mm = rng_mm
        gs, _, s = generate_set(cfg, lib, jobs=1)
        print(f"class 20-40 mm, fracture range {rng_mm}: {gs.n_blocks} blocks, "
              f"{s['fractures']['blocks_in_range']} get fracture work, {gs.n_fractures} fractures, "
              f"fracture stage {s['timing_s']['fractures']:.2f} s")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--preset", default="paper")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--library", default="builtin:vcctl")
    ap.add_argument("--out", default=None, help="output directory (default: a temporary one)")
    ap.add_argument("--skips-only", action="store_true")
    ap.add_argument("--no-skips", action="store_true")
    args = ap.parse_args()
    if not args.skips_only:
        if args.out:
            _run_preset(args.preset, args.jobs, Path(args.out), args.library)
        else:
            with tempfile.TemporaryDirectory() as d:
                _run_preset(args.preset, args.jobs, Path(d), args.library)
    if not args.no_skips:
        _skip_study(args.library)


if __name__ == "__main__":
    np.set_printoptions(precision=4)
    main()
