"""Synthetic CT-like scans with known blocks and fractures (for tests, the demo, benchmarks).

A phantom is a foam-filled cylindrical container (PVC-like wall) holding
ellipsoidal and superellipsoidal blocks ``|u/a|^p + |v/b|^p + |w/c|^p <= 1``,
some pressed together in pairs, with cuboid void fractures inside the larger
ones. Edges carry partial-volume grey levels, the image is blurred by a
Gaussian point-spread function and Gaussian noise is added. The ground truth
(shapes, poses, volumes) is returned with the scan.
"""
from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from srmyade.ct.io import check_spacing

__all__ = ["make_phantom", "superellipsoid_volume", "DEFAULT_LEVELS"]

#: grey levels of the phantom's materials (uint16 scale)
DEFAULT_LEVELS = {"air": 200.0, "foam": 520.0, "container": 1700.0, "rock": 2600.0}


def superellipsoid_volume(a: float, b: float, c: float, p: float) -> float:
    """Volume of ``|x/a|^p + |y/b|^p + |z/c|^p <= 1``: ``8abc Γ(1+1/p)^3 / Γ(1+3/p)``."""
    return 8.0 * a * b * c * math.gamma(1.0 + 1.0 / p) ** 3 / math.gamma(1.0 + 3.0 / p)


def _norm(u: np.ndarray, semi: np.ndarray, p: float) -> np.ndarray:
    """Superellipsoid gauge N(u) (N = 1 on the surface), u of shape (..., 3) in the body frame."""
    q = np.abs(u / semi)
    if p == 2.0:
        return np.sqrt(np.sum(q * q, axis=-1))
    return np.sum(q ** p, axis=-1) ** (1.0 / p)


def _radial_distance(pts: np.ndarray, blk: dict) -> np.ndarray:
    """Signed radial distance (mm, > 0 outside) of points (..., 3) to a block's surface."""
    u = (pts - blk["center_mm"]) @ blk["rotation"]
    n = _norm(u, blk["semi_axes_mm"], blk["exponent"])
    r = np.linalg.norm(u, axis=-1)
    return r * (1.0 - 1.0 / np.maximum(n, 1e-9)), n


def _surface_points(blk: dict, rng: np.random.Generator, n: int = 600) -> np.ndarray:
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    s = d / _norm(d, blk["semi_axes_mm"], blk["exponent"])[:, None]
    return blk["center_mm"] + s @ blk["rotation"].T


def _radius_along(blk: dict, direction: np.ndarray) -> float:
    u = direction @ blk["rotation"]
    return float(1.0 / _norm(u, blk["semi_axes_mm"], blk["exponent"]))


def _random_rotation(rng: np.random.Generator) -> np.ndarray:
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _new_shape(rng, size_range, superellipsoid_fraction) -> dict:
    D = rng.uniform(*size_range)
    la, lc = D * rng.uniform(1.05, 1.45), D * rng.uniform(0.55, 0.9)
    p = 2.0 if rng.random() >= superellipsoid_fraction else float(rng.uniform(3.0, 5.0))
    return {"D_mm": D, "semi_axes_mm": np.array([la, D, lc]) / 2.0, "exponent": p,
            "rotation": _random_rotation(rng)}


def _rescale(blk: dict, D_mm: float) -> None:
    """Scale a block shape (in place) to the size D = l_b = ``D_mm``."""
    blk["semi_axes_mm"] = blk["semi_axes_mm"] * (D_mm / blk["D_mm"])
    blk["D_mm"] = float(D_mm)


def _clear_of(blk: dict, others: list[dict], gap: float, rng) -> bool:
    pts = _surface_points(blk, rng)
    for o in others:
        if np.linalg.norm(blk["center_mm"] - o["center_mm"]) > blk["semi_axes_mm"][0] + o["semi_axes_mm"][0] + gap:
            continue
        if _radial_distance(pts, o)[0].min() < gap:
            return False
        if _radial_distance(_surface_points(o, rng), blk)[0].min() < gap:
            return False
    return True


def _inside_container(blk: dict, centre_yx, r_in: float, height: float, margin: float, rng) -> bool:
    pts = _surface_points(blk, rng, 800)
    rr = np.hypot(pts[:, 1] - centre_yx[0], pts[:, 2] - centre_yx[1])
    return bool(rr.max() < r_in - margin and pts[:, 0].min() > margin and pts[:, 0].max() < height - margin)


def _fracture_dims(blk: dict, rng, thickness: Sequence[float], length_frac: Sequence[float]) -> np.ndarray:
    """Half extents (long, intermediate, short) of one cuboid fracture of a block (mm).

    l_fa is ``length_frac`` times the block's l_c, l_fb = (0.45-0.8) l_fa, l_fc in ``thickness``.
    """
    lfa = rng.uniform(*length_frac) * 2 * blk["semi_axes_mm"][2]
    lfb = lfa * rng.uniform(0.45, 0.8)
    lfc = rng.uniform(*thickness)
    return np.sort([lfa, lfb, lfc])[::-1] / 2.0


def _directional_spacing(direction: np.ndarray, spacing: np.ndarray) -> float:
    """Voxel size (mm) along a unit direction (z, y, x): ``sqrt(sum((n_i s_i)^2))``."""
    return float(np.sqrt(np.sum((np.asarray(direction) * spacing) ** 2)))


def _partner_fracture(blk: dict, centre_b: np.ndarray, half: np.ndarray, rot: np.ndarray, rng,
                      thickness: Sequence[float], gap_vox: Sequence[float],
                      spacing: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """A second fracture parallel to the first, ``gap_vox`` voxels away along its normal.

    Returns its body-frame centre, half extents and the gap in voxels.
    """
    normal_b = rot[:, 2]
    gap_v = float(rng.uniform(*gap_vox))
    gap = gap_v * _directional_spacing(blk["rotation"] @ normal_b, spacing)
    t2 = float(rng.uniform(*thickness))
    scale = rng.uniform(0.7, 1.0, 2)
    half2 = np.array([half[0] * scale[0], half[1] * scale[1], max(t2 / 2.0, 1e-3)])
    half2[:2] = np.maximum(half2[:2], half2[2])
    side = 1.0 if rng.random() < 0.5 else -1.0
    return centre_b + side * normal_b * (half[2] + gap + half2[2]), half2, gap_v


def _box_surface_points(centre: np.ndarray, half: np.ndarray, rot: np.ndarray, n: int = 7) -> np.ndarray:
    """Points on the six faces of a box (an n x n grid per face), in the frame of ``centre``."""
    t = np.linspace(-1.0, 1.0, n)
    u, v = (a.ravel() for a in np.meshgrid(t, t, indexing="ij"))
    faces = []
    for ax in range(3):
        others = [i for i in range(3) if i != ax]
        for sgn in (-1.0, 1.0):
            q = np.zeros((u.size, 3))
            q[:, ax] = sgn
            q[:, others[0]], q[:, others[1]] = u, v
            faces.append(q)
    return centre + (np.concatenate(faces) * half) @ rot.T


def _box_gap(c1, h1, r1, c2, h2, r2) -> float:
    """Approximate smallest gap (mm, < 0 when overlapping) between two boxes of one frame."""
    def dist(pts, c, h, r):
        return _box_distance(pts, {"center_mm": c, "rotation": r, "half_extents_mm": h})

    return float(min(dist(_box_surface_points(c1, h1, r1), c2, h2, r2).min(),
                     dist(_box_surface_points(c2, h2, r2), c1, h1, r1).min()))


def _box_inside(blk: dict, centre_b: np.ndarray, half: np.ndarray, rot: np.ndarray, limit: float = 0.8) -> bool:
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
    return bool(_norm(centre_b + corners @ rot.T, blk["semi_axes_mm"], blk["exponent"]).max() <= limit)


def _place_fractures(blk: dict, rng, n: int, min_thick: float, *, thickness_mm: Sequence[float] | None = None,
                     pair_fraction: float = 0.0, pair_gap_vox: Sequence[float] = (1.0, 4.0),
                     spacing: np.ndarray | None = None, clearance_mm: float | None = None,
                     length_frac: Sequence[float] = (0.45, 0.75)) -> list[dict]:
    """Cuboid fractures of one block: ``n`` placements, each a single fracture or (with
    probability ``pair_fraction``) a parallel pair ``pair_gap_vox`` voxels apart.

    Random draws are made only for the options in use, so the default phantom is unchanged.
    ``clearance_mm``: smallest box-to-box gap between placements (None: bounding spheres
    2 mm apart, the default phantom's rule).
    """
    out: list[dict] = []
    thickness = tuple(thickness_mm) if thickness_mm is not None else (min_thick, min_thick + 1.0)
    for _ in range(n):
        for _try in range(60):
            half = _fracture_dims(blk, rng, thickness, length_frac)
            rot = _random_rotation(rng)
            centre_b = rng.uniform(-0.25, 0.25, 3) * blk["semi_axes_mm"]
            members = [(centre_b, half, -1.0)]
            if pair_fraction > 0 and rng.random() < pair_fraction:
                members.append(_partner_fracture(blk, centre_b, half, rot, rng, thickness, pair_gap_vox, spacing))
            if not all(_box_inside(blk, c, h, rot) for c, h, _g in members):
                continue
            if clearance_mm is None:   # the default phantom's rule: bounding spheres 2 mm apart
                ok = all(np.linalg.norm(c - f["center_body_mm"]) > np.linalg.norm(h) +
                         np.linalg.norm(f["half_extents_mm"]) + 2.0 for c, h, _g in members for f in out)
            else:
                ok = all(_box_gap(c, h, rot, f["center_body_mm"], f["half_extents_mm"], f["rotation_body"])
                         >= clearance_mm for c, h, _g in members for f in out)
            if not ok:
                continue
            first = len(out)
            for m, (c, h, _gap_v) in enumerate(members):
                fr = {"center_body_mm": c, "half_extents_mm": h, "rotation_body": rot,
                      "center_mm": blk["center_mm"] + blk["rotation"] @ c,
                      "rotation": blk["rotation"] @ rot, "volume_mm3": float(np.prod(2 * h))}
                if spacing is not None:
                    fr["thickness_vox"] = float(2 * h[2] / _directional_spacing(fr["rotation"][:, 2], spacing))
                if len(members) > 1:
                    fr["pair"] = first + (1 - m)
                    fr["gap_vox"] = float(members[1][2])
                out.append(fr)
            break
    return out


def _contact_plane(a: dict, b: dict, rng, n: int = 40000) -> tuple[np.ndarray, np.ndarray]:
    """Best-fit plane of the rim where two interpenetrating bodies' surfaces cross.

    Returns a point of the plane and its unit normal pointing from ``a`` to ``b``.
    The overlap of a pressed pair is split by this plane in the ground truth.
    """
    pa, pb = _surface_points(a, rng, n), _surface_points(b, rng, n)
    _d, nb = _radial_distance(pa, b)
    _d, na = _radial_distance(pb, a)
    rim = np.concatenate([pa[np.abs(nb - 1) < 0.02], pb[np.abs(na - 1) < 0.02]])
    c = rim.mean(axis=0)
    _w, v = np.linalg.eigh(np.cov((rim - c).T))
    normal = v[:, 0]
    if np.dot(b["center_mm"] - a["center_mm"], normal) < 0:
        normal = -normal
    return c, normal


def _box_distance(pts: np.ndarray, frac: dict) -> np.ndarray:
    v = (pts - frac["center_mm"]) @ frac["rotation"]
    q = np.abs(v) - frac["half_extents_mm"]
    outside = np.linalg.norm(np.maximum(q, 0.0), axis=-1)
    inside = np.minimum(q.max(axis=-1), 0.0)
    return outside + inside


def make_phantom(shape: Sequence[int] = (160, 160, 160), spacing_mm: Sequence[float] = (0.5, 0.5, 0.5), *,
                 n_blocks: int = 5, seed: int = 0, size_range_mm: Sequence[float] = (15.0, 30.0),
                 n_pressed_pairs: int = 1, press: float = 0.05, superellipsoid_fraction: float = 0.5,
                 fracture_min_block_mm: float = 22.0, fractures_per_block: Sequence[int] = (1, 2),
                 container: bool = True, wall_mm: float = 2.5, gap_mm: float = 3.0,
                 noise_sigma: float = 60.0, psf_sigma_vox: float = 0.6,
                 levels: dict | None = None, max_tries: int = 400,
                 fracture_thickness_mm: Sequence[float] | None = None, fracture_pair_fraction: float = 0.0,
                 fracture_pair_gap_vox: Sequence[float] = (1.0, 4.0),
                 pair_size_ratio: Sequence[float] | None = None, fracture_clearance_mm: float | None = None,
                 fracture_length_frac: Sequence[float] = (0.45, 0.75)):
    """A synthetic CT scan of blocks in a foam-filled pipe, with its ground truth.

    Parameters
    ----------
    shape : 3 ints
        Scan size Z, Y, X in voxels.
    spacing_mm : 3 floats
        Voxel size Z, Y, X in mm.
    n_blocks : int
        Blocks wanted (fewer are placed if they do not fit; see ``truth["blocks"]``).
    seed : int
        Seed of every random draw.
    size_range_mm : 2 floats
        Range of the block size D = l_b (intermediate dimension); l_a = (1.05-1.45) D,
        l_c = (0.55-0.9) D.
    n_pressed_pairs : int
        Pairs of blocks pressed into each other.
    press : float
        Interpenetration of a pressed pair: their centres are ``1 - press`` times
        the distance at which their surfaces would just touch.
    superellipsoid_fraction : float
        Share of blocks with exponent p in [3, 5] (the rest are ellipsoids, p = 2).
    fracture_min_block_mm : float
        Blocks with D at least this get ``fractures_per_block`` cuboid voids.
    fractures_per_block : 2 ints
        Range (inclusive) of the fracture count of such a block.
    container : bool
        Add a cylindrical wall (axis along z) of thickness ``wall_mm`` filled with foam.
    gap_mm : float
        Smallest gap between blocks that are not pressed together.
    noise_sigma : float
        Standard deviation of the Gaussian noise (grey levels).
    psf_sigma_vox : float
        Gaussian blur (voxels) of the scanner.
    levels : dict, optional
        Grey levels ``air, foam, container, rock`` (default :data:`DEFAULT_LEVELS`).
    max_tries : int
        Placement attempts of blocks.
    fracture_thickness_mm : 2 floats, optional
        Range of the fracture thickness l_fc (mm), e.g. ``(0.8, 3.0)`` for thin
        cracks; default: 3.5-4.5 voxels (thick enough for the 3^3 median).
    fracture_pair_fraction : float
        Share of fracture placements that are a parallel pair of fractures
        ``fracture_pair_gap_vox`` voxels apart (rock bridge along their normal).
    fracture_pair_gap_vox : 2 floats
        Range of the rock bridge between the two fractures of a pair, in voxels
        along their normal.
    fracture_clearance_mm : float, optional
        Smallest box-to-box gap between fracture placements of a block (lets two or
        three fit); default: bounding spheres 2 mm apart.
    fracture_length_frac : 2 floats
        Range of a fracture's long extent l_fa as a fraction of its block's l_c.
    pair_size_ratio : 2 floats, optional
        Range of D2 / D1 of the two blocks of a pressed pair (e.g. ``(0.5, 0.8)``
        for a small block pressed on a large one); default: independent sizes.

    Returns
    -------
    volume : uint16 ndarray (Z, Y, X)
    spacing_mm : tuple
    truth : dict
        Positions are in mm with voxel (i, j, k) centred at ``(i*sz, j*sy, k*sx)``.
        ``blocks``: list of dicts (``center_mm`` (z, y, x), ``semi_axes_mm`` (a >= b >= c),
        ``exponent``, ``rotation`` (columns = body axes in z, y, x), ``D_mm``,
        ``volume_mm3`` (analytic), ``volume_voxel_mm3`` (partial-volume sum of the
        voxels owned by the block; the overlap of a pressed pair is split by the
        best-fit plane of the rim where their surfaces cross, ``contact_plane``), ``partner``
        (pressed neighbour index or -1), ``fractures`` (list: ``center_mm``,
        ``half_extents_mm``, ``rotation`` (column 2 = normal), ``volume_mm3``,
        ``thickness_vox`` (l_fc in voxels along the normal), ``pair`` and
        ``gap_vox`` for the members of a parallel pair)); ``levels``; ``container``
        (``centre_yx_mm``, ``r_in_mm``, ``r_out_mm``); ``spacing_mm``; ``seed``.

    Examples
    --------
    >>> vol, sp, truth = make_phantom((64, 64, 64), (1.0, 1.0, 1.0), n_blocks=2, seed=1,
    ...                               size_range_mm=(12, 16), n_pressed_pairs=0)
    >>> vol.dtype, len(truth["blocks"])
    (dtype('uint16'), 2)
    """
    from scipy import ndimage as ndi

    shape = tuple(int(s) for s in shape)
    if len(shape) != 3 or min(shape) < 8:
        raise ValueError(f"shape = {shape}: needs three sizes >= 8 voxels")
    sp = np.asarray(check_spacing(spacing_mm), float)
    if n_blocks < 0 or n_pressed_pairs < 0 or 2 * n_pressed_pairs > n_blocks:
        raise ValueError(f"n_blocks = {n_blocks}, n_pressed_pairs = {n_pressed_pairs}: need 0 <= 2*pairs <= blocks")
    if not 0 <= press < 0.5:
        raise ValueError(f"press = {press}: must be in [0, 0.5)")
    if fracture_thickness_mm is not None and not 0 < fracture_thickness_mm[0] <= fracture_thickness_mm[1]:
        raise ValueError(f"fracture_thickness_mm = {fracture_thickness_mm}: needs 0 < low <= high")
    if not 0 <= fracture_pair_fraction <= 1:
        raise ValueError(f"fracture_pair_fraction = {fracture_pair_fraction}: must be in [0, 1]")
    if not 0 < size_range_mm[0] <= size_range_mm[1]:
        raise ValueError(f"size_range_mm = {size_range_mm}: needs 0 < low <= high")
    lv = dict(DEFAULT_LEVELS, **(levels or {}))
    rng = np.random.default_rng(seed)
    ext = (np.array(shape) - 1) * sp   # voxel i is centred at i * spacing (scikit-image convention)
    centre_yx = ext[1:] / 2.0
    r_out = 0.5 * min(ext[1], ext[2]) - 2.0 * sp[1:].max()
    r_in = r_out - wall_mm if container else r_out
    height = ext[0]
    smax = float(sp.max())

    blocks: list[dict] = []
    tries = 0
    n_pairs_done = 0
    while len(blocks) < n_blocks and tries < max_tries:
        tries += 1
        blk = _new_shape(rng, size_range_mm, superellipsoid_fraction)
        pair = n_pairs_done < n_pressed_pairs and len(blocks) + 2 <= n_blocks
        if pair:
            blk2 = _new_shape(rng, size_range_mm, superellipsoid_fraction)
            if pair_size_ratio is not None:
                _rescale(blk2, rng.uniform(*pair_size_ratio) * blk["D_mm"])
        blk["center_mm"] = np.array([rng.uniform(0, height), rng.uniform(-r_in, r_in) + centre_yx[0],
                                     rng.uniform(-r_in, r_in) + centre_yx[1]])
        if not _inside_container(blk, centre_yx, r_in, height, gap_mm, rng) or not _clear_of(blk, blocks, gap_mm, rng):
            continue
        if not pair:
            blk["partner"] = -1
            blocks.append(blk)
            continue
        u = rng.normal(size=3)
        u /= np.linalg.norm(u)
        dist = (1.0 - press) * (_radius_along(blk, u) + _radius_along(blk2, -u))
        blk2["center_mm"] = blk["center_mm"] + dist * u
        if not _inside_container(blk2, centre_yx, r_in, height, gap_mm, rng) or \
                not _clear_of(blk2, blocks, gap_mm, rng):
            continue
        i = len(blocks)
        blk["partner"], blk2["partner"] = i + 1, i
        blocks += [blk, blk2]
        n_pairs_done += 1

    for blk in blocks:
        a, b, c = blk["semi_axes_mm"]
        blk["volume_mm3"] = superellipsoid_volume(a, b, c, blk["exponent"])
        nf = 0
        if blk["D_mm"] >= fracture_min_block_mm:
            nf = int(rng.integers(fractures_per_block[0], fractures_per_block[1] + 1))
        blk["fractures"] = _place_fractures(blk, rng, nf, max(2.0, 3.5 * smax), thickness_mm=fracture_thickness_mm,
                                            pair_fraction=fracture_pair_fraction,
                                            pair_gap_vox=fracture_pair_gap_vox, spacing=sp,
                                            clearance_mm=fracture_clearance_mm,
                                            length_frac=fracture_length_frac)

    # ---- grey image
    yy = np.arange(shape[1]) * sp[1] - centre_yx[0]
    xx = np.arange(shape[2]) * sp[2] - centre_yx[1]
    rr = np.hypot(yy[:, None], xx[None, :])
    h_vox = float(np.cbrt(np.prod(sp)))
    img = np.full(shape, lv["air"], np.float32)
    if container:
        occ_in = np.clip(0.5 - (rr - r_in) / h_vox, 0, 1).astype(np.float32)
        occ_wall = (np.clip(0.5 - (rr - r_out) / h_vox, 0, 1) - occ_in).astype(np.float32)
        plane = lv["air"] + occ_in * (lv["foam"] - lv["air"]) + occ_wall * (lv["container"] - lv["air"])
        img[:] = plane[None]
    else:
        img[:] = lv["foam"]
    voxel_volume = float(np.prod(sp))
    for blk in blocks:
        rad = blk["semi_axes_mm"][0] + 2 * smax
        lo = np.maximum(np.floor((blk["center_mm"] - rad) / sp).astype(int), 0)
        hi = np.minimum(np.ceil((blk["center_mm"] + rad) / sp).astype(int) + 1, shape)
        sl = tuple(slice(a, b) for a, b in zip(lo, hi))
        grid = np.stack(np.meshgrid(*[np.arange(a, b) * s for a, b, s in zip(lo, hi, sp)],
                                    indexing="ij"), axis=-1)
        d, n_own = _radial_distance(grid, blk)
        occ = np.clip(0.5 - d / h_vox, 0.0, 1.0)
        owned = occ
        if blk["partner"] >= 0:
            other = blocks[blk["partner"]]
            p0, normal = _contact_plane(blk, other, rng) if "contact_plane" not in blk else blk["contact_plane"]
            blk["contact_plane"] = (p0, normal)
            other["contact_plane"] = (p0, -normal)
            d_other, _n2 = _radial_distance(grid, other)
            occ_other = np.clip(0.5 - d_other / h_vox, 0.0, 1.0)
            owned = np.where((occ_other > 0) & ((grid - p0) @ normal > 0), 0.0, occ)
        blk["volume_voxel_mm3"] = float(owned.sum() * voxel_volume)
        blk["bbox_vox"] = [int(v) for pair in zip(lo, hi) for v in pair]
        rock = lv["rock"] * rng.uniform(0.95, 1.05)
        sub = img[sl]
        sub[:] = sub * (1 - occ) + rock * occ
        for fr in blk["fractures"]:
            vocc = np.clip(0.5 - _box_distance(grid, fr) / h_vox, 0.0, 1.0) * occ
            sub[:] = sub * (1 - vocc) + lv["air"] * vocc
        del grid
    if psf_sigma_vox > 0:
        img = ndi.gaussian_filter(img, psf_sigma_vox, output=np.float32)
    if noise_sigma > 0:
        for z in range(0, shape[0], 32):
            img[z:z + 32] += rng.standard_normal(img[z:z + 32].shape, dtype=np.float32) * noise_sigma
    vol = np.clip(np.rint(img), 0, 65535).astype(np.uint16)
    del img
    truth = {"blocks": blocks, "levels": lv, "spacing_mm": tuple(float(s) for s in sp), "seed": seed,
             "container": {"present": bool(container), "centre_yx_mm": centre_yx.tolist(),
                           "r_in_mm": float(r_in), "r_out_mm": float(r_out)},
             "n_requested": n_blocks, "n_fractures": sum(len(b["fractures"]) for b in blocks)}
    return vol, tuple(float(s) for s in sp), truth
