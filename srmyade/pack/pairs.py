"""Touching pairs of a polydisperse ball set, searched by radius class.

A single k-d tree query at the cut-off ``2 r_max`` returns, for every small ball, every ball
within twice the *largest* radius: in the paper sample (soil balls of 5 mm beside the 0.2 mm
balls of 10 mm blocks) that is ~10^4 neighbours per ball and ~10^10 pairs. Binning the balls by
radius (classes a factor 2 apart) and querying each pair of classes at the sum of *their*
largest radii keeps every query near the pairs that can touch (docs/pack.md, the paper sample).
"""
from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

__all__ = ["radius_classes", "touching_pairs", "touching_pairs_between"]


def radius_classes(radius: np.ndarray, ratio: float = 2.0) -> np.ndarray:
    """Class of each ball: 0 for radii in ``(r_max / ratio, r_max]``, 1 for the next factor, ...

    Parameters
    ----------
    radius : ndarray
        Ball radii (> 0).
    ratio : float
        Largest / smallest radius of one class (> 1).

    Returns
    -------
    ndarray of int
    """
    r = np.asarray(radius, float)
    if len(r) == 0:
        return np.zeros(0, np.int64)
    if ratio <= 1.0:
        raise ValueError("ratio must be > 1")
    if np.any(r <= 0):
        raise ValueError("radii must be positive")
    return np.floor(np.log(float(r.max()) / r) / np.log(ratio) + 1e-12).astype(np.int64)


def touching_pairs(pos: np.ndarray, radius: np.ndarray, *, gap: float = 0.0,
                   ratio: float = 2.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every pair ``i < j`` with centre distance ``< r_i + r_j + gap``.

    Parameters
    ----------
    pos : ndarray (N, 3)
        Ball centres.
    radius : ndarray (N,)
        Ball radii.
    gap : float
        Extra distance (>= 0, same unit as ``pos``) within which a pair counts.
    ratio : float
        Radius ratio of one class of the search (:func:`radius_classes`).

    Returns
    -------
    i, j : ndarray of int
        Pair indices, ``i < j``, sorted by ``(i, j)``.
    d : ndarray
        Their centre distances.
    """
    pos = np.asarray(pos, float)
    r = np.asarray(radius, float)
    if len(r) != len(pos):
        raise ValueError("pos and radius must have the same length")
    if gap < 0:
        raise ValueError("gap must be >= 0")
    if len(r) < 2:
        return np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0)
    cls = radius_classes(r, ratio)
    members = [np.flatnonzero(cls == c) for c in range(int(cls.max()) + 1)]
    members = [m for m in members if len(m)]
    trees = [cKDTree(pos[m]) for m in members]
    rmax = [float(r[m].max()) for m in members]
    I, J = [], []
    for a, (ma, ta) in enumerate(zip(members, trees)):
        p = ta.query_pairs(2.0 * rmax[a] + gap, output_type="ndarray")
        I.append(ma[p[:, 0]])
        J.append(ma[p[:, 1]])
        for b in range(a + 1, len(members)):
            m = ta.sparse_distance_matrix(trees[b], rmax[a] + rmax[b] + gap, output_type="ndarray")
            I.append(ma[m["i"]])
            J.append(members[b][m["j"]])
    i, j = np.concatenate(I), np.concatenate(J)
    i, j = np.minimum(i, j), np.maximum(i, j)
    d = np.linalg.norm(pos[i] - pos[j], axis=1)
    hit = d < r[i] + r[j] + gap
    i, j, d = i[hit], j[hit], d[hit]
    order = np.lexsort((j, i))
    return i[order], j[order], d[order]


def touching_pairs_between(pos_a: np.ndarray, r_a: np.ndarray, pos_b: np.ndarray,
                           r_b: np.ndarray, *, gap: float = 0.0,
                           ratio: float = 2.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every pair (ball ``i`` of set a, ball ``j`` of set b) with distance ``< r_i + r_j + gap``.

    Both sets are searched by radius class (:func:`radius_classes`), so soil balls beside the
    small balls of small blocks query those at their own reach, not at the largest block ball's.

    Returns
    -------
    i, j : ndarray of int
        Indices into a and into b, sorted by ``(i, j)``.
    d : ndarray
        Centre distances.
    """
    pos_a, pos_b = np.asarray(pos_a, float), np.asarray(pos_b, float)
    r_a, r_b = np.asarray(r_a, float), np.asarray(r_b, float)
    if len(r_a) != len(pos_a) or len(r_b) != len(pos_b):
        raise ValueError("positions and radii must have the same length")
    if gap < 0:
        raise ValueError("gap must be >= 0")
    if len(r_a) == 0 or len(r_b) == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0)
    groups = []
    for p, r in ((pos_a, r_a), (pos_b, r_b)):
        cls = radius_classes(r, ratio)
        ms = [m for m in (np.flatnonzero(cls == c) for c in range(int(cls.max()) + 1)) if len(m)]
        groups.append([(m, cKDTree(p[m]), float(r[m].max())) for m in ms])
    I, J = [], []
    for ma, ta, ra in groups[0]:
        for mb, tb, rb in groups[1]:
            m = ta.sparse_distance_matrix(tb, ra + rb + gap, output_type="ndarray")
            I.append(ma[m["i"]])
            J.append(mb[m["j"]])
    i, j = np.concatenate(I), np.concatenate(J)
    d = np.linalg.norm(pos_a[i] - pos_b[j], axis=1)
    hit = d < r_a[i] + r_b[j] + gap
    i, j, d = i[hit], j[hit], d[hit]
    order = np.lexsort((j, i))
    return i[order], j[order], d[order]
