"""Vectorised point–triangle distance and generalised winding number."""
from __future__ import annotations

import numpy as np

__all__ = ["point_triangles_distance", "point_triangles_closest", "winding_number"]


def _segment_closest(p, a, b):
    ab = b - a
    t = np.einsum("...i,...i->...", p - a, ab) / np.maximum(np.einsum("...i,...i->...", ab, ab), 1e-300)
    q = a + np.clip(t, 0.0, 1.0)[..., None] * ab
    d = p - q
    return np.einsum("...i,...i->...", d, d), q


def point_triangles_closest(p: np.ndarray, tri: np.ndarray):
    """Exact distance (F,) and closest points (F,3) from one point (3,) to each triangle of (F,3,3)."""
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    n = np.cross(b - a, c - a)
    nn = np.maximum(np.einsum("ij,ij->i", n, n), 1e-300)
    h = np.einsum("ij,ij->i", p - a, n) / nn
    q = p - h[:, None] * n                                 # projection on the plane
    s0 = np.einsum("ij,ij->i", np.cross(b - a, q - a), n)
    s1 = np.einsum("ij,ij->i", np.cross(c - b, q - b), n)
    s2 = np.einsum("ij,ij->i", np.cross(a - c, q - c), n)
    inside = (s0 >= 0) & (s1 >= 0) & (s2 >= 0)
    best2, best = _segment_closest(p, a, b)
    for u, v in ((b, c), (c, a)):
        d2, qq = _segment_closest(p, u, v)
        take = d2 < best2
        best2 = np.where(take, d2, best2)
        best = np.where(take[:, None], qq, best)
    d2 = np.where(inside, h * h * nn, best2)
    closest = np.where(inside[:, None], q, best)
    return np.sqrt(d2), closest


def point_triangles_distance(p: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Exact Euclidean distance from one point (3,) to each triangle of (F,3,3)."""
    return point_triangles_closest(p, tri)[0]


def winding_number(points: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Generalised winding number of points (P,3) w.r.t. a closed surface (F,3,3).

    ≈ 1 inside, ≈ 0 outside a consistently outward-wound watertight mesh
    (Van Oosterom–Strackee solid angles summed over the triangles / 4π).
    """
    points = np.atleast_2d(points)
    out = np.empty(len(points))
    for i, p in enumerate(points):
        r = tri - p                                        # (F,3,3)
        la = np.linalg.norm(r, axis=2)                     # (F,3)
        a, b, c = r[:, 0], r[:, 1], r[:, 2]
        num = np.einsum("ij,ij->i", a, np.cross(b, c))
        den = (la[:, 0] * la[:, 1] * la[:, 2] + np.einsum("ij,ij->i", a, b) * la[:, 2]
               + np.einsum("ij,ij->i", a, c) * la[:, 1] + np.einsum("ij,ij->i", b, c) * la[:, 0])
        out[i] = np.sum(2.0 * np.arctan2(num, den)) / (4.0 * np.pi)
    return out
