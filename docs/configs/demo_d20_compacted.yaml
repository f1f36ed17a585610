# 2026-12-24: the D/20 demo geometry (demo_d20_calibrated.yaml) under the compacted protocol: the
# growth of the soil against rigid D/20 block clumps, built with and without the buried block
# balls (sample.balance_skip_buried) to measure what leaving them out saves where it matters
base: demo
name: demo_d20_compacted
block_balls: {rmax_over_D: 0.05, rmin_over_rmax: 0.4}
materials: {profile: calibrated}
soil: {protocol: compacted, target_porosity: 0.47}
