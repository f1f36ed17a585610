"""Verification of a soil calibration on a wider box (issue 16): the calibrated set's DSTs on a
box at least 1.5x the calibration box's diameter, same seeds, stresses and numerics, and whether
its c and phi stay within the target's tolerances.

The DSTs go through :func:`srmyade.calibrate.soil.evaluate_envelope`, so they are cached in the
calibration's ``evaluations.csv`` (rows of another ``box_diameter_mm``) and a killed
verification continues from its finished DSTs. :func:`verification_record` is what
``soil_calibration.yaml`` (``verification:``) and ``summary.json`` carry; the ``calibrated``
materials profile reads its ``within_tolerance`` into every run's label
(:func:`srmyade.config.materials_profile_label`).
"""
from __future__ import annotations

import datetime as _dt
from collections.abc import Callable

from srmyade.calibrate.soil import box_geometry, fit_fields
from srmyade.errors import InputError

__all__ = ["MIN_WIDTH_RATIO", "verification_plan", "verification_record", "verdict", "describe",
           "verified"]

MIN_WIDTH_RATIO = 1.5  # the "a box at least 1.5x wider" than the calibration box


def verification_plan(cfg, plan: dict, diameter_mm: float | None,
                      warn: Callable[[str], None] | None = None) -> dict | None:
    """The calibration ``plan`` moved to the verification box, or None without one.

    Parameters
    ----------
    cfg : Config
        ``calibrate_soil.height_over_diameter``, ``calibrate_soil.verify_seeds`` (null: the
        calibration's seeds; ignored under ``--quick``) and ``soil.radius_mm``.
    plan : dict
        :func:`srmyade.calibrate.soil.calibration_plan`'s plan (stresses and workers kept).
    diameter_mm : float or None
        The verification box diameter (mm).
    warn : callable, optional
        Receives the warning when the box is less than 1.5x the calibration box.

    Raises
    ------
    InputError
        When the verification box is not wider than the calibration box.
    """
    if diameter_mm is None:
        return None
    D = float(diameter_mm)
    D0 = float(plan["box_diameter_mm"])
    if D <= D0:
        raise InputError(f"the verification box ({D:g} mm) must be wider than the calibration box "
                         f"({D0:g} mm): set calibrate_soil.verify_box_diameter_mm (or "
                         f"--verify-diameter-mm) to at least {MIN_WIDTH_RATIO:g} x {D0:g} = "
                         f"{MIN_WIDTH_RATIO * D0:.1f} mm, or drop the verification (--no-verify, "
                         "calibrate_soil.verify_box_diameter_mm: null)")
    if D < MIN_WIDTH_RATIO * D0 * (1 - 1e-9) and warn is not None:
        warn(f"the verification box ({D:g} mm) is only {D / D0:.2f}x the calibration box "
             f"({D0:g} mm): a box at least {MIN_WIDTH_RATIO:g}x wider "
             f"({MIN_WIDTH_RATIO * D0:.1f} mm) is what shows the calibration holds beyond its box")
    seeds = cfg.calibrate_soil.verify_seeds
    seeds = plan["seeds"] if plan["quick"] or not seeds else [int(v) for v in seeds]
    return {**plan, **box_geometry(cfg, D), "seeds": seeds}


def verification_record(env: dict, vplan: dict, plan: dict) -> dict:
    """The ``verification:`` record of an envelope ``env`` run on ``vplan``'s box.

    Returns
    -------
    dict
        ``box_diameter_mm``, ``height_mm``, ``soil_ball_diameters``, ``width_ratio`` (to the
        calibration box), ``seeds``, ``normal_stresses_kpa``, the set (``friction``,
        ``rolling``, ``young_mpa``), ``cohesion_kpa``, ``friction_deg`` with their confidence
        intervals, ``r2``, ``n_peak_at_end``, ``peaks`` (one per DST), ``within_tolerance``
        (``cohesion``, ``friction``: against the calibration's target and tolerances),
        ``dst_wall_s`` and ``date``.
    """
    fit = env["fit"]
    (c_t, p_t), (c_tol, p_tol) = plan["target"], plan["tol"]
    c, phi = float(fit["cohesion_kpa"]), float(fit["friction_angle_deg"])
    return {
        "box_diameter_mm": vplan["box_diameter_mm"], "height_mm": vplan["height_mm"],
        "soil_ball_diameters": round(vplan["box_diameters"], 2),
        "width_ratio": round(vplan["box_diameter_mm"] / plan["box_diameter_mm"], 3),
        "seeds": list(vplan["seeds"]), "normal_stresses_kpa": list(vplan["normal_stresses_kpa"]),
        "friction": env["friction"], "rolling": env["rolling"], "young_mpa": env["young_mpa"],
        **fit_fields(fit, env["n_peak_at_end"]),
        "peaks": [{"normal_stress_kpa": r["normal_stress_kpa"], "seed": r["seed"],
                   "peak_kpa": round(r["peak_kpa"], 3),
                   "disp_at_peak_mm": round(r["disp_at_peak_mm"], 3),
                   "peak_at_end": bool(r["peak_at_end"])} for r in env["rows"]],
        "within_tolerance": {"cohesion": bool(abs(c - c_t) <= c_tol),
                             "friction": bool(abs(phi - p_t) <= p_tol)},
        "dst_wall_s": round(float(sum(r["wall_s"] for r in env["rows"])), 1),
        "date": _dt.datetime.now(_dt.UTC).date().isoformat(),
    }


def verdict(ver: dict) -> str:
    """c and phi of a verification and what is outside the tolerance."""
    missed = [k for k, ok in ver["within_tolerance"].items() if not ok]
    return (f"c = {ver['cohesion_kpa']:.1f} kPa, phi = {ver['friction_deg']:.2f} deg: "
            + ("within tolerance" if not missed else f"{' and '.join(missed)} outside tolerance"))


def describe(ver: dict) -> str:
    """One line: the verification box, its size against the calibration box, and the verdict."""
    return (f"verification on the {ver['box_diameter_mm']:g} mm box "
            f"({ver['width_ratio']:.2f}x, {len(ver['peaks'])} DSTs): {verdict(ver)}")


def verified(ver: dict | None) -> bool:
    """True when a verification was run and both c and phi stayed within tolerance."""
    return bool(ver) and all(ver["within_tolerance"].values())
