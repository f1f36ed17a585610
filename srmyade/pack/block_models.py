"""Ball models of the generated blocks (Section 3.3), built in parallel and kept in
``block_models.npz`` (:mod:`srmyade.pack.block_cache`)."""
from __future__ import annotations

import multiprocessing as mp
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from srmyade.errors import InputError
from srmyade.pack.block_balls import BlockBalls, block_balls
from srmyade.pack.resolution import block_rmax_over_D
from srmyade.pack.shapes import RadialShape
from srmyade.pack.stages import seedseq
from srmyade.pack.template import template_packing
from srmyade.progress import progress

__all__ = ["BlockSet", "build_block_models"]


@dataclass
class BlockSet:
    """The blocks to place: ball models (block frame, metres) and their data."""

    models: list[BlockBalls]
    D_mm: np.ndarray
    volume_m3: np.ndarray
    block_class: np.ndarray
    fractures: list  # per block: list of (center, half_extents, rotation), block frame, m


def _block_job(args) -> BlockBalls:
    coeffs, scale, frs, D, vol, rmax_over_D, p, ss = args
    shape = RadialShape.from_sh(coeffs, scale)
    b = shape.r_max * 1.02
    return block_balls(shape.contains, -np.full(3, b), np.full(3, b), r_max=rmax_over_D * D,
                       r_min=p["rmin"] * rmax_over_D * D, porosity=p["porosity"], fractures=frs,
                       seed=ss, volume=vol, surface_tol=0.01 * D, max_overlap=p["max_overlap"],
                       bond_gap_over_r=p["gap"], void_rule=p["void_rule"])


def build_block_models(generated, bb_cfg, *, seed=None, jobs: int | None = None,
                       cache: Path | None = None) -> BlockSet:
    """Ball models of every generated block, in parallel over ``bb_cfg.jobs`` processes.

    Parameters
    ----------
    generated : GeneratedSet
        Blocks (unit-volume SH shapes times ``block_scale`` metres) and fractures.
    bb_cfg : BlockBallsConfig
        ``rmax_over_D``, ``resolution_by_size`` (each block's ``r_max / D`` is its size class's,
        :func:`srmyade.pack.resolution.block_rmax_over_D`), ``rmin_over_rmax``, ``porosity``,
        ``bond_gap_over_r``, ``max_overlap_over_r``, ``jobs``.
    seed : int, optional
        Root seed; block ``k`` uses child ``k`` of ``SeedSequence(seed)``.
    jobs : int, optional
        Worker processes (default ``bb_cfg.jobs``).
    cache : path, optional
        ``block_models.npz`` (:mod:`srmyade.pack.block_cache`): models saved there from the same
        blocks, settings and seed are reused; otherwise they are built and saved there.

    Returns
    -------
    BlockSet
    """
    from srmyade.pack.block_cache import block_models_key, load_block_models, save_block_models

    K = int(generated.n_blocks)
    if K == 0:
        raise InputError("the generated set has no blocks; check generation.gradation")
    p = {"rmin": bb_cfg.rmin_over_rmax, "porosity": bb_cfg.porosity,
         "max_overlap": bb_cfg.max_overlap_over_r, "gap": bb_cfg.bond_gap_over_r,
         "void_rule": bb_cfg.fracture_void_rule}
    seed = seedseq(seed)
    key = block_models_key(generated, bb_cfg, seed) if cache is not None else ""
    cached = load_block_models(cache, key) if cache is not None else None
    fr_of = [[] for _ in range(K)]
    for f in range(int(generated.n_fractures)):
        k = int(generated.frac_block[f])
        fr_of[k].append((generated.frac_center[f], generated.frac_half_extents[f],
                         generated.frac_rotation[f]))
    vol = np.asarray(generated.block_volume_mm3, float) * 1e-9
    if cached is not None and len(cached) == K:
        models = cached
    else:
        models = _new_block_models(generated, bb_cfg, p, fr_of, vol, seed, jobs)
        if cache is not None:
            save_block_models(cache, models, key)
    return BlockSet(models, np.asarray(generated.block_D_mm, float), vol,
                    np.asarray(generated.block_class, int), fr_of)


def _new_block_models(generated, bb_cfg, p: dict, fr_of: list, vol: np.ndarray, seed,
                      jobs) -> list[BlockBalls]:
    K = int(generated.n_blocks)
    template_packing(float(bb_cfg.rmin_over_rmax))  # made once, before the workers fork
    seeds = seed.spawn(K)
    D = np.asarray(generated.block_D_mm, float) * 1e-3
    res = block_rmax_over_D(generated.block_D_mm, bb_cfg)
    jobs_ = [(generated.block_coeffs[k], float(generated.block_scale[k]), fr_of[k], D[k], vol[k],
              float(res[k]), p, seeds[k]) for k in range(K)]
    n_proc = max(1, int(jobs or bb_cfg.jobs))
    models: list[BlockBalls] = []
    with progress(total=K, desc="block ball models", unit="block") as bar:
        if n_proc == 1 or K < 4:
            for a in jobs_:
                models.append(_block_job(a))
                bar.update(1)
        else:
            with mp.get_context("fork").Pool(n_proc) as pool:
                for m in pool.imap(_block_job, jobs_, chunksize=max(1, K // (8 * n_proc))):
                    models.append(m)
                    bar.update(1)
    return models
