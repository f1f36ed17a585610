# issue 17: box280_compacted.yaml (target 0.40, below reach) with the stiffness time step of the YADE
# balancing: the lowest porosity it reaches and its wall time (the advice is not checked).
base: paper
name: box280_compacted_stiffness
seed: 17
box: {diameter_mm: 280.0, height_mm: 200.0, split_height_mm: 100.0}
sh: {degree: 12, library: "builtin:vcctl"}
generation:
  gradation:
    - {d_min_mm: 10.0, d_max_mm: 20.0, vbp_pct: 3.1, count: null}
    - {d_min_mm: 20.0, d_max_mm: 40.0, vbp_pct: 12.5, count: null}
    - {d_min_mm: 40.0, d_max_mm: 60.0, vbp_pct: 14.4, count: null}
    - {d_min_mm: 60.0, d_max_mm: 80.0, vbp_pct: 10.0, count: null}
  grid_lmax: 16
  jobs: 1
block_balls: {rmax_over_D: 0.1, rmin_over_rmax: 0.6, jobs: 2}
materials: {profile: table3}
soil: {protocol: compacted, target_porosity: 0.40}
sample: {balance_timestep: stiffness, compaction_check_advice: false, relax_moving: all, relax_skin: 0.3}  # relax_moving: as recorded
dst: {threads: 1}
