# issue 17 item 3: the paper's sample (560 x 400 mm, Table 2, D/20 blocks) under the compacted
# protocol, to find the lowest porosity the compaction reaches in the paper box. The target 0.40
# is below what it reaches (the 280 mm box jams at 0.466, or 0.456 under the stiffness time step
# this config uses): the build stops with compaction.json
# (porosity_lowest_reached) and, with compaction_check_advice false, does not build the advised
# targets (each would be another compaction of hours). The balancing uses the stiffness time step
# and checkpoints every 30 min; run the same command again to resume (docs/pack.md §4):
#   srmyade generate docs/configs/paper_compacted.yaml --out DIR/generate
#   srmyade build docs/configs/paper_compacted.yaml --out DIR --generated DIR/generate
base: paper
name: paper_compacted
soil: {protocol: compacted, target_porosity: 0.40}
sample: {balance_timestep: stiffness, compaction_check_advice: false, balance_checkpoint_minutes: 30.0}
