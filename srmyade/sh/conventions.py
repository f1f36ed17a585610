"""The SH coefficient convention of srmyade, and checks on coefficient arrays.

Coefficients are pyshtools *complex* arrays of shape ``(2, n+1, n+1)``:
``c[0, l, m]`` holds :math:`a_l^{m}` and ``c[1, l, m]`` holds :math:`a_l^{-m}`
(``m >= 0``; entries with ``m > l`` are zero). The harmonics are the orthonormal
complex :math:`Y_l^m` with the Condon-Shortley phase (pyshtools
``normalization='ortho'``, ``csphase=-1``), identical to
``scipy.special.sph_harm_y(l, m, theta, phi)`` and to Eq. 13 of Zhang et al.
(2021) with Eq. 14's :math:`(-1)^m`. ``theta`` is the colatitude, ``phi`` the
longitude, and :math:`r(\\theta, \\phi) = \\sum a_l^m Y_l^m` (Eq. 12). With this
normalisation :math:`a_0^0 = 2\\sqrt{\\pi}\\,\\bar r` (mean radius :math:`\\bar r`),
and a real radius implies :math:`a_l^{-m} = (-1)^m \\overline{a_l^m}`.
"""
from __future__ import annotations

import numpy as np

from srmyade.errors import InputError

__all__ = ["NORMALIZATION", "CSPHASE", "KIND", "PYSHTOOLS_NORM", "check_coeffs", "degree_of",
           "truncate", "symmetry_error", "make_real_symmetric"]

NORMALIZATION = "ortho"
CSPHASE = -1
KIND = "complex"
PYSHTOOLS_NORM = 4  # integer code of 'ortho' in pyshtools.expand routines


def check_coeffs(coeffs, *, name: str = "coeffs", batch: bool = False) -> np.ndarray:
    """Return ``coeffs`` as a complex array after checking its shape and values.

    Parameters
    ----------
    coeffs : array_like
        Complex SH coefficients ``(2, n+1, n+1)`` (or ``(K, 2, n+1, n+1)`` if ``batch``).
    name : str
        Name used in error messages.
    batch : bool
        Accept a leading batch axis.

    Returns
    -------
    ndarray of complex128

    Raises
    ------
    InputError
        Wrong shape, or NaN/inf values.
    """
    c = np.asarray(coeffs)
    nd = 4 if batch else 3
    if c.ndim != nd or c.shape[-3] != 2 or c.shape[-1] != c.shape[-2] or c.shape[-1] < 1:
        want = "(K, 2, n+1, n+1)" if batch else "(2, n+1, n+1)"
        raise InputError(f"{name} must be a pyshtools coefficient array of shape {want}, got shape "
                         f"{c.shape}; build it with srmyade.sh.fit_mesh or read_anm")
    c = c.astype(np.complex128, copy=False)
    if not np.all(np.isfinite(c)):
        raise InputError(f"{name} contains NaN or infinite values; refit the shape")
    return c


def degree_of(coeffs) -> int:
    """The SH degree n of a coefficient array ``(..., 2, n+1, n+1)``."""
    return int(np.shape(coeffs)[-1]) - 1


def truncate(coeffs, degree: int) -> np.ndarray:
    """Coefficients truncated (or zero-padded) to ``degree``.

    Parameters
    ----------
    coeffs : array_like
        ``(..., 2, n+1, n+1)`` coefficients.
    degree : int
        Target degree (>= 0).

    Returns
    -------
    ndarray ``(..., 2, degree+1, degree+1)`` (a new array).
    """
    if int(degree) < 0:
        raise InputError(f"degree must be >= 0, got {degree}")
    c = np.asarray(coeffs)
    d = int(degree)
    out = np.zeros(c.shape[:-2] + (d + 1, d + 1), dtype=np.complex128)
    k = min(d, degree_of(c)) + 1
    out[..., :k, :k] = c[..., :k, :k]
    return out


def symmetry_error(coeffs) -> float:
    """Largest ``|a_l^{-m} - (-1)^m conj(a_l^m)|`` relative to ``|a_0^0|`` (0 for a real radius)."""
    c = np.asarray(coeffs)
    m = np.arange(c.shape[-1])
    sign = (-1.0) ** m
    diff = np.abs(c[..., 1, :, :] - sign * np.conj(c[..., 0, :, :]))
    diff[..., :, 0] = np.abs(c[..., 0, :, 0].imag)  # m = 0 must be real
    scale = max(float(np.max(np.abs(c[..., 0, 0, 0]))), 1e-300)
    return float(diff.max() / scale)


def make_real_symmetric(coeffs) -> np.ndarray:
    """Coefficients of the real part of the series: enforce ``a_l^{-m} = (-1)^m conj(a_l^m)``."""
    c = np.array(coeffs, dtype=np.complex128)
    m = np.arange(c.shape[-1])
    sign = (-1.0) ** m
    pos = 0.5 * (c[..., 0, :, :] + sign * np.conj(c[..., 1, :, :]))
    pos[..., :, 0] = c[..., 0, :, 0].real  # the m = -0 slot is empty in pyshtools arrays
    c[..., 0, :, :] = pos
    c[..., 1, :, :] = sign * np.conj(pos)
    c[..., 1, :, 0] = 0.0  # pyshtools leaves the m = -0 slot empty
    return c
