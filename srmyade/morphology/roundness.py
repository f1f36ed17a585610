"""3D roundness R from per-vertex curvature and the inscribed sphere (Eqs. 4–5)."""
from __future__ import annotations

import math

import numpy as np

from srmyade.morphology._mesh import check_mesh
from srmyade.morphology.curvature import principal_curvatures, vertex_areas
from srmyade.morphology.inscribed import inscribed_radius

__all__ = ["roundness", "roundness_from_curvature"]


def roundness_from_curvature(k1: np.ndarray, k2: np.ndarray, r_ins: float,
                             weights: np.ndarray | None = None) -> float:
    """Roundness from per-vertex principal curvatures (Eqs. 4–5).

    Parameters
    ----------
    k1, k2 : ndarray
        Principal curvatures per vertex.
    r_ins : float
        Radius of the maximum inscribed sphere.
    weights : ndarray, optional
        Per-vertex weights (vertex areas); uniform when omitted (Eq. 5 as printed).

    Returns
    -------
    float
        R = Σ wᵢ gᵢ r_min,i / (r_ins Σ wᵢ gᵢ) with r_min = 1/max(|κ₁|, |κ₂|) and
        gᵢ = 1 if r_min,i < r_ins (a corner). R = 1 when no vertex is a corner.
    """
    if not (math.isfinite(r_ins) and r_ins > 0):
        raise ValueError(f"r_ins = {r_ins!r} must be a positive finite length")
    kmax = np.maximum(np.abs(k1), np.abs(k2))
    r_min = 1.0 / np.maximum(kmax, 1e-300)
    corner = r_min < r_ins
    w = np.ones_like(r_min) if weights is None else np.asarray(weights, dtype=np.float64)
    wc = w[corner]
    if wc.sum() <= 0:
        return 1.0
    return float(np.sum(wc * r_min[corner]) / (r_ins * wc.sum()))


def roundness(mesh, *, r_ins: float | None = None, neighbourhood: float = 0.1) -> float:
    """3D roundness R of a closed block surface (Eqs. 4–5).

    Parameters
    ----------
    mesh : trimesh.Trimesh
        Watertight block surface (any length unit).
    r_ins : float, optional
        Radius of the maximum inscribed sphere; computed with
        :func:`inscribed_radius` when omitted.
    neighbourhood : float
        Curvature fitting radius as a fraction of r_ins (config
        ``morphology.roundness_neighbourhood``, default 0.1).

    Returns
    -------
    float
        R in (0, 1]; 1 for a sphere (no corners), smaller for angular blocks.

    Raises
    ------
    InputError
        Non-watertight or degenerate mesh.
    ValueError
        ``neighbourhood`` or ``r_ins`` not positive.

    Notes
    -----
    κ₁, κ₂ per vertex by quadric fitting within ρ = neighbourhood × r_ins
    (:func:`principal_curvatures`); r_min = 1/|κ_max| with κ_max the
    principal curvature of largest magnitude; a vertex is a corner if
    r_min < r_ins (Eq. 4); R = Σ gᵢ r_min,i / (N r_ins) over the N corners
    (Eq. 5). Each vertex is weighted by its barycentric area so that R does
    not depend on how densely a region is triangulated (with uniform vertex
    areas this is Eq. 5 exactly). When no vertex is a corner, R = 1 (the
    sphere's value and the limit of Eq. 5 as corners' r_min → r_ins).
    """
    if not (math.isfinite(neighbourhood) and neighbourhood > 0):
        raise ValueError(f"neighbourhood = {neighbourhood!r} must be a positive fraction of r_ins")
    mesh = check_mesh(mesh)
    if r_ins is None:
        r_ins = inscribed_radius(mesh)
    k1, k2 = principal_curvatures(mesh, neighbourhood * float(r_ins))
    return roundness_from_curvature(k1, k2, float(r_ins), vertex_areas(mesh))
