"""Finding and removing a cylindrical container (PVC pipe) from a binary scan."""
from __future__ import annotations

import numpy as np

__all__ = ["container_mask"]


def container_mask(solid: np.ndarray, *, column_fraction: float = 0.9, min_ring_fill: float = 3.0,
                   dilate: int = 2) -> np.ndarray | None:
    """2D (Y, X) footprint of a container wall, or None when there is none.

    Parameters
    ----------
    solid : bool ndarray, shape (Z, Y, X)
        Thresholded scan.
    column_fraction : float
        A (y, x) column belongs to the wall when it is solid in at least this
        fraction of the slices: a pipe wall runs through the whole scan, blocks
        (shorter than the scan) do not.
    min_ring_fill : float
        The wall must enclose a region: its hole-filled area must exceed its own
        area by this factor (a ring), else there is no container.
    dilate : int
        Pixels added around the wall footprint (partial-volume rim).

    Returns
    -------
    bool ndarray, shape (Y, X), or None
        Footprint of the wall and everything outside it (to be cleared in every
        slice), or None when no ring-shaped wall is found.

    Notes
    -----
    The paper scanned blocks in PVC pipes filled with foam (Section 2.1.2).
    Foam is below the threshold; the wall is removed with this footprint.
    """
    from scipy import ndimage as ndi

    if solid.ndim != 3:
        raise ValueError(f"container_mask needs a 3D mask, got shape {solid.shape}")
    frac = solid.mean(axis=0, dtype=np.float32)
    wall = frac >= column_fraction
    if not wall.any():
        return None
    lab, n = ndi.label(wall, structure=np.ones((3, 3), bool))
    sizes = ndi.sum_labels(wall, lab, index=np.arange(1, n + 1))
    ring = lab == (int(np.argmax(sizes)) + 1)
    filled = ndi.binary_fill_holes(ring)
    if filled.sum() < min_ring_fill * ring.sum():
        return None
    inside = filled & ~ring
    inside = ndi.binary_erosion(inside, iterations=dilate)
    return ~inside
