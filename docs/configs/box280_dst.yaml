# issue 17 item 2: the DST of the 280 x 200 mm compacted sample (box280_compacted_0475.yaml) at
# 10 % shear strain (28 mm). Numerics of the projection: density scaling x 2 (benchmark 7) and
# I = 2e-3 (benchmark 8: peaks within the +-2 % scatter from 2e-3 down); table3 materials (the
# sample's D/10 blocks are not the D/20 calibration's resolution).
base: paper
name: box280_dst
seed: 17
box: {diameter_mm: 280.0, height_mm: 200.0, split_height_mm: 100.0}
materials: {profile: table3}
dst:
  shear_strain: 0.10
  inertial_number: 0.002
  density_scaling: true
  density_scaling_factor: 2.0
  threads: 1
sample: {relax_moving: all, relax_skin: 0.3}   # the samples recorded in docs/benchmarks.md were relaxed moving every soil ball
