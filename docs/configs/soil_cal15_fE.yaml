# issue 16: the 15-diameter calibration over (friction, E*) with the rolling resistance at 0
# (docs/calibration.md). Start: the response surface fitted to the five 15-d sets measured with
# rolling 0 (c ~ 32.8 + 1.0 f - 0.40 E, phi ~ 14.8 + 24.5 f + 0.34 E; E in MPa) puts the target at
# friction 0.19, E* 30 MPa (a log-E fit: 0.18, 37 MPa); 2 seeds, 5 stresses
calibrate_soil: {box_diameter_mm: 147.0, seeds: [1, 2], max_evaluations: 5, workers: 2,
                 second_parameter: young_mpa, young_range_mpa: [5.0, 100.0], young_step_mpa: 5.0}
materials: {soil: {friction: 0.185, rolling: 0.0, young_mpa: 32.0}}
