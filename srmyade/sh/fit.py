"""Fit SH coefficients to a closed mesh: sample r(theta, phi) from a centre, expand (Sec. 3.1.1)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from srmyade.errors import InputError
from srmyade.progress import get_logger
from srmyade.sh.conventions import CSPHASE, PYSHTOOLS_NORM, make_real_symmetric
from srmyade.sh.raycast import radial_hits

__all__ = ["SHFit", "fit_mesh", "fit_radius_grid", "dh_colatitudes", "default_fit_grid"]

_log = get_logger("sh.fit")


@dataclass(frozen=True)
class SHFit:
    """An SH fit of one mesh.

    Attributes
    ----------
    coeffs : ndarray (2, n+1, n+1) complex
        Coefficients about ``centre`` (srmyade convention), in the mesh's length unit.
    centre : ndarray (3,)
        Origin of the rays (the mesh's volume centroid unless given), mesh coordinates.
    star_fraction : float
        Fraction of rays crossing the surface exactly once (1.0 for a star-shaped mesh).
    degree : int
        SH degree n.
    grid_lmax : int
        Degree of the Driscoll-Healy sampling grid ((2L+2) x (4L+4) rays).
    n_rays : int
        Number of rays cast.
    """

    coeffs: np.ndarray
    centre: np.ndarray
    star_fraction: float
    degree: int
    grid_lmax: int
    n_rays: int

    @property
    def non_star_fraction(self) -> float:
        """Fraction of rays crossing the surface more than once (the outermost hit is kept)."""
        return 1.0 - self.star_fraction


def default_fit_grid(degree: int) -> int:
    """Sampling-grid degree used by :func:`fit_mesh` by default: ``max(2 * degree, 16)``."""
    return max(2 * int(degree), 16)


def dh_colatitudes(grid_lmax: int) -> np.ndarray:
    """Colatitudes of the Driscoll-Healy grid (sampling=2) of ``grid_lmax``: pi*i/n, n=2L+2."""
    n = 2 * int(grid_lmax) + 2
    return np.pi * np.arange(n) / n


def fit_radius_grid(r_grid, degree: int) -> np.ndarray:
    """Expand radii sampled on a Driscoll-Healy grid (sampling=2) to degree ``degree``.

    Parameters
    ----------
    r_grid : array_like (n, 2n)
        r(theta_i, phi_j) with theta_i = pi i / n, phi_j = pi j / n (n even).
    degree : int
        Degree of the returned coefficients; at most n/2 - 1.

    Returns
    -------
    ndarray (2, degree+1, degree+1) complex
        Orthonormal complex coefficients with csphase = -1 (exact quadrature of Eq. 12).
    """
    import pyshtools

    g = np.asarray(r_grid, dtype=float)
    if g.ndim != 2 or g.shape[1] != 2 * g.shape[0] or g.shape[0] % 2:
        raise InputError(f"r_grid must be a Driscoll-Healy (n, 2n) grid with n even, got {g.shape}")
    lmax_grid = g.shape[0] // 2 - 1
    if not 0 <= int(degree) <= lmax_grid:
        raise InputError(f"degree {degree} exceeds the grid's resolution (max {lmax_grid})")
    c = pyshtools.expand.SHExpandDHC(g.astype(np.complex128), norm=PYSHTOOLS_NORM, sampling=2,
                                     csphase=CSPHASE, lmax_calc=int(degree))
    return make_real_symmetric(c)


def fit_mesh(mesh, degree: int = 25, *, centre=None, grid_lmax: int | None = None) -> SHFit:
    """Fit the SH series of Eq. 12 to a closed triangle mesh.

    Parameters
    ----------
    mesh : trimesh.Trimesh
        Closed surface (any length unit; the coefficients carry it).
    degree : int
        SH degree n (paper: 25).
    centre : array_like (3,), optional
        Ray origin; default the volume centroid ``mesh.center_mass``.
    grid_lmax : int, optional
        Degree L of the sampling grid, (2L+2) x (4L+4) rays; default ``max(2*degree, 16)``.
        A grid finer than the fit degree reduces aliasing of the non-band-limited surface.

    Returns
    -------
    SHFit

    Raises
    ------
    InputError
        Not a triangle mesh, centre outside the mesh, or rays escaping through holes.

    Notes
    -----
    r(theta_i, phi_j) is the distance from the centre to the surface along each grid ray
    (exact ray-triangle intersection, :func:`srmyade.sh.raycast.radial_hits`); the coefficients
    are the exact Driscoll-Healy quadrature of a_n^m = integral of r conj(Y_n^m) dOmega
    (pyshtools ``SHExpandDHC``, ``norm=4``, ``csphase=-1``). A shape that is not star-shaped
    from the centre has rays crossing the surface 3, 5... times: the **outermost** crossing is
    kept (the SH surface then bridges over the re-entrant part, filling the overhang), and the
    fraction of such rays is reported as ``1 - star_fraction`` and logged.
    """
    if not hasattr(mesh, "vertices") or not hasattr(mesh, "faces") or len(mesh.faces) == 0:
        raise InputError("fit_mesh needs a trimesh.Trimesh with faces; load it with trimesh.load")
    if int(degree) < 0:
        raise InputError(f"degree must be >= 0, got {degree}")
    degree = int(degree)
    grid_lmax = default_fit_grid(degree) if grid_lmax is None else int(grid_lmax)
    if grid_lmax < degree:
        raise InputError(f"grid_lmax ({grid_lmax}) must be >= degree ({degree})")
    if centre is None:
        if not mesh.is_watertight:
            _log.warning("mesh is not watertight: its centroid may be wrong; pass centre=")
        centre = mesh.center_mass
    centre = np.asarray(centre, dtype=float).reshape(3)
    theta = dh_colatitudes(grid_lmax)
    nphi = 2 * len(theta)
    hits = radial_hits(mesh.vertices, mesh.faces, theta, nphi, centre=centre)
    miss = np.isnan(hits.r_outer)
    if np.any(miss):
        raise InputError(f"{int(miss.sum())} of {miss.size} rays from the centre {centre.tolist()} "
                         "miss the surface: the centre is outside the mesh or the mesh has holes; "
                         "repair the mesh (trimesh.repair.fill_holes) or pass a centre inside it")
    if np.mean(hits.n_crossings % 2 == 0) > 0.5:   # a closed surface is crossed an odd number of times
        raise InputError(f"most rays from the centre {centre.tolist()} cross the surface an even "
                         "number of times: the centre is outside the solid (e.g. the centroid of "
                         "a ring or C-shape) or the mesh is not closed; pass a centre inside it")
    star = float(np.mean(hits.n_crossings == 1))
    if star < 1.0:
        _log.info("mesh not star-shaped from its centre: %.2f %% of rays cross it more than once "
                  "(outermost hit kept)", 100 * (1 - star))
    coeffs = fit_radius_grid(hits.r_outer, degree)
    return SHFit(coeffs=coeffs, centre=centre, star_fraction=star, degree=degree,
                 grid_lmax=grid_lmax, n_rays=int(miss.size))
