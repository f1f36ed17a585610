"""Per-run metrics of a direct shear curve: peak, residual, dilation, cracks, stages O-A-B-C.

Section 5.2 / Fig. 17 of the paper divide a test into the compaction stage O-A (up to the
maximum contraction A), the yield stage A-B (up to the peak B) and the failure stage B-C (to
the end C). Vertical displacement: contraction negative, dilation positive.
"""
from __future__ import annotations

import numpy as np

from srmyade.errors import InputError
from srmyade.yade_scripts.srm_contract import peak_of

__all__ = ["find_peak", "residual_stress", "detect_stages", "cracks_at", "run_metrics"]


def _curve(shear_disp_mm, values, name: str) -> tuple[np.ndarray, np.ndarray]:
    d = np.asarray(shear_disp_mm, dtype=float).ravel()
    v = np.asarray(values, dtype=float).ravel()
    if d.shape != v.shape:
        raise InputError(f"{name}: {d.size} displacements but {v.size} values")
    if d.size < 2:
        raise InputError(f"{name}: needs at least 2 records, got {d.size}")
    if not (np.all(np.isfinite(d)) and np.all(np.isfinite(v))):
        raise InputError(f"{name}: non-finite values in the curve; drop them first")
    return d, v


def find_peak(shear_disp_mm, shear_stress_kpa) -> dict:
    """Peak shear stress and the displacement where it occurs.

    Parameters
    ----------
    shear_disp_mm, shear_stress_kpa : array_like
        The τ–δ curve in record order.

    Returns
    -------
    dict
        ``index``, ``shear_disp_mm``, ``shear_stress_kpa`` of the first maximum, and
        ``at_end`` (True when the maximum lies in the last 5 % of the shear displacement,
        ``srm_contract.PEAK_AT_END_FRACTION``: the curve still rises at the end, so the "peak"
        is the end value, a lower bound of the strength; the YADE script writes the same flag
        as ``peak_at_end`` in summary.json).

    Raises
    ------
    InputError
        On fewer than two records, different lengths or non-finite values.
    """
    d, t = _curve(shear_disp_mm, shear_stress_kpa, "find_peak")
    return peak_of(d, t)


def residual_stress(shear_disp_mm, shear_stress_kpa, *, fraction: float = 0.10) -> float:
    """Residual shear stress: mean τ over the last ``fraction`` of the displacement range.

    Notes
    -----
    Records with δ ≥ δ_end − fraction·(δ_end − δ_start) are averaged (at least the last one).
    """
    d, t = _curve(shear_disp_mm, shear_stress_kpa, "residual_stress")
    if not 0.0 < fraction <= 1.0:
        raise InputError(f"residual fraction = {fraction}: must be in (0, 1]")
    lim = d[-1] - fraction * (d[-1] - d[0])
    sel = d >= lim
    sel[-1] = True
    return float(np.mean(t[sel]))


def _point(i: int, d, dv, t) -> dict:
    return {"index": int(i), "shear_disp_mm": float(d[i]), "vertical_disp_mm": float(dv[i]),
            "shear_stress_kpa": float(t[i])}


def detect_stages(shear_disp_mm, vertical_disp_mm, shear_stress_kpa) -> dict:
    """Find the points O, A, B, C of Fig. 17 on one test.

    Parameters
    ----------
    shear_disp_mm, vertical_disp_mm, shear_stress_kpa : array_like
        The records in order; vertical displacement contraction negative.

    Returns
    -------
    dict
        ``O``, ``A``, ``B``, ``C``: each a dict with ``index``, ``shear_disp_mm``,
        ``vertical_disp_mm``, ``shear_stress_kpa``; and ``notes`` (list of str) saying when the
        curve departs from the paper's pattern.

    Raises
    ------
    InputError
        On fewer than two records, different lengths or non-finite values.

    Notes
    -----
    O is the first record; B the peak of τ (first maximum); A the maximum contraction (minimum
    δv) among the records up to B, so that O ≤ A ≤ B; C the last record. A = O when the sample
    dilates from the start (the paper's low-stress tests); a note is added when the global
    minimum of δv lies after the peak (contraction continues into the failure stage) or when
    the peak is the last record (no softening yet, B = C).
    """
    d, t = _curve(shear_disp_mm, shear_stress_kpa, "detect_stages")
    _, dv = _curve(shear_disp_mm, vertical_disp_mm, "detect_stages")
    notes: list[str] = []
    ib = int(np.argmax(t))
    ia = int(np.argmin(dv[: ib + 1]))
    ig = int(np.argmin(dv))
    if ig > ib and dv[ig] < dv[ia]:
        notes.append(f"contraction continues after the peak (minimum δv at {d[ig]:.2f} mm)")
    if ia == 0:
        notes.append("no contraction before the peak: the sample dilates from the start (A = O)")
    if ib == d.size - 1:
        notes.append("peak at the last record: still hardening (B = C)")
    return {"O": _point(0, d, dv, t), "A": _point(ia, d, dv, t), "B": _point(ib, d, dv, t),
            "C": _point(d.size - 1, d, dv, t), "notes": notes}


def cracks_at(timeseries, index: int) -> tuple[int, int]:
    """(tensile, shear) cumulative crack counts at a record index of a time series."""
    return int(timeseries["cracks_tensile"].iloc[index]), int(timeseries["cracks_shear"].iloc[index])


def run_metrics(run, *, residual_fraction: float = 0.10) -> dict:
    """All per-run figures of one :class:`~srmyade.post.parse.RunData` as a flat dict.

    Returns
    -------
    dict
        ``run, variant, normal_stress_kpa, status, complete, peak_shear_stress_kpa,
        shear_disp_at_peak_mm, peak_at_end, residual_shear_stress_kpa, max_contraction_mm``
        (≥ 0, the largest settlement below the start), ``shear_disp_at_max_contraction_mm,
        final_vertical_disp_mm, max_vertical_disp_mm, dilation_after_contraction_mm``
        (δv_end − δv_min), ``cracks_tensile, cracks_shear, cracks_total`` (at the last record),
        ``tensile_fraction``, ``cracks_tensile_at_B, cracks_shear_at_B``, ``disp_A_mm, disp_B_mm,
        disp_C_mm``, ``final_shear_disp_mm``, ``mean_normal_stress_kpa``,
        ``normal_stress_dev_pct`` (largest departure from the target while shearing, %), ``notes``,
        ``stages`` (the :func:`detect_stages` dict).
    """
    ts = run.timeseries
    d = ts["shear_disp_mm"].to_numpy(float)
    dv = ts["vertical_disp_mm"].to_numpy(float)
    t = ts["shear_stress_kpa"].to_numpy(float)
    sn = ts["normal_stress_kpa"].to_numpy(float)
    stages = detect_stages(d, dv, t)
    peak = find_peak(d, t)
    ig = int(np.argmin(dv))
    ct, cs = cracks_at(ts, -1)
    ctb, csb = cracks_at(ts, stages["B"]["index"])
    shearing = sn[d > d[0]] if np.any(d > d[0]) else sn
    dev = float(np.max(np.abs(shearing - run.normal_stress_kpa)) / run.normal_stress_kpa * 100.0) \
        if run.normal_stress_kpa > 0 else 0.0
    notes = list(run.notes) + stages["notes"]
    return {
        "run": run.name,
        "variant": run.variant,
        "materials_profile": str(run.spec.get("materials_profile", "unknown")),
        "normal_stress_kpa": run.normal_stress_kpa,
        "status": run.status,
        "complete": bool(run.complete),
        "peak_shear_stress_kpa": peak["shear_stress_kpa"],
        "shear_disp_at_peak_mm": peak["shear_disp_mm"],
        "peak_at_end": peak["at_end"],
        "residual_shear_stress_kpa": residual_stress(d, t, fraction=residual_fraction),
        "max_contraction_mm": float(max(0.0, dv[0] - dv[ig])),
        "shear_disp_at_max_contraction_mm": float(d[ig]),
        "final_vertical_disp_mm": float(dv[-1]),
        "max_vertical_disp_mm": float(np.max(dv)),
        "dilation_after_contraction_mm": float(dv[-1] - dv[ig]),
        "cracks_tensile": ct,
        "cracks_shear": cs,
        "cracks_total": ct + cs,
        "tensile_fraction": float(ct / (ct + cs)) if ct + cs else 0.0,
        "cracks_tensile_at_B": ctb,
        "cracks_shear_at_B": csb,
        "disp_A_mm": stages["A"]["shear_disp_mm"],
        "disp_B_mm": stages["B"]["shear_disp_mm"],
        "disp_C_mm": stages["C"]["shear_disp_mm"],
        "final_shear_disp_mm": float(d[-1]),
        "mean_normal_stress_kpa": float(np.mean(shearing)),
        "normal_stress_dev_pct": dev,
        "notes": notes,
        "stages": stages,
    }
