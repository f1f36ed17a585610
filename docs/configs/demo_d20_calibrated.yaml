# issue 18 item 3: the demo box and blocks at the block calibration's own resolution (r_max = D/20,
# r_min/r_max 0.4) with the calibrated materials: the reference of the resolution-policy runs
base: demo
name: demo_d20_calibrated
block_balls: {rmax_over_D: 0.05, rmin_over_rmax: 0.4}
materials: {profile: calibrated}
