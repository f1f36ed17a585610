"""Benchmark of ``sample.relax_moving`` (all / overlapping) and ``sample.relax_skin``: wall time
and outcome of a build's geometric relaxation, on a real config and generated set, without YADE.

For each mode and skin the assembly before the balancing (:func:`srmyade.pack.assemble.assemble_sample`:
placement, soil fill, Eq. 20, the protocol's relaxation) runs from the same block models and
seed; printed per setting: the relaxation stage's wall time, FIRE steps and balls moved per run,
whether it
converged, its largest overlap, the trapped balls removed and the porosity on ball volumes. The
block models are built once (kept in OUT/block_models.npz).

Usage:
  python benchmarks/bench_relax_moving.py CONFIG --generated GEN --out DIR [--modes all overlapping]
      [--skins 0.3 3.0]
"""
from __future__ import annotations

import argparse
import copy
import json
import time
from pathlib import Path

import numpy as np


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("config")
    ap.add_argument("--generated", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--modes", nargs="+", default=["all", "overlapping"])
    ap.add_argument("--skins", nargs="+", type=float, default=[0.3, 3.0])
    a = ap.parse_args(argv)

    from srmyade.config import load_config
    from srmyade.generate import load_generated
    from srmyade.pack.assemble import assemble_sample
    from srmyade.pack.block_cache import CACHE_NAME
    from srmyade.pack.block_models import build_block_models

    cfg = load_config(a.config)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    gs = load_generated(a.generated)
    ss_blocks, ss_rest = np.random.SeedSequence(cfg.seed).spawn(2)  # as srmyade build does
    t = time.time()
    blocks = build_block_models(gs, cfg.block_balls, seed=ss_blocks, cache=out / CACHE_NAME)
    print(f"block models: {len(blocks.models)} blocks, {time.time() - t:.0f} s")
    rows = []
    for mode in a.modes:
        for skin in a.skins:
            c = copy.deepcopy(cfg)
            c.sample.relax_moving, c.sample.relax_skin = mode, skin
            t = time.time()
            arrays, info = assemble_sample(blocks, c, seed=copy.deepcopy(ss_rest))
            wall = time.time() - t
            st = {s["stage"]: s["wall_s"] for s in info["stages"]}
            rel = info["relaxation"] or {}
            runs = info["relaxation_runs"]
            rows.append({"mode": mode, "skin": skin, "assembly_s": wall,
                         "relaxation_s": st.get(f"threshold_{c.soil.protocol}"),
                         "steps": [r["iterations"] for r in runs],
                         "moved": [r["n_moving"] for r in runs],
                         "n_soil": int((arrays["ball_owner"] < 0).sum()),
                         "converged": rel.get("converged"), "max_overlap": rel.get("max_overlap"),
                         "trapped_removed": info["soil_trapped_removed"],
                         "porosity_balls": info["porosity_after_deletion"]})
            print(json.dumps(rows[-1]), flush=True)
    print("\n| relax_moving | relax_skin | relaxation (s) | FIRE steps per run | balls moved per run | "
          "soil balls | converged | max overlap | trapped removed | porosity (ball volumes) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['mode']} | {r['skin']:g} | {r['relaxation_s']:.1f} | {r['steps']} | {r['moved']} | "
              f"{r['n_soil']} | {r['converged']} | {r['max_overlap']:.4f} | {r['trapped_removed']} | "
              f"{r['porosity_balls']:.4f} |")
    base = rows[0]["relaxation_s"]
    for r in rows[1:]:
        print(f"speed-up {rows[0]['mode']}/{rows[0]['skin']:g} -> {r['mode']}/{r['skin']:g}: "
              f"{base / r['relaxation_s']:.2f}x")
    (out / "bench_relax_moving.json").write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
