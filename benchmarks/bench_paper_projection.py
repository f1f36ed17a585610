"""Projection of the paper-scale S-RM DST (issue 18 item 5): balls, steps and wall time under
block resolution policies, density scaling and shear rates, on 2 cores and over MPI ranks.

The model is :mod:`srmyade.run.projection`. Balls per block of each gradation class are measured
by filling ``--per-class`` random generated blocks of that class at the policy's resolution (the
``fractured`` variant); the class's block count is Table 2's (``paper`` preset gradation counts:
3100 / 702 / 198 / 85); the soil is the built paper sample's 73 432 balls. The smallest ball is
``rmin_over_rmax x r_max`` of the class's smallest block (its ``d_min_mm``); the cost per
ball-step is the one measured on the paper sample at -j2 (1.10 us); MPI: the model of
``benchmarks/bench_dst_mpi.py`` with the S-RM sample's own ball density in the slab faces.

Run::

    python benchmarks/bench_paper_projection.py --generated DIR [--per-class 30] [--jobs 2]
        [--inertial-numbers 1e-3 4e-3] [--factors 1 2] [--workers 16 64 128 256]
        [--soil-protocols compacted loose] [--normal-stress-kpa 100] [--policies NAME ...]

``--soil-protocols`` sets the consolidation time (``compacted``: the paper preset's protocol,
measured on the 280 x 200 mm compacted sample; ``loose``: the 0.6 s/m of a loose or unknown one).

``--generated`` is a ``srmyade generate`` output of a config with the paper's gradation
(e.g. ``docs/configs/box280_paper.yaml``: the same classes and size law in 1/8 of the volume).
"""
from __future__ import annotations

import argparse
import itertools
import time

import numpy as np
from bench_dst_common import table

from srmyade.config import load_config
from srmyade.generate import load_generated
from srmyade.pack.resolution import block_rmax_over_D
from srmyade.run.estimate import THROUGHPUT
from srmyade.run.projection import PAPER_SOIL_BALLS, S_PER_BALL_STEP_J2, class_ball_counts, project_dst

# one rank = one core at -j1: the -j2 measurement scaled by the -j1 / -j2 throughputs
PER_RANK_S = S_PER_BALL_STEP_J2 * THROUGHPUT[2] / THROUGHPUT[1]

# name -> resolution_by_size (the base is the paper's D/20 at r_min/r_max 0.4)
POLICIES = {
    "uniform D/20 (paper)": None,
    "D <= 20 mm at D/10": [{"d_max_mm": 20.0, "rmax_over_D": 0.1}],
    "D <= 40 mm at D/10": [{"d_max_mm": 40.0, "rmax_over_D": 0.1}],
    # D/15 is the coarsest resolution with a block calibration (presets/calibrated_block_d15.yaml)
    "D <= 20 mm at D/15": [{"d_max_mm": 20.0, "rmax_over_D": 1.0 / 15}],
    "D <= 40 mm at D/15": [{"d_max_mm": 40.0, "rmax_over_D": 1.0 / 15}],
}


def _human(s: float) -> str:
    return f"{s / 3600:.1f} h" if s < 48 * 3600 else f"{s / 86400:.1f} d"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--generated", required=True)
    ap.add_argument("--per-class", type=int, default=30)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--inertial-numbers", type=float, nargs="+", default=[1e-3, 4e-3])
    ap.add_argument("--factors", type=float, nargs="+", default=[1.0, 2.0])
    ap.add_argument("--workers", type=int, nargs="+", default=[16, 64, 128, 256])
    ap.add_argument("--soil-protocols", nargs="+", choices=["compacted", "loose"], default=["compacted"])
    ap.add_argument("--normal-stress-kpa", type=float, default=100.0)
    ap.add_argument("--policies", nargs="+", choices=list(POLICIES), default=list(POLICIES),
                    help="policies to project (default: all)")
    a = ap.parse_args()
    if not a.normal_stress_kpa > 0:
        ap.error(f"--normal-stress-kpa must be > 0, got {a.normal_stress_kpa}")
    gs = load_generated(a.generated)
    paper = load_config("paper")
    counts = [int(g.count) for g in paper.generation.gradation]
    d_min = np.array([g.d_min_mm for g in paper.generation.gradation])
    policy_rows, proj_rows = [], []
    for name in a.policies:
        classes = POLICIES[name]
        bb = load_config("paper", overrides={"block_balls": {"resolution_by_size": classes,
                                                             "jobs": a.jobs}}).block_balls
        t0 = time.perf_counter()
        rows = class_ball_counts(gs, bb, per_class=a.per_class, seed=a.seed, jobs=a.jobs)
        fill_s = time.perf_counter() - t0
        # the resolution of each class's smallest possible block (just above its lower bound: a
        # block of exactly a policy bound belongs to the class below it)
        res_min = np.asarray(block_rmax_over_D(np.nextafter(d_min, np.inf), bb), float)
        balls = bonds = var = 0.0
        for r in rows:
            n = counts[r["class"]]
            balls += r["balls_per_block"] * n
            bonds += r["bonds_per_block"] * n
            var += (r["balls_per_block_se"] * n) ** 2
            policy_rows.append({"policy": name, "class_mm": f"{d_min[r['class']]:g}-"
                                f"{paper.generation.gradation[r['class']].d_max_mm:g}",
                                "r_max/D": r["rmax_over_D"], "blocks (Table 2)": n,
                                "sampled": r["n_sampled"], "balls/block": r["balls_per_block"],
                                "se": r["balls_per_block_se"], "balls": r["balls_per_block"] * n,
                                "bonds": r["bonds_per_block"] * n,
                                "r_min_mm": bb.rmin_over_rmax * res_min[r["class"]] * d_min[r["class"]]})
        total = balls + PAPER_SOIL_BALLS
        r_min = float(np.min(bb.rmin_over_rmax * res_min * d_min)) * 1e-3
        print(f"{name}: {total:.4g} balls (blocks {balls:.4g} +- {np.sqrt(var):.2g}, soil "
              f"{PAPER_SOIL_BALLS}), {bonds:.3g} bonds, r_min {1e3 * r_min:.2f} mm "
              f"(fill of the subsets {fill_s:.0f} s)", flush=True)
        for prot, f, i in itertools.product(a.soil_protocols, a.factors, a.inertial_numbers):
            kw = dict(density_scaling_factor=f, inertial_number=i, normal_stress_kpa=a.normal_stress_kpa,
                      soil_protocol=None if prot == "loose" else prot)
            p = project_dst(total, r_min, **kw)
            row = {"policy": name, "sample": prot, "consolidation_s_per_m": p["consolidation_s_per_m"],
                   "balls_M": total / 1e6, "r_min_mm": 1e3 * r_min, "density_scaling": f, "I_nominal": i,
                   "dt_s": p["timestep_s"], "steps": p["steps"], "2 cores": _human(p["wall_time_s"])}
            for w in a.workers:
                q = project_dst(total, r_min, s_per_ball_step=PER_RANK_S, workers=w, **kw)
                row[f"{w} ranks"] = _human(q["wall_time_s"])
            proj_rows.append(row)
    print("\nballs per class (fractured variant; Table 2 counts x the sampled mean)")
    print(table(policy_rows, ["policy", "class_mm", "r_max/D", "blocks (Table 2)", "sampled",
                              "balls/block", "se", "balls", "bonds", "r_min_mm"]))
    print(f"\nprojection: 2 cores at {1e6 * S_PER_BALL_STEP_J2:.2f} us per ball-step (-j2, measured); "
          f"MPI ranks at {1e6 * PER_RANK_S:.2f} us per ball-step each (one core), 1.5 ms sync + 1 us "
          f"per exchanged ball per step; consolidation at {a.normal_stress_kpa:g} kPa")
    print(table(proj_rows, ["policy", "sample", "consolidation_s_per_m", "balls_M", "r_min_mm",
                            "density_scaling", "I_nominal", "dt_s",
                            "steps", "2 cores"] + [f"{w} ranks" for w in a.workers]))


if __name__ == "__main__":
    main()
