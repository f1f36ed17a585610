# issue 17: the demo box and blocks under the compacted protocol, a target below its reach (docs/pack.md §7)
base: demo
soil: {protocol: compacted, target_porosity: 0.40}
