"""Benchmark of the block resolution policy (``block_balls.resolution_by_size``, issue 18):
balls, bonds and the smallest ball per size class of the demo's blocks, uniform and with the
small blocks coarser, and the wall time of the block ball models.

Usage::

    python benchmarks/bench_resolution_policy.py [--generated DIR] [--jobs N] [--only NAME...]

``--generated`` is a ``srmyade generate`` output of the demo config (``generated.npz``); without
it the demo's blocks are generated into a temporary directory first. Each policy fills every
generated block (placement and soil are the same for all policies and are not timed). The
DEM time step scales with the smallest ball (``r_min``), so a policy only speeds a DST up when
it raises the sample's smallest block ball -- the table prints it per class.
"""
from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

# name -> (base r_max/D, classes); the demo keeps r_min/r_max = 0.6
POLICIES = {
    "demo uniform D/10": (0.1, None),
    "demo, D <= 30 mm at D/5": (0.1, [{"d_max_mm": 30.0, "rmax_over_D": 0.2}]),
    "uniform D/20 (paper)": (0.05, None),
    "D/20, D <= 30 mm at D/10": (0.05, [{"d_max_mm": 30.0, "rmax_over_D": 0.1}]),
}


def _generated(path: str | None):
    from srmyade.config import load_config
    from srmyade.generate import generate, load_generated

    if path:
        return load_generated(path)
    out = Path(tempfile.mkdtemp(prefix="bench_res_")) / "generate"
    generate(load_config("demo"), out)
    return load_generated(out)


def _class_table(blocks, bb) -> list[dict]:
    """Per policy class: blocks, balls, intact bonds, balls per block, the smallest ball."""
    from srmyade.pack.resolution import block_class_index, class_bounds_mm

    cls = block_class_index(blocks.D_mm, bb)
    rows = []
    for i, (lo, hi, res) in enumerate(class_bounds_mm(bb)):
        ks = np.flatnonzero(cls == i)
        ms = [blocks.models[k] for k in ks]
        n = sum(m.n for m in ms)
        label = f"{lo:g}-{hi:g} mm" if np.isfinite(hi) else f"> {lo:g} mm" if lo else "all"
        rows.append({"class": label, "r_max/D": res, "blocks": len(ks), "balls": n,
                     "bonds": sum(len(m.bonds_intact) for m in ms),
                     "balls/block": n / len(ks) if len(ks) else float("nan"),
                     "r_min_mm": min((m.radius.min() for m in ms), default=float("nan")) * 1e3})
    return rows


def run(generated, names, jobs: int) -> None:
    from srmyade.config import load_config
    from srmyade.pack import build_block_models

    for name in names:
        base, classes = POLICIES[name]
        bb = load_config("demo", overrides={"block_balls": {
            "rmax_over_D": base, "resolution_by_size": classes}}).block_balls
        t0 = time.perf_counter()
        blocks = build_block_models(generated, bb, seed=7, jobs=jobs)
        dt = time.perf_counter() - t0
        rows = _class_table(blocks, bb)
        total = sum(r["balls"] for r in rows)
        print(f"\n{name}: {len(blocks.models)} blocks, {total} balls, block models {dt:.1f} s "
              f"(jobs={jobs})")
        print(f"{'class':>14} {'r_max/D':>8} {'blocks':>6} {'balls':>7} {'bonds':>7} "
              f"{'balls/block':>11} {'r_min_mm':>8}")
        for r in rows:
            print(f"{r['class']:>14} {r['r_max/D']:>8.3g} {r['blocks']:>6} {r['balls']:>7} "
                  f"{r['bonds']:>7} {r['balls/block']:>11.1f} {r['r_min_mm']:>8.2f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--generated", help="srmyade generate output of the demo config")
    ap.add_argument("--jobs", type=int, default=1, help="worker processes of the block models")
    ap.add_argument("--only", nargs="+", choices=list(POLICIES), help="policies to run")
    a = ap.parse_args()
    run(_generated(a.generated), a.only or list(POLICIES), a.jobs)


if __name__ == "__main__":
    main()
