"""Root search of a strength parameter for a monotone, roughly proportional response.

The peak force of a bonded block grows with the bond strength, close to proportionally (the
contact stiffness stays fixed). The search steps on log(response) against log(strength):
first a proportional step, then secants, inside a bracket once one is found, clamped to the
allowed range. Each evaluation is expensive (a set of YADE tests), so it stops as soon as one
lands within the tolerance.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

from srmyade.errors import SrmyadeError

__all__ = ["SearchResult", "UnreachableTarget", "find_strength"]


class UnreachableTarget(SrmyadeError):
    """The target lies outside what the allowed strength range can reach."""


@dataclass
class SearchResult:
    """Outcome of :func:`find_strength`.

    Attributes
    ----------
    x, y : float
        The accepted strength and its response.
    converged : bool
        |y / target - 1| <= tolerance.
    history : list of (x, y)
        Every evaluation in order.
    """

    x: float
    y: float
    converged: bool
    history: list = field(default_factory=list)


FLAT_SLOPE = 0.05  # d log(y) / d log(x) below which the response counts as saturated


def _slope(a: tuple[float, float], b: tuple[float, float]) -> float:
    (x0, y0), (x1, y1) = a, b
    if abs(math.log(x1 / x0)) < 1e-12:
        return 1.0
    return math.log(y1 / y0) / math.log(x1 / x0)


def _log_step(a: tuple[float, float], b: tuple[float, float], target: float) -> float:
    """Secant of log(y) on log(x) through ``a`` and ``b``; proportional when flat or inverted."""
    s = _slope(a, b)
    if s <= FLAT_SLOPE:
        return b[0] * target / b[1]
    return math.exp(math.log(b[0]) + (math.log(target) - math.log(b[1])) / s)


def find_strength(evaluate: Callable[[float], float], target: float, x0: float, *,
                  bounds: tuple[float, float], tolerance: float = 0.05, max_evaluations: int = 8,
                  history: list | None = None) -> SearchResult:
    """Find x in ``bounds`` with ``evaluate(x)`` within ``tolerance`` of ``target``.

    Parameters
    ----------
    evaluate : callable
        Increasing response, > 0 (e.g. the mean UCS equivalent over ball-model seeds).
    target : float
        Wanted response (> 0).
    x0 : float
        First strength tried (clamped to ``bounds``).
    bounds : (float, float)
        Allowed strength range (both > 0).
    tolerance : float
        Relative tolerance on the response.
    max_evaluations : int
        Evaluation budget; the closest evaluation is returned (``converged=False``) when spent.
    history : list of (x, y), optional
        Evaluations already done (a resumed search); they count towards the budget.

    Raises
    ------
    UnreachableTarget
        The response at a bound is still on the wrong side of the target: the message gives
        the range of strengths tried and of responses reached.
    """
    lo, hi = float(bounds[0]), float(bounds[1])
    if not (0 < lo < hi) or target <= 0:
        raise ValueError(f"bounds {bounds} and target {target}: need 0 < lo < hi and target > 0")
    hist = list(history or [])
    cache = {x: y for x, y in hist}

    def ev(x: float) -> float:
        x = min(max(x, lo), hi)
        if x not in cache:
            y = float(evaluate(x))
            if not y > 0:
                raise ValueError(f"evaluate({x}) = {y}: the response must be > 0")
            cache[x] = y
            hist.append((x, y))
        return cache[x]

    def done(y: float) -> bool:
        return abs(y / target - 1.0) <= tolerance

    def closest() -> tuple[float, float]:
        return min(hist, key=lambda p: abs(math.log(p[1] / target)))

    def unreachable() -> UnreachableTarget:
        xs, ys = [p[0] for p in hist], [p[1] for p in hist]
        return UnreachableTarget(
            f"target {target:.4g} is out of reach: strengths {min(xs):.4g}..{max(xs):.4g} gave "
            f"{min(ys):.4g}..{max(ys):.4g} (allowed strength range {lo:.4g}..{hi:.4g}); widen "
            "the range or check the block, its resolution and the bond law")

    x = hist[-1][0] if hist else min(max(x0, lo), hi)
    y = ev(x)
    while len(hist) < max_evaluations and not done(closest()[1]):
        below = [p for p in hist if p[1] < target]
        above = [p for p in hist if p[1] > target]
        if below and above:  # bracketed: secant between the tightest pair
            a, b = max(below, key=lambda p: p[1]), min(above, key=lambda p: p[1])
            xn = _log_step(a, b, target)
            xn = min(max(xn, min(a[0], b[0])), max(a[0], b[0]))
        elif len(hist) >= 2:
            pts = sorted(hist, key=lambda p: abs(math.log(p[1] / target)))[:2]
            if _slope(pts[1], pts[0]) <= FLAT_SLOPE:  # saturated: try the bound on that side
                xn = hi if pts[0][1] < target else lo
            else:
                xn = _log_step(pts[1], pts[0], target)
        else:
            xn = x * target / y
        xn = min(max(xn, lo), hi)
        if xn in cache:  # pinned at a bound (or no progress)
            if (xn == hi and cache[xn] < target) or (xn == lo and cache[xn] > target):
                raise unreachable()
            break
        x, y = xn, ev(xn)
    if (max(p[1] for p in hist) < target and any(p[0] == hi for p in hist)) or \
            (min(p[1] for p in hist) > target and any(p[0] == lo for p in hist)):
        if not done(closest()[1]):
            raise unreachable()
    bx, by = closest()
    return SearchResult(bx, by, done(by), hist)
