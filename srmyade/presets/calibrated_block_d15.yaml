# srmyade calibrate block: the block materials calibrated at r_max = D/15 (docs/calibration.md,
# "Block calibration per resolution"): `srmyade calibrate block` on 2026-12-22 (64 mm library
# block, seeds 1-5, median UCS_eq matched, 33 tests). The `calibrated` profile gives its bond
# strengths to the blocks of a block_balls.resolution_by_size class at D/15
# (materials.calibration_block_by_resolution: null = the shipped files).
block:
  density_kg_m3: 2500.0
  damping: 0.2
  young_mpa: 110.0
  poisson: 0.5
  friction: 0.65
  rolling: 0.0
  bond_tensile_mpa: 3.8336320634186354
  bond_shear_mpa: 3.8336320634186354
bond_law:
  friction_while_bonded: false
  moment_strength: true
  moment_factor: 1.0
  radius_multiplier: 1.0
  pair_stiffness: pfc
calibration:
  test: block_point_load
  target_ucs_mpa: 4.3
  achieved_ucs_mpa: 4.2903
  relative_error: -0.0022
  k: 22.0
  seeds:
  - 1
  - 2
  - 3
  - 4
  - 5
  seed_cv: 0.34805261354819833
  statistic: median
  rmax_over_D: 0.06666666666666667
  size_mm: 64.0
  shape: MA118AB-3-coarse-anm-00005
  variant: intact
  void_rule: volume
  quick: false
  created_utc: '2026-12-22T12:42:42+00:00'
  srmyade_version: 0.1.0
  block_balls:
    rmax_over_D: 0.05
    resolution_by_size: null
    rmin_over_rmax: 0.4
    porosity: 0.35
    bond_gap_over_r: 0.05
    max_overlap_over_r: 0.01
    fracture_void_rule: volume
    jobs: 2
