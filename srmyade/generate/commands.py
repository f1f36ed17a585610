"""``srmyade generate CONFIG.yaml --out DIR [--seed S] [--library PATH] [--jobs N]``."""
from __future__ import annotations

import argparse
import sys

__all__ = ["register"]


def register(subparsers) -> None:
    """Add the ``generate`` verb."""
    from srmyade.cli import add_common

    p = subparsers.add_parser(
        "generate", help="stochastic blocks and fractures from a library",
        description="Random blocks (Eqs. 16-17, accepted by Eqs. 1, 3, 6) filling the gradation of "
                    "the config (Table 2), and cuboid fractures (Eqs. 7-11, 18-19) inside the "
                    "blocks of the fracture size range. Writes generated.npz, blocks.csv, "
                    "fractures.csv, generation_summary.json and PNG figures.")
    p.add_argument("config", metavar="CONFIG", help="config YAML, or a preset name (paper, demo)")
    add_common(p, out=True, seed=True, out_default="generated")
    p.add_argument("--library", default=None, metavar="PATH",
                   help="library.npz (or its directory) or builtin:vcctl (default: sh.library of the config)")
    p.add_argument("--jobs", type=int, default=None, help="worker processes (default: generation.jobs)")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from srmyade.config import load_config
    from srmyade.errors import InputError
    from srmyade.generate import generate
    from srmyade.sh import load_library

    cfg = load_config(args.config)
    if args.jobs is not None and args.jobs < 1:
        raise InputError(f"--jobs {args.jobs}: must be >= 1")
    spec = args.library or cfg.sh.library
    if spec.startswith("ct+"):
        # "ct+X": the pipeline adds the CT stage's fitted blocks to library X; standalone
        # generation has no CT stage, so it uses X alone
        spec = spec[3:]
        print(f"srmyade generate: sh.library is {cfg.sh.library!r}; without a CT stage using "
              f"{spec!r} (pass --library for another)", file=sys.stderr)
    lib = load_library(spec)
    gs = generate(cfg, lib, args.out, seed=args.seed, jobs=args.jobs)
    print(f"srmyade generate: {gs.n_blocks} blocks, {gs.n_fractures} fractures -> {args.out}/ "
          "(generated.npz, blocks.csv, fractures.csv, generation_summary.json, PNGs)")
    return 0
