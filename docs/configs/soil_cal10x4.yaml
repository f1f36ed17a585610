# issue 16: the full soil calibration of 2026-12-17 (10 diameters, 4 seeds, 5 stresses; docs/calibration.md)
calibrate_soil: {box_diameter_mm: 98.0, seeds: [1, 2, 3, 4], max_evaluations: 6}
