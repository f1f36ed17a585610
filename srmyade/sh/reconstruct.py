"""SH coefficients -> closed triangle mesh (grid synthesis on a cached sphere triangulation)."""
from __future__ import annotations

from functools import lru_cache

import numpy as np

from srmyade.errors import InputError
from srmyade.progress import get_logger
from srmyade.sh.conventions import CSPHASE, PYSHTOOLS_NORM, check_coeffs, degree_of

__all__ = ["reconstruct_mesh", "sphere_grid", "synthesise_dh", "default_reconstruction_grid"]

_log = get_logger("sh.reconstruct")


def default_reconstruction_grid(degree: int) -> int:
    """Grid degree used by :func:`reconstruct_mesh` by default: ``max(2 * degree, 24)``."""
    return max(2 * int(degree), 24)


@lru_cache(maxsize=16)
def sphere_grid(lmax_grid: int) -> tuple[np.ndarray, np.ndarray]:
    """Closed triangulated unit sphere on the extended Driscoll-Healy grid of ``lmax_grid``.

    Returns
    -------
    directions : ndarray (V, 3)
        Unit vertex directions: north pole, rings i = 1..n-1 (theta = pi i / n, 2n longitudes
        phi = pi j / n each), south pole; V = 2 + 2n(n-1), n = 2 * lmax_grid + 2.
    faces : ndarray (F, 3) int
        Outward-oriented triangles, F = 4n(n-1); the surface is closed (watertight).

    Notes
    -----
    The arrays are cached per resolution and read-only.
    """
    n = 2 * int(lmax_grid) + 2
    nphi = 2 * n
    th = np.pi * np.arange(1, n) / n
    ph = np.pi * np.arange(nphi) / n
    st = np.sin(th)[:, None]
    ring = np.stack([st * np.cos(ph)[None, :], st * np.sin(ph)[None, :],
                     np.repeat(np.cos(th)[:, None], nphi, axis=1)], axis=-1).reshape(-1, 3)
    dirs = np.vstack([[0.0, 0.0, 1.0], ring, [0.0, 0.0, -1.0]])
    north, south = 0, len(dirs) - 1
    idx = 1 + np.arange((n - 1) * nphi).reshape(n - 1, nphi)
    nxt = np.roll(idx, -1, axis=1)
    a, b, c, d = idx[:-1], idx[1:], nxt[1:], nxt[:-1]   # (i,j) (i+1,j) (i+1,j+1) (i,j+1)
    quads = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3),
                            np.stack([a, c, d], -1).reshape(-1, 3)])
    top = np.stack([np.full(nphi, north), idx[0], nxt[0]], -1)
    bottom = np.stack([idx[-1], np.full(nphi, south), nxt[-1]], -1)
    faces = np.concatenate([top, quads, bottom]).astype(np.int64)
    dirs.setflags(write=False)
    faces.setflags(write=False)
    return dirs, faces


def synthesise_dh(coeffs, lmax_grid: int) -> np.ndarray:
    """r on the extended Driscoll-Healy grid (n+1, 2n+1), n = 2*lmax_grid+2 (pyshtools FFT)."""
    import pyshtools

    c = check_coeffs(coeffs)
    grid = pyshtools.expand.MakeGridDHC(c, lmax=int(lmax_grid), norm=PYSHTOOLS_NORM, sampling=2,
                                        csphase=CSPHASE, lmax_calc=min(int(lmax_grid), degree_of(c)),
                                        extend=True)
    return grid.real


def reconstruct_mesh(coeffs, *, lmax_grid: int | None = None):
    """Closed triangle mesh of the SH surface r(theta, phi) (Eq. 12).

    Parameters
    ----------
    coeffs : array_like
        Complex coefficients ``(2, n+1, n+1)`` (srmyade convention).
    lmax_grid : int, optional
        Resolution: vertices on the Driscoll-Healy grid of this degree (2 + 2m(m-1) vertices,
        m = 2*lmax_grid+2); default ``max(2 * n, 24)`` (n = 25: 20 606 vertices, 41 208 faces).

    Returns
    -------
    trimesh.Trimesh
        Watertight, outward-oriented mesh centred on the SH origin, in the coefficients' unit.

    Raises
    ------
    InputError
        The series has a non-positive radius somewhere (no valid star-shaped surface).

    Notes
    -----
    r is synthesised on the grid by pyshtools' FFT-based ``MakeGridDHC`` and scales the cached
    unit directions of :func:`sphere_grid`; no per-vertex Python work.
    """
    import trimesh

    c = check_coeffs(coeffs)
    L = default_reconstruction_grid(degree_of(c)) if lmax_grid is None else int(lmax_grid)
    if L < 1:
        raise InputError(f"lmax_grid must be >= 1, got {lmax_grid}")
    dirs, faces = sphere_grid(L)
    g = synthesise_dh(c, L)
    n = g.shape[0] - 1
    r = np.concatenate([[g[0, 0]], g[1:n, :-1].ravel(), [g[n, 0]]])
    if not np.all(r > 0):
        raise InputError(f"the SH series has a non-positive radius (min {r.min():.3g}): it is not a "
                         "valid star-shaped surface; check the coefficients (a_0^0 must dominate)")
    return trimesh.Trimesh(vertices=dirs * r[:, None], faces=faces, process=False, validate=False)
