"""Benchmark: one DST serial and over 1, 2, 3 MPI worker ranks (issue 19, docs/benchmarks.md).

    .venv/bin/python benchmarks/bench_dst_mpi.py [--ranks 0 1 2 3] [--out DIR]

The sample and configuration are the ones of tests/test_dst_mpi.py (two bonded, fractured
blocks in soil, demo numerics without density scaling, 100 kPa). Per run: wall time,
shear particle-steps/s, the communication share (time in mpy's state/force exchange and
collider sync plus our reductions, mean over the workers, over the run's wall time: on an
oversubscribed machine this includes waiting for a descheduled rank), peak and cracks.

The projection for the paper sample is a model, printed with its inputs: slabs along x, a
worker's compute time = its n/N balls x the serial cost per ball-step measured here, plus a fixed
mpy cost per step (``--sync-s``) and the exchange of the balls within one soil-ball diameter
either side of its two slab faces, at the built paper sample's mean ball density (4.67 M balls:
``srmyade.run.projection.mpi_step_time``; ``--exchange-s`` per ball). Until 2026-12-22 the faces
held only soil-sized balls (5300), which left out the block balls, 40x denser there. The
communication share measured here on 2 shared cores is mostly waiting for descheduled ranks, so
it is not used for the projection.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from test_dst_mpi import _cfg, make_sample  # the test's scene and configuration (one source)

from srmyade.run import run_dst
from srmyade.run.estimate import PAPER_SRM_BALLS  # the built paper sample: its slab faces' density
from srmyade.run.projection import face_layer_balls, mpi_step_time


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ranks", type=int, nargs="+", default=[0, 1, 2, 3])
    ap.add_argument("--out", default="/tmp/srmyade_bench/dst_mpi")
    ap.add_argument("--sync-s", type=float, default=1.5e-3,
                    help="fixed mpy cost per step on real cores (4 PyRunners ~0.25 ms + barriers)")
    ap.add_argument("--exchange-s", type=float, default=1e-6,
                    help="state exchange per boundary ball and step (C++ buffers)")
    a = ap.parse_args()
    base = Path(a.out)
    sample = base / "sample"
    if not (sample / "sample.npz").exists():
        make_sample(sample)
    rows = []
    for n in a.ranks:
        t0 = time.time()
        _, s = run_dst(sample, base / f"ranks_{n}", variant="fractured", normal_stress_kpa=100.0,
                       cfg=_cfg(), threads=1, show_progress=False, mpi=n)
        m = s.get("mpi") or {}
        rows.append({"workers": n, "processes": n + 1 if n else 1, "wall_s": round(time.time() - t0, 1),
                     "yade_wall_s": s["wall_time_s"], "steps": s["steps"],
                     "particle_steps_per_s": round(s["particle_steps_per_s"] or 0),
                     "comm_share": round(m["comm_share"], 3) if m.get("comm_share") is not None else 0.0,
                     "peak_kpa": round(s["peak_shear_stress_kpa"], 2),
                     "cracks": s["cracks_tensile"] + s["cracks_shear"],
                     "balls_per_rank": m.get("balls_per_rank"), "n_balls": s["n_balls"]})
        print(json.dumps(rows[-1]), flush=True)
    # projection for the paper sample (model, srmyade.run.projection.mpi_step_time): per step =
    # compute / N + fixed sync + the exchange of both faces' boundary layers
    serial = next((r for r in rows if r["workers"] == 0), None)
    if serial:
        cost = serial["yade_wall_s"] / (serial["n_balls"] * serial["steps"])  # s per ball-step
        face = face_layer_balls(PAPER_SRM_BALLS)
        print("projection (model, not measured): %.3g s per ball-step (serial here), %d balls per slab "
              "face, sync %.3g s/step, exchange %.3g s per face-ball-step" % (cost, face, a.sync_s, a.exchange_s))
        for n in (1, 4, 8, 16, 32, 64, 128):
            t = mpi_step_time(PAPER_SRM_BALLS, cost, n, sync_s=a.sync_s, exchange_s=a.exchange_s)
            print(json.dumps({"paper_workers": n, "s_per_step": round(t, 4),
                              "speedup": round(PAPER_SRM_BALLS * cost / t, 1)}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
