"""Projected cost of the paper-scale S-RM direct shear test under speed settings (issue 18 item 5).

The projection multiplies three things, each taken from a measurement where one exists:

- **balls** of the sample under a block resolution policy: for each gradation class a seeded
  random subset of the generated blocks is filled at the policy's ``r_max / D``
  (:func:`class_ball_counts`); the class's balls are its block count times the subset's mean,
  with the standard error of that mean; plus the soil balls of the built sample;
- **steps**: the unscaled time step of the sample's smallest ball (as
  :func:`srmyade.run.estimate.paper_scale_estimate`: 0.5 r_min sqrt(rho / E) with the block
  materials), times the density-scaling factor; consolidation (simulated time per m of height,
  :func:`srmyade.run.estimate.consolidation_time_per_height` of the sample's soil protocol and
  normal stress: ``compacted``, the paper preset's, by default) plus the shear displacement at the
  velocity of the nominal inertial number;
- **cost per step**: serial, balls x the cost per ball-step; over W MPI worker ranks
  (:func:`mpi_step_time`), balls x cost / W + a fixed cost per step + the exchange of the balls in
  the two boundary layers of a worker's slab (one largest-ball diameter either side of each face,
  at the sample's mean ball density).

Every input is an argument and is printed with the result: the projection is a model, not a run.
"""
from __future__ import annotations

import math

import numpy as np

from srmyade.run.estimate import consolidation_time_per_height, paper_scale_estimate

__all__ = ["subset_generated", "class_ball_counts", "face_layer_balls", "mpi_step_time",
           "project_dst", "PAPER_BOX", "PAPER_SOIL_BALLS", "S_PER_BALL_STEP_J2"]

# the paper's box and the soil balls of its sample as built (docs/benchmarks.md, "The paper
# sample, built": 73 432 soil balls, paper protocol at 0.38)
PAPER_BOX = {"diameter_m": 0.56, "height_m": 0.4, "shear_m": 0.056, "soil_d_max_m": 0.010}
PAPER_SOIL_BALLS = 73_432
# measured: 500 steps of a 280 x 200 mm slice of the paper sample at rest, yade -j2 (1.10 us per
# ball-step, docs/benchmarks.md, "The estimate against 500 timed steps")
S_PER_BALL_STEP_J2 = 1.10e-6


def subset_generated(gs, idx: np.ndarray):
    """The generated set restricted to blocks ``idx`` (their fractures kept, re-indexed).

    Parameters
    ----------
    gs : GeneratedSet
    idx : array_like of int
        Block indices, each once.

    Returns
    -------
    GeneratedSet
    """
    from dataclasses import replace

    idx = np.asarray(idx, dtype=int)
    if idx.size and (idx.min() < 0 or idx.max() >= gs.n_blocks or np.unique(idx).size != idx.size):
        raise ValueError(f"subset_generated: block indices must be distinct and in 0..{gs.n_blocks - 1}")
    new_of = -np.ones(gs.n_blocks, dtype=int)
    new_of[idx] = np.arange(idx.size)
    keep = np.flatnonzero(new_of[np.asarray(gs.frac_block, dtype=int)] >= 0)
    return replace(
        gs, block_coeffs=gs.block_coeffs[idx], block_scale=gs.block_scale[idx],
        block_D_mm=gs.block_D_mm[idx], block_volume_mm3=gs.block_volume_mm3[idx],
        block_class=gs.block_class[idx], frac_block=new_of[gs.frac_block[keep]],
        frac_center=gs.frac_center[keep], frac_half_extents=gs.frac_half_extents[keep],
        frac_rotation=gs.frac_rotation[keep], frac_theta_deg=gs.frac_theta_deg[keep],
        frac_gamma_deg=gs.frac_gamma_deg[keep],
        block_axes=None if gs.block_axes is None else gs.block_axes[idx])


def class_ball_counts(gs, bb_cfg, *, per_class: int = 30, seed: int = 0, jobs: int = 1) -> list[dict]:
    """Balls and bonds of every gradation class under ``bb_cfg``'s resolution policy, from a
    filled random subset of each class.

    Parameters
    ----------
    gs : GeneratedSet
        The generated blocks (e.g. ``srmyade generate`` of the paper preset).
    bb_cfg : BlockBallsConfig
        The policy: ``rmax_over_D``, ``resolution_by_size``, ``rmin_over_rmax``, ...
    per_class : int
        Blocks filled per class (all of a smaller class).
    seed : int
        Seed of the subset choice and of the ball models.
    jobs : int
        Worker processes of the ball models.

    Returns
    -------
    list of dict
        Per class: ``class, D_min_mm, D_max_mm, n_blocks, n_sampled, balls_per_block`` (mean,
        the ``fractured`` variant's: void balls left out),
        ``balls_per_block_se``, ``bonds_per_block`` (the fractured variant's), ``balls``,
        ``balls_se`` (block count x the standard errors), ``bonds``, ``r_min_mm`` (the class's
        smallest ball: ``rmin_over_rmax x r_max`` of its smallest block), ``rmax_over_D``
        (of the class's smallest block).
    """
    from srmyade.pack import build_block_models
    from srmyade.pack.resolution import block_rmax_over_D

    if per_class < 1:
        raise ValueError(f"class_ball_counts: per_class = {per_class}; fill at least one block "
                         "per class (e.g. --per-class 24)")
    rng = np.random.default_rng(seed)
    D = np.asarray(gs.block_D_mm, float)
    res = np.asarray(block_rmax_over_D(D, bb_cfg), float)
    rows = []
    for c in np.unique(gs.block_class):
        ks = np.flatnonzero(gs.block_class == c)
        pick = np.sort(rng.choice(ks, size=min(per_class, ks.size), replace=False))
        models = build_block_models(subset_generated(gs, pick), bb_cfg, seed=seed, jobs=jobs).models
        balls = np.array([m.n - int(np.count_nonzero(m.in_void)) for m in models], float)
        bonds = np.array([len(m.bonds) for m in models], float)
        se = balls.std(ddof=1) / math.sqrt(balls.size) if balls.size > 1 else float("nan")
        k_small = ks[np.argmin(D[ks])]
        rows.append({"class": int(c), "D_min_mm": float(D[ks].min()), "D_max_mm": float(D[ks].max()),
                     "n_blocks": int(ks.size), "n_sampled": int(pick.size),
                     "balls_per_block": float(balls.mean()), "balls_per_block_se": se,
                     "bonds_per_block": float(bonds.mean()),
                     "balls": float(balls.mean() * ks.size), "balls_se": se * ks.size,
                     "bonds": float(bonds.mean() * ks.size),
                     "rmax_over_D": float(res[k_small]),
                     "r_min_mm": float(bb_cfg.rmin_over_rmax * res[k_small] * D[k_small])})
    return rows


def face_layer_balls(n_balls: float, box: dict = PAPER_BOX) -> float:
    """Balls in the boundary layers of one slab face through the box axis: one largest-ball
    diameter either side of it (the bodies an MPI subdomain exchanges there), at the sample's
    mean ball density ``n_balls / V_box``.

    Parameters
    ----------
    n_balls : float
        Balls of the sample.
    box : dict
        ``diameter_m``, ``height_m``, ``soil_d_max_m`` (the largest ball's diameter).

    Returns
    -------
    float
    """
    v_box = math.pi / 4 * box["diameter_m"] ** 2 * box["height_m"]
    layer = 2 * box["soil_d_max_m"] * box["diameter_m"] * box["height_m"]
    return n_balls * layer / v_box


def mpi_step_time(n_balls: float, s_per_ball_step: float, workers: int, *, sync_s: float = 1.5e-3,
                  exchange_s: float = 1e-6, box: dict = PAPER_BOX) -> float:
    """Wall time of one DEM step over ``workers`` MPI slab subdomains (the model of
    ``benchmarks/bench_dst_mpi.py``); ``workers = 0`` is the serial run.

    Parameters
    ----------
    n_balls : float
        Balls of the sample.
    s_per_ball_step : float
        Serial cost per ball and step (s).
    workers : int
        Worker ranks (slabs along x); 0 or 1 without exchange.
    sync_s : float
        Fixed mpy cost per step with workers (s).
    exchange_s : float
        Exchange cost per boundary ball and step (s).
    box : dict
        See :func:`face_layer_balls`.

    Returns
    -------
    float
        Seconds per step: ``n s / W + sync + exchange x 2 x face_layer_balls`` (an inner slab
        has two faces); serial ``n s``.
    """
    if workers <= 0:
        return n_balls * s_per_ball_step
    ex = exchange_s * 2 * face_layer_balls(n_balls, box) if workers > 1 else 0.0
    return n_balls * s_per_ball_step / workers + sync_s + ex


def project_dst(n_balls: float, block_r_min_m: float, *, density_scaling_factor: float = 1.0,
                inertial_number: float = 1e-3, s_per_ball_step: float = S_PER_BALL_STEP_J2,
                workers: int = 0, soil_protocol: str | None = "compacted", normal_stress_kpa: float = 100.0,
                **mpi_kw) -> dict:
    """Steps and wall time of the paper-scale DST of a sample.

    Parameters
    ----------
    n_balls : float
        Balls of the sample (blocks + soil).
    block_r_min_m : float
        Smallest block ball (m): it sets the unscaled time step.
    density_scaling_factor : float
        Target time step / the unscaled one (``dst.density_scaling_factor``; 1 = off).
    inertial_number : float
        Nominal inertial number of the shear velocity (``dst.inertial_number``).
    s_per_ball_step : float
        Serial cost per ball-step (default: measured at -j2 on the paper sample).
    workers : int
        MPI worker ranks (0 = one process, at the cost given).
    soil_protocol : str or None
        The sample's soil protocol (``sample_stats.sample_state.soil_protocol`` of a run's spec,
        ``soil.protocol`` of its config; None = a loose sample): with ``normal_stress_kpa`` it sets
        the consolidation time (:func:`srmyade.run.estimate.consolidation_time_per_height`).
    normal_stress_kpa : float
        The DST's normal stress (kPa, > 0).
    **mpi_kw
        ``sync_s``, ``exchange_s``, ``box`` of :func:`mpi_step_time`.

    Returns
    -------
    dict
        ``n_balls, timestep_s, steps, shear_velocity_m_s, s_per_step, wall_time_s`` and the
        inputs.
    """
    if not density_scaling_factor > 0 or not block_r_min_m > 0 or not n_balls > 0:
        raise ValueError(f"project_dst: n_balls ({n_balls}), block_r_min_m ({block_r_min_m}) and "
                         f"density_scaling_factor ({density_scaling_factor}) must be > 0")
    if not normal_stress_kpa > 0:
        raise ValueError(f"project_dst: normal_stress_kpa must be > 0, got {normal_stress_kpa}")
    cons = consolidation_time_per_height(soil_protocol, normal_stress_kpa)
    base = paper_scale_estimate(n_balls=int(n_balls), block_r_min=block_r_min_m,
                                inertial_number=inertial_number, consolidation_s_per_m=cons)
    steps = base["steps"] / density_scaling_factor
    per_step = mpi_step_time(n_balls, s_per_ball_step, workers, **mpi_kw)
    return {"n_balls": float(n_balls), "block_r_min_mm": 1e3 * block_r_min_m,
            "timestep_s": base["timestep_s"] * density_scaling_factor, "steps": steps,
            "shear_velocity_m_s": base["shear_velocity_m_s"], "s_per_step": per_step,
            "wall_time_s": per_step * steps, "density_scaling_factor": density_scaling_factor,
            "inertial_number": inertial_number, "workers": workers, "soil_protocol": soil_protocol,
            "normal_stress_kpa": normal_stress_kpa, "consolidation_s_per_m": cons,
            "s_per_ball_step": s_per_ball_step}
