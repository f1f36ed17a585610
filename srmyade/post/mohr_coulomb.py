"""Mohr-Coulomb strength envelope fitted to peak shear stresses (Section 5.3, Fig. 19)."""
from __future__ import annotations

import math

import numpy as np

from srmyade.errors import InputError

__all__ = ["fit_mohr_coulomb"]


def fit_mohr_coulomb(sigma_kpa, tau_kpa, *, confidence: float = 0.95) -> dict:
    """Least-squares Mohr-Coulomb line through (normal stress, peak shear stress) points.

    Parameters
    ----------
    sigma_kpa : array_like
        Normal stresses of the tests, kPa (at least two distinct values).
    tau_kpa : array_like
        Peak (or residual) shear stresses, kPa, same length.
    confidence : float, optional
        Level of the two-sided confidence intervals of c and φ (default 0.95).

    Returns
    -------
    dict
        ``cohesion_kpa``, ``friction_angle_deg``, ``tan_phi``, ``r2``, ``n_tests``,
        ``cohesion_se_kpa``, ``tan_phi_se``, ``cohesion_ci_low_kpa``, ``cohesion_ci_high_kpa``,
        ``friction_angle_ci_low_deg``, ``friction_angle_ci_high_deg``, ``confidence``. The
        standard errors and intervals are None with fewer than three points (no degrees of
        freedom left).

    Raises
    ------
    InputError
        On different lengths, non-finite values, or fewer than two distinct normal stresses.

    Notes
    -----
    τ = c + σ tan φ (ordinary least squares, σ exact). With n points, x̄ the mean stress,
    S_xx = Σ(σ − x̄)² and s² = Σ residual² / (n − 2), the standard errors are
    se(tan φ) = s / √S_xx and se(c) = s √(1/n + x̄²/S_xx); the intervals are
    estimate ± t_{(1+confidence)/2, n−2} · se, and φ's interval is atan of tan φ's
    (atan is monotone). r² = 1 − SS_res / SS_tot (1 when every τ is equal and fitted exactly).

    Examples
    --------
    >>> fit = fit_mohr_coulomb([100, 200, 300], [80, 130, 180])
    >>> round(fit["cohesion_kpa"], 6), round(fit["tan_phi"], 6)
    (30.0, 0.5)
    """
    x = np.asarray(sigma_kpa, dtype=float).ravel()
    y = np.asarray(tau_kpa, dtype=float).ravel()
    if x.shape != y.shape:
        raise InputError(f"Mohr-Coulomb fit: {x.size} normal stresses but {y.size} shear stresses; "
                         "give one shear stress per test")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise InputError("Mohr-Coulomb fit: stresses must be finite numbers (a run without a peak?)")
    if np.unique(x).size < 2:
        raise InputError(f"Mohr-Coulomb fit needs tests at 2 or more different normal stresses, got "
                         f"{np.unique(x).size} ({', '.join(f'{v:g}' for v in np.unique(x))} kPa); "
                         "run the variant at more normal stresses")
    if not 0.0 < confidence < 1.0:
        raise InputError(f"confidence = {confidence}: must be in (0, 1)")
    n = x.size
    xm, ym = x.mean(), y.mean()
    sxx = float(np.sum((x - xm) ** 2))
    slope = float(np.sum((x - xm) * (y - ym)) / sxx)
    icpt = float(ym - slope * xm)
    res = y - (icpt + slope * x)
    ss_res = float(np.sum(res ** 2))
    ss_tot = float(np.sum((y - ym) ** 2))
    r2 = 1.0 - ss_res / ss_tot if ss_tot > 0 else 1.0
    out = {
        "cohesion_kpa": icpt,
        "friction_angle_deg": math.degrees(math.atan(slope)),
        "tan_phi": slope,
        "r2": r2,
        "n_tests": int(n),
        "confidence": float(confidence),
        "cohesion_se_kpa": None,
        "tan_phi_se": None,
        "cohesion_ci_low_kpa": None,
        "cohesion_ci_high_kpa": None,
        "friction_angle_ci_low_deg": None,
        "friction_angle_ci_high_deg": None,
    }
    if n >= 3:
        from scipy.stats import t as student_t

        s2 = ss_res / (n - 2)
        se_b = math.sqrt(s2 / sxx)
        se_a = math.sqrt(s2 * (1.0 / n + xm ** 2 / sxx))
        q = float(student_t.ppf(0.5 + 0.5 * confidence, n - 2))
        out.update({
            "cohesion_se_kpa": se_a,
            "tan_phi_se": se_b,
            "cohesion_ci_low_kpa": icpt - q * se_a,
            "cohesion_ci_high_kpa": icpt + q * se_a,
            "friction_angle_ci_low_deg": math.degrees(math.atan(slope - q * se_b)),
            "friction_angle_ci_high_deg": math.degrees(math.atan(slope + q * se_b)),
        })
    return out
