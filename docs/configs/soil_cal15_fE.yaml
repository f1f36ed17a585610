# issue 16: the 15-diameter calibration over (friction, E*) with the rolling resistance at 0
# (docs/calibration.md). Start: the response surface fitted to the five 15-d sets measured with
# rolling 0 (c ~ 32.8 + 1.0 f - 0.40 E, phi ~ 14.8 + 24.5 f + 0.34 E; E in MPa) puts the target at
# friction 0.19, E* 30 MPa (a log-E fit: 0.18, 37 MPa); 2 seeds, 5 stresses.
# Evaluated (2026-12-17, /work/soilcal/fE15): c 15.7 kPa, phi 28.46 deg. The six sets then give the
# start below (planes through all six / the four with E* >= 18, and a plane with an f x E term,
# all agree: friction 0.26-0.27, E* 26-27 MPa).
calibrate_soil: {box_diameter_mm: 147.0, seeds: [1, 2], max_evaluations: 5, workers: 2,
                 second_parameter: young_mpa, young_range_mpa: [5.0, 100.0], young_step_mpa: 5.0}
materials: {soil: {friction: 0.27, rolling: 0.0, young_mpa: 26.0}}
