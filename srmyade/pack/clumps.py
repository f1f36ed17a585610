"""Rigid clumps: mass, centre of mass and inertia tensor of a set of balls."""
from __future__ import annotations

import numpy as np

__all__ = ["clump_mass_properties"]


def clump_mass_properties(pos, radius, density: float):
    """Mass, centre and inertia tensor of a rigid clump of balls (overlaps counted twice).

    Parameters
    ----------
    pos : array_like (N, 3)
        Ball centres.
    radius : array_like (N,)
        Ball radii.
    density : float
        Ball density (kg/m^3 in SI).

    Returns
    -------
    mass : float
    centre : ndarray (3,)
    inertia : ndarray (3, 3)
        About the centre of mass: ``sum_i (2/5 m_i r_i^2 I + m_i (|d_i|^2 I - d_i d_i^T))``
        with ``d_i = x_i - centre`` (parallel-axis theorem).

    Notes
    -----
    This is what ``O.bodies.appendClumped`` does in YADE without ``discretization`` (the
    clump of Table 4, unbreakable variant): ball overlaps (<= 1 % of r) are not removed.
    """
    pos = np.asarray(pos, float).reshape(-1, 3)
    radius = np.asarray(radius, float).ravel()
    if len(pos) != len(radius) or len(pos) == 0:
        raise ValueError(f"need as many radii as centres (> 0), got {len(pos)} and {len(radius)}")
    if density <= 0 or np.any(radius <= 0):
        raise ValueError("density and radii must be > 0")
    m = density * 4.0 / 3.0 * np.pi * radius ** 3
    mass = float(m.sum())
    centre = (m[:, None] * pos).sum(axis=0) / mass
    d = pos - centre
    d2 = np.einsum("ij,ij->i", d, d)
    inertia = (np.sum(0.4 * m * radius ** 2 + m * d2) * np.eye(3)
               - np.einsum("i,ij,ik->jk", m, d, d))
    return mass, centre, inertia
