"""CLI verbs of the SH stage:

``srmyade sh fit MESH_OR_DIR... [--degree 25] --out DIR``,
``srmyade sh import-anm FILE... --voxel-mm V [--degree N] --out DIR``,
``srmyade sh degree-study MESH_OR_DIR... [--degrees 1:30] --out DIR``.
"""
from __future__ import annotations

import argparse

__all__ = ["register", "parse_degrees"]


def parse_degrees(text: str) -> list[int]:
    """Parse ``"1:30"`` (inclusive range), ``"1:30:2"`` (step) or ``"5,10,25"`` into degrees."""
    from srmyade.errors import InputError

    try:
        if ":" in text:
            parts = [int(p) for p in text.split(":")]
            if len(parts) not in (2, 3):
                raise ValueError
            lo, hi = parts[0], parts[1]
            step = parts[2] if len(parts) == 3 else 1
            out = list(range(lo, hi + 1, step))
        else:
            out = [int(p) for p in text.split(",") if p.strip()]
    except ValueError:
        raise InputError(f"--degrees {text!r}: use LO:HI, LO:HI:STEP or a comma list like 5,10,25") from None
    if not out or min(out) < 0:
        raise InputError(f"--degrees {text!r} gives no non-negative degrees")
    return out


def register(subparsers) -> None:
    """Add the ``sh`` verb with its ``fit``, ``import-anm`` and ``degree-study`` sub-verbs."""
    from srmyade.cli import add_common

    sh = subparsers.add_parser(
        "sh", help="spherical-harmonic fit, .anm import, degree study",
        description="Spherical-harmonic analysis of block shapes (Section 3.1): fit meshes, import "
                    "NIST/VCCTL .anm coefficient files, study the error vs SH degree (Fig. 10).")
    sub = sh.add_subparsers(dest="sh_command", metavar="SUBCOMMAND")
    sh.set_defaults(func=lambda args: (sh.print_help(), 2)[1])

    def common(p: argparse.ArgumentParser, out_default: str) -> None:
        p.add_argument("--no-roundness", action="store_true",
                       help="skip roundness (the costliest descriptor)")
        p.add_argument("--lmax-grid", type=int, default=None,
                       help="reconstruction grid degree (default: config sh.reconstruction_lmax, else 2n)")
        p.add_argument("--config", default=None, metavar="CONFIG.yaml",
                       help="config file or preset for the sh section (default: paper)")
        add_common(p, out_default=out_default)

    p = sub.add_parser("fit", help="SH-fit meshes into a normalised library",
                       description="Fit SH series to closed meshes (mm) from their centroids, normalise "
                                   "them (principal axes on z/y/x, unit volume) and write library.npz, "
                                   "library.csv (blocks.csv columns at real size) and library.json.")
    p.add_argument("meshes", nargs="+", metavar="MESH_OR_DIR", help="STL/PLY/OBJ/OFF files or folders")
    p.add_argument("--degree", type=int, default=None, help="SH degree n (default: config, paper 25)")
    p.add_argument("--scale", type=float, default=1.0,
                   help="multiply mesh lengths by this on load (1000 for metres; default 1)")
    common(p, "sh_library")
    p.set_defaults(func=_fit)

    p = sub.add_parser("import-anm", help="library from NIST/VCCTL .anm coefficient files",
                       description="Read .anm files (lines 'n m Re Im', radii in voxels), scale by "
                                   "--voxel-mm, truncate at --degree, normalise and write library.npz, "
                                   "library.csv and library.json.")
    p.add_argument("files", nargs="+", metavar="FILE", help=".anm/.dat files or folders of them")
    p.add_argument("--voxel-mm", type=float, required=True, help="voxel size in mm")
    p.add_argument("--degree", type=int, default=None, help="truncate at this degree (default: the files')")
    common(p, "sh_library")
    p.set_defaults(func=_import_anm)

    p = sub.add_parser("degree-study", help="descriptor errors vs SH degree (Fig. 10)",
                       description="Fit each mesh at every degree, reconstruct and compare EI, FI, "
                                   "sphericity and roundness with the source mesh (Eq. 15). Writes "
                                   "degree_study.csv, degree_study.png and degree_study.json with the "
                                   "smallest degree meeting the error limits (config sh.error_limits_pct).")
    p.add_argument("meshes", nargs="+", metavar="MESH_OR_DIR", help="STL/PLY/OBJ/OFF files or folders")
    p.add_argument("--degrees", default=None, help="LO:HI[:STEP] or a comma list (default: config, 1:30)")
    p.add_argument("--scale", type=float, default=1.0,
                   help="multiply mesh lengths by this on load (1000 for metres; default 1)")
    common(p, "sh_degree_study")
    p.set_defaults(func=_degree_study)


def _lmax(args, cfg) -> int | None:
    return args.lmax_grid if args.lmax_grid is not None else cfg.sh.reconstruction_lmax


def _fit(args: argparse.Namespace) -> int:
    from srmyade.config import load_config
    from srmyade.sh.sources import fit_library

    cfg = load_config(args.config)
    degree = cfg.sh.degree if args.degree is None else args.degree
    lib = fit_library(args.meshes, degree=degree, out_dir=args.out, mesh_scale=args.scale,
                      roundness=not args.no_roundness, lmax_grid=_lmax(args, cfg), config=cfg)
    low = lib.descriptors[lib.descriptors.star_fraction < 1]
    print(f"sh fit: {len(lib)} shapes at degree {lib.degree} -> {args.out}/library.npz, library.csv")
    if len(low):
        print(f"sh fit: {len(low)} shape(s) not star-shaped from their centroid (outermost hit kept): "
              + ", ".join(f"{n} ({100 * (1 - s):.1f} % of rays)" for n, s in zip(low.name, low.star_fraction)))
    return 0


def _import_anm(args: argparse.Namespace) -> int:
    from srmyade.config import load_config
    from srmyade.sh.sources import import_anm

    cfg = load_config(args.config)
    lib = import_anm(args.files, voxel_mm=args.voxel_mm, degree=args.degree, out_dir=args.out,
                     roundness=not args.no_roundness, lmax_grid=_lmax(args, cfg), config=cfg)
    print(f"sh import-anm: {len(lib)} shapes at degree {lib.degree} -> {args.out}/library.npz, library.csv")
    return 0


def _degree_study(args: argparse.Namespace) -> int:
    from srmyade.config import load_config
    from srmyade.sh.degree_study import degree_study

    cfg = load_config(args.config)
    degrees = cfg.sh.degree_study_degrees if args.degrees is None else parse_degrees(args.degrees)
    _, summary = degree_study(args.meshes, degrees=degrees, out_dir=args.out,
                              limits_pct=cfg.sh.error_limits_pct, mesh_scale=args.scale,
                              lmax_grid=args.lmax_grid, roundness=not args.no_roundness, config=cfg)
    best = summary["smallest_degree"]
    print(f"sh degree-study: {len(summary['meshes'])} meshes x {len(degrees)} degrees -> "
          f"{args.out}/degree_study.csv, degree_study.png")
    print("sh degree-study: smallest degree meeting the limits "
          + ", ".join(f"{k} {v if v is not None else 'none'}" for k, v in best.items()))
    return 0
