"""Fractures of one block: the voids its surface encloses, and thin (1-3 voxel) cracks.

Two tests, united: the enclosed-void test of the paper (:func:`block_voids`, the
inverted binary block minus its background) and a dark-sheet test on the grey
levels (:func:`thin_fracture_mask`, a Hessian plate filter) for cracks that the
threshold and the median filter lose; each fracture is then measured from its
void fraction (:func:`measure_fracture`), which keeps partial volumes.
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["block_voids", "voxel_extents_mm", "thin_fracture_mask", "measure_fracture", "block_fractures"]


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


def _hessian_dark_sheet(grey: np.ndarray, spacing_mm: Sequence[float], sigma_mm: float,
                        where: np.ndarray | None = None) -> np.ndarray:
    """Largest eigenvalue of the Gaussian-scale Hessian (grey / mm^2, scale-normalised by sigma^2).

    A dark sheet (a crack) has one large positive eigenvalue across it and two
    near zero along it; a bright bridge between two cracks has a negative one.
    Derivatives are taken in mm, so anisotropic voxels are handled.

    Parameters
    ----------
    grey : ndarray (Z, Y, X)
        Grey levels.
    spacing_mm : 3 floats
        Voxel size Z, Y, X in mm.
    sigma_mm : float
        Scale of the Gaussian derivatives.
    where : bool ndarray, optional
        Only these voxels are wanted: the derivatives are filtered in their
        bounding box padded by the filter radius (so the values are those of the
        whole crop) and the eigenvalues are computed there only.

    Returns
    -------
    ndarray
        float32, the eigenvalue; with ``where``, 1D over ``grey[where]`` (C order).
    """
    from scipy import ndimage as ndi

    sp = np.asarray(spacing_mm, float)
    sig = sigma_mm / sp
    box = tuple(slice(0, n) for n in grey.shape)
    if where is not None:
        if not where.any():
            return np.zeros(0, np.float32)
        idx = np.argwhere(where)
        rad = [int(4.0 * s + 0.5) for s in sig]   # gaussian_filter's truncate = 4
        box = tuple(slice(max(int(a) - r, 0), min(int(b) + 1 + r, n))
                    for a, b, r, n in zip(idx.min(axis=0), idx.max(axis=0), rad, grey.shape))
    g = grey[box].astype(np.float32)
    sel = where[box] if where is not None else np.ones(g.shape, bool)
    h = np.empty((int(np.count_nonzero(sel)), 3, 3), np.float32)
    for i in range(3):
        for j in range(i, 3):
            order = [0, 0, 0]
            order[i] += 1
            order[j] += 1
            d = ndi.gaussian_filter(g, sig, order=order, mode="nearest")[sel] / (sp[i] * sp[j])
            h[:, i, j] = d
            h[:, j, i] = d
    lam = np.linalg.eigvalsh(h)[:, -1] * (sigma_mm ** 2)
    return lam if where is not None else lam.reshape(grey.shape)


def thin_fracture_mask(grey: np.ndarray, solid: np.ndarray, spacing_mm: Sequence[float], *, rock_level: float,
                       void_level: float, sigma_mm: float | None = None, sheet_depth: float = 0.15,
                       void_depth: float = 0.5) -> np.ndarray:
    """Voxels of the fractures of one block, thin ones included.

    Parameters
    ----------
    grey : ndarray (Z, Y, X)
        Grey levels of the block's crop (unfiltered scan: a median would erase
        one-voxel cracks).
    solid : bool ndarray
        The block's mask (holes = enclosed voids) in the same crop.
    spacing_mm : 3 floats
        Voxel size Z, Y, X in mm.
    rock_level, void_level : float
        Grey levels of the block's rock and of an empty (air-filled) crack.
    sigma_mm : float, optional
        Scale of the Hessian; default 0.7 of the largest voxel size.
    sheet_depth : float
        A voxel is on a dark sheet when its largest Hessian eigenvalue is at
        least this fraction of the rock/void contrast (scale-normalised).
    void_depth : float
        A voxel is void when it is darker than ``void_level + (1 - void_depth) *
        contrast``: 0.5 is the half-way (partial-volume) level.

    Returns
    -------
    bool ndarray
        Void voxels (half-way test) or dark-sheet voxels, inside the filled block
        away from its surface (one voxel in).
    """
    from scipy import ndimage as ndi

    contrast = float(rock_level - void_level)
    inside = ndi.binary_erosion(ndi.binary_fill_holes(solid), iterations=2)
    if contrast <= 0 or not inside.any():
        return np.zeros(solid.shape, bool)
    sigma = 0.7 * float(np.max(spacing_mm)) if sigma_mm is None else sigma_mm
    halfway = rock_level - void_depth * contrast
    smooth = ndi.gaussian_filter(grey.astype(np.float32), sigma / np.asarray(spacing_mm, float), mode="nearest")
    dark = inside & (smooth < halfway)
    # the sheet test only where it can add a voxel: inside, darker than the rock, not void already
    sheet = inside & ~dark & (smooth < rock_level - 0.5 * sheet_depth * contrast)
    sheet[sheet] = _hessian_dark_sheet(grey, spacing_mm, sigma, where=sheet) >= sheet_depth * contrast
    return dark | sheet


def _plane_frame(pts: np.ndarray, weights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Weighted centroid and principal axes (rows: long, intermediate, normal) of points in mm."""
    w = np.clip(weights, 0.0, None)
    w = w / max(float(w.sum()), 1e-12)
    c = w @ pts
    d = pts - c
    _e, v = np.linalg.eigh((d * w[:, None]).T @ d)
    return c, v[:, ::-1].T


def measure_fracture(grey: np.ndarray, region: np.ndarray, spacing_mm: Sequence[float], *, rock_level: float,
                     void_level: float) -> dict:
    """Partial-volume measurement of one fracture: void volume, l_fa, l_fb, l_fc (mm).

    Parameters
    ----------
    grey : ndarray (Z, Y, X)
        Unfiltered grey levels of the crop.
    region : bool ndarray
        The fracture's voxels and a margin of rock around them (no other fracture).
    spacing_mm : 3 floats
        Voxel size Z, Y, X in mm.
    rock_level, void_level : float
        Grey levels of the block's rock and of an empty crack.

    Returns
    -------
    dict
        ``volume_mm3`` (sum of the void fraction ``(rock - grey) / (rock - void)``
        times the voxel volume), ``lfa_mm, lfb_mm, lfc_mm``, ``centroid_zyx_mm``,
        ``normal_zyx``.

    Notes
    -----
    Blur and partial volume keep the void fraction's integral: the column sum of
    the void fraction across the crack, projected on its plane, is the local
    aperture even for cracks thinner than a voxel. The projection (pixels of one
    largest voxel size) gives a thickness map; l_fc is its median over the
    pixels at least half as thick as its 90th percentile, and l_fa, l_fb are the
    extents of those pixels (the half-maximum edge, unbiased by the blur).
    """
    sp = np.asarray(spacing_mm, float)
    idx = np.argwhere(region)
    frac = (rock_level - grey[region].astype(np.float64)) / float(rock_level - void_level)
    pts = idx * sp
    c, axes = _plane_frame(pts, frac)
    vox = float(np.prod(sp))
    pix = float(sp.max())
    uv = (pts - c) @ axes[:2].T
    ij = np.floor(uv / pix).astype(np.int64)
    ij -= ij.min(axis=0)
    shape2 = tuple(ij.max(axis=0) + 1)
    tmap = np.zeros(shape2, np.float64)
    np.add.at(tmap, (ij[:, 0], ij[:, 1]), frac * vox / (pix * pix))
    ref = float(np.percentile(tmap[tmap > 0], 90)) if (tmap > 0).any() else 0.0
    core = tmap >= 0.5 * ref
    if not core.any():
        return {"volume_mm3": float(frac.sum() * vox), "lfa_mm": 0.0, "lfb_mm": 0.0, "lfc_mm": 0.0,
                "centroid_zyx_mm": c.tolist(), "normal_zyx": axes[2].tolist()}
    cij = np.argwhere(core).astype(float) * pix
    ext = cij.max(axis=0) - cij.min(axis=0) + pix
    return {"volume_mm3": float(frac.sum() * vox), "lfa_mm": float(max(ext)), "lfb_mm": float(min(ext)),
            "lfc_mm": float(np.median(tmap[core])), "centroid_zyx_mm": c.tolist(), "normal_zyx": axes[2].tolist()}


def block_fractures(grey: np.ndarray, solid: np.ndarray, spacing_mm: Sequence[float], *, void_level: float,
                    min_voxels: int = 8, min_size_mm: float = 0.0, sigma_mm: float | None = None,
                    sheet_depth: float = 0.15, margin_vox: int = 2) -> tuple[np.ndarray, list[dict]]:
    """Fractures of one block, thin ones included, with partial-volume measurements.

    Parameters
    ----------
    grey : ndarray (Z, Y, X)
        Unfiltered grey levels of the block's crop.
    solid : bool ndarray
        The block's thresholded mask in the crop (at least one empty voxel all round).
    spacing_mm : 3 floats
        Voxel size Z, Y, X in mm.
    void_level : float
        Grey level of an empty crack (air), e.g. :func:`srmyade.ct.threshold.void_level`.
    min_voxels : int
        Fractures with fewer detected voxels are ignored.
    min_size_mm : float
        Fractures whose measured l_fa is below this are ignored (paper: 0.8 mm).
    sigma_mm, sheet_depth : float
        See :func:`thin_fracture_mask`.
    margin_vox : int
        Rock margin (voxels) around each fracture over which its void fraction is summed.

    Returns
    -------
    labels : int32 ndarray
        0 outside fractures, 1..m (by decreasing void volume) on the detected voxels.
    info : list of dict
        Per fracture: ``n_voxels``, ``volume_mm3``, ``lfa_mm``, ``lfb_mm``, ``lfc_mm``,
        ``centroid_zyx_mm`` (in the crop), ``normal_zyx``, ``rock_level``.

    Notes
    -----
    The rock level is the median grey of the block eroded twice. Detected
    voxels are labelled 26-connected: two cracks with a rock bridge of two
    voxels or more stay apart (the bridge is a bright ridge: negative Hessian).
    """
    from scipy import ndimage as ndi
    from skimage.segmentation import expand_labels

    solid = np.asarray(solid, bool)
    inner = ndi.binary_erosion(solid, iterations=2)
    empty = np.zeros(solid.shape, np.int32)
    if not inner.any():
        return empty, []
    rock = float(np.median(grey[inner]))
    enclosed, _ = block_voids(solid, spacing_mm, min_voxels=1)
    mask = thin_fracture_mask(grey, solid, spacing_mm, rock_level=rock, void_level=void_level,
                              sigma_mm=sigma_mm, sheet_depth=sheet_depth) | (enclosed > 0)
    lab, n = ndi.label(mask, structure=np.ones((3, 3, 3), bool))
    if n == 0:
        return empty, []
    counts = np.bincount(lab.ravel(), minlength=n + 1)
    region = expand_labels(lab, margin_vox) * ndi.binary_fill_holes(solid)
    kept = []
    for i, sl in enumerate(ndi.find_objects(region), start=1):
        if sl is None or counts[i] < min_voxels:
            continue
        m = measure_fracture(grey[sl], region[sl] == i, spacing_mm, rock_level=rock, void_level=void_level)
        if m["lfa_mm"] < min_size_mm or m["volume_mm3"] <= 0:
            continue
        lo = np.array([s.start for s in sl]) * np.asarray(spacing_mm, float)
        m.update(n_voxels=int(counts[i]), rock_level=rock,
                 centroid_zyx_mm=(np.asarray(m["centroid_zyx_mm"]) + lo).tolist())
        kept.append((m["volume_mm3"], i, m))
    kept.sort(key=lambda t: -t[0])
    remap = np.zeros(n + 1, np.int32)
    for new, (_v, old, _m) in enumerate(kept, start=1):
        remap[old] = new
    return remap[lab], [m for _v, _i, m in kept]
