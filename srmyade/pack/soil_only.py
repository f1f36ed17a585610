"""A soil-only sample: the whole shear box filled with a random dense packing of the soil radii.

This is the paper's soil test (Section 4.3.1, Fig. 15a): the sieved < 10 mm matrix sheared
alone. No blocks, no Eq. 20 deletion: the random template packing (:mod:`srmyade.pack.template`,
a Lubachevsky-Stillinger-like growth with FIRE, bulk solid fraction 0.63 = random close packing
for r_min/r_max = 0.96) is scaled to ``soil.radius_mm``, randomly rotated and shifted (seeded),
tiled and cut by a box slightly larger than the cylinder (:func:`srmyade.pack.soil.soil_fill`),
and the balls poking out are pushed in by the FIRE overlap relaxation
(:func:`srmyade.pack.relax.relax_soil`), which densifies the wall layer. There is no
crystalline start: the order figures of :func:`bond_order_q6` are stored in ``sample.json``
(:func:`radial_distribution` is the other check of the tests).

Density. The paper's "about 78,000" balls of r 4.8-5.0 mm in its 560 x 400 mm box are a solid
fraction of ~0.39, below random loose packing (~0.55): no stable packing has it. We use the
densest random state this construction gives, i.e. the template's bulk solid fraction
(``solid_fraction_interior`` in ``sample.json``, 0.63-0.64); the whole box is looser by its wall
layer (``porosity_balls`` 0.41-0.43 at 10 ball diameters, 0.40-0.41 at 15, tending to 1 - 0.63 in
wide boxes).
docs/pack.md ("Soil-only sample") gives the reasons and the measured numbers.
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from srmyade.errors import InputError
from srmyade.pack.relax import overlap_stats
from srmyade.pack.sample_io import FORMAT_VERSION, save_sample
from srmyade.pack.soil import soil_fill, union_porosity
from srmyade.pack.template import template_packing
from srmyade.progress import get_logger
from srmyade.provenance import provenance, write_json

__all__ = ["soil_only_arrays", "build_soil_sample", "bond_order_q6", "radial_distribution",
           "interior_solid_fraction", "MIN_BOX_DIAMETERS", "FCC_Q6"]

_log = get_logger("pack.soil_only")
MIN_BOX_DIAMETERS = 4.0  # box diameter and height at least this many soil-ball diameters
FCC_Q6 = 0.5745  # Steinhardt Q6 of a perfect FCC lattice (12 nearest neighbours)
# how far (x r_max) the template may poke out of the box before the relaxation pushes it in
WALL_INSETS = (0.8, 0.7, 0.6, 0.5, 0.0)


def _seedseq(seed) -> np.random.SeedSequence:
    return seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)


def bond_order_q6(pos: np.ndarray, radius: np.ndarray, *, gap_factor: float = 1.2,
                  centre_mask: np.ndarray | None = None) -> dict:
    """Steinhardt bond-orientational order of the contact network (Steinhardt et al. 1983).

    Parameters
    ----------
    pos, radius : ndarray
        Centres (N, 3) and radii (N,), any length unit.
    gap_factor : float
        Neighbours: centre distance < ``gap_factor * (r_i + r_j)``.
    centre_mask : ndarray of bool, optional
        Only bonds with at least one end in the mask count (e.g. balls away from the walls,
        whose neighbours are not cut by the box).

    Returns
    -------
    dict
        ``q6_global`` (``sqrt(4 pi / 13 sum_m |<Y_6m>|^2)``, averaged over every bond: 0.5745 for
        one FCC crystal, ~``1 / sqrt(n_bonds)`` for an isotropic random packing), ``q6_local_mean``
        (mean over balls of the same quantity over each ball's own bonds: FCC 0.5745, dense random
        packings ~0.35-0.45), ``n_bonds``, ``coordination`` (bonds per ball of the mask).
    """
    from scipy.special import sph_harm_y

    pos = np.asarray(pos, float)
    radius = np.asarray(radius, float)
    tree = cKDTree(pos)
    pairs = tree.query_pairs(gap_factor * 2.0 * float(radius.max()), output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    dv = pos[j] - pos[i]
    d = np.linalg.norm(dv, axis=1)
    ok = d < gap_factor * (radius[i] + radius[j])
    if centre_mask is not None:
        ok &= centre_mask[i] | centre_mask[j]
    i, j, dv, d = i[ok], j[ok], dv[ok], d[ok]
    if not len(d):
        return {"q6_global": float("nan"), "q6_local_mean": float("nan"), "n_bonds": 0,
                "coordination": 0.0}
    theta = np.arccos(np.clip(dv[:, 2] / d, -1.0, 1.0))
    phi = np.arctan2(dv[:, 1], dv[:, 0])
    m = np.arange(-6, 7)
    Y = sph_harm_y(6, m[:, None], theta[None, :], phi[None, :])  # (13, n_bonds)
    q_global = float(np.sqrt(4 * np.pi / 13 * np.sum(np.abs(Y.mean(axis=1)) ** 2)))
    n = len(pos)
    acc = np.zeros((13, n), complex)
    cnt = np.zeros(n)
    # Y_6m(-n) = (-1)^6 Y_6m(n) = Y_6m(n): both ends of a bond get the same harmonics
    for end in (i, j):
        for k in range(13):
            np.add.at(acc[k], end, Y[k])
        np.add.at(cnt, end, 1.0)
    sel = cnt > 0 if centre_mask is None else (cnt > 0) & centre_mask
    q_loc = np.sqrt(4 * np.pi / 13 * np.sum(np.abs(acc[:, sel] / cnt[sel]) ** 2, axis=0))
    n_mask = int(sel.sum())
    return {"q6_global": q_global, "q6_local_mean": float(q_loc.mean()) if n_mask else float("nan"),
            "n_bonds": int(len(d)), "coordination": float(cnt[sel].mean()) if n_mask else 0.0}


def radial_distribution(pos: np.ndarray, *, r_max: float, n_bins: int = 60,
                        centre_mask: np.ndarray | None = None,
                        volume: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Radial distribution function g(r) around the balls of ``centre_mask``.

    Parameters
    ----------
    pos : ndarray (N, 3)
        Centres.
    r_max : float
        Largest distance (the centres of ``centre_mask`` must lie at least ``r_max`` from every
        wall so their shells are complete).
    n_bins : int
    centre_mask : ndarray of bool, optional
        Reference balls (default all).
    volume : float, optional
        Volume holding ``pos`` (number density ``N / volume``); default the bounding box.

    Returns
    -------
    r : ndarray (n_bins,)
        Bin centres.
    g : ndarray (n_bins,)
        Pair density / the mean density (1 for an ideal gas; an FCC lattice has isolated
        delta peaks at d, sqrt(2) d, sqrt(3) d, 2 d; a random dense packing a split second peak
        at sqrt(3) d and 2 d and g -> 1 beyond ~3 d).
    """
    pos = np.asarray(pos, float)
    ref = np.flatnonzero(centre_mask) if centre_mask is not None else np.arange(len(pos))
    if volume is None:
        volume = float(np.prod(pos.max(axis=0) - pos.min(axis=0)))
    rho = len(pos) / volume
    tree = cKDTree(pos)
    edges = np.linspace(0.0, r_max, n_bins + 1)
    counts = np.zeros(n_bins)
    for nb, p in zip(tree.query_ball_point(pos[ref], r_max), pos[ref]):
        d = np.linalg.norm(pos[nb] - p, axis=1)
        counts += np.histogram(d[d > 0], bins=edges)[0]
    shell = 4.0 / 3.0 * np.pi * (edges[1:] ** 3 - edges[:-1] ** 3)
    g = counts / (max(len(ref), 1) * rho * shell)
    return 0.5 * (edges[1:] + edges[:-1]), g


def interior_solid_fraction(pos: np.ndarray, radius: np.ndarray, *, diameter: float,
                            height: float, margin: float, n_probe: int = 200_000,
                            seed: int = 0) -> float:
    """Solid fraction of the inner cylinder ``margin`` away from the walls, floor and lid.

    Monte Carlo: ``n_probe`` uniform points of the inner cylinder (seeded), the fraction inside
    a ball (standard error ~``sqrt(f (1 - f) / n_probe)`` ~0.001).
    """
    R, Hlo, Hhi = 0.5 * diameter - margin, margin, height - margin
    if R <= 0 or Hhi <= Hlo:
        raise InputError(f"interior solid fraction: a margin of {margin:g} m leaves nothing of a "
                         f"{diameter:g} x {height:g} m box; use a larger box")
    rng = np.random.default_rng(seed)
    rr = R * np.sqrt(rng.uniform(0, 1, n_probe))
    th = rng.uniform(0, 2 * np.pi, n_probe)
    pts = np.column_stack([rr * np.cos(th), rr * np.sin(th), rng.uniform(Hlo, Hhi, n_probe)])
    d, k = cKDTree(pos).query(pts, k=4)
    inside = np.any(d < np.asarray(radius)[k], axis=1)
    return float(inside.mean())


def _check_box(diameter: float, height: float, r_max: float) -> None:
    d = 2 * r_max
    for name, v in (("box.diameter_mm", diameter), ("box.height_mm", height)):
        if v < MIN_BOX_DIAMETERS * d:
            raise InputError(f"{name} = {v * 1e3:g} mm is {v / d:.1f} soil-ball diameters; a soil "
                             f"sample needs >= {MIN_BOX_DIAMETERS:g} (>= {MIN_BOX_DIAMETERS * d * 1e3:g}"
                             " mm): enlarge the box or use smaller soil.radius_mm")


def soil_only_arrays(diameter: float, height: float, r_min: float, r_max: float, *,
                     split: float | None = None, seed=None, tol: float = 0.02,
                     max_iter: int = 20000) -> tuple[dict, dict]:
    """The ``sample.npz`` arrays (SI) of a box filled with soil only.

    Parameters
    ----------
    diameter, height : float
        Box inner diameter and sample height (m).
    r_min, r_max : float
        Soil radii (m).
    split : float, optional
        Height of the ring split (default mid-height).
    seed : int or SeedSequence
        Rotation and shift of the template and the relaxation (reproducible).
    tol : float
        Largest overlap left (x smaller radius; ball radius at a wall), ``sample.max_overlap``.
    max_iter : int
        FIRE step limit of one relaxation (``sample.relax_max_iter``).

    Returns
    -------
    arrays : dict
        Every contract array plus the pack extensions, with no block (``ball_owner`` all -1,
        empty block/fracture arrays, no bonds).
    info : dict
        ``wall_inset_over_r`` (the one used), ``relaxation`` (converged, iterations, max overlap)
        and ``relaxation_runs`` (every inset tried).

    Notes
    -----
    A template cut with every ball inside leaves a loose layer at each wall (solid fraction
    ~0.44 over a 10-diameter box against 0.63 in the bulk). So the template is cut by a box
    larger by ``a r_max`` on every side (balls may poke out of the real box by up to
    ``a r_max``) and the FIRE overlap relaxation (:func:`srmyade.pack.relax.relax_soil`, no
    blocks) pushes them in. The largest ``a`` of :data:`WALL_INSETS` that relaxes to ``tol``
    is kept: ``a`` = 0.7 or 0.8 (by seed) for 10-15 diameter boxes.
    """
    from srmyade.pack.relax import relax_soil

    _check_box(diameter, height, r_max)
    ss_fill, ss_relax = _seedseq(seed).spawn(2)
    runs = []
    for a in WALL_INSETS:
        e = a * r_max
        pos, rad = soil_fill(diameter + 2 * e, height + 2 * e, r_min, r_max,
                             seed=np.random.default_rng(ss_fill), compaction=1.0)
        pos[:, 2] -= e
        res = relax_soil(pos, rad, np.zeros((0, 3)), np.zeros(0), diameter=diameter,
                         height=height, tol=tol, max_iter=max_iter,
                         seed=np.random.default_rng(ss_relax), desc="relaxing the soil-only fill")
        runs.append({"wall_inset_over_r": a, "n_soil": int(len(rad)),
                     "converged": bool(res.converged), "reason": res.reason,
                     "iterations": int(res.iterations), "max_overlap": float(res.max_overlap)})
        if res.converged:
            break
    else:
        raise InputError(f"the soil-only fill did not relax to sample.max_overlap = {tol:g} "
                         f"(insets {', '.join(map(str, WALL_INSETS))} of r tried); raise "
                         "sample.relax_max_iter or sample.max_overlap")
    pos = res.pos
    n = len(rad)
    e2 = np.zeros((0, 2), np.int64)
    arrays = {
        "format_version": np.int64(FORMAT_VERSION),
        "ball_pos": pos, "ball_radius": rad, "ball_owner": np.full(n, -1, np.int64),
        "ball_in_void": np.zeros(n, bool), "bonds": e2, "bonds_intact": e2.copy(),
        "soil_overlap_degree": np.zeros(n),
        "block_size_mm": np.zeros(0), "block_volume_mm3": np.zeros(0),
        "block_class": np.zeros(0, np.int64), "block_generated_index": np.zeros(0, np.int64),
        "block_pos": np.zeros((0, 3)), "block_rotation": np.zeros((0, 3, 3)),
        "frac_center_world": np.zeros((0, 3)), "frac_half_extents": np.zeros((0, 3)),
        "frac_rotation_world": np.zeros((0, 3, 3)), "frac_block": np.zeros(0, np.int64),
        "box_diameter": np.float64(diameter), "box_height": np.float64(height),
        "box_split_z": np.float64(0.5 * height if split is None else split),
        "box_floor_z": np.float64(0.0),
    }
    info = {"wall_inset_over_r": a, "relaxation": runs[-1], "relaxation_runs": runs}
    return arrays, info


def soil_only_stats(arrays: dict, rho: float) -> dict:
    """Density and order figures of a soil-only sample (for ``sample.json``); ``rho`` is the
    soil's r_min / r_max (its template)."""
    pos, rad = arrays["ball_pos"], arrays["ball_radius"]
    D, H = float(arrays["box_diameter"]), float(arrays["box_height"])
    v_box = np.pi * 0.25 * D * D * H
    d_mean = 2.0 * float(rad.mean())
    margin = min(2.0 * d_mean, 0.25 * min(D, H))
    inner = ((np.hypot(pos[:, 0], pos[:, 1]) < 0.5 * D - margin) & (pos[:, 2] > margin)
             & (pos[:, 2] < H - margin))
    order = bond_order_q6(pos, rad, centre_mask=inner)
    tpl = template_packing(float(rho))
    return {
        "n_soil_balls": int(len(rad)),
        "box_diameters": D / d_mean, "box_heights": H / d_mean,
        "porosity_balls": float(1.0 - np.sum(4.0 / 3.0 * np.pi * rad ** 3) / v_box),
        "porosity": union_porosity(pos, rad, v_box),
        "solid_fraction_interior": interior_solid_fraction(pos, rad, diameter=D, height=H,
                                                           margin=margin),
        "interior_margin_m": margin,
        "template_solid_fraction": tpl.solid_fraction,
        "q6_global": order["q6_global"], "q6_local_mean": order["q6_local_mean"],
        "q6_fcc_reference": FCC_Q6,
        "coordination_geometric": order["coordination"],
        "paper_solid_fraction_78000_balls": None,
    }


def build_soil_sample(cfg, out_dir, *, seed=None, balance=None) -> Path:
    """Build a soil-only sample (``sample.kind: soil``): soil balls fill the whole box.

    Parameters
    ----------
    cfg : Config
        ``box`` (diameter, height, split), ``soil.radius_mm``; ``sample.vbp_pct`` and the block
        sections are ignored.
    out_dir : path
        Receives ``sample.npz``, ``sample.json``, ``sample.png``.
    seed : int, optional
        Default ``cfg.seed``.
    balance : callable, optional
        Ignored: the cut template is overlap-free (<= 0.5 % of r) and the DST consolidates it
        under gravity; recorded as ``balance: null`` in ``sample.json``.

    Returns
    -------
    Path of ``sample.npz``.

    Raises
    ------
    InputError
        Box narrower or lower than :data:`MIN_BOX_DIAMETERS` soil-ball diameters.
    """
    from srmyade.pack.plots import plot_sample

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    seed = cfg.seed if seed is None else int(seed)
    t0 = time.time()
    D, H = cfg.box.diameter_mm * 1e-3, cfg.box.height_mm * 1e-3
    r_s = np.asarray(cfg.soil.radius_mm, float) * 1e-3
    arrays, relax_info = soil_only_arrays(D, H, float(r_s[0]), float(r_s[1]),
                                          split=cfg.split_height_mm * 1e-3, seed=seed,
                                          tol=cfg.sample.max_overlap,
                                          max_iter=cfg.sample.relax_max_iter)
    stats = soil_only_stats(arrays, float(r_s[0] / r_s[1])) | relax_info
    paper_n = cfg.paper.soil_dst_balls
    v_ball = 4.0 / 3.0 * np.pi * np.mean(r_s) ** 3
    stats["paper_solid_fraction_78000_balls"] = float(paper_n * v_ball / (np.pi * 0.25 * 0.56 ** 2 * 0.4))
    ov = overlap_stats(arrays["ball_pos"], arrays["ball_radius"], arrays["ball_owner"],
                       diameter=D, height=H, floor_z=0.0)
    save_sample(out / "sample.npz", arrays)
    n = stats["n_soil_balls"]
    counts = {"n_balls": n, "n_block_balls": 0, "n_soil_balls": n, "n_void_balls": 0,
              "n_blocks": 0, "n_fractures": 0, "n_bonds": 0, "n_bonds_intact": 0,
              "variants": {v: {"n_balls": n, "n_bonds": 0} for v in ("fractured", "intact", "soil")}
              | {"unbreakable": {"n_balls": n, "n_bonds": 0, "n_clumps": 0}}}
    write_json(out / "sample.json", provenance(
        cfg, stage="build", kind="soil", seed=seed, counts=counts, **stats,
        density_definition=(
            "random dense packing: the periodic template (LS growth + FIRE, bulk solid fraction "
            "template_solid_fraction) rotated, shifted, tiled and cut by the box enlarged by "
            "wall_inset_over_r x r_max, then relaxed overlap-free into the box; "
            "solid_fraction_interior = Monte Carlo solid fraction of the cylinder interior_margin_m "
            "away from the walls; porosity_balls = 1 - sum of ball volumes / V_box (wall layer "
            "included)"),
        overlap=ov, max_overlap={k: v["max"] for k, v in ov.items()}, balance=None,
        balanced=False, wall_time_s={"total": time.time() - t0}))
    plot_sample(out / "sample.png", arrays, [],
                title=f"{cfg.name}: soil only, {n} balls, porosity {stats['porosity_balls']:.3f}")
    _log.info("soil-only sample (%d balls, interior solid fraction %.3f, Q6 %.3f) written to %s",
              n, stats["solid_fraction_interior"], stats["q6_global"], out)
    return out / "sample.npz"
