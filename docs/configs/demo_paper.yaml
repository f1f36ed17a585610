# issue 17: the demo box and blocks under the paper protocol at the paper porosity (docs/pack.md §7)
base: demo
soil: {protocol: paper, target_porosity: 0.38}
