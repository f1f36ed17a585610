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
           "resolution_calibrations", "calibration_warnings", "with_calibrations", "class_range_label"]

# the block keys a calibration at another resolution must share with the main one: only the
# bond strengths may differ (one YADE block material, one contact law)
_SHARED_BLOCK_KEYS = ("density_kg_m3", "damping", "young_mpa", "poisson", "friction", "rolling")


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
                  calibration_source: str | None = None, by_resolution: dict | None = None) -> dict:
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
    by_resolution : dict, optional
        The calibrations at other resolutions (:func:`resolution_calibrations`).

    Returns
    -------
    dict
        ``uniform`` (bool), ``rmin_over_rmax``, ``calibration_rmax_over_D``, ``classes`` (rows
        ``D_min_mm, D_max_mm`` (null: no upper bound), ``rmax_over_D, n_blocks, n_balls,
        n_bonds_intact, balls_per_block_mean`` over the placed blocks, and ``bond_calibration``:
        the file whose bond strengths the class takes, null when none is at its resolution),
        and ``warnings``.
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
    return with_calibrations({"uniform": not bb_cfg.resolution_by_size,
                              "rmin_over_rmax": float(bb_cfg.rmin_over_rmax), "classes": classes},
                             calibration_rmax, calibration_source, by_resolution)


def with_calibrations(rec: dict, calibration_rmax: float | None, source: str | None = None,
                      by_resolution: dict | None = None) -> dict:
    """A policy record (:func:`policy_record`) with its calibration fields (re)done for a set
    of block calibrations: ``calibration_rmax_over_D``, each class's ``bond_calibration`` and
    the ``warnings``. Arguments as :func:`policy_record`'s; returns a new dict."""
    extra = by_resolution or {}
    classes = []
    for r in rec["classes"]:
        k = float(r["rmax_over_D"])
        src = None
        if calibration_rmax is not None:
            if _same_resolution(k, calibration_rmax):
                src = source
            else:
                src = (extra.get(_resolution_in(k, extra)) or {}).get("source")
        classes.append(dict(r, bond_calibration=src))
    warnings = calibration_warnings(classes, calibration_rmax, source, extra)
    if calibration_rmax is None and extra:
        warnings.append("materials.calibration_block_by_resolution: the main block calibration "
                        f"({source or 'none'}) records no calibration.rmax_over_D, so no class is "
                        "known to be at its resolution; the per-resolution files are not applied")
    return dict(rec, calibration_rmax_over_D=calibration_rmax, classes=classes, warnings=warnings)


def calibrated_rmax_over_D(mats) -> tuple[float | None, str | None]:
    """Resolution of the block calibration the materials use, and its file.

    Parameters
    ----------
    mats : MaterialsConfig

    Returns
    -------
    (float or None, str or None)
        ``calibration.rmax_over_D`` of the block calibration file and its path
        (``srmyade/presets/NAME`` for a shipped one); ``(None, None)`` for
        ``materials.profile: table3`` or a calibration file without the record.
    """
    from srmyade.config import calibration_file

    if mats.profile != "calibrated":
        return None, None
    path = calibration_file("block", mats.calibration_block)
    if path is None:
        return None, None
    cal = yaml.safe_load(Path(path).read_text()) or {}
    k = (cal.get("calibration") or {}).get("rmax_over_D")
    return (None if k is None else float(k)), (str(path) if mats.calibration_block
                                                else f"srmyade/presets/{Path(path).name}")


def resolution_calibrations(mats) -> tuple[dict[float, dict], list[str]]:
    """The block calibrations at other resolutions than the main one, for the coarse (or fine)
    classes of a resolution policy (``materials.calibration_block_by_resolution``).

    Parameters
    ----------
    mats : MaterialsConfig
        After :func:`srmyade.config.load_config` (``block`` and ``bond_law`` are the main
        calibration's).

    Returns
    -------
    (dict, list of str)
        ``{rmax_over_D: {"source", "bond_tensile_mpa", "bond_shear_mpa"}}`` of the files that
        apply, and notes naming the shipped ones that do not (another bond law or block
        material than the config's, the main calibration's resolution, or a main calibration
        that is not the shipped one: another ``calibration_block`` file or bond strengths the
        config sets). Empty for ``materials.profile: table3``.

    Raises
    ------
    ConfigError
        A file the config names is missing, is not a block calibration, has no
        ``calibration.rmax_over_D``, or was made with another block material or bond law.
    """
    from srmyade.config import SHIPPED_BLOCK_BY_RESOLUTION, ConfigError, _read_yaml, calibration_file

    if mats.profile != "calibrated":
        return {}, []
    given = mats.calibration_block_by_resolution
    key = "materials.calibration_block_by_resolution"
    if given is None:
        paths = [p for p in (calibration_file("block", None).parent / n for n in SHIPPED_BLOCK_BY_RESOLUTION)
                 if p.is_file()]
        # the shipped files belong with the shipped main calibration: not with another main file
        # or with bond strengths the config sets itself (they would mix two calibrations)
        why = ("materials.calibration_block names another main calibration" if mats.calibration_block
               else "the config sets the block bond strengths itself" if any(
                   o.startswith("materials.block.bond_") for o in mats.calibration_overrides) else None)
        if why and paths:
            return {}, [f"block: {', '.join(p.name for p in paths)} not applied ({why}; list the "
                        f"files for the coarse classes in {key})"]
    else:
        paths = []
        for g in given:
            p = Path(g).expanduser()
            if not p.is_file():
                raise ConfigError(f"{key}: {g!r}: no such file; run `srmyade calibrate block --config "
                                  f"CFG --out DIR` with calibrate_block.rmax_over_D and give "
                                  f"DIR/block_calibration.yaml")
            paths.append(p)
    k_main, _ = calibrated_rmax_over_D(mats)
    out, notes = {}, []
    for path in paths:
        cal = _read_yaml(path)
        block, law = (cal or {}).get("block"), (cal or {}).get("bond_law")
        k = ((cal or {}).get("calibration") or {}).get("rmax_over_D")
        why = None
        if not isinstance(block, dict) or k is None:
            why = "not a block calibration with calibration.rmax_over_D"
        elif any(abs(float(block.get(key, math.nan)) - float(getattr(mats.block, key))) > 1e-9
                 for key in _SHARED_BLOCK_KEYS):
            why = "made with another block material than the config's (only the bond strengths may differ)"
        elif law is not None and any(law.get(key) != getattr(mats.bond_law, key) for key in law):
            why = "made with another bond law than the config's"
        elif k_main is not None and _same_resolution(float(k), k_main):
            why = "at the main block calibration's resolution"
        elif (first := _resolution_in(float(k), out)) is not None:
            why = f"a second file at r_max = D/{1.0 / float(k):.3g} ({out[first]['source']} is the first)"
        if why and given is not None:
            raise ConfigError(f"{key}: {path}: {why}; calibrate "
                              f"at the class's resolution with the config's materials (`srmyade "
                              f"calibrate block --config CFG` with calibrate_block.rmax_over_D)")
        if why:
            notes.append(f"block: {path.name} not applied ({why})")
            continue
        out[float(k)] = {"source": str(path) if given is not None else f"srmyade/presets/{path.name}",
                         "bond_tensile_mpa": float(block["bond_tensile_mpa"]),
                         "bond_shear_mpa": float(block["bond_shear_mpa"])}
    return out, notes


def _same_resolution(a: float, b: float) -> bool:
    """Whether two ``rmax_over_D`` are the same resolution (to 1e-9: 1/15 written as a float)."""
    return abs(float(a) - float(b)) <= 1e-9


def _resolution_in(k: float, resolutions) -> float | None:
    """The key of ``resolutions`` (``rmax_over_D`` values) that is ``k``'s resolution, or None."""
    return next((kk for kk in resolutions if _same_resolution(k, kk)), None)


def class_range_label(row: dict) -> str:
    """``0 < D <= 30 mm`` or ``D > 30 mm`` for a class row (``D_min_mm``, ``D_max_mm``)."""
    hi = row["D_max_mm"]
    return f"D > {row['D_min_mm']:g} mm" if hi is None else f"{row['D_min_mm']:g} < D <= {hi:g} mm"


def _class_label(row: dict) -> str:
    return f"{class_range_label(row)} (r_max = D/{1.0 / row['rmax_over_D']:.3g})"


def calibration_warnings(classes: list[dict], calibration_rmax: float | None,
                         source: str | None = None, by_resolution=()) -> list[str]:
    """Warnings naming the classes whose resolution is not a calibration's.

    Parameters
    ----------
    classes : list of dict
        Rows of :func:`policy_record` (``D_min_mm, D_max_mm, rmax_over_D, n_blocks``).
    calibration_rmax : float or None
        ``rmax_over_D`` of the block calibration; None: no calibrated strength, no warning.
    source : str, optional
        The calibration file, named in the warning.
    by_resolution : iterable of float
        Resolutions with their own block calibration (:func:`resolution_calibrations`): their
        classes are calibrated too.

    Returns
    -------
    list of str
        One warning for the coarser classes and one for the finer ones that hold blocks
        (empty when every populated class is at a calibration's resolution).
    """
    if calibration_rmax is None:
        return []
    known = [float(k) for k in by_resolution]
    out = []
    for word, sign in (("coarser", 1.0), ("finer", -1.0)):
        bad = [r for r in classes if r["n_blocks"]
               and sign * (r["rmax_over_D"] - calibration_rmax) > 1e-9
               and _resolution_in(r["rmax_over_D"], known) is None]
        if bad:
            out.append(
                f"block_balls.resolution_by_size: classes {'; '.join(map(_class_label, bad))} are "
                f"{word} than the block calibration (r_max = D/{1.0 / calibration_rmax:.3g}"
                + (f", {source}" if source else "") + ") and have none of their own: the bond "
                f"strength of their {sum(r['n_blocks'] for r in bad)} blocks is not calibrated "
                f"(materials.calibration_block_by_resolution)")
    return out
