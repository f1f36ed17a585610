# issue 18 (the consolidation constant of the cost estimate): the 280 x 200 mm compacted sample
# (box280_compacted_0475.yaml) consolidated to the DST's normal stress and sheared only 1.4 mm, to
# measure the simulated time the servo needs per metre of sample height at 200 mm (the estimate
# assumes 0.6 s/m, measured on 40 mm samples; the demo's 80 mm runs took 0.18-0.23 s/m).
base: paper
name: box280_consolidation
seed: 17
box: {diameter_mm: 280.0, height_mm: 200.0, split_height_mm: 100.0}
materials: {profile: table3}
dst:
  shear_strain: 0.005            # 1.4 mm: the run is the consolidation
  density_scaling: true          # the projection's setting (x 2, benchmark 7)
  density_scaling_factor: 2.0
  threads: 1
sample: {relax_moving: all, relax_skin: 0.3}   # the samples recorded in docs/benchmarks.md were relaxed moving every soil ball
