"""Typed configuration: presets, user overrides, validation with clear messages.

A configuration is a tree of frozen-free dataclasses. It is loaded from the
``paper`` preset (every number of Zhang et al. 2021), optionally overlaid by
another preset (``demo``) and by a user YAML file. Every key is checked once at
load: unknown keys, wrong types and out-of-range values raise
:class:`ConfigError` naming the dotted key and what is allowed.

Units are in the key names (``_mm``, ``_kpa``, ``_mpa``, ``_deg``...); the stage
functions receive SI values converted at their boundary.
"""
from __future__ import annotations

import copy
import dataclasses
import functools
import hashlib
import json
import math
import types
import typing
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

from srmyade.yade_scripts import srm_contract as contract

__all__ = [
    "ConfigError",
    "Config",
    "load_config",
    "load_preset_dict",
    "config_to_dict",
    "config_hash",
    "PRESETS",
    "calibration_overlay",
    "materials_profile_label",
]

PRESETS = ("paper", "demo")


class ConfigError(ValueError):
    """A configuration value is missing, of the wrong type, or out of range."""


def _rng(lo: float | None = None, hi: float | None = None, *, lo_open: bool = False,
         hi_open: bool = False, choices: tuple | None = None) -> dict:
    """Field metadata: allowed range (closed unless ``*_open``) or choices."""
    return {"lo": lo, "hi": hi, "lo_open": lo_open, "hi_open": hi_open, "choices": choices}


def f(default: Any = dataclasses.MISSING, *, lo=None, hi=None, lo_open=False, hi_open=False,
      choices=None, doc: str = ""):
    """Declare a config field with a range check and a one-line description."""
    meta = _rng(lo, hi, lo_open=lo_open, hi_open=hi_open, choices=choices)
    meta["doc"] = doc
    if isinstance(default, (list, dict)):
        d = copy.deepcopy(default)
        return field(default_factory=lambda: copy.deepcopy(d), metadata=meta)
    return field(default=default, metadata=meta)


# --------------------------------------------------------------------------- sections
@dataclass
class BoxConfig:
    diameter_mm: float = f(560.0, lo=0, lo_open=True, doc="inner diameter of the cylindrical shear box")
    height_mm: float = f(400.0, lo=0, lo_open=True, doc="height of the sample in the box")
    split_height_mm: float | None = f(None, lo=0, lo_open=True,
                                      doc="height of the ring split above the floor; default mid-height")
    ring_gap_mm: float = f(0.0, lo=0, doc="vertical gap between the rings (0: closed by flanges)")


@dataclass
class PhantomConfig:
    """The synthetic CT scan the demo segments when no scan is given (``srmyade.ct.make_phantom``)."""
    seed: int = f(2, lo=0, doc="phantom seed (2: five blocks, three fractures, one pressed pair)")
    n_blocks: int = f(5, lo=1, hi=200)
    size_range_mm: list[float] = f([18.0, 32.0], doc="block sizes of the phantom")
    fracture_min_block_mm: float = f(20.0, lo=0, doc="phantom blocks at least this big get fractures")


@dataclass
class CTConfig:
    scan: str | None = f(None, doc="path of a CT scan (TIFF stack, slice folder, .npy, raw+json); null: none")
    voxel_size_mm: list[float] | None = f(None, doc="voxel size Z Y X in mm when the scan has no metadata")
    median_size: int = f(3, lo=1, hi=15, doc="edge of the 3D median filter in voxels (odd)")
    threshold: float | None = f(None, doc="grey-level threshold; null: Otsu")
    min_block_size_mm: float = f(10.0, lo=0, doc="d_thr: particles smaller than this are matrix (paper 10 mm)")
    min_fracture_voxels: int = f(8, lo=1, doc="smallest fracture kept, in voxels")
    min_fracture_size_mm: float = f(0.8, lo=0, doc="smallest fracture kept (paper: 0.8 mm)")
    watershed_min_distance_mm: float = f(5.0, lo=0, lo_open=True,
                                         doc="minimum distance between watershed seeds")
    watershed_merge_ratio: float = f(0.8, lo=0, hi=1, lo_open=True,
                                     doc="merge watershed regions whose neck/peak distance ratio is at least this")
    local_threshold: bool = f(True, doc="refine each block at the half-way grey level of its edge (Otsu only)")
    mesh_presmooth_vox: float = f(0.5, lo=0, hi=3, doc="Gaussian sigma (voxels) on masks before marching cubes")
    roundness: bool = f(True, doc="compute roundness in blocks.csv (the costliest descriptor)")
    phantom: PhantomConfig = field(default_factory=PhantomConfig)
    remove_container: bool = f(True, doc="remove the PVC pipe / container ring touching the volume border")
    foam_max_fraction: float = f(0.5, lo=0, hi=1, doc="grey level below threshold*this is foam/air")
    smooth_iterations: int = f(0, lo=0, hi=100, doc="Taubin smoothing iterations on meshes")
    decimate_faces: int | None = f(None, lo=100, doc="decimate meshes to about this many faces; null: no")
    thin_fractures: bool = f(True, doc="add the Hessian dark-sheet test and partial-volume fracture measurement")
    fracture_sheet_depth: float = f(0.15, lo=0, lo_open=True,
                                    doc="Hessian sheet threshold, fraction of the rock/void contrast")


@dataclass
class MorphologyConfig:
    form_threshold: float = f(2.0 / 3.0, lo=0, hi=1, lo_open=True, doc="EI/FI limit of the form classes (2/3)")
    roundness_neighbourhood: float = f(0.1, lo=0, hi=1, lo_open=True,
                                       doc="curvature fitting radius as a fraction of r_ins")


@dataclass
class SHConfig:
    degree: int = f(25, lo=0, hi=200, doc="SH degree n of fits and generation (paper 25)")
    library: str = f("builtin:vcctl", doc="library.npz path, or builtin:vcctl (shipped NIST/VCCTL aggregates)")
    reconstruction_lmax: int | None = f(None, lo=1, doc="grid degree for reconstruction; null: 2*degree")
    degree_study_degrees: list[int] = f(list(range(1, 31)), doc="degrees of the Fig. 10 study")
    error_limits_pct: dict[str, float] = f({"EI": 5.0, "FI": 5.0, "Sp": 5.0, "R": 10.0},
                                           doc="degree-study error limits (paper 5/5/5/10 %)")


@dataclass
class Band:
    """Linear band  slope_low*D + icpt_low <= y <= slope_high*D + icpt_high (D in mm)."""
    slope_low: float = f(0.0)
    icpt_low: float = f(0.0)
    slope_high: float = f(0.0)
    icpt_high: float = f(1.0)


@dataclass
class BoundsConfig:
    la_over_D: list[float] = f([1.0, 2.0], doc="Eq. 1: D <= la <= 2D")
    lc_over_D: list[float] = f([0.4, 1.0], doc="Eq. 1: 0.4D <= lc <= D")
    sphericity: Band = field(default_factory=lambda: Band(-0.0006, 0.730, -0.0014, 0.984))
    roundness: Band = field(default_factory=lambda: Band(-0.00315, 0.489, -0.0039, 0.885))
    use_sphericity: bool = f(True, doc="check Eq. 3")
    use_roundness: bool = f(True, doc="check Eq. 6 (roundness is the costliest descriptor)")
    fit_from_library: bool = f(False, doc="fit the bands to the library instead of the paper's")


@dataclass
class GradationClass:
    d_min_mm: float = f(10.0, lo=0, lo_open=True)
    d_max_mm: float = f(20.0, lo=0, lo_open=True)
    vbp_pct: float = f(3.1, lo=0, hi=100, doc="volume of the class in % of the box volume")
    count: int | None = f(None, lo=0, doc="paper's block count of the class (fits the size law)")


@dataclass
class GenerationConfig:
    n_per_draw: int = f(2, lo=1, doc="N library blocks combined per candidate (Eq. 16)")
    dirichlet_alpha: float = f(1.0, lo=0, lo_open=True, doc="concentration of the Dirichlet weights")
    max_candidates_per_block: int = f(200, lo=1, doc="give up after this many rejected candidates in a row")
    grid_lmax: int = f(30, lo=4, doc="synthesis grid degree for candidate descriptors")
    gradation: list[GradationClass] = field(default_factory=lambda: [
        GradationClass(10.0, 20.0, 3.1, 3100), GradationClass(20.0, 40.0, 12.5, 702),
        GradationClass(40.0, 60.0, 14.4, 198), GradationClass(60.0, 80.0, 10.0, 85)])
    size_law: str = f("power", choices=("power", "uniform"), doc="within-class law of D")
    size_law_exponent: float = f(3.5, lo=-60, hi=60,
                                 doc="b of p(D) ~ D^-b for classes without a count (3.5: Fuller n=0.5)")
    precheck_margin: float = f(0.001, lo=0, hi=1,
                               doc="relative slack of the grid pre-check of Eqs. 1, 3 (round-off)")
    batch_size: int = f(32, lo=1, doc="accepted blocks per worker task (results do not depend on jobs)")
    pilot_candidates: int = f(300, lo=10, doc="grid-only candidates per class to measure V/D^3")
    rins_lmax: int = f(16, lo=4, doc="grid degree of the mesh for the inscribed sphere of roundness")
    jobs: int = f(2, lo=1, doc="worker processes")


@dataclass
class AmplitudeGaussian:
    """F = y0 + A * N(mu, sigma^2) on [lo, hi]  (Eqs. 7, 10, 11 with sqrt(2 pi) sigma)."""
    y0: float = f(0.0)
    A: float = f(1.0)
    mu: float = f(0.0)
    sigma: float = f(1.0, lo=0, lo_open=True)
    lo: float = f(0.0)
    hi: float = f(1.0)


@dataclass
class LinearBand:
    """a_low*x + b_low <= y <= a_high*x + b_high on the range [lo, hi]."""
    lo: float = f(0.0)
    hi: float = f(1.0)
    a_low: float = f(0.0)
    b_low: float = f(0.0)
    a_high: float = f(1.0)
    b_high: float = f(0.0)


@dataclass
class FractureConfig:
    enabled: bool = f(True)
    block_size_range_mm: list[float] = f([40.0, 80.0], doc="only blocks with D in this range get fractures")
    frequency_per_mm3: float = f(1e-4, lo=0, doc="Eq. 18: N_f = round(V * 1e-4 mm^-3)")
    lfa: AmplitudeGaussian = field(default_factory=lambda: AmplitudeGaussian(6.1, 228.1, 5.2, 1.5, 2.0, 16.0))
    lfb: LinearBand = field(default_factory=lambda: LinearBand(1.5, 12.0, 0.74, -4.88, 0.66, 2.98))
    lfc: LinearBand = field(default_factory=lambda: LinearBand(0.7, 8.0, 0.19, -0.44, 0.56, 0.74))
    theta: AmplitudeGaussian = field(default_factory=lambda: AmplitudeGaussian(26.8, -1441.5, 70.2, 22.7, 0.0, 180.0))
    gamma: AmplitudeGaussian = field(default_factory=lambda: AmplitudeGaussian(15.6, 575.3, 53.0, 15.3, 0.0, 180.0))
    max_placement_tries: int = f(200, lo=1, doc="redraws of a fracture position cutting the block surface")
    paper_fracture_ball_radius_mm: list[float] = f(
        [0.1, 0.15], doc="paper's fracture filler balls (not needed here: voids are geometric)")


@dataclass
class ResolutionClass:
    """Ball resolution of the blocks up to a size (one entry of ``block_balls.resolution_by_size``)."""
    d_max_mm: float | None = f(None, lo=0, lo_open=True, doc="blocks with D <= this (and above the "
                                                             "previous class's bound) use this class")
    rmax_over_D: float | None = f(None, lo=0, hi=0.5, lo_open=True,
                                  doc="r_max / D of the blocks of the class")


@dataclass
class BlockBallsConfig:
    rmax_over_D: float = f(0.05, lo=0, hi=0.5, lo_open=True,
                           doc="r_max = D/20 (paper: 10x smaller than the block radius); with "
                               "resolution_by_size, the blocks above its last bound")
    resolution_by_size: list[ResolutionClass] | None = f(
        None, doc="resolution policy by block size: classes by increasing d_max_mm, each with its "
                  "rmax_over_D (e.g. coarser small blocks); null or []: uniform rmax_over_D (the "
                  "paper's D/20). Recorded in sample.json and spec.json (docs/pack.md §1)")
    rmin_over_rmax: float = f(0.4, lo=0, hi=1, lo_open=True,
                              doc="r_min / r_max (not in the paper; 0.4 lets the surface layer reach "
                                  "solid fraction 0.65, docs/pack.md)")
    porosity: float = f(0.35, lo=0, hi=1, lo_open=True, hi_open=True, doc="porosity of the ball cluster (paper 0.35)")
    bond_gap_over_r: float = f(0.05, lo=0, doc="bond balls of one block whose gap < this * r_min")
    max_overlap_over_r: float = f(0.01, lo=0, doc="allowed ball overlap / smaller radius")
    fracture_void_rule: str = f("volume", choices=("touch", "centre", "volume"),
                                doc="balls a fracture cuboid removes: touch = every ball meeting it "
                                    "(~3x its volume), centre = centres inside it (~0.65x), volume "
                                    "= centres inside it grown to remove its volume on average")
    jobs: int = f(2, lo=1)


@dataclass
class SoilConfig:
    radius_mm: list[float] = f([4.8, 5.0], doc="soil ball radii (paper 4.8-5.0 mm)")
    target_porosity: float = f(0.38, lo=0, hi=1, lo_open=True, hi_open=True, doc="sample porosity (paper 0.38)")
    overlap_thresholds_pct: list[float] = f([10, 20, 30, 40, 50, 60, 70, 75, 80, 90],
                                            doc="O_i thresholds scanned (Fig. 13b)")
    paper_threshold_pct: float = f(75.0, lo=0, hi=100, doc="threshold the paper found (75 %)")
    protocol: str = f("compacted", choices=("relaxed", "paper", "compacted"),
                      doc="relaxed: Eq. 20 deletion at the threshold whose set relaxes overlap-free "
                          "(porosity >= what fits); paper: the paper's steps literally (Eq. 20 "
                          "deletion to the target on ball volumes, overlaps left, YADE balancing; "
                          "locked-in stress reported); compacted: frictionless soil grown in YADE to "
                          "full size under sample.compaction_stress_kpa, overlap-free (docs/pack.md)")


@dataclass
class SampleConfig:
    kind: str = f("srm", choices=("srm", "soil"),
                  doc="srm: blocks + soil (Sections 4.1-4.2); soil: soil balls only, a random dense "
                      "packing filling the whole box (the soil test of Section 4.3.1, docs/pack.md)")
    vbp_pct: float = f(40.0, lo=0, hi=100, lo_open=True, hi_open=True, doc="volumetric block proportion (paper 40 %)")
    placement: str = f("random", choices=("random", "column"), doc="block placement scheme")
    max_placement_tries: int = f(2000, lo=1)
    balance: bool = f(True, doc="YADE relaxation of the assembly")
    balance_max_iter: int = f(20000, lo=0)
    balance_unbalanced_force: float = f(0.05, lo=0, lo_open=True)
    balance_friction: float = f(0.3, lo=0, doc="ball friction coefficient of the YADE balancing")
    balance_damping: float = f(0.5, lo=0, hi=1, hi_open=True, doc="local damping of the balancing")
    balance_wall_segments: int = f(192, lo=8, doc="facets of the balancing cylinder wall")
    balance_check_every: int = f(200, lo=1, doc="steps between the balancing's rest checks")
    balance_timestep_safety: float = f(0.5, lo=0, hi=1, lo_open=True,
                                       doc="balancing time step / P-wave critical time step")
    balance_rest_displacement: float = f(1e-3, lo=0, lo_open=True,
                                         doc="at rest when no ball moved more than this x r_min")
    balance_skip_buried: bool = f(True, doc="leave the block balls buried inside their block out of the "
                                            "YADE balancing (rigid clumps: they touch nothing; docs/pack.md)")
    balance_buried_depth: float = f(0.5, lo=0, lo_open=True,
                                    doc="a block ball is buried when its surface lies deeper than this x "
                                        "the block's largest ball radius below the block's surface")
    balance_timestep: str = f("pwave", choices=("pwave", "stiffness"),
                              doc="time step of the YADE balancing: pwave = balance_timestep_safety x the "
                                  "P-wave step of the smallest ball (clump members included); stiffness = "
                                  "YADE's GlobalStiffnessTimeStepper (each body's mass and contact "
                                  "stiffness: a rigid clump's small balls no longer set it; docs/pack.md)")
    balance_checkpoint_minutes: float | None = f(30.0, lo=0, lo_open=True,
                                                 doc="wall minutes between checkpoints of the YADE balancing "
                                                     "(a re-run of the build resumes from the last; null = none)")
    balance_wall_minutes: float | None = f(None, lo=0,
                                           doc="wall budget of one YADE balancing run: at the first check past "
                                               "it the run checkpoints and stops; run the build again to resume "
                                               "(a cluster's job limit; null = none)")
    max_overlap: float = f(0.02, lo=0, hi=1, lo_open=True,
                           doc="largest ball overlap left after balancing (x smaller radius)")
    relax_max_iter: int = f(20000, lo=1, doc="step limit of one geometric overlap relaxation")
    relax_moving: str = f("overlapping", choices=("all", "overlapping"),
                          doc="which soil balls a geometric relaxation moves: all; overlapping = those "
                              "overlapping anything and their neighbours, the rest held fixed (same "
                              "tolerance, cost of the moving balls only; docs/pack.md §7)")
    relax_skin: float = f(3.0, lo=0, lo_open=True,
                          doc="neighbour-list skin of a geometric relaxation, x the smallest ball radius: "
                              "for speed (fewer list rebuilds, longer lists); it changes the order of "
                              "the force sums, so a stalled relaxation may end in another local minimum; "
                              "0.3 made the recorded samples")
    compaction_stress_kpa: float = f(5.0, lo=0, lo_open=True,
                                     doc="compacted: soil growth waits while the packing's mean "
                                         "stress is above this (a low confining stress)")
    compaction_start_scale: float = f(0.85, lo=0.3, hi=1, lo_open=True,
                                      doc="compacted: soil radii start at this x their size (the "
                                          "geometric relaxation makes that start overlap-free)")
    compaction_growth_rate: float = f(0.002, lo=0, hi=0.1, lo_open=True,
                                      doc="compacted: relative radius growth per balance_check_every steps")
    compaction_patience: int = f(30, lo=1, doc="compacted: checks without growth = jammed")
    compaction_max_iter: int = f(200000, lo=1, doc="compacted: step limit of the growth")
    compaction_check_advice: bool = f(True, doc="compacted: on a jam, build the advised targets until one "
                                                "compacts (up to 4 more compactions); false: report the "
                                                "lowest porosity and an unchecked advice (paper-scale boxes)")


@dataclass
class Material:
    density_kg_m3: float = f(2500.0, lo=0, lo_open=True)
    damping: float = f(0.2, lo=0, hi=1, hi_open=True)
    young_mpa: float = f(110.0, lo=0, lo_open=True, doc="PFC linear contact modulus E*")
    poisson: float = f(0.5, lo=0, lo_open=True, doc="Table 3 'Poisson's ratio' (read as ks/kn, see docs)")
    friction: float = f(0.65, lo=0)
    rolling: float = f(0.0, lo=0, doc="rolling resistance coefficient mu_r")
    bond_tensile_mpa: float = f(0.0, lo=0)
    bond_shear_mpa: float = f(0.0, lo=0)


@dataclass
class BondLawConfig:
    friction_while_bonded: bool = f(False, doc="YADE's Fn tan(phi) term in an intact bond's shear "
                                               "strength (PFC's parallel bond has none: false)")
    moment_strength: bool = f(True, doc="parallel-bond moment stiffnesses and the moment terms "
                                        "of its failure criterion (checked by the bond tracker)")
    moment_factor: float = f(1.0, lo=0, hi=1, doc="PFC's moment-contribution factor beta")
    radius_multiplier: float = f(1.0, lo=0, lo_open=True, doc="PFC's bond radius multiplier lambda")
    pair_stiffness: str = f("pfc", choices=contract.PAIR_STIFFNESS,
                            doc="kn of unequal balls: pfc = pi E* r_min^2 / (R1 + R2) (Table 3's "
                                "meaning); yade = YADE's 2 E R1 R2 / (R1 + R2)")


CALIBRATED_SECTIONS = ("block", "soil")


@dataclass
class MaterialsConfig:
    profile: str = f("calibrated", choices=("table3", "calibrated"),
                     doc="which micro-parameters: table3 = the paper's PFC numbers mapped to YADE, "
                         "not calibrated for YADE's laws; calibrated = the block and soil sections "
                         "read from calibration files (recorded in spec.json, summary.json, report)")
    calibration_block: str | None = f(None, doc="block_calibration.yaml of `srmyade calibrate block` "
                                                "(null: the one shipped with srmyade)")
    calibration_block_by_resolution: list[str] | None = f(
        None, doc="more block_calibration.yaml files, each made at another r_max / D (`srmyade "
                  "calibrate block` with calibrate_block.rmax_over_D): the blocks of a "
                  "block_balls.resolution_by_size class at that resolution take its bond strengths "
                  "(null: the ones shipped, presets/calibrated_block_d15.yaml; []: none)")
    calibration_soil: str | None = f(None, doc="soil_calibration.yaml of `srmyade calibrate soil` "
                                               "(null: the one shipped, if any; else Table 3's soil)")
    bond_law: BondLawConfig = field(default_factory=BondLawConfig)
    calibration_overrides: list[str] = f([], doc="set at load: calibrated keys the config itself "
                                                 "sets (they win over the calibration file)")
    calibration_not_applied: list[str] = f([], doc="set at load: shipped calibrations that do not "
                                                   "hold for this config and why (another soil "
                                                   "radius): their section keeps Table 3")
    soil: Material = field(default_factory=lambda: Material(1850.0, 0.2, 10.0, 0.5, 0.5, 0.05))
    block: Material = field(default_factory=lambda: Material(2500.0, 0.2, 110.0, 0.5, 0.65, 0.0, 1.5, 1.5))
    soil_block: Material = field(default_factory=lambda: Material(2500.0, 0.2, 110.0, 0.5, 0.65, 0.10))
    clump: Material = field(default_factory=lambda: Material(2500.0, 0.2, 110.0, 0.5, 0.65, 0.10))
    wall_young_mpa: float = f(1e6, lo=0, lo_open=True)
    wall_friction: float = f(0.0, lo=0, doc="box wall friction (smooth walls)")


@dataclass
class DSTConfig:
    normal_stresses_kpa: list[float] = f([100.0, 200.0, 300.0, 400.0, 500.0])
    variants: list[str] = f(["fractured", "intact", "unbreakable"])
    shear_strain: float = f(0.10, lo=0, hi=1, lo_open=True, doc="10 % shear strain = 56 mm in the paper box")
    lab_rate_mm_s: float = f(0.1, lo=0, lo_open=True, doc="laboratory shear rate (too slow for DEM)")
    inertial_number: float = f(1e-3, lo=0, lo_open=True, doc="target inertial number of shearing")
    shear_velocity_m_s: float | None = f(None, lo=0, lo_open=True, doc="override the velocity from I")
    timestep_safety: float = f(0.5, lo=0, lo_open=True, doc="dt = this * critical time step")
    timestep_rule: str = f("pwave", choices=("pwave", "stiffness"),
                           doc="DST time step: pwave = timestep_safety x the P-wave step of the smallest "
                               "ball (clump members included); stiffness = YADE's GlobalStiffnessTimeStepper "
                               "(each body's mass and contacts: a rigid clump is one body), capped at a "
                               "contact-free soil ball's step (docs/yade.md; not with density_scaling or MPI)")
    skip_buried_members: bool = f(True, doc="unbreakable: leave out the clump members buried inside their block "
                                            "(six or more unbounded stand-in spheres keep each clump's mass, centre "
                                            "of mass and inertia tensor; docs/yade.md, rigid clumps; not under MPI)")
    buried_depth_over_rmax: float = f(0.5, lo=0, lo_open=True,
                                      doc="a member is buried deeper than this x its block's largest ball radius "
                                          "below the block's surface (srmyade.pack.shell)")
    servo_gain: float = f(0.5, lo=0, lo_open=True)
    stress_tolerance: float = f(0.02, lo=0, lo_open=True, doc="servo band during shear (+-2 %)")
    consolidation_unbalanced: float = f(0.02, lo=0, lo_open=True)
    record_interval_mm: float = f(0.5, lo=0, lo_open=True)
    rotation_snapshots_mm: list[float] = f([], doc="shear displacements with particle rotations written")
    checkpoint_minutes: float = f(10.0, lo=0, lo_open=True)
    vtk: bool = f(False, doc="write VTK snapshots")
    jobs: int = f(1, lo=1, doc="DST runs in parallel")
    threads: int = f(2, lo=1, doc="yade -j per run")
    mpi_ranks: int = f(0, lo=0, doc="MPI worker ranks of one DST (mpiexec -n N+1 yade; 0 = serial)")
    timeout_s: float | None = f(None, lo=0, lo_open=True)
    servo_interval_steps: int = f(5, lo=1, doc="steps between top-plate servo updates")
    servo_max_velocity_m_s: float = f(1.0, lo=0, lo_open=True, doc="top-plate speed limit")
    servo_integral_gain: float = f(0.05, lo=0, doc="servo integral gain per update (0: proportional only)")
    crack_interval_steps: int = f(20, lo=1, doc="steps between bond-tracker checks (crack type accuracy)")
    patch_interval_steps: int = f(100, lo=1, doc="steps between soil-block contact patching scans")
    check_interval_steps: int = f(100, lo=1, doc="steps between divergence / balance checks")
    max_consolidation_steps: int = f(200000, lo=1, doc="give up balancing the consolidation after this")
    checkpoint_interval_mm: float | None = f(None, lo=0, lo_open=True,
                                             doc="also checkpoint every this many mm of shear")
    gravity_m_s2: float = f(9.81, lo=0)
    ring_segments: int = f(48, lo=8, doc="facets around each shear ring")
    density_scaling: bool = f(False, doc="YADE density scaling (GlobalStiffnessTimeStepper)")
    density_scaling_factor: float = f(4.0, lo=1, doc="target time step / unscaled time step")
    density_scaling_interval_steps: int = f(50, lo=1, doc="steps between density-scaling updates")
    ke_limit_factor: float = f(1.0, lo=0, lo_open=True,
                               doc="diverged when kinetic energy > this * sigma_n * A * r_mean")
    quasi_static_inertial_limit: float = f(5e-3, lo=0, lo_open=True, doc="warn above this I")
    quasi_static_unbalanced_limit: float = f(0.1, lo=0, lo_open=True,
                                             doc="warn when the median unbalanced force exceeds this")


@dataclass
class PostConfig:
    """Post-processing choices (docs/post.md)."""
    residual_fraction: float = f(0.10, lo=0, hi=1, lo_open=True,
                                 doc="residual stress = mean over this last fraction of the displacement")
    confidence: float = f(0.95, lo=0, hi=1, lo_open=True, hi_open=True,
                          doc="confidence level of the Mohr-Coulomb c and phi intervals (t-distribution)")
    band_median_factor: float = f(3.0, lo=0, lo_open=True,
                                  doc="band: |rotation| threshold = this x median |rotation| of the section")
    band_bin_mm: float | None = f(None, lo=0, lo_open=True,
                                  doc="band: z-bin height; null: the median ball diameter of the section")
    dpi: int = f(150, lo=50, hi=600, doc="resolution of the PNG figures")


@dataclass
class CalibrateBlockConfig:
    """``srmyade calibrate block`` (Section 4.3.2, Fig. 15b-d; docs/calibration.md)."""
    size_mm: float = f(64.0, lo=0, lo_open=True, doc="D of the crushed block (the paper's 64 mm)")
    library: str = f("builtin:vcctl", doc="library of the default block shape")
    entry: int = f(0, lo=0, doc="library entry of the default block shape")
    variant: str = f("intact", choices=("intact", "fractured"),
                     doc="variant whose point-load UCS is matched to the shale's UCS")
    seeds: list[int] = f([1, 2, 3], doc="ball-model seeds averaged per evaluation (>= 3)")
    statistic: str = f("mean", choices=("mean", "median"),
                       doc="UCS_eq over the seeds matched to the target: mean, or median where some "
                           "ball models do not fail before max_strain (coarse blocks, "
                           "docs/calibration.md)")
    rmax_over_D: float | None = f(None, lo=0, hi=0.5, lo_open=True,
                                  doc="resolution (null: block_balls.rmax_over_D)")
    rate_m_s: float = f(0.05, lo=0, lo_open=True, doc="platen speed (quasi-static: see docs)")
    max_strain: float = f(0.3, lo=0, hi=1, lo_open=True, hi_open=True, doc="stop of each test")
    point_load_k: float = f(22.0, lo=0, lo_open=True, doc="UCS = k Is(50) (ISRM 1985)")
    point_load_k_band: list[float] = f([20.0, 25.0], doc="k range reported beside k")
    tolerance: float = f(0.10, lo=0, lo_open=True, doc="accept |UCS_eq / target - 1| <= this")
    search_tolerance: float = f(0.03, lo=0, lo_open=True, doc="stop the search within this")
    strength_range_mpa: list[float] = f([0.05, 200.0], doc="bond strengths the search may try")
    max_evaluations: int = f(6, lo=1, doc="bond strengths evaluated at most")
    n_fractures: int | None = f(None, lo=0, doc="fractures of the fractured curve (null: Eq. 18)")
    rate_check: bool = f(True, doc="repeat the calibrated test at half the rate")
    quick_rmax_over_D: float = f(0.0625, lo=0, hi=0.5, lo_open=True, doc="--quick resolution")
    quick_max_evaluations: int = f(3, lo=1, doc="--quick evaluation budget (one seed)")


@dataclass
class CalibrateSoilConfig:
    """``srmyade calibrate soil`` (docs/calibration.md, Soil): soil-only DSTs, friction and
    E* (or rolling resistance) tuned to the lab's c and phi (targets: ``paper.soil_lab_*``).
    The defaults are those of the shipped calibration (presets/calibrated_soil.yaml)."""
    box_diameter_mm: float = f(220.5, lo=0, lo_open=True,
                               doc="calibration box diameter (220.5 mm = 22.5 soil-ball diameters)")
    height_over_diameter: float = f(0.714, lo=0.1, hi=2.0,
                                    doc="sample height / box diameter (paper 400/560 = 0.714)")
    seeds: list[int] = f([1, 2], doc="soil-only samples (seeds) per box; every DST runs on each")
    friction_range: list[float] = f([0.1, 1.2], doc="soil friction coefficients the tuner may try")
    rolling_range: list[float] = f([0.0, 0.3], doc="soil rolling-resistance coefficients it may try")
    initial_step: list[float] = f([0.15, 0.05],
                                  doc="first finite-difference steps in friction and rolling")
    second_parameter: str = f("young_mpa", doc="tuned with the friction: rolling (the rolling-"
                              "resistance coefficient) or young_mpa (the soil contact modulus E*, "
                              "docs/calibration.md: it moves c against phi)")
    young_range_mpa: list[float] = f([5.0, 100.0], doc="soil moduli E* (MPa) it may try "
                                     "(second_parameter young_mpa)")
    young_step_mpa: float = f(2.5, lo=0, lo_open=True,
                              doc="first finite-difference step in E* (MPa)")
    trust_radius: float = f(0.5, lo=0, hi=1, lo_open=True,
                            doc="largest step per iteration, fraction of each parameter range")
    max_evaluations: int = f(8, lo=1, doc="parameter sets evaluated at most (each = one envelope)")
    cohesion_tol_kpa: float = f(3.0, lo=0, lo_open=True, doc="accept |c - target| <= this")
    friction_tol_deg: float = f(1.5, lo=0, lo_open=True, doc="accept |phi - target| <= this")
    record_interval_mm: float = f(0.2, lo=0, lo_open=True,
                                  doc="DST record spacing (fine enough to find the peak)")
    quick_box_diameter_mm: float = f(98.0, lo=0, lo_open=True,
                                     doc="--quick: box diameter (98 mm = 10 soil-ball diameters)")
    quick_normal_stresses_kpa: list[float] = f([100.0, 300.0, 500.0], doc="--quick: normal stresses")
    quick_max_evaluations: int = f(8, lo=1, doc="--quick: parameter sets evaluated at most")
    workers: int = f(2, lo=1, doc="DSTs run at once (each yade -j1); 2 on this 2-core machine")
    verify_box_diameter_mm: float | None = f(333.2, lo=0, lo_open=True,
                                             doc="after the tuning, run the best set on this wider "
                                                 "box (same seeds and stresses; >= 1.5x the "
                                                 "calibration box) and record it as "
                                                 "`verification`; null: no verification")
    verify_seeds: list[int] | None = f(None, doc="seeds of the verification box (null: the "
                                       "calibration's seeds; --quick: its one seed)")
    quick_verify_box_diameter_mm: float | None = f(None, lo=0, lo_open=True,
                                                   doc="--quick: verification box (null: none)")


@dataclass
class PaperReference:
    """Numbers of the paper used for comparison only."""
    soil_dem_cohesion_kpa: float = f(21.4)
    soil_dem_friction_deg: float = f(29.6)
    soil_lab_cohesion_kpa: float = f(20.8)
    soil_lab_friction_deg: float = f(29.6)
    n_blocks: int = f(4085)
    n_fractures: int = f(2335)
    soil_dst_balls: int = f(78000)
    block_ucs_mpa: list[float] = f([4.3, 1.5], doc="UCS mean and spread of the shale")
    block_dry_density_g_cm3: float = f(1.577)
    block_specific_gravity: float = f(2.902)
    block_porosity_pct: float = f(36.5)
    ct_voxel_size_mm: list[float] = f([0.6, 0.45, 0.45], doc="Z Y X of the paper's scans")
    ct_pipe_diameter_mm: float = f(145.0)
    ct_pipe_height_mm: float = f(285.0)
    ucs_block_D_mm: float = f(64.0)
    ucs_rate_mm_s: float = f(0.002)
    band_thickness_mm: list[float] = f([9.8, 13.2], doc="localisation band at points B and C")
    sh_degree: int = f(25)


@dataclass
class Config:
    name: str = f("paper")
    seed: int = f(20210001, lo=0)
    box: BoxConfig = field(default_factory=BoxConfig)
    ct: CTConfig = field(default_factory=CTConfig)
    morphology: MorphologyConfig = field(default_factory=MorphologyConfig)
    sh: SHConfig = field(default_factory=SHConfig)
    bounds: BoundsConfig = field(default_factory=BoundsConfig)
    generation: GenerationConfig = field(default_factory=GenerationConfig)
    fractures: FractureConfig = field(default_factory=FractureConfig)
    block_balls: BlockBallsConfig = field(default_factory=BlockBallsConfig)
    soil: SoilConfig = field(default_factory=SoilConfig)
    sample: SampleConfig = field(default_factory=SampleConfig)
    materials: MaterialsConfig = field(default_factory=MaterialsConfig)
    dst: DSTConfig = field(default_factory=DSTConfig)
    post: PostConfig = field(default_factory=PostConfig)
    calibrate_soil: CalibrateSoilConfig = field(default_factory=CalibrateSoilConfig)
    calibrate_block: CalibrateBlockConfig = field(default_factory=CalibrateBlockConfig)
    paper: PaperReference = field(default_factory=PaperReference)

    @property
    def split_height_mm(self) -> float:
        """Height of the ring split (mid-height unless given)."""
        b = self.box
        return b.split_height_mm if b.split_height_mm is not None else 0.5 * b.height_mm

    @property
    def shear_displacement_mm(self) -> float:
        """Total shear displacement: shear strain times the box diameter (56 mm for the paper)."""
        return self.dst.shear_strain * self.box.diameter_mm


VARIANTS = contract.VARIANTS  # one definition, shared with the YADE scripts


# --------------------------------------------------------------------------- building
def _type_name(tp: Any) -> str:
    return getattr(tp, "__name__", str(tp))


def _check_range(key: str, value: float, meta: dict) -> None:
    if value is None:
        return
    choices = meta.get("choices")
    if choices is not None and value not in choices:
        raise ConfigError(f"{key} = {value!r}: must be one of {', '.join(map(str, choices))}")
    lo, hi = meta.get("lo"), meta.get("hi")
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return
    if isinstance(value, float) and not math.isfinite(value):
        raise ConfigError(f"{key} = {value!r}: must be a finite number")
    if lo is not None and (value < lo or (meta.get("lo_open") and value == lo)):
        op = ">" if meta.get("lo_open") else ">="
        rng = f"{op} {lo}" + (f" and {'<' if meta.get('hi_open') else '<='} {hi}" if hi is not None else "")
        raise ConfigError(f"{key} = {value!r}: must be {rng}")
    if hi is not None and (value > hi or (meta.get("hi_open") and value == hi)):
        op = "<" if meta.get("hi_open") else "<="
        rng = (f"{'>' if meta.get('lo_open') else '>='} {lo} and " if lo is not None else "") + f"{op} {hi}"
        raise ConfigError(f"{key} = {value!r}: must be {rng}")


def _coerce(key: str, tp: Any, value: Any, meta: dict) -> Any:
    """Check ``value`` against the annotation ``tp``; build nested dataclasses."""
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = typing.get_args(tp)
        if value is None:
            if type(None) in args:
                return None
            raise ConfigError(f"{key}: must not be null")
        last: ConfigError | None = None
        for a in args:
            if a is type(None):
                continue
            try:
                return _coerce(key, a, value, meta)
            except ConfigError as exc:
                last = exc
        raise last if last else ConfigError(f"{key}: bad value {value!r}")
    if dataclasses.is_dataclass(tp):
        if isinstance(value, tp):
            value = dataclasses.asdict(value)
        if not isinstance(value, dict):
            raise ConfigError(f"{key}: must be a mapping of {_type_name(tp)} fields, got {value!r}")
        return _build(tp, value, key)
    if origin is list:
        (item_tp,) = typing.get_args(tp)
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{key} = {value!r}: must be a list")
        item_meta = {k: v for k, v in meta.items() if k != "choices"}
        return [_coerce(f"{key}[{i}]", item_tp, v, item_meta) for i, v in enumerate(value)]
    if origin is dict:
        ktp, vtp = typing.get_args(tp)
        if not isinstance(value, dict):
            raise ConfigError(f"{key} = {value!r}: must be a mapping")
        return {str(k): _coerce(f"{key}.{k}", vtp, v, {}) for k, v in value.items()}
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{key} = {value!r}: must be true or false")
        return value
    if tp is int:
        if isinstance(value, bool) or not (isinstance(value, int) or
                                           (isinstance(value, float) and value.is_integer())):
            raise ConfigError(f"{key} = {value!r}: must be an integer")
        value = int(value)
    elif tp is float:
        if isinstance(value, str):  # YAML 1.1 reads "1.0e6" (no exponent sign) as a string
            try:
                value = float(value)
            except ValueError:
                pass
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{key} = {value!r}: must be a number")
        value = float(value)
    elif tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{key} = {value!r}: must be a string")
    _check_range(key, value, meta)
    return value


def _build(cls: type, data: dict, prefix: str = "") -> Any:
    hints = typing.get_type_hints(cls)
    fields = {fl.name: fl for fl in dataclasses.fields(cls)}
    unknown = sorted(set(data) - set(fields))
    if unknown:
        where = prefix or "top level"
        raise ConfigError(f"unknown key {prefix + '.' if prefix else ''}{unknown[0]} in {where}; "
                          f"allowed: {', '.join(sorted(fields))}")
    kwargs = {}
    for name, fl in fields.items():
        key = f"{prefix}.{name}" if prefix else name
        if name in data:
            kwargs[name] = _coerce(key, hints[name], data[name], dict(fl.metadata))
        else:
            default = (fl.default_factory() if fl.default_factory is not dataclasses.MISSING
                       else fl.default)
            kwargs[name] = _coerce(key, hints[name], default, dict(fl.metadata)) \
                if dataclasses.is_dataclass(default) else default
    obj = cls(**kwargs)
    _cross_check(obj, prefix)
    return obj


def _pair(key: str, v: list[float] | None, positive: bool = True) -> None:
    if v is None:
        return
    if len(v) != 2:
        raise ConfigError(f"{key} = {v}: must be a pair [low, high]")
    if v[0] > v[1]:
        raise ConfigError(f"{key} = {v}: low must not exceed high")
    if positive and v[0] <= 0:
        raise ConfigError(f"{key} = {v}: values must be > 0")


def _check_resolution_classes(key: str, classes: list[ResolutionClass]) -> None:
    """The classes of a resolution policy must be listed by strictly increasing ``d_max_mm``."""
    for i, c in enumerate(classes):
        for name in ("d_max_mm", "rmax_over_D"):
            if getattr(c, name) is None:
                raise ConfigError(f"{key}[{i}].{name}: missing; each class needs d_max_mm and "
                                  "rmax_over_D (e.g. {d_max_mm: 20, rmax_over_D: 0.1})")
    for i in range(1, len(classes)):
        prev, cur = classes[i - 1].d_max_mm, classes[i].d_max_mm
        if cur <= prev:
            raise ConfigError(f"{key}[{i}].d_max_mm = {cur}: must be > {key}[{i - 1}].d_max_mm "
                              f"({prev}); list the classes by increasing upper size")


def _cross_check(obj: Any, prefix: str) -> None:
    """Checks that involve more than one field of a section."""
    p = (prefix + ".") if prefix else ""
    if isinstance(obj, BoxConfig):
        if obj.split_height_mm is not None and obj.split_height_mm >= obj.height_mm:
            raise ConfigError(f"{p}split_height_mm = {obj.split_height_mm}: must be < height_mm "
                              f"({obj.height_mm})")
    elif isinstance(obj, CTConfig):
        if obj.voxel_size_mm is not None:
            if len(obj.voxel_size_mm) != 3 or min(obj.voxel_size_mm) <= 0:
                raise ConfigError(f"{p}voxel_size_mm = {obj.voxel_size_mm}: must be three sizes "
                                  "Z Y X in mm, each > 0")
        if obj.median_size % 2 == 0:
            raise ConfigError(f"{p}median_size = {obj.median_size}: must be odd")
    elif isinstance(obj, BlockBallsConfig):
        _check_resolution_classes(p + "resolution_by_size", obj.resolution_by_size or [])
    elif isinstance(obj, GradationClass):
        if obj.d_min_mm >= obj.d_max_mm:
            raise ConfigError(f"{p}d_min_mm = {obj.d_min_mm}: must be < d_max_mm ({obj.d_max_mm})")
    elif isinstance(obj, GenerationConfig):
        tot = sum(c.vbp_pct for c in obj.gradation)
        if not obj.gradation:
            raise ConfigError(f"{p}gradation: needs at least one size class")
        if tot >= 100:
            raise ConfigError(f"{p}gradation: class volumes add up to {tot:.1f} % of the box; must be < 100 %")
    elif isinstance(obj, BoundsConfig):
        _pair(p + "la_over_D", obj.la_over_D)
        _pair(p + "lc_over_D", obj.lc_over_D)
    elif isinstance(obj, FractureConfig):
        _pair(p + "block_size_range_mm", obj.block_size_range_mm)
        for nm in ("lfa", "theta", "gamma"):
            g = getattr(obj, nm)
            if g.lo >= g.hi:
                raise ConfigError(f"{p}{nm}.lo = {g.lo}: must be < {nm}.hi ({g.hi})")
        for nm in ("lfb", "lfc"):
            g = getattr(obj, nm)
            if g.lo >= g.hi or g.lo < 0:
                raise ConfigError(f"{p}{nm}: range [{g.lo}, {g.hi}] must satisfy 0 <= lo < hi")
    elif isinstance(obj, SoilConfig):
        _pair(p + "radius_mm", obj.radius_mm)
        for i, t in enumerate(obj.overlap_thresholds_pct):
            if not 0 <= t <= 100:
                raise ConfigError(f"{p}overlap_thresholds_pct[{i}] = {t}: must be in [0, 100]")
    elif isinstance(obj, DSTConfig):
        if not obj.normal_stresses_kpa:
            raise ConfigError(f"{p}normal_stresses_kpa: needs at least one stress")
        for i, s in enumerate(obj.normal_stresses_kpa):
            if s <= 0:
                raise ConfigError(f"{p}normal_stresses_kpa[{i}] = {s}: must be > 0 kPa")
        for i, v in enumerate(obj.variants):
            if v not in VARIANTS:
                raise ConfigError(f"{p}variants[{i}] = {v!r}: must be one of {', '.join(VARIANTS)}")
    elif isinstance(obj, CalibrateSoilConfig):
        _pair(p + "friction_range", obj.friction_range, positive=False)
        _pair(p + "rolling_range", obj.rolling_range, positive=False)
        if min(obj.friction_range + obj.rolling_range) < 0:
            raise ConfigError(f"{p}friction_range / rolling_range: coefficients must be >= 0")
        if obj.second_parameter not in ("rolling", "young_mpa"):
            raise ConfigError(f"{p}second_parameter = {obj.second_parameter!r}: must be rolling "
                              "or young_mpa")
        _pair(p + "young_range_mpa", obj.young_range_mpa, positive=True)
        if len(obj.initial_step) != 2 or min(obj.initial_step) <= 0:
            raise ConfigError(f"{p}initial_step = {obj.initial_step}: must be two steps > 0 "
                              "[friction, rolling]")
        if not obj.seeds:
            raise ConfigError(f"{p}seeds: needs at least one sample seed")
        if not obj.quick_normal_stresses_kpa or min(obj.quick_normal_stresses_kpa) <= 0:
            raise ConfigError(f"{p}quick_normal_stresses_kpa: needs stresses > 0 kPa")
    elif isinstance(obj, Material):
        if obj.poisson > 10:
            raise ConfigError(f"{p}poisson = {obj.poisson}: ks/kn above 10 is not physical")


# --------------------------------------------------------------------------- loading
def _deep_merge(base: dict, over: dict) -> dict:
    out = copy.deepcopy(base)
    for k, v in (over or {}).items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = _deep_merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def load_preset_dict(name: str) -> dict:
    """Return the raw mapping of a shipped preset (``paper`` or ``demo``), merged over its base."""
    if name not in PRESETS:
        raise ConfigError(f"unknown preset {name!r}; available: {', '.join(PRESETS)}")
    text = resources.files("srmyade.presets").joinpath(f"{name}.yaml").read_text()
    data = yaml.safe_load(text) or {}
    base = data.pop("base", None)
    if base:
        data = _deep_merge(load_preset_dict(base), data)
    return data


def _read_yaml(path: Path) -> dict:
    """The mapping in a YAML file (a fresh copy; parsed once per distinct content: the
    calibration files are read by the overlay, the radius check and the label of every config)."""
    try:
        text = Path(path).read_text()
    except FileNotFoundError:
        raise ConfigError(f"config file {path} not found") from None
    return copy.deepcopy(_parse_yaml(text, str(path)))


@functools.lru_cache(maxsize=64)
def _parse_yaml(text: str, path: str) -> dict:
    """The mapping in ``text`` (keyed by the contents: a rewritten file is parsed again)."""
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError(f"config file {path} is not valid YAML: {exc}") from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(f"config file {path}: top level must be a mapping of sections")
    return data


def load_config(source: str | Path | dict | None = None, *, preset: str | None = None,
                overrides: dict | None = None) -> Config:
    """Load and validate a configuration.

    Parameters
    ----------
    source : str, Path, dict or None
        A YAML file, a mapping, a preset name (``"paper"``, ``"demo"``), or None for the paper preset.
        A file or mapping may name its base preset with ``base: demo``; otherwise it overrides
        ``paper``.
    preset : str, optional
        Base preset when ``source`` does not name one.
    overrides : dict, optional
        Last overlay (e.g. from command-line options).

    Returns
    -------
    Config

    Raises
    ------
    ConfigError
        On unknown keys, wrong types or out-of-range values; the message names the dotted key.

    Examples
    --------
    >>> cfg = load_config("paper")
    >>> cfg.box.diameter_mm
    560.0
    """
    if isinstance(source, str) and source in PRESETS:
        preset, source = source, None
    if isinstance(source, (str, Path)):
        user = _read_yaml(Path(source))
    else:
        user = copy.deepcopy(source) if source else {}
    base_name = user.pop("base", None) or preset or "paper"
    preset_data = load_preset_dict(base_name)
    layers = [user] + ([overrides] if overrides else [])
    data = preset_data
    for layer in layers:
        data = _deep_merge(data, layer)
    overlay = calibration_overlay(data)
    notes = (overlay.get("materials") or {}).pop("calibration_not_applied", [])
    if overlay.get("materials"):  # calibration over the preset, the config's own keys over it
        data = _deep_merge(preset_data, overlay)
        for layer in layers:
            data = _deep_merge(data, layer)
    # set at load only (a config dump read back does not carry stale ones)
    applied = (overlay.get("materials") or {}).items()
    data.setdefault("materials", {})["calibration_overrides"] = sorted(
        f"materials.{sec}.{k}" for layer in layers for sec, keys in applied
        for k in ((layer.get("materials") or {}).get(sec) or {}) if k in keys)
    data["materials"]["calibration_not_applied"] = list(notes)
    cfg = _build(Config, data)
    if cfg.materials.profile == "calibrated" and cfg.materials.calibration_block_by_resolution:
        from srmyade.pack.resolution import resolution_calibrations

        resolution_calibrations(cfg.materials)  # a bad file named at load, not after a build
    return cfg


SHIPPED_CALIBRATION = {"block": "calibrated_block.yaml", "soil": "calibrated_soil.yaml"}
# block calibrations at the coarser resolutions of a resolution policy (docs/calibration.md)
SHIPPED_BLOCK_BY_RESOLUTION = ("calibrated_block_d15.yaml",)
# what a calibration file may set, per section
_CALIBRATION_KEYS = {"block": ("block", "bond_law"), "soil": ("soil",)}


def calibration_file(section: str, path: str | None) -> Path | None:
    """The calibration file of ``section`` (``block`` or ``soil``): ``path``, or the one shipped
    in ``srmyade/presets`` (None when there is none)."""
    if path:
        p = Path(path).expanduser()
        if not p.is_file():
            raise ConfigError(f"materials.calibration_{section} = {path!r}: no such file; run "
                              f"`srmyade calibrate {section} --out DIR` and give "
                              f"DIR/{section}_calibration.yaml")
        return p
    shipped = resources.files("srmyade.presets").joinpath(SHIPPED_CALIBRATION[section])
    return Path(str(shipped)) if shipped.is_file() else None


def calibration_overlay(data: dict) -> dict:
    """The calibration files' sections as a config overlay when the profile is ``calibrated``
    (``{}`` otherwise): ``{"materials": {"block": ..., "bond_law": ..., "soil": ...}}``.

    The block file sets ``materials.block`` and ``materials.bond_law`` (a bond strength belongs
    to the bond law it was calibrated with); the soil file sets ``materials.soil``. A section
    without a file keeps Table 3's numbers; :func:`materials_profile_label` says which.
    :func:`load_config` lays the config's own keys over it (recorded in
    ``materials.calibration_overrides``).

    Raises
    ------
    ConfigError
        A named file is missing or not a calibration file; the block calibration's resolution
        differs from ``block_balls.rmax_over_D`` (its strength holds at its own resolution only).
    """
    mats = data.get("materials") or {}
    if mats.get("profile") != "calibrated":
        return {}
    out: dict = {}
    notes: list[str] = []
    for section, keys in _CALIBRATION_KEYS.items():
        path = calibration_file(section, mats.get(f"calibration_{section}"))
        if path is None:
            continue
        cal = _read_yaml(path)
        if not isinstance(cal, dict) or section not in cal:
            raise ConfigError(f"{path}: not a {section} calibration file (no `{section}:` section); "
                              f"write one with `srmyade calibrate {section}`")
        if section == "block":
            k_cal = (cal.get("calibration") or {}).get("rmax_over_D")
            k_cfg = (data.get("block_balls") or {}).get("rmax_over_D")
            if k_cal is not None and k_cfg is not None and abs(float(k_cal) - float(k_cfg)) > 1e-9:
                raise ConfigError(
                    f"materials.profile calibrated: {path} was calibrated at r_max = D/"
                    f"{1 / float(k_cal):.0f} but block_balls.rmax_over_D is {k_cfg} (D/"
                    f"{1 / float(k_cfg):.0f}); bond strengths do not carry across resolutions: "
                    f"calibrate at this resolution (`srmyade calibrate block --config CFG`) or "
                    f"use materials.profile: table3")
        if section == "soil" and (other := _other_soil_radius(cal, data)):
            if mats.get("calibration_soil"):
                raise ConfigError(
                    f"materials.calibration_soil = {path}: {other}; the soil's c and phi do not "
                    f"carry across ball sizes: calibrate at this size (`srmyade calibrate soil "
                    f"--config CFG --out DIR`) or use materials.profile: table3")
            # the shipped default does not hold here: Table 3's soil, and the label says why
            notes.append(f"soil: table3 (srmyade/presets/{path.name} not applied: {other})")
            continue
        for k in keys:
            if k in cal:
                out[k] = dict(cal[k])
    if notes:
        out["calibration_not_applied"] = notes
    return {"materials": out} if out else {}


def _other_soil_radius(cal: dict, data: dict) -> str | None:
    """Why a soil calibration file does not hold for this config's soil balls (None: it does).
    A soil calibration holds for the radii it was made with: c and φ of a packing depend on the
    ball size (box-to-ball ratio, contact stiffness E* r). Files without the record pass."""
    r_cal = (cal.get("calibration") or {}).get("soil_radius_mm")
    r_cfg = (data.get("soil") or {}).get("radius_mm")
    if not (isinstance(r_cal, list) and isinstance(r_cfg, list) and r_cal and r_cfg):
        return None  # no record, or a malformed radius that _build reports
    try:
        lo, hi = min(float(r) for r in r_cfg), max(float(r) for r in r_cfg)
    except (TypeError, ValueError):
        return None
    if soil_radii_match(r_cal, lo, hi):
        return None
    return (f"calibrated with soil balls of r {_radii(r_cal)} mm, soil.radius_mm is "
            f"{[float(r) for r in r_cfg]}")


def _radii(r) -> str:
    return f"{min(map(float, r)):.2f}-{max(map(float, r)):.2f}"


def soil_radii_match(r_cal, r_min: float, r_max: float, rel_tol: float = 1e-9) -> bool:
    """Whether soil balls of radii ``r_min``..``r_max`` are those a soil calibration of
    ``calibration.soil_radius_mm = r_cal`` was made with (within ``rel_tol`` of its range)."""
    lo, hi = min(map(float, r_cal)), max(map(float, r_cal))
    return lo * (1 - rel_tol) <= r_min <= r_max <= hi * (1 + rel_tol)


def soil_calibration_note(mats: MaterialsConfig, r_min_mm: float, r_max_mm: float,
                          rel_tol: float = 0.02) -> str | None:
    """A note for the materials label when the applied soil calibration was made with other
    soil balls than a sample's (``r_min_mm``..``r_max_mm``, measured); None when it holds, when
    the profile is ``table3`` or when the soil keeps Table 3's numbers."""
    if mats.profile != "calibrated" or any(n.startswith("soil:") for n in mats.calibration_not_applied):
        return None
    path = calibration_file("soil", mats.calibration_soil)
    if path is None:
        return None
    r_cal = ((_read_yaml(path) or {}).get("calibration") or {}).get("soil_radius_mm")
    if not isinstance(r_cal, list) or soil_radii_match(r_cal, r_min_mm, r_max_mm, rel_tol):
        return None
    return (f"the sample's soil balls (r {r_min_mm:.2f}-{r_max_mm:.2f} mm) are not those the soil "
            f"was calibrated with (r {_radii(r_cal)} mm): its c and phi do not hold for them")


def materials_profile_label(mats: MaterialsConfig) -> str:
    """What made the micro-parameters, for spec.json, summary.json and the report:
    ``table3``, or ``calibrated (block: FILE; soil: FILE | table3)``."""
    if mats.profile != "calibrated":
        return mats.profile
    parts = []
    for section in CALIBRATED_SECTIONS:
        given = getattr(mats, f"calibration_{section}")
        p = calibration_file(section, given)
        skipped = [n for n in mats.calibration_not_applied if n.startswith(f"{section}:")]
        parts.append(skipped[0] if skipped else f"{section}: " + (
            str(p) if given else f"srmyade/presets/{p.name}" if p else "table3")
            + (_verification_note(p) if p else ""))
    label = "calibrated (" + "; ".join(parts) + ")"
    if mats.calibration_overrides:
        label += " overridden by the config: " + ", ".join(mats.calibration_overrides)
    return label


def _verification_note(path: Path) -> str:
    """`` [verification on a D mm box: friction outside tolerance]`` when the calibration file's
    ``verification.within_tolerance`` has a False entry (its set missed the target on the
    verification box), `` [not verified on a wider box]`` for a soil calibration without a
    ``verification`` record; empty otherwise (verified, or a block calibration)."""
    doc = _read_yaml(path) or {}
    ver = doc.get("verification") or {}
    if not ver and (doc.get("calibration") or {}).get("test") == "soil_dst":
        return " [not verified on a wider box]"
    missed = [k for k, ok in (ver.get("within_tolerance") or {}).items() if not ok]
    if not missed:
        return ""
    box = ver.get("box_diameter_mm")
    return (f" [verification{f' on a {box:g} mm box' if box else ''}: "
            f"{', '.join(missed)} outside tolerance]")


def config_to_dict(cfg: Config) -> dict:
    """Plain-data (JSON/YAML-safe) form of a config."""
    return dataclasses.asdict(cfg)


def config_hash(obj: Any) -> str:
    """Stable SHA-256 (16 hex digits) of a config, a section or any JSON-able value."""
    if dataclasses.is_dataclass(obj):
        obj = dataclasses.asdict(obj)
    text = json.dumps(obj, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]
