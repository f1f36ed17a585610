# issue 16: does the soil modulus matter? The 15-diameter calibration's best set (friction 0.4075,
# rolling 0) with E* = 30 MPa (3x Table 3's 10 MPa), 2 seeds, 5 stresses, one evaluation
calibrate_soil: {box_diameter_mm: 147.0, seeds: [1, 2], max_evaluations: 1, workers: 2}
materials: {soil: {friction: 0.4075, rolling: 0.0, young_mpa: 30.0}}
