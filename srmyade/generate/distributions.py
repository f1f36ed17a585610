"""Amplitude-Gaussian densities of the fracture laws, with exact sampling.

The paper fits its fracture histograms (Eqs. 7, 10, 11, 19) with an
"amplitude Gaussian" frequency curve

    F(x) = y0 + A * N(x; mu, sigma^2),   lo <= x <= hi,
    N(x; mu, sigma^2) = exp(-(x - mu)^2 / (2 sigma^2)) / (sqrt(2 pi) * sigma).

Read as a probability density, F is normalised over [lo, hi]. Its cumulative
distribution function is analytic,

    C(x) = [y0 (x - lo) + A (Phi((x - mu)/sigma) - Phi((lo - mu)/sigma))] / Z,

and strictly increasing when F > 0 on [lo, hi], so sampling is exact by
inverting C (vectorised bisection refined by Newton steps to machine
precision); no histogram is involved.

Notes
-----
Errata (see ``docs/generate.md``): Eqs. 10-11 print ``sqrt(2 pi * sigma)``; with
that reading the theta curve is negative around its minimum
(26.8 - 1441.5 / sqrt(2 pi * 22.7) = -94), so we use ``sqrt(2 pi) * sigma`` as
in Eqs. 7 and 19, which keeps F > 0 on [0, 180] (minimum 1.47 at 70.2 deg).
Eq. 19 multiplies y0 and A by M/N (generated over scanned fractures); that
scales the frequency curve but leaves the normalised density unchanged, so the
same law is sampled.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.special import ndtr

__all__ = ["AmplitudeGaussianLaw", "amplitude_gaussian_law"]

_SQRT2PI = float(np.sqrt(2.0 * np.pi))


@dataclass(frozen=True)
class AmplitudeGaussianLaw:
    """Density proportional to ``y0 + A * N(mu, sigma^2)`` on ``[lo, hi]``.

    Build it with :func:`amplitude_gaussian_law` (which checks positivity).
    """

    y0: float
    A: float
    mu: float
    sigma: float
    lo: float
    hi: float

    # -- unnormalised pieces ------------------------------------------------
    def frequency(self, x: np.ndarray) -> np.ndarray:
        """The paper's curve F(x) (not normalised), zero outside [lo, hi]."""
        x = np.asarray(x, dtype=float)
        g = np.exp(-0.5 * ((x - self.mu) / self.sigma) ** 2) / (_SQRT2PI * self.sigma)
        out = self.y0 + self.A * g
        return np.where((x >= self.lo) & (x <= self.hi), out, 0.0)

    def _mass(self, x: np.ndarray) -> np.ndarray:
        x = np.clip(np.asarray(x, dtype=float), self.lo, self.hi)
        s = self.sigma
        return self.y0 * (x - self.lo) + self.A * (ndtr((x - self.mu) / s) - ndtr((self.lo - self.mu) / s))

    @property
    def normaliser(self) -> float:
        """Z = integral of F over [lo, hi]."""
        return float(self._mass(self.hi))

    # -- probability law ----------------------------------------------------
    def pdf(self, x: np.ndarray) -> np.ndarray:
        """Probability density F(x) / Z."""
        return self.frequency(x) / self.normaliser

    def cdf(self, x: np.ndarray) -> np.ndarray:
        """Cumulative distribution function (analytic)."""
        return self._mass(x) / self.normaliser

    def ppf(self, q: np.ndarray) -> np.ndarray:
        """Inverse CDF: bisection (bracketing, 40 halvings) then Newton steps to ~1e-13."""
        q = np.asarray(q, dtype=float)
        if np.any((q < 0) | (q > 1)):
            raise ValueError("ppf: probabilities must lie in [0, 1]")
        lo = np.full(q.shape, self.lo)
        hi = np.full(q.shape, self.hi)
        target = q * self.normaliser
        for _ in range(40):
            mid = 0.5 * (lo + hi)
            below = self._mass(mid) < target
            lo = np.where(below, mid, lo)
            hi = np.where(below, hi, mid)
        x = 0.5 * (lo + hi)
        for _ in range(3):  # F > 0 so Newton on the monotone mass is safe inside the bracket
            fx = self.frequency(x)
            step = (self._mass(x) - target) / np.where(fx > 0, fx, 1.0)
            x = np.clip(x - step, lo, hi)
        return x

    def sample(self, rng: np.random.Generator, size: int) -> np.ndarray:
        """Draw ``size`` values by inverse-CDF sampling with ``rng``."""
        return self.ppf(rng.random(int(size)))

    def mean(self) -> float:
        """Mean of the law (analytic)."""
        s, a, b = self.sigma, self.lo, self.hi
        za, zb = (a - self.mu) / s, (b - self.mu) / s
        phi = lambda z: np.exp(-0.5 * z * z) / _SQRT2PI  # noqa: E731
        gauss_first = self.mu * (ndtr(zb) - ndtr(za)) + s * (phi(za) - phi(zb))
        return float((self.y0 * 0.5 * (b * b - a * a) + self.A * gauss_first) / self.normaliser)

    def minimum(self) -> float:
        """Smallest value of F on [lo, hi] (where the sign of F is decided)."""
        if self.A >= 0:
            cands = np.array([self.lo, self.hi])
        else:
            cands = np.array([np.clip(self.mu, self.lo, self.hi)])
        return float(np.min(self.y0 + self.A * np.exp(-0.5 * ((cands - self.mu) / self.sigma) ** 2)
                            / (_SQRT2PI * self.sigma)))


def amplitude_gaussian_law(y0: float, A: float, mu: float, sigma: float, lo: float,
                           hi: float, *, name: str = "law") -> AmplitudeGaussianLaw:
    """Build an amplitude-Gaussian law after checking that it is a density.

    Parameters
    ----------
    y0, A : float
        Offset and amplitude of ``F = y0 + A * N(mu, sigma^2)``.
    mu, sigma : float
        Mean and standard deviation of the Gaussian (``sigma > 0``).
    lo, hi : float
        Support, ``lo < hi``.
    name : str
        Used in error messages (e.g. ``"fractures.theta"``).

    Returns
    -------
    AmplitudeGaussianLaw

    Raises
    ------
    ValueError
        If ``sigma <= 0``, ``lo >= hi`` or F is negative somewhere on [lo, hi].

    Notes
    -----
    Eqs. 7, 10, 11 and 19 of Zhang et al. (2021), read with ``sqrt(2 pi) * sigma``.

    Examples
    --------
    >>> law = amplitude_gaussian_law(26.8, -1441.5, 70.2, 22.7, 0.0, 180.0)
    >>> round(law.minimum(), 2)
    1.47
    """
    if not sigma > 0:
        raise ValueError(f"{name}: sigma = {sigma} must be > 0")
    if not lo < hi:
        raise ValueError(f"{name}: support [{lo}, {hi}] must have lo < hi")
    law = AmplitudeGaussianLaw(float(y0), float(A), float(mu), float(sigma), float(lo), float(hi))
    m = law.minimum()
    if m < 0:
        raise ValueError(
            f"{name}: y0 + A*N(mu, sigma^2) reaches {m:.3g} < 0 on [{lo}, {hi}], so it is not a "
            "density; check y0, A and sigma (the paper's Eqs. 10-11 need sqrt(2 pi)*sigma)")
    if not law.normaliser > 0:
        raise ValueError(f"{name}: the curve integrates to {law.normaliser:.3g}; needs a positive area")
    return law
