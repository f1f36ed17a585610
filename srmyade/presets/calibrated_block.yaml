# srmyade calibrate block: the calibrated block materials (docs/calibration.md)
# Shipped calibration of the paper preset: `srmyade calibrate block --out DIR` on 2026-12-17
# (64 mm library block, r_max = D/20, seeds 1-3, 13 tests); the `calibrated` materials
# profile reads this file unless materials.calibration_block names another.
block:
  density_kg_m3: 2500.0
  damping: 0.2
  young_mpa: 110.0
  poisson: 0.5
  friction: 0.65
  rolling: 0.0
  bond_tensile_mpa: 3.7729124178056646
  bond_shear_mpa: 3.7729124178056646
bond_law:
  friction_while_bonded: false
  moment_strength: true
  moment_factor: 1.0
  radius_multiplier: 1.0
  pair_stiffness: pfc
calibration:
  test: block_point_load
  target_ucs_mpa: 4.3
  achieved_ucs_mpa: 4.4234
  relative_error: 0.0287
  k: 22.0
  seeds:
  - 1
  - 2
  - 3
  seed_cv: 0.09236286252543116
  rmax_over_D: 0.05
  size_mm: 64.0
  shape: MA118AB-3-coarse-anm-00005
  variant: intact
  void_rule: volume
  quick: false
  created_utc: '2026-12-17T13:19:13+00:00'
  srmyade_version: 0.1.0
  block_balls:
    rmax_over_D: 0.05
    rmin_over_rmax: 0.4
    porosity: 0.35
    bond_gap_over_r: 0.05
    max_overlap_over_r: 0.01
    fracture_void_rule: volume
    jobs: 2
