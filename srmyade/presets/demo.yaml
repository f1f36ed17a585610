# The embedded demo: the paper's materials and laws on a small box, in minutes on 2 cores.
# Scaling (documented in docs/demo.md): box 120 x 80 mm; block sizes scaled so that
# the demo keeps blocks inside the fracture size range; soil balls scaled down with the box.
base: paper
name: demo
seed: 7
box: {diameter_mm: 120.0, height_mm: 80.0, split_height_mm: 40.0}
sh: {degree: 12, library: "ct+builtin:vcctl", degree_study_degrees: [2, 4, 6, 8, 10, 12, 15]}
generation:
  gradation:
    - {d_min_mm: 20.0, d_max_mm: 40.0, vbp_pct: 15.0, count: null}
    - {d_min_mm: 40.0, d_max_mm: 45.0, vbp_pct: 10.0, count: null}
  grid_lmax: 16
fractures:
  frequency_per_mm3: 2.0e-4
block_balls: {rmax_over_D: 0.1, rmin_over_rmax: 0.6}
# The block calibration (srmyade calibrate block) holds at r_max = D/20 only; the demo's D/10
# blocks keep Table 3's numbers and say so in every output (docs/calibration.md).
materials: {profile: table3}
# Porosity = 1 - (ball volume of blocks + soil) / box volume after the overlap relaxation (docs/pack.md).
# The paper's 0.38 is out of reach here: the box is only 15 soil-ball diameters wide (a wall layer
# of low density all round) and the blocks, at their ball solid fraction (0.55-0.65), take 25 % of
# the box but hold only 14-16 % of it in balls. Measured (seed 7): the lowest porosity relaxing to
# <= 2 % overlap is 0.480 (the build's own advice, checked by a build at that target).
soil: {radius_mm: [3.8, 4.0], target_porosity: 0.49, protocol: relaxed}  # overlap-free with margin (docs/demo.md)
sample: {vbp_pct: 25.0, balance_max_iter: 4000, relax_moving: all, relax_skin: 0.3}  # relax_moving: as recorded (docs/demo.md)
dst:
  normal_stresses_kpa: [100.0, 300.0, 500.0]
  variants: [fractured, intact, unbreakable]
  record_interval_mm: 0.25
  jobs: 2                   # two runs at a time, one thread each (better than one run at -j2)
  threads: 1
  # 15 % shear strain (18 mm): at the paper's 10 % (12 mm) 7 of 9 demo curves were still rising
  # at the end (peak_at_end); in this small box the peaks come at 10-13 mm
  shear_strain: 0.15
  # demo budget: I = 4e-3 instead of 1e-3 (benchmarks/bench_dst_band_rate.py on this demo's S-RM
  # sample: peaks +3.2 % (500 kPa) to +8.5 % (100 kPa) over the rates 2e-3..2e-4, which agree
  # within +-2 %; the shear band's own I reaches 0.02, 5x the nominal one: every demo run warns;
  # docs/benchmarks.md benchmark 8), and YADE's density
  # scaling at twice the unscaled time step (benchmarks/bench_dst_density_scaling.py on the demo
  # sample: peaks within 1.1 % of the unscaled runs, 1.7x fewer steps; 4x breaks bonded blocks)
  inertial_number: 4.0e-3
  consolidation_unbalanced: 0.05
  quasi_static_inertial_limit: 1.0e-2
  density_scaling: true
  density_scaling_factor: 2.0
  rotation_snapshots_mm: [6.0, 12.0, 18.0]
