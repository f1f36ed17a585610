"""Per-vertex principal curvatures by weighted quadric fitting (vectorised)."""
from __future__ import annotations

import numpy as np

from srmyade.morphology._mesh import _as_trimesh, triangle_arrays

__all__ = ["principal_curvatures", "vertex_areas", "vertex_normals"]

_MIN_NEIGHBOURS = 12     # always fit at least this many nearest vertices
_MAX_NEIGHBOURS = 64     # cap of the k-nearest query


def vertex_areas(mesh) -> np.ndarray:
    """Barycentric vertex areas: a third of the area of every incident face."""
    mesh = _as_trimesh(mesh)
    _, _, areas = triangle_arrays(mesh)
    faces = np.asarray(mesh.faces)
    return np.bincount(faces.ravel(), weights=np.repeat(areas / 3.0, 3), minlength=len(mesh.vertices))


def vertex_normals(mesh) -> np.ndarray:
    """Area-weighted unit vertex normals (sum of incident face normals × area)."""
    mesh = _as_trimesh(mesh)
    _, normals, areas = triangle_arrays(mesh)
    faces = np.asarray(mesh.faces)
    nv = len(mesh.vertices)
    wn = np.repeat(normals * areas[:, None], 3, axis=0)
    out = np.column_stack([np.bincount(faces.ravel(), weights=wn[:, j], minlength=nv) for j in range(3)])
    return out / np.maximum(np.linalg.norm(out, axis=1), 1e-300)[:, None]


def principal_curvatures(mesh, radius: float):
    """Principal curvatures κ₁ ≥ κ₂ at every vertex from a local quadric fit.

    Parameters
    ----------
    mesh : trimesh.Trimesh
        Surface mesh with outward normals (any length unit).
    radius : float
        Fitting neighbourhood radius (same unit as the mesh). The fit always
        uses at least the 12 nearest vertices, so on a coarse mesh the
        neighbourhood grows to the local vertex spacing.

    Returns
    -------
    k1, k2 : ndarray (n_vertices,)
        Principal curvatures (1/length), positive where the surface is convex
        (for outward normals), with k1 ≥ k2.

    Raises
    ------
    ValueError
        ``radius`` not positive and finite.

    Notes
    -----
    In the tangent frame (t₁, t₂, n) of each vertex (n = area-weighted vertex
    normal) the neighbours' heights are fitted in weighted least squares by
    w = a u² + b uv + c v² + d u + e v (the linear terms absorb the normal's
    error). With E = 1+d², F = de, G = 1+e², L = −2a/√(1+d²+e²),
    M = −b/√(…), N = −2c/√(…) (sign so that convex is positive), the Gaussian
    and mean curvatures are K = (LN − M²)/(EG − F²),
    H = (EN − 2FM + GL)/(2(EG − F²)) and κ₁,₂ = H ± √(H² − K) (Bullard &
    Garboczi 2013, as used by Zhang et al. 2021, Section 2.2). Neighbours
    whose normals face away (n_i·n_j < −0.5: the far side of a thin plate)
    are excluded. Weights are 1 inside ``radius`` and for the 12 nearest.
    """
    from scipy.spatial import cKDTree

    if not (np.isfinite(radius) and radius > 0):
        raise ValueError(f"radius = {radius!r} must be a positive finite length")
    mesh = _as_trimesh(mesh)
    v = np.asarray(mesh.vertices, dtype=np.float64)
    nrm = vertex_normals(mesh)
    nv = len(v)
    areas = vertex_areas(mesh)
    density = nv / max(float(areas.sum()), 1e-300)
    k = int(np.clip(np.ceil(1.5 * np.pi * radius ** 2 * density), _MIN_NEIGHBOURS, _MAX_NEIGHBOURS))
    k = min(k, nv)
    dist, nb = cKDTree(v).query(v, k=k)
    w = ((dist <= radius) | (np.arange(k)[None, :] < _MIN_NEIGHBOURS)).astype(np.float64)
    w *= np.einsum("ij,ikj->ik", nrm, nrm[nb]) > -0.5
    # tangent frame per vertex
    ref = np.where(np.abs(nrm[:, [0]]) < 0.9, np.array([[1.0, 0, 0]]), np.array([[0, 1.0, 0]]))
    t1 = np.cross(nrm, ref)
    t1 /= np.linalg.norm(t1, axis=1)[:, None]
    t2 = np.cross(nrm, t1)
    rel = v[nb] - v[:, None, :]                            # (n,k,3)
    u = np.einsum("nkj,nj->nk", rel, t1)
    vv = np.einsum("nkj,nj->nk", rel, t2)
    h = np.einsum("nkj,nj->nk", rel, nrm)
    scale = np.maximum(dist[:, -1], 1e-300)[:, None]       # condition the system
    us, vs, hs = u / scale, vv / scale, h / scale
    A = np.stack([us * us, us * vs, vs * vs, us, vs], axis=-1)   # (n,k,5)
    AtA = np.einsum("nk,nki,nkj->nij", w, A, A)
    Atb = np.einsum("nk,nki,nk->ni", w, A, hs)
    AtA += 1e-10 * np.eye(5)[None] * np.trace(AtA, axis1=1, axis2=2)[:, None, None]
    coef = np.linalg.solve(AtA, Atb[..., None])[..., 0]
    a, b, c = coef[:, 0] / scale[:, 0], coef[:, 1] / scale[:, 0], coef[:, 2] / scale[:, 0]
    d, e = coef[:, 3], coef[:, 4]
    E, F, G = 1 + d * d, d * e, 1 + e * e
    g = np.sqrt(1 + d * d + e * e)
    L, M, N = -2 * a / g, -b / g, -2 * c / g
    det = E * G - F * F
    K = (L * N - M * M) / det
    H = (E * N - 2 * F * M + G * L) / (2 * det)
    disc = np.sqrt(np.maximum(H * H - K, 0.0))
    return H + disc, H - disc
