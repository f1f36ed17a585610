"""Benchmark of ``srmyade ct segment`` on a paper-sized phantom (512 x 512 x 475, 0.6 x 0.45 x 0.45 mm).

The phantom (a 145 mm PVC-like pipe with foam and ~60 blocks of 15-45 mm, some
pressed together, with fractures) is written as a TIFF first; then the CLI runs
in a child process so that its wall time and peak resident memory (ru_maxrss)
are its own. Per-stage times come from ``ct_summary.json``.

With ``--thin`` the phantom is the issue-21 case: 10 pressed pairs of unequal blocks
(D2/D1 = 0.5-0.85), fractures 0.8-3 mm thick, 1-3 per block, half of them parallel pairs
1-4 voxels apart; fracture recall/precision and pair volume errors are printed too.

Usage: python benchmarks/bench_ct.py [--blocks 60] [--shape 475 512 512] [--thin] [--out DIR]
"""
from __future__ import annotations

import argparse
import json
import os
import pickle
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--blocks", type=int, default=60)
    ap.add_argument("--shape", nargs=3, type=int, default=(475, 512, 512))
    ap.add_argument("--seed", type=int, default=2021)
    ap.add_argument("--out", default=None)
    ap.add_argument("--no-roundness", action="store_true", help="skip roundness in blocks.csv")
    ap.add_argument("--thin", action="store_true", help="thin fractures, close pairs, unequal pressed pairs")
    args = ap.parse_args()

    from srmyade.ct import make_phantom, write_scan

    out = Path(args.out or tempfile.mkdtemp(prefix="bench_ct_"))
    out.mkdir(parents=True, exist_ok=True)
    sp = (0.6, 0.45, 0.45)
    t0 = time.perf_counter()
    extra = dict(n_pressed_pairs=max(1, args.blocks // 6), press=0.08, pair_size_ratio=(0.5, 0.85),
                 fracture_min_block_mm=20.0, fractures_per_block=(1, 3), fracture_thickness_mm=(0.8, 3.0),
                 fracture_pair_fraction=0.5, fracture_clearance_mm=2.0,
                 fracture_length_frac=(0.3, 0.55)) if args.thin else \
        dict(n_pressed_pairs=max(1, args.blocks // 10), fracture_min_block_mm=30.0)
    vol, sp, truth = make_phantom(tuple(args.shape), sp, n_blocks=args.blocks, seed=args.seed,
                                  size_range_mm=(15.0, 45.0), max_tries=20000, **extra)
    t_ph = time.perf_counter() - t0
    scan = write_scan(out / "phantom.tif", vol, sp)
    del vol
    cfg = out / "bench.yaml"
    cfg.write_text("ct: {roundness: %s}\n" % ("false" if args.no_roundness else "true"))
    cmd = [sys.executable, "-m", "srmyade", "-q", "ct", "segment", str(scan), "--config", str(cfg),
           "--out", str(out / "ct")]
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, env=dict(os.environ, SRMYADE_NO_PROGRESS="1"))
    wall = time.perf_counter() - t0
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    peak_gb = usage.ru_maxrss / 1024 ** 2  # kB -> GB
    cpu_s = usage.ru_utime + usage.ru_stime   # less sensitive than wall time to other jobs' load
    s = json.loads((out / "ct" / "ct_summary.json").read_text())
    print(f"phantom {args.shape} voxels {sp} mm: {len(truth['blocks'])} blocks, {truth['n_fractures']} fractures "
          f"(generated in {t_ph:.1f} s)")
    print(f"{'stage':<22}{'seconds':>10}")
    for k, v in s["timings_s"].items():
        print(f"{k:<22}{v:>10.2f}")
    print(f"{'end-to-end (CLI)':<22}{wall:>10.2f}")
    print(f"{'CPU time (CLI) s':<22}{cpu_s:>10.2f}")
    print(f"{'peak RSS (GB)':<22}{peak_gb:>10.2f}")
    print(f"load average at the end: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print(f"found {s['n_blocks']} blocks / {len(truth['blocks'])}, {s['n_fractures']} fractures / "
          f"{truth['n_fractures']}; threshold {s['threshold']:.0f}; cores {os.cpu_count()}")
    if args.thin:
        _score(out / "ct", truth)
        with open(out / "truth.pkl", "wb") as fh:   # for re-scoring without a re-run
            pickle.dump(truth, fh)
    return 0


def _score(ct_dir: Path, truth: dict) -> None:
    """Fracture recall/precision (>= 2 voxels thick) and pressed-pair volume errors."""
    import numpy as np

    from srmyade.ct.evaluate import match_blocks, match_fractures, read_rows, score_fractures

    rows, frows = read_rows(ct_dir / "blocks.csv"), read_rows(ct_dir / "fractures.csv")
    tf, fm = match_fractures(frows, truth)
    thick = [m for f, m in zip(tf, fm) if f["thickness_vox"] >= 2.0]
    tp = sum(m >= 0 for m in fm)
    print(f"strict (every member of a pair one fracture): fractures >= 2 voxels: recall "
          f"{sum(m >= 0 for m in thick)}/{len(thick)}; all: recall {tp}/{len(tf)}, precision {tp}/{len(frows)}")
    res = score_fractures(frows, truth, min_gap_vox=2.0)
    thick = [m for f, m in zip(res["truth"], res["match"]) if f["thickness_vox"] >= 2.0]
    hit = sum(m >= 0 for m in res["match"])
    print(f"resolvable (pairs < 2 voxels apart one fracture): >= 2 voxels: recall {sum(m >= 0 for m in thick)}/"
          f"{len(thick)}; all: recall {hit}/{len(res['truth'])}, precision {res['n_true']}/{len(frows)} "
          f"({res['n_resolved_extra']} resolved members of close pairs)")
    misses = [f for f, m in zip(res["truth"], res["match"]) if m < 0]
    for f in misses:
        print(f"  missed: block {f['block']} thickness {f['thickness_vox']:.2f} vox, l_fa {f['lfa_mm']:.1f} mm, "
              f"members {f['members']}, gap {f.get('gap_vox', float('nan')):.2f} vox")
    errs = [float(rows[k]["volume_mm3"]) / b["volume_voxel_mm3"] - 1 for b, k in zip(truth["blocks"],
            match_blocks(rows, truth)) if b["partner"] >= 0 and k >= 0]
    n_pair = sum(b["partner"] >= 0 for b in truth["blocks"])
    e = 100 * np.abs(errs)
    print(f"pressed blocks found {len(errs)}/{n_pair}; |dV/V| mean {e.mean():.1f} %, max {e.max():.1f} %, "
          f"within 3 %: {int((e < 3).sum())}/{n_pair}")


if __name__ == "__main__":
    raise SystemExit(main())
