# srmyade calibrate soil: the calibrated soil of the `calibrated` materials profile (docs/calibration.md)
# Shipped calibration of the paper preset (2026-12-22): `srmyade calibrate soil --config
# docs/configs/soil_cal22_both.yaml --out both22` (soil-only DST, 22.5-diameter box 220.5 x 157 mm,
# 2 seeds x 5 stresses, friction and E* tuned, rolling 0), aimed at phi 30.8 deg on this box so
# that the 34-diameter box, 2.0 deg lower for the previous set, meets the lab too; its verification
# on the 34-diameter box (333.2 mm) is the `verification` record below
# (docs/calibration.md, "The shipped soil calibration"). It holds for soil balls of r 4.8-5.0 mm:
# a config with other soil radii keeps Table 3's soil and its label says why.
soil: {density_kg_m3: 1850.0, damping: 0.2, young_mpa: 13.3, poisson: 0.5, friction: 0.452,
  rolling: 0.0, bond_tensile_mpa: 0.0, bond_shear_mpa: 0.0}
calibration:
  test: soil_dst
  tuned: [friction, young_mpa]
  target: {cohesion_kpa: 20.8, friction_deg: 29.6, cohesion_tol_kpa: 3.0, friction_tol_deg: 1.5}
  achieved:
    cohesion_kpa: 21.834
    friction_deg: 30.627
    cohesion_ci_kpa: [12.509, 31.158]
    friction_ci_deg: [29.42, 31.805]
    r2: 0.9966
    n_peak_at_end: 1
    converged: true
    reason: converged
  box_diameter_mm: 220.5
  height_mm: 157.437
  normal_stresses_kpa: [100.0, 200.0, 300.0, 400.0, 500.0]
  seeds: [1, 2]
  soil_radius_mm: [4.8, 5.0]
  inertial_number: 0.001
  shear_strain: 0.1
  quick: false
  evaluations: 1
  dst_runs: 10
  created_utc: '2026-12-22T04:24:26+00:00'
  srmyade_version: 0.1.0
verification:
  box_diameter_mm: 333.2
  height_mm: 237.905
  soil_ball_diameters: 34.0
  width_ratio: 1.511
  seeds: [1]
  normal_stresses_kpa: [100.0, 200.0, 300.0, 400.0, 500.0]
  friction: 0.452
  rolling: 0.0
  young_mpa: 13.3
  cohesion_kpa: 20.402
  friction_deg: 28.758
  cohesion_ci_kpa: [8.511, 32.293]
  friction_ci_deg: [27.155, 30.313]
  r2: 0.9987
  n_peak_at_end: 0
  peaks:
  - {normal_stress_kpa: 100.0, seed: 1, peak_kpa: 71.707, disp_at_peak_mm: 11.401,
    peak_at_end: false}
  - {normal_stress_kpa: 200.0, seed: 1, peak_kpa: 132.803, disp_at_peak_mm: 16.204,
    peak_at_end: false}
  - {normal_stress_kpa: 300.0, seed: 1, peak_kpa: 187.335, disp_at_peak_mm: 22.801,
    peak_at_end: false}
  - {normal_stress_kpa: 400.0, seed: 1, peak_kpa: 241.699, disp_at_peak_mm: 26.005,
    peak_at_end: false}
  - {normal_stress_kpa: 500.0, seed: 1, peak_kpa: 291.655, disp_at_peak_mm: 30.608,
    peak_at_end: false}
  within_tolerance: {cohesion: true, friction: true}
  dst_wall_s: 11542.0
  date: '2026-12-22'
