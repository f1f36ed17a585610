"""A dense random template packing of polydisperse spheres in a periodic cube.

The template is made once per radius ratio (and cached in memory and on disk), then reused by
every block and by the soil: scaled to the wanted ``r_max``, tiled (it is periodic), randomly
rotated and shifted, and cut by a shape. Units of the template: ``r_max = 1``.

Method (a Lubachevsky-Stillinger-like growth with energy minimisation): radii are drawn
uniformly in ``[rho, 1]``; centres are placed at random in a periodic cube at solid fraction
0.60; then the radii grow in steps of solid fraction and after each step the harmonic overlap
energy ``E = 1/2 sum delta_ij^2`` is minimised with FIRE (Bitzek et al. 2006, Verlet list from
a periodic ``cKDTree``). A step is accepted when every overlap is below ``max_overlap`` of the
smaller radius; otherwise the step is halved. The densest accepted state is the template.
"""
from __future__ import annotations

import functools
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from srmyade.pack.fire import PACKING, fire, net_force, overlap_forces
from srmyade.progress import get_logger

__all__ = ["Template", "template_packing", "pair_overlaps"]

_log = get_logger("pack.template")
_CACHE_VERSION = 2


@dataclass(frozen=True)
class Template:
    """A periodic packing in units of ``r_max = 1``.

    Attributes
    ----------
    pos : ndarray (N, 3)
        Centres in ``[0, box)^3``.
    radius : ndarray (N,)
        Radii in ``[rho, 1]`` (after the final uniform shrink, slightly below).
    box : float
        Edge of the periodic cube.
    solid_fraction : float
        Sum of ball volumes / box volume.
    max_overlap : float
        Largest overlap / smaller radius over all pairs.
    """

    pos: np.ndarray
    radius: np.ndarray
    box: float
    solid_fraction: float
    max_overlap: float


def pair_overlaps(tree: cKDTree, pos: np.ndarray, radius: np.ndarray, *, box: float | None = None):
    """Pairs of touching or overlapping balls with their overlap and unit normal.

    Parameters
    ----------
    tree : cKDTree
        Tree on ``pos`` (periodic with ``boxsize=box`` if ``box`` is given).
    pos, radius : ndarray
        Centres (N, 3) and radii (N,).
    box : float, optional
        Periodic cube edge (minimum-image convention).

    Returns
    -------
    i, j : ndarray of int
        Pair indices (i < j).
    delta : ndarray
        Overlap ``r_i + r_j - d`` (> 0 only).
    n : ndarray (M, 3)
        Unit vector from i to j.
    """
    pairs = tree.query_pairs(2.0 * float(radius.max()), output_type="ndarray")
    if len(pairs) == 0:
        e = np.zeros(0, int)
        return e, e, np.zeros(0), np.zeros((0, 3))
    i, j = pairs[:, 0], pairs[:, 1]
    dv = pos[j] - pos[i]
    if box is not None:
        dv -= box * np.round(dv / box)
    d = np.linalg.norm(dv, axis=1)
    delta = radius[i] + radius[j] - d
    keep = delta > 0
    i, j, dv, d, delta = i[keep], j[keep], dv[keep], d[keep], delta[keep]
    n = dv / np.maximum(d, 1e-12)[:, None]
    return i, j, delta, n


class _Neighbours:
    """Verlet list of candidate pairs (cutoff 2 r_max + skin), rebuilt when balls moved far."""

    def __init__(self, box: float, rmax: float, skin: float = 0.3):
        self.box, self.cut, self.skin = box, 2.0 * rmax + skin, skin
        self.ref = None
        self.pairs = None

    def get(self, pos: np.ndarray) -> np.ndarray:
        if self.ref is not None:
            dv = pos - self.ref
            dv -= self.box * np.round(dv / self.box)
            if np.max(np.einsum("ij,ij->i", dv, dv)) < (0.5 * self.skin) ** 2:
                return self.pairs
        tree = cKDTree(pos % self.box, boxsize=self.box)
        self.pairs = tree.query_pairs(self.cut, output_type="ndarray")
        self.ref = pos.copy()
        return self.pairs


def _fire(pos, radius, box, *, n_steps, tol):
    """FIRE minimisation (:func:`srmyade.pack.fire.fire`, :data:`PACKING` constants, unit masses)
    of the harmonic overlap energy in the periodic cube until every overlap is at most ``tol``
    of the smaller radius; returns (pos, worst overlap ratio)."""
    nb = _Neighbours(box, float(radius.max()))

    def forces(x):
        pairs = nb.get(x)
        pf = overlap_forces(pairs[:, 0], pairs[:, 1], x, radius, box=box)
        return net_force(len(x), pf), float(pf.ratio.max(initial=0.0))

    run = fire(pos, forces, lambda _, worst: "converged" if worst <= tol else None,
               max_steps=n_steps, params=PACKING)
    if run.reason is None:  # the worst overlap of the final positions
        return run.x, forces(run.x)[1]
    return run.x, run.info


def _compress(pos, radius0, box, *, phi0, tol, n_steps, dphi=0.01, dphi_min=5e-4):
    """Grow radii in steps of solid fraction (bisecting the step) while FIRE can keep
    every overlap below ``tol``; return the densest accepted state."""
    v0 = 4.0 / 3.0 * np.pi * np.sum(radius0 ** 3) / box ** 3

    def scaled(phi):
        return radius0 * (phi / v0) ** (1.0 / 3.0)

    phi = phi0
    pos, worst = _fire(pos, scaled(phi), box, n_steps=4 * n_steps, tol=tol)
    best = (pos, phi, worst)
    while dphi >= dphi_min:
        trial, w = _fire(best[0], scaled(phi + dphi), box, n_steps=n_steps, tol=tol)
        if w <= tol:
            phi += dphi
            best = (trial, phi, w)
        else:
            dphi *= 0.5
    pos, phi, worst = best
    return pos % box, scaled(phi), worst


def _cache_file(rho: float, n: int, seed: int, target: float) -> Path:
    root = Path(os.environ.get("SRMYADE_CACHE", Path.home() / ".cache" / "srmyade"))
    return root / f"template_v{_CACHE_VERSION}_rho{rho:.4f}_n{n}_s{seed}_phi{target:.4f}.npz"


@functools.lru_cache(maxsize=8)
def template_packing(rho: float, *, n: int = 3000, seed: int = 12345, start: float = 0.60,
                     max_overlap: float = 0.005, n_steps: int = 300) -> Template:
    """The dense periodic template packing for radius ratio ``rho = r_min / r_max``.

    Parameters
    ----------
    rho : float
        ``r_min / r_max`` in (0, 1].
    n : int
        Number of balls in the periodic cube.
    seed : int
        Seed of the (fixed, reproducible) template.
    start : float
        Solid fraction of the random start; radii then grow (in solid-fraction steps bisected
        down to 5e-4) while FIRE keeps every overlap below ``max_overlap``.
    max_overlap : float
        Largest overlap left, as a fraction of the smaller radius of a pair.
    n_steps : int
        FIRE step limit per growth step.

    Returns
    -------
    Template

    Notes
    -----
    The solid fraction reached is about 0.65 for ``rho = 0.6`` (random close packing of this
    polydispersity); it is the interior solid fraction of every block ball model. The result
    is cached in ``$SRMYADE_CACHE`` (default ``~/.cache/srmyade``) because it takes seconds.
    """
    if not 0 < rho <= 1:
        raise ValueError(f"rho = {rho}: r_min/r_max must be in (0, 1]")
    if n < 50:
        raise ValueError(f"n = {n}: a template needs at least 50 balls")
    path = _cache_file(rho, n, seed, start)
    if path.is_file():
        try:
            z = np.load(path)
            return Template(z["pos"], z["radius"], float(z["box"]), float(z["solid_fraction"]),
                            float(z["max_overlap"]))
        except (OSError, KeyError, ValueError):
            pass
    rng = np.random.default_rng(seed)
    radius = rng.uniform(rho, 1.0, n)
    box = (4.0 / 3.0 * np.pi * np.sum(radius ** 3) / start) ** (1.0 / 3.0)
    pos = rng.uniform(0.0, box, (n, 3))
    _log.info("making the template packing (rho %.3f, %d balls)", rho, n)
    pos, radius, worst = _compress(pos, radius, box, phi0=start, tol=max_overlap, n_steps=n_steps)
    phi = 4.0 / 3.0 * np.pi * np.sum(radius ** 3) / box ** 3
    tpl = Template(pos, radius, float(box), float(phi), float(worst))
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(".tmp.npz")
        np.savez(tmp, pos=pos, radius=radius, box=box, solid_fraction=phi, max_overlap=worst)
        os.replace(tmp, path)
    except OSError:
        pass
    return tpl
