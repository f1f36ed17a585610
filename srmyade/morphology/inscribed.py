"""Radius of the maximum inscribed sphere from the distance field of the surface."""
from __future__ import annotations

import numpy as np

from srmyade.errors import InputError
from srmyade.morphology._geometry import point_triangles_closest, winding_number
from srmyade.morphology._mesh import check_mesh, triangle_arrays

__all__ = ["inscribed_radius", "inscribed_sphere", "surface_samples"]

_MAX_GRID = 4000        # coarse search points
_N_SEEDS = 2            # local refinements from the best separated grid points
_LP_ROWS = 300          # above this many candidate faces, bin their directions
_DIR_BINS = 5           # direction bins per unit (≈ 6·(2·5)² bins on the sphere)
_ROUNDS = 12            # sequential-LP iterations per seed


def surface_samples(tri: np.ndarray, normals: np.ndarray, spacing: float):
    """Points covering each triangle at about ``spacing`` and their face normals.

    Returns the face centroids, plus, for each triangle whose longest edge
    exceeds ``spacing``, the centroids of its n² equal sub-triangles
    (n = ceil(edge / spacing)) instead of its centroid.
    """
    edge = np.max(np.linalg.norm(tri - np.roll(tri, 1, axis=1), axis=2), axis=1)
    n = np.maximum(1, np.ceil(edge / spacing).astype(int))
    pts, nrm = [], []
    for k in np.unique(n):
        sel = np.flatnonzero(n == k)
        i, j = np.meshgrid(np.arange(k), np.arange(k), indexing="ij")
        m = (i + j) <= k - 1
        up = np.stack([i[m] + 1 / 3, j[m] + 1 / 3], axis=1) / k
        m2 = (i + j) <= k - 2
        down = np.stack([i[m2] + 2 / 3, j[m2] + 2 / 3], axis=1) / k
        uv = np.vstack([up, down])                         # (k², 2) barycentric (b, c)
        w = np.column_stack([1 - uv.sum(axis=1), uv])      # (k², 3)
        pts.append(np.einsum("sk,fkj->fsj", w, tri[sel]).reshape(-1, 3))
        nrm.append(np.repeat(normals[sel], len(w), axis=0))
    return np.vstack(pts), np.vstack(nrm)


def _thin(points: np.ndarray, spacing: float, limit: int) -> np.ndarray:
    """Indices of a subset with at most one point per cube of side ``spacing``."""
    if len(points) <= limit:
        return np.arange(len(points))
    cells = np.floor((points - points.min(axis=0)) / spacing).astype(np.int64)
    _, first = np.unique(cells, axis=0, return_index=True)
    return np.sort(first)


def _refine_lp(c: np.ndarray, tri: np.ndarray, h: float):
    """Maximise the exact distance to the surface from ``c`` by sequential linear programming.

    Each face's distance d_f is convex in the point, so its linearisation
    d_f + u_f·δ (u_f = unit vector from the face's closest point) is a lower
    bound; maximising t ≤ d_f + u_f·δ over the faces that can be nearest in a
    trust box |δ|∞ ≤ Δ certifies a larger inscribed sphere at c + δ.
    """
    from scipy.optimize import linprog

    delta = h
    dist, q = point_triangles_closest(c, tri)
    dc = float(dist.min())
    for _ in range(_ROUNDS):
        near = np.flatnonzero(dist <= dc + 2.0 * np.sqrt(3.0) * delta)
        u = (c - q[near]) / np.maximum(dist[near], 1e-300)[:, None]
        dn_ = dist[near]
        if len(near) > _LP_ROWS:                # one constraint per direction bin (the nearest)
            key = np.round(u * _DIR_BINS).astype(np.int64) @ np.array([1, 64, 4096])
            order = np.lexsort((dn_, key))
            first = np.ones(len(order), bool)
            first[1:] = key[order][1:] != key[order][:-1]
            keep = order[first]
            u, dn_ = u[keep], dn_[keep]
        A = np.column_stack([-u, np.ones(len(u))])
        res = linprog([0.0, 0.0, 0.0, -1.0], A_ub=A, b_ub=dn_,
                      bounds=[(-delta, delta)] * 3 + [(None, None)], method="highs")
        if res.status != 0 or res.x[3] <= dc * (1 + 1e-4):   # no step can gain: converged
            break
        cn = c + res.x[:3]
        dn, qn = point_triangles_closest(cn, tri)
        dnm = float(dn.min())
        if dnm > dc * (1 + 1e-9):
            moved = float(np.max(np.abs(res.x[:3])))
            gain = dnm - dc
            c, dist, q, dc = cn, dn, qn, dnm
            if moved < 0.5 * delta:            # optimum inside the trust box: zoom in
                delta = max(2.0 * moved, 1e-3 * delta)
            if gain < 1e-5 * dc:
                break
        else:
            delta *= 0.25
        if delta < 1e-6 * dc:
            break
    return c, dc


def inscribed_sphere(mesh, *, repair: bool = True):
    """Centre and radius of the maximum inscribed sphere of a closed mesh.

    Parameters
    ----------
    mesh : trimesh.Trimesh
        Watertight, outward-wound surface (any length unit).
    repair : bool
        Passed to :func:`check_mesh`.

    Returns
    -------
    radius : float
    centre : ndarray (3,)

    Raises
    ------
    InputError
        Mesh not watertight / degenerate, or no interior point found.

    Notes
    -----
    r_ins = max over interior points p of d(p, S), the maximum of the signed
    distance field of the surface S. Steps:

    1. the surface is sampled by its vertices and face centroids (large
       triangles sub-divided to spacing h; at most one per h/4 cell when more
       than 20000); the nearest-sample distance
       over-estimates d(p, S) by at most δ²/(2d) for sample spacing δ;
    2. coarse search on a regular grid over the bounding box, spacing
       h = max(min extent / 10, (V_box / 4000)^(1/3)), against a thinned
       sample set (one per h/2 cell), inside/outside from the normal of the
       nearest sample;
    3. from the best (mutually separated) grid points, sequential linear
       programming maximises the *exact* point–triangle distance: each
       face's distance is convex in the point, so its linearisation is a
       lower bound and the LP step (trust box, shrinking) always certifies
       a larger inscribed sphere;
    4. the radius returned is the exact distance from the best centre to
       every face, whose winding number confirms it is inside.

    The result is a true inscribed sphere, never larger than the maximum; on a
    cube of side a it is a/2 within 1e-4, on a faceted sphere the facet
    inradius.
    """
    from scipy.spatial import cKDTree

    mesh = check_mesh(mesh, repair=repair)
    tri, normals, areas = triangle_arrays(mesh)
    verts = np.asarray(mesh.vertices, dtype=np.float64)
    faces = np.asarray(mesh.faces)
    lo, hi = verts.min(axis=0), verts.max(axis=0)
    ext = hi - lo
    h = max(float(ext.min()) / 10.0, float(np.prod(ext) / _MAX_GRID) ** (1.0 / 3.0))

    vnorm = np.zeros_like(verts)
    wn = normals * areas[:, None]
    for k in range(3):
        for j in range(3):
            vnorm[:, j] += np.bincount(faces[:, k], weights=wn[:, j], minlength=len(verts))
    vnorm /= np.maximum(np.linalg.norm(vnorm, axis=1), 1e-300)[:, None]
    fs, fn = surface_samples(tri, normals, h)
    samples = np.vstack([verts, fs])
    snorm = np.vstack([vnorm, fn])
    keep = _thin(samples, 0.25 * h, 20000)
    samples, snorm = samples[keep], snorm[keep]

    coarse = _thin(samples, 0.5 * h, 4000)
    tree = cKDTree(samples[coarse])
    axes = [np.arange(lo[k] + 0.5 * h, hi[k], h) if ext[k] > h else np.array([0.5 * (lo[k] + hi[k])])
            for k in range(3)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    d, idx = tree.query(grid)
    idx = coarse[idx]
    inside = np.einsum("ij,ij->i", grid - samples[idx], snorm[idx]) < 0
    if not np.any(inside):                     # very thin body: seed at the centroid
        grid = np.asarray(mesh.center_mass, dtype=np.float64)[None]
        d, _ = tree.query(grid)
        inside = np.ones(1, bool)
    gi, di = grid[inside], d[inside]
    order = np.argsort(-di)
    seeds: list[int] = []
    for o in order:
        if all(np.linalg.norm(gi[o] - gi[s]) > di[s] for s in seeds):
            seeds.append(o)
        if len(seeds) == _N_SEEDS or di[o] < 0.7 * di[order[0]]:
            break

    best_r, best_c = -1.0, None
    for s in seeds:
        if di[s] < best_r:      # its sampled distance already over-estimates it: cannot win
            continue
        c, r = _refine_lp(gi[s], tri, h)
        if r > best_r and winding_number(c, tri)[0] > 0.5:
            best_r, best_c = r, c
    if best_c is None or not best_r > 0:
        raise InputError("no interior point found for the inscribed sphere: the mesh is not a "
                         "closed outward-wound surface (check the face winding) or is degenerate")
    return best_r, np.asarray(best_c)


def inscribed_radius(mesh) -> float:
    """Radius of the maximum inscribed sphere of a closed mesh (r_ins of Eqs. 4–5).

    Parameters
    ----------
    mesh : trimesh.Trimesh
        Watertight surface; repaired on a copy if needed (see :func:`check_mesh`).

    Returns
    -------
    float
        r_ins in the mesh's length unit.

    Raises
    ------
    InputError
        Non-watertight or degenerate mesh.

    Notes
    -----
    See :func:`inscribed_sphere` for the method (coarse grid of the distance
    field refined by a local search, exact distance at the centre).
    Zhang et al. (2021), Section 2.2.
    """
    return inscribed_sphere(mesh)[0]
