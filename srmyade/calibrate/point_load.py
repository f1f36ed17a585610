"""ISRM point-load index of an irregular lump (ISRM suggested method, 1985) and its UCS.

For a lump loaded between two platens: A = W D (W the smallest width perpendicular to the
loading direction, D the platen distance), equivalent core diameter De^2 = 4 A / pi,
Is = P / De^2, size correction Is(50) = Is (De / 50 mm)^0.45, and UCS ~ k Is(50) with k = 22
(20-25 for most rocks).
"""
from __future__ import annotations

import math

__all__ = ["equivalent_diameter_mm", "size_factor", "point_load_ucs", "force_for_ucs_kn"]

K_DEFAULT = 22.0


def equivalent_diameter_mm(width_mm: float, height_mm: float) -> float:
    """De = sqrt(4 W D / pi) (mm) of a lump of smallest width W and platen distance D."""
    if width_mm <= 0 or height_mm <= 0:
        raise ValueError(f"W = {width_mm} mm, D = {height_mm} mm: both must be > 0")
    return math.sqrt(4.0 * width_mm * height_mm / math.pi)


def size_factor(de_mm: float) -> float:
    """ISRM size correction F = (De / 50 mm)^0.45."""
    return (de_mm / 50.0) ** 0.45


def point_load_ucs(force_kn: float, width_mm: float, height_mm: float, k: float = K_DEFAULT) -> dict:
    """UCS equivalent of a point-load failure force.

    Returns
    -------
    dict
        ``De_mm``, ``Is_mpa`` (P / De^2), ``F`` (size factor), ``Is50_mpa``, ``ucs_eq_mpa``
        (k Is(50)), ``k``.
    """
    de = equivalent_diameter_mm(width_mm, height_mm)
    is_mpa = force_kn * 1e3 / de ** 2  # N / mm^2 = MPa
    f = size_factor(de)
    return {"De_mm": de, "Is_mpa": is_mpa, "F": f, "Is50_mpa": f * is_mpa,
            "ucs_eq_mpa": k * f * is_mpa, "k": float(k)}


def force_for_ucs_kn(ucs_mpa: float, width_mm: float, height_mm: float, k: float = K_DEFAULT) -> float:
    """The failure force (kN) whose point-load UCS equivalent is ``ucs_mpa``."""
    de = equivalent_diameter_mm(width_mm, height_mm)
    return ucs_mpa / (k * size_factor(de)) * de ** 2 / 1e3
