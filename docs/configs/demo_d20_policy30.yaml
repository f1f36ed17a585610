# issue 18 item 3: as demo_d20_calibrated.yaml, with the blocks of D <= 30 mm at D/10
# (block_balls.resolution_by_size): the policy against the uniform D/20 reference
base: demo
name: demo_d20_policy30
block_balls:
  rmax_over_D: 0.05
  rmin_over_rmax: 0.4
  resolution_by_size: [{d_max_mm: 30.0, rmax_over_D: 0.1}]
materials: {profile: calibrated}
