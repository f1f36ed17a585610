# 2026-12-24: the D/20 demo geometry (demo_d20_calibrated.yaml) under the compacted protocol: the
# growth of the soil against rigid D/20 block clumps, built with and without the buried block
# balls (sample.balance_skip_buried) to measure what leaving them out saves where it matters.
# It jams at 0.477-0.480 and advises 0.485 (compaction.json is the record; docs/pack.md §4); a build at
# 0.485 writes the sample (since the blocks pressed into the wall are pushed back, pack.md)
base: demo
name: demo_d20_compacted
block_balls: {rmax_over_D: 0.05, rmin_over_rmax: 0.4}
materials: {profile: calibrated}
soil: {protocol: compacted, target_porosity: 0.47}
