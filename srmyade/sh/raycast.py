"""Rays from one centre through a latitude-longitude grid, intersected with a triangle mesh.

A vectorised replacement for a general ray tracer, specialised to the SH fit: every ray starts at
the same centre, and the ray directions form a grid (any sorted colatitudes x equally spaced
longitudes). Each triangle is seen from the centre as a spherical triangle inside a small cap;
only grid directions inside the cap's (theta, phi) box are tested, exactly, by solving
``d = a v0 + b v1 + c v2`` (hit iff a, b, c >= 0, distance ``1 / (a + b + c)``).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from srmyade.errors import InputError

__all__ = ["RadialHits", "radial_hits"]

_BARY_TOL = 1e-10      # relative tolerance on barycentric weights (rays through edges/vertices)
_SAME_HIT_TOL = 1e-9   # hits closer than this (relative to the largest radius) are one crossing
_MAX_CANDIDATES = 4_000_000


@dataclass(frozen=True)
class RadialHits:
    """Result of :func:`radial_hits` on a grid ``(ntheta, nphi)``.

    Attributes
    ----------
    r_outer : ndarray (ntheta, nphi)
        Distance from the centre to the outermost surface crossing (NaN where no hit).
    n_crossings : ndarray of int (ntheta, nphi)
        Number of distinct surface crossings of each ray (1 for a star-shaped surface).
    """

    r_outer: np.ndarray
    n_crossings: np.ndarray


def _direction(theta: np.ndarray, phi: np.ndarray) -> np.ndarray:
    theta, phi = np.broadcast_arrays(theta, phi)
    st = np.sin(theta)
    return np.stack([st * np.cos(phi), st * np.sin(phi), np.cos(theta)], axis=-1)


def _candidates(tri: np.ndarray, theta: np.ndarray, nphi: int):
    """Per triangle (rows of ``tri`` = vertex unit directions (F,3,3)): candidate grid boxes."""
    cen = tri.sum(axis=1)
    norm = np.linalg.norm(cen, axis=1)
    cen = cen / np.where(norm > 0, norm, 1.0)[:, None]
    cosang = np.einsum("fk,fvk->fv", cen, tri).min(axis=1)
    alpha = np.arccos(np.clip(cosang, -1.0, 1.0)) * (1 + 1e-9) + 1e-12
    th_c = np.arccos(np.clip(cen[:, 2], -1.0, 1.0))
    ph_c = np.arctan2(cen[:, 1], cen[:, 0])
    big = (alpha >= np.pi / 2) | (norm == 0)
    lo = np.where(big, 0.0, th_c - alpha)
    hi = np.where(big, np.pi, th_c + alpha)
    pole = big | (lo <= 0) | (hi >= np.pi)
    i0 = np.searchsorted(theta, lo, side="left")
    i1 = np.searchsorted(theta, hi, side="right")
    with np.errstate(invalid="ignore", divide="ignore"):
        half = np.arcsin(np.clip(np.sin(alpha) / np.sin(th_c), 0.0, 1.0))
    half = np.where(pole | ~np.isfinite(half), np.pi, half)
    dphi = 2 * np.pi / nphi
    j0 = np.ceil((ph_c - half) / dphi).astype(np.int64)
    j1 = np.floor((ph_c + half) / dphi).astype(np.int64)
    nj = np.minimum(j1 - j0 + 1, nphi)
    j0 = np.where(nj >= nphi, 0, j0)
    nj = np.clip(nj, 0, nphi)
    ni = np.clip(i1 - i0, 0, None)
    return i0, ni, j0, nj


def radial_hits(vertices, faces, theta, nphi: int, *, centre=None) -> RadialHits:
    """Intersect rays from ``centre`` through a (theta x phi) grid with a triangle mesh.

    Parameters
    ----------
    vertices : array_like (V, 3)
        Mesh vertices.
    faces : array_like of int (F, 3)
        Triangles.
    theta : array_like (ntheta,)
        Sorted colatitudes of the grid rows, radians in [0, pi].
    nphi : int
        Number of equally spaced longitudes ``phi_j = 2 pi j / nphi``.
    centre : array_like (3,), optional
        Ray origin; default the origin.

    Returns
    -------
    RadialHits

    Notes
    -----
    Exact up to round-off: a ray through a shared edge or vertex is found by every triangle
    touching it (barycentric tolerance 1e-10) and the duplicate hits are merged, so
    ``n_crossings`` counts geometric crossings; a tangent ray grazing a fold counts once.
    """
    v = np.asarray(vertices, dtype=float)
    fidx = np.asarray(faces, dtype=np.int64)
    th = np.asarray(theta, dtype=float)
    if v.ndim != 2 or v.shape[1] != 3 or fidx.ndim != 2 or fidx.shape[1] != 3 or len(fidx) == 0:
        raise InputError("radial_hits needs vertices (V, 3) and faces (F, 3)")
    if th.ndim != 1 or np.any(np.diff(th) < 0):
        raise InputError("theta must be a sorted 1-D array of colatitudes")
    nphi = int(nphi)
    if centre is not None:
        v = v - np.asarray(centre, dtype=float).reshape(1, 3)
    scale = float(np.max(np.linalg.norm(v, axis=1)))
    if scale == 0:
        raise InputError("the mesh is degenerate (all vertices at the centre)")
    tri = v[fidx]                                        # (F, 3, 3) rows = vertices
    vn = np.linalg.norm(tri, axis=2)
    if np.any(vn == 0):
        raise InputError("the ray centre lies on a mesh vertex; choose another centre")
    i0, ni, j0, nj = _candidates(tri / vn[..., None], th, nphi)
    counts = ni * nj
    ntheta = len(th)
    dirs = _direction(th[:, None], 2 * np.pi * np.arange(nphi)[None, :] / nphi).reshape(-1, 3)
    ray_ids = []
    dists = []
    # only triangles with candidate rays: inverse of M = [v0 v1 v2] (columns); skip edge-on ones
    # (M^-1 rows = (v1 x v2, v2 x v0, v0 x v1) / det, det = v0 . (v1 x v2))
    active = np.flatnonzero(counts)
    t = tri[active]
    adj = np.stack([np.cross(t[:, 1], t[:, 2]), np.cross(t[:, 2], t[:, 0]), np.cross(t[:, 0], t[:, 1])], 1)
    det = np.einsum("fk,fk->f", t[:, 0], adj[:, 0])
    ok = np.abs(det) > 1e-14 * scale ** 3
    active = active[ok]
    inv = np.zeros((len(fidx), 3, 3))
    inv[active] = adj[ok] / det[ok, None, None]
    counts = np.zeros_like(counts)
    counts[active] = ni[active] * nj[active]
    order = np.flatnonzero(counts)
    csum = np.cumsum(counts[order])
    start = 0
    while start < len(order):
        base = csum[start - 1] if start else 0
        stop = int(np.searchsorted(csum, base + _MAX_CANDIDATES, side="right"))
        stop = max(stop, start + 1)
        sel = order[start:stop]
        cnt = counts[sel]
        t_of = np.repeat(np.arange(len(sel)), cnt)
        off = np.concatenate([[0], np.cumsum(cnt)[:-1]])
        k = np.arange(int(cnt.sum())) - off[t_of]
        tsel = sel[t_of]
        ii = i0[tsel] + k // nj[tsel]
        jj = np.mod(j0[tsel] + k % nj[tsel], nphi)
        rid = ii * nphi + jj
        w = np.einsum("cij,cj->ci", inv[tsel], dirs[rid])
        s = w.sum(axis=1)
        hit = (s > 0) & np.all(w >= -_BARY_TOL * np.abs(s)[:, None], axis=1)
        ray_ids.append(rid[hit])
        dists.append(1.0 / s[hit])
        start = stop
    rid = np.concatenate(ray_ids) if ray_ids else np.zeros(0, np.int64)
    dist = np.concatenate(dists) if dists else np.zeros(0)
    nray = ntheta * nphi
    r_outer = np.full(nray, np.nan)
    ncross = np.zeros(nray, dtype=np.int64)
    if len(rid):
        o = np.lexsort((dist, rid))
        rid, dist = rid[o], dist[o]
        new = np.ones(len(rid), dtype=bool)
        new[1:] = (rid[1:] != rid[:-1]) | (dist[1:] - dist[:-1] > _SAME_HIT_TOL * scale)
        np.add.at(ncross, rid[new], 1)
        last = np.ones(len(rid), dtype=bool)
        last[:-1] = rid[1:] != rid[:-1]
        r_outer[rid[last]] = dist[last]
    return RadialHits(r_outer.reshape(ntheta, nphi), ncross.reshape(ntheta, nphi))
