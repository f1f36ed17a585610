"""Grey-level thresholds: global Otsu and the local half-way level of one block."""
from __future__ import annotations

import numpy as np

__all__ = ["otsu_threshold", "halfway_level", "void_level"]


def otsu_threshold(volume: np.ndarray, *, max_samples: int = 4_000_000) -> float:
    """Otsu's threshold of a volume, computed on a regular subsample.

    Parameters
    ----------
    volume : ndarray
        Grey levels.
    max_samples : int
        At most this many voxels (a strided subsample) enter the histogram.

    Returns
    -------
    float
        The level separating the two classes of maximum between-class variance.

    Raises
    ------
    ValueError
        If the volume has a single grey level (nothing to separate).

    Notes
    -----
    Otsu (1979). Used for the first segmentation; each block is then refined at
    the half-way level between its own rock and surrounding grey levels
    (:func:`halfway_level`), which is unbiased for partial-volume edges.
    """
    from skimage.filters import threshold_otsu

    step = max(1, int(np.ceil((volume.size / max_samples) ** (1.0 / 3.0))))
    sample = np.asarray(volume[::step, ::step, ::step]).ravel()
    lo, hi = sample.min(), sample.max()
    if lo == hi:
        lo, hi = volume.min(), volume.max()
        if lo == hi:
            raise ValueError(f"the scan has a single grey level ({lo}); nothing to segment")
        sample = np.asarray(volume).ravel()
    nbins = 4096 if np.issubdtype(sample.dtype, np.integer) and hi - lo > 4096 else 256
    if np.issubdtype(sample.dtype, np.integer) and hi - lo <= 4096:
        nbins = int(hi - lo) + 1
    return float(threshold_otsu(sample, nbins=nbins))


def halfway_level(grey: np.ndarray, solid: np.ndarray, outside: np.ndarray) -> float | None:
    """Half-way grey level between a block's interior and its surroundings.

    Parameters
    ----------
    grey : ndarray
        Filtered grey levels of a crop.
    solid : bool ndarray
        Voxels deep inside the block (e.g. the mask eroded twice).
    outside : bool ndarray
        A shell of voxels just outside the block (other solids excluded).

    Returns
    -------
    float or None
        ``(median(grey[solid]) + median(grey[outside])) / 2``; None if either set is empty.

    Notes
    -----
    A blurred edge between two materials crosses the mean of their levels at
    the true boundary (partial volume), so this level gives unbiased volumes
    where a global Otsu level, pulled by air, foam and container, does not.
    """
    if not solid.any() or not outside.any():
        return None
    return 0.5 * (float(np.median(grey[solid])) + float(np.median(grey[outside])))


def void_level(volume: np.ndarray, threshold: float, *, max_samples: int = 4_000_000) -> float:
    """Grey level of empty space (air in cracks), from the dark part of a scan.

    Parameters
    ----------
    volume : ndarray
        Grey levels (unfiltered).
    threshold : float
        The solid/background threshold: only voxels below it are considered.
    max_samples : int
        At most this many voxels (a strided subsample) are used.

    Returns
    -------
    float
        The median of the darker Otsu class of the below-threshold voxels (air,
        when the scan holds air next to foam or matrix; else the darker half of
        the matrix, a slight over-estimate of the void level).
    """
    step = max(1, int(np.ceil((volume.size / max_samples) ** (1.0 / 3.0))))
    sample = np.asarray(volume[::step, ::step, ::step], dtype=np.float64).ravel()
    low = sample[sample < threshold]
    if low.size == 0:
        return float(sample.min())
    if low.min() == low.max():
        return float(low[0])
    cut = otsu_threshold(low.reshape(1, 1, -1), max_samples=max_samples)
    return float(np.median(low[low <= cut]))
