# issue 16: soil_cal22_both.yaml's set (friction 0.452, E* 13.3 MPa, rolling 0) on the
# 34-diameter box (333.2 mm, 1.51x the calibration box), seed 1 x 5 stresses: the verification,
# run beside the calibration (`srmyade calibrate soil --config docs/configs/soil_verify34_both.yaml
# --out verify34 --no-verify`: one evaluation, at the start, on this box). Its DSTs are the same
# (set, box, seed, stress) as the calibration's own `verification` step, so their rows and run
# directories can be moved into the calibration's DIR, where `srmyade calibrate soil` finds them.
# Seed 1 only: a 34-d DST costs ~25 min of a core here, and seed 2's five did not fit the session
# (the shipped set's two 34-d seeds differed by 0.4 deg in phi, 2.5 kPa in c). Four DSTs at once.
calibrate_soil: {box_diameter_mm: 333.2, seeds: [1], max_evaluations: 1, workers: 4,
                 second_parameter: young_mpa, young_range_mpa: [5.0, 100.0], young_step_mpa: 2.5}
materials: {soil: {friction: 0.452, rolling: 0.0, young_mpa: 13.3}}
