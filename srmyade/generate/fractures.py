"""Stochastic cuboid fractures: counts, sizes, orientations and placement (Section 3.2).

Units: the size and orientation laws work in mm and degrees (as the paper
states them); placement works in whatever length unit the ``inside`` predicate
and the half-extents share (the generator uses the block's normalised SH frame).
"""
from __future__ import annotations

from collections.abc import Callable

import numpy as np

from srmyade.errors import SrmyadeError
from srmyade.generate.distributions import AmplitudeGaussianLaw, amplitude_gaussian_law

__all__ = [
    "fracture_count",
    "fracture_laws",
    "sample_fracture_sizes",
    "sample_orientations",
    "orientation_axes",
    "fracture_rotation",
    "cuboid_probe_points",
    "place_fractures",
    "PlacementError",
]


class PlacementError(SrmyadeError):
    """A fracture could not be placed inside its block within the allowed tries."""


def fracture_count(volumes_mm3: np.ndarray, freq: float) -> np.ndarray:
    """Number of fractures per block, Eq. 18: ``N_fi = INT(V_i * freq)``.

    Parameters
    ----------
    volumes_mm3 : array_like
        Block volumes in mm^3 (only blocks in the fracture size range should be passed).
    freq : float
        Fracture frequency per mm^3 (paper: 1e-4, i.e. 0.1 per cm^3).

    Returns
    -------
    ndarray of int
        Counts, rounded to the nearest integer (INT of Eq. 18 "approximates to the nearest
        integer"); halves round up.

    Raises
    ------
    ValueError
        Negative or non-finite volumes or frequency.

    Examples
    --------
    >>> fracture_count([14999.0, 15000.0, 4000.0], 1e-4).tolist()
    [1, 2, 0]
    """
    v = np.asarray(volumes_mm3, dtype=float)
    if not np.all(np.isfinite(v)) or np.any(v < 0):
        raise ValueError("fracture_count: volumes_mm3 must be finite and >= 0")
    if not (np.isfinite(freq) and freq >= 0):
        raise ValueError(f"fracture_count: freq = {freq} must be finite and >= 0")
    return np.floor(v * freq + 0.5).astype(np.int64)


def fracture_laws(fcfg) -> dict[str, AmplitudeGaussianLaw]:
    """The three amplitude-Gaussian laws (``lfa``, ``theta``, ``gamma``) of a FractureConfig."""
    out = {}
    for name in ("lfa", "theta", "gamma"):
        g = getattr(fcfg, name)
        out[name] = amplitude_gaussian_law(g.y0, g.A, g.mu, g.sigma, g.lo, g.hi,
                                           name=f"fractures.{name}")
    return out


def _band_interval(band, x: np.ndarray, cap: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    low = np.maximum(band.lo, band.a_low * x + band.b_low)
    high = np.minimum(np.minimum(band.hi, band.a_high * x + band.b_high), cap)
    return low, high


def sample_fracture_sizes(n: int, fcfg, rng: np.random.Generator, *,
                          max_rounds: int = 100) -> tuple[np.ndarray, dict]:
    """Draw fracture dimensions ``(l_fa, l_fb, l_fc)`` in mm (Eqs. 7-9).

    Parameters
    ----------
    n : int
        Number of fractures.
    fcfg : FractureConfig
        ``lfa`` (amplitude Gaussian, Eq. 7), ``lfb`` and ``lfc`` (linear bands, Eqs. 8-9).
    rng : numpy.random.Generator
    max_rounds : int
        Redraw rounds for triples whose admissible l_fb or l_fc interval is empty.

    Returns
    -------
    sizes : ndarray (n, 3)
        Columns l_fa >= l_fb >= l_fc in mm.
    stats : dict
        ``redrawn``: triples redrawn because an interval was empty (0 with the paper's laws).

    Raises
    ------
    SrmyadeError
        If the bands leave no admissible l_fb/l_fc for the l_fa values drawn.

    Notes
    -----
    l_fa follows Eq. 7 exactly (inverse CDF). The paper draws l_fb uniformly on
    [1.5, 12] and redraws until it lies in the Eq. 8 band of its l_fa; the accepted
    value is then uniform on the intersection of [1.5, 12], the band and the
    ordering l_fb <= l_fa, which is what we sample directly (same law, no loop).
    l_fc likewise: uniform on [0.7, 8] cut by Eq. 9 with the corrected bounds
    ``0.19 l_fa - 0.44 <= l_fc <= 0.56 l_fa + 0.74`` and ``l_fc <= l_fb``.
    """
    if n < 0:
        raise ValueError(f"sample_fracture_sizes: n = {n} must be >= 0")
    law = amplitude_gaussian_law(fcfg.lfa.y0, fcfg.lfa.A, fcfg.lfa.mu, fcfg.lfa.sigma,
                                 fcfg.lfa.lo, fcfg.lfa.hi, name="fractures.lfa")
    out = np.empty((n, 3))
    todo = np.arange(n)
    redrawn = 0
    for _ in range(max_rounds):
        if todo.size == 0:
            break
        a = law.sample(rng, todo.size)
        b_lo, b_hi = _band_interval(fcfg.lfb, a, a)
        b = b_lo + (b_hi - b_lo) * rng.random(todo.size)
        c_lo, c_hi = _band_interval(fcfg.lfc, a, b)
        c = c_lo + (c_hi - c_lo) * rng.random(todo.size)
        ok = (b_hi >= b_lo) & (c_hi >= c_lo)
        out[todo[ok]] = np.column_stack([a[ok], b[ok], c[ok]])
        redrawn += int((~ok).sum())
        todo = todo[~ok]
    if todo.size:
        raise SrmyadeError(
            f"fracture sizes: the l_fb/l_fc bands (fractures.lfb, fractures.lfc) admit no value for "
            f"{todo.size} of {n} draws of l_fa after {max_rounds} rounds; widen the bands or narrow "
            "fractures.lfa.lo/hi")
    return out, {"redrawn": redrawn}


def sample_orientations(n: int, fcfg, rng: np.random.Generator) -> np.ndarray:
    """Draw relative orientations ``(theta_deg, gamma_deg)`` from Eqs. 10-11 (19).

    Parameters
    ----------
    n : int
    fcfg : FractureConfig
    rng : numpy.random.Generator

    Returns
    -------
    ndarray (n, 2)
        theta (angle between the block long axis z and the fracture long axis) and gamma
        (angle between the xy projection of the fracture long axis and the block
        intermediate axis y), degrees in [0, 180]; theta and gamma are independent.
    """
    laws = fracture_laws(fcfg)
    return np.column_stack([laws["theta"].sample(rng, n), laws["gamma"].sample(rng, n)])


def orientation_axes(theta_deg: np.ndarray, gamma_deg: np.ndarray) -> np.ndarray:
    """Unit long axis of fractures in the block frame (x short, y intermediate, z long).

    ``z_c = (sin(theta) sin(gamma), sin(theta) cos(gamma), cos(theta))``: the representative of
    the line with a non-negative x component, as :func:`srmyade.morphology.fracture_orientation`
    measures it, so every (theta, gamma) in [0, 180]^2 is exactly one fracture direction and
    measuring a generated fracture gives back its drawn angles.
    """
    t = np.radians(np.asarray(theta_deg, dtype=float))
    g = np.radians(np.asarray(gamma_deg, dtype=float))
    return np.stack([np.sin(t) * np.sin(g), np.sin(t) * np.cos(g), np.cos(t)], axis=-1)


def fracture_rotation(long_axes: np.ndarray, spin_rad: np.ndarray) -> np.ndarray:
    """Rotation matrices whose columns are the fracture long, intermediate, short axes.

    Parameters
    ----------
    long_axes : ndarray (n, 3)
        Unit long axes (block frame).
    spin_rad : ndarray (n,)
        Angle of the intermediate axis about the long axis (the paper leaves it free).

    Returns
    -------
    ndarray (n, 3, 3)
        Proper rotations (det = +1), column 0 = long axis.
    """
    u = np.asarray(long_axes, dtype=float)
    u = u / np.linalg.norm(u, axis=1, keepdims=True)
    ref = np.where(np.abs(u[:, [0]]) < 0.9, np.array([[1.0, 0, 0]]), np.array([[0, 1.0, 0]]))
    e1 = np.cross(u, ref)
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    e2 = np.cross(u, e1)
    c, s = np.cos(spin_rad)[:, None], np.sin(spin_rad)[:, None]
    inter = c * e1 + s * e2
    short = np.cross(u, inter)
    return np.stack([u, inter, short], axis=2)


def cuboid_probe_points(centres: np.ndarray, half_extents: np.ndarray,
                        rotations: np.ndarray) -> np.ndarray:
    """The 26 boundary points of a 3x3x3 lattice on each cuboid (corners, edge and face centres).

    Returns an array (n, 26, 3): ``centre + R @ (i*hx, j*hy, k*hz)`` for i, j, k in {-1, 0, 1}
    except (0, 0, 0).
    """
    grid = np.array([(i, j, k) for i in (-1, 0, 1) for j in (-1, 0, 1) for k in (-1, 0, 1)
                     if (i, j, k) != (0, 0, 0)], dtype=float)
    local = grid[None, :, :] * np.asarray(half_extents)[:, None, :]
    return np.asarray(centres)[:, None, :] + np.einsum("nij,npj->npi", rotations, local)


def place_fractures(half_extents: np.ndarray, rotations: np.ndarray,
                    inside: Callable[[np.ndarray], np.ndarray], bbox: tuple[np.ndarray, np.ndarray],
                    rng: np.random.Generator, *, max_tries: int = 200,
                    batch: int = 16) -> tuple[np.ndarray, np.ndarray]:
    """Place cuboids uniformly inside a block, redrawing those that cut its surface.

    Parameters
    ----------
    half_extents : ndarray (n, 3)
        Half sizes along the fracture long, intermediate, short axes (same unit as ``bbox``).
    rotations : ndarray (n, 3, 3)
        Columns = fracture axes in the block frame.
    inside : callable
        ``inside(points (m, 3)) -> bool (m,)``: True for points inside the block
        (e.g. ``lambda p: srmyade.sh.contains(coeffs, p)``).
    bbox : (ndarray (3,), ndarray (3,))
        Lower and upper corners of a box enclosing the block.
    rng : numpy.random.Generator
    max_tries : int
        Centre draws per fracture before giving up.
    batch : int
        Centres tried per call of ``inside`` (vectorisation only; the result does not depend
        on it beyond the random stream).

    Returns
    -------
    centres : ndarray (n, 3)
    tries : ndarray (n,) int
        Centre draws used by each fracture.

    Raises
    ------
    PlacementError
        If a fracture cannot be placed in ``max_tries`` draws.

    Notes
    -----
    Section 3.3 (a): fractures are randomly placed in the block and regenerated when they
    intersect the block surface. The centre is uniform in the block volume (rejection in the
    bounding box), and the cuboid is kept when its 8 corners, 12 edge midpoints and 6 face
    centres are all inside (for the star-shaped SH blocks, a sampled check; corners alone
    would miss a bulge of the surface through a face).
    """
    half_extents = np.asarray(half_extents, dtype=float)
    rotations = np.asarray(rotations, dtype=float)
    lo, hi = (np.asarray(b, dtype=float) for b in bbox)
    n = half_extents.shape[0]
    centres = np.empty((n, 3))
    tries = np.zeros(n, dtype=np.int64)
    for i in range(n):
        placed = False
        while tries[i] < max_tries:
            m = min(batch, max_tries - int(tries[i]))
            cand = lo + (hi - lo) * rng.random((m, 3))
            probes = cuboid_probe_points(cand, np.repeat(half_extents[i:i + 1], m, 0),
                                         np.repeat(rotations[i:i + 1], m, 0))
            pts = np.concatenate([cand[:, None, :], probes], axis=1).reshape(-1, 3)
            ok = np.asarray(inside(pts), dtype=bool).reshape(m, 27).all(axis=1)
            if ok.any():
                j = int(np.argmax(ok))
                centres[i] = cand[j]
                tries[i] += j + 1
                placed = True
                break
            tries[i] += m
        if not placed:
            raise PlacementError(
                f"fracture {i} (half extents {np.round(half_extents[i], 4).tolist()}) found no "
                f"position inside its block in {max_tries} tries; the block is too small for it "
                "(raise fractures.max_placement_tries or narrow fractures.block_size_range_mm)")
    return centres, tries
