"""Ball model of one block: cut the template packing by the shape, densify the surface layer,
mark fracture voids, bond (Section 3.3 of Zhang et al. 2021).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from srmyade.pack.bonds import bond_components, bond_pairs, coordination_number
from srmyade.pack.fire import PACKING, fire, net_force, overlap_forces
from srmyade.pack.shapes import shape_volume, sphere_directions
from srmyade.pack.template import template_packing
from srmyade.pack.voids import as_fractures, balls_in_voids

__all__ = ["BlockBalls", "block_balls", "max_overlap_ratio"]

_DIRS = sphere_directions(26)
_DIRS_FINE = sphere_directions(160)  # final check: gaps between probes < 1 % of r
_BAND = 3.0     # surface layer relaxed and densified: balls within 3 r_max of the surface
_GROWTH = 0.03  # radius growth of the mobile balls per densification round


@dataclass
class BlockBalls:
    """The ball model of one block, in the block frame (lengths in the caller's unit).

    Attributes
    ----------
    pos, radius : ndarray
        Centres (N, 3) and radii (N,) of every ball (the ``intact`` set).
    in_void : ndarray of bool (N,)
        Balls meeting a fracture void (absent in the ``fractured`` and ``unbreakable`` sets).
    bonds : ndarray (M, 2)
        Bonds of the fractured set (no void ball, no bond crossing a void).
    bonds_intact : ndarray (M2, 2)
        Bonds with the fractures ignored.
    volume : float
        Block volume used for the solid fraction.
    stats : dict
        ``solid_fraction`` (all balls / volume), ``solid_fraction_fractured``,
        ``coordination_intact``, ``coordination_fractured``, ``components_intact``,
        ``components_fractured``, ``max_overlap`` (/ smaller radius), ``n_cut`` (template
        balls), ``n_added`` (gap filling), ``n_removed``, ``n_rattlers_attached``,
        ``relax_iterations``...
    """

    pos: np.ndarray
    radius: np.ndarray
    in_void: np.ndarray
    bonds: np.ndarray
    bonds_intact: np.ndarray
    volume: float
    stats: dict = field(default_factory=dict)

    @property
    def n(self) -> int:
        return len(self.radius)


def max_overlap_ratio(pos: np.ndarray, radius: np.ndarray) -> float:
    """Largest ``(r_i + r_j - d) / min(r_i, r_j)`` over all pairs (0 when none overlap)."""
    if len(pos) < 2:
        return 0.0
    tree = cKDTree(pos)
    p = tree.query_pairs(2.0 * radius.max(), output_type="ndarray")
    if not len(p):
        return 0.0
    d = np.linalg.norm(pos[p[:, 1]] - pos[p[:, 0]], axis=1)
    ov = (radius[p[:, 0]] + radius[p[:, 1]] - d) / np.minimum(radius[p[:, 0]], radius[p[:, 1]])
    return float(max(ov.max(), 0.0))


def _outside_fraction(contains, pos, reach, dirs_=_DIRS):
    """Per ball: fraction of probe points at ``pos + reach * u_k`` outside, and the mean
    outward direction of those points."""
    if len(pos) == 0:
        return np.zeros(0), np.zeros((0, 3))
    pts = pos[:, None, :] + reach[:, None, None] * dirs_[None, :, :]
    out = ~contains(pts.reshape(-1, 3)).reshape(len(pos), len(dirs_))
    frac = out.mean(axis=1)
    dirs = out.astype(float) @ dirs_
    nrm = np.linalg.norm(dirs, axis=1)
    dirs = dirs / np.maximum(nrm, 1e-12)[:, None]
    return frac, dirs


def _cut_template(contains, lo, hi, r_max, rho, rng):
    tpl = template_packing(float(rho))
    s = r_max / float(tpl.radius.max())
    L = tpl.box
    centre = 0.5 * (lo + hi)
    half = 0.5 * np.linalg.norm(hi - lo) / s + 1.0  # template units
    c_t = rng.uniform(0.0, L, 3)
    rot = Rotation.random(random_state=rng).as_matrix()
    kmin = np.floor((c_t - half) / L).astype(int)
    kmax = np.floor((c_t + half) / L).astype(int)
    shifts = np.array(np.meshgrid(*[np.arange(kmin[k], kmax[k] + 1) for k in range(3)],
                                  indexing="ij")).reshape(3, -1).T * L
    q = (tpl.pos[None, :, :] + shifts[:, None, :]).reshape(-1, 3) - c_t
    r = np.tile(tpl.radius, len(shifts)) * s
    keep = np.einsum("ij,ij->i", q, q) <= half ** 2
    x = centre + (q[keep] * s) @ rot.T
    r = r[keep]
    box = np.all((x >= lo - r_max) & (x <= hi + r_max), axis=1)
    x, r = x[box], r[box]
    inside = contains(x)
    return x[inside], r[inside]


def _admissible_radius(tree, pos, radius, x, k=12):
    """Largest radius a ball centred at each ``x`` can have without touching any ball."""
    if len(pos) == 0:
        return np.full(len(x), np.inf)
    k = min(k, len(pos))
    d, j = tree.query(x, k=k)
    d, j = d.reshape(len(x), k), j.reshape(len(x), k)
    return np.min(d - radius[j], axis=1)


def _fill_gaps(sdf, pos, radius, lo, hi, r_min, r_max, wall_tol, rng, n_candidates, *,
               max_overlap, region=None, rounds=4, budget=np.inf):
    """Greedy gap filling: random candidate centres in the void, each given the largest radius in
    ``[r_min, r_max]`` that keeps every overlap below ``max_overlap * r_min`` and the ball inside
    the surface (depth + ``wall_tol``); accepted largest-first, repeated ``rounds`` times.

    ``region(depth) -> bool`` limits the candidates (e.g. to the surface band); no more balls
    are added once their volume exceeds ``budget``. Returns (pos, radius, number added).
    """
    cand = rng.uniform(lo, hi, (n_candidates, 3))
    depth = sdf.depth(cand)
    ok = depth + wall_tol >= r_min
    if region is not None:
        ok &= region(depth)
    cand, wall = cand[ok], np.minimum(depth[ok] + wall_tol, r_max)
    slack = 0.99 * max_overlap * r_min
    n0 = len(pos)
    for _ in range(rounds):
        if len(cand) == 0 or budget <= 0:
            break
        a = np.minimum(_admissible_radius(cKDTree(pos), pos, radius, cand) + slack, wall)
        ok = a >= r_min
        cand, wall, a = cand[ok], wall[ok], a[ok]
        if len(cand) == 0:
            break
        order = np.argsort(-a)[:4000]
        c, ac = cand[order], a[order]
        # conflicts among the candidates of this round: accept greedily, largest first
        nb = cKDTree(c).query_ball_point(c, 2.0 * r_max)
        taken = np.zeros(len(c), bool)
        for q in range(len(c)):
            nq = np.asarray(nb[q], int)
            nq = nq[taken[nq]]
            if len(nq) and np.any(np.linalg.norm(c[nq] - c[q], axis=1) < ac[nq] + ac[q] - slack):
                continue
            taken[q] = True
            budget -= 4.0 / 3.0 * np.pi * ac[q] ** 3
            if budget <= 0:
                break
        pos = np.vstack([pos, c[taken]])
        radius = np.concatenate([radius, ac[taken]])
        rest = np.ones(len(cand), bool)
        rest[order[taken]] = False
        cand, wall = cand[rest], wall[rest]
    return pos, radius, len(pos) - n0


def _fit_mobile(sdf, pos, radius, mobile, wall_tol, max_overlap, r_min):
    """Shrink mobile balls until no overlap exceeds ``max_overlap`` of the smaller radius
    (fixed balls keep theirs) and none pokes out beyond ``wall_tol``; drop mobile balls that
    would fall below ``r_min``. Returns (pos, radius, mobile)."""
    radius = radius.copy()
    p = cKDTree(pos).query_pairs(2.0 * radius.max(), output_type="ndarray")
    if len(p):
        p = p[mobile[p[:, 0]] | mobile[p[:, 1]]]
    for _ in range(4):
        if not len(p):
            break
        i, j = p[:, 0], p[:, 1]
        d = np.linalg.norm(pos[j] - pos[i], axis=1)
        excess = radius[i] + radius[j] - d - 0.99 * max_overlap * np.minimum(radius[i], radius[j])
        bad = excess > 0
        if not np.any(bad):
            break
        i, j, excess = i[bad], j[bad], excess[bad]
        mi, mj = mobile[i], mobile[j]
        share = np.where(mi & mj, 0.5, 1.0) * excess * 1.01
        cut = np.zeros(len(radius))
        np.maximum.at(cut, i[mi], share[mi])
        np.maximum.at(cut, j[mj], share[mj])
        radius -= cut
    radius = np.where(mobile, np.minimum(radius, sdf.depth(pos) + wall_tol), radius)
    keep = ~mobile | (radius >= r_min)
    return pos[keep], radius[keep], mobile[keep]


class _SignedDistance:
    """Depth below the surface (> 0 inside) of any ``contains`` shape.

    A voxel grid of spacing ``h``: Euclidean distance transforms of the inside and outside
    voxels (error up to ``h / 2``); nodes within ``refine`` of the surface are then refined by
    bisecting ``contains`` along the grid gradient (the surface point on the normal line), so
    there the trilinear interpolation is accurate to a few per cent of ``h``.
    """

    def __init__(self, contains, lo, hi, h, refine: float = 0.0):
        from scipy import ndimage

        n = np.maximum(np.ceil((hi - lo) / h).astype(int) + 5, 4)
        self.lo = lo - 2 * h
        self.h = h
        self._nd = ndimage
        axes = [self.lo[k] + h * np.arange(n[k]) for k in range(3)]
        X, Y, Z = np.meshgrid(*axes, indexing="ij")
        ins = contains(np.column_stack([X.ravel(), Y.ravel(), Z.ravel()])).reshape(X.shape)
        d_in = ndimage.distance_transform_edt(ins) * h
        d_out = ndimage.distance_transform_edt(~ins) * h
        self.grid = np.where(ins, d_in - 0.5 * h, -(d_out - 0.5 * h))
        if refine:
            self._refine(contains, float(refine))

    def _refine(self, contains, reach):
        """Exact depth (10 bisections of ``contains`` along the grid normal) at the nodes within
        ``reach`` of the surface; a node keeps its EDT value when the bisection window
        (``+-2 h`` about the EDT estimate) does not bracket the surface."""
        h = self.h
        idx = np.argwhere(np.abs(self.grid) < reach)
        if not len(idx):
            return
        g0 = self.grid[tuple(idx.T)]
        pts = self.lo + h * idx
        nrm = self.normal(pts)
        a, b = -g0 - 2.0 * h, -g0 + 2.0 * h  # surface at pts + s * nrm, s in (a, b)
        ok = ~contains(pts + a[:, None] * nrm) & contains(pts + b[:, None] * nrm)
        for _ in range(10):  # 4 h / 2^10 < 0.004 h
            m = 0.5 * (a + b)
            inside = contains(pts + m[:, None] * nrm)
            a, b = np.where(inside, a, m), np.where(inside, m, b)
        s = -0.5 * (a + b)
        ok &= np.abs(s - g0) < h
        self.grid[tuple(idx[ok].T)] = s[ok]

    def depth(self, pts):
        c = ((pts - self.lo) / self.h).T
        return self._nd.map_coordinates(self.grid, c, order=1, mode="nearest")

    def normal(self, pts):
        """Inward unit normal (gradient of the depth) by central differences."""
        e = 0.5 * self.h
        g = np.column_stack([self.depth(pts + e * u) - self.depth(pts - e * u) for u in np.eye(3)])
        return g / np.maximum(np.linalg.norm(g, axis=1), 1e-12)[:, None]

    def depth_normal(self, pts):
        """Depth and inward unit normal (gradient of the trilinear interpolant) in one pass."""
        shape = np.array(self.grid.shape)
        c = (pts - self.lo) / self.h
        i0 = np.clip(np.floor(c).astype(int), 0, shape - 2)
        f = np.clip(c - i0, 0.0, 1.0)
        g = self.grid
        v = np.empty((len(pts), 2, 2, 2))
        for a in (0, 1):
            for b in (0, 1):
                for e in (0, 1):
                    v[:, a, b, e] = g[i0[:, 0] + a, i0[:, 1] + b, i0[:, 2] + e]
        fx, fy, fz = f[:, 0, None, None], f[:, 1, None], f[:, 2]
        vx = v[:, 0] * (1 - fx) + v[:, 1] * fx            # (P, 2, 2) over (y, z)
        vxy = vx[:, 0] * (1 - fy) + vx[:, 1] * fy          # (P, 2) over z
        d = vxy[:, 0] * (1 - fz) + vxy[:, 1] * fz
        gz = vxy[:, 1] - vxy[:, 0]
        dx = v[:, 1] - v[:, 0]
        dxy = dx[:, 0] * (1 - fy) + dx[:, 1] * fy
        gx = dxy[:, 0] * (1 - fz) + dxy[:, 1] * fz
        dy = vx[:, 1] - vx[:, 0]
        gy = dy[:, 0] * (1 - fz) + dy[:, 1] * fz
        grad = np.column_stack([gx, gy, gz])
        return d, grad / np.maximum(np.linalg.norm(grad, axis=1), 1e-12)[:, None]


def _mobile_pairs(pos, radius, mobile, cut):
    p = cKDTree(pos).query_pairs(cut, output_type="ndarray")
    return p[mobile[p[:, 0]] | mobile[p[:, 1]]] if len(p) else p.reshape(0, 2)


def _relax(sdf, pos, radius, mobile, wall_tol, max_overlap, n_iter):
    """FIRE minimisation (:func:`srmyade.pack.fire.fire`, :data:`PACKING` constants, steps
    capped at 0.05 r_min) of the harmonic overlap energy of the mobile balls: pairs among them
    and with the fixed balls, and with the surface (ball surface at most ``wall_tol`` outside).
    Stops when no overlap exceeds ``max_overlap`` of the smaller radius and no ball pokes out by
    more than 1 % of its radius. Returns (pos, iterations)."""
    pos = pos.copy()
    mob = np.flatnonzero(mobile)
    if len(mob) == 0 or n_iter <= 0:
        return pos, 0
    skin = 0.5 * radius.min()
    cut = 2.0 * radius.max() + skin
    nb = {}

    def rebuild(x):  # pair list and the mobile balls (indices into mob) near the wall
        nb["pairs"] = _mobile_pairs(x, radius, mobile, cut)
        nb["ref"] = x[mob].copy()
        dep = sdf.depth_normal(x[mob])[0]
        nb["wall"] = np.flatnonzero(dep < radius[mob] - wall_tol + skin)

    def forces(xm):  # the lists are refreshed after the evaluation, for the next one
        pos[mob] = xm
        pairs, wl = nb["pairs"], nb["wall"]
        pf = overlap_forces(pairs[:, 0], pairs[:, 1], pos, radius)
        fm = net_force(len(pos), pf)[mob]
        wall = 0.0
        if len(wl):
            dep, nrm = sdf.depth_normal(pos[mob[wl]])
            pw = radius[mob[wl]] - wall_tol - dep
            w = pw > 0
            fm[wl[w]] += pw[w][:, None] * nrm[w]
            wall = float(np.max(pw / radius[mob[wl]], initial=0.0))
        if np.max(np.linalg.norm(xm - nb["ref"], axis=1)) > 0.5 * skin:
            rebuild(pos)
        return fm, (float(pf.ratio.max(initial=0.0)), wall)

    def stop(_, info):
        worst, wall = info
        return "relaxed" if worst <= max_overlap and wall <= 0.01 else None

    rebuild(pos)
    run = fire(pos[mob], forces, stop, max_steps=n_iter, params=PACKING,
               length=float(radius.min()))
    pos[mob] = run.x
    # iterations as counted so far: the index of the stopping step, n_iter - 1 when none stopped
    return pos, run.steps if run.reason else n_iter - 1


def _densify(sdf, pos, radius, lo, hi, r_min, r_max, wall_tol, max_overlap, rng, n_candidates, *,
             band, rounds, growth, relax_iter, target):
    """Densify the surface layer: balls within ``band`` of the surface are mobile; each round
    fills the gaps greedily, grows the mobile radii by ``growth`` (capped at ``r_max``),
    relaxes them (FIRE, surface as a wall) and shrinks what still overlaps or pokes out
    (dropping balls below ``r_min``). A last gap filling ends it; it stops early once the
    ball volume reaches ``target``. Returns (pos, radius, n_added, fire_iterations)."""
    mobile = sdf.depth(pos) < radius + band
    def region(dep):
        return dep < band + r_max
    n_added = n_it = 0
    for k in range(rounds + 1):
        budget = target - 4.0 / 3.0 * np.pi * np.sum(radius ** 3)
        pos, radius, n = _fill_gaps(sdf, pos, radius, lo, hi, r_min, r_max, wall_tol, rng,
                                    n_candidates, max_overlap=max_overlap, region=region,
                                    budget=budget)
        mobile = np.concatenate([mobile, np.ones(n, bool)])
        n_added += n
        if k == rounds or 4.0 / 3.0 * np.pi * np.sum(radius ** 3) >= target:
            break
        radius = np.where(mobile, np.minimum(radius * (1.0 + growth), r_max), radius)
        pos, it = _relax(sdf, pos, radius, mobile, wall_tol, 0.8 * max_overlap, relax_iter)
        n_it += it
        pos, radius, mobile = _fit_mobile(sdf, pos, radius, mobile, wall_tol, max_overlap, r_min)
    return pos, radius, n_added, n_it


def _inside_radius(contains, pos, radius, tol, n_bisect: int = 8):
    """Largest radius ``<= radius`` of each ball whose probe points (160 directions, at the
    radius minus ``0.9 tol``) are all inside the shape; 0 when the centre is outside."""
    radius = np.asarray(radius, float).copy()
    frac, _ = _outside_fraction(contains, pos, np.maximum(radius - 0.9 * tol, 0.0), _DIRS_FINE)
    out = np.flatnonzero(frac > 0)
    if not len(out):
        return radius
    lo_r = np.zeros(len(out))
    hi_r = radius[out]
    for _ in range(n_bisect):
        mid = 0.5 * (lo_r + hi_r)
        f, _ = _outside_fraction(contains, pos[out], np.maximum(mid - 0.9 * tol, 0.0), _DIRS_FINE)
        lo_r, hi_r = np.where(f > 0, lo_r, mid), np.where(f > 0, mid, hi_r)
    radius[out] = np.where(contains(pos[out]), lo_r, 0.0)
    return radius


def _enforce(contains, pos, radius, tol, max_overlap, r_min):
    """Shrink balls poking out of the surface beyond ``tol`` to the exact fitting radius, and
    balls overlapping beyond the limit (the larger of a pair); drop what falls below ``r_min``,
    then drop balls still overlapping beyond the limit (the one in most such pairs first).
    Returns (pos, radius, number dropped)."""
    radius = _inside_radius(contains, pos, radius, tol)
    keep = radius >= r_min * 0.999
    pos, radius = pos[keep], radius[keep]
    removed = int(np.count_nonzero(~keep))
    for _ in range(3):
        if len(pos) < 2:
            break
        p = cKDTree(pos).query_pairs(2.0 * radius.max(), output_type="ndarray")
        if not len(p):
            break
        d = np.linalg.norm(pos[p[:, 1]] - pos[p[:, 0]], axis=1)
        r0, r1 = radius[p[:, 0]], radius[p[:, 1]]
        excess = r0 + r1 - d - 0.999 * max_overlap * np.minimum(r0, r1)
        bad = excess > 0
        if not np.any(bad):
            break
        big = np.where(r0 >= r1, p[:, 0], p[:, 1])[bad]
        cut = np.zeros(len(radius))
        np.maximum.at(cut, big, excess[bad] * 1.001)
        radius = np.maximum(radius - cut, 0.0)
        keep = radius >= r_min * 0.999
        pos, radius = pos[keep], radius[keep]
        removed += int(np.count_nonzero(~keep))
    while len(pos) > 1:
        tree = cKDTree(pos)
        p = tree.query_pairs(2.0 * radius.max(), output_type="ndarray")
        if not len(p):
            break
        d = np.linalg.norm(pos[p[:, 1]] - pos[p[:, 0]], axis=1)
        rmin = np.minimum(radius[p[:, 0]], radius[p[:, 1]])
        excess = (radius[p[:, 0]] + radius[p[:, 1]] - d) / rmin - max_overlap
        bad = p[excess > 0]
        if not len(bad):
            break
        score = np.bincount(bad.ravel(), minlength=len(pos))
        drop = np.zeros(len(pos), bool)
        taken = np.zeros(len(pos), bool)
        for a, b in bad[np.argsort(-excess[excess > 0])]:
            if taken[a] or taken[b]:
                continue
            victim = a if (score[a], -radius[a]) >= (score[b], -radius[b]) else b
            drop[victim] = True
            taken[a] = taken[b] = True
        pos, radius = pos[~drop], radius[~drop]
        removed += int(drop.sum())
    return pos, radius, removed


def _attach_rattlers(contains, pos, radius, r_min, r_max, tol, max_overlap, bond_gap, passes=3):
    """Bring every ball without a near contact (a "rattler": no gap below ``bond_gap`` times
    the smaller radius) into contact with its nearest ball: grow it by the gap (if it stays
    within ``r_max`` and inside the surface), else move it toward that ball by the gap.
    Other gaps shrink by at most the same step, so no overlap beyond ``0.5 max_overlap r_min``
    appears; changes that would still break a limit are undone. Returns (pos, radius, n fixed)."""
    pos, radius = pos.copy(), radius.copy()
    eps = 0.5 * max_overlap * r_min
    n_fixed = 0
    for _ in range(passes):
        if len(pos) < 2:
            break
        k = min(13, len(pos))
        d, j = cKDTree(pos).query(pos, k=k)
        d, j = d[:, 1:], j[:, 1:]
        gap = d - radius[:, None] - radius[j]
        near = gap < bond_gap * np.minimum(radius[:, None], radius[j])
        ratt = ~np.any(near, axis=1)
        if not np.any(ratt):
            break
        col = np.argmin(gap, axis=1)
        rows = np.arange(len(pos))
        jn, g = j[rows, col], gap[rows, col]
        sel = np.flatnonzero(ratt & ~(ratt[jn] & (jn < rows)))
        step = g[sel] + eps
        new_r = radius[sel] + step
        fits = _inside_radius(contains, pos[sel], new_r, tol) >= new_r * (1 - 1e-9)
        grow = (new_r <= r_max) & fits
        u = pos[jn[sel]] - pos[sel]
        u /= np.maximum(np.linalg.norm(u, axis=1), 1e-300)[:, None]
        moved = pos[sel] + step[:, None] * u
        fits = _inside_radius(contains, moved, radius[sel], tol) >= radius[sel] * (1 - 1e-9)
        move = ~grow & fits
        old_p, old_r = pos[sel].copy(), radius[sel].copy()
        radius[sel[grow]] = new_r[grow]
        pos[sel[move]] = moved[move]
        changed = np.zeros(len(pos), bool)
        changed[sel[grow | move]] = True
        # undo the changes that break the overlap limit (two rattlers growing toward each other)
        p = cKDTree(pos).query_pairs(2.0 * radius.max(), output_type="ndarray")
        if len(p):
            p = p[changed[p[:, 0]] | changed[p[:, 1]]]
            dd = np.linalg.norm(pos[p[:, 1]] - pos[p[:, 0]], axis=1)
            r0, r1 = radius[p[:, 0]], radius[p[:, 1]]
            ov = (r0 + r1 - dd) / np.minimum(r0, r1)
            bad = np.unique(p[ov > max_overlap].ravel())
            bad = bad[changed[bad]]
            back = np.isin(sel, bad)
            pos[sel[back]], radius[sel[back]] = old_p[back], old_r[back]
            changed[bad] = False
        n_fixed += int(changed.sum())
    return pos, radius, n_fixed


def block_balls(shape_contains, bounds_min, bounds_max, *, r_max: float, r_min: float,
                porosity: float = 0.35, fractures=None, seed=None, volume: float | None = None,
                surface_tol: float | None = None, max_overlap: float = 0.01,
                bond_gap_over_r: float = 0.05, relax_iter: int = 100,
                densify_rounds: int = 10, void_rule: str = "touch") -> BlockBalls:
    """Fill a block with balls, mark its fracture voids and bond it.

    Parameters
    ----------
    shape_contains : callable
        ``shape_contains(points (P, 3)) -> bool (P,)``, the block in its own frame.
    bounds_min, bounds_max : array_like (3,)
        A box that holds the block.
    r_max, r_min : float
        Ball radius range (paper: ``r_max = D / 20``).
    porosity : float
        Target porosity of the cluster (paper 0.35): ball volume = ``(1 - porosity) V``.
    fractures : iterable of (center, half_extents, rotation), optional
        Cuboid voids in the block frame (rotation columns = the cuboid's axes).
    seed : int or SeedSequence, optional
        Seed of the random rotation/shift of the template and of the gap filling.
    volume : float, optional
        Block volume; default: counted on a 64^3 grid over the bounds.
    surface_tol : float, optional
        How far a ball may poke out of the surface (the build uses 1 % of D);
        default ``0.2 r_max`` (= 1 % of D at ``r_max = D/20``).
    max_overlap : float
        Largest overlap between balls, as a fraction of the smaller radius.
    bond_gap_over_r : float
        Bond pairs whose gap is below this times the smaller radius (see :func:`bond_pairs`).
    relax_iter : int
        FIRE iterations per densification round.
    densify_rounds : int
        Rounds of gap filling + growth + relaxation of the surface layer (they stop early once
        the target is reached; 10 instead of 6 gains ~0.005-0.012 on flat SH blocks at D/20).
    void_rule : {"touch", "centre", "volume"}
        Which balls a fracture cuboid removes (:func:`srmyade.pack.voids.balls_in_voids`; the
        ``volume`` rule uses the cluster's solid fraction).

    Returns
    -------
    BlockBalls

    Raises
    ------
    ValueError
        Inconsistent radii or porosity, or a block too small to hold one ball.

    Notes
    -----
    Target: ball volume = ``(1 - porosity) V`` (paper 0.65 V), overlaps at most ``max_overlap``
    of the smaller radius, every ball inside the surface within ``surface_tol``.

    1. Interior: the periodic template packing (:func:`template_packing`, solid fraction about
       0.645 for ``r_min/r_max = 0.4``) scaled to ``r_max``, tiled, randomly rotated and shifted,
       and cut: balls wholly inside (depth of the centre >= radius - tolerance) are kept.
    2. Depth: a signed-distance grid of the shape (voxel EDT, spacing ``r_max/4``, refined to
       ~1 % of ``r_max`` near the surface by bisecting ``contains`` along the normal).
    3. Surface layer (balls within ``3 r_max`` of the surface and all added balls are mobile),
       ``densify_rounds`` times: greedy gap filling (random candidate centres in the layer, each
       given the largest admissible radius in ``[r_min, r_max]`` -- the distance to the nearest
       ball surface, plus the overlap allowance, and the depth plus the tolerance -- accepted
       largest-first); growth of the mobile radii by 3 % (capped at ``r_max``); FIRE relaxation
       of the harmonic overlap energy with the surface as a wall; shrinking of what still
       overlaps or pokes out (mobile balls below ``r_min`` are dropped). A last gap filling
       ends it; it stops once the ball volume reaches the target. The growth-relaxation is a
       confined Lubachevsky-Stillinger compression: it removes most of the wall effect, which
       in a plain cut leaves the outer ``r_max`` at solid fraction ~0.3.
    4. Exact check: probe points (160 directions) give each ball its exact fitting radius
       (bisection); pairs still overlapping beyond the limit shrink the larger ball; what falls
       below ``r_min`` is dropped.
    5. Rattlers (balls with no near contact) are grown or moved by their gap onto the nearest
       ball, so bonds are real contacts.
    6. Balls a void cuboid removes (``void_rule``) are marked ``in_void``; bonds (:func:`bond_pairs`) for the
       intact and the fractured ball sets. The balls of the three variants are the same; only
       ``in_void`` and the bonds differ.
    """
    lo, hi = np.asarray(bounds_min, float), np.asarray(bounds_max, float)
    if lo.shape != (3,) or hi.shape != (3,) or np.any(hi <= lo):
        raise ValueError(f"bounds_min {lo} / bounds_max {hi}: need two 3-vectors with max > min")
    if not 0 < r_min <= r_max:
        raise ValueError(f"r_min = {r_min}, r_max = {r_max}: need 0 < r_min <= r_max")
    if not 0 < porosity < 1:
        raise ValueError(f"porosity = {porosity}: must be in (0, 1)")
    frs = as_fractures(fractures)
    rng = np.random.default_rng(seed)
    tol = 0.2 * r_max if surface_tol is None else float(surface_tol)
    V = shape_volume(shape_contains, lo, hi) if volume is None else float(volume)
    if V <= 4.0 / 3.0 * np.pi * r_min ** 3:
        raise ValueError(f"block volume {V:.3g} cannot hold a ball of radius r_min = {r_min:.3g}; "
                         "lower the ball radii (block_balls.rmax_over_D)")
    pos, radius = _cut_template(shape_contains, lo, hi, r_max, r_min / r_max, rng)
    n_cut = len(pos)
    h = max(r_max / 3.0, float(np.max(hi - lo)) / 90.0)
    sdf = _SignedDistance(shape_contains, lo, hi, h, refine=r_max + 2.0 * h)
    wall_tol = tol - 0.1 * min(tol, r_max)  # margin for the interpolated depth
    keep = sdf.depth(pos) + wall_tol >= radius  # the interior: balls wholly inside
    pos, radius = pos[keep], radius[keep]
    n_cand = int(np.clip(30.0 * V / r_max ** 3, 2000, 200000))
    pos, radius, n_added, n_it = _densify(sdf, pos, radius, lo, hi, r_min, r_max, wall_tol,
                                          max_overlap, rng, n_cand, band=_BAND * r_max,
                                          rounds=int(densify_rounds), growth=_GROWTH,
                                          relax_iter=relax_iter, target=(1.0 - porosity) * V)
    pos, radius, n_removed = _enforce(shape_contains, pos, radius, tol, max_overlap, r_min)
    pos, radius, n_attached = _attach_rattlers(shape_contains, pos, radius, r_min, r_max, tol,
                                               max_overlap, bond_gap_over_r)
    if len(pos) == 0:
        raise ValueError("no ball fits in the block; lower the ball radii (block_balls.rmax_over_D)")
    ball_vol = 4.0 / 3.0 * np.pi * radius ** 3
    sf = float(np.sum(ball_vol) / V)
    in_void = (balls_in_voids(pos, radius, frs, void_rule, min(sf, 1.0)) if frs
               else np.zeros(len(pos), bool))
    bonds_intact = bond_pairs(pos, radius, gap_over_r=bond_gap_over_r)
    if frs:
        bonds = bond_pairs(pos, radius, gap_over_r=bond_gap_over_r, fractures=frs, active=~in_void)
    else:
        bonds = bonds_intact.copy()
    n_act = int(np.count_nonzero(~in_void))
    nci, _ = bond_components(len(pos), bonds_intact)
    ncf, labf = bond_components(len(pos), bonds)
    stats = {
        "n_balls": len(pos), "n_void": int(in_void.sum()), "n_cut": n_cut, "n_added": n_added,
        "n_removed": n_removed, "n_rattlers_attached": n_attached, "relax_iterations": n_it,
        "solid_fraction": float(ball_vol.sum() / V),
        "solid_fraction_fractured": float(ball_vol[~in_void].sum() / V),
        "max_overlap": max_overlap_ratio(pos, radius),
        "coordination_intact": coordination_number(len(pos), bonds_intact),
        "coordination_fractured": coordination_number(n_act, bonds),
        "components_intact": int(nci),
        "components_fractured": int(len(np.unique(labf[~in_void]))) if n_act else 0,
        "n_bonds": len(bonds), "n_bonds_intact": len(bonds_intact),
        "void_rule": void_rule,
        "void_volume_ratio": (float(ball_vol[in_void].sum() / sum(8.0 * np.prod(f[1]) for f in frs))
                              if frs else float("nan")),
    }
    return BlockBalls(pos, radius, in_void, bonds, bonds_intact, V, stats)
