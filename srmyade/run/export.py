"""Export a self-contained YADE run directory (``spec.json``, scripts, ``sample.npz``).

The directory runs by hand with ``yade -n -j2 -x run_dst.py`` (or in Docker): every number
the YADE script needs is in ``spec.json`` in SI units, already mapped to YADE's terms
(:mod:`srmyade.run.materials`).
"""
from __future__ import annotations

import json
import math
import shutil
from importlib import resources
from pathlib import Path

import numpy as np

from srmyade.config import Config, materials_profile_label, soil_calibration_note
from srmyade.errors import InputError
from srmyade.pack.resolution import calibrated_rmax_over_D, resolution_calibrations, with_calibrations
from srmyade.provenance import provenance, write_json
from srmyade.run.clump_members import clumps_section
from srmyade.run.materials import block_bond_classes, bond_classes_label, yade_materials
from srmyade.yade_scripts import srm_contract as contract

__all__ = ["export_dst", "export_ucs", "shear_velocity_from_inertial", "find_sample",
           "SCRIPTS", "SPEC_VERSION"]

SPEC_VERSION = contract.SPEC_VERSION
SCRIPTS = {"dst": "run_dst.py", "ucs": "run_ucs.py"}
_SHARED = ("srm_common.py", "srm_contract.py", "srm_mpi.py")  # copied beside every script


def shear_velocity_from_inertial(inertial_number: float, *, height: float, diameter: float,
                                 density: float, normal_stress_pa: float) -> float:
    """Shear velocity giving an inertial number: v = I H / (d sqrt(rho / sigma)) (m/s).

    Notes
    -----
    I = gamma_dot d sqrt(rho / sigma) with the macroscopic shear rate gamma_dot = v / H
    (H the sample height, d the mean grain diameter, rho the grain density, sigma the normal
    stress); I < 1e-3 is quasi-static (GDR MiDi 2004; da Cruz et al. 2005).
    """
    if min(inertial_number, height, diameter, density, normal_stress_pa) <= 0:
        raise InputError("inertial number, height, grain diameter, density and normal stress "
                         "must all be > 0")
    return inertial_number * height / (diameter * math.sqrt(density / normal_stress_pa))


def find_sample(sample_dir: str | Path) -> Path:
    """The ``sample.npz`` of a sample directory (or the file itself).

    Raises
    ------
    InputError
        If there is none, with the command that makes one.
    """
    p = Path(sample_dir)
    cand = p if p.suffix == ".npz" else p / "sample.npz"
    if not cand.is_file():
        raise InputError(f"no sample.npz in {p}: build one with `srmyade build CONFIG.yaml --out {p}`")
    return cand


def _load_variant(path: Path, variant: str) -> tuple[dict, int]:
    """The variant's balls (``srm_contract.select_variant``, as YADE will see them) and the
    number of blocks in the file; one read of ``sample.npz``."""
    with np.load(path, allow_pickle=False) as d:
        try:
            balls = contract.select_variant(d, variant, str(path))
        except contract.SpecError as exc:
            raise InputError(str(exc)) from None
        own = np.asarray(d["ball_owner"], int)
    if not len(balls["index"]):
        raise InputError(f"{path}: variant {variant!r} keeps no balls")
    return balls, int(len(np.unique(own[own >= 0])))


def _sample_stats(balls: dict, n_blocks: int) -> dict:
    rad, own = balls["radius"], balls["owner"]
    soil = own == contract.SOIL
    return {
        "n_balls": int(len(rad)), "n_soil": int(soil.sum()), "n_blocks": n_blocks,
        "d_mean": float(2 * np.mean(rad[soil] if np.any(soil) else rad)),
        "box_diameter": balls["box_diameter"], "box_height": balls["box_height"],
        "sample_height": float(np.max(balls["pos"][:, 2] + rad) - balls["box_floor_z"]),
        "has_blocks": bool(np.any(own >= 0)),
    }


def _soil_note(cfg: Config, balls: dict) -> str | None:
    """:func:`soil_calibration_note` for the sample's own soil balls: a warning when the applied
    soil calibration was made with other radii (a sample built with another ``soil.radius_mm``)."""
    soil = balls["owner"] == contract.SOIL
    if not np.any(soil):
        return None
    r_mm = balls["radius"][soil] * 1e3
    return soil_calibration_note(cfg.materials, float(r_mm.min()), float(r_mm.max()))


SAMPLE_STATE_KEYS = ("soil_protocol", "porosity", "porosity_paper", "locked_in_mean_stress_kpa")


def _sample_meta(sample: Path) -> dict | None:
    """The ``sample.json`` beside ``sample.npz``; None when there is none readable (a hand-made
    sample)."""
    try:
        return json.loads((Path(sample).parent / "sample.json").read_text())
    except (OSError, ValueError):
        return None


def sample_state(meta: dict | None) -> dict | None:
    """How the sample got its density, from its ``sample.json`` (:func:`_sample_meta`):
    ``soil_protocol``, ``porosity`` (union), ``porosity_paper`` (ball volumes),
    ``locked_in_mean_stress_kpa`` (docs/pack.md §7); None without a sample.json, keys it
    lacks (an older build) None."""
    if meta is None:
        return None
    out = {k: meta.get(k) for k in SAMPLE_STATE_KEYS}
    if out["porosity_paper"] is None:
        out["porosity_paper"] = meta.get("porosity_balls")
    return out


def resolution_policy(meta: dict | None, cfg: Config, by_resolution: dict) -> dict | None:
    """The sample's block resolution policy (``sample.json["resolution_policy"]``, docs/pack.md
    §1), its calibration fields redone for the materials of ``cfg`` and the per-resolution
    calibrations ``by_resolution`` (:func:`srmyade.pack.resolution.resolution_calibrations`);
    None when the sample.json is missing or has no record (a build before issue 18: uniform
    ``rmax_over_D``)."""
    rec = (meta or {}).get("resolution_policy")
    if rec is None:
        return None
    return with_calibrations(rec, *calibrated_rmax_over_D(cfg.materials), by_resolution=by_resolution)


def _policy_and_materials(meta: dict | None, cfg: Config) -> tuple[dict | None, dict, str, list[str]]:
    """The sample's resolution policy (:func:`resolution_policy`), the spec's ``materials`` (with
    ``block_bond_classes`` when a class of that policy has its own block calibration), what the
    materials label adds, and the warnings of per-resolution calibrations not applied (for a
    sample with size classes); the calibration files are read once."""
    by_res, notes = resolution_calibrations(cfg.materials)
    policy = resolution_policy(meta, cfg, by_res)
    mats = yade_materials(cfg.materials)
    rows = block_bond_classes(policy, cfg.materials, by_res)
    if rows:
        mats["block_bond_classes"] = rows
    coarse = bool(policy) and not policy.get("uniform", True)
    return policy, mats, bond_classes_label(rows), [f"materials: {n}" for n in notes] if coarse else []


def _warnings(policy: dict | None, extra: list[str]) -> list[str]:
    """The spec's ``warnings``: the resolution policy's, then ``extra``."""
    return list(policy["warnings"] if policy else []) + extra


def _density_scaling(dst, balls: dict, variant: str, mats: dict) -> dict:
    """The ``density_scaling`` block of a DST spec: target time step = factor x the unscaled one
    (``timestep_safety`` x the P-wave critical time step of the variant's balls)."""
    dt = dst.timestep_safety * contract.critical_timestep(balls["radius"], balls["owner"], mats, variant)
    factor = float(dst.density_scaling_factor) if dst.density_scaling else 1.0
    return {"enabled": bool(dst.density_scaling), "timestep_factor": factor,
            "target_timestep_s": factor * dt,
            "update_interval_steps": int(dst.density_scaling_interval_steps)}


def check_timestep_rule(dst, mpi: int) -> None:
    """InputError when ``dst.timestep_rule`` is ``stiffness`` with density scaling or MPI ranks."""
    if dst.timestep_rule != "stiffness":
        return
    if dst.density_scaling:
        raise InputError("dst.timestep_rule stiffness and dst.density_scaling both set the time step "
                         "(each with its own GlobalStiffnessTimeStepper): use one of them")
    if mpi:
        raise InputError(f"dst.timestep_rule stiffness is serial only (its step is a minimum over every "
                         f"body, not reduced across MPI ranks; {mpi} ranks asked): use timestep_rule "
                         "pwave, or --mpi 0 / dst.mpi_ranks 0")


def _copy_scripts(out: Path, script: str) -> None:
    src = resources.files("srmyade.yade_scripts")
    for name in (script, *_SHARED):
        with resources.as_file(src.joinpath(name)) as f:
            shutil.copyfile(f, out / name)


def _copy_sample(sample: Path, out: Path) -> None:
    dst = out / "sample.npz"
    if dst.exists() and dst.resolve() == sample.resolve():
        return
    shutil.copyfile(sample, dst)


def _check_common(variant: str, out_dir) -> None:
    if variant not in contract.VARIANTS:
        raise InputError(f"unknown variant {variant!r}: use one of {', '.join(contract.VARIANTS)}")
    if out_dir is None:
        raise InputError("no output directory: pass --out DIR")


def export_dst(sample_dir: str | Path, out_dir: str | Path, *, variant: str,
               normal_stress_kpa: float, cfg: Config, threads: int | None = None,
               mpi: int | None = None) -> Path:
    """Write a direct-shear run directory.

    Parameters
    ----------
    sample_dir : path
        Sample directory holding ``sample.npz`` (or the file).
    out_dir : path
        Run directory to create.
    variant : {"fractured", "intact", "unbreakable", "soil"}
    normal_stress_kpa : float
        Target normal stress (> 0).
    cfg : Config
        Materials (Tables 3-4) and ``cfg.dst`` numerics.
    threads : int, optional
        Recorded in the spec (the runner passes ``-j``).
    mpi : int, optional
        MPI worker ranks the run will use (default ``cfg.dst.mpi_ranks``): an MPI run sends every
        clump member (:mod:`srmyade.run.clump_members`).

    Returns
    -------
    Path
        The run directory.

    Raises
    ------
    InputError
        Missing sample, unknown variant, non-positive stress.

    Notes
    -----
    Shear displacement = ``cfg.dst.shear_strain`` x box diameter (10 % = 56 mm in the paper box).
    Shear velocity from the inertial number (:func:`shear_velocity_from_inertial`, H = sample
    height, d = mean soil diameter, rho = soil density) unless ``cfg.dst.shear_velocity_m_s``.
    """
    _check_common(variant, out_dir)
    if not (isinstance(normal_stress_kpa, (int, float)) and normal_stress_kpa > 0):
        raise InputError(f"normal stress {normal_stress_kpa!r} kPa: must be > 0 (e.g. --normal-stress-kpa 100)")
    check_timestep_rule(cfg.dst, 0)  # the MPI check is the runner's (run dst --mpi, the pipeline)
    sample = find_sample(sample_dir)
    balls, n_blocks = _load_variant(sample, variant)
    st = _sample_stats(balls, n_blocks)
    meta = _sample_meta(sample)
    st["sample_state"] = sample_state(meta)
    st["resolution_policy"], mats, classes_label, class_notes = _policy_and_materials(meta, cfg)
    st["sample_seed"] = meta.get("seed") if meta else None  # `build --seed` may differ from cfg.seed
    dst = cfg.dst
    sigma = float(normal_stress_kpa) * 1e3
    rho = mats["soil"]["density"] if st["n_soil"] else mats["block"]["density"]
    v_from_i = shear_velocity_from_inertial(dst.inertial_number, height=st["sample_height"],
                                            diameter=st["d_mean"], density=rho, normal_stress_pa=sigma)
    v = dst.shear_velocity_m_s if dst.shear_velocity_m_s is not None else v_from_i
    soil_note = _soil_note(cfg, balls)
    dampings = {round(cfg.materials.soil.damping, 9), round(cfg.materials.block.damping, 9),
                round(cfg.materials.clump.damping, 9)}
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    _copy_scripts(out, SCRIPTS["dst"])
    _copy_sample(sample, out)
    clumps = clumps_section(balls, out, variant=variant, skip=dst.skip_buried_members,
                            depth=dst.buried_depth_over_rmax, mpi=dst.mpi_ranks if mpi is None else int(mpi))
    spec = {
        "spec_version": SPEC_VERSION, "test": "dst", "variant": variant,
        "normal_stress_kpa": float(normal_stress_kpa), "normal_stress_pa": sigma,
        "sample": "sample.npz", "materials": mats,
        "materials_profile": materials_profile_label(cfg.materials) + classes_label
        + (f"; warning: {soil_note}" if soil_note else ""),
        "box": {"ring_segments": dst.ring_segments},
        "numerics": {
            "timestep_safety": dst.timestep_safety, "damping": max(dampings),
            "gravity": dst.gravity_m_s2, "servo_gain": dst.servo_gain,
            "servo_max_velocity": dst.servo_max_velocity_m_s,
            "servo_integral_gain": dst.servo_integral_gain,
            "stress_tolerance": dst.stress_tolerance,
            "consolidation_unbalanced": dst.consolidation_unbalanced,
            "max_consolidation_steps": dst.max_consolidation_steps,
            "shear_displacement": dst.shear_strain * st["box_diameter"],
            "shear_velocity": v, "shear_velocity_from_inertial": v_from_i,
            "inertial_number": dst.inertial_number,
            "record_interval": dst.record_interval_mm * 1e-3,
            "servo_interval_steps": dst.servo_interval_steps,
            "crack_interval_steps": dst.crack_interval_steps,
            "patch_interval_steps": dst.patch_interval_steps,
            "check_interval_steps": dst.check_interval_steps,
            "ke_limit_factor": dst.ke_limit_factor,
            "max_inertial_number": dst.quasi_static_inertial_limit,
            "max_unbalanced_force": dst.quasi_static_unbalanced_limit,
            "energy_check": False, "bare_loop_steps": 0, "timing_steps": 0,
            "timestep_rule": dst.timestep_rule,
        },
        "density_scaling": _density_scaling(dst, balls, variant, mats),
        "clumps": clumps,
        "output": {"rotation_snapshots_mm": list(dst.rotation_snapshots_mm),
                   "checkpoint_minutes": dst.checkpoint_minutes,
                   "checkpoint_interval_mm": dst.checkpoint_interval_mm, "vtk": dst.vtk},
        "threads": threads or dst.threads,
        "sample_stats": st,
        "provenance": provenance(cfg, sample=str(sample.resolve())),
    }
    warnings = _warnings(st["resolution_policy"], ([
        f"materials have different dampings {sorted(dampings)}; YADE's NewtonIntegrator has "
        f"one: using {max(dampings)}"] if len(dampings) > 1 else [])
        + ([f"materials: {soil_note}"] if soil_note else []) + class_notes)
    if warnings:
        spec["warnings"] = warnings
    contract.check_spec(spec)
    write_json(out / "spec.json", spec)
    # the run's cost before it runs (balls, time step, steps, wall time): printed by `run dst`
    # and the pipeline, compared with the actual run in the report (issue 18 item 1)
    from srmyade.run.estimate import estimate_run

    write_json(out / "estimate.json", estimate_run(out, threads=int(threads or dst.threads)))
    return out


def export_ucs(sample_dir: str | Path, out_dir: str | Path, *, cfg: Config, block: int | None = None,
               variant: str = "fractured", rate_m_s: float = 0.01, max_strain: float = 0.1,
               threads: int | None = None) -> Path:
    """Write a single-block compression run directory (Fig. 15b-d): one block between plates.

    Parameters
    ----------
    block : int, optional
        Block index (``ball_owner``); default the block with the most balls.
    variant : {"fractured", "intact"}
        Ball/bond set of the block.
    rate_m_s : float
        Top-plate speed (quasi-static when the block's inertial time is short).
    max_strain : float
        Stop at this axial strain of the block height (or at a 50 % post-peak force drop).
    """
    _check_common(variant, out_dir)
    if variant not in ("fractured", "intact"):
        raise InputError(f"ucs variant {variant!r}: use fractured or intact (a block of bonded balls)")
    if rate_m_s <= 0 or not 0 < max_strain < 1:
        raise InputError("rate_m_s must be > 0 and max_strain in (0, 1)")
    sample = find_sample(sample_dir)
    with np.load(sample, allow_pickle=False) as d:
        own = np.asarray(d["ball_owner"], int)
    blocks, counts = np.unique(own[own >= 0], return_counts=True)
    if not len(blocks):
        raise InputError(f"{sample} has no block balls: the UCS test needs a block")
    if block is None:
        block = int(blocks[np.argmax(counts)])
    elif block not in set(blocks.tolist()):
        raise InputError(f"block {block} not in {sample}: blocks are 0..{int(blocks.max())}")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    _copy_scripts(out, SCRIPTS["ucs"])
    _copy_sample(sample, out)
    dst = cfg.dst
    policy, mats, classes_label, class_notes = _policy_and_materials(_sample_meta(sample), cfg)
    spec = {
        "spec_version": SPEC_VERSION, "test": "ucs", "variant": variant, "block": int(block),
        "sample": "sample.npz", "materials_profile": materials_profile_label(cfg.materials) + classes_label,
        "materials": mats,
        "numerics": {"timestep_safety": dst.timestep_safety, "damping": cfg.materials.block.damping,
                     "gravity": 0.0, "rate": rate_m_s, "max_strain": max_strain,
                     "record_interval_steps": 50, "crack_interval_steps": dst.crack_interval_steps,
                     "patch_interval_steps": dst.patch_interval_steps, "post_peak_drop": 0.5,
                     "post_peak_hold_strain": 0.005},
        "threads": threads or dst.threads,
        "provenance": provenance(cfg, sample=str(sample.resolve()), resolution_policy=policy),
    }
    warnings = _warnings(policy, class_notes)
    if warnings:
        spec["warnings"] = warnings
    contract.check_spec(spec)
    write_json(out / "spec.json", spec)
    return out


def read_spec(run_dir: str | Path) -> dict:
    """``spec.json`` of a run directory (InputError if absent)."""
    p = Path(run_dir) / "spec.json"
    if not p.is_file():
        raise InputError(f"{p} not found: {run_dir} is not a run directory (export one with "
                         "`srmyade run dst SAMPLE_DIR --normal-stress-kpa S --out DIR --no-run`)")
    return json.loads(p.read_text())
