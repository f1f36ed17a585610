"""Thickness of the localisation band from particle rotations of the mid-section (Fig. 18).

The YADE script writes, at chosen shear displacements, the balls of a thin slab around the
mid-section (the vertical x–z plane through the box axis that contains the shear direction x)
with their rotation about the y axis (``rot_y_rad``; positive = clockwise when the section is
drawn with x to the right and z up, the sense in which the moving upper ring rolls the
particles). The band is where particles rotate much more than the section's typical particle.
"""
from __future__ import annotations

import numpy as np

from srmyade.errors import InputError

__all__ = ["band_thickness"]

# a bin belongs to the band when more than this fraction of its balls exceed the threshold
_MAJORITY = 0.5


def _crossing(z0: float, s0: float, z1: float, s1: float, thr: float) -> float:
    """z where the linear interpolation of the profile between two bin centres meets thr."""
    if s1 == s0:
        return 0.5 * (z0 + z1)
    return z0 + (thr - s0) * (z1 - z0) / (s1 - s0)


def band_thickness(z_mm, rot_rad, *, radius_mm=None, shear_plane_z_mm: float | None = None,
                   bin_mm: float | None = None, median_factor: float = 3.0,
                   threshold_rad: float | None = None) -> dict:
    """Vertical thickness of the band of rotated particles around the shear plane.

    Parameters
    ----------
    z_mm : array_like
        Heights of the ball centres in the section, mm.
    rot_rad : array_like
        Rotation of each ball about the axis normal to the section, rad (sign ignored).
    radius_mm : array_like, optional
        Ball radii, mm; sets the default bin height (the median diameter).
    shear_plane_z_mm : float, optional
        Height of the ring split in the same frame as ``z_mm``. The band is the contiguous run of
        bins through (or nearest to, within a quarter of the section height) this height; when
        None, the run through the bin of largest rotation.
    bin_mm : float, optional
        Height of the z bins; default the median ball diameter (or 1/40 of the section height
        without radii).
    median_factor : float, optional
        Threshold = ``median_factor`` × median |rotation| of all balls of the section (default 3).
    threshold_rad : float, optional
        A fixed threshold in radians instead (overrides ``median_factor``).

    Returns
    -------
    dict
        ``thickness_mm`` (0 when no bin near the plane has a majority of rotated balls), ``z_low_mm``,
        ``z_high_mm``, ``centre_z_mm`` (None when no band), ``found``, ``threshold_rad``,
        ``bin_mm``, ``n_balls``, ``profile_z_mm``, ``profile_abs_rot_rad`` and
        ``profile_fraction_rotated`` (bin centres, mean |rotation| and fraction of rotated balls
        per bin).

    Raises
    ------
    InputError
        On mismatched or non-finite arrays, fewer than 3 balls or 3 bins, or bad options.

    Notes
    -----
    A ball is *rotated* when |θ_y| > threshold. The section is cut into horizontal bins of
    height ``bin_mm``; the profile is the fraction of rotated balls among those whose centre lies
    in each bin (empty bins take the linear interpolation of their neighbours). The band is the
    contiguous run of bins where most balls (> 50 %) are rotated; its edges are placed where the
    linearly interpolated fraction crosses 50 % between the last bin inside and the first bin
    outside (the section's edge when the run reaches it), so a band with sharp edges is measured
    to well below one bin, and a band thinner than about half a bin is not found. If the median
    |rotation| is 0 the threshold falls back to half the largest bin-mean |rotation|. The paper
    reports 9.8 mm at the peak (B) and 13.2 mm at the end (C) of the 500 kPa test (Section 5.2).
    """
    z = np.asarray(z_mm, dtype=float).ravel()
    a = np.abs(np.asarray(rot_rad, dtype=float).ravel())
    if z.shape != a.shape:
        raise InputError(f"band_thickness: {z.size} heights but {a.size} rotations")
    if z.size < 3:
        raise InputError(f"band_thickness: needs at least 3 balls in the section, got {z.size}; "
                         "widen the snapshot slab")
    if not (np.all(np.isfinite(z)) and np.all(np.isfinite(a))):
        raise InputError("band_thickness: non-finite heights or rotations in the snapshot")
    if median_factor <= 0:
        raise InputError(f"band_thickness: median_factor = {median_factor}: must be > 0")
    if threshold_rad is not None and threshold_rad <= 0:
        raise InputError(f"band_thickness: threshold_rad = {threshold_rad}: must be > 0")
    if bin_mm is None:
        if radius_mm is not None:
            r = np.asarray(radius_mm, dtype=float).ravel()
            if r.shape != z.shape or not np.all(np.isfinite(r)) or np.any(r <= 0):
                raise InputError("band_thickness: radius_mm must be one positive radius per ball")
            bin_mm = float(2.0 * np.median(r))
        else:
            bin_mm = float(np.ptp(z)) / 40.0
    if not bin_mm > 0:
        raise InputError(f"band_thickness: bin height {bin_mm} mm must be > 0")
    zmin, zmax = float(z.min()), float(z.max())
    nbins = max(1, int(np.ceil((zmax - zmin) / bin_mm)))
    if nbins < 3:
        raise InputError(f"band_thickness: the section ({zmax - zmin:.2f} mm high) holds fewer "
                         f"than 3 bins of {bin_mm:.2f} mm; give a smaller bin_mm")
    edges = zmin + bin_mm * np.arange(nbins + 1)
    idx = np.clip(((z - zmin) / bin_mm).astype(int), 0, nbins - 1)
    counts = np.bincount(idx, minlength=nbins)
    centres = 0.5 * (edges[:-1] + edges[1:])
    filled = counts > 0

    def per_bin(values: np.ndarray) -> np.ndarray:
        mean = np.bincount(idx, weights=values, minlength=nbins)[filled] / counts[filled]
        return np.interp(centres, centres[filled], mean)

    prof = per_bin(a)
    if threshold_rad is not None:
        thr = float(threshold_rad)
    else:
        thr = float(median_factor * np.median(a))
        if thr <= 0:
            thr = 0.5 * float(prof.max())
    frac = per_bin((a > thr).astype(float))
    out = {"thickness_mm": 0.0, "z_low_mm": None, "z_high_mm": None, "centre_z_mm": None,
           "found": False, "threshold_rad": thr, "bin_mm": float(bin_mm), "n_balls": int(z.size),
           "profile_z_mm": centres, "profile_abs_rot_rad": prof, "profile_fraction_rotated": frac}
    above = frac > _MAJORITY
    if not above.any():
        return out
    if shear_plane_z_mm is None:
        start = int(np.argmax(frac * prof))
    else:
        cand = np.flatnonzero(above)
        dist = np.abs(centres[cand] - float(shear_plane_z_mm))
        if dist.min() > 0.25 * (zmax - zmin) + 0.5 * bin_mm:
            return out
        start = int(cand[np.argmin(dist)])
    lo = hi = start
    while lo > 0 and above[lo - 1]:
        lo -= 1
    while hi < nbins - 1 and above[hi + 1]:
        hi += 1
    m = _MAJORITY
    z_low = edges[0] if lo == 0 else _crossing(centres[lo - 1], frac[lo - 1], centres[lo], frac[lo], m)
    z_high = edges[-1] if hi == nbins - 1 else _crossing(centres[hi], frac[hi], centres[hi + 1],
                                                          frac[hi + 1], m)
    out.update({"thickness_mm": float(z_high - z_low), "z_low_mm": float(z_low),
                "z_high_mm": float(z_high), "centre_z_mm": float(0.5 * (z_low + z_high)),
                "found": True})
    return out
