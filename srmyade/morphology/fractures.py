"""Fracture dimensions, orientation relative to the host block (Fig. 6) and frequency."""
from __future__ import annotations

import math

import numpy as np

from srmyade.errors import InputError
from srmyade.morphology._mesh import check_mesh
from srmyade.morphology.form import principal_axes

__all__ = ["fracture_orientation", "fracture_axis", "describe_fracture", "fracture_frequency"]


def _unit_frame(block_axes) -> np.ndarray:
    ax = np.asarray(block_axes, dtype=np.float64)
    if ax.shape != (3, 3) or not np.all(np.isfinite(ax)):
        raise ValueError(f"block_axes must be a finite (3, 3) array, got shape {ax.shape}")
    if not np.allclose(ax @ ax.T, np.eye(3), atol=1e-6):
        raise ValueError("block_axes rows must be orthonormal (long, intermediate, short axes)")
    return ax


def fracture_orientation(block_axes, fracture_long_axis) -> tuple[float, float]:
    """Angles θ, γ of a fracture's long axis in its host block's frame (Fig. 6).

    Parameters
    ----------
    block_axes : array (3, 3)
        Rows are the block's unit long (z of Fig. 6), intermediate (y) and
        short (x) axes, e.g. ``principal_axes(block)[1]``.
    fracture_long_axis : array (3,)
        Direction of the fracture's long axis (any length, either sign).

    Returns
    -------
    theta_deg, gamma_deg : float
        θ ∈ [0°, 180°]: angle between the block long axis z and the fracture
        long axis z_c; γ ∈ [0°, 180°]: angle between the projection of z_c on
        the block x–y plane and the intermediate axis y.

    Raises
    ------
    ValueError
        Axes not orthonormal, or a zero fracture axis.

    Notes
    -----
    A fracture axis is a line, so ±z_c are the same fracture. The sign is
    fixed by taking the direction with a non-negative component on the short
    axis x (and, if that is zero, on y); then, with components
    (x, y, z) = (sin θ sin γ, sin θ cos γ, cos θ), every line has exactly one
    (θ, γ) in [0°, 180°]². γ is set to 0 when z_c is along z (θ = 0 or 180°),
    where it is undefined. The angles depend on the signs of the block axes;
    :func:`principal_axes` makes them deterministic (right-handed x, y, z).
    Zhang et al. (2021), Section 2.3 (3).
    """
    ax = _unit_frame(block_axes)
    f = np.asarray(fracture_long_axis, dtype=np.float64).reshape(-1)
    if f.shape != (3,) or not np.all(np.isfinite(f)) or np.linalg.norm(f) == 0:
        raise ValueError(f"fracture_long_axis must be a finite non-zero 3-vector, got {fracture_long_axis!r}")
    f = f / np.linalg.norm(f)
    z, y, x = ax @ f                                       # components on long, inter, short
    tol = 1e-12
    if x < -tol or (abs(x) <= tol and y < -tol) or (abs(x) <= tol and abs(y) <= tol and z < 0):
        x, y, z = -x, -y, -z
    theta = math.degrees(math.acos(max(-1.0, min(1.0, z))))
    rho = math.hypot(x, y)
    gamma = 0.0 if rho <= 1e-9 else math.degrees(math.atan2(max(x, 0.0), y))
    return theta, gamma


def fracture_axis(block_axes, theta_deg: float, gamma_deg: float) -> np.ndarray:
    """Inverse of :func:`fracture_orientation`: the unit fracture long axis in world coordinates.

    z_c = sin θ sin γ · x + sin θ cos γ · y + cos θ · z with block_axes rows (z, y, x).
    """
    ax = _unit_frame(block_axes)
    for name, val in (("theta_deg", theta_deg), ("gamma_deg", gamma_deg)):
        if not (math.isfinite(val) and 0.0 <= val <= 180.0):
            raise ValueError(f"{name} = {val!r} must lie in [0, 180] degrees")
    t, g = math.radians(theta_deg), math.radians(gamma_deg)
    comp = np.array([math.cos(t), math.sin(t) * math.cos(g), math.sin(t) * math.sin(g)])
    return comp @ ax


def describe_fracture(mesh, block_axes, *, repair: bool = True) -> dict:
    """Dimensions, orientation and volume of one fracture surface in its block.

    Parameters
    ----------
    mesh : trimesh.Trimesh
        Closed surface of the fracture void (block's length unit, mm).
    block_axes : array (3, 3)
        Host block axes, rows long, intermediate, short (``principal_axes``).
    repair : bool
        Passed to :func:`check_mesh`.

    Returns
    -------
    dict
        ``lfa_mm, lfb_mm, lfc_mm`` (area-weighted PCA extents, as for blocks),
        ``theta_deg, gamma_deg`` (:func:`fracture_orientation` of the long
        axis), ``volume_mm3`` and ``centroid_{x,y,z}_mm``.
    """
    mesh = check_mesh(mesh, repair=repair)
    centroid, axes, ext = principal_axes(mesh)
    theta, gamma = fracture_orientation(block_axes, axes[0])
    return {"lfa_mm": float(ext[0]), "lfb_mm": float(ext[1]), "lfc_mm": float(ext[2]),
            "theta_deg": theta, "gamma_deg": gamma, "volume_mm3": float(mesh.volume),
            "centroid_x_mm": float(centroid[0]), "centroid_y_mm": float(centroid[1]),
            "centroid_z_mm": float(centroid[2])}


def fracture_frequency(n_fractures: int, volume_mm3: float) -> float:
    """Fracture frequency F = N_f / V per cm³ (Section 2.3 (1); paper mean 0.1 cm⁻³).

    Raises
    ------
    InputError
        Negative count or non-positive volume.
    """
    if n_fractures < 0:
        raise InputError(f"n_fractures = {n_fractures} must be >= 0")
    if not (math.isfinite(volume_mm3) and volume_mm3 > 0):
        raise InputError(f"volume_mm3 = {volume_mm3!r} must be a positive volume in mm³")
    return float(n_fractures) / (float(volume_mm3) / 1000.0)
