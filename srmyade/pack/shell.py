"""Which block balls a rigid-clump scene can leave out: the ones buried inside their block.

In the YADE balancing (``yade_scripts/balance.py``) every block is a rigid clump. Members of one
clump never interact with each other, so a ball buried below the block's surface never touches
anything: it only costs memory (≈ 2 kB of YADE RSS per ball in a balancing scene) and collider
work. At the paper's r_max = D/20 about a third of a block's balls are buried (docs/pack.md,
*Buried block balls*).

A ball is *buried* when its closest point to the block's outer surface lies deeper than
``depth`` (× the block's largest ball radius) below it. The outer surface is that of the union of
the block's balls, each grown by ``close`` × r_max so that the pores between balls are closed,
with enclosed voids (internal fractures) filled; depths come from the Euclidean distance
transform of that solid on a voxel grid of r_max / ``voxels_per_rmax``. This assumes that what
touches the block from outside is no smaller than the closing: a block is searched only when the
smallest soil ball is at least ``close`` × its r_max (else all its balls are kept), and other
blocks are rigid clumps whose envelope cannot enter a pore. A block ball that a soil ball
overlaps is never buried, nor is one within a soil diameter of a soil ball sunk into the block
(overlapping past the closed pores: it may move on during the balancing); the ``paper``
protocol, which leaves soil balls deep inside blocks, sends every ball (``srmyade.run.balance``).
"""
from __future__ import annotations

import numpy as np
from scipy import ndimage
from scipy.spatial import cKDTree

from srmyade.progress import progress
from srmyade.yade_scripts.srm_contract import block_members

__all__ = ["buried_balls", "clump_mass_scale"]


def _block_depths(pos: np.ndarray, rad: np.ndarray, close: float, voxels_per_rmax: float) -> np.ndarray:
    """Depth (m) of each ball's closest surface point below the closed union's surface."""
    r_max = float(rad.max())
    h = r_max / voxels_per_rmax
    grow = close * r_max
    lo = (pos - rad[:, None]).min(0) - grow - 2 * h
    hi = (pos + rad[:, None]).max(0) + grow + 2 * h
    shape = np.ceil((hi - lo) / h).astype(int) + 1
    solid = np.zeros(shape, bool)
    for p, r in zip(pos, rad + grow):
        i0 = np.maximum(np.floor((p - r - lo) / h).astype(int), 0)
        i1 = np.minimum(np.ceil((p + r - lo) / h).astype(int) + 1, shape)
        axes = [lo[a] + h * np.arange(i0[a], i1[a]) - p[a] for a in range(3)]
        d2 = axes[0][:, None, None] ** 2 + axes[1][None, :, None] ** 2 + axes[2][None, None, :] ** 2
        solid[i0[0]:i1[0], i0[1]:i1[1], i0[2]:i1[2]] |= d2 <= r * r
    solid = ndimage.binary_fill_holes(solid)
    edt = ndimage.distance_transform_edt(solid, sampling=h)
    idx = np.clip(np.rint((pos - lo) / h).astype(int), 0, shape - 1)
    centre_depth = edt[idx[:, 0], idx[:, 1], idx[:, 2]]
    # the grown surface lies `grow` beyond the balls; the voxel centre is within h sqrt(3)/2 of
    # the ball's centre, and the EDT of a voxelised ball overestimates its depth by up to ~1 h
    # (measured): err shallow by 2 h
    return centre_depth - grow - rad - 2.0 * h


def buried_balls(pos: np.ndarray, rad: np.ndarray, owner: np.ndarray, *, depth: float = 0.5,
                 close: float = 0.5, voxels_per_rmax: float = 3.0) -> np.ndarray:
    """Mask of the block balls buried inside their block (see the module docstring).

    Parameters
    ----------
    pos, rad, owner : ndarray
        Ball centres (m, (N, 3)), radii (m) and owners (block index, < 0 for soil).
    depth : float
        A ball is buried when its closest surface point lies more than ``depth`` × the block's
        largest ball radius below the block's surface.
    close : float
        Growth (× r_max) of every ball before the union is taken: closes the pores between balls.
    voxels_per_rmax : float
        Voxel grid resolution (voxels per r_max); the depth errs towards keeping (shallower)
        by two voxels.

    Returns
    -------
    ndarray of bool
        True for a buried block ball; False for every soil ball, every ball within ``depth`` of
        its block's surface, every ball of a block whose r_max × ``close`` exceeds the smallest
        soil ball, every block ball a soil ball overlaps, and every block ball within a soil
        diameter of a soil ball sunk into the block (overlapping one of its balls by more than
        ``close`` × r_max, past the closed pores).
    """
    pos = np.asarray(pos, float)
    rad = np.asarray(rad, float)
    owner = np.asarray(owner, int)
    if not depth > 0 or not close >= 0 or not voxels_per_rmax > 0:
        raise ValueError(f"buried_balls: need depth > 0, close >= 0, voxels_per_rmax > 0 "
                         f"(got {depth}, {close}, {voxels_per_rmax})")
    soil = np.flatnonzero(owner < 0)
    blocks = np.flatnonzero(owner >= 0)
    soil_min = float(rad[soil].min()) if len(soil) else np.inf
    out = np.zeros(len(rad), bool)
    r_max_of = np.zeros(int(owner.max()) + 1 if len(blocks) else 0)
    for k, sel in progress(block_members(owner), desc="buried block balls", unit="block"):
        r_max = r_max_of[k] = float(rad[sel].max())
        if close * r_max > soil_min:  # soil balls could enter this block's pores
            continue
        d = _block_depths(pos[sel], rad[sel], close, voxels_per_rmax)
        out[sel] = d > depth * r_max
    if len(soil) and len(blocks) and out.any():
        tree = cKDTree(pos[blocks])
        r_blk = float(rad[blocks].max())
        for i, near in zip(soil, tree.query_ball_point(pos[soil], float(rad[soil].max()) + r_blk)):
            j = blocks[np.asarray(near, int)]
            if not len(j):
                continue
            overlap = rad[j] + rad[i] - np.linalg.norm(pos[j] - pos[i], axis=1)
            out[j[overlap > 0]] = False
            if np.any(overlap > close * r_max_of[owner[j]]):
                # sunk past the closed pores: keep what it could reach moving on by its diameter
                near2 = blocks[np.asarray(tree.query_ball_point(pos[i], 3 * rad[i] + r_blk), int)]
                hit = np.linalg.norm(pos[near2] - pos[i], axis=1) < rad[near2] + 3 * rad[i]
                out[near2[hit]] = False
    return out


def clump_mass_scale(rad: np.ndarray, owner: np.ndarray, keep: np.ndarray) -> np.ndarray:
    """Per block (index = owner), the ratio of all its balls' volume to the kept balls' volume:
    the factor that gives a clump of the kept balls the whole block's mass (1 for a block
    that keeps every ball; 1 for owner indices without balls)."""
    owner = np.asarray(owner, int)
    K = int(owner.max()) + 1 if (owner >= 0).any() else 0
    v = np.asarray(rad, float) ** 3
    blk = owner >= 0
    total = np.bincount(owner[blk], weights=v[blk], minlength=K)
    kept = np.bincount(owner[blk & keep], weights=v[blk & keep], minlength=K)
    scale = np.ones(K)
    has = kept > 0
    scale[has] = total[has] / kept[has]
    return scale
