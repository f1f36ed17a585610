"""Sphericity Sp = (36 π V²)^(1/3) / S (Eq. 2)."""
from __future__ import annotations

import math

import numpy as np

__all__ = ["sphericity"]


def sphericity(volume: float, surface: float) -> float:
    """Sphericity of a body from its volume and surface area.

    Parameters
    ----------
    volume, surface : float
        Volume and surface area in consistent units (mm³, mm²).

    Returns
    -------
    float
        Sp = (36 π V²)^(1/3) / S: 1 for a sphere, 0.806 for a cube.

    Raises
    ------
    ValueError
        Non-finite or non-positive volume or surface.

    Notes
    -----
    Eq. 2 of Zhang et al. (2021): the area of the sphere of volume V over S.
    """
    for name, val in (("volume", volume), ("surface", surface)):
        if not (np.ndim(val) == 0 and math.isfinite(float(val)) and float(val) > 0):
            raise ValueError(f"{name} = {val!r} must be a positive finite number")
    return float((36.0 * math.pi * float(volume) ** 2) ** (1.0 / 3.0) / float(surface))
