# issue 16: the calibration over (friction, E*) on the 22.5-diameter box (220.5 mm), rolling 0
# (docs/calibration.md). Start: V4 of the one-seed search on this box (friction 0.42, E* 12.5 MPa:
# c 22.0 kPa, phi 29.32 deg from seed 1 at 100/300/500 kPa); 2 seeds, 5 stresses, one DST at a time.
calibrate_soil: {box_diameter_mm: 220.5, seeds: [1, 2], max_evaluations: 4, workers: 1,
                 second_parameter: young_mpa, young_range_mpa: [5.0, 100.0], young_step_mpa: 2.5}
materials: {soil: {friction: 0.42, rolling: 0.0, young_mpa: 12.5}}
