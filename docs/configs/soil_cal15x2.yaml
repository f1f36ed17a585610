# issue 16: soil calibration on a 15-diameter box (147 mm), 2 seeds, 5 stresses; warm start from the
# 10-diameter calibration's verification (0.288/0: phi 24.9) and Table 3 at 15 d (0.5/0.05: phi 30.6)
calibrate_soil: {box_diameter_mm: 147.0, seeds: [1, 2], max_evaluations: 6, workers: 2}
materials: {soil: {friction: 0.45, rolling: 0.02}}
