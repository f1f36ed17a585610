"""Normalise SH shapes (Sec. 3.1.3): principal axes on z (long), y, x (short); unit volume."""
from __future__ import annotations

import numpy as np

from srmyade.errors import InputError
from srmyade.sh.conventions import check_coeffs, degree_of
from srmyade.sh.evaluate import cartesian_to_spherical, evaluate_radius, glq_grid, series_volume, synthesise_glq
from srmyade.sh.fit import dh_colatitudes, fit_mesh, fit_radius_grid
from srmyade.sh.reconstruct import reconstruct_mesh

__all__ = ["normalise", "rotate_coeffs", "third_moments"]

_RECENTRE_TOL = 1e-4   # centroid offset (relative to the equivalent radius) that triggers a refit
_TIE_TOL = 1e-3        # |third moment| below this (relative) counts as symmetric


def rotate_coeffs(coeffs, rotation) -> np.ndarray:
    """Coefficients of the shape rotated by ``rotation`` about the SH origin.

    Parameters
    ----------
    coeffs : array_like
        Complex coefficients ``(2, n+1, n+1)``.
    rotation : array_like (3, 3)
        Proper rotation matrix R; a point p of the shape moves to R p.

    Returns
    -------
    ndarray (2, n+1, n+1) complex

    Notes
    -----
    The rotated radius is r'(d) = r(R^T d). It is band-limited to the same degree n, so sampling
    it on the Driscoll-Healy grid of degree n and expanding is exact to round-off; this avoids
    any Euler-angle convention.
    """
    c = check_coeffs(coeffs)
    R = np.asarray(rotation, dtype=float)
    if R.shape != (3, 3) or not np.allclose(R @ R.T, np.eye(3), atol=1e-8) or np.linalg.det(R) < 0:
        raise InputError("rotation must be a proper 3x3 rotation matrix (orthonormal, det = +1)")
    L = degree_of(c)
    th = dh_colatitudes(L)
    ph = np.pi * np.arange(2 * len(th)) / len(th)
    T, P = np.meshgrid(th, ph, indexing="ij")
    d = np.stack([np.sin(T) * np.cos(P), np.sin(T) * np.sin(P), np.cos(T)], axis=-1)
    _, t0, p0 = cartesian_to_spherical(d @ R)           # rows: R^T d
    return fit_radius_grid(evaluate_radius(c, t0, p0), L)


def third_moments(coeffs, axes, centre=None) -> np.ndarray:
    """Volume third moments of the SH solid along unit ``axes`` (rows) about ``centre``.

    Notes
    -----
    M3(u) = integral over the solid of ((x - c) . u)^3 dV
          = integral dOmega [a^3 r^6/6 - 3 a^2 b r^5/5 + 3 a b^2 r^4/4 - b^3 r^3/3],
    a = d . u, b = c . u, by Gauss-Legendre quadrature exact for the band-limited integrand.
    """
    c = check_coeffs(coeffs)
    L = degree_of(c)
    lmax = 3 * L + 2
    r = synthesise_glq(c, lmax)
    th, ph, w = glq_grid(lmax)
    T, P = np.meshgrid(th, ph, indexing="ij")
    d = np.stack([np.sin(T) * np.cos(P), np.sin(T) * np.sin(P), np.cos(T)], axis=-1)
    u = np.atleast_2d(np.asarray(axes, dtype=float))
    cen = np.zeros(3) if centre is None else np.asarray(centre, dtype=float)
    out = []
    for ax in u:
        a = d @ ax
        b = float(cen @ ax)
        f = a ** 3 * r ** 6 / 6 - 3 * a ** 2 * b * r ** 5 / 5 + 3 * a * b ** 2 * r ** 4 / 4 - b ** 3 * r ** 3 / 3
        out.append(float(np.sum(w * f)))
    return np.array(out)


def _frame(coeffs, mesh) -> tuple[np.ndarray, np.ndarray]:
    """(centroid, R) with R rows = short, intermediate, long axes, signs fixed, det +1."""
    from srmyade.morphology import principal_axes

    centroid, axes, _ = principal_axes(mesh)
    axes = np.array(axes, dtype=float)
    volume = float(mesh.volume)
    req = (3 * volume / (4 * np.pi)) ** (1 / 3)
    m3 = third_moments(coeffs, axes[:2], centroid)
    for k in range(2):  # long, intermediate: point to the side of positive third moment
        s = m3[k]
        if abs(s) <= _TIE_TOL * volume * req ** 3:
            s = axes[k][np.argmax(np.abs(axes[k]))]
        if s < 0:
            axes[k] = -axes[k]
    R = np.array([np.cross(axes[1], axes[0]), axes[1], axes[0]])   # x = y × z
    R /= np.linalg.norm(R, axis=1, keepdims=True)
    return np.asarray(centroid, dtype=float), R


def normalise(coeffs, *, lmax_grid: int | None = None, recentre: bool = True,
              return_centre: bool = False):
    """Rotate an SH shape to its principal axes and scale it to unit volume (Sec. 3.1.3).

    Parameters
    ----------
    coeffs : array_like
        Complex coefficients ``(2, n+1, n+1)`` of a shape (any length unit).
    lmax_grid : int, optional
        Resolution of the reconstruction used for the principal axes (default ``2 n``).
    recentre : bool
        Move the SH origin to the volume centroid when they differ (default). ``False`` keeps
        the origin (faster: no ray casting; for shapes already centred, such as blends of
        normalised shapes).
    return_centre : bool
        Also return the centre that became the origin (see Returns).

    Returns
    -------
    coeffs_unit : ndarray (2, n+1, n+1) complex
        The shape about its volume centroid, long axis on z, intermediate on y, short on x,
        volume 1.
    scale : float
        Linear factor: original shape = ``scale`` x unit shape (``scale = V**(1/3)``).
    rotation : ndarray (3, 3)
        R with rows = short, intermediate, long axes of the input; a point p of the input maps
        to ``R @ (p - centre) / scale`` in the unit frame.
    centre : ndarray (3,)
        Only if ``return_centre``: the point of the input frame that became the origin (the
        volume centroid; zeros if it was within 1e-4 r_eq of the SH origin or ``recentre`` is off).

    Raises
    ------
    InputError
        Invalid coefficients or a series with non-positive radius.

    Notes
    -----
    Axes: :func:`srmyade.morphology.principal_axes` of the reconstructed mesh (area-weighted
    surface PCA). Signs (deterministic, triangulation-independent): the long and intermediate axes
    point to the side where the solid's volume third moment along them is positive (ties, i.e.
    |M3| < 1e-3 V r_eq^3 for symmetric shapes: the axis' largest component is made positive); the
    short axis completes the right-handed frame, x = y × z. If the centroid is off the SH origin by
    more than 1e-4 r_eq (imported .anm shapes, blends) the radius about the centroid is
    re-sampled by ray casting the reconstructed mesh (the shape must stay star-shaped about its
    centroid; the outermost hit is kept), otherwise the rotation is exact
    (:func:`rotate_coeffs`). Volumes are exact series volumes (:func:`series_volume`); the scaling
    is linear, a_n^m / V^(1/3): the unit shape has volume 1 and ``scale**3`` is the volume of the
    input series, so ``scale`` x unit keeps the input's volume even after a re-sampling.
    """
    c = check_coeffs(coeffs)
    L = degree_of(c)
    mesh = reconstruct_mesh(c, lmax_grid=lmax_grid)
    centre, R = _frame(c, mesh)
    req = (3 * float(mesh.volume) / (4 * np.pi)) ** (1 / 3)
    if recentre and np.linalg.norm(centre) > _RECENTRE_TOL * req:
        import trimesh

        fine = reconstruct_mesh(c, lmax_grid=max(4 * L, 32))   # finer mesh: less chord error
        moved = trimesh.Trimesh((fine.vertices - centre) @ R.T, fine.faces, process=False)
        rot = fit_mesh(moved, L, centre=np.zeros(3), grid_lmax=max(2 * L, 16)).coeffs
    else:
        centre = np.zeros(3)
        rot = rotate_coeffs(c, R)
    volume, volume_rot = series_volume(c), series_volume(rot)
    if not (volume > 0 and volume_rot > 0):
        raise InputError("the SH shape has no positive volume; check the coefficients")
    scale = volume ** (1 / 3)
    unit = rot / volume_rot ** (1 / 3)
    if return_centre:
        return unit, float(scale), R, centre
    return unit, float(scale), R
