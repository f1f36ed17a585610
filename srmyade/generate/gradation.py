"""Gradation of generated blocks (Table 2): class volumes and the within-class size law.

Within a class ``[d_min, d_max]`` (mm) the block size D follows a truncated
power law ``p(D) ∝ D^-b``. When the config gives the paper's block count of the
class, ``b`` is fitted so that the mean block volume equals class volume /
count (with the shape factor ``c = V / D^3`` of the accepted shapes measured on
a pilot sample): drawing blocks until the class volume is met then reproduces
both the volume and the count of Table 2. Classes without a count use
``generation.size_law_exponent`` (default 3.5: the number density of a Fuller
curve with exponent 0.5). ``size_law: uniform`` uses b = 0 for every class.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

__all__ = ["box_volume_mm3", "class_volumes_mm3", "PowerLaw", "fit_power_exponent", "B_LIMIT"]

B_LIMIT = 60.0  # |b| beyond this concentrates all mass within ~1 % of a class edge


def box_volume_mm3(diameter_mm: float, height_mm: float) -> float:
    """Volume of the cylindrical shear box, ``pi/4 d^2 h`` (mm^3)."""
    if not (diameter_mm > 0 and height_mm > 0):
        raise ValueError("box diameter and height must be > 0")
    return 0.25 * math.pi * diameter_mm ** 2 * height_mm


def class_volumes_mm3(gradation, box_volume: float) -> np.ndarray:
    """Target block volume of each class: ``vbp_pct / 100 * box volume`` (mm^3)."""
    return np.array([c.vbp_pct / 100.0 * box_volume for c in gradation])


def _log_moment(q: float, L: float) -> float:
    """log of ∫_1^{e^L} t^q dt."""
    k = q + 1.0
    if abs(k * L) < 1e-12:
        return math.log(L)
    if k > 0:
        return k * L + math.log(-math.expm1(-k * L)) - math.log(k)
    return math.log(math.expm1(k * L) / k) if k * L > -700 else -math.log(-k)


@dataclass(frozen=True)
class PowerLaw:
    """Truncated power law ``p(D) ∝ D^-b`` on ``[d_min, d_max]`` (mm)."""

    d_min: float
    d_max: float
    b: float

    def __post_init__(self):
        if not 0 < self.d_min < self.d_max:
            raise ValueError(f"PowerLaw: need 0 < d_min < d_max, got [{self.d_min}, {self.d_max}]")
        if not math.isfinite(self.b):
            raise ValueError("PowerLaw: exponent b must be finite")

    @property
    def _L(self) -> float:
        return math.log(self.d_max / self.d_min)

    def moment(self, p: float) -> float:
        """``E[D^p]`` (analytic)."""
        L = self._L
        return self.d_min ** p * math.exp(_log_moment(p - self.b, L) - _log_moment(-self.b, L))

    def cdf(self, d: np.ndarray) -> np.ndarray:
        """Cumulative distribution function."""
        d = np.clip(np.asarray(d, dtype=float), self.d_min, self.d_max)
        k, L = 1.0 - self.b, self._L
        lt = np.log(d / self.d_min)
        if abs(k * L) < 1e-12:
            return lt / L
        return np.expm1(k * lt) / math.expm1(k * L)

    def ppf(self, u: np.ndarray) -> np.ndarray:
        """Inverse CDF (analytic)."""
        u = np.asarray(u, dtype=float)
        k, L = 1.0 - self.b, self._L
        if abs(k * L) < 1e-12:
            return self.d_min * np.exp(u * L)
        return self.d_min * np.exp(np.log1p(u * math.expm1(k * L)) / k)

    def sample(self, rng: np.random.Generator, size: int) -> np.ndarray:
        """Draw ``size`` sizes (mm) by inverse CDF."""
        return np.clip(self.ppf(rng.random(int(size))), self.d_min, self.d_max)


def fit_power_exponent(d_min: float, d_max: float, mean_volume_mm3: float,
                       shape_factor: float) -> tuple[float, bool]:
    """Exponent b of ``p(D) ∝ D^-b`` giving a mean block volume.

    Parameters
    ----------
    d_min, d_max : float
        Class limits (mm).
    mean_volume_mm3 : float
        Target mean block volume (class volume / paper count).
    shape_factor : float
        Mean ``c = V / D^3`` of accepted shapes (so that ``E[V] = c E[D^3]``).

    Returns
    -------
    b : float
        Fitted exponent, clipped to ``[-B_LIMIT, B_LIMIT]``.
    exact : bool
        False if the target is outside what the class can give
        (``c d_min^3 .. c d_max^3``); b is then the limit closest to it.

    Notes
    -----
    ``E[D^3]`` decreases monotonically with b, so the root is unique (Brent's method).
    """
    if not (mean_volume_mm3 > 0 and shape_factor > 0):
        raise ValueError("fit_power_exponent: mean volume and shape factor must be > 0")
    target = math.log(mean_volume_mm3 / shape_factor)

    def g(b: float) -> float:
        return math.log(PowerLaw(d_min, d_max, b).moment(3.0)) - target

    lo, hi = -B_LIMIT, B_LIMIT
    g_lo, g_hi = g(lo), g(hi)
    if g_lo <= 0:
        return lo, False
    if g_hi >= 0:
        return hi, False
    return float(brentq(g, lo, hi, xtol=1e-10)), True
