"""Issue 15: removed ball volume / fracture cuboid volume, per fracture void rule.

Blocks of D = 40, 50, 60, 70, 80 mm (library entries 0-4, ball models at r_max = D/20 of the
paper preset, two seeds each) get the fractures of the paper's laws (Eqs. 7-11, 18; the
``calibrate block`` placement); for each fracture and each rule of
:func:`srmyade.pack.voids.balls_in_voids` the volume of the balls it removes is divided by the
cuboid's volume. The issue's target is a mean of 0.8-1.3.

Usage::

    python benchmarks/bench_void_volume.py [--k 20] [--seeds 1 2]
"""
from __future__ import annotations

import argparse
import time

import numpy as np


def main(argv=None) -> dict:
    from srmyade.calibrate.specimen import build_specimen, library_shape, specimen_fractures
    from srmyade.config import load_config
    from srmyade.pack.voids import VOID_RULES, balls_in_voids

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--k", type=float, default=20.0, help="r_max = D/k")
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2])
    a = ap.parse_args(argv)
    cfg = load_config("paper")
    ratios: dict[str, list[float]] = {r: [] for r in VOID_RULES}
    t0 = time.time()
    for j, size in enumerate((0.04, 0.05, 0.06, 0.07, 0.08)):
        shape, basis, _ = library_shape(size, entry=j)
        for seed in a.seeds:
            frs = specimen_fractures(shape, basis, cfg, seed=100 * j + seed)
            m = build_specimen(shape, basis, size, 1.0 / a.k, cfg, seed=seed).model
            vol = 4.0 / 3.0 * np.pi * m.radius ** 3
            sf = float(vol.sum() / m.volume)
            for c, h, rot in frs:
                for rule in VOID_RULES:
                    hit = balls_in_voids(m.pos, m.radius, [(c, h, rot)], rule, sf)
                    ratios[rule].append(float(vol[hit].sum() / (8.0 * np.prod(h))))
    n = len(ratios["touch"])
    print(f"{n} fractures in 5 blocks x {len(a.seeds)} seeds at r_max = D/{a.k:g} ({time.time() - t0:.0f} s)")
    print("| rule | mean | median | p10 | p90 | fractures removing no ball |")
    print("|---|---|---|---|---|---|")
    for rule, v in ratios.items():
        v = np.asarray(v)
        p10, p90 = np.percentile(v, [10, 90])
        print(f"| {rule} | {v.mean():.3f} | {np.median(v):.3f} | {p10:.3f} | {p90:.3f} | "
              f"{100 * np.mean(v == 0):.0f} % |")
    return ratios


if __name__ == "__main__":
    main()
