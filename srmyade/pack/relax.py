"""Geometric overlap relaxation of the soil balls among fixed block balls in the closed
cylinder, and per-pair-type overlap statistics of a sample.

This is the "balancing" of Section 4.2 done as a pure geometry problem: the soil balls move, the
block balls stay where placement put them (blocks are rigid sets that placement already made
overlap-free with each other and the walls), and the walls are the side of the cylinder, the floor
``z = 0`` and the lid ``z = H``. The harmonic overlap energy is minimised with FIRE until the largest
overlap is below a tolerance (a fraction of the smaller radius of the pair), or the search reports
that it stalled (the soil does not fit).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import cKDTree

from srmyade.pack.fire import SOIL, fire, net_force, overlap_forces
from srmyade.pack.pairs import radius_index, touching_pairs, touching_pairs_between
from srmyade.progress import get_logger, progress

__all__ = ["RelaxResult", "relax_soil", "soil_overlaps", "caged_balls", "caged_limit", "may_take_out", "overlap_stats",
           "PAIR_TYPES", "MOVING", "TRAPPED_MAX_FRACTION"]

_log = get_logger("pack")
PAIR_TYPES = ("soil_soil", "soil_block", "block_block", "soil_wall", "block_wall")
MOVING = ("all", "overlapping")  # sample.relax_moving: which soil balls a relaxation moves
HALO_OVER_R = 0.5  # moving="overlapping": neighbours within this x their radius move too
SKIN = 0.3  # neighbour-list skin of the FIRE relaxation, in units of the smallest radius
TRAPPED_MAX_FRACTION = 0.01  # at most this fraction of a soil set taken out as caged (>= 1 ball)


@dataclass
class RelaxResult:
    """Result of :func:`relax_soil`.

    Attributes
    ----------
    pos : ndarray (n, 3)
        Soil ball centres after relaxation (metres).
    max_overlap : float
        Largest overlap / smaller radius over soil-soil, soil-block and soil-wall contacts.
    converged : bool
        ``max_overlap <= tol``.
    iterations : int
        FIRE steps taken.
    reason : str
        ``"converged"``, ``"stalled"`` (no progress for ``patience`` steps: the soil does not fit)
        or ``"max_iter"``.
    history : list of (iteration, max_overlap, energy)
        Sampled every 100 steps (energy in units of the reference radius squared).
    """

    pos: np.ndarray
    max_overlap: float
    converged: bool
    iterations: int
    reason: str
    history: list = field(default_factory=list)
    n_moving: int | None = None


def _soil_pairs(x, r, cut_extra):
    t = cKDTree(x)
    p = t.query_pairs(2.0 * float(r.max()) + cut_extra, output_type="ndarray")
    if len(p) == 0:
        return np.zeros((0, 2), np.int64)
    d = np.linalg.norm(x[p[:, 0]] - x[p[:, 1]], axis=1)
    return p[d < r[p[:, 0]] + r[p[:, 1]] + cut_extra]


def _block_pairs(x, r, bidx, xb, rb, cut_extra):
    """Soil-block pairs closer than ``r_i + rb_j + cut_extra`` (by radius class: the soil beside
    small block balls queries them at its own reach)."""
    if not bidx:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    i, j, _ = touching_pairs_between(x, r, xb, rb, gap=cut_extra, index_b=bidx)
    return i, j


def _forces(x, r, pairs, bi, bj, xb, rb, R, H, rng):
    """Harmonic overlap forces (stiffness 1) on the soil balls, the largest overlap ratio and
    the energy."""
    n = len(x)
    F = np.zeros((n, 3))
    worst, energy = 0.0, 0.0
    for pf, reaction in ((overlap_forces(pairs[:, 0], pairs[:, 1], x, r, distance="linalg",
                                         rng=rng), True),
                         (overlap_forces(bi, bj, x, r, x_j=xb, r_j=rb, distance="linalg",
                                         rng=rng), False)):
        if len(pf.i):
            F += net_force(n, pf, reaction=reaction)
            worst = max(worst, float(np.max(pf.ratio)))
            energy += 0.5 * float(pf.overlap @ pf.overlap)
    rho = np.hypot(x[:, 0], x[:, 1])
    for ov, direction in ((rho + r - R, None), (r - x[:, 2], 1.0), (x[:, 2] + r - H, -1.0)):
        hit = ov > 0
        if not np.any(hit):
            continue
        if direction is None:  # side wall: push towards the axis
            u = -x[hit, :2] / np.maximum(rho[hit], 1e-12)[:, None]
            F[hit, :2] += u * ov[hit, None]
        else:
            F[hit, 2] += direction * ov[hit]
        worst = max(worst, float(np.max(ov[hit] / r[hit])))
        energy += 0.5 * float(ov[hit] @ ov[hit])
    return F, worst, energy


def relax_soil(soil_pos, soil_r, block_pos, block_r, *, diameter: float, height: float,
               block_owner=None, block_centres=None, tol: float = 0.02, max_iter: int = 20000,
               patience: int = 400, escape_rounds: int = 12, seed=None,
               desc: str = "relaxing soil overlaps", moving: str = "all",
               skin: float = SKIN) -> RelaxResult:
    """Push overlapping soil balls apart among fixed block balls inside the closed cylinder.

    Parameters
    ----------
    soil_pos : ndarray (n, 3)
        Soil centres (m); the floor is at ``z = 0``, the axis at ``x = y = 0``.
    soil_r : ndarray (n,)
        Soil radii (m), unchanged.
    block_pos, block_r : ndarray (m, 3), (m,)
        Block balls, fixed (every ball of the ``intact`` set, so both variants are covered).
    diameter, height : float
        Box size (m).
    block_owner : ndarray (m,) int, optional
        Block of each block ball (for the escape moves); default: one block.
    block_centres : ndarray (K, 3), optional
        Centre of each block (the SH origin: generated blocks are star-shaped about it);
        default: the mean of its balls.
    tol : float
        Stop when every soil contact overlaps by at most ``tol`` x the smaller radius of the pair
        (the ball radius for a wall).
    max_iter : int
        FIRE step limit over all rounds.
    patience : int
        A round ends ("stalled") when the largest overlap has not fallen by 10 % in this many
        steps.
    escape_rounds : int
        After a stalled round, the soil balls still overlapping anything by more than ``tol``
        (worst first, at most 2 % of the soil) move to the nearest spot clear of the blocks and
        walls (preferably of the soil too): radially out of the block they are entangled with, or
        along random directions, or anywhere in the box; then FIRE runs again. At most this many
        rounds, and the relaxation gives up after 3 rounds without a 10 % gain.
    seed : int, optional
        Only used to pick directions for coincident centres.
    moving : {"all", "overlapping"}
        ``"all"``: every soil ball moves. ``"overlapping"``: only the soil balls that overlap
        something at the start, and their soil neighbours within ``HALO_OVER_R`` of their radius,
        move; the others stay where they are and act as fixed obstacles (each its own one-ball
        "block" for the escape moves). Those did not overlap anything and never move, so the
        result meets ``tol`` over the whole set exactly as ``"all"`` does; it is another local
        minimum, found at the cost of the moving balls only (``sample.relax_moving``, docs/pack.md).
    skin : float
        Neighbour-list skin in units of the smallest radius (``sample.relax_skin``): the lists
        hold the pairs closer than contact plus the skin and are rebuilt when a ball has moved
        half of it. For speed: every listed pair is checked each step; a wider skin means fewer
        rebuilds and longer lists. It changes the order of the force sums, so a relaxation that
        stalls and escapes (chaotic) may end in another local minimum.

    Returns
    -------
    RelaxResult

    Raises
    ------
    ValueError
        Bad shapes, non-positive radii or tolerance.

    Notes
    -----
    Energy ``E = 1/2 sum(delta^2)`` over soil-soil, soil-block and soil-wall overlaps ``delta``
    (unit stiffness, unit mass; lengths scaled by the smallest radius), minimised with FIRE
    (Bitzek et al., Phys. Rev. Lett. 97, 170201, 2006; semi-implicit Euler, velocity reset on
    ``F . v < 0``). Steps are capped at 0.1 of the smallest radius; neighbour lists (``cKDTree``,
    soil-soil and soil-block pairs, skin ``skin`` r_min) are rebuilt when a ball has moved half the
    skin. The cost of a step is linear in the number of contacts.

    A soil ball that Eq. 20 kept with a large overlap can sit behind the first layer of a block's
    balls, where the ball forces balance (a local minimum of ``E`` inside the block); the escape
    moves put such balls outside. If the soil volume exceeds what the space between the blocks
    holds, ``E`` stalls at a positive value (a jammed packing) in every round: that is reported
    (``converged`` False), not hidden.
    """
    x0 = np.asarray(soil_pos, float)
    r = np.asarray(soil_r, float)
    xb = np.asarray(block_pos, float).reshape(-1, 3)
    rb = np.asarray(block_r, float).reshape(-1)
    if x0.ndim != 2 or x0.shape[1] != 3 or len(r) != len(x0):
        raise ValueError(f"soil_pos {x0.shape} and soil_r {r.shape}: need (n, 3) and (n,)")
    if len(rb) != len(xb):
        raise ValueError(f"block_pos {xb.shape} and block_r {rb.shape} differ in length")
    if (len(r) and r.min() <= 0) or (len(rb) and rb.min() <= 0):
        raise ValueError("radii must be positive")
    if not tol > 0:
        raise ValueError(f"tol = {tol}: must be > 0")
    if not skin > 0:
        raise ValueError(f"skin = {skin}: must be > 0")
    if moving not in MOVING:
        raise ValueError(f"moving = {moving!r}: one of {MOVING}")
    if len(x0) == 0:
        return RelaxResult(x0.copy(), 0.0, True, 0, "converged", n_moving=0)
    own = np.zeros(len(rb), np.int64) if block_owner is None else np.asarray(block_owner, np.int64)
    if len(own) != len(rb):
        raise ValueError(f"block_owner has {len(own)} entries for {len(rb)} block balls")
    if moving == "overlapping":
        return _relax_overlapping(x0, r, xb, rb, own, block_centres, diameter=diameter,
                                  height=height, tol=tol, max_iter=max_iter, patience=patience,
                                  escape_rounds=escape_rounds, seed=seed, desc=desc, skin=skin)
    rng = np.random.default_rng(seed)
    s = float(min(r.min(), rb.min() if len(rb) else r.min()))  # length unit
    x, r_, xb_, rb_ = x0 / s, r / s, xb / s, rb / s
    R, H = 0.5 * diameter / s, height / s
    tb = cKDTree(xb_) if len(xb_) else None
    bidx = radius_index(xb_, rb_)
    cen = _centres(xb, own, block_centres) / s if len(rb) else np.zeros((0, 3))
    geo = (r_, xb_, rb_, tb, R, H, bidx)
    history: list = []
    it_total, worst, reason = 0, np.inf, "max_iter"
    with progress(total=max_iter, desc=desc, unit="step") as bar:
        best_round, idle = np.inf, 0
        for rnd in range(escape_rounds + 1):
            x, worst, reason, n_it = _fire(x, geo, tol, max_iter - it_total, patience, rng,
                                           history, it_total, bar, skin)
            it_total += n_it
            _log.debug("relaxation round %d: %s after %d steps, max overlap %.4f", rnd, reason,
                       n_it, worst)
            if worst < 0.9 * best_round:
                best_round, idle = worst, 0
            else:
                idle += 1
            if reason != "stalled" or rnd == escape_rounds or idle >= 3:
                break
            if not _escape(x, geo, own, cen, tol, rng):
                break  # nothing trapped in a block: the soil is jammed
    return RelaxResult(x * s, float(worst), reason == "converged", int(it_total), reason, history,
                       n_moving=len(x))


def _centres(xb, own, block_centres) -> np.ndarray:
    """Each block's centre: ``block_centres``, or the mean of its balls."""
    if block_centres is not None:
        return np.asarray(block_centres, float).reshape(-1, 3)
    if not len(xb):
        return np.zeros((0, 3))
    K = int(own.max()) + 1
    cnt = np.maximum(np.bincount(own, minlength=K), 1)
    return np.column_stack([np.bincount(own, xb[:, k], K) for k in range(3)]) / cnt[:, None]


def _relax_overlapping(x0, r, xb, rb, own, block_centres, *, diameter, height, tol, max_iter,
                       patience, escape_rounds, seed, desc, skin) -> RelaxResult:
    """:func:`relax_soil` with ``moving="overlapping"``: the balls overlapping anything and their
    neighbours move among the blocks and the other soil balls, held fixed. When that stalls, a
    second pass moves the balls still overlapping beyond ``tol`` and their neighbours, the fixed
    ones among them included (a ball fenced in by fixed soil is freed)."""
    x = x0.copy()
    cen = _centres(xb, own, block_centres)
    worst = soil_overlaps(x, r, xb, rb, diameter=diameter, height=height)
    res, moved, it_total, history = None, np.zeros(len(x), bool), 0, []
    for limit in (0.0, tol):  # pass 1: every overlap; pass 2: what is left beyond tol
        hit = np.flatnonzero(worst > limit)
        if not len(hit):
            break
        reach = r[hit] * (1.0 + HALO_OVER_R) + float(r.max())
        near = cKDTree(x).query_ball_point(x[hit], reach)
        mov = np.zeros(len(x), bool)
        mov[np.concatenate([np.asarray(n, np.int64) for n in near])] = True
        mov[hit] = True
        idx, fixed = np.flatnonzero(mov), np.flatnonzero(~mov)
        _log.info("%s: %d of %d soil balls move (%d overlap), %d held fixed", desc, len(idx),
                  len(x), len(hit), len(fixed))
        obs_own = np.concatenate([own, len(cen) + np.arange(len(fixed), dtype=np.int64)])
        res = relax_soil(x[idx], r[idx], np.vstack([xb, x[fixed]]), np.concatenate([rb, r[fixed]]),
                         diameter=diameter, height=height, block_owner=obs_own,
                         block_centres=np.vstack([cen, x[fixed]]), tol=tol,
                         max_iter=max(1, max_iter - it_total), patience=patience,
                         escape_rounds=escape_rounds, seed=seed, desc=desc, skin=skin)
        x[idx] = res.pos
        moved |= mov
        history += [(it_total + h[0], *h[1:]) for h in res.history]
        it_total += res.iterations
        if res.converged or it_total >= max_iter:
            break
        worst = soil_overlaps(x, r, xb, rb, diameter=diameter, height=height)
    if res is None:
        return RelaxResult(x, float(max(worst.max(), 0.0)), True, 0, "converged", n_moving=0)
    # the largest overlap of the whole set (the fixed balls' own are <= the last pass's limit)
    worst = soil_overlaps(x, r, xb, rb, diameter=diameter, height=height)
    return RelaxResult(x, float(max(worst.max(), 0.0)), res.converged, it_total, res.reason,
                       history, n_moving=int(moved.sum()))


def _fire(x, geo, tol, budget, patience, rng, history, it0, bar, skin):
    """One FIRE round (:func:`srmyade.pack.fire.fire`, :data:`SOIL` constants); returns
    (x, worst, reason, iterations)."""
    r_, xb_, rb_, tb, R, H, bidx = geo
    nb = {}
    best = {"worst": np.inf, "it": 0}

    def rebuild(y):
        nb["pairs"] = _soil_pairs(y, r_, skin)
        nb["block"] = _block_pairs(y, r_, bidx, xb_, rb_, skin)
        nb["ref"] = y.copy()

    def forces(y):  # the lists are refreshed before the evaluation
        if np.max(np.linalg.norm(y - nb["ref"], axis=1)) > 0.5 * skin:
            rebuild(y)
        F, worst, energy = _forces(y, r_, nb["pairs"], *nb["block"], xb_, rb_, R, H, rng)
        return F, (worst, energy)

    def stop(steps, info):
        it = steps + 1
        worst = info[0]
        if (it0 + it) % 100 == 0:
            history.append((it0 + it, *info))
            bar.update(100)
        if worst <= tol:
            return "converged"
        if worst < 0.9 * best["worst"]:
            best["worst"], best["it"] = worst, it
        elif it - best["it"] > patience:
            return "stalled"
        return None

    rebuild(x)
    run = fire(x, forces, stop, max_steps=budget, params=SOIL)
    worst, energy = run.info if run.info is not None else (np.inf, np.inf)
    it = run.steps + (run.reason is not None)  # the stopping evaluation counts as a step
    history.append((it0 + it, worst, energy))
    return run.x, worst, run.reason or "max_iter", it


def _clearance(pts, tree, rad, skip=-1, k=8):
    """Distance from each point to the nearest surface among the ``k`` nearest balls of
    ``tree`` (inf if the tree is empty), ignoring ball ``skip``."""
    out = np.full(len(pts), np.inf)
    if tree is None or tree.n == 0 or len(pts) == 0:
        return out
    k = min(k, tree.n)
    d, j = tree.query(pts, k=k)
    d, j = d.reshape(len(pts), k), j.reshape(len(pts), k)
    gap = d - rad[j]
    gap[j == skip] = np.inf
    return gap.min(axis=1)


def _ray_candidates(p0, ri, directions, reach):
    """Points at steps of ``ri / 4`` along each unit vector of ``directions`` from ``p0``, out to
    ``reach * ri``.

    ``reach`` is the distance the escape means (a block's extent + 2 ri, or 4 ri; in units of the
    smallest radius), and the rays go ``ri`` times further: far enough to leave a cluster of
    blocks, not only the one block. Every sample recorded in docs/ was relaxed so; rays cut at
    ``reach`` itself (tried 2026-12-25) leave more balls caged (the demo's 0.49 set stalled with
    3), so the longer rays are kept on purpose."""
    t = ri * np.arange(0.25, reach + 0.25, 0.25)
    return (p0[None, None, :] + t[None, :, None] * directions[:, None, :]).reshape(-1, 3)


def _free_spot(p0, ri, geo, soil_tree, soil_r, self_index, directions, reach, rng):
    """A new centre for a stuck ball of radius ``ri`` at ``p0``: the nearest candidate clear of
    the blocks, the walls and the other soil balls; else the candidate clear of the blocks and
    walls with the most room among the soil. Candidates: steps of ri/4 along ``directions`` out to
    ``reach * ri`` (:func:`_ray_candidates`), and 4000 random points in the box. None if no
    candidate clears the blocks."""
    r_, xb_, rb_, tb, R, H, bidx = geo
    near = _ray_candidates(p0, ri, directions, reach)
    n = 4000
    rr, ang = (R - ri) * np.sqrt(rng.uniform(size=n)), rng.uniform(0, 2 * np.pi, n)
    far = np.column_stack([rr * np.cos(ang), rr * np.sin(ang), rng.uniform(ri, H - ri, n)])
    pts = np.vstack([near, far])
    wall = np.minimum.reduce([R - np.hypot(pts[:, 0], pts[:, 1]), pts[:, 2], H - pts[:, 2]])
    pts = pts[wall >= ri]
    pts = pts[_clearance(pts, tb, rb_) >= ri]
    if not len(pts):
        return None
    dist = np.linalg.norm(pts - p0, axis=1)
    cs = _clearance(pts, soil_tree, soil_r, self_index)
    clear = cs >= ri
    if np.any(clear):
        return pts[np.flatnonzero(clear)[np.argmin(dist[clear])]]
    return pts[int(np.argmax(cs - 1e-3 * dist))]


def _block_overlaps(x, r, bidx, xb, rb):
    """Touching soil-block pairs and their overlap / the smaller radius."""
    bi, bj = _block_pairs(x, r, bidx, xb, rb, 0.0)
    ov = (r[bi] + rb[bj] - np.linalg.norm(x[bi] - xb[bj], axis=1)) / np.minimum(r[bi], rb[bj])
    return bi, bj, ov


def _worst_overlaps(x, geo, own):
    """Each soil ball's largest overlap / smaller radius over its wall, block-ball and soil
    contacts, and the block of its deepest block contact (-1: none)."""
    r_, xb_, rb_, tb, R, H, bidx = geo
    worst = np.max(np.column_stack([np.hypot(x[:, 0], x[:, 1]) + r_ - R, r_ - x[:, 2],
                                    x[:, 2] + r_ - H]), axis=1) / r_
    block_of = np.full(len(x), -1)
    bi, bj, ov = _block_overlaps(x, r_, bidx, xb_, rb_)
    if len(bi):
        o = np.argsort(ov)  # the last write per ball is its deepest block contact
        block_of[bi[o]] = own[bj[o]]
        np.maximum.at(worst, bi, ov)
    pairs = _soil_pairs(x, r_, 0.0)
    if len(pairs):
        i, j = pairs[:, 0], pairs[:, 1]
        ov = (r_[i] + r_[j] - np.linalg.norm(x[i] - x[j], axis=1)) / np.minimum(r_[i], r_[j])
        np.maximum.at(worst, i, ov)
        np.maximum.at(worst, j, ov)
    return worst, block_of


def soil_overlaps(soil_pos, soil_r, block_pos, block_r, *, diameter: float,
                  height: float, blocks_only: bool = False) -> np.ndarray:
    """Each soil ball's largest overlap / smaller radius with the walls, the block balls and the
    other soil balls (the measure :func:`relax_soil` relaxes below ``tol``), or with the block
    balls alone.

    Parameters
    ----------
    soil_pos, soil_r : ndarray (n, 3), (n,)
        Soil centres and radii (m).
    block_pos, block_r : ndarray (m, 3), (m,)
        Block balls (m).
    diameter, height : float
        Box (m); floor at ``z = 0``, axis at ``x = y = 0``.
    blocks_only : bool
        Only the contacts with block balls (what cages a ball against the fixed blocks).

    Returns
    -------
    ndarray (n,)
        Largest overlap ratio of each soil ball (negative: clear of everything by that much,
        relative to its wall distances); with ``blocks_only``, -1 for a ball that touches no
        block ball.
    """
    x = np.asarray(soil_pos, float).reshape(-1, 3)
    r = np.asarray(soil_r, float)
    xb = np.asarray(block_pos, float).reshape(-1, 3)
    rb = np.asarray(block_r, float)
    if not len(x):
        return np.zeros(0)
    s = float(min(r.min(), rb.min() if len(rb) else r.min()))
    xs, rs, xb_, rb_ = x / s, r / s, xb / s, rb / s
    bidx = radius_index(xb_, rb_)
    if blocks_only:
        worst = np.full(len(x), -1.0)
        bi, _, ov = _block_overlaps(xs, rs, bidx, xb_, rb_)
        np.maximum.at(worst, bi, ov)
        return worst
    geo = (rs, xb_, rb_, cKDTree(xb_) if len(xb_) else None, 0.5 * diameter / s, height / s, bidx)
    return _worst_overlaps(xs, geo, np.zeros(len(rb), np.int64))[0]


def caged_balls(res: RelaxResult, soil_r, block_pos, block_r, *, diameter: float,
                height: float, tol: float) -> np.ndarray:
    """The soil balls a stalled relaxation left caged against the fixed blocks (docs/pack.md,
    *Caged soil balls*).

    Parameters
    ----------
    res : RelaxResult
        The stalled relaxation (its ``pos`` are the soil centres).
    soil_r : ndarray (n,)
        Soil radii of that relaxation (m).
    block_pos, block_r : ndarray
        The fixed block balls (m).
    diameter, height : float
        Box (m).
    tol : float
        ``sample.max_overlap``: a ball is caged when it still overlaps a *block* ball by more
        than this (x the smaller radius); soil-soil and wall overlaps do not count.

    Returns
    -------
    ndarray of bool (n,)
        The caged balls. Callers take them out only when there are at most
        :func:`caged_limit` of them (:func:`may_take_out`); more would hide that the set does
        not fit.
    """
    ov = soil_overlaps(res.pos, soil_r, block_pos, block_r, diameter=diameter, height=height,
                       blocks_only=True)
    return ov > tol


def caged_limit(n_set: int) -> float:
    """Most caged balls that may be taken out of a soil set of ``n_set`` balls:
    ``TRAPPED_MAX_FRACTION`` of it, or one ball."""
    return max(1.0, TRAPPED_MAX_FRACTION * n_set)


def may_take_out(n_caged: int, n_set: int, already: int = 0) -> bool:
    """True when ``n_caged`` caged balls (at least one) are few enough to take out of a set of
    ``n_set``: with the ``already`` taken out before, within :func:`caged_limit`."""
    return 0 < n_caged <= caged_limit(n_set) - already


def _escape(x, geo, own, cen, tol, rng) -> bool:
    """Move every soil ball still overlapping anything by more than ``tol`` (worst first) to the
    nearest spot clear of the blocks and walls, preferring spots clear of the soil too (in
    place). Returns whether any ball moved."""
    r_, xb_, rb_, tb, R, H, bidx = geo
    n = len(x)
    worst, block_of = _worst_overlaps(x, geo, own)
    stuck = np.flatnonzero(worst > tol)
    if not len(stuck):
        return False
    # worst first, at most 2 % of the soil per round (a jammed packing is not fixed by moves)
    stuck = stuck[np.argsort(-worst[stuck], kind="stable")][:max(20, int(0.02 * n))]
    u = rng.normal(size=(48, 3))
    dirs0 = u / np.linalg.norm(u, axis=1)[:, None]
    soil_tree = cKDTree(x)  # positions of balls moved below are not updated: FIRE sorts it out
    moved = False
    for i in stuck:
        k = int(block_of[i])
        if k >= 0:  # out of the block it is most entangled with, radially first
            radial = x[i] - cen[k]
            reach = float(np.max(np.linalg.norm(xb_[own == k] - cen[k], axis=1))) + 2.0 * r_[i]
        else:
            radial, reach = -np.array([x[i, 0], x[i, 1], 0.0]), 4.0 * r_[i]
        nr = np.linalg.norm(radial)
        dirs = np.vstack([radial / nr, dirs0]) if nr > 1e-9 else dirs0
        y = _free_spot(x[i], r_[i], geo, soil_tree, r_, int(i), dirs, reach, rng)
        if y is not None:
            x[i] = y
            moved = True
    return moved


def _ratio_summary(ratio: np.ndarray) -> dict:
    if len(ratio) == 0:
        return {"n_overlapping": 0, "max": 0.0, "median": 0.0, "p90": 0.0, "p99": 0.0}
    return {"n_overlapping": int(len(ratio)), "max": float(ratio.max()),
            "median": float(np.median(ratio)), "p90": float(np.percentile(ratio, 90)),
            "p99": float(np.percentile(ratio, 99))}


def wall_overlaps(pos, radius, *, diameter: float, height: float, floor_z: float = 0.0) -> np.ndarray:
    """Overlap depth (m; negative: a gap) of every ball with the exact cylinder's side, floor and
    lid, as columns of an (N, 3) array."""
    pos = np.asarray(pos, float)
    r = np.asarray(radius, float)
    z = pos[:, 2] - floor_z
    return np.column_stack([np.hypot(pos[:, 0], pos[:, 1]) + r - 0.5 * diameter, r - z, z + r - height])


def overlap_stats(pos, radius, owner, *, diameter: float, height: float,
                  floor_z: float = 0.0) -> dict:
    """Overlap / smaller radius per pair type, over the overlapping pairs only.

    Parameters
    ----------
    pos, radius, owner : ndarray
        Ball centres (m), radii (m) and owners (-1 soil, k >= 0 block k).
    diameter, height, floor_z : float
        The cylinder (axis at x = y = 0).

    Returns
    -------
    dict
        For each of :data:`PAIR_TYPES` a dict ``n_overlapping, max, median, p90, p99``
        (ratios; 0 when nothing overlaps). ``block_block`` counts balls of *different* blocks
        only (balls of one block overlap by design, <= 1 %); walls use the ball radius.
    """
    pos = np.asarray(pos, float)
    r = np.asarray(radius, float)
    own = np.asarray(owner)
    if len(r) != len(pos) or len(own) != len(pos):
        raise ValueError("pos, radius and owner must have the same length")
    out = {}
    i, j, d = touching_pairs(pos, r)  # by radius class: the paper sample's 5.5 M balls fit
    ov = r[i] + r[j] - d
    ratio = ov / np.minimum(r[i], r[j])
    o0, o1 = own[i], own[j]
    hit = ov > 0
    kinds = {"soil_soil": (o0 < 0) & (o1 < 0), "soil_block": (o0 < 0) ^ (o1 < 0),
             "block_block": (o0 >= 0) & (o1 >= 0) & (o0 != o1)}
    for name, m in kinds.items():
        out[name] = _ratio_summary(ratio[hit & m])
    w = np.max(wall_overlaps(pos, r, diameter=diameter, height=height, floor_z=floor_z), axis=1) / r
    out["soil_wall"] = _ratio_summary(w[(w > 0) & (own < 0)])
    out["block_wall"] = _ratio_summary(w[(w > 0) & (own >= 0)])
    return out
