"""3D median filtering of a scan, in z-chunks on a few threads (memory-light)."""
from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor

import numpy as np

__all__ = ["median_filter_3d"]


def median_filter_3d(volume: np.ndarray, size: int = 3, *, threads: int | None = None,
                     chunk_slices: int = 32) -> np.ndarray:
    """Cubic 3D median filter, computed in overlapping z-chunks.

    Parameters
    ----------
    volume : ndarray, shape (Z, Y, X)
        Grey levels.
    size : int
        Edge of the cubic window in voxels (odd; 1 returns a copy).
    threads : int, optional
        Worker threads (scipy releases the GIL); default ``min(2, cpu count)``.
    chunk_slices : int
        Slices per chunk; each chunk reads ``size // 2`` extra slices each side,
        so the result equals ``scipy.ndimage.median_filter(volume, size)`` with
        ``mode='reflect'`` at the volume's faces.

    Returns
    -------
    ndarray
        Filtered volume, same shape and dtype.

    Notes
    -----
    Paper Section 2.1.2, Fig. 3a: a 3D median filter removes the noise before
    segmentation. A window of ``size`` voxels erases features thinner than
    ``size // 2 + 1`` voxels, so thin fractures need a small window.
    """
    from scipy import ndimage as ndi

    if volume.ndim != 3:
        raise ValueError(f"median_filter_3d needs a 3D volume, got shape {volume.shape}")
    if size < 1 or size % 2 == 0:
        raise ValueError(f"median size = {size}: must be an odd integer >= 1")
    if size == 1:
        return np.array(volume, copy=True)
    h = size // 2
    nz = volume.shape[0]
    out = np.empty_like(volume)
    starts = list(range(0, nz, chunk_slices))

    def work(z0: int) -> None:
        z1 = min(z0 + chunk_slices, nz)
        a0, a1 = max(z0 - h, 0), min(z1 + h, nz)
        res = ndi.median_filter(np.ascontiguousarray(volume[a0:a1]), size=size, mode="reflect")
        out[z0:z1] = res[z0 - a0:z0 - a0 + (z1 - z0)]

    n = threads or min(2, os.cpu_count() or 1)
    if n <= 1 or len(starts) == 1:
        for z0 in starts:
            work(z0)
    else:
        with ThreadPoolExecutor(n) as ex:
            list(ex.map(work, starts))
    return out
