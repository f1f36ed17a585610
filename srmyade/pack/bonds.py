"""Bonds of a block's ball cluster: near-contact pairs, none across a void, one component."""
from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from srmyade.pack.voids import segments_cross_voids

__all__ = ["bond_pairs", "bond_components", "coordination_number"]


def _gaps(pos, radius, pairs):
    d = np.linalg.norm(pos[pairs[:, 1]] - pos[pairs[:, 0]], axis=1)
    return d - radius[pairs[:, 0]] - radius[pairs[:, 1]]


def bond_components(n: int, pairs: np.ndarray) -> tuple[int, np.ndarray]:
    """Connected components of the bond graph on ``n`` balls: (count, label per ball)."""
    if n == 0:
        return 0, np.zeros(0, int)
    pairs = np.asarray(pairs, int).reshape(-1, 2)
    g = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    return connected_components(g, directed=False)


def coordination_number(n: int, pairs: np.ndarray) -> float:
    """Mean number of bonds per ball, ``2 M / N``."""
    return 2.0 * len(pairs) / n if n else 0.0


def bond_pairs(pos: np.ndarray, radius: np.ndarray, *, gap_over_r: float = 0.05, fractures=None,
               active: np.ndarray | None = None, connect: bool = True) -> np.ndarray:
    """Bonded ball pairs of one block.

    Parameters
    ----------
    pos, radius : ndarray
        Ball centres (N, 3) and radii (N,), in the block frame.
    gap_over_r : float
        A pair is bonded when its gap ``d - r_i - r_j`` is below ``gap_over_r * min(r_i, r_j)``
        (overlapping pairs have a negative gap and are bonded).
    fractures : iterable of (center, half_extents, rotation), optional
        Void cuboids in the block frame: no bond whose centre-to-centre segment crosses one.
    active : ndarray of bool, optional
        Balls that exist (e.g. not in a void); others get no bond.
    connect : bool
        Join every component of the bond graph that is not the main one to its nearest
        active ball by one extra bond (its shortest gap), unless that bond would cross a void.
        Dense random packings hold a few per cent of "rattlers" with no near contact; without
        this they would be loose balls inside a block.

    Returns
    -------
    ndarray (M, 2) int
        Pairs ``i < j`` (indices into ``pos``), sorted.
    """
    pos = np.asarray(pos, float)
    radius = np.asarray(radius, float)
    n = len(pos)
    if n == 0:
        return np.zeros((0, 2), int)
    if gap_over_r < 0:
        raise ValueError(f"gap_over_r = {gap_over_r}: must be >= 0")
    act = np.ones(n, bool) if active is None else np.asarray(active, bool)
    tree = cKDTree(pos)
    cut = 2.0 * radius.max() * (1.0 + gap_over_r)
    pairs = tree.query_pairs(cut, output_type="ndarray")
    if len(pairs):
        pairs = pairs[act[pairs[:, 0]] & act[pairs[:, 1]]]
        gap = _gaps(pos, radius, pairs)
        pairs = pairs[gap < gap_over_r * np.minimum(radius[pairs[:, 0]], radius[pairs[:, 1]])]
    if fractures and len(pairs):
        pairs = pairs[~segments_cross_voids(pos[pairs[:, 0]], pos[pairs[:, 1]], fractures)]
    pairs = pairs.reshape(-1, 2)
    if connect:
        pairs = _connect(pos, radius, pairs, act, fractures)
    pairs = np.sort(pairs, axis=1)
    return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))] if len(pairs) else pairs


def _connect(pos, radius, pairs, act, fractures, max_rounds: int = 20):
    idx = np.flatnonzero(act)
    if len(idx) < 2:
        return pairs
    for _ in range(max_rounds):
        nc, lab = bond_components(len(pos), pairs)
        lab_a = lab[idx]
        counts = np.bincount(lab_a)
        main = int(np.argmax(counts))
        others = [c for c in np.unique(lab_a) if c != main]
        if not others:
            break
        extra = []
        for c in others:
            mine = idx[lab_a == c]
            rest = idx[lab_a != c]
            tree = cKDTree(pos[rest])
            k = min(8, len(rest))
            d, j = tree.query(pos[mine], k=k)
            d, j = d.reshape(len(mine), k), j.reshape(len(mine), k)
            gap = d - radius[mine][:, None] - radius[rest[j]]
            order = np.argsort(gap, axis=None)
            for flat in order:
                a, b = np.unravel_index(flat, gap.shape)
                ia, ib = mine[a], rest[j[a, b]]
                if fractures and segments_cross_voids(pos[[ia]], pos[[ib]], fractures)[0]:
                    continue
                extra.append((ia, ib))
                break
        if not extra:
            break
        pairs = np.vstack([pairs, np.array(extra, int)])
    return pairs
