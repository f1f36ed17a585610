# 2026-12-24: the D/20 demo geometry (demo_d20_compacted.yaml) built at the target its compaction
# advises (0.485): the sample of docs/benchmarks.md 7c (unbreakable DSTs with and without the buried
# clump members, benchmarks/bench_clump_buried.py)
base: demo
name: demo_d20_compacted_0485
block_balls: {rmax_over_D: 0.05, rmin_over_rmax: 0.4}
materials: {profile: calibrated}
soil: {protocol: compacted, target_porosity: 0.485}
