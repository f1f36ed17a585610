"""Segmentation of a CT scan into individual blocks (Paper Section 2.1.2, Fig. 3a).

Steps: 3D median filter -> global threshold (Otsu or given) -> removal of the
container -> 26-connected components -> per component (in its bounding-box
crop): local half-way threshold, hole filling, distance transform in mm,
watershed from its maxima, merging of regions joined by a wide neck -> size
filter ``D >= d_thr``.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from srmyade.ct.container import container_mask
from srmyade.ct.denoise import median_filter_3d
from srmyade.ct.fractures import voxel_extents_mm
from srmyade.ct.io import check_spacing
from srmyade.ct.threshold import halfway_level, otsu_threshold
from srmyade.errors import InputError
from srmyade.progress import get_logger, progress

__all__ = ["Segmentation", "segment_blocks", "split_touching"]

_LOG = get_logger("ct")
_FULL = np.ones((3, 3, 3), bool)


@dataclass
class Segmentation:
    """Result of :func:`segment_blocks`.

    Attributes
    ----------
    labels : int32 ndarray (Z, Y, X)
        0 = matrix/background/container, k = block k (1-based; fracture voids are 0).
    spacing_mm : tuple
        Voxel size Z, Y, X in mm.
    threshold : float
        Global grey-level threshold used for the first segmentation.
    blocks : list of dict
        Per block (index k-1): ``label``, ``bbox`` (z0, z1, y0, y1, x0, x1), ``threshold_local``,
        ``n_voxels``, ``lb_voxel_mm`` (screening size), ``component`` (first-pass component),
        ``split_from`` (number of blocks its component was split into).
    stats : dict
        Counts (components, split, too small), container found, timings per stage.
    """

    labels: np.ndarray
    spacing_mm: tuple
    threshold: float
    blocks: list = field(default_factory=list)
    stats: dict = field(default_factory=dict)


def _box_size(radius_mm: float, spacing: np.ndarray) -> tuple[int, int, int]:
    return tuple(int(2 * max(1, round(radius_mm / s)) + 1) for s in spacing)  # type: ignore[return-value]


def split_touching(filled: np.ndarray, spacing_mm: Sequence[float], *, min_distance_mm: float = 5.0,
                   merge_ratio: float = 0.8, min_peak_mm: float = 1.0) -> tuple[np.ndarray, int]:
    """Split a binary object into touching bodies by a watershed of its distance map.

    Parameters
    ----------
    filled : bool ndarray (Z, Y, X)
        One connected object (holes filled).
    spacing_mm : 3 floats
        Voxel size Z, Y, X in mm: the distance transform is physical (anisotropic).
    min_distance_mm : float
        Seeds are maxima of the distance map over a box of this half-width (mm).
    merge_ratio : float
        Two neighbouring regions are merged when the distance value on their
        common boundary (the neck) is at least this fraction of the smaller of
        their two peak values: a wide neck means one body, a narrow one two.
    min_peak_mm : float
        Seeds with a distance value below this are ignored.

    Returns
    -------
    regions : int32 ndarray
        0 outside, 1..n the bodies.
    n : int
        Number of bodies.

    Notes
    -----
    Paper Fig. 3a: "watershed-based separation" of touching blocks. The
    distance is ``scipy.ndimage.distance_transform_edt(..., sampling=spacing)``
    so anisotropic voxels (0.6 x 0.45 x 0.45 mm) do not bias the split.
    """
    from scipy import ndimage as ndi
    from skimage.segmentation import watershed

    sp = np.asarray(spacing_mm, float)
    edt = ndi.distance_transform_edt(filled, sampling=sp).astype(np.float32)
    peak = ndi.maximum_filter(edt, size=_box_size(min_distance_mm, sp), mode="constant")
    seeds = (edt >= peak) & filled & (edt >= min_peak_mm)
    markers, n = ndi.label(seeds, structure=_FULL)
    if n <= 1:
        return filled.astype(np.int32), int(filled.any())
    regions = watershed(-edt, markers, mask=filled).astype(np.int32)
    regions, n = _merge_wide_necks(regions, edt, n, merge_ratio)
    if n > 1:
        regions = _cut_at_contact_planes(regions, filled, sp, n)
    return regions, n


def _neck_values(regions: np.ndarray, edt: np.ndarray, n: int) -> dict[tuple[int, int], float]:
    """Largest distance value on the common boundary of each pair of touching regions."""
    necks: dict[tuple[int, int], float] = {}
    for ax in range(3):
        a = np.moveaxis(regions, ax, 0)
        e = np.moveaxis(edt, ax, 0)
        la, lb = a[:-1], a[1:]
        sel = (la != lb) & (la > 0) & (lb > 0)
        if not sel.any():
            continue
        pa, pb = la[sel], lb[sel]
        val = np.minimum(e[:-1][sel], e[1:][sel])
        key = np.minimum(pa, pb).astype(np.int64) * (n + 1) + np.maximum(pa, pb)
        order = np.argsort(key)
        key, val = key[order], val[order]
        uniq, start = np.unique(key, return_index=True)
        mx = np.maximum.reduceat(val, start)
        for k, v in zip(uniq.tolist(), mx.tolist()):
            pair = (k // (n + 1), k % (n + 1))
            necks[pair] = max(necks.get(pair, 0.0), v)
    return necks


def _cut_at_contact_planes(regions: np.ndarray, filled: np.ndarray, sp: np.ndarray, n: int) -> np.ndarray:
    """Move the boundary of each touching pair onto the plane of their contact rim.

    The watershed of the distance map bends the boundary of a small block
    pressed on a big one into the small one. The rim where the two surfaces
    meet (surface voxels of one region next to the other) is nearly planar for
    convex bodies; voxels of the pair within 1.5 rim radii of its centre are
    re-assigned by the side of the rim's best-fit plane.
    """
    from scipy import ndimage as ndi

    pairs = _neck_values(regions, np.ones(regions.shape, np.float32), n)
    if not pairs:
        return regions
    surface = filled & ~ndi.binary_erosion(filled, structure=_FULL)
    out = regions.copy()
    boxes = ndi.find_objects(regions)
    for (i, j) in pairs:
        bi, bj = boxes[i - 1], boxes[j - 1]
        box = tuple(slice(max(min(a.start, b.start) - 1, 0), max(a.stop, b.stop) + 1) for a, b in zip(bi, bj))
        _cut_pair(out, regions, surface, box, i, j, sp)
    return out


def _cut_pair(out, regions, surface, box, i, j, sp) -> None:
    """Re-assign the voxels of regions i, j near their contact rim by the rim plane (in place)."""
    from scipy import ndimage as ndi

    regions, surface = regions[box], surface[box]
    view = out[box]
    ri, rj = regions == i, regions == j
    rim = surface & ((ri & ndi.binary_dilation(rj, structure=_FULL)) |
                     (rj & ndi.binary_dilation(ri, structure=_FULL)))
    pts = np.argwhere(rim) * sp
    if len(pts) < 12:
        return
    c = pts.mean(axis=0)
    w, v = np.linalg.eigh(np.cov((pts - c).T))
    if w[0] > 0.25 * w[1]:  # not planar: keep the watershed boundary
        return
    normal = v[:, 0]
    cj = np.argwhere(rj).mean(axis=0) * sp
    if np.dot(cj - c, normal) < 0:
        normal = -normal
    rho = 1.5 * np.sqrt(((pts - c) ** 2).sum(axis=1)).max()
    idx = np.argwhere(ri | rj)
    x = idx * sp
    near = ((x - c) ** 2).sum(axis=1) <= rho * rho
    side = (x - c) @ normal > 0
    sel = idx[near]
    view[tuple(sel.T)] = np.where(side[near], j, i)
    for lab_id, other in ((i, j), (j, i)):
        parts, m = ndi.label(view == lab_id, structure=_FULL)
        if m > 1:
            sizes = np.bincount(parts.ravel())[1:]
            view[(parts > 0) & (parts != int(np.argmax(sizes)) + 1)] = other


def _merge_wide_necks(regions: np.ndarray, edt: np.ndarray, n: int, ratio: float) -> tuple[np.ndarray, int]:
    """Greedy merge of neighbouring watershed regions with a neck/peak ratio >= ``ratio``."""
    from scipy import ndimage as ndi

    peaks = np.zeros(n + 1, np.float64)
    peaks[1:] = ndi.maximum(edt, regions, index=np.arange(1, n + 1))
    necks = _neck_values(regions, edt, n)
    parent = list(range(n + 1))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    while True:
        best, best_pair = -1.0, None
        for (i, j), v in necks.items():
            r = v / max(min(peaks[i], peaks[j]), 1e-12)
            if r >= ratio and r > best:
                best, best_pair = r, (i, j)
        if best_pair is None:
            break
        i, j = best_pair
        parent[j] = i
        peaks[i] = max(peaks[i], peaks[j])
        merged: dict[tuple[int, int], float] = {}
        for (a, b), v in necks.items():
            a2, b2 = find(a), find(b)
            if a2 == b2:
                continue
            key2 = (min(a2, b2), max(a2, b2))
            merged[key2] = max(merged.get(key2, 0.0), v)
        necks = merged
    roots = np.array([find(i) for i in range(n + 1)])
    uniq = np.unique(roots[1:])
    remap = np.zeros(n + 1, np.int32)
    for new, r in enumerate(uniq, start=1):
        remap[roots == r] = new
    remap[0] = 0
    return remap[regions], len(uniq)


def _refine_halfway(grey: np.ndarray, obj: np.ndarray, exclude: np.ndarray, footprint: np.ndarray | None,
                    fallback: float) -> tuple[np.ndarray, float]:
    """Re-threshold one object at the half-way level of its own interior and surroundings.

    The object may grow by one voxel or shrink; voxels in ``exclude`` (other
    objects) and the container ``footprint`` are never taken.
    """
    from scipy import ndimage as ndi

    inner = ndi.binary_erosion(obj, iterations=2)
    near = ndi.binary_dilation(obj, iterations=1) & ~exclude
    shell = ndi.binary_dilation(near, iterations=2) & ~ndi.binary_dilation(obj, iterations=1) & ~exclude
    if footprint is not None:
        shell &= ~footprint
        near &= ~footprint
    level = halfway_level(grey, inner if inner.any() else obj, shell)
    if level is None:
        return obj, fallback
    return near & (grey >= level), level


def segment_blocks(volume: np.ndarray, spacing_mm: Sequence[float], *, median_size: int = 3,
                   threshold: float | None = None, min_block_size_mm: float = 10.0,
                   watershed_min_distance_mm: float = 5.0, watershed_merge_ratio: float = 0.8,
                   remove_container: bool = True, local_threshold: bool = True,
                   threads: int | None = None) -> Segmentation:
    """Segment a CT scan into labelled blocks.

    Parameters
    ----------
    volume : ndarray (Z, Y, X)
        Grey levels, rock brighter than the matrix/foam.
    spacing_mm : 3 floats
        Voxel size Z, Y, X in mm.
    median_size : int
        Edge of the 3D median filter (odd; 1 = none).
    threshold : float, optional
        Grey-level threshold; None: Otsu, refined per block at the half-way level.
    min_block_size_mm : float
        ``d_thr``: bodies whose intermediate principal extent (D = l_b) is
        smaller are matrix, not blocks (paper: 10 mm).
    watershed_min_distance_mm, watershed_merge_ratio : float
        See :func:`split_touching`.
    remove_container : bool
        Find and clear a ring-shaped container wall (PVC pipe).
    local_threshold : bool
        Refine each block at the half-way level between its interior and its
        surroundings (only when ``threshold`` is None).
    threads : int, optional
        Threads of the median filter.

    Returns
    -------
    Segmentation

    Raises
    ------
    InputError
        Uniform, empty (nothing above the threshold) or all-solid scans, and
        scans that are not 3D.
    """
    from scipy import ndimage as ndi

    vol = np.asarray(volume)
    if vol.ndim != 3:
        raise InputError(f"the scan must be 3D (Z, Y, X), got shape {vol.shape}")
    if min(vol.shape) < 3:
        raise InputError(f"the scan is too thin to segment: shape {vol.shape}; needs >= 3 voxels per axis")
    sp = np.asarray(check_spacing(spacing_mm), float)
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    grey = median_filter_3d(vol, median_size, threads=threads)
    timings["median_s"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    if threshold is None:
        try:
            thr = otsu_threshold(grey)
        except ValueError as exc:
            raise InputError(f"the scan is uniform after filtering: {exc}; check the file holds a CT scan") from None
    else:
        thr = float(threshold)
    solid = grey > thr
    frac = float(solid.mean())
    if frac == 0.0:
        raise InputError(f"no voxel reaches the threshold {thr:g} (max grey {grey.max()}); the scan is empty "
                         "or --threshold is too high")
    if frac > 0.98:
        raise InputError(f"{100 * frac:.1f} % of the voxels are solid at threshold {thr:g}: the scan is all "
                         "solid (no blocks to separate); crop it or pass a higher --threshold")
    timings["threshold_s"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    footprint = container_mask(solid) if remove_container else None
    if footprint is not None:
        solid[:, footprint] = False
    timings["container_s"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    comp, ncomp = ndi.label(solid, structure=_FULL)
    del solid
    objects = ndi.find_objects(comp)
    timings["label_s"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    labels = np.zeros(vol.shape, np.int32)
    blocks: list[dict] = []
    n_small = n_split = 0
    margin = 3
    dthr = float(min_block_size_mm)
    min_vox = 27
    for ci, sl in enumerate(progress(objects, desc="ct: blocks", unit="comp"), start=1):
        if sl is None:
            continue
        ext_bbox = np.array([s.stop - s.start for s in sl]) * sp
        if np.sqrt(3.0) * ext_bbox.max() < dthr:
            n_small += 1
            continue
        lo = [max(s.start - margin, 0) for s in sl]
        hi = [min(s.stop + margin, n) for s, n in zip(sl, vol.shape)]
        csl = tuple(slice(a, b) for a, b in zip(lo, hi))
        clab = comp[csl]
        obj = clab == ci
        if int(obj.sum()) < min_vox:
            n_small += 1
            continue
        others = (clab > 0) & ~obj
        cgrey = grey[csl]
        fp_crop = footprint[csl[1], csl[2]][None] if footprint is not None else None
        refine = threshold is None and local_threshold
        t_loc = thr
        if refine:
            obj, t_loc = _refine_halfway(cgrey, obj, others, fp_crop, thr)
        filled = ndi.binary_fill_holes(obj)
        regions, nreg = split_touching(filled, sp, min_distance_mm=watershed_min_distance_mm,
                                       merge_ratio=watershed_merge_ratio, min_peak_mm=max(0.1 * dthr, float(sp.min())))
        if nreg > 1:
            n_split += 1
        for r in range(1, nreg + 1):
            body = regions == r
            solid_body, t_body = body & obj, t_loc
            if refine and nreg > 1:
                # each block of a split pair at its own half-way level (their rock may differ)
                solid_body, t_body = _refine_halfway(cgrey, solid_body, others | ((regions > 0) & ~body),
                                                     fp_crop, t_loc)
                body = ndi.binary_fill_holes(solid_body)
            coords = np.argwhere(body)
            if len(coords) < min_vox:
                n_small += 1
                continue
            ext, _ax = voxel_extents_mm(coords, sp)
            if ext[1] < dthr:
                n_small += 1
                continue
            k = len(blocks) + 1
            view = labels[csl]
            view[solid_body] = k
            mn, mx = coords.min(axis=0) + lo, coords.max(axis=0) + lo + 1
            blocks.append({"label": k,
                           "bbox": [int(mn[0]), int(mx[0]), int(mn[1]), int(mx[1]), int(mn[2]), int(mx[2])],
                           "threshold_local": float(t_body), "n_voxels": int(solid_body.sum()),
                           "n_voxels_filled": int(len(coords)), "lb_voxel_mm": float(ext[1]),
                           "component": ci, "split_from": nreg})
    timings["split_s"] = time.perf_counter() - t0
    stats = {"n_components": int(ncomp), "n_components_split": n_split, "n_too_small": n_small,
             "n_blocks": len(blocks), "container_found": footprint is not None,
             "solid_fraction": frac, "timings_s": timings}
    _LOG.info("ct: %d components, %d blocks (%d split, %d below d_thr)", ncomp, len(blocks), n_split, n_small)
    return Segmentation(labels=labels, spacing_mm=tuple(float(s) for s in sp), threshold=float(thr),
                        blocks=blocks, stats=stats)
