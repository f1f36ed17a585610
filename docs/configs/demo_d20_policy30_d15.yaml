# issue 18: as demo_d20_calibrated.yaml, with the blocks of D <= 30 mm at D/15, whose bonds take
# the D/15 block calibration (presets/calibrated_block_d15.yaml, shipped; see docs/calibration.md,
# "Block calibration per resolution"): the calibrated policy against the uniform D/20 reference
base: demo
name: demo_d20_policy30_d15
block_balls:
  rmax_over_D: 0.05
  rmin_over_rmax: 0.4
  resolution_by_size: [{d_max_mm: 30.0, rmax_over_D: 0.06666666666666667}]
materials: {profile: calibrated}
