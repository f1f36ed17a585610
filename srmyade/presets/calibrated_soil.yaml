# srmyade calibrate soil: the calibrated soil of the `calibrated` materials profile (docs/calibration.md)
# Shipped calibration of the paper preset: `srmyade calibrate soil --config
# docs/configs/soil_cal22_fE.yaml --out fE22` on 2026-12-17 (soil-only DST, 22.5-diameter box
# 220.5 x 157 mm, 2 seeds x 5 stresses, tuned friction and E*, rolling 0). Its verification on
# a 34-diameter box (below): c verifies, phi is 1.9 deg below the lab, 0.4 deg outside the
# tolerance (docs/calibration.md, "The shipped soil calibration"). It holds for soil balls of
# r 4.8-5.0 mm: a config with other soil radii keeps Table 3's soil and its label says why.
soil: {density_kg_m3: 1850.0, damping: 0.2, young_mpa: 12.5, poisson: 0.5, friction: 0.42, rolling: 0.0,
  bond_tensile_mpa: 0.0, bond_shear_mpa: 0.0}
calibration:
  test: soil_dst
  tuned: [friction, young_mpa]
  target: {cohesion_kpa: 20.8, friction_deg: 29.6, cohesion_tol_kpa: 3.0, friction_tol_deg: 1.5}
  achieved:
    cohesion_kpa: 21.817
    friction_deg: 29.761
    cohesion_ci_kpa: [12.297, 31.337]
    friction_ci_deg: [28.506, 30.985]
    r2: 0.9962
    n_peak_at_end: 0
    converged: true
    reason: converged
  box_diameter_mm: 220.5
  height_mm: 157.437
  normal_stresses_kpa: [100.0, 200.0, 300.0, 400.0, 500.0]
  seeds: [1, 2]
  quick: false
  evaluations: 1
  dst_runs: 10
  created_utc: '2026-12-17T22:41:55+00:00'
  srmyade_version: 0.1.0
  soil_radius_mm: [4.8, 5.0]
  inertial_number: 0.001
  shear_strain: 0.1
verification:               # the same set on a 1.51x wider box (benchmarks/bench_soil_box_size.py)
  box_diameter_mm: 333.2
  height_mm: 237.9
  seeds: [1, 2]
  normal_stresses_kpa: [100.0, 200.0, 300.0, 400.0, 500.0]
  cohesion_kpa: 21.346
  friction_deg: 27.732
  cohesion_ci_kpa: [14.315, 28.377]
  friction_ci_deg: [26.772, 28.675]
  r2: 0.998
  n_peak_at_end: 1
  within_tolerance: {cohesion: true, friction: false}
  date: '2026-12-18'
