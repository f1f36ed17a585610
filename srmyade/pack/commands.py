"""``srmyade build CONFIG.yaml --out DIR [--seed S] [--generated DIR] [--no-balance]``."""
from __future__ import annotations

import argparse

__all__ = ["register"]


def register(subparsers) -> None:
    """Add the ``build`` verb."""
    from srmyade.cli import add_common

    p = subparsers.add_parser(
        "build", help="ball models and the S-RM sample in the shear box",
        description="Block ball models (template packing cut by each block, fracture voids, "
                    "bonds), random placement in the cylindrical box to the target VBP, soil "
                    "balls with the Eq. 20 overlap threshold chosen for the target porosity, and "
                    "an optional YADE balancing. Writes sample.npz, sample.json, sample.png, "
                    "porosity_curve.png. Runs `generate` first into OUT/generate when no "
                    "--generated directory is given.")
    p.add_argument("config", metavar="CONFIG", help="config YAML, or a preset name (paper, demo)")
    add_common(p, out=True, seed=True, out_default="sample")
    p.add_argument("--generated", default=None, metavar="DIR",
                   help="directory (or generated.npz) written by `srmyade generate`")
    p.add_argument("--no-balance", action="store_true", help="skip the YADE relaxation")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from srmyade.config import load_config
    from srmyade.generate import generate, load_generated
    from srmyade.pack import build_sample

    cfg = load_config(args.config)
    out = Path(args.out)
    if args.generated:
        gs = load_generated(args.generated)
    else:
        from srmyade.sh import load_library

        gs = generate(cfg, load_library(cfg.sh.library), out / "generate", seed=args.seed)
    path = build_sample(cfg, gs, out, seed=args.seed, balance=not args.no_balance)
    print(f"srmyade build: sample -> {path} (sample.json, sample.png, porosity_curve.png in {out}/)")
    return 0
