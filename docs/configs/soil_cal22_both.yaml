# issue 16: the calibration on the 22.5-diameter box (220.5 mm) aimed at both boxes
# (docs/calibration.md, "A calibration that verifies on the wide box"). The shipped set (friction
# 0.42, E* 12.5 MPa) met the lab on 22.5 d but its phi fell 2.0 deg on 34 d. This start is the
# secant step from the 22.5-d sensitivities (friction: +3.9 kPa, +2.19 deg per 0.15; E*: -2.1
# kPa, +0.72 deg per MPa) to c 21.0 kPa, phi 30.8 deg on 22.5 d: inside the lab's tolerance there
# (29.6 +- 1.5), and 2.0 deg above the lab so that the wide box lands near it too.
# Lab target (the paper preset's), 2 seeds x 5 stresses, two DSTs at a time; then the
# verification on the 34-diameter box (333.2 mm, the paper preset's verify_box_diameter_mm), seed
# 1 x 5 stresses (seed 2 did not fit the session: docs/configs/soil_verify34_both.yaml).
calibrate_soil: {box_diameter_mm: 220.5, seeds: [1, 2], max_evaluations: 1, workers: 2,
                 second_parameter: young_mpa, young_range_mpa: [5.0, 100.0], young_step_mpa: 2.5,
                 verify_box_diameter_mm: 333.2, verify_seeds: [1]}
materials: {soil: {friction: 0.452, rolling: 0.0, young_mpa: 13.3}}
