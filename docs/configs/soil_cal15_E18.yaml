# issue 16: one secant step over the soil modulus from the 15-diameter calibration's best set
# (friction 0.4075, rolling 0: E* 10 MPa -> c 28.9 kPa, phi 28.25; E* 30 MPa -> c 20.9, phi 34.8):
# the linear model through those and the friction sensitivity puts the target at friction ~0.25,
# E* ~18 MPa; 2 seeds, 5 stresses, one evaluation
calibrate_soil: {box_diameter_mm: 147.0, seeds: [1, 2], max_evaluations: 1, workers: 2}
materials: {soil: {friction: 0.25, rolling: 0.0, young_mpa: 18.0}}
