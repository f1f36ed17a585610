"""Fracture voids: oriented cuboids, and the ball and bond tests against them.

A fracture is a cuboid ``(center (3,), half_extents (3,), rotation (3, 3))`` whose rotation
columns are its long, intermediate and short axes in the block frame (the ``generated.npz``
convention); a point ``x`` has local coordinates ``R^T (x - c)``.
"""
from __future__ import annotations

import numpy as np

__all__ = ["as_fractures", "balls_in_voids", "segments_cross_voids", "grown_half_extents", "VOID_RULES"]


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


VOID_RULES = ("touch", "centre", "volume")


def grown_half_extents(half: np.ndarray, solid_fraction: float) -> np.ndarray:
    """Half extents grown by one margin ``delta`` on every side so that the grown cuboid's volume
    times ``solid_fraction`` equals the cuboid's volume: prod(h + delta) = prod(h) / phi_s.

    The balls whose centres fall inside the grown cuboid then hold, on average, the cuboid's own
    volume (a uniform packing of solid fraction phi_s puts phi_s of any region's volume in the
    balls centred in it).
    """
    h = np.asarray(half, float)
    if not 0 < solid_fraction <= 1:
        raise ValueError(f"solid fraction {solid_fraction}: must be in (0, 1]")
    target = float(np.prod(h)) / solid_fraction
    lo, hi = 0.0, float(np.cbrt(target))  # prod(h + hi) >= hi^3 = target
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if np.prod(h + mid) < target else (lo, mid)
    return h + 0.5 * (lo + hi)


def balls_in_voids(pos: np.ndarray, radius: np.ndarray, fractures, rule: str = "touch",
                   solid_fraction: float = 0.65) -> np.ndarray:
    """True for the balls a fracture cuboid removes.

    Parameters
    ----------
    rule : {"touch", "centre", "volume"}
        ``touch``: every sphere that meets a cuboid (centre inside or cutting it; removes about
        three times the cuboid's volume at D/20); ``centre``: the centre lies inside the cuboid
        (the paper's "balls generated without the position occupied by the fractures"; removes
        about phi_s times its volume); ``volume``: the centre lies inside the cuboid grown by
        :func:`grown_half_extents` (removes the cuboid's volume on average).
    solid_fraction : float
        Solid fraction of the packing, for ``volume``.

    Notes
    -----
    Exact sphere-box test: the distance from the centre to the box (in the box frame,
    ``|max(|q| - h, 0)|``) is below the radius (``touch``) or zero (``centre``, ``volume``).
    """
    if rule not in VOID_RULES:
        raise ValueError(f"void rule {rule!r}: use one of {', '.join(VOID_RULES)}")
    hit = np.zeros(len(pos), bool)
    for c, h, R in as_fractures(fractures):
        q = (pos - c) @ R
        if rule == "touch":
            hit |= np.linalg.norm(np.maximum(np.abs(q) - h, 0.0), axis=1) < radius
        else:
            g = h if rule == "centre" else grown_half_extents(h, solid_fraction)
            hit |= np.all(np.abs(q) <= g, axis=1)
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
