"""Evaluate an SH radius at arbitrary directions, point-in-shape tests, series volume."""
from __future__ import annotations

from functools import lru_cache

import numpy as np

from srmyade.errors import InputError
from srmyade.sh.conventions import CSPHASE, PYSHTOOLS_NORM, check_coeffs, degree_of

__all__ = ["evaluate_radius", "contains", "series_volume", "glq_grid", "cartesian_to_spherical"]

_CHUNK = 16384


@lru_cache(maxsize=64)
def _recursion_factors(degree: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Factors of the orthonormal associated-Legendre recursions up to ``degree``."""
    n = np.arange(degree + 1, dtype=float)
    m = np.arange(degree + 1, dtype=float)
    N, M = np.meshgrid(n, m, indexing="ij")
    with np.errstate(divide="ignore", invalid="ignore"):
        a = np.sqrt((4 * N ** 2 - 1) / (N ** 2 - M ** 2))
        b = np.sqrt(((N - 1) ** 2 - M ** 2) / (4 * (N - 1) ** 2 - 1))
    a[~np.isfinite(a)] = 0.0
    b[~np.isfinite(b)] = 0.0
    diag = np.zeros(degree + 1)
    diag[1:] = -np.sqrt((2 * m[1:] + 1) / (2 * m[1:]))  # includes the Condon-Shortley phase
    for arr in (a, b, diag):
        arr.setflags(write=False)
    return a, b, diag


def _radius_chunk(c: np.ndarray, theta: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """r(theta, phi) for 1-D arrays, by the stable recursion over n at fixed m."""
    L = degree_of(c)
    a, b, diag = _recursion_factors(L)
    x = np.cos(theta)
    s = np.sin(theta)
    pmm = np.full_like(x, 1.0 / np.sqrt(4.0 * np.pi))
    eiphi = np.exp(1j * phi)
    emphi = np.ones_like(eiphi)
    r = np.zeros_like(x)
    pos = c[0]
    for m in range(L + 1):
        if m > 0:
            pmm = diag[m] * s * pmm
            emphi = emphi * eiphi
        acc = pos[m, m] * pmm
        p2 = pmm
        if m < L:
            p1 = np.sqrt(2.0 * m + 3.0) * x * pmm
            acc = acc + pos[m + 1, m] * p1
            for n in range(m + 2, L + 1):
                p1, p2 = a[n, m] * (x * p1 - b[n, m] * p2), p1
                acc = acc + pos[n, m] * p1
        term = (acc * emphi).real
        r += term if m == 0 else 2.0 * term
    return r


def evaluate_radius(coeffs, theta, phi) -> np.ndarray:
    """SH radius r(theta, phi) of Eq. 12 at arbitrary directions.

    Parameters
    ----------
    coeffs : array_like
        Complex coefficients ``(2, n+1, n+1)`` (srmyade convention, see
        :mod:`srmyade.sh.conventions`); the series is assumed real, i.e.
        ``a_n^-m = (-1)^m conj(a_n^m)``, and only ``m >= 0`` terms are read.
    theta, phi : array_like
        Colatitude and longitude in radians, broadcastable to each other.

    Returns
    -------
    ndarray
        Radii with the broadcast shape of ``theta`` and ``phi``, in the unit of the coefficients.

    Notes
    -----
    :math:`r = \\sum_n [a_n^0 \\bar P_n^0 + 2\\,\\mathrm{Re}\\sum_{m>0} a_n^m \\bar P_n^m(\\cos\\theta)e^{im\\phi}]`
    with orthonormal :math:`\\bar P_n^m` (Eqs. 12-14) computed by the standard three-term
    recursion in n at fixed m (stable to high degree); cost O(n^2) per point, vectorised over
    points in chunks, so memory stays O(points).

    Examples
    --------
    >>> import numpy as np
    >>> c = np.zeros((2, 3, 3), complex); c[0, 0, 0] = 2 * np.sqrt(np.pi)
    >>> float(evaluate_radius(c, 0.3, 1.0))
    1.0
    """
    c = check_coeffs(coeffs)
    th, ph = np.broadcast_arrays(np.asarray(theta, dtype=float), np.asarray(phi, dtype=float))
    shape = th.shape
    th = th.ravel()
    ph = ph.ravel()
    if not (np.all(np.isfinite(th)) and np.all(np.isfinite(ph))):
        raise InputError("theta/phi contain NaN or infinite values")
    out = np.empty(th.size)
    for i in range(0, th.size, _CHUNK):
        out[i:i + _CHUNK] = _radius_chunk(c, th[i:i + _CHUNK], ph[i:i + _CHUNK])
    return out.reshape(shape)


def cartesian_to_spherical(points) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(rho, theta, phi)`` of points ``(..., 3)`` about the origin (theta colatitude)."""
    p = np.asarray(points, dtype=float)
    rho = np.linalg.norm(p, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        theta = np.arccos(np.clip(np.where(rho > 0, p[..., 2] / np.where(rho > 0, rho, 1), 1.0), -1, 1))
    phi = np.mod(np.arctan2(p[..., 1], p[..., 0]), 2 * np.pi)
    return rho, theta, phi


def contains(coeffs, points) -> np.ndarray:
    """Which points lie inside the SH shape (radial test from the SH origin).

    Parameters
    ----------
    coeffs : array_like
        Complex coefficients ``(2, n+1, n+1)``.
    points : array_like
        ``(N, 3)`` (or ``(..., 3)``) points in the shape frame, same unit as the coefficients.

    Returns
    -------
    ndarray of bool
        ``True`` where ``|p| <= r(theta(p), phi(p))`` (the surface counts as inside).

    Notes
    -----
    The shape is star-shaped from its SH origin by construction, so the radial test is exact.
    Cost is that of :func:`evaluate_radius` (about 2.5e5 points per second per core at n = 25);
    points farther than the largest possible radius (the sum of |a_n^m| |Y| bounds) skip it.
    """
    c = check_coeffs(coeffs)
    p = np.asarray(points, dtype=float)
    if p.shape[-1:] != (3,):
        raise InputError(f"points must have shape (N, 3), got {p.shape}")
    rho, theta, phi = cartesian_to_spherical(p)
    # |Y_n^m| <= sqrt((2n+1)/(4 pi)): a cheap bound on r rejects far points without evaluation
    n = np.arange(degree_of(c) + 1)
    bound = float(np.sum(np.sqrt((2 * n[:, None] + 1) / (4 * np.pi)) * (np.abs(c[0]) + np.abs(c[1]))))
    out = np.zeros(rho.shape, dtype=bool)
    near = rho <= bound
    if np.any(near):
        out[near] = rho[near] <= evaluate_radius(c, theta[near], phi[near])
    return out


@lru_cache(maxsize=32)
def glq_grid(lmax: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Gauss-Legendre grid of pyshtools at ``lmax``: (colatitudes, longitudes, cell weights).

    ``weights[i, j]`` integrates over the unit sphere: sum(w * f) = integral of f dOmega,
    exactly for band-limited f of degree <= 2*lmax + 1 in latitude and <= 2*lmax in longitude.
    """
    import pyshtools

    zero, w = pyshtools.expand.SHGLQ(lmax)
    theta = np.arccos(zero)
    nlon = 2 * lmax + 1
    phi = 2 * np.pi * np.arange(nlon) / nlon
    weights = np.outer(w, np.full(nlon, 2 * np.pi / nlon))
    for arr in (theta, phi, weights):
        arr.setflags(write=False)
    return theta, phi, weights


def synthesise_glq(coeffs, lmax: int) -> np.ndarray:
    """r on the pyshtools GLQ grid of ``lmax`` (real part), shape ``(lmax+1, 2*lmax+1)``."""
    import pyshtools

    c = check_coeffs(coeffs)
    zero, _ = pyshtools.expand.SHGLQ(lmax)
    grid = pyshtools.expand.MakeGridGLQC(c, zero, norm=PYSHTOOLS_NORM, csphase=CSPHASE,
                                         lmax=lmax, lmax_calc=min(lmax, degree_of(c)))
    return np.ascontiguousarray(grid.real)


def series_volume(coeffs) -> float:
    """Volume enclosed by the SH surface, (1/3) * integral of r^3 dOmega, exactly.

    Parameters
    ----------
    coeffs : array_like
        Complex coefficients ``(2, n+1, n+1)``; r must be positive everywhere.

    Returns
    -------
    float
        Volume in the cube of the coefficients' unit.

    Notes
    -----
    For a star-shaped solid :math:`V = \\frac{1}{3}\\oint r^3\\,d\\Omega`. r^3 is band-limited to
    degree 3n, integrated exactly by Gauss-Legendre quadrature with lmax = ceil(3n/2) + 1.
    """
    c = check_coeffs(coeffs)
    lmax = (3 * degree_of(c) + 1) // 2 + 1
    r = synthesise_glq(c, lmax)
    _, _, w = glq_grid(lmax)
    return float(np.sum(w * r ** 3) / 3.0)
