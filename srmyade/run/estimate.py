"""Cost estimate of a YADE direct shear run, printed by ``srmyade run`` before it starts.

steps = consolidation (simulated time per m of sample height, measured: 0.6 s/m for a loose or
unknown sample, less for a ``compacted`` one, see :func:`consolidation_time_per_height`) x sample
height / dt + shear displacement / (v dt), dt the density-scaling target when
``dst.density_scaling`` is on;
wall time = n_balls * steps / throughput,
with the throughput (particle-steps per second) of the CohFrict + rolling law measured on a
2-core machine (YADE-NOTES.md: 5.4e5 at -j1, 7.8e5 at -j2; ``benchmarks/bench_dst_scaling.py``
re-measures it). An estimate, not a promise: dense block contacts and facets cost more.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from srmyade.yade_scripts import srm_contract as contract

__all__ = ["estimate_run", "consolidation_time_per_height", "read_estimate", "format_estimate",
           "paper_scale_estimate", "format_paper_scale",
           "compare_timing", "format_timing", "THROUGHPUT"]

# particle-steps per second by thread count (measured, YADE 2023.02a, CohFrict + rolling)
THROUGHPUT = {1: 5.4e5, 2: 7.8e5}
CONSOLIDATION_TIME_PER_HEIGHT = 0.6  # s of simulated time per m of sample height (measured on
# 40 mm samples: 2700 steps x 1.3e-5 s soil only, 3100 x 3.8e-6 s with a bonded block); kept for
# loose and unknown samples (the demo's relaxed 80 mm sample takes 0.17-0.22 s/m, and its small
# scenes run below the throughput, so its wall-time estimates hold)
# a compacted sample (at rest at a few kPa) consolidates faster, the more so at a low stress:
# measured on the 280 x 200 mm compacted sample (2026-12-22, docs/benchmarks.md, "Consolidation
# from a compacted sample"), s/m by normal stress (kPa); linear between, constant outside
CONSOLIDATION_COMPACTED = ((100.0, 0.049), (500.0, 0.129))


def _throughput(threads: int) -> float:
    if threads in THROUGHPUT:
        return THROUGHPUT[threads]
    return THROUGHPUT[2] * (1 + 0.5 * math.log2(max(threads, 2) / 2))


def consolidation_time_per_height(soil_protocol: str | None, normal_stress_kpa: float) -> float:
    """Simulated consolidation time per m of sample height (s/m) the estimate assumes.

    Parameters
    ----------
    soil_protocol : str or None
        ``sample_stats.sample_state.soil_protocol`` of the run's spec (None: unknown).
    normal_stress_kpa : float
        The DST's normal stress.

    Returns
    -------
    float
        :data:`CONSOLIDATION_COMPACTED` interpolated in the normal stress for a ``compacted``
        sample, :data:`CONSOLIDATION_TIME_PER_HEIGHT` otherwise.
    """
    if soil_protocol != "compacted":
        return CONSOLIDATION_TIME_PER_HEIGHT
    stress, per_m = zip(*CONSOLIDATION_COMPACTED)
    return float(np.interp(float(normal_stress_kpa), stress, per_m))


def estimate_run(run_dir: str | Path, *, threads: int = 2) -> dict:
    """Estimate steps and wall time of an exported DST run directory.

    Returns
    -------
    dict
        ``n_balls`` (the balls YADE gets: an ``unbreakable`` run's buried clump members left out),
        ``n_buried_members_skipped``, ``timestep_s, consolidation_steps, shear_steps, wall_time_s``
        (estimates).
    """
    run_dir = Path(run_dir)
    spec = json.loads((run_dir / "spec.json").read_text())
    num = spec["numerics"]
    with np.load(run_dir / spec["sample"], allow_pickle=False) as d:
        sample = contract.select_variant(d, spec["variant"], str(run_dir / spec["sample"]))
    rad = sample["radius"]
    if num.get("timestep_rule", "pwave") == "stiffness" and spec["variant"] in contract.SOIL_CAPPED_VARIANTS:
        # the stepper's cap for rigid clumps and soil: a contact-free soil ball's step
        dt = contract.soil_timestep(rad, sample["owner"], spec["materials"])
    else:
        dt = contract.critical_timestep(rad, sample["owner"], spec["materials"], spec["variant"])
    dt *= float(num["timestep_safety"])
    if spec["density_scaling"]["enabled"]:  # YADE's stepper runs at the target (docs/benchmarks.md, 7)
        dt = float(spec["density_scaling"]["target_timestep_s"])
    clumps = spec.get("clumps") or {}  # unbreakable: buried members left out, stand-ins in (clump_members)
    n_skipped = int(clumps.get("n_buried_members", 0))
    n = int(spec["sample_stats"]["n_balls"]) - n_skipped
    n_bodies = n + int(clumps.get("n_ghosts", 0))
    shear = int(math.ceil(float(num["shear_displacement"]) / (float(num["shear_velocity"]) * dt)))
    height = float(spec["sample_stats"]["sample_height"])
    protocol = (spec["sample_stats"].get("sample_state") or {}).get("soil_protocol")
    cons = int(math.ceil(consolidation_time_per_height(protocol, spec["normal_stress_kpa"]) * height / dt))
    wall = n_bodies * (shear + cons) / _throughput(threads)
    return {"n_balls": n, "n_buried_members_skipped": n_skipped,
            "timestep_s": dt, "consolidation_steps": cons, "shear_steps": shear,
            "wall_time_s": wall, "threads": threads, "timestep_rule": num.get("timestep_rule", "pwave")}


def read_estimate(run_dir: str | Path) -> dict | None:
    """The ``estimate.json`` :func:`srmyade.run.export.export_dst` wrote into a run directory
    (None for a run directory exported before it existed, or an unreadable file)."""
    p = Path(run_dir) / "estimate.json"
    try:
        est = json.loads(p.read_text())
    except (OSError, ValueError):
        return None
    return est if isinstance(est, dict) and "wall_time_s" in est else None


def format_estimate(est: dict) -> str:
    """One line for the terminal."""
    return (f"estimate: {est['n_balls']} balls, dt {est['timestep_s']:.3g} s, "
            f"~{est['consolidation_steps']} + {est['shear_steps']} steps, "
            f"~{_human(est['wall_time_s'], days=False)} on "
            f"{est['threads']} thread(s)")


def compare_timing(est: dict, timing: dict) -> dict:
    """The estimate of a run against a timed run of its first steps (``--time-steps``).

    Parameters
    ----------
    est : dict
        :func:`estimate_run` of the run directory.
    timing : dict
        ``summary.json["timing"]`` of the timed run (``steps``, ``s_per_step``, ...).

    Returns
    -------
    dict
        ``estimated_s_per_step`` (n_balls / throughput), ``measured_s_per_step``, ``ratio``
        (measured / estimated), the estimate's ``estimated_wall_time_s`` and
        ``projected_wall_time_s`` (the estimate's steps at the measured cost per step), with
        ``estimate`` and ``timing`` themselves.
    """
    per_step = est["n_balls"] / _throughput(int(est["threads"]))
    steps = int(est["consolidation_steps"]) + int(est["shear_steps"])
    measured = float(timing["s_per_step"])
    return {"estimated_s_per_step": per_step, "measured_s_per_step": measured,
            "ratio": measured / per_step, "steps_estimated": steps,
            "estimated_wall_time_s": float(est["wall_time_s"]),
            "projected_wall_time_s": measured * steps, "estimate": est, "timing": timing}


def format_timing(cmp_: dict) -> str:
    """One line: measured against estimated cost per step, and the projected run."""
    t = cmp_["timing"]
    return (f"timed {t['steps']} steps: {cmp_['measured_s_per_step']:.3g} s per step "
            f"({t['particle_steps_per_s']:.3g} particle-steps/s; estimate "
            f"{cmp_['estimated_s_per_step']:.3g} s, measured/estimate {cmp_['ratio']:.2f}); the "
            f"run's ~{cmp_['steps_estimated']:.3g} steps at that cost: "
            f"~{_human(cmp_['projected_wall_time_s'])} (scene built in {t['scene_build_s']:.0f} s)")


def paper_scale_estimate(*, threads: int = 2, n_balls: int = 78000, soil_r_min: float = 0.0048,
                         block_r_min: float | None = None, inertial_number: float = 1e-3,
                         consolidation_s_per_m: float = CONSOLIDATION_TIME_PER_HEIGHT) -> dict:
    """Cost of the paper's DST (560 x 400 mm box, 56 mm of shear at 100 kPa), extrapolated.

    dt = 0.5 r_min sqrt(rho / E) (soil: rho 1850, E = (pi/2) 10 MPa; blocks: 2500, (pi/2) 110 MPa),
    v from the inertial number (H = 0.4 m, d = 9.8 mm), steps = 0.056 m / (v dt) +
    ``consolidation_s_per_m`` x 0.4 m / dt.

    Parameters
    ----------
    threads : int
        Threads of the one YADE process (sets the throughput).
    n_balls : int
        Balls of the sample.
    soil_r_min : float
        Smallest soil ball (m); sets dt when ``block_r_min`` is None (a soil-only DST).
    block_r_min : float or None
        Smallest block ball (m); sets dt of an S-RM DST.
    inertial_number : float
        Nominal inertial number of the shear velocity.
    consolidation_s_per_m : float
        Simulated consolidation time per m of height (:func:`consolidation_time_per_height`; the
        default is a loose sample's, as the built paper sample is the ``paper`` protocol's).

    Returns
    -------
    dict
        ``n_balls, timestep_s, steps, shear_velocity_m_s, wall_time_s, threads``.
    """
    if not consolidation_s_per_m > 0:
        raise ValueError(f"consolidation_s_per_m must be > 0, got {consolidation_s_per_m}")
    if block_r_min is None:
        dt = 0.5 * soil_r_min * math.sqrt(1850.0 / (0.5 * math.pi * 10e6))
    else:
        dt = 0.5 * block_r_min * math.sqrt(2500.0 / (0.5 * math.pi * 110e6))
    v = inertial_number * 0.4 / (0.0098 * math.sqrt(1850.0 / 1e5))
    steps = int(0.056 / (v * dt) + consolidation_s_per_m * 0.4 / dt)
    return {"n_balls": n_balls, "timestep_s": dt, "steps": steps, "shear_velocity_m_s": v,
            "wall_time_s": n_balls * steps / _throughput(threads), "threads": threads}


# the paper's S-RM sample as built here (2026-12-18, docs/benchmarks.md, "The paper sample,
# built"): its `fractured` variant has 4 672 520 balls (4125 blocks x 1116 balls at r_max = D/20 +
# 73 432 soil balls); its smallest balls are those of the 10 mm blocks, 0.4 x 0.5 mm. A 500-step
# timing of a 280 x 200 mm slice of it at rest ran at 0.86 x this estimate's cost per step.
PAPER_SRM_BALLS = 4_672_520
PAPER_BLOCK_R_MIN = 0.4 * 0.05 * 0.010


def _human(seconds: float, *, days: bool = True) -> str:
    """s below 2 min, min below 2 h, then h (and days from 48 h unless ``days=False``)."""
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.1f} min"
    return f"{seconds / 3600:.1f} h" if seconds < 48 * 3600 or not days else f"{seconds / 86400:.0f} days"


def format_paper_scale(threads: int = 2) -> str:
    """One line: the paper-scale soil and S-RM DST cost on this many threads (extrapolated from
    the paper sample's ball count and smallest ball, unscaled time step)."""
    s = paper_scale_estimate(threads=threads)
    b = paper_scale_estimate(threads=threads, n_balls=PAPER_SRM_BALLS, block_r_min=PAPER_BLOCK_R_MIN)
    return (f"paper scale (extrapolated): soil DST {s['n_balls']} balls ~{s['steps']:.2g} steps "
            f"~{_human(s['wall_time_s'])}; S-RM DST ~{b['n_balls'] / 1e6:.1f} M balls (the built "
            f"paper sample: 4125 blocks at D/20, block r_min {1e3 * PAPER_BLOCK_R_MIN:.1f} mm, dt "
            f"{b['timestep_s']:.2g} s) "
            f"~{b['steps']:.2g} steps ~{_human(b['wall_time_s'])} on {threads} thread(s)")
