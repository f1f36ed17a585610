"""Benchmark of the pack stage: block resolution r_max/D (balls, bonds, time, volume and
surface error) for a 60 mm library block, and the build of the demo sample (time, memory).

Usage: python benchmarks/bench_pack.py [--demo]   (prints tables; figures go to docs/benchmarks.md)
"""
from __future__ import annotations

import argparse
import json
import resource
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree


def block_resolution_table(rho=None):
    from srmyade.config import load_config
    from srmyade.pack import RadialShape, block_balls, shape_volume, sphere_directions, template_packing
    from srmyade.sh import load_library

    lib = load_library("builtin:vcctl")
    coeffs = lib.coeffs[0]
    D = 0.060
    probe = RadialShape.from_sh(coeffs, 1.0)
    # scale so that the intermediate extent is D (D = sieve size ~ lb)
    u = sphere_directions(2000)
    th, ph = np.arccos(u[:, 2]), np.arctan2(u[:, 1], u[:, 0])
    pts = u * probe.radius(th, ph)[:, None]
    ext = np.sort(np.ptp(pts @ np.linalg.svd(pts - pts.mean(0))[2].T, axis=0))[::-1]
    shape = RadialShape.from_sh(coeffs, D / ext[1])
    b = shape.r_max * 1.02
    lo, hi = -np.full(3, b), np.full(3, b)
    V = shape_volume(shape.contains, lo, hi, n=128)
    surf = u * shape.radius(th, ph)[:, None]
    rho = load_config("paper").block_balls.rmin_over_rmax if rho is None else rho
    template_packing(rho)
    print(f"60 mm block (library entry {lib.names[0]}), V = {V * 1e9:.0f} mm^3, r_min/r_max = {rho}")
    print(f"{'r_max/D':>8} {'balls':>7} {'bonds':>7} {'coord':>6} {'time_s':>7} {'solid_frac':>10} "
          f"{'vol_err_%':>9} {'hausdorff_mm':>12} {'mean_surf_mm':>12}")
    rows = []
    for k in (10, 20, 30):
        t0 = time.perf_counter()
        m = block_balls(shape.contains, lo, hi, r_max=D / k, r_min=rho * D / k, seed=1, volume=V,
                        surface_tol=0.01 * D)
        dt = time.perf_counter() - t0
        # surface error: distance from surface points to the union of balls (one-sided Hausdorff)
        tree = cKDTree(m.pos)
        d, j = tree.query(surf, k=8)
        gap = np.maximum(np.min(d - m.radius[j], axis=1), 0.0)
        sf = m.stats["solid_fraction"]
        row = (k, m.n, len(m.bonds_intact), m.stats["coordination_intact"], dt, sf,
               100 * (sf - 0.65) / 0.65, gap.max() * 1e3, gap.mean() * 1e3)
        rows.append(row)
        print(f"{'1/%d' % k:>8} {row[1]:>7} {row[2]:>7} {row[3]:>6.2f} {row[4]:>7.2f} {row[5]:>10.3f} "
              f"{row[6]:>9.1f} {row[7]:>12.2f} {row[8]:>12.2f}")
    return rows


def _find_key(d, key):
    """First value of ``key`` anywhere in nested dicts (None if absent)."""
    if isinstance(d, dict):
        if key in d:
            return d[key]
        for v in d.values():
            r = _find_key(v, key)
            if r is not None:
                return r
    return None


def demo_build():
    from srmyade.config import load_config
    from srmyade.generate import generate
    from srmyade.pack import build_sample, load_sample
    from srmyade.sh import load_library

    cfg = load_config("demo")
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        gs = generate(cfg, load_library("builtin:vcctl"), f"{tmp}/gen", seed=1)
        t1 = time.perf_counter()
        build_sample(cfg, gs, f"{tmp}/s", seed=1, balance=False)
        t2 = time.perf_counter()
        s = load_sample(f"{tmp}/s")
        info = json.loads(Path(f"{tmp}/s/sample.json").read_text())
        sf = _find_key(info, "block_solid_fraction_mean")
        mem = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        nb = int(np.sum(s["ball_owner"] >= 0))
        print(f"demo: generate {t1 - t0:.1f} s, build (no balancing) {t2 - t1:.1f} s, peak RSS "
              f"{mem:.0f} MB, {len(s['block_size_mm'])} blocks, {nb} block balls, "
              f"{len(s['ball_radius']) - nb} soil balls, {len(s['bonds'])} bonds, mean block "
              f"solid fraction {sf} (r_max/D = {cfg.block_balls.rmax_over_D}, "
              f"r_min/r_max = {cfg.block_balls.rmin_over_rmax})")
        per_block = nb / max(len(s["block_size_mm"]), 1)
    return per_block


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--demo", action="store_true", help="also build the demo sample")
    ap.add_argument("--rho", type=float, default=None,
                    help="r_min/r_max (default: the paper preset's block_balls.rmin_over_rmax)")
    a = ap.parse_args()
    rows = block_resolution_table(a.rho)
    n20 = rows[1][1]
    print(f"paper-scale estimate at r_max = D/20: about {n20} balls per block (scale-free) x 4085 "
          f"blocks ~ {n20 * 4085 / 1e6:.1f} M block balls (upper bound: small blocks are less "
          f"elongated); soil ~ 0.13 M balls; block build ~ {rows[1][4] * 4085 / 2 / 60:.0f} min on 2 cores")
    if a.demo:
        demo_build()
