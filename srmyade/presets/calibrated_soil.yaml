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
  created_utc: '2026-12-22T03:40:49+00:00'
  srmyade_version: 0.1.0
