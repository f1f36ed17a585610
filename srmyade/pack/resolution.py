"""Block resolution policy by size class (``block_balls.resolution_by_size``, issue 18).

Each block is filled with balls of ``r_max = rmax_over_D(D) * D``: the policy's classes are
listed by increasing upper bound ``d_max_mm``; a block of size D takes the first class with
``D <= d_max_mm``, blocks above the last bound take ``block_balls.rmax_over_D``. No classes
(null or ``[]``, the default) is the uniform resolution of the paper (D/20).

The record of the policy written to ``sample.json`` and every ``spec.json``
(:func:`policy_record`) lists the classes with their resolution and the ball and bond counts
of the placed blocks, and warns about classes whose resolution differs from the block
calibration's (:func:`calibration_warnings`): a calibrated bond strength holds at its own
resolution only.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import yaml

__all__ = ["class_bounds_mm", "block_class_index", "block_rmax_over_D", "policy_record", "calibrated_rmax_over_D",
           "calibration_warnings"]


def class_bounds_mm(bb_cfg) -> list[tuple[float, float, float]]:
    """The policy as ``(D_min_mm, D_max_mm, rmax_over_D)`` rows covering ``[0, inf)``.

    Parameters
    ----------
    bb_cfg : BlockBallsConfig

    Returns
    -------
    list of tuple
        One row per class of ``bb_cfg.resolution_by_size`` and a last row ``(last bound, inf,
        bb_cfg.rmax_over_D)``; a uniform policy is the single row ``(0, inf, rmax_over_D)``.
    """
    rows, lo = [], 0.0
    for c in bb_cfg.resolution_by_size or []:
        rows.append((lo, float(c.d_max_mm), float(c.rmax_over_D)))
        lo = float(c.d_max_mm)
    rows.append((lo, math.inf, float(bb_cfg.rmax_over_D)))
    return rows


def block_class_index(D_mm, bb_cfg) -> np.ndarray:
    """Index of each block's row in :func:`class_bounds_mm` (a block of exactly ``d_max_mm`` is
    in that class).

    Parameters
    ----------
    D_mm : array_like (K,)
        Block sizes D (mm).
    bb_cfg : BlockBallsConfig

    Returns
    -------
    ndarray of int (K,)
    """
    upper = np.array([float(c.d_max_mm) for c in bb_cfg.resolution_by_size or []], float)
    return np.searchsorted(upper, np.asarray(D_mm, float), side="left")


def block_rmax_over_D(D_mm, bb_cfg) -> np.ndarray:
    """``r_max / D`` of each block (sizes ``D_mm``, mm) under the policy of ``bb_cfg``: the
    resolution of the block's class (:func:`block_class_index`, same arguments), an array (K,)."""
    res = np.array([r[2] for r in class_bounds_mm(bb_cfg)], float)
    return res[block_class_index(D_mm, bb_cfg)]


def _class_counts(ids: np.ndarray, owner: np.ndarray, bonds: np.ndarray) -> dict:
    """Blocks, balls and intact bonds of the blocks ``ids``."""
    ball_in = np.isin(owner, ids)
    n_blocks = int(len(ids))
    n_balls = int(np.count_nonzero(ball_in))
    return {"n_blocks": n_blocks, "n_balls": n_balls,
            "n_bonds_intact": int(np.count_nonzero(ball_in[bonds[:, 0]])) if len(bonds) else 0,
            "balls_per_block_mean": n_balls / n_blocks if n_blocks else None}


def policy_record(bb_cfg, arrays: dict, calibration_rmax: float | None = None,
                  calibration_source: str | None = None) -> dict:
    """The ``resolution_policy`` record of ``sample.json`` and ``spec.json``.

    Parameters
    ----------
    bb_cfg : BlockBallsConfig
        The policy the sample was built with.
    arrays : dict
        ``sample.npz`` arrays: ``block_size_mm``, ``ball_owner``, ``bonds_intact``.
    calibration_rmax : float, optional
        ``rmax_over_D`` of the block calibration in use (:func:`calibrated_rmax_over_D`);
        None when the block strengths are not calibrated (``materials.profile: table3``).
    calibration_source : str, optional
        The calibration file, named in the warnings.

    Returns
    -------
    dict
        ``uniform`` (bool), ``rmin_over_rmax``, ``calibration_rmax_over_D``, ``classes`` (rows
        ``D_min_mm, D_max_mm`` (null: no upper bound), ``rmax_over_D, n_blocks, n_balls,
        n_bonds_intact, balls_per_block_mean`` over the placed blocks) and ``warnings``.
    """
    D = np.asarray(arrays["block_size_mm"], float)
    owner = np.asarray(arrays["ball_owner"], int)
    bonds = np.asarray(arrays["bonds_intact"], int).reshape(-1, 2)
    cls = block_class_index(D, bb_cfg)
    classes = []
    for i, (lo, hi, res) in enumerate(class_bounds_mm(bb_cfg)):
        row = {"D_min_mm": lo, "D_max_mm": None if math.isinf(hi) else hi, "rmax_over_D": res}
        row.update(_class_counts(np.flatnonzero(cls == i), owner, bonds))
        classes.append(row)
    return {"uniform": not bb_cfg.resolution_by_size,
            "rmin_over_rmax": float(bb_cfg.rmin_over_rmax),
            "calibration_rmax_over_D": calibration_rmax,
            "classes": classes,
            "warnings": calibration_warnings(classes, calibration_rmax, calibration_source)}


def calibrated_rmax_over_D(mats) -> tuple[float | None, str | None]:
    """Resolution of the block calibration the materials use, and its file.

    Parameters
    ----------
    mats : MaterialsConfig

    Returns
    -------
    (float or None, str or None)
        ``calibration.rmax_over_D`` of the block calibration file and its path; ``(None, None)``
        for ``materials.profile: table3`` or a calibration file without the record.
    """
    from srmyade.config import calibration_file

    if mats.profile != "calibrated":
        return None, None
    path = calibration_file("block", mats.calibration_block)
    if path is None:
        return None, None
    cal = yaml.safe_load(Path(path).read_text()) or {}
    k = (cal.get("calibration") or {}).get("rmax_over_D")
    return (None if k is None else float(k)), str(path)


def _class_label(row: dict) -> str:
    hi = row["D_max_mm"]
    rng = f"D > {row['D_min_mm']:g} mm" if hi is None else f"{row['D_min_mm']:g} < D <= {hi:g} mm"
    return f"{rng} (r_max = D/{1.0 / row['rmax_over_D']:.3g})"


def calibration_warnings(classes: list[dict], calibration_rmax: float | None,
                         source: str | None = None) -> list[str]:
    """Warnings naming the classes whose resolution is not the calibration's.

    Parameters
    ----------
    classes : list of dict
        Rows of :func:`policy_record` (``D_min_mm, D_max_mm, rmax_over_D, n_blocks``).
    calibration_rmax : float or None
        ``rmax_over_D`` of the block calibration; None: no calibrated strength, no warning.
    source : str, optional
        The calibration file, named in the warning.

    Returns
    -------
    list of str
        One warning for the coarser classes and one for the finer ones that hold blocks
        (empty when every populated class is at the calibration's resolution).
    """
    if calibration_rmax is None:
        return []
    out = []
    for word, sign in (("coarser", 1.0), ("finer", -1.0)):
        bad = [r for r in classes if r["n_blocks"]
               and sign * (r["rmax_over_D"] - calibration_rmax) > 1e-9]
        if bad:
            out.append(
                f"block_balls.resolution_by_size: classes {'; '.join(map(_class_label, bad))} are "
                f"{word} than the block calibration (r_max = D/{1.0 / calibration_rmax:.3g}"
                + (f", {source}" if source else "") + "): the bond strength of their "
                f"{sum(r['n_blocks'] for r in bad)} blocks is not calibrated")
    return out
