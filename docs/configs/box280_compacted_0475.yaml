# issue 17: box280_compacted.yaml at the advised target, 0.005 above the porosity its compaction
# jammed at (0.466): the 280 x 200 mm compacted sample (the same seed, blocks and soil radii).
base: paper
name: box280_compacted_0475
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
soil: {protocol: compacted, target_porosity: 0.475}
dst: {threads: 1}
sample: {relax_moving: all, relax_skin: 0.3}   # the samples recorded in docs/benchmarks.md were relaxed moving every soil ball
