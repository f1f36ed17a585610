# issue 17: the demo box and blocks under the compacted protocol at the advised 0.46 (lowest reached 0.454)
base: demo
soil: {protocol: compacted, target_porosity: 0.46}
