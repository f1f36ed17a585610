"""Issue 15 item 3: does the block strength calibrated at r_max = D/20 hold at D/25 and D/30?

The calibration block (``calibrate_block`` of the paper preset) is crushed at one bond strength
(default: the shipped calibration's) at several resolutions and seeds; printed: balls, bonds,
peak force, UCS equivalent, and the change of the mean against the finest resolution.

Usage::

    python benchmarks/bench_calibration_resolution.py [--k 20 25 30] [--seeds 1] [--strength-mpa S]
        [--threads 1] [--out DIR]
"""
from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np


def main(argv=None) -> list[dict]:
    from srmyade.calibrate import point_load
    from srmyade.calibrate.block import run_block_test, with_bond_strength
    from srmyade.calibrate.specimen import (
        build_specimen,
        library_shape,
        min_width,
        upright_positions,
        write_specimen_sample,
    )
    from srmyade.config import load_config

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--k", type=float, nargs="+", default=[20.0, 25.0, 30.0], help="r_max = D/k")
    ap.add_argument("--seeds", type=int, nargs="+", default=[1])
    ap.add_argument("--strength-mpa", type=float, default=None)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--out", default=None)
    a = ap.parse_args(argv)
    base = load_config("paper")
    if a.strength_mpa is None:
        a.strength_mpa = load_config({"materials": {"profile": "calibrated"}}).materials.block.bond_tensile_mpa
    cfg = with_bond_strength(base, a.strength_mpa)
    cb = cfg.calibrate_block
    out = Path(a.out) if a.out else Path(tempfile.mkdtemp(prefix="bench_cal_res_"))
    size = cb.size_mm * 1e-3
    shape, basis, name = library_shape(size, library=cb.library, entry=cb.entry)
    print(f"{cb.size_mm:g} mm block ({name}), bond strength {a.strength_mpa:.4g} MPa, runs in {out}",
          flush=True)
    rows = []
    for k in a.k:
        for seed in a.seeds:
            sp = build_specimen(shape, basis, size, 1.0 / k, cfg, seed=seed)
            sd = write_specimen_sample(out / f"D{k:g}_seed{seed}" / "sample", sp)
            pos = upright_positions(sp)
            w = 1e3 * min_width(pos[:, :2], sp.model.radius)
            h = 1e3 * float((pos[:, 2] + sp.model.radius).max())
            s = run_block_test(sd, out / f"D{k:g}_seed{seed}" / "run", cfg, variant="intact",
                               rate_m_s=cb.rate_m_s, max_strain=cb.max_strain, threads=a.threads)
            u = point_load.point_load_ucs(s["peak_force_kn"], w, h, cb.point_load_k)["ucs_eq_mpa"]
            rows.append({"k": k, "seed": seed, "balls": sp.model.n, "bonds": len(sp.model.bonds_intact),
                         "peak_kn": s["peak_force_kn"], "ucs_eq_mpa": u, "steps": s["steps"],
                         "wall_s": s["wall_s"]})
            print(f"  D/{k:g} seed {seed}: {sp.model.n} balls, peak {s['peak_force_kn']:.3f} kN, "
                  f"UCS_eq {u:.2f} MPa, {s['wall_s']:.0f} s", flush=True)
    finest = max(a.k)
    ref = np.mean([r["ucs_eq_mpa"] for r in rows if r["k"] == finest])
    print("\n| r_max/D | seeds | balls | mean peak kN | mean UCS_eq MPa | vs D/%g | wall s |" % finest)
    print("|---|---|---|---|---|---|---|")
    for k in a.k:
        rs = [r for r in rows if r["k"] == k]
        m = np.mean([r["ucs_eq_mpa"] for r in rs])
        print(f"| 1/{k:g} | {len(rs)} | {int(np.mean([r['balls'] for r in rs]))} | "
              f"{np.mean([r['peak_kn'] for r in rs]):.3f} | {m:.2f} | {100 * (m / ref - 1):+.1f} % | "
              f"{sum(r['wall_s'] for r in rs):.0f} |")
    return rows


if __name__ == "__main__":
    t0 = time.time()
    main()
    print(f"total {time.time() - t0:.0f} s")
