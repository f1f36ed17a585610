# SUPERSEDED (2026-12-22): not continued; docs/configs/soil_cal22_both.yaml made the shipped
# calibration (docs/calibration.md, "Cost, and what is left"). Kept as the record of the attempt.
# issue 16, next step (docs/calibration.md, "Cost, and what is left"): calibrate on the
# 22.5-diameter box to the lab target shifted by the measured 22.5 -> 34 d change of the shipped
# set (c -0.5 kPa, phi -2.0 deg), so that the 34-d box meets the lab: aim at c 21.3 kPa, phi 31.6
# deg on 22.5 d, then verify on 34 d. Start: the shipped set (its 22.5-d DSTs can be copied into
# DIR/evaluations.csv from the shipped calibration's run). The `paper.soil_lab_*` keys here are
# the shifted target, not the lab's values: the figure's "lab" line is the shifted one.
calibrate_soil: {box_diameter_mm: 220.5, seeds: [1, 2], max_evaluations: 6, workers: 2,
                 second_parameter: young_mpa, young_step_mpa: 2.5}
paper: {soil_lab_cohesion_kpa: 21.3, soil_lab_friction_deg: 31.6}
