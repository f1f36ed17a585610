"""Cost estimate of a YADE direct shear run, printed by ``srmyade run`` before it starts.

steps = consolidation + shear displacement / (v dt); wall time = n_balls * steps / throughput,
with the throughput (particle-steps per second) of the CohFrict + rolling law measured on a
2-core machine (YADE-NOTES.md: 5.4e5 at -j1, 7.8e5 at -j2; ``benchmarks/bench_dst_scaling.py``
re-measures it). An estimate, not a promise: dense block contacts and facets cost more.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

__all__ = ["estimate_run", "format_estimate", "THROUGHPUT"]

# particle-steps per second by thread count (measured, YADE 2023.02a, CohFrict + rolling)
THROUGHPUT = {1: 5.4e5, 2: 7.8e5}
CONSOLIDATION_STEPS_PER_BALL_DIAMETER = 2000  # typical steps to balance, per d of plate travel


def _throughput(threads: int) -> float:
    if threads in THROUGHPUT:
        return THROUGHPUT[threads]
    return THROUGHPUT[2] * (1 + 0.5 * math.log2(max(threads, 2) / 2))


def estimate_run(run_dir: str | Path, *, threads: int = 2) -> dict:
    """Estimate steps and wall time of an exported DST run directory.

    Returns
    -------
    dict
        ``n_balls, timestep_s, consolidation_steps, shear_steps, wall_time_s`` (estimates).
    """
    run_dir = Path(run_dir)
    spec = json.loads((run_dir / "spec.json").read_text())
    num = spec["numerics"]
    with np.load(run_dir / spec.get("sample", "sample.npz"), allow_pickle=False) as d:
        rad = np.asarray(d["ball_radius"], float)
        own = np.asarray(d["ball_owner"], int)
        void = np.asarray(d["ball_in_void"], bool) if "ball_in_void" in d.files else np.zeros(len(rad), bool)
    keep = {"soil": own < 0, "intact": np.ones(len(rad), bool)}.get(spec["variant"], ~void)
    rad, own = rad[keep], own[keep]
    mats = spec["materials"]
    e_sb = mats["soil_block"]["young"] if np.any(own >= 0) and np.any(own < 0) else 0.0
    dt = math.inf
    for sel, name in ((own < 0, "soil"), (own >= 0, "block")):
        if np.any(sel):
            m = mats[name]
            dt = min(dt, float(rad[sel].min()) * math.sqrt(m["density"] / max(m["young"], e_sb)))
    dt *= float(num["timestep_safety"])
    n = int(spec.get("sample_stats", {}).get("n_balls", len(rad)))
    shear = int(math.ceil(float(num["shear_displacement"]) / (float(num["shear_velocity"]) * dt)))
    cons = max(CONSOLIDATION_STEPS_PER_BALL_DIAMETER, int(0.2 * shear))
    wall = n * (shear + cons) / _throughput(threads)
    return {"n_balls": n, "timestep_s": dt, "consolidation_steps": cons, "shear_steps": shear,
            "wall_time_s": wall, "threads": threads}


def format_estimate(est: dict) -> str:
    """One line for the terminal."""
    w = est["wall_time_s"]
    human = f"{w:.0f} s" if w < 120 else (f"{w / 60:.1f} min" if w < 7200 else f"{w / 3600:.1f} h")
    return (f"estimate: {est['n_balls']} balls, dt {est['timestep_s']:.3g} s, "
            f"~{est['consolidation_steps']} + {est['shear_steps']} steps, ~{human} on "
            f"{est['threads']} thread(s)")
