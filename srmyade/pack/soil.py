"""Soil balls: fill the box, overlap degree with block balls (Eq. 20), threshold search for the
target porosity (Fig. 13b)."""
from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from srmyade.errors import InputError
from srmyade.pack.pairs import touching_pairs, touching_pairs_between
from srmyade.pack.template import template_packing

__all__ = ["soil_fill", "overlap_degree", "lens_volume", "porosity_curve", "choose_threshold",
           "union_porosity", "ball_porosity"]


def soil_fill(diameter: float, height: float, r_min: float, r_max: float, *, seed=None,
              compaction: float = 1.0):
    """Dense random soil balls filling the cylinder (floor at z = 0), each fully inside.

    The periodic template packing for ``r_min / r_max`` (solid fraction about 0.64) is scaled,
    randomly rotated and shifted, tiled over the box and cut by the walls. ``compaction < 1``
    brings the centres closer by that factor (radii unchanged): the soil then starts with
    overlaps of up to ``1 - compaction`` of a diameter, which balancing pushes apart, as the
    paper's soil-block overlaps are (used when the plain fill cannot reach the porosity).

    Returns
    -------
    pos (n, 3), radius (n,)
    """
    if not 0 < r_min <= r_max:
        raise ValueError(f"soil radii [{r_min}, {r_max}]: need 0 < min <= max")
    rng = np.random.default_rng(seed)
    tpl = template_packing(float(r_min / r_max))
    if not 0.5 < compaction <= 1.0:
        raise ValueError(f"compaction = {compaction}: must be in (0.5, 1]")
    s = r_max / float(tpl.radius.max())
    L = tpl.box
    half = 0.5 * np.sqrt(diameter ** 2 + diameter ** 2 + height ** 2) / (s * compaction) + 1.0
    c_t = rng.uniform(0.0, L, 3)
    rot = Rotation.random(random_state=rng).as_matrix()
    kmin, kmax = np.floor((c_t - half) / L).astype(int), np.floor((c_t + half) / L).astype(int)
    shifts = np.array(np.meshgrid(*[np.arange(kmin[k], kmax[k] + 1) for k in range(3)],
                                  indexing="ij")).reshape(3, -1).T * L
    pos, rad = [], []
    centre = np.array([0.0, 0.0, 0.5 * height])
    for sh in shifts:  # tile by tile to keep memory bounded
        q = tpl.pos + sh - c_t
        x = centre + (q * (s * compaction)) @ rot.T
        r = tpl.radius * s
        ok = (np.hypot(x[:, 0], x[:, 1]) + r <= 0.5 * diameter) & (x[:, 2] - r >= 0) & \
             (x[:, 2] + r <= height)
        pos.append(x[ok])
        rad.append(r[ok])
    return np.vstack(pos), np.concatenate(rad)


def overlap_degree(soil_pos, soil_r, block_pos, block_r) -> np.ndarray:
    """Eq. 20: ``O_i = max_j (1 - D_sb / (r_si + r_bj))``, as a fraction (x100 for %), >= 0.

    Soil balls touching no block ball get 0.
    """
    O = np.zeros(len(soil_pos))
    if len(block_pos) == 0 or len(soil_pos) == 0:
        return O
    i, j, d = touching_pairs_between(soil_pos, soil_r, block_pos, block_r)
    if len(i) == 0:
        return O
    o = 1.0 - d / (soil_r[i] + block_r[j])
    np.maximum.at(O, i, o)
    return np.maximum(O, 0.0)


def lens_volume(r1, r2, d):
    """Volume of the intersection of two spheres (0 if apart, the smaller ball if inside)."""
    r1, r2, d = np.broadcast_arrays(np.asarray(r1, float), np.asarray(r2, float), np.asarray(d, float))
    out = np.zeros(d.shape)
    inside = d <= np.abs(r1 - r2)
    out[inside] = 4.0 / 3.0 * np.pi * np.minimum(r1, r2)[inside] ** 3
    part = (~inside) & (d < r1 + r2)
    a, b, c = r1[part], r2[part], d[part]
    out[part] = np.pi * (a + b - c) ** 2 * (c ** 2 + 2 * c * (a + b) - 3 * (a - b) ** 2) / (12 * c)
    return out


def ball_porosity(arrays: dict, radius: np.ndarray | None = None) -> float:
    """``1 - sum V_ball / V_box`` of a sample's fractured-set balls (void balls excluded), at
    ``radius`` (default ``arrays["ball_radius"]``): the paper's porosity."""
    r = arrays["ball_radius"] if radius is None else radius
    v_box = np.pi * 0.25 * float(arrays["box_diameter"]) ** 2 * float(arrays["box_height"])
    keep = ~arrays["ball_in_void"] if "ball_in_void" in arrays else np.ones(len(r), bool)
    return float(1.0 - np.sum(4.0 / 3.0 * np.pi * r[keep] ** 3) / v_box)


def union_porosity(pos, radius, box_volume: float) -> float:
    """``1 - V_union / V_box`` with ``V_union = sum V_i - sum of pairwise lens volumes``
    (triple overlaps neglected: they are rare at the overlaps left here)."""
    vol = 4.0 / 3.0 * np.pi * np.sum(radius ** 3)
    if len(pos) > 1:
        i, j, d = touching_pairs(pos, radius)
        vol -= lens_volume(radius[i], radius[j], d).sum()
    return float(1.0 - vol / box_volume)


def porosity_curve(O, soil_r, soil_pos, block_pos, block_r, block_volume_balls, box_volume,
                   thresholds):
    """Porosity against the deletion threshold (Fig. 13b).

    Returns a list of dicts ``threshold_pct``, ``n_soil``, ``porosity`` (``1 - sum of ball
    volumes / V_box``: the porosity after balancing where the kept set relaxes overlap-free, see
    :func:`srmyade.pack.threshold.curve_feasibility`) and ``porosity_union`` (before balancing:
    soil-block lens volumes subtracted).
    """
    v_s = 4.0 / 3.0 * np.pi * soil_r ** 3
    lens = np.zeros(len(soil_r))
    if len(block_pos) and len(soil_pos):
        i, j, d = touching_pairs_between(soil_pos, soil_r, block_pos, block_r)
        np.add.at(lens, i, lens_volume(soil_r[i], block_r[j], d))
    rows = []
    for t in thresholds:
        keep = O <= t / 100.0
        vb = block_volume_balls + v_s[keep].sum()
        rows.append({"threshold_pct": float(t), "n_soil": int(keep.sum()),
                     "porosity": float(1 - vb / box_volume),
                     "porosity_union": float(1 - (vb - lens[keep].sum()) / box_volume)})
    return rows


def choose_threshold(O, soil_r, block_volume_balls: float, box_volume: float,
                     target_porosity: float) -> tuple[float, np.ndarray, float]:
    """The smallest deletion threshold at which the ball-volume porosity reaches the target.

    Soil balls are kept in increasing order of ``O_i`` until ``1 - V_balls / V_box`` falls to
    ``target_porosity``; the threshold is the ``O_i`` of the last ball kept. This is the
    porosity after balancing only if the kept set relaxes overlap-free: the build checks that
    with :func:`srmyade.pack.threshold.relaxed_threshold`, which starts from this choice.

    Returns
    -------
    threshold (fraction), keep mask, porosity reached

    Raises
    ------
    InputError
        When even keeping every soil ball leaves the porosity above the target, or when the
        soil balls that overlap no block already bring it below the target.
    """
    v_s = 4.0 / 3.0 * np.pi * soil_r ** 3
    order = np.argsort(O, kind="stable")
    cum = block_volume_balls + np.cumsum(v_s[order])
    need = (1.0 - target_porosity) * box_volume
    por_all = 1 - cum[-1] / box_volume if len(cum) else 1 - block_volume_balls / box_volume
    if not len(cum) or cum[-1] < need:
        raise InputError(f"target porosity {target_porosity:.3f} cannot be reached: keeping every "
                         f"soil ball (threshold 100 %) gives {por_all:.3f}; raise "
                         "soil.target_porosity or use smaller soil balls (soil.radius_mm)")
    n0 = int(np.count_nonzero(O <= 0))
    if n0 and cum[n0 - 1] > need:
        por0 = 1 - cum[n0 - 1] / box_volume
        raise InputError(f"target porosity {target_porosity:.3f} cannot be reached: the soil balls "
                         f"that overlap no block already give {por0:.3f} (threshold 0 %); lower "
                         "soil.target_porosity")
    k = int(np.searchsorted(cum, need))
    thr = float(O[order[k]])
    keep = O <= thr
    por = float(1 - (block_volume_balls + v_s[keep].sum()) / box_volume)
    return thr, keep, por
