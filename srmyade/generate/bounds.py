"""Acceptance bounds of generated blocks: Eq. 1 (la, lc vs D), Eq. 3 (Sp band), Eq. 6 (R band)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from srmyade.errors import InputError

__all__ = ["BlockBounds", "bounds_from_config", "fit_bounds_from_library", "REJECT_REASONS"]

REJECT_REASONS = ("la", "lc", "sphericity", "roundness")


@dataclass(frozen=True)
class BlockBounds:
    """The rules a block of size D (mm) must obey to be kept (Section 3.1.4).

    ``la_over_D``/``lc_over_D`` are ``(low, high)`` ratios (Eq. 1); ``sp``/``r`` are
    ``(slope_low, icpt_low, slope_high, icpt_high)`` of linear bands in D (Eqs. 3, 6).
    """

    la_over_D: tuple[float, float]
    lc_over_D: tuple[float, float]
    sp: tuple[float, float, float, float]
    r: tuple[float, float, float, float]
    use_sphericity: bool = True
    use_roundness: bool = True

    @staticmethod
    def _band(b, D):
        return b[0] * D + b[1], b[2] * D + b[3]

    def sp_band(self, D: float) -> tuple[float, float]:
        """Eq. 3 limits of the sphericity at size D (mm)."""
        return self._band(self.sp, D)

    def r_band(self, D: float) -> tuple[float, float]:
        """Eq. 6 limits of the roundness at size D (mm)."""
        return self._band(self.r, D)

    def shape_reason(self, D: float, la: float, lc: float, sp: float | None, *,
                     margin: float = 0.0) -> str | None:
        """First violated rule among Eq. 1 and Eq. 3 (``None`` if all hold).

        ``margin`` widens every interval by that relative amount (used by the cheap
        pre-check, which must not reject what the exact check would keep).
        """
        lo, hi = self.la_over_D
        if not lo * (1 - margin) <= la / D <= hi * (1 + margin):
            return "la"
        lo, hi = self.lc_over_D
        if not lo * (1 - margin) <= lc / D <= hi * (1 + margin):
            return "lc"
        if self.use_sphericity and sp is not None:
            lo, hi = self.sp_band(D)
            if not lo * (1 - margin) <= sp <= hi * (1 + margin):
                return "sphericity"
        return None

    def roundness_ok(self, D: float, R: float) -> bool:
        """Eq. 6 at size D."""
        lo, hi = self.r_band(D)
        return bool(lo <= R <= hi)

    def check_class(self, d_min: float, d_max: float, where: str) -> None:
        """Raise if a band is empty over the whole size class (no block could pass)."""
        for name, use, band in (("sphericity (Eq. 3)", self.use_sphericity, self.sp_band),
                                ("roundness (Eq. 6)", self.use_roundness, self.r_band)):
            if not use:
                continue
            ok = [max(lo, 0.0) <= min(hi, 1.0) for lo, hi in (band(d_min), band(d_max))]
            if not any(ok):
                lo, hi = band(d_min)
                raise InputError(
                    f"{where}: the {name} band is empty for D in [{d_min}, {d_max}] mm "
                    f"(at D = {d_min} mm: {lo:.3f} .. {hi:.3f}); no block can pass. Change the "
                    "class limits or the bounds (bounds.*, or bounds.fit_from_library: true)")
        for name, (lo, hi) in (("la_over_D", self.la_over_D), ("lc_over_D", self.lc_over_D)):
            if lo > hi:
                raise InputError(f"bounds.{name} = [{lo}, {hi}]: low exceeds high")

    def as_dict(self) -> dict:
        """Plain-data form for the generation summary."""
        return {"la_over_D": list(self.la_over_D), "lc_over_D": list(self.lc_over_D),
                "sphericity_band": list(self.sp), "roundness_band": list(self.r),
                "use_sphericity": self.use_sphericity, "use_roundness": self.use_roundness}


def bounds_from_config(bcfg) -> BlockBounds:
    """BlockBounds from a :class:`srmyade.config.BoundsConfig` (paper values by default)."""
    s, r = bcfg.sphericity, bcfg.roundness
    return BlockBounds(tuple(bcfg.la_over_D), tuple(bcfg.lc_over_D),
                       (s.slope_low, s.icpt_low, s.slope_high, s.icpt_high),
                       (r.slope_low, r.icpt_low, r.slope_high, r.icpt_high),
                       bool(bcfg.use_sphericity), bool(bcfg.use_roundness))


def _envelope(D: np.ndarray, y: np.ndarray) -> tuple[float, float, float, float]:
    ok = np.isfinite(D) & np.isfinite(y)
    D, y = D[ok], y[ok]
    if D.size == 0:
        raise InputError("fit_bounds_from_library: the library has no finite descriptor values")
    if D.size >= 2 and np.ptp(D) > 0:
        slope, icpt = np.polyfit(D, y, 1)
    else:
        slope, icpt = 0.0, float(np.mean(y))
    res = y - (slope * D + icpt)
    return float(slope), float(icpt + res.min()), float(slope), float(icpt + res.max())


def fit_bounds_from_library(descriptors, bcfg) -> BlockBounds:
    """Bounds fitted to a library's own descriptors instead of the paper's.

    Parameters
    ----------
    descriptors : pandas.DataFrame
        ``blocks.csv`` columns of the library entries (``D_mm, la_mm, lc_mm, sphericity,
        roundness``).
    bcfg : BoundsConfig
        For the ``use_*`` switches.

    Returns
    -------
    BlockBounds

    Notes
    -----
    Eq. 1 ratios become ``[min, max]`` of ``la/D`` and ``lc/D`` over the library; each of
    Eqs. 3 and 6 becomes the least-squares line of the descriptor against D shifted down and
    up to envelope every entry (the paper's bands are such envelopes drawn by eye, Fig. 4).
    """
    D = np.asarray(descriptors["D_mm"], dtype=float)
    la = np.asarray(descriptors["la_mm"], dtype=float) / D
    lc = np.asarray(descriptors["lc_mm"], dtype=float) / D
    sp = _envelope(D, np.asarray(descriptors["sphericity"], dtype=float))
    use_r = bool(bcfg.use_roundness)
    if use_r and "roundness" in descriptors and np.isfinite(
            np.asarray(descriptors["roundness"], dtype=float)).any():
        r = _envelope(D, np.asarray(descriptors["roundness"], dtype=float))
    else:
        rb = bcfg.roundness
        r = (rb.slope_low, rb.icpt_low, rb.slope_high, rb.icpt_high)
    return BlockBounds((float(np.nanmin(la)), float(np.nanmax(la))),
                       (float(np.nanmin(lc)), float(np.nanmax(lc))), sp, r,
                       bool(bcfg.use_sphericity), use_r)
