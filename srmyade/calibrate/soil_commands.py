"""``srmyade calibrate soil [--config CFG] --out DIR [--quick]`` (Section 4.3.1, Fig. 15a)."""
from __future__ import annotations

import argparse
import sys

__all__ = ["register_soil"]


def register_soil(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``soil`` sub-command to the ``calibrate`` sub-parsers."""
    p = subparsers.add_parser(
        "soil", help="soil-only DSTs; friction and rolling resistance (or modulus) tuned to the "
                     "lab's c, phi",
        description="Soil-only direct shear tests (random dense soil-only samples, 10 % shear "
                    "strain) at the normal stresses, Mohr-Coulomb c and phi of the peaks with "
                    "confidence intervals, and the soil friction and rolling-resistance "
                    "coefficients (calibrate_soil.second_parameter: young_mpa tunes the contact "
                    "modulus instead of the rolling) tuned (secant / response-surface steps) until c and phi match "
                    "the lab (paper.soil_lab_*, +- calibrate_soil.*_tol). Writes "
                    "soil_calibration.yaml, evaluations.csv, summary.json, calibration.png. "
                    "Re-running with the same --out continues a killed calibration.")
    p.add_argument("--config", default="paper", metavar="CFG",
                   help="config YAML or preset name (default: paper)")
    p.add_argument("--out", required=True, metavar="DIR", help="output directory")
    p.add_argument("--quick", action="store_true",
                   help="10-diameter box, three stresses, few evaluations (< 10 min on 2 cores)")
    v = p.add_mutually_exclusive_group()
    v.add_argument("--verify-diameter-mm", type=float, default=None, metavar="D",
                   help="then run the best set on a box of diameter D mm (>= 1.5x the "
                        "calibration box; default calibrate_soil.verify_box_diameter_mm, 333.2 "
                        "under the paper preset, none with --quick) and record it as "
                        "`verification` in soil_calibration.yaml")
    v.add_argument("--no-verify", action="store_true", help="skip the verification box")
    p.set_defaults(func=_soil)


def _soil(args: argparse.Namespace) -> int:
    from srmyade.calibrate.soil import calibrate_soil
    from srmyade.calibrate.soil_verify import describe, verified
    from srmyade.config import load_config

    cfg = load_config(args.config)
    verify_key = "quick_verify_box_diameter_mm" if args.quick else "verify_box_diameter_mm"
    if args.no_verify or args.verify_diameter_mm is not None:
        setattr(cfg.calibrate_soil, verify_key, None if args.no_verify else args.verify_diameter_mm)
    s = calibrate_soil(cfg, args.out, quick=args.quick,
                       log=lambda m: print(f"srmyade calibrate soil: {m}", file=sys.stderr,
                                           flush=True))
    a, t = s["achieved"], s["target"]
    second = s["tuned"][1]
    at = f"friction {a['friction']:.4f}, {second} {a[second]:.4f}"
    if second != "young_mpa":
        at += f" (E* {a['young_mpa']:g} MPa)"
    ci_c = a["cohesion_ci_kpa"] or [float("nan")] * 2
    ci_p = a["friction_ci_deg"] or [float("nan")] * 2
    print(f"srmyade calibrate soil: {s['reason']} after {len(s['evaluations'])} evaluations "
          f"({s['dst_runs']} DSTs, box {s['box']['diameter_mm']:g} mm, {s['wall_time_s']:.0f} s): "
          f"{at} -> c = {a['cohesion_kpa']:.1f} "
          f"kPa [{ci_c[0]:.1f}, {ci_c[1]:.1f}], phi = {a['friction_deg']:.2f} deg "
          f"[{ci_p[0]:.2f}, {ci_p[1]:.2f}] (target {t['cohesion_kpa']:g} +- "
          f"{t['cohesion_tol_kpa']:g} kPa, {t['friction_deg']:g} +- {t['friction_tol_deg']:g} deg); "
          f"{args.out}/soil_calibration.yaml")
    if a["n_peak_at_end"]:
        print(f"srmyade calibrate soil: {a['n_peak_at_end']} of the best set's DSTs were still "
              "rising at the end of the shear: their end value is used as the peak",
              file=sys.stderr)
    ver = s.get("verification")
    if ver is not None:
        print(f"srmyade calibrate soil: {describe(ver)} (target {t['cohesion_kpa']:g} +- "
              f"{t['cohesion_tol_kpa']:g} kPa, {t['friction_deg']:g} +- {t['friction_tol_deg']:g} "
              f"deg); {args.out}/verification.png")
    if s["reason"] == "unreachable":
        r = s["range_tried"]
        key = "young_range_mpa" if second == "young_mpa" else "rolling_range"
        print(f"srmyade calibrate soil: error: the target is out of reach of the parameter ranges; "
              f"closest c = {a['cohesion_kpa']:.1f} kPa, phi = {a['friction_deg']:.2f} deg at "
              f"friction {a['friction']:.4f}, {second} {a[second]:.4f}; tried friction "
              f"[{r['friction'][0]:g}, {r['friction'][1]:g}], {second} [{r[second][0]:g}, "
              f"{r[second][1]:g}]: widen calibrate_soil.friction_range / {key} or "
              "revisit the target", file=sys.stderr)
        return 1
    if ver is not None and not verified(ver):
        print(f"srmyade calibrate soil: error: the calibrated set does not verify on the "
              f"{ver['box_diameter_mm']:g} mm box (recorded in soil_calibration.yaml's "
              "verification, and in the label of every run that uses it): calibrate on a wider "
              "box (calibrate_soil.box_diameter_mm), or aim the target at the wide box",
              file=sys.stderr)
        return 1
    return 0
