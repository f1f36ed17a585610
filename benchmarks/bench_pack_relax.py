"""Benchmark of the geometric overlap relaxation (srmyade.pack.relax.relax_soil): time, steps,
overlaps before/after and peak memory against the number of balls, up to ~1e5 soil balls.

Scene per size: a cylinder (H = 0.9 D) filled with the soil template (r 3.8-4.0 mm), 40 spherical
"blocks" per 0.01 m^3 built as simple-cubic lattices of 2.4 mm balls (diameter 30 mm, fixed),
placed at random without overlap; soil balls with Eq. 20 overlap degree O_i > 50 % deleted, the
rest relaxed to <= 2 % of the smaller radius.

Usage: python benchmarks/bench_pack_relax.py [--max-soil 100000]
"""
from __future__ import annotations

import argparse
import resource
import time

import numpy as np


def _lattice_block(d, r):
    g = np.arange(-d / 2 + r, d / 2 - r + 1e-12, 2 * r * 0.999)
    p = np.array(np.meshgrid(g, g, g, indexing="ij")).reshape(3, -1).T
    return p[np.linalg.norm(p, axis=1) + r <= d / 2]


def scene(n_soil_target, seed=0):
    from srmyade.pack import overlap_degree, soil_fill

    rng = np.random.default_rng(seed)
    v_ball = 4 / 3 * np.pi * 0.0039 ** 3
    V = n_soil_target * v_ball / 0.45  # soil solid fraction ~0.45 of the box after deletion
    D = (4 * V / (np.pi * 0.9)) ** (1 / 3)
    H = 0.9 * D
    n_blocks = max(1, int(40 * V / 0.01))
    d_blk, r_blk = 0.030, 0.0024
    tpl = _lattice_block(d_blk, r_blk)
    centres = []
    for _ in range(50 * n_blocks):
        if len(centres) == n_blocks:
            break
        c = np.array([*(rng.uniform(-1, 1, 2) * (D / 2 - d_blk / 2)), rng.uniform(d_blk / 2, H - d_blk / 2)])
        if np.hypot(c[0], c[1]) + d_blk / 2 > D / 2:
            continue
        if centres and np.min(np.linalg.norm(np.array(centres) - c, axis=1)) < d_blk:
            continue
        centres.append(c)
    bpos = np.vstack([tpl + c for c in centres])
    brad = np.full(len(bpos), r_blk)
    bown = np.repeat(np.arange(len(centres)), len(tpl))
    spos, srad = soil_fill(D, H, 0.0038, 0.0040, seed=seed)
    O = overlap_degree(spos, srad, bpos, brad)
    keep = O <= 0.5
    return D, H, spos[keep], srad[keep], bpos, brad, bown, np.array(centres)


def main(max_soil):
    from srmyade.pack.relax import overlap_stats, relax_soil

    print(f"{'soil':>7} {'block':>7} {'box_D_mm':>8} {'steps':>6} {'time_s':>7} {'us/ball/step':>12} "
          f"{'max_ov_before':>13} {'max_ov_after':>12} {'status':>9} {'peak_RSS_MB':>11}")
    for n in (3000, 10000, 30000, 100000):
        if n > max_soil:
            break
        D, H, sp, sr, bp, br, bo, cen = scene(n)
        pos = np.vstack([bp, sp])
        rad = np.concatenate([br, sr])
        own = np.concatenate([bo, np.full(len(sr), -1)])
        before = overlap_stats(pos, rad, own, diameter=D, height=H)
        t0 = time.perf_counter()
        res = relax_soil(sp, sr, bp, br, diameter=D, height=H, block_owner=bo, block_centres=cen,
                         tol=0.02, seed=1)
        dt = time.perf_counter() - t0
        pos[len(br):] = res.pos
        after = overlap_stats(pos, rad, own, diameter=D, height=H)
        worst_b = max(before[k]["max"] for k in ("soil_soil", "soil_block", "soil_wall"))
        worst_a = max(after[k]["max"] for k in ("soil_soil", "soil_block", "soil_wall"))
        mem = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        print(f"{len(sr):>7} {len(br):>7} {D * 1e3:>8.0f} {res.iterations:>6} {dt:>7.1f} "
              f"{1e6 * dt / max(res.iterations, 1) / len(sr):>12.2f} {worst_b:>13.3f} "
              f"{worst_a:>12.4f} {res.reason:>9} {mem:>11.0f}", flush=True)


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--max-soil", type=int, default=100000)
    main(ap.parse_args().max_soil)
