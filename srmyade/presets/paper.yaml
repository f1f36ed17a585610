# Every number of Zhang, Hu, Boldini et al. (2021), Computers and Geotechnics.
# Units are in the key names. Section / equation / table references in the comments.
name: paper
seed: 20210001

box:                        # Section 2.1.1, Fig. 1b, Section 4.1
  diameter_mm: 560.0
  height_mm: 400.0
  split_height_mm: null     # null = mid-height: L_c = 200 mm in the paper box
  ring_gap_mm: 0.0

ct:                         # Section 2.1.2, Fig. 3a
  scan: null
  voxel_size_mm: null       # the paper's scans: 0.6 x 0.45 x 0.45 (Z Y X), see paper.ct_voxel_size_mm
  median_size: 3
  threshold: null           # Otsu
  min_block_size_mm: 10.0   # d_thr = 0.05 L_c = 10 mm
  min_fracture_voxels: 8
  min_fracture_size_mm: 0.8 # "the minimum fracture size is 0.8 mm"
  watershed_min_distance_mm: 5.0
  watershed_merge_ratio: 0.8  # neck/peak distance ratio above which two regions are one block
  local_threshold: true     # per-block half-way level (partial-volume unbiased), Otsu only
  mesh_presmooth_vox: 0.5   # Gaussian sigma before marching cubes (voxels)
  roundness: true
  phantom: {seed: 2, n_blocks: 5, size_range_mm: [18.0, 32.0], fracture_min_block_mm: 20.0}  # demo CT phantom
  remove_container: true    # PVC pipes C1-C3
  foam_max_fraction: 0.5
  smooth_iterations: 0
  decimate_faces: null
  thin_fractures: true      # Hessian dark-sheet test for fractures 1-3 voxels thick (docs/ct.md)
  fracture_sheet_depth: 0.15  # sheet threshold, fraction of the rock/void contrast

morphology:                 # Section 2.2
  form_threshold: 0.6666666666666666   # spheroid/oblate/prolate/blade at 2/3
  roundness_neighbourhood: 0.1

sh:                         # Section 3.1
  degree: 25                # n = 25 (Section 3.1.2)
  library: builtin:vcctl
  reconstruction_lmax: null
  degree_study_degrees: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20,
                         21, 22, 23, 24, 25, 26, 27, 28, 29, 30]
  error_limits_pct: {EI: 5.0, FI: 5.0, Sp: 5.0, R: 10.0}

bounds:                     # Eqs. 1, 3, 6 (D in mm)
  la_over_D: [1.0, 2.0]     # D <= la <= 2D
  lc_over_D: [0.4, 1.0]     # 0.4D <= lc <= D
  sphericity: {slope_low: -0.0006, icpt_low: 0.730, slope_high: -0.0014, icpt_high: 0.984}
  roundness: {slope_low: -0.00315, icpt_low: 0.489, slope_high: -0.0039, icpt_high: 0.885}
  use_sphericity: true
  use_roundness: true
  fit_from_library: false

generation:                 # Sections 3.1.3-3.1.4, Table 2
  n_per_draw: 2
  dirichlet_alpha: 1.0
  max_candidates_per_block: 200
  grid_lmax: 30
  gradation:                # Table 2 (VBP in % of the 560 x 400 mm box; counts generated)
    - {d_min_mm: 10.0, d_max_mm: 20.0, vbp_pct: 3.1, count: 3100}
    - {d_min_mm: 20.0, d_max_mm: 40.0, vbp_pct: 12.5, count: 702}
    - {d_min_mm: 40.0, d_max_mm: 60.0, vbp_pct: 14.4, count: 198}
    - {d_min_mm: 60.0, d_max_mm: 80.0, vbp_pct: 10.0, count: 85}
  size_law: power
  size_law_exponent: 3.5   # classes without a count (Fuller n = 0.5)
  precheck_margin: 0.001
  batch_size: 32
  pilot_candidates: 300
  rins_lmax: 16             # inscribed sphere (for roundness) on a coarser mesh: < 0.5 % off
  jobs: 2

fractures:                  # Sections 2.3, 3.2; Eqs. 7-11, 18-19 (errata: see docs)
  enabled: true
  block_size_range_mm: [40.0, 80.0]
  frequency_per_mm3: 1.0e-4 # 0.1 per cm^3
  lfa: {y0: 6.1, A: 228.1, mu: 5.2, sigma: 1.5, lo: 2.0, hi: 16.0}          # Eq. 7
  lfb: {lo: 1.5, hi: 12.0, a_low: 0.74, b_low: -4.88, a_high: 0.66, b_high: 2.98}  # Eq. 8
  lfc: {lo: 0.7, hi: 8.0, a_low: 0.19, b_low: -0.44, a_high: 0.56, b_high: 0.74}   # Eq. 9 (bounds swapped back)
  theta: {y0: 26.8, A: -1441.5, mu: 70.2, sigma: 22.7, lo: 0.0, hi: 180.0}  # Eqs. 10, 19
  gamma: {y0: 15.6, A: 575.3, mu: 53.0, sigma: 15.3, lo: 0.0, hi: 180.0}    # Eq. 11
  max_placement_tries: 200
  paper_fracture_ball_radius_mm: [0.1, 0.15]

block_balls:                # Section 3.3
  rmax_over_D: 0.05         # r_max = (D/2)/10
  rmin_over_rmax: 0.4       # not in the paper; 0.4 reaches porosity 0.35 (docs/pack.md)
  porosity: 0.35
  bond_gap_over_r: 0.05
  max_overlap_over_r: 0.01
  fracture_void_rule: volume  # centres inside the cuboid grown to remove its volume (docs/calibration.md)
  resolution_by_size: null  # null/[]: uniform rmax_over_D (D/20); coarser size classes: docs/pack.md §1
  jobs: 2

soil:                       # Section 4.2, Eq. 20, Fig. 13b
  radius_mm: [4.8, 5.0]
  target_porosity: 0.38
  overlap_thresholds_pct: [10, 20, 30, 40, 50, 60, 70, 75, 80, 90]
  paper_threshold_pct: 75.0
  protocol: compacted       # compacted: soil grown in YADE to full size at a low stress, overlap-free;
                            # paper: Eq. 20 deletion to the target on ball volumes, overlaps left, YADE
                            # balancing (the paper's steps; soil left inside blocks breaks 98 % of their
                            # bonds in the DST, measured); relaxed: overlap-free by geometry (docs/pack.md §7)

sample:                     # Section 4.1
  kind: srm                  # srm: blocks + soil; soil: soil only, random dense packing (Sec. 4.3.1, docs/pack.md)
  vbp_pct: 40.0
  placement: random
  max_placement_tries: 2000
  balance: true
  balance_max_iter: 20000
  balance_unbalanced_force: 0.05
  balance_friction: 0.3      # YADE balancing (yade_scripts/balance.py): ball friction coefficient
  balance_damping: 0.5       # local damping of the balancing run
  balance_wall_segments: 192 # facets of the balancing cylinder wall
  balance_check_every: 200   # steps between rest checks
  balance_timestep_safety: 0.5
  balance_rest_displacement: 1.0e-3  # at rest when no ball moved more than this x r_min per check
  balance_skip_buried: true  # block balls buried in their clump are left out of the balancing
  balance_buried_depth: 0.5  # x the block's largest ball radius below its surface (docs/pack.md)
  balance_timestep: pwave    # pwave: 0.5 x P-wave step of the smallest ball; stiffness: per body (docs/pack.md §4)
  balance_checkpoint_minutes: 30.0  # YADE balancing checkpoint every 30 wall minutes; a re-run resumes
  balance_wall_minutes: null # wall budget of one balancing run (checkpoint + stop; re-run resumes)
  max_overlap: 0.02          # overlap / smaller radius allowed after balancing (soil-soil, soil-block, walls)
  relax_max_iter: 20000      # FIRE steps of one geometric relaxation (docs/pack.md)
  relax_moving: overlapping  # only overlapping soil balls and their neighbours move (docs/pack.md §7)
  relax_skin: 3.0            # neighbour-list skin of the relaxation, x the smallest ball radius (speed only)
  compaction_stress_kpa: 5.0 # compacted: growth waits while the packing's mean stress is above this
  compaction_start_scale: 0.85  # compacted: soil starts at this x its size (overlap-free by geometry)
  compaction_growth_rate: 0.002 # compacted: radius growth per balance_check_every steps (4x when loose)
  compaction_patience: 30    # compacted: checks without growth = jammed
  compaction_max_iter: 200000  # compacted: step limit of the growth
  compaction_check_advice: true  # compacted: a jam builds the advised targets (false: report, unchecked)

materials:                  # Tables 3 and 4
  profile: calibrated       # block from srmyade/presets/calibrated_block.yaml (calibrate block),
                            # soil from srmyade/presets/calibrated_soil.yaml (calibrate soil; soil
                            # r 4.8-5.0 mm only, else Table 3's soil); table3 = the raw numbers
  calibration_block: null   # profile calibrated: block_calibration.yaml (null = shipped)
  calibration_block_by_resolution: null  # block calibrations at the coarser r_max/D of
                            # block_balls.resolution_by_size classes (null = shipped: D/15)
  calibration_soil: null    # profile calibrated: soil_calibration.yaml (null = shipped, if any)
  calibration_overrides: [] # filled at load: calibrated keys this config sets itself
  calibration_not_applied: [] # filled at load: shipped calibrations that do not hold here (why)
  bond_law:                 # how far YADE's CohFrict bond follows PFC's parallel bond (docs/calibration.md)
    friction_while_bonded: false  # PFC: an intact bond's shear strength has no Fn tan(phi) term
    moment_strength: true         # parallel-bond moment stiffness and moment terms in the criterion
    moment_factor: 1.0            # PFC beta
    radius_multiplier: 1.0        # PFC lambda
    pair_stiffness: pfc           # kn = pi E* r_min^2 / (R1 + R2) for unequal balls (PFC linear)
  soil: {density_kg_m3: 1850.0, damping: 0.2, young_mpa: 10.0, poisson: 0.5, friction: 0.5,
         rolling: 0.05, bond_tensile_mpa: 0.0, bond_shear_mpa: 0.0}
  block: {density_kg_m3: 2500.0, damping: 0.2, young_mpa: 110.0, poisson: 0.5, friction: 0.65,
          rolling: 0.0, bond_tensile_mpa: 1.5, bond_shear_mpa: 1.5}
  soil_block: {density_kg_m3: 2500.0, damping: 0.2, young_mpa: 110.0, poisson: 0.5, friction: 0.65,
               rolling: 0.10, bond_tensile_mpa: 0.0, bond_shear_mpa: 0.0}
  clump: {density_kg_m3: 2500.0, damping: 0.2, young_mpa: 110.0, poisson: 0.5, friction: 0.65,
          rolling: 0.10, bond_tensile_mpa: 0.0, bond_shear_mpa: 0.0}   # Table 4
  wall_young_mpa: 1.0e6
  wall_friction: 0.0

dst:                        # Section 5.1
  normal_stresses_kpa: [100.0, 200.0, 300.0, 400.0, 500.0]
  variants: [fractured, intact, unbreakable]
  shear_strain: 0.10        # 56 mm of the 560 mm box
  lab_rate_mm_s: 0.1
  inertial_number: 1.0e-3
  shear_velocity_m_s: null
  timestep_safety: 0.5
  timestep_rule: pwave             # stiffness: per-body step, a clump as one body (docs/yade.md, time step)
  skip_buried_members: true        # unbreakable: buried clump members left out, stand-ins keep the mass (docs/yade.md)
  buried_depth_over_rmax: 0.5      # x the block's largest ball radius below its surface
  servo_gain: 0.5
  stress_tolerance: 0.02
  consolidation_unbalanced: 0.02
  record_interval_mm: 0.5
  rotation_snapshots_mm: []
  checkpoint_minutes: 10.0
  vtk: false
  jobs: 1
  threads: 2
  mpi_ranks: 0                     # one DST over N MPI worker ranks (docs/yade.md, MPI); 0 = serial
  timeout_s: null
  servo_interval_steps: 5          # top-plate servo every 5 steps
  servo_max_velocity_m_s: 1.0      # 0.2 m/s made consolidation ~3x longer (docs/yade.md)
  servo_integral_gain: 0.05
  crack_interval_steps: 20         # bond tracker (tensile/shear classification)
  patch_interval_steps: 100        # soil-block contact parameters
  check_interval_steps: 100        # divergence and balance checks
  max_consolidation_steps: 200000
  checkpoint_interval_mm: null
  gravity_m_s2: 9.81
  ring_segments: 48
  density_scaling: false           # YADE's density scaling (docs/benchmarks.md, benchmark 7)
  density_scaling_factor: 4.0      # target time step = this x the unscaled one
  density_scaling_interval_steps: 50
  ke_limit_factor: 1.0
  quasi_static_inertial_limit: 5.0e-3
  quasi_static_unbalanced_limit: 0.1

post:                       # Sections 5.1-5.3 post-processing (docs/post.md)
  residual_fraction: 0.10   # residual = mean of the last 10 % of the displacement
  confidence: 0.95          # Mohr-Coulomb confidence intervals (t-distribution)
  band_median_factor: 3.0   # band threshold = 3 x median |rotation|
  band_bin_mm: null         # null: median ball diameter of the section
  dpi: 150

calibrate_soil:             # srmyade calibrate soil (Section 4.3.1, Fig. 15a; docs/calibration.md)
  box_diameter_mm: 220.5    # 22.5 soil-ball diameters (the paper's 560 mm box is 57); the shipped calibration's
  height_over_diameter: 0.714   # 400 / 560
  seeds: [1, 2]                 # soil-only samples; one envelope fitted to both
  friction_range: [0.1, 1.2]
  rolling_range: [0.0, 0.3]
  initial_step: [0.15, 0.05]    # first finite-difference steps (friction, rolling)
  second_parameter: young_mpa # tuned with the friction: young_mpa (E*, moves c against phi) or rolling (docs/calibration.md)
  young_range_mpa: [5.0, 100.0]  # E* range when second_parameter is young_mpa
  young_step_mpa: 2.5           # first finite-difference step in E*
  trust_radius: 0.5             # fraction of each range per step
  max_evaluations: 8
  cohesion_tol_kpa: 3.0         # the lab's c = 20.8 +- 3 kPa
  friction_tol_deg: 1.5         # the lab's phi = 29.6 +- 1.5 deg
  record_interval_mm: 0.2
  quick_box_diameter_mm: 98.0   # --quick: 10 diameters
  quick_normal_stresses_kpa: [100.0, 300.0, 500.0]
  quick_max_evaluations: 8
  workers: 2                    # DSTs at once (each yade -j1): one per core
  verify_box_diameter_mm: 333.2 # then the best set on 34 diameters (1.51x): the `verification` record
  verify_seeds: null            # null: the calibration's seeds
  quick_verify_box_diameter_mm: null  # --quick: no verification

calibrate_block:            # srmyade calibrate block (Section 4.3.2, Fig. 15b-d; docs/calibration.md)
  size_mm: 64.0             # the paper's crushed block
  library: "builtin:vcctl"
  entry: 0
  variant: intact           # its point-load UCS is matched to the shale's UCS (paper.block_ucs_mpa)
  seeds: [1, 2, 3]          # ball-model seeds averaged per evaluation
  statistic: mean           # of UCS_eq over the seeds; median for coarse blocks (D/15)
  rmax_over_D: null         # null: block_balls.rmax_over_D (D/20)
  rate_m_s: 0.05
  max_strain: 0.3
  point_load_k: 22.0        # UCS = k Is(50), ISRM 1985
  point_load_k_band: [20.0, 25.0]
  tolerance: 0.10           # accepted |UCS_eq / target - 1|
  search_tolerance: 0.03    # the search stops within this
  strength_range_mpa: [0.05, 200.0]
  max_evaluations: 6
  n_fractures: null         # fractured curve: Eq. 18 (round(V 1e-4 mm^-3))
  rate_check: true          # the calibrated test again at half the rate
  quick_rmax_over_D: 0.0625   # --quick: D/16, one seed
  quick_max_evaluations: 3

paper:                      # reference values for comparison only
  soil_dem_cohesion_kpa: 21.4
  soil_dem_friction_deg: 29.6
  soil_lab_cohesion_kpa: 20.8
  soil_lab_friction_deg: 29.6
  n_blocks: 4085
  n_fractures: 2335
  soil_dst_balls: 78000
  block_ucs_mpa: [4.3, 1.5]
  block_dry_density_g_cm3: 1.577
  block_specific_gravity: 2.902
  block_porosity_pct: 36.5
  ct_voxel_size_mm: [0.6, 0.45, 0.45]
  ct_pipe_diameter_mm: 145.0
  ct_pipe_height_mm: 285.0
  ucs_block_D_mm: 64.0
  ucs_rate_mm_s: 0.002
  band_thickness_mm: [9.8, 13.2]
  sh_degree: 25
