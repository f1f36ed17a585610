"""``srmyade run dst`` / ``srmyade run ucs``: export a run directory and run YADE on it."""
from __future__ import annotations

import argparse

__all__ = ["register"]


def register(subparsers) -> None:
    """Add ``run dst`` and ``run ucs``."""
    from srmyade.cli import add_common

    p = subparsers.add_parser("run", help="export and run YADE tests (direct shear, UCS)",
                              description="Export a self-contained run directory and run YADE on it.")
    sub = p.add_subparsers(dest="run_command", metavar="TEST")
    d = sub.add_parser("dst", help="direct shear test of a sample",
                       description="Direct shear test (split cylindrical box, servo-controlled "
                                   "top plate). Writes spec.json, run_dst.py, sample.npz, then "
                                   "timeseries.csv, cracks.csv, summary.json, yade.log.")
    d.add_argument("sample_dir", nargs="?", metavar="SAMPLE_DIR", help="directory with sample.npz")
    d.add_argument("--normal-stress-kpa", type=float, default=None, metavar="S")
    d.add_argument("--variant", default="fractured",
                   choices=("fractured", "intact", "unbreakable", "soil"))
    d.add_argument("--config", default=None, metavar="CFG", help="config YAML or preset (default paper)")
    d.add_argument("--threads", type=int, default=None, metavar="N", help="yade -j (default cfg.dst.threads)")
    d.add_argument("--no-run", action="store_true", help="only export the run directory")
    d.add_argument("--mpi", type=int, default=None, metavar="N",
                   help="one DST on N MPI worker ranks: mpiexec -n N+1 yade (default "
                        "cfg.dst.mpi_ranks; 0 = serial; needs python3-mpi4py openmpi-bin)")
    d.add_argument("--resume", metavar="RUN_DIR", default=None,
                   help="continue a killed run from its checkpoint")
    d.add_argument("--time-steps", type=int, default=0, metavar="N",
                   help="do not shear: build the scene, time N steps and compare them with the "
                        "estimate (timing.json; e.g. 500 on a large sample)")
    add_common(d)
    d.set_defaults(func=_dst)
    u = sub.add_parser("ucs", help="uniaxial compression of one block between two plates",
                       description="Single-block compression (Fig. 15b-d); writes "
                                   "force_displacement.csv, cracks.csv, summary.json.")
    u.add_argument("sample_dir", metavar="SAMPLE_DIR")
    u.add_argument("--block", type=int, default=None, help="block index (default: the largest)")
    u.add_argument("--variant", default="fractured", choices=("fractured", "intact"))
    u.add_argument("--rate-m-s", type=float, default=0.05, help="plate speed (m/s)")
    u.add_argument("--max-strain", type=float, default=0.1)
    u.add_argument("--config", default=None, metavar="CFG")
    u.add_argument("--threads", type=int, default=None, metavar="N")
    u.add_argument("--no-run", action="store_true")
    add_common(u)
    u.set_defaults(func=_ucs)
    p.set_defaults(func=lambda a: (p.print_help(), 2)[1])


def _dst(args: argparse.Namespace) -> int:
    from srmyade.config import load_config
    from srmyade.errors import InputError
    from srmyade.run.dst import resume_dst, run_dst

    if args.resume:
        if args.time_steps:
            raise InputError("--time-steps times a fresh scene; it cannot be combined with --resume")
        summary = resume_dst(args.resume, threads=args.threads, mpi=args.mpi)
        print(f"resumed {args.resume}: status {summary.get('status')}, "
              f"peak {summary.get('peak_shear_stress_kpa')} kPa")
        return 0
    if not args.sample_dir:
        raise InputError("missing SAMPLE_DIR (or use --resume RUN_DIR)")
    if args.normal_stress_kpa is None:
        raise InputError("missing --normal-stress-kpa S (the target normal stress, e.g. 100)")
    cfg = load_config(args.config)
    run_dir, summary = run_dst(args.sample_dir, args.out, variant=args.variant,
                               normal_stress_kpa=args.normal_stress_kpa, cfg=cfg,
                               threads=args.threads, run=not args.no_run, mpi=args.mpi,
                               time_steps=args.time_steps)
    print(f"run directory: {run_dir}")
    if summary and summary.get("status") == "timed":
        return 0
    if summary:
        print(f"status {summary.get('status')}: peak {summary.get('peak_shear_stress_kpa')} kPa at "
              f"{summary.get('shear_disp_at_peak_mm')} mm, cracks {summary.get('cracks_tensile')} "
              f"tensile / {summary.get('cracks_shear')} shear")
    return 0


def _ucs(args: argparse.Namespace) -> int:
    from srmyade.config import load_config
    from srmyade.run.dst import run_ucs

    cfg = load_config(args.config)
    run_dir, summary = run_ucs(args.sample_dir, args.out, cfg=cfg, block=args.block,
                               variant=args.variant, rate_m_s=args.rate_m_s,
                               max_strain=args.max_strain, threads=args.threads,
                               run=not args.no_run)
    print(f"run directory: {run_dir}")
    if summary:
        print(f"status {summary.get('status')}: peak force {summary.get('peak_force_kn')} kN, "
              f"cracks {summary.get('cracks_tensile')} tensile / {summary.get('cracks_shear')} shear")
    return 0
