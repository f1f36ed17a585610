"""Fracture voids: oriented cuboids, and the ball and bond tests against them.

A fracture is a cuboid ``(center (3,), half_extents (3,), rotation (3, 3))`` whose rotation
columns are its long, intermediate and short axes in the block frame (the ``generated.npz``
convention); a point ``x`` has local coordinates ``R^T (x - c)``.
"""
from __future__ import annotations

import numpy as np

__all__ = ["as_fractures", "balls_in_voids", "segments_cross_voids"]


def as_fractures(fractures) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Normalise ``fractures`` (None, or an iterable of (center, half_extents, rotation))."""
    out = []
    for k, fr in enumerate(fractures or ()):
        c, h, R = (np.asarray(a, float) for a in fr)
        if c.shape != (3,) or h.shape != (3,) or R.shape != (3, 3):
            raise ValueError(f"fracture {k}: need center (3,), half_extents (3,), rotation (3, 3); "
                             f"got shapes {c.shape}, {h.shape}, {R.shape}")
        if np.any(h <= 0):
            raise ValueError(f"fracture {k}: half extents must be > 0, got {h}")
        out.append((c, h, R))
    return out


def balls_in_voids(pos: np.ndarray, radius: np.ndarray, fractures) -> np.ndarray:
    """True for balls whose sphere meets any fracture cuboid (centre inside or cutting it).

    Notes
    -----
    Exact sphere-box test: the distance from the centre to the box (in the box frame,
    ``|max(|q| - h, 0)|``) is below the radius.
    """
    hit = np.zeros(len(pos), bool)
    for c, h, R in as_fractures(fractures):
        q = (pos - c) @ R
        d = np.linalg.norm(np.maximum(np.abs(q) - h, 0.0), axis=1)
        hit |= d < radius
    return hit


def segments_cross_voids(a: np.ndarray, b: np.ndarray, fractures) -> np.ndarray:
    """True for segments ``a[k] -> b[k]`` that pass through any fracture cuboid (slab test)."""
    cross = np.zeros(len(a), bool)
    for c, h, R in as_fractures(fractures):
        p0 = (a - c) @ R
        dv = (b - a) @ R
        t0 = np.zeros(len(a))
        t1 = np.ones(len(a))
        for k in range(3):
            d = dv[:, k]
            small = np.abs(d) < 1e-300
            with np.errstate(divide="ignore", invalid="ignore"):
                ta = (-h[k] - p0[:, k]) / d
                tb = (h[k] - p0[:, k]) / d
            lo = np.where(small, np.where(np.abs(p0[:, k]) <= h[k], -np.inf, np.inf), np.minimum(ta, tb))
            hi = np.where(small, np.where(np.abs(p0[:, k]) <= h[k], np.inf, -np.inf), np.maximum(ta, tb))
            t0 = np.maximum(t0, lo)
            t1 = np.minimum(t1, hi)
        cross |= t0 <= t1
    return cross
