# issue 17 item 3: the paper's sample itself (560 x 400 mm, Table 2, D/20 blocks), built under the
# paper's protocol (Eq. 20 deletion to porosity 0.38 on ball volumes). Built with
#   srmyade build docs/configs/paper_build.yaml --out DIR --no-balance
# (the YADE balancing of 5.5 M balls is out of reach on 2 cores: docs/benchmarks.md)
base: paper
name: paper_build
soil: {protocol: paper}
