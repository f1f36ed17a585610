"""Fractures of one block: the voids its surface encloses."""
from __future__ import annotations

from typing import Sequence

import numpy as np

__all__ = ["block_voids", "voxel_extents_mm"]


def voxel_extents_mm(coords_vox: np.ndarray, spacing_mm: Sequence[float], *, max_points: int = 200_000
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Principal extents (mm, descending) of a voxel set, and its principal axes.

    Parameters
    ----------
    coords_vox : ndarray, shape (N, 3)
        Voxel indices (z, y, x).
    spacing_mm : 3 floats
        Voxel size Z, Y, X.
    max_points : int
        The axes are computed from at most this many voxels (a regular subsample).

    Returns
    -------
    extents : ndarray (3,)
        Lengths along the principal axes (long, intermediate, short), in mm:
        the spread of the voxel centres plus the voxel's own length along the axis.
    axes : ndarray (3, 3)
        Rows = unit axes in (z, y, x) order.

    Notes
    -----
    Used only to screen objects by size before meshing (``d_thr``, the minimum
    fracture size); the reported descriptors are computed on the meshes by
    :mod:`srmyade.morphology`.
    """
    pts = np.asarray(coords_vox, dtype=np.float64) * np.asarray(spacing_mm, dtype=np.float64)
    if len(pts) == 0:
        return np.zeros(3), np.eye(3)
    sub = pts[:: max(1, len(pts) // max_points)]
    c = sub.mean(axis=0)
    if len(sub) < 2:
        axes = np.eye(3)
    else:
        w, v = np.linalg.eigh(np.cov((sub - c).T))
        axes = v[:, ::-1].T
    proj = (pts - c) @ axes.T
    ext = proj.max(axis=0) - proj.min(axis=0) + np.abs(axes) @ np.asarray(spacing_mm, dtype=np.float64)
    order = np.argsort(ext)[::-1]
    return ext[order], axes[order]


def block_voids(block: np.ndarray, spacing_mm: Sequence[float], *, min_voxels: int = 8,
                min_size_mm: float = 0.0) -> tuple[np.ndarray, list[dict]]:
    """Label the voids enclosed by a block (its internal fractures).

    Parameters
    ----------
    block : bool ndarray, shape (Z, Y, X)
        The block's solid voxels in a crop with at least one empty voxel all round.
    spacing_mm : 3 floats
        Voxel size Z, Y, X in mm.
    min_voxels : int
        Smaller voids are ignored (noise).
    min_size_mm : float
        Voids whose long principal extent is below this are ignored (paper: 0.8 mm).

    Returns
    -------
    voids : int32 ndarray
        0 outside voids, 1..m the fractures kept (ordered by decreasing volume).
    info : list of dict
        Per fracture: ``n_voxels``, ``extents_mm`` (long, intermediate, short).

    Notes
    -----
    Paper Section 2.1.2: "The CT images of the fractures were obtained by
    inverting the binary CT images and removing the connected component
    representing the background, characterised by the highest number of voxels."
    Here the inverted mask is labelled with 6-connectivity (the complement of
    the blocks' 26-connectivity, so a void linked to the outside by a corner
    only is still enclosed), the largest component and every component touching
    the crop border are background, and the rest are labelled 26-connected.
    """
    from scipy import ndimage as ndi

    block = np.asarray(block, dtype=bool)
    if block.ndim != 3:
        raise ValueError(f"block_voids needs a 3D mask, got shape {block.shape}")
    inv = np.pad(~block, 1, constant_values=True)
    lab, n = ndi.label(inv)
    empty = np.zeros(block.shape, np.int32)
    if n <= 1:
        return empty, []
    sizes = np.bincount(lab.ravel(), minlength=n + 1)
    border = np.unique(np.concatenate([lab[0].ravel(), lab[-1].ravel(), lab[:, 0].ravel(), lab[:, -1].ravel(),
                                       lab[:, :, 0].ravel(), lab[:, :, -1].ravel()]))
    background = set(border.tolist()) | {int(np.argmax(sizes[1:]) + 1)}
    keep = np.ones(n + 1, bool)
    keep[0] = False
    keep[list(background)] = False
    cavities = keep[lab][1:-1, 1:-1, 1:-1]
    if not cavities.any():
        return empty, []
    vlab, m = ndi.label(cavities, structure=np.ones((3, 3, 3), bool))
    objs = ndi.find_objects(vlab)
    kept = []
    for i, sl in enumerate(objs, start=1):
        sub = vlab[sl] == i
        nvox = int(sub.sum())
        if nvox < min_voxels:
            continue
        coords = np.argwhere(sub) + np.array([s.start for s in sl])
        ext, _ax = voxel_extents_mm(coords, spacing_mm)
        if ext[0] < min_size_mm:
            continue
        kept.append((nvox, i, ext))
    kept.sort(key=lambda t: -t[0])
    remap = np.zeros(m + 1, np.int32)
    info = []
    for new, (nvox, old, ext) in enumerate(kept, start=1):
        remap[old] = new
        info.append({"n_voxels": nvox, "extents_mm": [float(e) for e in ext]})
    return remap[vlab], info
