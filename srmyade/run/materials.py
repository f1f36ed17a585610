"""PFC3D meso-parameters (Tables 3-4 of Zhang et al. 2021) mapped to YADE's CohFrictMat route.

The paper's parameters belong to PFC's linear contact + rolling resistance (soil, soil-block,
clumps) and parallel bond (block balls). YADE 2023.02a's ``CohFrictMat`` /
``Law2_ScGeom6D_CohFrictPhys_CohesionMoment`` reproduces each ingredient for equal balls:

* normal stiffness: PFC (deformability method) kn = A E* / L with A = pi r_min^2 and
  L = R1 + R2, i.e. kn = pi r E* / 2 for equal balls; YADE kn = 2 E1 R1 E2 R2 / (E1 R1 + E2 R2)
  = E r for equal balls  ->  ``young = (pi / 2) E*``;
* shear stiffness: PFC kratio = kn / ks; YADE ks = ``poisson`` * kn. Table 3's "Poisson's
  ratio 0.5" is read as ks / kn = 0.5 (kratio = 2) -> ``poisson = 0.5``;
* friction: ``frictionAngle = atan(mu)``;
* rolling resistance: PFC M* = mu_r R_bar Fn with R_bar = R1 R2 / (R1 + R2) (= r / 2 for equal
  balls); YADE M_max = min(etaRoll_i R_i) Fn  ->  ``etaRoll = mu_r / 2``; rolling stiffness
  PFC kr = ks R_bar^2 (= ks r^2 / 4), YADE kr = alphaKr ks R1 R2  ->  ``alphaKr = 1 / 4``;
* parallel bond: strength sigma_c, c over A_bar = pi (lambda r_min)^2; YADE's limits are
  ``normalCohesion * r_min^2`` and ``shearCohesion * r_min^2 (+ Fn tan(phi) unless
  cohesionDisablesFriction)`` (no pi)  ->  ``normalCohesion = pi lambda^2 sigma_c``,
  ``shearCohesion = pi lambda^2 c``; the bond law (``materials.bond_law``, docs/calibration.md)
  drops the friction term, adds the parallel bond's moment terms and PFC's kn of unequal balls.

Units: input MPa / kg m^-3 / coefficients; output SI (Pa, radians).
"""
from __future__ import annotations

import math

from srmyade.config import Material, MaterialsConfig

__all__ = ["young_from_pfc", "cohesion_from_pfc", "yade_material", "yade_materials", "block_bond_classes",
           "bond_classes_label", "pfc_linear_kn", "yade_kn", "bond_force_limits", "ALPHA_KR",
           "BOND_RADIUS_MULTIPLIER"]

ALPHA_KR = 0.25  # YADE kr = alphaKr ks R1 R2 equals PFC's kr = ks R_bar^2 for equal balls
BOND_RADIUS_MULTIPLIER = 1.0  # PFC parallel-bond radius multiplier lambda (default 1)


def young_from_pfc(e_star_pa: float) -> float:
    """YADE ``young`` giving PFC's linear kn for equal balls: (pi / 2) E* (Pa)."""
    if e_star_pa <= 0:
        raise ValueError(f"E* = {e_star_pa}: must be > 0 Pa")
    return 0.5 * math.pi * e_star_pa


def cohesion_from_pfc(strength_pa: float, lam: float = BOND_RADIUS_MULTIPLIER) -> float:
    """YADE ``normalCohesion``/``shearCohesion`` for a PFC bond strength: pi lambda^2 s (Pa)."""
    if strength_pa < 0 or lam <= 0:
        raise ValueError(f"bond strength {strength_pa} must be >= 0 and lambda {lam} > 0")
    return math.pi * lam * lam * strength_pa


def pfc_linear_kn(e_star_pa: float, r1: float, r2: float) -> float:
    """PFC3D linear-model normal stiffness by the deformability method: pi r_min^2 E* / (R1+R2)."""
    return math.pi * min(r1, r2) ** 2 * e_star_pa / (r1 + r2)


def yade_kn(young1: float, r1: float, young2: float, r2: float) -> float:
    """YADE's ``Ip2_CohFrictMat_CohFrictMat_CohFrictPhys`` normal stiffness (N/m)."""
    return 2.0 * young1 * r1 * young2 * r2 / (young1 * r1 + young2 * r2)


def bond_force_limits(normal_cohesion: float, shear_cohesion: float, r1: float, r2: float,
                      fn: float = 0.0, friction_angle: float = 0.0) -> tuple[float, float]:
    """YADE CohFrict bond limits (N): tensile ``Cn r_min^2``; shear ``Cs r_min^2 + Fn tan(phi)``.

    ``fn`` is the compressive normal force (N, >= 0) for the shear limit.
    """
    r = min(r1, r2)
    return normal_cohesion * r * r, shear_cohesion * r * r + max(fn, 0.0) * math.tan(friction_angle)


def yade_material(m: Material, *, bonded: bool = False,
                  lam: float = BOND_RADIUS_MULTIPLIER) -> dict:
    """One Table 3/4 material in YADE terms (SI): young, poisson (= ks/kn), friction_angle,
    density, eta_roll (= mu_r / 2), alpha_kr, rolling (mu_r), and bond cohesions when bonded."""
    out = {
        "young": young_from_pfc(m.young_mpa * 1e6),
        "poisson": float(m.poisson),
        "friction_angle": math.atan(m.friction),
        "density": float(m.density_kg_m3),
        "eta_roll": 0.5 * m.rolling,
        "alpha_kr": ALPHA_KR,
        "rolling": float(m.rolling),
        "damping": float(m.damping),
        "pfc": {"young_mpa": m.young_mpa, "ks_over_kn": m.poisson, "friction": m.friction,
                "rolling": m.rolling, "bond_tensile_mpa": m.bond_tensile_mpa,
                "bond_shear_mpa": m.bond_shear_mpa},
    }
    if bonded:
        out["normal_cohesion"] = cohesion_from_pfc(m.bond_tensile_mpa * 1e6, lam)
        out["shear_cohesion"] = cohesion_from_pfc(m.bond_shear_mpa * 1e6, lam)
    return out


def yade_materials(mats: MaterialsConfig) -> dict:
    """All materials of a run in YADE terms: ``soil``, ``block``, ``soil_block``, ``clump``, ``wall``,
    and ``bond_law`` (``srm_contract.BOND_LAW_KEYS``: how far bonds and contacts follow PFC).

    Notes
    -----
    ``soil_block`` applies to every soil-block and soil-clump ball contact (patched per pair in
    YADE, see ``yade_scripts/srm_common.py``); block-block contacts that are not bonds (between
    blocks, or after a bond breaks) use ``block`` with no rolling resistance (Table 3 gives
    none); clump-clump contacts use ``clump`` (Table 4, rolling 0.10). Walls are smooth
    ``FrictMat`` with ``young = wall_young_mpa`` (stiff; facet kn ~ 2 E_ball r).
    """
    law = mats.bond_law
    return {
        "soil": yade_material(mats.soil),
        "block": yade_material(mats.block, bonded=True, lam=law.radius_multiplier),
        "soil_block": yade_material(mats.soil_block),
        "clump": yade_material(mats.clump),
        "wall": {"young": mats.wall_young_mpa * 1e6, "poisson": 0.5,
                 "friction_angle": math.atan(mats.wall_friction), "density": 7800.0},
        "bond_law": {"friction_while_bonded": bool(law.friction_while_bonded),
                     "moment_strength": bool(law.moment_strength),
                     "moment_factor": float(law.moment_factor),
                     "radius_multiplier": float(law.radius_multiplier),
                     "pair_stiffness": str(law.pair_stiffness)},
    }


def block_bond_classes(policy: dict | None, mats: MaterialsConfig, by_resolution: dict) -> list[dict]:
    """``spec["materials"]["block_bond_classes"]``: the size classes of a sample's resolution
    policy that take the bond strengths of their own block calibration.

    Parameters
    ----------
    policy : dict or None
        The sample's ``resolution_policy`` record after
        :func:`srmyade.pack.resolution.with_calibrations` (each class's ``bond_calibration``).
    mats : MaterialsConfig
        For the bond radius multiplier (PFC's lambda).
    by_resolution : dict
        :func:`srmyade.pack.resolution.resolution_calibrations` ``[0]``.

    Returns
    -------
    list of dict
        Rows of ``srm_contract.BOND_CLASS_KEYS`` (cohesions in YADE's Pa), one per class at a
        resolution of ``by_resolution``; empty for a uniform policy or without calibrations.
    """
    lam = mats.bond_law.radius_multiplier
    by_source = {v["source"]: v for v in by_resolution.values()}
    rows = []
    for r in (policy or {}).get("classes") or []:
        cal = by_source.get(r.get("bond_calibration"))  # set by with_calibrations at the class's resolution
        if cal is None:
            continue
        rows.append({"D_min_mm": float(r["D_min_mm"]),
                     "D_max_mm": None if r["D_max_mm"] is None else float(r["D_max_mm"]),
                     "rmax_over_D": float(r["rmax_over_D"]),
                     "normal_cohesion": cohesion_from_pfc(cal["bond_tensile_mpa"] * 1e6, lam),
                     "shear_cohesion": cohesion_from_pfc(cal["bond_shear_mpa"] * 1e6, lam),
                     "bond_tensile_mpa": cal["bond_tensile_mpa"], "bond_shear_mpa": cal["bond_shear_mpa"],
                     "source": cal["source"]})
    return rows


def bond_classes_label(rows: list[dict]) -> str:
    """What the materials label adds for :func:`block_bond_classes` rows: ``; blocks 0 < D <= 30
    mm (D/10): bond strengths of FILE`` per row (empty without rows)."""
    from srmyade.pack.resolution import class_range_label

    return "".join(f"; blocks {class_range_label(r)} (D/{1.0 / r['rmax_over_D']:.3g}): bond strengths "
                   f"{r['bond_tensile_mpa']:.4g} / {r['bond_shear_mpa']:.4g} MPa of {r['source']}"
                   for r in rows)
