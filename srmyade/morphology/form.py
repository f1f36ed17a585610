"""Principal dimensions by area-weighted surface PCA, EI, FI and the form class (Section 2.2)."""
from __future__ import annotations

import math

import numpy as np

from srmyade.morphology._mesh import _as_trimesh, triangle_arrays

__all__ = ["principal_axes", "principal_axes_of_triangles", "form_class", "FORM_CLASSES"]

FORM_CLASSES = ("spheroid", "oblate", "prolate", "blade")


def principal_axes_of_triangles(tri: np.ndarray, areas: np.ndarray | None = None):
    """Area-weighted PCA of a triangulated surface given as a (F,3,3) array.

    See :func:`principal_axes`; returns ``(surface_centroid, axes, extents)``.
    """
    tri = np.asarray(tri, dtype=np.float64)
    if areas is None:
        areas = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    total = float(areas.sum())
    s = tri.sum(axis=1)                                   # (F,3) a+b+c
    centroid = (areas[:, None] * s).sum(axis=0) / (3.0 * total)
    # exact second moment of a uniform density on each triangle:
    # int x x^T dA = A/12 (a a^T + b b^T + c c^T + s s^T)
    t = tri - centroid
    sc = t.sum(axis=1)
    m = np.einsum("f,fki,fkj->ij", areas, t, t) + np.einsum("f,fi,fj->ij", areas, sc, sc)
    cov = m / (12.0 * total)
    w, v = np.linalg.eigh(cov)                            # ascending
    axes = v[:, ::-1].T.copy()                            # rows: long, intermediate, short
    pts = tri.reshape(-1, 3)
    for k in range(2):                                    # deterministic signs (third moment)
        proj = (pts - centroid) @ axes[k]
        skew = float(np.mean(proj ** 3))
        if abs(skew) <= 1e-9 * float(np.mean(np.abs(proj)) + 1e-300) ** 3:
            skew = axes[k][np.argmax(np.abs(axes[k]))]
        if skew < 0:
            axes[k] = -axes[k]
    axes[2] = np.cross(axes[1], axes[0])                  # x = y × z: (short, inter, long) right-handed
    proj = pts @ axes.T
    extents = proj.max(axis=0) - proj.min(axis=0)
    return centroid, axes, extents


def principal_axes(mesh):
    """Principal axes and dimensions la ≥ lb ≥ lc of a surface mesh.

    Parameters
    ----------
    mesh : trimesh.Trimesh
        Block or fracture surface (watertight or not).

    Returns
    -------
    centroid : ndarray (3,)
        Volume centroid if the mesh is watertight with positive volume, else
        the area-weighted surface centroid.
    axes : ndarray (3,3)
        Rows are unit vectors of the long, intermediate and short axis: the
        eigenvectors of the area-weighted surface covariance in descending
        eigenvalue order. Signs are deterministic: the long and intermediate
        axes point to the side with positive third moment of the surface, and
        short = intermediate × long, so (short, intermediate, long) is the
        right-handed (x, y, z) frame of Fig. 6.
    extents : ndarray (3,)
        la, lb, lc: full extent (max − min of the vertex projections) of the
        surface along each axis.

    Notes
    -----
    The covariance is the exact second moment of a uniform area density on the
    triangles, C = Σ_f A_f/12 (a aᵀ + b bᵀ + c cᵀ + s sᵀ) / S with vertices taken
    relative to the surface centroid and s = a + b + c, so the axes do not
    depend on how the surface is triangulated (the paper's PCA "of the
    particle vertices", Section 2.2, weighted by area). With well-separated
    eigenvalues la ≥ lb ≥ lc; for near-degenerate shapes the extents are
    sorted so that la ≥ lb ≥ lc always holds.
    """
    mesh = _as_trimesh(mesh)
    tri, _, areas = triangle_arrays(mesh)
    centroid, axes, extents = principal_axes_of_triangles(tri, areas)
    order = np.argsort(-extents, kind="stable")
    if not np.array_equal(order, [0, 1, 2]):
        axes = axes[order]
        extents = extents[order]
        axes[2] = np.cross(axes[1], axes[0])
    if mesh.is_watertight and mesh.volume > 0:
        centroid = np.asarray(mesh.center_mass, dtype=np.float64)
    return centroid, axes, extents


def form_class(EI: float, FI: float, threshold: float = 2.0 / 3.0) -> str:
    """Zingg form class of a block from its elongation and flatness indices.

    Parameters
    ----------
    EI, FI : float
        Elongation lb/la and flatness lc/lb, in (0, 1].
    threshold : float
        Class limit (paper: 2/3).

    Returns
    -------
    str
        ``spheroid`` (EI > t, FI > t), ``oblate`` (EI > t, FI ≤ t), ``prolate``
        (EI ≤ t, FI > t) or ``blade`` (EI ≤ t, FI ≤ t).

    Raises
    ------
    ValueError
        EI or FI not finite or outside (0, 1 + 1e-9], threshold outside (0, 1).

    Notes
    -----
    Section 2.2 of Zhang et al. (2021); a value exactly at the threshold counts
    as "not above" it.
    """
    for name, val in (("EI", EI), ("FI", FI)):
        if not (isinstance(val, (int, float, np.floating, np.integer)) and math.isfinite(val)
                and 0 < val <= 1 + 1e-9):
            raise ValueError(f"{name} = {val!r} must be a finite number in (0, 1]")
    if not 0 < threshold < 1:
        raise ValueError(f"threshold = {threshold!r} must lie in (0, 1)")
    elongated = EI <= threshold
    flat = FI <= threshold
    return FORM_CLASSES[2 * int(elongated) + int(flat)]
