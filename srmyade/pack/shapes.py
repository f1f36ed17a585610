"""Block shapes for the ball filler: anything with a vectorised inside test.

The filler only needs ``contains(points (P, 3)) -> bool (P,)`` in the block frame. This module
gives analytic shapes (sphere, ellipsoid) for tests and benchmarks, and :class:`RadialShape`,
a star-shaped body whose radius ``r(theta, phi)`` is tabulated on a grid once and interpolated
bilinearly, which makes the inside test of a degree-25 SH block ~100x cheaper than evaluating
the series at every point. Generated blocks are ``RadialShape.from_sh(coeffs, scale)``.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

__all__ = ["RadialShape", "sphere_shape", "ellipsoid_shape", "shape_volume", "sphere_directions",
           "ellipsoid_radius"]


def sphere_directions(n: int = 26) -> np.ndarray:
    """``n`` near-uniform unit vectors (Fibonacci sphere) used to probe a ball's surface."""
    k = np.arange(n) + 0.5
    z = 1.0 - 2.0 * k / n
    t = np.pi * (1.0 + 5 ** 0.5) * k
    s = np.sqrt(1.0 - z * z)
    return np.column_stack([s * np.cos(t), s * np.sin(t), z])


def sphere_shape(radius: float) -> Callable[[np.ndarray], np.ndarray]:
    """Inside test of a sphere of ``radius`` centred at the origin."""
    r2 = float(radius) ** 2
    return lambda p: np.einsum("ij,ij->i", p, p) <= r2


def ellipsoid_shape(a: float, b: float, c: float) -> Callable[[np.ndarray], np.ndarray]:
    """Inside test of the ellipsoid with semi-axes ``a, b, c`` along x, y, z."""
    inv = 1.0 / np.array([a, b, c], float) ** 2
    return lambda p: (np.asarray(p) ** 2) @ inv <= 1.0


def ellipsoid_radius(a: float, b: float, c: float):
    """Radial function r(theta, phi) of an ellipsoid (theta colatitude, phi longitude)."""
    def r(theta, phi):
        st = np.sin(theta)
        u = (st * np.cos(phi) / a) ** 2 + (st * np.sin(phi) / b) ** 2 + (np.cos(theta) / c) ** 2
        return 1.0 / np.sqrt(u)
    return r


@dataclass
class RadialShape:
    """A star-shaped body ``|x| <= r(theta, phi)`` with ``r`` tabulated on a regular grid.

    Attributes
    ----------
    r_grid : ndarray (nt, np)
        Radius at colatitudes ``theta_k = pi (k + 0.5) / nt`` and longitudes
        ``phi_l = 2 pi l / np``.
    """

    r_grid: np.ndarray

    @classmethod
    def from_function(cls, radius_fn, n_theta: int = 64, n_phi: int = 128) -> RadialShape:
        """Tabulate ``radius_fn(theta, phi)`` (vectorised) on the grid."""
        th = np.pi * (np.arange(n_theta) + 0.5) / n_theta
        ph = 2.0 * np.pi * np.arange(n_phi) / n_phi
        T, P = np.meshgrid(th, ph, indexing="ij")
        r = np.asarray(radius_fn(T, P), float).reshape(T.shape)
        if not np.all(np.isfinite(r)) or r.min() <= 0:
            raise ValueError("the radial function must be finite and > 0 everywhere; the shape "
                             "is not star-shaped about its centre")
        return cls(r)

    @classmethod
    def from_sh(cls, coeffs, scale: float = 1.0, n_theta: int = 64, n_phi: int = 128) -> RadialShape:
        """Tabulate an SH shape (srmyade convention) times ``scale``."""
        from srmyade.sh import evaluate_radius

        return cls.from_function(lambda t, p: scale * np.real(evaluate_radius(coeffs, t, p)),
                                 n_theta, n_phi)

    @property
    def r_max(self) -> float:
        """Largest tabulated radius (half-size of a bounding cube)."""
        return float(self.r_grid.max())

    def radius(self, theta: np.ndarray, phi: np.ndarray) -> np.ndarray:
        """Bilinear interpolation of ``r`` (periodic in phi, clamped in theta)."""
        nt, npp = self.r_grid.shape
        u = np.clip(theta / np.pi * nt - 0.5, 0.0, nt - 1.0)
        v = (phi / (2.0 * np.pi) * npp) % npp
        i0 = np.minimum(u.astype(int), nt - 2) if nt > 1 else np.zeros_like(u, int)
        j0 = v.astype(int) % npp
        fu, fv = u - i0, v - np.floor(v)
        i1, j1 = np.minimum(i0 + 1, nt - 1), (j0 + 1) % npp
        g = self.r_grid
        return ((1 - fu) * (1 - fv) * g[i0, j0] + fu * (1 - fv) * g[i1, j0]
                + (1 - fu) * fv * g[i0, j1] + fu * fv * g[i1, j1])

    def contains(self, points: np.ndarray) -> np.ndarray:
        """True where ``|p| <= r(theta(p), phi(p))``."""
        p = np.asarray(points, float)
        d = np.sqrt(np.einsum("ij,ij->i", p, p))
        theta = np.arccos(np.clip(p[:, 2] / np.maximum(d, 1e-300), -1.0, 1.0))
        phi = np.arctan2(p[:, 1], p[:, 0])
        return d <= self.radius(theta, phi)

    __call__ = contains


def shape_volume(contains, bounds_min, bounds_max, *, n: int = 64) -> float:
    """Volume of ``contains`` by counting the centres of an ``n^3`` grid over the bounds."""
    lo, hi = np.asarray(bounds_min, float), np.asarray(bounds_max, float)
    h = (hi - lo) / n
    axes = [lo[k] + h[k] * (np.arange(n) + 0.5) for k in range(3)]
    X, Y, Z = np.meshgrid(*axes, indexing="ij")
    inside = contains(np.column_stack([X.ravel(), Y.ravel(), Z.ravel()]))
    return float(np.count_nonzero(inside) * np.prod(h))
