"""CLI verb of the morphology stage:
``srmyade morph MESH_OR_DIR... --out DIR [--scale S] [--no-roundness] [--no-repair] [--config C]``."""
from __future__ import annotations

import argparse

__all__ = ["register"]


def register(subparsers) -> None:
    """Add the ``morph`` verb."""
    from srmyade.cli import add_common

    p = subparsers.add_parser(
        "morph", help="morphology descriptors of meshes",
        description="Principal dimensions (area-weighted surface PCA), EI, FI, form, volume, surface, "
                    "sphericity (Eq. 2), inscribed sphere and 3D roundness (Eqs. 4-5) of closed "
                    "STL/PLY/OBJ meshes in mm. Writes morphology.csv (blocks.csv columns + source) "
                    "and morphology.json (provenance).")
    p.add_argument("meshes", nargs="+", metavar="MESH_OR_DIR", help="mesh files or folders of them")
    p.add_argument("--scale", type=float, default=1.0,
                   help="multiply lengths by this on load (1000 for meshes in metres; default 1)")
    p.add_argument("--no-roundness", action="store_true", help="skip the roundness (faster)")
    p.add_argument("--no-repair", action="store_true",
                   help="fail on a non-watertight mesh instead of repairing it (merge, fill holes)")
    p.add_argument("--config", default=None, metavar="CONFIG.yaml",
                   help="config file or preset for the morphology section (default: paper)")
    add_common(p, out_default="morph_out")
    p.set_defaults(func=_morph)


def _morph(args: argparse.Namespace) -> int:
    from srmyade.config import load_config
    from srmyade.morphology.files import describe_files

    cfg = load_config(args.config)
    m = cfg.morphology
    df = describe_files(args.meshes, args.out, scale=args.scale, roundness=not args.no_roundness,
                        neighbourhood=m.roundness_neighbourhood, form_threshold=m.form_threshold,
                        repair=not args.no_repair, config=cfg)
    print(f"morph: {len(df)} meshes -> {args.out}/morphology.csv")
    return 0
