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

__all__ = ["radius_classes", "radius_index", "touching_pairs", "touching_pairs_between"]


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


def radius_index(pos: np.ndarray, radius: np.ndarray, ratio: float = 2.0) -> list:
    """The radius classes of a ball set with a k-d tree each: ``[(members, tree, r_max), ...]``
    (empty classes left out), for repeated :func:`touching_pairs_between` queries."""
    pos, r = np.asarray(pos, float), np.asarray(radius, float)
    if len(r) == 0:
        return []
    cls = radius_classes(r, ratio)
    order = np.argsort(cls, kind="stable")
    bounds = np.searchsorted(cls[order], np.arange(int(cls.max()) + 2))
    out = []
    for c in range(int(cls.max()) + 1):
        m = order[bounds[c]:bounds[c + 1]]
        if len(m):
            out.append((m, cKDTree(pos[m]), float(r[m].max())))
    return out


def _keep_touching(out: tuple, i, j, pos_a, r_a, pos_b, r_b, gap: float) -> None:
    """Append the candidates ``(i of a, j of b)`` closer than ``r_i + r_j + gap`` to the lists
    ``out = (I, J, D)``: filtered per class pair, so the candidates never all sit in memory."""
    d = np.linalg.norm(pos_a[i] - pos_b[j], axis=1)
    hit = d < r_a[i] + r_b[j] + gap
    for lst, v in zip(out, (i, j, d)):
        lst.append(v[hit])


def _sorted(i: np.ndarray, j: np.ndarray, d: np.ndarray):
    if not len(i):
        return np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0)
    i, j, d = np.concatenate(i), np.concatenate(j), np.concatenate(d)
    order = np.lexsort((j, i))
    return i[order].astype(np.int64), j[order].astype(np.int64), d[order]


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
    groups = radius_index(pos, r, ratio)
    out: tuple = ([], [], [])

    def keep(i, j):
        _keep_touching(out, np.minimum(i, j), np.maximum(i, j), pos, r, pos, r, gap)

    for a, (ma, ta, ra) in enumerate(groups):
        p = ta.query_pairs(2.0 * ra + gap, output_type="ndarray")
        keep(ma[p[:, 0]], ma[p[:, 1]])
        for mb, tb, rb in groups[a + 1:]:
            m = ta.sparse_distance_matrix(tb, ra + rb + gap, output_type="ndarray")
            keep(ma[m["i"]], mb[m["j"]])
    return _sorted(*out)


def touching_pairs_between(pos_a: np.ndarray, r_a: np.ndarray, pos_b: np.ndarray,
                           r_b: np.ndarray, *, gap: float = 0.0, ratio: float = 2.0,
                           index_b: list | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every pair (ball ``i`` of set a, ball ``j`` of set b) with distance ``< r_i + r_j + gap``.

    Both sets are searched by radius class (:func:`radius_classes`), so soil balls beside the
    small balls of small blocks query those at their own reach, not at the largest block ball's.
    ``index_b`` (:func:`radius_index` of set b, same ``ratio``) saves rebuilding b's trees.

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
    ga = radius_index(pos_a, r_a, ratio)
    gb = radius_index(pos_b, r_b, ratio) if index_b is None else index_b
    out: tuple = ([], [], [])
    for ma, ta, ra in ga:
        for mb, tb, rb in gb:
            m = ta.sparse_distance_matrix(tb, ra + rb + gap, output_type="ndarray")
            _keep_touching(out, ma[m["i"]], mb[m["j"]], pos_a, r_a, pos_b, r_b, gap)
    return _sorted(*out)
