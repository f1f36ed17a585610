"""FIRE relaxation and the harmonic overlap-force kernel shared by the packing code.

:func:`fire` is the Fast Inertial Relaxation Engine (Bitzek et al., Phys. Rev. Lett. 97,
170201, 2006; unit masses, semi-implicit Euler) with its constants in :class:`FireParams`. The
caller supplies the forces (and with them its own neighbour lists and walls) and the stopping
rule as callbacks, so the template (periodic cube), the block ball models (signed-distance wall)
and the soil relaxation (cylinder walls among fixed block balls) run the same loop.

:func:`overlap_forces` is the harmonic pair force ``delta_ij n_ij`` (stiffness 1, energy
``1/2 sum delta_ij^2``) for given pairs, and :func:`net_force` sums it per ball.

Both keep two arithmetic variants side by side (selected by :data:`SOIL` and by ``rng`` /
``distance``): they are the same mathematics in a different floating-point order, kept so that
every caller reproduces its earlier results to the last bit.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Generic, Literal, TypeVar

import numpy as np

__all__ = ["FireParams", "PACKING", "SOIL", "FireResult", "fire", "PairForces",
           "overlap_forces", "net_force", "row_norms"]

Norm = Literal["einsum", "linalg"]
Info = TypeVar("Info")

_TINY_DIST = 1e-12  # centres closer than this count as coincident
_TINY_NORM = 1e-300  # guards the force norm in the velocity mixing


def row_norms(a: np.ndarray, how: Norm = "einsum") -> np.ndarray:
    """Euclidean norm of every row of ``a`` (M, 3).

    Parameters
    ----------
    a : ndarray (M, k)
        Vectors.
    how : {"einsum", "linalg"}
        ``np.sqrt(np.einsum(...))`` or ``np.linalg.norm(a, axis=1)``; the two sum the squares in
        a different order, so the last bit can differ.

    Returns
    -------
    ndarray (M,)
    """
    if how == "linalg":
        return np.linalg.norm(a, axis=1)
    return np.sqrt(np.einsum("ij,ij->i", a, a))


def _total_norm(a: np.ndarray, how: Norm) -> float:
    """Euclidean norm of a whole array; ``"einsum"`` avoids the threaded BLAS ``dot`` of
    ``np.linalg.norm`` (it stalls on a loaded machine)."""
    if how == "linalg":
        return float(np.linalg.norm(a))
    a2 = a.reshape(len(a), -1)
    return float(np.sqrt(np.einsum("ij,ij->", a2, a2)))


@dataclass(frozen=True)
class FireParams:
    """Constants of a FIRE run (Bitzek et al. 2006 names; lengths in the caller's unit).

    Attributes
    ----------
    dt0, dt_max : float
        Initial and largest time step.
    alpha0 : float
        Initial (and reset) velocity-mixing weight.
    f_inc, f_dec : float
        Time-step growth after ``n_min`` downhill steps, and shrink on an uphill step.
    f_alpha : float
        Shrink factor of ``alpha`` after ``n_min`` downhill steps.
    n_min : int
        Downhill steps (``F . v > 0``) needed before ``dt`` grows.
    max_step : float
        Cap of a step, in units of the ``length`` passed to :func:`fire`.
    per_ball_cap : bool
        False: all balls are scaled down together so that no coordinate moves by more than
        ``max_step``; True: each ball whose move exceeds ``max_step`` (Euclidean) is shortened.
    backtrack : float
        On an uphill step, move back by this fraction of ``dt v`` before the velocity reset
        (0: plain FIRE; 0.5: the correction of FIRE 2.0, Guenole et al. 2020).
    norm : {"einsum", "linalg"}
        How the norms of the force and velocity (and the per-ball step lengths) are summed.
    """

    dt0: float = 0.1
    dt_max: float = 0.5
    alpha0: float = 0.1
    f_inc: float = 1.1
    f_dec: float = 0.5
    f_alpha: float = 0.99
    n_min: int = 5
    max_step: float = 0.05
    per_ball_cap: bool = False
    backtrack: float = 0.0
    norm: Norm = "einsum"


PACKING = FireParams()
"""Template packing and block ball models: steps capped at 0.05 (of r_max, resp. r_min)."""

SOIL = FireParams(dt0=0.05, dt_max=0.3, max_step=0.1, per_ball_cap=True, backtrack=0.5,
                  norm="linalg")
"""Soil relaxation (lengths in units of the smallest radius): smaller steps, per-ball cap 0.1,
half a step back on an uphill step."""


@dataclass
class FireResult(Generic[Info]):
    """Outcome of :func:`fire`.

    Attributes
    ----------
    x : ndarray
        Final positions (after the last step).
    steps : int
        Steps taken.
    reason : str or None
        What ``stop`` returned, or None when ``max_steps`` ran out.
    info : object or None
        The second value of the last ``force`` call; when the steps ran out it belongs to the
        positions before the last step (None if ``force`` was never called).
    """

    x: np.ndarray
    steps: int
    reason: str | None
    info: Info | None


def _capped(step: np.ndarray, p: FireParams, length: float) -> np.ndarray:
    """Shorten ``step`` (in place) to at most ``p.max_step * length`` (see FireParams)."""
    if p.per_ball_cap:
        big = row_norms(step, p.norm) / length
        cap = big > p.max_step
        if np.any(cap):
            step[cap] *= (p.max_step / big[cap])[:, None]
    else:
        smax = np.abs(step).max() / length
        if smax > p.max_step:
            step *= p.max_step / smax
    return step


def fire(x: np.ndarray, force: Callable[[np.ndarray], tuple[np.ndarray, Info]],
         stop: Callable[[int, Info], str | None], *, max_steps: int,
         params: FireParams = PACKING, length: float = 1.0) -> FireResult[Info]:
    """Minimise an energy with FIRE, given its negative gradient.

    Each iteration calls ``force(x)``, then ``stop(steps, info)``, then (unless stopped) takes
    one FIRE step: ``P = F . v``; if ``P > 0`` the velocity turns toward the force
    (``v = (1 - alpha) v + alpha |v| F / |F|``) and after ``n_min`` such steps ``dt`` grows and
    ``alpha`` shrinks; otherwise ``v = 0``, ``dt`` shrinks and ``alpha`` resets. Then
    ``v += dt F`` and ``x += dt v`` (capped). No force is computed after the last step.

    Parameters
    ----------
    x : ndarray (N, 3)
        Start positions (copied; the copy is updated in place, so a callback that keeps
        positions must copy them).
    force : callable
        ``force(x) -> (F, info)``: forces (shape of ``x``) and anything ``stop`` needs. It owns
        its neighbour lists (rebuilt before or after the evaluation, as the caller needs).
    stop : callable
        ``stop(steps, info) -> reason or None``; ``steps`` is the number taken so far.
    max_steps : int
        Step limit.
    params : FireParams
        Constants (:data:`PACKING` or :data:`SOIL`).
    length : float
        Unit of ``params.max_step``.

    Returns
    -------
    FireResult
    """
    p = params
    x = np.array(x, dtype=float)
    v = np.zeros_like(x)
    dt, alpha, n_pos = p.dt0, p.alpha0, 0
    info: Info | None = None
    for k in range(max_steps):
        f, info = force(x)
        reason = stop(k, info)
        if reason is not None:
            return FireResult(x, k, reason, info)
        if float(np.sum(f * v)) > 0:
            fn, vn = _total_norm(f, p.norm), _total_norm(v, p.norm)
            v = (1 - alpha) * v + alpha * vn * f / max(fn, _TINY_NORM)
            n_pos += 1
            if n_pos > p.n_min:
                dt, alpha = min(p.f_inc * dt, p.dt_max), p.f_alpha * alpha
        else:
            if p.backtrack:
                x -= p.backtrack * dt * v
            v[:] = 0.0
            dt, alpha, n_pos = p.f_dec * dt, p.alpha0, 0
        v += dt * f
        x += _capped(dt * v, p, length)
    return FireResult(x, max_steps, None, info)


@dataclass(frozen=True)
class PairForces:
    """Overlapping pairs and their harmonic forces (from :func:`overlap_forces`).

    Attributes
    ----------
    i, j : ndarray of int (M,)
        The overlapping pairs.
    overlap : ndarray (M,)
        ``delta = r_i + r_j - d > 0``.
    ratio : ndarray (M,)
        ``delta / min(r_i, r_j)``.
    force : ndarray (M, 3)
        Force on ball ``i``, ``delta`` along the unit vector from ``j`` to ``i``; ball ``j``
        feels ``-force``.
    """

    i: np.ndarray
    j: np.ndarray
    overlap: np.ndarray
    ratio: np.ndarray
    force: np.ndarray


def _unit_or_random(dv: np.ndarray, d: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """``dv / d``; coincident centres get a random unit vector."""
    out = np.empty_like(dv)
    ok = d > _TINY_DIST
    out[ok] = dv[ok] / d[ok, None]
    if not np.all(ok):
        u = rng.normal(size=(int(np.count_nonzero(~ok)), 3))
        out[~ok] = u / np.linalg.norm(u, axis=1)[:, None]
    return out


def overlap_forces(i: np.ndarray, j: np.ndarray, x: np.ndarray, r: np.ndarray, *,
                   x_j: np.ndarray | None = None, r_j: np.ndarray | None = None,
                   box: float | None = None, distance: Norm = "einsum",
                   rng: np.random.Generator | None = None) -> PairForces:
    """Harmonic overlap forces (stiffness 1) of candidate pairs; the non-overlapping are dropped.

    Parameters
    ----------
    i, j : ndarray of int (P,)
        Candidate pairs: ball ``i`` of ``x`` and ball ``j`` of ``x_j``.
    x, r : ndarray (N, 3), (N,)
        Centres and radii of the ``i`` balls.
    x_j, r_j : ndarray, optional
        Centres and radii of the ``j`` balls (e.g. fixed block balls); default ``x``, ``r``.
    box : float, optional
        Edge of a periodic cube (minimum image).
    distance : {"einsum", "linalg"}
        How centre distances are summed (see :func:`row_norms`).
    rng : numpy.random.Generator, optional
        Without it the force is ``(delta / max(d, 1e-12)) dv`` (coincident centres feel none);
        with it ``(dv / d) delta`` and coincident centres are pushed along a random direction.
        The two orders differ in the last bit.

    Returns
    -------
    PairForces
    """
    x_j = x if x_j is None else x_j
    r_j = r if r_j is None else r_j
    dv = x[i] - x_j[j]
    if box is not None:
        dv -= box * np.round(dv / box)
    d = row_norms(dv, distance)
    delta = r[i] + r_j[j] - d
    hit = delta > 0
    i, j, dv, d, delta = i[hit], j[hit], dv[hit], d[hit], delta[hit]
    if rng is None:
        f = (delta / np.maximum(d, _TINY_DIST))[:, None] * dv
    else:
        f = _unit_or_random(dv, d, rng) * delta[:, None]
    return PairForces(i, j, delta, delta / np.minimum(r[i], r_j[j]), f)


def net_force(n: int, pf: PairForces, *, reaction: bool = True) -> np.ndarray:
    """Sum of the pair forces on each of ``n`` balls.

    Parameters
    ----------
    n : int
        Number of ``i`` balls.
    pf : PairForces
        Pair forces.
    reaction : bool
        Also apply ``-force`` to ball ``j`` (False when the ``j`` balls are others, e.g. fixed).

    Returns
    -------
    ndarray (n, 3)
    """
    out = np.empty((n, 3))
    for k in range(3):
        out[:, k] = np.bincount(pf.i, pf.force[:, k], n)
        if reaction:
            out[:, k] -= np.bincount(pf.j, pf.force[:, k], n)
    return out
