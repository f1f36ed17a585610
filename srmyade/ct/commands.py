"""CLI verbs of the CT stage: ``srmyade ct segment SCAN [--voxel-size Z Y X] [--threshold T] --out DIR``
and ``srmyade ct phantom --out DIR`` (a synthetic scan to try the pipeline on)."""
from __future__ import annotations

import argparse

__all__ = ["register"]


def register(subparsers) -> None:
    """Add the ``ct`` verb and its sub-verbs."""
    from srmyade.cli import add_common

    p = subparsers.add_parser("ct", help="CT scan to labelled blocks, fractures and meshes",
                              description="CT stage (paper Section 2.1.2).")
    sub = p.add_subparsers(dest="ct_command", metavar="SUBCOMMAND")
    s = sub.add_parser("segment", help="segment a scan into blocks and fractures",
                       description="Median filter, threshold, container removal, 26-connected labelling, "
                                   "watershed split, fractures and meshes. Writes labels.tif, blocks/*.stl, "
                                   "fractures/*.stl, blocks.csv, fractures.csv, ct_summary.json.")
    s.add_argument("scan", metavar="SCAN", help="multi-page TIFF, folder of TIFF slices, .npy, or .raw + JSON header")
    s.add_argument("--voxel-size", nargs=3, type=float, metavar=("Z", "Y", "X"), default=None,
                   help="voxel size in mm (overrides the scan's metadata)")
    s.add_argument("--threshold", type=float, default=None, help="grey-level threshold (default: Otsu + local)")
    s.add_argument("--config", default=None, metavar="CONFIG.yaml", help="config file or preset (default: paper)")
    add_common(s, out_default="ct_out")
    s.set_defaults(func=_segment)
    ph = sub.add_parser("phantom", help="write a synthetic CT scan (.tif with voxel size) and its truth",
                        description="A foam-filled pipe with ellipsoid/superellipsoid blocks and fractures.")
    ph.add_argument("--shape", nargs=3, type=int, default=(160, 160, 160), metavar=("Z", "Y", "X"))
    ph.add_argument("--voxel-size", nargs=3, type=float, default=(0.5, 0.5, 0.5), metavar=("Z", "Y", "X"))
    ph.add_argument("--blocks", type=int, default=5, help="number of blocks")
    add_common(ph, seed=True, out_default="phantom")
    ph.set_defaults(func=_phantom)
    p.set_defaults(func=lambda args: (p.print_help(), 2)[1])


def _segment(args: argparse.Namespace) -> int:
    from srmyade.config import load_config
    from srmyade.ct.pipeline import segment_to_dir

    cfg = load_config(args.config).ct
    if args.threshold is not None:
        cfg.threshold = float(args.threshold)
    summary = segment_to_dir(args.scan, args.out, cfg=cfg, voxel_size_mm=args.voxel_size)
    print(f"ct: {summary['n_blocks']} blocks, {summary['n_fractures']} fractures in "
          f"{summary['timings_s']['total_s']:.1f} s -> {args.out}")
    return 0


def _phantom(args: argparse.Namespace) -> int:
    from pathlib import Path

    from srmyade.ct.io import write_scan
    from srmyade.ct.phantom import make_phantom
    from srmyade.provenance import write_json

    seed = 0 if args.seed is None else args.seed
    vol, sp, truth = make_phantom(tuple(args.shape), tuple(args.voxel_size), n_blocks=args.blocks, seed=seed)
    out = Path(args.out)
    write_scan(out / "phantom.tif", vol, sp)
    write_json(out / "phantom_truth.json", truth)
    print(f"ct phantom: {len(truth['blocks'])} blocks, {truth['n_fractures']} fractures -> {out / 'phantom.tif'}")
    return 0
