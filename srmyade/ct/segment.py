"""Segmentation of a CT scan into individual blocks (Paper Section 2.1.2, Fig. 3a).

Steps: 3D median filter -> global threshold (Otsu or given) -> removal of the
container -> 26-connected components -> per component (in its bounding-box
crop): local half-way threshold, hole filling, distance transform in mm,
watershed from its maxima, merging of regions joined by a wide neck -> size
filter ``D >= d_thr``.
"""
from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from srmyade.ct.container import container_mask
from srmyade.ct.denoise import median_filter_3d
from srmyade.ct.fractures import voxel_extents_mm
from srmyade.ct.io import check_spacing
from srmyade.ct.threshold import halfway_level, otsu_threshold
from srmyade.errors import InputError
from srmyade.progress import get_logger, progress

__all__ = ["Segmentation", "segment_blocks", "split_touching", "hull_excess", "layout_warning"]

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
                   merge_ratio: float = 0.8, min_peak_mm: float = 1.0,
                   concavity: float | None = 0.05, seed_dynamic_mm: float | None = 1.0,
                   crease_depth_vox: float | None = 4.0, pair_excess: float | None = 0.0,
                   info: list | None = None, grey: np.ndarray | None = None,
                   level: float | None = None) -> tuple[np.ndarray, int]:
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
    concavity : float or None
        A wide-neck merge is refused when the union's convex-hull excess
        (:func:`hull_excess`) exceeds both parts' by more than this: two convex
        blocks pressed over a wide contact (a small block on a big one) stay
        apart. None: no test (neck ratio only).
    seed_dynamic_mm : float or None
        Also seed every maximum of the distance map that rises at least this much
        (mm) above the saddle to any higher one (h-maxima): the core of a small
        block pressed on a big one, which the box of ``min_distance_mm`` misses.
        None: box maxima only.
    crease_depth_vox : float or None
        A body left in one piece whose surface lies deeper than this (voxels)
        inside its convex hull is cut along the plane of that crease
        (:func:`_split_at_crease`). None: never.
    pair_excess : float or None
        The pressed-pair tests (``concavity``, ``seed_dynamic_mm``, ``crease_depth_vox``)
        run only when the object's :func:`hull_excess` exceeds this: a convex object
        (a single block scores below 0) cannot hold two convex blocks pressed
        together, and its split is the plain watershed with neck merging. None:
        always run them.
    info : list, optional
        Receives one dict per split pair: ``plane_area_mm2`` (contact voxel faces
        between the two bodies), ``volume_moved_mm3`` (voxels re-assigned by the
        contact plane), ``volumes_mm3`` of the two bodies and ``method``
        (``watershed`` or ``crease``).
    grey, level : ndarray (same shape as ``filled``) and float, optional
        The grey image and the level of the bodies' surface (their half-way
        threshold). With both, each contact plane is moved along its normal to
        the rim where the two bodies' sub-voxel surfaces cross
        (:func:`_surface_crossing_point`); without, the plane of the crease's
        gap is kept.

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
    hull = _SurfaceHull(filled, sp)
    maybe_pair = pair_excess is None or hull.excess() > pair_excess
    if seed_dynamic_mm is not None and maybe_pair:
        seeds |= _dynamic_maxima(edt, seed_dynamic_mm) & (edt >= min_peak_mm)
    markers, n = ndi.label(seeds, structure=_FULL)
    if n <= 1:
        regions = filled.astype(np.int32)
    else:
        regions = watershed(-edt, markers, mask=filled).astype(np.int32)
        veto = concavity is not None and maybe_pair
        regions, n = _merge_wide_necks(regions, edt, n, merge_ratio, sp if veto else None, concavity or 0.0)
    method = "watershed"
    if n == 1 and crease_depth_vox is not None and maybe_pair:
        regions, n = _split_at_crease(filled, sp, crease_depth_vox, hull, grey=grey, level=level)
        method = "crease"
    if n > 1:
        before = regions
        regions = _cut_at_contact_planes(regions, filled, sp, n, grey=grey, level=level)
        if info is not None:
            info.extend(_split_quality(before, regions, sp, n, method))
    return regions, int(n if filled.any() else 0)


def _split_quality(before: np.ndarray, after: np.ndarray, sp: np.ndarray, n: int, method: str) -> list[dict]:
    """Contact area, volume moved by the plane cut and body volumes of each touching pair."""
    vox = float(np.prod(sp))
    face = {0: sp[1] * sp[2], 1: sp[0] * sp[2], 2: sp[0] * sp[1]}
    vols = np.bincount(after.ravel(), minlength=n + 1) * vox
    area: dict[tuple[int, int], float] = {}
    for ax in range(3):
        a = np.moveaxis(after, ax, 0)
        la, lb = a[:-1], a[1:]
        sel = (la != lb) & (la > 0) & (lb > 0)
        for p, q in zip(la[sel].tolist(), lb[sel].tolist()):
            key = (min(p, q), max(p, q))
            area[key] = area.get(key, 0.0) + face[ax]
    out = []
    for (i, j), a_mm2 in sorted(area.items()):
        moved = np.count_nonzero((before != after) & ((after == i) | (after == j))) * vox
        out.append({"bodies": [int(i), int(j)], "method": method, "plane_area_mm2": round(float(a_mm2), 2),
                    "volume_moved_mm3": round(float(moved), 2),
                    "volumes_mm3": [round(float(vols[i]), 1), round(float(vols[j]), 1)]})
    return out


def _split_at_crease(filled: np.ndarray, sp: np.ndarray, depth_vox: float,
                     hull: _SurfaceHull | None = None, *, grey: np.ndarray | None = None,
                     level: float | None = None) -> tuple[np.ndarray, int]:
    """Split a waisted body with one distance-map seed along the plane of its crease.

    A small flat block pressed on a big one has no distance-map maximum of its
    own, but the union is not convex: its crease -- the surface voxels deepest
    inside the convex hull, deeper than ``depth_vox`` voxels (a convex block's
    surface is within about one voxel of its hull) -- rings the contact. The
    plane of the contact is that of the concave surface within 1.5 radii of the
    deepest ring (surface voxels >= 0.6 of the deepest; :func:`_concave_rim_plane`,
    on ``grey`` at ``level`` when given), else the crease's gap plane
    (:func:`_crease_plane`); the body is cut by it when both sides hold at least
    3 % of the volume. ``hull``: the object's :class:`_SurfaceHull`, if already built.
    """
    one = filled.astype(np.int32)
    hull = hull if hull is not None else _SurfaceHull(filled, sp)
    if hull.hull is None:
        return one, 1
    depth = hull.depths()
    if depth.max() < depth_vox * float(sp.max()):
        return one, 1
    ring = hull.points[depth >= 0.6 * depth.max()]
    plane = None
    if len(ring) >= 12:
        c = ring.mean(axis=0)
        plane = _concave_rim_plane(filled, sp, c, 1.5 * float(np.sqrt(((ring - c) ** 2).sum(axis=1)).max()),
                                   grey=grey, level=level)
    if plane is None:
        plane = _crease_plane(filled, sp, hull.points, depth)
    if plane is None:
        return one, 1
    c, normal = plane
    idx = np.argwhere(filled)
    side = (idx * sp - c) @ normal > 0
    if min(side.mean(), 1 - side.mean()) < 0.03:
        return one, 1
    out = np.zeros(filled.shape, np.int32)
    out[tuple(idx.T)] = np.where(side, 2, 1)
    return out, 2


def _crease_plane(filled: np.ndarray, sp: np.ndarray, surf: np.ndarray, depth: np.ndarray, *,
                  fractions: Sequence[float] = (0.6, 0.45, 0.3), iterations: int = 3,
                  converged_deg: float = 1.0) -> tuple[np.ndarray, np.ndarray] | None:
    """Plane of the contact of a pressed pair from its crease (centre, unit normal in mm), or None.

    Parameters
    ----------
    filled : bool ndarray
        The body.
    sp : ndarray (3,)
        Voxel size Z, Y, X in mm.
    surf, depth : ndarray
        Surface voxel centres (mm) and their depth inside the convex hull (mm).
    fractions : floats
        The crease ring is tried as the surface voxels at least this fraction of
        the deepest one, in turn.
    iterations : int
        Gap-plane refinements per ring (:func:`_crease_gap_plane`).
    converged_deg : float
        A refinement that turns the plane by less than this is converged.

    Returns
    -------
    (centre, normal) or None

    Notes
    -----
    The deepest surface voxels sit below the line where the two surfaces cross
    (on the flatter body's side), and on a boxy block pressed by a face they are
    not even planar (corners of the face are deep too). Their best-fit plane is
    only a start: it is moved to the wedge-shaped gap a closing fills in the
    crease, whose centroid lies on the crossing line (the contact of the
    phantom's ground truth), and that is repeated from the new plane until it
    turns by less than ``converged_deg``. If no ring converges, the first ring's
    plane is used when planar (``lambda_min < 0.25 lambda_mid``), refined once.
    """
    fallback = None
    for k, frac in enumerate(fractions):
        ring = surf[depth >= frac * depth.max()]
        if len(ring) < 12:
            continue
        c = ring.mean(axis=0)
        w, v = np.linalg.eigh(np.cov((ring - c).T))
        normal = v[:, 0]
        radius = 1.5 * float(np.sqrt(((ring - c) ** 2).sum(axis=1)).max())
        if k == 0 and w[0] <= 0.25 * w[1]:
            first = _crease_gap_plane(filled, sp, c, normal, radius)
            fallback = first if first is not None else (c, normal)
        plane = _iterate_gap_plane(filled, sp, c, normal, radius, iterations=iterations, converged_deg=converged_deg)
        if plane is not None:
            return plane
    return fallback


def _iterate_gap_plane(filled: np.ndarray, sp: np.ndarray, centre: np.ndarray, normal: np.ndarray,
                       radius_mm: float, *, iterations: int = 3,
                       converged_deg: float = 1.0) -> tuple[np.ndarray, np.ndarray] | None:
    """:func:`_crease_gap_plane` repeated from its own result until it turns by < ``converged_deg``.

    Returns the converged plane (centre, unit normal oriented like ``normal``) or None
    (no gap, not planar, or not converged in ``iterations``).
    """
    c, n = np.asarray(centre, float), np.asarray(normal, float)
    for _ in range(iterations):
        refined = _crease_gap_plane(filled, sp, c, n, radius_mm)
        if refined is None:
            return None
        turn = _normal_angle_deg(refined[1], n)
        c, n = refined
        if turn < converged_deg:
            return c, n
    return None


def _crease_gap_plane(filled: np.ndarray, sp: np.ndarray, centre: np.ndarray, normal: np.ndarray,
                      radius_mm: float, close_vox: float = 2.0) -> tuple[np.ndarray, np.ndarray] | None:
    """Best-fit plane of the gap a morphological closing fills in a crease (the two surfaces' crossing).

    Parameters
    ----------
    filled : bool ndarray
        The body.
    sp : ndarray (3,)
        Voxel size Z, Y, X in mm.
    centre, normal : ndarray (3,)
        First estimate of the crease plane (mm, unit normal).
    radius_mm : float
        Only the gap within this distance of ``centre`` (and within half of it
        from the plane) is used: the crease, not other concavities.
    close_vox : float
        Radius of the closing ball, in largest voxel sizes.

    Returns
    -------
    (centre, normal) or None
        The refined plane (normal oriented like ``normal``), or None when the gap
        holds fewer than 12 voxels or is not planar.

    Notes
    -----
    The gap is a wedge between the two surfaces whose bisector is nearly
    parallel to the plane, so its centroid lies on the crossing line, where the
    phantom's ground truth (and the watershed cut's rim) put the contact.
    """
    from scipy import ndimage as ndi

    r_mm = close_vox * float(sp.max())
    semi = r_mm / sp
    half = np.ceil(semi).astype(int)
    zz, yy, xx = np.ogrid[tuple(slice(-h, h + 1) for h in half)]
    ball = (zz / semi[0]) ** 2 + (yy / semi[1]) ** 2 + (xx / semi[2]) ** 2 <= 1.0
    reach = radius_mm + r_mm
    lo = np.maximum(np.floor((centre - reach) / sp).astype(int), 0)
    hi = np.minimum(np.ceil((centre + reach) / sp).astype(int) + 1, filled.shape)
    crop = filled[tuple(slice(a, b) for a, b in zip(lo, hi))]
    pad = 2 * half
    closed = ndi.binary_closing(np.pad(crop, [(p, p) for p in pad]), structure=ball)
    gap = closed[tuple(slice(p, p + n) for p, n in zip(pad, crop.shape))] & ~crop
    pts = (np.argwhere(gap) + lo) * sp
    d = pts - centre
    pts = pts[((d ** 2).sum(axis=1) <= radius_mm ** 2) & (np.abs(d @ normal) <= 0.5 * radius_mm)]
    plane = _planar_fit(pts)
    if plane is None:
        return None
    c, n = plane
    return c, (n if np.dot(n, normal) >= 0 else -n)


def _dynamic_maxima(edt: np.ndarray, h_mm: float, step: int = 2) -> np.ndarray:
    """Peaks of ``edt`` with a dynamic of at least ``h_mm`` (h-maxima), searched on a coarse grid.

    Parameters
    ----------
    edt : float32 ndarray
        Distance map (mm).
    h_mm : float
        Least rise above the saddle to any higher maximum.
    step : int
        The h-maxima transform (morphological reconstruction) runs on the
        ``step``-fold max-pooled map. Max-pooling keeps each peak's value and
        can only raise saddles, so every coarse h-maximum is a fine one (some
        fine ones of dynamic close to ``h_mm`` may be missed).

    Returns
    -------
    bool ndarray
        The top plateau (within 0.1 % of ``h_mm``) of each peak found, at full resolution.
    """
    from scipy import ndimage as ndi
    from skimage.morphology import reconstruction

    pad = [(0, (-n) % step) for n in edt.shape]
    e = np.pad(edt, pad)
    cs = tuple(n // step for n in e.shape)
    coarse = e.reshape(cs[0], step, cs[1], step, cs[2], step).max(axis=(1, 3, 5))
    seed = np.maximum(coarse - np.float32(h_mm), 0).astype(np.float32)
    rec = reconstruction(seed, coarse, method="dilation")
    tops = (coarse - rec) >= np.float32(h_mm) * 0.999
    lab, n = ndi.label(tops, structure=_FULL)
    if n == 0:
        return np.zeros(edt.shape, bool)
    top_value = np.zeros(n + 1, np.float32)
    np.maximum.at(top_value, lab.ravel(), coarse.ravel())
    fine = lab
    for ax in range(3):
        fine = np.repeat(fine, step, axis=ax)
    fine = fine[tuple(slice(0, m) for m in edt.shape)]
    return (fine > 0) & (edt >= top_value[fine] - np.float32(h_mm) * 0.001)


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


def _cut_at_contact_planes(regions: np.ndarray, filled: np.ndarray, sp: np.ndarray, n: int, *,
                           grey: np.ndarray | None = None, level: float | None = None) -> np.ndarray:
    """Move the boundary of each touching pair onto the plane of their contact rim.

    The watershed of the distance map bends the boundary of a small block
    pressed on a big one into the small one. The rim where the two surfaces
    meet (surface voxels of one region next to the other) is nearly planar for
    convex bodies; voxels of the pair within 1.5 rim radii of its centre are
    re-assigned by the side of the rim's best-fit plane (refined as in
    :func:`_cut_pair`; ``grey``, ``level``: see :func:`split_touching`).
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
        _cut_pair(out, regions, surface, box, i, j, sp,
                  grey=None if grey is None else grey[box], level=level)
    return out


def _cut_pair(out: np.ndarray, regions: np.ndarray, surface: np.ndarray, box: tuple[slice, ...], i: int, j: int,
              sp: np.ndarray, refine_gap: bool = True, *, grey: np.ndarray | None = None,
              level: float | None = None) -> None:
    """Re-assign the voxels of regions i, j near their contact rim by the rim plane (in place).

    With ``refine_gap``, the rim's plane is replaced by the plane of the crease: that of the
    pair's concave surface vertices within 1.5 rim radii (:func:`_concave_rim_plane`), else
    the converged plane of the gap a closing fills in the crease (:func:`_iterate_gap_plane`),
    when there is one. With
    ``grey`` (the crop ``box`` of the grey image) and ``level``, that plane is then
    moved along its normal through the centroid of the rim where the two bodies'
    surfaces cross (:func:`_surface_crossing_point`), when that rim is found; the ball
    of re-assigned voxels is centred there too.
    """
    from scipy import ndimage as ndi

    regions, surface = regions[box], surface[box]
    view = out[box]
    ri, rj = regions == i, regions == j
    rim = surface & ((ri & ndi.binary_dilation(rj, structure=_FULL)) |
                     (rj & ndi.binary_dilation(ri, structure=_FULL)))
    pts = np.argwhere(rim) * sp
    plane = _planar_fit(pts)
    if plane is None:  # too few or not planar: keep the watershed boundary
        return
    c, normal = plane
    rho = 1.5 * np.sqrt(((pts - c) ** 2).sum(axis=1)).max()
    if refine_gap:   # the watershed rim leans into the smaller body: move it to the crease
        refined = _concave_rim_plane(ri | rj, sp, c, rho, grey=grey, level=level)
        if refined is None:
            refined = _iterate_gap_plane(ri | rj, sp, c, normal, rho)
        if refined is not None:
            c, normal = refined
    if grey is not None and level is not None:
        crossing = _surface_crossing_point(grey, level, regions, i, j, sp, c, normal)
        if crossing is not None:
            c = crossing
    cj = np.argwhere(rj).mean(axis=0) * sp
    if np.dot(cj - c, normal) < 0:
        normal = -normal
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


def _plane_fit(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares plane of points (N, 3): centroid and unit normal (smallest principal axis)."""
    c = points.mean(axis=0)
    _w, v = np.linalg.eigh(np.cov((points - c).T))
    return c, v[:, 0]


def _normal_angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    """Angle (degrees, 0-90) between the planes of unit normals ``a`` and ``b`` (sign-blind)."""
    return float(np.degrees(np.arccos(min(1.0, abs(float(a @ b))))))


def _planar_fit(points: np.ndarray, min_points: int = 12) -> tuple[np.ndarray, np.ndarray] | None:
    """:func:`_plane_fit` of points that are planar: None with fewer than ``min_points`` or when
    ``lambda_min > 0.25 lambda_mid`` (a ring or a cap, not a plane)."""
    if len(points) < min_points:
        return None
    c = points.mean(axis=0)
    w, v = np.linalg.eigh(np.cov((points - c).T))
    return (c, v[:, 0]) if w[0] <= 0.25 * w[1] else None


def _iso_surface(mask: np.ndarray, sp: np.ndarray, grey: np.ndarray | None = None,
                 level: float | None = None) -> tuple[np.ndarray, np.ndarray] | None:
    """Outer sub-voxel surface of a body: marching-cubes vertices (mm) and outward unit normals.

    With ``grey`` and ``level``, the surface is ``grey``'s at ``level``, using only the grey
    within two voxels of ``mask`` and taking the mask's interior (two voxels in) as solid, so
    that voids inside (fractures) have no surface; without, the 0.5 level of the mask blurred
    by a Gaussian of 0.6 voxel (the scanner's point-spread function of the phantom). None
    when the level is not crossed.
    """
    from scipy import ndimage as ndi
    from skimage.measure import marching_cubes

    if grey is None or level is None:
        field, level = ndi.gaussian_filter(mask.astype(np.float32), 0.6), 0.5
    else:
        low = float(min(float(grey.min()), level)) - 1.0
        high = float(max(float(grey.max()), level)) + 1.0
        field = np.where(ndi.binary_dilation(mask, iterations=2), grey, low).astype(np.float32)
        field[ndi.binary_erosion(mask, iterations=2)] = high
    try:   # gradient "descent": the normals point to lower values, out of the bright body
        verts, _faces, normals, _v = marching_cubes(field, float(level), spacing=tuple(float(x) for x in sp),
                                                    gradient_direction="descent")
    except (ValueError, RuntimeError):
        return None
    return verts, normals


def _concave_vertices(verts: np.ndarray, normals: np.ndarray, radius_mm: float, min_rise: float) -> np.ndarray:
    """Vertices where the surface is concave: the centroid of the vertices within ``radius_mm``
    lies more than ``min_rise * radius_mm`` outward of the vertex (along its normal).

    Returns a bool array. On a convex body the neighbours' centroid lies inward (by about
    ``radius_mm / (4 rho)`` of the radius for a curvature radius rho) or on the tangent plane
    (a flat face); in the crease of two pressed bodies it lies outward, by a share of the
    radius set by the crease's angle, whatever the voxel size.
    """
    from scipy.spatial import cKDTree

    tree = cKDTree(verts)
    pairs = tree.query_pairs(radius_mm, output_type="ndarray")
    a = np.concatenate([pairs[:, 0], pairs[:, 1], np.arange(len(verts))])
    b = np.concatenate([pairs[:, 1], pairs[:, 0], np.arange(len(verts))])
    count = np.bincount(a, minlength=len(verts))
    rise = np.bincount(a, weights=np.einsum("ij,ij->i", verts[b] - verts[a], normals[a]), minlength=len(verts))
    return rise / np.maximum(count, 1) > min_rise * radius_mm


def _concave_rim_plane(mask: np.ndarray, sp: np.ndarray, centre: np.ndarray, radius_mm: float, *,
                       grey: np.ndarray | None = None, level: float | None = None, neighbourhood_vox: float = 2.5,
                       min_rise: float = 1.0 / 15.0,
                       min_points: int = 12) -> tuple[np.ndarray, np.ndarray] | None:
    """Best-fit plane of the crease of a pressed pair: its concave surface vertices (centre, unit normal).

    Parameters
    ----------
    mask : bool ndarray
        The pair (one body or two regions), in its box.
    sp : ndarray (3,)
        Voxel size Z, Y, X in mm.
    centre, radius_mm : ndarray (3,), float
        Only vertices within ``radius_mm`` of ``centre`` (mm in the box) count: the
        crease, not other concavities.
    grey, level : ndarray and float, optional
        The grey of the box and the surface level (:func:`_iso_surface`).
    neighbourhood_vox, min_rise : float
        A vertex is concave when the centroid of its neighbours within ``neighbourhood_vox``
        largest voxels lies ``min_rise`` of that radius outward of it (:func:`_concave_vertices`).
    min_points : int
        Fewest concave vertices.

    Returns
    -------
    (centre, normal) or None
        None when there are too few concave vertices or they are not planar
        (``lambda_min > 0.25 lambda_mid``).

    Notes
    -----
    The crease is the only concavity of the union of two convex blocks, and it rings
    their contact: its concave vertices lie within about a voxel of the rim where the
    two surfaces cross, all round it. The gap a closing fills in the crease
    (:func:`_crease_gap_plane`) is a thin wedge where the surfaces meet at a small
    angle and nearly empty where they meet steeply; on a boxy block pressed by an
    edge it covers only part of the ring, and its plane can tilt far off
    (phantom seed 106's 12 mm block: 18 degrees; this plane: 3 degrees).
    """
    surf = _iso_surface(mask, sp, grey, level)
    if surf is None:
        return None
    verts, normals = surf
    concave = _concave_vertices(verts, normals, neighbourhood_vox * float(sp.max()), min_rise)
    pts = verts[concave & (((verts - centre) ** 2).sum(axis=1) <= radius_mm ** 2)]
    return _planar_fit(pts, min_points)


def _pair_surface(grey: np.ndarray, level: float, regions: np.ndarray, i: int, j: int,
                  sp: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """Sub-voxel surface of a pair of bodies: marching-cubes vertices of ``grey`` at ``level``.

    Only the grey within two voxels of the pair is used. Returns the vertices (mm),
    the body (i or j) of the pair voxel nearest to each, and the voxel index each
    rounds to; None when the level is not crossed.
    """
    from scipy import ndimage as ndi

    pair = (regions == i) | (regions == j)
    surf = _iso_surface(pair, sp, grey, level)
    if surf is None:
        return None
    verts = surf[0]
    idx = np.clip(np.rint(verts / sp).astype(np.int64), 0, np.array(pair.shape) - 1)
    _d, nearest = ndi.distance_transform_edt(~pair, sampling=sp, return_indices=True)
    body = regions[tuple(nearest[:, idx[:, 0], idx[:, 1], idx[:, 2]])]
    return verts, body, idx


def _surface_crossing_point(grey: np.ndarray, level: float, regions: np.ndarray, i: int, j: int,
                            sp: np.ndarray, centre: np.ndarray, normal: np.ndarray, *,
                            beside_mm: float = 0.7, reach_mm: float = 2.0, patch_mm: float = 2.5,
                            band_mm: float = 3.0, step_mm: float = 0.5, min_dihedral_deg: float = 20.0,
                            min_points: int = 8, max_tilt_deg: float = 6.0) -> np.ndarray | None:
    """Centroid of the rim where the surfaces of two pressed bodies, extrapolated from beside it, cross.

    Parameters
    ----------
    grey : ndarray
        Grey image of the pair's box.
    level : float
        Grey level of the bodies' surface (their half-way threshold).
    regions : int ndarray
        Labels of the box; the pair is ``i`` and ``j``.
    sp : ndarray (3,)
        Voxel size Z, Y, X in mm.
    centre, normal : ndarray (3,)
        Current contact plane (mm in the box, unit normal): the rim is sought within
        ``band_mm`` of it.
    beside_mm : float
        Surface within this distance of the other body is the crease, rounded by the
        scanner's blur, the median filter and the threshold; it gives the rim's
        sample points but is not fitted.
    reach_mm : float
        Surface of each body from ``beside_mm`` to this distance from the other is fitted.
    patch_mm : float
        Each rim sample's two surface patches are those fitted vertices within this radius.
    band_mm, step_mm : float
        Rim samples: crease vertices within ``band_mm`` of the plane, one per ``step_mm`` cell.
    min_dihedral_deg : float
        A sample whose two patches meet at a smaller angle shows no crease and is skipped.
    min_points : int
        Fewest vertices of a patch, and fewest rim points for a result.
    max_tilt_deg : float
        The rim points' own best-fit plane must lie within this angle of ``normal``;
        a rim tilted further is not the contact's (None).

    Returns
    -------
    ndarray (3,) or None
        The rim's centroid (mm in the box), or None when fewer than ``min_points``
        rim points were found.

    Notes
    -----
    The gap a closing fills in the crease is a wedge whose centroid lies on its
    bisector. Where the two surfaces meet at unequal slopes (a steep small block on
    a flatter big one) the bisector leans out of the contact plane, so the gap
    plane sits too far on the steeper body's side (+0.1 to +0.5 mm into the
    smaller block on the phantoms). Each rim point here is instead where the two
    planes fitted to the surfaces just beside the crease cross (the plane through
    the sample, normal to their crossing line, gives the point): this is the
    crossing of the two surfaces, where the ground truth puts the contact, and the
    rounded crease itself is not used. Only the plane's position is taken from it:
    its tilt is noisier than the gap plane's. But the tilt is a check: where the
    patches beside the crease are curved (the rounded edge of a boxy block), the
    crossings drift along the ring, their own plane tilts away from the crease's
    and their centroid is off (full-scan phantom's 19 mm ellipsoid on a 25 mm
    boxy block: rim plane 11 degrees from the crease plane, centroid 0.29 mm
    further into the ellipsoid than the concave vertices'; the five other pairs
    measured: 1.0-2.3 degrees). Such a rim is not used.
    """
    from scipy import ndimage as ndi
    from scipy.spatial import cKDTree

    surf = _pair_surface(grey, level, regions, i, j, sp)
    if surf is None:
        return None
    verts, body, idx = surf
    to_other = {i: ndi.distance_transform_edt(regions != j, sampling=sp)[tuple(idx.T)],
                j: ndi.distance_transform_edt(regions != i, sampling=sp)[tuple(idx.T)]}
    crease = np.zeros(len(verts), bool)
    patches = {}
    for k in (i, j):
        own = body == k
        crease |= own & (to_other[k] < beside_mm)
        fit = verts[own & (to_other[k] >= beside_mm) & (to_other[k] <= reach_mm)]
        patches[k] = (cKDTree(fit), fit) if len(fit) >= min_points else None
    if patches[i] is None or patches[j] is None:
        return None
    samples = verts[crease & (np.abs((verts - centre) @ normal) <= band_mm)]
    samples = samples[np.unique(np.floor(samples / step_mm).astype(np.int64), axis=0, return_index=True)[1]]
    rim = [p for p in (_patch_crossing(q, patches[i], patches[j], patch_mm, min_dihedral_deg, min_points)
                       for q in samples) if p is not None]
    if len(rim) < min_points:
        return None
    rim = np.asarray(rim)
    if _normal_angle_deg(_plane_fit(rim)[1], normal) > max_tilt_deg:
        return None
    return rim.mean(axis=0)


def _patch_crossing(q: np.ndarray, patch_a: tuple, patch_b: tuple, radius_mm: float, min_dihedral_deg: float,
                    min_points: int) -> np.ndarray | None:
    """Point where the planes of two surface patches near ``q`` cross, nearest ``q`` along their crossing line.

    ``patch_a``, ``patch_b``: (KD-tree, points) of each body's fitted surface. None when a
    patch has fewer than ``min_points`` points within ``radius_mm`` of ``q`` or the planes
    meet at less than ``min_dihedral_deg``.
    """
    planes = []
    for tree, pts in (patch_a, patch_b):
        near = tree.query_ball_point(q, radius_mm)
        if len(near) < min_points:
            return None
        planes.append(_plane_fit(pts[near]))
    (ca, na), (cb, nb) = planes
    if _normal_angle_deg(na, nb) < min_dihedral_deg:
        return None
    line = np.cross(na, nb)
    line /= np.linalg.norm(line)
    return np.linalg.solve(np.array([na, nb, line]), np.array([na @ ca, nb @ cb, line @ q]))


class _SurfaceHull:
    """Convex hull of the centres of a voxel body's surface voxels (6-connected erosion), built once.

    ``offset`` (voxels) is added to the indices: a crop of the body gives the same points.
    ``outer`` (bool, shape of ``mask``): the surface of the whole object the body is part of;
    with it, :attr:`on_outer` flags the surface points that are on it (not on a cut between
    the body and the rest of the object).

    Attributes
    ----------
    points : ndarray (N, 3)
        Surface voxel centres in mm.
    hull : scipy.spatial.ConvexHull or None
        None when the points are degenerate (flat, too few).
    volume_mm3 : float
        Volume of the voxel body.
    on_outer : bool ndarray (N,) or None
        Points on the object's surface (None without ``outer``).
    """

    def __init__(self, mask: np.ndarray, sp: np.ndarray, offset: Sequence[int] = (0, 0, 0),
                 outer: np.ndarray | None = None) -> None:
        from scipy import ndimage as ndi
        from scipy.spatial import ConvexHull, QhullError

        surface = mask & ~ndi.binary_erosion(mask)
        self.points = (np.argwhere(surface) + np.asarray(offset, np.int64)) * sp
        self.on_outer = None if outer is None else outer[surface]
        self.volume_mm3 = float(np.count_nonzero(mask) * np.prod(sp))
        try:
            self.hull = ConvexHull(self.points)
        except (QhullError, ValueError):
            self.hull = None

    def excess(self) -> float:
        """``1 - V / V_hull`` (0 when there is no hull)."""
        if self.hull is None:
            return 0.0
        return float(1.0 - self.volume_mm3 / max(self.hull.volume, 1e-12))

    def depths(self) -> np.ndarray:
        """Depth (mm) of each surface point inside the hull (0 on it; zeros when there is no hull)."""
        if self.hull is None:
            return np.zeros(len(self.points))
        eq = self.hull.equations
        return -(self.points @ eq[:, :3].T + eq[:, 3]).max(axis=1)

    def crease_depth(self) -> float:
        """Largest :meth:`depths` of the points on the object's surface (all points without ``outer``), mm.

        A cut between watershed regions may be a concave bowl, which raises :meth:`excess`;
        only a waist of the object's own surface (the crease of a pressed pair) raises this.
        """
        d = self.depths()
        if self.on_outer is not None:
            d = d[self.on_outer]
        return float(d.max()) if len(d) else 0.0


def hull_excess(mask: np.ndarray, spacing_mm: Sequence[float]) -> float:
    """``1 - V / V_hull`` of a voxel body (0 for a convex body, more for a waisted pair).

    The hull is that of the centres of the surface voxels, so a convex body
    scores slightly below 0 (by about half a voxel layer).
    """
    return _SurfaceHull(np.asarray(mask, bool), np.asarray(spacing_mm, float)).excess()


def _merge_wide_necks(regions: np.ndarray, edt: np.ndarray, n: int, ratio: float,
                      spacing_mm: Sequence[float] | None = None, concavity: float = 0.05,
                      crease_rise_vox: float = 1.0) -> tuple[np.ndarray, int]:
    """Greedy merge of neighbouring watershed regions with a neck/peak ratio >= ``ratio``.

    With ``spacing_mm``, a merge is refused when the union is waisted: its
    :func:`hull_excess` exceeds that of both parts (and 0) by more than
    ``concavity`` -- two convex blocks pressed together over a wide contact --
    and the object's own surface in the union lies deeper inside the union's hull
    than in either part's, by more than ``crease_rise_vox`` largest voxels
    (:meth:`_SurfaceHull.crease_depth`: the crease ringing the contact). The
    second test keeps the pieces of one flat block together, which the watershed
    cuts along its ridge of equal distance values: their cut faces bend into the
    block, so the pieces' union has a concave bowl and a hull excess like a
    pressed pair's, but no crease of the block's surface.
    """
    from scipy import ndimage as ndi

    peaks = np.zeros(n + 1, np.float64)
    inside = regions > 0
    np.maximum.at(peaks, regions[inside], edt[inside])
    necks = _neck_values(regions, edt, n)
    parent = list(range(n + 1))
    blocked: set[tuple[int, int]] = set()

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    shape_of: dict[frozenset, tuple[float, float]] = {}   # (hull excess, crease depth) of a group (groups recur)
    boxes = ndi.find_objects(regions)
    outer = inside & ~ndi.binary_erosion(inside) if spacing_mm is not None else None

    def group_shape(members: frozenset) -> tuple[float, float]:
        if members not in shape_of:
            lo = [max(min(boxes[k - 1][a].start for k in members) - 1, 0) for a in range(3)]
            hi = [max(boxes[k - 1][a].stop for k in members) + 1 for a in range(3)]
            box = tuple(slice(a, b) for a, b in zip(lo, hi))
            hull = _SurfaceHull(np.isin(regions[box], list(members)), np.asarray(spacing_mm, float), offset=lo,
                                outer=outer[box])
            shape_of[members] = (hull.excess(), hull.crease_depth())
        return shape_of[members]

    def waisted(i: int, j: int) -> bool:
        if spacing_mm is None:
            return False
        roots = [find(k) for k in range(n + 1)]
        mi = frozenset(k for k in range(1, n + 1) if roots[k] == i)
        mj = frozenset(k for k in range(1, n + 1) if roots[k] == j)
        (e_i, c_i), (e_j, c_j), (e_u, c_u) = (group_shape(m) for m in (mi, mj, mi | mj))
        rise = crease_rise_vox * float(max(spacing_mm))
        return e_u > max(e_i, e_j, 0.0) + concavity and c_u > max(c_i, c_j) + rise

    while True:
        best, best_pair = -1.0, None
        for (i, j), v in necks.items():
            r = v / max(min(peaks[i], peaks[j]), 1e-12)
            if r >= ratio and r > best and (i, j) not in blocked:
                best, best_pair = r, (i, j)
        if best_pair is None:
            break
        i, j = best_pair
        if waisted(i, j):
            blocked.add(best_pair)
            continue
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
        blocked = set()   # groups changed: re-test the remaining candidates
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


def layout_warning(comp: np.ndarray, ncomp: int, *, max_fraction: float = 0.5) -> str | None:
    """A warning when a labelled scan does not look like separate blocks in a matrix.

    Parameters
    ----------
    comp : int ndarray
        26-connected components of the thresholded scan (0 = background).
    ncomp : int
        Number of components.
    max_fraction : float
        A component holding more than this fraction of the scan's voxels is "most of the volume".

    Returns
    -------
    str or None
        The message, or None when the scan looks like blocks in foam/matrix.
    """
    if ncomp == 0:
        return None
    sizes = np.bincount(comp.ravel(), minlength=ncomp + 1)
    big = int(np.argmax(sizes[1:])) + 1
    share = sizes[big] / comp.size
    faces = [comp[0], comp[-1], comp[:, 0], comp[:, -1], comp[:, :, 0], comp[:, :, -1]]
    everywhere = all((f == big).any() for f in faces)
    if share <= max_fraction and not everywhere:
        return None
    why = []
    if share > max_fraction:
        why.append(f"one solid component fills {100 * share:.0f} % of the scan")
    if everywhere:
        why.append("one solid component touches all six faces of the scan")
    return ("the scan does not look like blocks in foam or matrix (" + "; ".join(why) +
            "): check the threshold, crop the scan to the sample, or expect a rock mass, not blocks")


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
    layout = layout_warning(comp, ncomp)
    timings["label_s"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    labels = np.zeros(vol.shape, np.int32)
    blocks: list[dict] = []
    n_small = n_split = 0
    splits: list[dict] = []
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
        pair_info: list[dict] = []
        regions, nreg = split_touching(filled, sp, min_distance_mm=watershed_min_distance_mm,
                                       merge_ratio=watershed_merge_ratio, min_peak_mm=max(0.1 * dthr, float(sp.min())),
                                       info=pair_info, grey=cgrey, level=t_loc)
        if nreg > 1:
            n_split += 1
            splits.extend(dict(p, component=ci) for p in pair_info)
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
             "solid_fraction": frac, "timings_s": timings, "splits": splits, "layout_warning": layout}
    _LOG.info("ct: %d components, %d blocks (%d split, %d below d_thr)", ncomp, len(blocks), n_split, n_small)
    return Segmentation(labels=labels, spacing_mm=tuple(float(s) for s in sp), threshold=float(thr),
                        blocks=blocks, stats=stats)
